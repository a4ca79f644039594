//! Thrust allocation: τ (3-DOF) to N thrusters, azimuthing and fixed-direction.
//!
//! Each azimuth thruster contributes two decision variables (its force components fx, fy in the
//! body frame, the extended-thrust formulation), a fixed thruster one (its thrust along its
//! axis).
//!
//! **Fast path: weighted pseudo-inverse with iterative redistribution.** The minimum-weighted-norm
//! solution of B f = τ, f = W⁻¹Bᵀ(BW⁻¹Bᵀ)⁻¹τ, needs one 3×3 Cholesky solve. If a thruster exceeds
//! its limit (the thrust circle of an azimuth, the [min, max] range of a fixed one) the worst one
//! is clipped, frozen, its force taken off the demand, and the rest re-solved; at most N rounds.
//! When that meets τ its result is the allocation.
//!
//! **Otherwise: the constrained allocation, a convex QP with priorities.** When the fast path
//! cannot meet τ (the demand is outside the attainable set, or near its edge where the
//! redistribution misses), the allocation solves
//!
//! ```text
//! min  ½ Σᵢ wᵢ ‖fᵢ/F‖² + ½ Σₖ qₖ (sₖ/Sₖ)²    s.t.  B f + s = τ,   fᵢ ∈ Cᵢ
//! ```
//!
//! with Cᵢ the thrust disc of an azimuth (exactly, not a polygon) or the [min, max] range of a
//! fixed thruster, s the shortfall per axis, F the largest rating, S the layout's force and
//! moment scales, and slack weights q (surge, sway, yaw; [`DEFAULT_SLACK_WEIGHTS`], configured in
//! `AllocationConfig::slack_weights`) whose ratios set the priority: by default yaw ≫ sway =
//! surge, so the yaw moment is met first and the horizontal force gets what is left; a
//! configured order yaw ≫ sway ≫ surge makes surge give way to sway. The problem is strictly convex and
//! separable per thruster once the multiplier λ of the equality is fixed: fᵢ(λ) is the
//! projection of W⁻¹Bᵢᵀλ on Cᵢ and s(λ) = Q⁻¹λ. So it is solved in its **dual**, a smooth
//! concave function of λ ∈ R³ whose gradient is the residual τ − B f(λ) − s(λ): a (semismooth)
//! Newton method, each iteration one pass over the thrusters and one 3×3 Cholesky solve, with a
//! line search on the dual's slope along the step (robust in f32, where the dual value's changes
//! near the optimum are below its rounding), at most [`QP_PASSES_PER_PERIOD`] passes in a period
//! warm-started from the previous period's λ ([`QP_PASSES_COLD`] from a cold start). At its fixed point f(λ), s(λ) satisfy every KKT condition (the
//! crate's tests check the optimum with an independent certificate: the duality gap of the
//! primal result, evaluated by separate code). The shortfall is then B f − τ; `SATURATED` and
//! the `CAPACITY` alarm are raised; every limit stays respected.
//!
//! After the force split, azimuths are rate limited (the rate limits are not constraints of the
//! QP): each turns at most `max_rate_radps · h` towards its target and delivers the projection
//! of its desired force on the direction it actually points (never thrust the wrong way). While
//! an azimuth slews the delivered τ is therefore less than allocated; that transient is reported
//! through the achieved τ (which the laws and observers use), not as saturation. Below
//! `hold_thrust_frac` of its rating an azimuth keeps its angle, so that near-zero demands do not
//! spin it around.

use nalgebra::{ComplexField, Matrix3, RealField, Vector2, Vector3};
use protocol::MAX_THRUSTERS;

use crate::azimuth_arc::{AzimuthArc, Sector, Sectors, cross, unit};
use crate::math::{Real, clamp, norm2, wrap_pi};

/// Default slack weights q (surge, sway, yaw) of the constrained allocation, in the normalised
/// units of the module docs (thrust weight 1 per thruster): yaw 10⁴ times surge and sway, so that
/// heading authority is kept first; surge and sway share what is left. A strict order yaw, sway,
/// surge (e.g. [10, 10³, 10⁷]) starved surge in the beam-sea stern-pair loss of the tuned OBRC
/// and let it oscillate in surge (docs/MODEL.md §5.3).
pub const DEFAULT_SLACK_WEIGHTS: [f64; 3] = [1e3, 1e3, 1e7];

/// Most passes over the thrusters (evaluations of the dual: the Newton iterations and their
/// line-search trials together) of the constrained allocation in one period
/// ([`Allocator::allocate`], warm-started from the previous period's multiplier).
pub const QP_PASSES_PER_PERIOD: usize = 6;

/// Most passes of a cold solve ([`Allocator::split`], from λ = 0).
pub const QP_PASSES_COLD: usize = 60;

/// The second pass of a split with restricted arcs (`Allocator::split_confined`) gets this
/// many times the first's passes: the cold solve needed up to 109 passes on the saturated cases
/// of the tests (every pair lost, arcs on four of the six), against the 60 it has without arcs.
pub const QP_PASSES_SECTORS: usize = 2;

/// The kind of a thruster, with its kind-specific limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Kind<T: Real> {
    /// An azimuth thruster: thrust 0..=max in any direction of its arc.
    Azimuth {
        /// Azimuth slew rate limit (rad/s).
        max_rate_radps: T,
        /// The arc it may point in; `None`: any direction.
        arc: Option<AzimuthArc<T>>,
    },
    /// A fixed-direction thruster (tunnel, fixed propeller).
    Fixed {
        /// Direction of positive thrust in the body frame (rad, 0 = forward, + to starboard).
        angle_rad: T,
        /// Lowest thrust (N; negative for a reversible tunnel thruster).
        min_thrust_n: T,
    },
}

/// One thruster of the runtime layout.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Thruster<T: Real> {
    /// Longitudinal position relative to the CoG (m, + forward).
    pub x_m: T,
    /// Transverse position relative to the CoG (m, + starboard).
    pub y_m: T,
    /// Largest thrust (N).
    pub max_thrust_n: T,
    /// Allocation weight (–): a larger weight makes the thruster take less of the load.
    pub weight: T,
    /// The kind.
    pub kind: Kind<T>,
}

