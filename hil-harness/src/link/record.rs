//! The log of a run: every frame that crossed the link, both directions, with its tick, the
//! run's description, and an end mark.
//!
//! The layout (version 2) is documented in `docs/PROTOCOL.md`, section "Log file"; in short,
//! all integers little-endian:
//!
//! ```text
//! header  = magic "DPHILLOG" (8 bytes) ‖ log_version u16 ‖ protocol_version u16 ‖ schema_hash u64
//! record  = tick_us u64 ‖ kind u8 ‖ len u16 ‖ data[len] ‖ crc32 u32 (of everything before it)
//! kind    = 0 frame to the controller | 1 frame to the plant | 2 controller step (len = 0)
//!         | 3 the run's description (JSON, first record only) | 4 end (u64: records before it)
//! ```
//!
//! Records are written at the controller's boundary, in the order things happen there: a
//! kind-0 record when the controller takes a frame in, a kind-2 record when its step runs, and a
//! kind-1 record for each frame that step sent. That is exactly what [`crate::engine::replay`]
//! needs to run the controller again. A frame is stored whole, as on the wire (COBS, CRC,
//! delimiter). The record checksum tells damage to the file from a frame that was bad on the
//! wire, and the end record tells a log cut short (its writer killed, the file truncated) from a
//! whole one, even when the cut falls between two records.

use std::fmt;
use std::io::{self, BufWriter, Read, Write};
use std::path::{Path, PathBuf};

use protocol::{CRC32, MAX_FRAME_LEN};

use crate::link::Direction;

/// The first eight bytes of every log.
pub const MAGIC: [u8; 8] = *b"DPHILLOG";
/// The version of the log layout this build writes and reads.
pub const LOG_VERSION: u16 = 2;
/// Bytes of the header.
pub const HEADER_LEN: usize = 20;
/// Bytes of a record before its data.
pub const RECORD_HEAD_LEN: usize = 11;
/// Bytes of a record's checksum, after its data.
pub const RECORD_CRC_LEN: usize = 4;
/// Longest description a log can hold (bytes of JSON).
pub const MAX_META_LEN: usize = u16::MAX as usize;

/// What a record holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum RecordKind {
    /// A frame in the given direction.
    Frame(Direction),
    /// The controller's step ran (no frame).
    Step,
    /// The run's description (JSON): what replay needs to rebuild the controller.
    Meta,
    /// The end of the log: the number of records before it.
    End,
}

impl RecordKind {
    /// The kind byte in the file.
    pub const fn code(self) -> u8 {
        match self {
            RecordKind::Frame(d) => d.code(),
            RecordKind::Step => 2,
            RecordKind::Meta => 3,
            RecordKind::End => 4,
        }
    }

    /// The kind of a kind byte, if it is one.
    pub const fn from_code(code: u8) -> Option<Self> {
        match code {
            2 => Some(RecordKind::Step),
            3 => Some(RecordKind::Meta),
            4 => Some(RecordKind::End),
            c => match Direction::from_code(c) {
                Some(d) => Some(RecordKind::Frame(d)),
                None => None,
            },
        }
    }

    /// Whether `len` bytes of data are valid for this kind.
    const fn len_ok(self, len: usize) -> bool {
        match self {
            RecordKind::Step => len == 0,
            RecordKind::Frame(_) => len >= 1 && len <= MAX_FRAME_LEN,
            RecordKind::Meta => len >= 1 && len <= MAX_META_LEN,
            RecordKind::End => len == 8,
        }
    }
}

/// One frame or step record of a log.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Record {
    /// Harness tick (µs).
    pub tick_us: u64,
    /// What it holds ([`RecordKind::Frame`] or [`RecordKind::Step`]).
    pub kind: RecordKind,
    /// The frame as on the wire; empty for [`RecordKind::Step`].
    pub frame: Vec<u8>,
}

/// The header of a log.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LogHeader {
    /// Layout version ([`LOG_VERSION`] for this build).
    pub log_version: u16,
    /// [`protocol::PROTOCOL_VERSION`] of the build that wrote it.
    pub protocol_version: u16,
    /// [`protocol::schema_hash`] of the build that wrote it.
    pub schema_hash: u64,
}

