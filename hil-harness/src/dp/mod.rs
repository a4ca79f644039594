//! The DP run: the real plant (`plant`) and controller (`controller`) behind the harness's seams
//! ([`PlantSide`], [`ControllerSide`]), configured from a [`Scenario`], with the faults of the
//! scenario applied where they act and the samples of the run recorded for the statistics.
//!
//! # Geometry of the presets (docs/MODEL.md §2, §3, §6)
//!
//! - The earth frame's origin is the barge's CoG at the final station-keeping point; the barge
//!   heads north (ψ = 0) throughout. The sensor reports the CoG position (the reference point
//!   of the position reference is the CoG, an assumption: the paper does not place its sensor).
//! - Waves propagate, and wind and current go, towards ψ₀ − β in the earth frame (β of the
//!   scenario in the WAMIT convention, 90° from starboard to port: [`plant::env::direction`]); wind
//!   and current may have headings of their own ([`crate::dp::scenario::Environment`]).
//! - Bow entry: the CoG starts 80 m south of the final point and moves north, bow first; at the
//!   end the topside centre (120 m from the stern) is over the jacket centre.
//! - Stern entry: the CoG starts 80 m north and moves south, stern first; at the end the jacket
//!   centre is 15 m inside the stern slot.
//! - The reference against which offsets are measured is the scenario's ideal one: the setpoint,
//!   or the point moving along the path at the path speed from `path.start_s`.
//!
//! # Operator messages
//!
//! The plant side also plays the operator station: it sends the `Hello`, the initial `Setpoint`
//! and the entry `Path`, over the same (impaired, recorded) link as the sensor samples, and repeats
//! the current setpoint or path every [`OPERATOR_REPEAT_US`] so that a dropped frame only delays it.

pub mod faults;
pub mod firmware_cfg;
pub mod qemu;
pub mod scenario;
pub mod sensor_noise;

use controller::{Controller, ControllerConfig};
use plant::{HydroDatabase, LoadingCondition};
use protocol::{
    ActuatorCommand, ControlLaw, HandshakeResult, Hello, HelloReply, ModeSelect, PathSegment, Role,
    Setpoint, ToController, ToPlant, status,
};

use crate::dp::faults::{FaultKind, FaultSpec};
use crate::dp::scenario::{Actuation, Estimator, Law, Preset, Scenario};
use crate::engine::sides::{ControllerSide, PlantSide};
use crate::results::metrics::{EnvironmentLoads, LoadMeans, Sample, Stats, ThrusterRecord};

/// The database the presets use, relative to the repository root.
pub const DEFAULT_DB: &str = "data/tu-barge/tu_barge.db.json";

/// Finds the default database: relative to the working directory, else to the source tree the
/// binary was built from.
pub fn default_db() -> std::path::PathBuf {
    let here = std::path::PathBuf::from(DEFAULT_DB);
    if here.is_file() {
        return here;
    }
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join(DEFAULT_DB)
}

/// How often the operator station repeats its current setpoint or path (µs).
pub const OPERATOR_REPEAT_US: u64 = 10_000_000;

/// Distance from the stern to the topside centre (m), paper Table 2.
pub const TOPSIDE_X_FROM_STERN_M: f64 = 120.0;
/// Distance from the stern to the topside centre in stern entry (m): the paper puts the
/// topside's wind load 86.4 m aft of the CoG (§3.3.2), and the stern loading's CoG is
/// 86.41 m from the stern, so the topside is centred over the stern slot. (In standby and bow
/// entry the paper's 33.4 m forward of the CoG is [`TOPSIDE_X_FROM_STERN_M`] − LCG to 0.2 m.)
pub const TOPSIDE_X_FROM_STERN_STERN_ENTRY_M: f64 = 0.0;

/// The loading condition of each preset, by its name in the shipped database.
pub fn loading_name(preset: Preset) -> &'static str {
    match preset {
        Preset::Standby | Preset::EntryBow => "standby",
        Preset::EntryStern => "stern",
    }
}

/// A scenario that cannot be set up: the message says what and why.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct SetupError(pub String);

impl From<plant::PlantError> for SetupError {
    fn from(e: plant::PlantError) -> Self {
        SetupError(e.to_string())
    }
}

