//! The real-time loop: paced by the wall clock (optionally ×N), the controller in its own
//! thread and loop, and the timing measured (docs/MODEL.md §7).
//!
//! The plant loop runs on the calling thread, the controller loop ([`controller_loop`]) on its
//! own; they meet only through a [`Transport`]. Each loop wakes at its next event: its own
//! period, or the moment the [`Impairer`] in front of its sending side has a frame due, so that
//! injected delays are not rounded up to a period. What is measured:
//!
//! - **end-to-end latency**: from the wall-clock instant of the sample's tick (the instant the
//!   sampled state stands for, so a late plant wake-up counts) to the instant the plant takes in
//!   the first command that answers it (`ActuatorCommand::answers_seq`), the moment the command
//!   is applied to the plant's actuators. The plant loop waits on its link between its steps and
//!   takes a command in when it arrives, so the latency is the controller's phase
//!   ([`LoopConfig::controller_phase_us`]), its compute and the link's transport and delays, not
//!   rounded up to a plant step. (The simulated hull feels the command from the next plant step
//!   on: the plant's zero-order hold of h_p, as in lockstep.)
//! - **controller wake-up lateness**: how late each period started against the ideal grid (the
//!   jitter of the controller period);
//! - **controller deadline misses**: periods whose step finished after the next period began;
//! - **plant wake-up lateness** and overruns likewise.
//!
//! Ticks passed to the sides are the nominal ticks of the grid (integer µs), never wall time.

use std::collections::HashMap;
use std::io::Write;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use protocol::{MAX_FRAME_LEN, ToController, ToPlant};

use crate::engine::clock::{Pacer, Percentiles, TimingStats};
use crate::engine::impair::Impairer;
use crate::engine::rt::{Conditions, ThreadConditions};
use crate::engine::run::{LoopConfig, RunError, RunSummary, Sink};
use crate::engine::sides::{ControllerSide, PlantSide};
use crate::engine::tick::{ControllerHalf, ControllerReport, PlantHalf, send_due};
use crate::link::Transport;

/// What the controller loop measured.
#[derive(Debug, Clone, Default)]
pub struct ControllerTiming {
    /// Periods run.
    pub steps: u64,
    /// Lateness of each period's start against the ideal grid.
    pub wake_lateness: TimingStats,
    /// Wall time from wake-up to the last frame handed to the link, per period.
    pub compute: TimingStats,
    /// Periods whose work finished after the next period began.
    pub deadline_misses: u64,
    /// Frames received that did not decode.
    pub decode_errors: u64,
    /// The digest of the controller's boundary (what a `--record` log of the run holds).
    pub digest: u64,
    /// The real-time conditions in force for the loop's thread.
    pub conditions: ThreadConditions,
}

/// What a real-time run measured.
#[derive(Debug, Clone)]
pub struct RealtimeSummary {
    /// Sample → command applied, per answered sample.
    pub latency: Option<Percentiles>,
    /// The same, every answered sample, in the order the commands were applied.
    pub latency_values: Vec<Duration>,
    /// The controller's phase against the sampling (µs).
    pub controller_phase_us: u64,
    /// The controller period (µs).
    pub controller_period_us: u64,
    /// The plant step (µs).
    pub plant_step_us: u64,
    /// Samples taken.
    pub samples: u64,
    /// Samples answered by a command that reached the plant. The rest were superseded (the
    /// controller's period came before the sample arrived, and a newer sample was there by the
    /// next one) or their command was lost on the link.
    pub answered: u64,
    /// Controller period start lateness.
    pub controller_wake: Option<Percentiles>,
    /// The same, every period in order, when the controller ran in this process (empty when it
    /// ran in another: only its percentiles come back).
    pub controller_wake_values: Vec<Duration>,
    /// Controller work per period.
    pub controller_compute: Option<Percentiles>,
    /// Controller periods that overran.
    pub controller_deadline_misses: u64,
    /// Controller periods run.
    pub controller_steps: u64,
    /// Plant step start lateness.
    pub plant_wake: Option<Percentiles>,
    /// The same, every plant step in order.
    pub plant_wake_values: Vec<Duration>,
    /// Plant steps that started more than one step late.
    pub plant_overruns: u64,
    /// Frames that did not decode, at the controller and at the plant.
    pub decode_errors: (u64, u64),
    /// The plant's tick when the loop ended (µs): the run's duration, or earlier if it was
    /// stopped ([`crate::engine::stop`]).
    pub end_us: u64,
    /// The digest of the controller's boundary ([`ControllerTiming::digest`]).
    pub digest: u64,
    /// The real-time conditions in force, the machine, and the refusals met.
    pub conditions: Conditions,
}

