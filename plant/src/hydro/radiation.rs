//! Radiation memory: state-space fit of the retardation functions and the convolution
//! reference (docs/MODEL.md §3, §4).
//!
//! For each significant coupling (i, j) the frequency response
//! `K_ij(jω) = B_ij(ω) + jω (A_ij(ω) − A∞_ij)` is fitted by a rational function
//! `P(s)/Q(s)` with deg Q = n, deg P = n − 1 and P(0) = 0 (relative degree one and zero DC gain,
//! the structural properties of a radiation kernel), as in Perez & Fossen's FDI toolbox:
//! linearised least squares iterated with Sanathanan–Koerner weights `1/|Q_prev(jω)|`, unstable
//! roots of Q reflected into the left half plane, then the numerator refitted with Q fixed.
//! The order is the smallest `n ≤ max_order` whose fit has `R² ≥ r2_target` in both A and B
//! ("where the data allows": otherwise the best order is kept and the report says so).
//! The result is realised in modal form (1×1 blocks for real poles, 2×2 for complex pairs),
//! which is stable by construction (all poles have negative real part) and cheap to step.
//!
//! The convolution form `μ(t) = ∫₀ᵗ K(t − s) ν(s) ds` with
//! `K(t) = (2/π) ∫₀^∞ B(ω) cos(ωt) dω` (trapezoidal rule over the database's frequencies,
//! B(0) = 0, truncated at the last frequency) is the independent reference.

use crate::error::{PlantError, Result};
use crate::util::r_squared;
use nalgebra::{Complex, DMatrix, DVector, Matrix6};

/// Options of the fit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FitOptions {
    /// Goodness of fit required in A and in B (R²). Default 0.99: at most 1 % of the variance
    /// of the data left unexplained (the plant asks for more, [`crate::sim::PLANT_FIT`]).
    pub r2_target: f64,
    /// Largest order tried. Default 12.
    pub max_order: usize,
    /// Smallest order tried. Default 2.
    pub min_order: usize,
    /// A coupling (i, j) is significant when `max|K_ij| ≥ threshold · √(max|K_ii| · max|K_jj|)`.
    /// Default 0.02: couplings below 2 % of the geometric mean of their diagonal terms are left
    /// out of the state-space model (and out of the convolution reference).
    pub significance: f64,
    /// Sanathanan–Koerner iterations. Default 30.
    pub iterations: usize,
    /// Highest frequency used in the fit and in its R² (rad/s); `None`: all data. Independently
    /// of this, the fit range always ends before the first frequency where any diagonal damping
    /// `B_ii` is negative (below −10⁻³ of its peak), which only happens at BEM irregular
    /// frequencies (unphysical data).
    pub omega_max_rad_s: Option<f64>,
    /// Whether [`fit_all`] enforces passivity ([`super::passivity::enforce`]) when the fit is
    /// not passive. Default false (opt-in): it is not yet good enough to be the default (on the
    /// shipped T-U barge database it would cost R² 0.76 in B55 and is rejected by the floor
    /// below; on the tanker with the plant's options it is accepted, but the state-space
    /// response then differs from the convolution of the data by 3.7 % RMS in heave, against
    /// 1.1 % unenforced, `tests/radiation_fit.rs`).
    pub enforce_passivity: bool,
    /// The enforced fit is kept only if every coupling still has R² ≥ this in A and in B;
    /// otherwise the fit is left as fitted (and reported as not passive). Default 0.99, the
    /// default [`FitOptions::r2_target`]: enforcing passivity must not leave a coupling worse
    /// than an unenforced fit is required to be.
    pub enforcement_r2_floor: f64,
}

impl Default for FitOptions {
    fn default() -> Self {
        FitOptions {
            r2_target: 0.99,
            max_order: 12,
            min_order: 2,
            significance: 0.02,
            iterations: 30,
            omega_max_rad_s: None,
            enforce_passivity: false,
            enforcement_r2_floor: 0.99,
        }
    }
}

/// One fitted coupling in modal form: `ż = a z + b ν_j`, `μ_i = c·z`.
#[derive(Debug, Clone, PartialEq)]
pub struct CouplingFit {
    /// Row (force DOF), 0-based.
    pub i: usize,
    /// Column (velocity DOF), 0-based.
    pub j: usize,
    /// Order (number of states).
    pub order: usize,
    /// R² of the fitted A_ij(ω) against the data.
    pub r2_a: f64,
    /// R² of the fitted B_ij(ω) against the data.
    pub r2_b: f64,
    /// Whether the target R² was reached in both.
    pub meets_target: bool,
    /// Poles (rad/s), one per real pole, one per complex pair (the one with positive imaginary
    /// part).
    pub poles: Vec<Complex<f64>>,
    /// Modal blocks.
    pub blocks: Vec<ModalBlock>,
}

/// A real or complex-pair modal block (SI units: output in N or N·m per unit input velocity).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ModalBlock {
    /// `ż = p z + u`, `y = r z`.
    Real {
        /// Pole (1/s), negative.
        p: f64,
        /// Residue.
        r: f64,
    },
    /// Complex pair: `ζ̇ = p ζ + u` (ζ = x1 + i x2), `y = 2 Re(r ζ) = 2 (r_re x1 − r_im x2)`.
    Pair {
        /// Pole real part (1/s), negative.
        re: f64,
        /// Pole imaginary part (rad/s), positive.
        im: f64,
        /// Residue real part.
        r_re: f64,
        /// Residue imaginary part.
        r_im: f64,
    },
}

