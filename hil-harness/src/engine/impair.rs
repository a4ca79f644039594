//! Seeded link impairments, applied in virtual time in front of any [`crate::link::Transport`].
//!
//! An [`Impairer`] sits on the sending side of one direction of a link. The sender
//! [`Impairer::push`]es each frame at its send tick; the impairer decides, from its own seeded
//! stream, whether the frame is lost, frozen, duplicated or held back, and when each copy
//! becomes due. The loop [`Impairer::pop_due`]s the frames due by the receiver's poll tick and
//! hands them to the transport. Because the impairer knows nothing of the transport, the same
//! seed gives the same faults over the in-process channel and over iceoryx2.
//!
//! The faults (docs/MODEL.md §7), in the order they are decided for each pushed frame:
//!
//! 1. **Burst loss** (Gilbert's two-state model): in the good state a frame starts a burst with
//!    probability `burst_start_prob`; in a burst every frame is lost and each later frame ends the
//!    burst (and passes) with probability `1 / burst_mean_len_frames`, so burst lengths are
//!    geometric with mean `burst_mean_len_frames`.
//! 2. **Bernoulli loss** with probability `drop_prob`.
//! 3. **Frozen (stale) value**: with probability `stale_start_prob` the frame is replaced by the
//!    last frame that passed, and so are the next `stale_len_frames − 1` frames: the receiver
//!    sees a sensor that stopped updating (old sequence number and tick inside).
//! 4. **Delay**: `latency_us` plus a uniform draw in `0..=jitter_us`. Jitter larger than the
//!    sending period lets frames overtake each other, as on a real network.
//! 5. **Reordering**: with probability `reorder_prob` the frame is held back a further
//!    `reorder_extra_us`, so frames sent after it overtake it.
//! 6. **Duplication**: with probability `duplicate_prob` a second copy is delivered, with its
//!    own jitter draw.
//!
//! Every frame consumes exactly seven draws whatever the outcome, so changing one probability
//! does not shift the random stream of the other faults.

use std::cmp::Reverse;
use std::collections::BinaryHeap;
use std::fmt;

use serde::{Deserialize, Serialize};

use crate::engine::rng::SplitMix64;

/// The impairments of one direction of a link. All default to a perfect link.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct ImpairConfig {
    /// Fixed latency added to every frame (µs).
    pub latency_us: u64,
    /// Upper bound of the uniform random delay added to the latency (µs).
    pub jitter_us: u64,
    /// Probability that a frame is lost on its own (Bernoulli), in [0, 1].
    pub drop_prob: f64,
    /// Probability that a frame starts a burst of losses, in [0, 1].
    pub burst_start_prob: f64,
    /// Mean length of a burst of losses (frames, ≥ 1). Used only when `burst_start_prob > 0`.
    pub burst_mean_len_frames: f64,
    /// Probability that a frame is delivered twice, in [0, 1].
    pub duplicate_prob: f64,
    /// Probability that a frame is held back by `reorder_extra_us`, in [0, 1].
    pub reorder_prob: f64,
    /// Extra delay of a held-back frame (µs).
    pub reorder_extra_us: u64,
    /// Probability that a frame starts a run of frozen frames, in [0, 1].
    pub stale_start_prob: f64,
    /// Length of a run of frozen frames (frames, ≥ 1 when `stale_start_prob > 0`).
    pub stale_len_frames: u32,
}

/// A configuration value out of its range; names the field.
#[derive(Debug, Clone, PartialEq)]
pub struct ImpairConfigError {
    /// The field's name.
    pub field: &'static str,
    /// What is wrong with it.
    pub problem: String,
}

impl fmt::Display for ImpairConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "`{}`: {}", self.field, self.problem)
    }
}

impl std::error::Error for ImpairConfigError {}

