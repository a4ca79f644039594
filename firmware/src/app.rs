//! The application: the handshake, the inbox of one period, and the controller step. Board
//! independent.
//!
//! The host owns the clock. It sends the messages due at the controller, then a
//! [`protocol::Heartbeat`] from the plant whose `tick_us` is the step time; the firmware runs
//! exactly one step per such heartbeat and answers with the [`protocol::ActuatorCommand`] (and
//! its own time of the step, [`protocol::StepTime`]). So a dropped or delayed sensor frame is handled exactly as on
//! the host (dead reckoning), and the closed loop can be compared with the host-native run.
//! In a real-time run the host sends the trigger on its wall-clock grid; the firmware has no
//! clock of its own to step on (a board's timer would be the next step for a stand-alone DP
//! computer).
//!
//! Configuration: the firmware starts with its built-in configuration ([`vessel::config`]); a
//! host may load another with [`protocol::ConfigChunk`]s after the handshake (see the protocol
//! crate's *Configuration load*), which replaces the controller only when the bytes decode, their
//! digest is the announced one, and the configuration passes its check.

use controller::{ConfigError, Controller, ControllerConfig};
use heapless::Vec;
use protocol::{
    ConfigChunk, ConfigRefusal, ConfigReply, Heartbeat, HelloReply, MAX_CONFIG_LEN,
    REFUSAL_TEXT_LEN, Role, ToController, ToPlant, alarm,
};

use crate::link::Link;
use crate::vessel;

/// Messages buffered between two steps. More than that in one period is an overload: the newest
/// are dropped, counted, and `LINK_LOST` is raised in the next command.
pub const INBOX: usize = 16;

/// The firmware application.
pub struct App {
    ctl: Controller<f32>,
    inbox: Vec<ToController, INBOX>,
    digest: u64,
    load: ConfigLoad,
    /// Messages dropped because the inbox was full.
    pub inbox_overflows: u32,
    /// Whether a plant completed the handshake.
    pub connected: bool,
}

impl App {
    /// Builds the controller from the built-in configuration ([`vessel::config`]), checked by the
    /// same `try_build` as on the host.
    pub fn new() -> Result<App, ConfigError> {
        let cfg = vessel::config();
        let ctl = cfg.try_build::<f32>()?;
        Ok(App {
            digest: cfg.digest(),
            ctl,
            load: ConfigLoad::new(),
            inbox: Vec::new(),
            inbox_overflows: 0,
            connected: false,
        })
    }

    /// The configuration digest reported in the handshake.
    pub fn config_digest(&self) -> u64 {
        self.digest
    }

    /// Takes one received message; returns the step time (µs) when it is the plant's step
    /// trigger (lockstep), else `None`.
    pub fn on_message(&mut self, msg: ToController, link: &mut Link) -> Option<u64> {
        match msg {
            ToController::Hello(h) => {
                let reply = HelloReply::answering(&h, self.digest);
                self.connected = reply.accepted();
                link.send(&ToPlant::HelloReply(reply));
                None
            }
            ToController::Heartbeat(Heartbeat { role: Role::Plant, tick_us }) => Some(tick_us),
            ToController::Config(chunk) => {
                if let Some(refused) = self.on_config(&chunk) {
                    let config_digest = self.digest;
                    link.send(&ToPlant::ConfigReply(ConfigReply { config_digest, refused }));
                }
                None
            }
            other => {
                if self.inbox.push(other).is_err() {
                    self.inbox_overflows = self.inbox_overflows.saturating_add(1);
                }
                None
            }
        }
    }

    /// Takes one chunk of a configuration load. `None` while the load is incomplete; when it is
    /// complete (or broken) the answer to send: `Some(None)` accepted (the controller now runs
    /// it), `Some(Some(why))` refused (the controller keeps its configuration).
    pub fn on_config(&mut self, chunk: &ConfigChunk) -> Option<Option<ConfigRefusal>> {
        let bytes = match self.load.push(chunk) {
            Ok(None) => return None,
            Ok(Some(bytes)) => bytes,
            Err(why) => return Some(Some(why.into())),
        };
        // The digest is checked before anything is built from the bytes.
        let cfg = match ControllerConfig::decode(bytes) {
            Ok(cfg) => cfg,
            Err(_) => return Some(Some(ConfigRefusal::Undecodable)),
        };
        let computed = cfg.digest();
        if computed != chunk.digest {
            return Some(Some(ConfigRefusal::DigestMismatch { computed }));
        }
        match cfg.try_build::<f32>() {
            Ok(ctl) => {
                self.ctl = ctl;
                self.digest = computed;
                self.inbox.clear();
                Some(None)
            }
            Err(e) => Some(Some(refusal(e))),
        }
    }

