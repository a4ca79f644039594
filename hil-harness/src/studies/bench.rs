//! `hil bench --roundtrip`: the round-trip time of one frame over iceoryx2 against UDP on the
//! loopback interface, measured in the same command, and the echo peers it talks to.
//!
//! Each measurement spawns this binary again as `hil peer` in a child process, so the frame
//! crosses a process boundary both ways, as between `hil plant` and `hil controller`. Both
//! sides busy-wait (no sleeping, no blocking system call on the iceoryx2 path), which is what
//! a real-time loop would do and what the numbers are for. Each run makes a bounded number of
//! round trips after a warm-up. A frame of one byte `0x00` (an empty frame, which no protocol
//! message encodes to) tells a peer to exit cleanly.

use std::io::{BufRead, BufReader};
use std::net::UdpSocket;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use protocol::{Heartbeat, MAX_FRAME_LEN, Role, ToPlant};

use crate::engine::clock::{Percentiles, TimingStats};
use crate::link::Transport;
use crate::link::ipc::{End, IpcEnd, unique_link_name};

/// The frame that tells a peer to exit.
pub const QUIT_FRAME: [u8; 1] = [0];

/// How a peer behaves.
#[derive(Debug, Clone, Copy)]
pub struct PeerOptions {
    /// Period of the heartbeat frames the iceoryx2 peer sends on its own (µs; 0 = none).
    pub heartbeat_us: u64,
    /// The peer exits after this long without receiving anything (a watchdog against orphans).
    pub idle_timeout: Duration,
}

/// Why a benchmark or peer failed.
pub type BenchError = String;

fn heartbeat_frame(tick_us: u64, buf: &mut [u8; MAX_FRAME_LEN]) -> Result<Vec<u8>, BenchError> {
    ToPlant::Heartbeat(Heartbeat { role: Role::Controller, tick_us })
        .encode_frame(buf)
        .map(<[u8]>::to_vec)
        .map_err(|e| e.to_string())
}

/// Runs an iceoryx2 echo peer on the controller end of `link`: every frame received is sent
/// back at once. Prints `ready` on stdout once its ports exist. Returns when it receives
/// [`QUIT_FRAME`], after `idle_timeout` of silence, or on Ctrl-C / SIGTERM.
pub fn run_ipc_peer(link: &str, opts: PeerOptions) -> Result<(), BenchError> {
    let mut end = IpcEnd::open(link, End::Controller, "hil-peer", Duration::from_secs(10))
        .map_err(|e| e.to_string())?;
    println!("ready");
    let start = Instant::now();
    let mut next_hb_us = 0u64;
    let mut buf = [0u8; MAX_FRAME_LEN];
    let mut hb = [0u8; MAX_FRAME_LEN];
    let mut polls = 0u32;
    loop {
        while let Some(n) = end.try_recv(&mut buf).map_err(|e| e.to_string())? {
            if buf[..n] == QUIT_FRAME {
                return Ok(());
            }
            end.send(&buf[..n]).map_err(|e| e.to_string())?;
        }
        if opts.heartbeat_us > 0 {
            let now_us = start.elapsed().as_micros() as u64;
            if now_us >= next_hb_us {
                let f = heartbeat_frame(now_us, &mut hb)?;
                end.send(&f).map_err(|e| e.to_string())?;
                next_hb_us = now_us + opts.heartbeat_us;
            }
        }
        if end.silent_for() > opts.idle_timeout {
            return Err(format!("no frame for {:?}: peer exits", opts.idle_timeout));
        }
        polls = polls.wrapping_add(1);
        if polls.is_multiple_of(65_536) && end.node().wait(Duration::ZERO).is_err() {
            return Ok(()); // termination requested
        }
        std::hint::spin_loop();
    }
}

/// Runs a UDP echo peer on 127.0.0.1 (a free port), printing `udp-port N` on stdout. Returns on
/// [`QUIT_FRAME`] or after `idle_timeout` of silence.
pub fn run_udp_peer(opts: PeerOptions) -> Result<(), BenchError> {
    let sock = UdpSocket::bind("127.0.0.1:0").map_err(|e| format!("udp bind: {e}"))?;
    sock.set_nonblocking(true).map_err(|e| format!("udp: {e}"))?;
    let port = sock.local_addr().map_err(|e| format!("udp: {e}"))?.port();
    println!("udp-port {port}");
    let mut buf = [0u8; 2048];
    let mut last = Instant::now();
    loop {
        match sock.recv_from(&mut buf) {
            Ok((n, from)) => {
                if buf[..n] == QUIT_FRAME {
                    return Ok(());
                }
                sock.send_to(&buf[..n], from).map_err(|e| format!("udp send: {e}"))?;
                last = Instant::now();
            }
            Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => std::hint::spin_loop(),
            Err(e) => return Err(format!("udp receive: {e}")),
        }
        if last.elapsed() > opts.idle_timeout {
            return Err(format!("no datagram for {:?}: peer exits", opts.idle_timeout));
        }
    }
}

/// A child process that is killed if still running when dropped.
pub struct ChildGuard(pub Child);

impl Drop for ChildGuard {
    fn drop(&mut self) {
        if let Ok(None) = self.0.try_wait() {
            let _ = self.0.kill();
        }
        let _ = self.0.wait();
    }
}

/// A child process with its stdin and its stdout lines.
pub struct Spawned {
    /// The process (killed on drop if still running).
    pub child: ChildGuard,
    /// Its stdin.
    pub stdin: Option<std::process::ChildStdin>,
    /// Its stdout, line by line, as a reader thread receives them.
    pub lines: mpsc::Receiver<String>,
}

