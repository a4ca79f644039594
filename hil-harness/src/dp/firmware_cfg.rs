//! The firmware's built-in configuration (`firmware/src/vessel.rs`), generated from the
//! database: what the firmware runs on a board without a host. A run with a host (`hil run
//! --transport qemu`) loads the scenario's configuration into it instead
//! ([`crate::dp::qemu::QemuController::load_config`]).

use std::path::Path;

use crate::dp::SetupError;
use crate::dp::plant_side::DpPlant;
use crate::dp::scenario::{Preset, Scenario};

/// The preset whose vessel model the firmware is built with.
pub const FIRMWARE_PRESET: Preset = Preset::Standby;

/// The text of `firmware/src/vessel.rs` for the database at `db_path`.
pub fn vessel_rs(db_path: &Path) -> Result<String, SetupError> {
    let db = plant::HydroDatabase::load(db_path)?;
    let (_, cfg) = DpPlant::new(&db, &Scenario::preset(FIRMWARE_PRESET), 1_000_000)?;
    let m = cfg.vessel.mass;
    let d = cfg.vessel.damping;
    let mat = |a: [[f64; 3]; 3]| {
        let rows: Vec<String> =
            a.iter().map(|r| format!("    [{:?}, {:?}, {:?}],", r[0], r[1], r[2])).collect();
        format!("[\n{}\n]", rows.join("\n"))
    };
    Ok(format!(
        "//! The firmware's built-in vessel model: the {preset} loading condition of `{db}`.\n\
         //!\n\
         //! Generated from the database by `UPDATE_FIRMWARE_VESSEL=1 cargo test -p hil-harness\n\
         //! --test committed_data`; do not edit. Without the variable that test fails when this\n\
         //! file is out of date.\n\
         \n\
         use controller::ControllerConfig;\n\
         use protocol::ControlLaw;\n\
         \n\
         /// M = M_RB + A∞ (surge, sway, yaw about the CoG; kg, kg·m, kg·m²), symmetric part.\n\
         #[rustfmt::skip]\n\
         pub const MASS: [[f64; 3]; 3] = {};\n\
         \n\
         /// Linear damping D (surge, sway, yaw; N·s/m, N·s, N·m·s).\n\
         #[rustfmt::skip]\n\
         pub const DAMPING: [[f64; 3]; 3] = {};\n\
         \n\
         /// The built-in configuration: paper actuation (τ only), OBRC at start, h_c = 0.1 s,\n\
         /// the T-U barge's thruster layout and redundancy groups (`vessels/tu-barge.toml`).\n\
         pub fn config() -> ControllerConfig {{\n    \
             ControllerConfig::paper(MASS, DAMPING, ControlLaw::Obrc)\n\
         }}\n",
        mat(m),
        mat(d),
        preset = FIRMWARE_PRESET.name(),
        db = crate::dp::DEFAULT_DB,
    ))
}
