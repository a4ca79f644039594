//! The lockstep loop: virtual time, deterministic, as fast as the CPU allows.
//!
//! One plant step at a time (see [`crate::engine::sides`] for the order of calls within a tick). Every
//! frame goes sender → [`Impairer`] → [`Transport`] → receiver. After handing frames to the
//! transport the loop waits until the other end has received exactly as many, so a transport
//! that delivers asynchronously (iceoryx2) gives the same run as the in-process channel. That
//! wait is bounded by a wall-clock watchdog ([`LoopConfig::link_timeout`]); the wall clock is
//! read for nothing else.

use std::fmt;
use std::io::Write;
use std::time::{Duration, Instant};

use protocol::{Fnv1a64, MAX_FRAME_LEN, ToController, ToPlant};

use crate::engine::clock::{LockstepClock, TimingError};
use crate::engine::impair::{ImpairConfig, ImpairConfigError, ImpairStats, Impairer};
use crate::engine::rng::SplitMix64;
use crate::engine::sides::{ControllerSide, PlantSide};
use crate::link::record::{RecordKind, Recorder};
use crate::link::{Direction, LinkError, Transport};

/// Random sub-stream of the sensor path (plant → controller).
pub const STREAM_SENSOR: u64 = 1;
/// Random sub-stream of the command path (controller → plant).
pub const STREAM_COMMAND: u64 = 2;

/// Everything that fixes a lockstep run.
#[derive(Debug, Clone, PartialEq)]
pub struct LoopConfig {
    /// Plant step h_p (µs).
    pub plant_step_us: u64,
    /// Controller period h_c (µs); a multiple of the plant step.
    pub controller_period_us: u64,
    /// Sensor sample period (µs); a multiple of the plant step.
    pub sample_period_us: u64,
    /// Length of the run (µs of virtual time).
    pub duration_us: u64,
    /// Seed of every random draw of the harness.
    pub seed: u64,
    /// Impairments of the sensor path.
    pub sensor_link: ImpairConfig,
    /// Impairments of the command path.
    pub command_link: ImpairConfig,
    /// Longest wall-clock wait for a transport to deliver frames already sent (a watchdog, not
    /// a timing requirement).
    pub link_timeout: Duration,
}

impl Default for LoopConfig {
    /// docs/MODEL.md §7 defaults: h_c = 0.1 s, h_p = 0.05 s, one sample per controller period,
    /// 60 s, seed 0, perfect links.
    fn default() -> Self {
        Self {
            plant_step_us: 50_000,
            controller_period_us: 100_000,
            sample_period_us: 100_000,
            duration_us: 60_000_000,
            seed: 0,
            sensor_link: ImpairConfig::default(),
            command_link: ImpairConfig::default(),
            link_timeout: Duration::from_secs(10),
        }
    }
}

impl LoopConfig {
    /// The lockstep clock of these periods.
    pub fn clock(&self) -> Result<LockstepClock, RunError> {
        LockstepClock::new(self.plant_step_us, self.controller_period_us, self.sample_period_us)
            .map_err(RunError::Timing)
    }

    /// The sensor path's impairer, on its own substream of the seed (every loop, in one
    /// process or two, must draw the same faults).
    pub fn sensor_impairer(&self) -> Result<Impairer, RunError> {
        Impairer::new(self.sensor_link.clone(), SplitMix64::substream(self.seed, STREAM_SENSOR))
            .map_err(|error| RunError::Impair { direction: Direction::ToController, error })
    }

    /// The command path's impairer, on its own substream of the seed.
    pub fn command_impairer(&self) -> Result<Impairer, RunError> {
        Impairer::new(self.command_link.clone(), SplitMix64::substream(self.seed, STREAM_COMMAND))
            .map_err(|error| RunError::Impair { direction: Direction::ToPlant, error })
    }
}

