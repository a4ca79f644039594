//! What a side of a session does while it waits for its peer: open the link, watch the peer,
//! take frames until the peer's barrier, name a lost peer.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use protocol::MAX_FRAME_LEN;

use crate::engine::run::RunError;
use crate::engine::session::control::{self, Control, Peer};
use crate::engine::session::error::{Lost, Mismatch, SessionError};
use crate::engine::session::terms::Session;
use crate::link::ipc::{End, Incoming, IpcEnd};
use crate::link::{LinkError, Transport};

/// How long a peer may be silent before a waiting side looks at its node, and how often it
/// looks again: iceoryx2's node list is dear (about 0.7 ms of CPU a look on the development
/// machine: it reads each node's details from its file), so a side looks only while its peer
/// is silent, never while it answers.
const WATCH_EVERY: Duration = Duration::from_millis(50);

/// Opens this side's end of the session's link.
pub(super) fn open(s: &Session, end: End, node: &str) -> Result<IpcEnd, SessionError> {
    // Whatever a crashed earlier run left behind goes first (in `IpcEnd::open`).
    Ok(IpcEnd::open(&s.link, end, node, s.connect_timeout.max(Duration::from_secs(1)))?)
}

/// Sends a refusal of `peer` naming `why` and returns the error this side stops with.
pub(super) fn refuse(end: &mut IpcEnd, peer: Peer, why: Mismatch) -> SessionError {
    // Best effort: the refusing side stops with the same message anyway.
    let _ = control::send(end, &Control::refuse(&why.to_string()));
    SessionError::Refused { peer, why }
}

/// Sends the barrier of tick `tick_us`, promising the next at `next_us`, and with it whatever
/// the end holds ([`IpcEnd::hold`]: the tick's frames).
pub(super) fn barrier(end: &mut IpcEnd, tick_us: u64, next_us: u64) -> Result<(), SessionError> {
    let mut buf = [0u8; MAX_FRAME_LEN];
    let bytes = Control::Barrier { tick_us, next_us }.encode(&mut buf)?;
    let link = |error| RunError::Link { tick_us, error };
    end.send_control(bytes).map_err(link)?;
    end.release().map_err(link)?;
    Ok(())
}

/// Watches the peer while a side waits for it.
pub(super) struct Watch {
    pub(super) peer: Peer,
    timeout: Duration,
    pub(super) since: Instant,
    last_look: Instant,
    /// Samples counted lost before the run: the announces sent before the plant's end
    /// subscribed, which nobody was meant to see.
    lost_before: u64,
}

impl Watch {
    pub(super) fn new(peer: Peer, timeout: Duration, end: &IpcEnd) -> Self {
        let now = Instant::now();
        Self { peer, timeout, since: now, last_look: now, lost_before: end.stats().lost }
    }

    /// Called whenever nothing was waiting; errs if the peer is gone.
    pub(super) fn check(&mut self, end: &IpcEnd, tick_us: u64) -> Result<(), SessionError> {
        let every = WATCH_EVERY.min(self.timeout);
        if self.since.elapsed() < every || self.last_look.elapsed() < every {
            return Ok(());
        }
        self.last_look = Instant::now();
        let lost = |how| SessionError::PeerLost { peer: self.peer, tick_us, how };
        let nodes = end.dead_peers();
        if !nodes.is_empty() {
            let (cleaned, failed) = end.cleanup_dead_nodes();
            return Err(lost(Lost::Died { nodes, cleaned, failed }));
        }
        if end.peer_publishers() == 0 {
            return Err(lost(Lost::Left));
        }
        let silent = end.silent_for().min(self.since.elapsed());
        if silent > self.timeout {
            return Err(lost(Lost::Silent { silent, timeout: self.timeout }));
        }
        Ok(())
    }
}

