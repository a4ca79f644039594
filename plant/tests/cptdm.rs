//! Time-domain plant against independent answers: free-decay periods against the undamped
//! natural periods, regular-wave amplitudes against the frequency-domain RAO, and the mean
//! slow-drift force against the spectral integral. All on the WAMIT tanker.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use nalgebra::{Complex, Matrix6, Vector6};
use plant::env::waves::{SeaState, WaveField, jonswap};
use plant::hydro::database::{HydroDatabase, point_transform, to_m6};
use plant::hydro::freq::{ExtraTerms, natural_frequency, solve_at};
use plant::hydro::radiation::FitOptions;
use plant::hydro::wamit::{self, ImportOptions};
use plant::{Plant, PlantConfig, WaveStages, Waves};
use std::path::Path;

fn tanker() -> HydroDatabase {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/tanker/tanker");
    let mut db = wamit::import(&p, &ImportOptions::default()).unwrap();
    // time domain and frequency domain must share one consistent rigid body (the .frc's
    // matrix lacks the sway–yaw term m x_G)
    db.loading_conditions[0].mass_matrix_as_given = None;
    db
}

/// Fit range of the tanker (irregular frequencies above 2.8 rad/s, see radiation_fit.rs).
fn cfg(db: &HydroDatabase) -> PlantConfig {
    let mut c = PlantConfig::calm(db.loading_conditions[0].clone());
    c.fit = FitOptions { omega_max_rad_s: Some(2.8), ..plant::sim::PLANT_FIT };
    c
}

/// Mean period between upward zero crossings after the first.
fn period(x: &[f64], dt: f64) -> f64 {
    let mut ups = Vec::new();
    for k in 1..x.len() {
        if x[k - 1] < 0.0 && x[k] >= 0.0 {
            ups.push((k - 1) as f64 * dt + dt * (-x[k - 1]) / (x[k] - x[k - 1]));
        }
    }
    assert!(ups.len() >= 3, "only {} crossings", ups.len());
    (ups[ups.len() - 1] - ups[0]) / (ups.len() - 1) as f64
}

/// Coupled undamped natural frequency of the mode dominated by `dof`: the eigenvalue ω² of
/// `(M + A(ω))⁻¹ C` (6×6 about the CoG) whose eigenvector is largest in `dof`, iterated so
/// that A is taken at that ω (linear interpolation in ω). Returns ω and the mode shape
/// (normalised to 1 in `dof`).
fn coupled_mode(
    db: &HydroDatabase,
    m_rb: &Matrix6<f64>,
    c: &Matrix6<f64>,
    h: &Matrix6<f64>,
    dof: usize,
    w0: f64,
) -> (f64, [f64; 6]) {
    let mut w = w0;
    let mut shape = [0.0; 6];
    for _ in 0..100 {
        let a = Matrix6::from_fn(|i, j| {
            let y: Vec<f64> =
                db.added_mass.iter().map(|a| (h.transpose() * to_m6(a) * h)[(i, j)]).collect();
            plant::util::interp1(&db.omega_rad_s, &y, w)
        });
        let sys = (m_rb + a).try_inverse().unwrap() * c;
        let eig = sys.clone().complex_eigenvalues();
        // pick the eigenvalue whose eigenvector (null space of sys − λ I) is largest in `dof`
        let mut best = (0.0, w);
        for lam in eig.iter() {
            if lam.re <= 0.0 || lam.im.abs() > 1e-6 * lam.re {
                continue;
            }
            let shifted = sys - Matrix6::identity() * lam.re;
            let svd = shifted.svd(false, true);
            let vt = svd.v_t.unwrap();
            let (k, _) = svd.singular_values.argmin();
            let v = vt.row(k);
            let share = v[dof].abs() / v.norm();
            if share > best.0 {
                best = (share, lam.re.sqrt());
                for q in 0..6 {
                    shape[q] = v[q] / v[dof];
                }
            }
        }
        if (best.1 - w).abs() < 1e-10 {
            break;
        }
        w = best.1;
    }
    (w, shape)
}

