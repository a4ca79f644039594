//! `hil campaign`: the paper's sweeps (docs/MODEL.md §6, Tables 4 and 6) run in parallel, one
//! `summary.csv`, and the comparison figures.
//!
//! - `table4` (standby): OBRC at β ∈ {0, 45, 90, 135, 180}° × Tp ∈ {5, …, 10} s, and PID at the
//!   same headings with Tp = 7 s: 35 runs.
//! - `table6` (entry): OBRC, bow and stern entry, β ∈ {0, 45, 90, 135, 180}°: 10 runs.
//! - `thrusters`: beyond the paper, the same laws on the thrusters ([`crate::studies::thrusters`]).
//! - `validation`: all three into `OUT/table4`, `OUT/table6`, `OUT/thrusters`, then
//!   `OUT/results.md` ([`crate::studies::validation`]): the numbers of docs/VALIDATION.md.
//!
//! The polar figures show the five computed headings and their mirror images (360° − β): the
//! hull is symmetric port/starboard, so a sea from the other side gives the same maxima.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use rayon::prelude::*;

use crate::dp::scenario::{Actuation, Law, Preset, Scenario};
use crate::results::output::atomic_write;
use crate::results::plots::{Panel, PolarSeries, Series, bars, line_panels, polar};
use crate::studies::run::{ControllerKind, RunFailure, RunOptions, RunOutcome, run};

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

/// The headings of both campaigns (deg).
pub const HEADINGS_DEG: [f64; 5] = [0.0, 45.0, 90.0, 135.0, 180.0];
/// The peak periods of Table 4 (s).
pub const TABLE4_TP_S: [f64; 6] = [5.0, 6.0, 7.0, 8.0, 9.0, 10.0];

/// What a campaign needs.
#[derive(Debug, Clone)]
pub struct CampaignOptions {
    /// Which campaign.
    pub preset: CampaignPreset,
    /// Parallel jobs.
    pub jobs: usize,
    /// Output directory.
    pub out: PathBuf,
    /// Database file.
    pub db: PathBuf,
    /// Actuation of every run.
    pub actuation: Actuation,
    /// Override of every run's duration (s), for quick looks.
    pub duration_s: Option<f64>,
    /// Seed of every run.
    pub seed: u64,
    /// Extra `controller` stiffness weight etc. are set through a base scenario.
    pub base: Option<Scenario>,
}

/// One run of a campaign: its name and scenario.
pub fn runs(opts: &CampaignOptions) -> Vec<(String, Scenario)> {
    let mut v = Vec::new();
    let mk = |preset: Preset, law: Law, beta: f64, tp: Option<f64>| {
        let mut s = opts
            .base
            .clone()
            .filter(|b| b.preset == preset)
            .unwrap_or_else(|| Scenario::preset(preset));
        s.controller = law;
        s.actuation = opts.actuation;
        s.environment.heading_deg = beta;
        if let Some(tp) = tp {
            s.environment.tp_s = tp;
        }
        if let Some(d) = opts.duration_s {
            s.duration_s = d;
        }
        s.seed = opts.seed;
        s
    };
    match opts.preset {
        CampaignPreset::Table4 => {
            for &tp in &TABLE4_TP_S {
                for &b in &HEADINGS_DEG {
                    v.push((
                        format!("obrc-b{b:03.0}-tp{tp:02.0}"),
                        mk(Preset::Standby, Law::Obrc, b, Some(tp)),
                    ));
                }
            }
            for &b in &HEADINGS_DEG {
                v.push((
                    format!("pid-b{b:03.0}-tp07"),
                    mk(Preset::Standby, Law::Pid, b, Some(7.0)),
                ));
            }
        }
        CampaignPreset::Table6 => {
            for (preset, tag) in [(Preset::EntryBow, "bow"), (Preset::EntryStern, "stern")] {
                for &b in &HEADINGS_DEG {
                    v.push((format!("{tag}-obrc-b{b:03.0}"), mk(preset, Law::Obrc, b, None)));
                }
            }
        }
        // Built in stages by their own modules.
        CampaignPreset::Thrusters | CampaignPreset::Validation => {}
    }
    v
}

/// A finished run of the campaign.
pub struct CampaignRun {
    /// Its name.
    pub name: String,
    /// Its scenario.
    pub scenario: Scenario,
    /// What it produced.
    pub outcome: RunOutcome,
}

