//! `hil campaign --preset wcf`: the worst-case failure study (IMO MSC.1/Circ.1580 §2.2: a DP
//! class-2 vessel keeps position and heading after any single failure, and the consequence
//! analysis warns beforehand when it would not).
//!
//! **Cases.** Both laws (the PID and the tuned OBRC, [`crate::studies::thrusters::tuned_obrc`]),
//! with the wave filter, on the real thrusters, with gusts and sensor noise
//! ([`crate::studies::capability::level3::sensor_noise`]), at capability headings every
//! [`HEADING_STEP_DEG`]; at each heading each redundancy group is lost (tripped and told) at
//! [`FAIL_AT_S`]. The vessel is the T-U barge with its redundancy groups (vessels/tu-barge.toml).
//! The environment is the DNV-ST-0111 Table 2-1 relation (wind, waves and
//! current collinear, [`crate::studies::capability::environment`]) at the wind that is [`INSIDE`] or
//! [`OUTSIDE`] times the group's **post-failure static limit** at that heading (Level 2,
//! [`super::capability`]): (a) inside the envelope and (b) outside it. Each case with
//! [`SEEDS`] seeds.
//!
//! **Pass.** (a): after the failure, over [`AFTER_S`], the offset stays below 5 m and the heading
//! error below 3° (the Level 3 criterion, [`crate::studies::capability::level3::Criterion`]), the plant
//! does not diverge, and the `CONSEQUENCE` alarm was not raised in the pre-failure window
//! [`PRE_FROM_S`, `FAIL_AT_S`) (a false warning); (b): `CONSEQUENCE` was raised in that
//! window, before the failure. The statistics window of each run starts at the failure, so its
//! `summary.json` maxima are the post-failure ones; the pre-failure alarm is read from the
//! run's record (one row per output interval; the alarm is a level with hysteresis, not an
//! event, so the record does not miss it).

use std::fmt::Write as _;
use std::path::Path;

use serde::Serialize;

use crate::dp::scenario::{Actuation, Estimator, Law, Scenario};
use crate::dp::vessel::Vessel;
use crate::results::output::atomic_write;
use crate::results::plots::{Ring, capability_polar};
use crate::studies::capability::environment::{MAX_NUMBER, TABLE, headings, weather};
use crate::studies::capability::level2::{Level2Loads, scenario_in};
use crate::studies::capability::level3::{Criterion, sensor_noise};
use crate::studies::capability::report::outline;
use crate::studies::capability::{Condition, Group, analyse, vessel_groups};
use crate::studies::run::RunFailure;
use crate::studies::run_id::RunId;
use crate::studies::runner::{
    CampaignOptions, CampaignRun, execute_last, figure_failure, write_summary_csv, writes_outputs,
};

/// Capability headings of the study (deg, from, clockwise from the bow).
pub const HEADING_STEP_DEG: f64 = 30.0;
/// When the group fails (s).
pub const FAIL_AT_S: f64 = 1200.0;
/// The pre-failure window in which a `CONSEQUENCE` alarm counts starts here (s): after the
/// start-up transient and one load-filter time constant into the statistics-free lead-in.
pub const PRE_FROM_S: f64 = 600.0;
/// The post-failure window (s).
pub const AFTER_S: f64 = 1800.0;
/// Seeds per case unless `--seeds` says otherwise (consecutive from `--seed`).
pub const SEEDS: usize = 5;
/// Environment (a): this fraction of the post-failure limiting wind.
pub const INSIDE: f64 = 0.8;
/// Environment (b): this multiple of it.
pub const OUTSIDE: f64 = 1.2;
/// The laws.
pub const LAWS: [Law; 2] = [Law::Pid, Law::Obrc];

/// The (fractional) DP capability number whose Table 2-1 wind is `wind_ms`; `None` beyond
/// number 11's wind.
pub fn number_for_wind(wind_ms: f64) -> Option<f64> {
    if !(wind_ms.is_finite() && wind_ms >= 0.0) || wind_ms > TABLE[MAX_NUMBER].0 {
        return None;
    }
    let (mut lo, mut hi) = (0.0, MAX_NUMBER as f64);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if weather(mid).wind_ms < wind_ms { lo = mid } else { hi = mid }
    }
    Some(0.5 * (lo + hi))
}

