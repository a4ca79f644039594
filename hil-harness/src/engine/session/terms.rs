//! What both sides of a session must agree on, and how long they wait for each other.

use std::time::Duration;

use protocol::Fnv1a64;

use crate::engine::clock::Clock;
use crate::engine::run::LoopConfig;
use crate::engine::session::settings::Setting;

/// How often the controller side repeats its announce while nobody answers.
pub const ANNOUNCE_EVERY: Duration = Duration::from_millis(50);
/// Spin before a real-time pacer's deadline.
pub(super) const SPIN: Duration = Duration::from_micros(200);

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
    /// The settings behind `scenario_digest`, in words ([`crate::engine::session::settings()`]):
    /// the controller side sends them, the plant side names those that differ.
    pub settings: Vec<Setting>,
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
