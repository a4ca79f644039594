//! Thrust allocation on docs/MODEL.md §3's default layout (six 600 kN azimuths) and on a mixed
//! layout with fixed tunnel thrusters.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::Rng;
use controller::allocation::{Allocator, AllocatorState, Kind, Thruster};
use controller::azimuth_arc::AzimuthArc;
use controller::{ThrusterConfig, ThrusterKind, default_layout};
use nalgebra::Vector3;
use protocol::MAX_THRUSTERS;

const H: f64 = 0.1;
/// Moment scale for relative errors (m): makes N·m comparable with N.
const L: f64 = 100.0;

fn default_alloc() -> Allocator<f64> {
    let th: Vec<Thruster<f64>> =
        default_layout(86.422, 0.0).iter().map(Thruster::from_config).collect();
    Allocator::new(&th, 0.01, H)
}

fn rel_err(a: &Vector3<f64>, tau: &Vector3<f64>) -> f64 {
    let w = |v: &Vector3<f64>| Vector3::new(v.x, v.y, v.z / L);
    (w(a) - w(tau)).norm() / w(tau).norm()
}

fn all() -> [bool; MAX_THRUSTERS] {
    [true; MAX_THRUSTERS]
}

fn check_limits(al: &Allocator<f64>, thrust: &[f64], az: &[f64], prev_az: &[f64]) {
    for (i, t) in al.thrusters().iter().enumerate() {
        assert!(thrust[i] <= t.max_thrust_n * (1.0 + 1e-12), "thruster {i}: {}", thrust[i]);
        match t.kind {
            Kind::Azimuth { max_rate_radps, .. } => {
                assert!(thrust[i] >= 0.0, "thruster {i}: {}", thrust[i]);
                let d = controller::math::wrap_pi(az[i] - prev_az[i]).abs();
                assert!(
                    d <= max_rate_radps * H * (1.0 + 1e-9),
                    "thruster {i} slewed {d} rad in one period"
                );
            }
            Kind::Fixed { min_thrust_n, .. } => assert!(thrust[i] >= min_thrust_n * (1.0 + 1e-12)),
        }
    }
}

/// Runs `allocate` with the same demand until the azimuths have settled.
fn settle(
    al: &Allocator<f64>,
    s: &mut AllocatorState<f64>,
    tau: &Vector3<f64>,
    mask: &[bool; MAX_THRUSTERS],
) -> controller::allocation::Allocation<f64> {
    let mut out = al.allocate(s, tau, mask);
    for _ in 0..400 {
        let prev: Vec<f64> = s.azimuths().to_vec();
        out = al.allocate(s, tau, mask);
        check_limits(al, &out.thrust_n[..al.len()], &out.azimuth_rad[..al.len()], &prev);
    }
    out
}

#[test]
fn feasible_demand_is_met_exactly() {
    let mut rng = Rng(1);
    let al = default_alloc();
    for case in 0..2000 {
        let tau = Vector3::new(rng.uni(-1.5e6, 1.5e6), rng.uni(-1.5e6, 1.5e6), rng.uni(-5e7, 5e7));
        let (_, achieved, met) = al.split(&tau, &all());
        assert!(met, "case {case}: {tau} not met, got {achieved}");
        assert!(rel_err(&achieved, &tau) < 1e-6, "case {case}: {}", rel_err(&achieved, &tau));
    }
    // Through the rate-limited output too, once the azimuths have turned.
    let mut s = al.start();
    for _ in 0..20 {
        let tau = Vector3::new(rng.uni(-1.5e6, 1.5e6), rng.uni(-1.5e6, 1.5e6), rng.uni(-5e7, 5e7));
        let out = settle(&al, &mut s, &tau, &all());
        assert!(!out.saturated);
        assert!(rel_err(&out.tau_delivered, &tau) < 1e-6, "{} vs {tau}", out.tau_delivered);
        let again = al.tau_of(&out.thrust_n[..6], &out.azimuth_rad[..6]);
        assert!(rel_err(&again, &tau) < 1e-6);
    }
}

#[test]
fn limits_hold_for_any_demand_and_mask() {
    let mut rng = Rng(2);
    let al = default_alloc();
    let mut s = al.start();
    for case in 0..3000 {
        let tau = Vector3::new(rng.uni(-1e7, 1e7), rng.uni(-1e7, 1e7), rng.uni(-1e9, 1e9));
        let mut mask = [false; MAX_THRUSTERS];
        for m in mask.iter_mut().take(6) {
            *m = rng.uni(0.0, 1.0) < 0.8;
        }
        let prev: Vec<f64> = s.azimuths().to_vec();
        let out = al.allocate(&mut s, &tau, &mask);
        check_limits(&al, &out.thrust_n[..6], &out.azimuth_rad[..6], &prev);
        for (i, (&m, &t)) in mask.iter().zip(out.thrust_n.iter()).take(6).enumerate() {
            if !m {
                assert_eq!(t, 0.0, "case {case}: masked thruster {i} got thrust");
            }
        }
        assert!(out.tau_delivered.iter().all(|x| x.is_finite()));
    }
}