#[test]
fn free_decay_periods_match_natural_periods() {
    let db = tanker();
    let c = cfg(&db);
    let lc = &c.loading;
    let h = point_transform(&lc.cog());
    let mut plant = Plant::new(&db, &c).unwrap();
    let mass_rb = lc.mass_matrix_cog();
    let restoring = plant.restoring_matrix();
    // Pitch is run and printed but not asserted. Released from pure pitch, the tanker's pitch
    // decays within about one cycle and its record is then dominated by the coupled heave mode
    // that the release also excites (zero crossings: 9.98 s against 8.93 s coupled). Released
    // here in its own undamped mode shape (heave 23.5 m/rad, surge 6.2 m/rad with the pitch),
    // measured by the half periods between successive crossings, it rings at 9.54 s: +6.9 %
    // from the undamped coupled period and +4.0 % from the damped coupled period of the
    // frequency-domain matrices (`damped_mode_frequency`), which brings heave and roll within
    // 0.5 %. The pitch mode is so heavily damped (ζ ≈ 0.35) that a fixed-frequency A, B does not
    // capture its memory; the pitch decay is asserted instead against the exact linear solution
    // of the frequency domain, in `pitch_free_decay_matches_the_frequency_domain_solution`
    // (0.1 % RMS of the record, 0.14 % in period; that reference with A, B frozen at the
    // ringing frequency is 4.8 % off, like these estimates).
    for (dof, x0, t_end, mode_start) in
        [(2usize, 0.5, 120.0, false), (3, 0.05, 240.0, false), (4, 0.005, 60.0, true)]
    {
        let assert_it = !mode_start;
        let mut p = plant.clone();
        let mut eta = [0.0; 6];
        eta[dof] = x0;
        if mode_start {
            let a_ii: Vec<f64> =
                db.added_mass.iter().map(|a| (h.transpose() * to_m6(a) * h)[(dof, dof)]).collect();
            let wn = natural_frequency(
                &db.omega_rad_s,
                &a_ii,
                mass_rb[(dof, dof)],
                restoring[(dof, dof)],
            )
            .unwrap();
            let (_, shape) = coupled_mode(&db, &mass_rb, &restoring, &h, dof, wn);
            eprintln!("pitch mode shape {shape:?}");
            for q in 0..6 {
                eta[q] = x0 * shape[q];
            }
        }
        p.set_state(eta, [0.0; 6]);
        let n = (t_end / p.step_s()) as usize;
        let mut rec = Vec::with_capacity(n);
        for _ in 0..n {
            p.step();
            rec.push(p.eta()[dof]);
        }
        let t_sim =
            if mode_start { half_period(&rec, p.step_s()) } else { period(&rec, p.step_s()) };
        // independent: ω = √(C / (M + A(ω))) iterated, A about the CoG
        let a_ii: Vec<f64> =
            db.added_mass.iter().map(|a| (h.transpose() * to_m6(a) * h)[(dof, dof)]).collect();
        let wn =
            natural_frequency(&db.omega_rad_s, &a_ii, mass_rb[(dof, dof)], restoring[(dof, dof)])
                .unwrap();
        let t_nat = 2.0 * std::f64::consts::PI / wn;
        let (wc, _) = coupled_mode(&db, &mass_rb, &restoring, &h, dof, wn);
        let t_cpl = 2.0 * std::f64::consts::PI / wc;
        let wd =
            damped_mode_frequency(&db, &mass_rb, &restoring, &plant.linear_damping(), &h, dof, wc);
        let t_damped = 2.0 * std::f64::consts::PI / wd;
        eprintln!(
            "DOF {}: decay period {t_sim:.3} s; single-DOF natural period {t_nat:.3} s ({:+.2} %); coupled {t_cpl:.3} s ({:+.2} %)",
            dof + 1,
            100.0 * (t_sim - t_nat) / t_nat,
            100.0 * (t_sim - t_cpl) / t_cpl
        );
        eprintln!(
            "        damped coupled period (frequency domain, A and B at the ringing frequency) {t_damped:.3} s ({:+.2} %)",
            100.0 * (t_sim - t_damped) / t_damped
        );
        if assert_it {
            assert!((t_sim - t_cpl).abs() / t_cpl < 0.02, "DOF {}: {t_sim} vs {t_cpl}", dof + 1);
        }
    }
    plant.step();
}

