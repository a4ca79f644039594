//! The committed derived files are what their commands produce from the committed sources:
//! the plant database from the WAMIT files, and the firmware's built-in vessel model from the
//! database. `UPDATE_FIRMWARE_VESSEL=1` rewrites firmware/src/vessel.rs instead of checking it.
//! And the validation report is its CSVs, rewritten by the command that wrote it.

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

/// One line of a `summary.csv`: cells split at commas outside double quotes.
fn csv_cells(line: &str) -> Vec<String> {
    let (mut cells, mut cell, mut quoted) = (Vec::new(), String::new(), false);
    for ch in line.chars() {
        match ch {
            '"' => quoted = !quoted,
            ',' if !quoted => cells.push(std::mem::take(&mut cell)),
            c => cell.push(c),
        }
    }
    cells.push(cell);
    cells
}

/// The rows of a committed CSV, each a map from its header's names to its cells.
fn csv_rows(rel: &str) -> Vec<std::collections::HashMap<String, String>> {
    let text = std::fs::read_to_string(root().join(rel)).unwrap();
    let mut lines = text.lines();
    let head = csv_cells(lines.next().unwrap());
    lines.map(|l| head.iter().cloned().zip(csv_cells(l)).collect()).collect()
}

/// The data rows of the markdown table that follows the line starting with `heading` in `md`.
fn md_rows<'a>(md: &'a str, heading: &str) -> Vec<Vec<&'a str>> {
    let start = md.find(heading).unwrap_or_else(|| panic!("no `{heading}` in results.md"));
    md[start..]
        .lines()
        .skip_while(|l| !l.starts_with('|'))
        .take_while(|l| l.starts_with('|'))
        .skip(2)
        .map(|l| l.trim_matches('|').split('|').map(str::trim).collect())
        .collect()
}

