//! `hil campaign --preset validation --out DIR`: every run behind docs/VALIDATION.md, its figures,
//! and `DIR/results.md`, the generated tables the report quotes.
//!
//! - `DIR/table4/`: the paper's Table 4 campaign (standby, paper actuation), figures 4–14;
//! - `DIR/table6/`: Table 6 (entry, paper actuation), figures 17–19;
//! - `DIR/thrusters/`: beyond the paper ([`crate::studies::thrusters`]);
//! - `DIR/results.md`: every run's statistics with its topside-limit exceedances marked, the
//!   trends of docs/MODEL.md §6 computed from the runs, the thruster study's tables and delay margins.
//!
//! `results.md` is written from the three campaigns' CSVs ([`crate::studies::run_rows`]), not
//! from the runs in memory: each number in it is a CSV cell or computed from CSV cells, and
//! `--report-only` rewrites it from the CSVs already in DIR without running anything. The runs
//! are lockstep and seeded, so the command reproduces `results.md` byte for byte (the
//! wall-clock times are left out of it for that reason).

use std::fmt::Write as _;

use crate::dp::scenario::{Actuation, Law};
use crate::results::metrics::TopsideLimits;
use crate::results::output::atomic_write;
use crate::studies::paper::{self, PID_TP_S, TABLE4_TP_S};
use crate::studies::run::RunFailure;
use crate::studies::run_id::{Case, Entry, RunId};
use crate::studies::run_rows::{RunRow, find_row, read_rows, rows_file};
use crate::studies::runner::{
    CampaignOptions, CampaignPreset, CampaignRun, HEADINGS_DEG, first_failure, writes_outputs,
};
use crate::studies::thrusters::{self, DELAY_MARGIN_OFFSET_M, LOSS_AT_S};
use crate::studies::{seeds, validation_seeds};

/// Runs the three campaigns and writes `results.md` ([`write_results_md`]). With `--seeds N`
/// each campaign runs over the seeds (`DIR/table4/seed-S/`, …, and each campaign's
/// `per_seed.csv` and `summary.csv` of the spread, [`crate::studies::seeds`]); `results.md` then
/// opens with Tables 4 and 6 over the seeds ([`validation_seeds`]) and goes on with the first
/// seed's runs.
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
    if writes_outputs(opts) {
        write_results_md(opts)?;
    }
    let study_runs =
        studies.into_iter().flat_map(|s| s.saturation.into_iter().chain(s.loss).chain(s.delay));
    Ok(t4.into_iter().chain(t6).chain(study_runs).collect())
}

/// Writes `opts.out/results.md` from the CSVs of the three campaigns under `opts.out`
/// (`--report-only`: with the options the campaign ran with).
pub fn write_results_md(opts: &CampaignOptions) -> Result<(), RunFailure> {
    let md = results_md_from_csvs(opts)?;
    Ok(atomic_write(&opts.out.join("results.md"), md.as_bytes())?)
}

/// `results.md` from the CSVs under `opts.out`: each campaign's `per_seed.csv` with `--seeds`,
/// its `summary.csv` without. The seeds the CSVs hold must be those `opts` names.
pub fn results_md_from_csvs(opts: &CampaignOptions) -> Result<String, RunFailure> {
    let list = seeds::seed_list(opts);
    let want = list.clone().unwrap_or_else(|| vec![opts.seed]);
    let read = |dir: &str| -> Result<Vec<RunRow>, RunFailure> {
        let path = rows_file(&opts.out.join(dir), list.is_some());
        let rows = read_rows(&path)?;
        let mut have: Vec<u64> = rows.iter().map(|r| r.seed).collect();
        have.dedup();
        if have != want {
            let what = format!("holds seeds {have:?}, the report is of seeds {want:?}");
            return Err(RunFailure::Table { path, line: 0, what });
        }
        Ok(rows)
    };
    let (t4, t6, th) = (read("table4")?, read("table6")?, read("thrusters")?);
    let mut over_seeds = String::new();
    if let Some(list) = &list {
        validation_seeds::section(&mut over_seeds, list, &t4, &t6);
    }
    // The per-run tables are the first seed's.
    let first = |rows: &[RunRow]| -> Vec<RunRow> {
        rows.iter().filter(|r| r.seed == opts.seed).cloned().collect()
    };
    let th = ThrusterRows::of(&first(&th));
    Ok(results_md(opts, &first(&t4), &first(&t6), &th, &over_seeds))
}

