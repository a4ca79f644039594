//! Wind, current, thrusters and fenders (docs/MODEL.md §3).
//!
//! Wind and current use the drag form `F = ½ ρ V_rel² C S` with the cosine/sine projection of
//! DNV-RP-C205 (2010) §5.4 for wind on plane surfaces and bluff blocks (`F = C q S sin α`, α the
//! angle between the relative flow and the surface): longitudinal
//! `X = −½ρ V² C_x A_F cos γ |cos γ|`, lateral `Y = −½ρ V² C_y A_L sin γ |sin γ|`, γ the
//! direction the relative flow comes *from*, measured in the body frame from the bow towards
//! starboard, so a flow from ahead pushes aft and a flow from starboard pushes to port. The yaw
//! moment is `N = Σ Y_part x_part` over the loaded parts (hull, topside block) at their area
//! centres, which is how the paper's topside lever arms (33.4 m / 86.4 m) enter. Gusts change
//! the wind speed in time only ([`crate::env::wind`]); the loads here take whatever speed they get.

use crate::error::{PlantError, Result};
use crate::hydro::database::wrap_pi;

/// One loaded part (a block above or below water) for wind or current.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DragPart {
    /// Frontal projected area (m²).
    pub frontal_area_m2: f64,
    /// Lateral projected area (m²).
    pub lateral_area_m2: f64,
    /// Longitudinal drag coefficient (-).
    pub cx: f64,
    /// Lateral drag coefficient (-).
    pub cy: f64,
    /// x of the lateral area centre forward of the CoG (m).
    pub x_from_cog_m: f64,
    /// z of the centre of pressure below the CoG (m, body z down), for the roll and pitch
    /// moments.
    pub z_from_cog_m: f64,
    /// The part's flow speed as a fraction of the flow's reference speed (-): the wind
    /// profile's mean over the part's height ([`crate::env::wind::WindBlock::drag_part`]); 1 for a
    /// uniform flow such as the current.
    pub speed_factor: f64,
}

/// Force and moment (body axes at the CoG) of a flow of reference speed `v_mps` coming from the
/// body-frame direction `gamma_rad` on the parts of a barge at rest, in a fluid of density
/// `rho`: part p sees the speed `speed_factor_p · v_mps`.
pub fn drag_load(parts: &[DragPart], rho: f64, v_mps: f64, gamma_rad: f64) -> [f64; 6] {
    let (s, c) = gamma_rad.sin_cos();
    let mut f = [0.0; 6];
    for p in parts {
        let v = p.speed_factor * v_mps;
        let q = 0.5 * rho * v * v;
        let x = -q * p.cx * p.frontal_area_m2 * c * c.abs();
        let y = -q * p.cy * p.lateral_area_m2 * s * s.abs();
        add_part_load(p, x, y, &mut f);
    }
    f
}

/// Force and moment (body axes at the CoG) of a flow whose reference velocity is `flow_b`
/// (body axes, the way it goes, m/s) on a barge moving at `barge_b` (body axes, m/s): part p
/// sees the relative velocity `(ub, vb) = speed_factor_p · flow_b − barge_b` and takes
/// `X = ½ρ C_x A_F ub|ub|`, `Y = ½ρ C_y A_L vb|vb|`. For a barge at rest this is
/// [`drag_load`] (with γ the direction the flow comes from, `V² cos γ |cos γ| = −ub |ub|` and
/// `V² sin γ |sin γ| = −vb |vb|`), without angles or square roots.
pub fn drag_load_body(
    parts: &[DragPart],
    rho: f64,
    flow_b: [f64; 2],
    barge_b: [f64; 2],
) -> [f64; 6] {
    let mut f = [0.0; 6];
    for p in parts {
        let ub = p.speed_factor * flow_b[0] - barge_b[0];
        let vb = p.speed_factor * flow_b[1] - barge_b[1];
        let x = 0.5 * rho * ub * ub.abs() * p.cx * p.frontal_area_m2;
        let y = 0.5 * rho * vb * vb.abs() * p.cy * p.lateral_area_m2;
        add_part_load(p, x, y, &mut f);
    }
    f
}

