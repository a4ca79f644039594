//! `hil run`: one scenario, plant and controller over a link, in lockstep or real time; or the
//! harness's toy pair (`--toy`).

use std::path::PathBuf;
use std::time::Duration;

use clap::Args;

use crate::cli::args::{
    ClockKind, RtArgs, ScenarioArgs, TransportKind, VerdictArgs, check_output_every, check_phase,
    clock_of, toy_loop_config,
};
use crate::cli::error::CliError;
use crate::cli::report::{print_run_summary, print_summary};
use crate::cli::setup::{
    RUN_CONNECT_TIMEOUT, dp_plant_side, grace_controller, resolved_scenario_flags,
    spawn_controller, toy_plant_side, wait_controller,
};
use crate::dp::log_meta::LogMeta;
use crate::engine::clock::Clock;
use crate::engine::fixture::{ToyController, ToyPlant};
use crate::engine::lockstep::run_lockstep;
use crate::engine::realtime::run_realtime;
use crate::link::inproc_pair;
use crate::link::ipc::unique_link_name;
use crate::link::record;

/// Arguments of `hil run`.
#[derive(Debug, Args)]
pub struct RunArgs {
    /// The scenario: preset, file and flags.
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Write summary.json, timeseries.csv and the PNG plots into DIR: a new or empty folder
    /// (created if missing), checked before the run starts. Ctrl-C or SIGTERM ends the run at
    /// its next tick with what it has there (`"completed": false`; exit code 130, 143); the
    /// fields and exit codes are in docs/RUN_OUTPUTS.md.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Let --out be a folder that is not empty: the outputs an earlier run left there
    /// (summary.json, timeseries.csv, the PNG plots) are removed before this run starts; other
    /// files are left alone.
    #[arg(long, requires = "out")]
    pub force: bool,
    /// The verdict's criterion and `--fail-on-loss`.
    #[command(flatten)]
    pub verdict: VerdictArgs,
    /// Interval of the rows of timeseries.csv (s): a whole multiple of the controller period
    /// (the plant records one sample per period).
    #[arg(long, value_name = "S", default_value_t = 1.0, allow_negative_numbers = true)]
    pub output_every: f64,
    /// Skip the PNG plots.
    #[arg(long)]
    pub no_plots: bool,
    /// The firmware ELF for `--transport qemu`.
    #[arg(long, value_name = "ELF", default_value = crate::dp::qemu::DEFAULT_FIRMWARE)]
    pub firmware: PathBuf,
    /// With `--toy`: the harness's own TOML configuration (seed, timing, link impairments).
    #[arg(long, value_name = "FILE", requires = "toy")]
    pub config: Option<PathBuf>,
    /// With `--toy`: the run's duration (µs of simulated time).
    #[arg(long, value_name = "US", requires = "toy", allow_negative_numbers = true)]
    pub duration_us: Option<u64>,
    /// Clock.
    #[arg(long, value_enum, default_value_t = ClockKind::Lockstep)]
    pub clock: ClockKind,
    /// Real-time speed-up factor (with `--clock realtime` only) [default: 1].
    #[arg(long, allow_negative_numbers = true)]
    pub speedup: Option<f64>,
    /// Transport between the two sides.
    #[arg(long, value_enum, default_value_t = TransportKind::Inproc)]
    pub transport: TransportKind,
    /// Real-time conditions of the loops.
    #[command(flatten)]
    pub rt: RtArgs,
    /// With `--transport iceoryx2`: the name of the iceoryx2 link between the two processes
    /// [default: one unique to this run].
    #[arg(long, value_name = "NAME")]
    pub link: Option<String>,
    /// Log every frame that crosses the link to FILE.
    #[arg(long, value_name = "FILE")]
    pub record: Option<PathBuf>,
    /// Run the harness's toy plant and PD controller instead of the DP model (a self-test of
    /// the harness; not the vessel).
    #[arg(long)]
    pub toy: bool,
}

