//! The streaming accumulator: split frames, merged frames, garbage in between.

mod common;

use common::{Msg, XorShift, samples};
use protocol::{Error, FrameAccumulator, MAX_FRAME_LEN, ToController, ToPlant, decode_frame};

fn stream() -> (Vec<u8>, Vec<Msg>) {
    let mut bytes = Vec::new();
    let mut msgs = Vec::new();
    for (_, m) in samples() {
        let mut buf = [0u8; MAX_FRAME_LEN];
        bytes.extend_from_slice(m.encode(&mut buf).unwrap());
        msgs.push(m);
    }
    (bytes, msgs)
}

fn decode_any(frame: &mut [u8]) -> Result<Msg, Error> {
    let mut copy = frame.to_vec();
    match decode_frame::<ToController>(frame) {
        Ok(m) => Ok(Msg::C(m)),
        Err(_) => decode_frame::<ToPlant>(&mut copy).map(Msg::P),
    }
}

/// Feeds `bytes` in chunks of random sizes and collects what comes out.
fn run(acc: &mut FrameAccumulator, bytes: &[u8], rng: &mut XorShift) -> (Vec<Msg>, usize) {
    let mut got = Vec::new();
    let mut errors = 0;
    let mut at = 0;
    while at < bytes.len() {
        let n = 1 + rng.below(40).min(bytes.len() - at - 1);
        let mut chunk = &bytes[at..at + n];
        at += n;
        while let Some(frame) = acc.feed(&mut chunk) {
            match frame.and_then(decode_any) {
                Ok(m) => got.push(m),
                Err(_) => errors += 1,
            }
        }
    }
    (got, errors)
}

#[test]
fn split_and_merged_frames_come_out_whole() {
    let (bytes, msgs) = stream();
    let mut rng = XorShift(7);
    for _ in 0..200 {
        let mut acc = FrameAccumulator::new();
        let (got, errors) = run(&mut acc, &bytes, &mut rng);
        assert_eq!(errors, 0);
        assert_eq!(got, msgs);
        assert_eq!(acc.pending(), 0);
    }
}

#[test]
fn byte_by_byte_push_works() {
    let (bytes, msgs) = stream();
    let mut acc: FrameAccumulator = FrameAccumulator::new();
    let mut got = Vec::new();
    for &b in &bytes {
        if let Some(f) = acc.push(b) {
            got.push(decode_any(f.unwrap()).unwrap());
        }
    }
    assert_eq!(got, msgs);
}

#[test]
fn resynchronises_after_garbage() {
    let (frames, msgs) = stream();
    let mut rng = XorShift(99);
    for round in 0..500 {
        // Garbage of random length (possibly with zeros in it, possibly longer than a frame),
        // then a flush zero, then valid frames with more garbage between them.
        let mut bytes = Vec::new();
        let g = rng.below(2 * MAX_FRAME_LEN);
        bytes.extend((0..g).map(|_| rng.next_u64() as u8));
        bytes.push(0);
        bytes.extend_from_slice(&frames);
        for _ in 0..rng.below(30) {
            bytes.push(rng.next_u64() as u8 | 1);
        }
        bytes.push(0);
        bytes.extend_from_slice(&frames);
        let mut acc = FrameAccumulator::new();
        let (got, _errors) = run(&mut acc, &bytes, &mut rng);
        let want: Vec<Msg> = msgs.iter().chain(msgs.iter()).cloned().collect();
        assert_eq!(got, want, "round {round}");
    }
}

#[test]
fn overlong_run_is_reported_once_then_recovers() {
    let (frames, msgs) = stream();
    let mut bytes = vec![0x55u8; 3 * MAX_FRAME_LEN];
    bytes.push(0);
    bytes.extend_from_slice(&frames);
    let mut acc: FrameAccumulator = FrameAccumulator::new();
    let mut rest = &bytes[..];
    let first = acc.feed(&mut rest).unwrap();
    assert_eq!(first.err(), Some(Error::TooLong));
    let mut got = Vec::new();
    while let Some(f) = acc.feed(&mut rest) {
        got.push(decode_any(f.unwrap()).unwrap());
    }
    assert_eq!(got, msgs);
}

#[test]
fn empty_frames_are_skipped() {
    let (frames, msgs) = stream();
    let mut bytes = vec![0u8; 5];
    for chunk in frames.split_inclusive(|&b| b == 0) {
        bytes.extend_from_slice(chunk);
        bytes.extend_from_slice(&[0, 0]);
    }
    let mut acc: FrameAccumulator = FrameAccumulator::new();
    let mut rest = &bytes[..];
    let mut got = Vec::new();
    while let Some(f) = acc.feed(&mut rest) {
        got.push(decode_any(f.unwrap()).unwrap());
    }
    assert_eq!(got, msgs);
}
