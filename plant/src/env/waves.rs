//! Wave loads: JONSWAP spectrum, first-order excitation and slow drift (the full
//! difference-frequency QTF, or Newman's approximation), docs/MODEL.md §3.
//!
//! Wave elevation at an earth point `p` (NED, m): `η(p, t) = Σ a_k cos(ω_k t + φ_k − k_k p·d)`,
//! `d = (cos χ, sin χ)` the propagation direction in the earth frame, `χ = ψ₀ − β` (β in the
//! database's WAMIT convention relative to the barge's initial heading ψ₀, the convention of
//! every environmental load: [`crate::env::direction`]). First-order force at the CoG:
//! `F₁ = Σ a_k Re{X_k(β_rel) e^{i(ω_k t + φ_k − k_k s)}}` with `s = p_ref·d` (reference point
//! of the database) and `β_rel = β − (ψ − ψ₀)`.
//!
//! # Slow drift
//!
//! With the wave phasors `w_c = a_c e^{iθ_c}`, `θ_c = ω_c t + φ_c − k_c s`, the
//! difference-frequency load is
//! `F₂ = Σ_j Σ_k a_j a_k Re{T_jk e^{i(θ_j − θ_k)}} = Re{Σ_j Σ_k w_j T_jk w̄_k}`
//! (docs/MODEL.md §3). This is WAMIT's definition of the `.12d` QTF (user manual, chapter
//! "second-order module": `F(t) = Re Σ_i Σ_j A_i A_j* F⁻_ij e^{i(ω_i − ω_j) t}` for the wave
//! `η = Re Σ A_j e^{iω_j t}`, time dependence `e^{+iωt}` as in the rest of the database), with
//! `T_jk = T̄_kj` (Hermitian) and `T_kk` the mean drift coefficient. Two models:
//!
//! - **Full QTF** ([`SlowDrift::FullQtf`], the default when the database has a
//!   [`crate::hydro::database::Qtf`]): per QTF heading and DOF, `T` is interpolated bilinearly in
//!   `(ω_j, ω_k)` at the component frequencies (frequencies outside the QTF's range are
//!   *clamped* to its ends, as the mean drift table is), moved to the CoG (`Hᵀ T`), and
//!   decomposed once at construction as a Hermitian matrix, `T = Σ_r λ_r v_r v_rᴴ`. Then
//!   `Σ_jk w_j T_jk w̄_k = Σ_r λ_r |Σ_c v_rc w_c|²` (no conjugate on `v`: with `u = w̄`, the form
//!   is `uᴴ T u = Σ_r λ_r |v_rᴴ u|²` and `|v_rᴴ w̄| = |Σ_c v_rc w_c|`), so one evaluation costs
//!   `O(r N)` per DOF instead of `O(N²)`. Only the Hermitian part of `T` contributes to the
//!   real quadratic form, so taking it is exact. The eigenpairs are truncated to the rank `r`
//!   that keeps all but the fraction `dropped_energy` of `Σ λ²` (the squared Frobenius norm;
//!   default [`QTF_DROPPED_ENERGY`] = 10⁻⁶, a relative Frobenius error of 10⁻³): the error of
//!   each load is then at most `√(dropped_energy Σλ²) Σ_c a_c²`. The rank is reported by
//!   [`WaveField::qtf_ranks`]. Verified in `tests/qtf.rs` against the direct O(N²) double sum
//!   (10⁻⁹ relative with nothing dropped, within the bound above at the default), against
//!   the Newman path for a QTF of Newman's form, and against the spectral mean `∫ 2 S T dω`.
//! - **Newman's approximation** in its arithmetic-mean form `T_jk ≈ ½(D_j + D_k)` from the
//!   loading condition's mean drift: `F₂ = Re{P Q̄}`, `P = Σ a_j D_j e^{iθ_j}`,
//!   `Q = Σ a_k e^{iθ_k}`, which costs O(N) per evaluation. Used when the database has no QTF
//!   or when [`SlowDrift::Newman`] is chosen.
//!
//! Both have the mean `Σ a_k² T_kk` = `∫ 2 S(ω) T(ω, ω) dω` in the limit. As for the
//! excitation, the heading is interpolated linearly between the table's headings after the
//! summation, with the port–starboard mirror for negative headings.

use crate::error::{PlantError, Result};
use crate::hydro::database::{
    HydroDatabase, LoadingCondition, MIRROR_SIGN, Qtf, heading_weights, point_transform, to_c6,
};
use crate::util::interp1;
use nalgebra::{Complex, DMatrix, Matrix6, SymmetricEigen, Vector3};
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
    /// Highest frequency (rad/s). Default 2.0 (the database range of docs/MODEL.md §4).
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

