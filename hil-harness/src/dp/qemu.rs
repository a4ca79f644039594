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
    Hello, MAX_CONFIG_LEN, MAX_FRAME_LEN, Role, StepTime, ToController, ToPlant, decode_frame,
    encode_frame,
};

use crate::engine::sides::ControllerSide;

/// Where `cargo build --release` in `firmware/` puts the firmware.
pub const DEFAULT_FIRMWARE: &str = "firmware/target/thumbv7em-none-eabihf/release/firmware";

/// QEMU's `-icount shift` of timed runs: every instruction is 2^4 ns of virtual time, so one
/// SysTick tick of the 25 MHz system clock (40 ns) is 2.5 instructions, counted exactly.
pub const ICOUNT_SHIFT: u32 = 4;

/// The clock of the DP computer the firmware stands for, a Cortex-M4F at 168 MHz (an STM32F4),
/// taken at one instruction a cycle, as docs/PERFORMANCE.md's firmware budget is.
pub const CHIP_HZ: f64 = 168e6;

/// The instructions in `ticks` of the firmware's SysTick under `-icount shift=`[`ICOUNT_SHIFT`].
pub fn instructions_of_ticks(ticks: u32) -> f64 {
    f64::from(ticks) * 40.0 / f64::from(1u32 << ICOUNT_SHIFT)
}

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
    /// Whether QEMU counts instructions (`-icount shift=`[`ICOUNT_SHIFT`]), so that the
    /// firmware's [`StepTime`]s are instruction counts.
    counted: bool,
    /// Whether each command is held until the chip would have finished its step (real time).
    paced: bool,
    /// The firmware's own time of each step, in order (SysTick ticks).
    pub step_ticks: Vec<u32>,
    /// Steps QEMU answered later than the chip would have (the host emulated them slower than
    /// [`CHIP_HZ`], or the emulated UART took longer), when paced.
    pub emulation_late: u64,
    /// Bytes written to the firmware's UART and read from it over the steps.
    pub uart_bytes: (u64, u64),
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
            counted: icount_shift == Some(ICOUNT_SHIFT),
            paced: false,
            step_ticks: Vec::new(),
            emulation_late: 0,
            uart_bytes: (0, 0),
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
    /// a lockstep run (and of its replay) in QEMU.
    pub fn start_loaded(firmware: &Path, cfg: &ControllerConfig) -> Result<Self, LoadError> {
        let mut q = Self::start(firmware, None)?;
        q.load_config(cfg)?;
        Ok(q)
    }

    /// Starts `firmware` in QEMU counting instructions and loads `cfg` into it: the controller
    /// of a real-time run, whose every command is held until the instant the chip ([`CHIP_HZ`])
    /// would have queued it, so the firmware's compute time shows in the run's latency even
    /// when the host emulates faster than the chip.
    ///
    /// Why not QEMU's own pacing (`-icount shift=N,align=on`): it lets the guest run up to 3 ms
    /// ahead of the host clock before it sleeps (`VM_CLOCK_ADVANCE` in QEMU's `cpu-exec.c`), so
    /// a step of tens to hundreds of µs would still come back at the host's emulation speed.
    /// The firmware's SysTick under `-icount` counts exactly the instructions of the step.
    pub fn start_paced(firmware: &Path, cfg: &ControllerConfig) -> Result<Self, LoadError> {
        let mut q = Self::start(firmware, Some(ICOUNT_SHIFT))?;
        q.paced = true;
        q.load_config(cfg)?;
        Ok(q)
    }

    /// The firmware's step times (instructions, in order), when QEMU counted them.
    pub fn step_instructions(&self) -> Option<Vec<f64>> {
        self.counted.then(|| self.step_ticks.iter().map(|&t| instructions_of_ticks(t)).collect())
    }

    /// Reads the answer to the step trigger of `tick_us`: its command, and the firmware's
    /// [`StepTime`] that follows it.
    fn read_step(&mut self, tick_us: u64) -> Result<(ToPlant, StepTime), QemuError> {
        let mut cmd = None;
        self.read_frames("a command and its step time", |msg| match msg {
            ToPlant::Command(_) => {
                cmd = Some(msg);
                Ok(None)
            }
            ToPlant::StepTime(st) => {
                let Some(c) = cmd.take() else {
                    return Err(QemuError(format!(
                        "the firmware sent a step time (tick {} µs) without a command",
                        st.tick_us
                    )));
                };
                if st.tick_us != tick_us {
                    return Err(QemuError(format!(
                        "the firmware timed the step of tick {} µs, not {tick_us} µs",
                        st.tick_us
                    )));
                }
                // The step time is the last frame a trigger is answered with.
                Ok(Some((c, st)))
            }
            _ => Ok(None),
        })
    }

    /// Reads frames, handing each to `take`, until `take` has returned a value (the rest of that
    /// read's frames still go to `take`, and are dropped), under the [`WATCHDOG`]; frames that
    /// do not decode are errors. `waiting_for` names what is awaited in the error.
    fn read_frames<R>(
        &mut self,
        waiting_for: &str,
        mut take: impl FnMut(ToPlant) -> Result<Option<R>, QemuError>,
    ) -> Result<R, QemuError> {
        let t0 = Instant::now();
        let mut buf = [0u8; 512];
        loop {
            if t0.elapsed() > WATCHDOG {
                return Err(QemuError(format!(
                    "no {waiting_for} from the firmware within {WATCHDOG:?}"
                )));
            }
            let n = self.read_some(&mut buf)?;
            self.uart_bytes.1 += n as u64;
            let mut rest = &buf[..n];
            let mut found = None;
            while let Some(frame) = self.acc.feed(&mut rest) {
                let msg = frame
                    .and_then(decode_frame::<ToPlant>)
                    .map_err(|e| QemuError(format!("bad frame from the firmware: {e}")))?;
                let got = take(msg)?;
                if found.is_none() {
                    found = got;
                }
            }
            if let Some(r) = found {
                return Ok(r);
            }
        }
    }

    fn read_some(&mut self, buf: &mut [u8]) -> Result<usize, QemuError> {
        match self.stream.read(buf) {
            Ok(0) => Err(QemuError("the firmware's UART closed (QEMU exited)".into())),
            Ok(n) => Ok(n),
            Err(e) => Err(QemuError(format!("read from the firmware: {e}"))),
        }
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
        // The steps' bytes are counted from here, not the handshake's and the load's.
        self.uart_bytes = (0, 0);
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

    /// Reads frames until one satisfies `want` ([`QemuController::read_frames`]).
    fn read_until(&mut self, want: impl Fn(&ToPlant) -> bool) -> Result<ToPlant, QemuError> {
        self.read_frames("answer", |m| Ok(want(&m).then_some(m)))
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
        let r = self.queue(&trigger).and_then(|()| {
            self.uart_bytes.0 += self.out.len() as u64;
            self.flush()?;
            let sent = Instant::now();
            let (cmd, st) = self.read_step(now_us)?;
            Ok((sent, cmd, st))
        });
        match r {
            Ok((sent, cmd, st)) => {
                self.step_ticks.push(st.clock_ticks);
                if self.paced {
                    let chip = instructions_of_ticks(st.clock_ticks) / CHIP_HZ;
                    if !hold_until(sent + Duration::from_secs_f64(chip)) {
                        self.emulation_late += 1;
                    }
                }
                out.push(cmd);
            }
            Err(e) => self.error = Some(e),
        }
    }
}

/// Waits until `until` (sleeping, then spinning the last stretch that a sleep would overshoot);
/// `false` if it had already passed.
fn hold_until(until: Instant) -> bool {
    const SPIN: Duration = Duration::from_micros(100);
    let now = Instant::now();
    if now >= until {
        return false;
    }
    if until - now > SPIN {
        std::thread::sleep(until - now - SPIN);
    }
    while Instant::now() < until {
        std::hint::spin_loop();
    }
    true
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
    fn a_hold_waits_out_its_instant_and_says_when_it_came_too_late() {
        let until = Instant::now() + Duration::from_micros(800);
        assert!(hold_until(until));
        assert!(Instant::now() >= until);
        assert!(!hold_until(until));
        // 4000 SysTick ticks at shift 4: 10,000 instructions.
        assert_eq!(instructions_of_ticks(4000), 10_000.0);
    }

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
