//! Static capability: how much of the thrusters' capacity a steady load τ needs.
//!
//! The **utilisation** of τ (N, N, N·m) on a set of thrusters is the smallest t such that some
//! allocation meets τ exactly with every thruster at no more than t of its rating:
//!
//! ```text
//! u(τ) = min t   subject to   Σᵢ Bᵢ fᵢ = τ,   fᵢ ∈ t·Pᵢ
//! ```
//!
//! where Pᵢ is the thrust disc of radius F_max,i of an azimuth (fᵢ = (fx, fy)) or the interval
//! [F_min,i, F_max,i] along a fixed thruster's axis. u ≤ 1 means the load can be held; u > 1 by
//! how much it cannot; `INFINITY` that the thrusters left cannot produce τ at all (too few to
//! span the three degrees of freedom in that direction). This is what a DP capability analysis
//! balances (DNV-ST-0111 Level 2: the thrusters at their limits against the mean environment),
//! and what the on-board consequence analysis asks after each worst-case failure.
//!
//! # Method: the dual, a two-variable convex problem
//!
//! The attainable set A = Σᵢ Bᵢ Pᵢ is convex, and u is its gauge. By convex duality
//! u(τ) = max_y y·τ / σ(y), with σ(y) = Σᵢ σᵢ(Bᵢᵀ y) the support function of A:
//! σᵢ(w) = F_max,i ‖w‖ for an azimuth, F_max,i·max(w, 0) + |F_min,i|·max(−w, 0) for a fixed
//! thruster. With d = τ/|τ|, u = |τ| / min { σ(y) : d·y = 1 }: a convex minimisation over a
//! plane, two unknowns whatever the number of thrusters. It is solved by Newton's method with a
//! backtracking line search on a smoothed σ (‖w‖ → √(‖w‖² + ε²), max(s, 0) → (s + √(s² + ε²))/2,
//! which overestimates σ by at most ε·Σ F_max), with ε lowered stage by stage (continuation) so
//! that the kinks of σ do not stall Newton. No trigonometry, no allocation, a bounded number of
//! iterations.
//!
//! # Certificate
//!
//! Every answer is checked against its own dual: at the minimiser y*, the allocation
//! fᵢ = u·∇σᵢ is primal feasible (after a least-squares correction of the residual B f − τ,
//! which the smoothing leaves); its largest utilisation is an **upper** bound on u(τ)
//! ([`Balance::utilisation`]) and |τ|/σ(y*) with the exact σ is a **lower** bound
//! ([`Balance::lower_bound`]). Their gap is the solver's error, whatever went on inside;
//! [`Balance::converged`] says it is within [`GAP_TOL`]. The tests also compare against an
//! independent linear programme on polygonised thrust discs.

use nalgebra::{ComplexField, Matrix2, Matrix3, RealField, Vector2, Vector3};
use protocol::MAX_THRUSTERS;

use crate::allocation::{Kind, Thruster};
use crate::math::{Real, mat_vec, norm2, norm3};

/// Relative gap between the upper and lower bound at which an answer counts as converged.
pub const GAP_TOL: f64 = 1e-5;

/// Smoothing at the last stage, relative to the largest rating. In `f32` the smoothing cannot
/// go below what the precision resolves, so the last stage there is 10⁻⁴ (a utilisation low by
/// at most 10⁻⁴·n relative); in `f64` it is 10⁻⁹.
fn eps_final<T: Real>() -> T {
    if T::default_epsilon() > T::c(1e-10) { T::c(1e-4) } else { T::c(1e-9) }
}

/// Newton iterations per continuation stage (each stage starts from the last one's answer).
const ITER_PER_STAGE: u32 = 12;

/// Halvings of the line search: 40 in f64; 8 in f32, where a Newton step that must be cut
/// below 2⁻⁸ is one whose decrease the value test can no longer tell from rounding (each
/// halving is one more pass over the thrusters, in the on-board check's every period).
fn line_search<T: Real>() -> u32 {
    if T::default_epsilon() > T::c(1e-10) { 8 } else { 40 }
}

/// Largest utilisation reported as a number; beyond it the load cannot be held by any margin
/// that matters and the answer is `INFINITY` (the thrusters do not span τ's direction).
const MAX_FINITE: f64 = 1e9;

