//! Wind gusts: the NPD (Frøya) wind spectrum, discretised into seeded harmonic components.
//!
//! The spectrum (one-sided, m²/s² per Hz) of the longitudinal wind speed at height `z` for the
//! one-hour mean speed `U0` at 10 m, as given in ISO 19901-1:2005 (wind annex, the NPD model),
//! API RP 2A-WSD 21st ed. §2.3.2 and DNV-RP-C205 (2010) §2.3.4 (the Frøya spectrum):
//!
//! `S(f) = 320 (U0/10)² (z/10)^0.45 / (1 + f̃^n)^(5/(3n))`,
//! `f̃ = 172 f (z/10)^(2/3) (U0/10)^(−3/4)`, `n = 0.468`.
//!
//! (The constants also agree with the `ndspec` crate's `froya_1hr`.) The same documents give
//! the turbulence intensity of the model, `I(z) = 0.06 (1 + 0.043 U0) (z/10)^(−0.22)`, so at
//! z = 10 m the standard deviation `σ = 0.06 (1 + 0.043 U0) U0` ([`npd_std_dev`]). The two
//! relations are only roughly consistent: the spectrum integrated over 1/3600–0.5 Hz gives a σ
//! 0.94–1.11 times the formula's for U0 = 5–40 m/s at 10 m (`tests/gusts.rs`), and the spectrum's σ falls with height as `z^−0.11`, the formula's as
//! `z^−0.22`.
//!
//! Only the longitudinal component (along the mean wind direction) is modelled, and the gust
//! speed is the same at every point of the barge (no spatial coherence): `u(t) = U + Σ a_k
//! cos(2π f_k t + φ_k)`, `a_k = √(2 S(f_k) Δf_k)`. The band is cut into logarithmically spaced
//! bins (the spectrum is steep at the low end, where equal bins would put most of the variance
//! in one component); each component's frequency is uniformly random inside its bin, so the
//! record does not repeat and `E[a_k²/2] = ∫_bin S df` exactly; its phase is uniformly random.

use crate::error::{PlantError, Result};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::f64::consts::PI;

/// The NPD spectrum's exponent `n`.
pub const NPD_N: f64 = 0.468;

/// NPD (Frøya) spectral density `S(f)` (m²/s² per Hz, one-sided) of the longitudinal wind
/// speed at height `z_m` for the one-hour mean speed `u0_mps` at 10 m (module docs). Zero for
/// `u0_mps ≤ 0`.
pub fn npd_spectrum(f_hz: f64, u0_mps: f64, z_m: f64) -> f64 {
    if u0_mps <= 0.0 {
        return 0.0;
    }
    let u = u0_mps / 10.0;
    let z = z_m / 10.0;
    let ft = 172.0 * f_hz * z.powf(2.0 / 3.0) * u.powf(-0.75);
    320.0 * u * u * z.powf(0.45) / (1.0 + ft.powf(NPD_N)).powf(5.0 / (3.0 * NPD_N))
}

/// The NPD model's standard deviation of the wind speed, `σ = 0.06 (1 + 0.043 U0) U0
/// (z/10)^(−0.22)` (m/s): the turbulence intensity of the module docs times `U0` (exact at
/// z = 10 m, where the mean speed at z is U0).
pub fn npd_std_dev(u0_mps: f64, z_m: f64) -> f64 {
    0.06 * (1.0 + 0.043 * u0_mps) * u0_mps * (z_m / 10.0).powf(-0.22)
}

/// Gusts on the mean wind: the NPD spectrum discretised into seeded components.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GustConfig {
    /// Seed of the random frequencies (within their bins) and phases.
    pub seed: u64,
    /// Height `z` of the spectrum (m). Default 10 m, the height of the mean speed.
    pub height_m: f64,
    /// Number of harmonic components (≥ 1). Default 100.
    pub n_components: usize,
    /// Lowest frequency (Hz). Default 1/3600 Hz: slower changes are changes of the one-hour
    /// mean, not gusts about it.
    pub f_min_hz: f64,
    /// Highest frequency (Hz). Default 0.5 Hz (well above the barge's horizontal response).
    pub f_max_hz: f64,
}