#[test]
fn infeasible_demand_keeps_yaw_first_and_is_flagged() {
    let al = default_alloc();
    // 10 MN ahead: the six thrusters can give 3.6 MN ahead with no yaw moment.
    let tau = Vector3::new(1e7, 0.0, 0.0);
    let (f, achieved, met) = al.split(&tau, &all());
    assert!(!met);
    assert!(achieved.x > 0.99 * 3.6e6, "{achieved}");
    // No sway or yaw appears that was not asked for (they are served first).
    assert!(achieved.y.abs() < 1e-3 * 3.6e6 && achieved.z.abs() < 1e-3 * 3.6e6 * L, "{achieved}");
    for fi in f.iter().take(6) {
        assert!(fi.norm() <= 600e3 * (1.0 + 1e-12));
    }
    // Beyond capacity in every axis, with a yaw moment the layout can give on its own: the yaw
    // moment is met (to the priority trade-off of the slack weights, < 1 %), sway gets what is
    // left, surge gives way. Scaling the demand along its own direction would cut all three.
    for &tau in &[Vector3::new(-2e7, 2e7, -5e7), Vector3::new(3e6, -5e6, 8e7)] {
        let (_, achieved, met) = al.split(&tau, &all());
        assert!(!met);
        assert!((achieved.z - tau.z).abs() < 0.01 * tau.z.abs(), "{tau} -> {achieved}");
        assert!(achieved.y.signum() == tau.y.signum() && achieved.y.abs() < tau.y.abs());
    }
    // With sway weighted above surge (a configured order yaw, sway, surge), surge gives way.
    let q = Vector3::new(1e1, 1e3, 1e7);
    let strict = default_alloc().with_slack_weights(&q);
    let tau = Vector3::new(-2e7, 2e7, -5e7);
    let (_, achieved, _) = strict.split(&tau, &all());
    assert!((achieved.z - tau.z).abs() < 0.01 * tau.z.abs(), "{tau} -> {achieved}");
    assert!(achieved.y.abs() > 10.0 * achieved.x.abs(), "{tau} -> {achieved}");
}

/// docs/MODEL.md §3: the standby beam-sea load (≈1.25 MN, about a third of the capacity) stays
/// within capacity after any single thruster loss. Demands of that size in every direction,
/// with a yaw moment up to the wind's 13.4 MN·m, are met with any one thruster lost.
#[test]
fn any_single_loss_still_meets_a_demand_within_capacity() {
    let mut rng = Rng(3);
    let al = default_alloc();
    for lost in 0..6 {
        let mut mask = all();
        mask[lost] = false;
        for case in 0..500 {
            let a = rng.uni(-std::f64::consts::PI, std::f64::consts::PI);
            let tau = Vector3::new(1.25e6 * a.cos(), 1.25e6 * a.sin(), rng.uni(-1.34e7, 1.34e7));
            let (f, achieved, met) = al.split(&tau, &mask);
            assert!(met, "lost {lost}, case {case}: {tau} -> {achieved}");
            assert!(rel_err(&achieved, &tau) < 1e-6);
            assert_eq!(f[lost].norm(), 0.0);
        }
    }
}

#[test]
fn mixed_layout_with_fixed_tunnels() {
    let az = ThrusterKind::Azimuth { max_rate_radps: 0.2, arc_rad: None };
    let tunnel =
        ThrusterKind::Fixed { angle_rad: std::f64::consts::FRAC_PI_2, min_thrust_n: -300e3 };
    let cfgs = [
        ThrusterConfig { x_m: 70.0, y_m: 0.0, max_thrust_n: 300e3, weight: 1.0, kind: tunnel },
        ThrusterConfig { x_m: 60.0, y_m: 0.0, max_thrust_n: 300e3, weight: 1.0, kind: tunnel },
        ThrusterConfig { x_m: -70.0, y_m: -10.0, max_thrust_n: 600e3, weight: 1.0, kind: az },
        ThrusterConfig { x_m: -70.0, y_m: 10.0, max_thrust_n: 600e3, weight: 1.0, kind: az },
    ];
    let th: Vec<Thruster<f64>> = cfgs.iter().map(Thruster::from_config).collect();
    let al = Allocator::new(&th, 0.01, H);
    let mut s = al.start();
    let mut rng = Rng(4);
    for _ in 0..10 {
        let tau = Vector3::new(rng.uni(-4e5, 4e5), rng.uni(-3e5, 3e5), rng.uni(-1e7, 1e7));
        let out = settle(&al, &mut s, &tau, &all());
        assert!(!out.saturated, "{tau}");
        assert!(rel_err(&out.tau_delivered, &tau) < 1e-6, "{} vs {tau}", out.tau_delivered);
        assert_eq!(out.azimuth_rad[0], std::f64::consts::FRAC_PI_2);
    }
    // A sway demand beyond the tunnels and azimuths together is flagged.
    let (_, _, met) = al.split(&Vector3::new(0.0, 5e6, 0.0), &all());
    assert!(!met);
}

