//! The thruster monitor with delayed feedback: healthy thrusters whose feedback arrives late
//! are kept, a thruster that does not follow its command is still dropped.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::Vessel;
use controller::{Controller, ControllerConfig, DisturbanceEstimate, default_layout};
use nalgebra::Vector3;
use protocol::{
    ActuatorCommand, ControlLaw, Setpoint, ThrusterFeedback, ThrusterState, ThrusterStatus,
    ToController, alarm,
};
use std::collections::VecDeque;

/// The tuned OBRC of the thruster study on the default layout: its demand swings by a large
/// part of the rating within seconds when it starts 15 m off, so a delayed feedback differs
/// from the undelayed expectation by far more than the monitor's 20 % tolerance.
fn cfg() -> ControllerConfig {
    let mut c = ControllerConfig::with_thrusters(
        common::MASS,
        common::DAMPING,
        ControlLaw::Obrc,
        default_layout(86.422, 0.0),
    );
    c.obrc.stiffness_weight = [0.01, 0.01, 0.008];
    c.obrc.rho1_max_per_s = Some(0.05);
    c.obrc.disturbance_estimate = Some(DisturbanceEstimate {
        gain_per_s3: [1e-4, 1e-4, 4e-5],
        limit_mps2: [0.05, 0.05, 5e-4],
    });
    c.input.feedback_timeout_us = 60_000_000;
    c
}

/// Runs 600 s from 15 m off with the thruster feedback delayed by `delay_s` (stamped with the
/// time it was sampled, as the plant does). The thrusters follow their commands through the
/// expected 2 s lag, except thruster `stuck` (if any), which reports zero thrust. Returns the
/// first time THRUSTER_MISMATCH was raised and the availability at the end.
fn run(delay_s: f64, stuck: Option<usize>) -> (Option<f64>, [bool; protocol::MAX_THRUSTERS]) {
    let mut ctl: Controller<f64> = cfg().try_build().unwrap();
    let mut v = Vessel::new(Vector3::new(5.0, 15.0, 0.02));
    let h_us = ctl.period_us();
    let h = h_us as f64 * 1e-6;
    let delay_steps = (delay_s / h).round() as usize;
    let mut thrust = [0.0f64; 6];
    let mut az = [0.0f64; 6];
    let mut queue: VecDeque<ThrusterFeedback> = VecDeque::new();
    let mut last: Option<ActuatorCommand> = None;
    let mut first_mismatch = None;
    let alpha = 1.0 - (-h / 2.0f64).exp();
    for k in 0..6000usize {
        let now = k as u64 * h_us;
        let mut inbox = Vec::new();
        if k == 0 {
            inbox.push(ToController::Setpoint(Setpoint {
                north_m: 0.0,
                east_m: 0.0,
                heading_rad: 0.0,
            }));
        }
        inbox.push(ToController::Sensor(v.sample(k as u32, now)));
        if let Some(c) = &last {
            for (i, t) in c.thrusters.iter().enumerate() {
                thrust[i] += (f64::from(t.thrust_n) - thrust[i]) * alpha;
                az[i] = f64::from(t.azimuth_rad);
            }
        }
        let mut fb =
            ThrusterFeedback { seq: k as u32, tick_us: now, thrusters: heapless::Vec::new() };
        for i in 0..6 {
            let reported = if stuck == Some(i) { 0.0 } else { thrust[i] };
            fb.thrusters
                .push(ThrusterState {
                    thrust_n: reported as f32,
                    azimuth_rad: az[i] as f32,
                    status: ThrusterStatus::Available,
                })
                .unwrap();
        }
        queue.push_back(fb);
        if queue.len() > delay_steps {
            inbox.push(ToController::Thrusters(queue.pop_front().unwrap()));
        }
        let cmd = ctl.step(now, &inbox);
        if cmd.alarms & alarm::THRUSTER_MISMATCH != 0 && first_mismatch.is_none() {
            first_mismatch = Some(k as f64 * h);
        }
        let t: Vec<f64> = (0..6).map(|i| if stuck == Some(i) { 0.0 } else { thrust[i] }).collect();
        let tau = ctl.allocator().tau_of(&t, &az);
        v.advance(&tau, h, 2);
        last = Some(cmd);
    }
    (first_mismatch, ctl.thruster_available())
}

#[test]
fn delayed_feedback_of_healthy_thrusters_raises_no_mismatch() {
    for delay_s in [0.0, 1.0, 3.0, 10.0, 20.0] {
        let (mismatch, avail) = run(delay_s, None);
        eprintln!("delay {delay_s} s: first THRUSTER_MISMATCH {mismatch:?}");
        assert!(mismatch.is_none(), "delay {delay_s} s: mismatch at {mismatch:?}");
        assert!(avail.iter().take(6).all(|&a| a));
    }
}

#[test]
fn a_real_mismatch_is_still_detected_with_delayed_feedback() {
    for delay_s in [0.0, 3.0, 10.0] {
        let (mismatch, avail) = run(delay_s, Some(4));
        eprintln!("delay {delay_s} s, thruster 5 stuck at zero: THRUSTER_MISMATCH {mismatch:?}");
        assert!(mismatch.is_some(), "delay {delay_s} s: not detected");
        assert!(!avail[4] && avail.iter().take(6).filter(|&&a| a).count() == 5, "{avail:?}");
    }
}