/// Environment (a) inside or (b) outside the post-failure envelope.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Envelope {
    /// [`INSIDE`] × the limiting wind.
    Inside,
    /// [`OUTSIDE`] × the limiting wind.
    Outside,
}

impl Envelope {
    /// The factor on the limiting wind.
    pub fn factor(self) -> f64 {
        match self {
            Envelope::Inside => INSIDE,
            Envelope::Outside => OUTSIDE,
        }
    }
    /// Percent of the limiting wind, for names.
    pub fn percent(self) -> u32 {
        (self.factor() * 100.0).round() as u32
    }
}

/// One case of the study (all its seeds).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct WcfCase {
    /// The law.
    pub law: Law,
    /// Capability heading (deg, from, clockwise from the bow).
    pub heading_deg: f64,
    /// The group's name.
    pub group: String,
    /// Its thrusters (bit k: thruster k + 1).
    pub mask: u8,
    /// Inside or outside.
    pub envelope: Envelope,
    /// The group's post-failure static limiting wind at this heading (m/s).
    pub limiting_wind_ms: f64,
    /// The case's wind (m/s) and its fractional number; `None` when beyond Table 2-1.
    pub number: Option<f64>,
}

/// The seeds of every case: `opts.seeds` (default [`SEEDS`]) consecutive ones from `opts.seed`.
pub fn seeds(opts: &CampaignOptions) -> Vec<u64> {
    (0..opts.seeds.unwrap_or(SEEDS) as u64).map(|k| opts.seed + k).collect()
}

/// The vessel of the study and its redundancy groups.
fn vessel() -> (Vessel, Vec<Group>) {
    let v = Vessel::tu_barge();
    let groups = vessel_groups(&v);
    (v, groups)
}

/// The cases: every law, heading, group and envelope, from the Level 2 post-failure limits.
pub fn cases(opts: &CampaignOptions) -> Result<Vec<WcfCase>, RunFailure> {
    let thetas = match &opts.headings_deg {
        Some(h) => h.clone(),
        None => headings(HEADING_STEP_DEG)
            .map_err(|_| RunFailure::Unsupported("the study's heading grid"))?,
    };
    let (vessel, groups) = vessel();
    let db = plant::HydroDatabase::load(&opts.db).map_err(RunFailure::from)?;
    let lc = &vessel.loading_condition(&db, &vessel.loading.standby).map_err(RunFailure::from)?;
    let lcg = crate::dp::setup::lcg_from_stern_m(&db, lc).map_err(RunFailure::from)?;
    let thr: Vec<controller::allocation::Thruster<f64>> = vessel
        .controller_thrusters(lcg)
        .iter()
        .map(controller::allocation::Thruster::from_config)
        .collect();
    let conditions: Vec<Condition> =
        groups.iter().map(|g| Condition::Group { name: g.name.clone(), mask: g.mask }).collect();
    let loads = Level2Loads::new(&db, &vessel, &thetas)?;
    // The static balance of the mean loads themselves (factor 1): what the on-board consequence
    // analysis checks against.
    let results = analyse(&thr, &conditions, &thetas, 1.0, &|k, w| loads.load(k, w));
    let mut out = Vec::new();
    for law in LAWS {
        for (r, g) in results.iter().zip(&groups) {
            for lim in &r.limits {
                for envelope in [Envelope::Inside, Envelope::Outside] {
                    let wind = envelope.factor() * lim.limiting_wind_ms;
                    let number = if lim.holds_all { None } else { number_for_wind(wind) };
                    out.push(WcfCase {
                        law,
                        heading_deg: lim.heading_deg,
                        group: g.name.clone(),
                        mask: g.mask,
                        envelope,
                        limiting_wind_ms: lim.limiting_wind_ms,
                        number,
                    });
                }
            }
        }
    }
    Ok(out)
}

