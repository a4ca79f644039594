//! The DP run: the real plant (`plant`) and controller (`controller`) behind the harness's seams
//! ([`PlantSide`](crate::engine::sides::PlantSide),
//! [`ControllerSide`](crate::engine::sides::ControllerSide)), configured from a
//! [`Scenario`](scenario::Scenario), with the faults of the scenario applied where they act and
//! the samples of the run recorded for the statistics.
//!
//! - [`setup`]: the plant's and the controller's configuration of a scenario, and the geometry of
//!   the presets; [`plant_side`]: [`plant_side::DpPlant`]; [`controller_side`]:
//!   [`controller_side::DpController`].
//! - [`scenario`]: the scenario (model, TOML and flag layer, presets); [`faults`]: `--fault`;
//!   [`sensor_noise`]: the sensors' measurement noise.
//! - [`qemu`]: the firmware in QEMU as a controller side; [`firmware_cfg`]: the firmware's
//!   built-in configuration.

pub mod controller_side;
pub mod faults;
pub mod firmware_cfg;
pub mod plant_side;
pub mod qemu;
pub mod scenario;
pub mod sensor_noise;
pub mod setup;

/// The database the presets use, relative to the repository root.
pub const DEFAULT_DB: &str = "data/tu-barge/tu_barge.db.json";

/// Finds the default database: relative to the working directory, else to the source tree the
/// binary was built from.
pub fn default_db() -> std::path::PathBuf {
    let here = std::path::PathBuf::from(DEFAULT_DB);
    if here.is_file() {
        return here;
    }
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join(DEFAULT_DB)
}

/// A scenario that cannot be set up: the message says what and why.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct SetupError(pub String);

impl From<plant::PlantError> for SetupError {
    fn from(e: plant::PlantError) -> Self {
        SetupError(e.to_string())
    }
}
