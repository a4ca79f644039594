//! Input handling: heading wrap, rejected values, sequence gaps, timeouts and the fail-safe,
//! operator messages, thruster trips and command/feedback mismatches.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::{Rng, Vessel, paper_cfg};
use controller::{Controller, ControllerConfig, Mode, default_layout};
use nalgebra::Vector3;
use protocol::{
    ActuatorCommand, ControlLaw, ModeSelect, PathSegment, SensorSample, Setpoint, ThrusterFeedback,
    ThrusterState, ThrusterStatus, ToController, alarm, status,
};

const H_US: u64 = 100_000;

fn sample(seq: u32, tick: u64, n: f32, e: f32, psi: f32) -> SensorSample {
    let mut v = Vessel::new(Vector3::new(f64::from(n), f64::from(e), f64::from(psi)));
    v.eta = Vector3::new(f64::from(n), f64::from(e), f64::from(psi));
    let mut s = v.sample(seq, tick);
    s.north_m = n;
    s.east_m = e;
    s.heading_rad = psi;
    s
}

fn finite(cmd: &ActuatorCommand) -> bool {
    cmd.tau.iter().all(|x| x.is_finite())
        && cmd.thrusters.iter().all(|t| t.thrust_n.is_finite() && t.azimuth_rad.is_finite())
}

/// Starts a controller at the origin with `k0` good samples; returns it and the next seq.
fn started(cfg: &ControllerConfig) -> (Controller<f64>, u32) {
    let mut c: Controller<f64> = cfg.try_build().unwrap();
    c.step(
        0,
        &[
            ToController::Setpoint(Setpoint { north_m: 0.0, east_m: 0.0, heading_rad: 0.0 }),
            ToController::Sensor(sample(0, 0, 0.0, 0.0, 0.0)),
        ],
    );
    (c, 1)
}

#[test]
fn heading_error_wraps_at_pi() {
    for law in [ControlLaw::Obrc, ControlLaw::Pid] {
        let mut c: Controller<f64> = paper_cfg(law).try_build().unwrap();
        // Setpoint heading −3.1 rad, vessel at +3.1 rad: the error is 6.2 − 2π ≈ −0.0832 rad,
        // not 6.2 rad, so the vessel turns to starboard (+ψ) through ±π.
        let sp = Setpoint { north_m: 0.0, east_m: 0.0, heading_rad: -3.1 };
        let cmd = c.step(
            0,
            &[ToController::Setpoint(sp), ToController::Sensor(sample(0, 0, 0.0, 0.0, 3.1))],
        );
        let e = c.error().z;
        assert!((e - (6.2f32 - 2.0 * std::f32::consts::PI) as f64).abs() < 1e-5, "{law:?}: {e}");
        assert!(cmd.tau[2] > 0.0, "{law:?}: yaw moment {} must turn to starboard", cmd.tau[2]);
        // A measurement of 3π + 0.1 is the same heading as −π + 0.1.
        let cmd2 = c.step(
            H_US,
            &[ToController::Sensor(sample(1, H_US, 0.0, 0.0, 3.0 * std::f32::consts::PI + 0.1))],
        );
        assert!(finite(&cmd2));
        assert!((c.position_estimate().z - (-std::f64::consts::PI + 0.1)).abs() < 1e-5);
    }
}

