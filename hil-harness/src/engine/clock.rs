//! The two clocks of the harness (docs/MODEL.md §7) and the timing statistics of real-time runs.
//!
//! - [`Clock`]: which of the two a run uses, as every loop, the two-process session and the
//!   command line name it.
//! - [`LockstepClock`]: virtual time in integer µs, advanced by the loop one plant step at a
//!   time; nothing reads the wall clock, so a run is as fast as the CPU allows and reproducible.
//! - [`Pacer`]: real time, paced by the monotonic wall clock, optionally sped up ×N; it reports
//!   how late each wake-up was.
//! - [`TimingStats`]: p50 / p99 / max of a series of durations, and deadline misses.

use std::fmt;
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use serde::{Deserialize, Serialize};

/// The clock of a run. Both sides of a two-process run must use the same one (the session's
/// announce carries it).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Clock {
    /// Virtual time ([`LockstepClock`]): deterministic, as fast as the CPU allows.
    Lockstep,
    /// Wall-clock paced ([`Pacer`]), the controller in its own loop.
    Realtime {
        /// Speed-up over real time (finite, > 0).
        speedup: f64,
    },
}

impl Clock {
    /// The name of the clock, as `--clock` and `summary.json` spell it.
    pub fn name(self) -> &'static str {
        match self {
            Clock::Lockstep => "lockstep",
            Clock::Realtime { .. } => "realtime",
        }
    }

    /// The speed-up of a real-time clock (`None` in lockstep).
    pub fn speedup(self) -> Option<f64> {
        match self {
            Clock::Lockstep => None,
            Clock::Realtime { speedup } => Some(speedup),
        }
    }

    /// The command-line flags that choose this clock (`--clock realtime --speedup 4`).
    pub fn flags(self) -> String {
        match self {
            Clock::Lockstep => "--clock lockstep".into(),
            Clock::Realtime { speedup } => format!("--clock realtime --speedup {speedup}"),
        }
    }
}

/// Why a timing configuration is unusable.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TimingError(pub String);

impl fmt::Display for TimingError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for TimingError {}

/// Virtual time for lockstep runs.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LockstepClock {
    now_us: u64,
    plant_step_us: u64,
    controller_period_us: u64,
    sample_period_us: u64,
}

impl LockstepClock {
    /// A clock at tick 0. The plant step must divide the controller period and the sensor
    /// sample period (docs/MODEL.md §7: h_p divides h_c), so that every event falls on a plant step.
    pub fn new(
        plant_step_us: u64,
        controller_period_us: u64,
        sample_period_us: u64,
    ) -> Result<Self, TimingError> {
        if plant_step_us == 0 {
            return Err(TimingError("plant_step_us must be > 0".into()));
        }
        for (name, v) in
            [("controller_period_us", controller_period_us), ("sample_period_us", sample_period_us)]
        {
            if v == 0 || !v.is_multiple_of(plant_step_us) {
                return Err(TimingError(format!(
                    "{name} = {v} must be a positive multiple of plant_step_us = {plant_step_us}"
                )));
            }
        }
        Ok(Self { now_us: 0, plant_step_us, controller_period_us, sample_period_us })
    }

    /// The current tick (µs).
    pub fn now_us(&self) -> u64 {
        self.now_us
    }

    /// The plant step (µs).
    pub fn plant_step_us(&self) -> u64 {
        self.plant_step_us
    }

    /// The controller period (µs).
    pub fn controller_period_us(&self) -> u64 {
        self.controller_period_us
    }

    /// Whether the controller runs at the current tick.
    pub fn is_controller_tick(&self) -> bool {
        self.now_us.is_multiple_of(self.controller_period_us)
    }

    /// Whether the plant samples its sensors at the current tick.
    pub fn is_sample_tick(&self) -> bool {
        self.now_us.is_multiple_of(self.sample_period_us)
    }

    /// Advances by one plant step.
    pub fn advance(&mut self) {
        self.now_us += self.plant_step_us;
    }
}

