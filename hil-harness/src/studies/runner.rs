//! What every campaign shares: its options, its runs executed in parallel (all of them, one
//! shard's, or none when merging shards: [`crate::studies::shard`]), `summary.csv`, the headings
//! grid and the bar figure over it.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::atomic::Ordering;
use std::time::Instant;

use rayon::prelude::*;

use crate::dp::scenario::{Actuation, Law, Scenario};
use crate::engine::clock::Clock;
use crate::results::metrics::StatsSummary;
use crate::results::output::atomic_write;
use crate::results::plots::{PlotError, bars};
use crate::studies::record_stats;
use crate::studies::run::{ControllerKind, LinkKind, RunFailure, RunOptions, run};
use crate::studies::run_id::RunId;
use crate::studies::shard::{self, CaseResult, Execution, ShardError, Tally};

/// The campaigns.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum CampaignPreset {
    /// Standby, paper Table 4.
    Table4,
    /// Entry, paper Table 6.
    Table6,
    /// Beyond the paper: thrusters, a tuned OBRC, thruster losses, delay margins.
    Thrusters,
    /// Everything docs/VALIDATION.md reports: table4, table6, thrusters and `results.md`.
    Validation,
    /// Worst-case failure: each redundancy group lost inside and outside its post-failure
    /// static envelope, both laws, several seeds.
    Wcf,
    /// HIL timing: latency and jitter in real time over every transport × controller phase ×
    /// injected delay, beside each law's delay margin.
    Timing,
    /// The hull and slot-damping assumptions: Table 4's OBRC standby at β 45/90/135° with slot
    /// heave damping ζ = 0.05, 0.10 and a loading with a 10 s roll period, beside the baseline.
    Sensitivity,
}

/// The wave headings of every campaign (deg).
pub const HEADINGS_DEG: [f64; 5] = [0.0, 45.0, 90.0, 135.0, 180.0];

/// What a campaign needs.
#[derive(Debug, Clone)]
pub struct CampaignOptions {
    /// Which campaign (read only by `campaign::run_campaign`, which picks the study).
    pub preset: CampaignPreset,
    /// Parallel jobs.
    pub jobs: usize,
    /// Output directory.
    pub out: PathBuf,
    /// Database file.
    pub db: PathBuf,
    /// Actuation of every run of Tables 4 and 6.
    pub actuation: Actuation,
    /// Override of every run's duration (s), for quick looks.
    pub duration_s: Option<f64>,
    /// Seed of every run; the first of `seeds` where a study runs several.
    pub seed: u64,
    /// Seeds per case: `wcf`'s (`None`: its default), or a seeded `table4`, `table6` or
    /// `thrusters` ([`crate::studies::seeds`]; `None`: one seed).
    pub seeds: Option<usize>,
    /// Headings of a study that takes them (`wcf`, capability headings in degrees); `None`:
    /// the study's default grid.
    pub headings_deg: Option<Vec<f64>>,
    /// Extra `controller` stiffness weight etc. are set through a base scenario.
    pub base: Option<Scenario>,
    /// Every run here, one shard of them, or the merge of the shards' records.
    pub execution: Execution,
}

/// `s` as a run of the campaign: with `law`, `actuation`, wave heading `heading_deg`, peak
/// period `tp_s` (`None`: the scenario's), and the campaign's duration override and seed.
pub fn campaign_scenario(
    opts: &CampaignOptions,
    mut s: Scenario,
    law: Law,
    actuation: Actuation,
    heading_deg: f64,
    tp_s: Option<f64>,
) -> Scenario {
    s.controller = law;
    s.actuation = actuation;
    s.environment.heading_deg = heading_deg;
    if let Some(tp) = tp_s {
        s.environment.tp_s = tp;
    }
    if let Some(d) = opts.duration_s {
        s.duration_s = d;
    }
    s.seed = opts.seed;
    s
}

/// A finished run of a campaign.
pub struct CampaignRun {
    /// Which run.
    pub id: RunId,
    /// Its scenario.
    pub scenario: Scenario,
    /// What it produced: run here, or read from its record.
    pub outcome: CaseResult,
}

/// The run `id` among `runs`.
pub fn find(runs: &[CampaignRun], id: RunId) -> Option<&CampaignRun> {
    runs.iter().find(|r| r.id == id)
}

