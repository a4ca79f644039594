//! Why a sharded campaign or its merge cannot go on (apart from the sharding itself, so that the
//! run's failure type can carry it without importing the shards).

use std::path::PathBuf;

use crate::results::output::WriteError;

/// Why a sharded campaign or its merge cannot go on.
#[derive(Debug, thiserror::Error)]
pub enum ShardError {
    /// A stage needs cases that other shards have not finished yet.
    #[error(
        "{stage}: waiting for {} case(s) of other shards ({}); run this shard again once they \
         have finished",
        missing.len(),
        list(missing)
    )]
    Waiting {
        /// The stage (its directory and name).
        stage: String,
        /// The cases not found.
        missing: Vec<String>,
    },
    /// The merge found a case in none, or in more than one, of its directories.
    #[error("merge refused, {stage}: {}", incomplete(missing, duplicated))]
    Incomplete {
        /// The stage.
        stage: String,
        /// Cases in none of the directories.
        missing: Vec<String>,
        /// Cases in more than one, with the records found.
        duplicated: Vec<(String, Vec<PathBuf>)>,
    },
    /// A record that cannot be used.
    #[error("{}: {why}", path.display())]
    Record {
        /// The record.
        path: PathBuf,
        /// Why.
        why: String,
    },
    /// A record could not be written.
    #[error(transparent)]
    Write(#[from] WriteError),
}

impl ShardError {
    /// Whether the input is at fault (exit code 2): the merge's directories or a record.
    pub fn is_bad_input(&self) -> bool {
        matches!(self, ShardError::Incomplete { .. } | ShardError::Record { .. })
    }
}

fn list(names: &[String]) -> String {
    const SHOWN: usize = 8;
    let mut s = names.iter().take(SHOWN).cloned().collect::<Vec<_>>().join(", ");
    if names.len() > SHOWN {
        s.push_str(&format!(" and {} more", names.len() - SHOWN));
    }
    s
}

fn incomplete(missing: &[String], duplicated: &[(String, Vec<PathBuf>)]) -> String {
    let mut parts = Vec::new();
    if !missing.is_empty() {
        parts.push(format!("missing from every directory: {}", list(missing)));
    }
    for (name, paths) in duplicated {
        let at: Vec<String> = paths.iter().map(|p| p.display().to_string()).collect();
        parts.push(format!("{name} present more than once: {}", at.join(" and ")));
    }
    parts.join("; ")
}
