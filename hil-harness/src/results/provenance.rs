//! What a result was made with: the build of `hil`, the data files it read and the machine it
//! ran on, as `summary.json` records them ([`Provenance`]). Together with the resolved scenario
//! they are enough to say whether two results can be compared and to run one again.

use std::path::{Path, PathBuf};

use protocol::Fnv1a64;
use serde::{Deserialize, Serialize};

/// The build of this program: a hash of its executable's bytes (hex) and their count, `unknown`
/// when the executable cannot be read. A campaign's record holds the build that wrote it, and a
/// record of another build is run again or refused: a case's scenario alone does not say that
/// the code that ran it is this code.
pub fn executable_id() -> &'static str {
    static ID: std::sync::OnceLock<String> = std::sync::OnceLock::new();
    ID.get_or_init(|| {
        let Some(bytes) = std::env::current_exe().ok().and_then(|p| std::fs::read(p).ok()) else {
            return "unknown".to_string();
        };
        format!("{:016x}-{}", fnv(&bytes), bytes.len())
    })
}

fn fnv(bytes: &[u8]) -> u64 {
    let mut h = Fnv1a64::new();
    h.write(bytes);
    h.finish()
}

/// Which `hil` made a result.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Build {
    /// The crate version.
    pub version: String,
    /// `git describe --always --dirty` of the source tree when `hil` was compiled (`unknown`
    /// outside a git checkout).
    pub git: String,
    /// [`executable_id`]: the exact binary.
    pub executable: String,
    /// The version of the wire protocol ([`protocol::PROTOCOL_VERSION`]).
    pub protocol_version: u16,
}

impl Build {
    /// This program.
    pub fn this() -> Build {
        Build {
            version: env!("CARGO_PKG_VERSION").to_string(),
            git: env!("HIL_GIT_DESCRIBE").to_string(),
            executable: executable_id().to_string(),
            protocol_version: protocol::PROTOCOL_VERSION,
        }
    }
}

/// A data file a run read, by its contents.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct DataFile {
    /// The path as given.
    pub path: PathBuf,
    /// Its size (bytes).
    pub bytes: u64,
    /// FNV-1a (64 bit, hex) of its bytes: equal hashes, the same data.
    pub fnv1a64: String,
}

impl DataFile {
    /// Reads and hashes `path`.
    pub fn of(path: &Path) -> std::io::Result<DataFile> {
        let bytes = std::fs::read(path)?;
        Ok(DataFile {
            path: path.to_path_buf(),
            bytes: bytes.len() as u64,
            fnv1a64: format!("{:016x}", fnv(&bytes)),
        })
    }
}

/// The machine a run ran on.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Host {
    /// Its host name (`unknown` when the system does not say).
    pub name: String,
    /// Operating system and architecture, e.g. `linux x86_64`.
    pub os: String,
    /// Kernel release (Linux: `/proc/sys/kernel/osrelease`; `unknown` elsewhere).
    pub kernel: String,
    /// CPU model (Linux: `/proc/cpuinfo`; `unknown` elsewhere).
    pub cpu: String,
    /// CPUs this process may use.
    pub cpus: usize,
}

impl Host {
    /// This machine.
    pub fn this() -> Host {
        let read = |p: &str| std::fs::read_to_string(p).ok().map(|s| s.trim().to_string());
        let cpu = read("/proc/cpuinfo").and_then(|info| {
            info.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split_once(':'))
                .map(|(_, model)| model.trim().to_string())
        });
        Host {
            name: read("/proc/sys/kernel/hostname").unwrap_or_else(|| "unknown".to_string()),
            os: format!("{} {}", std::env::consts::OS, std::env::consts::ARCH),
            kernel: read("/proc/sys/kernel/osrelease").unwrap_or_else(|| "unknown".to_string()),
            cpu: cpu.unwrap_or_else(|| "unknown".to_string()),
            cpus: std::thread::available_parallelism().map_or(1, usize::from),
        }
    }
}

/// What a run was made with.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Provenance {
    /// The build of `hil`.
    pub build: Build,
    /// The hydrodynamic database the plant read.
    pub database: DataFile,
    /// The vessel file (`null`: the T-U barge compiled into `hil`).
    pub vessel_file: Option<DataFile>,
    /// The machine.
    pub host: Host,
}

#[cfg(test)]
mod tests {
    use super::*;

    // FNV-1a's published test vectors (Fowler, Noll, Vo): the empty string and "a".
    #[test]
    fn data_files_hash_by_fnv1a() {
        let d = tempfile::tempdir().unwrap();
        let (empty, a) = (d.path().join("empty"), d.path().join("a"));
        std::fs::write(&empty, b"").unwrap();
        std::fs::write(&a, b"a").unwrap();
        assert_eq!(DataFile::of(&empty).unwrap().fnv1a64, "cbf29ce484222325");
        let f = DataFile::of(&a).unwrap();
        assert_eq!((f.fnv1a64.as_str(), f.bytes), ("af63dc4c8601ec8c", 1));
        assert!(DataFile::of(&d.path().join("missing")).is_err());
    }

    #[test]
    fn the_build_names_its_executable() {
        let b = Build::this();
        assert_eq!(b.executable, executable_id());
        assert!(b.executable.ends_with(&format!(
            "-{}",
            std::fs::metadata(std::env::current_exe().unwrap()).unwrap().len()
        )));
        assert!(!b.git.is_empty());
    }
}