/// The straight entry path in the earth frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EntryPath {
    /// Start of the CoG (north, east, m).
    pub from: [f64; 2],
    /// End of the CoG (north, east, m).
    pub to: [f64; 2],
    /// Unit direction of travel (north, east).
    pub dir: [f64; 2],
    /// When the motion starts (s).
    pub start_s: f64,
    /// Speed (m/s).
    pub speed_mps: f64,
}

impl EntryPath {
    /// The ideal reference position at time `t_s`.
    pub fn at(&self, t_s: f64) -> [f64; 2] {
        let len = (self.to[0] - self.from[0]).hypot(self.to[1] - self.from[1]);
        let s = ((t_s - self.start_s) * self.speed_mps).clamp(0.0, len);
        [self.from[0] + self.dir[0] * s, self.from[1] + self.dir[1] * s]
    }
}

/// The entry path of a preset, `None` for standby.
pub fn entry_path(s: &Scenario) -> Option<EntryPath> {
    let p = s.path?;
    let sign = match s.preset {
        Preset::Standby => return None,
        Preset::EntryBow => 1.0,
        Preset::EntryStern => -1.0,
    };
    Some(EntryPath {
        from: [-sign * p.length_m, 0.0],
        to: [0.0, 0.0],
        dir: [sign, 0.0],
        start_s: p.start_s,
        speed_mps: p.speed_mps,
    })
}

/// The CoG's distance forward of the stern (m), from the database's reference point.
pub fn lcg_from_stern_m(db: &HydroDatabase, lc: &LoadingCondition) -> Result<f64, SetupError> {
    let x = db.reference.x_from_stern_m.ok_or_else(|| {
        SetupError(format!(
            "database {}: its reference point has no distance from the stern (import it with \
             `hil hydro import-wamit --ref-from-stern M`), so thrusters and fenders cannot be placed",
            db.name
        ))
    })?;
    Ok(x + lc.cog_m[0])
}

/// Distance from the stern at which the jacket centre sits in the slot at the end of a stern
/// entry (m), docs/MODEL.md §3 (assumption).
pub const STERN_ENTRY_JACKET_FROM_STERN_M: f64 = 15.0;

/// Highest wave-component frequency (rad/s): the shipped database is not valid above 1.85 rad/s
/// (data/tu-barge/README.md: flagged frequencies at 1.95 rad/s, panels of 2.7 m).
pub const WAVE_OMEGA_MAX_RAD_S: f64 = 1.85;

/// Highest frequency the radiation state-space is fitted to (rad/s). Fitted up to the database's
/// end, the kernel picks up the flagged frequencies at 1.65–1.70 rad/s (negative damping,
/// data/tu-barge/README.md) and is not passive: the real part of the fitted 6×6 K(jω) has a
/// negative eigenvalue (−6·10⁶ at 0.1 rad/s, −4·10¹⁰ at 1.67 rad/s), and the free barge drifts
/// away in sway and roll over hours (tests/plant_stability.rs). Fitted to 1.5 rad/s it decays.
pub const RADIATION_FIT_OMEGA_MAX_RAD_S: f64 = 1.5;

/// Random sub-stream of the wind gusts (the links use 1 and 2, [`crate::engine::lockstep`]); the
/// waves take the run seed itself.
pub const STREAM_GUSTS: u64 = 3;

/// The CoG's height above the still-water level (m), from the database's reference point.
pub fn vcg_above_swl_m(db: &HydroDatabase, lc: &LoadingCondition) -> f64 {
    // body z is down
    db.reference.z_above_swl_m - lc.cog_m[2]
}

