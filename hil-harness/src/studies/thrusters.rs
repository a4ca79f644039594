//! `hil campaign --preset thrusters`: beyond the paper, the standby case on the real thrusters.
//! Three stages, each run in parallel:
//!
//! 1. **Saturation** ([`SATURATION_CASES`]): PID, the paper's OBRC and the tuned OBRC
//!    ([`tuned_obrc`]) on the thrusters at the five headings, Tp = 7 s: offsets, thrust
//!    utilisation, time at saturation.
//! 2. **Thruster loss**: at the worst heading of stage 1 (the largest maximum offset of the tuned
//!    OBRC), each thruster in turn trips at [`LOSS_AT_S`] (the plant tells the controller, which
//!    reallocates), for the PID and the tuned OBRC ([`LOSS_CASES`]).
//! 3. **Delay margin**: at the heading of [`delay_heading`], a fixed sensor latency from [`DELAYS_MS`] for the
//!    tuned OBRC and the PID on the thrusters, and for the paper's OBRC in paper actuation. The
//!    margin is the largest grid delay such that it and every smaller one keep the maximum offset
//!    below [`DELAY_MARGIN_OFFSET_M`]; the true margin lies between it and the next grid value.
//!    The same sweep with the controller's thruster monitor off ([`DELAY_CASES`]) separates the
//!    law's margin from the monitor's reaction to delayed thruster feedback.
//!
//! Every run is a standby run of the usual length (600 s + 3 h) unless `--duration` shortens it.

use std::path::Path;

use crate::dp::scenario::{ObrcTuning, Preset, Scenario};
use crate::results::plots::{Panel, PlotError, Series, bars, line_panels};
use crate::studies::run::RunFailure;
use crate::studies::run_id::{Case, RunId};
use crate::studies::runner::{
    CampaignOptions, CampaignRun, HEADINGS_DEG, campaign_scenario, execute, execute_last,
    figure_failure, find, heading_bars, write_summary_csv, writes_outputs,
};
use crate::studies::seeds;

/// Peak period of the study (s): the paper's PID comparison period.
pub const TP_S: f64 = 7.0;
/// When the thruster trips in stage 2 (s): 600 s into the statistics window (or half-way
/// through a run shortened below 1800 s).
pub const LOSS_AT_S: f64 = 1200.0;

/// The trip time of stage 2 in a run of `s`'s length (s).
pub fn loss_at_s(s: &Scenario) -> f64 {
    LOSS_AT_S.min(0.5 * (s.init_s + s.duration_s)).round()
}
/// The offset limit of the delay margin (m).
pub const DELAY_MARGIN_OFFSET_M: f64 = 5.0;
/// The sensor latencies of stage 3 (ms).
pub const DELAYS_MS: [f64; 14] = [
    0.0, 100.0, 200.0, 300.0, 500.0, 1000.0, 1500.0, 2000.0, 3000.0, 5000.0, 7500.0, 10000.0,
    15000.0, 20000.0,
];
/// Number of thrusters of the default layout (`controller::default_layout`).
pub const THRUSTERS: usize = 6;

/// The tuned OBRC (docs/MODEL.md §5.1 extensions), chosen to fit within the default layout's
/// 6 × 600 kN in the standby environment at β = 90°, Tp = 7 s (3000 s trial runs of
/// `hil run --actuation thrusters`, seed 1; the trials are in docs/VALIDATION.md):
/// - Λ = [0.01, 0.01, 0.008] s⁻²: the law's position stiffness is M·Λ, so surge and sway have
///   ω_n = √Λ = 0.1 rad/s (a 63 s natural period, against the paper's 6.3 s) and yaw 0.089 rad/s;
///   with ρ = 0.0853 s⁻¹ the damping ratio is ρ/(2ω_n) ≈ 0.43–0.48 before ρ1 adds to it. A
///   stiffer yaw (0.01) saturated the thrusters and lost the heading; Λ = 0.02 in surge and sway
///   used 93–100 % of the rating;
/// - ρ1 capped at 0.05 s⁻¹: the adaptive damping −M ρ1 ν̂ grows with ‖η̂‖‖η̃‖, and uncapped it
///   saturated the thrusters and lost the heading; caps of 0.2 and 0.1 gave larger offsets;
/// - the integral disturbance estimate, k_b = [1e-4, 1e-4, 4e-5] s⁻³ (closed-loop integral pole
///   near −0.01 s⁻¹, slower than the loop), which removes the mean offset that a stiffness this
///   low would leave under the mean wind, current and drift.
pub fn tuned_obrc() -> ObrcTuning {
    ObrcTuning {
        stiffness_weight: [0.01, 0.01, 0.008],
        rho1_max_per_s: Some(0.05),
        disturbance_gain_per_s3: Some([1e-4, 1e-4, 4e-5]),
    }
}