fn show(p: &Option<Percentiles>) -> String {
    p.map_or_else(|| "no data".into(), |p| p.to_string())
}

impl std::fmt::Display for ControllerTiming {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(f, "controller wake lateness {}", show(&self.wake_lateness.percentiles()))?;
        writeln!(f, "controller compute       {}", show(&self.compute.percentiles()))?;
        writeln!(f, "controller deadline miss {} of {} periods", self.deadline_misses, self.steps)?;
        write!(f, "controller decode errors {}", self.decode_errors)
    }
}

impl std::fmt::Display for RealtimeSummary {
    /// The plant's lines, and the controller's if it ran in this process.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(f, "latency sample→applied   {}", show(&self.latency))?;
        writeln!(f, "samples answered         {} of {}", self.answered, self.samples)?;
        writeln!(f, "plant wake lateness      {}", show(&self.plant_wake))?;
        writeln!(f, "plant overruns           {}", self.plant_overruns)?;
        write!(f, "plant decode errors      {}", self.decode_errors.1)?;
        if self.controller_steps > 0 {
            writeln!(f)?;
            writeln!(f, "controller wake lateness {}", show(&self.controller_wake))?;
            writeln!(f, "controller compute       {}", show(&self.controller_compute))?;
            writeln!(
                f,
                "controller deadline miss {} of {} periods",
                self.controller_deadline_misses, self.controller_steps
            )?;
            write!(f, "controller decode errors {}", self.decode_errors.0)?;
        }
        Ok(())
    }
}

impl RealtimeSummary {
    /// The counts of this run as a [`RunSummary`] (a real-time run counts no frames; its
    /// digest is that of this run's controller boundary, which another run of the same scenario
    /// will not repeat).
    pub fn run_summary(&self) -> RunSummary {
        RunSummary {
            end_us: self.end_us,
            digest: self.digest,
            controller_steps: self.controller_steps,
            decode_errors_at_controller: self.decode_errors.0,
            decode_errors_at_plant: self.decode_errors.1,
            ..RunSummary::default()
        }
    }

    /// This plant's summary with the controller's measurements of `r` filled in.
    pub fn with_controller(self, r: &ControllerReport) -> Self {
        RealtimeSummary {
            controller_wake: r.wake,
            controller_compute: r.compute,
            controller_deadline_misses: r.deadline_misses,
            controller_steps: r.steps,
            decode_errors: (r.decode_errors, self.decode_errors.1),
            digest: r.digest,
            conditions: Conditions { controller: r.conditions.clone(), ..self.conditions },
            ..self
        }
    }
}

impl ControllerTiming {
    /// What the controller side reports of a real-time run.
    pub fn report(&self) -> ControllerReport {
        ControllerReport {
            steps: self.steps,
            decode_errors: self.decode_errors,
            deadline_misses: self.deadline_misses,
            wake: self.wake_lateness.percentiles(),
            compute: self.compute.percentiles(),
            digest: self.digest,
            conditions: Some(self.conditions.clone()),
            ..ControllerReport::default()
        }
    }
}

/// How a real-time loop is paced and when it gives up.
#[derive(Debug, Clone, Copy)]
pub struct Pacing<'p> {
    /// The wall-clock grid of the run.
    pub pacer: &'p Pacer,
    /// Set (by another thread) to stop the loop before the end of the run; a stop request of
    /// the process ([`crate::engine::stop`]) stops it too.
    pub stop: Option<&'p AtomicBool>,
    /// Stop with [`RunError::PeerLost`] when no frame has arrived for this long (wall time).
    pub peer_timeout: Option<Duration>,
}

impl Pacing<'_> {
    fn stopped(&self) -> bool {
        crate::engine::stop::requested() || self.stop.is_some_and(|s| s.load(Ordering::Relaxed))
    }

    /// Waits for the next event of a loop whose next tick is `next_tick`: that tick, or earlier
    /// the moment `imp` has a frame due, which it then sends. Returns the wake-up's lateness
    /// when the tick has come, `None` when only frames were due.
    fn wait_for_tick(
        &self,
        next_tick: u64,
        imp: &mut Impairer,
        end: &mut dyn Transport,
    ) -> Result<Option<Duration>, RunError> {
        let ev = imp.next_due_us().map_or(next_tick, |d| d.min(next_tick));
        let late = self.pacer.wait_until(ev);
        send_due(imp, ev, end)?;
        Ok((ev >= next_tick).then_some(late))
    }
}

