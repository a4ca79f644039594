//! The firmware's built-in vessel model: the standby loading condition of `data/tu-barge/tu_barge.db.json`.
//!
//! Generated from the database by `UPDATE_FIRMWARE_VESSEL=1 cargo test -p hil-harness
//! --test committed_data`; do not edit. Without the variable that test fails when this
//! file is out of date.

use controller::ControllerConfig;
use protocol::ControlLaw;

/// M = M_RB + A∞ (surge, sway, yaw about the CoG; kg, kg·m, kg·m²), symmetric part.
#[rustfmt::skip]
pub const MASS: [[f64; 3]; 3] = [
    [55062592.525, 3.6379786875e-12, -2.3283059499999997e-10],
    [3.6379786875e-12, 62793572.0, -67667527.5],
    [-2.3283059499999997e-10, -67667527.5, 142284634501.2],
];

/// Linear damping D (surge, sway, yaw; N·s/m, N·s, N·m·s).
#[rustfmt::skip]
pub const DAMPING: [[f64; 3]; 3] = [
    [550625.92525, 0.0, 0.0],
    [0.0, 627935.72, 0.0],
    [0.0, 0.0, 1422846345.012],
];

/// The built-in configuration: paper actuation (τ only), OBRC at start, h_c = 0.1 s,
/// the T-U barge's thruster layout and redundancy groups (`vessels/tu-barge.toml`).
pub fn config() -> ControllerConfig {
    ControllerConfig::paper(MASS, DAMPING, ControlLaw::Obrc)
}
