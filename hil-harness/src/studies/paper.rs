//! The paper's sweeps (docs/MODEL.md §6): their runs, `summary.csv` and comparison figures.
//!
//! - Table 4 (standby): OBRC at β ∈ {0, 45, 90, 135, 180}° × Tp ∈ {5, …, 10} s, and PID at the
//!   same headings with Tp = 7 s: 35 runs.
//! - Table 6 (entry): OBRC, bow and stern entry, β ∈ {0, 45, 90, 135, 180}°: 10 runs.
//!
//! The polar figures show a marker at each of the five computed headings and nothing between
//! or beyond them. The time histories start at the end of the initialisation (the statistics
//! window), one panel per heading.

use std::path::Path;

use crate::dp::scenario::{Law, Preset, Scenario};
use crate::results::metrics::StatsSummary;
use crate::results::plots::{Panel, PlotError, PolarSeries, Series, line_grid, line_panels, polar};
use crate::studies::run::{RunFailure, SeriesColumn};
use crate::studies::run_id::{Entry, RunId};
use crate::studies::runner::{
    CampaignOptions, CampaignRun, HEADINGS_DEG, campaign_scenario, execute_last, figure_failure,
    find, heading_bars, write_summary_csv, writes_outputs,
};
use crate::studies::seeds;

/// The peak periods of Table 4 (s).
pub const TABLE4_TP_S: [f64; 6] = [5.0, 6.0, 7.0, 8.0, 9.0, 10.0];
/// The peak period of Table 4's PID runs and of the OBRC–PID comparison (s).
pub const PID_TP_S: f64 = 7.0;

/// The scenario of a run: `opts.base` when it is of `preset`, else the preset, with the law,
/// heading, peak period (`None`: the preset's) and the campaign's actuation.
pub fn scenario(
    opts: &CampaignOptions,
    preset: Preset,
    law: Law,
    heading_deg: f64,
    tp_s: Option<f64>,
) -> Scenario {
    let s = opts
        .base
        .clone()
        .filter(|b| b.preset == preset)
        .unwrap_or_else(|| Scenario::preset(preset));
    campaign_scenario(opts, s, law, opts.actuation, heading_deg, tp_s)
}

/// The runs of Table 4: OBRC over every period and heading, then PID over the headings.
pub fn table4_runs(opts: &CampaignOptions) -> Vec<(RunId, Scenario)> {
    let mut v = Vec::new();
    let mut push = |law: Law, heading_deg: f64, tp_s: f64| {
        let id = RunId::Standby { law, heading_deg, tp_s };
        v.push((id, scenario(opts, Preset::Standby, law, heading_deg, Some(tp_s))));
    };
    for &tp in &TABLE4_TP_S {
        for &b in &HEADINGS_DEG {
            push(Law::Obrc, b, tp);
        }
    }
    for &b in &HEADINGS_DEG {
        push(Law::Pid, b, PID_TP_S);
    }
    v
}

/// The runs of Table 6: OBRC, bow then stern entry, over the headings.
pub fn table6_runs(opts: &CampaignOptions) -> Vec<(RunId, Scenario)> {
    let mut v = Vec::new();
    for entry in Entry::ALL {
        for &b in &HEADINGS_DEG {
            let id = RunId::Entry { entry, law: Law::Obrc, heading_deg: b };
            v.push((id, scenario(opts, entry.preset(), Law::Obrc, b, None)));
        }
    }
    v
}

/// `hil campaign --preset table4`: the runs into `opts.out/runs/`, `summary.csv`, the figures;
/// with `--seeds`, each seed's into `opts.out/seed-S/` and their spread ([`seeds`]).
pub fn run_table4(opts: &CampaignOptions) -> Result<Vec<CampaignRun>, RunFailure> {
    run_seeded(opts, table4_runs, table4_figures)
}

/// `hil campaign --preset table6`: as [`run_table4`] for Table 6.
pub fn run_table6(opts: &CampaignOptions) -> Result<Vec<CampaignRun>, RunFailure> {
    run_seeded(opts, table6_runs, table6_figures)
}

type Figures = fn(&Path, &[CampaignRun]) -> Result<(), PlotError>;