impl LogHeader {
    /// The header this build writes.
    pub fn current() -> Self {
        Self {
            log_version: LOG_VERSION,
            protocol_version: protocol::PROTOCOL_VERSION,
            schema_hash: protocol::schema_hash(),
        }
    }

    /// The header's bytes.
    pub fn to_bytes(&self) -> [u8; HEADER_LEN] {
        let mut b = [0u8; HEADER_LEN];
        b[..8].copy_from_slice(&MAGIC);
        b[8..10].copy_from_slice(&self.log_version.to_le_bytes());
        b[10..12].copy_from_slice(&self.protocol_version.to_le_bytes());
        b[12..20].copy_from_slice(&self.schema_hash.to_le_bytes());
        b
    }
}

/// Why a log could not be read or written. Reading errors name the file, the byte offset and
/// the record index.
#[derive(Debug)]
pub enum LogError {
    /// The file could not be opened, read or written.
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: io::Error,
    },
    /// The content is not a valid log.
    Format {
        /// The file.
        path: PathBuf,
        /// Byte offset of the problem from the start of the file.
        offset: u64,
        /// Index of the record (from 0) in which it lies, if past the header.
        record: Option<u64>,
        /// What is wrong.
        problem: String,
    },
}

impl fmt::Display for LogError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            LogError::Io { path, source } => write!(f, "{}: {source}", path.display()),
            LogError::Format { path, offset, record: Some(r), problem } => {
                write!(f, "{}: byte {offset} (record {r}): {problem}", path.display())
            }
            LogError::Format { path, offset, record: None, problem } => {
                write!(f, "{}: byte {offset} (header): {problem}", path.display())
            }
        }
    }
}

impl std::error::Error for LogError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            LogError::Io { source, .. } => Some(source),
            LogError::Format { .. } => None,
        }
    }
}

/// Writes records to any byte sink.
pub struct Recorder<W: Write> {
    out: W,
    records: u64,
}

impl<W: Write> Recorder<W> {
    /// Starts a log on `out`: the header, then the run's description `meta` (JSON) if given.
    pub fn new(mut out: W, meta: Option<&str>) -> io::Result<Self> {
        out.write_all(&LogHeader::current().to_bytes())?;
        let mut r = Self { out, records: 0 };
        if let Some(m) = meta {
            r.write(0, RecordKind::Meta, m.as_bytes())?;
        }
        Ok(r)
    }

    /// Appends one frame or step record. A frame longer than [`MAX_FRAME_LEN`] or a step with
    /// a frame is refused, so that every log this writes can be read back.
    pub fn record(&mut self, tick_us: u64, kind: RecordKind, frame: &[u8]) -> io::Result<()> {
        if !matches!(kind, RecordKind::Frame(_) | RecordKind::Step) {
            return Err(io::Error::new(
                io::ErrorKind::InvalidInput,
                format!("a record of kind {kind:?} is written by the recorder itself"),
            ));
        }
        self.write(tick_us, kind, frame)
    }

    fn write(&mut self, tick_us: u64, kind: RecordKind, data: &[u8]) -> io::Result<()> {
        if !kind.len_ok(data.len()) {
            return Err(io::Error::new(
                io::ErrorKind::InvalidInput,
                format!("record of kind {kind:?} cannot hold {} bytes", data.len()),
            ));
        }
        let mut head = [0u8; RECORD_HEAD_LEN];
        head[..8].copy_from_slice(&tick_us.to_le_bytes());
        head[8] = kind.code();
        head[9..11].copy_from_slice(&(data.len() as u16).to_le_bytes());
        let mut crc = CRC32.digest();
        crc.update(&head);
        crc.update(data);
        self.out.write_all(&head)?;
        self.out.write_all(data)?;
        self.out.write_all(&crc.finalize().to_le_bytes())?;
        self.records += 1;
        Ok(())
    }

    /// Records written (the description included).
    pub fn records(&self) -> u64 {
        self.records
    }

