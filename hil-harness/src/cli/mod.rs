//! The `hil` command line (clap derive).
//!
//! Exit codes: 0 success; 1 the run or check failed (a replay diverged, a link broke);
//! 2 the command line or a configuration file is wrong, or the two sides of a two-process run
//! disagree (clap's own usage errors also exit with 2).

pub mod hydro;
pub mod run;
pub mod side;

use std::fmt;
use std::path::PathBuf;
use std::time::Duration;

use clap::{Args, Parser, Subcommand, ValueEnum};

use crate::engine::clock::Clock;
use crate::engine::config::RunConfig;
use crate::engine::fixture::{ToyController, ToyPlant};
use crate::engine::lockstep::run_lockstep;
use crate::engine::realtime::run_realtime;
use crate::engine::replay::replay;
use crate::engine::run::RunSummary;
use crate::link::inproc_pair;
use crate::link::ipc::unique_link_name;
use crate::link::record;
use crate::studies::bench::{
    PeerOptions, RoundTripOptions, ipc_roundtrip, run_ipc_peer, run_udp_peer, udp_roundtrip,
};

/// The DP hardware-in-the-loop rig.
#[derive(Debug, Parser)]
#[command(name = "hil", version, about)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Cmd,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Cmd {
    /// Run one scenario: plant and controller over a link, in lockstep or real time.
    Run(RunArgs),
    /// Run a campaign of scenarios (headings × periods) and report the statistics.
    Campaign(CampaignArgs),
    /// Feed a log's sensor frames to the controller again and check its commands bit for bit.
    Replay(ReplayArgs),
    /// Run the plant side on its own, talking to `hil controller` over iceoryx2.
    Plant(crate::cli::side::PlantArgs),
    /// Run the controller side on its own, talking to `hil plant` over iceoryx2.
    Controller(crate::cli::side::ControllerArgs),
    /// Measure the transports: iceoryx2 versus UDP loopback round trip.
    Bench(BenchArgs),
    /// Build or check the hydrodynamic database.
    Hydro(HydroArgs),
    /// Measure the firmware: flash, static RAM, instructions per step in QEMU.
    Firmware(FirmwareArgs),
    /// An echo peer for `hil bench` and the tests (not for operators).
    #[command(hide = true)]
    Peer(PeerArgs),
}

/// Arguments of `hil firmware`.
#[derive(Debug, Args)]
pub struct FirmwareArgs {
    /// What to measure (`perf`: the table of docs/PERFORMANCE.md).
    #[arg(value_parser = ["perf"])]
    pub what: String,
    /// The firmware's directory (built with `cargo build --release` there).
    #[arg(long, default_value = "firmware")]
    pub dir: PathBuf,
    /// A second firmware directory (another checkout, built the same way) measured by the same
    /// command: prints both and their ratio after the table.
    #[arg(long)]
    pub baseline: Option<PathBuf>,
}

/// The `--clock` argument: the name of an [`Clock`], whose speed-up `--speedup` gives
/// (`clock_of` joins the two).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ClockKind {
    /// Virtual time: deterministic, as fast as the CPU allows.
    Lockstep,
    /// Wall-clock paced, the controller in its own loop.
    Realtime,
}

/// The transport of a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum TransportKind {
    /// An in-process channel.
    Inproc,
    /// iceoryx2 shared memory.
    Iceoryx2,
    /// The controller firmware in QEMU's mps2-an386 (Cortex-M4F) over its UART: processor in
    /// the loop, lockstep.
    Qemu,
}

/// Arguments of `hil run`.
#[derive(Debug, Args)]
pub struct RunArgs {
    /// The scenario: preset, file and flags.
    #[command(flatten)]
    pub scenario: crate::cli::run::ScenarioArgs,
    /// Write summary.json, timeseries.csv and the PNG plots into DIR.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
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
    /// Log every frame that crosses the link to FILE.
    #[arg(long, value_name = "FILE")]
    pub record: Option<PathBuf>,
    /// Run the harness's toy plant and PD controller instead of the DP model (a self-test of
    /// the harness; not the vessel).
    #[arg(long)]
    pub toy: bool,
}

pub use crate::cli::run::CampaignArgs;

