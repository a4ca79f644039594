//! `hil campaign --preset timing`: what a DP computer sees of the rig's timing, and how that
//! compares with what the control laws tolerate.
//!
//! 1. **Real time** ([`realtime_cases`]): the standby OBRC in paper actuation, run in real time
//!    (×1) over each transport (the controller in a thread of this process, in its own process
//!    over iceoryx2, in a thread over UDP loopback, and the firmware in QEMU) × controller phase
//!    ([`PHASES_MS`]) × link impairment (none, or [`DELAY_MS`] of delay with [`JITTER_MS`] of
//!    jitter on both paths). Each run is `hil run --clock realtime …` as a user would type it,
//!    a child process of this one run one after another (timing runs must not share the
//!    machine with each other); its `summary.json` gives the latency distribution, the period
//!    jitter, the compute time and, for QEMU, the firmware's own step time.
//! 2. **Delay margins**: the sensor-delay grid of the thrusters study (`DELAYS_MS` of
//!    [`crate::studies::thrusters`]) for the PID and the tuned OBRC on the thrusters at β = 90°,
//!    in lockstep, with its margin rule (the largest delay that it and every smaller one keep
//!    the maximum offset below 5 m).
//!
//! Written: `timing.csv` (stage 1, one row a run, the conditions with it), `summary.csv`
//! (stage 2, as every campaign), `timing_latency.png` and `timing_delay_margin.png`.

use std::path::{Path, PathBuf};
use std::process::Command;

use crate::results::plots::{Panel, PlotError, Series, bars, line_panels};
use crate::studies::run::{RunFailure, RunSummaryFile};
use crate::studies::run_id::{Case, RunId};
use crate::studies::runner::{
    CampaignOptions, CampaignRun, execute, figure_failure, write_summary_csv, writes_outputs,
};
use crate::studies::thrusters::{DELAY_MARGIN_OFFSET_M, delay_margin, delay_runs};

/// The transports of stage 1: `hil run --transport` values and their names in the figures.
pub const TRANSPORTS: [(&str, &str); 4] =
    [("inproc", "thread"), ("iceoryx2", "iceoryx2"), ("udp", "UDP"), ("qemu", "QEMU")];
/// The controller phases of stage 1 (ms): none (the race the phase removes), and 20 ms, which
/// leaves QEMU's emulated UART (5–10 ms a period, docs/PERFORMANCE.md) room.
pub const PHASES_MS: [f64; 2] = [0.0, 20.0];
/// The injected delay of the impaired runs, on the sensor and the command path (ms).
pub const DELAY_MS: f64 = 50.0;
/// The injected jitter of the impaired runs (ms).
pub const JITTER_MS: f64 = 10.0;
/// Wall time of a stage-1 run unless `--duration` says otherwise (s).
pub const REALTIME_S: f64 = 20.0;
/// The laws whose delay margins stage 2 measures.
pub const MARGIN_CASES: [(Case, &str); 2] = [(Case::Pid, "PID"), (Case::ObrcTuned, "OBRC, tuned")];
/// The heading of stage 2 (deg): the thrusters study's delay heading on the committed data.
pub const MARGIN_HEADING_DEG: f64 = 90.0;

/// One real-time run of stage 1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RealtimeCase {
    /// `hil run --transport`.
    pub transport: &'static str,
    /// `--controller-phase-ms`.
    pub phase_ms: f64,
    /// Whether the links carry [`DELAY_MS`] ± [`JITTER_MS`].
    pub impaired: bool,
}

impl RealtimeCase {
    /// Its directory name under `OUT/realtime/`.
    pub fn name(&self) -> String {
        format!(
            "{}-phase{}{}",
            self.transport,
            self.phase_ms,
            if self.impaired {
                format!("-delay{DELAY_MS}-jitter{JITTER_MS}")
            } else {
                String::new()
            }
        )
    }

    /// Its label in the figure.
    fn label(&self) -> String {
        let t = TRANSPORTS.iter().find(|t| t.0 == self.transport).map_or(self.transport, |t| t.1);
        let imp = if self.impaired { format!(" +{DELAY_MS}") } else { String::new() };
        format!("{t} φ{}{imp}", self.phase_ms)
    }
}

/// Every case of stage 1.
pub fn realtime_cases() -> Vec<RealtimeCase> {
    let mut v = Vec::new();
    for (transport, _) in TRANSPORTS {
        for impaired in [false, true] {
            for phase_ms in PHASES_MS {
                v.push(RealtimeCase { transport, phase_ms, impaired });
            }
        }
    }
    v
}

/// What a stage-1 run gave: its summary, or why it did not run.
pub struct RealtimeResult {
    /// The case.
    pub case: RealtimeCase,
    /// Its `summary.json`, or the error `hil run` ended with.
    pub summary: Result<Box<RunSummaryFile>, String>,
}

