//! Passivity enforcement of the fitted radiation model (docs/MODEL.md §4: "stable, passive blocks").
//!
//! The radiation force must not put energy into the body: the Hermitian part
//! `H(ω) = ½ (K(jω) + K(jω)ᴴ)` of the fitted 6×6 response must be positive semi-definite at every
//! frequency ([`super::radiation::Passivity`] is the check). A fit of good R² can still miss it
//! just outside the data, or where a lightly damped off-diagonal pole is not matched by the
//! diagonal terms, and a non-passive model can slowly gain energy in a long run.
//!
//! Method: residue perturbation (B. Gustavsen and A. Semlyen, "Enforcing passivity for
//! admittance matrices approximated by rational functions", IEEE Trans. Power Systems 16(1),
//! 2001). The poles stay where the fit put them (so every block stays stable); the residues
//! move by the least change of the fitted response over the fitted frequencies,
//! `Σ_ω Σ_ij |ΔK_ij(jω)|² / (S_i S_j)²` (S the check's diagonal scaling), such that at every
//! frequency where the smallest eigenvalue λ of the scaled Hermitian part has a negative local
//! minimum, λ rises to [`MARGIN`] (first-order perturbation of λ: `Δλ = uᴴ ΔH u`, u the scaled
//! eigenvector). The response is linear in the residues, so each round is an
//! equality-constrained least-squares problem; rounds repeat until the check passes.
//!
//! Verified by the check itself on the augmented grid (test `plant/tests/radiation_fit.rs`),
//! by the R² against the data after enforcement, and by a time-domain free decay.

use crate::hydro::radiation::{CouplingFit, KernelData, ModalBlock, Passivity, RadiationFit};
use nalgebra::{Complex, DMatrix, DVector, Matrix6};

/// Scaled eigenvalue that each violating minimum is lifted to.
pub const MARGIN: f64 = 1e-4;

/// Rounds of enforcement at most.
pub const MAX_ROUNDS: usize = 40;

/// What [`enforce`] did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Enforcement {
    /// The check before enforcement.
    pub before: Passivity,
    /// The check after.
    pub after: Passivity,
    /// Rounds used (0: the fit was passive already).
    pub rounds: usize,
    /// Largest change of a fitted coupling over the fitted frequencies, relative to the
    /// coupling's scale `S_i S_j` (dimensionless).
    pub max_relative_change: f64,
    /// Smallest R² (of A or B, over the couplings) after enforcement.
    pub worst_r2: f64,
    /// Whether the caller kept the enforced fit ([`crate::hydro::radiation::fit_all`] keeps it only
    /// if `worst_r2` ≥ [`crate::hydro::radiation::FitOptions::enforcement_r2_floor`]); [`enforce`]
    /// sets it true.
    pub accepted: bool,
}

/// The basis responses of one block at `ω`: K = Σ θ_q φ_q(jω), θ = (r) for a real block,
/// (Re r, Im r) for a pair.
fn basis(b: &ModalBlock, w: f64) -> [Complex<f64>; 2] {
    let s = Complex::new(0.0, w);
    match *b {
        ModalBlock::Real { p, .. } => [Complex::new(1.0, 0.0) / (s - p), Complex::new(0.0, 0.0)],
        ModalBlock::Pair { re, im, .. } => {
            let (p, pc) = (Complex::new(re, im), Complex::new(re, -im));
            let (a, b) = (Complex::new(1.0, 0.0) / (s - p), Complex::new(1.0, 0.0) / (s - pc));
            // r/(s−p) + r̄/(s−p̄) with r = x + iy: x (a + b) + y i (a − b)
            [a + b, Complex::new(0.0, 1.0) * (a - b)]
        }
    }
}

fn n_params(b: &ModalBlock) -> usize {
    match b {
        ModalBlock::Real { .. } => 1,
        ModalBlock::Pair { .. } => 2,
    }
}

