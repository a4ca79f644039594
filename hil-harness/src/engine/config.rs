//! The TOML configuration of `hil run`.
//!
//! ```toml
//! seed = 42                      # seed of every random draw of the harness
//! duration_us = 60_000_000       # length of the run (µs)
//!
//! [timing]
//! plant_step_us = 50_000         # h_p (µs), divides the two periods below
//! controller_period_us = 100_000 # h_c (µs)
//! sample_period_us = 100_000     # sensor sample period (µs)
//!
//! [link.sensor]                  # plant → controller; every field optional, see ImpairConfig
//! latency_us = 20_000
//! jitter_us = 5_000
//! drop_prob = 0.01
//!
//! [link.command]                 # controller → plant
//! latency_us = 10_000
//! ```
//!
//! Unknown keys are errors, so a misspelt key cannot silently fall back to a default.

use std::fmt;
use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::engine::impair::ImpairConfig;
use crate::engine::run::LoopConfig;

/// The `[timing]` table.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TimingConfig {
    /// Plant step h_p (µs).
    pub plant_step_us: u64,
    /// Controller period h_c (µs).
    pub controller_period_us: u64,
    /// Sensor sample period (µs).
    pub sample_period_us: u64,
}

impl Default for TimingConfig {
    fn default() -> Self {
        let d = LoopConfig::default();
        Self {
            plant_step_us: d.plant_step_us,
            controller_period_us: d.controller_period_us,
            sample_period_us: d.sample_period_us,
        }
    }
}

/// The `[link]` table.
#[derive(Debug, Clone, PartialEq, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct LinkConfig {
    /// Plant → controller impairments.
    pub sensor: ImpairConfig,
    /// Controller → plant impairments.
    pub command: ImpairConfig,
}

/// A whole run configuration file.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RunConfig {
    /// Seed of every random draw.
    pub seed: u64,
    /// Length of the run (µs).
    pub duration_us: u64,
    /// Step and periods.
    pub timing: TimingConfig,
    /// Impairments.
    pub link: LinkConfig,
}

impl Default for RunConfig {
    fn default() -> Self {
        let d = LoopConfig::default();
        Self {
            seed: d.seed,
            duration_us: d.duration_us,
            timing: TimingConfig::default(),
            link: LinkConfig::default(),
        }
    }
}

/// A configuration file that could not be used; names the file and, for syntax and type
/// errors, the line and column.
#[derive(Debug)]
pub struct ConfigError {
    /// The file.
    pub path: PathBuf,
    /// What is wrong, and where.
    pub message: String,
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.path.display(), self.message)
    }
}

impl std::error::Error for ConfigError {}

/// Where in `text` the byte `offset` lies, as 1-based (line, column).
fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

/// For a key or table defined twice, toml points at the second definition; the mistake is as
/// often the first one (`timing.x = 1` on line 1 makes a later `[timing]` a duplicate before any
/// key is checked), so this names the line of the first.
pub(crate) fn first_definition(text: &str, err: &toml::de::Error) -> Option<String> {
    if !err.message().contains("duplicate key") {
        return None;
    }
    let span = err.span()?;
    let key = text.get(span.clone())?.trim().trim_matches(['[', ']']).trim();
    let last = key.rsplit('.').next()?.trim();
    let (line, _) = line_col(text, span.start);
    let (n, first) = text.lines().take(line.saturating_sub(1)).enumerate().find(|(_, l)| {
        let head = l.trim_start().trim_start_matches('[').trim_start();
        [key, last].iter().any(|k| {
            head.strip_prefix(k).is_some_and(|rest| rest.trim_start().starts_with(['.', '=', ']']))
        })
    })?;
    Some(format!("`{last}` is first defined at line {}: `{}`", n + 1, first.trim()))
}

