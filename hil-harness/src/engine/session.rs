//! One run in two processes: the plant side (`hil plant`) and the controller side (`hil
//! controller`) over one iceoryx2 link, started in either order.
//!
//! Besides the protocol frames of the run, the two ends exchange harness control messages
//! ([`IpcEnd::send_control`]); they never reach the plant or the controller, so the frames the
//! sides see are those of a one-process run.
//!
//! # Start handshake
//!
//! 1. The controller side opens its end and sends an *announce* every [`ANNOUNCE_EVERY`] until
//!    it is answered: its [`protocol::Hello`] (protocol version, schema hash, role), its clock
//!    and speed-up, the digest of its scenario and the digest of its controller configuration
//!    (`controller::ControllerConfig::digest`, the one `HelloReply::config_digest` carries).
//! 2. The plant side waits for an announce, at most [`Session::connect_timeout`]. It checks the
//!    `Hello` with [`protocol::Hello::check`] (version, then schema, then role), then the clock,
//!    the scenario digest and the configuration digest. If anything differs it sends a *refuse*
//!    naming what, and both sides stop (exit code 2). Otherwise it sends *start*: its own
//!    `Hello` and, in real time, the wall-clock instant (Unix ns) both pacers start on.
//! 3. The controller side checks the plant's `Hello` and the run begins. It too gives up after
//!    [`Session::connect_timeout`] without an answer.
//!
//! # Lockstep over two processes
//!
//! Both sides step the same virtual clock ([`crate::engine::clock::LockstepClock`]). The plant side owns the sensor
//! path's impairer, the controller side the command path's. At every controller tick the plant
//! side sends the sensor frames due and then a *barrier* with the tick; the controller side takes
//! frames until that barrier, so it steps on exactly the frames a one-process run hands it. At
//! every plant tick the controller side sends the command frames due and a barrier; the plant
//! side applies the frames before the barrier, then steps. The order of calls is that of
//! [`crate::engine::lockstep::run_lockstep`], and the controller side computes the same digest over the
//! same events (and writes the same log with `--record`), so the run is bit for bit the run of
//! `hil run --transport inproc`. A side waits for a barrier at most [`Session::peer_timeout`].
//!
//! A limit: a barrier is not acknowledged, so at most [`crate::link::ipc::SUBSCRIBER_BUFFER`] − 1
//! frames may be due in one direction at one tick; more and iceoryx2 overwrites the oldest,
//! which the sequence numbers reveal and the run stops with an error (it never goes on with a
//! lost frame).
//!
//! # Real time over two processes
//!
//! [`crate::engine::realtime::plant_loop`] and [`crate::engine::realtime::controller_loop`], paced from the
//! common start instant, each with the peer timeout.
//!
//! # End of the run and lost peers
//!
//! The controller side ends with a *done* message carrying its [`ControllerReport`] (steps,
//! digest, command-path statistics, real-time timing) and waits for the plant side's *bye* (or
//! for the plant's end to close). While it waits for anything, each side watches its peer: a
//! node iceoryx2 reports dead, a peer whose ports left the link, or silence longer than the peer
//! timeout stops it with [`SessionError::PeerLost`], naming the peer and the tick. A dead node's
//! shared memory is removed on the spot ([`IpcEnd::cleanup_dead_nodes`]).

use std::io::Write;
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use protocol::{Fnv1a64, Hello, MAX_FRAME_LEN, Role};

use crate::engine::clock::{Clock, Pacer, Percentiles};
use crate::engine::impair::ImpairStats;
use crate::engine::realtime::{Pacing, RealtimeSummary, controller_loop, plant_loop};
use crate::engine::run::{LoopConfig, RunError, RunSummary, Sink};
use crate::engine::sides::{ControllerSide, PlantSide};
pub use crate::engine::tick::ControllerReport;
use crate::engine::tick::{ControllerHalf, PlantHalf, send_due};
use crate::link::ipc::{End, Incoming, IpcEnd};
use crate::link::{LinkError, Transport};

