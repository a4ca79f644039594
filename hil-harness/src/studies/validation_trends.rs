//! The point-by-point comparison with the paper's trends (docs/VALIDATION.md, rows 1–9) over the
//! seeds of `hil campaign --preset validation --seeds N`: each claim of the paper tested against
//! the spread of our runs, with one of three verdicts ([`Verdict`]).
//!
//! The tests (`crate::results::spread`):
//! - an ordering ("A is larger than B", "largest at 90°") compares means: it holds or fails
//!   when the means differ by more than twice the standard error of their difference;
//! - a value the paper reports ("about 0.8 m/s²", "below 0.1 g", "about 200 s") is one
//!   realisation: it agrees when it lies within our mean ± 2 sample standard deviations;
//! - a growth with the peak period holds when Tp 10 s exceeds Tp 5 s and no step between
//!   neighbouring periods falls, each beyond the spread, and fails when a step falls;
//! - the paper's sharp rise of beam-sea roll at Tp 9–10 s holds when the rise from Tp 8 to 10 s
//!   exceeds the rise from 6 to 8 s by more than twice the standard error of that difference.
//!
//! Anything else, and every claim on a case with a diverged seed, is "not resolved".

use std::fmt::Write as _;

use crate::dp::scenario::Law;
use crate::results::spread::{Spread, Verdict, about, below, greater};
use crate::studies::paper::{PID_TP_S, TABLE4_TP_S};
use crate::studies::run_id::{Entry, RunId};
use crate::studies::run_rows::{RunRow, spread};
use crate::studies::runner::HEADINGS_DEG;

fn standby(heading_deg: f64, tp_s: f64) -> RunId {
    RunId::Standby { law: Law::Obrc, heading_deg, tp_s }
}

/// `mean ± sd` with `d` decimals.
fn pm(sp: &Spread, d: usize) -> String {
    if sp.mean.is_finite() && sp.std.is_finite() {
        format!("{:.d$} ± {:.d$}", sp.mean, sp.std)
    } else {
        "diverged or one seed".into()
    }
}

/// The verdict of a claim tested at several cases (`(label, verdict)`): one word when they all
/// agree, else each verdict with the cases it holds at.
fn tally(v: &[(String, Verdict)]) -> String {
    let all = |w: Verdict| v.iter().all(|p| p.1 == w);
    for w in [Verdict::Agrees, Verdict::Differs, Verdict::NotResolved] {
        if all(w) {
            return format!("**{}**", w.word());
        }
    }
    [Verdict::Agrees, Verdict::Differs, Verdict::NotResolved]
        .iter()
        .filter_map(|&w| {
            let at: Vec<&str> = v.iter().filter(|p| p.1 == w).map(|p| p.0.as_str()).collect();
            (!at.is_empty()).then(|| format!("{} at {}", w.word(), at.join(", ")))
        })
        .collect::<Vec<_>>()
        .join("; ")
}

/// "The largest value over `by` (heading, spread) is at one of `want`": when the heading of
/// the largest mean is one of `want`, it must exceed the largest of the others; when it is not,
/// it must exceed the largest of `want` for the claim to fail.
fn largest_at(by: &[(f64, Spread)], want: &[f64]) -> Verdict {
    let best = |keep: &dyn Fn(f64) -> bool| {
        by.iter().filter(|p| keep(p.0)).max_by(|a, b| a.1.mean.total_cmp(&b.1.mean))
    };
    let (Some(inside), Some(outside)) =
        (best(&|b| want.contains(&b)), best(&|b| !want.contains(&b)))
    else {
        return Verdict::NotResolved;
    };
    if by.iter().any(|p| !p.1.mean.is_finite()) {
        return Verdict::NotResolved;
    }
    if inside.1.mean >= outside.1.mean {
        greater(&inside.1, &outside.1)
    } else {
        match greater(&outside.1, &inside.1) {
            Verdict::Agrees => Verdict::Differs,
            _ => Verdict::NotResolved,
        }
    }
}

