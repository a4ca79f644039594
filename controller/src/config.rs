//! Configuration: plain `f64` numbers the harness (or the firmware's flash) supplies, validated
//! once by [`ControllerConfig::try_build`] into a runtime [`crate::Controller`].

use core::fmt;

use heapless::Vec;
use nalgebra::{Matrix3, Vector3};
pub use protocol::MAX_GROUPS;
use protocol::{ControlLaw, MAX_THRUSTERS};
use serde::{Deserialize, Serialize};

use crate::eig;
use crate::obrc::AxisTransition;

/// Default controller period h_c (µs): 0.1 s, docs/MODEL.md §7.
pub const DEFAULT_PERIOD_US: u64 = 100_000;
/// The paper's K = K1 = 9.077 I (s⁻¹).
pub const PAPER_K_PER_S: f64 = 9.077;
/// The paper's ρ (s⁻¹).
pub const PAPER_RHO_PER_S: f64 = 0.0853;
/// The paper's α.
pub const PAPER_ALPHA: f64 = 2.0;
/// The paper's β (enters the design conditions only).
pub const PAPER_BETA: f64 = 1.0;
/// The paper's mass-normalised KP (s⁻²), docs/MODEL.md §5.2.
pub const PAPER_KP_PER_S2: f64 = 0.001;
/// The paper's mass-normalised KI (s⁻³).
pub const PAPER_KI_PER_S3: f64 = 1e-5;
/// The paper's mass-normalised KD (s⁻¹).
pub const PAPER_KD_PER_S: f64 = 0.08;
/// Rating of each thruster of the default layout (N), docs/MODEL.md §3.
pub const DEFAULT_THRUSTER_MAX_N: f64 = 600e3;
/// Azimuth slew rate of the default layout (rad/s). Assumption: about 2 rpm, a usual figure for
/// large azimuth thrusters; the paper has no thrusters.
pub const DEFAULT_AZIMUTH_RATE_RADPS: f64 = 0.2;
/// LCG of the standby/bow-entry loading from the stern (m), paper Table 3, for presets that are
/// not given the CoG.
pub const DEFAULT_LCG_FROM_STERN_M: f64 = 86.422;

/// The vessel's 3-DOF (surge, sway, yaw) model about the CoG.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct VesselModel {
    /// M = M_RB + A∞, row-major (kg, kg·m, kg·m²), including the sway–yaw coupling.
    pub mass: [[f64; 3]; 3],
    /// Linear damping D, row-major (N·s/m, N·s, N·m·s).
    pub damping: [[f64; 3]; 3],
}

/// Bounds on the model error that the OBRC design conditions (paper eq. 18–21) are checked
/// against. They are assumptions, not paper values: the paper does not state them.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DesignBounds {
    /// ‖ΔA1‖ = ‖A1 − Â1‖ (s⁻²). Default 0.05: a freely floating barge has A1 = 0, and the
    /// largest unmodelled stiffness is the fenders' during entry, about 2 MN at 0.5 m
    /// (docs/MODEL.md §3), i.e. 4 MN/m over a sway inertia near 9·10⁷ kg ≈ 0.044 s⁻².
    pub delta_a1_per_s2: f64,
    /// ‖ΔA2‖ as a fraction of ‖Â2‖ (–). Default 0.3: linear damping is rarely known better.
    pub delta_a2_rel: f64,
    /// Bound on the environmental load d_s (N, N, N·m); ‖Δd‖ = ‖M⁻¹ d_s‖. Default: docs/MODEL.md
    /// §3's standby estimate, 0.6 + 0.4 + 0.25 MN in sway and surge, and the 0.4 MN wind load at
    /// its 33.4 m lever arm (13.4 MN·m) in yaw.
    pub disturbance: [f64; 3],
    /// Diagonal of the positive-definite H of the conditions. `None`: H = h I with
    /// h = λmin(sym Â2)/(3β), half of the largest h for which condition (19) can hold, so that
    /// the other conditions get the largest H that leaves (19) a margin. When sym Â2 is not
    /// positive definite (a sway–yaw coupling in M can make it so), (19) cannot hold for any H,
    /// and h is taken from the smallest eigenvalue of M⁻¹D instead, so that (18), (20) and (21)
    /// are still evaluated at a sensible H.
    pub h_diag: Option<[f64; 3]>,
}

impl Default for DesignBounds {
    fn default() -> Self {
        DesignBounds {
            delta_a1_per_s2: 0.05,
            delta_a2_rel: 0.3,
            disturbance: [1.25e6, 1.25e6, 0.4e6 * 33.4],
            h_diag: None,
        }
    }
}

/// Wind feed-forward (documented extension, off in `paper` mode): τ_ff = −gain · F̂_wind, with
/// F̂_wind = ½ ρ_air V² [−A_F c_x cos γ, −A_L c_y sin γ, −A_L L c_n sin 2γ], γ = wind-from
/// direction minus heading. A first-harmonic shape of the usual coefficient curves
/// (e.g. Isherwood 1972); the vessel's own velocity is neglected (DP speeds).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct WindFeedForward {
    /// Air density (kg/m³).
    pub rho_air_kgpm3: f64,
    /// Frontal projected area A_F (m²).
    pub frontal_area_m2: f64,
    /// Lateral projected area A_L (m²).
    pub lateral_area_m2: f64,
    /// Length for the yaw moment L (m).
    pub length_m: f64,
    /// Peak surge coefficient c_x (–).
    pub cx: f64,
    /// Peak sway coefficient c_y (–).
    pub cy: f64,
    /// Peak yaw coefficient c_n (–).
    pub cn: f64,
    /// Fraction of the estimate fed forward (–, 0..=1).
    pub gain: f64,
}

/// Disturbance estimate (documented extension, off in `paper` mode): an earth-frame estimate
/// b̂ of the mass-normalised disturbance, b̂̇ = k_b ⊙ η clamped to ±limit, applied as
/// τ_b = −M Jᵀ b̂ (an integral action that removes the steady offset a weak Λ leaves).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DisturbanceEstimate {
    /// Gain k_b per axis (s⁻³).
    pub gain_per_s3: [f64; 3],
    /// Bound on |b̂| per axis (m/s², m/s², rad/s²).
    pub limit_mps2: [f64; 3],
}

/// OBRC settings (docs/MODEL.md §5.1).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ObrcConfig {
    /// Diagonal of K (s⁻¹).
    pub k_per_s: [f64; 3],
    /// Diagonal of K1 (s⁻¹).
    pub k1_per_s: [f64; 3],
    /// ρ (s⁻¹).
    pub rho_per_s: f64,
    /// α of ρ1 = α‖K+K1‖‖η̂‖‖η̃‖.
    pub alpha: f64,
    /// β of the design conditions.
    pub beta: f64,
    /// Diagonal of the stiffness weight Λ (s⁻²); ones in `paper` mode (extension).
    pub stiffness_weight: [f64; 3],
    /// Design stiffness F, row-major (N/m, …): Â1 = M⁻¹F. Zero (freely floating barge).
    pub design_stiffness: [[f64; 3]; 3],
    /// Cap on ρ1 (s⁻¹); `None` in `paper` mode (extension).
    pub rho1_max_per_s: Option<f64>,
    /// Wind feed-forward (extension).
    pub wind_feed_forward: Option<WindFeedForward>,
    /// Disturbance estimate (extension).
    pub disturbance_estimate: Option<DisturbanceEstimate>,
    /// Model-error bounds for the design conditions.
    pub bounds: DesignBounds,
}