/// Runs the campaign: every run into `out/runs/NAME/`, then `out/summary.csv` and the figures.
pub fn run_campaign(opts: &CampaignOptions) -> Result<Vec<CampaignRun>, RunFailure> {
    match opts.preset {
        CampaignPreset::Table4 | CampaignPreset::Table6 => {}
        CampaignPreset::Thrusters => return crate::studies::thrusters::run_study(opts),
        CampaignPreset::Validation => return crate::studies::validation::run_validation(opts),
    }
    let runs = execute(opts, &runs(opts), "")?;
    write_summary_csv(&opts.out.join("summary.csv"), &runs.iter().collect::<Vec<_>>())?;
    let fig = |e: crate::results::plots::PlotError| RunFailure::Run(e.to_string());
    match opts.preset {
        CampaignPreset::Table4 => table4_figures(&opts.out, &runs).map_err(fig)?,
        CampaignPreset::Table6 => table6_figures(&opts.out, &runs).map_err(fig)?,
        CampaignPreset::Thrusters | CampaignPreset::Validation => {}
    }
    Ok(runs)
}

/// Runs `list` in parallel (`opts.jobs`), each into `opts.out/runs/NAME/`, with a progress bar
/// labelled `stage`. The results come back in the order of `list`; the first failure fails all.
pub fn execute(
    opts: &CampaignOptions,
    list: &[(String, Scenario)],
    stage: &str,
) -> Result<Vec<CampaignRun>, RunFailure> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(opts.jobs.max(1))
        .build()
        .map_err(|e| RunFailure::Setup(format!("thread pool: {e}")))?;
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
            .map(|(name, s)| {
                let o = RunOptions {
                    scenario: s.clone(),
                    db: opts.db.clone(),
                    out: Some(opts.out.join("runs").join(name)),
                    record: None,
                    output_every_s: 1.0,
                    controller: ControllerKind::Native,
                    plots: false,
                    link: crate::studies::run::LinkKind::Inproc,
                    clock: crate::engine::clock::Clock::Lockstep,
                };
                let r = run(&o).map_err(|e| match e {
                    RunFailure::Setup(m) => RunFailure::Setup(format!("{name}: {m}")),
                    RunFailure::Run(m) => RunFailure::Run(format!("{name}: {m}")),
                });
                bar.inc(1);
                bar.set_message(name.clone());
                r.map(|outcome| CampaignRun { name: name.clone(), scenario: s.clone(), outcome })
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
            r.name,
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
    atomic_write(path, out.as_bytes()).map_err(|e| RunFailure::Run(e.to_string()))
}

/// The five headings and their mirror images, for a symmetric hull.
fn mirrored(points: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut v: Vec<(f64, f64)> = points.to_vec();
    for &(a, r) in points.iter().rev() {
        if a > 0.0 && a < 180.0 {
            v.push((360.0 - a, r));
        }
    }
    if let Some(&first) = v.first() {
        v.push((first.0 + 360.0, first.1));
    }
    v
}

fn table4_figures(
    dir: &Path,
    runs: &[CampaignRun],
) -> Result<(), crate::results::plots::PlotError> {
    type Pick = fn(&crate::results::metrics::StatsSummary) -> f64;
    let metrics: [(&str, &str, &str, Pick); 6] = [
        ("polar_offset.png", "Maximum offset radius", "m", |s| s.max_offset_m),
        ("polar_surge_acc.png", "Maximum surge acceleration", "m/s²", |s| s.max_surge_acc_ms2),
        ("polar_sway_acc.png", "Maximum sway acceleration", "m/s²", |s| s.max_sway_acc_ms2),
        ("polar_heave_acc.png", "Maximum heave acceleration", "m/s²", |s| s.max_heave_acc_ms2),
        ("polar_roll.png", "Maximum roll", "deg", |s| s.max_roll_deg),
        ("polar_pitch.png", "Maximum pitch", "deg", |s| s.max_pitch_deg),
    ];
    let names: Vec<String> = TABLE4_TP_S.iter().map(|tp| format!("OBRC Tp {tp:.0} s")).collect();
    for (file, title, unit, pick) in metrics {
        let mut series = Vec::new();
        for (k, &tp) in TABLE4_TP_S.iter().enumerate() {
            let pts: Vec<(f64, f64)> = runs
                .iter()
                .filter(|r| r.scenario.controller == Law::Obrc && r.scenario.environment.tp_s == tp)
                .map(|r| (r.scenario.environment.heading_deg, pick(&r.outcome.summary.stats)))
                .collect();
            series.push(PolarSeries { name: &names[k], points: mirrored(&pts) });
        }
        let pid: Vec<(f64, f64)> = runs
            .iter()
            .filter(|r| r.scenario.controller == Law::Pid)
            .map(|r| (r.scenario.environment.heading_deg, pick(&r.outcome.summary.stats)))
            .collect();
        series.push(PolarSeries { name: "PID Tp 7 s", points: mirrored(&pid) });
        polar(&dir.join(file), title, unit, &series, 600)?;
    }
    // Offset radius histories, OBRC against PID, at Tp = 7 s (paper Figs. 4–8).
    let mut panels = Vec::new();
    let titles: Vec<String> =
        HEADINGS_DEG.iter().map(|b| format!("Offset radius, β = {b:.0}°, Tp = 7 s")).collect();
    for (k, &b) in HEADINGS_DEG.iter().enumerate() {
        let find = |law: Law| {
            runs.iter().find(|r| {
                r.scenario.controller == law
                    && r.scenario.environment.heading_deg == b
                    && r.scenario.environment.tp_s == 7.0
            })
        };
        let mut series = Vec::new();
        for (law, name) in [(Law::Obrc, "OBRC"), (Law::Pid, "PID")] {
            if let Some(r) = find(law) {
                series.push(Series {
                    name,
                    points: r.outcome.series.iter().map(|p| (p[0], p[1])).collect(),
                });
            }
        }
        panels.push(Panel { title: &titles[k], x_label: "t (s)", y_label: "offset (m)", series });
    }
    line_panels(&dir.join("offset_obrc_vs_pid.png"), &panels, 1100, 260)
}

fn table6_figures(
    dir: &Path,
    runs: &[CampaignRun],
) -> Result<(), crate::results::plots::PlotError> {
    let cats: Vec<String> = HEADINGS_DEG.iter().map(|b| format!("{b:.0}°")).collect();
    let pick =
        |preset: Preset, f: &dyn Fn(&crate::results::metrics::StatsSummary) -> f64| -> Vec<f64> {
            HEADINGS_DEG
                .iter()
                .map(|&b| {
                    runs.iter()
                        .find(|r| {
                            r.scenario.preset == preset && r.scenario.environment.heading_deg == b
                        })
                        .map_or(f64::NAN, |r| f(&r.outcome.summary.stats))
                })
                .collect()
        };
    for (file, title, unit, f) in [
        (
            "entry_max_offset.png",
            "Entry: maximum offset radius",
            "m",
            &(|s: &crate::results::metrics::StatsSummary| s.max_offset_m)
                as &dyn Fn(&crate::results::metrics::StatsSummary) -> f64,
        ),
        ("entry_max_heading_error.png", "Entry: maximum heading error", "deg", &|s| {
            s.max_heading_error_deg
        }),
        ("entry_max_path_error.png", "Entry: maximum surge path error", "m", &|s| {
            s.max_path_error_m.unwrap_or(f64::NAN)
        }),
        ("entry_max_roll.png", "Entry: maximum roll", "deg", &|s| s.max_roll_deg),
    ] {
        bars(
            &dir.join(file),
            title,
            "wave heading β",
            unit,
            &cats,
            &[
                ("bow entry", pick(Preset::EntryBow, f)),
                ("stern entry", pick(Preset::EntryStern, f)),
            ],
            (800, 450),
        )?;
    }
    // Surge path error and the entry track against time (paper Figs. 17–18).
    for (preset, tag) in [(Preset::EntryBow, "bow"), (Preset::EntryStern, "stern")] {
        let rs: Vec<&CampaignRun> = runs.iter().filter(|r| r.scenario.preset == preset).collect();
        let names: Vec<String> =
            rs.iter().map(|r| format!("β = {:.0}°", r.scenario.environment.heading_deg)).collect();
        let path_err = rs
            .iter()
            .zip(&names)
            .map(|(r, n)| Series {
                name: n,
                points: r.outcome.series.iter().map(|p| (p[0], p[3])).collect(),
            })
            .collect();
        let offset = rs
            .iter()
            .zip(&names)
            .map(|(r, n)| Series {
                name: n,
                points: r.outcome.series.iter().map(|p| (p[0], p[1])).collect(),
            })
            .collect();
        let track = rs
            .iter()
            .zip(&names)
            .map(|(r, n)| Series {
                name: n,
                points: r.outcome.series.iter().map(|p| (p[0], p[4])).collect(),
            })
            .collect();
        let title_t = format!("{tag} entry: north position of the CoG (the entry path)");
        let title_a = format!("{tag} entry: surge path error (positive ahead of the reference)");
        let title_b = format!("{tag} entry: offset radius from the moving reference");
        line_panels(
            &dir.join(format!("entry_{tag}_path_error.png")),
            &[
                Panel { title: &title_t, x_label: "t (s)", y_label: "north (m)", series: track },
                Panel { title: &title_a, x_label: "t (s)", y_label: "m", series: path_err },
                Panel { title: &title_b, x_label: "t (s)", y_label: "m", series: offset },
            ],
            1100,
            380,
        )?;
    }
    Ok(())
}
