//! The DP plant side: the barge simulator behind [`PlantSide`], with the scenario's faults and
//! sensor noise, recording the samples of the run.
//!
//! # Operator messages
//!
//! The plant side also plays the operator station: it sends the `Hello`, the initial `Setpoint`
//! and the entry `Path`, over the same (impaired, recorded) link as the sensor samples, and repeats
//! the current setpoint or path every [`OPERATOR_REPEAT_US`] so that a dropped frame only delays it.

use crate::dp::SetupError;
use crate::dp::faults::{FaultKind, FaultSpec};
use crate::dp::scenario::{Law, Scenario};
use crate::dp::setup::EntryPath;
use crate::dp::setup::controller_config;
use crate::dp::setup::entry_path;
use crate::dp::setup::lcg_from_stern_m;
use crate::dp::setup::plant_config;
use crate::engine::sides::PlantSide;
use crate::results::metrics::{
    EnvironmentLoads, LoadMeans, Sample, Stats, StatsConfig, ThrusterRecord, felt_acceleration,
};
use controller::ControllerConfig;
use plant::HydroDatabase;
use protocol::{
    ActuatorCommand, ControlLaw, HandshakeResult, Hello, ModeSelect, PathSegment, Role, Setpoint,
    ToController, ToPlant, status,
};

/// How often the operator station repeats its current setpoint or path (µs).
pub const OPERATOR_REPEAT_US: u64 = 10_000_000;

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
    /// How many of `scenario.faults` are the scenario's own; those after them are switched on
    /// from outside ([`DpPlant::switch_faults`]).
    scenario_faults: usize,
    /// The run's statistics.
    pub stats: Stats,
    /// Means of the environmental loads over the statistics window.
    pub load_means: LoadMeans,
    /// Samples kept for the outputs (one per output interval).
    pub samples: Vec<Sample>,
    /// The wave elevation at the hull's reference point at each of `samples` (m, up;
    /// [`plant::sim::Plant::wave_elevation`]).
    pub wave_elevation_m: Vec<f64>,
    output_every_us: u64,
    /// Problems met during the run (a refused handshake, a bad command); reported at the end.
    pub problems: Vec<String>,
    rated_n: Vec<f64>,
    /// When the plant diverged (s), if it did: see [`divergence`].
    pub diverged_at_s: Option<f64>,
    /// Measurement noise added to every sensor sample (before the sensor faults act).
    noise: Option<crate::dp::sensor_noise::SensorNoiseGen>,
    /// Messages lost to a `link-loss` fault: (not sent to the controller, taken in from it and
    /// discarded).
    pub link_loss_lost: (u64, u64),
    /// The measurement point of the accelerations.
    pub point: ResolvedPoint,
    /// The controller's reference model, run here on the path the plant sends, for the path
    /// error against what the controller tracks.
    model: controller::reference::ReferenceModel<f64>,
    model_limits: controller::reference::ReferenceLimits<f64>,
}

/// The measurement point of a run, resolved for its loading condition.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ResolvedPoint {
    /// From the CoG in body axes (x forward, y starboard, z down; m).
    pub from_cog_m: [f64; 3],
    /// Where it came from: `scenario` (`[measurement_point]`), `topside` (the centre of the
    /// vessel's `topside` wind area) or `cog` (a vessel without one).
    pub source: String,
}

