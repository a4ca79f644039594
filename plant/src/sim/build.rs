//! Building a [`Plant`] from a [`PlantConfig`]: checks, the matrices about the CoG, the radiation
//! fit, the wave field and the gusts.

use super::{Actuation, EnvLoads, Params, Plant, PlantConfig, Scratch, State, StepLoads, Waves};
use crate::env::direction;
use crate::env::waves::WaveField;
use crate::env::wind::GustField;
use crate::error::{PlantError, Result};
use crate::hydro::database::{HydroDatabase, point_transform, to_m6};
use crate::hydro::radiation::{KernelData, RadiationFit, RadiationSs, fit_all};
use crate::loads::{ThrusterState, validate_thrusters};
use nalgebra::Matrix6;

/// `M_RB + A∞`, its inverse, the restoring and the linear damping, about the CoG.
struct Matrices {
    minv: Matrix6<f64>,
    mass: Matrix6<f64>,
    damping: Matrix6<f64>,
    restoring: Matrix6<f64>,
}

impl Plant {
    /// Build a plant: fits the radiation model about the CoG of the loading condition, builds
    /// the wave components, checks the configuration.
    pub fn new(db: &HydroDatabase, cfg: &PlantConfig) -> Result<Plant> {
        let lc = &cfg.loading;
        lc.validate()?;
        let h_us = step_us(cfg.h_s)?;
        let h = point_transform(&lc.cog());
        let m = matrices(db, cfg, &h)?;
        let (fit, rad) = radiation(db, cfg, &h)?;
        let waves = wave_field(db, cfg)?;
        let gusts = gust_field(cfg)?;
        check_flows(cfg)?;
        let [current_cs, current_sn] =
            direction::towards_unit_ne(cfg.initial_heading_rad, cfg.current.heading_rad);
        let [wind_cs, wind_sn] =
            direction::towards_unit_ne(cfg.initial_heading_rad, cfg.wind.heading_rad);
        let wind_mean_ne = [cfg.wind.speed_mps * wind_cs, cfg.wind.speed_mps * wind_sn];
        let specs = match &cfg.actuation {
            Actuation::Paper => Vec::new(),
            Actuation::Thrusters(s) => {
                validate_thrusters(s)?;
                s.clone()
            }
        };
        let n = 12 + rad.n_states;
        let mut y = vec![0.0; n];
        y[0] = cfg.initial_north_m;
        y[1] = cfg.initial_east_m;
        y[5] = cfg.initial_heading_rad;
        if !(cfg.wave_pose_lowpass_s.is_finite() && cfg.wave_pose_lowpass_s >= 0.0) {
            return Err(PlantError::invalid(format!(
                "wave_pose_lowpass_s = {}: must be finite and >= 0",
                cfg.wave_pose_lowpass_s
            )));
        }
        let nthr = specs.len();
        let params = Params {
            h_s: cfg.h_s,
            h_us,
            ramp_s: cfg.wave_ramp_s.max(0.0),
            drift_on: cfg.wave_drift,
            wave_stages: cfg.wave_stages,
            psi0: cfg.initial_heading_rad,
            wave_pose_decay: if cfg.wave_pose_lowpass_s > 0.0 {
                (-cfg.h_s / cfg.wave_pose_lowpass_s).exp()
            } else {
                0.0
            },
            cog_from_ref: lc.cog(),
            minv: m.minv,
            mass: m.mass,
            damping: m.damping,
            restoring: m.restoring,
            rad,
            fit,
            wind: cfg.wind.clone(),
            current: cfg.current.clone(),
            current_ne: [cfg.current.speed_mps * current_cs, cfg.current.speed_mps * current_sn],
            wind_unit_ne: [wind_cs, wind_sn],
            fenders: cfg.fenders.clone(),
            thruster_decay: specs
                .iter()
                .map(|t| (-cfg.h_s / t.time_constant_s.max(1e-9)).exp())
                .collect(),
            thruster_specs: specs,
        };
        let state = State {
            tick_us: 0,
            y,
            accel: [0.0; 6],
            wave_pose: [[cfg.initial_north_m, cfg.initial_east_m, cfg.initial_heading_rad]; 2],
            wave_history: [([0.0; 6], [0.0; 6]); 4],
            wave_history_len: 0,
            thrusters: vec![ThrusterState::default(); nthr],
            thruster_trig: vec![(0.0, 0.0, 1.0); nthr],
            thruster_cmd: vec![(0.0, 0.0); nthr],
            loads: StepLoads {
                env: EnvLoads {
                    wave1: [[0.0; 6]; 3],
                    wave2: [[0.0; 6]; 3],
                    wind_ne: [wind_mean_ne; 3],
                    wind_end_mps: cfg.wind.speed_mps,
                },
                tau_paper: [0.0; 6],
                tau_thrust: [0.0; 6],
            },
            ahead: None,
            wind_now_mps: gusts.as_ref().map_or(cfg.wind.speed_mps, GustField::now_mps),
        };
        let scratch = Scratch {
            k: [vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]],
            tmp: vec![0.0; n],
        };
        let mut p = Plant { params, state, waves, gusts, scratch };
        let s = p.wave_position();
        if let Some(w) = p.waves.as_mut() {
            w.sync(0.0, s);
        }
        Ok(p)
    }
}

/// The step in whole microseconds, or an error if `h_s` is not a positive whole number of them.
fn step_us(h_s: f64) -> Result<u64> {
    if !(h_s > 0.0 && h_s.is_finite()) {
        return Err(PlantError::invalid("step h_s must be positive"));
    }
    let h_us = (h_s * 1e6).round() as u64;
    if h_us == 0 || ((h_us as f64) * 1e-6 - h_s).abs() > 1e-12 {
        return Err(PlantError::invalid("step h_s must be a whole number of microseconds"));
    }
    Ok(h_us)
}

