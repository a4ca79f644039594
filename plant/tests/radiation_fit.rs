//! Radiation fit on the WAMIT tanker: R² of the fitted A and B, stability, and agreement of the
//! state-space and convolution forms in the time domain.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use nalgebra::Matrix6;
use plant::radiation::{FitOptions, KernelData, RadiationConvolution, fit_all};
use plant::wamit::{self, ImportOptions};
use std::path::Path;

/// Fit range for the tanker: WAMIT's run (no irregular-frequency removal, ILOWHI = 0) has
/// irregular-frequency glitches from 2.94 rad/s (A31 jumps by a third there while A13 does
/// not; B33 < 0 at 3.93 rad/s), so the data above 2.8 rad/s are not a radiation kernel.
const TANKER_FIT_MAX_RAD_S: f64 = 2.8;

const R2_STRICT: f64 = 0.9995;

fn tanker_opts() -> FitOptions {
    FitOptions { omega_max_rad_s: Some(TANKER_FIT_MAX_RAD_S), ..Default::default() }
}

fn tanker_kernel() -> KernelData {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/tanker/tanker");
    let db = wamit::import(&p, &ImportOptions::default()).unwrap();
    KernelData::from_db(&db, &Matrix6::identity())
}

#[test]
fn tanker_fit_meets_r2_and_is_stable() {
    let data = tanker_kernel();
    let fit = fit_all(&data, &tanker_opts()).unwrap();
    eprintln!("{}", fit.report());
    assert!(fit.couplings.len() >= 10);
    for c in &fit.couplings {
        assert!(c.poles.iter().all(|p| p.re < 0.0), "K{}{} unstable", c.i + 1, c.j + 1);
        assert!(
            c.meets_target,
            "K{}{}: order {} R2 A {} B {}",
            c.i + 1,
            c.j + 1,
            c.order,
            c.r2_a,
            c.r2_b
        );
    }
}

/// A band-limited velocity input: sum of sinusoids in 0.1..1.5 rad/s in every DOF.
fn input(t: f64) -> [f64; 6] {
    let mut nu = [0.0; 6];
    for (d, v) in nu.iter_mut().enumerate() {
        for k in 0..12 {
            let w = 0.1 + 0.12 * k as f64 + 0.013 * d as f64;
            let ph = 1.7 * (k * 7 + d * 3) as f64;
            let amp = if d < 3 { 0.1 } else { 0.002 };
            *v += amp * (w * t + ph).sin();
        }
    }
    nu
}

