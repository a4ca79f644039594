//! Links carry frames (the byte strings of [`protocol::encode_frame`]) between the two sides.
//!
//! A [`Transport`] is one end of a bidirectional, reliable, order-preserving frame link: whatever
//! it loses it must report ([`LinkStats::lost`]), never hide. The faults of a real link are added
//! in front of it by [`crate::engine::impair`], so the same seeded faults run over every transport.

pub mod ipc;
pub mod record;
pub mod udp;
pub mod wake;

use std::collections::VecDeque;
use std::fmt;
use std::sync::mpsc;
use std::time::{Duration, Instant};

use protocol::MAX_FRAME_LEN;

/// The direction a frame travels.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Direction {
    /// Plant → controller: sensor samples, thruster feedback, heartbeats (`ToController`).
    ToController,
    /// Controller → plant: actuator commands, handshake replies, heartbeats (`ToPlant`).
    ToPlant,
}

impl Direction {
    /// The byte that stands for this direction in a log file (see [`crate::link::record`]).
    pub const fn code(self) -> u8 {
        match self {
            Direction::ToController => 0,
            Direction::ToPlant => 1,
        }
    }

    /// The direction of a log byte, if it is one.
    pub const fn from_code(code: u8) -> Option<Self> {
        match code {
            0 => Some(Direction::ToController),
            1 => Some(Direction::ToPlant),
            _ => None,
        }
    }
}

impl fmt::Display for Direction {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Direction::ToController => "plant→controller",
            Direction::ToPlant => "controller→plant",
        })
    }
}

/// What can go wrong on a link.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum LinkError {
    /// The frame is empty or longer than [`MAX_FRAME_LEN`] bytes.
    #[error("frame of {0} bytes: a frame has 1..={MAX_FRAME_LEN} bytes")]
    BadFrameLength(usize),
    /// The receive buffer is shorter than the frame waiting in the link.
    #[error("receive buffer too small: the frame has {needed} bytes")]
    BufferTooSmall {
        /// Bytes of the waiting frame.
        needed: usize,
    },
    /// The other end is gone (channel closed, or the peer's process died).
    #[error("peer gone: {0}")]
    PeerGone(&'static str),
    /// Another process holds this end of the link already (a second plant or a second
    /// controller on one link name).
    #[error(
        "link `{link}` already has a {end} attached (another `hil {end} --link {link}`, or a \
         `hil run --link {link}`, is using it): a link takes one plant and one controller; stop \
         the other {end} or give this one another --link"
    )]
    EndTaken {
        /// The link name.
        link: String,
        /// The end taken: "plant" or "controller".
        end: &'static str,
    },
    /// A UDP socket operation failed.
    #[error("transport failure: UDP: {op}: {reason}")]
    Udp {
        /// What was being done ("bind", "send", …).
        op: &'static str,
        /// The operating system's error.
        reason: String,
    },
    /// iceoryx2 failed an operation on a node, service or port.
    #[error("transport failure: iceoryx2: {op}{}: {reason}", on_service(service))]
    Iceoryx2 {
        /// What was being done ("creating publisher", "send", …).
        op: &'static str,
        /// The service it was done on, if one.
        service: Option<String>,
        /// iceoryx2's error.
        reason: String,
    },
    /// A sample on the link is not what the harness sends: an unknown kind, or a batch whose
    /// records do not add up.
    #[error("malformed sample on {service}: {reason}")]
    MalformedSample {
        /// The service it came on.
        service: String,
        /// What is wrong with it.
        reason: &'static str,
    },
}

fn on_service(service: &Option<String>) -> String {
    service.as_ref().map_or_else(String::new, |s| format!(" {s}"))
}

/// Counters every transport keeps.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct LinkStats {
    /// Frames sent.
    pub sent: u64,
    /// Frames received.
    pub received: u64,
    /// Frames the transport itself lost (buffer overflow), detected by its own sequence numbers.
    pub lost: u64,
}

/// One end of a bidirectional frame link.
pub trait Transport {
    /// Sends one whole frame (delimiter included). Does not block.
    fn send(&mut self, frame: &[u8]) -> Result<(), LinkError>;

    /// Takes the oldest waiting frame into `buf` and returns its length, or `None` if nothing is
    /// waiting. Does not block. A `buf` of [`MAX_FRAME_LEN`] bytes always suffices.
    fn try_recv(&mut self, buf: &mut [u8]) -> Result<Option<usize>, LinkError>;

    /// The counters so far.
    fn stats(&self) -> LinkStats;

    /// Waits until a frame may be waiting or until `deadline`, whichever is first, so that a
    /// real-time loop can take frames in as they arrive without spinning. It may return early
    /// with nothing waiting; the caller then calls [`Transport::try_recv`] and waits again. The
    /// default sleeps at most [`POLL_INTERVAL`] (a transport with no wake-up of its own is
    /// polled).
    fn wait_readable(&mut self, deadline: Instant) -> Result<(), LinkError> {
        let left = deadline.saturating_duration_since(Instant::now());
        if !left.is_zero() {
            std::thread::sleep(left.min(POLL_INTERVAL));
        }
        Ok(())
    }
}

