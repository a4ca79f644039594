//! `hil campaign --preset sensitivity`: the two modelling assumptions suspected of driving the
//! validation's differences from the paper (docs/VALIDATION.md, "Hull and damping
//! assumptions"), each changed on its own, with Table 4's OBRC standby (paper actuation, the
//! scenarios of [`crate::studies::paper`]) at β ∈ {45, 90, 135}° × Tp ∈ {5, …, 10} s over the
//! seeds ([`crate::studies::seeds`]):
//!
//! - **slot damping**: the shipped database has no lid in the stern slot, so its resonances
//!   (0.75, 1.05, 1.36, ≈ 1.5 rad/s) carry radiation damping only. The variants `slot05` and
//!   `slot10` add the plant's whole-body heave damping of 5 % and 10 % of critical
//!   ([`plant::sim::ViscousDamping::slot_heave_fraction_critical`], the vessel file's
//!   `[damping]`): a surrogate, not a lid (it damps the barge's heave, not the fluid's own mode).
//! - **the roll natural period**: 17 s in the standby loading on the reconstructed hull, above
//!   the paper's Tp range. The variant `hull` moves the CoG to the still-water level and takes
//!   a roll radius of gyration of 18.5 m (the vessel file's `[loading_override.standby]`), which
//!   puts the coupled roll period near 10 s on the same hull and database.
//!
//! Outputs: each seed's runs and `summary.csv` in `OUT/seed-S/`, `OUT/per_seed.csv`,
//! `OUT/summary.csv` (mean, sd, MPM per case), and `OUT/results.md`: the frequency-domain RAOs
//! about the slot frequencies with ζ = 0, 0.05, 0.10 ([`slot_raos`]), the natural periods of
//! the loadings, the standby statistics per variant and their differences from the baseline.

use std::fmt::Write as _;

use nalgebra::{Complex, Matrix6};
use plant::hydro::database::{point_transform, to_m6};
use plant::hydro::freq::{ExtraTerms, coupled_natural_modes, rao_table};
use plant::sim::{PlantConfig, viscous_damping_at_reference};
use plant::{HydroDatabase, LoadingCondition};

use crate::dp::plant_side::measurement_point;
use crate::dp::scenario::{Law, Preset, Scenario};
use crate::dp::setup::lcg_from_stern_m;
use crate::dp::vessel::{LoadingOverride, Vessel};
use crate::results::output::atomic_write;
use crate::results::spread::{Spread, differs};
use crate::studies::paper::{self, TABLE4_TP_S};
use crate::studies::run::RunFailure;
use crate::studies::run_id::{RunId, Variant};
use crate::studies::run_rows::{RunRow, read_rows, rows_file, spread};
use crate::studies::runner::{
    CampaignOptions, CampaignRun, execute_last, write_summary_csv, writes_outputs,
};
use crate::studies::seeds;

/// The wave headings of the study (deg): the quartering, beam and bow-quartering seas where the
/// paper's roll and topside sway differ from ours.
pub const HEADINGS_DEG: [f64; 3] = [45.0, 90.0, 135.0];

/// The alternative loading's CoG height above the still-water level (m): the paper's standby
/// VCG is 8.56 m, raised by the 13,000 t topside 40.5 m above the water.
pub const HULL_VCG_ABOVE_SWL_M: f64 = 0.0;

/// The alternative loading's roll radius of gyration (m): 0.36 of the 51 m mid-body breadth, a
/// barge's usual 0.35–0.40 B without high deck cargo (the paper's 26.91 m is 0.53 B).
pub const HULL_ROLL_RADIUS_M: f64 = 18.5;

/// The slot resonances of the shipped database (rad/s; docs/MODEL.md §4).
pub const SLOT_OMEGA_RAD_S: [f64; 4] = [0.75, 1.05, 1.36, 1.50];

/// The heave damping of the slot variants, as a fraction of critical.
pub const SLOT_ZETAS: [f64; 3] = [0.0, 0.05, 0.10];

