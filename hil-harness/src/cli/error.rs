//! The error of a command: what went wrong, and the exit code that says whose fault it is.

use std::fmt;

use crate::engine::session::SessionError;

/// A failure with its exit code.
#[derive(Debug)]
pub struct CliError {
    /// 1: the run or check failed; 2: bad input; 3: the verdict failed (`--fail-on-loss`);
    /// 130, 143: stopped by SIGINT, SIGTERM.
    pub code: u8,
    /// What went wrong.
    pub message: String,
}

impl CliError {
    /// Bad input: the command line, a configuration or data file (exit code 2).
    pub fn usage(message: impl Into<String>) -> Self {
        Self { code: 2, message: message.into() }
    }
    /// The run or the check failed (exit code 1).
    pub fn failed(message: impl Into<String>) -> Self {
        Self { code: 1, message: message.into() }
    }
    /// The run was stopped ([`crate::cli::signals`]); `what` says what was kept. The exit code
    /// is that of the signal this process received (130, 143); a run stopped by the other side
    /// of a two-process run (its signal, not this process's) is a failed run (1).
    pub fn stopped(what: impl fmt::Display) -> Self {
        match crate::cli::signals::received() {
            Some((name, code)) => Self { code, message: format!("stopped by {name}: {what}") },
            None => Self::failed(format!("the run was stopped by its other side: {what}")),
        }
    }
}

impl fmt::Display for CliError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for CliError {}

impl From<crate::studies::run::RunFailure> for CliError {
    fn from(e: crate::studies::run::RunFailure) -> Self {
        if e.is_stopped() {
            CliError::stopped(e)
        } else if e.is_bad_input() {
            CliError::usage(e.to_string())
        } else {
            CliError::failed(e.to_string())
        }
    }
}

/// Exit codes of a failed session: a mismatch of the two sides is bad input (2), a stop before
/// the run began 130 or 143 ([`crate::cli::signals`]), the rest (no peer, lost peer, link
/// failure) a failed run (1).
pub fn session_error(e: SessionError) -> CliError {
    match e {
        e @ SessionError::Stopped { .. } => CliError::stopped(e),
        e if e.is_refusal() => CliError { code: 2, message: e.to_string() },
        e => CliError { code: 1, message: e.to_string() },
    }
}
