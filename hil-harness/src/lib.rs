//! The harness of the DP hardware-in-the-loop rig: it owns the clock and the links between the
//! plant and the controller, the scenarios and faults of a run, and its results.
//!
//! - [`clock`]: the lockstep virtual clock and the real-time pacer with its timing statistics.
//! - [`link`]: the [`link::Transport`] trait (frames as byte slices) and the in-process channel.
//! - [`ipc`]: the same trait over iceoryx2 shared memory, with peer liveness and dead-node cleanup.
//! - [`impair`]: seeded delay, jitter, drops, bursts, duplicates, reordering and frozen frames,
//!   applied in virtual time in front of any transport.
//! - [`record`]: the versioned log of every frame that crossed the link, and its reader.
//! - [`sides`]: the seams the loop calls: [`sides::PlantSide`] and [`sides::ControllerSide`].
//! - [`lockstep`]: the deterministic loop that drives the two sides over impaired links.
//! - [`realtime`]: the wall-clock paced loop, the controller in its own thread, timing measured.
//! - [`session`]: one run in two processes (`hil plant`, `hil controller`) over iceoryx2: start
//!   handshake, lockstep by tick barriers, the controller's report, lost-peer detection.
//! - [`replay`]: feeds recorded frames to a controller and names the first differing command.
//! - [`bench`](mod@bench): the iceoryx2 versus UDP loopback round-trip measurement of `hil bench`.
//! - [`rng`]: the seeded generator behind every random draw of the harness.
//! - [`fixture`]: a toy plant and controller that exercise the harness before the real ones exist.
//! - [`dp`]: the DP plant and controller behind the seams, configured from a scenario.
//! - [`run`]: one DP run and its outputs; [`campaign`]: the paper's sweeps in parallel.
//! - [`thruster_study`]: beyond the paper, the laws on the thrusters (saturation, thruster loss,
//!   delay margin); [`validation`]: every run of docs/VALIDATION.md and its `results.md`.
//! - [`scenario`]: the paper's presets, the scenario TOML schema and the flag overrides.
//! - [`faults`]: the `--fault` specifications.
//! - [`metrics`]: what a sample records and the run statistics of `summary.json`.
//! - [`output`]: `timeseries.csv` and `summary.json`, written atomically.
//! - [`plots`]: PNG figures.
//! - [`qemu`]: processor-in-the-loop, the firmware in QEMU as a controller side.
//! - [`hydro_cmd`]: `hil hydro` (database import, RAO, radiation fit report).
//! - [`side_cmd`]: `hil plant` and `hil controller`, the two sides as processes of their own.
//! - [`cli`]: the `hil` command line.
//!
//! Time is an integer tick in microseconds (`_us`) everywhere.
//!
//! # Wiring in the real plant and controller
//!
//! Implement [`sides::PlantSide`] for the simulator and [`sides::ControllerSide`] for the
//! firmware core, then use them where the command line now builds the toy fixture
//! (`cli::cmd_run`, `cli::cmd_replay`, `cli::cmd_controller`, each behind `--toy`). Nothing
//! else changes: [`lockstep::run_lockstep`], [`realtime::run_realtime`],
//! [`session::run_plant_side`] / [`session::run_controller_side`] (two processes) and
//! [`replay::replay`] take `&mut dyn` sides and any [`link::Transport`].

pub mod bench;
pub mod campaign;
pub mod cli;
pub mod clock;
pub mod config;
pub mod dp;
pub mod faults;
pub mod firmware_cfg;
pub mod firmware_perf;
pub mod fixture;
pub mod hydro_cmd;
pub mod impair;
pub mod ipc;
pub mod link;
pub mod lockstep;
pub mod metrics;
pub mod output;
pub mod plots;
pub mod qemu;
pub mod realtime;
pub mod record;
pub mod replay;
pub mod rng;
pub mod run;
pub mod run_cmd;
pub mod scenario;
pub mod sensor_noise;
pub mod session;
pub mod side_cmd;
pub mod sides;
pub mod thruster_study;
pub mod validation;
