//! A UDP datagram link on the loopback interface: the plant's and the controller's ends in one
//! process, each a socket on 127.0.0.1, for comparing iceoryx2 and the in-process channel with
//! the network stack a DP computer on Ethernet would sit behind.
//!
//! Each datagram is a 4-byte little-endian sequence number followed by one frame. UDP may drop
//! a datagram (a full receive buffer); the receiver counts the gaps in the sequence as
//! [`LinkStats::lost`], so a loss is reported, never hidden. Loopback does not reorder.

use std::net::UdpSocket;
use std::time::Instant;

use protocol::MAX_FRAME_LEN;

use crate::link::{LinkError, LinkStats, Transport, check_frame_len};

const SEQ_LEN: usize = 4;

/// One end of a UDP loopback link.
pub struct UdpEnd {
    sock: UdpSocket,
    next_tx: u32,
    next_rx: u32,
    datagram: [u8; SEQ_LEN + MAX_FRAME_LEN],
    stats: LinkStats,
}

fn io(op: &'static str) -> impl Fn(std::io::Error) -> LinkError {
    move |e| LinkError::Udp { op, reason: e.to_string() }
}

/// Two ends connected to each other on 127.0.0.1 (ports chosen by the OS).
pub fn udp_pair() -> Result<(UdpEnd, UdpEnd), LinkError> {
    let bind = || UdpSocket::bind("127.0.0.1:0").map_err(io("bind"));
    let (a, b) = (bind()?, bind()?);
    a.connect(b.local_addr().map_err(io("local address"))?).map_err(io("connect"))?;
    b.connect(a.local_addr().map_err(io("local address"))?).map_err(io("connect"))?;
    let end = |sock: UdpSocket| -> Result<UdpEnd, LinkError> {
        sock.set_nonblocking(true).map_err(io("set non-blocking"))?;
        Ok(UdpEnd {
            sock,
            next_tx: 0,
            next_rx: 0,
            datagram: [0; SEQ_LEN + MAX_FRAME_LEN],
            stats: LinkStats::default(),
        })
    };
    Ok((end(a)?, end(b)?))
}

impl Transport for UdpEnd {
    fn send(&mut self, frame: &[u8]) -> Result<(), LinkError> {
        check_frame_len(frame)?;
        self.datagram[..SEQ_LEN].copy_from_slice(&self.next_tx.to_le_bytes());
        self.datagram[SEQ_LEN..SEQ_LEN + frame.len()].copy_from_slice(frame);
        match self.sock.send(&self.datagram[..SEQ_LEN + frame.len()]) {
            Ok(_) => {}
            // A full send buffer: the datagram is lost here, and the receiver will count it.
            Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => {}
            // Nobody listens at the peer's port any more.
            Err(e) if e.kind() == std::io::ErrorKind::ConnectionRefused => {
                return Err(LinkError::PeerGone("UDP peer's socket closed"));
            }
            Err(e) => return Err(io("send")(e)),
        }
        self.next_tx = self.next_tx.wrapping_add(1);
        self.stats.sent += 1;
        Ok(())
    }

    fn try_recv(&mut self, buf: &mut [u8]) -> Result<Option<usize>, LinkError> {
        let n = match self.sock.recv(&mut self.datagram) {
            Ok(n) => n,
            Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => return Ok(None),
            Err(e) if e.kind() == std::io::ErrorKind::ConnectionRefused => {
                return Err(LinkError::PeerGone("UDP peer's socket closed"));
            }
            Err(e) => return Err(io("receive")(e)),
        };
        let Some(frame_len) = n.checked_sub(SEQ_LEN).filter(|&l| l > 0) else {
            return Err(LinkError::BadFrameLength(n.saturating_sub(SEQ_LEN)));
        };
        let mut seq = [0u8; SEQ_LEN];
        seq.copy_from_slice(&self.datagram[..SEQ_LEN]);
        let seq = u32::from_le_bytes(seq);
        self.stats.lost += u64::from(seq.wrapping_sub(self.next_rx));
        self.next_rx = seq.wrapping_add(1);
        let Some(dst) = buf.get_mut(..frame_len) else {
            // The datagram is gone from the socket; losing it must be said.
            self.stats.lost += 1;
            return Err(LinkError::BufferTooSmall { needed: frame_len });
        };
        dst.copy_from_slice(&self.datagram[SEQ_LEN..n]);
        self.stats.received += 1;
        Ok(Some(frame_len))
    }

    fn stats(&self) -> LinkStats {
        self.stats
    }

    /// Blocks in the kernel until a datagram is there or `deadline` passes (a peek with the
    /// socket's receive timeout), so a waiting loop costs no CPU.
    fn wait_readable(&mut self, deadline: Instant) -> Result<(), LinkError> {
        let left = deadline.saturating_duration_since(Instant::now());
        if left.is_zero() {
            return Ok(());
        }
        self.sock.set_nonblocking(false).map_err(io("set blocking"))?;
        self.sock.set_read_timeout(Some(left)).map_err(io("set receive timeout"))?;
        let mut one = [0u8; 1];
        let r = self.sock.peek(&mut one);
        self.sock.set_nonblocking(true).map_err(io("set non-blocking"))?;
        match r {
            Ok(_) => Ok(()),
            Err(e)
                if matches!(
                    e.kind(),
                    std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                ) =>
            {
                Ok(())
            }
            // A refused earlier send shows here; the next receive reports it.
            Err(e) if e.kind() == std::io::ErrorKind::ConnectionRefused => Ok(()),
            Err(e) => Err(io("wait")(e)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frames_cross_both_ways_in_order_and_gaps_count_as_lost() {
        let (mut a, mut b) = udp_pair().unwrap();
        let mut buf = [0u8; MAX_FRAME_LEN];
        for f in [&b"one\0"[..], b"two\0", b"three\0"] {
            a.send(f).unwrap();
        }
        b.wait_readable(Instant::now() + std::time::Duration::from_secs(1)).unwrap();
        let mut got = Vec::new();
        let t0 = Instant::now();
        while got.len() < 3 && t0.elapsed() < std::time::Duration::from_secs(2) {
            if let Some(n) = b.try_recv(&mut buf).unwrap() {
                got.push(buf[..n].to_vec());
            }
        }
        assert_eq!(got, vec![b"one\0".to_vec(), b"two\0".to_vec(), b"three\0".to_vec()]);
        assert_eq!((b.stats().received, b.stats().lost), (3, 0));
        // A datagram that never reached the socket (as if dropped): its sequence number is
        // skipped, and the receiver counts one lost.
        a.next_tx += 1;
        a.send(b"four\0").unwrap();
        b.send(b"back\0").unwrap();
        let t0 = Instant::now();
        while b.try_recv(&mut buf).unwrap().is_none() && t0.elapsed().as_secs() < 2 {}
        assert_eq!(&buf[..5], b"four\0");
        assert_eq!(b.stats().lost, 1);
        let t0 = Instant::now();
        while a.try_recv(&mut buf).unwrap().is_none() && t0.elapsed().as_secs() < 2 {}
        assert_eq!(&buf[..5], b"back\0");
        assert!(matches!(a.send(&[]), Err(LinkError::BadFrameLength(0))));
    }
}
