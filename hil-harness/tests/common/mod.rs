//! What the end-to-end tests of `hil` share: the repository root, running the binary from it,
//! and reading what a run wrote. Each test binary uses a part of it.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

/// How long any one `hil` child may run before a test kills it and fails: nothing a test starts
/// may hang the suite.
pub const WATCHDOG: Duration = Duration::from_secs(120);

/// The repository root (the README's commands run from there).
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// Runs `hil ARGS` from the repository root, under the [`WATCHDOG`].
pub fn hil(args: &[&str]) -> Output {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_hil"));
    cmd.current_dir(root()).args(args);
    watched(cmd, &args.join(" "))
}

/// Starts `hil ARGS` from the repository root in the background (stdin closed, output
/// captured); wait for it with [`finish`].
pub fn spawn(args: &[&str]) -> Child {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_hil"));
    cmd.current_dir(root()).args(args);
    cmd.stdin(Stdio::null()).stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().unwrap()
}

/// Runs `cmd` (stdin closed, output captured) under the [`WATCHDOG`]; `what` names it in the
/// failure.
pub fn watched(mut cmd: Command, what: &str) -> Output {
    let child = cmd.stdin(Stdio::null()).stdout(Stdio::piped()).stderr(Stdio::piped());
    finish(child.spawn().unwrap(), what)
}

/// Waits for `child` under the [`WATCHDOG`] and returns its output; kills it and fails naming
/// `what` when it runs too long.
pub fn finish(child: Child, what: &str) -> Output {
    finish_within(child, what, WATCHDOG)
}

/// [`finish`] with a watchdog of `limit`, for the few commands that run whole campaigns: a hang
/// guard, not a timing (their run time on a loaded 2-core machine is minutes).
pub fn finish_within(mut child: Child, what: &str, limit: Duration) -> Output {
    let start = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > limit {
            child.kill().unwrap();
            panic!("watchdog: `hil {what}` still running after {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    child.wait_with_output().unwrap()
}

/// Runs `hil ARGS`, asserts that it succeeded (printing its output if not) and returns its
/// standard output.
pub fn ok(args: &[&str]) -> String {
    let o = hil(args);
    assert!(
        o.status.success(),
        "hil {args:?}: {}\n{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// The `summary.json` a run wrote into `dir`.
pub fn summary(dir: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(dir.join("summary.json")).unwrap()).unwrap()
}

/// Writes `log` to `path` as `hil` writes a log, with `meta` as its description: a log altered
/// on purpose that is not damaged (every record checksum right), to test what replay says of
/// its content.
pub fn rewrite_log(log: &hil_harness::link::record::Log, meta: Option<&str>, path: &Path) {
    let mut r = hil_harness::link::record::create_file(path, meta).unwrap();
    for x in &log.records {
        r.record(x.tick_us, x.kind, &x.frame).unwrap();
    }
    r.finish().unwrap();
}