impl<T: Real> Thruster<T> {
    /// The runtime thruster of a configured one.
    pub fn from_config(t: &crate::config::ThrusterConfig) -> Self {
        let kind = match t.kind {
            crate::config::ThrusterKind::Azimuth { max_rate_radps, arc_rad } => Kind::Azimuth {
                max_rate_radps: T::c(max_rate_radps),
                arc: arc_rad.map(|[from, to]| AzimuthArc {
                    from_rad: T::c(from),
                    span_rad: T::c(to - from),
                }),
            },
            crate::config::ThrusterKind::Fixed { angle_rad, min_thrust_n } => {
                Kind::Fixed { angle_rad: T::c(angle_rad), min_thrust_n: T::c(min_thrust_n) }
            }
        };
        Thruster {
            x_m: T::c(t.x_m),
            y_m: T::c(t.y_m),
            max_thrust_n: T::c(t.max_thrust_n),
            weight: T::c(t.weight),
            kind,
        }
    }
}

/// The allocation's output for one period.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Allocation<T: Real> {
    /// Commanded thrust per thruster (N), layout order.
    pub thrust_n: [T; MAX_THRUSTERS],
    /// Commanded azimuth per thruster (rad, body frame).
    pub azimuth_rad: [T; MAX_THRUSTERS],
    /// τ that the allocated forces produce before the azimuth rate limits (N, N, N·m).
    pub tau_allocated: Vector3<T>,
    /// τ that the commands produce as pointed (after the rate limits) (N, N, N·m).
    pub tau_delivered: Vector3<T>,
    /// The demand could not be met within the thruster limits.
    pub saturated: bool,
}

/// Thrust allocator: the layout and what is derived from it for the period. The azimuths it
/// last commanded are its state ([`AllocatorState`]), passed to [`Allocator::allocate`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Allocator<T: Real> {
    n: usize,
    thrusters: [Thruster<T>; MAX_THRUSTERS],
    cols: [Cols<T>; MAX_THRUSTERS],
    /// Per thruster (rate·h, cos, sin, tan of it) for the period h.
    slew: [[T; 4]; MAX_THRUSTERS],
    hold_thrust_frac: T,
    force_scale_n: T,
    moment_scale_nm: T,
    /// Per thruster, its data in the constrained allocation's normalised units.
    qp: [QpThruster<T>; MAX_THRUSTERS],
    /// 1/q per axis (surge, sway, yaw), the slack weights' inverses.
    inv_q: Vector3<T>,
    /// F, the largest rating (N): the unit of the normalised forces.
    f_ref_n: T,
}

/// One thruster in the constrained allocation's normalised units (forces in F, τ in S): its
/// columns S⁻¹cF of B, its weight, and its limits.
#[derive(Debug, Clone, Copy, PartialEq)]
struct QpThruster<T: Real> {
    b1: Vector3<T>,
    b2: Vector3<T>,
    azimuth: bool,
    /// 1 / the thruster's weight.
    inv_w: T,
    /// Largest thrust / F.
    hi: T,
    /// Lowest thrust / F (fixed thrusters; 0 for an azimuth).
    lo: T,
}

/// The allocator's state: the azimuths it last commanded.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AllocatorState<T: Real> {
    n: usize,
    azimuth_rad: [T; MAX_THRUSTERS],
    /// cos and sin of `azimuth_rad`, kept with it so that the step needs no trigonometry.
    dir: [Vector2<T>; MAX_THRUSTERS],
    /// The constrained allocation's last multiplier λ (its warm start).
    lambda: Vector3<T>,
    /// The same for the second pass with azimuths confined to their arcs, and whether the
    /// last period used it (else it starts from the first pass's).
    confined: (Vector3<T>, bool),
}

impl<T: Real> AllocatorState<T> {
    /// The azimuths last commanded (rad), layout order.
    pub fn azimuths(&self) -> &[T] {
        self.azimuth_rad.get(..self.n).unwrap_or(&[])
    }
}

/// The columns of B for one thruster, precomputed: c1 (and c2 for an azimuth), the weight's
/// inverse, and the thruster's contribution w⁻¹(c1c1ᵀ + c2c2ᵀ) to BW⁻¹Bᵀ.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Cols<T: Real> {
    c1: Vector3<T>,
    c2: Vector3<T>,
    two: bool,
    w_inv: T,
    g: Matrix3<T>,
}

fn columns<T: Real>(t: &Thruster<T>) -> Cols<T> {
    let z = T::c(0.0);
    let o = T::c(1.0);
    let (c1, c2, two) = match t.kind {
        Kind::Azimuth { .. } => (Vector3::new(o, z, -t.y_m), Vector3::new(z, o, t.x_m), true),
        Kind::Fixed { angle_rad, .. } => {
            let (s, c) = angle_rad.sin_cos_fast();
            (Vector3::new(c, s, t.x_m * s - t.y_m * c), Vector3::zeros(), false)
        }
    };
    let w_inv = o / t.weight;
    let g = (c1 * c1.transpose() + c2 * c2.transpose()) * w_inv;
    Cols { c1, c2, two, w_inv, g }
}

