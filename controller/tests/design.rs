//! The configuration check: OBRC design conditions for the paper's gains, the discrete
//! observer's poles, and the linearised sampled-data loop checked against simulation.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::{Vessel, paper_cfg, run};
use controller::Controller;
use nalgebra::Vector3;
use protocol::ControlLaw;

#[test]
fn paper_design_report() {
    let r = paper_cfg(ControlLaw::Obrc).check().unwrap();
    for c in &r.conditions {
        eprintln!(
            "{:<42} lhs {:>12.5e}  rhs {:>12.5e}  {}",
            c.name,
            c.lhs,
            c.rhs,
            if c.met { "met" } else { "NOT met" }
        );
    }
    eprintln!(
        "H = {:?}, ‖ΔA2‖ = {:.3e} 1/s, ‖Δd‖ = {:.3e} m/s²",
        r.h_diag, r.delta_a2_per_s, r.delta_d_mps2
    );
    eprintln!(
        "observer |z|max: {:.6} (ρ1 = 0), {:.6} (worst ρ1)",
        r.observer_radius_rho1_zero, r.observer_radius_worst
    );
    eprintln!("sampled-data loop |z|max per axis at 0.1 s: {:?}", r.sampled_loop_radius);
    assert!(r.observer_radius_worst < 1.0);
    // With this vessel's sway–yaw coupling the symmetric part of Â2 = M⁻¹D is indefinite, so
    // (19) fails for any H; the others are evaluated at H from the smallest eigenvalue of M⁻¹D.
    assert!(r.conditions[1].lhs < 0.0 && !r.conditions[1].met);
    assert!(r.conditions[0].met && r.conditions[2].met, "K, K1 against the fender-stiffness ΔA1");
    // Without the coupling, λmin(sym Â2) = min dᵢ/mᵢ = surge's 2.7e5/5.5e7 and (19) holds by
    // the default H (half its bound).
    let mut cfg = paper_cfg(ControlLaw::Obrc);
    cfg.vessel.mass[1][2] = 0.0;
    cfg.vessel.mass[2][1] = 0.0;
    let r = cfg.check().unwrap();
    for c in &r.conditions {
        eprintln!(
            "decoupled: {:<42} lhs {:>12.5e}  rhs {:>12.5e}  {}",
            c.name,
            c.lhs,
            c.rhs,
            if c.met { "met" } else { "NOT met" }
        );
    }
    assert!((r.conditions[1].lhs - 2.7e5 / 5.5e7).abs() < 1e-12 && r.conditions[1].met);
}

/// The linear analysis agrees with the closed-loop simulation of `closed_loop.rs`: unstable at
/// the default 0.1 s (the simulated loop ends in a limit cycle), stable at 0.02 s (it converges).
#[test]
fn sampled_loop_analysis_matches_simulation() {
    for (period_us, stable) in [(100_000u64, false), (50_000, true), (20_000, true), (10_000, true)]
    {
        let mut cfg = paper_cfg(ControlLaw::Obrc);
        cfg.period_us = period_us;
        let r = cfg.check().unwrap();
        eprintln!(
            "h = {} s: sampled-data radius {:?}",
            period_us as f64 * 1e-6,
            r.sampled_loop_radius
        );
        assert_eq!(r.sampled_loop_stable(), stable, "{period_us} µs: {:?}", r.sampled_loop_radius);
        // Simulation from a small offset, where ρ1 stays small and the linear analysis applies.
        let mut ctl: Controller<f64> = cfg.try_build().unwrap();
        let mut v = Vessel::new(Vector3::new(0.01, 0.0, 0.0));
        let steps = (300_000_000 / period_us) as usize;
        let rec = run(&mut ctl, &mut v, steps, |_, _, _| {});
        let late = rec[steps * 5 / 6..].iter().map(|x| x.eta.xy().norm()).fold(0.0, f64::max);
        eprintln!("  simulated: max |η| over the last 50 s from 1 cm: {late:.3e} m");
        assert_eq!(late < 0.01, stable, "{period_us} µs: {late}");
    }
}