/// Builds the plant configuration of a scenario in loading condition `lc` of `db`. Every
/// environmental heading goes to the plant as the scenario's β ([`plant::env::direction`]), which
/// converts it to an earth direction the same way for every load.
pub fn plant_config(
    s: &Scenario,
    db: &HydroDatabase,
    lc: &LoadingCondition,
) -> Result<plant::sim::PlantConfig, SetupError> {
    use plant::sim::{FlowConfig, PlantConfig, Waves};
    let lcg = lcg_from_stern_m(db, lc)?;
    let vcg = vcg_above_swl_m(db, lc);
    let e = &s.environment;
    let beta = e.heading_deg.to_radians();
    let psi0 = 0.0;
    let path = entry_path(s);
    let start = path.map_or([0.0, 0.0], |p| p.from);
    let topside_x = if s.preset == Preset::EntryStern {
        TOPSIDE_X_FROM_STERN_STERN_ENTRY_M
    } else {
        TOPSIDE_X_FROM_STERN_M
    };
    let mut cfg = PlantConfig::calm(lc.clone());
    cfg.fit.omega_max_rad_s = Some(RADIATION_FIT_OMEGA_MAX_RAD_S);
    cfg.h_s = s.timing.plant_step_s;
    cfg.initial_north_m = start[0];
    cfg.initial_east_m = start[1];
    cfg.initial_heading_rad = psi0;
    cfg.waves = if e.hs_m > 0.0 {
        let mut sea = plant::env::waves::SeaState::jonswap(
            e.hs_m,
            e.tp_s,
            e.gamma,
            beta,
            e.wave_components,
            s.seed,
        );
        sea.omega_max_rad_s = sea.omega_max_rad_s.min(WAVE_OMEGA_MAX_RAD_S);
        Waves::Irregular(sea)
    } else {
        Waves::None
    };
    let blocks = plant::env::wind::tu_barge_wind_blocks(topside_x);
    let profile = plant::env::wind::WindProfile { exponent: e.wind_profile_exponent };
    cfg.wind = FlowConfig::wind(
        e.wind_ms,
        e.wind_heading_deg().to_radians(),
        &profile,
        &blocks,
        lcg,
        vcg,
    )?;
    cfg.wind_gusts = e.wind_gusts.then(|| plant::env::wind::GustConfig {
        seed: crate::engine::rng::SplitMix64::substream(s.seed, STREAM_GUSTS).next_u64(),
        n_components: e.wind_gust_components,
        ..plant::env::wind::GustConfig::npd(0)
    });
    cfg.current =
        FlowConfig::tu_barge_current(e.current_ms, e.current_heading_deg().to_radians(), lcg, vcg);
    if s.actuation == Actuation::Thrusters {
        cfg.actuation =
            plant::sim::Actuation::Thrusters(plant::loads::ThrusterSpec::default_layout(lcg));
    }
    cfg.fenders = match s.preset {
        Preset::Standby => None,
        Preset::EntryBow => Some(plant::loads::FenderLayout::paper_bow_entry(
            TOPSIDE_X_FROM_STERN_M - lcg,
            0.0,
            psi0,
            lcg,
        )),
        Preset::EntryStern => Some(plant::loads::FenderLayout::paper_stern_entry(
            -(lcg - STERN_ENTRY_JACKET_FROM_STERN_M),
            0.0,
            psi0,
            lcg,
        )),
    };
    Ok(cfg)
}

/// Builds the controller configuration of a scenario from the plant's 3-DOF model.
pub fn controller_config(
    s: &Scenario,
    model: &plant::sim::ControllerModel,
    lcg: f64,
) -> ControllerConfig {
    // The controller's nominal model is the symmetric part of the plant's: BEM added mass is
    // symmetric only to the solver's accuracy (about 1e-4 relative for the shipped database),
    // and the controller's design checks require a symmetric M.
    let to3 = |m: &nalgebra::Matrix3<f64>| -> [[f64; 3]; 3] {
        let m = (m + m.transpose()) * 0.5;
        [
            [m[(0, 0)], m[(0, 1)], m[(0, 2)]],
            [m[(1, 0)], m[(1, 1)], m[(1, 2)]],
            [m[(2, 0)], m[(2, 1)], m[(2, 2)]],
        ]
    };
    let law = match s.controller {
        Law::Obrc => ControlLaw::Obrc,
        Law::Pid => ControlLaw::Pid,
    };
    let mut cfg = match s.actuation {
        Actuation::Paper => ControllerConfig::paper(to3(&model.mass), to3(&model.damping), law),
        Actuation::Thrusters => ControllerConfig::with_thrusters(
            to3(&model.mass),
            to3(&model.damping),
            law,
            controller::default_layout(lcg, 0.0),
        ),
    };
    cfg.period_us = s.controller_period_us();
    // The documented OBRC extensions (docs/MODEL.md §5.1); the paper's law when `s.obrc` is default.
    cfg.obrc.stiffness_weight = s.obrc.stiffness_weight;
    cfg.obrc.rho1_max_per_s = s.obrc.rho1_max_per_s;
    cfg.obrc.disturbance_estimate =
        s.obrc.disturbance_gain_per_s3.map(|g| controller::DisturbanceEstimate {
            gain_per_s3: g,
            // The same bound as the PID's integral: about what the thrusters can give.
            limit_mps2: cfg.pid.integral_limit,
        });
    // The position reference's fixed latency is part of the configuration, as a DP system is
    // set up for its position reference: a sample is stale once it is older than the default
    // timeout on top of the link's fixed sensor latency. Without this, any fixed delay above
    // 0.5 s would read as a sensor timeout (dead reckoning, then the fail-safe), and a delay
    // sweep would measure the input check instead of the control law.
    // The same for the thruster feedback, which travels in the sensor frame. (The thruster
    // monitor still compares the delayed feedback with its undelayed expectation, so a delay of
    // a few seconds makes it drop healthy thrusters, THRUSTER_MISMATCH; docs/VALIDATION.md.)
    cfg.input.sensor_timeout_us += s.link.sensor.latency_us;
    cfg.input.feedback_timeout_us += s.link.sensor.latency_us;
    if !s.thruster_monitor {
        // Never long enough to drop a thruster: the monitor is off.
        cfg.allocation.monitor.mismatch_time_us = u64::MAX / 4;
    }
    cfg.estimator = match s.estimator {
        Estimator::Passthrough => controller::Estimator::PassThrough,
        Estimator::PassiveObserver => {
            controller::Estimator::PassiveObserver(controller::PassiveObserverConfig::default())
        }
    };
    cfg
}

