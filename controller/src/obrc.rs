//! The observer-based robust controller (OBRC) of MODEL.md §5.1 and its discretisation.
//!
//! Continuous-time equations (MODEL.md §5.1, reconstructed from the paper's Appendix A), with
//! the documented stiffness weight Λ (Λ = I in `paper` mode):
//!
//! ```text
//! observer   η̂̇ = −K η̂ + K1 η̃ + J ν̂
//!            ν̂̇ = −Â1 η̂ − Â2 ν̂ + B τ + K2(t) η̃
//! law        τ  = B⁻¹ [ (Â1 − JᵀΛ) η̂ − K2(t) η̃ + (Â2 − (ρ + ρ1(t)) I) ν̂ ]
//!            K2(t) = JᵀΛ − Â1,   ρ1(t) = α ‖K + K1‖ ‖η̂‖ ‖η̃‖
//! ```
//!
//! With the law in the loop, ν̂̇ = −JᵀΛη̂ − (ρ+ρ1)ν̂ and τ = M[(Â1 − JᵀΛ)η + (Â2 − (ρ+ρ1)I)ν̂];
//! the crate's tests check both identities, and V̇2, on random states against the literal forms
//! [`law_paper_form`] and [`observer_rhs_paper`].
//!
//! # Discretisation: exact for the linear part
//!
//! Over one period the heading ψ, the gain ρ1, the measurement η and the allocation shortfall δτ
//! (applied minus demanded force, zero in `paper` actuation) are held. Writing μ = J ν̂ (earth
//! frame) the observer with the law in the loop is then linear with constant coefficients and
//! falls apart into one 2-state system per axis (K, K1 and Λ are diagonal):
//!
//! ```text
//! d/dt [η̂ᵢ, μᵢ] = [[−(kᵢ+k1ᵢ), 1], [−λᵢ, −σ]] [η̂ᵢ, μᵢ] + [k1ᵢ ηᵢ, (J B δτ)ᵢ],   σ = ρ + ρ1
//! ```
//!
//! which is integrated *exactly* ([`AxisTransition`], Sylvester's formula with `expm1`). Its
//! poles are those of the continuous system, exp(λh) with Re λ < 0 for every σ ≥ 0, so the
//! discrete observer is stable for any ρ1 ≥ 0 and any period: a large ρ1 only makes the ν̂ decay
//! faster, never overshoot (as the explicit −(ρ+ρ1)ν̂ term of Euler or RK4 would once
//! (ρ+ρ1)h ≳ 2–2.8). This does not make the *plant* loop immune to the zero-order hold: the
//! applied τ contains −M(ρ+ρ1)ν̂ held for a period, which is the sampled-data caution of
//! MODEL.md §5.1 and the reason for the optional cap `rho1_max`.

use nalgebra::{ComplexField, Matrix2, Matrix3, RealField, Vector2, Vector3};

use crate::math::{Real, earth_to_body, rot};

/// Runtime OBRC gains (validated, in the controller's scalar).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObrcGains<T: Real> {
    /// Diagonal of K (s⁻¹).
    pub k: Vector3<T>,
    /// Diagonal of K1 (s⁻¹).
    pub k1: Vector3<T>,
    /// ρ (s⁻¹).
    pub rho: T,
    /// α (s·m⁻²·… as in the paper: ρ1 = α‖K+K1‖‖η̂‖‖η̃‖ is in s⁻¹, so α is in m⁻² for η in m).
    pub alpha: T,
    /// Diagonal of the stiffness weight Λ (s⁻²); ones in `paper` mode.
    pub lambda: Vector3<T>,
    /// Optional cap on ρ1 (s⁻¹); `None` in `paper` mode.
    pub rho1_max: Option<T>,
}

impl<T: Real> ObrcGains<T> {
    /// ‖K + K1‖ (spectral norm of the diagonal matrix, s⁻¹).
    pub fn kc_norm(&self) -> T {
        let kc = self.k + self.k1;
        kc.iter().fold(T::c(0.0), |a, &x| RealField::max(a, ComplexField::abs(x)))
    }

    /// ρ1 = α‖K + K1‖‖η̂‖‖η̃‖ (s⁻¹), capped when a cap is configured.
    pub fn rho1(&self, eta_hat: &Vector3<T>, eta_tilde: &Vector3<T>) -> T {
        let r = self.alpha * self.kc_norm() * eta_hat.norm() * eta_tilde.norm();
        match self.rho1_max {
            Some(cap) => RealField::min(r, cap),
            None => r,
        }
    }
}

/// The observer state: η̂ (earth frame error estimate, m, m, rad) and ν̂ (body velocity
/// estimate, m/s, m/s, rad/s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObrcState<T: Real> {
    /// η̂ (m, m, rad).
    pub eta_hat: Vector3<T>,
    /// ν̂ (m/s, m/s, rad/s).
    pub nu_hat: Vector3<T>,
}

