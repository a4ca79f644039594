//! Processor-in-the-loop: the controller firmware (`firmware/`) running in QEMU's `mps2-an386`
//! (Cortex-M4F), reached through its UART0 on a Unix socket, as a [`ControllerSide`].
//!
//! Lockstep: the harness owns the clock. For each controller period it writes the frames due at
//! the controller, then a `Heartbeat` from the plant whose tick is the step time, and waits for
//! the `ActuatorCommand` the firmware answers with (see `firmware/src/app.rs`). Every wait is
//! bounded by a watchdog, so a hung or crashed firmware is reported, never waited on for ever.

use std::io::{Read, Write};
use std::os::unix::net::UnixStream;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use controller::ControllerConfig;
use protocol::{
    CONFIG_CHUNK_LEN, ConfigChunk, ConfigRefusal, FrameAccumulator, HandshakeResult, Heartbeat,
    Hello, MAX_CONFIG_LEN, MAX_FRAME_LEN, Role, ToController, ToPlant, decode_frame, encode_frame,
};

use crate::engine::sides::ControllerSide;

/// Where `cargo build --release` in `firmware/` puts the firmware.
pub const DEFAULT_FIRMWARE: &str = "firmware/target/thumbv7em-none-eabihf/release/firmware";

/// Longest wait for QEMU to answer (wall clock): a watchdog, not a timing requirement.
pub const WATCHDOG: Duration = Duration::from_secs(20);

/// What went wrong with the firmware or QEMU; the message says what and where.
#[derive(Debug, thiserror::Error)]
#[error("processor-in-the-loop: {0}")]
pub struct QemuError(pub String);

