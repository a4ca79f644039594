//! Statistics of a campaign run's recorded series that its summary does not hold: the slow
//! period of the horizontal motion, the path error while the barge moves, the offset and heading
//! error before and after the run's first fault. `summary.csv` has a column for each
//! ([`crate::studies::runner::SUMMARY_HEAD`]), so that the reports written from it
//! ([`crate::studies::validation`]) need no series.

use crate::dp::scenario::Scenario;
use crate::studies::run::{SeriesColumn, SeriesPoint};

/// Dominant period of the slow horizontal motion (s): the position component (north or east)
/// with the larger variance after `init_s`, smoothed by a 61-sample moving average (61 s at the
/// campaigns' 1 s output, which removes the wave-frequency motion), then 2 × (record length) /
/// (number of crossings of its mean). `None` when it never crosses or the record is short.
pub fn slow_period_s(series: &[SeriesPoint], init_s: f64) -> Option<f64> {
    let pts: Vec<&SeriesPoint> = series.iter().filter(|p| p.t_s >= init_s).collect();
    if pts.len() < 200 {
        return None;
    }
    let var = |col: SeriesColumn| {
        let m = pts.iter().map(|p| col(p)).sum::<f64>() / pts.len() as f64;
        pts.iter().map(|p| (col(p) - m).powi(2)).sum::<f64>()
    };
    let (north, east): (SeriesColumn, SeriesColumn) = (|p| p.north_m, |p| p.east_m);
    let pos = if var(north) >= var(east) { north } else { east };
    let w = 30;
    let smooth: Vec<f64> = (w..pts.len() - w)
        .map(|i| pts[i - w..=i + w].iter().map(|p| pos(p)).sum::<f64>() / (2 * w + 1) as f64)
        .collect();
    let mean = smooth.iter().sum::<f64>() / smooth.len() as f64;
    let crossings =
        smooth.windows(2).filter(|p| (p[0] - mean).signum() != (p[1] - mean).signum()).count();
    let span = pts[pts.len() - 1 - w].t_s - pts[w].t_s;
    (crossings > 0).then(|| 2.0 * span / crossings as f64)
}

/// Mean along-path error while the barge moves along the scenario's path (m), and its
/// (population) standard deviation; `None` without a path or without a sample on it.
pub fn moving_path_error(s: &Scenario, series: &[SeriesPoint]) -> Option<(f64, f64)> {
    let p = s.path?;
    let (t0, t1) = (p.start_s, p.start_s + p.length_m / p.speed_mps);
    let v: Vec<f64> =
        series.iter().filter(|q| q.t_s >= t0 && q.t_s <= t1).map(|q| q.path_error_m).collect();
    if v.is_empty() {
        return None;
    }
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    let sd = (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / n).sqrt();
    Some((m, sd))
}

/// Around the run's first fault: when it starts (s), the largest offset after the
/// initialisation and before it (m), the largest offset from it on (m) and the largest
/// |heading error| from it on (deg).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AroundFault {
    /// When the first fault starts (s).
    pub at_s: f64,
    /// The largest offset between the initialisation's end and the fault (m).
    pub max_offset_before_m: f64,
    /// The largest offset from the fault on (m).
    pub max_offset_after_m: f64,
    /// The largest |heading error| from the fault on (deg).
    pub max_heading_error_after_deg: f64,
}

/// [`AroundFault`] of a run with a fault; `None` without one.
pub fn around_first_fault(s: &Scenario, series: &[SeriesPoint]) -> Option<AroundFault> {
    let at_s = s.faults.iter().map(|f| f.start_s).min_by(f64::total_cmp)?;
    let max_in = |lo: f64, hi: f64, col: SeriesColumn| {
        series
            .iter()
            .filter(|p| p.t_s >= lo && p.t_s < hi)
            .map(|p| col(p).abs())
            .fold(0.0, f64::max)
    };
    Some(AroundFault {
        at_s,
        max_offset_before_m: max_in(s.init_s, at_s, |p| p.offset_m),
        max_offset_after_m: max_in(at_s, f64::INFINITY, |p| p.offset_m),
        max_heading_error_after_deg: max_in(at_s, f64::INFINITY, |p| p.heading_error_deg),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn point(t: f64, east: f64) -> SeriesPoint {
        SeriesPoint {
            t_s: t,
            offset_m: east.abs(),
            heading_error_deg: 0.0,
            path_error_m: 0.0,
            north_m: 0.01 * (t / 7.0).sin(),
            east_m: east,
            alarms: 0,
            post_failure_utilisation: [f64::NAN; protocol::MAX_GROUPS],
        }
    }

    #[test]
    fn slow_period_of_a_sinusoid_with_wave_motion() {
        // 500 s slow oscillation in east plus an 8 s "wave" motion of larger frequency.
        let series: Vec<SeriesPoint> = (0..12000)
            .map(|i| {
                let t = i as f64;
                let e = 2.0 * (std::f64::consts::TAU * t / 500.0).sin()
                    + 0.5 * (std::f64::consts::TAU * t / 8.0).sin();
                point(t, e)
            })
            .collect();
        let p = slow_period_s(&series, 600.0).unwrap();
        assert!((p - 500.0).abs() < 25.0, "{p}");
    }

    /// The maxima before and after a fault split at its start, the initialisation left out.
    #[test]
    fn around_a_fault_the_maxima_split_at_its_start() {
        use crate::dp::scenario::Preset;
        let mut s = Scenario::preset(Preset::Standby);
        s.init_s = 100.0;
        s.faults.push("thruster-trip:3@300".parse().unwrap());
        // 5 m during the initialisation, 1 m before the fault, 2 m after, heading 4° after.
        let series: Vec<SeriesPoint> = (0..600)
            .map(|i| {
                let t = i as f64;
                let mut p = point(
                    t,
                    if t < 100.0 {
                        5.0
                    } else if t < 300.0 {
                        1.0
                    } else {
                        -2.0
                    },
                );
                p.heading_error_deg = if t >= 300.0 { -4.0 } else { 0.5 };
                p
            })
            .collect();
        let a = around_first_fault(&s, &series).unwrap();
        assert_eq!(
            a,
            AroundFault {
                at_s: 300.0,
                max_offset_before_m: 1.0,
                max_offset_after_m: 2.0,
                max_heading_error_after_deg: 4.0
            }
        );
        s.faults.clear();
        assert!(around_first_fault(&s, &series).is_none());
        assert!(moving_path_error(&s, &series).is_none(), "standby has no path");
    }
}
