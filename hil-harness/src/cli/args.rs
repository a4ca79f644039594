//! The argument types several subcommands share: the scenario flags of `hil run` (and of
//! `hil controller`, which must build the same controller), the clock and the transport, and the
//! checks that relate them.

use std::path::PathBuf;

use clap::{Args, ValueEnum};

use crate::cli::error::CliError;
use crate::dp::faults::FaultSpec;
use crate::dp::scenario::file::{
    EnvironmentFile, LinkFile, ObrcFile, ScenarioError, ScenarioFile, SensorsFile, TimingFile,
};
use crate::dp::scenario::{Actuation, Estimator, Law, Preset, Scenario};
use crate::engine::clock::Clock;
use crate::engine::config::RunConfig;
use crate::results::verdict::Criterion;

/// Everything that fixes the scenario of a run: preset, TOML file, then flags.
#[derive(Debug, Args, Clone, Default)]
pub struct ScenarioArgs {
    /// The paper's scenario to start from [default: standby].
    #[arg(long, value_enum)]
    pub preset: Option<Preset>,
    /// A scenario file (TOML; schema, fault syntax and examples: docs/SCENARIO.md,
    /// examples/scenarios/); flags override it.
    #[arg(long, value_name = "FILE.toml")]
    pub scenario: Option<PathBuf>,
    /// Heading β of the waves, and of the wind and current unless they have their own (deg):
    /// the direction they go relative to the bow, counter-clockwise seen from above (WAMIT):
    /// 0 following, 90 beam from starboard to port, 180 head sea, 270 beam from port.
    #[arg(long, value_name = "DEG", allow_hyphen_values = true)]
    pub heading: Option<f64>,
    /// Heading the wind blows towards (deg, the convention of --heading) [default: --heading].
    #[arg(long, value_name = "DEG", allow_hyphen_values = true)]
    pub wind_heading: Option<f64>,
    /// Heading the current sets towards (deg, the convention of --heading) [default:
    /// --heading].
    #[arg(long, value_name = "DEG", allow_hyphen_values = true)]
    pub current_heading: Option<f64>,
    /// Exponent α of the power-law wind profile U(z) = U10 (z/10 m)^α [default: 0.12,
    /// DNV-RP-C205 open sea; 0: uniform].
    #[arg(long, value_name = "ALPHA", allow_hyphen_values = true)]
    pub wind_profile_exponent: Option<f64>,
    /// Significant wave height (m).
    #[arg(long, value_name = "M", allow_negative_numbers = true)]
    pub hs: Option<f64>,
    /// Peak period (s).
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    pub tp: Option<f64>,
    /// Mean wind speed (m/s): 10-minute mean at 10 m above the water.
    #[arg(long, value_name = "MS", allow_negative_numbers = true)]
    pub wind: Option<f64>,
    /// Gusts on the mean wind (NPD spectrum; `wind_gusts` of the scenario file).
    #[arg(long)]
    pub wind_gusts: bool,
    /// Current speed (m/s).
    #[arg(long, value_name = "MS", allow_negative_numbers = true)]
    pub current: Option<f64>,
    /// Simulated time (s), initialisation included.
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    pub duration: Option<f64>,
    /// Seed of every random process.
    #[arg(long, allow_negative_numbers = true, value_parser = parse_seed)]
    pub seed: Option<u64>,
    /// Control law [default: obrc].
    #[arg(long, value_enum)]
    pub controller: Option<Law>,
    /// Actuation: τ applied directly (the paper) or through the thrusters [default: paper].
    #[arg(long, value_enum)]
    pub actuation: Option<Actuation>,
    /// Position source of the law [default: passthrough].
    #[arg(long, value_enum)]
    pub estimator: Option<Estimator>,
    /// Latency plant → controller (ms).
    #[arg(long, value_name = "MS", allow_negative_numbers = true)]
    pub sensor_delay_ms: Option<f64>,
    /// Latency controller → plant (ms).
    #[arg(long, value_name = "MS", allow_negative_numbers = true)]
    pub command_delay_ms: Option<f64>,
    /// Bounded uniform random extra latency, both ways (ms).
    #[arg(long, value_name = "MS", allow_negative_numbers = true)]
    pub jitter_ms: Option<f64>,
    /// Real time only: the controller's periods start this long after the plant's samples (ms,
    /// below the controller period), so that with perfect links every sample is answered at
    /// the period after it [default: 0, the same instant: a race].
    #[arg(long, value_name = "MS", allow_negative_numbers = true)]
    pub controller_phase_ms: Option<f64>,
    /// Probability that a frame is dropped, both ways.
    #[arg(long, value_name = "P", allow_negative_numbers = true)]
    pub drop: Option<f64>,
    /// A fault, e.g. `thruster-trip:3@600` (repeatable; syntax in `hil_harness::dp::faults`).
    #[arg(long = "fault", value_name = "SPEC")]
    pub faults: Vec<FaultSpec>,
    /// OBRC stiffness weight Λ, surge,sway,yaw (s⁻²) [default: 1,1,1, the paper's law].
    #[arg(long, value_name = "X,Y,N", value_parser = parse_triple, allow_hyphen_values = true)]
    pub obrc_lambda: Option<[f64; 3]>,
    /// OBRC cap on ρ1 (s⁻¹) [default: none, the paper's law].
    #[arg(long, value_name = "PER_S", allow_negative_numbers = true)]
    pub obrc_rho1_max: Option<f64>,
    /// OBRC integral disturbance estimate gain k_b, surge,sway,yaw (s⁻³) [default: off].
    #[arg(long, value_name = "X,Y,N", value_parser = parse_triple, allow_hyphen_values = true)]
    pub obrc_disturbance_gain: Option<[f64; 3]>,
    /// Turn the thruster monitor off: the controller never drops a thruster whose feedback
    /// disagrees with its command (a diagnostic setting).
    #[arg(long)]
    pub no_thruster_monitor: bool,
    /// Measurement noise: σ of the north and of the east position (m) [default: 0]; more in
    /// the scenario's `[sensors]`.
    #[arg(long, value_name = "M", allow_negative_numbers = true)]
    pub position_noise_m: Option<f64>,
    /// Measurement noise: σ of the heading (deg) [default: 0].
    #[arg(long, value_name = "DEG", allow_negative_numbers = true)]
    pub heading_noise_deg: Option<f64>,
    /// The vessel file (TOML: database, loading conditions, thrusters, redundancy groups; schema
    /// in docs/SCENARIO.md) [default: vessels/tu-barge.toml, compiled in].
    #[arg(long, value_name = "FILE.toml")]
    pub vessel: Option<PathBuf>,
    /// The hydrodynamic database [default: the vessel's, data/tu-barge/tu_barge.db.json for the
    /// T-U barge].
    #[arg(long, value_name = "DB")]
    pub db: Option<PathBuf>,
}