/// One thruster in normalised units: forces in units of the largest rating, moments in units of
/// that rating times the largest lever arm, so that the three rows weigh alike.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Col<T: Real> {
    c1: Vector3<T>,
    c2: Vector3<T>,
    /// An azimuth (two force components) or a fixed thruster (one, along c1).
    azimuth: bool,
    /// Rating (normalised).
    f_max: T,
    /// |lowest thrust| of a fixed thruster (normalised); 0 for an azimuth.
    f_rev: T,
}

/// The answer for one load.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Balance<T: Real> {
    /// Utilisation u(τ) (–): the largest |fᵢ|/F_max,i of [`Balance::forces`], an upper bound on
    /// the optimum. `INFINITY` when the thrusters cannot produce τ.
    pub utilisation: T,
    /// The dual's lower bound on u(τ) (–). Equal to `utilisation` within [`GAP_TOL`] when
    /// converged.
    pub lower_bound: T,
    /// The allocation at the optimum, per thruster in layout order: (fx, fy) body frame for an
    /// azimuth, (f, 0) along the axis for a fixed thruster (N). Σ Bᵢ fᵢ = τ. Zero for the
    /// thrusters not available, and all zero when `utilisation` is infinite.
    pub forces: [Vector2<T>; MAX_THRUSTERS],
    /// The binding combination: the unit dual direction y* (surge, sway, yaw in the normalised
    /// units, yaw per largest lever arm). Its largest component says which degree of freedom
    /// limits; every thruster with a non-zero share of it is at `utilisation` of its rating.
    pub limiting: Vector3<T>,
    /// The gap between the bounds is within [`GAP_TOL`].
    pub converged: bool,
    /// Newton iterations used.
    pub iterations: u32,
}

/// Where the last solve ended, to start the next one from (the on-board check tracks a slowly
/// changing load, so a warm start needs one or two iterations).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Warm<T: Real> {
    y: Vector3<T>,
    valid: bool,
}

impl<T: Real> Default for Warm<T> {
    fn default() -> Self {
        Warm { y: Vector3::zeros(), valid: false }
    }
}

/// The static capability solver for one thruster layout.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Capability<T: Real> {
    n: usize,
    cols: [Col<T>; MAX_THRUSTERS],
    force_scale_n: T,
    length_scale_m: T,
}

/// Adds the symmetric matrix with entries `e(uᵢ, uⱼ, vᵢ, vⱼ)` to `h`, u and v the components of
/// `u` and `v`: the six distinct entries computed once, each with the same operations as the
/// full product it stands for (nalgebra's generic 3×3 products cost several times the
/// instructions on the M4F).
#[inline(always)]
fn add_sym<T: Real>(
    h: &mut Matrix3<T>,
    u: &Vector3<T>,
    v: &Vector3<T>,
    e: impl Fn(T, T, T, T) -> T,
) {
    let (e11, e22, e33) = (e(u.x, u.x, v.x, v.x), e(u.y, u.y, v.y, v.y), e(u.z, u.z, v.z, v.z));
    let (e21, e31, e32) = (e(u.y, u.x, v.y, v.x), e(u.z, u.x, v.z, v.x), e(u.z, u.y, v.z, v.y));
    h.m11 += e11;
    h.m22 += e22;
    h.m33 += e33;
    h.m21 += e21;
    h.m12 += e21;
    h.m31 += e31;
    h.m13 += e31;
    h.m32 += e32;
    h.m23 += e32;
}

/// The plane d·y = 1, parametrised as y = d + P z.
struct Plane<T: Real> {
    d: Vector3<T>,
    e1: Vector3<T>,
    e2: Vector3<T>,
}

impl<T: Real> Plane<T> {
    fn new(d: Vector3<T>) -> Self {
        // The axis least aligned with d gives a well-conditioned orthonormal basis.
        let (ax, ay, az) = (ComplexField::abs(d.x), ComplexField::abs(d.y), ComplexField::abs(d.z));
        let axis = if ax <= ay && ax <= az {
            Vector3::x()
        } else if ay <= az {
            Vector3::y()
        } else {
            Vector3::z()
        };
        let c = d.cross(&axis);
        let e1 = c / norm3(&c);
        let e2 = d.cross(&e1);
        Plane { d, e1, e2 }
    }

    fn point(&self, z: &Vector2<T>) -> Vector3<T> {
        self.d + self.e1 * z.x + self.e2 * z.y
    }
}

