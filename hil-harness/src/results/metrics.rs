//! Run statistics: what one sample of the loop records, and the maxima and RMS values of the
//! summary, taken over the time after the scenario's initialisation period.

use serde::{Deserialize, Serialize};

/// Standard gravity (m/s²), for the topside acceleration limit.
pub const G_MPS2: f64 = 9.80665;

/// Topside limits during standby (paper §3.2.3, docs/MODEL.md §2).
#[derive(Debug, Clone, Copy, Serialize)]
pub struct TopsideLimits {
    /// Translational acceleration limit (m/s²): 0.1 g.
    pub acc_ms2: f64,
    /// Roll limit (deg).
    pub roll_deg: f64,
    /// Pitch limit (deg).
    pub pitch_deg: f64,
}

impl Default for TopsideLimits {
    fn default() -> Self {
        TopsideLimits { acc_ms2: 0.1 * G_MPS2, roll_deg: 5.0, pitch_deg: 2.5 }
    }
}

/// One thruster's command and response in a sample.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ThrusterRecord {
    /// Commanded thrust (N).
    pub cmd_thrust_n: f64,
    /// Commanded azimuth (rad).
    pub cmd_azimuth_rad: f64,
    /// Delivered thrust (N).
    pub thrust_n: f64,
    /// Actual azimuth (rad).
    pub azimuth_rad: f64,
    /// Rated thrust (N).
    pub rated_n: f64,
}

/// The state of the loop at one instant, in SI units and radians.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Sample {
    /// Simulated time (s).
    pub t_s: f64,
    /// CoG position and Euler angles in NED: north, east, down (m), roll, pitch, heading (rad).
    pub eta: [f64; 6],
    /// Body velocities u, v, w (m/s), p, q, r (rad/s).
    pub nu: [f64; 6],
    /// Body-frame linear accelerations at the CoG: surge, sway, heave (m/s²).
    pub acc: [f64; 3],
    /// The reference the controller tracks: north, east (m), heading (rad).
    pub reference: [f64; 3],
    /// Unit vector (north, east) of the path direction, for the along-path error.
    pub path_dir: [f64; 2],
    /// τ demanded: X, Y (N), N (N·m).
    pub tau: [f64; 3],
    /// Status word of the last command.
    pub status: u32,
    /// Alarm word of the last command.
    pub alarms: u32,
    /// Per-thruster values (empty in paper actuation).
    pub thrusters: Vec<ThrusterRecord>,
    /// The controller's consequence analysis: per redundancy group, the utilisation of the
    /// present load if that group failed now (-; infinite: cannot be produced at all). Empty
    /// without groups or in paper actuation.
    pub post_failure_utilisation: Vec<f64>,
}

/// Wraps an angle to (−π, π].
pub fn wrap_pi(a: f64) -> f64 {
    let two_pi = std::f64::consts::TAU;
    let mut w = a % two_pi;
    if w <= -std::f64::consts::PI {
        w += two_pi;
    } else if w > std::f64::consts::PI {
        w -= two_pi;
    }
    w
}

impl Sample {
    /// Horizontal distance from the reference point (m).
    pub fn offset_m(&self) -> f64 {
        (self.eta[0] - self.reference[0]).hypot(self.eta[1] - self.reference[1])
    }

    /// Heading error, wrapped (rad).
    pub fn heading_error_rad(&self) -> f64 {
        wrap_pi(self.eta[5] - self.reference[2])
    }

    /// Signed position error along the path direction (m): positive ahead of the reference in
    /// the direction of travel. This is the paper's "surge path error" (Fig. 18).
    pub fn along_path_error_m(&self) -> f64 {
        (self.eta[0] - self.reference[0]) * self.path_dir[0]
            + (self.eta[1] - self.reference[1]) * self.path_dir[1]
    }

    /// Largest delivered thrust over rated thrust among the thrusters (-), `None` without
    /// thrusters.
    pub fn thrust_utilisation(&self) -> Option<f64> {
        self.thrusters
            .iter()
            .filter(|t| t.rated_n > 0.0)
            .map(|t| t.thrust_n.abs() / t.rated_n)
            .reduce(f64::max)
    }
}