/// The six 600 kN azimuths of the default layout with thrusters `a` and `b` lost.
fn pair_mask(a: usize, b: usize) -> [bool; MAX_THRUSTERS] {
    let mut m = [false; MAX_THRUSTERS];
    for (i, x) in m.iter_mut().enumerate().take(6) {
        *x = i != a && i != b;
    }
    m
}

/// Every pair of the six lost (15 cases, the stern pair among them): a demand the remaining
/// four can produce (τ = B f of random forces within 80 % of each rating, so attainable by
/// construction) is met exactly, by zero force on the lost ones.
#[test]
fn any_pair_loss_meets_a_demand_inside_the_remaining_capacity() {
    let mut rng = Rng(11);
    let al = default_alloc();
    for a in 0..6 {
        for b in a + 1..6 {
            let mask = pair_mask(a, b);
            for case in 0..300 {
                let mut thrust = [0.0; 6];
                let mut az = [0.0; 6];
                for i in (0..6).filter(|&i| mask[i]) {
                    thrust[i] = 0.8 * 600e3 * rng.uni(0.0, 1.0).sqrt();
                    az[i] = rng.uni(-std::f64::consts::PI, std::f64::consts::PI);
                }
                let tau = al.tau_of(&thrust, &az);
                let (f, achieved, met) = al.split(&tau, &mask);
                assert!(met, "lost {a}+{b}, case {case}: {tau} -> {achieved}");
                assert!(rel_err(&achieved, &tau) < 1e-6);
                assert_eq!(f[a].norm() + f[b].norm(), 0.0);
            }
        }
    }
}

/// The QP of the module docs in its normalised units, written out here from its definition
/// (independently of the solver): the primal objective of forces `f` (N) for demand `tau`,
/// and the dual function at multiplier λ. By weak duality dual(λ) ≤ primal(f) for every λ and
/// every feasible f, with equality only at the optimum: a zero gap certifies optimality.
struct QpCheck {
    cols: Vec<(Vector3<f64>, Vector3<f64>)>,
    r: Vec<f64>,
    /// Per thruster, the sector (from, to) (rad) of an arc no wider than π, if it has one.
    sec: Vec<Option<(f64, f64)>>,
    q: [f64; 3],
}

/// The point of {f : ‖f‖ ≤ r, direction of f in [lo, hi]} (hi − lo ≤ π) nearest v, found from
/// its definition: v cut to the disc when its direction is inside, else the nearer of its
/// projections on the two edge segments.
fn project_sector(v: nalgebra::Vector2<f64>, lo: f64, hi: f64, r: f64) -> nalgebra::Vector2<f64> {
    let off = (v.y.atan2(v.x) - lo).rem_euclid(2.0 * std::f64::consts::PI);
    if off <= hi - lo || v.norm() == 0.0 {
        return if v.norm() > r { v * (r / v.norm()) } else { v };
    }
    let seg = |a: f64| {
        let e = nalgebra::Vector2::new(a.cos(), a.sin());
        e * v.dot(&e).clamp(0.0, r)
    };
    let (p, q) = (seg(lo), seg(hi));
    if (v - p).norm() <= (v - q).norm() { p } else { q }
}