impl<T: Real> Capability<T> {
    /// A solver for `thrusters` (at most [`MAX_THRUSTERS`]; further ones are ignored).
    pub fn new(thrusters: &[Thruster<T>]) -> Self {
        let z = T::c(0.0);
        let mut force = z;
        let mut length = T::c(1.0);
        for t in thrusters.iter().take(MAX_THRUSTERS) {
            force = RealField::max(force, t.max_thrust_n);
            let arm = (t.x_m * t.x_m + t.y_m * t.y_m).sqrt_fast();
            length = RealField::max(length, arm);
        }
        if force <= z {
            force = T::c(1.0);
        }
        let blank =
            Col { c1: Vector3::zeros(), c2: Vector3::zeros(), azimuth: false, f_max: z, f_rev: z };
        let mut cols = [blank; MAX_THRUSTERS];
        let mut n = 0;
        for (c, t) in cols.iter_mut().zip(thrusters.iter()) {
            let (x, y) = (t.x_m / length, t.y_m / length);
            let f_max = RealField::max(t.max_thrust_n, z) / force;
            *c = match t.kind {
                Kind::Azimuth { .. } => Col {
                    c1: Vector3::new(T::c(1.0), z, -y),
                    c2: Vector3::new(z, T::c(1.0), x),
                    azimuth: true,
                    f_max,
                    f_rev: z,
                },
                Kind::Fixed { angle_rad, min_thrust_n } => {
                    let (s, co) = angle_rad.sin_cos_fast();
                    Col {
                        c1: Vector3::new(co, s, x * s - y * co),
                        c2: Vector3::zeros(),
                        azimuth: false,
                        f_max,
                        f_rev: -RealField::min(min_thrust_n, z) / force,
                    }
                }
            };
            n += 1;
        }
        Capability { n, cols, force_scale_n: force, length_scale_m: length }
    }

    /// Number of thrusters.
    pub fn len(&self) -> usize {
        self.n
    }

    /// `true` when the layout has no thrusters.
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    fn normalise(&self, tau: &Vector3<T>) -> Vector3<T> {
        Vector3::new(
            tau.x / self.force_scale_n,
            tau.y / self.force_scale_n,
            tau.z / (self.force_scale_n * self.length_scale_m),
        )
    }

    fn active(&self, available: &[bool; MAX_THRUSTERS]) -> impl Iterator<Item = &Col<T>> + Clone {
        self.cols.iter().zip(available.iter()).take(self.n).filter(|(_, a)| **a).map(|(c, _)| c)
    }

    /// σ_ε(y) with its gradient and Hessian (in y), over the available thrusters.
    fn support(
        &self,
        y: &Vector3<T>,
        eps: T,
        available: &[bool; MAX_THRUSTERS],
    ) -> (T, Vector3<T>, Matrix3<T>) {
        let half = T::c(0.5);
        let one = T::c(1.0);
        let e2 = eps * eps;
        let mut s = T::c(0.0);
        let mut g = Vector3::zeros();
        let mut h = Matrix3::zeros();
        for c in self.active(available) {
            let w1 = c.c1.dot(y);
            if c.azimuth {
                let w2 = c.c2.dot(y);
                let q = (w1 * w1 + w2 * w2 + e2).sqrt_fast();
                s += c.f_max * q;
                let gw = Vector2::new(w1, w2) * (c.f_max / q);
                g += c.c1 * gw.x + c.c2 * gw.y;
                // f/q (I − w wᵀ/q²) in w, mapped back through [c1 c2].
                let k = c.f_max / q;
                let q2 = q * q;
                let h11 = k * (one - w1 * w1 / q2);
                let h12 = -k * w1 * w2 / q2;
                let h22 = k * (one - w2 * w2 / q2);
                add_sym(&mut h, &c.c1, &c.c2, |ai, aj, bi, bj| {
                    ai * aj * h11 + (ai * bj + bi * aj) * h12 + bi * bj * h22
                });
            } else {
                let q = (w1 * w1 + e2).sqrt_fast();
                s += c.f_max * (w1 + q) * half + c.f_rev * (q - w1) * half;
                let d1 = c.f_max * (one + w1 / q) * half - c.f_rev * (one - w1 / q) * half;
                let d2 = (c.f_max + c.f_rev) * half * e2 / (q * q * q);
                g += c.c1 * d1;
                add_sym(&mut h, &c.c1, &c.c1, |ai, aj, _, _| ai * aj * d2);
            }
        }
        (s, g, h)
    }

