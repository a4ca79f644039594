//! Small numeric helpers shared by the modules: the scalar trait, angle wrapping, the yaw
//! rotation and conversions between `nalgebra` types and the wire's `f32` arrays.

use nalgebra::{ComplexField, Matrix3, RealField, Vector2, Vector3};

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
    /// (sin, cos) of an angle (rad). For `f32` a single-precision implementation
    /// ([`sin_cos_f32`]): `libm::sinf`/`cosf` compute through `f64`, which is soft-float on the
    /// Cortex-M4F and costs about 2,500 instructions a pair there against about 60.
    fn sin_cos_fast(self) -> (Self, Self);
    /// √x, IEEE correctly rounded in either precision. For `f32` on hard-float ARM the FPU's
    /// `vsqrt.f32` ([`sqrt_f32`]) instead of `libm::sqrtf`'s integer algorithm (about 75
    /// instructions on the Cortex-M4F); the result is the same.
    fn sqrt_fast(self) -> Self;
    /// Seconds from a tick difference (µs), computed from the integer difference so that it
    /// keeps its precision in `f32`. See [`us_to_s`].
    fn from_us(dt_us: u64) -> Self;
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
    #[inline]
    fn sin_cos_fast(self) -> (Self, Self) {
        sin_cos_f32(self)
    }
    #[inline]
    fn sqrt_fast(self) -> Self {
        sqrt_f32(self)
    }
    #[inline]
    fn from_us(dt_us: u64) -> Self {
        match u32::try_from(dt_us) {
            // Single precision (the M4F's FPU) up to 71 min: the conversion is exact below
            // 2²⁴ µs (16.8 s), where the quotient is then correctly rounded, as the f64 path
            // below rounds it; above, the conversion adds at most half an ulp.
            Ok(u) => u as f32 / 1e6,
            // Soft-float f64 on the M4F (about 150 instructions), only for longer intervals.
            Err(_) => (dt_us as f64 * 1e-6) as f32,
        }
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
    #[inline]
    fn sin_cos_fast(self) -> (Self, Self) {
        ComplexField::sin_cos(self)
    }
    #[inline]
    fn sqrt_fast(self) -> Self {
        ComplexField::sqrt(self)
    }
    #[inline]
    fn from_us(dt_us: u64) -> Self {
        dt_us as f64 * 1e-6
    }
}

/// √x in single precision: the FPU's `vsqrt.f32` on hard-float ARM (the Cortex-M4F), else
/// `libm::sqrtf`. Both are IEEE 754 square roots, correctly rounded, so the result does not
/// depend on which one ran (the M4F takes 14 cycles for the instruction).
#[inline]
pub fn sqrt_f32(x: f32) -> f32 {
    #[cfg(all(target_arch = "arm", target_abi = "eabihf"))]
    {
        // The value travels in a core register and the instruction works on s0, named as
        // clobbered: stable Rust does not give inline assembly the `sreg` class on this target.
        let mut v = x.to_bits();
        // SAFETY: FPU register moves and one FPU instruction; no memory, no stack; s0 is
        // declared clobbered.
        #[allow(unsafe_code)]
        unsafe {
            core::arch::asm!(
                "vmov s0, {v}",
                "vsqrt.f32 s0, s0",
                "vmov {v}, s0",
                v = inout(reg) v,
                out("s0") _,
                options(pure, nomem, nostack)
            );
        }
        f32::from_bits(v)
    }
    #[cfg(not(all(target_arch = "arm", target_abi = "eabihf")))]
    {
        libm::sqrtf(x)
    }
}

