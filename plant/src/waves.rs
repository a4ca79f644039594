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

/// Σ_c Re(x_c w_c) over split real/imaginary slices, with four independent partial sums (so
/// that the compiler can keep them in vector registers; the order of summation therefore
/// differs from a plain left-to-right sum by round-off only).
#[inline]
fn re_dot(xr: &[f64], xi: &[f64], wr: &[f64], wi: &[f64]) -> f64 {
    let n = wr.len().min(wi.len()).min(xr.len()).min(xi.len());
    let (xr, xi, wr, wi) = (&xr[..n], &xi[..n], &wr[..n], &wi[..n]);
    let mut acc = [0.0f64; 4];
    let m = n - n % 4;
    for (((a, b), c), d) in xr[..m]
        .chunks_exact(4)
        .zip(xi[..m].chunks_exact(4))
        .zip(wr[..m].chunks_exact(4))
        .zip(wi[..m].chunks_exact(4))
    {
        for l in 0..4 {
            acc[l] += a[l] * c[l] - b[l] * d[l];
        }
    }
    let mut s = (acc[0] + acc[1]) + (acc[2] + acc[3]);
    for c in m..n {
        s += xr[c] * wr[c] - xi[c] * wi[c];
    }
    s
}

/// [`re_dot`] of two tables against the same phasors, in one pass.
#[inline]
fn re_dot2(ar: &[f64], ai: &[f64], br: &[f64], bi: &[f64], wr: &[f64], wi: &[f64]) -> (f64, f64) {
    let n = wr.len().min(wi.len()).min(ar.len()).min(ai.len()).min(br.len()).min(bi.len());
    let (ar, ai, br, bi, wr, wi) = (&ar[..n], &ai[..n], &br[..n], &bi[..n], &wr[..n], &wi[..n]);
    let (mut sa, mut sb) = ([0.0f64; 4], [0.0f64; 4]);
    let m = n - n % 4;
    for (((((a1, a2), b1), b2), c), d) in ar[..m]
        .chunks_exact(4)
        .zip(ai[..m].chunks_exact(4))
        .zip(br[..m].chunks_exact(4))
        .zip(bi[..m].chunks_exact(4))
        .zip(wr[..m].chunks_exact(4))
        .zip(wi[..m].chunks_exact(4))
    {
        for l in 0..4 {
            sa[l] += a1[l] * c[l] - a2[l] * d[l];
            sb[l] += b1[l] * c[l] - b2[l] * d[l];
        }
    }
    let mut ra = (sa[0] + sa[1]) + (sa[2] + sa[3]);
    let mut rb = (sb[0] + sb[1]) + (sb[2] + sb[3]);
    for c in m..n {
        ra += ar[c] * wr[c] - ai[c] * wi[c];
        rb += br[c] * wr[c] - bi[c] * wi[c];
    }
    (ra, rb)
}

/// (Σ_c d_c w_c) for real weights `d` and complex `w` (split), four partial sums.
#[inline]
fn real_weighted_sum(d: &[f64], wr: &[f64], wi: &[f64]) -> (f64, f64) {
    let n = wr.len().min(wi.len()).min(d.len());
    let (d, wr, wi) = (&d[..n], &wr[..n], &wi[..n]);
    let (mut ar, mut ai) = ([0.0f64; 4], [0.0f64; 4]);
    let m = n - n % 4;
    for ((a, c), e) in
        d[..m].chunks_exact(4).zip(wr[..m].chunks_exact(4)).zip(wi[..m].chunks_exact(4))
    {
        for l in 0..4 {
            ar[l] += a[l] * c[l];
            ai[l] += a[l] * e[l];
        }
    }
    let mut sr = (ar[0] + ar[1]) + (ar[2] + ar[3]);
    let mut si = (ai[0] + ai[1]) + (ai[2] + ai[3]);
    for c in m..n {
        sr += d[c] * wr[c];
        si += d[c] * wi[c];
    }
    (sr, si)
}