/// The whole-body heave damping of a variant (fraction of critical).
pub fn slot_zeta(v: Variant) -> f64 {
    match v {
        Variant::Slot05 => 0.05,
        Variant::Slot10 => 0.10,
        Variant::Baseline | Variant::Hull => 0.0,
    }
}

/// `base` as variant `v` runs it.
pub fn variant_vessel(v: Variant, base: &Vessel) -> Vessel {
    let mut vessel = base.clone();
    vessel.damping.slot_heave_fraction_critical = slot_zeta(v);
    if v == Variant::Hull {
        vessel.loading_override.insert(
            vessel.loading.standby.clone(),
            LoadingOverride {
                vcg_above_swl_m: Some(HULL_VCG_ABOVE_SWL_M),
                roll_radius_of_gyration_m: Some(HULL_ROLL_RADIUS_M),
            },
        );
    }
    vessel
}

/// What a variant changes, for the report.
fn describe(v: Variant) -> String {
    match v {
        Variant::Baseline => {
            "the validation's model: no slot damping, the paper's standby loading \
                              (VCG 8.56 m above the still-water level, roll radius 26.91 m)"
                .into()
        }
        Variant::Slot05 | Variant::Slot10 => format!(
            "whole-body heave damping ζ = {:.2} of critical (vessel file `[damping] \
             slot_heave_fraction_critical`)",
            slot_zeta(v)
        ),
        Variant::Hull => format!(
            "standby loading with the CoG {HULL_VCG_ABOVE_SWL_M} m above the still-water level and \
             a roll radius of gyration of {HULL_ROLL_RADIUS_M} m, same mass, hull and database \
             (vessel file `[loading_override.standby]`)"
        ),
    }
}

/// The cases' headings and peak periods.
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    /// Wave headings β (deg).
    pub headings_deg: Vec<f64>,
    /// Peak periods (s).
    pub tp_s: Vec<f64>,
}

impl Grid {
    /// The study's grid: [`HEADINGS_DEG`] × Table 4's periods.
    pub fn full() -> Grid {
        Grid { headings_deg: HEADINGS_DEG.to_vec(), tp_s: TABLE4_TP_S.to_vec() }
    }
}

/// The runs: every variant over the grid, OBRC standby with the campaign's actuation.
pub fn cases(opts: &CampaignOptions, grid: &Grid) -> Vec<(RunId, Scenario)> {
    let mut v = Vec::new();
    for variant in Variant::ALL {
        for &tp_s in &grid.tp_s {
            for &heading_deg in &grid.headings_deg {
                let mut s =
                    paper::scenario(opts, Preset::Standby, Law::Obrc, heading_deg, Some(tp_s));
                s.vessel = variant_vessel(variant, &s.vessel);
                v.push((RunId::Sensitivity { variant, heading_deg, tp_s }, s));
            }
        }
    }
    v
}

/// `hil campaign --preset sensitivity` over the full grid.
pub fn run_study(opts: &CampaignOptions) -> Result<Vec<CampaignRun>, RunFailure> {
    run_grid(opts, &Grid::full())
}

/// The study over `grid`: every seed's runs (one seed, `opts.seed`, without `--seeds`), the
/// summaries and `results.md`.
pub fn run_grid(opts: &CampaignOptions, grid: &Grid) -> Result<Vec<CampaignRun>, RunFailure> {
    let list = seeds::seed_list(opts).unwrap_or_else(|| vec![opts.seed]);
    let per_seed = seeds::all_seeds(&list, |seed| {
        let o = seeds::seed_options(opts, seed);
        let runs = execute_last(&o, &cases(&o, grid), "")?;
        if writes_outputs(&o) {
            write_summary_csv(&o.out.join("summary.csv"), &runs.iter().collect::<Vec<_>>())?;
        }
        Ok(runs)
    })?;
    if writes_outputs(opts) {
        seeds::write_seeded_summaries(&opts.out, &list)?;
        write_results_md(opts, grid)?;
    }
    Ok(per_seed.into_iter().flatten().collect())
}

