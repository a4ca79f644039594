//! `hil campaign` in shards (docs/CLUSTER.md): the shortened Table 6 campaign (10 runs of 700 s)
//! whole, and in 1, 3 and 7 shards run as separate processes with their index from `--shard` and
//! from each scheduler's variable, merged; the merge's refusals; a killed shard's rerun; bad
//! indices. The validation campaign, whose thruster study has dependent stages, is merged from
//! three concurrent shards in `dp_run.rs` beside its unsharded run. No test asserts a time.

#[allow(dead_code)]
mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::Duration;

use common::{finish_within, root, watched};

const CAMPAIGN: [&str; 6] = ["campaign", "--preset", "table6", "--duration", "700", "--jobs"];

/// `hil campaign --preset table6 --duration 700 --jobs 2 --out OUT EXTRA`, with `env` set and
/// every shard-index variable not in it removed.
fn campaign(out: &Path, extra: &[&str], env: &[(&str, &str)]) -> Output {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_hil"));
    cmd.current_dir(root()).args(CAMPAIGN).arg("2").arg("--out").arg(out).args(extra);
    for var in ["SLURM_ARRAY_TASK_ID", "JOB_COMPLETION_INDEX", "HQ_TASK_ID"] {
        cmd.env_remove(var);
    }
    cmd.envs(env.iter().copied());
    let child = cmd.stdin(Stdio::null()).stdout(Stdio::piped()).stderr(Stdio::piped()).spawn();
    // A hang guard of a campaign, not a timing (dp_run.rs's campaigns have the same).
    let what = format!("campaign {} {extra:?} {env:?}", out.display());
    finish_within(child.unwrap(), &what, Duration::from_secs(900))
}

fn text(o: &Output) -> String {
    format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr))
}

fn succeeded(o: &Output) -> String {
    assert!(o.status.success(), "{}", text(o));
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// `summary.csv` without its last column, the wall time of each run.
fn without_wall_time(csv: &str) -> String {
    csv.lines().map(|l| l.rsplit_once(',').map_or(l, |p| p.0)).collect::<Vec<_>>().join("\n")
}

/// The PNG files directly in `dir`, sorted.
fn figures(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "png"))
        .collect();
    v.sort();
    v
}

fn merge(out: &Path, dirs: &[PathBuf]) -> Output {
    let mut args = vec!["--merge"];
    args.extend(dirs.iter().map(|d| d.to_str().unwrap()));
    campaign(out, &args, &[])
}

fn shard_dirs(root: &Path, n: usize) -> Vec<PathBuf> {
    (0..n).map(|m| root.join(format!("shard-{m}-of-{n}"))).collect()
}

/// The case names of a campaign directory's runs.
fn cases(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir.join("runs"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| dir.join("runs").join(n).join("case.json").exists())
        .collect();
    v.sort();
    v
}