/// A thruster at or above this fraction of its rating counts as saturated (-).
pub const SATURATED_UTILISATION: f64 = 0.99;

/// Running maxima and sums over the samples after the initialisation period.
#[derive(Debug, Clone)]
pub struct Stats {
    init_s: f64,
    n: u64,
    max_offset_m: f64,
    sum_sq_offset: f64,
    max_heading_error_rad: f64,
    sum_sq_heading_error: f64,
    max_acc: [f64; 3],
    max_roll_rad: f64,
    max_pitch_rad: f64,
    max_utilisation: Option<f64>,
    sum_utilisation: f64,
    n_saturated: u64,
    max_path_error_m: f64,
    sum_sq_path_error: f64,
    alarms_seen: Vec<(u32, f64)>,
    max_post_failure: Vec<f64>,
    entry: bool,
}

/// Means of the environmental loads on the barge over the statistics window, in body axes at
/// the CoG: what the plant applied, beside the spectral mean drift it should average to. This
/// is how a user checks a run's loads against a hand calculation, and how the time-domain wave
/// drift is checked against `∫ 2 S(ω) D(ω) dω` (`tests/environment.rs`).
#[derive(Debug, Clone, Default)]
pub struct LoadMeans {
    n: u64,
    /// wind, current, first-order waves, wave drift, spectral drift: surge, sway, yaw
    sums: [[f64; 3]; 5],
}

/// The loads of one sample for [`LoadMeans::add`] (body axes at the CoG, 6 DOFs: N, N·m).
#[derive(Debug, Clone, Copy)]
pub struct EnvironmentLoads {
    /// Wind (gusts included).
    pub wind: [f64; 6],
    /// Current.
    pub current: [f64; 6],
    /// First-order wave excitation.
    pub wave_first_order: [f64; 6],
    /// Second-order (slow-drift) wave load.
    pub wave_drift: [f64; 6],
    /// The spectrum's mean drift `Σ a_k² D_k` at the barge's relative heading.
    pub wave_drift_spectral: [f64; 6],
}

/// [`LoadMeans`] as `summary.json` holds them: each `[X (N), Y (N), N (N·m)]` in body axes at
/// the CoG, or `null` when the statistics window is empty.
#[derive(Debug, Clone, Serialize, PartialEq, Deserialize)]
pub struct LoadMeansSummary {
    /// Mean wind load.
    pub wind: Option<[f64; 3]>,
    /// Mean current load.
    pub current: Option<[f64; 3]>,
    /// Mean first-order wave load (zero in expectation for a barge held in place).
    pub wave_first_order: Option<[f64; 3]>,
    /// Mean second-order wave load, as the plant applied it.
    pub wave_drift: Option<[f64; 3]>,
    /// Mean of the spectral drift at the relative heading of each sample.
    pub wave_drift_spectral: Option<[f64; 3]>,
}

impl LoadMeans {
    /// Takes one sample of the statistics window.
    pub fn add(&mut self, l: &EnvironmentLoads) {
        self.n += 1;
        let loads = [l.wind, l.current, l.wave_first_order, l.wave_drift, l.wave_drift_spectral];
        for (sum, f) in self.sums.iter_mut().zip(loads) {
            for (s, i) in sum.iter_mut().zip([0, 1, 5]) {
                *s += f[i];
            }
        }
    }

    /// The means.
    pub fn summary(&self) -> LoadMeansSummary {
        let mean = |k: usize| (self.n > 0).then(|| self.sums[k].map(|s| s / self.n as f64));
        LoadMeansSummary {
            wind: mean(0),
            current: mean(1),
            wave_first_order: mean(2),
            wave_drift: mean(3),
            wave_drift_spectral: mean(4),
        }
    }
}

