//! Settings `hil` cannot honour are refused, not ignored: exit code 2 and a message that names
//! the flag or field and what it accepts. Every child process runs under a watchdog.

// Test helpers outside #[test] functions may unwrap and panic too.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

#[allow(dead_code)]
mod common;

use common::hil;

/// Runs `args`, expects exit code 2 and every needle in stderr, and no panic.
fn refused(args: &[&str], needles: &[&str]) {
    let o = hil(args);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "hil {}: {err}", args.join(" "));
    assert!(!err.contains("panicked"), "hil {}: {err}", args.join(" "));
    for n in needles {
        assert!(err.contains(n), "hil {}: {n:?} not in\n{err}", args.join(" "));
    }
}

fn ok(args: &[&str]) -> String {
    let o = hil(args);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "hil {}: {err}", args.join(" "));
    String::from_utf8_lossy(&o.stdout).into_owned()
}

#[test]
fn told_on_a_fault_without_a_status_is_refused() {
    for kind in
        ["posref-jump:5", "heading-freeze", "controller-restart", "posref-dropout", "link-loss"]
    {
        let spec = format!("{kind}@5/told");
        let name = kind.split(':').next().unwrap();
        refused(
            &["run", "--duration", "10", "--fault", &spec],
            &[
                &format!("`/told` does not apply to `{name}`"),
                "thruster-trip, thruster-stuck, thruster-degraded, thruster-reversed",
            ],
        );
    }
}

#[test]
fn a_repeated_thruster_is_refused() {
    refused(
        &["run", "--actuation", "thrusters", "--duration", "10", "--fault", "thruster-trip:3+3@5"],
        &["thruster 3 is listed twice in `3+3`"],
    );
}

#[test]
fn a_fault_at_or_after_the_end_of_the_run_is_refused() {
    for (duration, spec) in [("600", "thruster-trip:3@700"), ("600", "heading-freeze@600")] {
        let start = spec.split('@').nth(1).unwrap();
        refused(
            &["run", "--actuation", "thrusters", "--duration", duration, "--fault", spec],
            &[
                &format!("fault `{spec}` starts at {start} s"),
                &format!("duration_s = {duration} s"),
            ],
        );
    }
    // The same in a scenario file.
    let d = tempfile::tempdir().unwrap();
    let f = d.path().join("late.toml");
    std::fs::write(&f, "duration_s = 100.0\nfaults = [\"posref-jump:5@150\"]\n").unwrap();
    refused(
        &["run", "--scenario", f.to_str().unwrap()],
        &["fault `posref-jump:5@150` starts at 150 s", "duration_s = 100 s"],
    );
}

#[test]
fn speedup_without_the_realtime_clock_is_refused() {
    let needles = ["--speedup 5 applies to `--clock realtime` only"];
    refused(&["run", "--speedup", "5", "--duration", "10"], &needles);
    refused(&["run", "--toy", "--speedup", "5"], &needles);
    refused(&["plant", "--speedup", "5", "--duration", "10", "--connect-timeout-s", "1"], &needles);
    refused(&["controller", "--toy", "--speedup", "5", "--connect-timeout-s", "1"], &needles);
    refused(
        &["run", "--toy", "--clock", "realtime", "--speedup", "-2"],
        &["--speedup -2 must be a finite number > 0"],
    );
}

#[test]
fn obrc_settings_with_the_pid_are_refused() {
    for (flag, value) in [
        ("--obrc-lambda", "0.01,0.01,0.008"),
        ("--obrc-rho1-max", "0.05"),
        ("--obrc-disturbance-gain", "1e-4,1e-4,4e-5"),
    ] {
        refused(
            &["run", "--controller", "pid", "--duration", "10", flag, value],
            &[&format!("{flag} sets the OBRC, but the controller is `pid`")],
        );
    }
    let d = tempfile::tempdir().unwrap();
    let f = d.path().join("pid.toml");
    std::fs::write(&f, "controller = \"pid\"\n[obrc]\nrho1_max_per_s = 0.05\n").unwrap();
    refused(
        &["run", "--scenario", f.to_str().unwrap(), "--duration", "10"],
        &["[obrc] table sets the OBRC, but the controller is `pid`"],
    );
}

