//! The real-time measurements of a run as `summary.json` holds them (docs/RUN_OUTPUTS.md,
//! `realtime`): the latency, the periods' jitter and compute, the conditions, and with the
//! firmware in QEMU its own step times.

use serde::{Deserialize, Serialize};

/// p50/p99/max of a timing (µs), as `summary.json` holds them.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct TimingFile {
    /// Number of values.
    pub count: usize,
    /// Median (µs).
    pub p50_us: f64,
    /// 99th percentile (µs).
    pub p99_us: f64,
    /// Largest (µs).
    pub max_us: f64,
}

impl From<&crate::engine::clock::Percentiles> for TimingFile {
    fn from(p: &crate::engine::clock::Percentiles) -> Self {
        let us = |d: std::time::Duration| d.as_secs_f64() * 1e6;
        TimingFile { count: p.count, p50_us: us(p.p50), p99_us: us(p.p99), max_us: us(p.max) }
    }
}

/// The real-time measurements of a run (docs/MODEL.md §7).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct RealtimeFile {
    /// Speed-up over real time.
    pub speedup: f64,
    /// Offset of the controller's periods against the plant's sampling (ms).
    pub controller_phase_ms: f64,
    /// Samples the plant took.
    pub samples: u64,
    /// End-to-end latency, sample instant → command applied at the plant: its distribution
    /// and histogram (`null` when no sample was answered).
    pub latency: Option<crate::results::timing::LatencyFile>,
    /// Lateness of each controller period's start (the jitter of the period).
    pub controller_jitter: Option<TimingFile>,
    /// Compute time of a controller period.
    pub controller_compute: Option<TimingFile>,
    /// Controller periods that finished after the next one began.
    pub deadline_misses: u64,
    /// Plant steps that overran.
    pub plant_overruns: u64,
    /// Lateness of each plant step's start.
    pub plant_jitter: Option<TimingFile>,
    /// The real-time conditions in force (scheduling, memory locking, CPUs) and the machine.
    pub conditions: crate::results::timing::ConditionsFile,
    /// The firmware's own step times, when the controller was the firmware in QEMU (`null`
    /// otherwise).
    #[serde(default)]
    pub firmware_step: Option<FirmwareStepFile>,
}

/// The firmware's own step times in a real-time run (`protocol::StepTime`, counted by its
/// SysTick under QEMU's `-icount`): what the step costs on the chip, whatever the host's speed.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct FirmwareStepFile {
    /// QEMU's `-icount shift` the counts were taken under.
    pub icount_shift: u32,
    /// The chip clock the times are given at (Hz; one instruction a cycle).
    pub chip_hz: f64,
    /// Steps timed.
    pub steps: u64,
    /// Instructions per step: mean, median, 99th percentile, most.
    pub instructions_mean: f64,
    /// See `instructions_mean`.
    pub instructions_p50: f64,
    /// See `instructions_mean`.
    pub instructions_p99: f64,
    /// See `instructions_mean`.
    pub instructions_max: f64,
    /// The median step on the chip (µs).
    pub chip_p50_us: f64,
    /// The 99th-percentile step on the chip (µs).
    pub chip_p99_us: f64,
    /// The longest step on the chip (µs).
    pub chip_max_us: f64,
    /// Steps that QEMU answered later than the chip would have (the host emulated them slower,
    /// or QEMU's UART model took longer to move the bytes): their commands went when they came,
    /// so their latency holds the emulator's time.
    pub emulation_late: u64,
    /// Bytes written to the firmware's UART a step (its inbox and the trigger), mean.
    pub uart_bytes_in_per_step: f64,
    /// Bytes it answered with a step (the command and the step time), mean.
    pub uart_bytes_out_per_step: f64,
    /// What both would take on a 115,200-baud serial line (10 bits a byte), ms: the link a
    /// DP computer's UART would be, for comparison with the emulated one.
    pub serial_115200_ms: f64,
}

impl FirmwareStepFile {
    /// The step times of `q`, if it counted instructions and ran a step.
    pub fn of(q: &crate::dp::qemu::QemuController) -> Option<Self> {
        let mut n = q.step_instructions()?;
        if n.is_empty() {
            return None;
        }
        let mean = n.iter().sum::<f64>() / n.len() as f64;
        n.sort_by(f64::total_cmp);
        // Nearest rank, as the latency percentiles are taken.
        let rank = |p: f64| n[((p * n.len() as f64).ceil() as usize).clamp(1, n.len()) - 1];
        let chip_us = |i: f64| i / crate::dp::qemu::CHIP_HZ * 1e6;
        Some(FirmwareStepFile {
            icount_shift: crate::dp::qemu::ICOUNT_SHIFT,
            chip_hz: crate::dp::qemu::CHIP_HZ,
            steps: n.len() as u64,
            instructions_mean: mean,
            instructions_p50: rank(0.5),
            instructions_p99: rank(0.99),
            instructions_max: n[n.len() - 1],
            chip_p50_us: chip_us(rank(0.5)),
            chip_p99_us: chip_us(rank(0.99)),
            chip_max_us: chip_us(n[n.len() - 1]),
            emulation_late: q.emulation_late,
            uart_bytes_in_per_step: q.uart_bytes.0 as f64 / n.len() as f64,
            uart_bytes_out_per_step: q.uart_bytes.1 as f64 / n.len() as f64,
            serial_115200_ms: (q.uart_bytes.0 + q.uart_bytes.1) as f64 / n.len() as f64 * 10.0
                / 115_200.0
                * 1e3,
        })
    }
}

/// The real-time measurements of a run as `summary.json` holds them; with the firmware in QEMU,
/// its own step times too.
pub fn realtime_file(
    speedup: f64,
    r: &crate::engine::realtime::RealtimeSummary,
    qemu: Option<&crate::dp::qemu::QemuController>,
) -> RealtimeFile {
    RealtimeFile {
        firmware_step: qemu.and_then(FirmwareStepFile::of),
        speedup,
        controller_phase_ms: r.controller_phase_us as f64 * 1e-3,
        samples: r.samples,
        latency: crate::results::timing::LatencyFile::of(&r.latency_values, r.samples),
        controller_jitter: r.controller_wake.as_ref().map(TimingFile::from),
        controller_compute: r.controller_compute.as_ref().map(TimingFile::from),
        deadline_misses: r.controller_deadline_misses,
        plant_overruns: r.plant_overruns,
        plant_jitter: r.plant_wake.as_ref().map(TimingFile::from),
        conditions: (&r.conditions).into(),
    }
}