impl<T: Real> ObrcState<T> {
    /// The observer started on the measurement with zero velocity.
    pub fn at(eta: Vector3<T>) -> Self {
        ObrcState { eta_hat: eta, nu_hat: Vector3::zeros() }
    }

    /// V2 = ½(η̂ᵀΛη̂ + ν̂ᵀν̂) (m²/s² units when Λ is in s⁻²).
    pub fn v2(&self, g: &ObrcGains<T>) -> T {
        let half = T::c(0.5);
        half * (self.eta_hat.component_mul(&g.lambda).dot(&self.eta_hat)
            + self.nu_hat.dot(&self.nu_hat))
    }
}

/// The design model the law uses: M, D and the design stiffness F (so that MÂ1 = F, MÂ2 = D).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DesignModel<T: Real> {
    /// M = M_RB + A∞ (kg, kg·m, kg·m²).
    pub m: Matrix3<T>,
    /// M⁻¹.
    pub m_inv: Matrix3<T>,
    /// Linear damping D (N·s/m, …).
    pub d: Matrix3<T>,
    /// Design stiffness F (N/m, …); zero for a freely floating barge.
    pub f: Matrix3<T>,
}

/// The OBRC law in the implemented form τ = Fη + Dν̂ − M(JᵀΛη + (ρ+ρ1)ν̂) (N, N, N·m), which
/// equals B⁻¹[(Â1 − JᵀΛ)η̂ − K2η̃ + (Â2 − (ρ+ρ1)I)ν̂] because the η̂ and η̃ terms add to η.
pub fn law<T: Real>(
    dm: &DesignModel<T>,
    g: &ObrcGains<T>,
    eta: &Vector3<T>,
    psi_rad: T,
    nu_hat: &Vector3<T>,
    sigma: T,
) -> Vector3<T> {
    let jt_l_eta = earth_to_body(psi_rad, &eta.component_mul(&g.lambda));
    dm.f * eta + dm.d * nu_hat - dm.m * (jt_l_eta + nu_hat * sigma)
}

/// The law written literally as in MODEL.md §5.1 (with Λ), for the tests of the identities:
/// τ = B⁻¹[(Â1 − JᵀΛ)η̂ − K2η̃ + (Â2 − (ρ+ρ1)I)ν̂] with B = M⁻¹, K2 = JᵀΛ − Â1.
pub fn law_paper_form<T: Real>(
    dm: &DesignModel<T>,
    g: &ObrcGains<T>,
    eta: &Vector3<T>,
    psi_rad: T,
    s: &ObrcState<T>,
) -> Vector3<T> {
    let a1 = dm.m_inv * dm.f;
    let a2 = dm.m_inv * dm.d;
    let jt_l = rot(psi_rad).transpose() * Matrix3::from_diagonal(&g.lambda);
    let k2 = jt_l - a1;
    let eta_tilde = eta - s.eta_hat;
    let sigma = g.rho + g.rho1(&s.eta_hat, &eta_tilde);
    let inner =
        (a1 - jt_l) * s.eta_hat - k2 * eta_tilde + (a2 - Matrix3::identity() * sigma) * s.nu_hat;
    dm.m * inner
}

/// The observer's right-hand side written literally (MODEL.md §5.1), for any applied τ:
/// returns (η̂̇, ν̂̇).
pub fn observer_rhs_paper<T: Real>(
    dm: &DesignModel<T>,
    g: &ObrcGains<T>,
    eta: &Vector3<T>,
    psi_rad: T,
    s: &ObrcState<T>,
    tau: &Vector3<T>,
) -> (Vector3<T>, Vector3<T>) {
    let a1 = dm.m_inv * dm.f;
    let a2 = dm.m_inv * dm.d;
    let j = rot(psi_rad);
    let k2 = j.transpose() * Matrix3::from_diagonal(&g.lambda) - a1;
    let eta_tilde = eta - s.eta_hat;
    let eta_hat_dot =
        -s.eta_hat.component_mul(&g.k) + eta_tilde.component_mul(&g.k1) + j * s.nu_hat;
    let nu_hat_dot = -(a1 * s.eta_hat) - a2 * s.nu_hat + dm.m_inv * tau + k2 * eta_tilde;
    (eta_hat_dot, nu_hat_dot)
}

/// The exact one-period transition of one axis: z⁺ = Φ z + Γ u for
/// ż = A z + u, A = [[−kc, 1], [−λ, −σ]], u held over the period h.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AxisTransition<T: Real> {
    /// Φ = exp(A h).
    pub phi: Matrix2<T>,
    /// Γ = ∫₀ʰ exp(A s) ds.
    pub gamma: Matrix2<T>,
}

