//! What a frame log says of the run that wrote it (its description record, JSON): the resolved
//! scenario, the database and which controller ran, so that `hil replay FILE` rebuilds the same
//! controller without being told the run's flags.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::dp::scenario::Scenario;
use crate::link::record::Log;
use crate::results::provenance::Build;

/// Which controller a log's run had.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum LoggedController {
    /// `controller::Controller<f64>` on the host.
    Native,
    /// The firmware in QEMU.
    Qemu,
    /// The toy controller of `hil run --toy`.
    Toy,
}

/// The description record of a log.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LogMeta {
    /// Which controller ran.
    pub controller: LoggedController,
    /// The resolved scenario (`None` for the toy).
    pub scenario: Option<Scenario>,
    /// The hydrodynamic database the controller's configuration was built from (`None` for
    /// the toy).
    pub database: Option<PathBuf>,
    /// The `hil` that wrote the log.
    pub build: Build,
}

impl LogMeta {
    /// The description of a DP run of `scenario` on `database`.
    pub fn dp(controller: LoggedController, scenario: &Scenario, database: &Path) -> LogMeta {
        LogMeta {
            controller,
            scenario: Some(scenario.clone()),
            database: Some(database.to_path_buf()),
            build: Build::this(),
        }
    }

    /// The description of a toy run.
    pub fn toy() -> LogMeta {
        LogMeta {
            controller: LoggedController::Toy,
            scenario: None,
            database: None,
            build: Build::this(),
        }
    }

    /// Its JSON, as the log holds it.
    pub fn to_json(&self) -> String {
        // A struct of strings, numbers and paths always serialises.
        serde_json::to_string(self).unwrap_or_default()
    }

    /// The description `log` holds; the message says what is wrong with it.
    pub fn of(log: &Log) -> Result<LogMeta, String> {
        let text = log.meta.as_deref().ok_or(
            "the log holds no description of its run (its first record), so the controller \
             cannot be rebuilt",
        )?;
        let meta: LogMeta = serde_json::from_str(text)
            .map_err(|e| format!("the log's description of its run does not read: {e}"))?;
        if meta.controller != LoggedController::Toy
            && (meta.scenario.is_none() || meta.database.is_none())
        {
            return Err("the log's description names no scenario or database".into());
        }
        Ok(meta)
    }
}