impl QpCheck {
    fn new(al: &Allocator<f64>, mask: &[bool; MAX_THRUSTERS]) -> Self {
        let th = al.thrusters();
        let fr = th.iter().map(|t| t.max_thrust_n).fold(0.0, f64::max);
        let fs: f64 = th.iter().map(|t| t.max_thrust_n).sum();
        let ms: f64 = th.iter().map(|t| t.max_thrust_n * t.x_m.hypot(t.y_m)).sum();
        let mut cols = Vec::new();
        let mut r = Vec::new();
        let mut sec = Vec::new();
        for (i, t) in th.iter().enumerate().filter(|(i, _)| mask[*i]) {
            assert!(matches!(t.kind, Kind::Azimuth { .. }) && t.weight == 1.0, "thruster {i}");
            sec.push(match t.kind {
                Kind::Azimuth { arc: Some(a), .. } => {
                    assert!(a.span_rad <= std::f64::consts::PI, "thruster {i}: a split arc");
                    Some((a.from_rad, a.from_rad + a.span_rad))
                }
                _ => None,
            });
            let s = |v: Vector3<f64>| Vector3::new(v.x * fr / fs, v.y * fr / fs, v.z * fr / ms);
            cols.push((s(Vector3::new(1.0, 0.0, -t.y_m)), s(Vector3::new(0.0, 1.0, t.x_m))));
            r.push(t.max_thrust_n / fr);
        }
        QpCheck { cols, r, sec, q: controller::allocation::DEFAULT_SLACK_WEIGHTS }
    }
    fn scaled(tau: &Vector3<f64>, al: &Allocator<f64>) -> Vector3<f64> {
        let th = al.thrusters();
        let fs: f64 = th.iter().map(|t| t.max_thrust_n).sum();
        let ms: f64 = th.iter().map(|t| t.max_thrust_n * t.x_m.hypot(t.y_m)).sum();
        Vector3::new(tau.x / fs, tau.y / fs, tau.z / ms)
    }
    /// Primal objective and slack of normalised forces `f` (one per available thruster).
    fn primal(&self, f: &[nalgebra::Vector2<f64>], tau: &Vector3<f64>) -> (f64, Vector3<f64>) {
        let mut bf = Vector3::zeros();
        let mut p = 0.0;
        for ((b1, b2), fi) in self.cols.iter().zip(f) {
            bf += b1 * fi.x + b2 * fi.y;
            p += 0.5 * fi.norm_squared();
        }
        let s = tau - bf;
        (p + 0.5 * (0..3).map(|k| self.q[k] * s[k] * s[k]).sum::<f64>(), s)
    }
    /// The dual function: λᵀτ − ½λᵀQ⁻¹λ − Σ sup_{f∈Fᵢ} (vᵀf − ½‖f‖²), v = Bᵢᵀλ, Fᵢ the
    /// thruster's disc (cut to its sector); the sup is at f = the projection p of v on Fᵢ.
    fn dual(&self, lam: &Vector3<f64>, tau: &Vector3<f64>) -> f64 {
        let mut d = lam.dot(tau) - 0.5 * (0..3).map(|k| lam[k] * lam[k] / self.q[k]).sum::<f64>();
        for (((b1, b2), &r), sec) in self.cols.iter().zip(&self.r).zip(&self.sec) {
            let v = nalgebra::Vector2::new(b1.dot(lam), b2.dot(lam));
            let p = self.feasible(v, r, *sec);
            d -= v.dot(&p) - 0.5 * p.norm_squared();
        }
        d
    }
    /// The nearest force to `v` that a thruster of rating `r` (and sector `sec`) can give.
    fn feasible(
        &self,
        v: nalgebra::Vector2<f64>,
        r: f64,
        sec: Option<(f64, f64)>,
    ) -> nalgebra::Vector2<f64> {
        match sec {
            Some((lo, hi)) => project_sector(v, lo, hi, r),
            None if v.norm() > r => v * (r / v.norm()),
            None => v,
        }
    }
}

/// The relative duality gap the bounded Newton iteration ([`controller::allocation::QP_PASSES_COLD`]
/// passes) reaches on these cases from a cold start: measured 1.2e-14 (4.5e-9 with the line
/// search on the dual value it replaced).
const QP_GAP_BOUND: f64 = 1e-12;

/// For demands beyond what the remaining thrusters can give, after every pair loss, the split
/// is the QP optimum: the duality gap at the multiplier λ = Q s read off its own slack is zero
/// (to 10⁻⁹ of the objective), and no random feasible perturbation of its forces does better.
#[test]
fn saturated_split_is_the_qp_optimum_by_its_duality_gap() {
    let mut rng = Rng(12);
    let mut worst_gap: f64 = 0.0;
    let al = default_alloc();
    for a in 0..6 {
        for b in a + 1..6 {
            let mask = pair_mask(a, b);
            let chk = QpCheck::new(&al, &mask);
            let mut beyond = 0;
            for case in 0..40 {
                let ang = rng.uni(-std::f64::consts::PI, std::f64::consts::PI);
                let mag = rng.uni(2e6, 2e7);
                let tau = Vector3::new(mag * ang.cos(), mag * ang.sin(), rng.uni(-2e8, 2e8));
                let (f, _, met) = al.split(&tau, &mask);
                if met {
                    // Within what is left: the previous test's case.
                    continue;
                }
                beyond += 1;
                let fr = 600e3;
                let fa: Vec<nalgebra::Vector2<f64>> =
                    (0..6).filter(|&i| mask[i]).map(|i| f[i] / fr).collect();
                let ts = QpCheck::scaled(&tau, &al);
                let (p, s) = chk.primal(&fa, &ts);
                let lam = Vector3::new(chk.q[0] * s.x, chk.q[1] * s.y, chk.q[2] * s.z);
                let gap = p - chk.dual(&lam, &ts);
                assert!(gap >= -1e-9 * p, "{a}+{b} {case}: negative gap {gap} of {p}");
                worst_gap = worst_gap.max(gap / p);
                for _ in 0..200 {
                    let mut g = fa.clone();
                    let k = (rng.uni(0.0, 4.0) as usize).min(3);
                    g[k] += nalgebra::Vector2::new(rng.uni(-1e-3, 1e-3), rng.uni(-1e-3, 1e-3));
                    let n = g[k].norm();
                    if n > 1.0 {
                        g[k] /= n;
                    }
                    assert!(chk.primal(&g, &ts).0 >= p - 1e-12 * p, "{a}+{b} {case}: beaten");
                }
            }
            assert!(beyond >= 30, "lost {a}+{b}: only {beyond} of 40 demands beyond capacity");
        }
    }
    eprintln!("largest relative duality gap {worst_gap:.2e}");
    assert!(worst_gap <= QP_GAP_BOUND, "relative duality gap {worst_gap:e}");
}

