//! The PID law of docs/MODEL.md §5.2 (paper eq. 11, gains of its §3.2.2):
//!
//! ```text
//! τ = −M̂ Jᵀ(ψ) [ KP η + KI ∫η dt + KD η̇ ]
//! ```
//!
//! with mass-normalised gains (KP in s⁻², KI in s⁻³, KD in s⁻¹). η is the earth-frame error
//! [x − x_d, y − y_d, wrap(ψ − ψ_d)] (the heading error is wrapped by the caller, see
//! [`crate::math::wrap_pi`]). The derivative acts on the *measurement*: η̇ is the vessel's own
//! earth-frame velocity J ν, not the rate of the error, so a setpoint change gives no kick.
//! Anti-windup: the integral is clamped so that |KI ∫η| stays within `integral_limit`
//! (a mass-normalised acceleration), and, per axis, it is not advanced while the allocation
//! delivers less than the demand on that axis and advancing would ask for still more
//! (conditional integration on what was delivered, [`winding_direction`]). An axis the
//! allocation still meets under saturation (the yaw moment, which it serves first) keeps
//! integrating.

use nalgebra::{ComplexField, Matrix3, Vector3};

use crate::math::{Real, Yaw, clamp, mat_vec};

/// Runtime PID gains (validated, in the controller's scalar).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PidGains<T: Real> {
    /// KP per axis (s⁻²).
    pub kp: Vector3<T>,
    /// KI per axis (s⁻³).
    pub ki: Vector3<T>,
    /// KD per axis (s⁻¹).
    pub kd: Vector3<T>,
    /// Bound on |KI ∫η| per axis (m/s², m/s², rad/s²).
    pub integral_limit: Vector3<T>,
}

/// The PID's state: the error integral ∫η dt (m·s, m·s, rad·s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PidState<T: Real> {
    /// ∫η dt (m·s, m·s, rad·s).
    pub integral: Vector3<T>,
}

impl<T: Real> Default for PidState<T> {
    fn default() -> Self {
        PidState { integral: Vector3::zeros() }
    }
}

/// The PID's parameters: the gains, the inertia M̂ the accelerations are scaled by, and the
/// period. [`Pid::step`] borrows them and takes the state ([`PidState`]) as an argument.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pid<T: Real> {
    /// The mass-normalised gains.
    pub gains: PidGains<T>,
    /// M̂ (kg, kg·m, kg·m²).
    pub m: Matrix3<T>,
    /// The period over which the integral advances (s).
    pub h_s: T,
}

impl<T: Real> Pid<T> {
    /// One PID step: advances the integral on the axes where `winding` allows it (see
    /// [`advances`]) and returns τ (N, N, N·m).
    ///
    /// `eta` is the earth-frame error (m, m, rad, heading wrapped), `eta_dot` the vessel's
    /// measured earth-frame velocity J ν (m/s, m/s, rad/s), `yaw` J(ψ) of the heading. Written
    /// out component by component (nalgebra's generic loops do not unroll at the firmware's
    /// `opt-level = "s"`).
    pub fn step(
        &self,
        s: &mut PidState<T>,
        eta: &Vector3<T>,
        eta_dot: &Vector3<T>,
        yaw: &Yaw<T>,
        winding: &Vector3<T>,
    ) -> Vector3<T> {
        let (g, h_s) = (&self.gains, self.h_s);
        let i = &mut s.integral;
        let step = |i: T, e: T, w: T| if advances(e, w) { i + e * h_s } else { i };
        *i = Vector3::new(
            step(i.x, eta.x, winding.x),
            step(i.y, eta.y, winding.y),
            step(i.z, eta.z, winding.z),
        );
        let zero = T::c(0.0);
        let bounded = |i: T, ki: T, lim: T| -> T {
            let i = if ki > zero {
                let bound = lim / ki;
                clamp(i, -bound, bound)
            } else {
                zero
            };
            if ComplexField::is_finite(&i) { i } else { zero }
        };
        let (ki, lim) = (&g.ki, &g.integral_limit);
        *i = Vector3::new(
            bounded(i.x, ki.x, lim.x),
            bounded(i.y, ki.y, lim.y),
            bounded(i.z, ki.z, lim.z),
        );
        let (kp, kd) = (&g.kp, &g.kd);
        let acc = Vector3::new(
            kp.x * eta.x + ki.x * i.x + kd.x * eta_dot.x,
            kp.y * eta.y + ki.y * i.y + kd.y * eta_dot.y,
            kp.z * eta.z + ki.z * i.z + kd.z * eta_dot.z,
        );
        -mat_vec(&self.m, &yaw.earth_to_body(&acc))
    }
}