/// Takes in every frame waiting on `end` at `tick`, then checks the peer's silence.
struct Receiver {
    buf: [u8; MAX_FRAME_LEN],
    last_rx: Instant,
    peer_timeout: Option<Duration>,
}

impl Receiver {
    fn new(peer_timeout: Option<Duration>) -> Self {
        Self { buf: [0; MAX_FRAME_LEN], last_rx: Instant::now(), peer_timeout }
    }

    fn take_all(
        &mut self,
        end: &mut dyn Transport,
        tick_us: u64,
        mut deliver: impl FnMut(&[u8]) -> Result<(), RunError>,
    ) -> Result<(), RunError> {
        while let Some(n) =
            end.try_recv(&mut self.buf).map_err(|error| RunError::Link { tick_us, error })?
        {
            self.last_rx = Instant::now();
            deliver(&self.buf[..n])?;
        }
        match self.peer_timeout {
            Some(limit) if self.last_rx.elapsed() > limit => {
                Err(RunError::PeerLost { tick_us, silent: self.last_rx.elapsed() })
            }
            _ => Ok(()),
        }
    }
}

/// Runs `controller` on `end` in real time until `cfg.duration_us`, or until `pacing.stop` is
/// set. Its periods start at `cfg.controller_phase_us + k·h_c`, the ticks its side and the log
/// see. With `record`, the controller's boundary is logged as in lockstep (see
/// [`crate::link::record`]), so a real-time run can be replayed.
pub fn controller_loop<W: Write>(
    controller: &mut dyn ControllerSide,
    end: &mut dyn Transport,
    cfg: &LoopConfig,
    pacing: Pacing<'_>,
    record: Sink<'_, W>,
) -> Result<ControllerTiming, RunError> {
    cfg.check_realtime()?;
    let (conditions, _) = crate::engine::rt::apply_request(true);
    let pacer = pacing.pacer;
    let mut rx = Receiver::new(pacing.peer_timeout);
    let h_c = cfg.controller_period_us;
    let phase = cfg.controller_phase_us;
    let mut half = ControllerHalf::new(controller, cfg, record)?;
    let mut t = ControllerTiming {
        wake_lateness: TimingStats::with_deadline(Duration::from_secs_f64(
            h_c as f64 * 1e-6 / pacer.speedup(),
        )),
        conditions,
        ..Default::default()
    };
    // Period k runs at phase + k·h_c, for every k·h_c within the run.
    let mut next_tick = phase;
    while next_tick - phase < cfg.duration_us && !pacing.stopped() {
        let Some(late) = pacing.wait_for_tick(next_tick, &mut half.command, end)? else {
            continue;
        };
        let tick = next_tick;
        let woke = Instant::now();
        t.wake_lateness.push(late);
        rx.take_all(end, tick, |frame| half.deliver(tick, frame))?;
        half.step(tick)?;
        send_due(&mut half.command, tick, end)?;
        t.compute.push(woke.elapsed());
        if Instant::now() > pacer.instant_of(tick + h_c) {
            t.deadline_misses += 1;
        }
        next_tick += h_c;
    }
    t.steps = half.steps;
    t.decode_errors = half.intake.decode_errors;
    t.digest = half.boundary.digest();
    Ok(t)
}

/// Runs `plant` on this thread and `controller` on its own thread, over the two ends of one
/// link, in real time sped up by `speedup`, logging the controller's boundary to `record`.
pub fn run_realtime<C: ControllerSide + Send, T: Transport + Send, W: Write + Send>(
    plant: &mut dyn PlantSide,
    controller: &mut C,
    plant_end: &mut dyn Transport,
    controller_end: &mut T,
    cfg: &LoopConfig,
    speedup: f64,
    record: Sink<'_, W>,
) -> Result<RealtimeSummary, RunError> {
    crate::engine::rt::lock_requested_memory();
    let pacer = Pacer::new(speedup, Duration::from_micros(200)).map_err(RunError::Timing)?;
    cfg.check_realtime()?;
    let stop = AtomicBool::new(false);
    let plant_pacing = Pacing { pacer: &pacer, stop: None, peer_timeout: None };
    let controller_pacing = Pacing { stop: Some(&stop), ..plant_pacing };
    std::thread::scope(|s| {
        let ctrl =
            s.spawn(|| controller_loop(controller, controller_end, cfg, controller_pacing, record));
        let plant_result = plant_loop(plant, plant_end, cfg, plant_pacing);
        // The controller runs its periods to the end on its own; it is stopped early only if the
        // plant side failed (a stop request reaches both loops).
        if plant_result.is_err() {
            stop.store(true, Ordering::Relaxed);
        }
        let ctrl_result = ctrl.join().unwrap_or(Err(RunError::ControllerPanicked));
        let ctrl = ctrl_result?;
        Ok(RealtimeSummary {
            controller_wake_values: ctrl.wake_lateness.values().to_vec(),
            ..plant_result?.with_controller(&ctrl.report())
        })
    })
}

