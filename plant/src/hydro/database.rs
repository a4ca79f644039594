//! The hydrodynamic database (docs/MODEL.md §4) and the loading conditions kept beside it.
//!
//! # Conventions (fixed for the whole file format, version [`DB_FORMAT_VERSION`])
//!
//! - **Axes**: the plant's body axes, x forward, y starboard, z down (docs/MODEL.md §1). Readers of
//!   data in other axes (WAMIT: z up, y to port) convert once, on import.
//! - **Reference point**: every matrix and vector is about the database's reference point
//!   `reference` (for WAMIT data: WAMIT's body origin). Loading conditions give the CoG relative
//!   to that point, in the same axes; the plant moves everything to the CoG itself.
//! - **Units**: SI, dimensional. Added mass in kg, kg·m, kg·m²; damping in N·s/m, N·s, N·m·s;
//!   stiffness in N/m, N, N·m/rad; excitation in N or N·m per metre of wave amplitude; mean
//!   drift in N or N·m per square metre of wave amplitude. Frequencies in rad/s, headings in
//!   rad.
//! - **Complex amplitudes**: time dependence `e^{+iωt}`, i.e. a force `F(t) = Re{X e^{iωt}} a`
//!   for a wave `η(t) = Re{a e^{iωt}}` at the reference point (WAMIT's phase-lead convention).
//!   Stored as `[re, im]` pairs.
//! - **Wave heading β**: the direction in which the waves propagate, relative to the body x
//!   axis, measured as WAMIT does (counter-clockwise seen from above in WAMIT's z-up axes, so
//!   β = 90° propagates towards port). In the plant's body axes the propagation unit vector is
//!   `(cos β, −sin β)`. 0° following sea, 90° beam sea, 180° head sea.
//! - **Hydrostatics**: `hydrostatic_buoyancy` holds only the buoyancy (water-plane and
//!   displaced-volume) part of the restoring matrix, about the reference point. The
//!   gravitational part depends on the loading condition and is added by
//!   [`LoadingCondition::gravity_stiffness`]: with WAMIT's formulas (z up) `ΔC44 = ΔC55 = −m g z_G`,
//!   `ΔC46 = m g x_G`, `ΔC56 = m g y_G`, rotated into body axes.
//! - **Mean drift** depends on the motions, so it belongs to a loading condition
//!   ([`LoadingCondition::mean_drift`]); radiation and diffraction are shared.

use crate::error::{PlantError, Result};
use nalgebra::{Complex, Matrix3, Matrix6, Vector3};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Format tag written into every database file.
pub const DB_FORMAT_NAME: &str = "dp-hil-hydrodb";
/// Version of the database file format this crate reads and writes.
pub const DB_FORMAT_VERSION: u32 = 1;

/// A 6×6 matrix as stored (row-major, `m[i][j]`).
pub type Mat6 = [[f64; 6]; 6];
/// A complex 6-vector as stored: `v[i] = [re, im]`.
pub type CVec6 = [[f64; 2]; 6];

/// The database's reference point, described for humans and for placing loading conditions.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReferencePoint {
    /// Free text (e.g. "WAMIT body origin, on the still-water plane at midships").
    pub description: String,
    /// Distance of the reference point forward of the stern (m), if known. Needed to place a
    /// loading condition given as "LCG from stern".
    pub x_from_stern_m: Option<f64>,
    /// Height of the reference point above the still-water level (m). Needed to place a loading
    /// condition given as "VCG above still water level".
    pub z_above_swl_m: f64,
}

/// Mean drift coefficients of one loading condition.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MeanDrift {
    /// Frequencies (rad/s), ascending.
    pub omega_rad_s: Vec<f64>,
    /// Headings (rad), ascending, same convention as the database's.
    pub headings_rad: Vec<f64>,
    /// `d[f][h][i]`: mean force/moment in DOF i, per square metre of wave amplitude
    /// (N/m², N·m/m²), body axes, about the reference point.
    pub coefficients: Vec<Vec<[f64; 6]>>,
    /// Which DOFs the source actually provided (e.g. WAMIT .8 gives surge, sway, yaw only).
    pub available: [bool; 6],
    /// Where the data came from (file name, method).
    pub source: String,
}

