//! DNV-ST-0111 Level 2: the vessel's own load models, here the plant's, on the barge at rest.
//!
//! - Wind: the T-U barge vessel file's wind areas (`Vessel::wind_blocks`) under the scenario's
//!   profile, through the step's own drag (`plant::sim::flow_load_at_rest`); the load of a
//!   barge at rest is quadratic in the speed, so it is computed once per heading at 1 m/s.
//! - Current: the vessel file's underwater area (`Vessel::current_part`), the same way.
//! - Waves: the mean drift of the plant's wave field (`plant::sim::mean_drift_at_headings`: the
//!   full QTF's diagonal when the database has one, as in a run) for a JONSWAP sea of γ
//!   [`GAMMA`]. At a given period the drift is proportional to Hs², so it is computed for
//!   Hs = 1 m on a grid of peak periods (every [`TP_STEP_S`] from 3.5 s to 12 s, one wave
//!   field each, evaluated at every heading) and interpolated linearly in Tp between the
//!   grid's periods; the error of that interpolation is measured in `tests/capability.rs`.
//!
//! Everything goes through `dp::setup::plant_config`, the function a run builds its plant from,
//! so a run's `summary.json` `mean_loads` is an independent check (`tests/capability.rs`).

use plant::HydroDatabase;

use super::environment::{GAMMA, TABLE, Weather, plant_heading_deg};
use crate::dp::scenario::{Preset, Scenario};
use crate::dp::setup::plant_config;
use crate::dp::vessel::Vessel;
use crate::studies::run::RunFailure;

/// Step of the peak-period grid of the drift (s).
pub const TP_STEP_S: f64 = 0.25;
/// Wave components of the drift's wave fields: the standby runs' count.
pub const WAVE_COMPONENTS: usize = 200;
/// Seed of the drift's wave fields (only the frequencies' jitter inside their bins matters).
pub const DRIFT_SEED: u64 = 1;

/// The loads of [`Scenario::preset`]`(Standby)` at rest, per capability heading.
#[derive(Debug, Clone)]
pub struct Level2Loads {
    /// Wind load at 1 m/s per heading (controller frame, CoG: X, Y, N).
    wind: Vec<[f64; 3]>,
    /// Current load at 1 m/s per heading.
    current: Vec<[f64; 3]>,
    /// The peak periods of the drift grid (s).
    tp_grid: Vec<f64>,
    /// Mean drift for Hs = 1 m, `[tp][heading]`.
    drift: Vec<Vec<[f64; 3]>>,
}

/// Surge, sway and yaw of a 6-DOF load.
fn planar(f: &[f64; 6]) -> [f64; 3] {
    [f[0], f[1], f[5]]
}

/// The standby scenario in the environment `w` coming from `theta_deg`, with the capability
/// sea's γ and discretisation.
pub fn scenario_in(w: &Weather, theta_deg: f64) -> Scenario {
    let mut s = Scenario::preset(Preset::Standby);
    let e = &mut s.environment;
    e.heading_deg = plant_heading_deg(theta_deg);
    e.wind_heading_deg = None;
    e.current_heading_deg = None;
    e.wind_ms = w.wind_ms;
    e.current_ms = w.current_ms;
    e.hs_m = w.hs_m;
    e.tp_s = w.tp_s;
    e.gamma = GAMMA;
    e.wave_components = WAVE_COMPONENTS;
    s.seed = DRIFT_SEED;
    s
}

impl Level2Loads {
    /// The loads on `vessel` at `thetas_deg` (capability headings) from the database `db`.
    pub fn new(
        db: &HydroDatabase,
        vessel: &Vessel,
        thetas_deg: &[f64],
    ) -> Result<Level2Loads, RunFailure> {
        let lc = &vessel.loading_condition(db, &vessel.loading.standby)?;
        let scenario_in =
            |w: &Weather, th: f64| Scenario { vessel: vessel.clone(), ..scenario_in(w, th) };
        let unit = Weather { number: 0.0, wind_ms: 1.0, hs_m: 0.0, tp_s: 7.0, current_ms: 1.0 };
        let mut wind = Vec::with_capacity(thetas_deg.len());
        let mut current = Vec::with_capacity(thetas_deg.len());
        for &th in thetas_deg {
            let cfg = plant_config(&scenario_in(&unit, th), db, lc)?;
            let psi0 = cfg.initial_heading_rad;
            wind.push(planar(&plant::sim::flow_load_at_rest(&cfg.wind, psi0)));
            current.push(planar(&plant::sim::flow_load_at_rest(&cfg.current, psi0)));
        }
        let (tp0, tp1) = (TABLE[1].2, TABLE[TABLE.len() - 1].2);
        let n = ((tp1 - tp0) / TP_STEP_S).round() as usize;
        let tp_grid: Vec<f64> = (0..=n).map(|k| tp0 + k as f64 * TP_STEP_S).collect();
        let betas: Vec<f64> =
            thetas_deg.iter().map(|&th| plant_heading_deg(th).to_radians()).collect();
        let mut drift = Vec::with_capacity(tp_grid.len());
        for &tp in &tp_grid {
            let w = Weather { number: 0.0, wind_ms: 0.0, hs_m: 1.0, tp_s: tp, current_ms: 0.0 };
            let cfg = plant_config(&scenario_in(&w, 0.0), db, lc)?;
            let d = plant::sim::mean_drift_at_headings(db, &cfg, &betas)?;
            drift.push(d.iter().map(planar).collect());
        }
        Ok(Level2Loads { wind, current, tp_grid, drift })
    }

    /// The mean drift for Hs = 1 m at heading index `k` and peak period `tp_s`, interpolated on
    /// the grid.
    fn unit_drift(&self, k: usize, tp_s: f64) -> [f64; 3] {
        let last = self.tp_grid.len().saturating_sub(1);
        let t0 = self.tp_grid.first().copied().unwrap_or(0.0);
        let u = ((tp_s - t0) / TP_STEP_S).clamp(0.0, last as f64);
        let i = (u.floor() as usize).min(last.saturating_sub(1));
        let f = u - i as f64;
        let at = |j: usize| self.drift.get(j).and_then(|d| d.get(k)).copied().unwrap_or([0.0; 3]);
        let (a, b) = (at(i), at(i + 1));
        std::array::from_fn(|c| a[c] + f * (b[c] - a[c]))
    }

    /// The mean environmental load of `w` at heading index `k` (controller frame at the CoG:
    /// X, Y, N; N, N, N·m), and its three parts (wind, current, drift).
    pub fn parts(&self, k: usize, w: &Weather) -> [[f64; 3]; 3] {
        let get = |v: &[[f64; 3]]| v.get(k).copied().unwrap_or([0.0; 3]);
        let (v2, c2, h2) = (w.wind_ms * w.wind_ms, w.current_ms * w.current_ms, w.hs_m * w.hs_m);
        let d = self.unit_drift(k, w.tp_s);
        [get(&self.wind).map(|x| x * v2), get(&self.current).map(|x| x * c2), d.map(|x| x * h2)]
    }

    /// The sum of [`Level2Loads::parts`].
    pub fn load(&self, k: usize, w: &Weather) -> [f64; 3] {
        let [a, b, c] = self.parts(k, w);
        std::array::from_fn(|i| a[i] + b[i] + c[i])
    }
}
