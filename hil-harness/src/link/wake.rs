//! Sleeping on an iceoryx2 link until the peer sends, without a system call on the peer's side
//! when this end is awake.
//!
//! iceoryx2's publish-subscribe has no wake-up of its own: a receiver polls. An event service
//! (a Unix datagram socket per listener) can wake a blocked receiver, but each notification is
//! a system call, too dear for every sample of a lockstep run (a few µs of wall time per tick).
//! So each end tells its peer when it goes to sleep, and the peer notifies only then:
//!
//! - the sleeper publishes an *asleep* notice (a pub-sub sample on `dp-hil/<link>/asleep-<end>`),
//!   then looks at its data subscriber once more, then blocks on its listener
//!   (`dp-hil/<link>/wake-<end>`) until notified or its deadline;
//! - the sender, after every sample it publishes, looks for asleep notices of the peer and, if
//!   there is one, takes them all and notifies the peer's listener once.
//!
//! The two "publish, then look" sequences are separated by sequentially consistent fences, so
//! at least one side sees the other's publication (Dekker's argument): either the sleeper sees
//! the sample in its last look and does not block, or the sender sees the notice and wakes it.
//! A notice left over from a sleep that ended otherwise (its deadline, or a sample found in the
//! last look) costs one needless notification and one spurious wake-up, nothing else.

use std::sync::atomic::{Ordering, fence};
use std::time::{Duration, Instant};

use iceoryx2::port::listener::{Listener, ListenerWaitError};
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;

use crate::link::LinkError;

/// Asleep notices a subscriber keeps; older ones are overwritten (one is as good as many).
const NOTICES_KEPT: usize = 2;

/// How often this end slept and woke its peer.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct WakeStats {
    /// Waits that blocked on the listener.
    pub sleeps: u64,
    /// Notifications sent to the peer.
    pub notifies: u64,
}

/// The four ports of one end's wake-ups.
pub(crate) struct Wake {
    /// Notified by the peer when this end sleeps.
    listener: Listener<ipc::Service>,
    /// Notifies the peer.
    notifier: Notifier<ipc::Service>,
    /// This end's asleep notices.
    asleep_tx: Publisher<ipc::Service, u64, ()>,
    /// The peer's asleep notices.
    asleep_rx: Subscriber<ipc::Service, u64, ()>,
    notices: u64,
    stats: WakeStats,
    /// The services of the four ports, in that order, for errors.
    names: [String; 4],
}

fn err(op: &'static str, service: &str, e: impl std::fmt::Debug) -> LinkError {
    LinkError::Iceoryx2 { op, service: Some(service.to_owned()), reason: format!("{e:?}") }
}

/// Retries `make` for at most `timeout`: both ends may open a service at the same moment, and
/// one is still creating it while the other opens it.
fn retry<T, E: std::fmt::Debug>(
    name: &str,
    timeout: Duration,
    mut make: impl FnMut() -> Result<T, E>,
) -> Result<T, LinkError> {
    let start = Instant::now();
    loop {
        match make() {
            Ok(v) => return Ok(v),
            Err(_) if start.elapsed() < timeout => std::thread::sleep(Duration::from_millis(1)),
            Err(e) => return Err(err("opening service", name, e)),
        }
    }
}

fn event_service(
    node: &Node<ipc::Service>,
    name: &str,
    timeout: Duration,
) -> Result<iceoryx2::service::port_factory::event::PortFactory<ipc::Service>, LinkError> {
    let sname = ServiceName::new(name).map_err(|e| err("service name", name, e))?;
    retry(name, timeout, || {
        node.service_builder(&sname)
            .event()
            .max_notifiers(1)
            .max_listeners(1)
            .max_nodes(4)
            .open_or_create()
    })
}

type NoticeFactory =
    iceoryx2::service::port_factory::publish_subscribe::PortFactory<ipc::Service, u64, ()>;

