//! The one error type of the protocol crate.

use core::fmt;

use crate::messages::Role;

/// Everything that can go wrong encoding, framing, decoding or handshaking.
///
/// Small and `Copy`, so that firmware can store and report it without allocation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Error {
    /// The caller's output buffer is too small for the encoded frame.
    BufferTooSmall,
    /// The message does not fit in [`crate::MAX_PAYLOAD_LEN`] bytes (encoding) or a received frame
    /// is longer than [`crate::MAX_FRAME_LEN`] (decoding).
    TooLong,
    /// The frame is too short to hold a payload and its CRC.
    Truncated,
    /// The COBS encoding is invalid (a code byte points past the end, or a zero inside the frame).
    Cobs,
    /// The CRC-32 over the payload does not match.
    Crc,
    /// The payload is not a valid postcard encoding of the expected message type.
    Deserialize,
    /// The payload decoded, but bytes were left over after the message.
    TrailingBytes,
    /// postcard could not serialise the message.
    Serialize,
    /// The peer speaks another protocol version.
    VersionMismatch {
        /// This build's [`crate::PROTOCOL_VERSION`].
        ours: u16,
        /// The peer's.
        theirs: u16,
    },
    /// The versions match but the message layouts differ (the builds are out of step).
    SchemaMismatch {
        /// This build's [`crate::schema_hash`].
        ours: u64,
        /// The peer's.
        theirs: u64,
    },
    /// The peer announced a role this side does not talk to.
    RoleMismatch {
        /// The role this side expected.
        expected: Role,
        /// The role the peer announced.
        got: Role,
    },
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::BufferTooSmall => write!(f, "output buffer too small for the frame"),
            Error::TooLong => write!(
                f,
                "frame too long (payload limit {} bytes, frame limit {} bytes)",
                crate::MAX_PAYLOAD_LEN,
                crate::MAX_FRAME_LEN
            ),
            Error::Truncated => {
                write!(f, "frame truncated: shorter than a payload byte and its CRC-32")
            }
            Error::Cobs => write!(f, "invalid COBS encoding"),
            Error::Crc => write!(f, "CRC-32 mismatch"),
            Error::Deserialize => write!(f, "payload is not a valid postcard message"),
            Error::TrailingBytes => write!(f, "payload has bytes after the message"),
            Error::Serialize => write!(f, "message could not be serialised"),
            Error::VersionMismatch { ours, theirs } => {
                write!(f, "protocol version mismatch: this side speaks v{ours}, the peer v{theirs}")
            }
            Error::SchemaMismatch { ours, theirs } => write!(
                f,
                "schema mismatch at the same protocol version: this side's schema hash is \
                 {ours:#018x}, the peer's {theirs:#018x} (rebuild both sides from the same source)"
            ),
            Error::RoleMismatch { expected, got } => {
                write!(f, "role mismatch: expected a {expected:?} peer, got a {got:?}")
            }
        }
    }
}

impl core::error::Error for Error {}
