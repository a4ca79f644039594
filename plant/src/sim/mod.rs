//! The plant: the constant-parameter time-domain model (CPTDM, docs/MODEL.md §3).
//!
//! `(M_RB + A∞) ν̇ + (B_L + B_ext) ν + μ + G δ = τ_wave1 + τ_wave2 + τ_wind + τ_current + τ_thrust + τ_fender`,
//! `μ` from the fitted radiation state-space ([`crate::hydro::radiation`]), `η̇ = J(η) ν` with full
//! Euler-angle kinematics (zyx), `δ = [0, 0, z, φ, θ, 0]` (heave, roll and pitch restoring; z is
//! the heave displacement of the CoG from its static equilibrium), classical RK4 at a fixed
//! step with the radiation states integrated together with the body states. Everything is
//! about the CoG in body axes (x forward, y starboard, z down); positions in NED.
//!
//! Load evaluation inside a step: wave loads at the step start, middle and end, either all
//! three evaluated exactly ([`WaveStages::Exact`]) or, the default, exactly at the step start
//! and extrapolated to the middle and end ([`WaveStages::Extrapolated`], see there for the
//! error); wind, current and fenders at every RK4 stage (the gust speed, if any, at the step
//! start, middle and end, [`crate::env::wind`]); thrusters (lag and rate limits)
//! advanced once per step and held over it; in `paper` mode τ is held over the step.
//!
//! Verified against the frequency-domain solver ([`crate::hydro::freq`], regular waves), the
//! undamped natural periods (free decay) and the spectral mean drift, in `tests/cptdm.rs`.

//!
//! Files: [`PlantConfig`] and its parts in `config.rs`, [`Plant::new`] in `build.rs`, the stages
//! of [`Plant::step`] and the right-hand side of the equation of motion in `step.rs`, the frame
//! changes (kinematics, flows into body axes) in `frames.rs`.

mod build;
mod config;
mod frames;
mod mean_loads;
mod step;

pub use build::viscous_damping_at_reference;
pub use config::{
    Actuation, FlowConfig, PLANT_FIT, PlantConfig, ViscousDamping, WAVE_POSE_LOWPASS_S, WaveStages,
    Waves,
};
pub use frames::kinematics;
pub use mean_loads::{MeanLoads, flow_load_at_rest, mean_drift_at_headings, mean_loads_at_rest};

use crate::env::waves::WaveField;
use crate::env::wind::GustField;
use crate::error::{PlantError, Result};
use crate::hydro::database::wrap_pi;
use crate::hydro::radiation::{RadiationFit, RadiationSs};
use crate::loads::{FenderLayout, ThrusterFault, ThrusterSpec, ThrusterState};
use frames::{flow_load, kinematics_sc, relative_heading};
use nalgebra::{Matrix3, Matrix6};

/// The 3-DOF (surge, sway, yaw) model the controller is configured with.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControllerModel {
    /// `M_RB + A∞` restricted to surge, sway, yaw, about the CoG (kg, kg·m, kg·m²).
    pub mass: Matrix3<f64>,
    /// Linear damping estimate (the plant's viscous + external damping), surge/sway/yaw
    /// (N·s/m, N·s, N·m·s).
    pub damping: Matrix3<f64>,
}

/// The simulator.
#[derive(Debug, Clone)]
pub struct Plant {
    /// What the configuration fixes.
    params: Params,
    /// What evolves from step to step.
    state: State,
    /// The wave field and the gusts, if any: each holds its own parameters (components,
    /// tables) and state (phases at the current time, filter states).
    waves: Option<WaveField>,
    gusts: Option<GustField>,
    /// RK4 work space.
    scratch: Scratch,
}

