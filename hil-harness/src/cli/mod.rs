//! The `hil` command line (clap derive): the argument types and one file per subcommand.
//!
//! Exit codes: 0 success; 1 the run or check failed (a replay diverged, a link broke, the run
//! had problems); 2 the command line or a configuration file is wrong, or the two sides of a
//! two-process run disagree (clap's own usage errors also exit with 2); 3 the verdict of a DP
//! run failed and `--fail-on-loss` was given; 130 and 143 a run, two-process side or campaign
//! stopped by SIGINT (Ctrl-C) or SIGTERM, its partial results written ([`signals`]).
//!
//! - [`args`]: the argument types several subcommands share (the scenario flags, clock,
//!   transport) and their checks; [`error`]: [`CliError`] and its exit code.
//! - [`run`](mod@run), [`campaign`], [`capability`], [`replay`], [`side`] (`hil plant`, `hil controller`), [`bench`](mod@bench)
//!   (`hil bench`, the hidden `hil peer`), [`firmware`], [`hydro`]: one file per subcommand.
//! - [`signals`]: SIGINT and SIGTERM stop a run at its next tick; a second one ends the process.
//! - [`sharding`]: the options of a campaign that shards (`--shard`, `--shards`, `--merge`).
//! - [`setup`]: what several subcommands build: the DP controller of a scenario, the plant side of
//!   a two-process run, the `hil controller` child; [`report`]: the summaries they print.

pub mod args;
pub mod bench;
pub mod campaign;
pub mod capability;
pub mod error;
pub mod firmware;
pub mod hydro;
pub mod replay;
pub mod report;
pub mod run;
pub mod setup;
pub mod sharding;
pub mod side;
pub mod signals;

use clap::{Parser, Subcommand};

use crate::cli::bench::{BenchArgs, PeerArgs};
use crate::cli::campaign::CampaignArgs;
use crate::cli::capability::CapabilityArgs;
use crate::cli::error::CliError;
use crate::cli::firmware::FirmwareArgs;
use crate::cli::hydro::HydroArgs;
use crate::cli::replay::ReplayArgs;
use crate::cli::run::RunArgs;
use crate::cli::side::{ControllerArgs, PlantArgs};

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
    /// DP capability after DNV-ST-0111: Levels 1 and 2 (static), Level 3 (time domain).
    Capability(CapabilityArgs),
    /// Feed a log's sensor frames to the controller again and check its commands bit for bit.
    Replay(ReplayArgs),
    /// Run the plant side on its own, talking to `hil controller` over iceoryx2.
    Plant(PlantArgs),
    /// Run the controller side on its own, talking to `hil plant` over iceoryx2.
    Controller(ControllerArgs),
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

/// Runs one parsed command line.
pub fn run(cli: &Cli) -> Result<(), CliError> {
    if matches!(cli.command, Cmd::Run(_) | Cmd::Plant(_) | Cmd::Controller(_) | Cmd::Campaign(_)) {
        signals::install()
            .map_err(|e| CliError::failed(format!("installing the signal handlers: {e}")))?;
    }
    match &cli.command {
        Cmd::Run(a) => run::cmd_run(a),
        Cmd::Campaign(a) => campaign::cmd_campaign(a),
        Cmd::Capability(a) => capability::cmd_capability(a),
        Cmd::Replay(a) => replay::cmd_replay(a),
        Cmd::Plant(a) => side::cmd_plant(a),
        Cmd::Controller(a) => side::cmd_controller(a),
        Cmd::Bench(a) => bench::cmd_bench(a),
        Cmd::Firmware(a) => firmware::cmd_firmware(a),
        Cmd::Hydro(a) => hydro::cmd_hydro(a),
        Cmd::Peer(a) => bench::cmd_peer(a),
    }
}