impl CouplingFit {
    /// Frequency response of the fitted model at `ω`.
    pub fn response(&self, w: f64) -> Complex<f64> {
        let s = Complex::new(0.0, w);
        let mut k = Complex::new(0.0, 0.0);
        for b in &self.blocks {
            match *b {
                ModalBlock::Real { p, r } => k += r / (s - p),
                ModalBlock::Pair { re, im, r_re, r_im } => {
                    let p = Complex::new(re, im);
                    let r = Complex::new(r_re, r_im);
                    k += r / (s - p) + r.conj() / (s - p.conj());
                }
            }
        }
        k
    }

    /// Largest pole magnitude (rad/s): the explicit step must keep `h · this` small (RK4 is
    /// stable for real poles up to `h|p| ≈ 2.78`).
    pub fn fastest_pole_rad_s(&self) -> f64 {
        self.poles.iter().map(|p| p.norm()).fold(0.0, f64::max)
    }
}

/// The fitted radiation model of a 6×6 kernel.
#[derive(Debug, Clone, PartialEq)]
pub struct RadiationFit {
    /// Fitted couplings (significant ones only).
    pub couplings: Vec<CouplingFit>,
    /// Couplings judged negligible, with their relative size.
    pub skipped: Vec<(usize, usize, f64)>,
    /// Options used.
    pub options: FitOptions,
    /// Frequency range actually fitted (rad/s).
    pub omega_range_rad_s: (f64, f64),
    /// Number of frequencies fitted.
    pub n_frequencies: usize,
    /// What passivity enforcement did, when [`FitOptions::enforce_passivity`] asked for it.
    pub enforcement: Option<crate::hydro::passivity::Enforcement>,
}

/// Retardation data of one 6×6 kernel: frequencies, A(ω), B(ω), A∞ (all in the same frame).
#[derive(Debug, Clone)]
pub struct KernelData {
    /// Frequencies (rad/s), ascending.
    pub omega_rad_s: Vec<f64>,
    /// A(ω).
    pub added_mass: Vec<Matrix6<f64>>,
    /// B(ω).
    pub damping: Vec<Matrix6<f64>>,
    /// A∞.
    pub added_mass_inf: Matrix6<f64>,
}

impl KernelData {
    /// `K_ij(jω_k)` for all k.
    pub fn k_ij(&self, i: usize, j: usize) -> Vec<Complex<f64>> {
        self.omega_rad_s
            .iter()
            .enumerate()
            .map(|(k, w)| {
                Complex::new(
                    self.damping[k][(i, j)],
                    w * (self.added_mass[k][(i, j)] - self.added_mass_inf[(i, j)]),
                )
            })
            .collect()
    }
}

fn poly_eval(c: &[f64], s: Complex<f64>) -> Complex<f64> {
    // c[m] is the coefficient of s^m
    let mut acc = Complex::new(0.0, 0.0);
    for &cm in c.iter().rev() {
        acc = acc * s + cm;
    }
    acc
}

fn poly_roots(q: &[f64]) -> Vec<Complex<f64>> {
    // monic polynomial with coefficients q[0..n] (q[n] = 1): companion matrix eigenvalues
    let n = q.len() - 1;
    if n == 0 {
        return Vec::new();
    }
    let mut c = DMatrix::<f64>::zeros(n, n);
    for k in 0..n {
        c[(0, k)] = -q[n - 1 - k] / q[n];
    }
    for k in 1..n {
        c[(k, k - 1)] = 1.0;
    }
    c.complex_eigenvalues().iter().copied().collect()
}

fn poly_from_roots(r: &[Complex<f64>]) -> Vec<f64> {
    let mut c = vec![Complex::new(1.0, 0.0)];
    for &root in r {
        let mut n = vec![Complex::new(0.0, 0.0); c.len() + 1];
        for (m, &cm) in c.iter().enumerate() {
            n[m + 1] += cm;
            n[m] -= cm * root;
        }
        c = n;
    }
    c.iter().map(|v| v.re).collect()
}

fn lstsq(a: DMatrix<f64>, b: DVector<f64>) -> Option<DVector<f64>> {
    // column scaling for conditioning
    let ncol = a.ncols();
    let mut a = a;
    let mut sc = vec![1.0; ncol];
    for (c, s) in sc.iter_mut().enumerate() {
        let n = a.column(c).norm();
        if n > 0.0 {
            *s = n;
            a.column_mut(c).scale_mut(1.0 / n);
        }
    }
    let svd = a.svd(true, true);
    let x = svd.solve(&b, 1e-12).ok()?;
    Some(DVector::from_fn(ncol, |c, _| x[c] / sc[c]))
}

