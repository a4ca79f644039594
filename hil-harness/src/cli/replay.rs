//! `hil replay`: a log's sensor frames fed to the controller again, its commands checked bit for
//! bit. The log says which controller ran, with which scenario and database
//! ([`crate::dp::log_meta`]), so no flag is needed.

use std::path::PathBuf;

use clap::Args;

use crate::cli::error::CliError;
use crate::cli::setup::dp_controller;
use crate::dp::log_meta::{LogMeta, LoggedController};
use crate::engine::fixture::ToyController;
use crate::engine::replay::replay;
use crate::link::record;

/// Arguments of `hil replay`.
#[derive(Debug, Args)]
pub struct ReplayArgs {
    /// The log written by `hil run --record` or `hil controller --record`.
    pub log: PathBuf,
    /// The hydrodynamic database, where it is not where the log says it was read from (the
    /// replayed controller's configuration is built from it; a different database replays
    /// differently).
    #[arg(long, value_name = "FILE")]
    pub db: Option<PathBuf>,
}

/// `hil replay`: the log's sensor frames into the controller again, every command compared.
pub fn cmd_replay(a: &ReplayArgs) -> Result<(), CliError> {
    let path = a.log.display();
    let log = record::read_file(&a.log).map_err(|e| CliError::usage(e.to_string()))?;
    let meta = LogMeta::of(&log).map_err(|e| CliError::usage(format!("{path}: {e}")))?;
    let s = match (meta.controller, &meta.scenario, &meta.database) {
        (LoggedController::Toy, _, _) => replay(&log, &mut ToyController::new()),
        (LoggedController::Native, Some(scenario), Some(db)) => {
            let (mut ctl, _) = dp_controller(scenario, a.db.as_ref().unwrap_or(db))?;
            replay(&log, &mut ctl)
        }
        (LoggedController::Qemu, ..) => {
            return Err(CliError::usage(format!(
                "{path}: a log of the firmware in QEMU; replaying it (into the firmware, or \
                 into the host controller, which computes in f64 where the firmware uses f32 \
                 and so cannot agree bit for bit) is not supported"
            )));
        }
        (LoggedController::Native, ..) => {
            return Err(CliError::usage(format!("{path}: its description names no scenario")));
        }
    }
    .map_err(|e| CliError::failed(format!("{path}: {e}")))?;
    let last_s = log.records.last().map_or(0.0, |r| r.tick_us as f64 * 1e-6);
    println!(
        "replay of {path} matches: {} steps to t = {last_s:.1} s, {} frames in ({} undecodable \
         on the wire, skipped as the run did), {} command frames identical",
        s.steps, s.frames_in, s.undecodable_in, s.frames_compared
    );
    Ok(())
}