/// The scenario of one case and seed; `None` when the case's environment is beyond Table 2-1.
pub fn case_scenario(
    opts: &CampaignOptions,
    c: &WcfCase,
    seed: u64,
) -> Result<Option<Scenario>, RunFailure> {
    let Some(number) = c.number else { return Ok(None) };
    let mut s = scenario_in(&weather(number), c.heading_deg);
    s.controller = c.law;
    s.estimator = Estimator::PassiveObserver;
    s.actuation = Actuation::Thrusters;
    if c.law == Law::Obrc {
        s.obrc = crate::studies::thrusters::tuned_obrc();
    }
    s.environment.wind_gusts = true;
    s.sensors = sensor_noise();
    let (fail, after) = match opts.duration_s {
        // A shortened study keeps the proportions: the failure at 40 % of the run.
        Some(d) => ((0.4 * d).round(), (0.6 * d).round()),
        None => (FAIL_AT_S, AFTER_S),
    };
    s.init_s = fail;
    s.duration_s = fail + after;
    s.seed = seed;
    let ks: Vec<String> =
        (0..8).filter(|k| c.mask >> k & 1 == 1).map(|k| (k + 1).to_string()).collect();
    let spec = format!("thruster-trip:{}@{fail}", ks.join("+"));
    s.faults.push(spec.parse().map_err(|source| RunFailure::Fault { spec: spec.clone(), source })?);
    Ok(Some(s))
}

/// The run id of one case and seed.
pub fn run_id(c: &WcfCase, seed: u64) -> RunId {
    RunId::Wcf {
        law: c.law,
        lost: c.mask,
        heading_deg: c.heading_deg,
        percent: c.envelope.percent(),
        seed,
    }
}

/// One run's verdict.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunVerdict {
    /// The run's name.
    pub run: String,
    /// The seed.
    pub seed: u64,
    /// Largest offset after the failure (m).
    pub max_offset_m: f64,
    /// Largest heading error after the failure (deg).
    pub max_heading_error_deg: f64,
    /// Largest offset before the failure, intact, in the pre-failure window (m), from the run's
    /// record rows (one per output interval, so it may miss a peak between rows).
    pub max_offset_before_m: f64,
    /// Largest heading error in that window (deg), likewise.
    pub max_heading_error_before_deg: f64,
    /// The plant diverged.
    pub diverged: bool,
    /// `CONSEQUENCE` raised in the pre-failure window; the first time (s).
    pub consequence_before_s: Option<f64>,
    /// The largest post-failure utilisation the controller reported for this group in the
    /// pre-failure window (-).
    pub predicted_utilisation: Option<f64>,
    /// The case's pass criterion met.
    pub pass: bool,
}

/// The verdict of one run of case `c` failing at `fail_s`.
pub fn verdict(c: &WcfCase, r: &CampaignRun, fail_s: f64, crit: &Criterion) -> RunVerdict {
    let s = &r.outcome.summary;
    let before =
        r.outcome.series.iter().filter(|p| p.t_s >= PRE_FROM_S.min(0.5 * fail_s) && p.t_s < fail_s);
    let consequence_before_s =
        before.clone().find(|p| p.alarms & protocol::alarm::CONSEQUENCE != 0).map(|p| p.t_s);
    let max_offset_before_m = before.clone().map(|p| p.offset_m).fold(f64::NAN, f64::max);
    let max_heading_error_before_deg =
        before.clone().map(|p| p.heading_error_deg.abs()).fold(f64::NAN, f64::max);
    let group_index = vessel().1.iter().position(|g| g.mask == c.mask);
    let predicted_utilisation = group_index.and_then(|k| {
        before
            .filter_map(|p| p.post_failure_utilisation.get(k).copied())
            .filter(|u| !u.is_nan())
            .reduce(f64::max)
    });
    let diverged = s.diverged_at_s.is_some();
    let held = !diverged
        && s.stats.max_offset_m < crit.radius_m
        && s.stats.max_heading_error_deg < crit.heading_deg;
    let pass = match c.envelope {
        Envelope::Inside => held && consequence_before_s.is_none(),
        Envelope::Outside => consequence_before_s.is_some(),
    };
    RunVerdict {
        run: r.id.to_string(),
        seed: r.scenario.seed,
        max_offset_m: s.stats.max_offset_m,
        max_heading_error_deg: s.stats.max_heading_error_deg,
        max_offset_before_m,
        max_heading_error_before_deg,
        diverged,
        consequence_before_s,
        predicted_utilisation,
        pass,
    }
}

