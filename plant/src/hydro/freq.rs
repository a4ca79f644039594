//! Frequency-domain motion solver, an independent check of the time domain (docs/MODEL.md §9):
//!
//! `ξ(ω, β) = (−ω² (M + A(ω)) + iω (B(ω) + B_ext) + C + C_ext)⁻¹ X(ω, β)`
//!
//! about the database's reference point, body axes, `e^{iωt}` time dependence. `M` is the
//! loading condition's rigid-body mass about the reference point, `C` the buoyancy part of the
//! database plus the loading condition's gravity part. Verified against WAMIT's own `.4` RAO
//! of the MSS tanker (tests/wamit_tanker.rs).

use crate::error::{PlantError, Result};
use crate::hydro::database::{HydroDatabase, LoadingCondition, to_m6};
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

/// A natural mode of the undamped barge: its period and the share of each DOF in its kinetic
/// energy.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NaturalMode {
    /// Undamped natural frequency (rad/s).
    pub omega_rad_s: f64,
    /// Its period (s).
    pub period_s: f64,
    /// Share of each DOF (surge … yaw) in the mode's kinetic energy `xᵢ (Kx)ᵢ / xᵀKx` (-).
    pub energy_share: [f64; 6],
}

/// The coupled undamped natural modes of heave, roll and pitch (in that order): the solutions
/// of `(C − ω² (M + A(ω))) x = 0` with all six DOFs free and the full 6×6 mass and added mass
/// (A interpolated linearly in ω, and ω iterated to a fixed point for each mode). The mode
/// "of" a DOF is the one with the largest share of its kinetic energy in that DOF. The
/// periods are the same about any point (a change of point is a congruence of M, A and C).
/// Unlike [`natural_frequency`], which takes one diagonal term, they include the inertial
/// coupling of roll with the free sway (and pitch with surge), which shortens roll.
pub fn coupled_natural_modes(
    db: &HydroDatabase,
    lc: &LoadingCondition,
) -> Result<[NaturalMode; 3]> {
    let c = db.restoring(lc) + to_m6(&lc.external_stiffness);
    let c = (c + c.transpose()) * 0.5;
    let mass = lc.mass_matrix_ref();
    let added = |w: f64| -> Matrix6<f64> {
        Matrix6::from_fn(|i, j| {
            let a: Vec<f64> = db.added_mass.iter().map(|m| m[i][j]).collect();
            crate::util::interp1(&db.omega_rad_s, &a, w)
        })
    };
    let modes_at = |w: f64| -> Result<Vec<(f64, [f64; 6])>> {
        let k = mass + added(w);
        let k = (k + k.transpose()) * 0.5;
        let l = k.cholesky().ok_or_else(|| {
            PlantError::invalid(format!("M + A({w:.3} rad/s) is not positive definite"))
        })?;
        let linv = l.l().try_inverse().ok_or_else(|| PlantError::invalid("singular M + A"))?;
        let s = linv * c * linv.transpose();
        let eig = nalgebra::SymmetricEigen::new((s + s.transpose()) * 0.5);
        Ok((0..6)
            .filter(|&n| eig.eigenvalues[n] > 0.0)
            .map(|n| {
                let x = linv.transpose() * eig.eigenvectors.column(n);
                let kx = k * x;
                let total = x.dot(&kx);
                (eig.eigenvalues[n].sqrt(), std::array::from_fn(|i| x[i] * kx[i] / total))
            })
            .collect())
    };
    let mut out = [NaturalMode { omega_rad_s: 0.0, period_s: 0.0, energy_share: [0.0; 6] }; 3];
    for (slot, dof) in out.iter_mut().zip([2usize, 3, 4]) {
        let kii = mass[(dof, dof)] + added(1.0)[(dof, dof)];
        if c[(dof, dof)] <= 0.0 {
            return Err(PlantError::invalid(format!("DOF {}: no restoring stiffness", dof + 1)));
        }
        let mut w = (c[(dof, dof)] / kii).sqrt();
        let mut found = None;
        for _ in 0..200 {
            let modes = modes_at(w)?;
            let (wn, share) = modes
                .into_iter()
                .max_by(|a, b| a.1[dof].total_cmp(&b.1[dof]))
                .ok_or_else(|| PlantError::invalid("no mode with positive stiffness"))?;
            found = Some(share);
            if (wn - w).abs() < 1e-12 {
                w = wn;
                break;
            }
            w = 0.5 * (w + wn);
        }
        let energy_share = found.unwrap_or([0.0; 6]);
        *slot =
            NaturalMode { omega_rad_s: w, period_s: 2.0 * std::f64::consts::PI / w, energy_share };
    }
    Ok(out)
}
