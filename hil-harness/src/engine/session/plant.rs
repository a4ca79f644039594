//! The plant side of a session: waits for the controller's announce, checks and answers it, runs
//! the plant's half of every tick and collects the controller's report.

use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use protocol::{Hello, MAX_FRAME_LEN, Role};

use crate::engine::clock::{Clock, Pacer};
use crate::engine::realtime::RealtimeSummary;
use crate::engine::realtime::{Pacing, plant_loop};
use crate::engine::run::{LoopConfig, RunSummary};
use crate::engine::session::control::{self, Announce, Control, Peer};
use crate::engine::session::error::{Mismatch, SessionError};
use crate::engine::session::settings::{Collected, differences};
use crate::engine::session::terms::{SPIN, Session};
use crate::engine::session::wait::{
    Step, Watch, WatchStop, barrier, doze, drain_frames, lost_or, open, refuse, stop_here,
    until_barrier,
};
use crate::engine::sides::PlantSide;
use crate::engine::tick::ControllerReport;
use crate::engine::tick::{PlantHalf, send_due};
use crate::link::ipc::{End, IpcEnd};

/// What the plant side got from a finished session.
#[derive(Debug, Clone)]
pub struct PlantOutcome {
    /// The run's summary: the plant's counts and the controller's report combined, as the
    /// one-process lockstep loop would give it (real time: only the counts both sides know).
    pub loop_summary: RunSummary,
    /// The real-time measurements, the controller's included (`None` in lockstep).
    pub realtime: Option<RealtimeSummary>,
    /// The controller side's report.
    pub report: ControllerReport,
    /// Wall time from the end of the handshake to the controller's report.
    pub wall: Duration,
}

/// How far ahead of the start message the real-time pacers start.
const START_AHEAD: Duration = Duration::from_millis(200);

/// How long the plant side waits for the rest of the controller's settings once it knows the
/// scenarios differ (they come every [`crate::engine::session::ANNOUNCE_EVERY`]); without them
/// the refusal names the digests only.
const SETTINGS_WAIT: Duration = Duration::from_secs(1);

/// Checks a controller's announce against this plant side's session; the error names the first
/// difference. The scenario comes before the controller configuration, which follows from it:
/// different scenario settings are named, and a different configuration under the same
/// scenario is a different database or build. `theirs` are the controller's settings, if all
/// arrived; `Ok(false)`: the scenarios differ but the settings are not all in yet.
fn check_announce(
    a: &Announce,
    s: &Session,
    theirs: Option<Vec<crate::engine::session::settings::Setting>>,
    give_up: bool,
) -> Result<bool, Mismatch> {
    a.hello.check(Role::Controller).map_err(Mismatch::Protocol)?;
    if a.clock != s.clock {
        return Err(Mismatch::Clock { controller: a.clock, plant: s.clock });
    }
    if a.scenario_digest != s.scenario_digest {
        if theirs.is_none() && !give_up {
            return Ok(false);
        }
        let differ = theirs.map_or_else(Vec::new, |t| differences(&s.settings, &t));
        return Err(Mismatch::Scenario {
            controller: a.scenario_digest,
            plant: s.scenario_digest,
            differ,
        });
    }
    if a.config_digest != s.config_digest {
        return Err(Mismatch::Config { controller: a.config_digest, plant: s.config_digest });
    }
    Ok(true)
}

fn unix_ns() -> u128 {
    SystemTime::now().duration_since(UNIX_EPOCH).map_or(0, |d| d.as_nanos())
}

/// The plant side's start: waits for the controller's announce, checks it and answers. Returns
/// the start instant (Unix ns; 0 in lockstep).
fn plant_handshake(end: &mut IpcEnd, s: &Session) -> Result<u128, SessionError> {
    let t0 = Instant::now();
    let mut theirs = Collected::default();
    let mut differs_since: Option<Instant> = None;
    loop {
        while let Some(bytes) = end.recv_control()? {
            let announce = match Control::decode(&bytes) {
                Ok(Control::Announce(a)) => a,
                Ok(Control::Settings { part, parts, bytes }) => {
                    theirs.take(part, parts, bytes);
                    continue;
                }
                Ok(_) => continue,
                Err(e) => return Err(refuse(end, Peer::Controller, Mismatch::Unreadable(e))),
            };
            let give_up = differs_since.is_some_and(|t| t.elapsed() > SETTINGS_WAIT);
            match check_announce(&announce, s, theirs.settings(), give_up) {
                Ok(true) => {}
                Ok(false) => {
                    differs_since.get_or_insert_with(Instant::now);
                    continue;
                }
                Err(why) => return Err(refuse(end, Peer::Controller, why)),
            }
            let start_unix_ns = match s.clock {
                Clock::Lockstep => 0,
                Clock::Realtime { .. } => unix_ns() + START_AHEAD.as_nanos(),
            };
            control::send(end, &Control::Start { hello: Hello::new(Role::Plant), start_unix_ns })?;
            return Ok(start_unix_ns);
        }
        if t0.elapsed() > s.connect_timeout {
            let (link, waited) = (s.link.clone(), s.connect_timeout);
            return Err(SessionError::NoPeer { peer: Peer::Controller, link, waited });
        }
        if crate::engine::stop::requested() {
            // A controller already announcing is told, so that it does not wait on.
            let _ = control::send(end, &Control::Stop(0));
            return Err(SessionError::Stopped { peer: Peer::Controller });
        }
        std::thread::sleep(Duration::from_millis(1));
    }
}

