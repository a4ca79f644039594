//! The static capability solver against closed forms, its own duality certificate and an
//! independent linear programme (microlp) on polygonised thrust discs.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::Rng;
use controller::allocation::{Kind, Thruster};
use controller::azimuth_arc::AzimuthArc;
use controller::capability::{Capability, Warm};
use controller::default_layout;
use microlp::{ComparisonOp, OptimizationDirection, Problem};
use nalgebra::{Vector2, Vector3};
use protocol::MAX_THRUSTERS;

const F: f64 = 600e3;

fn azimuth(x: f64, y: f64, f: f64) -> Thruster<f64> {
    Thruster {
        x_m: x,
        y_m: y,
        max_thrust_n: f,
        weight: 1.0,
        kind: Kind::Azimuth { max_rate_radps: 0.2, arc: None },
    }
}

/// An azimuth that may point only from `from_deg` through increasing angle to `to_deg`.
fn ranged(x: f64, y: f64, f: f64, from_deg: f64, to_deg: f64) -> Thruster<f64> {
    let arc =
        AzimuthArc { from_rad: from_deg.to_radians(), span_rad: (to_deg - from_deg).to_radians() };
    Thruster { kind: Kind::Azimuth { max_rate_radps: 0.2, arc: Some(arc) }, ..azimuth(x, y, f) }
}

fn fixed(x: f64, y: f64, angle: f64, f: f64, f_min: f64) -> Thruster<f64> {
    Thruster {
        x_m: x,
        y_m: y,
        max_thrust_n: f,
        weight: 1.0,
        kind: Kind::Fixed { angle_rad: angle, min_thrust_n: f_min },
    }
}

fn barge() -> Vec<Thruster<f64>> {
    default_layout(86.422, 0.0).iter().map(Thruster::from_config).collect()
}

fn all() -> [bool; MAX_THRUSTERS] {
    [true; MAX_THRUSTERS]
}

fn without(lost: &[usize]) -> [bool; MAX_THRUSTERS] {
    let mut a = all();
    for &i in lost {
        a[i] = false;
    }
    a
}

/// τ made by `forces` on `thrusters`.
fn tau_of(thrusters: &[Thruster<f64>], forces: &[Vector2<f64>]) -> Vector3<f64> {
    let mut tau = Vector3::zeros();
    for (t, f) in thrusters.iter().zip(forces) {
        let (fx, fy) = match t.kind {
            Kind::Azimuth { .. } => (f.x, f.y),
            Kind::Fixed { angle_rad, .. } => (f.x * angle_rad.cos(), f.x * angle_rad.sin()),
        };
        tau += Vector3::new(fx, fy, t.x_m * fy - t.y_m * fx);
    }
    tau
}

/// The independent answer: min t subject to Σ Bᵢ fᵢ = τ with each azimuth's force a convex
/// combination of the `k` vertices of its thrust disc's inscribed polygon scaled by t (a fixed
/// thruster: its interval scaled by t). The polygon's optimum u_k bounds the disc's from above
/// and u_k·cos(π/k) from below.
fn lp_utilisation(
    thrusters: &[Thruster<f64>],
    avail: &[bool; MAX_THRUSTERS],
    tau: &Vector3<f64>,
    k: usize,
) -> Option<f64> {
    lp_in_sectors(thrusters, avail, tau, k, &[None; MAX_THRUSTERS])
}

/// Directions (unit) of the polygon inscribed in the sector from `lo` to `hi` (rad, hi > lo):
/// both edges and points between at most 2π/k apart, so the sector cut to the disc contains
/// the polygon and the polygon contains it scaled by cos(π/k).
fn sector_dirs(lo: f64, hi: f64, k: usize) -> Vec<(f64, f64)> {
    let n = ((hi - lo) / (2.0 * std::f64::consts::PI / k as f64)).ceil().max(1.0) as usize;
    (0..=n).map(|i| lo + (hi - lo) * i as f64 / n as f64).map(|a| (a.cos(), a.sin())).collect()
}

