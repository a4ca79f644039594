//! The barge plant and the DP controller as FMI 3.0 co-simulation models (`fmi-export`), and
//! the bundler that writes their `.fmu` files (docs/FMI.md).
//!
//! The models are the harness's own sides, not a second implementation: [`plant::PlantFmu`]
//! runs `hil_harness::dp::plant_side::DpPlant` and [`controller::ControllerFmu`] runs
//! `hil_harness::dp::controller_side::DpController` (the `no_std` `controller` crate), both
//! built from the same `Scenario` layer as `hil run`. What travels between them as FMI
//! variables is what travels between them as `protocol` messages in `hil run`, field by field
//! ([`wire`]), so a master that calls them in the order of `hil run`'s lockstep loop (the
//! controller's `doStep` before the plant's, docs/FMI.md) reproduces its run.
//!
//! The shared libraries are the two small `cdylib` crates `fmu/dp-plant` and
//! `fmu/dp-controller`, which only call `fmi_export::export_fmu!` on these types: kept apart so
//! that this crate (and the bundler linked with it) does not carry two sets of the FMI symbols.

pub mod bundle;
pub mod controller;
pub mod params;
pub mod plant;
pub mod wire;

/// The largest number of thrusters an FMU's per-thruster arrays hold
/// ([`protocol::MAX_THRUSTERS`]); a vessel with fewer leaves the rest zero.
pub const THRUSTERS: usize = protocol::MAX_THRUSTERS;
