//! DP capability (`hil capability`, docs/CAPABILITY.md): the static balance against closed
//! forms, the symmetry and monotonicity of the T-U barge's Level 2, the plant's static mean
//! loads against a run's means, Level 3 against Level 2 on a short version, and the refusals.

// Test helpers outside #[test] functions may unwrap and panic too.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

#[allow(dead_code)]
mod common;

use controller::allocation::{Kind, Thruster};
use controller::capability::Capability;
use hil_harness::studies::capability::environment::{headings, weather};
use hil_harness::studies::capability::level2::{Level2Loads, scenario_in};
use hil_harness::studies::capability::{
    Condition, ConditionResult, analyse, limit_at, vessel_groups,
};
use plant::loads::{DragPart, drag_load};
use std::time::Duration;

fn db() -> plant::HydroDatabase {
    plant::HydroDatabase::load(&hil_harness::dp::default_db()).unwrap()
}

fn tu_thrusters(db: &plant::HydroDatabase) -> Vec<Thruster<f64>> {
    let lc = db.loading_condition("standby").unwrap();
    let lcg = hil_harness::dp::setup::lcg_from_stern_m(db, lc).unwrap();
    controller::default_layout(lcg, 0.0).iter().map(Thruster::from_config).collect()
}

fn azimuth(x: f64, y: f64, f: f64) -> Thruster<f64> {
    Thruster {
        x_m: x,
        y_m: y,
        max_thrust_n: f,
        weight: 1.0,
        kind: Kind::Azimuth { max_rate_radps: 0.1, arc: None },
    }
}

/// A layout symmetric fore–aft and port–starboard, four azimuths of 300 kN, under a beam wind
/// on one block centred on the CoG: the load is pure sway `½ ρ C_y A_L V²` (the plant's drag,
/// `plant::loads::drag_load`), the four thrusters push sideways together with no moment, so the
/// limiting wind is `√(4 F / (½ ρ C_y A_L))` in closed form.
#[test]
fn pure_sway_on_a_symmetric_layout_has_the_closed_form_limit() {
    let f = 300e3;
    let thr = [
        azimuth(-50.0, -10.0, f),
        azimuth(-50.0, 10.0, f),
        azimuth(50.0, -10.0, f),
        azimuth(50.0, 10.0, f),
    ];
    let part = DragPart {
        frontal_area_m2: 500.0,
        lateral_area_m2: 3000.0,
        cx: 1.0,
        cy: 0.9,
        x_from_cog_m: 0.0,
        z_from_cog_m: 0.0,
        speed_factor: 1.0,
    };
    let rho = 1.226;
    // from starboard (body direction 90°): pushed to port
    let load = |w: &hil_harness::studies::capability::environment::Weather| {
        let l = drag_load(&[part], rho, w.wind_ms, std::f64::consts::FRAC_PI_2);
        [l[0], l[1], l[5]]
    };
    let cap = Capability::<f64>::new(&thr);
    let avail = Condition::Intact.available(thr.len());
    let lim = limit_at(&cap, &thr, &avail, 90.0, 1.0, &load);
    let want = (4.0 * f / (0.5 * rho * 0.9 * 3000.0)).sqrt();
    println!("pure sway: limiting wind {:.4} m/s, closed form {want:.4} m/s", lim.limiting_wind_ms);
    assert!((lim.limiting_wind_ms - want).abs() < 0.1, "{lim:?} against {want}");
    // within the table (the limit is not its end)
    assert!(!lim.holds_all && want < 32.6);
    // one thruster lost: less than intact
    let lost = Condition::Thruster { thruster: 1 }.available(thr.len());
    let lim1 = limit_at(&cap, &thr, &lost, 90.0, 1.0, &load);
    assert!(lim1.limiting_wind_ms < lim.limiting_wind_ms);
}

fn level2(step: f64) -> (Vec<f64>, Vec<ConditionResult>) {
    let db = db();
    let thr = tu_thrusters(&db);
    let thetas = headings(step).unwrap();
    let loads =
        Level2Loads::new(&db, &hil_harness::dp::vessel::Vessel::tu_barge(), &thetas).unwrap();
    let conditions =
        Condition::all(thr.len(), &vessel_groups(&hil_harness::dp::vessel::Vessel::tu_barge()));
    let r = analyse(&thr, &conditions, &thetas, 1.0, &|k, w| loads.load(k, w));
    (thetas, r)
}

