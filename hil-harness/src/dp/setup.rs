//! The plant's and the controller's configuration of a scenario.
//!
//! # Geometry of the presets (docs/MODEL.md §2, §3, §6)
//!
//! - The earth frame's origin is the barge's CoG at the final station-keeping point; the barge
//!   heads north (ψ = 0) throughout. The sensor reports the CoG position (the reference point
//!   of the position reference is the CoG, an assumption: the paper does not place its sensor).
//! - Waves propagate, and wind and current go, towards ψ₀ − β in the earth frame (β of the
//!   scenario in the WAMIT convention, 90° from starboard to port: [`plant::env::direction`]); wind
//!   and current may have headings of their own ([`crate::dp::scenario::Environment`]).
//! - Bow entry: the CoG starts 80 m south of the final point and moves north, bow first; at the
//!   end the topside centre (120 m from the stern) is over the jacket centre.
//! - Stern entry: the CoG starts 80 m north and moves south, stern first; at the end the jacket
//!   centre is 15 m inside the stern slot.
//! - The reference against which offsets are measured is the scenario's ideal one: the setpoint,
//!   or the point moving along the path at the path speed from `path.start_s`.

use crate::dp::SetupError;
use crate::dp::scenario::{Actuation, Estimator, Law, Preset, Scenario};
use controller::ControllerConfig;
use plant::{HydroDatabase, LoadingCondition};
use protocol::ControlLaw;

/// Distance from the stern to the topside centre (m), paper Table 2: where the bow entry ends
/// with the jacket (the T-U barge's wind areas in `vessels/tu-barge.toml` put the topside here,
/// checked by `dp::vessel`'s tests).
pub const TOPSIDE_X_FROM_STERN_M: f64 = 120.0;

/// Distance from the stern to the topside centre in stern entry (m): the paper puts the
/// topside's wind load 86.4 m aft of the CoG (§3.3.2), and the stern loading's CoG is
/// 86.41 m from the stern, so the topside is centred over the stern slot. (In standby and bow
/// entry the paper's 33.4 m forward of the CoG is [`TOPSIDE_X_FROM_STERN_M`] − LCG to 0.2 m.)
/// The T-U barge's vessel file holds it as the topside's position in the stern loading.
pub const TOPSIDE_X_FROM_STERN_STERN_ENTRY_M: f64 = 0.0;

/// The straight entry path in the earth frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EntryPath {
    /// Start of the CoG (north, east, m).
    pub from: [f64; 2],
    /// End of the CoG (north, east, m).
    pub to: [f64; 2],
    /// Unit direction of travel (north, east).
    pub dir: [f64; 2],
    /// When the motion starts (s).
    pub start_s: f64,
    /// Speed (m/s).
    pub speed_mps: f64,
}

impl EntryPath {
    /// The ideal reference position at time `t_s`.
    pub fn at(&self, t_s: f64) -> [f64; 2] {
        let len = (self.to[0] - self.from[0]).hypot(self.to[1] - self.from[1]);
        let s = ((t_s - self.start_s) * self.speed_mps).clamp(0.0, len);
        [self.from[0] + self.dir[0] * s, self.from[1] + self.dir[1] * s]
    }
}

/// The entry path of a preset, `None` for standby.
pub fn entry_path(s: &Scenario) -> Option<EntryPath> {
    let p = s.path?;
    let sign = match s.preset {
        Preset::Standby => return None,
        Preset::EntryBow => 1.0,
        Preset::EntryStern => -1.0,
    };
    Some(EntryPath {
        from: [-sign * p.length_m, 0.0],
        to: [0.0, 0.0],
        dir: [sign, 0.0],
        start_s: p.start_s,
        speed_mps: p.speed_mps,
    })
}

/// The CoG's distance forward of the stern (m), from the database's reference point.
pub fn lcg_from_stern_m(db: &HydroDatabase, lc: &LoadingCondition) -> Result<f64, SetupError> {
    let x = db
        .reference
        .x_from_stern_m
        .ok_or_else(|| SetupError::NoSternReference { database: db.name.clone() })?;
    Ok(x + lc.cog_m[0])
}

