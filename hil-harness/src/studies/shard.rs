//! Campaigns split over many processes or machines: which shard runs which case, the record a
//! finished case leaves behind, and where the merge finds every case.
//!
//! - **Shards** are numbered from 0: `--shard M/N` with 0 ≤ M < N, or M read from
//!   `HQ_TASK_ID`, `JOB_COMPLETION_INDEX` or `SLURM_ARRAY_TASK_ID` (the first one set, in that
//!   order: a HyperQueue task may run inside a Slurm job, never the reverse) with `--shards N`.
//!   An index is taken as it is, never shifted by the array's first index
//!   (`SLURM_ARRAY_TASK_MIN`): resubmitting only the failed tasks of an array
//!   (`--array=3,5`) must give them back their own indices.
//! - **Assignment**: the cases of each stage sorted by name, the k-th to shard k mod N. Every
//!   shard computes the same assignment from the stage's list alone; each stage is balanced to
//!   one case (a stable hash of the name would leave shards idle at the stages' barriers: 12
//!   thruster-loss runs over 7 shards could fall 0 to 5 on one shard). A case's scenario, and so
//!   its randomness, comes from the campaign (its id and `--seed`), never from the shard.
//! - **Records**: a finished case leaves `runs/NAME/case.json` (its scenario, summary and
//!   series, floats exact), written to a temporary name and renamed, so a record is whole or
//!   absent. A shard skips its cases whose record holds the same scenario and was written by the
//!   same build ([`executable_id`]): a killed shard rerun resumes, and an upgraded program
//!   reruns. A stage whose list depends on an earlier stage's results (the thruster study's
//!   worst heading) waits until the other shards' records of that earlier stage exist.
//! - **Merge**: every case of the campaign read from exactly one of the given directories;
//!   the studies then write `summary.csv`, the figures and `results.md` from the records as the
//!   unsharded run writes them from its runs.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};

use serde::{Deserialize, Deserializer, Serialize, Serializer};

use crate::dp::scenario::Scenario;
use crate::results::output::atomic_write;
use crate::results::provenance::executable_id;
use crate::studies::run::{RunSummaryFile, SeriesPoint};

/// The environment variables that carry a shard's index, in the order they are read.
pub const INDEX_VARIABLES: [&str; 3] =
    ["HQ_TASK_ID", "JOB_COMPLETION_INDEX", "SLURM_ARRAY_TASK_ID"];

/// The file a finished case leaves in its run directory.
pub const RECORD_FILE: &str = "case.json";

/// The version of [`RECORD_FILE`]'s layout; records of another are not read.
const RECORD_FORMAT: u32 = 4;

/// One shard of a campaign: the `index`-th of `count`, from 0.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// Which shard, from 0.
    pub index: usize,
    /// How many.
    pub count: usize,
}

impl Shard {
    /// `M/N`, 0 ≤ M < N.
    pub fn parse(text: &str) -> Result<Shard, String> {
        let bad = |why: &str| format!("--shard {text}: {why}");
        let (m, n) = text.split_once('/').ok_or_else(|| bad("expected INDEX/COUNT, e.g. 0/8"))?;
        let count: usize =
            n.trim().parse().map_err(|_| bad(&format!("count `{n}` is not a whole number")))?;
        let index: usize =
            m.trim().parse().map_err(|_| bad(&format!("index `{m}` is not a whole number")))?;
        Shard::new(index, count).map_err(|why| bad(&why))
    }

    /// The shard `index` of `count`, or why there is none.
    pub fn new(index: usize, count: usize) -> Result<Shard, String> {
        if count == 0 {
            return Err("the shard count must be at least 1".into());
        }
        if index >= count {
            return Err(format!(
                "index {index} is not below the count {count} (shards are numbered from 0: 0..={})",
                count - 1
            ));
        }
        Ok(Shard { index, count })
    }