/// An axis counts as short when it delivers less than this fraction of its demand below the
/// demand (–): 5 %. Smaller shortfalls are the priority trade-off of the constrained allocation
/// on an axis it serves (a few per mille of the yaw moment), not a limit.
pub const SHORT_AXIS_FRACTION: f64 = 0.05;

/// The direction in which the integrators of the laws wind up: per earth-frame axis, the excess
/// e = a_demanded − a_delivered of the mass-normalised acceleration (a = −J M⁻¹ τ, the form of
/// both laws' integral terms −M Jᵀ(·)) on the axes short by more than [`SHORT_AXIS_FRACTION`]
/// of their demand, zero on the others; all zero when the allocation was not saturated.
pub fn winding_direction<T: Real>(
    m_inv: &Matrix3<T>,
    yaw: &Yaw<T>,
    demanded: &Vector3<T>,
    delivered: &Vector3<T>,
    saturated: bool,
) -> Vector3<T> {
    if !saturated {
        return Vector3::zeros();
    }
    let a_dem = -yaw.body_to_earth(&mat_vec(m_inv, demanded));
    let a_del = -yaw.body_to_earth(&mat_vec(m_inv, delivered));
    let frac = T::c(SHORT_AXIS_FRACTION);
    let short = |d: T, l: T| {
        let e = d - l;
        if ComplexField::abs(e) > frac * ComplexField::abs(d) && ComplexField::is_finite(&e) {
            e
        } else {
            T::c(0.0)
        }
    };
    Vector3::new(short(a_dem.x, a_del.x), short(a_dem.y, a_del.y), short(a_dem.z, a_del.z))
}

/// Whether an integral of the error `e` on one axis advances, given that axis's component `w`
/// of [`winding_direction`]: not when the increment (the sign of e, as the laws' integral
/// gains are positive) would push the demand further beyond what is delivered.
pub fn advances<T: Real>(e: T, w: T) -> bool {
    !matches!((e * w).partial_cmp(&T::c(0.0)), Some(core::cmp::Ordering::Greater))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn integral_is_clamped_and_frozen() {
        let g = PidGains {
            kp: Vector3::repeat(0.001),
            ki: Vector3::repeat(1e-5),
            kd: Vector3::repeat(0.08),
            integral_limit: Vector3::repeat(0.01),
        };
        let pid = Pid { gains: g, m: Matrix3::identity(), h_s: 0.1 };
        let mut s = PidState::default();
        let eta = Vector3::new(100.0, -100.0, 0.0);
        let north = Yaw::new(0.0);
        let free = Vector3::zeros();
        for _ in 0..100_000 {
            pid.step(&mut s, &eta, &Vector3::zeros(), &north, &free);
        }
        assert!((s.integral.x * 1e-5 - 0.01).abs() < 1e-12);
        assert!((s.integral.y * 1e-5 + 0.01).abs() < 1e-12);
        // Winding up on x (its excess has the error's sign): x holds, y and yaw advance.
        let before = s.integral;
        let e = Vector3::new(-5.0, 5.0, 0.1);
        pid.step(&mut s, &e, &Vector3::zeros(), &north, &Vector3::new(-1.0, -1.0, 0.0));
        assert_eq!(before.x, s.integral.x);
        assert!((s.integral.y - (before.y + 0.5)).abs() < 1e-9);
        assert!((s.integral.z - (before.z + 0.01)).abs() < 1e-12);
    }

    #[test]
    fn force_opposes_error_in_body_frame() {
        let g = PidGains {
            kp: Vector3::repeat(0.001),
            ki: Vector3::zeros(),
            kd: Vector3::zeros(),
            integral_limit: Vector3::repeat(0.01),
        };
        let m = Matrix3::from_diagonal(&Vector3::new(1e7, 2e7, 1e9));
        let pid = Pid { gains: g, m, h_s: 0.1 };
        let mut s = PidState::default();
        // Heading east (ψ = π/2): the vessel north of its target needs a force to the south,
        // which is +y (starboard) in the body frame.
        let east = Yaw::new(core::f64::consts::FRAC_PI_2);
        let t = pid.step(
            &mut s,
            &Vector3::new(1.0, 0.0, 0.0),
            &Vector3::zeros(),
            &east,
            &Vector3::zeros(),
        );
        assert!(t.x.abs() < 1e-6 && (t.y - 2e4).abs() < 1e-6, "{t}");
    }
}
