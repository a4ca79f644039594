//! Records what git says of the source tree `hil` is built from (`HIL_GIT_DESCRIBE`, read by
//! `results::provenance`). Rerun when a commit is made or a source file of the workspace's
//! crates changes, so that `-dirty` follows the tree; outside a git checkout it is `unknown`.

use std::process::Command;

fn git(args: &[&str]) -> Option<String> {
    let out = Command::new("git").args(args).output().ok()?;
    out.status.success().then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())
}

fn main() {
    let describe = git(&["describe", "--always", "--dirty", "--abbrev=12"])
        .filter(|d| !d.is_empty())
        .unwrap_or_else(|| "unknown".to_string());
    println!("cargo:rustc-env=HIL_GIT_DESCRIBE={describe}");
    for name in ["HEAD", "index"] {
        if let Some(path) = git(&["rev-parse", "--git-path", name]) {
            println!("cargo:rerun-if-changed={path}");
        }
    }
    if let Some(reference) = git(&["symbolic-ref", "-q", "HEAD"])
        && let Some(path) = git(&["rev-parse", "--git-path", &reference])
    {
        println!("cargo:rerun-if-changed={path}");
    }
    for dir in ["src", "../controller/src", "../plant/src", "../protocol/src", "../vessels"] {
        println!("cargo:rerun-if-changed={dir}");
    }
}
