//! End-to-end tests of the `hil` binary: exit codes, error messages, record and replay.
//! Every child process runs under a watchdog.

// Test helpers outside #[test] functions may unwrap and panic too.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

#[allow(dead_code)]
mod common;

use std::path::PathBuf;
use std::process::{Command, Output, Stdio};

/// The tests that run `hil plant` / `hil controller` sessions, one at a time: a side's start-up
/// removes every dead node it finds, which must not be the one another test is about to detect.
static SESSIONS: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn serial() -> std::sync::MutexGuard<'static, ()> {
    SESSIONS.lock().unwrap_or_else(|e| e.into_inner())
}

/// `hil ARGS` in the crate's folder (the relative paths below are from there).
fn hil(args: &[&str]) -> Output {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_hil"));
    cmd.args(args);
    common::watched(cmd, &args.join(" "))
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn tmp(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR"));
    dir.join(format!("{}-{name}", std::process::id()))
}

#[test]
fn bad_flags_exit_with_2() {
    for args in [
        &["run", "--no-such-flag"][..],
        &["run", "--clock", "sundial"],
        &["run", "--seed", "minus-one"],
        &["bench", "--roundtrip", "--iterations", "0"],
        &["frobnicate"],
        &[],
    ] {
        let o = hil(args);
        assert_eq!(o.status.code(), Some(2), "hil {args:?}: {}", stderr(&o));
        assert!(!stderr(&o).is_empty());
    }
}

#[test]
fn bad_toml_exits_with_2_naming_file_and_line() {
    let p = tmp("bad.toml");
    std::fs::write(&p, "seed = 1\n[timing]\nplant_step_us = \"fast\"\n").unwrap();
    let o = hil(&["run", "--toy", "--config", p.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(e.contains(&format!("{}: line 3, column 17", p.display())), "{e}");

    std::fs::write(&p, "[link.sensor]\ndrop_probability = 0.1\n").unwrap();
    let o = hil(&["run", "--toy", "--config", p.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("line 2, column 1") && stderr(&o).contains("drop_probability"));

    let o = hil(&["run", "--toy", "--config", "/no/such/file.toml"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("/no/such/file.toml"), "{}", stderr(&o));
}

/// A `hil controller` whose plant never shows up says what it waited for, with exit code 1.
#[test]
fn a_controller_without_plant_times_out_naming_it() {
    let _serial = serial();
    let link = hil_harness::link::ipc::unique_link_name("noplant");
    let o = hil(&["controller", "--toy", "--link", &link, "--connect-timeout-s", "0.3"]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let want = format!("no `hil plant` on link `{link}` within 300ms");
    assert!(stderr(&o).contains(&want), "{}", stderr(&o));
    assert!(!hil_harness::link::ipc::link_exists(&link).unwrap(), "nothing left behind");
}

fn digest(out: &str) -> String {
    out.lines().find(|l| l.starts_with("digest")).unwrap().to_string()
}

const FAULTY: &str = "seed = 11\nduration_us = 20_000_000\n[link.sensor]\nlatency_us = 20_000\n\
                      jitter_us = 120_000\ndrop_prob = 0.05\nduplicate_prob = 0.05\n\
                      reorder_prob = 0.05\nreorder_extra_us = 200_000\nstale_start_prob = 0.02\n\
                      stale_len_frames = 4\n[link.command]\nlatency_us = 30_000\ndrop_prob = 0.02\n";

#[test]
fn a_recorded_run_replays_bit_for_bit_and_a_tampered_log_is_caught() {
    let cfg = tmp("faulty.toml");
    std::fs::write(&cfg, FAULTY).unwrap();
    let log = tmp("run.log");
    let o = hil(&[
        "run",
        "--toy",
        "--config",
        cfg.to_str().unwrap(),
        "--record",
        log.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));

    // The log says it is the toy's: no flag needed.
    let o = hil(&["replay", log.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(stdout(&o).contains("matches"), "{}", stdout(&o));

    // One byte of the file changed: damage, refused as bad input naming the record, not taken
    // for a controller that behaves differently.
    let bytes = std::fs::read(&log).unwrap();
    let n = bytes.len();
    let mut flipped = bytes.clone();
    flipped[n - 30] ^= 0x01;
    let bad = tmp("tampered.log");
    std::fs::write(&bad, &flipped).unwrap();
    let o = hil(&["replay", bad.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("damaged: the record's checksum does not match"), "{}", stderr(&o));

    // The last command frame altered and the log written whole: the content differs, and the
    // replay names the tick.
    let mut altered = hil_harness::link::record::read_file(&log).unwrap();
    let last = altered.records.iter_mut().rev().find(|r| r.kind.code() == 1).unwrap();
    let k = last.frame.len() - 3;
    last.frame[k] ^= 0x01;
    common::rewrite_log(&altered, altered.meta.clone().as_deref(), &bad);
    let o = hil(&["replay", bad.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("commands differ first at tick 19900000 µs"), "{}", stderr(&o));

    // A log cut short, in a record or between two, is bad input named with its byte offset.
    std::fs::write(&bad, &bytes[..n - 3]).unwrap();
    let o = hil(&["replay", bad.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("cut short: truncated record"), "{}", stderr(&o));
    std::fs::write(&bad, &bytes[..n - 23]).unwrap();
    let o = hil(&["replay", bad.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("without its end record"), "{}", stderr(&o));
    std::fs::write(&bad, &bytes[..20]).unwrap();
    let o = hil(&["replay", bad.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("after 0 records without its end record"), "{}", stderr(&o));
}

#[test]
fn lockstep_runs_are_identical_across_repeats_and_transports() {
    let _serial = serial();
    let cfg = tmp("faulty2.toml");
    std::fs::write(&cfg, FAULTY).unwrap();
    let c = cfg.to_str().unwrap();
    let a = hil(&["run", "--toy", "--config", c]);
    let b = hil(&["run", "--toy", "--config", c]);
    let x = hil(&["run", "--toy", "--config", c, "--transport", "iceoryx2"]);
    let other = hil(&["run", "--toy", "--config", c, "--seed", "12"]);
    for o in [&a, &b, &x, &other] {
        assert_eq!(o.status.code(), Some(0), "{}", stderr(o));
    }
    assert_eq!(stdout(&a), stdout(&b));
    assert_eq!(stdout(&a), stdout(&x), "inproc and iceoryx2 differ");
    assert_ne!(digest(&stdout(&a)), digest(&stdout(&other)));
}

/// The benchmark command works end to end (a handful of iterations; the numbers themselves are
/// not checked: timing is measured by `hil bench`, never asserted by a test).
#[test]
fn bench_roundtrip_measures_both_transports() {
    let o = hil(&["bench", "--roundtrip", "--iterations", "200", "--warmup", "10"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let out = stdout(&o);
    assert!(out.contains("iceoryx2       n = 200, p50 = "), "{out}");
    assert!(out.contains("udp loopback   n = 200, p50 = "), "{out}");
    let o = hil(&["bench"]);
    assert_eq!(o.status.code(), Some(2));
}

/// A short real-time run reports its timing (the numbers are not checked: they depend on the
/// machine's load).
#[test]
fn realtime_run_reports_latency_jitter_and_deadline_misses() {
    let o = hil(&[
        "run",
        "--toy",
        "--clock",
        "realtime",
        "--speedup",
        "20",
        "--duration-us",
        "5000000",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let out = stdout(&o);
    for key in [
        "latency sample→applied   n = ",
        "controller wake lateness n = 50,",
        "controller deadline miss ",
        "plant wake lateness      n = 100,",
    ] {
        assert!(out.contains(key), "{key:?} missing in\n{out}");
    }
    let o = hil(&["run", "--toy", "--clock", "realtime", "--speedup", "0"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
}

/// `--transport iceoryx2` in real time runs the controller as its own process (`hil controller`)
/// and reports both sides' timing; its log replays bit for bit, whatever the timing was.
#[test]
fn realtime_run_with_the_controller_in_its_own_process() {
    let _serial = serial();
    let log = tmp("rt-process.log");
    let o = hil(&[
        "run",
        "--toy",
        "--clock",
        "realtime",
        "--transport",
        "iceoryx2",
        "--speedup",
        "20",
        "--duration-us",
        "5000000",
        "--record",
        log.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let out = stdout(&o);
    for key in [
        "controller in process",
        "latency sample→applied   n = ",
        "plant wake lateness      n = 100,",
        "controller wake lateness n = 50,",
        "controller deadline miss ",
        "controller decode errors 0",
    ] {
        assert!(out.contains(key), "{key:?} missing in\n{out}");
    }
    let o = hil(&["replay", log.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(stdout(&o).contains("50 steps"), "{}", stdout(&o));
}

/// Two sides started with different scenarios (here the toy's seed) refuse each other at the
/// handshake, both with exit code 2 and a message naming what differs.
#[test]
fn sides_with_different_scenarios_refuse_each_other() {
    let _serial = serial();
    let link = hil_harness::link::ipc::unique_link_name("mismatch");
    let side = |what: &str, seed: &str| {
        Command::new(env!("CARGO_BIN_EXE_hil"))
            .args([what, "--toy", "--link", &link, "--seed", seed, "--connect-timeout-s", "20"])
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap()
    };
    let plant = side("plant", "1");
    let controller = side("controller", "2");
    let (p, c) = (finish(plant), finish(controller));
    assert_eq!(p.status.code(), Some(2), "{}", stderr(&p));
    assert!(
        stderr(&p)
            .contains("refused the controller: the controller was started with another scenario"),
        "{}",
        stderr(&p)
    );
    assert_eq!(c.status.code(), Some(2), "{}", stderr(&c));
    assert!(stderr(&c).contains("the plant refused this controller"), "{}", stderr(&c));
}

fn finish(child: std::process::Child) -> Output {
    common::finish(child, "side")
}

/// A `hil controller` whose plant process dies mid-run (SIGKILL, so it cleans up nothing)
/// stops with "lost the plant" and exit code 1, instead of running on blind, and leaves
/// nothing of the link behind.
#[test]
fn controller_process_detects_a_killed_plant() {
    let _serial = serial();
    let link = hil_harness::link::ipc::unique_link_name("killedplant");
    let side = |what: &str| {
        Command::new(env!("CARGO_BIN_EXE_hil"))
            .args([what, "--toy", "--link", &link, "--clock", "realtime", "--duration-us"])
            .args(["600000000", "--peer-timeout-ms", "300"])
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap()
    };
    let mut plant = side("plant");
    let mut controller = side("controller");
    // Wait for the start on the plant's stderr, then kill it.
    use std::io::BufRead;
    let mut lines = std::io::BufReader::new(plant.stderr.take().unwrap()).lines();
    let started = lines.find(|l| l.as_ref().unwrap().contains("started with")).is_some();
    assert!(started, "the plant never started");
    std::thread::sleep(std::time::Duration::from_millis(300));
    assert!(controller.try_wait().unwrap().is_none(), "the controller stopped on its own");
    plant.kill().unwrap();
    plant.wait().unwrap();
    let o = finish(controller);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("lost the peer: iceoryx2 reports node hil-plant dead"),
        "{}",
        stderr(&o)
    );
    assert!(
        !hil_harness::link::ipc::link_exists(&link).unwrap(),
        "the controller cleaned up on exit"
    );
}

/// A closed stdout (`hil … | head` once head has its lines) ends `hil` as it ends any Unix
/// tool, with 128 + SIGPIPE and no panic report; `println!` panicked there before.
#[test]
fn a_closed_stdout_ends_quietly() {
    let (reader, writer) = std::io::pipe().unwrap();
    drop(reader);
    let out = tmp("closed-stdout");
    let child = Command::new(env!("CARGO_BIN_EXE_hil"))
        .args(["capability", "--out", out.to_str().unwrap()])
        .stdin(Stdio::null())
        .stdout(writer)
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let o = common::finish(child, "capability with a closed stdout");
    assert_eq!(o.status.code(), Some(141), "{}", stderr(&o));
    assert!(!stderr(&o).contains("panicked"), "{}", stderr(&o));
}