/// `hil run`: the DP run, or with `--toy` the harness's toy pair in one or two processes.
pub fn cmd_run(a: &RunArgs) -> Result<(), CliError> {
    let clock = clock_of(a.clock, a.speedup)?;
    let rt = a.rt.request(clock)?;
    crate::engine::rt::set_request(rt);
    if a.link.is_some() && a.transport != TransportKind::Iceoryx2 {
        return Err(CliError::usage(
            "--link names the iceoryx2 link: give it with --transport iceoryx2",
        ));
    }
    if !a.toy {
        return cmd_run_dp(a, clock);
    }
    if matches!(a.transport, TransportKind::Qemu | TransportKind::Udp) {
        return unreachable_qemu();
    }
    let loop_cfg = toy_loop_config(&a.config, &a.scenario, a.duration_us, clock)?;
    if a.transport == TransportKind::Iceoryx2 {
        return toy_two_processes(a, &loop_cfg, clock);
    }
    let mut plant = ToyPlant::new(10.0, -5.0, 0.2);
    let mut ctrl = ToyController::new();
    if let Clock::Realtime { speedup } = clock {
        let summary = match a.transport {
            TransportKind::Inproc => {
                let mut rec = match &a.record {
                    Some(p) => Some(
                        record::create_file(p, Some(&LogMeta::toy().to_json()))
                            .map_err(|e| CliError::failed(e.to_string()))?,
                    ),
                    None => None,
                };
                let (mut p, mut c) = inproc_pair();
                let s = run_realtime(
                    &mut plant,
                    &mut ctrl,
                    &mut p,
                    &mut c,
                    &loop_cfg,
                    speedup,
                    rec.as_mut(),
                )
                .map_err(|e| CliError::failed(e.to_string()))?;
                if let (Some(r), Some(p)) = (rec, &a.record) {
                    r.finish().map_err(|e| CliError::failed(format!("{}: {e}", p.display())))?;
                }
                s
            }
            TransportKind::Iceoryx2 | TransportKind::Qemu | TransportKind::Udp => {
                unreachable_qemu()?
            }
        };
        println!("real time ×{speedup}, {} µs simulated", loop_cfg.duration_us);
        println!("{summary}");
        println!("toy plant offset         {:.4} m", plant.offset_m());
        return toy_end();
    }
    let mut rec = match &a.record {
        Some(p) => Some(
            record::create_file(p, Some(&LogMeta::toy().to_json()))
                .map_err(|e| CliError::failed(e.to_string()))?,
        ),
        None => None,
    };
    let result = match a.transport {
        TransportKind::Inproc => {
            let (mut p, mut c) = inproc_pair();
            run_lockstep(&mut plant, &mut ctrl, &mut p, &mut c, &loop_cfg, rec.as_mut())
        }
        TransportKind::Iceoryx2 | TransportKind::Qemu | TransportKind::Udp => unreachable_qemu()?,
    };
    let summary = result.map_err(|e| CliError::failed(e.to_string()))?;
    if let (Some(r), Some(p)) = (rec, &a.record) {
        let n = r.records();
        r.finish().map_err(|e| CliError::failed(format!("{}: {e}", p.display())))?;
        println!("log               {} ({n} records)", p.display());
    }
    print_summary(&summary);
    println!("toy plant offset  {:.4} m", plant.offset_m());
    toy_end()
}

/// How a toy run ends: stopped (its counts printed above), or done.
fn toy_end() -> Result<(), CliError> {
    if crate::cli::signals::stop_requested() {
        return Err(CliError::stopped("the toy run's counts so far are above"));
    }
    Ok(())
}

/// `hil run --toy --transport iceoryx2`: the toy controller in a `hil controller` process, the
/// toy plant in this one ([`crate::cli::side`]).
fn toy_two_processes(
    a: &RunArgs,
    cfg: &crate::engine::run::LoopConfig,
    clock: Clock,
) -> Result<(), CliError> {
    let seed = cfg.seed.to_string();
    let dur = cfg.duration_us.to_string();
    let mut args: Vec<String> =
        ["--toy", "--seed", &seed, "--duration-us", &dur].iter().map(|s| s.to_string()).collect();
    if let Some(p) = &a.config {
        args.extend(["--config".to_string(), p.to_string_lossy().into_owned()]);
    }
    if let Some(ms) = a.scenario.controller_phase_ms {
        args.extend(["--controller-phase-ms".to_string(), ms.to_string()]);
    }
    args.extend(RtArgs::controller_flags(&crate::engine::rt::request()));
    let session = crate::engine::session::Session {
        link: a.link.clone().unwrap_or_else(|| unique_link_name("run")),
        clock,
        scenario_digest: crate::engine::session::scenario_digest(&"toy", cfg),
        config_digest: 0,
        settings: crate::engine::session::settings(&"toy", cfg),
        connect_timeout: RUN_CONNECT_TIMEOUT,
        peer_timeout: Duration::from_secs(2),
        announce_start: false,
    };
    let child = spawn_controller(&session.link, clock, a.record.as_ref(), &args)?;
    toy_plant_side(cfg, &session)?;
    wait_controller(child)?;
    if let Some(p) = &a.record {
        println!("log               {} (written by the controller process)", p.display());
    }
    toy_end()
}