#[test]
fn bad_values_are_rejected_without_panic() {
    let (mut c, mut seq) = started(&paper_cfg(ControlLaw::Obrc));
    type Edit = Box<dyn Fn(&mut SensorSample)>;
    let bad: Vec<Edit> = vec![
        Box::new(|s| s.north_m = f32::NAN),
        Box::new(|s| s.east_m = f32::INFINITY),
        Box::new(|s| s.heading_rad = f32::NEG_INFINITY),
        Box::new(|s| s.north_m = 1e30),
        Box::new(|s| s.heading_rad = 1e9),
        Box::new(|s| s.body_velocity.as_mut().unwrap().u_mps = f32::NAN),
        Box::new(|s| s.yaw_rate_radps = Some(50.0)),
        Box::new(|s| s.valid = 0),
    ];
    let mut t = H_US;
    for (i, f) in bad.iter().enumerate() {
        let mut s = sample(seq, t, 0.0, 0.0, 0.0);
        f(&mut s);
        let cmd = c.step(t, &[ToController::Sensor(s)]);
        assert!(finite(&cmd), "case {i}");
        assert!(cmd.alarms & alarm::SENSOR_INVALID != 0, "case {i}: alarms {:#x}", cmd.alarms);
        assert!(
            cmd.status & status::DEAD_RECKONING != 0,
            "case {i}: the bad sample must not be used"
        );
        assert_eq!(c.diagnostics().sensor_invalid as usize, i + 1);
        seq += 1;
        t += H_US;
    }
    // Operator messages and feedback with bad values.
    let cmd = c.step(
        t,
        &[
            ToController::Sensor(sample(seq, t, 0.0, 0.0, 0.0)),
            ToController::Setpoint(Setpoint { north_m: f32::NAN, east_m: 0.0, heading_rad: 0.0 }),
            ToController::Path(PathSegment {
                to_north_m: 10.0,
                to_east_m: 0.0,
                heading_rad: 0.0,
                speed_mps: -1.0,
            }),
            ToController::Path(PathSegment {
                to_north_m: 1e12,
                to_east_m: 0.0,
                heading_rad: 0.0,
                speed_mps: 0.1,
            }),
        ],
    );
    assert!(cmd.alarms & alarm::OPERATOR_INVALID != 0);
    assert_eq!(c.diagnostics().operator_rejected, 3);
    assert_eq!(c.reference().pos, Vector3::zeros());
    assert!(cmd.status & status::DEAD_RECKONING == 0);
}

/// Random bit patterns in every field of every message: no panic, always a finite command.
#[test]
fn random_inputs_never_panic() {
    let mut rng = Rng(99);
    let mut cfg = ControllerConfig::with_thrusters(
        common::MASS,
        common::DAMPING,
        ControlLaw::Obrc,
        default_layout(86.422, 0.0),
    );
    cfg.estimator = controller::Estimator::PassiveObserver(Default::default());
    for law in [ControlLaw::Obrc, ControlLaw::Pid] {
        cfg.law = law;
        let mut c: Controller<f32> = cfg.try_build().unwrap();
        let f = |rng: &mut Rng| -> f32 {
            match rng.next_u64() % 4 {
                0 => f32::from_bits(rng.next_u64() as u32),
                1 => rng.uni(-1.0, 1.0) as f32,
                2 => rng.uni(-1e4, 1e4) as f32,
                _ => 0.0,
            }
        };
        for k in 0..20_000u64 {
            let mut inbox = Vec::new();
            let mut s = sample(
                rng.next_u64() as u32 % 5 + k as u32,
                k * H_US,
                f(&mut rng),
                f(&mut rng),
                f(&mut rng),
            );
            if rng.next_u64().is_multiple_of(3) {
                s.body_velocity = Some(protocol::BodyVelocity {
                    u_mps: f(&mut rng),
                    v_mps: f(&mut rng),
                    w_mps: f(&mut rng),
                });
                s.yaw_rate_radps = Some(f(&mut rng));
            }
            s.wind_speed_mps = f(&mut rng);
            s.wind_from_rad = f(&mut rng);
            s.valid = rng.next_u64() as u16;
            s.tick_us = if rng.next_u64().is_multiple_of(8) { rng.next_u64() } else { k * H_US };
            inbox.push(ToController::Sensor(s));
            let mut fb = ThrusterFeedback {
                seq: k as u32,
                tick_us: k * H_US,
                thrusters: heapless::Vec::new(),
            };
            for _ in 0..(rng.next_u64() % 9) {
                let st =
                    [ThrusterStatus::Available, ThrusterStatus::Tripped, ThrusterStatus::Degraded]
                        [(rng.next_u64() % 3) as usize];
                fb.thrusters
                    .push(ThrusterState {
                        thrust_n: f(&mut rng) * 1e5,
                        azimuth_rad: f(&mut rng),
                        status: st,
                    })
                    .unwrap();
            }
            inbox.push(ToController::Thrusters(fb));
            match rng.next_u64() % 50 {
                0 => inbox.push(ToController::Setpoint(Setpoint {
                    north_m: f(&mut rng),
                    east_m: f(&mut rng),
                    heading_rad: f(&mut rng),
                })),
                1 => inbox.push(ToController::Path(PathSegment {
                    to_north_m: f(&mut rng),
                    to_east_m: f(&mut rng),
                    heading_rad: f(&mut rng),
                    speed_mps: f(&mut rng),
                })),
                2 => inbox.push(ToController::Mode(ModeSelect {
                    law: if rng.next_u64().is_multiple_of(2) {
                        ControlLaw::Obrc
                    } else {
                        ControlLaw::Pid
                    },
                    enabled: !rng.next_u64().is_multiple_of(4),
                })),
                _ => {}
            }
            let now = k * H_US + rng.next_u64() % 3;
            let cmd = c.step(now, &inbox);
            assert!(finite(&cmd), "step {k}: {cmd:?}");
            for t in &cmd.thrusters {
                assert!(t.thrust_n >= 0.0 && t.thrust_n <= 600e3 * 1.000_001, "step {k}: {t:?}");
            }
        }
    }
}