/// Full difference-frequency QTF for unidirectional seas (one heading per pair).
///
/// Convention (WAMIT's `.12d`, see [`crate::hydro::wamit::read_12d`]): for the wave
/// `η = Re Σ_j A_j e^{iω_j t}` at the reference point, the slow-drift load is
/// `F(t) = Re Σ_j Σ_k A_j Ā_k T_jk e^{i(ω_j − ω_k) t}`; `T_kk` is the mean drift coefficient.
/// The time domain uses it as described in [`crate::env::waves`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Qtf {
    /// Frequencies (rad/s), ascending.
    pub omega_rad_s: Vec<f64>,
    /// Headings (rad), ascending.
    pub headings_rad: Vec<f64>,
    /// `t[h][j][k][i]`: complex difference-frequency QTF of DOF i for the pair (ω_j, ω_k), in
    /// N/m² (N·m/m²), body axes, about the reference point. Hermitian in (j, k).
    pub values: Vec<Vec<Vec<CVec6>>>,
}

impl Qtf {
    /// The QTF of Newman's approximation `T_jk = ½(D_j + D_k)` (real, rank 2 per DOF) on the
    /// frequencies and headings of a mean drift table: the same slow drift as the Newman path.
    pub fn newman(md: &MeanDrift) -> Qtf {
        let values = (0..md.headings_rad.len())
            .map(|h| {
                (0..md.omega_rad_s.len())
                    .map(|j| {
                        (0..md.omega_rad_s.len())
                            .map(|k| {
                                core::array::from_fn(|d| {
                                    let dj = md.coefficients[j][h][d];
                                    let dk = md.coefficients[k][h][d];
                                    [0.5 * (dj + dk), 0.0]
                                })
                            })
                            .collect()
                    })
                    .collect()
            })
            .collect();
        Qtf { omega_rad_s: md.omega_rad_s.clone(), headings_rad: md.headings_rad.clone(), values }
    }
}

/// A loading condition: mass properties and the external (non-potential-flow) matrices.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LoadingCondition {
    /// Name (e.g. "bow-entry").
    pub name: String,
    /// Mass (kg).
    pub mass_kg: f64,
    /// CoG relative to the reference point, body axes (m).
    pub cog_m: [f64; 3],
    /// Inertia tensor about the CoG, body axes (kg·m²).
    pub inertia_cog_kgm2: [[f64; 3]; 3],
    /// Extra linear damping about the reference point, body axes (e.g. WAMIT .frc external
    /// damping: roll damping correction). SI units of a 6×6 damping matrix.
    pub external_damping: Mat6,
    /// Extra linear stiffness about the reference point, body axes (e.g. moorings).
    pub external_stiffness: Mat6,
    /// Mean drift for this loading condition, if computed.
    pub mean_drift: Option<MeanDrift>,
    /// The 6×6 rigid-body mass matrix about the reference point exactly as the source gave it
    /// (e.g. a WAMIT .frc), used by the frequency-domain solver so that it reproduces the
    /// source's own RAO. `None`: built from mass, CoG and inertia. The time-domain plant always
    /// uses the consistent rigid body (mass, CoG, inertia).
    #[serde(default)]
    pub mass_matrix_as_given: Option<Mat6>,
    /// Where these mass properties came from.
    pub source: String,
}

