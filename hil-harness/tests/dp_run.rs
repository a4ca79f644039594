//! End-to-end runs of `hil` with the DP plant and controller on the shipped database: short
//! durations, checked for sane values, determinism, transport equivalence, faults, replay and
//! processor-in-the-loop. No test asserts a wall-clock time.

#[allow(dead_code)]
mod common;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

use common::{finish_within, hil, ok, spawn, summary};

fn out(dir: &tempfile::TempDir, name: &str) -> PathBuf {
    dir.path().join(name)
}

fn alarms(s: &serde_json::Value) -> Vec<String> {
    s["alarms"]
        .as_array()
        .unwrap()
        .iter()
        .map(|a| a["alarm"].as_str().unwrap().to_string())
        .collect()
}

#[test]
fn standby_run_writes_sane_results() {
    let d = tempfile::tempdir().unwrap();
    let o = out(&d, "run");
    let text = ok(&["run", "--duration", "900", "--out", o.to_str().unwrap()]);
    assert!(text.contains("standby obrc"), "{text}");
    let s = summary(&o);
    for key in [
        "controller",
        "preset",
        "heading_deg",
        "hs_m",
        "tp_s",
        "wind_ms",
        "current_ms",
        "duration_s",
        "seed",
        "max_offset_m",
        "rms_offset_m",
        "max_heading_error_deg",
        "rms_heading_error_deg",
        "max_surge_acc_ms2",
        "max_sway_acc_ms2",
        "max_heave_acc_ms2",
        "max_roll_deg",
        "max_pitch_deg",
        "max_thrust_utilisation",
        "alarms",
        "steps",
        "wall_time_s",
        "realtime_factor",
    ] {
        assert!(s.get(key).is_some(), "summary.json lacks {key}: {s}");
    }
    assert_eq!((s["controller"].as_str(), s["preset"].as_str()), (Some("obrc"), Some("standby")));
    assert_eq!(s["heading_deg"], 90.0);
    assert!(s["max_thrust_utilisation"].is_null(), "paper actuation has no thrusters");
    let max = s["max_offset_m"].as_f64().unwrap();
    let rms = s["rms_offset_m"].as_f64().unwrap();
    // Beam sea, Hs 2 m, 15 m/s wind, 1 m/s current: the paper's OBRC holds within decimetres to
    // a metre or so; zero would mean no environment, tens of metres a lost position.
    assert!(rms > 0.01 && rms < max && max < 5.0, "offset max {max} rms {rms}");
    assert!(s["max_heave_acc_ms2"].as_f64().unwrap() > 0.01, "waves act");
    assert_eq!(s["steps"], 9000);
    let csv = std::fs::read_to_string(o.join("timeseries.csv")).unwrap();
    assert!(csv.starts_with(
        "t_s,north_m,east_m,down_m,roll_deg,pitch_deg,heading_deg,offset_m,heading_error_deg,"
    ));
    assert_eq!(csv.lines().count(), 901);
    for png in ["offset.png", "thrust.png", "motions.png", "footprint.png", "spectra.png"] {
        assert_eq!(&std::fs::read(o.join(png)).unwrap()[1..4], b"PNG", "{png}");
    }
}

/// The entry's path error against the reference model the controller tracks: the model starts
/// from rest at the reference's acceleration (1e-3 m/s²), so once it cruises at the path's
/// 0.02 m/s (from 20 s after the start) it lags the ideal path by v²/2a = 0.2 m, and the error
/// against it is the error against the ideal path plus 0.2 m (closed form of the trapezoid).
#[test]
fn the_entry_path_error_against_the_reference_model_is_offset_by_its_lag() {
    let d = tempfile::tempdir().unwrap();
    let o = out(&d, "entry");
    let dir = o.to_str().unwrap();
    ok(&["run", "--preset", "entry-bow", "--duration", "700", "--no-plots", "--out", dir]);
    let csv = std::fs::read_to_string(o.join("timeseries.csv")).unwrap();
    let head: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let col = |name: &str| head.iter().position(|h| *h == name).unwrap();
    let (t, ideal, model) = (col("t_s"), col("path_error_m"), col("model_path_error_m"));
    let mut n = 0;
    for l in csv.lines().skip(1) {
        let r: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
        let lag = r[model] - r[ideal];
        if r[t] >= 621.0 {
            // The CSV's 4 decimals on each of the two errors.
            assert!((lag - 0.2).abs() <= 2e-4, "t = {}: lag {lag}", r[t]);
            n += 1;
        } else if r[t] < 600.0 {
            assert!(lag.abs() <= 1e-4, "t = {}: before the path, lag {lag}", r[t]);
        }
    }
    assert!(n > 70, "{n} rows while cruising");
    let s = summary(&o);
    let (a, b) =
        (s["max_path_error_m"].as_f64().unwrap(), s["max_model_path_error_m"].as_f64().unwrap());
    assert!(a > 0.0 && b > 0.0 && a != b, "{a} {b}");
}

