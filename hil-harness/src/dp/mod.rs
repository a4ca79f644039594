//! The DP run: the real plant (`plant`) and controller (`controller`) behind the harness's seams
//! ([`PlantSide`](crate::engine::sides::PlantSide),
//! [`ControllerSide`](crate::engine::sides::ControllerSide)), configured from a
//! [`Scenario`](scenario::Scenario), with the faults of the scenario applied where they act and
//! the samples of the run recorded for the statistics.
//!
//! - [`setup`]: the plant's and the controller's configuration of a scenario, and the geometry of
//!   the presets; [`plant_side`]: [`plant_side::DpPlant`]; [`controller_side`]:
//!   [`controller_side::DpController`].
//! - [`scenario`]: the scenario (model, TOML and flag layer, presets); [`vessel`]: the vessel
//!   file (thrusters, redundancy groups); [`faults`]: `--fault`;
//!   [`sensor_noise`]: the sensors' measurement noise.
//! - [`qemu`]: the firmware in QEMU as a controller side, loaded with the run's configuration;
//!   [`firmware_cfg`]: the firmware's built-in configuration (for a board without a host).
//! - [`log_meta`]: what a frame log says of its run, for `hil replay`.

pub mod controller_side;
pub mod faults;
pub mod firmware_cfg;
pub mod log_meta;
pub mod plant_side;
pub mod qemu;
pub mod scenario;
pub mod sensor_noise;
pub mod setup;
pub mod vessel;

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

/// A scenario whose plant or controller cannot be built, with what is wrong.
#[derive(Debug, thiserror::Error)]
pub enum SetupError {
    /// The plant refused its configuration, or the database lacks what it needs.
    #[error(transparent)]
    Plant(#[from] plant::PlantError),
    /// The controller refused its configuration.
    #[error("controller configuration: {0}")]
    Controller(controller::ConfigError),
    /// A fault names a redundancy group the vessel does not have.
    #[error("{0}")]
    NoSuchGroup(String),
    /// A fault names a thruster the layout does not have.
    #[error(
        "fault `{fault}`: thruster {thruster} does not exist ({count} thrusters{})",
        if *count == 0 { "; thruster faults need --actuation thrusters" } else { "" }
    )]
    NoSuchThruster {
        /// The fault's `--fault` text.
        fault: String,
        /// The thruster it names (from 1).
        thruster: usize,
        /// How many thrusters the scenario has.
        count: usize,
    },
    /// The database's reference point has no distance from the stern.
    #[error(
        "database {database}: its reference point has no distance from the stern (import it with \
         `hil hydro import-wamit --ref-from-stern M`), so thrusters and fenders cannot be placed"
    )]
    NoSternReference {
        /// The database's name.
        database: String,
    },
    /// The vessel has no loading condition for the preset.
    #[error("preset {preset}: vessel `{vessel}` has no loading condition for it ([loading] {key})")]
    NoLoading {
        /// The vessel's name.
        vessel: String,
        /// The preset.
        preset: &'static str,
        /// Its `[loading]` key.
        key: &'static str,
    },
}