fn run_seeded(
    opts: &CampaignOptions,
    runs: fn(&CampaignOptions) -> Vec<(RunId, Scenario)>,
    figures: Figures,
) -> Result<Vec<CampaignRun>, RunFailure> {
    let Some(list) = seeds::seed_list(opts) else {
        return run_table(opts, &runs(opts), figures);
    };
    let per_seed = seeds::all_seeds(&list, |seed| {
        let o = seeds::seed_options(opts, seed);
        run_table(&o, &runs(&o), figures)
    })?;
    if writes_outputs(opts) {
        seeds::write_seeded_summaries(&opts.out, &list)?;
    }
    Ok(per_seed.into_iter().flatten().collect())
}

fn run_table(
    opts: &CampaignOptions,
    list: &[(RunId, Scenario)],
    figures: Figures,
) -> Result<Vec<CampaignRun>, RunFailure> {
    let runs = execute_last(opts, list, "")?;
    if writes_outputs(opts) {
        write_summary_csv(&opts.out.join("summary.csv"), &runs.iter().collect::<Vec<_>>())?;
        figures(&opts.out, &runs).map_err(figure_failure)?;
    }
    Ok(runs)
}

/// `col` of a run's series against time.
fn history(r: &CampaignRun, col: SeriesColumn) -> Vec<(f64, f64)> {
    r.outcome.series.iter().map(|p| (p.t_s, col(p))).collect()
}

/// How to read the paper's polar figures.
const POLAR_CONVENTION: &str = "angle: the wave heading β\n(0° following, 90° beam, 180° head sea),\n\
clockwise from the top;\na marker at each computed heading";

/// `panel` over the statistics window of `runs` (from the latest start of theirs).
fn in_window<'a>(panel: Panel<'a>, runs: &[(&str, &CampaignRun)]) -> Panel<'a> {
    let from = runs.iter().map(|r| r.1.scenario.statistics_from_s()).fold(0.0, f64::max);
    let to = runs.iter().map(|r| r.1.scenario.duration_s).fold(from, f64::max);
    if to > from { panel.x_range(from, to) } else { panel }
}

fn table4_figures(dir: &Path, runs: &[CampaignRun]) -> Result<(), PlotError> {
    type Pick = fn(&StatsSummary) -> f64;
    let metrics: [(&str, &str, &str, Pick); 6] = [
        ("polar_offset.png", "Maximum offset radius", "m", |s| s.max_offset_m),
        ("polar_surge_acc.png", "Maximum surge acceleration", "m/s²", |s| s.max_surge_acc_ms2),
        ("polar_sway_acc.png", "Maximum sway acceleration", "m/s²", |s| s.max_sway_acc_ms2),
        ("polar_heave_acc.png", "Maximum heave acceleration", "m/s²", |s| s.max_heave_acc_ms2),
        ("polar_roll.png", "Maximum roll", "deg", |s| s.max_roll_deg),
        ("polar_pitch.png", "Maximum pitch", "deg", |s| s.max_pitch_deg),
    ];
    // (heading, pick) of `law` at `tp` over the headings.
    let polar_points = |law: Law, tp_s: f64, pick: Pick| -> Vec<(f64, f64)> {
        HEADINGS_DEG
            .iter()
            .filter_map(|&b| find(runs, RunId::Standby { law, heading_deg: b, tp_s }))
            .map(|r| (r.scenario.environment.heading_deg, pick(&r.outcome.summary.stats)))
            .collect()
    };
    let names: Vec<String> = TABLE4_TP_S.iter().map(|tp| format!("OBRC Tp {tp:.0} s")).collect();
    for (file, title, unit, pick) in metrics {
        let mut series: Vec<PolarSeries> = TABLE4_TP_S
            .iter()
            .zip(&names)
            .map(|(&tp, name)| PolarSeries { name, points: polar_points(Law::Obrc, tp, pick) })
            .collect();
        series.push(PolarSeries {
            name: "PID Tp 7 s",
            points: polar_points(Law::Pid, PID_TP_S, pick),
        });
        polar(&dir.join(file), title, unit, POLAR_CONVENTION, &series)?;
    }
    // Offset radius histories, OBRC against PID, at Tp = 7 s (paper Figs. 4–8), over the
    // statistics window: the start-up transient before it would set the scale.
    let titles: Vec<String> =
        HEADINGS_DEG.iter().map(|b| format!("Offset radius, β = {b:.0}°, Tp = 7 s")).collect();
    let panels: Vec<Panel> = HEADINGS_DEG
        .iter()
        .zip(&titles)
        .map(|(&b, title)| {
            let found: Vec<(&str, &CampaignRun)> = [(Law::Obrc, "OBRC"), (Law::Pid, "PID")]
                .into_iter()
                .filter_map(|(law, name)| {
                    find(runs, RunId::Standby { law, heading_deg: b, tp_s: PID_TP_S })
                        .map(|r| (name, r))
                })
                .collect();
            let series = found
                .iter()
                .map(|&(name, r)| Series { name, points: history(r, |p| p.offset_m) })
                .collect();
            in_window(Panel::new(title, "t (s)", "offset (m)", series), &found)
        })
        .collect();
    line_panels(&dir.join("offset_obrc_vs_pid.png"), &panels, 1100, 260)
}