/// The statistics of a run, as `summary.json` holds them (units in the names, angles in degrees).
#[derive(Debug, Clone, Serialize, PartialEq, Deserialize)]
pub struct StatsSummary {
    /// Largest horizontal offset from the reference (m).
    pub max_offset_m: f64,
    /// RMS of the offset (m).
    pub rms_offset_m: f64,
    /// Largest absolute heading error (deg).
    pub max_heading_error_deg: f64,
    /// RMS heading error (deg).
    pub rms_heading_error_deg: f64,
    /// Largest absolute surge acceleration at the CoG (m/s²).
    pub max_surge_acc_ms2: f64,
    /// Largest absolute sway acceleration at the CoG (m/s²).
    pub max_sway_acc_ms2: f64,
    /// Largest absolute heave acceleration at the CoG (m/s²).
    pub max_heave_acc_ms2: f64,
    /// Largest absolute roll (deg).
    pub max_roll_deg: f64,
    /// Largest absolute pitch (deg).
    pub max_pitch_deg: f64,
    /// Largest delivered/rated thrust of any thruster (-); `null` in paper actuation.
    pub max_thrust_utilisation: Option<f64>,
    /// Mean over the samples of the most loaded thruster's delivered/rated thrust (-); `null`
    /// in paper actuation.
    pub mean_thrust_utilisation: Option<f64>,
    /// Fraction of the samples in which some thruster delivered at least
    /// [`SATURATED_UTILISATION`] of its rating (-); `null` in paper actuation.
    pub saturated_fraction: Option<f64>,
    /// Entry presets: largest absolute along-path (surge) error (m).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_path_error_m: Option<f64>,
    /// Entry presets: RMS along-path error (m).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rms_path_error_m: Option<f64>,
    /// Per redundancy group, the largest post-failure utilisation the controller's consequence
    /// analysis reported (-; an element is `null` when infinite: the thrusters left could not
    /// produce the load at all); `null` without groups or in paper actuation.
    pub max_post_failure_utilisation: Option<Vec<f64>>,
    /// Samples the statistics cover.
    pub samples: u64,
    /// Topside limit exceedances (paper §3.2.3): which limits were exceeded.
    pub exceedances: Vec<String>,
}

impl Stats {
    /// Statistics that ignore samples before `init_s`; `entry` adds the path errors.
    pub fn new(init_s: f64, entry: bool) -> Self {
        Stats {
            init_s,
            n: 0,
            max_offset_m: 0.0,
            sum_sq_offset: 0.0,
            max_heading_error_rad: 0.0,
            sum_sq_heading_error: 0.0,
            max_acc: [0.0; 3],
            max_roll_rad: 0.0,
            max_pitch_rad: 0.0,
            max_utilisation: None,
            sum_utilisation: 0.0,
            n_saturated: 0,
            max_path_error_m: 0.0,
            sum_sq_path_error: 0.0,
            alarms_seen: Vec::new(),
            max_post_failure: Vec::new(),
            entry,
        }
    }

    /// Takes one sample. Alarms are collected over the whole run, initialisation included.
    pub fn add(&mut self, s: &Sample) {
        for bit in 0..32 {
            let mask = 1u32 << bit;
            if s.alarms & mask != 0 && !self.alarms_seen.iter().any(|(m, _)| *m == mask) {
                self.alarms_seen.push((mask, s.t_s));
            }
        }
        if s.t_s < self.init_s {
            return;
        }
        self.n += 1;
        let off = s.offset_m();
        self.max_offset_m = self.max_offset_m.max(off);
        self.sum_sq_offset += off * off;
        let he = s.heading_error_rad().abs();
        self.max_heading_error_rad = self.max_heading_error_rad.max(he);
        self.sum_sq_heading_error += he * he;
        for (m, a) in self.max_acc.iter_mut().zip(s.acc) {
            *m = m.max(a.abs());
        }
        self.max_roll_rad = self.max_roll_rad.max(s.eta[3].abs());
        self.max_pitch_rad = self.max_pitch_rad.max(s.eta[4].abs());
        if let Some(u) = s.thrust_utilisation() {
            self.max_utilisation = Some(self.max_utilisation.map_or(u, |m| m.max(u)));
            self.sum_utilisation += u;
            if u >= SATURATED_UTILISATION {
                self.n_saturated += 1;
            }
        }
        if self.max_post_failure.len() < s.post_failure_utilisation.len() {
            self.max_post_failure.resize(s.post_failure_utilisation.len(), 0.0);
        }
        for (m, &u) in self.max_post_failure.iter_mut().zip(&s.post_failure_utilisation) {
            // NaN is never sent; were it, it would show rather than vanish in a max.
            *m = if u.is_nan() { u } else { m.max(u) };
        }
        let pe = s.along_path_error_m();
        self.max_path_error_m = self.max_path_error_m.max(pe.abs());
        self.sum_sq_path_error += pe * pe;
    }