/// Default fraction of `Σ λ²` of each QTF matrix that the rank truncation may drop
/// (see [`SlowDrift::FullQtf`]).
pub const QTF_DROPPED_ENERGY: f64 = 1e-6;

/// How the slow drift (the difference-frequency second-order load) is computed (see the
/// module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SlowDrift {
    /// Newman's approximation from the loading condition's mean drift, even when the database
    /// has a full QTF.
    Newman,
    /// The database's full difference-frequency QTF when it has one (else Newman's
    /// approximation), in its rank-truncated Hermitian eigen-decomposition.
    FullQtf {
        /// Fraction of `Σ λ²` (the squared Frobenius norm) of each (heading, DOF) QTF matrix
        /// that the truncation may drop, in `[0, 1)`; 0 keeps every non-zero eigenvalue.
        dropped_energy: f64,
    },
}

impl Default for SlowDrift {
    /// The full QTF when available, truncated at [`QTF_DROPPED_ENERGY`].
    fn default() -> Self {
        SlowDrift::FullQtf { dropped_energy: QTF_DROPPED_ENERGY }
    }
}

/// Interval and weight of `x0` in the ascending `x`, clamped at the ends (the weights of
/// [`interp1`]): the value is `(1 − w) y[i0] + w y[i1]`.
fn bracket(x: &[f64], x0: f64) -> (usize, usize, f64) {
    let n = x.len();
    if n <= 1 || x0 <= x[0] {
        return (0, 0, 0.0);
    }
    if x0 >= x[n - 1] {
        return (n - 1, n - 1, 0.0);
    }
    let i = x.partition_point(|v| *v <= x0).clamp(1, n - 1) - 1;
    (i, i + 1, (x0 - x[i]) / (x[i + 1] - x[i]))
}

/// `Σ_c v_c w_c` (complex) in four partial sums per part, folded in a fixed order.
#[inline(always)]
fn qtf_dot(vr: &[f64], vi: &[f64], wr: &[f64], wi: &[f64]) -> (f64, f64) {
    let n = wr.len();
    let nc = n / LANES;
    let (mut sr, mut si) = ([0.0; LANES], [0.0; LANES]);
    let (v4r, v4i) = (vr.as_chunks::<LANES>().0, vi.as_chunks::<LANES>().0);
    let (w4r, w4i) = (wr.as_chunks::<LANES>().0, wi.as_chunks::<LANES>().0);
    for (((a, b), x), y) in v4r.iter().zip(v4i).zip(w4r).zip(w4i).take(nc) {
        for l in 0..LANES {
            sr[l] += a[l] * x[l] - b[l] * y[l];
            si[l] += a[l] * y[l] + b[l] * x[l];
        }
    }
    let (mut r, mut i) = (fold(&sr), fold(&si));
    for c in nc * LANES..n {
        r += vr[c] * wr[c] - vi[c] * wi[c];
        i += vr[c] * wi[c] + vi[c] * wr[c];
    }
    (r, i)
}

/// The full QTF at the component frequencies, about the CoG, as truncated Hermitian
/// eigen-decompositions `T = Σ_r λ_r v_r v_rᴴ`, one per (QTF heading, DOF).
#[derive(Debug, Clone)]
struct QtfModel {
    /// QTF headings (rad).
    headings: Vec<f64>,
    /// Number of components.
    n: usize,
    /// The fraction of `Σ λ²` the truncation was allowed to drop.
    dropped_energy: f64,
    /// Terms of (heading h, DOF d): `terms[h * 6 + d]` is the range of term indices.
    terms: Vec<std::ops::Range<usize>>,
    /// Eigenvalue of each term.
    lambda: Vec<f64>,
    /// Eigenvector of term t: `vr/vi[t * n + c]`.
    vr: Vec<f64>,
    vi: Vec<f64>,
}

