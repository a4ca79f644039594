//! The [`Transport`] over iceoryx2 shared memory, between threads or processes.
//!
//! Each link is two publish-subscribe services of `[u8]` slices, `dp-hil/<link>/to-controller`
//! and `dp-hil/<link>/to-plant`; a frame sent alone is one sample (loaned with
//! `loan_slice_uninit`, at most [`MAX_FRAME_LEN`] bytes; a batch, below, at most
//! [`MAX_SAMPLE_LEN`], the services' `initial_max_slice_len`). A `u64` user header
//! carries a per-direction sequence number (low 56 bits), so that a sample iceoryx2 overwrote in a
//! full subscriber buffer is counted in [`LinkStats::lost`] instead of vanishing, and a kind (top
//! 8 bits): 0 for a protocol frame, 1 for a harness control message
//! ([`IpcEnd::send_control`]: the two-process session's handshake, tick barriers and reports, see
//! [`crate::engine::session`]). Control messages never reach the sides: [`Transport::try_recv`] returns
//! only frames and queues control messages for [`IpcEnd::recv_control`].
//!
//! Frames and control messages sent between [`IpcEnd::hold`] and [`IpcEnd::release`] travel
//! together in one sample (kind 2, a *batch*: each record a kind byte, its length as a
//! little-endian `u16`, its bytes), in as few samples of at most [`MAX_SAMPLE_LEN`] bytes as
//! they fit in; the receiver takes them out one by one, in order, as if each had come alone.
//! A lockstep tick's frames and its barrier so cost the peer one look and one wake-up check.
//!
//! A receiver that has nothing to do sleeps ([`Transport::wait_readable`]) and is woken by the
//! peer's next sample: see [`crate::link::wake`] for how, without a system call on the sender's
//! side unless the receiver sleeps. Each end therefore has four more ports: a listener and an
//! asleep-notice publisher of its own (`dp-hil/<link>/wake-<end>`, `…/asleep-<end>`), the
//! notifier and the notice subscriber of the peer's.
//!
//! A peer that dies is noticed two ways: [`IpcEnd::silent_for`] (no frame, heartbeat or other,
//! for longer than the caller's timeout) and [`IpcEnd::dead_peers`] (iceoryx2's node monitoring
//! reports the peer's node dead). [`IpcEnd::cleanup_dead_nodes`] then removes the dead node's
//! shared memory and its ports from the services, so nothing stale stays behind.
//!
//! Each service takes one publisher and one subscriber, so a link has one plant end and one
//! controller end: a second of either fails to open ([`LinkError::EndTaken`]), and the pair on
//! the link is not disturbed. Link names must be unique per run ([`unique_link_name`]) so that parallel runs and tests do
//! not meet on the same services.

use std::collections::VecDeque;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use iceoryx2::node::NodeView;
use iceoryx2::port::publisher::{Publisher, PublisherCreateError};
use iceoryx2::port::subscriber::{Subscriber, SubscriberCreateError};
use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::publish_subscribe::PortFactory as PubSubFactory;
use protocol::MAX_FRAME_LEN;

use crate::link::wake::{Wake, WakeStats};
use crate::link::{LinkError, LinkStats, Transport, check_frame_len};

/// Samples a subscriber holds before the oldest is overwritten (and counted as lost).
pub const SUBSCRIBER_BUFFER: usize = 256;

/// Which end of a link this is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum End {
    /// The plant's end: publishes to the controller, subscribes to the plant.
    Plant,
    /// The controller's end: publishes to the plant, subscribes to the controller.
    Controller,
}

/// A link name unique to this process and moment: process id, wall-clock nanoseconds and a
/// counter.
pub fn unique_link_name(prefix: &str) -> String {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let nanos = SystemTime::now().duration_since(UNIX_EPOCH).map_or(0, |d| d.as_nanos());
    format!("{prefix}-{}-{nanos:x}-{}", std::process::id(), COUNTER.fetch_add(1, Ordering::Relaxed))
}

/// The service name of one direction of link `link`.
pub fn service_name(link: &str, to_controller: bool) -> String {
    format!("dp-hil/{link}/{}", if to_controller { "to-controller" } else { "to-plant" })
}