impl ImpairConfig {
    /// Checks every field's range.
    pub fn validate(&self) -> Result<(), ImpairConfigError> {
        let probs = [
            ("drop_prob", self.drop_prob),
            ("burst_start_prob", self.burst_start_prob),
            ("duplicate_prob", self.duplicate_prob),
            ("reorder_prob", self.reorder_prob),
            ("stale_start_prob", self.stale_start_prob),
        ];
        for (field, p) in probs {
            if !(0.0..=1.0).contains(&p) {
                return Err(ImpairConfigError {
                    field,
                    problem: format!("{p} is not a probability in [0, 1]"),
                });
            }
        }
        if self.burst_start_prob > 0.0
            && !(self.burst_mean_len_frames.is_finite() && self.burst_mean_len_frames >= 1.0)
        {
            return Err(ImpairConfigError {
                field: "burst_mean_len_frames",
                problem: format!(
                    "{} must be a finite number ≥ 1 when burst_start_prob > 0",
                    self.burst_mean_len_frames
                ),
            });
        }
        if self.stale_start_prob > 0.0 && self.stale_len_frames == 0 {
            return Err(ImpairConfigError {
                field: "stale_len_frames",
                problem: "must be ≥ 1 when stale_start_prob > 0".into(),
            });
        }
        Ok(())
    }
}

/// What an impairer did, frame by frame.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct ImpairStats {
    /// Frames pushed by the sender.
    pub pushed: u64,
    /// Frames lost on their own (Bernoulli).
    pub dropped: u64,
    /// Frames lost in bursts.
    pub dropped_in_burst: u64,
    /// Bursts started.
    pub bursts: u64,
    /// Frames replaced by the last frame that passed.
    pub frozen: u64,
    /// Frames held back for reordering.
    pub reordered: u64,
    /// Extra copies made.
    pub duplicated: u64,
    /// Frames handed out by [`Impairer::pop_due`] (copies included).
    pub delivered: u64,
}

/// One direction's impairments with their random stream and the frames in flight.
#[derive(Debug, Clone)]
pub struct Impairer {
    cfg: ImpairConfig,
    rng: SplitMix64,
    /// Frames in flight, earliest due first; ties go in push order.
    queue: BinaryHeap<Reverse<(u64, u64, Vec<u8>)>>,
    order: u64,
    in_burst: bool,
    stale_left: u32,
    last_passed: Option<Vec<u8>>,
    stats: ImpairStats,
}

impl Impairer {
    /// An impairer with a validated configuration and its own random stream.
    pub fn new(cfg: ImpairConfig, rng: SplitMix64) -> Result<Self, ImpairConfigError> {
        cfg.validate()?;
        Ok(Self {
            cfg,
            rng,
            queue: BinaryHeap::new(),
            order: 0,
            in_burst: false,
            stale_left: 0,
            last_passed: None,
            stats: ImpairStats::default(),
        })
    }

    /// A perfect link: every frame due at its push tick, in order.
    pub fn perfect() -> Self {
        Self {
            cfg: ImpairConfig::default(),
            rng: SplitMix64::new(0),
            queue: BinaryHeap::new(),
            order: 0,
            in_burst: false,
            stale_left: 0,
            last_passed: None,
            stats: ImpairStats::default(),
        }
    }

    fn enqueue(&mut self, due_us: u64, frame: Vec<u8>) {
        self.queue.push(Reverse((due_us, self.order, frame)));
        self.order += 1;
    }

    /// Takes the frame the sender sends at `now_us`.
    pub fn push(&mut self, now_us: u64, frame: &[u8]) {
        self.stats.pushed += 1;
        let c = &self.cfg;
        // Seven draws for every frame, whatever happens to it (see the module docs).
        let u_burst = self.rng.next_f64();
        let u_drop = self.rng.next_f64();
        let u_stale = self.rng.next_f64();
        let jitter = self.rng.next_below_inclusive(c.jitter_us);
        let u_reorder = self.rng.next_f64();
        let u_dup = self.rng.next_f64();
        let jitter_dup = self.rng.next_below_inclusive(c.jitter_us);

        if self.in_burst {
            if u_burst < 1.0 / c.burst_mean_len_frames {
                self.in_burst = false;
            }
        } else if u_burst < c.burst_start_prob {
            self.in_burst = true;
            self.stats.bursts += 1;
        }
        if self.in_burst {
            self.stats.dropped_in_burst += 1;
            return;
        }
        if u_drop < c.drop_prob {
            self.stats.dropped += 1;
            return;
        }
        let content = match (&self.last_passed, self.stale_left) {
            (Some(old), left) if left > 0 => {
                self.stale_left -= 1;
                self.stats.frozen += 1;
                old.clone()
            }
            (Some(old), _) if u_stale < c.stale_start_prob => {
                self.stale_left = c.stale_len_frames.saturating_sub(1);
                self.stats.frozen += 1;
                old.clone()
            }
            _ => {
                self.last_passed = Some(frame.to_vec());
                frame.to_vec()
            }
        };
        let mut due = now_us.saturating_add(c.latency_us).saturating_add(jitter);
        if u_reorder < c.reorder_prob {
            due = due.saturating_add(c.reorder_extra_us);
            self.stats.reordered += 1;
        }
        let dup_due = now_us.saturating_add(c.latency_us).saturating_add(jitter_dup);
        let duplicate = u_dup < c.duplicate_prob;
        if duplicate {
            self.stats.duplicated += 1;
            self.enqueue(due, content.clone());
            self.enqueue(dup_due, content);
        } else {
            self.enqueue(due, content);
        }
    }

