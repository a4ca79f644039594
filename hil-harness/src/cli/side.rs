//! `hil plant` and `hil controller`: the two sides of a run as processes of their own over
//! iceoryx2 ([`crate::engine::session`]), started in either order, in two terminals:
//!
//! ```text
//! hil controller --link demo --duration 600 --heading 135
//! hil plant      --link demo --duration 600 --heading 135 --out results/
//! ```
//!
//! Both take the scenario flags of `hil run` and must be given the same ones (and the same
//! `--clock`, `--speedup` and database): the start handshake compares digests and refuses a
//! mismatch, naming it. The plant side writes the outputs of `hil run` (`summary.json`,
//! `timeseries.csv`, plots); in lockstep they are byte for byte those of `hil run --transport
//! inproc` but for the wall time, the real-time factor and the `transport` field.
//!
//! `hil run --transport iceoryx2` is this pair: it starts `hil controller` as a child process,
//! handing it the scenario it resolved ([`crate::cli::setup::resolved_scenario_flags`]) rather than its flags, and
//! runs the same plant side ([`crate::cli::setup::dp_plant_side`]) in its own.

use std::path::{Path, PathBuf};
use std::time::Duration;

use clap::Args;

use crate::cli::args::{
    ClockKind, RtArgs, ScenarioArgs, VerdictArgs, check_output_every, check_phase, clock_of,
    toy_loop_config,
};
use crate::cli::error::{CliError, session_error};
use crate::cli::report::print_run_summary;
use crate::cli::setup::{dp_controller, dp_plant_side, toy_plant_side};
use crate::dp::log_meta::{LogMeta, LoggedController};
use crate::dp::scenario::Scenario;
use crate::dp::scenario::file::ScenarioFile;
use crate::engine::clock::Clock;
use crate::engine::fixture::ToyController;
use crate::engine::session::settings::Setting;
use crate::engine::session::{Session, run_controller_side, scenario_digest, settings};
use crate::studies::run::RunOptions;

/// The link name both sides use when `--link` is not given.
pub const DEFAULT_LINK: &str = "hil";

/// Arguments both sides take.
#[derive(Debug, Args)]
pub struct SideArgs {
    /// The link name; both sides must use the same one, and one run at a time per name.
    #[arg(long, default_value = DEFAULT_LINK)]
    pub link: String,
    /// The scenario (the same flags as `hil run`, on both sides).
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Clock (the same on both sides).
    #[arg(long, value_enum, default_value_t = ClockKind::Lockstep)]
    pub clock: ClockKind,
    /// Real-time speed-up factor (with `--clock realtime` only; the same on both sides)
    /// [default: 1].
    #[arg(long, allow_negative_numbers = true)]
    pub speedup: Option<f64>,
    /// How long to wait for the other side to show up (s of wall time).
    #[arg(long, value_name = "S", default_value_t = 60.0, allow_negative_numbers = true)]
    pub connect_timeout_s: f64,
    /// Give up when the peer has sent nothing for this long during the run (ms of wall time).
    #[arg(long, default_value_t = 2_000, allow_negative_numbers = true)]
    pub peer_timeout_ms: u64,
    /// Run the toy side (the harness self-test fixture) instead of the DP model.
    #[arg(long)]
    pub toy: bool,
    /// With `--toy`: the harness's TOML configuration.
    #[arg(long, value_name = "FILE", requires = "toy")]
    pub config: Option<PathBuf>,
    /// With `--toy`: the run's duration (µs of simulated time).
    #[arg(long, value_name = "US", requires = "toy", allow_negative_numbers = true)]
    pub duration_us: Option<u64>,
    /// Real-time conditions of this side's loop (`--plant-cpu` on `hil plant`,
    /// `--controller-cpu` on `hil controller`).
    #[command(flatten)]
    pub rt: RtArgs,
    /// Do not say on stderr what this side waits for (`hil run` starts its controller so).
    #[arg(long, hide = true)]
    pub quiet: bool,
}

/// Arguments of `hil controller`.
#[derive(Debug, Args)]
pub struct ControllerArgs {
    /// Link, scenario, clock and timeouts.
    #[command(flatten)]
    pub side: SideArgs,
    /// The resolved scenario in a file (the JSON of [`Scenario`]), in place of the scenario
    /// flags (but `--db`): how `hil run --transport iceoryx2` hands its controller the scenario.
    #[arg(long, value_name = "FILE", hide = true, conflicts_with = "toy")]
    pub resolved_scenario: Option<PathBuf>,
    /// Log the controller's boundary to FILE (as `hil run --record`).
    #[arg(long, value_name = "FILE")]
    pub record: Option<PathBuf>,
}

