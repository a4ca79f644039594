//! What `hil run` promises about its outputs: `--out` is checked before the simulation starts
//! (a file, a non-empty folder without `--force`), a reused folder keeps no earlier run's
//! figures, every summary carries a verdict by the position criterion, a loss of position is
//! flagged (and fails the command with `--fail-on-loss`), and the frames the links lost are
//! counted per direction and cause, and a run shorter than its initialisation reports its
//! start-up with a warning and is not judged.

// Test helpers outside #[test] functions may unwrap and panic too.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::process::Output;

#[allow(dead_code)]
mod common;
use common::{hil, ok, summary};

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

/// `hil run` notes a long run on stderr just before it starts the simulation: a refusal
/// without it came before.
const STARTING: &str = "hil: running";

fn refused_before_the_run(o: &Output, says: &str) {
    let e = text(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{}\n{e}", text(&o.stdout));
    assert!(e.contains(says), "{e}");
    assert!(!e.contains(STARTING), "the simulation started before the refusal: {e}");
}

#[test]
fn an_out_that_is_a_file_is_refused_before_the_run() {
    let d = tempfile::tempdir().unwrap();
    let file = d.path().join("results");
    std::fs::write(&file, "not a folder").unwrap();
    let o = hil(&["run", "--duration", "100000", "--out", file.to_str().unwrap()]);
    refused_before_the_run(&o, &format!("--out {}: is a file, not a folder", file.display()));
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "not a folder");
}

#[test]
fn a_used_folder_is_refused_without_force_and_cleared_of_old_outputs_with_it() {
    let d = tempfile::tempdir().unwrap();
    let dir = d.path().join("run");
    let out = dir.to_str().unwrap();
    ok(&["run", "--duration", "20", "--out", out]);
    for f in [
        "summary.json",
        "timeseries.csv",
        "offset.png",
        "thrust.png",
        "motions.png",
        "footprint.png",
        "spectra.png",
    ] {
        assert!(dir.join(f).is_file(), "{f} missing");
    }
    let o = hil(&["run", "--duration", "100000", "--no-plots", "--out", out]);
    refused_before_the_run(&o, "the folder is not empty");
    std::fs::write(dir.join("notes.txt"), "mine").unwrap();
    ok(&["run", "--duration", "30", "--no-plots", "--force", "--out", out]);
    for f in ["offset.png", "thrust.png", "motions.png", "footprint.png", "spectra.png"] {
        assert!(!dir.join(f).exists(), "the earlier run's {f} is left beside the new data");
    }
    assert_eq!(summary(&dir)["duration_s"], 30.0);
    assert_eq!(std::fs::read_to_string(dir.join("notes.txt")).unwrap(), "mine");
    // Nothing half-written is left: no temporary file beside the outputs.
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names, ["notes.txt", "summary.json", "timeseries.csv"]);
}

/// The thrusters case of the capability issue: the barge turns round and drifts away. Its
/// summary fails the verdict, flags the loss in `problems`, and `--fail-on-loss` exits with 3.
#[test]
fn a_run_that_loses_position_fails_its_verdict() {
    let d = tempfile::tempdir().unwrap();
    let dir = d.path().join("lost");
    let o = hil(&[
        "run",
        "--actuation",
        "thrusters",
        "--duration",
        "900",
        "--no-plots",
        "--fail-on-loss",
        "--out",
        dir.to_str().unwrap(),
    ]);
    let e = text(&o.stderr);
    assert_eq!(o.status.code(), Some(3), "{}\n{e}", text(&o.stdout));
    assert!(e.contains("the verdict failed (--fail-on-loss)"), "{e}");
    let s = summary(&dir);
    let max = s["max_offset_m"].as_f64().unwrap();
    assert!(max > 50.0, "the case no longer loses position ({max} m): the test proves nothing");
    assert_eq!(s["verdict"]["pass"], false);
    assert_eq!(s["verdict"]["criterion"]["radius_m"], 5.0);
    assert_eq!(s["verdict"]["criterion"]["heading_deg"], 3.0);
    let reason = s["verdict"]["reason"].as_str().unwrap();
    assert!(reason.contains(&format!("max offset {max:.2} m > 5 m")), "{reason}");
    let problems = s["problems"].as_array().unwrap();
    assert!(
        problems.iter().any(|p| p.as_str().unwrap().starts_with("loss of position")),
        "{problems:?}"
    );
    assert_eq!(s["completed"], true);
    assert!(s["stopped_at_s"].is_null());
}

