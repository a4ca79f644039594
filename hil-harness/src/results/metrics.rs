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
    /// Body-frame linear accelerations at the CoG: surge, sway, heave (m/s²), the plant's ν̇,
    /// without gravity.
    pub acc: [f64; 3],
    /// What an accelerometer at the run's measurement point feels ([`felt_acceleration`]):
    /// surge, sway, heave (m/s²), gravity's component included.
    pub acc_point: [f64; 3],
    /// The ideal reference: north, east (m), heading (rad): the set point, or the point moving
    /// along the entry path at the path's speed from its start.
    pub reference: [f64; 3],
    /// The reference model's position (north, east, m): the controller's own reference model
    /// (trapezoidal speed profile) run on the path as the plant sends it; the set point in
    /// standby.
    pub model_reference: [f64; 2],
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

    /// [`Sample::along_path_error_m`] against the reference model the controller tracks (m).
    pub fn along_model_path_error_m(&self) -> f64 {
        (self.eta[0] - self.model_reference[0]) * self.path_dir[0]
            + (self.eta[1] - self.model_reference[1]) * self.path_dir[1]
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

/// What an accelerometer fixed to the hull at `r` feels (m/s², body axes: x forward, y
/// starboard, z down), from the plant's state at the CoG: `acc_cog` = ν̇ (linear m/s², angular
/// rad/s²), `nu` (angular rates in 3..6, rad/s), `eta` (roll and pitch in 3, 4, rad), `r` the
/// point from the CoG (m, body axes).
///
/// The point's acceleration is the rigid-body one, `a = a_O + α × r + ω × (ω × r)` with `a_O`
/// the plant's ν̇ at the CoG (the plant's linear equations of motion carry no ω × v term, so
/// neither does this). An accelerometer reads the specific force `a − g_b`, gravity in body axes
/// being `g_b = g (−sin θ, cos θ sin φ, cos θ cos φ)`; this returns that reading less its value
/// at rest on an even keel, `(0, 0, −g)`:
///
/// `f = (a_x + g sin θ, a_y − g cos θ sin φ, a_z + g (1 − cos θ cos φ))`.
///
/// So a roll to starboard (φ > 0) reads as a push to port, and at the top of a roll oscillation
/// the lever arm's tangential acceleration and gravity's component add: for a pure roll about
/// the CoG, a point `h` above it reads `h φ̈ − g sin φ` in sway, the sum in magnitude of the
/// two (the transverse acceleration of cargo-securing rules, `h φ̈ + g sin φ`).
pub fn felt_acceleration(
    acc_cog: &[f64; 6],
    nu: &[f64; 6],
    eta: &[f64; 6],
    r: &[f64; 3],
) -> [f64; 3] {
    let cross = |a: [f64; 3], b: [f64; 3]| {
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    };
    let alpha = [acc_cog[3], acc_cog[4], acc_cog[5]];
    let omega = [nu[3], nu[4], nu[5]];
    let tangential = cross(alpha, *r);
    let centripetal = cross(omega, cross(omega, *r));
    let (phi, theta) = (eta[3], eta[4]);
    let gravity =
        [-G_MPS2 * theta.sin(), G_MPS2 * theta.cos() * phi.sin(), G_MPS2 * theta.cos() * phi.cos()];
    let rest = [0.0, 0.0, G_MPS2];
    std::array::from_fn(|i| acc_cog[i] + tangential[i] + centripetal[i] - gravity[i] + rest[i])
}

/// A running maximum of |x| and sum of x² (for the RMS).
#[derive(Debug, Clone, Copy, Default)]
struct AbsRms {
    max: f64,
    sum_sq: f64,
}

impl AbsRms {
    fn add(&mut self, x: f64) {
        self.max = self.max.max(x.abs());
        self.sum_sq += x * x;
    }

    fn rms(&self, n: f64) -> f64 {
        (self.sum_sq / n).sqrt()
    }
}

/// Running maxima and sums over the samples after the initialisation period.
#[derive(Debug, Clone)]
pub struct Stats {
    init_s: f64,
    n: u64,
    offset: AbsRms,
    heading_error: AbsRms,
    max_acc: [f64; 3],
    max_acc_point: [f64; 3],
    max_roll_rad: f64,
    max_pitch_rad: f64,
    max_utilisation: Option<f64>,
    sum_utilisation: f64,
    n_saturated: u64,
    path_error: AbsRms,
    model_path_error: AbsRms,
    tau: [AbsRms; 3],
    installed_thrust_n: f64,
    n_tau_above_installed: u64,
    /// The horizontal error (north, east) of every sample, for the low/wave-frequency split.
    error_ne: Vec<[f64; 2]>,
    sample_period_s: f64,
    alarms_seen: Vec<(u32, f64)>,
    max_post_failure: Vec<f64>,
    entry: bool,
}

/// What the statistics of a run need to know of it besides its samples.
#[derive(Debug, Clone, Copy)]
pub struct StatsConfig {
    /// Samples before this time (s) are left out.
    pub init_s: f64,
    /// An entry run: the path errors are recorded.
    pub entry: bool,
    /// The sum of the vessel's thrusters' rated thrusts (N), against which the demanded
    /// horizontal force is compared; 0 for a vessel without thrusters.
    pub installed_thrust_n: f64,
    /// The interval of the samples (s), for the low-pass filter of the offset.
    pub sample_period_s: f64,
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

/// A number of the statistics read back from a `summary.json`: `null` (how `serde_json` writes
/// NaN, the value of an empty statistic) is NaN again.
fn nan_if_null<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

/// The statistics of a run, as `summary.json` holds them (units in the names, angles in degrees).
///
/// A run whose plant diverged has empty statistics: every number NaN (`null` in `summary.json`,
/// an empty cell in `summary.csv`), every optional one `null`, no exceedances; `diverged` says
/// so. What the plant did before it diverged is in `timeseries.csv`, but it is no statistic of
/// the scenario.
#[derive(Debug, Clone, Serialize, PartialEq, Deserialize)]
pub struct StatsSummary {
    /// The plant diverged: every statistic below is empty.
    #[serde(default)]
    pub diverged: bool,
    /// Largest horizontal offset from the reference (m).
    #[serde(deserialize_with = "nan_if_null")]
    pub max_offset_m: f64,
    /// RMS of the offset (m).
    #[serde(deserialize_with = "nan_if_null")]
    pub rms_offset_m: f64,
    /// The offset's low-frequency part ([`crate::results::filter`]): largest (m).
    #[serde(deserialize_with = "nan_if_null")]
    pub max_lf_offset_m: f64,
    /// The offset's low-frequency part: RMS (m).
    #[serde(deserialize_with = "nan_if_null")]
    pub rms_lf_offset_m: f64,
    /// The offset's wave-frequency part (the rest): largest (m).
    #[serde(deserialize_with = "nan_if_null")]
    pub max_wf_offset_m: f64,
    /// The offset's wave-frequency part: RMS (m).
    #[serde(deserialize_with = "nan_if_null")]
    pub rms_wf_offset_m: f64,
    /// Largest absolute heading error (deg).
    #[serde(deserialize_with = "nan_if_null")]
    pub max_heading_error_deg: f64,
    /// RMS heading error (deg).
    #[serde(deserialize_with = "nan_if_null")]
    pub rms_heading_error_deg: f64,
    /// Largest absolute surge acceleration at the CoG (ν̇, m/s²).
    #[serde(deserialize_with = "nan_if_null")]
    pub max_surge_acc_ms2: f64,
    /// Largest absolute sway acceleration at the CoG (ν̇, m/s²).
    #[serde(deserialize_with = "nan_if_null")]
    pub max_sway_acc_ms2: f64,
    /// Largest absolute heave acceleration at the CoG (ν̇, m/s²).
    #[serde(deserialize_with = "nan_if_null")]
    pub max_heave_acc_ms2: f64,
    /// Largest absolute surge acceleration an accelerometer at the measurement point feels,
    /// gravity's component included ([`felt_acceleration`], m/s²).
    #[serde(deserialize_with = "nan_if_null")]
    pub max_point_surge_acc_ms2: f64,
    /// The same in sway (m/s²).
    #[serde(deserialize_with = "nan_if_null")]
    pub max_point_sway_acc_ms2: f64,
    /// The same in heave, less the 1 g at rest (m/s²).
    #[serde(deserialize_with = "nan_if_null")]
    pub max_point_heave_acc_ms2: f64,
    /// Largest absolute roll (deg).
    #[serde(deserialize_with = "nan_if_null")]
    pub max_roll_deg: f64,
    /// Largest absolute pitch (deg).
    #[serde(deserialize_with = "nan_if_null")]
    pub max_pitch_deg: f64,
    /// Largest delivered/rated thrust of any thruster (-); `null` in paper actuation.
    pub max_thrust_utilisation: Option<f64>,
    /// Mean over the samples of the most loaded thruster's delivered/rated thrust (-); `null`
    /// in paper actuation.
    pub mean_thrust_utilisation: Option<f64>,
    /// Fraction of the samples in which some thruster delivered at least
    /// [`SATURATED_UTILISATION`] of its rating (-); `null` in paper actuation.
    pub saturated_fraction: Option<f64>,
    /// Largest absolute τ the controller demanded: X (N), Y (N), N (N·m).
    #[serde(default = "nan3", deserialize_with = "nan3_if_null")]
    pub max_abs_tau: [f64; 3],
    /// RMS of the demanded τ: X (N), Y (N), N (N·m).
    #[serde(default = "nan3", deserialize_with = "nan3_if_null")]
    pub rms_tau: [f64; 3],
    /// The vessel's installed thrust: the sum of its thrusters' ratings (N).
    #[serde(default, deserialize_with = "nan_if_null")]
    pub installed_thrust_n: f64,
    /// Fraction of the samples in which the demanded horizontal force |(X, Y)| exceeded the
    /// installed thrust (-): a demand no allocation could meet. `null` without thrusters.
    pub tau_above_installed_fraction: Option<f64>,
    /// Entry presets: largest absolute along-path (surge) error against the ideal path (m).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_path_error_m: Option<f64>,
    /// Entry presets: RMS along-path error against the ideal path (m).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rms_path_error_m: Option<f64>,
    /// Entry presets: largest absolute along-path error against the reference model the
    /// controller tracks (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_model_path_error_m: Option<f64>,
    /// Entry presets: RMS along-path error against the reference model (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rms_model_path_error_m: Option<f64>,
    /// Per redundancy group, the largest post-failure utilisation the controller's consequence
    /// analysis reported (-; an element is `null` when infinite: the thrusters left could not
    /// produce the load at all); `null` without groups or in paper actuation.
    pub max_post_failure_utilisation: Option<Vec<f64>>,
    /// Samples the statistics cover.
    pub samples: u64,
    /// Topside limit exceedances (paper §3.2.3), judged at the measurement point: which limits
    /// were exceeded.
    pub exceedances: Vec<String>,
}

fn nan3() -> [f64; 3] {
    [f64::NAN; 3]
}

fn nan3_if_null<'de, D: serde::Deserializer<'de>>(d: D) -> Result<[f64; 3], D::Error> {
    let v = <[Option<f64>; 3]>::deserialize(d)?;
    Ok(v.map(|x| x.unwrap_or(f64::NAN)))
}

impl StatsSummary {
    /// Empties the statistics of a run whose plant diverged: see [`StatsSummary`].
    fn emptied(self) -> StatsSummary {
        let nan = f64::NAN;
        StatsSummary {
            diverged: true,
            max_offset_m: nan,
            rms_offset_m: nan,
            max_lf_offset_m: nan,
            rms_lf_offset_m: nan,
            max_wf_offset_m: nan,
            rms_wf_offset_m: nan,
            max_heading_error_deg: nan,
            rms_heading_error_deg: nan,
            max_surge_acc_ms2: nan,
            max_sway_acc_ms2: nan,
            max_heave_acc_ms2: nan,
            max_point_surge_acc_ms2: nan,
            max_point_sway_acc_ms2: nan,
            max_point_heave_acc_ms2: nan,
            max_roll_deg: nan,
            max_pitch_deg: nan,
            max_thrust_utilisation: None,
            mean_thrust_utilisation: None,
            saturated_fraction: None,
            max_abs_tau: [nan; 3],
            rms_tau: [nan; 3],
            installed_thrust_n: self.installed_thrust_n,
            tau_above_installed_fraction: None,
            max_path_error_m: self.max_path_error_m.map(|_| nan),
            rms_path_error_m: self.rms_path_error_m.map(|_| nan),
            max_model_path_error_m: self.max_model_path_error_m.map(|_| nan),
            rms_model_path_error_m: self.rms_model_path_error_m.map(|_| nan),
            max_post_failure_utilisation: None,
            samples: self.samples,
            exceedances: Vec::new(),
        }
    }
}

impl Stats {
    /// Statistics of a run of `c`.
    pub fn new(c: StatsConfig) -> Self {
        Stats {
            init_s: c.init_s,
            n: 0,
            offset: AbsRms::default(),
            heading_error: AbsRms::default(),
            max_acc: [0.0; 3],
            max_acc_point: [0.0; 3],
            max_roll_rad: 0.0,
            max_pitch_rad: 0.0,
            max_utilisation: None,
            sum_utilisation: 0.0,
            n_saturated: 0,
            path_error: AbsRms::default(),
            model_path_error: AbsRms::default(),
            tau: [AbsRms::default(); 3],
            installed_thrust_n: c.installed_thrust_n,
            n_tau_above_installed: 0,
            error_ne: Vec::new(),
            sample_period_s: c.sample_period_s,
            alarms_seen: Vec::new(),
            max_post_failure: Vec::new(),
            entry: c.entry,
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
        self.offset.add(s.offset_m());
        self.error_ne.push([s.eta[0] - s.reference[0], s.eta[1] - s.reference[1]]);
        self.heading_error.add(s.heading_error_rad());
        for (m, a) in self.max_acc.iter_mut().zip(s.acc) {
            *m = m.max(a.abs());
        }
        for (m, a) in self.max_acc_point.iter_mut().zip(s.acc_point) {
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
        for (acc, &t) in self.tau.iter_mut().zip(&s.tau) {
            acc.add(t);
        }
        if s.tau[0].hypot(s.tau[1]) > self.installed_thrust_n {
            self.n_tau_above_installed += 1;
        }
        if self.max_post_failure.len() < s.post_failure_utilisation.len() {
            self.max_post_failure.resize(s.post_failure_utilisation.len(), 0.0);
        }
        for (m, &u) in self.max_post_failure.iter_mut().zip(&s.post_failure_utilisation) {
            // NaN is never sent; were it, it would show rather than vanish in a max.
            *m = if u.is_nan() { u } else { m.max(u) };
        }
        self.path_error.add(s.along_path_error_m());
        self.model_path_error.add(s.along_model_path_error_m());
    }

    /// Alarm bits raised during the run, each with the time it first showed (s).
    pub fn alarms(&self) -> &[(u32, f64)] {
        &self.alarms_seen
    }

    /// The summary values, judged against `limits`; empty ([`StatsSummary`]) when the plant
    /// `diverged`.
    pub fn summary(&self, limits: &TopsideLimits, diverged: bool) -> StatsSummary {
        let n = self.n.max(1) as f64;
        let deg = f64::to_degrees;
        let mut exceedances = Vec::new();
        let names = ["surge", "sway", "heave"];
        for (a, name) in self.max_acc_point.iter().zip(names) {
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
        let split = crate::results::filter::split_offset(&self.error_ne, self.sample_period_s);
        let has_thrusters = self.installed_thrust_n > 0.0;
        let s = StatsSummary {
            diverged: false,
            max_offset_m: self.offset.max,
            rms_offset_m: self.offset.rms(n),
            max_lf_offset_m: split.max_lf_m,
            rms_lf_offset_m: split.rms_lf_m,
            max_wf_offset_m: split.max_wf_m,
            rms_wf_offset_m: split.rms_wf_m,
            max_heading_error_deg: deg(self.heading_error.max),
            rms_heading_error_deg: deg(self.heading_error.rms(n)),
            max_surge_acc_ms2: self.max_acc[0],
            max_sway_acc_ms2: self.max_acc[1],
            max_heave_acc_ms2: self.max_acc[2],
            max_point_surge_acc_ms2: self.max_acc_point[0],
            max_point_sway_acc_ms2: self.max_acc_point[1],
            max_point_heave_acc_ms2: self.max_acc_point[2],
            max_roll_deg: deg(self.max_roll_rad),
            max_pitch_deg: deg(self.max_pitch_rad),
            max_thrust_utilisation: self.max_utilisation,
            mean_thrust_utilisation: self.max_utilisation.map(|_| self.sum_utilisation / n),
            saturated_fraction: self.max_utilisation.map(|_| self.n_saturated as f64 / n),
            max_abs_tau: self.tau.map(|t| t.max),
            rms_tau: self.tau.map(|t| t.rms(n)),
            installed_thrust_n: self.installed_thrust_n,
            tau_above_installed_fraction: has_thrusters
                .then(|| self.n_tau_above_installed as f64 / n),
            max_path_error_m: self.entry.then_some(self.path_error.max),
            rms_path_error_m: self.entry.then(|| self.path_error.rms(n)),
            max_model_path_error_m: self.entry.then_some(self.model_path_error.max),
            rms_model_path_error_m: self.entry.then(|| self.model_path_error.rms(n)),
            max_post_failure_utilisation: (!self.max_post_failure.is_empty())
                .then(|| self.max_post_failure.clone()),
            samples: self.n,
            exceedances,
        };
        if diverged { s.emptied() } else { s }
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

    fn config(init_s: f64, entry: bool) -> StatsConfig {
        StatsConfig { init_s, entry, installed_thrust_n: 0.0, sample_period_s: 1.0 }
    }

    #[test]
    fn statistics_skip_the_initialisation_and_are_correct() {
        let mut st = Stats::new(config(10.0, true));
        st.add(&sample(0.0, 100.0, 1.0)); // ignored: initialisation
        st.add(&sample(10.0, 3.0, 0.0));
        st.add(&sample(11.0, -4.0, 0.0));
        let s = st.summary(&TopsideLimits::default(), false);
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
        let mut st = Stats::new(config(0.0, false));
        let rec = |thrust_n: f64| ThrusterRecord { thrust_n, rated_n: 100.0, ..Default::default() };
        for (k, pair) in
            [[10.0, -50.0], [100.0, 20.0], [-30.0, 99.5], [0.0, 0.0]].iter().enumerate()
        {
            let mut s = sample(k as f64, 0.0, 0.0);
            s.thrusters = pair.iter().map(|&t| rec(t)).collect();
            st.add(&s);
        }
        let s = st.summary(&TopsideLimits::default(), false);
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
        let mut st = Stats::new(config(0.0, false));
        let mut s = sample(1.0, 0.0, 0.0);
        s.acc = [0.0, 1.2, 0.0];
        s.acc_point = [0.0, 1.2, 0.0];
        s.eta[3] = 6f64.to_radians();
        st.add(&s);
        let sum = st.summary(&TopsideLimits::default(), false);
        assert_eq!(sum.exceedances.len(), 2, "{:?}", sum.exceedances);
        assert!(sum.exceedances[0].starts_with("sway"));
        assert!(sum.max_path_error_m.is_none());
    }

    /// A pure rigid roll about the CoG, φ = A sin ωt, felt at a point h above the CoG and d
    /// forward of it, against the closed form: sway `h φ̈ − g sin φ` (lever arm × angular
    /// acceleration and gravity's component, in phase: at the roll's extreme their magnitudes
    /// add to `h A ω² + g sin A`), heave `h p² + g (1 − cos φ)` (centripetal towards the roll
    /// axis, and gravity leaving the body z axis), surge 0 (the forward lever arm of a roll
    /// moves nothing).
    #[test]
    fn the_topside_acceleration_of_a_pure_roll_is_the_closed_form() {
        let (amp, omega, h, d) = (5f64.to_radians(), std::f64::consts::TAU / 17.6, 31.98, 33.58);
        let r = [d, 0.0, -h];
        let mut largest_sway = 0.0f64;
        for k in 0..=1760 {
            let t = k as f64 * 0.01;
            let phi = amp * (omega * t).sin();
            let p = amp * omega * (omega * t).cos();
            let p_dot = -amp * omega * omega * (omega * t).sin();
            let f = felt_acceleration(
                &[0.0, 0.0, 0.0, p_dot, 0.0, 0.0],
                &[0.0, 0.0, 0.0, p, 0.0, 0.0],
                &[0.0, 0.0, 0.0, phi, 0.0, 0.0],
                &r,
            );
            let sway = h * p_dot - G_MPS2 * phi.sin();
            let heave = h * p * p + G_MPS2 * (1.0 - phi.cos());
            assert!((f[1] - sway).abs() < 1e-12, "t = {t}: {} against {sway}", f[1]);
            assert!((f[2] - heave).abs() < 1e-12, "t = {t}: {} against {heave}", f[2]);
            assert!(f[0].abs() < 1e-12, "t = {t}: surge {}", f[0]);
            largest_sway = largest_sway.max(f[1].abs());
        }
        // t = T/4 is on the grid: the extreme of the roll.
        let closed = h * amp * omega * omega + G_MPS2 * amp.sin();
        assert!((largest_sway - closed).abs() < 1e-9, "{largest_sway} against {closed}");
        // At the CoG only gravity's component is felt.
        let at_cog =
            felt_acceleration(&[0.0; 6], &[0.0; 6], &[0.0, 0.0, 0.0, amp, 0.0, 0.0], &[0.0; 3]);
        assert!((at_cog[1] + G_MPS2 * amp.sin()).abs() < 1e-12);
        // Bow up (θ > 0): gravity has a component −g sin θ along x (aft); the accelerometer
        // reads the support holding its mass against it, +g sin θ.
        let pitched =
            felt_acceleration(&[0.0; 6], &[0.0; 6], &[0.0, 0.0, 0.0, 0.0, 0.02, 0.0], &[0.0; 3]);
        assert!((pitched[0] - G_MPS2 * 0.02f64.sin()).abs() < 1e-12);
    }

    #[test]
    fn tau_statistics_and_the_installed_thrust() {
        let mut st = Stats::new(StatsConfig { installed_thrust_n: 5.0, ..config(0.0, false) });
        for (k, tau) in [[3.0, 4.0, 10.0], [-6.0, 0.0, -20.0], [0.0, 1.0, 0.0], [4.0, 3.1, 0.0]]
            .iter()
            .enumerate()
        {
            let mut s = sample(k as f64, 0.0, 0.0);
            s.tau = *tau;
            st.add(&s);
        }
        let s = st.summary(&TopsideLimits::default(), false);
        assert_eq!(s.max_abs_tau, [6.0, 4.0, 20.0]);
        assert!((s.rms_tau[0] - ((9.0 + 36.0 + 16.0) / 4.0f64).sqrt()).abs() < 1e-12);
        // |(3, 4)| = 5 is not above 5; 6 and |(4, 3.1)| are.
        assert_eq!(s.tau_above_installed_fraction, Some(0.5));
        assert_eq!(s.installed_thrust_n, 5.0);
        let none = Stats::new(config(0.0, false)).summary(&TopsideLimits::default(), false);
        assert_eq!(none.tau_above_installed_fraction, None);
    }

    /// A diverged run's statistics are empty (NaN, written `null`, read back NaN), flagged, and
    /// carry no exceedance; never the zeros of an empty window.
    #[test]
    fn a_diverged_run_has_empty_statistics() {
        let mut st = Stats::new(config(0.0, true));
        let mut s = sample(1.0, 3.0, 0.0);
        s.acc_point = [0.0, 2.0, 0.0];
        st.add(&s);
        let d = st.summary(&TopsideLimits::default(), true);
        assert!(d.diverged);
        assert!(d.max_offset_m.is_nan() && d.rms_offset_m.is_nan() && d.max_roll_deg.is_nan());
        assert!(d.max_point_sway_acc_ms2.is_nan() && d.max_lf_offset_m.is_nan());
        assert!(d.max_abs_tau.iter().all(|x| x.is_nan()));
        assert!(d.max_path_error_m.is_some_and(f64::is_nan));
        assert!(d.exceedances.is_empty() && d.tau_above_installed_fraction.is_none());
        let json = serde_json::to_string(&d).unwrap();
        assert!(json.contains("\"max_offset_m\":null"), "{json}");
        assert!(json.contains("\"diverged\":true"), "{json}");
        let back: StatsSummary = serde_json::from_str(&json).unwrap();
        assert!(back.diverged && back.max_offset_m.is_nan() && back.max_abs_tau[1].is_nan());
        let held = st.summary(&TopsideLimits::default(), false);
        assert!(!held.diverged && held.max_offset_m == 3.0 && held.exceedances.len() == 1);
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
        let mut st = Stats::new(config(100.0, false));
        let mut s = sample(5.0, 0.0, 0.0);
        s.alarms = 0b101;
        st.add(&s);
        s.t_s = 6.0;
        s.alarms = 0b111;
        st.add(&s);
        assert_eq!(st.alarms(), &[(1, 5.0), (4, 5.0), (2, 6.0)]);
    }
}