fn add_params(b: &mut ModalBlock, d: &[f64]) {
    match b {
        ModalBlock::Real { r, .. } => *r += d[0],
        ModalBlock::Pair { r_re, r_im, .. } => {
            *r_re += d[0];
            *r_im += d[1];
        }
    }
}

/// Smallest eigenvalue of the scaled Hermitian part at `w`, and its eigenvector mapped back
/// through the scaling (`u = S⁻¹ v`).
fn smallest(fit: &RadiationFit, inv: &[f64; 6], w: f64) -> (f64, [Complex<f64>; 6]) {
    let k = fit.response_matrix(w);
    let h = (k + k.adjoint()) * Complex::new(0.5, 0.0);
    let m: Matrix6<Complex<f64>> = Matrix6::from_fn(|i, j| h[(i, j)] * (inv[i] * inv[j]));
    let e = m.symmetric_eigen();
    let (mut q, mut lam) = (0, f64::INFINITY);
    for (c, &l) in e.eigenvalues.iter().enumerate() {
        if l < lam {
            (q, lam) = (c, l);
        }
    }
    let v = e.eigenvectors.column(q);
    (lam, core::array::from_fn(|i| v[i] * inv[i]))
}

/// Negative local minima of the smallest scaled eigenvalue over `grid`, each refined by two
/// rounds of 24-point sampling between its grid neighbours (the dips of lightly damped poles
/// can be narrower than the grid spacing).
fn violations(
    fit: &RadiationFit,
    inv: &[f64; 6],
    grid: &[f64],
) -> Vec<(f64, f64, [Complex<f64>; 6])> {
    let lam: Vec<f64> = grid.iter().map(|&w| smallest(fit, inv, w).0).collect();
    let mut out = Vec::new();
    for q in 0..grid.len() {
        let left = if q > 0 { lam[q - 1] } else { f64::INFINITY };
        let right = if q + 1 < grid.len() { lam[q + 1] } else { f64::INFINITY };
        if !(lam[q] < 0.0 && lam[q] <= left && lam[q] <= right) {
            continue;
        }
        let (mut lo, mut hi) = (grid[q.saturating_sub(1)], grid[(q + 1).min(grid.len() - 1)]);
        let mut best = (grid[q], lam[q]);
        for _ in 0..2 {
            for s in 0..=24 {
                let w = lo + (hi - lo) * s as f64 / 24.0;
                let l = smallest(fit, inv, w).0;
                if l < best.1 {
                    best = (w, l);
                }
            }
            let span = (hi - lo) / 12.0;
            (lo, hi) = ((best.0 - span).max(lo), (best.0 + span).min(hi));
        }
        let (l, u) = smallest(fit, inv, best.0);
        out.push((best.0, l, u));
    }
    out
}

