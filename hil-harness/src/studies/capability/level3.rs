//! DNV-ST-0111 Level 3: the limit per heading from time-domain runs of the DP controller on the
//! plant with its thrusters, gusts, slow drift and sensor noise, found by bisection on the
//! capability number starting from the Level 2 answer.
//!
//! **Cases.** A case is (condition, heading, number, seed) ([`RunId::Capability`]); its
//! environment is Table 2-1 at the number, collinear from the heading ([`case_scenario`]). The
//! number is on a grid of [`NUMBER_GRID`], so a case's name fixes its environment and a rerun
//! that reaches the same case finds the same name (the runner's per-case results make a
//! resumed campaign skip it).
//!
//! **Conditions.** Intact, and the worst-case failure: at each heading the redundancy group
//! whose loss gives the lowest Level 2 limit there, lost *from the start* of the run (the plant
//! trips it at t = 0 and tells the controller, which allocates without it). From the start
//! rather than at the start of the statistics window because Level 3 rates what the vessel can
//! hold after the failure: the transient of losing a group under load is the worst-case
//! failure consequence analysis, and a trip inside the window would mix the two in one maximum.
//!
//! **Held.** A run holds when over its statistics window the position stays within
//! [`Criterion::radius_m`] of the set point and the heading within
//! [`Criterion::heading_deg`], and the plant did not diverge. Default 5 m and 3°: the Level 3
//! acceptance criterion as DPCAP47's README states it for DNV-ST-0111 (the standard's text was
//! not at hand to check it).
//!
//! **Bisection in rounds.** Each (condition, heading) keeps the highest number held by every
//! seed (`lo`) and the lowest number some seed failed (`hi`). Round 1 runs the Level 2 limit;
//! then one number up from a held `lo` or down from a failed `hi` until both are known, then
//! the midpoint, until `hi − lo` is at most the tolerance. A round is one runner execution of
//! every pending case × seed, so the rounds are where a campaign waits.
//!
//! **Shards.** The targets are shared out ([`share`]); a shard rates its own whole, its rounds
//! on the campaign runner with resume (a case whose record holds the same scenario is read, not
//! run). The merge runs [`rate`] on every target with the runner reading each case from exactly
//! one shard's records: the bisection is a function of the cases' results, so it takes the
//! same steps and gives the same limits as the unsharded run.

use std::collections::BTreeMap;

use serde::Serialize;

use super::environment::{MAX_NUMBER, weather};
use super::level2::scenario_in;
use super::{Condition, ConditionResult};
use crate::dp::scenario::{Actuation, Estimator, Law, Scenario};
use crate::dp::sensor_noise::SensorNoise;
use crate::studies::run::{ControllerKind, LinkKind, RunFailure};
use crate::studies::run_id::{RunId, capability_target};
use crate::studies::runner::{CampaignOptions, CampaignRun, execute_with};
use crate::studies::shard::Shard;

/// The grid of the numbers a case runs at.
pub const NUMBER_GRID: f64 = 0.01;
/// The most rounds of a bisection.
pub const MAX_ROUNDS: usize = 16;

/// The position criterion of a held run (its home is the verdict every run's summary carries).
pub use crate::results::verdict::Criterion;

/// The sensor noise of every case (1σ, white): a DGNSS position of 0.3 m, a gyro heading of
/// 0.05°, a yaw rate of 0.01 °/s (assumed typical values).
pub fn sensor_noise() -> SensorNoise {
    SensorNoise {
        position_noise_m: 0.3,
        heading_noise_deg: 0.05,
        yaw_rate_noise_degps: 0.01,
        noise_time_constant_s: 0.0,
    }
}

/// What a Level 3 rating needs.
#[derive(Debug, Clone)]
pub struct Level3Options {
    /// The law.
    pub law: Law,
    /// What position the law sees: the raw measurement or the wave filter's estimate.
    pub estimator: Estimator,
    /// Native or the firmware in QEMU.
    pub controller: ControllerKind,
    /// The link.
    pub link: LinkKind,
    /// The statistics window of each run (s), after the scenario's initialisation.
    pub window_s: f64,
    /// The seeds of each case.
    pub seeds: Vec<u64>,
    /// The criterion.
    pub criterion: Criterion,
    /// The bisection's tolerance (numbers).
    pub tolerance: f64,
}

/// One (condition, heading) to rate: the thrusters lost and where to start.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Target {
    /// The thrusters lost from the start (bit k: thruster k + 1; 0 intact).
    pub lost: u8,
    /// Its name in reports.
    pub condition: String,
    /// Capability heading (deg).
    pub heading_deg: f64,
    /// The Level 2 limit (fractional number).
    pub level2_number: f64,
}

impl Target {
    /// Its name, the stem of its cases' names: `cap-obrc-lost56-h090` (law, thrusters lost,
    /// heading).
    pub fn name(&self, law: Law) -> String {
        capability_target(law, self.lost, self.heading_deg)
    }
}

