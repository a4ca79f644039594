//! Closed loop against the nominal 3-DOF vessel of `common` (not the plant crate).

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::{Vessel, paper_cfg, run};
use controller::Controller;
use nalgebra::Vector3;
use protocol::{ControlLaw, status};

/// The paper's law converges from a 5 m offset when sampled fast enough. At 50 Hz: see the
/// next test for the default 0.1 s.
#[test]
fn obrc_converges_from_an_offset() {
    let mut cfg = paper_cfg(ControlLaw::Obrc);
    cfg.period_us = 20_000;
    let mut ctl: Controller<f64> = cfg.try_build().unwrap();
    let mut v = Vessel::new(Vector3::new(5.0, -3.0, 0.05));
    let rec = run(&mut ctl, &mut v, 30_000, |_, _, _| {});
    let last = rec.last().unwrap();
    assert!(last.cmd.status & status::LAW_OBRC != 0 && last.cmd.status & status::ACTIVE != 0);
    assert!(last.eta.xy().norm() < 1e-3 && last.eta.z.abs() < 1e-4, "not converged: {}", last.eta);
    assert!(last.nu.norm() < 1e-3, "{}", last.nu);
}

/// docs/MODEL.md §5.1's sampled-data caution, measured: at the default h_c = 0.1 s the paper's law
/// through a zero-order hold is unstable near the setpoint (a 5 cm offset grows) and settles
/// in a limit cycle of a few centimetres, which ρ1's growth with ‖η̂‖‖η̃‖ bounds. This test pins
/// that behaviour so that a change to it is noticed; it is a property of the law, not a goal.
#[test]
fn obrc_at_default_period_settles_in_a_small_limit_cycle() {
    for off in [0.05, 0.5] {
        let mut ctl: Controller<f64> = paper_cfg(ControlLaw::Obrc).try_build().unwrap();
        let mut v = Vessel::new(Vector3::new(off, -0.6 * off, 0.01 * off));
        let rec = run(&mut ctl, &mut v, 6000, |_, _, _| {});
        let tail = &rec[5000..];
        let amp = tail.iter().map(|r| r.eta.xy().norm()).fold(0.0, f64::max);
        eprintln!("offset {off} m: limit cycle amplitude {amp:.4} m over the last 100 s");
        assert!(amp > 0.02 && amp < 0.15, "offset {off}: amplitude {amp}");
        assert!(tail.iter().all(|r| r.cmd.status & status::ACTIVE != 0));
    }
}

/// The documented extensions at the default 0.1 s: a stiffness weight Λ = 0.1 s⁻² (instead of
/// the paper's I) makes the linearised sampled-data loop stable (the check says so), and the cap
/// ρ1 ≤ 1 s⁻¹ keeps (ρ+ρ1)h small in large transients; together the law converges from 5 m.
/// Without the cap the same start creeps (ρ1's damping) or, at Λ = 0.3, diverges: docs/MODEL.md
/// §5.1's "(ρ+ρ1)h of order 2", measured. The controller's input checks then reject the
/// runaway samples, and no command is ever non-finite.
#[test]
fn obrc_extensions_converge_at_default_period() {
    let mut cfg = paper_cfg(ControlLaw::Obrc);
    cfg.obrc.stiffness_weight = [0.1; 3];
    cfg.obrc.rho1_max_per_s = Some(1.0);
    assert!(cfg.check().unwrap().sampled_loop_stable());
    let mut ctl: Controller<f64> = cfg.try_build().unwrap();
    let mut v = Vessel::new(Vector3::new(5.0, -3.0, 0.05));
    let rec = run(&mut ctl, &mut v, 10_000, |_, _, _| {});
    let last = rec.last().unwrap();
    assert!(last.eta.xy().norm() < 1e-3 && last.eta.z.abs() < 1e-4, "not converged: {}", last.eta);

    let mut cfg = paper_cfg(ControlLaw::Obrc);
    cfg.obrc.stiffness_weight = [0.3; 3];
    assert!(cfg.check().unwrap().sampled_loop_stable(), "linearly stable, yet:");
    let mut ctl: Controller<f64> = cfg.try_build().unwrap();
    let mut v = Vessel::new(Vector3::new(5.0, -3.0, 0.05));
    let mut diverged = false;
    for r in run(&mut ctl, &mut v, 3000, |_, _, _| {}) {
        assert!(r.cmd.tau.iter().all(|x| x.is_finite()), "{:?}", r.cmd);
        let e = r.eta.xy().norm();
        diverged |= e.is_nan() || e > 10.0;
    }
    assert!(diverged, "Λ = 0.3 without the cap was expected to diverge from 5 m");
    eprintln!("diverging run: {:?}, mode {:?}", ctl.diagnostics(), ctl.mode());
    // The runaway samples trip the input checks (jump, range); every command stays finite.
    let d = ctl.diagnostics();
    assert!(d.sensor_jumps + d.sensor_invalid + d.numeric_faults > 0);
}

