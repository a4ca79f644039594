//! Fuzzes the frame decoder and the accumulator with arbitrary bytes.
//!
//! Run by hand: `cargo install cargo-fuzz && cd protocol/fuzz && cargo fuzz run decode`
//! (needs a nightly toolchain, or `RUSTC_BOOTSTRAP=1` on stable). CI runs the equivalent
//! proptest and random-input tests in `protocol/tests/robustness.rs` instead.
#![no_main]

use libfuzzer_sys::fuzz_target;
use protocol::{FrameAccumulator, MAX_FRAME_LEN, ToController, ToPlant, decode_frame};

fuzz_target!(|data: &[u8]| {
    let _ = decode_frame::<ToController>(&mut data.to_vec());
    let _ = decode_frame::<ToPlant>(&mut data.to_vec());
    let mut acc = FrameAccumulator::<MAX_FRAME_LEN>::new();
    let mut rest = data;
    while let Some(frame) = acc.feed(&mut rest) {
        if let Ok(f) = frame {
            let mut copy = f.to_vec();
            if let Ok(msg) = decode_frame::<ToController>(f) {
                // What decodes must re-encode to a frame that decodes to the same message.
                let mut buf = [0u8; MAX_FRAME_LEN];
                let again = msg.encode_frame(&mut buf).expect("a decoded message re-encodes");
                let back = decode_frame::<ToController>(&mut again.to_vec()).expect("re-decodes");
                assert_eq!(format!("{back:?}"), format!("{msg:?}"));
            }
            let _ = decode_frame::<ToPlant>(&mut copy);
        }
    }
});