/// Control message: the controller side's announce (see the module documentation).
pub const KIND_ANNOUNCE: u8 = 1;
/// Control message: the plant side's start.
pub const KIND_START: u8 = 2;
/// Control message: a refusal, with its reason in UTF-8.
pub const KIND_REFUSE: u8 = 3;
/// Control message: a tick barrier (the tick in µs, `u64` little-endian).
pub const KIND_BARRIER: u8 = 4;
/// Control message: the controller side's report at the end of the run.
pub const KIND_DONE: u8 = 5;
/// Control message: the plant side's acknowledgement of the report.
pub const KIND_BYE: u8 = 6;

/// How often the controller side repeats its announce while nobody answers.
pub const ANNOUNCE_EVERY: Duration = Duration::from_millis(50);

/// How far ahead of the start message the real-time pacers start.
const START_AHEAD: Duration = Duration::from_millis(200);
/// Spin before a pacer's deadline.
const SPIN: Duration = Duration::from_micros(200);
/// How often a waiting side looks at the peer's node (iceoryx2's node list is not free).
const WATCH_EVERY: Duration = Duration::from_millis(20);

fn clock_code(c: Clock) -> (u8, f64) {
    match c {
        Clock::Lockstep => (0, 0.0),
        Clock::Realtime { speedup } => (1, speedup),
    }
}

fn describe_clock(code: u8, speedup: f64) -> String {
    match code {
        0 => Clock::Lockstep.flags(),
        1 => Clock::Realtime { speedup }.flags(),
        c => format!("unknown clock {c}"),
    }
}

/// What both sides of a session must agree on, and how long they wait for each other.
#[derive(Debug, Clone)]
pub struct Session {
    /// The link name (`--link`).
    pub link: String,
    /// Lockstep or real time.
    pub clock: Clock,
    /// Digest of the scenario and loop configuration ([`scenario_digest`]).
    pub scenario_digest: u64,
    /// Digest of the controller configuration the scenario needs (0 for the toy controller).
    pub config_digest: u64,
    /// Longest wait for the peer to show up at the start.
    pub connect_timeout: Duration,
    /// Longest silence of the peer during and at the end of the run.
    pub peer_timeout: Duration,
    /// Say on stderr when the handshake is done and the run begins.
    pub announce_start: bool,
}

/// FNV-1a of the debug form of what fixes a run (the resolved scenario or the toy's settings)
/// and of its loop configuration: two sides with equal digests run the same scenario.
pub fn scenario_digest(what: &dyn std::fmt::Debug, cfg: &LoopConfig) -> u64 {
    let mut h = Fnv1a64::new();
    h.write(format!("{what:?}").as_bytes());
    // The watchdog is local to each side, not part of the run.
    let cfg = LoopConfig { link_timeout: Duration::ZERO, ..cfg.clone() };
    h.write(format!("{cfg:?}").as_bytes());
    h.finish()
}

/// Why a session failed.
#[derive(Debug, thiserror::Error)]
pub enum SessionError {
    /// The peer never showed up.
    #[error("{0}")]
    NoPeer(String),
    /// The two sides disagree (protocol, clock, scenario or configuration): bad input.
    #[error("{0}")]
    Mismatch(String),
    /// The peer died, left or went silent during the run.
    #[error("{0}")]
    PeerLost(String),
    /// The link or the loop failed.
    #[error("{0}")]
    Run(String),
}

impl From<LinkError> for SessionError {
    fn from(e: LinkError) -> Self {
        SessionError::Run(e.to_string())
    }
}

impl From<RunError> for SessionError {
    fn from(e: RunError) -> Self {
        match e {
            RunError::PeerLost { .. } => SessionError::PeerLost(e.to_string()),
            e => SessionError::Run(e.to_string()),
        }
    }
}

const REPORT_WORDS: usize = 21;

impl ControllerReport {
    fn to_bytes(&self) -> Vec<u8> {
        let l = &self.command_link;
        let p = |p: &Option<Percentiles>| match p {
            Some(p) => [p.count as u64, nanos(p.p50), nanos(p.p99), nanos(p.max)],
            None => [0; 4],
        };
        let mut w = vec![self.steps, self.frames_in, self.decode_errors, self.digest];
        w.extend([
            l.pushed,
            l.dropped,
            l.dropped_in_burst,
            l.bursts,
            l.frozen,
            l.reordered,
            l.duplicated,
            l.delivered,
        ]);
        w.push(self.deadline_misses);
        w.extend(p(&self.wake));
        w.extend(p(&self.compute));
        w.iter().flat_map(|x| x.to_le_bytes()).collect()
    }

