//! Wind: the mean speed profile over height, the blocks it loads, and gusts.
//!
//! # Mean wind profile and loaded blocks
//!
//! The wind speed of the scenario, `U10`, is the 10-minute mean at the reference height of
//! 10 m above the still-water level. Over height it follows the power law of DNV-RP-C205
//! (§2.3.2, wind profiles), `U(z) = U10 (z / 10 m)^α`, with α = 0.12, the exponent its table of
//! terrain roughness gives for the open sea with waves;
//! [`WindProfile::open_sea`]. `α = 0` is a uniform wind.
//!
//! Each part of the vessel above water is a [`WindBlock`]: a box with its own projected areas,
//! height range `[z_b, z_t]` above the water, longitudinal position and drag coefficients. Its
//! load at rest is `½ ρ C A U_e²` with the mean dynamic pressure over its height,
//! `U_e² = (1/(z_t − z_b)) ∫ U(z)² dz = U10² (10/(z_t − z_b)) [ζ_t^(1+2α) − ζ_b^(1+2α)]/(1+2α)`
//! (`ζ = z/10`), applied at the centre of pressure
//! `z_p = ∫ z U² dz / ∫ U² dz = 10 (1+2α)/(2+2α) [ζ_t^(2+2α) − ζ_b^(2+2α)]/[ζ_t^(1+2α) − ζ_b^(1+2α)]`.
//! The block becomes a [`DragPart`] whose flow speed is `U_e/U10` times the wind's
//! ([`DragPart::speed_factor`]); the relative wind of the part is that speed along the wind's
//! direction minus the barge's velocity. Gusts ([`GustField`]) scale with the profile the same
//! way (a constant turbulence intensity over the block).
//!
//! # Gusts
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
use crate::loads::DragPart;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::f64::consts::PI;

/// Reference height of the scenario's wind speed (m above the still-water level).
pub const WIND_REFERENCE_HEIGHT_M: f64 = 10.0;

/// The mean wind speed over height (module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WindProfile {
    /// Power-law exponent α (-): `U(z) = U10 (z/10 m)^α`; 0 is a uniform wind.
    pub exponent: f64,
}

impl WindProfile {
    /// DNV-RP-C205's exponent for the open sea with waves, α = 0.12.
    pub fn open_sea() -> Self {
        WindProfile { exponent: 0.12 }
    }

    /// The same speed at every height.
    pub fn uniform() -> Self {
        WindProfile { exponent: 0.0 }
    }

    /// Checks the exponent; the message names `field`.
    pub fn validate(&self, field: &str) -> Result<()> {
        if !(self.exponent.is_finite() && (0.0..=0.5).contains(&self.exponent)) {
            return Err(PlantError::invalid(format!(
                "{field} = {}: the wind profile exponent must be in [0, 0.5] (0.12 open sea)",
                self.exponent
            )));
        }
        Ok(())
    }

    /// `U(z)/U10` at `z_m` above the water.
    pub fn speed_ratio(&self, z_m: f64) -> f64 {
        (z_m.max(0.0) / WIND_REFERENCE_HEIGHT_M).powf(self.exponent)
    }

    /// Over the heights `[z_bottom_m, z_top_m]` above the water: the mean of `(U/U10)²` and the
    /// centre of pressure `∫ z U² dz / ∫ U² dz` (m above the water), in closed form (module
    /// docs). `z_top_m > z_bottom_m ≥ 0`.
    pub fn pressure_over(&self, z_bottom_m: f64, z_top_m: f64) -> (f64, f64) {
        let h = WIND_REFERENCE_HEIGHT_M;
        let p = 2.0 * self.exponent;
        let (zb, zt) = (z_bottom_m / h, z_top_m / h);
        let i0 = h * (zt.powf(1.0 + p) - zb.powf(1.0 + p)) / (1.0 + p);
        let i1 = h * h * (zt.powf(2.0 + p) - zb.powf(2.0 + p)) / (2.0 + p);
        (i0 / (z_top_m - z_bottom_m), i1 / i0)
    }
}

/// A part of the vessel above water loaded by the wind: a box with its projected areas, height
/// range, position along the hull and drag coefficients (module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct WindBlock {
    /// What the block is (for messages and reports).
    pub name: String,
    /// Length along the hull (m): the lateral projected area is `length × height`.
    pub length_m: f64,
    /// Breadth across the hull (m): the frontal projected area is `breadth × height`.
    pub breadth_m: f64,
    /// Lowest height above the still-water level (m).
    pub z_bottom_m: f64,
    /// Highest height above the still-water level (m).
    pub z_top_m: f64,
    /// Centre of the lateral area forward of the stern (m).
    pub x_from_stern_m: f64,
    /// Drag (shape) coefficient for wind along the hull (-).
    pub cx: f64,
    /// Drag (shape) coefficient for wind across the hull (-).
    pub cy: f64,
}