impl ObrcConfig {
    /// The paper's gains, no extensions.
    pub fn paper() -> Self {
        ObrcConfig {
            k_per_s: [PAPER_K_PER_S; 3],
            k1_per_s: [PAPER_K_PER_S; 3],
            rho_per_s: PAPER_RHO_PER_S,
            alpha: PAPER_ALPHA,
            beta: PAPER_BETA,
            stiffness_weight: [1.0; 3],
            design_stiffness: [[0.0; 3]; 3],
            rho1_max_per_s: None,
            wind_feed_forward: None,
            disturbance_estimate: None,
            bounds: DesignBounds::default(),
        }
    }
}

/// PID settings (docs/MODEL.md §5.2), mass-normalised.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PidConfig {
    /// KP per axis (s⁻²).
    pub kp_per_s2: [f64; 3],
    /// KI per axis (s⁻³).
    pub ki_per_s3: [f64; 3],
    /// KD per axis (s⁻¹).
    pub kd_per_s: [f64; 3],
    /// Anti-windup bound on |KI ∫η| (m/s², m/s², rad/s²). Default (assumption): 0.05 m/s² and
    /// 5·10⁻⁴ rad/s², about what the default layout's 3.6 MN can give the 52,507 t barge.
    pub integral_limit: [f64; 3],
}

impl PidConfig {
    /// The paper's gains.
    pub fn paper() -> Self {
        PidConfig {
            kp_per_s2: [PAPER_KP_PER_S2; 3],
            ki_per_s3: [PAPER_KI_PER_S3; 3],
            kd_per_s: [PAPER_KD_PER_S; 3],
            integral_limit: [0.05, 0.05, 5e-4],
        }
    }
}

/// Tuning of the Fossen & Strand passive observer ([`crate::wave_filter`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PassiveObserverConfig {
    /// Wave peak period the notch sits on, per DOF (s). Default 7 s, the paper's PID sea state.
    pub wave_period_s: [f64; 3],
    /// Relative damping ζ of the wave model (–). Default 0.1 (Fossen 2011).
    pub zeta: [f64; 3],
    /// Notch damping ζn (–). Default 1.0 (Fossen 2011).
    pub zeta_notch: [f64; 3],
    /// Filter cut-off ω_c over ω0 (–, > 1). Default 1.2.
    pub cutoff_ratio: [f64; 3],
    /// K4 per unit of the diagonal of M (s⁻²). Default 0.1.
    pub k4_per_s2: [f64; 3],
    /// K3 per unit of the diagonal of M (s⁻³). Default 0.01 (K3/K4 = 0.1 s⁻¹ < ω0).
    pub k3_per_s3: [f64; 3],
    /// Bias time constant T (s). Default 1000 s (1/T ≪ K3/K4).
    pub bias_time_constant_s: [f64; 3],
}

impl Default for PassiveObserverConfig {
    fn default() -> Self {
        PassiveObserverConfig {
            wave_period_s: [7.0; 3],
            zeta: [0.1; 3],
            zeta_notch: [1.0; 3],
            cutoff_ratio: [1.2; 3],
            k4_per_s2: [0.1; 3],
            k3_per_s3: [0.01; 3],
            bias_time_constant_s: [1000.0; 3],
        }
    }
}

/// The position source of the control laws.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Estimator {
    /// The raw measurement (the paper).
    PassThrough,
    /// The passive wave-filtering observer.
    PassiveObserver(PassiveObserverConfig),
}

/// How the demand reaches the plant.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Actuation {
    /// τ directly, as the paper did (status `TAU_ONLY`, empty thruster list).
    Paper,
    /// Allocated to the thruster layout.
    Thrusters,
}

/// The kind of one configured thruster.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum ThrusterKind {
    /// Azimuth thruster.
    Azimuth {
        /// Slew rate limit (rad/s).
        max_rate_radps: f64,
        /// The arc it may point in, `[from, to]` (rad): from `from` through increasing angle
        /// to `to`, with from ≤ 0 ≤ to (it starts pointing forward) and to − from < 2π.
        /// `None`: any direction.
        arc_rad: Option<[f64; 2]>,
    },
    /// Fixed-direction thruster.
    Fixed {
        /// Direction of positive thrust (rad, body frame, 0 = forward, + to starboard).
        angle_rad: f64,
        /// Lowest thrust (N; negative when reversible).
        min_thrust_n: f64,
    },
}

/// One configured thruster.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ThrusterConfig {
    /// Position forward of the CoG (m).
    pub x_m: f64,
    /// Position to starboard of the CoG (m).
    pub y_m: f64,
    /// Rating (N).
    pub max_thrust_n: f64,
    /// Allocation weight (–, > 0; larger means used less). Default 1.
    pub weight: f64,
    /// Kind.
    pub kind: ThrusterKind,
}

/// The default layout of docs/MODEL.md §3: six 600 kN azimuths at (x from the stern, y) =
/// (15, ±23.5), (80, ±20), (165, ±10) m, given relative to a CoG at `cog_from_stern_m` forward
/// of the stern and `cog_y_m` to starboard of the centreline. Order: port then starboard,
/// aft to forward (port = negative y).
pub fn default_layout(cog_from_stern_m: f64, cog_y_m: f64) -> Vec<ThrusterConfig, MAX_THRUSTERS> {
    let mut v = Vec::new();
    for &(x, y) in &[(15.0, 23.5), (80.0, 20.0), (165.0, 10.0)] {
        for side in [-1.0, 1.0] {
            let t = ThrusterConfig {
                x_m: x - cog_from_stern_m,
                y_m: side * y - cog_y_m,
                max_thrust_n: DEFAULT_THRUSTER_MAX_N,
                weight: 1.0,
                kind: ThrusterKind::Azimuth {
                    max_rate_radps: DEFAULT_AZIMUTH_RATE_RADPS,
                    arc_rad: None,
                },
            };
            // Six entries always fit in MAX_THRUSTERS = 8.
            let _ = v.push(t);
        }
    }
    v
}

/// The redundancy groups of [`default_layout`] (docs/MODEL.md §2.3): a three-way split of the
/// switchboard, each section feeding one pair of neighbouring thrusters, the stern pair (T1, T2),
/// the mid pair (T3, T4) and the bow pair (T5, T6). Bit i is thruster i (0-based).
pub fn default_groups() -> Vec<u8, MAX_GROUPS> {
    let mut v = Vec::new();
    for g in [0b00_0011, 0b00_1100, 0b11_0000] {
        // Three groups always fit in MAX_GROUPS = 8.
        let _ = v.push(g);
    }
    v
}

/// The on-board consequence analysis ([`crate::consequence`]): the load estimate's filter and the
/// alarm's thresholds.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ConsequenceConfig {
    /// Time constant of the low-pass of the delivered τ that estimates the load to hold (s).
    /// Default 60 s: long against the waves (5–20 s) and the gusts' energetic periods, short
    /// against the minutes over which a DP operator acts on the alarm.
    pub load_filter_s: f64,
    /// The alarm is raised when a post-failure utilisation exceeds this (–). Default 1.
    pub alarm_above: f64,
    /// ... and cleared when all are below this (–). Default 0.95.
    pub clear_below: f64,
    /// Newton iterations per group per period (1–50). Default 8: along a random walk of the
    /// load the warm-started f32 solve then stays within 10⁻³ of the f64 off-line solve, and
    /// within 10 periods of a change of the thrusters available (test `consequence.rs`; at 4–6
    /// it lagged by up to 3.5·10⁻³ in one period of 1000).
    pub max_iterations: u32,
}

impl Default for ConsequenceConfig {
    fn default() -> Self {
        ConsequenceConfig {
            load_filter_s: 60.0,
            alarm_above: 1.0,
            clear_below: 0.95,
            max_iterations: 8,
        }
    }
}

