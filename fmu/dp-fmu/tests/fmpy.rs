//! The two FMUs under FMPy, an FMI 3.0 master that is not ours: its validation, the coupled
//! pair against `hil run`, two instances in one process, and invalid inputs (docs/FMI.md).
//!
//! FMPy is found at `DP_HIL_FMPY_PYTHON` (a Python with `fmpy` installed), else at
//! `target/fmpy-venv/bin/python` (where `.ci/run` installs it). Without it each test prints a
//! NOT RUN line and passes, unless `DP_HIL_REQUIRE_FMPY` is set (as `.ci/run` sets it), when a
//! missing FMPy is a failure.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

use dp_fmu::bundle;
use hil_harness::dp::controller_side::{DpController, restart_times};
use hil_harness::dp::plant_side::DpPlant;
use hil_harness::dp::scenario::{Actuation, Preset, Scenario};
use hil_harness::engine::lockstep::run_lockstep;

/// The Python with FMPy, or `None` (after saying so) when there is none and none is required.
fn python() -> Option<PathBuf> {
    let py = std::env::var_os("DP_HIL_FMPY_PYTHON")
        .map_or_else(|| bundle::target_dir().join("fmpy-venv/bin/python"), PathBuf::from);
    let has_fmpy =
        Command::new(&py).args(["-c", "import fmpy"]).output().is_ok_and(|o| o.status.success());
    if has_fmpy {
        return Some(py);
    }
    assert!(
        std::env::var_os("DP_HIL_REQUIRE_FMPY").is_none(),
        "DP_HIL_REQUIRE_FMPY is set but {} has no fmpy",
        py.display()
    );
    eprintln!("NOT RUN: no FMPy at {} (set DP_HIL_FMPY_PYTHON)", py.display());
    None
}

/// The two `.fmu` files, written once for all the tests of this binary.
fn fmus() -> &'static (PathBuf, PathBuf) {
    static FMUS: OnceLock<(PathBuf, PathBuf)> = OnceLock::new();
    FMUS.get_or_init(|| {
        let dir = bundle::target_dir().join("fmu-test");
        let files = bundle::build_all(&dir).expect("bundle the FMUs");
        (files[0].clone(), files[1].clone())
    })
}

fn tool(name: &str) -> PathBuf {
    bundle::workspace_root().join("tools/fmi").join(name)
}

/// Runs a Python script; returns its standard output, failing with both streams if it fails.
fn run_py(py: &Path, args: &[&std::ffi::OsStr]) -> String {
    let o = Command::new(py).args(args).output().expect("start python");
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{args:?} failed ({}):\n{out}\n{err}", o.status);
    out
}

#[test]
fn fmpy_validation_finds_no_problem_in_either_fmu() {
    let Some(py) = python() else { return };
    let (plant, ctrl) = fmus();
    let out = run_py(
        &py,
        &[tool("checks.py").as_os_str(), "validate".as_ref(), plant.as_os_str(), ctrl.as_os_str()],
    );
    println!("{out}");
    assert_eq!(out.matches(": 0 problems").count(), 2, "{out}");
}

/// `hil run --preset standby --duration DURATION --seed SEED [--actuation thrusters]` in
/// lockstep over the in-process link (the code `hil run` runs: `studies::run::run`'s sides,
/// loop configuration and loop), recording the true position and heading every 0.1 s.
fn hil_run(actuation: Actuation, duration_s: f64, seed: u64) -> Vec<[f64; 4]> {
    let mut s = Scenario::preset(Preset::Standby);
    s.actuation = actuation;
    s.duration_s = duration_s;
    s.seed = seed;
    let db = plant::HydroDatabase::load(&hil_harness::dp::default_db()).unwrap();
    let (mut plant, ccfg) = DpPlant::new(&db, &s, s.controller_period_us()).unwrap();
    let mut ctl = DpController::new(ccfg, restart_times(&s)).unwrap();
    let cfg = hil_harness::studies::run::loop_config(&s);
    let (mut pe, mut ce) = hil_harness::link::inproc_pair();
    run_lockstep::<Vec<u8>>(&mut plant, &mut ctl, &mut pe, &mut ce, &cfg, None).unwrap();
    plant.samples.iter().map(|x| [x.t_s, x.eta[0], x.eta[1], x.eta[5]]).collect()
}

