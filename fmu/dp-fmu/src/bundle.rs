//! Writes the two `.fmu` files: builds the shared libraries (`cargo build --release` of
//! `dp-plant-fmu` and `dp-controller-fmu`), writes each model description from the model's own
//! metadata (the `FmuModel` derive's variables, with the units of their names' suffixes), and
//! zips it with the library and the T-U barge database (`resources/`).
//!
//! `cargo-fmi` bundles from a library it loads at run time; this does the same from the types
//! linked in, so that the units (which the derive cannot declare) are added in one place and the
//! FMUs are written by one `cargo run` (docs/FMI.md).

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;

use fmi::fmi3::schema;
use fmi_export::fmi3::{Model, ModelMetadata};

use crate::controller::ControllerFmu;
use crate::plant::PlantFmu;

/// One FMU: its model identifier (the shared library's name), its package and its model.
pub struct FmuSpec {
    /// The model identifier: the `cdylib` target's name and the `.fmu`'s.
    pub model_identifier: &'static str,
    /// The cargo package that builds the shared library.
    pub package: &'static str,
    /// The model description's `description`.
    pub description: &'static str,
    /// The variables and structure of the model.
    pub metadata: fn() -> ModelMetadata,
    /// The model's instantiation token.
    pub token: &'static str,
}

/// The plant FMU.
pub const PLANT: FmuSpec = FmuSpec {
    model_identifier: "dp_plant",
    package: "dp-plant-fmu",
    description: "The T-U barge (docs/MODEL.md) in the standby preset's scenario: sensor sample, \
                  thruster feedback, true state and topside accelerations out; thruster commands \
                  or the generalised force in",
    metadata: <PlantFmu as Model>::build_toplevel_metadata,
    token: <PlantFmu as Model>::INSTANTIATION_TOKEN,
};

/// The controller FMU.
pub const CONTROLLER: FmuSpec = FmuSpec {
    model_identifier: "dp_controller",
    package: "dp-controller-fmu",
    description: "The DP controller (OBRC or PID, thrust allocation, input checks and alarms) \
                  configured for the T-U barge: sensor sample, thruster feedback and setpoint \
                  in, command, status and alarms out",
    metadata: <ControllerFmu as Model>::build_toplevel_metadata,
    token: <ControllerFmu as Model>::INSTANTIATION_TOKEN,
};

/// The plant's fixed internal step (s).
pub const PLANT_STEP_S: f64 = 0.05;

/// The units of the variable names' suffixes (the project's naming: `north_m`, `tau_n_nm`), as
/// (suffix, unit, its declared type's name, base unit exponents kg m s rad, factor).
const UNITS: &[(&str, &str, &str, [i32; 4], f64)] = &[
    ("_mps2", "m/s2", "Acceleration", [0, 1, -2, 0], 1.0),
    ("_radps", "rad/s", "AngularVelocity", [0, 0, -1, 1], 1.0),
    ("_mps", "m/s", "Velocity", [0, 1, -1, 0], 1.0),
    ("_nm", "N.m", "Moment", [1, 2, -2, 0], 1.0),
    ("_rad", "rad", "Angle", [0, 0, 0, 1], 1.0),
    ("_deg", "deg", "AngleDeg", [0, 0, 0, 1], std::f64::consts::PI / 180.0),
    ("_m", "m", "Length", [0, 1, 0, 0], 1.0),
    ("_n", "N", "Force", [1, 1, -2, 0], 1.0),
    ("_s", "s", "Time", [0, 0, 1, 0], 1.0),
];

/// The unit entry of a Float64 variable's name; the independent `time` is in seconds.
fn unit_of(
    name: &str,
) -> Option<&'static (&'static str, &'static str, &'static str, [i32; 4], f64)> {
    let name = if name == "time" { "time_s" } else { name };
    UNITS.iter().find(|u| name.ends_with(u.0))
}

/// The model description of `spec`: its variables with their units, co-simulation with a
/// variable communication step (multiples of the plant step), no FMU state (fmi-export 0.3
/// does not implement `fmi3GetFMUState`), and the default experiment of the agreement test.
pub fn model_description(spec: &FmuSpec) -> Result<schema::Fmi3ModelDescription, String> {
    let meta = (spec.metadata)();
    let mut variables = meta.model_variables;
    let mut used: Vec<&(&str, &str, &str, [i32; 4], f64)> = Vec::new();
    for v in variables.variables.iter_mut() {
        if let schema::Variable::Float64(f) = v {
            let u = unit_of(&f.name).ok_or_else(|| {
                format!("{}: Float64 variable {} has no unit suffix", spec.model_identifier, f.name)
            })?;
            f.declared_type = Some(u.2.to_string());
            if !used.iter().any(|x| x.0 == u.0) {
                used.push(u);
            }
        }
    }
    used.sort_by_key(|u| u.2);
    let units = used
        .iter()
        .map(|&&(_, unit, _, [kg, m, s, rad], factor)| schema::Fmi3Unit {
            name: unit.to_string(),
            base_unit: Some(schema::BaseUnit {
                kg: (kg != 0).then_some(kg),
                m: (m != 0).then_some(m),
                s: (s != 0).then_some(s),
                rad: (rad != 0).then_some(rad),
                factor: (factor != 1.0).then_some(factor),
                ..Default::default()
            }),
            ..Default::default()
        })
        .collect();
    let types = used
        .iter()
        .map(|&&(_, unit, name, _, _)| {
            schema::TypeDefinition::Float64(schema::Float64Type {
                name: name.to_string(),
                unit: Some(unit.to_string()),
                ..Default::default()
            })
        })
        .collect();
    Ok(schema::Fmi3ModelDescription {
        fmi_version: "3.0".to_string(),
        model_name: spec.model_identifier.to_string(),
        instantiation_token: spec.token.to_string(),
        description: Some(spec.description.to_string()),
        version: Some(env!("CARGO_PKG_VERSION").to_string()),
        license: Some(env!("CARGO_PKG_LICENSE").to_string()),
        generation_tool: Some("dp-fmu-bundle (fmi-export 0.3)".to_string()),
        variable_naming_convention: Some("flat".to_string()),
        co_simulation: Some(schema::Fmi3CoSimulation {
            model_identifier: spec.model_identifier.to_string(),
            can_handle_variable_communication_step_size: Some(true),
            fixed_internal_step_size: Some(PLANT_STEP_S),
            can_get_and_set_fmu_state: Some(false),
            can_serialize_fmu_state: Some(false),
            has_event_mode: Some(false),
            ..Default::default()
        }),
        unit_definitions: Some(schema::UnitDefinitions { units }),
        type_definitions: Some(schema::TypeDefinitions { type_definitions: types }),
        default_experiment: Some(schema::DefaultExperiment {
            start_time: Some(0.0),
            stop_time: Some(600.0),
            step_size: Some(0.1),
            ..Default::default()
        }),
        model_variables: variables,
        model_structure: meta.model_structure,
        ..Default::default()
    })
}