/// Σ_c w_c (split), four partial sums.
#[inline]
fn complex_sum(wr: &[f64], wi: &[f64]) -> (f64, f64) {
    let n = wr.len().min(wi.len());
    let (mut ar, mut ai) = ([0.0f64; 4], [0.0f64; 4]);
    let m = n - n % 4;
    for (c, e) in wr[..m].chunks_exact(4).zip(wi[..m].chunks_exact(4)) {
        for l in 0..4 {
            ar[l] += c[l];
            ai[l] += e[l];
        }
    }
    let mut sr = (ar[0] + ar[1]) + (ar[2] + ar[3]);
    let mut si = (ai[0] + ai[1]) + (ai[2] + ai[3]);
    for c in m..n {
        sr += wr[c];
        si += wi[c];
    }
    (sr, si)
}

/// Precomputed wave components and their loads at the CoG.
///
/// Layout for speed (issue 4 benchmark): tables and phasors are stored as separate real and
/// imaginary arrays over the components (struct of arrays); the phasor of component c is
/// `w_c = a_c e^{i(ω_c t + φ_c − k_c s)}`, advanced from step to step by multiplication with
/// the precomputed rotor `e^{iω_c h}` and the position increment `e^{−i k_c Δs}` (third-order
/// series in the small `k_c Δs` of one step), and recomputed exactly every
/// [`WaveField::RESYNC_STEPS`] steps to bound the round-off. The interpolation in heading is
/// applied to the sums (the loads are linear in the tables): `F = (1 − w) F(β_a) + w F(β_b)`
/// for the two database headings around the relative heading.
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
    /// Excitation at the CoG per metre: `xr/xi[(h * 6 + dof) * n + c]`, database heading h.
    tab_xr: Vec<f64>,
    tab_xi: Vec<f64>,
    /// Mean drift at the CoG per m²: `[(h * 6 + dof) * n + c]`, drift heading h.
    tab_d: Vec<f64>,
    headings: Vec<f64>,
    drift_headings: Vec<f64>,
    /// DOFs whose drift coefficient is not identically zero.
    drift_dofs: Vec<usize>,
    /// Earth propagation direction (rad, NED).
    pub chi_rad: f64,
    cos_chi: f64,
    sin_chi: f64,
    /// Database heading β (rad).
    pub beta_rad: f64,
    /// Whether the loading condition had drift coefficients.
    pub has_drift: bool,
    /// phasors `a e^{iθ}` at the current step
    wr: Vec<f64>,
    wi: Vec<f64>,
    /// half-step and full-step rotors
    rhr: Vec<f64>,
    rhi: Vec<f64>,
    rfr: Vec<f64>,
    rfi: Vec<f64>,
    /// scratch: phasors at the half step and at the step end
    s1r: Vec<f64>,
    s1i: Vec<f64>,
    s2r: Vec<f64>,
    s2i: Vec<f64>,
    s_m: f64,
    steps_since_sync: u32,
}

