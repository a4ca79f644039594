//! `hil campaign --preset sensitivity`, shortened (one heading, one period, 60 s, one seed):
//! it writes its CSVs and `results.md`, and every statistic and difference of `results.md` is
//! the one of `summary.csv` at the decimals printed.

#[allow(dead_code)]
mod common;

use std::collections::BTreeMap;
use std::path::Path;

use common::root;
use hil_harness::dp::scenario::Actuation;
use hil_harness::studies::run_id::{RunId, Variant};
use hil_harness::studies::runner::{CampaignOptions, CampaignPreset};
use hil_harness::studies::sensitivity::{Grid, METRICS, run_grid};

/// `summary.csv` as a map from run name to its row (column → cell).
fn summary(path: &Path) -> BTreeMap<String, BTreeMap<String, String>> {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut lines = text.lines();
    let head: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    lines
        .map(|l| {
            let row: BTreeMap<String, String> =
                head.iter().cloned().zip(l.split(',').map(String::from)).collect();
            (row["run"].clone(), row)
        })
        .collect()
}

/// The statistics' cells of the row of `(β, Tp)` of the table under the heading `### title`.
fn table_row_at(md: &str, title: &str, heading_deg: f64, tp_s: f64) -> Vec<String> {
    let section = md.split(&format!("### {title}\n")).nth(1).unwrap_or_else(|| panic!("{title}"));
    let lead = format!("| {heading_deg:.0} | {tp_s:.0} |");
    let line = section
        .lines()
        .take_while(|l| !l.starts_with("##"))
        .find(|l| l.starts_with(&lead))
        .unwrap_or_else(|| panic!("{title}: no row {lead}"));
    line.trim_matches('|').split('|').map(|c| c.trim().to_string()).skip(2).collect()
}

/// The cells of the row `| 90 | 7 | …` of the table under the heading `### title`.
fn table_row(md: &str, title: &str) -> Vec<String> {
    table_row_at(md, title, 90.0, 7.0)
}

/// Whether `printed`, written with `decimals` decimals, is `value`.
fn is_printed(printed: &str, value: f64, decimals: usize) -> bool {
    let p: f64 = printed.parse().unwrap_or_else(|_| panic!("not a number: {printed}"));
    (p - value).abs() <= 0.5 * 10f64.powi(-(decimals as i32)) + 1e-12
}

/// The committed report (docs/validation/sensitivity/results.md) is the output of one command
/// with its committed summary.csv: every mean ± sd of every variant and case is the CSV's.
#[test]
fn the_committed_report_agrees_with_its_csv() {
    let dir = root().join("docs/validation/sensitivity");
    let csv = summary(&dir.join("summary.csv"));
    let md = std::fs::read_to_string(dir.join("results.md")).unwrap();
    let grid = Grid::full();
    for v in Variant::ALL {
        for &b in &grid.headings_deg {
            for &tp in &grid.tp_s {
                let row =
                    &csv[&RunId::Sensitivity { variant: v, heading_deg: b, tp_s: tp }.to_string()];
                let cells = table_row_at(&md, &format!("`{}`", v.tag()), b, tp);
                for (cell, (name, _, d, column)) in cells.iter().zip(METRICS) {
                    let (m, sd) = cell.split_once(" ± ").unwrap_or_else(|| panic!("{cell}"));
                    let want = |k: &str| row[&format!("{column}_{k}")].parse::<f64>().unwrap();
                    assert!(
                        is_printed(m, want("mean"), d) && is_printed(sd, want("std"), d),
                        "{} β {b} Tp {tp} {name}: {cell} against the CSV's {} ± {}",
                        v.tag(),
                        want("mean"),
                        want("std")
                    );
                }
            }
        }
    }
}

#[test]
fn the_short_preset_writes_results_that_are_its_csv() {
    let dir = tempfile::tempdir().unwrap();
    let opts = CampaignOptions {
        preset: CampaignPreset::Sensitivity,
        jobs: 2,
        out: dir.path().join("sens"),
        db: root().join("data/tu-barge/tu_barge.db.json"),
        actuation: Actuation::Paper,
        duration_s: Some(60.0),
        seed: 1,
        seeds: None,
        headings_deg: None,
        base: None,
        execution: Default::default(),
    };
    let grid = Grid { headings_deg: vec![90.0], tp_s: vec![7.0] };
    let runs = run_grid(&opts, &grid).unwrap();
    assert_eq!(runs.len(), Variant::ALL.len());
    for f in ["per_seed.csv", "summary.csv", "seed-1/summary.csv", "results.md"] {
        assert!(opts.out.join(f).is_file(), "{f} not written");
    }
    let csv = summary(&opts.out.join("summary.csv"));
    let md = std::fs::read_to_string(opts.out.join("results.md")).unwrap();
    let mean = |v: Variant, column: &str| -> f64 {
        let id = RunId::Sensitivity { variant: v, heading_deg: 90.0, tp_s: 7.0 };
        let row = &csv[&id.to_string()];
        assert_eq!(row[&format!("{column}_std")], "", "one seed has no spread");
        row[&format!("{column}_mean")].parse().unwrap()
    };
    for v in Variant::ALL {
        let cells = table_row(&md, &format!("`{}`", v.tag()));
        assert_eq!(cells.len(), METRICS.len());
        for (cell, (name, _, decimals, column)) in cells.iter().zip(METRICS) {
            let (printed, sd) = cell.split_once(" ± ").unwrap_or_else(|| panic!("{cell}"));
            assert_eq!(sd, "n/a", "{}: {name}", v.tag());
            let printed: f64 = printed.parse().unwrap();
            let tol = 0.5 * 10f64.powi(-(decimals as i32)) + 1e-12;
            let m = mean(v, column);
            assert!((printed - m).abs() <= tol, "{} {name}: {printed} against {m}", v.tag());
        }
        if v == Variant::Baseline {
            continue;
        }
        let cells = table_row(&md, &format!("`{}` − `base`", v.tag()));
        for (cell, (name, _, decimals, column)) in cells.iter().zip(METRICS) {
            let (printed, sig) = cell.split_once(' ').unwrap_or_else(|| panic!("{cell}"));
            assert_eq!(sig, "(n/a)", "one seed cannot tell");
            let printed: f64 = printed.parse().unwrap();
            let tol = 0.5 * 10f64.powi(-(decimals as i32)) + 1e-12;
            let d = mean(v, column) - mean(Variant::Baseline, column);
            assert!((printed - d).abs() <= tol, "{} Δ {name}: {printed} against {d}", v.tag());
        }
    }
    // the damping variants run the baseline's loading, the hull variant its own: the roll
    // period line of each is in the report
    assert!(md.contains("| `base` | 8.56 | 13.26 | 26.91 |"), "{md}");
    assert!(md.contains("| `hull` | 0.00 |"), "{md}");
}
