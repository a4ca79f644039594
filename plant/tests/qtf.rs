//! The full difference-frequency QTF in the time domain (`env/waves.rs`, module docs), checked
//! against independent references: the direct O(N²) double sum of docs/MODEL.md §3, the Newman
//! path for a QTF of Newman's form, the spectral mean `∫ 2 S(ω) T(ω, ω) dω`, and a WAMIT
//! `.12d` import driving the whole plant.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use nalgebra::Complex;
use plant::env::waves::{SeaState, SlowDrift, WaveComponents, WaveField, jonswap};
use plant::hydro::database::{MeanDrift, Qtf, heading_weights, point_transform};
use plant::hydro::wamit::{self, ImportOptions};
use plant::{HydroDatabase, Plant, PlantConfig, Waves};
use std::f64::consts::PI;
use std::path::{Path, PathBuf};

type C = Complex<f64>;

fn data(p: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data").join(p)
}

fn tanker() -> HydroDatabase {
    wamit::import(&data("tanker/tanker"), &ImportOptions::default()).unwrap()
}

/// A complex Hermitian QTF on the mean drift grid, not of Newman's form:
/// `T_jk = [½(D_j + D_k) e^{−(Δ/0.4)²} + 0.3 i (D_j − D_k)] e^{2iΔ}`, `Δ = ω_j − ω_k`.
fn synthetic(md: &MeanDrift) -> Qtf {
    let w = &md.omega_rad_s;
    let values = (0..md.headings_rad.len())
        .map(|h| {
            (0..w.len())
                .map(|j| {
                    (0..w.len())
                        .map(|k| {
                            core::array::from_fn(|d| {
                                let (dj, dk) = (md.coefficients[j][h][d], md.coefficients[k][h][d]);
                                let dw = w[j] - w[k];
                                let t =
                                    (C::new(0.5 * (dj + dk) * (-(dw / 0.4).powi(2)).exp(), 0.0)
                                        + C::new(0.0, 0.3 * (dj - dk)))
                                        * C::from_polar(1.0, 2.0 * dw);
                                [t.re, t.im]
                            })
                        })
                        .collect()
                })
                .collect()
        })
        .collect();
    Qtf { omega_rad_s: w.clone(), headings_rad: md.headings_rad.clone(), values }
}

/// `Hᵀ T` of one stored pair, DOF d (H the point transform to the CoG).
fn at_cog(db: &HydroDatabase, t: &[[f64; 2]; 6], d: usize) -> C {
    let ht = point_transform(&db.loading_conditions[0].cog()).transpose();
    (0..6).map(|e| C::new(t[e][0], t[e][1]) * ht[(d, e)]).sum()
}

/// The direct double sum `Σ_j Σ_k a_j a_k Re{T_jk e^{i(θ_j − θ_k)}}` at QTF heading `h`, for
/// components sitting on the QTF grid indices `idx`, phases `theta`.
fn direct(db: &HydroDatabase, h: usize, idx: &[usize], amp: &[f64], theta: &[f64]) -> [f64; 6] {
    let q = db.qtf.as_ref().unwrap();
    core::array::from_fn(|d| {
        let mut f = 0.0;
        for (j, &fj) in idx.iter().enumerate() {
            for (k, &fk) in idx.iter().enumerate() {
                let t = at_cog(db, &q.values[h][fj][fk], d);
                f += amp[j] * amp[k] * (t * C::from_polar(1.0, theta[j] - theta[k])).re;
            }
        }
        f
    })
}

