//! Scenarios: everything one run needs besides the data files, fully resolved ([`Scenario`]
//! and its parts). The paper's presets are in [`presets`]; the partial layers laid over a preset
//! (the TOML file, and the command-line flags) and the TOML schema are in [`file`](mod@file).
//!
//! Resolution order: preset defaults, then the TOML file (`--scenario`), then individual flags.
//! Angles are in degrees here (the user boundary) and converted to radians once, where the plant and
//! controller are configured.

pub mod file;
pub mod presets;

use serde::{Deserialize, Serialize};

use crate::dp::faults::FaultSpec;
use crate::dp::sensor_noise::SensorNoise;
use crate::dp::vessel::Vessel;
use crate::engine::impair::ImpairConfig;

/// The paper's scenarios.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum Preset {
    /// Standby at the jacket (Table 4): hold position and heading.
    Standby,
    /// Bow entry (Table 6, Table 3 mass): 80 m bow first into the jacket.
    EntryBow,
    /// Stern entry (Table 6, Table 5 mass): 80 m stern first, the slot straddling the jacket.
    EntryStern,
}

impl Preset {
    /// The loading condition of this preset on the vessel `v`; `None` for an entry preset the
    /// vessel has no loading condition for (it runs standby only).
    pub fn loading_name(self, v: &Vessel) -> Option<&str> {
        match self {
            Preset::Standby => Some(&v.loading.standby),
            Preset::EntryBow => v.loading.entry_bow.as_deref(),
            Preset::EntryStern => v.loading.entry_stern.as_deref(),
        }
    }

    /// The vessel file's `[loading]` key of this preset.
    pub fn loading_key(self) -> &'static str {
        match self {
            Preset::Standby => "standby",
            Preset::EntryBow => "entry_bow",
            Preset::EntryStern => "entry_stern",
        }
    }

    /// The name used on the command line and in the outputs.
    pub fn name(self) -> &'static str {
        match self {
            Preset::Standby => "standby",
            Preset::EntryBow => "entry-bow",
            Preset::EntryStern => "entry-stern",
        }
    }

    /// Whether the preset moves the barge along the entry path.
    pub fn is_entry(self) -> bool {
        !matches!(self, Preset::Standby)
    }
}

/// The control law.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum Law {
    /// The observer-based robust controller (docs/MODEL.md §5.1).
    Obrc,
    /// The PID controller (docs/MODEL.md §5.2).
    Pid,
}

impl Law {
    /// The name used on the command line and in the outputs.
    pub fn name(self) -> &'static str {
        match self {
            Law::Obrc => "obrc",
            Law::Pid => "pid",
        }
    }
}

/// How the controller's output reaches the hull.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum Actuation {
    /// τ applied directly to the hull, as the paper did.
    Paper,
    /// Thrust allocation to the thruster models of the plant.
    Thrusters,
}

/// Which position the control law sees.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum Estimator {
    /// The raw measurement, as the paper.
    Passthrough,
    /// The nonlinear passive observer (wave filter) of Fossen & Strand (1999).
    PassiveObserver,
}