/// The hydrodynamic database.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HydroDatabase {
    /// Always [`DB_FORMAT_NAME`].
    pub format: String,
    /// Always [`DB_FORMAT_VERSION`].
    pub version: u32,
    /// Vessel name.
    pub name: String,
    /// Provenance (solver, files, date).
    pub source: String,
    /// Water density used (kg/m³).
    pub rho_kg_m3: f64,
    /// Gravity used (m/s²).
    pub g_mps2: f64,
    /// Water depth (m); `None` for infinite depth.
    pub water_depth_m: Option<f64>,
    /// Displaced volume (m³) at the draft of the database.
    pub displaced_volume_m3: f64,
    /// Reference point of all data.
    pub reference: ReferencePoint,
    /// Frequencies (rad/s), strictly ascending, finite and positive.
    pub omega_rad_s: Vec<f64>,
    /// A(ω) per frequency.
    pub added_mass: Vec<Mat6>,
    /// B(ω) per frequency.
    pub damping: Vec<Mat6>,
    /// A∞.
    pub added_mass_inf: Mat6,
    /// A(0), if the source had it.
    pub added_mass_zero: Option<Mat6>,
    /// Buoyancy part of the restoring matrix (see module docs).
    pub hydrostatic_buoyancy: Mat6,
    /// Headings (rad), strictly ascending.
    pub headings_rad: Vec<f64>,
    /// `excitation[f][h]`: complex excitation per metre of wave amplitude.
    pub excitation: Vec<Vec<CVec6>>,
    /// Full QTF, when available.
    pub qtf: Option<Qtf>,
    /// Loading conditions (at least one).
    pub loading_conditions: Vec<LoadingCondition>,
}

/// Convert a stored 6×6 matrix to nalgebra.
pub fn to_m6(m: &Mat6) -> Matrix6<f64> {
    Matrix6::from_fn(|i, j| m[i][j])
}

/// Convert an nalgebra 6×6 to the stored form.
pub fn from_m6(m: &Matrix6<f64>) -> Mat6 {
    let mut o = [[0.0; 6]; 6];
    for (i, row) in o.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            *v = m[(i, j)];
        }
    }
    o
}

/// Stored complex vector to nalgebra complex values.
pub fn to_c6(v: &CVec6) -> [Complex<f64>; 6] {
    let mut o = [Complex::new(0.0, 0.0); 6];
    for (k, c) in o.iter_mut().enumerate() {
        *c = Complex::new(v[k][0], v[k][1]);
    }
    o
}

/// Skew matrix `S(r)` with `S(r) w = r × w`.
pub fn skew(r: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -r.z, r.y, r.z, 0.0, -r.x, -r.y, r.x, 0.0)
}

/// Velocity transform from a point P to a point O: `ν_O = H ν_P` where `r` is P's position
/// relative to O. Forces transform as `τ_P = Hᵀ τ_O`, matrices as `A_P = Hᵀ A_O H`.
pub fn point_transform(r_p_from_o: &Vector3<f64>) -> Matrix6<f64> {
    // v_O = v_P + ω × (r_O − r_P) = v_P + r × ω = v_P + S(r) ω
    let mut h = Matrix6::identity();
    let s = skew(r_p_from_o);
    h.fixed_view_mut::<3, 3>(0, 3).copy_from(&s);
    h
}

impl LoadingCondition {
    /// Loading condition from the paper's kind of data (docs/MODEL.md §2): displacement, LCG from
    /// stern, VCG above still-water level, radii of gyration about the CoG. The CoG is placed
    /// on the centre line. `reference` locates the database's reference point.
    pub fn from_paper(
        name: &str,
        displacement_t: f64,
        lcg_from_stern_m: f64,
        vcg_above_swl_m: f64,
        radii_of_gyration_m: [f64; 3],
        reference: &ReferencePoint,
    ) -> Result<Self> {
        let x_ref = reference.x_from_stern_m.ok_or_else(|| {
            PlantError::invalid(
                "the database's reference point has no x_from_stern_m, so an LCG from the stern \
                 cannot be placed",
            )
        })?;
        let m = displacement_t * 1000.0;
        let [rxx, ryy, rzz] = radii_of_gyration_m;
        let lc = LoadingCondition {
            name: name.to_string(),
            mass_kg: m,
            // body z is down: a CoG above the reference point has negative z
            cog_m: [lcg_from_stern_m - x_ref, 0.0, -(vcg_above_swl_m - reference.z_above_swl_m)],
            inertia_cog_kgm2: [
                [m * rxx * rxx, 0.0, 0.0],
                [0.0, m * ryy * ryy, 0.0],
                [0.0, 0.0, m * rzz * rzz],
            ],
            external_damping: [[0.0; 6]; 6],
            external_stiffness: [[0.0; 6]; 6],
            mean_drift: None,
            mass_matrix_as_given: None,
            source: format!(
                "paper-style data: displacement {displacement_t} t, LCG {lcg_from_stern_m} m from \
                 stern, VCG {vcg_above_swl_m} m above SWL, radii {rxx}/{ryy}/{rzz} m"
            ),
        };
        lc.validate()?;
        Ok(lc)
    }