/// Detection of thrusters whose feedback disagrees with their command.
///
/// The controller keeps an expected state per thruster (its command through a first-order lag
/// of `expected_lag_s`; the azimuth as commanded, which is already rate limited) and compares
/// the feedback against it. A disagreement that lasts `mismatch_time_us` drops the thruster
/// from the allocation and raises `THRUSTER_MISMATCH`; it stays dropped until
/// [`crate::Controller::reinstate_thruster`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ThrusterMonitorConfig {
    /// Time constant of the thrust response the controller expects (s). Assumption: 2 s; set
    /// it to the plant's thruster lag.
    pub expected_lag_s: f64,
    /// Thrust disagreement threshold as a fraction of the rating (–). Default 0.2.
    pub thrust_tol_frac: f64,
    /// Azimuth disagreement threshold (rad). Default 0.35 (20°).
    pub azimuth_tol_rad: f64,
    /// Azimuth is compared only above this fraction of the rating (–). Default 0.05.
    pub azimuth_check_min_frac: f64,
    /// How long a disagreement must last (µs). Default 10 s.
    pub mismatch_time_us: u64,
}

impl Default for ThrusterMonitorConfig {
    fn default() -> Self {
        ThrusterMonitorConfig {
            expected_lag_s: 2.0,
            thrust_tol_frac: 0.2,
            azimuth_tol_rad: 0.35,
            azimuth_check_min_frac: 0.05,
            mismatch_time_us: 10_000_000,
        }
    }
}

/// Allocation settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct AllocationConfig {
    /// Below this fraction of its rating an azimuth holds its angle (–), so that near-zero
    /// demands do not spin it. Default 0.001 (600 N of 600 kN): at 0.01 the held azimuths leave
    /// a PID residual of a few cm and 2.6 mrad on the test barge (test `pid_with_thrusters_converges`).
    pub hold_thrust_frac: f64,
    /// Slack weights q (surge, sway, yaw; –, each > 0) of the constrained allocation that runs
    /// when the demand cannot be met (`controller::allocation`'s module docs): their ratios
    /// are the priority order under saturation. Default
    /// [`crate::allocation::DEFAULT_SLACK_WEIGHTS`]: yaw first, then sway, then surge.
    pub slack_weights: [f64; 3],
    /// Thruster feedback monitoring.
    pub monitor: ThrusterMonitorConfig,
}

impl Default for AllocationConfig {
    fn default() -> Self {
        AllocationConfig {
            hold_thrust_frac: 0.001,
            slack_weights: crate::allocation::DEFAULT_SLACK_WEIGHTS,
            monitor: ThrusterMonitorConfig::default(),
        }
    }
}

/// Reference-model limits.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ReferenceConfig {
    /// Acceleration along a path (m/s²). Default 10⁻³ (a 0.02 m/s entry reaches speed in 20 s).
    pub accel_mps2: f64,
    /// Yaw rate of the reference (rad/s). Default 0.005 (0.29°/s).
    pub yaw_rate_radps: f64,
    /// Yaw acceleration (rad/s²). Default 10⁻⁴.
    pub yaw_accel_radps2: f64,
    /// Speed of a setpoint move (m/s). Default 0.05.
    pub setpoint_speed_mps: f64,
}

impl Default for ReferenceConfig {
    fn default() -> Self {
        ReferenceConfig {
            accel_mps2: 1e-3,
            yaw_rate_radps: 0.005,
            yaw_accel_radps2: 1e-4,
            setpoint_speed_mps: 0.05,
        }
    }
}

/// Input checking and timeouts.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct InputConfig {
    /// Largest |north|, |east| accepted (m). Default 10 km (f32 keeps 1 mm there).
    pub max_abs_position_m: f64,
    /// Largest |heading| accepted before wrapping (rad). Default 4π.
    pub max_abs_heading_rad: f64,
    /// Largest |u|, |v| accepted (m/s). Default 10.
    pub max_speed_mps: f64,
    /// Largest |r| accepted (rad/s). Default 0.5.
    pub max_yaw_rate_radps: f64,
    /// Largest wind speed accepted (m/s). Default 100.
    pub max_wind_mps: f64,
    /// Largest position change between accepted samples, beyond `max_speed_mps` times their
    /// interval (m). Default 2 m.
    pub position_jump_m: f64,
    /// Age of the last accepted sample that raises `SENSOR_TIMEOUT` (µs). Default 0.5 s.
    pub sensor_timeout_us: u64,
    /// Longest dead reckoning after the last accepted sample before the fail-safe (µs).
    /// Default 10 s (assumption: a DP system's position-reference hold-over).
    pub dead_reckoning_max_us: u64,
    /// Consecutive accepted samples that end a fail-safe (–). Default 10 (1 s at 10 Hz).
    pub resume_good_samples: u32,
    /// `true`: a fail-safe ends only with an operator `Mode { enabled: true }` (after the good
    /// samples). Default `false`.
    pub failsafe_needs_operator: bool,
    /// Unchanged heading for this long raises `HEADING_FROZEN` (µs). Default 60 s.
    pub heading_frozen_us: u64,
    /// Missing thruster feedback for this long raises `FEEDBACK_TIMEOUT` (µs). Default 1 s.
    pub feedback_timeout_us: u64,
    /// Missing heartbeat for this long raises `LINK_LOST` (µs); `None` disables the check.
    pub heartbeat_timeout_us: Option<u64>,
    /// How long an event alarm (sequence gap, rejected value, jump) stays set (µs). Default 5 s.
    pub event_alarm_hold_us: u64,
    /// Time constant of the velocity estimate from position differences, used when the sample
    /// has no velocity (s). Default 2 s.
    pub velocity_filter_s: f64,
}

impl Default for InputConfig {
    fn default() -> Self {
        InputConfig {
            max_abs_position_m: 10_000.0,
            max_abs_heading_rad: 4.0 * core::f64::consts::PI,
            max_speed_mps: 10.0,
            max_yaw_rate_radps: 0.5,
            max_wind_mps: 100.0,
            position_jump_m: 2.0,
            sensor_timeout_us: 500_000,
            dead_reckoning_max_us: 10_000_000,
            resume_good_samples: 10,
            failsafe_needs_operator: false,
            heading_frozen_us: 60_000_000,
            feedback_timeout_us: 1_000_000,
            heartbeat_timeout_us: None,
            event_alarm_hold_us: 5_000_000,
            velocity_filter_s: 2.0,
        }
    }
}

/// The whole configuration. Build one with [`ControllerConfig::paper`] or
/// [`ControllerConfig::with_thrusters`], change fields, then [`ControllerConfig::try_build`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ControllerConfig {
    /// Controller period h_c (µs).
    pub period_us: u64,
    /// The vessel model.
    pub vessel: VesselModel,
    /// The law at start.
    pub law: ControlLaw,
    /// Run DP from the start (`true`) or wait for an operator `Mode` (`false`).
    pub enabled_at_start: bool,
    /// OBRC settings.
    pub obrc: ObrcConfig,
    /// PID settings.
    pub pid: PidConfig,
    /// Position source.
    pub estimator: Estimator,
    /// Actuation mode.
    pub actuation: Actuation,
    /// Thruster layout (used in [`Actuation::Thrusters`]).
    pub thrusters: Vec<ThrusterConfig, MAX_THRUSTERS>,
    /// Redundancy groups: the thrusters that fail together (a switchboard section, the design's
    /// worst-case failure), each a bit mask over [`ControllerConfig::thrusters`], bit i =
    /// thruster i (0-based). Empty: none configured.
    pub redundancy_groups: Vec<u8, MAX_GROUPS>,
    /// Allocation settings.
    pub allocation: AllocationConfig,
    /// Consequence analysis settings (the groups it checks: [`ControllerConfig::redundancy_groups`]).
    pub consequence: ConsequenceConfig,
    /// Reference model.
    pub reference: ReferenceConfig,
    /// Input checking.
    pub input: InputConfig,
}