/// The plant side of a DP run: the simulator, the sensor and thruster faults, the operator
/// station, and the recording of the run.
pub struct DpPlant {
    plant: plant::sim::Plant,
    scenario: Scenario,
    path: Option<EntryPath>,
    sample_seq: u32,
    feedback_seq: u32,
    last_cmd: Option<ActuatorCommand>,
    thruster_faults_applied: Vec<plant::loads::ThrusterFault>,
    frozen_heading: Option<f32>,
    operator_sent_us: Option<u64>,
    path_sent: bool,
    /// The run's statistics.
    pub stats: Stats,
    /// Means of the environmental loads over the statistics window.
    pub load_means: LoadMeans,
    /// Samples kept for the outputs (one per output interval).
    pub samples: Vec<Sample>,
    output_every_us: u64,
    /// Problems met during the run (a refused handshake, a bad command); reported at the end.
    pub problems: Vec<String>,
    rated_n: Vec<f64>,
    /// When the plant diverged (s), if it did: see [`divergence`].
    pub diverged_at_s: Option<f64>,
    /// Measurement noise added to every sensor sample (before the sensor faults act).
    noise: Option<crate::dp::sensor_noise::SensorNoiseGen>,
}

/// Roll or pitch beyond this (deg) ends the simulation: the linear hydrostatics and radiation of
/// the CPTDM mean nothing there (the barge would have capsized).
pub const DIVERGED_ANGLE_DEG: f64 = 45.0;

/// Why the plant's state is no longer a simulation of the barge, if it is not: a non-finite
/// position, attitude or velocity, or roll or pitch beyond [`DIVERGED_ANGLE_DEG`].
pub fn divergence(eta: &[f64; 6], nu: &[f64; 6]) -> Option<String> {
    if !eta.iter().chain(nu).all(|x| x.is_finite()) {
        return Some("non-finite state".into());
    }
    let (roll, pitch) = (eta[3].to_degrees(), eta[4].to_degrees());
    if roll.abs() > DIVERGED_ANGLE_DEG || pitch.abs() > DIVERGED_ANGLE_DEG {
        return Some(format!("roll {roll:.1}°, pitch {pitch:.1}°: beyond ±{DIVERGED_ANGLE_DEG}°"));
    }
    None
}

