//! The committed derived files are what their commands produce from the committed sources:
//! the plant database from the WAMIT files, and the firmware's built-in vessel model from the
//! database. `UPDATE_FIRMWARE_VESSEL=1` rewrites firmware/src/vessel.rs instead of checking it.

#[allow(dead_code)]
mod common;

use std::process::Command;

use common::root;

#[test]
fn committed_database_is_the_import_of_the_wamit_files() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("db.json");
    // Relative paths from the repository root, as the README's command: the database records them.
    let d = |f: &str| format!("data/tu-barge/{f}");
    let status = Command::new(env!("CARGO_BIN_EXE_hil"))
        .current_dir(root())
        .args(["hydro", "import-wamit", &d("tu_barge"), "--out"])
        .arg(&out)
        .args(["--name", "standby", "--loading"])
        .arg(format!("stern={},{}", d("tu_barge_stern.frc"), d("tu_barge_stern.8")))
        .args(["--depth", "58.4", "--ref-from-stern", "86.422", "--ref-description"])
        .arg("WAMIT origin of the T-U barge files: still-water plane, centre line, 86.422 m forward of the stern")
        .output()
        .unwrap();
    assert!(status.status.success(), "{}", String::from_utf8_lossy(&status.stderr));
    let fresh: serde_json::Value = serde_json::from_slice(&std::fs::read(&out).unwrap()).unwrap();
    let committed: serde_json::Value =
        serde_json::from_slice(&std::fs::read(root().join(hil_harness::dp::DEFAULT_DB)).unwrap())
            .unwrap();
    assert!(
        fresh == committed,
        "data/tu-barge/tu_barge.db.json is stale: re-run the import in data/tu-barge/README.md"
    );
}

#[test]
fn committed_tanker_database_is_the_import_of_the_mss_files() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("db.json");
    // The command of data/mss-tanker/README.md.
    let status = Command::new(env!("CARGO_BIN_EXE_hil"))
        .current_dir(root())
        .args(["hydro", "import-wamit", "plant/tests/data/tanker/tanker", "--out"])
        .arg(&out)
        .args(["--ref-from-stern", "123", "--ref-description"])
        .arg("WAMIT origin of the MSS tanker files: still-water plane, centre line, midships (Lpp/2 = 123 m forward of the aft perpendicular)")
        .output()
        .unwrap();
    assert!(status.status.success(), "{}", String::from_utf8_lossy(&status.stderr));
    let fresh: serde_json::Value = serde_json::from_slice(&std::fs::read(&out).unwrap()).unwrap();
    let committed: serde_json::Value = serde_json::from_slice(
        &std::fs::read(root().join("data/mss-tanker/tanker.db.json")).unwrap(),
    )
    .unwrap();
    assert!(
        fresh == committed,
        "data/mss-tanker/tanker.db.json is stale: re-run the import in data/mss-tanker/README.md"
    );
}

#[test]
fn firmware_vessel_model_is_generated_from_the_database() {
    let text = hil_harness::dp::firmware_cfg::vessel_rs(&root().join(hil_harness::dp::DEFAULT_DB))
        .unwrap();
    let path = root().join("firmware/src/vessel.rs");
    if std::env::var_os("UPDATE_FIRMWARE_VESSEL").is_some() {
        std::fs::write(&path, &text).unwrap();
    }
    let committed = std::fs::read_to_string(&path).unwrap();
    assert!(
        committed == text,
        "firmware/src/vessel.rs is stale: run UPDATE_FIRMWARE_VESSEL=1 cargo test -p hil-harness --test committed_data"
    );
}
