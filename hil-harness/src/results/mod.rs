//! What a run leaves behind: the statistics of its samples, the files it writes, its figures.
//!
//! - [`metrics`]: what a sample records and the run statistics of `summary.json`.
//! - [`output`]: `timeseries.csv` and `summary.json`, written atomically.
//! - [`plots`]: PNG figures.
//! - [`provenance`]: the build, data files and machine a result was made with.
//! - [`verdict`]: the position criterion and the verdict of a run.

pub mod metrics;
pub mod output;
pub mod plots;
pub mod provenance;
pub mod verdict;