    /// Alarm bits raised during the run, each with the time it first showed (s).
    pub fn alarms(&self) -> &[(u32, f64)] {
        &self.alarms_seen
    }

    /// The summary values.
    pub fn summary(&self, limits: &TopsideLimits) -> StatsSummary {
        let n = self.n.max(1) as f64;
        let deg = f64::to_degrees;
        let mut exceedances = Vec::new();
        let names = ["surge", "sway", "heave"];
        for (a, name) in self.max_acc.iter().zip(names) {
            if *a > limits.acc_ms2 {
                exceedances
                    .push(format!("{name} acceleration {a:.3} m/s² > {:.3}", limits.acc_ms2));
            }
        }
        if deg(self.max_roll_rad) > limits.roll_deg {
            exceedances.push(format!("roll {:.2}° > {}°", deg(self.max_roll_rad), limits.roll_deg));
        }
        if deg(self.max_pitch_rad) > limits.pitch_deg {
            exceedances.push(format!(
                "pitch {:.2}° > {}°",
                deg(self.max_pitch_rad),
                limits.pitch_deg
            ));
        }
        StatsSummary {
            max_offset_m: self.max_offset_m,
            rms_offset_m: (self.sum_sq_offset / n).sqrt(),
            max_heading_error_deg: deg(self.max_heading_error_rad),
            rms_heading_error_deg: deg((self.sum_sq_heading_error / n).sqrt()),
            max_surge_acc_ms2: self.max_acc[0],
            max_sway_acc_ms2: self.max_acc[1],
            max_heave_acc_ms2: self.max_acc[2],
            max_roll_deg: deg(self.max_roll_rad),
            max_pitch_deg: deg(self.max_pitch_rad),
            max_thrust_utilisation: self.max_utilisation,
            mean_thrust_utilisation: self.max_utilisation.map(|_| self.sum_utilisation / n),
            saturated_fraction: self.max_utilisation.map(|_| self.n_saturated as f64 / n),
            max_path_error_m: self.entry.then_some(self.max_path_error_m),
            rms_path_error_m: self.entry.then(|| (self.sum_sq_path_error / n).sqrt()),
            max_post_failure_utilisation: (!self.max_post_failure.is_empty())
                .then(|| self.max_post_failure.clone()),
            samples: self.n,
            exceedances,
        }
    }
}

/// Nearest-rank percentile of `values` (sorted in place), `p` in [0, 100]; `None` if empty.
pub fn percentile(values: &mut [f64], p: f64) -> Option<f64> {
    if values.is_empty() {
        return None;
    }
    values.sort_by(f64::total_cmp);
    let rank = ((p / 100.0) * values.len() as f64).ceil() as usize;
    Some(values[rank.clamp(1, values.len()) - 1])
}

/// Frames lost on one direction of the link, by cause.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct DirectionDrops {
    /// Lost on their own by the link's random drops (`--drop`).
    pub random: u64,
    /// Lost in bursts (`--burst-*`).
    pub burst: u64,
    /// Lost to a `link-loss` fault: the messages the plant did not send, or took in and
    /// discarded, while the link was down.
    pub link_loss: u64,
    /// All of them.
    pub total: u64,
}

impl DirectionDrops {
    /// The counts of one direction; the total is their sum.
    pub fn new(random: u64, burst: u64, link_loss: u64) -> Self {
        DirectionDrops { random, burst, link_loss, total: random + burst + link_loss }
    }
}

