//! Reader of WAMIT output files into a [`HydroDatabase`].
//!
//! Files and columns (WAMIT v6 user manual, chapter 4; notes in `shared/data/README.md`):
//!
//! | file | columns | meaning |
//! |---|---|---|
//! | `.1` | PER I J Ā \[B̄\] | added mass and damping; PER = −1 is ω = 0, PER = 0 is ω = ∞ |
//! | `.3` | PER β I \|X̄\| phase Re Im | diffraction excitation per unit wave amplitude |
//! | `.4` | PER β I \|ξ̄\| phase Re Im | motion RAO (used here only as a reference answer) |
//! | `.hst` | I J C̄ | hydrostatic + gravitational restoring |
//! | `.frc` | alternative form 2 (IALTFRC = 2) | title, IOPTN, RHO, XCG YCG ZCG, then flag + 6×6 for mass, external damping, external stiffness |
//! | `.8`, `.9` | PER β1 β2 I \|F̄\| phase Re Im | mean drift by momentum (.8) or pressure integration (.9) |
//! | `.12d` | PER_j PER_k β1 β2 I \|T̄\| phase Re Im | difference-frequency QTF |
//!
//! Non-dimensional forms with the length scale L (ULEN): Ā = A/(ρL^k), B̄ = B/(ρωL^k),
//! C̄ = C/(ρgL^k), X̄ = X/(ρgAL^m), ξ̄ = ξ/(A/L^n), F̄ = F/(ρgA²L^m), with k, m, n counting
//! rotational indices. Periods are in seconds (IPERIO = 1, the only input form supported).
//! WAMIT's axes are x forward, y to port, z up, about the body origin; everything is rotated
//! into the plant's body axes (x forward, y starboard, z down) with `T = diag(1,−1,−1,1,−1,−1)`,
//! about the same origin. Rows of `.9` with a negative mode index (WAMIT's alternative
//! evaluation of the moments) are skipped, as are pairs with β1 ≠ β2.

use crate::error::{PlantError, Result};
use crate::hydro::database::{
    CVec6, DB_FORMAT_NAME, DB_FORMAT_VERSION, HydroDatabase, LoadingCondition, MeanDrift, Qtf,
    ReferencePoint, from_m6,
};
use nalgebra::{Complex, Matrix3, Matrix6, Vector3};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// `diag(1, −1, −1, 1, −1, −1)`: WAMIT axes (z up, y port) ↔ body axes (z down, y starboard).
pub fn axes_flip() -> Matrix6<f64> {
    Matrix6::from_diagonal(&nalgebra::Vector6::new(1.0, -1.0, -1.0, 1.0, -1.0, -1.0))
}

/// Sign of DOF `i` under [`axes_flip`].
pub const FLIP: [f64; 6] = [1.0, -1.0, -1.0, 1.0, -1.0, -1.0];

/// Physical constants WAMIT does not write into its output files.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WamitConstants {
    /// Water density (kg/m³). WAMIT writes it into the `.frc`; this value is used only when no
    /// `.frc` is read.
    pub rho_kg_m3: f64,
    /// Gravity of the WAMIT run (m/s²): 9.80665 for the MSS tanker, 9.81 for the semisub.
    pub g_mps2: f64,
    /// WAMIT's length scale ULEN (m).
    pub ulen_m: f64,
}

impl Default for WamitConstants {
    fn default() -> Self {
        WamitConstants { rho_kg_m3: 1025.0, g_mps2: 9.80665, ulen_m: 1.0 }
    }
}

/// One tokenised data line.
struct Line {
    no: usize,
    vals: Vec<f64>,
}

fn parse_num(tok: &str) -> Option<f64> {
    // Fortran may write 1.0D+03
    let t = tok.replace(['D', 'd'], "E");
    t.parse::<f64>().ok()
}

fn read_text(path: &Path) -> Result<String> {
    std::fs::read_to_string(path).map_err(|e| PlantError::io(path, &e))
}

