//! `hil replay`: a log's sensor frames fed to the controller again, its commands checked bit for
//! bit.

use std::path::PathBuf;

use clap::Args;

use crate::cli::args::ScenarioArgs;
use crate::cli::error::CliError;
use crate::cli::setup::dp_controller;
use crate::engine::fixture::ToyController;
use crate::engine::replay::replay;
use crate::link::record;

/// Arguments of `hil replay`.
#[derive(Debug, Args)]
pub struct ReplayArgs {
    /// The log written by `hil run --record`.
    pub log: PathBuf,
    /// The scenario the log was recorded with (the same flags as `hil run`): it fixes the
    /// controller's configuration.
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Replay into the toy controller (for logs of `hil run --toy`).
    #[arg(long)]
    pub toy: bool,
}

/// `hil replay`: the log's sensor frames into the controller again, every command compared.
pub fn cmd_replay(a: &ReplayArgs) -> Result<(), CliError> {
    let log = record::read_file(&a.log).map_err(|e| CliError::usage(e.to_string()))?;
    let s = if a.toy {
        replay(&log, &mut ToyController::new())
    } else {
        let scenario = a.scenario.resolve().map_err(|e| CliError::usage(e.to_string()))?;
        let (mut ctl, _) = dp_controller(&scenario, &a.scenario.db(&scenario))?;
        replay(&log, &mut ctl)
    }
    .map_err(|e| CliError::failed(format!("{}: {e}", a.log.display())))?;
    println!(
        "replay of {} matches: {} frames in ({} undecodable, skipped), {} steps, {} command \
         frames identical",
        a.log.display(),
        s.frames_in,
        s.undecodable_in,
        s.steps,
        s.frames_compared
    );
    Ok(())
}