/// The thruster study's runs of one seed, by stage, in the order the study ran them.
struct ThrusterRows {
    saturation: Vec<RunRow>,
    loss: Vec<RunRow>,
    delay: Vec<RunRow>,
}

impl ThrusterRows {
    fn of(rows: &[RunRow]) -> ThrusterRows {
        let pick = |ids: Vec<RunId>| -> Vec<RunRow> {
            ids.into_iter().filter_map(|id| find_row(rows, id).cloned()).collect()
        };
        let saturation = thrusters::SATURATION_CASES
            .iter()
            .flat_map(|&case| {
                HEADINGS_DEG.iter().map(move |&b| RunId::Saturation { case, heading_deg: b })
            })
            .collect();
        let loss = thrusters::LOSS_CASES
            .iter()
            .flat_map(|&case| {
                (1..=thrusters::THRUSTERS).map(move |k| RunId::Loss { case, thruster: k })
            })
            .collect();
        let delay = thrusters::DELAY_CASES
            .iter()
            .flat_map(|&case| {
                thrusters::DELAYS_MS.iter().map(move |&ms| RunId::Delay { case, delay_ms: ms })
            })
            .collect();
        ThrusterRows { saturation: pick(saturation), loss: pick(loss), delay: pick(delay) }
    }

    /// The heading of stage 2 (deg), the worst of stage 1.
    fn worst_heading_deg(&self) -> f64 {
        self.loss.first().map_or(f64::NAN, |r| r.heading_deg)
    }

    /// The heading of stage 3 (deg).
    fn delay_heading_deg(&self) -> f64 {
        self.delay.first().map_or(f64::NAN, |r| r.heading_deg)
    }

    /// The delay margin of `case` ([`thrusters::margin`]; a diverged run fails).
    fn delay_margin(&self, case: Case) -> (Option<f64>, Option<f64>) {
        let points = thrusters::DELAYS_MS
            .iter()
            .filter_map(|&ms| self.delay.iter().find(|r| r.is(RunId::Delay { case, delay_ms: ms })))
            .map(|r| {
                let held = if r.diverged() { f64::INFINITY } else { r.value("max_offset_m") };
                (r.sensor_delay_ms, held)
            })
            .collect();
        thrusters::margin(points)
    }
}

/// The row `r` when its plant did not diverge: a diverged run's statistics are empty, and the
/// report writes no number from it (its cells say "diverged"; the trends leave it out).
fn st(r: &RunRow) -> Option<&RunRow> {
    (!r.diverged()).then_some(r)
}

/// The cell of column `name` of `r` times `scale`, with `digits` decimals; "diverged", or "—"
/// when the run has no such statistic.
fn cell_scaled(r: &RunRow, name: &str, scale: f64, digits: usize) -> String {
    st(r).map_or_else(|| DIVERGED.into(), |r| f(r.get(name).map(|v| v * scale), digits))
}

/// [`cell_scaled`] unscaled.
fn cell(r: &RunRow, name: &str, digits: usize) -> String {
    cell_scaled(r, name, 1.0, digits)
}

/// The cell of a diverged run's statistic.
const DIVERGED: &str = "diverged";

