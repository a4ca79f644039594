//! The DNV-ST-0111 (2021) environment of a DP capability number, and the directions.
//!
//! Table 2-1 of the standard: the DP capability number is the Beaufort number 0–11; each gives
//! the upper limit of the 10-minute mean wind at 10 m, the significant wave height, the peak
//! period and the current. Values as the issue gives them, checked against two independent
//! transcriptions of the table: `dp_capability/standard.py` (`ENVIRONMENT_TABLE`) of
//! WilliamBoland1/Prosjektoppgave_Collab and `DP_TABLE` in `src/dpcap.c` of
//! valdesvj/dpcap47.pg5; all three agree. Wind, waves and current are collinear (ST-0111
//! §3.3.1). Between two numbers the environment is interpolated linearly in the number, so the
//! limiting wind is the wind of a fractional number (as DPCAP47 does: Hs, Tp and current
//! interpolated in the table); between 0 and 1 the peak period is that of number 1 (number 0
//! has no waves), and nothing goes above number 11.
//!
//! **Directions.** A capability heading θ is the direction the environment comes *from*,
//! relative to the bow, clockwise seen from above: 0° from ahead, 90° from starboard, 180° from
//! astern, 270° from port (DP practice and ST-0111 §2.8.3). The plant's environment heading β
//! is the direction the loads *go* in the database's counter-clockwise convention
//! ([`plant::env::direction`]: β = 180° is a head sea, 90° goes from starboard to port), so
//! β = 180° − θ ([`plant_heading_deg`]).

use serde::Serialize;

/// Highest DP capability number.
pub const MAX_NUMBER: usize = 11;

/// One row of ST-0111 Table 2-1.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Weather {
    /// DP capability number (fractional between the rows).
    pub number: f64,
    /// 10-minute mean wind speed at 10 m (m/s).
    pub wind_ms: f64,
    /// Significant wave height (m).
    pub hs_m: f64,
    /// Peak period (s); that of number 1 for numbers below 1.
    pub tp_s: f64,
    /// Current speed (m/s).
    pub current_ms: f64,
}

/// ST-0111 Table 2-1: (wind m/s, Hs m, Tp s, current m/s) for numbers 0–11. Number 0 has no
/// peak period in the standard (no waves); the row carries number 1's (see [`weather`]).
pub const TABLE: [(f64, f64, f64, f64); MAX_NUMBER + 1] = [
    (0.0, 0.0, 3.5, 0.0),
    (1.5, 0.1, 3.5, 0.25),
    (3.4, 0.4, 4.5, 0.5),
    (5.4, 0.8, 5.5, 0.75),
    (7.9, 1.3, 6.5, 0.75),
    (10.7, 2.1, 7.5, 0.75),
    (13.8, 3.1, 8.5, 0.75),
    (17.1, 4.2, 9.0, 0.75),
    (20.7, 5.7, 10.0, 0.75),
    (24.4, 7.4, 10.5, 0.75),
    (28.4, 9.5, 11.5, 0.75),
    (32.6, 12.1, 12.0, 0.75),
];

/// The environment of the (fractional) number `x`, clamped to 0–11: linear between the rows.
pub fn weather(x: f64) -> Weather {
    let x = if x.is_finite() { x.clamp(0.0, MAX_NUMBER as f64) } else { 0.0 };
    let i = (x.floor() as usize).min(MAX_NUMBER - 1);
    let k = x - i as f64;
    let (a, b) = (TABLE[i], TABLE[i + 1]);
    let lerp = |p: f64, q: f64| p + k * (q - p);
    Weather {
        number: x,
        wind_ms: lerp(a.0, b.0),
        hs_m: lerp(a.1, b.1),
        tp_s: lerp(a.2, b.2),
        current_ms: lerp(a.3, b.3),
    }
}

/// The plant's environment heading β (deg, [`plant::env::direction`]) of the capability heading
/// `theta_deg` (from, clockwise from the bow), in [0, 360).
pub fn plant_heading_deg(theta_deg: f64) -> f64 {
    (180.0 - theta_deg).rem_euclid(360.0)
}

/// The capability headings of a step (deg): 0, step, … below 360. The step must divide 360
/// into a whole number of headings, at least 4 and at most 3600.
pub fn headings(step_deg: f64) -> Result<Vec<f64>, String> {
    let n = 360.0 / step_deg;
    if !(step_deg.is_finite() && step_deg > 0.0) || (n - n.round()).abs() > 1e-9 {
        return Err(format!(
            "--heading-step {step_deg}: must divide 360° into a whole number of headings (e.g. 5, \
             10, 15)"
        ));
    }
    let n = n.round() as usize;
    if !(4..=3600).contains(&n) {
        return Err(format!(
            "--heading-step {step_deg}: gives {n} headings; between 0.1° and 90° please"
        ));
    }
    Ok((0..n).map(|k| k as f64 * step_deg).collect())
}

/// JONSWAP peak enhancement of the capability seas (-): the mean value 3.3 of the North Sea
/// measurements (DNV-RP-C205 2010 §3.5.5.1), the same for every number so that the drift scales
/// with Hs² at a given period.
pub const GAMMA: f64 = 3.3;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_and_interpolation() {
        let w = weather(7.0);
        assert_eq!((w.wind_ms, w.hs_m, w.tp_s, w.current_ms), (17.1, 4.2, 9.0, 0.75));
        let w = weather(2.5);
        assert!((w.wind_ms - 4.4).abs() < 1e-12 && (w.current_ms - 0.625).abs() < 1e-12);
        assert_eq!(weather(0.5).tp_s, 3.5);
        assert_eq!(weather(20.0), weather(11.0));
    }

    #[test]
    fn directions() {
        // from ahead is the plant's head sea, from starboard goes from starboard to port
        assert_eq!(plant_heading_deg(0.0), 180.0);
        assert_eq!(plant_heading_deg(90.0), 90.0);
        assert_eq!(plant_heading_deg(180.0), 0.0);
        assert_eq!(plant_heading_deg(270.0), 270.0);
    }

    #[test]
    fn heading_steps() {
        assert_eq!(headings(10.0).unwrap().len(), 36);
        assert_eq!(headings(2.5).unwrap().len(), 144);
        assert!(headings(7.0).unwrap_err().contains("--heading-step 7"));
        assert!(headings(0.0).is_err() && headings(f64::NAN).is_err() && headings(120.0).is_err());
    }
}
