//! `hil capability`: the DP capability of the T-U barge after DNV-ST-0111 (2021), Levels 1, 2
//! and 3 (docs/CAPABILITY.md).
//!
//! - [`environment`]: Table 2-1 (wind, waves, current per capability number), the directions.
//! - [`level1`]: the standard's load formulas from main dimensions.
//! - [`level2`]: the plant's own load models at rest.
//! - this file: the static balance of either level's loads by the controller's capability
//!   solver (`controller::capability`), per heading and per condition (intact, each thruster
//!   lost, each redundancy group lost), the limiting number and wind, and the notation.
//! - [`level3`]: the time-domain rating on the campaign runner.
//! - [`report`]: `capability.csv`, `capability.json` and the polar plots.

pub mod environment;
pub mod level1;
pub mod level2;
pub mod level3;
pub mod report;

use controller::allocation::Thruster;
use controller::capability::Capability;
use nalgebra::Vector3;
use protocol::MAX_THRUSTERS;
use serde::Serialize;

use environment::{MAX_NUMBER, Weather, weather};

use crate::dp::vessel::Vessel;

/// A redundancy group: the thrusters one single failure takes out (bit k: thruster k + 1).
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Group {
    /// Its name in reports.
    pub name: String,
    /// The thrusters, as a bit mask.
    pub mask: u8,
}

/// The redundancy groups of `vessel` (its vessel file's `[[group]]`s), each named by its name
/// and thrusters, e.g. `A (1+2)`: the vessel file is the one home of the groups, so the
/// capability analysis, the faults and the on-board consequence analysis lose the same ones.
pub fn vessel_groups(vessel: &Vessel) -> Vec<Group> {
    vessel
        .groups
        .iter()
        .map(|g| {
            let ks: Vec<String> = g.thrusters.iter().map(|k| k.to_string()).collect();
            let mask = g.thrusters.iter().fold(0u8, |m, &k| m | (1u8 << (k - 1)));
            Group { name: format!("{} ({})", g.name, ks.join("+")), mask }
        })
        .collect()
}

/// Parses `--groups`: comma-separated groups of `+`-joined thruster numbers, e.g.
/// `1+2,3+4,5+6`, for a layout of `n_thrusters`.
pub fn parse_groups(text: &str, n_thrusters: usize) -> Result<Vec<Group>, String> {
    let mut out = Vec::new();
    for g in text.split(',') {
        let g = g.trim();
        if g.is_empty() {
            return Err(format!("--groups `{text}`: an empty group"));
        }
        let mut mask = 0u8;
        for t in g.split('+') {
            let k: usize = t
                .trim()
                .parse()
                .map_err(|_| format!("--groups `{text}`: `{t}` is not a thruster number"))?;
            if k == 0 || k > n_thrusters {
                return Err(format!(
                    "--groups `{text}`: thruster {k} is not one of the {n_thrusters} thrusters"
                ));
            }
            mask |= 1 << (k - 1);
        }
        out.push(Group { name: g.to_string(), mask });
    }
    Ok(out)
}

/// What is lost.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Condition {
    /// Nothing.
    Intact,
    /// One thruster (counted from 1).
    Thruster {
        /// Which.
        thruster: usize,
    },
    /// A redundancy group.
    Group {
        /// Its name.
        name: String,
        /// Its thrusters.
        mask: u8,
    },
}

impl Condition {
    /// Its name in reports and file names.
    pub fn name(&self) -> String {
        match self {
            Condition::Intact => "intact".to_string(),
            Condition::Thruster { thruster } => format!("thruster {thruster} lost"),
            Condition::Group { name, .. } => format!("group {name} lost"),
        }
    }

    /// The thrusters left of `n` thrusters.
    pub fn available(&self, n: usize) -> [bool; MAX_THRUSTERS] {
        std::array::from_fn(|k| {
            k < n
                && match self {
                    Condition::Intact => true,
                    Condition::Thruster { thruster } => k + 1 != *thruster,
                    Condition::Group { mask, .. } => mask >> k & 1 == 0,
                }
        })
    }

    /// Every condition of an analysis: intact, each thruster, each group.
    pub fn all(n_thrusters: usize, groups: &[Group]) -> Vec<Condition> {
        let mut v = vec![Condition::Intact];
        v.extend((1..=n_thrusters).map(|thruster| Condition::Thruster { thruster }));
        v.extend(groups.iter().map(|g| Condition::Group { name: g.name.clone(), mask: g.mask }));
        v
    }
}

/// The limit at one heading.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HeadingLimit {
    /// Capability heading (deg, where the environment comes from, clockwise from the bow).
    pub heading_deg: f64,
    /// The highest whole number held.
    pub number: usize,
    /// The fractional number at the limit.
    pub number_fraction: f64,
    /// The limiting wind (m/s): the wind of the fractional number.
    pub limiting_wind_ms: f64,
    /// Whether number 11 is held (the limit is then at least its wind).
    pub holds_all: bool,
    /// The thrusters' utilisation at the fractional number (1 at a limit inside the table).
    pub utilisation: f64,
    /// The binding combination: the solver's dual direction (surge, sway, yaw shares).
    pub limiting: [f64; 3],
    /// The thrusters at their rating at the limit (counted from 1).
    pub binding_thrusters: Vec<usize>,
    /// Whether every balance of the search converged.
    pub converged: bool,
}

/// One condition all round.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ConditionResult {
    /// What is lost.
    pub condition: Condition,
    /// Per heading.
    pub limits: Vec<HeadingLimit>,
}