/// iceoryx2 logs warnings (such as "no config file was loaded, defaults used") to the console;
/// the harness reports its own errors, so only iceoryx2's errors are shown unless `IOX2_LOG_LEVEL`
/// says otherwise.
fn quiet_logging() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| set_log_level_from_env_or(LogLevel::Error));
}

/// iceoryx2's error `e` in doing `op`, on `service` if one.
fn err(op: &'static str, service: Option<&str>, e: impl std::fmt::Debug) -> LinkError {
    LinkError::Iceoryx2 { op, service: service.map(str::to_owned), reason: format!("{e:?}") }
}

type Factory = PubSubFactory<ipc::Service, [u8], u64>;

/// Bits of the user header that hold the sequence number; the top byte holds the kind.
const SEQ_MASK: u64 = (1 << 56) - 1;

/// The kind in the user header of a protocol frame.
const KIND_FRAME: u8 = 0;
/// The kind in the user header of a control message.
const KIND_CONTROL: u8 = 1;
/// The kind in the user header of a batch of records.
const KIND_BATCH: u8 = 2;

/// The bytes before each record of a batch: its kind and its length.
const RECORD_HEAD: usize = 3;

/// The largest sample: a batch of records (a frame or control message alone has at most
/// [`MAX_FRAME_LEN`] bytes). Room for several frames of a tick and its barrier.
pub const MAX_SAMPLE_LEN: usize = 8 * (MAX_FRAME_LEN + RECORD_HEAD);

/// What [`IpcEnd::try_recv_any`] took from the link.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Incoming {
    /// A protocol frame of this many bytes.
    Frame(usize),
    /// A control message of this many bytes.
    Control(usize),
}

/// One end of an iceoryx2 link.
pub struct IpcEnd {
    node: Node<ipc::Service>,
    tx_service: Factory,
    rx_service: Factory,
    publisher: Publisher<ipc::Service, [u8], u64>,
    subscriber: Subscriber<ipc::Service, [u8], u64>,
    /// The services' names, for errors.
    tx_name: String,
    rx_name: String,
    tx_seq: u64,
    rx_next: u64,
    last_rx: Instant,
    stats: LinkStats,
    /// Control messages [`Transport::try_recv`] met, in arrival order.
    controls: VecDeque<Vec<u8>>,
    /// Frames [`IpcEnd::recv_control`] met, in arrival order; `try_recv` returns them first.
    frames: VecDeque<Vec<u8>>,
    /// Sleeping until the peer sends, and waking it when it sleeps.
    wake: Wake,
    /// Whether records sent go into `held` ([`IpcEnd::hold`]).
    holding: bool,
    /// Records held for the next batch.
    held: Vec<u8>,
    /// The batch being taken apart, and where its next record starts.
    inbox: Vec<u8>,
    inbox_at: usize,
}

fn open_service(
    node: &Node<ipc::Service>,
    name: &str,
    timeout: Duration,
) -> Result<Factory, LinkError> {
    let sname = ServiceName::new(name).map_err(|e| err("service name", Some(name), e))?;
    let start = Instant::now();
    loop {
        let r = node
            .service_builder(&sname)
            .publish_subscribe::<[u8]>()
            .user_header::<u64>()
            .subscriber_max_buffer_size(SUBSCRIBER_BUFFER)
            .history_size(0)
            // One plant and one controller per link: a second of either cannot attach
            // ([`LinkError::EndTaken`]).
            .max_publishers(1)
            .max_subscribers(1)
            .max_nodes(4)
            .open_or_create();
        match r {
            Ok(f) => return Ok(f),
            // Both ends open the service at the same moment: one is still creating it.
            Err(e) if start.elapsed() < timeout => {
                let _ = e;
                std::thread::sleep(Duration::from_millis(1));
            }
            Err(e) => return Err(err("opening service", Some(name), e)),
        }
    }
}