/// Damped natural frequency (rad/s) of the mode dominated by `dof`: the imaginary part of the
/// eigenvalue λ of `[[0, I], [−M⁻¹C, −M⁻¹B]]`, `M = M_RB + A(ω)`, `B = B(ω) + B_lin`, whose
/// eigenvector is largest in `dof`, iterated so that A and B are taken at ω = Im λ (the
/// frequency-domain matrices at the frequency the mode rings at). Independent of the time
/// domain: database tables, no radiation fit.
fn damped_mode_frequency(
    db: &HydroDatabase,
    m_rb: &Matrix6<f64>,
    c: &Matrix6<f64>,
    b_lin: &Matrix6<f64>,
    h: &Matrix6<f64>,
    dof: usize,
    w0: f64,
) -> f64 {
    let at = |tab: &Vec<[[f64; 6]; 6]>, w: f64| {
        Matrix6::from_fn(|i, j| {
            let y: Vec<f64> = tab.iter().map(|a| (h.transpose() * to_m6(a) * h)[(i, j)]).collect();
            plant::util::interp1(&db.omega_rad_s, &y, w)
        })
    };
    let mut w = w0;
    for _ in 0..100 {
        let minv = (m_rb + at(&db.added_mass, w)).try_inverse().unwrap();
        let b = at(&db.damping, w) + b_lin;
        let mut sys = nalgebra::SMatrix::<f64, 12, 12>::zeros();
        for i in 0..6 {
            sys[(i, 6 + i)] = 1.0;
        }
        let k = -minv * c;
        let d = -minv * b;
        for i in 0..6 {
            for j in 0..6 {
                sys[(6 + i, j)] = k[(i, j)];
                sys[(6 + i, 6 + j)] = d[(i, j)];
            }
        }
        let eig = sys.complex_eigenvalues();
        let sysc = sys.map(|e| Complex::new(e, 0.0));
        let mut best = (0.0, w);
        for lam in eig.iter().filter(|l| l.im > 1e-6) {
            let shifted = sysc - nalgebra::SMatrix::<Complex<f64>, 12, 12>::identity() * *lam;
            let svd = shifted.svd(false, true);
            let vt = svd.v_t.unwrap();
            let (kk, _) = svd.singular_values.argmin();
            let v = vt.row(kk);
            let norm: f64 = (0..6).map(|q| v[q].norm_sqr()).sum::<f64>().sqrt();
            let share = v[dof].norm() / norm;
            if share > best.0 {
                best = (share, lam.im);
            }
        }
        if (best.1 - w).abs() < 1e-10 {
            break;
        }
        w = best.1;
    }
    w
}

/// Twice the mean spacing of successive zero crossings (either direction), from the first.
fn half_period(x: &[f64], dt: f64) -> f64 {
    let mut zc = Vec::new();
    for k in 1..x.len() {
        if (x[k - 1] < 0.0) != (x[k] < 0.0) {
            zc.push((k - 1) as f64 * dt + dt * (-x[k - 1]) / (x[k] - x[k - 1]));
        }
    }
    assert!(zc.len() >= 3, "only {} crossings", zc.len());
    2.0 * (zc[zc.len() - 1] - zc[0]) / (zc.len() - 1) as f64
}

/// Least-squares amplitude of `x` at frequency `w` (known), samples `t`.
fn amplitude(t: &[f64], x: &[f64], w: f64) -> f64 {
    let (mut c, mut s, mut cc, mut ss, mut cs) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for (ti, xi) in t.iter().zip(x) {
        let (sn, cn) = (w * ti).sin_cos();
        c += xi * cn;
        s += xi * sn;
        cc += cn * cn;
        ss += sn * sn;
        cs += cn * sn;
    }
    let det = cc * ss - cs * cs;
    let a = (c * ss - s * cs) / det;
    let b = (s * cc - c * cs) / det;
    a.hypot(b)
}

/// The elevation the plant reports of a regular wave is that wave: amplitude A and period T
/// (closed form `ζ = A cos(ω t + φ − k s)`; the barge drifts a few centimetres over the record,
/// which moves the phase and not the amplitude or the period).
#[test]
fn the_wave_elevation_of_a_regular_wave_has_its_amplitude_and_period() {
    let db = tanker();
    let mut c = cfg(&db);
    let (amp, period_s) = (1.5, 10.0);
    let w = 2.0 * std::f64::consts::PI / period_s;
    c.waves = Waves::Regular { amplitude_m: amp, omega_rad_s: w, heading_rad: 1.0 };
    c.wave_drift = false;
    let mut p = Plant::new(&db, &c).unwrap();
    let n = (20.0 * period_s / p.step_s()) as usize;
    let (mut ts, mut zs) = (Vec::new(), Vec::new());
    for k in 0..n {
        p.step();
        ts.push((k + 1) as f64 * p.step_s());
        zs.push(p.wave_elevation());
    }
    let a = amplitude(&ts, &zs, w);
    assert!((a - amp).abs() < 0.01 * amp, "amplitude {a} m, the wave's {amp} m");
    let t = period(&zs, p.step_s());
    assert!((t - period_s).abs() < 0.01 * period_s, "period {t} s, the wave's {period_s} s");
    let zmax = zs.iter().fold(0.0f64, |m, z| m.max(z.abs()));
    assert!((zmax - amp).abs() < 0.01 * amp, "largest elevation {zmax} m");
}

/// The soft horizontal springs of the regular-wave runs: surge, sway and yaw stiffness about the
/// CoG for 200 s natural periods on `M_RB + A∞`, as a 6×6 matrix (zero elsewhere).
fn soft_springs(mass: &Matrix6<f64>) -> Matrix6<f64> {
    let w0 = 2.0 * std::f64::consts::PI / 200.0;
    let mut k = Matrix6::zeros();
    for i in [0, 1, 5] {
        k[(i, i)] = mass[(i, i)] * w0 * w0;
    }
    k
}

