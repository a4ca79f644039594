//! Why a session fails: typed, each naming the peer, the tick and what differed.

use std::time::Duration;

use crate::engine::clock::{Clock, TimingError};
use crate::engine::run::RunError;
use crate::engine::session::control::{ControlError, Peer};
use crate::engine::session::settings::Difference;
use crate::link::LinkError;
use crate::link::ipc::SUBSCRIBER_BUFFER;

/// What differs between the two sides (checked in this order).
#[derive(Debug, thiserror::Error)]
pub enum Mismatch {
    /// Protocol version, schema or role.
    #[error("protocol handshake: {0}")]
    Protocol(protocol::Error),
    /// The clocks.
    #[error("the controller runs with {}, this plant with {}", controller.flags(), plant.flags())]
    Clock {
        /// The controller side's.
        controller: Clock,
        /// The plant side's.
        plant: Clock,
    },
    /// The controller configurations (digests).
    #[error(
        "the controller runs another controller configuration (digest {controller:#018x}) than \
         this scenario needs ({plant:#018x}): start both sides with the same scenario flags and \
         database"
    )]
    Config {
        /// The controller side's.
        controller: u64,
        /// What the plant side's scenario needs.
        plant: u64,
    },
    /// The scenarios: the settings that differ, or (when the controller's settings did not
    /// arrive, or all agree) the digests.
    #[error(
        "the controller was started with another scenario ({}): start both sides with the same \
         scenario flags",
        scenario_differences(differ, *controller, *plant)
    )]
    Scenario {
        /// The controller side's digest.
        controller: u64,
        /// The plant side's digest.
        plant: u64,
        /// The settings that differ.
        differ: Vec<Difference>,
    },
    /// The peer's handshake message does not parse.
    #[error("{0}")]
    Unreadable(ControlError),
}

/// How a peer was lost.
#[derive(Debug, thiserror::Error)]
pub enum Lost {
    /// Its process died.
    #[error(
        "its process died (iceoryx2 reports node {} dead; removed the stale resources of \
         {cleaned} dead node(s), {failed} failed)",
        nodes.join(", ")
    )]
    Died {
        /// The nodes iceoryx2 reports dead.
        nodes: Vec<String>,
        /// Dead nodes whose resources were removed.
        cleaned: u64,
        /// Dead nodes whose removal failed.
        failed: u64,
    },
    /// Its ports left the link.
    #[error("it left the link")]
    Left,
    /// It sent nothing for longer than the peer timeout.
    #[error("nothing received for {silent:?} (peer timeout {timeout:?})")]
    Silent {
        /// How long it had been silent.
        silent: Duration,
        /// The peer timeout.
        timeout: Duration,
    },
}