/// Fit one coupling's kernel `k` (samples at `w`, SI) with order `n`. Returns the numerator
/// (p[0] = 0) and the monic stable denominator, in the scaled variable `s/ws`, and the value
/// scale.
fn fit_order(
    w: &[f64],
    k: &[Complex<f64>],
    n: usize,
    iters: usize,
    ws: f64,
    score: &mut dyn FnMut(&[f64], &[f64], f64, f64) -> f64,
) -> Option<(f64, Vec<f64>, Vec<f64>, f64, f64)> {
    let ks = k.iter().map(|v| v.norm()).fold(0.0, f64::max);
    if ks == 0.0 {
        return None;
    }
    let kn: Vec<Complex<f64>> = k.iter().map(|v| v / ks).collect();
    let sv: Vec<Complex<f64>> = w.iter().map(|wk| Complex::new(0.0, wk / ws)).collect();
    let m = w.len();
    // unknowns: p_1..p_{n-1} (n-1), q_0..q_{n-1} (n)
    let nu = 2 * n - 1;
    let mut best: Option<(f64, Vec<f64>, Vec<f64>)> = None;
    // Three weightings of the data: uniform, and 1/√ω, 1/ω (more weight at low frequency,
    // where A = A∞ + Im K/ω is most sensitive); the best result over all is kept.
    for scheme in 0..3 {
        let base: Vec<f64> = w.iter().map(|wk| (wk / ws).powf(-0.5 * scheme as f64)).collect();
        let mut q: Vec<f64> = vec![0.0; n + 1];
        q[n] = 1.0;
        let mut weights = base.clone();
        for it in 0..iters {
            let mut a = DMatrix::<f64>::zeros(2 * m, nu);
            let mut b = DVector::<f64>::zeros(2 * m);
            for r in 0..m {
                let s = sv[r];
                let wt = weights[r];
                let mut col = 0;
                let mut sp = s;
                for _ in 1..n {
                    a[(2 * r, col)] = sp.re * wt;
                    a[(2 * r + 1, col)] = sp.im * wt;
                    sp *= s;
                    col += 1;
                }
                let mut sq = Complex::new(1.0, 0.0);
                for _ in 0..n {
                    let v = -kn[r] * sq;
                    a[(2 * r, col)] = v.re * wt;
                    a[(2 * r + 1, col)] = v.im * wt;
                    sq *= s;
                    col += 1;
                }
                let rhs = kn[r] * sq; // sq = s^n
                b[2 * r] = rhs.re * wt;
                b[2 * r + 1] = rhs.im * wt;
            }
            let x = lstsq(a, b)?;
            for c in 0..n {
                q[c] = x[n - 1 + c];
            }
            for r in 0..m {
                let qv = poly_eval(&q, sv[r]).norm();
                weights[r] = if qv > 0.0 { base[r] / qv } else { base[r] };
            }
            if it >= 2
                && let Some((p, qs)) = stabilise_and_refit(&q, &sv, &kn, n, &base)
            {
                let sc = score(&p, &qs, ws, ks);
                if sc.is_finite() && best.as_ref().is_none_or(|b| sc > b.0) {
                    best = Some((sc, p, qs));
                }
            }
        }
    }
    best.map(|(sc, p, q)| (sc, p, q, ws, ks))
}

fn stabilise_and_refit(
    q: &[f64],
    sv: &[Complex<f64>],
    kn: &[Complex<f64>],
    n: usize,
    base: &[f64],
) -> Option<(Vec<f64>, Vec<f64>)> {
    let m = sv.len();
    // stabilise: reflect right-half-plane roots
    let roots: Vec<Complex<f64>> = poly_roots(q)
        .into_iter()
        .map(|r| if r.re > 0.0 { Complex::new(-r.re, r.im) } else { r })
        .map(|r| if r.re == 0.0 { Complex::new(-1e-6, r.im) } else { r })
        .collect();
    let q = poly_from_roots(&roots);
    // numerator with Q fixed: min Σ |P(s)/Q(s) − K|²
    let mut a = DMatrix::<f64>::zeros(2 * m, n - 1);
    let mut b = DVector::<f64>::zeros(2 * m);
    for r in 0..m {
        let s = sv[r];
        let qv = poly_eval(&q, s);
        let mut sp = s;
        for c in 0..n - 1 {
            let v = sp / qv * base[r];
            a[(2 * r, c)] = v.re;
            a[(2 * r + 1, c)] = v.im;
            sp *= s;
        }
        b[2 * r] = kn[r].re * base[r];
        b[2 * r + 1] = kn[r].im * base[r];
    }
    let x = lstsq(a, b)?;
    let mut p = vec![0.0; n];
    for c in 0..n - 1 {
        p[c + 1] = x[c];
    }
    Some((p, q))
}

/// Modal realisation (SI) of `ks · P(s/ws)/Q(s/ws)`.
fn modal(p: &[f64], q: &[f64], ws: f64, ks: f64) -> Option<(Vec<ModalBlock>, Vec<Complex<f64>>)> {
    let roots = poly_roots(q);
    let n = roots.len();
    // derivative of Q
    let dq: Vec<f64> = (1..q.len()).map(|m| q[m] * m as f64).collect();
    let mut blocks = Vec::new();
    let mut poles = Vec::new();
    let mut used = vec![false; n];
    for a in 0..n {
        if used[a] {
            continue;
        }
        used[a] = true;
        let r = roots[a];
        let d = poly_eval(&dq, r);
        if d.norm() == 0.0 {
            return None; // repeated pole
        }
        let res = poly_eval(p, r) / d;
        // K(s) = ks Σ res/(s/ws − r) = Σ ks ws res / (s − ws r)
        let pole = r * ws;
        let rr = res * ks * ws;
        if r.im.abs() <= 1e-9 * r.norm().max(1e-300) {
            blocks.push(ModalBlock::Real { p: pole.re, r: rr.re });
            poles.push(Complex::new(pole.re, 0.0));
        } else {
            // find and consume the conjugate
            let mut best = None;
            let mut bd = f64::INFINITY;
            for (b, rb) in roots.iter().enumerate() {
                if !used[b] {
                    let dd = (rb - r.conj()).norm();
                    if dd < bd {
                        bd = dd;
                        best = Some(b);
                    }
                }
            }
            if let Some(b) = best {
                used[b] = true;
            }
            let (pp, rp) = if pole.im > 0.0 { (pole, rr) } else { (pole.conj(), rr.conj()) };
            blocks.push(ModalBlock::Pair { re: pp.re, im: pp.im, r_re: rp.re, r_im: rp.im });
            poles.push(pp);
        }
    }
    Some((blocks, poles))
}