/// Solves G x = b for symmetric positive-definite 3×3 G; `None` when G is (near) singular.
fn chol_solve<T: Real>(g: &Matrix3<T>, b: &Vector3<T>) -> Option<Vector3<T>> {
    let tiny = T::default_epsilon() * T::c(1e3);
    let scale = RealField::max(RealField::max(g.m11, g.m22), g.m33);
    if scale <= T::c(0.0) || !ComplexField::is_finite(&scale) {
        return None;
    }
    let piv = |x: T, d: T| -> Option<T> { if x > tiny * d { Some(x.sqrt_fast()) } else { None } };
    let l11 = piv(g.m11, scale)?;
    let l21 = g.m21 / l11;
    let l31 = g.m31 / l11;
    let l22 = piv(g.m22 - l21 * l21, scale)?;
    let l32 = (g.m32 - l31 * l21) / l22;
    let l33 = piv(g.m33 - l31 * l31 - l32 * l32, scale)?;
    let y1 = b.x / l11;
    let y2 = (b.y - l21 * y1) / l22;
    let y3 = (b.z - l31 * y1 - l32 * y2) / l33;
    let x3 = y3 / l33;
    let x2 = (y2 - l32 * x3) / l22;
    let x1 = (y1 - l21 * x2 - l31 * x3) / l11;
    Some(Vector3::new(x1, x2, x3))
}

impl<T: Real> Allocator<T> {
    /// An allocator for `thrusters` (at most [`MAX_THRUSTERS`], checked by the caller) that
    /// allocates for periods of `h_s` (s). `hold_thrust_frac` (–) is the fraction of a
    /// thruster's rating below which its azimuth is held.
    pub fn new(thrusters: &[Thruster<T>], hold_thrust_frac: T, h_s: T) -> Self {
        let z = T::c(0.0);
        let blank = Thruster {
            x_m: z,
            y_m: z,
            max_thrust_n: z,
            weight: T::c(1.0),
            kind: Kind::Azimuth { max_rate_radps: z, arc: None },
        };
        let mut arr = [blank; MAX_THRUSTERS];
        let mut n = 0;
        let mut force_scale = z;
        let mut moment_scale = z;
        for (slot, t) in arr.iter_mut().zip(thrusters.iter()) {
            *slot = *t;
            force_scale += t.max_thrust_n;
            moment_scale += t.max_thrust_n * ComplexField::sqrt(t.x_m * t.x_m + t.y_m * t.y_m);
            n += 1;
        }
        let cols = arr.map(|t| columns(&t));
        let slew = arr.map(|t| {
            let step = match t.kind {
                Kind::Azimuth { max_rate_radps, .. } => max_rate_radps * h_s,
                Kind::Fixed { .. } => z,
            };
            let (s, c) = step.sin_cos_fast();
            [step, c, s, ComplexField::tan(RealField::min(step, T::c(1.5)))]
        });
        let f_ref = arr.iter().take(n).fold(z, |m, t| RealField::max(m, t.max_thrust_n));
        let (fs, ms) =
            (RealField::max(force_scale, T::c(1.0)), RealField::max(moment_scale, T::c(1.0)));
        let qp = arr.map(|t| {
            let c = columns(&t);
            let sc =
                |v: Vector3<T>| Vector3::new(v.x * f_ref / fs, v.y * f_ref / fs, v.z * f_ref / ms);
            let f_unit = RealField::max(f_ref, T::c(1.0));
            let (azimuth, lo) = match t.kind {
                Kind::Azimuth { .. } => (true, z),
                Kind::Fixed { min_thrust_n, .. } => {
                    (false, RealField::min(min_thrust_n, z) / f_unit)
                }
            };
            QpThruster {
                b1: sc(c.c1),
                b2: sc(c.c2),
                azimuth,
                inv_w: T::c(1.0) / t.weight,
                hi: t.max_thrust_n / f_unit,
                lo,
            }
        });
        let q = DEFAULT_SLACK_WEIGHTS;
        Allocator {
            n,
            thrusters: arr,
            cols,
            slew,
            hold_thrust_frac,
            force_scale_n: force_scale,
            moment_scale_nm: moment_scale,
            qp,
            inv_q: Vector3::new(T::c(1.0 / q[0]), T::c(1.0 / q[1]), T::c(1.0 / q[2])),
            f_ref_n: RealField::max(f_ref, T::c(1.0)),
        }
    }

    /// The same allocator with slack weights `q` (surge, sway, yaw; each > 0, checked by the
    /// caller) for the constrained allocation, instead of [`DEFAULT_SLACK_WEIGHTS`].
    pub fn with_slack_weights(mut self, q: &Vector3<T>) -> Self {
        let o = T::c(1.0);
        self.inv_q = Vector3::new(o / q.x, o / q.y, o / q.z);
        self
    }

    /// The state at the start: the azimuth thrusters pointing forward (0 rad), the fixed ones
    /// along their axes.
    pub fn start(&self) -> AllocatorState<T> {
        let z = T::c(0.0);
        let mut az = [z; MAX_THRUSTERS];
        for (a, t) in az.iter_mut().zip(self.thrusters.iter()).take(self.n) {
            if let Kind::Fixed { angle_rad, .. } = t.kind {
                *a = angle_rad;
            }
        }
        let dir = az.map(|a| {
            let (s, c) = a.sin_cos_fast();
            Vector2::new(c, s)
        });
        let lambda = Vector3::zeros();
        AllocatorState { n: self.n, azimuth_rad: az, dir, lambda, confined: (lambda, false) }
    }

    /// Number of thrusters.
    pub fn len(&self) -> usize {
        self.n
    }

    /// `true` when the layout has no thrusters.
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// The layout.
    pub fn thrusters(&self) -> &[Thruster<T>] {
        self.thrusters.get(..self.n).unwrap_or(&[])
    }

    /// Splits τ (N, N, N·m) over the thrusters with `available[i]`, without rate limits:
    /// returns the per-thruster force (fx, fy for azimuths, (f, 0) for fixed ones, N), the τ
    /// they produce, and whether τ was met.
    ///
    /// The fast path (the redistributed pseudo-inverse) when it meets τ, else the constrained
    /// allocation from a cold start (see the module docs): the yaw moment is met first, then
    /// sway, then surge, and the result is flagged as not met unless the QP meets τ.
    pub fn split(
        &self,
        tau: &Vector3<T>,
        available: &[bool; MAX_THRUSTERS],
    ) -> ([Vector2<T>; MAX_THRUSTERS], Vector3<T>, bool) {
        let mut lambda = Vector3::zeros();
        self.split_from(tau, available, &mut lambda, QP_PASSES_COLD)
    }

