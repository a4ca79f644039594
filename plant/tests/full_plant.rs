//! The whole plant with every load on: determinism, finiteness, thruster faults at run time,
//! sensor/feedback messages, and the controller model.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use plant::env::waves::SeaState;
use plant::hydro::database::ReferencePoint;
use plant::hydro::radiation::FitOptions;
use plant::hydro::wamit::{self, ImportOptions};
use plant::loads::{FenderLayout, ThrusterFault, ThrusterSpec};
use plant::{Actuation, FlowConfig, HydroDatabase, LoadingCondition, Plant, PlantConfig, Waves};
use std::path::Path;

fn tanker() -> HydroDatabase {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/tanker/tanker");
    wamit::import(&p, &ImportOptions::default()).unwrap()
}

fn full_config(db: &HydroDatabase) -> PlantConfig {
    let lc = db.loading_conditions[0].clone();
    let beta = 135f64.to_radians();
    let mut c = PlantConfig::calm(lc);
    c.fit = FitOptions { omega_max_rad_s: Some(2.8), ..plant::sim::PLANT_FIT };
    c.waves = Waves::Irregular(SeaState::jonswap(2.0, 8.0, 1.4, beta, 120, 42));
    // collinear wind and current, going the way the waves go
    c.wind = FlowConfig::tu_barge_wind(15.0, beta, 123.0 + 33.4, 123.0, 8.56).unwrap();
    c.current = FlowConfig::tu_barge_current(1.0, beta, 123.0, 8.56);
    c.actuation = Actuation::Thrusters(ThrusterSpec::default_layout(123.0));
    c.fenders = Some(FenderLayout::paper_bow_entry(500.0, 0.0, 0.0, 86.422));
    c
}

#[test]
fn full_plant_is_deterministic_and_finite_with_faults() {
    let db = tanker();
    let cfg = full_config(&db);
    let run = || {
        let mut p = Plant::new(&db, &cfg).unwrap();
        let cmds = vec![(200e3, 0.0); 6];
        p.set_thruster_commands(&cmds).unwrap();
        for k in 0..4000 {
            if k == 1000 {
                p.set_thruster_fault(0, ThrusterFault::Trip).unwrap();
                p.set_thruster_fault(1, ThrusterFault::StuckAzimuth).unwrap();
                p.set_thruster_fault(2, ThrusterFault::Degraded(0.5)).unwrap();
                p.set_thruster_fault(3, ThrusterFault::Reversed).unwrap();
            }
            p.step();
        }
        p
    };
    let a = run();
    let b = run();
    assert_eq!(a.eta(), b.eta(), "same seed, same record");
    assert!(a.eta().iter().chain(a.nu().iter()).all(|v| v.is_finite()));
    assert_eq!(a.tick_us(), 4000 * 50_000);
    let th = a.thrusters();
    assert_eq!(th[0].thrust_n, 0.0);
    assert!(th[3].thrust_n < 0.0);
    assert!((th[2].thrust_n - 200e3).abs() < 1.0, "degraded to 300 kN still delivers 200 kN");
    // the surge thrust of the healthy thrusters moved the barge forward
    assert!(a.eta()[0] > 1.0, "{:?}", a.eta());
    let s = a.sensor_sample(7, 123);
    assert_eq!((s.seq, s.tick_us), (7, 123));
    assert!((s.north_m as f64 - a.eta()[0]).abs() < 1e-3);
    let fb = a.thruster_feedback(8, 124).unwrap();
    assert_eq!(fb.thrusters.len(), 6);
    assert_eq!(fb.thrusters[0].status, plant::protocol::ThrusterStatus::Tripped);
    // another seed gives another record
    let mut cfg2 = cfg.clone();
    cfg2.waves = Waves::Irregular(SeaState::jonswap(2.0, 8.0, 1.4, 135f64.to_radians(), 120, 43));
    let mut c = Plant::new(&db, &cfg2).unwrap();
    for _ in 0..400 {
        c.step();
    }
    let mut d = Plant::new(&db, &cfg).unwrap();
    for _ in 0..400 {
        d.step();
    }
    assert_ne!(c.eta(), d.eta());
}

