//! Radiation fit on the WAMIT tanker: R² of the fitted A and B, stability, and agreement of the
//! state-space and convolution forms in the time domain.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use nalgebra::Complex;
use nalgebra::Matrix6;
use plant::hydro::radiation::{FitOptions, KernelData, RadiationConvolution, fit_all};
use plant::hydro::wamit::{self, ImportOptions};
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
    KernelData::from_db(&db, &plant::hydro::database::point_transform(&lc.cog()))
}

/// Largest diagonal damping per DOF of a fit, over its passivity grid (the scaling of
/// [`plant::hydro::radiation::Passivity`]).
fn diagonal_scale(fit: &plant::hydro::radiation::RadiationFit) -> [f64; 6] {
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
    let full =
        FitOptions { omega_max_rad_s: None, enforce_passivity: false, ..plant::sim::PLANT_FIT };
    let fit_full = fit_all(&data, &full).unwrap();
    let q = fit_full.passivity(400);
    eprintln!("fit to the end ({:?}): {q:?}", fit_full.omega_range_rad_s);
    assert!(!q.passive && q.min_eigenvalue < -0.1, "{q:?}");
    assert!(fit_full.report().contains("NOT PASSIVE"), "{}", fit_full.report());
    // enforcement makes even this one passive, but at a cost in R² that the floor rejects
    let enforced = fit_all(&data, &FitOptions { enforce_passivity: true, ..full }).unwrap();
    let e = enforced.enforcement.unwrap();
    eprintln!("{}", enforced.report());
    assert!(e.rounds > 0 && e.after.passive && !e.accepted, "{e:?}");
    assert!(!enforced.passivity(400).passive && enforced.report().contains("rejected"));
}

/// The tanker (WAMIT) fit the plant tests use (to 2.8 rad/s, the plant's fit options): the
/// data are passive (the symmetric part of B, scaled like the check, ≥ −10⁻⁷), the fit as
/// fitted is not (−2.5 at 2.44 rad/s), and enforcement (opt-in) makes it passive at a small
/// cost (every coupling still R² ≥ 0.99 in A and B).
#[test]
fn tanker_plant_fit_is_made_passive() {
    let data = tanker_kernel();
    let opts =
        FitOptions { omega_max_rad_s: Some(2.8), enforce_passivity: true, ..plant::sim::PLANT_FIT };
    let fit = fit_all(&data, &opts).unwrap();
    let e = fit.enforcement.unwrap();
    eprintln!("{}", fit.report());
    let sc = fit.passivity_scaling();
    for (w, b) in data.omega_rad_s.iter().zip(&data.damping).filter(|(w, _)| **w <= 2.8) {
        let m = Matrix6::from_fn(|i, j| 0.5 * (b[(i, j)] + b[(j, i)]) / (sc[i] * sc[j]).sqrt());
        let lam = m.symmetric_eigenvalues().min();
        assert!(lam > -1e-7, "data at {w}: {lam}");
    }
    assert!(!e.before.passive && e.before.min_eigenvalue < -1.0, "{e:?}");
    assert!(e.rounds > 0 && e.accepted && e.after.passive && fit.passivity(400).passive, "{e:?}");
    for c in &fit.couplings {
        assert!(c.r2_a >= 0.99 && c.r2_b >= 0.99, "K{}{}: {} {}", c.i + 1, c.j + 1, c.r2_a, c.r2_b);
        assert!(c.poles.iter().all(|p| p.re < 0.0));
    }
}

/// Mean power absorbed by a fitted radiation model (time domain: its state-space form, RK4)
/// when driven from rest by the body velocity `ν(t) = Re(u e^{iωt})`: `⟨νᵀ μ⟩` over the last
/// 1000 s of 4000 s. Passive means ≥ 0 for every ω and u; in the frequency domain it is
/// `½ Re(uᴴ K(jω) u)`.
fn absorbed_power(
    fit: &plant::hydro::radiation::RadiationFit,
    w: f64,
    u: &[Complex<f64>; 6],
) -> f64 {
    let ss = fit.state_space();
    let n = ss.n_states;
    let dt = 0.01;
    let (mut z, mut k, mut tmp) =
        (vec![0.0; n], [vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]], vec![0.0; n]);
    let nu_at = |t: f64| -> [f64; 6] {
        core::array::from_fn(|i| (u[i] * Complex::new(0.0, w * t).exp()).re)
    };
    let (steps, from) = (400_000, 300_000);
    let mut sum = 0.0;
    for q in 0..steps {
        let t = q as f64 * dt;
        let mut mu = [0.0; 6];
        ss.eval(&z, &nu_at(t), &mut k[0], &mut mu);
        if q >= from {
            sum += nu_at(t).iter().zip(&mu).map(|(a, b)| a * b).sum::<f64>();
        }
        let mut d = [0.0; 6];
        for (s, h) in [(1, 0.5), (2, 0.5), (3, 1.0)] {
            for i in 0..n {
                tmp[i] = z[i] + h * dt * k[s - 1][i];
            }
            ss.eval(&tmp, &nu_at(t + h * dt), &mut k[s], &mut d);
        }
        for i in 0..n {
            z[i] += dt / 6.0 * (k[0][i] + 2.0 * k[1][i] + 2.0 * k[2][i] + k[3][i]);
        }
    }
    sum / (steps - from) as f64
}