    /// The paper's standby / bow-entry condition (docs/MODEL.md §2, paper Table 3).
    pub fn paper_bow_entry(reference: &ReferencePoint) -> Result<Self> {
        Self::from_paper("bow-entry", 52_507.0, 86.422, 8.560, [26.91, 48.10, 45.96], reference)
    }

    /// The paper's stern-entry condition (docs/MODEL.md §2, paper Table 5).
    pub fn paper_stern_entry(reference: &ReferencePoint) -> Result<Self> {
        Self::from_paper(
            "stern-entry",
            52_507.0,
            86.410,
            2.875,
            [22.822, 56.645, 55.200],
            reference,
        )
    }

    /// CoG as a vector (m, body axes, relative to the reference point).
    pub fn cog(&self) -> Vector3<f64> {
        Vector3::new(self.cog_m[0], self.cog_m[1], self.cog_m[2])
    }

    /// Rigid-body mass matrix about the CoG (body axes).
    pub fn mass_matrix_cog(&self) -> Matrix6<f64> {
        let mut m = Matrix6::zeros();
        for i in 0..3 {
            m[(i, i)] = self.mass_kg;
            for j in 0..3 {
                m[(3 + i, 3 + j)] = self.inertia_cog_kgm2[i][j];
            }
        }
        m
    }

    /// Rigid-body mass matrix about the database's reference point: `Hᵀ M_G H` with the point
    /// transform from the CoG (so it has the `m S(r_G)` couplings and the parallel-axis terms).
    pub fn rigid_body_mass_ref(&self) -> Matrix6<f64> {
        // ν_G = H ν_O with r = O relative to G = −r_G
        let h = point_transform(&(-self.cog()));
        h.transpose() * self.mass_matrix_cog() * h
    }

    /// Mass matrix about the reference point used by the frequency-domain solver:
    /// [`LoadingCondition::mass_matrix_as_given`] if present, else
    /// [`LoadingCondition::rigid_body_mass_ref`].
    pub fn mass_matrix_ref(&self) -> Matrix6<f64> {
        match &self.mass_matrix_as_given {
            Some(m) => to_m6(m),
            None => self.rigid_body_mass_ref(),
        }
    }

    /// Gravitational part of the restoring matrix about the reference point, body axes, for
    /// gravity `g_mps2` (WAMIT's formulas, see module docs).
    pub fn gravity_stiffness(&self, g_mps2: f64) -> Matrix6<f64> {
        let mg = self.mass_kg * g_mps2;
        // In WAMIT (z up, y port) axes: x_w = x, y_w = −y, z_w = −z.
        let (xw, yw, zw) = (self.cog_m[0], -self.cog_m[1], -self.cog_m[2]);
        let mut cw = Matrix6::zeros();
        cw[(3, 3)] = -mg * zw;
        cw[(4, 4)] = -mg * zw;
        cw[(3, 5)] = mg * xw;
        cw[(4, 5)] = mg * yw;
        let t = crate::hydro::wamit::axes_flip();
        t * cw * t
    }