/// R² of the fitted A_ij and B_ij against the data.
pub(crate) fn fit_quality(data: &KernelData, i: usize, j: usize, cf: &CouplingFit) -> (f64, f64) {
    let w = &data.omega_rad_s;
    let b: Vec<f64> = (0..w.len()).map(|k| data.damping[k][(i, j)]).collect();
    let a: Vec<f64> = (0..w.len()).map(|k| data.added_mass[k][(i, j)]).collect();
    let kf: Vec<Complex<f64>> = w.iter().map(|&wk| cf.response(wk)).collect();
    let bf: Vec<f64> = kf.iter().map(|v| v.re).collect();
    let af: Vec<f64> =
        kf.iter().zip(w).map(|(v, wk)| data.added_mass_inf[(i, j)] + v.im / wk).collect();
    (r_squared(&a, &af), r_squared(&b, &bf))
}

/// Fit one coupling, choosing the order by goodness of fit.
pub fn fit_coupling(
    data: &KernelData,
    i: usize,
    j: usize,
    opt: &FitOptions,
) -> Result<CouplingFit> {
    let k = data.k_ij(i, j);
    let mut best: Option<CouplingFit> = None;
    for n in opt.min_order.max(2)..=opt.max_order.max(2) {
        let mut score = |p: &[f64], q: &[f64], ws: f64, ks: f64| -> f64 {
            match modal(p, q, ws, ks) {
                Some((blocks, poles)) if poles.iter().all(|p| p.re < 0.0) => {
                    let cf = CouplingFit {
                        i,
                        j,
                        order: 0,
                        r2_a: 0.0,
                        r2_b: 0.0,
                        meets_target: false,
                        poles,
                        blocks,
                    };
                    let (ra, rb) = fit_quality(data, i, j, &cf);
                    ra.min(rb)
                }
                _ => f64::NEG_INFINITY,
            }
        };
        // frequency scales tried: the frequency of the largest |K|, and the geometric mean
        // of the fitted range; the better fit is kept
        let w = &data.omega_rad_s;
        let w_peak = w
            .iter()
            .zip(&k)
            .fold(
                (0.0, 1.0),
                |(bk, bw), (wk, kk)| if kk.norm() > bk { (kk.norm(), *wk) } else { (bk, bw) },
            )
            .1;
        let w_geo = (w[0] * w[w.len() - 1]).sqrt();
        let mut chosen: Option<(f64, Vec<f64>, Vec<f64>, f64, f64)> = None;
        for ws in [w_peak, w_geo] {
            if let Some(c) = fit_order(w, &k, n, opt.iterations, ws, &mut score)
                && chosen.as_ref().is_none_or(|b| c.0 > b.0)
            {
                chosen = Some(c);
            }
        }
        let Some((_, p, q, ws, ks)) = chosen else {
            continue;
        };
        let Some((blocks, poles)) = modal(&p, &q, ws, ks) else { continue };
        if poles.iter().any(|p| p.re >= 0.0 || !p.re.is_finite() || !p.im.is_finite()) {
            continue;
        }
        let order =
            blocks.iter().map(|b| if matches!(b, ModalBlock::Real { .. }) { 1 } else { 2 }).sum();
        let mut cf =
            CouplingFit { i, j, order, r2_a: 0.0, r2_b: 0.0, meets_target: false, poles, blocks };
        let (ra, rb) = fit_quality(data, i, j, &cf);
        cf.r2_a = ra;
        cf.r2_b = rb;
        cf.meets_target = ra >= opt.r2_target && rb >= opt.r2_target;
        if cf.meets_target {
            return Ok(cf);
        }
        let better = match &best {
            None => true,
            Some(b) => ra.min(rb) > b.r2_a.min(b.r2_b),
        };
        if better {
            best = Some(cf);
        }
    }
    best.ok_or_else(|| {
        PlantError::invalid(format!("radiation fit of K{}{} failed at every order", i + 1, j + 1))
    })
}

/// Which couplings are significant (see [`FitOptions::significance`]); returns
/// `(significant, skipped)`, the latter with the relative size.
pub fn significant_couplings(
    data: &KernelData,
    threshold: f64,
) -> (Vec<(usize, usize)>, Vec<(usize, usize, f64)>) {
    let peak = |i: usize, j: usize| data.k_ij(i, j).iter().map(|v| v.norm()).fold(0.0, f64::max);
    let diag: Vec<f64> = (0..6).map(|i| peak(i, i)).collect();
    let mut sig = Vec::new();
    let mut skip = Vec::new();
    for i in 0..6 {
        for j in 0..6 {
            let p = peak(i, j);
            let reference = (diag[i] * diag[j]).sqrt();
            if reference == 0.0 || p == 0.0 {
                continue;
            }
            let rel = p / reference;
            if rel >= threshold {
                sig.push((i, j));
            } else {
                skip.push((i, j, rel));
            }
        }
    }
    (sig, skip)
}

