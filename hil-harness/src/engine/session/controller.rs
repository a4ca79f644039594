//! The controller side of a session: announces itself until the plant side answers, runs the
//! controller's half of every tick and reports at the end.

use std::io::Write;
use std::time::{Duration, Instant};

use protocol::{Hello, MAX_FRAME_LEN, Role};

use crate::engine::clock::{Clock, Pacer};
use crate::engine::realtime::{Pacing, controller_loop};
use crate::engine::run::{LoopConfig, Sink};
use crate::engine::session::control::{self, Announce, Control, Peer};
use crate::engine::session::error::{Mismatch, SessionError};
use crate::engine::session::terms::{ANNOUNCE_EVERY, SPIN, Session};
use crate::engine::session::wait::{
    Watch, barrier, drain_frames, lost_or, open, refuse, until_barrier,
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
    let mut last: Option<Instant> = None;
    loop {
        if last.is_none_or(|l| l.elapsed() >= ANNOUNCE_EVERY) {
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
                Ok(_) => {}
                Err(e) => return Err(refuse(end, Peer::Plant, Mismatch::Unreadable(e))),
            }
        }
        if t0.elapsed() > s.connect_timeout {
            let (link, waited) = (s.link.clone(), s.connect_timeout);
            return Err(SessionError::NoPeer { peer: Peer::Plant, link, waited });
        }
        std::thread::sleep(Duration::from_millis(1));
    }
}

/// Runs the controller side of a session on link `s.link`: announces itself, runs the loop,
/// logs the controller's boundary to `record` and reports to the plant side.
pub fn run_controller_side<W: Write>(
    controller: &mut dyn ControllerSide,
    cfg: &LoopConfig,
    s: &Session,
    record: Sink<'_, W>,
) -> Result<ControllerReport, SessionError> {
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
            let pacing = Pacing { pacer: &pacer, stop: None, peer_timeout: Some(s.peer_timeout) };
            controller_loop(controller, &mut end, cfg, pacing, record)
                .map_err(|e| lost_or(&end, e))?
                .report()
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
                std::thread::sleep(Duration::from_micros(100));
            }
        }
    }
    Ok(report)
}

/// The controller's lockstep loop: the order of calls of
/// [`crate::engine::lockstep::run_lockstep`], the plant's barrier awaited before every
/// controller step and a barrier sent after the command frames of every plant tick.
fn controller_lockstep<W: Write>(
    controller: &mut dyn ControllerSide,
    end: &mut IpcEnd,
    cfg: &LoopConfig,
    watch: &mut Watch,
    record: Sink<'_, W>,
) -> Result<ControllerReport, SessionError> {
    let mut clock = cfg.clock()?;
    let mut half = ControllerHalf::new(controller, cfg, record)?;
    let mut buf = [0u8; MAX_FRAME_LEN];
    while clock.now_us() < cfg.duration_us {
        let t = clock.now_us();
        if clock.is_controller_tick() {
            until_barrier(end, &mut buf, watch, t, |frame| half.deliver(t, frame))?;
            half.step(t)?;
        }
        send_due(&mut half.command, t, end)?;
        barrier(end, t)?;
        clock.advance();
    }
    Ok(half.report())
}