impl QtfModel {
    /// Interpolates `q` at the component frequencies `omega`, moves it to the point `cog`
    /// (relative to the database reference point, body axes) and decomposes it.
    fn new(q: &Qtf, cog: &Vector3<f64>, omega: &[f64], dropped_energy: f64) -> Result<Self> {
        if !(0.0..1.0).contains(&dropped_energy) {
            return Err(PlantError::invalid(format!(
                "QTF dropped_energy {dropped_energy} is not in [0, 1)"
            )));
        }
        let (nf, nh, n) = (q.omega_rad_s.len(), q.headings_rad.len(), omega.len());
        if nf == 0 || nh == 0 {
            return Err(PlantError::invalid("QTF without frequencies or headings"));
        }
        if q.values.len() != nh
            || q.values.iter().any(|h| h.len() != nf || h.iter().any(|r| r.len() != nf))
        {
            return Err(PlantError::invalid(
                "QTF table shape does not match its frequencies/headings",
            ));
        }
        let ht = point_transform(cog).transpose();
        let br: Vec<(usize, usize, f64)> =
            omega.iter().map(|&w| bracket(&q.omega_rad_s, w)).collect();
        let mut model = QtfModel {
            headings: q.headings_rad.clone(),
            n,
            dropped_energy,
            terms: Vec::with_capacity(nh * 6),
            lambda: Vec::new(),
            vr: Vec::new(),
            vi: Vec::new(),
        };
        for table in &q.values {
            let at =
                |j: usize, k: usize, d: usize| Complex::new(table[j][k][d][0], table[j][k][d][1]);
            let mut mats: Vec<DMatrix<Complex<f64>>> =
                (0..6).map(|_| DMatrix::zeros(n, n)).collect();
            for (j, &(j0, j1, wj)) in br.iter().enumerate() {
                for (k, &(k0, k1, wk)) in br.iter().enumerate() {
                    // bilinear in (ω_j, ω_k), then about the CoG: Hᵀ T
                    let t: [Complex<f64>; 6] = core::array::from_fn(|d| {
                        at(j0, k0, d) * ((1.0 - wj) * (1.0 - wk))
                            + at(j0, k1, d) * ((1.0 - wj) * wk)
                            + at(j1, k0, d) * (wj * (1.0 - wk))
                            + at(j1, k1, d) * (wj * wk)
                    });
                    for (d, m) in mats.iter_mut().enumerate() {
                        m[(j, k)] = (0..6).map(|e| t[e] * ht[(d, e)]).sum();
                    }
                }
            }
            for m in mats {
                model.push_decomposition(m)?;
            }
        }
        Ok(model)
    }

    /// Decomposes the Hermitian part of `m` and appends its kept terms as the next
    /// (heading, DOF).
    fn push_decomposition(&mut self, m: DMatrix<Complex<f64>>) -> Result<()> {
        let start = self.lambda.len();
        let n = self.n;
        if m.iter().all(|v| v.re == 0.0 && v.im == 0.0) {
            self.terms.push(start..start);
            return Ok(());
        }
        // only the Hermitian part contributes to Re{wᵀ T w̄}
        let h = (&m + m.adjoint()) * Complex::new(0.5, 0.0);
        let eig = SymmetricEigen::try_new(h, f64::EPSILON, 1000 * n.max(1)).ok_or_else(|| {
            PlantError::invalid("QTF eigen-decomposition did not converge".to_string())
        })?;
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by(|&a, &b| eig.eigenvalues[b].abs().total_cmp(&eig.eigenvalues[a].abs()));
        let total: f64 = eig.eigenvalues.iter().map(|l| l * l).sum();
        // drop the smallest eigenvalues while their energy stays within the allowance
        let mut keep = n;
        let mut tail = 0.0;
        while keep > 0 {
            let l = eig.eigenvalues[order[keep - 1]];
            if tail + l * l > self.dropped_energy * total {
                break;
            }
            tail += l * l;
            keep -= 1;
        }
        for &e in &order[..keep] {
            self.lambda.push(eig.eigenvalues[e]);
            let v = eig.eigenvectors.column(e);
            self.vr.extend(v.iter().map(|c| c.re));
            self.vi.extend(v.iter().map(|c| c.im));
        }
        self.terms.push(start..start + keep);
        Ok(())
    }

    /// Ranks kept per QTF heading and DOF.
    fn ranks(&self) -> Vec<[usize; 6]> {
        (0..self.headings.len())
            .map(|h| core::array::from_fn(|d| self.terms[h * 6 + d].len()))
            .collect()
    }

    /// `Σ_r λ_r |Σ_c v_rc w_c|²` of the 6 DOFs at QTF heading `h`.
    #[inline(always)]
    fn heading_loads(&self, h: usize, wr: &[f64], wi: &[f64]) -> [f64; 6] {
        let n = self.n;
        core::array::from_fn(|d| {
            let mut f = 0.0;
            for t in self.terms[h * 6 + d].clone() {
                let (re, im) = qtf_dot(&self.vr[t * n..][..n], &self.vi[t * n..][..n], wr, wi);
                f += self.lambda[t] * (re * re + im * im);
            }
            f
        })
    }

    /// Slow drift at the relative heading `beta_rel_rad` for the phasors `(wr, wi)`:
    /// overwrites `f2`.
    #[inline(always)]
    fn loads(&self, beta_rel_rad: f64, wr: &[f64], wi: &[f64], f2: &mut [f64; 6]) {
        let (h0, h1, w, mirror) = heading_weights(&self.headings, beta_rel_rad);
        let a = self.heading_loads(h0, wr, wi);
        let v = if h0 == h1 || w == 0.0 {
            a
        } else {
            let b = self.heading_loads(h1, wr, wi);
            core::array::from_fn(|d| (1.0 - w) * a[d] + w * b[d])
        };
        for d in 0..6 {
            f2[d] = if mirror { v[d] * MIRROR_SIGN[d] } else { v[d] };
        }
    }