/// `--wind-gusts` (and `wind_gusts = true` in a scenario file) runs, records itself in the
/// summary, and moves the barge differently from the mean wind alone; the same seed gives the
/// same gusty run.
#[test]
fn wind_gusts_run_and_change_the_motion() {
    let d = tempfile::tempdir().unwrap();
    // calm water, statistics from t = 0, so that the wind alone moves the barge
    let base = d.path().join("base.toml");
    std::fs::write(&base, "init_s = 0.0\n[environment]\nhs_m = 0.0\n").unwrap();
    let file = d.path().join("gusts.toml");
    std::fs::write(&file, "init_s = 0.0\n[environment]\nhs_m = 0.0\nwind_gusts = true\n").unwrap();
    let run = |name: &str, scenario: &Path, extra: &[&str]| {
        let o = out(&d, name);
        let mut args = vec!["run", "--duration", "120", "--no-plots", "--scenario"];
        args.push(scenario.to_str().unwrap());
        args.push("--out");
        args.push(o.to_str().unwrap());
        args.extend_from_slice(extra);
        ok(&args);
        let csv = std::fs::read_to_string(o.join("timeseries.csv")).unwrap();
        (summary(&o), csv)
    };
    let (mean, mean_csv) = run("mean", &base, &[]);
    let (gusty, gusty_csv) = run("gusty", &base, &["--wind-gusts"]);
    let (from_file, file_csv) = run("file", &file, &[]);
    assert_eq!(mean["wind_gusts"], false);
    assert_eq!(gusty["wind_gusts"], true);
    assert_eq!(from_file["wind_gusts"], true);
    assert_eq!(gusty_csv, file_csv, "flag and file give the same run");
    assert_ne!(mean_csv, gusty_csv, "gusts change the run");
    let offset = |s: &serde_json::Value| s["rms_offset_m"].as_f64().unwrap();
    println!("rms offset: mean wind {}, gusts {}", offset(&mean), offset(&gusty));
    assert!(offset(&gusty) > 0.0 && offset(&gusty) < 5.0, "{gusty}");
    assert_ne!(offset(&mean), offset(&gusty));
}

#[test]
fn lockstep_runs_are_identical_and_iceoryx2_gives_the_same_run() {
    let d = tempfile::tempdir().unwrap();
    let args = |dir: &Path, t: &str| {
        vec![
            "run".to_string(),
            "--duration".into(),
            "300".into(),
            "--no-plots".into(),
            "--seed".into(),
            "7".into(),
            "--drop".into(),
            "0.05".into(),
            "--jitter-ms".into(),
            "30".into(),
            "--transport".into(),
            t.into(),
            "--out".into(),
            dir.display().to_string(),
        ]
    };
    let (a, b, c) = (out(&d, "a"), out(&d, "b"), out(&d, "c"));
    for (dir, t) in [(&a, "inproc"), (&b, "inproc"), (&c, "iceoryx2")] {
        let v = args(dir, t);
        ok(&v.iter().map(String::as_str).collect::<Vec<_>>());
    }
    let ts = |p: &Path| std::fs::read(p.join("timeseries.csv")).unwrap();
    assert_eq!(ts(&a), ts(&b), "same seed, same bytes");
    assert_eq!(ts(&a), ts(&c), "iceoryx2 and inproc give the same run");
    assert_eq!(summary(&a)["digest"], summary(&c)["digest"]);
    assert!(
        summary(&a)["frames_dropped"]["plant_to_controller"]["random"].as_u64().unwrap() > 0,
        "the link really dropped frames"
    );
}

#[test]
fn thruster_trip_shows_and_the_demand_is_reallocated() {
    let d = tempfile::tempdir().unwrap();
    let o = out(&d, "trip");
    ok(&[
        "run",
        "--duration",
        "900",
        "--controller",
        "pid",
        "--actuation",
        "thrusters",
        "--fault",
        "thruster-trip:3@700",
        "--no-plots",
        "--out",
        o.to_str().unwrap(),
    ]);
    let s = summary(&o);
    assert!(alarms(&s).contains(&"THRUSTER_TRIPPED".to_string()), "{s}");
    let u = s["max_thrust_utilisation"].as_f64().unwrap();
    assert!(u > 0.0 && u <= 1.0 + 1e-9, "utilisation {u}");
    let csv = std::fs::read_to_string(o.join("timeseries.csv")).unwrap();
    let head: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let col = |name: &str| head.iter().position(|h| *h == name).unwrap();
    let rows: Vec<Vec<f64>> =
        csv.lines().skip(1).map(|l| l.split(',').map(|x| x.parse().unwrap()).collect()).collect();
    let (t, t3, t3cmd) = (col("t_s"), col("t3_thrust_n"), col("t3_cmd_thrust_n"));
    let after: Vec<&Vec<f64>> = rows.iter().filter(|r| r[t] > 720.0).collect();
    assert!(after.iter().all(|r| r[t3] == 0.0), "tripped thruster delivers nothing");
    assert!(after.iter().all(|r| r[t3cmd] == 0.0), "and the controller no longer commands it");
    let others: f64 =
        after.iter().map(|r| r[col("t1_thrust_n")].abs() + r[col("t5_thrust_n")].abs()).sum();
    assert!(others > 0.0, "the remaining thrusters carry the load");
}

#[test]
fn every_fault_kind_runs_and_raises_its_alarm() {
    let d = tempfile::tempdir().unwrap();
    for (fault, alarm) in [
        ("thruster-trip:3@100", Some("THRUSTER_TRIPPED")),
        ("thruster-reversed:1@100", Some("THRUSTER_MISMATCH")),
        ("posref-dropout@100-130", Some("SENSOR_TIMEOUT")),
        ("posref-jump:5@100", Some("POSITION_JUMP")),
        ("heading-freeze@100", Some("HEADING_FROZEN")),
        ("sensor-nonfinite@100-110", Some("SENSOR_INVALID")),
        ("link-loss@100-105", Some("SENSOR_SEQ_GAP")),
        // Told by default: the thruster reports itself degraded (it stays in the allocation).
        ("thruster-degraded:4:0.3@100", Some("THRUSTER_DEGRADED")),
        // No alarm by design: a silent stuck azimuth shows only once the commanded azimuth
        // moves away (not in 300 s of standby), a slow drift of the position reference is not
        // detectable from one reference, and a restart is silent. These must still run cleanly.
        ("thruster-stuck:2@100", None),
        ("posref-drift:0.05@100", None),
        ("controller-restart@100", None),
    ] {
        let o = out(&d, fault.split('@').next().unwrap());
        ok(&[
            "run",
            "--duration",
            "400",
            "--controller",
            "pid",
            "--actuation",
            "thrusters",
            "--fault",
            fault,
            "--no-plots",
            "--out",
            o.to_str().unwrap(),
        ]);
        let s = summary(&o);
        if let Some(a) = alarm {
            assert!(alarms(&s).contains(&a.to_string()), "{fault}: alarms {:?}", alarms(&s));
        }
        assert!(s["problems"].as_array().unwrap().is_empty(), "{fault}: {s}");
    }
}

