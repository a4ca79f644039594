//! Two processes over iceoryx2: the `hil` binary as an echo peer in a child process exchanges
//! frames with this test, is killed (SIGKILL, so it cleans up nothing), and the test detects the
//! loss by heartbeat timeout and by iceoryx2's node monitoring, then removes the dead node's
//! resources and checks that nothing stale remains. And a `hil controller` killed during a
//! real-time run with a short peer timeout is reported by its `hil plant`, which keeps the
//! partial run. Every wait has a watchdog.

// Test helpers outside #[test] functions may unwrap and panic too.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::io::BufRead;
use std::path::Path;
use std::sync::Mutex;
use std::time::{Duration, Instant};

use hil_harness::link::Transport;
use hil_harness::link::ipc::{End, IpcEnd, dead_nodes_system_wide, link_exists, unique_link_name};
use hil_harness::studies::bench::spawn_peer;
use protocol::{Heartbeat, MAX_FRAME_LEN, Role, ToController, ToPlant};

#[allow(dead_code)]
mod common;

const WATCHDOG: Duration = Duration::from_secs(20);

/// One test at a time: a plant's start-up removes every dead node it finds, which must not be
/// the one the other test is about to detect.
static SERIAL: Mutex<()> = Mutex::new(());
/// The peer sends a heartbeat every 5 ms; 30 heartbeat periods of silence mean it is gone.
const HEARTBEAT_US: &str = "5000";
const HEARTBEAT_TIMEOUT: Duration = Duration::from_millis(150);

fn wait_for(what: &str, mut cond: impl FnMut() -> bool) {
    let start = Instant::now();
    while !cond() {
        assert!(start.elapsed() < WATCHDOG, "watchdog: {what} not within {WATCHDOG:?}");
        std::thread::sleep(Duration::from_micros(200));
    }
}

#[test]
fn a_killed_peer_is_detected_and_leaves_nothing_behind() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let link = unique_link_name("crash");
    let mut end = IpcEnd::open(&link, End::Plant, "crash-test", WATCHDOG).unwrap();
    let exe = Path::new(env!("CARGO_BIN_EXE_hil"));
    let args = ["peer", "--transport", "iceoryx2", "--link", &link, "--heartbeat-us", HEARTBEAT_US];
    let (mut child, line) = spawn_peer(exe, &args, WATCHDOG).unwrap();
    assert_eq!(line, "ready");
    wait_for("peer subscriber", || end.peer_connected());

    let mut buf = [0u8; MAX_FRAME_LEN];
    let mut enc = [0u8; MAX_FRAME_LEN];
    let mut heartbeats = 0;
    for k in 0..100u64 {
        let msg = ToController::Heartbeat(Heartbeat { role: Role::Plant, tick_us: k });
        let frame = msg.encode_frame(&mut enc).unwrap().to_vec();
        end.send(&frame).unwrap();
        let mut echoed = false;
        wait_for("echo", || {
            while let Some(n) = end.try_recv(&mut buf).unwrap() {
                if buf[..n] == frame[..] {
                    echoed = true;
                } else {
                    let m = ToPlant::decode_frame(&mut buf[..n]).unwrap();
                    assert!(matches!(m, ToPlant::Heartbeat(_)), "{m:?}");
                    heartbeats += 1;
                }
            }
            echoed
        });
    }
    wait_for("a heartbeat", || {
        while end.try_recv(&mut buf).unwrap().is_some() {
            heartbeats += 1;
        }
        heartbeats > 0
    });
    assert_eq!(end.stats().lost, 0);
    assert!(end.dead_peers().is_empty(), "{:?}", end.dead_peers());
    assert_eq!(end.peer_publishers(), 1);

    child.0.kill().unwrap();
    child.0.wait().unwrap();

    // Heartbeat timeout: the link goes silent.
    wait_for("heartbeat timeout", || {
        while end.try_recv(&mut buf).unwrap().is_some() {}
        end.silent_for() > HEARTBEAT_TIMEOUT
    });
    // iceoryx2's node monitoring names the dead peer; its publisher is still registered.
    let mut dead = Vec::new();
    wait_for("dead node reported", || {
        dead = end.dead_peers();
        !dead.is_empty()
    });
    assert_eq!(dead, vec!["hil-peer".to_string()]);
    assert_eq!(end.peer_publishers(), 1, "the dead peer's port is stale until cleaned up");

    let (cleaned, failed) = end.cleanup_dead_nodes();
    assert!(cleaned >= 1, "cleaned {cleaned}, failed {failed}");
    assert!(end.dead_peers().is_empty());
    let everywhere = dead_nodes_system_wide().unwrap();
    assert!(!everywhere.iter().any(|n| n == "hil-peer"), "stale node left: {everywhere:?}");
    assert_eq!(end.peer_publishers(), 0, "the dead peer's publisher was removed");
    assert!(!end.peer_connected(), "the dead peer's subscriber was removed");

    drop(end);
    assert!(!link_exists(&link).unwrap(), "services of the link must not outlive both ends");
}

/// `hil controller` killed (SIGKILL) during a real-time run at ×4 with `--peer-timeout-ms 200`
/// (two controller periods at ×1): the plant names the dead node, keeps the time series so far,
/// writes no summary and exits with 1. Nothing is asserted of how soon.
#[test]
fn a_killed_realtime_controller_is_reported_and_the_partial_run_kept() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let d = tempfile::tempdir().unwrap();
    let dir = d.path().join("rt");
    let link = unique_link_name("rtcrash");
    let run = ["--clock", "realtime", "--speedup", "4", "--duration", "3600"];
    let mut pa = vec!["plant", "--link", &link, "--no-plots", "--out", dir.to_str().unwrap()];
    pa.extend(run);
    pa.extend(["--peer-timeout-ms", "200"]);
    let mut ca = vec!["controller", "--link", &link];
    ca.extend(run);
    let mut plant = common::spawn(&pa);
    let mut controller = common::spawn(&ca);
    let mut lines = std::io::BufReader::new(controller.stderr.take().unwrap()).lines();
    let started = lines.any(|l| l.unwrap().contains("started with `hil plant`"));
    assert!(started, "the controller never started");
    // A few seconds of simulated time, so that the plant has rows to keep.
    std::thread::sleep(Duration::from_millis(1500));
    assert!(plant.try_wait().unwrap().is_none(), "the plant stopped on its own");
    controller.kill().unwrap();
    controller.wait().unwrap();

    let o = common::finish(plant, "plant");
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(e.contains("lost the peer: iceoryx2 reports node hil-controller dead"), "{e}");
    // Found by looking at the peer's node while waiting, not by the silence timeout.
    assert!(e.contains("peer gone: iceoryx2 reports the peer's node dead"), "{e}");
    assert!(e.contains("no summary.json was written"), "{e}");
    let csv = std::fs::read_to_string(dir.join("timeseries.csv")).unwrap();
    let rows = csv.lines().count() - 1;
    assert!(rows > 0 && rows < 3600, "a partial time series: {rows} rows");
    assert!(!dir.join("summary.json").exists(), "a partial run has no summary");
    assert!(!link_exists(&link).unwrap(), "the dead controller's resources were removed");
}