/// Runs the plant side of a session on link `s.link`: waits for the controller side, runs the
/// loop and collects the controller's report. `plant` holds what ran even when this fails (a
/// lost controller leaves a partial run). A stop request ([`crate::engine::stop`]) of either
/// side ends both before the same tick, or in real time each at its next tick; the summary's
/// `end_us` says where the plant stopped.
pub fn run_plant_side(
    plant: &mut dyn PlantSide,
    cfg: &LoopConfig,
    s: &Session,
) -> Result<PlantOutcome, SessionError> {
    if s.clock != Clock::Lockstep {
        crate::engine::rt::lock_requested_memory();
    }
    let mut end = open(s, End::Plant, "hil-plant")?;
    let start_ns = plant_handshake(&mut end, s)?;
    let t0 = Instant::now();
    if s.announce_start {
        eprintln!("hil plant: started with `hil controller` on link `{}`", s.link);
    }
    let mut watch = Watch::new(Peer::Controller, s.peer_timeout, &end);
    // The plant's part of the summary (the real-time loop's counts in real time).
    let (plant_part, realtime, kept) = match s.clock {
        Clock::Lockstep => (plant_lockstep(plant, &mut end, cfg, &mut watch)?, None, Vec::new()),
        Clock::Realtime { speedup } => {
            let pacer = Pacer::starting_at_unix_ns(start_ns, speedup, SPIN)?;
            let peer_stopped = AtomicBool::new(false);
            let pacing = Pacing {
                pacer: &pacer,
                stop: Some(&peer_stopped),
                peer_timeout: Some(s.peer_timeout),
            };
            let mut wire = WatchStop::new(&mut end, &peer_stopped);
            let r = plant_loop(plant, &mut wire, cfg, pacing);
            let kept = std::mem::take(&mut wire.kept);
            let r = r.map_err(|e| lost_or(&end, e))?;
            if r.end_us < cfg.duration_us && crate::engine::stop::requested() {
                control::send(&mut end, &Control::Stop(r.end_us))?;
            }
            (r.run_summary(), Some(r), kept)
        }
    };
    let report = controller_report(&mut end, &mut watch, plant_part.end_us, kept)?;
    let loop_summary = plant_part.with_controller(&report);
    let realtime = realtime.map(|r| r.with_controller(&report));
    Ok(PlantOutcome { loop_summary, realtime, report, wall: t0.elapsed() })
}

/// Waits for the controller's report at the end of the run (tick `end_us`) and acknowledges it;
/// `kept` are control messages the real-time loop already took, oldest first.
fn controller_report(
    end: &mut IpcEnd,
    watch: &mut Watch,
    end_us: u64,
    kept: Vec<Vec<u8>>,
) -> Result<ControllerReport, SessionError> {
    watch.since = Instant::now();
    let mut kept = kept.into_iter();
    let report = loop {
        let next = match kept.next() {
            Some(b) => Some(b),
            None => end.recv_control()?,
        };
        match next.map(|b| Control::decode(&b)) {
            Some(Ok(Control::Done(report))) => break report,
            Some(Ok(_)) => {}
            Some(Err(error)) => {
                return Err(SessionError::BadControl { peer: watch.peer, tick_us: end_us, error });
            }
            None => {
                drain_frames(end)?;
                watch.check(end, end_us)?;
                doze(end, end_us)?;
            }
        }
    };
    control::send(end, &Control::Bye)?;
    Ok(report)
}

/// The plant's lockstep loop: the order of calls of [`crate::engine::lockstep::run_lockstep`],
/// with a barrier after the sensor frames of every controller tick (the only ticks the plant
/// sends at), and the controller's barrier awaited before the plant steps at each tick the
/// controller's last barrier named; at the ticks between, no command is due.
fn plant_lockstep(
    plant: &mut dyn PlantSide,
    end: &mut IpcEnd,
    cfg: &LoopConfig,
    watch: &mut Watch,
) -> Result<RunSummary, SessionError> {
    let mut clock = cfg.check_lockstep()?;
    let mut half = PlantHalf::new(plant, cfg)?;
    let mut buf = [0u8; MAX_FRAME_LEN];
    // The controller's next barrier.
    let mut expect_us = 0;
    while clock.now_us() < cfg.duration_us {
        let t = clock.now_us();
        if stop_here(end, t)? {
            break;
        }
        if clock.is_sample_tick() {
            half.sample(t, |_| {})?;
        }
        if clock.is_controller_tick() {
            end.hold();
            send_due(&mut half.sensor, t, end)?;
            barrier(end, t, t + cfg.controller_period_us)?;
        }
        if t >= expect_us {
            // While the controller computes, the plant does what of its step it can.
            half.prepare_step();
            let step = until_barrier(end, &mut buf, watch, t, |frame| {
                half.deliver(t, frame, |_| {});
                Ok(())
            })?;
            match step {
                Step::Go(next_us) => expect_us = next_us,
                Step::PeerStopped => break,
            }
        }
        half.step(t, cfg.plant_step_us);
        clock.advance();
    }
    Ok(half.summary(clock.now_us()))
}