/// Distance from the stern at which the jacket centre sits in the slot at the end of a stern
/// entry (m), docs/MODEL.md §3 (assumption).
pub const STERN_ENTRY_JACKET_FROM_STERN_M: f64 = 15.0;

/// Highest wave-component frequency (rad/s): the shipped database is not valid above 1.85 rad/s
/// (data/tu-barge/README.md: flagged frequencies at 1.95 rad/s, panels of 2.7 m).
pub const WAVE_OMEGA_MAX_RAD_S: f64 = 1.85;

/// Highest frequency the radiation state-space is fitted to (rad/s). Fitted up to the database's
/// end, the kernel picks up the flagged frequencies at 1.65–1.70 rad/s (negative damping,
/// data/tu-barge/README.md) and is not passive: the real part of the fitted 6×6 K(jω) has a
/// negative eigenvalue (−6·10⁶ at 0.1 rad/s, −4·10¹⁰ at 1.67 rad/s), and the free barge drifts
/// away in sway and roll over hours (tests/plant_stability.rs). Fitted to 1.5 rad/s it decays.
pub const RADIATION_FIT_OMEGA_MAX_RAD_S: f64 = 1.5;

/// Random sub-stream of the wind gusts (the links use 1 and 2, [`crate::engine::lockstep`]); the
/// waves take the run seed itself.
pub const STREAM_GUSTS: u64 = 3;

/// The CoG's height above the still-water level (m), from the database's reference point.
pub fn vcg_above_swl_m(db: &HydroDatabase, lc: &LoadingCondition) -> f64 {
    // body z is down
    db.reference.z_above_swl_m - lc.cog_m[2]
}

/// Builds the plant configuration of a scenario in loading condition `lc` of `db`. Every
/// environmental heading goes to the plant as the scenario's β ([`plant::env::direction`]), which
/// converts it to an earth direction the same way for every load.
pub fn plant_config(
    s: &Scenario,
    db: &HydroDatabase,
    lc: &LoadingCondition,
) -> Result<plant::sim::PlantConfig, SetupError> {
    use plant::sim::{FlowConfig, PlantConfig, Waves};
    let lcg = lcg_from_stern_m(db, lc)?;
    let vcg = vcg_above_swl_m(db, lc);
    let e = &s.environment;
    let beta = e.heading_deg.to_radians();
    let psi0 = 0.0;
    let path = entry_path(s);
    let start = path.map_or([0.0, 0.0], |p| p.from);
    let mut cfg = PlantConfig::calm(lc.clone());
    cfg.fit.omega_max_rad_s = Some(RADIATION_FIT_OMEGA_MAX_RAD_S);
    cfg.h_s = s.timing.plant_step_s;
    cfg.damping.slot_heave_fraction_critical = s.vessel.damping.slot_heave_fraction_critical;
    cfg.initial_north_m = start[0];
    cfg.initial_east_m = start[1];
    cfg.initial_heading_rad = psi0;
    cfg.waves = if e.hs_m > 0.0 {
        let mut sea = plant::env::waves::SeaState::jonswap(
            e.hs_m,
            e.tp_s,
            e.gamma,
            beta,
            e.wave_components,
            s.seed,
        );
        sea.omega_max_rad_s = sea.omega_max_rad_s.min(WAVE_OMEGA_MAX_RAD_S);
        Waves::Irregular(sea)
    } else {
        Waves::None
    };
    let blocks = s.vessel.wind_blocks(&lc.name);
    let profile = plant::env::wind::WindProfile { exponent: e.wind_profile_exponent };
    cfg.wind = FlowConfig::wind(
        e.wind_ms,
        e.wind_heading_deg().to_radians(),
        &profile,
        &blocks,
        lcg,
        vcg,
    )?;
    cfg.wind_gusts = e.wind_gusts.then(|| plant::env::wind::GustConfig {
        seed: crate::engine::rng::SplitMix64::substream(s.seed, STREAM_GUSTS).next_u64(),
        n_components: e.wind_gust_components,
        ..plant::env::wind::GustConfig::npd(0)
    });
    cfg.current = FlowConfig {
        speed_mps: e.current_ms,
        heading_rad: e.current_heading_deg().to_radians(),
        rho_kg_m3: crate::dp::vessel::SEA_WATER_DENSITY_KG_M3,
        parts: vec![s.vessel.current_part(lcg, vcg)],
    };
    if s.actuation == Actuation::Thrusters {
        cfg.actuation = plant::sim::Actuation::Thrusters(s.vessel.plant_thrusters(lcg));
    }
    cfg.fenders = match s.preset {
        Preset::Standby => None,
        Preset::EntryBow => Some(plant::loads::FenderLayout::paper_bow_entry(
            TOPSIDE_X_FROM_STERN_M - lcg,
            0.0,
            psi0,
            lcg,
        )),
        Preset::EntryStern => Some(plant::loads::FenderLayout::paper_stern_entry(
            -(lcg - STERN_ENTRY_JACKET_FROM_STERN_M),
            0.0,
            psi0,
            lcg,
        )),
    };
    Ok(cfg)
}