#[test]
fn wrong_command_count_and_bad_step_rejected() {
    let db = tanker();
    let cfg = full_config(&db);
    let mut p = Plant::new(&db, &cfg).unwrap();
    assert!(p.set_thruster_commands(&[(0.0, 0.0)]).is_err());
    assert!(p.set_thruster_fault(9, ThrusterFault::Trip).is_err());
    let mut bad = cfg.clone();
    bad.h_s = 0.0;
    assert!(Plant::new(&db, &bad).is_err());
}

#[test]
fn paper_loading_condition_and_controller_model() {
    let mut db = tanker();
    db.reference = ReferencePoint {
        description: "test".into(),
        x_from_stern_m: Some(123.0),
        z_above_swl_m: 0.0,
    };
    let lc = LoadingCondition::paper_bow_entry(&db.reference).unwrap();
    assert_eq!(lc.mass_kg, 52_507e3);
    assert!((lc.cog_m[0] - (86.422 - 123.0)).abs() < 1e-9);
    assert!((lc.cog_m[2] + 8.56).abs() < 1e-9, "VCG above SWL is negative z (down)");
    assert!((lc.inertia_cog_kgm2[0][0] - 52_507e3 * 26.91f64.powi(2)).abs() < 1.0);
    let mut c = PlantConfig::calm(db.loading_conditions[0].clone());
    c.fit = FitOptions { omega_max_rad_s: Some(2.8), ..Default::default() };
    let p = Plant::new(&db, &c).unwrap();
    let m = p.controller_model();
    // surge mass = m + A∞11
    let a11 = db.added_mass_inf[0][0];
    assert!((m.mass[(0, 0)] - (db.loading_conditions[0].mass_kg + a11)).abs() < 1.0);
    assert!(m.damping[(0, 0)] > 0.0 && m.damping[(1, 1)] > 0.0 && m.damping[(2, 2)] > 0.0);
}

/// The default extrapolated stage loads against the exact three-stage evaluation
/// ([`plant::sim::WaveStages`]): the same full plant (waves with drift, wind, current,
/// thrusters) run 600 s both ways gives the same motions to a small fraction of their range.
#[test]
fn extrapolated_stage_loads_match_exact_stages() {
    let db = tanker();
    let mut cfg = full_config(&db);
    cfg.fenders = None;
    let run = |stages: plant::sim::WaveStages| {
        let mut c = cfg.clone();
        c.wave_stages = stages;
        let mut p = Plant::new(&db, &c).unwrap();
        p.set_thruster_commands(&[(100e3, 0.5); 6]).unwrap();
        let mut rec = Vec::new();
        for _ in 0..12_000 {
            p.step();
            rec.push(p.eta());
        }
        rec
    };
    let a = run(plant::sim::WaveStages::Exact);
    let b = run(plant::sim::WaveStages::Extrapolated);
    let mut worst: f64 = 0.0;
    for dof in 0..6 {
        let (lo, hi) = a
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), e| (l.min(e[dof]), h.max(e[dof])));
        let range = hi - lo;
        let diff = a.iter().zip(&b).map(|(x, y)| (x[dof] - y[dof]).abs()).fold(0.0, f64::max);
        eprintln!(
            "DOF {}: range {range:.4e}, max difference {diff:.3e} ({:.2e} of the range)",
            dof + 1,
            diff / range
        );
        worst = worst.max(diff / range);
    }
    assert!(worst <= 1e-3, "{worst}");
}