impl WaveField {
    /// Steps between exact re-synchronisations of the phasors.
    pub const RESYNC_STEPS: u32 = 2000;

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
        let n = omega.len();
        if amp.len() != n || phase.len() != n || d_omega.len() != n {
            return Err(PlantError::invalid(format!(
                "wave components: {} frequencies, {} amplitudes, {} phases, {} bandwidths",
                n,
                amp.len(),
                phase.len(),
                d_omega.len()
            )));
        }
        let h = crate::hydrodb::point_transform(&lc.cog());
        let ht = h.transpose();
        let hc: Matrix6<Complex<f64>> = ht.map(|e| Complex::new(e, 0.0));
        let nh = db.headings_rad.len();
        let nf = db.omega_rad_s.len();
        let mut tab_xr = vec![0.0; nh * 6 * n];
        let mut tab_xi = vec![0.0; nh * 6 * n];
        for hh in 0..nh {
            // linear interpolation in ω of the complex excitation
            let re: Vec<[f64; 6]> =
                (0..nf).map(|f| to_c6(&db.excitation[f][hh]).map(|c| c.re)).collect();
            let im: Vec<[f64; 6]> =
                (0..nf).map(|f| to_c6(&db.excitation[f][hh]).map(|c| c.im)).collect();
            let yr: Vec<Vec<f64>> = (0..6).map(|d| re.iter().map(|r| r[d]).collect()).collect();
            let yi: Vec<Vec<f64>> = (0..6).map(|d| im.iter().map(|r| r[d]).collect()).collect();
            for (c, &w) in omega.iter().enumerate() {
                let mut v = nalgebra::Vector6::<Complex<f64>>::zeros();
                for d in 0..6 {
                    v[d] = Complex::new(
                        interp1(&db.omega_rad_s, &yr[d], w),
                        interp1(&db.omega_rad_s, &yi[d], w),
                    );
                }
                let g = hc * v;
                for d in 0..6 {
                    tab_xr[(hh * 6 + d) * n + c] = g[d].re;
                    tab_xi[(hh * 6 + d) * n + c] = g[d].im;
                }
            }
        }
        let (tab_d, drift_headings, has_drift) = match &lc.mean_drift {
            Some(md) => {
                let nd = md.headings_rad.len();
                let mut t = vec![0.0; nd * 6 * n];
                for hh in 0..nd {
                    let y: Vec<Vec<f64>> = (0..6)
                        .map(|dof| md.coefficients.iter().map(|r| r[hh][dof]).collect())
                        .collect();
                    for (c, &w) in omega.iter().enumerate() {
                        let mut v = nalgebra::Vector6::<f64>::zeros();
                        for dof in 0..6 {
                            v[dof] = interp1(&md.omega_rad_s, &y[dof], w);
                        }
                        let g = ht * v;
                        for dof in 0..6 {
                            t[(hh * 6 + dof) * n + c] = g[dof];
                        }
                    }
                }
                (t, md.headings_rad.clone(), true)
            }
            None => (vec![0.0; 6 * n], vec![0.0], false),
        };
        let nd = drift_headings.len();
        let drift_dofs: Vec<usize> = if has_drift {
            (0..6)
                .filter(|&dof| {
                    (0..nd).any(|hh| tab_d[(hh * 6 + dof) * n..][..n].iter().any(|v| *v != 0.0))
                })
                .collect()
        } else {
            Vec::new()
        };
        let k = omega.iter().map(|&w| wave_number(w, db.g_mps2, db.water_depth_m)).collect();
        let chi_rad = psi0_rad - beta_rad;
        let mut wf = WaveField {
            omega,
            amp,
            phase,
            k,
            d_omega,
            tab_xr,
            tab_xi,
            tab_d,
            headings: db.headings_rad.clone(),
            drift_headings,
            drift_dofs,
            chi_rad,
            cos_chi: chi_rad.cos(),
            sin_chi: chi_rad.sin(),
            beta_rad,
            has_drift,
            wr: vec![0.0; n],
            wi: vec![0.0; n],
            rhr: vec![1.0; n],
            rhi: vec![0.0; n],
            rfr: vec![1.0; n],
            rfi: vec![0.0; n],
            s1r: vec![0.0; n],
            s1i: vec![0.0; n],
            s2r: vec![0.0; n],
            s2i: vec![0.0; n],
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
        for c in 0..self.omega.len() {
            let (s, co) = (0.5 * self.omega[c] * h_s).sin_cos();
            self.rhr[c] = co;
            self.rhi[c] = s;
            let (s, co) = (self.omega[c] * h_s).sin_cos();
            self.rfr[c] = co;
            self.rfi[c] = s;
        }
    }

    /// Recompute all phasors exactly at time `t_s` and position coordinate `s_m`.
    pub fn sync(&mut self, t_s: f64, s_m: f64) {
        for c in 0..self.omega.len() {
            let th = self.omega[c] * t_s + self.phase[c] - self.k[c] * s_m;
            let (s, co) = th.sin_cos();
            self.wr[c] = self.amp[c] * co;
            self.wi[c] = self.amp[c] * s;
        }
        self.s_m = s_m;
        self.steps_since_sync = 0;
    }

    /// Projection of an earth point (north, east) on the propagation direction (m).
    pub fn along(&self, north_m: f64, east_m: f64) -> f64 {
        north_m * self.cos_chi + east_m * self.sin_chi
    }