/// The same scenario through the two FMUs coupled by tools/fmi/couple.py at communication step
/// `h_s`, keeping the rows at hil run's sample times (every 0.1 s).
fn coupled(py: &Path, actuation: i32, h_s: f64, jacobi: bool) -> Vec<[f64; 4]> {
    let (duration_s, seed) = (600.0, 1);
    let (plant, ctrl) = fmus();
    let csv = bundle::target_dir().join(format!("fmu-test/coupled-{actuation}-{h_s}-{jacobi}.csv"));
    let (d, sd, act) = (duration_s.to_string(), seed.to_string(), actuation.to_string());
    let h = h_s.to_string();
    let script = tool("couple.py");
    let mut args: Vec<&std::ffi::OsStr> = vec![
        script.as_os_str(),
        "--plant".as_ref(),
        plant.as_os_str(),
        "--controller".as_ref(),
        ctrl.as_os_str(),
        "--duration".as_ref(),
        d.as_ref(),
        "--seed".as_ref(),
        sd.as_ref(),
        "--actuation".as_ref(),
        act.as_ref(),
        "--step".as_ref(),
        h.as_ref(),
        "--out".as_ref(),
        csv.as_os_str(),
    ];
    if jacobi {
        args.push("--jacobi".as_ref());
    }
    run_py(py, &args);
    let text = std::fs::read_to_string(&csv).unwrap();
    text.lines()
        .skip(1)
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
            [v[0], v[1], v[2], v[3]]
        })
        .step_by((0.1 / h_s).round() as usize)
        .collect()
}

/// Compares the two runs sample by sample; returns the largest difference of north, east and
/// heading relative to the largest magnitude each reaches, and whether every value is the same
/// double.
fn agreement(hil: &[[f64; 4]], fmu: &[[f64; 4]]) -> (f64, bool) {
    assert!(hil.len() >= 6000 && fmu.len() > hil.len(), "{} against {}", hil.len(), fmu.len());
    let mut worst = 0.0f64;
    let mut identical = true;
    for j in 1..4 {
        let scale = hil.iter().map(|r| r[j].abs()).fold(0.0, f64::max);
        assert!(scale > 0.0, "column {j} never moves: the comparison would prove nothing");
        for (k, (a, b)) in hil.iter().zip(fmu).enumerate() {
            assert!((a[0] - b[0]).abs() < 1e-9, "sample {k}: t = {} against {}", a[0], b[0]);
            identical &= a[j].to_bits() == b[j].to_bits();
            worst = worst.max((a[j] - b[j]).abs() / scale);
        }
    }
    (worst, identical)
}

/// The coupled FMUs give `hil run`'s 600 s standby run bit for bit, with the τ actuation of the
/// preset and with the thrusters, at the controller's period and at the plant's step.
#[test]
fn coupled_fmus_reproduce_hil_run_bit_for_bit() {
    let Some(py) = python() else { return };
    let cases =
        [(Actuation::Paper, 0, 0.1), (Actuation::Thrusters, 1, 0.1), (Actuation::Paper, 0, 0.05)];
    for (actuation, code, h_s) in cases {
        let hil = hil_run(actuation, 600.0, 1);
        let fmu = coupled(&py, code, h_s, false);
        let (worst, identical) = agreement(&hil, &fmu);
        println!(
            "actuation {code}, h = {h_s} s: {} samples over 600 s, largest difference relative \
             to the largest value {worst:e}, bit for bit {identical}",
            hil.len()
        );
        assert!(identical, "actuation {code}: largest relative difference {worst:e}");
    }
}

/// The comparison above tells the orders apart: a Jacobi master, whose plant steps under the
/// command of the previous point, is not `hil run`'s run.
#[test]
fn a_jacobi_master_is_not_hil_run() {
    let Some(py) = python() else { return };
    let hil = hil_run(Actuation::Paper, 600.0, 1);
    let (worst, identical) = agreement(&hil, &coupled(&py, 0, 0.1, true));
    println!("Jacobi master, actuation 0, h = 0.1 s: largest relative difference {worst:e}");
    assert!(!identical && worst > 0.0);
}

#[test]
fn two_plant_instances_in_one_process_are_independent() {
    let Some(py) = python() else { return };
    let out = run_py(
        &py,
        &[tool("checks.py").as_os_str(), "two-instances".as_ref(), fmus().0.as_os_str()],
    );
    println!("{out}");
    assert!(out.contains("PASS"), "{out}");
}

#[test]
fn invalid_inputs_are_errors_that_name_the_variable() {
    let Some(py) = python() else { return };
    let (plant, ctrl) = fmus();
    let out = run_py(
        &py,
        &[
            tool("checks.py").as_os_str(),
            "bad-inputs".as_ref(),
            plant.as_os_str(),
            ctrl.as_os_str(),
        ],
    );
    println!("{out}");
    assert_eq!(out.matches("fmi3Error True, message names").count(), 9, "{out}");
    assert!(!out.contains("False"), "{out}");
}

#[test]
fn the_fault_switches_act() {
    let Some(py) = python() else { return };
    let out =
        run_py(&py, &[tool("checks.py").as_os_str(), "faults".as_ref(), fmus().0.as_os_str()]);
    println!("{out}");
    assert!(out.contains("PASS") && !out.contains(": False"), "{out}");
}
