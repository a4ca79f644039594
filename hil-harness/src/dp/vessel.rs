//! The vessel description file (`--vessel FILE`, or `vessel = "FILE"` in a scenario): the
//! hydrodynamic database, the loading condition of each preset, the thruster layout, the
//! redundancy groups, and the areas the wind and the current load. The default, the T-U barge,
//! is `vessels/tu-barge.toml`, compiled in; `vessels/mss-tanker.toml` is a second vessel.
//!
//! The TOML schema is docs/SCENARIO.md (checked by `tests/scenario_docs.rs`); an unknown key is
//! an error.

use std::collections::BTreeMap;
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
    /// The arc the azimuth may point in, `[from, to]` (degrees, 0 = forward, + towards
    /// starboard): from `from` through increasing angle to `to`, from <= 0 <= to (every azimuth
    /// starts pointing forward), 0 < to - from < 360. Absent: any direction.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub azimuth_range_deg: Option<[f64; 2]>,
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
///
/// The entry presets are the float-over of docs/MODEL.md §3: the jacket, its fenders and the
/// entry path are placed for the T-U barge. A vessel that does not name an entry loading
/// condition runs standby only; the entry presets are refused for it.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Loading {
    /// Standby.
    pub standby: String,
    /// Bow entry (`None`: the preset is refused).
    #[serde(default)]
    pub entry_bow: Option<String>,
    /// Stern entry (`None`: the preset is refused).
    #[serde(default)]
    pub entry_stern: Option<String>,
}

impl Default for Loading {
    fn default() -> Self {
        Loading {
            standby: "standby".into(),
            entry_bow: Some("standby".into()),
            entry_stern: Some("stern".into()),
        }
    }
}

/// A part of the vessel above water that the wind loads: a box with its projected areas
/// (`plant::env::wind::WindBlock`, whose module has the load model).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WindArea {
    /// What it is (for messages).
    pub name: String,
    /// Length along the hull (m): the lateral area is `length × (z_top − z_bottom)`.
    pub length_m: f64,
    /// Breadth across the hull (m): the frontal area is `breadth × (z_top − z_bottom)`.
    pub breadth_m: f64,
    /// Lowest height above the still-water level (m).
    pub z_bottom_m: f64,
    /// Highest height above the still-water level (m).
    pub z_top_m: f64,
    /// Centre of its lateral area forward of the stern (m).
    pub x_from_stern_m: f64,
    /// The centre in the loading conditions that put it elsewhere (a cargo placed differently),
    /// by the database's loading-condition name.
    #[serde(default)]
    pub x_from_stern_m_by_loading: BTreeMap<String, f64>,
    /// Drag (shape) coefficient for wind along the hull (–).
    pub cx: f64,
    /// Drag (shape) coefficient for wind across the hull (–).
    pub cy: f64,
}

/// The underwater hull the current loads: its projected areas as one drag part.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CurrentArea {
    /// Length under water (m): the lateral area is `length × draught`.
    pub length_m: f64,
    /// Breadth (m): the frontal area is `breadth × draught`.
    pub breadth_m: f64,
    /// Draught (m); the load acts at mid-draught.
    pub draught_m: f64,
    /// Centre of the lateral area forward of the stern (m).
    pub x_from_stern_m: f64,
    /// Drag coefficient for current along the hull (–).
    pub cx: f64,
    /// Drag coefficient for current across the hull (–).
    pub cy: f64,
}

/// Main dimensions and the waterline, for `hil capability` (DNV-ST-0111 Level 1, its plots).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Dimensions {
    /// Length between perpendiculars (m).
    pub lpp_m: f64,
    /// Breadth (m).
    pub breadth_m: f64,
    /// Draught (m).
    pub draught_m: f64,
    /// Bow angle (deg, DNV-ST-0111 Figure 3-2; 90 is a square bow).
    pub bow_angle_deg: f64,
    /// Waterplane area aft of Lpp/2 (m²).
    pub waterplane_aft_m2: f64,
    /// The waterline as `[x from the stern, y + starboard]` points (m), drawn in the capability
    /// plots (empty: none drawn).
    #[serde(default)]
    pub waterline: Vec<[f64; 2]>,
}

