//! The mean environmental loads on the barge held at rest at its initial position and heading,
//! from the same models the step integrates: the wind and current through the step's
//! [`flow_load`] (each part's share of the wind profile, the drag of `crate::loads`), and the
//! mean wave drift of the configured sea through the plant's own wave field
//! ([`WaveField::mean_drift`], built by the same builder as [`Plant::new`], so the full QTF's
//! diagonal or the mean drift table as the configuration selects).
//!
//! This is what a static (DNV-ST-0111 Level 2) capability analysis balances; a long run held
//! on station averages to the same loads (its `summary.json` `mean_loads`), which is the check
//! of this function in `hil-harness/tests/capability.rs`.

use super::build::wave_field;
use super::frames::{flow_load, relative_heading};
use super::{FlowConfig, PlantConfig};
use crate::env::direction;
use crate::error::Result;
use crate::hydro::database::HydroDatabase;

/// The mean loads at rest (body axes at the CoG; N, N·m), one per source.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeanLoads {
    /// Wind at its mean speed (no gusts).
    pub wind: [f64; 6],
    /// Current.
    pub current: [f64; 6],
    /// Mean (second-order) wave drift; zero without waves or with the drift off.
    pub wave_drift: [f64; 6],
}

impl MeanLoads {
    /// The sum of the three.
    pub fn total(&self) -> [f64; 6] {
        std::array::from_fn(|k| self.wind[k] + self.current[k] + self.wave_drift[k])
    }
}

/// The load of `flow` (its speed and heading, [`crate::env::direction`]) on the barge at rest at
/// its initial heading `initial_heading_rad`.
pub fn flow_load_at_rest(flow: &FlowConfig, initial_heading_rad: f64) -> [f64; 6] {
    let [cs, sn] = direction::towards_unit_ne(initial_heading_rad, flow.heading_rad);
    let ne = [flow.speed_mps * cs, flow.speed_mps * sn];
    let (spsi, cpsi) = initial_heading_rad.sin_cos();
    flow_load(flow, ne, [0.0, 0.0], spsi, cpsi)
}

/// The mean wave drift of the sea of `cfg.waves` (its spectrum and discretisation) at each wave
/// heading of `headings_rad` ([`crate::env::direction`]), on the barge at rest at its initial
/// heading: one wave field built, evaluated at every heading. Zeros without waves or with the
/// drift off.
pub fn mean_drift_at_headings(
    db: &HydroDatabase,
    cfg: &PlantConfig,
    headings_rad: &[f64],
) -> Result<Vec<[f64; 6]>> {
    let psi0 = cfg.initial_heading_rad;
    Ok(match wave_field(db, cfg)? {
        Some(w) if cfg.wave_drift => {
            headings_rad.iter().map(|&b| w.mean_drift(relative_heading(b, psi0, psi0))).collect()
        }
        _ => vec![[0.0; 6]; headings_rad.len()],
    })
}

/// The mean loads of `cfg`'s wind, current and sea on the barge at rest (module docs).
pub fn mean_loads_at_rest(db: &HydroDatabase, cfg: &PlantConfig) -> Result<MeanLoads> {
    let psi0 = cfg.initial_heading_rad;
    let beta = match cfg.waves {
        super::Waves::Irregular(sea) => sea.heading_rad,
        super::Waves::Regular { heading_rad, .. } => heading_rad,
        super::Waves::None => 0.0,
    };
    let drift = mean_drift_at_headings(db, cfg, &[beta])?;
    Ok(MeanLoads {
        wind: flow_load_at_rest(&cfg.wind, psi0),
        current: flow_load_at_rest(&cfg.current, psi0),
        wave_drift: drift.first().copied().unwrap_or([0.0; 6]),
    })
}
