//! `hil campaign`: the one place a preset picks its study.
//!
//! - `table4`, `table6`: the paper's sweeps ([`crate::studies::paper`]);
//! - `thrusters`: beyond the paper, the same laws on the thrusters ([`crate::studies::thrusters`]);
//! - `validation`: all three into `OUT/table4`, `OUT/table6`, `OUT/thrusters`, then
//!   `OUT/results.md` ([`crate::studies::validation`]): the numbers of docs/VALIDATION.md;
//! - `wcf`: the worst-case failure study ([`crate::studies::wcf`]), `OUT/results.md`;
//! - `timing`: real-time latency over the transports and the laws' delay margins
//!   ([`crate::studies::timing`]), `OUT/timing.csv`;
//! - `sensitivity`: the hull and slot-damping assumptions ([`crate::studies::sensitivity`]),
//!   `OUT/results.md`.
//!
//! Every study writes its runs into `OUT/runs/NAME/`, `OUT/summary.csv` and its figures
//! ([`crate::studies::runner`]).

use crate::studies::run::RunFailure;
use crate::studies::runner::{CampaignOptions, CampaignPreset, CampaignRun};
use crate::studies::{paper, sensitivity, thrusters, timing, validation, wcf};

/// Runs the campaign `opts.preset`; its runs, in the order of `summary.csv`.
pub fn run_campaign(opts: &CampaignOptions) -> Result<Vec<CampaignRun>, RunFailure> {
    match opts.preset {
        CampaignPreset::Table4 => paper::run_table4(opts),
        CampaignPreset::Table6 => paper::run_table6(opts),
        CampaignPreset::Thrusters => thrusters::run_study(opts),
        CampaignPreset::Validation => validation::run_validation(opts),
        CampaignPreset::Wcf => wcf::run_study(opts),
        CampaignPreset::Timing => timing::run_study(opts),
        CampaignPreset::Sensitivity => sensitivity::run_study(opts),
    }
}