/// How often [`Transport::wait_readable`] looks again on a transport that cannot wake its
/// receiver.
pub const POLL_INTERVAL: Duration = Duration::from_micros(50);

/// Checks a frame's length against the protocol's limits.
pub fn check_frame_len(frame: &[u8]) -> Result<(), LinkError> {
    if frame.is_empty() || frame.len() > MAX_FRAME_LEN {
        return Err(LinkError::BadFrameLength(frame.len()));
    }
    Ok(())
}

/// One end of an in-process link: a pair of unbounded channels, so it never loses a frame and
/// works across threads (the real-time loop runs the controller in its own thread).
pub struct InProcEnd {
    tx: mpsc::Sender<Vec<u8>>,
    rx: mpsc::Receiver<Vec<u8>>,
    /// Frames taken from the channel and not yet returned: one that did not fit the caller's
    /// buffer, or one a wait took.
    held: VecDeque<Vec<u8>>,
    stats: LinkStats,
}

/// A connected pair of in-process ends: what the first sends, the second receives, and back.
pub fn inproc_pair() -> (InProcEnd, InProcEnd) {
    let (tx_a, rx_b) = mpsc::channel();
    let (tx_b, rx_a) = mpsc::channel();
    let end = |tx, rx| InProcEnd { tx, rx, held: VecDeque::new(), stats: LinkStats::default() };
    (end(tx_a, rx_a), end(tx_b, rx_b))
}

impl Transport for InProcEnd {
    fn send(&mut self, frame: &[u8]) -> Result<(), LinkError> {
        check_frame_len(frame)?;
        self.tx
            .send(frame.to_vec())
            .map_err(|_| LinkError::PeerGone("in-process channel closed"))?;
        self.stats.sent += 1;
        Ok(())
    }

    fn try_recv(&mut self, buf: &mut [u8]) -> Result<Option<usize>, LinkError> {
        let frame = match self.held.pop_front() {
            Some(f) => f,
            None => match self.rx.try_recv() {
                Ok(f) => f,
                Err(mpsc::TryRecvError::Empty) => return Ok(None),
                Err(mpsc::TryRecvError::Disconnected) => {
                    return Err(LinkError::PeerGone("in-process channel closed"));
                }
            },
        };
        let Some(dst) = buf.get_mut(..frame.len()) else {
            let needed = frame.len();
            self.held.push_front(frame);
            return Err(LinkError::BufferTooSmall { needed });
        };
        dst.copy_from_slice(&frame);
        self.stats.received += 1;
        Ok(Some(frame.len()))
    }

    fn stats(&self) -> LinkStats {
        self.stats
    }

    /// Blocks on the channel: the sender's frame wakes it.
    fn wait_readable(&mut self, deadline: Instant) -> Result<(), LinkError> {
        if !self.held.is_empty() {
            return Ok(());
        }
        let left = deadline.saturating_duration_since(Instant::now());
        match self.rx.recv_timeout(left) {
            Ok(f) => self.held.push_back(f),
            Err(mpsc::RecvTimeoutError::Timeout) => {}
            Err(mpsc::RecvTimeoutError::Disconnected) => {
                return Err(LinkError::PeerGone("in-process channel closed"));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inproc_carries_frames_both_ways_in_order() {
        let (mut a, mut b) = inproc_pair();
        a.send(&[1, 2, 0]).unwrap();
        a.send(&[3, 0]).unwrap();
        b.send(&[9, 0]).unwrap();
        let mut buf = [0u8; MAX_FRAME_LEN];
        assert_eq!(b.try_recv(&mut buf).unwrap(), Some(3));
        assert_eq!(&buf[..3], &[1, 2, 0]);
        assert_eq!(b.try_recv(&mut buf).unwrap(), Some(2));
        assert_eq!(&buf[..2], &[3, 0]);
        assert_eq!(b.try_recv(&mut buf).unwrap(), None);
        assert_eq!(a.try_recv(&mut buf).unwrap(), Some(2));
        assert_eq!(a.stats(), LinkStats { sent: 2, received: 1, lost: 0 });
    }

    #[test]
    fn bad_lengths_and_small_buffers_are_errors_not_losses() {
        let (mut a, mut b) = inproc_pair();
        assert_eq!(a.send(&[]), Err(LinkError::BadFrameLength(0)));
        assert_eq!(a.send(&[1; MAX_FRAME_LEN + 1]), Err(LinkError::BadFrameLength(264)));
        a.send(&[5, 6, 7, 0]).unwrap();
        let mut small = [0u8; 2];
        assert_eq!(b.try_recv(&mut small), Err(LinkError::BufferTooSmall { needed: 4 }));
        let mut buf = [0u8; 8];
        assert_eq!(b.try_recv(&mut buf).unwrap(), Some(4), "the frame was kept, not dropped");
    }

    #[test]
    fn a_dropped_peer_is_reported() {
        let (mut a, b) = inproc_pair();
        drop(b);
        assert!(matches!(a.send(&[1, 0]), Err(LinkError::PeerGone(_))));
        let mut buf = [0u8; 8];
        assert!(matches!(a.try_recv(&mut buf), Err(LinkError::PeerGone(_))));
    }
}
