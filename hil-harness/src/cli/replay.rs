//! `hil replay`: a log's sensor frames fed to the controller again, its commands checked bit for
//! bit. The log says which controller ran, with which scenario and database
//! ([`crate::dp::log_meta`]), so no flag is needed.

use std::path::PathBuf;

use clap::Args;

use crate::cli::error::CliError;
use crate::cli::setup::{controller_config, dp_controller};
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
    /// The firmware ELF file, for a log of the firmware in QEMU, where it is not where the log
    /// says it was.
    #[arg(long, value_name = "ELF")]
    pub firmware: Option<PathBuf>,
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
        (LoggedController::Qemu, Some(scenario), Some(db)) => {
            // Into the firmware again: the host controller computes in f64 where the firmware
            // uses f32, so only the firmware can answer bit for bit.
            let Some(elf) = a.firmware.as_ref().or(meta.firmware.as_ref()) else {
                return Err(CliError::usage(format!("{path}: the log names no firmware file")));
            };
            let mut q = qemu_controller(scenario, a.db.as_ref().unwrap_or(db), elf)?;
            replay(&log, &mut q)
        }
        (LoggedController::Native | LoggedController::Qemu, ..) => {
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

/// The firmware `elf` in QEMU, loaded with the configuration `hil run --transport qemu` gives it
/// for `scenario` on `db`.
fn qemu_controller(
    scenario: &crate::dp::scenario::Scenario,
    db: &std::path::Path,
    elf: &std::path::Path,
) -> Result<crate::dp::qemu::QemuController, CliError> {
    use crate::dp::qemu::{LoadError, QemuController};
    let ccfg = controller_config(scenario, db)?;
    QemuController::start_loaded(elf, &ccfg).map_err(|e| match e {
        LoadError::Link(e) => CliError::failed(format!("{}: {e}", elf.display())),
        LoadError::Refused(why) => {
            CliError::usage(format!("the firmware refused its configuration: {why}"))
        }
    })
}