impl RunConfig {
    /// Parses a configuration from `text`; `path` is named in errors.
    pub fn parse(text: &str, path: &Path) -> Result<Self, ConfigError> {
        let cfg: RunConfig = toml::from_str(text).map_err(|e| {
            let message = match e.span() {
                Some(span) => {
                    let (line, col) = line_col(text, span.start);
                    let first =
                        first_definition(text, &e).map_or(String::new(), |f| format!("; {f}"));
                    format!("line {line}, column {col}: {}{first}", e.message())
                }
                None => e.message().to_string(),
            };
            ConfigError { path: path.to_path_buf(), message }
        })?;
        for (table, link) in
            [("link.sensor", &cfg.link.sensor), ("link.command", &cfg.link.command)]
        {
            link.validate().map_err(|e| ConfigError {
                path: path.to_path_buf(),
                message: format!("[{table}] {e}"),
            })?;
        }
        Ok(cfg)
    }

    /// Reads and parses the file at `path`.
    pub fn load(path: &Path) -> Result<Self, ConfigError> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| ConfigError { path: path.to_path_buf(), message: e.to_string() })?;
        Self::parse(&text, path)
    }

    /// The loop configuration this file describes.
    pub fn to_loop_config(&self) -> LoopConfig {
        LoopConfig {
            plant_step_us: self.timing.plant_step_us,
            controller_period_us: self.timing.controller_period_us,
            sample_period_us: self.timing.sample_period_us,
            duration_us: self.duration_us,
            seed: self.seed,
            sensor_link: self.link.sensor.clone(),
            command_link: self.link.command.clone(),
            ..LoopConfig::default()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<RunConfig, String> {
        RunConfig::parse(text, Path::new("run.toml")).map_err(|e| e.to_string())
    }

    #[test]
    fn the_documented_example_parses() {
        let text = "seed = 42\nduration_us = 60_000_000\n[timing]\nplant_step_us = 50_000\n\
                    controller_period_us = 100_000\nsample_period_us = 100_000\n[link.sensor]\n\
                    latency_us = 20_000\njitter_us = 5_000\ndrop_prob = 0.01\n[link.command]\n\
                    latency_us = 10_000\n";
        let c = parse(text).unwrap();
        assert_eq!(c.seed, 42);
        assert_eq!(c.link.sensor.jitter_us, 5_000);
        assert_eq!(c.link.command.latency_us, 10_000);
        assert_eq!(parse("").unwrap(), RunConfig::default());
    }

    #[test]
    fn errors_name_file_line_and_key() {
        let e = parse("seed = 1\n[timing]\nplant_step = 3\n").unwrap_err();
        assert!(e.starts_with("run.toml: line 3, column 1:"), "{e}");
        assert!(e.contains("plant_step"), "{e}");
        let e = parse("seed = \"x\"\n").unwrap_err();
        assert!(e.starts_with("run.toml: line 1, column 8:"), "{e}");
        let e = parse("seed = 1\nduration_us = [\n").unwrap_err();
        assert!(e.starts_with("run.toml: line 2"), "{e}");
        let e = parse("[link.command]\ndrop_prob = 2.0\n").unwrap_err();
        assert!(e.contains("[link.command] `drop_prob`: 2 is not a probability"), "{e}");
        // A dotted key on line 1 defines `timing`, so the header on line 5 is a duplicate:
        // both lines are named.
        let e = parse("timing.plant_step = 3\n\n\n\n[timing]\nplant_step_us = 1\n").unwrap_err();
        assert!(e.starts_with("run.toml: line 5, column 2: duplicate key"), "{e}");
        assert!(e.contains("`timing` is first defined at line 1: `timing.plant_step = 3`"), "{e}");
        let e = parse("seed = 1\nseed = 2\n").unwrap_err();
        assert!(e.contains("line 2") && e.contains("first defined at line 1: `seed = 1`"), "{e}");
        let e = RunConfig::load(Path::new("/no/such/run.toml")).unwrap_err().to_string();
        assert!(e.starts_with("/no/such/run.toml: "), "{e}");
    }
}