/// Arguments of `hil replay`.
#[derive(Debug, Args)]
pub struct ReplayArgs {
    /// The log written by `hil run --record`.
    pub log: PathBuf,
    /// The scenario the log was recorded with (the same flags as `hil run`): it fixes the
    /// controller's configuration.
    #[command(flatten)]
    pub scenario: crate::cli::run::ScenarioArgs,
    /// Replay into the toy controller (for logs of `hil run --toy`).
    #[arg(long)]
    pub toy: bool,
}

pub use crate::cli::side::{ControllerArgs, PlantArgs, SideArgs};

/// Arguments of `hil bench`.
#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Measure the iceoryx2 and UDP loopback round trips.
    #[arg(long)]
    pub roundtrip: bool,
    /// Round trips measured per transport.
    #[arg(long, default_value_t = 100_000, value_parser = clap::value_parser!(u64).range(1..=10_000_000), allow_negative_numbers = true)]
    pub iterations: u64,
    /// Round trips made first and not measured.
    #[arg(long, default_value_t = 10_000, allow_negative_numbers = true)]
    pub warmup: u64,
    /// Frame length (bytes).
    #[arg(long, default_value_t = 64, value_parser = clap::value_parser!(u64).range(1..=263), allow_negative_numbers = true)]
    pub frame_len: u64,
}

pub use crate::cli::hydro::HydroArgs;

/// The peer's transport.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum PeerTransport {
    /// iceoryx2 (needs `--link`).
    Iceoryx2,
    /// UDP on 127.0.0.1.
    Udp,
}

/// Arguments of the hidden `hil peer`.
#[derive(Debug, Args)]
pub struct PeerArgs {
    /// Transport.
    #[arg(long, value_enum)]
    pub transport: PeerTransport,
    /// Link name (iceoryx2).
    #[arg(long, required_if_eq("transport", "iceoryx2"))]
    pub link: Option<String>,
    /// Heartbeat period (µs; 0 = none).
    #[arg(long, default_value_t = 0, allow_negative_numbers = true)]
    pub heartbeat_us: u64,
    /// Exit after this long without input (ms).
    #[arg(long, default_value_t = 10_000, allow_negative_numbers = true)]
    pub idle_timeout_ms: u64,
}

/// A failure with its exit code.
#[derive(Debug)]
pub struct CliError {
    /// 1: the run or check failed; 2: bad input.
    pub code: u8,
    /// What went wrong.
    pub message: String,
}

impl CliError {
    fn usage(message: impl Into<String>) -> Self {
        Self { code: 2, message: message.into() }
    }
    fn failed(message: impl Into<String>) -> Self {
        Self { code: 1, message: message.into() }
    }
}

impl fmt::Display for CliError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for CliError {}

pub(crate) fn print_summary(s: &RunSummary) {
    println!("end tick          {} µs", s.end_us);
    println!("controller steps  {}", s.controller_steps);
    println!("frames in/out     {} / {}", s.frames_to_controller, s.frames_to_plant);
    println!(
        "decode errors     controller {}, plant {}",
        s.decode_errors_at_controller, s.decode_errors_at_plant
    );
    println!("sensor link       {:?}", s.sensor_link);
    println!("command link      {:?}", s.command_link);
    println!("digest            {:#018x}", s.digest);
}

pub(crate) fn load_config(
    path: &Option<PathBuf>,
    seed: Option<u64>,
    duration_us: Option<u64>,
) -> Result<RunConfig, CliError> {
    let mut cfg = match path {
        Some(p) => RunConfig::load(p).map_err(|e| CliError::usage(e.to_string()))?,
        None => RunConfig::default(),
    };
    if let Some(s) = seed {
        cfg.seed = s;
    }
    if let Some(d) = duration_us {
        cfg.duration_us = d;
    }
    Ok(cfg)
}

pub(crate) fn check_speedup(speedup: f64) -> Result<(), CliError> {
    if speedup.is_finite() && speedup > 0.0 {
        Ok(())
    } else {
        Err(CliError::usage(format!("--speedup {speedup} must be a finite number > 0")))
    }
}

