//! The options of a campaign that shards (`hil campaign`, `hil capability --level3`): one shard
//! of it, or the merge of the shards' records (docs/CLUSTER.md).

use std::path::PathBuf;
use std::sync::Arc;

use clap::Args;

use crate::cli::error::CliError;
use crate::studies::shard::{Execution, Shard, Tally};

/// Exit code of a shard that has run its share of every stage it can but waits for other
/// shards' results before a later stage (sysexits' EX_TEMPFAIL): run it again later.
pub const EXIT_WAITING: u8 = 75;

/// `--shard`, `--shards`, `--merge`.
#[derive(Debug, Args, Clone, Default)]
pub struct ShardArgs {
    /// Run only shard M of N (from 0), skipping its cases already finished (docs/CLUSTER.md).
    #[arg(long, value_name = "M/N", conflicts_with_all = ["shards", "merge"])]
    pub shard: Option<String>,
    /// Run one shard of N, its index M from HQ_TASK_ID, JOB_COMPLETION_INDEX or
    /// SLURM_ARRAY_TASK_ID (0-based).
    #[arg(long, value_name = "N", conflicts_with = "merge")]
    pub shards: Option<usize>,
    /// Run nothing: read every case from exactly one of these shard directories and write the
    /// tables and figures of the whole campaign into --out (give the shards' other options).
    #[arg(long, value_name = "DIR", num_args = 1..)]
    pub merge: Vec<PathBuf>,
}

/// A shard and the option or variable its index came from.
pub type PickedShard = (Shard, &'static str);

impl ShardArgs {
    /// The shard asked for, if any, with where its index came from.
    pub fn picked(&self) -> Result<Option<PickedShard>, CliError> {
        Ok(match (&self.shard, self.shards) {
            (Some(text), _) => Some((Shard::parse(text).map_err(CliError::usage)?, "--shard")),
            (None, Some(n)) => {
                Some(Shard::from_env(n, |k| std::env::var(k).ok()).map_err(CliError::usage)?)
            }
            (None, None) => None,
        })
    }

    /// The merge's directories, checked to be directories; `None` without `--merge`.
    pub fn merge_dirs(&self) -> Result<Option<Vec<PathBuf>>, CliError> {
        if self.merge.is_empty() {
            return Ok(None);
        }
        if let Some(d) = self.merge.iter().find(|d| !d.is_dir()) {
            return Err(CliError::usage(format!("--merge {}: not a directory", d.display())));
        }
        Ok(Some(self.merge.clone()))
    }

    /// The execution of a campaign whose shards each run a share of every stage's cases, into
    /// `out/shard-M-of-N`; the merge writes into `out`.
    pub fn execution(
        &self,
        out: &std::path::Path,
    ) -> Result<(Execution, Option<PickedShard>), CliError> {
        let picked = self.picked()?;
        let tally = Arc::new(Tally::default());
        let exec = match (picked, self.merge_dirs()?) {
            (Some((shard, _)), _) => {
                Execution::Shard { shard, top: out.join(shard.dir_name()), tally }
            }
            (None, Some(dirs)) => Execution::Merge { dirs, top: out.to_path_buf(), tally },
            (None, None) => Execution::Whole,
        };
        Ok((exec, picked))
    }
}

/// The one-line account of a sharded or merged execution: who, what it ran, skipped and read,
/// and the time in runs against the time in sharding.
pub fn tally_line(who: &str, t: &Tally, wall_s: f64) -> String {
    let s = |ns: u64| ns as f64 * 1e-9;
    format!(
        "{who}: {} cases run, {} already finished, {} read from other directories; \
         {:.3} s in runs, {:.3} s in sharding (assignment, records); {wall_s:.1} s wall",
        Tally::get(&t.ran),
        Tally::get(&t.skipped),
        Tally::get(&t.read),
        s(Tally::get(&t.run_ns)),
        s(Tally::get(&t.shard_ns)),
    )
}

/// Who a tally is of: the shard and its index's source, or the merge.
pub fn tally_who(picked: Option<PickedShard>, merged: usize) -> String {
    match picked {
        Some((shard, from)) => format!("shard {shard} (index from {from})"),
        None => format!("merge of {merged} directories"),
    }
}