    /// Shard of `count` whose index is in the first of [`INDEX_VARIABLES`] that `var` finds;
    /// with the variable's name.
    pub fn from_env(
        count: usize,
        var: impl Fn(&str) -> Option<String>,
    ) -> Result<(Shard, &'static str), String> {
        if count == 0 {
            return Err("--shards 0: the shard count must be at least 1".into());
        }
        let Some((name, value)) = INDEX_VARIABLES.iter().find_map(|&n| var(n).map(|v| (n, v)))
        else {
            return Err(format!(
                "--shards {count}: no shard index: give --shard M/{count}, or run as a task of a \
                 Slurm job array, a Kubernetes indexed Job or a HyperQueue array ({} unset)",
                INDEX_VARIABLES.join(", ")
            ));
        };
        let index: usize = value.trim().parse().map_err(|_| {
            format!("{name}={value}: not a shard index (a whole number from 0 to {})", count - 1)
        })?;
        let shard = Shard::new(index, count).map_err(|_| {
            format!(
                "{name}={value}: not below --shards {count}; shard indices are 0-based, so \
                 submit the array as 0-{} (a Slurm array from 1 can pass \
                 --shard $((SLURM_ARRAY_TASK_ID - 1))/{count} instead)",
                count - 1
            )
        })?;
        Ok((shard, name))
    }

    /// The directory of the shard's records under the campaign's `--out`: `shard-M-of-N`.
    pub fn dir_name(&self) -> String {
        format!("shard-{}-of-{}", self.index, self.count)
    }

    /// Which of `names` (one stage's cases) this shard runs: the k-th in sorted order goes to
    /// shard k mod N.
    pub fn runs(&self, names: &[String]) -> Vec<bool> {
        let mut order: Vec<usize> = (0..names.len()).collect();
        order.sort_by(|&a, &b| names[a].cmp(&names[b]));
        let mut mine = vec![false; names.len()];
        for (rank, &i) in order.iter().enumerate() {
            mine[i] = rank % self.count == self.index;
        }
        mine
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// What a campaign's execution did, for the command's report and the overhead benchmark.
#[derive(Debug, Default)]
pub struct Tally {
    /// Cases run by this process.
    pub ran: AtomicU64,
    /// Cases of this process's share found finished.
    pub skipped: AtomicU64,
    /// Cases read from other shards' (or, merging, the given) directories.
    pub read: AtomicU64,
    /// Time inside the runs (ns, summed over the threads).
    pub run_ns: AtomicU64,
    /// Time spent on sharding (ns, summed over the threads): assigning, writing, checking and
    /// reading records.
    pub shard_ns: AtomicU64,
}

impl Tally {
    /// Adds the time since `t0` to `counter`.
    pub fn time(counter: &AtomicU64, t0: std::time::Instant) {
        counter.fetch_add(t0.elapsed().as_nanos() as u64, Ordering::Relaxed);
    }

    /// A counter's value.
    pub fn get(counter: &AtomicU64) -> u64 {
        counter.load(Ordering::Relaxed)
    }
}

/// How a campaign's cases are executed.
#[derive(Debug, Clone, Default)]
pub enum Execution {
    /// Every case, here, recomputed (no resume).
    #[default]
    Whole,
    /// One shard's cases, into `top` (`OUT/shard-M-of-N`); its finished cases skipped, the other
    /// shards' read from the directories beside `top`.
    Shard {
        /// Which shard.
        shard: Shard,
        /// The shard's directory.
        top: PathBuf,
        /// What it did.
        tally: Arc<Tally>,
    },
    /// Nothing run: every case read from exactly one of `dirs`; the outputs written into `top`.
    Merge {
        /// The shards' directories.
        dirs: Vec<PathBuf>,
        /// The campaign's output directory.
        top: PathBuf,
        /// What it did.
        tally: Arc<Tally>,
    },
}

impl Execution {
    /// Whether the campaign writes its tables and figures (a shard holds only part of the cases).
    pub fn writes_outputs(&self) -> bool {
        !matches!(self, Execution::Shard { .. })
    }

    /// The counters, when sharded or merging.
    pub fn tally(&self) -> Option<&Tally> {
        match self {
            Execution::Whole => None,
            Execution::Shard { tally, .. } | Execution::Merge { tally, .. } => Some(tally),
        }
    }
}

pub use crate::studies::shard_error::ShardError;

/// A float that survives JSON exactly: finite values as numbers (serde_json's `float_roundtrip`
/// parses them back to the same bits), the others as `"NaN"`, `"inf"`, `"-inf"`.
#[derive(Debug, Clone, Copy)]
struct Exact(f64);

impl Serialize for Exact {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        if self.0.is_finite() {
            s.serialize_f64(self.0)
        } else {
            s.serialize_str(&self.0.to_string())
        }
    }
}

impl<'de> Deserialize<'de> for Exact {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        #[derive(Deserialize)]
        #[serde(untagged)]
        enum Form {
            Number(f64),
            Text(String),
        }
        match Form::deserialize(d)? {
            Form::Number(x) => Ok(Exact(x)),
            Form::Text(t) => match t.as_str() {
                "NaN" | "inf" | "-inf" => Ok(Exact(t.parse().unwrap_or(f64::NAN))),
                _ => Err(serde::de::Error::custom(format!("`{t}` is not a number"))),
            },
        }
    }
}

