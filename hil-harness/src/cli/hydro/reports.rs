//! The reports of the `hil hydro` subcommands (their arguments are parsed in [`super`], which calls
//! these).
//!
//! - `hil hydro import-wamit PREFIX --out DB [--g G] [--ulen L] [--name NAME]
//!   [--loading NAME=FILE.frc[,DRIFT.8]]...` → [`import_wamit`]
//! - `hil hydro rao --db DB --heading DEG [--loading NAME]` → [`rao_csv`] (CSV on stdout)
//! - `hil hydro fit --db DB [--loading NAME] [--omega-max W]` → [`fit_report`]

use plant::error::{PlantError, Result};
use plant::hydro::database::{HydroDatabase, point_transform, to_m6};
use plant::hydro::freq::{ExtraTerms, rao_table};
use plant::hydro::radiation::{FitOptions, KernelData, fit_all};
use plant::hydro::wamit::{self, ExtraLoading, ImportOptions, WamitConstants};
use std::path::{Path, PathBuf};

/// Parse `NAME=FILE.frc` or `NAME=FILE.frc,DRIFT` (the argument of `--loading`).
pub fn parse_loading_spec(spec: &str) -> Result<ExtraLoading> {
    let (name, rest) = spec.split_once('=').ok_or_else(|| {
        PlantError::invalid(format!("--loading '{spec}': expected NAME=FILE.frc[,DRIFT.8]"))
    })?;
    if name.is_empty() || rest.is_empty() {
        return Err(PlantError::invalid(format!("--loading '{spec}': empty name or file")));
    }
    let (frc, drift) = match rest.split_once(',') {
        Some((f, d)) => (f, Some(PathBuf::from(d))),
        None => (rest, None),
    };
    Ok(ExtraLoading { name: name.to_string(), frc: PathBuf::from(frc), drift })
}

/// Arguments of `hil hydro import-wamit`.
#[derive(Debug, Clone)]
pub struct ImportWamitArgs {
    /// PREFIX: reads PREFIX.1, .3, .hst, .frc and, when present, .8 (else .9) and .12d.
    pub prefix: PathBuf,
    /// Output database file.
    pub out: PathBuf,
    /// Gravity of the WAMIT run (m/s²).
    pub g_mps2: f64,
    /// ULEN of the WAMIT run (m).
    pub ulen_m: f64,
    /// Name of PREFIX.frc's loading condition.
    pub main_loading: String,
    /// `--loading` arguments, already parsed with [`parse_loading_spec`].
    pub extra_loadings: Vec<ExtraLoading>,
    /// Where WAMIT's origin is on the vessel.
    pub reference: plant::hydro::database::ReferencePoint,
    /// Water depth (m), `None` for infinite.
    pub water_depth_m: Option<f64>,
}

/// `hil hydro import-wamit`: import and write the database; returns a one-paragraph summary.
pub fn import_wamit(args: &ImportWamitArgs) -> Result<String> {
    let opt = ImportOptions {
        constants: WamitConstants { rho_kg_m3: 1025.0, g_mps2: args.g_mps2, ulen_m: args.ulen_m },
        main_loading_name: args.main_loading.clone(),
        extra_loadings: args.extra_loadings.clone(),
        reference: args.reference.clone(),
        water_depth_m: args.water_depth_m,
    };
    let db = wamit::import(&args.prefix, &opt)?;
    db.save(&args.out)?;
    let names: Vec<&str> = db.loading_conditions.iter().map(|l| l.name.as_str()).collect();
    Ok(format!(
        "wrote {}: {} frequencies ({:.4}..{:.4} rad/s), {} headings, loading conditions: {}, mean drift: {}, QTF: {}\n",
        args.out.display(),
        db.omega_rad_s.len(),
        db.omega_rad_s[0],
        db.omega_rad_s[db.omega_rad_s.len() - 1],
        db.headings_rad.len(),
        names.join(", "),
        db.loading_conditions.iter().filter(|l| l.mean_drift.is_some()).count(),
        if db.qtf.is_some() { "yes" } else { "no" }
    ))
}

/// The exact CSV header of `hil hydro rao` (amplitudes), followed by phase columns.
pub const RAO_HEADER: &str = "period_s,omega_rad_s,surge_m_per_m,sway_m_per_m,heave_m_per_m,roll_deg_per_m,pitch_deg_per_m,yaw_deg_per_m";