    /// Runs one controller period at `now_us` over the messages received since the last one,
    /// and sends the command.
    pub fn step(&mut self, now_us: u64, link: &mut Link) -> u32 {
        let mut cmd = self.ctl.step(now_us, &self.inbox);
        self.inbox.clear();
        if self.inbox_overflows > 0 {
            cmd.alarms |= alarm::LINK_LOST;
        }
        link.send(&ToPlant::Command(cmd.clone()));
        cmd.status
    }

    /// One step over `inbox` without sending: for the instruction-count benchmark.
    pub fn step_only(&mut self, now_us: u64, inbox: &[ToController]) -> protocol::ActuatorCommand {
        self.ctl.step(now_us, inbox)
    }
}

/// A configuration load being received: the bytes so far, and the length and digest its first
/// chunk announced.
struct ConfigLoad {
    buf: [u8; MAX_CONFIG_LEN],
    len: usize,
    total_len: u16,
    digest: u64,
    /// The load was refused: its remaining chunks are ignored (one answer per load).
    broken: bool,
}

impl ConfigLoad {
    const fn new() -> Self {
        ConfigLoad { buf: [0; MAX_CONFIG_LEN], len: 0, total_len: 0, digest: 0, broken: false }
    }

    /// Appends `c`: `Ok(Some(bytes))` when the load is complete, `Ok(None)` while not (or while
    /// the rest of a refused load comes in), `Err` when `c` does not continue it (the load is
    /// then dropped; a chunk at offset 0 starts another).
    fn push(&mut self, c: &ConfigChunk) -> Result<Option<&[u8]>, ChunkError> {
        if c.offset == 0 {
            self.len = 0;
            self.total_len = c.total_len;
            self.digest = c.digest;
            self.broken = false;
        } else if self.broken {
            return Ok(None);
        }
        let r = self.append(c);
        self.broken = r.is_err();
        r?;
        if self.len < usize::from(self.total_len) {
            return Ok(None);
        }
        let end = self.len;
        self.len = 0;
        // A complete load is one answer too: what follows at a non-zero offset is ignored.
        self.broken = true;
        Ok(self.buf.get(..end))
    }

    /// Copies `c`'s bytes in, when `c` continues the load.
    fn append(&mut self, c: &ConfigChunk) -> Result<(), ChunkError> {
        let expected_offset = self.len as u16;
        if c.offset != expected_offset || c.total_len != self.total_len || c.digest != self.digest {
            return Err(ChunkError::OutOfOrder { expected_offset, offset: c.offset });
        }
        let total = usize::from(c.total_len);
        let end = self.len + c.data.len();
        if total > MAX_CONFIG_LEN || end > total {
            return Err(ChunkError::TooLong { total_len: c.total_len });
        }
        let Some(dst) = self.buf.get_mut(self.len..end) else {
            return Err(ChunkError::TooLong { total_len: c.total_len });
        };
        for (d, &b) in dst.iter_mut().zip(c.data.iter()) {
            *d = b;
        }
        self.len = end;
        Ok(())
    }
}

/// A chunk that does not continue its load (the two [`ConfigRefusal`]s of the chunking, small).
#[derive(Debug, Clone, Copy)]
enum ChunkError {
    OutOfOrder { expected_offset: u16, offset: u16 },
    TooLong { total_len: u16 },
}

impl From<ChunkError> for ConfigRefusal {
    fn from(e: ChunkError) -> Self {
        match e {
            ChunkError::OutOfOrder { expected_offset, offset } => {
                ConfigRefusal::OutOfOrder { expected_offset, offset }
            }
            ChunkError::TooLong { total_len } => ConfigRefusal::TooLong { total_len },
        }
    }
}

/// The refusal that reports a configuration's failed check.
fn refusal(e: ConfigError) -> ConfigRefusal {
    match e {
        ConfigError::Invalid { field, reason } => {
            ConfigRefusal::Invalid { field: text(field), reason: text(reason) }
        }
        ConfigError::ObserverUnstable { axis, rho1_per_s } => {
            ConfigRefusal::ObserverUnstable { axis, rho1_per_s }
        }
    }
}

/// `s`, cut at a character boundary to what fits.
fn text(s: &str) -> heapless::String<REFUSAL_TEXT_LEN> {
    let mut t = heapless::String::new();
    for ch in s.chars() {
        if t.push(ch).is_err() {
            break;
        }
    }
    t
}
