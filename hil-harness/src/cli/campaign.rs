//! `hil campaign`: the paper's sweeps, the thruster study and the validation campaign, whole,
//! one shard of them, or the merge of the shards.

use std::path::PathBuf;
use std::time::Instant;

use clap::Args;

use crate::cli::args::parse_seed;
use crate::cli::error::CliError;
use crate::cli::sharding::{EXIT_WAITING, ShardArgs, tally_line, tally_who};
use crate::dp::scenario::Actuation;
use crate::studies::run::RunFailure;
use crate::studies::runner::{CampaignOptions, CampaignPreset};
use crate::studies::shard::{Execution, ShardError};

/// Arguments of `hil campaign`.
#[derive(Debug, Args)]
pub struct CampaignArgs {
    /// Which of the paper's sweeps.
    #[arg(long, value_enum)]
    pub preset: CampaignPreset,
    /// Parallel runs [default: the number of cores].
    #[arg(long, allow_negative_numbers = true)]
    pub jobs: Option<usize>,
    /// Output directory. A shard writes into DIR/shard-M-of-N/ and reads the other shards'
    /// results beside it; the merge writes the campaign's tables and figures here.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Actuation of every run of table4 and table6 [default: paper]; `thrusters` and
    /// `validation` set their own.
    #[arg(long, value_enum, default_value_t = Actuation::Paper)]
    pub actuation: Actuation,
    /// Shorten every run to this simulated time (s), for a quick look.
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    pub duration: Option<f64>,
    /// Seed of every run; with `--seeds N`, the first of N consecutive seeds.
    #[arg(long, default_value_t = 1, allow_negative_numbers = true, value_parser = parse_seed)]
    pub seed: u64,
    /// Seeds per case: wcf [default: 5]; table4, table6, thrusters and sensitivity run each
    /// seed's campaign into OUT/seed-S/ and write the mean, standard deviation and
    /// most-probable maximum over the seeds into OUT/summary.csv [default: one seed, no spread].
    #[arg(long, value_name = "N", allow_negative_numbers = true)]
    pub seeds: Option<usize>,
    /// Capability headings (deg, where the environment comes from), comma-separated (wcf only)
    /// [default: every 30°].
    #[arg(long, value_name = "DEG,...", value_delimiter = ',', allow_negative_numbers = true)]
    pub headings: Option<Vec<f64>>,
    /// The hydrodynamic database [default: data/tu-barge/tu_barge.db.json].
    #[arg(long, value_name = "DB")]
    pub db: Option<PathBuf>,
    /// Run nothing: rewrite OUT/results.md from the CSVs a campaign already wrote into OUT
    /// (validation and sensitivity; give the options it ran with, e.g. `--seeds`).
    #[arg(long)]
    pub report_only: bool,
    /// Sharding.
    #[command(flatten)]
    pub sharding: ShardArgs,
}

/// `hil campaign`: runs the preset's campaign (or a shard of it, or merges the shards) and says
/// where its table and figures are.
pub fn cmd_campaign(a: &CampaignArgs) -> Result<(), CliError> {
    if let Some(d) = a.duration
        && !(d.is_finite() && d > 0.0)
    {
        return Err(CliError::usage(format!("--duration {d}: must be > 0 s")));
    }
    if a.preset != CampaignPreset::Wcf && a.headings.is_some() {
        return Err(CliError::usage(
            "--headings is read only by `--preset wcf`; the other presets run their own headings"
                .to_string(),
        ));
    }
    if a.seeds == Some(0) {
        return Err(CliError::usage("--seeds 0: a case needs at least one seed".to_string()));
    }
    if let Some(h) = &a.headings
        && let Some(bad) = h.iter().find(|x| !(x.is_finite() && (0.0..360.0).contains(*x)))
    {
        return Err(CliError::usage(format!("--headings: {bad} is not a heading in [0, 360)°")));
    }
    if a.preset == CampaignPreset::Timing {
        let s = &a.sharding;
        if s.shard.is_some() || s.shards.is_some() || !s.merge.is_empty() {
            return Err(CliError::usage(
                "--preset timing does not shard: its real-time runs measure the machine they run \
                 on, one after another",
            ));
        }
    }
    let (execution, picked) = a.sharding.execution(&a.out)?;
    let out = match &execution {
        Execution::Shard { top, .. } => top.clone(),
        _ => a.out.clone(),
    };
    let opts = CampaignOptions {
        preset: a.preset,
        jobs: a.jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get())),
        out,
        db: a.db.clone().unwrap_or_else(crate::dp::default_db),
        actuation: a.actuation,
        duration_s: a.duration,
        seed: a.seed,
        seeds: a.seeds,
        headings_deg: a.headings.clone(),
        base: None,
        execution,
    };
    if a.report_only {
        match a.preset {
            _ if opts.execution.tally().is_some() => {
                return Err(CliError::usage("--report-only runs nothing: not sharded".to_string()));
            }
            CampaignPreset::Validation => crate::studies::validation::write_results_md(&opts)?,
            CampaignPreset::Sensitivity => {
                let grid = crate::studies::sensitivity::Grid::full();
                crate::studies::sensitivity::write_results_md(&opts, &grid)?;
            }
            _ => {
                return Err(CliError::usage(
                    "--report-only rewrites the results.md of `--preset validation` or \
                     `--preset sensitivity`"
                        .to_string(),
                ));
            }
        }
        println!("rewrote {} from the CSVs beside it", a.out.join("results.md").display());
        return Ok(());
    }
    let t0 = Instant::now();
    let result = crate::studies::campaign::run_campaign(&opts);
    let wall_s = t0.elapsed().as_secs_f64();
    if let Some(t) = opts.execution.tally() {
        println!("{}", tally_line(&tally_who(picked, a.sharding.merge.len()), t, wall_s));
    }
    let runs = match result {
        Ok(runs) => runs,
        Err(RunFailure::Shard(e @ ShardError::Waiting { .. })) => {
            return Err(CliError { code: EXIT_WAITING, message: e.to_string() });
        }
        Err(e) if e.is_stopped() => {
            let kept = match &opts.execution {
                Execution::Shard { top, .. } => format!(
                    "{e}; the finished cases' records are in {}/runs: the same command resumes \
                     from them",
                    top.display()
                ),
                _ => format!(
                    "{e}; the finished runs are in {}/runs, but a campaign without --shard \
                     starts again from the beginning (run it as --shard 0/1 to resume)",
                    opts.out.display()
                ),
            };
            return Err(CliError::stopped(kept));
        }
        Err(e) => return Err(e.into()),
    };
    if let Execution::Shard { top, .. } = &opts.execution {
        println!("this shard's share is done: its records in {}", top.display());
        return Ok(());
    }
    let table = match a.preset {
        CampaignPreset::Validation | CampaignPreset::Wcf => a.out.join("results.md"),
        CampaignPreset::Timing => a.out.join("timing.csv"),
        _ => a.out.join("summary.csv"),
    };
    println!(
        "{} runs in {wall_s:.1} s; {} and figures in {}",
        runs.len(),
        table.display(),
        a.out.display()
    );
    Ok(())
}
