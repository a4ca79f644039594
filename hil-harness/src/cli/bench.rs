//! `hil bench`: the iceoryx2 and UDP loopback round trips, one-process against two-process
//! lockstep; and the hidden `hil peer`, the echo peer the round trips are measured against.

use std::path::PathBuf;
use std::time::Duration;

use clap::{Args, ValueEnum};

use crate::cli::error::CliError;
use crate::studies::bench::{
    PeerOptions, RoundTripOptions, ipc_roundtrip, run_ipc_peer, run_udp_peer, udp_roundtrip,
};
use crate::studies::session_bench::{LockstepBenchOptions, lockstep_bench};

/// Arguments of `hil bench`.
#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Measure the iceoryx2 and UDP loopback round trips.
    #[arg(long, conflicts_with = "lockstep")]
    pub roundtrip: bool,
    /// Measure the default scenario's lockstep run in one process against two (`hil plant` and
    /// `hil controller`), alone and two runs at once, and each side's CPU time.
    #[arg(long)]
    pub lockstep: bool,
    /// With `--lockstep`: rounds (every case once per round, alternated).
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u64).range(1..=100), allow_negative_numbers = true)]
    pub rounds: u64,
    /// With `--lockstep`: the simulated duration of the lockstep runs (s) [default: the default
    /// scenario's].
    #[arg(long, value_name = "S", requires = "lockstep", allow_negative_numbers = true)]
    pub duration: Option<f64>,
    /// With `--lockstep`: another build of `hil` to run every case with too, in the same rounds.
    #[arg(long, value_name = "EXE", requires = "lockstep")]
    pub baseline: Option<PathBuf>,
    /// With `--lockstep`: the speed-up of the two-process real-time run whose CPU time is
    /// measured (0: none).
    #[arg(long, default_value_t = 10.0, allow_negative_numbers = true)]
    pub realtime_speedup: f64,
    /// With `--lockstep`: the simulated duration of that run (s).
    #[arg(long, default_value_t = 60.0, allow_negative_numbers = true)]
    pub realtime_duration: f64,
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

/// `hil bench --roundtrip`: both round trips, and their p50 ratio; `hil bench --lockstep`.
pub fn cmd_bench(a: &BenchArgs) -> Result<(), CliError> {
    let exe = std::env::current_exe().map_err(|e| CliError::failed(format!("own path: {e}")))?;
    if a.lockstep {
        return cmd_lockstep(a, exe);
    }
    if !a.roundtrip {
        return Err(CliError::usage(
            "`hil bench` needs a measurement: `--roundtrip` or `--lockstep`",
        ));
    }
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

fn cmd_lockstep(a: &BenchArgs, exe: PathBuf) -> Result<(), CliError> {
    let (speedup, duration) = (a.realtime_speedup, a.realtime_duration);
    if !(speedup.is_finite() && speedup >= 0.0) {
        return Err(CliError::usage(format!("--realtime-speedup {speedup}: must be >= 0")));
    }
    if !(duration.is_finite() && duration > 0.0) {
        return Err(CliError::usage(format!("--realtime-duration {duration}: must be > 0")));
    }
    if let Some(d) = a.duration
        && !(d.is_finite() && d > 0.0)
    {
        return Err(CliError::usage(format!("--duration {d}: must be > 0")));
    }
    if let Some(b) = &a.baseline
        && !b.is_file()
    {
        return Err(CliError::usage(format!("--baseline {}: no such file", b.display())));
    }
    let o = LockstepBenchOptions {
        exe,
        baseline: a.baseline.clone(),
        rounds: a.rounds as usize,
        duration_s: a.duration,
        realtime_speedup: speedup,
        realtime_duration_s: duration,
    };
    print!("{}", lockstep_bench(&o).map_err(CliError::failed)?);
    Ok(())
}

/// The hidden `hil peer`: echoes frames back until idle.
pub fn cmd_peer(a: &PeerArgs) -> Result<(), CliError> {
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