impl DpPlant {
    /// The plant side for `scenario` on `db`; `output_every_us` decimates the kept samples.
    pub fn new(
        db: &HydroDatabase,
        scenario: &Scenario,
        output_every_us: u64,
    ) -> Result<(DpPlant, ControllerConfig), SetupError> {
        let lc = db.loading_condition(loading_name(scenario.preset))?;
        let lcg = lcg_from_stern_m(db, lc)?;
        let cfg = plant_config(scenario, db, lc)?;
        let rated_n = match &cfg.actuation {
            plant::sim::Actuation::Thrusters(specs) => {
                specs.iter().map(|t| t.max_thrust_n).collect()
            }
            plant::sim::Actuation::Paper => Vec::new(),
        };
        let plant = plant::sim::Plant::new(db, &cfg)?;
        let ccfg = controller_config(scenario, &plant.controller_model(), lcg);
        let n_thr = rated_n.len();
        for f in &scenario.faults {
            if let Some(&k) = f.thrusters().iter().find(|&&k| k >= n_thr.max(1)) {
                return Err(SetupError(format!(
                    "fault `{}`: thruster {} does not exist ({} thrusters{})",
                    f.text,
                    k + 1,
                    n_thr,
                    if n_thr == 0 { "; thruster faults need --actuation thrusters" } else { "" }
                )));
            }
        }
        Ok((
            DpPlant {
                plant,
                scenario: scenario.clone(),
                path: entry_path(scenario),
                sample_seq: 0,
                feedback_seq: 0,
                last_cmd: None,
                thruster_faults_applied: vec![plant::loads::ThrusterFault::None; n_thr],
                frozen_heading: None,
                operator_sent_us: None,
                path_sent: false,
                stats: Stats::new(scenario.init_s, scenario.preset.is_entry()),
                load_means: LoadMeans::default(),
                samples: Vec::new(),
                output_every_us: output_every_us.max(1),
                problems: Vec::new(),
                rated_n,
                diverged_at_s: None,
                noise: (!scenario.sensors.is_off()).then(|| {
                    crate::dp::sensor_noise::SensorNoiseGen::new(scenario.sensors, scenario.seed)
                }),
            },
            ccfg,
        ))
    }

    /// The simulator.
    pub fn plant(&self) -> &plant::sim::Plant {
        &self.plant
    }

    fn active(&self, t_s: f64) -> impl Iterator<Item = &FaultSpec> {
        self.scenario.faults.iter().filter(move |f| f.active(t_s))
    }

    fn reference(&self, t_s: f64) -> [f64; 3] {
        match &self.path {
            Some(p) => {
                let r = p.at(t_s);
                [r[0], r[1], 0.0]
            }
            None => [0.0, 0.0, 0.0],
        }
    }

    fn operator(&mut self, now_us: u64, out: &mut Vec<ToController>) {
        let t_s = now_us as f64 * 1e-6;
        if self.operator_sent_us.is_none() {
            out.push(ToController::Hello(Hello::new(Role::Plant)));
            let law = match self.scenario.controller {
                Law::Obrc => ControlLaw::Obrc,
                Law::Pid => ControlLaw::Pid,
            };
            out.push(ToController::Mode(ModeSelect { law, enabled: true }));
        }
        let due = self.operator_sent_us.is_none_or(|t| now_us >= t + OPERATOR_REPEAT_US);
        let path_due = self.path.is_some_and(|p| t_s >= p.start_s);
        if path_due && !self.path_sent {
            self.path_sent = true;
            self.send_path(out);
            self.operator_sent_us = Some(now_us);
        } else if due {
            if self.path_sent {
                self.send_path(out);
            } else {
                let start = self.path.map_or([0.0, 0.0], |p| p.from);
                out.push(ToController::Setpoint(Setpoint {
                    north_m: start[0] as f32,
                    east_m: start[1] as f32,
                    heading_rad: 0.0,
                }));
            }
            self.operator_sent_us = Some(now_us);
        }
    }

    fn send_path(&self, out: &mut Vec<ToController>) {
        if let Some(p) = &self.path {
            out.push(ToController::Path(PathSegment {
                to_north_m: p.to[0] as f32,
                to_east_m: p.to[1] as f32,
                heading_rad: 0.0,
                speed_mps: p.speed_mps as f32,
            }));
        }
    }

    fn apply_thruster_faults(&mut self, t_s: f64) {
        use plant::loads::ThrusterFault as F;
        let mut want = vec![F::None; self.thruster_faults_applied.len()];
        for f in self.scenario.faults.iter().filter(|f| f.active(t_s)) {
            let fault = match &f.kind {
                FaultKind::ThrusterTrip { .. } => F::Trip,
                FaultKind::ThrusterStuck { .. } => F::StuckAzimuth,
                FaultKind::ThrusterDegraded { capacity, .. } => F::Degraded(*capacity),
                FaultKind::ThrusterReversed { .. } => F::Reversed,
                _ => continue,
            };
            for &k in f.thrusters() {
                if let Some(w) = want.get_mut(k) {
                    *w = fault;
                }
            }
        }
        for (k, w) in want.into_iter().enumerate() {
            if self.thruster_faults_applied[k] != w {
                if let Err(e) = self.plant.set_thruster_fault(k, w) {
                    self.problems.push(format!("t = {t_s:.1} s: {e}"));
                }
                self.thruster_faults_applied[k] = w;
            }
        }
    }