/// Fit every significant coupling.
pub fn fit_all(data: &KernelData, opt: &FitOptions) -> Result<RadiationFit> {
    let data = &data.fit_range(opt);
    if data.omega_rad_s.len() < 6 {
        return Err(PlantError::invalid(format!(
            "radiation fit: only {} usable frequencies in the fit range",
            data.omega_rad_s.len()
        )));
    }
    let (sig, skipped) = significant_couplings(data, opt.significance);
    let couplings =
        sig.iter().map(|&(i, j)| fit_coupling(data, i, j, opt)).collect::<Result<Vec<_>>>()?;
    let w = &data.omega_rad_s;
    let mut fit = RadiationFit {
        couplings,
        skipped,
        options: *opt,
        omega_range_rad_s: (w[0], w[w.len() - 1]),
        n_frequencies: w.len(),
        enforcement: None,
    };
    if opt.enforce_passivity {
        let mut enforced = fit.clone();
        let mut e = crate::hydro::passivity::enforce(&mut enforced, data);
        e.accepted = e.worst_r2 >= opt.enforcement_r2_floor;
        if e.accepted {
            fit = enforced;
        }
        fit.enforcement = Some(e);
    }
    Ok(fit)
}

/// Passivity check of a fitted 6×6 kernel (docs/MODEL.md §4: "stable, passive blocks"): the
/// radiation force must not put energy into the body, i.e. the Hermitian part
/// `H(ω) = ½ (K(jω) + K(jω)ᴴ)` of the fitted frequency response must be positive
/// semi-definite at every frequency. Its eigenvalues are taken after the diagonal scaling
/// `S⁻¹ H S⁻¹`, `S_ii = √(max_ω Re K_ii(jω))` over the grid, so that DOFs of different units
/// compare and the largest diagonal term is 1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Passivity {
    /// Smallest scaled eigenvalue over the grid (dimensionless; ≥ 0 for a passive fit).
    pub min_eigenvalue: f64,
    /// Frequency of the smallest eigenvalue (rad/s).
    pub omega_at_min_rad_s: f64,
    /// Frequencies checked.
    pub n_frequencies: usize,
    /// Grid range (rad/s).
    pub omega_range_rad_s: (f64, f64),
    /// Whether `min_eigenvalue ≥ −`[`Passivity::TOLERANCE`].
    pub passive: bool,
}

impl Passivity {
    /// Round-off allowance on the scaled eigenvalues.
    pub const TOLERANCE: f64 = 1e-6;
}

impl RadiationFit {
    /// The fitted 6×6 frequency response `K(jω)` (skipped couplings are zero).
    pub fn response_matrix(&self, w: f64) -> Matrix6<Complex<f64>> {
        let mut k = Matrix6::from_element(Complex::new(0.0, 0.0));
        for c in &self.couplings {
            k[(c.i, c.j)] += c.response(w);
        }
        k
    }

    /// The default passivity grid: `n` log-spaced frequencies from a tenth of the fitted
    /// range's lowest frequency to ten times its highest (the fitted model responds beyond
    /// the data too), and around every complex pole `p` the seven frequencies
    /// `Im p + k |Re p|`, k = −3..3, inside that range (a lightly damped pole's peak can be
    /// narrower than the log spacing). Ascending.
    pub fn passivity_grid(&self, n: usize) -> Vec<f64> {
        let (lo, hi) = (0.1 * self.omega_range_rad_s.0, 10.0 * self.omega_range_rad_s.1);
        let n = n.max(2);
        let mut g: Vec<f64> =
            (0..n).map(|q| lo * (hi / lo).powf(q as f64 / (n - 1) as f64)).collect();
        for c in &self.couplings {
            for p in c.poles.iter().filter(|p| p.im > 0.0) {
                for k in -3..=3 {
                    let w = p.im + k as f64 * p.re.abs();
                    if w > lo && w < hi {
                        g.push(w);
                    }
                }
            }
        }
        g.sort_by(f64::total_cmp);
        g.dedup();
        g
    }

    /// The diagonal scaling of the passivity check: per DOF the largest `Re K_ii(jω)` over
    /// [`RadiationFit::passivity_grid`]`(400)`.
    pub fn passivity_scaling(&self) -> [f64; 6] {
        let mut scale = [0.0f64; 6];
        for w in self.passivity_grid(400) {
            let h = self.hermitian_part(w);
            for i in 0..6 {
                scale[i] = scale[i].max(h[(i, i)].re);
            }
        }
        scale
    }

    /// [`Passivity`] on [`RadiationFit::passivity_grid`]`(n)`.
    pub fn passivity(&self, n: usize) -> Passivity {
        self.passivity_on(&self.passivity_grid(n))
    }

    /// Hermitian part `½ (K + Kᴴ)` of the fitted response at `w`.
    fn hermitian_part(&self, w: f64) -> Matrix6<Complex<f64>> {
        let k = self.response_matrix(w);
        (k + k.adjoint()) * Complex::new(0.5, 0.0)
    }

    /// [`Passivity`] on the given frequencies (rad/s, at least one); the diagonal scaling is
    /// always taken over [`RadiationFit::passivity_grid`]`(400)`, so that results on
    /// different grids compare.
    pub fn passivity_on(&self, grid: &[f64]) -> Passivity {
        let scale = self.passivity_scaling();
        let inv: Vec<f64> =
            scale.iter().map(|&s| if s > 0.0 { 1.0 / s.sqrt() } else { 1.0 }).collect();
        let mut best = (f64::INFINITY, f64::NAN);
        for &w in grid {
            let h = self.hermitian_part(w);
            let m = Matrix6::from_fn(|i, j| h[(i, j)] * (inv[i] * inv[j]));
            let lam = m.symmetric_eigenvalues().min();
            if lam < best.0 {
                best = (lam, w);
            }
        }
        Passivity {
            min_eigenvalue: best.0,
            omega_at_min_rad_s: best.1,
            n_frequencies: grid.len(),
            omega_range_rad_s: (
                grid.iter().copied().fold(f64::INFINITY, f64::min),
                grid.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            ),
            passive: best.0 >= -Passivity::TOLERANCE,
        }
    }