/// Writes `results.md` into `opts.out` from `per_seed.csv` there (the study always writes the
/// seeded layout, one seed or several), as `hil campaign --preset sensitivity --report-only`
/// does without running: the report holds only what the committed data does.
pub fn write_results_md(opts: &CampaignOptions, grid: &Grid) -> Result<(), RunFailure> {
    let list = seeds::seed_list(opts).unwrap_or_else(|| vec![opts.seed]);
    let rows = read_rows(&rows_file(&opts.out, true))?;
    let db = HydroDatabase::load(&opts.db)?;
    let base = paper::scenario(opts, Preset::Standby, Law::Obrc, 90.0, None);
    let mut md = header(opts, grid, &list);
    md.push_str(&periods_section(&db, &base)?);
    md.push_str(&rao_section(&db, &base.vessel, grid)?);
    md.push_str(&standby_section(grid, &rows));
    Ok(atomic_write(&opts.out.join("results.md"), md.as_bytes())?)
}

/// The motion RAOs of the plant's barge in loading `lc` at heading `beta_rad` with the slot's
/// heave damping `zeta`: the frequency-domain solve ([`plant::hydro::freq::rao_table`]) with the
/// plant's whole viscous damping (its defaults, `zeta` for the slot) moved to the reference
/// point as its extra damping, so that it is the RAO of the plant the runs build. The barge is
/// free (no DP): the controller acts far below the wave frequencies.
pub fn slot_raos(
    db: &HydroDatabase,
    lc: &LoadingCondition,
    beta_rad: f64,
    zeta: f64,
) -> plant::Result<Vec<[Complex<f64>; 6]>> {
    let mut cfg = PlantConfig::calm(lc.clone());
    cfg.damping.slot_heave_fraction_critical = zeta;
    let extra = ExtraTerms {
        damping: viscous_damping_at_reference(db, &cfg)?,
        stiffness: Matrix6::zeros(),
    };
    rao_table(db, lc, beta_rad, &extra)
}

fn header(opts: &CampaignOptions, grid: &Grid, seeds: &[u64]) -> String {
    let mut o = String::from(
        "# Hull and damping assumptions: sensitivity runs\n\n\
         Generated by `hil campaign --preset sensitivity`; do not edit. The section \"Hull and \
         damping assumptions\" of docs/VALIDATION.md reads it.\n\n",
    );
    let duration =
        opts.duration_s.map_or("the preset's (600 s + 3 h)".to_string(), |d| format!("{d} s"));
    let _ = writeln!(
        o,
        "OBRC standby (Table 4's scenario), {} actuation, β ∈ {:?}°, Tp ∈ {:?} s, seeds {:?}, \
         duration {duration}. Statistics are mean ± sample standard deviation over the seeds.\n",
        format!("{:?}", opts.actuation).to_lowercase(),
        grid.headings_deg,
        grid.tp_s,
        seeds
    );
    o.push_str("| variant | what it changes |\n|---|---|\n");
    for v in Variant::ALL {
        let _ = writeln!(o, "| `{}` | {} |", v.tag(), describe(v));
    }
    o.push('\n');
    o
}

/// The mass properties and coupled natural periods of the baseline and the hull variant.
fn periods_section(db: &HydroDatabase, base: &Scenario) -> Result<String, RunFailure> {
    let mut o = String::from(
        "## Natural periods (coupled 6-DOF, undamped, M + A(ω) iterated: the computation of \
         `hil hydro periods`)\n\n\
         The damping variants have the baseline's periods.\n\n\
         The topside point is where the accelerations are judged (docs/RUN_OUTPUTS.md): it stays \
         where it is on the hull, so its height above the CoG changes with the CoG.\n\n\
         | variant | VCG above SWL (m) | GM_T (m) | roll radius (m) | heave (s) | roll (s) | pitch (s) | topside point forward of / above the CoG (m) |\n\
         |---|---:|---:|---:|---:|---:|---:|---:|\n",
    );
    for v in [Variant::Baseline, Variant::Hull] {
        let mut scenario = base.clone();
        scenario.vessel = variant_vessel(v, &base.vessel);
        let vessel = &scenario.vessel;
        let lc = vessel.loading_condition(db, &vessel.loading.standby)?;
        let vcg = crate::dp::setup::vcg_above_swl_m(db, &lc);
        let lcg = lcg_from_stern_m(db, &lc)?;
        let point = measurement_point(&scenario, &vessel.loading.standby, lcg, vcg).from_cog_m;
        let modes = coupled_natural_modes(db, &lc)?;
        let h = point_transform(&lc.cog());
        let c = h.transpose() * (db.restoring(&lc) + to_m6(&lc.external_stiffness)) * h;
        let gm = c[(3, 3)] / (lc.mass_kg * db.g_mps2);
        let _ = writeln!(
            o,
            "| `{}` | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} / {:.2} |",
            v.tag(),
            vcg,
            gm,
            (lc.inertia_cog_kgm2[0][0] / lc.mass_kg).sqrt(),
            modes[0].period_s,
            modes[1].period_s,
            modes[2].period_s,
            point[0],
            -point[2]
        );
    }
    o.push('\n');
    Ok(o)
}