    /// Move the phasors on by one full step and to the new position coordinate `s_m`; exact
    /// re-synchronisation every [`WaveField::RESYNC_STEPS`] steps bounds the round-off. No
    /// allocation, no trigonometry except at re-synchronisation.
    pub fn advance(&mut self, t_next_s: f64, s_m: f64) {
        self.steps_since_sync += 1;
        if self.steps_since_sync >= Self::RESYNC_STEPS {
            self.sync(t_next_s, s_m);
            return;
        }
        let ds = s_m - self.s_m;
        let n = self.omega.len();
        let (wr, wi) = (&mut self.wr[..n], &mut self.wi[..n]);
        let (rfr, rfi, k) = (&self.rfr[..n], &self.rfi[..n], &self.k[..n]);
        if ds == 0.0 {
            for c in 0..n {
                let (a, b) = (wr[c], wi[c]);
                wr[c] = a * rfr[c] - b * rfi[c];
                wi[c] = a * rfi[c] + b * rfr[c];
            }
        } else {
            for c in 0..n {
                // e^{−i k ds} to third order in the tiny k·ds of one step (error ~ (k ds)⁴/24)
                let a = k[c] * ds;
                let (pr, pi) = (1.0 - 0.5 * a * a, -a * (1.0 - a * a / 6.0));
                let (qr, qi) = (rfr[c] * pr - rfi[c] * pi, rfr[c] * pi + rfi[c] * pr);
                let (x, y) = (wr[c], wi[c]);
                wr[c] = x * qr - y * qi;
                wi[c] = x * qi + y * qr;
            }
        }
        self.s_m = s_m;
    }

    /// Loads of the phasors `(wr, wi)` at the relative heading `beta_rel_rad`: overwrites
    /// `f1`, `f2`.
    fn eval_phasors(
        &self,
        beta_rel_rad: f64,
        wr: &[f64],
        wi: &[f64],
        drift: bool,
        f1: &mut [f64; 6],
        f2: &mut [f64; 6],
    ) {
        let n = self.omega.len();
        let (i0, i1, w, mirror) = heading_weights(&self.headings, beta_rel_rad);
        let single = i0 == i1 || w == 0.0;
        for dof in 0..6 {
            let (ar, ai) =
                (&self.tab_xr[(i0 * 6 + dof) * n..][..n], &self.tab_xi[(i0 * 6 + dof) * n..][..n]);
            let v = if single {
                re_dot(ar, ai, wr, wi)
            } else {
                let (br, bi) = (
                    &self.tab_xr[(i1 * 6 + dof) * n..][..n],
                    &self.tab_xi[(i1 * 6 + dof) * n..][..n],
                );
                let (sa, sb) = re_dot2(ar, ai, br, bi, wr, wi);
                (1.0 - w) * sa + w * sb
            };
            f1[dof] = if mirror { v * MIRROR_SIGN[dof] } else { v };
        }
        *f2 = [0.0; 6];
        if drift && self.has_drift && !self.drift_dofs.is_empty() {
            // Newman: F₂ = Re{P Q̄}, P = Σ a D e^{iθ}, Q = Σ a e^{iθ}
            let (j0, j1, wd, mirror_d) = heading_weights(&self.drift_headings, beta_rel_rad);
            let single = j0 == j1 || wd == 0.0;
            let (qr, qi) = complex_sum(wr, wi);
            for &dof in &self.drift_dofs {
                let da = &self.tab_d[(j0 * 6 + dof) * n..][..n];
                let (pr, pi) = if single {
                    real_weighted_sum(da, wr, wi)
                } else {
                    let db = &self.tab_d[(j1 * 6 + dof) * n..][..n];
                    let (ra, ia) = real_weighted_sum(da, wr, wi);
                    let (rb, ib) = real_weighted_sum(db, wr, wi);
                    ((1.0 - wd) * ra + wd * rb, (1.0 - wd) * ia + wd * ib)
                };
                let v = pr * qr + pi * qi;
                f2[dof] = if mirror_d { v * MIRROR_SIGN[dof] } else { v };
            }
        }
    }