/// Numeric lines of a file; `skip` leading lines are not parsed (titles). Every token must be a
/// finite number.
fn numeric_lines(path: &Path, text: &str, skip: usize) -> Result<Vec<Line>> {
    let mut out = Vec::new();
    for (i, l) in text.lines().enumerate() {
        if i < skip || l.trim().is_empty() {
            continue;
        }
        let mut vals = Vec::new();
        for tok in l.split_whitespace() {
            match parse_num(tok) {
                Some(v) if v.is_finite() => vals.push(v),
                Some(_) => {
                    return Err(PlantError::parse(
                        path,
                        Some(i + 1),
                        format!("non-finite number '{tok}'"),
                    ));
                }
                None => {
                    return Err(PlantError::parse(
                        path,
                        Some(i + 1),
                        format!("'{tok}' is not a number"),
                    ));
                }
            }
        }
        out.push(Line { no: i + 1, vals });
    }
    Ok(out)
}

fn need(path: &Path, l: &Line, n: usize, what: &str) -> Result<()> {
    if l.vals.len() < n {
        return Err(PlantError::parse(
            path,
            Some(l.no),
            format!(
                "{what}: expected at least {n} numbers, found {} (truncated line?)",
                l.vals.len()
            ),
        ));
    }
    Ok(())
}

fn mode_index(path: &Path, l: &Line, v: f64) -> Result<usize> {
    if v.fract() != 0.0 || !(1.0..=6.0).contains(&v) {
        return Err(PlantError::parse(path, Some(l.no), format!("mode index {v} is not in 1..6")));
    }
    Ok(v as usize - 1)
}

/// Number of rotational indices among `idx`.
fn nrot(idx: &[usize]) -> i32 {
    idx.iter().filter(|&&i| i >= 3).count() as i32
}

/// Key for matching periods between files: periods are written with 7 significant digits.
fn period_key(p: f64) -> i64 {
    (p * 1e6).round() as i64
}

/// Content of a `.1` file, dimensional, in WAMIT axes.
#[derive(Debug, Clone)]
pub struct RadiationFile {
    /// Periods (s) of the finite frequencies, in file order of first appearance.
    pub periods_s: Vec<f64>,
    /// A per period (WAMIT axes).
    pub added_mass: Vec<Matrix6<f64>>,
    /// B per period (WAMIT axes).
    pub damping: Vec<Matrix6<f64>>,
    /// A at ω = ∞ (PER = 0).
    pub added_mass_inf: Option<Matrix6<f64>>,
    /// A at ω = 0 (PER = −1).
    pub added_mass_zero: Option<Matrix6<f64>>,
}

/// Read a `.1` file (added mass and damping).
pub fn read_1(path: &Path, k: &WamitConstants) -> Result<RadiationFile> {
    let text = read_text(path)?;
    let lines = numeric_lines(path, &text, 0)?;
    if lines.is_empty() {
        return Err(PlantError::parse(path, None, "no data lines"));
    }
    let mut order: Vec<i64> = Vec::new();
    let mut per: BTreeMap<i64, (f64, Matrix6<f64>, Matrix6<f64>)> = BTreeMap::new();
    let mut a_inf: Option<Matrix6<f64>> = None;
    let mut a_zero: Option<Matrix6<f64>> = None;
    for l in &lines {
        need(path, l, 4, ".1 line (PER I J A [B])")?;
        let p = l.vals[0];
        let i = mode_index(path, l, l.vals[1])?;
        let j = mode_index(path, l, l.vals[2])?;
        let scale = k.rho_kg_m3 * k.ulen_m.powi(3 + nrot(&[i, j]));
        let a = l.vals[3] * scale;
        if p == 0.0 {
            a_inf.get_or_insert_with(Matrix6::zeros)[(i, j)] = a;
        } else if p == -1.0 {
            a_zero.get_or_insert_with(Matrix6::zeros)[(i, j)] = a;
        } else if p > 0.0 {
            need(path, l, 5, ".1 line at a finite period (PER I J A B)")?;
            let w = 2.0 * std::f64::consts::PI / p;
            let key = period_key(p);
            let e = per.entry(key).or_insert_with(|| {
                order.push(key);
                (p, Matrix6::zeros(), Matrix6::zeros())
            });
            e.1[(i, j)] = a;
            e.2[(i, j)] = l.vals[4] * scale * w;
        } else {
            return Err(PlantError::parse(path, Some(l.no), format!("period {p} is negative")));
        }
    }
    let mut rf = RadiationFile {
        periods_s: Vec::new(),
        added_mass: Vec::new(),
        damping: Vec::new(),
        added_mass_inf: a_inf,
        added_mass_zero: a_zero,
    };
    for key in order {
        if let Some((p, a, b)) = per.remove(&key) {
            rf.periods_s.push(p);
            rf.added_mass.push(a);
            rf.damping.push(b);
        }
    }
    Ok(rf)
}