    /// The exact σ(y) (no smoothing): the dual's lower bound uses it.
    fn support_exact(&self, y: &Vector3<T>, available: &[bool; MAX_THRUSTERS]) -> T {
        let z = T::c(0.0);
        let mut s = z;
        for c in self.active(available) {
            let w1 = c.c1.dot(y);
            s += if c.azimuth {
                let w2 = c.c2.dot(y);
                c.f_max * (w1 * w1 + w2 * w2).sqrt_fast()
            } else {
                c.f_max * RealField::max(w1, z) + c.f_rev * RealField::max(-w1, z)
            };
        }
        s
    }

    /// Newton on the plane at smoothing `eps` from `z`, at most `max_iter` iterations; returns
    /// the iterations used and σ_ε at the final `z`.
    fn newton(
        &self,
        plane: &Plane<T>,
        z: &mut Vector2<T>,
        eps: T,
        max_iter: u32,
        available: &[bool; MAX_THRUSTERS],
    ) -> (u32, T) {
        let mut used = 0;
        let (mut s, mut g3, mut h3) = self.support(&plane.point(z), eps, available);
        let tiny = T::default_epsilon() * T::c(16.0);
        for _ in 0..max_iter {
            used += 1;
            let g = Vector2::new(plane.e1.dot(&g3), plane.e2.dot(&g3));
            let he1 = mat_vec(&h3, &plane.e1);
            let he2 = mat_vec(&h3, &plane.e2);
            let h12 = plane.e1.dot(&he2);
            let mut h = Matrix2::new(plane.e1.dot(&he1), h12, h12, plane.e2.dot(&he2));
            // A little Levenberg damping keeps the step defined where σ is flat in one direction.
            let damp = (ComplexField::abs(h.m11) + ComplexField::abs(h.m22)) * T::c(1e-12) + tiny;
            h.m11 += damp;
            h.m22 += damp;
            let det = h.m11 * h.m22 - h.m12 * h.m21;
            let step = if det > T::c(0.0) && ComplexField::is_finite(&det) {
                Vector2::new(-(h.m22 * g.x - h.m12 * g.y) / det, -(h.m11 * g.y - h.m21 * g.x) / det)
            } else {
                -g
            };
            let slope = g.dot(&step);
            if slope >= T::c(0.0) || !ComplexField::is_finite(&slope) {
                break;
            }
            // Newton decrement: predicted decrease −slope/2, relative to σ, down to what the
            // precision resolves of σ (10⁻¹⁴ in f64; in f32 the value test of the line search
            // below cannot see a smaller decrease and would only halve the step 40 times).
            let resolved = RealField::max(T::c(1e-14), T::default_epsilon() * T::c(32.0));
            if -slope <= s * resolved + tiny * tiny {
                break;
            }
            let mut t = T::c(1.0);
            let mut accepted = false;
            for _ in 0..line_search::<T>() {
                let zn = *z + step * t;
                let (sn, gn, hn) = self.support(&plane.point(&zn), eps, available);
                if sn <= s + T::c(1e-4) * t * slope && ComplexField::is_finite(&sn) {
                    *z = zn;
                    s = sn;
                    g3 = gn;
                    h3 = hn;
                    accepted = true;
                    break;
                }
                t *= T::c(0.5);
            }
            if !accepted {
                break;
            }
        }
        (used, s)
    }

    /// u(τ) for the thrusters with `available[i]`, solved to convergence from a cold start,
    /// with the allocation at the optimum and its certificate (see the module docs).
    pub fn utilisation(&self, tau: &Vector3<T>, available: &[bool; MAX_THRUSTERS]) -> Balance<T> {
        let mut warm = Warm::default();
        self.solve(tau, available, &mut warm, None)
    }