#[test]
fn level2_is_symmetric_and_a_failure_never_raises_it() {
    let (thetas, r) = level2(10.0);
    let intact = r.iter().find(|c| c.condition == Condition::Intact).unwrap();
    let mut worst = 0.0f64;
    for (k, &th) in thetas.iter().enumerate() {
        let mirror = thetas.iter().position(|&t| (t - (360.0 - th) % 360.0).abs() < 1e-9).unwrap();
        let (a, b) = (&intact.limits[k], &intact.limits[mirror]);
        let rel = (a.limiting_wind_ms - b.limiting_wind_ms).abs() / a.limiting_wind_ms.max(1e-9);
        worst = worst.max(rel);
        assert!(rel < 0.01, "{th}°: {} against {} m/s", a.limiting_wind_ms, b.limiting_wind_ms);
    }
    println!(
        "largest port/starboard difference of the intact limiting wind: {:.3} %",
        worst * 100.0
    );
    for c in &r {
        for (l, i) in c.limits.iter().zip(&intact.limits) {
            assert!(
                l.number_fraction <= i.number_fraction + 1e-9,
                "{} at {}°: {} above intact {}",
                c.condition.name(),
                l.heading_deg,
                l.number_fraction,
                i.number_fraction
            );
        }
    }
}

/// The static mean loads (`plant::sim::mean_loads`, through `Level2Loads`) against the means a
/// run records over its statistics window (`summary.json` `mean_loads`), at one heading: the
/// barge held by the controller moves a little, so a few per cent.
#[test]
fn static_loads_match_a_runs_mean_loads() {
    let db = db();
    let th = 60.0;
    let w = weather(5.0);
    let loads = Level2Loads::new(&db, &hil_harness::dp::vessel::Vessel::tu_barge(), &[th]).unwrap();
    let [wind, current, drift] = loads.parts(0, &w);
    let mut s = scenario_in(&w, th);
    s.init_s = 300.0;
    s.duration_s = 1500.0;
    let o = hil_harness::studies::run::RunOptions {
        scenario: s,
        db: hil_harness::dp::default_db(),
        out: None,
        record: None,
        output_every_s: 1.0,
        controller: hil_harness::studies::run::ControllerKind::Native,
        plots: false,
        link: hil_harness::studies::run::LinkKind::Inproc,
        clock: hil_harness::engine::clock::Clock::Lockstep,
        criterion: Default::default(),
    };
    let m = hil_harness::studies::run::run(&o).unwrap().summary.mean_loads;
    let check = |name: &str, stat: [f64; 3], run: Option<[f64; 3]>, tol: f64| {
        let run = run.unwrap();
        let scale = stat[0].hypot(stat[1]);
        println!("{name}: static {stat:.0?}, run mean {run:.0?}");
        for k in 0..2 {
            assert!(
                (stat[k] - run[k]).abs() <= tol * scale,
                "{name}[{k}]: {stat:?} against {run:?}"
            );
        }
    };
    check("wind", wind, m.wind, 0.02);
    check("current", current, m.current, 0.02);
    // the grid of periods against the run's own spectrum at the same Tp
    check("mean drift", drift, m.wave_drift_spectral, 0.03);
}

#[test]
fn bad_input_is_refused_naming_the_value() {
    let refused = |args: &[&str], needle: &str| {
        let o = common::hil(args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "hil {}: {err}", args.join(" "));
        assert!(!err.contains("panicked") && err.contains(needle), "{needle:?} not in {err}");
    };
    let out = std::env::temp_dir().join(format!("hil-cap-refusal-{}", std::process::id()));
    let out = out.to_str().unwrap();
    refused(&["capability", "--out", out, "--heading-step", "7"], "--heading-step 7");
    refused(&["capability", "--out", out, "--groups", "1+2,,5+6"], "an empty group");
    refused(&["capability", "--out", out, "--groups", "1+9"], "thruster 9");
    refused(&["capability", "--out", out, "--radius", "0"], "--radius 0");
    refused(&["capability", "--out", out, "--heading-limit", "-3"], "--heading-limit -3");
    refused(&["capability", "--out", out, "--level3-headings", "15"], "--level3-headings 15");
}

/// Runs `cmd` (a campaign: minutes on a loaded 2-core machine) under a watchdog of 30 min.
fn long(mut cmd: std::process::Command, what: &str) -> std::process::Output {
    use std::process::Stdio;
    let child = cmd.stdin(Stdio::null()).stdout(Stdio::piped()).stderr(Stdio::piped());
    common::finish_within(child.spawn().unwrap(), what, Duration::from_secs(1800))
}