/// What Level 3 rates at each heading: intact, and the worst-case failure there (the group
/// whose loss gives the lowest Level 2 limit), from the Level 2 results `level2`.
pub fn targets(level2: &[ConditionResult], headings_deg: &[f64]) -> Vec<Target> {
    let mut targets = Vec::new();
    let intact = level2.iter().find(|c| c.condition == Condition::Intact);
    for &h in headings_deg {
        let at = |c: &ConditionResult| {
            c.limits.iter().find(|l| (l.heading_deg - h).abs() < 1e-9).map(|l| l.number_fraction)
        };
        if let Some(x) = intact.and_then(at) {
            targets.push(Target {
                lost: 0,
                condition: "intact".into(),
                heading_deg: h,
                level2_number: x,
            });
        }
        let worst = level2
            .iter()
            .filter_map(|c| match &c.condition {
                Condition::Group { name, mask } => at(c).map(|x| (x, name.clone(), *mask)),
                _ => None,
            })
            .min_by(|p, q| p.0.total_cmp(&q.0));
        if let Some((x, name, mask)) = worst {
            targets.push(Target {
                lost: mask,
                condition: format!("worst-case failure (group {name} lost)"),
                heading_deg: h,
                level2_number: x,
            });
        }
    }
    targets
}

/// The targets a shard rates: the k-th of the targets in the order of their names goes to
/// shard k mod N. A shard rates its targets whole (every round of their bisections), so the
/// shards never wait for one another; a target's cases, and so their randomness, depend only on
/// the target and the seeds, never on the shard.
pub fn share(law: Law, targets: &[Target], shard: Shard) -> Vec<Target> {
    let names: Vec<String> = targets.iter().map(|t| t.name(law)).collect();
    targets.iter().zip(shard.runs(&names)).filter(|p| p.1).map(|p| p.0.clone()).collect()
}

/// A case's number on the grid.
fn on_grid(x: f64) -> f64 {
    ((x / NUMBER_GRID).round() * NUMBER_GRID).clamp(0.0, MAX_NUMBER as f64)
}

/// The scenario of one case.
pub fn case_scenario(
    opts: &Level3Options,
    t: &Target,
    number: f64,
    seed: u64,
) -> Result<Scenario, RunFailure> {
    let mut s = scenario_in(&weather(number), t.heading_deg);
    s.controller = opts.law;
    s.estimator = opts.estimator;
    s.actuation = Actuation::Thrusters;
    if opts.law == Law::Obrc {
        s.obrc = crate::studies::thrusters::tuned_obrc();
    }
    s.environment.wind_gusts = true;
    s.sensors = sensor_noise();
    s.duration_s = s.init_s + opts.window_s;
    s.seed = seed;
    if t.lost != 0 {
        let ks: Vec<String> =
            (0..8).filter(|k| t.lost >> k & 1 == 1).map(|k| (k + 1).to_string()).collect();
        let spec = format!("thruster-trip:{}@0", ks.join("+"));
        s.faults
            .push(spec.parse().map_err(|source| RunFailure::Fault { spec: spec.clone(), source })?);
    }
    Ok(s)
}

/// Whether a run held the criterion.
pub fn held(r: &CampaignRun, c: &Criterion) -> bool {
    let s = &r.outcome.summary;
    s.diverged_at_s.is_none()
        && s.stats.max_offset_m <= c.radius_m
        && s.stats.max_heading_error_deg <= c.heading_deg
}

/// One run of a rating.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CaseResult {
    /// The number.
    pub number: f64,
    /// The seed.
    pub seed: u64,
    /// Whether it held.
    pub held: bool,
    /// Its maximum offset (m).
    pub max_offset_m: f64,
    /// Its maximum heading error (deg).
    pub max_heading_error_deg: f64,
    /// Its run's name.
    pub run: String,
}

/// The Level 3 limit of one target.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Level3Limit {
    /// What was rated.
    pub target: Target,
    /// The highest number every seed held (0 if none was).
    pub number_fraction: f64,
    /// Its whole number.
    pub number: usize,
    /// Its wind (m/s).
    pub limiting_wind_ms: f64,
    /// The lowest number some seed failed (`None`: number 11 held).
    pub failed_number: Option<f64>,
    /// Per seed, the highest number it held below the lowest it failed: the spread of the limit
    /// over seeds (min, max).
    pub per_seed_spread: (f64, f64),
    /// Level 3 over Level 2 (fractional numbers).
    pub ratio_to_level2: f64,
    /// Every run of the bisection.
    pub cases: Vec<CaseResult>,
}

/// The bisection of one target.
#[derive(Debug, Clone)]
struct Search {
    lo: f64,
    hi: Option<f64>,
    tested_lo: bool,
    cases: Vec<CaseResult>,
}