    /// u(τ) from where `warm` left off, at the last smoothing stage only, at most `max_iter`
    /// Newton iterations: the on-board check's bounded-cost form. Returns the dual's estimate
    /// |τ|/σ(y) at the point reached, with the exact σ (a lower bound on u, tight once
    /// converged); `warm` is updated.
    pub fn utilisation_warm(
        &self,
        tau: &Vector3<T>,
        available: &[bool; MAX_THRUSTERS],
        warm: &mut Warm<T>,
        max_iter: u32,
    ) -> T {
        let t = self.normalise(tau);
        let r = norm3(&t);
        if r <= T::c(0.0) || !ComplexField::is_finite(&r) {
            return if r <= T::c(0.0) { T::c(0.0) } else { T::c(f64::INFINITY) };
        }
        let plane = Plane::new(t / r);
        let mut z = self.start(&plane, warm);
        let eps = eps_final::<T>();
        let (_, s) = self.newton(&plane, &mut z, eps, max_iter, available);
        let y = plane.point(&z);
        *warm = Warm { y, valid: true };
        let u = self.gauge(r, s, eps, available);
        // Weak duality makes |τ|/σ(y) with the exact σ a lower bound at any y, and a tighter
        // one than the smoothed σ gives.
        let s_exact = self.support_exact(&y, available);
        if ComplexField::is_finite(&u) && s_exact > T::c(0.0) { r / s_exact } else { u }
    }

    /// The gauge |τ|/σ, or `INFINITY` when σ is no more than the smoothing itself (τ outside
    /// the span) or the ratio is beyond any margin.
    fn gauge(&self, r: T, s: T, eps: T, available: &[bool; MAX_THRUSTERS]) -> T {
        let mut floor = T::c(0.0);
        for c in self.active(available) {
            floor += (c.f_max + c.f_rev) * eps;
        }
        let u = r / s;
        if s <= floor * T::c(2.0) || !ComplexField::is_finite(&u) || u > T::c(MAX_FINITE) {
            T::c(f64::INFINITY)
        } else {
            u
        }
    }

    /// The starting point on `plane`: the warm y scaled onto the plane, or the plane's origin.
    fn start(&self, plane: &Plane<T>, warm: &Warm<T>) -> Vector2<T> {
        let dy = plane.d.dot(&warm.y);
        if warm.valid && dy > T::c(1e-6) * norm3(&warm.y) {
            let y = warm.y / dy - plane.d;
            Vector2::new(plane.e1.dot(&y), plane.e2.dot(&y))
        } else {
            Vector2::zeros()
        }
    }

    /// The cold or warm solve with continuation and the certificate.
    fn solve(
        &self,
        tau: &Vector3<T>,
        available: &[bool; MAX_THRUSTERS],
        warm: &mut Warm<T>,
        max_iter: Option<u32>,
    ) -> Balance<T> {
        let zero = T::c(0.0);
        let mut out = Balance {
            utilisation: zero,
            lower_bound: zero,
            forces: [Vector2::zeros(); MAX_THRUSTERS],
            limiting: Vector3::zeros(),
            converged: true,
            iterations: 0,
        };
        let t = self.normalise(tau);
        let r = norm3(&t);
        if !ComplexField::is_finite(&r) {
            out.utilisation = T::c(f64::INFINITY);
            out.lower_bound = out.utilisation;
            out.converged = false;
            return out;
        }
        if r <= zero {
            return out;
        }
        let plane = Plane::new(t / r);
        let mut z = self.start(&plane, warm);
        let last = eps_final::<T>();
        let mut eps = if warm.valid { last } else { T::c(0.1) };
        let budget = max_iter.unwrap_or(u32::MAX);
        loop {
            let left = budget.saturating_sub(out.iterations);
            out.iterations +=
                self.newton(&plane, &mut z, eps, ITER_PER_STAGE.min(left), available).0;
            if eps <= last || out.iterations >= budget {
                break;
            }
            eps = RealField::max(eps * T::c(0.1), last);
        }
        let y = plane.point(&z);
        *warm = Warm { y, valid: true };
        out.limiting = y / norm3(&y);
        let (s, _, _) = self.support(&y, eps, available);
        let u = self.gauge(r, s, eps, available);
        if !ComplexField::is_finite(&u) {
            out.utilisation = u;
            out.lower_bound = u;
            out.converged = true;
            return out;
        }
        // Weak duality: any y gives |τ|·(d·y)/σ(y) ≤ u(τ); d·y = 1 on the plane.
        let s_exact = self.support_exact(&y, available);
        out.lower_bound = if s_exact > zero { r / s_exact } else { T::c(f64::INFINITY) };
        self.recover(&t, &y, out.lower_bound, available, &mut out);
        let gap = out.utilisation - out.lower_bound;
        out.converged = ComplexField::is_finite(&out.utilisation)
            && gap <= T::c(GAP_TOL) * out.utilisation + T::default_epsilon() * T::c(64.0);
        out
    }

