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
//! handing it the scenario it resolved ([`resolved_scenario_flags`]) rather than its flags, and
//! runs the same plant side ([`dp_plant_side`]) in its own.

use std::path::{Path, PathBuf};
use std::time::Duration;

use clap::Args;

use crate::cli::run::ScenarioArgs;
use crate::cli::{
    CliError, ClockKind, check_output_every, clock_of, dp_controller, load_config, print_summary,
};
use crate::dp::scenario::Scenario;
use crate::dp::scenario::file::ScenarioFile;
use crate::engine::clock::Clock;
use crate::engine::fixture::{ToyController, ToyPlant};
use crate::engine::session::{
    Session, SessionError, run_controller_side, run_plant_side, scenario_digest,
};
use crate::studies::bench::{Spawned, spawn_child};
use crate::studies::run::{RunOptions, RunSummaryFile};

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
    /// Write summary.json, timeseries.csv and the PNG plots into DIR.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Interval of the rows of timeseries.csv (s): a whole multiple of the controller period.
    #[arg(long, value_name = "S", default_value_t = 1.0, allow_negative_numbers = true)]
    pub output_every: f64,
    /// Skip the PNG plots.
    #[arg(long)]
    pub no_plots: bool,
}

/// Exit codes of a failed session: a mismatch of the two sides is bad input (2), the rest (no
/// peer, lost peer, link failure) a failed run (1).
pub fn session_error(e: SessionError) -> CliError {
    match e {
        e if e.is_refusal() => CliError { code: 2, message: e.to_string() },
        e => CliError { code: 1, message: e.to_string() },
    }
}

fn session(a: &SideArgs, scenario_digest: u64, config_digest: u64) -> Result<Session, CliError> {
    let t = a.connect_timeout_s;
    if !(t.is_finite() && t > 0.0 && t < 1e9) {
        return Err(CliError { code: 2, message: format!("--connect-timeout-s {t}: must be > 0") });
    }
    Ok(Session {
        link: a.link.clone(),
        clock: clock_of(a.clock, a.speedup)?,
        scenario_digest,
        config_digest,
        connect_timeout: Duration::from_secs_f64(t),
        peer_timeout: Duration::from_millis(a.peer_timeout_ms),
        announce_start: !a.quiet,
    })
}