/// Why a configuration load did not leave the firmware running the configuration.
#[derive(Debug, thiserror::Error)]
pub enum LoadError {
    /// The link or QEMU failed, or the firmware answered nonsense.
    #[error(transparent)]
    Link(#[from] QemuError),
    /// The firmware refused the configuration.
    #[error(transparent)]
    Refused(ConfigRefused),
}

/// The firmware's refusal of a configuration, in words.
#[derive(Debug, thiserror::Error)]
#[error("the firmware refused the controller configuration: {}", describe(.0))]
pub struct ConfigRefused(pub Box<ConfigRefusal>);

/// A refusal in words.
pub fn describe(r: &ConfigRefusal) -> String {
    match r {
        ConfigRefusal::OutOfOrder { expected_offset, offset } => format!(
            "a chunk at offset {offset} where {expected_offset} was expected (chunks lost or \
             reordered on the link)"
        ),
        ConfigRefusal::TooLong { total_len } => format!(
            "the encoding ({total_len} bytes, or a chunk past it) is longer than the firmware takes \
             ({MAX_CONFIG_LEN} bytes)"
        ),
        ConfigRefusal::Undecodable => "the bytes are not a configuration of the firmware's build \
             (rebuild it from this source: `(cd firmware && cargo build --release)`)"
            .into(),
        ConfigRefusal::DigestMismatch { computed } => format!(
            "what it decoded has digest {computed:#018x}, not the one sent (the firmware was built \
             from another source)"
        ),
        ConfigRefusal::Invalid { field, reason } => format!("config field `{field}`: {reason}"),
        ConfigRefusal::ObserverUnstable { axis, rho1_per_s } => {
            format!("OBRC observer unstable at this period on axis {axis} (ρ1 = {rho1_per_s} s⁻¹)")
        }
    }
}

/// The chunks of the configuration load of `cfg` (see `protocol`'s *Configuration load*).
pub fn config_chunks(cfg: &ControllerConfig) -> Result<Vec<ConfigChunk>, QemuError> {
    let mut buf = [0u8; MAX_CONFIG_LEN];
    let n = cfg.encode(&mut buf).map_err(|e| {
        QemuError(format!(
            "the controller configuration does not encode in {MAX_CONFIG_LEN} B: {e}"
        ))
    })?;
    let digest = cfg.digest();
    let total_len = n as u16;
    Ok(buf[..n]
        .chunks(CONFIG_CHUNK_LEN)
        .enumerate()
        .map(|(i, data)| ConfigChunk {
            digest,
            total_len,
            offset: (i * CONFIG_CHUNK_LEN) as u16,
            data: data.iter().copied().collect(),
        })
        .collect())
}

/// `e_machine` of an ELF for ARM (32-bit, the Cortex-M4F of `mps2-an386`).
const EM_ARM: u16 = 40;

/// Checks that `firmware` is what QEMU's `-kernel` can boot on `mps2-an386`: an existing file
/// that is a 32-bit little-endian ELF executable for ARM. QEMU given anything else exits and
/// the link reports only a closed socket, so the file is checked before QEMU starts.
pub fn check_firmware(firmware: &Path) -> Result<(), QemuError> {
    let build = "build it with `(cd firmware && cargo build --release)`";
    if !firmware.is_file() {
        return Err(QemuError(format!("no firmware at {}: {build}", firmware.display())));
    }
    let mut head = [0u8; 20];
    let n = std::fs::File::open(firmware)
        .and_then(|mut f| {
            let mut n = 0;
            while n < head.len() {
                match f.read(&mut head[n..])? {
                    0 => break,
                    k => n += k,
                }
            }
            Ok(n)
        })
        .map_err(|e| QemuError(format!("cannot read firmware {}: {e}", firmware.display())))?;
    let not = |what: String| {
        QemuError(format!(
            "--firmware {}: {what}; QEMU's mps2-an386 boots a 32-bit ARM ELF executable, such as \
             {DEFAULT_FIRMWARE} ({build})",
            firmware.display()
        ))
    };
    if n < head.len() || head[..4] != *b"\x7fELF" {
        return Err(not(
            "not an ELF file (it does not start with the ELF magic 7f 45 4c 46)".into()
        ));
    }
    let half = |i: usize| match head[5] {
        2 => u16::from_be_bytes([head[i], head[i + 1]]),
        _ => u16::from_le_bytes([head[i], head[i + 1]]),
    };
    let (e_type, machine) = (half(16), half(18));
    if head[4] != 1 || head[5] != 1 || machine != EM_ARM {
        return Err(not(format!(
            "an ELF for another machine ({}-bit, {} endian, e_machine {machine}; ARM is {EM_ARM})",
            if head[4] == 2 { 64 } else { 32 },
            if head[5] == 2 { "big" } else { "little" },
        )));
    }
    if e_type != 2 {
        return Err(not(format!("an ARM ELF but not an executable (e_type {e_type}, want 2)")));
    }
    Ok(())
}

/// The firmware in QEMU.
pub struct QemuController {
    child: Child,
    stream: UnixStream,
    acc: FrameAccumulator,
    out: Vec<u8>,
    socket: PathBuf,
    /// The configuration digest the firmware reported in its handshake.
    pub config_digest: u64,
    /// The first error met during the run, if any (the seam cannot return one).
    pub error: Option<QemuError>,
}

impl QemuController {
    /// Starts QEMU with `firmware` (an ELF for `thumbv7em-none-eabihf`), connects to its UART0 and
    /// performs the handshake. `icount_shift` runs QEMU with `-icount shift=N`.
    pub fn start(firmware: &Path, icount_shift: Option<u32>) -> Result<QemuController, QemuError> {
        check_firmware(firmware)?;
        let dir =
            tempfile::tempdir().map_err(|e| QemuError(format!("temporary directory: {e}")))?;
        let socket = dir.path().join("uart0.sock");
        let mut cmd = Command::new("qemu-system-arm");
        cmd.args(["-M", "mps2-an386", "-nographic", "-monitor", "none", "-no-reboot"])
            .arg("-chardev")
            .arg(format!("socket,id=uart0,path={},server=on,wait=on", socket.display()))
            .args(["-serial", "chardev:uart0", "-kernel"])
            .arg(firmware)
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::piped());
        if let Some(s) = icount_shift {
            cmd.args(["-icount", &format!("shift={s}")]);
        }
        let mut child = cmd.spawn().map_err(|e| {
            QemuError(format!(
                "cannot start qemu-system-arm ({e}); install it with `apt-get install qemu-system-arm`"
            ))
        })?;
        let t0 = Instant::now();
        let stream = loop {
            match UnixStream::connect(&socket) {
                Ok(s) => break s,
                Err(_) if t0.elapsed() < WATCHDOG => {
                    if let Ok(Some(status)) = child.try_wait() {
                        let mut err = String::new();
                        if let Some(mut e) = child.stderr.take() {
                            let _ = e.read_to_string(&mut err);
                        }
                        return Err(QemuError(format!(
                            "qemu-system-arm exited ({status}): {}",
                            err.trim()
                        )));
                    }
                    std::thread::sleep(Duration::from_millis(10));
                }
                Err(e) => {
                    let _ = child.kill();
                    return Err(QemuError(format!("cannot connect to {}: {e}", socket.display())));
                }
            }
        };
        // The socket file may go once connected; the directory is removed with `dir`.
        drop(dir);
        stream.set_read_timeout(Some(WATCHDOG)).map_err(|e| QemuError(format!("socket: {e}")))?;
        let mut q = QemuController {
            child,
            stream,
            acc: FrameAccumulator::new(),
            out: Vec::new(),
            socket,
            config_digest: 0,
            error: None,
        };
        q.handshake()?;
        Ok(q)
    }