/// Frames the links lost, per direction (`frames_dropped` in `summary.json`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct FramesDropped {
    /// The sensor path: sensor samples, thruster feedback, heartbeats.
    pub plant_to_controller: DirectionDrops,
    /// The command path: commands, heartbeats.
    pub controller_to_plant: DirectionDrops,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(t: f64, north: f64, heading: f64) -> Sample {
        Sample {
            t_s: t,
            eta: [north, 0.0, 0.0, 0.0, 0.0, heading],
            path_dir: [1.0, 0.0],
            ..Default::default()
        }
    }

    #[test]
    fn statistics_skip_the_initialisation_and_are_correct() {
        let mut st = Stats::new(10.0, true);
        st.add(&sample(0.0, 100.0, 1.0)); // ignored: initialisation
        st.add(&sample(10.0, 3.0, 0.0));
        st.add(&sample(11.0, -4.0, 0.0));
        let s = st.summary(&TopsideLimits::default());
        assert_eq!(s.samples, 2);
        assert_eq!(s.max_offset_m, 4.0);
        assert!((s.rms_offset_m - (12.5f64).sqrt()).abs() < 1e-12);
        assert_eq!(s.max_path_error_m, Some(4.0));
        assert_eq!(s.max_heading_error_deg, 0.0);
        assert_eq!(s.max_thrust_utilisation, None);
        assert_eq!(s.saturated_fraction, None);
    }

    #[test]
    fn utilisation_and_saturation() {
        let mut st = Stats::new(0.0, false);
        let rec = |thrust_n: f64| ThrusterRecord { thrust_n, rated_n: 100.0, ..Default::default() };
        for (k, pair) in
            [[10.0, -50.0], [100.0, 20.0], [-30.0, 99.5], [0.0, 0.0]].iter().enumerate()
        {
            let mut s = sample(k as f64, 0.0, 0.0);
            s.thrusters = pair.iter().map(|&t| rec(t)).collect();
            st.add(&s);
        }
        let s = st.summary(&TopsideLimits::default());
        assert_eq!(s.max_thrust_utilisation, Some(1.0));
        assert!(
            (s.mean_thrust_utilisation.unwrap() - (0.5 + 1.0 + 0.995 + 0.0) / 4.0).abs() < 1e-12
        );
        assert_eq!(s.saturated_fraction, Some(0.5));
    }

    #[test]
    fn heading_error_wraps() {
        let mut s = sample(0.0, 0.0, std::f64::consts::PI - 0.01);
        s.reference[2] = -std::f64::consts::PI + 0.01;
        assert!((s.heading_error_rad() + 0.02).abs() < 1e-12);
        assert_eq!(wrap_pi(std::f64::consts::PI), std::f64::consts::PI);
        assert_eq!(wrap_pi(-std::f64::consts::PI), std::f64::consts::PI);
    }

    #[test]
    fn exceedances_are_marked() {
        let mut st = Stats::new(0.0, false);
        let mut s = sample(1.0, 0.0, 0.0);
        s.acc = [0.0, 1.2, 0.0];
        s.eta[3] = 6f64.to_radians();
        st.add(&s);
        let sum = st.summary(&TopsideLimits::default());
        assert_eq!(sum.exceedances.len(), 2, "{:?}", sum.exceedances);
        assert!(sum.exceedances[0].starts_with("sway"));
        assert!(sum.max_path_error_m.is_none());
    }

    #[test]
    fn percentiles() {
        let mut v: Vec<f64> = (1..=100).map(f64::from).collect();
        assert_eq!(percentile(&mut v, 50.0), Some(50.0));
        assert_eq!(percentile(&mut v, 99.0), Some(99.0));
        assert_eq!(percentile(&mut v, 100.0), Some(100.0));
        assert_eq!(percentile(&mut [], 50.0), None);
    }

    #[test]
    fn alarms_keep_first_time() {
        let mut st = Stats::new(100.0, false);
        let mut s = sample(5.0, 0.0, 0.0);
        s.alarms = 0b101;
        st.add(&s);
        s.t_s = 6.0;
        s.alarms = 0b111;
        st.add(&s);
        assert_eq!(st.alarms(), &[(1, 5.0), (4, 5.0), (2, 6.0)]);
    }
}
