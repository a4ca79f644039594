//! The partial layers of a scenario laid over its preset: the TOML file (`--scenario`) and the
//! command-line flags; their loading and the refusals.
//!
//! The TOML schema, with every key and its default, is docs/SCENARIO.md (checked against
//! [`ScenarioFile`] by `tests/scenario_docs.rs`); `examples/scenarios/` holds a file per preset.

use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::dp::scenario::{Actuation, Estimator, Law, Preset, Scenario};
use crate::engine::impair::ImpairConfig;

/// Optional OBRC fields of the TOML file (`[obrc]`).
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(missing_docs)]
pub struct ObrcFile {
    pub stiffness_weight: Option<[f64; 3]>,
    pub rho1_max_per_s: Option<f64>,
    pub disturbance_gain_per_s3: Option<[f64; 3]>,
}

/// A partial scenario, laid over the preset: every field optional. The TOML file is one (its
/// schema is this module's), and the command-line flags give one.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioFile {
    /// Base preset.
    pub preset: Option<Preset>,
    /// The vessel file (relative to the scenario file, in a file; to the working directory, as
    /// a flag).
    pub vessel: Option<PathBuf>,
    /// Control law.
    pub controller: Option<Law>,
    /// Actuation.
    pub actuation: Option<Actuation>,
    /// Position source.
    pub estimator: Option<Estimator>,
    /// Total simulated time (s).
    pub duration_s: Option<f64>,
    /// Initialisation period (s).
    pub init_s: Option<f64>,
    /// Seed.
    pub seed: Option<u64>,
    /// Environment overrides.
    pub environment: Option<EnvironmentFile>,
    /// Timing overrides.
    pub timing: Option<TimingFile>,
    /// Link overrides.
    pub link: Option<LinkFile>,
    /// Path overrides.
    pub path: Option<PathFile>,
    /// Faults, in the `--fault` syntax.
    pub faults: Option<Vec<String>>,
    /// OBRC extensions.
    pub obrc: Option<ObrcFile>,
    /// Thruster monitor on (default) or off.
    pub thruster_monitor: Option<bool>,
    /// Sensor noise overrides.
    pub sensors: Option<SensorsFile>,
    /// Where the accelerations are measured (all three coordinates).
    pub measurement_point: Option<crate::dp::scenario::MeasurementPoint>,
}

/// Optional sensor-noise fields of the TOML file (`[sensors]`).
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(missing_docs)]
pub struct SensorsFile {
    pub position_noise_m: Option<f64>,
    pub heading_noise_deg: Option<f64>,
    pub yaw_rate_noise_degps: Option<f64>,
    pub noise_time_constant_s: Option<f64>,
}

/// Optional environment fields of the TOML file.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(missing_docs)]
pub struct EnvironmentFile {
    pub heading_deg: Option<f64>,
    pub wind_heading_deg: Option<f64>,
    pub current_heading_deg: Option<f64>,
    pub wind_profile_exponent: Option<f64>,
    pub hs_m: Option<f64>,
    pub tp_s: Option<f64>,
    pub gamma: Option<f64>,
    pub wind_ms: Option<f64>,
    pub current_ms: Option<f64>,
    pub wave_components: Option<usize>,
    pub wind_gusts: Option<bool>,
    pub wind_gust_components: Option<usize>,
}

/// Optional timing fields of the TOML file.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(missing_docs)]
pub struct TimingFile {
    pub controller_period_s: Option<f64>,
    pub plant_step_s: Option<f64>,
    pub controller_phase_ms: Option<f64>,
}

/// Optional link fields of the TOML file: the shortcuts, and full impairment tables per
/// direction (`[link.sensor]`, `[link.command]`, the fields of [`ImpairConfig`]). Tables are
/// applied first, shortcuts after them.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(missing_docs)]
pub struct LinkFile {
    pub sensor_delay_ms: Option<f64>,
    pub command_delay_ms: Option<f64>,
    pub jitter_ms: Option<f64>,
    pub drop: Option<f64>,
    pub sensor: Option<ImpairConfig>,
    pub command: Option<ImpairConfig>,
}

/// Optional path fields of the TOML file.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(missing_docs)]
pub struct PathFile {
    pub start_s: Option<f64>,
    pub length_m: Option<f64>,
    pub speed_mps: Option<f64>,
}