/// docs/validation/results.md says what the CSVs committed beside it hold: every cell of its
/// table over the seeds is the spread `summary.csv`'s mean ± standard deviation (and MPM) at the
/// digits printed, every "k of N" the per-seed rows with a topside exceedance, and seed 1's
/// Table 4 and 6 rows carry `seed-1/summary.csv`'s offsets and heading errors. Both are the
/// output of one command (docs/VALIDATION.md); a report edited or regenerated apart from its
/// data fails here.
#[test]
fn the_committed_validation_report_agrees_with_its_csvs() {
    let md = std::fs::read_to_string(root().join("docs/validation/results.md")).unwrap();
    let spread: Vec<_> = ["table4", "table6"]
        .iter()
        .flat_map(|t| csv_rows(&format!("docs/validation/{t}/summary.csv")))
        .collect();
    let per_seed: Vec<_> = ["table4", "table6"]
        .iter()
        .flat_map(|t| csv_rows(&format!("docs/validation/{t}/per_seed.csv")))
        .collect();
    let num = |row: &std::collections::HashMap<String, String>, col: &str| -> f64 {
        row[col].parse().unwrap_or_else(|_| panic!("{}: {col} = {:?}", row["run"], row[col]))
    };
    // The spread is computed here from the per-seed cells, as the report computes it; rounding
    // summary.csv's six-decimal cells again could move a last digit.
    let spread_of = |run: &str, col: &str| -> (f64, f64) {
        let v: Vec<f64> =
            per_seed.iter().filter(|x| x["run"] == run).map(|x| num(x, col)).collect();
        let n = v.len() as f64;
        let mean = v.iter().sum::<f64>() / n;
        let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
        (mean, var.sqrt())
    };
    let pm = |row: &std::collections::HashMap<String, String>, col: &str, d: usize| {
        let (mean, sd) = spread_of(&row["run"], col);
        for (stat, value) in [("mean", mean), ("std", sd)] {
            let written = num(row, &format!("{col}_{stat}"));
            assert!(
                (written - value).abs() <= 5e-7,
                "{}: {col}_{stat} {written} vs {value}",
                row["run"]
            );
        }
        format!("{mean:.d$} ± {sd:.d$}")
    };
    let rows = md_rows(&md, "## Over ");
    assert!(rows.len() >= 45, "{} rows over the seeds", rows.len());
    for r in &rows {
        let (run, cells) = (r[0], r);
        let row = spread.iter().find(|x| x["run"] == run).unwrap_or_else(|| panic!("{run}"));
        let topside = [
            pm(row, "max_point_surge_acc_ms2", 3),
            pm(row, "max_point_sway_acc_ms2", 3),
            pm(row, "max_point_heave_acc_ms2", 3),
        ]
        .join(" / ");
        let want = [
            pm(row, "max_offset_m", 3),
            format!("{:.3}", num(row, "max_offset_m_mpm")),
            pm(row, "max_heading_error_deg", 3),
            topside,
            pm(row, "max_roll_deg", 2),
            pm(row, "max_pitch_deg", 2),
        ];
        assert_eq!(&cells[2..8], &want.iter().map(String::as_str).collect::<Vec<_>>()[..], "{run}");
        let seeds: Vec<_> = per_seed.iter().filter(|x| x["run"] == run).collect();
        let over = seeds.iter().filter(|x| !x["exceedances"].is_empty()).count();
        assert_eq!(seeds.len().to_string(), row["seeds"], "{run}");
        assert_eq!(cells[8], format!("{over} of {}", seeds.len()), "{run}");
    }
    for (table, heading, first_stat) in [("table4", "## Table 4", 3), ("table6", "## Table 6", 2)] {
        let seed1 = csv_rows(&format!("docs/validation/{table}/seed-1/summary.csv"));
        let rows = md_rows(&md, heading);
        assert_eq!(rows.len(), seed1.len(), "{table}: the rows of seed 1");
        for r in rows {
            let row = seed1.iter().find(|x| x["run"] == r[0]).unwrap_or_else(|| panic!("{}", r[0]));
            let f3 = |col: &str| format!("{:.3}", num(row, col));
            assert_eq!(r[first_stat], f3("max_offset_m"), "{}", r[0]);
            assert_eq!(r[first_stat + 1], f3("rms_offset_m"), "{}", r[0]);
        }
    }
}

/// docs/validation/results.md and docs/validation/sensitivity/results.md are, byte for byte,
/// what `hil campaign --preset validation|sensitivity --seeds 5 --report-only` writes from the
/// per-seed CSVs committed beside them: every number in them is one of their cells or computed
/// from them, by the same code as the campaign. The CSVs are copied to a scratch directory, so
/// the test leaves docs/ as it is.
#[test]
fn the_committed_validation_reports_are_rewritten_from_their_csvs() {
    for (preset, out, tables) in [
        ("validation", "docs/validation", &["table4", "table6", "thrusters"][..]),
        ("sensitivity", "docs/validation/sensitivity", &[""][..]),
    ] {
        let dir = tempfile::tempdir().unwrap();
        for table in tables {
            std::fs::create_dir_all(dir.path().join(table)).unwrap();
            let from = root().join(out).join(table).join("per_seed.csv");
            std::fs::copy(&from, dir.path().join(table).join("per_seed.csv")).unwrap();
        }
        let output = Command::new(env!("CARGO_BIN_EXE_hil"))
            .args(["campaign", "--preset", preset, "--seeds", "5", "--report-only", "--out"])
            .arg(dir.path())
            .output()
            .unwrap();
        assert!(output.status.success(), "{preset}: {}", String::from_utf8_lossy(&output.stderr));
        let fresh = std::fs::read_to_string(dir.path().join("results.md")).unwrap();
        let committed = std::fs::read_to_string(root().join(out).join("results.md")).unwrap();
        let first_diff = fresh.lines().zip(committed.lines()).position(|(a, b)| a != b);
        assert!(
            fresh == committed,
            "{out}/results.md is not its CSVs' report (first differing line {:?}): run \
             `hil campaign --preset {preset} --seeds 5 --out {out} --report-only`",
            first_diff.map(|i| i + 1)
        );
    }
}