/// One regular wave of amplitude `amplitude_m`, period `period_s` (a database frequency) and
/// heading `beta_deg`, run in the time domain for `periods` periods: returns, for heave, roll
/// and pitch, the least-squares amplitude over the last 10 periods per metre of wave and the
/// frequency-domain RAO `|ξ|` about the CoG (the database's A(ω), B(ω) at that frequency, with
/// the plant's viscous damping and the same springs).
fn regular_wave_amplitudes(
    db: &HydroDatabase,
    base: &PlantConfig,
    (amplitude_m, period_s, beta_deg): (f64, f64, f64),
    periods: f64,
) -> [(f64, f64); 3] {
    let lc = base.loading.clone();
    let h = point_transform(&lc.cog());
    let hinv = h.try_inverse().unwrap();
    let w = 2.0 * std::f64::consts::PI / period_s;
    let f = db.omega_rad_s.iter().position(|x| (x - w).abs() < 1e-6).unwrap();
    let mut c = base.clone();
    c.waves = Waves::Regular { amplitude_m, omega_rad_s: w, heading_rad: beta_deg.to_radians() };
    // first order only: the frequency-domain RAO is the first-order answer
    c.wave_drift = false;
    let mut p = Plant::new(db, &c).unwrap();
    // Weak horizontal springs (200 s natural periods), applied as τ in paper mode, keep the
    // barge on station and on heading as the frequency domain assumes; the same springs enter
    // the frequency-domain solve.
    let k_g = soft_springs(&p.mass_matrix());
    // frequency domain with the same viscous damping (moved from the CoG to the reference)
    let b_visc_g = p.linear_damping() - h.transpose() * to_m6(&lc.external_damping) * h;
    let extra = ExtraTerms {
        damping: hinv.transpose() * b_visc_g * hinv,
        stiffness: hinv.transpose() * k_g * hinv,
    };
    let x = db.excitation_at(f, beta_deg.to_radians());
    let xi_ref = solve_at(db, &lc, f, &x, &extra).unwrap();
    let xi_g = hinv.map(|e| Complex::new(e, 0.0)) * Vector6::from_row_slice(&xi_ref);
    let t_end = periods * period_s;
    let n = (t_end / p.step_s()) as usize;
    let (mut ts, mut rec) = (Vec::new(), [Vec::new(), Vec::new(), Vec::new()]);
    for k in 0..n {
        let e = p.eta();
        let (sp, cp) = e[5].sin_cos();
        let (xb, yb) = (cp * e[0] + sp * e[1], -sp * e[0] + cp * e[1]);
        p.set_tau([-k_g[(0, 0)] * xb, -k_g[(1, 1)] * yb, -k_g[(5, 5)] * e[5]]);
        p.step();
        let t = (k + 1) as f64 * p.step_s();
        if t > t_end - 10.0 * period_s {
            ts.push(t);
            let e = p.eta();
            for (r, d) in rec.iter_mut().zip([2usize, 3, 4]) {
                r.push(e[d]);
            }
        }
    }
    std::array::from_fn(|q| (amplitude(&ts, &rec[q], w) / amplitude_m, xi_g[q + 2].norm()))
}

#[test]
fn regular_waves_match_frequency_domain() {
    let db = tanker();
    let base = cfg(&db);
    let mut results = Vec::new();
    for &period_s in &[8.63, 12.64, 16.88] {
        for &beta_deg in &[90.0f64, 135.0, 180.0] {
            let amps = regular_wave_amplitudes(&db, &base, (1.0, period_s, beta_deg), 60.0);
            for (d, (td, fd)) in [2usize, 3, 4].into_iter().zip(amps) {
                results.push((period_s, beta_deg, d, td, fd));
            }
        }
    }
    // Significant: at least 10 % of that DOF's largest amplitude over the cases run. That
    // leaves out, among others, the beam-sea (β = 90°) pitch at 12.64 s and 16.88 s, 0.033 and
    // 0.0065 °/m cross-couplings of this fore-aft asymmetric hull, which the plant's fit gets
    // within +4.0 % and −7.2 % only (printed below; at 8.63 s, 0.2 °/m, it is asserted). The
    // cause is the fit of the heave kernel K33 (order 5, R² 0.99995 in A and 0.99979 in B,
    // locally 1.1 % and 0.9 % off the data there), which costs heave only 0.6 % and 0.3 %: in
    // beam seas the pitch is the small remainder of the pitch excitation less the heave
    // coupling (5.7 and 20 times the pitch's own term), so heave's error is multiplied. With
    // K33 from the data the frequency domain with the fitted kernels agrees within 0.6 %, and
    // the time domain with a closer fit within 1.5 %; step, run length and wave amplitude do
    // not change it (`beam_sea_pitch_error_is_the_fit_of_the_heave_kernel`,
    // `beam_sea_pitch_matches_with_a_closer_radiation_fit`,
    // `beam_sea_pitch_error_does_not_depend_on_numerics_or_amplitude`).
    let mut worst: f64 = 0.0;
    for d in [2usize, 3, 4] {
        let peak = results.iter().filter(|r| r.2 == d).map(|r| r.4).fold(0.0, f64::max);
        for &(period_s, beta_deg, _, td, fd) in results.iter().filter(|r| r.2 == d) {
            let err = (td - fd).abs() / fd;
            let significant = fd >= 0.10 * peak;
            eprintln!(
                "T {period_s} β {beta_deg} DOF {}: time domain {td:.5} frequency domain {fd:.5} ({:.2} %){}",
                d + 1,
                100.0 * err,
                if significant { "" } else { " (not significant)" }
            );
            if significant {
                worst = worst.max(err);
                assert!(err < 0.03, "T {period_s} β {beta_deg} DOF {}: {td} vs {fd}", d + 1);
            }
        }
    }
    eprintln!("worst significant relative error {worst}");
}

