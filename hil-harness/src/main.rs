//! The `hil` binary: the front door of the DP hardware-in-the-loop rig.

use std::process::ExitCode;

use clap::Parser;
use hil_harness::cli::{Cli, run};

/// The exit code of a program ended by SIGPIPE (128 + 13), as a shell reports `yes | head`.
const CLOSED_STDOUT_EXIT: i32 = 141;

fn main() -> ExitCode {
    // Rust ignores SIGPIPE, so printing to a closed stdout (`hil capability | head`) makes
    // `println!` panic. End as a Unix tool ends there instead, quietly with 128 + SIGPIPE;
    // every other panic keeps the default report.
    let report = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let payload = info.payload();
        let msg = payload
            .downcast_ref::<String>()
            .map(String::as_str)
            .or_else(|| payload.downcast_ref::<&str>().copied())
            .unwrap_or("");
        if msg.starts_with("failed printing to stdout") && msg.contains("Broken pipe") {
            std::process::exit(CLOSED_STDOUT_EXIT);
        }
        report(info);
    }));
    // clap prints usage errors itself and exits with code 2.
    let cli = Cli::parse();
    match run(&cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("hil: error: {e}");
            ExitCode::from(e.code)
        }
    }
}
