//! The wire protocol between the DP plant (or a real vessel's I/O), the controller and the
//! operator: the project's interface control document.
//!
//! `no_std`, no `alloc`: the same crate builds for the Cortex-M4F firmware and for the host.
//!
//! # Messages
//!
//! Messages are grouped by direction: [`ToController`] (sensor samples, thruster feedback,
//! operator commands, handshake, heartbeat) and [`ToPlant`] (actuator commands, handshake reply,
//! heartbeat). Units are SI and time is an integer tick in microseconds; see [`messages`].
//!
//! # Frame layout
//!
//! One frame on a byte link (UART, socket, shared-memory slice) is, byte by byte:
//!
//! ```text
//! frame   = COBS( payload ‖ crc ) ‖ 0x00
//! payload = postcard encoding of one ToController or ToPlant value, 1..=256 bytes
//! crc     = CRC-32/ISO-HDLC of payload (zlib's crc32), 4 bytes, little-endian
//! ```
//!
//! - **COBS** is Cheshire & Baker's consistent-overhead byte stuffing: each block starts with a
//!   code byte `c` (1..=255) followed by `c − 1` non-zero data bytes; a code below 255 stands for a
//!   zero after its data bytes, except at the end of the frame. A block of 255 ends without an
//!   implied zero. Any standard COBS decoder (Python's `cobs.cobs.decode`) reads it.
//! - The **delimiter** is a single `0x00`, which never occurs inside a frame.
//! - The **CRC** covers the payload only and is appended least significant byte first. It is the
//!   CRC of IEEE 802.3: polynomial 0x04C11DB7 (reflected 0xEDB88320), init 0xFFFFFFFF, reflected
//!   in and out, final XOR 0xFFFFFFFF; `crc32(b"123456789") == 0xCBF43926`.
//! - The **maximum frame length**, delimiter included, is [`MAX_FRAME_LEN`] = 263 bytes; the
//!   maximum payload is [`MAX_PAYLOAD_LEN`] = 256 bytes.
//!
//! The payload is postcard 1.x: an enum is a varint variant index (declaration order, from 0)
//! followed by its content; a struct is its fields in declaration order with no names or lengths;
//! `u16`/`u32`/`u64` are LEB128 varints (7 bits a byte, least significant group first, high bit =
//! more); `f32` is 4 bytes IEEE-754 little-endian; `bool` one byte 0/1; `Option` one byte 0 (None)
//! or 1 followed by the value; a `heapless::Vec` is a varint length followed by its elements; a
//! fixed array `[f32; 3]` is its three elements with no length. A reader in another language needs
//! nothing more than this, the field order in [`messages`], a COBS decoder and a CRC-32.
//!
//! # Handshake
//!
//! Each side's first message is a [`Hello`] with [`PROTOCOL_VERSION`], [`schema_hash`] and its
//! [`Role`]. The receiver calls [`Hello::check`], which names what differs; the controller answers
//! with a [`HelloReply`] that carries its result and its configuration digest.
//!
//! # Configuration load
//!
//! After the handshake the plant (the DP computer's host) may load the controller's
//! configuration: the postcard encoding of `controller::ControllerConfig`, cut into
//! [`ConfigChunk`]s of at most [`CONFIG_CHUNK_LEN`] bytes sent in order from offset 0, each
//! carrying the whole encoding's length and its digest (`ControllerConfig::digest`). When the last
//! chunk is in, the controller decodes the bytes, recomputes the digest, and only if it matches
//! builds (and checks) the new controller; it answers with a [`ConfigReply`] saying whether it now
//! runs that configuration or why not ([`ConfigRefusal`]). A controller that is never sent one
//! runs its built-in configuration.
//!
//! # Example
//!
//! ```
//! use protocol::{decode_frame, encode_frame, Setpoint, ToController, MAX_FRAME_LEN};
//! let msg = ToController::Setpoint(Setpoint { north_m: 10.0, east_m: -5.0, heading_rad: 0.5 });
//! let mut buf = [0u8; MAX_FRAME_LEN];
//! let frame = encode_frame(&msg, &mut buf).unwrap();
//! assert_eq!(*frame.last().unwrap(), 0);
//! let mut rx = [0u8; MAX_FRAME_LEN];
//! rx[..frame.len()].copy_from_slice(frame);
//! let back: ToController = decode_frame(&mut rx[..frame.len()]).unwrap();
//! assert_eq!(back, msg);
//! ```
#![cfg_attr(not(any(test, feature = "std")), no_std)]
#![cfg_attr(not(test), deny(clippy::unwrap_used, clippy::expect_used, clippy::panic))]

