//! The `hil` harness: scenarios, faults, the loop between plant and controller, metrics and
//! reports. The binary `hil` (src/main.rs) is its command line.

pub mod faults;
pub mod metrics;
pub mod output;
pub mod plots;
pub mod scenario;