/// (a) The rank-r evaluation against the direct O(N²) double sum, at several times and
/// headings (on a QTF heading, between two, and a mirrored negative one).
#[test]
fn rank_r_evaluation_equals_the_direct_double_sum() {
    let mut db = tanker();
    let md = db.loading_conditions[0].mean_drift.clone().unwrap();
    db.qtf = Some(synthetic(&md));
    let lc = db.loading_conditions[0].clone();
    let q = db.qtf.clone().unwrap();
    // components on the QTF grid (bilinear interpolation is then exact)
    let idx: Vec<usize> =
        (0..q.omega_rad_s.len()).filter(|&f| (0.25..1.9).contains(&q.omega_rad_s[f])).collect();
    let n = idx.len();
    assert!(n >= 20, "{n} grid frequencies");
    let omega: Vec<f64> = idx.iter().map(|&f| q.omega_rad_s[f]).collect();
    let amp: Vec<f64> =
        omega.iter().map(|&w| (2.0 * jonswap(w, 3.0, 9.0, 1.4) * 0.05).sqrt()).collect();
    let phase: Vec<f64> = (0..n).map(|c| (c as f64 * 2.399).rem_euclid(2.0 * PI)).collect();
    let h_s = 0.7;
    for dropped in [0.0, plant::env::waves::QTF_DROPPED_ENERGY] {
        let components = WaveComponents {
            omega: omega.clone(),
            amp: amp.clone(),
            phase: phase.clone(),
            d_omega: vec![0.05; n],
        };
        let mut wf = WaveField::from_components(&db, &lc, components, 0.0, 0.0).unwrap();
        wf.set_slow_drift(&db, &lc, SlowDrift::FullQtf { dropped_energy: dropped }).unwrap();
        wf.set_step(h_s);
        let ranks = wf.qtf_ranks().unwrap();
        let max_rank = ranks.iter().flatten().max().unwrap();
        eprintln!("N = {n}, dropped {dropped:e}: ranks at 130°: {:?}, max {max_rank}", ranks[13]);
        let (mut worst, mut scale) = (0.0f64, 0.0f64);
        let mut step = 0;
        for m in [0usize, 1, 17, 400, 1234] {
            while step < m {
                step += 1;
                wf.advance(step as f64 * h_s, 0.0);
            }
            let t = m as f64 * h_s;
            // the phases at the reference point, which stays at s = 0: θ = ωt + φ
            let theta: Vec<f64> = (0..n).map(|c| omega[c] * t + phase[c]).collect();
            for deg in [130.0f64, 135.0, -30.0] {
                let (h0, h1, w, mirror) = heading_weights(&q.headings_rad, deg.to_radians());
                let a = direct(&db, h0, &idx, &amp, &theta);
                let b = direct(&db, h1, &idx, &amp, &theta);
                let (mut f1, mut f2) = ([0.0; 6], [0.0; 6]);
                wf.loads1(deg.to_radians(), true, &mut f1, &mut f2);
                for d in 0..6 {
                    let s = if mirror { [1.0, -1.0, 1.0, -1.0, 1.0, -1.0][d] } else { 1.0 };
                    let want = s * ((1.0 - w) * a[d] + w * b[d]);
                    worst = worst.max((f2[d] - want).abs());
                    scale = scale.max(want.abs());
                }
                // the reference single-time path agrees too
                let (mut g1, mut g2) = ([0.0; 6], [0.0; 6]);
                wf.loads(0, deg.to_radians(), &mut g1, &mut g2);
                for d in 0..6 {
                    assert!((g2[d] - f2[d]).abs() <= 1e-12 * scale.max(1.0), "{g2:?} {f2:?}");
                }
            }
        }
        eprintln!(
            "dropped {dropped:e}: max |F_r − F_direct| = {worst:.3e}, max |F| = {scale:.3e}, relative {:.3e}",
            worst / scale
        );
        if dropped == 0.0 {
            assert!(worst <= 1e-9 * scale, "relative error {}", worst / scale);
        } else {
            // a-priori bound of the truncation: √(dropped Σλ²) Σ a², Σλ² = ‖T‖²_F
            let a2: f64 = amp.iter().map(|a| a * a).sum();
            let frob = (0..q.headings_rad.len())
                .flat_map(|h| (0..6).map(move |d| (h, d)))
                .map(|(h, d)| {
                    idx.iter()
                        .flat_map(|&j| idx.iter().map(move |&k| (j, k)))
                        .map(|(j, k)| at_cog(&db, &q.values[h][j][k], d).norm_sqr())
                        .sum::<f64>()
                        .sqrt()
                })
                .fold(0.0, f64::max);
            let bound = (dropped).sqrt() * frob * a2;
            assert!(worst <= bound, "error {worst:e} above the truncation bound {bound:e}");
            assert!(*max_rank < n, "nothing truncated (rank {max_rank} of {n})");
        }
    }
}