    /// Total number of states.
    pub fn n_states(&self) -> usize {
        self.couplings.iter().map(|c| c.order).sum()
    }

    /// Human-readable fit report: for each coupling its order and the R² of A and of B.
    pub fn report(&self) -> String {
        let mut s = String::new();
        s.push_str(&format!(
            "radiation fit: target R2 >= {} in A and B, max order {}, significance {}, \
             fit range {:.4}..{:.4} rad/s ({} frequencies)\n",
            self.options.r2_target,
            self.options.max_order,
            self.options.significance,
            self.omega_range_rad_s.0,
            self.omega_range_rad_s.1,
            self.n_frequencies
        ));
        s.push_str("coupling,order,r2_A,r2_B,meets_target,fastest_pole_rad_s\n");
        for c in &self.couplings {
            s.push_str(&format!(
                "K{}{},{},{:.5},{:.5},{},{:.3}\n",
                c.i + 1,
                c.j + 1,
                c.order,
                c.r2_a,
                c.r2_b,
                c.meets_target,
                c.fastest_pole_rad_s()
            ));
        }
        s.push_str(&format!("total states: {}\n", self.n_states()));
        let p = self.passivity(400);
        s.push_str(&format!(
            "passivity: min eigenvalue of the scaled Hermitian part of K(jw) {:.3e} at {:.4} rad/s \
             ({} frequencies {:.4}..{:.3} rad/s): {}\n",
            p.min_eigenvalue,
            p.omega_at_min_rad_s,
            p.n_frequencies,
            p.omega_range_rad_s.0,
            p.omega_range_rad_s.1,
            if p.passive { "passive" } else { "NOT PASSIVE" }
        ));
        if let Some(e) = &self.enforcement {
            if e.rounds == 0 {
                s.push_str("passivity enforcement: not needed\n");
            } else if !e.accepted {
                s.push_str(&format!(
                    "passivity enforcement: rejected, the fit is left as fitted: after {} rounds \
                     of residue perturbation (min eigenvalue {:.3e} -> {:.3e}) the worst R2 of a \
                     coupling would be {:.4} < {}\n",
                    e.rounds,
                    e.before.min_eigenvalue,
                    e.after.min_eigenvalue,
                    e.worst_r2,
                    self.options.enforcement_r2_floor
                ));
            } else {
                s.push_str(&format!(
                    "passivity enforcement: {} rounds of residue perturbation, min eigenvalue \
                     {:.3e} -> {:.3e}, largest change of a coupling {:.2e} of its scale (R2 above \
                     are after it)\n",
                    e.rounds,
                    e.before.min_eigenvalue,
                    e.after.min_eigenvalue,
                    e.max_relative_change
                ));
            }
        }
        for (i, j, rel) in &self.skipped {
            s.push_str(&format!("skipped K{}{} (relative size {:.2e})\n", i + 1, j + 1, rel));
        }
        s
    }

    /// Build the runtime state-space model: the real blocks first, then the complex pairs,
    /// each grouped by coupling (see [`RadiationSs`] for the state layout).
    pub fn state_space(&self) -> RadiationSs {
        let mut blocks = Vec::new();
        for real in [true, false] {
            for c in &self.couplings {
                for b in &c.blocks {
                    if matches!(b, ModalBlock::Real { .. }) == real {
                        blocks.push(SsBlock { i: c.i, j: c.j, block: *b });
                    }
                }
            }
        }
        RadiationSs::new(blocks)
    }
}

/// One modal block wired from velocity `j` to force `i`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SsBlock {
    /// Force DOF.
    pub i: usize,
    /// Velocity DOF.
    pub j: usize,
    /// The block.
    pub block: ModalBlock,
}

/// A run of consecutive blocks of one coupling (velocity `j` → force `i`), indices `start..end`
/// into the real or the pair arrays of [`RadiationSs`].
#[derive(Debug, Clone, Copy, PartialEq)]
struct Segment {
    i: usize,
    j: usize,
    start: usize,
    end: usize,
}

/// Runtime radiation state-space: all blocks, with a flat state vector.
///
/// State layout: one state per real block, in `blocks` order, then the first components `x1`
/// of the complex pairs (in `blocks` order), then their second components `x2`. The
/// coefficients are kept as flat arrays per block kind and the blocks grouped by coupling, so
/// that [`RadiationSs::eval`] runs straight loops without branching or index look-ups.
#[derive(Debug, Clone, PartialEq)]
pub struct RadiationSs {
    /// Blocks: the real ones, then the pairs.
    pub blocks: Vec<SsBlock>,
    /// Total number of states.
    pub n_states: usize,
    n_real: usize,
    n_pair: usize,
    real_segments: Vec<Segment>,
    pair_segments: Vec<Segment>,
    /// real blocks: pole, residue
    real_p: Vec<f64>,
    real_r: Vec<f64>,
    /// pairs: pole (re, im), twice the residue (re, im)
    pair_re: Vec<f64>,
    pair_im: Vec<f64>,
    pair_r2re: Vec<f64>,
    pair_r2im: Vec<f64>,
}