    /// The next frame due at or before `now_us`, earliest first.
    pub fn pop_due(&mut self, now_us: u64) -> Option<Vec<u8>> {
        match self.queue.peek() {
            Some(Reverse((due, _, _))) if *due <= now_us => {}
            _ => return None,
        }
        let Reverse((_, _, frame)) = self.queue.pop()?;
        self.stats.delivered += 1;
        Some(frame)
    }

    /// The tick at which the earliest frame in flight is due.
    pub fn next_due_us(&self) -> Option<u64> {
        self.queue.peek().map(|Reverse((due, _, _))| *due)
    }

    /// Frames in flight.
    pub fn in_flight(&self) -> usize {
        self.queue.len()
    }

    /// What happened so far.
    pub fn stats(&self) -> ImpairStats {
        self.stats
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(
        cfg: ImpairConfig,
        seed: u64,
        n: u64,
        period_us: u64,
    ) -> (Vec<(u64, Vec<u8>)>, ImpairStats) {
        let mut imp = Impairer::new(cfg, SplitMix64::new(seed)).unwrap();
        let mut out = Vec::new();
        for k in 0..n + 1000 {
            let t = k * period_us;
            if k < n {
                imp.push(t, &k.to_le_bytes());
            }
            while let Some(f) = imp.pop_due(t) {
                out.push((t, f));
            }
        }
        assert_eq!(imp.in_flight(), 0);
        (out, imp.stats())
    }

    fn id(f: &[u8]) -> u64 {
        u64::from_le_bytes(f.try_into().unwrap())
    }

    #[test]
    fn perfect_link_delivers_everything_at_once_in_order() {
        let (out, st) = run(ImpairConfig::default(), 1, 100, 10);
        assert_eq!(out.len(), 100);
        for (k, (t, f)) in out.iter().enumerate() {
            assert_eq!((*t, id(f)), (k as u64 * 10, k as u64));
        }
        assert_eq!(st.delivered, 100);
    }

    #[test]
    fn latency_and_jitter_stay_in_bounds() {
        let cfg = ImpairConfig { latency_us: 30, jitter_us: 7, ..Default::default() };
        let mut imp = Impairer::new(cfg, SplitMix64::new(3)).unwrap();
        let mut delays = Vec::new();
        for k in 0..2000u64 {
            let t0 = k * 1000;
            imp.push(t0, &[1]);
            let due = imp.next_due_us().unwrap();
            delays.push(due - t0);
            assert!(imp.pop_due(due - 1).is_none());
            assert!(imp.pop_due(due).is_some());
        }
        assert_eq!(*delays.iter().min().unwrap(), 30);
        assert_eq!(*delays.iter().max().unwrap(), 37);
    }

    #[test]
    fn bernoulli_loss_rate_matches_probability() {
        let cfg = ImpairConfig { drop_prob: 0.2, ..Default::default() };
        let (out, st) = run(cfg, 11, 20_000, 1);
        assert_eq!(out.len() as u64 + st.dropped, 20_000);
        // 20 000 draws, p = 0.2: the standard deviation of the count is 57, so ±300 is 5σ.
        assert!((st.dropped as i64 - 4000).abs() < 300, "{st:?}");
    }

    #[test]
    fn bursts_have_the_configured_mean_length() {
        let cfg = ImpairConfig {
            burst_start_prob: 0.01,
            burst_mean_len_frames: 5.0,
            ..Default::default()
        };
        let (out, st) = run(cfg, 5, 100_000, 1);
        assert_eq!(out.len() as u64 + st.dropped_in_burst, 100_000);
        let mean = st.dropped_in_burst as f64 / st.bursts as f64;
        // About 830 bursts of geometric length with mean 5 and s.d. 4.5: the mean's s.d. is 0.16.
        assert!((mean - 5.0).abs() < 0.8, "mean burst {mean}, {st:?}");
        // Losses are in runs: check that consecutive losses exist (ids jump by more than one).
        let ids: Vec<u64> = out.iter().map(|(_, f)| id(f)).collect();
        assert!(ids.windows(2).any(|w| w[1] - w[0] > 3));
    }

    #[test]
    fn duplicates_and_frozen_frames_repeat_earlier_content() {
        let cfg = ImpairConfig {
            duplicate_prob: 0.1,
            stale_start_prob: 0.05,
            stale_len_frames: 3,
            ..Default::default()
        };
        let (out, st) = run(cfg, 9, 10_000, 1);
        assert_eq!(out.len() as u64, 10_000 + st.duplicated);
        let ids: Vec<u64> = out.iter().map(|(_, f)| id(f)).collect();
        let repeats = ids.windows(2).filter(|w| w[1] == w[0]).count() as u64;
        assert_eq!(repeats, st.duplicated + st.frozen, "{st:?}");
        assert!(st.frozen > 0 && st.duplicated > 0);
        // Frozen content never runs ahead of what was sent.
        for (k, (t, f)) in out.iter().enumerate() {
            assert!(id(f) <= *t, "frame {k}");
        }
    }

    #[test]
    fn reordered_frames_are_overtaken() {
        let cfg = ImpairConfig { reorder_prob: 0.1, reorder_extra_us: 5, ..Default::default() };
        let (out, st) = run(cfg, 21, 5_000, 1);
        assert_eq!(out.len(), 5_000);
        let inversions = out.windows(2).filter(|w| id(&w[1].1) < id(&w[0].1)).count();
        assert!(inversions > 0 && st.reordered > 0);
        let mut ids: Vec<u64> = out.iter().map(|(_, f)| id(f)).collect();
        ids.sort_unstable();
        assert_eq!(ids, (0..5_000).collect::<Vec<_>>(), "nothing lost or invented");
    }

    #[test]
    fn same_seed_same_faults_other_seed_other_faults() {
        let cfg = ImpairConfig {
            latency_us: 3,
            jitter_us: 4,
            drop_prob: 0.1,
            burst_start_prob: 0.02,
            burst_mean_len_frames: 3.0,
            duplicate_prob: 0.05,
            reorder_prob: 0.05,
            reorder_extra_us: 6,
            stale_start_prob: 0.02,
            stale_len_frames: 2,
        };
        let a = run(cfg.clone(), 42, 3000, 2);
        let b = run(cfg.clone(), 42, 3000, 2);
        let c = run(cfg, 43, 3000, 2);
        assert_eq!(a, b);
        assert_ne!(a.0, c.0);
    }

    #[test]
    fn out_of_range_values_name_the_field() {
        let e = ImpairConfig { drop_prob: 1.5, ..Default::default() }.validate().unwrap_err();
        assert_eq!(e.field, "drop_prob");
        let e =
            ImpairConfig { duplicate_prob: f64::NAN, ..Default::default() }.validate().unwrap_err();
        assert_eq!(e.field, "duplicate_prob");
        let e = ImpairConfig {
            burst_start_prob: 0.1,
            burst_mean_len_frames: 0.5,
            ..Default::default()
        }
        .validate()
        .unwrap_err();
        assert_eq!(e.field, "burst_mean_len_frames");
        let e =
            ImpairConfig { stale_start_prob: 0.1, ..Default::default() }.validate().unwrap_err();
        assert_eq!(e.field, "stale_len_frames");
    }
}