/// A scenario that cannot be built, with the reason (and the file, where one is involved).
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// The TOML file could not be read.
    #[error("cannot read scenario file {path}: {source}")]
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// The TOML file is malformed or has an unknown key; the message has the line and column.
    #[error("bad scenario file {path}: {message}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// toml's message, with line and column.
        message: String,
    },
    /// A fault in the file does not parse.
    #[error("bad scenario file {path}: fault {index}: {source}")]
    Fault {
        /// The file.
        path: PathBuf,
        /// Index in the `faults` list (from 0).
        index: usize,
        /// Why.
        source: crate::dp::faults::FaultParseError,
    },
    /// The vessel file cannot be used.
    #[error(transparent)]
    Vessel(#[from] crate::dp::vessel::VesselError),
    /// A value is out of its range.
    #[error("invalid scenario: {0}")]
    Invalid(String),
}

/// Where a layer comes from: a refusal names a setting as its source spells it.
#[derive(Debug, Clone, Copy)]
enum Source<'a> {
    /// The scenario file (`--scenario`).
    File(&'a Path),
    /// The command-line flags.
    Flags,
}

impl Scenario {
    /// Resolves preset → file → flags, and validates the result. `flags` is the layer the
    /// command line gives: a flag is the last word on its setting, and its faults are added to
    /// the file's.
    pub fn resolve(file: Option<&Path>, flags: &ScenarioFile) -> Result<Scenario, ScenarioError> {
        let parsed = match file {
            Some(path) => Some((path, load_file(path)?)),
            None => None,
        };
        let base = flags
            .preset
            .or_else(|| parsed.as_ref().and_then(|(_, f)| f.preset))
            .unwrap_or(Preset::Standby);
        let mut s = Scenario::preset(base);
        let vessel = match (&flags.vessel, &parsed) {
            (Some(v), _) => Some(v.clone()),
            (None, Some((path, f))) => {
                f.vessel.as_ref().map(|v| path.parent().unwrap_or(Path::new("")).join(v))
            }
            (None, None) => None,
        };
        if let Some(v) = vessel {
            s.vessel = crate::dp::vessel::Vessel::load(&v)?;
        }
        let file_obrc = parsed.as_ref().is_some_and(|(_, f)| f.obrc.is_some());
        if let Some((path, f)) = &parsed {
            s.apply(f, Source::File(path))?;
        }
        s.apply(flags, Source::Flags)?;
        if s.controller == Law::Pid {
            // The PID has no use for the OBRC's settings: running it would ignore them.
            let flag = flags.obrc.clone().unwrap_or_default();
            let given = [
                ("--obrc-lambda", flag.stiffness_weight.is_some()),
                ("--obrc-rho1-max", flag.rho1_max_per_s.is_some()),
                ("--obrc-disturbance-gain", flag.disturbance_gain_per_s3.is_some()),
                ("the scenario file's [obrc] table", file_obrc),
            ];
            if let Some((what, _)) = given.iter().find(|(_, g)| *g) {
                return Err(ScenarioError::Invalid(format!(
                    "{what} sets the OBRC, but the controller is `pid`, which does not use it: \
                     drop it or use `--controller obrc`"
                )));
            }
        }
        s.bind_groups().map_err(ScenarioError::Invalid)?;
        s.validate().map_err(ScenarioError::Invalid)?;
        Ok(s)
    }