/// [`RECORD_FILE`].
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Record {
    format: u32,
    /// [`executable_id`] of the program that wrote it.
    build: String,
    run: String,
    scenario: Scenario,
    summary: RunSummaryFile,
    /// [`SeriesPoint`]s.
    series: Vec<SeriesRow>,
}

/// One [`SeriesPoint`] in a record: t, offset, heading error, path error, north, east; the
/// alarm word; the post-failure utilisation of the vessel's groups (the NaN tail left out).
#[derive(Serialize, Deserialize)]
struct SeriesRow(
    [Exact; 6],
    u32,
    #[serde(default, skip_serializing_if = "Vec::is_empty")] Vec<Exact>,
);

impl SeriesRow {
    fn of(p: &SeriesPoint) -> SeriesRow {
        let groups =
            p.post_failure_utilisation.iter().rposition(|u| !u.is_nan()).map_or(0, |k| k + 1);
        SeriesRow(
            [p.t_s, p.offset_m, p.heading_error_deg, p.path_error_m, p.north_m, p.east_m]
                .map(Exact),
            p.alarms,
            p.post_failure_utilisation[..groups].iter().map(|&u| Exact(u)).collect(),
        )
    }

    fn point(&self) -> SeriesPoint {
        let SeriesRow([t, o, h, p, n, e], alarms, pfu) = self;
        SeriesPoint {
            t_s: t.0,
            offset_m: o.0,
            heading_error_deg: h.0,
            path_error_m: p.0,
            north_m: n.0,
            east_m: e.0,
            alarms: *alarms,
            post_failure_utilisation: std::array::from_fn(|k| pfu.get(k).map_or(f64::NAN, |u| u.0)),
        }
    }
}

/// What a finished case produced, as a campaign's tables and figures read it.
#[derive(Debug, Clone)]
pub struct CaseResult {
    /// The run's summary (also its `summary.json`).
    pub summary: RunSummaryFile,
    /// Its decimated history.
    pub series: Vec<SeriesPoint>,
}

fn record_text(name: &str, scenario: &Scenario, r: &CaseResult) -> Result<String, String> {
    let series = r.series.iter().map(SeriesRow::of).collect();
    let rec = Record {
        format: RECORD_FORMAT,
        build: executable_id().to_string(),
        run: name.to_string(),
        scenario: scenario.clone(),
        summary: r.summary.clone(),
        series,
    };
    serde_json::to_string(&rec).map_err(|e| e.to_string())
}

fn parse_record(text: &str) -> Result<(String, Scenario, CaseResult), String> {
    let rec: Record = serde_json::from_str(text).map_err(|e| e.to_string())?;
    if rec.format != RECORD_FORMAT {
        return Err(format!("record format {}, this build reads {RECORD_FORMAT}", rec.format));
    }
    if rec.build != executable_id() {
        return Err(format!(
            "written by another build of hil ({}, this one is {}): run it again with this one",
            rec.build,
            executable_id()
        ));
    }
    let series = rec.series.iter().map(SeriesRow::point).collect();
    Ok((rec.run, rec.scenario, CaseResult { summary: rec.summary, series }))
}