/// Adds the force `(x, y, 0)` of part `p`, applied at `(x_p, 0, z_p)`, and its moment `r × F`.
fn add_part_load(p: &DragPart, x: f64, y: f64, f: &mut [f64; 6]) {
    f[0] += x;
    f[1] += y;
    f[3] += -p.z_from_cog_m * y;
    f[4] += p.z_from_cog_m * x;
    f[5] += p.x_from_cog_m * y;
}

/// Relative flow seen by the barge: earth velocity of the flow `(vn, ve)` minus the barge's
/// earth velocity, as (speed, body direction it comes from).
pub fn relative_flow(
    flow_n: f64,
    flow_e: f64,
    barge_n: f64,
    barge_e: f64,
    psi_rad: f64,
) -> (f64, f64) {
    let (rn, re) = (flow_n - barge_n, flow_e - barge_e);
    let v = rn.hypot(re);
    if v == 0.0 {
        return (0.0, 0.0);
    }
    // direction the flow goes to, in the body frame, then "comes from" = opposite
    let to_body = re.atan2(rn) - psi_rad;
    (v, wrap_pi(to_body + std::f64::consts::PI))
}

/// A thruster fault (docs/MODEL.md §7), switchable at run time.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum ThrusterFault {
    /// Healthy.
    #[default]
    None,
    /// Tripped: delivers no thrust.
    Trip,
    /// Azimuth frozen where it is; thrust still follows the command.
    StuckAzimuth,
    /// Capacity reduced to this fraction (0..1) of the rated thrust.
    Degraded(f64),
    /// Thrust delivered in the opposite direction to the command.
    Reversed,
}

/// Thruster description (body axes, relative to the CoG).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ThrusterSpec {
    /// x forward of the CoG (m).
    pub x_m: f64,
    /// y to starboard of the CoG (m).
    pub y_m: f64,
    /// Rated thrust (N); commands are clamped to 0..this.
    pub max_thrust_n: f64,
    /// First-order lag time constant of the thrust (s).
    pub time_constant_s: f64,
    /// Thrust rate limit (N/s).
    pub thrust_rate_n_per_s: f64,
    /// Azimuth rate limit (rad/s).
    pub azimuth_rate_rad_s: f64,
    /// The arc the azimuth can turn in, `[from, to]` (rad): from `from` through increasing
    /// angle to `to`, with from ≤ 0 ≤ to and to − from < 2π; the azimuth turns only through
    /// it (the long way round when the short way crosses the rest) and stops at its ends.
    /// `None`: it turns freely, the short way.
    pub azimuth_arc_rad: Option<[f64; 2]>,
}

impl ThrusterSpec {
    /// docs/MODEL.md §3 default layout (assumption): six 600 kN azimuth thrusters at
    /// (x from the stern, y) = (15, ±23.5), (80, ±20), (165, ±10) m; lag 2 s (assumed),
    /// thrust rate 120 kN/s (0→full in 5 s, assumed), azimuth rate 0.2 rad/s (≈ 11.5°/s,
    /// assumed, typical of large azimuth thrusters). `lcg_from_stern_m` places them relative
    /// to the CoG.
    pub fn default_layout(lcg_from_stern_m: f64) -> Vec<ThrusterSpec> {
        [(15.0, -23.5), (15.0, 23.5), (80.0, -20.0), (80.0, 20.0), (165.0, -10.0), (165.0, 10.0)]
            .iter()
            .map(|&(x, y)| ThrusterSpec {
                x_m: x - lcg_from_stern_m,
                y_m: y,
                max_thrust_n: 600e3,
                time_constant_s: 2.0,
                thrust_rate_n_per_s: 120e3,
                azimuth_rate_rad_s: 0.2,
                azimuth_arc_rad: None,
            })
            .collect()
    }
}

