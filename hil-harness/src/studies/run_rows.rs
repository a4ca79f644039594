//! A campaign's `summary.csv` (or a seeded campaign's `per_seed.csv`) read back: the rows its
//! reports are written from.
//!
//! The validation report ([`crate::studies::validation`]) is written from the CSVs the campaign
//! wrote, not from the runs in memory: every number in it is then a CSV cell as the CSV rounds
//! it, or computed from such cells, and the report can be rewritten from committed CSVs alone
//! (`hil campaign --preset validation --report-only`).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::results::spread::Spread;
use crate::studies::run::RunFailure;
use crate::studies::run_id::RunId;
use crate::studies::runner::SUMMARY_HEAD;

/// One run: a row of `summary.csv`.
#[derive(Debug, Clone, PartialEq)]
pub struct RunRow {
    /// The run's name (`run`).
    pub run: String,
    /// Its seed.
    pub seed: u64,
    /// β (deg).
    pub heading_deg: f64,
    /// Peak period (s).
    pub tp_s: f64,
    /// Sensor latency (ms).
    pub sensor_delay_ms: f64,
    /// The topside limits exceeded (empty for a diverged run).
    pub exceedances: Vec<String>,
    /// The alarms raised.
    pub alarms: Vec<String>,
    /// When the plant diverged (s); its statistics are empty then.
    pub diverged_at_s: Option<f64>,
    /// Every other non-empty numeric cell, by column.
    numbers: BTreeMap<String, f64>,
}

impl RunRow {
    /// Whether this is the run `id`.
    pub fn is(&self, id: RunId) -> bool {
        self.run == id.to_string()
    }

    /// Whether the plant diverged.
    pub fn diverged(&self) -> bool {
        self.diverged_at_s.is_some()
    }

    /// The statistic of column `name`: `None` when the run has none (an empty cell: a diverged
    /// run, a path error outside an entry).
    pub fn get(&self, name: &str) -> Option<f64> {
        debug_assert!(SUMMARY_HEAD.split(',').any(|c| c == name), "no column {name}");
        self.numbers.get(name).copied()
    }

    /// [`RunRow::get`], NaN for none.
    pub fn value(&self, name: &str) -> f64 {
        self.get(name).unwrap_or(f64::NAN)
    }
}

/// The run `id` among `rows` (the first, in a file of several seeds).
pub fn find_row(rows: &[RunRow], id: RunId) -> Option<&RunRow> {
    rows.iter().find(|r| r.is(id))
}

/// The spread over the seeds of column `name` of the run `id` among `rows` (every seed's
/// rows); all NaN when a seed diverged or the run is missing, so that a report writes no
/// number from it.
pub fn spread(rows: &[RunRow], id: RunId, name: &str) -> Spread {
    let of: Vec<&RunRow> = rows.iter().filter(|r| r.is(id)).collect();
    if of.is_empty() || of.iter().any(|r| r.diverged()) {
        return Spread::of(&[f64::NAN]);
    }
    Spread::of(&of.iter().map(|r| r.value(name)).collect::<Vec<_>>())
}

/// The cells of one CSV line, split at commas outside double quotes.
fn cells(line: &str) -> Vec<String> {
    let (mut out, mut cell, mut quoted) = (Vec::new(), String::new(), false);
    for ch in line.chars() {
        match ch {
            '"' => quoted = !quoted,
            ',' if !quoted => out.push(std::mem::take(&mut cell)),
            c => cell.push(c),
        }
    }
    out.push(cell);
    out
}