/// (sin x, cos x) in single precision throughout: Cody–Waite reduction by π/4 in three parts
/// and the minimax polynomials of Cephes' `sinf`/`cosf` (S. L. Moshier), accurate to about
/// 1 ulp for |x| ≤ 8192 rad. Larger or non-finite arguments fall back to `libm`.
pub fn sin_cos_f32(x: f32) -> (f32, f32) {
    const FOPI: f32 = 1.273_239_5; // 4/π
    const DP1: f32 = 0.785_156_25;
    const DP2: f32 = 2.418_756_5e-4;
    const DP3: f32 = 3.774_895e-8;
    let ax = if x < 0.0 { -x } else { x };
    if ax.is_nan() || ax > 8192.0 {
        return (libm::sinf(x), libm::cosf(x));
    }
    let mut j = (ax * FOPI) as u32;
    let mut y = j as f32;
    if j & 1 == 1 {
        j += 1;
        y += 1.0;
    }
    let octant = j & 7;
    let r = ((ax - y * DP1) - y * DP2) - y * DP3;
    let z = r * r;
    let sin_p = ((-1.951_529_6e-4 * z + 8.332_161e-3) * z - 1.666_665_5e-1) * z * r + r;
    let cos_p =
        ((2.443_315_7e-5 * z - 1.388_731_6e-3) * z + 4.166_664_6e-2) * z * z - 0.5 * z + 1.0;
    // Octants 0, 2, 4, 6 after rounding j up to even.
    let (mut s, mut c) = match octant {
        0 => (sin_p, cos_p),
        2 => (cos_p, -sin_p),
        4 => (-sin_p, -cos_p),
        _ => (-cos_p, sin_p),
    };
    if x < 0.0 {
        s = -s;
    }
    if s == 0.0 {
        s = 0.0 * x; // keep the sign of zero: sin(−0) = −0
    }
    if c == -0.0 {
        c = 0.0;
    }
    (s, c)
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

/// The 3-DOF yaw rotation J(ψ) of docs/MODEL.md §5 (body to earth), ψ in rad.
#[inline]
pub fn rot<T: Real>(psi_rad: T) -> Matrix3<T> {
    let (s, c) = psi_rad.sin_cos_fast();
    let z = T::c(0.0);
    let o = T::c(1.0);
    Matrix3::new(c, -s, z, s, c, z, z, z, o)
}

/// Rotates a body vector to earth: J(ψ)·v.
#[inline]
pub fn body_to_earth<T: Real>(psi_rad: T, v: &Vector3<T>) -> Vector3<T> {
    Yaw::new(psi_rad).body_to_earth(v)
}

/// Rotates an earth vector to body: Jᵀ(ψ)·v.
#[inline]
pub fn earth_to_body<T: Real>(psi_rad: T, v: &Vector3<T>) -> Vector3<T> {
    Yaw::new(psi_rad).earth_to_body(v)
}

/// The yaw rotation J(ψ) of docs/MODEL.md §5 held as ψ, sin ψ and cos ψ, so that the step rotates
/// all its vectors by one heading with one evaluation of (sin, cos).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Yaw<T: Real> {
    /// ψ (rad).
    pub psi_rad: T,
    /// sin ψ.
    pub sin: T,
    /// cos ψ.
    pub cos: T,
}

impl<T: Real> Yaw<T> {
    /// J(ψ) for the heading `psi_rad` (rad).
    #[inline]
    pub fn new(psi_rad: T) -> Self {
        let (sin, cos) = psi_rad.sin_cos_fast();
        Yaw { psi_rad, sin, cos }
    }

    /// J(ψ)·v: body to earth. Equal to `rot(ψ) * v` (up to the sign of a zero component).
    #[inline]
    pub fn body_to_earth(&self, v: &Vector3<T>) -> Vector3<T> {
        let (s, c) = (self.sin, self.cos);
        Vector3::new(c * v.x - s * v.y, s * v.x + c * v.y, v.z)
    }

    /// Jᵀ(ψ)·v: earth to body. Equal to `rot(ψ).transpose() * v` (up to the sign of a zero).
    #[inline]
    pub fn earth_to_body(&self, v: &Vector3<T>) -> Vector3<T> {
        let (s, c) = (self.sin, self.cos);
        Vector3::new(c * v.x + s * v.y, -s * v.x + c * v.y, v.z)
    }
}

/// M·v written out: nine products and six sums in nalgebra's own order (column by column,
/// (m₀v₀ + m₁v₁) + m₂v₂), so the result is bit for bit that of `m * v` for finite values. At the
/// firmware's `opt-level = "s"` nalgebra's generic loop does not unroll and costs about four
/// times as many instructions.
#[inline]
pub fn mat_vec<T: Real>(m: &Matrix3<T>, v: &Vector3<T>) -> Vector3<T> {
    Vector3::new(
        m.m11 * v.x + m.m12 * v.y + m.m13 * v.z,
        m.m21 * v.x + m.m22 * v.y + m.m23 * v.z,
        m.m31 * v.x + m.m32 * v.y + m.m33 * v.z,
    )
}