impl ControllerConfig {
    /// The paper's set-up: `period` 0.1 s, the paper's gains for both laws, the raw measurement
    /// as position source, τ applied directly. `mass` is M = M_RB + A∞ and `damping` D, both
    /// row-major 3×3 (surge, sway, yaw). The thruster layout is docs/MODEL.md's default about a CoG
    /// at [`DEFAULT_LCG_FROM_STERN_M`] (unused in `paper` actuation).
    pub fn paper(mass: [[f64; 3]; 3], damping: [[f64; 3]; 3], law: ControlLaw) -> Self {
        ControllerConfig {
            period_us: DEFAULT_PERIOD_US,
            vessel: VesselModel { mass, damping },
            law,
            enabled_at_start: true,
            obrc: ObrcConfig::paper(),
            pid: PidConfig::paper(),
            estimator: Estimator::PassThrough,
            actuation: Actuation::Paper,
            thrusters: default_layout(DEFAULT_LCG_FROM_STERN_M, 0.0),
            redundancy_groups: default_groups(),
            allocation: AllocationConfig::default(),
            consequence: ConsequenceConfig::default(),
            reference: ReferenceConfig::default(),
            input: InputConfig::default(),
        }
    }

    /// As [`ControllerConfig::paper`] but allocating to `layout` (e.g. [`default_layout`]), with
    /// no redundancy groups: they belong to the layout, so the caller sets them with it.
    pub fn with_thrusters(
        mass: [[f64; 3]; 3],
        damping: [[f64; 3]; 3],
        law: ControlLaw,
        layout: Vec<ThrusterConfig, MAX_THRUSTERS>,
    ) -> Self {
        ControllerConfig {
            actuation: Actuation::Thrusters,
            thrusters: layout,
            redundancy_groups: Vec::new(),
            ..Self::paper(mass, damping, law)
        }
    }

    /// The period h_c (s).
    pub fn period_s(&self) -> f64 {
        self.period_us as f64 * 1e-6
    }

    /// Validates the configuration and builds the runtime controller in scalar `T`
    /// (`f32` on the target, `f64` on the host).
    pub fn try_build<T: crate::Real>(&self) -> Result<crate::Controller<T>, ConfigError> {
        let report = self.check()?;
        Ok(crate::Controller::from_checked(self, report))
    }

    /// Validates the configuration and evaluates the OBRC design conditions, without building.
    ///
    /// The checks in order (the first failure is the error): the period, the vessel model, the
    /// OBRC, the PID, the estimator, the input checking, the reference, the allocation, the
    /// thruster layout (in thrusters actuation), the redundancy groups, then the design report.
    pub fn check(&self) -> Result<DesignReport, ConfigError> {
        if self.period_us == 0 {
            return Err(ConfigError::Invalid { field: "period_us", reason: "must be > 0" });
        }
        let model = self.check_vessel()?;
        self.check_obrc()?;
        self.check_pid()?;
        self.check_estimator()?;
        self.check_input()?;
        self.check_reference()?;
        self.check_allocation()?;
        if self.actuation == Actuation::Thrusters {
            self.check_thrusters()?;
            self.check_consequence()?;
        }
        self.check_groups()?;
        design_report(self, &model)
    }

    /// The vessel model and the OBRC's design stiffness: finite, M symmetric positive definite
    /// (and so invertible), the symmetric part of D positive semi-definite.
    fn check_vessel(&self) -> Result<CheckedModel, ConfigError> {
        use ConfigError as E;
        let m = Matrix3::from_fn(|i, j| row(&self.vessel.mass, i, j));
        let d = Matrix3::from_fn(|i, j| row(&self.vessel.damping, i, j));
        let f = Matrix3::from_fn(|i, j| row(&self.obrc.design_stiffness, i, j));
        finite_m(&m, "vessel.mass")?;
        finite_m(&d, "vessel.damping")?;
        finite_m(&f, "obrc.design_stiffness")?;
        let m_sym = (m + m.transpose()) * 0.5;
        if (m - m.transpose()).norm() > 1e-9 * m.norm() {
            return Err(E::Invalid { field: "vessel.mass", reason: "not symmetric" });
        }
        // A NaN (no convergence) refuses too.
        let lam = min3(&eig::sym3_eigenvalues(&rows(&m_sym)));
        if lam.is_nan() || lam <= 0.0 {
            return Err(E::Invalid { field: "vessel.mass", reason: "not positive definite" });
        }
        let Some(m_inv) = m.try_inverse() else {
            return Err(E::Invalid { field: "vessel.mass", reason: "singular" });
        };
        let d_sym = (d + d.transpose()) * 0.5;
        let lam = min3(&eig::sym3_eigenvalues(&rows(&d_sym)));
        if lam.is_nan() || lam < 0.0 {
            return Err(E::Invalid {
                field: "vessel.damping",
                reason: "symmetric part not positive semi-definite",
            });
        }
        Ok(CheckedModel { m, m_inv, d, f })
    }

    /// The OBRC's gains and its extensions' settings.
    fn check_obrc(&self) -> Result<(), ConfigError> {
        let o = &self.obrc;
        pos3(&o.k_per_s, "obrc.k_per_s")?;
        pos3(&o.k1_per_s, "obrc.k1_per_s")?;
        pos3(&o.stiffness_weight, "obrc.stiffness_weight")?;
        pos(o.rho_per_s, "obrc.rho_per_s")?;
        nonneg(o.alpha, "obrc.alpha")?;
        pos(o.beta, "obrc.beta")?;
        if let Some(c) = o.rho1_max_per_s {
            nonneg(c, "obrc.rho1_max_per_s")?;
        }
        if let Some(w) = &o.wind_feed_forward {
            for (x, n) in [
                (w.rho_air_kgpm3, "obrc.wind_feed_forward.rho_air_kgpm3"),
                (w.frontal_area_m2, "obrc.wind_feed_forward.frontal_area_m2"),
                (w.lateral_area_m2, "obrc.wind_feed_forward.lateral_area_m2"),
                (w.length_m, "obrc.wind_feed_forward.length_m"),
                (w.gain, "obrc.wind_feed_forward.gain"),
            ] {
                nonneg(x, n)?;
            }
            for (x, n) in [(w.cx, "cx"), (w.cy, "cy"), (w.cn, "cn")] {
                if !x.is_finite() {
                    return Err(ConfigError::Invalid { field: n, reason: "not finite" });
                }
            }
        }
        if let Some(b) = &o.disturbance_estimate {
            nonneg3(&b.gain_per_s3, "obrc.disturbance_estimate.gain_per_s3")?;
            nonneg3(&b.limit_mps2, "obrc.disturbance_estimate.limit_mps2")?;
        }
        Ok(())
    }

    /// The PID's gains.
    fn check_pid(&self) -> Result<(), ConfigError> {
        let p = &self.pid;
        nonneg3(&p.kp_per_s2, "pid.kp_per_s2")?;
        nonneg3(&p.ki_per_s3, "pid.ki_per_s3")?;
        nonneg3(&p.kd_per_s, "pid.kd_per_s")?;
        nonneg3(&p.integral_limit, "pid.integral_limit")
    }