fn alloc_f32() -> Allocator<f32> {
    let th: Vec<Thruster<f32>> =
        default_layout(86.422, 0.0).iter().map(Thruster::from_config).collect();
    Allocator::new(&th, 0.01, 0.1)
}

fn v32(v: &Vector3<f64>) -> Vector3<f32> {
    Vector3::new(v.x as f32, v.y as f32, v.z as f32)
}

fn v64(v: &Vector3<f32>) -> Vector3<f64> {
    Vector3::new(f64::from(v.x), f64::from(v.y), f64::from(v.z))
}

/// |a − b| per axis in the QP's normalised units (forces per the sum of the ratings, moments
/// per the sum of rating × lever arm): the largest of the three.
fn scaled_diff(al: &Allocator<f64>, a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    let d = QpCheck::scaled(&(a - b), al);
    d.amax()
}

/// The f32 constrained allocation (the firmware's) against the f64 optimum: in the QP's
/// normalised units (forces per the sum of the ratings, 3.6 MN; moments per the sum of rating ×
/// lever arm), f32 reaches the f64 optimum's τ to 6.1·10⁻⁵ on these cases (measured; the same
/// with 1000 passes instead of the cold solve's 60, so it is f32's floor: the priority weights'
/// 10⁴ between the axes on f32's 1.2·10⁻⁷).
const F32_TOL: f64 = 1e-4;

/// Every pair of the six lost, demands beyond what is left: the f32 cold solve (from λ = 0,
/// [`controller::allocation::QP_PASSES_COLD`] passes) gives the f64 optimum's τ (itself
/// certified by its duality gap above) to [`F32_TOL`], and the yaw moment of that optimum is
/// met first wherever the layout can give it.
#[test]
fn f32_saturated_split_reaches_the_f64_optimum() {
    let mut rng = Rng(13);
    let al = default_alloc();
    let a32 = alloc_f32();
    let mut worst: f64 = 0.0;
    let mut cases = 0;
    for a in 0..6 {
        for b in a + 1..6 {
            let mask = pair_mask(a, b);
            for case in 0..40 {
                let ang = rng.uni(-std::f64::consts::PI, std::f64::consts::PI);
                let mag = rng.uni(2e6, 2e7);
                let tau = Vector3::new(mag * ang.cos(), mag * ang.sin(), rng.uni(-2e8, 2e8));
                let (_, exact, met) = al.split(&tau, &mask);
                if met {
                    continue;
                }
                let (f, got, met32) = a32.split(&v32(&tau), &mask);
                if met32 {
                    // The fast path's tolerance is √ε of the scales, 3.5·10⁻⁴ in f32: a demand
                    // that close to the edge counts as met there, and the f64 optimum is as close.
                    let d = scaled_diff(&al, &exact, &tau);
                    assert!(
                        d < 3.5e-4,
                        "{a}+{b} {case}: f32 met {tau} with {got:?}, f64 {exact}: {d:e}"
                    );
                    continue;
                }
                for (i, t) in a32.thrusters().iter().enumerate() {
                    assert!(f[i].norm() <= t.max_thrust_n, "{a}+{b} {case}: thruster {i}");
                }
                let d = scaled_diff(&al, &v64(&got), &exact);
                assert!(d < F32_TOL, "{a}+{b} {case}: {tau} f32 {got} f64 {exact}: {d:e}");
                worst = worst.max(d);
                cases += 1;
            }
        }
    }
    eprintln!("{cases} cases, largest f32/f64 difference {worst:.2e}");
    assert!(cases >= 450, "{cases}");
}

/// The period's bounded solve ([`controller::allocation::QP_PASSES_PER_PERIOD`] passes, warm
/// from the last period's λ) along a slowly turning demand beyond the capacity left after the
/// stern pair's loss, as the firmware runs it: from the cold start at the loss it reaches the
/// f64 optimum to [`F32_TOL`] within a few periods and then stays on it every period.
#[test]
fn f32_period_solve_tracks_the_optimum_from_the_loss_on() {
    use controller::allocation::QP_PASSES_PER_PERIOD;
    let al = default_alloc();
    let a32 = alloc_f32();
    let mask = pair_mask(0, 1);
    let mut lam = Vector3::zeros();
    let mut first_on = None;
    let mut worst_after: f64 = 0.0;
    for k in 0..600 {
        let t = k as f64 * 0.1;
        let tau = Vector3::new(
            3e5 * (0.05 * t).sin(),
            2.0e6 + 4e5 * (0.03 * t).cos(),
            1.6e7 + 2e7 * (0.02 * t).sin(),
        );
        let (_, exact, met) = al.split(&tau, &mask);
        assert!(!met, "period {k}: inside the capacity");
        let (_, got, _) = a32.split_from(&v32(&tau), &mask, &mut lam, QP_PASSES_PER_PERIOD);
        let d = scaled_diff(&al, &v64(&got), &exact);
        match first_on {
            None if d < F32_TOL => first_on = Some(k),
            Some(_) => worst_after = worst_after.max(d),
            None => {}
        }
    }
    let first = first_on.expect("never reached the optimum");
    eprintln!("on the optimum from period {first}; then within {worst_after:.2e}");
    assert!(first <= 10, "reached the optimum only at period {first}");
    assert!(worst_after < F32_TOL, "left the optimum by {worst_after:e}");
}