    /// Whether thruster `k`'s fault is one the plant reports (`/told`).
    fn told(&self, t_s: f64, k: usize) -> bool {
        self.active(t_s).filter(|f| f.thrusters().contains(&k)).all(|f| f.told)
    }

    fn environment_loads(&self) -> EnvironmentLoads {
        let (wave_first_order, wave_drift) = self.plant.wave_loads();
        EnvironmentLoads {
            wind: self.plant.wind_load(),
            current: self.plant.current_load(),
            wave_first_order,
            wave_drift,
            wave_drift_spectral: self.plant.spectral_mean_drift(),
        }
    }

    fn record(&mut self, now_us: u64) {
        let t_s = now_us as f64 * 1e-6;
        let cmd = self.last_cmd.as_ref();
        let acc6 = self.plant.body_acceleration();
        let thrusters = self
            .plant
            .thrusters()
            .iter()
            .enumerate()
            .map(|(k, t)| {
                let c = cmd.and_then(|c| c.thrusters.get(k));
                ThrusterRecord {
                    cmd_thrust_n: c.map_or(0.0, |c| f64::from(c.thrust_n)),
                    cmd_azimuth_rad: c.map_or(0.0, |c| f64::from(c.azimuth_rad)),
                    thrust_n: t.thrust_n,
                    azimuth_rad: t.azimuth_rad,
                    rated_n: self.rated_n.get(k).copied().unwrap_or(0.0),
                }
            })
            .collect();
        let dir = self.path.map_or([1.0, 0.0], |p| p.dir);
        let s = Sample {
            t_s,
            eta: self.plant.eta(),
            nu: self.plant.nu(),
            acc: [acc6[0], acc6[1], acc6[2]],
            reference: self.reference(t_s),
            path_dir: dir,
            tau: cmd.map_or([0.0; 3], |c| c.tau.map(f64::from)),
            status: cmd.map_or(0, |c| c.status),
            alarms: cmd.map_or(0, |c| c.alarms),
            thrusters,
        };
        self.stats.add(&s);
        if t_s >= self.scenario.init_s {
            self.load_means.add(&self.environment_loads());
        }
        if now_us.is_multiple_of(self.output_every_us) {
            self.samples.push(s);
        }
    }
}

impl PlantSide for DpPlant {
    fn sample(&mut self, now_us: u64, out: &mut Vec<ToController>) {
        let t_s = now_us as f64 * 1e-6;
        let mut s = self.plant.sensor_sample(self.sample_seq, now_us);
        if let Some(n) = self.noise.as_mut() {
            n.apply(&mut s);
        }
        self.sample_seq = self.sample_seq.wrapping_add(1);
        // A lost link loses what was sent: the sequence numbers go on, so the gap shows.
        if self.active(t_s).any(|f| matches!(f.kind, FaultKind::LinkLoss)) {
            self.feedback_seq = self.feedback_seq.wrapping_add(1);
            return;
        }
        self.operator(now_us, out);
        let dropout = self.active(t_s).any(|f| matches!(f.kind, FaultKind::PosrefDropout));
        for f in self.scenario.faults.iter().filter(|f| f.active(t_s)) {
            match f.kind {
                FaultKind::PosrefJump { metres, direction_deg } => {
                    let d = direction_deg.to_radians();
                    s.north_m += (metres * d.cos()) as f32;
                    s.east_m += (metres * d.sin()) as f32;
                }
                FaultKind::PosrefDrift { rate_mps, direction_deg } => {
                    let d = direction_deg.to_radians();
                    let m = rate_mps * (t_s - f.start_s);
                    s.north_m += (m * d.cos()) as f32;
                    s.east_m += (m * d.sin()) as f32;
                }
                FaultKind::SensorNonfinite => {
                    s.north_m = f32::NAN;
                    s.east_m = f32::NAN;
                }
                _ => {}
            }
        }
        let frozen = self.active(t_s).any(|f| matches!(f.kind, FaultKind::HeadingFreeze));
        if frozen {
            let h = *self.frozen_heading.get_or_insert(s.heading_rad);
            s.heading_rad = h;
            s.yaw_rate_radps = Some(0.0);
        } else {
            self.frozen_heading = None;
        }
        if !dropout {
            out.push(ToController::Sensor(s));
        }
        if !self.rated_n.is_empty() {
            match self.plant.thruster_feedback(self.feedback_seq, now_us) {
                Ok(mut fb) => {
                    for (k, t) in fb.thrusters.iter_mut().enumerate() {
                        if !self.told(t_s, k) {
                            t.status = protocol::ThrusterStatus::Available;
                        }
                    }
                    out.push(ToController::Thrusters(fb));
                }
                Err(e) => self.problems.push(format!("t = {t_s:.1} s: {e}")),
            }
            self.feedback_seq = self.feedback_seq.wrapping_add(1);
        }
    }