/// A table indexed by (period, heading) of complex 6-vectors (WAMIT axes), as in `.3` / `.4`.
#[derive(Debug, Clone)]
pub struct HeadingTable {
    /// Periods (s), file order of first appearance.
    pub periods_s: Vec<f64>,
    /// Headings (deg), ascending.
    pub headings_deg: Vec<f64>,
    /// `values[p][h][i]`, dimensional.
    pub values: Vec<Vec<[Complex<f64>; 6]>>,
}

/// Read a `.3`-shaped file (PER β I |X| phase Re Im). `scale(i)` turns the non-dimensional
/// value of DOF `i` into SI.
fn read_heading_table(path: &Path, scale: impl Fn(usize) -> f64) -> Result<HeadingTable> {
    let text = read_text(path)?;
    let lines = numeric_lines(path, &text, 0)?;
    if lines.is_empty() {
        return Err(PlantError::parse(path, None, "no data lines"));
    }
    let mut porder: Vec<i64> = Vec::new();
    let mut pval: BTreeMap<i64, f64> = BTreeMap::new();
    let mut heads: BTreeMap<i64, f64> = BTreeMap::new();
    let mut entries: BTreeMap<(i64, i64), ([Complex<f64>; 6], [bool; 6], usize)> = BTreeMap::new();
    for l in &lines {
        need(path, l, 7, "line (PER BETA I MOD PHASE RE IM)")?;
        let p = l.vals[0];
        if p <= 0.0 {
            return Err(PlantError::parse(
                path,
                Some(l.no),
                format!("period {p} must be positive"),
            ));
        }
        let b = l.vals[1];
        let i = mode_index(path, l, l.vals[2])?;
        let pk = period_key(p);
        if let std::collections::btree_map::Entry::Vacant(e) = pval.entry(pk) {
            porder.push(pk);
            e.insert(p);
        }
        let bk = period_key(b);
        heads.insert(bk, b);
        let e = entries.entry((pk, bk)).or_insert(([Complex::new(0.0, 0.0); 6], [false; 6], l.no));
        if e.1[i] {
            return Err(PlantError::parse(
                path,
                Some(l.no),
                format!("duplicate entry for period {p}, heading {b}, mode {}", i + 1),
            ));
        }
        e.0[i] = Complex::new(l.vals[5], l.vals[6]) * scale(i);
        e.1[i] = true;
    }
    let headings_deg: Vec<f64> = heads.values().copied().collect();
    let mut values = Vec::new();
    for pk in &porder {
        let mut row = Vec::new();
        for bk in heads.keys() {
            match entries.get(&(*pk, *bk)) {
                // WAMIT omits modes that are zero by symmetry in some runs: absent modes are 0.
                Some((v, _, _)) => row.push(*v),
                None => {
                    return Err(PlantError::parse(
                        path,
                        None,
                        format!(
                            "no entry for period {} s at heading {}° (the table must be a full grid; truncated file?)",
                            pval[pk], heads[bk]
                        ),
                    ));
                }
            }
        }
        values.push(row);
    }
    Ok(HeadingTable { periods_s: porder.iter().map(|k| pval[k]).collect(), headings_deg, values })
}