    fn from_bytes(b: &[u8]) -> Option<Self> {
        if b.len() != REPORT_WORDS * 8 {
            return None;
        }
        let w: Vec<u64> =
            b.chunks_exact(8).map(|c| u64::from_le_bytes(c.try_into().unwrap_or([0; 8]))).collect();
        let p = |k: usize| {
            (w[k] > 0).then(|| Percentiles {
                count: w[k] as usize,
                p50: Duration::from_nanos(w[k + 1]),
                p99: Duration::from_nanos(w[k + 2]),
                max: Duration::from_nanos(w[k + 3]),
            })
        };
        Some(Self {
            steps: w[0],
            frames_in: w[1],
            decode_errors: w[2],
            digest: w[3],
            command_link: ImpairStats {
                pushed: w[4],
                dropped: w[5],
                dropped_in_burst: w[6],
                bursts: w[7],
                frozen: w[8],
                reordered: w[9],
                duplicated: w[10],
                delivered: w[11],
            },
            deadline_misses: w[12],
            wake: p(13),
            compute: p(17),
        })
    }
}

fn nanos(d: Duration) -> u64 {
    u64::try_from(d.as_nanos()).unwrap_or(u64::MAX)
}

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

fn role_code(r: Role) -> u8 {
    match r {
        Role::Plant => 0,
        Role::Controller => 1,
        Role::Operator => 2,
    }
}

fn role_of(c: u8) -> Option<Role> {
    match c {
        0 => Some(Role::Plant),
        1 => Some(Role::Controller),
        2 => Some(Role::Operator),
        _ => None,
    }
}

fn hello_bytes(h: &Hello) -> Vec<u8> {
    let mut v = h.version.to_le_bytes().to_vec();
    v.extend(h.schema_hash.to_le_bytes());
    v.push(role_code(h.role));
    v
}

/// Reads a `Hello` from the first 11 bytes.
fn hello_of(b: &[u8]) -> Option<Hello> {
    Some(Hello {
        version: u16::from_le_bytes(b.get(0..2)?.try_into().ok()?),
        schema_hash: u64::from_le_bytes(b.get(2..10)?.try_into().ok()?),
        role: role_of(*b.get(10)?)?,
    })
}

fn u64_at(b: &[u8], at: usize) -> Option<u64> {
    Some(u64::from_le_bytes(b.get(at..at + 8)?.try_into().ok()?))
}

/// The announce: Hello (11), clock (1), speed-up (8), scenario digest (8), config digest (8).
fn announce_bytes(s: &Session) -> Vec<u8> {
    let (code, speedup) = clock_code(s.clock);
    let mut v = hello_bytes(&Hello::new(Role::Controller));
    v.push(code);
    v.extend(speedup.to_bits().to_le_bytes());
    v.extend(s.scenario_digest.to_le_bytes());
    v.extend(s.config_digest.to_le_bytes());
    v
}

/// Checks a controller's announce against this plant side's session; the error names the first
/// difference.
fn check_announce(b: &[u8], s: &Session) -> Result<(), String> {
    let bad = || "an announce that does not parse (another build of `hil`?)".to_string();
    let hello = hello_of(b).ok_or_else(bad)?;
    hello.check(Role::Controller).map_err(|e| format!("protocol handshake: {e}"))?;
    let code = *b.get(11).ok_or_else(bad)?;
    let speedup = f64::from_bits(u64_at(b, 12).ok_or_else(bad)?);
    let scenario = u64_at(b, 20).ok_or_else(bad)?;
    let config = u64_at(b, 28).ok_or_else(bad)?;
    let (ours, our_speedup) = clock_code(s.clock);
    if code != ours || speedup.to_bits() != our_speedup.to_bits() {
        return Err(format!(
            "the controller runs with {}, this plant with {}",
            describe_clock(code, speedup),
            describe_clock(ours, our_speedup)
        ));
    }
    if config != s.config_digest {
        return Err(format!(
            "the controller runs another controller configuration (digest {config:#018x}) than \
             this scenario needs ({:#018x}): start both sides with the same scenario flags and \
             database",
            s.config_digest
        ));
    }
    if scenario != s.scenario_digest {
        return Err(format!(
            "the controller was started with another scenario (digest {scenario:#018x}, here \
             {:#018x}): start both sides with the same scenario flags",
            s.scenario_digest
        ));
    }
    Ok(())
}

