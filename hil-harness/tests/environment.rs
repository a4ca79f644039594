//! The environment as a user sets it: one direction convention for wind, current and waves,
//! checked through the harness's scenario builder (`dp::setup::plant_config`) and the plant, not the
//! plant alone; the wind load against a hand calculation of the documented profile and areas;
//! and the time-domain mean wave drift against its spectral integral, closed loop.

#[allow(dead_code)]
mod common;

use common::root;

use hil_harness::dp::scenario::Scenario;
use hil_harness::dp::scenario::file::{EnvironmentFile, ScenarioFile};
use hil_harness::dp::setup;
use plant::HydroDatabase;
use plant::sim::Plant;

fn database() -> HydroDatabase {
    HydroDatabase::load(&root().join(hil_harness::dp::DEFAULT_DB)).unwrap()
}

/// The flags' layer of environment settings `e`.
fn env(e: EnvironmentFile) -> ScenarioFile {
    ScenarioFile { environment: Some(e), ..Default::default() }
}

fn plant_for(db: &HydroDatabase, o: &ScenarioFile) -> Plant {
    let s = Scenario::resolve(None, o).unwrap();
    let lc = db.loading_condition(s.preset.loading_name(&s.vessel).unwrap()).unwrap();
    let cfg = setup::plant_config(&s, db, lc).unwrap();
    Plant::new(db, &cfg).unwrap()
}

/// Body-frame (surge, sway) of a load → earth (north, east); the barge heads ψ₀ = 0 at rest, so
/// body x is north and body y east.
fn horizontal(f: [f64; 6]) -> [f64; 2] {
    [f[0], f[1]]
}

/// Degrees between two horizontal vectors.
fn angle_deg(a: [f64; 2], b: [f64; 2]) -> f64 {
    let dot = a[0] * b[0] + a[1] * b[1];
    let cross = a[0] * b[1] - a[1] * b[0];
    cross.atan2(dot).abs().to_degrees()
}

/// At every heading in steps of 15°, the mean wind, current and wave-drift forces on the barge
/// at rest each go the way the heading says: towards ψ₀ − β (the WAMIT convention, 90° from
/// starboard to port). A bluff box is not pushed exactly along the flow (its frontal and
/// lateral drag areas differ, and so do the drift coefficients in surge and sway), so the test
/// asks for what the convention fixes: each component of the force has the sign of the
/// propagation direction's (a component that vanishes with it stays below 1 % of the force),
/// and the force lies within 60° of the direction. With the sense of the wind or the current
/// reversed, every heading off 0° and 180° fails.
#[test]
fn wind_current_and_wave_drift_go_the_way_of_the_heading_at_every_heading() {
    let db = database();
    for step in 0..24 {
        let beta_deg = 15.0 * step as f64;
        let o = env(EnvironmentFile { heading_deg: Some(beta_deg), ..Default::default() });
        let p = plant_for(&db, &o);
        let chi = -beta_deg.to_radians();
        let dir = [chi.cos(), chi.sin()];
        let loads = [
            ("wind", horizontal(p.wind_load())),
            ("current", horizontal(p.current_load())),
            ("wave drift", horizontal(p.spectral_mean_drift())),
        ];
        for (name, f) in loads {
            let mag = f[0].hypot(f[1]);
            assert!(mag > 1e4, "β = {beta_deg}°: {name} load {mag} N");
            for i in 0..2 {
                if dir[i].abs() < 1e-9 {
                    assert!(
                        f[i].abs() < 0.01 * mag,
                        "β = {beta_deg}°: {name} has component {i} = {} of {mag} N",
                        f[i]
                    );
                } else {
                    assert!(
                        f[i] * dir[i] > 0.0,
                        "β = {beta_deg}°: {name} force ({:.0}, {:.0}) N against the direction \
                         towards ({:.3}, {:.3})",
                        f[0],
                        f[1],
                        dir[0],
                        dir[1]
                    );
                }
            }
            let a = angle_deg(f, dir);
            assert!(a < 60.0, "β = {beta_deg}°: {name} is {a:.1}° off the heading");
        }
    }
}