/// The clock of `--clock` and `--speedup`: a lockstep run runs as fast as it can, so a
/// `--speedup` given with it would be ignored and is refused instead.
pub(crate) fn clock_of(clock: ClockKind, speedup: Option<f64>) -> Result<Clock, CliError> {
    match (clock, speedup) {
        (ClockKind::Lockstep, Some(x)) => Err(CliError::usage(format!(
            "--speedup {x} applies to `--clock realtime` only (a lockstep run has no wall clock \
             to pace): add `--clock realtime` or drop `--speedup`"
        ))),
        (ClockKind::Lockstep, None) => Ok(Clock::Lockstep),
        (ClockKind::Realtime, x) => {
            let speedup = x.unwrap_or(1.0);
            check_speedup(speedup)?;
            Ok(Clock::Realtime { speedup })
        }
    }
}

/// Checks `--output-every` against the controller period: the plant keeps one sample per
/// controller period, so any other interval would be rounded to a multiple of it.
pub(crate) fn check_output_every(every_s: f64, period_us: u64) -> Result<(), CliError> {
    // Divided, not multiplied, so that 100000 µs prints as 0.1 s.
    let secs = |k: u64| (k * period_us) as f64 / 1e6;
    let period_s = secs(1);
    let every_us = every_s * 1e6;
    let k = (every_us / period_us as f64).round();
    // A microsecond of slack for decimal input such as 0.3 = 3 × 0.1.
    let whole = every_s.is_finite() && k >= 1.0 && (every_us - k * period_us as f64).abs() < 1.0;
    if whole {
        Ok(())
    } else {
        Err(CliError::usage(format!(
            "--output-every {every_s}: must be a whole multiple of the controller period \
             {period_s} s ({period_s}, {}, {}, … s)",
            secs(2),
            secs(3)
        )))
    }
}