fn unix_ns() -> u128 {
    SystemTime::now().duration_since(UNIX_EPOCH).map_or(0, |d| d.as_nanos())
}

/// Watches the peer while a side waits for it.
struct Watch {
    peer: &'static str,
    timeout: Duration,
    since: Instant,
    last_look: Instant,
    /// Samples counted lost before the run: the announces sent before the plant's end
    /// subscribed, which nobody was meant to see.
    lost_before: u64,
}

impl Watch {
    fn new(peer: &'static str, timeout: Duration, end: &IpcEnd) -> Self {
        let now = Instant::now();
        Self { peer, timeout, since: now, last_look: now, lost_before: end.stats().lost }
    }

    /// Called whenever nothing was waiting; errs if the peer is gone.
    fn check(&mut self, end: &IpcEnd, tick_us: u64) -> Result<(), SessionError> {
        if self.last_look.elapsed() < WATCH_EVERY {
            return Ok(());
        }
        self.last_look = Instant::now();
        let dead = end.dead_peers();
        if !dead.is_empty() {
            let (cleaned, failed) = end.cleanup_dead_nodes();
            return Err(SessionError::PeerLost(format!(
                "tick {tick_us} µs: lost the {}: its process died (iceoryx2 reports node {} \
                 dead; removed the stale resources of {cleaned} dead node(s), {failed} failed)",
                self.peer,
                dead.join(", ")
            )));
        }
        if end.peer_publishers() == 0 {
            return Err(SessionError::PeerLost(format!(
                "tick {tick_us} µs: lost the {}: it left the link",
                self.peer
            )));
        }
        let silent = end.silent_for().min(self.since.elapsed());
        if silent > self.timeout {
            return Err(SessionError::PeerLost(format!(
                "tick {tick_us} µs: lost the {}: nothing received for {silent:?} (peer timeout \
                 {:?})",
                self.peer, self.timeout
            )));
        }
        Ok(())
    }
}

/// Waits for the next sample of any kind.
fn next(
    end: &mut IpcEnd,
    buf: &mut [u8; MAX_FRAME_LEN],
    watch: &mut Watch,
    tick_us: u64,
) -> Result<Incoming, SessionError> {
    let mut spins = 0u32;
    loop {
        if let Some(i) = end.try_recv_any(buf)? {
            let lost = end.stats().lost - watch.lost_before;
            if lost > 0 {
                return Err(SessionError::Run(format!(
                    "tick {tick_us} µs: {lost} sample(s) from the {} were overwritten in the \
                     subscriber buffer ({} samples): too many frames due at one tick for a \
                     two-process run",
                    watch.peer,
                    crate::link::ipc::SUBSCRIBER_BUFFER
                )));
            }
            return Ok(i);
        }
        watch.check(end, tick_us)?;
        spins += 1;
        if spins < 1_000 {
            std::hint::spin_loop();
        } else {
            std::thread::yield_now();
        }
    }
}

/// Waits for the peer's barrier of `tick_us`, handing every frame before it to `frame`.
fn until_barrier(
    end: &mut IpcEnd,
    buf: &mut [u8; MAX_FRAME_LEN],
    watch: &mut Watch,
    tick_us: u64,
    mut frame: impl FnMut(&mut [u8]) -> Result<(), SessionError>,
) -> Result<(), SessionError> {
    watch.since = Instant::now();
    loop {
        match next(end, buf, watch, tick_us)? {
            Incoming::Frame(n) => frame(&mut buf[..n])?,
            Incoming::Control(KIND_BARRIER, n) => {
                let t = u64_at(&buf[..n], 0);
                if t != Some(tick_us) {
                    return Err(SessionError::Run(format!(
                        "tick {tick_us} µs: the {} is at tick {t:?}: the sides are out of step",
                        watch.peer
                    )));
                }
                return Ok(());
            }
            // Repeats of the announce sent before the start arrived.
            Incoming::Control(KIND_ANNOUNCE, _) => {}
            Incoming::Control(KIND_REFUSE, n) => {
                return Err(SessionError::Mismatch(String::from_utf8_lossy(&buf[..n]).into()));
            }
            Incoming::Control(k, _) => {
                return Err(SessionError::Run(format!(
                    "tick {tick_us} µs: unexpected control message {k} from the {}",
                    watch.peer
                )));
            }
        }
    }
}