#[test]
fn sequence_gaps_duplicates_and_reordering() {
    let (mut c, _) = started(&paper_cfg(ControlLaw::Pid));
    let cmd = c.step(H_US, &[ToController::Sensor(sample(3, H_US, 0.0, 0.0, 0.0))]);
    assert!(cmd.alarms & alarm::SENSOR_SEQ_GAP != 0);
    assert!(cmd.status & status::DEAD_RECKONING == 0, "a sample after a gap is still good");
    assert_eq!(cmd.answers_seq, 3);
    let cmd = c.step(2 * H_US, &[ToController::Sensor(sample(3, 2 * H_US, 0.0, 0.0, 0.0))]);
    assert!(cmd.status & status::DEAD_RECKONING != 0, "a duplicate is not a fresh sample");
    let cmd = c.step(3 * H_US, &[ToController::Sensor(sample(2, 3 * H_US, 0.0, 0.0, 0.0))]);
    assert!(cmd.status & status::DEAD_RECKONING != 0, "an older sample is not used");
    let d = c.diagnostics();
    assert_eq!((d.sensor_seq_gaps, d.sensor_duplicate, d.sensor_out_of_order), (1, 1, 1));
    // The alarm is an event: it clears after the hold time (5 s) when no new gap occurs.
    let mut last = None;
    for k in 4..70u32 {
        let t = u64::from(k) * H_US;
        last = Some(c.step(t, &[ToController::Sensor(sample(k, t, 0.0, 0.0, 0.0))]));
    }
    assert!(last.unwrap().alarms & alarm::SENSOR_SEQ_GAP == 0);
}

#[test]
fn sensor_loss_dead_reckons_then_fails_safe_then_resumes() {
    let cfg = paper_cfg(ControlLaw::Pid);
    let (mut c, mut seq) = started(&cfg);
    // Hold 1 m off with a steady velocity for 20 s.
    let mut t = H_US;
    for _ in 0..200 {
        c.step(t, &[ToController::Sensor(sample(seq, t, 1.0, 0.0, 0.0))]);
        seq += 1;
        t += H_US;
    }
    // Silence.
    let mut saw = (false, false, false);
    let loss_start = t;
    loop {
        let cmd = c.step(t, &[]);
        let age = t - (loss_start - H_US);
        assert!(finite(&cmd));
        if age <= cfg.input.dead_reckoning_max_us {
            assert!(
                cmd.status & status::DEAD_RECKONING != 0 && cmd.status & status::ACTIVE != 0,
                "age {age}: {:#x}",
                cmd.status
            );
            saw.0 = true;
            if age > cfg.input.sensor_timeout_us {
                assert!(cmd.alarms & alarm::SENSOR_TIMEOUT != 0);
                saw.1 = true;
            } else {
                assert!(cmd.alarms & alarm::SENSOR_TIMEOUT == 0, "age {age}");
            }
        } else {
            assert!(
                cmd.status & status::FAIL_SAFE != 0 && cmd.status & status::ACTIVE == 0,
                "age {age}: {:#x}",
                cmd.status
            );
            assert_eq!(cmd.tau, [0.0; 3]);
            assert_eq!(c.mode(), Mode::FailSafe);
            saw.2 = true;
        }
        t += H_US;
        if age > cfg.input.dead_reckoning_max_us + 5_000_000 {
            break;
        }
    }
    assert_eq!(saw, (true, true, true));
    // Good samples again: fail-safe holds for resume_good_samples − 1 of them, then ends.
    for i in 0..cfg.input.resume_good_samples {
        let cmd = c.step(t, &[ToController::Sensor(sample(seq, t, 1.0, 0.0, 0.0))]);
        seq += 1;
        t += H_US;
        let resumed = i + 1 >= cfg.input.resume_good_samples;
        assert_eq!(cmd.status & status::ACTIVE != 0, resumed, "sample {i}: {:#x}", cmd.status);
        assert_eq!(cmd.status & status::FAIL_SAFE != 0, !resumed, "sample {i}");
    }
    assert_eq!(c.mode(), Mode::Normal);
}