/// A run that holds passes, also with `--fail-on-loss`; a tighter criterion than it held fails
/// it without failing the command (no `--fail-on-loss`).
#[test]
fn the_criterion_is_the_users() {
    let d = tempfile::tempdir().unwrap();
    let (held, tight) = (d.path().join("held"), d.path().join("tight"));
    let run = ["run", "--duration", "700", "--no-plots"];
    let mut a = run.to_vec();
    a.extend(["--fail-on-loss", "--out", held.to_str().unwrap()]);
    ok(&a);
    let s = summary(&held);
    assert_eq!(s["verdict"]["pass"], true, "{}", s["verdict"]);
    assert!(s["problems"].as_array().unwrap().is_empty());
    assert_eq!(s["statistics_from_s"], 600.0);
    assert!(s["warnings"].as_array().unwrap().is_empty(), "{}", s["warnings"]);
    let max = s["max_offset_m"].as_f64().unwrap();
    let radius = format!("{}", max / 2.0);
    let mut a = run.to_vec();
    a.extend(["--criterion-radius", &radius, "--out", tight.to_str().unwrap()]);
    ok(&a);
    let s = summary(&tight);
    assert_eq!(s["verdict"]["pass"], false);
    assert_eq!(s["verdict"]["criterion"]["radius_m"].as_f64().unwrap(), max / 2.0);
    let o = hil(&["run", "--criterion-heading", "-3", "--duration", "10"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o.stderr).contains("--criterion-heading -3: must be"), "{}", text(&o.stderr));
}

/// A run no longer than its initialisation (600 s) reports statistics over all of it and says
/// so on stdout and in `summary.json` (no statistics of zeros over no samples); its verdict is
/// not judged: a start-up transient is no loss of position.
#[test]
fn a_run_shorter_than_its_initialisation_reports_its_start_up_and_is_not_judged() {
    let d = tempfile::tempdir().unwrap();
    let dir = d.path().join("short");
    let out = ok(&["run", "--duration", "120", "--no-plots", "--out", dir.to_str().unwrap()]);
    assert!(out.contains("warning") && out.contains("duration_s = 120 s"), "{out}");
    let s = summary(&dir);
    assert_eq!(s["init_s"], 600.0);
    assert_eq!(s["statistics_from_s"], 0.0);
    let w = s["warnings"].as_array().unwrap();
    assert_eq!(w.len(), 1, "{w:?}");
    let w = w[0].as_str().unwrap();
    assert!(w.contains("duration_s = 120 s") && w.contains("init_s = 600 s"), "{w}");
    // One sample every 0.1 s from t = 0.
    let n = s["samples"].as_u64().unwrap();
    assert!((1199..=1201).contains(&n), "{n} samples over 120 s");
    assert!(s["max_offset_m"].as_f64().unwrap() > 0.0, "{}", s["max_offset_m"]);
    assert!(s["rms_heading_error_deg"].as_f64().unwrap() > 0.0);
    assert_eq!(s["verdict"]["pass"], false);
    let reason = s["verdict"]["reason"].as_str().unwrap();
    assert!(reason.contains("no settled window to judge"), "{reason}");
    assert!(s["problems"].as_array().unwrap().is_empty(), "{}", s["problems"]);
}

/// Frames lost to a link-loss fault and to bursts are counted, per named direction: 20 s of
/// link loss at one sensor sample per 0.1 s (paper actuation: no thruster feedback) is 200
/// messages the plant did not send.
#[test]
fn frames_lost_are_counted_per_direction_and_cause() {
    let d = tempfile::tempdir().unwrap();
    let (ll, burst) = (d.path().join("ll"), d.path().join("burst"));
    let o = hil(&[
        "run",
        "--duration",
        "660",
        "--fault",
        "link-loss@630-650",
        "--no-plots",
        "--out",
        ll.to_str().unwrap(),
    ]);
    assert!(o.status.code().is_some(), "{}", text(&o.stderr));
    let f = &summary(&ll)["frames_dropped"];
    let down = &f["plant_to_controller"];
    assert_eq!(down["link_loss"], 200, "{f}");
    assert_eq!(down["random"], 0, "{f}");
    let up = &f["controller_to_plant"];
    assert!(up["link_loss"].as_u64().unwrap() > 0, "{f}");
    assert_eq!(up["total"], up["link_loss"], "{f}");
    let toml = d.path().join("burst.toml");
    std::fs::write(&toml, "[link.sensor]\nburst_start_prob = 0.01\nburst_mean_len_frames = 5.0\n")
        .unwrap();
    ok(&[
        "run",
        "--scenario",
        toml.to_str().unwrap(),
        "--duration",
        "100",
        "--no-plots",
        "--out",
        burst.to_str().unwrap(),
    ]);
    let down = &summary(&burst)["frames_dropped"]["plant_to_controller"];
    let n = down["burst"].as_u64().unwrap();
    assert!(n > 0, "{down}");
    assert_eq!(down["total"].as_u64().unwrap(), n + down["random"].as_u64().unwrap(), "{down}");
}