/// The parameters of a [`Plant`], fixed when it is built.
#[derive(Debug, Clone)]
struct Params {
    h_s: f64,
    h_us: u64,
    /// duration of the wave ramp (s), [`PlantConfig::wave_ramp_s`]
    ramp_s: f64,
    drift_on: bool,
    wave_stages: WaveStages,
    /// the initial heading ψ₀, which wave headings are relative to
    psi0: f64,
    /// exp(−h/T) of each lag of the wave pose ([`PlantConfig::wave_pose_lowpass_s`])
    wave_pose_decay: f64,
    cog_from_ref: nalgebra::Vector3<f64>,
    /// about the CoG: `(M_RB + A∞)⁻¹`, `M_RB + A∞`, linear damping, restoring
    minv: Matrix6<f64>,
    mass: Matrix6<f64>,
    damping: Matrix6<f64>,
    restoring: Matrix6<f64>,
    rad: RadiationSs,
    fit: RadiationFit,
    wind: FlowConfig,
    current: FlowConfig,
    /// earth (north, east) velocity of the current (m/s)
    current_ne: [f64; 2],
    /// (north, east) unit vector of the wind
    wind_unit_ne: [f64; 2],
    fenders: Option<FenderLayout>,
    thruster_specs: Vec<ThrusterSpec>,
    /// per thruster: exp(−h/T) of the lag
    thruster_decay: Vec<f64>,
}

/// The state of a [`Plant`]: what evolves from step to step, and the inputs held until changed.
#[derive(Debug, Clone)]
struct State {
    /// simulated time (µs)
    tick_us: u64,
    /// η (6), ν (6), then the radiation states
    y: Vec<f64>,
    /// ν̇ at the start of the last step
    accel: [f64; 6],
    /// the pose (north, east, heading) the waves see: two cascaded lags of the barge's
    wave_pose: [[f64; 3]; 2],
    /// exact (un-ramped) wave loads at the last four step starts, newest first, and how many
    /// of them are valid
    wave_history: [([f64; 6], [f64; 6]); 4],
    wave_history_len: usize,
    thrusters: Vec<ThrusterState>,
    /// per thruster: the azimuth whose (sin, cos) is cached, and its (sin, cos)
    thruster_trig: Vec<(f64, f64, f64)>,
    /// per-thruster commands (thrust N, azimuth rad), held until changed
    thruster_cmd: Vec<(f64, f64)>,
    loads: StepLoads,
    /// The environment's loads of the next step, computed ahead ([`Plant::prepare_step`]).
    ahead: Option<EnvLoads>,
    /// The wind speed now (m/s): the gusts' at the end of the last step (the gust field itself
    /// may be a step ahead, [`Plant::prepare_step`]).
    wind_now_mps: f64,
}

/// The loads the equation of motion sees over one step: the wave loads and the wind's earth
/// velocity at the step start, middle and end (the RK4 stage times), the paper-mode τ and the
/// thrusters' τ, held over the step. Set by the stages of [`Plant::step`] before the
/// integration.
#[derive(Debug, Clone)]
struct StepLoads {
    env: EnvLoads,
    tau_paper: [f64; 6],
    tau_thrust: [f64; 6],
}

/// The loads of a step that depend on the time and on the state at the step start only, not
/// on the commands: the wave loads and the wind's earth velocity at the three stage times.
#[derive(Debug, Clone)]
struct EnvLoads {
    wave1: [[f64; 6]; 3],
    wave2: [[f64; 6]; 3],
    /// the mean wind's without gusts
    wind_ne: [[f64; 2]; 3],
    /// the wind speed at the step end (m/s)
    wind_end_mps: f64,
}

/// Work space of the RK4 integration: the four stage derivatives and the stage state.
#[derive(Debug, Clone)]
struct Scratch {
    k: [Vec<f64>; 4],
    tmp: Vec<f64>,
}

impl Plant {
    /// The radiation fit used (for its report).
    pub fn radiation_fit(&self) -> &RadiationFit {
        &self.params.fit
    }

    /// Step (s).
    pub fn step_s(&self) -> f64 {
        self.params.h_s
    }

    /// Simulated time (µs).
    pub fn tick_us(&self) -> u64 {
        self.state.tick_us
    }

    /// Set the paper-mode force (surge N, sway N, yaw N·m, body axes), held until changed.
    pub fn set_tau(&mut self, tau: [f64; 3]) {
        let ok = tau.iter().all(|v| v.is_finite());
        self.state.loads.tau_paper =
            if ok { [tau[0], tau[1], 0.0, 0.0, 0.0, tau[2]] } else { [0.0; 6] };
    }