/// Whether the campaign writes its tables and figures (a shard does not: it holds only part of
/// the runs; the merge writes them).
pub fn writes_outputs(opts: &CampaignOptions) -> bool {
    opts.execution.writes_outputs()
}

/// The results of the runs of `list`, in its order, each run into `opts.out/runs/NAME/` (its
/// record `case.json` last) with a progress bar labelled `stage`, `opts.jobs` at a time. How
/// depends on `opts.execution`: every run here; a shard's share here (its finished ones read
/// back) and the others read from the other shards' directories; or, merging, every run read
/// from the given directories. The first failure fails all. Every result comes back: a shard
/// missing some of the other shards' fails with [`ShardError::Waiting`]. For a stage whose
/// results choose the cases of a later one.
pub fn execute(
    opts: &CampaignOptions,
    list: &[(RunId, Scenario)],
    stage: &str,
) -> Result<Vec<CampaignRun>, RunFailure> {
    execute_stage(opts, list, stage, false, &ControllerKind::Native, LinkKind::Inproc)
}

/// [`execute`] with the controller `controller` (native or the firmware in QEMU) over `link`.
pub fn execute_with(
    opts: &CampaignOptions,
    list: &[(RunId, Scenario)],
    stage: &str,
    controller: &ControllerKind,
    link: LinkKind,
) -> Result<Vec<CampaignRun>, RunFailure> {
    execute_stage(opts, list, stage, false, controller, link)
}

/// [`execute`] for a study's last stage, whose results only go into its tables and figures: a
/// shard, which writes neither, gets back the results it has without waiting for the others'.
pub fn execute_last(
    opts: &CampaignOptions,
    list: &[(RunId, Scenario)],
    stage: &str,
) -> Result<Vec<CampaignRun>, RunFailure> {
    execute_stage(opts, list, stage, true, &ControllerKind::Native, LinkKind::Inproc)
}

fn execute_stage(
    opts: &CampaignOptions,
    list: &[(RunId, Scenario)],
    stage: &str,
    last: bool,
    controller: &ControllerKind,
    link: LinkKind,
) -> Result<Vec<CampaignRun>, RunFailure> {
    let names: Vec<String> = list.iter().map(|(id, _)| id.to_string()).collect();
    let mut found: Vec<Option<CaseResult>> = (0..list.len()).map(|_| None).collect();
    let todo: Vec<usize> = match &opts.execution {
        Execution::Whole => (0..list.len()).collect(),
        Execution::Shard { shard, tally, .. } => {
            let t0 = Instant::now();
            let todo = own_lookup(opts, list, &names, *shard, tally, &mut found);
            Tally::time(&tally.shard_ns, t0);
            todo
        }
        Execution::Merge { dirs, top, tally } => {
            let t0 = Instant::now();
            let rel = opts.out.strip_prefix(top).unwrap_or(Path::new(""));
            let r = merge_lookup(list, &names, dirs, rel, tally, &mut found);
            Tally::time(&tally.shard_ns, t0);
            if let Some((missing, duplicated)) = r? {
                let stage = stage_label(rel, stage);
                return Err(ShardError::Incomplete { stage, missing, duplicated }.into());
            }
            Vec::new()
        }
    };
    let ran = run_cases(opts, list, &names, &todo, stage, controller, link)?;
    for (i, r) in todo.into_iter().zip(ran) {
        found[i] = Some(r);
    }
    // A shard reads the others' results only where a later stage needs them, after its own
    // share, when more of them exist.
    if let Execution::Shard { shard, top, tally } = &opts.execution
        && !last
    {
        let t0 = Instant::now();
        let r = others_lookup(opts, list, &names, *shard, top, tally, &mut found);
        Tally::time(&tally.shard_ns, t0);
        let missing = r?;
        if !missing.is_empty() {
            let stage = stage_label(opts.out.strip_prefix(top).unwrap_or(Path::new("")), stage);
            return Err(ShardError::Waiting { stage, missing }.into());
        }
    }
    let missing: Vec<String> =
        names.iter().zip(&found).filter(|p| p.1.is_none()).map(|p| p.0.clone()).collect();
    // A shard's last stage may come back partial: it writes no tables or figures.
    let partial_ok = last && !opts.execution.writes_outputs();
    if !missing.is_empty() && !partial_ok {
        let top = match &opts.execution {
            Execution::Shard { top, .. } => top.as_path(),
            _ => opts.out.as_path(),
        };
        let stage = stage_label(opts.out.strip_prefix(top).unwrap_or(Path::new("")), stage);
        return Err(ShardError::Waiting { stage, missing }.into());
    }
    Ok(list
        .iter()
        .zip(found)
        .filter_map(|(&(id, ref s), r)| {
            r.map(|outcome| CampaignRun { id, scenario: s.clone(), outcome })
        })
        .collect())
}