/// The gains of `case`: the tuned OBRC's or the paper's.
pub fn tuning(case: Case) -> ObrcTuning {
    if case.tuned() { tuned_obrc() } else { ObrcTuning::paper() }
}

/// The cases of stage 1.
pub const SATURATION_CASES: [Case; 3] = [Case::Pid, Case::ObrcPaper, Case::ObrcTuned];
/// The cases of stage 2.
pub const LOSS_CASES: [Case; 2] = [Case::Pid, Case::ObrcTuned];
/// The cases of stage 3. The monitor-off cases ([`Case::PidNoMonitor`],
/// [`Case::ObrcTunedNoMonitor`]) separate what the law tolerates from what the thruster monitor
/// does with delayed thruster feedback.
pub const DELAY_CASES: [Case; 5] =
    [Case::Pid, Case::ObrcTuned, Case::PidNoMonitor, Case::ObrcTunedNoMonitor, Case::ObrcPaperTau];

/// The standby scenario of `case` at heading `b`, Tp = [`TP_S`].
fn base(opts: &CampaignOptions, case: Case, b: f64) -> Scenario {
    let standby = Scenario::preset(Preset::Standby);
    let mut s = campaign_scenario(opts, standby, case.law(), case.actuation(), b, Some(TP_S));
    s.obrc = tuning(case);
    s.thruster_monitor = case.thruster_monitor();
    s
}

/// Stage 1: the runs.
pub fn saturation_runs(opts: &CampaignOptions) -> Vec<(RunId, Scenario)> {
    let mut v = Vec::new();
    for case in SATURATION_CASES {
        for &b in &HEADINGS_DEG {
            v.push((RunId::Saturation { case, heading_deg: b }, base(opts, case, b)));
        }
    }
    v
}

/// The maximum offset of a run for the margins (m): infinite when the plant diverged, whatever
/// the statistics up to the divergence say.
fn held_offset_m(r: &CampaignRun) -> f64 {
    let s = &r.outcome.summary;
    if s.diverged_at_s.is_some() { f64::INFINITY } else { s.stats.max_offset_m }
}

/// The worst heading of stage 1: the largest maximum offset of the tuned OBRC.
pub fn worst_heading(stage1: &[CampaignRun]) -> f64 {
    worst_heading_by(&|case, b| stage1_offset(stage1, case, b))
}

/// The maximum offset of stage 1's run of `case` at `b` ([`held_offset_m`]; infinite if
/// missing).
fn stage1_offset(stage1: &[CampaignRun], case: Case, b: f64) -> f64 {
    find(stage1, RunId::Saturation { case, heading_deg: b }).map_or(f64::INFINITY, held_offset_m)
}

/// [`worst_heading`] from `max_off(case, heading)`.
fn worst_heading_by(max_off: &dyn Fn(Case, f64) -> f64) -> f64 {
    HEADINGS_DEG
        .iter()
        .map(|&b| (b, max_off(Case::ObrcTuned, b)))
        .filter(|p| !p.1.is_nan())
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .map_or(90.0, |p| p.0)
}

/// The heading of stage 3: the one with the largest maximum offset of the tuned OBRC at which
/// both the PID and the tuned OBRC hold [`DELAY_MARGIN_OFFSET_M`] without delay (a margin is
/// meaningless where the zero-delay run already fails); the worst heading if there is none.
pub fn delay_heading(stage1: &[CampaignRun]) -> f64 {
    delay_heading_by(&|case, b| stage1_offset(stage1, case, b))
}

