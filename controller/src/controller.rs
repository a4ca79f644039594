//! The runtime controller and its fixed-period step.

use heapless::Vec;
use nalgebra::{ComplexField, Matrix3, Vector3};
use protocol::{
    ActuatorCommand, ControlLaw, MAX_GROUPS, MAX_THRUSTERS, ModeSelect, PathSegment, SensorSample,
    Setpoint, ThrusterCommand, ThrusterFeedback, ThrusterStatus, ToController, alarm, status,
    valid,
};

use crate::allocation::{Allocator, AllocatorState, Kind, Thruster};
use crate::capability::Capability;
use crate::config::{
    Actuation, ControllerConfig, DesignReport, Estimator, InputConfig, ObrcConfig,
    PassiveObserverConfig, PidConfig, ThrusterMonitorConfig, WindFeedForward,
};
use crate::consequence::{ConsequenceCheck, ConsequenceState};
use crate::math::{
    Real, Yaw, all_finite, clamp, mat_vec, mat3, norm3, to_f32x3, us_to_s, vec3, wrap_pi,
};
use crate::obrc::{DesignModel, Obrc, ObrcGains, ObrcState};
use crate::pid::{Pid, PidGains, PidState, advances, winding_direction};
use crate::reference::{Reference, ReferenceLimits, ReferenceModel};
use crate::wave_filter::{
    ObserverModel, PassiveObserver, PassiveObserverGains, PassiveObserverState,
};

/// What the controller is doing about its position input.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// No sample accepted yet: zero thrust, not active.
    WaitingForSensor,
    /// Running on fresh samples.
    Normal,
    /// No fresh sample this period: the estimator predicts the position (bounded time).
    DeadReckoning,
    /// The dead-reckoning time ran out: zero thrust, thrusters at their azimuths.
    FailSafe,
}

/// Counters of what the input checking did (nothing is dropped without being counted).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Diagnostics {
    /// Sensor samples accepted.
    pub sensor_accepted: u32,
    /// Samples rejected for non-finite, out-of-range values or missing validity flags.
    pub sensor_invalid: u32,
    /// Samples older than the timeout when they arrived.
    pub sensor_stale: u32,
    /// Samples with a repeated sequence number (ignored).
    pub sensor_duplicate: u32,
    /// Samples older in sequence than one already accepted (ignored).
    pub sensor_out_of_order: u32,
    /// Gaps in the sequence numbers (samples lost).
    pub sensor_seq_gaps: u32,
    /// Samples rejected for a position jump.
    pub sensor_jumps: u32,
    /// Thruster feedback messages rejected (wrong length, non-finite values).
    pub feedback_rejected: u32,
    /// Operator messages rejected.
    pub operator_rejected: u32,
    /// `Hello` and `Config` messages seen by `step` (the handshake and a configuration load are
    /// the caller's; they are ignored).
    pub hello_ignored: u32,
    /// Steps whose tick was not one period after the previous step's.
    pub irregular_steps: u32,
    /// Steps whose demand was not finite or beyond [`MAX_TAU`] (zero thrust, `FAIL_SAFE`).
    pub numeric_faults: u32,
}

/// Largest |τ| component accepted from a law (N or N·m): 10¹⁵, a million times any vessel's
/// thrust, and far inside f32's range.
pub const MAX_TAU: f64 = 1e15;

#[derive(Debug, Clone, Copy, PartialEq)]
struct Meas<T: Real> {
    pos: Vector3<T>,
    vel_body: Option<Vector3<T>>,
    wind: Option<(T, T)>,
    seq: u32,
    tick_us: u64,
}

/// A sample's optional inputs, each when present and valid.
#[derive(Debug, Clone, Copy, PartialEq)]
struct OptionalInputs<T: Real> {
    /// Body velocity (m/s, m/s, rad/s).
    vel_body: Option<Vector3<T>>,
    /// Wind speed (m/s) and the direction it comes from (rad).
    wind: Option<(T, T)>,
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct WindFf<T: Real> {
    k: T,
    af: T,
    al: T,
    l: T,
    cx: T,
    cy: T,
    cn: T,
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct ThrusterTrack<T: Real> {
    tripped: bool,
    /// The thruster reports itself degraded: alarmed, but kept in the allocation.
    degraded: bool,
    dropped: bool,
    fb_thrust_n: T,
    fb_azimuth_rad: T,
    exp_thrust_n: T,
    exp_azimuth_rad: T,
    mismatch_since_us: Option<u64>,
}

/// Spacing of the thruster monitor's history of expected states (µs): 1 s. The expected thrust
/// is a first-order lag of seconds and the azimuth turns at a fraction of a radian per second,
/// so linear interpolation between entries is well inside the monitor's tolerances.
pub const EXPECTED_HISTORY_STEP_US: u64 = 1_000_000;
/// Entries of that history: 32, reaching 31 s back, beyond the sensor delays any law here
/// holds position with (docs/VALIDATION.md, "delay margin").
pub const EXPECTED_HISTORY_LEN: usize = 32;

/// One entry of the monitor's history: the expected (thrust N, azimuth rad) per thruster at
/// `tick_us`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct ExpectedState<T: Real> {
    tick_us: u64,
    state: [(T, T); MAX_THRUSTERS],
}

/// A ring of [`ExpectedState`]s, one every [`EXPECTED_HISTORY_STEP_US`], newest last.
#[derive(Debug, Clone, Copy, PartialEq)]
struct ExpectedHistory<T: Real> {
    ring: [ExpectedState<T>; EXPECTED_HISTORY_LEN],
    /// The slot the next entry goes to.
    next: usize,
    len: usize,
    /// The time of the newest expectation, recorded or not (µs).
    newest_us: Option<u64>,
}

/// Where the expectation for a feedback's time stamp lies.
#[derive(Debug, Clone, Copy, PartialEq)]
enum ExpectedAt<T: Real> {
    /// Within half a period of the newest expectation: that one (the thruster tracks).
    Now,
    /// Between two recorded entries (or the newest expectation), the fraction of the way.
    Past([(T, T); MAX_THRUSTERS], [(T, T); MAX_THRUSTERS], T),
    /// Older than the history, or nothing recorded yet.
    Unknown,
}

impl<T: Real> ExpectedHistory<T> {
    fn new() -> Self {
        let z = T::c(0.0);
        let e = ExpectedState { tick_us: 0, state: [(z, z); MAX_THRUSTERS] };
        ExpectedHistory { ring: [e; EXPECTED_HISTORY_LEN], next: 0, len: 0, newest_us: None }
    }

    /// Records the expectation for `tick_us` when the newest entry is at least a history step
    /// older.
    fn record(&mut self, tick_us: u64, thr: &[ThrusterTrack<T>; MAX_THRUSTERS]) {
        self.newest_us = Some(tick_us);
        let last = self.next.checked_sub(1).unwrap_or(EXPECTED_HISTORY_LEN - 1);
        let due = self.len == 0
            || self
                .ring
                .get(last)
                .is_some_and(|e| tick_us >= e.tick_us.saturating_add(EXPECTED_HISTORY_STEP_US));
        if !due {
            return;
        }
        if let Some(slot) = self.ring.get_mut(self.next) {
            slot.tick_us = tick_us;
            for (s, t) in slot.state.iter_mut().zip(thr.iter()) {
                *s = (t.exp_thrust_n, t.exp_azimuth_rad);
            }
        }
        self.next = (self.next + 1) % EXPECTED_HISTORY_LEN;
        self.len = (self.len + 1).min(EXPECTED_HISTORY_LEN);
    }