/// A shard's own cases of a stage: those with a record of the same scenario go into `found`;
/// the others, to run, come back (a record of another scenario, or unreadable, is run again).
fn own_lookup(
    opts: &CampaignOptions,
    list: &[(RunId, Scenario)],
    names: &[String],
    shard: shard::Shard,
    tally: &Tally,
    found: &mut [Option<CaseResult>],
) -> Vec<usize> {
    let mut todo = Vec::new();
    for (i, ((name, (_, s)), mine)) in names.iter().zip(list).zip(shard.runs(names)).enumerate() {
        if !mine {
            continue;
        }
        match shard::read_record(&shard::record_path(&opts.out, name), name, s) {
            Ok(Some(r)) => {
                found[i] = Some(r);
                tally.skipped.fetch_add(1, Ordering::Relaxed);
            }
            Ok(None) | Err(_) => todo.push(i),
        }
    }
    todo
}

/// The other shards' cases of a stage, from the directories beside `top`, into `found`; or,
/// when some are not there yet, their names (checked before any record is read, so a shard
/// polling for them reads nothing until they are all there).
fn others_lookup(
    opts: &CampaignOptions,
    list: &[(RunId, Scenario)],
    names: &[String],
    shard: shard::Shard,
    top: &Path,
    tally: &Tally,
    found: &mut [Option<CaseResult>],
) -> Result<Vec<String>, RunFailure> {
    let rel = opts.out.strip_prefix(top).unwrap_or(Path::new(""));
    let others = shard::sibling_dirs(top, shard);
    let mut wanted = Vec::new();
    let mut missing = Vec::new();
    for (i, name) in names.iter().enumerate().filter(|(i, _)| found[*i].is_none()) {
        let at = others.iter().map(|d| shard::record_path(&d.join(rel), name)).find(|p| p.exists());
        match at {
            Some(path) => wanted.push((i, path)),
            None => missing.push(name.clone()),
        }
    }
    if !missing.is_empty() {
        return Ok(missing);
    }
    for (i, path) in wanted {
        found[i] = shard::read_record(&path, &names[i], &list[i].1)?;
        tally.read.fetch_add(1, Ordering::Relaxed);
    }
    Ok(Vec::new())
}

/// The cases missing from every one of `dirs`, and those in more than one with their records.
type Gaps = (Vec<String>, Vec<(String, Vec<PathBuf>)>);

/// The merge's lookup of a stage: every case read from the one of `dirs` that holds it, into
/// `found`; the gaps if any case is in none or in several.
fn merge_lookup(
    list: &[(RunId, Scenario)],
    names: &[String],
    dirs: &[PathBuf],
    rel: &Path,
    tally: &Tally,
    found: &mut [Option<CaseResult>],
) -> Result<Option<Gaps>, ShardError> {
    let (mut missing, mut duplicated) = (Vec::new(), Vec::new());
    for (i, (name, (_, s))) in names.iter().zip(list).enumerate() {
        let paths: Vec<PathBuf> = dirs
            .iter()
            .map(|d| shard::record_path(&d.join(rel), name))
            .filter(|p| p.exists())
            .collect();
        match paths.as_slice() {
            [] => missing.push(name.clone()),
            [one] => {
                found[i] = shard::read_record(one, name, s)?;
                tally.read.fetch_add(1, Ordering::Relaxed);
            }
            _ => duplicated.push((name.clone(), paths)),
        }
    }
    Ok((!missing.is_empty() || !duplicated.is_empty()).then_some((missing, duplicated)))
}

/// The error to report of several studies': the first that is not a shard waiting for others,
/// else the first wait. `errors` holds at least one.
pub fn first_failure(errors: impl IntoIterator<Item = Option<RunFailure>>) -> RunFailure {
    let mut wait = None;
    for e in errors.into_iter().flatten() {
        match e {
            RunFailure::Shard(ShardError::Waiting { .. }) => {
                wait.get_or_insert(e);
            }
            e => return e,
        }
    }
    wait.unwrap_or(RunFailure::Unsupported("no study to report"))
}