/// `hil hydro rao --db DB --heading DEG`: one row per database frequency (ascending ω),
/// motion RAO amplitudes about the database's reference point (including the loading
/// condition's external damping and stiffness), then phases in degrees (body axes x forward,
/// y starboard, z down; `e^{iωt}` convention, phase lead relative to the wave crest at the
/// reference point).
pub fn rao_csv(db_path: &Path, heading_deg: f64, loading: Option<&str>) -> Result<String> {
    if !heading_deg.is_finite() {
        return Err(PlantError::invalid("--heading must be a finite number of degrees"));
    }
    let db = HydroDatabase::load(db_path)?;
    let lc = match loading {
        Some(n) => db.loading_condition(n)?,
        None => &db.loading_conditions[0],
    };
    let rao = rao_table(&db, lc, heading_deg.to_radians(), &ExtraTerms::default())?;
    let mut s = String::from(RAO_HEADER);
    s.push_str(",surge_phase_deg,sway_phase_deg,heave_phase_deg,roll_phase_deg,pitch_phase_deg,yaw_phase_deg\n");
    for (f, r) in rao.iter().enumerate() {
        let w = db.omega_rad_s[f];
        s.push_str(&format!("{:.6},{:.6}", 2.0 * std::f64::consts::PI / w, w));
        for (i, v) in r.iter().enumerate() {
            let a = if i >= 3 { v.norm().to_degrees() } else { v.norm() };
            s.push_str(&format!(",{a:.6e}"));
        }
        for v in r {
            s.push_str(&format!(",{:.3}", v.arg().to_degrees()));
        }
        s.push('\n');
    }
    Ok(s)
}

/// `hil hydro fit --db DB`: fit the radiation state-space about the CoG of the loading
/// condition (default: the first) and return the fit report; `enforce_passivity`: see
/// [`FitOptions::enforce_passivity`]. The fit is the one a run builds: the plant's options
/// ([`plant::sim::PLANT_FIT`]) up to `omega_max_rad_s`, by default the harness's
/// [`crate::dp::setup::RADIATION_FIT_OMEGA_MAX_RAD_S`].
pub fn fit_report(
    db_path: &Path,
    loading: Option<&str>,
    omega_max_rad_s: Option<f64>,
    enforce_passivity: bool,
) -> Result<String> {
    let db = HydroDatabase::load(db_path)?;
    let lc = match loading {
        Some(n) => db.loading_condition(n)?,
        None => &db.loading_conditions[0],
    };
    // about the CoG: ν_ref = H ν_G with r = CoG relative to the reference point
    let h = point_transform(&lc.cog());
    let data = KernelData::from_db(&db, &h);
    if let Some(w) = omega_max_rad_s
        && !(w.is_finite() && w > data.omega_rad_s.first().copied().unwrap_or(0.0))
    {
        return Err(PlantError::invalid(format!(
            "--omega-max {w}: must be above the database's first frequency {:.4} rad/s",
            data.omega_rad_s.first().copied().unwrap_or(0.0)
        )));
    }
    let omega_max_rad_s = omega_max_rad_s.or(Some(crate::dp::setup::RADIATION_FIT_OMEGA_MAX_RAD_S));
    let opts = FitOptions { omega_max_rad_s, enforce_passivity, ..plant::sim::PLANT_FIT };
    let note = omega_max_rad_s.and_then(|w| fit_range_note(&data, &opts, w));
    let fit = fit_all(&data, &opts)?;
    Ok(format!(
        "database {} loading condition '{}' (about its CoG)\n{}{}",
        db.name,
        lc.name,
        note.map_or(String::new(), |n| format!("warning: {n}\n")),
        fit.report()
    ))
}

/// Why the fit range stops below an `--omega-max` of `w`, if it does: the database ends
/// first, or a diagonal damping turns negative first (the fit never uses unphysical data).
fn fit_range_note(data: &KernelData, opts: &FitOptions, w: f64) -> Option<String> {
    let used = data.fit_range(opts).omega_rad_s.len();
    let last = |n: usize| data.omega_rad_s.get(n.wrapping_sub(1)).copied().unwrap_or(0.0);
    match data.omega_rad_s.get(used) {
        Some(&next) if next <= w => {
            let dof = ["surge", "sway", "heave", "roll", "pitch", "yaw"];
            let bad: Vec<&str> = (0..6)
                .filter(|&i| {
                    let peak = data.damping.iter().map(|b| b[(i, i)].abs()).fold(0.0, f64::max);
                    data.damping[used][(i, i)] < -1e-3 * peak
                })
                .map(|i| dof[i])
                .collect();
            Some(format!(
                "--omega-max {w} rad/s not reached: the fit range ends at {:.4} rad/s because the \
                 {} damping is negative at {next:.4} rad/s (a BEM irregular frequency, unphysical \
                 data); the limit is {:.4} rad/s",
                last(used),
                bad.join(", "),
                last(used)
            ))
        }
        None if w > last(used) => Some(format!(
            "--omega-max {w} rad/s is beyond the database's last frequency {:.4} rad/s, where \
             the fit range ends",
            last(used)
        )),
        _ => None,
    }
}

