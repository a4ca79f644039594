//! `hil firmware perf`: the firmware figures of docs/PERFORMANCE.md, measured from the built ELF
//! files: flash and static RAM from `size`, and instructions per controller step from the
//! `bench` binary under QEMU's `-icount` (exact and repeatable; see `firmware/src/bin/bench.rs`).

use std::path::Path;
use std::process::Command;

/// `-icount shift` used: one SysTick tick of the 25 MHz clock is then 40 / 2^4 = 2.5 instructions.
pub const ICOUNT_SHIFT: u32 = 4;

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

    /// The table of docs/PERFORMANCE.md.
    pub fn table(&self) -> String {
        format!(
            "| figure | value | target |\n|---|---|---|\n\
             | flash (`size`: text + data) | {} B | < 131072 B |\n\
             | static RAM (`size`: data + bss) | {} B | < 32768 B |\n\
             | instructions per OBRC step | {:.0} | — |\n\
             | instructions per PID step | {:.0} | — |\n\
             | implied OBRC step at 168 MHz (1 instruction per cycle) | {:.1} µs | < 20 µs{} |\n",
            self.flash_bytes,
            self.static_ram_bytes,
            self.obrc_instructions,
            self.pid_instructions,
            self.obrc_step_s_at(168e6) * 1e6,
            if self.obrc_budget_met() { "" } else { ": **not met**" }
        )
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
    let per_tick = 40.0 / f64::from(1u32 << ICOUNT_SHIFT);
    let law = |name: &str| -> Result<f64, String> {
        // "obrc steps 2000 ticks_total 3748597 ticks_max 1877"
        let l = out
            .lines()
            .find(|l| l.starts_with(name))
            .ok_or_else(|| format!("bench printed no `{name}` line: {out}"))?;
        let w: Vec<&str> = l.split_whitespace().collect();
        let num = |k: usize| {
            w.get(k).and_then(|x| x.parse::<f64>().ok()).ok_or_else(|| format!("bench line {l:?}"))
        };
        Ok(num(4)? * per_tick / num(2)?)
    };
    Ok(FirmwarePerf {
        flash_bytes: t + d,
        static_ram_bytes: d + b,
        obrc_instructions: law("obrc")?,
        pid_instructions: law("pid")?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_flags_a_missed_budget_and_comparison_gives_ratios() {
        let over = FirmwarePerf {
            flash_bytes: 98496,
            static_ram_bytes: 2088,
            obrc_instructions: 4677.0,
            pid_instructions: 2732.0,
        };
        assert!(!over.obrc_budget_met());
        assert!(over.table().contains("| 27.8 µs | < 20 µs: **not met** |"), "{}", over.table());
        let under = FirmwarePerf { obrc_instructions: 2338.4, ..over.clone() };
        assert!(under.obrc_budget_met() && !under.table().contains("not met"));
        let c = under.comparison(&over);
        assert!(c.contains("| instructions per OBRC step | 4677 | 2338 | 0.500 |"), "{c}");
        assert!(c.contains("| flash (`size`: text + data) | 98496 B | 98496 B | 1.000 |"), "{c}");
    }
}