    /// The diagonal `T_cc = Σ_r λ_r |v_rc|²` at QTF heading `h`, DOF `d`, component `c`.
    fn diagonal(&self, h: usize, d: usize, c: usize) -> f64 {
        let n = self.n;
        self.terms[h * 6 + d]
            .clone()
            .map(|t| self.lambda[t] * (self.vr[t * n + c].powi(2) + self.vi[t * n + c].powi(2)))
            .sum()
    }
}

/// Components per chunk of the chunked tables (the lanes of the partial sums).
const LANES: usize = 4;

/// One chunk of four components of the excitation table at one heading: `[dof * 8 + l]` is the
/// real part for component l of the chunk, `[dof * 8 + 4 + l]` the imaginary part.
type XChunk = [f64; 48];

/// One chunk of four components of the drift table at one heading: `[slot * 4 + l]`, slot k
/// the k-th drift DOF (padded to 6 by repeating the last).
type DChunk = [f64; 24];

/// Adds `Re(x w)` of one chunk into the partial sums of the 6 DOFs (lane l: components
/// c ≡ l mod 4).
#[inline(always)]
fn acc_excitation(acc: &mut [[f64; LANES]; 6], t: &XChunk, a: &[f64; LANES], b: &[f64; LANES]) {
    for (d, acc) in acc.iter_mut().enumerate() {
        for l in 0..LANES {
            acc[l] += t[d * 8 + l] * a[l] - t[d * 8 + 4 + l] * b[l];
        }
    }
}

/// Adds `d w` (complex) of one chunk into the partial sums of the first `D` drift slots.
#[inline(always)]
fn acc_drift<const D: usize>(
    sr: &mut [[f64; LANES]; D],
    si: &mut [[f64; LANES]; D],
    t: &DChunk,
    a: &[f64; LANES],
    b: &[f64; LANES],
) {
    for k in 0..D {
        for l in 0..LANES {
            sr[k][l] += t[k * 4 + l] * a[l];
            si[k][l] += t[k * 4 + l] * b[l];
        }
    }
}

/// The partial sums folded in the fixed order `(s₀ + s₁) + (s₂ + s₃)`.
#[inline(always)]
fn fold(s: &[f64; LANES]) -> f64 {
    (s[0] + s[1]) + (s[2] + s[3])
}

/// The components of a wave field ([`WaveField::from_components`]), one entry each; the four
/// lists have the same length.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct WaveComponents {
    /// Frequencies (rad/s).
    pub omega: Vec<f64>,
    /// Amplitudes (m).
    pub amp: Vec<f64>,
    /// Phases (rad).
    pub phase: Vec<f64>,
    /// Bandwidth of each component (rad/s).
    pub d_omega: Vec<f64>,
}

