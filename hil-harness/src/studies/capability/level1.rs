//! DNV-ST-0111 (2021) Level 1: the standard's own environmental loads from main dimensions
//! (§3.5 wind, §3.6 current, §3.7 wave drift), factored by the dynamic allowance of §3.2.2, and
//! its thrust reduction for miscellaneous losses (§3.9.3).
//!
//! Sources (the standard's text itself was not at hand): the formulas as transcribed in
//! `dp_capability/models/{currentloads,waveloads}.py` and `standard.py` of
//! WilliamBoland1/Prosjektoppgave_Collab (2021 edition) and `DNVGLST0111F.py` of
//! ddjokic/DNVGL-ST-0111_Env.Loads (2016 edition); the wind formula is from the latter, and
//! matches DPCAP47's README summary (−0.7 cos, 0.9 sin, the lever moving along the hull). The
//! two transcriptions of the wave drift differ in `h₁`, `h₂`: the 2016 one reads
//! `h = 0.09 h₁ + h₂` and `atan(1.45 dir − 1.75)`, the 2021 one `0.09 h₁ h₂` and
//! `atan(1.45 (dir − 1.75))`; the latter is used (it changes sign at 98.2°, pushing aft in head
//! seas and forward in following seas, as drift does).
//!
//! The standard's frame is x forward, y to port, yaw counter-clockwise, about Lpp/2; `dir` the
//! direction the environment comes from, clockwise from the bow, folded onto [0, π] for the
//! lever arms. [`loads`] returns the load in the controller's frame (x forward, y starboard, yaw
//! clockwise seen from above) about the CoG, so it balances against the thrusters directly.

use serde::Serialize;
use std::f64::consts::PI;

use super::environment::Weather;

/// Air density (kg/m³), ST-0111 §3.5.
pub const RHO_AIR: f64 = 1.226;
/// Water density (kg/m³), ST-0111 §3.6.
pub const RHO_WATER: f64 = 1026.0;
/// Gravity (m/s²) of the drift formula.
pub const G: f64 = 9.81;
/// Tp / Tz of the Pierson–Moskowitz spectrum (ST-0111 §3.3.3).
pub const TP_OVER_TZ: f64 = 1.4049;
/// Dynamic allowance on wind, current and waves (ST-0111 §3.2.2).
pub const DYNAMIC_FACTOR: f64 = 1.25;
/// Thrust kept after miscellaneous losses (ST-0111 §3.9.3: β_misc = 0.9).
pub const THRUST_FACTOR: f64 = 0.9;

/// The main dimensions Level 1 needs (names of ST-0111 Table A-2).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Hull {
    /// Length between perpendiculars (m).
    pub lpp_m: f64,
    /// Breadth (m).
    pub breadth_m: f64,
    /// Draught (m).
    pub draught_m: f64,
    /// Frontal projected wind area A_F,wind (m²).
    pub frontal_wind_area_m2: f64,
    /// Lateral projected wind area A_L,wind (m²).
    pub lateral_wind_area_m2: f64,
    /// Its centre forward of Lpp/2, x_L,air (m).
    pub lateral_wind_centre_m: f64,
    /// Lateral underwater area A_L,current (m²).
    pub lateral_current_area_m2: f64,
    /// Its centre forward of Lpp/2, x_L,current (m).
    pub lateral_current_centre_m: f64,
    /// Length under water L_os (m).
    pub los_m: f64,
    /// Position of L_os/2 forward of Lpp/2, x_Los (m).
    pub los_centre_m: f64,
    /// Bow angle (rad, ST-0111 Figure 3-2).
    pub bow_angle_rad: f64,
    /// Waterplane area aft of Lpp/2, A_WL,aft (m²).
    pub waterplane_aft_m2: f64,
    /// The CoG forward of Lpp/2 (m): the moments are moved there, where the thrusters' lever
    /// arms are measured from.
    pub cog_from_midship_m: f64,
}

