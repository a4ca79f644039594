//! `hil run` for the DP plant and controller: set the scenario up, run the loop, write the
//! results (`summary.json`, `timeseries.csv`, PNG plots) and return the summary.

use std::path::{Path, PathBuf};
use std::time::Instant;

use serde::{Deserialize, Serialize};

use crate::dp::SetupError;
use crate::dp::controller_side::{DpController, restart_times};
use crate::dp::log_meta::{LogMeta, LoggedController};
use crate::dp::plant_side::DpPlant;
use crate::dp::scenario::{Actuation, Scenario};
use crate::engine::clock::Clock;
use crate::engine::lockstep::run_lockstep;
use crate::engine::run::{LoopConfig, RunSummary};
use crate::engine::sides::ControllerSide;
use crate::link::Transport;
use crate::results::metrics::{DirectionDrops, FramesDropped, StatsSummary, TopsideLimits};
use crate::results::output::{atomic_write, timeseries_csv};
use crate::results::provenance::{Build, DataFile, Host, Provenance};
use crate::results::verdict::{Criterion, Ending, Verdict, judge};
use crate::studies::run_plots::{RUN_PLOTS, TIMING_PLOTS, draw_run_plots, draw_timing_plots};
use crate::studies::run_realtime::{RealtimeFile, realtime_file};

/// Which controller runs.
#[derive(Debug, Clone, PartialEq)]
pub enum ControllerKind {
    /// `controller::Controller<f64>` in this process.
    Native,
    /// The firmware in QEMU (processor in the loop), from this ELF file.
    Qemu(PathBuf),
}

/// The link between the two sides of a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LinkKind {
    /// An in-process channel.
    Inproc,
    /// iceoryx2 shared memory. [`run`] opens both ends in this process (lockstep only); `hil run
    /// --transport iceoryx2` and `hil plant` instead run the controller in its own process
    /// ([`crate::cli::setup::dp_plant_side`]).
    Iceoryx2,
    /// UDP datagrams on the loopback interface, both ends in this process (real time only).
    Udp,
}

/// Everything one run needs.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// The scenario.
    pub scenario: Scenario,
    /// The hydrodynamic database file.
    pub db: PathBuf,
    /// Where to write the results (`None`: nothing written).
    pub out: Option<PathBuf>,
    /// Log every frame to this file.
    pub record: Option<PathBuf>,
    /// Interval of the rows of `timeseries.csv` and of the plotted points (s).
    pub output_every_s: f64,
    /// Which controller.
    pub controller: ControllerKind,
    /// Whether to draw the PNG plots.
    pub plots: bool,
    /// The link between the sides.
    pub link: LinkKind,
    /// The clock (real time: the controller in its own thread).
    pub clock: Clock,
    /// The criterion of the summary's verdict.
    pub criterion: Criterion,
}

