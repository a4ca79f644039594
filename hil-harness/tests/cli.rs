//! End-to-end tests of the `hil` binary: exit codes, error messages, record and replay.
//! Every child process runs under a watchdog.

// Test helpers outside #[test] functions may unwrap and panic too.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::path::PathBuf;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

const WATCHDOG: Duration = Duration::from_secs(60);

fn hil(args: &[&str]) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_hil"))
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > WATCHDOG {
            child.kill().unwrap();
            panic!("watchdog: `hil {}` still running after {WATCHDOG:?}", args.join(" "));
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    child.wait_with_output().unwrap()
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

#[test]
fn unimplemented_subcommands_say_so_and_exit_with_2() {
    let args = ["plant", "--link", "x"];
    let o = hil(&args);
    assert_eq!(o.status.code(), Some(2), "hil {args:?}");
    assert!(stderr(&o).contains("not yet implemented"), "hil {args:?}: {}", stderr(&o));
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

    let o = hil(&["replay", "--toy", log.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(stdout(&o).contains("matches"), "{}", stdout(&o));

    // Change one byte inside the last command frame: the replay must name its tick.
    let mut bytes = std::fs::read(&log).unwrap();
    let n = bytes.len();
    bytes[n - 6] ^= 0x01;
    let bad = tmp("tampered.log");
    std::fs::write(&bad, &bytes).unwrap();
    let o = hil(&["replay", "--toy", bad.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("commands differ first at tick 19900000 µs"), "{}", stderr(&o));

    // A truncated log is bad input, named with its byte offset.
    std::fs::write(&bad, &bytes[..n - 3]).unwrap();
    let o = hil(&["replay", "--toy", bad.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("truncated frame"), "{}", stderr(&o));
}

#[test]
fn lockstep_runs_are_identical_across_repeats_and_transports() {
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
    let o = hil(&["replay", "--toy", log.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(stdout(&o).contains("50 steps"), "{}", stdout(&o));
}

/// A `hil controller` whose plant never starts it says what it expected, with exit code 2.
#[test]
fn controller_process_rejects_a_bad_start_line() {
    let mut child = Command::new(env!("CARGO_BIN_EXE_hil"))
        .args(["controller", "--toy", "--link", &format!("badstart-{}", std::process::id())])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    use std::io::Write;
    child.stdin.take().unwrap().write_all(b"go\n").unwrap();
    let start = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > WATCHDOG {
            child.kill().unwrap();
            panic!("watchdog");
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("expected `start <unix ns>`"), "{}", stderr(&o));
}

/// A `hil controller` whose plant goes silent (here: never sends) stops with "peer lost" and
/// exit code 1 after its peer timeout, instead of running on blind.
#[test]
fn controller_process_detects_a_silent_plant() {
    let link = hil_harness::ipc::unique_link_name("silent");
    let mut child = Command::new(env!("CARGO_BIN_EXE_hil"))
        .args(["controller", "--toy", "--link", &link, "--peer-timeout-ms", "300"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let now_ns =
        std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).unwrap().as_nanos();
    use std::io::Write;
    child.stdin.take().unwrap().write_all(format!("start {now_ns}\n").as_bytes()).unwrap();
    let start = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > WATCHDOG {
            child.kill().unwrap();
            panic!("watchdog");
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("peer lost: nothing received for"), "{}", stderr(&o));
    assert!(!hil_harness::ipc::link_exists(&link).unwrap(), "the controller cleaned up on exit");
}
