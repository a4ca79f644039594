//! Wind gusts (`plant::env::wind`): the NPD spectrum against its closed-form integral and the NPD
//! standard deviation, the discretisation, the time series' statistics, the plant's wind load
//! under gusts against the analytic mean of a quadratic load, seeds, and bad input.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use plant::env::wind::{GustConfig, GustField, NPD_N, npd_spectrum, npd_std_dev};
use plant::hydro::wamit::{self, ImportOptions};
use plant::{FlowConfig, Plant, PlantConfig};
use std::f64::consts::PI;
use std::path::Path;

/// Γ(x) for x > 0.5, Lanczos (g = 7, 9 terms; relative error below 1e-13).
fn gamma(x: f64) -> f64 {
    const C: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    let x = x - 1.0;
    let mut a = C[0];
    for (i, c) in C.iter().enumerate().skip(1) {
        a += c / (x + i as f64);
    }
    let t = x + 7.5;
    (2.0 * PI).sqrt() * t.powf(x + 0.5) * (-t).exp() * a
}

/// ∫ S(f) df from `f0` to `f1` (Hz), Simpson's rule in ln f.
fn integral(u0: f64, z: f64, f0: f64, f1: f64) -> f64 {
    let n = 40_000;
    let (a, b) = (f0.ln(), f1.ln());
    let h = (b - a) / n as f64;
    let g = |s: f64| {
        let f = s.exp();
        npd_spectrum(f, u0, z) * f
    };
    let mut sum = g(a) + g(b);
    for i in 1..n {
        sum += g(a + h * i as f64) * if i % 2 == 1 { 4.0 } else { 2.0 };
    }
    sum * h / 3.0
}

/// (a) The spectrum integrates to its closed form: with `x = f̃`, `∫₀^∞ (1 + x^n)^(−5/(3n)) dx =
/// (1/n) B(1/n, 2/(3n))`, so `σ² = 320 (U0/10)² (z/10)^0.45 (1/n) B(1/n, 2/(3n)) / (172
/// (z/10)^(2/3) (U0/10)^(−3/4))`. And over 1/3600–0.5 Hz at 10 m it gives the NPD standard
/// deviation `0.06 (1 + 0.043 U0) U0` within the two published relations' own mismatch (the
/// ratios, printed, are 0.94–1.11 for U0 = 5–40 m/s; the module docs say so).
#[test]
fn spectrum_integrates_to_closed_form_and_npd_std_dev() {
    let n = NPD_N;
    let beta = gamma(1.0 / n) * gamma(2.0 / (3.0 * n)) / gamma(5.0 / (3.0 * n));
    for (u0, z) in [(5.0f64, 10.0f64), (15.0, 10.0), (30.0, 10.0), (15.0, 40.0), (40.0, 25.0)] {
        let (u, zz) = (u0 / 10.0, z / 10.0);
        let exact =
            320.0 * u * u * zz.powf(0.45) * beta / n / (172.0 * zz.powf(2.0 / 3.0) * u.powf(-0.75));
        let num = integral(u0, z, 1e-9, 1e6);
        assert!((num / exact - 1.0).abs() < 1e-3, "U0 {u0} z {z}: {num} vs {exact}");
    }
    for u0 in [5.0, 10.0, 15.0, 20.0, 30.0, 40.0] {
        let sigma = integral(u0, 10.0, 1.0 / 3600.0, 0.5).sqrt();
        let ratio = sigma / npd_std_dev(u0, 10.0);
        println!("U0 {u0}: σ(spectrum, 1/3600–0.5 Hz) / σ(NPD formula) = {ratio:.3}");
        assert!((ratio - 1.0).abs() < 0.12, "U0 {u0}: ratio {ratio}");
    }
}

/// The discretisation is unbiased: `E[a_k²/2] = ∫_bin S df` for a frequency uniform in its bin,
/// so over many seeds the mean of `Σ a_k²/2 / ∫_band S df` is 1; each seed's ratio is close
/// to 1 (the spectrum varies by at most 13 % within one of the 100 logarithmic bins).
#[test]
fn discretisation_is_unbiased() {
    let u0 = 15.0;
    let band = integral(u0, 10.0, 1.0 / 3600.0, 0.5);
    let mut ratios = Vec::new();
    for seed in 0..200 {
        let g = GustField::new(u0, &GustConfig::npd(seed)).unwrap();
        ratios.push(g.std_dev_mps().powi(2) / band);
    }
    let mean = ratios.iter().sum::<f64>() / ratios.len() as f64;
    let (lo, hi) = ratios.iter().fold((f64::MAX, f64::MIN), |(a, b), r| (a.min(*r), b.max(*r)));
    println!("Σa²/2 / ∫S: mean {mean:.4}, range {lo:.4}–{hi:.4} over 200 seeds");
    assert!((mean - 1.0).abs() < 0.005, "mean {mean}");
    assert!(lo > 0.95 && hi < 1.05, "range {lo}–{hi}");
}