impl IpcEnd {
    /// Opens (creating if needed) end `end` of link `link`. `node_name` names this process's
    /// node, as the peer and `iox2 node list` see it. Waits at most `timeout` for a peer that is
    /// creating the same services.
    pub fn open(
        link: &str,
        end: End,
        node_name: &str,
        timeout: Duration,
    ) -> Result<Self, LinkError> {
        quiet_logging();
        let name = NodeName::new(node_name).map_err(|e| err("node name", None, e))?;
        let node = NodeBuilder::new()
            .name(&name)
            .create::<ipc::Service>()
            .map_err(|e| err("creating node", None, e))?;
        // A crashed earlier run's ports would hold this end's one place on the services.
        node.try_cleanup_dead_nodes();
        let (tx_name, rx_name) = match end {
            End::Plant => (service_name(link, true), service_name(link, false)),
            End::Controller => (service_name(link, false), service_name(link, true)),
        };
        let taken = || LinkError::EndTaken {
            link: link.to_owned(),
            end: match end {
                End::Plant => "plant",
                End::Controller => "controller",
            },
        };
        let to_ctrl = open_service(&node, &service_name(link, true), timeout)?;
        let to_plant = open_service(&node, &service_name(link, false), timeout)?;
        let (tx_service, rx_service) = match end {
            End::Plant => (to_ctrl, to_plant),
            End::Controller => (to_plant, to_ctrl),
        };
        let publisher =
            tx_service.publisher_builder().initial_max_slice_len(MAX_SAMPLE_LEN).create().map_err(
                |e| match e {
                    PublisherCreateError::ExceedsMaxSupportedPublishers => taken(),
                    e => err("creating publisher", Some(&tx_name), e),
                },
            )?;
        let subscriber =
            rx_service.subscriber_builder().buffer_size(SUBSCRIBER_BUFFER).create().map_err(
                |e| match e {
                    SubscriberCreateError::ExceedsMaxSupportedSubscribers => taken(),
                    e => err("creating subscriber", Some(&rx_name), e),
                },
            )?;
        let (me, peer) = match end {
            End::Plant => ("plant", "controller"),
            End::Controller => ("controller", "plant"),
        };
        let wake = Wake::open(&node, link, me, peer, timeout)?;
        Ok(Self {
            node,
            tx_service,
            rx_service,
            publisher,
            subscriber,
            tx_name,
            rx_name,
            tx_seq: 0,
            rx_next: 0,
            last_rx: Instant::now(),
            stats: LinkStats::default(),
            controls: VecDeque::new(),
            frames: VecDeque::new(),
            wake,
            holding: false,
            held: Vec::with_capacity(MAX_SAMPLE_LEN),
            inbox: Vec::with_capacity(MAX_SAMPLE_LEN),
            inbox_at: 0,
        })
    }

    /// How often this end slept waiting for the peer and woke it.
    pub fn wake_stats(&self) -> WakeStats {
        self.wake.stats()
    }

    /// Whether a sample is waiting (taken or not).
    fn readable(&self) -> Result<bool, LinkError> {
        if !self.frames.is_empty() || !self.controls.is_empty() || self.inbox_at < self.inbox.len()
        {
            return Ok(true);
        }
        self.subscriber.has_samples().map_err(|e| err("receive", Some(&self.rx_name), e))
    }

    /// The node of this end (for `wait`, and to list nodes).
    pub fn node(&self) -> &Node<ipc::Service> {
        &self.node
    }

    /// Whether a subscriber (the peer) is attached to the service this end publishes on.
    pub fn peer_connected(&self) -> bool {
        self.tx_service.dynamic_config().number_of_subscribers() > 0
    }

    /// Publishers attached to the service this end receives from (the peer's, dead or alive,
    /// until a dead one is cleaned up).
    pub fn peer_publishers(&self) -> usize {
        self.rx_service.dynamic_config().number_of_publishers()
    }

    /// How long since the last frame arrived (or since the end was opened).
    pub fn silent_for(&self) -> Duration {
        self.last_rx.elapsed()
    }

    /// Names of the nodes attached to this link's services that iceoryx2 reports dead.
    pub fn dead_peers(&self) -> Vec<String> {
        let mut dead = Vec::new();
        for svc in [&self.tx_service, &self.rx_service] {
            let _ = svc.nodes(|state| {
                if let NodeState::Dead(view) = &state {
                    let name = node_label(view);
                    if !dead.contains(&name) {
                        dead.push(name);
                    }
                }
                CallbackProgression::Continue
            });
        }
        dead
    }

    /// Removes the stale resources of every dead node iceoryx2 knows of (not only this link's)
    /// and returns (cleaned, failed).
    pub fn cleanup_dead_nodes(&self) -> (u64, u64) {
        let s = self.node.try_cleanup_dead_nodes();
        (s.cleanups, s.failed_cleanups)
    }
}