    /// [`Allocator::split`] with the constrained allocation started from (and leaving) the
    /// multiplier `lambda` (normalised units), in at most `max_passes` passes over the
    /// thrusters: what [`Allocator::allocate`] does each period with [`QP_PASSES_PER_PERIOD`].
    /// With azimuths of restricted range, the two passes of `Allocator::split_confined`: the
    /// first as if every azimuth could point anywhere, the second, when that puts a force in a
    /// barred zone, with each confined to a convex sector of its arc.
    pub fn split_from(
        &self,
        tau: &Vector3<T>,
        available: &[bool; MAX_THRUSTERS],
        lambda: &mut Vector3<T>,
        max_passes: usize,
    ) -> ([Vector2<T>; MAX_THRUSTERS], Vector3<T>, bool) {
        let mut confined = (Vector3::zeros(), false);
        self.split_confined(tau, available, lambda, &mut confined, max_passes)
    }

    /// The split for azimuths of restricted range. The first pass allocates as if every
    /// azimuth could point anywhere, as the allocation treats every azimuth: it turns to the
    /// force it is given, the rate limit applied after, along its arc, the long way round when
    /// the short way crosses its barred zone. When that leaves the force of one in its zone,
    /// the second pass confines every ranged azimuth to a convex sector of its arc and
    /// allocates again: its whole arc when that is at most π wide, else the half of it that
    /// holds its first-pass force (the zone's nearer end, for the one in the zone;
    /// [`AzimuthArc::window`]). The second pass starts from the first's multiplier when
    /// the last period did not use it, else from its own, and has [`QP_PASSES_SECTORS`] times
    /// the passes: a sector's edges add kinks that the Newton iteration crosses in more steps.
    fn split_confined(
        &self,
        tau: &Vector3<T>,
        available: &[bool; MAX_THRUSTERS],
        lambda: &mut Vector3<T>,
        confined: &mut (Vector3<T>, bool),
        max_passes: usize,
    ) -> ([Vector2<T>; MAX_THRUSTERS], Vector3<T>, bool) {
        let free = self.split_in(tau, available, lambda, max_passes, &[None; MAX_THRUSTERS]);
        let mut sectors: Sectors<T> = [None; MAX_THRUSTERS];
        let mut in_zone = false;
        let each = self.thrusters.iter().zip(free.0.iter()).zip(sectors.iter_mut());
        for ((t, fi), sec) in each.take(self.n) {
            if let Kind::Azimuth { arc: Some(arc), .. } = t.kind {
                let angle = RealField::atan2(fi.y, fi.x);
                in_zone |= norm2(fi) > T::c(0.0) && !arc.contains(angle);
                *sec = Some(arc.window(angle));
            }
        }
        let (lambda_confined, used_last) = confined;
        if !in_zone {
            *used_last = false;
            return free;
        }
        if !*used_last {
            // The first pass's multiplier is warmer than one left from periods ago.
            *lambda_confined = *lambda;
        }
        *used_last = true;
        let passes = max_passes * QP_PASSES_SECTORS;
        self.split_in(tau, available, lambda_confined, passes, &sectors)
    }

    /// [`Allocator::split_from`] with every thruster confined to its sector in `sectors`.
    fn split_in(
        &self,
        tau: &Vector3<T>,
        available: &[bool; MAX_THRUSTERS],
        lambda: &mut Vector3<T>,
        max_passes: usize,
        sectors: &Sectors<T>,
    ) -> ([Vector2<T>; MAX_THRUSTERS], Vector3<T>, bool) {
        let full = self.split_rpi(tau, available, sectors);
        if full.2 {
            return full;
        }
        let f = self.split_qp(tau, available, lambda, max_passes, sectors);
        let achieved = self.tau_of_forces(&f, available);
        let met = self.meets(tau, &achieved);
        if !met
            && sectors.iter().any(Option::is_some)
            && let Some(exact) = self.meet_exactly(tau, available, sectors, &f)
        {
            return (exact, self.tau_of_forces(&exact, available), true);
        }
        (f, achieved, met)
    }