/// `table4`, `thrusters, stage saturation`: where a stage is, for messages.
fn stage_label(rel: &Path, stage: &str) -> String {
    let dir = rel.display().to_string();
    match (dir.is_empty(), stage.is_empty()) {
        (true, true) => "the campaign".into(),
        (false, true) => dir,
        (true, false) => format!("stage {stage}"),
        (false, false) => format!("{dir}, stage {stage}"),
    }
}

/// Runs the cases `todo` (indices into `list` and `names`) in parallel, each into
/// `opts.out/runs/NAME/` with its record; their results in the order of `todo`.
fn run_cases(
    opts: &CampaignOptions,
    list: &[(RunId, Scenario)],
    names: &[String],
    todo: &[usize],
    stage: &str,
    controller: &ControllerKind,
    link: LinkKind,
) -> Result<Vec<CaseResult>, RunFailure> {
    if todo.is_empty() {
        return Ok(Vec::new());
    }
    let pool = rayon::ThreadPoolBuilder::new().num_threads(opts.jobs.max(1)).build()?;
    let bar = indicatif::ProgressBar::new(todo.len() as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{elapsed_precise} {prefix} [{bar:40}] {pos}/{len} {msg}",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    bar.set_prefix(stage.to_string());
    let tally = opts.execution.tally();
    let results: Vec<Result<CaseResult, RunFailure>> = pool.install(|| {
        todo.par_iter()
            .map(|&i| {
                let name = &names[i];
                let s = &list[i].1;
                let dir = opts.out.join("runs").join(name);
                let o = RunOptions {
                    scenario: s.clone(),
                    db: opts.db.clone(),
                    out: Some(dir),
                    record: None,
                    output_every_s: 1.0,
                    controller: controller.clone(),
                    plots: false,
                    link,
                    clock: Clock::Lockstep,
                    criterion: Default::default(),
                };
                let t0 = Instant::now();
                let r = run(&o).map(|o| CaseResult { summary: o.summary, series: o.series });
                let t1 = Instant::now();
                let r = r.and_then(|r| {
                    shard::write_record(&shard::record_path(&opts.out, name), name, s, &r)?;
                    Ok(r)
                });
                if let Some(t) = tally {
                    t.ran.fetch_add(1, Ordering::Relaxed);
                    t.run_ns.fetch_add((t1 - t0).as_nanos() as u64, Ordering::Relaxed);
                    Tally::time(&t.shard_ns, t1);
                }
                bar.inc(1);
                bar.set_message(name.clone());
                r.map_err(|e| RunFailure::InRun { run: name.clone(), source: Box::new(e) })
            })
            .collect()
    });
    bar.finish_and_clear();
    results.into_iter().collect()
}

/// The columns of `summary.csv`.
pub const SUMMARY_HEAD: &str = "run,preset,controller,actuation,heading_deg,tp_s,hs_m,wind_ms,current_ms,\
max_offset_m,rms_offset_m,max_heading_error_deg,rms_heading_error_deg,max_surge_acc_ms2,\
max_sway_acc_ms2,max_heave_acc_ms2,max_roll_deg,max_pitch_deg,max_thrust_utilisation,\
mean_thrust_utilisation,saturated_fraction,max_path_error_m,rms_path_error_m,obrc_lambda,\
obrc_rho1_max_per_s,obrc_disturbance_gain_per_s3,sensor_delay_ms,faults,exceedances,alarms,\
seed,diverged_at_s,max_lf_offset_m,rms_lf_offset_m,max_wf_offset_m,rms_wf_offset_m,\
max_point_surge_acc_ms2,max_point_sway_acc_ms2,max_point_heave_acc_ms2,max_tau_x_n,max_tau_y_n,\
max_tau_n_nm,rms_tau_x_n,rms_tau_y_n,rms_tau_n_nm,tau_above_installed_fraction,\
max_model_path_error_m,rms_model_path_error_m,slow_period_s,moving_path_error_mean_m,\
moving_path_error_sd_m,fault_at_s,max_offset_before_fault_m,max_offset_after_fault_m,\
max_heading_error_after_fault_deg,samples,wall_time_s";

fn triple(t: &[f64; 3]) -> String {
    format!("{} {} {}", t[0], t[1], t[2])
}

/// A statistic's cell: 5 decimals, empty when there is none (NaN: a diverged run).
fn num(v: f64) -> String {
    if v.is_finite() { format!("{v:.5}") } else { String::new() }
}

fn opt(v: Option<f64>) -> String {
    v.map_or(String::new(), num)
}

/// A numeric statistic of a run: its column name, its value (NaN when it has none: a
/// diverged run, or a path error outside an entry), and whether it is a maximum over the
/// record (the MPM over seeds is computed for those).
pub struct StatColumn {
    /// The column of `summary.csv`.
    pub name: &'static str,
    /// The value of a run.
    pub value: fn(&StatsSummary) -> f64,
    /// A maximum over the run's record.
    pub is_max: bool,
}

macro_rules! col {
    ($name:literal, $max:expr, $f:expr) => {
        StatColumn { name: $name, value: $f, is_max: $max }
    };
}

/// Every numeric statistic of a run, in the order of the aggregated `summary.csv` of a seeded
/// campaign.
pub const STAT_COLUMNS: [StatColumn; 31] = [
    col!("max_offset_m", true, |s| s.max_offset_m),
    col!("rms_offset_m", false, |s| s.rms_offset_m),
    col!("max_lf_offset_m", true, |s| s.max_lf_offset_m),
    col!("rms_lf_offset_m", false, |s| s.rms_lf_offset_m),
    col!("max_wf_offset_m", true, |s| s.max_wf_offset_m),
    col!("rms_wf_offset_m", false, |s| s.rms_wf_offset_m),
    col!("max_heading_error_deg", true, |s| s.max_heading_error_deg),
    col!("rms_heading_error_deg", false, |s| s.rms_heading_error_deg),
    col!("max_surge_acc_ms2", true, |s| s.max_surge_acc_ms2),
    col!("max_sway_acc_ms2", true, |s| s.max_sway_acc_ms2),
    col!("max_heave_acc_ms2", true, |s| s.max_heave_acc_ms2),
    col!("max_point_surge_acc_ms2", true, |s| s.max_point_surge_acc_ms2),
    col!("max_point_sway_acc_ms2", true, |s| s.max_point_sway_acc_ms2),
    col!("max_point_heave_acc_ms2", true, |s| s.max_point_heave_acc_ms2),
    col!("max_roll_deg", true, |s| s.max_roll_deg),
    col!("max_pitch_deg", true, |s| s.max_pitch_deg),
    col!("max_thrust_utilisation", true, |s| s.max_thrust_utilisation.unwrap_or(f64::NAN)),
    col!("mean_thrust_utilisation", false, |s| s.mean_thrust_utilisation.unwrap_or(f64::NAN)),
    col!("saturated_fraction", false, |s| s.saturated_fraction.unwrap_or(f64::NAN)),
    col!("max_path_error_m", true, |s| s.max_path_error_m.unwrap_or(f64::NAN)),
    col!("rms_path_error_m", false, |s| s.rms_path_error_m.unwrap_or(f64::NAN)),
    col!("max_model_path_error_m", true, |s| s.max_model_path_error_m.unwrap_or(f64::NAN)),
    col!("rms_model_path_error_m", false, |s| s.rms_model_path_error_m.unwrap_or(f64::NAN)),
    col!("max_tau_x_n", true, |s| s.max_abs_tau[0]),
    col!("max_tau_y_n", true, |s| s.max_abs_tau[1]),
    col!("max_tau_n_nm", true, |s| s.max_abs_tau[2]),
    col!("rms_tau_x_n", false, |s| s.rms_tau[0]),
    col!("rms_tau_y_n", false, |s| s.rms_tau[1]),
    col!("rms_tau_n_nm", false, |s| s.rms_tau[2]),
    col!("tau_above_installed_fraction", false, |s| {
        s.tau_above_installed_fraction.unwrap_or(f64::NAN)
    }),
    col!("samples", false, |s| s.samples as f64),
];

/// The value of the column `name` of [`STAT_COLUMNS`] in `s`.
fn stat(s: &StatsSummary, name: &str) -> f64 {
    STAT_COLUMNS.iter().find(|c| c.name == name).map_or(f64::NAN, |c| (c.value)(s))
}

/// Writes `summary.csv` of `runs` (columns [`SUMMARY_HEAD`]). A diverged run's statistics are
/// empty cells, its `diverged_at_s` the time.
pub fn write_summary_csv(path: &Path, runs: &[&CampaignRun]) -> Result<(), RunFailure> {
    let mut out = String::from(SUMMARY_HEAD);
    out.push('\n');
    for r in runs {
        let s = &r.outcome.summary;
        let st = &s.stats;
        let alarms: Vec<&str> = s.alarms.iter().map(|a| a.alarm).collect();
        let _ = write!(
            out,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},\"{}\",{},\"{}\",{},\"{}\",\"{}\",\"{}\"",
            r.id,
            s.preset,
            s.controller,
            s.actuation,
            s.heading_deg,
            s.tp_s,
            s.hs_m,
            s.wind_ms,
            s.current_ms,
            num(st.max_offset_m),
            num(st.rms_offset_m),
            num(st.max_heading_error_deg),
            num(st.rms_heading_error_deg),
            num(st.max_surge_acc_ms2),
            num(st.max_sway_acc_ms2),
            num(st.max_heave_acc_ms2),
            num(st.max_roll_deg),
            num(st.max_pitch_deg),
            opt(st.max_thrust_utilisation),
            opt(st.mean_thrust_utilisation),
            opt(st.saturated_fraction),
            opt(st.max_path_error_m),
            opt(st.rms_path_error_m),
            triple(&s.obrc.stiffness_weight),
            opt(s.obrc.rho1_max_per_s),
            s.obrc.disturbance_gain_per_s3.as_ref().map_or(String::new(), triple),
            s.sensor_delay_ms,
            s.faults.join(" "),
            st.exceedances.join("; "),
            alarms.join(" "),
        );
        let _ = write!(
            out,
            ",{},{}",
            s.seed,
            s.diverged_at_s.map_or(String::new(), |t| format!("{t:.2}"))
        );
        for name in [
            "max_lf_offset_m",
            "rms_lf_offset_m",
            "max_wf_offset_m",
            "rms_wf_offset_m",
            "max_point_surge_acc_ms2",
            "max_point_sway_acc_ms2",
            "max_point_heave_acc_ms2",
            "max_tau_x_n",
            "max_tau_y_n",
            "max_tau_n_nm",
            "rms_tau_x_n",
            "rms_tau_y_n",
            "rms_tau_n_nm",
            "tau_above_installed_fraction",
            "max_model_path_error_m",
            "rms_model_path_error_m",
        ] {
            let _ = write!(out, ",{}", num(stat(st, name)));
        }
        // The record's own statistics (`record_stats`), empty for a diverged run like the rest.
        let series = &r.outcome.series;
        let held = s.diverged_at_s.is_none();
        // A slow period of station keeping: none for a run that moves along a path.
        let keeps_station = r.scenario.path.is_none();
        let slow = record_stats::slow_period_s(series, r.scenario.init_s)
            .filter(|_| held && keeps_station);
        let moving = record_stats::moving_path_error(&r.scenario, series).filter(|_| held);
        let fault = record_stats::around_first_fault(&r.scenario, series);
        let _ = write!(
            out,
            ",{},{},{},{}",
            opt(slow),
            opt(moving.map(|m| m.0)),
            opt(moving.map(|m| m.1)),
            opt(fault.map(|f| f.at_s))
        );
        let after = fault.filter(|_| held);
        let _ = write!(
            out,
            ",{},{},{}",
            opt(after.map(|f| f.max_offset_before_m)),
            opt(after.map(|f| f.max_offset_after_m)),
            opt(after.map(|f| f.max_heading_error_after_deg))
        );
        let _ = write!(out, ",{}", st.samples);
        let _ = writeln!(out, ",{:.3}", s.wall_time_s);
    }
    Ok(atomic_write(path, out.as_bytes())?)
}

/// A figure that could not be drawn, as a failed campaign.
pub fn figure_failure(e: PlotError) -> RunFailure {
    RunFailure::Plot(e)
}

/// Grouped bars over [`HEADINGS_DEG`]: one value per heading in each of `groups`.
pub fn heading_bars(
    path: &Path,
    title: &str,
    unit: &str,
    groups: &[(&str, Vec<f64>)],
) -> Result<(), PlotError> {
    let cats: Vec<String> = HEADINGS_DEG.iter().map(|b| format!("{b:.0}°")).collect();
    bars(path, title, "wave heading β", unit, &cats, groups, (800, 450))
}
