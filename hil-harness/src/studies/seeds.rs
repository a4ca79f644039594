//! A campaign over several seeds (`hil campaign --preset table4|table6|thrusters --seeds N`):
//! each seed's campaign, whole, into `OUT/seed-S/` (its runs, its `summary.csv`, its figures),
//! then, in `OUT/`:
//!
//! - `per_seed.csv`: every seed's `summary.csv` rows, one after the other (the `seed` column
//!   tells them apart);
//! - `summary.csv`: one row per case (the run name without its seed) with, for every statistic
//!   of [`STAT_COLUMNS`], its mean and sample standard deviation over the seeds and, for a
//!   maximum, its most-probable maximum ([`crate::results::spread`]: a Gumbel law fitted by
//!   moments to the per-seed maxima). A case with a diverged seed has empty statistics and
//!   counts the seeds that diverged: what the rest did is no estimate of the scenario.

use std::fmt::Write as _;
use std::path::Path;

use crate::results::output::atomic_write;
use crate::results::spread::Spread;
use crate::studies::run::RunFailure;
use crate::studies::run_rows::{RunRow, read_rows};
use crate::studies::runner::{CampaignOptions, STAT_COLUMNS, SUMMARY_HEAD};

/// The seeds of a seeded campaign: `opts.seeds` consecutive ones from `opts.seed`; `None` for
/// a campaign of one seed (`--seeds` not given).
pub fn seed_list(opts: &CampaignOptions) -> Option<Vec<u64>> {
    opts.seeds.map(|n| (0..n as u64).map(|k| opts.seed + k).collect())
}

/// The options of seed `seed`'s campaign: into `OUT/seed-S/`, one seed.
pub fn seed_options(opts: &CampaignOptions, seed: u64) -> CampaignOptions {
    CampaignOptions {
        out: opts.out.join(format!("seed-{seed}")),
        seed,
        seeds: None,
        ..opts.clone()
    }
}

/// The per-seed campaigns' runs, or the first failure among them (after all ran: a shard
/// waiting for others' results of one seed still runs its share of the next).
pub fn all_seeds<T>(
    seeds: &[u64],
    mut one: impl FnMut(u64) -> Result<T, RunFailure>,
) -> Result<Vec<T>, RunFailure> {
    let results: Vec<Result<T, RunFailure>> = seeds.iter().map(|&s| one(s)).collect();
    if results.iter().any(Result::is_err) {
        return Err(crate::studies::runner::first_failure(results.into_iter().map(Result::err)));
    }
    Ok(results.into_iter().filter_map(Result::ok).collect())
}

/// The columns of a seeded campaign's `summary.csv`.
pub fn aggregate_head() -> String {
    let mut h = String::from("run,seeds,first_seed,diverged_seeds");
    for c in &STAT_COLUMNS {
        let _ = write!(h, ",{0}_mean,{0}_std", c.name);
        if c.is_max {
            let _ = write!(h, ",{}_mpm", c.name);
        }
    }
    h
}

fn cell(v: f64) -> String {
    if v.is_finite() { format!("{v:.6}") } else { String::new() }
}

/// Writes `per_seed.csv` and the aggregated `summary.csv` into `out` from each seed's
/// `summary.csv` (`seeds`: their order; the cases those of the first seed, in its order). The
/// spread is computed from the per-seed cells as `per_seed.csv` has them, so that a mean there
/// is exactly the mean of the rows here, and the reports written from the rows agree with it.
pub fn write_seeded_summaries(out: &Path, seeds: &[u64]) -> Result<(), RunFailure> {
    // The rows of every seed's own summary.csv, under one header.
    let mut rows = String::from(SUMMARY_HEAD);
    rows.push('\n');
    for &seed in seeds {
        let path = out.join(format!("seed-{seed}")).join("summary.csv");
        let text = std::fs::read_to_string(&path)
            .map_err(|source| RunFailure::Io { path: path.clone(), source })?;
        for line in text.lines().skip(1) {
            rows.push_str(line);
            rows.push('\n');
        }
    }
    let per_seed = out.join("per_seed.csv");
    atomic_write(&per_seed, rows.as_bytes())?;
    let rows = read_rows(&per_seed)?;
    let mut csv = aggregate_head();
    csv.push('\n');
    let first = seeds.first().copied();
    for case in rows.iter().filter(|r| Some(r.seed) == first) {
        let runs: Vec<&RunRow> = rows.iter().filter(|r| r.run == case.run).collect();
        let diverged = runs.iter().filter(|r| r.diverged()).count();
        let _ = write!(csv, "{},{},{},{diverged}", case.run, runs.len(), seeds[0]);
        for c in &STAT_COLUMNS {
            // Not a statistic of this case (a path error in standby): empty, not NaN-flagged.
            let values: Vec<f64> = runs.iter().map(|r| r.value(c.name)).collect();
            let sp = Spread::of(&values);
            let _ = write!(csv, ",{},{}", cell(sp.mean), cell(sp.std));
            if c.is_max {
                let _ = write!(csv, ",{}", cell(sp.mpm));
            }
        }
        csv.push('\n');
    }
    Ok(atomic_write(&out.join("summary.csv"), csv.as_bytes())?)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_aggregate_head_has_an_mpm_for_maxima_only() {
        let h = aggregate_head();
        assert!(h.starts_with("run,seeds,first_seed,diverged_seeds,max_offset_m_mean,max_offset_m_std,max_offset_m_mpm,rms_offset_m_mean,rms_offset_m_std,max_lf"));
        assert!(!h.contains("rms_offset_m_mpm"));
        let n_max = STAT_COLUMNS.iter().filter(|c| c.is_max).count();
        assert_eq!(h.split(',').count(), 4 + 2 * STAT_COLUMNS.len() + n_max);
    }

    /// The spread is computed from the per-seed rows: every statistic must be a column of them.
    #[test]
    fn every_statistic_is_a_column_of_the_per_run_csv() {
        for c in &STAT_COLUMNS {
            assert!(SUMMARY_HEAD.split(',').any(|h| h == c.name), "{}", c.name);
        }
    }
}