impl RadiationSs {
    /// From blocks; reorders them (real blocks first, stable) as the state layout requires.
    pub fn new(blocks: Vec<SsBlock>) -> Self {
        let (mut reals, mut pairs) = (Vec::new(), Vec::new());
        for b in blocks {
            if matches!(b.block, ModalBlock::Real { .. }) { reals.push(b) } else { pairs.push(b) }
        }
        let segments = |list: &[SsBlock]| {
            let mut segs: Vec<Segment> = Vec::new();
            for (k, b) in list.iter().enumerate() {
                match segs.last_mut() {
                    Some(s) if s.i == b.i && s.j == b.j && s.end == k => s.end = k + 1,
                    _ => segs.push(Segment { i: b.i, j: b.j, start: k, end: k + 1 }),
                }
            }
            segs
        };
        let mut ss = RadiationSs {
            blocks: Vec::new(),
            n_states: reals.len() + 2 * pairs.len(),
            n_real: reals.len(),
            n_pair: pairs.len(),
            real_segments: segments(&reals),
            pair_segments: segments(&pairs),
            real_p: Vec::new(),
            real_r: Vec::new(),
            pair_re: Vec::new(),
            pair_im: Vec::new(),
            pair_r2re: Vec::new(),
            pair_r2im: Vec::new(),
        };
        for b in &reals {
            if let ModalBlock::Real { p, r } = b.block {
                ss.real_p.push(p);
                ss.real_r.push(r);
            }
        }
        for b in &pairs {
            if let ModalBlock::Pair { re, im, r_re, r_im } = b.block {
                ss.pair_re.push(re);
                ss.pair_im.push(im);
                ss.pair_r2re.push(2.0 * r_re);
                ss.pair_r2im.push(2.0 * r_im);
            }
        }
        reals.extend(pairs);
        ss.blocks = reals;
        ss
    }

    /// State derivative `ż` for states `z` and body velocity `nu`, and the radiation force
    /// `μ = C z` (N, N·m): per real block `ż = p z + ν_j`, `μ_i += r z`; per pair
    /// `ẋ1 = Re p x1 − Im p x2 + ν_j`, `ẋ2 = Im p x1 + Re p x2`, `μ_i += 2 (Re r x1 − Im r x2)`.
    /// No allocation.
    pub fn eval(&self, z: &[f64], nu: &[f64; 6], dz: &mut [f64], mu: &mut [f64; 6]) {
        *mu = [0.0; 6];
        let (nr, np) = (self.n_real, self.n_pair);
        let (zr, zp) = z[..nr + 2 * np].split_at(nr);
        let (z1, z2) = zp.split_at(np);
        let (dr, dp) = dz[..nr + 2 * np].split_at_mut(nr);
        let (d1, d2) = dp.split_at_mut(np);
        for s in &self.real_segments {
            let u = nu[s.j];
            let r = s.start..s.end;
            let (x, d) = (&zr[r.clone()], &mut dr[r.clone()]);
            let (p, rr) = (&self.real_p[r.clone()], &self.real_r[r]);
            let mut acc = 0.0;
            for q in 0..x.len().min(d.len()).min(p.len()).min(rr.len()) {
                d[q] = p[q] * x[q] + u;
                acc += rr[q] * x[q];
            }
            mu[s.i] += acc;
        }
        for s in &self.pair_segments {
            let u = nu[s.j];
            let r = s.start..s.end;
            let (x1, x2) = (&z1[r.clone()], &z2[r.clone()]);
            let (e1, e2) = (&mut d1[r.clone()], &mut d2[r.clone()]);
            let (re, im) = (&self.pair_re[r.clone()], &self.pair_im[r.clone()]);
            let (cr, ci) = (&self.pair_r2re[r.clone()], &self.pair_r2im[r]);
            let m = x1.len().min(x2.len()).min(e1.len()).min(e2.len()).min(re.len());
            let m = m.min(im.len()).min(cr.len()).min(ci.len());
            let mut acc = 0.0;
            for q in 0..m {
                let (a, b) = (x1[q], x2[q]);
                e1[q] = re[q] * a - im[q] * b + u;
                e2[q] = im[q] * a + re[q] * b;
                acc += cr[q] * a - ci[q] * b;
            }
            mu[s.i] += acc;
        }
    }

    /// Largest pole magnitude (rad/s).
    pub fn fastest_pole_rad_s(&self) -> f64 {
        self.blocks
            .iter()
            .map(|b| match b.block {
                ModalBlock::Real { p, .. } => p.abs(),
                ModalBlock::Pair { re, im, .. } => re.hypot(im),
            })
            .fold(0.0, f64::max)
    }
}

/// Impulse response `K(t)` of one coupling from the damping data:
/// `(2/π) ∫₀^{ω_max} B(ω) cos(ωt) dω`, with B piecewise linear between the data points
/// (B(0) = 0) and integrated exactly on each segment, so that the coarse frequency grid of a
/// BEM run does not alias at long lags. Truncated at the last frequency.
pub fn impulse_response(omega: &[f64], b: &[f64], t: f64) -> f64 {
    let mut acc = 0.0;
    let mut w0 = 0.0;
    let mut f0 = 0.0;
    for (&w1, &f1) in omega.iter().zip(b) {
        let dw = w1 - w0;
        if dw > 0.0 {
            if t.abs() < 1e-9 {
                acc += 0.5 * (f0 + f1) * dw;
            } else {
                let sl = (f1 - f0) / dw;
                let prim = |w: f64, f: f64| f * (w * t).sin() / t + sl * (w * t).cos() / (t * t);
                acc += prim(w1, f1) - prim(w0, f0);
            }
        }
        w0 = w1;
        f0 = f1;
    }
    acc * 2.0 / std::f64::consts::PI
}