/// Why a session failed.
#[derive(Debug, thiserror::Error)]
pub enum SessionError {
    /// The peer never showed up.
    #[error(
        "no `{cmd}` on link `{link}` within {waited:?}: start one with `{cmd} --link {link}` and \
         the same scenario and clock flags (or raise --connect-timeout-s)",
        cmd = peer.command()
    )]
    NoPeer {
        /// The side waited for.
        peer: Peer,
        /// The link name.
        link: String,
        /// How long this side waited.
        waited: Duration,
    },
    /// This side refused its peer.
    #[error("refused the {peer}: {why}")]
    Refused {
        /// The side refused.
        peer: Peer,
        /// What differs.
        why: Mismatch,
    },
    /// The peer refused this side.
    #[error("the {peer} refused this {}: {why}", peer.other())]
    RefusedBy {
        /// The side that refused.
        peer: Peer,
        /// Its reason, as it sent it.
        why: String,
    },
    /// The peer died, left or went silent while this side waited for it.
    #[error("tick {tick_us} µs: lost the {peer}: {how}")]
    PeerLost {
        /// The side lost.
        peer: Peer,
        /// The tick this side was at (µs).
        tick_us: u64,
        /// How.
        how: Lost,
    },
    /// A real-time loop failed and the peer's process is gone: dead (`dead` names its nodes)
    /// or off the link (`dead` empty).
    #[error("{error}: lost the peer: {}", loop_lost(dead, *cleaned))]
    LoopLostPeer {
        /// The loop's error.
        error: RunError,
        /// The nodes iceoryx2 reports dead.
        dead: Vec<String>,
        /// Dead nodes whose resources were removed.
        cleaned: u64,
    },
    /// Frames were overwritten in the subscriber buffer: more were due at one tick than it holds.
    #[error(
        "tick {tick_us} µs: {lost} sample(s) from the {peer} were overwritten in the subscriber \
         buffer ({SUBSCRIBER_BUFFER} samples): too many frames due at one tick for a two-process \
         run"
    )]
    Overwritten {
        /// The sending side.
        peer: Peer,
        /// The tick (µs).
        tick_us: u64,
        /// Samples lost.
        lost: u64,
    },
    /// The peer's barrier names another tick than this side's.
    #[error(
        "tick {tick_us} µs: the {peer} is at tick {peer_tick_us} µs: the sides are out of step"
    )]
    OutOfStep {
        /// The peer.
        peer: Peer,
        /// This side's tick (µs).
        tick_us: u64,
        /// The peer's (µs).
        peer_tick_us: u64,
    },
    /// A control message came that has no place where it came.
    #[error("tick {tick_us} µs: unexpected {got} message from the {peer}")]
    Unexpected {
        /// The peer.
        peer: Peer,
        /// The tick (µs).
        tick_us: u64,
        /// The message's name ([`crate::engine::session::control::Control::name`]).
        got: &'static str,
    },
    /// A control message from the peer could not be read.
    #[error("tick {tick_us} µs: from the {peer}: {error}")]
    BadControl {
        /// The peer.
        peer: Peer,
        /// The tick (µs).
        tick_us: u64,
        /// Why.
        error: ControlError,
    },
    /// A control message could not be sent.
    #[error("{0}")]
    Control(#[from] ControlError),
    /// The link failed.
    #[error("{0}")]
    Link(#[from] LinkError),
    /// The loop failed.
    #[error("{0}")]
    Run(#[from] RunError),
    /// The common start instant is unusable.
    #[error("{0}")]
    Timing(#[from] TimingError),
    /// A stop was asked for ([`crate::engine::stop`]) before the run began.
    #[error("stopped while waiting for the {peer}: the run did not begin")]
    Stopped {
        /// The side waited for.
        peer: Peer,
    },
}

/// At most this many differing settings are listed, then how many more.
const LISTED: usize = 8;

fn scenario_differences(differ: &[Difference], controller: u64, plant: u64) -> String {
    if differ.is_empty() {
        return format!("digest {controller:#018x}, here {plant:#018x}");
    }
    let mut list: Vec<String> = differ.iter().take(LISTED).map(|d| d.to_string()).collect();
    if differ.len() > LISTED {
        list.push(format!("and {} more", differ.len() - LISTED));
    }
    list.join("; ")
}

fn loop_lost(dead: &[String], cleaned: u64) -> String {
    if dead.is_empty() {
        "it left the link".into()
    } else {
        format!("iceoryx2 reports node {} dead (removed {cleaned} dead node(s))", dead.join(", "))
    }
}

impl SessionError {
    /// Whether the two sides disagree, or this side's place on the link is taken (bad input:
    /// exit code 2), not a failed run.
    pub fn is_refusal(&self) -> bool {
        matches!(
            self,
            SessionError::Refused { .. }
                | SessionError::RefusedBy { .. }
                | SessionError::Link(LinkError::EndTaken { .. })
        )
    }

    /// Whether the peer was lost during the run (the plant keeps what ran).
    pub fn lost_peer(&self) -> bool {
        matches!(
            self,
            SessionError::PeerLost { .. }
                | SessionError::LoopLostPeer { .. }
                | SessionError::Run(RunError::PeerLost { .. })
        )
    }
}