/// Runs `plant` on `end` in real time until `cfg.duration_us` or a stop (the plant half of
/// [`run_realtime`], for a controller in another thread or process). Between its steps it waits
/// on `end` and takes each command in as it arrives. The controller fields of the summary are
/// left empty.
pub fn plant_loop(
    plant: &mut dyn PlantSide,
    end: &mut dyn Transport,
    cfg: &LoopConfig,
    pacing: Pacing<'_>,
) -> Result<RealtimeSummary, RunError> {
    cfg.check_realtime()?;
    let machine = crate::engine::rt::Machine::read();
    let (plant_conditions, warnings) = crate::engine::rt::apply_request(false);
    let pacer = pacing.pacer;
    let mut rx = Receiver::new(pacing.peer_timeout);
    let h_p = cfg.plant_step_us;
    let mut half = PlantHalf::new(plant, cfg)?;
    let step_wall = Duration::from_secs_f64(h_p as f64 * 1e-6 / pacer.speedup());
    let mut wake = TimingStats::with_deadline(step_wall);
    let mut latency = TimingStats::new();
    let mut sampled_at: HashMap<u32, Instant> = HashMap::new();
    let mut samples = 0u64;
    // The plant's state is at `tick`; its next step starts there.
    let mut tick = 0u64;
    loop {
        // Until the wall clock reaches `tick`: commands as they arrive, sensor frames as they
        // fall due.
        let late = loop {
            rx.take_all(end, tick, |frame| {
                half.deliver(tick, frame, |m| {
                    if let ToPlant::Command(c) = m
                        && let Some(t0) = sampled_at.remove(&c.answers_seq)
                    {
                        latency.push(t0.elapsed());
                    }
                });
                Ok(())
            })?;
            let ev = half.sensor.next_due_us().map_or(tick, |d| d.min(tick));
            let deadline = pacer.instant_of(ev);
            let now = Instant::now();
            if now >= deadline {
                send_due(&mut half.sensor, ev, end)?;
                if ev >= tick {
                    break now - deadline;
                }
            } else if deadline - now > pacer.spin() {
                end.wait_readable(deadline - pacer.spin())
                    .map_err(|error| RunError::Link { tick_us: tick, error })?;
            } else {
                std::hint::spin_loop();
            }
        };
        if tick >= cfg.duration_us || pacing.stopped() {
            break;
        }
        wake.push(late);
        if tick.is_multiple_of(cfg.sample_period_us) {
            half.sample(tick, |out| {
                for m in out {
                    if let ToController::Sensor(s) = m {
                        sampled_at.insert(s.seq, pacer.instant_of(tick));
                        samples += 1;
                    }
                }
            })?;
            send_due(&mut half.sensor, tick, end)?;
        }
        half.step(tick, h_p);
        tick += h_p;
    }
    Ok(RealtimeSummary {
        latency: latency.percentiles(),
        latency_values: latency.values().to_vec(),
        controller_phase_us: cfg.controller_phase_us,
        controller_period_us: cfg.controller_period_us,
        plant_step_us: h_p,
        samples,
        answered: latency.len() as u64,
        controller_wake: None,
        controller_wake_values: Vec::new(),
        controller_compute: None,
        controller_deadline_misses: 0,
        controller_steps: 0,
        plant_wake: wake.percentiles(),
        plant_wake_values: wake.values().to_vec(),
        plant_overruns: wake.deadline_misses(),
        decode_errors: (0, half.intake.decode_errors),
        end_us: tick.min(cfg.duration_us),
        digest: 0,
        conditions: Conditions {
            requested: crate::engine::rt::request(),
            plant: plant_conditions,
            controller: None,
            machine,
            warnings,
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::fixture::{ToyController, ToyPlant};
    use crate::engine::impair::ImpairConfig;
    use crate::link::inproc_pair;

    /// Ten seconds of toy run at ×20 (0.5 s of wall time). Only counts and orderings are
    /// checked; no wall-clock bound is asserted, and nothing that depends on the machine's load
    /// (how many samples a late controller skipped, how many periods overran).
    #[test]
    fn realtime_loop_measures_latency_and_jitter() {
        let cfg = LoopConfig {
            duration_us: 10_000_000,
            command_link: ImpairConfig { latency_us: 30_000, ..Default::default() },
            ..Default::default()
        };
        let (mut p, mut c) = inproc_pair();
        let mut plant = ToyPlant::new(5.0, 0.0, 0.0);
        let mut ctrl = ToyController::new();
        let mut rec = crate::link::record::Recorder::new(Vec::new(), None).unwrap();
        let s = run_realtime(&mut plant, &mut ctrl, &mut p, &mut c, &cfg, 20.0, Some(&mut rec))
            .unwrap();
        // Whatever the timing did, the log of the run replays bit for bit.
        let log =
            crate::link::record::parse(&rec.finish().unwrap(), std::path::Path::new("rt")).unwrap();
        let r = crate::engine::replay::replay(&log, &mut ToyController::new()).unwrap();
        assert_eq!(r.steps, 100);
        assert_eq!(s.samples, 100);
        assert_eq!(s.controller_steps, 100);
        assert!(s.answered >= 1 && s.answered <= s.samples, "{s:?}");
        assert!(plant.commands >= 1);
        let lat = s.latency.unwrap();
        // The command path adds 30 ms of harness time (1.5 ms of wall time at ×20): no answer
        // can be faster.
        assert!(lat.p50 >= Duration::from_micros(1500), "{lat}");
        assert!(lat.p50 <= lat.p99 && lat.p99 <= lat.max);
        assert_eq!(s.controller_wake.unwrap().count, 100);
        assert_eq!(s.plant_wake.unwrap().count, 200);
        assert_eq!(s.decode_errors, (0, 0));
    }

    /// With perfect links and the controller's periods 50 ms (of harness time) after the
    /// samples, every sample is answered in the period after it: no answer can come before the
    /// period starts, and the median is the phase plus the compute and transport. At ×2 the
    /// phase is 25 ms of wall time, which a sample on a loaded machine still makes; the bound
    /// on the median (5 ms over the phase, against tens of µs on an idle machine) leaves room for
    /// the load, and nothing is asserted of the tail. Run over `p` and `c`.
    fn answers_every_sample_after_the_phase<T: Transport + Send>(mut p: T, mut c: T) {
        let cfg = LoopConfig {
            duration_us: 5_000_000,
            controller_phase_us: 50_000,
            ..Default::default()
        };
        let mut plant = ToyPlant::new(5.0, 0.0, 0.0);
        let s = run_realtime::<_, _, Vec<u8>>(
            &mut plant,
            &mut ToyController::new(),
            &mut p,
            &mut c,
            &cfg,
            2.0,
            None,
        )
        .unwrap();
        assert_eq!((s.samples, s.answered, s.controller_steps), (50, 50, 50), "{s:?}");
        let phase_wall = Duration::from_micros(25_000);
        assert!(s.latency_values.iter().all(|&l| l >= phase_wall), "{:?}", s.latency_values);
        let lat = s.latency.unwrap();
        assert!(lat.p50 < phase_wall + Duration::from_millis(5), "{lat}");
        assert_eq!(s.controller_wake_values.len(), 50);
        assert_eq!(s.plant_wake_values.len(), 100);
    }

    #[test]
    fn a_controller_phase_answers_every_sample_after_the_phase() {
        let (p, c) = inproc_pair();
        answers_every_sample_after_the_phase(p, c);
    }

    #[test]
    fn a_controller_phase_answers_every_sample_after_the_phase_over_udp() {
        let (p, c) = crate::link::udp::udp_pair().unwrap();
        answers_every_sample_after_the_phase(p, c);
    }

    #[test]
    fn a_phase_of_a_period_or_more_is_refused() {
        let cfg = LoopConfig { controller_phase_us: 100_000, ..Default::default() };
        let (mut p, mut c) = inproc_pair();
        let e = run_realtime::<_, _, Vec<u8>>(
            &mut ToyPlant::new(5.0, 0.0, 0.0),
            &mut ToyController::new(),
            &mut p,
            &mut c,
            &cfg,
            2.0,
            None,
        )
        .unwrap_err();
        assert!(e.to_string().contains("controller phase 100000 µs must be below"), "{e}");
        let (mut p, mut c) = inproc_pair();
        let e = crate::engine::lockstep::run_lockstep::<Vec<u8>>(
            &mut ToyPlant::new(5.0, 0.0, 0.0),
            &mut ToyController::new(),
            &mut p,
            &mut c,
            &LoopConfig { controller_phase_us: 5_000, ..Default::default() },
            None,
        )
        .unwrap_err();
        assert!(e.to_string().contains("applies to real-time runs only"), "{e}");
    }
}