/// `(heading, spread of name)` of Table 4's OBRC runs at `tp_s`.
fn by_heading(t4: &[RunRow], tp_s: f64, name: &str) -> Vec<(f64, Spread)> {
    HEADINGS_DEG.iter().map(|&b| (b, spread(t4, standby(b, tp_s), name))).collect()
}

/// The heading of the largest mean and its value, e.g. `90° 1.17 ± 0.05`.
fn top(by: &[(f64, Spread)], d: usize) -> String {
    by.iter()
        .max_by(|a, b| a.1.mean.total_cmp(&b.1.mean))
        .map_or("—".into(), |p| format!("{:.0}° {}", p.0, pm(&p.1, d)))
}

/// A row: "largest at `want`" at every peak period.
fn largest_row(o: &mut String, t4: &[RunRow], n: &str, claim: &str, name: &str, want: &[f64]) {
    let mut ours = Vec::new();
    let mut v = Vec::new();
    for &tp in &TABLE4_TP_S {
        let by = by_heading(t4, tp, name);
        ours.push(format!("Tp {tp:.0}: {}", top(&by, 3)));
        v.push((format!("Tp {tp:.0}"), largest_at(&by, want)));
    }
    row(o, n, claim, "largest mean over the headings", &ours.join("; "), &tally(&v));
}

fn row(o: &mut String, n: &str, claim: &str, test: &str, ours: &str, verdict: &str) {
    let _ = writeln!(o, "| {n} | {claim} | {test} | {ours} | {verdict} |");
}

/// "Grows with Tp" of `name` at heading `b`.
fn grows(t4: &[RunRow], b: f64, name: &str) -> Verdict {
    let s: Vec<Spread> = TABLE4_TP_S.iter().map(|&tp| spread(t4, standby(b, tp), name)).collect();
    if s.windows(2).any(|w| greater(&w[0], &w[1]) == Verdict::Agrees) {
        return Verdict::Differs;
    }
    match (s.first(), s.last()) {
        (Some(a), Some(z)) => greater(z, a),
        _ => Verdict::NotResolved,
    }
}

/// A row: `name` grows with Tp at each heading but the symmetric ones where it is zero.
fn grows_row(o: &mut String, t4: &[RunRow], n: &str, claim: &str, name: &str, d: usize) {
    let mut ours = Vec::new();
    let mut v = Vec::new();
    for &b in &HEADINGS_DEG {
        let first = spread(t4, standby(b, TABLE4_TP_S[0]), name);
        let last = spread(t4, standby(b, TABLE4_TP_S[TABLE4_TP_S.len() - 1]), name);
        ours.push(format!("{b:.0}°: {} → {}", pm(&first, d), pm(&last, d)));
        v.push((format!("{b:.0}°"), grows(t4, b, name)));
    }
    let test = "Tp 10 s above Tp 5 s, no step down between neighbouring periods";
    row(o, n, claim, test, &format!("Tp 5 → 10 s, {}", ours.join("; ")), &tally(&v));
}

/// A row: the paper's value `paper` of one realisation against ours at `id`.
#[allow(clippy::too_many_arguments)]
fn value_row(
    o: &mut String,
    n: &str,
    claim: &str,
    rows: &[RunRow],
    id: RunId,
    name: &str,
    paper: f64,
    d: usize,
) {
    let sp = spread(rows, id, name);
    let test = format!("{paper} within mean ± 2 sd");
    row(
        o,
        n,
        claim,
        &test,
        &format!("{id}: {}", pm(&sp, d)),
        &tally(&[(id.to_string(), about(&sp, paper))]),
    );
}

