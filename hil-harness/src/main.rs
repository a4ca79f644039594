//! The `hil` binary: the front door of the DP hardware-in-the-loop rig.

use std::process::ExitCode;

use clap::Parser;
use hil_harness::cli::{Cli, run};

fn main() -> ExitCode {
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
