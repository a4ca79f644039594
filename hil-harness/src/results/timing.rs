//! What `summary.json` holds of a real-time run's timing: the distribution of its end-to-end
//! latency (nearest-rank percentiles and a histogram of fixed-width bins, in µs) and the
//! real-time conditions in force.

use std::time::Duration;

use serde::{Deserialize, Serialize};

use crate::engine::clock::nearest_rank;
use crate::engine::rt::{Conditions, RtRequest, ThreadConditions};

/// At most this many bins between the smallest and the largest value.
const MAX_BINS: f64 = 50.0;

/// A histogram of fixed-width bins; only the bins that hold values are listed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Histogram {
    /// Width of every bin (µs): 1, 2 or 5 × 10ᵏ, the smallest that spans the values in at most
    /// 50 bins.
    pub bin_width_us: f64,
    /// The bins that hold values, lowest first.
    pub bins: Vec<Bin>,
}

/// One bin of a [`Histogram`]: the values in `[from_us, from_us + bin_width_us)`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Bin {
    /// Lower edge (µs).
    pub from_us: f64,
    /// Values in the bin.
    pub count: u64,
}

/// The smallest width 1, 2 or 5 × 10ᵏ µs (at least 1 µs) not below `raw`.
fn nice_width(raw: f64) -> f64 {
    let mut decade = 1.0;
    loop {
        for m in [1.0, 2.0, 5.0] {
            if m * decade >= raw {
                return m * decade;
            }
        }
        decade *= 10.0;
    }
}

impl Histogram {
    /// The histogram of `values_us` (finite), `None` when empty.
    pub fn of(values_us: &[f64]) -> Option<Self> {
        let lo = values_us.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = values_us.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        if !(lo.is_finite() && hi.is_finite()) {
            return None;
        }
        let width = nice_width((hi - lo) / MAX_BINS);
        let first = (lo / width).floor();
        let mut counts = std::collections::BTreeMap::<u64, u64>::new();
        for v in values_us {
            let k = ((v / width).floor() - first).max(0.0) as u64;
            *counts.entry(k).or_default() += 1;
        }
        let bins = counts
            .into_iter()
            .map(|(k, count)| Bin { from_us: (first + k as f64) * width, count })
            .collect();
        Some(Histogram { bin_width_us: width, bins })
    }
}

/// The end-to-end latency of a real-time run: sample instant to the answering command applied
/// at the plant.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LatencyFile {
    /// Samples answered (the latencies measured).
    pub count: usize,
    /// Samples never answered: superseded by a newer sample before the controller's period, or
    /// their command lost on the link or still on its way when the run ended.
    pub unanswered: u64,
    /// Smallest (µs).
    pub min_us: f64,
    /// Median (µs, nearest rank).
    pub p50_us: f64,
    /// 90th percentile (µs).
    pub p90_us: f64,
    /// 99th percentile (µs).
    pub p99_us: f64,
    /// 99.9th percentile (µs).
    pub p999_us: f64,
    /// Largest (µs).
    pub max_us: f64,
    /// Every latency, binned.
    pub histogram: Histogram,
}

impl LatencyFile {
    /// The distribution of `values` of `samples` samples taken; `None` when none was answered.
    pub fn of(values: &[Duration], samples: u64) -> Option<Self> {
        let mut sorted = values.to_vec();
        sorted.sort_unstable();
        let us = |p: f64| nearest_rank(&sorted, p).map(|d| d.as_secs_f64() * 1e6);
        let all_us: Vec<f64> = values.iter().map(|d| d.as_secs_f64() * 1e6).collect();
        Some(LatencyFile {
            count: values.len(),
            unanswered: samples.saturating_sub(values.len() as u64),
            min_us: us(0.0)?,
            p50_us: us(0.50)?,
            p90_us: us(0.90)?,
            p99_us: us(0.99)?,
            p999_us: us(0.999)?,
            max_us: us(1.0)?,
            histogram: Histogram::of(&all_us)?,
        })
    }
}

/// What was in force for one loop's thread, as `summary.json` holds it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ThreadFile {
    /// `SCHED_FIFO` or `SCHED_OTHER`.
    pub policy: String,
    /// The `SCHED_FIFO` priority (0 under `SCHED_OTHER`).
    pub priority: u8,
    /// Whether the process's memory was locked (`mlockall`).
    pub memory_locked: bool,
    /// The CPUs the thread could run on.
    pub cpus: Vec<usize>,
}

impl From<&ThreadConditions> for ThreadFile {
    fn from(t: &ThreadConditions) -> Self {
        ThreadFile {
            policy: t.policy().to_string(),
            priority: t.fifo_priority.unwrap_or(0),
            memory_locked: t.memory_locked,
            cpus: t.cpus(),
        }
    }
}

/// The real-time conditions of a run, as `summary.json` holds them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ConditionsFile {
    /// What was asked for (`--rt-priority`, `--mlockall`, `--plant-cpu`, `--controller-cpu`).
    pub requested: RtRequest,
    /// What was in force for the plant loop's thread.
    pub plant: ThreadFile,
    /// What was in force for the controller loop's thread (in its process, if another).
    pub controller: Option<ThreadFile>,
    /// The kernel's release.
    pub kernel: String,
    /// The CPU's model name.
    pub cpu_model: String,
    /// CPUs online.
    pub cpus_online: usize,
    /// Load average over 1, 5 and 15 minutes at the start.
    pub load_average: [f64; 3],
    /// What the OS refused, in the plant's process (a controller process prints its own).
    pub warnings: Vec<String>,
}

impl From<&Conditions> for ConditionsFile {
    fn from(c: &Conditions) -> Self {
        ConditionsFile {
            requested: c.requested.clone(),
            plant: ThreadFile::from(&c.plant),
            controller: c.controller.as_ref().map(ThreadFile::from),
            kernel: c.machine.kernel.clone(),
            cpu_model: c.machine.cpu_model.clone(),
            cpus_online: c.machine.cpus_online,
            load_average: c.machine.load_average,
            warnings: c.warnings.clone(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_and_bins_of_a_known_series() {
        // 1000 values 5001..=6000 µs and one of 20 ms.
        let mut v: Vec<Duration> = (5001..=6000).map(Duration::from_micros).collect();
        v.push(Duration::from_millis(20));
        let l = LatencyFile::of(&v, 1010).unwrap();
        assert_eq!((l.count, l.unanswered), (1001, 9));
        assert_eq!(l.min_us, 5001.0);
        // rank ⌈0.5·1001⌉ = 501: the 501st value, 5501 µs.
        assert_eq!(l.p50_us, 5501.0);
        assert_eq!(l.p90_us, 5901.0);
        assert_eq!(l.p999_us, 6000.0);
        assert_eq!(l.max_us, 20_000.0);
        // A span of 15 ms in at most 50 bins: 500 µs.
        assert_eq!(l.histogram.bin_width_us, 500.0);
        let total: u64 = l.histogram.bins.iter().map(|b| b.count).sum();
        assert_eq!(total, 1001);
        let first = &l.histogram.bins[0];
        assert_eq!((first.from_us, first.count), (5000.0, 499));
        assert_eq!(l.histogram.bins.last().unwrap().from_us, 20_000.0);
        assert!(LatencyFile::of(&[], 5).is_none());
    }

    #[test]
    fn widths_are_one_two_five() {
        assert_eq!(nice_width(0.0), 1.0);
        assert_eq!(nice_width(1.5), 2.0);
        assert_eq!(nice_width(3.0), 5.0);
        assert_eq!(nice_width(7.0), 10.0);
        assert_eq!(nice_width(120.0), 200.0);
    }
}