/// Convolution reference of the radiation force, at a fixed step `dt`:
/// `μ_i(t_n) = Σ_j Σ_{k=0}^{N} c_k K_ij(k dt) ν_j(t_{n−k}) dt` (trapezoidal weights c_k,
/// ν = 0 before the start).
#[derive(Debug, Clone)]
pub struct RadiationConvolution {
    dt: f64,
    /// (i, j, kernel samples K(k dt), k = 0..N)
    kernels: Vec<(usize, usize, Vec<f64>)>,
    /// ring buffer of past velocities, newest at `head`
    history: Vec<[f64; 6]>,
    head: usize,
    count: usize,
}

impl RadiationConvolution {
    /// Build from the kernel data for the given couplings, memory `memory_s` (s) and step `dt`.
    /// `tail_exponent`: if `Some(n)`, the damping beyond the last frequency ω_N is extended as
    /// `B(ω_N) (ω_N/ω)^n` up to 6 ω_N (an assumption: BEM data stop at a finite frequency
    /// while the kernel needs the whole spectrum; `None` truncates).
    pub fn new(
        data: &KernelData,
        couplings: &[(usize, usize)],
        memory_s: f64,
        dt: f64,
        tail_exponent: Option<f64>,
    ) -> Result<Self> {
        if !(dt > 0.0 && memory_s > dt) {
            return Err(PlantError::invalid("convolution needs dt > 0 and memory > dt"));
        }
        let n = (memory_s / dt).ceil() as usize + 1;
        let kernels = couplings
            .iter()
            .map(|&(i, j)| {
                let mut w = data.omega_rad_s.clone();
                let mut b: Vec<f64> = data.damping.iter().map(|m| m[(i, j)]).collect();
                if let (Some(ex), Some(&wn), Some(&bn)) = (tail_exponent, w.last(), b.last()) {
                    for q in 1..=100 {
                        let wq = wn * (1.0 + 5.0 * q as f64 / 100.0);
                        w.push(wq);
                        b.push(bn * (wn / wq).powf(ex));
                    }
                }
                let ks = (0..n).map(|k| impulse_response(&w, &b, k as f64 * dt)).collect();
                (i, j, ks)
            })
            .collect();
        Ok(RadiationConvolution { dt, kernels, history: vec![[0.0; 6]; 2 * n], head: 0, count: 0 })
    }

    /// Append the velocity at the current time and return μ at the current time. No
    /// allocation.
    pub fn push(&mut self, nu: &[f64; 6]) -> [f64; 6] {
        // the history is stored twice (at p and p + n) so that the lags read one contiguous
        // slice, newest last
        let n = self.history.len() / 2;
        self.head = (self.head + 1) % n;
        self.history[self.head] = *nu;
        self.history[self.head + n] = *nu;
        self.count = (self.count + 1).min(n);
        self.current()
    }

    /// μ at the current time from the stored history.
    pub fn current(&self) -> [f64; 6] {
        let n = self.history.len() / 2;
        let m = self.count;
        let mut mu = [0.0; 6];
        if m == 0 {
            return mu;
        }
        let newest = self.head + n;
        let window = &self.history[newest + 1 - m..=newest];
        for (i, j, k) in &self.kernels {
            let mut acc = 0.0;
            for (kk, h) in k.iter().zip(window.iter().rev()) {
                acc += kk * h[*j];
            }
            // trapezoid: half weight at both ends
            acc -= 0.5 * k[0] * window[m - 1][*j];
            if m > 1 {
                acc -= 0.5 * k[m - 1] * window[0][*j];
            }
            mu[*i] += acc * self.dt;
        }
        mu
    }
}

impl KernelData {
    /// The same data restricted to the fit range of `opt` (see [`FitOptions::omega_max_rad_s`]).
    pub fn fit_range(&self, opt: &FitOptions) -> KernelData {
        let cap = opt.omega_max_rad_s.unwrap_or(f64::INFINITY);
        let mut n = 0;
        // "negative" relative to the largest value of that diagonal term, so that round-off
        // (e.g. after moving the data to the CoG) does not count
        let peak: Vec<f64> = (0..6)
            .map(|i| self.damping.iter().map(|b| b[(i, i)].abs()).fold(0.0, f64::max))
            .collect();
        for (k, w) in self.omega_rad_s.iter().enumerate() {
            if *w > cap || (0..6).any(|i| self.damping[k][(i, i)] < -1e-3 * peak[i]) {
                break;
            }
            n = k + 1;
        }
        KernelData {
            omega_rad_s: self.omega_rad_s[..n].to_vec(),
            added_mass: self.added_mass[..n].to_vec(),
            damping: self.damping[..n].to_vec(),
            added_mass_inf: self.added_mass_inf,
        }
    }

    /// Kernel data of a database moved to another point: `Hᵀ A H` etc. with `H` from
    /// [`super::database::point_transform`] (identity: about the database's reference point).
    pub fn from_db(db: &crate::hydro::database::HydroDatabase, h: &Matrix6<f64>) -> Self {
        use crate::hydro::database::to_m6;
        let ht = h.transpose();
        KernelData {
            omega_rad_s: db.omega_rad_s.clone(),
            added_mass: db.added_mass.iter().map(|a| ht * to_m6(a) * h).collect(),
            damping: db.damping.iter().map(|b| ht * to_m6(b) * h).collect(),
            added_mass_inf: ht * to_m6(&db.added_mass_inf) * h,
        }
    }
}