#[test]
fn bad_flags_and_files_exit_2_with_a_clear_message() {
    let d = tempfile::tempdir().unwrap();
    let toml = d.path().join("bad.toml");
    std::fs::write(&toml, "controller = \"obrc\"\n[environment]\nhs = 2.0\n").unwrap();
    for (args, needle) in [
        (vec!["run", "--scenario", toml.to_str().unwrap()], "line 3"),
        (
            vec!["run", "--fault", "thruster-trip:9@10", "--actuation", "thrusters"],
            "thruster 9 does not exist",
        ),
        (vec!["run", "--db", "/nonexistent/db.json"], "/nonexistent/db.json"),
        (vec!["run", "--tp=-3"], "tp_s"),
        (vec!["run", "--preset", "sideways"], "sideways"),
    ] {
        let o = hil(&args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
    }
}

#[test]
fn a_recorded_dp_run_replays_bit_for_bit() {
    let d = tempfile::tempdir().unwrap();
    let log = out(&d, "run.log");
    let flags = [
        "--duration",
        "200",
        "--controller",
        "pid",
        "--actuation",
        "thrusters",
        "--drop",
        "0.02",
        "--seed",
        "3",
    ];
    let mut run = vec!["run", "--no-plots", "--record", log.to_str().unwrap()];
    run.extend(flags);
    ok(&run);
    // The log carries its scenario: no flags.
    let text = ok(&["replay", log.to_str().unwrap()]);
    assert!(text.contains("matches: 2000 steps"), "{text}");
    // The same log described as a run of the OBRC: the replay must diverge and say where and
    // in what, by the outputs' names.
    let mut other = hil_harness::link::record::read_file(&log).unwrap();
    let mut meta: serde_json::Value = serde_json::from_str(other.meta.as_deref().unwrap()).unwrap();
    assert_eq!(meta["scenario"]["controller"], "pid", "{meta}");
    meta["scenario"]["controller"] = "obrc".into();
    other.meta = Some(meta.to_string());
    let obrc = out(&d, "obrc.log");
    common::rewrite_log(&other, other.meta.as_deref(), &obrc);
    let o = hil(&["replay", obrc.to_str().unwrap()]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(e.contains("commands differ first at tick 0 µs"), "{e}");
    assert!(e.contains("configured otherwise than the logged one"), "{e}");
}

/// Whether `qemu-system-arm` and the built firmware file `elf` are there. Missing, the test is
/// skipped with a NOT RUN line, unless `DP_HIL_REQUIRE_QEMU` is set (as `.ci/run` does), when it
/// fails.
fn qemu_and(elf: &Path) -> bool {
    let qemu =
        Command::new("qemu-system-arm").arg("--version").output().is_ok_and(|o| o.status.success());
    if qemu && elf.is_file() {
        return true;
    }
    assert!(
        std::env::var_os("DP_HIL_REQUIRE_QEMU").is_none(),
        "qemu-system-arm or {} missing",
        elf.display()
    );
    eprintln!("NOT RUN: needs qemu-system-arm and `(cd firmware && cargo build --release)`");
    false
}

/// Processor in the loop: the firmware in QEMU against the host-native controller, in the
/// paper's actuation and in thrusters mode with a thruster trip (and its end) and a redundancy
/// group's loss (the firmware runs the configuration the host loads into it). Measured in
/// thrusters mode: identical positions and heading at the CSV's resolution, τ within 9e-5 of the
/// 10 kN floor. Those faults leave the allocation unsaturated; the third case saturates it (the
/// tuned OBRC with group A lost at 15 s, `SATURATED` in 29 of the 45 one-second samples after):
/// measured there, positions within 0.1 mm and heading within 10⁻⁴° over 60 s, τ within 4.2 N,
/// 8.3 N and 438 N·m of the host's. Its τ floor is 100 kN and 10 MN·m instead of 10 kN: the
/// f32 QP reaches the f64 optimum only to 6.1·10⁻⁵ of its scales (3.6 MN and Σ Fᵢrᵢ;
/// `controller/tests/allocation.rs`, F32_TOL), so 10⁻⁴ of 10 kN (1 N) is below what f32 can
/// promise for a saturated split. Needs `qemu-system-arm` and the built firmware; `.ci/run`
/// provides both and sets `DP_HIL_REQUIRE_QEMU=1`, which turns a missing one into a failure
/// instead of a skip.
#[test]
fn firmware_in_qemu_agrees_with_the_native_controller() {
    let root = common::root();
    if !qemu_and(&root.join(hil_harness::dp::qemu::DEFAULT_FIRMWARE)) {
        return;
    }
    let floor = [1e4; 3];
    pil_agrees("paper", &[], floor);
    pil_agrees(
        "thrusters",
        &[
            "--actuation",
            "thrusters",
            "--controller",
            "pid",
            "--fault",
            "thruster-trip:3@15-25",
            "--fault",
            "thruster-trip:group-A@35",
        ],
        floor,
    );
    let saturated = pil_agrees(
        "saturated",
        &[
            "--actuation",
            "thrusters",
            "--obrc-lambda",
            "0.01,0.01,0.008",
            "--obrc-rho1-max",
            "0.05",
            "--obrc-disturbance-gain",
            "1e-4,1e-4,4e-5",
            "--fault",
            "thruster-trip:group-A@15",
        ],
        [1e5, 1e5, 1e7],
    );
    assert!(saturated >= 20, "saturated in {saturated} of 60 samples");
}

/// The firmware in QEMU in a real-time loop: it times each of its steps with its own SysTick,
/// which under `-icount` counts instructions, and the run reports them as time on the 168 MHz
/// chip beside the latency. Checked: every step timed and every sample answered (a 50 ms phase
/// leaves the emulated UART's few ms a period plenty of room on a loaded machine), the counts
/// within the range of a paper-actuation OBRC step (`hil firmware perf`: about 2100
/// instructions, plus the frames' encoding), no answer before the phase, and nothing asserted of
/// the wall-clock tail.
#[test]
fn firmware_in_qemu_runs_in_real_time_and_reports_its_own_step_time() {
    let root = common::root();
    if !qemu_and(&root.join(hil_harness::dp::qemu::DEFAULT_FIRMWARE)) {
        return;
    }
    let d = tempfile::tempdir().unwrap();
    let dir = d.path().join("rt");
    let o = hil(&[
        "run",
        "--clock",
        "realtime",
        "--transport",
        "qemu",
        "--duration",
        "3",
        "--controller-phase-ms",
        "50",
        "--no-plots",
        "--out",
        dir.to_str().unwrap(),
    ]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("firmware step   p50 "), "{text}");
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    let rt = &s["realtime"];
    let fw = &rt["firmware_step"];
    assert_eq!(fw["steps"], 30, "{fw}");
    assert_eq!(rt["samples"], 30, "{rt}");
    assert_eq!(rt["latency"]["count"], 30, "{rt}");
    assert!(rt["latency"]["p50_us"].as_f64().unwrap() >= 50_000.0, "{rt}");
    let (p50, max) =
        (fw["instructions_p50"].as_f64().unwrap(), fw["instructions_max"].as_f64().unwrap());
    assert!((2000.0..8000.0).contains(&p50) && p50 <= max, "{fw}");
    let chip_us = fw["chip_p50_us"].as_f64().unwrap();
    assert!((chip_us - p50 / 168.0).abs() < 1e-9, "{fw}");
    assert!(fw["uart_bytes_in_per_step"].as_f64().unwrap() > 0.0, "{fw}");
}

/// `hil campaign --preset timing`, short: every transport × phase × impairment runs in real time
/// and lands in `timing.csv`, the delay-margin runs in `summary.csv`, and both figures are
/// drawn. Checked on structure only (no wall-clock bound): with a 20 ms phase and perfect links
/// every sample is answered and none faster than the phase; an impaired run answers none faster
/// than the two injected 50 ms delays less their 10 ms jitter; the QEMU rows carry the firmware's
/// own step time.
#[test]
fn the_timing_campaign_writes_its_table_and_figures() {
    let root = common::root();
    let with_qemu = qemu_and(&root.join(hil_harness::dp::qemu::DEFAULT_FIRMWARE));
    let d = tempfile::tempdir().unwrap();
    let dir = d.path().join("timing");
    let args = [
        "campaign",
        "--preset",
        "timing",
        "--duration",
        "1",
        "--jobs",
        "2",
        "--out",
        dir.to_str().unwrap(),
    ];
    // A hang guard, not a timing: 16 real-time runs and 28 lockstep runs, a few minutes on a
    // loaded 2-core machine.
    let o = finish_within(spawn(&args), "campaign --preset timing", Duration::from_secs(600));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let csv = std::fs::read_to_string(dir.join("timing.csv")).unwrap();
    let mut lines = csv.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| head.iter().position(|h| *h == name).unwrap();
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 16, "{csv}");
    let num = |r: &[&str], name: &str| r[col(name)].parse::<f64>().unwrap();
    for r in &rows {
        if r[col("transport")] == "qemu" && !with_qemu {
            continue;
        }
        assert!(r[col("error")].is_empty(), "{r:?}");
        assert_eq!(num(r, "samples"), 10.0, "{r:?}");
        let (phase, delay) = (num(r, "phase_ms"), num(r, "delay_ms"));
        if delay == 0.0 && phase == 20.0 {
            assert_eq!(num(r, "answered"), 10.0, "{r:?}");
            assert!(num(r, "latency_p50_us") >= 20_000.0, "{r:?}");
        }
        if delay > 0.0 && num(r, "answered") > 0.0 {
            assert!(num(r, "latency_p50_us") >= 80_000.0, "{r:?}");
        }
        if r[col("transport")] == "qemu" {
            assert!(num(r, "firmware_chip_p50_us") > 0.0, "{r:?}");
        }
    }
    let summary = std::fs::read_to_string(dir.join("summary.csv")).unwrap();
    assert_eq!(summary.lines().count(), 1 + 2 * 14, "{summary}");
    for f in ["timing_latency.png", "timing_delay_margin.png"] {
        assert!(std::fs::metadata(dir.join(f)).unwrap().len() > 10_000, "{f}");
    }
}

/// A worst-case failure through the firmware in QEMU: the PID on thrusters in the standby beam
/// sea, beyond what the thrusters left after the stern pair's loss can hold, the pair lost at
/// 250 s. The firmware's consequence analysis (f32, warm started, 8 Newton iterations a group
/// a period) raises `CONSEQUENCE` before the loss in the same period as the host's (f64), every
/// alarm first raised at the same time, and each group's largest post-failure utilisation
/// within 2·10⁻³ of the host's (the on-board solve's tolerance against the f64 cold solve in
/// `controller/tests/consequence.rs`). Measured: all three alarms at the same 0.1 s
/// (CONSEQUENCE 154.2 s, CAPACITY 204.8 s, THRUSTER_TRIPPED 250.1 s), the utilisations within
/// 1.8·10⁻⁴.
#[test]
fn firmware_in_qemu_warns_of_the_worst_case_failure_as_the_host_does() {
    let root = common::root();
    if !qemu_and(&root.join(hil_harness::dp::qemu::DEFAULT_FIRMWARE)) {
        return;
    }
    let d = tempfile::tempdir().unwrap();
    let run = |name: &str, qemu: bool| {
        let o = out(&d, name);
        let mut args = vec!["run", "--duration", "300", "--no-plots", "--out", o.to_str().unwrap()];
        args.extend(["--actuation", "thrusters", "--controller", "pid"]);
        args.extend(["--fault", "thruster-trip:group-A@250"]);
        if qemu {
            args.extend(["--transport", "qemu"]);
        }
        ok(&args);
        summary(&o)
    };
    let (fw, host) = (run("fw", true), run("host", false));
    assert_eq!(fw["controller_host"], "qemu");
    assert_eq!(fw["alarms"], host["alarms"], "alarms first raised");
    let first = |s: &serde_json::Value, name: &str| {
        s["alarms"].as_array().unwrap().iter().find(|a| a["alarm"] == name).unwrap()["first_t_s"]
            .as_f64()
            .unwrap()
    };
    assert!(first(&fw, "CONSEQUENCE") < 250.0, "{}", fw["alarms"]);
    let u = |s: &serde_json::Value| -> Vec<f64> {
        let v = s["max_post_failure_utilisation"].as_array().unwrap();
        v.iter().map(|x| x.as_f64().unwrap()).collect()
    };
    let (uf, uh) = (u(&fw), u(&host));
    assert_eq!(uf.len(), 3);
    for (g, (a, b)) in uf.iter().zip(&uh).enumerate() {
        assert!((a - b).abs() <= 2e-3 * b, "group {g}: firmware {a}, host {b}");
    }
}

/// A log of the firmware in QEMU replays into the firmware again, bit for bit, from the log
/// alone (the host controller could not: it computes in f64).
#[test]
fn a_firmware_log_replays_into_the_firmware() {
    let root = common::root();
    if !qemu_and(&root.join(hil_harness::dp::qemu::DEFAULT_FIRMWARE)) {
        return;
    }
    let d = tempfile::tempdir().unwrap();
    let log = out(&d, "pil.log");
    ok(&[
        "run",
        "--transport",
        "qemu",
        "--duration",
        "30",
        "--actuation",
        "thrusters",
        "--fault",
        "thruster-trip:3@15",
        "--no-plots",
        "--record",
        log.to_str().unwrap(),
    ]);
    let text = ok(&["replay", log.to_str().unwrap()]);
    assert!(text.contains("matches: 300 steps"), "{text}");
}

/// The firmware refuses a configuration load that fails its check, or whose bytes are not the
/// announced digest's, says why, keeps running what it ran, and takes a good one after.
#[test]
fn firmware_in_qemu_refuses_a_bad_configuration() {
    use hil_harness::dp::qemu::{LoadError, QemuController, config_chunks};
    use protocol::ConfigRefusal;
    let root = common::root();
    let elf = root.join(hil_harness::dp::qemu::DEFAULT_FIRMWARE);
    if !qemu_and(&elf) {
        return;
    }
    let db = plant::HydroDatabase::load(&root.join(hil_harness::dp::DEFAULT_DB)).unwrap();
    let mut s =
        hil_harness::dp::scenario::Scenario::preset(hil_harness::dp::scenario::Preset::Standby);
    s.actuation = hil_harness::dp::scenario::Actuation::Thrusters;
    let (_, cfg) = hil_harness::dp::plant_side::DpPlant::new(&db, &s, 1_000_000).unwrap();
    let mut q = QemuController::start(&elf, None).unwrap();
    let built_in = q.config_digest;
    let refused = |r: Result<u64, LoadError>| match r {
        Err(LoadError::Refused(why)) => *why.0,
        other => panic!("expected a refusal, got {other:?}"),
    };
    let mut bad = cfg.clone();
    bad.redundancy_groups[0] = 0b100_0000;
    let why = refused(q.load_chunks(&config_chunks(&bad).unwrap()));
    let ConfigRefusal::Invalid { field, reason } = &why else { panic!("{why:?}") };
    assert_eq!(
        (field.as_str(), reason.as_str()),
        ("redundancy_groups", "a group names a thruster beyond the layout")
    );
    assert_eq!(q.config_digest, built_in, "a refused load leaves the configuration it ran");
    let mut chunks = config_chunks(&cfg).unwrap();
    assert!(chunks.len() > 1, "{} chunks", chunks.len());
    for c in &mut chunks {
        c.digest ^= 1;
    }
    let why = refused(q.load_chunks(&chunks));
    assert_eq!(why, ConfigRefusal::DigestMismatch { computed: cfg.digest() });
    let mut chunks = config_chunks(&cfg).unwrap();
    chunks.remove(1);
    let why = refused(q.load_chunks(&chunks));
    assert!(matches!(why, ConfigRefusal::OutOfOrder { .. }), "{why:?}");
    q.load_config(&cfg).unwrap();
    assert_eq!(q.config_digest, cfg.digest());
    assert_ne!(cfg.digest(), built_in);
}

/// The run of `extra` over 60 s in QEMU and host-native agree within the tolerance below, τ
/// relative to the larger of its value and `floor` (N, N, N·m). Returns the number of samples
/// the firmware flagged `SATURATED`.
fn pil_agrees(name: &str, extra: &[&str], floor: [f64; 3]) -> usize {
    let d = tempfile::tempdir().unwrap();
    let (p, n) = (out(&d, "pil"), out(&d, "native"));
    let base = ["run", "--duration", "60", "--no-plots", "--out"];
    let args = |dir: &Path, qemu: bool| -> Vec<String> {
        let mut v: Vec<String> = base.iter().map(|s| s.to_string()).collect();
        v.push(dir.to_str().unwrap().into());
        if qemu {
            v.extend(["--transport".into(), "qemu".into()]);
        }
        v.extend(extra.iter().map(|s| s.to_string()));
        v
    };
    let run = |dir: &Path, qemu: bool| {
        let a = args(dir, qemu);
        ok(&a.iter().map(String::as_str).collect::<Vec<_>>());
    };
    run(&p, true);
    run(&n, false);
    assert_eq!(summary(&p)["controller_host"], "qemu");
    assert_eq!(summary(&p)["faults"], summary(&n)["faults"], "{name}");
    let vessel = &summary(&n)["vessel"];
    assert_eq!(vessel["name"], "T-U barge", "{name}");
    assert_eq!(vessel["redundancy_groups"][0]["thrusters"], serde_json::json!([1, 2]), "{name}");
    let read = |dir: &Path| -> Vec<Vec<f64>> {
        std::fs::read_to_string(dir.join("timeseries.csv"))
            .unwrap()
            .lines()
            .skip(1)
            .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
            .collect()
    };
    let (a, b) = (read(&p), read(&n));
    assert_eq!(a.len(), b.len(), "{name}");
    // Tolerance (f32 firmware against f64 host, both on the f32 wire): 1 mm in position, 1e-3°
    // in heading, 1e-4 relative in τ over 60 s. Measured (paper actuation): identical positions
    // at the CSV's 0.1 mm resolution, τ within 2e-6 relative; thrusters mode above.
    for (x, y) in a.iter().zip(&b) {
        assert!(
            (x[1] - y[1]).abs() <= 1e-3 && (x[2] - y[2]).abs() <= 1e-3,
            "{name}: t = {}: {x:?} vs {y:?}",
            x[0]
        );
        assert!((x[6] - y[6]).abs() <= 1e-3, "{name}: t = {}", x[0]);
        for (k, fl) in (22..25).zip(floor) {
            assert!(
                (x[k] - y[k]).abs() <= 1e-4 * y[k].abs().max(fl),
                "{name}: t = {} column {k}: {} vs {}",
                x[0],
                x[k],
                y[k]
            );
        }
    }
    let status = std::fs::read_to_string(p.join("timeseries.csv"))
        .unwrap()
        .lines()
        .next()
        .unwrap()
        .split(',')
        .position(|c| c == "status")
        .unwrap();
    a.iter().filter(|x| (x[status] as u32) & protocol::status::SATURATED != 0).count()
}

#[test]
fn campaign_table6_writes_one_summary_row_per_run_and_the_figures() {
    let d = tempfile::tempdir().unwrap();
    let o = out(&d, "t6");
    let text = ok(&[
        "campaign",
        "--preset",
        "table6",
        "--duration",
        "700",
        "--jobs",
        "2",
        "--out",
        o.to_str().unwrap(),
    ]);
    assert!(text.contains("10 runs"), "{text}");
    let csv = std::fs::read_to_string(o.join("summary.csv")).unwrap();
    let rows: Vec<&str> = csv.lines().skip(1).collect();
    assert_eq!(rows.len(), 10);
    assert!(
        rows.iter().filter(|r| r.contains(",entry-bow,")).count() == 5
            && rows.iter().filter(|r| r.contains(",entry-stern,")).count() == 5
    );
    for f in [
        "entry_max_offset.png",
        "entry_max_path_error.png",
        "entry_bow_path_error.png",
        "entry_stern_path_error.png",
    ] {
        assert_eq!(&std::fs::read(o.join(f)).unwrap()[1..4], b"PNG", "{f}");
    }
    assert!(o.join("runs/bow-obrc-b090/summary.json").is_file());
}

#[test]
fn realtime_runs_measure_latency_in_one_process_and_in_two() {
    let d = tempfile::tempdir().unwrap();
    for transport in ["inproc", "iceoryx2"] {
        let o = out(&d, transport);
        ok(&[
            "run",
            "--clock",
            "realtime",
            "--speedup",
            "50",
            "--transport",
            transport,
            "--duration",
            "20",
            "--no-plots",
            "--out",
            o.to_str().unwrap(),
        ]);
        let s = summary(&o);
        assert_eq!(s["clock"], "realtime");
        assert_eq!(s["steps"], 200, "{transport}");
        let rt = &s["realtime"];
        // How many of the 200 samples get answered depends on the scheduling race between the
        // plant's sampling and the controller's period (docs/PERFORMANCE.md): a sample superseded
        // before the controller runs is never answered. On a loaded machine half of them can
        // be (99 of 200 seen), so this checks that latency is measured, not how often.
        let answered = rt["latency"]["count"].as_u64().unwrap();
        assert!((20..=200).contains(&answered), "{transport}: {rt}");
        assert!(rt["latency"]["p50_us"].as_f64().unwrap() > 0.0);
        assert!(rt["controller_jitter"]["count"].as_u64().unwrap() >= 199, "{transport}: {rt}");
    }
}

/// With perfect links and the controller's periods 50 ms after the samples (25 ms of wall time
/// at ×2), every sample is answered, in one process and in two: no answer before the phase, the
/// median within 5 ms of it (tens of µs on an idle machine; the rest is room for a loaded one;
/// the tail is not asserted). The distribution, its histogram and the two timing figures are
/// written.
#[test]
fn a_controller_phase_answers_every_sample_in_one_process_and_in_two() {
    let d = tempfile::tempdir().unwrap();
    for transport in ["inproc", "iceoryx2"] {
        let o = out(&d, &format!("phase-{transport}"));
        let text = ok(&[
            "run",
            "--clock",
            "realtime",
            "--speedup",
            "2",
            "--controller-phase-ms",
            "50",
            "--transport",
            transport,
            "--duration",
            "10",
            "--out",
            o.to_str().unwrap(),
        ]);
        assert!(text.contains("answered        100 of 100 samples"), "{transport}: {text}");
        let rt = &summary(&o)["realtime"];
        assert_eq!(rt["controller_phase_ms"], 50.0);
        let l = &rt["latency"];
        assert_eq!((l["count"].as_u64(), l["unanswered"].as_u64()), (Some(100), Some(0)), "{rt}");
        let phase_us = 25_000.0;
        assert!(l["min_us"].as_f64().unwrap() >= phase_us, "{transport}: {l}");
        assert!(l["p50_us"].as_f64().unwrap() < phase_us + 5_000.0, "{transport}: {l}");
        let (p50, p90, p99, p999, max) = (
            l["p50_us"].as_f64().unwrap(),
            l["p90_us"].as_f64().unwrap(),
            l["p99_us"].as_f64().unwrap(),
            l["p999_us"].as_f64().unwrap(),
            l["max_us"].as_f64().unwrap(),
        );
        assert!(p50 <= p90 && p90 <= p99 && p99 <= p999 && p999 <= max, "{l}");
        let binned: u64 = l["histogram"]["bins"]
            .as_array()
            .unwrap()
            .iter()
            .map(|b| b["count"].as_u64().unwrap())
            .sum();
        assert_eq!(binned, 100);
        for f in ["latency_histogram.png", "period_jitter.png"] {
            assert_eq!(&std::fs::read(o.join(f)).unwrap()[1..4], b"PNG", "{transport}: {f}");
        }
    }
}

/// Real-time conditions the OS refuses (CPU 63 on this 2-CPU machine) are a warning and the run
/// goes on; what was granted is in `summary.json` (CPU 0 for the controller; SCHED_FIFO if the
/// OS grants it, said so either way); the request is recorded beside it.
#[test]
fn refused_realtime_conditions_warn_and_what_was_granted_is_reported() {
    let d = tempfile::tempdir().unwrap();
    let o = out(&d, "rt-conditions");
    let run = hil(&[
        "run",
        "--clock",
        "realtime",
        "--speedup",
        "10",
        "--duration",
        "2",
        "--no-plots",
        "--rt-priority",
        "10",
        "--mlockall",
        "--plant-cpu",
        "63",
        "--controller-cpu",
        "0",
        "--out",
        o.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(0), "{err}");
    assert!(err.contains("hil: warning: plant loop: CPUs [63] refused"), "{err}");
    let c = &summary(&o)["realtime"]["conditions"];
    assert_eq!(c["requested"]["plant_cpus"], serde_json::json!([63]), "{c}");
    assert_ne!(c["plant"]["cpus"], serde_json::json!([63]), "{c}");
    assert_eq!(c["controller"]["cpus"], serde_json::json!([0]), "{c}");
    assert!(c["warnings"][0].as_str().unwrap().contains("CPUs [63] refused"), "{c}");
    for side in ["plant", "controller"] {
        match c[side]["policy"].as_str().unwrap() {
            "SCHED_FIFO" => assert_eq!(c[side]["priority"], 10, "{c}"),
            "SCHED_OTHER" => assert!(err.contains("SCHED_FIFO priority 10 refused"), "{err}"),
            other => panic!("{side}: policy {other}"),
        }
        let locked = c[side]["memory_locked"].as_bool().unwrap();
        assert!(locked || err.contains("--mlockall refused"), "{c} {err}");
    }
    assert!(!c["kernel"].as_str().unwrap().is_empty(), "{c}");
    assert_eq!(c["load_average"].as_array().unwrap().len(), 3);
    let lockstep = hil(&["run", "--rt-priority", "10", "--duration", "1", "--no-plots"]);
    assert_eq!(lockstep.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&lockstep.stderr).contains("apply to `--clock realtime` only"));
}

/// A controller phase is refused in lockstep, where it would mean nothing.
#[test]
fn a_controller_phase_in_lockstep_is_refused() {
    let o = hil(&["run", "--controller-phase-ms", "5", "--duration", "10", "--no-plots"]);
    assert_eq!(o.status.code(), Some(2));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("applies to `--clock realtime` only"), "{e}");
    let o = hil(&["run", "--clock", "realtime", "--controller-phase-ms", "100", "--duration", "1"]);
    assert_eq!(o.status.code(), Some(2));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("timing.controller_phase_ms = 100: must be in [0, 100) ms"), "{e}");
}