/// Thrusters actuation on the default layout (ideal thrusters that follow their commands): the
/// PID's demands stay within capacity and it converges as in `paper` actuation once the
/// azimuths have turned. A coarse azimuth hold (below `hold_thrust_frac` of its rating an
/// azimuth keeps its angle) leaves a residual: at 1 % (6 kN) the small demands near the
/// setpoint are delivered only in projection; at the default 0.1 % and with no hold the loop
/// converges as in `paper` mode.
#[test]
fn pid_with_thrusters_converges() {
    for hold in [0.01, 0.001, 0.0] {
        let mut cfg = controller::ControllerConfig::with_thrusters(
            common::MASS,
            common::DAMPING,
            ControlLaw::Pid,
            controller::default_layout(86.422, 0.0),
        );
        cfg.allocation.hold_thrust_frac = hold;
        let mut ctl: Controller<f64> = cfg.try_build().unwrap();
        let mut v = Vessel::new(Vector3::new(3.0, -2.0, 0.02));
        let rec = run(&mut ctl, &mut v, 40_000, |_, _, _| {});
        assert!(
            rec.iter().all(|r| r.cmd.status & status::SATURATED == 0 && r.cmd.thrusters.len() == 6)
        );
        let last = rec.last().unwrap();
        eprintln!("hold {hold}: error after 4000 s {:?}", last.eta);
        if hold >= 0.01 {
            assert!(last.eta.xy().norm() < 0.05 && last.eta.z.abs() < 5e-3, "{}", last.eta);
        } else {
            assert!(last.eta.xy().norm() < 0.01 && last.eta.z.abs() < 1e-3, "{}", last.eta);
        }
    }
}

#[test]
fn pid_converges_from_an_offset() {
    let mut ctl: Controller<f64> = paper_cfg(ControlLaw::Pid).try_build().unwrap();
    let mut v = Vessel::new(Vector3::new(10.0, -6.0, 0.1));
    let rec = run(&mut ctl, &mut v, 40_000, |_, _, _| {});
    let last = rec.last().unwrap();
    assert!(last.cmd.status & status::LAW_OBRC == 0 && last.cmd.status & status::ACTIVE != 0);
    // 4000 s is about 25 time constants of the slow pair's 1/0.0063 s decay.
    assert!(last.eta.xy().norm() < 0.01 && last.eta.z.abs() < 1e-3, "not converged: {}", last.eta);
}

