//! Small numeric helpers shared by the modules: the scalar trait, angle wrapping, the yaw
//! rotation and conversions between `nalgebra` types and the wire's `f32` arrays.

use nalgebra::{ComplexField, Matrix3, RealField, Vector3};

/// The scalar the controller runs in: `f32` on the target, `f64` on the host.
///
/// Everything in the step is generic over this trait, so the two builds run the same source.
pub trait Real: RealField + Copy {
    /// Converts a configuration constant (always given as `f64`) to this scalar.
    fn c(x: f64) -> Self;
    /// Converts to `f32` for the wire.
    fn to_wire(self) -> f32;
    /// Converts a wire value to this scalar.
    fn from_wire(x: f32) -> Self;
    /// Converts to `f64` (for reports and host-side metrics).
    fn to_f64(self) -> f64;
}

impl Real for f32 {
    #[inline]
    fn c(x: f64) -> Self {
        x as f32
    }
    #[inline]
    fn to_wire(self) -> f32 {
        self
    }
    #[inline]
    fn from_wire(x: f32) -> Self {
        x
    }
    #[inline]
    fn to_f64(self) -> f64 {
        f64::from(self)
    }
}

impl Real for f64 {
    #[inline]
    fn c(x: f64) -> Self {
        x
    }
    #[inline]
    fn to_wire(self) -> f32 {
        self as f32
    }
    #[inline]
    fn from_wire(x: f32) -> Self {
        f64::from(x)
    }
    #[inline]
    fn to_f64(self) -> f64 {
        self
    }
}

/// Wraps an angle (rad) to (−π, π].
#[inline]
pub fn wrap_pi<T: Real>(a: T) -> T {
    let two_pi = T::two_pi();
    let pi = T::pi();
    if a > -pi && a <= pi {
        return a;
    }
    if !ComplexField::is_finite(&a) {
        return a;
    }
    let mut w = a - two_pi * ComplexField::floor((a + pi) / two_pi);
    // `floor` puts w in [−π, π); move −π to +π, and guard the rounding at the edges.
    if w <= -pi {
        w += two_pi;
    }
    if w > pi {
        w -= two_pi;
    }
    w
}

/// The 3-DOF yaw rotation J(ψ) of MODEL.md §5 (body to earth), ψ in rad.
#[inline]
pub fn rot<T: Real>(psi_rad: T) -> Matrix3<T> {
    let (s, c) = ComplexField::sin_cos(psi_rad);
    let z = T::c(0.0);
    let o = T::c(1.0);
    Matrix3::new(c, -s, z, s, c, z, z, z, o)
}

/// Rotates a body vector to earth: J(ψ)·v.
#[inline]
pub fn body_to_earth<T: Real>(psi_rad: T, v: &Vector3<T>) -> Vector3<T> {
    let (s, c) = ComplexField::sin_cos(psi_rad);
    Vector3::new(c * v.x - s * v.y, s * v.x + c * v.y, v.z)
}

/// Rotates an earth vector to body: Jᵀ(ψ)·v.
#[inline]
pub fn earth_to_body<T: Real>(psi_rad: T, v: &Vector3<T>) -> Vector3<T> {
    let (s, c) = ComplexField::sin_cos(psi_rad);
    Vector3::new(c * v.x + s * v.y, -s * v.x + c * v.y, v.z)
}

/// Converts a row-major `[[f64; 3]; 3]` to a matrix of `T`.
pub fn mat3<T: Real>(m: &[[f64; 3]; 3]) -> Matrix3<T> {
    let [r0, r1, r2] = m;
    Matrix3::new(
        T::c(r0[0]),
        T::c(r0[1]),
        T::c(r0[2]),
        T::c(r1[0]),
        T::c(r1[1]),
        T::c(r1[2]),
        T::c(r2[0]),
        T::c(r2[1]),
        T::c(r2[2]),
    )
}

/// Converts `[f64; 3]` to a vector of `T`.
pub fn vec3<T: Real>(v: &[f64; 3]) -> Vector3<T> {
    Vector3::new(T::c(v[0]), T::c(v[1]), T::c(v[2]))
}

/// Converts a vector to the wire's `[f32; 3]`.
pub fn to_f32x3<T: Real>(v: &Vector3<T>) -> [f32; 3] {
    [v.x.to_wire(), v.y.to_wire(), v.z.to_wire()]
}

/// `true` when every component is finite.
pub fn all_finite<T: Real>(v: &Vector3<T>) -> bool {
    v.iter().all(|x| ComplexField::is_finite(x))
}

/// `max(lo, min(hi, x))`.
#[inline]
pub fn clamp<T: Real>(x: T, lo: T, hi: T) -> T {
    RealField::max(lo, RealField::min(hi, x))
}

/// Seconds from a tick difference (µs), computed from the integer difference so that it keeps
/// its precision in `f32`.
#[inline]
pub fn us_to_s<T: Real>(dt_us: u64) -> T {
    T::c(dt_us as f64 * 1e-6)
}

#[cfg(test)]
mod tests {
    use super::*;
    use core::f64::consts::PI;

    #[test]
    fn wrap_is_in_half_open_interval() {
        assert_eq!(wrap_pi(PI), PI);
        assert!((wrap_pi(-PI) - PI).abs() < 1e-15);
        assert!((wrap_pi(3.0 * PI) - PI).abs() < 1e-12);
        assert!((wrap_pi(-3.0 * PI + 1e-3) - (-PI + 1e-3)).abs() < 1e-12);
        assert!((wrap_pi(7.0f64) - (7.0 - 2.0 * PI)).abs() < 1e-12);
        for k in -50..50 {
            let a = 0.3 + 2.0 * PI * f64::from(k);
            assert!((wrap_pi(a) - 0.3).abs() < 1e-9, "{a}");
            let w: f32 = wrap_pi(a as f32);
            assert!(w > -core::f32::consts::PI && w <= core::f32::consts::PI);
        }
        assert!(wrap_pi(f64::NAN).is_nan());
    }

    #[test]
    fn rotation_is_orthogonal_and_consistent() {
        let j = rot(0.7f64);
        assert!((j * j.transpose() - Matrix3::identity()).norm() < 1e-15);
        let v = Vector3::new(1.0, -2.0, 0.3);
        assert!((body_to_earth(0.7, &v) - j * v).norm() < 1e-15);
        assert!((earth_to_body(0.7, &v) - j.transpose() * v).norm() < 1e-15);
    }
}