impl Search {
    /// The next number to run, `None` when done.
    fn next(&self, t: &Target, tol: f64) -> Option<f64> {
        let start = on_grid(t.level2_number);
        let x = match (self.tested_lo, self.hi) {
            (false, None) => start,
            (true, None) if self.lo >= MAX_NUMBER as f64 => return None,
            (true, None) => on_grid(self.lo + 1.0),
            (_, Some(hi)) if hi - self.lo <= tol + 1e-9 => return None,
            (false, Some(hi)) => on_grid((hi - 1.0).max(0.0)),
            (true, Some(hi)) => on_grid(0.5 * (self.lo + hi)),
        };
        // a number already decided, or calm (held without a run), ends the search
        (x > self.lo + 1e-9 && self.hi.is_none_or(|h| x < h - 1e-9)).then_some(x)
    }
}

/// Rates every target by bisection, each round one execution of the campaign runner into
/// `campaign.out/runs/`.
pub fn rate(
    campaign: &CampaignOptions,
    opts: &Level3Options,
    targets: &[Target],
) -> Result<Vec<Level3Limit>, RunFailure> {
    let mut searches: Vec<Search> = targets
        .iter()
        .map(|_| Search { lo: 0.0, hi: None, tested_lo: false, cases: Vec::new() })
        .collect();
    for round in 1..=MAX_ROUNDS {
        let mut list = Vec::new();
        let mut owner = BTreeMap::new();
        for (i, (t, s)) in targets.iter().zip(&searches).enumerate() {
            let Some(x) = s.next(t, opts.tolerance) else { continue };
            for &seed in &opts.seeds {
                let id = RunId::Capability {
                    law: opts.law,
                    lost: t.lost,
                    heading_deg: t.heading_deg,
                    number: x,
                    seed,
                };
                owner.insert(id.to_string(), (i, x));
                list.push((id, case_scenario(opts, t, x, seed)?));
            }
        }
        if list.is_empty() {
            break;
        }
        let stage = format!("level 3 round {round}");
        let runs = execute_with(campaign, &list, &stage, &opts.controller, opts.link)?;
        let mut all_held: BTreeMap<usize, (f64, bool)> = BTreeMap::new();
        for r in &runs {
            let name = r.id.to_string();
            let Some(&(i, x)) = owner.get(&name) else { continue };
            let RunId::Capability { seed, .. } = r.id else { continue };
            let ok = held(r, &opts.criterion);
            let st = &r.outcome.summary.stats;
            if let Some(s) = searches.get_mut(i) {
                s.cases.push(CaseResult {
                    number: x,
                    seed,
                    held: ok,
                    max_offset_m: st.max_offset_m,
                    max_heading_error_deg: st.max_heading_error_deg,
                    run: name,
                });
            }
            all_held.entry(i).and_modify(|e| e.1 &= ok).or_insert((x, ok));
        }
        for (i, (x, ok)) in all_held {
            if let Some(s) = searches.get_mut(i) {
                if ok {
                    s.lo = x;
                    s.tested_lo = true;
                } else {
                    s.hi = Some(x);
                }
            }
        }
    }
    Ok(targets.iter().zip(searches).map(|(t, s)| limit_of(t, s, &opts.seeds)).collect())
}

/// The limit, spread and ratio of a finished search.
fn limit_of(t: &Target, s: Search, seeds: &[u64]) -> Level3Limit {
    let per_seed: Vec<f64> = seeds
        .iter()
        .map(|&seed| {
            let mine = s.cases.iter().filter(|c| c.seed == seed);
            let fail =
                mine.clone().filter(|c| !c.held).map(|c| c.number).fold(f64::INFINITY, f64::min);
            mine.filter(|c| c.held && c.number < fail).map(|c| c.number).fold(0.0, f64::max)
        })
        .collect();
    let spread = (
        per_seed.iter().copied().fold(f64::INFINITY, f64::min),
        per_seed.iter().copied().fold(0.0, f64::max),
    );
    Level3Limit {
        target: t.clone(),
        number_fraction: s.lo,
        number: s.lo.floor() as usize,
        limiting_wind_ms: weather(s.lo).wind_ms,
        failed_number: s.hi,
        per_seed_spread: spread,
        ratio_to_level2: if t.level2_number > 0.0 { s.lo / t.level2_number } else { f64::NAN },
        cases: s.cases,
    }
}

/// `DP Capability-L3(A,B,C,D)` of the rated targets, as the static levels' [`super::notation`]
/// (A, B intact within ±30° of the bow and all round; C, D the same after the worst-case
/// failure), over the headings rated only: `None` when no heading within ±30° of the bow, or no
/// failure, was rated. With fewer headings than the rose it is an upper bound of the rose's.
pub fn notation(limits: &[Level3Limit]) -> Option<super::Notation> {
    let lowest = |intact: bool, bow: bool| {
        limits
            .iter()
            .filter(|l| (l.target.lost == 0) == intact)
            .filter(|l| !bow || super::near_bow(l.target.heading_deg))
            .map(|l| l.number)
            .min()
    };
    let (a, b) = (lowest(true, true)?, lowest(true, false)?);
    let (c, d) = (lowest(false, true)?, lowest(false, false)?);
    Some(super::Notation { a, b, c, d, text: format!("DP Capability-L3({a},{b},{c},{d})") })
}