/// (b) A QTF of Newman's form `½(D_j + D_k)` (rank 2) gives the Newman path's force: the
/// bilinear interpolation, the CoG transform, the heading interpolation and the mirror of
/// the QTF path against those of the drift table.
#[test]
fn newman_form_qtf_gives_the_newman_force() {
    let mut db = tanker();
    let md = db.loading_conditions[0].mean_drift.clone().unwrap();
    db.qtf = Some(Qtf::newman(&md));
    let lc = db.loading_conditions[0].clone();
    let sea = SeaState::jonswap(2.5, 8.0, 1.4, 0.7, 121, 3);
    let mut full = WaveField::new(&db, &lc, &sea, 0.0).unwrap();
    assert!(full.uses_full_qtf());
    assert!(full.qtf_ranks().unwrap().iter().flatten().all(|r| *r <= 2));
    let mut newman = full.clone();
    newman.set_slow_drift(&db, &lc, SlowDrift::Newman).unwrap();
    assert!(!newman.uses_full_qtf());
    for w in [&mut full, &mut newman] {
        w.set_step(0.3);
    }
    let mut scale = 0.0f64;
    let mut worst = 0.0f64;
    for step in 1..=600 {
        let t = step as f64 * 0.3;
        full.advance(t, 0.01 * t);
        newman.advance(t, 0.01 * t);
        if step % 50 != 0 {
            continue;
        }
        for beta in [0.0, 0.7, -1.2, 2.0, 3.0] {
            let (mut a1, mut a2, mut b1, mut b2) = ([0.0; 6], [0.0; 6], [0.0; 6], [0.0; 6]);
            full.loads1(beta, true, &mut a1, &mut a2);
            newman.loads1(beta, true, &mut b1, &mut b2);
            assert_eq!(a1, b1);
            for d in 0..6 {
                worst = worst.max((a2[d] - b2[d]).abs());
                scale = scale.max(b2[d].abs());
            }
        }
    }
    eprintln!("Newman-form QTF: max |ΔF| = {worst:.3e} of max |F| = {scale:.3e}");
    assert!(scale > 1e3 && worst <= 1e-9 * scale, "relative {}", worst / scale);
    let (m1, m2) = (full.mean_drift(0.7), newman.mean_drift(0.7));
    for d in 0..6 {
        assert!((m1[d] - m2[d]).abs() <= 1e-9 * m2.iter().fold(0.0f64, |a, v| a.max(v.abs())));
    }
}

/// Bilinear interpolation of the CoG QTF of heading `h`, DOF `d`, at (ω, ω), clamped.
fn diagonal_at(db: &HydroDatabase, h: usize, d: usize, w: f64) -> f64 {
    let q = db.qtf.as_ref().unwrap();
    let x = &q.omega_rad_s;
    let (i0, i1, t) = if w <= x[0] {
        (0, 0, 0.0)
    } else if w >= x[x.len() - 1] {
        (x.len() - 1, x.len() - 1, 0.0)
    } else {
        let i = x.iter().position(|v| *v > w).unwrap() - 1;
        (i, i + 1, (w - x[i]) / (x[i + 1] - x[i]))
    };
    let v = |j: usize, k: usize| at_cog(db, &q.values[h][j][k], d);
    let z = v(i0, i0) * ((1.0 - t) * (1.0 - t))
        + v(i0, i1) * ((1.0 - t) * t)
        + v(i1, i0) * (t * (1.0 - t))
        + v(i1, i1) * (t * t);
    z.re
}

/// (c) The mean slow-drift force over a long record equals `Σ a_k² T_kk` and
/// `∫ 2 S(ω) T(ω, ω) dω`.
#[test]
fn mean_of_the_qtf_slow_drift_is_the_spectral_mean() {
    let mut db = tanker();
    let md = db.loading_conditions[0].mean_drift.clone().unwrap();
    db.qtf = Some(synthetic(&md));
    let lc = db.loading_conditions[0].clone();
    let (hs, tp, gamma) = (3.0, 9.0, 1.4);
    // on a QTF heading (130°): the test's references need no heading interpolation
    let beta = 130f64.to_radians();
    let h = 13;
    let sea = SeaState::jonswap(hs, tp, gamma, beta, 120, 11);
    let mut wf = WaveField::new(&db, &lc, &sea, 0.0).unwrap();
    assert!(wf.uses_full_qtf());
    let h_s = 0.5;
    wf.set_step(h_s);
    let steps = (6.0 * 3600.0 / h_s) as usize;
    let mut sum = [0.0; 6];
    for s in 0..steps {
        let (mut f1, mut f2) = ([0.0; 6], [0.0; 6]);
        wf.loads1(beta, true, &mut f1, &mut f2);
        for d in 0..6 {
            sum[d] += f2[d];
        }
        wf.advance((s + 1) as f64 * h_s, 0.0);
    }
    let mean = sum.map(|v| v / steps as f64);
    let discrete: [f64; 6] = core::array::from_fn(|d| {
        (0..wf.len()).map(|c| wf.amp[c].powi(2) * diagonal_at(&db, h, d, wf.omega[c])).sum()
    });
    let nq = 20000;
    let dw = (sea.omega_max_rad_s - sea.omega_min_rad_s) / nq as f64;
    let integral: [f64; 6] = core::array::from_fn(|d| {
        (0..nq)
            .map(|i| {
                let w = sea.omega_min_rad_s + (i as f64 + 0.5) * dw;
                2.0 * jonswap(w, hs, tp, gamma) * diagonal_at(&db, h, d, w) * dw
            })
            .sum()
    });
    eprintln!("record mean {mean:.4?}\nΣ a² T_kk   {discrete:.4?}\n∫ 2 S T dω  {integral:.4?}");
    for d in [0, 1, 5] {
        assert!(discrete[d].abs() > 1e3, "DOF {d}: no drift to compare ({})", discrete[d]);
        assert!((mean[d] - discrete[d]).abs() <= 0.05 * discrete[d].abs(), "DOF {d}");
        assert!((mean[d] - integral[d]).abs() <= 0.05 * integral[d].abs(), "DOF {d}");
    }
    let predicted = wf.mean_drift(beta);
    for d in 0..6 {
        assert!((predicted[d] - discrete[d]).abs() <= 1e-3 * discrete[d].abs().max(1.0), "DOF {d}");
    }
}

