//! Host simulator of the float-over barge (MODEL.md §3, §4): hydrodynamic database and WAMIT
//! reader ([`hydrodb`], [`wamit`]), frequency-domain motion solver ([`freq`]), radiation
//! state-space fit and convolution reference ([`radiation`]), and the CLI functions behind
//! `hil hydro` ([`cli`]).
//!
//! Frames and units: SI; body axes x forward, y starboard, z down; earth frame NED. See
//! [`hydrodb`] for the database conventions.

// Tuples of fitted coefficients are clearer inline than behind one-use type aliases.
#![allow(clippy::type_complexity)]
// Index loops over fixed 6-DOF arrays read like the equations they implement.
#![allow(clippy::needless_range_loop)]

pub mod cli;
pub mod error;
pub mod freq;
pub mod hydrodb;
pub mod loads;
pub mod radiation;
pub mod sim;
pub mod util;
pub mod wamit;
pub mod waves;

pub use error::{PlantError, Result};
pub use hydrodb::{HydroDatabase, LoadingCondition};
pub use protocol;
pub use sim::{Actuation, ControllerModel, FlowConfig, Plant, PlantConfig, ViscousDamping, Waves};