/// The matrices about the CoG, moved there from the database's reference point by the point
/// transform `h`, with the viscous damping of [`PlantConfig::damping`] added.
fn matrices(db: &HydroDatabase, cfg: &PlantConfig, h: &Matrix6<f64>) -> Result<Matrices> {
    let lc = &cfg.loading;
    let h = *h;
    let ht = h.transpose();
    let a_inf = ht * to_m6(&db.added_mass_inf) * h;
    let mass = lc.mass_matrix_cog() + a_inf;
    let minv = mass.try_inverse().ok_or_else(|| PlantError::invalid("M_RB + A∞ is singular"))?;
    let restoring_ref = db.restoring(lc) + to_m6(&lc.external_stiffness);
    let restoring = ht * restoring_ref * h;
    let damping = ht * to_m6(&lc.external_damping) * h + viscous(cfg, &mass, &restoring);
    Ok(Matrices { minv, mass, damping, restoring })
}

/// The viscous damping of [`PlantConfig::damping`] about the CoG, from `mass` (`M_RB + A∞`)
/// and `restoring` about the CoG.
fn viscous(cfg: &PlantConfig, mass: &Matrix6<f64>, restoring: &Matrix6<f64>) -> Matrix6<f64> {
    let mut damping = Matrix6::zeros();
    let d = &cfg.damping;
    for (i, t) in
        [(0, d.surge_time_constant_s), (1, d.sway_time_constant_s), (5, d.yaw_time_constant_s)]
    {
        if t > 0.0 {
            damping[(i, i)] += mass[(i, i)] / t;
        }
    }
    if restoring[(3, 3)] > 0.0 {
        damping[(3, 3)] +=
            d.roll_fraction_critical * 2.0 * (restoring[(3, 3)] * mass[(3, 3)]).sqrt();
    }
    if restoring[(2, 2)] > 0.0 {
        damping[(2, 2)] +=
            d.slot_heave_fraction_critical * 2.0 * (restoring[(2, 2)] * mass[(2, 2)]).sqrt();
    }
    damping
}

/// The plant's viscous damping ([`PlantConfig::damping`], the loading condition's external
/// damping not included) moved from the CoG to the database's reference point: the extra
/// damping of the frequency-domain solve ([`crate::hydro::freq::ExtraTerms`]) that gives the
/// motion RAO of the plant `cfg` builds. `B_ref = H⁻ᵀ B_G H⁻¹`, the inverse of the move to the
/// CoG (`B_G = Hᵀ B_ref H`).
pub fn viscous_damping_at_reference(db: &HydroDatabase, cfg: &PlantConfig) -> Result<Matrix6<f64>> {
    cfg.loading.validate()?;
    let h = point_transform(&cfg.loading.cog());
    let m = matrices(db, cfg, &h)?;
    let hinv = h.try_inverse().ok_or_else(|| PlantError::invalid("singular point transform"))?;
    Ok(hinv.transpose() * viscous(cfg, &m.mass, &m.restoring) * hinv)
}

/// The radiation fit about the CoG and its state space, or an error if a pole is too fast for
/// the step.
fn radiation(
    db: &HydroDatabase,
    cfg: &PlantConfig,
    h: &Matrix6<f64>,
) -> Result<(RadiationFit, RadiationSs)> {
    let data = KernelData::from_db(db, h);
    let fit = fit_all(&data, &cfg.fit)?;
    let rad = fit.state_space();
    // RK4 stability on the real axis ends at h|λ| ≈ 2.785; keep a margin
    let fastest = rad.fastest_pole_rad_s();
    if fastest * cfg.h_s > 2.0 {
        return Err(PlantError::invalid(format!(
            "radiation pole of {fastest:.2} rad/s is too fast for the step {} s (h|λ| > 2); lower the step or the fit range",
            cfg.h_s
        )));
    }
    Ok((fit, rad))
}

/// The gusts of [`PlantConfig::wind_gusts`], if any, set to the step.
fn gust_field(cfg: &PlantConfig) -> Result<Option<GustField>> {
    Ok(match &cfg.wind_gusts {
        None => None,
        Some(g) => {
            let mut f = GustField::new(cfg.wind.speed_mps, g)?;
            f.set_step(cfg.h_s);
            Some(f)
        }
    })
}

/// An error unless the wind's and the current's speed and heading are finite.
fn check_flows(cfg: &PlantConfig) -> Result<()> {
    for (name, flow) in [("wind", &cfg.wind), ("current", &cfg.current)] {
        if !(flow.speed_mps.is_finite() && flow.heading_rad.is_finite()) {
            return Err(PlantError::invalid(format!(
                "{name}: speed {} m/s and heading {} rad must be finite",
                flow.speed_mps, flow.heading_rad
            )));
        }
    }
    Ok(())
}

/// The wave field of [`PlantConfig::waves`], if any, set to the step and the slow-drift model.
pub(super) fn wave_field(db: &HydroDatabase, cfg: &PlantConfig) -> Result<Option<WaveField>> {
    let lc = &cfg.loading;
    let mut waves = match cfg.waves {
        Waves::None => None,
        Waves::Irregular(sea) => Some(WaveField::new(db, lc, &sea, cfg.initial_heading_rad)?),
        Waves::Regular { amplitude_m, omega_rad_s, heading_rad } => Some(WaveField::regular(
            db,
            lc,
            amplitude_m,
            omega_rad_s,
            heading_rad,
            cfg.initial_heading_rad,
        )?),
    };
    if let Some(w) = waves.as_mut() {
        w.set_step(cfg.h_s);
        w.set_slow_drift(db, lc, cfg.slow_drift)?;
    }
    Ok(waves)
}