#[test]
fn shards_merge_to_the_unsharded_campaign_and_refuse_gaps() {
    let d = tempfile::tempdir().unwrap();
    let whole = d.path().join("whole");
    succeeded(&campaign(&whole, &[], &[]));
    let csv = std::fs::read_to_string(whole.join("summary.csv")).unwrap();
    assert_eq!(csv.lines().count(), 11, "{csv}");

    // Merging the unsharded run's own records gives its summary.csv byte for byte, the wall
    // times it measured included.
    let again = d.path().join("again");
    succeeded(&merge(&again, std::slice::from_ref(&whole)));
    assert_eq!(std::fs::read_to_string(again.join("summary.csv")).unwrap(), csv);

    // 1, 3 and 7 shards, each a separate process, the index from --shard or a scheduler's
    // variable; every case in exactly one shard.
    let how: [(usize, &str); 3] = [(1, "HQ_TASK_ID"), (3, "SLURM_ARRAY_TASK_ID"), (7, "")];
    for (n, var) in how {
        let root = d.path().join(format!("in{n}"));
        for m in 0..n {
            let (count, index) = (n.to_string(), m.to_string());
            let o = if var.is_empty() {
                campaign(&root, &["--shard", &format!("{m}/{n}")], &[])
            } else {
                campaign(&root, &["--shards", &count], &[(var, &index)])
            };
            let said = succeeded(&o);
            let from = if var.is_empty() { "--shard" } else { var };
            assert!(said.contains(&format!("shard {m}/{n} (index from {from})")), "{said}");
        }
        let dirs = shard_dirs(&root, n);
        let mut all: Vec<String> = dirs.iter().flat_map(|s| cases(s)).collect();
        let per: Vec<usize> = dirs.iter().map(|s| cases(s).len()).collect();
        assert!(per.iter().max().unwrap() - per.iter().min().unwrap() <= 1, "{n}: {per:?}");
        all.sort();
        assert_eq!(all, cases(&whole), "{n} shards");
        let said = succeeded(&merge(&root, &dirs));
        assert!(said.contains("10 runs"), "{said}");
        let merged = std::fs::read_to_string(root.join("summary.csv")).unwrap();
        assert_eq!(without_wall_time(&merged), without_wall_time(&csv), "{n} shards");
        let (ours, theirs) = (figures(&root), figures(&whole));
        assert_eq!(ours.len(), 6, "{ours:?}");
        for (a, b) in ours.iter().zip(&theirs) {
            assert_eq!(a.file_name(), b.file_name());
            assert!(std::fs::read(a).unwrap() == std::fs::read(b).unwrap(), "{n}: {a:?}");
        }
    }

    // A killed shard: one finished case lost; the rerun runs that one and only that one.
    let in3 = d.path().join("in3");
    let dirs = shard_dirs(&in3, 3);
    let lost = cases(&dirs[1])[0].clone();
    let kept = dirs[1].join("runs").join(&cases(&dirs[1])[1]).join("case.json");
    let kept_at = std::fs::metadata(&kept).unwrap().modified().unwrap();
    std::fs::remove_file(dirs[1].join("runs").join(&lost).join("case.json")).unwrap();

    // The merge refuses the gap, naming the case.
    let o = merge(&d.path().join("gap"), &dirs);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains(&lost) && text(&o).contains("missing"), "{}", text(&o));

    let said = succeeded(&campaign(&in3, &["--shard", "1/3"], &[]));
    let done = cases(&dirs[1]).len() - 1;
    assert!(said.contains(&format!("1 cases run, {done} already finished")), "{said}");
    assert_eq!(std::fs::metadata(&kept).unwrap().modified().unwrap(), kept_at, "rerun");
    succeeded(&merge(&d.path().join("healed"), &dirs));

    // A case in two shard directories is refused, naming it and both places.
    let twice = cases(&dirs[0])[0].clone();
    let copy = dirs[2].join("runs").join(&twice);
    std::fs::create_dir_all(&copy).unwrap();
    std::fs::copy(dirs[0].join("runs").join(&twice).join("case.json"), copy.join("case.json"))
        .unwrap();
    let o = merge(&d.path().join("dup"), &dirs);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let t = text(&o);
    assert!(
        t.contains(&twice) && t.contains("more than once") && t.contains("shard-2-of-3"),
        "{t}"
    );
    assert!(!d.path().join("dup/summary.csv").exists(), "a refused merge writes nothing");
    std::fs::remove_dir_all(&copy).unwrap();

    // Records of another scenario (another --duration) are refused by the merge.
    let mut other = Command::new(env!("CARGO_BIN_EXE_hil"));
    other.current_dir(root()).args(["campaign", "--preset", "table6", "--duration", "650"]);
    other.arg("--out").arg(d.path().join("other")).arg("--merge").arg(&whole);
    let o = watched(other, "merge with another duration");
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("another scenario"), "{}", text(&o));

    // A record written by another build of hil is refused by the merge and run again by a shard.
    let rec = dirs[0].join("runs").join(&cases(&dirs[0])[0]).join("case.json");
    let json = std::fs::read_to_string(&rec).unwrap();
    let at = json.find("\"build\":\"").unwrap() + "\"build\":\"".len();
    std::fs::write(&rec, format!("{}x{}", &json[..at], &json[at + 1..])).unwrap();
    let o = merge(&d.path().join("other-build"), &dirs);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("another build"), "{}", text(&o));
    let said = succeeded(&campaign(&in3, &["--shard", "0/3"], &[]));
    assert!(said.contains(": 1 cases run,"), "{said}");
}

