//! The plant's slot heave damping in the frequency domain
//! (`plant::sim::viscous_damping_at_reference` as the extra damping of `freq::rao_table`),
//! checked against the single-DOF closed form at resonance: where `C33 = ω² (M + A33(ω))`,
//! `|ξ3| = |X3| / (ω (B33(ω) + B_slot))` with `B_slot = ζ · 2 √(C33 (M + A∞33))`.

use std::path::Path;

use plant::hydro::freq::{ExtraTerms, rao_table};
use plant::sim::{PlantConfig, viscous_damping_at_reference};
use plant::{HydroDatabase, LoadingCondition};

/// The T-U barge's database with every coupling removed (off-diagonal added mass, damping,
/// restoring; the CoG on the reference point's vertical, which leaves heave uncoupled) and
/// the heave restoring set so that heave resonates exactly at database frequency `f`.
fn heave_alone_resonant_at(f: usize) -> (HydroDatabase, LoadingCondition) {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/tu-barge/tu_barge.db.json");
    let mut db = HydroDatabase::load(&p).unwrap();
    let diag = |m: &mut [[f64; 6]; 6]| {
        for (i, row) in m.iter_mut().enumerate() {
            for (j, v) in row.iter_mut().enumerate() {
                if i != j {
                    *v = 0.0;
                }
            }
        }
    };
    db.added_mass.iter_mut().for_each(diag);
    db.damping.iter_mut().for_each(diag);
    diag(&mut db.added_mass_inf);
    diag(&mut db.hydrostatic_buoyancy);
    let mut lc = db.loading_condition("standby").unwrap().clone();
    lc.mass_matrix_as_given = None;
    lc.cog_m[0] = 0.0;
    lc.cog_m[1] = 0.0;
    lc.external_damping = [[0.0; 6]; 6];
    lc.external_stiffness = [[0.0; 6]; 6];
    let w = db.omega_rad_s[f];
    // the gravity part of the restoring has no heave term
    db.hydrostatic_buoyancy[2][2] = w * w * (lc.mass_kg + db.added_mass[f][2][2]);
    (db, lc)
}

#[test]
fn the_slot_damping_gives_the_single_dof_heave_rao_at_resonance() {
    let f = 20;
    let (db, lc) = heave_alone_resonant_at(f);
    let w = db.omega_rad_s[f];
    let beta = 90f64.to_radians();
    let x3 = db.excitation_at(f, beta)[2].norm();
    let c33 = db.hydrostatic_buoyancy[2][2];
    let m_inf = lc.mass_kg + db.added_mass_inf[2][2];
    let b_rad = db.damping[f][2][2];
    let mut amplitudes = Vec::new();
    for zeta in [0.0, 0.05, 0.10] {
        let mut cfg = PlantConfig::calm(lc.clone());
        cfg.damping.slot_heave_fraction_critical = zeta;
        let extra = ExtraTerms {
            damping: viscous_damping_at_reference(&db, &cfg).unwrap(),
            ..ExtraTerms::default()
        };
        let ours = rao_table(&db, &lc, beta, &extra).unwrap()[f][2].norm();
        let closed = x3 / (w * (b_rad + zeta * 2.0 * (c33 * m_inf).sqrt()));
        assert!(
            (ours - closed).abs() <= 1e-9 * closed,
            "ζ = {zeta}: heave RAO {ours} m/m against the closed form {closed} m/m"
        );
        amplitudes.push(ours);
    }
    // the damping adds: ζ = 0.10 takes the peak below ζ = 0.05, below ζ = 0
    assert!(amplitudes[2] < amplitudes[1] && amplitudes[1] < amplitudes[0], "{amplitudes:?}");
}
