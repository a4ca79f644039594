//! The harness of the DP hardware-in-the-loop rig: it owns the clock and the links between the
//! plant and the controller, the scenarios and faults of a run, and its results.
//!
//! The modules form layers; a module imports only from layers below it (checked by the
//! `layout` test of this crate; docs/ARCHITECTURE.md has the map):
//!
//! | layer | what |
//! |---|---|
//! | [`cli`] | the `hil` command line: argument types (clap lives only here), one file per subcommand |
//! | [`studies`] | one DP run with its outputs; the campaigns, the thruster study, the validation |
//! | [`dp`] | the DP plant and controller behind the seams, configured from a scenario; faults, sensor noise, the firmware in QEMU |
//! | [`results`] | metrics, `summary.json` and `timeseries.csv`, figures |
//! | [`engine`] | virtual time, the seams, the lockstep, real-time, two-process and replay loops |
//! | [`link`] | transports (in-process, iceoryx2) and the frame log |
//!
//! Time is an integer tick in microseconds (`_us`) everywhere.

pub mod cli;
pub mod dp;
pub mod engine;
pub mod link;
pub mod results;
pub mod studies;