/// Environment: waves, wind and current, collinear by default as in the paper.
///
/// Every heading is the direction the load *goes* relative to the barge's initial heading, in
/// the WAMIT convention of the hydrodynamic database ([`plant::env::direction`]): 0° following
/// (going the way the bow points), 90° beam from starboard to port, 180° head, 270° beam from
/// port to starboard. In the earth frame (NED) a heading β goes towards ψ₀ − β.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Environment {
    /// Wave propagation heading β (deg; 0 following, 90 beam from starboard, 180 head sea).
    pub heading_deg: f64,
    /// Heading the wind blows towards (deg, the convention of `heading_deg`); `None`: the
    /// waves' heading.
    pub wind_heading_deg: Option<f64>,
    /// Heading the current sets towards (deg, the convention of `heading_deg`); `None`: the
    /// waves' heading.
    pub current_heading_deg: Option<f64>,
    /// Exponent α of the power-law wind profile `U(z) = U10 (z/10 m)^α` ([`plant::env::wind`]);
    /// 0.12 is DNV-RP-C205's open sea with waves, 0 a uniform wind.
    pub wind_profile_exponent: f64,
    /// Significant wave height (m).
    pub hs_m: f64,
    /// Peak period (s).
    pub tp_s: f64,
    /// JONSWAP peak enhancement factor (-); the paper uses 1.4.
    pub gamma: f64,
    /// Mean wind speed (m/s), 10-minute mean at 10 m above the water.
    pub wind_ms: f64,
    /// Current speed (m/s), uniform over the draft.
    pub current_ms: f64,
    /// Number of first-order wave components.
    pub wave_components: usize,
    /// Whether gusts are added to the mean wind: the NPD (Frøya) spectrum at 10 m for the mean
    /// speed `wind_ms` ([`plant::env::wind`]), longitudinal, the same at every point of the barge,
    /// on the gust substream of the seed ([`crate::dp::setup::STREAM_GUSTS`]).
    pub wind_gusts: bool,
    /// Number of harmonic components of the gusts (≥ 1; used when `wind_gusts`).
    pub wind_gust_components: usize,
}

impl Environment {
    /// The wind's heading (deg): its own, or the waves'.
    pub fn wind_heading_deg(&self) -> f64 {
        self.wind_heading_deg.unwrap_or(self.heading_deg)
    }

    /// The current's heading (deg): its own, or the waves'.
    pub fn current_heading_deg(&self) -> f64 {
        self.current_heading_deg.unwrap_or(self.heading_deg)
    }
}

/// Fixed time steps.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Timing {
    /// Controller period h_c (s).
    pub controller_period_s: f64,
    /// Plant integration step h_p (s); divides h_c.
    pub plant_step_s: f64,
    /// Offset of the controller's periods against the plant's sampling (ms), in `[0, h_c)`:
    /// real-time runs only ([`crate::engine::run::LoopConfig::controller_phase_us`]).
    #[serde(default)]
    pub controller_phase_ms: f64,
}

/// Link impairments between plant and controller (docs/MODEL.md §7): one full
/// [`ImpairConfig`] per direction. The `[link]` shortcuts and the `--sensor-delay-ms`,
/// `--command-delay-ms`, `--jitter-ms` and `--drop` flags set fields of these.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LinkSpec {
    /// Plant → controller.
    pub sensor: ImpairConfig,
    /// Controller → plant.
    pub command: ImpairConfig,
}

impl LinkSpec {
    /// The sensor path's impairments.
    pub fn sensor_impairment(&self) -> ImpairConfig {
        self.sensor.clone()
    }

    /// The command path's impairments.
    pub fn command_impairment(&self) -> ImpairConfig {
        self.command.clone()
    }

    fn set_sensor_delay_ms(&mut self, ms: f64) {
        self.sensor.latency_us = ms_to_us(ms);
    }

    fn set_command_delay_ms(&mut self, ms: f64) {
        self.command.latency_us = ms_to_us(ms);
    }

    fn set_jitter_ms(&mut self, ms: f64) {
        self.sensor.jitter_us = ms_to_us(ms);
        self.command.jitter_us = ms_to_us(ms);
    }

    fn set_drop(&mut self, p: f64) {
        self.sensor.drop_prob = p;
        self.command.drop_prob = p;
    }
}

/// Milliseconds (validated finite and ≥ 0) to whole microseconds.
fn ms_to_us(ms: f64) -> u64 {
    (ms * 1000.0).round().max(0.0) as u64
}

/// The entry path (docs/MODEL.md §6): a straight line along the barge's x axis.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PathSpec {
    /// Time the barge starts moving (s).
    pub start_s: f64,
    /// Length of the path (m).
    pub length_m: f64,
    /// Speed along the path (m/s).
    pub speed_mps: f64,
}