/// The database frequencies about each slot resonance: the nearest and its two neighbours.
fn slot_indices(omega: &[f64]) -> Vec<usize> {
    let mut idx: Vec<usize> = SLOT_OMEGA_RAD_S
        .iter()
        .filter_map(|&w| {
            (0..omega.len()).min_by(|&a, &b| (omega[a] - w).abs().total_cmp(&(omega[b] - w).abs()))
        })
        .flat_map(|i| [i.saturating_sub(1), i, (i + 1).min(omega.len() - 1)])
        .collect();
    idx.dedup();
    idx
}

/// The RAOs about the slot frequencies with and without the slot damping, per heading, and the
/// roll RAO's peak of the baseline and the hull variant in beam seas.
fn rao_section(db: &HydroDatabase, base: &Vessel, grid: &Grid) -> Result<String, RunFailure> {
    let lc = base.loading_condition(db, &base.loading.standby)?;
    let mut o = String::from(
        "## Slot damping in the frequency domain\n\n\
         Motion RAOs of the free barge (no DP) in the standby loading about the database's \
         reference point (still-water level, centre line, 86.422 m forward of the stern), with the \
         plant's viscous damping (its defaults: roll ζ = 0.05, surge/sway/yaw T = 100 s) and the \
         slot's heave damping ζ added as the time-domain plant adds them \
         (`hil_harness::studies::sensitivity::slot_raos`). Each cell: ζ = 0 / 0.05 / 0.10. Sway \
         and heave in m/m, roll and pitch in deg/m.\n\n",
    );
    let b0 = slot_heave_damping(db, &lc, 0.0)?;
    for &zeta in &SLOT_ZETAS[1..] {
        let added = slot_heave_damping(db, &lc, zeta)? - b0;
        let f = nearest(&db.omega_rad_s, 1.05);
        let _ = writeln!(
            o,
            "ζ = {zeta:.2} adds B33 = {added:.4e} N·s/m; the radiation damping B33 at {:.2} rad/s is \
             {:.4e} N·s/m.\n",
            db.omega_rad_s[f], db.damping[f][2][2]
        );
    }
    let idx = slot_indices(&db.omega_rad_s);
    for &b in &grid.headings_deg {
        let tables: Vec<Vec<[Complex<f64>; 6]>> = SLOT_ZETAS
            .iter()
            .map(|&z| slot_raos(db, &lc, b.to_radians(), z))
            .collect::<plant::Result<_>>()?;
        let _ = writeln!(
            o,
            "β = {b:.0}°\n\n| ω (rad/s) | sway | heave | roll | pitch |\n|---:|---|---|---|---|"
        );
        for &f in &idx {
            let _ = write!(o, "| {:.2} |", db.omega_rad_s[f]);
            for dof in [1usize, 2, 3, 4] {
                let cells: Vec<String> = tables
                    .iter()
                    .map(|t| {
                        let a = t[f][dof].norm();
                        if dof >= 3 { format!("{:.4}", a.to_degrees()) } else { format!("{a:.4}") }
                    })
                    .collect();
                let _ = write!(o, " {} |", cells.join(" / "));
            }
            o.push('\n');
        }
        o.push('\n');
    }
    o.push_str("Roll RAO peak in beam seas (β = 90°, database frequencies):\n\n| variant | peak roll (deg/m) | at ω (rad/s) | period (s) |\n|---|---:|---:|---:|\n");
    for v in [Variant::Baseline, Variant::Hull] {
        let vessel = variant_vessel(v, base);
        let lc = vessel.loading_condition(db, &vessel.loading.standby)?;
        let t = slot_raos(db, &lc, 90f64.to_radians(), 0.0)?;
        let (f, a) = t
            .iter()
            .enumerate()
            .map(|(f, r)| (f, r[3].norm().to_degrees()))
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .unwrap_or((0, f64::NAN));
        let w = db.omega_rad_s[f];
        let _ = writeln!(
            o,
            "| `{}` | {a:.3} | {w:.2} | {:.2} |",
            v.tag(),
            2.0 * std::f64::consts::PI / w
        );
    }
    o.push('\n');
    Ok(o)
}