/// Reads the rows of `path`, a `summary.csv` or `per_seed.csv` with [`SUMMARY_HEAD`]'s columns.
/// A missing column, a row of another length, or a cell that should be a number and is not,
/// is an error naming the file, the line and the column.
pub fn read_rows(path: &Path) -> Result<Vec<RunRow>, RunFailure> {
    let text = std::fs::read_to_string(path)
        .map_err(|source| RunFailure::Io { path: path.to_path_buf(), source })?;
    let bad =
        |line: usize, what: String| RunFailure::Table { path: path.to_path_buf(), line, what };
    let mut lines = text.lines();
    let head = cells(lines.next().unwrap_or_default());
    if let Some(missing) = SUMMARY_HEAD.split(',').find(|c| !head.iter().any(|h| h == c)) {
        return Err(bad(1, format!("no column `{missing}`")));
    }
    // Cells that are text, or lists of numbers, never a statistic.
    const TEXT: [&str; 9] = [
        "run",
        "preset",
        "controller",
        "actuation",
        "obrc_lambda",
        "obrc_disturbance_gain_per_s3",
        "faults",
        "exceedances",
        "alarms",
    ];
    let mut rows = Vec::new();
    for (i, line) in lines.enumerate() {
        let n = i + 2;
        let row = cells(line);
        if row.len() != head.len() {
            return Err(bad(n, format!("{} cells under {} columns", row.len(), head.len())));
        }
        let cell = |name: &str| head.iter().position(|h| h == name).map_or("", |k| &row[k]);
        let mut numbers = BTreeMap::new();
        for (h, c) in head.iter().zip(&row) {
            if TEXT.contains(&h.as_str()) || c.is_empty() {
                continue;
            }
            let v: f64 = c.parse().map_err(|_| bad(n, format!("`{h}` is `{c}`, not a number")))?;
            numbers.insert(h.clone(), v);
        }
        let need = |name: &str| {
            numbers.get(name).copied().ok_or_else(|| bad(n, format!("`{name}` is empty")))
        };
        let list = |name: &str, sep: &str| -> Vec<String> {
            cell(name)
                .split(sep)
                .map(str::trim)
                .filter(|s| !s.is_empty())
                .map(String::from)
                .collect()
        };
        let seed = need("seed")?;
        if seed < 0.0 || seed.fract() != 0.0 {
            return Err(bad(n, format!("`seed` is `{seed}`, not a seed")));
        }
        rows.push(RunRow {
            run: cell("run").to_string(),
            seed: seed as u64,
            heading_deg: need("heading_deg")?,
            tp_s: need("tp_s")?,
            sensor_delay_ms: need("sensor_delay_ms")?,
            exceedances: list("exceedances", ";"),
            alarms: list("alarms", " "),
            diverged_at_s: numbers.get("diverged_at_s").copied(),
            numbers,
        });
    }
    Ok(rows)
}

/// The CSV a report reads for one campaign under `dir`: `per_seed.csv` of a seeded campaign,
/// else `summary.csv`.
pub fn rows_file(dir: &Path, seeded: bool) -> PathBuf {
    dir.join(if seeded { "per_seed.csv" } else { "summary.csv" })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(text: &str) -> (tempfile::TempDir, PathBuf) {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("summary.csv");
        std::fs::write(&p, text).unwrap();
        (d, p)
    }

    /// A row of [`SUMMARY_HEAD`] with `cells` set by column, the rest empty (and the
    /// identifying numbers given).
    fn row(set: &[(&str, &str)]) -> String {
        SUMMARY_HEAD
            .split(',')
            .map(|c| {
                let base = match c {
                    "heading_deg" => "90",
                    "tp_s" => "7",
                    "sensor_delay_ms" => "0",
                    "seed" => "3",
                    _ => "",
                };
                let v = set.iter().find(|p| p.0 == c).map_or(base, |p| p.1);
                if v.contains(',') { format!("\"{v}\"") } else { v.to_string() }
            })
            .collect::<Vec<_>>()
            .join(",")
    }

    #[test]
    fn a_row_reads_back_with_its_lists_and_empty_cells() {
        let line = row(&[
            ("run", "obrc-b090-tp07"),
            ("max_offset_m", "1.23456"),
            ("exceedances", "sway 1.2, over 0.981; roll 6"),
            ("alarms", "HEADING_FROZEN THRUSTER_MISMATCH"),
        ]);
        let (_d, p) = write(&format!("{SUMMARY_HEAD}\n{line}\n"));
        let rows = read_rows(&p).unwrap();
        let r = &rows[0];
        assert!(r.is(RunId::Standby {
            law: crate::dp::scenario::Law::Obrc,
            heading_deg: 90.0,
            tp_s: 7.0
        }));
        assert_eq!((r.seed, r.heading_deg, r.tp_s), (3, 90.0, 7.0));
        assert_eq!(r.get("max_offset_m"), Some(1.23456));
        assert_eq!(r.get("max_path_error_m"), None);
        assert!(!r.diverged());
        assert_eq!(r.exceedances, ["sway 1.2, over 0.981", "roll 6"]);
        assert_eq!(r.alarms, ["HEADING_FROZEN", "THRUSTER_MISMATCH"]);
    }

    #[test]
    fn a_broken_file_is_refused_with_its_line_and_column() {
        let (_d, p) = write(&format!("{SUMMARY_HEAD}\n{}\n", row(&[("max_roll_deg", "1.2x")])));
        let e = read_rows(&p).unwrap_err().to_string();
        assert!(e.ends_with("summary.csv:2: `max_roll_deg` is `1.2x`, not a number"), "{e}");
        let (_d, p) = write(&format!("{SUMMARY_HEAD}\n{},7\n", row(&[])));
        let e = read_rows(&p).unwrap_err().to_string();
        assert!(e.contains(":2: ") && e.contains("cells under"), "{e}");
        let (_d, p) = write("run,seed\nx,1\n");
        let e = read_rows(&p).unwrap_err().to_string();
        assert!(e.contains(":1: no column `preset`"), "{e}");
        let e = read_rows(&p.with_file_name("absent.csv")).unwrap_err().to_string();
        assert!(e.contains("absent.csv"), "{e}");
    }
}