/// FNV-1a (64 bit) as its authors publish it, written here apart from the code under test.
fn fnv1a64(bytes: &[u8]) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h = (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("{h:016x}")
}

#[test]
fn a_summary_records_every_setting_the_build_and_the_data_it_read() {
    let d = tempfile::tempdir().unwrap();
    let dir = d.path().join("run");
    let vessel = "vessels/tu-barge.toml";
    ok(&[
        "run",
        "--duration",
        "20",
        "--no-plots",
        "--heading",
        "45",
        "--seed",
        "3",
        "--jitter-ms",
        "4",
        "--vessel",
        vessel,
        "--out",
        dir.to_str().unwrap(),
    ]);
    let s = summary(&dir);
    let sc = &s["scenario"];
    assert_eq!(sc["environment"]["heading_deg"], 45.0);
    assert_eq!(sc["seed"], 3);
    assert_eq!(sc["link"]["sensor"]["jitter_us"], 4000);
    assert_eq!(sc["link"]["command"]["jitter_us"], 4000);
    // Settings the flat fields never showed.
    for key in ["gamma", "wave_components"] {
        assert!(sc["environment"][key].is_number(), "environment.{key} missing: {sc}");
    }
    assert!(sc["estimator"].is_string() && sc["timing"]["plant_step_s"].is_number(), "{sc}");
    let p = &s["provenance"];
    let db = common::root().join(p["database"]["path"].as_str().unwrap());
    let bytes = std::fs::read(&db).unwrap();
    assert_eq!(p["database"]["fnv1a64"], fnv1a64(&bytes).as_str());
    assert_eq!(p["database"]["bytes"], bytes.len());
    let v = std::fs::read(common::root().join(vessel)).unwrap();
    assert_eq!(p["vessel_file"]["fnv1a64"], fnv1a64(&v).as_str());
    let exe = std::fs::metadata(env!("CARGO_BIN_EXE_hil")).unwrap().len();
    let id = p["build"]["executable"].as_str().unwrap();
    assert!(id.ends_with(&format!("-{exe}")), "{id} is not the hil binary of {exe} bytes");
    assert!(!p["build"]["git"].as_str().unwrap().is_empty());
    assert!(p["host"]["cpus"].as_u64().unwrap() >= 1);
}

#[test]
fn every_column_and_bit_a_run_writes_is_documented() {
    let doc = std::fs::read_to_string(common::root().join("docs/RUN_OUTPUTS.md")).unwrap();
    let d = tempfile::tempdir().unwrap();
    let dir = d.path().join("run");
    // The thrusters and the consequence analysis add their per-thruster and per-group columns.
    ok(&[
        "run",
        "--duration",
        "5",
        "--no-plots",
        "--actuation",
        "thrusters",
        "--out",
        dir.to_str().unwrap(),
    ]);
    let csv = std::fs::read_to_string(dir.join("timeseries.csv")).unwrap();
    let head = csv.lines().next().unwrap();
    let columns: Vec<&str> = head.split(',').collect();
    assert!(
        columns.iter().any(|c| c.starts_with("t6_"))
            && columns.iter().any(|c| c.starts_with("g3_"))
    );
    for c in columns {
        // Numbered columns are documented with K for the number.
        let generic: String = match c.split_once('_') {
            Some((k, rest)) if k.len() > 1 && k[1..].chars().all(|x| x.is_ascii_digit()) => {
                format!("{}K_{rest}", &k[..1])
            }
            _ => c.to_string(),
        };
        assert!(
            doc.contains(&format!("`{generic}`")),
            "column {c} (`{generic}`) not in docs/RUN_OUTPUTS.md"
        );
    }
    for bit in 0..32 {
        for (word, name) in [
            ("status", protocol::status::name(1 << bit)),
            ("alarms", protocol::alarm::name(1 << bit)),
        ] {
            if name != "UNKNOWN" {
                assert!(
                    doc.contains(&format!("| {bit} | `{name}` |")),
                    "{word} bit {bit} {name} not in docs/RUN_OUTPUTS.md"
                );
            }
        }
    }
}