fn nearest(omega: &[f64], w: f64) -> usize {
    (0..omega.len())
        .min_by(|&a, &b| (omega[a] - w).abs().total_cmp(&(omega[b] - w).abs()))
        .unwrap_or(0)
}

/// The heave diagonal of the plant's viscous damping about the reference point with slot
/// damping `zeta` (N·s/m).
fn slot_heave_damping(db: &HydroDatabase, lc: &LoadingCondition, zeta: f64) -> plant::Result<f64> {
    let mut cfg = PlantConfig::calm(lc.clone());
    cfg.damping.slot_heave_fraction_critical = zeta;
    Ok(viscous_damping_at_reference(db, &cfg)?[(2, 2)])
}

/// The statistics reported: name, unit, decimals, the summary.csv column.
pub const METRICS: [(&str, &str, usize, &str); 5] = [
    ("max roll", "deg", 3, "max_roll_deg"),
    ("max pitch", "deg", 3, "max_pitch_deg"),
    ("max heave acc, topside", "m/s²", 4, "max_point_heave_acc_ms2"),
    ("max sway acc, topside", "m/s²", 4, "max_point_sway_acc_ms2"),
    ("max offset", "m", 3, "max_offset_m"),
];

/// `x` with its sign and `decimals` decimals; a difference that rounds to zero is `+0.000`,
/// not `-0.000`.
fn signed(x: f64, decimals: usize) -> String {
    let s = format!("{x:+.decimals$}");
    if s[1..].bytes().all(|b| b == b'0' || b == b'.') { s.replacen('-', "+", 1) } else { s }
}

fn mean_sd(s: &Spread, decimals: usize) -> String {
    match (s.mean.is_finite(), s.std.is_finite()) {
        (false, _) => "diverged".into(),
        (true, true) => format!("{:.*} ± {:.*}", decimals, s.mean, decimals, s.std),
        (true, false) => format!("{:.*} ± n/a", decimals, s.mean),
    }
}