/// `⚠ what` for a run over a topside limit, empty otherwise.
fn marks(r: &RunRow) -> String {
    let mut e = st(r).map_or_else(Vec::new, |r| r.exceedances.clone());
    if let Some(t) = r.diverged_at_s {
        e.insert(0, format!("diverged at {t:.1} s"));
    }
    if e.is_empty() { String::new() } else { format!("⚠ {}", e.join("; ")) }
}

/// The maximum offset, or the divergence when the plant diverged (the statistics then cover only
/// the time before it, none if that was in the initialisation).
fn offset_cell(r: &RunRow) -> String {
    match r.diverged_at_s {
        Some(t) => format!("diverged at {t:.0} s"),
        None => cell(r, "max_offset_m", 3),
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

/// `results.md` of the runs of one seed (`t4`, `t6`, `th`), after `over_seeds` (the tables
/// over several seeds, or nothing).
fn results_md(
    opts: &CampaignOptions,
    t4: &[RunRow],
    t6: &[RunRow],
    th: &ThrusterRows,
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
         into DIR, this file's folder ({seeds}{}), from the CSVs beside it (`--report-only` rewrites \
         it from them). Do not edit: rerun the command. Lockstep and seeded, so a rerun gives the same \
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
    // Over several seeds the trends are tested against their spread (in `over_seeds`); one
    // seed's orderings are shown only when there is nothing better.
    if over_seeds.is_empty() {
        trends(&mut o, t4, t6);
    }
    table6(&mut o, t6);
    thrusters(&mut o, th);
    let all: Vec<&RunRow> =
        t4.iter().chain(t6).chain(&th.saturation).chain(&th.loss).chain(&th.delay).collect();
    let over: Vec<&&RunRow> =
        all.iter().filter(|r| st(r).is_none_or(|r| !r.exceedances.is_empty())).collect();
    let _ = writeln!(
        o,
        "## Topside limit exceedances\n\n{} of {} runs exceed a limit.\n",
        over.len(),
        all.len()
    );
    if !over.is_empty() {
        let _ = writeln!(o, "| run | exceedance |\n|---|---|");
        for r in over {
            let _ = writeln!(o, "| {} | {} |", r.run, marks(r).trim_start_matches("⚠ "));
        }
        o.push('\n');
    }
    o
}

/// The OBRC and the PID run of Table 4 at heading `b` and the PID's period.
fn obrc_and_pid(t4: &[RunRow], b: f64) -> Option<(&RunRow, &RunRow)> {
    let at = |law: Law| find_row(t4, RunId::Standby { law, heading_deg: b, tp_s: PID_TP_S });
    Some((at(Law::Obrc)?, at(Law::Pid)?))
}

/// The last cells of a Table 4 or 6 row: maximum heading error, the three accelerations
/// (separated by `acc_sep`), roll, pitch and the limit marks.
fn motion_cells(r: &RunRow, acc_sep: &str) -> String {
    format!(
        "{} | {}{acc_sep}{}{acc_sep}{} | {} / {} / {} | {} | {} | {} / {} | {} | {}",
        cell(r, "max_heading_error_deg", 3),
        cell(r, "max_surge_acc_ms2", 3),
        cell(r, "max_sway_acc_ms2", 3),
        cell(r, "max_heave_acc_ms2", 3),
        cell(r, "max_point_surge_acc_ms2", 3),
        cell(r, "max_point_sway_acc_ms2", 3),
        cell(r, "max_point_heave_acc_ms2", 3),
        cell(r, "max_roll_deg", 2),
        cell(r, "max_pitch_deg", 2),
        cell_scaled(r, "max_tau_x_n", 1e-6, 1),
        cell_scaled(r, "max_tau_y_n", 1e-6, 1),
        cell_scaled(r, "tau_above_installed_fraction", 100.0, 1),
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

fn table4(o: &mut String, t4: &[RunRow]) {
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
            r.run,
            r.heading_deg,
            r.tp_s,
            cell(r, "max_offset_m", 3),
            cell(r, "rms_offset_m", 3),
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
        let ratio = match (st(a), st(p)) {
            (Some(a), Some(p)) => f(Some(p.value("rms_offset_m") / a.value("rms_offset_m")), 1),
            _ => DIVERGED.into(),
        };
        let slow = |r: &RunRow| cell(r, "slow_period_s", 0);
        let _ = writeln!(
            o,
            "| {b:.0} | {} / {} | {} / {} | {ratio} | {} | {} |",
            cell(a, "max_offset_m", 3),
            cell(a, "rms_offset_m", 3),
            cell(p, "max_offset_m", 3),
            cell(p, "rms_offset_m", 3),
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

/// (heading, `pick`) of Table 4's OBRC runs at peak period `tp_s`, over the headings.
fn by_heading(t4: &[RunRow], tp_s: f64, pick: &str) -> Vec<(f64, f64)> {
    HEADINGS_DEG
        .iter()
        .filter_map(|&b| find_row(t4, RunId::Standby { law: Law::Obrc, heading_deg: b, tp_s }))
        .filter_map(|r| st(r).map(|r| (r.heading_deg, r.value(pick))))
        .collect()
}

/// The largest `pick` over the headings, at each peak period of Table 4.
fn per_tp_max(t4: &[RunRow], pick: &str) -> Vec<f64> {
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
fn trends(o: &mut String, t4: &[RunRow], t6: &[RunRow]) {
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
        "max_surge_acc_ms2",
        &[0.0],
    );
    heading_of_max(
        o,
        t4,
        "sway acceleration largest in beam seas (90°)",
        "max_sway_acc_ms2",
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
fn heading_of_max(o: &mut String, t4: &[RunRow], trend: &str, pick: &str, want: &[f64]) {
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
fn motion_trends(o: &mut String, t4: &[RunRow]) {
    let heave = per_tp_max(t4, "max_heave_acc_ms2");
    let _ = writeln!(
        o,
        "| heave acceleration grows with Tp, about 0.8 m/s² at Tp 10 s | max over headings at Tp 5…10 s: {} m/s² | {} |",
        list2(&heave),
        grows(&heave)
    );
    let roll10 = by_heading(t4, 10.0, "max_roll_deg");
    let roll_beam: Vec<String> = TABLE4_TP_S
        .iter()
        .map(|&tp| {
            let r = by_heading(t4, tp, "max_roll_deg");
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
    let pitch10 = by_heading(t4, 10.0, "max_pitch_deg");
    let pitch_max = per_tp_max(t4, "max_pitch_deg");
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
fn offset_trends(o: &mut String, t4: &[RunRow]) {
    let want = [90.0, 135.0, 45.0, 0.0, 180.0];
    let mut same = 0;
    let mut ranks = Vec::new();
    for &tp in &TABLE4_TP_S {
        let mut v = by_heading(t4, tp, "max_offset_m");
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
        .filter(|&&tp| argmax(&by_heading(t4, tp, "max_offset_m")) == 90.0)
        .count();
    let _ = writeln!(
        o,
        "| offset radius largest in beam seas, then bow quartering (135°), stern quartering (45°), following, head: 90 > 135 > 45 > 0 > 180 | {} | order exact at {same} of 6 periods; beam largest at {top_beam} of 6 |",
        ranks.join("; ")
    );
    let offset = per_tp_max(t4, "max_offset_m");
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
            Some((b, st(p)?.value("rms_offset_m") / st(a)?.value("rms_offset_m")))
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
fn entry_trends(o: &mut String, t6: &[RunRow], entry: Entry) {
    let tag = entry.tag();
    let rs: Vec<&RunRow> = HEADINGS_DEG
        .iter()
        .filter_map(|&b| find_row(t6, RunId::Entry { entry, law: Law::Obrc, heading_deg: b }))
        .filter(|r| st(r).is_some())
        .collect();
    let per = |name: &str| -> Vec<(f64, f64)> {
        rs.iter().map(|r| (r.heading_deg, r.value(name))).collect()
    };
    let means = per("moving_path_error_mean_m");
    let ok45 = means.iter().any(|p| p.0 == 45.0 && p.1 > 0.0);
    let ok135 = means.iter().any(|p| p.0 == 135.0 && p.1 < 0.0);
    let _ = writeln!(
        o,
        "| {tag} entry: surge path error oscillates about 0 at 0/90/180°, settles positive at 45°, negative at 135° | mean path error while moving (m): {} | 45° positive: {}; 135° negative: {} |",
        fmt_h(&means, 3),
        yes_no(ok45),
        yes_no(ok135)
    );
    let off = per("max_offset_m");
    let hdg = per("max_heading_error_deg");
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

fn table6(o: &mut String, t6: &[RunRow]) {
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
        let moving = format!(
            "{} / {}",
            cell(r, "moving_path_error_mean_m", 3),
            cell(r, "moving_path_error_sd_m", 3)
        );
        let _ = writeln!(
            o,
            "| {} | {:.0} | {} | {} | {} | {} | {} | {moving} | {} |",
            r.run,
            r.heading_deg,
            cell(r, "max_offset_m", 3),
            cell(r, "rms_offset_m", 3),
            cell(r, "max_path_error_m", 3),
            cell(r, "rms_path_error_m", 3),
            cell(r, "max_model_path_error_m", 3),
            motion_cells(r, " / "),
        );
    }
    o.push('\n');
}

fn saturated_cell(r: &RunRow) -> String {
    r.get("saturated_fraction").map_or("—".into(), |x| format!("{:.1} %", 100.0 * x))
}

fn alarms_cell(r: &RunRow) -> String {
    r.alarms.join(" ")
}

/// The maximum (or the divergence) and RMS offset cells of the thruster study's tables.
fn offset_cells(r: &RunRow) -> String {
    format!("{} | {}", offset_cell(r), cell(r, "rms_offset_m", 3))
}

/// The time saturated, alarms and limits cells that end the thruster study's rows.
fn saturation_cells(r: &RunRow) -> String {
    let saturated = st(r).map_or_else(|| DIVERGED.into(), saturated_cell);
    format!("{saturated} | {} | {}", alarms_cell(r), marks(r))
}

/// A row of the saturation and thruster-loss tables.
fn thruster_row(o: &mut String, r: &RunRow) {
    let _ = writeln!(
        o,
        "| {} | {:.0} | {} | {} | {} | {} | {} |",
        r.run,
        r.heading_deg,
        offset_cells(r),
        cell(r, "max_heading_error_deg", 2),
        cell(r, "max_thrust_utilisation", 3),
        cell(r, "mean_thrust_utilisation", 3),
        saturation_cells(r),
    );
}

/// The thruster study: stage 1, stage 2 and stage 3.
fn thrusters(o: &mut String, th: &ThrusterRows) {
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
        th.worst_heading_deg(),
        th.worst_heading_deg()
    );
    for r in &th.loss {
        thruster_row(o, r);
    }
    trip_table(o, &th.loss);
    delay_tables(o, th);
    o.push('\n');
}

/// The offset and heading error of stage 2 before and after the trip.
fn trip_table(o: &mut String, loss: &[RunRow]) {
    let _ = writeln!(
        o,
        "\n| run | trip at (s) | max offset before (m) | max offset after (m) | max heading err after (°) |\n|---|---:|---:|---:|---:|"
    );
    for r in loss {
        let _ = writeln!(
            o,
            "| {} | {} | {} | {} | {} |",
            r.run,
            f(r.get("fault_at_s"), 0),
            cell(r, "max_offset_before_fault_m", 3),
            cell(r, "max_offset_after_fault_m", 3),
            cell(r, "max_heading_error_after_fault_deg", 2),
        );
    }
}

/// Stage 3: the margins, then every run.
fn delay_tables(o: &mut String, th: &ThrusterRows) {
    let _ = writeln!(
        o,
        "\n### Delay margin, β = {:.0}°\n\nA fixed sensor latency (plant → controller) from t = 0, \
         at the heading with the largest tuned-OBRC offset where both the PID and the tuned OBRC \
         hold {DELAY_MARGIN_OFFSET_M} m without delay. Margin: the largest grid delay that, with \
         every smaller one, keeps the maximum offset below {DELAY_MARGIN_OFFSET_M} m (a diverged \
         run fails); the true margin lies below the first delay that fails.\n\n\
         | law | margin (held) | first failing delay |\n|---|---:|---:|",
        th.delay_heading_deg()
    );
    for (case, name) in [
        (Case::Pid, "PID, thrusters"),
        (Case::ObrcTuned, "OBRC tuned, thrusters"),
        (Case::PidNoMonitor, "PID, thrusters, thruster monitor off"),
        (Case::ObrcTunedNoMonitor, "OBRC tuned, thrusters, thruster monitor off"),
        (Case::ObrcPaperTau, "OBRC paper gains, τ direct"),
    ] {
        let (held, fail) = th.delay_margin(case);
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
            r.run,
            r.sensor_delay_ms,
            offset_cells(r),
            cell(r, "max_thrust_utilisation", 3),
            saturation_cells(r),
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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

    /// `runs`' rows of `summary.csv`, written and read back as the report reads them.
    fn rows(runs: &[&CampaignRun]) -> Vec<RunRow> {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("summary.csv");
        crate::studies::runner::write_summary_csv(&path, runs).unwrap();
        read_rows(&path).unwrap()
    }

    /// A diverged run's statistics are empty and flagged in `summary.csv`, and the report
    /// written from it gives no number from it: each of its statistic cells says "diverged".
    #[test]
    fn a_diverged_run_gives_no_number() {
        let run = diverged_run();
        let sum = &run.outcome.summary;
        assert!(sum.diverged_at_s.is_some() && sum.stats.diverged, "{:?}", sum.problems);
        assert!(sum.stats.max_offset_m.is_nan() && sum.stats.exceedances.is_empty());
        let held_run = delayed_run(0);
        let both = rows(&[&run, &held_run]);
        let (r, held) = (&both[0], &both[1]);
        // The report's rows of every table a thruster-study run can be in.
        let mut o = String::new();
        thruster_row(&mut o, r);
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
        let motion = motion_cells(r, " | ");
        let numbers: Vec<&str> =
            motion.split(['|', '/']).map(str::trim).take(12).filter(|c| *c != DIVERGED).collect();
        assert!(numbers.is_empty(), "{motion}");
        // Without the delay the run holds, and the same cells are numbers.
        let motion = motion_cells(held, " | ");
        let cells: Vec<&str> = motion.split(['|', '/']).map(str::trim).take(12).collect();
        assert!(cells.iter().all(|c| c.parse::<f64>().is_ok()), "{motion}");
        // summary.csv: the statistics' cells empty, the divergence's time given.
        for name in [
            "max_offset_m",
            "rms_offset_m",
            "max_roll_deg",
            "max_point_sway_acc_ms2",
            "max_tau_y_n",
            "max_lf_offset_m",
        ] {
            assert_eq!(r.get(name), None, "{name} of a diverged run: {r:?}");
            assert!(held.get(name).is_some(), "{name} of a run that held: {held:?}");
        }
        // 100 s of statistics are too short for a slow period: none either way.
        assert_eq!((r.get("slow_period_s"), held.get("slow_period_s")), (None, None));
        assert_eq!(r.diverged_at_s, Some(102.15), "{r:?}");
    }

    #[test]
    fn argmax_picks_the_heading() {
        assert_eq!(argmax(&[(0.0, 1.0), (90.0, 3.0), (180.0, 2.0)]), 90.0);
    }
}