/// Sea-water density of the current load (kg/m³).
pub const SEA_WATER_DENSITY_KG_M3: f64 = 1025.0;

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
    /// The parts the wind loads.
    #[serde(rename = "wind")]
    pub wind_areas: Vec<WindArea>,
    /// The underwater hull the current loads.
    #[serde(rename = "current")]
    pub current_area: CurrentArea,
    /// Main dimensions.
    pub dimensions: Dimensions,
    /// The plant's damping corrections that are the vessel's (default: none).
    #[serde(default, skip_serializing_if = "HullDamping::is_default")]
    pub damping: HullDamping,
    /// Changes to a loading condition of the database, by its name: a mass distribution other
    /// than the database's, on the same hull (default: none).
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub loading_override: BTreeMap<String, LoadingOverride>,
}

/// The plant's damping corrections that the vessel file sets ([`plant::sim::ViscousDamping`];
/// the others keep the plant's defaults).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HullDamping {
    /// Whole-body heave damping as a fraction of critical, `ζ · 2 √(G33 (M_RB + A∞)33)`
    /// ([`plant::sim::ViscousDamping::slot_heave_fraction_critical`]): a surrogate for the
    /// damping a lid in a moonpool or slot adds, for a database computed without one (–, in
    /// [0, 1]; default 0).
    #[serde(default)]
    pub slot_heave_fraction_critical: f64,
}

impl HullDamping {
    fn is_default(&self) -> bool {
        *self == HullDamping::default()
    }
}

