//! The on-board consequence analysis against the off-line static solver: the alarm's timing on a
//! load ramp, its hysteresis, and the f32 warm-started utilisations against f64 cold solves.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::Rng;
use controller::allocation::Thruster;
use controller::capability::Capability;
use controller::consequence::{ConsequenceCheck, ConsequenceState};
use controller::{ConsequenceConfig, default_groups, default_layout};
use nalgebra::Vector3;
use protocol::MAX_THRUSTERS;

fn layout<T: controller::Real>() -> Vec<Thruster<T>> {
    default_layout(86.422, 0.0).iter().map(Thruster::from_config).collect()
}

/// The off-line answer: the worst post-failure utilisation over the default groups, f64, cold.
fn offline_worst(load: &Vector3<f64>, avail: &[bool; MAX_THRUSTERS]) -> f64 {
    let cap = Capability::new(&layout::<f64>());
    default_groups()
        .iter()
        .map(|&mask| {
            let mut left = *avail;
            for (i, a) in left.iter_mut().enumerate() {
                if mask & (1 << i) != 0 {
                    *a = false;
                }
            }
            cap.utilisation(load, &left).utilisation
        })
        .fold(0.0, f64::max)
}

fn check(filter_s: f64) -> ConsequenceCheck<f32> {
    let cfg = ConsequenceConfig { load_filter_s: filter_s, ..ConsequenceConfig::default() };
    ConsequenceCheck::new(Capability::new(&layout::<f32>()), &default_groups(), &cfg, 0.1)
}

#[test]
fn the_alarm_follows_a_load_ramp_within_one_period_and_clears_with_hysteresis() {
    // A beam load growing from 0.3 to 2.4 MN over 2000 periods and back, with a yaw moment
    // that turns with it; no filter, so the load checked is the ramp itself and the period of
    // each crossing is known from the f64 off-line solve.
    let chk = check(0.0);
    let mut st = ConsequenceState::default();
    let avail = [true; MAX_THRUSTERS];
    let n = 2000;
    let load = |k: usize| {
        let s = if k <= n { k as f64 / n as f64 } else { (2 * n - k) as f64 / n as f64 };
        let y = 0.3e6 + 2.1e6 * s;
        Vector3::new(0.2 * y, y, 15.0 * y)
    };
    let (mut first_over, mut first_alarm) = (None, None);
    let (mut first_under, mut first_clear) = (None, None);
    for k in 0..=2 * n {
        let l = load(k);
        let exact = offline_worst(&l, &avail);
        let l32 = Vector3::new(l.x as f32, l.y as f32, l.z as f32);
        let alarm = chk.step(&mut st, &l32, &avail);
        if k <= n {
            if exact > 1.0 && first_over.is_none() {
                first_over = Some(k);
            }
            if alarm && first_alarm.is_none() {
                first_alarm = Some(k);
            }
        } else {
            if exact < 0.95 && first_under.is_none() {
                first_under = Some(k);
            }
            if !alarm && first_clear.is_none() {
                first_clear = Some(k);
            }
            // Hysteresis: between 0.95 and 1 on the way down it stays raised.
            if exact > 0.951 {
                assert!(alarm, "cleared at period {k} with utilisation {exact}");
            }
        }
    }
    let (o, a) = (first_over.unwrap(), first_alarm.unwrap());
    assert!(a.abs_diff(o) <= 1, "utilisation crossed 1 at period {o}, alarm at {a}");
    let (u, c) = (first_under.unwrap(), first_clear.unwrap());
    assert!(c.abs_diff(u) <= 1, "utilisation fell below 0.95 at period {u}, cleared at {c}");
}