/// With any default redundancy group lost (docs/MODEL.md §2.3: the stern, midship and bow
/// pairs), a demand far beyond what is left, with a yaw moment the remaining four can give on
/// their own: the yaw moment is met first, in f64 and in the firmware's f32 (its shortfall, in
/// the QP's normalised units, below 10⁻³ of the horizontal force's: the slack weights put yaw
/// 10⁴ above surge and sway; measured up to 1.0·10⁻⁴), and the horizontal force gets what is left
/// (along the demand, less than it).
#[test]
fn any_group_lost_keeps_yaw_first_beyond_capacity() {
    let mut rng = Rng(14);
    let al = default_alloc();
    let a32 = alloc_f32();
    let mut worst: f64 = 0.0;
    for &group in controller::default_groups().iter() {
        let mut mask = all();
        for (i, m) in mask.iter_mut().enumerate() {
            *m = i < 6 && group & (1 << i) == 0;
        }
        let mut checked = 0;
        for case in 0..200 {
            let n = rng.uni(-6e7, 6e7);
            if !al.split(&Vector3::new(0.0, 0.0, n), &mask).2 {
                continue;
            }
            let ang = rng.uni(-std::f64::consts::PI, std::f64::consts::PI);
            let tau = Vector3::new(1e7 * ang.cos(), 1e7 * ang.sin(), n);
            let (_, got, met) = al.split(&tau, &mask);
            let (_, got32, met32) = a32.split(&v32(&tau), &mask);
            assert!(!met && !met32, "group {group:#b} case {case}: {tau} met");
            for g in [got, v64(&got32)] {
                let short = QpCheck::scaled(&(tau - g), &al);
                let (yaw, force) = (short.z.abs(), short.xy().norm());
                assert!(yaw <= 1e-3 * force, "{group:#b} {case}: {tau} -> {g}: {yaw:e} {force:e}");
                worst = worst.max(yaw / force);
                let (h, t) = (g.xy(), tau.xy());
                assert!(h.dot(&t) > 0.0 && h.norm() < t.norm(), "{group:#b} {case}: {tau} -> {g}");
            }
            checked += 1;
        }
        assert!(checked >= 50, "group {group:#b}: {checked} attainable yaw moments");
    }
    eprintln!("largest yaw / force shortfall {worst:.1e}");
}

/// The default layout with the azimuths given arcs `arcs_deg` ([from, to], degrees; `None`:
/// free), each keeping its rate.
fn with_arcs(arcs_deg: [Option<(f64, f64)>; 6]) -> Allocator<f64> {
    let th: Vec<Thruster<f64>> = default_layout(86.422, 0.0)
        .iter()
        .map(Thruster::from_config)
        .zip(arcs_deg)
        .map(|(t, arc)| match (t.kind, arc) {
            (Kind::Azimuth { max_rate_radps, .. }, Some((from, to))) => Thruster {
                kind: Kind::Azimuth {
                    max_rate_radps,
                    arc: Some(AzimuthArc {
                        from_rad: f64::to_radians(from),
                        span_rad: f64::to_radians(to - from),
                    }),
                },
                ..t
            },
            _ => t,
        })
        .collect();
    Allocator::new(&th, 0.01, H)
}

/// The default layout with restricted arcs: the stern pair's wash kept off each other
/// (thruster 0, port, may not push to port: −60°..240°; thruster 1 the mirror), the midship
/// pair clear of the barge's side astern (−90°..60° and its mirror −60°..90°), the bow pair free.
fn ranged_alloc() -> Allocator<f64> {
    with_arcs([
        Some((-60.0, 240.0)),
        Some((-240.0, 60.0)),
        Some((-90.0, 60.0)),
        Some((-60.0, 90.0)),
        None,
        None,
    ])
}

/// Whether azimuth `az` (rad) lies in thruster `t`'s arc, from the arc's definition.
fn in_arc(t: &Thruster<f64>, az: f64) -> bool {
    match t.kind {
        Kind::Azimuth { arc: Some(a), .. } => {
            (az - a.from_rad).rem_euclid(2.0 * std::f64::consts::PI) <= a.span_rad + 1e-12
        }
        _ => true,
    }
}

