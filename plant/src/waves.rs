//! Wave loads: JONSWAP spectrum, first-order excitation and slow drift (Newman's
//! approximation), MODEL.md §3.
//!
//! Wave elevation at an earth point `p` (NED, m): `η(p, t) = Σ a_k cos(ω_k t + φ_k − k_k p·d)`,
//! `d = (cos χ, sin χ)` the propagation direction in the earth frame, `χ = ψ₀ − β` (β in the
//! database's WAMIT convention relative to the barge's initial heading ψ₀; y starboard flips
//! the sense of rotation). First-order force at the CoG:
//! `F₁ = Σ a_k Re{X_k(β_rel) e^{i(ω_k t + φ_k − k_k s)}}` with `s = p_ref·d` (reference point
//! of the database) and `β_rel = β − (ψ − ψ₀)`.
//!
//! Slow drift, Newman's approximation in its arithmetic-mean form `T_jk ≈ ½(D_j + D_k)`:
//! `F₂ = Σ_j Σ_k a_j a_k ½(D_j + D_k) cos(θ_j − θ_k) = Re{P Q̄}`, `P = Σ a_j D_j e^{iθ_j}`,
//! `Q = Σ a_k e^{iθ_k}`, which costs O(N) per evaluation. Its mean is `Σ a_k² D_k`
//! = `∫ 2 S(ω) D(ω) dω` in the limit. The full QTF is not yet used by the time domain (see
//! the crate docs).

use crate::error::{PlantError, Result};
use crate::hydrodb::{HydroDatabase, LoadingCondition, MIRROR_SIGN, heading_weights, to_c6};
use crate::util::interp1;
use nalgebra::{Complex, Matrix6};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Sea state and how it is discretised.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SeaState {
    /// Significant wave height (m). 0 disables waves.
    pub hs_m: f64,
    /// Peak period (s).
    pub tp_s: f64,
    /// JONSWAP peak enhancement factor γ (the paper uses 1.4).
    pub gamma: f64,
    /// Wave heading β (rad), WAMIT convention, relative to the barge's initial heading.
    pub heading_rad: f64,
    /// Number of components (≥ 1).
    pub n_components: usize,
    /// Seed of the random phases and frequency jitter.
    pub seed: u64,
    /// Lowest frequency of the discretisation (rad/s). Default 0.2.
    pub omega_min_rad_s: f64,
    /// Highest frequency (rad/s). Default 2.0 (the database range of MODEL.md §4).
    pub omega_max_rad_s: f64,
}

impl SeaState {
    /// A JONSWAP sea with the default discretisation (0.2–2.0 rad/s).
    pub fn jonswap(
        hs_m: f64,
        tp_s: f64,
        gamma: f64,
        heading_rad: f64,
        n_components: usize,
        seed: u64,
    ) -> Self {
        SeaState {
            hs_m,
            tp_s,
            gamma,
            heading_rad,
            n_components,
            seed,
            omega_min_rad_s: 0.2,
            omega_max_rad_s: 2.0,
        }
    }
}

/// JONSWAP spectral density `S(ω)` (m²·s/rad) in the DNV-RP-C205 (2010, §3.5.5) form:
/// `S = A_γ S_PM(ω) γ^exp(−(ω−ω_p)²/(2σ²ω_p²))`, `S_PM = 5/16 Hs² ω_p⁴ ω⁻⁵ exp(−5/4 (ω/ω_p)⁻⁴)`,
/// `A_γ = 1 − 0.287 ln γ`, σ = 0.07 (ω ≤ ω_p) or 0.09.
pub fn jonswap(omega: f64, hs_m: f64, tp_s: f64, gamma: f64) -> f64 {
    if omega <= 0.0 {
        return 0.0;
    }
    let wp = 2.0 * std::f64::consts::PI / tp_s;
    let spm = 5.0 / 16.0
        * hs_m
        * hs_m
        * wp.powi(4)
        * omega.powi(-5)
        * (-1.25 * (omega / wp).powi(-4)).exp();
    let sigma = if omega <= wp { 0.07 } else { 0.09 };
    let a = 1.0 - 0.287 * gamma.ln();
    a * spm * gamma.powf((-(omega - wp).powi(2) / (2.0 * sigma * sigma * wp * wp)).exp())
}