impl GustConfig {
    /// The defaults (10 m, 100 components, 1/3600–0.5 Hz) with `seed`.
    pub fn npd(seed: u64) -> Self {
        GustConfig {
            seed,
            height_m: 10.0,
            n_components: 100,
            f_min_hz: 1.0 / 3600.0,
            f_max_hz: 0.5,
        }
    }

    /// Checks every value; the message names the field (`wind_gusts.<field>`).
    pub fn validate(&self) -> Result<()> {
        let bad = |m: String| Err(PlantError::invalid(m));
        if !(self.height_m.is_finite() && self.height_m > 0.0) {
            return bad(format!("wind_gusts.height_m = {}: must be finite and > 0", self.height_m));
        }
        if self.n_components == 0 {
            return bad("wind_gusts.n_components = 0: must be >= 1".into());
        }
        if !(self.f_min_hz.is_finite() && self.f_min_hz > 0.0) {
            return bad(format!("wind_gusts.f_min_hz = {}: must be finite and > 0", self.f_min_hz));
        }
        if !(self.f_max_hz.is_finite() && self.f_max_hz > self.f_min_hz) {
            return bad(format!(
                "wind_gusts.f_max_hz = {}: must be finite and > f_min_hz = {}",
                self.f_max_hz, self.f_min_hz
            ));
        }
        Ok(())
    }
}

/// The gusty wind speed `u(t) = U + Σ a_k cos(ω_k t + φ_k)` (module docs), evaluated by phasor
/// rotation once per plant step (no allocation, no trigonometry except at re-synchronisation).
#[derive(Debug, Clone)]
pub struct GustField {
    mean_mps: f64,
    omega: Vec<f64>,
    amp: Vec<f64>,
    phase: Vec<f64>,
    /// phasors `a e^{i(ωt + φ)}` at the current time
    wr: Vec<f64>,
    wi: Vec<f64>,
    /// `e^{iωh/2}` and `e^{iωh}`, real and imaginary parts
    half_r: Vec<f64>,
    half_i: Vec<f64>,
    full_r: Vec<f64>,
    full_i: Vec<f64>,
    now_mps: f64,
    steps_since_sync: u32,
}

impl GustField {
    /// Steps between exact re-synchronisations of the phasors.
    pub const RESYNC_STEPS: u32 = 2000;

    /// Components for the mean speed `mean_mps` (taken as the one-hour mean at 10 m) and `cfg`;
    /// the phasors at t = 0 and a step of 0 (set it with [`GustField::set_step`]).
    pub fn new(mean_mps: f64, cfg: &GustConfig) -> Result<Self> {
        if !(mean_mps.is_finite() && mean_mps >= 0.0) {
            return Err(PlantError::invalid(format!(
                "wind.speed_mps = {mean_mps}: must be finite and >= 0 for gusts"
            )));
        }
        cfg.validate()?;
        let n = cfg.n_components;
        let mut rng = ChaCha8Rng::seed_from_u64(cfg.seed);
        let ratio = (cfg.f_max_hz / cfg.f_min_hz).powf(1.0 / n as f64);
        let mut omega = Vec::with_capacity(n);
        let mut amp = Vec::with_capacity(n);
        let mut phase = Vec::with_capacity(n);
        for c in 0..n {
            let lo = cfg.f_min_hz * ratio.powi(c as i32);
            let hi = if c + 1 == n { cfg.f_max_hz } else { lo * ratio };
            let f = lo + (hi - lo) * rng.random::<f64>();
            omega.push(2.0 * PI * f);
            amp.push((2.0 * npd_spectrum(f, mean_mps, cfg.height_m) * (hi - lo)).sqrt());
            phase.push(rng.random::<f64>() * 2.0 * PI);
        }
        let mut g = GustField {
            mean_mps,
            omega,
            amp,
            phase,
            wr: vec![0.0; n],
            wi: vec![0.0; n],
            half_r: vec![1.0; n],
            half_i: vec![0.0; n],
            full_r: vec![1.0; n],
            full_i: vec![0.0; n],
            now_mps: mean_mps,
            steps_since_sync: 0,
        };
        g.sync(0.0);
        Ok(g)
    }