    /// The passive observer's settings, when it is the estimator, and that RK4 at h_c resolves
    /// it.
    fn check_estimator(&self) -> Result<(), ConfigError> {
        use ConfigError as E;
        let Estimator::PassiveObserver(po) = &self.estimator else {
            return Ok(());
        };
        pos3(&po.wave_period_s, "estimator.wave_period_s")?;
        pos3(&po.zeta, "estimator.zeta")?;
        pos3(&po.zeta_notch, "estimator.zeta_notch")?;
        pos3(&po.k4_per_s2, "estimator.k4_per_s2")?;
        pos3(&po.k3_per_s3, "estimator.k3_per_s3")?;
        pos3(&po.bias_time_constant_s, "estimator.bias_time_constant_s")?;
        for &r in &po.cutoff_ratio {
            if !(r.is_finite() && r > 1.0) {
                return Err(E::Invalid {
                    field: "estimator.cutoff_ratio",
                    reason: "must be finite and > 1",
                });
            }
        }
        // RK4 at h_c must resolve the wave oscillator and the filter: |h λ| ≤ 2 for the
        // fastest rate (ω_c), well inside RK4's stability boundary (2.78 on the real axis).
        let h = self.period_s();
        for (&tp, &cr) in po.wave_period_s.iter().zip(po.cutoff_ratio.iter()) {
            let wc = 2.0 * core::f64::consts::PI / tp * cr;
            if h * wc > 2.0 {
                return Err(E::Invalid {
                    field: "estimator.wave_period_s",
                    reason: "period h_c too long for the wave filter (h·ω_c > 2)",
                });
            }
        }
        Ok(())
    }

    /// The input checking's limits.
    fn check_input(&self) -> Result<(), ConfigError> {
        let inp = &self.input;
        for (x, n) in [
            (inp.max_abs_position_m, "input.max_abs_position_m"),
            (inp.max_abs_heading_rad, "input.max_abs_heading_rad"),
            (inp.max_speed_mps, "input.max_speed_mps"),
            (inp.max_yaw_rate_radps, "input.max_yaw_rate_radps"),
            (inp.max_wind_mps, "input.max_wind_mps"),
            (inp.position_jump_m, "input.position_jump_m"),
            (inp.velocity_filter_s, "input.velocity_filter_s"),
        ] {
            pos(x, n)?;
        }
        if inp.max_abs_position_m > 16_000.0 {
            return Err(ConfigError::Invalid {
                field: "input.max_abs_position_m",
                reason: "beyond ±16 km f32 loses millimetre resolution",
            });
        }
        Ok(())
    }

    /// The reference model's limits.
    fn check_reference(&self) -> Result<(), ConfigError> {
        let r = &self.reference;
        nonneg(r.accel_mps2, "reference.accel_mps2")?;
        pos(r.yaw_rate_radps, "reference.yaw_rate_radps")?;
        nonneg(r.yaw_accel_radps2, "reference.yaw_accel_radps2")?;
        pos(r.setpoint_speed_mps, "reference.setpoint_speed_mps")
    }

    /// The allocation's and the thruster monitor's settings.
    fn check_allocation(&self) -> Result<(), ConfigError> {
        let a = &self.allocation;
        nonneg(a.hold_thrust_frac, "allocation.hold_thrust_frac")?;
        for q in a.slack_weights {
            pos(q, "allocation.slack_weights")?;
            if q > 1e12 {
                return Err(ConfigError::Invalid {
                    field: "allocation.slack_weights",
                    reason: "beyond 10¹² (the allocation's dual would be singular in f32)",
                });
            }
        }
        nonneg(a.monitor.expected_lag_s, "allocation.monitor.expected_lag_s")?;
        pos(a.monitor.thrust_tol_frac, "allocation.monitor.thrust_tol_frac")?;
        pos(a.monitor.azimuth_tol_rad, "allocation.monitor.azimuth_tol_rad")?;
        nonneg(a.monitor.azimuth_check_min_frac, "allocation.monitor.azimuth_check_min_frac")
    }

    /// The consequence analysis's settings.
    fn check_consequence(&self) -> Result<(), ConfigError> {
        use ConfigError as E;
        let c = &self.consequence;
        nonneg(c.load_filter_s, "consequence.load_filter_s")?;
        pos(c.alarm_above, "consequence.alarm_above")?;
        pos(c.clear_below, "consequence.clear_below")?;
        if c.clear_below > c.alarm_above {
            return Err(E::Invalid {
                field: "consequence.clear_below",
                reason: "above consequence.alarm_above (no hysteresis)",
            });
        }
        if !(1..=50).contains(&c.max_iterations) {
            return Err(E::Invalid {
                field: "consequence.max_iterations",
                reason: "not in 1..=50",
            });
        }
        Ok(())
    }

    /// The thruster layout: not empty, each thruster valid, and together able to produce all of
    /// surge, sway and yaw (the Gram matrix of their force columns positive definite).
    fn check_thrusters(&self) -> Result<(), ConfigError> {
        if self.thrusters.is_empty() {
            return Err(ConfigError::Invalid {
                field: "thrusters",
                reason: "empty in thrusters actuation",
            });
        }
        let mut g = Matrix3::<f64>::zeros();
        for t in &self.thrusters {
            g += thruster_gram(t)?;
        }
        let ev = eig::sym3_eigenvalues(&rows(&g));
        let (lo, hi) = (min3(&ev), max3(&ev));
        if lo.is_nan() || hi.is_nan() || lo <= 1e-9 * hi {
            return Err(ConfigError::Invalid {
                field: "thrusters",
                reason: "layout cannot produce all of surge, sway and yaw",
            });
        }
        Ok(())
    }

    /// The redundancy groups: each names at least one thruster, only thrusters of the layout,
    /// and not all of them (a group whose loss leaves no thruster is no redundancy).
    fn check_groups(&self) -> Result<(), ConfigError> {
        let n = self.thrusters.len();
        let all = 1u32.checked_shl(n as u32).map_or(u32::MAX, |b| b - 1);
        for &g in &self.redundancy_groups {
            let reason = if g == 0 {
                "a group names no thruster"
            } else if u32::from(g) & !all != 0 {
                "a group names a thruster beyond the layout"
            } else if u32::from(g) == all {
                "a group names every thruster: its loss leaves none"
            } else {
                continue;
            };
            return Err(ConfigError::Invalid { field: "redundancy_groups", reason });
        }
        Ok(())
    }

    /// Encodes the configuration in postcard into `buf` (what [`protocol::ConfigChunk`]s carry);
    /// returns the number of bytes. [`Error::TooLong`](protocol::Error::TooLong) when it does
    /// not fit.
    pub fn encode(&self, buf: &mut [u8]) -> Result<usize, protocol::Error> {
        protocol::to_slice(self, buf)
    }

    /// Decodes a configuration [`ControllerConfig::encode`] wrote; the whole of `bytes` must be
    /// used. It is not checked: [`ControllerConfig::try_build`] does that.
    pub fn decode(bytes: &[u8]) -> Result<Self, protocol::Error> {
        protocol::decode_payload(bytes)
    }

    /// A 64-bit FNV-1a digest of every setting (the `f64` bit patterns), for the handshake's
    /// [`protocol::HelloReply::config_digest`]. The settings in order: the period, the vessel,
    /// the law, the OBRC, the PID, the estimator, the actuation and the thrusters, the
    /// redundancy groups, the allocation, the reference, the input checking.
    pub fn digest(&self) -> u64 {
        let mut h = Fnv::new();
        h.u(self.period_us);
        for r in self.vessel.mass.iter().chain(self.vessel.damping.iter()) {
            h.fs(r);
        }
        h.u(match self.law {
            ControlLaw::Obrc => 1,
            ControlLaw::Pid => 2,
        });
        h.u(u64::from(self.enabled_at_start));
        h.obrc(&self.obrc);
        let p = &self.pid;
        for x in [&p.kp_per_s2, &p.ki_per_s3, &p.kd_per_s, &p.integral_limit] {
            h.fs(x);
        }
        h.estimator(&self.estimator);
        h.u(match self.actuation {
            Actuation::Paper => 20,
            Actuation::Thrusters => 21,
        });
        h.thrusters(&self.thrusters);
        h.u(self.redundancy_groups.len() as u64);
        for &g in &self.redundancy_groups {
            h.u(u64::from(g));
        }
        h.allocation(&self.allocation);
        let c = &self.consequence;
        h.fs(&[c.load_filter_s, c.alarm_above, c.clear_below]);
        h.u(u64::from(c.max_iterations));
        let r = &self.reference;
        h.fs(&[r.accel_mps2, r.yaw_rate_radps, r.yaw_accel_radps2, r.setpoint_speed_mps]);
        h.input(&self.input);
        h.0.finish()
    }
}