fn open(s: &Session, end: End, node: &str) -> Result<IpcEnd, SessionError> {
    let e = IpcEnd::open(&s.link, end, node, s.connect_timeout.max(Duration::from_secs(1)))?;
    // Whatever a crashed earlier run left behind goes first.
    e.cleanup_dead_nodes();
    Ok(e)
}

fn refuse(end: &mut IpcEnd, why: &str) {
    let mut b = why.as_bytes();
    if b.len() > MAX_FRAME_LEN {
        b = &b[..MAX_FRAME_LEN];
    }
    // Best effort: the refusing side stops with the same message anyway.
    let _ = end.send_control(KIND_REFUSE, b);
}

/// The plant side's start: waits for the controller's announce, checks it and answers. Returns
/// the start instant (Unix ns; 0 in lockstep).
fn plant_handshake(end: &mut IpcEnd, s: &Session) -> Result<u128, SessionError> {
    let t0 = Instant::now();
    loop {
        while let Some((kind, payload)) = end.recv_control()? {
            if kind != KIND_ANNOUNCE {
                continue;
            }
            if let Err(why) = check_announce(&payload, s) {
                refuse(end, &why);
                return Err(SessionError::Mismatch(format!("refused the controller: {why}")));
            }
            let start_ns = match s.clock {
                Clock::Lockstep => 0,
                Clock::Realtime { .. } => unix_ns() + START_AHEAD.as_nanos(),
            };
            let mut v = hello_bytes(&Hello::new(Role::Plant));
            v.extend(start_ns.to_le_bytes());
            end.send_control(KIND_START, &v)?;
            return Ok(start_ns);
        }
        if t0.elapsed() > s.connect_timeout {
            return Err(SessionError::NoPeer(format!(
                "no `hil controller` on link `{}` within {:?}: start one with `hil controller \
                 --link {}` and the same scenario and clock flags (or raise \
                 --connect-timeout-s)",
                s.link, s.connect_timeout, s.link
            )));
        }
        std::thread::sleep(Duration::from_millis(1));
    }
}

/// The controller side's start: announces until the plant answers. Returns the start instant.
fn controller_handshake(end: &mut IpcEnd, s: &Session) -> Result<u128, SessionError> {
    let t0 = Instant::now();
    let announce = announce_bytes(s);
    let mut last: Option<Instant> = None;
    loop {
        if last.is_none_or(|l| l.elapsed() >= ANNOUNCE_EVERY) {
            end.send_control(KIND_ANNOUNCE, &announce)?;
            last = Some(Instant::now());
        }
        while let Some((kind, payload)) = end.recv_control()? {
            match kind {
                KIND_START => {
                    let hello = hello_of(&payload).ok_or_else(|| {
                        SessionError::Mismatch("a start that does not parse".into())
                    })?;
                    if let Err(e) = hello.check(Role::Plant) {
                        let why = format!("protocol handshake: {e}");
                        refuse(end, &why);
                        return Err(SessionError::Mismatch(format!("refused the plant: {why}")));
                    }
                    let start = payload
                        .get(11..27)
                        .and_then(|b| b.try_into().ok())
                        .map(u128::from_le_bytes)
                        .ok_or_else(|| SessionError::Mismatch("a start without instant".into()))?;
                    return Ok(start);
                }
                KIND_REFUSE => {
                    return Err(SessionError::Mismatch(format!(
                        "the plant refused this controller: {}",
                        String::from_utf8_lossy(&payload)
                    )));
                }
                _ => {}
            }
        }
        if t0.elapsed() > s.connect_timeout {
            return Err(SessionError::NoPeer(format!(
                "no `hil plant` on link `{}` within {:?}: start one with `hil plant --link {}` \
                 and the same scenario and clock flags (or raise --connect-timeout-s)",
                s.link, s.connect_timeout, s.link
            )));
        }
        std::thread::sleep(Duration::from_millis(1));
    }
}