/// V2 = ½(η̂ᵀη̂ + ν̂ᵀν̂) decreases along OBRC trajectories without disturbance.
///
/// Not step by step: V̇2 = −η̂ᵀKη̂ − (ρ+ρ1)‖ν̂‖² + η̃ᵀK1η̂ has the indefinite cross term, and
/// with K = K1 the observer holds η̂ near half of η (η̃ ≈ η̂), so V2 rises for part of each
/// 1 rad/s oscillation. What decreases is its envelope: the maximum of V2 over each 10 s
/// window (longer than the 6.3 s oscillation) falls from window to window.
#[test]
fn obrc_v2_decreases_without_disturbance() {
    for eta0 in [
        Vector3::new(5.0, -3.0, 0.05),
        Vector3::new(-20.0, 10.0, -0.3),
        Vector3::new(0.0, 1.0, 0.0),
    ] {
        let mut cfg = paper_cfg(ControlLaw::Obrc);
        cfg.period_us = 20_000;
        let mut ctl: Controller<f64> = cfg.try_build().unwrap();
        let mut v = Vessel::new(eta0);
        let mut v2 = Vec::new();
        run(&mut ctl, &mut v, 30_000, |_, c, _| {
            let s = c.obrc_state().unwrap();
            v2.push(s.v2(c.obrc_gains()));
        });
        let env: Vec<f64> = v2.chunks(500).map(|w| w.iter().copied().fold(0.0, f64::max)).collect();
        for (k, w) in env.windows(2).enumerate() {
            if w[0] < 1e-18 {
                break;
            }
            assert!(w[1] < w[0], "η0 = {eta0}: envelope rose in window {k}: {} -> {}", w[0], w[1]);
        }
        assert!(v2.last().unwrap() < &(v2[0] * 1e-6), "{} -> {}", v2[0], v2.last().unwrap());
    }
}

/// The PID closed loop has the poles §5.2 works out from the gains: a lightly damped pair near
/// a 600 s period. Measured from a simulated surge response (zero crossings and successive
/// extrema), then compared with the roots of s³ + (KD + d/m) s² + KP s + KI found numerically
/// here (the vessel's own damping d/m adds to KD).
#[test]
fn pid_poles_from_simulated_response() {
    let mut ctl: Controller<f64> = paper_cfg(ControlLaw::Pid).try_build().unwrap();
    let mut v = Vessel::new(Vector3::new(10.0, 0.0, 0.0));
    let rec = run(&mut ctl, &mut v, 30_000, |_, _, _| {});
    let x: Vec<(f64, f64)> = rec.iter().map(|r| (r.t_s, r.eta.x)).collect();
    // Skip the fast real pole (time constant ~15 s): look after 300 s.
    let tail: Vec<&(f64, f64)> = x.iter().filter(|p| p.0 > 300.0).collect();
    let mut crossings = Vec::new();
    for w in tail.windows(2) {
        let ((t0, x0), (t1, x1)) = (*w[0], *w[1]);
        if x0.signum() != x1.signum() && x0 != 0.0 {
            crossings.push(t0 + (t1 - t0) * x0 / (x0 - x1));
        }
    }
    assert!(crossings.len() >= 4, "{crossings:?}");
    let half_periods: Vec<f64> = crossings.windows(2).map(|w| w[1] - w[0]).collect();
    let period =
        2.0 * half_periods.iter().take(4).sum::<f64>() / 4.0_f64.min(half_periods.len() as f64);
    // Extrema between crossings: |x| decays as exp(σ t).
    let mut peaks = Vec::new();
    for w in crossings.windows(2).take(4) {
        let p = tail
            .iter()
            .filter(|p| p.0 > w[0] && p.0 < w[1])
            .map(|p| (p.0, p.1.abs()))
            .fold((0.0, 0.0), |a, b| if b.1 > a.1 { b } else { a });
        peaks.push(p);
    }
    let decay =
        (peaks[peaks.len() - 1].1 / peaks[0].1).ln() / (peaks[peaks.len() - 1].0 - peaks[0].0);

    // Roots of the per-axis polynomial, found by Newton from a real-axis bracket + deflation.
    let (kp, ki, kd) = (0.001, 1e-5, 0.08 + common::DAMPING[0][0] / common::MASS[0][0]);
    let p = |s: f64| s * s * s + kd * s * s + kp * s + ki;
    let (mut lo, mut hi) = (-1.0, 0.0);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if p(mid) > 0.0 { hi = mid } else { lo = mid }
    }
    let r = 0.5 * (lo + hi);
    // Deflate: s² + b s + c with b = kd + r, c = ki / (−r).
    let b = kd + r;
    let c = -ki / r;
    let re = -b / 2.0;
    let im = (c - re * re).sqrt();
    let period_pred = 2.0 * std::f64::consts::PI / im;
    eprintln!(
        "simulated: period {period:.1} s, decay {decay:.5} 1/s; polynomial: real root {r:.4}, pair {re:.5} ± {im:.5}i (period {period_pred:.1} s)"
    );
    assert!((500.0..700.0).contains(&period), "period {period}");
    assert!((period - period_pred).abs() < 0.03 * period_pred, "{period} vs {period_pred}");
    assert!((decay - re).abs() < 0.1 * re.abs(), "{decay} vs {re}");
}

