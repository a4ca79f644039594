//! `hil campaign --preset validation --out DIR`: every run behind docs/VALIDATION.md, its figures,
//! and `DIR/results.md`, the generated tables the report quotes.
//!
//! - `DIR/table4/`: the paper's Table 4 campaign (standby, paper actuation), figures 4–14;
//! - `DIR/table6/`: Table 6 (entry, paper actuation), figures 17–19;
//! - `DIR/thrusters/`: beyond the paper ([`crate::studies::thrusters`]);
//! - `DIR/results.md`: every run's statistics with its topside-limit exceedances marked, the
//!   trends of docs/MODEL.md §6 computed from the runs, the thruster study's tables and delay margins.
//!
//! The runs are lockstep and seeded, so the command reproduces `results.md` byte for byte (the
//! wall-clock times are left out of it for that reason).

use std::fmt::Write as _;

use crate::dp::scenario::{Actuation, Law};
use crate::results::metrics::{StatsSummary, TopsideLimits};
use crate::results::output::atomic_write;
use crate::studies::paper::{self, PID_TP_S, TABLE4_TP_S};
use crate::studies::run::{RunFailure, SeriesColumn, SeriesPoint};
use crate::studies::run_id::{Case, Entry, RunId};
use crate::studies::runner::{
    CampaignOptions, CampaignPreset, CampaignRun, HEADINGS_DEG, find, first_failure, writes_outputs,
};
use crate::studies::thrusters::{self, DELAY_MARGIN_OFFSET_M, LOSS_AT_S, Study};
use crate::studies::{seeds, validation_seeds};

/// Runs the three campaigns and writes `results.md`. With `--seeds N` each campaign runs over
/// the seeds (`DIR/table4/seed-S/`, …, and each campaign's `per_seed.csv` and `summary.csv` of
/// the spread, [`crate::studies::seeds`]); `results.md` then opens with Tables 4 and 6 over
/// the seeds ([`validation_seeds`]) and goes on with the first seed's runs.
pub fn run_validation(opts: &CampaignOptions) -> Result<Vec<CampaignRun>, RunFailure> {
    let sub = |preset: CampaignPreset, dir: &str| CampaignOptions {
        preset,
        out: opts.out.join(dir),
        actuation: Actuation::Paper,
        ..opts.clone()
    };
    // All three before the first error: a shard waiting for the others' results of one study
    // still runs its share of the next.
    let t4 = paper::run_table4(&sub(CampaignPreset::Table4, "table4"));
    let t6 = paper::run_table6(&sub(CampaignPreset::Table6, "table6"));
    let studies = thrusters::run_studies(&sub(CampaignPreset::Thrusters, "thrusters"));
    let (t4, t6, studies) = match (t4, t6, studies) {
        (Ok(t4), Ok(t6), Ok(studies)) => (t4, t6, studies),
        (t4, t6, studies) => return Err(first_failure([t4.err(), t6.err(), studies.err()])),
    };
    if writes_outputs(opts)
        && let Some(study) = studies.first()
    {
        let mut over_seeds = String::new();
        if let Some(list) = seeds::seed_list(opts) {
            validation_seeds::section(&mut over_seeds, &list, &t4, &t6);
        }
        // The per-run tables are the first seed's: its runs come first.
        let first_seed =
            |runs: &[CampaignRun]| runs.iter().take_while(|r| r.scenario.seed == opts.seed).count();
        let (f4, f6) = (first_seed(&t4), first_seed(&t6));
        let md = results_md(opts, &t4[..f4], &t6[..f6], study, &over_seeds);
        atomic_write(&opts.out.join("results.md"), md.as_bytes())?;
    }
    let study_runs =
        studies.into_iter().flat_map(|s| s.saturation.into_iter().chain(s.loss).chain(s.delay));
    Ok(t4.into_iter().chain(t6).chain(study_runs).collect())
}

/// The statistics of `r`, `None` when its plant diverged: they are empty then, and the report
/// writes no number from a diverged run (its cells say "diverged"; the trends leave it out).
fn st(r: &CampaignRun) -> Option<&StatsSummary> {
    let s = &r.outcome.summary;
    (!s.stats.diverged && s.diverged_at_s.is_none()).then_some(&s.stats)
}

/// The cell of `pick` of `r` with `digits` decimals, or "diverged".
fn cell(r: &CampaignRun, pick: fn(&StatsSummary) -> f64, digits: usize) -> String {
    st(r).map_or_else(|| DIVERGED.into(), |s| f(Some(pick(s)), digits))
}

/// [`cell`] of an optional statistic ("—" when the run has none).
fn cell_opt(r: &CampaignRun, pick: fn(&StatsSummary) -> Option<f64>, digits: usize) -> String {
    st(r).map_or_else(|| DIVERGED.into(), |s| f(pick(s), digits))
}

/// The cell of a diverged run's statistic.
const DIVERGED: &str = "diverged";