/// Arguments of `hil plant`.
#[derive(Debug, Args)]
pub struct PlantArgs {
    /// Link, scenario, clock and timeouts.
    #[command(flatten)]
    pub side: SideArgs,
    /// Write summary.json, timeseries.csv and the PNG plots into DIR: a new or empty folder
    /// (created if missing), checked before the run starts.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Let --out be a folder that is not empty: the outputs an earlier run left there are
    /// removed before this run starts (as `hil run --force`).
    #[arg(long, requires = "out")]
    pub force: bool,
    /// The verdict's criterion and `--fail-on-loss`.
    #[command(flatten)]
    pub verdict: VerdictArgs,
    /// Interval of the rows of timeseries.csv (s): a whole multiple of the controller period.
    #[arg(long, value_name = "S", default_value_t = 1.0, allow_negative_numbers = true)]
    pub output_every: f64,
    /// Skip the PNG plots.
    #[arg(long)]
    pub no_plots: bool,
}

/// Sets this process's real-time request from the flags of side `a` (the CPUs of the other
/// side's loop are refused: that loop is in the other process).
fn set_rt_request(a: &SideArgs, controller: bool) -> Result<(), CliError> {
    let r = a.rt.request(clock_of(a.clock, a.speedup)?)?;
    let other = if controller { &r.plant_cpus } else { &r.controller_cpus };
    if !other.is_empty() {
        let (flag, here) = if controller {
            ("--plant-cpu", "hil controller")
        } else {
            ("--controller-cpu", "hil plant")
        };
        return Err(CliError::usage(format!(
            "{flag} names the other side's loop, which `{here}` does not run: give it to the \
             other side"
        )));
    }
    crate::engine::rt::set_request(r);
    Ok(())
}

fn session(
    a: &SideArgs,
    scenario_digest: u64,
    config_digest: u64,
    settings: Vec<Setting>,
) -> Result<Session, CliError> {
    let t = a.connect_timeout_s;
    if !(t.is_finite() && t > 0.0 && t < 1e9) {
        return Err(CliError { code: 2, message: format!("--connect-timeout-s {t}: must be > 0") });
    }
    Ok(Session {
        link: a.link.clone(),
        clock: clock_of(a.clock, a.speedup)?,
        scenario_digest,
        config_digest,
        settings,
        connect_timeout: Duration::from_secs_f64(t),
        peer_timeout: Duration::from_millis(a.peer_timeout_ms),
        announce_start: !a.quiet,
    })
}

/// `hil controller`.
pub fn cmd_controller(a: &ControllerArgs) -> Result<(), CliError> {
    let s = &a.side;
    set_rt_request(s, true)?;
    type Side = Box<dyn crate::engine::sides::ControllerSide>;
    let (cfg, sd, cd, words, mut side, meta): (_, _, _, _, Side, _) = if s.toy {
        let cfg =
            toy_loop_config(&s.config, &s.scenario, s.duration_us, clock_of(s.clock, s.speedup)?)?;
        let sd = scenario_digest(&"toy", &cfg);
        let words = settings(&"toy", &cfg);
        (cfg, sd, 0, words, Box::new(ToyController::new()), LogMeta::toy())
    } else {
        let scenario = match &a.resolved_scenario {
            Some(file) => read_resolved_scenario(file, &s.scenario)?,
            None => s.scenario.resolve().map_err(|e| CliError::usage(e.to_string()))?,
        };
        check_phase(clock_of(s.clock, s.speedup)?, &scenario)?;
        let db = s.scenario.db(&scenario);
        let (ctl, cd) = dp_controller(&scenario, &db)?;
        let cfg = crate::studies::run::loop_config(&scenario);
        let sd = scenario_digest(&scenario, &cfg);
        let words = settings(&scenario, &cfg);
        let meta = LogMeta::dp(LoggedController::Native, &scenario, &db);
        (cfg, sd, cd, words, Box::new(ctl), meta)
    };
    let session = session(s, sd, cd, words)?;
    if !s.quiet {
        eprintln!("hil controller: waiting for `hil plant` on link `{}`", session.link);
    }
    let failed = |m: String| CliError { code: 1, message: m };
    let mut rec = match &a.record {
        Some(p) => {
            let meta = meta.to_json();
            Some(
                crate::link::record::create_file(p, Some(&meta))
                    .map_err(|e| failed(e.to_string()))?,
            )
        }
        None => None,
    };
    let r =
        run_controller_side(side.as_mut(), &cfg, &session, rec.as_mut()).map_err(session_error)?;
    if let (Some(w), Some(p)) = (rec, &a.record) {
        w.finish().map_err(|e| failed(format!("{}: {e}", p.display())))?;
    }
    let show = |p: &Option<crate::engine::clock::Percentiles>| {
        p.map_or_else(|| "no data".to_string(), |p| p.to_string())
    };
    println!("controller steps         {}", r.steps);
    match session.clock {
        Clock::Lockstep => println!("digest                   {:016x}", r.digest),
        Clock::Realtime { .. } => {
            println!("controller wake lateness {}", show(&r.wake));
            println!("controller compute       {}", show(&r.compute));
            println!("controller deadline miss {} of {} periods", r.deadline_misses, r.steps);
        }
    }
    println!("controller decode errors {}", r.decode_errors);
    if crate::cli::signals::stop_requested() {
        return Err(CliError::stopped(format!(
            "the controller ran {} steps; the plant side writes the partial results",
            r.steps
        )));
    }
    let full = cfg.duration_us.div_ceil(cfg.controller_period_us);
    if r.steps < full {
        println!("stopped by the plant side after {} of {full} steps", r.steps);
    }
    Ok(())
}