/// Read a `.3` file (excitation) into SI: N (N·m) per metre of amplitude, WAMIT axes.
pub fn read_3(path: &Path, k: &WamitConstants) -> Result<HeadingTable> {
    read_heading_table(path, |i| k.rho_kg_m3 * k.g_mps2 * k.ulen_m.powi(2 + nrot(&[i])))
}

/// Read a `.4` file (motion RAO) into SI: m/m and rad/m, WAMIT axes.
pub fn read_4(path: &Path, k: &WamitConstants) -> Result<HeadingTable> {
    read_heading_table(path, |i| k.ulen_m.powi(-nrot(&[i])))
}

/// Read a `.hst` file into SI (WAMIT axes, includes WAMIT's gravity part).
pub fn read_hst(path: &Path, k: &WamitConstants) -> Result<Matrix6<f64>> {
    let text = read_text(path)?;
    let lines = numeric_lines(path, &text, 0)?;
    if lines.is_empty() {
        return Err(PlantError::parse(path, None, "no data lines"));
    }
    let mut c = Matrix6::zeros();
    for l in &lines {
        need(path, l, 3, ".hst line (I J C)")?;
        let i = mode_index(path, l, l.vals[0])?;
        let j = mode_index(path, l, l.vals[1])?;
        c[(i, j)] = l.vals[2] * k.rho_kg_m3 * k.g_mps2 * k.ulen_m.powi(2 + nrot(&[i, j]));
    }
    Ok(c)
}

/// Content of an alternative-form-2 `.frc` file (WAMIT axes).
#[derive(Debug, Clone)]
pub struct FrcFile {
    /// Title line.
    pub title: String,
    /// Water density (kg/m³).
    pub rho_kg_m3: f64,
    /// XCG, YCG, ZCG (m, WAMIT axes).
    pub cog_wamit_m: Vector3<f64>,
    /// Inertia matrix about the WAMIT origin.
    pub mass: Matrix6<f64>,
    /// External damping.
    pub damping: Matrix6<f64>,
    /// External stiffness.
    pub stiffness: Matrix6<f64>,
}

/// Read a `.frc` file in WAMIT's alternative form 2.
pub fn read_frc(path: &Path) -> Result<FrcFile> {
    let text = read_text(path)?;
    let title = text.lines().next().unwrap_or("").trim().to_string();
    let lines = numeric_lines(path, &text, 1)?;
    let mut it = lines.iter();
    let mut next = |what: &str, n: usize| -> Result<&Line> {
        let l = it.next().ok_or_else(|| {
            PlantError::parse(
                path,
                Some(text.lines().count()),
                format!("file ends before the {what} (truncated?)"),
            )
        })?;
        need(path, l, n, what)?;
        Ok(l)
    };
    let _ioptn = next("IOPTN line", 1)?;
    let rho = next("RHO line", 1)?.vals[0];
    if rho <= 0.0 {
        return Err(PlantError::parse(path, None, format!("RHO = {rho} must be positive")));
    }
    let cg = next("XCG YCG ZCG line", 3)?;
    let cog = Vector3::new(cg.vals[0], cg.vals[1], cg.vals[2]);
    let mut mats = [Matrix6::zeros(); 3];
    for (m, name) in mats.iter_mut().zip(["mass", "external damping", "external stiffness"]) {
        let flag = next(&format!("{name} flag"), 1)?;
        match flag.vals[0] {
            0.0 => {}
            1.0 => {
                for r in 0..6 {
                    let row = next(&format!("{name} matrix row {}", r + 1), 6)?;
                    if row.vals.len() != 6 {
                        return Err(PlantError::parse(
                            path,
                            Some(row.no),
                            format!("{name} row has {} numbers, expected 6", row.vals.len()),
                        ));
                    }
                    for c in 0..6 {
                        m[(r, c)] = row.vals[c];
                    }
                }
            }
            v => {
                return Err(PlantError::parse(
                    path,
                    Some(flag.no),
                    format!("{name} flag {v}: only 0 or 1 (alternative form 2) is supported"),
                ));
            }
        }
    }
    Ok(FrcFile {
        title,
        rho_kg_m3: rho,
        cog_wamit_m: cog,
        mass: mats[0],
        damping: mats[1],
        stiffness: mats[2],
    })
}