    /// Check that every number is finite and the mass properties are physical.
    pub fn validate(&self) -> Result<()> {
        let what = |m: &str| PlantError::invalid(format!("loading condition '{}': {m}", self.name));
        if !(self.mass_kg.is_finite() && self.mass_kg > 0.0) {
            return Err(what("mass must be finite and positive"));
        }
        if self.cog_m.iter().any(|v| !v.is_finite()) {
            return Err(what("CoG is not finite"));
        }
        let i = Matrix3::from_fn(|r, c| self.inertia_cog_kgm2[r][c]);
        if i.iter().any(|v| !v.is_finite()) {
            return Err(what("inertia is not finite"));
        }
        if (i - i.transpose()).abs().max() > 1e-6 * i.abs().max() {
            return Err(what("inertia tensor is not symmetric"));
        }
        if i.symmetric_eigenvalues().iter().any(|&e| e <= 0.0) {
            return Err(what("inertia tensor is not positive definite"));
        }
        let given = self.mass_matrix_as_given.unwrap_or([[0.0; 6]; 6]);
        for (n, m) in [
            ("external damping", &self.external_damping),
            ("stiffness", &self.external_stiffness),
            ("mass matrix as given", &given),
        ] {
            if m.iter().flatten().any(|v| !v.is_finite()) {
                return Err(what(&format!("{n} is not finite")));
            }
        }
        if let Some(d) = &self.mean_drift {
            if d.coefficients.len() != d.omega_rad_s.len()
                || d.coefficients.iter().any(|r| r.len() != d.headings_rad.len())
            {
                return Err(what("mean drift table shape does not match its frequencies/headings"));
            }
            if d.coefficients.iter().flatten().flatten().any(|v| !v.is_finite())
                || d.omega_rad_s.iter().chain(&d.headings_rad).any(|v| !v.is_finite())
            {
                return Err(what("mean drift contains a non-finite value"));
            }
            strictly_ascending(&d.omega_rad_s, "mean drift frequencies").map_err(|e| what(&e))?;
            strictly_ascending(&d.headings_rad, "mean drift headings").map_err(|e| what(&e))?;
        }
        Ok(())
    }
}

fn strictly_ascending(v: &[f64], what: &str) -> std::result::Result<(), String> {
    if v.is_empty() {
        return Err(format!("{what}: empty"));
    }
    if v.windows(2).any(|w| w[1] <= w[0]) {
        return Err(format!("{what}: not strictly ascending"));
    }
    Ok(())
}

