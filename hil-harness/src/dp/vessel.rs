//! The vessel description file (`--vessel FILE`, or `vessel = "FILE"` in a scenario): the
//! hydrodynamic database, the loading condition of each preset, the thruster layout and the
//! redundancy groups. The default, the T-U barge, is `vessels/tu-barge.toml`, compiled in.
//!
//! The TOML schema is docs/SCENARIO.md (checked by `tests/scenario_docs.rs`); an unknown key is
//! an error.
//!
//! Wind and current areas are not in the file: the plant's wind blocks and current model are the
//! T-U barge's (`plant::env::wind::tu_barge_wind_blocks`, `FlowConfig::tu_barge_current`).

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

/// The committed default vessel, as compiled in.
pub const TU_BARGE_TOML: &str = include_str!("../../../vessels/tu-barge.toml");

/// The default vessel file, relative to the repository root.
pub const TU_BARGE_FILE: &str = "vessels/tu-barge.toml";

/// The kind of one thruster.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ThrusterKind {
    /// An azimuth thruster: any direction, thrust 0 to its rating.
    Azimuth,
    /// A fixed-direction thruster (refused: the plant does not model it).
    Fixed,
}

/// One thruster of the file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Thruster {
    /// Position forward of the stern (m).
    pub x_from_stern_m: f64,
    /// Position from the centreline, + starboard (m).
    pub y_m: f64,
    /// The kind.
    pub kind: ThrusterKind,
    /// Rating (N).
    pub max_thrust_n: f64,
    /// Azimuth slew rate limit (rad/s).
    pub azimuth_rate_radps: f64,
    /// First-order thrust lag (s).
    pub lag_s: f64,
    /// Thrust rate limit (N/s).
    pub thrust_rate_n_per_s: f64,
    /// Allocation weight (–, > 0).
    #[serde(default = "one")]
    pub weight: f64,
}

fn one() -> f64 {
    1.0
}

/// A redundancy group: thrusters that fail together.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Group {
    /// Its name (`--fault thruster-trip:group-NAME@T`).
    pub name: String,
    /// Its thrusters, numbered from 1 in layout order.
    pub thrusters: Vec<usize>,
}

/// The database's loading condition of each preset.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Loading {
    /// Standby.
    pub standby: String,
    /// Bow entry.
    pub entry_bow: String,
    /// Stern entry.
    pub entry_stern: String,
}

impl Default for Loading {
    fn default() -> Self {
        Loading {
            standby: "standby".into(),
            entry_bow: "standby".into(),
            entry_stern: "stern".into(),
        }
    }
}

/// A vessel: what its file says, with the database path made relative to the working directory
/// (or absolute), and where it was read from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Vessel {
    /// Its name, for reports.
    pub name: String,
    /// The file it was read from (`None`: the compiled-in default). Not a key of the file.
    #[serde(default)]
    pub file: Option<PathBuf>,
    /// The hydrodynamic database (`None`: the T-U barge's).
    #[serde(default)]
    pub database: Option<PathBuf>,
    /// Loading condition per preset.
    #[serde(default)]
    pub loading: Loading,
    /// The thrusters, in layout order.
    #[serde(rename = "thruster")]
    pub thrusters: Vec<Thruster>,
    /// The redundancy groups.
    #[serde(rename = "group", default)]
    pub groups: Vec<Group>,
}

/// A vessel file that cannot be used; the message names the file and the item.
#[derive(Debug, thiserror::Error)]
pub enum VesselError {
    /// The file could not be read.
    #[error("cannot read vessel file {path}: {source}")]
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// The file is malformed or has an unknown key; the message has the line and column.
    #[error("bad vessel file {path}: {message}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// toml's message, with line and column.
        message: String,
    },
    /// An item is out of its range.
    #[error("bad vessel file {path}: {item}: {reason}")]
    Invalid {
        /// The file (`<built-in>` for the compiled-in default).
        path: PathBuf,
        /// The item (`thruster 3`, `group "A"`).
        item: String,
        /// What is wrong with it.
        reason: String,
    },
}

impl Vessel {
    /// The compiled-in T-U barge ([`TU_BARGE_TOML`]); its database is [`crate::dp::default_db`].
    pub fn tu_barge() -> Vessel {
        // The committed file is checked by the tests below: a failure here is a build defect.
        #[allow(clippy::expect_used)]
        let mut v = Vessel::parse(TU_BARGE_TOML, Path::new(TU_BARGE_FILE))
            .expect("vessels/tu-barge.toml is valid (tests check it)");
        v.file = None;
        v.database = None;
        v
    }