/// Paces a loop by the monotonic wall clock.
#[derive(Debug, Clone)]
pub struct Pacer {
    start: Instant,
    speedup: f64,
    spin: Duration,
}

impl Pacer {
    /// A pacer whose tick 0 is now, running `speedup` times faster than the wall clock
    /// (1.0 = real time). `spin` is how long before each deadline it stops sleeping and
    /// busy-waits, trading a core for wake-up accuracy (the OS sleep overshoots by tens of µs).
    pub fn new(speedup: f64, spin: Duration) -> Result<Self, TimingError> {
        if !(speedup.is_finite() && speedup > 0.0) {
            return Err(TimingError(format!("speed-up {speedup} must be a finite number > 0")));
        }
        Ok(Self { start: Instant::now(), speedup, spin })
    }

    /// A pacer whose tick 0 is the wall-clock moment `unix_ns` (ns since the Unix epoch), so
    /// that pacers in two processes share one grid (to within how far the system clock and the
    /// monotonic clock are read apart, about a microsecond).
    pub fn starting_at_unix_ns(
        unix_ns: u128,
        speedup: f64,
        spin: Duration,
    ) -> Result<Self, TimingError> {
        let mut p = Self::new(speedup, spin)?;
        let now_ns = SystemTime::now().duration_since(UNIX_EPOCH).map_or(0, |d| d.as_nanos());
        let now = Instant::now();
        p.start = if unix_ns >= now_ns {
            now + Duration::from_nanos(u64::try_from(unix_ns - now_ns).unwrap_or(u64::MAX))
        } else {
            now.checked_sub(Duration::from_nanos(u64::try_from(now_ns - unix_ns).unwrap_or(0)))
                .ok_or_else(|| TimingError("start time too far in the past".into()))?
        };
        Ok(p)
    }

    /// How long before a deadline the pacer stops sleeping and spins.
    pub fn spin(&self) -> Duration {
        self.spin
    }

    /// The speed-up factor.
    pub fn speedup(&self) -> f64 {
        self.speedup
    }

    /// The harness tick (µs) the wall clock has reached.
    pub fn now_us(&self) -> u64 {
        (self.start.elapsed().as_secs_f64() * 1e6 * self.speedup) as u64
    }

    /// The wall-clock instant of harness tick `tick_us`.
    pub fn instant_of(&self, tick_us: u64) -> Instant {
        self.start + Duration::from_secs_f64(tick_us as f64 * 1e-6 / self.speedup)
    }

    /// Waits until tick `tick_us` and returns how late the wake-up was (wall-clock time past
    /// the deadline; zero if the deadline had not passed or was met exactly).
    pub fn wait_until(&self, tick_us: u64) -> Duration {
        let deadline = self.instant_of(tick_us);
        loop {
            let now = Instant::now();
            if now >= deadline {
                return now - deadline;
            }
            let left = deadline - now;
            if left > self.spin {
                std::thread::sleep(left - self.spin);
            } else {
                std::hint::spin_loop();
            }
        }
    }
}

/// Summary statistics of a series of durations.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Percentiles {
    /// Number of values.
    pub count: usize,
    /// Median (nearest rank).
    pub p50: Duration,
    /// 99th percentile (nearest rank).
    pub p99: Duration,
    /// Largest value.
    pub max: Duration,
}

impl fmt::Display for Percentiles {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "n = {}, p50 = {:.1} µs, p99 = {:.1} µs, max = {:.1} µs",
            self.count,
            self.p50.as_secs_f64() * 1e6,
            self.p99.as_secs_f64() * 1e6,
            self.max.as_secs_f64() * 1e6
        )
    }
}

/// A series of measured durations (latency, wake-up lateness) and the deadline misses among them.
#[derive(Debug, Clone, Default)]
pub struct TimingStats {
    values: Vec<Duration>,
    deadline: Option<Duration>,
    misses: u64,
}

impl TimingStats {
    /// An empty series without a deadline.
    pub fn new() -> Self {
        Self::default()
    }

    /// An empty series in which a value above `deadline` counts as a miss.
    pub fn with_deadline(deadline: Duration) -> Self {
        Self { values: Vec::new(), deadline: Some(deadline), misses: 0 }
    }

