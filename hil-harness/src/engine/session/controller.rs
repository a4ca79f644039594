//! The controller side of a session: announces itself until the plant side answers, runs the
//! controller's half of every tick and reports at the end.

use std::io::Write;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use protocol::{Hello, MAX_FRAME_LEN, Role};

use crate::engine::clock::{Clock, Pacer};
use crate::engine::realtime::{Pacing, controller_loop};
use crate::engine::run::{LoopConfig, Sink};
use crate::engine::session::control::{self, Announce, Control, Peer};
use crate::engine::session::error::{Mismatch, SessionError};
use crate::engine::session::settings::parts;
use crate::engine::session::terms::{ANNOUNCE_EVERY, SPIN, Session};
use crate::engine::session::wait::{
    Step, Watch, WatchStop, barrier, doze, drain_frames, lost_or, open, refuse, stop_here,
    until_barrier,
};
use crate::engine::sides::ControllerSide;
use crate::engine::tick::ControllerReport;
use crate::engine::tick::{ControllerHalf, send_due};
use crate::link::ipc::{End, IpcEnd};

/// The controller side's start: announces until the plant answers. Returns the start instant.
fn controller_handshake(end: &mut IpcEnd, s: &Session) -> Result<u128, SessionError> {
    let t0 = Instant::now();
    let announce = Control::Announce(Announce {
        hello: Hello::new(Role::Controller),
        clock: s.clock,
        scenario_digest: s.scenario_digest,
        config_digest: s.config_digest,
    });
    let settings = parts(&s.settings);
    let mut last: Option<Instant> = None;
    loop {
        if last.is_none_or(|l| l.elapsed() >= ANNOUNCE_EVERY) {
            for p in &settings {
                control::send(end, p)?;
            }
            control::send(end, &announce)?;
            last = Some(Instant::now());
        }
        while let Some(bytes) = end.recv_control()? {
            match Control::decode(&bytes) {
                Ok(Control::Start { hello, start_unix_ns }) => {
                    if let Err(e) = hello.check(Role::Plant) {
                        return Err(refuse(end, Peer::Plant, Mismatch::Protocol(e)));
                    }
                    return Ok(start_unix_ns);
                }
                Ok(Control::Refuse(why)) => {
                    return Err(SessionError::RefusedBy { peer: Peer::Plant, why });
                }
                Ok(Control::Stop(_)) => return Err(SessionError::Stopped { peer: Peer::Plant }),
                Ok(_) => {}
                Err(e) => return Err(refuse(end, Peer::Plant, Mismatch::Unreadable(e))),
            }
        }
        if t0.elapsed() > s.connect_timeout {
            let (link, waited) = (s.link.clone(), s.connect_timeout);
            return Err(SessionError::NoPeer { peer: Peer::Plant, link, waited });
        }
        if crate::engine::stop::requested() {
            return Err(SessionError::Stopped { peer: Peer::Plant });
        }
        std::thread::sleep(Duration::from_millis(1));
    }
}

/// Runs the controller side of a session on link `s.link`: announces itself, runs the loop,
/// logs the controller's boundary to `record` and reports to the plant side. A stop request
/// ([`crate::engine::stop`]) here or on the plant side ends the loop early; the report covers
/// the steps run.
pub fn run_controller_side<W: Write>(
    controller: &mut dyn ControllerSide,
    cfg: &LoopConfig,
    s: &Session,
    record: Sink<'_, W>,
) -> Result<ControllerReport, SessionError> {
    if s.clock != Clock::Lockstep {
        crate::engine::rt::lock_requested_memory();
    }
    let mut end = open(s, End::Controller, "hil-controller")?;
    let start_ns = controller_handshake(&mut end, s)?;
    if s.announce_start {
        eprintln!("hil controller: started with `hil plant` on link `{}`", s.link);
    }
    let mut watch = Watch::new(Peer::Plant, s.peer_timeout, &end);
    let report = match s.clock {
        Clock::Lockstep => controller_lockstep(controller, &mut end, cfg, &mut watch, record)?,
        Clock::Realtime { speedup } => {
            let pacer = Pacer::starting_at_unix_ns(start_ns, speedup, SPIN)?;
            let peer_stopped = AtomicBool::new(false);
            let pacing = Pacing {
                pacer: &pacer,
                stop: Some(&peer_stopped),
                peer_timeout: Some(s.peer_timeout),
            };
            // Nothing but the plant's stop comes during the run; the rest of what it may send
            // (its bye) comes after the report.
            let mut wire = WatchStop::new(&mut end, &peer_stopped);
            let r = controller_loop(controller, &mut wire, cfg, pacing, record);
            let r = r.map_err(|e| lost_or(&end, e))?;
            if crate::engine::stop::requested() && !peer_stopped.load(Ordering::Relaxed) {
                control::send(&mut end, &Control::Stop(r.steps * cfg.controller_period_us))?;
            }
            r.report()
        }
    };
    control::send(&mut end, &Control::Done(report.clone()))?;
    // Stay until the plant has the report: its bye, or its end closed.
    watch.since = Instant::now();
    loop {
        match end.recv_control()?.map(|b| Control::decode(&b)) {
            Some(Ok(Control::Bye)) => break,
            Some(_) => {}
            None => {
                drain_frames(&mut end)?;
                match watch.check(&end, cfg.duration_us) {
                    // The plant closed its end: it has the report.
                    _ if end.peer_publishers() == 0 => break,
                    r => r?,
                }
                doze(&mut end, cfg.duration_us)?;
            }
        }
    }
    Ok(report)
}

/// The controller's lockstep loop: the order of calls of
/// [`crate::engine::lockstep::run_lockstep`], the plant's barrier awaited before every
/// controller step, and a barrier sent after the command frames of a plant tick when frames
/// were due at it or it is a controller tick: each barrier names the next such tick (the command
/// path's next frame due, or the next controller tick, whichever is first), and no frame is due
/// and nothing is sent at the ticks between. A stop asked for here is honoured at a barrier
/// tick, where the plant waits for it.
fn controller_lockstep<W: Write>(
    controller: &mut dyn ControllerSide,
    end: &mut IpcEnd,
    cfg: &LoopConfig,
    watch: &mut Watch,
    record: Sink<'_, W>,
) -> Result<ControllerReport, SessionError> {
    let mut clock = cfg.check_lockstep()?;
    let mut half = ControllerHalf::new(controller, cfg, record)?;
    let mut buf = [0u8; MAX_FRAME_LEN];
    let (h_p, h_c) = (cfg.plant_step_us, cfg.controller_period_us);
    // This side's next barrier.
    let mut next_us = 0;
    while clock.now_us() < cfg.duration_us {
        let t = clock.now_us();
        let barrier_tick = t >= next_us;
        if barrier_tick && stop_here(end, t)? {
            break;
        }
        if clock.is_controller_tick() {
            let step = until_barrier(end, &mut buf, watch, t, |frame| half.deliver(t, frame))?;
            if step == Step::PeerStopped {
                break;
            }
            half.step(t)?;
        }
        if barrier_tick {
            end.hold();
            send_due(&mut half.command, t, end)?;
            // Frames are pushed only at controller steps: until the next, the earliest frame
            // due is the command path's next, sent at the first plant tick at or after it.
            let next_controller_tick = (t / h_c + 1) * h_c;
            next_us = half
                .command
                .next_due_us()
                .map_or(next_controller_tick, |d| (d.div_ceil(h_p) * h_p).min(next_controller_tick))
                .max(t + h_p);
            barrier(end, t, next_us)?;
        }
        clock.advance();
    }
    Ok(half.report())
}