/// Zips `spec`'s model description, its shared library `lib` and the database `db` into `out`.
pub fn write_fmu(spec: &FmuSpec, lib: &Path, db: &Path, out: &Path) -> Result<(), String> {
    let io = |what: &Path, e: &dyn std::fmt::Display| format!("{}: {e}", what.display());
    let xml = fmi::schema::serialize(&model_description(spec)?, false)
        .map_err(|e| format!("{}: model description: {e}", spec.model_identifier))?;
    let file = std::fs::File::create(out).map_err(|e| io(out, &e))?;
    let mut zip = zip::ZipWriter::new(file);
    let opts = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated);
    let mut add = |name: &str, bytes: &[u8]| -> Result<(), String> {
        zip.start_file(name, opts).map_err(|e| io(out, &e))?;
        zip.write_all(bytes).map_err(|e| io(out, &e))
    };
    add("modelDescription.xml", xml.as_bytes())?;
    let so = std::fs::read(lib).map_err(|e| io(lib, &e))?;
    add(&format!("binaries/x86_64-linux/{}.so", spec.model_identifier), &so)?;
    let db_bytes = std::fs::read(db).map_err(|e| io(db, &e))?;
    add(&format!("resources/{}", crate::params::DB_RESOURCE), &db_bytes)?;
    zip.finish().map_err(|e| io(out, &e))?;
    Ok(())
}

/// The workspace's root (this crate is `fmu/dp-fmu`).
pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The target directory cargo builds into: `CARGO_TARGET_DIR`, else the workspace's `target/`.
pub fn target_dir() -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR")
        .map_or_else(|| workspace_root().join("target"), PathBuf::from)
}

/// Builds both shared libraries (release) and writes `dp_plant.fmu` and `dp_controller.fmu`
/// into `out_dir`; returns their paths.
pub fn build_all(out_dir: &Path) -> Result<Vec<PathBuf>, String> {
    if std::env::consts::OS != "linux" || std::env::consts::ARCH != "x86_64" {
        return Err("the bundler writes x86_64-linux binaries only".into());
    }
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let status = Command::new(cargo)
        .current_dir(workspace_root())
        .args(["build", "--release", "--lib", "-p", PLANT.package, "-p", CONTROLLER.package])
        .status()
        .map_err(|e| format!("cargo build: {e}"))?;
    if !status.success() {
        return Err(format!("cargo build of the FMU libraries failed ({status})"));
    }
    std::fs::create_dir_all(out_dir).map_err(|e| format!("{}: {e}", out_dir.display()))?;
    let db = workspace_root().join(hil_harness::dp::DEFAULT_DB);
    let mut written = Vec::new();
    for spec in [&PLANT, &CONTROLLER] {
        let lib = target_dir().join("release").join(format!("lib{}.so", spec.model_identifier));
        let out = out_dir.join(format!("{}.fmu", spec.model_identifier));
        write_fmu(spec, &lib, &db, &out)?;
        written.push(out);
    }
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every Float64 variable has a unit, and the names the users look for are there
    /// with the unit they expect.
    #[test]
    fn every_float_has_its_unit() {
        for spec in [&PLANT, &CONTROLLER] {
            let md = model_description(spec).unwrap();
            let types = md.type_definitions.as_ref().unwrap();
            assert!(!types.type_definitions.is_empty());
            let xml = fmi::schema::serialize(&md, false).unwrap();
            assert!(xml.contains("canGetAndSetFMUState=\"false\""), "{xml}");
        }
        assert_eq!(unit_of("north_m").unwrap().1, "m");
        assert_eq!(unit_of("tau_n_nm").unwrap().1, "N.m");
        assert_eq!(unit_of("tau_x_n").unwrap().1, "N");
        assert_eq!(unit_of("yaw_rate_radps").unwrap().1, "rad/s");
        assert_eq!(unit_of("acc_x_mps2").unwrap().1, "m/s2");
        assert_eq!(unit_of("wind_mps").unwrap().1, "m/s");
        assert_eq!(unit_of("wave_heading_deg").unwrap().1, "deg");
        assert!(unit_of("seed").is_none());
    }
}
