//! `hil bench`: the iceoryx2 and UDP loopback round trips; and the hidden `hil peer`, the echo
//! peer it measures against.

use std::time::Duration;

use clap::{Args, ValueEnum};

use crate::cli::error::CliError;
use crate::studies::bench::{
    PeerOptions, RoundTripOptions, ipc_roundtrip, run_ipc_peer, run_udp_peer, udp_roundtrip,
};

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

/// `hil bench --roundtrip`: both round trips, and their p50 ratio.
pub fn cmd_bench(a: &BenchArgs) -> Result<(), CliError> {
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