impl Spawned {
    /// The next stdout line, waiting at most `timeout`.
    pub fn next_line(&self, timeout: Duration) -> Result<String, BenchError> {
        self.lines
            .recv_timeout(timeout)
            .map(|l| l.trim_end().to_string())
            .map_err(|_| format!("child printed no line within {timeout:?}"))
    }
}

/// Spawns `exe` with `args`, stdin piped, stdout read line by line on a thread.
pub fn spawn_child(exe: &Path, args: &[&str]) -> Result<Spawned, BenchError> {
    let mut child = Command::new(exe)
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .map_err(|e| format!("spawning {}: {e}", exe.display()))?;
    let stdout = child.stdout.take().ok_or("child has no stdout")?;
    let stdin = child.stdin.take();
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        for line in BufReader::new(stdout).lines() {
            let Ok(line) = line else { break };
            if tx.send(line).is_err() {
                break;
            }
        }
    });
    Ok(Spawned { child: ChildGuard(child), stdin, lines: rx })
}

/// Spawns `exe` with `args` and waits (at most `timeout`) for its first stdout line.
pub fn spawn_peer(
    exe: &Path,
    args: &[&str],
    timeout: Duration,
) -> Result<(ChildGuard, String), BenchError> {
    let s = spawn_child(exe, args)?;
    let line =
        s.next_line(timeout).map_err(|_| format!("peer printed nothing within {timeout:?}"))?;
    Ok((s.child, line))
}

/// A representative frame of `len` bytes (non-zero bytes, then the delimiter).
fn test_frame(len: usize) -> Vec<u8> {
    let mut f: Vec<u8> = (0..len).map(|i| (i % 255) as u8 + 1).collect();
    if let Some(last) = f.last_mut() {
        *last = 0;
    }
    f
}

/// Settings of a round-trip measurement.
#[derive(Debug, Clone, Copy)]
pub struct RoundTripOptions {
    /// Round trips measured.
    pub iterations: usize,
    /// Round trips made first and not measured.
    pub warmup: usize,
    /// Frame length (bytes).
    pub frame_len: usize,
    /// Watchdog for any single wait.
    pub timeout: Duration,
}

/// Measures the iceoryx2 round trip against an echo peer in a child process running `exe`.
pub fn ipc_roundtrip(exe: &Path, o: &RoundTripOptions) -> Result<Percentiles, BenchError> {
    let link = unique_link_name("bench");
    let mut end =
        IpcEnd::open(&link, End::Plant, "hil-bench", o.timeout).map_err(|e| e.to_string())?;
    let (_child, line) =
        spawn_peer(exe, &["peer", "--transport", "iceoryx2", "--link", &link], o.timeout)?;
    if line != "ready" {
        return Err(format!("iceoryx2 peer said {line:?}"));
    }
    let t0 = Instant::now();
    while !end.peer_connected() {
        if t0.elapsed() > o.timeout {
            return Err("iceoryx2 peer never connected".into());
        }
        std::thread::sleep(Duration::from_millis(1));
    }
    let frame = test_frame(o.frame_len);
    let mut buf = [0u8; MAX_FRAME_LEN];
    let mut stats = TimingStats::new();
    for k in 0..o.warmup + o.iterations {
        let t = Instant::now();
        end.send(&frame).map_err(|e| e.to_string())?;
        loop {
            if let Some(n) = end.try_recv(&mut buf).map_err(|e| e.to_string())? {
                if buf[..n] != frame[..] {
                    return Err("iceoryx2 peer echoed something else".into());
                }
                break;
            }
            if t.elapsed() > o.timeout {
                return Err(format!("iceoryx2 echo {k} not back within {:?}", o.timeout));
            }
            std::hint::spin_loop();
        }
        if k >= o.warmup {
            stats.push(t.elapsed());
        }
    }
    end.send(&QUIT_FRAME).map_err(|e| e.to_string())?;
    stats.percentiles().ok_or_else(|| "no iterations".into())
}

/// Measures the UDP loopback round trip against an echo peer in a child process running `exe`.
pub fn udp_roundtrip(exe: &Path, o: &RoundTripOptions) -> Result<Percentiles, BenchError> {
    let (_child, line) = spawn_peer(exe, &["peer", "--transport", "udp"], o.timeout)?;
    let port: u16 = line
        .strip_prefix("udp-port ")
        .and_then(|p| p.parse().ok())
        .ok_or_else(|| format!("udp peer said {line:?}"))?;
    let sock = UdpSocket::bind("127.0.0.1:0").map_err(|e| format!("udp bind: {e}"))?;
    sock.connect(("127.0.0.1", port)).map_err(|e| format!("udp connect: {e}"))?;
    sock.set_nonblocking(true).map_err(|e| format!("udp: {e}"))?;
    let frame = test_frame(o.frame_len);
    let mut buf = [0u8; 2048];
    let mut stats = TimingStats::new();
    for k in 0..o.warmup + o.iterations {
        let t = Instant::now();
        sock.send(&frame).map_err(|e| format!("udp send: {e}"))?;
        loop {
            match sock.recv(&mut buf) {
                Ok(n) if buf[..n] == frame[..] => break,
                Ok(_) => return Err("udp peer echoed something else".into()),
                Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => std::hint::spin_loop(),
                Err(e) => return Err(format!("udp receive: {e}")),
            }
            if t.elapsed() > o.timeout {
                return Err(format!("udp echo {k} not back within {:?}", o.timeout));
            }
        }
        if k >= o.warmup {
            stats.push(t.elapsed());
        }
    }
    sock.send(&QUIT_FRAME).map_err(|e| format!("udp send: {e}"))?;
    stats.percentiles().ok_or_else(|| "no iterations".into())
}
