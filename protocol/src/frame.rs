//! Byte framing: postcard payload, CRC-32 trailer, COBS, zero delimiter.
//!
//! See the crate documentation for the byte layout.

use serde::{Serialize, de::DeserializeOwned};

use crate::Error;

/// Largest postcard payload of any message (bytes). The largest message, a full
/// [`crate::ConfigChunk`], is at most 243 bytes; a full [`crate::ActuatorCommand`] with eight
/// thrusters about 110.
pub const MAX_PAYLOAD_LEN: usize = 256;
/// Length of the CRC-32 trailer (bytes).
pub const CRC_LEN: usize = 4;
/// Largest COBS-encoded frame including its zero delimiter (bytes).
pub const MAX_FRAME_LEN: usize = cobs_max_encoded_len(MAX_PAYLOAD_LEN + CRC_LEN) + 1;

/// The CRC used: CRC-32/ISO-HDLC (the CRC-32 of IEEE 802.3 and zlib's `crc32`): polynomial
/// 0x04C11DB7 reflected, initial value 0xFFFFFFFF, final XOR 0xFFFFFFFF. Check value of the
/// ASCII string `123456789`: 0xCBF43926.
pub const CRC32: crc::Crc<u32> = crc::Crc::<u32>::new(&crc::CRC_32_ISO_HDLC);

/// The CRC-32 of `data`, as zlib's `crc32(data)` computes it.
pub fn crc32(data: &[u8]) -> u32 {
    CRC32.checksum(data)
}

/// Worst-case length of the COBS encoding of `n` bytes (without the delimiter): one overhead byte
/// per started run of 254 bytes.
pub const fn cobs_max_encoded_len(n: usize) -> usize {
    n + n / 254 + 1
}

/// COBS-encodes `src` into `dst` (no delimiter written). Returns the encoded length.
fn cobs_encode(src: &[u8], dst: &mut [u8]) -> Result<usize, Error> {
    let mut code_idx = 0usize;
    let mut out = 1usize;
    let mut code: u8 = 1;
    if dst.is_empty() {
        return Err(Error::BufferTooSmall);
    }
    for (i, &byte) in src.iter().enumerate() {
        if byte == 0 {
            *dst.get_mut(code_idx).ok_or(Error::BufferTooSmall)? = code;
            code_idx = out;
            out += 1;
            code = 1;
        } else {
            *dst.get_mut(out).ok_or(Error::BufferTooSmall)? = byte;
            out += 1;
            code += 1;
            if code == 0xFF {
                *dst.get_mut(code_idx).ok_or(Error::BufferTooSmall)? = code;
                if i + 1 == src.len() {
                    // A full block that ends the input needs no closing code byte.
                    return Ok(out);
                }
                code_idx = out;
                out += 1;
                code = 1;
            }
        }
    }
    *dst.get_mut(code_idx).ok_or(Error::BufferTooSmall)? = code;
    Ok(out)
}

/// COBS-decodes `buf` in place (it must not contain the delimiter). Returns the decoded length.
/// Every access is checked: a malformed frame is [`Error::Cobs`], never a panic.
fn cobs_decode_in_place(buf: &mut [u8]) -> Result<usize, Error> {
    let len = buf.len();
    let mut read = 0usize;
    let mut write = 0usize;
    while let Some(&code) = buf.get(read) {
        if code == 0 {
            return Err(Error::Cobs);
        }
        read += 1;
        let run = usize::from(code) - 1;
        if read + run > len {
            return Err(Error::Cobs);
        }
        for _ in 0..run {
            let b = *buf.get(read).ok_or(Error::Cobs)?;
            if b == 0 {
                return Err(Error::Cobs);
            }
            *buf.get_mut(write).ok_or(Error::Cobs)? = b;
            write += 1;
            read += 1;
        }
        // A code below 0xFF stands for a zero after its run, except at the very end.
        if code != 0xFF && read < len {
            *buf.get_mut(write).ok_or(Error::Cobs)? = 0;
            write += 1;
        }
    }
    Ok(write)
}

/// Encodes `msg` as one complete frame (including the trailing zero delimiter) into `buf` and
/// returns the part of `buf` that holds it. Allocation-free.
///
/// `buf` of [`MAX_FRAME_LEN`] bytes always suffices.
pub fn encode_frame<'a, T: Serialize>(msg: &T, buf: &'a mut [u8]) -> Result<&'a [u8], Error> {
    let mut body = [0u8; MAX_PAYLOAD_LEN + CRC_LEN];
    // `crate::ser` writes postcard's bytes with checked writes (no panic path; see there).
    let payload = body.get_mut(..MAX_PAYLOAD_LEN).ok_or(Error::BufferTooSmall)?;
    let payload_len = crate::ser::to_slice(msg, payload)?;
    let crc = crc32(body.get(..payload_len).ok_or(Error::TooLong)?).to_le_bytes();
    let body_len = payload_len + CRC_LEN;
    body.get_mut(payload_len..body_len).ok_or(Error::TooLong)?.copy_from_slice(&crc);
    let n = cobs_encode(body.get(..body_len).ok_or(Error::TooLong)?, buf)?;
    *buf.get_mut(n).ok_or(Error::BufferTooSmall)? = 0;
    buf.get(..=n).ok_or(Error::BufferTooSmall)
}