/// [`lp_utilisation`] with azimuth i confined to the sector `sectors[i]` = (lo, hi) (rad).
fn lp_in_sectors(
    thrusters: &[Thruster<f64>],
    avail: &[bool; MAX_THRUSTERS],
    tau: &Vector3<f64>,
    k: usize,
    sectors: &[Option<(f64, f64)>; MAX_THRUSTERS],
) -> Option<f64> {
    let l = 100.0;
    let mut p = Problem::new(OptimizationDirection::Minimize);
    let t = p.add_var(1.0, (0.0, f64::INFINITY));
    let mut rows: [Vec<(microlp::Variable, f64)>; 3] = [vec![], vec![], vec![]];
    for ((th, _), sector) in thrusters.iter().zip(avail).zip(sectors).filter(|((_, a), _)| **a) {
        let mut cap = vec![(t, -1.0)];
        let dirs: Vec<(f64, f64, f64)> = match (th.kind, sector) {
            (Kind::Azimuth { .. }, Some((lo, hi))) => {
                sector_dirs(*lo, *hi, k).into_iter().map(|(c, s)| (c, s, th.max_thrust_n)).collect()
            }
            (Kind::Azimuth { .. }, None) => (0..k)
                .map(|j| {
                    let a = 2.0 * std::f64::consts::PI * j as f64 / k as f64;
                    (a.cos(), a.sin(), th.max_thrust_n)
                })
                .collect(),
            (Kind::Fixed { angle_rad, min_thrust_n }, _) => {
                let mut d = vec![(angle_rad.cos(), angle_rad.sin(), th.max_thrust_n)];
                if min_thrust_n < 0.0 {
                    d.push((-angle_rad.cos(), -angle_rad.sin(), -min_thrust_n));
                }
                d
            }
        };
        for (cx, cy, f) in dirs {
            // λ ≥ 0 in units of the rating: force f·λ·(cx, cy).
            let v = p.add_var(0.0, (0.0, f64::INFINITY));
            let (fx, fy) = (f * cx / F, f * cy / F);
            rows[0].push((v, fx));
            rows[1].push((v, fy));
            rows[2].push((v, (th.x_m * fy - th.y_m * fx) / l));
            cap.push((v, 1.0));
        }
        p.add_constraint(&cap, ComparisonOp::Le, 0.0);
    }
    let rhs = [tau.x / F, tau.y / F, tau.z / (F * l)];
    for (row, r) in rows.iter().zip(rhs) {
        p.add_constraint(row, ComparisonOp::Eq, r);
    }
    p.solve().ok().map(|s| s.objective())
}

/// Checks the answer's own certificate: B f = τ, every force within utilisation × rating, the
/// bounds within the gap tolerance. Returns (upper, lower) bound.
fn certified(
    thrusters: &[Thruster<f64>],
    avail: &[bool; MAX_THRUSTERS],
    tau: &Vector3<f64>,
) -> (f64, f64) {
    let cap = Capability::new(thrusters);
    let b = cap.utilisation(tau, avail);
    assert!(b.converged, "not converged for τ = {tau:?}: {b:?}");
    let made = tau_of(thrusters, &b.forces[..thrusters.len()]);
    let scale = tau.x.abs().max(tau.y.abs()).max(tau.z.abs() / 100.0).max(1.0);
    let e = made - tau;
    assert!(
        e.x.abs().max(e.y.abs()).max(e.z.abs() / 100.0) <= 1e-9 * scale,
        "B f − τ = {e:?} for τ = {tau:?}"
    );
    for (i, (t, f)) in thrusters.iter().zip(&b.forces).enumerate() {
        let used = match t.kind {
            Kind::Azimuth { .. } => f.norm() / t.max_thrust_n,
            Kind::Fixed { min_thrust_n, .. } => {
                if f.x >= 0.0 {
                    f.x / t.max_thrust_n
                } else {
                    f.x / min_thrust_n
                }
            }
        };
        if let Kind::Azimuth { arc: Some(arc), .. } = t.kind {
            // Within the arc, to a rounding of its rating.
            let off = (f.y.atan2(f.x) - arc.from_rad).rem_euclid(2.0 * std::f64::consts::PI);
            let outside = (off - arc.span_rad).min(2.0 * std::f64::consts::PI - off).max(0.0);
            assert!(
                f.norm() * outside.min(std::f64::consts::FRAC_PI_2).sin() <= 1e-9 * t.max_thrust_n,
                "thruster {i}: {f:?} outside its arc {arc:?}"
            );
        }
        if !avail[i] {
            assert_eq!(f.norm(), 0.0, "thruster {i} is lost but allocated {f:?}");
        } else {
            assert!(
                used <= b.utilisation * (1.0 + 1e-12),
                "thruster {i}: {used} > {}",
                b.utilisation
            );
        }
    }
    assert!(b.lower_bound <= b.utilisation * (1.0 + 1e-12));
    (b.utilisation, b.lower_bound)
}

fn check_certificate(
    thrusters: &[Thruster<f64>],
    avail: &[bool; MAX_THRUSTERS],
    tau: &Vector3<f64>,
) -> f64 {
    certified(thrusters, avail, tau).0
}