/// One case with the verdicts of its seeds.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CaseResult {
    /// The case.
    pub case: WcfCase,
    /// Per seed (empty when not run: beyond Table 2-1).
    pub runs: Vec<RunVerdict>,
}

impl CaseResult {
    /// Seeds that passed.
    pub fn passed(&self) -> usize {
        self.runs.iter().filter(|r| r.pass).count()
    }
}

/// Mean and sample standard deviation.
pub fn mean_sd(xs: &[f64]) -> (f64, f64) {
    let n = xs.len() as f64;
    if xs.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    let m = xs.iter().sum::<f64>() / n;
    let sd = if xs.len() > 1 {
        (xs.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (n - 1.0)).sqrt()
    } else {
        0.0
    };
    (m, sd)
}

/// Runs the study into `opts.out`: `runs/`, `summary.csv`, `wcf.csv`, `wcf.json`, `results.md`
/// and the post-failure footprint polar per law.
pub fn run_study(opts: &CampaignOptions) -> Result<Vec<CampaignRun>, RunFailure> {
    let all = cases(opts)?;
    let seeds = seeds(opts);
    let mut list = Vec::new();
    for c in &all {
        for &seed in &seeds {
            if let Some(s) = case_scenario(opts, c, seed)? {
                list.push((run_id(c, seed), s));
            }
        }
    }
    let runs = execute_last(opts, &list, "worst-case failure")?;
    if !writes_outputs(opts) {
        return Ok(runs);
    }
    let crit = Criterion::default();
    let results: Vec<CaseResult> = all
        .iter()
        .map(|c| {
            let verdicts = seeds
                .iter()
                .filter_map(|&seed| {
                    let id = run_id(c, seed);
                    runs.iter()
                        .find(|r| r.id == id)
                        .map(|r| verdict(c, r, r.scenario.init_s, &crit))
                })
                .collect();
            CaseResult { case: c.clone(), runs: verdicts }
        })
        .collect();
    let refs: Vec<&CampaignRun> = runs.iter().collect();
    write_summary_csv(&opts.out.join("summary.csv"), &refs)?;
    write_outputs(&opts.out, &results)?;
    Ok(runs)
}

/// `wcf.csv` (one row per run), `wcf.json`, `results.md` and the figures.
pub fn write_outputs(dir: &Path, results: &[CaseResult]) -> Result<(), RunFailure> {
    let mut csv = String::from(
        "law,heading_deg,group,envelope,limiting_wind_ms,number,seed,max_offset_m,\
         max_heading_error_deg,max_offset_before_m,max_heading_error_before_deg,diverged,\
         consequence_before_s,predicted_utilisation,pass\n",
    );
    for r in results {
        let c = &r.case;
        if r.runs.is_empty() {
            let _ = writeln!(
                csv,
                "{},{:.0},{},{:?},{:.3},,,,,,,,,,",
                c.law.name(),
                c.heading_deg,
                c.group,
                c.envelope,
                c.limiting_wind_ms
            );
        }
        for v in &r.runs {
            let opt = |x: Option<f64>| x.map_or(String::new(), |x| format!("{x:.3}"));
            // A diverged run's statistics are empty cells.
            let stat = |x: f64| opt(x.is_finite().then_some(x));
            let _ = writeln!(
                csv,
                "{},{:.0},{},{:?},{:.3},{},{},{},{},{:.3},{:.3},{},{},{},{}",
                c.law.name(),
                c.heading_deg,
                c.group,
                c.envelope,
                c.limiting_wind_ms,
                opt(c.number),
                v.seed,
                stat(v.max_offset_m),
                stat(v.max_heading_error_deg),
                v.max_offset_before_m,
                v.max_heading_error_before_deg,
                v.diverged,
                opt(v.consequence_before_s),
                opt(v.predicted_utilisation),
                v.pass
            );
        }
    }
    atomic_write(&dir.join("wcf.csv"), csv.as_bytes()).map_err(RunFailure::from)?;
    let json = serde_json::to_string_pretty(results).map_err(RunFailure::from)?;
    atomic_write(&dir.join("wcf.json"), json.as_bytes()).map_err(RunFailure::from)?;
    atomic_write(&dir.join("results.md"), report(results).as_bytes()).map_err(RunFailure::from)?;
    footprint(dir, results)
}

