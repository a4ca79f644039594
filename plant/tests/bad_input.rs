//! Bad input: truncated or malformed files give an error naming the file and line; NaN rejected.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use plant::hydro::wamit::{self, ImportOptions, WamitConstants};
use plant::{HydroDatabase, PlantError};
use std::path::{Path, PathBuf};

fn data(p: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data").join(p)
}

struct TmpDir(PathBuf);
impl TmpDir {
    fn new(tag: &str) -> Self {
        let d = std::env::temp_dir().join(format!("plant-bad-{tag}-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        TmpDir(d)
    }
}
impl Drop for TmpDir {
    fn drop(&mut self) {
        std::fs::remove_dir_all(&self.0).ok();
    }
}

/// Copy the tanker files into `dir`, letting `edit` change one of them.
fn tanker_copy(dir: &Path, ext: &str, edit: impl Fn(String) -> String) -> PathBuf {
    for e in ["1", "3", "hst", "frc"] {
        let text = std::fs::read_to_string(data(&format!("tanker/tanker.{e}"))).unwrap();
        let text = if e == ext { edit(text) } else { text };
        std::fs::write(dir.join(format!("tanker.{e}")), text).unwrap();
    }
    dir.join("tanker")
}

fn line_of(e: &PlantError) -> (String, Option<usize>) {
    match e {
        PlantError::Parse { at, .. } => (at.path.display().to_string(), at.line),
        other => panic!("expected a parse error, got {other}"),
    }
}

#[test]
fn malformed_number_names_file_and_line() {
    let t = TmpDir::new("num");
    let prefix = tanker_copy(&t.0, "1", |s| {
        let mut l: Vec<String> = s.lines().map(String::from).collect();
        l[99] = l[99].replace("E+0", "X+0");
        l.join("\n")
    });
    let e = wamit::import(&prefix, &ImportOptions::default()).unwrap_err();
    let (file, line) = line_of(&e);
    assert!(file.ends_with("tanker.1"), "{e}");
    assert_eq!(line, Some(100), "{e}");
    assert!(e.to_string().contains("tanker.1:100"), "{e}");
}

#[test]
fn nan_in_wamit_file_rejected() {
    let t = TmpDir::new("nan");
    let prefix = tanker_copy(&t.0, "3", |s| {
        let mut l: Vec<String> = s.lines().map(String::from).collect();
        let mut toks: Vec<String> = l[7].split_whitespace().map(String::from).collect();
        toks[5] = "NaN".into();
        l[7] = toks.join(" ");
        l.join("\n")
    });
    let e = wamit::import(&prefix, &ImportOptions::default()).unwrap_err();
    let (file, line) = line_of(&e);
    assert!(file.ends_with("tanker.3"));
    assert_eq!(line, Some(8), "{e}");
}

#[test]
fn truncated_line_and_truncated_file() {
    let t = TmpDir::new("trunc");
    // a line cut short
    let prefix = tanker_copy(&t.0, "hst", |s| {
        let mut l: Vec<String> = s.lines().map(String::from).collect();
        l[14] = "     3     3".into();
        l.join("\n")
    });
    let e = wamit::import(&prefix, &ImportOptions::default()).unwrap_err();
    assert_eq!(line_of(&e).1, Some(15), "{e}");
    assert!(e.to_string().contains("tanker.hst"));
    // a .frc cut in the middle of the inertia matrix
    let t2 = TmpDir::new("trunc2");
    let prefix = tanker_copy(&t2.0, "frc", |s| s.lines().take(8).collect::<Vec<_>>().join("\n"));
    let e = wamit::import(&prefix, &ImportOptions::default()).unwrap_err();
    assert!(e.to_string().contains("tanker.frc"), "{e}");
    assert!(e.to_string().contains("truncated"), "{e}");
    // an excitation file missing its last heading block
    let t3 = TmpDir::new("trunc3");
    let prefix = tanker_copy(&t3.0, "3", |s| {
        let l: Vec<&str> = s.lines().collect();
        l[..l.len() - 6].join("\n")
    });
    let e = wamit::import(&prefix, &ImportOptions::default()).unwrap_err();
    assert!(e.to_string().contains("tanker.3"), "{e}");
}

#[test]
fn missing_file_named() {
    let e =
        wamit::import(Path::new("/nonexistent/dir/boat"), &ImportOptions::default()).unwrap_err();
    assert!(e.to_string().contains("/nonexistent/dir/boat.frc"), "{e}");
}

#[test]
fn database_file_errors() {
    let db = wamit::import(
        &data("tanker/tanker"),
        &ImportOptions { constants: WamitConstants::default(), ..Default::default() },
    )
    .unwrap();
    let t = TmpDir::new("db");
    let good = serde_json::to_string_pretty(&db).unwrap();
    // truncated file
    let p = t.0.join("trunc.json");
    std::fs::write(&p, &good[..good.len() / 2]).unwrap();
    let e = HydroDatabase::load(&p).unwrap_err();
    let (file, line) = line_of(&e);
    assert!(file.ends_with("trunc.json"));
    assert!(line.unwrap() > 100, "{e}");
    // a null (what NaN becomes in JSON) in a table
    let mut v: serde_json::Value = serde_json::from_str(&good).unwrap();
    v["damping"][3][2][2] = serde_json::Value::Null;
    let p = t.0.join("nan.json");
    std::fs::write(&p, serde_json::to_string_pretty(&v).unwrap()).unwrap();
    let e = HydroDatabase::load(&p).unwrap_err();
    assert!(line_of(&e).1.is_some(), "{e}");
    // NaN in memory is rejected before saving
    let mut bad = db.clone();
    bad.added_mass[5][1][1] = f64::NAN;
    assert!(bad.save(&t.0.join("x.json")).is_err());
    // wrong version
    let mut v2: serde_json::Value = serde_json::from_str(&good).unwrap();
    v2["version"] = serde_json::json!(99);
    let p = t.0.join("ver.json");
    std::fs::write(&p, serde_json::to_string(&v2).unwrap()).unwrap();
    let e = HydroDatabase::load(&p).unwrap_err();
    assert!(e.to_string().contains("version 99"), "{e}");
}

#[test]
fn qtf_reader_fills_the_hermitian_half_and_scales() {
    let t = TmpDir::new("qtf");
    let p = t.0.join("x.12d");
    let mut s = String::new();
    for (p1, p2) in [(10.0, 10.0), (10.0, 8.0), (8.0, 8.0)] {
        for i in 1..=6 {
            s.push_str(&format!("{p1} {p2} 0.0 0.0 {i} 1.0 0.0 {} {}\n", i as f64, 0.5 * i as f64));
        }
    }
    std::fs::write(&p, &s).unwrap();
    let k = WamitConstants::default();
    let q = wamit::read_12d(&p, &k).unwrap();
    assert_eq!(q.omega_rad_s.len(), 2);
    assert!(q.omega_rad_s[0] < q.omega_rad_s[1]);
    // (8 s, 10 s) pair missing in the file: filled as the conjugate of (10 s, 8 s)
    let rg = 1025.0 * 9.80665;
    let v = q.values[0][0][1]; // ω(10 s) row, ω(8 s) column, as written
    let w = q.values[0][1][0];
    assert!((v[0][0] - rg).abs() < 1e-6 && (v[0][1] - 0.5 * rg).abs() < 1e-6, "{v:?}");
    assert!((w[0][0] - v[0][0]).abs() < 1e-6 && (w[0][1] + v[0][1]).abs() < 1e-6);
    // heave flips sign into z-down axes; moments carry one more length (ULEN = 1 here)
    assert!((v[2][0] + 3.0 * rg).abs() < 1e-6);
    // a truncated line names the file and line
    std::fs::write(&p, "10.0 10.0 0.0 0.0 1 1.0\n").unwrap();
    let e = wamit::read_12d(&p, &k).unwrap_err();
    assert!(e.to_string().contains("x.12d:1"), "{e}");
}