fn table6_figures(dir: &Path, runs: &[CampaignRun]) -> Result<(), PlotError> {
    let entry_runs = |entry: Entry| -> Vec<&CampaignRun> {
        HEADINGS_DEG
            .iter()
            .filter_map(|&b| find(runs, RunId::Entry { entry, law: Law::Obrc, heading_deg: b }))
            .collect()
    };
    type Pick = fn(&StatsSummary) -> f64;
    let per_heading = |entry: Entry, pick: Pick| -> Vec<f64> {
        HEADINGS_DEG
            .iter()
            .map(|&b| {
                find(runs, RunId::Entry { entry, law: Law::Obrc, heading_deg: b })
                    .map_or(f64::NAN, |r| pick(&r.outcome.summary.stats))
            })
            .collect()
    };
    let metrics: [(&str, &str, &str, Pick); 4] = [
        ("entry_max_offset.png", "Entry: maximum offset radius", "m", |s| s.max_offset_m),
        ("entry_max_heading_error.png", "Entry: maximum heading error", "deg", |s| {
            s.max_heading_error_deg
        }),
        ("entry_max_path_error.png", "Entry: maximum surge path error", "m", |s| {
            s.max_path_error_m.unwrap_or(f64::NAN)
        }),
        ("entry_max_roll.png", "Entry: maximum roll", "deg", |s| s.max_roll_deg),
    ];
    for (file, title, unit, pick) in metrics {
        heading_bars(
            &dir.join(file),
            title,
            unit,
            &[
                ("bow entry", per_heading(Entry::Bow, pick)),
                ("stern entry", per_heading(Entry::Stern, pick)),
            ],
        )?;
    }
    // Surge path error and the entry track against time (paper Figs. 17–18).
    for entry in Entry::ALL {
        let tag = entry.tag();
        let rs = entry_runs(entry);
        let names: Vec<String> =
            rs.iter().map(|r| format!("β = {:.0}°", r.scenario.environment.heading_deg)).collect();
        // one row per heading (five headings in one panel cannot be told apart), one column
        // per quantity
        let cols: [(&str, &str, SeriesColumn); 3] = [
            ("north of the CoG", "north (m)", |p| p.north_m),
            ("surge path error (+ ahead)", "m", |p| p.path_error_m),
            ("offset from the moving reference", "m", |p| p.offset_m),
        ];
        let titles: Vec<String> = rs
            .iter()
            .zip(&names)
            .flat_map(|(_, name)| cols.iter().map(move |c| format!("{tag} entry, {name}: {}", c.0)))
            .collect();
        let panels: Vec<Panel> = rs
            .iter()
            .zip(&names)
            .flat_map(|(r, name)| cols.iter().map(move |c| (r, name, c)))
            .zip(&titles)
            .map(|((r, name, &(_, y_label, col)), title)| {
                Panel::new(title, "t (s)", y_label, vec![Series { name, points: history(r, col) }])
            })
            .collect();
        line_grid(&dir.join(format!("entry_{tag}_path_error.png")), &panels, 3, 1500, 230)?;
    }
    Ok(())
}