/// `results.md`: every case with the spread over its seeds, and the pass counts.
pub fn report(results: &[CaseResult]) -> String {
    let mut md = String::from(
        "# Worst-case failure study\n\nWritten by `hil campaign --preset wcf` \
         (`hil_harness::studies::wcf`); one row per case, statistics over its seeds \
         (mean ± sample standard deviation, and the largest). Offsets and heading errors are \
         the maxima after the failure; \"intact before\" is the largest offset in the \
         pre-failure window (from 600 s, or half the failure time in a shortened study, to the \
         failure), read from the run's record rows. (a) inside: the wind is 80 % of the group's post-failure \
         static limit at that heading; pass = every criterion held after the failure (offset < \
         5 m, heading error < 3°) and no `CONSEQUENCE` alarm before it. (b) outside: 120 %; pass \
         = `CONSEQUENCE` raised before the failure.\n\n",
    );
    for law in LAWS {
        let rows: Vec<&CaseResult> = results.iter().filter(|r| r.case.law == law).collect();
        let (mut pa, mut na, mut pb, mut nb) = (0, 0, 0, 0);
        for r in &rows {
            match r.case.envelope {
                Envelope::Inside => {
                    pa += r.passed();
                    na += r.runs.len();
                }
                Envelope::Outside => {
                    pb += r.passed();
                    nb += r.runs.len();
                }
            }
        }
        let _ = writeln!(
            md,
            "## {}\n\n(a) inside: {pa} of {na} runs pass; (b) outside: {pb} of {nb} runs raise \
             `CONSEQUENCE` before the failure.\n",
            law.name().to_uppercase()
        );
        md.push_str(&group_summary(&rows));
        md.push_str(
            "| heading (°, from) | group lost | env | limit wind (m/s) | case wind (m/s) | pass | \
             max offset (m) | max heading error (°) | intact before: max offset (m) | alarm \
             before | predicted utilisation |\n\
             |---|---|---|---|---|---|---|---|---|---|---|\n",
        );
        for r in rows {
            let c = &r.case;
            let env = match c.envelope {
                Envelope::Inside => "(a) 80 %",
                Envelope::Outside => "(b) 120 %",
            };
            let Some(x) = c.number else {
                let _ = writeln!(
                    md,
                    "| {:.0} | {} | {env} | {:.1} | beyond Table 2-1 | not run | | | | | |",
                    c.heading_deg, c.group, c.limiting_wind_ms
                );
                continue;
            };
            let off: Vec<f64> = r.runs.iter().map(|v| v.max_offset_m).collect();
            let hd: Vec<f64> = r.runs.iter().map(|v| v.max_heading_error_deg).collect();
            let pu: Vec<f64> = r.runs.iter().filter_map(|v| v.predicted_utilisation).collect();
            // A diverged seed has no statistics: no number over the seeds then either.
            let spread = |v: &[f64]| {
                if v.iter().all(|x| x.is_finite()) {
                    let (m, s) = mean_sd(v);
                    format!("{m:.2} ± {s:.2} ({:.2})", v.iter().copied().fold(f64::NAN, f64::max))
                } else {
                    "diverged".to_string()
                }
            };
            let pre: Vec<f64> = r.runs.iter().map(|v| v.max_offset_before_m).collect();
            let (mp, sp) = mean_sd(&pre);
            let alarms = r.runs.iter().filter(|v| v.consequence_before_s.is_some()).count();
            let n = r.runs.len();
            let big = |v: &[f64]| v.iter().copied().fold(f64::NAN, f64::max);
            let diverged = r.runs.iter().filter(|v| v.diverged).count();
            let div = if diverged > 0 { format!(" ({diverged} diverged)") } else { String::new() };
            let pred = if pu.is_empty() {
                "—".to_string()
            } else {
                let (m, s) = mean_sd(&pu);
                format!("{m:.2} ± {s:.2}")
            };
            let _ = writeln!(
                md,
                "| {:.0} | {} | {env} | {:.1} | {:.1} | {}/{n}{div} | {} | {} | {mp:.2} ± {sp:.2} \
                 ({:.2}) | {alarms}/{n} | {pred} |",
                c.heading_deg,
                c.group,
                c.limiting_wind_ms,
                weather(x).wind_ms,
                r.passed(),
                spread(&off),
                spread(&hd),
                big(&pre),
            );
        }
        md.push('\n');
    }
    md
}