#[test]
fn stale_samples_and_position_jumps_are_rejected() {
    let (mut c, mut seq) = started(&paper_cfg(ControlLaw::Pid));
    let now = 1_000_000;
    // A sample stamped 0.6 s ago (timeout 0.5 s) is stale.
    let cmd = c.step(now, &[ToController::Sensor(sample(seq, now - 600_000, 0.0, 0.0, 0.0))]);
    seq += 1;
    assert!(cmd.status & status::DEAD_RECKONING != 0);
    assert_eq!(c.diagnostics().sensor_stale, 1);
    // 100 m away 1.1 s after the last accepted sample is a jump (limit 10 m/s × 1.1 s + 2 m).
    let cmd = c.step(now + H_US, &[ToController::Sensor(sample(seq, now + H_US, 100.0, 0.0, 0.0))]);
    assert!(cmd.alarms & alarm::POSITION_JUMP != 0 && cmd.status & status::DEAD_RECKONING != 0);
}

#[test]
fn path_moves_the_reference_and_sets_tracking() {
    let (mut c, mut seq) = started(&paper_cfg(ControlLaw::Obrc));
    let p = PathSegment { to_north_m: 80.0, to_east_m: 0.0, heading_rad: 0.0, speed_mps: 0.02 };
    let cmd = c.step(
        H_US,
        &[ToController::Path(p), ToController::Sensor(sample(seq, H_US, 0.0, 0.0, 0.0))],
    );
    seq += 1;
    assert!(cmd.status & status::TRACKING_PATH != 0);
    let t = 1_000 * 1_000_000u64;
    c.step(t, &[ToController::Sensor(sample(seq, t, 0.0, 0.0, 0.0))]);
    // 1 mm/s² to 0.02 m/s takes 20 s (0.2 m), then 0.02 m/s: at 1000 s, 0.2 + 0.02 × 979.9 m.
    let expected = 0.2 + 0.02 * (1000.0 - 0.1 - 20.0);
    assert!((c.reference().pos.x - expected).abs() < 1e-6, "{} vs {expected}", c.reference().pos.x);
}

fn thruster_cfg() -> ControllerConfig {
    ControllerConfig::with_thrusters(
        common::MASS,
        common::DAMPING,
        ControlLaw::Pid,
        default_layout(86.422, 0.0),
    )
}

fn feedback(
    seq: u32,
    tick: u64,
    cmd: &ActuatorCommand,
    edit: impl Fn(usize, &mut ThrusterState),
) -> ToController {
    let mut fb = ThrusterFeedback { seq, tick_us: tick, thrusters: heapless::Vec::new() };
    for (i, t) in cmd.thrusters.iter().enumerate() {
        let mut s = ThrusterState {
            thrust_n: t.thrust_n,
            azimuth_rad: t.azimuth_rad,
            status: ThrusterStatus::Available,
        };
        edit(i, &mut s);
        fb.thrusters.push(s).unwrap();
    }
    ToController::Thrusters(fb)
}

