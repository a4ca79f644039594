//! The harness's control messages between the two sides of a session: one postcard enum,
//! carried by the link beside the protocol frames ([`IpcEnd::send_control`]) and never handed to
//! the plant or the controller, nor fed into the run's digest.
//!
//! Both sides are the same build of `hil` (the announce's `Hello` carries the protocol version
//! and schema hash, checked first), so the layout is postcard's of [`Control`] and nothing more.

use std::fmt;

use protocol::{Hello, MAX_FRAME_LEN};
use serde::{Deserialize, Serialize};

use crate::engine::clock::Clock;
use crate::engine::tick::ControllerReport;
use crate::link::LinkError;
use crate::link::ipc::IpcEnd;

/// The side of a session.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Peer {
    /// `hil plant`.
    Plant,
    /// `hil controller`.
    Controller,
}

impl Peer {
    /// The command that starts this side.
    pub fn command(self) -> &'static str {
        match self {
            Peer::Plant => "hil plant",
            Peer::Controller => "hil controller",
        }
    }

    /// The other side.
    pub fn other(self) -> Peer {
        match self {
            Peer::Plant => Peer::Controller,
            Peer::Controller => Peer::Plant,
        }
    }
}

impl fmt::Display for Peer {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Peer::Plant => "plant",
            Peer::Controller => "controller",
        })
    }
}

/// What the controller side announces until the plant side answers.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Announce {
    /// Protocol version, schema hash and role.
    pub hello: Hello,
    /// The controller side's clock.
    pub clock: Clock,
    /// The digest of its scenario and loop configuration.
    pub scenario_digest: u64,
    /// The digest of its controller configuration.
    pub config_digest: u64,
}

/// A control message.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Control {
    /// The controller side's announce.
    Announce(Announce),
    /// Part `part` of `parts` of the controller side's settings (their JSON), sent before each
    /// announce so that the plant side can name the settings that differ
    /// ([`crate::engine::session::settings()`]).
    Settings {
        /// This part's index.
        part: u16,
        /// How many parts there are.
        parts: u16,
        /// Its bytes.
        bytes: Vec<u8>,
    },
    /// The plant side's answer: its `Hello` and the wall-clock instant (Unix ns) both real-time
    /// pacers start on (0 in lockstep).
    Start {
        /// The plant side's protocol version, schema hash and role.
        hello: Hello,
        /// Unix ns of tick 0.
        start_unix_ns: u128,
    },
    /// A refusal, naming what differs.
    Refuse(String),
    /// The sender has sent every frame due through tick `tick_us`, and sends none before
    /// tick `next_us`, its next barrier (µs).
    Barrier {
        /// This tick.
        tick_us: u64,
        /// The sender's next barrier.
        next_us: u64,
    },
    /// The sender was asked to stop ([`crate::engine::stop`]) and runs no tick from this one
    /// (µs) on.
    Stop(u64),
    /// The controller side's report at the end of the run.
    Done(ControllerReport),
    /// The plant side has the report.
    Bye,
}

impl Control {
    /// What kind of message this is, as errors name it.
    pub fn name(&self) -> &'static str {
        match self {
            Control::Announce(_) => "announce",
            Control::Settings { .. } => "settings",
            Control::Start { .. } => "start",
            Control::Refuse(_) => "refuse",
            Control::Barrier { .. } => "barrier",
            Control::Stop(_) => "stop",
            Control::Done(_) => "done",
            Control::Bye => "bye",
        }
    }

    /// A refusal with `why`, cut (at a character) to what one message holds.
    pub fn refuse(why: &str) -> Self {
        // Postcard spends at most 3 bytes on the variant and the length of a string this short.
        let mut cut = why.len().min(MAX_FRAME_LEN - 3);
        while !why.is_char_boundary(cut) {
            cut -= 1;
        }
        Control::Refuse(why[..cut].to_owned())
    }

    /// The message's bytes on the link.
    pub fn encode<'b>(&self, buf: &'b mut [u8; MAX_FRAME_LEN]) -> Result<&'b [u8], ControlError> {
        postcard::to_slice(self, buf)
            .map(|b| &*b)
            .map_err(|error| ControlError::Encode { what: self.name(), error })
    }

    /// The message of `bytes`.
    pub fn decode(bytes: &[u8]) -> Result<Self, ControlError> {
        postcard::from_bytes(bytes)
            .map_err(|error| ControlError::Decode { len: bytes.len(), error })
    }
}

/// Why a control message could not be sent or read.
#[derive(Debug, thiserror::Error)]
pub enum ControlError {
    /// The message does not fit in one sample of the link.
    #[error("the {what} message does not fit in {MAX_FRAME_LEN} bytes: {error}")]
    Encode {
        /// Which message.
        what: &'static str,
        /// Postcard's reason.
        error: postcard::Error,
    },
    /// The bytes are not a control message of this build.
    #[error(
        "a control message of {len} bytes that does not parse (another build of `hil`?): {error}"
    )]
    Decode {
        /// Bytes received.
        len: usize,
        /// Postcard's reason.
        error: postcard::Error,
    },
    /// The link failed.
    #[error(transparent)]
    Link(#[from] LinkError),
}

/// Sends `msg` on `end`.
pub fn send(end: &mut IpcEnd, msg: &Control) -> Result<(), ControlError> {
    let mut buf = [0u8; MAX_FRAME_LEN];
    end.send_control(msg.encode(&mut buf)?)?;
    Ok(())
}

/// The oldest waiting control message on `end`, if any (frames met on the way stay queued).
pub fn recv(end: &mut IpcEnd) -> Result<Option<Control>, ControlError> {
    end.recv_control()?.map(|b| Control::decode(&b)).transpose()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::clock::Percentiles;
    use crate::engine::impair::ImpairStats;
    use protocol::Role;
    use std::time::Duration;

    #[test]
    fn every_message_round_trips_and_fits() {
        let most = Percentiles {
            count: usize::MAX,
            p50: Duration::MAX,
            p99: Duration::MAX,
            max: Duration::MAX,
        };
        let m = u64::MAX;
        let report = ControllerReport {
            steps: m,
            frames_in: m,
            decode_errors: m,
            digest: m,
            command_link: ImpairStats {
                pushed: m,
                dropped: m,
                dropped_in_burst: m,
                bursts: m,
                frozen: m,
                reordered: m,
                duplicated: m,
                delivered: m,
            },
            deadline_misses: m,
            wake: Some(most),
            compute: Some(most),
            conditions: Some(crate::engine::rt::ThreadConditions {
                fifo_priority: Some(u8::MAX),
                memory_locked: true,
                cpu_mask: u64::MAX,
            }),
        };
        let all = [
            Control::Announce(Announce {
                hello: Hello::new(Role::Controller),
                clock: Clock::Realtime { speedup: 4.0 },
                scenario_digest: m,
                config_digest: 1,
            }),
            Control::Settings { part: u16::MAX, parts: u16::MAX, bytes: vec![0xff; 240] },
            Control::Start { hello: Hello::new(Role::Plant), start_unix_ns: u128::MAX },
            Control::refuse(&"é".repeat(400)),
            Control::Barrier { tick_us: m, next_us: m },
            Control::Stop(m),
            Control::Done(report),
            Control::Bye,
        ];
        let mut buf = [0u8; MAX_FRAME_LEN];
        for c in all {
            let bytes = c.encode(&mut buf).unwrap().to_vec();
            assert_eq!(Control::decode(&bytes).unwrap(), c);
        }
        let e = Control::decode(&[200, 1]).unwrap_err().to_string();
        assert!(e.starts_with("a control message of 2 bytes that does not parse"), "{e}");
    }
}