/// The checked vessel model of [`ControllerConfig::check`]: M, M⁻¹, D and the OBRC's design
/// stiffness.
struct CheckedModel {
    m: Matrix3<f64>,
    m_inv: Matrix3<f64>,
    d: Matrix3<f64>,
    f: Matrix3<f64>,
}

/// One thruster of the layout checked; its contribution to the Gram matrix of the layout's
/// force columns.
fn thruster_gram(t: &ThrusterConfig) -> Result<Matrix3<f64>, ConfigError> {
    use ConfigError as E;
    for (x, n) in [(t.x_m, "thrusters.x_m"), (t.y_m, "thrusters.y_m")] {
        if !x.is_finite() || libm::fabs(x) > 1e4 {
            return Err(E::Invalid { field: n, reason: "not finite or beyond 10 km" });
        }
    }
    pos(t.max_thrust_n, "thrusters.max_thrust_n")?;
    pos(t.weight, "thrusters.weight")?;
    match t.kind {
        ThrusterKind::Azimuth { max_rate_radps, arc_rad } => {
            pos(max_rate_radps, "thrusters.max_rate_radps")?;
            if let Some([from, to]) = arc_rad {
                let ok = from.is_finite()
                    && to.is_finite()
                    && from <= 0.0
                    && to >= 0.0
                    && to - from > 0.0
                    && to - from < core::f64::consts::TAU;
                if !ok {
                    return Err(E::Invalid {
                        field: "thrusters.arc_rad",
                        reason: "not [from, to] with from <= 0 <= to and 0 < to - from < 2 pi",
                    });
                }
            }
            let c1 = Vector3::new(1.0, 0.0, -t.y_m);
            let c2 = Vector3::new(0.0, 1.0, t.x_m);
            Ok(c1 * c1.transpose() + c2 * c2.transpose())
        }
        ThrusterKind::Fixed { angle_rad, min_thrust_n } => {
            if !angle_rad.is_finite() {
                return Err(E::Invalid { field: "thrusters.angle_rad", reason: "not finite" });
            }
            if !min_thrust_n.is_finite() || min_thrust_n > 0.0 {
                return Err(E::Invalid {
                    field: "thrusters.min_thrust_n",
                    reason: "must be finite and ≤ 0",
                });
            }
            let (s, c) = (libm::sin(angle_rad), libm::cos(angle_rad));
            let c1 = Vector3::new(c, s, t.x_m * s - t.y_m * c);
            Ok(c1 * c1.transpose())
        }
    }
}

/// [`ControllerConfig::digest`]'s encoding of settings into [`protocol::Fnv1a64`].
struct Fnv(protocol::Fnv1a64);
impl Fnv {
    fn new() -> Self {
        Fnv(protocol::Fnv1a64::new())
    }
    fn u(&mut self, x: u64) {
        self.0.write_u64(x);
    }
    fn fs(&mut self, xs: &[f64]) {
        for x in xs {
            self.u(x.to_bits());
        }
    }
    fn of(&mut self, x: Option<f64>) {
        match x {
            Some(v) => self.fs(&[1.0, v]),
            None => self.u(0),
        }
    }
    fn obrc(&mut self, o: &ObrcConfig) {
        self.fs(&o.k_per_s);
        self.fs(&o.k1_per_s);
        self.fs(&[o.rho_per_s, o.alpha, o.beta]);
        self.fs(&o.stiffness_weight);
        for r in &o.design_stiffness {
            self.fs(r);
        }
        self.of(o.rho1_max_per_s);
        match &o.wind_feed_forward {
            Some(w) => self.fs(&[
                1.0,
                w.rho_air_kgpm3,
                w.frontal_area_m2,
                w.lateral_area_m2,
                w.length_m,
                w.cx,
                w.cy,
                w.cn,
                w.gain,
            ]),
            None => self.u(0),
        }
        match &o.disturbance_estimate {
            Some(b) => {
                self.fs(&b.gain_per_s3);
                self.fs(&b.limit_mps2);
            }
            None => self.u(0),
        }
        self.fs(&[o.bounds.delta_a1_per_s2, o.bounds.delta_a2_rel]);
        self.fs(&o.bounds.disturbance);
        match &o.bounds.h_diag {
            Some(x) => self.fs(x),
            None => self.u(0),
        }
    }
    fn estimator(&mut self, e: &Estimator) {
        match e {
            Estimator::PassThrough => self.u(10),
            Estimator::PassiveObserver(po) => {
                self.u(11);
                for x in [
                    &po.wave_period_s,
                    &po.zeta,
                    &po.zeta_notch,
                    &po.cutoff_ratio,
                    &po.k4_per_s2,
                    &po.k3_per_s3,
                    &po.bias_time_constant_s,
                ] {
                    self.fs(x);
                }
            }
        }
    }
    fn thrusters(&mut self, ts: &[ThrusterConfig]) {
        for t in ts {
            self.fs(&[t.x_m, t.y_m, t.max_thrust_n, t.weight]);
            match t.kind {
                ThrusterKind::Azimuth { max_rate_radps, arc_rad } => {
                    self.fs(&[30.0, max_rate_radps]);
                    if let Some([from, to]) = arc_rad {
                        self.fs(&[32.0, from, to]);
                    }
                }
                ThrusterKind::Fixed { angle_rad, min_thrust_n } => {
                    self.fs(&[31.0, angle_rad, min_thrust_n])
                }
            }
        }
    }
    fn allocation(&mut self, a: &AllocationConfig) {
        self.fs(&[
            a.hold_thrust_frac,
            a.monitor.expected_lag_s,
            a.monitor.thrust_tol_frac,
            a.monitor.azimuth_tol_rad,
            a.monitor.azimuth_check_min_frac,
        ]);
        self.u(a.monitor.mismatch_time_us);
        self.fs(&a.slack_weights);
    }
    fn input(&mut self, i: &InputConfig) {
        self.fs(&[
            i.max_abs_position_m,
            i.max_abs_heading_rad,
            i.max_speed_mps,
            i.max_yaw_rate_radps,
            i.max_wind_mps,
            i.position_jump_m,
            i.velocity_filter_s,
        ]);
        for x in [
            i.sensor_timeout_us,
            i.dead_reckoning_max_us,
            u64::from(i.resume_good_samples),
            u64::from(i.failsafe_needs_operator),
            i.heading_frozen_us,
            i.feedback_timeout_us,
            i.event_alarm_hold_us,
        ] {
            self.u(x);
        }
        match i.heartbeat_timeout_us {
            Some(x) => self.u(x),
            None => self.u(u64::MAX),
        }
    }
}

fn row(m: &[[f64; 3]; 3], i: usize, j: usize) -> f64 {
    m.get(i).and_then(|r| r.get(j)).copied().unwrap_or(f64::NAN)
}

fn finite_m(m: &Matrix3<f64>, field: &'static str) -> Result<(), ConfigError> {
    if m.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(ConfigError::Invalid { field, reason: "not finite" })
    }
}

