//! Run outputs: `timeseries.csv` and `summary.json`, written so that a reader never sees half a
//! file (each is written to a temporary name in the same directory, flushed, then renamed).
//!
//! The columns of `timeseries.csv`, their units and the bit fields, are documented in
//! docs/RUN_OUTPUTS.md (checked against [`timeseries_csv`] by `tests/run_outputs.rs`).

use std::{
    fmt::Write as _,
    fs,
    io::Write as _,
    path::{Path, PathBuf},
};

use crate::results::metrics::Sample;

/// The exact first columns of `timeseries.csv` (part of the command-line contract).
pub const CSV_HEAD: &str =
    "t_s,north_m,east_m,down_m,roll_deg,pitch_deg,heading_deg,offset_m,heading_error_deg";

/// An output that could not be written, naming the file.
#[derive(Debug, thiserror::Error)]
#[error("cannot write {path}: {source}")]
pub struct WriteError {
    /// The file.
    pub path: PathBuf,
    /// Why.
    pub source: std::io::Error,
}

/// Why a folder cannot take a run's outputs.
#[derive(Debug, thiserror::Error)]
pub enum OutDirError {
    /// The path is a file (or anything else but a folder).
    #[error("--out {0}: is a file, not a folder")]
    NotAFolder(PathBuf),
    /// The folder holds something already and `--force` was not given.
    #[error(
        "--out {path}: the folder is not empty (it holds {first}{more}): give a new or empty \
         folder, or --force to replace a run's outputs there"
    )]
    NotEmpty {
        /// The folder.
        path: PathBuf,
        /// One of its entries.
        first: String,
        /// ", …" when it holds more than one.
        more: &'static str,
    },
    /// The folder cannot be created, read or written.
    #[error("--out {path}: cannot write there: {source}")]
    NotWritable {
        /// The folder.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// An earlier run's output could not be removed.
    #[error("--out {path}: cannot remove the earlier run's output: {source}")]
    Stale {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
}

/// Makes `dir` ready for a run's outputs before the run starts: it must be a folder (created
/// if missing) that this process can write to, and empty unless `force`, in which case every
/// file of `outputs` (a run's own file names) an earlier run left there is removed, so that no
/// old output (a plot a `--no-plots` run would not redraw, a summary of another run) stays
/// beside the new ones. Other files in it are left alone.
pub fn prepare_out_dir(dir: &Path, force: bool, outputs: &[&str]) -> Result<(), OutDirError> {
    let unwritable = |source| OutDirError::NotWritable { path: dir.to_path_buf(), source };
    if dir.exists() && !dir.is_dir() {
        return Err(OutDirError::NotAFolder(dir.to_path_buf()));
    }
    if dir.is_dir() {
        let mut entries = fs::read_dir(dir).map_err(unwritable)?;
        if let Some(first) = entries.next() {
            if !force {
                let first = first.map_err(unwritable)?.file_name().to_string_lossy().into_owned();
                let more = if entries.next().is_some() { ", …" } else { "" };
                return Err(OutDirError::NotEmpty { path: dir.to_path_buf(), first, more });
            }
            for name in outputs {
                let old = dir.join(name);
                if old.is_file() {
                    fs::remove_file(&old)
                        .map_err(|source| OutDirError::Stale { path: old.clone(), source })?;
                }
            }
        }
    }
    fs::create_dir_all(dir).map_err(unwritable)?;
    tempfile::NamedTempFile::new_in(dir).map_err(unwritable)?;
    Ok(())
}

/// Writes `bytes` to `path` through a temporary file in the same directory and a rename.
pub fn atomic_write(path: &Path, bytes: &[u8]) -> Result<(), WriteError> {
    let werr = |source| WriteError { path: path.to_path_buf(), source };
    let dir = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    fs::create_dir_all(dir).map_err(werr)?;
    let mut tmp = tempfile::NamedTempFile::new_in(dir).map_err(werr)?;
    tmp.write_all(bytes).map_err(werr)?;
    // Results are for everyone to read (a temporary file starts as owner-only).
    {
        use std::os::unix::fs::PermissionsExt;
        tmp.as_file().set_permissions(fs::Permissions::from_mode(0o644)).map_err(werr)?;
    }
    tmp.as_file().sync_all().map_err(werr)?;
    tmp.persist(path).map_err(|e| werr(e.error))?;
    Ok(())
}

/// The CSV text of `samples` (every one of them; decimate before calling), with the wave
/// elevation at the hull's reference point of each (`wave_elevation_m[k]` of `samples[k]`; an
/// empty field where it has none).
pub fn timeseries_csv(samples: &[Sample], wave_elevation_m: &[f64]) -> String {
    let n_thr = samples.iter().map(|s| s.thrusters.len()).max().unwrap_or(0);
    let n_groups = samples.iter().map(|s| s.post_failure_utilisation.len()).max().unwrap_or(0);
    let mut out = String::with_capacity(samples.len() * 300);
    out.push_str(CSV_HEAD);
    out.push_str(
        ",u_mps,v_mps,w_mps,p_degps,q_degps,r_degps,surge_acc_ms2,sway_acc_ms2,heave_acc_ms2,\
         ref_north_m,ref_east_m,ref_heading_deg,path_error_m,tau_x_n,tau_y_n,tau_n_nm,status,alarms,\
         point_surge_acc_ms2,point_sway_acc_ms2,point_heave_acc_ms2,model_path_error_m",
    );
    for k in 1..=n_thr {
        let _ =
            write!(out, ",t{k}_cmd_thrust_n,t{k}_cmd_azimuth_deg,t{k}_thrust_n,t{k}_azimuth_deg");
    }
    for k in 1..=n_groups {
        let _ = write!(out, ",g{k}_post_failure_util");
    }
    out.push_str(",wave_elevation_m\n");
    let d = f64::to_degrees;
    for (i, s) in samples.iter().enumerate() {
        let _ = write!(
            out,
            "{:.3},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4}",
            s.t_s,
            s.eta[0],
            s.eta[1],
            s.eta[2],
            d(s.eta[3]),
            d(s.eta[4]),
            d(s.eta[5]),
            s.offset_m(),
            d(s.heading_error_rad())
        );
        let _ = write!(
            out,
            ",{:.5},{:.5},{:.5},{:.5},{:.5},{:.5},{:.5},{:.5},{:.5},{:.4},{:.4},{:.4},{:.4},{:.1},{:.1},{:.1},{},{}",
            s.nu[0],
            s.nu[1],
            s.nu[2],
            d(s.nu[3]),
            d(s.nu[4]),
            d(s.nu[5]),
            s.acc[0],
            s.acc[1],
            s.acc[2],
            s.reference[0],
            s.reference[1],
            d(s.reference[2]),
            s.along_path_error_m(),
            s.tau[0],
            s.tau[1],
            s.tau[2],
            s.status,
            s.alarms
        );
        let _ = write!(
            out,
            ",{:.5},{:.5},{:.5},{:.4}",
            s.acc_point[0],
            s.acc_point[1],
            s.acc_point[2],
            s.along_model_path_error_m()
        );
        for k in 0..n_thr {
            let t = s.thrusters.get(k).copied().unwrap_or_default();
            let _ = write!(
                out,
                ",{:.1},{:.3},{:.1},{:.3}",
                t.cmd_thrust_n,
                d(t.cmd_azimuth_rad),
                t.thrust_n,
                d(t.azimuth_rad)
            );
        }
        for k in 0..n_groups {
            match s.post_failure_utilisation.get(k) {
                Some(u) => {
                    let _ = write!(out, ",{u:.4}");
                }
                None => out.push(','),
            }
        }
        match wave_elevation_m.get(i) {
            Some(z) => {
                let _ = writeln!(out, ",{z:.4}");
            }
            None => out.push_str(",\n"),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::results::metrics::ThrusterRecord;

    #[test]
    fn header_is_the_contract_and_rows_align() {
        let s = Sample {
            t_s: 1.5,
            eta: [1.0, 2.0, 0.1, 0.01, 0.02, 0.5],
            thrusters: vec![
                ThrusterRecord { rated_n: 6e5, thrust_n: 1e5, ..Default::default() };
                2
            ],
            ..Default::default()
        };
        let csv = timeseries_csv(&[s.clone(), s], &[0.25]);
        let mut lines = csv.lines();
        let head = lines.next().unwrap();
        assert!(head.starts_with(&format!("{CSV_HEAD},")));
        assert!(head.ends_with("t2_azimuth_deg,wave_elevation_m"));
        let n = head.split(',').count();
        let rows: Vec<&str> = lines.collect();
        // the first sample has its elevation, the second none (an empty field)
        assert!(rows[0].ends_with(",0.2500") && rows[1].ends_with(','), "{rows:?}");
        for l in rows {
            assert_eq!(l.split(',').count(), n);
            assert!(
                l.starts_with("1.500,1.0000,2.0000,0.1000,0.5730,1.1459,28.6479,2.2361,28.6479"),
                "{l}"
            );
        }
    }

    #[test]
    fn atomic_write_replaces_whole_and_names_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("sub/summary.json");
        atomic_write(&p, b"one").unwrap();
        atomic_write(&p, b"two").unwrap();
        assert_eq!(fs::read(&p).unwrap(), b"two");
        assert_eq!(fs::read_dir(p.parent().unwrap()).unwrap().count(), 1, "no temporary left");
        let blocker = dir.path().join("file");
        fs::write(&blocker, b"x").unwrap();
        let e = atomic_write(&blocker.join("x.json"), b"y").unwrap_err().to_string();
        assert!(e.contains("file/x.json"), "{e}");
    }
}