fn cmd_run(a: &RunArgs) -> Result<(), CliError> {
    let clock = clock_of(a.clock, a.speedup)?;
    if !a.toy {
        return cmd_run_dp(a, clock);
    }
    let cfg = load_config(&a.config, a.scenario.seed, a.duration_us)?;
    if a.transport == TransportKind::Qemu {
        return Err(CliError::usage(
            "`--toy` has no firmware: use `--transport inproc` or `iceoryx2`",
        ));
    }
    let loop_cfg = cfg.to_loop_config();
    if a.transport == TransportKind::Iceoryx2 {
        return toy_two_processes(a, &loop_cfg, clock);
    }
    let mut plant = ToyPlant::new(10.0, -5.0, 0.2);
    let mut ctrl = ToyController::new();
    if let Clock::Realtime { speedup } = clock {
        let summary = match a.transport {
            TransportKind::Inproc => {
                let mut rec = match &a.record {
                    Some(p) => {
                        Some(record::create_file(p).map_err(|e| CliError::failed(e.to_string()))?)
                    }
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
            TransportKind::Iceoryx2 | TransportKind::Qemu => unreachable_qemu()?,
        };
        println!("real time ×{speedup}, {} µs simulated", loop_cfg.duration_us);
        println!("{summary}");
        println!("toy plant offset         {:.4} m", plant.offset_m());
        return Ok(());
    }
    let mut rec = match &a.record {
        Some(p) => Some(record::create_file(p).map_err(|e| CliError::failed(e.to_string()))?),
        None => None,
    };
    let result = match a.transport {
        TransportKind::Inproc => {
            let (mut p, mut c) = inproc_pair();
            run_lockstep(&mut plant, &mut ctrl, &mut p, &mut c, &loop_cfg, rec.as_mut())
        }
        TransportKind::Iceoryx2 | TransportKind::Qemu => unreachable_qemu()?,
    };
    let summary = result.map_err(|e| CliError::failed(e.to_string()))?;
    if let (Some(r), Some(p)) = (rec, &a.record) {
        let n = r.records();
        r.finish().map_err(|e| CliError::failed(format!("{}: {e}", p.display())))?;
        println!("log               {} ({n} records)", p.display());
    }
    print_summary(&summary);
    println!("toy plant offset  {:.4} m", plant.offset_m());
    Ok(())
}

/// `hil run --toy --transport iceoryx2`: the toy controller in a `hil controller` process, the
/// toy plant in this one ([`crate::cli::side`]).
fn toy_two_processes(
    a: &RunArgs,
    cfg: &crate::engine::run::LoopConfig,
    clock: Clock,
) -> Result<(), CliError> {
    use crate::cli::side::{spawn_controller, toy_plant_side, wait_controller};
    let seed = cfg.seed.to_string();
    let dur = cfg.duration_us.to_string();
    let mut args: Vec<String> =
        ["--toy", "--seed", &seed, "--duration-us", &dur].iter().map(|s| s.to_string()).collect();
    if let Some(p) = &a.config {
        args.extend(["--config".to_string(), p.to_string_lossy().into_owned()]);
    }
    let session = crate::engine::session::Session {
        link: unique_link_name("run"),
        clock,
        scenario_digest: crate::engine::session::scenario_digest(&"toy", cfg),
        config_digest: 0,
        connect_timeout: crate::cli::side::RUN_CONNECT_TIMEOUT,
        peer_timeout: Duration::from_secs(2),
        announce_start: false,
    };
    let child = spawn_controller(&session.link, clock, a.record.as_ref(), &args)?;
    toy_plant_side(cfg, &session)?;
    wait_controller(child)?;
    if let Some(p) = &a.record {
        println!("log               {} (written by the controller process)", p.display());
    }
    Ok(())
}

/// The host-native DP controller of a scenario, configured exactly as `hil run` configures it
/// (the plant is built once from the database `db` to derive the controller's vessel model),
/// and the digest of its configuration.
pub(crate) fn dp_controller(
    scenario: &crate::dp::scenario::Scenario,
    db: &std::path::Path,
) -> Result<(crate::dp::DpController, u64), CliError> {
    let usage = |e: &dyn std::fmt::Display| CliError::usage(e.to_string());
    let db = plant::HydroDatabase::load(db).map_err(|e| usage(&e))?;
    let (_, ccfg) = crate::dp::DpPlant::new(&db, scenario, 1_000_000).map_err(|e| usage(&e))?;
    let digest = ccfg.digest();
    let ctl = crate::dp::DpController::new(ccfg, crate::dp::restart_times(scenario))
        .map_err(|e| usage(&e))?;
    Ok((ctl, digest))
}

fn cmd_replay(a: &ReplayArgs) -> Result<(), CliError> {
    let log = record::read_file(&a.log).map_err(|e| CliError::usage(e.to_string()))?;
    let s = if a.toy {
        replay(&log, &mut ToyController::new())
    } else {
        let scenario = a.scenario.resolve().map_err(|e| CliError::usage(e.to_string()))?;
        let (mut ctl, _) = dp_controller(&scenario, &a.scenario.db())?;
        replay(&log, &mut ctl)
    }
    .map_err(|e| CliError::failed(format!("{}: {e}", a.log.display())))?;
    println!(
        "replay of {} matches: {} frames in ({} undecodable, skipped), {} steps, {} command \
         frames identical",
        a.log.display(),
        s.frames_in,
        s.undecodable_in,
        s.steps,
        s.frames_compared
    );
    Ok(())
}

fn cmd_bench(a: &BenchArgs) -> Result<(), CliError> {
    if !a.roundtrip {
        return Err(CliError::usage("`hil bench` needs a measurement: `--roundtrip`"));
    }
    let exe = std::env::current_exe().map_err(|e| CliError::failed(format!("own path: {e}")))?;
    let o = RoundTripOptions {
        iterations: a.iterations as usize,
        warmup: a.warmup as usize,
        frame_len: a.frame_len as usize,
        timeout: Duration::from_secs(10),
    };
    let ipc = ipc_roundtrip(&exe, &o).map_err(CliError::failed)?;
    let udp = udp_roundtrip(&exe, &o).map_err(CliError::failed)?;
    println!(
        "round trip of a {}-byte frame, {} iterations after {} warm-up, both sides busy-waiting, \
         peer in a child process",
        o.frame_len, o.iterations, o.warmup
    );
    println!("iceoryx2       {ipc}");
    println!("udp loopback   {udp}");
    let ratio = udp.p50.as_secs_f64() / ipc.p50.as_secs_f64().max(1e-12);
    println!("p50 ratio udp/iceoryx2 = {ratio:.2}");
    Ok(())
}

fn cmd_peer(a: &PeerArgs) -> Result<(), CliError> {
    let opts = PeerOptions {
        heartbeat_us: a.heartbeat_us,
        idle_timeout: Duration::from_millis(a.idle_timeout_ms),
    };
    match a.transport {
        PeerTransport::Udp => run_udp_peer(opts),
        PeerTransport::Iceoryx2 => run_ipc_peer(a.link.as_deref().unwrap_or_default(), opts),
    }
    .map_err(CliError::failed)
}

/// `--toy --transport qemu` is refused before any loop starts; this keeps the matches total.
fn unreachable_qemu<T>() -> Result<T, CliError> {
    Err(CliError::usage("`--toy` has no firmware: use `--transport inproc` or `iceoryx2`"))
}

fn cmd_run_dp(a: &RunArgs, clock: Clock) -> Result<(), CliError> {
    use crate::studies::run::{ControllerKind, LinkKind, RunFailure, RunOptions};
    let scenario = a.scenario.resolve().map_err(|e| CliError::usage(e.to_string()))?;
    check_output_every(a.output_every, scenario.controller_period_us())?;
    let (link, controller) = match a.transport {
        TransportKind::Inproc => (LinkKind::Inproc, ControllerKind::Native),
        TransportKind::Iceoryx2 if a.clock == ClockKind::Realtime => {
            (LinkKind::Iceoryx2, ControllerKind::Native)
        }
        TransportKind::Iceoryx2 => (LinkKind::Iceoryx2, ControllerKind::Native),
        TransportKind::Qemu => (LinkKind::Inproc, ControllerKind::Qemu(a.firmware.clone())),
    };
    let opts = RunOptions {
        scenario,
        db: a.scenario.db(),
        out: a.out.clone(),
        record: a.record.clone(),
        output_every_s: a.output_every,
        controller,
        plots: !a.no_plots,
        link,
        clock,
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
    let to_cli = |e: RunFailure| match e {
        RunFailure::Setup(m) => CliError::usage(m),
        RunFailure::Run(m) => CliError::failed(m),
    };
    let summary = if opts.link == LinkKind::Iceoryx2 {
        // The controller in its own process (`hil controller`, given the resolved scenario), the
        // plant side here: the code of `hil plant`.
        use crate::cli::side::{
            dp_plant_side, resolved_scenario_flags, spawn_controller, wait_controller,
        };
        let session = crate::engine::session::Session {
            link: unique_link_name("run"),
            clock,
            scenario_digest: 0,
            config_digest: 0,
            connect_timeout: crate::cli::side::RUN_CONNECT_TIMEOUT,
            peer_timeout: Duration::from_secs(2),
            announce_start: false,
        };
        // The scenario's file lives until the controller is done.
        let dir = tempfile::tempdir()
            .map_err(|e| CliError::failed(format!("temporary directory: {e}")))?;
        let flags = resolved_scenario_flags(dir.path(), &opts.scenario, &opts.db)?;
        let child = spawn_controller(&session.link, clock, a.record.as_ref(), &flags)?;
        let summary = dp_plant_side(&opts, session)?;
        wait_controller(child)?;
        drop(dir);
        summary
    } else {
        crate::studies::run::run(&opts).map_err(to_cli)?.summary
    };
    print_run_summary(&summary, a.out.as_deref())
}

/// Prints a DP run's summary to stdout; a run with problems is an error (exit code 1).
pub(crate) fn print_run_summary(
    summary: &crate::studies::run::RunSummaryFile,
    out: Option<&std::path::Path>,
) -> Result<(), CliError> {
    let s = summary;
    let st = &s.stats;
    println!(
        "{} {} β = {}° Hs = {} m Tp = {} s, {} s simulated",
        s.preset, s.controller, s.heading_deg, s.hs_m, s.tp_s, s.duration_s
    );
    println!("offset          max {:.3} m   rms {:.3} m", st.max_offset_m, st.rms_offset_m);
    println!(
        "heading error   max {:.3}°   rms {:.3}°",
        st.max_heading_error_deg, st.rms_heading_error_deg
    );
    println!(
        "acceleration    surge {:.3}  sway {:.3}  heave {:.3} m/s² (max)",
        st.max_surge_acc_ms2, st.max_sway_acc_ms2, st.max_heave_acc_ms2
    );
    println!("roll / pitch    {:.3}° / {:.3}° (max)", st.max_roll_deg, st.max_pitch_deg);
    if let (Some(m), Some(r)) = (st.max_path_error_m, st.rms_path_error_m) {
        println!("path error      max {m:.3} m   rms {r:.3} m");
    }
    if let Some(u) = st.max_thrust_utilisation {
        println!("thrust          max utilisation {:.1} %", 100.0 * u);
    }
    for e in &st.exceedances {
        println!("LIMIT EXCEEDED  {e}");
    }
    for al in &s.alarms {
        println!("alarm           {} from t = {:.1} s", al.alarm, al.first_t_s);
    }
    for p in &s.problems {
        println!("problem         {p}");
    }
    if let Some(rt) = &s.realtime {
        let f = |t: &Option<crate::studies::run::TimingFile>| {
            t.as_ref().map_or("-".to_string(), |t| {
                format!("p50 {:.0} µs  p99 {:.0} µs  max {:.0} µs", t.p50_us, t.p99_us, t.max_us)
            })
        };
        println!("latency         {}", f(&rt.latency));
        println!("period jitter   {}", f(&rt.controller_jitter));
        println!("deadline misses {}", rt.deadline_misses);
    }
    println!(
        "steps {}  wall {:.2} s  ×{:.0} real time  digest {}",
        s.steps, s.wall_time_s, s.realtime_factor, s.digest
    );
    if let Some(dir) = out {
        println!("results in {}", dir.display());
    }
    if !s.problems.is_empty() {
        return Err(CliError::failed("the run had problems (listed above)".to_string()));
    }
    Ok(())
}

fn cmd_campaign(a: &CampaignArgs) -> Result<(), CliError> {
    use crate::studies::run::RunFailure;
    let opts = crate::studies::campaign::CampaignOptions {
        preset: a.preset,
        jobs: a.jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get())),
        out: a.out.clone(),
        db: a.db.clone().unwrap_or_else(crate::dp::default_db),
        actuation: a.actuation,
        duration_s: a.duration,
        seed: a.seed,
        base: None,
    };
    if let Some(d) = a.duration
        && !(d.is_finite() && d > 0.0)
    {
        return Err(CliError::usage(format!("--duration {d}: must be > 0 s")));
    }
    let t0 = std::time::Instant::now();
    let runs = crate::studies::campaign::run_campaign(&opts).map_err(|e| match e {
        RunFailure::Setup(m) => CliError::usage(m),
        RunFailure::Run(m) => CliError::failed(m),
    })?;
    let table = match a.preset {
        crate::studies::campaign::CampaignPreset::Validation => a.out.join("results.md"),
        _ => a.out.join("summary.csv"),
    };
    println!(
        "{} runs in {:.1} s; {} and figures in {}",
        runs.len(),
        t0.elapsed().as_secs_f64(),
        table.display(),
        a.out.display()
    );
    Ok(())
}

/// Runs one parsed command line.
pub fn run(cli: &Cli) -> Result<(), CliError> {
    match &cli.command {
        Cmd::Run(a) => cmd_run(a),
        Cmd::Campaign(a) => cmd_campaign(a),
        Cmd::Replay(a) => cmd_replay(a),
        Cmd::Plant(a) => crate::cli::side::cmd_plant(a),
        Cmd::Controller(a) => crate::cli::side::cmd_controller(a),
        Cmd::Bench(a) => cmd_bench(a),
        Cmd::Firmware(a) => {
            let p = crate::studies::firmware_perf::measure(&a.dir).map_err(CliError::usage)?;
            print!("{}", p.table());
            if let Some(b) = &a.baseline {
                let base = crate::studies::firmware_perf::measure(b).map_err(CliError::usage)?;
                println!("\nagainst the baseline in {}:\n", b.display());
                print!("{}", p.comparison(&base));
            }
            Ok(())
        }
        Cmd::Hydro(a) => match crate::cli::hydro::run(a) {
            Ok(text) => {
                print!("{text}");
                Ok(())
            }
            // Bad input files and arguments: the message names the file and line.
            Err(e) => Err(CliError::usage(e.to_string())),
        },
        Cmd::Peer(a) => cmd_peer(a),
    }
}
