//! Golden byte vectors: one frame of each message kind, committed in `golden/frames.txt`, so that
//! any change to the wire layout is deliberate. To accept a deliberate change (and bump
//! `PROTOCOL_VERSION`), run `GOLDEN_UPDATE=1 cargo test -p protocol --test golden` and commit.

mod common;

use common::{Msg, samples};
use protocol::{MAX_FRAME_LEN, ToController, ToPlant, decode_frame};

const GOLDEN: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/golden/frames.txt");

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

fn unhex(s: &str) -> Vec<u8> {
    (0..s.len()).step_by(2).map(|i| u8::from_str_radix(&s[i..i + 2], 16).unwrap()).collect()
}

fn current() -> String {
    let mut out = format!(
        "# protocol v{} schema {:#018x}\n# name frame-hex (COBS(postcard payload ++ crc32 le) ++ 00)\n",
        protocol::PROTOCOL_VERSION,
        protocol::schema_hash()
    );
    for (name, msg) in samples() {
        let mut buf = [0u8; MAX_FRAME_LEN];
        let frame = msg.encode(&mut buf).unwrap();
        out.push_str(&format!("{name} {}\n", hex(frame)));
    }
    out
}

#[test]
fn frames_match_the_committed_golden_vectors() {
    let now = current();
    if std::env::var_os("GOLDEN_UPDATE").is_some() {
        std::fs::write(GOLDEN, &now).unwrap();
        return;
    }
    let committed = std::fs::read_to_string(GOLDEN).expect("golden/frames.txt is committed");
    for (want, got) in committed.lines().zip(now.lines()) {
        assert_eq!(got, want, "wire layout changed; see the header of tests/golden.rs");
    }
    assert_eq!(committed.lines().count(), now.lines().count(), "number of golden vectors changed");
}

#[test]
fn golden_frames_decode_to_the_sample_messages() {
    let committed = std::fs::read_to_string(GOLDEN).unwrap();
    let samples = samples();
    let mut seen = 0;
    for line in committed.lines().filter(|l| !l.starts_with('#')) {
        let (name, h) = line.split_once(' ').unwrap();
        let mut frame = unhex(h);
        let (_, want) = samples.iter().find(|(n, _)| *n == name).unwrap();
        let got = match want {
            Msg::C(_) => Msg::C(decode_frame::<ToController>(&mut frame).unwrap()),
            Msg::P(_) => Msg::P(decode_frame::<ToPlant>(&mut frame).unwrap()),
        };
        assert_eq!(&got, want, "{name}");
        seen += 1;
    }
    assert_eq!(seen, samples.len());
}

/// A hand-decoded vector, independent of our encoder: the heartbeat to the plant, byte by byte
/// as the crate documentation describes the layout.
#[test]
fn heartbeat_layout_by_hand() {
    // postcard: ToPlant variant 2 (Heartbeat), Role variant 1 (Controller), tick_us = 42 (varint).
    let payload = [0x02u8, 0x01, 0x2a];
    let crc = protocol::crc32(&payload).to_le_bytes();
    let mut body = payload.to_vec();
    body.extend_from_slice(&crc);
    assert!(!body.contains(&0), "this vector was chosen to have no zero bytes");
    // COBS of a block of 7 non-zero bytes: code 8 then the bytes; then the delimiter.
    let mut frame = vec![0x08];
    frame.extend_from_slice(&body);
    frame.push(0);
    let msg = decode_frame::<ToPlant>(&mut frame.clone()).unwrap();
    assert_eq!(
        msg,
        ToPlant::Heartbeat(protocol::Heartbeat { role: protocol::Role::Controller, tick_us: 42 })
    );
    let mut buf = [0u8; MAX_FRAME_LEN];
    assert_eq!(msg.encode_frame(&mut buf).unwrap(), &frame[..]);
}
