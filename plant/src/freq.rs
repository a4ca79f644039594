//! Frequency-domain motion solver (issue 4 item 5), used to verify the time domain:
//!
//! `ξ(ω, β) = (−ω² (M + A(ω)) + iω (B(ω) + B_ext) + C + C_ext)⁻¹ X(ω, β)`
//!
//! about the database's reference point, body axes, `e^{iωt}` time dependence. `M` is the
//! loading condition's rigid-body mass about the reference point, `C` the buoyancy part of the
//! database plus the loading condition's gravity part. Verified against WAMIT's own `.4` RAO
//! of the MSS tanker (tests/wamit_tanker.rs).

use crate::error::{PlantError, Result};
use crate::hydrodb::{HydroDatabase, LoadingCondition, to_m6};
use nalgebra::{Complex, Matrix6, Vector6};

/// Extra linear terms in the frequency-domain equation (besides the loading condition's own).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExtraTerms {
    /// Extra damping (SI, about the reference point, body axes).
    pub damping: Matrix6<f64>,
    /// Extra stiffness (SI, about the reference point, body axes).
    pub stiffness: Matrix6<f64>,
}

impl Default for ExtraTerms {
    fn default() -> Self {
        ExtraTerms { damping: Matrix6::zeros(), stiffness: Matrix6::zeros() }
    }
}

/// Solve `Z(ω) ξ = x` for one frequency index of the database.
pub fn solve_at(
    db: &HydroDatabase,
    lc: &LoadingCondition,
    f: usize,
    excitation: &[Complex<f64>; 6],
    extra: &ExtraTerms,
) -> Result<[Complex<f64>; 6]> {
    let w = db.omega_rad_s[f];
    let m = lc.mass_matrix_ref() + to_m6(&db.added_mass[f]);
    let b = to_m6(&db.damping[f]) + to_m6(&lc.external_damping) + extra.damping;
    let c = db.restoring(lc) + to_m6(&lc.external_stiffness) + extra.stiffness;
    let z = Matrix6::from_fn(|i, j| Complex::new(-w * w * m[(i, j)] + c[(i, j)], w * b[(i, j)]));
    let rhs = Vector6::from_fn(|i, _| excitation[i]);
    let x = z
        .lu()
        .solve(&rhs)
        .ok_or_else(|| PlantError::invalid(format!("singular motion equation at ω = {w} rad/s")))?;
    let mut o = [Complex::new(0.0, 0.0); 6];
    for i in 0..6 {
        o[i] = x[i];
    }
    Ok(o)
}

/// Motion RAO at every database frequency for heading `beta_rad` (interpolated between the
/// database's headings): `rao[f][i]` in m/m (DOF 1–3) and rad/m (DOF 4–6).
pub fn rao_table(
    db: &HydroDatabase,
    lc: &LoadingCondition,
    beta_rad: f64,
    extra: &ExtraTerms,
) -> Result<Vec<[Complex<f64>; 6]>> {
    (0..db.omega_rad_s.len())
        .map(|f| solve_at(db, lc, f, &db.excitation_at(f, beta_rad), extra))
        .collect()
}

/// Undamped natural frequency of DOF `i` (heave 2, roll 3, pitch 4, 0-based), iterating
/// `ω = √(C_ii / (M_ii + A_ii(ω)))` with A interpolated linearly in ω, about the reference
/// point `point` chosen by the caller via the matrices given. Returns rad/s.
pub fn natural_frequency(
    omega: &[f64],
    added_mass_ii: &[f64],
    mass_ii: f64,
    stiffness_ii: f64,
) -> Result<f64> {
    if stiffness_ii <= 0.0 {
        return Err(PlantError::invalid("no positive stiffness: no natural frequency"));
    }
    let interp = |w: f64| -> f64 { crate::util::interp1(omega, added_mass_ii, w) };
    let mut w = (stiffness_ii / (mass_ii + interp(1.0))).sqrt();
    for _ in 0..200 {
        let wn = (stiffness_ii / (mass_ii + interp(w))).sqrt();
        if (wn - w).abs() < 1e-12 {
            return Ok(wn);
        }
        w = 0.5 * (w + wn);
    }
    Ok(w)
}