/// How long a waiting side looks again and again before it sleeps. Alone on the machine the
/// peer answers within a few µs (a plant step or a controller step and their frames), which
/// this catches without the µs of a wake-up. Each look that finds nothing yields the core
/// (`sched_yield`): when other runs or jobs share the cores, the peer may be waiting for this
/// very core, and a pure spin would hold it from it for the whole budget (measured with
/// `hil bench --lockstep` on the loaded 2-core machine: a pure spin of 50 µs gave ×350 for two
/// processes alone, yielding ×3,900; docs/PERFORMANCE.md).
const SPIN_BEFORE_SLEEP: Duration = Duration::from_micros(100);

/// Waits for the next sample of any kind: looks for [`SPIN_BEFORE_SLEEP`], then sleeps until
/// the peer sends, waking every [`WATCH_EVERY`] to watch it.
fn next(
    end: &mut IpcEnd,
    buf: &mut [u8; MAX_FRAME_LEN],
    watch: &mut Watch,
    tick_us: u64,
) -> Result<Incoming, SessionError> {
    let spin_until = Instant::now() + SPIN_BEFORE_SLEEP;
    loop {
        if let Some(i) = end.try_recv_any(buf)? {
            let lost = end.stats().lost - watch.lost_before;
            if lost > 0 {
                return Err(SessionError::Overwritten { peer: watch.peer, tick_us, lost });
            }
            return Ok(i);
        }
        watch.check(end, tick_us)?;
        let now = Instant::now();
        if now < spin_until {
            std::thread::yield_now();
        } else {
            end.wait_readable(now + WATCH_EVERY)
                .map_err(|error| RunError::Link { tick_us, error })?;
        }
    }
}

/// Sleeps until the peer sends something, at most [`WATCH_EVERY`] (so that the caller watches
/// its peer on time); for the waits outside the run's ticks.
pub(super) fn doze(end: &mut IpcEnd, tick_us: u64) -> Result<(), SessionError> {
    end.wait_readable(Instant::now() + WATCH_EVERY)
        .map_err(|error| RunError::Link { tick_us, error })?;
    Ok(())
}

/// What came instead of the next tick's work: the peer's barrier, or its stop.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Step {
    /// The peer's barrier of this tick: go on; its next barrier is at this tick (µs).
    Go(u64),
    /// The peer stopped ([`Control::Stop`]): the run ends before this tick.
    PeerStopped,
}

/// Waits for the peer's barrier of `tick_us`, handing every frame before it to `frame`; a stop
/// of the peer instead ends the wait with [`Step::PeerStopped`].
pub(super) fn until_barrier(
    end: &mut IpcEnd,
    buf: &mut [u8; MAX_FRAME_LEN],
    watch: &mut Watch,
    tick_us: u64,
    mut frame: impl FnMut(&[u8]) -> Result<(), RunError>,
) -> Result<Step, SessionError> {
    watch.since = Instant::now();
    let peer = watch.peer;
    loop {
        let n = match next(end, buf, watch, tick_us)? {
            Incoming::Frame(n) => {
                frame(&buf[..n])?;
                continue;
            }
            Incoming::Control(n) => n,
        };
        let msg = Control::decode(&buf[..n]).map_err(|error| SessionError::BadControl {
            peer,
            tick_us,
            error,
        })?;
        match msg {
            Control::Barrier { tick_us: t, next_us } if t == tick_us && next_us > t => {
                return Ok(Step::Go(next_us));
            }
            Control::Stop(_) => return Ok(Step::PeerStopped),
            Control::Barrier { tick_us: peer_tick_us, .. } => {
                return Err(SessionError::OutOfStep { peer, tick_us, peer_tick_us });
            }
            // Repeats of the announce (and its settings) sent before the start arrived.
            Control::Announce(_) | Control::Settings { .. } => {}
            Control::Refuse(why) => return Err(SessionError::RefusedBy { peer, why }),
            other => return Err(SessionError::Unexpected { peer, tick_us, got: other.name() }),
        }
    }
}

/// This side's stop at the top of tick `tick_us`, if one was asked for: the peer is told
/// ([`Control::Stop`]) so that it ends too.
pub(super) fn stop_here(end: &mut IpcEnd, tick_us: u64) -> Result<bool, SessionError> {
    if !crate::engine::stop::requested() {
        return Ok(false);
    }
    control::send(end, &Control::Stop(tick_us))?;
    Ok(true)
}