/// The section.
pub fn section(o: &mut String, t4: &[RunRow], t6: &[RunRow]) {
    let _ = writeln!(
        o,
        "### The paper's trends against the runs, over the seeds\n\n\
         Each claim of the paper (docs/VALIDATION.md numbers them 1–9) tested against the spread \
         over the seeds (OBRC unless named). An ordering holds or fails when the means differ by \
         more than twice the standard error of the difference; a value the paper reports, one \
         realisation, agrees when it lies within our mean ± 2 sample standard deviations; \
         otherwise the runs do not resolve it (`hil_harness::studies::validation_trends`). \
         \"ours\": mean ± sample standard deviation over the seeds.\n\n\
         | # | the paper | test | ours | verdict |\n|---|---|---|---|---|"
    );
    pid_rows(o, t4);
    largest_row(
        o,
        t4,
        "2",
        "surge acceleration largest in following seas (0°)",
        "max_surge_acc_ms2",
        &[0.0],
    );
    largest_row(
        o,
        t4,
        "3",
        "sway acceleration largest in beam seas (90°)",
        "max_sway_acc_ms2",
        &[90.0],
    );
    below_row(o, t4);
    grows_row(o, t4, "4", "heave acceleration grows with Tp", "max_heave_acc_ms2", 3);
    heave_value_row(o, t4);
    roll_rows(o, t4);
    grows_row(o, t4, "6", "pitch grows with Tp", "max_pitch_deg", 2);
    largest_row(
        o,
        t4,
        "6",
        "pitch largest in the quartering seas (45°, 135°)",
        "max_pitch_deg",
        &[45.0, 135.0],
    );
    pair_row(o, t4, "6", "pitch: 45° above 135°", "max_pitch_deg", 45.0, 135.0, 2);
    value_row(
        o,
        "6",
        "pitch 1.9° at 45°, Tp 10 s",
        t4,
        standby(45.0, 10.0),
        "max_pitch_deg",
        1.9,
        2,
    );
    value_row(
        o,
        "6",
        "pitch 1.6° at 135°, Tp 10 s",
        t4,
        standby(135.0, 10.0),
        "max_pitch_deg",
        1.6,
        2,
    );
    grows_row(o, t4, "7", "offset radius grows with Tp", "max_offset_m", 3);
    largest_row(o, t4, "7", "offset radius largest in beam seas (90°)", "max_offset_m", &[90.0]);
    offset_order_row(o, t4);
    for entry in Entry::ALL {
        entry_rows(o, t6, entry);
    }
    o.push('\n');
}

/// Row 1: the PID's slow oscillation and the OBRC closer than the PID.
fn pid_rows(o: &mut String, t4: &[RunRow]) {
    let pid = |b: f64| RunId::Standby { law: Law::Pid, heading_deg: b, tp_s: PID_TP_S };
    let (mut ours, mut v) = (Vec::new(), Vec::new());
    for &b in &HEADINGS_DEG {
        let sp = spread(t4, pid(b), "slow_period_s");
        ours.push(format!("{b:.0}°: {}", pm(&sp, 0)));
        v.push((format!("{b:.0}°"), about(&sp, 200.0)));
    }
    row(
        o,
        "1",
        "PID: slow oscillation, period about 200 s (Tp 7 s)",
        "200 within mean ± 2 sd",
        &format!("slow period (s), {}", ours.join("; ")),
        &tally(&v),
    );
    let (mut ours, mut v) = (Vec::new(), Vec::new());
    for &b in &HEADINGS_DEG {
        let (a, p) =
            (spread(t4, standby(b, PID_TP_S), "rms_offset_m"), spread(t4, pid(b), "rms_offset_m"));
        ours.push(format!("{b:.0}°: {} against {}", pm(&a, 3), pm(&p, 3)));
        v.push((format!("{b:.0}°"), greater(&p, &a)));
    }
    row(
        o,
        "1",
        "OBRC holds the barge closer than the PID (Tp 7 s)",
        "PID RMS offset above the OBRC's",
        &format!("RMS offset (m), OBRC against PID, {}", ours.join("; ")),
        &tally(&v),
    );
}

/// Row 3: beam-sea sway acceleration (at the CoG, as the paper's figure) below 0.1 g.
fn below_row(o: &mut String, t4: &[RunRow]) {
    let g01 = 0.1 * 9.80665;
    let (mut ours, mut v) = (Vec::new(), Vec::new());
    for &tp in &TABLE4_TP_S {
        let sp = spread(t4, standby(90.0, tp), "max_sway_acc_ms2");
        ours.push(format!("Tp {tp:.0}: {}", pm(&sp, 3)));
        v.push((format!("Tp {tp:.0}"), below(&sp, g01)));
    }
    row(
        o,
        "3",
        "beam-sea sway acceleration below 0.1 g (at the CoG)",
        &format!("mean + 2 sd below {g01:.3} m/s²"),
        &ours.join("; "),
        &tally(&v),
    );
}