/// `⚠ what` for a run over a topside limit, empty otherwise.
fn marks(r: &CampaignRun) -> String {
    let mut e = st(r).map_or_else(Vec::new, |s| s.exceedances.clone());
    if let Some(t) = r.outcome.summary.diverged_at_s {
        e.insert(0, format!("diverged at {t:.1} s"));
    }
    if e.is_empty() { String::new() } else { format!("⚠ {}", e.join("; ")) }
}

/// The maximum offset, or the divergence when the plant diverged (the statistics then cover only
/// the time before it, none if that was in the initialisation).
fn offset_cell(r: &CampaignRun) -> String {
    match r.outcome.summary.diverged_at_s {
        Some(t) => format!("diverged at {t:.0} s"),
        None => cell(r, |s| s.max_offset_m, 3),
    }
}

fn f(x: Option<f64>, digits: usize) -> String {
    match x {
        Some(v) if v.is_finite() => format!("{v:.digits$}"),
        Some(_) => "non-finite".into(),
        None => "—".into(),
    }
}

/// The heading (deg) of the largest `pick` among `(heading, value)`.
fn argmax(points: &[(f64, f64)]) -> f64 {
    points.iter().copied().max_by(|a, b| a.1.total_cmp(&b.1)).map_or(f64::NAN, |p| p.0)
}

/// Dominant period of the slow horizontal motion (s): the position component (north or east)
/// with the larger variance after `init_s`, smoothed by a 61 s moving average (which removes the
/// wave-frequency motion), then 2 × (record length) / (number of crossings of its mean). `None`
/// when it never crosses.
pub fn slow_period_s(series: &[SeriesPoint], init_s: f64) -> Option<f64> {
    let pts: Vec<&SeriesPoint> = series.iter().filter(|p| p.t_s >= init_s).collect();
    if pts.len() < 200 {
        return None;
    }
    let var = |col: SeriesColumn| {
        let m = pts.iter().map(|p| col(p)).sum::<f64>() / pts.len() as f64;
        pts.iter().map(|p| (col(p) - m).powi(2)).sum::<f64>()
    };
    let (north, east): (SeriesColumn, SeriesColumn) = (|p| p.north_m, |p| p.east_m);
    let pos = if var(north) >= var(east) { north } else { east };
    let w = 30;
    let smooth: Vec<f64> = (w..pts.len() - w)
        .map(|i| pts[i - w..=i + w].iter().map(|p| pos(p)).sum::<f64>() / (2 * w + 1) as f64)
        .collect();
    let mean = smooth.iter().sum::<f64>() / smooth.len() as f64;
    let crossings =
        smooth.windows(2).filter(|p| (p[0] - mean).signum() != (p[1] - mean).signum()).count();
    let span = pts[pts.len() - 1 - w].t_s - pts[w].t_s;
    (crossings > 0).then(|| 2.0 * span / crossings as f64)
}

/// Mean along-path error while the barge moves (m), and its standard deviation.
fn moving_path_error(r: &CampaignRun) -> (f64, f64) {
    let (t0, t1) =
        r.scenario.path.map_or((0.0, 0.0), |p| (p.start_s, p.start_s + p.length_m / p.speed_mps));
    let v: Vec<f64> = r
        .outcome
        .series
        .iter()
        .filter(|p| p.t_s >= t0 && p.t_s <= t1)
        .map(|p| p.path_error_m)
        .collect();
    let n = v.len().max(1) as f64;
    let m = v.iter().sum::<f64>() / n;
    let sd = (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / n).sqrt();
    (m, sd)
}

/// `results.md` of the runs of one seed (`t4`, `t6`, `th`), after `over_seeds` (the tables
/// over several seeds, or nothing).
fn results_md(
    opts: &CampaignOptions,
    t4: &[CampaignRun],
    t6: &[CampaignRun],
    th: &Study,
    over_seeds: &str,
) -> String {
    let mut o = String::new();
    let lim = TopsideLimits::default();
    let seeds = match opts.seeds {
        Some(n) if n > 1 => format!(
            "`--seeds {n}`: seeds {}–{}; the tables after the first section are seed {}'s",
            opts.seed,
            opts.seed + n as u64 - 1,
            opts.seed
        ),
        _ => format!("seed {}", opts.seed),
    };
    let _ = writeln!(
        o,
        "# Validation results (generated)\n\nWritten by `hil campaign --preset validation --out DIR` \
         into DIR, this file's folder ({seeds}{}). Do not edit: rerun the command. Lockstep and seeded, so a rerun gives the same \
         numbers. Statistics are over the time after each run's 600 s initialisation. Topside \
         limits (paper §3.2.3): {:.3} m/s² (0.1 g) acceleration, {}° roll, {}° pitch; ⚠ marks \
         every run over one.\n",
        opts.duration_s.map_or(String::new(), |d| format!(", every run shortened to {d} s")),
        lim.acc_ms2,
        lim.roll_deg,
        lim.pitch_deg
    );
    o.push_str(over_seeds);
    table4(&mut o, t4);
    trends(&mut o, t4, t6);
    table6(&mut o, t6);
    thrusters(&mut o, th);
    let all: Vec<&CampaignRun> =
        t4.iter().chain(t6).chain(&th.saturation).chain(&th.loss).chain(&th.delay).collect();
    let over: Vec<&&CampaignRun> =
        all.iter().filter(|r| st(r).is_none_or(|s| !s.exceedances.is_empty())).collect();
    let _ = writeln!(
        o,
        "## Topside limit exceedances\n\n{} of {} runs exceed a limit.\n",
        over.len(),
        all.len()
    );
    if !over.is_empty() {
        let _ = writeln!(o, "| run | exceedance |\n|---|---|");
        for r in over {
            let _ = writeln!(o, "| {} | {} |", r.id, marks(r).trim_start_matches("⚠ "));
        }
        o.push('\n');
    }
    o
}