    /// Reads and checks the vessel file at `path`; its `database` is taken relative to the file.
    pub fn load(path: &Path) -> Result<Vessel, VesselError> {
        let text = std::fs::read_to_string(path)
            .map_err(|source| VesselError::Read { path: path.to_path_buf(), source })?;
        let mut v = Vessel::parse(&text, path)?;
        let dir = path.parent().unwrap_or(Path::new(""));
        v.database = v.database.map(|d| dir.join(d));
        v.file = Some(path.to_path_buf());
        Ok(v)
    }

    /// Parses and checks a vessel file's text; `path` is named in errors.
    pub fn parse(text: &str, path: &Path) -> Result<Vessel, VesselError> {
        let v: Vessel = toml::from_str(text).map_err(|e| {
            let first = crate::engine::config::first_definition(text, &e);
            let message = e.to_string() + &first.map_or(String::new(), |f| format!("({f})\n"));
            VesselError::Parse { path: path.to_path_buf(), message }
        })?;
        if v.file.is_some() {
            return Err(VesselError::Parse {
                path: path.to_path_buf(),
                message: "unknown field `file`".into(),
            });
        }
        v.check().map_err(|(item, reason)| VesselError::Invalid {
            path: path.to_path_buf(),
            item,
            reason,
        })?;
        Ok(v)
    }

    /// Checks every item; the error is the item and what is wrong with it.
    pub fn check(&self) -> Result<(), (String, String)> {
        let n = self.thrusters.len();
        if n == 0 || n > protocol::MAX_THRUSTERS {
            return Err((
                "thruster".into(),
                format!("{n} thrusters: a layout has 1 to {}", protocol::MAX_THRUSTERS),
            ));
        }
        for (i, t) in self.thrusters.iter().enumerate() {
            check_thruster(t).map_err(|r| (format!("thruster {}", i + 1), r))?;
        }
        if self.groups.len() > controller::MAX_GROUPS {
            return Err((
                "group".into(),
                format!("{} groups: at most {}", self.groups.len(), controller::MAX_GROUPS),
            ));
        }
        for (i, g) in self.groups.iter().enumerate() {
            let item = format!("group \"{}\"", g.name);
            if g.name.is_empty() || !g.name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
                return Err((item, "a name is letters, digits and `_`, not empty".into()));
            }
            if self.groups[..i].iter().any(|h| h.name == g.name) {
                return Err((item, "a second group of this name".into()));
            }
            if g.thrusters.is_empty() {
                return Err((item, "names no thruster".into()));
            }
            for (j, &k) in g.thrusters.iter().enumerate() {
                if !(1..=n).contains(&k) {
                    return Err((item, format!("thruster {k} does not exist (1 to {n})")));
                }
                if g.thrusters[..j].contains(&k) {
                    return Err((item, format!("thruster {k} is listed twice")));
                }
            }
            if g.thrusters.len() == n {
                return Err((item, "names every thruster: its loss would leave none".into()));
            }
        }
        Ok(())
    }

    /// The group called `name`.
    pub fn group(&self, name: &str) -> Option<&Group> {
        self.groups.iter().find(|g| g.name == name)
    }

    /// The plant's thruster models, about a CoG `lcg_from_stern_m` forward of the stern (on the
    /// centreline).
    pub fn plant_thrusters(&self, lcg_from_stern_m: f64) -> Vec<plant::loads::ThrusterSpec> {
        self.thrusters
            .iter()
            .map(|t| plant::loads::ThrusterSpec {
                x_m: t.x_from_stern_m - lcg_from_stern_m,
                y_m: t.y_m,
                max_thrust_n: t.max_thrust_n,
                time_constant_s: t.lag_s,
                thrust_rate_n_per_s: t.thrust_rate_n_per_s,
                azimuth_rate_rad_s: t.azimuth_rate_radps,
            })
            .collect()
    }

    /// The controller's thruster layout about the same CoG.
    pub fn controller_thrusters(
        &self,
        lcg_from_stern_m: f64,
    ) -> heapless::Vec<controller::ThrusterConfig, { protocol::MAX_THRUSTERS }> {
        self.thrusters
            .iter()
            .map(|t| controller::ThrusterConfig {
                x_m: t.x_from_stern_m - lcg_from_stern_m,
                y_m: t.y_m,
                max_thrust_n: t.max_thrust_n,
                weight: t.weight,
                kind: controller::ThrusterKind::Azimuth { max_rate_radps: t.azimuth_rate_radps },
            })
            .collect()
    }

    /// The groups as the controller holds them: bit masks, bit i = thruster i + 1.
    pub fn group_masks(&self) -> heapless::Vec<u8, { controller::MAX_GROUPS }> {
        self.groups
            .iter()
            .map(|g| g.thrusters.iter().fold(0u8, |m, &k| m | (1u8 << (k - 1))))
            .collect()
    }
}

