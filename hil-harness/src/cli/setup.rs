//! What several subcommands build: the DP controller of a scenario, the plant side of a
//! two-process run, and the `hil controller` child process of `hil run --transport iceoryx2`
//! with the resolved scenario it is handed.

use std::path::{Path, PathBuf};
use std::time::Duration;

use crate::cli::error::{CliError, session_error};
use crate::cli::report::print_summary;
use crate::dp::scenario::Scenario;
use crate::engine::clock::Clock;
use crate::engine::fixture::ToyPlant;
use crate::engine::session::{Session, run_plant_side, scenario_digest, settings};
use crate::studies::bench::{Spawned, spawn_child};
use crate::studies::run::{RunOptions, RunSummaryFile};

/// The host-native DP controller of a scenario, configured exactly as `hil run` configures it
/// ([`controller_config`]), and the digest of its configuration.
pub fn dp_controller(
    scenario: &crate::dp::scenario::Scenario,
    db: &std::path::Path,
) -> Result<(crate::dp::controller_side::DpController, u64), CliError> {
    let ccfg = controller_config(scenario, db)?;
    let digest = ccfg.digest();
    let ctl = crate::dp::controller_side::DpController::new(
        ccfg,
        crate::dp::controller_side::restart_times(scenario),
    )
    .map_err(|e| CliError::usage(e.to_string()))?;
    Ok((ctl, digest))
}

/// The controller configuration `hil run` gives a scenario's controller (the plant is built
/// once from the database `db` to derive the controller's vessel model).
pub fn controller_config(
    scenario: &crate::dp::scenario::Scenario,
    db: &std::path::Path,
) -> Result<controller::ControllerConfig, CliError> {
    let usage = |e: &dyn std::fmt::Display| CliError::usage(e.to_string());
    let db = plant::HydroDatabase::load(db).map_err(|e| usage(&e))?;
    let (_, ccfg) =
        crate::dp::plant_side::DpPlant::new(&db, scenario, 1_000_000).map_err(|e| usage(&e))?;
    Ok(ccfg)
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
    let provenance = crate::studies::run::provenance(opts).map_err(|e| usage(&e))?;
    let every_us = ((opts.output_every_s * 1e6).round() as u64).max(s.controller_period_us());
    let (mut plant, ccfg) =
        crate::dp::plant_side::DpPlant::new(&db, s, every_us).map_err(|e| usage(&e))?;
    let cfg = crate::studies::run::loop_config(s);
    session.config_digest = ccfg.digest();
    session.scenario_digest = scenario_digest(s, &cfg);
    session.settings = settings(s, &cfg);
    let outcome = match run_plant_side(&mut plant, &cfg, &session) {
        Ok(o) => o,
        Err(m) if m.lost_peer() => {
            let t = plant.samples.last().map_or(0.0, |x| x.t_s);
            let Some(dir) = &opts.out else {
                return Err(failed(&format!("{m}; the run stopped at t = {t:.1} s")));
            };
            crate::studies::run::write_partial_outputs(dir, &plant, opts.plots, &opts.criterion)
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
            Some(crate::studies::run_realtime::realtime_file(speedup, r, None))
        }
        _ => None,
    };
    let summary = crate::studies::run::summary_file(
        opts,
        &plant,
        &outcome.loop_summary,
        wall,
        rt,
        provenance,
    );
    if let Some(dir) = &opts.out {
        crate::studies::run::write_outputs(
            dir,
            &summary,
            &plant,
            opts.plots,
            outcome.realtime.as_ref(),
        )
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

/// Waits for a `hil controller` child to exit and checks that it succeeded (or, when this
/// process was asked to stop, that it stopped: the terminal's Ctrl-C reaches it too).
pub fn wait_controller(mut child: Spawned) -> Result<(), CliError> {
    let status = child
        .child
        .0
        .wait()
        .map_err(|e| CliError { code: 1, message: format!("controller process: {e}") })?;
    let stopped = crate::cli::signals::stop_requested() && matches!(status.code(), Some(130 | 143));
    if !status.success() && !stopped {
        return Err(CliError { code: 1, message: format!("controller process failed ({status})") });
    }
    Ok(())
}

/// Gives a `hil controller` child that is stopping on its own up to `grace` to exit (and so
/// remove its iceoryx2 resources) before it is killed.
pub fn grace_controller(mut child: Spawned, grace: Duration) {
    let t0 = std::time::Instant::now();
    while t0.elapsed() < grace {
        if !matches!(child.child.0.try_wait(), Ok(None)) {
            return;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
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