/// The OBRC and the PID run of Table 4 at heading `b` and the PID's period.
fn obrc_and_pid(t4: &[CampaignRun], b: f64) -> Option<(&CampaignRun, &CampaignRun)> {
    let at = |law: Law| find(t4, RunId::Standby { law, heading_deg: b, tp_s: PID_TP_S });
    Some((at(Law::Obrc)?, at(Law::Pid)?))
}

/// The last cells of a Table 4 or 6 row: maximum heading error, the three accelerations
/// (separated by `acc_sep`), roll, pitch and the limit marks.
fn motion_cells(r: &CampaignRun, acc_sep: &str) -> String {
    format!(
        "{} | {}{acc_sep}{}{acc_sep}{} | {} / {} / {} | {} | {} | {} / {} | {} | {}",
        cell(r, |s| s.max_heading_error_deg, 3),
        cell(r, |s| s.max_surge_acc_ms2, 3),
        cell(r, |s| s.max_sway_acc_ms2, 3),
        cell(r, |s| s.max_heave_acc_ms2, 3),
        cell(r, |s| s.max_point_surge_acc_ms2, 3),
        cell(r, |s| s.max_point_sway_acc_ms2, 3),
        cell(r, |s| s.max_point_heave_acc_ms2, 3),
        cell(r, |s| s.max_roll_deg, 2),
        cell(r, |s| s.max_pitch_deg, 2),
        cell(r, |s| s.max_abs_tau[0] * 1e-6, 1),
        cell(r, |s| s.max_abs_tau[1] * 1e-6, 1),
        cell_opt(r, |s| s.tau_above_installed_fraction.map(|f| 100.0 * f), 1),
        marks(r)
    )
}

/// What the Table 4 and 6 headers say of the accelerations, the limits and τ.
const MOTION_NOTE: &str = "Accelerations: at the CoG (ν̇, no gravity), and felt at the \
topside's CoG (33.6 m forward of and 32.0 m above the CoG in standby and bow entry, 86.4 m aft \
and 37.7 m above in stern entry), gravity's component included (docs/RUN_OUTPUTS.md, the \
statistics), where the limits are judged. τ: the largest |X| and |Y| the controller demanded, \
and the time |(X, Y)| exceeded the 3.6 MN the six thrusters could give (paper actuation applies \
it whatever it is).";

fn table4(o: &mut String, t4: &[CampaignRun]) {
    let _ = writeln!(
        o,
        "## Table 4: standby, paper actuation (τ applied directly)\n\nHs 2 m, wind 15 m/s, current \
         1 m/s, collinear; β is the direction the waves travel, and the wind and current go, \
         relative to the barge's x axis, counter-clockwise from above (0° following, 90° beam \
         from starboard to port, 180° head). {MOTION_NOTE}\n\n\
         | run | β (°) | Tp (s) | max offset (m) | RMS offset (m) | max heading err (°) | surge acc (m/s²) | sway acc (m/s²) | heave acc (m/s²) | topside surge / sway / heave (m/s²) | roll (°) | pitch (°) | max τ X / Y (MN) | τ above installed (%) | limits |\n\
         |---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|"
    );
    for r in t4 {
        let _ = writeln!(
            o,
            "| {} | {:.0} | {:.0} | {} | {} | {} |",
            r.id,
            r.scenario.environment.heading_deg,
            r.scenario.environment.tp_s,
            cell(r, |s| s.max_offset_m, 3),
            cell(r, |s| s.rms_offset_m, 3),
            motion_cells(r, " | "),
        );
    }
    let _ = writeln!(
        o,
        "\n### OBRC against PID at Tp = 7 s\n\n| β (°) | OBRC max / RMS offset (m) | PID max / RMS offset (m) | PID/OBRC RMS | OBRC slow period (s) | PID slow period (s) |\n|---:|---:|---:|---:|---:|---:|"
    );
    for &b in &HEADINGS_DEG {
        let Some((a, p)) = obrc_and_pid(t4, b) else {
            continue;
        };
        let init = a.scenario.init_s;
        let ratio = match (st(a), st(p)) {
            (Some(sa), Some(sp)) => f(Some(sp.rms_offset_m / sa.rms_offset_m), 1),
            _ => DIVERGED.into(),
        };
        let slow = |r: &CampaignRun| match st(r) {
            Some(_) => f(slow_period_s(&r.outcome.series, init), 0),
            None => DIVERGED.into(),
        };
        let _ = writeln!(
            o,
            "| {b:.0} | {} / {} | {} / {} | {ratio} | {} | {} |",
            cell(a, |s| s.max_offset_m, 3),
            cell(a, |s| s.rms_offset_m, 3),
            cell(p, |s| s.max_offset_m, 3),
            cell(p, |s| s.rms_offset_m, 3),
            slow(a),
            slow(p),
        );
    }
    let _ = writeln!(
        o,
        "\nSlow period: the dominant period of the horizontal position after a 61 s moving \
         average (2 × record length / mean crossings); docs/MODEL.md §5.2 predicts about 600 s for the \
         PID's lightly damped pair.\n"
    );
}