/// (d) A synthetic WAMIT `.12d` (tests/data/qtf, 5 periods, 2 headings, written half only)
/// imports through `wamit::import` beside the tanker's first-order files, and the plant runs
/// with it.
#[test]
fn synthetic_12d_imports_and_drives_the_plant() {
    let dir = std::env::temp_dir().join(format!("plant-qtf-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for ext in ["1", "3", "hst", "frc", "9"] {
        std::fs::copy(data(&format!("tanker/tanker.{ext}")), dir.join(format!("tanker.{ext}")))
            .unwrap();
    }
    std::fs::copy(data("qtf/synthetic.12d"), dir.join("tanker.12d")).unwrap();
    let db = wamit::import(&dir.join("tanker"), &ImportOptions::default()).unwrap();
    std::fs::remove_dir_all(&dir).ok();
    let q = db.qtf.as_ref().expect("the .12d was imported");
    assert_eq!(q.omega_rad_s.len(), 5);
    assert_eq!(q.headings_rad.len(), 2);
    // ω ascending: 16 s first; sway at 90° for (16 s, 13 s): ρ g T̄ with y flipped to starboard
    let rg = 1025.0 * 9.80665;
    let g = |w: f64| w * w / (1.0 + 0.5 * w * w);
    let (wj, wk) = (2.0 * PI / 16.0, 2.0 * PI / 13.0);
    let re = -1.5 * 0.5 * (g(wj) + g(wk)) * (-((wj - wk) / 0.4f64).powi(2)).exp();
    let im = 0.3 * 1.5 * (g(wj) - g(wk));
    let v = q.values[0][0][1][1];
    assert!((v[0] + re * rg).abs() < 1e-5 * rg && (v[1] + im * rg).abs() < 1e-5 * rg, "{v:?}");
    // the half not in the file is the conjugate
    let u = q.values[0][1][0][1];
    assert!((u[0] - v[0]).abs() < 1e-9 && (u[1] + v[1]).abs() < 1e-9);

    let lc = db.loading_conditions[0].clone();
    let mut cfg = PlantConfig::calm(lc);
    cfg.fit.omega_max_rad_s = Some(2.8);
    cfg.waves = Waves::Irregular(SeaState::jonswap(2.0, 9.0, 1.4, 135f64.to_radians(), 60, 2));
    cfg.wave_ramp_s = 10.0;
    let mut p = Plant::new(&db, &cfg).unwrap();
    let wf = p.wave_field().unwrap();
    assert!(wf.uses_full_qtf());
    eprintln!(
        "ranks per heading (surge, sway, heave, roll, pitch, yaw): {:?}",
        wf.qtf_ranks().unwrap()
    );
    let mut newman_cfg = cfg.clone();
    newman_cfg.slow_drift = SlowDrift::Newman;
    let mut pn = Plant::new(&db, &newman_cfg).unwrap();
    assert!(!pn.wave_field().unwrap().uses_full_qtf());
    for _ in 0..4000 {
        p.step();
        pn.step();
    }
    let (e, en) = (p.eta(), pn.eta());
    assert!(e.iter().chain(p.nu().iter()).all(|v| v.is_finite()), "{e:?}");
    // the QTF and the tanker's own mean drift differ: so do the motions
    assert!((e[0] - en[0]).abs() + (e[1] - en[1]).abs() > 1e-4, "{e:?} vs {en:?}");
}

/// Bad `dropped_energy` is an error naming it.
#[test]
fn bad_dropped_energy_is_rejected() {
    let mut db = tanker();
    let md = db.loading_conditions[0].mean_drift.clone().unwrap();
    db.qtf = Some(Qtf::newman(&md));
    let lc = db.loading_conditions[0].clone();
    let mut wf =
        WaveField::new(&db, &lc, &SeaState::jonswap(2.0, 8.0, 1.4, 0.0, 8, 1), 0.0).unwrap();
    for bad in [-0.1, 1.0, f64::NAN] {
        let e =
            wf.set_slow_drift(&db, &lc, SlowDrift::FullQtf { dropped_energy: bad }).unwrap_err();
        assert!(e.to_string().contains("dropped_energy"), "{e}");
    }
}