    /// The expectation at `t_us` in a loop of period `period_us`: the newest one when `t_us`
    /// is within half a period of it, else the two entries around `t_us`, the newest
    /// expectation (`thr`'s) counting as the last entry.
    fn at(
        &self,
        t_us: u64,
        period_us: u64,
        thr: &[ThrusterTrack<T>; MAX_THRUSTERS],
    ) -> ExpectedAt<T> {
        let Some(newest) = self.newest_us else { return ExpectedAt::Unknown };
        if t_us.saturating_add(period_us / 2) >= newest {
            return ExpectedAt::Now;
        }
        let z = T::c(0.0);
        let mut live = ExpectedState { tick_us: newest, state: [(z, z); MAX_THRUSTERS] };
        for (s, t) in live.state.iter_mut().zip(thr.iter()) {
            *s = (t.exp_thrust_n, t.exp_azimuth_rad);
        }
        // Walk from the newest recorded entry back to the first at or before t_us.
        let mut later = &live;
        for k in 1..=self.len {
            let idx = (self.next + EXPECTED_HISTORY_LEN - k) % EXPECTED_HISTORY_LEN;
            let Some(e) = self.ring.get(idx) else { return ExpectedAt::Unknown };
            if e.tick_us <= t_us {
                if later.tick_us <= e.tick_us {
                    return ExpectedAt::Past(e.state, e.state, z);
                }
                let frac = us_to_s::<T>(t_us - e.tick_us) / us_to_s::<T>(later.tick_us - e.tick_us);
                return ExpectedAt::Past(e.state, later.state, frac);
            }
            later = e;
        }
        ExpectedAt::Unknown
    }
}

/// The expectation the fraction `frac` of the way from `a` to `b` (thrust N, azimuth rad; the
/// azimuth the short way round).
fn interpolate<T: Real>(a: &(T, T), b: &(T, T), frac: T) -> (T, T) {
    (a.0 + (b.0 - a.0) * frac, wrap_pi(a.1 + wrap_pi(b.1 - a.1) * frac))
}

/// The runtime controller in scalar `T` (`f32` target, `f64` host). Build it with
/// [`ControllerConfig::try_build`]; drive it with [`Controller::step`].
///
/// Its parameters (fixed at the build) and its state are separate types: the step borrows the
/// parameters immutably and the state mutably, as each law's step does.
#[derive(Debug, Clone)]
pub struct Controller<T: Real> {
    params: Params<T>,
    state: State<T>,
}

/// What the build fixes: the laws', the estimator's and the input checks' parameters.
#[derive(Debug, Clone)]
struct Params<T: Real> {
    period_us: u64,
    h_s: T,
    /// The thrust allocator: the thruster layout.
    alloc: Allocator<T>,
    /// The consequence analysis (thrusters actuation with redundancy groups only).
    consequence: Option<ConsequenceCheck<T>>,
    obrc: Obrc<T>,
    wind_ff: Option<WindFf<T>>,
    /// The integral disturbance estimate's gain (s⁻³) and limit (m/s², m/s², rad/s²).
    dist_gain: Option<(Vector3<T>, Vector3<T>)>,
    pid: Pid<T>,
    /// The passive observer, when it is the estimator.
    po: Option<PassiveObserver<T>>,
    actuation: Actuation,
    monitor: ThrusterMonitorConfig,
    /// The per-period factor of the expected thrusters' first-order lag (–).
    lag_alpha: T,
    ref_lim: ReferenceLimits<T>,
    input: InputConfig,
    /// The `f64` settings the step uses, in `T` once at the build (a conversion in the step is
    /// soft-float on the M4F).
    step_lim: StepLimits<T>,
    /// The range limits of `input` in the wire's precision, so that checking a sample costs no
    /// double-precision (soft-float on the M4F) arithmetic.
    wire_lim: WireLimits,
    digest: u64,
    report: DesignReport,
}

/// What the step changes.
#[derive(Debug, Clone)]
struct State<T: Real> {
    /// The azimuths last commanded.
    alloc: AllocatorState<T>,
    law: ControlLaw,
    enabled: bool,
    mode: Mode,
    operator_ack: bool,
    /// The last operator move accepted (setpoint or path). A repeat of it is a no-op, so an
    /// operator station may resend its command for robustness without restarting the move.
    last_move: Option<LastMove>,
    cmd_seq: u32,
    first_step_us: Option<u64>,
    last_step_us: Option<u64>,
    last_seq: Option<u32>,
    last_meas: Option<Meas<T>>,
    last_good_us: Option<u64>,
    good_count: u32,
    heading_changed_us: u64,
    vel_fd_earth: Vector3<T>,
    est_pos: Vector3<T>,
    est_vel_body: Vector3<T>,
    po: Option<PassiveObserverState<T>>,
    obrc: Option<ObrcState<T>>,
    rho1: T,
    /// J(ψ) of the last heading rotated by: the estimator, the law and the observer of one
    /// step rotate by the same heading, so they share one (sin, cos).
    yaw: Yaw<T>,
    b_hat: Vector3<T>,
    pid: PidState<T>,
    reference: ReferenceModel<T>,
    last_ref: Reference<T>,
    last_eta: Vector3<T>,
    last_tau_applied: Vector3<T>,
    /// The laws' integrators' wind-up direction from the last allocation
    /// ([`crate::pid::winding_direction`]); zero when it was not saturated.
    winding: Vector3<T>,
    thr: [ThrusterTrack<T>; MAX_THRUSTERS],
    consequence: ConsequenceState<T>,
    last_fb_us: Option<u64>,
    /// The time stamp of the last accepted thruster feedback (µs): the plant's time of the
    /// state it reports, earlier than its arrival by the sensor path's delay.
    last_fb_tick_us: u64,
    fb_fresh: bool,
    /// The thruster states expected in the recent past, for the feedback of that time.
    expected: ExpectedHistory<T>,
    last_hb_us: Option<u64>,
    event_until_us: [u64; 16],
    diag: Diagnostics,
}

/// The alarms raised by an event and held for `event_alarm_hold_us` (see `Params::event`).
const EVENT_ALARMS: [u32; 4] =
    [alarm::SENSOR_INVALID, alarm::SENSOR_SEQ_GAP, alarm::POSITION_JUMP, alarm::OPERATOR_INVALID];

/// What the law stage of a step hands to the later stages.
#[derive(Debug, Clone, Copy)]
struct Demand<T: Real> {
    /// τ demanded (N, N, N·m); zero when no law is running.
    tau: Vector3<T>,
    /// The status word so far.
    flags: u32,
    /// The error η the law saw; the observer advances on it.
    eta: Vector3<T>,
    /// The rotation J(ψ) the law used.
    yaw: Yaw<T>,
}

/// What the actuation stage of a step delivered.
#[derive(Debug, Clone)]
struct Delivered<T: Real> {
    /// The thrusters' commands (empty in paper actuation).
    thrusters: Vec<ThrusterCommand, MAX_THRUSTERS>,
    /// τ the actuators produce (the demand in paper actuation).
    applied: Vector3<T>,
    /// The allocation could not meet the demand.
    saturated: bool,
}

/// The configuration values the step uses, converted once to the controller's scalar.
#[derive(Debug, Clone, Copy, PartialEq)]
struct StepLimits<T: Real> {
    max_speed_mps: T,
    position_jump_m: T,
    velocity_filter_s: T,
    thrust_tol_frac: T,
    azimuth_check_min_frac: T,
    azimuth_tol_rad: T,
    max_tau: T,
}

impl<T: Real> Controller<T> {
    pub(crate) fn from_checked(cfg: &ControllerConfig, report: DesignReport) -> Self {
        let params = Params::new(cfg, report);
        let state = State::new(cfg, &params.alloc);
        Controller { params, state }
    }