/// The solver's bracket [lower, upper] and the LP's [lp·cos(π/k), lp] must overlap (both contain
/// the true optimum), up to the LP's own rounding.
fn check_against_lp(
    thrusters: &[Thruster<f64>],
    avail: &[bool; MAX_THRUSTERS],
    tau: &Vector3<f64>,
    k: usize,
) {
    let (ub, lb) = certified(thrusters, avail, tau);
    let lp = lp_utilisation(thrusters, avail, tau, k).expect("LP solves");
    let lp_low = lp * (std::f64::consts::PI / k as f64).cos();
    assert!(
        lb <= lp * (1.0 + 1e-8) && ub >= lp_low * (1.0 - 1e-8),
        "τ {tau:?}: solver [{lb}, {ub}], LP on the {k}-gon [{lp_low}, {lp}]"
    );
}

#[test]
fn symmetric_four_azimuths_in_pure_sway_and_pure_yaw_match_closed_form() {
    // Four equal azimuths at (±a, ±b): pure sway Y is met by all four pushing sideways,
    // u = Y / 4F; pure yaw N by all four pushing tangentially at radius ρ = √(a² + b²),
    // u = N / 4Fρ. Both are the best possible: each thruster contributes at most F to the
    // sway force and Fρ to the moment.
    let (a, b) = (60.0, 20.0);
    let th = [azimuth(a, b, F), azimuth(a, -b, F), azimuth(-a, b, F), azimuth(-a, -b, F)];
    let y = 1.7e6;
    let u = check_certificate(&th, &all(), &Vector3::new(0.0, y, 0.0));
    assert!((u - y / (4.0 * F)).abs() < 1e-9, "sway: {u}");
    let n = 1.1e8;
    let rho = (a * a + b * b).sqrt();
    let u = check_certificate(&th, &all(), &Vector3::new(0.0, 0.0, n));
    assert!((u - n / (4.0 * F * rho)).abs() < 1e-9, "yaw: {u}");
}

#[test]
fn tunnels_and_main_propeller_match_their_unique_allocation() {
    // Two reversible tunnels (sway) at x = 70 and 50 m and a main propeller aft on the
    // centreline (surge, astern at 60 %): three thrusters for three degrees of freedom, so the
    // allocation is unique and u is the largest of its three utilisations.
    let th = [
        fixed(70.0, 0.0, std::f64::consts::FRAC_PI_2, 300e3, -300e3),
        fixed(50.0, 0.0, std::f64::consts::FRAC_PI_2, 200e3, -200e3),
        fixed(-80.0, 0.0, 0.0, 1e6, -600e3),
    ];
    let mut rng = Rng(7);
    for _ in 0..200 {
        let tau = Vector3::new(rng.uni(-1.5e6, 1.5e6), rng.uni(-4e5, 4e5), rng.uni(-3e7, 3e7));
        // f1 + f2 = Y, 70 f1 + 50 f2 = N.
        let f1 = (tau.z - 50.0 * tau.y) / 20.0;
        let f2 = tau.y - f1;
        let prop = if tau.x >= 0.0 { tau.x / 1e6 } else { -tau.x / 600e3 };
        let expect = (f1.abs() / 300e3).max(f2.abs() / 200e3).max(prop);
        let u = check_certificate(&th, &all(), &tau);
        assert!((u - expect).abs() <= 1e-6 * expect, "τ {tau:?}: {u} against {expect}");
    }
}

#[test]
fn agrees_with_an_independent_linear_programme_on_random_loads_and_failures() {
    let th = barge();
    let mut rng = Rng(11);
    let groups: [&[usize]; 5] = [&[], &[0], &[0, 1], &[2, 3], &[4, 5]];
    for i in 0..300 {
        let lost = groups[i % groups.len()];
        let tau = Vector3::new(rng.uni(-3e6, 3e6), rng.uni(-3e6, 3e6), rng.uni(-2e8, 2e8));
        check_against_lp(&th, &without(lost), &tau, 256);
    }
}

#[test]
fn a_mixed_layout_agrees_with_the_linear_programme() {
    // Azimuths aft, reversible tunnels forward, a non-reversible fixed propeller.
    let th = [
        azimuth(-70.0, 15.0, 500e3),
        azimuth(-70.0, -15.0, 500e3),
        fixed(80.0, 0.0, std::f64::consts::FRAC_PI_2, 250e3, -250e3),
        fixed(70.0, 0.0, std::f64::consts::FRAC_PI_2, 250e3, -250e3),
        fixed(-85.0, 0.0, 0.0, 800e3, 0.0),
    ];
    let mut rng = Rng(3);
    for _ in 0..200 {
        let tau = Vector3::new(rng.uni(-1e6, 2e6), rng.uni(-1.5e6, 1.5e6), rng.uni(-1e8, 1e8));
        check_against_lp(&th, &all(), &tau, 256);
    }
}