    /// With thrusters confined to sectors the fast path fails on demands they can make (it
    /// holds a thruster it clips, where the optimum has it move along its sector's edge), and
    /// the QP's answer to those falls short of τ by its slack, 0.8–6.6 % in the tests (most
    /// 1–3 %). This closes
    /// that slack from the QP's forces `f`: the least-norm correction over the thrusters not at
    /// a limit (an azimuth inside its sector in the plane, one on an edge along the edge, a
    /// fixed one along its axis), a thruster the correction takes past a limit held there and
    /// the correction repeated (at most once per thruster). `None` when what is left cannot
    /// meet τ within the limits; every force returned is within them.
    fn meet_exactly(
        &self,
        tau: &Vector3<T>,
        available: &[bool; MAX_THRUSTERS],
        sectors: &Sectors<T>,
        f: &[Vector2<T>; MAX_THRUSTERS],
    ) -> Option<[Vector2<T>; MAX_THRUSTERS]> {
        #[derive(Clone, Copy, PartialEq)]
        enum Free<T: Real> {
            Plane,
            Along(Vector2<T>),
            Held,
        }
        let z = T::c(0.0);
        let near = T::c(1e-9);
        let tau_s = self.normalised(tau);
        let mut g = [Vector2::<T>::zeros(); MAX_THRUSTERS];
        let mut free = [Free::Held; MAX_THRUSTERS];
        let each = self.qp.iter().zip(available.iter()).zip(sectors.iter()).zip(f.iter());
        for ((((q, _), sec), fi), (gi, fr)) in each
            .zip(g.iter_mut().zip(free.iter_mut()))
            .take(self.n)
            .filter(|((((_, a), _), _), _)| **a)
        {
            *gi = *fi / self.f_ref_n;
            let slack = q.hi * near;
            *fr = if !q.azimuth {
                if gi.x > q.lo + slack && gi.x < q.hi - slack {
                    Free::Along(Vector2::new(T::c(1.0), z))
                } else {
                    Free::Held
                }
            } else if norm2(gi) >= q.hi - slack || norm2(gi) <= slack {
                Free::Held
            } else {
                match sec {
                    Some(sec) if cross(&sec.a, gi) <= slack => Free::Along(sec.a),
                    Some(sec) if cross(gi, &sec.b) <= slack => Free::Along(sec.b),
                    _ => Free::Plane,
                }
            };
        }
        for _ in 0..=self.n {
            let mut r = tau_s;
            let mut gram = Matrix3::zeros();
            for (((q, _), gi), fr) in self
                .qp
                .iter()
                .zip(available.iter())
                .zip(g.iter())
                .zip(free.iter())
                .take(self.n)
                .filter(|(((_, a), _), _)| **a)
            {
                let (k1, k2) = if q.azimuth { (q.b1, q.b2) } else { (q.b1, Vector3::zeros()) };
                r -= k1 * gi.x + k2 * gi.y;
                gram += match fr {
                    Free::Plane => (k1 * k1.transpose() + k2 * k2.transpose()) * q.inv_w,
                    Free::Along(e) => {
                        let k = k1 * e.x + k2 * e.y;
                        k * k.transpose() * q.inv_w
                    }
                    Free::Held => Matrix3::zeros(),
                };
            }
            let l = chol_solve(&gram, &r)?;
            let mut held_more = false;
            let each = self.qp.iter().zip(available.iter()).zip(sectors.iter());
            for (((q, _), sec), (gi, fr)) in each
                .zip(g.iter_mut().zip(free.iter_mut()))
                .take(self.n)
                .filter(|(((_, a), _), _)| **a)
            {
                let (k1, k2) = if q.azimuth { (q.b1, q.b2) } else { (q.b1, Vector3::zeros()) };
                match *fr {
                    Free::Held => continue,
                    Free::Plane => *gi += Vector2::new(k1.dot(&l), k2.dot(&l)) * q.inv_w,
                    Free::Along(e) => *gi += e * ((k1 * e.x + k2 * e.y).dot(&l) * q.inv_w),
                }
                let inside = if q.azimuth {
                    norm2(gi) <= q.hi && sec.as_ref().is_none_or(|s| s.contains(gi))
                } else {
                    gi.x >= q.lo && gi.x <= q.hi
                };
                if !inside {
                    *gi = if q.azimuth {
                        match sec {
                            Some(s) => s.project(gi, q.hi),
                            None => *gi * (q.hi / norm2(gi)),
                        }
                    } else {
                        Vector2::new(clamp(gi.x, q.lo, q.hi), z)
                    };
                    *fr = Free::Held;
                    held_more = true;
                }
            }
            if !held_more {
                // Rounding in the scaling must not leave a thruster a hair past its limit.
                let mut out = [Vector2::zeros(); MAX_THRUSTERS];
                let each =
                    out.iter_mut().zip(g.iter()).zip(self.thrusters.iter().zip(sectors.iter()));
                for ((o, gi), (t, sec)) in each.take(self.n) {
                    *o = limit_force(t, *gi * self.f_ref_n, sec.as_ref());
                }
                return self.meets(tau, &self.tau_of_forces(&out, available)).then_some(out);
            }
        }
        None
    }

    /// τ (N, N, N·m) in the QP's normalised units: forces per the layout's total thrust,
    /// moments per Σ Fᵢrᵢ.
    fn normalised(&self, tau: &Vector3<T>) -> Vector3<T> {
        let (fs, ms) = (self.force_scale_n, self.moment_scale_nm);
        Vector3::new(tau.x / fs, tau.y / fs, tau.z / ms)
    }

    /// τ of forces `f` (N, N, N·m) of the available thrusters.
    fn tau_of_forces(
        &self,
        f: &[Vector2<T>; MAX_THRUSTERS],
        available: &[bool; MAX_THRUSTERS],
    ) -> Vector3<T> {
        let mut achieved = Vector3::zeros();
        for ((c, fi), _) in
            self.cols.iter().zip(f.iter()).zip(available.iter()).take(self.n).filter(|(_, a)| **a)
        {
            achieved += c.c1 * fi.x + c.c2 * fi.y;
        }
        achieved
    }

    /// `true` when `achieved` equals `tau` to the allocation's tolerance (√ε of the force and
    /// moment scales).
    fn meets(&self, tau: &Vector3<T>, achieved: &Vector3<T>) -> bool {
        let tol = T::default_epsilon().sqrt_fast();
        let e = tau - achieved;
        ComplexField::abs(e.x) <= tol * self.force_scale_n
            && ComplexField::abs(e.y) <= tol * self.force_scale_n
            && ComplexField::abs(e.z) <= tol * self.moment_scale_nm
            && e.iter().all(|x| ComplexField::is_finite(x))
    }