/// Checks and strips the framing of one frame in place and returns the postcard payload.
///
/// `frame` is the COBS-encoded bytes, with or without the one trailing zero delimiter. The buffer's
/// contents are overwritten by the decoding.
pub fn unframe(frame: &mut [u8]) -> Result<&[u8], Error> {
    let end = match frame.last() {
        Some(0) => frame.len() - 1,
        Some(_) => frame.len(),
        None => return Err(Error::Truncated),
    };
    let frame = frame.get_mut(..end).ok_or(Error::Truncated)?;
    if frame.len() > MAX_FRAME_LEN - 1 {
        return Err(Error::TooLong);
    }
    let n = cobs_decode_in_place(frame)?;
    if n < CRC_LEN + 1 {
        return Err(Error::Truncated);
    }
    let decoded = frame.get(..n).ok_or(Error::Cobs)?;
    let (payload, crc) = decoded.split_at_checked(n - CRC_LEN).ok_or(Error::Truncated)?;
    let crc: [u8; CRC_LEN] = crc.try_into().map_err(|_| Error::Truncated)?;
    if crc32(payload) != u32::from_le_bytes(crc) {
        return Err(Error::Crc);
    }
    Ok(payload)
}

/// Decodes one frame (see [`unframe`]) into a message of type `T`. Allocation-free; the buffer's
/// contents are overwritten.
pub fn decode_frame<T: DeserializeOwned>(frame: &mut [u8]) -> Result<T, Error> {
    decode_payload(unframe(frame)?)
}

/// Decodes a postcard payload that must be exactly one value of type `T` (no bytes left over).
/// Allocation-free.
pub fn decode_payload<T: DeserializeOwned>(payload: &[u8]) -> Result<T, Error> {
    match postcard::take_from_bytes::<T>(payload) {
        Ok((msg, [])) => Ok(msg),
        Ok(_) => Err(Error::TrailingBytes),
        Err(_) => Err(Error::Deserialize),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crc_check_value_is_the_iso_hdlc_one() {
        assert_eq!(crc32(b"123456789"), 0xCBF4_3926);
    }

    /// Vectors from Cheshire & Baker's paper and the Wikipedia table of COBS examples.
    #[test]
    fn cobs_reference_vectors() {
        let cases: &[(&[u8], &[u8])] = &[
            (&[0x00], &[0x01, 0x01]),
            (&[0x00, 0x00], &[0x01, 0x01, 0x01]),
            (&[0x00, 0x11, 0x00], &[0x01, 0x02, 0x11, 0x01]),
            (&[0x11, 0x22, 0x00, 0x33], &[0x03, 0x11, 0x22, 0x02, 0x33]),
            (&[0x11, 0x22, 0x33, 0x44], &[0x05, 0x11, 0x22, 0x33, 0x44]),
            (&[0x11, 0x00, 0x00, 0x00], &[0x02, 0x11, 0x01, 0x01, 0x01]),
        ];
        for (raw, enc) in cases {
            let mut out = [0u8; 16];
            let n = cobs_encode(raw, &mut out).unwrap();
            assert_eq!(&out[..n], *enc, "encoding {raw:02x?}");
            let mut back = [0u8; 16];
            back[..n].copy_from_slice(enc);
            let m = cobs_decode_in_place(&mut back[..n]).unwrap();
            assert_eq!(&back[..m], *raw, "decoding {enc:02x?}");
        }
    }

    #[test]
    fn cobs_long_runs_use_0xff_blocks() {
        // 254 non-zero bytes: one 0xFF block and nothing after it (Wikipedia's example 9).
        let raw: [u8; 254] = core::array::from_fn(|i| (i + 1) as u8);
        let mut out = [0u8; 300];
        let n = cobs_encode(&raw, &mut out).unwrap();
        assert_eq!(out[0], 0xFF);
        assert_eq!(n, 255);
        // 255 non-zero bytes: a 0xFF block, then a block of one (Wikipedia's example 10).
        let raw2: [u8; 255] = core::array::from_fn(|i| (i + 2) as u8 | 1);
        let mut out2 = [0u8; 300];
        let n2 = cobs_encode(&raw2, &mut out2).unwrap();
        assert_eq!((out2[0], out2[255], n2), (0xFF, 0x02, 257));
        let m2 = cobs_decode_in_place(&mut out2[..n2]).unwrap();
        assert_eq!(&out2[..m2], &raw2[..]);
        assert!(n <= cobs_max_encoded_len(raw.len()));
        let m = cobs_decode_in_place(&mut out[..n]).unwrap();
        assert_eq!(&out[..m], &raw[..]);
    }
}