/// The beam-sea pitch that `regular_waves_match_frequency_domain` excludes agrees with the
/// frequency domain within the 3 % of the other cases when the radiation kernels are fitted
/// more closely (R² ≥ 0.9999, which fits K33 with order 11 instead of 5): everything else in
/// the time domain (kinematics, wave loads at the pose, springs, step, run length) gets it
/// right. Heave and roll are asserted too.
#[test]
fn beam_sea_pitch_matches_with_a_closer_radiation_fit() {
    let db = tanker();
    let mut base = cfg(&db);
    base.fit.r2_target = 0.9999;
    for &period_s in &[8.63, 12.64, 16.88] {
        let amps = regular_wave_amplitudes(&db, &base, (1.0, period_s, 90.0), 60.0);
        for (d, (td, fd)) in [2usize, 3, 4].into_iter().zip(amps) {
            let err = (td - fd) / fd;
            eprintln!(
                "closer fit, T {period_s} β 90 DOF {}: time domain {td:.6} frequency domain {fd:.6} ({:+.2} %)",
                d + 1,
                100.0 * err
            );
            assert!(err.abs() < 0.03, "T {period_s} DOF {}: {td} vs {fd}", d + 1);
        }
    }
}

/// The beam-sea pitch error of the plant's fit (§8 #16 of docs/MODEL.md) is not numerical and
/// not nonlinear: half the step, twice the run, exact wave stages, a wave pose frozen at the
/// start (no slow yaw or sway in the wave loads) and waves of 0.1 m each move it by less than
/// 0.5 percentage points from the 1 m, 60-period run.
#[test]
fn beam_sea_pitch_error_does_not_depend_on_numerics_or_amplitude() {
    let db = tanker();
    let base = cfg(&db);
    let pitch_err = |c: &PlantConfig, amplitude_m: f64, period_s: f64, periods: f64| {
        let [_, _, (td, fd)] =
            regular_wave_amplitudes(&db, c, (amplitude_m, period_s, 90.0), periods);
        (td - fd) / fd
    };
    let half_step = PlantConfig { h_s: 0.025, ..base.clone() };
    let exact = PlantConfig { wave_stages: WaveStages::Exact, ..base.clone() };
    let frozen = PlantConfig { wave_pose_lowpass_s: 1e9, ..base.clone() };
    for period_s in [12.64, 16.88] {
        let e0 = pitch_err(&base, 1.0, period_s, 60.0);
        for (name, e) in [
            ("half step", pitch_err(&half_step, 1.0, period_s, 60.0)),
            ("120 periods", pitch_err(&base, 1.0, period_s, 120.0)),
            ("exact wave stages", pitch_err(&exact, 1.0, period_s, 60.0)),
            ("frozen wave pose", pitch_err(&frozen, 1.0, period_s, 60.0)),
            ("0.1 m waves", pitch_err(&base, 0.1, period_s, 60.0)),
        ] {
            eprintln!(
                "T {period_s} β 90 pitch: 1 m, 60 periods {:+.2} %; {name} {:+.2} %",
                100.0 * e0,
                100.0 * e
            );
            assert!((e - e0).abs() < 0.005, "T {period_s} {name}: {e} against {e0}");
        }
    }
}