/// `Some(x)` when `x` sets something, `None` when it is empty.
fn given<T: Default + PartialEq>(x: T) -> Option<T> {
    (x != T::default()).then_some(x)
}

/// A seed: a whole number in [0, 2⁶⁴ − 1], said so when it is not.
pub fn parse_seed(s: &str) -> Result<u64, String> {
    s.parse().map_err(|_| format!("`{s}` is not a whole number in [0, {}]", u64::MAX))
}

/// `A,B,C` → three numbers.
fn parse_triple(s: &str) -> Result<[f64; 3], String> {
    let v: Vec<&str> = s.split(',').collect();
    let [a, b, c] = v.as_slice() else {
        return Err(format!(
            "`{s}`: expected three comma-separated numbers, e.g. 0.004,0.004,0.004"
        ));
    };
    let num = |t: &str| t.trim().parse::<f64>().map_err(|e| format!("`{t}` in `{s}`: {e}"));
    Ok([num(a)?, num(b)?, num(c)?])
}

impl ScenarioArgs {
    /// The resolved scenario: the preset, the file (`--scenario`), then the flags.
    pub fn resolve(&self) -> Result<Scenario, ScenarioError> {
        Scenario::resolve(self.scenario.as_deref(), &self.layer())
    }

    /// The layer the flags lay over the file: what they set, nothing else (a table none of
    /// whose flags is given is absent, as from a file that leaves it out).
    pub fn layer(&self) -> ScenarioFile {
        ScenarioFile {
            preset: self.preset,
            vessel: self.vessel.clone(),
            controller: self.controller,
            actuation: self.actuation,
            estimator: self.estimator,
            duration_s: self.duration,
            seed: self.seed,
            thruster_monitor: self.no_thruster_monitor.then_some(false),
            faults: given(self.faults.iter().map(|f| f.text.clone()).collect()),
            environment: given(EnvironmentFile {
                heading_deg: self.heading,
                wind_heading_deg: self.wind_heading,
                current_heading_deg: self.current_heading,
                wind_profile_exponent: self.wind_profile_exponent,
                hs_m: self.hs,
                tp_s: self.tp,
                wind_ms: self.wind,
                current_ms: self.current,
                // There is no flag to turn gusts off: without the flag the file decides.
                wind_gusts: self.wind_gusts.then_some(true),
                ..Default::default()
            }),
            timing: self
                .controller_phase_ms
                .map(|ms| TimingFile { controller_phase_ms: Some(ms), ..Default::default() }),
            link: given(LinkFile {
                sensor_delay_ms: self.sensor_delay_ms,
                command_delay_ms: self.command_delay_ms,
                jitter_ms: self.jitter_ms,
                drop: self.drop,
                ..Default::default()
            }),
            obrc: given(ObrcFile {
                stiffness_weight: self.obrc_lambda,
                rho1_max_per_s: self.obrc_rho1_max,
                disturbance_gain_per_s3: self.obrc_disturbance_gain,
            }),
            sensors: given(SensorsFile {
                position_noise_m: self.position_noise_m,
                heading_noise_deg: self.heading_noise_deg,
                ..Default::default()
            }),
            ..Default::default()
        }
    }

