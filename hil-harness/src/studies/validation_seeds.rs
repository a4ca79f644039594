//! The part of `results.md` that `hil campaign --preset validation --seeds N` adds: Tables 4
//! and 6 over the N seeds (mean ± sample standard deviation, and the most-probable maximum of
//! the offset), how many seeds of each case exceed a topside limit, and the paper's orderings
//! among the headings decided by that spread.
//!
//! An ordering of two cases is called significant when their means differ by more than twice
//! the standard error of the difference ([`differs`]); otherwise the runs do not tell the two
//! apart, whichever mean is larger.

use std::fmt::Write as _;

use crate::dp::scenario::Law;
use crate::results::metrics::StatsSummary;
use crate::results::spread::{Spread, differs};
use crate::studies::paper::TABLE4_TP_S;
use crate::studies::run_id::RunId;
use crate::studies::runner::{CampaignRun, HEADINGS_DEG};

/// One case over its seeds: the statistics of the seeds whose plant did not diverge.
struct Case<'a> {
    id: RunId,
    heading_deg: f64,
    stats: Vec<&'a StatsSummary>,
    seeds: usize,
    diverged: usize,
}

impl Case<'_> {
    /// The spread of `pick` over the seeds; every field NaN when a seed diverged (what the rest
    /// did is no estimate of the scenario).
    fn spread(&self, pick: fn(&StatsSummary) -> f64) -> Spread {
        if self.diverged > 0 {
            return Spread::of(&[f64::NAN]);
        }
        Spread::of(&self.stats.iter().map(|s| pick(s)).collect::<Vec<_>>())
    }

    fn over_limit(&self) -> usize {
        self.stats.iter().filter(|s| !s.exceedances.is_empty()).count() + self.diverged
    }
}

/// `runs` of all seeds grouped by case, in the order the cases first appear.
fn cases(runs: &[CampaignRun]) -> Vec<Case<'_>> {
    let mut out: Vec<Case<'_>> = Vec::new();
    for r in runs {
        let i = match out.iter().position(|c| c.id == r.id) {
            Some(i) => i,
            None => {
                out.push(Case {
                    id: r.id,
                    heading_deg: r.scenario.environment.heading_deg,
                    stats: Vec::new(),
                    seeds: 0,
                    diverged: 0,
                });
                out.len() - 1
            }
        };
        let c = &mut out[i];
        c.seeds += 1;
        let s = &r.outcome.summary;
        if s.stats.diverged || s.diverged_at_s.is_some() {
            c.diverged += 1;
        } else {
            c.stats.push(&s.stats);
        }
    }
    out
}

/// `mean ± sd` with `digits` after the point; "diverged" when the spread has no mean.
fn pm(sp: &Spread, digits: usize) -> String {
    if !sp.mean.is_finite() {
        return "diverged".into();
    }
    if sp.std.is_finite() {
        format!("{:.digits$} ± {:.digits$}", sp.mean, sp.std)
    } else {
        format!("{:.digits$}", sp.mean)
    }
}

fn mpm(sp: &Spread, digits: usize) -> String {
    if sp.mpm.is_finite() { format!("{:.digits$}", sp.mpm) } else { "—".into() }
}

/// The section: Tables 4 and 6 over the seeds and the orderings by spread.
pub fn section(o: &mut String, seeds: &[u64], t4: &[CampaignRun], t6: &[CampaignRun]) {
    let (first, last) = (seeds.first().copied().unwrap_or(0), seeds.last().copied().unwrap_or(0));
    let _ = writeln!(
        o,
        "## Over {} seeds ({first}–{last}): Tables 4 and 6 with their spread\n\n\
         Each cell: the mean over the seeds ± the sample standard deviation; MPM: the \
         most-probable maximum of the offset, a Gumbel law fitted by moments to the per-seed \
         maxima (docs/RUN_OUTPUTS.md, seeds). Accelerations felt at the topside (gravity \
         included), where the limits are judged. \"over a limit\": seeds of the case with a \
         topside exceedance (or a diverged plant). The per-seed values are in \
         `table4/per_seed.csv` and `table6/per_seed.csv`; the tables further down are seed \
         {first}'s alone.\n",
        seeds.len()
    );
    let _ = writeln!(
        o,
        "| run | β (°) | max offset (m) | MPM offset (m) | max heading err (°) | topside surge / sway / heave (m/s²) | roll (°) | pitch (°) | over a limit |\n\
         |---|---:|---:|---:|---:|---:|---:|---:|---:|"
    );
    let (c4, c6) = (cases(t4), cases(t6));
    for c in c4.iter().chain(&c6) {
        let off = c.spread(|s| s.max_offset_m);
        let _ = writeln!(
            o,
            "| {} | {:.0} | {} | {} | {} | {} / {} / {} | {} | {} | {} of {} |",
            c.id,
            c.heading_deg,
            pm(&off, 3),
            mpm(&off, 3),
            pm(&c.spread(|s| s.max_heading_error_deg), 3),
            pm(&c.spread(|s| s.max_point_surge_acc_ms2), 3),
            pm(&c.spread(|s| s.max_point_sway_acc_ms2), 3),
            pm(&c.spread(|s| s.max_point_heave_acc_ms2), 3),
            pm(&c.spread(|s| s.max_roll_deg), 2),
            pm(&c.spread(|s| s.max_pitch_deg), 2),
            c.over_limit(),
            c.seeds
        );
    }
    o.push('\n');
    orderings(o, &c4);
}