    /// One controller period at tick `now_us` (µs), consuming the messages that arrived since the
    /// previous call (in arrival order), returning the command to send.
    ///
    /// Call it once per period h_c. Several samples in one inbox are all checked; the newest
    /// accepted one is used. The same code runs in `f32` and `f64`.
    pub fn step(&mut self, now_us: u64, inbox: &[ToController]) -> ActuatorCommand {
        self.params.step(&mut self.state, now_us, inbox)
    }

    /// The position estimate the laws use: north, east (m), heading (rad), earth frame.
    pub fn position_estimate(&self) -> Vector3<T> {
        self.state.est_pos
    }

    /// The body velocity estimate (m/s, m/s, rad/s).
    pub fn velocity_estimate(&self) -> Vector3<T> {
        self.state.est_vel_body
    }

    /// The reference (desired position, heading and velocity) of the last step.
    pub fn reference(&self) -> Reference<T> {
        self.state.last_ref
    }

    /// The error η = estimate − reference of the last step (m, m, rad wrapped), earth frame.
    pub fn error(&self) -> Vector3<T> {
        self.state.last_eta
    }

    /// The OBRC observer state, when the OBRC is running.
    pub fn obrc_state(&self) -> Option<ObrcState<T>> {
        self.state.obrc
    }

    /// The OBRC gains in use.
    pub fn obrc_gains(&self) -> &ObrcGains<T> {
        &self.params.obrc.gains
    }

    /// ρ1 of the last OBRC step (s⁻¹).
    pub fn rho1(&self) -> T {
        self.state.rho1
    }

    /// The passive observer's state, when selected.
    pub fn passive_observer_state(&self) -> Option<PassiveObserverState<T>> {
        self.state.po
    }

    /// τ delivered in the last step (N, N, N·m): the demand in `paper` actuation, what the
    /// thrusters produce as pointed otherwise.
    pub fn tau_applied(&self) -> Vector3<T> {
        self.state.last_tau_applied
    }

    /// The input mode.
    pub fn mode(&self) -> Mode {
        self.state.mode
    }

    /// The running law.
    pub fn law(&self) -> ControlLaw {
        self.state.law
    }

    /// Input-checking counters.
    pub fn diagnostics(&self) -> Diagnostics {
        self.state.diag
    }

    /// The OBRC design conditions as evaluated at the build.
    pub fn design_report(&self) -> &DesignReport {
        &self.params.report
    }

    /// [`ControllerConfig::digest`] of the configuration this controller was built from.
    pub fn config_digest(&self) -> u64 {
        self.params.digest
    }

    /// Per thruster, `true` when it takes part in the allocation (not tripped, not dropped).
    pub fn thruster_available(&self) -> [bool; MAX_THRUSTERS] {
        let mut a = [false; MAX_THRUSTERS];
        for (x, t) in a.iter_mut().zip(self.state.thr.iter()).take(self.params.alloc.len()) {
            *x = !t.tripped && !t.dropped;
        }
        a
    }

    /// Returns a thruster dropped for a command/feedback mismatch to the allocation (an
    /// operator action). Returns `false` for an index outside the layout.
    pub fn reinstate_thruster(&mut self, index: usize) -> bool {
        if index >= self.params.alloc.len() {
            return false;
        }
        match self.state.thr.get_mut(index) {
            Some(t) => {
                t.dropped = false;
                t.mismatch_since_us = None;
                true
            }
            None => false,
        }
    }

    /// The consequence analysis and its state (the post-failure utilisation per group, the
    /// load checked), when the controller allocates to thrusters with redundancy groups.
    pub fn consequence(&self) -> Option<(&ConsequenceCheck<T>, &ConsequenceState<T>)> {
        self.params.consequence.as_ref().map(|c| (c, &self.state.consequence))
    }

    /// The allocator (the thruster layout).
    pub fn allocator(&self) -> &Allocator<T> {
        &self.params.alloc
    }

    /// The period h_c (µs).
    pub fn period_us(&self) -> u64 {
        self.params.period_us
    }
}

/// The OBRC's gains in `T`.
fn obrc_gains<T: Real>(o: &ObrcConfig) -> ObrcGains<T> {
    ObrcGains {
        k: vec3(&o.k_per_s),
        k1: vec3(&o.k1_per_s),
        rho: T::c(o.rho_per_s),
        alpha: T::c(o.alpha),
        lambda: vec3(&o.stiffness_weight),
        rho1_max: o.rho1_max_per_s.map(T::c),
    }
}

/// The PID's gains in `T`.
fn pid_gains<T: Real>(p: &PidConfig) -> PidGains<T> {
    PidGains {
        kp: vec3(&p.kp_per_s2),
        ki: vec3(&p.ki_per_s3),
        kd: vec3(&p.kd_per_s),
        integral_limit: vec3(&p.integral_limit),
    }
}

/// The passive observer's gains from its configuration and the vessel's mass matrix (whose
/// diagonal scales the bias and velocity injections).
fn passive_observer_gains<T: Real>(
    po: &PassiveObserverConfig,
    mass: &[[f64; 3]; 3],
) -> PassiveObserverGains<T> {
    let mdiag = [mass[0][0], mass[1][1], mass[2][2]];
    let w0: [f64; 3] = core::array::from_fn(|i| {
        2.0 * core::f64::consts::PI / po.wave_period_s.get(i).copied().unwrap_or(1.0)
    });
    let g = |f: &dyn Fn(usize) -> f64| -> Vector3<T> {
        Vector3::new(T::c(f(0)), T::c(f(1)), T::c(f(2)))
    };
    let at = |a: &[f64; 3], i: usize| a.get(i).copied().unwrap_or(0.0);
    let w0i = |i: usize| at(&w0, i);
    let wc = |i: usize| w0i(i) * at(&po.cutoff_ratio, i);
    let dz = |i: usize| at(&po.zeta_notch, i) - at(&po.zeta, i);
    PassiveObserverGains {
        omega0: g(&w0i),
        zeta: vec3(&po.zeta),
        k11: g(&|i| -2.0 * dz(i) * wc(i) / w0i(i)),
        k12: g(&|i| 2.0 * w0i(i) * dz(i)),
        k2: g(&wc),
        k3: g(&|i| at(&po.k3_per_s3, i) * at(&mdiag, i)),
        k4: g(&|i| at(&po.k4_per_s2, i) * at(&mdiag, i)),
        inv_t_bias: g(&|i| 1.0 / at(&po.bias_time_constant_s, i)),
    }
}

impl<T: Real> WindFf<T> {
    fn new(w: &WindFeedForward) -> Self {
        WindFf {
            k: T::c(0.5 * w.rho_air_kgpm3 * w.gain),
            af: T::c(w.frontal_area_m2),
            al: T::c(w.lateral_area_m2),
            l: T::c(w.length_m),
            cx: T::c(w.cx),
            cy: T::c(w.cy),
            cn: T::c(w.cn),
        }
    }
}

impl<T: Real> StepLimits<T> {
    fn new(cfg: &ControllerConfig) -> Self {
        StepLimits {
            max_speed_mps: T::c(cfg.input.max_speed_mps),
            position_jump_m: T::c(cfg.input.position_jump_m),
            velocity_filter_s: T::c(cfg.input.velocity_filter_s),
            thrust_tol_frac: T::c(cfg.allocation.monitor.thrust_tol_frac),
            azimuth_check_min_frac: T::c(cfg.allocation.monitor.azimuth_check_min_frac),
            azimuth_tol_rad: T::c(cfg.allocation.monitor.azimuth_tol_rad),
            max_tau: T::c(MAX_TAU),
        }
    }
}

impl<T: Real> Params<T> {
    /// The parameters of `cfg`, already checked (`report` is its design report).
    fn new(cfg: &ControllerConfig, report: DesignReport) -> Self {
        let m = mat3::<T>(&cfg.vessel.mass);
        let m_inv = m.try_inverse().unwrap_or_else(Matrix3::zeros);
        let d = mat3::<T>(&cfg.vessel.damping);
        let f = mat3::<T>(&cfg.obrc.design_stiffness);
        let dm = DesignModel { m, m_inv, d, f };
        let o = &cfg.obrc;
        let h = cfg.period_s();
        let h_s = T::c(h);
        let pid = Pid { gains: pid_gains(&cfg.pid), m, h_s };
        let po = match &cfg.estimator {
            Estimator::PassThrough => None,
            Estimator::PassiveObserver(po) => Some(PassiveObserver {
                gains: passive_observer_gains(po, &cfg.vessel.mass),
                model: ObserverModel { m_inv, d },
                h_s,
            }),
        };
        let mut ths: Vec<Thruster<T>, MAX_THRUSTERS> = Vec::new();
        for t in &cfg.thrusters {
            let _ = ths.push(Thruster::from_config(t));
        }
        let alloc = Allocator::new(&ths, T::c(cfg.allocation.hold_thrust_frac), h_s)
            .with_slack_weights(&vec3(&cfg.allocation.slack_weights));
        let consequence = (cfg.actuation == Actuation::Thrusters
            && !cfg.redundancy_groups.is_empty())
        .then(|| {
            ConsequenceCheck::new(
                Capability::new(&ths),
                &cfg.redundancy_groups,
                &cfg.consequence,
                h,
            )
        });
        let lag = cfg.allocation.monitor.expected_lag_s;
        let lag_alpha = if lag > 0.0 { T::c(1.0 - libm::exp(-h / lag)) } else { T::c(1.0) };
        let r = &cfg.reference;
        Params {
            period_us: cfg.period_us,
            h_s,
            alloc,
            consequence,
            obrc: Obrc { model: dm, gains: obrc_gains(o), h_s },
            wind_ff: o.wind_feed_forward.as_ref().map(WindFf::new),
            dist_gain: o.disturbance_estimate.map(|b| (vec3(&b.gain_per_s3), vec3(&b.limit_mps2))),
            pid,
            po,
            actuation: cfg.actuation,
            monitor: cfg.allocation.monitor,
            lag_alpha,
            ref_lim: ReferenceLimits {
                accel_mps2: T::c(r.accel_mps2),
                yaw_rate_radps: T::c(r.yaw_rate_radps),
                yaw_accel_radps2: T::c(r.yaw_accel_radps2),
                setpoint_speed_mps: T::c(r.setpoint_speed_mps),
            },
            input: cfg.input,
            step_lim: StepLimits::new(cfg),
            wire_lim: WireLimits::from(&cfg.input),
            digest: cfg.digest(),
            report,
        }
    }

