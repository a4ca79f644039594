//! A toy plant and controller that exercise the harness without the DP model.
//!
//! **Not the DP model.** [`ToyPlant`] is a rigid body in the horizontal plane with linear
//! damping and no waves, wind or current; [`ToyController`] is a PD law on position and
//! heading. They exist so that the loop, links, impairments, recording and replay are tested
//! end to end with real protocol messages, and they are what `hil run --toy` runs. The real
//! simulator and firmware come from the `plant` and `controller` crates.
//!
//! Verification: with the PD gains below the closed loop is a damped second-order system per
//! axis (ω_n = 0.1 rad/s, ζ = 0.7 plus the plant's own damping), so from a 10 m offset the
//! error must decay by more than a factor of 100 within 100 s; see the test in
//! `crate::engine::lockstep`.

use protocol::{
    ActuatorCommand, HandshakeResult, Hello, HelloReply, Role, SensorSample, ToController, ToPlant,
    alarm, status, valid,
};

use crate::engine::sides::{ControllerSide, PlantSide};

/// Mass of the toy body (kg): a small barge.
pub const TOY_MASS_KG: f64 = 1.0e6;
/// Yaw moment of inertia of the toy body (kg·m²).
pub const TOY_INERTIA_KGM2: f64 = 1.0e9;
/// Linear damping in surge and sway (N per m/s).
pub const TOY_DAMPING_NSPM: f64 = 1.0e4;
/// Linear damping in yaw (N·m per rad/s).
pub const TOY_YAW_DAMPING_NMSPRAD: f64 = 1.0e7;
/// Closed-loop natural frequency the toy PD gains are designed for (rad/s).
pub const TOY_OMEGA_N_RADPS: f64 = 0.1;
/// Closed-loop damping ratio the toy PD gains are designed for.
pub const TOY_ZETA: f64 = 0.7;

/// The toy plant. Starts at `north_m`, `east_m`, `heading_rad` at rest.
#[derive(Debug, Clone)]
pub struct ToyPlant {
    /// North position (m).
    pub north_m: f64,
    /// East position (m).
    pub east_m: f64,
    /// Heading (rad).
    pub heading_rad: f64,
    /// North velocity (m/s).
    pub vn_mps: f64,
    /// East velocity (m/s).
    pub ve_mps: f64,
    /// Yaw rate (rad/s).
    pub r_radps: f64,
    /// The force in use, body frame [X (N), Y (N), N (N·m)].
    pub tau: [f64; 3],
    seq: u32,
    hello_sent: bool,
    /// Commands received.
    pub commands: u64,
    /// Replies to the handshake received, and whether the last accepted it.
    pub handshake: Option<HandshakeResult>,
}

impl ToyPlant {
    /// A plant at rest at the given pose.
    pub fn new(north_m: f64, east_m: f64, heading_rad: f64) -> Self {
        Self {
            north_m,
            east_m,
            heading_rad,
            vn_mps: 0.0,
            ve_mps: 0.0,
            r_radps: 0.0,
            tau: [0.0; 3],
            seq: 0,
            hello_sent: false,
            commands: 0,
            handshake: None,
        }
    }

    /// Distance from the origin (m).
    pub fn offset_m(&self) -> f64 {
        self.north_m.hypot(self.east_m)
    }
}

impl PlantSide for ToyPlant {
    fn sample(&mut self, now_us: u64, out: &mut Vec<ToController>) {
        if !self.hello_sent {
            out.push(ToController::Hello(Hello::new(Role::Plant)));
            self.hello_sent = true;
        }
        let s = SensorSample {
            seq: self.seq,
            tick_us: now_us,
            north_m: self.north_m as f32,
            east_m: self.east_m as f32,
            down_m: 0.0,
            roll_rad: 0.0,
            pitch_rad: 0.0,
            heading_rad: self.heading_rad as f32,
            body_velocity: None,
            yaw_rate_radps: Some(self.r_radps as f32),
            wind_speed_mps: 0.0,
            wind_from_rad: 0.0,
            valid: valid::POSITION_NE | valid::HEADING | valid::YAW_RATE,
        };
        self.seq = self.seq.wrapping_add(1);
        out.push(ToController::Sensor(s));
    }

    fn receive(&mut self, _now_us: u64, msg: &ToPlant) {
        match msg {
            ToPlant::Command(c) => {
                self.commands += 1;
                self.tau = c.tau.map(f64::from);
            }
            ToPlant::HelloReply(r) => self.handshake = Some(r.result),
            // The toy plant loads no configuration.
            ToPlant::Heartbeat(_) | ToPlant::ConfigReply(_) | ToPlant::StepTime(_) => {}
        }
    }