/// The scenario of `--resolved-scenario FILE`, which takes the place of every scenario flag
/// (`flags`) but `--db`.
fn read_resolved_scenario(file: &Path, flags: &ScenarioArgs) -> Result<Scenario, CliError> {
    let usage = |m: String| CliError { code: 2, message: m };
    if flags.scenario.is_some() || flags.layer() != ScenarioFile::default() {
        return Err(usage(
            "--resolved-scenario is the whole scenario: give no scenario flags with it".into(),
        ));
    }
    let at = |e: &dyn std::fmt::Display| usage(format!("{}: {e}", file.display()));
    let text = std::fs::read_to_string(file).map_err(|e| at(&e))?;
    let mut scenario: Scenario = serde_json::from_str(&text).map_err(|e| at(&e))?;
    // The faults travel as their text: a group fault is bound to the vessel's thrusters again.
    scenario.bind_groups().map_err(|m| at(&m))?;
    scenario.validate().map_err(|m| at(&format!("invalid scenario: {m}")))?;
    Ok(scenario)
}

/// `hil plant`.
pub fn cmd_plant(a: &PlantArgs) -> Result<(), CliError> {
    let s = &a.side;
    set_rt_request(s, false)?;
    if s.toy {
        let cfg =
            toy_loop_config(&s.config, &s.scenario, s.duration_us, clock_of(s.clock, s.speedup)?)?;
        let session = session(s, scenario_digest(&"toy", &cfg), 0, settings(&"toy", &cfg))?;
        if !s.quiet {
            eprintln!("hil plant: waiting for `hil controller` on link `{}`", session.link);
        }
        return toy_plant_side(&cfg, &session);
    }
    let opts = plant_options(s, a)?;
    let session = session(s, 0, 0, Vec::new())?;
    if !s.quiet {
        eprintln!("hil plant: waiting for `hil controller` on link `{}`", session.link);
    }
    let summary = dp_plant_side(&opts, session)?;
    print_run_summary(&summary, opts.out.as_deref(), a.verdict.fail_on_loss)
}

fn plant_options(s: &SideArgs, a: &PlantArgs) -> Result<RunOptions, CliError> {
    use crate::studies::run::{ControllerKind, LinkKind};
    let scenario =
        s.scenario.resolve().map_err(|e| CliError { code: 2, message: e.to_string() })?;
    check_output_every(a.output_every, scenario.controller_period_us())?;
    let clock = clock_of(s.clock, s.speedup)?;
    check_phase(clock, &scenario)?;
    let criterion = a.verdict.criterion()?;
    if let Some(dir) = &a.out {
        crate::studies::run::prepare_out_dir(dir, a.force)
            .map_err(|e| CliError::usage(e.to_string()))?;
    }
    Ok(RunOptions {
        db: s.scenario.db(&scenario),
        scenario,
        out: a.out.clone(),
        record: None,
        output_every_s: a.output_every,
        controller: ControllerKind::Native,
        plots: !a.no_plots,
        link: LinkKind::Iceoryx2,
        clock,
        criterion,
    })
}