/// `hil run --clock realtime` of `case` into `dir`, with this executable.
fn run_realtime_case(case: &RealtimeCase, dir: &Path, wall_s: f64, db: &Path) -> RealtimeResult {
    let exe = std::env::current_exe().unwrap_or_else(|_| PathBuf::from("hil"));
    let mut cmd = Command::new(exe);
    cmd.args([
        "run",
        "--clock",
        "realtime",
        "--transport",
        case.transport,
        "--no-plots",
        "--force",
    ])
    .arg("--duration")
    .arg(wall_s.to_string())
    .arg("--controller-phase-ms")
    .arg(case.phase_ms.to_string())
    .arg("--db")
    .arg(db)
    .arg("--out")
    .arg(dir);
    if case.impaired {
        cmd.arg("--sensor-delay-ms").arg(DELAY_MS.to_string());
        cmd.arg("--command-delay-ms").arg(DELAY_MS.to_string());
        cmd.arg("--jitter-ms").arg(JITTER_MS.to_string());
    }
    let summary = (|| {
        let o = cmd.output().map_err(|e| format!("cannot start `hil run`: {e}"))?;
        let text = std::fs::read_to_string(dir.join("summary.json")).map_err(|e| {
            let err = String::from_utf8_lossy(&o.stderr);
            format!("no summary.json ({e}): {}", err.trim())
        })?;
        serde_json::from_str(&text).map(Box::new).map_err(|e| format!("summary.json: {e}"))
    })();
    RealtimeResult { case: *case, summary }
}

/// The head of `timing.csv`.
pub const TIMING_HEAD: &str = "transport,phase_ms,delay_ms,jitter_ms,samples,answered,\
latency_p50_us,latency_p90_us,latency_p99_us,latency_p999_us,latency_max_us,\
period_jitter_p99_us,compute_p50_us,compute_p99_us,deadline_misses,firmware_chip_p50_us,\
firmware_chip_max_us,plant_policy,controller_policy,load_average_1min,error";

/// One row of `timing.csv`; empty fields where the run measured nothing (a run that failed says
/// why in `error`).
fn timing_row(r: &RealtimeResult) -> String {
    let c = &r.case;
    let (delay, jitter) = if c.impaired { (DELAY_MS, JITTER_MS) } else { (0.0, 0.0) };
    let head = format!("{},{},{delay},{jitter}", c.transport, c.phase_ms);
    let s = match &r.summary {
        Ok(s) => s,
        Err(e) => return format!("{head},,,,,,,,,,,,,,,,,{}", csv_text(e)),
    };
    let Some(rt) = &s.realtime else {
        return format!("{head},,,,,,,,,,,,,,,,,no real-time measurements in summary.json");
    };
    let opt = |v: Option<f64>| v.map_or(String::new(), |v| format!("{v:.1}"));
    let lat = rt.latency.as_ref();
    let c = &rt.conditions;
    format!(
        "{head},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{:.2},",
        rt.samples,
        lat.map_or(0, |l| l.count),
        opt(lat.map(|l| l.p50_us)),
        opt(lat.map(|l| l.p90_us)),
        opt(lat.map(|l| l.p99_us)),
        opt(lat.map(|l| l.p999_us)),
        opt(lat.map(|l| l.max_us)),
        opt(rt.controller_jitter.as_ref().map(|t| t.p99_us)),
        opt(rt.controller_compute.as_ref().map(|t| t.p50_us)),
        opt(rt.controller_compute.as_ref().map(|t| t.p99_us)),
        rt.deadline_misses,
        opt(rt.firmware_step.as_ref().map(|f| f.chip_p50_us)),
        opt(rt.firmware_step.as_ref().map(|f| f.chip_max_us)),
        c.plant.policy,
        c.controller.as_ref().map_or("", |t| t.policy.as_str()),
        c.load_average.first().copied().unwrap_or(f64::NAN),
    )
}

fn csv_text(s: &str) -> String {
    format!("\"{}\"", s.replace('"', "'").replace('\n', " "))
}

/// Runs the campaign: stage 1 into `OUT/realtime/`, stage 2 as the other campaigns run; returns
/// stage 2's runs (those of `summary.csv`).
pub fn run_study(opts: &CampaignOptions) -> Result<Vec<CampaignRun>, RunFailure> {
    let wall_s = opts.duration_s.unwrap_or(REALTIME_S);
    let rt_dir = opts.out.join("realtime");
    std::fs::create_dir_all(&rt_dir)
        .map_err(|source| RunFailure::Io { path: rt_dir.clone(), source })?;
    let mut realtime = Vec::new();
    for case in realtime_cases() {
        if crate::engine::stop::requested() {
            return Err(RunFailure::Stopped { summary: None });
        }
        eprintln!("hil: timing: {} ({wall_s} s of wall time)", case.name());
        realtime.push(run_realtime_case(&case, &rt_dir.join(case.name()), wall_s, &opts.db));
    }
    let list: Vec<_> = delay_runs(opts, MARGIN_HEADING_DEG)
        .into_iter()
        .filter(|(id, _)| {
            matches!(id, RunId::Delay { case, .. } if MARGIN_CASES.iter().any(|m| m.0 == *case))
        })
        .collect();
    let margins = execute(opts, &list, "delay margins")?;
    if writes_outputs(opts) {
        let mut csv = String::from(TIMING_HEAD);
        csv.push('\n');
        for r in &realtime {
            csv.push_str(&timing_row(r));
            csv.push('\n');
        }
        let path = opts.out.join("timing.csv");
        std::fs::write(&path, csv).map_err(|source| RunFailure::Io { path, source })?;
        write_summary_csv(&opts.out.join("summary.csv"), &margins.iter().collect::<Vec<_>>())?;
        figures(&opts.out, &realtime, &margins).map_err(figure_failure)?;
    }
    Ok(margins)
}