    /// [`Controller::step`]: the stages of one period, in order. Out of line: inlined into the
    /// firmware's main loop (its only caller there) it costs about 3 % more instructions per
    /// step in the register spills. The stages are `#[inline(always)]`, so that the step
    /// compiles as one function, as it did when it was written in one piece.
    #[inline(never)]
    fn step(&self, st: &mut State<T>, now_us: u64, inbox: &[ToController]) -> ActuatorCommand {
        let first = self.start_period(st, now_us);
        let fresh = self.take_inbox(st, inbox, now_us);
        let mut alarms = self.position_input(st, fresh.as_ref(), now_us, first);
        alarms |= self.supervise(st, now_us, first);
        let mut demand = self.demand(st, now_us);
        // The command is assembled at the end, so that only the thruster list is moved out of
        // the step, not a finished `ActuatorCommand` (a `memcpy` of all of it on the M4F).
        let (seq, answers_seq) = st.next_command_seq();
        let out = self.actuate(st, &demand.tau, &mut demand.flags);
        if out.saturated {
            demand.flags |= status::SATURATED;
            alarms |= alarm::CAPACITY;
        }
        let post_failure_utilisation = self.check_consequence(st, &out, demand.flags, &mut alarms);
        self.advance_observers(st, &demand, &out);
        alarms |= st.held_events(now_us);
        ActuatorCommand {
            seq,
            tick_us: now_us,
            answers_seq,
            tau: to_f32x3(&demand.tau),
            thrusters: out.thrusters,
            status: demand.flags,
            alarms,
            post_failure_utilisation,
        }
    }

    /// Step stage: the consequence analysis of the τ delivered, while DP is active; raises
    /// `CONSEQUENCE` and returns the post-failure utilisation per group (empty otherwise).
    #[inline(always)]
    fn check_consequence(
        &self,
        st: &mut State<T>,
        out: &Delivered<T>,
        flags: u32,
        alarms: &mut u32,
    ) -> Vec<f32, MAX_GROUPS> {
        let mut list = Vec::new();
        let Some(check) = &self.consequence else { return list };
        if flags & status::ACTIVE == 0 {
            return list;
        }
        let mut avail = [false; MAX_THRUSTERS];
        for (a, t) in avail.iter_mut().zip(st.thr.iter()).take(self.alloc.len()) {
            *a = !t.tripped && !t.dropped;
        }
        if check.step(&mut st.consequence, &out.applied, &avail) {
            *alarms |= alarm::CONSEQUENCE;
        }
        for &u in st.consequence.utilisation(check.groups()) {
            let _ = list.push(u.to_wire());
        }
        list
    }

    /// Step stage: the period's clock. Counts an irregular period; returns the first step's
    /// tick (the origin of the timeouts before anything has arrived).
    #[inline(always)]
    fn start_period(&self, st: &mut State<T>, now_us: u64) -> u64 {
        if let Some(prev) = st.last_step_us
            && now_us.wrapping_sub(prev) != self.period_us
        {
            st.diag.irregular_steps = st.diag.irregular_steps.wrapping_add(1);
        }
        st.last_step_us = Some(now_us);
        let first = *st.first_step_us.get_or_insert(now_us);
        st.fb_fresh = false;
        first
    }

    /// Step stage: the messages that arrived, in order. Returns the newest accepted sample.
    #[inline(always)]
    fn take_inbox(
        &self,
        st: &mut State<T>,
        inbox: &[ToController],
        now_us: u64,
    ) -> Option<Meas<T>> {
        let mut fresh: Option<Meas<T>> = None;
        for msg in inbox {
            match msg {
                ToController::Sensor(s) => {
                    if let Some(m) = self.check_sensor(st, s, now_us) {
                        fresh = Some(m);
                    }
                }
                ToController::Thrusters(fb) => self.take_feedback(st, fb, now_us),
                ToController::Setpoint(sp) => self.take_setpoint(st, sp, now_us),
                ToController::Path(p) => self.take_path(st, p, now_us),
                ToController::Mode(m) => st.take_mode(m),
                ToController::Heartbeat(_) => st.last_hb_us = Some(now_us),
                // The handshake and a configuration load are the loop's around the controller
                // (the firmware's app, the harness); one in the inbox is counted and ignored.
                ToController::Hello(_) | ToController::Config(_) => {
                    st.diag.hello_ignored = st.diag.hello_ignored.wrapping_add(1)
                }
            }
        }
        fresh
    }