    /// Writes the end record, flushes and hands back the sink.
    pub fn finish(mut self) -> io::Result<W> {
        let n = self.records;
        self.write(0, RecordKind::End, &n.to_le_bytes())?;
        self.out.flush()?;
        Ok(self.out)
    }
}

/// Creates a log file at `path` with the run's description `meta` (JSON).
pub fn create_file(
    path: &Path,
    meta: Option<&str>,
) -> Result<Recorder<BufWriter<std::fs::File>>, LogError> {
    let io_err = |source| LogError::Io { path: path.to_path_buf(), source };
    let file = std::fs::File::create(path).map_err(io_err)?;
    Recorder::new(BufWriter::new(file), meta).map_err(io_err)
}

/// A whole log read into memory.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Log {
    /// Its header.
    pub header: LogHeader,
    /// The run's description (JSON), if the writer gave one.
    pub meta: Option<String>,
    /// Its frame and step records in file order.
    pub records: Vec<Record>,
}

/// Parses a log from its bytes; `path` is used in error messages only. Refuses anything but a
/// whole, undamaged log of this layout: each refusal names the byte offset and record.
pub fn parse(bytes: &[u8], path: &Path) -> Result<Log, LogError> {
    let fmt_err = |offset: usize, record: Option<u64>, problem: String| LogError::Format {
        path: path.to_path_buf(),
        offset: offset as u64,
        record,
        problem,
    };
    if bytes.len() < HEADER_LEN {
        return Err(fmt_err(
            bytes.len(),
            None,
            format!("file too short for the {HEADER_LEN}-byte header ({} bytes)", bytes.len()),
        ));
    }
    if bytes[..8] != MAGIC {
        return Err(fmt_err(0, None, format!("not a hil log: magic {:02x?}", &bytes[..8])));
    }
    let header = LogHeader {
        log_version: u16::from_le_bytes([bytes[8], bytes[9]]),
        protocol_version: u16::from_le_bytes([bytes[10], bytes[11]]),
        schema_hash: u64::from_le_bytes(bytes[12..20].try_into().unwrap_or([0; 8])),
    };
    if header.log_version != LOG_VERSION {
        return Err(fmt_err(
            8,
            None,
            format!(
                "log layout version {} (this build reads version {LOG_VERSION})",
                header.log_version
            ),
        ));
    }
    let mut log = Log { header, meta: None, records: Vec::new() };
    let mut at = HEADER_LEN;
    let mut index: u64 = 0;
    loop {
        if at == bytes.len() {
            return Err(fmt_err(
                at,
                Some(index),
                format!(
                    "the log is cut short: it ends after {index} records without its end record \
                     (its writer was killed, or the file was truncated)"
                ),
            ));
        }
        let Some(head) = bytes.get(at..at + RECORD_HEAD_LEN) else {
            return Err(fmt_err(
                at,
                Some(index),
                format!(
                    "the log is cut short: truncated record head ({} of {RECORD_HEAD_LEN} bytes)",
                    bytes.len() - at
                ),
            ));
        };
        let tick_us = u64::from_le_bytes(head[..8].try_into().unwrap_or([0; 8]));
        let Some(kind) = RecordKind::from_code(head[8]) else {
            return Err(fmt_err(
                at + 8,
                Some(index),
                format!("damaged: unknown record kind {}", head[8]),
            ));
        };
        let len = usize::from(u16::from_le_bytes([head[9], head[10]]));
        if !kind.len_ok(len) {
            return Err(fmt_err(
                at + 9,
                Some(index),
                format!("damaged: length {len} is invalid for a record of kind {kind:?}"),
            ));
        }
        let start = at + RECORD_HEAD_LEN;
        let end = start + len;
        let Some(stored) = bytes.get(end..end + RECORD_CRC_LEN) else {
            return Err(fmt_err(
                start,
                Some(index),
                format!(
                    "the log is cut short: truncated record ({} of {} bytes after its head)",
                    bytes.len() - start,
                    len + RECORD_CRC_LEN
                ),
            ));
        };
        let data = &bytes[start..end];
        let stored = u32::from_le_bytes(stored.try_into().unwrap_or([0; 4]));
        if CRC32.checksum(&bytes[at..end]) != stored {
            return Err(fmt_err(
                at,
                Some(index),
                format!(
                    "damaged: the record's checksum does not match its {} bytes (the file was \
                     altered after it was written)",
                    RECORD_HEAD_LEN + len
                ),
            ));
        }
        match kind {
            RecordKind::Frame(_) | RecordKind::Step => {
                log.records.push(Record { tick_us, kind, frame: data.to_vec() })
            }
            RecordKind::Meta if index == 0 => {
                let text = std::str::from_utf8(data).map_err(|e| {
                    fmt_err(start, Some(index), format!("the description is not UTF-8: {e}"))
                })?;
                log.meta = Some(text.to_string());
            }
            RecordKind::Meta => {
                return Err(fmt_err(
                    at,
                    Some(index),
                    "a description after the first record".into(),
                ));
            }
            RecordKind::End => {
                let count = u64::from_le_bytes(data.try_into().unwrap_or([0; 8]));
                if count != index {
                    return Err(fmt_err(
                        at,
                        Some(index),
                        format!("the end record counts {count} records, the log holds {index}"),
                    ));
                }
                let next = end + RECORD_CRC_LEN;
                if next != bytes.len() {
                    return Err(fmt_err(
                        next,
                        Some(index + 1),
                        format!("{} bytes after the end record", bytes.len() - next),
                    ));
                }
                return Ok(log);
            }
        }
        at = end + RECORD_CRC_LEN;
        index += 1;
    }
}