/// Wave number (rad/m) from the dispersion relation `ω² = g k tanh(k h)` (deep water when
/// `depth_m` is `None`).
pub fn wave_number(omega: f64, g: f64, depth_m: Option<f64>) -> f64 {
    let k0 = omega * omega / g;
    match depth_m {
        None => k0,
        Some(h) => {
            let mut k = k0.max((omega * omega / (g * h)).sqrt());
            for _ in 0..50 {
                let t = (k * h).tanh();
                let f = g * k * t - omega * omega;
                let df = g * t + g * k * h * (1.0 - t * t);
                let dk = f / df;
                k -= dk;
                if dk.abs() < 1e-14 * k {
                    break;
                }
            }
            k
        }
    }
}

/// Precomputed wave components and their loads at the CoG.
#[derive(Debug, Clone)]
pub struct WaveField {
    /// Frequencies (rad/s).
    pub omega: Vec<f64>,
    /// Amplitudes (m).
    pub amp: Vec<f64>,
    /// Phases (rad).
    pub phase: Vec<f64>,
    /// Wave numbers (rad/m).
    pub k: Vec<f64>,
    /// Bandwidth of each component (rad/s).
    pub d_omega: Vec<f64>,
    /// `x[c][h]`: excitation at the CoG per metre, component c, database heading h.
    x: Vec<Vec<[Complex<f64>; 6]>>,
    /// `d[c][h]`: mean drift at the CoG per m², component c, heading h.
    d: Vec<Vec<[f64; 6]>>,
    headings: Vec<f64>,
    drift_headings: Vec<f64>,
    /// Earth propagation direction (rad, NED).
    pub chi_rad: f64,
    /// Database heading β (rad).
    pub beta_rad: f64,
    /// Whether the loading condition had drift coefficients.
    pub has_drift: bool,
    /// scratch: phasors e^{i(ω t + φ)} at the current step, position phasors, half-step rotors
    e_t: Vec<Complex<f64>>,
    e_s: Vec<Complex<f64>>,
    rot_half: Vec<Complex<f64>>,
    s_m: f64,
    steps_since_sync: u32,
}

impl WaveField {
    /// Components with jittered frequencies (non-repeating record): the band is split into N
    /// equal bins and each component takes a uniformly random frequency inside its bin.
    pub fn new(
        db: &HydroDatabase,
        lc: &LoadingCondition,
        sea: &SeaState,
        psi0_rad: f64,
    ) -> Result<Self> {
        if !(sea.hs_m >= 0.0 && sea.tp_s > 0.0 && sea.gamma >= 1.0 && sea.heading_rad.is_finite()) {
            return Err(PlantError::invalid(format!("bad sea state {sea:?}")));
        }
        let n = if sea.hs_m == 0.0 { 0 } else { sea.n_components.max(1) };
        let mut rng = ChaCha8Rng::seed_from_u64(sea.seed);
        let bw = (sea.omega_max_rad_s - sea.omega_min_rad_s) / n.max(1) as f64;
        let mut omega = Vec::with_capacity(n);
        let mut amp = Vec::with_capacity(n);
        let mut phase = Vec::with_capacity(n);
        for c in 0..n {
            let w = sea.omega_min_rad_s + bw * (c as f64 + rng.random::<f64>());
            omega.push(w);
            amp.push((2.0 * jonswap(w, sea.hs_m, sea.tp_s, sea.gamma) * bw).sqrt());
            phase.push(rng.random::<f64>() * 2.0 * std::f64::consts::PI);
        }
        Self::from_components(db, lc, omega, amp, phase, vec![bw; n], sea.heading_rad, psi0_rad)
    }