/// A side's end during a real-time run: passes frames, and watches the control messages for
/// the peer's stop, which it raises in `peer_stopped` (the loop's [`crate::engine::realtime::Pacing::stop`]).
/// Any other control message met (the controller's report, an announce repeated before the
/// start) is kept, in order, in `kept` for the code after the loop. When the peer has been
/// silent for [`WATCH_EVERY`], and every [`WATCH_EVERY`] after, it looks at the peer's node too: a peer whose process died
/// or whose ports left the link fails the loop's next receive ([`LinkError::PeerGone`]) at
/// once, whatever the peer timeout; the timeout is for a peer that is alive but silent. The
/// loop's waits on the link ([`Transport::wait_readable`]) sleep until a sample arrives, at most
/// [`WATCH_EVERY`] at a time.
pub(super) struct WatchStop<'e> {
    pub(super) end: &'e mut IpcEnd,
    pub(super) peer_stopped: &'e AtomicBool,
    pub(super) kept: Vec<Vec<u8>>,
    last_look: Instant,
}

impl<'e> WatchStop<'e> {
    pub(super) fn new(end: &'e mut IpcEnd, peer_stopped: &'e AtomicBool) -> Self {
        Self { end, peer_stopped, kept: Vec::new(), last_look: Instant::now() }
    }

    fn look_at_peer(&mut self) -> Result<(), LinkError> {
        if self.end.silent_for() < WATCH_EVERY || self.last_look.elapsed() < WATCH_EVERY {
            return Ok(());
        }
        self.last_look = Instant::now();
        if !self.end.dead_peers().is_empty() {
            return Err(LinkError::PeerGone("iceoryx2 reports the peer's node dead"));
        }
        if self.end.peer_publishers() == 0 {
            return Err(LinkError::PeerGone("the peer's ports left the link"));
        }
        Ok(())
    }
}

impl Transport for WatchStop<'_> {
    fn send(&mut self, frame: &[u8]) -> Result<(), LinkError> {
        self.end.send(frame)
    }

    fn stats(&self) -> crate::link::LinkStats {
        self.end.stats()
    }

    fn try_recv(&mut self, buf: &mut [u8]) -> Result<Option<usize>, LinkError> {
        let got = self.end.try_recv(buf)?;
        if got.is_none() {
            if !self.peer_stopped.load(Ordering::Relaxed)
                && let Some(bytes) = self.end.recv_control()?
            {
                match Control::decode(&bytes) {
                    Ok(Control::Stop(_)) => self.peer_stopped.store(true, Ordering::Relaxed),
                    _ => self.kept.push(bytes),
                }
            }
            self.look_at_peer()?;
        }
        Ok(got)
    }

    fn wait_readable(&mut self, deadline: Instant) -> Result<(), LinkError> {
        self.end.wait_readable(deadline.min(Instant::now() + WATCH_EVERY))
    }
}

/// A real-time loop's error, named as a lost peer if the peer is in fact gone.
pub(super) fn lost_or(end: &IpcEnd, error: RunError) -> SessionError {
    let dead = end.dead_peers();
    if !dead.is_empty() {
        let (cleaned, _) = end.cleanup_dead_nodes();
        return SessionError::LoopLostPeer { error, dead, cleaned };
    }
    let gone = matches!(
        error,
        RunError::PeerLost { .. } | RunError::Link { error: LinkError::PeerGone(_), .. }
    );
    if gone && end.peer_publishers() == 0 {
        // Another process's start-up may have removed the dead node's resources already.
        return SessionError::LoopLostPeer { error, dead, cleaned: 0 };
    }
    SessionError::Run(error)
}

/// Takes in and drops whatever frames are waiting (frames sent after the end of the run are not
/// part of it).
pub(super) fn drain_frames(end: &mut IpcEnd) -> Result<(), SessionError> {
    let mut buf = [0u8; MAX_FRAME_LEN];
    while end.try_recv(&mut buf)?.is_some() {}
    Ok(())
}
