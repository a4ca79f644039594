//! The decoder meets garbage: several million random and mutated inputs, decoded without a panic,
//! and every single-bit flip of every golden frame rejected.

mod common;

use common::{XorShift, samples};
use protocol::{Error, FrameAccumulator, MAX_FRAME_LEN, ToController, ToPlant, decode_frame};

/// Decodes `bytes` both ways and through the accumulator; must never panic.
fn decode_everything(bytes: &[u8], acc: &mut FrameAccumulator) -> usize {
    let mut ok = 0;
    ok += usize::from(decode_frame::<ToController>(&mut bytes.to_vec()).is_ok());
    ok += usize::from(decode_frame::<ToPlant>(&mut bytes.to_vec()).is_ok());
    let mut rest = bytes;
    while let Some(frame) = acc.feed(&mut rest) {
        if let Ok(f) = frame {
            let mut copy = f.to_vec();
            ok += usize::from(decode_frame::<ToController>(f).is_ok());
            ok += usize::from(decode_frame::<ToPlant>(&mut copy).is_ok());
        }
    }
    ok
}

#[test]
fn millions_of_random_inputs_do_not_panic() {
    let mut rng = XorShift(0x9E37_79B9_7F4A_7C15);
    let mut acc = FrameAccumulator::<MAX_FRAME_LEN>::new();
    let mut buf = vec![0u8; MAX_FRAME_LEN + 64];
    let mut accepted = 0;
    const N: usize = 2_000_000;
    for _ in 0..N {
        let len = rng.below(buf.len());
        for b in &mut buf[..len] {
            // Bias towards small values so that short varints and valid enum tags are common.
            let r = rng.next_u64();
            *b = if r & 3 == 0 { (r >> 8) as u8 & 7 } else { (r >> 8) as u8 };
        }
        accepted += decode_everything(&buf[..len], &mut acc);
    }
    // Random bytes essentially never carry a valid CRC-32: 2^-32 per try.
    assert!(accepted < 4, "{accepted} random inputs decoded");
}

#[test]
fn millions_of_mutated_frames_do_not_panic() {
    let mut rng = XorShift(0xD1B5_4A32_D192_ED03);
    let mut acc = FrameAccumulator::<MAX_FRAME_LEN>::new();
    let frames: Vec<Vec<u8>> = samples()
        .iter()
        .map(|(_, m)| {
            let mut buf = [0u8; MAX_FRAME_LEN];
            m.encode(&mut buf).unwrap().to_vec()
        })
        .collect();
    const N: usize = 2_000_000;
    for i in 0..N {
        let mut f = frames[i % frames.len()].clone();
        match rng.below(6) {
            0 => {
                let n = 1 + rng.below(4);
                for _ in 0..n {
                    let at = rng.below(f.len());
                    f[at] ^= 1 << rng.below(8);
                }
            }
            1 => f.truncate(rng.below(f.len())),
            2 => {
                let at = rng.below(f.len() + 1);
                f.insert(at, rng.next_u64() as u8);
            }
            3 => {
                let at = rng.below(f.len());
                f.remove(at);
            }
            4 => {
                let at = rng.below(f.len());
                f[at] = rng.next_u64() as u8;
            }
            _ => {
                let other = &frames[rng.below(frames.len())];
                let cut = rng.below(f.len());
                f.truncate(cut);
                f.extend_from_slice(&other[rng.below(other.len())..]);
            }
        }
        decode_everything(&f, &mut acc);
    }
}

#[test]
fn every_single_bit_flip_of_a_valid_frame_is_rejected() {
    let mut flips = 0;
    let mut bits = 0;
    for (name, msg) in samples() {
        let mut buf = [0u8; MAX_FRAME_LEN];
        let frame = msg.encode(&mut buf).unwrap().to_vec();
        bits += 8 * frame.len();
        for byte in 0..frame.len() {
            for bit in 0..8 {
                let mut f = frame.clone();
                f[byte] ^= 1 << bit;
                // Whatever the flip does, the message must not come out (either direction): the
                // frame as given, and also every frame an accumulator would cut from it.
                assert!(
                    decode_frame::<ToController>(&mut f.clone()).is_err(),
                    "{name} byte {byte} bit {bit}"
                );
                assert!(
                    decode_frame::<ToPlant>(&mut f.clone()).is_err(),
                    "{name} byte {byte} bit {bit}"
                );
                let mut acc = FrameAccumulator::<MAX_FRAME_LEN>::new();
                let mut rest = &f[..];
                while let Some(cut) = acc.feed(&mut rest) {
                    if let Ok(cut) = cut {
                        let mut c = cut.to_vec();
                        assert!(
                            decode_frame::<ToController>(cut).is_err(),
                            "{name} byte {byte} bit {bit} (cut)"
                        );
                        assert!(
                            decode_frame::<ToPlant>(&mut c).is_err(),
                            "{name} byte {byte} bit {bit} (cut)"
                        );
                    }
                }
                flips += 1;
            }
        }
    }
    assert_eq!(flips, bits);
    assert!(flips > 2000, "{flips} flips: the samples cover every message kind");
}

#[test]
fn errors_are_specific() {
    let mut buf = [0u8; MAX_FRAME_LEN];
    let (_, msg) = &samples()[2];
    let frame = msg.encode(&mut buf).unwrap().to_vec();
    // A corrupted data byte is a CRC error (byte 5 is inside the first COBS block's data).
    let mut f = frame.clone();
    f[5] ^= 0x40;
    assert_eq!(decode_frame::<ToController>(&mut f), Err(Error::Crc));
    // A zero inside the frame is a COBS error.
    let mut f = frame.clone();
    f[3] = 0;
    assert_eq!(decode_frame::<ToController>(&mut f), Err(Error::Cobs));
    // Too short.
    assert_eq!(decode_frame::<ToController>(&mut [0x02, 0x01, 0x00]), Err(Error::Truncated));
    assert_eq!(decode_frame::<ToController>(&mut []), Err(Error::Truncated));
    // Too long.
    let mut long = vec![0x01u8; MAX_FRAME_LEN + 1];
    assert_eq!(decode_frame::<ToController>(&mut long), Err(Error::TooLong));
    // The right CRC over a payload of the wrong type.
    let mut f = frame.clone();
    assert_eq!(decode_frame::<ToPlant>(&mut f), Err(Error::Deserialize));
}

#[test]
fn display_names_the_problem() {
    let texts: Vec<String> = [Error::Crc, Error::Cobs, Error::Truncated, Error::TooLong]
        .iter()
        .map(|e| e.to_string())
        .collect();
    assert!(texts[0].contains("CRC"));
    assert!(texts[1].contains("COBS"));
    assert!(texts[3].contains("263"));
    let e: &dyn std::error::Error = &Error::Crc;
    assert!(!e.to_string().is_empty());
}
