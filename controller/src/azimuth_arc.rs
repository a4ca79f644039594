//! The arc of directions an azimuth thruster may point in, and the convex sectors of it that the
//! allocation and the static capability work with.
//!
//! An azimuth with a restricted range (a forbidden zone where its wash would hit the hull,
//! another thruster or the jacket) may point from `from_rad` through increasing angle (towards
//! starboard) to `from_rad + span_rad`. The rig starts every azimuth pointing forward, so the arc
//! contains 0 (checked where the configuration is checked).
//!
//! The thrust it can deliver is the disc of its rating intersected with that arc: convex when the
//! span is at most π, not convex beyond (a disc with a wedge cut out). The optimisations here are
//! convex, so they work on convex **sectors** of the arc:
//!
//! - the period-by-period allocation allocates as if the thruster could point anywhere, and
//!   when that puts a force in a barred zone, allocates again with each ranged thruster
//!   confined to its arc when at most π wide, else to the half of it that holds its first-pass
//!   force (the zone's nearer end, for the one in the zone; [`AzimuthArc::window`]);
//! - the static capability on each of the arc's two halves ([`AzimuthArc::half`], each convex),
//!   and the best of the combinations: the union of the two halves is the arc, so the capability
//!   is exact, not that of the arc's convex hull.

use nalgebra::{ComplexField, RealField, Vector2};

use protocol::MAX_THRUSTERS;

use crate::math::{Real, wrap_pi};

/// The allowed arc of an azimuth thruster (rad, body frame, 0 = forward, + towards starboard).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AzimuthArc<T: Real> {
    /// Where the arc starts (rad).
    pub from_rad: T,
    /// Its width (rad, 0 < span < 2π), towards increasing angle.
    pub span_rad: T,
}

/// Per thruster, the convex sector its force is confined to in one solve (`None`: its whole
/// thrust disc, or not an azimuth).
pub type Sectors<T> = [Option<Sector<T>>; MAX_THRUSTERS];

/// A convex sector: the directions from edge `a` through increasing angle to edge `b`, at most π
/// apart (unit vectors, body frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sector<T: Real> {
    /// The edge at the sector's lower angle.
    pub a: Vector2<T>,
    /// The edge at its upper angle.
    pub b: Vector2<T>,
}

/// u × v (its z component).
pub(crate) fn cross<T: Real>(u: &Vector2<T>, v: &Vector2<T>) -> T {
    u.x * v.y - u.y * v.x
}

/// The unit vector of direction `angle` (rad).
pub(crate) fn unit<T: Real>(angle: T) -> Vector2<T> {
    let (s, c) = angle.sin_cos_fast();
    Vector2::new(c, s)
}

impl<T: Real> AzimuthArc<T> {
    /// The offset of direction `angle_rad` from the arc's start along the arc (rad, in
    /// [0, span]); a direction outside the arc gives the nearer end.
    pub fn offset(&self, angle_rad: T) -> T {
        let two_pi = T::two_pi();
        let d = angle_rad - self.from_rad;
        let o = d - two_pi * ComplexField::floor(d / two_pi);
        if o <= self.span_rad {
            o
        } else if o - self.span_rad < two_pi - o {
            self.span_rad
        } else {
            T::c(0.0)
        }
    }

    /// `true` when direction `angle_rad` lies in the arc.
    pub fn contains(&self, angle_rad: T) -> bool {
        let two_pi = T::two_pi();
        let d = angle_rad - self.from_rad;
        d - two_pi * ComplexField::floor(d / two_pi) <= self.span_rad
    }

    /// The direction at `offset_rad` along the arc (rad, wrapped to (−π, π]).
    pub fn angle_at(&self, offset_rad: T) -> T {
        wrap_pi(self.from_rad + offset_rad)
    }

    /// The sector between two offsets along the arc (at most π apart).
    fn between(&self, lo: T, hi: T) -> Sector<T> {
        Sector { a: unit(self.from_rad + lo), b: unit(self.from_rad + hi) }
    }

    /// The convex sector of the arc towards direction `angle_rad`: the whole arc when it is at
    /// most π wide, else the half of it that holds the direction (or the arc's end nearer it).
    /// (Measured against a sector a quarter turn either side of the direction, the halves met
    /// more demands in `controller/tests/allocation.rs`: 525 of 529 against 482, and 1776 of
    /// 1798 periods of a turning demand against 1393.)
    pub fn window(&self, angle_rad: T) -> Sector<T> {
        let k = if self.offset(angle_rad) <= self.span_rad * T::c(0.5) { 0 } else { 1 };
        self.half(k)
    }

    /// `true` when the arc is wider than π, so that it is the union of two convex halves.
    pub fn is_split(&self) -> bool {
        self.span_rad > T::pi()
    }

    /// Half `k` (0 the lower, 1 the upper) of an arc wider than π; the whole arc otherwise.
    pub fn half(&self, k: usize) -> Sector<T> {
        if !self.is_split() {
            return self.between(T::c(0.0), self.span_rad);
        }
        let mid = self.span_rad * T::c(0.5);
        if k == 0 { self.between(T::c(0.0), mid) } else { self.between(mid, self.span_rad) }
    }
}

impl<T: Real> Sector<T> {
    /// `true` when direction `p` lies in the sector (the zero vector does). The last condition
    /// keeps a sector of zero width (a ray) from containing the opposite ray too.
    pub fn contains(&self, p: &Vector2<T>) -> bool {
        let z = T::c(0.0);
        cross(&self.a, p) >= z && cross(p, &self.b) >= z && (self.a + self.b).dot(p) >= z
    }

    /// The edge along which `p` projects furthest, and that projection (`p`'s component along
    /// it). Outside the sector this edge's ray holds the nearest point of the sector to `p`.
    pub fn nearer_edge(&self, p: &Vector2<T>) -> (Vector2<T>, T) {
        let (ta, tb) = (self.a.dot(p), self.b.dot(p));
        if ta >= tb { (self.a, ta) } else { (self.b, tb) }
    }

    /// The point nearest `p` of the sector cut to the disc of radius `r` (a projection on a
    /// convex set: the cone first, then the disc, which for a disc centred on the cone's apex is
    /// the projection on their intersection).
    pub fn project(&self, p: &Vector2<T>, r: T) -> Vector2<T> {
        let z = T::c(0.0);
        let q = if self.contains(p) {
            *p
        } else {
            let (e, t) = self.nearer_edge(p);
            e * RealField::max(t, z)
        };
        let n = ComplexField::sqrt(q.x * q.x + q.y * q.y);
        if n > r && n > z { q * (r / n) } else { q }
    }
}