/// Runtime state of one thruster.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ThrusterState {
    /// Delivered thrust magnitude along the azimuth (N, ≥ 0; negative when reversed).
    pub thrust_n: f64,
    /// Azimuth (rad): direction of the delivered force in the body frame, from x towards y.
    pub azimuth_rad: f64,
    /// Active fault.
    pub fault: ThrusterFault,
}

/// The offset of direction `a` (rad) along the arc from `from` to `to` (increasing angle), in
/// [0, to − from]; a direction outside the arc gives the nearer end.
pub fn arc_offset(a: f64, from: f64, to: f64) -> f64 {
    let tau = std::f64::consts::TAU;
    let span = to - from;
    let o = (a - from).rem_euclid(tau);
    if o <= span {
        o
    } else if o - span < tau - o {
        span
    } else {
        0.0
    }
}

impl ThrusterState {
    /// Advance by `h_s` towards the command (thrust N, azimuth rad).
    pub fn step(&mut self, spec: &ThrusterSpec, cmd_thrust_n: f64, cmd_azimuth_rad: f64, h_s: f64) {
        let decay = (-h_s / spec.time_constant_s.max(1e-9)).exp();
        self.step_with_decay(spec, cmd_thrust_n, cmd_azimuth_rad, h_s, decay);
    }

    /// [`ThrusterState::step`] with the lag's `exp(−h_s / time_constant_s)` given (the plant
    /// computes it once).
    pub fn step_with_decay(
        &mut self,
        spec: &ThrusterSpec,
        cmd_thrust_n: f64,
        cmd_azimuth_rad: f64,
        h_s: f64,
        decay: f64,
    ) {
        let cap = match self.fault {
            ThrusterFault::Degraded(f) => spec.max_thrust_n * f.clamp(0.0, 1.0),
            _ => spec.max_thrust_n,
        };
        let cmd = if cmd_thrust_n.is_finite() { cmd_thrust_n.clamp(0.0, cap) } else { 0.0 };
        if !matches!(self.fault, ThrusterFault::StuckAzimuth) && cmd_azimuth_rad.is_finite() {
            let max = spec.azimuth_rate_rad_s * h_s;
            self.azimuth_rad = match spec.azimuth_arc_rad {
                None => {
                    let err = wrap_pi(cmd_azimuth_rad - self.azimuth_rad);
                    wrap_pi(self.azimuth_rad + err.clamp(-max, max))
                }
                Some([from, to]) => {
                    // Along the arc: offsets from its start, a command outside it taken to the
                    // nearer end.
                    let at = arc_offset(self.azimuth_rad, from, to);
                    let target = arc_offset(cmd_azimuth_rad, from, to);
                    wrap_pi(from + at + (target - at).clamp(-max, max))
                }
            };
        }
        let magnitude = self.thrust_n.abs();
        let target = if matches!(self.fault, ThrusterFault::Trip) { 0.0 } else { cmd };
        // exact first-order lag over the step, then the rate limit
        let lagged = target + (magnitude - target) * decay;
        let max_d = spec.thrust_rate_n_per_s * h_s;
        let mut next = magnitude + (lagged - magnitude).clamp(-max_d, max_d);
        if matches!(self.fault, ThrusterFault::Trip) {
            next = 0.0;
        }
        self.thrust_n = if matches!(self.fault, ThrusterFault::Reversed) { -next } else { next };
    }

    /// Force and moment on the barge (body axes at the CoG).
    pub fn load(&self, spec: &ThrusterSpec) -> [f64; 6] {
        let (s, c) = self.azimuth_rad.sin_cos();
        let fx = self.thrust_n * c;
        let fy = self.thrust_n * s;
        [fx, fy, 0.0, 0.0, 0.0, spec.x_m * fy - spec.y_m * fx]
    }
}

/// Compression-only fender force law `F = k1 δ + k2 δ² + k3 δ³ + c δ̇` (N), δ ≥ 0 the
/// compression (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FenderLaw {
    /// N/m.
    pub k1: f64,
    /// N/m².
    pub k2: f64,
    /// N/m³.
    pub k3: f64,
    /// Damping while compressed (N·s/m).
    pub c_n_s_per_m: f64,
}