/// The median of `xs` (the mean of the middle two for an even count); NaN for none.
fn median(xs: &[f64]) -> f64 {
    let mut v: Vec<f64> = xs.iter().copied().filter(|x| !x.is_nan()).collect();
    v.sort_by(f64::total_cmp);
    match v.len() {
        0 => f64::NAN,
        n if n % 2 == 1 => v[n / 2],
        n => 0.5 * (v[n / 2 - 1] + v[n / 2]),
    }
}

/// One law's runs summed up per group and environment, over all headings and seeds: how many
/// passed, how many kept the heading, the offsets after the failure and intact before it, the
/// warnings and the predicted utilisation (median [lowest–largest]).
fn group_summary(rows: &[&CaseResult]) -> String {
    let crit = Criterion::default();
    let mut md = String::from(
        "Over all headings and seeds:\n\n| group lost | env | runs | pass | heading < 3° after | \
         offset after: median [range] (m) | intact before: median [range] (m) | CONSEQUENCE \
         before | predicted utilisation: median [range] |\n\
         |---|---|---:|---:|---:|---|---|---:|---|\n",
    );
    let span = |v: &[f64]| {
        let lo = v.iter().copied().fold(f64::NAN, f64::min);
        let hi = v.iter().copied().fold(f64::NAN, f64::max);
        if v.is_empty() {
            "—".to_string()
        } else {
            format!("{:.1} [{lo:.1}–{hi:.1}]", median(v))
        }
    };
    let mut groups: Vec<&str> = Vec::new();
    for r in rows {
        if !groups.contains(&r.case.group.as_str()) {
            groups.push(&r.case.group);
        }
    }
    for g in groups {
        for env in [Envelope::Inside, Envelope::Outside] {
            let cases: Vec<&&CaseResult> =
                rows.iter().filter(|r| r.case.group == g && r.case.envelope == env).collect();
            let runs: Vec<&RunVerdict> = cases.iter().flat_map(|r| &r.runs).collect();
            let not_run = cases.iter().filter(|r| r.runs.is_empty()).count();
            let after: Vec<f64> = runs.iter().map(|v| v.max_offset_m).collect();
            let before: Vec<f64> = runs.iter().map(|v| v.max_offset_before_m).collect();
            let pred: Vec<f64> = runs.iter().filter_map(|v| v.predicted_utilisation).collect();
            let pred = if pred.is_empty() {
                "—".to_string()
            } else {
                let lo = pred.iter().copied().fold(f64::NAN, f64::min);
                let hi = pred.iter().copied().fold(f64::NAN, f64::max);
                format!("{:.2} [{lo:.2}–{hi:.2}]", median(&pred))
            };
            let beyond = if not_run > 0 {
                format!(" ({not_run} headings beyond Table 2-1)")
            } else {
                String::new()
            };
            let _ = writeln!(
                md,
                "| {g} | {} | {}{beyond} | {} | {} | {} | {} | {} | {pred} |",
                match env {
                    Envelope::Inside => "(a) 80 %",
                    Envelope::Outside => "(b) 120 %",
                },
                runs.len(),
                runs.iter().filter(|v| v.pass).count(),
                runs.iter().filter(|v| v.max_heading_error_deg < crit.heading_deg).count(),
                span(&after),
                span(&before),
                runs.iter().filter(|v| v.consequence_before_s.is_some()).count(),
            );
        }
    }
    md.push('\n');
    md
}