/// Precomputed wave components and their loads at the CoG.
///
/// Layout for speed (the sums over the components are most of the cost of a plant step,
/// docs/PERFORMANCE.md): the phasors are stored as separate real and imaginary arrays over the
/// components (struct of arrays), the tables also in chunks of four components with all six DOFs
/// of a chunk side by side, so that one pass over the chunks per heading sums every DOF with the
/// partial sums in (vector) registers; the phasor of component c is
/// `w_c = a_c e^{i(ω_c t + φ_c − k_c s)}`, advanced from step to step by multiplication with the
/// precomputed rotor `e^{iω_c h}` and the position increment `e^{−i k_c Δs}` (third-order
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
    /// The excitation table in chunks of [`LANES`] components, `[h * (n / 4) + chunk]`; the
    /// components past the last whole chunk are summed from the flat tables.
    chunk_x: Vec<XChunk>,
    /// The drift table of the drift DOFs in chunks, `[h * (n / 4) + chunk]`.
    chunk_d: Vec<DChunk>,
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
    /// The full QTF model, when the slow drift uses it (see [`WaveField::set_slow_drift`]).
    qtf: Option<QtfModel>,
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
        let d_omega = vec![bw; n];
        let components = WaveComponents { omega, amp, phase, d_omega };
        Self::from_components(db, lc, components, sea.heading_rad, psi0_rad)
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
        let components = WaveComponents {
            omega: vec![omega_rad_s],
            amp: vec![amp_m],
            phase: vec![0.0],
            d_omega: vec![0.0],
        };
        Self::from_components(db, lc, components, heading_rad, psi0_rad)
    }

    /// From explicit components, going towards the database heading `beta_rad` relative to the
    /// barge's initial heading `psi0_rad`.
    // Long because it builds all the field's tables (the excitation and drift per heading and
    // component, then their SIMD chunks) from the same validated inputs; it runs once per run,
    // not in the step.
    pub fn from_components(
        db: &HydroDatabase,
        lc: &LoadingCondition,
        components: WaveComponents,
        beta_rad: f64,
        psi0_rad: f64,
    ) -> Result<Self> {
        let WaveComponents { omega, amp, phase, d_omega } = components;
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
        let h = crate::hydro::database::point_transform(&lc.cog());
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
        let nc = n / LANES;
        let mut chunk_x = vec![[0.0; 48]; nh * nc];
        for hh in 0..nh {
            for (q, ch) in chunk_x[hh * nc..][..nc].iter_mut().enumerate() {
                for d in 0..6 {
                    for l in 0..LANES {
                        ch[d * 8 + l] = tab_xr[(hh * 6 + d) * n + q * LANES + l];
                        ch[d * 8 + 4 + l] = tab_xi[(hh * 6 + d) * n + q * LANES + l];
                    }
                }
            }
        }
        let mut chunk_d = vec![[0.0; 24]; if drift_dofs.is_empty() { 0 } else { nd * nc }];
        if let Some(&last) = drift_dofs.last() {
            for hh in 0..nd {
                for (q, ch) in chunk_d[hh * nc..][..nc].iter_mut().enumerate() {
                    for slot in 0..6 {
                        let dof = drift_dofs.get(slot).copied().unwrap_or(last);
                        for l in 0..LANES {
                            ch[slot * 4 + l] = tab_d[(hh * 6 + dof) * n + q * LANES + l];
                        }
                    }
                }
            }
        }
        let k = omega.iter().map(|&w| wave_number(w, db.g_mps2, db.water_depth_m)).collect();
        let chi_rad = crate::env::direction::towards_rad(psi0_rad, beta_rad);
        let mut wf = WaveField {
            omega,
            amp,
            phase,
            k,
            d_omega,
            tab_xr,
            tab_xi,
            tab_d,
            chunk_x,
            chunk_d,
            headings: db.headings_rad.clone(),
            drift_headings,
            drift_dofs,
            chi_rad,
            cos_chi: chi_rad.cos(),
            sin_chi: chi_rad.sin(),
            beta_rad,
            has_drift,
            qtf: None,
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
        wf.set_slow_drift(db, lc, SlowDrift::default())?;
        Ok(wf)
    }

    /// Chooses the slow-drift model; `db` and `lc` must be the ones the field was built
    /// from. [`SlowDrift::FullQtf`] uses `db.qtf` when there is one (building its
    /// decomposition, unless already built with the same `dropped_energy`) and Newman's
    /// approximation otherwise. The constructors apply [`SlowDrift::default`].
    pub fn set_slow_drift(
        &mut self,
        db: &HydroDatabase,
        lc: &LoadingCondition,
        slow: SlowDrift,
    ) -> Result<()> {
        match (slow, &db.qtf) {
            (SlowDrift::FullQtf { dropped_energy }, Some(q)) => {
                if self.qtf.as_ref().is_none_or(|m| m.dropped_energy != dropped_energy) {
                    self.qtf = Some(QtfModel::new(q, &lc.cog(), &self.omega, dropped_energy)?);
                }
            }
            (SlowDrift::FullQtf { dropped_energy }, None) => {
                if !(0.0..1.0).contains(&dropped_energy) {
                    return Err(PlantError::invalid(format!(
                        "QTF dropped_energy {dropped_energy} is not in [0, 1)"
                    )));
                }
                self.qtf = None;
            }
            (SlowDrift::Newman, _) => self.qtf = None,
        }
        Ok(())
    }

    /// Whether the slow drift uses the full QTF (else Newman's approximation).
    pub fn uses_full_qtf(&self) -> bool {
        self.qtf.is_some()
    }

    /// With the full QTF: the rank kept per QTF heading (outer) and DOF (inner).
    pub fn qtf_ranks(&self) -> Option<Vec<[usize; 6]>> {
        self.qtf.as_ref().map(QtfModel::ranks)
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

    /// The wave elevation (m, up) at the position coordinate of the phasors, the last
    /// [`WaveField::sync`] or [`WaveField::advance`]: `ζ = Σ a cos(ω t + φ − k s)`, the real
    /// part of the phasors' sum.
    pub fn elevation(&self) -> f64 {
        self.wr.iter().sum()
    }

    /// Projection of an earth point (north, east) on the propagation direction (m).
    pub fn along(&self, north_m: f64, east_m: f64) -> f64 {
        north_m * self.cos_chi + east_m * self.sin_chi
    }

    /// Move the phasors on by one full step and to the new position coordinate `s_m`; exact
    /// re-synchronisation every [`WaveField::RESYNC_STEPS`] steps bounds the round-off. No
    /// allocation, no trigonometry except at re-synchronisation.
    /// Compiled for AVX2 where the CPU has it (a run-time check; the same operations in the
    /// same order, so the same result bit for bit).
    pub fn advance(&mut self, t_next_s: f64, s_m: f64) {
        self.steps_since_sync += 1;
        if self.steps_since_sync >= Self::RESYNC_STEPS {
            self.sync(t_next_s, s_m);
            return;
        }
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2 (checked on the line above).
            #[allow(unsafe_code)]
            unsafe {
                self.rotate_avx2(s_m)
            };
            return;
        }
        self.rotate(s_m);
    }

    /// [`WaveField::rotate`] compiled for AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn rotate_avx2(&mut self, s_m: f64) {
        self.rotate(s_m);
    }

    /// The phasors rotated by one step and moved to the position coordinate `s_m`.
    #[inline(always)]
    fn rotate(&mut self, s_m: f64) {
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
    ///
    /// On x86-64 CPUs with AVX2 (checked at run time) the sums are compiled for AVX2: the same
    /// operations in the same order (no fused multiply-add), so the same result bit for bit,
    /// on four lanes at once instead of two.
    fn eval_phasors(
        &self,
        beta_rel_rad: f64,
        wr: &[f64],
        wi: &[f64],
        drift: bool,
        f1: &mut [f64; 6],
        f2: &mut [f64; 6],
    ) {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2 (checked on the line above).
            #[allow(unsafe_code)]
            unsafe {
                self.eval_phasors_avx2(beta_rel_rad, wr, wi, drift, f1, f2)
            };
            return;
        }
        self.eval_phasors_body(beta_rel_rad, wr, wi, drift, f1, f2);
    }

    /// [`WaveField::eval_phasors_body`] compiled for AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn eval_phasors_avx2(
        &self,
        beta_rel_rad: f64,
        wr: &[f64],
        wi: &[f64],
        drift: bool,
        f1: &mut [f64; 6],
        f2: &mut [f64; 6],
    ) {
        self.eval_phasors_body(beta_rel_rad, wr, wi, drift, f1, f2);
    }

    /// What [`WaveField::eval_phasors`] computes.
    #[inline(always)]
    fn eval_phasors_body(
        &self,
        beta_rel_rad: f64,
        wr: &[f64],
        wi: &[f64],
        drift: bool,
        f1: &mut [f64; 6],
        f2: &mut [f64; 6],
    ) {
        let (i0, i1, w, mirror) = heading_weights(&self.headings, beta_rel_rad);
        let v: [f64; 6] = if i0 == i1 || w == 0.0 {
            self.excitation_sums([i0], wr, wi)[0]
        } else {
            let [sa, sb] = self.excitation_sums([i0, i1], wr, wi);
            core::array::from_fn(|dof| (1.0 - w) * sa[dof] + w * sb[dof])
        };
        for dof in 0..6 {
            f1[dof] = if mirror { v[dof] * MIRROR_SIGN[dof] } else { v[dof] };
        }
        *f2 = [0.0; 6];
        if drift && let Some(q) = &self.qtf {
            q.loads(beta_rel_rad, wr, wi, f2);
        } else if drift && self.has_drift && !self.drift_dofs.is_empty() {
            // Newman: F₂ = Re{P Q̄}, P = Σ a D e^{iθ}, Q = Σ a e^{iθ}
            let (j0, j1, wd, mirror_d) = heading_weights(&self.drift_headings, beta_rel_rad);
            let single = j0 == j1 || wd == 0.0;
            let mix = |a: (f64, f64), b: (f64, f64)| {
                ((1.0 - wd) * a.0 + wd * b.0, (1.0 - wd) * a.1 + wd * b.1)
            };
            let pad = |s: [(f64, f64); 3]| {
                core::array::from_fn(|k| s.get(k).copied().unwrap_or_default())
            };
            // P for each drift DOF, and Q
            let (p, q): ([(f64, f64); 6], (f64, f64)) = match (self.drift_dofs.len() <= 3, single) {
                (true, true) => {
                    let ([s], q) = self.drift_sums::<1, 3>([j0], wr, wi);
                    (pad(s), q)
                }
                (true, false) => {
                    let ([sa, sb], q) = self.drift_sums::<2, 3>([j0, j1], wr, wi);
                    (pad(core::array::from_fn(|k| mix(sa[k], sb[k]))), q)
                }
                (false, true) => {
                    let ([s], q) = self.drift_sums::<1, 6>([j0], wr, wi);
                    (s, q)
                }
                (false, false) => {
                    let ([sa, sb], q) = self.drift_sums::<2, 6>([j0, j1], wr, wi);
                    (core::array::from_fn(|k| mix(sa[k], sb[k])), q)
                }
            };
            for (k, &dof) in self.drift_dofs.iter().enumerate() {
                let v = p[k].0 * q.0 + p[k].1 * q.1;
                f2[dof] = if mirror_d { v * MIRROR_SIGN[dof] } else { v };
            }
        }
    }

    /// `Re Σ_c X_c w_c` of the 6 DOFs at each database heading in `hs`, in one pass over the
    /// chunks (then the components past the last whole chunk, in order, from the flat tables).
    /// Four partial sums per DOF over the lanes, folded in a fixed order: the result differs
    /// from a plain left-to-right sum by round-off only.
    #[inline(always)]
    fn excitation_sums<const H: usize>(
        &self,
        hs: [usize; H],
        wr: &[f64],
        wi: &[f64],
    ) -> [[f64; 6]; H] {
        let n = self.omega.len();
        let nc = n / LANES;
        let (a4, b4) = (wr.as_chunks::<LANES>().0, wi.as_chunks::<LANES>().0);
        let tabs: [&[XChunk]; H] = core::array::from_fn(|h| &self.chunk_x[hs[h] * nc..][..nc]);
        // one pass per heading keeps the 6 × 4 partial sums in registers
        let mut acc = [[[0.0; LANES]; 6]; H];
        for h in 0..H {
            let mut s = [[0.0; LANES]; 6];
            for ((t, a), b) in tabs[h].iter().zip(a4).zip(b4) {
                acc_excitation(&mut s, t, a, b);
            }
            acc[h] = s;
        }
        core::array::from_fn(|h| {
            core::array::from_fn(|dof| {
                let (xr, xi) = (
                    &self.tab_xr[(hs[h] * 6 + dof) * n..][..n],
                    &self.tab_xi[(hs[h] * 6 + dof) * n..][..n],
                );
                let mut v = fold(&acc[h][dof]);
                for c in nc * LANES..n {
                    v += xr[c] * wr[c] - xi[c] * wi[c];
                }
                v
            })
        })
    }

    /// `Σ_c D_c w_c` (complex, `(re, im)`) of the first `D` drift slots at each drift heading
    /// in `hs`, and `Σ_c w_c`, in one pass; the summation order of
    /// [`WaveField::excitation_sums`].
    #[inline(always)]
    #[allow(clippy::type_complexity)]
    fn drift_sums<const H: usize, const D: usize>(
        &self,
        hs: [usize; H],
        wr: &[f64],
        wi: &[f64],
    ) -> ([[(f64, f64); D]; H], (f64, f64)) {
        let n = self.omega.len();
        let nc = n / LANES;
        let (a4, b4) = (wr.as_chunks::<LANES>().0, wi.as_chunks::<LANES>().0);
        let tabs: [&[DChunk]; H] = core::array::from_fn(|h| &self.chunk_d[hs[h] * nc..][..nc]);
        // one pass per heading keeps the partial sums in registers
        let mut sr = [[[0.0; LANES]; D]; H];
        let mut si = [[[0.0; LANES]; D]; H];
        for h in 0..H {
            let (mut pr, mut pi) = ([[0.0; LANES]; D], [[0.0; LANES]; D]);
            for ((t, a), b) in tabs[h].iter().zip(a4).zip(b4) {
                acc_drift(&mut pr, &mut pi, t, a, b);
            }
            (sr[h], si[h]) = (pr, pi);
        }
        let (mut qr, mut qi) = ([0.0; LANES], [0.0; LANES]);
        for (a, b) in a4.iter().zip(b4).take(nc) {
            for l in 0..LANES {
                qr[l] += a[l];
                qi[l] += b[l];
            }
        }
        let dofs = &self.drift_dofs;
        let out = core::array::from_fn(|h| {
            core::array::from_fn(|k| {
                let dof = dofs[k.min(dofs.len() - 1)];
                let t = &self.tab_d[(hs[h] * 6 + dof) * n..][..n];
                let (mut r, mut i) = (fold(&sr[h][k]), fold(&si[h][k]));
                for c in nc * LANES..n {
                    r += t[c] * wr[c];
                    i += t[c] * wi[c];
                }
                (r, i)
            })
        });
        let (mut r, mut i) = (fold(&qr), fold(&qi));
        for c in nc * LANES..n {
            r += wr[c];
            i += wi[c];
        }
        (out, (r, i))
    }

    /// First- and second-order loads at the CoG at the current step time plus `half_steps`
    /// half steps (0, 1 or 2), for the relative heading `beta_rel_rad`. Adds into `f1`, `f2`.
    /// The reference single-time evaluation (straight per-component sums, tables interpolated
    /// in heading on the fly). With the full QTF, the slow drift is its decomposition's (the
    /// direct double sum is the test's reference) and this allocates.
    pub fn loads(&self, half_steps: u32, beta_rel_rad: f64, f1: &mut [f64; 6], f2: &mut [f64; 6]) {
        let (i0, i1, w, mirror) = heading_weights(&self.headings, beta_rel_rad);
        let (j0, j1, wd, mirror_d) = heading_weights(&self.drift_headings, beta_rel_rad);
        let n = self.omega.len();
        let mut p = [Complex::new(0.0, 0.0); 6];
        let mut q = Complex::new(0.0, 0.0);
        let newman = self.has_drift && self.qtf.is_none();
        let (mut er, mut ei) = (Vec::new(), Vec::new());
        for c in 0..n {
            let mut e = Complex::new(self.wr[c], self.wi[c]);
            let r = Complex::new(self.rhr[c], self.rhi[c]);
            for _ in 0..half_steps {
                e *= r;
            }
            if self.qtf.is_some() {
                er.push(e.re);
                ei.push(e.im);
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
            if newman {
                for dof in 0..6 {
                    let d = self.tab_d[(j0 * 6 + dof) * n + c] * (1.0 - wd)
                        + self.tab_d[(j1 * 6 + dof) * n + c] * wd;
                    p[dof] += e * d;
                }
                q += e;
            }
        }
        if newman {
            for dof in 0..6 {
                let v = (p[dof] * q.conj()).re;
                f2[dof] += if mirror_d { v * MIRROR_SIGN[dof] } else { v };
            }
        }
        if let Some(m) = &self.qtf {
            let mut v = [0.0; 6];
            m.loads(beta_rel_rad, &er, &ei, &mut v);
            for dof in 0..6 {
                f2[dof] += v[dof];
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
    /// discrete form of `∫ 2 S(ω) D(ω) dω`. With the full QTF, `D_k` is its diagonal `T_kk`
    /// (of the truncated decomposition).
    pub fn mean_drift(&self, beta_rel_rad: f64) -> [f64; 6] {
        let mut m = [0.0; 6];
        if let Some(q) = &self.qtf {
            let (h0, h1, w, mirror) = heading_weights(&q.headings, beta_rel_rad);
            for c in 0..self.omega.len() {
                for dof in 0..6 {
                    let v = (1.0 - w) * q.diagonal(h0, dof, c) + w * q.diagonal(h1, dof, c);
                    m[dof] +=
                        self.amp[c] * self.amp[c] * if mirror { v * MIRROR_SIGN[dof] } else { v };
                }
            }
            return m;
        }
        let (j0, j1, wd, mirror) = heading_weights(&self.drift_headings, beta_rel_rad);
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

    /// The AVX2 build of the sums gives the portable build's result bit for bit (same
    /// operations, same order), at headings on and between database headings.
    #[test]
    #[cfg(target_arch = "x86_64")]
    fn avx2_sums_equal_portable_sums_bit_for_bit() {
        if !std::arch::is_x86_feature_detected!("avx2") {
            eprintln!("no AVX2 on this CPU: nothing to compare");
            return;
        }
        let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/tanker/tanker");
        let db = crate::hydro::wamit::import(&p, &crate::hydro::wamit::ImportOptions::default())
            .unwrap();
        let lc = &db.loading_conditions[0];
        // and with the full QTF (of Newman's form here)
        let mut db_qtf = db.clone();
        db_qtf.qtf = Some(Qtf::newman(lc.mean_drift.as_ref().unwrap()));
        for (db, n) in [(&db, 7), (&db, 120), (&db_qtf, 7), (&db_qtf, 120)] {
            let sea = SeaState::jonswap(2.0, 8.0, 1.4, 0.7, n, 5);
            let wf = WaveField::new(db, lc, &sea, 0.0).unwrap();
            assert_eq!(wf.uses_full_qtf(), db.qtf.is_some());
            for beta in [0.0, 0.3, -1.2, 3.0] {
                let (mut a1, mut a2, mut b1, mut b2) = ([0.0; 6], [0.0; 6], [0.0; 6], [0.0; 6]);
                #[allow(unsafe_code)]
                // SAFETY: AVX2 is present (checked above).
                unsafe {
                    wf.eval_phasors_avx2(beta, &wf.wr, &wf.wi, true, &mut a1, &mut a2)
                };
                wf.eval_phasors_body(beta, &wf.wr, &wf.wi, true, &mut b1, &mut b2);
                assert_eq!(a1.map(f64::to_bits), b1.map(f64::to_bits), "n {n} β {beta}");
                assert_eq!(a2.map(f64::to_bits), b2.map(f64::to_bits), "n {n} β {beta}");
                assert!(a1.iter().any(|v| *v != 0.0) && a2.iter().any(|v| *v != 0.0));
            }
        }
    }

    #[test]
    fn dispersion() {
        assert!((wave_number(1.0, 9.81, None) - 1.0 / 9.81).abs() < 1e-12);
        let k = wave_number(0.5, 9.81, Some(58.4));
        assert!((9.81 * k * (k * 58.4).tanh() - 0.25).abs() < 1e-10);
    }
}