    /// The primal allocation from the dual point y*. A thruster whose share w = Bᵢᵀy* is not
    /// zero is at the optimum at full utilisation along w (fᵢ = u F_max,i w/‖w‖, the gradient of
    /// its support function); a thruster with w = 0 is free, and takes whatever of τ the others
    /// leave, by a least-norm solve over the free thrusters (the busy ones enter that solve with a
    /// weight 10⁻⁶ of theirs, which keeps it defined when the free ones do not span three degrees
    /// of freedom and corrects the rounding of the busy ones). The allocation then meets τ to
    /// rounding, and its largest utilisation is the upper bound.
    fn recover(
        &self,
        t: &Vector3<T>,
        y: &Vector3<T>,
        u: T,
        available: &[bool; MAX_THRUSTERS],
        out: &mut Balance<T>,
    ) {
        let zero = T::c(0.0);
        let mut f = [Vector2::<T>::zeros(); MAX_THRUSTERS];
        let mut share = [zero; MAX_THRUSTERS];
        let mut biggest = zero;
        let each = self.cols.iter().zip(available.iter()).zip(share.iter_mut()).take(self.n);
        for ((c, _), sh) in each.filter(|((_, a), _)| **a) {
            let w1 = c.c1.dot(y);
            let w2 = if c.azimuth { c.c2.dot(y) } else { zero };
            *sh = (w1 * w1 + w2 * w2).sqrt_fast();
            biggest = RealField::max(biggest, *sh);
        }
        let free_below = biggest * T::c(1e-6);
        let mut made = Vector3::zeros();
        let mut gram = Matrix3::zeros();
        let mut weight = [zero; MAX_THRUSTERS];
        let each = self.cols.iter().zip(available.iter()).zip(f.iter_mut());
        let each = each.zip(share.iter().zip(weight.iter_mut())).take(self.n);
        for (((c, _), fi), (&sh, wt)) in each.filter(|(((_, a), _), _)| **a) {
            let w1 = c.c1.dot(y);
            if sh > free_below {
                *fi = if c.azimuth {
                    Vector2::new(w1, c.c2.dot(y)) * (u * c.f_max / sh)
                } else if w1 > zero {
                    Vector2::new(u * c.f_max, zero)
                } else {
                    Vector2::new(-u * c.f_rev, zero)
                };
                // A fixed thruster held at zero by being non-reversible must stay there.
                let at_stop = !c.azimuth && w1 <= zero && c.f_rev <= zero;
                *wt = if at_stop { zero } else { c.f_max * T::c(1e-6) };
            } else {
                *wt = c.f_max;
            }
            made += c.c1 * fi.x + c.c2 * fi.y;
            gram += (c.c1 * c.c1.transpose() + c.c2 * c.c2.transpose()) * *wt;
        }
        // A relative ridge keeps the solve defined when the thrusters left span fewer than three
        // degrees of freedom (a τ inside their span is then still met to rounding).
        let ridge = (gram.m11 + gram.m22 + gram.m33)
            * RealField::max(T::c(1e-13), T::default_epsilon() * T::c(16.0));
        let corr = (gram + Matrix3::identity() * ridge).cholesky().map(|ch| ch.solve(&(t - made)));
        let mut worst = zero;
        let each = self.cols.iter().zip(available.iter()).zip(f.iter_mut()).zip(weight.iter());
        for (((c, _), fi), &wt) in each.take(self.n).filter(|(((_, a), _), _)| **a) {
            if let Some(l) = corr {
                fi.x += c.c1.dot(&l) * wt;
                if c.azimuth {
                    fi.y += c.c2.dot(&l) * wt;
                }
            }
            let used = if c.azimuth {
                norm2(fi) / c.f_max
            } else if fi.x >= zero {
                fi.x / c.f_max
            } else if c.f_rev > zero {
                -fi.x / c.f_rev
            } else if -fi.x <= c.f_max * T::c(1e-9) {
                // Rounding of a free, non-reversible thruster's correction below zero.
                fi.x = zero;
                zero
            } else {
                T::c(f64::INFINITY)
            };
            if c.f_max > zero || c.f_rev > zero {
                worst = RealField::max(worst, used);
            }
        }
        if corr.is_none() {
            // No full-rank correction: the residual stays, so this allocation proves nothing.
            worst = T::c(f64::INFINITY);
        }
        out.utilisation = worst;
        for (o, fi) in out.forces.iter_mut().zip(f.iter()) {
            *o = *fi * self.force_scale_n;
        }
    }
}