/// `hil hydro periods`: the undamped natural periods of heave, roll and pitch of each loading
/// condition, coupled ([`plant::hydro::freq::coupled_natural_modes`]) and one DOF at a time
/// ([`plant::hydro::freq::natural_frequency`] on the diagonal about the CoG), as a table.
pub fn periods_report(db_path: &Path) -> Result<String> {
    let db = HydroDatabase::load(db_path)?;
    let mut o = format!(
        "database {}: undamped natural periods (s), M + A(ω) iterated\n\
         loading      DOF    coupled 6-DOF   one DOF about the CoG   energy share of the coupled mode\n",
        db.name
    );
    for lc in &db.loading_conditions {
        let modes = plant::hydro::freq::coupled_natural_modes(&db, lc)?;
        let h = point_transform(&lc.cog());
        let ht = h.transpose();
        let c = ht * (db.restoring(lc) + to_m6(&lc.external_stiffness)) * h;
        let m = lc.mass_matrix_cog();
        for (mode, (dof, name)) in modes.iter().zip([(2usize, "heave"), (3, "roll"), (4, "pitch")])
        {
            let a: Vec<f64> =
                db.added_mass.iter().map(|a| (ht * to_m6(a) * h)[(dof, dof)]).collect();
            let w1 = plant::hydro::freq::natural_frequency(
                &db.omega_rad_s,
                &a,
                m[(dof, dof)],
                c[(dof, dof)],
            )?;
            let share = ["surge", "sway", "heave", "roll", "pitch", "yaw"]
                .iter()
                .zip(mode.energy_share)
                .filter(|(_, s)| *s > 0.01)
                .map(|(n, s)| format!("{n} {s:.2}"))
                .collect::<Vec<_>>()
                .join(", ");
            o.push_str(&format!(
                "{:<12} {:<6} {:>8.2}        {:>8.2}                {share}\n",
                lc.name,
                name,
                mode.period_s,
                2.0 * std::f64::consts::PI / w1
            ));
        }
    }
    Ok(o)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The WAMIT samples the plant's import tests use.
    fn data(p: &str) -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../plant/tests/data").join(p)
    }

    #[test]
    fn import_rao_and_fit_commands() {
        let dir = std::env::temp_dir().join(format!("plant-cli-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let out = dir.join("tanker.json");
        let frc = data("tanker/tanker.frc");
        let spec = format!("second={},{}", frc.display(), data("tanker/tanker.9").display());
        let args = ImportWamitArgs {
            prefix: data("tanker/tanker"),
            out: out.clone(),
            g_mps2: 9.80665,
            ulen_m: 1.0,
            main_loading: "wamit".into(),
            extra_loadings: vec![parse_loading_spec(&spec).unwrap()],
            reference: ImportOptions::default().reference,
            water_depth_m: None,
        };
        let summary = import_wamit(&args).unwrap();
        assert!(summary.contains("wamit, second"), "{summary}");
        let csv = rao_csv(&out, 180.0, None).unwrap();
        let mut lines = csv.lines();
        assert!(lines.next().unwrap().starts_with(RAO_HEADER));
        let rows: Vec<Vec<f64>> =
            lines.map(|l| l.split(',').map(|v| v.parse().unwrap()).collect()).collect();
        assert_eq!(rows.len(), 58);
        // head seas: heave RAO → 1 m/m at long periods; no sway, roll, yaw
        let long = rows.iter().find(|r| r[0] > 100.0).unwrap();
        assert!((long[4] - 1.0).abs() < 0.02, "{long:?}");
        assert!(long[3] < 1e-6 && long[5] < 1e-6 && long[7] < 1e-6);
        let rep = fit_report(&out, Some("second"), Some(2.8), false).unwrap();
        assert!(rep.contains("K33,"), "{rep}");
        assert!(fit_report(&out, Some("nope"), None, false).is_err());
        assert!(parse_loading_spec("noequals").is_err());
        std::fs::remove_dir_all(&dir).ok();
    }
}