mod accumulator;
mod error;
mod fnv;
mod frame;
pub mod messages;
mod ser;

pub use accumulator::FrameAccumulator;
pub use error::Error;
pub use fnv::Fnv1a64;
pub use frame::{
    CRC_LEN, CRC32, MAX_FRAME_LEN, MAX_PAYLOAD_LEN, cobs_max_encoded_len, crc32, decode_frame,
    decode_payload, encode_frame, unframe,
};
pub use messages::*;
pub use ser::to_slice;

/// Version of this protocol. Bumped on every deliberate change of a message layout.
pub const PROTOCOL_VERSION: u16 = 3;

/// A 64-bit FNV-1a hash of the postcard schema of both message directions (type names, field
/// names and types, variant order). Any change of a message layout changes it, so two builds that
/// disagree about the layout are caught at the handshake even if the version was not bumped.
pub const fn schema_hash() -> u64 {
    u64::from_le_bytes(
        postcard_schema::key::hash::fnv1a64::hash_ty_path::<(ToController, ToPlant)>(
            "dp-hil/protocol",
        ),
    )
}

impl Hello {
    /// This build's `Hello` for `role`.
    pub const fn new(role: Role) -> Self {
        Hello { version: PROTOCOL_VERSION, schema_hash: schema_hash(), role }
    }

    /// Checks a peer's `Hello` against this build, expecting the peer in role `expected`.
    /// The error names what differs: version first, then schema, then role.
    pub fn check(&self, expected: Role) -> Result<(), Error> {
        if self.version != PROTOCOL_VERSION {
            return Err(Error::VersionMismatch { ours: PROTOCOL_VERSION, theirs: self.version });
        }
        if self.schema_hash != schema_hash() {
            return Err(Error::SchemaMismatch { ours: schema_hash(), theirs: self.schema_hash });
        }
        if self.role != expected {
            return Err(Error::RoleMismatch { expected, got: self.role });
        }
        Ok(())
    }
}

impl HandshakeResult {
    /// The result a [`HelloReply`] carries for the outcome of [`Hello::check`].
    pub fn from_check(check: Result<(), Error>) -> Self {
        match check {
            Ok(()) => HandshakeResult::Accepted,
            Err(Error::VersionMismatch { .. }) => HandshakeResult::VersionMismatch,
            Err(Error::RoleMismatch { .. }) => HandshakeResult::RoleMismatch,
            Err(_) => HandshakeResult::SchemaMismatch,
        }
    }
}

impl HelloReply {
    /// The controller's reply to the plant's `peer` [`Hello`]: this build's identity in
    /// [`Role::Controller`], the verdict of [`Hello::check`] on `peer` (expected in
    /// [`Role::Plant`]), and the digest of the configuration the controller runs (zero when it
    /// computes none).
    pub fn answering(peer: &Hello, config_digest: u64) -> Self {
        HelloReply {
            hello: Hello::new(Role::Controller),
            result: HandshakeResult::from_check(peer.check(Role::Plant)),
            config_digest,
        }
    }

    /// `true` when the peer was accepted.
    pub fn accepted(&self) -> bool {
        self.result == HandshakeResult::Accepted
    }
}

