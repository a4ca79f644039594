//! docs/SCENARIO.md against the code: its scenario schema parses with every key, each preset's
//! example file resolves to exactly that preset, every example under `examples/scenarios` runs,
//! every fault kind of its table parses with the arguments and the default the table gives, and
//! its vessel schema parses.

// Test helpers outside #[test] functions may unwrap and panic too.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::path::PathBuf;

use hil_harness::dp::faults::FaultSpec;
use hil_harness::dp::scenario::file::ScenarioFile;
use hil_harness::dp::scenario::{Preset, Scenario};
use hil_harness::dp::vessel::Vessel;

#[allow(dead_code)]
mod common;
use common::{ok, root, summary};

fn doc() -> String {
    std::fs::read_to_string(root().join("docs/SCENARIO.md")).unwrap()
}

/// The fenced blocks of `lang` in `text`, in order.
fn blocks(text: &str, lang: &str) -> Vec<String> {
    let fence = format!("```{lang}\n");
    let mut out = Vec::new();
    let mut rest = text;
    while let Some(start) = rest.find(&fence) {
        let body = &rest[start + fence.len()..];
        let end = body.find("```").unwrap();
        out.push(body[..end].to_string());
        rest = &body[end..];
    }
    out
}

fn examples() -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(root().join("examples/scenarios"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    files
}

#[test]
fn the_scenario_schema_parses_with_every_key() {
    let toml_blocks = blocks(&doc(), "toml");
    let schema = &toml_blocks[0];
    let file: ScenarioFile = toml::from_str(schema).unwrap_or_else(|e| panic!("{e}"));
    // Every table of the file is in the schema (an Option left None is a key not shown).
    assert!(file.preset.is_some() && file.vessel.is_some() && file.faults.is_some());
    for (table, present) in [
        ("environment", file.environment.is_some()),
        ("timing", file.timing.is_some()),
        ("link", file.link.as_ref().is_some_and(|l| l.sensor.is_some())),
        ("sensors", file.sensors.is_some()),
        ("path", file.path.is_some()),
        ("obrc", file.obrc.is_some()),
        ("measurement_point", file.measurement_point.is_some()),
    ] {
        assert!(present, "[{table}] missing from the schema in docs/SCENARIO.md");
    }
    assert!(file.timing.as_ref().is_some_and(|t| t.controller_phase_ms.is_some()));
    let e = file.environment.unwrap();
    assert!(e.gamma.is_some() && e.wind_gust_components.is_some() && e.wave_components.is_some());
}

#[test]
fn the_preset_examples_are_the_presets() {
    for (name, preset) in [
        ("standby", Preset::Standby),
        ("entry-bow", Preset::EntryBow),
        ("entry-stern", Preset::EntryStern),
    ] {
        let path = root().join(format!("examples/scenarios/{name}.toml"));
        let resolved = Scenario::resolve(Some(&path), &ScenarioFile::default())
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        assert_eq!(resolved, Scenario::preset(preset), "{name}.toml is not the preset");
    }
}

#[test]
fn every_example_is_documented_and_runs() {
    let text = doc();
    let d = tempfile::tempdir().unwrap();
    let files = examples();
    assert!(files.len() >= 5, "{files:?}");
    for f in files {
        let name = f.file_name().unwrap().to_str().unwrap().to_string();
        assert!(text.contains(&format!("| `{name}` |")), "{name} is not in docs/SCENARIO.md");
        let out = d.path().join(&name);
        let rel = format!("examples/scenarios/{name}");
        ok(&["run", "--scenario", &rel, "--no-plots", "--out", out.to_str().unwrap()]);
        let s = summary(&out);
        assert_eq!(s["completed"], true, "{name}");
        let resolved = Scenario::resolve(Some(&f), &ScenarioFile::default()).unwrap();
        assert_eq!(s["duration_s"], resolved.duration_s, "{name}");
        assert_eq!(s["faults"].as_array().unwrap().len(), resolved.faults.len(), "{name}");
    }
}

/// An argument list of a fault kind, from the table's "arguments" column.
fn arguments(column: &str) -> &'static str {
    match column {
        "thrusters" => ":1+2",
        "thrusters, capacity fraction" => ":4:0.5",
        "metres[, direction deg]" => ":5:45",
        "m/s[, direction deg]" => ":0.01",
        "—" => "",
        other => panic!("docs/SCENARIO.md: fault arguments `{other}` not known to this test"),
    }
}