/// The sampling error of a record of length `t` of the harmonic sum `u' = Σ a_k cos(ω_k t + φ_k)`
/// over its independent uniform phases (frequencies given), exactly: the standard deviation
/// of the record mean `⟨u'⟩` and of `⟨(U + u')²⟩ − (U² + σ²)`. With `s(x) = sin x / x`, the
/// record mean of `cos(ωt + c)`, `c` uniform, has variance `s(ωT/2)²/2`; `u'²` expands into
/// `σ² + Σ a_k²/2 cos 2θ_k + Σ_{j<k} a_j a_k (cos(θ_j − θ_k) + cos(θ_j + θ_k))`, and all these
/// cosines and those of `2 U u'` are uncorrelated.
fn sampling_sd(g: &GustField, u: f64, t: f64) -> (f64, f64) {
    let w: Vec<f64> = g.frequencies_hz().map(|f| 2.0 * PI * f).collect();
    let a = g.amplitudes_mps();
    let s2 = |x: f64| if x == 0.0 { 1.0 } else { (x.sin() / x).powi(2) };
    let var_mean: f64 = w.iter().zip(a).map(|(w, a)| 0.5 * a * a * s2(0.5 * w * t)).sum();
    let mut var_sq = 4.0 * u * u * var_mean;
    for k in 0..w.len() {
        var_sq += 0.125 * a[k].powi(4) * s2(w[k] * t);
        for j in 0..k {
            let p = (a[j] * a[k]).powi(2);
            var_sq += 0.5 * p * (s2(0.5 * (w[j] - w[k]) * t) + s2(0.5 * (w[j] + w[k]) * t));
        }
    }
    (var_mean.sqrt(), var_sq.sqrt())
}

/// Statistics of one record of length `t_s` (step `h_s`) stepped as the plant steps it: the
/// sample mean, the mean of `(u − U)²`, and the largest difference from the exact sum.
fn record(g: &mut GustField, h_s: f64, t_s: f64) -> (f64, f64, f64) {
    g.set_step(h_s);
    g.sync(0.0);
    let n = (t_s / h_s).round() as usize;
    let (mut s1, mut s2, mut err) = (0.0, 0.0, 0.0f64);
    for i in 0..n {
        let t = i as f64 * h_s;
        let u = g.step(t + h_s);
        if i % 997 == 0 {
            err = err.max((u[0] - g.speed_at(t)).abs());
            err = err.max((u[1] - g.speed_at(t + 0.5 * h_s)).abs());
            err = err.max((u[2] - g.speed_at(t + h_s)).abs());
        }
        s1 += u[0];
        s2 += (u[0] - g.mean_mps()).powi(2);
    }
    (s1 / n as f64, s2 / n as f64, err)
}

/// (b) A 3 h record (U = 15 m/s) has mean U within the exact bound of a harmonic sum's sample
/// mean, `Σ 2 a_k / (ω_k T)` (one component's mean over T is `a (sin(ωT + φ) − sin φ) / (ωT)`),
/// and mean square about U equal to `σ² = Σ a_k²/2` within four standard deviations of its
/// sampling error over the random phases ([`sampling_sd`]; the `2 U u'` part left out, the
/// deviation taken about U). The phasor stepping matches the exact sum to 1e-9 m/s.
#[test]
fn time_series_has_the_mean_and_spectral_variance() {
    let u0 = 15.0;
    let t = 3.0 * 3600.0;
    let mut g = GustField::new(u0, &GustConfig::npd(11)).unwrap();
    let (mean, var, err) = record(&mut g, 0.05, t);
    let sigma2 = g.std_dev_mps().powi(2);
    let mean_bound: f64 =
        g.frequencies_hz().zip(g.amplitudes_mps()).map(|(f, a)| 2.0 * a / (2.0 * PI * f * t)).sum();
    // the `2 U u'` part is absent from a deviation about U: take U = 0 in the error
    let (_, var_sd) = sampling_sd(&g, 0.0, t);
    println!(
        "mean {mean:.4} (U {u0}, bound ±{mean_bound:.4}); variance {var:.4} vs Σa²/2 {sigma2:.4} (σ {:.3}, NPD formula {:.3}); 4 s.e. {:.4}; phasor error {err:.2e}",
        sigma2.sqrt(),
        npd_std_dev(u0, 10.0),
        4.0 * var_sd
    );
    assert!(err < 1e-9, "phasor error {err}");
    assert!((mean - u0).abs() <= mean_bound, "mean {mean}");
    assert!((var - sigma2).abs() < 4.0 * var_sd, "variance {var} vs {sigma2}");
}