/// [`delay_heading`] from `max_off(case, heading)`.
fn delay_heading_by(max_off: &dyn Fn(Case, f64) -> f64) -> f64 {
    let mut hs: Vec<(f64, f64)> =
        HEADINGS_DEG.iter().map(|&b| (b, max_off(Case::ObrcTuned, b))).collect();
    hs.sort_by(|a, b| b.1.total_cmp(&a.1));
    hs.iter()
        .find(|&&(b, tuned)| {
            tuned < DELAY_MARGIN_OFFSET_M && max_off(Case::Pid, b) < DELAY_MARGIN_OFFSET_M
        })
        .map_or_else(|| worst_heading_by(max_off), |p| p.0)
}

/// Stage 2: each thruster lost in turn at heading `b`.
pub fn loss_runs(opts: &CampaignOptions, b: f64) -> Result<Vec<(RunId, Scenario)>, RunFailure> {
    let mut v = Vec::new();
    for case in LOSS_CASES {
        for k in 1..=THRUSTERS {
            let mut s = base(opts, case, b);
            let spec = format!("thruster-trip:{k}@{}", loss_at_s(&s));
            s.faults.push(
                spec.parse().map_err(|source| RunFailure::Fault { spec: spec.clone(), source })?,
            );
            v.push((RunId::Loss { case, thruster: k }, s));
        }
    }
    Ok(v)
}

/// Stage 3: the delay grid at heading `b`.
pub fn delay_runs(opts: &CampaignOptions, b: f64) -> Vec<(RunId, Scenario)> {
    let mut v = Vec::new();
    for case in DELAY_CASES {
        for &ms in &DELAYS_MS {
            let mut s = base(opts, case, b);
            s.link.sensor.latency_us = (ms * 1000.0).round() as u64;
            v.push((RunId::Delay { case, delay_ms: ms }, s));
        }
    }
    v
}

/// The runs of delay case `case` among `stage3`, in the order of the grid.
pub fn delay_case_runs(stage3: &[CampaignRun], case: Case) -> impl Iterator<Item = &CampaignRun> {
    stage3.iter().filter(move |r| matches!(r.id, RunId::Delay { case: c, .. } if c == case))
}

/// The delay margin of delay case `case` (ms): see [`margin`].
pub fn delay_margin(stage3: &[CampaignRun], case: Case) -> (Option<f64>, Option<f64>) {
    let points = delay_case_runs(stage3, case)
        .map(|r| (r.outcome.summary.sensor_delay_ms, held_offset_m(r)))
        .collect();
    margin(points)
}

/// From (delay, maximum offset) points: the largest delay such that it and every smaller one
/// keep the offset below [`DELAY_MARGIN_OFFSET_M`] (`None` if even the smallest fails), and the
/// first delay that does not (`None` if every delay held). A non-finite offset fails.
pub fn margin(mut points: Vec<(f64, f64)>) -> (Option<f64>, Option<f64>) {
    points.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut held = None;
    for (delay, offset) in points {
        if offset.is_finite() && offset < DELAY_MARGIN_OFFSET_M {
            held = Some(delay);
        } else {
            return (held, Some(delay));
        }
    }
    (held, None)
}

/// The three stages' results.
pub struct Study {
    /// Stage 1.
    pub saturation: Vec<CampaignRun>,
    /// The heading of stage 2 (deg).
    pub worst_heading_deg: f64,
    /// The heading of stage 3 (deg).
    pub delay_heading_deg: f64,
    /// Stage 2.
    pub loss: Vec<CampaignRun>,
    /// Stage 3.
    pub delay: Vec<CampaignRun>,
}

/// Runs the three stages into `opts.out`.
pub fn run_stages(opts: &CampaignOptions) -> Result<Study, RunFailure> {
    let saturation = execute(opts, &saturation_runs(opts), "saturation")?;
    let worst = worst_heading(&saturation);
    let delay_b = delay_heading(&saturation);
    later_stages(opts, saturation, worst, delay_b)
}

/// Stages 2 and 3 at the headings `worst` and `delay_b`, and the study's outputs.
fn later_stages(
    opts: &CampaignOptions,
    saturation: Vec<CampaignRun>,
    worst: f64,
    delay_b: f64,
) -> Result<Study, RunFailure> {
    let loss = execute_last(opts, &loss_runs(opts, worst)?, "thruster loss")?;
    let delay = execute_last(opts, &delay_runs(opts, delay_b), "delay")?;
    let study =
        Study { saturation, worst_heading_deg: worst, delay_heading_deg: delay_b, loss, delay };
    if writes_outputs(opts) {
        let all: Vec<&CampaignRun> =
            study.saturation.iter().chain(&study.loss).chain(&study.delay).collect();
        write_summary_csv(&opts.out.join("summary.csv"), &all)?;
        saturation_figures(&opts.out, &study).map_err(figure_failure)?;
        loss_figure(&opts.out, &study).map_err(figure_failure)?;
        delay_figure(&opts.out, &study).map_err(figure_failure)?;
    }
    Ok(study)
}