impl Default for FenderLaw {
    /// Assumption (docs/MODEL.md §3: the paper's Figure 15 is not in the text): 2.0 MN at 0.5 m,
    /// `k1 = 1 MN/m`, `k3 = 12 MN/m³` (0.5 MN linear + 1.5 MN cubic at 0.5 m), no damping.
    fn default() -> Self {
        FenderLaw { k1: 1.0e6, k2: 0.0, k3: 1.2e7, c_n_s_per_m: 0.0 }
    }
}

impl FenderLaw {
    /// Force (N, ≥ 0) at compression `delta_m` and compression rate `rate_mps`.
    pub fn force(&self, delta_m: f64, rate_mps: f64) -> f64 {
        if delta_m <= 0.0 {
            return 0.0;
        }
        (self.k1 * delta_m
            + self.k2 * delta_m * delta_m
            + self.k3 * delta_m.powi(3)
            + self.c_n_s_per_m * rate_mps)
            .max(0.0)
    }
}

/// One sway fender: a point fixed on the jacket, bearing on a hull side.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fender {
    /// Jacket-frame x of the fender (m).
    pub jacket_x_m: f64,
    /// Jacket-frame y of the fender (m).
    pub jacket_y_m: f64,
    /// Signed y of the hull side it bears on, in barge coordinates (m): negative = port side.
    pub hull_side_y_m: f64,
    /// y component (±1) of the hull surface's outward normal at the contact, pointing into the
    /// water towards the fender: `sign(hull_side_y_m)` for the outer sides, the opposite for
    /// the inner walls of the stern slot.
    pub normal_y: f64,
    /// The hull side exists for barge x (relative to the barge reference) in this range (m).
    pub hull_x_range_m: (f64, f64),
}

/// A fender layout: jacket pose in the earth frame, the barge reference point, the fenders.
#[derive(Debug, Clone, PartialEq)]
pub struct FenderLayout {
    /// Jacket centre north (m).
    pub jacket_north_m: f64,
    /// Jacket centre east (m).
    pub jacket_east_m: f64,
    /// Jacket x axis heading (rad, NED).
    pub jacket_heading_rad: f64,
    /// Barge coordinates of the fenders' table are relative to this point, given forward of the
    /// CoG (m) (paper Table 7: the topside centre, 120 m from the stern).
    pub barge_ref_x_from_cog_m: f64,
    /// Fenders.
    pub fenders: Vec<Fender>,
    /// Force law.
    pub law: FenderLaw,
}

impl FenderLayout {
    /// Paper Table 7 (bow entry), with the hull of docs/MODEL.md §2: fenders 1–6 bear on the T-bow
    /// sides (|y| = 16 m, bow part 88–180 m from the stern = −32..+60 m from the topside
    /// centre), fenders 7–8 on the shoulders (|y| = 25.5 m, mid body 40–88 m = −80..−32 m,
    /// extended to −31 m so that they bear at the end of the path, where the table puts them).
    pub fn paper_bow_entry(
        jacket_north_m: f64,
        jacket_east_m: f64,
        jacket_heading_rad: f64,
        lcg_from_stern_m: f64,
    ) -> Self {
        let bow = (-32.0, 60.0);
        // the shoulder fenders (jacket x −31.5 m) touch the shoulder face at the end of the path
        let mid = (-80.0, -31.0);
        let f = |x: f64, y: f64, side: f64, r: (f64, f64)| Fender {
            jacket_x_m: x,
            jacket_y_m: y,
            hull_side_y_m: side,
            normal_y: side.signum(),
            hull_x_range_m: r,
        };
        FenderLayout {
            jacket_north_m,
            jacket_east_m,
            jacket_heading_rad,
            barge_ref_x_from_cog_m: 120.0 - lcg_from_stern_m,
            fenders: vec![
                f(-31.0, -16.6, -16.0, bow),
                f(-31.0, 16.6, 16.0, bow),
                f(0.0, -16.6, -16.0, bow),
                f(0.0, 16.6, 16.0, bow),
                f(31.0, -16.6, -16.0, bow),
                f(31.0, 16.6, 16.0, bow),
                f(-31.5, -25.5, -25.5, mid),
                f(-31.5, 25.5, 25.5, mid),
            ],
            law: FenderLaw::default(),
        }
    }