    /// Step stage: the position input (fresh, dead reckoning, or fail-safe) and the estimator.
    /// Returns the input's alarms.
    #[inline(always)]
    fn position_input(
        &self,
        st: &mut State<T>,
        fresh: Option<&Meas<T>>,
        now_us: u64,
        first: u64,
    ) -> u32 {
        let mut alarms = 0u32;
        let since_good = now_us.saturating_sub(st.last_good_us.unwrap_or(first));
        if since_good > self.input.sensor_timeout_us {
            alarms |= alarm::SENSOR_TIMEOUT;
        }
        self.update_mode(st, fresh, since_good, now_us);
        if matches!(st.mode, Mode::Normal | Mode::DeadReckoning) {
            let y = if st.mode == Mode::Normal { fresh } else { None };
            self.estimate(st, y);
        }
        if st.last_good_us.is_some()
            && now_us.saturating_sub(st.heading_changed_us) > self.input.heading_frozen_us
        {
            alarms |= alarm::HEADING_FROZEN;
        }
        alarms
    }

    /// The input mode after this period's sample (or its absence), `since_good` µs after the
    /// last accepted one: resumes (restarting the estimators) or falls back.
    #[inline(always)]
    fn update_mode(
        &self,
        st: &mut State<T>,
        fresh: Option<&Meas<T>>,
        since_good: u64,
        now_us: u64,
    ) {
        match fresh {
            Some(m) => {
                st.good_count = st.good_count.saturating_add(1);
                let resume = match st.mode {
                    Mode::WaitingForSensor => true,
                    Mode::Normal | Mode::DeadReckoning => false,
                    Mode::FailSafe => {
                        st.good_count >= self.input.resume_good_samples
                            && (!self.input.failsafe_needs_operator || st.operator_ack)
                    }
                };
                if resume {
                    self.restart_estimators(st, m, now_us);
                    st.mode = Mode::Normal;
                    st.operator_ack = false;
                } else if st.mode != Mode::FailSafe {
                    st.mode = Mode::Normal;
                }
            }
            None => {
                st.good_count = 0;
                if matches!(st.mode, Mode::Normal | Mode::DeadReckoning) {
                    st.mode = if since_good > self.input.dead_reckoning_max_us {
                        Mode::FailSafe
                    } else {
                        Mode::DeadReckoning
                    };
                }
            }
        }
    }

    /// Step stage: the thrusters (trips, mismatches, feedback age) and the link's heartbeat.
    /// Returns their alarms.
    #[inline(always)]
    fn supervise(&self, st: &mut State<T>, now_us: u64, first: u64) -> u32 {
        let mut alarms = 0u32;
        if self.actuation == Actuation::Thrusters {
            alarms |= self.monitor_thrusters(st, now_us, first);
        }
        if let Some(t) = self.input.heartbeat_timeout_us
            && now_us.saturating_sub(st.last_hb_us.unwrap_or(first)) > t
        {
            alarms |= alarm::LINK_LOST;
        }
        alarms
    }

    /// Step stage: the reference, the error and the running law's demand (zero when not
    /// running), with the status flags so far.
    #[inline(always)]
    fn demand(&self, st: &mut State<T>, now_us: u64) -> Demand<T> {
        let running = st.enabled && matches!(st.mode, Mode::Normal | Mode::DeadReckoning);
        let mut flags = 0u32;
        let mut tau = Vector3::zeros();
        let r = st.reference.at(now_us);
        st.last_ref = r;
        let eta = {
            let mut e = st.est_pos - r.pos;
            e.z = wrap_pi(e.z);
            e
        };
        st.last_eta = eta;
        let psi = st.est_pos.z;
        let yaw = st.yaw_at(psi);
        if running {
            flags |= status::ACTIVE;
            if r.moving {
                flags |= status::TRACKING_PATH;
            }
            if st.mode == Mode::DeadReckoning {
                flags |= status::DEAD_RECKONING;
            }
            tau = self.law(st, &eta, &yaw, &mut flags);
            self.guard_demand(st, &mut tau, &mut flags);
        } else if st.mode == Mode::FailSafe {
            flags |= status::FAIL_SAFE;
        }
        Demand { tau, flags, eta, yaw }
    }

    /// The running law's τ (N, N, N·m) on the error `eta`.
    #[inline(always)]
    fn law(
        &self,
        st: &mut State<T>,
        eta: &Vector3<T>,
        yaw: &Yaw<T>,
        flags: &mut u32,
    ) -> Vector3<T> {
        match st.law {
            ControlLaw::Obrc => {
                *flags |= status::LAW_OBRC;
                let s = *st.obrc.get_or_insert_with(|| ObrcState::at(*eta));
                let eta_tilde = eta - s.eta_hat;
                st.rho1 = self.obrc.gains.rho1(&s.eta_hat, &eta_tilde);
                let sigma = self.obrc.gains.rho + st.rho1;
                let mut tau = self.obrc.law(&s, eta, yaw, sigma);
                tau += self.extensions(st, yaw);
                tau
            }
            ControlLaw::Pid => {
                let eta_dot = yaw.body_to_earth(&st.est_vel_body);
                self.pid.step(&mut st.pid, eta, &eta_dot, yaw, &st.winding)
            }
        }
    }

    /// A demand that is not finite, or beyond anything f32 and a vessel can carry (the OBRC can
    /// get there when its sampled loop diverges), is a numerical failure: zero thrust and
    /// FAIL_SAFE for this period; the laws restart on the measurement.
    #[inline(always)]
    fn guard_demand(&self, st: &mut State<T>, tau: &mut Vector3<T>, flags: &mut u32) {
        let max = self.step_lim.max_tau;
        let abs = |x: T| ComplexField::abs(x);
        if !all_finite(tau) || abs(tau.x) > max || abs(tau.y) > max || abs(tau.z) > max {
            *tau = Vector3::zeros();
            *flags &= !status::ACTIVE;
            *flags |= status::FAIL_SAFE;
            st.diag.numeric_faults = st.diag.numeric_faults.wrapping_add(1);
        }
    }

    /// Step stage: the demand to the actuators: τ itself in paper actuation (`TAU_ONLY`), the
    /// thrusters' commands otherwise.
    #[inline(always)]
    fn actuate(&self, st: &mut State<T>, tau: &Vector3<T>, flags: &mut u32) -> Delivered<T> {
        if self.actuation == Actuation::Thrusters {
            self.command_thrusters(st, tau, *flags & status::ACTIVE != 0)
        } else {
            *flags |= status::TAU_ONLY;
            Delivered { thrusters: Vec::new(), applied: *tau, saturated: false }
        }
    }

    /// The thrusters' commands: `tau` allocated to the available ones when `active`, else zero
    /// thrust at the last azimuths; and the thruster state expected from them.
    #[inline(always)]
    fn command_thrusters(&self, st: &mut State<T>, tau: &Vector3<T>, active: bool) -> Delivered<T> {
        let mut thrusters: Vec<ThrusterCommand, MAX_THRUSTERS> = Vec::new();
        let applied;
        let mut saturated = false;
        let mut avail = [false; MAX_THRUSTERS];
        for (a, t) in avail.iter_mut().zip(st.thr.iter()).take(self.alloc.len()) {
            *a = !t.tripped && !t.dropped && active;
        }
        if active {
            let out = self.alloc.allocate(&mut st.alloc, tau, &avail);
            saturated = out.saturated;
            applied = out.tau_delivered;
            for (&f, &a) in out.thrust_n.iter().zip(out.azimuth_rad.iter()).take(self.alloc.len()) {
                let _ = thrusters
                    .push(ThrusterCommand { thrust_n: f.to_wire(), azimuth_rad: a.to_wire() });
            }
        } else {
            applied = Vector3::zeros();
            for &a in st.alloc.azimuths() {
                let _ = thrusters.push(ThrusterCommand { thrust_n: 0.0, azimuth_rad: a.to_wire() });
            }
        }
        // Expected thruster state for the next comparison, which is the state at the next
        // step's time; kept in the history for feedback that arrives later.
        for (tr, c) in st.thr.iter_mut().zip(thrusters.iter()) {
            let f = T::from_wire(c.thrust_n);
            tr.exp_thrust_n += (f - tr.exp_thrust_n) * self.lag_alpha;
            tr.exp_azimuth_rad = T::from_wire(c.azimuth_rad);
        }
        let now_us = st.last_step_us.unwrap_or(0);
        st.expected.record(now_us.saturating_add(self.period_us), &st.thr);
        Delivered { thrusters, applied, saturated }
    }