    /// The constrained allocation (the module docs' QP) by Newton's method on its dual, from
    /// and back into `lambda`, with at most `max_passes` passes over the thrusters; returns the
    /// per-thruster forces (N). Every force is inside its thruster's limits whatever the
    /// iteration reached: it is a projection on them.
    ///
    /// The line search tests the slope φ'(t) = ∇g(λ + t d)·d of the dual along the Newton step
    /// d, not its value: the value is a sum of terms of the size of λᵀτ whose differences near
    /// the optimum are below f32's resolution (there the value test rejected good Newton steps
    /// and the search stalled), while the gradient, the residual τ − B f − s, is computed to the
    /// precision of the forces themselves. A step is taken when it does not overshoot the
    /// maximum along d by more than half the initial slope (φ'(t) ≥ −φ'(0)/2; for a dual linear
    /// in its slope along d, as it is between kinks, that is an increase of at least φ'(0)·t/4);
    /// otherwise t moves to the zero of the secant of φ' (at least a tenth of t).
    fn split_qp(
        &self,
        tau: &Vector3<T>,
        available: &[bool; MAX_THRUSTERS],
        lambda: &mut Vector3<T>,
        max_passes: usize,
        sectors: &Sectors<T>,
    ) -> [Vector2<T>; MAX_THRUSTERS] {
        let tau_s = self.normalised(tau);
        if !all_finite3(&tau_s) || !all_finite3(lambda) {
            *lambda = Vector3::zeros();
        }
        let z = T::c(0.0);
        let mut lam = *lambda;
        let mut f = [Vector2::zeros(); MAX_THRUSTERS];
        let mut trial_f = f;
        let mut cur = self.dual_pass(&lam, &tau_s, available, sectors, &mut f);
        let mut passes = 1;
        let eps = T::default_epsilon();
        let (tol, resolution) = (eps * T::c(64.0), eps * T::c(4.0));
        'newton: while passes < max_passes && cur.grad.amax() > tol {
            let Some(step) = newton_step(&cur.hess, &cur.grad) else { break };
            let slope = cur.grad.dot(&step);
            // No ascent left, or a step below what λ resolves: as far as the precision goes.
            if !matches!(slope.partial_cmp(&z), Some(core::cmp::Ordering::Greater))
                || step.amax() <= resolution * lam.amax()
            {
                break;
            }
            let mut t = T::c(1.0);
            loop {
                if passes >= max_passes {
                    break 'newton;
                }
                let trial = lam + step * t;
                let p = self.dual_pass(&trial, &tau_s, available, sectors, &mut trial_f);
                passes += 1;
                let end_slope = p.grad.dot(&step);
                if end_slope >= -slope * T::c(0.5) {
                    lam = trial;
                    cur = p;
                    f = trial_f;
                    break;
                }
                if !ComplexField::is_finite(&end_slope) {
                    break 'newton;
                }
                t *= RealField::max(slope / (slope - end_slope), T::c(0.1));
            }
        }
        *lambda = lam;
        // The forces of the final multiplier in N; rounding in the scaling must not leave a
        // thruster a hair beyond its rating.
        for ((fi, t), sec) in
            f.iter_mut().zip(self.thrusters.iter()).zip(sectors.iter()).take(self.n)
        {
            *fi = limit_force(t, *fi * self.f_ref_n, sec.as_ref());
        }
        f
    }

    /// The dual of the constrained allocation at multiplier `lam` (normalised units), g(λ) =
    /// λᵀτ − ½λᵀQ⁻¹λ − Σᵢ φᵢ*(Bᵢᵀλ): its gradient τ − B f(λ) − Q⁻¹λ and the lower triangle of
    /// its negated (generalised) Hessian Σᵢ Bᵢ Jᵢ Bᵢᵀ + Q⁻¹, Jᵢ the Jacobian of thruster i's
    /// response; the responses f(λ) of the available thrusters are written to `f`.
    fn dual_pass(
        &self,
        lam: &Vector3<T>,
        tau_s: &Vector3<T>,
        available: &[bool; MAX_THRUSTERS],
        sectors: &Sectors<T>,
        f: &mut [Vector2<T>; MAX_THRUSTERS],
    ) -> DualPoint<T> {
        let iq = &self.inv_q;
        let mut grad = tau_s - Vector3::new(lam.x * iq.x, lam.y * iq.y, lam.z * iq.z);
        let mut hess = Matrix3::from_diagonal(iq);
        let each = self.qp.iter().zip(f.iter_mut()).zip(available.iter().zip(sectors.iter()));
        for ((q, fi), (_, sec)) in each.take(self.n).filter(|(_, (a, _))| **a) {
            let (r, (j11, j12, j22)) = q.response(lam, sec.as_ref());
            *fi = r;
            grad -= q.b1 * r.x + q.b2 * r.y;
            // B J Bᵀ with B = [b1 b2] and J symmetric 2×2; the lower triangle only (all that
            // the Cholesky factorisation reads).
            let bj1 = q.b1 * j11 + q.b2 * j12;
            let bj2 = q.b1 * j12 + q.b2 * j22;
            let (b1, b2) = (&q.b1, &q.b2);
            hess.m11 += bj1.x * b1.x + bj2.x * b2.x;
            hess.m21 += bj1.y * b1.x + bj2.y * b2.x;
            hess.m31 += bj1.z * b1.x + bj2.z * b2.x;
            hess.m22 += bj1.y * b1.y + bj2.y * b2.y;
            hess.m32 += bj1.z * b1.y + bj2.z * b2.y;
            hess.m33 += bj1.z * b1.z + bj2.z * b2.z;
        }
        DualPoint { grad, hess }
    }
    /// The redistributed pseudo-inverse itself (see the module docs).
    fn split_rpi(
        &self,
        tau: &Vector3<T>,
        available: &[bool; MAX_THRUSTERS],
        sectors: &Sectors<T>,
    ) -> ([Vector2<T>; MAX_THRUSTERS], Vector3<T>, bool) {
        let z = T::c(0.0);
        let mut f = [Vector2::zeros(); MAX_THRUSTERS];
        let mut free = [false; MAX_THRUSTERS];
        for (fr, &a) in free.iter_mut().zip(available.iter()).take(self.n) {
            *fr = a;
        }
        let mut resid = *tau;
        let ths = self.thrusters.iter().zip(self.cols.iter()).take(self.n);
        for _round in 0..=self.n {
            let mut g = Matrix3::zeros();
            for ((_, c), _) in ths.clone().zip(free.iter()).filter(|(_, fr)| **fr) {
                g += c.g;
            }
            let Some(lam) = chol_solve(&g, &resid) else {
                // Too few free thrusters to span 3 DOF: keep what is fixed and stop.
                break;
            };
            // Free thrusters' forces and the worst violator.
            let mut worst: Option<(usize, T)> = None;
            for (i, ((((t, c), fi), _), sec)) in ths
                .clone()
                .zip(f.iter_mut())
                .zip(free.iter())
                .zip(sectors.iter())
                .enumerate()
                .filter(|(_, ((_, fr), _))| **fr)
            {
                *fi = Vector2::new(
                    c.c1.dot(&lam) * c.w_inv,
                    if c.two { c.c2.dot(&lam) * c.w_inv } else { z },
                );
                let excess = match (t.kind, sec) {
                    // Outside its sector: by how far it is from the nearest force it can give.
                    (Kind::Azimuth { .. }, Some(sec)) if !sec.contains(fi) => {
                        T::c(1.0) + norm2(&(*fi - sec.project(fi, t.max_thrust_n))) / t.max_thrust_n
                    }
                    (Kind::Azimuth { .. }, _) => norm2(fi) / t.max_thrust_n,
                    (Kind::Fixed { min_thrust_n, .. }, _) => {
                        if fi.x >= z {
                            fi.x / t.max_thrust_n
                        } else if min_thrust_n < z {
                            fi.x / min_thrust_n
                        } else {
                            T::c(f64::INFINITY)
                        }
                    }
                };
                let tol = T::c(1.0) + T::default_epsilon() * T::c(16.0);
                if excess > tol && worst.is_none_or(|(_, e)| excess > e) {
                    worst = Some((i, excess));
                }
            }
            let Some((wi, _)) = worst else { break };
            if let (Some(t), Some(c), Some(fw), Some(fr), Some(sec)) = (
                self.thrusters.get(wi),
                self.cols.get(wi),
                f.get_mut(wi),
                free.get_mut(wi),
                sectors.get(wi),
            ) {
                *fw = limit_force(t, *fw, sec.as_ref());
                *fr = false;
                resid -= c.c1 * fw.x + c.c2 * fw.y;
            }
        }
        // Whatever happened above, every thruster ends inside its limits.
        let mut achieved = Vector3::zeros();
        for ((((t, c), fi), &a), sec) in
            ths.zip(f.iter_mut()).zip(available.iter()).zip(sectors.iter())
        {
            *fi = if a { limit_force(t, *fi, sec.as_ref()) } else { Vector2::zeros() };
            achieved += c.c1 * fi.x + c.c2 * fi.y;
        }
        let met = self.meets(tau, &achieved);
        (f, achieved, met)
    }

    /// Allocates τ (N, N, N·m) for one period from the azimuths in `s`: the force split, then
    /// the azimuth rate limits. Unavailable thrusters get zero thrust and keep their azimuth.
    pub fn allocate(
        &self,
        s: &mut AllocatorState<T>,
        tau: &Vector3<T>,
        available: &[bool; MAX_THRUSTERS],
    ) -> Allocation<T> {
        let z = T::c(0.0);
        let (f, allocated, met) = self.split_confined(
            tau,
            available,
            &mut s.lambda,
            &mut s.confined,
            QP_PASSES_PER_PERIOD,
        );
        let mut out = Allocation {
            thrust_n: [z; MAX_THRUSTERS],
            azimuth_rad: s.azimuth_rad,
            tau_allocated: allocated,
            tau_delivered: Vector3::zeros(),
            saturated: !met,
        };
        let n = self.n;
        let per = self
            .thrusters
            .iter()
            .zip(self.cols.iter())
            .zip(self.slew.iter())
            .zip(f.iter())
            .zip(s.azimuth_rad.iter_mut().zip(s.dir.iter_mut()))
            .zip(out.thrust_n.iter_mut().zip(out.azimuth_rad.iter_mut()))
            .zip(available.iter())
            .take(n);
        for ((((((t, c), sl), fi), (az, dir)), (thr, az_out)), &a) in per {
            match t.kind {
                Kind::Azimuth { arc: None, .. } => {
                    let mag = norm2(fi);
                    if a && mag > self.hold_thrust_frac * t.max_thrust_n {
                        slew(az, dir, fi, mag, sl);
                    }
                    let proj = if a { fi.dot(dir) } else { z };
                    *thr = clamp(proj, z, t.max_thrust_n);
                    out.tau_delivered += (c.c1 * dir.x + c.c2 * dir.y) * *thr;
                }
                Kind::Azimuth { arc: Some(arc), .. } => {
                    if a && norm2(fi) > self.hold_thrust_frac * t.max_thrust_n {
                        slew_along(&arc, az, dir, fi, sl[0]);
                    }
                    let proj = if a { fi.dot(dir) } else { z };
                    *thr = clamp(proj, z, t.max_thrust_n);
                    out.tau_delivered += (c.c1 * dir.x + c.c2 * dir.y) * *thr;
                }
                Kind::Fixed { .. } => {
                    *thr = if a { fi.x } else { z };
                    out.tau_delivered += c.c1 * *thr;
                }
            }
            *az_out = *az;
        }
        out
    }

    /// The τ (N, N, N·m) that thrusts `thrust_n` at azimuths `azimuth_rad` produce.
    pub fn tau_of(&self, thrust_n: &[T], azimuth_rad: &[T]) -> Vector3<T> {
        let mut tau = Vector3::zeros();
        for ((t, &f), &a) in self.thrusters.iter().take(self.n).zip(thrust_n).zip(azimuth_rad) {
            let (s, c) = a.sin_cos_fast();
            tau += Vector3::new(c * f, s * f, (t.x_m * s - t.y_m * c) * f);
        }
        tau
    }
}