    /// Set the per-thruster commands (thrust N, azimuth rad), held until changed. Non-finite
    /// values command zero thrust / hold the azimuth. Errors if the count does not match.
    pub fn set_thruster_commands(&mut self, cmds: &[(f64, f64)]) -> Result<()> {
        if cmds.len() != self.state.thrusters.len() {
            return Err(PlantError::invalid(format!(
                "{} thruster commands for {} thrusters",
                cmds.len(),
                self.state.thrusters.len()
            )));
        }
        self.state.thruster_cmd.copy_from_slice(cmds);
        Ok(())
    }

    /// Inject (or clear, with [`ThrusterFault::None`]) a fault on thruster `idx`.
    pub fn set_thruster_fault(&mut self, idx: usize, fault: ThrusterFault) -> Result<()> {
        let t = self
            .state
            .thrusters
            .get_mut(idx)
            .ok_or_else(|| PlantError::invalid(format!("no thruster {idx}")))?;
        t.fault = fault;
        Ok(())
    }

    /// Thruster states (delivered thrust, azimuth, fault).
    pub fn thrusters(&self) -> &[ThrusterState] {
        &self.state.thrusters
    }

    /// CoG position (north, east, down-from-equilibrium, m) and Euler angles (φ, θ, ψ rad).
    pub fn eta(&self) -> [f64; 6] {
        let mut e = [0.0; 6];
        e.copy_from_slice(&self.state.y[..6]);
        e
    }

    /// Body velocities (u, v, w m/s, p, q, r rad/s).
    pub fn nu(&self) -> [f64; 6] {
        let mut e = [0.0; 6];
        e.copy_from_slice(&self.state.y[6..12]);
        e
    }

    /// Set the CoG position/attitude and body velocities (radiation states are left alone).
    pub fn set_state(&mut self, eta: [f64; 6], nu: [f64; 6]) {
        self.state.y[..6].copy_from_slice(&eta);
        self.state.y[6..12].copy_from_slice(&nu);
        self.state.wave_pose = [[eta[0], eta[1], eta[5]]; 2];
        let s = self.wave_position();
        let t = self.state.tick_us as f64 * 1e-6;
        if let Some(w) = self.waves.as_mut() {
            w.sync(t, s);
        }
        self.state.wave_history_len = 0;
    }

    /// The wave elevation (m, up) at the hull's reference point, at the position the wave loads
    /// are computed for (the lagged pose of [`Plant::step`]), now; 0 without waves.
    pub fn wave_elevation(&self) -> f64 {
        self.waves.as_ref().map_or(0.0, WaveField::elevation)
    }

    /// Body accelerations ν̇ at the start of the last step (m/s², rad/s²).
    pub fn body_acceleration(&self) -> [f64; 6] {
        self.state.accel
    }

    /// First- and second-order wave loads at the start of the last step (body axes, CoG).
    pub fn wave_loads(&self) -> ([f64; 6], [f64; 6]) {
        (self.state.loads.env.wave1[0], self.state.loads.env.wave2[0])
    }

    /// The spectrum's mean drift at the barge's current relative heading (body axes, CoG; N,
    /// N·m): [`WaveField::mean_drift`], what the second-order load averages to over a long
    /// record at this heading. Zeros without waves or with the drift off.
    pub fn spectral_mean_drift(&self) -> [f64; 6] {
        match &self.waves {
            Some(w) if self.params.drift_on => w.mean_drift(relative_heading(
                w.beta_rad,
                self.state.wave_pose[1][2],
                self.params.psi0,
            )),
            _ => [0.0; 6],
        }
    }

    /// The 3-DOF model for the controller.
    pub fn controller_model(&self) -> ControllerModel {
        let idx = [0usize, 1, 5];
        let m = Matrix3::from_fn(|a, b| self.params.mass[(idx[a], idx[b])]);
        let d = Matrix3::from_fn(|a, b| self.params.damping[(idx[a], idx[b])]);
        ControllerModel { mass: m, damping: d }
    }

    /// The wind speed at the current time (m/s): the mean speed, plus the gusts if any. Negative
    /// if a gust has reversed the wind (not with the NPD spectrum at realistic speeds).
    pub fn wind_speed_mps(&self) -> f64 {
        self.state.wind_now_mps
    }

