//! `examples/python/read_log.py` decodes the same sensor samples from a log as this crate does.
//!
//! Needs python3 with the `cobs` package. The test uses `$HIL_PYTHON` if set, else a venv in
//! `target/tmp/py-venv`, which it creates with `pip install cobs` on first use (one small
//! package from PyPI). Where python3 or PyPI is unavailable it says so on stderr and does not
//! fail, so CI does not depend on it; the manual check is
//! `python3 -m venv /tmp/hil-py && /tmp/hil-py/bin/pip install cobs &&
//! /tmp/hil-py/bin/python examples/python/read_log.py run.log --csv`.

// Test helpers outside #[test] functions may unwrap and panic too.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use hil_harness::link::Direction;
use hil_harness::link::record::{RecordKind, read_file};
use protocol::ToController;

fn run(cmd: &mut Command, watchdog: Duration) -> Option<Output> {
    let mut child =
        cmd.stdin(Stdio::null()).stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().ok()?;
    let start = Instant::now();
    while child.try_wait().ok()?.is_none() {
        if start.elapsed() > watchdog {
            let _ = child.kill();
            let _ = child.wait();
            return None;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    child.wait_with_output().ok()
}

fn has_cobs(python: &Path) -> bool {
    run(Command::new(python).args(["-c", "import cobs"]), Duration::from_secs(30))
        .is_some_and(|o| o.status.success())
}

fn python_with_cobs() -> Option<PathBuf> {
    if let Some(p) = std::env::var_os("HIL_PYTHON") {
        return Some(PathBuf::from(p));
    }
    let venv = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("py-venv");
    let python = venv.join("bin").join("python");
    if has_cobs(&python) {
        return Some(python);
    }
    let made =
        run(Command::new("python3").arg("-m").arg("venv").arg(&venv), Duration::from_secs(120))
            .is_some_and(|o| o.status.success());
    let pip = venv.join("bin").join("pip");
    let installed = made
        && run(Command::new(&pip).args(["install", "-q", "cobs"]), Duration::from_secs(180))
            .is_some_and(|o| o.status.success());
    (installed && has_cobs(&python)).then_some(python)
}

#[test]
fn python_reader_decodes_the_same_samples() {
    let Some(python) = python_with_cobs() else {
        eprintln!("NOT RUN: no python3 with the `cobs` package (and pip could not install it)");
        return;
    };
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR"));
    let log = dir.join(format!("{}-py.log", std::process::id()));
    let cfg = dir.join(format!("{}-py.toml", std::process::id()));
    // Drops and frozen values make the sample stream irregular, so the reader is tested on it.
    std::fs::write(
        &cfg,
        "seed = 5\nduration_us = 10_000_000\n[link.sensor]\ndrop_prob = 0.1\nstale_start_prob = 0.05\n\
         stale_len_frames = 2\n",
    )
    .unwrap();
    let o = run(
        Command::new(env!("CARGO_BIN_EXE_hil"))
            .args(["run", "--toy", "--config"])
            .arg(&cfg)
            .arg("--record")
            .arg(&log),
        Duration::from_secs(60),
    )
    .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));

    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/python/read_log.py");
    let o = run(Command::new(&python).arg(&script).arg(&log).arg("--csv"), Duration::from_secs(60))
        .expect("watchdog: read_log.py did not finish");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let csv = String::from_utf8(o.stdout).unwrap();
    let mut lines = csv.lines();
    assert!(lines.next().unwrap().starts_with("record_tick_us,seq,tick_us,north_m"));

    let mut expected = Vec::new();
    for r in read_file(&log).unwrap().records {
        if r.kind != RecordKind::Frame(Direction::ToController) {
            continue;
        }
        let mut f = r.frame.clone();
        if let ToController::Sensor(s) = ToController::decode_frame(&mut f).unwrap() {
            expected.push((r.tick_us, s));
        }
    }
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), expected.len());
    assert!(expected.len() > 50);
    let f32_of = |s: &str| s.parse::<f64>().unwrap() as f32;
    for (row, (tick, s)) in rows.iter().zip(&expected) {
        let c: Vec<&str> = row.split(',').collect();
        assert_eq!(c.len(), 13, "{row}");
        assert_eq!(c[0].parse::<u64>().unwrap(), *tick);
        assert_eq!(c[1].parse::<u32>().unwrap(), s.seq);
        assert_eq!(c[2].parse::<u64>().unwrap(), s.tick_us);
        let floats = [s.north_m, s.east_m, s.down_m, s.roll_rad, s.pitch_rad, s.heading_rad];
        for (k, v) in floats.iter().enumerate() {
            assert_eq!(f32_of(c[3 + k]).to_bits(), v.to_bits(), "column {} of {row}", 3 + k);
        }
        assert_eq!(c[9].is_empty(), s.yaw_rate_radps.is_none());
        if let Some(r) = s.yaw_rate_radps {
            assert_eq!(f32_of(c[9]).to_bits(), r.to_bits());
        }
        assert_eq!(f32_of(c[10]).to_bits(), s.wind_speed_mps.to_bits());
        assert_eq!(f32_of(c[11]).to_bits(), s.wind_from_rad.to_bits());
        assert_eq!(c[12].parse::<u16>().unwrap(), s.valid);
    }
    // Frozen samples show as repeated sequence numbers: the reader keeps them, as it must.
    assert!(expected.windows(2).any(|w| w[0].1.seq == w[1].1.seq));
}
