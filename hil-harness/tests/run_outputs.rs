//! What `hil run` promises about its outputs: `--out` is checked before the simulation starts
//! (a file, a non-empty folder without `--force`), a reused folder keeps no earlier run's
//! figures, every summary carries a verdict by the position criterion, a loss of position is
//! flagged (and fails the command with `--fail-on-loss`), and the frames the links lost are
//! counted per direction and cause.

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
    for f in ["summary.json", "timeseries.csv", "offset.png", "thrust.png", "motions.png"] {
        assert!(dir.join(f).is_file(), "{f} missing");
    }
    let o = hil(&["run", "--duration", "100000", "--no-plots", "--out", out]);
    refused_before_the_run(&o, "the folder is not empty");
    std::fs::write(dir.join("notes.txt"), "mine").unwrap();
    ok(&["run", "--duration", "30", "--no-plots", "--force", "--out", out]);
    for f in ["offset.png", "thrust.png", "motions.png"] {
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
