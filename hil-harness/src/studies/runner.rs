//! What every campaign shares: its options, its runs executed in parallel, `summary.csv`, the
//! headings grid and the bar figure over it.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use rayon::prelude::*;

use crate::dp::scenario::{Actuation, Law, Scenario};
use crate::engine::clock::Clock;
use crate::results::output::atomic_write;
use crate::results::plots::{PlotError, bars};
use crate::studies::run::{ControllerKind, LinkKind, RunFailure, RunOptions, RunOutcome, run};
use crate::studies::run_id::RunId;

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
    /// Seed of every run.
    pub seed: u64,
    /// Extra `controller` stiffness weight etc. are set through a base scenario.
    pub base: Option<Scenario>,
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
    /// What it produced.
    pub outcome: RunOutcome,
}

/// The run `id` among `runs`.
pub fn find(runs: &[CampaignRun], id: RunId) -> Option<&CampaignRun> {
    runs.iter().find(|r| r.id == id)
}

/// Runs `list` in parallel (`opts.jobs`), each into `opts.out/runs/NAME/`, with a progress bar
/// labelled `stage`. The results come back in the order of `list`; the first failure fails all.
pub fn execute(
    opts: &CampaignOptions,
    list: &[(RunId, Scenario)],
    stage: &str,
) -> Result<Vec<CampaignRun>, RunFailure> {
    execute_with(opts, list, stage, &ControllerKind::Native, LinkKind::Inproc)
}

/// [`execute`] with the controller `controller` (native or the firmware in QEMU) over `link`.
pub fn execute_with(
    opts: &CampaignOptions,
    list: &[(RunId, Scenario)],
    stage: &str,
    controller: &ControllerKind,
    link: LinkKind,
) -> Result<Vec<CampaignRun>, RunFailure> {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(opts.jobs.max(1)).build()?;
    let bar = indicatif::ProgressBar::new(list.len() as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{elapsed_precise} {prefix} [{bar:40}] {pos}/{len} {msg}",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    bar.set_prefix(stage.to_string());
    let results: Vec<Result<CampaignRun, RunFailure>> = pool.install(|| {
        list.par_iter()
            .map(|&(id, ref s)| {
                let name = id.to_string();
                let o = RunOptions {
                    scenario: s.clone(),
                    db: opts.db.clone(),
                    out: Some(opts.out.join("runs").join(&name)),
                    record: None,
                    output_every_s: 1.0,
                    controller: controller.clone(),
                    plots: false,
                    link,
                    clock: Clock::Lockstep,
                };
                let r = run(&o)
                    .map_err(|e| RunFailure::InRun { run: name.clone(), source: Box::new(e) });
                bar.inc(1);
                bar.set_message(name);
                r.map(|outcome| CampaignRun { id, scenario: s.clone(), outcome })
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
wall_time_s";

fn triple(t: &[f64; 3]) -> String {
    format!("{} {} {}", t[0], t[1], t[2])
}

fn opt(v: Option<f64>) -> String {
    v.map_or(String::new(), |x| format!("{x:.5}"))
}

/// Writes `summary.csv` of `runs` (columns [`SUMMARY_HEAD`]).
pub fn write_summary_csv(path: &Path, runs: &[&CampaignRun]) -> Result<(), RunFailure> {
    let mut out = String::from(SUMMARY_HEAD);
    out.push('\n');
    for r in runs {
        let s = &r.outcome.summary;
        let st = &s.stats;
        let alarms: Vec<&str> = s.alarms.iter().map(|a| a.alarm).collect();
        let _ = writeln!(
            out,
            "{},{},{},{},{},{},{},{},{},{:.5},{:.5},{:.5},{:.5},{:.5},{:.5},{:.5},{:.5},{:.5},{},{},{},{},{},\"{}\",{},\"{}\",{},\"{}\",\"{}\",\"{}\",{:.3}",
            r.id,
            s.preset,
            s.controller,
            s.actuation,
            s.heading_deg,
            s.tp_s,
            s.hs_m,
            s.wind_ms,
            s.current_ms,
            st.max_offset_m,
            st.rms_offset_m,
            st.max_heading_error_deg,
            st.rms_heading_error_deg,
            st.max_surge_acc_ms2,
            st.max_sway_acc_ms2,
            st.max_heave_acc_ms2,
            st.max_roll_deg,
            st.max_pitch_deg,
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
            s.wall_time_s
        );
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