    /// First- and second-order loads at the CoG at the current step time plus `half_steps`
    /// half steps (0, 1 or 2), for the relative heading `beta_rel_rad`. Adds into `f1`, `f2`.
    /// The reference single-time evaluation (straight per-component sums, tables interpolated
    /// in heading on the fly).
    pub fn loads(&self, half_steps: u32, beta_rel_rad: f64, f1: &mut [f64; 6], f2: &mut [f64; 6]) {
        let (i0, i1, w, mirror) = heading_weights(&self.headings, beta_rel_rad);
        let (j0, j1, wd, mirror_d) = heading_weights(&self.drift_headings, beta_rel_rad);
        let n = self.omega.len();
        let mut p = [Complex::new(0.0, 0.0); 6];
        let mut q = Complex::new(0.0, 0.0);
        for c in 0..n {
            let mut e = Complex::new(self.wr[c], self.wi[c]);
            let r = Complex::new(self.rhr[c], self.rhi[c]);
            for _ in 0..half_steps {
                e *= r;
            }
            for dof in 0..6 {
                let xa = Complex::new(
                    self.tab_xr[(i0 * 6 + dof) * n + c],
                    self.tab_xi[(i0 * 6 + dof) * n + c],
                );
                let xb = Complex::new(
                    self.tab_xr[(i1 * 6 + dof) * n + c],
                    self.tab_xi[(i1 * 6 + dof) * n + c],
                );
                let x = xa * (1.0 - w) + xb * w;
                let v = (x * e).re;
                f1[dof] += if mirror { v * MIRROR_SIGN[dof] } else { v };
            }
            if self.has_drift {
                for dof in 0..6 {
                    let d = self.tab_d[(j0 * 6 + dof) * n + c] * (1.0 - wd)
                        + self.tab_d[(j1 * 6 + dof) * n + c] * wd;
                    p[dof] += e * d;
                }
                q += e;
            }
        }
        if self.has_drift {
            for dof in 0..6 {
                let v = (p[dof] * q.conj()).re;
                f2[dof] += if mirror_d { v * MIRROR_SIGN[dof] } else { v };
            }
        }
    }

    /// Loads at the step start only (overwrites `f1`, `f2`); `drift`: whether to compute the
    /// slow drift (else `f2` is zero). No allocation.
    pub fn loads1(&self, beta_rel_rad: f64, drift: bool, f1: &mut [f64; 6], f2: &mut [f64; 6]) {
        self.eval_phasors(beta_rel_rad, &self.wr, &self.wi, drift, f1, f2);
    }

    /// Loads at the step start, middle and end (what the plant's RK4 needs, evaluated exactly
    /// at each): `f1[s]`, `f2[s]` are overwritten for s = 0, 1, 2 half steps; `drift`: whether
    /// to compute the slow drift (else `f2` is zero). No allocation.
    pub fn loads3(
        &mut self,
        beta_rel_rad: f64,
        drift: bool,
        f1: &mut [[f64; 6]; 3],
        f2: &mut [[f64; 6]; 3],
    ) {
        let n = self.omega.len();
        {
            let (wr, wi) = (&self.wr[..n], &self.wi[..n]);
            let (rr, ri) = (&self.rhr[..n], &self.rhi[..n]);
            let (s1r, s1i) = (&mut self.s1r[..n], &mut self.s1i[..n]);
            let (s2r, s2i) = (&mut self.s2r[..n], &mut self.s2i[..n]);
            for c in 0..n {
                let (a, b) = (wr[c] * rr[c] - wi[c] * ri[c], wr[c] * ri[c] + wi[c] * rr[c]);
                s1r[c] = a;
                s1i[c] = b;
                s2r[c] = a * rr[c] - b * ri[c];
                s2i[c] = a * ri[c] + b * rr[c];
            }
        }
        let [f10, f11, f12] = f1;
        let [f20, f21, f22] = f2;
        let b = beta_rel_rad;
        self.eval_phasors(b, &self.wr, &self.wi, drift, f10, f20);
        self.eval_phasors(b, &self.s1r, &self.s1i, drift, f11, f21);
        self.eval_phasors(b, &self.s2r, &self.s2i, drift, f12, f22);
    }

    /// Mean drift predicted from the spectrum, `Σ a_k² D_k(β_rel)` at the CoG (N, N·m): the
    /// discrete form of `∫ 2 S(ω) D(ω) dω`.
    pub fn mean_drift(&self, beta_rel_rad: f64) -> [f64; 6] {
        let (j0, j1, wd, mirror) = heading_weights(&self.drift_headings, beta_rel_rad);
        let mut m = [0.0; 6];
        if !self.has_drift {
            return m;
        }
        let n = self.omega.len();
        for c in 0..n {
            for dof in 0..6 {
                let v = self.tab_d[(j0 * 6 + dof) * n + c] * (1.0 - wd)
                    + self.tab_d[(j1 * 6 + dof) * n + c] * wd;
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