impl IpcEnd {
    fn publish(&mut self, kind: u8, payload: &[u8]) -> Result<(), LinkError> {
        let tx = Some(self.tx_name.as_str());
        let mut sample =
            self.publisher.loan_slice_uninit(payload.len()).map_err(|e| err("loan", tx, e))?;
        *sample.user_header_mut() = (u64::from(kind) << 56) | (self.tx_seq & SEQ_MASK);
        let sample = sample.write_from_slice(payload);
        sample.send().map_err(|e| err("send", tx, e))?;
        self.tx_seq += 1;
        self.wake.wake_peer()
    }

    /// Sends a control message of 1..=[`MAX_FRAME_LEN`] bytes. It travels in order with the
    /// frames and counts in the same sequence, but not in [`LinkStats::sent`].
    pub fn send_control(&mut self, payload: &[u8]) -> Result<(), LinkError> {
        check_frame_len(payload)?;
        self.send_record(KIND_CONTROL, payload)
    }

    /// From here to [`IpcEnd::release`], what this end sends is held and goes out together.
    pub fn hold(&mut self) {
        self.holding = true;
    }

    /// Sends what was held since [`IpcEnd::hold`], and sends at once from here on.
    pub fn release(&mut self) -> Result<(), LinkError> {
        self.holding = false;
        self.send_held()
    }

    /// A record of `kind`, held or sent at once. `payload` has at most [`MAX_FRAME_LEN`] bytes.
    fn send_record(&mut self, kind: u8, payload: &[u8]) -> Result<(), LinkError> {
        if !self.holding {
            return self.publish(kind, payload);
        }
        if self.held.len() + RECORD_HEAD + payload.len() > MAX_SAMPLE_LEN {
            self.send_held()?;
        }
        self.held.push(kind);
        self.held.extend_from_slice(&(payload.len() as u16).to_le_bytes());
        self.held.extend_from_slice(payload);
        Ok(())
    }

    fn send_held(&mut self) -> Result<(), LinkError> {
        if self.held.is_empty() {
            return Ok(());
        }
        let held = std::mem::take(&mut self.held);
        let sent = self.publish(KIND_BATCH, &held);
        self.held = held;
        self.held.clear();
        sent
    }

    /// Takes the oldest waiting sample, frame or control message, into `buf` (queued ones
    /// first). Does not block.
    pub fn try_recv_any(&mut self, buf: &mut [u8]) -> Result<Option<Incoming>, LinkError> {
        if let Some(f) = self.frames.pop_front() {
            return copy_out(buf, &f).map(|n| Some(Incoming::Frame(n)));
        }
        if let Some(p) = self.controls.pop_front() {
            return copy_out(buf, &p).map(|n| Some(Incoming::Control(n)));
        }
        self.receive_sample(buf)
    }

    /// The next record: from the batch being taken apart, else from the next sample.
    fn receive_sample(&mut self, buf: &mut [u8]) -> Result<Option<Incoming>, LinkError> {
        if self.inbox_at < self.inbox.len() {
            return self.next_in_inbox(buf).map(Some);
        }
        let rx = Some(self.rx_name.as_str());
        let Some(sample) = self.subscriber.receive().map_err(|e| err("receive", rx, e))? else {
            return Ok(None);
        };
        let header = *sample.user_header();
        let seq = header & SEQ_MASK;
        // A peer that restarted counts from 0 again: that is not a loss.
        self.stats.lost += seq.saturating_sub(self.rx_next);
        self.rx_next = seq + 1;
        self.last_rx = Instant::now();
        let kind = (header >> 56) as u8;
        if kind == KIND_BATCH {
            self.inbox.clear();
            self.inbox.extend_from_slice(sample.payload());
            self.inbox_at = 0;
            if self.inbox.is_empty() {
                return Err(self.malformed("an empty batch"));
            }
            return self.next_in_inbox(buf).map(Some);
        }
        let n = copy_out(buf, sample.payload())?;
        self.record(kind, n).map(Some)
    }