impl Hull {
    /// The T-U barge of the reference hull (docs/MODEL.md §2.2, §3.3), CoG `lcg_from_stern_m`:
    /// - Lpp 180 m, breadth 58 m (the U-shaped stern, its widest), draught 7.7241 m;
    /// - wind: the plant's two blocks (`plant::env::wind::tu_barge_wind_blocks`) as areas:
    ///   frontal 51 × 30 + 58 × 4.3 = 1779.4 m², lateral 62 × 30 + 180 × 4.3 = 2634 m², its
    ///   centre (1860 · 30 m + 774 · 0 m)/2634 = 21.18 m forward of Lpp/2 (the topside centre is
    ///   120 m from the stern);
    /// - current: Lpp × T = 1390.3 m² (the standard's default), centred at Lpp/2;
    /// - waves: L_os = Lpp, centred; bow angle 90° (the T-bow's end is square); A_WL,aft =
    ///   58 × 40 − 36 × 30 (the slot) + 51 × 50 = 3790 m², C_WL,aft = 3790/(90 · 58) = 0.726,
    ///   which the formula clamps to 0.85.
    pub fn tu_barge(lcg_from_stern_m: f64) -> Hull {
        let (lpp, t) = (180.0, 7.7241);
        let lat = [(62.0 * 30.0, 120.0 - 90.0), (180.0 * 4.3, 0.0)];
        let a_l: f64 = lat.iter().map(|p| p.0).sum();
        Hull {
            lpp_m: lpp,
            breadth_m: 58.0,
            draught_m: t,
            frontal_wind_area_m2: 51.0 * 30.0 + 58.0 * 4.3,
            lateral_wind_area_m2: a_l,
            lateral_wind_centre_m: lat.iter().map(|p| p.0 * p.1).sum::<f64>() / a_l,
            lateral_current_area_m2: lpp * t,
            lateral_current_centre_m: 0.0,
            los_m: lpp,
            los_centre_m: 0.0,
            bow_angle_rad: 0.5 * PI,
            waterplane_aft_m2: 58.0 * 40.0 - 36.0 * 30.0 + 51.0 * 50.0,
            cog_from_midship_m: lcg_from_stern_m - 0.5 * lpp,
        }
    }
}

impl Hull {
    /// The hull of a vessel file (its `[dimensions]`, `[[wind]]` areas in the standby loading
    /// condition and `[current]`), CoG `lcg_from_stern_m`: the wind areas and their lateral
    /// centre are the sums over the boxes; the current's lateral area is the standard's default,
    /// Lpp × T, centred where the file's current area is; L_os = Lpp, centred.
    pub fn from_vessel(v: &crate::dp::vessel::Vessel, lcg_from_stern_m: f64) -> Hull {
        let d = &v.dimensions;
        let mid = 0.5 * d.lpp_m;
        let blocks = v.wind_blocks(&v.loading.standby);
        let height = |b: &plant::env::wind::WindBlock| b.z_top_m - b.z_bottom_m;
        let a_f: f64 = blocks.iter().map(|b| b.breadth_m * height(b)).sum();
        let lat: Vec<(f64, f64)> =
            blocks.iter().map(|b| (b.length_m * height(b), b.x_from_stern_m - mid)).collect();
        let a_l: f64 = lat.iter().map(|p| p.0).sum();
        Hull {
            lpp_m: d.lpp_m,
            breadth_m: d.breadth_m,
            draught_m: d.draught_m,
            frontal_wind_area_m2: a_f,
            lateral_wind_area_m2: a_l,
            lateral_wind_centre_m: lat.iter().map(|p| p.0 * p.1).sum::<f64>() / a_l,
            lateral_current_area_m2: d.lpp_m * d.draught_m,
            lateral_current_centre_m: v.current_area.x_from_stern_m - mid,
            los_m: d.lpp_m,
            los_centre_m: 0.0,
            bow_angle_rad: d.bow_angle_deg.to_radians(),
            waterplane_aft_m2: d.waterplane_aft_m2,
            cog_from_midship_m: lcg_from_stern_m - mid,
        }
    }
}

/// `dir` folded onto [0, π] (port mirrors starboard).
fn folded(dir: f64) -> f64 {
    if dir <= PI { dir } else { 2.0 * PI - dir }
}

/// The period function f(T′) of §3.7.
fn period_factor(t: f64) -> f64 {
    if t < 1.0 { 1.0 } else { t.powi(-3) * (1.0 - t.powi(-3)).exp() }
}