/// Runs the plant side of a session on link `s.link`: waits for the controller side, runs the
/// loop and collects the controller's report. `plant` holds what ran even when this fails (a
/// lost controller leaves a partial run).
pub fn run_plant_side(
    plant: &mut dyn PlantSide,
    cfg: &LoopConfig,
    s: &Session,
) -> Result<PlantOutcome, SessionError> {
    let mut end = open(s, End::Plant, "hil-plant")?;
    let start_ns = plant_handshake(&mut end, s)?;
    let t0 = Instant::now();
    if s.announce_start {
        eprintln!("hil plant: started with `hil controller` on link `{}`", s.link);
    }
    let mut watch = Watch::new("controller", s.peer_timeout, &end);
    // The plant's part of the summary (the real-time loop's counts in real time).
    let (plant_part, realtime) = match s.clock {
        Clock::Lockstep => (plant_lockstep(plant, &mut end, cfg, &mut watch)?, None),
        Clock::Realtime { speedup } => {
            let pacer = Pacer::starting_at_unix_ns(start_ns, speedup, SPIN)
                .map_err(|e| SessionError::Run(e.to_string()))?;
            let pacing = Pacing { pacer: &pacer, stop: None, peer_timeout: Some(s.peer_timeout) };
            let r = plant_loop(plant, &mut end, cfg, pacing).map_err(|e| lost_or(&end, e))?;
            (r.run_summary(cfg.duration_us), Some(r))
        }
    };
    let report = controller_report(&mut end, &mut watch, plant_part.end_us)?;
    let loop_summary = plant_part.with_controller(&report);
    let realtime = realtime.map(|r| r.with_controller(&report));
    Ok(PlantOutcome { loop_summary, realtime, report, wall: t0.elapsed() })
}

/// Waits for the controller's report at the end of the run (tick `end_us`) and acknowledges it.
fn controller_report(
    end: &mut IpcEnd,
    watch: &mut Watch,
    end_us: u64,
) -> Result<ControllerReport, SessionError> {
    watch.since = Instant::now();
    let report = loop {
        match end.recv_control()? {
            Some((KIND_DONE, p)) => {
                break ControllerReport::from_bytes(&p).ok_or_else(|| {
                    SessionError::Run("the controller's report does not parse".into())
                })?;
            }
            Some(_) => {}
            None => {
                // Commands sent after the end are not part of the run.
                let mut buf = [0u8; MAX_FRAME_LEN];
                while end.try_recv(&mut buf)?.is_some() {}
                watch.check(end, end_us)?;
                std::thread::sleep(Duration::from_micros(100));
            }
        }
    };
    end.send_control(KIND_BYE, &[1])?;
    Ok(report)
}

/// A real-time loop's error, named as a lost peer if the peer is in fact gone.
fn lost_or(end: &IpcEnd, e: RunError) -> SessionError {
    let dead = end.dead_peers();
    if !dead.is_empty() {
        let (cleaned, _) = end.cleanup_dead_nodes();
        return SessionError::PeerLost(format!(
            "{e}: lost the peer: iceoryx2 reports node {} dead (removed {cleaned} dead node(s))",
            dead.join(", ")
        ));
    }
    if matches!(e, RunError::PeerLost { .. }) && end.peer_publishers() == 0 {
        // Another process's start-up may have removed the dead node's resources already.
        return SessionError::PeerLost(format!("{e}: lost the peer: it left the link"));
    }
    SessionError::from(e)
}