    /// A single regular wave of amplitude `amp_m` at `omega_rad_s`.
    pub fn regular(
        db: &HydroDatabase,
        lc: &LoadingCondition,
        amp_m: f64,
        omega_rad_s: f64,
        heading_rad: f64,
        psi0_rad: f64,
    ) -> Result<Self> {
        Self::from_components(
            db,
            lc,
            vec![omega_rad_s],
            vec![amp_m],
            vec![0.0],
            vec![0.0],
            heading_rad,
            psi0_rad,
        )
    }

    /// From explicit components.
    #[allow(clippy::too_many_arguments)]
    pub fn from_components(
        db: &HydroDatabase,
        lc: &LoadingCondition,
        omega: Vec<f64>,
        amp: Vec<f64>,
        phase: Vec<f64>,
        d_omega: Vec<f64>,
        beta_rad: f64,
        psi0_rad: f64,
    ) -> Result<Self> {
        let h = crate::hydrodb::point_transform(&lc.cog());
        let ht = h.transpose();
        let nh = db.headings_rad.len();
        let nf = db.omega_rad_s.len();
        let mut x = Vec::with_capacity(omega.len());
        for &w in &omega {
            let mut per_h = Vec::with_capacity(nh);
            for hh in 0..nh {
                // linear interpolation in ω of the complex excitation
                let re: Vec<[f64; 6]> =
                    (0..nf).map(|f| to_c6(&db.excitation[f][hh]).map(|c| c.re)).collect();
                let im: Vec<[f64; 6]> =
                    (0..nf).map(|f| to_c6(&db.excitation[f][hh]).map(|c| c.im)).collect();
                let mut v = nalgebra::Vector6::<Complex<f64>>::zeros();
                for d in 0..6 {
                    let yr: Vec<f64> = re.iter().map(|r| r[d]).collect();
                    let yi: Vec<f64> = im.iter().map(|r| r[d]).collect();
                    v[d] = Complex::new(
                        interp1(&db.omega_rad_s, &yr, w),
                        interp1(&db.omega_rad_s, &yi, w),
                    );
                }
                let hc: Matrix6<Complex<f64>> = ht.map(|e| Complex::new(e, 0.0));
                let g = hc * v;
                per_h.push([g[0], g[1], g[2], g[3], g[4], g[5]]);
            }
            x.push(per_h);
        }
        let (d, drift_headings, has_drift) = match &lc.mean_drift {
            Some(md) => {
                let mut d = Vec::with_capacity(omega.len());
                for &w in &omega {
                    let mut per_h = Vec::new();
                    for hh in 0..md.headings_rad.len() {
                        let mut v = nalgebra::Vector6::<f64>::zeros();
                        for dof in 0..6 {
                            let y: Vec<f64> = md.coefficients.iter().map(|r| r[hh][dof]).collect();
                            v[dof] = interp1(&md.omega_rad_s, &y, w);
                        }
                        let g = ht * v;
                        per_h.push([g[0], g[1], g[2], g[3], g[4], g[5]]);
                    }
                    d.push(per_h);
                }
                (d, md.headings_rad.clone(), true)
            }
            None => (vec![vec![[0.0; 6]]; omega.len()], vec![0.0], false),
        };
        let k = omega.iter().map(|&w| wave_number(w, db.g_mps2, db.water_depth_m)).collect();
        let n = omega.len();
        let mut wf = WaveField {
            omega,
            amp,
            phase,
            k,
            d_omega,
            x,
            d,
            headings: db.headings_rad.clone(),
            drift_headings,
            chi_rad: psi0_rad - beta_rad,
            beta_rad,
            has_drift,
            e_t: vec![Complex::new(1.0, 0.0); n],
            e_s: vec![Complex::new(1.0, 0.0); n],
            rot_half: vec![Complex::new(1.0, 0.0); n],
            s_m: 0.0,
            steps_since_sync: 0,
        };
        wf.sync(0.0, 0.0);
        Ok(wf)
    }

