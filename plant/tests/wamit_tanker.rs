//! The WAMIT reader and the frequency-domain solver against WAMIT's own answers (MSS tanker).

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use plant::hydro::freq::{ExtraTerms, rao_table};
use plant::hydro::wamit::{self, FLIP, ImportOptions, WamitConstants};
use std::path::{Path, PathBuf};

fn data(p: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data").join(p)
}

fn tanker_opts() -> ImportOptions {
    ImportOptions {
        constants: WamitConstants { g_mps2: 9.80665, ..Default::default() },
        ..Default::default()
    }
}

#[test]
fn tanker_rao_matches_wamit_dot4() {
    let db = wamit::import(&data("tanker/tanker"), &tanker_opts()).unwrap();
    let lc = &db.loading_conditions[0];
    let k = WamitConstants { g_mps2: 9.80665, ..Default::default() };
    let r4 = wamit::read_4(&data("tanker/tanker.4"), &k).unwrap();
    assert_eq!(db.headings_rad.len(), r4.headings_deg.len());
    let mut checked = 0;
    let mut worst_amp = 0.0f64;
    let mut worst_ph = 0.0f64;
    for (h, beta_deg) in r4.headings_deg.iter().enumerate() {
        let ours = rao_table(&db, lc, beta_deg.to_radians(), &ExtraTerms::default()).unwrap();
        for (p, per) in r4.periods_s.iter().enumerate() {
            let w = 2.0 * std::f64::consts::PI / per;
            let f = db.omega_rad_s.iter().position(|x| (x - w).abs() < 1e-9 * w).unwrap();
            for i in 0..6 {
                // Significance: ≥ 5 % of this DOF's largest amplitude anywhere in the table
                // (all periods and headings). Smaller values are cross-couplings near
                // cancellation, where WAMIT's 7-digit output dominates the comparison.
                let peak = r4.values.iter().flatten().map(|v| v[i].norm()).fold(0.0, f64::max);
                let theirs = r4.values[p][h][i];
                if peak == 0.0 || theirs.norm() < 0.05 * peak {
                    continue;
                }
                let mine = ours[f][i] * FLIP[i]; // back to WAMIT axes for the phase
                let amp_err = (mine.norm() - theirs.norm()).abs() / theirs.norm();
                let ph_err = (mine / theirs).arg().to_degrees().abs();
                worst_amp = worst_amp.max(amp_err);
                worst_ph = worst_ph.max(ph_err);
                assert!(
                    amp_err < 0.01 && ph_err < 3.0,
                    "β {beta_deg}° T {per} s DOF {}: ours {mine} WAMIT {theirs} (amp err {amp_err}, phase err {ph_err}°)",
                    i + 1
                );
                checked += 1;
            }
        }
    }
    eprintln!(
        "checked {checked} RAO values: worst amplitude error {worst_amp}, worst phase {worst_ph}°"
    );
    assert!(checked > 2500, "only {checked} values compared");
}

#[test]
fn semisub_imports() {
    let opts = ImportOptions {
        constants: WamitConstants { g_mps2: 9.81, ..Default::default() },
        ..Default::default()
    };
    let db = wamit::import(&data("semisub/semisub"), &opts).unwrap();
    assert_eq!(db.omega_rad_s.len(), 29);
    assert_eq!(db.headings_rad.len(), 19);
    let d = db.loading_conditions[0].mean_drift.as_ref().unwrap();
    assert_eq!(d.omega_rad_s.len(), 29);
}

#[test]
fn database_round_trip_and_conventions() {
    let db = wamit::import(&data("tanker/tanker"), &tanker_opts()).unwrap();
    let dir = std::env::temp_dir().join(format!("plant-db-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("tanker.json");
    db.save(&path).unwrap();
    let back = plant::HydroDatabase::load(&path).unwrap();
    assert_eq!(back, db);
    // Axes conversion: WAMIT's A15 at ω = ∞ (z-up) changes sign in z-down axes; A11 does not.
    // tanker.1 line "0.000000E+00     1     5  5.127263E+05"
    assert!((db.added_mass_inf[0][4] + 5.127263e5 * 1025.0).abs() < 1.0);
    assert!((db.added_mass_inf[0][0] - 1.589215e3 * 1025.0).abs() < 1.0);
    // CoG: WAMIT (3.93, 0, 2.5) z up → body (3.93, 0, −2.5)
    assert_eq!(db.loading_conditions[0].cog_m, [3.93, 0.0, -2.5]);
    // buoyancy + gravity recomputed = WAMIT's .hst (C44 = 9.214906E+05 ρ g)
    let c = db.restoring(&db.loading_conditions[0]);
    assert!((c[(3, 3)] - 9.214906e5 * 1025.0 * 9.80665).abs() < 1e-6 * c[(3, 3)]);
    // the stored buoyancy part of C44 is ρ g (I_wp + V z_B): larger by m g z_G
    let m = db.loading_conditions[0].mass_kg;
    assert!((db.hydrostatic_buoyancy[3][3] - (c[(3, 3)] + m * 9.80665 * 2.5)).abs() < 1.0);
    std::fs::remove_dir_all(&dir).ok();
}