/// f32 (target) and f64 (host) runs of the same closed loop agree. Tolerance: 1 mm in
/// position and 10⁻⁴ rad in heading over the whole run, the resolution the wire's f32 keeps
/// (protocol::messages docs); both controllers see the same f32 samples and send f32 τ.
/// The paper OBRC at 0.1 s is unstable on this barge (its sampled-data poles are just outside
/// the unit circle, see the design report) and its excursion grows from 5 m to about 180 m over
/// the run, which amplifies every rounding difference with it; so the position tolerance also
/// allows 10⁻⁵ of the largest excursion (f32 has 6·10⁻⁸ relative precision per operation).
#[test]
fn f32_and_f64_closed_loops_agree() {
    for (law, period_us) in
        [(ControlLaw::Obrc, 100_000), (ControlLaw::Obrc, 20_000), (ControlLaw::Pid, 100_000)]
    {
        let steps = if law == ControlLaw::Obrc { 3000 } else { 20_000 };
        let eta0 = Vector3::new(5.0, -3.0, 0.05);
        let traj = |rec: Vec<common::Rec>| rec.into_iter().map(|r| r.eta).collect::<Vec<_>>();
        let mut cfg = paper_cfg(law);
        cfg.period_us = period_us;
        let mut c64: Controller<f64> = cfg.try_build().unwrap();
        let mut c32: Controller<f32> = cfg.try_build().unwrap();
        let a = traj(run(&mut c64, &mut Vessel::new(eta0), steps, |_, _, _| {}));
        let b = traj(run(&mut c32, &mut Vessel::new(eta0), steps, |_, _, _| {}));
        let (mut dpos, mut dpsi, mut excursion) = (0.0f64, 0.0f64, 0.0f64);
        for (x, y) in a.iter().zip(&b) {
            dpos = dpos.max((x.xy() - y.xy()).norm());
            dpsi = dpsi.max((x.z - y.z).abs());
            excursion = excursion.max(x.xy().norm());
        }
        eprintln!("{law:?} at {period_us} µs: max f32/f64 difference {dpos:.3e} m, {dpsi:.3e} rad");
        let tol = 1e-3 + 1e-5 * excursion;
        assert!(dpos < tol && dpsi < 1e-4, "{law:?}: {dpos} m (tolerance {tol}), {dpsi} rad");
    }
}

/// The tuned OBRC of docs/VALIDATION.md in thrusters mode: Λ, the ρ1 cap and the disturbance
/// estimate (bounded like the PID's integral).
fn tuned_obrc_thrusters() -> controller::ControllerConfig {
    let mut cfg = controller::ControllerConfig::with_thrusters(
        common::MASS,
        common::DAMPING,
        ControlLaw::Obrc,
        controller::default_layout(86.422, 0.0),
    );
    cfg.obrc.stiffness_weight = [0.01, 0.01, 0.008];
    cfg.obrc.rho1_max_per_s = Some(0.05);
    cfg.obrc.disturbance_estimate = Some(controller::DisturbanceEstimate {
        gain_per_s3: [1e-4, 1e-4, 4e-5],
        limit_mps2: cfg.pid.integral_limit,
    });
    cfg
}

/// Long enough for the integrators to take a load over: five periods of the PID's slow pair.
const LINEAR_HOLD_S: f64 = 3000.0;

/// What [`load_and_release`] measured.
struct Release {
    /// The largest sway excursion while the load acts (m).
    excursion_m: f64,
    /// The largest excursion past the setpoint, to the other side, after it goes (m).
    overshoot_m: f64,
    /// Whether any command saturated.
    saturated: bool,
}

