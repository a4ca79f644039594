//! `hil firmware perf`: the firmware figures of docs/PERFORMANCE.md, measured from the built ELF
//! files: flash and static RAM from `size`, and instructions per controller step from the
//! `bench` binary under QEMU's `-icount` (exact and repeatable; see `firmware/src/bin/bench.rs`).

use std::path::Path;
use std::process::Command;

use crate::dp::qemu::ICOUNT_SHIFT;

/// The OBRC step budget at 168 MHz (s): 20 µs (issue #7).
pub const OBRC_STEP_BUDGET_S: f64 = 20e-6;

/// The measured figures.
#[derive(Debug, Clone, PartialEq)]
pub struct FirmwarePerf {
    /// text + data of the firmware (bytes): what goes into flash.
    pub flash_bytes: u64,
    /// data + bss (bytes): static RAM, stack excluded.
    pub static_ram_bytes: u64,
    /// Mean instructions per OBRC step.
    pub obrc_instructions: f64,
    /// Mean instructions per PID step.
    pub pid_instructions: f64,
    /// The tuned OBRC in thrusters mode with the consequence analysis, all six thrusters
    /// available near the setpoint (the pseudo-inverse fast path).
    pub thrusters: StepCount,
    /// The same with the stern pair (redundancy group A) tripped and the barge 30 m off: every
    /// step saturated (the constrained allocation), the worst case of the step.
    pub saturated_group_lost: StepCount,
    /// The same with barred zones on four of the six (the arcs of `firmware/src/bin/bench.rs`):
    /// the allocation's second pass, confined to the arcs. `None` for a build whose bench has
    /// no such case.
    pub saturated_ranged: Option<StepCount>,
}

/// Instructions per step of one bench case: mean and worst over its steps.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepCount {
    /// Mean instructions per step.
    pub mean: f64,
    /// Most instructions in one step.
    pub worst: f64,
    /// Steps measured.
    pub steps: u32,
    /// Of those, steps whose command was flagged `SATURATED`.
    pub saturated_steps: u32,
}

impl FirmwarePerf {
    /// The OBRC step time this implies at `hz`, at one instruction per cycle (s).
    pub fn obrc_step_s_at(&self, hz: f64) -> f64 {
        self.obrc_instructions / hz
    }

    /// Whether the implied OBRC step at 168 MHz is within [`OBRC_STEP_BUDGET_S`].
    pub fn obrc_budget_met(&self) -> bool {
        self.obrc_step_s_at(168e6) < OBRC_STEP_BUDGET_S
    }

    /// Whether the worst step of the saturated, group-lost thrusters case at 168 MHz is within
    /// [`OBRC_STEP_BUDGET_S`] (the worst case the budget is about).
    pub fn worst_case_budget_met(&self) -> bool {
        self.saturated_group_lost.worst / 168e6 < OBRC_STEP_BUDGET_S
    }

    /// The table of docs/PERFORMANCE.md.
    pub fn table(&self) -> String {
        let us = |instructions: f64| instructions / 168e6 * 1e6;
        let flag = |met: bool| if met { "" } else { ": **not met**" };
        let (th, sat) = (&self.thrusters, &self.saturated_group_lost);
        let ranged = self.saturated_ranged.map_or(String::new(), |r| {
            format!(
                "| instructions per OBRC step, thrusters, saturated, group A lost, barred zones: \
                 mean / worst | {:.0} / {:.0} | — |\n",
                r.mean, r.worst
            )
        });
        let mut t = format!(
            "| figure | value | target |\n|---|---|---|\n\
             | flash (`size`: text + data) | {} B | < 131072 B |\n\
             | static RAM (`size`: data + bss) | {} B | < 32768 B |\n\
             | instructions per OBRC step | {:.0} | — |\n\
             | instructions per PID step | {:.0} | — |\n\
             | implied OBRC step at 168 MHz (1 instruction per cycle) | {:.1} µs | < 20 µs{} |\n\
             | instructions per OBRC step, thrusters, unsaturated: mean / worst | {:.0} / {:.0} | — |\n\
             | instructions per OBRC step, thrusters, saturated, group A lost: mean / worst | {:.0} / {:.0} | — |\n\
             | steps saturated in that case | {} of {} | all |\n\
             | implied worst saturated step at 168 MHz | {:.1} µs | < 20 µs{} |\n",
            self.flash_bytes,
            self.static_ram_bytes,
            self.obrc_instructions,
            self.pid_instructions,
            us(self.obrc_instructions),
            flag(self.obrc_budget_met()),
            th.mean,
            th.worst,
            sat.mean,
            sat.worst,
            sat.saturated_steps,
            sat.steps,
            us(sat.worst),
            flag(self.worst_case_budget_met()),
        );
        t += &ranged;
        t
    }