/// A thruster that reports itself available but does not follow its command (stuck at zero
/// thrust) is dropped after `mismatch_time_us` with THRUSTER_MISMATCH, and its demand moves to
/// the others; a tripped one is dropped at once with THRUSTER_TRIPPED.
#[test]
fn mismatch_and_trip_drop_thrusters() {
    let cfg = thruster_cfg();
    let mut c: Controller<f64> = cfg.try_build().unwrap();
    // 15 m off in sway: the PID asks ≈ 1.3 MN of sway (growing to ≈ 1.8 MN with the integral
    // over the 40 s), every thruster takes part, and five can still carry it.
    let sp = Setpoint { north_m: 0.0, east_m: 15.0, heading_rad: 0.0 };
    let mut cmd =
        c.step(0, &[ToController::Setpoint(sp), ToController::Sensor(sample(0, 0, 0.0, 0.0, 0.0))]);
    let mut t = 0;
    let mut first_alarm = None;
    // The disagreement starts when the expected thrust (the command through the 2 s lag)
    // passes 20 % of the rating: the azimuths first slew to sway and the command ramps up.
    let mon = cfg.allocation.monitor;
    let alpha = 1.0 - (-0.1f64 / mon.expected_lag_s).exp();
    let mut expected = alpha * f64::from(cmd.thrusters[2].thrust_n);
    let mut start = None;
    for k in 1..400u32 {
        t = u64::from(k) * H_US;
        let fb = feedback(k, t, &cmd, |i, s| {
            if i == 2 {
                s.thrust_n = 0.0
            }
        });
        cmd = c.step(t, &[ToController::Sensor(sample(k, t, 0.0, 0.0, 0.0)), fb]);
        assert!(cmd.alarms & alarm::FEEDBACK_TIMEOUT == 0);
        if cmd.alarms & alarm::THRUSTER_MISMATCH != 0 && first_alarm.is_none() {
            first_alarm = Some(t);
        }
        if start.is_none() && expected > mon.thrust_tol_frac * 600e3 {
            start = Some(t);
        }
        expected += alpha * (f64::from(cmd.thrusters[2].thrust_n) - expected);
    }
    let fa = first_alarm.expect("mismatch not detected");
    let start = start.unwrap();
    assert_eq!(fa, start + mon.mismatch_time_us, "disagreement from {start} µs, alarm at {fa} µs");
    assert!(!c.thruster_available()[2]);
    assert_eq!(cmd.thrusters[2].thrust_n, 0.0);
    assert!(cmd.status & status::SATURATED == 0, "the other five carry the demand");
    // Operator reinstates it; then it trips: dropped at once.
    assert!(c.reinstate_thruster(2));
    t += H_US;
    let fb = feedback(400, t, &cmd, |i, s| {
        if i == 4 {
            s.status = ThrusterStatus::Tripped
        }
    });
    let cmd = c.step(t, &[ToController::Sensor(sample(400, t, 0.0, 0.0, 0.0)), fb]);
    assert!(cmd.alarms & alarm::THRUSTER_TRIPPED != 0);
    assert!(!c.thruster_available()[4] && c.thruster_available()[2]);
    assert_eq!(cmd.thrusters[4].thrust_n, 0.0);
    // No feedback at all: FEEDBACK_TIMEOUT after 1 s.
    let mut cmd = cmd;
    for k in 1..=11u64 {
        cmd = c.step(
            t + k * H_US,
            &[ToController::Sensor(sample(400 + k as u32, t + k * H_US, 0.0, 0.0, 0.0))],
        );
    }
    assert!(cmd.alarms & alarm::FEEDBACK_TIMEOUT != 0);
}