/// (d) The same seed gives the same series bit for bit; another seed another series.
#[test]
fn seeds() {
    let series = |seed| {
        let mut g = GustField::new(12.0, &GustConfig::npd(seed)).unwrap();
        g.set_step(0.05);
        (0..2000).map(|i| g.step((i + 1) as f64 * 0.05)[0]).collect::<Vec<_>>()
    };
    assert_eq!(series(5), series(5));
    let (a, b) = (series(5), series(6));
    let diff = a.iter().zip(&b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
    assert!(diff > 0.1, "seeds 5 and 6 differ by only {diff} m/s");
}

/// (e) Bad gust configurations are refused, naming the field.
#[test]
fn bad_config_names_the_field() {
    let ok = GustConfig::npd(1);
    let cases = [
        (GustConfig { height_m: f64::NAN, ..ok }, "height_m"),
        (GustConfig { height_m: -10.0, ..ok }, "height_m"),
        (GustConfig { n_components: 0, ..ok }, "n_components"),
        (GustConfig { f_min_hz: 0.0, ..ok }, "f_min_hz"),
        (GustConfig { f_min_hz: f64::INFINITY, ..ok }, "f_min_hz"),
        (GustConfig { f_max_hz: 1e-4, ..ok }, "f_max_hz"),
        (GustConfig { f_max_hz: f64::NAN, ..ok }, "f_max_hz"),
    ];
    for (cfg, field) in cases {
        let e = GustField::new(10.0, &cfg).unwrap_err().to_string();
        assert!(e.contains(field), "{field}: {e}");
    }
    for u in [f64::NAN, -1.0] {
        let e = GustField::new(u, &ok).unwrap_err().to_string();
        assert!(e.contains("wind.speed_mps"), "{e}");
    }
}

fn tanker() -> plant::HydroDatabase {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/tanker/tanker");
    wamit::import(&p, &ImportOptions::default()).unwrap()
}

/// (c) In the plant, barge held still in calm water, beam wind of 20 m/s at 10 m: the sway wind load
/// follows the gusty speed quadratically at every step (`F0 u|u| / U²`, `u` the exact sum at
/// that time), the sensor reports that speed, and over 6 h the mean load exceeds the mean-wind
/// load by the analytic factor of a quadratic load, `E[(U + u')²] / U² = 1 + σ²/U²`, within
/// four standard deviations of the exact random-phase sampling error of `⟨(U + u')²⟩`
/// ([`sampling_sd`]). Bad gusts are refused by `Plant::new`, naming the field.
#[test]
fn plant_mean_wind_load_grows_by_one_plus_sigma2_over_u2() {
    let db = tanker();
    let lc = db.loading_conditions[0].clone();
    let u0 = 20.0;
    let mut cfg = PlantConfig::calm(lc);
    // heading 270°: from port to starboard, so the sway load is positive
    cfg.wind = FlowConfig::tu_barge_wind(u0, 1.5 * PI, 123.0 + 33.4, 123.0, 8.56).unwrap();
    let f0 = Plant::new(&db, &cfg).unwrap().wind_load()[1];
    assert!(f0 > 1e5, "beam wind load {f0}");
    cfg.wind_gusts = Some(GustConfig { n_components: 0, ..GustConfig::npd(3) });
    let e = Plant::new(&db, &cfg).unwrap_err().to_string();
    assert!(e.contains("wind_gusts.n_components"), "{e}");
    cfg.wind_gusts = Some(GustConfig::npd(3));
    let mut p = Plant::new(&db, &cfg).unwrap();
    let eta0 = p.eta();
    let t = 6.0 * 3600.0;
    let n = (t / cfg.h_s).round() as usize;
    let mut sum = 0.0;
    let mut worst = 0.0f64;
    for i in 0..n {
        let ti = i as f64 * cfg.h_s;
        let u = p.gust_field().unwrap().speed_at(ti);
        let f = p.wind_load()[1];
        worst = worst.max((f - f0 * u * u.abs() / (u0 * u0)).abs() / f0);
        worst = worst.max((p.wind_speed_mps() - u).abs());
        let s = p.sensor_sample(0, 0);
        assert!((f64::from(s.wind_speed_mps) - u.abs()).abs() < 1e-4 * u0);
        sum += f;
        p.step();
        p.set_state(eta0, [0.0; 6]);
    }
    let ratio = sum / n as f64 / f0;
    let g = p.gust_field().unwrap();
    let sigma2 = g.std_dev_mps().powi(2);
    let tol = 4.0 * sampling_sd(g, u0, t).1 / (u0 * u0);
    let expect = 1.0 + sigma2 / (u0 * u0);
    println!(
        "mean load / mean-wind load {ratio:.5}, 1 + σ²/U² = {expect:.5} (σ {:.3} m/s), tolerance ±{tol:.5}; worst per-step error {worst:.2e}",
        sigma2.sqrt()
    );
    assert!(worst < 1e-9, "per-step load/speed error {worst}");
    assert!((ratio - expect).abs() < tol, "ratio {ratio} vs {expect} ± {tol}");
    assert!(tol < 0.5 * (expect - 1.0), "tolerance {tol} does not resolve the gust effect");
}
