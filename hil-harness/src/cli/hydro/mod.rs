//! `hil hydro`: import a WAMIT database, print motion RAOs, print the radiation fit report.
//! The reports are built by [`reports`]; this module parses the arguments.

pub mod reports;

use std::path::PathBuf;

use clap::{Args, Subcommand};

/// Arguments of `hil hydro`.
#[derive(Debug, Args)]
pub struct HydroArgs {
    /// What to do.
    #[command(subcommand)]
    pub command: HydroCmd,
}

/// The `hil hydro` subcommands.
#[derive(Debug, Subcommand)]
pub enum HydroCmd {
    /// Read PREFIX.1, .3, .hst, .frc (and .8/.9, .12d when present) into a database file.
    ImportWamit {
        /// Path prefix of the WAMIT files (e.g. data/tu-barge/tu_barge).
        prefix: PathBuf,
        /// The database file to write.
        #[arg(long, value_name = "DB")]
        out: PathBuf,
        /// Gravity of the WAMIT run (m/s²).
        #[arg(long, default_value_t = 9.80665, allow_negative_numbers = true)]
        g: f64,
        /// ULEN of the WAMIT run (m).
        #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
        ulen: f64,
        /// Name of the loading condition of PREFIX.frc.
        #[arg(long, default_value = "main")]
        name: String,
        /// A further loading condition: NAME=FILE.frc[,DRIFT.8] (repeatable).
        #[arg(long = "loading", value_name = "NAME=FILE.frc[,DRIFT]")]
        loadings: Vec<String>,
        /// Water depth of the run (m); infinite when not given.
        #[arg(long, allow_negative_numbers = true)]
        depth: Option<f64>,
        /// Distance of WAMIT's origin forward of the stern (m), to place "LCG from stern" data.
        #[arg(long, allow_hyphen_values = true)]
        ref_from_stern: Option<f64>,
        /// Height of WAMIT's origin above the still-water level (m).
        #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
        ref_above_swl: f64,
        /// Free-text description of WAMIT's origin, kept in the database.
        #[arg(long, default_value = "WAMIT body origin")]
        ref_description: String,
    },
    /// Motion RAO amplitudes (and phases) about the database's reference point, as CSV.
    Rao {
        /// The database file.
        #[arg(long)]
        db: PathBuf,
        /// Wave heading β (deg, direction of propagation relative to body x).
        #[arg(long, allow_hyphen_values = true)]
        heading: f64,
        /// Loading condition (default: the first).
        #[arg(long)]
        loading: Option<String>,
    },
    /// Undamped natural periods of heave, roll and pitch of every loading condition: the
    /// coupled 6-DOF modes and the one-DOF estimates.
    Periods {
        /// The database file.
        #[arg(long)]
        db: PathBuf,
    },
    /// Fit the radiation state-space and print the fit report.
    Fit {
        /// The database file.
        #[arg(long)]
        db: PathBuf,
        /// Loading condition (default: the first).
        #[arg(long)]
        loading: Option<String>,
        /// Highest frequency used in the fit (rad/s) [default: the runs' 1.5]; the fit also
        /// stops where the database ends or a diagonal damping turns negative (the report warns
        /// when that is lower). The fit's other options are the plant's, so the report is the
        /// fit a run builds.
        #[arg(long, allow_negative_numbers = true)]
        omega_max: Option<f64>,
        /// Enforce passivity by residue perturbation (kept only if every coupling keeps
        /// R² ≥ 0.99, the plant's floor; the report says what it did).
        #[arg(long)]
        enforce_passivity: bool,
    },
}

/// `hil hydro`: runs the subcommand and prints its report; bad input files and arguments are
/// usage errors whose message names the file and line.
pub fn cmd_hydro(a: &HydroArgs) -> Result<(), crate::cli::error::CliError> {
    let text = run(a).map_err(|e| crate::cli::error::CliError::usage(e.to_string()))?;
    print!("{text}");
    Ok(())
}

/// Runs a `hil hydro` subcommand; the error text names the file and line where one is at fault.
pub fn run(a: &HydroArgs) -> Result<String, plant::PlantError> {
    match &a.command {
        HydroCmd::ImportWamit {
            prefix,
            out,
            g,
            ulen,
            name,
            loadings,
            depth,
            ref_from_stern,
            ref_above_swl,
            ref_description,
        } => {
            for (flag, v) in [("--g", *g), ("--ulen", *ulen)] {
                if !(v.is_finite() && v > 0.0) {
                    return Err(plant::PlantError::invalid(format!("{flag} {v}: must be > 0")));
                }
            }
            if let Some(d) = depth
                && !(d.is_finite() && *d > 0.0)
            {
                return Err(plant::PlantError::invalid(format!("--depth {d}: must be > 0 m")));
            }
            let extra_loadings = loadings
                .iter()
                .map(|s| reports::parse_loading_spec(s))
                .collect::<Result<Vec<_>, _>>()?;
            reports::import_wamit(&reports::ImportWamitArgs {
                prefix: prefix.clone(),
                out: out.clone(),
                g_mps2: *g,
                ulen_m: *ulen,
                main_loading: name.clone(),
                extra_loadings,
                reference: plant::hydro::database::ReferencePoint {
                    description: ref_description.clone(),
                    x_from_stern_m: *ref_from_stern,
                    z_above_swl_m: *ref_above_swl,
                },
                water_depth_m: *depth,
            })
        }
        HydroCmd::Rao { db, heading, loading } => {
            reports::rao_csv(db, *heading, loading.as_deref())
        }
        HydroCmd::Periods { db } => reports::periods_report(db),
        HydroCmd::Fit { db, loading, omega_max, enforce_passivity } => {
            reports::fit_report(db, loading.as_deref(), *omega_max, *enforce_passivity)
        }
    }
}