/// The chunked, vectorised sums of the step loads (`loads3`, `loads1`) against the straight
/// per-component sums of `WaveField::loads`: 50 components (whole chunks and a remainder), 3
/// (less than one chunk) and 120; the tanker's drift (surge, sway, yaw) and the same with heave
/// and roll drift added (more than three drift DOFs: the six-slot path).
#[test]
fn three_stage_wave_loads_equal_single_stage_loads() {
    let db = tanker();
    let lc3 = db.loading_conditions[0].clone();
    let mut lc5 = lc3.clone();
    let md = lc5.mean_drift.as_mut().unwrap();
    for (f, row) in md.coefficients.iter_mut().enumerate() {
        for (h, d) in row.iter_mut().enumerate() {
            d[2] = 1e4 * (1.0 + f as f64) * (h as f64 - 3.0);
            d[3] = -2e5 * (f as f64).sin();
        }
    }
    for lc in [&lc3, &lc5] {
        for n in [50, 3, 120] {
            let sea = SeaState::jonswap(2.0, 8.0, 1.4, 0.7, n, 3);
            let mut wf = plant::env::waves::WaveField::new(&db, lc, &sea, 0.0).unwrap();
            wf.set_step(0.05);
            wf.advance(0.05, 3.0);
            for beta in [0.3, -0.4, 2.5, 0.0] {
                let (mut a1, mut a2) = ([[0.0; 6]; 3], [[0.0; 6]; 3]);
                wf.loads3(beta, true, &mut a1, &mut a2);
                let (mut b1, mut b2) = ([0.0; 6], [0.0; 6]);
                wf.loads1(beta, true, &mut b1, &mut b2);
                assert_eq!((b1, b2), (a1[0], a2[0]), "loads1 = loads3 at the step start");
                for s in 0..3 {
                    let (mut f1, mut f2) = ([0.0; 6], [0.0; 6]);
                    wf.loads(s as u32, beta, &mut f1, &mut f2);
                    for i in 0..6 {
                        let (tol1, tol2) = (1e-9 * (1.0 + f1[i].abs()), 1e-9 * (1.0 + f2[i].abs()));
                        assert!((f1[i] - a1[s][i]).abs() <= tol1, "n {n} β {beta} F1[{i}]");
                        assert!((f2[i] - a2[s][i]).abs() <= tol2, "n {n} β {beta} F2[{i}]");
                    }
                    if lc.mean_drift.as_ref().unwrap().coefficients[0][0][2] != 0.0 {
                        assert!(f2[2] != 0.0 && f2[3] != 0.0, "the added drift DOFs are used");
                    }
                }
            }
        }
    }
}

/// `prepare_step` (the command-independent part of a step done ahead, while a two-process
/// lockstep plant waits for its controller) is only a reordering: everything the plant reports
/// between it and the step is what it reports without it, and the run is the same bit for bit.
/// The reference is the plain `step` of the same plant, with every load on (waves, drift, gusts).
#[test]
fn preparing_a_step_ahead_changes_nothing_the_plant_reports() {
    let db = tanker();
    let mut cfg = full_config(&db);
    cfg.wind_gusts = Some(plant::env::wind::GustConfig::npd(5));
    let reports = |p: &Plant| {
        let s = p.sensor_sample(0, p.tick_us());
        (
            p.eta(),
            p.nu(),
            p.wave_loads(),
            p.wind_speed_mps(),
            p.wind_load(),
            p.spectral_mean_drift(),
            p.wave_elevation(),
            (s.north_m, s.east_m, s.heading_rad, s.wind_speed_mps),
        )
    };
    let mut plain = Plant::new(&db, &cfg).unwrap();
    let mut ahead = Plant::new(&db, &cfg).unwrap();
    for k in 0..2000 {
        if k % 2 == 0 {
            ahead.prepare_step();
            // a second call does nothing more
            ahead.prepare_step();
        }
        assert_eq!(reports(&plain), reports(&ahead), "step {k}: reports differ");
        let cmds = vec![(150e3 + 100.0 * k as f64, 0.001 * k as f64); 6];
        plain.set_thruster_commands(&cmds).unwrap();
        ahead.set_thruster_commands(&cmds).unwrap();
        plain.step();
        ahead.step();
    }
    assert_eq!(reports(&plain), reports(&ahead));
    assert!(plain.wind_speed_mps() != 15.0, "the gusts are on");
}