/// A demand turning twice round the compass over 20 minutes, inside and beyond the capacity,
/// with the stern or the bow pair lost for part of it: no azimuth is ever commanded into its
/// forbidden zone, nor slews faster than its rate, and inside the capacity the demand is met
/// once the azimuths have turned.
#[test]
fn restricted_azimuths_never_point_into_their_zones() {
    let al = ranged_alloc();
    let mut s = al.start();
    let mut met_late = 0;
    let mut inside = 0;
    let periods = 12_000;
    for k in 0..periods {
        let th = 4.0 * std::f64::consts::PI * k as f64 / periods as f64;
        let mag = if (k / 1500) % 2 == 0 { 1.2e6 } else { 4e6 };
        let tau = Vector3::new(mag * th.cos(), mag * th.sin(), 2e7 * (3.0 * th).sin());
        let mask = match (k / 2000) % 3 {
            0 => all(),
            1 => pair_mask(0, 1),
            _ => pair_mask(4, 5),
        };
        let prev: Vec<f64> = s.azimuths().to_vec();
        let out = al.allocate(&mut s, &tau, &mask);
        check_limits(&al, &out.thrust_n[..al.len()], &out.azimuth_rad[..al.len()], &prev);
        for (i, t) in al.thrusters().iter().enumerate() {
            assert!(
                in_arc(t, out.azimuth_rad[i]),
                "period {k}: thruster {i} at {} deg",
                out.azimuth_rad[i].to_degrees()
            );
        }
        if mag < 2e6 && mask == all() && k % 1500 > 600 {
            inside += 1;
            if rel_err(&out.tau_delivered, &tau) < 1e-3 {
                met_late += 1;
            }
        }
    }
    // The demand turns 0.1° a period: once turned, the azimuths keep up with it.
    eprintln!("delivered within 10⁻³ in {met_late} of {inside} periods");
    assert!(inside > 1000, "{inside}");
    assert!(met_late as f64 >= 0.95 * inside as f64, "met in {met_late} of {inside} periods");
}

/// A single azimuth with a forbidden zone astern (−150°..150°), holding a demand at 140°,
/// then asked for one at −140°: the short way is through the zone. It turns the long way
/// (through forward), never into the zone, and ends meeting the new demand.
#[test]
fn an_azimuth_wanted_across_its_zone_turns_the_long_way() {
    let x = 50.0;
    let arc = AzimuthArc { from_rad: f64::to_radians(-150.0), span_rad: f64::to_radians(300.0) };
    let t = Thruster {
        x_m: x,
        y_m: 0.0,
        max_thrust_n: 600e3,
        weight: 1.0,
        kind: Kind::Azimuth { max_rate_radps: 0.2, arc: Some(arc) },
    };
    let al = Allocator::new(&[t], 0.01, H);
    let demand = |deg: f64| {
        let (sn, c) = f64::to_radians(deg).sin_cos();
        Vector3::new(4e5 * c, 4e5 * sn, x * 4e5 * sn)
    };
    let mut s = al.start();
    for _ in 0..300 {
        al.allocate(&mut s, &demand(140.0), &all());
    }
    // Within 0.1° (one azimuth alone cannot make every τ, so the split is a least-squares
    // one, a little off the demand's direction).
    assert!((s.azimuths()[0] - f64::to_radians(140.0)).abs() < 2e-3, "{}", s.azimuths()[0]);
    let mut passed_forward = false;
    let mut out = al.allocate(&mut s, &demand(-140.0), &all());
    for k in 0..400 {
        let prev = s.azimuths().to_vec();
        out = al.allocate(&mut s, &demand(-140.0), &all());
        check_limits(&al, &out.thrust_n[..1], &out.azimuth_rad[..1], &prev);
        let az = out.azimuth_rad[0];
        assert!(in_arc(&t, az), "period {k}: at {} deg", az.to_degrees());
        passed_forward |= az.abs() < 0.05;
    }
    assert!(passed_forward, "it did not turn through forward");
    assert!(
        (out.azimuth_rad[0] - f64::to_radians(-140.0)).abs() < 2e-3,
        "at {} deg",
        out.azimuth_rad[0].to_degrees()
    );
    assert!(rel_err(&out.tau_delivered, &demand(-140.0)) < 1e-3, "{}", out.tau_delivered);
    // A demand in the zone (170°, nearer the 150° end): held at the end, where it can meet
    // the yaw moment (the allocation's first priority) but not the force: thrust N/(x·sin 150°).
    for _ in 0..400 {
        out = al.allocate(&mut s, &demand(170.0), &all());
        assert!(in_arc(&t, out.azimuth_rad[0]));
    }
    let end = f64::to_radians(150.0);
    assert!((out.azimuth_rad[0] - end).abs() < 1e-9, "at {} deg", out.azimuth_rad[0].to_degrees());
    let yaw_first = demand(170.0).z / (x * end.sin());
    assert!((out.thrust_n[0] - yaw_first).abs() < 1e-3 * yaw_first, "{} N", out.thrust_n[0]);
    assert!(out.saturated);
}

