//! `hil plant` and `hil controller` started by the test as two processes of their own, as a user
//! starts them in two terminals: the lockstep run is bit for bit the one-process run, a plant
//! without a controller gives up naming it, and a controller killed mid-run is detected, its
//! stale resources removed and the partial results kept. Every child runs under a watchdog; no
//! test asserts a wall-clock time.

// Test helpers outside #[test] functions may unwrap and panic too.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::io::BufRead;
use std::path::Path;
use std::process::Output;
use std::sync::Mutex;
use std::time::Duration;

use hil_harness::link::ipc::{link_exists, unique_link_name};

#[allow(dead_code)]
mod common;
use common::{finish, spawn};

/// One test at a time: a plant's start-up removes every dead node it finds, which must not be
/// the one another test is about to detect.
static SERIAL: Mutex<()> = Mutex::new(());

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

fn ok(o: &Output, who: &str) {
    assert!(o.status.success(), "{who}: {}\n{}", text(&o.stdout), text(&o.stderr));
}

fn summary_without_timing(dir: &Path) -> serde_json::Value {
    let mut s: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("summary.json")).unwrap()).unwrap();
    let m = s.as_object_mut().unwrap();
    // What may differ: the wall time, and the transport the run went over.
    for k in ["wall_time_s", "realtime_factor", "transport"] {
        assert!(m.remove(k).is_some(), "summary.json lacks {k}");
    }
    s
}

/// Impaired links (drops and jitter both ways) so that both impairers' random streams matter.
const SCENARIO: [&str; 8] =
    ["--duration", "200", "--seed", "7", "--drop", "0.05", "--jitter-ms", "30"];

#[test]
fn plant_and_controller_processes_give_the_inproc_run_bit_for_bit() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let d = tempfile::tempdir().unwrap();
    let (one, two) = (d.path().join("inproc"), d.path().join("two"));
    let mut args = vec!["run", "--no-plots", "--out", one.to_str().unwrap()];
    args.extend(SCENARIO);
    ok(&finish(spawn(&args), "run"), "hil run");

    let link = unique_link_name("pp");
    // The plant first, the controller a moment later: either order works.
    let mut pa = vec!["plant", "--link", &link, "--no-plots", "--out", two.to_str().unwrap()];
    pa.extend(SCENARIO);
    let plant = spawn(&pa);
    std::thread::sleep(Duration::from_millis(200));
    let mut ca = vec!["controller", "--link", &link];
    ca.extend(SCENARIO);
    let controller = spawn(&ca);
    let (p, c) = (finish(plant, "plant"), finish(controller, "controller"));
    ok(&p, "hil plant");
    ok(&c, "hil controller");

    let ts = |p: &Path| std::fs::read(p.join("timeseries.csv")).unwrap();
    assert_eq!(ts(&one), ts(&two), "timeseries.csv differs");
    let (a, b) = (summary_without_timing(&one), summary_without_timing(&two));
    assert_eq!(a, b, "summary.json differs");
    assert!(
        a["frames_dropped"]["plant_to_controller"]["total"].as_u64().unwrap() > 0,
        "the sensor link dropped frames"
    );
    assert!(
        a["frames_dropped"]["controller_to_plant"]["total"].as_u64().unwrap() > 0,
        "the command link dropped frames"
    );
    // The controller process reports the same digest the plant's summary holds.
    let digest = a["digest"].as_str().unwrap();
    assert!(text(&c.stdout).contains(digest), "{}", text(&c.stdout));
    assert!(text(&p.stdout).contains(&format!("digest {digest}")), "{}", text(&p.stdout));
    assert!(!link_exists(&link).unwrap(), "the link outlived its two ends");
}

#[test]
fn a_plant_without_controller_times_out_naming_it() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let link = unique_link_name("lonely");
    let mut args = vec!["plant", "--link", &link, "--connect-timeout-s", "0.5"];
    args.extend(SCENARIO);
    let o = finish(spawn(&args), "plant");
    assert_eq!(o.status.code(), Some(1), "{}", text(&o.stderr));
    let want = format!("no `hil controller` on link `{link}` within 500ms");
    assert!(text(&o.stderr).contains(&want), "{}", text(&o.stderr));
    assert!(!link_exists(&link).unwrap(), "nothing left behind");
}

#[test]
fn a_controller_with_another_law_is_refused() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let link = unique_link_name("otherlaw");
    let mut pa = vec!["plant", "--link", &link, "--connect-timeout-s", "60"];
    pa.extend(SCENARIO);
    let mut ca = vec!["controller", "--link", &link, "--controller", "pid"];
    ca.extend(SCENARIO);
    let (plant, controller) = (spawn(&pa), spawn(&ca));
    let (p, c) = (finish(plant, "plant"), finish(controller, "controller"));
    assert_eq!(p.status.code(), Some(2), "{}", text(&p.stderr));
    assert!(
        text(&p.stderr).contains("another scenario (controller: plant obrc, controller pid)"),
        "{}",
        text(&p.stderr)
    );
    assert_eq!(c.status.code(), Some(2), "{}", text(&c.stderr));
    assert!(text(&c.stderr).contains("the plant refused this controller"), "{}", text(&c.stderr));
}

/// The controller is killed (SIGKILL: it cleans up nothing) while the lockstep run is under way.
/// The plant names the dead node, removes its resources, writes the partial time series and no
/// summary, and exits with 1.
#[test]
fn a_controller_killed_mid_run_is_detected_and_the_partial_run_kept() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let d = tempfile::tempdir().unwrap();
    let dir = d.path().join("crash");
    let link = unique_link_name("crash");
    // Long enough in simulated time that the run is still going when the controller dies.
    let long = ["--duration", "100000", "--seed", "7"];
    let mut pa = vec!["plant", "--link", &link, "--no-plots", "--out", dir.to_str().unwrap()];
    pa.extend(long);
    let mut ca = vec!["controller", "--link", &link];
    ca.extend(long);
    let mut plant = spawn(&pa);
    let mut controller = spawn(&ca);
    let mut lines = std::io::BufReader::new(controller.stderr.take().unwrap()).lines();
    let started = lines.any(|l| l.unwrap().contains("started with `hil plant`"));
    assert!(started, "the controller never started");
    std::thread::sleep(Duration::from_millis(500));
    assert!(plant.try_wait().unwrap().is_none(), "the plant stopped on its own");
    controller.kill().unwrap();
    controller.wait().unwrap();

    let o = finish(plant, "plant");
    let e = text(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(e.contains("lost the controller: its process died"), "{e}");
    assert!(e.contains("iceoryx2 reports node hil-controller dead"), "{e}");
    assert!(e.contains("no summary.json was written"), "{e}");
    let csv = std::fs::read_to_string(dir.join("timeseries.csv")).unwrap();
    let rows = csv.lines().count() - 1;
    assert!(rows > 0 && rows < 100_000, "a partial time series: {rows} rows");
    assert!(!dir.join("summary.json").exists(), "a partial run has no summary");
    assert!(!link_exists(&link).unwrap(), "the dead controller's resources were removed");
}
