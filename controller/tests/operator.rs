//! Operator commands: a repeated setpoint or path is a no-op, so an operator station may resend
//! its current command (over a lossy link) without restarting the move.

mod common;

use controller::Controller;
use nalgebra::Vector3;
use protocol::{ControlLaw, PathSegment, Setpoint, ToController};

fn run(repeat_every_steps: Option<u64>) -> f64 {
    let cfg = common::paper_cfg(ControlLaw::Pid);
    let mut ctl: Controller<f64> = cfg.try_build().unwrap();
    let mut v = common::Vessel::new(Vector3::zeros());
    let sp = ToController::Setpoint(Setpoint { north_m: 0.0, east_m: 0.0, heading_rad: 0.0 });
    let path = ToController::Path(PathSegment {
        to_north_m: 80.0,
        to_east_m: 0.0,
        heading_rad: 0.0,
        speed_mps: 0.02,
    });
    let h = 100_000u64;
    for k in 0..6000u64 {
        let now = k * h;
        let mut inbox = vec![ToController::Sensor(v.sample(k as u32, now))];
        if k == 0 {
            inbox.insert(0, sp.clone());
        }
        if k == 10 || repeat_every_steps.is_some_and(|r| k > 10 && k % r == 0) {
            inbox.push(path.clone());
        }
        let cmd = ctl.step(now, &inbox);
        v.advance(&common::tau_of(&cmd), 0.1, 10);
    }
    ctl.reference().pos.x
}

#[test]
fn a_repeated_path_does_not_restart_the_move() {
    let once = run(None);
    let repeated = run(Some(100));
    // 590 s at 0.02 m/s after a short acceleration: about 11.8 m along the path.
    assert!((once - 11.8).abs() < 0.3, "reference after 600 s: {once} m");
    assert!((repeated - once).abs() < 1e-9, "repeats every 10 s: {repeated} m against {once} m");
}