    /// Takes the next record of the batch in `inbox` into `buf`.
    fn next_in_inbox(&mut self, buf: &mut [u8]) -> Result<Incoming, LinkError> {
        let rest = &self.inbox[self.inbox_at..];
        let (kind, len) = match rest {
            [kind, a, b, ..] => (*kind, usize::from(u16::from_le_bytes([*a, *b]))),
            _ => return Err(self.malformed("a batch's record is cut short in its head")),
        };
        let Some(body) = rest.get(RECORD_HEAD..RECORD_HEAD + len) else {
            return Err(self.malformed("a batch's record is longer than the batch"));
        };
        let n = copy_out(buf, body)?;
        self.inbox_at += RECORD_HEAD + len;
        self.record(kind, n)
    }

    /// A record of `kind` and `n` bytes taken into the caller's buffer, counted.
    fn record(&mut self, kind: u8, n: usize) -> Result<Incoming, LinkError> {
        match kind {
            KIND_FRAME => {
                self.stats.received += 1;
                Ok(Incoming::Frame(n))
            }
            KIND_CONTROL => Ok(Incoming::Control(n)),
            _ => Err(self.malformed("a record of an unknown kind")),
        }
    }

    fn malformed(&self, reason: &'static str) -> LinkError {
        LinkError::MalformedSample { service: self.rx_name.clone(), reason }
    }

    /// Takes the oldest waiting control message, keeping any frames met on the way for
    /// [`Transport::try_recv`]. Does not block.
    pub fn recv_control(&mut self) -> Result<Option<Vec<u8>>, LinkError> {
        if let Some(c) = self.controls.pop_front() {
            return Ok(Some(c));
        }
        let mut buf = [0u8; MAX_FRAME_LEN];
        loop {
            match self.receive_sample(&mut buf)? {
                None => return Ok(None),
                Some(Incoming::Frame(n)) => self.frames.push_back(buf[..n].to_vec()),
                Some(Incoming::Control(n)) => return Ok(Some(buf[..n].to_vec())),
            }
        }
    }
}

fn copy_out(buf: &mut [u8], payload: &[u8]) -> Result<usize, LinkError> {
    let Some(dst) = buf.get_mut(..payload.len()) else {
        return Err(LinkError::BufferTooSmall { needed: payload.len() });
    };
    dst.copy_from_slice(payload);
    Ok(payload.len())
}

impl Transport for IpcEnd {
    fn send(&mut self, frame: &[u8]) -> Result<(), LinkError> {
        check_frame_len(frame)?;
        self.send_record(KIND_FRAME, frame)?;
        self.stats.sent += 1;
        Ok(())
    }

    fn try_recv(&mut self, buf: &mut [u8]) -> Result<Option<usize>, LinkError> {
        if let Some(f) = self.frames.pop_front() {
            return copy_out(buf, &f).map(Some);
        }
        loop {
            match self.receive_sample(buf)? {
                None => return Ok(None),
                Some(Incoming::Frame(n)) => return Ok(Some(n)),
                Some(Incoming::Control(n)) => self.controls.push_back(buf[..n].to_vec()),
            }
        }
    }

    fn stats(&self) -> LinkStats {
        self.stats
    }

    /// Sleeps until the peer's next sample (of any kind) or `deadline`, costing no CPU meanwhile
    /// ([`crate::link::wake`]).
    fn wait_readable(&mut self, deadline: Instant) -> Result<(), LinkError> {
        if self.readable()? {
            return Ok(());
        }
        let (subscriber, rx) = (&self.subscriber, self.rx_name.as_str());
        self.wake.sleep_until(deadline, || {
            subscriber.has_samples().map_err(|e| err("receive", Some(rx), e))
        })
    }
}

fn node_label<V: NodeView>(view: &V) -> String {
    view.details().as_ref().map_or_else(|| format!("{:?}", view.id()), |d| d.name().to_string())
}

/// Names of every node in the system (under the global iceoryx2 configuration) that died
/// without cleaning up, whatever services it used.
pub fn dead_nodes_system_wide() -> Result<Vec<String>, LinkError> {
    quiet_logging();
    let mut dead = Vec::new();
    Node::<ipc::Service>::list(Config::global_config(), |state| {
        if let NodeState::Dead(view) = &state {
            dead.push(node_label(view));
        }
        CallbackProgression::Continue
    })
    .map_err(|e| err("listing nodes", None, e))?;
    Ok(dead)
}