/// A loading condition's mass distribution changed on the same hull: the displacement, and so
/// the draught and every hydrodynamic coefficient of the database, stay; the CoG's height and
/// the roll radius of gyration may move. The restoring follows (its gravity part, `m g z_G`);
/// the radiation and excitation are those of the hull and do not change.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LoadingOverride {
    /// Height of the CoG above the still-water level (m) [default: the database's].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vcg_above_swl_m: Option<f64>,
    /// Roll radius of gyration about the CoG (m, > 0) [default: the database's].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub roll_radius_of_gyration_m: Option<f64>,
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
        if self.wind_areas.is_empty() {
            return Err(("wind".into(), "no wind area: a vessel has at least one".into()));
        }
        let l = &self.loading;
        let used: Vec<&str> = [Some(&l.standby), l.entry_bow.as_ref(), l.entry_stern.as_ref()]
            .into_iter()
            .flatten()
            .map(String::as_str)
            .collect();
        for (i, w) in self.wind_areas.iter().enumerate() {
            let item = format!("wind {} (\"{}\")", i + 1, w.name);
            check_wind_area(w).map_err(|r| (item.clone(), r))?;
            for (name, x) in &w.x_from_stern_m_by_loading {
                if !used.contains(&name.as_str()) {
                    return Err((
                        item,
                        format!(
                            "x_from_stern_m_by_loading names `{name}`, not a loading condition of \
                             [loading] ({})",
                            used.join(", ")
                        ),
                    ));
                }
                within_10_km("x_from_stern_m_by_loading", *x).map_err(|r| (item.clone(), r))?;
            }
        }
        check_current_area(&self.current_area).map_err(|r| ("current".to_string(), r))?;
        let zeta = self.damping.slot_heave_fraction_critical;
        if !(zeta.is_finite() && (0.0..=1.0).contains(&zeta)) {
            return Err((
                "damping".into(),
                format!("slot_heave_fraction_critical = {zeta}: must be in [0, 1]"),
            ));
        }
        for (name, o) in &self.loading_override {
            let item = format!("loading_override.{name}");
            if !used.contains(&name.as_str()) {
                return Err((
                    item,
                    format!("not a loading condition of [loading] ({})", used.join(", ")),
                ));
            }
            if let Some(z) = o.vcg_above_swl_m {
                within_10_km("vcg_above_swl_m", z).map_err(|r| (item.clone(), r))?;
            }
            if let Some(r) = o.roll_radius_of_gyration_m
                && !(r.is_finite() && r > 0.0 && r < 1e4)
            {
                return Err((
                    item,
                    format!("roll_radius_of_gyration_m = {r}: must be in (0, 10 km)"),
                ));
            }
        }
        check_dimensions(&self.dimensions).map_err(|r| ("dimensions".to_string(), r))?;
        Ok(())
    }

    /// The database's loading condition `name` with this file's `[loading_override.NAME]`
    /// applied: the CoG's height and the roll inertia `m r²` set, the source's own mass matrix
    /// dropped (it no longer describes the mass), the source named.
    pub fn loading_condition(
        &self,
        db: &plant::HydroDatabase,
        name: &str,
    ) -> plant::Result<plant::LoadingCondition> {
        let mut lc = db.loading_condition(name)?.clone();
        let Some(o) = self.loading_override.get(name) else {
            return Ok(lc);
        };
        let mut changed = Vec::new();
        if let Some(z) = o.vcg_above_swl_m {
            // body z is down, from the database's reference point
            lc.cog_m[2] = db.reference.z_above_swl_m - z;
            changed.push(format!("VCG {z} m above the still-water level"));
        }
        if let Some(r) = o.roll_radius_of_gyration_m {
            lc.inertia_cog_kgm2[0][0] = lc.mass_kg * r * r;
            changed.push(format!("roll radius of gyration {r} m"));
        }
        lc.mass_matrix_as_given = None;
        lc.source = format!("{} with the vessel file's {}", lc.source, changed.join(", "));
        lc.validate()?;
        Ok(lc)
    }

    /// The wind blocks of loading condition `loading` (a block's own position there, if it has
    /// one).
    pub fn wind_blocks(&self, loading: &str) -> Vec<plant::env::wind::WindBlock> {
        self.wind_areas
            .iter()
            .map(|w| plant::env::wind::WindBlock {
                name: w.name.clone(),
                length_m: w.length_m,
                breadth_m: w.breadth_m,
                z_bottom_m: w.z_bottom_m,
                z_top_m: w.z_top_m,
                x_from_stern_m: w
                    .x_from_stern_m_by_loading
                    .get(loading)
                    .copied()
                    .unwrap_or(w.x_from_stern_m),
                cx: w.cx,
                cy: w.cy,
            })
            .collect()
    }

    /// The current's drag part for a CoG `lcg_from_stern_m` forward of the stern and `vcg_m`
    /// above the water: the areas at mid-draught and the lateral centre.
    pub fn current_part(&self, lcg_from_stern_m: f64, vcg_m: f64) -> plant::loads::DragPart {
        let c = &self.current_area;
        plant::loads::DragPart {
            frontal_area_m2: c.breadth_m * c.draught_m,
            lateral_area_m2: c.length_m * c.draught_m,
            cx: c.cx,
            cy: c.cy,
            x_from_cog_m: c.x_from_stern_m - lcg_from_stern_m,
            z_from_cog_m: vcg_m + 0.5 * c.draught_m,
            speed_factor: 1.0,
        }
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
                azimuth_arc_rad: t.azimuth_range_rad(),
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
                kind: controller::ThrusterKind::Azimuth {
                    max_rate_radps: t.azimuth_rate_radps,
                    arc_rad: t.azimuth_range_rad(),
                },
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

impl Thruster {
    /// `azimuth_range_deg` in radians.
    pub fn azimuth_range_rad(&self) -> Option<[f64; 2]> {
        self.azimuth_range_deg.map(|r| r.map(f64::to_radians))
    }
}

/// One thruster's values; the reason when one is out of range.
fn check_thruster(t: &Thruster) -> Result<(), String> {
    if t.kind == ThrusterKind::Fixed {
        return Err("kind = \"fixed\": the plant models azimuth thrusters only".into());
    }
    if let Some([from, to]) = t.azimuth_range_deg {
        let ok = from.is_finite()
            && to.is_finite()
            && from <= 0.0
            && to >= 0.0
            && to - from > 0.0
            && to - from < 360.0;
        if !ok {
            return Err(format!(
                "azimuth_range_deg = [{from}, {to}]: must be [from, to] with from <= 0 <= to \
                 (every azimuth starts pointing forward, 0 degrees) and 0 < to - from < 360"
            ));
        }
    }
    within_10_km("x_from_stern_m", t.x_from_stern_m)?;
    within_10_km("y_m", t.y_m)?;
    positive(&[
        ("max_thrust_n", t.max_thrust_n),
        ("azimuth_rate_radps", t.azimuth_rate_radps),
        ("lag_s", t.lag_s),
        ("thrust_rate_n_per_s", t.thrust_rate_n_per_s),
        ("weight", t.weight),
    ])
}

/// One wind area's values; the reason when one is out of range.
fn check_wind_area(w: &WindArea) -> Result<(), String> {
    within_10_km("x_from_stern_m", w.x_from_stern_m)?;
    positive(&[("length_m", w.length_m), ("breadth_m", w.breadth_m), ("cx", w.cx), ("cy", w.cy)])?;
    if !(w.z_bottom_m.is_finite() && w.z_bottom_m >= 0.0) {
        return Err(format!("z_bottom_m = {}: must be finite and >= 0", w.z_bottom_m));
    }
    if !(w.z_top_m.is_finite() && w.z_top_m > w.z_bottom_m && w.z_top_m <= 1e3) {
        return Err(format!(
            "z_top_m = {}: must be finite, above z_bottom_m = {}, within 1 km",
            w.z_top_m, w.z_bottom_m
        ));
    }
    Ok(())
}

/// The current area's values; the reason when one is out of range.
fn check_current_area(c: &CurrentArea) -> Result<(), String> {
    within_10_km("x_from_stern_m", c.x_from_stern_m)?;
    positive(&[
        ("length_m", c.length_m),
        ("breadth_m", c.breadth_m),
        ("draught_m", c.draught_m),
        ("cx", c.cx),
        ("cy", c.cy),
    ])
}

/// The main dimensions; the reason when one is out of range.
fn check_dimensions(d: &Dimensions) -> Result<(), String> {
    positive(&[
        ("lpp_m", d.lpp_m),
        ("breadth_m", d.breadth_m),
        ("draught_m", d.draught_m),
        ("waterplane_aft_m2", d.waterplane_aft_m2),
    ])?;
    if !(d.bow_angle_deg.is_finite() && d.bow_angle_deg > 0.0 && d.bow_angle_deg <= 90.0) {
        return Err(format!("bow_angle_deg = {}: must be in (0, 90]", d.bow_angle_deg));
    }
    for p in &d.waterline {
        within_10_km("waterline", p[0])?;
        within_10_km("waterline", p[1])?;
    }
    Ok(())
}

/// `v` finite and within 10 km of the origin.
fn within_10_km(name: &str, v: f64) -> Result<(), String> {
    if v.is_finite() && v.abs() <= 1e4 {
        Ok(())
    } else {
        Err(format!("{name} = {v}: must be finite, within 10 km"))
    }
}

/// Each value finite and > 0.
fn positive(values: &[(&str, f64)]) -> Result<(), String> {
    match values.iter().find(|(_, v)| !(v.is_finite() && *v > 0.0)) {
        Some((name, v)) => Err(format!("{name} = {v}: must be finite and > 0")),
        None => Ok(()),
    }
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

    /// The committed file's wind and current areas are the plant's T-U barge model
    /// (`tu_barge_wind_blocks`, `FlowConfig::tu_barge_current`), bit for bit: the topside over
    /// the jacket in standby and bow entry, over the slot in stern entry
    /// (`crate::dp::setup::TOPSIDE_X_FROM_STERN_M`, `TOPSIDE_X_FROM_STERN_STERN_ENTRY_M`).
    #[test]
    fn the_committed_t_u_barge_has_the_plants_wind_and_current_model() {
        use crate::dp::setup::{TOPSIDE_X_FROM_STERN_M, TOPSIDE_X_FROM_STERN_STERN_ENTRY_M};
        use plant::env::wind::tu_barge_wind_blocks;
        let v = Vessel::tu_barge();
        assert_eq!(v.wind_blocks("standby"), tu_barge_wind_blocks(TOPSIDE_X_FROM_STERN_M));
        let stern = tu_barge_wind_blocks(TOPSIDE_X_FROM_STERN_STERN_ENTRY_M);
        assert_eq!(v.wind_blocks("stern"), stern);
        let (lcg, vcg) = (86.422, 8.56);
        let current = plant::sim::FlowConfig::tu_barge_current(1.0, 0.3, lcg, vcg);
        assert_eq!(current.rho_kg_m3, SEA_WATER_DENSITY_KG_M3);
        assert_eq!(current.parts, [v.current_part(lcg, vcg)]);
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
            (
                base.replacen("z_top_m = 55.54", "z_top_m = 20.0", 1),
                "wind 1 (\"topside\"): z_top_m",
            ),
            (base.replacen("\ncy = 0.85", "\ncy = -1.0", 1), "current: cy = -1"),
            (base.replacen("{ stern = 0.0 }", "{ stren = 0.0 }", 1), "names `stren`"),
            (base.replacen("bow_angle_deg = 90.0", "bow_angle_deg = 0.0", 1), "dimensions: bow"),
            (
                format!("{base}\n[damping]\nslot_heave_fraction_critical = 1.5\n"),
                "damping: slot_heave_fraction_critical = 1.5",
            ),
            (
                format!("{base}\n[loading_override.ballast]\nvcg_above_swl_m = 0.0\n"),
                "loading_override.ballast: not a loading condition",
            ),
            (
                format!("{base}\n[loading_override.standby]\nroll_radius_of_gyration_m = 0.0\n"),
                "loading_override.standby: roll_radius_of_gyration_m = 0",
            ),
        ] {
            let e = parse(&text).unwrap_err();
            assert!(e.contains(needle) && e.contains("v.toml"), "{needle}: {e}");
        }
    }

    /// An override moves the CoG and sets the roll inertia, and keeps the rest; without one
    /// the database's loading condition comes back unchanged.
    #[test]
    fn a_loading_override_changes_only_what_it_names() {
        let db = plant::HydroDatabase::load(&crate::dp::default_db()).unwrap();
        let v = Vessel::tu_barge();
        let same = v.loading_condition(&db, "standby").unwrap();
        assert_eq!(&same, db.loading_condition("standby").unwrap());
        let text = format!(
            "{TU_BARGE_TOML}\n[loading_override.standby]\nvcg_above_swl_m = 1.5\n\
             roll_radius_of_gyration_m = 20.0\n"
        );
        let o = parse(&text).unwrap();
        let lc = o.loading_condition(&db, "standby").unwrap();
        assert_eq!(crate::dp::setup::vcg_above_swl_m(&db, &lc), 1.5);
        assert_eq!(lc.inertia_cog_kgm2[0][0], lc.mass_kg * 400.0);
        assert_eq!(lc.inertia_cog_kgm2[1], same.inertia_cog_kgm2[1]);
        assert_eq!((lc.mass_kg, lc.cog_m[0]), (same.mass_kg, same.cog_m[0]));
        assert!(lc.mass_matrix_as_given.is_none());
        assert_eq!(
            &o.loading_condition(&db, "stern").unwrap(),
            db.loading_condition("stern").unwrap()
        );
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