    /// The wind load at the current state and time (body axes, about the CoG; N, N·m): the
    /// load the step applies at its start.
    pub fn wind_load(&self) -> [f64; 6] {
        let y = &self.state.y;
        let mut eta_dot = [0.0; 6];
        let (spsi, cpsi) = kinematics_sc(&y[..6], &y[6..12], &mut eta_dot);
        let u = self.wind_speed_mps();
        let unit = self.params.wind_unit_ne;
        let wind_ne = [unit[0] * u, unit[1] * u];
        flow_load(&self.params.wind, wind_ne, [eta_dot[0], eta_dot[1]], spsi, cpsi)
    }

    /// The current load at the current state (body axes, about the CoG; N, N·m): the load the
    /// step applies at its start.
    pub fn current_load(&self) -> [f64; 6] {
        let (y, p) = (&self.state.y, &self.params);
        let mut eta_dot = [0.0; 6];
        let (spsi, cpsi) = kinematics_sc(&y[..6], &y[6..12], &mut eta_dot);
        flow_load(&p.current, p.current_ne, [eta_dot[0], eta_dot[1]], spsi, cpsi)
    }

    /// A sensor sample of the CoG state (true values, all valid), wind as measured at rest (the
    /// instantaneous speed, gusts included: [`Plant::wind_speed_mps`]).
    pub fn sensor_sample(&self, seq: u32, tick_us: u64) -> protocol::SensorSample {
        let e = self.eta();
        let v = self.nu();
        let u = self.wind_speed_mps();
        // a reversed wind is reported as a positive speed from the other side
        let towards = self.params.wind_unit_ne[1].atan2(self.params.wind_unit_ne[0]);
        let towards = if u < 0.0 { towards + std::f64::consts::PI } else { towards };
        protocol::SensorSample {
            seq,
            tick_us,
            north_m: e[0] as f32,
            east_m: e[1] as f32,
            down_m: e[2] as f32,
            roll_rad: e[3] as f32,
            pitch_rad: e[4] as f32,
            heading_rad: e[5] as f32,
            body_velocity: Some(protocol::BodyVelocity {
                u_mps: v[0] as f32,
                v_mps: v[1] as f32,
                w_mps: v[2] as f32,
            }),
            yaw_rate_radps: Some(v[5] as f32),
            wind_speed_mps: u.abs() as f32,
            wind_from_rad: wrap_pi(towards + std::f64::consts::PI) as f32,
            valid: protocol::valid::ALL,
        }
    }

    /// Thruster feedback; an error if there are more than [`protocol::MAX_THRUSTERS`]
    /// thrusters (rather than dropping some silently).
    pub fn thruster_feedback(&self, seq: u32, tick_us: u64) -> Result<protocol::ThrusterFeedback> {
        let mut fb = protocol::ThrusterFeedback { seq, tick_us, thrusters: Default::default() };
        for t in &self.state.thrusters {
            let status = match t.fault {
                ThrusterFault::None => protocol::ThrusterStatus::Available,
                ThrusterFault::Trip => protocol::ThrusterStatus::Tripped,
                _ => protocol::ThrusterStatus::Degraded,
            };
            fb.thrusters
                .push(protocol::ThrusterState {
                    thrust_n: t.thrust_n as f32,
                    azimuth_rad: t.azimuth_rad as f32,
                    status,
                })
                .map_err(|_| {
                    PlantError::invalid(format!("more than {} thrusters", protocol::MAX_THRUSTERS))
                })?;
        }
        Ok(fb)
    }

    /// Mass matrix `M_RB + A∞` about the CoG (6×6).
    pub fn mass_matrix(&self) -> Matrix6<f64> {
        self.params.mass
    }

    /// Linear damping (viscous + external) about the CoG (6×6).
    pub fn linear_damping(&self) -> Matrix6<f64> {
        self.params.damping
    }

    /// Restoring matrix about the CoG (6×6).
    pub fn restoring_matrix(&self) -> Matrix6<f64> {
        self.params.restoring
    }

    /// The gusts, if any.
    pub fn gust_field(&self) -> Option<&GustField> {
        self.gusts.as_ref()
    }

    /// The wave field, if any.
    pub fn wave_field(&self) -> Option<&WaveField> {
        self.waves.as_ref()
    }
}