type Pick = fn(&StatsSummary) -> f64;

/// (heading, `pick`) of Table 4's OBRC runs at peak period `tp_s`, over the headings.
fn by_heading(t4: &[CampaignRun], tp_s: f64, pick: Pick) -> Vec<(f64, f64)> {
    HEADINGS_DEG
        .iter()
        .filter_map(|&b| find(t4, RunId::Standby { law: Law::Obrc, heading_deg: b, tp_s }))
        .filter_map(|r| st(r).map(|s| (r.scenario.environment.heading_deg, pick(s))))
        .collect()
}

/// The largest `pick` over the headings, at each peak period of Table 4.
fn per_tp_max(t4: &[CampaignRun], pick: Pick) -> Vec<f64> {
    TABLE4_TP_S
        .iter()
        .map(|&tp| by_heading(t4, tp, pick).iter().map(|p| p.1).fold(0.0, f64::max))
        .collect()
}

fn list2(v: &[f64]) -> String {
    v.iter().map(|x| format!("{x:.2}")).collect::<Vec<_>>().join(", ")
}

fn grows(v: &[f64]) -> &'static str {
    if v.windows(2).all(|w| w[1] >= w[0]) { "grows: yes" } else { "not monotonic" }
}

/// `β°: value` for each (heading, value), `digits` after the point.
fn fmt_h(v: &[(f64, f64)], digits: usize) -> String {
    v.iter().map(|(b, x)| format!("{b:.0}°: {x:.digits$}")).collect::<Vec<_>>().join(", ")
}

fn yes_no(b: bool) -> &'static str {
    if b { "yes" } else { "no" }
}

/// The trends of docs/MODEL.md §6, each beside what the runs show.
fn trends(o: &mut String, t4: &[CampaignRun], t6: &[CampaignRun]) {
    let _ = writeln!(
        o,
        "## Paper trends (docs/MODEL.md §6) against the runs\n\n\
         Each run is one seed, one realisation of the sea: an ordering below is that \
         realisation's, and none is called significant here. Whether two cases differ beyond \
         the spread over seeds is for `--seeds N` (with it, the orderings over the seeds open \
         this file; docs/RUN_OUTPUTS.md, seeds).\n"
    );
    let _ = writeln!(o, "| trend (paper) | what the runs show | agrees |\n|---|---|---|");
    heading_of_max(
        o,
        t4,
        "surge acceleration largest in following seas (0°)",
        |s| s.max_surge_acc_ms2,
        &[0.0],
    );
    heading_of_max(
        o,
        t4,
        "sway acceleration largest in beam seas (90°)",
        |s| s.max_sway_acc_ms2,
        &[90.0],
    );
    motion_trends(o, t4);
    offset_trends(o, t4);
    for entry in Entry::ALL {
        entry_trends(o, t6, entry);
    }
    o.push('\n');
}

/// The heading of the largest `pick` at each peak period, and at how many it is one of `want`.
fn heading_of_max(o: &mut String, t4: &[CampaignRun], trend: &str, pick: Pick, want: &[f64]) {
    let per: Vec<(f64, f64)> =
        TABLE4_TP_S.iter().map(|&tp| (tp, argmax(&by_heading(t4, tp, pick)))).collect();
    let hits = per.iter().filter(|(_, b)| want.contains(b)).count();
    let list: Vec<String> = per.iter().map(|(tp, b)| format!("Tp {tp:.0}: {b:.0}°")).collect();
    let _ = writeln!(
        o,
        "| {trend} | heading of the maximum: {} | {} of 6 periods |",
        list.join(", "),
        hits
    );
}

