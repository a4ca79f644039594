//! The plant as the harness configures it on the shipped database is stable on its own: a
//! perturbed barge in calm water with no control comes to rest over a standby run's length.
//! (Fitted to the database's full range, the radiation kernel is not passive and this fails:
//! the sway and roll grow by three orders of magnitude in 10,000 s.)

use plant::sim::{Plant, PlantConfig};

#[test]
fn perturbed_free_barge_comes_to_rest_over_three_hours() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let db = plant::HydroDatabase::load(&root.join(hil_harness::dp::DEFAULT_DB)).unwrap();
    for lc_name in ["standby", "stern"] {
        let lc = db.loading_condition(lc_name).unwrap().clone();
        let mut cfg = PlantConfig::calm(lc);
        cfg.fit.omega_max_rad_s = Some(hil_harness::dp::setup::RADIATION_FIT_OMEGA_MAX_RAD_S);
        let mut p = Plant::new(&db, &cfg).unwrap();
        let mut eta = p.eta();
        eta[3] = 1f64.to_radians();
        let mut nu = p.nu();
        nu[1] = 0.05;
        nu[5] = 0.001;
        p.set_state(eta, nu);
        let mut late_max = 0.0f64;
        for k in 0..(11_400.0 / cfg.h_s) as usize {
            p.step();
            if k as f64 * cfg.h_s > 6000.0 {
                let (e, v) = (p.eta(), p.nu());
                late_max = late_max.max(e[3].abs().to_degrees()).max(v[1].abs()).max(v[5].abs());
            }
        }
        assert!(
            late_max < 1e-4,
            "{lc_name}: after 6000 s the motion is still {late_max:e} (° or m/s)"
        );
    }
}