/// The documented OBRC extensions of docs/MODEL.md §5.1 (stiffness weight Λ, cap on ρ1, integral
/// disturbance estimate). [`ObrcTuning::paper`] is the paper's law: Λ = I, no cap, no estimate.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObrcTuning {
    /// Diagonal of the stiffness weight Λ (s⁻²): surge, sway, yaw. The law's position
    /// stiffness is M·Λ, so Λ = ω_n² of each axis; the paper's law has Λ = I (ω_n = 1 rad/s).
    pub stiffness_weight: [f64; 3],
    /// Cap on ρ1 (s⁻¹); `None` (the paper) leaves it uncapped.
    pub rho1_max_per_s: Option<f64>,
    /// Gain k_b of the integral disturbance estimate per axis (s⁻³); `None` (the paper): off.
    pub disturbance_gain_per_s3: Option<[f64; 3]>,
}

impl ObrcTuning {
    /// The paper's law.
    pub fn paper() -> Self {
        ObrcTuning {
            stiffness_weight: [1.0; 3],
            rho1_max_per_s: None,
            disturbance_gain_per_s3: None,
        }
    }

    /// Whether this is the paper's law.
    pub fn is_paper(&self) -> bool {
        *self == Self::paper()
    }
}

/// A fully resolved scenario: everything one run needs besides the data files. Its serialised
/// form (JSON, every number exact) is what `hil run --transport iceoryx2` hands its controller
/// process.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// The preset it started from.
    pub preset: Preset,
    /// Control law.
    pub controller: Law,
    /// Actuation mode.
    pub actuation: Actuation,
    /// Position source of the control law.
    pub estimator: Estimator,
    /// Environment.
    pub environment: Environment,
    /// Time steps.
    pub timing: Timing,
    /// Link impairments.
    pub link: LinkSpec,
    /// Entry path (`None` for standby).
    pub path: Option<PathSpec>,
    /// Total simulated time (s).
    pub duration_s: f64,
    /// Initialisation period excluded from the statistics (s).
    pub init_s: f64,
    /// Seed of every random process of the run.
    pub seed: u64,
    /// Injected faults.
    pub faults: Vec<FaultSpec>,
    /// OBRC extensions (ignored by the PID).
    pub obrc: ObrcTuning,
    /// Whether the controller's thruster monitor may drop a thruster whose feedback disagrees
    /// with its command (`true`, the default). `false` is a diagnostic setting: it separates
    /// what the control law does from what the monitor does (docs/VALIDATION.md, delay margin).
    pub thruster_monitor: bool,
    /// Measurement noise of the position and heading sensors (none by default, as the paper).
    pub sensors: SensorNoise,
    /// The vessel: database, loading conditions, thrusters, redundancy groups
    /// ([`crate::dp::vessel`]; the T-U barge by default).
    pub vessel: Vessel,
    /// Where the accelerations are measured and the topside limits judged; `None`: the centre
    /// of the vessel's `topside` wind area in the run's loading condition (the topside's CoG,
    /// docs/MODEL.md §2.1), or the CoG for a vessel without one.
    #[serde(default)]
    pub measurement_point: Option<MeasurementPoint>,
}

/// A point fixed to the hull, in the vessel file's frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeasurementPoint {
    /// Forward of the stern (m).
    pub x_from_stern_m: f64,
    /// Off the centre line, starboard positive (m).
    pub y_m: f64,
    /// Above the still-water level (m).
    pub z_above_swl_m: f64,
}

impl Scenario {
    /// Where the statistics start (s): after the initialisation `init_s`, or at 0 when the
    /// run ends at or before it. A short run then reports statistics over all of it, start-up
    /// included, and says so ([`Scenario::statistics_warning`]), instead of zeros over no
    /// samples; its verdict is not judged (`results::verdict::judge`).
    pub fn statistics_from_s(&self) -> f64 {
        if self.init_s < self.duration_s { self.init_s } else { 0.0 }
    }