/// One thruster's values; the reason when one is out of range.
fn check_thruster(t: &Thruster) -> Result<(), String> {
    if t.kind == ThrusterKind::Fixed {
        return Err("kind = \"fixed\": the plant models azimuth thrusters only".into());
    }
    for (name, v) in [("x_from_stern_m", t.x_from_stern_m), ("y_m", t.y_m)] {
        if !(v.is_finite() && v.abs() <= 1e4) {
            return Err(format!("{name} = {v}: must be finite, within 10 km"));
        }
    }
    for (name, v) in [
        ("max_thrust_n", t.max_thrust_n),
        ("azimuth_rate_radps", t.azimuth_rate_radps),
        ("lag_s", t.lag_s),
        ("thrust_rate_n_per_s", t.thrust_rate_n_per_s),
        ("weight", t.weight),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(format!("{name} = {v}: must be finite and > 0"));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<Vessel, String> {
        Vessel::parse(text, Path::new("v.toml")).map_err(|e| e.to_string())
    }

    /// The committed file is the layout the crates build in (`plant`'s and `controller`'s
    /// `default_layout`, `controller::default_groups`): one layout, whichever reads it.
    #[test]
    fn the_committed_t_u_barge_is_the_crates_built_in_layout() {
        let v = Vessel::tu_barge();
        let lcg = controller::DEFAULT_LCG_FROM_STERN_M;
        assert_eq!(v.plant_thrusters(lcg), plant::loads::ThrusterSpec::default_layout(lcg));
        assert_eq!(v.controller_thrusters(lcg), controller::default_layout(lcg, 0.0));
        assert_eq!(v.group_masks(), controller::default_groups());
        assert_eq!(v.loading, Loading::default());
        let file = Vessel::parse(TU_BARGE_TOML, Path::new(TU_BARGE_FILE)).unwrap();
        assert_eq!(file.database.as_deref(), Some(Path::new("../data/tu-barge/tu_barge.db.json")));
        assert_eq!(v.group("A").unwrap().thrusters, [1, 2]);
    }

    #[test]
    fn bad_items_are_named() {
        let base = TU_BARGE_TOML;
        let with_group = |g: &str| format!("{base}\n[[group]]\n{g}\n");
        for (text, needle) in [
            (with_group("name = \"D\"\nthrusters = []"), "group \"D\": names no thruster"),
            (with_group("name = \"D\"\nthrusters = [7]"), "group \"D\": thruster 7 does not exist"),
            (with_group("name = \"D\"\nthrusters = [0]"), "thruster 0 does not exist"),
            (with_group("name = \"D\"\nthrusters = [3, 3]"), "thruster 3 is listed twice"),
            (with_group("name = \"A\"\nthrusters = [3]"), "a second group of this name"),
            (with_group("name = \"D-1\"\nthrusters = [3]"), "letters, digits"),
            (with_group("name = \"D\"\nthrusters = [1, 2, 3, 4, 5, 6]"), "names every thruster"),
            (base.replacen("lag_s = 2.0", "lag_s = 0.0", 1), "thruster 1: lag_s = 0"),
            (base.replacen("kind = \"azimuth\"", "kind = \"fixed\"", 1), "azimuth thrusters only"),
        ] {
            let e = parse(&text).unwrap_err();
            assert!(e.contains(needle) && e.contains("v.toml"), "{needle}: {e}");
        }
    }

    #[test]
    fn an_unknown_key_is_named_with_its_line() {
        let text = TU_BARGE_TOML.replacen("weight = 1.0", "wieght = 1.0", 1);
        let line = text.lines().position(|l| l.starts_with("wieght")).unwrap() + 1;
        let e = parse(&text).unwrap_err();
        assert!(e.contains("wieght") && e.contains(&format!("line {line}")), "{e}");
        assert!(parse("name = \"x\"\nfile = \"y\"\n[[thruster]]\n").is_err());
    }

    #[test]
    fn a_missing_file_is_named() {
        let e = Vessel::load(Path::new("/nonexistent/v.toml")).unwrap_err().to_string();
        assert!(e.contains("/nonexistent/v.toml"), "{e}");
    }
}