    /// Step stage: advances the observers over the coming period with what was commanded, and
    /// resets the states of the laws not running.
    #[inline(always)]
    fn advance_observers(&self, st: &mut State<T>, demand: &Demand<T>, out: &Delivered<T>) {
        let active = demand.flags & status::ACTIVE != 0;
        let winding = winding_direction(
            &self.obrc.model.m_inv,
            &demand.yaw,
            &demand.tau,
            &out.applied,
            out.saturated,
        );
        if active && st.law == ControlLaw::Obrc {
            self.advance_obrc(st, demand, out, &winding);
        } else {
            st.obrc = None;
            st.b_hat = Vector3::zeros();
        }
        if st.law != ControlLaw::Pid || !active {
            st.pid = PidState::default();
        }
        st.last_tau_applied = out.applied;
        st.winding = winding;
    }

    /// The OBRC observer and the disturbance estimate over the coming period.
    #[inline(always)]
    fn advance_obrc(
        &self,
        st: &mut State<T>,
        demand: &Demand<T>,
        out: &Delivered<T>,
        w: &Vector3<T>,
    ) {
        let (eta, yaw) = (&demand.eta, &demand.yaw);
        let sigma = self.obrc.gains.rho + st.rho1;
        // The observer sees only the allocation shortfall (zero in paper actuation): the
        // extension terms cancel disturbances the design model does not contain.
        let delta = out.applied - demand.tau;
        if let Some(s) = st.obrc.as_mut() {
            self.obrc.observer_step(s, eta, yaw, sigma, &delta);
            if !(all_finite(&s.eta_hat) && all_finite(&s.nu_hat)) {
                *s = ObrcState::at(*eta);
            }
        }
        // The disturbance estimate is an integral term of the same form as the PID's: it
        // advances per axis where the allocation delivers what it asks for (conditional
        // integration, `crate::pid::advances`).
        if let Some((g, lim)) = self.dist_gain {
            let step =
                |b: T, g: T, e: T, w: T| if advances(e, w) { b + g * e * self.h_s } else { b };
            let b = &st.b_hat;
            let nb = Vector3::new(
                step(b.x, g.x, eta.x, w.x),
                step(b.y, g.y, eta.y, w.y),
                step(b.z, g.z, eta.z, w.z),
            );
            st.b_hat = nb.zip_zip_map(&(-lim), &lim, |x, lo, hi| clamp(x, lo, hi));
        }
    }

    /// The extension terms of the OBRC law (wind feed-forward, disturbance estimate), N, N, N·m.
    fn extensions(&self, st: &State<T>, yaw: &Yaw<T>) -> Vector3<T> {
        let mut tau = Vector3::zeros();
        if let (Some(w), Some((v, from))) = (self.wind_ff, st.last_meas.and_then(|m| m.wind)) {
            let g = wrap_pi(from - yaw.psi_rad);
            let q = w.k * v * v;
            let (s, c) = g.sin_cos_fast();
            let s2 = T::c(2.0) * s * c;
            let f_wind =
                Vector3::new(-w.af * w.cx * c, -w.al * w.cy * s, -w.al * w.l * w.cn * s2) * q;
            tau -= f_wind;
        }
        if self.dist_gain.is_some() {
            tau -= mat_vec(&self.obrc.model.m, &yaw.earth_to_body(&st.b_hat));
        }
        tau
    }

    fn restart_estimators(&self, st: &mut State<T>, m: &Meas<T>, now_us: u64) {
        let nu = m.vel_body.unwrap_or_else(Vector3::zeros);
        st.est_pos = m.pos;
        st.est_vel_body = nu;
        st.po = self.po.map(|_| PassiveObserverState::at(m.pos, nu));
        st.obrc = None;
        st.pid = PidState::default();
        st.b_hat = Vector3::zeros();
        if !st.reference.initialised {
            st.reference.hold(m.pos, now_us);
        }
    }

    /// Runs the position estimator: on the fresh measurement `y`, or on the model (dead reckoning).
    fn estimate(&self, st: &mut State<T>, y: Option<&Meas<T>>) {
        let tau = st.last_tau_applied;
        if let (Some(po), Some(s)) = (self.po.as_ref(), st.po.as_mut()) {
            let psi = match y {
                Some(m) => m.pos.z,
                None => s.eta.z,
            };
            // `st.yaw` by hand, not `st.yaw_at`: `st.po` is borrowed.
            if st.yaw.psi_rad != psi {
                st.yaw = Yaw::new(psi);
            }
            let yaw = st.yaw;
            po.step(s, y.map(|m| &m.pos), &yaw, &tau);
            if all_finite(&s.eta) && all_finite(&s.nu) {
                st.est_pos = s.eta;
                st.est_vel_body = s.nu;
            } else if let Some(m) = y {
                *s = PassiveObserverState::at(m.pos, m.vel_body.unwrap_or_else(Vector3::zeros));
                st.est_pos = m.pos;
            }
            return;
        }
        match y {
            Some(m) => {
                st.est_pos = m.pos;
                st.est_vel_body = match m.vel_body {
                    Some(v) => v,
                    None => st.yaw_at(m.pos.z).earth_to_body(&st.vel_fd_earth),
                };
            }
            None => {
                // Dead reckoning on the nominal model: M ν̇ = −Dν + τ, η̇ = J ν (semi-implicit Euler).
                let (dm, h) = (&self.obrc.model, self.h_s);
                let nu = st.est_vel_body + dm.m_inv * (tau - dm.d * st.est_vel_body) * h;
                st.est_vel_body = nu;
                let moved = st.yaw_at(st.est_pos.z).body_to_earth(&nu) * h;
                st.est_pos += moved;
                st.est_pos.z = wrap_pi(st.est_pos.z);
            }
        }
    }

    fn event(&self, st: &mut State<T>, bit: u32, now_us: u64) {
        let i = bit.trailing_zeros() as usize;
        if let Some(u) = st.event_until_us.get_mut(i) {
            *u = now_us.saturating_add(self.input.event_alarm_hold_us.max(1));
        }
    }

    /// Checks one sensor sample; returns it when accepted. The checks in order: sequence,
    /// values, age, motion since the last accepted sample.
    fn check_sensor(&self, st: &mut State<T>, s: &SensorSample, now_us: u64) -> Option<Meas<T>> {
        if !self.check_sequence(st, s, now_us) {
            return None;
        }
        let OptionalInputs { vel_body, wind } = self.check_values(st, s, now_us)?;
        if now_us.saturating_sub(s.tick_us) > self.input.sensor_timeout_us
            || s.tick_us > now_us.saturating_add(self.period_us)
        {
            st.diag.sensor_stale = st.diag.sensor_stale.wrapping_add(1);
            return None;
        }
        let pos = Vector3::new(
            T::from_wire(s.north_m),
            T::from_wire(s.east_m),
            wrap_pi(T::from_wire(s.heading_rad)),
        );
        let m = Meas { pos, vel_body, wind, seq: s.seq, tick_us: s.tick_us };
        if !self.check_motion(st, &m, now_us) {
            return None;
        }
        st.diag.sensor_accepted = st.diag.sensor_accepted.wrapping_add(1);
        st.last_meas = Some(m);
        st.last_good_us = Some(now_us);
        Some(m)
    }

