//! The lockstep loop: virtual time, deterministic, as fast as the CPU allows.
//!
//! One plant step at a time (see [`crate::engine::sides`] for the order of calls within a tick). Every
//! frame goes sender → [`Impairer`] → [`Transport`] → receiver. After handing frames to the
//! transport the loop waits until the other end has received exactly as many, so a transport
//! that delivers asynchronously (iceoryx2) gives the same run as the in-process channel. That
//! wait is bounded by a wall-clock watchdog ([`LoopConfig::link_timeout`]); the wall clock is
//! read for nothing else.

use std::io::Write;
use std::time::{Duration, Instant};

use protocol::MAX_FRAME_LEN;

use crate::engine::impair::Impairer;
use crate::engine::run::{LoopConfig, RunError, RunSummary, Sink};
use crate::engine::sides::{ControllerSide, PlantSide};
use crate::engine::stop;
use crate::engine::tick::{ControllerHalf, PlantHalf};
use crate::link::{Direction, Transport};

/// The two ends of the link of a one-process run, and the watchdog on their deliveries.
struct Wire<'w> {
    plant_end: &'w mut dyn Transport,
    controller_end: &'w mut dyn Transport,
    timeout: Duration,
    buf: [u8; MAX_FRAME_LEN],
}

impl Wire<'_> {
    /// Sends every frame `imp` has due by `now_us` in `direction` and takes as many from the
    /// other end, calling `deliver` with each received frame.
    fn pass_due(
        &mut self,
        now_us: u64,
        direction: Direction,
        imp: &mut Impairer,
        mut deliver: impl FnMut(&[u8]) -> Result<(), RunError>,
    ) -> Result<(), RunError> {
        let (tx, rx) = match direction {
            Direction::ToController => (&mut *self.plant_end, &mut *self.controller_end),
            Direction::ToPlant => (&mut *self.controller_end, &mut *self.plant_end),
        };
        let buf = &mut self.buf;
        let link = |error| RunError::Link { tick_us: now_us, error };
        let mut sent = 0usize;
        let mut received = 0usize;
        // Takes in one frame if one has arrived.
        let mut take = |received: &mut usize| -> Result<bool, RunError> {
            let Some(n) = rx.try_recv(buf).map_err(link)? else { return Ok(false) };
            *received += 1;
            deliver(&buf[..n])?;
            Ok(true)
        };
        // Take in what has arrived after every send, so that a burst of due frames larger than a
        // transport's buffer (iceoryx2's subscriber queue) cannot overflow it.
        while let Some(frame) = imp.pop_due(now_us) {
            tx.send(&frame).map_err(link)?;
            sent += 1;
            while received < sent && take(&mut received)? {}
        }
        let mut started: Option<Instant> = None;
        while received < sent {
            if !take(&mut received)? {
                let t0 = *started.get_or_insert_with(Instant::now);
                if t0.elapsed() > self.timeout {
                    return Err(RunError::Stalled { tick_us: now_us, direction, sent, received });
                }
                std::hint::spin_loop();
            }
        }
        Ok(())
    }
}

/// Runs `plant` and `controller` in lockstep for `cfg.duration_us`, the plant on `plant_end`
/// and the controller on `controller_end` (two ends of one link), logging to `record` if given.
/// A stop request ([`crate::engine::stop`]) ends the run before the next tick; the summary's
/// `end_us` then says where.
pub fn run_lockstep<W: Write>(
    plant: &mut dyn PlantSide,
    controller: &mut dyn ControllerSide,
    plant_end: &mut dyn Transport,
    controller_end: &mut dyn Transport,
    cfg: &LoopConfig,
    record: Sink<'_, W>,
) -> Result<RunSummary, RunError> {
    let mut clock = cfg.clock()?;
    let mut plant = PlantHalf::new(plant, cfg)?;
    let mut controller = ControllerHalf::new(controller, cfg, record)?;
    let mut wire =
        Wire { plant_end, controller_end, timeout: cfg.link_timeout, buf: [0; MAX_FRAME_LEN] };
    while clock.now_us() < cfg.duration_us && !stop::requested() {
        let t = clock.now_us();
        if clock.is_sample_tick() {
            plant.sample(t, |_| {})?;
        }
        if clock.is_controller_tick() {
            wire.pass_due(t, Direction::ToController, &mut plant.sensor, |frame| {
                controller.deliver(t, frame)
            })?;
            controller.step(t)?;
        }
        wire.pass_due(t, Direction::ToPlant, &mut controller.command, |frame| {
            plant.deliver(t, frame, |_| {});
            Ok(())
        })?;
        plant.step(t, cfg.plant_step_us);
        clock.advance();
    }
    Ok(plant.summary(clock.now_us()).with_controller(&controller.report()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::fixture::{ToyController, ToyPlant};
    use crate::engine::impair::ImpairConfig;
    use crate::link::inproc_pair;
    use crate::link::record::Recorder;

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
        let mut rec = Recorder::new(Vec::new(), None).unwrap();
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