/// Wind, current and wave drift of `w` coming from `theta_deg` (clockwise from the bow) in the
/// standard's frame about Lpp/2: each `[Fx, Fy (to port), Mz (counter-clockwise)]`.
pub fn standard_loads(h: &Hull, w: &Weather, theta_deg: f64) -> [[f64; 3]; 3] {
    let dir = theta_deg.rem_euclid(360.0).to_radians();
    let (s, c) = dir.sin_cos();
    let d = folded(dir);
    let qa = 0.5 * RHO_AIR * w.wind_ms * w.wind_ms;
    let wy = qa * h.lateral_wind_area_m2 * 0.9 * s;
    let wind = [
        qa * h.frontal_wind_area_m2 * (-0.7 * c),
        wy,
        wy * (h.lateral_wind_centre_m + 0.3 * (1.0 - 2.0 * d / PI) * h.lpp_m),
    ];
    let qc = 0.5 * RHO_WATER * w.current_ms * w.current_ms;
    let cy = qc * h.lateral_current_area_m2 * 0.6 * s;
    let shift = (0.4 * (1.0 - 2.0 * d / PI)).clamp(-0.2, 0.25);
    let current = [
        qc * h.breadth_m * h.draught_m * (-0.07 * c),
        cy,
        cy * (h.lateral_current_centre_m + shift * h.lpp_m),
    ];
    let waves = if w.hs_m > 0.0 {
        let q = 0.5 * RHO_WATER * G * w.hs_m * w.hs_m;
        let tz = w.tp_s / TP_OVER_TZ;
        let cwl = (h.waterplane_aft_m2 / (0.5 * h.lpp_m * h.breadth_m)).clamp(0.85, 1.15);
        let h1a = 0.8 * h.bow_angle_rad.powf(0.45);
        let h1 = h1a + d / PI * (0.7 * cwl * cwl - h1a);
        let h2 = 0.05 + 0.95 * (1.45 * (d - 1.75)).atan();
        let f_surge = period_factor(tz / (0.9 * h.lpp_m.powf(0.33)));
        let f_sway = period_factor(tz / (0.75 * h.breadth_m.sqrt()));
        let fy = q * h.los_m * 0.09 * s * f_sway;
        [
            q * h.breadth_m * 0.09 * h1 * h2 * f_surge,
            fy,
            fy * (h.los_centre_m + (0.05 - 0.14 * d / PI) * h.los_m),
        ]
    } else {
        [0.0; 3]
    };
    [wind, current, waves]
}

/// The unfactored sum of [`standard_loads`] in the controller's frame (x forward, y starboard,
/// yaw clockwise) about the CoG (N, N, N·m).
pub fn loads(h: &Hull, w: &Weather, theta_deg: f64) -> [f64; 3] {
    let [a, b, c] = standard_loads(h, w, theta_deg);
    let (fx, fy, mz) = (a[0] + b[0] + c[0], a[1] + b[1] + c[1], a[2] + b[2] + c[2]);
    // about the CoG: the force acts at the same points, so M_cog = M_mid − x_cog · Fy
    let mz_cog = mz - h.cog_from_midship_m * fy;
    [fx, -fy, -mz_cog]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::studies::capability::environment::weather;

    #[test]
    fn beam_wind_pushes_to_leeward_and_head_seas_push_aft() {
        let h = Hull::tu_barge(86.422);
        // from starboard: pushed to port (y < 0 in the controller's frame)
        let f = loads(&h, &weather(6.0), 90.0);
        assert!(f[1] < 0.0, "{f:?}");
        // from ahead: pushed aft, no side force
        let f = loads(&h, &weather(6.0), 0.0);
        assert!(f[0] < 0.0 && f[1].abs() < 1e-6 * f[0].abs(), "{f:?}");
        // hand check of the beam wind: ½ ρ V² A_L 0.9
        let [wind, _, _] = standard_loads(&h, &weather(8.0), 90.0);
        let want = 0.5 * 1.226 * 20.7f64.powi(2) * 2634.0 * 0.9;
        assert!((wind[1] - want).abs() < 1e-6 * want);
    }

    /// The T-U barge's vessel file gives the hull derived by hand in [`Hull::tu_barge`], bit
    /// for bit.
    #[test]
    fn the_t_u_barge_file_is_the_hand_derived_hull() {
        let v = crate::dp::vessel::Vessel::tu_barge();
        assert_eq!(Hull::from_vessel(&v, 86.422), Hull::tu_barge(86.422));
    }

    #[test]
    fn port_mirrors_starboard() {
        let h = Hull::tu_barge(86.422);
        for th in [10.0, 45.0, 90.0, 135.0, 170.0] {
            let (a, b) = (loads(&h, &weather(7.0), th), loads(&h, &weather(7.0), 360.0 - th));
            assert!((a[0] - b[0]).abs() < 1e-6 * a[0].abs().max(1.0));
            assert!((a[1] + b[1]).abs() < 1e-6 * a[1].abs().max(1.0));
            assert!((a[2] + b[2]).abs() < 1e-6 * a[2].abs().max(1.0));
        }
    }
}