    /// Stern entry (assumption, docs/MODEL.md §3; Table 7 covers bow entry only): four fenders on
    /// the jacket at jacket (x, y) = (±12, ±17.4) m bear on the stern slot's inner walls
    /// (|y| = 18 m, slot 0–30 m from the stern). Barge coordinates are relative to the point
    /// 15 m from the stern, which is over the jacket centre at the end of the path; the barge
    /// x axis is aligned with the jacket x axis.
    pub fn paper_stern_entry(
        jacket_north_m: f64,
        jacket_east_m: f64,
        jacket_heading_rad: f64,
        lcg_from_stern_m: f64,
    ) -> Self {
        let slot = (-15.0, 15.0);
        let f = |x: f64, y: f64| Fender {
            jacket_x_m: x,
            jacket_y_m: y,
            hull_side_y_m: 18.0 * y.signum(),
            normal_y: -y.signum(),
            hull_x_range_m: slot,
        };
        FenderLayout {
            jacket_north_m,
            jacket_east_m,
            jacket_heading_rad,
            barge_ref_x_from_cog_m: 15.0 - lcg_from_stern_m,
            fenders: vec![f(-12.0, -17.4), f(-12.0, 17.4), f(12.0, -17.4), f(12.0, 17.4)],
            law: FenderLaw::default(),
        }
    }

    /// Fender loads on the barge (body axes at the CoG) for the CoG at (north, east), heading
    /// ψ, body velocities (u, v, r).
    pub fn load(
        &self,
        north_m: f64,
        east_m: f64,
        psi_rad: f64,
        u: f64,
        v: f64,
        r: f64,
    ) -> [f64; 6] {
        let mut out = [0.0; 6];
        let (sj, cj) = self.jacket_heading_rad.sin_cos();
        let (sp, cp) = psi_rad.sin_cos();
        for fd in &self.fenders {
            // fender in earth
            let fe_n = self.jacket_north_m + cj * fd.jacket_x_m - sj * fd.jacket_y_m;
            let fe_e = self.jacket_east_m + sj * fd.jacket_x_m + cj * fd.jacket_y_m;
            // into barge body coordinates relative to the CoG
            let (dn, de) = (fe_n - north_m, fe_e - east_m);
            let xb = cp * dn + sp * de;
            let yb = -sp * dn + cp * de;
            let x_ref = xb - self.barge_ref_x_from_cog_m;
            if x_ref < fd.hull_x_range_m.0 || x_ref > fd.hull_x_range_m.1 {
                continue;
            }
            // velocity of the hull point (body y component); the fender is fixed in the earth
            let vy = v + r * xb;
            let _ = u;
            // compression: how far the fender point is inside the hull surface, along −normal
            let delta = (fd.hull_side_y_m - yb) * fd.normal_y;
            let rate = fd.normal_y * vy;
            let fy = -fd.normal_y * self.law.force(delta, rate);
            out[1] += fy;
            out[5] += xb * fy;
        }
        out
    }
}