#[test]
fn bad_shard_indices_are_refused_naming_value_and_source() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("bad");
    // (arguments, environment, what the refusal names)
    type Bad<'a> = (&'a [&'a str], &'a [(&'a str, &'a str)], &'a str);
    let cases: [Bad; 8] = [
        (&["--shard", "0/0"], &[], "--shard 0/0"),
        (&["--shard", "4/3"], &[], "--shard 4/3"),
        (&["--shard", "3/3"], &[], "--shard 3/3"),
        (&["--shards", "3"], &[("SLURM_ARRAY_TASK_ID", "3")], "SLURM_ARRAY_TASK_ID=3"),
        (&["--shards", "3"], &[("SLURM_ARRAY_TASK_ID", "one")], "SLURM_ARRAY_TASK_ID=one"),
        (&["--shards", "8"], &[("JOB_COMPLETION_INDEX", "-1")], "JOB_COMPLETION_INDEX=-1"),
        (&["--shards", "2"], &[("HQ_TASK_ID", "2")], "HQ_TASK_ID=2"),
        (&["--shards", "3"], &[], "no shard index"),
    ];
    for (args, env, says) in cases {
        let o = campaign(&out, args, env);
        assert_eq!(o.status.code(), Some(2), "{args:?} {env:?}: {}", text(&o));
        assert!(text(&o).contains(says), "{args:?} {env:?}: {}", text(&o));
    }
    let o = campaign(&out, &["--shards", "0"], &[("HQ_TASK_ID", "0")]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("--shards 0"), "{}", text(&o));
    assert!(!out.exists(), "nothing written");
}

/// `hil campaign --preset wcf`, short: one heading, one seed, 1000 s runs with the group lost at
/// 400 s (12 runs: two laws × three groups × inside and outside the post-failure envelope). Each
/// row of `wcf.csv` is judged by the rule results.md states, the pass counts of results.md are
/// those of the CSV, and outside the envelope (120 % of the group's static limiting wind) the
/// consequence analysis warns before the failure, with a predicted utilisation above 1.
#[test]
fn the_wcf_study_judges_every_run_and_warns_outside_the_envelope() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("wcf");
    let args = ["campaign", "--preset", "wcf", "--headings", "90", "--seeds", "1"];
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_hil"));
    cmd.current_dir(root()).args(args).args(["--duration", "1000", "--jobs", "2", "--out"]);
    let child = cmd.arg(&out).stdin(Stdio::null()).stdout(Stdio::piped()).stderr(Stdio::piped());
    succeeded(&finish_within(child.spawn().unwrap(), "wcf campaign", Duration::from_secs(900)));
    let csv = std::fs::read_to_string(out.join("wcf.csv")).unwrap();
    let head: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let col = |name: &str| head.iter().position(|h| *h == name).unwrap();
    let rows: Vec<Vec<&str>> = csv.lines().skip(1).map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 12, "{csv}");
    let mut passes = std::collections::BTreeMap::new();
    for r in &rows {
        let num = |name: &str| r[col(name)].parse::<f64>().unwrap();
        let alarm_before = !r[col("consequence_before_s")].is_empty();
        // The intact offset before the failure, from the record: a real value, not a default.
        let before = num("max_offset_before_m");
        assert!(before.is_finite() && before > 0.0, "{r:?}");
        let pass = match r[col("envelope")] {
            "Inside" => {
                num("max_offset_m") < 5.0
                    && num("max_heading_error_deg") < 3.0
                    && r[col("diverged")] == "false"
                    && !alarm_before
            }
            "Outside" => {
                assert!(alarm_before, "no warning before the failure outside the envelope: {r:?}");
                assert!(num("predicted_utilisation") > 1.0, "{r:?}");
                true
            }
            other => panic!("envelope {other}"),
        };
        assert_eq!(r[col("pass")], pass.to_string(), "{r:?}");
        *passes.entry((r[col("law")], r[col("envelope")])).or_insert(0) += usize::from(pass);
    }
    let md = std::fs::read_to_string(out.join("results.md")).unwrap();
    for law in ["pid", "obrc"] {
        let (a, b) = (passes[&(law, "Inside")], passes[&(law, "Outside")]);
        let line = format!("(a) inside: {a} of 3 runs pass; (b) outside: {b} of 3 runs raise");
        let section = md.split("\n## ").find(|s| s.starts_with(&law.to_uppercase())).unwrap();
        assert!(section.contains(&line), "{law}: `{line}` not in its section:\n{md}");
    }
    for f in ["summary.csv", "wcf.json", "wcf_footprint_pid.png", "wcf_footprint_obrc.png"] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
}