    fn step(&mut self, _now_us: u64, dt_us: u64) {
        let dt_s = dt_us as f64 * 1e-6;
        let (s, c) = self.heading_rad.sin_cos();
        // Body force to NED: x forward along the heading, y to starboard.
        let f_n = c * self.tau[0] - s * self.tau[1];
        let f_e = s * self.tau[0] + c * self.tau[1];
        // Semi-implicit Euler: velocities first, then positions with the new velocities.
        self.vn_mps += dt_s * (f_n - TOY_DAMPING_NSPM * self.vn_mps) / TOY_MASS_KG;
        self.ve_mps += dt_s * (f_e - TOY_DAMPING_NSPM * self.ve_mps) / TOY_MASS_KG;
        self.r_radps +=
            dt_s * (self.tau[2] - TOY_YAW_DAMPING_NMSPRAD * self.r_radps) / TOY_INERTIA_KGM2;
        self.north_m += dt_s * self.vn_mps;
        self.east_m += dt_s * self.ve_mps;
        self.heading_rad += dt_s * self.r_radps;
    }
}

/// The toy PD controller holding the origin at heading 0.
#[derive(Debug, Clone, Default)]
pub struct ToyController {
    latest: Option<SensorSample>,
    previous: Option<SensorSample>,
    pending_reply: Option<HelloReply>,
    seq: u32,
    /// Samples received.
    pub samples: u64,
}

impl ToyController {
    /// A controller that has seen nothing yet.
    pub fn new() -> Self {
        Self::default()
    }
}

/// Time after which the toy controller flags its sensor as timed out (µs).
pub const TOY_SENSOR_TIMEOUT_US: u64 = 300_000;

impl ControllerSide for ToyController {
    fn receive(&mut self, _now_us: u64, msg: &ToController) {
        match msg {
            ToController::Hello(h) => {
                self.pending_reply = Some(HelloReply::answering(h, 0));
            }
            ToController::Sensor(s) => {
                self.samples += 1;
                // Older or repeated samples (reordered, duplicated, frozen) are not news.
                if self.latest.is_none_or(|l| s.tick_us > l.tick_us) {
                    self.previous = self.latest.replace(*s);
                }
            }
            _ => {}
        }
    }

    fn step(&mut self, now_us: u64, out: &mut Vec<ToPlant>) {
        if let Some(r) = self.pending_reply.take() {
            out.push(ToPlant::HelloReply(r));
        }
        let Some(s) = self.latest else { return };
        let kp = TOY_MASS_KG * TOY_OMEGA_N_RADPS * TOY_OMEGA_N_RADPS;
        let kd = 2.0 * TOY_ZETA * TOY_OMEGA_N_RADPS * TOY_MASS_KG;
        let kp_yaw = TOY_INERTIA_KGM2 * TOY_OMEGA_N_RADPS * TOY_OMEGA_N_RADPS;
        let kd_yaw = 2.0 * TOY_ZETA * TOY_OMEGA_N_RADPS * TOY_INERTIA_KGM2;
        let (vn, ve) = match self.previous {
            Some(p) if s.tick_us > p.tick_us => {
                let dt_s = (s.tick_us - p.tick_us) as f64 * 1e-6;
                (f64::from(s.north_m - p.north_m) / dt_s, f64::from(s.east_m - p.east_m) / dt_s)
            }
            _ => (0.0, 0.0),
        };
        let f_n = -kp * f64::from(s.north_m) - kd * vn;
        let f_e = -kp * f64::from(s.east_m) - kd * ve;
        let psi = f64::from(s.heading_rad);
        let r = f64::from(s.yaw_rate_radps.unwrap_or(0.0));
        let (sn, cs) = psi.sin_cos();
        let tau = [
            (cs * f_n + sn * f_e) as f32,
            (-sn * f_n + cs * f_e) as f32,
            (-kp_yaw * psi - kd_yaw * r) as f32,
        ];
        let mut alarms = 0;
        if now_us.saturating_sub(s.tick_us) > TOY_SENSOR_TIMEOUT_US {
            alarms |= alarm::SENSOR_TIMEOUT;
        }
        out.push(ToPlant::Command(ActuatorCommand {
            seq: self.seq,
            tick_us: now_us,
            answers_seq: s.seq,
            tau,
            thrusters: heapless::Vec::new(),
            status: status::ACTIVE | status::TAU_ONLY,
            alarms,
            post_failure_utilisation: heapless::Vec::new(),
        }));
        self.seq = self.seq.wrapping_add(1);
    }
}