    /// Number of components.
    pub fn len(&self) -> usize {
        self.omega.len()
    }

    /// Whether there are no components.
    pub fn is_empty(&self) -> bool {
        self.omega.is_empty()
    }

    /// Set the step length used by [`WaveField::advance`].
    pub fn set_step(&mut self, h_s: f64) {
        for (r, w) in self.rot_half.iter_mut().zip(&self.omega) {
            *r = Complex::from_polar(1.0, 0.5 * w * h_s);
        }
    }

    /// Recompute all phasors exactly at time `t_s` and position coordinate `s_m`.
    pub fn sync(&mut self, t_s: f64, s_m: f64) {
        for c in 0..self.omega.len() {
            self.e_t[c] = Complex::from_polar(1.0, self.omega[c] * t_s + self.phase[c]);
            self.e_s[c] = Complex::from_polar(1.0, -self.k[c] * s_m);
        }
        self.s_m = s_m;
        self.steps_since_sync = 0;
    }

    /// Projection of an earth point (north, east) on the propagation direction (m).
    pub fn along(&self, north_m: f64, east_m: f64) -> f64 {
        north_m * self.chi_rad.cos() + east_m * self.chi_rad.sin()
    }

    /// Move the phasors on by one full step (two half-step rotations) and to the new position
    /// coordinate `s_m`; exact re-synchronisation every 2000 steps bounds the round-off. No
    /// allocation, no trigonometry except at re-synchronisation.
    pub fn advance(&mut self, t_next_s: f64, s_m: f64) {
        self.steps_since_sync += 1;
        if self.steps_since_sync >= 2000 {
            self.sync(t_next_s, s_m);
            return;
        }
        let ds = s_m - self.s_m;
        for c in 0..self.omega.len() {
            let r = self.rot_half[c];
            self.e_t[c] *= r * r;
            // e^{−i k ds}, second order in the tiny k·ds of one step
            let a = self.k[c] * ds;
            self.e_s[c] *= Complex::new(1.0 - 0.5 * a * a, -a);
        }
        self.s_m = s_m;
    }

    /// First- and second-order loads at the CoG at the current step time plus `half_steps`
    /// half steps (0, 1 or 2), for the relative heading `beta_rel_rad`. Adds into `f1`, `f2`.
    pub fn loads(&self, half_steps: u32, beta_rel_rad: f64, f1: &mut [f64; 6], f2: &mut [f64; 6]) {
        let (i0, i1, w, mirror) = heading_weights(&self.headings, beta_rel_rad);
        let (j0, j1, wd, mirror_d) = heading_weights(&self.drift_headings, beta_rel_rad);
        let mut p = [Complex::new(0.0, 0.0); 6];
        let mut q = Complex::new(0.0, 0.0);
        for c in 0..self.omega.len() {
            let mut e = self.e_t[c] * self.e_s[c];
            for _ in 0..half_steps {
                e *= self.rot_half[c];
            }
            let ae = e * self.amp[c];
            let xa = &self.x[c][i0];
            let xb = &self.x[c][i1];
            for dof in 0..6 {
                let x = xa[dof] * (1.0 - w) + xb[dof] * w;
                let v = (x * ae).re;
                f1[dof] += if mirror { v * MIRROR_SIGN[dof] } else { v };
            }
            if self.has_drift {
                let da = &self.d[c][j0];
                let db = &self.d[c][j1];
                for dof in 0..6 {
                    p[dof] += ae * (da[dof] * (1.0 - wd) + db[dof] * wd);
                }
                q += ae;
            }
        }
        if self.has_drift {
            for dof in 0..6 {
                let v = (p[dof] * q.conj()).re;
                f2[dof] += if mirror_d { v * MIRROR_SIGN[dof] } else { v };
            }
        }
    }