/// The decimal numbers of `text` (e.g. `1.176`, `0.20`), as written.
fn decimals(text: &str) -> Vec<&str> {
    let mut out = Vec::new();
    let b = text.as_bytes();
    let mut i = 0;
    while i < b.len() {
        // A section reference (`§5.1`) is not a number.
        let after_section = b[..i].ends_with("§".as_bytes());
        let starts = i == 0 || !(b[i - 1].is_ascii_digit() || b[i - 1] == b'.');
        if b[i].is_ascii_digit() && starts && !after_section {
            let start = i;
            while i < b.len() && (b[i].is_ascii_digit() || b[i] == b'.') {
                i += 1;
            }
            let n = text[start..i].trim_end_matches('.');
            if n.contains('.') {
                out.push(n);
            }
        } else if after_section {
            while i < b.len() && (b[i].is_ascii_digit() || b[i] == b'.') {
                i += 1;
            }
        } else {
            i += 1;
        }
    }
    out
}

/// The decimal numbers of the lines of `doc` from `start` to `end` that no `known` report
/// holds, leaving out the paper's own (the second cell of a numbered table row: its column of
/// the comparison table, which quotes MODEL.md §6).
fn unquoted<'a>(doc: &'a str, start: &str, end: &str, known: &str) -> Vec<&'a str> {
    let known: std::collections::HashSet<&str> = decimals(known).into_iter().collect();
    let from = doc.find(start).unwrap_or_else(|| panic!("no `{start}` in docs/VALIDATION.md"));
    let to = from + doc[from..].find(end).unwrap_or_else(|| panic!("no `{end}` after `{start}`"));
    let mut unknown = Vec::new();
    for line in doc[from..to].lines() {
        let paper = line
            .strip_prefix("| ")
            .filter(|l| l.starts_with(|c: char| c.is_ascii_digit()))
            .and_then(|l| l.split(" | ").nth(1))
            .unwrap_or("");
        let papers = decimals(paper);
        unknown.extend(
            decimals(line).into_iter().filter(|n| !known.contains(n) && !papers.contains(n)),
        );
    }
    unknown
}

/// docs/VALIDATION.md writes no number of the paper comparison by hand: every decimal number
/// in its sections on the paper's trends and the topside limits is one that
/// `docs/validation/results.md` holds, or one of the paper's own; every one in its section on
/// the hull and damping assumptions is one that the sensitivity study's
/// `docs/validation/sensitivity/results.md` holds (or, where it compares, the validation's).
#[test]
fn the_validation_report_quotes_its_numbers_from_the_generated_results() {
    let doc = std::fs::read_to_string(root().join("docs/VALIDATION.md")).unwrap();
    let read = |rel: &str| std::fs::read_to_string(root().join(rel)).unwrap();
    let validation = read("docs/validation/results.md");
    let sensitivity = read("docs/validation/sensitivity/results.md");
    let trends =
        unquoted(&doc, "## The paper's trends beside ours", "## Beyond the paper", &validation);
    assert!(
        trends.is_empty(),
        "the trends and topside limits quote numbers that results.md does not hold: {trends:?}"
    );
    // The hull section sets the sensitivity runs beside the validation's (its limits, its rows).
    let both = format!("{sensitivity}{validation}");
    let hull = unquoted(&doc, "## Hull and damping assumptions", "## Limitations", &both);
    assert!(
        hull.is_empty(),
        "the hull and damping section quotes numbers that sensitivity/results.md does not hold: {hull:?}"
    );
}