#[test]
fn a_load_the_thrusters_left_cannot_make_is_infinite() {
    let th = barge();
    // Nothing left.
    let b = Capability::new(&th).utilisation(&Vector3::new(1e5, 0.0, 0.0), &[false; MAX_THRUSTERS]);
    assert!(b.utilisation.is_infinite());
    // One azimuth spans only the plane τz = x fy − y fx: a pure moment is outside it.
    let one = [azimuth(50.0, 0.0, F)];
    let b = Capability::new(&one).utilisation(&Vector3::new(0.0, 0.0, 1e6), &all());
    assert!(b.utilisation.is_infinite(), "{b:?}");
    // ... and a load inside it is made exactly: sway 3e5 N at 50 m gives 1.5e7 N·m.
    let u = check_certificate(&one, &all(), &Vector3::new(0.0, 3e5, 1.5e7));
    assert!((u - 0.5).abs() < 1e-6, "{u}");
    // A non-reversible propeller cannot pull astern.
    let prop = [fixed(-80.0, 0.0, 0.0, 1e6, 0.0), azimuth(60.0, 0.0, F)];
    let b = Capability::new(&prop).utilisation(&Vector3::new(-1e5, 0.0, 0.0), &all());
    assert!(b.utilisation.is_finite(), "the azimuth can pull astern: {b:?}");
    let b = Capability::new(&prop).utilisation(&Vector3::new(-1e5, 0.0, 0.0), &without(&[1]));
    assert!(b.utilisation.is_infinite(), "{b:?}");
    // Zero load needs nothing.
    let b = Capability::new(&th).utilisation(&Vector3::zeros(), &all());
    assert_eq!(b.utilisation, 0.0);
}

#[test]
fn losing_thrusters_never_lowers_the_utilisation() {
    let th = barge();
    let cap = Capability::new(&th);
    let mut rng = Rng(5);
    for _ in 0..200 {
        let tau = Vector3::new(rng.uni(-2e6, 2e6), rng.uni(-2e6, 2e6), rng.uni(-1e8, 1e8));
        let intact = cap.utilisation(&tau, &all()).utilisation;
        for lost in [[0usize, 1], [2, 3], [4, 5], [0, 2], [1, 5]] {
            let u = cap.utilisation(&tau, &without(&lost)).utilisation;
            assert!(u >= intact * (1.0 - 1e-9), "{lost:?}: {u} < intact {intact}");
        }
    }
}

#[test]
fn f32_warm_start_tracks_the_f64_cold_solve_along_a_load_ramp() {
    // The on-board form: single precision, warm started from the previous period, a bounded
    // number of Newton iterations per period. Along a ramp that turns the load through 180° in
    // 1000 periods it stays within 2·10⁻³ of the f64 cold solve.
    let th64 = barge();
    let th32: Vec<Thruster<f32>> =
        default_layout(86.422, 0.0).iter().map(Thruster::from_config).collect();
    let c64 = Capability::new(&th64);
    let c32 = Capability::new(&th32);
    let avail = without(&[0, 1]);
    let mut warm = Warm::<f32>::default();
    let mut worst = 0.0_f64;
    for k in 0..1000 {
        let a = std::f64::consts::PI * k as f64 / 1000.0;
        let mag = 0.5e6 + 1.5e6 * k as f64 / 1000.0;
        let tau = Vector3::new(mag * a.cos(), mag * a.sin(), 2e7 * (3.0 * a).sin());
        let exact = c64.utilisation(&tau, &avail).utilisation;
        let t32 = Vector3::new(tau.x as f32, tau.y as f32, tau.z as f32);
        let u = c32.utilisation_warm(&t32, &avail, &mut warm, 4);
        worst = worst.max((f64::from(u) - exact).abs() / exact);
    }
    assert!(worst < 2e-3, "worst relative difference {worst}");
}