/// The measurement point of `scenario` in loading condition `loading`, for a CoG `lcg` forward
/// of the stern and `vcg` above the water (see `Scenario::measurement_point`).
pub fn measurement_point(scenario: &Scenario, loading: &str, lcg: f64, vcg: f64) -> ResolvedPoint {
    let topside = scenario.vessel.wind_blocks(loading).into_iter().find(|b| b.name == "topside");
    let (x, y, z, source) = match (scenario.measurement_point, topside) {
        (Some(p), _) => (p.x_from_stern_m, p.y_m, p.z_above_swl_m, "scenario"),
        (None, Some(b)) => (b.x_from_stern_m, 0.0, 0.5 * (b.z_bottom_m + b.z_top_m), "topside"),
        (None, None) => return ResolvedPoint { from_cog_m: [0.0; 3], source: "cog".into() },
    };
    // Body z is down.
    ResolvedPoint { from_cog_m: [x - lcg, y, vcg - z], source: source.into() }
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
        let mut scenario = scenario.clone();
        scenario.bind_groups().map_err(SetupError::NoSuchGroup)?;
        let scenario = &scenario;
        let loading = scenario.preset.loading_name(&scenario.vessel).ok_or_else(|| {
            SetupError::NoLoading {
                vessel: scenario.vessel.name.clone(),
                preset: scenario.preset.name(),
                key: scenario.preset.loading_key(),
            }
        })?;
        let lc = &scenario.vessel.loading_condition(db, loading)?;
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
        let point =
            measurement_point(scenario, loading, lcg, crate::dp::setup::vcg_above_swl_m(db, lc));
        let installed_thrust_n = scenario.vessel.thrusters.iter().map(|t| t.max_thrust_n).sum();
        let r = &ccfg.reference;
        let model_limits = controller::reference::ReferenceLimits {
            accel_mps2: r.accel_mps2,
            yaw_rate_radps: r.yaw_rate_radps,
            yaw_accel_radps2: r.yaw_accel_radps2,
            setpoint_speed_mps: r.setpoint_speed_mps,
        };
        let n_thr = rated_n.len();
        for f in &scenario.faults {
            if let Some(&k) = f.thrusters().iter().find(|&&k| k >= n_thr.max(1)) {
                return Err(SetupError::NoSuchThruster {
                    fault: f.text.clone(),
                    thruster: k + 1,
                    count: n_thr,
                });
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
                scenario_faults: scenario.faults.len(),
                stats: Stats::new(StatsConfig {
                    init_s: scenario.statistics_from_s(),
                    entry: scenario.preset.is_entry(),
                    installed_thrust_n,
                    sample_period_s: scenario.timing.controller_period_s,
                }),
                load_means: LoadMeans::default(),
                samples: Vec::new(),
                wave_elevation_m: Vec::new(),
                output_every_us: output_every_us.max(1),
                problems: Vec::new(),
                rated_n,
                diverged_at_s: None,
                noise: (!scenario.sensors.is_off()).then(|| {
                    crate::dp::sensor_noise::SensorNoiseGen::new(scenario.sensors, scenario.seed)
                }),
                link_loss_lost: (0, 0),
                point,
                model: controller::reference::ReferenceModel::new(),
                model_limits,
            },
            ccfg,
        ))
    }

    /// The scenario it runs.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// Puts the faults switched on from outside (an FMU's fault inputs) in force from `now_us`
    /// on, in place of those switched before: each acts exactly as the same fault of the
    /// scenario starting at `now_us` would, and a fault of the scenario itself is unchanged. A
    /// fault already in force stays in force from its own start (a drift keeps drifting). A
    /// thruster fault naming a thruster the plant does not have is refused.
    pub fn switch_faults(&mut self, now_us: u64, kinds: &[FaultKind]) -> Result<(), String> {
        let count = self.rated_n.len();
        if let Some(k) = kinds.iter().flat_map(|f| f.thrusters()).find(|&&k| k >= count) {
            return Err(format!("thruster {} of {count}", k + 1));
        }
        let t_s = now_us as f64 * 1e-6;
        let before = self.scenario.faults.split_off(self.scenario_faults);
        for kind in kinds {
            let start_s = before.iter().find(|f| &f.kind == kind).map_or(t_s, |f| f.start_s);
            self.scenario.faults.push(FaultSpec {
                kind: kind.clone(),
                start_s,
                end_s: None,
                told: true,
                group: None,
                text: format!("{kind:?} (switched)"),
            });
        }
        Ok(())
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
            self.start_model(now_us);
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

    /// Starts the copy of the controller's reference model on the path just sent, from the
    /// path's start, with the values the wire carries. The controller starts its own when the
    /// path arrives: later by the sensor link's delay, which the presets do not have.
    fn start_model(&mut self, now_us: u64) {
        if let Some(p) = &self.path {
            let wire = |x: f64| f64::from(x as f32);
            let from = nalgebra::Vector3::new(wire(p.from[0]), wire(p.from[1]), 0.0);
            let to = nalgebra::Vector3::new(wire(p.to[0]), wire(p.to[1]), 0.0);
            self.model.hold(from, now_us);
            self.model.move_to(to, wire(p.speed_mps), &self.model_limits, now_us);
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
        let (eta, nu) = (self.plant.eta(), self.plant.nu());
        let reference = self.reference(t_s);
        let model_reference = if self.model.initialised {
            let m = self.model.at(now_us).pos;
            [m[0], m[1]]
        } else {
            [reference[0], reference[1]]
        };
        let s = Sample {
            t_s,
            eta,
            nu,
            acc: [acc6[0], acc6[1], acc6[2]],
            acc_point: felt_acceleration(&acc6, &nu, &eta, &self.point.from_cog_m),
            reference,
            model_reference,
            path_dir: dir,
            tau: cmd.map_or([0.0; 3], |c| c.tau.map(f64::from)),
            status: cmd.map_or(0, |c| c.status),
            alarms: cmd.map_or(0, |c| c.alarms),
            thrusters,
            post_failure_utilisation: cmd.map_or_else(Vec::new, |c| {
                c.post_failure_utilisation.iter().map(|&u| f64::from(u)).collect()
            }),
        };
        self.stats.add(&s);
        if t_s >= self.scenario.statistics_from_s() {
            self.load_means.add(&self.environment_loads());
        }
        if now_us.is_multiple_of(self.output_every_us) {
            self.samples.push(s);
            self.wave_elevation_m.push(self.plant.wave_elevation());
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
            // The sensor sample and, with thrusters, their feedback.
            self.link_loss_lost.0 += 1 + u64::from(!self.rated_n.is_empty());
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
            self.link_loss_lost.1 += 1;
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
            // The controller's own step time is a measurement for the harness, not an input of
            // the plant.
            ToPlant::Heartbeat(_) | ToPlant::StepTime(_) => {}
            // The configuration is loaded before the run starts; an answer during it is not
            // the answer to anything the plant sent.
            ToPlant::ConfigReply(r) => self
                .problems
                .push(format!("unexpected configuration answer from the controller: {r:?}")),
        }
    }

    /// Once the plant has diverged ([`divergence`]) it is no longer stepped nor recorded: the
    /// statistics end there, the loop runs out the scenario's time, and the run reports it
    /// (`diverged_at_s` in `summary.json` and a problem).
    fn prepare_step(&mut self) {
        if self.diverged_at_s.is_none() {
            self.plant.prepare_step();
        }
    }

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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dp::scenario::ObrcTuning;
    use crate::dp::scenario::file::{LinkFile, ObrcFile, ScenarioFile};
    use crate::dp::setup::controller_config;

    fn model() -> plant::sim::ControllerModel {
        plant::sim::ControllerModel {
            mass: nalgebra::Matrix3::from_diagonal(&nalgebra::Vector3::new(6e7, 8e7, 2e11)),
            damping: nalgebra::Matrix3::from_diagonal(&nalgebra::Vector3::new(1e5, 2e5, 1e9)),
        }
    }

    /// The default point is the topside's CoG of docs/MODEL.md §2.1 (120 m from the stern,
    /// 40.54 m above the water) from the loading's CoG; a scenario's point replaces it; a vessel
    /// without a topside measures at the CoG.
    #[test]
    fn the_measurement_point_is_the_topside_by_default() {
        let mut s = Scenario::preset(crate::dp::scenario::Preset::Standby);
        let p = measurement_point(&s, "standby", 86.422, 8.56);
        assert_eq!(p.source, "topside");
        let want = [120.0 - 86.422, 0.0, 8.56 - 40.54];
        assert!(p.from_cog_m.iter().zip(want).all(|(a, b)| (a - b).abs() < 1e-9), "{p:?}");
        let stern = measurement_point(&s, "stern", 86.41, 2.875);
        assert!((stern.from_cog_m[0] + 86.41).abs() < 1e-9, "{stern:?}");
        s.measurement_point = Some(crate::dp::scenario::MeasurementPoint {
            x_from_stern_m: 86.422,
            y_m: 5.0,
            z_above_swl_m: 8.56,
        });
        let own = measurement_point(&s, "standby", 86.422, 8.56);
        assert_eq!((own.source.as_str(), own.from_cog_m), ("scenario", [0.0, 5.0, 0.0]));
        s.measurement_point = None;
        s.vessel.wind_areas.retain(|w| w.name != "topside");
        assert_eq!(measurement_point(&s, "standby", 86.422, 8.56).source, "cog");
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