/// Heave acceleration, roll and pitch against the peak period and the heading.
fn motion_trends(o: &mut String, t4: &[CampaignRun]) {
    let heave = per_tp_max(t4, |s| s.max_heave_acc_ms2);
    let _ = writeln!(
        o,
        "| heave acceleration grows with Tp, about 0.8 m/s² at Tp 10 s | max over headings at Tp 5…10 s: {} m/s² | {} |",
        list2(&heave),
        grows(&heave)
    );
    let roll10 = by_heading(t4, 10.0, |s| s.max_roll_deg);
    let roll_beam: Vec<String> = TABLE4_TP_S
        .iter()
        .map(|&tp| {
            let r = by_heading(t4, tp, |s| s.max_roll_deg);
            f(r.iter().find(|p| p.0 == 90.0).map(|p| p.1), 2)
        })
        .collect();
    let _ = writeln!(
        o,
        "| roll small in head/following seas, grows sharply at Tp 9–10 s in beam seas, largest in stern quartering (45°) | Tp 10 s by heading (°): {}; beam sea at Tp 5…10 s: {} | largest at {:.0}° |",
        fmt_h(&roll10, 2),
        roll_beam.join(", "),
        argmax(&roll10)
    );
    let pitch10 = by_heading(t4, 10.0, |s| s.max_pitch_deg);
    let pitch_max = per_tp_max(t4, |s| s.max_pitch_deg);
    let _ = writeln!(
        o,
        "| pitch grows with Tp, largest in quartering seas (1.9° at 45°, 1.6° at 135°, Tp 10 s) | Tp 10 s by heading (°): {}; max over headings at Tp 5…10 s: {} | largest at {:.0}° |",
        fmt_h(&pitch10, 2),
        list2(&pitch_max),
        argmax(&pitch10)
    );
}

/// The ranking of the headings by offset, the offset against the peak period, and PID against
/// OBRC.
fn offset_trends(o: &mut String, t4: &[CampaignRun]) {
    let want = [90.0, 135.0, 45.0, 0.0, 180.0];
    let mut same = 0;
    let mut ranks = Vec::new();
    for &tp in &TABLE4_TP_S {
        let mut v = by_heading(t4, tp, |s| s.max_offset_m);
        v.sort_by(|a, b| b.1.total_cmp(&a.1));
        let order: Vec<f64> = v.iter().map(|p| p.0).collect();
        if order == want {
            same += 1;
        }
        ranks.push(format!(
            "Tp {tp:.0}: {}",
            order.iter().map(|b| format!("{b:.0}")).collect::<Vec<_>>().join(" > ")
        ));
    }
    let top_beam = TABLE4_TP_S
        .iter()
        .filter(|&&tp| argmax(&by_heading(t4, tp, |s| s.max_offset_m)) == 90.0)
        .count();
    let _ = writeln!(
        o,
        "| offset radius largest in beam seas, then bow quartering (135°), stern quartering (45°), following, head: 90 > 135 > 45 > 0 > 180 | {} | order exact at {same} of 6 periods; beam largest at {top_beam} of 6 |",
        ranks.join("; ")
    );
    let offset = per_tp_max(t4, |s| s.max_offset_m);
    let _ = writeln!(
        o,
        "| offset radius grows with Tp | max over headings at Tp 5…10 s: {} m | {} |",
        list2(&offset),
        grows(&offset)
    );
    let ratios: Vec<(f64, f64)> = HEADINGS_DEG
        .iter()
        .filter_map(|&b| {
            let (a, p) = obrc_and_pid(t4, b)?;
            Some((b, st(p)?.rms_offset_m / st(a)?.rms_offset_m))
        })
        .collect();
    let _ = writeln!(
        o,
        "| PID oscillates about the target; OBRC holds it closer with a bounded error | PID/OBRC RMS offset at Tp 7 s: {} (periods in the table above) | OBRC closer at {} of {} headings |",
        fmt_h(&ratios, 1),
        ratios.iter().filter(|r| r.1 > 1.0).count(),
        ratios.len()
    );
}

