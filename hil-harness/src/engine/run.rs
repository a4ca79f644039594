//! What every loop of the engine shares: what fixes a run ([`LoopConfig`]), why it stops
//! ([`RunError`]) and what it reports ([`RunSummary`]).

use std::time::Duration;

use crate::engine::clock::{LockstepClock, TimingError};
use crate::engine::impair::{ImpairConfig, ImpairConfigError, ImpairStats, Impairer};
use crate::engine::rng::SplitMix64;
use crate::link::record::Recorder;
use crate::link::{Direction, LinkError};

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
    /// Offset of the controller's periods against the plant's sampling (µs, below the period),
    /// real-time runs only: the controller runs at `phase + k·h_c` while the plant samples at
    /// `k·h_s`, so a sample taken at a period's start has `phase` to reach the controller
    /// before it runs (0: both at the same instant, and which goes first is a race).
    pub controller_phase_us: u64,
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
            controller_phase_us: 0,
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

    /// The checks of [`LoopConfig::clock`], and the controller's phase below its period (a
    /// real-time loop's configuration).
    pub fn check_realtime(&self) -> Result<(), RunError> {
        self.clock()?;
        if self.controller_phase_us >= self.controller_period_us {
            return Err(RunError::Timing(TimingError(format!(
                "controller phase {} µs must be below the controller period {} µs",
                self.controller_phase_us, self.controller_period_us
            ))));
        }
        Ok(())
    }

    /// The checks of [`LoopConfig::clock`], and no controller phase (a lockstep loop runs both
    /// sides on one grid of virtual time, where a phase means nothing).
    pub fn check_lockstep(&self) -> Result<LockstepClock, RunError> {
        if self.controller_phase_us != 0 {
            return Err(RunError::Timing(TimingError(format!(
                "a controller phase ({} µs) applies to real-time runs only",
                self.controller_phase_us
            ))));
        }
        self.clock()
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
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The timing configuration is unusable.
    #[error("timing: {0}")]
    Timing(TimingError),
    /// An impairment configuration is out of range.
    #[error("{direction} link: {error}")]
    Impair {
        /// Which path.
        direction: Direction,
        /// What is wrong.
        error: ImpairConfigError,
    },
    /// A side produced a message that cannot be framed.
    #[error("tick {tick_us} µs: {direction} message cannot be framed: {error}")]
    Encode {
        /// Tick (µs).
        tick_us: u64,
        /// Which path.
        direction: Direction,
        /// The protocol's reason.
        error: protocol::Error,
    },
    /// The transport failed.
    #[error("tick {tick_us} µs: {error}")]
    Link {
        /// Tick (µs).
        tick_us: u64,
        /// The transport's reason.
        error: LinkError,
    },
    /// Frames sent were not all received within the watchdog time.
    #[error("tick {tick_us} µs: {direction} link stalled: {sent} frames sent, {received} received")]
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
    #[error("writing the log: {0}")]
    Record(std::io::Error),
    /// Nothing arrived from the peer for longer than the allowed time (real-time runs).
    #[error("tick {tick_us} µs: peer lost: nothing received for {silent:?}")]
    PeerLost {
        /// Tick (µs).
        tick_us: u64,
        /// How long the peer had been silent.
        silent: Duration,
    },
    /// The controller's thread panicked (real-time runs in one process).
    #[error("the controller thread panicked")]
    ControllerPanicked,
}

/// What a finished run reports. [`RunSummary::default`] is the run that has not begun: every
/// count zero.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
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

/// A log sink the loop writes to, if any.
pub type Sink<'a, W> = Option<&'a mut Recorder<W>>;