/// Closed forms of restricted arcs, two 600 kN azimuths at the same point (x = 50 m, on the
/// centreline; every load below has τz = 50·Y, so only the force balance counts). The largest
/// force along unit direction d that a free azimuth (disc of radius F) and a sector S can make
/// is the largest t with dist(t·d, S ∩ disc) ≤ F:
/// - S = [−90°, 0°], d at 45°: the nearest point of S is on its 0° edge, t·sin 45° ≤ F, so
///   t = √2·F (2F with no arc); d at −45° lies in S: 2F;
/// - S = [−90°, 60°], d at 120°: on the 60° edge, t·sin 60° ≤ F, t = 2F/√3;
/// - both on [−150°, 150°] and d astern: each gives at most F·cos 30° astern, t = √3·F;
/// - one alone on [−150°, 150°]: nothing astern (infinite), F along 150°.
#[test]
fn restricted_arcs_match_closed_forms() {
    let x = 50.0;
    let load = |mag: f64, deg: f64| {
        let (s, c) = f64::to_radians(deg).sin_cos();
        Vector3::new(mag * c, mag * s, x * mag * s)
    };
    let d = 1e6;
    let cases: [(Vec<Thruster<f64>>, f64, f64); 6] = [
        (vec![azimuth(x, 0.0, F), azimuth(x, 0.0, F)], 45.0, 2.0 * F),
        (vec![azimuth(x, 0.0, F), ranged(x, 0.0, F, -90.0, 0.0)], 45.0, 2f64.sqrt() * F),
        (vec![azimuth(x, 0.0, F), ranged(x, 0.0, F, -90.0, 0.0)], -45.0, 2.0 * F),
        (vec![azimuth(x, 0.0, F), ranged(x, 0.0, F, -90.0, 60.0)], 120.0, 2.0 * F / 3f64.sqrt()),
        (
            vec![ranged(x, 0.0, F, -150.0, 150.0), ranged(x, 0.0, F, -150.0, 150.0)],
            180.0,
            3f64.sqrt() * F,
        ),
        (vec![ranged(x, 0.0, F, -150.0, 150.0)], 150.0, F),
    ];
    for (i, (th, deg, capacity)) in cases.iter().enumerate() {
        let u = check_certificate(th, &all(), &load(d, *deg));
        assert!(
            (u - d / capacity).abs() < 1e-6 * u,
            "case {i}: u {u}, closed form {}",
            d / capacity
        );
    }
    let one = [ranged(x, 0.0, F, -150.0, 150.0)];
    let b = Capability::new(&one).utilisation(&load(d, 180.0), &all());
    assert!(b.utilisation.is_infinite(), "{b:?}");
}

/// The T-U barge with the stern pair's wash kept off each other (thruster 0, port, may not
/// push to port: allowed −60°..240°; thruster 1 the mirror, −240°..60°, both wider than π) and
/// a midship azimuth on −90°..60° (convex): the solver against the LP on the same sectors,
/// taking the best of the LPs over the four combinations of the stern pair's arc halves (the
/// union of two halves is the arc, the LP needs each convex).
#[test]
fn restricted_arcs_agree_with_the_linear_programme() {
    let mut th = barge();
    let arcs = [(0, -60.0, 240.0), (1, -240.0, 60.0), (2, -90.0, 60.0)];
    for &(i, from, to) in &arcs {
        th[i] = ranged(th[i].x_m, th[i].y_m, th[i].max_thrust_n, from, to);
    }
    let k = 256;
    let mut rng = Rng(17);
    let groups: [&[usize]; 3] = [&[], &[4, 5], &[2, 3]];
    for i in 0..300 {
        let avail = without(groups[i % groups.len()]);
        let tau = Vector3::new(rng.uni(-3e6, 3e6), rng.uni(-3e6, 3e6), rng.uni(-2e8, 2e8));
        let mut lp = f64::INFINITY;
        for combo in 0..4 {
            let mut sec = [None; MAX_THRUSTERS];
            for (bit, &(j, from, to)) in arcs.iter().enumerate() {
                let (lo, hi) = (f64::to_radians(from), f64::to_radians(to));
                let mid = 0.5 * (lo + hi);
                sec[j] = Some(if bit == 2 {
                    (lo, hi)
                } else if combo >> bit & 1 == 0 {
                    (lo, mid)
                } else {
                    (mid, hi)
                });
            }
            if let Some(v) = lp_in_sectors(&th, &avail, &tau, k, &sec) {
                lp = lp.min(v);
            }
        }
        let (ub, lb) = certified(&th, &avail, &tau);
        let lp_low = lp * (std::f64::consts::PI / k as f64).cos();
        assert!(
            lb <= lp * (1.0 + 1e-8) && ub >= lp_low * (1.0 - 1e-8),
            "case {i} τ {tau:?}: solver [{lb}, {ub}], LP on the {k}-gon sectors [{lp_low}, {lp}]"
        );
        // The arcs can only cost capacity.
        let free = Capability::new(&barge()).utilisation(&tau, &avail).utilisation;
        assert!(ub >= free * (1.0 - 1e-6), "case {i}: {ub} below the unrestricted {free}");
    }
}