/// Loading condition from a `.frc` file (converted to body axes; inertia moved to the CoG).
/// The 6×6 matrix is also kept verbatim ([`LoadingCondition::mass_matrix_as_given`]), since
/// WAMIT uses it as given even where its couplings disagree with XCG, YCG, ZCG (the MSS tanker
/// omits the sway–yaw term m x_G); the disagreement is noted in the condition's `source`.
pub fn loading_from_frc(name: &str, path: &Path, frc: &FrcFile) -> Result<LoadingCondition> {
    let m = frc.mass[(0, 0)];
    if m.is_nan() || m <= 0.0 {
        return Err(PlantError::parse(path, None, format!("mass M11 = {m} must be positive")));
    }
    for i in 0..3 {
        if (frc.mass[(i, i)] - m).abs() > 1e-6 * m {
            return Err(PlantError::parse(
                path,
                None,
                "mass matrix diagonal terms 11, 22, 33 differ",
            ));
        }
    }
    let t = axes_flip();
    let mb = t * frc.mass * t;
    let r = Vector3::new(frc.cog_wamit_m.x, -frc.cog_wamit_m.y, -frc.cog_wamit_m.z);
    // upper-right block of M about the origin is −m S(r_G)
    let expect = -crate::hydro::database::skew(&r) * m;
    let got = mb.fixed_view::<3, 3>(0, 3).into_owned();
    let tol = 1e-4 * m * (1.0 + r.norm());
    let consistent = (got - expect).abs().max() <= tol;
    let io: Matrix3<f64> = mb.fixed_view::<3, 3>(3, 3).into_owned();
    let ig = io - m * (Matrix3::identity() * r.norm_squared() - r * r.transpose());
    let mut inertia = [[0.0; 3]; 3];
    for a in 0..3 {
        for b in 0..3 {
            inertia[a][b] = ig[(a, b)];
        }
    }
    let lc = LoadingCondition {
        name: name.to_string(),
        mass_kg: m,
        cog_m: [r.x, r.y, r.z],
        inertia_cog_kgm2: inertia,
        external_damping: from_m6(&(t * frc.damping * t)),
        external_stiffness: from_m6(&(t * frc.stiffness * t)),
        mean_drift: None,
        mass_matrix_as_given: Some(from_m6(&mb)),
        source: format!(
            "WAMIT .frc {} ({}){}",
            path.display(),
            frc.title,
            if consistent {
                ""
            } else {
                "; NOTE: its mass matrix couplings differ from m S(r_G) for its XCG/YCG/ZCG, \
                 the matrix is kept verbatim for the frequency-domain RAO"
            }
        ),
    };
    lc.validate().map_err(|e| PlantError::parse(path, None, e.to_string()))?;
    Ok(lc)
}