/// Reads and parses the log file at `path`.
pub fn read_file(path: &Path) -> Result<Log, LogError> {
    let mut bytes = Vec::new();
    std::fs::File::open(path)
        .and_then(|mut f| f.read_to_end(&mut bytes))
        .map_err(|source| LogError::Io { path: path.to_path_buf(), source })?;
    parse(&bytes, path)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn crc(bytes: &[u8]) -> [u8; 4] {
        CRC32.checksum(bytes).to_le_bytes()
    }

    fn sample_log() -> Vec<u8> {
        let mut r = Recorder::new(Vec::new(), Some("{}")).unwrap();
        r.record(0, RecordKind::Frame(Direction::ToController), &[2, 7, 0]).unwrap();
        r.record(100_000, RecordKind::Step, &[]).unwrap();
        r.record(100_000, RecordKind::Frame(Direction::ToPlant), &[3, 1, 1, 0]).unwrap();
        assert_eq!(r.records(), 4);
        r.finish().unwrap()
    }

    /// Offsets of the sample log's records (head + data + checksum): meta 20 (11 + 2 + 4),
    /// frame 37 (11 + 3 + 4), step 55 (11 + 4), frame 70 (11 + 4 + 4), end 89 (11 + 8 + 4), 112
    /// bytes in all.
    const AT: [usize; 6] = [20, 37, 55, 70, 89, 112];

    #[test]
    fn golden_bytes_of_a_small_log() {
        let bytes = sample_log();
        let mut expected = Vec::new();
        expected.extend_from_slice(b"DPHILLOG");
        expected.extend_from_slice(&2u16.to_le_bytes());
        expected.extend_from_slice(&protocol::PROTOCOL_VERSION.to_le_bytes());
        expected.extend_from_slice(&protocol::schema_hash().to_le_bytes());
        let records: [&[u8]; 5] = [
            &[0, 0, 0, 0, 0, 0, 0, 0, 3, 2, 0, b'{', b'}'],
            &[0, 0, 0, 0, 0, 0, 0, 0, 0, 3, 0, 2, 7, 0],
            &[0xA0, 0x86, 0x01, 0, 0, 0, 0, 0, 2, 0, 0],
            &[0xA0, 0x86, 0x01, 0, 0, 0, 0, 0, 1, 4, 0, 3, 1, 1, 0],
            &[0, 0, 0, 0, 0, 0, 0, 0, 4, 8, 0, 4, 0, 0, 0, 0, 0, 0, 0],
        ];
        for r in records {
            expected.extend_from_slice(r);
            expected.extend_from_slice(&crc(r));
        }
        assert_eq!(bytes, expected);
        assert_eq!(bytes.len(), AT[5]);
    }

    #[test]
    fn round_trip() {
        let log = parse(&sample_log(), Path::new("x.log")).unwrap();
        assert_eq!(log.header, LogHeader::current());
        assert_eq!(log.meta.as_deref(), Some("{}"));
        assert_eq!(log.records.len(), 3);
        assert_eq!(
            log.records[1],
            Record { tick_us: 100_000, kind: RecordKind::Step, frame: vec![] }
        );
        assert_eq!(log.records[2].frame, vec![3, 1, 1, 0]);
    }

    #[test]
    fn every_corruption_is_named_with_offset_and_record() {
        let good = sample_log();
        let p = Path::new("run.log");
        let msg = |b: &[u8]| parse(b, p).unwrap_err().to_string();
        assert!(msg(&good[..5]).contains("too short"), "{}", msg(&good[..5]));
        let mut bad = good.clone();
        bad[0] = b'X';
        assert!(msg(&bad).starts_with("run.log: byte 0 (header): not a hil log"), "{}", msg(&bad));
        let mut bad = good.clone();
        bad[8] = 9;
        assert!(msg(&bad).contains("layout version 9"), "{}", msg(&bad));
        // Cut in the middle of the last frame record.
        let m = msg(&good[..AT[4] - 2]);
        assert!(m.contains("(record 3)") && m.contains("cut short: truncated record"), "{m}");
        // Cut in the middle of a record head.
        let m = msg(&good[..AT[1] + 5]);
        assert!(m.contains("byte 37 (record 1)") && m.contains("truncated record head"), "{m}");
        // Cut between two records: every record whole, the end record missing.
        let m = msg(&good[..AT[4]]);
        assert!(m.contains("byte 89 (record 4)") && m.contains("without its end record"), "{m}");
        // A header alone is a log cut short too, not an empty run.
        let m = msg(&good[..HEADER_LEN]);
        assert!(m.contains("after 0 records without its end record"), "{m}");
        let mut bad = good.clone();
        bad[AT[1] + 8] = 7;
        assert!(msg(&bad).contains("damaged: unknown record kind 7"), "{}", msg(&bad));
        let mut bad = good.clone();
        bad[AT[2] + 9] = 1; // the step record claims a frame
        assert!(msg(&bad).contains("invalid for a record of kind Step"), "{}", msg(&bad));
        // One flipped bit in a frame: damage, located at its record.
        let mut bad = good.clone();
        bad[AT[3] + 12] ^= 0x04;
        let m = msg(&bad);
        assert!(m.contains("byte 70 (record 3): damaged: the record's checksum"), "{m}");
        let mut bad = good;
        bad.push(0);
        assert!(msg(&bad).contains("1 bytes after the end record"), "{}", msg(&bad));
    }

    #[test]
    fn writer_refuses_records_it_could_not_read_back() {
        let mut r = Recorder::new(Vec::new(), None).unwrap();
        assert!(r.record(0, RecordKind::Step, &[1]).is_err());
        assert!(r.record(0, RecordKind::Frame(Direction::ToPlant), &[]).is_err());
        assert!(r.record(0, RecordKind::Frame(Direction::ToPlant), &[1; 300]).is_err());
        assert!(r.record(0, RecordKind::End, &[0; 8]).is_err());
        assert!(r.record(0, RecordKind::Meta, b"{}").is_err());
        assert_eq!(r.records(), 0);
        let log = parse(&r.finish().unwrap(), Path::new("empty.log")).unwrap();
        assert!(log.meta.is_none() && log.records.is_empty());
    }

    #[test]
    fn missing_file_names_the_path() {
        let e = read_file(Path::new("/nonexistent/dir/run.log")).unwrap_err().to_string();
        assert!(e.starts_with("/nonexistent/dir/run.log: "), "{e}");
    }
}