/// Why the beam-sea pitch is excluded above, in the frequency domain alone (no time stepping):
/// the motion equation about the CoG solved with the radiation kernel
/// `K = B + iω (A − A∞)` of the plant's fit in place of the database's reproduces the time
/// domain's error (+3.8 % and −7.2 % at 12.64 s and 16.88 s, against +4.0 % and −7.2 %);
/// fitted K33 alone gives it, and every kernel fitted but K33 brings it within 3 %. Printed:
/// K33's local misfit and the size of the heave term in the pitch equation relative to the
/// pitch's own. If the fit improves so that "all fitted" is within 3 %, this fails, and the
/// exclusion can go.
#[test]
fn beam_sea_pitch_error_is_the_fit_of_the_heave_kernel() {
    let db = tanker();
    let c = cfg(&db);
    let lc = c.loading.clone();
    let h = point_transform(&lc.cog());
    let ht = h.transpose();
    let hinv = h.try_inverse().unwrap();
    let p = Plant::new(&db, &c).unwrap();
    let fit = p.radiation_fit();
    let k33 = fit.couplings.iter().find(|k| (k.i, k.j) == (2, 2)).unwrap();
    eprintln!("K33: order {}, R² {:.5} (A) {:.5} (B)", k33.order, k33.r2_a, k33.r2_b);
    let k_g = soft_springs(&p.mass_matrix());
    let m_rb = lc.mass_matrix_cog();
    let a_inf = ht * to_m6(&db.added_mass_inf) * h;
    let restoring = ht * (db.restoring(&lc) + to_m6(&lc.external_stiffness)) * h + k_g;
    let b_lin = p.linear_damping();
    let beta = std::f64::consts::FRAC_PI_2;
    let mut all_fitted_worst: f64 = 0.0;
    for &period_s in &[8.63, 12.64, 16.88] {
        let w = 2.0 * std::f64::consts::PI / period_s;
        let f = db.omega_rad_s.iter().position(|x| (x - w).abs() < 1e-6).unwrap();
        let x = db.excitation_at(f, beta);
        let x_g = ht.map(|e| Complex::new(e, 0.0)) * Vector6::from_fn(|i, _| x[i]);
        // the coupling (i, j) from the fit (a coupling the fit left out: A∞ and no memory, as
        // in the time domain) where `fitted(i, j)`, else from the database
        let solve = |fitted: &dyn Fn(usize, usize) -> bool| -> Vector6<Complex<f64>> {
            let mut a = ht * to_m6(&db.added_mass[f]) * h;
            let mut b = ht * to_m6(&db.damping[f]) * h;
            for i in 0..6 {
                for j in 0..6 {
                    if fitted(i, j) {
                        let k = fit
                            .couplings
                            .iter()
                            .find(|k| (k.i, k.j) == (i, j))
                            .map_or(Complex::new(0.0, 0.0), |k| k.response(w));
                        a[(i, j)] = a_inf[(i, j)] + k.im / w;
                        b[(i, j)] = k.re;
                    }
                }
            }
            let z = Matrix6::from_fn(|i, j| {
                Complex::new(
                    -w * w * (m_rb + a)[(i, j)] + restoring[(i, j)],
                    w * (b + b_lin)[(i, j)],
                )
            });
            z.lu().solve(&x_g).unwrap()
        };
        let data = solve(&|_, _| false);
        // the same answer as the reference point's solve the time domain is compared with
        let extra = ExtraTerms {
            damping: hinv.transpose() * (b_lin - ht * to_m6(&lc.external_damping) * h) * hinv,
            stiffness: hinv.transpose() * k_g * hinv,
        };
        let xi_ref = solve_at(&db, &lc, f, &x, &extra).unwrap();
        let xi_g = hinv.map(|e| Complex::new(e, 0.0)) * Vector6::from_row_slice(&xi_ref);
        assert!((data - xi_g).norm() < 1e-9 * xi_g.norm(), "T {period_s}: {data} vs {xi_g}");
        let err = |v: &Vector6<Complex<f64>>| (v[4].norm() - data[4].norm()) / data[4].norm();
        let all = err(&solve(&|_, _| true));
        let only_k33 = err(&solve(&|i, j| (i, j) == (2, 2)));
        let all_but_k33 = err(&solve(&|i, j| (i, j) != (2, 2)));
        let heave_all = {
            let v = solve(&|_, _| true);
            (v[2].norm() - data[2].norm()) / data[2].norm()
        };
        // K33's misfit at this frequency, and the heave term of the pitch equation against
        // the pitch's own
        let (a_f, b_f) = (ht * to_m6(&db.added_mass[f]) * h, ht * to_m6(&db.damping[f]) * h);
        let kd = Complex::new(b_f[(2, 2)], w * (a_f[(2, 2)] - a_inf[(2, 2)]));
        let misfit = (k33.response(w) - kd).norm() / kd.norm();
        let z5 = |j: usize| {
            Complex::new(
                -w * w * (m_rb + a_f)[(4, j)] + restoring[(4, j)],
                w * (b_f + b_lin)[(4, j)],
            )
        };
        let ratio = (z5(2) * data[2]).norm() / (z5(4) * data[4]).norm();
        eprintln!(
            "T {period_s} β 90 pitch {:.3e} rad/m: all kernels fitted {:+.2} % (heave {:+.2} %), only K33 fitted {:+.2} %, all but K33 fitted {:+.2} %; K33 misfit {:.2} %, heave term / pitch term {ratio:.1}",
            data[4].norm(),
            100.0 * all,
            100.0 * heave_all,
            100.0 * only_k33,
            100.0 * all_but_k33,
            100.0 * misfit
        );
        assert!(all_but_k33.abs() < 0.03, "T {period_s}: all but K33 fitted {all_but_k33}");
        assert!((only_k33 - all).abs() < 0.01, "T {period_s}: K33 {only_k33} of {all}");
        all_fitted_worst = all_fitted_worst.max(all.abs());
    }
    assert!(all_fitted_worst > 0.03, "the fitted kernels now give {all_fitted_worst}");
}