/// Bisection steps between two whole numbers: 2⁻¹⁴ of a number, under 0.001 m/s of wind.
const BISECTION_STEPS: usize = 14;

/// The static limit at one heading: the thrusters `thr` (those `available`) balancing
/// `factor × load(w)`, counted up from number 0 to the first number not held, then bisection
/// between it and the one below (ST-0111 §2.4.4: counted up from the lowest condition).
pub fn limit_at(
    cap: &Capability<f64>,
    thr: &[Thruster<f64>],
    available: &[bool; MAX_THRUSTERS],
    heading_deg: f64,
    factor: f64,
    load: &dyn Fn(&Weather) -> [f64; 3],
) -> HeadingLimit {
    let mut converged = true;
    let mut balance = |x: f64| {
        let f = load(&weather(x));
        let tau = Vector3::new(-factor * f[0], -factor * f[1], -factor * f[2]);
        let b = cap.utilisation(&tau, available);
        converged &= b.converged;
        b
    };
    let mut held = 0.0;
    let mut failed = None;
    for n in 1..=MAX_NUMBER {
        if balance(n as f64).utilisation <= 1.0 {
            held = n as f64;
        } else {
            failed = Some(n as f64);
            break;
        }
    }
    if let Some(mut hi) = failed {
        for _ in 0..BISECTION_STEPS {
            let mid = 0.5 * (held + hi);
            if balance(mid).utilisation <= 1.0 { held = mid } else { hi = mid }
        }
    }
    let b = balance(held);
    let binding = thr
        .iter()
        .enumerate()
        .filter(|&(k, t)| {
            available.get(k).copied().unwrap_or(false)
                && b.forces
                    .get(k)
                    .is_some_and(|f| f.norm() >= 0.995 * b.utilisation * t.max_thrust_n)
        })
        .map(|(k, _)| k + 1)
        .collect();
    HeadingLimit {
        heading_deg,
        number: held.floor() as usize,
        number_fraction: held,
        limiting_wind_ms: weather(held).wind_ms,
        holds_all: failed.is_none(),
        utilisation: b.utilisation,
        limiting: [b.limiting[0], b.limiting[1], b.limiting[2]],
        binding_thrusters: binding,
        converged,
    }
}

/// Every condition at every heading of `thetas_deg` for the load `load(heading index, w)`.
pub fn analyse(
    thr: &[Thruster<f64>],
    conditions: &[Condition],
    thetas_deg: &[f64],
    factor: f64,
    load: &(dyn Fn(usize, &Weather) -> [f64; 3] + Sync),
) -> Vec<ConditionResult> {
    let cap = Capability::<f64>::new(thr);
    conditions
        .iter()
        .map(|c| {
            let available = c.available(thr.len());
            let limits = thetas_deg
                .iter()
                .enumerate()
                .map(|(k, &th)| limit_at(&cap, thr, &available, th, factor, &|w| load(k, w)))
                .collect();
            ConditionResult { condition: c.clone(), limits }
        })
        .collect()
}

/// `DP Capability-Ln(A,B,C,D)`: A the lowest number within ±30° of the bow intact, B the lowest
/// all round intact, C and D the same after the worst single failure (at each heading the
/// lowest over the redundancy groups; over the single thrusters when there are no groups).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Notation {
    /// A.
    pub a: usize,
    /// B.
    pub b: usize,
    /// C.
    pub c: usize,
    /// D.
    pub d: usize,
    /// `DP Capability-L2(A,B,C,D)`.
    pub text: String,
}

/// Whether a capability heading is within ±30° of the bow.
pub fn near_bow(heading_deg: f64) -> bool {
    let h = heading_deg.rem_euclid(360.0);
    h <= 30.0 + 1e-9 || h >= 330.0 - 1e-9
}

/// The worst-case failure at each heading: the lowest fractional number over the group
/// conditions (the single-thruster ones without groups). `None` without failure conditions.
pub fn worst_failure(results: &[ConditionResult]) -> Option<Vec<HeadingLimit>> {
    let groups: Vec<&ConditionResult> =
        results.iter().filter(|r| matches!(r.condition, Condition::Group { .. })).collect();
    let pool: Vec<&ConditionResult> = if groups.is_empty() {
        results.iter().filter(|r| matches!(r.condition, Condition::Thruster { .. })).collect()
    } else {
        groups
    };
    let first = pool.first()?;
    Some(
        (0..first.limits.len())
            .filter_map(|k| {
                pool.iter()
                    .filter_map(|r| r.limits.get(k))
                    .min_by(|a, b| a.number_fraction.total_cmp(&b.number_fraction))
                    .cloned()
            })
            .collect(),
    )
}

/// The notation of `results` at level `level`.
pub fn notation(level: u8, results: &[ConditionResult]) -> Option<Notation> {
    let intact = results.iter().find(|r| r.condition == Condition::Intact)?;
    let wcf = worst_failure(results)?;
    let lowest = |v: &[HeadingLimit], bow: bool| {
        v.iter().filter(|l| !bow || near_bow(l.heading_deg)).map(|l| l.number).min()
    };
    let (a, b) = (lowest(&intact.limits, true)?, lowest(&intact.limits, false)?);
    let (c, d) = (lowest(&wcf, true)?, lowest(&wcf, false)?);
    Some(Notation { a, b, c, d, text: format!("DP Capability-L{level}({a},{b},{c},{d})") })
}
