//! `hil firmware perf`: the firmware's flash, static RAM and instructions per step in QEMU.

use std::path::PathBuf;

use clap::Args;

use crate::cli::error::CliError;

/// Arguments of `hil firmware`.
#[derive(Debug, Args)]
pub struct FirmwareArgs {
    /// What to measure (`perf`: the table of docs/PERFORMANCE.md).
    #[arg(value_parser = ["perf"])]
    pub what: String,
    /// The firmware's directory (built with `cargo build --release` there).
    #[arg(long, default_value = "firmware")]
    pub dir: PathBuf,
    /// A second firmware directory (another checkout, built the same way) measured by the same
    /// command: prints both and their ratio after the table.
    #[arg(long)]
    pub baseline: Option<PathBuf>,
}

/// `hil firmware perf [--baseline DIR]`: the table of docs/PERFORMANCE.md, and with a baseline
/// both builds measured by the same command and their ratio.
pub fn cmd_firmware(a: &FirmwareArgs) -> Result<(), CliError> {
    let p = crate::studies::firmware_perf::measure(&a.dir).map_err(CliError::usage)?;
    print!("{}", p.table());
    if let Some(b) = &a.baseline {
        let base = crate::studies::firmware_perf::measure(b).map_err(CliError::usage)?;
        println!("\nagainst the baseline in {}:\n", b.display());
        print!("{}", p.comparison(&base));
    }
    Ok(())
}