/// Wind and current headings of their own: the wind blows and the current sets where their
/// own heading says, whatever the waves do.
#[test]
fn wind_and_current_headings_of_their_own_are_used() {
    let db = database();
    let o = env(EnvironmentFile {
        heading_deg: Some(90.0),
        wind_heading_deg: Some(0.0),
        current_heading_deg: Some(180.0),
        ..Default::default()
    });
    let p = plant_for(&db, &o);
    let (w, c) = (p.wind_load(), p.current_load());
    // wind going the way the bow points pushes forward, current from ahead pushes aft
    assert!(w[0] > 1e4 && w[1].abs() < 1e-6 * w[0], "wind {w:?}");
    assert!(c[0] < -1e4 && c[1].abs() < 1e-6 * c[0].abs(), "current {c:?}");
    // the waves keep the scenario's heading: their drift pushes to port
    assert!(p.spectral_mean_drift()[1] < -1e5);
}

/// `∫ U(z)² dz` over `[z0, z1]` for `U = U10 (z/10)^α`, by composite Simpson (an independent
/// route to the plant's closed form), and `∫ z U(z)² dz`.
fn pressure_integrals(u10: f64, alpha: f64, z0: f64, z1: f64) -> (f64, f64) {
    let n = 2000;
    let h = (z1 - z0) / n as f64;
    let (mut i0, mut i1) = (0.0, 0.0);
    for k in 0..=n {
        let z = z0 + h * k as f64;
        let w = if k == 0 || k == n {
            1.0
        } else if k % 2 == 1 {
            4.0
        } else {
            2.0
        };
        let u2 = (u10 * (z / 10.0).powf(alpha)).powi(2);
        i0 += w * u2;
        i1 += w * z * u2;
    }
    (i0 * h / 3.0, i1 * h / 3.0)
}

/// The wind load of the standby scenario at β = 90° (beam) and 0° (following) equals a hand
/// calculation from the documented inputs (docs/MODEL.md §3.6, `plant::env::wind`): DNV-RP-C205's
/// power-law profile with α = 0.12; the topside 62 × 51 m from 25.54 to 55.54 m above the
/// water, 120 m from the stern; the hull freeboard 180 × 58 m from 0 to 4.3 m, centred 90 m
/// from the stern; C = 1.0; ρ_air = 1.226 kg/m³; the standby CoG 86.422 m from the stern and
/// 8.56 m above the water.
#[test]
fn wind_load_equals_the_hand_calculation_of_profile_and_areas() {
    let db = database();
    let (u10, alpha, rho) = (15.0, 0.12, 1.226);
    let (lcg, vcg) = (86.422, 8.56);
    let (top0, top1) = pressure_integrals(u10, alpha, 25.54, 55.54);
    let (hull0, hull1) = pressure_integrals(u10, alpha, 0.0, 4.3);
    // beam: the lateral areas; following: the frontal ones
    let fy = 0.5 * rho * (62.0 * top0 + 180.0 * hull0);
    let fx = 0.5 * rho * (51.0 * top0 + 58.0 * hull0);
    let yaw = 0.5 * rho * (62.0 * top0 * (120.0 - lcg) + 180.0 * hull0 * (90.0 - lcg));
    // roll: the lateral force at its centre of pressure, above the CoG, heels away from it
    let roll = 0.5 * rho * (62.0 * (top1 - vcg * top0) + 180.0 * (hull1 - vcg * hull0));

    let beam =
        plant_for(&db, &env(EnvironmentFile { heading_deg: Some(90.0), ..Default::default() }));
    let f = beam.wind_load();
    // towards port: −y in body axes; the yaw moment turns the bow to port; the roll to port
    let rel = |a: f64, b: f64| (a - b).abs() / b.abs();
    assert!(rel(-f[1], fy) < 0.01, "beam sway {} N, hand {fy} N", f[1]);
    assert!(rel(-f[5], yaw) < 0.01, "beam yaw {} N·m, hand {yaw} N·m", f[5]);
    assert!(rel(-f[3], roll) < 0.01, "beam roll {} N·m, hand {roll} N·m", f[3]);
    assert!(f[0].abs() < 1e-6 * fy, "beam surge {}", f[0]);

    let following =
        plant_for(&db, &env(EnvironmentFile { heading_deg: Some(0.0), ..Default::default() }));
    let f = following.wind_load();
    assert!(rel(f[0], fx) < 0.01, "following surge {} N, hand {fx} N", f[0]);
    assert!(f[1].abs() < 1e-6 * fx, "following sway {}", f[1]);
}

/// `hil ARGS --no-plots --out TMP` and the summary it wrote.
fn run_summary(args: &[&str]) -> serde_json::Value {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let out_s = out.to_str().unwrap();
    let mut all = args.to_vec();
    all.extend(["--no-plots", "--out", out_s]);
    common::ok(&all);
    common::summary(&out)
}