impl WindBlock {
    /// The loaded part at the CoG `lcg_from_stern_m` forward of the stern and `vcg_m` above
    /// the water: its areas, the profile's speed factor over its height, and its centre of
    /// pressure as lever arms about the CoG.
    pub fn drag_part(
        &self,
        profile: &WindProfile,
        lcg_from_stern_m: f64,
        vcg_m: f64,
    ) -> Result<DragPart> {
        let ok = |v: f64| v.is_finite() && v > 0.0;
        if !(ok(self.length_m)
            && ok(self.breadth_m)
            && ok(self.cx)
            && ok(self.cy)
            && self.z_bottom_m.is_finite()
            && self.z_bottom_m >= 0.0
            && self.z_top_m.is_finite()
            && self.z_top_m > self.z_bottom_m
            && self.x_from_stern_m.is_finite())
        {
            return Err(PlantError::invalid(format!(
                "wind block `{}`: sizes and coefficients must be > 0 and 0 <= z_bottom < z_top: {self:?}",
                self.name
            )));
        }
        let height = self.z_top_m - self.z_bottom_m;
        let (mean_sq, z_p) = profile.pressure_over(self.z_bottom_m, self.z_top_m);
        Ok(DragPart {
            frontal_area_m2: self.breadth_m * height,
            lateral_area_m2: self.length_m * height,
            cx: self.cx,
            cy: self.cy,
            x_from_cog_m: self.x_from_stern_m - lcg_from_stern_m,
            z_from_cog_m: -(z_p - vcg_m),
            speed_factor: mean_sq.sqrt(),
        })
    }
}

/// The T-U barge's parts above water, with the topside's centre `topside_x_from_stern_m`
/// forward of the stern.
///
/// - Topside (paper Table 2): 62 m long, 51 m wide, 30 m high, its centre of gravity 40.54 m
///   above the water, taken as the middle of the block: 25.54–55.54 m above the water.
/// - Hull freeboard (assumption of the reference hull, docs/MODEL.md §2): 4.3 m (a 12 m deep
///   hull at 7.7 m draft) over the 180 m length, its lateral centre at mid-length; the frontal
///   area is the widest section, the 58 m stern.
/// - Shape coefficient 1.0 for both blocks both ways (DNV-RP-C205 §5.4: wind on bluff
///   rectangular bodies). The deck support frame between the hull and the topside is not
///   loaded (its open framing is not described by the paper).
pub fn tu_barge_wind_blocks(topside_x_from_stern_m: f64) -> [WindBlock; 2] {
    [
        WindBlock {
            name: "topside".into(),
            length_m: 62.0,
            breadth_m: 51.0,
            z_bottom_m: 40.54 - 15.0,
            z_top_m: 40.54 + 15.0,
            x_from_stern_m: topside_x_from_stern_m,
            cx: 1.0,
            cy: 1.0,
        },
        WindBlock {
            name: "hull freeboard".into(),
            length_m: 180.0,
            breadth_m: 58.0,
            z_bottom_m: 0.0,
            z_top_m: 4.3,
            x_from_stern_m: 90.0,
            cx: 1.0,
            cy: 1.0,
        },
    ]
}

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

#[cfg(test)]
mod profile_tests {
    use super::*;

    /// The closed forms of `WindProfile::pressure_over` against a midpoint-rule integration.
    #[test]
    fn pressure_over_matches_numerical_integration() {
        for (alpha, z0, z1) in
            [(0.12, 25.54, 55.54), (0.12, 0.0, 4.3), (0.0, 3.0, 7.0), (0.3, 1.0, 80.0)]
        {
            let p = WindProfile { exponent: alpha };
            let n = 200_000;
            let h = (z1 - z0) / n as f64;
            let (mut i0, mut i1) = (0.0, 0.0);
            for k in 0..n {
                let z = z0 + h * (k as f64 + 0.5);
                let u2 = p.speed_ratio(z).powi(2);
                i0 += u2 * h;
                i1 += z * u2 * h;
            }
            let (mean_sq, zp) = p.pressure_over(z0, z1);
            assert!((mean_sq - i0 / (z1 - z0)).abs() < 1e-6 * mean_sq, "{alpha} {z0} {z1}");
            assert!((zp - i1 / i0).abs() < 1e-6 * zp, "{alpha} {z0} {z1}: {zp}");
        }
        // uniform: the mean is 1 and the centre the middle
        let (m, zp) = WindProfile::uniform().pressure_over(2.0, 6.0);
        assert!((m - 1.0).abs() < 1e-15 && (zp - 4.0).abs() < 1e-12);
    }

    #[test]
    fn bad_profiles_and_blocks_are_refused_naming_them() {
        let e = WindProfile { exponent: -0.1 }.validate("environment.wind_profile_exponent");
        assert!(e.unwrap_err().to_string().contains("environment.wind_profile_exponent"));
        assert!(WindProfile { exponent: f64::NAN }.validate("x").is_err());
        let mut b = tu_barge_wind_blocks(120.0)[0].clone();
        b.z_top_m = b.z_bottom_m;
        let e = b.drag_part(&WindProfile::open_sea(), 86.0, 8.5).unwrap_err().to_string();
        assert!(e.contains("topside"), "{e}");
    }

    /// A block's part: the lever arms from the block's position and the CoG, and the speed
    /// factor from the profile (above 1 for a block above the reference height).
    #[test]
    fn block_part_arms_and_speed_factor() {
        let [top, hull] = tu_barge_wind_blocks(120.0);
        let p = WindProfile::open_sea();
        let t = top.drag_part(&p, 86.422, 8.56).unwrap();
        assert!((t.x_from_cog_m - 33.578).abs() < 1e-9);
        assert!((t.lateral_area_m2 - 62.0 * 30.0).abs() < 1e-9);
        assert!(t.z_from_cog_m < -32.0 && t.z_from_cog_m > -33.0, "{}", t.z_from_cog_m);
        // about the profile's speed ratio at the block's middle, (40.54/10)^0.12 = 1.183
        assert!(t.speed_factor > 1.17 && t.speed_factor < 1.19, "{}", t.speed_factor);
        let h = hull.drag_part(&p, 86.422, 8.56).unwrap();
        assert!(h.speed_factor < 0.9 && h.z_from_cog_m > 0.0);
    }
}