#[test]
fn state_space_matches_convolution_in_time_domain() {
    let data = tanker_kernel();
    // A stricter order selection than the default R² ≥ 0.99: local misfits of a few per cent
    // at R² = 0.99 show up directly in the time-domain comparison.
    let opts = FitOptions { r2_target: R2_STRICT, max_order: 16, ..tanker_opts() };
    let fit = fit_all(&data, &opts).unwrap();
    eprintln!("{}", fit.report());
    let ss = fit.state_space();
    let pairs: Vec<(usize, usize)> = fit.couplings.iter().map(|c| (c.i, c.j)).collect();
    let dt = 0.05;
    let mut conv =
        RadiationConvolution::new(&data.fit_range(&opts), &pairs, 150.0, dt, Some(4.0)).unwrap();
    let n = ss.n_states;
    let mut z = vec![0.0; n];
    let (mut k1, mut k2, mut k3, mut k4, mut tmp) =
        (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let mut mu = [0.0; 6];
    let steps = (900.0 / dt) as usize;
    let mut err2 = [0.0; 6];
    let mut ref2 = [0.0; 6];
    for s in 0..steps {
        let t = s as f64 * dt;
        let nu = input(t);
        let mu_conv = conv.push(&nu);
        ss.eval(&z, &nu, &mut k1, &mut mu);
        if t > 200.0 {
            for i in 0..6 {
                err2[i] += (mu[i] - mu_conv[i]).powi(2);
                ref2[i] += mu_conv[i].powi(2);
            }
        }
        // RK4 on the radiation states with the exact input at the stage times
        let mut dummy = [0.0; 6];
        for q in 0..n {
            tmp[q] = z[q] + 0.5 * dt * k1[q];
        }
        ss.eval(&tmp, &input(t + 0.5 * dt), &mut k2, &mut dummy);
        for q in 0..n {
            tmp[q] = z[q] + 0.5 * dt * k2[q];
        }
        ss.eval(&tmp, &input(t + 0.5 * dt), &mut k3, &mut dummy);
        for q in 0..n {
            tmp[q] = z[q] + dt * k3[q];
        }
        ss.eval(&tmp, &input(t + dt), &mut k4, &mut dummy);
        for q in 0..n {
            z[q] += dt / 6.0 * (k1[q] + 2.0 * k2[q] + 2.0 * k3[q] + k4[q]);
        }
    }
    for i in 0..6 {
        let rel = (err2[i] / ref2[i]).sqrt();
        eprintln!(
            "DOF {}: RMS difference state-space vs convolution = {:.3} %",
            i + 1,
            100.0 * rel
        );
    }
    for i in 0..6 {
        let rel = (err2[i] / ref2[i]).sqrt();
        assert!(rel < 0.02, "DOF {}: {rel}", i + 1);
    }
}

/// The shipped T-U barge database about the standby CoG, as the plant fits it.
fn tu_barge_kernel() -> KernelData {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/tu-barge/tu_barge.db.json");
    let db = plant::HydroDatabase::load(&p).unwrap();
    let lc = db.loading_condition("standby").unwrap();
    KernelData::from_db(&db, &plant::hydrodb::point_transform(&lc.cog()))
}

/// Largest diagonal damping per DOF of a fit, over its passivity grid (the scaling of
/// [`plant::radiation::Passivity`]).
fn diagonal_scale(fit: &plant::radiation::RadiationFit) -> [f64; 6] {
    let mut sc = [0.0f64; 6];
    for w in fit.passivity_grid(400) {
        let k = fit.response_matrix(w);
        for i in 0..6 {
            sc[i] = sc[i].max(k[(i, i)].re);
        }
    }
    sc
}

/// Passivity check on the shipped database. The data themselves (the symmetric part of B(ω),
/// scaled as the check scales the fit) are passive up to 1.5 rad/s and not at the flagged
/// frequency 1.65 rad/s (data/tu-barge/README.md); fitted to the database's end, through that
/// frequency, the fit is not passive and both the check and the fit report say so.
#[test]
fn tu_barge_passivity_check_flags_the_full_range_fit() {
    let data = tu_barge_kernel();
    let harness = FitOptions { omega_max_rad_s: Some(1.5), ..plant::sim::PLANT_FIT };
    let fit = fit_all(&data, &harness).unwrap();
    let sc = diagonal_scale(&fit);
    let mut worst_in_range = f64::INFINITY;
    let mut at_flagged = f64::INFINITY;
    for (w, b) in data.omega_rad_s.iter().zip(&data.damping) {
        let m = nalgebra::Matrix6::from_fn(|i, j| {
            0.5 * (b[(i, j)] + b[(j, i)]) / (sc[i].sqrt() * sc[j].sqrt())
        });
        let lam = m.symmetric_eigenvalues().min();
        if *w <= 1.5 {
            worst_in_range = worst_in_range.min(lam);
        }
        if (w - 1.65).abs() < 1e-3 {
            at_flagged = lam;
        }
    }
    eprintln!(
        "data: min scaled eigenvalue of B up to 1.5 rad/s {worst_in_range:.3e}, at 1.65 rad/s {at_flagged:.3e}"
    );
    assert!(worst_in_range > -1e-5, "{worst_in_range}");
    assert!(at_flagged < -0.1, "{at_flagged}");
    let full = FitOptions { omega_max_rad_s: None, ..plant::sim::PLANT_FIT };
    let fit_full = fit_all(&data, &full).unwrap();
    let q = fit_full.passivity(400);
    eprintln!("fit to the end ({:?}): {q:?}", fit_full.omega_range_rad_s);
    assert!(!q.passive && q.min_eigenvalue < -0.1, "{q:?}");
    assert!(fit_full.report().contains("NOT PASSIVE"), "{}", fit_full.report());
}

/// The fit the harness uses (`hil-harness/src/dp.rs`, RADIATION_FIT_OMEGA_MAX_RAD_S =
/// 1.5 rad/s, the plant's fit options) should be passive on the shipped database. It is not
/// yet: measured −0.096 (scaled) at 1.61 rad/s, just above its fitted range, where lightly
/// damped poles of the slot resonance (ζ ≈ 0.002 at 1.62 rad/s in K26/K62) are not matched by
/// the diagonal terms, and −2·10⁻³ at 0.39 rad/s inside it. Ignored until passivity is
/// enforced (issue 4); run with `--ignored` to see the numbers.
#[test]
#[ignore = "known: the 1.5 rad/s fit of the shipped database is not passive (issue 4)"]
fn tu_barge_harness_fit_is_passive() {
    let data = tu_barge_kernel();
    let harness = FitOptions { omega_max_rad_s: Some(1.5), ..plant::sim::PLANT_FIT };
    let fit = fit_all(&data, &harness).unwrap();
    for (a, b) in [(0.005, 0.05), (0.05, 1.5), (1.5, 1.7), (1.7, 3.0), (3.0, 15.0)] {
        let g: Vec<f64> = (0..200).map(|q| a + (b - a) * q as f64 / 199.0).collect();
        eprintln!("{a}..{b} rad/s: {:?}", fit.passivity_on(&g));
    }
    let p = fit.passivity(400);
    assert!(p.passive, "{p:?}");
}
