//! A request to end a run early: one flag per process, set by the command line's handlers of
//! SIGINT and SIGTERM (`crate::cli::signals`), read by every loop at the top of each tick. A loop
//! that sees it ends before that tick, so what it reports covers whole ticks only, and returns
//! normally: its outputs are written and its links closed as at the end of a run.
//!
//! One flag for the process rather than one per run because a signal is sent to the process:
//! every run under way in it (the parallel runs of a campaign) stops.

use std::sync::atomic::{AtomicBool, Ordering};

static REQUESTED: AtomicBool = AtomicBool::new(false);

/// The flag itself, for a signal handler to set.
pub fn flag() -> &'static AtomicBool {
    &REQUESTED
}

/// Asks every loop of this process to stop at its next tick.
pub fn request() {
    REQUESTED.store(true, Ordering::SeqCst);
}

/// Whether a stop has been asked for.
pub fn requested() -> bool {
    REQUESTED.load(Ordering::Relaxed)
}
