//! One tick of a run, written once: the plant half and the controller half that every loop calls
//! (the one-process lockstep loop, the real-time loops and both sides of the two-process
//! session), so that their runs are equal by construction.
//!
//! A half is a side with what it sends into: [`PlantHalf`] owns the sensor path's [`Impairer`],
//! [`ControllerHalf`] the command path's. The loop owns the clock and the transports: it passes
//! the tick (`now_us`) to every call and moves the frames an impairer has due onto a transport
//! ([`send_due`]) and the frames a transport delivers into the other half. The halves frame what
//! their side sends, decode what it receives and count both; the controller half also writes the
//! controller's boundary to the log and feeds the digest ([`Boundary`]), in the one order of
//! [`crate::link::record`]: each frame taken in, the step, each frame the step sent.

use std::io::Write;

use protocol::{Fnv1a64, MAX_FRAME_LEN, ToController, ToPlant};
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

use crate::engine::clock::Percentiles;
use crate::engine::impair::{ImpairStats, Impairer};
use crate::engine::run::{LoopConfig, RunError, RunSummary, Sink};
use crate::engine::sides::{ControllerSide, PlantSide};
use crate::link::record::RecordKind;
use crate::link::{Direction, Transport};

/// Feeds one event at the controller's boundary into `h`, as [`RunSummary::digest`] covers it.
pub(crate) fn feed_event(h: &mut Fnv1a64, tick_us: u64, kind: RecordKind, frame: &[u8]) {
    h.write_u64(tick_us);
    h.write(&[kind.code()]);
    h.write(&(frame.len() as u16).to_le_bytes());
    h.write(frame);
}

/// Sends every frame `imp` has due by `now_us` over `tx`.
pub fn send_due(imp: &mut Impairer, now_us: u64, tx: &mut dyn Transport) -> Result<(), RunError> {
    while let Some(f) = imp.pop_due(now_us) {
        tx.send(&f).map_err(|error| RunError::Link { tick_us: now_us, error })?;
    }
    Ok(())
}

/// The buffers a half frames and decodes messages in.
struct Framer {
    enc: [u8; MAX_FRAME_LEN],
    scratch: [u8; MAX_FRAME_LEN],
}

impl Framer {
    fn new() -> Self {
        Self { enc: [0; MAX_FRAME_LEN], scratch: [0; MAX_FRAME_LEN] }
    }

    /// Frames `msg`, naming the tick and the path if it cannot be framed.
    fn encode<M: Serialize>(
        &mut self,
        msg: &M,
        tick_us: u64,
        direction: Direction,
    ) -> Result<&[u8], RunError> {
        protocol::encode_frame(msg, &mut self.enc).map_err(|error| RunError::Encode {
            tick_us,
            direction,
            error,
        })
    }

    /// Decodes a frame from a copy (decoding works in place; the caller's frame stays intact).
    fn decode<M: DeserializeOwned>(&mut self, frame: &[u8]) -> Option<M> {
        let copy = self.scratch.get_mut(..frame.len())?;
        copy.copy_from_slice(frame);
        protocol::decode_frame(copy).ok()
    }
}

/// What a half counts of the frames it takes in.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Intake {
    /// Frames taken in.
    pub frames: u64,
    /// Frames among them that did not decode.
    pub decode_errors: u64,
}

/// The plant's half of a tick.
pub struct PlantHalf<'a> {
    plant: &'a mut dyn PlantSide,
    /// The sensor path: the frames the plant sent, until they are due.
    pub sensor: Impairer,
    /// The frames the plant took in.
    pub intake: Intake,
    out: Vec<ToController>,
    framer: Framer,
}

impl<'a> PlantHalf<'a> {
    /// `plant` with the sensor path of `cfg`.
    pub fn new(plant: &'a mut dyn PlantSide, cfg: &LoopConfig) -> Result<Self, RunError> {
        let sensor = cfg.sensor_impairer()?;
        Ok(Self {
            plant,
            sensor,
            intake: Intake::default(),
            out: Vec::new(),
            framer: Framer::new(),
        })
    }

    /// Takes the plant's sample of `now_us` and frames each message into the sensor path;
    /// `seen` is shown the messages first (the real-time loop notes when each sample was taken).
    pub fn sample(
        &mut self,
        now_us: u64,
        seen: impl FnOnce(&[ToController]),
    ) -> Result<(), RunError> {
        self.out.clear();
        self.plant.sample(now_us, &mut self.out);
        seen(&self.out);
        for m in &self.out {
            let frame = self.framer.encode(m, now_us, Direction::ToController)?;
            self.sensor.push(now_us, frame);
        }
        Ok(())
    }

    /// Hands one frame from the command path to the plant; `seen` is shown the decoded message
    /// before the plant takes it (the real-time loop measures the latency of a command).
    pub fn deliver(&mut self, now_us: u64, frame: &[u8], seen: impl FnOnce(&ToPlant)) {
        self.intake.frames += 1;
        match self.framer.decode::<ToPlant>(frame) {
            Some(m) => {
                seen(&m);
                self.plant.receive(now_us, &m);
            }
            None => self.intake.decode_errors += 1,
        }
    }

    /// Does the command-independent part of the next step ahead ([`PlantSide::prepare_step`]).
    pub fn prepare_step(&mut self) {
        self.plant.prepare_step();
    }