    fn handshake(&mut self) -> Result<(), QemuError> {
        // A leading zero flushes anything the firmware's accumulator holds.
        self.out.push(0);
        self.queue(&ToController::Hello(Hello::new(Role::Plant)))?;
        self.flush()?;
        match self.read_until(|m| matches!(m, ToPlant::HelloReply(_)))? {
            ToPlant::HelloReply(r) => {
                r.hello
                    .check(Role::Controller)
                    .map_err(|e| QemuError(format!("handshake: {e}")))?;
                if r.result != HandshakeResult::Accepted {
                    return Err(QemuError(format!(
                        "the firmware refused the handshake: {:?}",
                        r.result
                    )));
                }
                self.config_digest = r.config_digest;
                Ok(())
            }
            other => Err(QemuError(format!("expected a HelloReply, got {other:?}"))),
        }
    }

    /// Starts `firmware` in QEMU (no `-icount` shift) and loads `cfg` into it: the controller of
    /// a run (and of its replay) in QEMU.
    pub fn start_loaded(firmware: &Path, cfg: &ControllerConfig) -> Result<Self, LoadError> {
        let mut q = Self::start(firmware, None)?;
        q.load_config(cfg)?;
        Ok(q)
    }

    /// Loads `cfg` into the firmware (in place of its built-in configuration) and waits for its
    /// answer; on success the firmware runs `cfg`, and [`QemuController::config_digest`] is its
    /// digest.
    pub fn load_config(&mut self, cfg: &ControllerConfig) -> Result<(), LoadError> {
        let digest = self.load_chunks(&config_chunks(cfg)?)?;
        if digest != cfg.digest() {
            return Err(QemuError(format!(
                "the firmware accepted the configuration but reports digest {digest:#018x}, not \
                 {:#018x}",
                cfg.digest()
            ))
            .into());
        }
        Ok(())
    }

    /// Sends the chunks of a configuration load and waits for the answer: the digest of the
    /// configuration the firmware now runs, or its refusal.
    pub fn load_chunks(&mut self, chunks: &[ConfigChunk]) -> Result<u64, LoadError> {
        for chunk in chunks {
            self.queue(&ToController::Config(chunk.clone()))?;
        }
        self.flush()?;
        let ToPlant::ConfigReply(r) = self.read_until(|m| matches!(m, ToPlant::ConfigReply(_)))?
        else {
            return Err(QemuError("expected a ConfigReply".into()).into());
        };
        self.config_digest = r.config_digest;
        match r.refused {
            Some(why) => Err(LoadError::Refused(ConfigRefused(Box::new(why)))),
            None => Ok(r.config_digest),
        }
    }

    fn queue(&mut self, msg: &ToController) -> Result<(), QemuError> {
        let mut buf = [0u8; MAX_FRAME_LEN];
        let frame = encode_frame(msg, &mut buf).map_err(|e| QemuError(format!("encode: {e}")))?;
        self.out.extend_from_slice(frame);
        Ok(())
    }