/// Whether any service of link `link` (frames or wake-ups) still exists in the system.
pub fn link_exists(link: &str) -> Result<bool, LinkError> {
    quiet_logging();
    let mut services = vec![
        (service_name(link, true), MessagingPattern::PublishSubscribe),
        (service_name(link, false), MessagingPattern::PublishSubscribe),
    ];
    for end in ["plant", "controller"] {
        let [wake, asleep] = crate::link::wake::service_names(link, end);
        services.push((wake, MessagingPattern::Event));
        services.push((asleep, MessagingPattern::PublishSubscribe));
    }
    for (service, pattern) in services {
        let name =
            ServiceName::new(&service).map_err(|e| err("service name", Some(&service), e))?;
        let exists = ipc::Service::does_exist(&name, Config::global_config(), pattern)
            .map_err(|e| err("service lookup", Some(&service), e))?;
        if exists {
            return Ok(true);
        }
    }
    Ok(false)
}

#[cfg(test)]
mod tests {
    use super::*;

    const T: Duration = Duration::from_secs(5);

    fn recv_within(end: &mut IpcEnd, buf: &mut [u8]) -> usize {
        let start = Instant::now();
        loop {
            if let Some(n) = end.try_recv(buf).unwrap() {
                return n;
            }
            assert!(start.elapsed() < T, "watchdog: nothing received within {T:?}");
            std::thread::yield_now();
        }
    }

    #[test]
    fn frames_cross_both_ways_and_resources_go_away() {
        let link = unique_link_name("unit");
        {
            let mut p = IpcEnd::open(&link, End::Plant, "unit-plant", T).unwrap();
            let mut c = IpcEnd::open(&link, End::Controller, "unit-ctrl", T).unwrap();
            assert!(p.peer_connected() && c.peer_connected());
            let mut buf = [0u8; MAX_FRAME_LEN];
            for k in 1..=10u8 {
                p.send(&[k, k, 0]).unwrap();
                assert_eq!(recv_within(&mut c, &mut buf), 3);
                assert_eq!(&buf[..3], &[k, k, 0]);
                c.send(&[k, 0]).unwrap();
                assert_eq!(recv_within(&mut p, &mut buf), 2);
            }
            let big = [7u8; MAX_FRAME_LEN];
            p.send(&big).unwrap();
            assert_eq!(recv_within(&mut c, &mut buf), MAX_FRAME_LEN);
            assert_eq!(p.send(&[1; MAX_FRAME_LEN + 1]), Err(LinkError::BadFrameLength(264)));
            assert_eq!(c.stats(), LinkStats { sent: 10, received: 11, lost: 0 });
            assert!(link_exists(&link).unwrap());
        }
        assert!(!link_exists(&link).unwrap(), "services must be removed when both ends close");
    }

    /// A second end of the same kind on a link is refused when it opens, naming the link and
    /// the end; the first pair goes on undisturbed.
    #[test]
    fn a_second_plant_or_controller_is_refused() {
        let link = unique_link_name("unit");
        let mut p = IpcEnd::open(&link, End::Plant, "unit-plant", T).unwrap();
        let mut c = IpcEnd::open(&link, End::Controller, "unit-ctrl", T).unwrap();
        for (end, name) in [(End::Plant, "plant"), (End::Controller, "controller")] {
            let e = IpcEnd::open(&link, end, "unit-second", T).err().unwrap();
            assert_eq!(e, LinkError::EndTaken { link: link.clone(), end: name });
            assert!(e.to_string().contains(&format!("already has a {name} attached")), "{e}");
        }
        let mut buf = [0u8; MAX_FRAME_LEN];
        p.send(&[1, 2]).unwrap();
        assert_eq!(recv_within(&mut c, &mut buf), 2);
        assert_eq!(c.stats().lost, 0);
    }

