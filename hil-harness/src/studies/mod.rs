//! Runs and sets of runs: one DP run with its outputs, and the studies built from many.
//!
//! - [`run`]: one DP run: the sides, the link and the clock chosen, the outputs written.
//! - [`campaign`]: the paper's sweeps in parallel; [`thrusters`]: beyond the paper, the laws on
//!   the thrusters (saturation, thruster loss, delay margin); [`validation`]: every run of
//!   docs/VALIDATION.md and its `results.md`.
//! - [`bench`](mod@bench): the iceoryx2 versus UDP loopback round-trip measurement of `hil bench`.
//! - [`firmware_perf`]: the firmware's per-step instruction counts in QEMU.

pub mod bench;
pub mod campaign;
pub mod firmware_perf;
pub mod run;
pub mod thrusters;
pub mod validation;