    /// The database to use with the resolved scenario `s`: `--db`, else its vessel's.
    pub fn db(&self, s: &Scenario) -> PathBuf {
        self.db.clone().or_else(|| s.vessel.database.clone()).unwrap_or_else(crate::dp::default_db)
    }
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
    /// the loop, in lockstep or real time.
    Qemu,
    /// UDP datagrams on the loopback interface between the plant's and the controller's
    /// threads of this process: the network stack, for comparison (real time only).
    Udp,
}

/// The clock of `--clock` and `--speedup`: a lockstep run runs as fast as it can, so a
/// `--speedup` given with it would be ignored and is refused instead.
pub fn clock_of(clock: ClockKind, speedup: Option<f64>) -> Result<Clock, CliError> {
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

/// The real-time conditions a run's loops ask for (docs/PERFORMANCE.md): refused by the OS,
/// each is a warning and the run goes on; what was in force is in `summary.json`.
#[derive(Debug, Args, Clone, Default)]
pub struct RtArgs {
    /// Run each real-time loop's thread under SCHED_FIFO at this priority (1–99).
    #[arg(long, value_name = "1-99", value_parser = clap::value_parser!(u8).range(1..=99))]
    pub rt_priority: Option<u8>,
    /// Lock the process's memory (mlockall) before a real-time run.
    #[arg(long)]
    pub mlockall: bool,
    /// The CPUs the plant loop's thread may run on, e.g. `0` or `0,1` or `0-3`.
    #[arg(long, value_name = "LIST", value_parser = parse_cpus)]
    pub plant_cpu: Option<CpuList>,
    /// The CPUs the controller loop's thread may run on, e.g. `1`.
    #[arg(long, value_name = "LIST", value_parser = parse_cpus)]
    pub controller_cpu: Option<CpuList>,
}

/// A list of CPU numbers (`--plant-cpu`, `--controller-cpu`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CpuList(pub Vec<usize>);

/// `0,2-3` → [0, 2, 3].
fn parse_cpus(s: &str) -> Result<CpuList, String> {
    let num = |t: &str| {
        t.trim().parse::<usize>().map_err(|_| format!("`{t}` in `{s}` is not a CPU number"))
    };
    let mut cpus = Vec::new();
    for part in s.split(',') {
        match part.split_once('-') {
            Some((a, b)) => cpus.extend(num(a)?..=num(b)?),
            None => cpus.push(num(part)?),
        }
    }
    if cpus.is_empty() {
        return Err(format!("`{s}`: no CPU"));
    }
    Ok(CpuList(cpus))
}

impl RtArgs {
    /// The request of these flags on `clock`: refused in lockstep, where there is no wall clock
    /// to keep.
    pub fn request(&self, clock: Clock) -> Result<crate::engine::rt::RtRequest, CliError> {
        let r = crate::engine::rt::RtRequest {
            fifo_priority: self.rt_priority,
            lock_memory: self.mlockall,
            plant_cpus: self.plant_cpu.clone().map(|c| c.0).unwrap_or_default(),
            controller_cpus: self.controller_cpu.clone().map(|c| c.0).unwrap_or_default(),
        };
        if clock == Clock::Lockstep && !r.is_empty() {
            return Err(CliError::usage(
                "--rt-priority, --mlockall, --plant-cpu and --controller-cpu apply to `--clock \
                 realtime` only",
            ));
        }
        Ok(r)
    }

    /// The flags that ask a `hil controller` child for the controller's part of `r`.
    pub fn controller_flags(r: &crate::engine::rt::RtRequest) -> Vec<String> {
        let mut f = Vec::new();
        if let Some(p) = r.fifo_priority {
            f.extend(["--rt-priority".to_string(), p.to_string()]);
        }
        if r.lock_memory {
            f.push("--mlockall".into());
        }
        if !r.controller_cpus.is_empty() {
            let list: Vec<String> = r.controller_cpus.iter().map(usize::to_string).collect();
            f.extend(["--controller-cpu".to_string(), list.join(",")]);
        }
        f
    }
}

/// Refuses a controller phase in lockstep, where both sides run on one grid of virtual time and
/// a phase would be ignored.
pub fn check_phase(clock: Clock, scenario: &Scenario) -> Result<(), CliError> {
    let ms = scenario.timing.controller_phase_ms;
    if clock == Clock::Lockstep && ms != 0.0 {
        return Err(CliError::usage(format!(
            "a controller phase of {ms} ms (--controller-phase-ms or the scenario's \
             timing.controller_phase_ms) applies to `--clock realtime` only: add `--clock \
             realtime` or drop it"
        )));
    }
    Ok(())
}

/// Refuses a speed-up that is not a finite number above zero.
pub fn check_speedup(speedup: f64) -> Result<(), CliError> {
    if speedup.is_finite() && speedup > 0.0 {
        Ok(())
    } else {
        Err(CliError::usage(format!("--speedup {speedup} must be a finite number > 0")))
    }
}

/// Checks `--output-every` against the controller period: the plant keeps one sample per
/// controller period, so any other interval would be rounded to a multiple of it.
pub fn check_output_every(every_s: f64, period_us: u64) -> Result<(), CliError> {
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

/// How the summary of a DP run judges it (`verdict` in `summary.json`), and whether a failed
/// verdict fails the command.
#[derive(Debug, Args, Clone)]
pub struct VerdictArgs {
    /// The verdict's position criterion: the largest offset from the set point over the
    /// statistics window (m) [default: 5, the DNV-ST-0111 Level 3 criterion of
    /// docs/CAPABILITY.md].
    #[arg(long, value_name = "M", allow_negative_numbers = true)]
    pub criterion_radius: Option<f64>,
    /// The verdict's heading criterion: the largest heading error over the statistics window
    /// (deg) [default: 3].
    #[arg(long, value_name = "DEG", allow_negative_numbers = true)]
    pub criterion_heading: Option<f64>,
    /// Exit with code 3 when the verdict fails (loss of position or heading by the criterion,
    /// divergence, no samples to judge), for scripted test suites; without it a failed verdict
    /// is reported and the exit code is 0 unless the run had other problems.
    #[arg(long)]
    pub fail_on_loss: bool,
}

impl VerdictArgs {
    /// The criterion of the flags, the defaults where not given.
    pub fn criterion(&self) -> Result<Criterion, CliError> {
        let d = Criterion::default();
        Criterion::new(
            self.criterion_radius.unwrap_or(d.radius_m),
            self.criterion_heading.unwrap_or(d.heading_deg),
            "--criterion-radius",
            "--criterion-heading",
        )
        .map_err(CliError::usage)
    }
}

/// The toy run's loop configuration ([`load_config`]) with `--controller-phase-ms` of
/// `scenario`, refused in lockstep and checked against the controller period.
pub fn toy_loop_config(
    path: &Option<PathBuf>,
    scenario: &ScenarioArgs,
    duration_us: Option<u64>,
    clock: Clock,
) -> Result<crate::engine::run::LoopConfig, CliError> {
    let mut cfg = load_config(path, scenario.seed, duration_us)?.to_loop_config();
    if let Some(ms) = scenario.controller_phase_ms {
        if clock == Clock::Lockstep {
            return Err(CliError::usage(format!(
                "--controller-phase-ms {ms} applies to `--clock realtime` only"
            )));
        }
        let period_ms = cfg.controller_period_us as f64 * 1e-3;
        if !(ms.is_finite() && ms >= 0.0 && ms < period_ms) {
            return Err(CliError::usage(format!(
                "--controller-phase-ms {ms}: must be in [0, {period_ms}) ms (below the \
                 controller period)"
            )));
        }
        cfg.controller_phase_us = (ms * 1e3).round() as u64;
    }
    Ok(cfg)
}

/// The toy run's configuration: the TOML file if given, else the defaults, then `--seed` and
/// `--duration-us`.
pub fn load_config(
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