/// The two figures: latency per real-time run, and the delay margins against the worst
/// latency measured.
fn figures(
    dir: &Path,
    realtime: &[RealtimeResult],
    margins: &[CampaignRun],
) -> Result<(), PlotError> {
    let ms = |r: &RealtimeResult, pick: fn(&crate::results::timing::LatencyFile) -> f64| {
        r.summary
            .as_ref()
            .ok()
            .and_then(|s| s.realtime.as_ref())
            .and_then(|rt| rt.latency.as_ref())
            .map_or(f64::NAN, |l| pick(l) * 1e-3)
    };
    let cats: Vec<String> = realtime.iter().map(|r| r.case.label()).collect();
    bars(
        &dir.join("timing_latency.png"),
        "Real time ×1: latency from the plant's sample to the command applied",
        "transport (thread, iceoryx2 process, UDP loopback, firmware in QEMU), controller phase φ (ms), +50: 50 ± 10 ms of delay on both paths",
        "latency (ms)",
        &cats,
        &[
            ("median", realtime.iter().map(|r| ms(r, |l| l.p50_us)).collect()),
            ("99th percentile", realtime.iter().map(|r| ms(r, |l| l.p99_us)).collect()),
            ("longest", realtime.iter().map(|r| ms(r, |l| l.max_us)).collect()),
        ],
        (2000, 620),
    )?;
    let worst_s = realtime
        .iter()
        .map(|r| ms(r, |l| l.max_us) * 1e-3)
        .filter(|v| v.is_finite())
        .fold(0.0, f64::max);
    let mut series = Vec::new();
    for (case, name) in MARGIN_CASES {
        let points = margins
            .iter()
            .filter(|r| matches!(r.id, RunId::Delay { case: c, .. } if c == case))
            .map(|r| {
                let s = &r.outcome.summary;
                let off =
                    if s.diverged_at_s.is_some() { f64::INFINITY } else { s.stats.max_offset_m };
                (s.sensor_delay_ms * 1e-3, off.min(4.0 * DELAY_MARGIN_OFFSET_M))
            })
            .collect();
        series.push(Series { name, points });
    }
    let xmax = margins.iter().map(|r| r.outcome.summary.sensor_delay_ms * 1e-3).fold(0.0, f64::max);
    series.push(Series {
        name: "criterion: 5 m",
        points: vec![(0.0, DELAY_MARGIN_OFFSET_M), (xmax, DELAY_MARGIN_OFFSET_M)],
    });
    let worst_name = format!("longest latency measured in real time: {:.3} s", worst_s);
    series.push(Series {
        name: &worst_name,
        points: vec![(worst_s, 0.0), (worst_s, 4.0 * DELAY_MARGIN_OFFSET_M)],
    });
    let title = format!(
        "Delay margins, thrusters, β = {MARGIN_HEADING_DEG:.0}°: {} (offsets clipped at {} m)",
        MARGIN_CASES
            .iter()
            .map(|&(case, name)| {
                let (held, _) = delay_margin(margins, case);
                format!(
                    "{name} holds {}",
                    held.map_or("no delay".into(), |d| format!("{} s", d * 1e-3))
                )
            })
            .collect::<Vec<_>>()
            .join(", "),
        4.0 * DELAY_MARGIN_OFFSET_M
    );
    line_panels(
        &dir.join("timing_delay_margin.png"),
        &[Panel {
            y_range: Some((0.0, 4.0 * DELAY_MARGIN_OFFSET_M)),
            ..Panel::new(&title, "sensor delay (s)", "max offset (m)", series)
        }],
        1100,
        460,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_transport_phase_and_impairment_is_a_case_with_its_own_name() {
        let cases = realtime_cases();
        assert_eq!(cases.len(), TRANSPORTS.len() * PHASES_MS.len() * 2);
        let mut names: Vec<String> = cases.iter().map(RealtimeCase::name).collect();
        names.sort();
        names.dedup();
        assert_eq!(names.len(), cases.len());
        assert!(names.contains(&"qemu-phase20-delay50-jitter10".to_string()), "{names:?}");
    }
}
