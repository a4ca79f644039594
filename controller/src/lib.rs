//! DP firmware core: estimators, control laws, thrust allocation and the fixed-step loop.
//!
//! `no_std`, no `alloc`, no panicking paths in the step; one generic implementation in
//! [`Real`] = `f32` (the Cortex-M4F target) or `f64` (the host).
//!
//! # Design note
//!
//! - **Control laws.** The OBRC of docs/MODEL.md §5.1 exactly (the paper's gains are the default,
//!   [`ObrcConfig::paper`]), with the documented extensions as options: stiffness weight Λ, wind
//!   feed-forward, a disturbance estimate, a cap on ρ1. The PID of §5.2 with the paper's
//!   mass-normalised gains, derivative on the measurement, clamped and conditional integral,
//!   wrapped heading error.
//! - **OBRC observer discretisation: exact for its linear part** ([`obrc::AxisTransition`]).
//!   With ψ, ρ1, the measurement and the allocation shortfall held over a period, the observer
//!   with the law in the loop is linear and decouples into one 2-state system per axis, which is
//!   integrated exactly (Sylvester's formula, `expm1`). Why: its discrete poles are exp(λh) with
//!   Re λ < 0 for any ρ1 ≥ 0, so the observer cannot go unstable when ρ1 = α‖K+K1‖‖η̂‖‖η̃‖
//!   becomes large in a transient, where an explicit scheme (Euler, RK4) fails once
//!   (ρ+ρ1)h ≳ 2–2.8; and it costs two `expm1` and a square root per distinct axis, so an OBRC
//!   step stays well under a microsecond. The configuration check computes the discrete poles
//!   at h_c over ρ1 ∈ [0, 10⁹] s⁻¹ and rejects the period if any has |z| ≥ 1 (with the exact
//!   scheme that can only happen through a numerical failure: positive gains make every pole
//!   stable). The plant loop still sees τ through a zero-order hold, which is docs/MODEL.md's
//!   sampled-data caution and not something an observer discretisation can remove.
//! - **Sampled-data result (measured, not assumed).** On a nominal 3-DOF barge model the
//!   paper's law through the zero-order hold at the default h_c = 0.1 s is linearly unstable at
//!   the setpoint (loop pole magnitude ≈ 1.0003 per axis, [`DesignReport::sampled_loop_radius`]):
//!   from small offsets it settles in a limit cycle of about 7 cm that ρ1 bounds, and from 5 m it
//!   diverges. At 0.05 s and below it converges. The linear analysis and the simulation agree
//!   (tests `design.rs`, `closed_loop.rs`). The check reports this; it does not reject it, so
//!   that the paper's set-up can be reproduced.
//! - **Wave filter.** Fossen & Strand's passive observer (wave states, bias, notch tuning),
//!   RK4 at h_c; or the raw measurement ([`Estimator::PassThrough`], the paper).
//! - **Allocation: weighted pseudo-inverse with iterative redistribution** (not a QP):
//!   extended thrust for azimuths, fixed-direction thrusters as one column, worst violator
//!   clipped and frozen per round, azimuth rate limits, an availability mask (tripped, or
//!   dropped after a command/feedback mismatch that lasts `mismatch_time_us`), `SATURATED` and
//!   `CAPACITY` when the demand cannot be met. See [`allocation`].
//! - **On sensor loss.** Every sample is checked (validity flags, finite, in range, age,
//!   sequence, position jump). A period without an accepted sample runs the estimator on the
//!   model (the passive observer without injection, or with the pass-through a nominal
//!   M ν̇ = −Dν + τ, η̇ = Jν predictor from the last sample) and sets `DEAD_RECKONING`, with
//!   `SENSOR_TIMEOUT` once the last accepted sample is older than `sensor_timeout_us`. After
//!   `dead_reckoning_max_us` without one the controller declares the **fail-safe**: zero thrust
//!   demanded, thrusters left at their azimuths, `FAIL_SAFE` set and `ACTIVE` cleared. It
//!   leaves the fail-safe after `resume_good_samples` consecutive accepted samples (and, if
//!   `failsafe_needs_operator`, an operator `Mode { enabled: true }`), restarting the
//!   estimators and the laws' internal states on the measurement.
//!
//! # Using it from a harness
//!
//! ```
//! use controller::{ControllerConfig, Controller};
//! use protocol::{ControlLaw, SensorSample, ToController, status, valid};
//!
//! // M = M_RB + A∞ and D (surge, sway, yaw, row-major), from the plant.
//! let m = [[5.5e7, 0.0, 0.0], [0.0, 9.0e7, 4.0e8], [0.0, 4.0e8, 1.6e11]];
//! let d = [[2.7e5, 0.0, 0.0], [0.0, 9.0e5, 0.0], [0.0, 0.0, 1.6e9]];
//! let cfg = ControllerConfig::paper(m, d, ControlLaw::Obrc);
//! let report = cfg.check().unwrap();
//! assert!(report.observer_radius_worst < 1.0);
//! let mut ctl: Controller<f64> = cfg.try_build().unwrap();
//! let sample = SensorSample {
//!     seq: 0, tick_us: 0, north_m: 0.5, east_m: 0.0, down_m: 0.0, roll_rad: 0.0,
//!     pitch_rad: 0.0, heading_rad: 0.0, body_velocity: None, yaw_rate_radps: None,
//!     wind_speed_mps: 0.0, wind_from_rad: 0.0, valid: valid::POSITION_NE | valid::HEADING,
//! };
//! let setpoint = protocol::Setpoint { north_m: 0.0, east_m: 0.0, heading_rad: 0.0 };
//! let cmd = ctl.step(0, &[ToController::Setpoint(setpoint), ToController::Sensor(sample)]);
//! assert!(cmd.status & status::ACTIVE != 0 && cmd.status & status::TAU_ONLY != 0);
//! assert!(cmd.tau[0] < 0.0); // pushes back towards the setpoint
//! assert_eq!(ctl.config_digest(), cfg.digest());
//! ```
//!
//! - Configuration: [`ControllerConfig::paper`] (τ only) or [`ControllerConfig::with_thrusters`]
//!   with [`default_layout`]`(cog_from_stern_m, cog_y_m)`; pick the law, the estimator, the
//!   actuation and `period_us` by setting the fields; [`ControllerConfig::check`] gives the
//!   [`DesignReport`] without building.
//! - Each period: [`Controller::step`]`(now_us, &inbox)` with the messages that arrived, in order.
//!   Its result carries the status and alarm words of [`protocol::status`] and
//!   [`protocol::alarm`].
//! - Read-only: [`Controller::position_estimate`], [`Controller::reference`],
//!   [`Controller::error`], [`Controller::tau_applied`], [`Controller::mode`],
//!   [`Controller::diagnostics`], [`Controller::config_digest`] (for
//!   [`protocol::HelloReply::config_digest`]).
//! - Thruster feedback must list the thrusters in layout order. A `Hello` passed to `step` is
//!   counted and ignored: the handshake is the caller's.
#![cfg_attr(not(any(test, feature = "std")), no_std)]
#![cfg_attr(not(test), deny(clippy::unwrap_used, clippy::expect_used, clippy::panic))]

pub mod allocation;
pub mod azimuth_arc;
pub mod capability;
pub mod config;
pub mod consequence;
mod controller;
mod eig;
pub mod math;
pub mod obrc;
pub mod pid;
pub mod reference;
pub mod wave_filter;

pub use config::*;
pub use controller::{Controller, Diagnostics, MAX_TAU, Mode};
pub use math::Real;
pub use protocol;