impl HydroDatabase {
    /// Check shapes, ordering and finiteness of everything. Called by [`HydroDatabase::load`]
    /// and by every importer.
    pub fn validate(&self) -> Result<()> {
        let bad = |m: String| PlantError::invalid(format!("database '{}': {m}", self.name));
        if self.format != DB_FORMAT_NAME {
            return Err(bad(format!(
                "format tag is '{}', expected '{DB_FORMAT_NAME}'",
                self.format
            )));
        }
        if self.version != DB_FORMAT_VERSION {
            return Err(bad(format!(
                "format version {} is not supported (this build reads {DB_FORMAT_VERSION})",
                self.version
            )));
        }
        for (n, v) in [("rho_kg_m3", self.rho_kg_m3), ("g_mps2", self.g_mps2)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(bad(format!("{n} = {v} must be finite and positive")));
            }
        }
        if !self.displaced_volume_m3.is_finite() {
            return Err(bad("displaced volume is not finite".into()));
        }
        strictly_ascending(&self.omega_rad_s, "frequencies").map_err(&bad)?;
        strictly_ascending(&self.headings_rad, "headings").map_err(&bad)?;
        if self.omega_rad_s.iter().any(|w| !(w.is_finite() && *w > 0.0)) {
            return Err(bad("frequencies must be finite and positive".into()));
        }
        if self.headings_rad.iter().any(|b| !b.is_finite()) {
            return Err(bad("headings must be finite".into()));
        }
        let nf = self.omega_rad_s.len();
        if self.added_mass.len() != nf || self.damping.len() != nf || self.excitation.len() != nf {
            return Err(bad(format!(
                "{nf} frequencies but {} added-mass, {} damping and {} excitation entries",
                self.added_mass.len(),
                self.damping.len(),
                self.excitation.len()
            )));
        }
        for (f, row) in self.excitation.iter().enumerate() {
            if row.len() != self.headings_rad.len() {
                return Err(bad(format!(
                    "excitation at frequency index {f} has {} headings, expected {}",
                    row.len(),
                    self.headings_rad.len()
                )));
            }
        }
        let finite6 = |m: &Mat6| m.iter().flatten().all(|v| v.is_finite());
        for (f, (a, b)) in self.added_mass.iter().zip(&self.damping).enumerate() {
            if !finite6(a) || !finite6(b) {
                return Err(bad(format!(
                    "non-finite added mass or damping at ω = {} rad/s",
                    self.omega_rad_s[f]
                )));
            }
        }
        if !finite6(&self.added_mass_inf) || !finite6(&self.hydrostatic_buoyancy) {
            return Err(bad("non-finite A∞ or hydrostatics".into()));
        }
        if let Some(a0) = &self.added_mass_zero
            && !finite6(a0)
        {
            return Err(bad("non-finite A(0)".into()));
        }
        if self.excitation.iter().flatten().flatten().flatten().any(|v| !v.is_finite()) {
            return Err(bad("non-finite excitation".into()));
        }
        if let Some(q) = &self.qtf {
            let n = q.omega_rad_s.len();
            strictly_ascending(&q.omega_rad_s, "QTF frequencies").map_err(&bad)?;
            if q.values.len() != q.headings_rad.len()
                || q.values.iter().any(|h| h.len() != n || h.iter().any(|r| r.len() != n))
            {
                return Err(bad("QTF table shape does not match its frequencies/headings".into()));
            }
            if q.values.iter().flatten().flatten().flatten().flatten().any(|v| !v.is_finite()) {
                return Err(bad("non-finite QTF value".into()));
            }
        }
        if self.loading_conditions.is_empty() {
            return Err(bad("no loading condition".into()));
        }
        for lc in &self.loading_conditions {
            lc.validate()?;
        }
        Ok(())
    }

    /// Load a database file (JSON, format [`DB_FORMAT_NAME`] version [`DB_FORMAT_VERSION`]).
    /// Errors name the file and, for syntax errors, the line. NaN cannot be written in JSON;
    /// a `null` where a number belongs is reported with its line.
    pub fn load(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|e| PlantError::io(path, &e))?;
        Self::from_json_str(&text, path)
    }

    /// Parse the JSON text of a database (`path` is only used in error messages).
    pub fn from_json_str(text: &str, path: &Path) -> Result<Self> {
        let db: HydroDatabase = serde_json::from_str(text).map_err(|e| {
            let line = if e.line() > 0 { Some(e.line()) } else { None };
            PlantError::parse(path, line, format!("database: {e}"))
        })?;
        db.validate().map_err(|e| PlantError::parse(path, None, e.to_string()))?;
        Ok(db)
    }

    /// Write the database as JSON (one number per entry, round-trips exactly).
    pub fn save(&self, path: &Path) -> Result<()> {
        self.validate()?;
        let text = serde_json::to_string(self)
            .map_err(|e| PlantError::invalid(format!("cannot serialise database: {e}")))?;
        std::fs::write(path, text).map_err(|e| PlantError::io(path, &e))
    }

    /// Find a loading condition by name.
    pub fn loading_condition(&self, name: &str) -> Result<&LoadingCondition> {
        self.loading_conditions.iter().find(|l| l.name == name).ok_or_else(|| {
            let names: Vec<&str> =
                self.loading_conditions.iter().map(|l| l.name.as_str()).collect();
            PlantError::invalid(format!(
                "no loading condition '{name}' in database '{}' (have: {})",
                self.name,
                names.join(", ")
            ))
        })
    }

    /// Full restoring matrix about the reference point for a loading condition: buoyancy part +
    /// gravity part (not including the condition's external stiffness).
    pub fn restoring(&self, lc: &LoadingCondition) -> Matrix6<f64> {
        to_m6(&self.hydrostatic_buoyancy) + lc.gravity_stiffness(self.g_mps2)
    }

    /// Excitation at frequency index `f` for an arbitrary heading `beta_rad`, linearly
    /// interpolated between the database's headings (see [`heading_weights`]).
    pub fn excitation_at(&self, f: usize, beta_rad: f64) -> [Complex<f64>; 6] {
        let (i0, i1, w, mirror) = heading_weights(&self.headings_rad, beta_rad);
        let a = to_c6(&self.excitation[f][i0]);
        let b = to_c6(&self.excitation[f][i1]);
        let mut o = [Complex::new(0.0, 0.0); 6];
        for k in 0..6 {
            o[k] = a[k] * (1.0 - w) + b[k] * w;
            if mirror && MIRROR_SIGN[k] < 0.0 {
                o[k] = -o[k];
            }
        }
        o
    }
}

/// Signs of the DOFs under the port–starboard mirror (y → −y): sway, roll and yaw change sign.
pub const MIRROR_SIGN: [f64; 6] = [1.0, -1.0, 1.0, -1.0, 1.0, -1.0];