fn pos(x: f64, field: &'static str) -> Result<(), ConfigError> {
    if x.is_finite() && x > 0.0 {
        Ok(())
    } else {
        Err(ConfigError::Invalid { field, reason: "must be finite and > 0" })
    }
}

fn nonneg(x: f64, field: &'static str) -> Result<(), ConfigError> {
    if x.is_finite() && x >= 0.0 {
        Ok(())
    } else {
        Err(ConfigError::Invalid { field, reason: "must be finite and ≥ 0" })
    }
}

fn pos3(x: &[f64; 3], field: &'static str) -> Result<(), ConfigError> {
    x.iter().try_for_each(|&v| pos(v, field))
}

fn nonneg3(x: &[f64; 3], field: &'static str) -> Result<(), ConfigError> {
    x.iter().try_for_each(|&v| nonneg(v, field))
}

/// Why a configuration was rejected.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ConfigError {
    /// A field is out of its valid range.
    Invalid {
        /// The field (path in [`ControllerConfig`]).
        field: &'static str,
        /// What is wrong with it.
        reason: &'static str,
    },
    /// The discrete OBRC observer would be unstable at this period (a pole magnitude ≥ 1).
    ObserverUnstable {
        /// The axis (0 surge, 1 sway, 2 yaw).
        axis: u8,
        /// The ρ1 (s⁻¹, rounded down) at which it was found.
        rho1_per_s: u32,
    },
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ConfigError::Invalid { field, reason } => write!(f, "config field `{field}`: {reason}"),
            ConfigError::ObserverUnstable { axis, rho1_per_s } => write!(
                f,
                "OBRC observer unstable at this period on axis {axis} (ρ1 = {rho1_per_s} s⁻¹)"
            ),
        }
    }
}

/// One design condition of paper eq. 18–21 (docs/MODEL.md §5.1): met when `lhs > rhs`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DesignCondition {
    /// The condition as written.
    pub name: &'static str,
    /// Left-hand side (s⁻¹ or s⁻², as the condition).
    pub lhs: f64,
    /// Right-hand side (same unit).
    pub rhs: f64,
    /// `lhs > rhs`.
    pub met: bool,
}

/// The OBRC design conditions and the discrete observer's poles, as evaluated by
/// [`ControllerConfig::check`].
///
/// The norms are spectral norms. With only a bound on ‖ΔA1‖ (and ‖ΔA2‖) the terms
/// ‖(1/2β)ΔAᵀH⁻¹ΔA‖ are evaluated by their upper bound ‖ΔA‖²/(2β λmin(H)); λmin(Â2) is the
/// smallest eigenvalue of the symmetric part of Â2 = M⁻¹D (what bounds ν̃ᵀÂ2ν̃). The
/// conditions mix units (m and rad), as the paper's do; they are evaluated in SI as they stand.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DesignReport {
    /// (18) λmin(K1) > ‖(1/2β)ΔA1ᵀH⁻¹ΔA1‖, (19) λmin(Â2) > ‖(3β/2)H‖,
    /// (20) λmin(K) > ‖(1/2β)ΔA1ᵀH⁻¹ΔA1‖, (21) ρ > ‖(1/2β)ΔA2ᵀH⁻¹ΔA2‖ + ‖Δd‖.
    pub conditions: [DesignCondition; 4],
    /// The diagonal of H used.
    pub h_diag: [f64; 3],
    /// ‖ΔA2‖ used (s⁻¹).
    pub delta_a2_per_s: f64,
    /// ‖Δd‖ used (m/s²).
    pub delta_d_mps2: f64,
    /// Largest discrete observer pole magnitude over the axes at ρ1 = 0, at h_c.
    pub observer_radius_rho1_zero: f64,
    /// Largest discrete observer pole magnitude over the axes and over ρ1 up to 10⁹ s⁻¹ (or the
    /// cap), at h_c.
    pub observer_radius_worst: f64,
    /// Per axis (surge, sway, yaw), the largest pole magnitude of the *sampled-data* OBRC loop
    /// linearised at the setpoint (ρ1 = 0): the vessel axis m ẍ = −d ẋ + u (diagonals of M and
    /// D, the sway–yaw coupling neglected) driven through a zero-order hold at h_c by the law
    /// and the discrete observer. Above 1 the paper's law cannot settle at the setpoint at this
    /// period (docs/MODEL.md §5.1's sampled-data caution): it ends in a limit cycle that the growth
    /// of ρ1 bounds, or diverges from large offsets. Reported, not rejected, so that the paper's
    /// set-up stays runnable.
    pub sampled_loop_radius: [f64; 3],
}

impl DesignReport {
    /// `true` when the linearised sampled-data OBRC loop is stable on every axis.
    pub fn sampled_loop_stable(&self) -> bool {
        self.sampled_loop_radius.iter().all(|&r| r < 1.0)
    }
}

impl DesignReport {
    /// `true` when all four conditions are met.
    pub fn all_met(&self) -> bool {
        self.conditions.iter().all(|c| c.met)
    }
}

fn spectral_norm(a: &Matrix3<f64>) -> f64 {
    libm::sqrt(max3(&eig::sym3_eigenvalues(&rows(&(a.transpose() * a)))).max(0.0))
}

/// The rows of `m`.
fn rows(m: &Matrix3<f64>) -> [[f64; 3]; 3] {
    [
        [m[(0, 0)], m[(0, 1)], m[(0, 2)]],
        [m[(1, 0)], m[(1, 1)], m[(1, 2)]],
        [m[(2, 0)], m[(2, 1)], m[(2, 2)]],
    ]
}

/// The smallest of three values, as nalgebra's `Vector3::min` (`f64::min` folded).
fn min3(v: &[f64; 3]) -> f64 {
    v[0].min(v[1]).min(v[2])
}

/// The largest of three values, as nalgebra's `Vector3::max`.
fn max3(v: &[f64; 3]) -> f64 {
    v[0].max(v[1]).max(v[2])
}

/// The design report of a configuration whose vessel model `model` is checked: the design
/// conditions, the discrete observer's pole radii, the sampled-data loop's radii.
fn design_report(
    cfg: &ControllerConfig,
    model: &CheckedModel,
) -> Result<DesignReport, ConfigError> {
    let c = design_conditions(&cfg.obrc, model)?;
    let h = cfg.period_s();
    let (r0, worst) = observer_radii(&cfg.obrc, h)?;
    Ok(DesignReport {
        conditions: c.conditions,
        h_diag: c.h_diag,
        delta_a2_per_s: c.delta_a2_per_s,
        delta_d_mps2: c.delta_d_mps2,
        observer_radius_rho1_zero: r0,
        observer_radius_worst: worst,
        sampled_loop_radius: sampled_loop_radii(&cfg.obrc, model, h),
    })
}

/// The design conditions (18)–(21) and what they were evaluated with.
struct Conditions {
    conditions: [DesignCondition; 4],
    h_diag: [f64; 3],
    delta_a2_per_s: f64,
    delta_d_mps2: f64,
}