/// The standard error of the mean of `x` (equally spaced samples) by batch means: 20 batches,
/// each far longer than the slow drift's correlation time over a 3 h record.
fn batch_standard_error(x: &[f64]) -> f64 {
    let nb = 20;
    let len = x.len() / nb;
    let means: Vec<f64> =
        (0..nb).map(|b| x[b * len..(b + 1) * len].iter().sum::<f64>() / len as f64).collect();
    let m = means.iter().sum::<f64>() / nb as f64;
    let var = means.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (nb - 1) as f64;
    (var / nb as f64).sqrt()
}

/// The time-domain wave drift of a closed-loop standby run averages to the spectral integral
/// `∫ 2 S(ω) D(ω) dω` (`Σ a_k² D_k`) within the record's sampling error, for the PID and for
/// the paper's stiff OBRC alike; and the first-order wave load averages to nothing. The
/// sampling error is measured, not assumed: the batch-means standard error of the same sea's
/// drift on a barge held at the station for the same 3 h. (Evaluated at the barge's
/// instantaneous pose, the first-order load had a mean of −96 kN in sway under the OBRC, 27 %
/// of the drift, and −9 kN under the PID: the spurious second-order term that
/// `PlantConfig::wave_pose_lowpass_s` removes.)
#[test]
fn closed_loop_mean_wave_drift_equals_the_spectral_integral_for_both_laws() {
    let db = database();
    let o =
        env(EnvironmentFile { wind_ms: Some(0.0), current_ms: Some(0.0), ..Default::default() });
    let mut held = plant_for(&db, &o);
    let (eta0, nu0) = (held.eta(), held.nu());
    let init_s = 600.0;
    let steps = (11_400.0 / held.step_s()) as usize;
    let (mut drift, mut spectral) = (Vec::new(), 0.0);
    for k in 0..steps {
        held.step();
        held.set_state(eta0, nu0);
        if k as f64 * held.step_s() >= init_s && k % 20 == 0 {
            drift.push(held.wave_loads().1[1]);
            spectral = held.spectral_mean_drift()[1];
        }
    }
    let mean = drift.iter().sum::<f64>() / drift.len() as f64;
    let se = batch_standard_error(&drift);
    assert!(se > 0.0 && se < 0.05 * spectral.abs(), "standard error {se} N of {spectral} N");
    assert!(
        (mean - spectral).abs() < 4.0 * se,
        "held barge: mean drift {mean:.0} N, spectral {spectral:.0} N, standard error {se:.0} N"
    );

    for law in ["pid", "obrc"] {
        let s = run_summary(&["run", "--controller", law, "--wind", "0", "--current", "0"]);
        let m = &s["mean_loads"];
        let y = |k: &str| m[k][1].as_f64().unwrap();
        let (td, sp, f1) = (y("wave_drift"), y("wave_drift_spectral"), y("wave_first_order"));
        assert!(
            (td - sp).abs() < 4.0 * se,
            "{law}: mean drift {td:.0} N, spectral {sp:.0} N, standard error {se:.0} N"
        );
        assert!(
            f1.abs() < 0.02 * sp.abs(),
            "{law}: the first-order wave load averages to {f1:.0} N (drift {sp:.0} N)"
        );
        // and the controller balances what the plant applied: the waves are the only load
        assert!((sp - spectral).abs() < 0.01 * spectral.abs(), "{law}: {sp} vs {spectral}");
    }
}

/// Bad values are refused naming the field.
#[test]
fn bad_environment_values_are_refused_naming_the_field() {
    let bad = [
        (
            env(EnvironmentFile { wind_heading_deg: Some(f64::NAN), ..Default::default() }),
            "environment.wind_heading_deg",
        ),
        (
            env(EnvironmentFile { current_heading_deg: Some(f64::INFINITY), ..Default::default() }),
            "environment.current_heading_deg",
        ),
        (
            env(EnvironmentFile { wind_profile_exponent: Some(-0.1), ..Default::default() }),
            "environment.wind_profile_exponent",
        ),
    ];
    for (o, field) in bad {
        let e = Scenario::resolve(None, &o).unwrap_err().to_string();
        assert!(e.contains(field), "{e}");
    }
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("s.toml");
    std::fs::write(&f, "[environment]\nwind_profile_exponent = -1.0\n").unwrap();
    let e = Scenario::resolve(Some(&f), &ScenarioFile::default()).unwrap_err().to_string();
    assert!(e.contains("environment.wind_profile_exponent"), "{e}");
    let o = common::hil(&["run", "--wind-heading", "nan", "--duration", "700"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("wind_heading_deg"));
}
