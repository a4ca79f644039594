//! SIGINT and SIGTERM to a running `hil`: the run ends at its next tick, its partial results are
//! written (`timeseries.csv` of the time it ran, `summary.json` with `"completed": false` and
//! the stop time), its iceoryx2 link is removed, and it exits with 130 (SIGINT) or 143
//! (SIGTERM). Each child is signalled once its frame log (`--record`) or its "started" line shows
//! the loop under way; no test asserts a wall-clock time.

// Test helpers outside #[test] functions may unwrap and panic too.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::io::BufRead;
use std::path::Path;
use std::process::{Child, Command, Output};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use hil_harness::link::ipc::{link_exists, unique_link_name};

#[allow(dead_code)]
mod common;
use common::{WATCHDOG, finish, spawn, summary};

/// One two-process test at a time: a side's start-up removes every dead node it finds.
static SERIAL: Mutex<()> = Mutex::new(());

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

/// Sends `signal` (`INT`, `TERM`) to `child`.
fn signal(child: &Child, signal: &str) {
    let pid = child.id().to_string();
    let s = Command::new("kill").args([&format!("-{signal}"), &pid]).status().unwrap();
    assert!(s.success(), "kill -{signal} {pid}");
}

/// Waits until `file` holds more than `bytes` (the loop is writing its log), under the
/// watchdog; fails if `child` ends first.
fn wait_for_growth(child: &mut Child, file: &Path, bytes: u64) {
    let t0 = Instant::now();
    while std::fs::metadata(file).map_or(0, |m| m.len()) <= bytes {
        if let Some(s) = child.try_wait().unwrap() {
            panic!("the run ended ({s}) before its log grew");
        }
        assert!(t0.elapsed() < WATCHDOG, "watchdog: {} never grew", file.display());
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// What every stopped run leaves in `dir`: a summary marked incomplete with its stop time, and
/// the time series up to it (one row per second of `--output-every 1`). Returns the stop time.
fn check_partial(dir: &Path) -> f64 {
    let s = summary(dir);
    assert_eq!(s["completed"], false, "{s}");
    let t = s["stopped_at_s"].as_f64().unwrap();
    assert!(t > 0.0 && t < s["duration_s"].as_f64().unwrap(), "stopped at {t}");
    assert_eq!(s["verdict"]["pass"], false);
    assert!(s["verdict"]["reason"].as_str().unwrap().contains("stopped at t ="), "{s}");
    let csv = std::fs::read_to_string(dir.join("timeseries.csv")).unwrap();
    let rows = csv.lines().count() - 1;
    let last: f64 = csv.lines().last().unwrap().split(',').next().unwrap().parse().unwrap();
    assert!(rows > 0, "no rows in the partial time series");
    assert!(last <= t && t - last <= 1.0, "last row at {last} s, stopped at {t} s");
    t
}

fn assert_stopped(o: &Output, code: i32, name: &str) {
    let e = text(&o.stderr);
    assert_eq!(o.status.code(), Some(code), "{}\n{e}", text(&o.stdout));
    assert!(e.contains(&format!("stopped by {name}")), "{e}");
}

#[test]
fn sigint_ends_a_run_with_its_partial_results() {
    let d = tempfile::tempdir().unwrap();
    let (dir, log) = (d.path().join("run"), d.path().join("run.log"));
    let mut child = spawn(&[
        "run",
        "--duration",
        "200000",
        "--no-plots",
        "--out",
        dir.to_str().unwrap(),
        "--record",
        log.to_str().unwrap(),
    ]);
    wait_for_growth(&mut child, &log, 256 * 1024);
    signal(&child, "INT");
    let o = finish(child, "run");
    assert_stopped(&o, 130, "SIGINT");
    let t = check_partial(&dir);
    // The loop stops between plant steps (0.05 s), so a stop can fall inside a controller
    // period: the steps are the controller ticks 0, 0.1, ... strictly before the stop time.
    let steps = summary(&dir)["steps"].as_u64().unwrap();
    assert_eq!(steps, (t * 10.0 - 1e-6).ceil() as u64, "stopped at {t} s after {steps} steps");
}

#[test]
fn sigterm_ends_a_two_process_run_and_frees_its_link() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let d = tempfile::tempdir().unwrap();
    let (dir, log) = (d.path().join("run"), d.path().join("run.log"));
    let link = unique_link_name("stop");
    let mut child = spawn(&[
        "run",
        "--transport",
        "iceoryx2",
        "--link",
        &link,
        "--duration",
        "100000",
        "--no-plots",
        "--out",
        dir.to_str().unwrap(),
        "--record",
        log.to_str().unwrap(),
    ]);
    wait_for_growth(&mut child, &log, 64 * 1024);
    signal(&child, "TERM");
    let o = finish(child, "run --transport iceoryx2");
    assert_stopped(&o, 143, "SIGTERM");
    check_partial(&dir);
    assert!(!link_exists(&link).unwrap(), "the link's shared memory is left behind");
}

/// Only the plant is signalled: it tells the controller, which ends too (exit code 0, it was
/// not asked to stop) and both leave the link.
#[test]
fn a_stopped_plant_stops_its_controller() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let d = tempfile::tempdir().unwrap();
    let dir = d.path().join("plant");
    let link = unique_link_name("stop-pair");
    let long = ["--duration", "100000"];
    let mut pa = vec!["plant", "--link", &link, "--no-plots", "--out", dir.to_str().unwrap()];
    pa.extend(long);
    let mut ca = vec!["controller", "--link", &link];
    ca.extend(long);
    let mut plant = spawn(&pa);
    let controller = spawn(&ca);
    let mut lines = std::io::BufReader::new(plant.stderr.take().unwrap()).lines();
    let started = lines.any(|l| l.unwrap().contains("started with `hil controller`"));
    assert!(started, "the plant never started");
    std::thread::sleep(Duration::from_millis(500));
    signal(&plant, "INT");
    let (p, c) = (finish(plant, "plant"), finish(controller, "controller"));
    assert_eq!(p.status.code(), Some(130), "{}", text(&p.stdout));
    assert!(c.status.success(), "{}\n{}", text(&c.stdout), text(&c.stderr));
    let t = check_partial(&dir);
    let out = text(&c.stdout);
    // The controller ticks strictly before the stop time (as in the one-process test above: a
    // stop can fall inside a controller period).
    let steps = (t * 10.0 - 1e-6).ceil() as u64;
    assert!(out.contains(&format!("stopped by the plant side after {steps} of")), "{out}\n{t}");
    assert!(!link_exists(&link).unwrap(), "the link's shared memory is left behind");
}