/// Make `fit` passive on its check grid ([`RadiationFit::passivity_grid`]`(400)`) by moving
/// its residues (see the module docs); `data` are the data it was fitted to (fit range), on
/// whose frequencies the change is minimised. Updates each coupling's R² and
/// `meets_target`. Leaves the fit as it is when it is passive already.
// One iterative algorithm (check, perturb, re-check) over shared state; it runs once per fit.
pub fn enforce(fit: &mut RadiationFit, data: &KernelData) -> Enforcement {
    let before = fit.passivity(400);
    let unchanged = |fit: &RadiationFit| Enforcement {
        before,
        after: before,
        rounds: 0,
        max_relative_change: 0.0,
        worst_r2: worst_r2(fit),
        accepted: true,
    };
    if before.passive {
        return unchanged(fit);
    }
    let inv = fit.passivity_scaling().map(|s| if s > 0.0 { 1.0 / s.sqrt() } else { 1.0 });
    let grid = fit.passivity_grid(400);
    // parameter layout: coupling by coupling, block by block
    let mut offset = Vec::with_capacity(fit.couplings.len());
    let mut n = 0;
    for c in &fit.couplings {
        offset.push(n);
        n += c.blocks.iter().map(n_params).sum::<usize>();
    }
    // the weighted change of the response over the fitted frequencies, block diagonal
    let mut qm = DMatrix::<f64>::zeros(n, n);
    for (c, &o) in fit.couplings.iter().zip(&offset) {
        // relative to the coupling's own mean square over the data (as its R² is)
        let k = data.k_ij(c.i, c.j);
        let ms = k.iter().map(|v| v.norm_sqr()).sum::<f64>() / k.len().max(1) as f64;
        let wgt = if ms > 0.0 { 1.0 / ms } else { 1.0 };
        for &w in &data.omega_rad_s {
            let phi = coupling_basis(c, w);
            for (a, pa) in phi.iter().enumerate() {
                for (b, pb) in phi.iter().enumerate() {
                    qm[(o + a, o + b)] += wgt * (pa.conj() * pb).re;
                }
            }
        }
    }
    let ridge = 1e-10 * (0..n).map(|q| qm[(q, q)]).fold(0.0, f64::max);
    for q in 0..n {
        qm[(q, q)] += ridge;
    }
    let Some(chol) = qm.clone().cholesky() else {
        return unchanged(fit);
    };
    let original = fit.clone();
    let mut rounds = 0;
    while rounds < MAX_ROUNDS {
        let v = violations(fit, &inv, &grid);
        if v.is_empty() {
            break;
        }
        rounds += 1;
        let m = v.len();
        let mut g = DMatrix::<f64>::zeros(m, n);
        let mut d = DVector::<f64>::zeros(m);
        for (r, (w, lam, u)) in v.iter().enumerate() {
            d[r] = MARGIN - lam;
            for (c, &o) in fit.couplings.iter().zip(&offset) {
                let weight = u[c.i].conj() * u[c.j];
                for (a, p) in coupling_basis(c, *w).iter().enumerate() {
                    g[(r, o + a)] = (weight * p).re;
                }
            }
        }
        // min Δθᵀ Q Δθ subject to G Δθ = d: Δθ = Q⁻¹ Gᵀ (G Q⁻¹ Gᵀ)⁻¹ d
        let qinv_gt = chol.solve(&g.transpose());
        let s = &g * &qinv_gt;
        let Some(y) = s.clone().pseudo_inverse(1e-14 * s.norm()).ok().map(|p| p * &d) else {
            break;
        };
        let dtheta = qinv_gt * y;
        for (c, &o) in fit.couplings.iter_mut().zip(&offset) {
            let mut q = o;
            for b in &mut c.blocks {
                let k = n_params(b);
                add_params(b, &dtheta.as_slice()[q..q + k]);
                q += k;
            }
        }
    }
    let mut max_relative_change: f64 = 0.0;
    for (c, c0) in fit.couplings.iter_mut().zip(&original.couplings) {
        for &w in &data.omega_rad_s {
            let dk = (c.response(w) - c0.response(w)).norm() * inv[c.i] * inv[c.j];
            max_relative_change = max_relative_change.max(dk);
        }
        let (ra, rb) = crate::hydro::radiation::fit_quality(data, c.i, c.j, c);
        c.r2_a = ra;
        c.r2_b = rb;
        c.meets_target = ra >= fit.options.r2_target && rb >= fit.options.r2_target;
    }
    let after = fit.passivity(400);
    Enforcement {
        before,
        after,
        rounds,
        max_relative_change,
        worst_r2: worst_r2(fit),
        accepted: true,
    }
}

fn worst_r2(fit: &RadiationFit) -> f64 {
    fit.couplings.iter().map(|c| c.r2_a.min(c.r2_b)).fold(1.0, f64::min)
}

/// The basis responses of every parameter of a coupling, in layout order.
fn coupling_basis(c: &CouplingFit, w: f64) -> Vec<Complex<f64>> {
    let mut out = Vec::with_capacity(c.order);
    for b in &c.blocks {
        let phi = basis(b, w);
        out.extend_from_slice(&phi[..n_params(b)]);
    }
    out
}
