//! Property tests: every message round-trips through a frame.

mod common;

use proptest::prelude::*;
use protocol::{MAX_FRAME_LEN, ToController, ToPlant, decode_frame};

proptest! {
    #![proptest_config(ProptestConfig::with_cases(4096))]

    #[test]
    fn to_controller_round_trips(msg in common::to_controller(true)) {
        let mut buf = [0u8; MAX_FRAME_LEN];
        let frame = msg.encode_frame(&mut buf).unwrap();
        prop_assert!(frame.len() <= MAX_FRAME_LEN);
        prop_assert_eq!(frame.iter().filter(|&&b| b == 0).count(), 1, "one zero: the delimiter");
        let mut rx = frame.to_vec();
        prop_assert_eq!(decode_frame::<ToController>(&mut rx).unwrap(), msg);
    }

    #[test]
    fn to_plant_round_trips(msg in common::to_plant(true)) {
        let mut buf = [0u8; MAX_FRAME_LEN];
        let frame = msg.encode_frame(&mut buf).unwrap();
        let mut rx = frame.to_vec();
        prop_assert_eq!(decode_frame::<ToPlant>(&mut rx).unwrap(), msg);
    }

    /// NaN and infinities are carried bit for bit (the controller, not the wire, rejects them).
    #[test]
    fn any_float_bits_survive(msg in common::to_controller(false), cmd in common::to_plant(false)) {
        let mut buf = [0u8; MAX_FRAME_LEN];
        let frame = msg.encode_frame(&mut buf).unwrap().to_vec();
        let back = decode_frame::<ToController>(&mut frame.clone()).unwrap();
        let mut buf2 = [0u8; MAX_FRAME_LEN];
        prop_assert_eq!(back.encode_frame(&mut buf2).unwrap(), &frame[..]);

        let frame = cmd.encode_frame(&mut buf).unwrap().to_vec();
        let back = decode_frame::<ToPlant>(&mut frame.clone()).unwrap();
        prop_assert_eq!(back.encode_frame(&mut buf2).unwrap(), &frame[..]);
    }

    /// The frame without its delimiter decodes the same (the accumulator hands frames over so).
    #[test]
    fn delimiter_is_optional_on_decode(msg in common::to_plant(true)) {
        let mut buf = [0u8; MAX_FRAME_LEN];
        let frame = msg.encode_frame(&mut buf).unwrap();
        let mut rx = frame[..frame.len() - 1].to_vec();
        prop_assert_eq!(decode_frame::<ToPlant>(&mut rx).unwrap(), msg);
    }
}

#[test]
fn small_output_buffer_is_an_error_not_a_panic() {
    for (_, msg) in common::samples() {
        let mut big = [0u8; MAX_FRAME_LEN];
        let n = msg.encode(&mut big).unwrap().len();
        for len in 0..n {
            let mut small = vec![0u8; len];
            assert_eq!(msg.encode(&mut small), Err(protocol::Error::BufferTooSmall), "len {len}");
        }
    }
}