#[test]
fn mean_slow_drift_matches_spectral_integral() {
    let db = tanker();
    let lc = &db.loading_conditions[0];
    let (hs, tp, gamma) = (3.0, 10.0, 1.4);
    for beta_deg in [180.0f64, 135.0, 90.0] {
        let beta = beta_deg.to_radians();
        let sea = SeaState {
            omega_min_rad_s: 0.25,
            omega_max_rad_s: 2.0,
            ..SeaState::jonswap(hs, tp, gamma, beta, 200, 7)
        };
        let mut wf = WaveField::new(&db, lc, &sea, 0.0).unwrap();
        let dt = 0.5;
        wf.set_step(dt);
        let n = (3.0 * 3600.0 / dt) as usize;
        let mut mean = [0.0; 6];
        for k in 0..n {
            let (mut f1, mut f2) = ([0.0; 6], [0.0; 6]);
            wf.loads(0, beta, &mut f1, &mut f2);
            for i in 0..6 {
                mean[i] += f2[i] / n as f64;
            }
            wf.advance((k + 1) as f64 * dt, 0.0);
        }
        // independent: ∫ 2 S(ω) D(ω, β) dω on a fine grid from the database's drift table,
        // moved to the CoG like the time domain's
        let md = lc.mean_drift.as_ref().unwrap();
        let h = point_transform(&lc.cog());
        let hb = md.headings_rad.iter().position(|b| (b - beta).abs() < 1e-9);
        let Some(hb) = hb else { continue };
        let mut integral = Vector6::zeros();
        let m = 20000;
        let dw = (2.0 - 0.25) / m as f64;
        for q in 0..m {
            let w = 0.25 + (q as f64 + 0.5) * dw;
            let mut d = Vector6::zeros();
            for i in 0..6 {
                let y: Vec<f64> = md.coefficients.iter().map(|r| r[hb][i]).collect();
                d[i] = plant::util::interp1(&md.omega_rad_s, &y, w);
            }
            integral += 2.0 * jonswap(w, hs, tp, gamma) * dw * (h.transpose() * d);
        }
        for i in [0usize, 1, 5] {
            if integral[i].abs() < 1e3 {
                continue;
            }
            let rel = (mean[i] - integral[i]).abs() / integral[i].abs();
            eprintln!(
                "β {beta_deg} DOF {}: record mean {:.4e}, ∫2SD {:.4e} ({:.2} %)",
                i + 1,
                mean[i],
                integral[i],
                100.0 * rel
            );
            assert!(rel < 0.05, "β {beta_deg} DOF {}", i + 1);
        }
    }
}

