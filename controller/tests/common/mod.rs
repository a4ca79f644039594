//! A nominal 3-DOF vessel for the controller's own closed-loop tests (not the plant crate):
//! M ν̇ = −D ν + τ + Jᵀ(ψ) d_earth, η̇ = J(ψ) ν, RK4 at 0.05 s with τ held over each controller
//! period (zero-order hold), so the loop is sampled exactly as on the rig.
#![allow(dead_code, clippy::unwrap_used, clippy::expect_used)]

use controller::{Controller, ControllerConfig, Real};
use nalgebra::{Matrix3, Vector3};
use protocol::{
    ActuatorCommand, BodyVelocity, ControlLaw, SensorSample, Setpoint, ThrusterFeedback,
    ThrusterState, ThrusterStatus, ToController, valid,
};

/// A barge of the paper's size (52,507 t): M = M_RB + A∞ with a sway–yaw coupling, and a
/// linear damping of about 0.5 % (surge) and 1 % (sway, yaw) of the inertia per second.
pub const MASS: [[f64; 3]; 3] = [[5.5e7, 0.0, 0.0], [0.0, 8.4e7, 4.0e8], [0.0, 4.0e8, 1.55e11]];
/// Linear damping D.
pub const DAMPING: [[f64; 3]; 3] = [[2.7e5, 0.0, 0.0], [0.0, 8.4e5, 0.0], [0.0, 0.0, 1.5e9]];

pub fn m() -> Matrix3<f64> {
    Matrix3::from_row_slice(&[MASS[0], MASS[1], MASS[2]].concat())
}
pub fn d() -> Matrix3<f64> {
    Matrix3::from_row_slice(&[DAMPING[0], DAMPING[1], DAMPING[2]].concat())
}