fn standby_section(grid: &Grid, per_seed: &[RunRow]) -> String {
    let mut o = String::from("## Standby over the seeds\n\n");
    let head = |o: &mut String, lead: &str| {
        let _ = write!(o, "| β (deg) | Tp (s) |");
        for (name, unit, ..) in METRICS {
            let _ = write!(o, " {lead}{name} ({unit}) |");
        }
        o.push_str("\n|---:|---:|");
        o.push_str(&"---|".repeat(METRICS.len()));
        o.push('\n');
    };
    let rows = || grid.headings_deg.iter().flat_map(|&b| grid.tp_s.iter().map(move |&tp| (b, tp)));
    for v in Variant::ALL {
        let _ = writeln!(o, "### `{}`\n", v.tag());
        head(&mut o, "");
        for (b, tp) in rows() {
            let id = RunId::Sensitivity { variant: v, heading_deg: b, tp_s: tp };
            let _ = write!(o, "| {b:.0} | {tp:.0} |");
            for (_, _, d, column) in METRICS {
                let _ = write!(o, " {} |", mean_sd(&spread(per_seed, id, column), d));
            }
            o.push('\n');
        }
        o.push('\n');
    }
    o.push_str(
        "## Against the baseline\n\n\
         Each cell: the variant's mean minus the baseline's, and whether the difference exceeds \
         twice its standard error √(s²/N + s_b²/N_b) (`yes`/`no`; `n/a` with one seed).\n\n",
    );
    for v in &Variant::ALL[1..] {
        let _ = writeln!(o, "### `{}` − `base`\n", v.tag());
        head(&mut o, "Δ ");
        for (b, tp) in rows() {
            let id = RunId::Sensitivity { variant: *v, heading_deg: b, tp_s: tp };
            let base = RunId::Sensitivity { variant: Variant::Baseline, heading_deg: b, tp_s: tp };
            let _ = write!(o, "| {b:.0} | {tp:.0} |");
            for (_, _, d, column) in METRICS {
                let (a, r) = (spread(per_seed, id, column), spread(per_seed, base, column));
                let cell = if a.mean.is_finite() && r.mean.is_finite() {
                    let sig = match differs(&a, &r) {
                        Some(true) => "yes",
                        Some(false) => "no",
                        None => "n/a",
                    };
                    format!("{} ({sig})", signed(a.mean - r.mean, d))
                } else {
                    "diverged".into()
                };
                let _ = write!(o, " {cell} |");
            }
            o.push('\n');
        }
        o.push('\n');
    }
    o
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_difference_that_rounds_to_zero_has_no_minus_sign() {
        assert_eq!(signed(-0.00001, 4), "+0.0000");
        assert_eq!(signed(-0.00006, 4), "-0.0001");
        assert_eq!(signed(0.02, 3), "+0.020");
        assert_eq!(signed(-1.5, 1), "-1.5");
    }

    fn db() -> HydroDatabase {
        HydroDatabase::load(&crate::dp::default_db()).unwrap()
    }

    /// The hull variant does what it is for: the coupled roll period of the standby loading
    /// falls from the baseline's 17 s into the paper's Tp range's top (9.5–10.5 s), with the
    /// mass and the hull unchanged.
    #[test]
    fn the_hull_variant_puts_the_roll_period_near_10_s() {
        let db = db();
        let roll = |v: Variant| {
            let vessel = variant_vessel(v, &Vessel::tu_barge());
            let lc = vessel.loading_condition(&db, &vessel.loading.standby).unwrap();
            assert_eq!(lc.mass_kg, db.loading_condition("standby").unwrap().mass_kg);
            coupled_natural_modes(&db, &lc).unwrap()[1].period_s
        };
        assert!(roll(Variant::Baseline) > 15.0, "{}", roll(Variant::Baseline));
        let hull = roll(Variant::Hull);
        assert!((9.5..10.5).contains(&hull), "{hull}");
        assert_eq!(roll(Variant::Slot10), roll(Variant::Baseline));
    }

    #[test]
    fn the_cases_are_every_variant_over_the_grid_with_its_vessel() {
        let opts = CampaignOptions {
            preset: crate::studies::runner::CampaignPreset::Sensitivity,
            jobs: 1,
            out: "unused".into(),
            db: "unused".into(),
            actuation: crate::dp::scenario::Actuation::Paper,
            duration_s: None,
            seed: 1,
            seeds: None,
            headings_deg: None,
            base: None,
            execution: Default::default(),
        };
        let c = cases(&opts, &Grid::full());
        assert_eq!(c.len(), 4 * 3 * 6);
        for (id, s) in &c {
            let RunId::Sensitivity { variant, heading_deg, tp_s } = *id else { panic!("{id}") };
            assert_eq!((s.environment.heading_deg, s.environment.tp_s), (heading_deg, tp_s));
            assert_eq!(s.controller, Law::Obrc);
            assert_eq!(s.vessel.damping.slot_heave_fraction_critical, slot_zeta(variant));
            assert_eq!(s.vessel.loading_override.is_empty(), variant != Variant::Hull);
        }
    }
}