    /// Set the step length used by [`GustField::step`].
    pub fn set_step(&mut self, h_s: f64) {
        for c in 0..self.omega.len() {
            (self.half_i[c], self.half_r[c]) = (0.5 * self.omega[c] * h_s).sin_cos();
            (self.full_i[c], self.full_r[c]) = (self.omega[c] * h_s).sin_cos();
        }
    }

    /// Recompute the phasors exactly at time `t_s`.
    pub fn sync(&mut self, t_s: f64) {
        let mut sum = 0.0;
        for c in 0..self.omega.len() {
            let (s, co) = (self.omega[c] * t_s + self.phase[c]).sin_cos();
            self.wr[c] = self.amp[c] * co;
            self.wi[c] = self.amp[c] * s;
            sum += self.wr[c];
        }
        self.now_mps = self.mean_mps + sum;
        self.steps_since_sync = 0;
    }

    /// The wind speed at the start, middle and end of the step from the current time, and the
    /// phasors moved on to its end (`t_next_s`, used for the periodic exact
    /// re-synchronisation). No allocation.
    pub fn step(&mut self, t_next_s: f64) -> [f64; 3] {
        // four partial sums per stage (lanes `c % 4`), so that the loop vectorises
        let (mut s0, mut s1, mut s2) = ([0.0; 4], [0.0; 4], [0.0; 4]);
        let n = self.wr.len();
        for base in (0..n).step_by(4) {
            for l in 0..4.min(n - base) {
                let c = base + l;
                let (wr, wi) = (self.wr[c], self.wi[c]);
                s0[l] += wr;
                s1[l] += wr * self.half_r[c] - wi * self.half_i[c];
                let r = wr * self.full_r[c] - wi * self.full_i[c];
                let i = wr * self.full_i[c] + wi * self.full_r[c];
                s2[l] += r;
                self.wr[c] = r;
                self.wi[c] = i;
            }
        }
        let sum = |s: [f64; 4]| (s[0] + s[1]) + (s[2] + s[3]);
        let (s0, s1, s2) = (sum(s0), sum(s1), sum(s2));
        let u = self.mean_mps;
        let out = [u + s0, u + s1, u + s2];
        self.now_mps = u + s2;
        self.steps_since_sync += 1;
        if self.steps_since_sync >= Self::RESYNC_STEPS {
            self.sync(t_next_s);
        }
        out
    }

    /// The wind speed at the current time (m/s).
    pub fn now_mps(&self) -> f64 {
        self.now_mps
    }

    /// The wind speed at time `t_s` (m/s), summed exactly (for checks; allocation-free but
    /// with one cosine per component).
    pub fn speed_at(&self, t_s: f64) -> f64 {
        let sum: f64 = self
            .omega
            .iter()
            .zip(&self.amp)
            .zip(&self.phase)
            .map(|((w, a), p)| a * (w * t_s + p).cos())
            .sum();
        self.mean_mps + sum
    }

    /// The mean speed `U` (m/s).
    pub fn mean_mps(&self) -> f64 {
        self.mean_mps
    }

    /// Standard deviation of the discretised gusts, `√(Σ a_k² / 2)` (m/s).
    pub fn std_dev_mps(&self) -> f64 {
        (0.5 * self.amp.iter().map(|a| a * a).sum::<f64>()).sqrt()
    }

    /// Component frequencies (Hz).
    pub fn frequencies_hz(&self) -> impl Iterator<Item = f64> + '_ {
        self.omega.iter().map(|w| w / (2.0 * PI))
    }

    /// Component amplitudes `a_k` (m/s).
    pub fn amplitudes_mps(&self) -> &[f64] {
        &self.amp
    }

    /// Number of components.
    pub fn len(&self) -> usize {
        self.omega.len()
    }

    /// Whether there are no components.
    pub fn is_empty(&self) -> bool {
        self.omega.is_empty()
    }
}