    /// Lays one layer over the scenario: every setting it gives replaces the scenario's, and its
    /// faults are added to the scenario's.
    fn apply(&mut self, l: &ScenarioFile, source: Source) -> Result<(), ScenarioError> {
        set(&mut self.controller, l.controller);
        set(&mut self.actuation, l.actuation);
        set(&mut self.estimator, l.estimator);
        set(&mut self.duration_s, l.duration_s);
        set(&mut self.init_s, l.init_s);
        set(&mut self.seed, l.seed);
        set(&mut self.thruster_monitor, l.thruster_monitor);
        if l.measurement_point.is_some() {
            self.measurement_point = l.measurement_point;
        }
        if let Some(e) = &l.environment {
            let env = &mut self.environment;
            set(&mut env.heading_deg, e.heading_deg);
            env.wind_heading_deg = e.wind_heading_deg.or(env.wind_heading_deg);
            env.current_heading_deg = e.current_heading_deg.or(env.current_heading_deg);
            set(&mut env.wind_profile_exponent, e.wind_profile_exponent);
            set(&mut env.hs_m, e.hs_m);
            set(&mut env.tp_s, e.tp_s);
            set(&mut env.gamma, e.gamma);
            set(&mut env.wind_ms, e.wind_ms);
            set(&mut env.current_ms, e.current_ms);
            set(&mut env.wave_components, e.wave_components);
            set(&mut env.wind_gusts, e.wind_gusts);
            set(&mut env.wind_gust_components, e.wind_gust_components);
        }
        if let Some(t) = &l.timing {
            set(&mut self.timing.controller_period_s, t.controller_period_s);
            set(&mut self.timing.plant_step_s, t.plant_step_s);
            set(&mut self.timing.controller_phase_ms, t.controller_phase_ms);
        }
        if let Some(k) = &l.link {
            set(&mut self.link.sensor, k.sensor.clone());
            set(&mut self.link.command, k.command.clone());
            let shortcuts = [
                ("link.sensor_delay_ms", "--sensor-delay-ms", k.sensor_delay_ms),
                ("link.command_delay_ms", "--command-delay-ms", k.command_delay_ms),
                ("link.jitter_ms", "--jitter-ms", k.jitter_ms),
            ];
            for (key, flag, v) in shortcuts {
                if let Some(v) = v
                    && !(v.is_finite() && v >= 0.0)
                {
                    let what = match source {
                        Source::File(_) => format!("{key} = {v}"),
                        Source::Flags => format!("{flag} {v}"),
                    };
                    return Err(ScenarioError::Invalid(format!("{what}: must be finite and >= 0")));
                }
            }
            k.sensor_delay_ms.inspect(|&v| self.link.set_sensor_delay_ms(v));
            k.command_delay_ms.inspect(|&v| self.link.set_command_delay_ms(v));
            k.jitter_ms.inspect(|&v| self.link.set_jitter_ms(v));
            k.drop.inspect(|&v| self.link.set_drop(v));
        }
        if let Some(p) = &l.path {
            let Some(path_spec) = self.path.as_mut() else {
                let message = "[path] given, but the preset is standby (no entry path)".to_string();
                return Err(match source {
                    Source::File(path) => {
                        ScenarioError::Parse { path: path.to_path_buf(), message }
                    }
                    Source::Flags => ScenarioError::Invalid(message),
                });
            };
            set(&mut path_spec.start_s, p.start_s);
            set(&mut path_spec.length_m, p.length_m);
            set(&mut path_spec.speed_mps, p.speed_mps);
        }
        if let Some(n) = &l.sensors {
            set(&mut self.sensors.position_noise_m, n.position_noise_m);
            set(&mut self.sensors.heading_noise_deg, n.heading_noise_deg);
            set(&mut self.sensors.yaw_rate_noise_degps, n.yaw_rate_noise_degps);
            set(&mut self.sensors.noise_time_constant_s, n.noise_time_constant_s);
        }
        if let Some(o) = &l.obrc {
            set(&mut self.obrc.stiffness_weight, o.stiffness_weight);
            self.obrc.rho1_max_per_s = o.rho1_max_per_s.or(self.obrc.rho1_max_per_s);
            self.obrc.disturbance_gain_per_s3 =
                o.disturbance_gain_per_s3.or(self.obrc.disturbance_gain_per_s3);
        }
        for (index, text) in l.faults.iter().flatten().enumerate() {
            let spec = text.parse().map_err(|e| match source {
                Source::File(path) => {
                    ScenarioError::Fault { path: path.to_path_buf(), index, source: e }
                }
                Source::Flags => ScenarioError::Invalid(format!("--fault: {e}")),
            })?;
            self.faults.push(spec);
        }
        Ok(())
    }
}

fn set<T>(slot: &mut T, value: Option<T>) {
    if let Some(v) = value {
        *slot = v;
    }
}