/// Why a run stopped.
#[derive(Debug)]
pub enum RunError {
    /// The timing configuration is unusable.
    Timing(TimingError),
    /// An impairment configuration is out of range.
    Impair {
        /// Which path.
        direction: Direction,
        /// What is wrong.
        error: ImpairConfigError,
    },
    /// A side produced a message that cannot be framed.
    Encode {
        /// Tick (µs).
        tick_us: u64,
        /// Which path.
        direction: Direction,
        /// The protocol's reason.
        error: protocol::Error,
    },
    /// The transport failed.
    Link {
        /// Tick (µs).
        tick_us: u64,
        /// The transport's reason.
        error: LinkError,
    },
    /// Frames sent were not all received within the watchdog time.
    Stalled {
        /// Tick (µs).
        tick_us: u64,
        /// Which path.
        direction: Direction,
        /// Frames sent.
        sent: usize,
        /// Frames received.
        received: usize,
    },
    /// The log could not be written.
    Record(std::io::Error),
    /// Nothing arrived from the peer for longer than the allowed time (real-time runs).
    PeerLost {
        /// Tick (µs).
        tick_us: u64,
        /// How long the peer had been silent.
        silent: Duration,
    },
}

impl fmt::Display for RunError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            RunError::Timing(e) => write!(f, "timing: {e}"),
            RunError::Impair { direction, error } => write!(f, "{direction} link: {error}"),
            RunError::Encode { tick_us, direction, error } => {
                write!(f, "tick {tick_us} µs: {direction} message cannot be framed: {error}")
            }
            RunError::Link { tick_us, error } => write!(f, "tick {tick_us} µs: {error}"),
            RunError::Stalled { tick_us, direction, sent, received } => write!(
                f,
                "tick {tick_us} µs: {direction} link stalled: {sent} frames sent, {received} received"
            ),
            RunError::Record(e) => write!(f, "writing the log: {e}"),
            RunError::PeerLost { tick_us, silent } => {
                write!(f, "tick {tick_us} µs: peer lost: nothing received for {silent:?}")
            }
        }
    }
}

impl std::error::Error for RunError {}

/// What a finished run reports.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RunSummary {
    /// Tick at which the run ended (µs).
    pub end_us: u64,
    /// Controller steps run.
    pub controller_steps: u64,
    /// Frames the controller took in.
    pub frames_to_controller: u64,
    /// Frames the plant took in.
    pub frames_to_plant: u64,
    /// Frames that did not decode, at the controller.
    pub decode_errors_at_controller: u64,
    /// Frames that did not decode, at the plant.
    pub decode_errors_at_plant: u64,
    /// What the sensor path's impairer did.
    pub sensor_link: ImpairStats,
    /// What the command path's impairer did.
    pub command_link: ImpairStats,
    /// FNV-1a (64 bit) over every (tick, kind, frame) at the controller's boundary, the same
    /// events a log holds: equal digests mean equal runs.
    pub digest: u64,
}

/// Feeds one event at the controller's boundary into `h`, as [`RunSummary::digest`] covers it.
pub(crate) fn feed_event(h: &mut Fnv1a64, tick_us: u64, kind: RecordKind, frame: &[u8]) {
    h.write_u64(tick_us);
    h.write(&[kind.code()]);
    h.write(&(frame.len() as u16).to_le_bytes());
    h.write(frame);
}

/// A log sink the loop writes to, if any.
pub type Sink<'a, W> = Option<&'a mut Recorder<W>>;

/// Sends every frame `imp` has due by `now_us` over `tx` and takes as many from `rx`, calling
/// `deliver` with each received frame.
#[allow(clippy::too_many_arguments)]
fn pass_due(
    now_us: u64,
    direction: Direction,
    imp: &mut Impairer,
    tx: &mut dyn Transport,
    rx: &mut dyn Transport,
    timeout: Duration,
    buf: &mut [u8; MAX_FRAME_LEN],
    mut deliver: impl FnMut(&[u8]) -> Result<(), RunError>,
) -> Result<(), RunError> {
    let mut sent = 0usize;
    let mut received = 0usize;
    // Take in what has arrived after every send, so that a burst of due frames larger than a
    // transport's buffer (iceoryx2's subscriber queue) cannot overflow it.
    while let Some(frame) = imp.pop_due(now_us) {
        tx.send(&frame).map_err(|error| RunError::Link { tick_us: now_us, error })?;
        sent += 1;
        while received < sent {
            match rx.try_recv(buf).map_err(|error| RunError::Link { tick_us: now_us, error })? {
                Some(n) => {
                    received += 1;
                    deliver(&buf[..n])?;
                }
                None => break,
            }
        }
    }
    let mut started: Option<Instant> = None;
    while received < sent {
        match rx.try_recv(buf).map_err(|error| RunError::Link { tick_us: now_us, error })? {
            Some(n) => {
                received += 1;
                deliver(&buf[..n])?;
            }
            None => {
                let t0 = *started.get_or_insert_with(Instant::now);
                if t0.elapsed() > timeout {
                    return Err(RunError::Stalled { tick_us: now_us, direction, sent, received });
                }
                std::hint::spin_loop();
            }
        }
    }
    Ok(())
}