/// Builds the controller configuration of a scenario from the plant's 3-DOF model.
pub fn controller_config(
    s: &Scenario,
    model: &plant::sim::ControllerModel,
    lcg: f64,
) -> ControllerConfig {
    // The controller's nominal model is the symmetric part of the plant's: BEM added mass is
    // symmetric only to the solver's accuracy (about 1e-4 relative for the shipped database),
    // and the controller's design checks require a symmetric M.
    let to3 = |m: &nalgebra::Matrix3<f64>| -> [[f64; 3]; 3] {
        let m = (m + m.transpose()) * 0.5;
        [
            [m[(0, 0)], m[(0, 1)], m[(0, 2)]],
            [m[(1, 0)], m[(1, 1)], m[(1, 2)]],
            [m[(2, 0)], m[(2, 1)], m[(2, 2)]],
        ]
    };
    let law = match s.controller {
        Law::Obrc => ControlLaw::Obrc,
        Law::Pid => ControlLaw::Pid,
    };
    let mut cfg = match s.actuation {
        Actuation::Paper => ControllerConfig::paper(to3(&model.mass), to3(&model.damping), law),
        Actuation::Thrusters => ControllerConfig::with_thrusters(
            to3(&model.mass),
            to3(&model.damping),
            law,
            s.vessel.controller_thrusters(lcg),
        ),
    };
    cfg.redundancy_groups = s.vessel.group_masks();
    cfg.period_us = s.controller_period_us();
    // The documented OBRC extensions (docs/MODEL.md §5.1); the paper's law when `s.obrc` is default.
    cfg.obrc.stiffness_weight = s.obrc.stiffness_weight;
    cfg.obrc.rho1_max_per_s = s.obrc.rho1_max_per_s;
    cfg.obrc.disturbance_estimate =
        s.obrc.disturbance_gain_per_s3.map(|g| controller::DisturbanceEstimate {
            gain_per_s3: g,
            // The same bound as the PID's integral: about what the thrusters can give.
            limit_mps2: cfg.pid.integral_limit,
        });
    // The position reference's fixed latency is part of the configuration, as a DP system is
    // set up for its position reference: a sample is stale once it is older than the default
    // timeout on top of the link's fixed sensor latency. Without this, any fixed delay above
    // 0.5 s would read as a sensor timeout (dead reckoning, then the fail-safe), and a delay
    // sweep would measure the input check instead of the control law.
    // The same for the thruster feedback, which travels in the sensor frame. (The thruster
    // monitor still compares the delayed feedback with its undelayed expectation, so a delay of
    // a few seconds makes it drop healthy thrusters, THRUSTER_MISMATCH; docs/VALIDATION.md.)
    cfg.input.sensor_timeout_us += s.link.sensor.latency_us;
    cfg.input.feedback_timeout_us += s.link.sensor.latency_us;
    if !s.thruster_monitor {
        // Never long enough to drop a thruster: the monitor is off.
        cfg.allocation.monitor.mismatch_time_us = u64::MAX / 4;
    }
    cfg.estimator = match s.estimator {
        Estimator::Passthrough => controller::Estimator::PassThrough,
        Estimator::PassiveObserver => {
            controller::Estimator::PassiveObserver(controller::PassiveObserverConfig::default())
        }
    };
    cfg
}