/// Turns an azimuth (angle `az`, unit direction `dir`) towards force `f` of norm `mag` by at
/// most `sl[0]` = rate·h, without trigonometric calls: within reach it lands on f's direction
/// (angle by the odd series of atan, exact to 10⁻¹² rad at the ≤ 0.05 rad steps it is used
/// for), beyond it turns by exactly ±rate·h with the precomputed cos and sin (the short way).
fn slew<T: Real>(az: &mut T, dir: &mut Vector2<T>, f: &Vector2<T>, mag: T, sl: &[T; 4]) {
    let [step, cs, ss, ts] = *sl;
    let z = T::c(0.0);
    let u = *f / mag;
    let cross = dir.x * u.y - dir.y * u.x;
    let dot = dir.x * u.x + dir.y * u.y;
    let series_ok = ts <= T::c(0.05);
    if dot > z && ComplexField::abs(cross) <= dot * ts {
        let d = if series_ok {
            let t = cross / dot;
            let t2 = t * t;
            t * (T::c(1.0) - t2 * (T::c(1.0 / 3.0) - t2 * (T::c(0.2) - t2 * T::c(1.0 / 7.0))))
        } else {
            RealField::atan2(cross, dot)
        };
        *az = wrap_pi(*az + d);
        *dir = u;
    } else {
        let sgn = if cross < z { T::c(-1.0) } else { T::c(1.0) };
        *az = wrap_pi(*az + sgn * step);
        let s = ss * sgn;
        let nd = Vector2::new(dir.x * cs - dir.y * s, dir.x * s + dir.y * cs);
        // Renormalise so that rounding does not accumulate over many slews.
        *dir = nd / norm2(&nd);
    }
}

