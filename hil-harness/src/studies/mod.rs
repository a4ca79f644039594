//! Runs and sets of runs: one DP run with its outputs, and the studies built from many.
//!
//! - [`run`]: one DP run: the sides, the link and the clock chosen, the outputs written
//!   ([`run_plots`]: its figures; [`run_realtime`]: its real-time measurements).
//! - [`campaign`]: `hil campaign`, which picks the study of a preset. The studies:
//!   [`paper`] (the paper's Tables 4 and 6), [`thrusters`] (beyond the paper: the laws on the
//!   thrusters, thruster loss, delay margin), [`validation`] (all of them and the
//!   `results.md` of docs/VALIDATION.md; [`validation_seeds`]: its tables over several seeds), [`wcf`] (the worst-case failure study), [`sensitivity`] (the hull and slot-damping
//!   assumptions) and [`timing`]
//!   (real-time latency over the transports, the laws' delay margins). They share [`runner`] (options, parallel execution,
//!   `summary.csv`; [`shard`]: one shard of the runs, records, the merge) and name their runs with
//!   [`run_id`]; [`seeds`] runs one of them over several seeds and writes the spread.
//! - [`bench`](mod@bench): the iceoryx2 versus UDP loopback round-trip measurement of `hil bench`;
//!   [`session_bench`]: its one-process against two-process lockstep (`hil bench --lockstep`).
//! - [`firmware_perf`]: the firmware's per-step instruction counts in QEMU.

pub mod bench;
pub mod campaign;
pub mod capability;
pub mod firmware_perf;
pub mod paper;
pub mod record_stats;
pub mod run;
pub mod run_id;
pub mod run_plots;
pub mod run_realtime;
pub mod run_rows;
pub mod runner;
pub mod seeds;
pub mod sensitivity;
pub mod session_bench;
pub mod shard;
pub mod shard_error;
pub mod thrusters;
pub mod timing;
pub mod validation;
pub mod validation_seeds;
pub mod validation_trends;
pub mod wcf;