/// `hil campaign --preset thrusters`; with `--seeds`, every seed's study into
/// `opts.out/seed-S/` and their spread ([`seeds`]). Stages 2 and 3 of every seed then run at
/// the same headings, chosen from stage 1's maximum offsets averaged over the seeds (a diverged
/// seed makes its heading's offset infinite), so that each of their cases is one case over
/// the seeds.
pub fn run_study(opts: &CampaignOptions) -> Result<Vec<CampaignRun>, RunFailure> {
    let all = |s: Study| s.saturation.into_iter().chain(s.loss).chain(s.delay);
    Ok(run_studies(opts)?.into_iter().flat_map(all).collect())
}

/// The study of every seed, in the order of the seeds (one without `--seeds`); see
/// [`run_study`].
pub fn run_studies(opts: &CampaignOptions) -> Result<Vec<Study>, RunFailure> {
    let Some(list) = seeds::seed_list(opts) else {
        return Ok(vec![run_stages(opts)?]);
    };
    let stage1 = seeds::all_seeds(&list, |seed| {
        let o = seeds::seed_options(opts, seed);
        execute(&o, &saturation_runs(&o), "saturation")
    })?;
    let mean_off = |case: Case, b: f64| {
        stage1.iter().map(|runs| stage1_offset(runs, case, b)).sum::<f64>() / stage1.len() as f64
    };
    let (worst, delay_b) = (worst_heading_by(&mean_off), delay_heading_by(&mean_off));
    let mut stage1 = stage1.into_iter();
    let studies = seeds::all_seeds(&list, |seed| {
        let saturation = stage1.next().unwrap_or_default();
        later_stages(&seeds::seed_options(opts, seed), saturation, worst, delay_b)
    })?;
    if writes_outputs(opts) {
        seeds::write_seeded_summaries(&opts.out, &list)?;
    }
    Ok(studies)
}

/// Plotted offsets are clipped here (m) so that a diverging run does not flatten the others; the
/// figure titles say so.
const CLIP_M: f64 = 20.0;

/// The stage-1 cases with their names in the figures.
const SATURATION_NAMES: [(Case, &str); 3] =
    [(Case::Pid, "PID"), (Case::ObrcPaper, "OBRC, paper gains"), (Case::ObrcTuned, "OBRC, tuned")];

/// Stage 1: bars per heading, and the offset histories at the worst heading.
fn saturation_figures(dir: &Path, st: &Study) -> Result<(), PlotError> {
    type Pick = fn(&CampaignRun) -> f64;
    let per_heading = |case: Case, pick: Pick| -> Vec<f64> {
        HEADINGS_DEG
            .iter()
            .map(|&b| {
                find(&st.saturation, RunId::Saturation { case, heading_deg: b })
                    .map_or(f64::NAN, pick)
            })
            .collect()
    };
    let metrics: [(&str, &str, &str, Pick); 3] = [
        ("thr_max_offset.png", "Thrusters: maximum offset (clipped at 20 m)", "m", |r| {
            r.outcome.summary.stats.max_offset_m.min(CLIP_M)
        }),
        (
            "thr_saturated_fraction.png",
            "Thrusters: fraction of time a thruster is saturated",
            "fraction of the run (-)",
            |r| r.outcome.summary.stats.saturated_fraction.unwrap_or(f64::NAN),
        ),
        (
            "thr_max_utilisation.png",
            "Thrusters: maximum thrust utilisation",
            "of the rating (-)",
            |r| r.outcome.summary.stats.max_thrust_utilisation.unwrap_or(f64::NAN),
        ),
    ];
    for (file, title, unit, pick) in metrics {
        let groups: Vec<(&str, Vec<f64>)> =
            SATURATION_NAMES.iter().map(|&(case, name)| (name, per_heading(case, pick))).collect();
        heading_bars(&dir.join(file), title, unit, &groups)?;
    }
    // one panel per case on one scale: the cases' histories overlap where they are alike
    let b = st.worst_heading_deg;
    let found: Vec<(&str, &CampaignRun)> = SATURATION_NAMES
        .iter()
        .filter_map(|&(case, name)| {
            find(&st.saturation, RunId::Saturation { case, heading_deg: b }).map(|r| (name, r))
        })
        .collect();
    let history = |r: &CampaignRun| -> Vec<(f64, f64)> {
        r.outcome.series.iter().map(|p| (p.t_s, p.offset_m.min(CLIP_M))).collect()
    };
    let top = found
        .iter()
        .flat_map(|(_, r)| history(r))
        .map(|p| p.1)
        .filter(|v| v.is_finite())
        .fold(0.0f64, f64::max)
        .max(1e-3)
        * 1.05;
    let titles: Vec<String> = found
        .iter()
        .map(|(name, _)| format!("Thrusters, β = {b:.0}°, {name}: offset radius (clipped at 20 m)"))
        .collect();
    let panels: Vec<Panel> = found
        .iter()
        .zip(&titles)
        .map(|(&(name, r), title)| {
            Panel::new(title, "t (s)", "offset (m)", vec![Series { name, points: history(r) }])
                .y_range(0.0, top)
        })
        .collect();
    line_panels(&dir.join("thr_offset_history.png"), &panels, 1100, 300)
}

