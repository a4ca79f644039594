//! Host simulator of the float-over barge (docs/MODEL.md §3, §4).
//!
//! Frames and units: SI; body axes x forward, y starboard, z down, about the CoG; earth frame
//! NED. See [`hydro::database`] for the database conventions (reference point, axes, units,
//! phases).
//!
//! # Layout
//!
//! - [`hydro`]: the barge's hydrodynamics, independent of the sea state: the database
//!   ([`hydro::database`]), WAMIT import, the radiation fit and its passivity, the frequency
//!   domain.
//! - [`env`](mod@env): the environment: waves, wind and gusts, the direction convention.
//! - [`loads`]: drag of wind and current, thrusters, fenders.
//! - [`sim`]: the simulator [`Plant`] and its configuration [`PlantConfig`].
//! - [`util`], [`error`].
//!
//! # Public API (what the harness uses)
//!
//! - Load a database: [`HydroDatabase::load`] (JSON, versioned, validated; errors name file and
//!   line); import WAMIT output: [`hydro::wamit::import`] (the `hil hydro` reports are
//!   the harness's).
//! - Pick a loading condition: [`HydroDatabase::loading_condition`], or build one from the
//!   paper's data: [`LoadingCondition::paper_bow_entry`], [`LoadingCondition::paper_stern_entry`].
//! - Build a plant: [`Plant::new`] from a [`PlantConfig`] (loading condition, [`Waves`]
//!   (JONSWAP [`env::waves::SeaState`] with seed and component count, or a regular wave), wind
//!   and current ([`FlowConfig`]: speed, heading β in the one convention of [`env::direction`],
//!   the loaded parts; the wind's from [`env::wind::WindBlock`]s under a
//!   [`env::wind::WindProfile`]), optional wind gusts ([`env::wind::GustConfig`], NPD spectrum),
//!   [`Actuation`] (`Paper` τ or `Thrusters` with [`loads::ThrusterSpec::default_layout`]), fenders
//!   ([`loads::FenderLayout::paper_bow_entry`]), step `h_s`, viscous damping, radiation fit
//!   options ([`sim::PLANT_FIT`])).
//! - Drive it: [`Plant::set_tau`] (paper mode) or [`Plant::set_thruster_commands`], then
//!   [`Plant::step`] (no allocation). Faults: [`Plant::set_thruster_fault`] with
//!   [`loads::ThrusterFault`] (trip, stuck azimuth, degraded, reversed).
//! - Read it: [`Plant::eta`] (CoG NED position, Euler angles), [`Plant::nu`],
//!   [`Plant::body_acceleration`], [`Plant::thrusters`], [`Plant::tick_us`],
//!   [`Plant::wind_speed_mps`] and [`Plant::wind_load`] (gusts included),
//!   [`Plant::sensor_sample`] and [`Plant::thruster_feedback`] (protocol messages),
//!   [`Plant::controller_model`] (3×3 surge/sway/yaw `M_RB + A∞` and linear damping).
//! - Verify it: [`hydro::freq`] (frequency-domain RAO), [`hydro::radiation`] (fit report,
//!   convolution reference).
//!
//! - Check the radiation fit's passivity: [`hydro::radiation::RadiationFit::passivity`] (also a
//!   line of the fit report, `hil hydro fit`); enforce it (opt-in,
//!   [`hydro::radiation::FitOptions::enforce_passivity`], `hil hydro fit --enforce-passivity`):
//!   [`hydro::passivity`].
//!
//! Slow drift: the database's full difference-frequency QTF ([`hydro::wamit::read_12d`],
//! [`hydro::database::Qtf`]) when it has one, in a rank-truncated eigen-decomposition (O(rN) per
//! evaluation), else Newman's approximation; chosen by [`PlantConfig::slow_drift`] (see
//! [`env::waves`]). Wind gusts: the NPD spectrum ([`env::wind`]).
//!
//! Not done yet: wind gusts are longitudinal only and the same at every point of the barge
//! ([`env::wind`]). Passivity enforcement is not the default: the shipped database's 1.5 rad/s
//! fit is not passive (−1.12 scaled at 1.619 rad/s), and enforcing it would cost R² 0.76 in B55
//! (`tests/radiation_fit.rs`).

// Tuples of fitted coefficients are clearer inline than behind one-use type aliases.
#![allow(clippy::type_complexity)]
// Index loops over fixed 6-DOF arrays read like the equations they implement.
#![allow(clippy::needless_range_loop)]

pub mod env;
pub mod error;
pub mod hydro;
pub mod loads;
pub mod sim;
pub mod util;

pub use error::{PlantError, Result};
pub use hydro::database::{HydroDatabase, LoadingCondition};
pub use protocol;
pub use sim::{
    Actuation, ControllerModel, FlowConfig, Plant, PlantConfig, ViscousDamping, WaveStages, Waves,
};