    fn receive(&mut self, now_us: u64, msg: &ToPlant) {
        let t_s = now_us as f64 * 1e-6;
        if self.active(t_s).any(|f| matches!(f.kind, FaultKind::LinkLoss)) {
            return;
        }
        match msg {
            ToPlant::HelloReply(r) => {
                if let Err(e) = r.hello.check(Role::Controller) {
                    self.problems.push(format!("handshake: {e}"));
                } else if r.result != HandshakeResult::Accepted {
                    self.problems
                        .push(format!("handshake refused by the controller: {:?}", r.result));
                }
            }
            ToPlant::Command(cmd) => {
                let fail_safe = cmd.status & status::FAIL_SAFE != 0;
                if self.rated_n.is_empty() {
                    let tau = if fail_safe { [0.0; 3] } else { cmd.tau.map(f64::from) };
                    self.plant.set_tau(tau);
                } else {
                    let held: Vec<(f64, f64)> = self
                        .plant
                        .thrusters()
                        .iter()
                        .enumerate()
                        .map(|(k, t)| match cmd.thrusters.get(k) {
                            Some(c) if !fail_safe => {
                                (f64::from(c.thrust_n), f64::from(c.azimuth_rad))
                            }
                            // Fail-safe, or a command without this thruster: zero thrust, azimuth held.
                            _ => (0.0, t.azimuth_rad),
                        })
                        .collect();
                    if let Err(e) = self.plant.set_thruster_commands(&held) {
                        self.problems.push(format!("t = {t_s:.1} s: {e}"));
                    }
                }
                self.last_cmd = Some(cmd.clone());
            }
            ToPlant::Heartbeat(_) => {}
        }
    }

    /// Once the plant has diverged ([`divergence`]) it is no longer stepped nor recorded: the
    /// statistics end there, the loop runs out the scenario's time, and the run reports it
    /// (`diverged_at_s` in `summary.json` and a problem).
    fn step(&mut self, now_us: u64, dt_us: u64) {
        if self.diverged_at_s.is_some() {
            return;
        }
        let t_s = now_us as f64 * 1e-6;
        if !self.rated_n.is_empty() {
            self.apply_thruster_faults(t_s);
        }
        if now_us.is_multiple_of(self.scenario.controller_period_us()) {
            self.record(now_us);
        }
        self.plant.step();
        if let Some(why) = divergence(&self.plant.eta(), &self.plant.nu()) {
            let t = (now_us + dt_us) as f64 * 1e-6;
            self.diverged_at_s = Some(t);
            self.problems.push(format!(
                "t = {t:.2} s: the plant diverged ({why}); the statistics end there"
            ));
        }
    }
}

/// The host-native controller side: `controller::Controller<f64>` in process.
pub struct DpController {
    cfg: ControllerConfig,
    ctl: Controller<f64>,
    inbox: Vec<ToController>,
    replies: Vec<ToPlant>,
    restarts: Vec<f64>,
    restarted: usize,
}

impl DpController {
    /// Builds it; `restarts_s` are the times of `controller-restart` faults.
    pub fn new(cfg: ControllerConfig, restarts_s: Vec<f64>) -> Result<Self, SetupError> {
        let ctl = cfg
            .try_build::<f64>()
            .map_err(|e| SetupError(format!("controller configuration: {e}")))?;
        Ok(DpController {
            cfg,
            ctl,
            inbox: Vec::new(),
            replies: Vec::new(),
            restarts: restarts_s,
            restarted: 0,
        })
    }

    /// The controller.
    pub fn controller(&self) -> &Controller<f64> {
        &self.ctl
    }
}

impl ControllerSide for DpController {
    fn receive(&mut self, _now_us: u64, msg: &ToController) {
        if let ToController::Hello(h) = msg {
            let reply = HelloReply::answering(h, self.ctl.config_digest());
            self.replies.push(ToPlant::HelloReply(reply));
        }
        self.inbox.push(msg.clone());
    }

