//! SIGINT and SIGTERM for the commands that run a simulation (`hil run`, `hil plant`, `hil
//! controller`, `hil campaign`): the first asks every loop to stop at its next tick
//! ([`crate::engine::stop`]), so the command writes what ran and releases its links; a second
//! one ends the process at once. The command then exits with 128 + the signal's number, as a
//! shell reports a process killed by it: 130 for SIGINT (Ctrl-C), 143 for SIGTERM.

use std::sync::atomic::{AtomicUsize, Ordering};

use signal_hook::consts::{SIGINT, SIGTERM};
use signal_hook::flag;

use crate::engine::stop;

/// The signal that asked for the stop (0: none).
static SIGNAL: AtomicUsize = AtomicUsize::new(0);

/// Installs the handlers: a first signal stops the run, a second ends the process.
pub fn install() -> std::io::Result<()> {
    for sig in [SIGINT, SIGTERM] {
        // In this order: the shutdown sees the flag the first signal set only on the second.
        flag::register_conditional_shutdown(sig, 128 + sig, stop::flag())?;
        flag::register_usize(sig, &SIGNAL, sig as usize)?;
        flag::register(sig, stop::flag())?;
    }
    Ok(())
}

/// Whether the command was asked to stop.
pub fn stop_requested() -> bool {
    stop::requested()
}

/// The signal this process received, by name, and the exit code it gives (128 + its number);
/// `None` when none came.
pub fn received() -> Option<(&'static str, u8)> {
    let sig = SIGNAL.load(Ordering::SeqCst);
    let name = match sig {
        s if s == SIGTERM as usize => "SIGTERM",
        s if s == SIGINT as usize => "SIGINT",
        _ => return None,
    };
    Some((name, u8::try_from(128 + sig).unwrap_or(u8::MAX)))
}