/// `hil firmware perf` measures the built firmware (same QEMU requirement as the PIL test).
#[test]
fn firmware_perf_reports_size_and_instructions() {
    let root = common::root();
    if !qemu_and(&root.join("firmware/target/thumbv7em-none-eabihf/release/bench")) {
        return;
    }
    let p = hil_harness::studies::firmware_perf::measure(&root.join("firmware")).unwrap();
    assert!(p.flash_bytes < 128 * 1024 && p.static_ram_bytes < 32 * 1024, "{p:?}");
    // A step is thousands of instructions: far below would mean the bench measured nothing.
    assert!(p.obrc_instructions > 500.0 && p.pid_instructions > 500.0, "{p:?}");
    assert!(p.table().contains("| instructions per OBRC step |"));
    // The 20 µs OBRC budget at 168 MHz (docs/PERFORMANCE.md, the firmware table). QEMU's -icount counts instructions exactly,
    // independent of the host, so this is a deterministic check, not a timing.
    assert!(p.obrc_budget_met(), "{}", p.table());
}

/// The validation campaign end to end, shortened: every section of `results.md`, every figure,
/// one row per run, the delay sweep sorted into a margin, and the paper's OBRC on the thrusters
/// flagged as saturating while the PID and the tuned OBRC are not.
#[test]
fn validation_campaign_writes_results_and_figures() {
    let d = tempfile::tempdir().unwrap();
    let o = out(&d, "val");
    let args = [
        "campaign",
        "--preset",
        "validation",
        "--duration",
        "700",
        "--jobs",
        "2",
        "--out",
        o.to_str().unwrap(),
    ];
    // 142 runs: about two minutes on an idle 2-core machine, more beside the other tests.
    let child = spawn(&args);
    let run = finish_within(child, &args.join(" "), Duration::from_secs(900));
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let text = String::from_utf8_lossy(&run.stdout).into_owned();
    assert!(text.contains("142 runs") && text.contains("results.md"), "{text}");
    let md = std::fs::read_to_string(o.join("results.md")).unwrap();
    for section in [
        "## Table 4",
        "### OBRC against PID at Tp = 7 s",
        "## Paper trends",
        "## Table 6",
        "## Beyond the paper: the thrusters",
        "### One thruster lost",
        "### Delay margin",
        "## Topside limit exceedances",
    ] {
        assert!(md.contains(section), "{section} missing");
    }
    // Where it was written does not enter it, so a merge of shards into another folder writes
    // the same bytes.
    assert!(!md.contains(o.to_str().unwrap()), "results.md names its folder");
    for f in [
        "table4/polar_offset.png",
        "table4/offset_obrc_vs_pid.png",
        "table6/entry_bow_path_error.png",
        "thrusters/thr_max_offset.png",
        "thrusters/thr_loss_max_offset.png",
        "thrusters/thr_delay_margin.png",
        "thrusters/thr_offset_history.png",
    ] {
        assert_eq!(&std::fs::read(o.join(f)).unwrap()[1..4], b"PNG", "{f}");
    }
    let csv = std::fs::read_to_string(o.join("thrusters/summary.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 15 + 12 + 70);
    let row = |name: &str| -> Vec<String> {
        let line = csv.lines().find(|l| l.starts_with(&format!("{name},"))).unwrap();
        line.split(',').map(str::to_string).collect()
    };
    let head: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let col = |name: &str| head.iter().position(|h| *h == name).unwrap();
    let sat = col("saturated_fraction");
    let paper: f64 = row("thr-obrc-paper-b090")[sat].parse().unwrap();
    let pid: f64 = row("thr-pid-b090")[sat].parse().unwrap();
    let tuned: f64 = row("thr-obrc-tuned-b090")[sat].parse().unwrap();
    assert!(paper > 0.2 && pid < 0.01 && tuned < 0.01, "{paper} {pid} {tuned}");
    // The trips happen half-way through the shortened runs and name the thruster.
    assert!(row("loss-pid-t3")[col("faults")].contains("thruster-trip:3@650"));
    assert!(md.contains("| OBRC paper gains, τ direct |"), "{md}");
}

/// Sensor noise (`[sensors]`, `--position-noise-m`, `--heading-noise-deg`): in a head sea with
/// collinear wind and current nothing excites yaw, so perfect sensors report an exactly
/// constant heading and the controller's frozen-heading alarm trips on a healthy sensor; a
/// gyrocompass-like 0.02° of heading noise removes the false alarm. The noise shows in the
/// summary, changes the run, and is the same for the same seed; a bad level is refused by name.
#[test]
fn sensor_noise_removes_the_false_frozen_heading_alarm() {
    let d = tempfile::tempdir().unwrap();
    let run = |name: &str, extra: &[&str]| {
        let o = out(&d, name);
        let mut args = vec![
            "run",
            "--duration",
            "900",
            "--heading",
            "180",
            "--no-plots",
            "--out",
            o.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        ok(&args);
        summary(&o)
    };
    let perfect = run("perfect", &[]);
    assert!(alarms(&perfect).contains(&"HEADING_FROZEN".to_string()), "{perfect}");
    assert_eq!(perfect["sensors"]["heading_noise_deg"], 0.0);
    let noisy = ["--heading-noise-deg", "0.02", "--position-noise-m", "0.05"];
    let a = run("noisy", &noisy);
    let b = run("noisy-again", &noisy);
    assert!(!alarms(&a).contains(&"HEADING_FROZEN".to_string()), "{a}");
    assert_eq!(a["sensors"]["heading_noise_deg"], 0.02);
    assert_eq!(a["sensors"]["position_noise_m"], 0.05);
    assert_eq!(a["rms_offset_m"], b["rms_offset_m"], "same seed, same noise");
    assert_ne!(a["rms_offset_m"], perfect["rms_offset_m"]);
    let toml = d.path().join("bad.toml");
    std::fs::write(&toml, "[sensors]\nheading_noise_deg = -1.0\n").unwrap();
    let o = hil(&["run", "--scenario", toml.to_str().unwrap(), "--duration", "10"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("sensors.heading_noise_deg"), "{err}");
}