/// Wrap an angle to (−π, π].
pub fn wrap_pi(a: f64) -> f64 {
    let two_pi = 2.0 * std::f64::consts::PI;
    let mut x = a.rem_euclid(two_pi);
    if x > std::f64::consts::PI {
        x -= two_pi;
    }
    x
}

/// Interpolation of a heading-indexed table at `beta_rad`: returns `(i0, i1, w, mirror)`, the
/// value being `(1−w) t[i0] + w t[i1]`, with the port–starboard mirror applied when `mirror`.
/// Tables covering a full circle (span ≥ 345°) wrap; tables covering only 0..180° use the hull's
/// port–starboard symmetry for negative headings (an assumption valid for symmetric hulls);
/// headings outside the table are clamped to its end.
pub fn heading_weights(headings: &[f64], beta_rad: f64) -> (usize, usize, f64, bool) {
    let n = headings.len();
    if n <= 1 {
        return (0, 0, 0.0, false);
    }
    let first = headings[0];
    let last = headings[n - 1];
    let span = last - first;
    let pi = std::f64::consts::PI;
    let mut b = wrap_pi(beta_rad);
    let mut mirror = false;
    if span >= 345f64.to_radians() {
        // full circle: bring b into [first, first + 2π)
        b = first + (b - first).rem_euclid(2.0 * pi);
        if b > last {
            // between last and first + 2π
            let gap = first + 2.0 * pi - last;
            let w = (b - last) / gap;
            return (n - 1, 0, w, false);
        }
    } else if first >= -1e-9 && b < 0.0 {
        b = -b;
        mirror = true;
    }
    if b <= first {
        return (0, 0, 0.0, mirror);
    }
    if b >= last {
        return (n - 1, n - 1, 0.0, mirror);
    }
    let mut i = 0;
    while i + 1 < n && headings[i + 1] < b {
        i += 1;
    }
    let w = (b - headings[i]) / (headings[i + 1] - headings[i]);
    (i, i + 1, w, mirror)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn heading_interpolation_mirror_and_clamp() {
        let h: Vec<f64> = (0..=18).map(|k| (10.0 * k as f64).to_radians()).collect();
        let (i0, i1, w, m) = heading_weights(&h, 45f64.to_radians());
        assert_eq!((i0, i1, m), (4, 5, false));
        assert!((w - 0.5).abs() < 1e-12);
        let (i0, i1, w, m) = heading_weights(&h, -90f64.to_radians());
        assert!(m);
        assert!((i0 == 9 && w.abs() < 1e-9) || (i1 == 9 && (w - 1.0).abs() < 1e-9));
        let full: Vec<f64> = (0..24).map(|k| (15.0 * k as f64).to_radians()).collect();
        let (i0, i1, w, m) = heading_weights(&full, -7.5f64.to_radians());
        assert_eq!((i0, i1, m), (23, 0, false));
        assert!((w - 0.5).abs() < 1e-9);
    }

    #[test]
    fn mass_matrix_about_reference_has_cog_couplings() {
        // WAMIT's tanker .frc: m = 94620210, CoG (3.93, 0, 2.5) z up → body (3.93, 0, −2.5)
        let m = 94_620_210.0;
        let lc = LoadingCondition {
            name: "t".into(),
            mass_kg: m,
            cog_m: [3.93, 0.0, -2.5],
            inertia_cog_kgm2: [[1e10, 0.0, 0.0], [0.0, 1e11, 0.0], [0.0, 0.0, 1e11]],
            external_damping: [[0.0; 6]; 6],
            external_stiffness: [[0.0; 6]; 6],
            mean_drift: None,
            mass_matrix_as_given: None,
            source: String::new(),
        };
        let mo = lc.mass_matrix_ref();
        // Body axes: M15 = m z_G (z down) = −m·2.5; WAMIT's +236550525 flips sign with T.
        assert!((mo[(0, 4)] - m * -2.5).abs() < 1.0);
        assert!((mo[(2, 4)] - (-m * 3.93)).abs() < 1.0);
        assert!((mo[(3, 3)] - (1e10 + m * 2.5 * 2.5)).abs() < 10.0);
    }
}