#[test]
fn on_board_utilisations_agree_with_the_offline_solver_on_random_states() {
    // 1000 random states along a random walk of the load (each period a step of up to 2 % of
    // its range in each component, as a filtered load moves), with a thruster tripped or
    // restored every 100 periods. After such a change of the thrusters available the warm start
    // is from another problem, and the check is given 10 periods (1 s) to converge; in every
    // other period the f32 on-board values agree with the f64 cold solve within 10⁻³.
    let chk = check(0.0);
    let cap = Capability::new(&layout::<f64>());
    let mut st = ConsequenceState::default();
    let mut rng = Rng(21);
    let mut worst = 0.0_f64;
    let mut load = Vector3::new(0.5e6, 1.0e6, 2e7);
    let mut avail = [true; MAX_THRUSTERS];
    let mut since_change = 0;
    let mut compared = 0;
    for k in 0..1250 {
        let step = Vector3::new(rng.uni(-8e4, 8e4), rng.uni(-8e4, 8e4), rng.uni(-4e6, 4e6));
        load = (load + step).zip_map(&Vector3::new(2e6, 2e6, 1e8), |x, m: f64| x.clamp(-m, m));
        if k % 100 == 50 {
            avail = [true; MAX_THRUSTERS];
            if k % 200 == 50 {
                avail[(rng.uni(0.0, 6.0) as usize).min(5)] = false;
            }
            since_change = 0;
        }
        since_change += 1;
        let l32 = Vector3::new(load.x as f32, load.y as f32, load.z as f32);
        chk.step(&mut st, &l32, &avail);
        if k < 100 || since_change <= 10 {
            continue;
        }
        for (g, (&mask, &u)) in default_groups().iter().zip(st.utilisation(3)).enumerate() {
            let mut left = avail;
            for (i, a) in left.iter_mut().enumerate() {
                if mask & (1 << i) != 0 {
                    *a = false;
                }
            }
            let exact = cap.utilisation(&load, &left).utilisation;
            if exact.is_infinite() || exact > 1e3 {
                assert!(
                    f64::from(u) > 1e3 || u.is_infinite(),
                    "period {k} group {g}: {u} for {exact}"
                );
                continue;
            }
            worst = worst.max((f64::from(u) - exact).abs() / exact);
        }
        compared += 1;
    }
    assert!(compared >= 1000, "{compared} states compared");
    assert!(worst < 1e-3, "worst relative difference {worst}");
}

/// The whole controller (PID, thrusters on the default layout, ideal thrusters) holding a steady
/// beam load: at 0.8 MN the stern pair's loss leaves enough (no alarm); at 1.6 MN, inside the
/// intact capacity but beyond what four thrusters can hold with the yaw moment the load's
/// position needs, `CONSEQUENCE` rises once the load estimate has settled, and the command
/// reports three post-failure utilisations that agree with the off-line solve of the delivered
/// load.
#[test]
fn the_controller_raises_consequence_for_a_load_it_holds_now_but_would_not_after_a_group_loss() {
    let run_with = |sway_n: f64| {
        let mut cfg = controller::ControllerConfig::with_thrusters(
            common::MASS,
            common::DAMPING,
            protocol::ControlLaw::Pid,
            default_layout(86.422, 0.0),
        );
        cfg.redundancy_groups = default_groups();
        let mut ctl: controller::Controller<f64> = cfg.try_build().unwrap();
        let mut v = common::Vessel::new(Vector3::zeros());
        // A beam load acting 20 m aft of the CoG (earth frame at zero heading = body frame).
        v.dist = Vector3::new(0.0, sway_n, -20.0 * sway_n);
        common::run(&mut ctl, &mut v, 12_000, |_, _, _| {})
    };
    let calm = run_with(0.8e6);
    let last = calm.last().unwrap();
    assert_eq!(last.cmd.post_failure_utilisation.len(), 3);
    assert!(calm.iter().all(|r| r.cmd.alarms & protocol::alarm::CONSEQUENCE == 0));
    assert!(calm.iter().all(|r| r.cmd.status & protocol::status::SATURATED == 0));

    let hard = run_with(1.6e6);
    assert!(hard.iter().all(|r| r.cmd.status & protocol::status::SATURATED == 0), "held intact");
    let last = hard.last().unwrap();
    assert!(last.cmd.alarms & protocol::alarm::CONSEQUENCE != 0, "{:?}", last.cmd);
    // The delivered load at the end is the disturbance (settled): check the reported values.
    let load = Vector3::new(0.0, -1.6e6, 20.0 * 1.6e6);
    let avail = [true; MAX_THRUSTERS];
    let cap = Capability::new(&layout::<f64>());
    for (g, (&mask, &u)) in
        default_groups().iter().zip(&last.cmd.post_failure_utilisation).enumerate()
    {
        let mut left = avail;
        for (i, a) in left.iter_mut().enumerate() {
            if mask & (1 << i) != 0 {
                *a = false;
            }
        }
        let exact = cap.utilisation(&load, &left).utilisation;
        assert!((f64::from(u) - exact).abs() < 0.02 * exact, "group {g}: {u} against {exact}");
    }
    assert!(offline_worst(&load, &avail) > 1.0);
    assert!(offline_worst(&Vector3::new(0.0, -0.8e6, 16e6), &avail) < 0.95);
}