    /// This build against a `baseline` build, measured by the same command: each figure of
    /// both and their ratio (this / baseline).
    pub fn comparison(&self, baseline: &FirmwarePerf) -> String {
        let row = |name: &str, b: f64, n: f64, unit: &str, digits: usize| {
            format!("| {name} | {b:.digits$}{unit} | {n:.digits$}{unit} | {:.3} |\n", n / b)
        };
        let mut t = String::from("| figure | baseline | this build | ratio |\n|---|---|---|---|\n");
        t += &row(
            "flash (`size`: text + data)",
            baseline.flash_bytes as f64,
            self.flash_bytes as f64,
            " B",
            0,
        );
        t += &row(
            "static RAM (`size`: data + bss)",
            baseline.static_ram_bytes as f64,
            self.static_ram_bytes as f64,
            " B",
            0,
        );
        t += &row(
            "instructions per OBRC step",
            baseline.obrc_instructions,
            self.obrc_instructions,
            "",
            0,
        );
        t += &row(
            "instructions per PID step",
            baseline.pid_instructions,
            self.pid_instructions,
            "",
            0,
        );
        t += &row(
            "implied OBRC step at 168 MHz (1 instruction per cycle)",
            baseline.obrc_step_s_at(168e6) * 1e6,
            self.obrc_step_s_at(168e6) * 1e6,
            " µs",
            1,
        );
        let (bt, nt) = (&baseline.thrusters, &self.thrusters);
        t += &row("OBRC step, thrusters, unsaturated: mean", bt.mean, nt.mean, "", 0);
        t += &row("OBRC step, thrusters, unsaturated: worst", bt.worst, nt.worst, "", 0);
        let (bs, ns) = (&baseline.saturated_group_lost, &self.saturated_group_lost);
        t += &row("OBRC step, thrusters, saturated, group A lost: mean", bs.mean, ns.mean, "", 0);
        t +=
            &row("OBRC step, thrusters, saturated, group A lost: worst", bs.worst, ns.worst, "", 0);
        if let (Some(br), Some(nr)) = (baseline.saturated_ranged, self.saturated_ranged) {
            t += &row("the same with barred zones: mean", br.mean, nr.mean, "", 0);
            t += &row("the same with barred zones: worst", br.worst, nr.worst, "", 0);
        }
        t
    }
}

/// Measures `dir/target/thumbv7em-none-eabihf/release/{firmware,bench}` (build them first with
/// `cargo build --release` in `dir`).
pub fn measure(dir: &Path) -> Result<FirmwarePerf, String> {
    let rel = dir.join("target/thumbv7em-none-eabihf/release");
    let (fw, bench) = (rel.join("firmware"), rel.join("bench"));
    for f in [&fw, &bench] {
        if !f.is_file() {
            return Err(format!(
                "no {}: build it with `(cd {} && cargo build --release)`",
                f.display(),
                dir.display()
            ));
        }
    }
    let size =
        Command::new("size").arg(&fw).output().map_err(|e| format!("cannot run `size`: {e}"))?;
    let text = String::from_utf8_lossy(&size.stdout);
    let nums: Vec<u64> = text
        .lines()
        .nth(1)
        .ok_or_else(|| format!("`size` printed no figures: {text}"))?
        .split_whitespace()
        .take(3)
        .map(|x| x.parse().map_err(|_| format!("`size` printed {text}")))
        .collect::<Result<_, _>>()?;
    let [t, d, b] = nums[..] else { return Err(format!("`size` printed {text}")) };
    let q = Command::new("qemu-system-arm")
        .args(["-M", "mps2-an386", "-nographic", "-monitor", "none", "-serial", "null"])
        .args(["-icount", &format!("shift={ICOUNT_SHIFT}")])
        .args(["-semihosting-config", "enable=on,target=native", "-kernel"])
        .arg(&bench)
        .output()
        .map_err(|e| format!("cannot run qemu-system-arm ({e}); install it with `apt-get install qemu-system-arm`"))?;
    let out = String::from_utf8_lossy(&q.stdout);
    if !q.status.success() {
        return Err(format!("the bench binary failed in QEMU ({}): {out}", q.status));
    }
    let case = |name: &str| bench_case(&out, name);
    Ok(FirmwarePerf {
        flash_bytes: t + d,
        static_ram_bytes: d + b,
        obrc_instructions: case("obrc")?.mean,
        pid_instructions: case("pid")?.mean,
        thrusters: case("obrc_thrusters")?,
        saturated_group_lost: case("obrc_thrusters_saturated_stern_pair_lost")?,
        saturated_ranged: out
            .lines()
            .any(|l| l.starts_with("obrc_thrusters_saturated_barred_zones "))
            .then(|| case("obrc_thrusters_saturated_barred_zones"))
            .transpose()?,
    })
}