/// `--toy --transport qemu|udp` is refused before any loop starts; this keeps the matches total.
fn unreachable_qemu<T>() -> Result<T, CliError> {
    Err(CliError::usage(
        "`--toy` runs over `--transport inproc` or `iceoryx2` only (it has no firmware, and no \
         UDP link)",
    ))
}

/// `hil run` of the DP model on `clock`: in this process, or the controller in a child process.
pub fn cmd_run_dp(a: &RunArgs, clock: Clock) -> Result<(), CliError> {
    use crate::studies::run::{ControllerKind, LinkKind, RunFailure, RunOptions};
    let scenario = a.scenario.resolve().map_err(|e| CliError::usage(e.to_string()))?;
    check_output_every(a.output_every, scenario.controller_period_us())?;
    check_phase(clock, &scenario)?;
    let criterion = a.verdict.criterion()?;
    if let Some(dir) = &a.out {
        crate::studies::run::prepare_out_dir(dir, a.force)
            .map_err(|e| CliError::usage(e.to_string()))?;
    }
    let (link, controller) = match a.transport {
        TransportKind::Inproc => (LinkKind::Inproc, ControllerKind::Native),
        TransportKind::Iceoryx2 if a.clock == ClockKind::Realtime => {
            (LinkKind::Iceoryx2, ControllerKind::Native)
        }
        TransportKind::Iceoryx2 => (LinkKind::Iceoryx2, ControllerKind::Native),
        TransportKind::Qemu => (LinkKind::Inproc, ControllerKind::Qemu(a.firmware.clone())),
        TransportKind::Udp if a.clock == ClockKind::Lockstep => {
            return Err(CliError::usage(
                "--transport udp runs in real time only (give --clock realtime): a lockstep run \
                 needs a link that has delivered a frame when its send returns",
            ));
        }
        TransportKind::Udp => (LinkKind::Udp, ControllerKind::Native),
    };
    let opts = RunOptions {
        db: a.scenario.db(&scenario),
        scenario,
        out: a.out.clone(),
        record: a.record.clone(),
        output_every_s: a.output_every,
        controller,
        plots: !a.no_plots,
        link,
        clock,
        criterion,
    };
    let long = opts.scenario.duration_s > 1800.0;
    if long {
        eprintln!(
            "hil: running {} s of simulated time ({} {}, β = {}°)…",
            opts.scenario.duration_s,
            opts.scenario.preset.name(),
            opts.scenario.controller.name(),
            opts.scenario.environment.heading_deg
        );
    }
    let summary = if opts.link == LinkKind::Iceoryx2 {
        // The controller in its own process (`hil controller`, given the resolved scenario), the
        // plant side here: the code of `hil plant`.
        let session = crate::engine::session::Session {
            link: a.link.clone().unwrap_or_else(|| unique_link_name("run")),
            clock,
            scenario_digest: 0,
            config_digest: 0,
            settings: Vec::new(),
            connect_timeout: RUN_CONNECT_TIMEOUT,
            peer_timeout: Duration::from_secs(2),
            announce_start: false,
        };
        // The scenario's file lives until the controller is done.
        let dir = tempfile::tempdir()
            .map_err(|e| CliError::failed(format!("temporary directory: {e}")))?;
        let mut flags = resolved_scenario_flags(dir.path(), &opts.scenario, &opts.db)?;
        flags.extend(RtArgs::controller_flags(&crate::engine::rt::request()));
        let child = spawn_controller(&session.link, clock, a.record.as_ref(), &flags)?;
        let summary = match dp_plant_side(&opts, session) {
            Ok(s) => s,
            Err(e) => {
                if crate::cli::signals::stop_requested() {
                    // Stopped before the run began: the controller was told and stops too.
                    grace_controller(child, Duration::from_secs(3));
                }
                return Err(e);
            }
        };
        wait_controller(child)?;
        drop(dir);
        summary
    } else {
        match crate::studies::run::run(&opts) {
            Ok(o) => o.summary,
            Err(RunFailure::Stopped { summary: Some(s) }) => *s,
            Err(e) => return Err(e.into()),
        }
    };
    print_run_summary(&summary, a.out.as_deref(), a.verdict.fail_on_loss)
}
