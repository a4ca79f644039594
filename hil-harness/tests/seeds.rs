//! `hil campaign --seeds N` for the paper's tables: each seed's campaign in `OUT/seed-S/`, their
//! rows in `OUT/per_seed.csv`, and `OUT/summary.csv` whose mean, standard deviation and
//! most-probable maximum of each case are those of its per-seed rows (the shortened Table 6,
//! 10 cases of 30 s, 3 seeds).

#[allow(dead_code)]
mod common;

use std::collections::BTreeMap;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::Duration;

use common::{finish_within, root};

/// The rows of a CSV file as maps from column to cell (no cell of these files holds a comma: the
/// quoted columns hold triples and lists joined by spaces and semicolons).
fn rows(path: &Path) -> Vec<BTreeMap<String, String>> {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut lines = text.lines();
    let head: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    lines
        .map(|l| {
            let cells: Vec<String> = l.split(',').map(String::from).collect();
            assert_eq!(cells.len(), head.len(), "{l}");
            head.iter().cloned().zip(cells).collect()
        })
        .collect()
}

#[test]
fn the_seeded_summary_is_the_spread_of_the_per_seed_rows() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("t6");
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_hil"));
    cmd.current_dir(root())
        .args(["campaign", "--preset", "table6", "--duration", "30", "--jobs", "2"])
        .args(["--seed", "4", "--seeds", "3", "--out"])
        .arg(&out);
    let child = cmd.stdin(Stdio::null()).stdout(Stdio::piped()).stderr(Stdio::piped()).spawn();
    // A hang guard, not a timing.
    let o = finish_within(child.unwrap(), "seeded table6", Duration::from_secs(900));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let per_seed: Vec<Vec<BTreeMap<String, String>>> =
        [4, 5, 6].iter().map(|s| rows(&out.join(format!("seed-{s}/summary.csv")))).collect();
    for (k, r) in per_seed.iter().enumerate() {
        assert_eq!(r.len(), 10, "seed {}", 4 + k);
        assert!(r.iter().all(|row| row["seed"] == (4 + k).to_string()));
    }
    let all = rows(&out.join("per_seed.csv"));
    assert_eq!(all.len(), 30);
    let agg = rows(&out.join("summary.csv"));
    assert_eq!(agg.len(), 10);
    let num = |s: &str| s.parse::<f64>().unwrap_or_else(|e| panic!("{s:?}: {e}"));
    let mut differs = false;
    let mut checked = 0;
    for (i, case) in agg.iter().enumerate() {
        assert_eq!(case["seeds"], "3");
        assert_eq!(case["diverged_seeds"], "0");
        assert_eq!(case["run"], per_seed[0][i]["run"]);
        for (col, mean) in case.iter().filter(|(c, _)| c.ends_with("_mean")) {
            let name = col.trim_end_matches("_mean");
            // Columns of the per-seed CSV only (`samples` is in the aggregate alone).
            let Some(cells) = per_seed.iter().map(|r| r[i].get(name)).collect::<Option<Vec<_>>>()
            else {
                continue;
            };
            if cells.iter().any(|c| c.is_empty()) {
                assert!(mean.is_empty(), "{name}: a mean of rows with an empty cell");
                continue;
            }
            let v: Vec<f64> = cells.iter().map(|c| num(c)).collect();
            differs |= v[0] != v[1] || v[1] != v[2];
            let m = v.iter().sum::<f64>() / 3.0;
            let sd = (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / 2.0).sqrt();
            // The per-seed rows carry 5 decimals, the aggregate 6: their rounding, no more.
            let tol = 1e-5 * m.abs().max(1.0);
            assert!(
                (num(mean) - m).abs() <= tol,
                "{} {name}: mean {mean} against {m}",
                case["run"]
            );
            let std = num(&case[&format!("{name}_std")]);
            assert!(
                (std - sd).abs() <= 2.0 * tol,
                "{} {name}: std {std} against {sd}",
                case["run"]
            );
            if let Some(mpm) = case.get(&format!("{name}_mpm")) {
                // Gumbel by moments: m − γ √6/π s.
                let want = m - 0.577_215_664_901_532_9 * 6f64.sqrt() / std::f64::consts::PI * sd;
                assert!((num(mpm) - want).abs() <= 3.0 * tol, "{name}: MPM {mpm} against {want}");
            }
            checked += 1;
        }
    }
    assert!(checked > 200, "only {checked} statistics compared");
    assert!(differs, "the three seeds gave the same statistics");
}