/// The path error, offset and heading error of one entry against the heading.
fn entry_trends(o: &mut String, t6: &[CampaignRun], entry: Entry) {
    let tag = entry.tag();
    let rs: Vec<&CampaignRun> = HEADINGS_DEG
        .iter()
        .filter_map(|&b| find(t6, RunId::Entry { entry, law: Law::Obrc, heading_deg: b }))
        .filter(|r| st(r).is_some())
        .collect();
    let per = |value: &dyn Fn(&CampaignRun) -> f64| -> Vec<(f64, f64)> {
        rs.iter().map(|r| (r.scenario.environment.heading_deg, value(r))).collect()
    };
    let means = per(&|r| moving_path_error(r).0);
    let ok45 = means.iter().any(|p| p.0 == 45.0 && p.1 > 0.0);
    let ok135 = means.iter().any(|p| p.0 == 135.0 && p.1 < 0.0);
    let _ = writeln!(
        o,
        "| {tag} entry: surge path error oscillates about 0 at 0/90/180°, settles positive at 45°, negative at 135° | mean path error while moving (m): {} | 45° positive: {}; 135° negative: {} |",
        fmt_h(&means, 3),
        yes_no(ok45),
        yes_no(ok135)
    );
    let off = per(&|r| r.outcome.summary.stats.max_offset_m);
    let hdg = per(&|r| r.outcome.summary.stats.max_heading_error_deg);
    let big = |v: &[(f64, f64)]| [45.0, 90.0, 135.0].contains(&argmax(v));
    let _ = writeln!(
        o,
        "| {tag} entry: offset radius and heading error largest at 90° and the quartering seas | max offset (m): {}; max heading error (°): {} | offset: {}; heading: {} |",
        fmt_h(&off, 3),
        fmt_h(&hdg, 3),
        yes_no(big(&off)),
        yes_no(big(&hdg))
    );
}

fn table6(o: &mut String, t6: &[CampaignRun]) {
    let _ = writeln!(
        o,
        "## Table 6: entry, paper actuation\n\nHs 1.5 m, Tp 7 s, wind 10 m/s, current 0.6 m/s; 600 s \
         at the start point, 80 m at 0.02 m/s, then holding (5000 s); fenders active. Path \
         errors against the ideal path, and (max) against the reference model the controller \
         tracks, which lags the ideal path by v²/2a = 0.20 m while it cruises. {MOTION_NOTE}\n\n\
         | run | β (°) | max offset (m) | RMS offset (m) | max path err (m) | RMS path err (m) | max path err, model (m) | mean / SD path err moving (m) | max heading err (°) | surge / sway / heave acc (m/s²) | topside surge / sway / heave (m/s²) | roll (°) | pitch (°) | max τ X / Y (MN) | τ above installed (%) | limits |\n\
         |---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|"
    );
    for r in t6 {
        let moving = match st(r) {
            Some(_) => {
                let (m, sd) = moving_path_error(r);
                format!("{m:.3} / {sd:.3}")
            }
            None => DIVERGED.into(),
        };
        let _ = writeln!(
            o,
            "| {} | {:.0} | {} | {} | {} | {} | {} | {moving} | {} |",
            r.id,
            r.scenario.environment.heading_deg,
            cell(r, |s| s.max_offset_m, 3),
            cell(r, |s| s.rms_offset_m, 3),
            cell_opt(r, |s| s.max_path_error_m, 3),
            cell_opt(r, |s| s.rms_path_error_m, 3),
            cell_opt(r, |s| s.max_model_path_error_m, 3),
            motion_cells(r, " / "),
        );
    }
    o.push('\n');
}

fn saturated_cell(s: &StatsSummary) -> String {
    s.saturated_fraction.map_or("—".into(), |x| format!("{:.1} %", 100.0 * x))
}

fn alarms_cell(r: &CampaignRun) -> String {
    r.outcome.summary.alarms.iter().map(|a| a.alarm).collect::<Vec<_>>().join(" ")
}

/// The maximum (or the divergence) and RMS offset cells of the thruster study's tables.
fn offset_cells(r: &CampaignRun) -> String {
    format!("{} | {}", offset_cell(r), cell(r, |s| s.rms_offset_m, 3))
}

/// The time saturated, alarms and limits cells that end the thruster study's rows.
fn saturation_cells(r: &CampaignRun) -> String {
    let saturated = st(r).map_or_else(|| DIVERGED.into(), saturated_cell);
    format!("{saturated} | {} | {}", alarms_cell(r), marks(r))
}

/// A row of the saturation and thruster-loss tables.
fn thruster_row(o: &mut String, r: &CampaignRun) {
    let _ = writeln!(
        o,
        "| {} | {:.0} | {} | {} | {} | {} | {} |",
        r.id,
        r.scenario.environment.heading_deg,
        offset_cells(r),
        cell(r, |s| s.max_heading_error_deg, 2),
        cell_opt(r, |s| s.max_thrust_utilisation, 3),
        cell_opt(r, |s| s.mean_thrust_utilisation, 3),
        saturation_cells(r),
    );
}