/// Read a mean-drift file (`.8` momentum or `.9` pressure integration) into body axes.
pub fn read_drift(path: &Path, k: &WamitConstants) -> Result<MeanDrift> {
    let text = read_text(path)?;
    let lines = numeric_lines(path, &text, 0)?;
    if lines.is_empty() {
        return Err(PlantError::parse(path, None, "no data lines"));
    }
    let mut pval: BTreeMap<i64, f64> = BTreeMap::new();
    let mut heads: BTreeMap<i64, f64> = BTreeMap::new();
    let mut entries: BTreeMap<(i64, i64), [f64; 6]> = BTreeMap::new();
    let mut available = [false; 6];
    for l in &lines {
        need(path, l, 8, "mean drift line (PER BETA1 BETA2 I MOD PHASE RE IM)")?;
        let p = l.vals[0];
        if p <= 0.0 {
            return Err(PlantError::parse(
                path,
                Some(l.no),
                format!("period {p} must be positive"),
            ));
        }
        if l.vals[3] < 0.0 || l.vals[1] != l.vals[2] {
            continue;
        }
        let i = mode_index(path, l, l.vals[3])?;
        let pk = period_key(p);
        pval.insert(pk, p);
        let bk = period_key(l.vals[1]);
        heads.insert(bk, l.vals[1]);
        available[i] = true;
        let scale = k.rho_kg_m3 * k.g_mps2 * k.ulen_m.powi(1 + nrot(&[i]));
        // mean drift is real: the Re column (the phase is 0 or 180°)
        entries.entry((pk, bk)).or_insert([0.0; 6])[i] = l.vals[6] * scale * FLIP[i];
    }
    if pval.is_empty() {
        return Err(PlantError::parse(path, None, "no unidirectional (β1 = β2) drift entries"));
    }
    // ascending ω = descending period
    let mut pkeys: Vec<i64> = pval.keys().copied().collect();
    pkeys.reverse();
    let mut coefficients = Vec::new();
    for pk in &pkeys {
        let mut row = Vec::new();
        for bk in heads.keys() {
            let v = entries.get(&(*pk, *bk)).ok_or_else(|| {
                PlantError::parse(
                    path,
                    None,
                    format!("no drift entry for period {} s at heading {}°", pval[pk], heads[bk]),
                )
            })?;
            row.push(*v);
        }
        coefficients.push(row);
    }
    Ok(MeanDrift {
        omega_rad_s: pkeys.iter().map(|p| 2.0 * std::f64::consts::PI / pval[p]).collect(),
        headings_rad: heads.values().map(|b| b.to_radians()).collect(),
        coefficients,
        available,
        source: format!("WAMIT {}", path.display()),
    })
}

/// Read a `.12d` difference-frequency QTF file (unidirectional pairs only) into body axes.
///
/// WAMIT's definition (user manual, second-order module): for the bichromatic wave
/// `η = Re Σ_j A_j e^{iω_j t}`, the difference-frequency load is
/// `F(t) = Re Σ_j Σ_k A_j A_k* F⁻_jk e^{i(ω_j − ω_k) t}` with `F⁻_kj = conj(F⁻_jk)`; the file
/// gives `F̄⁻ = F⁻ / (ρ g L^m)` (m = 1 for forces, 2 for moments) in the `Re Im` columns, which
/// are what is read (the modulus and phase columns repeat them). Pairs missing from the file
/// are filled as the conjugate of the transposed pair.
pub fn read_12d(path: &Path, k: &WamitConstants) -> Result<Qtf> {
    let text = read_text(path)?;
    let lines = numeric_lines(path, &text, 0)?;
    if lines.is_empty() {
        return Err(PlantError::parse(path, None, "no data lines"));
    }
    let mut pval: BTreeMap<i64, f64> = BTreeMap::new();
    let mut heads: BTreeMap<i64, f64> = BTreeMap::new();
    let mut entries: BTreeMap<(i64, i64, i64), [Complex<f64>; 6]> = BTreeMap::new();
    for l in &lines {
        need(path, l, 9, ".12d line (PER1 PER2 BETA1 BETA2 I MOD PHASE RE IM)")?;
        let (p1, p2) = (l.vals[0], l.vals[1]);
        if p1 <= 0.0 || p2 <= 0.0 {
            return Err(PlantError::parse(path, Some(l.no), "periods must be positive"));
        }
        if l.vals[2] != l.vals[3] || l.vals[4] < 0.0 {
            continue;
        }
        let i = mode_index(path, l, l.vals[4])?;
        let (k1, k2, bk) = (period_key(p1), period_key(p2), period_key(l.vals[2]));
        pval.insert(k1, p1);
        pval.insert(k2, p2);
        heads.insert(bk, l.vals[2]);
        let scale = k.rho_kg_m3 * k.g_mps2 * k.ulen_m.powi(1 + nrot(&[i])) * FLIP[i];
        let v = Complex::new(l.vals[7], l.vals[8]) * scale;
        entries.entry((bk, k1, k2)).or_insert([Complex::new(0.0, 0.0); 6])[i] = v;
    }
    let mut pkeys: Vec<i64> = pval.keys().copied().collect();
    pkeys.reverse();
    let mut values = Vec::new();
    for bk in heads.keys() {
        let mut hv = Vec::new();
        for kj in &pkeys {
            let mut row = Vec::new();
            for kk in &pkeys {
                let v = if let Some(v) = entries.get(&(*bk, *kj, *kk)) {
                    *v
                } else if let Some(v) = entries.get(&(*bk, *kk, *kj)) {
                    v.map(|c| c.conj())
                } else {
                    return Err(PlantError::parse(
                        path,
                        None,
                        format!(
                            "no QTF entry for periods {} s and {} s at heading {}°",
                            pval[kj], pval[kk], heads[bk]
                        ),
                    ));
                };
                let mut c: CVec6 = [[0.0; 2]; 6];
                for d in 0..6 {
                    c[d] = [v[d].re, v[d].im];
                }
                row.push(c);
            }
            hv.push(row);
        }
        values.push(hv);
    }
    Ok(Qtf {
        omega_rad_s: pkeys.iter().map(|p| 2.0 * std::f64::consts::PI / pval[p]).collect(),
        headings_rad: heads.values().map(|b| b.to_radians()).collect(),
        values,
    })
}