/// Stage 2: the maximum offset with each thruster lost.
fn loss_figure(dir: &Path, st: &Study) -> Result<(), PlotError> {
    let tcats: Vec<String> = (1..=THRUSTERS).map(|k| format!("T{k}")).collect();
    let loss = |case: Case| -> Vec<f64> {
        (1..=THRUSTERS)
            .map(|k| {
                find(&st.loss, RunId::Loss { case, thruster: k })
                    .map_or(f64::NAN, |r| r.outcome.summary.stats.max_offset_m.min(CLIP_M))
            })
            .collect()
    };
    bars(
        &dir.join("thr_loss_max_offset.png"),
        &format!("One thruster lost, β = {:.0}°: maximum offset", st.worst_heading_deg),
        "thruster lost",
        "m",
        &tcats,
        &[("PID", loss(Case::Pid)), ("OBRC, tuned", loss(Case::ObrcTuned))],
        (800, 450),
    )
}

/// Stage 3: the maximum offset against the sensor delay, per case: one panel with the thruster
/// monitor on, one with it off, so that curves which coincide are still both seen. A law keeps
/// its colour in both panels, and the 5 m line its own.
fn delay_figure(dir: &Path, st: &Study) -> Result<(), PlotError> {
    let curve = |case: Case, name: &'static str| {
        // A diverged run or a non-finite offset plots at the clip.
        let mut pts: Vec<(f64, f64)> = delay_case_runs(&st.delay, case)
            .map(|r| (r.outcome.summary.sensor_delay_ms * 1e-3, held_offset_m(r).min(CLIP_M)))
            .collect();
        pts.sort_by(|a, b| a.0.total_cmp(&b.0));
        Series { name, points: pts }
    };
    let limit = || Series {
        name: "5 m",
        points: vec![
            (0.0, DELAY_MARGIN_OFFSET_M),
            (DELAYS_MS[DELAYS_MS.len() - 1] * 1e-3, DELAY_MARGIN_OFFSET_M),
        ],
    };
    let on = vec![
        curve(Case::Pid, "PID (thrusters)"),
        curve(Case::ObrcTuned, "OBRC tuned (thrusters)"),
        limit(),
        curve(Case::ObrcPaperTau, "OBRC paper (τ direct)"),
    ];
    let off = vec![
        curve(Case::PidNoMonitor, "PID (thrusters)"),
        curve(Case::ObrcTunedNoMonitor, "OBRC tuned (thrusters)"),
        limit(),
    ];
    let title_on = format!(
        "Maximum offset against sensor delay, β = {:.0}°, thruster monitor on (clipped at 20 m; \
         diverged runs at 20 m)",
        st.delay_heading_deg
    );
    let title_off = format!(
        "The same with the thruster monitor off (--no-thruster-monitor), β = {:.0}°",
        st.delay_heading_deg
    );
    let panel = |title, series| Panel::new(title, "sensor delay (s)", "max offset (m)", series);
    line_panels(
        &dir.join("thr_delay_margin.png"),
        &[panel(&title_on, on), panel(&title_off, off)],
        1100,
        380,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dp::scenario::Actuation;
    use crate::studies::runner::CampaignPreset;

    fn opts() -> CampaignOptions {
        CampaignOptions {
            preset: CampaignPreset::Thrusters,
            jobs: 1,
            out: "unused".into(),
            db: "unused".into(),
            actuation: Actuation::Paper,
            duration_s: None,
            seed: 1,
            seeds: None,
            headings_deg: None,
            base: None,
            execution: Default::default(),
        }
    }

    #[test]
    fn stages_have_the_runs_the_report_describes() {
        let o = opts();
        let s1 = saturation_runs(&o);
        assert_eq!(s1.len(), 15);
        assert!(
            s1.iter()
                .all(|(_, s)| s.actuation == Actuation::Thrusters && s.environment.tp_s == 7.0)
        );
        let loss = loss_runs(&o, 90.0).unwrap();
        assert_eq!(loss.len(), 2 * THRUSTERS);
        assert!(loss.iter().all(|(_, s)| s.faults.len() == 1 && s.faults[0].start_s == LOSS_AT_S));
        let delay = delay_runs(&o, 90.0);
        assert_eq!(delay.len(), DELAY_CASES.len() * DELAYS_MS.len());
        let at = |case: Case, delay_ms: f64| {
            let id = RunId::Delay { case, delay_ms };
            &delay.iter().find(|(i, _)| *i == id).unwrap().1
        };
        assert!(!at(Case::PidNoMonitor, 1500.0).thruster_monitor);
        assert!(at(Case::Pid, 1500.0).thruster_monitor);
        assert_eq!(at(Case::Pid, 1500.0).link.sensor.latency_us, 1_500_000);
        let p = at(Case::ObrcPaperTau, 0.0);
        assert_eq!(p.actuation, Actuation::Paper);
        assert!(p.obrc.is_paper());
        assert!(!at(Case::ObrcTuned, 0.0).obrc.is_paper());
    }

    #[test]
    fn margin_is_the_last_delay_before_the_first_failure() {
        // Unsorted input; a later recovery does not count (the margin is the first failure).
        let pts = vec![(300.0, 6.0), (0.0, 1.0), (200.0, 4.9), (100.0, 2.0), (500.0, 3.0)];
        assert_eq!(margin(pts), (Some(200.0), Some(300.0)));
        assert_eq!(margin(vec![(0.0, 1.0), (100.0, 2.0)]), (Some(100.0), None));
        assert_eq!(margin(vec![(0.0, 7.0)]), (None, Some(0.0)));
        assert_eq!(margin(vec![(0.0, 1.0), (100.0, f64::NAN)]), (Some(0.0), Some(100.0)));
    }

    /// The headings of stages 2 and 3 from offsets per (case, heading), as a seeded study
    /// takes them from the means over its seeds: the worst is the tuned OBRC's largest (a
    /// diverged one, infinite, is the worst); the delay heading the largest where both laws
    /// hold 5 m.
    #[test]
    fn the_later_stages_headings_come_from_the_offsets() {
        let off = |case: Case, b: f64| match (case, b as u32) {
            (Case::ObrcTuned, 90) => 7.0,
            (Case::ObrcTuned, 135) => 4.0,
            (Case::ObrcTuned, 45) => 3.0,
            (Case::Pid, 135) => 6.0,
            _ => 1.0,
        };
        assert_eq!(worst_heading_by(&off), 90.0);
        // 90 fails for the tuned OBRC, 135 for the PID: 45 is the largest both hold.
        assert_eq!(delay_heading_by(&off), 45.0);
        let diverged = |case: Case, b: f64| if b == 180.0 { f64::INFINITY } else { off(case, b) };
        assert_eq!(worst_heading_by(&diverged), 180.0);
    }

    #[test]
    fn loss_time_moves_into_short_runs() {
        let mut s = Scenario::preset(Preset::Standby);
        assert_eq!(loss_at_s(&s), LOSS_AT_S);
        s.duration_s = 700.0;
        assert_eq!(loss_at_s(&s), 650.0);
    }
}