/// A thruster that reports itself degraded raises THRUSTER_DEGRADED while it does, and stays
/// in the allocation (the status carries no capacity to plan with); back to available, the
/// alarm clears.
#[test]
fn a_degraded_thruster_raises_its_alarm_and_stays_allocated() {
    let cfg = thruster_cfg();
    let mut c: Controller<f64> = cfg.try_build().unwrap();
    let sp = Setpoint { north_m: 0.0, east_m: 15.0, heading_rad: 0.0 };
    let mut cmd =
        c.step(0, &[ToController::Setpoint(sp), ToController::Sensor(sample(0, 0, 0.0, 0.0, 0.0))]);
    let mut t = 0;
    for k in 1..=20u32 {
        t = u64::from(k) * H_US;
        let degraded = k > 10;
        let fb = feedback(k, t, &cmd, |i, s| {
            if i == 3 && degraded {
                s.status = ThrusterStatus::Degraded
            }
        });
        cmd = c.step(t, &[ToController::Sensor(sample(k, t, 0.0, 0.0, 0.0)), fb]);
        assert_eq!(cmd.alarms & alarm::THRUSTER_DEGRADED != 0, degraded, "step {k}: {cmd:?}");
        assert!(cmd.alarms & (alarm::THRUSTER_TRIPPED | alarm::THRUSTER_MISMATCH) == 0);
    }
    assert!(c.thruster_available()[3], "a degraded thruster is not dropped");
    t += H_US;
    let fb = feedback(21, t, &cmd, |_, _| {});
    let cmd = c.step(t, &[ToController::Sensor(sample(21, t, 0.0, 0.0, 0.0)), fb]);
    assert!(cmd.alarms & alarm::THRUSTER_DEGRADED == 0, "cleared once available again");
}

#[test]
fn infeasible_demand_is_flagged_in_the_command() {
    let cfg = thruster_cfg();
    let mut c: Controller<f64> = cfg.try_build().unwrap();
    // 1 km off: the PID asks ≈ 84 MN of sway, far beyond 3.6 MN.
    let sp = Setpoint { north_m: 0.0, east_m: 1000.0, heading_rad: 0.0 };
    let mut cmd =
        c.step(0, &[ToController::Setpoint(sp), ToController::Sensor(sample(0, 0, 0.0, 0.0, 0.0))]);
    assert!(cmd.status & status::SATURATED != 0 && cmd.alarms & alarm::CAPACITY != 0);
    // Once the azimuths have turned (0.2 rad/s from forward: 20 s), the thrusters deliver what
    // the allocation can: within the installed thrust (a utilisation of at most 1 on the static
    // capability solver), the yaw moment first (the PID's demand couples sway into yaw through
    // M), in the demand's sense.
    for k in 1..=200u64 {
        let t = k * H_US;
        cmd = c.step(t, &[ToController::Sensor(sample(k as u32, t, 0.0, 0.0, 0.0))]);
    }
    assert!(cmd.status & status::SATURATED != 0 && cmd.alarms & alarm::CAPACITY != 0);
    let tau = c.tau_applied();
    let thr: Vec<controller::allocation::Thruster<f64>> =
        cfg.thrusters.iter().map(controller::allocation::Thruster::from_config).collect();
    let u = controller::capability::Capability::new(&thr)
        .utilisation(&tau, &[true; protocol::MAX_THRUSTERS])
        .utilisation;
    assert!(u <= 1.0 + 1e-6 && u > 0.99, "{tau:?}: utilisation {u}");
    assert!(tau.z * f64::from(cmd.tau[2]) > 0.0, "{tau:?} against the demand {:?}", cmd.tau);
}

#[test]
fn config_errors_name_the_field() {
    let mut cfg = paper_cfg(ControlLaw::Obrc);
    cfg.obrc.rho_per_s = f64::NAN;
    let e = cfg.try_build::<f32>().unwrap_err();
    assert!(format!("{e}").contains("obrc.rho_per_s"), "{e}");
    let mut cfg = paper_cfg(ControlLaw::Obrc);
    cfg.vessel.mass[1][2] = 1e9; // not symmetric
    assert!(format!("{}", cfg.check().unwrap_err()).contains("vessel.mass"));
    let mut cfg = thruster_cfg();
    cfg.thrusters.truncate(1);
    assert!(format!("{}", cfg.check().unwrap_err()).contains("thrusters"));
    let mut cfg = paper_cfg(ControlLaw::Obrc);
    cfg.period_us = 0;
    assert!(cfg.check().is_err());
    // The digest changes with any setting.
    let a = paper_cfg(ControlLaw::Obrc);
    let mut b = a.clone();
    b.pid.kp_per_s2[1] *= 1.000_001;
    assert_ne!(a.digest(), b.digest());
    assert_eq!(a.digest(), paper_cfg(ControlLaw::Obrc).digest());
}