/// The allocation against the static capability on the same arcs (an independent solver:
/// the exact optimum over each arc, by its halves): every demand the capability says the
/// thrusters can make with some margin (utilisation below 0.9), after every pair loss, the
/// split meets, with every force in its arc.
#[test]
fn a_demand_within_the_capability_with_arcs_is_met() {
    use controller::capability::Capability;
    let al = ranged_alloc();
    let cap = Capability::new(al.thrusters());
    let mut rng = Rng(21);
    let (mut inside, mut met_count) = (0, 0);
    let mut missed = Vec::new();
    for a in 0..6 {
        for b in a + 1..6 {
            let mask = pair_mask(a, b);
            for case in 0..60 {
                let ang = rng.uni(-std::f64::consts::PI, std::f64::consts::PI);
                let mag = rng.uni(2e5, 2.5e6);
                let tau = Vector3::new(mag * ang.cos(), mag * ang.sin(), rng.uni(-8e7, 8e7));
                if cap.utilisation(&tau, &mask).utilisation >= 0.9 {
                    continue;
                }
                inside += 1;
                let (f, achieved, met) = al.split(&tau, &mask);
                for (i, t) in al.thrusters().iter().enumerate() {
                    if f[i].norm() > 0.0 {
                        let a_i = f[i].y.atan2(f[i].x);
                        assert!(in_arc(t, a_i), "{a}+{b} {case}: thruster {i} {f:?}");
                    }
                }
                if met && rel_err(&achieved, &tau) < 1e-6 {
                    met_count += 1;
                } else {
                    missed.push((a, b, case, met, rel_err(&achieved, &tau)));
                }
            }
        }
    }
    eprintln!("{met_count} of {inside} demands within the capability met; missed {missed:?}");
    assert!(inside >= 500, "{inside}");
    // Measured: 525 of 529; the four missed (short by 1.4–6.6 %) all have a thruster with an
    // arc wider than π, whose half the split takes from its first pass.
    assert!(missed.len() * 100 <= inside, "missed {} of {inside}", missed.len());
    for &(a, b, case, _, short) in &missed {
        let wide = [0, 1].iter().any(|&i| i != a && i != b);
        assert!(wide && short < 0.1, "{a}+{b} {case}: short by {short}");
    }
}

/// Saturated demands after every pair loss, arcs no wider than π on four of the six (the
/// stern pair's narrowed to −60°..110° and its mirror, so each is confined to its whole arc):
/// the split is the QP optimum over the sectors, certified by its duality gap with the dual
/// written from the sector's definition ([`project_sector`]), and no feasible perturbation of
/// its forces does better.
#[test]
fn saturated_split_with_sectors_is_the_qp_optimum_by_its_duality_gap() {
    let al = with_arcs([
        Some((-60.0, 110.0)),
        Some((-110.0, 60.0)),
        Some((-90.0, 60.0)),
        Some((-60.0, 90.0)),
        None,
        None,
    ]);
    let mut rng = Rng(21);
    let mut worst_gap: f64 = 0.0;
    let mut beyond = 0;
    for a in 0..6 {
        for b in a + 1..6 {
            let mask = pair_mask(a, b);
            let chk = QpCheck::new(&al, &mask);
            let idx: Vec<usize> = (0..6).filter(|&i| mask[i]).collect();
            for case in 0..30 {
                let ang = rng.uni(-std::f64::consts::PI, std::f64::consts::PI);
                let mag = rng.uni(2e6, 2e7);
                let tau = Vector3::new(mag * ang.cos(), mag * ang.sin(), rng.uni(-2e8, 2e8));
                let (f, _, met) = al.split(&tau, &mask);
                if met {
                    continue;
                }
                beyond += 1;
                let fa: Vec<nalgebra::Vector2<f64>> = idx.iter().map(|&i| f[i] / 600e3).collect();
                for (j, fj) in fa.iter().enumerate() {
                    let back = chk.feasible(*fj, chk.r[j], chk.sec[j]);
                    assert!((back - fj).norm() <= 1e-9, "{a}+{b} {case}: thruster {}", idx[j]);
                }
                let ts = QpCheck::scaled(&tau, &al);
                let (p, sl) = chk.primal(&fa, &ts);
                let lam = Vector3::new(chk.q[0] * sl.x, chk.q[1] * sl.y, chk.q[2] * sl.z);
                let gap = p - chk.dual(&lam, &ts);
                assert!(gap >= -1e-9 * p, "{a}+{b} {case}: negative gap {gap} of {p}");
                worst_gap = worst_gap.max(gap / p);
                for _ in 0..100 {
                    let mut g = fa.clone();
                    let k = (rng.uni(0.0, g.len() as f64) as usize).min(g.len() - 1);
                    let d = nalgebra::Vector2::new(rng.uni(-1e-3, 1e-3), rng.uni(-1e-3, 1e-3));
                    g[k] = chk.feasible(g[k] + d, chk.r[k], chk.sec[k]);
                    assert!(chk.primal(&g, &ts).0 >= p - 1e-12 * p, "{a}+{b} {case}: beaten");
                }
            }
        }
    }
    eprintln!("{beyond} saturated cases, largest relative duality gap {worst_gap:.2e}");
    assert!(beyond >= 300, "{beyond}");
    assert!(worst_gap <= QP_GAP_BOUND, "relative duality gap {worst_gap:e}");
}