#[test]
fn output_every_must_be_a_multiple_of_the_controller_period() {
    for every in ["0.15", "0.07", "0", "-1"] {
        refused(
            &["run", "--duration", "10", "--no-plots", "--output-every", every],
            &[
                &format!("--output-every {every}"),
                "whole multiple of the controller period 0.1 s (0.1, 0.2, 0.3, … s)",
            ],
        );
    }
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("run");
    ok(&[
        "run",
        "--duration",
        "3",
        "--no-plots",
        "--output-every",
        "0.3",
        "--out",
        out.to_str().unwrap(),
    ]);
    let csv = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    let t: Vec<f64> =
        csv.lines().skip(1).map(|l| l.split(',').next().unwrap().parse().unwrap()).collect();
    assert!(t.len() >= 2, "{csv}");
    assert!((t[1] - t[0] - 0.3).abs() < 1e-9, "rows every 0.3 s: {t:?}");
}

#[test]
fn negative_numbers_are_numbers_and_fail_as_range_errors() {
    for (flag, field) in [
        ("--hs", "environment.hs_m = -1"),
        ("--wind", "environment.wind_ms = -1"),
        ("--current", "environment.current_ms = -1"),
        ("--tp", "environment.tp_s = -1"),
        ("--duration", "duration_s = -1"),
        ("--sensor-delay-ms", "--sensor-delay-ms -1"),
        ("--command-delay-ms", "--command-delay-ms -1"),
        ("--jitter-ms", "--jitter-ms -1"),
        ("--drop", "drop_prob"),
        ("--obrc-rho1-max", "obrc.rho1_max_per_s = -1"),
        ("--position-noise-m", "position_noise_m"),
        ("--heading-noise-deg", "heading_noise_deg"),
        ("--seed", "`-1` is not a whole number"),
    ] {
        let mut args = vec!["run", flag, "-1"];
        if flag != "--duration" {
            args.extend(["--duration", "10"]);
        }
        let o = hil(&args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{flag} -1: {err}");
        assert!(!err.contains("unexpected argument"), "{flag} -1: {err}");
        assert!(err.contains(field), "{flag} -1: {field:?} not in {err}");
    }
    refused(
        &["run", "--duration", "10", "--obrc-lambda", "-1,1,1"],
        &["obrc.stiffness_weight = [-1.0, 1.0, 1.0]: must be finite and > 0"],
    );
    refused(
        &["campaign", "--preset", "table4", "--out", "/tmp/x", "--duration", "-5"],
        &["--duration -5: must be > 0 s"],
    );
    refused(
        &["hydro", "fit", "--db", "data/tu-barge/tu_barge.db.json", "--omega-max", "-1"],
        &["--omega-max -1: must be above the database's first frequency"],
    );
}

/// `--headings` is wcf's alone, and a campaign needs at least one seed.
#[test]
fn campaign_seeds_and_headings_are_refused_where_not_read() {
    refused(
        &["campaign", "--preset", "table4", "--out", "/tmp/x", "--headings", "90"],
        &["--headings is read only by `--preset wcf`"],
    );
    refused(
        &["campaign", "--preset", "table6", "--out", "/tmp/x", "--seeds", "0"],
        &["--seeds 0: a case needs at least one seed"],
    );
}

#[test]
fn a_negative_fault_time_says_so() {
    refused(
        &["run", "--duration", "10", "--fault", "thruster-trip:3@-5"],
        &["start time `-5` is negative"],
    );
}

/// The database goes to 2.0 rad/s but its roll damping turns negative (an irregular frequency)
/// above 1.6 rad/s: the fit stops there and the report says so rather than quietly.
#[test]
fn hydro_fit_warns_when_omega_max_is_not_reached() {
    let db = "data/tu-barge/tu_barge.db.json";
    let out = ok(&["hydro", "fit", "--db", db, "--omega-max", "2.0"]);
    assert!(out.contains("warning: --omega-max 2 rad/s not reached"), "{out}");
    assert!(out.contains("the limit is 1.6000 rad/s"), "{out}");
    let out = ok(&["hydro", "fit", "--db", db, "--omega-max", "1.2"]);
    assert!(!out.contains("warning"), "{out}");
    assert!(out.contains("fit range 0.0500..1.2000 rad/s"), "{out}");
}

#[test]
fn hydro_rao_has_no_csv_flag() {
    let db = "data/tu-barge/tu_barge.db.json";
    refused(&["hydro", "rao", "--db", db, "--heading", "90", "--csv"], &["--csv"]);
    let out = ok(&["hydro", "rao", "--db", db, "--heading", "-90"]);
    assert!(out.starts_with("period_s,omega_rad_s,"), "{out}");
}

/// `timing.x = 1` on line 1 defines the table `timing`, so toml rejects the `[timing]` header on
/// line 5 before any key is checked; the message names line 1 too, where the mistake is.
#[test]
fn a_table_defined_twice_names_the_first_line() {
    let d = tempfile::tempdir().unwrap();
    let f = d.path().join("twice.toml");
    std::fs::write(&f, "timing.plant_step = 3\n\n\n\n[timing]\nplant_step_us = 1000\n").unwrap();
    refused(
        &["run", "--toy", "--config", f.to_str().unwrap()],
        &["line 5, column 2: duplicate key", "`timing` is first defined at line 1"],
    );
    std::fs::write(&f, "environment.hs = 3\n\n\n\n[environment]\nhs_m = 1.0\n").unwrap();
    refused(
        &["run", "--scenario", f.to_str().unwrap()],
        &["line 5", "`environment` is first defined at line 1: `environment.hs = 3`"],
    );
}

/// A vessel file that cannot be used is refused before the run, naming the file and the item.
#[test]
fn a_bad_vessel_file_is_refused_naming_file_and_item() {
    let d = tempfile::tempdir().unwrap();
    let base = std::fs::read_to_string(common::root().join("vessels/tu-barge.toml")).unwrap();
    let write = |name: &str, text: &str| {
        let p = d.path().join(name);
        std::fs::write(&p, text).unwrap();
        p.to_str().unwrap().to_string()
    };
    let group = |g: &str| format!("{base}\n[[group]]\n{g}\n");
    let typo = base.replacen("lag_s = 2.0", "lag = 2.0", 1);
    let typo_line =
        format!("line {}", typo.lines().position(|l| l.starts_with("lag =")).unwrap() + 1);
    for (name, text, needles) in [
        (
            "empty.toml",
            group("name = \"D\"\nthrusters = []"),
            vec!["group \"D\": names no thruster"],
        ),
        (
            "range.toml",
            group("name = \"D\"\nthrusters = [9]"),
            vec!["group \"D\": thruster 9 does not exist (1 to 6)"],
        ),
        ("dup.toml", group("name = \"D\"\nthrusters = [4, 4]"), vec!["thruster 4 is listed twice"]),
        ("typo.toml", typo, vec!["unknown field `lag`", &typo_line]),
        (
            "arc.toml",
            base.replacen("lag_s = 2.0", "azimuth_range_deg = [10.0, 200.0]\nlag_s = 2.0", 1),
            vec!["thruster 1", "azimuth_range_deg = [10, 200]", "from <= 0 <= to"],
        ),
        (
            "arc_whole.toml",
            base.replacen("lag_s = 2.0", "azimuth_range_deg = [-180.0, 180.0]\nlag_s = 2.0", 1),
            vec!["thruster 1", "0 < to - from < 360"],
        ),
    ] {
        let path = write(name, &text);
        let mut want = needles.clone();
        want.push(&path);
        refused(&["run", "--duration", "10", "--vessel", &path], &want);
    }
    refused(
        &["run", "--duration", "10", "--vessel", "/nonexistent/v.toml"],
        &["cannot read vessel file /nonexistent/v.toml"],
    );
    let scen = write("s.toml", "vessel = \"range.toml\"\n");
    refused(&["run", "--duration", "10", "--scenario", &scen], &["range.toml", "thruster 9"]);
    refused(
        &[
            "run",
            "--actuation",
            "thrusters",
            "--duration",
            "10",
            "--fault",
            "thruster-trip:group-Z@5",
        ],
        &["no redundancy group `Z`", "groups: A, B, C"],
    );
}

/// A non-ELF or non-ARM `--firmware` is refused before QEMU starts, naming the file and what
/// QEMU needs (without the check, QEMU exits and the link reports "Connection reset by peer").
#[test]
fn a_firmware_that_is_not_an_arm_elf_is_refused() {
    let d = tempfile::tempdir().unwrap();
    let text = d.path().join("firmware.txt");
    std::fs::write(&text, "not a firmware\n").unwrap();
    let host = env!("CARGO_BIN_EXE_hil");
    for (file, why) in
        [(text.to_str().unwrap(), "not an ELF file"), (host, "an ELF for another machine (64-bit")]
    {
        refused(
            &["run", "--transport", "qemu", "--firmware", file, "--duration", "10"],
            &[&format!("--firmware {file}: {why}"), "boots a 32-bit ARM ELF executable"],
        );
    }
}

/// A told thruster fault raises its alarm: a degraded (or stuck) thruster that reports itself
/// so sets THRUSTER_DEGRADED; the same fault `/silent` does not.
#[test]
fn a_told_thruster_fault_raises_its_alarm() {
    let d = tempfile::tempdir().unwrap();
    for (fault, raised) in [
        ("thruster-degraded:4:0.3@100", true),
        ("thruster-degraded:4:0.3@100/silent", false),
        ("thruster-stuck:2@100/told", true),
    ] {
        let out = d.path().join(fault.replace([':', '@', '/'], "_"));
        let o = out.to_str().unwrap();
        ok(&[
            "run",
            "--duration",
            "120",
            "--controller",
            "pid",
            "--actuation",
            "thrusters",
            "--fault",
            fault,
            "--no-plots",
            "--out",
            o,
        ]);
        let s = common::summary(&out);
        let first = s["alarms"]
            .as_array()
            .unwrap()
            .iter()
            .find(|a| a["alarm"] == "THRUSTER_DEGRADED")
            .map(|a| a["first_t_s"].as_f64().unwrap());
        assert_eq!(first.is_some(), raised, "{fault}: {}", s["alarms"]);
        if let Some(t) = first {
            assert!((100.0..=100.5).contains(&t), "{fault}: raised at {t} s");
        }
    }
}

/// The link names from the two-process tests: unique per test and process.
fn link(name: &str) -> String {
    format!("refuse-{name}-{}", std::process::id())
}

/// Polls until `link`'s services exist (the first side has opened its end).
fn wait_for_link(link: &str) {
    let t0 = std::time::Instant::now();
    while !hil_harness::link::ipc::link_exists(link).unwrap() {
        assert!(t0.elapsed() < common::WATCHDOG, "watchdog: link {link} never opened");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
}

/// Plant and controller started with different scenarios: both are refused, and the message
/// names each setting that differs with both values, not only two digests.
#[test]
fn a_scenario_mismatch_names_the_settings_that_differ() {
    let l = link("mismatch");
    let c = common::spawn(&[
        "controller",
        "--link",
        &l,
        "--heading",
        "45",
        "--duration",
        "10",
        "--seed",
        "3",
        "--connect-timeout-s",
        "60",
    ]);
    wait_for_link(&l);
    let want = [
        "another scenario (",
        "environment.heading_deg: plant 90, controller 45",
        "seed: plant 1, controller 3",
    ];
    refused(
        &[
            "plant",
            "--link",
            &l,
            "--heading",
            "90",
            "--duration",
            "10",
            "--connect-timeout-s",
            "60",
        ],
        &want,
    );
    let o = common::finish(c, "controller");
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("the plant refused this controller"), "{err}");
    for n in want {
        assert!(err.contains(n), "{n:?} not in {err}");
    }
}

/// A second controller (or plant) on a link that has one is refused at once, naming the link,
/// and the first pair then runs as if it had not come.
#[test]
fn a_second_plant_or_controller_on_a_link_is_refused_at_once() {
    for (first, second) in [("controller", "plant"), ("plant", "controller")] {
        let l = link(first);
        let side = |role: &str| {
            vec![role.to_string(), "--link".into(), l.clone(), "--duration".into(), "10".into()]
        };
        let args = side(first);
        let a: Vec<&str> = args.iter().map(String::as_str).collect();
        let waiting = common::spawn(&a);
        wait_for_link(&l);
        let t0 = std::time::Instant::now();
        refused(
            &a,
            &[
                &format!("link `{l}` already has a {first} attached"),
                "a link takes one plant and one controller",
            ],
        );
        assert!(t0.elapsed() < std::time::Duration::from_secs(30), "refused at once");
        let args = side(second);
        let b: Vec<&str> = args.iter().map(String::as_str).collect();
        let o = common::hil(&b);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let o = common::finish(waiting, first);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
}