/// Check a list of thruster specs.
pub fn validate_thrusters(specs: &[ThrusterSpec]) -> Result<()> {
    for (k, s) in specs.iter().enumerate() {
        let ok = [
            s.x_m,
            s.y_m,
            s.max_thrust_n,
            s.time_constant_s,
            s.thrust_rate_n_per_s,
            s.azimuth_rate_rad_s,
        ]
        .iter()
        .all(|v| v.is_finite())
            && s.max_thrust_n > 0.0
            && s.time_constant_s >= 0.0
            && s.thrust_rate_n_per_s > 0.0
            && s.azimuth_rate_rad_s > 0.0
            && s.azimuth_arc_rad.is_none_or(|[from, to]| {
                from.is_finite()
                    && to.is_finite()
                    && from <= 0.0
                    && to >= 0.0
                    && to - from > 0.0
                    && to - from < std::f64::consts::TAU
            });
        if !ok {
            return Err(PlantError::invalid(format!(
                "thruster {k}: non-finite or non-positive parameter {s:?}"
            )));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn drag_signs() {
        let p = [DragPart {
            frontal_area_m2: 10.0,
            lateral_area_m2: 20.0,
            cx: 1.0,
            cy: 1.0,
            x_from_cog_m: 5.0,
            z_from_cog_m: 0.0,
            speed_factor: 1.0,
        }];
        // flow from ahead pushes aft
        let f = drag_load(&p, 1.0, 2.0, 0.0);
        assert!((f[0] + 20.0).abs() < 1e-12 && f[1].abs() < 1e-12);
        // flow from starboard pushes to port, moment with the lever arm
        let f = drag_load(&p, 1.0, 2.0, std::f64::consts::FRAC_PI_2);
        assert!((f[1] + 40.0).abs() < 1e-9 && (f[5] + 200.0).abs() < 1e-9);
        // wind blowing towards north (from the south), barge heading east: it comes from the
        // barge's starboard side
        let (v, g) = relative_flow(10.0, 0.0, 0.0, 0.0, std::f64::consts::FRAC_PI_2);
        assert!((v - 10.0).abs() < 1e-12 && (g - std::f64::consts::FRAC_PI_2).abs() < 1e-12, "{g}");
    }

    #[test]
    fn body_frame_drag_equals_angle_form() {
        let p = [
            DragPart {
                frontal_area_m2: 10.0,
                lateral_area_m2: 20.0,
                cx: 0.7,
                cy: 1.1,
                x_from_cog_m: 5.0,
                z_from_cog_m: -3.0,
                speed_factor: 1.0,
            },
            DragPart {
                frontal_area_m2: 3.0,
                lateral_area_m2: 40.0,
                cx: 0.5,
                cy: 0.9,
                x_from_cog_m: -8.0,
                z_from_cog_m: 2.0,
                speed_factor: 1.0,
            },
        ];
        for (fn_, fe, bn, be, psi) in [
            (3.0, -4.0, 0.1, 0.2, 0.3),
            (-1.0, 0.5, -0.3, 0.0, -2.9),
            (0.0, 0.0, 0.0, 0.0, 1.0),
            (10.0, 0.0, 0.0, 0.0, std::f64::consts::FRAC_PI_2),
        ] {
            let (v, g) = relative_flow(fn_, fe, bn, be, psi);
            let a = drag_load(&p, 1.2, v, g);
            let (s, c) = f64::sin_cos(psi);
            let (rn, re) = (fn_ - bn, fe - be);
            let b = drag_load_body(&p, 1.2, [c * rn + s * re, -s * rn + c * re], [0.0, 0.0]);
            for i in 0..6 {
                assert!((a[i] - b[i]).abs() <= 1e-12 * (1.0 + a[i].abs()), "{i}: {a:?} {b:?}");
            }
        }
    }

    /// With parts of different speed factors (a wind profile) and a moving barge, each part
    /// takes its own relative flow: the body form equals the angle form part by part.
    #[test]
    fn each_part_takes_its_own_relative_flow() {
        let mk = |k: f64, x: f64| DragPart {
            frontal_area_m2: 10.0,
            lateral_area_m2: 30.0,
            cx: 0.9,
            cy: 1.1,
            x_from_cog_m: x,
            z_from_cog_m: -5.0,
            speed_factor: k,
        };
        let parts = [mk(1.25, 30.0), mk(0.8, -4.0)];
        let (flow, barge) = ([3.0, -9.0], [0.4, 0.7]);
        let f = drag_load_body(&parts, 1.2, flow, barge);
        let mut want = [0.0; 6];
        for p in &parts {
            let rel = [p.speed_factor * flow[0] - barge[0], p.speed_factor * flow[1] - barge[1]];
            // the angle form of a uniform flow equal to this part's relative flow
            let v = rel[0].hypot(rel[1]);
            let from = wrap_pi(rel[1].atan2(rel[0]) + std::f64::consts::PI);
            let one = DragPart { speed_factor: 1.0, ..*p };
            let g = drag_load(&[one], 1.2, v, from);
            for i in 0..6 {
                want[i] += g[i];
            }
        }
        for i in 0..6 {
            assert!((f[i] - want[i]).abs() <= 1e-12 * (1.0 + want[i].abs()), "{i}: {f:?} {want:?}");
        }
    }

    #[test]
    fn thruster_lag_rate_and_faults() {
        let spec = ThrusterSpec::default_layout(86.0)[0];
        let mut s = ThrusterState::default();
        for _ in 0..20 {
            s.step(&spec, 1e9, 1.0, 0.05);
        }
        // rate limited: 1 s at 120 kN/s
        assert!((s.thrust_n - 120e3).abs() < 1.0, "{}", s.thrust_n);
        assert!((s.azimuth_rad - 0.2).abs() < 1e-9);
        for _ in 0..2000 {
            s.step(&spec, 1e9, 1.0, 0.05);
        }
        assert!((s.thrust_n - 600e3).abs() < 1.0);
        s.fault = ThrusterFault::Degraded(0.5);
        for _ in 0..2000 {
            s.step(&spec, 1e9, 1.0, 0.05);
        }
        assert!((s.thrust_n - 300e3).abs() < 1.0);
        s.fault = ThrusterFault::StuckAzimuth;
        s.step(&spec, 1e9, -1.0, 0.05);
        assert!((s.azimuth_rad - 1.0).abs() < 1e-9);
        s.fault = ThrusterFault::Reversed;
        s.step(&spec, 300e3, 1.0, 0.05);
        assert!(s.thrust_n < 0.0);
        s.fault = ThrusterFault::Trip;
        s.step(&spec, 300e3, 1.0, 0.05);
        assert_eq!(s.thrust_n, 0.0);
    }

    #[test]
    fn fenders_engage_progressively_and_push_back() {
        let lay = FenderLayout::paper_bow_entry(0.0, 0.0, 0.0, 86.422);
        let topside_from_cog = 120.0 - 86.422;
        // barge at the end of the path: topside centre over the jacket centre; centred → no load
        let n_end = -topside_from_cog;
        assert_eq!(lay.load(n_end, 0.0, 0.0, 0.0, 0.0, 0.0), [0.0; 6]);
        // moved 0.8 m to starboard: starboard fenders 2, 4, 6 compressed 0.2 m, and shoulder
        // fender 8 (no clearance in Table 7: 25.5 m against the 25.5 m half-width) 0.8 m, all
        // pushing to port
        let f = lay.load(n_end, 0.8, 0.0, 0.0, 0.0, 0.0);
        let law = FenderLaw::default();
        let per = law.force(0.2, 0.0);
        assert!((f[1] - (-3.0 * per - law.force(0.8, 0.0))).abs() < 1e-6, "{f:?}");
        // far back along the path (80 m): the T-bow is not yet alongside the aft fenders
        let f = lay.load(n_end - 80.0, 0.8, 0.0, 0.0, 0.0, 0.0);
        assert!(f[1].abs() < 3.0 * per, "{f:?}");
    }

    #[test]
    fn stern_entry_slot_walls_push_back_from_inside() {
        let lcg = 86.41;
        let lay = FenderLayout::paper_stern_entry(0.0, 0.0, 0.0, lcg);
        // end of the path: the point 15 m from the stern over the jacket centre
        let n_end = -(15.0 - lcg);
        assert_eq!(lay.load(n_end, 0.0, 0.0, 0.0, 0.0, 0.0), [0.0; 6]);
        // barge 0.8 m to port: the starboard slot wall hits the starboard fenders (0.2 m),
        // which push the barge back to starboard
        let f = lay.load(n_end, -0.8, 0.0, 0.0, 0.0, 0.0);
        let per = FenderLaw::default().force(0.2, 0.0);
        assert!((f[1] - 2.0 * per).abs() < 1e-6, "{f:?}");
        // 40 m before the end the slot is not yet around the jacket
        assert_eq!(lay.load(n_end + 40.0, -0.8, 0.0, 0.0, 0.0, 0.0), [0.0; 6]);
    }

    /// An azimuth with a forbidden zone astern (allowed −150°..150°): commanded from +140° to
    /// −140°, 80° apart the short way through the zone, it turns the long way (280° through
    /// forward) at its rate and never enters the zone; a command inside the zone takes it to
    /// the nearer end and no further. Checked against the arc's geometry, not `arc_offset`.
    #[test]
    fn a_restricted_azimuth_turns_the_long_way_and_stops_at_its_ends() {
        let deg = std::f64::consts::PI / 180.0;
        let spec = ThrusterSpec {
            azimuth_arc_rad: Some([-150.0 * deg, 150.0 * deg]),
            ..ThrusterSpec::default_layout(86.422)[0]
        };
        let h = 0.1;
        let in_zone = |a: f64| a.abs() > 150.0 * deg + 1e-12;
        let mut st = ThrusterState { azimuth_rad: 140.0 * deg, ..Default::default() };
        let mut steps = 0;
        let mut passed_forward = false;
        while (st.azimuth_rad + 140.0 * deg).abs() > 1e-9 {
            let before = st.azimuth_rad;
            st.step(&spec, 1e5, -140.0 * deg, h);
            assert!(!in_zone(st.azimuth_rad), "step {steps}: {} deg", st.azimuth_rad / deg);
            let turned = wrap_pi(st.azimuth_rad - before);
            assert!(turned <= 0.0 && turned >= -spec.azimuth_rate_rad_s * h * (1.0 + 1e-12));
            passed_forward |= st.azimuth_rad.abs() < 0.1;
            steps += 1;
            assert!(steps < 1000, "did not arrive: at {} deg", st.azimuth_rad / deg);
        }
        assert!(passed_forward);
        // 280° at 0.2 rad/s in 0.1 s steps: 244.3 steps.
        let expect = (280.0 * deg / (spec.azimuth_rate_rad_s * h)).ceil() as usize;
        assert_eq!(steps, expect);
        // A command at 170° (in the zone, nearer the +150° end) from 0°: stops at +150°.
        let mut st = ThrusterState::default();
        for _ in 0..200 {
            st.step(&spec, 1e5, 170.0 * deg, h);
            assert!(!in_zone(st.azimuth_rad));
        }
        assert!((st.azimuth_rad - 150.0 * deg).abs() < 1e-12, "{}", st.azimuth_rad / deg);
        // Without the arc the same command goes the short way, through the zone.
        let free = ThrusterSpec { azimuth_arc_rad: None, ..spec };
        let mut st = ThrusterState { azimuth_rad: 140.0 * deg, ..Default::default() };
        st.step(&free, 1e5, -140.0 * deg, h);
        assert!(st.azimuth_rad > 140.0 * deg);
    }

    #[test]
    fn an_arc_that_excludes_forward_or_covers_the_circle_is_refused() {
        let deg = std::f64::consts::PI / 180.0;
        let base = ThrusterSpec::default_layout(86.422)[0];
        for arc in [[10.0, 90.0], [-90.0, -10.0], [-180.0, 180.0], [0.0, 0.0], [f64::NAN, 10.0]] {
            let s = ThrusterSpec { azimuth_arc_rad: Some(arc.map(|a| a * deg)), ..base };
            assert!(validate_thrusters(&[s]).is_err(), "{arc:?} accepted");
        }
        let ok = ThrusterSpec { azimuth_arc_rad: Some([-150.0 * deg, 150.0 * deg]), ..base };
        assert!(validate_thrusters(&[ok]).is_ok());
    }
}