/// Paper eq. 18–21 for the OBRC `o` on the vessel `model` (see [`DesignReport`]).
fn design_conditions(o: &ObrcConfig, model: &CheckedModel) -> Result<Conditions, ConfigError> {
    let CheckedModel { m, m_inv, d, .. } = model;
    let a2 = m_inv * d;
    let lam_min_a2 = min3(&eig::sym3_eigenvalues(&rows(&((a2 + a2.transpose()) * 0.5))));
    let beta = o.beta;
    let h_diag = h_diag(o, m, d, lam_min_a2)?;
    let h_min = h_diag.iter().copied().fold(f64::INFINITY, f64::min);
    let h_max = h_diag.iter().copied().fold(0.0, f64::max);
    nonneg(o.bounds.delta_a1_per_s2, "obrc.bounds.delta_a1_per_s2")?;
    nonneg(o.bounds.delta_a2_rel, "obrc.bounds.delta_a2_rel")?;
    let dist =
        Vector3::new(o.bounds.disturbance[0], o.bounds.disturbance[1], o.bounds.disturbance[2]);
    if !dist.iter().all(|x| x.is_finite()) {
        return Err(ConfigError::Invalid {
            field: "obrc.bounds.disturbance",
            reason: "not finite",
        });
    }
    let da1 = o.bounds.delta_a1_per_s2;
    let da2 = o.bounds.delta_a2_rel * spectral_norm(&a2);
    let dd = (m_inv * dist).norm();
    let a1_term = da1 * da1 / (2.0 * beta * h_min);
    let a2_term = da2 * da2 / (2.0 * beta * h_min);
    let kmin = o.k_per_s.iter().copied().fold(f64::INFINITY, f64::min);
    let k1min = o.k1_per_s.iter().copied().fold(f64::INFINITY, f64::min);
    let c = |name, lhs: f64, rhs: f64| DesignCondition { name, lhs, rhs, met: lhs > rhs };
    let conditions = [
        c("(18) λmin(K1) > ‖(1/2β)ΔA1ᵀH⁻¹ΔA1‖", k1min, a1_term),
        c("(19) λmin(Â2) > ‖(3β/2)H‖", lam_min_a2, 1.5 * beta * h_max),
        c("(20) λmin(K) > ‖(1/2β)ΔA1ᵀH⁻¹ΔA1‖", kmin, a1_term),
        c("(21) ρ > ‖(1/2β)ΔA2ᵀH⁻¹ΔA2‖ + ‖Δd‖", o.rho_per_s, a2_term + dd),
    ];
    Ok(Conditions { conditions, h_diag, delta_a2_per_s: da2, delta_d_mps2: dd })
}

/// The diagonal of H: the configured one, or by default λ/(3β) with λ = λmin(Â2) (the smallest
/// eigenvalue of the symmetric part of M⁻¹D, `lam_min_a2`) when positive, else the smallest of
/// M⁻¹D's own eigenvalues.
fn h_diag(
    o: &ObrcConfig,
    m: &Matrix3<f64>,
    d: &Matrix3<f64>,
    lam_min_a2: f64,
) -> Result<[f64; 3], ConfigError> {
    // The eigenvalues of M⁻¹D (those of L⁻¹DL⁻ᵀ with M = LLᵀ) are real and positive; the
    // symmetric part of M⁻¹D, which the proof needs, can be indefinite when M couples sway and
    // yaw (its off-diagonal terms mix m/s and rad/s). The default H falls back on the former.
    let gen_min = eig::cholesky3(&rows(m))
        .and_then(|l| {
            let li = Matrix3::from_fn(|i, j| l[i][j]).try_inverse()?;
            Some(min3(&eig::sym3_eigenvalues(&rows(&(li * d * li.transpose())))))
        })
        .unwrap_or(lam_min_a2);
    let h_ref = if lam_min_a2 > 0.0 { lam_min_a2 } else { gen_min };
    Ok(match o.bounds.h_diag {
        Some(h) => {
            pos3(&h, "obrc.bounds.h_diag")?;
            h
        }
        None => [(h_ref / (3.0 * o.beta)).max(f64::MIN_POSITIVE); 3],
    })
}

/// The largest discrete observer pole magnitude at period `h` (see obrc::AxisTransition), over
/// the axes, at ρ1 = 0 and for ρ1 from 0 to a huge value (or the cap); an error at the first
/// unstable or non-finite one.
fn observer_radii(o: &ObrcConfig, h: f64) -> Result<(f64, f64), ConfigError> {
    let cap = o.rho1_max_per_s.unwrap_or(1e9);
    let mut r0 = 0.0f64;
    let mut worst = 0.0f64;
    for (axis, ((&k, &k1), &l)) in
        o.k_per_s.iter().zip(o.k1_per_s.iter()).zip(o.stiffness_weight.iter()).enumerate()
    {
        for (n, &rho1) in [0.0, 1e-2, 1.0, 1e2, 1e4, 1e6, 1e9].iter().enumerate() {
            let rho1 = f64::min(rho1, cap);
            let t = AxisTransition::<f64>::new(k + k1, l, o.rho_per_s + rho1, h);
            let r = t.spectral_radius();
            if !(r.is_finite() && r < 1.0) {
                return Err(ConfigError::ObserverUnstable {
                    axis: axis as u8,
                    rho1_per_s: rho1 as u32,
                });
            }
            if n == 0 {
                r0 = r0.max(r);
            }
            worst = worst.max(r);
        }
    }
    Ok((r0, worst))
}

/// [`DesignReport::sampled_loop_radius`] per axis at period `h`.
fn sampled_loop_radii(o: &ObrcConfig, model: &CheckedModel, h: f64) -> [f64; 3] {
    let CheckedModel { m, d, f, .. } = model;
    let mut sampled = [0.0; 3];
    for (i, r) in sampled.iter_mut().enumerate() {
        let at = |a: &[f64; 3]| a.get(i).copied().unwrap_or(f64::NAN);
        *r = SampledAxis {
            m: m[(i, i)],
            d: d[(i, i)],
            f: f[(i, i)],
            k: at(&o.k_per_s),
            k1: at(&o.k1_per_s),
            lam: at(&o.stiffness_weight),
            rho: o.rho_per_s,
            h,
        }
        .spectral_radius();
    }
    sampled
}

/// One axis of the sampled-data OBRC loop at ρ1 = 0 (see [`DesignReport::sampled_loop_radius`]):
/// the vessel axis m ẍ = −d ẋ + u, the law on it (with the design stiffness f) and the
/// discrete observer, at period `h`.
struct SampledAxis {
    /// Mass (kg or kg·m²), damping and design stiffness of the axis.
    m: f64,
    d: f64,
    f: f64,
    /// The observer gains K, K1 (s⁻¹), the stiffness weight λ and ρ (s⁻¹) of the axis.
    k: f64,
    k1: f64,
    lam: f64,
    rho: f64,
    /// The period h_c (s).
    h: f64,
}

impl SampledAxis {
    /// The loop's spectral radius. State [x, v, x̂, μ]; the plant is discretised exactly for the
    /// held u, the observer by [`AxisTransition`] as the controller runs it.
    fn spectral_radius(&self) -> f64 {
        let SampledAxis { m, d, f, k, k1, lam, rho, h } = *self;
        let a = d / m;
        let (e, g1, g2) = if a * h > 1e-9 {
            let e = libm::exp(-a * h);
            let g1 = (1.0 - e) / a; // ∫ e^{−a s} ds
            (e, g1, (h - g1) / a) // ∫∫
        } else {
            (1.0, h, 0.5 * h * h)
        };
        // u/m = cx x + cv v̂ with cx = f/m − λ, cv = a − ρ (the law with J = I, ρ1 = 0).
        let cx = f / m - lam;
        let cv = a - rho;
        let t = AxisTransition::<f64>::new(k + k1, lam, rho, h);
        let (p, gm) = (t.phi, t.gamma);
        // Rows: x⁺, v⁺, x̂⁺, μ⁺ from [x, v, x̂, μ] (μ = v̂ in one axis).
        let mat = [
            [1.0 + g2 * cx, g1, 0.0, g2 * cv],
            [g1 * cx, e, 0.0, g1 * cv],
            [gm[(0, 0)] * k1, 0.0, p[(0, 0)], p[(0, 1)]],
            [gm[(1, 0)] * k1, 0.0, p[(1, 0)], p[(1, 1)]],
        ];
        eig::spectral_radius4(&mat)
    }
}