type Pick = fn(&StatsSummary) -> f64;

/// The OBRC's cases of Table 4 at peak period `tp_s`, by heading.
fn at_tp<'c, 'a>(c4: &'c [Case<'a>], tp_s: f64) -> Vec<&'c Case<'a>> {
    HEADINGS_DEG
        .iter()
        .filter_map(|&b| {
            c4.iter().find(|c| c.id == RunId::Standby { law: Law::Obrc, heading_deg: b, tp_s })
        })
        .collect()
}

/// The paper's heading orderings (docs/MODEL.md §6) over the seeds: at each peak period the
/// heading of the largest mean, and whether it leads the next beyond the spread.
fn orderings(o: &mut String, c4: &[Case<'_>]) {
    let _ = writeln!(
        o,
        "### The paper's heading orderings over the seeds (OBRC, Table 4)\n\n\
         At each peak period: the heading of the largest mean, its lead over the next heading \
         in mean ± the standard error of that difference, and whether the lead is significant \
         (more than 2 standard errors). An ordering the runs cannot tell apart is \
         neither an agreement nor a difference with the paper.\n\n\
         | trend (paper) | Tp (s) | largest at | lead over the next (heading) | significant |\n\
         |---|---:|---:|---|---|"
    );
    let trends: [(&str, Pick); 4] = [
        ("surge acceleration largest in following seas (0°)", |s| s.max_surge_acc_ms2),
        ("sway acceleration largest in beam seas (90°)", |s| s.max_sway_acc_ms2),
        ("offset radius largest in beam seas (90°)", |s| s.max_offset_m),
        ("pitch largest in quartering seas (45°, 135°)", |s| s.max_pitch_deg),
    ];
    for (trend, pick) in trends {
        for &tp in &TABLE4_TP_S {
            let mut by: Vec<(f64, Spread)> =
                at_tp(c4, tp).iter().map(|c| (c.heading_deg, c.spread(pick))).collect();
            if by.len() < 2 || by.iter().any(|(_, s)| !s.mean.is_finite()) {
                let _ =
                    writeln!(o, "| {trend} | {tp:.0} | — | a case diverged or is missing | — |");
                continue;
            }
            by.sort_by(|a, b| b.1.mean.total_cmp(&a.1.mean));
            let (top, next) = (&by[0], &by[1]);
            let se = top.1.standard_error().hypot(next.1.standard_error());
            let significant = match differs(&top.1, &next.1) {
                Some(true) => "yes",
                Some(false) => "no",
                None => "one seed: cannot tell",
            };
            let _ = writeln!(
                o,
                "| {trend} | {tp:.0} | {:.0}° | {:.3} ± {:.3} ({:.0}°) | {significant} |",
                top.0,
                top.1.mean - next.1.mean,
                se,
                next.0,
            );
        }
    }
    o.push('\n');
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_case_with_a_diverged_seed_has_no_spread() {
        let c = Case {
            id: RunId::Standby { law: Law::Obrc, heading_deg: 0.0, tp_s: 5.0 },
            heading_deg: 0.0,
            stats: Vec::new(),
            seeds: 3,
            diverged: 1,
        };
        assert_eq!(pm(&c.spread(|s| s.max_offset_m), 3), "diverged");
        assert_eq!(c.over_limit(), 1);
    }
}