    fn step(&mut self, now_us: u64, out: &mut Vec<ToPlant>) {
        let t_s = now_us as f64 * 1e-6;
        if self.restarts.get(self.restarted).is_some_and(|&r| t_s >= r) {
            self.restarted += 1;
            if let Ok(c) = self.cfg.try_build::<f64>() {
                self.ctl = c;
            }
        }
        out.append(&mut self.replies);
        let cmd = self.ctl.step(now_us, &self.inbox);
        self.inbox.clear();
        out.push(ToPlant::Command(cmd));
    }
}

/// The times of the scenario's `controller-restart` faults (s), sorted.
pub fn restart_times(s: &Scenario) -> Vec<f64> {
    let mut v: Vec<f64> = s
        .faults
        .iter()
        .filter(|f| matches!(f.kind, FaultKind::ControllerRestart))
        .map(|f| f.start_s)
        .collect();
    v.sort_by(f64::total_cmp);
    v
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dp::scenario::ObrcTuning;
    use crate::dp::scenario::file::{LinkFile, ObrcFile, ScenarioFile};

    fn model() -> plant::sim::ControllerModel {
        plant::sim::ControllerModel {
            mass: nalgebra::Matrix3::from_diagonal(&nalgebra::Vector3::new(6e7, 8e7, 2e11)),
            damping: nalgebra::Matrix3::from_diagonal(&nalgebra::Vector3::new(1e5, 2e5, 1e9)),
        }
    }

    #[test]
    fn divergence_is_named() {
        let ok = [0.0; 6];
        assert_eq!(divergence(&ok, &ok), None);
        let mut eta = ok;
        eta[0] = f64::NAN;
        assert!(divergence(&eta, &ok).unwrap().contains("non-finite"));
        eta[0] = 0.0;
        eta[4] = 50f64.to_radians();
        assert!(divergence(&eta, &ok).unwrap().contains("pitch 50.0°"));
        let mut nu = ok;
        nu[5] = f64::INFINITY;
        assert!(divergence(&ok, &nu).is_some());
    }

    #[test]
    fn paper_scenario_gives_the_paper_obrc() {
        let s = Scenario::resolve(None, &ScenarioFile::default()).unwrap();
        let c = controller_config(&s, &model(), 90.0);
        assert_eq!(c.obrc, controller::ObrcConfig::paper());
        assert_eq!(c.input.sensor_timeout_us, controller::InputConfig::default().sensor_timeout_us);
    }

    #[test]
    fn obrc_tuning_and_known_latency_reach_the_controller() {
        let o = ScenarioFile {
            obrc: Some(ObrcFile {
                stiffness_weight: Some([0.01, 0.01, 0.008]),
                rho1_max_per_s: Some(0.05),
                disturbance_gain_per_s3: Some([1e-4, 1e-4, 4e-5]),
            }),
            link: Some(LinkFile { sensor_delay_ms: Some(2000.0), ..Default::default() }),
            ..Default::default()
        };
        let s = Scenario::resolve(None, &o).unwrap();
        assert_ne!(s.obrc, ObrcTuning::paper());
        let c = controller_config(&s, &model(), 90.0);
        assert_eq!(c.obrc.stiffness_weight, [0.01, 0.01, 0.008]);
        assert_eq!(c.obrc.rho1_max_per_s, Some(0.05));
        let b = c.obrc.disturbance_estimate.unwrap();
        assert_eq!(b.gain_per_s3, [1e-4, 1e-4, 4e-5]);
        assert_eq!(b.limit_mps2, c.pid.integral_limit);
        let d = controller::InputConfig::default();
        assert_eq!(c.input.sensor_timeout_us, d.sensor_timeout_us + 2_000_000);
        assert_eq!(c.input.feedback_timeout_us, d.feedback_timeout_us + 2_000_000);
        assert_eq!(c.allocation.monitor, controller::ThrusterMonitorConfig::default());
        let s =
            Scenario::resolve(None, &ScenarioFile { thruster_monitor: Some(false), ..o }).unwrap();
        let c = controller_config(&s, &model(), 90.0);
        assert!(c.allocation.monitor.mismatch_time_us > 1_000_000 * 1_000_000_000);
        assert!(c.check().is_ok(), "{:?}", c.check());
    }
}
