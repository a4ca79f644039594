//! What `hil capability` writes: `capability.csv` (one row per level, condition and heading),
//! `capability.json` (everything, with the inputs and the notation) and the polar plots.

use std::fmt::Write as _;
use std::path::Path;

use serde::Serialize;

use super::environment::weather;
use super::level1::Hull;
use super::level3::{Criterion, Level3Limit};
use super::{Condition, ConditionResult, Group, HeadingLimit, Notation, worst_failure};
use crate::results::output::atomic_write;
use crate::results::plots::{PlotError, Ring, capability_polar};
use crate::studies::run::RunFailure;

/// How a heading is read, for the files and the plots.
pub const CONVENTION: &str = "heading: where wind, waves and current come from,\n\
0° = from the bow, clockwise seen from above\n(90° = from starboard, 180° = from astern)\n\n32.6 m/s (number 11) is the table's end:\na point there holds at least that";

/// One static level.
#[derive(Debug, Clone, Serialize)]
pub struct LevelReport {
    /// 1 or 2.
    pub level: u8,
    /// The factor on the environmental loads.
    pub dynamic_factor: f64,
    /// The fraction of each thruster's rating used.
    pub thrust_factor: f64,
    /// Per condition.
    pub results: Vec<ConditionResult>,
    /// The notation.
    pub notation: Option<Notation>,
}

/// The time-domain level.
#[derive(Debug, Clone, Serialize)]
pub struct Level3Report {
    /// The law.
    pub law: &'static str,
    /// What position the law sees.
    pub estimator: crate::dp::scenario::Estimator,
    /// Where the controller ran and over what (`inproc`, `iceoryx2`, `qemu`).
    pub transport: &'static str,
    /// Statistics window per run (s).
    pub window_s: f64,
    /// The seeds.
    pub seeds: Vec<u64>,
    /// The criterion.
    pub criterion: Criterion,
    /// The bisection's tolerance (numbers).
    pub tolerance: f64,
    /// The notation over the headings rated ([`super::level3::notation`]).
    pub notation: Option<Notation>,
    /// Whether the headings rated are the whole rose (else the notation is over those only).
    pub all_round: bool,
    /// Per target.
    pub limits: Vec<Level3Limit>,
    /// Runs executed.
    pub runs: usize,
    /// Wall time of the Level 3 campaign (s): printed, not written, so that the files of a
    /// merge of shards and of the unsharded run are the same bytes.
    #[serde(skip)]
    pub wall_time_s: f64,
}

/// `capability.json`.
#[derive(Debug, Clone, Serialize)]
pub struct CapabilityReport {
    /// How a heading is read.
    pub convention: &'static str,
    /// The headings (deg).
    pub headings_deg: Vec<f64>,
    /// The redundancy groups.
    pub groups: Vec<Group>,
    /// Level 1's main dimensions.
    pub level1_hull: Hull,
    /// JONSWAP γ of the Level 2 and 3 seas.
    pub gamma: f64,
    /// Levels 1 and 2.
    pub levels: Vec<LevelReport>,
    /// Level 3, if run.
    pub level3: Option<Level3Report>,
}

/// The columns of `capability.csv`.
pub const CSV_HEAD: &str = "level,condition,heading_deg,number,number_fraction,limiting_wind_ms,\
holds_all,utilisation,limiting_surge,limiting_sway,limiting_yaw,binding_thrusters,\
seed_limit_min,seed_limit_max,ratio_to_level2";

fn row(out: &mut String, level: u8, cond: &str, l: &HeadingLimit) {
    let binding: Vec<String> = l.binding_thrusters.iter().map(|k| k.to_string()).collect();
    let _ = writeln!(
        out,
        "{level},{cond},{},{},{:.4},{:.3},{},{:.4},{:.4},{:.4},{:.4},{},,,",
        l.heading_deg,
        l.number,
        l.number_fraction,
        l.limiting_wind_ms,
        l.holds_all,
        l.utilisation,
        l.limiting[0],
        l.limiting[1],
        l.limiting[2],
        binding.join(" ")
    );
}

/// Writes `capability.csv` and `capability.json` into `dir`.
pub fn write_files(dir: &Path, r: &CapabilityReport) -> Result<(), RunFailure> {
    let mut out = format!("{CSV_HEAD}\n");
    for lv in &r.levels {
        for c in &lv.results {
            for l in &c.limits {
                row(&mut out, lv.level, &c.condition.name(), l);
            }
        }
    }
    if let Some(l3) = &r.level3 {
        for l in &l3.limits {
            let _ = writeln!(
                out,
                "3,{},{},{},{:.4},{:.3},{},,,,,,{:.4},{:.4},{:.4}",
                l.target.condition,
                l.target.heading_deg,
                l.number,
                l.number_fraction,
                l.limiting_wind_ms,
                l.failed_number.is_none(),
                l.per_seed_spread.0,
                l.per_seed_spread.1,
                l.ratio_to_level2
            );
        }
    }
    atomic_write(&dir.join("capability.csv"), out.as_bytes())?;
    let json = serde_json::to_string_pretty(r)?;
    atomic_write(&dir.join("capability.json"), format!("{json}\n").as_bytes())?;
    Ok(())
}