    /// Adds one value.
    pub fn push(&mut self, d: Duration) {
        if self.deadline.is_some_and(|dl| d > dl) {
            self.misses += 1;
        }
        self.values.push(d);
    }

    /// Values above the deadline.
    pub fn deadline_misses(&self) -> u64 {
        self.misses
    }

    /// Number of values.
    pub fn len(&self) -> usize {
        self.values.len()
    }

    /// Whether there are no values.
    pub fn is_empty(&self) -> bool {
        self.values.is_empty()
    }

    /// The values in the order they were pushed.
    pub fn values(&self) -> &[Duration] {
        &self.values
    }

    /// The values, sorted.
    pub fn sorted(&self) -> Vec<Duration> {
        let mut v = self.values.clone();
        v.sort_unstable();
        v
    }

    /// p50, p99 and max by the nearest-rank method (the value at rank ⌈p·n⌉), or `None` when
    /// empty.
    pub fn percentiles(&self) -> Option<Percentiles> {
        let v = self.sorted();
        let max = *v.last()?;
        let rank = |p| nearest_rank(&v, p).unwrap_or(max);
        Some(Percentiles { count: v.len(), p50: rank(0.50), p99: rank(0.99), max })
    }
}

/// The value at rank ⌈p·n⌉ (from 1) of the sorted values `sorted`, or `None` when empty.
pub fn nearest_rank(sorted: &[Duration], p: f64) -> Option<Duration> {
    let n = sorted.len();
    let rank = ((p * n as f64).ceil() as usize).clamp(1, n.max(1));
    sorted.get(rank - 1).copied()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lockstep_clock_marks_controller_and_sample_ticks() {
        let mut c = LockstepClock::new(50_000, 100_000, 100_000).unwrap();
        let mut ctrl = Vec::new();
        for _ in 0..5 {
            if c.is_controller_tick() {
                ctrl.push(c.now_us());
            }
            c.advance();
        }
        assert_eq!(ctrl, vec![0, 100_000, 200_000]);
        assert_eq!(c.now_us(), 250_000);
    }

    #[test]
    fn lockstep_clock_rejects_periods_the_step_does_not_divide() {
        let e = LockstepClock::new(30_000, 100_000, 90_000).unwrap_err();
        assert!(e.0.contains("controller_period_us = 100000"), "{e}");
        assert!(LockstepClock::new(0, 1, 1).is_err());
        assert!(LockstepClock::new(10, 100, 0).is_err());
    }

    #[test]
    fn nearest_rank_percentiles() {
        let mut s = TimingStats::with_deadline(Duration::from_micros(95));
        for us in (1..=100).rev() {
            s.push(Duration::from_micros(us));
        }
        let p = s.percentiles().unwrap();
        assert_eq!(p.count, 100);
        assert_eq!(p.p50, Duration::from_micros(50));
        assert_eq!(p.p99, Duration::from_micros(99));
        assert_eq!(p.max, Duration::from_micros(100));
        assert_eq!(s.deadline_misses(), 5);
        assert!(TimingStats::new().percentiles().is_none());
        let mut one = TimingStats::new();
        one.push(Duration::from_micros(7));
        assert_eq!(one.percentiles().unwrap().p99, Duration::from_micros(7));
    }

    /// The pacer never wakes early. (No upper bound is asserted: wake-up lateness depends on the
    /// machine's load and is what `hil run --clock realtime` reports, not something a test fixes.)
    #[test]
    fn pacer_never_wakes_before_the_deadline() {
        let p = Pacer::new(10.0, Duration::from_micros(200)).unwrap();
        for k in 1..=5u64 {
            let tick = k * 2_000;
            let _late = p.wait_until(tick);
            assert!(Instant::now() >= p.instant_of(tick));
            assert!(p.now_us() >= tick);
        }
        assert!(Pacer::new(0.0, Duration::ZERO).is_err());
        assert!(Pacer::new(f64::NAN, Duration::ZERO).is_err());
    }
}