    /// The warning of a run whose statistics cover the start-up (see
    /// [`Scenario::statistics_from_s`]); `None` when they start after the initialisation.
    pub fn statistics_warning(&self) -> Option<String> {
        (self.statistics_from_s() != self.init_s).then(|| {
            format!(
                "duration_s = {} s ends at or before the initialisation (init_s = {} s): the \
                 statistics cover the whole run, start-up included, and the verdict is not \
                 judged; run longer than init_s, or set init_s in a scenario file, to judge the \
                 settled barge",
                self.duration_s, self.init_s
            )
        })
    }

    /// Checks every value's range; the message names the field.
    // A flat list of independent range checks, one per setting in the schema's order; split, it
    // would only scatter them. Runs once per run.
    pub fn validate(&self) -> Result<(), String> {
        let bad = |m: String| Err(m);
        let e = &self.environment;
        let finite_nonneg = [
            ("environment.hs_m", e.hs_m),
            ("environment.wind_ms", e.wind_ms),
            ("environment.current_ms", e.current_ms),
            ("init_s", self.init_s),
        ];
        for (name, v) in finite_nonneg {
            if !(v.is_finite() && v >= 0.0) {
                return bad(format!("{name} = {v}: must be finite and >= 0"));
            }
        }
        let headings = [
            ("environment.heading_deg", Some(e.heading_deg)),
            ("environment.wind_heading_deg", e.wind_heading_deg),
            ("environment.current_heading_deg", e.current_heading_deg),
        ];
        for (name, v) in headings {
            if let Some(v) = v
                && !v.is_finite()
            {
                return bad(format!("{name} = {v}: must be finite"));
            }
        }
        let profile = plant::env::wind::WindProfile { exponent: e.wind_profile_exponent };
        if let Err(err) = profile.validate("environment.wind_profile_exponent") {
            return bad(match err {
                plant::PlantError::Invalid(m) => m,
                other => other.to_string(),
            });
        }
        if !(e.tp_s.is_finite() && e.tp_s > 0.5) {
            return bad(format!("environment.tp_s = {}: must be > 0.5 s", e.tp_s));
        }
        if !(e.gamma.is_finite() && (1.0..=10.0).contains(&e.gamma)) {
            return bad(format!("environment.gamma = {}: must be in [1, 10]", e.gamma));
        }
        if e.wind_gusts && e.wind_gust_components == 0 {
            return bad("environment.wind_gust_components = 0 with wind_gusts = true".into());
        }
        if e.wave_components == 0 && e.hs_m > 0.0 {
            return bad("environment.wave_components = 0 with hs_m > 0".into());
        }
        if !(self.duration_s.is_finite() && self.duration_s > 0.0) {
            return bad(format!("duration_s = {}: must be > 0", self.duration_s));
        }
        if let Err((item, reason)) = self.vessel.check() {
            return bad(format!("vessel `{}`: {item}: {reason}", self.vessel.name));
        }
        if self.preset.loading_name(&self.vessel).is_none() {
            return bad(format!(
                "preset {}: vessel `{}` has no loading condition for it ([loading] {} in its \
                 file): the entry presets are the float-over into the jacket, placed for a barge \
                 (docs/MODEL.md §3); this vessel runs standby",
                self.preset.name(),
                self.vessel.name,
                self.preset.loading_key()
            ));
        }
        for f in &self.faults {
            if let Some(g) = &f.group
                && f.thrusters().is_empty()
            {
                return bad(format!(
                    "fault `{f}`: group `{g}` not bound to the vessel's thrusters \
                     (Scenario::bind_groups)"
                ));
            }
            if f.start_s >= self.duration_s {
                return bad(format!(
                    "fault `{f}` starts at {} s, at or after the end of the run (duration_s = {} \
                     s): it would never happen",
                    f.start_s, self.duration_s
                ));
            }
        }
        if let Err(e) = self.link.sensor.validate() {
            return bad(format!("link.sensor: {e}"));
        }
        if let Err(e) = self.link.command.validate() {
            return bad(format!("link.command: {e}"));
        }
        let t = &self.timing;
        if !(t.plant_step_s.is_finite() && t.plant_step_s > 0.0 && t.plant_step_s <= 1.0) {
            return bad(format!("timing.plant_step_s = {}: must be in (0, 1] s", t.plant_step_s));
        }
        if !(t.controller_period_s.is_finite() && t.controller_period_s >= t.plant_step_s) {
            return bad(format!(
                "timing.controller_period_s = {}: must be >= plant_step_s",
                t.controller_period_s
            ));
        }
        let phase_ms = t.controller_phase_ms;
        if !(phase_ms.is_finite() && phase_ms >= 0.0 && phase_ms < t.controller_period_s * 1e3) {
            return bad(format!(
                "timing.controller_phase_ms = {phase_ms}: must be in [0, {}) ms (below the \
                 controller period)",
                t.controller_period_s * 1e3
            ));
        }
        let ratio = t.controller_period_s / t.plant_step_s;
        if (ratio - ratio.round()).abs() > 1e-9 {
            return bad(format!(
                "timing.plant_step_s = {} does not divide controller_period_s = {}",
                t.plant_step_s, t.controller_period_s
            ));
        }
        if let Some(p) = self.measurement_point {
            let coords = [
                ("x_from_stern_m", p.x_from_stern_m),
                ("y_m", p.y_m),
                ("z_above_swl_m", p.z_above_swl_m),
            ];
            if let Some((name, v)) = coords.iter().find(|c| !c.1.is_finite()) {
                return bad(format!("measurement_point.{name} = {v}: must be finite"));
            }
        }
        if let Err(m) = self.sensors.validate() {
            return bad(m);
        }
        let ob = &self.obrc;
        if !ob.stiffness_weight.iter().all(|x| x.is_finite() && *x > 0.0) {
            return bad(format!(
                "obrc.stiffness_weight = {:?}: must be finite and > 0",
                ob.stiffness_weight
            ));
        }
        if let Some(c) = ob.rho1_max_per_s
            && !(c.is_finite() && c >= 0.0)
        {
            return bad(format!("obrc.rho1_max_per_s = {c}: must be finite and >= 0"));
        }
        if let Some(g) = ob.disturbance_gain_per_s3
            && !g.iter().all(|x| x.is_finite() && *x >= 0.0)
        {
            return bad(format!("obrc.disturbance_gain_per_s3 = {g:?}: must be finite and >= 0"));
        }
        if let Some(p) = &self.path {
            if !(p.speed_mps.is_finite() && p.speed_mps > 0.0) {
                return bad(format!("path.speed_mps = {}: must be > 0", p.speed_mps));
            }
            if !(p.length_m.is_finite() && p.length_m >= 0.0) {
                return bad(format!("path.length_m = {}: must be >= 0", p.length_m));
            }
            if !(p.start_s.is_finite() && p.start_s >= 0.0) {
                return bad(format!("path.start_s = {}: must be >= 0", p.start_s));
            }
        }
        Ok(())
    }

    /// Puts the thrusters of each fault's redundancy group (`group-NAME`) into the fault, from
    /// the scenario's vessel; the error names the fault and the groups there are.
    pub fn bind_groups(&mut self) -> Result<(), String> {
        let vessel = &self.vessel;
        self.faults.iter_mut().try_for_each(|f| f.bind_group(vessel))
    }

    /// Plant steps per controller period.
    pub fn plant_steps_per_period(&self) -> u64 {
        (self.timing.controller_period_s / self.timing.plant_step_s).round() as u64
    }

    /// The controller period in integer microseconds.
    pub fn controller_period_us(&self) -> u64 {
        (self.timing.controller_period_s * 1e6).round() as u64
    }

    /// The controller's phase against the sampling in integer microseconds.
    pub fn controller_phase_us(&self) -> u64 {
        ms_to_us(self.timing.controller_phase_ms)
    }

    /// The plant step in integer microseconds.
    pub fn plant_step_us(&self) -> u64 {
        (self.timing.plant_step_s * 1e6).round() as u64
    }
}