#[test]
fn every_fault_kind_in_the_table_parses_as_documented() {
    let text = doc();
    let rows: Vec<Vec<&str>> = text
        .lines()
        .filter(|l| l.starts_with("| `"))
        .map(|l| l.trim_matches('|').split('|').map(str::trim).collect())
        .filter(|cols: &Vec<&str>| cols.len() == 4 && matches!(cols[2], "told" | "silent"))
        .collect();
    assert!(rows.len() >= 11, "the fault table has {} rows", rows.len());
    for cols in rows {
        let kind = cols[0].trim_matches('`');
        let spec = format!("{kind}{}@100-200", arguments(cols[1]));
        let f: FaultSpec = spec.parse().unwrap_or_else(|e| panic!("{spec}: {e}"));
        assert_eq!(f.told, cols[2] == "told", "{spec}: the table says {}", cols[2]);
        let other = if f.told { "silent" } else { "told" };
        let flipped = format!("{spec}/{other}");
        match flipped.parse::<FaultSpec>() {
            Ok(g) => assert_eq!(g.told, !f.told, "{flipped}"),
            // Only the thruster kinds can be told.
            Err(e) => assert!(!kind.starts_with("thruster-") && other == "told", "{flipped}: {e}"),
        }
    }
    assert!("no-such-fault@100".parse::<FaultSpec>().is_err());
    let examples = text.lines().skip_while(|l| !l.starts_with("Examples:")).take(3);
    let mut n = 0;
    for line in examples {
        for spec in line.split('`').skip(1).step_by(2) {
            spec.parse::<FaultSpec>().unwrap_or_else(|e| panic!("example {spec}: {e}"));
            n += 1;
        }
    }
    assert!(n >= 7, "{n} fault examples");
}

#[test]
fn the_vessel_schema_parses() {
    let toml_blocks = blocks(&doc(), "toml");
    let v = Vessel::parse(&toml_blocks[1], &root().join("vessels/schema.toml"))
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(v.name, "T-U barge");
    assert_eq!(v.groups.len(), 1);
    // Every optional key is shown (a default left is a key not documented).
    assert!(v.loading.entry_bow.is_some() && v.loading.entry_stern.is_some());
    assert_eq!(v.wind_areas.len(), 1);
    assert_eq!(v.wind_areas[0].x_from_stern_m_by_loading.len(), 1);
    assert_eq!(v.current_area.cy, 0.85);
    assert_eq!(v.dimensions.waterline.len(), 4);
    assert_eq!(v.thrusters[0].azimuth_range_deg, Some([-150.0, 150.0]));
    assert_eq!(v.damping.slot_heave_fraction_critical, 0.05);
    let o = v.loading_override["standby"];
    assert_eq!((o.vcg_above_swl_m, o.roll_radius_of_gyration_m), (Some(0.0), Some(18.5)));
}

/// The MSS tanker's vessel file runs standby from the committed data with its own thrusters,
/// wind and current areas: the summary names it, the layout has its four thrusters, and the
/// mean wind and current loads of a beam environment (uniform wind profile, τ applied directly
/// so that it holds) are the closed forms `½ ρ C A U²` of the file's areas, which the T-U
/// barge's areas miss by 3 % (wind, 2634 m² at C = 1 against 3026 m² at 0.9) and 20 % (current).
/// The entry presets are refused for it.
#[test]
fn the_mss_tanker_runs_standby_with_its_own_layout_and_areas() {
    let d = tempfile::tempdir().unwrap();
    let (paper, thr) = (d.path().join("paper"), d.path().join("thr"));
    let base = ["run", "--vessel", "vessels/mss-tanker.toml", "--no-plots", "--duration", "900"];
    let paper_args =
        ["--hs", "0", "--wind-profile-exponent", "0", "--out", paper.to_str().unwrap()];
    ok(&[&base[..], &paper_args].concat());
    let s = summary(&paper);
    assert_eq!(s["completed"], true);
    assert_eq!(s["vessel"]["name"], "MSS tanker");
    assert_eq!(s["scenario"]["vessel"]["thruster"].as_array().unwrap().len(), 4);
    assert_eq!(s["verdict"]["pass"], true, "{}", s["verdict"]);
    // Beam from starboard: the loads go to port (−y in the body frame); 15 m/s wind, 1 m/s current.
    let q_air = 0.5 * 1.226 * 15.0f64.powi(2);
    let wind_y = q_air * 0.9 * (246.0 * 11.0 + 20.0 * 16.0);
    let current_y = 0.5 * 1025.0 * 0.6 * 246.0 * 10.0;
    for (load, expected) in [("wind", wind_y), ("current", current_y)] {
        let got = -s["mean_loads"][load][1].as_f64().unwrap();
        assert!((got / expected - 1.0).abs() < 1e-3, "{load}: {got} N, closed form {expected} N");
    }
    // On its thrusters, head to the weather (the DP tanker's heading), it holds position.
    let thr_args = ["--actuation", "thrusters", "--controller", "pid", "--heading", "180"];
    ok(&[&base[..], &thr_args, &["--out", thr.to_str().unwrap()]].concat());
    let s = summary(&thr);
    assert!(s["max_offset_m"].as_f64().unwrap() < 5.0, "{}", s["max_offset_m"]);
    let head = std::fs::read_to_string(thr.join("timeseries.csv")).unwrap();
    let head = head.lines().next().unwrap();
    assert!(head.contains("t4_thrust_n") && !head.contains("t5_"), "{head}");
    let o = common::hil(&[&base[..], &["--preset", "entry-bow"]].concat());
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("no loading condition"));
}
