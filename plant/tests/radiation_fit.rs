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