/// Writes the record of case `name` (`scenario`, result `r`) as `path`, whole or not at all,
/// after checking that it reads back to the same values (a value JSON cannot hold, such as a
/// non-finite one in the summary, would otherwise change the merged tables).
pub fn write_record(
    path: &Path,
    name: &str,
    scenario: &Scenario,
    r: &CaseResult,
) -> Result<(), ShardError> {
    let bad = |why: String| ShardError::Record { path: path.to_path_buf(), why };
    let text = record_text(name, scenario, r).map_err(bad)?;
    let (_, back_scenario, back) = parse_record(&text).map_err(bad)?;
    // The summary by its Debug text (every field, floats in their shortest exact form: equal
    // text, equal values, NaN equal to NaN); the series, thousands of points a 3 h run, by its
    // values directly, which costs a fraction of formatting them.
    let same_series = back.series.len() == r.series.len()
        && back.series.iter().zip(&r.series).all(|(a, b)| same_point(a, b));
    if !same_series
        || format!("{:?}", back.summary) != format!("{:?}", r.summary)
        || back_scenario != *scenario
    {
        return Err(bad("its result does not survive being written as JSON (a non-finite value \
                        in the summary?); it cannot be sharded"
            .into()));
    }
    atomic_write(path, text.as_bytes())?;
    Ok(())
}

/// Whether two series points hold the same values, bit for bit, a NaN equal to any NaN (a
/// record keeps NaN as NaN, not its payload). Destructured whole, so a field added to
/// [`SeriesPoint`] cannot be left out of the check.
fn same_point(a: &SeriesPoint, b: &SeriesPoint) -> bool {
    let same = |x: f64, y: f64| x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan());
    let values = |p: &SeriesPoint| {
        let SeriesPoint {
            t_s,
            offset_m,
            heading_error_deg,
            path_error_m,
            north_m,
            east_m,
            alarms,
            post_failure_utilisation,
        } = *p;
        (
            [t_s, offset_m, heading_error_deg, path_error_m, north_m, east_m],
            alarms,
            post_failure_utilisation,
        )
    };
    let ((va, aa, ua), (vb, ab, ub)) = (values(a), values(b));
    aa == ab
        && va.iter().zip(vb).all(|(&x, y)| same(x, y))
        && ua.iter().zip(ub).all(|(&x, y)| same(x, y))
}

/// The record at `path` if there is one: `Ok(None)` when absent, an error naming it when it is
/// unreadable or holds another case or scenario than `name` and `scenario`.
pub fn read_record(
    path: &Path,
    name: &str,
    scenario: &Scenario,
) -> Result<Option<CaseResult>, ShardError> {
    let bad = |why: String| ShardError::Record { path: path.to_path_buf(), why };
    let text = match std::fs::read_to_string(path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(bad(e.to_string())),
    };
    let (run, s, r) = parse_record(&text).map_err(bad)?;
    if run != name {
        return Err(bad(format!("the record of `{run}`, not of `{name}`")));
    }
    if s != *scenario {
        return Err(bad(format!(
            "case `{name}` was run with another scenario than this campaign's (another --seed, \
             --duration, --actuation or version of the presets?)"
        )));
    }
    Ok(Some(r))
}

/// The record of case `name` under the campaign directory `dir` (`DIR/runs/NAME/case.json`).
pub fn record_path(dir: &Path, name: &str) -> PathBuf {
    dir.join("runs").join(name).join(RECORD_FILE)
}

