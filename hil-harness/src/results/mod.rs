//! What a run leaves behind: the statistics of its samples, the files it writes, its figures.
//!
//! - [`metrics`]: what a sample records and the run statistics of `summary.json`.
//! - [`filter`]: the low/wave-frequency split of the offset.
//! - [`spread`]: mean, standard deviation and most-probable maximum over seeds.
//! - [`output`]: `timeseries.csv` and `summary.json`, written atomically.
//! - [`plots`]: PNG figures.
//! - [`provenance`]: the build, data files and machine a result was made with.
//! - [`spectra`]: power spectral densities of records (Welch).
//! - [`timing`]: the latency distribution and the real-time conditions of a real-time run.
//! - [`verdict`]: the position criterion and the verdict of a run.

pub mod filter;
pub mod metrics;
pub mod output;
pub mod plots;
pub mod provenance;
pub mod spectra;
pub mod spread;
pub mod timing;
pub mod verdict;