    /// [`WaveField::loads`] at the step start, middle and end in one pass (what the plant's
    /// RK4 needs): `f1[s]`, `f2[s]` are overwritten for s = 0, 1, 2 half steps.
    pub fn loads3(&self, beta_rel_rad: f64, f1: &mut [[f64; 6]; 3], f2: &mut [[f64; 6]; 3]) {
        let (i0, i1, w, mirror) = heading_weights(&self.headings, beta_rel_rad);
        let (j0, j1, wd, mirror_d) = heading_weights(&self.drift_headings, beta_rel_rad);
        let mut acc1 = [[0.0; 6]; 3];
        let mut p = [[Complex::new(0.0, 0.0); 6]; 3];
        let mut q = [Complex::new(0.0, 0.0); 3];
        for c in 0..self.omega.len() {
            let r = self.rot_half[c];
            let e0 = self.e_t[c] * self.e_s[c] * self.amp[c];
            let es = [e0, e0 * r, e0 * r * r];
            let xa = &self.x[c][i0];
            let xb = &self.x[c][i1];
            for dof in 0..6 {
                let x = xa[dof] * (1.0 - w) + xb[dof] * w;
                for st in 0..3 {
                    acc1[st][dof] += (x * es[st]).re;
                }
            }
            if self.has_drift {
                let da = &self.d[c][j0];
                let db = &self.d[c][j1];
                for dof in 0..6 {
                    let d = da[dof] * (1.0 - wd) + db[dof] * wd;
                    for st in 0..3 {
                        p[st][dof] += es[st] * d;
                    }
                }
                for st in 0..3 {
                    q[st] += es[st];
                }
            }
        }
        for st in 0..3 {
            for dof in 0..6 {
                let m1 = if mirror { MIRROR_SIGN[dof] } else { 1.0 };
                f1[st][dof] = acc1[st][dof] * m1;
                let m2 = if mirror_d { MIRROR_SIGN[dof] } else { 1.0 };
                f2[st][dof] =
                    if self.has_drift { (p[st][dof] * q[st].conj()).re * m2 } else { 0.0 };
            }
        }
    }

    /// Mean drift predicted from the spectrum, `Σ a_k² D_k(β_rel)` at the CoG (N, N·m): the
    /// discrete form of `∫ 2 S(ω) D(ω) dω`.
    pub fn mean_drift(&self, beta_rel_rad: f64) -> [f64; 6] {
        let (j0, j1, wd, mirror) = heading_weights(&self.drift_headings, beta_rel_rad);
        let mut m = [0.0; 6];
        if !self.has_drift {
            return m;
        }
        for c in 0..self.omega.len() {
            for dof in 0..6 {
                let v = self.d[c][j0][dof] * (1.0 - wd) + self.d[c][j1][dof] * wd;
                m[dof] += self.amp[c] * self.amp[c] * if mirror { v * MIRROR_SIGN[dof] } else { v };
            }
        }
        m
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn jonswap_integrates_to_hs() {
        // m0 = Hs²/16
        let (hs, tp, g) = (2.0, 8.0, 1.4);
        let n = 20000;
        let dw = 6.0 / n as f64;
        let m0: f64 = (1..n).map(|k| jonswap(k as f64 * dw, hs, tp, g) * dw).sum();
        assert!((4.0 * m0.sqrt() - hs).abs() / hs < 0.01, "Hs from m0: {}", 4.0 * m0.sqrt());
    }

    #[test]
    fn dispersion() {
        assert!((wave_number(1.0, 9.81, None) - 1.0 / 9.81).abs() < 1e-12);
        let k = wave_number(0.5, 9.81, Some(58.4));
        assert!((9.81 * k * (k * 58.4).tanh() - 0.25).abs() < 1e-10);
    }
}