impl ToController {
    /// Encodes this message as one frame into `buf` (see [`encode_frame`]).
    pub fn encode_frame<'a>(&self, buf: &'a mut [u8]) -> Result<&'a [u8], Error> {
        encode_frame(self, buf)
    }

    /// Decodes one frame (see [`decode_frame`]).
    pub fn decode_frame(frame: &mut [u8]) -> Result<Self, Error> {
        decode_frame(frame)
    }
}

impl ToPlant {
    /// Encodes this message as one frame into `buf` (see [`encode_frame`]).
    pub fn encode_frame<'a>(&self, buf: &'a mut [u8]) -> Result<&'a [u8], Error> {
        encode_frame(self, buf)
    }

    /// Decodes one frame (see [`decode_frame`]).
    pub fn decode_frame(frame: &mut [u8]) -> Result<Self, Error> {
        decode_frame(frame)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hello_check_names_what_differs() {
        let ok = Hello::new(Role::Plant);
        assert_eq!(ok.check(Role::Plant), Ok(()));
        let e = ok.check(Role::Controller).unwrap_err();
        assert_eq!(e, Error::RoleMismatch { expected: Role::Controller, got: Role::Plant });
        let old = Hello { version: PROTOCOL_VERSION + 1, ..ok };
        let e = old.check(Role::Plant).unwrap_err();
        assert!(format!("{e}").contains(&format!("v{}", PROTOCOL_VERSION + 1)), "{e}");
        let other = Hello { schema_hash: 42, ..ok };
        let e = other.check(Role::Plant).unwrap_err();
        assert!(format!("{e}").contains("0x000000000000002a"), "{e}");
        assert_eq!(HandshakeResult::from_check(Err(e)), HandshakeResult::SchemaMismatch);
    }

    #[test]
    fn hello_reply_answers_the_plant_only() {
        let r = HelloReply::answering(&Hello::new(Role::Plant), 7);
        assert_eq!(r.hello, Hello::new(Role::Controller));
        assert!(r.accepted() && r.config_digest == 7);
        let r = HelloReply::answering(&Hello::new(Role::Controller), 7);
        assert_eq!(r.result, HandshakeResult::RoleMismatch);
        assert!(!r.accepted());
    }

    #[test]
    fn every_alarm_bit_has_its_own_name() {
        let names: std::vec::Vec<&str> = (0..14).map(|i| alarm::name(1 << i)).collect();
        assert!(names.iter().all(|&n| n != "UNKNOWN"), "{names:?}");
        assert!(names.iter().enumerate().all(|(i, n)| !names[..i].contains(n)), "{names:?}");
        assert_eq!(alarm::name(alarm::CAPACITY), "CAPACITY");
        assert_eq!(alarm::name(alarm::THRUSTER_DEGRADED), "THRUSTER_DEGRADED");
        assert_eq!(alarm::name(1 << 14), "UNKNOWN");
    }

    #[test]
    fn every_status_bit_has_its_own_name() {
        let names: std::vec::Vec<&str> = (0..7).map(|i| status::name(1 << i)).collect();
        assert!(names.iter().all(|&n| n != "UNKNOWN"), "{names:?}");
        assert!(names.iter().enumerate().all(|(i, n)| !names[..i].contains(n)), "{names:?}");
        assert_eq!(status::name(status::SATURATED), "SATURATED");
        assert_eq!(status::name(1 << 7), "UNKNOWN");
    }

    #[test]
    fn schema_hash_is_not_trivial() {
        assert_ne!(schema_hash(), 0);
        // Hashing only one direction gives a different key: the hash covers both.
        let one = u64::from_le_bytes(postcard_schema::key::hash::fnv1a64::hash_ty_path::<
            ToController,
        >("dp-hil/protocol"));
        assert_ne!(one, schema_hash());
    }

    #[test]
    fn max_frame_len_is_documented_value() {
        assert_eq!(MAX_FRAME_LEN, 263);
    }
}
