//! Criterion benchmarks of one controller period on the host, each including input checking,
//! the law, the thrust allocation to the default six-thruster layout and the thruster monitor:
//! OBRC and PID, in f64 and f32. Run: `cargo bench -p controller --bench step`.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::hint::black_box;

use controller::{Controller, ControllerConfig, Real, default_layout};
use criterion::{Criterion, criterion_group, criterion_main};
use protocol::{
    BodyVelocity, ControlLaw, SensorSample, ThrusterFeedback, ThrusterState, ThrusterStatus,
    ToController, valid,
};

const MASS: [[f64; 3]; 3] = [[5.5e7, 0.0, 0.0], [0.0, 8.4e7, 4.0e8], [0.0, 4.0e8, 1.55e11]];
const DAMPING: [[f64; 3]; 3] = [[2.7e5, 0.0, 0.0], [0.0, 8.4e5, 0.0], [0.0, 0.0, 1.5e9]];

fn inbox(k: u64, amp: f32) -> [ToController; 2] {
    // A small, varying position error so that every step does real work. The paper's OBRC
    // saturates the default layout from about a centimetre or 10⁻³ rad of error, so the error is
    // kept at millimetres: both laws' demands are then within capacity (checked below), and
    // the saturated case is timed separately.
    let t = k as f32 * 0.1;
    let s = SensorSample {
        seq: k as u32,
        tick_us: k * 100_000,
        north_m: amp * (0.05 * t).sin(),
        east_m: amp * (0.03 * t).cos(),
        down_m: 0.0,
        roll_rad: 0.0,
        pitch_rad: 0.0,
        heading_rad: 1e-4 * (0.02 * t).sin(),
        body_velocity: Some(BodyVelocity { u_mps: 0.0, v_mps: 0.0, w_mps: 0.0 }),
        yaw_rate_radps: Some(0.0),
        wind_speed_mps: 10.0,
        wind_from_rad: 1.0,
        valid: valid::ALL,
    };
    let mut fb =
        ThrusterFeedback { seq: k as u32, tick_us: k * 100_000, thrusters: heapless::Vec::new() };
    for _ in 0..6 {
        let _ = fb.thrusters.push(ThrusterState {
            thrust_n: 0.0,
            azimuth_rad: 0.0,
            status: ThrusterStatus::Available,
        });
    }
    [ToController::Sensor(s), ToController::Thrusters(fb)]
}

fn echo(fb: &mut ToController, cmd: &protocol::ActuatorCommand) {
    if let ToController::Thrusters(fb) = fb {
        for (s, c) in fb.thrusters.iter_mut().zip(cmd.thrusters.iter()) {
            s.thrust_n = c.thrust_n;
            s.azimuth_rad = c.azimuth_rad;
        }
    }
}

fn bench_law<T: Real>(c: &mut Criterion, name: &str, law: ControlLaw, amp: f32, saturated: bool) {
    let cfg = ControllerConfig::with_thrusters(MASS, DAMPING, law, default_layout(86.422, 0.0));
    let mut ctl: Controller<T> = cfg.try_build().unwrap();
    // Pre-built inputs, so that only the step is timed.
    let mut inputs: Vec<[ToController; 2]> = (0..4096).map(|k| inbox(k, amp)).collect();
    // Check, before timing, that the case is what its name says (saturated or not).
    let mut probe: Controller<T> = cfg.try_build().unwrap();
    let mut sat = 0;
    let mut last = probe.step(0, &inputs[0][..1]);
    for (k, msgs) in inputs.iter_mut().enumerate().skip(1) {
        echo(&mut msgs[1], &last);
        let cmd = probe.step(k as u64 * 100_000, msgs);
        last = cmd.clone();
        assert!(cmd.status & protocol::status::ACTIVE != 0);
        sat += usize::from(cmd.status & protocol::status::SATURATED != 0);
    }
    assert_eq!(
        sat > inputs.len() / 2,
        saturated,
        "{name}: {sat} of {} steps saturated",
        inputs.len()
    );
    let mut k = 0usize;
    let mut last = ctl.step(0, &inputs[0][..1]);
    c.bench_function(name, |b| {
        b.iter(|| {
            let i = k % inputs.len();
            // Time keeps increasing across the wrap of the input table.
            let now = k as u64 * 100_000;
            let msgs = &mut inputs[i];
            if let ToController::Sensor(s) = &mut msgs[0] {
                s.seq = k as u32;
                s.tick_us = now;
            }
            // The thrusters report what they were told (else the monitor would, rightly, drop
            // them for a command/feedback mismatch after 10 s).
            echo(&mut msgs[1], &last);
            k += 1;
            last = ctl.step(now, black_box(&msgs[..]));
            black_box(&last);
        })
    });
}

fn benches(c: &mut Criterion) {
    bench_law::<f64>(c, "step_obrc_f64", ControlLaw::Obrc, 0.002, false);
    bench_law::<f64>(c, "step_pid_f64", ControlLaw::Pid, 0.002, false);
    bench_law::<f32>(c, "step_obrc_f32", ControlLaw::Obrc, 0.002, false);
    bench_law::<f32>(c, "step_pid_f32", ControlLaw::Pid, 0.002, false);
    bench_law::<f64>(c, "step_obrc_f64_saturated", ControlLaw::Obrc, 0.2, true);
}

criterion_group!(step, benches);
criterion_main!(step);
