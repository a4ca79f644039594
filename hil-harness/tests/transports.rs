//! The lockstep loop gives the same run, bit for bit, over the in-process channel and over
//! iceoryx2, with every impairment on.

// Test helpers outside #[test] functions may unwrap and panic too.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::path::Path;
use std::time::Duration;

use hil_harness::engine::fixture::{ToyController, ToyPlant};
use hil_harness::engine::impair::ImpairConfig;
use hil_harness::engine::lockstep::run_lockstep;
use hil_harness::engine::run::{LoopConfig, RunSummary};
use hil_harness::link::ipc::{End, IpcEnd, link_exists, unique_link_name};
use hil_harness::link::record::{Recorder, parse};
use hil_harness::link::{Transport, inproc_pair};

fn cfg() -> LoopConfig {
    LoopConfig {
        duration_us: 60_000_000,
        seed: 99,
        sensor_link: ImpairConfig {
            latency_us: 10_000,
            jitter_us: 90_000,
            drop_prob: 0.05,
            burst_start_prob: 0.01,
            burst_mean_len_frames: 3.0,
            duplicate_prob: 0.05,
            reorder_prob: 0.05,
            reorder_extra_us: 250_000,
            stale_start_prob: 0.02,
            stale_len_frames: 3,
        },
        command_link: ImpairConfig {
            latency_us: 20_000,
            jitter_us: 40_000,
            drop_prob: 0.03,
            duplicate_prob: 0.02,
            ..Default::default()
        },
        link_timeout: Duration::from_secs(10),
        ..Default::default()
    }
}

fn run_on(p: &mut dyn Transport, c: &mut dyn Transport) -> (RunSummary, Vec<u8>, f64) {
    let mut plant = ToyPlant::new(8.0, 2.0, 0.1);
    let mut ctrl = ToyController::new();
    let mut rec = Recorder::new(Vec::new(), None).unwrap();
    let s = run_lockstep(&mut plant, &mut ctrl, p, c, &cfg(), Some(&mut rec)).unwrap();
    (s, rec.finish().unwrap(), plant.north_m)
}

#[test]
fn inproc_and_iceoryx2_give_the_same_run() {
    let (mut a, mut b) = inproc_pair();
    let inproc = run_on(&mut a, &mut b);

    let link = unique_link_name("transports");
    let t = Duration::from_secs(10);
    {
        let mut p = IpcEnd::open(&link, End::Plant, "t-plant", t).unwrap();
        let mut c = IpcEnd::open(&link, End::Controller, "t-ctrl", t).unwrap();
        let ipc = run_on(&mut p, &mut c);
        assert_eq!(p.stats().lost + c.stats().lost, 0);
        assert_eq!(inproc.0, ipc.0);
        assert_eq!(inproc.1, ipc.1, "logs differ");
        assert_eq!(inproc.2.to_bits(), ipc.2.to_bits());
    }
    assert!(!link_exists(&link).unwrap());
    let log = parse(&inproc.1, Path::new("mem")).unwrap();
    assert!(log.records.len() > 1500);
    let st = inproc.0.sensor_link;
    assert!(st.dropped > 0 && st.dropped_in_burst > 0 && st.duplicated > 0, "{st:?}");
    assert!(st.reordered > 0 && st.frozen > 0, "{st:?}");
}

/// Regression: a thousand frames due at one controller tick, four times iceoryx2's subscriber
/// buffer, cross without loss (the loop takes frames in after every send).
#[test]
fn a_burst_larger_than_the_subscriber_buffer_is_not_lost() {
    let cfg = LoopConfig {
        plant_step_us: 1_000,
        sample_period_us: 1_000,
        controller_period_us: 1_000_000,
        duration_us: 3_000_000,
        ..Default::default()
    };
    let run = |p: &mut dyn Transport, c: &mut dyn Transport| {
        let mut plant = ToyPlant::new(1.0, 0.0, 0.0);
        let mut ctrl = ToyController::new();
        run_lockstep::<Vec<u8>>(&mut plant, &mut ctrl, p, c, &cfg, None).unwrap()
    };
    let (mut a, mut b) = inproc_pair();
    let inproc = run(&mut a, &mut b);
    let link = unique_link_name("burst");
    let t = Duration::from_secs(10);
    let mut p = IpcEnd::open(&link, End::Plant, "b-plant", t).unwrap();
    let mut c = IpcEnd::open(&link, End::Controller, "b-ctrl", t).unwrap();
    let ipc = run(&mut p, &mut c);
    const { assert!(hil_harness::link::ipc::SUBSCRIBER_BUFFER < 1000) };
    assert_eq!(c.stats().lost, 0);
    // Controller ticks at 0, 1 and 2 s: Hello and sample 0, then 1000 samples at each of the
    // other two (the samples after 2 s are still waiting when the run ends at 3 s).
    assert_eq!(ipc.frames_to_controller, 2002);
    assert_eq!(inproc, ipc);
}