    /// The sample's sequence number: `false` for a duplicate or an old sample (ignored and
    /// counted); a gap is counted and raises its alarm, but the sample goes on.
    #[inline(always)]
    fn check_sequence(&self, st: &mut State<T>, s: &SensorSample, now_us: u64) -> bool {
        if let Some(l) = st.last_seq {
            let d = s.seq.wrapping_sub(l);
            if d == 0 {
                st.diag.sensor_duplicate = st.diag.sensor_duplicate.wrapping_add(1);
                return false;
            }
            if d > u32::MAX / 2 {
                st.diag.sensor_out_of_order = st.diag.sensor_out_of_order.wrapping_add(1);
                self.event(st, alarm::SENSOR_SEQ_GAP, now_us);
                return false;
            }
            if d != 1 {
                st.diag.sensor_seq_gaps = st.diag.sensor_seq_gaps.wrapping_add(1);
                self.event(st, alarm::SENSOR_SEQ_GAP, now_us);
            }
        }
        st.last_seq = Some(s.seq);
        true
    }

    /// The sample's validity flags and ranges: its body velocity and wind when present and
    /// valid, `None` when the position or heading is not.
    #[inline(always)]
    fn check_values(
        &self,
        st: &mut State<T>,
        s: &SensorSample,
        now_us: u64,
    ) -> Option<OptionalInputs<T>> {
        let inp = &self.wire_lim;
        let need = valid::POSITION_NE | valid::HEADING;
        let fin = |x: f32, lim: f32| x.is_finite() && x.abs() <= lim;
        let mut ok = s.valid & need == need
            && fin(s.north_m, inp.max_abs_position_m)
            && fin(s.east_m, inp.max_abs_position_m)
            && fin(s.heading_rad, inp.max_abs_heading_rad);
        let vel = match (s.body_velocity, s.yaw_rate_radps) {
            (Some(bv), Some(r))
                if s.valid & (valid::BODY_VELOCITY | valid::YAW_RATE)
                    == (valid::BODY_VELOCITY | valid::YAW_RATE) =>
            {
                ok &= fin(bv.u_mps, inp.max_speed_mps)
                    && fin(bv.v_mps, inp.max_speed_mps)
                    && fin(r, inp.max_yaw_rate_radps);
                Some(Vector3::new(T::from_wire(bv.u_mps), T::from_wire(bv.v_mps), T::from_wire(r)))
            }
            _ => None,
        };
        let wind = if s.valid & valid::WIND != 0 {
            if fin(s.wind_speed_mps, inp.max_wind_mps)
                && fin(s.wind_from_rad, inp.max_abs_heading_rad)
            {
                Some((T::from_wire(s.wind_speed_mps), T::from_wire(s.wind_from_rad)))
            } else {
                // A bad anemometer does not stop DP: only the feed-forward loses its input.
                self.event(st, alarm::SENSOR_INVALID, now_us);
                st.diag.sensor_invalid = st.diag.sensor_invalid.wrapping_add(1);
                None
            }
        } else {
            None
        };
        if !ok {
            st.diag.sensor_invalid = st.diag.sensor_invalid.wrapping_add(1);
            self.event(st, alarm::SENSOR_INVALID, now_us);
            return None;
        }
        Some(OptionalInputs { vel_body: vel, wind })
    }

    /// The motion from the last accepted sample to `m`: `false` for a position jump (rejected
    /// and counted); otherwise updates the finite-difference velocity and the time of the last
    /// heading change.
    #[inline(always)]
    fn check_motion(&self, st: &mut State<T>, m: &Meas<T>, now_us: u64) -> bool {
        let pos = m.pos;
        if let Some(p) = st.last_meas
            && st.mode != Mode::FailSafe
            && st.last_good_us.is_some()
        {
            let dt = m.tick_us.saturating_sub(p.tick_us);
            let dt_s: T = us_to_s(dt);
            let dxy = norm3(&Vector3::new(pos.x - p.pos.x, pos.y - p.pos.y, T::c(0.0)));
            let lim = self.step_lim.max_speed_mps * dt_s + self.step_lim.position_jump_m;
            if dxy > lim {
                st.diag.sensor_jumps = st.diag.sensor_jumps.wrapping_add(1);
                self.event(st, alarm::POSITION_JUMP, now_us);
                return false;
            }
            if dt > 0 {
                let mut de = pos - p.pos;
                de.z = wrap_pi(de.z);
                let v = de / dt_s;
                let a = dt_s / (self.step_lim.velocity_filter_s + dt_s);
                let f = &mut st.vel_fd_earth;
                *f = Vector3::new(
                    f.x + (v.x - f.x) * a,
                    f.y + (v.y - f.y) * a,
                    f.z + (v.z - f.z) * a,
                );
            }
            if pos.z != p.pos.z {
                st.heading_changed_us = now_us;
            }
        } else {
            st.heading_changed_us = now_us;
        }
        true
    }

    fn take_feedback(&self, st: &mut State<T>, fb: &ThrusterFeedback, now_us: u64) {
        let n = self.alloc.len();
        let ok = fb.thrusters.len() == n
            && fb.thrusters.iter().all(|t| t.thrust_n.is_finite() && t.azimuth_rad.is_finite());
        if !ok {
            st.diag.feedback_rejected = st.diag.feedback_rejected.wrapping_add(1);
            return;
        }
        for (tr, f) in st.thr.iter_mut().zip(fb.thrusters.iter()) {
            tr.tripped = f.status == ThrusterStatus::Tripped;
            tr.degraded = f.status == ThrusterStatus::Degraded;
            tr.fb_thrust_n = T::from_wire(f.thrust_n);
            tr.fb_azimuth_rad = T::from_wire(f.azimuth_rad);
        }
        st.last_fb_us = Some(now_us);
        st.last_fb_tick_us = fb.tick_us.min(now_us);
        st.fb_fresh = true;
    }

    fn monitor_thrusters(&self, st: &mut State<T>, now_us: u64, first: u64) -> u32 {
        let mut alarms = 0;
        if now_us.saturating_sub(st.last_fb_us.unwrap_or(first)) > self.input.feedback_timeout_us {
            alarms |= alarm::FEEDBACK_TIMEOUT;
        }
        let mon = self.monitor;
        let lim = self.step_lim;
        // The feedback is compared with what was expected at its own time stamp, not now: it
        // reports the thrusters as they were when the plant sampled them. Feedback older than
        // the history cannot be judged and leaves the mismatch timers as they are.
        let at = st.expected.at(st.last_fb_tick_us, self.period_us, &st.thr);
        for (i, (tr, t)) in st.thr.iter_mut().zip(self.alloc.thrusters()).enumerate() {
            if tr.tripped {
                alarms |= alarm::THRUSTER_TRIPPED;
                tr.mismatch_since_us = None;
                tr.exp_thrust_n = T::c(0.0);
            }
            if tr.degraded {
                alarms |= alarm::THRUSTER_DEGRADED;
            }
            if tr.dropped {
                alarms |= alarm::THRUSTER_MISMATCH;
            }
            if !st.fb_fresh || tr.tripped || tr.dropped {
                continue;
            }
            let (exp_thrust_n, exp_azimuth_rad) = match at {
                ExpectedAt::Now => (tr.exp_thrust_n, tr.exp_azimuth_rad),
                ExpectedAt::Past(a, b, frac) => match (a.get(i), b.get(i)) {
                    (Some(a), Some(b)) => interpolate(a, b, frac),
                    _ => continue,
                },
                ExpectedAt::Unknown => continue,
            };
            let tol = lim.thrust_tol_frac * t.max_thrust_n;
            let mut bad = ComplexField::abs(tr.fb_thrust_n - exp_thrust_n) > tol;
            if let Kind::Azimuth { .. } = t.kind
                && exp_thrust_n > lim.azimuth_check_min_frac * t.max_thrust_n
            {
                bad |= ComplexField::abs(wrap_pi(tr.fb_azimuth_rad - exp_azimuth_rad))
                    > lim.azimuth_tol_rad;
            }
            if bad {
                let since = *tr.mismatch_since_us.get_or_insert(now_us);
                if now_us.saturating_sub(since) >= mon.mismatch_time_us {
                    tr.dropped = true;
                    alarms |= alarm::THRUSTER_MISMATCH;
                }
            } else {
                tr.mismatch_since_us = None;
            }
        }
        alarms
    }