/// Pitch free decay against the exact linear answer of the frequency domain. The plant is
/// released from rest at 0.005 rad of pitch. Independent reference: the Cummins equation
/// Laplace-transformed with the body at rest before release gives the velocity
/// `V(jω) = −Z(ω)⁻¹ C x₀`, `Z = −ω²(M_RB + A(ω)) + jω(B(ω) + B_lin) + C`, from the database's
/// A(ω), B(ω) (about the CoG, linear interpolation; no radiation fit), and
/// `ẋ(t) = (1/π) Re ∫₀^∞ V(jω) e^{jωt} dω` (midpoint rule, 0–40 rad/s; beyond the table A → A∞ and
/// B → 0 smoothly, which only shapes the first instants). This captures the frequency
/// dependence of A and B that the fixed-frequency period estimates of
/// `free_decay_periods_match_natural_periods` cannot: the pitch mode is damped at ζ ≈ 0.35.
/// Compared: the pitch-rate records over 2–40 s (RMS of the difference against the peak) and
/// their zero-crossing half periods.
#[test]
fn pitch_free_decay_matches_the_frequency_domain_solution() {
    let db = tanker();
    let c = cfg(&db);
    let lc = &c.loading;
    let h = point_transform(&lc.cog());
    let plant = Plant::new(&db, &c).unwrap();
    let m_rb = lc.mass_matrix_cog();
    let cm = plant.restoring_matrix();
    let bl = plant.linear_damping();
    let (dof, x0) = (4usize, 0.005);
    let mut x = Vector6::zeros();
    x[dof] = x0;
    let cog = |m: &[[f64; 6]; 6]| h.transpose() * to_m6(m) * h;
    let a_tab: Vec<Matrix6<f64>> = db.added_mass.iter().map(cog).collect();
    let b_tab: Vec<Matrix6<f64>> = db.damping.iter().map(cog).collect();
    let a_inf = cog(&db.added_mass_inf);
    let wt = &db.omega_rad_s;
    let (w_lo, w_hi) = (wt[0], wt[wt.len() - 1]);
    let interp = |tab: &[Matrix6<f64>], w: f64| {
        Matrix6::from_fn(|i, j| {
            let y: Vec<f64> = tab.iter().map(|m| m[(i, j)]).collect();
            plant::util::interp1(wt, &y, w)
        })
    };
    let (a_hi, b_hi) = (interp(&a_tab, w_hi), interp(&b_tab, w_hi));
    let (dw, w_max) = (0.0025, 40.0);
    let n_w = (w_max / dw) as usize;
    let mut vw: Vec<(f64, Complex<f64>)> = Vec::with_capacity(n_w + 1);
    for k in 0..n_w {
        let w = (k as f64 + 0.5) * dw;
        let (a, b) = if w < w_lo {
            (interp(&a_tab, w_lo), interp(&b_tab, w_lo) * (w / w_lo))
        } else if w <= w_hi {
            (interp(&a_tab, w), interp(&b_tab, w))
        } else {
            let r = w_hi / w;
            (a_inf + (a_hi - a_inf) * (r * r), b_hi * r.powi(4))
        };
        let z: Matrix6<Complex<f64>> = Matrix6::from_fn(|i, j| {
            Complex::new(
                -w * w * (m_rb[(i, j)] + a[(i, j)]) + cm[(i, j)],
                w * (b[(i, j)] + bl[(i, j)]),
            )
        });
        let rhs: Vector6<Complex<f64>> = (-(cm * x)).map(|v| Complex::new(v, 0.0));
        let v = z.lu().solve(&rhs).unwrap();
        vw.push((w, v[dof]));
    }
    let reference = |t: f64| -> f64 {
        vw.iter().map(|(w, v)| (v * Complex::new(0.0, w * t).exp()).re).sum::<f64>() * dw
            / std::f64::consts::PI
    };
    // time domain
    let mut p = plant.clone();
    let mut eta = [0.0; 6];
    eta[dof] = x0;
    p.set_state(eta, [0.0; 6]);
    let dt = p.step_s();
    let n = (40.0 / dt) as usize;
    let (mut td, mut fd) = (Vec::with_capacity(n), Vec::with_capacity(n));
    for k in 1..=n {
        p.step();
        let t = k as f64 * dt;
        if t >= 2.0 {
            td.push(p.nu()[dof]);
            fd.push(reference(t));
        }
    }
    let peak = fd.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let rms =
        (td.iter().zip(&fd).map(|(a, b)| (a - b).powi(2)).sum::<f64>() / td.len() as f64).sqrt();
    let (t_td, t_fd) = (half_period(&td, dt), half_period(&fd, dt));
    eprintln!(
        "pitch rate 2–40 s: RMS difference {:.2} % of the peak {peak:.3e} rad/s; half-period \
         crossings: time domain {t_td:.3} s, frequency domain {t_fd:.3} s ({:+.2} %)",
        100.0 * rms / peak,
        100.0 * (t_td - t_fd) / t_fd
    );
    assert!(rms / peak < 0.03, "RMS difference {} of the peak", rms / peak);
    assert!((t_td - t_fd).abs() / t_fd < 0.02, "{t_td} vs {t_fd}");
}

/// `freq::coupled_natural_modes` (about the reference point, a symmetric generalised eigen
/// solve) gives the periods of this file's independent coupled solve (about the CoG, the
/// plant's own restoring matrix, a general eigen solve with the mode picked by its null space):
/// the periods do not depend on the point, and the two algorithms agree.
#[test]
fn coupled_natural_modes_agree_with_the_independent_solve_about_the_cog() {
    let db = tanker();
    let c = cfg(&db);
    let lc = &c.loading;
    let h = point_transform(&lc.cog());
    let plant = Plant::new(&db, &c).unwrap();
    let modes = plant::hydro::freq::coupled_natural_modes(&db, lc).unwrap();
    for (m, dof) in modes.iter().zip([2usize, 3, 4]) {
        let (wc, _) = coupled_mode(
            &db,
            &lc.mass_matrix_cog(),
            &plant.restoring_matrix(),
            &h,
            dof,
            m.omega_rad_s,
        );
        assert!(
            (m.omega_rad_s - wc).abs() < 1e-6 * wc,
            "DOF {}: {} vs {wc}",
            dof + 1,
            m.omega_rad_s
        );
        assert!(m.energy_share[dof] > 0.5, "DOF {}: {:?}", dof + 1, m.energy_share);
    }
}