/// Turns an azimuth with an arc (angle `az`, unit direction `dir`) towards force `f` by at most
/// `step` = rate·h along the arc, never through the part outside it: the turn is measured as
/// the change of the offset along the arc, so it may be the long way round.
fn slew_along<T: Real>(
    arc: &AzimuthArc<T>,
    az: &mut T,
    dir: &mut Vector2<T>,
    f: &Vector2<T>,
    step: T,
) {
    let from = arc.offset(*az);
    let to = arc.offset(RealField::atan2(f.y, f.x));
    let next = from + clamp(to - from, -step, step);
    *az = arc.angle_at(next);
    *dir = unit(*az);
}

/// Clips a thruster force to the thruster's limits (the thrust circle and the sector it works
/// in, or [min, max]).
fn limit_force<T: Real>(t: &Thruster<T>, f: Vector2<T>, sector: Option<&Sector<T>>) -> Vector2<T> {
    let z = T::c(0.0);
    match t.kind {
        Kind::Azimuth { .. } if sector.is_some_and(|s| !s.contains(&f)) => match sector {
            Some(s) if ComplexField::is_finite(&norm2(&f)) => s.project(&f, t.max_thrust_n),
            _ => Vector2::zeros(),
        },
        Kind::Azimuth { .. } => {
            let n = norm2(&f);
            if n > t.max_thrust_n && n > z {
                f * (t.max_thrust_n / n)
            } else if ComplexField::is_finite(&n) {
                f
            } else {
                Vector2::zeros()
            }
        }
        Kind::Fixed { min_thrust_n, .. } => {
            let x = if ComplexField::is_finite(&f.x) { f.x } else { z };
            Vector2::new(clamp(x, RealField::min(min_thrust_n, z), t.max_thrust_n), z)
        }
    }
}

/// The dual of the constrained allocation at one multiplier (see [`Allocator::dual_pass`]).
#[derive(Debug, Clone, Copy)]
struct DualPoint<T: Real> {
    grad: Vector3<T>,
    hess: Matrix3<T>,
}

impl<T: Real> QpThruster<T> {
    /// The thruster's force (normalised) at multiplier λ, the projection of Bᵢᵀλ/wᵢ on its
    /// limits, and the Jacobian (j11, j12, j22) of that force with respect to Bᵢᵀλ.
    /// An azimuth confined to a sector projects on the sector cut to its disc: outside the
    /// sector on the nearer edge's ray, f = (e·u)e, whose Jacobian is eeᵀ/w along the ray and 0
    /// at its ends (the apex and the rating).
    fn response(&self, lam: &Vector3<T>, sector: Option<&Sector<T>>) -> (Vector2<T>, (T, T, T)) {
        let z = T::c(0.0);
        let inv_w = self.inv_w;
        let v1 = self.b1.dot(lam);
        if self.azimuth {
            let u = Vector2::new(v1, self.b2.dot(lam)) * inv_w;
            if let Some(sec) = sector.filter(|s| !s.contains(&u)) {
                let (e, t) = sec.nearer_edge(&u);
                return if t <= z {
                    (Vector2::zeros(), (z, z, z))
                } else if t >= self.hi {
                    (e * self.hi, (z, z, z))
                } else {
                    (e * t, (inv_w * e.x * e.x, inv_w * e.x * e.y, inv_w * e.y * e.y))
                };
            }
            let n = norm2(&u);
            if n <= self.hi {
                (u, (inv_w, z, inv_w))
            } else {
                // On the circle: f = hi·u/‖u‖, df/dv = (hi/‖v‖)(I − ûûᵀ) with ‖v‖ = w‖u‖.
                let d = u / n;
                let k = self.hi / n * inv_w;
                (
                    d * self.hi,
                    (k * (T::c(1.0) - d.x * d.x), -k * d.x * d.y, k * (T::c(1.0) - d.y * d.y)),
                )
            }
        } else {
            let u = v1 * inv_w;
            if u >= self.hi {
                (Vector2::new(self.hi, z), (z, z, z))
            } else if u <= self.lo {
                (Vector2::new(self.lo, z), (z, z, z))
            } else {
                (Vector2::new(u, z), (inv_w, z, z))
            }
        }
    }
}

/// The Newton step H⁻¹g of the dual for the SPD matrix H; when H is (near) singular in the
/// controller's precision (every thruster on a limit in some direction, only a tiny 1/q left
/// there), H + μI with μ = √ε·max diag, a damped step that still ascends.
fn newton_step<T: Real>(h: &Matrix3<T>, g: &Vector3<T>) -> Option<Vector3<T>> {
    chol_solve(h, g)
        .or_else(|| {
            let mu = T::default_epsilon().sqrt_fast()
                * RealField::max(RealField::max(h.m11, h.m22), h.m33);
            chol_solve(&(h + Matrix3::identity() * mu), g)
        })
        .filter(all_finite3)
}

fn all_finite3<T: Real>(v: &Vector3<T>) -> bool {
    v.iter().all(|x| ComplexField::is_finite(x))
}