/// A sway load (earth frame, N) held for `on_s` from the setpoint, then removed; 3000 s after.
fn load_and_release(cfg: &controller::ControllerConfig, load_n: f64, on_s: f64) -> Release {
    let mut ctl: Controller<f64> = cfg.try_build().unwrap();
    let mut v = Vessel::new(Vector3::zeros());
    let h = ctl.period_us() as f64 * 1e-6;
    let steps = ((on_s + 3000.0) / h) as usize;
    let rec = run(&mut ctl, &mut v, steps, |k, _, v| {
        v.dist =
            if (k as f64) * h < on_s { Vector3::new(0.0, load_n, 0.0) } else { Vector3::zeros() };
    });
    let on = (on_s / h) as usize;
    Release {
        excursion_m: rec[..on].iter().map(|r| r.eta.y).fold(0.0, f64::max),
        overshoot_m: rec[on..].iter().map(|r| -r.eta.y).fold(0.0, f64::max),
        saturated: rec.iter().any(|r| r.cmd.status & status::SATURATED != 0),
    }
}

/// Anti-wind-up (docs/MODEL.md §5.2), checked against the linear response: a sway load 25 %
/// beyond what the six thrusters can give saturates the allocation and the vessel drifts off;
/// when the load goes, the law brings it back. An integrator (the PID's ∫η, the OBRC's b̂)
/// that kept integrating the error the thrusters could not meet would carry the vessel far
/// past the setpoint on its way back. The stated bound: the integrator's share of that overshoot
/// (the run with it minus the run without it) is at most what releasing the largest load the
/// integrator can hold (its bound times the sway mass, 4.2 MN) gives in the linear regime, once
/// the integrator holds it whole. That share comes from a 1 MN load (no saturation) held until
/// the integrator has taken it over, scaled by the load: the loop is linear there, so the
/// response scales exactly. A 10 % allowance covers what the mirror leaves out: the vessel comes
/// back into the linear zone with speed. The PID's integrator sits at its bound when the load
/// goes, so its share is that of the bound (31.0 m against 31.1 m); with the bound 20 times
/// larger the same run overshoots by 67.9 m and fails.
#[test]
fn a_load_beyond_capacity_and_back_recovers_without_wind_up() {
    let mut pid = controller::ControllerConfig::with_thrusters(
        common::MASS,
        common::DAMPING,
        ControlLaw::Pid,
        controller::default_layout(86.422, 0.0),
    );
    pid.allocation.hold_thrust_frac = 0.001;
    let mut pid_without = pid.clone();
    pid_without.pid.ki_per_s3 = [0.0; 3];
    let obrc = tuned_obrc_thrusters();
    let mut obrc_without = obrc.clone();
    obrc_without.obrc.disturbance_estimate = None;
    let (linear_n, beyond_n) = (1.0e6, 4.5e6);
    let held_n = pid.pid.integral_limit[1] * common::MASS[1][1];
    for (name, with, without) in [("PID", &pid, &pid_without), ("OBRC", &obrc, &obrc_without)] {
        for on_s in [120.0, 300.0] {
            let lin = load_and_release(with, linear_n, LINEAR_HOLD_S);
            let lin0 = load_and_release(without, linear_n, LINEAR_HOLD_S);
            assert!(!lin.saturated && !lin0.saturated, "{name}: the 1 MN load saturated");
            let bound = (lin.overshoot_m - lin0.overshoot_m).max(0.0) * held_n / linear_n;
            let sat = load_and_release(with, beyond_n, on_s);
            let sat0 = load_and_release(without, beyond_n, on_s);
            assert!(sat.saturated && sat0.saturated, "{name}: the 4.5 MN load did not saturate");
            let share = sat.overshoot_m - sat0.overshoot_m;
            eprintln!(
                "{name}, 4.5 MN for {on_s} s: excursion {:.1} m, overshoot {:.1} m ({:.1} m without \
                 the integrator): the integrator's share {share:.1} m, bound {bound:.1} m",
                sat.excursion_m, sat.overshoot_m, sat0.overshoot_m
            );
            assert!(
                share <= bound,
                "{name}, {on_s} s: the integrator adds {share:.1} m > {bound:.1} m"
            );
        }
    }
}