/// Row 4: about 0.8 m/s² at Tp 10 s, at our heading of the largest mean.
fn heave_value_row(o: &mut String, t4: &[RunRow]) {
    let by = by_heading(t4, 10.0, "max_heave_acc_ms2");
    let b = by.iter().max_by(|a, b| a.1.mean.total_cmp(&b.1.mean)).map_or(90.0, |p| p.0);
    value_row(
        o,
        "4",
        "heave acceleration about 0.8 m/s² at Tp 10 s (at our heading of the largest)",
        t4,
        standby(b, 10.0),
        "max_heave_acc_ms2",
        0.8,
        3,
    );
}

/// A row: `a` above `b` (headings) at every peak period.
#[allow(clippy::too_many_arguments)]
fn pair_row(
    o: &mut String,
    t4: &[RunRow],
    n: &str,
    claim: &str,
    name: &str,
    a: f64,
    b: f64,
    d: usize,
) {
    let (mut ours, mut v) = (Vec::new(), Vec::new());
    for &tp in &TABLE4_TP_S {
        let (sa, sb) = (spread(t4, standby(a, tp), name), spread(t4, standby(b, tp), name));
        ours.push(format!("Tp {tp:.0}: {} against {}", pm(&sa, d), pm(&sb, d)));
        v.push((format!("Tp {tp:.0}"), greater(&sa, &sb)));
    }
    row(o, n, claim, &format!("{a:.0}° mean above {b:.0}°"), &ours.join("; "), &tally(&v));
}

/// Row 5: roll.
fn roll_rows(o: &mut String, t4: &[RunRow]) {
    let beam: Vec<Spread> =
        TABLE4_TP_S.iter().map(|&tp| spread(t4, standby(90.0, tp), "max_roll_deg")).collect();
    let at = |tp: f64| TABLE4_TP_S.iter().position(|&t| t == tp).map(|i| beam[i]);
    let ours = TABLE4_TP_S
        .iter()
        .zip(&beam)
        .map(|(tp, s)| format!("Tp {tp:.0}: {}", pm(s, 2)))
        .collect::<Vec<_>>()
        .join("; ");
    let verdict = match (at(6.0), at(8.0), at(10.0)) {
        (Some(a), Some(b), Some(c)) if [a, b, c].iter().all(|s| s.std.is_finite()) => {
            // (c − b) − (b − a) against its standard error, the three runs independent.
            let curve = (c.mean - b.mean) - (b.mean - a.mean);
            let se = (c.standard_error().powi(2)
                + 4.0 * b.standard_error().powi(2)
                + a.standard_error().powi(2))
            .sqrt();
            let w = if curve > 2.0 * se { Verdict::Agrees } else { Verdict::NotResolved };
            format!(
                "{} (rise 8 → 10 s minus rise 6 → 8 s: {curve:.2} ± {se:.2}°)",
                tally(&[(String::new(), w)])
            )
        }
        _ => tally(&[(String::new(), Verdict::NotResolved)]),
    };
    row(
        o,
        "5",
        "beam-sea roll flat to Tp 8 s, then sharply up at Tp 9–10 s",
        "rise 8 → 10 s beyond the rise 6 → 8 s, by 2 standard errors",
        &format!("roll at 90° (°), {ours}"),
        &verdict,
    );
    pair_row(
        o,
        t4,
        "5",
        "roll: stern quartering (45°) above bow quartering (135°)",
        "max_roll_deg",
        45.0,
        135.0,
        2,
    );
    largest_row(o, t4, "5", "roll largest in stern quartering seas (45°)", "max_roll_deg", &[45.0]);
}