/// Level 3 on a short version (200 s windows, two headings, two seeds, a tolerance of one
/// number), run whole and as three shards in separate processes (`tools/cluster/local_shards.sh`,
/// the index from `SLURM_ARRAY_TASK_ID`) and merged:
///
/// - dynamics only cost capability, so no Level 3 limit is above its Level 2 limit (the search
///   starts at the Level 2 limit and goes up when that holds, so one above would be found);
/// - the merge writes the same `capability.csv`, `capability.json` and plot as the whole run;
/// - a shard run again runs nothing (resumed from its records);
/// - a merge missing a case, or holding one twice, is refused naming it.
#[test]
fn level3_in_shards_merges_to_the_whole_run_and_is_not_above_level2() {
    let dir = tempfile::tempdir().unwrap();
    // `local_shards.sh capability` runs `hil capability --level3`: the others add it
    let opts =
        ["--level3-headings", "0,90", "--seeds", "2", "--duration", "200", "--tolerance", "1"];
    let whole = dir.path().join("whole");
    let mut cmd = std::process::Command::new(env!("CARGO_BIN_EXE_hil"));
    cmd.current_dir(common::root())
        .args(["capability", "--level3", "--out", whole.to_str().unwrap(), "--jobs", "2"])
        .args(opts);
    let o = long(cmd, "capability --level3");
    let said = String::from_utf8_lossy(&o.stdout).to_string();
    assert!(o.status.success(), "{said}{}", String::from_utf8_lossy(&o.stderr));
    println!("{said}");

    let csv = std::fs::read_to_string(whole.join("capability.csv")).unwrap();
    let head: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let col = |name: &str| head.iter().position(|h| *h == name).unwrap();
    let level3: Vec<Vec<&str>> =
        csv.lines().map(|l| l.split(',').collect::<Vec<_>>()).filter(|r| r[0] == "3").collect();
    assert_eq!(level3.len(), 4, "intact and worst-case failure at two headings:\n{csv}");
    for r in &level3 {
        let ratio: f64 = r[col("ratio_to_level2")].parse().unwrap();
        assert!(ratio > 0.0 && ratio <= 1.0 + 1e-9, "Level 3 above Level 2: {r:?}");
    }

    let sharded = dir.path().join("sharded");
    let mut cmd = std::process::Command::new(common::root().join("tools/cluster/local_shards.sh"));
    cmd.current_dir(common::root())
        .env("HIL", env!("CARGO_BIN_EXE_hil"))
        .args(["capability", "3", sharded.to_str().unwrap(), "--jobs", "1"])
        .args(opts);
    let o = long(cmd, "local_shards.sh capability");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    println!("{}", String::from_utf8_lossy(&o.stdout));
    for f in ["capability.csv", "capability.json", "capability_l2_l3.png"] {
        assert!(
            std::fs::read(whole.join(f)).unwrap() == std::fs::read(sharded.join(f)).unwrap(),
            "{f}: the merge of three shards differs from the whole run"
        );
    }

    let shard_dir = |m: usize| sharded.join(format!("shard-{m}-of-3"));
    let mut again =
        vec!["capability", "--level3", "--out", sharded.to_str().unwrap(), "--shard", "1/3"];
    again.extend(opts);
    let said = String::from_utf8_lossy(&common::hil(&again).stdout).to_string();
    assert!(said.contains(": 0 cases run,"), "a finished shard ran cases again: {said}");

    let merge = |dirs: &[std::path::PathBuf]| {
        let out = dir.path().join("merge-check");
        let mut a = vec!["capability".to_string(), "--level3".into(), "--out".into()];
        a.push(out.display().to_string());
        a.extend(opts.iter().map(|s| s.to_string()));
        a.push("--merge".into());
        a.extend(dirs.iter().map(|d| d.display().to_string()));
        let refs: Vec<&str> = a.iter().map(String::as_str).collect();
        common::hil(&refs)
    };
    let all: Vec<_> = (0..3).map(shard_dir).collect();
    // a record held twice
    let runs = shard_dir(0).join("runs");
    let case = std::fs::read_dir(&runs).unwrap().next().unwrap().unwrap().file_name();
    let twin = shard_dir(2).join("runs").join(&case);
    std::fs::create_dir_all(&twin).unwrap();
    std::fs::copy(runs.join(&case).join("case.json"), twin.join("case.json")).unwrap();
    let o = merge(&all);
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains(case.to_str().unwrap()), "the duplicate not named: {err}");
    // a record missing
    std::fs::remove_dir_all(&twin).unwrap();
    std::fs::remove_file(runs.join(&case).join("case.json")).unwrap();
    let o = merge(&all);
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains(case.to_str().unwrap()), "the missing case not named: {err}");
}
