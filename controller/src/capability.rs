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
use crate::azimuth_arc::{AzimuthArc, Sector, Sectors};
use crate::math::{Real, mat_vec, norm2, norm3};

/// Relative gap between the upper and lower bound at which an answer counts as converged.
pub const GAP_TOL: f64 = 1e-5;

/// Whether upper bound `u` is finite and within [`GAP_TOL`] of lower bound `lower`.
fn within_gap<T: Real>(u: T, lower: T) -> bool {
    ComplexField::is_finite(&u)
        && u - lower <= T::c(GAP_TOL) * u + T::default_epsilon() * T::c(64.0)
}

/// Most iterations of the direct search for an allocation at a degenerate optimum with
/// restricted arcs (see `Capability::polish`), and how often it tries to close the residual.
const POLISH_ITERATIONS: u32 = 20_000;
const POLISH_CHECK_EVERY: u32 = 50;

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
    /// The arc of an azimuth with a restricted range.
    arc: Option<AzimuthArc<T>>,
}

/// How [`Capability::recover`] treats a thruster: its whole thrust region, one edge of its
/// sector (moving only along it), or held at zero.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Mode<T: Real> {
    Disc,
    Edge(Vector2<T>),
    Zero,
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
        let blank = Col {
            c1: Vector3::zeros(),
            c2: Vector3::zeros(),
            azimuth: false,
            f_max: z,
            f_rev: z,
            arc: None,
        };
        let mut cols = [blank; MAX_THRUSTERS];
        let mut n = 0;
        for (c, t) in cols.iter_mut().zip(thrusters.iter()) {
            let (x, y) = (t.x_m / length, t.y_m / length);
            let f_max = RealField::max(t.max_thrust_n, z) / force;
            *c = match t.kind {
                Kind::Azimuth { arc, .. } => Col {
                    c1: Vector3::new(T::c(1.0), z, -y),
                    c2: Vector3::new(z, T::c(1.0), x),
                    azimuth: true,
                    f_max,
                    f_rev: z,
                    arc,
                },
                Kind::Fixed { angle_rad, min_thrust_n } => {
                    let (s, co) = angle_rad.sin_cos_fast();
                    Col {
                        c1: Vector3::new(co, s, x * s - y * co),
                        c2: Vector3::zeros(),
                        azimuth: false,
                        f_max,
                        f_rev: -RealField::min(min_thrust_n, z) / force,
                        arc: None,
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

    fn active<'a>(
        &'a self,
        available: &'a [bool; MAX_THRUSTERS],
        sectors: &'a Sectors<T>,
    ) -> impl Iterator<Item = (&'a Col<T>, Option<&'a Sector<T>>)> + Clone {
        let each = self.cols.iter().zip(available.iter()).zip(sectors.iter()).take(self.n);
        each.filter(|((_, a), _)| **a).map(|((c, _), sec)| (c, sec.as_ref()))
    }

    /// The thrusters whose arc is wider than π, among the available ones: bit i for thruster i.
    /// Each is confined to one half of its arc per solve, and the answer is the best over the
    /// combinations of halves (see [`crate::azimuth_arc`]).
    fn split_arcs(&self, available: &[bool; MAX_THRUSTERS]) -> u32 {
        let mut bits = 0;
        for (i, (c, &a)) in self.cols.iter().zip(available.iter()).take(self.n).enumerate() {
            if a && c.arc.is_some_and(|arc| arc.is_split()) {
                bits |= 1 << i;
            }
        }
        bits
    }

    /// The sectors of one combination: thruster i of `split` in the upper half of its arc
    /// when bit i of `combo` is set, the lower half otherwise; the others in their whole arc.
    fn sectors(&self, combo: u32) -> Sectors<T> {
        let mut out = [None; MAX_THRUSTERS];
        for (i, (o, c)) in out.iter_mut().zip(self.cols.iter()).take(self.n).enumerate() {
            *o = c.arc.map(|arc| arc.half(((combo >> i) & 1) as usize));
        }
        out
    }

    /// The combinations of halves to try for the split arcs in `split`: every subset of it.
    fn combos(split: u32) -> impl Iterator<Item = u32> {
        // The subsets of a bit set in increasing order: (c − split) & split steps through them.
        let mut next = Some(0u32);
        core::iter::from_fn(move || {
            let c = next?;
            next = if c == split { None } else { Some((c.wrapping_sub(split)) & split) };
            Some(c)
        })
    }

    /// σ_ε(y) with its gradient and Hessian (in y), over the available thrusters.
    /// An azimuth confined to a sector whose share w lies outside it is, for σ, a
    /// non-reversible fixed thruster along the sector's nearer edge e (its support there is
    /// F_max·max(w·e, 0), and it meets the disc's F_max‖w‖ with the same gradient on the edge).
    fn support(
        &self,
        y: &Vector3<T>,
        eps: T,
        available: &[bool; MAX_THRUSTERS],
        sectors: &Sectors<T>,
    ) -> (T, Vector3<T>, Matrix3<T>) {
        let half = T::c(0.5);
        let one = T::c(1.0);
        let e2 = eps * eps;
        let mut s = T::c(0.0);
        let mut g = Vector3::zeros();
        let mut h = Matrix3::zeros();
        for (c, sec) in self.active(available, sectors) {
            let w1 = c.c1.dot(y);
            let edge = sec.and_then(|sec| {
                let w = Vector2::new(w1, c.c2.dot(y));
                (!sec.contains(&w)).then(|| sec.nearer_edge(&w))
            });
            if let Some((e, t)) = edge {
                let k = c.c1 * e.x + c.c2 * e.y;
                let q = (t * t + e2).sqrt_fast();
                s += c.f_max * (t + q) * half;
                g += k * (c.f_max * (one + t / q) * half);
                let d2 = c.f_max * half * e2 / (q * q * q);
                add_sym(&mut h, &k, &k, |ai, aj, _, _| ai * aj * d2);
            } else if c.azimuth {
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
    fn support_exact(
        &self,
        y: &Vector3<T>,
        available: &[bool; MAX_THRUSTERS],
        sectors: &Sectors<T>,
    ) -> T {
        let z = T::c(0.0);
        let mut s = z;
        for (c, sec) in self.active(available, sectors) {
            let w1 = c.c1.dot(y);
            s += if c.azimuth {
                let w = Vector2::new(w1, c.c2.dot(y));
                match sec.filter(|sec| !sec.contains(&w)) {
                    Some(sec) => c.f_max * RealField::max(sec.nearer_edge(&w).1, z),
                    None => c.f_max * (w.x * w.x + w.y * w.y).sqrt_fast(),
                }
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
        sectors: &Sectors<T>,
    ) -> (u32, T) {
        let mut used = 0;
        let (mut s, mut g3, mut h3) = self.support(&plane.point(z), eps, available, sectors);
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
                let (sn, gn, hn) = self.support(&plane.point(&zn), eps, available, sectors);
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
    ///
    /// With azimuths whose arc is wider than π, the best over the combinations of their arcs'
    /// halves (2ᵏ solves for k such thrusters).
    pub fn utilisation(&self, tau: &Vector3<T>, available: &[bool; MAX_THRUSTERS]) -> Balance<T> {
        let mut best: Option<Balance<T>> = None;
        // The optimum over the union of the combinations is the lowest of theirs, so its lower
        // bound is the lowest of their lower bounds (not only the best one's).
        let mut lower = T::c(f64::INFINITY);
        let mut count = 0;
        for combo in Self::combos(self.split_arcs(available)) {
            let mut warm = Warm::default();
            let b = self.solve(tau, available, &mut warm, None, &self.sectors(combo));
            lower = RealField::min(lower, b.lower_bound);
            count += 1;
            if best.is_none_or(|o| b.utilisation < o.utilisation) {
                best = Some(b);
            }
        }
        // `combos` yields at least the empty combination.
        let mut b = best.unwrap_or_else(|| {
            self.solve(tau, available, &mut Warm::default(), None, &[None; MAX_THRUSTERS])
        });
        if count > 1 {
            b.lower_bound = RealField::min(lower, b.lower_bound);
            b.converged = within_gap(b.utilisation, b.lower_bound);
        }
        b
    }

    /// u(τ) from where `warm` left off, at the last smoothing stage only, at most `max_iter`
    /// Newton iterations: the on-board check's bounded-cost form. Returns the dual's estimate
    /// |τ|/σ(y) at the point reached, with the exact σ (a lower bound on u, tight once
    /// converged); `warm` is updated. With azimuths whose arc is wider than π, the lowest over
    /// the combinations of their arcs' halves, each from the same warm start (up to
    /// 2ᵏ·`max_iter` iterations), `warm` left at the best.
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
        let start = self.start(&plane, warm);
        let eps = eps_final::<T>();
        let mut best = (T::c(f64::INFINITY), None);
        for combo in Self::combos(self.split_arcs(available)) {
            let sectors = self.sectors(combo);
            let mut z = start;
            let (_, s) = self.newton(&plane, &mut z, eps, max_iter, available, &sectors);
            let y = plane.point(&z);
            let u = self.gauge(r, s, eps, available);
            // Weak duality makes |τ|/σ(y) with the exact σ a lower bound at any y, and a
            // tighter one than the smoothed σ gives.
            let s_exact = self.support_exact(&y, available, &sectors);
            let u =
                if ComplexField::is_finite(&u) && s_exact > T::c(0.0) { r / s_exact } else { u };
            if best.1.is_none() || u < best.0 {
                best = (u, Some(y));
            }
        }
        if let Some(y) = best.1 {
            *warm = Warm { y, valid: true };
        }
        best.0
    }

    /// The gauge |τ|/σ, or `INFINITY` when σ is no more than the smoothing itself (τ outside
    /// the span) or the ratio is beyond any margin.
    fn gauge(&self, r: T, s: T, eps: T, available: &[bool; MAX_THRUSTERS]) -> T {
        let mut floor = T::c(0.0);
        for (c, _) in self.active(available, &[None; MAX_THRUSTERS]) {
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
        sectors: &Sectors<T>,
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
                self.newton(&plane, &mut z, eps, ITER_PER_STAGE.min(left), available, sectors).0;
            if eps <= last || out.iterations >= budget {
                break;
            }
            eps = RealField::max(eps * T::c(0.1), last);
        }
        let y = plane.point(&z);
        *warm = Warm { y, valid: true };
        out.limiting = y / norm3(&y);
        let (s, _, _) = self.support(&y, eps, available, sectors);
        let u = self.gauge(r, s, eps, available);
        if !ComplexField::is_finite(&u) {
            out.utilisation = u;
            out.lower_bound = u;
            out.converged = true;
            return out;
        }
        // Weak duality: any y gives |τ|·(d·y)/σ(y) ≤ u(τ); d·y = 1 on the plane.
        let s_exact = self.support_exact(&y, available, sectors);
        out.lower_bound = if s_exact > zero { r / s_exact } else { T::c(f64::INFINITY) };
        self.recover(&t, &y, out.lower_bound, available, sectors, &mut out);
        let sectored = sectors.iter().any(Option::is_some);
        let finite = ComplexField::is_finite(&out.utilisation);
        if sectored && finite && !within_gap(out.utilisation, out.lower_bound) {
            // A degenerate optimum recover could not read: search for the allocation directly
            // a little above the lower bound.
            let lb = out.lower_bound;
            let (aim, accept) = (lb * T::c(1.0 + 0.25 * GAP_TOL), lb * T::c(1.0 + 0.5 * GAP_TOL));
            if let Some((f, worst)) = self.polish(&t, aim, accept, available, sectors)
                && worst < out.utilisation
            {
                out.utilisation = worst;
                for (o, fi) in out.forces.iter_mut().zip(f.iter()) {
                    *o = *fi * self.force_scale_n;
                }
            }
        }
        out.converged = within_gap(out.utilisation, out.lower_bound);
        out
    }

    /// The primal allocation from the dual point y*. A thruster whose share w = Bᵢᵀy* is not
    /// zero is at the optimum at full utilisation along w (fᵢ = u F_max,i w/‖w‖, the gradient of
    /// its support function); a thruster with w = 0 is free, and takes whatever of τ the others
    /// leave, by a least-norm solve over the free thrusters (the busy ones enter that solve with a
    /// weight 10⁻⁶ of theirs, which keeps it defined when the free ones do not span three degrees
    /// of freedom and corrects the rounding of the busy ones). The allocation then meets τ to
    /// rounding, and its largest utilisation is the upper bound.
    ///
    /// An azimuth confined to a sector with w outside it is the fixed thruster along the nearer
    /// edge that σ made of it: at full utilisation along the edge when w has a share along it,
    /// at zero when w points away from the whole sector, free along the edge's ray when w is
    /// square to it. The least-norm solve does not know the sectors, so a free one it leaves
    /// outside its sector is confined and the solve repeated (an active set: a free azimuth
    /// goes to its nearer edge, a free edge past the apex to zero), at most once per thruster.
    fn recover(
        &self,
        t: &Vector3<T>,
        y: &Vector3<T>,
        u: T,
        available: &[bool; MAX_THRUSTERS],
        sectors: &Sectors<T>,
        out: &mut Balance<T>,
    ) {
        let zero = T::c(0.0);
        let mut share = [zero; MAX_THRUSTERS];
        let mut mode = [Mode::Disc; MAX_THRUSTERS];
        let mut along_w = [zero; MAX_THRUSTERS];
        let mut biggest = zero;
        let each = self.cols.iter().zip(available.iter()).zip(share.iter_mut()).take(self.n);
        let each = each.zip(sectors.iter().zip(mode.iter_mut().zip(along_w.iter_mut())));
        for (((c, _), sh), (sec, (md, aw))) in each.filter(|(((_, a), _), _)| **a) {
            let w = Vector2::new(c.c1.dot(y), if c.azimuth { c.c2.dot(y) } else { zero });
            *sh = match sec.as_ref().filter(|sec| c.azimuth && !sec.contains(&w)) {
                Some(sec) => {
                    let (e, along) = sec.nearer_edge(&w);
                    *md = Mode::Edge(e);
                    *aw = along;
                    RealField::max(along, zero)
                }
                None => norm2(&w),
            };
            biggest = RealField::max(biggest, *sh);
        }
        let free_below = biggest * T::c(1e-6);
        // The forces before the correction and each thruster's weight in it.
        let mut base = [Vector2::<T>::zeros(); MAX_THRUSTERS];
        let mut weight = [zero; MAX_THRUSTERS];
        let each = self.cols.iter().zip(available.iter()).zip(base.iter_mut());
        let each = each.zip(share.iter().zip(weight.iter_mut())).zip(mode.iter_mut().zip(along_w));
        for ((((c, _), fi), (&sh, wt)), (md, aw)) in
            each.take(self.n).filter(|((((_, a), _), _), _)| **a)
        {
            let w1 = c.c1.dot(y);
            if let Mode::Edge(e) = *md {
                if sh > free_below {
                    *fi = e * (u * c.f_max);
                    *wt = c.f_max * T::c(1e-6);
                } else if aw >= -free_below {
                    *wt = c.f_max;
                } else {
                    *md = Mode::Zero;
                }
                continue;
            }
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
        }
        let tol = RealField::max(T::c(1e-7), T::default_epsilon() * T::c(64.0));
        let mut f = base;
        let mut worst = T::c(f64::INFINITY);
        for _ in 0..=self.n {
            let Some((trial, confined)) =
                self.correct(t, &base, &weight, &mode, available, sectors, tol)
            else {
                break;
            };
            f = trial;
            match confined {
                Some(i) => {
                    // Confine it and solve again: at its nearer edge from where the
                    // correction put it, or at zero when that is already an edge.
                    if let (Some(md), Some(sec), Some(fi)) =
                        (mode.get_mut(i), sectors.get(i), f.get(i))
                    {
                        *md = match (*md, sec) {
                            (Mode::Disc, Some(sec)) => Mode::Edge(sec.nearer_edge(fi).0),
                            _ => Mode::Zero,
                        };
                    }
                    if let (Some(Mode::Zero), Some(b), Some(wt)) =
                        (mode.get(i), base.get_mut(i), weight.get_mut(i))
                    {
                        *b = Vector2::zeros();
                        *wt = zero;
                    }
                }
                None => {
                    worst = self.worst_use(&f, &mode, available);
                    break;
                }
            }
        }
        out.utilisation = worst;
        for (o, fi) in out.forces.iter_mut().zip(f.iter()) {
            *o = *fi * self.force_scale_n;
        }
    }

    /// The least-norm correction of `base` to meet `t` (each thruster weighted by `weight`,
    /// moving along its edge when confined to one). Returns the corrected forces and the first
    /// free thruster it leaves outside its sector by more than `tol` of its rating (forces
    /// within `tol` are put back on it). `None` without a full-rank solve: the residual then
    /// stays, so no allocation proves anything.
    #[allow(clippy::too_many_arguments)]
    fn correct(
        &self,
        t: &Vector3<T>,
        base: &[Vector2<T>; MAX_THRUSTERS],
        weight: &[T; MAX_THRUSTERS],
        mode: &[Mode<T>; MAX_THRUSTERS],
        available: &[bool; MAX_THRUSTERS],
        sectors: &Sectors<T>,
        tol: T,
    ) -> Option<([Vector2<T>; MAX_THRUSTERS], Option<usize>)> {
        let zero = T::c(0.0);
        let mut made = Vector3::zeros();
        let mut gram = Matrix3::zeros();
        let each = self.cols.iter().zip(available.iter()).zip(base.iter());
        let each = each.zip(weight.iter().zip(mode.iter())).take(self.n);
        for (((c, _), fi), (&wt, md)) in each.filter(|(((_, a), _), _)| **a) {
            made += c.c1 * fi.x + c.c2 * fi.y;
            gram += match md {
                Mode::Edge(e) => {
                    let k = c.c1 * e.x + c.c2 * e.y;
                    k * k.transpose() * wt
                }
                Mode::Zero => Matrix3::zeros(),
                Mode::Disc => (c.c1 * c.c1.transpose() + c.c2 * c.c2.transpose()) * wt,
            };
        }
        // A relative ridge keeps the solve defined when the thrusters left span fewer than three
        // degrees of freedom (a τ inside their span is then still met to rounding).
        let ridge = (gram.m11 + gram.m22 + gram.m33)
            * RealField::max(T::c(1e-13), T::default_epsilon() * T::c(16.0));
        let mut f = *base;
        let l = (gram + Matrix3::identity() * ridge).cholesky().map(|ch| ch.solve(&(t - made)))?;
        let mut confined = None;
        let each = self.cols.iter().zip(available.iter()).zip(f.iter_mut()).zip(weight.iter());
        let each = each.zip(sectors.iter().zip(mode.iter())).take(self.n).enumerate();
        for (i, ((((c, _), fi), &wt), (sec, md))) in each.filter(|(_, ((((_, a), _), _), _))| **a) {
            match md {
                Mode::Zero => {}
                Mode::Edge(e) => {
                    *fi += *e * ((c.c1 * e.x + c.c2 * e.y).dot(&l) * wt);
                    let along = fi.dot(e);
                    if along < zero {
                        if -along <= c.f_max * tol {
                            // Rounding: at the apex.
                            *fi = Vector2::zeros();
                        } else if wt >= c.f_max && confined.is_none() {
                            // A free one behind its apex.
                            confined = Some(i);
                        }
                    }
                }
                Mode::Disc => {
                    fi.x += c.c1.dot(&l) * wt;
                    if c.azimuth {
                        fi.y += c.c2.dot(&l) * wt;
                    } else if fi.x < zero && c.f_rev <= zero && -fi.x <= c.f_max * T::c(1e-9) {
                        // Rounding of a free, non-reversible thruster's correction below zero.
                        fi.x = zero;
                    }
                    if let Some(sec) = sec.as_ref().filter(|sec| !sec.contains(fi)) {
                        let back = sec.project(fi, T::c(f64::INFINITY));
                        if norm2(&(*fi - back)) <= c.f_max * tol {
                            *fi = back;
                        } else if confined.is_none() {
                            confined = Some(i);
                        }
                    }
                }
            }
        }
        Some((f, confined))
    }

    /// An allocation at utilisation `u` found directly, for when [`Capability::recover`] cannot
    /// read one off y*: at a degenerate optimum (an azimuth free along its sector's edge while
    /// the rounding of y* moves the busy ones' directions) its least-norm step may need more
    /// than rounding. Accelerated projected gradient (FISTA) on ½‖Σ Bᵢ fᵢ − τ‖² over each
    /// thruster's region scaled by `u`, and every [`POLISH_CHECK_EVERY`] iterations the
    /// least-norm correction of the residual with every thruster free: the first corrected
    /// allocation within `u_accept` is returned with its largest utilisation. `None` when none
    /// is within [`POLISH_ITERATIONS`] (u below the optimum, or too close to it).
    #[allow(clippy::too_many_arguments)]
    fn polish(
        &self,
        t: &Vector3<T>,
        u: T,
        u_accept: T,
        available: &[bool; MAX_THRUSTERS],
        sectors: &Sectors<T>,
    ) -> Option<([Vector2<T>; MAX_THRUSTERS], T)> {
        let zero = T::c(0.0);
        let mut gram = Matrix3::zeros();
        for (c, _) in self.active(available, sectors) {
            gram += c.c1 * c.c1.transpose() + c.c2 * c.c2.transpose();
        }
        // The gradient's Lipschitz constant is the largest eigenvalue of the Gram matrix, at
        // most its trace.
        let lip = gram.m11 + gram.m22 + gram.m33;
        let ridge = lip * RealField::max(T::c(1e-13), T::default_epsilon() * T::c(16.0));
        let chol = (gram + Matrix3::identity() * ridge).cholesky()?;
        if lip <= zero {
            return None;
        }
        let region = |c: &Col<T>, sec: Option<&Sector<T>>, p: Vector2<T>| -> Vector2<T> {
            if !c.azimuth {
                return Vector2::new(RealField::clamp(p.x, -u * c.f_rev, u * c.f_max), zero);
            }
            match sec {
                Some(sec) => sec.project(&p, u * c.f_max),
                None => {
                    let n = norm2(&p);
                    if n > u * c.f_max { p * (u * c.f_max / n) } else { p }
                }
            }
        };
        let residual = |f: &[Vector2<T>; MAX_THRUSTERS]| {
            let mut r = -*t;
            for ((c, _), fi) in
                self.active(available, sectors).zip(self.each_available(f, available))
            {
                r += c.c1 * fi.x + c.c2 * fi.y;
            }
            r
        };
        let mut f = [Vector2::<T>::zeros(); MAX_THRUSTERS];
        let mut z = f;
        let mut momentum = T::c(1.0);
        for k in 1..=POLISH_ITERATIONS {
            let r = residual(&z);
            let prev = f;
            let each = self.cols.iter().zip(available.iter()).zip(sectors.iter()).take(self.n);
            for ((((c, _), sec), fi), zi) in
                each.zip(f.iter_mut()).zip(z.iter()).filter(|((((_, a), _), _), _)| **a)
            {
                let g = Vector2::new(c.c1.dot(&r), if c.azimuth { c.c2.dot(&r) } else { zero });
                *fi = region(c, sec.as_ref(), *zi - g / lip);
            }
            let next =
                (T::c(1.0) + (T::c(1.0) + T::c(4.0) * momentum * momentum).sqrt_fast()) * T::c(0.5);
            let beta = (momentum - T::c(1.0)) / next;
            momentum = next;
            for ((zi, fi), pi) in z.iter_mut().zip(f.iter()).zip(prev.iter()) {
                *zi = *fi + (*fi - *pi) * beta;
            }
            if k % POLISH_CHECK_EVERY != 0 {
                continue;
            }
            // The least-norm correction of what is left, every thruster free.
            let l = chol.solve(&(-residual(&f)));
            let mut g = f;
            let mut worst = zero;
            let each = self.cols.iter().zip(available.iter()).zip(sectors.iter()).take(self.n);
            for (((c, _), sec), gi) in each.zip(g.iter_mut()).filter(|(((_, a), _), _)| **a) {
                gi.x += c.c1.dot(&l);
                if c.azimuth {
                    gi.y += c.c2.dot(&l);
                }
                let mut used = if c.azimuth {
                    norm2(gi) / c.f_max
                } else if gi.x >= zero {
                    gi.x / c.f_max
                } else if c.f_rev > zero {
                    -gi.x / c.f_rev
                } else {
                    T::c(f64::INFINITY)
                };
                if let Some(sec) = sec.as_ref().filter(|sec| c.azimuth && !sec.contains(gi)) {
                    let back = sec.project(gi, T::c(f64::INFINITY));
                    let tol = RealField::max(T::c(1e-9), T::default_epsilon() * T::c(64.0));
                    if norm2(&(*gi - back)) <= c.f_max * tol {
                        *gi = back;
                    } else {
                        used = T::c(f64::INFINITY);
                    }
                }
                worst = RealField::max(worst, used);
            }
            if worst <= u_accept {
                return Some((g, worst));
            }
        }
        None
    }

    /// The entries of `f` of the available thrusters, in layout order.
    fn each_available<'a>(
        &'a self,
        f: &'a [Vector2<T>; MAX_THRUSTERS],
        available: &'a [bool; MAX_THRUSTERS],
    ) -> impl Iterator<Item = &'a Vector2<T>> {
        f.iter().zip(available.iter()).take(self.n).filter(|(_, a)| **a).map(|(fi, _)| fi)
    }

    /// The largest utilisation of forces `f`; infinite when one is past a limit it cannot pass
    /// (a non-reversible thruster pulling, an edge force behind its apex, no solve).
    fn worst_use(
        &self,
        f: &[Vector2<T>; MAX_THRUSTERS],
        mode: &[Mode<T>; MAX_THRUSTERS],
        available: &[bool; MAX_THRUSTERS],
    ) -> T {
        let zero = T::c(0.0);
        let mut worst = zero;
        let each = self.cols.iter().zip(available.iter()).zip(f.iter().zip(mode.iter()));
        for ((c, _), (fi, md)) in each.take(self.n).filter(|((_, a), _)| **a) {
            let used = match md {
                Mode::Zero => zero,
                Mode::Edge(e) => {
                    let along = fi.dot(e);
                    if along >= zero { along / c.f_max } else { T::c(f64::INFINITY) }
                }
                Mode::Disc if c.azimuth => norm2(fi) / c.f_max,
                Mode::Disc if fi.x >= zero => fi.x / c.f_max,
                Mode::Disc if c.f_rev > zero => -fi.x / c.f_rev,
                Mode::Disc => T::c(f64::INFINITY),
            };
            if !ComplexField::is_finite(&fi.x) || !ComplexField::is_finite(&fi.y) {
                return T::c(f64::INFINITY);
            }
            if c.f_max > zero || c.f_rev > zero {
                worst = RealField::max(worst, used);
            }
        }
        worst
    }
}