/// The bench binary's line for case `name` in `out`, in instructions:
/// `NAME steps N ticks_total T ticks_max M [saturated S]` (SysTick ticks, [`ICOUNT_SHIFT`]).
fn bench_case(out: &str, name: &str) -> Result<StepCount, String> {
    let per_tick = 40.0 / f64::from(1u32 << ICOUNT_SHIFT);
    let l = out
        .lines()
        .find(|l| l.split_whitespace().next() == Some(name))
        .ok_or_else(|| format!("bench printed no `{name}` line: {out}"))?;
    let w: Vec<&str> = l.split_whitespace().collect();
    let field = |key: &str| -> Result<Option<u64>, String> {
        match w.iter().position(|x| *x == key) {
            None => Ok(None),
            Some(k) => w
                .get(k + 1)
                .and_then(|x| x.parse::<u64>().ok())
                .map(Some)
                .ok_or_else(|| format!("bench line {l:?}: no number after `{key}`")),
        }
    };
    let need = |key: &str| field(key)?.ok_or_else(|| format!("bench line {l:?}: no `{key}`"));
    let steps = need("steps")?;
    if steps == 0 {
        return Err(format!("bench line {l:?}: no steps measured"));
    }
    let steps32 = u32::try_from(steps).map_err(|_| format!("bench line {l:?}: steps"))?;
    let saturated = u32::try_from(field("saturated")?.unwrap_or(0))
        .map_err(|_| format!("bench line {l:?}: saturated"))?;
    Ok(StepCount {
        mean: need("ticks_total")? as f64 * per_tick / steps as f64,
        worst: need("ticks_max")? as f64 * per_tick,
        steps: steps32,
        saturated_steps: saturated,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_flags_a_missed_budget_and_comparison_gives_ratios() {
        let sc = |mean, worst| StepCount { mean, worst, steps: 2000, saturated_steps: 2000 };
        let over = FirmwarePerf {
            flash_bytes: 98496,
            static_ram_bytes: 2088,
            obrc_instructions: 4677.0,
            pid_instructions: 2732.0,
            thrusters: sc(3000.0, 3100.0),
            saturated_group_lost: sc(5000.0, 6720.0),
            saturated_ranged: None,
        };
        assert!(!over.obrc_budget_met());
        assert!(over.table().contains("| 27.8 µs | < 20 µs: **not met** |"), "{}", over.table());
        let under = FirmwarePerf {
            obrc_instructions: 2338.4,
            saturated_group_lost: sc(2000.0, 3000.0),
            ..over.clone()
        };
        assert!(under.obrc_budget_met() && !under.table().contains("not met"));
        let c = under.comparison(&over);
        assert!(c.contains("| instructions per OBRC step | 4677 | 2338 | 0.500 |"), "{c}");
        assert!(c.contains("| flash (`size`: text + data) | 98496 B | 98496 B | 1.000 |"), "{c}");
        // The worst saturated step: 6720 instructions is 40 µs at 168 MHz.
        assert!(!over.worst_case_budget_met() && under.worst_case_budget_met());
        assert!(over.table().contains("| 40.0 µs | < 20 µs: **not met** |"), "{}", over.table());
    }

    #[test]
    fn bench_lines_are_parsed_by_their_exact_name() {
        let out = "obrc steps 2000 ticks_total 1712000 ticks_max 900\n\
                   obrc_thrusters steps 2000 ticks_total 2400000 ticks_max 1300 saturated 0\n";
        let o = bench_case(out, "obrc").unwrap();
        assert_eq!((o.mean, o.worst, o.saturated_steps), (2140.0, 2250.0, 0));
        let t = bench_case(out, "obrc_thrusters").unwrap();
        assert_eq!((t.mean, t.worst, t.steps), (3000.0, 3250.0, 2000));
        let e = bench_case(out, "pid").unwrap_err();
        assert!(e.contains("no `pid` line"), "{e}");
        let e = bench_case("pid steps 0 ticks_total 0 ticks_max 0", "pid").unwrap_err();
        assert!(e.contains("no steps"), "{e}");
        let e = bench_case("pid steps 10 ticks_total x ticks_max 0", "pid").unwrap_err();
        assert!(e.contains("no number after `ticks_total`"), "{e}");
    }
}