pub fn rot(psi: f64) -> Matrix3<f64> {
    let (s, c) = psi.sin_cos();
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

#[derive(Clone, Debug)]
pub struct Vessel {
    pub eta: Vector3<f64>,
    pub nu: Vector3<f64>,
    pub m_inv: Matrix3<f64>,
    pub d: Matrix3<f64>,
    /// Earth-frame disturbance (N, N, N·m).
    pub dist: Vector3<f64>,
}

impl Vessel {
    pub fn new(eta: Vector3<f64>) -> Self {
        Vessel {
            eta,
            nu: Vector3::zeros(),
            m_inv: m().try_inverse().unwrap(),
            d: d(),
            dist: Vector3::zeros(),
        }
    }

    fn f(
        &self,
        eta: &Vector3<f64>,
        nu: &Vector3<f64>,
        tau: &Vector3<f64>,
    ) -> (Vector3<f64>, Vector3<f64>) {
        let j = rot(eta.z);
        (j * nu, self.m_inv * (-self.d * nu + tau + j.transpose() * self.dist))
    }

    /// Advances `dt` (s) in `n` RK4 steps with τ held.
    pub fn advance(&mut self, tau: &Vector3<f64>, dt: f64, n: usize) {
        let h = dt / n as f64;
        for _ in 0..n {
            let (e, v) = (self.eta, self.nu);
            let (k1e, k1v) = self.f(&e, &v, tau);
            let (k2e, k2v) = self.f(&(e + k1e * (h / 2.0)), &(v + k1v * (h / 2.0)), tau);
            let (k3e, k3v) = self.f(&(e + k2e * (h / 2.0)), &(v + k2v * (h / 2.0)), tau);
            let (k4e, k4v) = self.f(&(e + k3e * h), &(v + k3v * h), tau);
            self.eta += (k1e + k2e * 2.0 + k3e * 2.0 + k4e) * (h / 6.0);
            self.nu += (k1v + k2v * 2.0 + k3v * 2.0 + k4v) * (h / 6.0);
        }
    }

    pub fn sample(&self, seq: u32, tick_us: u64) -> SensorSample {
        SensorSample {
            seq,
            tick_us,
            north_m: self.eta.x as f32,
            east_m: self.eta.y as f32,
            down_m: 0.0,
            roll_rad: 0.0,
            pitch_rad: 0.0,
            heading_rad: self.eta.z as f32,
            body_velocity: Some(BodyVelocity {
                u_mps: self.nu.x as f32,
                v_mps: self.nu.y as f32,
                w_mps: 0.0,
            }),
            yaw_rate_radps: Some(self.nu.z as f32),
            wind_speed_mps: 0.0,
            wind_from_rad: 0.0,
            valid: valid::POSITION_NE | valid::HEADING | valid::BODY_VELOCITY | valid::YAW_RATE,
        }
    }
}

pub fn tau_of(cmd: &ActuatorCommand) -> Vector3<f64> {
    Vector3::new(f64::from(cmd.tau[0]), f64::from(cmd.tau[1]), f64::from(cmd.tau[2]))
}

pub fn paper_cfg(law: ControlLaw) -> ControllerConfig {
    ControllerConfig::paper(MASS, DAMPING, law)
}

/// One record of a closed-loop run.
#[derive(Clone, Debug)]
pub struct Rec {
    pub t_s: f64,
    pub eta: Vector3<f64>,
    pub nu: Vector3<f64>,
    pub cmd: ActuatorCommand,
}

/// Runs `ctl` against a vessel starting at `eta0` for `steps` periods, setpoint at the origin.
/// `each` sees the controller after every step, and may change the vessel's disturbance. In
/// thrusters mode the vessel gets the τ the commands produce (ideal thrusters, which report what
/// they were told).
pub fn run<T: Real>(
    ctl: &mut Controller<T>,
    v: &mut Vessel,
    steps: usize,
    mut each: impl FnMut(usize, &Controller<T>, &mut Vessel),
) -> Vec<Rec> {
    let h_us = ctl.period_us();
    let h = h_us as f64 * 1e-6;
    let mut out = Vec::with_capacity(steps);
    let mut last_cmd: Option<ActuatorCommand> = None;
    for k in 0..steps {
        let now = k as u64 * h_us;
        let mut inbox = Vec::new();
        if k == 0 {
            inbox.push(ToController::Setpoint(Setpoint {
                north_m: 0.0,
                east_m: 0.0,
                heading_rad: 0.0,
            }));
        }
        inbox.push(ToController::Sensor(v.sample(k as u32, now)));
        if let Some(c) = &last_cmd
            && !c.thrusters.is_empty()
        {
            let mut fb =
                ThrusterFeedback { seq: k as u32, tick_us: now, thrusters: heapless::Vec::new() };
            for t in &c.thrusters {
                fb.thrusters
                    .push(ThrusterState {
                        thrust_n: t.thrust_n,
                        azimuth_rad: t.azimuth_rad,
                        status: ThrusterStatus::Available,
                    })
                    .unwrap();
            }
            inbox.push(ToController::Thrusters(fb));
        }
        let cmd = ctl.step(now, &inbox);
        each(k, ctl, v);
        let tau = if cmd.thrusters.is_empty() {
            tau_of(&cmd)
        } else {
            let thr: Vec<T> = cmd.thrusters.iter().map(|t| T::from_wire(t.thrust_n)).collect();
            let az: Vec<T> = cmd.thrusters.iter().map(|t| T::from_wire(t.azimuth_rad)).collect();
            let t = ctl.allocator().tau_of(&thr, &az);
            Vector3::new(to64(t.x), to64(t.y), to64(t.z))
        };
        out.push(Rec { t_s: k as f64 * h, eta: v.eta, nu: v.nu, cmd: cmd.clone() });
        v.advance(&tau, h, 2);
        last_cmd = Some(cmd);
    }
    out
}

pub fn to64<T: Real>(x: T) -> f64 {
    x.to_f64()
}

/// A small deterministic generator (xorshift64*), so that the tests need no extra crates.
pub struct Rng(pub u64);
impl Rng {
    pub fn next_u64(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    /// Uniform in [lo, hi).
    pub fn uni(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * ((self.next_u64() >> 11) as f64 / (1u64 << 53) as f64)
    }
    pub fn vec3(&mut self, s: f64) -> Vector3<f64> {
        Vector3::new(self.uni(-s, s), self.uni(-s, s), self.uni(-s, s))
    }
}