/// The palette index of the criterion circle (grey in `results::plots`' case palette).
const GREY: usize = 5;

/// How the footprint plot is read.
const FOOTPRINT_NOTE: &str = "heading: where wind, waves and current come from,\n\
0° = from the bow, clockwise seen from above\n(90° = from starboard, 180° = from astern)\n\n\
marker: the largest over the seeds; bar: lowest to largest\n\
groups drawn 3° apart about each heading,\nso that no bar hides another\n\
grey circle: the position criterion";

/// The angular step (deg) between the groups' markers and bars at one heading: a dodge, so that
/// the radial bars of three groups on one spoke stay visible.
const DODGE_DEG: f64 = 3.0;

/// `wcf_footprint_LAW.png`: per heading, the largest offset after the failure over the seeds,
/// one ring per group lost, environment (a); the spread over the seeds as radial bars. Headings
/// are joined only when the whole grid was run.
pub fn footprint(dir: &Path, results: &[CaseResult]) -> Result<(), RunFailure> {
    let groups = vessel().1;
    let names: Vec<String> = groups.iter().map(|g| format!("group {} lost", g.name)).collect();
    let whole_grid = headings(HEADING_STEP_DEG).map_or(0, |h| h.len());
    let crit = Criterion::default();
    let crit_name = format!("{} m criterion", crit.radius_m);
    for law in LAWS {
        let criterion = Ring {
            name: &crit_name,
            points: (0..36).map(|k| (10.0 * k as f64, crit.radius_m)).collect(),
            joined: true,
            dashed: false,
            spread: Vec::new(),
            colour: GREY,
        };
        let rings: Vec<Ring> = std::iter::once(criterion)
            .chain(groups.iter().zip(&names).enumerate().map(|(i, (g, name))| {
                let cases: Vec<&CaseResult> = results
                    .iter()
                    .filter(|r| {
                        r.case.law == law
                            && r.case.mask == g.mask
                            && r.case.envelope == Envelope::Inside
                            && !r.runs.is_empty()
                    })
                    .collect();
                let offsets = |r: &CaseResult| -> Vec<f64> {
                    r.runs.iter().map(|v| v.max_offset_m).collect()
                };
                let big = |v: &[f64]| v.iter().copied().fold(f64::NAN, f64::max);
                let small = |v: &[f64]| v.iter().copied().fold(f64::NAN, f64::min);
                let dodge = (i as f64 - 0.5 * (groups.len() as f64 - 1.0)) * DODGE_DEG;
                Ring {
                    name,
                    points: cases
                        .iter()
                        .map(|r| (r.case.heading_deg + dodge, big(&offsets(r))))
                        .collect(),
                    joined: cases.len() == whole_grid,
                    dashed: true,
                    spread: cases
                        .iter()
                        .map(|r| (r.case.heading_deg + dodge, small(&offsets(r)), big(&offsets(r))))
                        .collect(),
                    colour: i + 1,
                }
            }))
            .collect();
        let path = dir.join(format!("wcf_footprint_{}.png", law.name()));
        capability_polar(
            &path,
            &format!(
                "{}: largest offset after losing a group, at 80 % of its static limit",
                law.name().to_uppercase()
            ),
            "largest offset after the failure (m)",
            FOOTPRINT_NOTE,
            &rings,
            &outline(&vessel().0),
        )
        .map_err(figure_failure)?;
    }
    Ok(())
}
