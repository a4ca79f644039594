//! The part of `results.md` that `hil campaign --preset validation --seeds N` adds: Tables 4
//! and 6 over the N seeds (mean ± sample standard deviation, and the most-probable maximum of
//! the offset), how many seeds of each case exceed a topside limit, and the paper's trends
//! tested against that spread ([`crate::studies::validation_trends`]).

use std::fmt::Write as _;

use crate::results::spread::Spread;
use crate::studies::run_rows::RunRow;

/// One case over its seeds: the rows of the seeds whose plant did not diverge.
struct Case<'a> {
    run: &'a str,
    heading_deg: f64,
    stats: Vec<&'a RunRow>,
    seeds: usize,
    diverged: usize,
}

impl Case<'_> {
    /// The spread of `pick` over the seeds; every field NaN when a seed diverged (what the rest
    /// did is no estimate of the scenario).
    fn spread(&self, pick: &str) -> Spread {
        if self.diverged > 0 {
            return Spread::of(&[f64::NAN]);
        }
        Spread::of(&self.stats.iter().map(|s| s.value(pick)).collect::<Vec<_>>())
    }

    fn over_limit(&self) -> usize {
        self.stats.iter().filter(|s| !s.exceedances.is_empty()).count() + self.diverged
    }
}

/// `runs` of all seeds grouped by case, in the order the cases first appear.
fn cases(runs: &[RunRow]) -> Vec<Case<'_>> {
    let mut out: Vec<Case<'_>> = Vec::new();
    for r in runs {
        let i = match out.iter().position(|c| c.run == r.run) {
            Some(i) => i,
            None => {
                out.push(Case {
                    run: &r.run,
                    heading_deg: r.heading_deg,
                    stats: Vec::new(),
                    seeds: 0,
                    diverged: 0,
                });
                out.len() - 1
            }
        };
        let c = &mut out[i];
        c.seeds += 1;
        if r.diverged() {
            c.diverged += 1;
        } else {
            c.stats.push(r);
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
pub fn section(o: &mut String, seeds: &[u64], t4: &[RunRow], t6: &[RunRow]) {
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
        let off = c.spread("max_offset_m");
        let _ = writeln!(
            o,
            "| {} | {:.0} | {} | {} | {} | {} / {} / {} | {} | {} | {} of {} |",
            c.run,
            c.heading_deg,
            pm(&off, 3),
            mpm(&off, 3),
            pm(&c.spread("max_heading_error_deg"), 3),
            pm(&c.spread("max_point_surge_acc_ms2"), 3),
            pm(&c.spread("max_point_sway_acc_ms2"), 3),
            pm(&c.spread("max_point_heave_acc_ms2"), 3),
            pm(&c.spread("max_roll_deg"), 2),
            pm(&c.spread("max_pitch_deg"), 2),
            c.over_limit(),
            c.seeds
        );
    }
    o.push('\n');
    crate::studies::validation_trends::section(o, t4, t6);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_case_with_a_diverged_seed_has_no_spread() {
        let c = Case {
            run: "obrc-b000-tp05",
            heading_deg: 0.0,
            stats: Vec::new(),
            seeds: 3,
            diverged: 1,
        };
        assert_eq!(pm(&c.spread("max_offset_m"), 3), "diverged");
        assert_eq!(c.over_limit(), 1);
    }
}