fn plant_lockstep(
    plant: &mut dyn PlantSide,
    end: &mut IpcEnd,
    cfg: &LoopConfig,
    watch: &mut Watch,
) -> Result<RunSummary, SessionError> {
    let mut clock = cfg.clock()?;
    let mut half = PlantHalf::new(plant, cfg)?;
    let mut buf = [0u8; MAX_FRAME_LEN];
    while clock.now_us() < cfg.duration_us {
        let t = clock.now_us();
        if clock.is_sample_tick() {
            half.sample(t, |_| {})?;
        }
        if clock.is_controller_tick() {
            send_due(&mut half.sensor, t, end)?;
            end.send_control(KIND_BARRIER, &t.to_le_bytes())
                .map_err(|error| RunError::Link { tick_us: t, error })?;
        }
        until_barrier(end, &mut buf, watch, t, |frame| {
            half.deliver(t, frame, |_| {});
            Ok(())
        })?;
        half.step(t, cfg.plant_step_us);
        clock.advance();
    }
    Ok(half.summary(clock.now_us()))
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
    let mut watch = Watch::new("plant", s.peer_timeout, &end);
    let report = match s.clock {
        Clock::Lockstep => controller_lockstep(controller, &mut end, cfg, &mut watch, record)?,
        Clock::Realtime { speedup } => {
            let pacer = Pacer::starting_at_unix_ns(start_ns, speedup, SPIN)
                .map_err(|e| SessionError::Run(e.to_string()))?;
            let pacing = Pacing { pacer: &pacer, stop: None, peer_timeout: Some(s.peer_timeout) };
            controller_loop(controller, &mut end, cfg, pacing, record)
                .map_err(|e| lost_or(&end, e))?
                .report()
        }
    };
    end.send_control(KIND_DONE, &report.to_bytes())?;
    // Stay until the plant has the report: its bye, or its end closed.
    watch.since = Instant::now();
    loop {
        match end.recv_control()? {
            Some((KIND_BYE, _)) => break,
            Some(_) => {}
            None => {
                let mut buf = [0u8; MAX_FRAME_LEN];
                while end.try_recv(&mut buf)?.is_some() {}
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
            until_barrier(end, &mut buf, watch, t, |frame| Ok(half.deliver(t, frame)?))?;
            half.step(t)?;
        }
        send_due(&mut half.command, t, end)?;
        end.send_control(KIND_BARRIER, &t.to_le_bytes())
            .map_err(|error| RunError::Link { tick_us: t, error })?;
        clock.advance();
    }
    Ok(half.report())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::fixture::{ToyController, ToyPlant};
    use crate::engine::impair::ImpairConfig;
    use crate::engine::lockstep::run_lockstep;
    use crate::link::ipc::unique_link_name;
    use crate::link::record::Recorder;

    fn session(link: &str) -> Session {
        Session {
            link: link.into(),
            clock: Clock::Lockstep,
            scenario_digest: 1,
            config_digest: 2,
            connect_timeout: Duration::from_secs(10),
            peer_timeout: Duration::from_secs(10),
            announce_start: false,
        }
    }

    #[test]
    fn report_round_trips() {
        let r = ControllerReport {
            steps: 3,
            frames_in: 4,
            decode_errors: 5,
            digest: u64::MAX,
            command_link: ImpairStats { pushed: 9, delivered: 8, ..Default::default() },
            deadline_misses: 2,
            wake: Some(Percentiles {
                count: 7,
                p50: Duration::from_nanos(1),
                p99: Duration::from_nanos(2),
                max: Duration::from_nanos(3),
            }),
            compute: None,
        };
        assert_eq!(ControllerReport::from_bytes(&r.to_bytes()), Some(r));
        assert_eq!(ControllerReport::from_bytes(&[0; 7]), None);
    }

    /// The two halves in two threads over iceoryx2 give the one-process run bit for bit:
    /// digest, log, counts and the plant's final state, with every impairment on.
    #[test]
    fn split_lockstep_is_the_one_process_run() {
        let cfg = LoopConfig {
            duration_us: 30_000_000,
            seed: 5,
            sensor_link: ImpairConfig {
                latency_us: 10_000,
                jitter_us: 90_000,
                drop_prob: 0.05,
                duplicate_prob: 0.05,
                reorder_prob: 0.05,
                reorder_extra_us: 250_000,
                stale_start_prob: 0.02,
                stale_len_frames: 3,
                ..Default::default()
            },
            command_link: ImpairConfig {
                latency_us: 70_000,
                jitter_us: 40_000,
                drop_prob: 0.03,
                duplicate_prob: 0.02,
                ..Default::default()
            },
            ..Default::default()
        };
        let (mut a, mut b) = crate::link::inproc_pair();
        let mut plant = ToyPlant::new(8.0, 2.0, 0.1);
        let mut rec = Recorder::new(Vec::new()).unwrap();
        let one = run_lockstep(
            &mut plant,
            &mut ToyController::new(),
            &mut a,
            &mut b,
            &cfg,
            Some(&mut rec),
        )
        .unwrap();
        let one_log = rec.finish().unwrap();

        let s = session(&unique_link_name("split"));
        let (outcome, two_log, split_plant) = std::thread::scope(|sc| {
            let c = sc.spawn(|| {
                let mut rec = Recorder::new(Vec::new()).unwrap();
                run_controller_side(&mut ToyController::new(), &cfg, &s, Some(&mut rec)).unwrap();
                rec.finish().unwrap()
            });
            let mut p = ToyPlant::new(8.0, 2.0, 0.1);
            let o = run_plant_side(&mut p, &cfg, &s).unwrap();
            (o, c.join().unwrap(), p)
        });
        assert_eq!(outcome.loop_summary, one);
        assert_eq!(two_log, one_log, "logs differ");
        assert_eq!(split_plant.north_m.to_bits(), plant.north_m.to_bits());
        assert!(one.sensor_link.dropped > 0 && one.command_link.duplicated > 0, "{one:?}");
        assert!(!crate::link::ipc::link_exists(&s.link).unwrap(), "nothing left behind");
    }

    #[test]
    fn a_mismatched_scenario_is_refused_on_both_sides() {
        let link = unique_link_name("mismatch");
        let plant_s = session(&link);
        let ctrl_s = Session { scenario_digest: 99, ..session(&link) };
        let cfg = LoopConfig { duration_us: 1_000_000, ..Default::default() };
        let (p, c) = std::thread::scope(|sc| {
            let c = sc.spawn(|| {
                run_controller_side::<Vec<u8>>(&mut ToyController::new(), &cfg, &ctrl_s, None)
            });
            let p = run_plant_side(&mut ToyPlant::new(1.0, 0.0, 0.0), &cfg, &plant_s);
            (p, c.join().unwrap())
        });
        let p = p.unwrap_err();
        assert!(matches!(p, SessionError::Mismatch(_)), "{p}");
        assert!(p.to_string().contains("another scenario (digest 0x0000000000000063"), "{p}");
        let c = c.unwrap_err();
        assert!(matches!(c, SessionError::Mismatch(_)), "{c}");
        assert!(c.to_string().contains("the plant refused this controller"), "{c}");
    }

    #[test]
    fn a_mismatched_clock_is_refused_naming_both() {
        let link = unique_link_name("clock");
        let plant_s = session(&link);
        let ctrl_s = Session { clock: Clock::Realtime { speedup: 4.0 }, ..session(&link) };
        let cfg = LoopConfig { duration_us: 1_000_000, ..Default::default() };
        let p = std::thread::scope(|sc| {
            let c = sc.spawn(|| {
                run_controller_side::<Vec<u8>>(&mut ToyController::new(), &cfg, &ctrl_s, None)
            });
            let p = run_plant_side(&mut ToyPlant::new(1.0, 0.0, 0.0), &cfg, &plant_s);
            assert!(matches!(c.join().unwrap(), Err(SessionError::Mismatch(_))));
            p
        });
        let e = p.unwrap_err().to_string();
        let want = "the controller runs with --clock realtime --speedup 4, this plant with \
                    --clock lockstep";
        assert!(e.contains(want), "{e}");
    }

    #[test]
    fn a_missing_controller_times_out_naming_it() {
        let s = Session { connect_timeout: Duration::from_millis(200), ..session("nobody") };
        let s = Session { link: unique_link_name("nobody"), ..s };
        let cfg = LoopConfig::default();
        let e = run_plant_side(&mut ToyPlant::new(1.0, 0.0, 0.0), &cfg, &s).unwrap_err();
        assert!(matches!(e, SessionError::NoPeer(_)), "{e}");
        assert!(e.to_string().starts_with("no `hil controller` on link `nobody-"), "{e}");
    }
}
