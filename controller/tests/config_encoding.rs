//! The configuration as the configuration load carries it (`ControllerConfig::encode`/`decode`),
//! and the redundancy groups' check and digest.

mod common;

use controller::{
    ConfigError, ControllerConfig, DisturbanceEstimate, Estimator, PassiveObserverConfig,
    ThrusterKind, WindFeedForward, default_groups, default_layout,
};
use protocol::{CONFIG_CHUNK_LEN, ControlLaw, MAX_CONFIG_LEN};

/// The T-U barge in thrusters mode with every optional part present: the largest configuration
/// the harness sends.
fn full() -> ControllerConfig {
    let mut c = ControllerConfig::with_thrusters(
        common::MASS,
        common::DAMPING,
        ControlLaw::Obrc,
        default_layout(86.422, 0.0),
    );
    c.redundancy_groups = default_groups();
    c.estimator = Estimator::PassiveObserver(PassiveObserverConfig::default());
    c.obrc.rho1_max_per_s = Some(0.05);
    c.obrc.disturbance_estimate =
        Some(DisturbanceEstimate { gain_per_s3: [1e-4, 1e-4, 4e-5], limit_mps2: [0.05; 3] });
    c.obrc.wind_feed_forward = Some(WindFeedForward {
        rho_air_kgpm3: 1.226,
        frontal_area_m2: 1000.0,
        lateral_area_m2: 3000.0,
        length_m: 180.0,
        cx: 0.7,
        cy: 0.8,
        cn: 0.1,
        gain: 0.5,
    });
    c.obrc.bounds.h_diag = Some([0.1, 0.2, 0.3]);
    c.input.heartbeat_timeout_us = Some(3_000_000);
    for t in c.thrusters.iter_mut() {
        if let ThrusterKind::Azimuth { arc_rad, .. } = &mut t.kind {
            *arc_rad = Some([-1.0, 4.2]);
        }
    }
    c
}

#[test]
fn config_encoding_round_trips_exactly_and_fits_the_load() {
    for (name, cfg) in
        [("paper", common::paper_cfg(ControlLaw::Pid)), ("thrusters, all options", full())]
    {
        let mut buf = [0u8; MAX_CONFIG_LEN];
        let n = cfg.encode(&mut buf).unwrap();
        let back = ControllerConfig::decode(&buf[..n]).unwrap();
        assert_eq!(back, cfg, "{name}");
        assert_eq!(back.digest(), cfg.digest(), "{name}");
        println!(
            "{name}: {n} bytes, {} chunks of at most {CONFIG_CHUNK_LEN}",
            n.div_ceil(CONFIG_CHUNK_LEN)
        );
        // Cut short or with a byte too many, it is refused, not half read.
        assert!(ControllerConfig::decode(&buf[..n - 1]).is_err(), "{name}");
        assert!(ControllerConfig::decode(&buf[..n + 1]).is_err(), "{name}");
    }
    let mut small = [0u8; 64];
    assert_eq!(full().encode(&mut small), Err(protocol::Error::TooLong));
}

#[test]
fn redundancy_groups_are_checked_against_the_layout() {
    let ok = full();
    assert!(ok.check().is_ok());
    for (mask, reason) in [
        (0u8, "a group names no thruster"),
        (0b100_0000, "a group names a thruster beyond the layout"),
        (0b11_1111, "a group names every thruster: its loss leaves none"),
    ] {
        let mut c = ok.clone();
        c.redundancy_groups[1] = mask;
        assert_eq!(
            c.check().unwrap_err(),
            ConfigError::Invalid { field: "redundancy_groups", reason },
            "{mask:#b}"
        );
    }
    // Paper actuation keeps the layout, so its groups are checked too.
    let mut p = common::paper_cfg(ControlLaw::Obrc);
    assert_eq!(p.redundancy_groups, default_groups());
    p.redundancy_groups.push(0).unwrap();
    assert!(p.check().is_err());
    // No groups is a valid configuration (nothing to analyse).
    let mut none = ok.clone();
    none.redundancy_groups.clear();
    assert!(none.check().is_ok());
}

#[test]
fn the_digest_covers_the_groups() {
    let a = full();
    let mut b = a.clone();
    b.redundancy_groups[0] = 0b00_0001;
    let mut c = a.clone();
    c.redundancy_groups.pop();
    assert_ne!(a.digest(), b.digest());
    assert_ne!(a.digest(), c.digest());
    assert_ne!(b.digest(), c.digest());
}

#[test]
fn an_azimuth_arc_is_checked_and_in_the_digest() {
    let ok = full();
    assert!(ok.check().is_ok());
    let tau = std::f64::consts::TAU;
    for arc in [[0.1, 1.0], [-1.0, -0.1], [-3.2, 3.2], [0.0, 0.0], [f64::NAN, 1.0], [-tau, 0.0]] {
        let mut c = ok.clone();
        if let ThrusterKind::Azimuth { arc_rad, .. } = &mut c.thrusters[2].kind {
            *arc_rad = Some(arc);
        }
        assert!(
            matches!(c.check(), Err(ConfigError::Invalid { field: "thrusters.arc_rad", .. })),
            "{arc:?}: {:?}",
            c.check()
        );
    }
    let mut narrower = ok.clone();
    if let ThrusterKind::Azimuth { arc_rad, .. } = &mut narrower.thrusters[2].kind {
        *arc_rad = Some([-1.0, 4.1]);
    }
    let mut free = ok.clone();
    if let ThrusterKind::Azimuth { arc_rad, .. } = &mut free.thrusters[2].kind {
        *arc_rad = None;
    }
    assert!(narrower.check().is_ok() && free.check().is_ok());
    assert_ne!(ok.digest(), narrower.digest());
    assert_ne!(ok.digest(), free.digest());
}