/// Why a run failed.
#[derive(Debug, thiserror::Error)]
pub enum RunFailure {
    /// The database cannot be read or is invalid (its message names the file and line).
    #[error(transparent)]
    Database(#[from] plant::PlantError),
    /// The plant or controller of the scenario cannot be built.
    #[error(transparent)]
    Setup(#[from] SetupError),
    /// The chosen clock, transport and controller do not go together.
    #[error("{0}")]
    Unsupported(&'static str),
    /// A fault a study builds does not parse.
    #[error("{spec}: {source}")]
    Fault {
        /// The fault's `--fault` text.
        spec: String,
        /// Why.
        source: crate::dp::faults::FaultParseError,
    },
    /// The firmware in QEMU did not start (the ELF, QEMU or the handshake).
    #[error(transparent)]
    QemuStart(crate::dp::qemu::QemuError),
    /// The firmware in QEMU stopped the run.
    #[error(transparent)]
    Qemu(crate::dp::qemu::QemuError),
    /// The firmware refused the scenario's controller configuration (it says why).
    #[error("{0}")]
    FirmwareConfig(crate::dp::qemu::ConfigRefused),
    /// A link could not be opened.
    #[error(transparent)]
    Link(#[from] crate::link::LinkError),
    /// The frame log could not be created.
    #[error(transparent)]
    Log(#[from] crate::link::record::LogError),
    /// The loop stopped with an error (a link broke, a peer stalled, the log failed).
    #[error(transparent)]
    Loop(#[from] crate::engine::run::RunError),
    /// An output file could not be written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// A table a report is written from is broken (a campaign's `summary.csv`).
    #[error("{path}:{line}: {what}")]
    Table {
        /// The file.
        path: PathBuf,
        /// The line (from 1).
        line: usize,
        /// What is wrong.
        what: String,
    },
    /// An output file could not be written atomically.
    #[error(transparent)]
    Write(#[from] crate::results::output::WriteError),
    /// `summary.json` could not be serialised.
    #[error(transparent)]
    Json(#[from] serde_json::Error),
    /// A figure could not be drawn.
    #[error(transparent)]
    Plot(#[from] crate::results::plots::PlotError),
    /// The campaign's threads could not be started.
    #[error("thread pool: {0}")]
    ThreadPool(#[from] rayon::ThreadPoolBuildError),
    /// A sharded campaign waits for other shards, or its merge or a record is refused.
    #[error(transparent)]
    Shard(#[from] crate::studies::shard_error::ShardError),
    /// A stop was asked for ([`crate::engine::stop`]): the run ended early, its partial outputs
    /// written (`summary` is `None` when it was stopped before it began).
    #[error("{}", stopped_text(summary.as_deref()))]
    Stopped {
        /// The partial run's summary (`completed: false`).
        summary: Option<Box<RunSummaryFile>>,
    },
    /// One run of a campaign failed.
    #[error("{run}: {source}")]
    InRun {
        /// The run's name.
        run: String,
        /// Why.
        source: Box<RunFailure>,
    },
}

fn stopped_text(summary: Option<&RunSummaryFile>) -> String {
    match summary.and_then(|s| s.stopped_at_s) {
        Some(t) => format!("stopped at t = {t:.1} s"),
        None => "stopped before the run began".into(),
    }
}

impl RunFailure {
    /// Whether the run (or a run of a campaign) was stopped by a stop request.
    pub fn is_stopped(&self) -> bool {
        match self {
            RunFailure::Stopped { .. } => true,
            RunFailure::InRun { source, .. } => source.is_stopped(),
            _ => false,
        }
    }

    /// Whether the input is at fault (the database, the scenario, the firmware's build, the
    /// combination of options: exit code 2) rather than the run (exit code 1).
    pub fn is_bad_input(&self) -> bool {
        match self {
            RunFailure::Database(_)
            | RunFailure::Setup(_)
            | RunFailure::Unsupported(_)
            | RunFailure::Fault { .. }
            | RunFailure::QemuStart(_)
            | RunFailure::FirmwareConfig(_)
            | RunFailure::Link(_)
            | RunFailure::Log(_)
            | RunFailure::Table { .. }
            | RunFailure::ThreadPool(_) => true,
            RunFailure::InRun { source, .. } => source.is_bad_input(),
            RunFailure::Shard(e) => e.is_bad_input(),
            RunFailure::Qemu(_)
            | RunFailure::Stopped { .. }
            | RunFailure::Loop(_)
            | RunFailure::Io { .. }
            | RunFailure::Write(_)
            | RunFailure::Json(_)
            | RunFailure::Plot(_) => false,
        }
    }
}

/// A name in a summary: a law, preset, alarm etc. (The alias keeps serde from borrowing the
/// name from the input, which would tie a read summary to the text it was read from; the
/// deserializer `interned` gives it its `'static` life.)
pub type Name = &'static str;

/// A name read back from a recorded `summary.json` (the summaries name laws, presets, alarms
/// etc. by `&'static str`). Each distinct name is allocated once for the life of the process, so
/// reading many records does not grow memory beyond the set of names.
fn interned<'de, D: serde::Deserializer<'de>>(d: D) -> Result<&'static str, D::Error> {
    use std::collections::BTreeSet;
    use std::sync::Mutex;
    static NAMES: Mutex<BTreeSet<&'static str>> = Mutex::new(BTreeSet::new());
    let name = String::deserialize(d)?;
    let mut names = NAMES.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
    if let Some(&known) = names.get(name.as_str()) {
        return Ok(known);
    }
    let leaked: &'static str = Box::leak(name.into_boxed_str());
    names.insert(leaked);
    Ok(leaked)
}

/// An alarm raised during the run.
#[derive(Debug, Clone, Serialize, PartialEq, Deserialize)]
pub struct AlarmEntry {
    /// Its name in `protocol::alarm`.
    #[serde(deserialize_with = "interned")]
    pub alarm: Name,
    /// When it first showed (s).
    pub first_t_s: f64,
}

/// `summary.json`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct RunSummaryFile {
    /// Control law.
    #[serde(deserialize_with = "interned")]
    pub controller: Name,
    /// Preset.
    #[serde(deserialize_with = "interned")]
    pub preset: Name,
    /// The vessel: its name, file (`null`: the compiled-in T-U barge), database and groups.
    pub vessel: VesselEntry,
    /// Actuation mode.
    #[serde(deserialize_with = "interned")]
    pub actuation: Name,
    /// Wave heading β (deg; the direction they go, 90 from starboard to port).
    pub heading_deg: f64,
    /// Heading the wind blows towards (deg, the convention of `heading_deg`).
    pub wind_heading_deg: f64,
    /// Heading the current sets towards (deg, the convention of `heading_deg`).
    pub current_heading_deg: f64,
    /// Exponent of the power-law wind profile (-).
    pub wind_profile_exponent: f64,
    /// Significant wave height (m).
    pub hs_m: f64,
    /// Peak period (s).
    pub tp_s: f64,
    /// Wind speed (m/s): the mean speed.
    pub wind_ms: f64,
    /// Whether gusts were added to the mean wind.
    pub wind_gusts: bool,
    /// Current speed (m/s).
    pub current_ms: f64,
    /// Simulated time (s): the scenario's, whether or not the run got there.
    pub duration_s: f64,
    /// Whether the run reached its end (`false`: stopped by SIGINT or SIGTERM; the statistics,
    /// `timeseries.csv` and the plots cover the time it ran).
    pub completed: bool,
    /// When it was stopped (s of simulated time), `null` when it completed.
    pub stopped_at_s: Option<f64>,
    /// Initialisation time excluded from the statistics (s), as the scenario sets it.
    pub init_s: f64,
    /// Where the statistics and the verdict start (s): `init_s`, or 0 for a run that ends
    /// before it (then `warnings` says so).
    #[serde(default)]
    pub statistics_from_s: f64,
    /// Seed.
    pub seed: u64,
    /// OBRC extensions in force (the paper's law: Λ = [1, 1, 1], no cap, no estimate).
    pub obrc: crate::dp::scenario::ObrcTuning,
    /// Fixed latency injected on the sensor path (ms).
    pub sensor_delay_ms: f64,
    /// Whether the controller's thruster monitor could drop thrusters.
    pub thruster_monitor: bool,
    /// Sensor measurement noise (all zero: perfect sensors).
    pub sensors: crate::dp::sensor_noise::SensorNoise,
    /// Fixed latency injected on the command path (ms).
    pub command_delay_ms: f64,
    /// Where the accelerations `max_point_*_acc_ms2` were measured and the topside limits
    /// judged.
    pub measurement_point: crate::dp::plant_side::ResolvedPoint,
    /// Statistics after the initialisation (empty when the plant diverged).
    #[serde(flatten)]
    pub stats: StatsSummary,
    /// Means of the environmental loads over the statistics window (body axes at the CoG).
    pub mean_loads: crate::results::metrics::LoadMeansSummary,
    /// Alarms raised, with the time each first showed.
    pub alarms: Vec<AlarmEntry>,
    /// Controller steps.
    pub steps: u64,
    /// Wall-clock time of the loop (s).
    pub wall_time_s: f64,
    /// Simulated time (to the stop, if stopped) over wall-clock time.
    pub realtime_factor: f64,
    /// Faults injected, as given.
    pub faults: Vec<String>,
    /// Where the controller ran: `native` or `qemu`.
    #[serde(deserialize_with = "interned")]
    pub controller_host: Name,
    /// FNV-1a digest of every frame at the controller's boundary: equal digests, equal runs.
    pub digest: String,
    /// Frames the links lost, per direction and cause.
    pub frames_dropped: FramesDropped,
    /// Problems met during the run (refused handshake, rejected commands, a diverged plant, a
    /// loss of position by the verdict's criterion); empty when clean.
    pub problems: Vec<String>,
    /// What the reader should know about how the results were taken that is not a problem of
    /// the run (e.g. statistics that include the start-up of a short run); empty usually.
    #[serde(default)]
    pub warnings: Vec<String>,
    /// Whether the run held its position by the criterion, and why.
    pub verdict: Verdict,
    /// When the plant diverged (s): non-finite, or capsized (`dp::divergence`); the statistics
    /// end there. `null` when it did not.
    pub diverged_at_s: Option<f64>,
    /// `lockstep` or `realtime`.
    #[serde(deserialize_with = "interned")]
    pub clock: Name,
    /// `inproc`, `iceoryx2` (the link) .
    #[serde(deserialize_with = "interned")]
    pub transport: Name,
    /// Real-time measurements (`null` in lockstep).
    pub realtime: Option<RealtimeFile>,
    /// The resolved scenario: every setting the run used, defaults included (the fields above
    /// repeat the main ones for scripts).
    pub scenario: Scenario,
    /// The build of `hil`, the data files by their hash and the machine.
    pub provenance: Provenance,
}

/// What a run produced.
pub struct RunOutcome {
    /// The summary (also in `summary.json`).
    pub summary: RunSummaryFile,
    /// The loop's own summary.
    pub loop_summary: RunSummary,
    /// Decimated history (the rows of `timeseries.csv`) for the campaigns' figures and tables.
    pub series: Vec<SeriesPoint>,
}

/// One point of [`RunOutcome::series`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SeriesPoint {
    /// Time (s).
    pub t_s: f64,
    /// Horizontal distance of the CoG from the reference (m).
    pub offset_m: f64,
    /// Heading error (deg).
    pub heading_error_deg: f64,
    /// Error along the entry path, positive ahead of the reference (m).
    pub path_error_m: f64,
    /// North position of the CoG (m).
    pub north_m: f64,
    /// East position of the CoG (m).
    pub east_m: f64,
    /// The controller's alarm word (`protocol::alarm` bits).
    pub alarms: u32,
    /// The consequence analysis per redundancy group: the utilisation of the present load if
    /// that group failed now (-; infinite: cannot be produced at all); NaN past the vessel's
    /// groups, and for every group in paper actuation.
    pub post_failure_utilisation: [f64; protocol::MAX_GROUPS],
}

/// One column of [`RunOutcome::series`], e.g. `|p| p.offset_m`.
pub type SeriesColumn = fn(&SeriesPoint) -> f64;

impl SeriesPoint {
    /// The point of one sample.
    pub fn of(x: &crate::results::metrics::Sample) -> SeriesPoint {
        SeriesPoint {
            t_s: x.t_s,
            offset_m: x.offset_m(),
            heading_error_deg: x.heading_error_rad().to_degrees(),
            path_error_m: x.along_path_error_m(),
            north_m: x.eta[0],
            east_m: x.eta[1],
            alarms: x.alarms,
            post_failure_utilisation: std::array::from_fn(|k| {
                x.post_failure_utilisation.get(k).copied().unwrap_or(f64::NAN)
            }),
        }
    }
}

/// The loop configuration of a scenario.
pub fn loop_config(s: &Scenario) -> LoopConfig {
    LoopConfig {
        plant_step_us: s.plant_step_us(),
        controller_period_us: s.controller_period_us(),
        sample_period_us: s.controller_period_us(),
        controller_phase_us: s.controller_phase_us(),
        duration_us: (s.duration_s * 1e6).round() as u64,
        seed: s.seed,
        sensor_link: s.link.sensor_impairment(),
        command_link: s.link.command_impairment(),
        ..LoopConfig::default()
    }
}

/// Runs one scenario in this process: lockstep over `opts.link`, or real time over the in-process
/// channel.
/// A stop request ([`crate::engine::stop`]) ends it early with [`RunFailure::Stopped`], after
/// its partial outputs are written.
pub fn run(opts: &RunOptions) -> Result<RunOutcome, RunFailure> {
    if crate::engine::stop::requested() {
        return Err(RunFailure::Stopped { summary: None });
    }
    let s = &opts.scenario;
    let db = plant::HydroDatabase::load(&opts.db)?;
    let provenance = provenance(opts)?;
    let every_us = ((opts.output_every_s * 1e6).round() as u64).max(s.controller_period_us());
    let (mut plant, ccfg) = DpPlant::new(&db, s, every_us)?;
    let (mut native, mut qemu) = start_controller(opts, ccfg)?;
    let cfg = loop_config(s);
    let mut rec = match &opts.record {
        Some(p) => {
            let meta = match &opts.controller {
                ControllerKind::Native => LogMeta::dp(LoggedController::Native, s, &opts.db),
                ControllerKind::Qemu(elf) => LogMeta {
                    firmware: Some(elf.clone()),
                    ..LogMeta::dp(LoggedController::Qemu, s, &opts.db)
                },
            }
            .to_json();
            Some(crate::link::record::create_file(p, Some(&meta))?)
        }
        None => None,
    };
    let t0 = Instant::now();
    let mut realtime = None;
    let mut measured = None;
    let loop_summary = match opts.clock {
        Clock::Lockstep => {
            let ctrl: &mut dyn ControllerSide = match (native.as_mut(), qemu.as_mut()) {
                (Some(n), _) => n,
                (None, Some(q)) => q,
                (None, None) => return Err(RunFailure::Unsupported("no controller")),
            };
            let (mut pe, mut ce) = open_link(opts.link)?;
            run_lockstep(&mut plant, ctrl, pe.as_mut(), ce.as_mut(), &cfg, rec.as_mut())?
        }
        Clock::Realtime { speedup } => {
            let r = match (native.as_mut(), qemu.as_mut()) {
                (Some(n), _) => {
                    realtime_over(opts.link, &mut plant, n, &cfg, speedup, rec.as_mut())?
                }
                (None, Some(q)) => {
                    realtime_over(opts.link, &mut plant, q, &cfg, speedup, rec.as_mut())?
                }
                (None, None) => return Err(RunFailure::Unsupported("no controller")),
            };
            realtime = Some(realtime_file(speedup, &r, qemu.as_ref()));
            let s = r.run_summary();
            measured = Some(r);
            s
        }
    };
    let wall_time_s = t0.elapsed().as_secs_f64();
    if let (Some(r), Some(p)) = (rec, &opts.record) {
        r.finish().map_err(|source| RunFailure::Io { path: p.clone(), source })?;
    }
    if let Some(e) = qemu.as_mut().and_then(|q| q.error.take()) {
        return Err(RunFailure::Qemu(e));
    }
    let summary = summary_file(opts, &plant, &loop_summary, wall_time_s, realtime, provenance);
    if let Some(dir) = &opts.out {
        write_outputs(dir, &summary, &plant, opts.plots, measured.as_ref())?;
    }
    if !summary.completed {
        return Err(RunFailure::Stopped { summary: Some(Box::new(summary)) });
    }
    let series = plant.samples.iter().map(SeriesPoint::of).collect();
    Ok(RunOutcome { summary, loop_summary, series })
}

/// The controller of `opts`: host-native, or the firmware in QEMU loaded with the configuration
/// `ccfg` (the same the host-native controller would run).
fn start_controller(
    opts: &RunOptions,
    ccfg: controller::ControllerConfig,
) -> Result<(Option<DpController>, Option<crate::dp::qemu::QemuController>), RunFailure> {
    match &opts.controller {
        ControllerKind::Native => {
            Ok((Some(DpController::new(ccfg, restart_times(&opts.scenario))?), None))
        }
        ControllerKind::Qemu(elf) => {
            use crate::dp::qemu::{LoadError, QemuController};
            let start = match opts.clock {
                Clock::Lockstep => QemuController::start_loaded,
                Clock::Realtime { .. } => QemuController::start_paced,
            };
            let q = start(elf, &ccfg).map_err(|e| match e {
                LoadError::Link(e) => RunFailure::QemuStart(e),
                LoadError::Refused(why) => RunFailure::FirmwareConfig(why),
            })?;
            Ok((None, Some(q)))
        }
    }
}

/// Runs `plant` and `ctrl` in real time over a link of kind `link` opened in this process.
fn realtime_over<C: ControllerSide + Send, W: std::io::Write + Send>(
    link: LinkKind,
    plant: &mut DpPlant,
    ctrl: &mut C,
    cfg: &LoopConfig,
    speedup: f64,
    rec: crate::engine::run::Sink<'_, W>,
) -> Result<crate::engine::realtime::RealtimeSummary, RunFailure> {
    use crate::engine::realtime::run_realtime;
    Ok(match link {
        LinkKind::Inproc => {
            let (mut p, mut c) = crate::link::inproc_pair();
            run_realtime(plant, ctrl, &mut p, &mut c, cfg, speedup, rec)?
        }
        LinkKind::Udp => {
            let (mut p, mut c) = crate::link::udp::udp_pair()?;
            run_realtime(plant, ctrl, &mut p, &mut c, cfg, speedup, rec)?
        }
        LinkKind::Iceoryx2 => {
            return Err(RunFailure::Unsupported(
                "--clock realtime over iceoryx2 runs in two processes: `hil run --transport \
                 iceoryx2` or `hil plant` with `hil controller`",
            ));
        }
    })
}

/// The plant's and the controller's ends of a link.
type LinkEnds = (Box<dyn Transport>, Box<dyn Transport>);

/// The plant's and the controller's ends of a lockstep link.
fn open_link(link: LinkKind) -> Result<LinkEnds, RunFailure> {
    match link {
        LinkKind::Inproc => {
            let (p, c) = crate::link::inproc_pair();
            Ok((Box::new(p), Box::new(c)))
        }
        LinkKind::Udp => Err(RunFailure::Unsupported(
            "--transport udp runs in real time only: a lockstep run needs a link that has \
             delivered a frame when its send returns",
        )),
        LinkKind::Iceoryx2 => {
            let link = crate::link::ipc::unique_link_name("run");
            let t = std::time::Duration::from_secs(10);
            let open = |end, name| {
                crate::link::ipc::IpcEnd::open(&link, end, name, t).map_err(RunFailure::from)
            };
            let p = open(crate::link::ipc::End::Plant, "hil-run-plant")?;
            let c = open(crate::link::ipc::End::Controller, "hil-run-controller")?;
            Ok((Box::new(p), Box::new(c)))
        }
    }
}

/// The vessel of a run as `summary.json` records it.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct VesselEntry {
    /// Its name.
    pub name: String,
    /// Its file (`None`: the compiled-in T-U barge, `vessels/tu-barge.toml`).
    pub file: Option<PathBuf>,
    /// The database the run read.
    pub database: PathBuf,
    /// Its redundancy groups (thrusters numbered from 1).
    pub redundancy_groups: Vec<crate::dp::vessel::Group>,
}

/// `summary.json` of a finished run.
pub fn summary_file(
    opts: &RunOptions,
    plant: &DpPlant,
    loop_summary: &RunSummary,
    wall_time_s: f64,
    realtime: Option<RealtimeFile>,
    provenance: Provenance,
) -> RunSummaryFile {
    let s = &opts.scenario;
    let stats = plant.stats.summary(&TopsideLimits::default(), plant.diverged_at_s.is_some());
    let duration_us = loop_config(s).duration_us;
    let stopped_at_s =
        (loop_summary.end_us < duration_us).then_some(loop_summary.end_us as f64 * 1e-6);
    let ending = Ending {
        diverged_at_s: plant.diverged_at_s,
        stopped_at_s,
        duration_s: s.duration_s,
        init_s: s.init_s,
    };
    let (verdict, loss) = judge(&stats, &ending, &opts.criterion);
    let mut problems = plant.problems.clone();
    problems.extend(loss);
    let (sensor, command) = (&loop_summary.sensor_link, &loop_summary.command_link);
    let frames_dropped = FramesDropped {
        plant_to_controller: DirectionDrops::new(
            sensor.dropped,
            sensor.dropped_in_burst,
            plant.link_loss_lost.0,
        ),
        controller_to_plant: DirectionDrops::new(
            command.dropped,
            command.dropped_in_burst,
            plant.link_loss_lost.1,
        ),
    };
    let alarms = plant
        .stats
        .alarms()
        .iter()
        .map(|&(bit, t)| AlarmEntry { alarm: protocol::alarm::name(bit), first_t_s: t })
        .collect();
    RunSummaryFile {
        controller: s.controller.name(),
        preset: s.preset.name(),
        vessel: VesselEntry {
            name: s.vessel.name.clone(),
            file: s.vessel.file.clone(),
            database: opts.db.clone(),
            redundancy_groups: s.vessel.groups.clone(),
        },
        actuation: match s.actuation {
            Actuation::Paper => "paper",
            Actuation::Thrusters => "thrusters",
        },
        heading_deg: s.environment.heading_deg,
        wind_heading_deg: s.environment.wind_heading_deg(),
        current_heading_deg: s.environment.current_heading_deg(),
        wind_profile_exponent: s.environment.wind_profile_exponent,
        hs_m: s.environment.hs_m,
        tp_s: s.environment.tp_s,
        wind_ms: s.environment.wind_ms,
        wind_gusts: s.environment.wind_gusts,
        current_ms: s.environment.current_ms,
        duration_s: s.duration_s,
        completed: stopped_at_s.is_none(),
        stopped_at_s,
        init_s: s.init_s,
        statistics_from_s: s.statistics_from_s(),
        seed: s.seed,
        obrc: s.obrc,
        sensor_delay_ms: s.link.sensor.latency_us as f64 * 1e-3,
        thruster_monitor: s.thruster_monitor,
        sensors: s.sensors,
        command_delay_ms: s.link.command.latency_us as f64 * 1e-3,
        measurement_point: plant.point.clone(),
        stats,
        mean_loads: plant.load_means.summary(),
        alarms,
        steps: loop_summary.controller_steps,
        wall_time_s,
        realtime_factor: stopped_at_s.unwrap_or(s.duration_s) / wall_time_s.max(1e-9),
        faults: s.faults.iter().map(|f| f.text.clone()).collect(),
        controller_host: match opts.controller {
            ControllerKind::Native => "native",
            ControllerKind::Qemu(_) => "qemu",
        },
        digest: format!("{:016x}", loop_summary.digest),
        frames_dropped,
        problems,
        warnings: s.statistics_warning().into_iter().collect(),
        verdict,
        diverged_at_s: plant.diverged_at_s,
        clock: opts.clock.name(),
        transport: match (&opts.controller, opts.link) {
            (ControllerKind::Qemu(_), _) => "qemu",
            (_, LinkKind::Inproc) => "inproc",
            (_, LinkKind::Iceoryx2) => "iceoryx2",
            (_, LinkKind::Udp) => "udp",
        },
        realtime,
        scenario: s.clone(),
        provenance,
    }
}

/// The provenance of `opts`'s run: this build, the database and vessel file it reads (hashed
/// before the run, so the hash is of what the plant read), this machine.
pub fn provenance(opts: &RunOptions) -> Result<Provenance, RunFailure> {
    let file = |p: &Path| {
        DataFile::of(p).map_err(|source| RunFailure::Io { path: p.to_path_buf(), source })
    };
    Ok(Provenance {
        build: Build::this(),
        database: file(&opts.db)?,
        vessel_file: opts.scenario.vessel.file.as_deref().map(file).transpose()?,
        host: Host::this(),
    })
}

/// Every file a run writes into its output folder.
pub const RUN_OUTPUTS: [&str; 9] = [
    "summary.json",
    "timeseries.csv",
    RUN_PLOTS[0],
    RUN_PLOTS[1],
    RUN_PLOTS[2],
    RUN_PLOTS[3],
    RUN_PLOTS[4],
    TIMING_PLOTS[0],
    TIMING_PLOTS[1],
];

/// Checks, before the run, that `dir` can take a run's outputs
/// ([`crate::results::output::prepare_out_dir`]; with `force` an earlier run's outputs there are
/// removed).
pub fn prepare_out_dir(dir: &Path, force: bool) -> Result<(), crate::results::output::OutDirError> {
    crate::results::output::prepare_out_dir(dir, force, &RUN_OUTPUTS)
}

/// Writes `summary.json`, `timeseries.csv` and the plots into `dir` (with `timing`, the
/// measurements of a real-time run, its timing plots too).
pub fn write_outputs(
    dir: &Path,
    summary: &RunSummaryFile,
    plant: &DpPlant,
    plots: bool,
    timing: Option<&crate::engine::realtime::RealtimeSummary>,
) -> Result<(), RunFailure> {
    let json = serde_json::to_string_pretty(summary)?;
    write_partial_outputs(dir, plant, plots, &summary.verdict.criterion)?;
    if let (true, Some(rt)) = (plots, timing) {
        draw_timing_plots(dir, rt)?;
    }
    // The summary last: its presence means the run's outputs are complete.
    atomic_write(&dir.join("summary.json"), format!("{json}\n").as_bytes())?;
    Ok(())
}

/// Writes `timeseries.csv` and the plots of what `plant` ran into `dir`, and removes a
/// `summary.json` an earlier run left there: without a summary the outputs are those of a run
/// that did not finish. `criterion` is the verdict's, drawn on the footprint.
pub fn write_partial_outputs(
    dir: &Path,
    plant: &DpPlant,
    plots: bool,
    criterion: &Criterion,
) -> Result<(), RunFailure> {
    let old = dir.join("summary.json");
    if old.exists() {
        std::fs::remove_file(&old)
            .map_err(|source| RunFailure::Io { path: old.clone(), source })?;
    }
    atomic_write(
        &dir.join("timeseries.csv"),
        timeseries_csv(&plant.samples, &plant.wave_elevation_m).as_bytes(),
    )?;
    // No figure of another run beside this run's data (a real-time run's timing plots are
    // drawn after this).
    let stale = TIMING_PLOTS.iter().chain(if plots { [].iter() } else { RUN_PLOTS.iter() });
    for name in stale {
        let old = dir.join(name);
        if old.is_file() {
            std::fs::remove_file(&old)
                .map_err(|source| RunFailure::Io { path: old.clone(), source })?;
        }
    }
    if plots {
        draw_run_plots(dir, plant, criterion)?;
    }
    Ok(())
}