/// The directories of the other shards of `shard` beside its directory `top`.
pub fn sibling_dirs(top: &Path, shard: Shard) -> Vec<PathBuf> {
    let root = top.parent().unwrap_or(Path::new("."));
    (0..shard.count)
        .filter(|&k| k != shard.index)
        .map(|k| root.join(Shard { index: k, count: shard.count }.dir_name()))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shard_text_is_index_slash_count_from_zero() {
        assert_eq!(Shard::parse("0/3"), Ok(Shard { index: 0, count: 3 }));
        assert_eq!(Shard::parse("2/3"), Ok(Shard { index: 2, count: 3 }));
        for (text, says) in [
            ("3/3", "index 3 is not below the count 3"),
            ("4/3", "index 4 is not below the count 3"),
            ("0/0", "at least 1"),
            ("a/3", "index `a`"),
            ("1/x", "count `x`"),
            ("13", "expected INDEX/COUNT"),
        ] {
            let e = Shard::parse(text).unwrap_err();
            assert!(e.contains(text) && e.contains(says), "{text}: {e}");
        }
    }

    #[test]
    fn environment_index_names_its_source() {
        let env = |pairs: &'static [(&'static str, &'static str)]| {
            move |n: &str| pairs.iter().find(|p| p.0 == n).map(|p| p.1.to_string())
        };
        let (s, from) = Shard::from_env(4, env(&[("SLURM_ARRAY_TASK_ID", "3")])).unwrap();
        assert_eq!((s, from), (Shard { index: 3, count: 4 }, "SLURM_ARRAY_TASK_ID"));
        // HyperQueue runs inside Slurm allocations: its index wins.
        let both = env(&[("SLURM_ARRAY_TASK_ID", "3"), ("HQ_TASK_ID", "1")]);
        assert_eq!(Shard::from_env(4, both).unwrap(), (Shard { index: 1, count: 4 }, "HQ_TASK_ID"));
        let e = Shard::from_env(4, env(&[("JOB_COMPLETION_INDEX", "4")])).unwrap_err();
        assert!(e.contains("JOB_COMPLETION_INDEX=4") && e.contains("0-based"), "{e}");
        let e = Shard::from_env(4, env(&[("HQ_TASK_ID", "two")])).unwrap_err();
        assert!(e.contains("HQ_TASK_ID=two"), "{e}");
        let e = Shard::from_env(4, env(&[])).unwrap_err();
        assert!(e.contains("no shard index"), "{e}");
    }

    #[test]
    fn every_case_has_exactly_one_shard_and_stages_balance() {
        let names: Vec<String> = (0..12).rev().map(|k| format!("loss-pid-t{k}")).collect();
        for count in [1, 3, 7, 20] {
            let per: Vec<Vec<bool>> =
                (0..count).map(|index| Shard { index, count }.runs(&names)).collect();
            for i in 0..names.len() {
                assert_eq!(per.iter().filter(|m| m[i]).count(), 1, "{count} shards, case {i}");
            }
            let loads: Vec<usize> = per.iter().map(|m| m.iter().filter(|&&b| b).count()).collect();
            let (lo, hi) = (loads.iter().min().unwrap(), loads.iter().max().unwrap());
            assert!(hi - lo <= 1, "{count} shards: {loads:?}");
        }
        // The assignment follows the names, not their order in the list.
        let mut shuffled = names.clone();
        shuffled.swap(0, 7);
        let s = Shard { index: 1, count: 3 };
        let by_name = |n: &[String], m: Vec<bool>| -> Vec<String> {
            let mut v: Vec<String> = n.iter().zip(m).filter(|p| p.1).map(|p| p.0.clone()).collect();
            v.sort();
            v
        };
        assert_eq!(by_name(&names, s.runs(&names)), by_name(&shuffled, s.runs(&shuffled)));
    }

    #[test]
    fn series_points_compare_bit_for_bit_with_nan_equal_to_nan() {
        let p = SeriesPoint {
            t_s: 1.0,
            offset_m: 0.1 + 0.2,
            heading_error_deg: -0.0,
            path_error_m: f64::NAN,
            north_m: 3.0,
            east_m: 4.0,
            alarms: 5,
            post_failure_utilisation: [f64::NAN; protocol::MAX_GROUPS],
        };
        let copy = p;
        assert!(same_point(&p, &copy));
        assert!(same_point(&p, &SeriesPoint { path_error_m: -f64::NAN, ..p }));
        assert!(!same_point(&p, &SeriesPoint { offset_m: 0.3, ..p }), "one ulp apart");
        assert!(!same_point(&p, &SeriesPoint { heading_error_deg: 0.0, ..p }), "signed zero");
        assert!(!same_point(&p, &SeriesPoint { alarms: 4, ..p }));
        let mut u = p;
        u.post_failure_utilisation[2] = 0.5;
        assert!(!same_point(&p, &u));
    }

    #[test]
    fn exact_floats_survive_json() {
        for x in [0.1 + 0.2, -0.0, 1e-310, f64::MAX, f64::NAN, f64::INFINITY, -f64::INFINITY] {
            let text = serde_json::to_string(&Exact(x)).unwrap();
            let back: Exact = serde_json::from_str(&text).unwrap();
            assert_eq!(back.0.to_bits(), x.to_bits(), "{x} as {text}");
        }
        assert!(serde_json::from_str::<Exact>("\"many\"").is_err());
    }
}
