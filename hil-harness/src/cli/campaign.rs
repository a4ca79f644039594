//! `hil campaign`: the paper's sweeps, the thruster study and the validation campaign.

use std::path::PathBuf;

use clap::Args;

use crate::cli::args::parse_seed;
use crate::cli::error::CliError;
use crate::dp::scenario::Actuation;
use crate::studies::runner::CampaignPreset;

/// Arguments of `hil campaign`.
#[derive(Debug, Args)]
pub struct CampaignArgs {
    /// Which of the paper's sweeps.
    #[arg(long, value_enum)]
    pub preset: CampaignPreset,
    /// Parallel runs [default: the number of cores].
    #[arg(long, allow_negative_numbers = true)]
    pub jobs: Option<usize>,
    /// Output directory.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Actuation of every run of table4 and table6 [default: paper]; `thrusters` and
    /// `validation` set their own.
    #[arg(long, value_enum, default_value_t = Actuation::Paper)]
    pub actuation: Actuation,
    /// Shorten every run to this simulated time (s), for a quick look.
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    pub duration: Option<f64>,
    /// Seed of every run.
    #[arg(long, default_value_t = 1, allow_negative_numbers = true, value_parser = parse_seed)]
    pub seed: u64,
    /// The hydrodynamic database [default: data/tu-barge/tu_barge.db.json].
    #[arg(long, value_name = "DB")]
    pub db: Option<PathBuf>,
}

/// `hil campaign`: runs the preset's campaign and says where its table and figures are.
pub fn cmd_campaign(a: &CampaignArgs) -> Result<(), CliError> {
    let opts = crate::studies::runner::CampaignOptions {
        preset: a.preset,
        jobs: a.jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get())),
        out: a.out.clone(),
        db: a.db.clone().unwrap_or_else(crate::dp::default_db),
        actuation: a.actuation,
        duration_s: a.duration,
        seed: a.seed,
        base: None,
    };
    if let Some(d) = a.duration
        && !(d.is_finite() && d > 0.0)
    {
        return Err(CliError::usage(format!("--duration {d}: must be > 0 s")));
    }
    let t0 = std::time::Instant::now();
    let runs = crate::studies::campaign::run_campaign(&opts)?;
    let table = match a.preset {
        crate::studies::runner::CampaignPreset::Validation => a.out.join("results.md"),
        _ => a.out.join("summary.csv"),
    };
    println!(
        "{} runs in {:.1} s; {} and figures in {}",
        runs.len(),
        t0.elapsed().as_secs_f64(),
        table.display(),
        a.out.display()
    );
    Ok(())
}