fn load_file(path: &Path) -> Result<ScenarioFile, ScenarioError> {
    let text = std::fs::read_to_string(path)
        .map_err(|source| ScenarioError::Read { path: path.to_path_buf(), source })?;
    toml::from_str(&text).map_err(|e| {
        let first = crate::engine::config::first_definition(&text, &e);
        let message = e.to_string() + &first.map_or(String::new(), |f| format!("({f})\n"));
        ScenarioError::Parse { path: path.to_path_buf(), message }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// No flags.
    fn flags() -> ScenarioFile {
        ScenarioFile::default()
    }

    /// Flags of the environment only.
    fn env(e: EnvironmentFile) -> ScenarioFile {
        ScenarioFile { environment: Some(e), ..Default::default() }
    }

    /// Flags of the link only.
    fn link(l: LinkFile) -> ScenarioFile {
        ScenarioFile { link: Some(l), ..Default::default() }
    }

    fn write(text: &str) -> tempfile::NamedTempFile {
        let mut f = tempfile::Builder::new().suffix(".toml").tempfile().unwrap();
        std::io::Write::write_all(&mut f, text.as_bytes()).unwrap();
        f
    }

    #[test]
    fn default_is_the_paper_standby() {
        let s = Scenario::resolve(None, &flags()).unwrap();
        assert_eq!(s.preset, Preset::Standby);
        assert_eq!(s.controller, Law::Obrc);
        assert_eq!(s.environment.heading_deg, 90.0);
        assert_eq!(s.environment.tp_s, 7.0);
        assert_eq!(
            (s.environment.hs_m, s.environment.wind_ms, s.environment.current_ms),
            (2.0, 15.0, 1.0)
        );
        assert_eq!(s.plant_steps_per_period(), 2);
        assert!(s.path.is_none());
    }

    #[test]
    fn file_then_flags() {
        let f = write(
            "preset = \"entry-stern\"\ncontroller = \"pid\"\n[environment]\nheading_deg = 45\nhs_m = 1.0\n[path]\nspeed_mps = 0.04\n",
        );
        let o = env(EnvironmentFile { hs_m: Some(1.25), ..Default::default() });
        let s = Scenario::resolve(Some(f.path()), &o).unwrap();
        assert_eq!(s.preset, Preset::EntryStern);
        assert_eq!(s.controller, Law::Pid);
        assert_eq!(s.environment.heading_deg, 45.0);
        assert_eq!(s.environment.hs_m, 1.25, "flags override the file");
        assert_eq!(s.path.unwrap().speed_mps, 0.04);
        assert_eq!(s.environment.wind_ms, 10.0, "entry preset default kept");
    }

    #[test]
    fn controller_phase_from_the_file_and_the_flag() {
        let f = write("[timing]\ncontroller_phase_ms = 5.5\n");
        let s = Scenario::resolve(Some(f.path()), &flags()).unwrap();
        assert_eq!(s.controller_phase_us(), 5_500);
        let flag = ScenarioFile {
            timing: Some(TimingFile { controller_phase_ms: Some(20.0), ..Default::default() }),
            ..Default::default()
        };
        let s = Scenario::resolve(Some(f.path()), &flag).unwrap();
        assert_eq!(s.controller_phase_us(), 20_000, "the flag overrides the file");
        let f = write("[timing]\ncontroller_phase_ms = -1\n");
        let e = Scenario::resolve(Some(f.path()), &flags()).unwrap_err().to_string();
        assert!(e.contains("timing.controller_phase_ms = -1: must be in [0, 100) ms"), "{e}");
    }

    #[test]
    fn unknown_key_names_file_and_line() {
        let f = write("controller = \"obrc\"\n[environment]\nhs = 2.0\n");
        let e = Scenario::resolve(Some(f.path()), &flags()).unwrap_err().to_string();
        assert!(e.contains(&f.path().display().to_string()), "{e}");
        assert!(e.contains("line 3"), "{e}");
        assert!(e.contains("hs"), "{e}");
    }

    #[test]
    fn bad_values_are_named() {
        let f = write("[timing]\nplant_step_s = 0.03\n");
        let e = Scenario::resolve(Some(f.path()), &flags()).unwrap_err().to_string();
        assert!(e.contains("does not divide"), "{e}");
        let o = link(LinkFile { drop: Some(1.5), ..Default::default() });
        let e = Scenario::resolve(None, &o).unwrap_err().to_string();
        assert!(e.contains("link.sensor") && e.contains("drop_prob"), "{e}");
        let o = env(EnvironmentFile { hs_m: Some(f64::NAN), ..Default::default() });
        assert!(Scenario::resolve(None, &o).unwrap_err().to_string().contains("hs_m"));
        let f = write("[environment]\nwind_gusts = true\nwind_gust_components = 0\n");
        let e = Scenario::resolve(Some(f.path()), &flags()).unwrap_err().to_string();
        assert!(e.contains("environment.wind_gust_components"), "{e}");
        let f = write("[environment]\nwind_gusts = 1\n");
        let e = Scenario::resolve(Some(f.path()), &flags()).unwrap_err().to_string();
        assert!(e.contains("wind_gusts"), "{e}");
        let f = write("faults = [\"thruster-trip:x@10\"]\n");
        let e = Scenario::resolve(Some(f.path()), &flags()).unwrap_err().to_string();
        assert!(e.contains("fault 0"), "{e}");
    }

    #[test]
    fn wind_gusts_are_accepted_from_file_and_flag() {
        let s = Scenario::resolve(None, &flags()).unwrap();
        assert!(!s.environment.wind_gusts, "off by default");
        let f = write("[environment]\nwind_gusts = true\nwind_gust_components = 40\n");
        let s = Scenario::resolve(Some(f.path()), &flags()).unwrap();
        assert!(s.environment.wind_gusts);
        assert_eq!(s.environment.wind_gust_components, 40);
        let o = env(EnvironmentFile { wind_gusts: Some(true), ..Default::default() });
        let s = Scenario::resolve(None, &o).unwrap();
        assert!(s.environment.wind_gusts);
        assert_eq!(s.environment.wind_gust_components, 100);
    }

    /// Settings the run would ignore are refused, naming what was given.
    #[test]
    fn a_table_defined_twice_names_both_lines() {
        let f = write("environment.bogus = 1\n\n\n\n[environment]\nhs_m = 2.0\n");
        let e = Scenario::resolve(Some(f.path()), &flags()).unwrap_err().to_string();
        assert!(e.contains("line 5"), "{e}");
        assert!(e.contains("`environment` is first defined at line 1"), "{e}");
    }

    #[test]
    fn ignored_settings_are_refused() {
        let err = |o: &ScenarioFile| Scenario::resolve(None, o).unwrap_err().to_string();
        let late = ScenarioFile {
            duration_s: Some(600.0),
            faults: Some(vec!["heading-freeze@600".into()]),
            ..Default::default()
        };
        let e = err(&late);
        assert!(e.contains("`heading-freeze@600` starts at 600 s") && e.contains("600 s"), "{e}");
        let pid = ScenarioFile {
            controller: Some(Law::Pid),
            obrc: Some(ObrcFile { stiffness_weight: Some([0.01; 3]), ..Default::default() }),
            ..Default::default()
        };
        assert!(err(&pid).contains("--obrc-lambda sets the OBRC"), "{}", err(&pid));
        let f = write("controller = \"pid\"\n[obrc]\nrho1_max_per_s = 0.2\n");
        let e = Scenario::resolve(Some(f.path()), &flags()).unwrap_err().to_string();
        assert!(e.contains("[obrc] table"), "{e}");
        let neg = link(LinkFile { jitter_ms: Some(-1.0), ..Default::default() });
        assert!(err(&neg).contains("--jitter-ms -1: must be finite and >= 0"), "{}", err(&neg));
        // The OBRC table with the OBRC, and the PID alone, are fine.
        let ok = ScenarioFile { controller: Some(Law::Pid), ..Default::default() };
        assert!(Scenario::resolve(None, &ok).is_ok());
    }

    #[test]
    fn obrc_table_then_flags() {
        let f = write("[obrc]\nstiffness_weight = [0.004, 0.004, 0.002]\nrho1_max_per_s = 0.2\n");
        let s = Scenario::resolve(Some(f.path()), &flags()).unwrap();
        assert_eq!(s.obrc.stiffness_weight, [0.004, 0.004, 0.002]);
        assert_eq!(s.obrc.rho1_max_per_s, Some(0.2));
        assert_eq!(s.obrc.disturbance_gain_per_s3, None);
        let o = ScenarioFile {
            obrc: Some(ObrcFile { rho1_max_per_s: Some(0.5), ..Default::default() }),
            ..Default::default()
        };
        let s = Scenario::resolve(Some(f.path()), &o).unwrap();
        assert_eq!(s.obrc.rho1_max_per_s, Some(0.5), "flags override the file");
        assert!(Scenario::resolve(None, &flags()).unwrap().obrc.is_paper());
        let f = write("[obrc]\nstiffness_weight = [0.004, -1, 0.002]\n");
        let e = Scenario::resolve(Some(f.path()), &flags()).unwrap_err().to_string();
        assert!(e.contains("obrc.stiffness_weight"), "{e}");
        let f = write("[obrc]\nlambda = 1\n");
        let e = Scenario::resolve(Some(f.path()), &flags()).unwrap_err().to_string();
        assert!(e.contains("lambda") && e.contains("line 2"), "{e}");
    }

    /// The resolved scenario comes back from its serialised form exactly, its debug form (which
    /// the handshake's digest hashes) too.
    #[test]
    fn resolved_scenario_round_trips_through_json_exactly() {
        let f = write(
            "preset = \"entry-stern\"\nfaults = [\"thruster-degraded:4:0.5@800-1000/silent\"]\n\
             [environment]\nheading_deg = 0.1\nwind_heading_deg = -0.0\n\
             [link.sensor]\nlatency_us = 20_000\nburst_start_prob = 0.001\n\
             burst_mean_len_frames = 5.0\n[sensors]\nnoise_time_constant_s = 3.3\n\
             [obrc]\ndisturbance_gain_per_s3 = [2e-5, 1e-300, 0.1]\n",
        );
        let flags = ScenarioFile {
            seed: Some(u64::MAX),
            duration_s: Some(1_234.567_890_123_456_7),
            faults: Some(vec!["posref-jump:3@700".into()]),
            ..link(LinkFile { jitter_ms: Some(7.25), ..Default::default() })
        };
        let s = Scenario::resolve(Some(f.path()), &flags).unwrap();
        let back: Scenario = serde_json::from_str(&serde_json::to_string(&s).unwrap()).unwrap();
        assert_eq!(format!("{back:?}"), format!("{s:?}"));
        assert_eq!(back.faults[1].text, "posref-jump:3@700");
    }

    /// A vessel file named by the scenario file (relative to it) is read into the scenario, whose
    /// JSON carries it whole; a group fault is bound again after the JSON.
    #[test]
    fn the_vessel_travels_in_the_resolved_scenario() {
        let d = tempfile::tempdir().unwrap();
        let text = crate::dp::vessel::TU_BARGE_TOML
            .replacen("name = \"T-U barge\"", "name = \"other\"", 1)
            .replacen("name = \"B\"", "name = \"mid\"", 1);
        std::fs::write(d.path().join("v.toml"), text).unwrap();
        let scen = d.path().join("s.toml");
        std::fs::write(&scen, "vessel = \"v.toml\"\nfaults = [\"thruster-trip:group-mid@5\"]\n")
            .unwrap();
        let s = Scenario::resolve(Some(&scen), &flags()).unwrap();
        assert_eq!(s.vessel.name, "other");
        assert_eq!(s.vessel.file.as_deref(), Some(d.path().join("v.toml").as_path()));
        assert_eq!(s.faults[0].thrusters(), &[2, 3]);
        let mut back: Scenario = serde_json::from_str(&serde_json::to_string(&s).unwrap()).unwrap();
        assert!(back.validate().is_err(), "an unbound group fault is refused, not run as nothing");
        back.bind_groups().unwrap();
        assert_eq!(format!("{back:?}"), format!("{s:?}"));
        // The flag wins over the file, and the default is the compiled-in T-U barge.
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
        let o = ScenarioFile {
            vessel: Some(root.join(crate::dp::vessel::TU_BARGE_FILE)),
            ..Default::default()
        };
        let e = Scenario::resolve(Some(&scen), &o).unwrap_err().to_string();
        assert!(e.contains("no redundancy group `mid`") && e.contains("A, B, C"), "{e}");
        assert_eq!(Scenario::resolve(None, &flags()).unwrap().vessel.name, "T-U barge");
    }

    #[test]
    fn missing_file_is_named() {
        let e = Scenario::resolve(Some(Path::new("/nonexistent/x.toml")), &flags())
            .unwrap_err()
            .to_string();
        assert!(e.contains("/nonexistent/x.toml"), "{e}");
    }
}