/// Row 7: the paper's order of the offsets, 90 > 135 > 45 > 0, 180, each neighbouring pair.
fn offset_order_row(o: &mut String, t4: &[RunRow]) {
    let order = [90.0, 135.0, 45.0, 0.0];
    let mut v = Vec::new();
    let mut ours = Vec::new();
    for &tp in &TABLE4_TP_S {
        let s = |b: f64| spread(t4, standby(b, tp), "max_offset_m");
        let steps: Vec<Verdict> = order.windows(2).map(|w| greater(&s(w[0]), &s(w[1]))).collect();
        let w = if steps.contains(&Verdict::Differs) {
            Verdict::Differs
        } else if steps.iter().all(|x| *x == Verdict::Agrees) {
            Verdict::Agrees
        } else {
            Verdict::NotResolved
        };
        ours.push(format!(
            "Tp {tp:.0}: {}",
            order
                .iter()
                .map(|&b| format!("{b:.0}° {:.3}", s(b).mean))
                .collect::<Vec<_>>()
                .join(", ")
        ));
        v.push((format!("Tp {tp:.0}"), w));
    }
    row(
        o,
        "7",
        "offset radius in the order 90° > 135° > 45° > 0° (≈ 180°)",
        "each neighbouring pair of the order",
        &ours.join("; "),
        &tally(&v),
    );
}

/// Rows 8 and 9: one entry.
fn entry_rows(o: &mut String, t6: &[RunRow], entry: Entry) {
    let id = |b: f64| RunId::Entry { entry, law: Law::Obrc, heading_deg: b };
    let tag = entry.tag();
    let s = |b: f64, name: &str| spread(t6, id(b), name);
    let (mut ours, mut v) = (Vec::new(), Vec::new());
    for (b, want) in [(0.0, "0"), (45.0, "+"), (90.0, "0"), (135.0, "−"), (180.0, "0")] {
        let sp = s(b, "moving_path_error_mean_m");
        ours.push(format!("{b:.0}°: {}", pm(&sp, 3)));
        let w = match want {
            "0" => about(&sp, 0.0),
            "+" => below(&Spread { mean: -sp.mean, ..sp }, 0.0),
            _ => below(&sp, 0.0),
        };
        v.push((format!("{b:.0}° ({want})"), w));
    }
    row(
        o,
        "8",
        &format!(
            "{tag} entry: mean surge path error while moving about 0 at 0°, 90°, 180°, positive at 45°, negative at 135°"
        ),
        "0 within mean ± 2 sd; sign beyond 2 sd",
        &format!("mean path error (m), {}", ours.join("; ")),
        &tally(&v),
    );
    let by = |name: &str| HEADINGS_DEG.iter().map(|&b| (b, s(b, name))).collect::<Vec<_>>();
    let offsets = by("max_offset_m");
    row(
        o,
        "9",
        &format!("{tag} entry: maximum offset largest at 90°"),
        "largest mean over the headings",
        &top(&offsets, 3),
        &tally(&[(String::new(), largest_at(&offsets, &[90.0]))]),
    );
    if entry == Entry::Stern {
        let (mut ours, mut v) = (Vec::new(), Vec::new());
        for &b in &HEADINGS_DEG {
            let bow = spread(
                t6,
                RunId::Entry { entry: Entry::Bow, law: Law::Obrc, heading_deg: b },
                "max_offset_m",
            );
            let stern = offsets.iter().find(|p| p.0 == b).map_or(Spread::of(&[]), |p| p.1);
            ours.push(format!("{b:.0}°: {} against {}", pm(&stern, 3), pm(&bow, 3)));
            let w = if b == 135.0 { greater(&bow, &stern) } else { greater(&stern, &bow) };
            v.push((format!("{b:.0}°"), w));
        }
        row(
            o,
            "9",
            "maximum offset larger in stern entry than in bow entry, except at 135°",
            "stern mean above bow (bow above stern at 135°)",
            &format!("max offset (m), stern against bow, {}", ours.join("; ")),
            &tally(&v),
        );
    }
    let want = if entry == Entry::Bow { 45.0 } else { 90.0 };
    let hdg = by("max_heading_error_deg");
    row(
        o,
        "9",
        &format!("{tag} entry: heading error largest at {want:.0}°"),
        "largest mean over the headings",
        &top(&hdg, 3),
        &tally(&[(String::new(), largest_at(&hdg, &[want]))]),
    );
}