    fn flush(&mut self) -> Result<(), QemuError> {
        self.stream
            .write_all(&self.out)
            .map_err(|e| QemuError(format!("write to {}: {e}", self.socket.display())))?;
        self.out.clear();
        Ok(())
    }

    /// Reads frames until one satisfies `want`; frames that do not decode are errors.
    fn read_until(&mut self, want: impl Fn(&ToPlant) -> bool) -> Result<ToPlant, QemuError> {
        let t0 = Instant::now();
        let mut buf = [0u8; 512];
        loop {
            if t0.elapsed() > WATCHDOG {
                return Err(QemuError(format!("no answer from the firmware within {WATCHDOG:?}")));
            }
            let n = match self.stream.read(&mut buf) {
                Ok(0) => return Err(QemuError("the firmware's UART closed (QEMU exited)".into())),
                Ok(n) => n,
                Err(e) => return Err(QemuError(format!("read from the firmware: {e}"))),
            };
            let mut rest = &buf[..n];
            let mut found = None;
            while let Some(frame) = self.acc.feed(&mut rest) {
                let msg = frame
                    .and_then(decode_frame::<ToPlant>)
                    .map_err(|e| QemuError(format!("bad frame from the firmware: {e}")))?;
                if found.is_none() && want(&msg) {
                    found = Some(msg);
                }
            }
            if let Some(m) = found {
                return Ok(m);
            }
        }
    }
}

impl ControllerSide for QemuController {
    fn receive(&mut self, _now_us: u64, msg: &ToController) {
        // The handshake is done at start; a later Hello would only be answered again.
        if matches!(msg, ToController::Hello(_)) {
            return;
        }
        if let Err(e) = self.queue(msg) {
            self.error.get_or_insert(e);
        }
    }

    fn step(&mut self, now_us: u64, out: &mut Vec<ToPlant>) {
        if self.error.is_some() {
            return;
        }
        let trigger = ToController::Heartbeat(Heartbeat { role: Role::Plant, tick_us: now_us });
        let r = self
            .queue(&trigger)
            .and_then(|()| self.flush())
            .and_then(|()| self.read_until(|m| matches!(m, ToPlant::Command(_))));
        match r {
            Ok(cmd) => out.push(cmd),
            Err(e) => self.error = Some(e),
        }
    }
}

impl Drop for QemuController {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn refusal(bytes: &[u8]) -> String {
        let d = tempfile::tempdir().unwrap();
        let f = d.path().join("fw");
        std::fs::write(&f, bytes).unwrap();
        check_firmware(&f).unwrap_err().to_string()
    }

    /// Anything but a 32-bit little-endian ARM ELF executable is refused before QEMU starts,
    /// naming the file and what it is.
    #[test]
    fn only_an_arm_elf_executable_is_taken_as_firmware() {
        let e = refusal(b"hello\n");
        assert!(e.contains("/fw: not an ELF file"), "{e}");
        assert!(e.contains(DEFAULT_FIRMWARE), "{e}");
        let e = check_firmware(&std::env::current_exe().unwrap()).unwrap_err().to_string();
        // The host's own executable (64-bit, x86-64 or aarch64 on the machines this runs on).
        assert!(e.contains("an ELF for another machine (64-bit"), "{e}");
        assert!(e.contains("ARM is 40"), "{e}");
        let mut arm = [0u8; 52];
        arm[..6].copy_from_slice(b"\x7fELF\x01\x01");
        arm[18] = 40;
        arm[16] = 1;
        let e = refusal(&arm);
        assert!(e.contains("an ARM ELF but not an executable (e_type 1"), "{e}");
        arm[16] = 2;
        let d = tempfile::tempdir().unwrap();
        let f = d.path().join("fw");
        std::fs::write(&f, arm).unwrap();
        assert!(check_firmware(&f).is_ok());
        let e = check_firmware(&d.path().join("none")).unwrap_err().to_string();
        assert!(e.contains("no firmware at"), "{e}");
    }
}