/// The thruster study: stage 1, stage 2 and stage 3.
fn thrusters(o: &mut String, th: &Study) {
    let t = thrusters::tuned_obrc();
    let _ = writeln!(
        o,
        "## Beyond the paper: the thrusters\n\nStandby, Tp 7 s, six azimuth thrusters of 600 kN \
         (`controller::default_layout`). Tuned OBRC: Λ = {:?} s⁻², ρ1 ≤ {} s⁻¹, disturbance \
         estimate k_b = {:?} s⁻³ (`studies::thrusters::tuned_obrc`). Saturated: a thruster at ≥ 99 % \
         of its rating.\n\n\
         | run | β (°) | max offset (m) | RMS offset (m) | max heading err (°) | max utilisation | mean utilisation | time saturated | alarms | limits |\n\
         |---|---:|---:|---:|---:|---:|---:|---:|---|---|",
        t.stiffness_weight,
        f(t.rho1_max_per_s, 2),
        t.disturbance_gain_per_s3.unwrap_or_default()
    );
    for r in &th.saturation {
        thruster_row(o, r);
    }
    let _ = writeln!(
        o,
        "\nWorst heading (largest maximum offset of the tuned OBRC): **β = {:.0}°**.\n\n\
         ### One thruster lost (tripped, the controller told), β = {:.0}°\n\n\
         Trip time: the `faults` column of `thrusters/summary.csv` ({LOSS_AT_S:.0} s in a full-length run).\n\n\
         | run | β (°) | max offset (m) | RMS offset (m) | max heading err (°) | max utilisation | mean utilisation | time saturated | alarms | limits |\n\
         |---|---:|---:|---:|---:|---:|---:|---:|---|---|",
        th.worst_heading_deg, th.worst_heading_deg
    );
    for r in &th.loss {
        thruster_row(o, r);
    }
    trip_table(o, &th.loss);
    delay_tables(o, th);
    o.push('\n');
}

/// The offset and heading error of stage 2 before and after the trip.
fn trip_table(o: &mut String, loss: &[CampaignRun]) {
    let _ = writeln!(
        o,
        "\n| run | trip at (s) | max offset before (m) | max offset after (m) | max heading err after (°) |\n|---|---:|---:|---:|---:|"
    );
    for r in loss {
        let t_trip = r.scenario.faults.first().map_or(f64::INFINITY, |f| f.start_s);
        let init = r.scenario.init_s;
        let max_in = |lo: f64, hi: f64, col: SeriesColumn, digits: usize| match st(r) {
            Some(_) => {
                let m = r
                    .outcome
                    .series
                    .iter()
                    .filter(|p| p.t_s >= lo && p.t_s < hi)
                    .map(|p| col(p).abs())
                    .fold(0.0, f64::max);
                format!("{m:.digits$}")
            }
            None => DIVERGED.into(),
        };
        let _ = writeln!(
            o,
            "| {} | {t_trip:.0} | {} | {} | {} |",
            r.id,
            max_in(init, t_trip, |p| p.offset_m, 3),
            max_in(t_trip, f64::INFINITY, |p| p.offset_m, 3),
            max_in(t_trip, f64::INFINITY, |p| p.heading_error_deg, 2),
        );
    }
}