    fn take_setpoint(&self, st: &mut State<T>, sp: &Setpoint, now_us: u64) {
        let lim = self.wire_lim.max_abs_position_m;
        let fin = |x: f32, l: f32| x.is_finite() && x.abs() <= l;
        if !(fin(sp.north_m, lim)
            && fin(sp.east_m, lim)
            && fin(sp.heading_rad, self.wire_lim.max_abs_heading_rad))
        {
            self.reject_operator(st, now_us);
            return;
        }
        if st.last_move == Some(LastMove::Setpoint(*sp)) {
            return;
        }
        st.last_move = Some(LastMove::Setpoint(*sp));
        let to = Vector3::new(
            T::from_wire(sp.north_m),
            T::from_wire(sp.east_m),
            T::from_wire(sp.heading_rad),
        );
        let v = self.ref_lim.setpoint_speed_mps;
        st.reference.move_to(to, v, &self.ref_lim, now_us);
    }

    fn take_path(&self, st: &mut State<T>, p: &PathSegment, now_us: u64) {
        let lim = self.wire_lim.max_abs_position_m;
        let fin = |x: f32, l: f32| x.is_finite() && x.abs() <= l;
        if !(fin(p.to_north_m, lim)
            && fin(p.to_east_m, lim)
            && fin(p.heading_rad, self.wire_lim.max_abs_heading_rad)
            && fin(p.speed_mps, self.wire_lim.max_speed_mps)
            && p.speed_mps > 0.0)
        {
            self.reject_operator(st, now_us);
            return;
        }
        if st.last_move == Some(LastMove::Path(*p)) {
            return;
        }
        st.last_move = Some(LastMove::Path(*p));
        let to = Vector3::new(
            T::from_wire(p.to_north_m),
            T::from_wire(p.to_east_m),
            T::from_wire(p.heading_rad),
        );
        st.reference.move_to(to, T::from_wire(p.speed_mps), &self.ref_lim, now_us);
    }

    fn reject_operator(&self, st: &mut State<T>, now_us: u64) {
        st.diag.operator_rejected = st.diag.operator_rejected.wrapping_add(1);
        self.event(st, alarm::OPERATOR_INVALID, now_us);
    }
}

impl<T: Real> State<T> {
    /// The state at the build: no sample yet, the thrusters of `alloc` at their initial
    /// azimuths.
    fn new(cfg: &ControllerConfig, alloc: &Allocator<T>) -> Self {
        let alloc = alloc.start();
        let z = T::c(0.0);
        let track = ThrusterTrack {
            tripped: false,
            degraded: false,
            dropped: false,
            fb_thrust_n: z,
            fb_azimuth_rad: z,
            exp_thrust_n: z,
            exp_azimuth_rad: z,
            mismatch_since_us: None,
        };
        let mut thr = [track; MAX_THRUSTERS];
        for (tr, &a) in thr.iter_mut().zip(alloc.azimuths()) {
            tr.exp_azimuth_rad = a;
        }
        State {
            alloc,
            law: cfg.law,
            enabled: cfg.enabled_at_start,
            mode: Mode::WaitingForSensor,
            operator_ack: false,
            last_move: None,
            cmd_seq: 0,
            first_step_us: None,
            last_step_us: None,
            last_seq: None,
            last_meas: None,
            last_good_us: None,
            good_count: 0,
            heading_changed_us: 0,
            vel_fd_earth: Vector3::zeros(),
            est_pos: Vector3::zeros(),
            est_vel_body: Vector3::zeros(),
            po: None,
            obrc: None,
            rho1: z,
            yaw: Yaw::new(z),
            b_hat: Vector3::zeros(),
            pid: PidState::default(),
            reference: ReferenceModel::new(),
            last_ref: ReferenceModel::new().at(0),
            last_eta: Vector3::zeros(),
            last_tau_applied: Vector3::zeros(),
            winding: Vector3::zeros(),
            thr,
            consequence: ConsequenceState::default(),
            last_fb_us: None,
            last_fb_tick_us: 0,
            fb_fresh: false,
            expected: ExpectedHistory::new(),
            last_hb_us: None,
            event_until_us: [0; 16],
            diag: Diagnostics::default(),
        }
    }

    /// J(ψ), from the last one when ψ is the same (the step's rotations share one (sin, cos)).
    fn yaw_at(&mut self, psi_rad: T) -> Yaw<T> {
        if self.yaw.psi_rad != psi_rad {
            self.yaw = Yaw::new(psi_rad);
        }
        self.yaw
    }

    /// The sequence number of this step's command (and the next one's counted on), and that of
    /// the sample it answers.
    #[inline(always)]
    fn next_command_seq(&mut self) -> (u32, u32) {
        let seq = self.cmd_seq;
        let answers_seq = self.last_meas.map_or(0, |m| m.seq);
        self.cmd_seq = self.cmd_seq.wrapping_add(1);
        (seq, answers_seq)
    }

    /// The event alarms still held at `now_us` (see `Params::event`).
    #[inline(always)]
    fn held_events(&self, now_us: u64) -> u32 {
        let mut alarms = 0u32;
        for bit in EVENT_ALARMS {
            if self.event_until_us.get(bit.trailing_zeros() as usize).is_some_and(|&u| u > now_us) {
                alarms |= bit;
            }
        }
        alarms
    }

    fn take_mode(&mut self, m: &ModeSelect) {
        if m.law != self.law {
            self.obrc = None;
            self.pid = PidState::default();
            self.law = m.law;
        }
        if m.enabled {
            self.operator_ack = true;
        }
        if m.enabled != self.enabled {
            self.obrc = None;
            self.pid = PidState::default();
        }
        self.enabled = m.enabled;
    }
}

/// The range limits of [`InputConfig`] as `f32`, the precision of the wire values they bound.
#[derive(Debug, Clone, Copy, PartialEq)]
struct WireLimits {
    max_abs_position_m: f32,
    max_abs_heading_rad: f32,
    max_speed_mps: f32,
    max_yaw_rate_radps: f32,
    max_wind_mps: f32,
}

impl From<&InputConfig> for WireLimits {
    fn from(c: &InputConfig) -> Self {
        WireLimits {
            max_abs_position_m: c.max_abs_position_m as f32,
            max_abs_heading_rad: c.max_abs_heading_rad as f32,
            max_speed_mps: c.max_speed_mps as f32,
            max_yaw_rate_radps: c.max_yaw_rate_radps as f32,
            max_wind_mps: c.max_wind_mps as f32,
        }
    }
}

/// An operator move, kept to recognise a repeat.
#[derive(Debug, Clone, Copy, PartialEq)]
enum LastMove {
    Setpoint(Setpoint),
    Path(PathSegment),
}