impl<T: Real> AxisTransition<T> {
    /// Computes Φ and Γ for kc = k + k1 > 0 (s⁻¹), λ > 0 (s⁻²), σ ≥ 0 (s⁻¹), h > 0 (s).
    ///
    /// Sylvester's formula f(A) = [f(λ₁)(A − λ₂I) − f(λ₂)(A − λ₁I)]/(λ₁ − λ₂) with f = exp and
    /// f = (exp − 1)/λ (through `expm1`, so that the slow pole keeps its digits in `f32`); the
    /// complex pair uses the real form, and a (near) double pole the confluent form.
    pub fn new(kc: T, lambda: T, sigma: T, h: T) -> Self {
        let z = T::c(0.0);
        let one = T::c(1.0);
        let half = T::c(0.5);
        // Beyond 10¹⁵ s⁻¹ the fast pole's exp(−σh) is zero in either precision for any
        // h ≥ 1 µs, so clamping changes nothing but keeps σ² and kc·σ finite in f32.
        let sigma = RealField::min(sigma, T::c(1e15));
        let a = Matrix2::new(-kc, one, -lambda, -sigma);
        let m0 = -(kc + sigma) * half;
        let det = kc * sigma + lambda;
        let hd = (kc - sigma) * half;
        let disc = hd * hd - lambda;
        let root = ComplexField::sqrt(ComplexField::abs(disc));
        let small = T::c(1e-2);
        let id = Matrix2::identity();
        let a_m0 = a - id * m0;
        if root * h <= small {
            // Confluent (double pole at m0): f(A) = f(m0) I + f'(m0) (A − m0 I).
            let e = ComplexField::exp(m0 * h);
            let g = ComplexField::exp_m1(m0 * h) / m0;
            let gp = (h * e - g) / m0;
            return AxisTransition { phi: id * e + a_m0 * (e * h), gamma: id * g + a_m0 * gp };
        }
        if disc > z {
            let l2 = m0 - root; // the fast pole
            let l1 = det / l2; // the slow pole, from the product of the roots (no cancellation)
            let e1 = ComplexField::exp_m1(l1 * h);
            let e2 = ComplexField::exp_m1(l2 * h);
            let p1 = a - id * l2;
            let p2 = a - id * l1;
            let inv = one / (l1 - l2);
            let phi = (p1 * (one + e1) - p2 * (one + e2)) * inv;
            let gamma = (p1 * (e1 / l1) - p2 * (e2 / l2)) * inv;
            AxisTransition { phi, gamma }
        } else {
            let w = root;
            let em = ComplexField::exp(m0 * h);
            let (s, c) = (w * h).sin_cos_fast();
            let phi = id * (em * c) + a_m0 * (em * s / w);
            // (e^{λh} − 1)/λ for λ = m0 + iw.
            let nr = em * c - one;
            let ni = em * s;
            let mag2 = m0 * m0 + w * w;
            let re = (nr * m0 + ni * w) / mag2;
            let im = (ni * m0 - nr * w) / mag2;
            AxisTransition { phi, gamma: id * re + a_m0 * (im / w) }
        }
    }

    /// Spectral radius of Φ (the discrete observer's largest pole magnitude).
    pub fn spectral_radius(&self) -> T {
        let tr = self.phi.trace();
        let det = self.phi.determinant();
        let half = T::c(0.5);
        let disc = tr * tr * T::c(0.25) - det;
        if disc >= T::c(0.0) {
            let r = ComplexField::sqrt(disc);
            RealField::max(ComplexField::abs(tr * half + r), ComplexField::abs(tr * half - r))
        } else {
            ComplexField::sqrt(ComplexField::abs(det))
        }
    }
}