/// A vessel's waterline (its file's `[dimensions] waterline`) as (starboard, forward) in units
/// of the plot's outer ring, its length a fifth of the ring's diameter (small enough to leave the
/// low limits of Level 3 readable), centred at mid-length.
pub fn outline(v: &crate::dp::vessel::Vessel) -> Vec<(f64, f64)> {
    let pts = &v.dimensions.waterline;
    let (lo, hi) = pts
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| (lo.min(p[0]), hi.max(p[0])));
    if hi <= lo {
        return Vec::new();
    }
    let scale = 0.4 / (hi - lo);
    let mid = 0.5 * (lo + hi);
    pts.iter().map(|p| (p[1] * scale, (p[0] - mid) * scale)).collect()
}

fn winds(limits: &[HeadingLimit]) -> Vec<(f64, f64)> {
    limits.iter().map(|l| (l.heading_deg, l.limiting_wind_ms)).collect()
}

/// The plot of one static level: intact, each group lost and the worst single thruster.
pub fn draw_level(dir: &Path, lv: &LevelReport, outline: &[(f64, f64)]) -> Result<(), PlotError> {
    let path = dir.join(format!("capability_l{}.png", lv.level));
    let mut rings = Vec::new();
    let mut names = Vec::new();
    for c in &lv.results {
        if matches!(c.condition, Condition::Thruster { .. }) {
            continue;
        }
        names.push(c.condition.name());
        rings.push((winds(&c.limits), c.condition != Condition::Intact));
    }
    let singles: Vec<ConditionResult> = lv
        .results
        .iter()
        .filter(|c| matches!(c.condition, Condition::Thruster { .. }))
        .cloned()
        .collect();
    if let Some(w) = worst_failure(&singles) {
        names.push("worst single thruster lost".to_string());
        rings.push((winds(&w), true));
    }
    let rs: Vec<Ring> = rings
        .into_iter()
        .zip(&names)
        .enumerate()
        .map(|(i, ((points, dashed), name))| Ring {
            name,
            points,
            joined: true,
            dashed,
            spread: Vec::new(),
            colour: i,
        })
        .collect();
    let title = match &lv.notation {
        Some(n) => format!("DNV-ST-0111 Level {}: {}", lv.level, n.text),
        None => format!("DNV-ST-0111 Level {}", lv.level),
    };
    capability_polar(
        &path,
        &title,
        "limiting wind (m/s, 10-min mean at 10 m)",
        CONVENTION,
        &rs,
        outline,
    )
}

/// The Level 2 and Level 3 limits on one plot: intact and worst-case failure of each.
pub fn draw_l2_l3(
    dir: &Path,
    l2: &LevelReport,
    l3: &Level3Report,
    outline: &[(f64, f64)],
) -> Result<(), PlotError> {
    let path = dir.join("capability_l2_l3.png");
    let intact2 = l2.results.iter().find(|c| c.condition == Condition::Intact);
    let wcf2 = worst_failure(&l2.results);
    let l3_of = |intact: bool| -> Vec<&Level3Limit> {
        l3.limits.iter().filter(|l| (l.target.lost == 0) == intact).collect()
    };
    let (i3, w3) = (l3_of(true), l3_of(false));
    let grid = l2.results.first().map_or(0, |c| c.limits.len());
    let seeds = match l3.seeds.len() {
        1 => "1 seed".to_string(),
        n => format!("{n} seeds"),
    };
    let name3 = format!("Level 3 intact ({}, {seeds})", l3.law);
    let name3w = format!("Level 3 worst-case failure ({}, {seeds})", l3.law);
    let mut rs = Vec::new();
    if let Some(c) = intact2 {
        rs.push(Ring {
            name: "Level 2 intact",
            points: winds(&c.limits),
            joined: true,
            dashed: false,
            spread: Vec::new(),
            colour: 0,
        });
    }
    if let Some(w) = &wcf2 {
        rs.push(Ring {
            name: "Level 2 worst-case failure",
            points: winds(w),
            joined: true,
            dashed: true,
            spread: Vec::new(),
            colour: 1,
        });
    }
    for (name, limits, dashed, colour) in [(&name3, &i3, false, 3), (&name3w, &w3, true, 4)] {
        if limits.is_empty() {
            continue;
        }
        // the bar: the lowest and highest per-seed limit's wind
        let spread = limits
            .iter()
            .filter(|_| l3.seeds.len() > 1)
            .map(|l| {
                let (lo, hi) = l.per_seed_spread;
                (l.target.heading_deg, weather(lo).wind_ms, weather(hi).wind_ms)
            })
            .collect();
        rs.push(Ring {
            name,
            points: limits.iter().map(|l| (l.target.heading_deg, l.limiting_wind_ms)).collect(),
            joined: limits.len() >= grid,
            dashed,
            spread,
            colour,
        });
    }
    capability_polar(
        &path,
        "DNV-ST-0111 Levels 2 and 3",
        "limiting wind (m/s, 10-min mean at 10 m)",
        &format!(
            "{CONVENTION}\n\nLevel 3: the highest number every seed held;\n\
             a bar spans the seeds' own limits"
        ),
        &rs,
        outline,
    )
}