/// ‖v‖, written out as nalgebra's `norm` computes it (√(x² + y² + z²)) with [`Real::sqrt_fast`].
#[inline]
pub fn norm3<T: Real>(v: &Vector3<T>) -> T {
    (v.x * v.x + v.y * v.y + v.z * v.z).sqrt_fast()
}

/// ‖v‖ of a 2-vector, as nalgebra's `norm` computes it (√(x² + y²)) with [`Real::sqrt_fast`].
#[inline]
pub fn norm2<T: Real>(v: &Vector2<T>) -> T {
    (v.x * v.x + v.y * v.y).sqrt_fast()
}

/// `max(acc, b)` for a running maximum `acc` that is not NaN: a NaN `b` is ignored, as `fmax`
/// does. Written out because `f32::max` is a library call on the Cortex-M4F (no `vmaxnm`).
#[inline]
pub fn max_acc<T: Real>(acc: T, b: T) -> T {
    if b > acc { b } else { acc }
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
#[inline]
pub fn all_finite<T: Real>(v: &Vector3<T>) -> bool {
    ComplexField::is_finite(&v.x) && ComplexField::is_finite(&v.y) && ComplexField::is_finite(&v.z)
}

/// IEEE 754 minNum (`fminf`/`fmin`): the smaller of `a` and `b`, and a NaN operand loses.
/// Written out: `f32::min` is a library call on the Cortex-M4F (no `vminnm`).
#[inline]
pub fn min_num<T: Real>(a: T, b: T) -> T {
    if a < b || is_nan(b) { a } else { b }
}

/// IEEE 754 maxNum (`fmaxf`/`fmax`): the larger of `a` and `b`, and a NaN operand loses.
/// Written out: `f32::max` is a library call on the Cortex-M4F.
#[inline]
pub fn max_num<T: Real>(a: T, b: T) -> T {
    if a > b || is_nan(b) { a } else { b }
}

#[inline]
fn is_nan<T: Real>(v: T) -> bool {
    v.partial_cmp(&v).is_none()
}

/// `max(lo, min(hi, x))` with [`min_num`] and [`max_num`]: a NaN `x` gives `hi`.
#[inline]
pub fn clamp<T: Real>(x: T, lo: T, hi: T) -> T {
    max_num(lo, min_num(hi, x))
}

/// Seconds from a tick difference (µs), computed from the integer difference so that it keeps
/// its precision in `f32`: in `f64` as `dt · 10⁻⁶`; in `f32` as `dt / 10⁶` in single precision
/// when `dt` fits in 32 bits (up to 71 min), the same value up to one rounding, without the
/// soft-float `f64` arithmetic the M4F would otherwise run every step.
#[inline]
pub fn us_to_s<T: Real>(dt_us: u64) -> T {
    T::from_us(dt_us)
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

#[cfg(test)]
mod sin_cos_tests {
    use super::*;

    /// Against `f64` sin/cos over ±8192 rad: the single-precision version is within a few ulp.
    #[test]
    fn f32_sin_cos_matches_f64() {
        let mut worst = 0.0f64;
        let mut x = -8192.0f32;
        while x <= 8192.0 {
            let (s, c) = sin_cos_f32(x);
            let (s64, c64) = f64::from(x).sin_cos();
            worst = worst.max((f64::from(s) - s64).abs()).max((f64::from(c) - c64).abs());
            x += 0.0137;
        }
        for &x in &[
            0.0f32,
            -0.0,
            core::f32::consts::FRAC_PI_4,
            core::f32::consts::PI,
            -core::f32::consts::PI,
            1e-6,
        ] {
            let (s, c) = sin_cos_f32(x);
            let (s64, c64) = f64::from(x).sin_cos();
            worst = worst.max((f64::from(s) - s64).abs()).max((f64::from(c) - c64).abs());
        }
        assert!(worst < 4e-7, "worst error {worst:e}");
        assert!(sin_cos_f32(-0.0).0.is_sign_negative());
        let (s, c) = sin_cos_f32(f32::NAN);
        assert!(s.is_nan() && c.is_nan());
        let (s, c) = sin_cos_f32(1e9);
        assert!((f64::from(s) - 1e9f64.sin()).abs() < 1e-3 && c.is_finite());
    }
}