    /// A receiver sleeping with a far deadline is woken by the peer's sample, frame or control
    /// message, and not before it (a polling wait would return with nothing waiting). The
    /// deadline is a watchdog, not a bound on the wake-up's latency.
    #[test]
    fn a_sleeping_receiver_is_woken_by_the_next_sample() {
        let link = unique_link_name("unit");
        let mut c = IpcEnd::open(&link, End::Controller, "unit-ctrl", T).unwrap();
        let mut buf = [0u8; MAX_FRAME_LEN];
        let (ready_tx, ready) = std::sync::mpsc::channel();
        let notifies = std::thread::scope(|s| {
            // An end is not `Send`: the sender opens its own in its thread.
            let sender = s.spawn(|| {
                let mut p = IpcEnd::open(&link, End::Plant, "unit-plant", T).unwrap();
                ready_tx.send(()).unwrap();
                std::thread::sleep(Duration::from_millis(100));
                p.send(&[4, 2, 0]).unwrap();
                std::thread::sleep(Duration::from_millis(100));
                p.send_control(&[9]).unwrap();
                ready_tx.send(()).unwrap();
                p.wake_stats().notifies
            });
            ready.recv().unwrap();
            let start = Instant::now();
            c.wait_readable(start + 3 * T).unwrap();
            assert!(start.elapsed() < 3 * T, "watchdog: not woken by the frame");
            assert_eq!(c.try_recv(&mut buf).unwrap(), Some(3), "woken with the frame waiting");
            c.wait_readable(Instant::now() + 3 * T).unwrap();
            assert_eq!(c.try_recv_any(&mut buf).unwrap(), Some(Incoming::Control(1)));
            ready.recv().unwrap();
            sender.join().unwrap()
        });
        assert!(notifies >= 1 && c.wake_stats().sleeps >= 1, "it slept and was woken");
    }

    #[test]
    fn overflowed_samples_are_counted_not_hidden() {
        let link = unique_link_name("unit");
        let mut p = IpcEnd::open(&link, End::Plant, "unit-plant", T).unwrap();
        let mut c = IpcEnd::open(&link, End::Controller, "unit-ctrl", T).unwrap();
        let extra = 10;
        for k in 0..SUBSCRIBER_BUFFER + extra {
            p.send(&[(k % 250) as u8 + 1, 0]).unwrap();
        }
        let mut buf = [0u8; MAX_FRAME_LEN];
        let mut got = 0;
        while c.try_recv(&mut buf).unwrap().is_some() {
            got += 1;
        }
        assert_eq!(got, SUBSCRIBER_BUFFER);
        assert_eq!(c.stats().lost, extra as u64, "the oldest samples were overwritten");
    }

    /// What is held goes out at the release, in the order sent, frames and control messages
    /// interleaved as if each had come alone; more than one sample holds is split, not lost.
    #[test]
    fn held_frames_and_controls_arrive_in_order_at_the_release() {
        let link = unique_link_name("unit");
        let mut p = IpcEnd::open(&link, End::Plant, "unit-plant", T).unwrap();
        let mut c = IpcEnd::open(&link, End::Controller, "unit-ctrl", T).unwrap();
        // 20 full-length frames do not fit one sample of MAX_SAMPLE_LEN bytes.
        let frame = |k: usize| vec![(k % 250) as u8 + 1; MAX_FRAME_LEN];
        let mut buf = [0u8; MAX_FRAME_LEN];
        p.hold();
        for k in 0..20 {
            p.send(&frame(k)).unwrap();
            if k == 0 {
                assert_eq!(c.try_recv_any(&mut buf).unwrap(), None, "held until the release");
            }
            if k % 7 == 6 {
                p.send_control(&[0xC0, k as u8]).unwrap();
            }
        }
        p.release().unwrap();
        let mut got = Vec::new();
        let start = Instant::now();
        while got.len() < 22 {
            assert!(start.elapsed() < T, "watchdog: {} of 22 records", got.len());
            match c.try_recv_any(&mut buf).unwrap() {
                Some(Incoming::Frame(n)) => got.push((0, buf[..n].to_vec())),
                Some(Incoming::Control(n)) => got.push((1, buf[..n].to_vec())),
                None => std::thread::yield_now(),
            }
        }
        let mut want = Vec::new();
        for k in 0..20 {
            want.push((0, frame(k)));
            if k % 7 == 6 {
                want.push((1, vec![0xC0, k as u8]));
            }
        }
        assert_eq!(got, want);
        assert_eq!(c.try_recv_any(&mut buf).unwrap(), None);
        let (ps, cs) = (p.stats(), c.stats());
        assert_eq!((ps.sent, cs.received, cs.lost), (20, 20, 0));
        assert!(p.tx_seq > 1 && p.tx_seq < 22, "{} samples: batched, and split", p.tx_seq);
        // After the release a frame goes at once.
        p.send(&[9, 0]).unwrap();
        assert_eq!(recv_within(&mut c, &mut buf), 2);
    }
}
