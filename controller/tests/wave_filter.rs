//! The passive wave filter (Fossen & Strand 1999) in the loop: a vessel held by the PID under a
//! constant earth-frame load, measured with first-order wave motion added.
//! Checked against what the filter is for: the low-frequency estimate and the thrust demand
//! carry little of the wave motion, and the bias estimate converges to the applied load.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::{Vessel, paper_cfg};
use controller::{Controller, Estimator, PassiveObserverConfig};
use nalgebra::Vector3;
use protocol::{ControlLaw, Setpoint, ToController};

struct Out {
    lf_err_max_m: f64,
    tau_y_std_n: f64,
    bias: Vector3<f64>,
}

fn run(est: Estimator) -> Out {
    let mut cfg = paper_cfg(ControlLaw::Pid);
    cfg.estimator = est;
    let mut c: Controller<f64> = cfg.try_build().unwrap();
    let mut v = Vessel::new(Vector3::zeros());
    v.dist = Vector3::new(2e5, -3e5, 5e6);
    let w0 = 2.0 * std::f64::consts::PI / 7.0;
    let steps = 40_000; // 4000 s
    let (mut lf_err_max, mut tau_y) = (0.0f64, Vec::new());
    let (mut bias_sum, mut n_bias) = (Vector3::zeros(), 0.0);
    for k in 0..steps {
        let t = k as f64 * 0.1;
        let now = k as u64 * 100_000;
        let mut s = v.sample(k as u32, now);
        // Waves: 1 m in north and east, 0.01 rad in yaw, at the filter's ω0, plus a second
        // component at 1.2 ω0.
        let wave = |a: f64| a * (w0 * t).sin() + 0.5 * a * (1.2 * w0 * t + 1.0).sin();
        s.north_m = (v.eta.x + wave(1.0)) as f32;
        s.east_m = (v.eta.y + wave(1.0)) as f32;
        s.heading_rad = (v.eta.z + wave(0.01)) as f32;
        s.body_velocity = None; // the pass-through then differentiates the measured position
        s.yaw_rate_radps = None;
        s.valid = protocol::valid::POSITION_NE | protocol::valid::HEADING;
        let mut inbox = vec![ToController::Sensor(s)];
        if k == 0 {
            inbox.insert(
                0,
                ToController::Setpoint(Setpoint { north_m: 0.0, east_m: 0.0, heading_rad: 0.0 }),
            );
        }
        let cmd = c.step(now, &inbox);
        if t > 2000.0 {
            lf_err_max = lf_err_max.max((c.position_estimate().xy() - v.eta.xy()).norm());
            tau_y.push(f64::from(cmd.tau[1]));
            if let Some(st) = c.passive_observer_state() {
                bias_sum += st.bias;
                n_bias += 1.0;
            }
        }
        v.advance(&common::tau_of(&cmd), 0.1, 2);
    }
    let mean = tau_y.iter().sum::<f64>() / tau_y.len() as f64;
    let std = (tau_y.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / tau_y.len() as f64).sqrt();
    // The bias is the slowly varying part: its mean over the last 2000 s (the wave residual
    // in ỹ makes b̂ ripple at wave frequency through K3).
    let bias = if n_bias > 0.0 { bias_sum / n_bias } else { Vector3::zeros() };
    Out { lf_err_max_m: lf_err_max, tau_y_std_n: std, bias }
}

#[test]
fn passive_observer_filters_waves_and_estimates_bias() {
    let raw = run(Estimator::PassThrough);
    let po = run(Estimator::PassiveObserver(PassiveObserverConfig::default()));
    eprintln!(
        "pass-through: LF error {:.3} m, τy std {:.3e} N; passive observer: LF error {:.3} m, τy std {:.3e} N, bias {:?}",
        raw.lf_err_max_m, raw.tau_y_std_n, po.lf_err_max_m, po.tau_y_std_n, po.bias
    );
    // The raw measurement is off the LF position by the full wave motion (≈1.5 m peak).
    assert!(raw.lf_err_max_m > 1.0);
    // The filter removes most of it ...
    assert!(
        po.lf_err_max_m < 0.3 * raw.lf_err_max_m,
        "{} vs {}",
        po.lf_err_max_m,
        raw.lf_err_max_m
    );
    // ... and of the wave-frequency thrust demand.
    assert!(po.tau_y_std_n < 0.3 * raw.tau_y_std_n, "{} vs {}", po.tau_y_std_n, raw.tau_y_std_n);
    // The bias estimate is the applied load (earth frame), within 10 % (its steady state is
    // d/(1 + K4/(T K3)) = d/1.01 with the default tuning).
    let d = Vector3::new(2e5, -3e5, 5e6);
    for i in 0..3 {
        assert!(
            (po.bias[i] - d[i]).abs() < 0.1 * d[i].abs(),
            "axis {i}: {} vs {}",
            po.bias[i],
            d[i]
        );
    }
}