/// The fit the harness uses (`hil-harness/src/dp.rs`, RADIATION_FIT_OMEGA_MAX_RAD_S =
/// 1.5 rad/s, the plant's fit options) on the shipped database is not passive: −1.12 (scaled)
/// at 1.619 rad/s, just above its fitted range, in the narrow peak of a lightly damped pole of
/// the slot resonance (ζ ≈ 0.002 in K26/K62) that the diagonal terms do not match (the check's
/// grid includes the pole frequencies; the plain log grid saw only −0.096 beside the peak),
/// and −2·10⁻³ at 0.39 rad/s inside it. Enforcement (residue perturbation) makes it passive on
/// every grid, and, checked independently of the frequency-domain eigenvalue check, the
/// time-domain state-space model driven at the worst frequency along the worst direction then
/// absorbs energy where the unenforced one gives energy back. The cost is accuracy in the
/// data range (printed: B55 R² falls to about 0.76), which is why the plant does not enforce
/// by default (FitOptions::enforce_passivity).
#[test]
fn tu_barge_harness_fit_passivity_and_its_enforcement() {
    let data = tu_barge_kernel();
    let raw = FitOptions { omega_max_rad_s: Some(1.5), ..plant::sim::PLANT_FIT };
    assert!(!raw.enforce_passivity, "the plant's default");
    let harness = FitOptions { enforce_passivity: true, ..raw };
    let before = fit_all(&data, &raw).unwrap();
    let p0 = before.passivity(400);
    eprintln!("as fitted: {p0:?}");
    assert!(!p0.passive && p0.min_eigenvalue < -0.5, "{p0:?}");
    assert!((p0.omega_at_min_rad_s - 1.619).abs() < 0.01, "{p0:?}");
    // enforcement asked for: tried, rejected for its cost in R²
    let default = fit_all(&data, &harness).unwrap();
    let e = default.enforcement.unwrap();
    eprintln!("{}", default.report());
    assert!(e.rounds > 0 && e.after.passive, "{e:?}");
    assert!(!e.accepted && e.worst_r2 < harness.enforcement_r2_floor, "{e:?}");
    assert_eq!(default.couplings, before.couplings, "the rejected enforcement leaves the fit");
    assert!(default.report().contains("rejected"));
    // the enforced fit itself
    let mut fit = before.clone();
    let e = plant::hydro::passivity::enforce(&mut fit, &data.fit_range(&raw));
    for (a, b, m) in
        [(0.005, 0.05, 200), (0.05, 1.5, 2000), (1.5, 1.7, 2000), (1.7, 3.0, 500), (3.0, 15.0, 500)]
    {
        let g: Vec<f64> = (0..m).map(|q| a + (b - a) * q as f64 / (m - 1) as f64).collect();
        let p = fit.passivity_on(&g);
        eprintln!("{a}..{b} rad/s: {p:?}");
        assert!(p.passive, "{a}..{b} rad/s: {p:?}");
    }
    assert!(fit.passivity(400).passive);
    assert!(e.rounds > 0 && e.before == p0 && e.after.passive, "{e:?}");
    eprintln!("worst R2 after enforcement: {:.4}", e.worst_r2);
    // the worst direction of the unenforced fit at its worst frequency
    let w = p0.omega_at_min_rad_s;
    let sc = before.passivity_scaling();
    let k = before.response_matrix(w);
    let h = (k + k.adjoint()) * Complex::new(0.5, 0.0);
    let m = nalgebra::Matrix6::from_fn(|i, j| h[(i, j)] / (sc[i] * sc[j]).sqrt());
    let e = m.symmetric_eigen();
    let q = (0..6).min_by(|&a, &b| e.eigenvalues[a].total_cmp(&e.eigenvalues[b])).unwrap();
    let u: [Complex<f64>; 6] = core::array::from_fn(|i| e.eigenvectors[(i, q)] / sc[i].sqrt());
    let (pw0, pw1) = (absorbed_power(&before, w, &u), absorbed_power(&fit, w, &u));
    let expected0 = 0.5
        * (u.iter()
            .enumerate()
            .map(|(i, a)| (0..6).map(|j| a.conj() * k[(i, j)] * u[j]).sum::<Complex<f64>>())
            .sum::<Complex<f64>>())
        .re;
    eprintln!(
        "mean absorbed power at {w:.4} rad/s: as fitted {pw0:.4e} (frequency domain {expected0:.4e}), enforced {pw1:.4e}"
    );
    assert!(pw0 < 0.0 && pw1 > 0.0, "{pw0} {pw1}");
    assert!((pw0 - expected0).abs() <= 0.02 * expected0.abs(), "{pw0} vs {expected0}");
}

/// The fit the harness runs (shipped T-U barge database, standby CoG, 1.5 rad/s, the plant's
/// fit options): every significant coupling reaches R² ≥ 0.99 in A and in B (the default
/// `FitOptions::r2_target`) and is stable, except K33, heave, which is sharply peaked near the
/// end of the fitted range (its fastest fitted pole is at 1.47 rad/s): R² 0.992 (A) and 0.988 (B)
/// at order 16, and still only 0.990 (B) at order 21 with a max order of 24. Measured, not met;
/// its check here guards against a regression only.
#[test]
fn tu_barge_harness_fit_meets_r2_except_heave() {
    let data = tu_barge_kernel();
    let opts = FitOptions { omega_max_rad_s: Some(1.5), ..plant::sim::PLANT_FIT };
    let fit = fit_all(&data, &opts).unwrap();
    assert_eq!(fit.couplings.len(), 18);
    for c in &fit.couplings {
        let name = format!("K{}{}", c.i + 1, c.j + 1);
        assert!(c.poles.iter().all(|p| p.re < 0.0), "{name} unstable");
        if (c.i, c.j) == (2, 2) {
            assert!(c.r2_a >= 0.99 && c.r2_b >= 0.985, "{name}: {} {}", c.r2_a, c.r2_b);
        } else {
            assert!(c.r2_a >= 0.99 && c.r2_b >= 0.99, "{name}: {} {}", c.r2_a, c.r2_b);
        }
    }
}