fn notice_service(
    node: &Node<ipc::Service>,
    name: &str,
    timeout: Duration,
) -> Result<NoticeFactory, LinkError> {
    let sname = ServiceName::new(name).map_err(|e| err("service name", name, e))?;
    retry(name, timeout, || {
        node.service_builder(&sname)
            .publish_subscribe::<u64>()
            .subscriber_max_buffer_size(NOTICES_KEPT)
            .history_size(0)
            .max_publishers(1)
            .max_subscribers(1)
            .max_nodes(4)
            .open_or_create()
    })
}

/// The services of the wake-ups of link `link`: (wake, asleep) of the end `end` ("plant" or
/// "controller").
pub(crate) fn service_names(link: &str, end: &str) -> [String; 2] {
    [format!("dp-hil/{link}/wake-{end}"), format!("dp-hil/{link}/asleep-{end}")]
}

impl Wake {
    /// Opens the wake-ups of end `me` of link `link` (`peer` the other end's name).
    pub(crate) fn open(
        node: &Node<ipc::Service>,
        link: &str,
        me: &str,
        peer: &str,
        timeout: Duration,
    ) -> Result<Self, LinkError> {
        let [my_wake, my_asleep] = service_names(link, me);
        let [peer_wake, peer_asleep] = service_names(link, peer);
        let listener = event_service(node, &my_wake, timeout)?
            .listener_builder()
            .create()
            .map_err(|e| err("creating listener", &my_wake, e))?;
        let notifier = event_service(node, &peer_wake, timeout)?
            .notifier_builder()
            .create()
            .map_err(|e| err("creating notifier", &peer_wake, e))?;
        let asleep_tx = notice_service(node, &my_asleep, timeout)?
            .publisher_builder()
            .create()
            .map_err(|e| err("creating publisher", &my_asleep, e))?;
        let asleep_rx = notice_service(node, &peer_asleep, timeout)?
            .subscriber_builder()
            .buffer_size(NOTICES_KEPT)
            .create()
            .map_err(|e| err("creating subscriber", &peer_asleep, e))?;
        Ok(Self {
            listener,
            notifier,
            asleep_tx,
            asleep_rx,
            notices: 0,
            stats: WakeStats::default(),
            names: [my_wake, peer_wake, my_asleep, peer_asleep],
        })
    }

    /// Blocks until the peer wakes this end or until `deadline`, unless `arrived` (this end's
    /// last look at its link, after its notice is out) finds something. May return early.
    pub(crate) fn sleep_until(
        &mut self,
        deadline: Instant,
        arrived: impl FnOnce() -> Result<bool, LinkError>,
    ) -> Result<(), LinkError> {
        let [wake, _, asleep, _] = &self.names;
        // Notifications for samples already taken go first, so that the wait below ends only
        // for one sent after this notice.
        match self.listener.try_wait(|_| {}) {
            Ok(_) | Err(ListenerWaitError::InterruptSignal) => {}
            Err(e) => return Err(err("listener", wake, e)),
        }
        self.notices += 1;
        self.asleep_tx.send_copy(self.notices).map_err(|e| err("send", asleep, e))?;
        fence(Ordering::SeqCst);
        if arrived()? {
            return Ok(());
        }
        let left = deadline.saturating_duration_since(Instant::now());
        if left.is_zero() {
            return Ok(());
        }
        self.stats.sleeps += 1;
        match self.listener.timed_wait(|_| {}, left) {
            // A signal (Ctrl-C) ends the wait like a wake-up: the caller looks at its stop flag.
            Ok(_) | Err(ListenerWaitError::InterruptSignal) => Ok(()),
            Err(e) => Err(err("listener", wake, e)),
        }
    }

    /// Wakes the peer if it said it sleeps; called after every sample this end publishes.
    pub(crate) fn wake_peer(&mut self) -> Result<(), LinkError> {
        fence(Ordering::SeqCst);
        let mut asleep = false;
        let [_, peer_wake, _, peer_asleep] = &self.names;
        while self.asleep_rx.receive().map_err(|e| err("receive", peer_asleep, e))?.is_some() {
            asleep = true;
        }
        if asleep {
            self.stats.notifies += 1;
            self.notifier.notify().map_err(|e| err("notify", peer_wake, e))?;
        }
        Ok(())
    }

    /// The counts so far.
    pub(crate) fn stats(&self) -> WakeStats {
        self.stats
    }
}