/// Advances the observer by one period h (s) with the law in the loop, exactly for the held
/// ψ, σ = ρ + ρ1, η and δτ (see the module docs). `delta_tau` is the applied minus the
/// demanded generalised force (N, N, N·m), zero in `paper` actuation.
#[allow(clippy::too_many_arguments)]
pub fn observer_step<T: Real>(
    dm: &DesignModel<T>,
    g: &ObrcGains<T>,
    s: &mut ObrcState<T>,
    eta: &Vector3<T>,
    psi_rad: T,
    sigma: T,
    delta_tau: &Vector3<T>,
    h: T,
) {
    let kc = g.k + g.k1;
    let j = rot(psi_rad);
    let mu = j * s.nu_hat;
    let w = j * (dm.m_inv * delta_tau);
    let mut cached: Option<(T, T, AxisTransition<T>)> = None;
    let mut axis = |kci: T, li: T, eta_hat_i: T, mu_i: T, u0: T, u1: T| -> (T, T) {
        let tr = match cached {
            Some((ck, cl, t)) if ck == kci && cl == li => t,
            _ => {
                let t = AxisTransition::new(kci, li, sigma, h);
                cached = Some((kci, li, t));
                t
            }
        };
        let zn = tr.phi * Vector2::new(eta_hat_i, mu_i) + tr.gamma * Vector2::new(u0, u1);
        (zn.x, zn.y)
    };
    let u0 = g.k1.component_mul(eta);
    let (ex, mx) = axis(kc.x, g.lambda.x, s.eta_hat.x, mu.x, u0.x, w.x);
    let (ey, my) = axis(kc.y, g.lambda.y, s.eta_hat.y, mu.y, u0.y, w.y);
    let (ez, mz) = axis(kc.z, g.lambda.z, s.eta_hat.z, mu.z, u0.z, w.z);
    s.eta_hat = Vector3::new(ex, ey, ez);
    let mu_next = Vector3::new(mx, my, mz);
    s.nu_hat = j.transpose() * mu_next;
}

#[cfg(test)]
mod tests {
    use super::*;

    fn gains() -> ObrcGains<f64> {
        ObrcGains {
            k: Vector3::repeat(9.077),
            k1: Vector3::repeat(9.077),
            rho: 0.0853,
            alpha: 2.0,
            lambda: Vector3::repeat(1.0),
            rho1_max: None,
        }
    }

    /// Reference: fine RK4 of ż = A z + u (independent of the closed forms).
    fn rk4_ref(
        kc: f64,
        l: f64,
        sigma: f64,
        h: f64,
        z0: Vector2<f64>,
        u: Vector2<f64>,
    ) -> Vector2<f64> {
        let a = Matrix2::new(-kc, 1.0, -l, -sigma);
        let n = 20000;
        let dt = h / n as f64;
        let f = |z: Vector2<f64>| a * z + u;
        let mut z = z0;
        for _ in 0..n {
            let k1 = f(z);
            let k2 = f(z + k1 * (dt / 2.0));
            let k3 = f(z + k2 * (dt / 2.0));
            let k4 = f(z + k3 * dt);
            z += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (dt / 6.0);
        }
        z
    }

    #[test]
    fn exact_transition_matches_fine_rk4_in_all_pole_cases() {
        let z0 = Vector2::new(0.7, -0.3);
        let u = Vector2::new(1.1, 0.4);
        // real distinct (paper gains), complex (σ ≈ kc), near-double, large σ.
        for &(kc, l, sigma) in &[
            (18.154, 1.0, 0.0853),
            (18.154, 1.0, 18.0),
            (2.0, 1.0, 0.0),
            (2.0, 0.999_999, 0.0),
            (18.154, 1.0, 500.0),
            (0.5, 0.01, 3.0),
        ] {
            let t = AxisTransition::new(kc, l, sigma, 0.1);
            let exact = t.phi * z0 + t.gamma * u;
            let r = rk4_ref(kc, l, sigma, 0.1, z0, u);
            assert!(
                (exact - r).norm() < 1e-7 * (1.0 + r.norm()),
                "{kc} {l} {sigma}: {exact} vs {r}"
            );
            assert!(t.spectral_radius() < 1.0);
        }
    }

    #[test]
    fn discrete_observer_is_stable_for_any_rho1() {
        for &sigma in &[0.0853, 1.0, 20.0, 1e3, 1e6, 1e12, 1e30] {
            for &h in &[0.01, 0.1, 1.0, 10.0] {
                let t = AxisTransition::<f64>::new(18.154, 1.0, sigma, h);
                assert!(t.phi.iter().all(|x| x.is_finite()), "σ={sigma} h={h}");
                assert!(t.gamma.iter().all(|x| x.is_finite()), "σ={sigma} h={h}");
                assert!(t.spectral_radius() < 1.0, "σ={sigma} h={h}: {}", t.spectral_radius());
                let t32 = AxisTransition::<f32>::new(18.154, 1.0, sigma as f32, h as f32);
                assert!(t32.phi.iter().all(|x| x.is_finite()), "f32 σ={sigma} h={h}");
                assert!(t32.spectral_radius() < 1.0, "f32 σ={sigma} h={h}");
            }
        }
    }

    #[test]
    fn rho1_cap_applies_only_when_set() {
        let mut g = gains();
        let a = Vector3::new(3.0, 4.0, 0.0);
        let b = Vector3::new(0.0, 1.0, 0.0);
        assert!((g.rho1(&a, &b) - 2.0 * 18.154 * 5.0).abs() < 1e-12);
        g.rho1_max = Some(10.0);
        assert_eq!(g.rho1(&a, &b), 10.0);
    }
}