/// An extra loading condition for [`import`]: a name, its `.frc` and optionally its own drift.
#[derive(Debug, Clone)]
pub struct ExtraLoading {
    /// Name of the loading condition.
    pub name: String,
    /// Its alternative-form-2 `.frc` file.
    pub frc: PathBuf,
    /// Its mean drift file (`.8` or `.9`), if any.
    pub drift: Option<PathBuf>,
}

/// Options of [`import`].
#[derive(Debug, Clone)]
pub struct ImportOptions {
    /// Gravity and length scale of the run (ρ comes from PREFIX.frc).
    pub constants: WamitConstants,
    /// Name of the loading condition of PREFIX.frc.
    pub main_loading_name: String,
    /// Further loading conditions.
    pub extra_loadings: Vec<ExtraLoading>,
    /// Description of the reference point (WAMIT's origin).
    pub reference: ReferencePoint,
    /// Water depth of the run (m); `None` for infinite depth. WAMIT's output files do not
    /// state it, so the user gives it (it fixes the wave numbers of the time-domain waves).
    pub water_depth_m: Option<f64>,
}

impl Default for ImportOptions {
    fn default() -> Self {
        ImportOptions {
            constants: WamitConstants::default(),
            main_loading_name: "default".into(),
            extra_loadings: Vec::new(),
            reference: ReferencePoint {
                description: "WAMIT body origin".into(),
                x_from_stern_m: None,
                z_above_swl_m: 0.0,
            },
            water_depth_m: None,
        }
    }
}

/// `PREFIX` + extension.
pub fn with_ext(prefix: &Path, ext: &str) -> PathBuf {
    let mut s = prefix.as_os_str().to_owned();
    s.push(".");
    s.push(ext);
    PathBuf::from(s)
}