/// Stage 3: the margins, then every run.
fn delay_tables(o: &mut String, th: &Study) {
    let _ = writeln!(
        o,
        "\n### Delay margin, β = {:.0}°\n\nA fixed sensor latency (plant → controller) from t = 0, \
         at the heading with the largest tuned-OBRC offset where both the PID and the tuned OBRC \
         hold {DELAY_MARGIN_OFFSET_M} m without delay. Margin: the largest grid delay that, with \
         every smaller one, keeps the maximum offset below {DELAY_MARGIN_OFFSET_M} m (a diverged \
         run fails); the true margin lies below the first delay that fails.\n\n\
         | law | margin (held) | first failing delay |\n|---|---:|---:|",
        th.delay_heading_deg
    );
    for (case, name) in [
        (Case::Pid, "PID, thrusters"),
        (Case::ObrcTuned, "OBRC tuned, thrusters"),
        (Case::PidNoMonitor, "PID, thrusters, thruster monitor off"),
        (Case::ObrcTunedNoMonitor, "OBRC tuned, thrusters, thruster monitor off"),
        (Case::ObrcPaperTau, "OBRC paper gains, τ direct"),
    ] {
        let (held, fail) = thrusters::delay_margin(&th.delay, case);
        let ms = |x: Option<f64>| x.map_or("—".into(), |v| format!("{v:.0} ms"));
        let _ = writeln!(o, "| {name} | {} | {} |", ms(held), ms(fail));
    }
    let _ = writeln!(
        o,
        "\n| run | delay (ms) | max offset (m) | RMS offset (m) | max utilisation | time saturated | alarms | limits |\n|---|---:|---:|---:|---:|---:|---|---|"
    );
    for r in &th.delay {
        let _ = writeln!(
            o,
            "| {} | {:.0} | {} | {} | {} |",
            r.id,
            r.outcome.summary.sensor_delay_ms,
            offset_cells(r),
            cell_opt(r, |s| s.max_thrust_utilisation, 3),
            saturation_cells(r),
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slow_period_of_a_sinusoid_with_wave_motion() {
        // 500 s slow oscillation in east plus an 8 s "wave" motion of larger frequency.
        let series: Vec<SeriesPoint> = (0..12000)
            .map(|i| {
                let t = i as f64;
                let e = 2.0 * (std::f64::consts::TAU * t / 500.0).sin()
                    + 0.5 * (std::f64::consts::TAU * t / 8.0).sin();
                SeriesPoint {
                    t_s: t,
                    offset_m: 0.0,
                    heading_error_deg: 0.0,
                    path_error_m: 0.0,
                    north_m: 0.01 * (t / 7.0).sin(),
                    east_m: e,
                    alarms: 0,
                    post_failure_utilisation: [f64::NAN; protocol::MAX_GROUPS],
                }
            })
            .collect();
        let p = slow_period_s(&series, 600.0).unwrap();
        assert!((p - 500.0).abs() < 25.0, "{p}");
    }

    /// A run of the thruster study's delay stage whose plant diverges (the paper's OBRC with τ
    /// applied directly, 1 s of sensor delay: it capsizes near t = 100 s), run for real.
    fn diverged_run() -> CampaignRun {
        delayed_run(1_000_000)
    }

    /// The same run with `latency_us` of sensor delay.
    fn delayed_run(latency_us: u64) -> CampaignRun {
        use crate::dp::scenario::{Preset, Scenario};
        let mut s = Scenario::preset(Preset::Standby);
        s.environment.tp_s = 7.0;
        s.duration_s = 700.0;
        s.link.sensor.latency_us = latency_us;
        let o = crate::studies::run::RunOptions {
            scenario: s.clone(),
            db: crate::dp::default_db(),
            out: None,
            record: None,
            output_every_s: 1.0,
            controller: crate::studies::run::ControllerKind::Native,
            plots: false,
            link: crate::studies::run::LinkKind::Inproc,
            clock: crate::engine::clock::Clock::Lockstep,
            criterion: Default::default(),
        };
        let out = crate::studies::run::run(&o).unwrap();
        let outcome =
            crate::studies::shard::CaseResult { summary: out.summary, series: out.series };
        CampaignRun {
            id: RunId::Delay { case: Case::ObrcPaperTau, delay_ms: 1000.0 },
            scenario: s,
            outcome,
        }
    }

    /// A diverged run's statistics are empty and flagged in `summary.csv`, and the report
    /// writes no number from it: each of its statistic cells says "diverged".
    #[test]
    fn a_diverged_run_gives_no_number() {
        let r = diverged_run();
        let sum = &r.outcome.summary;
        assert!(sum.diverged_at_s.is_some() && sum.stats.diverged, "{:?}", sum.problems);
        assert!(sum.stats.max_offset_m.is_nan() && sum.stats.exceedances.is_empty());
        // The report's rows of every table a thruster-study run can be in.
        let mut o = String::new();
        thruster_row(&mut o, &r);
        let row = o.trim_end().to_string();
        let cells: Vec<&str> = row.split('|').map(str::trim).filter(|c| !c.is_empty()).collect();
        // run, heading, then max offset, RMS offset, heading error, max and mean utilisation,
        // time saturated, alarms, limits.
        assert_eq!(cells[2], "diverged at 102 s", "{row}");
        for c in &cells[3..8] {
            assert_eq!(*c, DIVERGED, "{row}");
        }
        assert!(cells[9].starts_with("⚠ diverged at"), "{row}");
        // Heading error, the 6 accelerations, roll, pitch, τ X and Y, τ above installed.
        let motion = motion_cells(&r, " | ");
        let numbers: Vec<&str> =
            motion.split(['|', '/']).map(str::trim).take(12).filter(|c| *c != DIVERGED).collect();
        assert!(numbers.is_empty(), "{motion}");
        // Without the delay the run holds, and the same cells are numbers.
        let held = delayed_run(0);
        let motion = motion_cells(&held, " | ");
        let cells: Vec<&str> = motion.split(['|', '/']).map(str::trim).take(12).collect();
        assert!(cells.iter().all(|c| c.parse::<f64>().is_ok()), "{motion}");
        // summary.csv: the statistics' cells empty, the divergence's time given.
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("summary.csv");
        crate::studies::runner::write_summary_csv(&path, &[&r]).unwrap();
        let csv = std::fs::read_to_string(&path).unwrap();
        let mut lines = csv.lines();
        let head: Vec<&str> = lines.next().unwrap().split(',').collect();
        let row: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
        let at = |name: &str| &row[head.iter().position(|h| *h == name).unwrap()];
        for name in [
            "max_offset_m",
            "rms_offset_m",
            "max_roll_deg",
            "max_point_sway_acc_ms2",
            "max_tau_y_n",
            "max_lf_offset_m",
        ] {
            assert_eq!(at(name), "", "{name} of a diverged run: {csv}");
        }
        assert_eq!(at("diverged_at_s"), "102.15", "{csv}");
    }

    #[test]
    fn argmax_picks_the_heading() {
        assert_eq!(argmax(&[(0.0, 1.0), (90.0, 3.0), (180.0, 2.0)]), 90.0);
    }
}