/// Runs `plant` and `controller` in lockstep for `cfg.duration_us`, the plant on `plant_end`
/// and the controller on `controller_end` (two ends of one link), logging to `record` if given.
pub fn run_lockstep<W: Write>(
    plant: &mut dyn PlantSide,
    controller: &mut dyn ControllerSide,
    plant_end: &mut dyn Transport,
    controller_end: &mut dyn Transport,
    cfg: &LoopConfig,
    mut record: Sink<'_, W>,
) -> Result<RunSummary, RunError> {
    let mut clock = cfg.clock()?;
    let mut sensor = cfg.sensor_impairer()?;
    let mut command = cfg.command_impairer()?;

    let mut digest = Fnv1a64::new();
    let mut log = |tick_us: u64, kind: RecordKind, frame: &[u8], rec: &mut Sink<'_, W>| {
        feed_event(&mut digest, tick_us, kind, frame);
        match rec {
            Some(r) => r.record(tick_us, kind, frame).map_err(RunError::Record),
            None => Ok(()),
        }
    };

    let mut summary = RunSummary {
        end_us: 0,
        controller_steps: 0,
        frames_to_controller: 0,
        frames_to_plant: 0,
        decode_errors_at_controller: 0,
        decode_errors_at_plant: 0,
        sensor_link: ImpairStats::default(),
        command_link: ImpairStats::default(),
        digest: 0,
    };
    let mut to_ctrl: Vec<ToController> = Vec::new();
    let mut to_plant: Vec<ToPlant> = Vec::new();
    let mut enc = [0u8; MAX_FRAME_LEN];
    let mut buf = [0u8; MAX_FRAME_LEN];
    let mut scratch = [0u8; MAX_FRAME_LEN];

    while clock.now_us() < cfg.duration_us {
        let t = clock.now_us();
        if clock.is_sample_tick() {
            to_ctrl.clear();
            plant.sample(t, &mut to_ctrl);
            for m in &to_ctrl {
                let frame = m.encode_frame(&mut enc).map_err(|error| RunError::Encode {
                    tick_us: t,
                    direction: Direction::ToController,
                    error,
                })?;
                sensor.push(t, frame);
            }
        }
        if clock.is_controller_tick() {
            pass_due(
                t,
                Direction::ToController,
                &mut sensor,
                plant_end,
                controller_end,
                cfg.link_timeout,
                &mut buf,
                |frame| {
                    summary.frames_to_controller += 1;
                    log(t, RecordKind::Frame(Direction::ToController), frame, &mut record)?;
                    scratch[..frame.len()].copy_from_slice(frame);
                    match ToController::decode_frame(&mut scratch[..frame.len()]) {
                        Ok(m) => controller.receive(t, &m),
                        Err(_) => summary.decode_errors_at_controller += 1,
                    }
                    Ok(())
                },
            )?;
            to_plant.clear();
            controller.step(t, &mut to_plant);
            summary.controller_steps += 1;
            log(t, RecordKind::Step, &[], &mut record)?;
            for m in &to_plant {
                let frame = m.encode_frame(&mut enc).map_err(|error| RunError::Encode {
                    tick_us: t,
                    direction: Direction::ToPlant,
                    error,
                })?;
                log(t, RecordKind::Frame(Direction::ToPlant), frame, &mut record)?;
                command.push(t, frame);
            }
        }
        pass_due(
            t,
            Direction::ToPlant,
            &mut command,
            controller_end,
            plant_end,
            cfg.link_timeout,
            &mut buf,
            |frame| {
                summary.frames_to_plant += 1;
                scratch[..frame.len()].copy_from_slice(frame);
                match ToPlant::decode_frame(&mut scratch[..frame.len()]) {
                    Ok(m) => plant.receive(t, &m),
                    Err(_) => summary.decode_errors_at_plant += 1,
                }
                Ok(())
            },
        )?;
        plant.step(t, cfg.plant_step_us);
        clock.advance();
    }
    summary.end_us = clock.now_us();
    summary.sensor_link = sensor.stats();
    summary.command_link = command.stats();
    summary.digest = digest.finish();
    Ok(summary)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::fixture::{ToyController, ToyPlant};
    use crate::link::inproc_pair;

    fn faulty() -> LoopConfig {
        LoopConfig {
            duration_us: 120_000_000,
            seed: 7,
            sensor_link: ImpairConfig {
                latency_us: 20_000,
                jitter_us: 80_000,
                drop_prob: 0.05,
                burst_start_prob: 0.01,
                burst_mean_len_frames: 4.0,
                duplicate_prob: 0.03,
                reorder_prob: 0.03,
                reorder_extra_us: 150_000,
                stale_start_prob: 0.01,
                stale_len_frames: 5,
            },
            command_link: ImpairConfig {
                latency_us: 10_000,
                jitter_us: 30_000,
                drop_prob: 0.02,
                ..Default::default()
            },
            ..Default::default()
        }
    }

    fn run(cfg: &LoopConfig) -> (RunSummary, Vec<u8>, ToyPlant) {
        let (mut p, mut c) = inproc_pair();
        let mut plant = ToyPlant::new(10.0, -5.0, 0.2);
        let mut ctrl = ToyController::new();
        let mut rec = Recorder::new(Vec::new()).unwrap();
        let s = run_lockstep(&mut plant, &mut ctrl, &mut p, &mut c, cfg, Some(&mut rec)).unwrap();
        (s, rec.finish().unwrap(), plant)
    }

    #[test]
    fn toy_loop_closes_and_converges() {
        let cfg = LoopConfig { duration_us: 100_000_000, ..Default::default() };
        let (s, _, plant) = run(&cfg);
        assert_eq!(s.controller_steps, 1000);
        assert_eq!(plant.handshake, Some(protocol::HandshakeResult::Accepted));
        assert_eq!(s.decode_errors_at_controller + s.decode_errors_at_plant, 0);
        // Hello + 1000 samples in; HelloReply + 1000 commands out, all delivered.
        assert_eq!((s.frames_to_controller, s.frames_to_plant), (1001, 1001));
        assert!(plant.offset_m() < 11.2 / 100.0, "offset {} m", plant.offset_m());
        assert!(plant.heading_rad.abs() < 0.2 / 100.0, "heading {} rad", plant.heading_rad);
    }

    #[test]
    fn same_seed_is_bit_for_bit_the_same_run() {
        let cfg = faulty();
        let (a, log_a, _) = run(&cfg);
        let (b, log_b, _) = run(&cfg);
        assert_eq!(a, b);
        assert_eq!(log_a, log_b);
        // The faults really happened, or this test would prove nothing.
        let st = a.sensor_link;
        assert!(st.dropped > 0 && st.bursts > 0 && st.duplicated > 0, "{st:?}");
        assert!(st.reordered > 0 && st.frozen > 0, "{st:?}");
        let other = LoopConfig { seed: 8, ..cfg };
        let (c, log_c, _) = run(&other);
        assert_ne!(a.digest, c.digest);
        assert_ne!(log_a, log_c);
    }

    #[test]
    fn bad_timing_and_bad_impairments_are_refused() {
        let (mut p, mut c) = inproc_pair();
        let mut plant = ToyPlant::new(0.0, 0.0, 0.0);
        let mut ctrl = ToyController::new();
        let cfg = LoopConfig { controller_period_us: 70_000, ..Default::default() };
        let e =
            run_lockstep::<Vec<u8>>(&mut plant, &mut ctrl, &mut p, &mut c, &cfg, None).unwrap_err();
        assert!(matches!(e, RunError::Timing(_)), "{e}");
        let mut cfg = LoopConfig::default();
        cfg.command_link.drop_prob = -0.1;
        let e =
            run_lockstep::<Vec<u8>>(&mut plant, &mut ctrl, &mut p, &mut c, &cfg, None).unwrap_err();
        assert!(e.to_string().contains("controller→plant link: `drop_prob`"), "{e}");
    }
}