/// Import PREFIX.1, .3, .hst, .frc and, if present, .8 (preferred: far-field momentum, the
/// more accurate mean drift) or else .9, and .12d, into a database.
///
/// The `.hst` restoring includes WAMIT's gravitational part for the CoG and mass of PREFIX.frc;
/// that part is subtracted, and the database stores the buoyancy part only.
// Reads the WAMIT files in order and assembles the database: a sequence, run once per import.
pub fn import(prefix: &Path, opt: &ImportOptions) -> Result<HydroDatabase> {
    let p1 = with_ext(prefix, "1");
    let p3 = with_ext(prefix, "3");
    let phst = with_ext(prefix, "hst");
    let pfrc = with_ext(prefix, "frc");
    let frc = read_frc(&pfrc)?;
    let k = WamitConstants { rho_kg_m3: frc.rho_kg_m3, ..opt.constants };
    let rad = read_1(&p1, &k)?;
    let exc = read_3(&p3, &k)?;
    let hst = read_hst(&phst, &k)?;
    let t = axes_flip();

    let a_inf = rad.added_mass_inf.ok_or_else(|| {
        PlantError::parse(&p1, None, "no infinite-frequency added mass (PER = 0 lines) in the file")
    })?;
    if rad.periods_s.is_empty() {
        return Err(PlantError::parse(&p1, None, "no finite-frequency lines"));
    }
    // frequencies ascending (periods descending)
    let mut idx: Vec<usize> = (0..rad.periods_s.len()).collect();
    idx.sort_by(|&a, &b| rad.periods_s[b].total_cmp(&rad.periods_s[a]));
    let exc_index: BTreeMap<i64, usize> =
        exc.periods_s.iter().enumerate().map(|(i, p)| (period_key(*p), i)).collect();
    let mut omega = Vec::new();
    let mut am = Vec::new();
    let mut bm = Vec::new();
    let mut xs = Vec::new();
    for &i in &idx {
        let p = rad.periods_s[i];
        let Some(&e) = exc_index.get(&period_key(p)) else {
            return Err(PlantError::parse(
                &p3,
                None,
                format!("period {p} s of {} is missing", p1.display()),
            ));
        };
        omega.push(2.0 * std::f64::consts::PI / p);
        am.push(from_m6(&(t * rad.added_mass[i] * t)));
        bm.push(from_m6(&(t * rad.damping[i] * t)));
        let row: Vec<CVec6> = exc.values[e]
            .iter()
            .map(|x| {
                let mut c: CVec6 = [[0.0; 2]; 6];
                for d in 0..6 {
                    c[d] = [x[d].re * FLIP[d], x[d].im * FLIP[d]];
                }
                c
            })
            .collect();
        xs.push(row);
    }
    if exc.periods_s.len() != rad.periods_s.len() {
        return Err(PlantError::parse(
            &p3,
            None,
            format!(
                "{} periods here but {} in {}",
                exc.periods_s.len(),
                rad.periods_s.len(),
                p1.display()
            ),
        ));
    }

    let mut main = loading_from_frc(&opt.main_loading_name, &pfrc, &frc)?;
    let c_body = t * hst * t;
    let buoyancy = c_body - main.gravity_stiffness(k.g_mps2);

    let p8 = with_ext(prefix, "8");
    let p9 = with_ext(prefix, "9");
    if p8.exists() {
        main.mean_drift = Some(read_drift(&p8, &k)?);
    } else if p9.exists() {
        main.mean_drift = Some(read_drift(&p9, &k)?);
    }
    let mut loadings = vec![main];
    for ex in &opt.extra_loadings {
        let f = read_frc(&ex.frc)?;
        let mut lc = loading_from_frc(&ex.name, &ex.frc, &f)?;
        if let Some(d) = &ex.drift {
            lc.mean_drift = Some(read_drift(d, &k)?);
        }
        if loadings.iter().any(|l| l.name == lc.name) {
            return Err(PlantError::invalid(format!(
                "loading condition name '{}' given twice",
                lc.name
            )));
        }
        loadings.push(lc);
    }
    let p12 = with_ext(prefix, "12d");
    let qtf = if p12.exists() { Some(read_12d(&p12, &k)?) } else { None };

    let db = HydroDatabase {
        format: DB_FORMAT_NAME.into(),
        version: DB_FORMAT_VERSION,
        name: prefix.file_name().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default(),
        source: format!(
            "WAMIT import of {} (ULEN {} m, g {} m/s²)",
            prefix.display(),
            k.ulen_m,
            k.g_mps2
        ),
        rho_kg_m3: k.rho_kg_m3,
        g_mps2: k.g_mps2,
        water_depth_m: opt.water_depth_m,
        displaced_volume_m3: loadings[0].mass_kg / k.rho_kg_m3,
        reference: opt.reference.clone(),
        omega_rad_s: omega,
        added_mass: am,
        damping: bm,
        added_mass_inf: from_m6(&(t * a_inf * t)),
        added_mass_zero: rad.added_mass_zero.map(|a| from_m6(&(t * a * t))),
        hydrostatic_buoyancy: from_m6(&buoyancy),
        headings_rad: exc.headings_deg.iter().map(|b| b.to_radians()).collect(),
        excitation: xs,
        qtf,
        loading_conditions: loadings,
    };
    db.validate()?;
    Ok(db)
}