    /// Advances the plant by `dt_us`.
    pub fn step(&mut self, now_us: u64, dt_us: u64) {
        self.plant.step(now_us, dt_us);
    }

    /// The plant's part of the run's summary at `end_us` (the controller's fields left zero;
    /// [`RunSummary::with_controller`] fills them in).
    pub fn summary(&self, end_us: u64) -> RunSummary {
        RunSummary {
            end_us,
            frames_to_plant: self.intake.frames,
            decode_errors_at_plant: self.intake.decode_errors,
            sensor_link: self.sensor.stats(),
            ..RunSummary::default()
        }
    }
}

/// The controller's boundary: the digest of its events and, if asked for, their log.
pub struct Boundary<'r, W: Write> {
    digest: Fnv1a64,
    record: Sink<'r, W>,
}

impl<'r, W: Write> Boundary<'r, W> {
    /// A boundary with nothing seen yet, logging to `record` if given.
    pub fn new(record: Sink<'r, W>) -> Self {
        Self { digest: Fnv1a64::new(), record }
    }

    /// One event: fed into the digest and written to the log.
    pub fn event(&mut self, tick_us: u64, kind: RecordKind, frame: &[u8]) -> Result<(), RunError> {
        feed_event(&mut self.digest, tick_us, kind, frame);
        match self.record.as_mut() {
            Some(r) => r.record(tick_us, kind, frame).map_err(RunError::Record),
            None => Ok(()),
        }
    }

    /// The digest of the events so far.
    pub fn digest(&self) -> u64 {
        self.digest.finish()
    }
}

/// What the controller side of a run reports at its end: its counts, and its timing when it ran
/// in real time.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct ControllerReport {
    /// Controller periods run.
    pub steps: u64,
    /// Frames the controller took in (lockstep).
    pub frames_in: u64,
    /// Frames that did not decode at the controller.
    pub decode_errors: u64,
    /// The digest of the controller's boundary (lockstep; 0 in real time).
    pub digest: u64,
    /// What the command path's impairer did (lockstep).
    pub command_link: ImpairStats,
    /// Periods that overran (real time).
    pub deadline_misses: u64,
    /// Lateness of the periods' start (real time).
    pub wake: Option<Percentiles>,
    /// Work per period (real time).
    pub compute: Option<Percentiles>,
    /// The real-time conditions in force for the controller loop's thread (real time).
    pub conditions: Option<crate::engine::rt::ThreadConditions>,
}

impl RunSummary {
    /// This summary (the plant's part) with the controller's counts of `r`.
    pub fn with_controller(self, r: &ControllerReport) -> Self {
        RunSummary {
            controller_steps: r.steps,
            frames_to_controller: r.frames_in,
            decode_errors_at_controller: r.decode_errors,
            command_link: r.command_link,
            digest: r.digest,
            ..self
        }
    }
}

/// The controller's half of a tick.
pub struct ControllerHalf<'a, 'r, W: Write> {
    controller: &'a mut dyn ControllerSide,
    /// The command path: the frames the controller sent, until they are due.
    pub command: Impairer,
    /// The log and digest of the controller's boundary.
    pub boundary: Boundary<'r, W>,
    /// The frames the controller took in.
    pub intake: Intake,
    /// Controller periods run.
    pub steps: u64,
    out: Vec<ToPlant>,
    framer: Framer,
}

impl<'a, 'r, W: Write> ControllerHalf<'a, 'r, W> {
    /// `controller` with the command path of `cfg`, logging its boundary to `record` if given.
    pub fn new(
        controller: &'a mut dyn ControllerSide,
        cfg: &LoopConfig,
        record: Sink<'r, W>,
    ) -> Result<Self, RunError> {
        Ok(Self {
            controller,
            command: cfg.command_impairer()?,
            boundary: Boundary::new(record),
            intake: Intake::default(),
            steps: 0,
            out: Vec::new(),
            framer: Framer::new(),
        })
    }

    /// Hands one frame from the sensor path to the controller (logged first, whether it decodes
    /// or not).
    pub fn deliver(&mut self, now_us: u64, frame: &[u8]) -> Result<(), RunError> {
        self.intake.frames += 1;
        self.boundary.event(now_us, RecordKind::Frame(Direction::ToController), frame)?;
        match self.framer.decode::<ToController>(frame) {
            Some(m) => self.controller.receive(now_us, &m),
            None => self.intake.decode_errors += 1,
        }
        Ok(())
    }

    /// Runs the controller's period at `now_us` and frames what it sends into the command path.
    pub fn step(&mut self, now_us: u64) -> Result<(), RunError> {
        self.out.clear();
        self.controller.step(now_us, &mut self.out);
        self.steps += 1;
        self.boundary.event(now_us, RecordKind::Step, &[])?;
        for m in &self.out {
            let frame = self.framer.encode(m, now_us, Direction::ToPlant)?;
            self.boundary.event(now_us, RecordKind::Frame(Direction::ToPlant), frame)?;
            self.command.push(now_us, frame);
        }
        Ok(())
    }

    /// The controller's counts so far, as its side reports them in lockstep.
    pub fn report(&self) -> ControllerReport {
        ControllerReport {
            steps: self.steps,
            frames_in: self.intake.frames,
            decode_errors: self.intake.decode_errors,
            digest: self.boundary.digest(),
            command_link: self.command.stats(),
            ..ControllerReport::default()
        }
    }
}
