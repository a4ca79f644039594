//! SIGINT and SIGTERM for the commands that run a simulation (`hil run`, `hil plant`, `hil
//! controller`, `hil campaign`): the first asks every loop to stop at its next tick
//! ([`crate::engine::stop`]), so the command writes what ran and releases its links; a second
//! one ends the process at once. The command then exits with 128 + the signal's number, as a
//! shell reports a process killed by it: 130 for SIGINT (Ctrl-C), 143 for SIGTERM.

use std::sync::atomic::{AtomicUsize, Ordering};

use signal_hook::consts::{SIGINT, SIGTERM};
use signal_hook::flag;

use crate::cli::error::CliError;
use crate::engine::stop;

/// The signal that asked for the stop (0: none).
static SIGNAL: AtomicUsize = AtomicUsize::new(0);

/// Installs the handlers: a first signal stops the run, a second ends the process.
pub fn install() -> Result<(), CliError> {
    for sig in [SIGINT, SIGTERM] {
        let failed = |e: std::io::Error| CliError::failed(format!("signal handler: {e}"));
        // In this order: the shutdown sees the flag the first signal set only on the second.
        flag::register_conditional_shutdown(sig, 128 + sig, stop::flag()).map_err(failed)?;
        flag::register_usize(sig, &SIGNAL, sig as usize).map_err(failed)?;
        flag::register(sig, stop::flag()).map_err(failed)?;
    }
    Ok(())
}

/// Whether the command was asked to stop.
pub fn stop_requested() -> bool {
    stop::requested()
}

/// The error a stopped command ends with: `what` says what was kept. The exit code is 128 +
/// the number of the signal this process received; a run stopped by the other side of a
/// two-process run (its signal, not this process's) is a failed run, exit code 1.
pub fn stopped(what: impl std::fmt::Display) -> CliError {
    let (name, sig) = match SIGNAL.load(Ordering::SeqCst) {
        s if s == SIGTERM as usize => ("SIGTERM", SIGTERM),
        s if s == SIGINT as usize => ("SIGINT", SIGINT),
        _ => {
            let message = format!("the run was stopped by its other side: {what}");
            return CliError { code: 1, message };
        }
    };
    let code = u8::try_from(128 + sig).unwrap_or(u8::MAX);
    CliError { code, message: format!("stopped by {name}: {what}") }
}