/// `hil controller`.
pub fn cmd_controller(a: &ControllerArgs) -> Result<(), CliError> {
    let s = &a.side;
    let (cfg, sd, cd, mut side): (_, _, _, Box<dyn crate::engine::sides::ControllerSide>) = if s.toy
    {
        let cfg = load_config(&s.config, s.scenario.seed, s.duration_us)?.to_loop_config();
        let sd = scenario_digest(&"toy", &cfg);
        (cfg, sd, 0, Box::new(ToyController::new()))
    } else {
        let scenario = match &a.resolved_scenario {
            Some(file) => read_resolved_scenario(file, &s.scenario)?,
            None => s.scenario.resolve().map_err(|e| CliError::usage(e.to_string()))?,
        };
        let (ctl, cd) = dp_controller(&scenario, &s.scenario.db())?;
        let cfg = crate::studies::run::loop_config(&scenario);
        let sd = scenario_digest(&scenario, &cfg);
        (cfg, sd, cd, Box::new(ctl))
    };
    let session = session(s, sd, cd)?;
    if !s.quiet {
        eprintln!("hil controller: waiting for `hil plant` on link `{}`", session.link);
    }
    let failed = |m: String| CliError { code: 1, message: m };
    let mut rec = match &a.record {
        Some(p) => Some(crate::link::record::create_file(p).map_err(|e| failed(e.to_string()))?),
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
    Ok(())
}

/// The flags that hand a `hil controller` child the resolved `scenario` and the database `db`:
/// the scenario is written, serialised, into `dir`, which must outlive the child's start.
pub fn resolved_scenario_flags(
    dir: &Path,
    scenario: &Scenario,
    db: &Path,
) -> Result<Vec<String>, CliError> {
    let failed = |m: String| CliError { code: 1, message: m };
    let file = dir.join("scenario.json");
    let json = serde_json::to_string(scenario).map_err(|e| failed(format!("scenario: {e}")))?;
    std::fs::write(&file, json).map_err(|e| failed(format!("{}: {e}", file.display())))?;
    let path = |p: &Path| p.to_string_lossy().into_owned();
    Ok(vec!["--resolved-scenario".into(), path(&file), "--db".into(), path(db)])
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
    let scenario: Scenario = serde_json::from_str(&text).map_err(|e| at(&e))?;
    scenario.validate().map_err(|m| at(&format!("invalid scenario: {m}")))?;
    Ok(scenario)
}

/// `hil plant`.
pub fn cmd_plant(a: &PlantArgs) -> Result<(), CliError> {
    let s = &a.side;
    if s.toy {
        let cfg = load_config(&s.config, s.scenario.seed, s.duration_us)?.to_loop_config();
        let session = session(s, scenario_digest(&"toy", &cfg), 0)?;
        if !s.quiet {
            eprintln!("hil plant: waiting for `hil controller` on link `{}`", session.link);
        }
        return toy_plant_side(&cfg, &session);
    }
    let opts = plant_options(s, a)?;
    let session = session(s, 0, 0)?;
    if !s.quiet {
        eprintln!("hil plant: waiting for `hil controller` on link `{}`", session.link);
    }
    let summary = dp_plant_side(&opts, session)?;
    crate::cli::print_run_summary(&summary, opts.out.as_deref())
}

fn plant_options(s: &SideArgs, a: &PlantArgs) -> Result<RunOptions, CliError> {
    use crate::studies::run::{ControllerKind, LinkKind};
    let scenario =
        s.scenario.resolve().map_err(|e| CliError { code: 2, message: e.to_string() })?;
    check_output_every(a.output_every, scenario.controller_period_us())?;
    let clock = clock_of(s.clock, s.speedup)?;
    Ok(RunOptions {
        scenario,
        db: s.scenario.db(),
        out: a.out.clone(),
        record: None,
        output_every_s: a.output_every,
        controller: ControllerKind::Native,
        plots: !a.no_plots,
        link: LinkKind::Iceoryx2,
        clock,
    })
}

/// The toy plant side: prints what `hil run --toy` prints.
pub fn toy_plant_side(cfg: &crate::engine::run::LoopConfig, s: &Session) -> Result<(), CliError> {
    let mut plant = ToyPlant::new(10.0, -5.0, 0.2);
    let o = run_plant_side(&mut plant, cfg, s).map_err(session_error)?;
    match (&o.realtime, s.clock) {
        (Some(rt), Clock::Realtime { speedup }) => {
            println!(
                "real time ×{speedup}, {} µs simulated, controller in process",
                cfg.duration_us
            );
            println!("{rt}");
            println!("toy plant offset         {:.4} m", plant.offset_m());
        }
        _ => {
            print_summary(&o.loop_summary);
            println!("toy plant offset  {:.4} m", plant.offset_m());
        }
    }
    Ok(())
}

/// The DP plant side of a two-process run (of `hil plant` and of `hil run --transport
/// iceoryx2`): builds the plant of `opts.scenario`, fills in the session's digests, runs the
/// session and writes the outputs into `opts.out`. If the controller is lost, the partial
/// `timeseries.csv` and plots are written (and no `summary.json`: the run did not finish).
pub fn dp_plant_side(opts: &RunOptions, mut session: Session) -> Result<RunSummaryFile, CliError> {
    let usage = |e: &dyn std::fmt::Display| CliError { code: 2, message: e.to_string() };
    let failed = |e: &dyn std::fmt::Display| CliError { code: 1, message: e.to_string() };
    let s = &opts.scenario;
    let db = plant::HydroDatabase::load(&opts.db).map_err(|e| usage(&e))?;
    let every_us = ((opts.output_every_s * 1e6).round() as u64).max(s.controller_period_us());
    let (mut plant, ccfg) = crate::dp::DpPlant::new(&db, s, every_us).map_err(|e| usage(&e))?;
    let cfg = crate::studies::run::loop_config(s);
    session.config_digest = ccfg.digest();
    session.scenario_digest = scenario_digest(s, &cfg);
    let outcome = match run_plant_side(&mut plant, &cfg, &session) {
        Ok(o) => o,
        Err(m) if m.lost_peer() => {
            let t = plant.samples.last().map_or(0.0, |x| x.t_s);
            let Some(dir) = &opts.out else {
                return Err(failed(&format!("{m}; the run stopped at t = {t:.1} s")));
            };
            crate::studies::run::write_partial_outputs(dir, &plant, opts.plots)
                .map_err(|e| failed(&e))?;
            return Err(failed(&format!(
                "{m}; the partial run (to t = {t:.1} s) is in {}/timeseries.csv, and no \
                 summary.json was written",
                dir.display()
            )));
        }
        Err(e) => return Err(session_error(e)),
    };
    let wall = outcome.wall.as_secs_f64();
    let rt = match (opts.clock, &outcome.realtime) {
        (Clock::Realtime { speedup }, Some(r)) => {
            Some(crate::studies::run::realtime_file(speedup, r))
        }
        _ => None,
    };
    let summary = crate::studies::run::summary_file(opts, &plant, &outcome.loop_summary, wall, rt);
    if let Some(dir) = &opts.out {
        crate::studies::run::write_outputs(dir, &summary, &plant, opts.plots)
            .map_err(|e| failed(&e))?;
    }
    Ok(summary)
}

/// Starts `hil controller` on `link` with `clock`, `record` and `extra` (the resolved
/// scenario's or the toy's flags), for `hil run --transport iceoryx2`.
pub fn spawn_controller(
    link: &str,
    clock: Clock,
    record: Option<&PathBuf>,
    extra: &[String],
) -> Result<Spawned, CliError> {
    let failed = |m: String| CliError { code: 1, message: m };
    let exe = std::env::current_exe().map_err(|e| failed(format!("own path: {e}")))?;
    let speedup = clock.speedup().map(|x| x.to_string());
    let connect = RUN_CONNECT_TIMEOUT.as_secs_f64().to_string();
    let mut args: Vec<&str> = vec![
        "controller",
        "--link",
        link,
        "--clock",
        clock.name(),
        "--connect-timeout-s",
        &connect,
    ];
    // The controller refuses a speed-up in lockstep, as `hil run` does.
    if let Some(x) = &speedup {
        args.extend(["--speedup", x]);
    }
    args.push("--quiet");
    let rec;
    if let Some(p) = record {
        rec = p.to_string_lossy().into_owned();
        args.extend(["--record", &rec]);
    }
    args.extend(extra.iter().map(String::as_str));
    spawn_child(&exe, &args).map_err(failed)
}

/// How long `hil run --transport iceoryx2` lets its two processes take to meet.
pub const RUN_CONNECT_TIMEOUT: Duration = Duration::from_secs(30);

/// Waits for a `hil controller` child to exit and checks that it succeeded.
pub fn wait_controller(mut child: Spawned) -> Result<(), CliError> {
    let status = child
        .child
        .0
        .wait()
        .map_err(|e| CliError { code: 1, message: format!("controller process: {e}") })?;
    if !status.success() {
        return Err(CliError { code: 1, message: format!("controller process failed ({status})") });
    }
    Ok(())
}