/// Whether `quoted` (a decimal as written, e.g. `3.50`) is one of `known` at the digits written:
/// equal to it, or `known` rounded to as many decimals.
fn rounds_to(known: &[f64], quoted: &str) -> bool {
    let digits = quoted.split('.').nth(1).map_or(0, str::len) as i32;
    let q: f64 = quoted.parse().unwrap();
    let half = 0.5 * 10f64.powi(-digits) + 1e-12;
    known.iter().any(|k| (k - q).abs() <= half)
}

/// docs/VALIDATION.md's sections on the thrusters and the worst-case failure quote seed 1's
/// thruster runs, the tuning trials, the worst-case-failure study and the capability analysis,
/// often at fewer digits than the reports: every decimal number there is one that those
/// generated files hold, at the digits written.
#[test]
fn the_thruster_and_wcf_sections_quote_their_numbers_from_the_generated_results() {
    let doc = std::fs::read_to_string(root().join("docs/VALIDATION.md")).unwrap();
    let mut known_text = String::new();
    for rel in [
        "docs/validation/results.md",
        "docs/validation/obrc_tuning_trials.md",
        "docs/validation/wcf/results.md",
        "docs/capability/capability.csv",
    ] {
        known_text.push_str(&std::fs::read_to_string(root().join(rel)).unwrap());
    }
    let known: Vec<f64> = decimals(&known_text).iter().map(|n| n.parse().unwrap()).collect();
    let from = doc.find("## Beyond the paper").expect("the thrusters section");
    let to = doc.find("## What the environment correction changed").expect("the section after");
    let unknown: Vec<&str> =
        decimals(&doc[from..to]).into_iter().filter(|n| !rounds_to(&known, n)).collect();
    assert!(
        unknown.is_empty(),
        "docs/VALIDATION.md's thruster and WCF sections quote numbers no generated file holds: \
         {unknown:?}"
    );
    assert!(rounds_to(&[3.495], "3.50") && !rounds_to(&[3.49], "3.50"));
}

/// The verdict words of docs/VALIDATION.md's comparison table say what results.md's table of
/// the paper's trends decided: every verdict a row names (agrees, differs, not resolved) is one
/// that results.md gives to a claim of the same number.
#[test]
fn the_validation_report_gives_the_verdicts_of_the_generated_results() {
    let read = |rel: &str| std::fs::read_to_string(root().join(rel)).unwrap();
    let (doc, md) = (read("docs/VALIDATION.md"), read("docs/validation/results.md"));
    // (claim number, cell) of the table rows that start with a number.
    let numbered = |text: &str, cell: usize| -> Vec<(u32, String)> {
        text.lines()
            .filter_map(|l| {
                let cells: Vec<&str> = l.strip_prefix('|')?.split('|').map(str::trim).collect();
                let n: u32 = cells.first()?.parse().ok()?;
                let c = if cell == usize::MAX {
                    cells.get(cells.len().checked_sub(2)?)?
                } else {
                    cells.get(cell)?
                };
                Some((n, c.to_string()))
            })
            .collect()
    };
    let start = doc.find("## The paper's trends beside ours").expect("the trends section");
    let end = doc.find("### Topside limits").expect("the section after the table");
    let ours = numbered(&doc[start..end], 2);
    let start = md.find("### The paper's trends against the runs").expect("the trends table");
    let generated = numbered(&md[start..], usize::MAX);
    assert_eq!(ours.iter().map(|r| r.0).collect::<Vec<_>>(), (1..=9).collect::<Vec<_>>());
    for (n, cell) in &ours {
        let given: String = generated
            .iter()
            .filter(|g| g.0 == *n)
            .map(|g| g.1.as_str())
            .collect::<Vec<_>>()
            .join(" ");
        assert!(!given.is_empty(), "results.md has no claim {n}");
        for word in ["agrees", "differs", "not resolved"] {
            if cell.contains(word) {
                assert!(
                    given.contains(word),
                    "row {n} of VALIDATION.md says `{word}`; results.md: {given}"
                );
            }
        }
    }
}
