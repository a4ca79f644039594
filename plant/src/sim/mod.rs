//! The plant: the constant-parameter time-domain model (CPTDM, docs/MODEL.md §3).
//!
//! `(M_RB + A∞) ν̇ + (B_L + B_ext) ν + μ + G δ = τ_wave1 + τ_wave2 + τ_wind + τ_current + τ_thrust + τ_fender`,
//! `μ` from the fitted radiation state-space ([`crate::hydro::radiation`]), `η̇ = J(η) ν` with full
//! Euler-angle kinematics (zyx), `δ = [0, 0, z, φ, θ, 0]` (heave, roll and pitch restoring; z is
//! the heave displacement of the CoG from its static equilibrium), classical RK4 at a fixed
//! step with the radiation states integrated together with the body states. Everything is
//! about the CoG in body axes (x forward, y starboard, z down); positions in NED.
//!
//! Load evaluation inside a step: wave loads at the step start, middle and end, either all
//! three evaluated exactly ([`WaveStages::Exact`]) or, the default, exactly at the step start
//! and extrapolated to the middle and end ([`WaveStages::Extrapolated`], see there for the
//! error); wind, current and fenders at every RK4 stage (the gust speed, if any, at the step
//! start, middle and end, [`crate::env::wind`]); thrusters (lag and rate limits)
//! advanced once per step and held over it; in `paper` mode τ is held over the step.
//!
//! Verified against the frequency-domain solver ([`crate::hydro::freq`], regular waves), the
//! undamped natural periods (free decay) and the spectral mean drift, in `tests/cptdm.rs`.

use crate::env::direction;
use crate::env::waves::{SeaState, SlowDrift, WaveField};
use crate::env::wind::{GustConfig, GustField};
use crate::error::{PlantError, Result};
use crate::hydro::database::{HydroDatabase, LoadingCondition, point_transform, to_m6, wrap_pi};
use crate::hydro::radiation::{FitOptions, KernelData, RadiationFit, RadiationSs, fit_all};
use crate::loads::{
    DragPart, FenderLayout, ThrusterFault, ThrusterSpec, ThrusterState, drag_load_body,
    validate_thrusters,
};
use nalgebra::{Matrix3, Matrix6, Vector6};

/// Default radiation fit of the plant: stricter than the R² ≥ 0.99, because a fit at
/// R² = 0.99 still leaves local errors of several per cent in B(ω) that showed up as a 6.6 %
/// error of the tanker's heave RAO near resonance in the time domain; at 0.9995 (orders up to
/// 16) the time domain matches the frequency domain within 1.4 % (tests/cptdm.rs).
pub const PLANT_FIT: FitOptions = FitOptions {
    r2_target: 0.9995,
    max_order: 16,
    min_order: 2,
    significance: 0.02,
    iterations: 30,
    omega_max_rad_s: None,
    enforce_passivity: false,
    enforcement_r2_floor: 0.99,
};

/// Linear viscous damping added to the potential-flow model (all assumptions; the paper gives
/// no values).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ViscousDamping {
    /// Surge: `B11 = (M + A∞)11 / T` with this time constant (s). Default 100 s.
    pub surge_time_constant_s: f64,
    /// Sway: as surge. Default 100 s.
    pub sway_time_constant_s: f64,
    /// Yaw: as surge. Default 100 s.
    pub yaw_time_constant_s: f64,
    /// Roll damping correction as a fraction of critical, `ζ · 2 √(C44 (M + A∞)44)`. Default
    /// 0.05 (typical viscous roll damping of a barge; the paper's value is not given).
    pub roll_fraction_critical: f64,
    /// Artificial damping of the stern slot, as a fraction of critical heave damping. Default
    /// 0: a database computed with a damping lid in the slot already contains it.
    pub slot_heave_fraction_critical: f64,
}

impl Default for ViscousDamping {
    fn default() -> Self {
        ViscousDamping {
            surge_time_constant_s: 100.0,
            sway_time_constant_s: 100.0,
            yaw_time_constant_s: 100.0,
            roll_fraction_critical: 0.05,
            slot_heave_fraction_critical: 0.0,
        }
    }
}

/// A mean flow (wind or current) and the parts it loads.
#[derive(Debug, Clone, PartialEq)]
pub struct FlowConfig {
    /// Reference speed (m/s): the wind's at 10 m ([`crate::env::wind::WindProfile`]), the current's
    /// everywhere.
    pub speed_mps: f64,
    /// Heading β (rad): the direction the flow goes, in the one convention of every
    /// environmental load ([`crate::env::direction`]: relative to the barge's initial heading,
    /// 90° from starboard to port). Note: the sensor sample reports wind as the NED direction
    /// it comes from.
    pub heading_rad: f64,
    /// Fluid density (kg/m³).
    pub rho_kg_m3: f64,
    /// Loaded parts.
    pub parts: Vec<DragPart>,
}

impl FlowConfig {
    /// No flow.
    pub fn none() -> Self {
        FlowConfig { speed_mps: 0.0, heading_rad: 0.0, rho_kg_m3: 1.0, parts: Vec::new() }
    }

    /// Air density (kg/m³) at 15 °C and sea-level pressure (DNV-RP-C205 §2.3: 1.226).
    pub const AIR_DENSITY_KG_M3: f64 = 1.226;

    /// Wind of `speed_mps` at 10 m, heading `heading_rad`, on `blocks` under `profile`, for a
    /// CoG `lcg_from_stern_m` forward of the stern and `vcg_m` above the water.
    pub fn wind(
        speed_mps: f64,
        heading_rad: f64,
        profile: &crate::env::wind::WindProfile,
        blocks: &[crate::env::wind::WindBlock],
        lcg_from_stern_m: f64,
        vcg_m: f64,
    ) -> Result<Self> {
        profile.validate("wind profile exponent")?;
        let parts = blocks
            .iter()
            .map(|b| b.drag_part(profile, lcg_from_stern_m, vcg_m))
            .collect::<Result<Vec<_>>>()?;
        Ok(FlowConfig { speed_mps, heading_rad, rho_kg_m3: Self::AIR_DENSITY_KG_M3, parts })
    }

    /// Wind on the T-U barge's topside and freeboard ([`crate::env::wind::tu_barge_wind_blocks`])
    /// under the open-sea profile, for the topside centre `topside_x_from_stern_m` forward of
    /// the stern and the CoG `lcg_from_stern_m` forward of the stern and `vcg_m` above the
    /// water.
    pub fn tu_barge_wind(
        speed_mps: f64,
        heading_rad: f64,
        topside_x_from_stern_m: f64,
        lcg_from_stern_m: f64,
        vcg_m: f64,
    ) -> Result<Self> {
        let blocks = crate::env::wind::tu_barge_wind_blocks(topside_x_from_stern_m);
        let profile = crate::env::wind::WindProfile::open_sea();
        Self::wind(speed_mps, heading_rad, &profile, &blocks, lcg_from_stern_m, vcg_m)
    }

    /// Current on the T-U barge's underwater hull (assumptions, docs/MODEL.md §3): 180 m × 7.7 m
    /// laterally, 58 m × 7.7 m frontally (the widest section), `cx = 0.5`, `cy = 0.85` (the
    /// beam value puts the 1 m/s beam current load at ≈ 0.6 MN), the lateral centre at
    /// mid-length (90 m from the stern) and mid-draft, for the CoG `lcg_from_stern_m` forward
    /// of the stern and `vcg_m` above the water.
    pub fn tu_barge_current(
        speed_mps: f64,
        heading_rad: f64,
        lcg_from_stern_m: f64,
        vcg_m: f64,
    ) -> Self {
        const DRAFT_M: f64 = 7.7;
        FlowConfig {
            speed_mps,
            heading_rad,
            rho_kg_m3: 1025.0,
            parts: vec![DragPart {
                frontal_area_m2: 58.0 * DRAFT_M,
                lateral_area_m2: 180.0 * DRAFT_M,
                cx: 0.5,
                cy: 0.85,
                x_from_cog_m: 90.0 - lcg_from_stern_m,
                z_from_cog_m: vcg_m + 0.5 * DRAFT_M,
                speed_factor: 1.0,
            }],
        }
    }
}

/// How τ_thrust is produced.
#[derive(Debug, Clone, PartialEq)]
pub enum Actuation {
    /// `paper` mode: τ (surge N, sway N, yaw N·m) applied directly.
    Paper,
    /// `thrusters` mode: per-thruster commands drive these thrusters.
    Thrusters(Vec<ThrusterSpec>),
}

/// Waves: a JONSWAP sea, a single regular wave, or none.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Waves {
    /// No waves.
    None,
    /// Irregular sea.
    Irregular(SeaState),
    /// Regular wave (amplitude m, ω rad/s, heading β rad).
    Regular {
        /// Amplitude (m).
        amplitude_m: f64,
        /// Frequency (rad/s).
        omega_rad_s: f64,
        /// Heading β (rad, WAMIT convention).
        heading_rad: f64,
    },
}

/// How the wave loads at the RK4 stage times (step start, middle, end) are obtained.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum WaveStages {
    /// All three evaluated exactly from the wave components (three sums over the components
    /// per step). The reference.
    Exact,
    /// Evaluated exactly at the step start only; the middle and end values are the cubic
    /// (Lagrange) extrapolation through the exact values at the last four step starts. The
    /// extrapolation error of a sinusoid of frequency ω is below `(ωh)⁴` of its amplitude at
    /// the step end and `0.28 (ωh)⁴` at the middle: at h = 0.05 s, 7·10⁻⁵ at 1.85 rad/s (the
    /// highest wave frequency of the shipped database) and 3·10⁻⁶ at a 0.8 rad/s peak; the
    /// slow drift, at difference frequencies, is far smoother still. Because each history
    /// value is exact at its own time, position and heading, the extrapolation also follows
    /// the barge's motion within the step, which the exact mode holds at the step start.
    /// The first three steps after the start (or after [`Plant::set_state`]) use the exact
    /// form. Three times cheaper than [`WaveStages::Exact`]; the default.
    #[default]
    Extrapolated,
}

/// Cubic Lagrange weights through the step starts `t0, t0 − h, t0 − 2h, t0 − 3h` for the times
/// `t0 + h/2` and `t0 + h`.
const EXTRAPOLATE_HALF: [f64; 4] = [2.1875, -2.1875, 1.3125, -0.3125];
/// See [`EXTRAPOLATE_HALF`].
const EXTRAPOLATE_FULL: [f64; 4] = [4.0, -6.0, 4.0, -1.0];

/// Default time constant of [`PlantConfig::wave_pose_lowpass_s`] (s): each of the two lags
/// passes `1/(1 + (ωT)²)^½` of a motion at ω, so wave-frequency motion (periods of 4–12 s) is
/// attenuated at least 100-fold in power, while the slow drift of station keeping (periods of
/// minutes) passes with a small lag (a steady 0.02 m/s entry path lags by `2 T v` = 0.8 m,
/// 0.06 rad of wave phase at Tp 7 s).
pub const WAVE_POSE_LOWPASS_S: f64 = 20.0;

/// Everything needed to build a [`Plant`].
#[derive(Debug, Clone)]
pub struct PlantConfig {
    /// Loading condition (mass properties).
    pub loading: LoadingCondition,
    /// Waves.
    pub waves: Waves,
    /// Wind (its speed the mean speed).
    pub wind: FlowConfig,
    /// Gusts on the wind ([`crate::env::wind`], NPD spectrum, longitudinal, the same at every point
    /// of the barge), or `None` for the mean wind only (the default).
    pub wind_gusts: Option<GustConfig>,
    /// Current.
    pub current: FlowConfig,
    /// Thrust source.
    pub actuation: Actuation,
    /// Fenders (entry phase), if any.
    pub fenders: Option<FenderLayout>,
    /// Step (s); must be a whole number of microseconds.
    pub h_s: f64,
    /// Wave loads are ramped in over this time (s) with `½(1 − cos(π t / T))`, so that a sea
    /// switched on at t = 0 does not leave the barge with a spurious mean velocity (a cosine
    /// force started abruptly gives ν a constant offset of order F/(Mω)). Default 60 s; 0
    /// disables the ramp.
    pub wave_ramp_s: f64,
    /// Whether second-order (slow-drift) wave loads are applied. Default true.
    pub wave_drift: bool,
    /// Time constant (s) of the low-pass through which the wave loads see the barge's position
    /// and heading (two cascaded first-order lags, exact per step). The first-order excitation
    /// of the database is the force on the body at its mean position, and its mean drift
    /// already holds the second-order effect of the body's wave-frequency motion; evaluating
    /// the wave phase `k·p` and the relative heading at the instantaneous pose would add part
    /// of that effect a second time, as a spurious mean of the first-order force that depends
    /// on how the controller moves the barge at wave frequency. Filtered, the waves follow
    /// the slow motion (station keeping, the entry path) and not the wave-frequency motion.
    /// Default [`WAVE_POSE_LOWPASS_S`]; 0 uses the instantaneous pose.
    pub wave_pose_lowpass_s: f64,
    /// How the slow drift is computed. Default [`SlowDrift::default`]: the database's full QTF
    /// when it has one, else Newman's approximation.
    pub slow_drift: SlowDrift,
    /// How the wave loads at the RK4 stages are obtained. Default
    /// [`WaveStages::Extrapolated`].
    pub wave_stages: WaveStages,
    /// Viscous damping.
    pub damping: ViscousDamping,
    /// Radiation fit options.
    pub fit: FitOptions,
    /// Initial CoG position north, east (m) and heading ψ₀ (rad). Wave headings are relative to ψ₀.
    pub initial_north_m: f64,
    /// See `initial_north_m`.
    pub initial_east_m: f64,
    /// See `initial_north_m`.
    pub initial_heading_rad: f64,
}

impl PlantConfig {
    /// Calm water, paper mode, no fenders, h = 0.05 s, default damping and fit.
    pub fn calm(loading: LoadingCondition) -> Self {
        PlantConfig {
            loading,
            waves: Waves::None,
            wind: FlowConfig::none(),
            wind_gusts: None,
            current: FlowConfig::none(),
            actuation: Actuation::Paper,
            fenders: None,
            h_s: 0.05,
            wave_ramp_s: 60.0,
            wave_drift: true,
            wave_pose_lowpass_s: WAVE_POSE_LOWPASS_S,
            slow_drift: SlowDrift::default(),
            wave_stages: WaveStages::default(),
            damping: ViscousDamping::default(),
            fit: PLANT_FIT,
            initial_north_m: 0.0,
            initial_east_m: 0.0,
            initial_heading_rad: 0.0,
        }
    }
}

/// The 3-DOF (surge, sway, yaw) model the controller is configured with.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControllerModel {
    /// `M_RB + A∞` restricted to surge, sway, yaw, about the CoG (kg, kg·m, kg·m²).
    pub mass: Matrix3<f64>,
    /// Linear damping estimate (the plant's viscous + external damping), surge/sway/yaw
    /// (N·s/m, N·s, N·m·s).
    pub damping: Matrix3<f64>,
}

/// The simulator.
#[derive(Debug, Clone)]
pub struct Plant {
    h_s: f64,
    h_us: u64,
    ramp_s: f64,
    drift_on: bool,
    tick_us: u64,
    minv: Matrix6<f64>,
    mass: Matrix6<f64>,
    damping: Matrix6<f64>,
    restoring: Matrix6<f64>,
    rad: RadiationSs,
    fit: RadiationFit,
    waves: Option<WaveField>,
    wave_stages: WaveStages,
    wave_loads: [[f64; 6]; 3],
    wave2_loads: [[f64; 6]; 3],
    /// exact (un-ramped) wave loads at the last four step starts, newest first, and how many
    /// of them are valid
    wave_history: [([f64; 6], [f64; 6]); 4],
    wave_history_len: usize,
    wind: FlowConfig,
    current: FlowConfig,
    /// earth (north, east) velocity of the current (m/s)
    current_ne: [f64; 2],
    /// gusts, if any, the (north, east) unit vector of the wind, and the wind's earth velocity
    /// at the step start, middle and end (all the mean wind's without gusts)
    gusts: Option<GustField>,
    wind_unit_ne: [f64; 2],
    wind_ne: [[f64; 2]; 3],
    /// per thruster: exp(−h/T) of the lag, and the azimuth whose (sin, cos) is cached
    thruster_decay: Vec<f64>,
    thruster_trig: Vec<(f64, f64, f64)>,
    fenders: Option<FenderLayout>,
    thruster_specs: Vec<ThrusterSpec>,
    thrusters: Vec<ThrusterState>,
    thruster_cmd: Vec<(f64, f64)>,
    tau_paper: [f64; 6],
    tau_thrust: [f64; 6],
    psi0: f64,
    /// the pose (north, east, heading) the waves see: two cascaded lags of the barge's, and
    /// exp(−h/T) of each lag
    wave_pose: [[f64; 3]; 2],
    wave_pose_decay: f64,
    cog_from_ref: nalgebra::Vector3<f64>,
    y: Vec<f64>,
    k: [Vec<f64>; 4],
    tmp: Vec<f64>,
    accel: [f64; 6],
    last_wave1: [f64; 6],
    last_wave2: [f64; 6],
}

/// The load (body axes, CoG) of `flow` going at `flow_ne` (earth north, east; m/s) on a barge
/// moving at `barge_ne` with heading (sin ψ, cos ψ) = (`spsi`, `cpsi`): both velocities in
/// body axes, and each part takes its own relative flow (its share of the wind profile minus
/// the barge, `drag_load_body`).
fn flow_load(
    flow: &FlowConfig,
    flow_ne: [f64; 2],
    barge_ne: [f64; 2],
    spsi: f64,
    cpsi: f64,
) -> [f64; 6] {
    let to_body = |[n, e]: [f64; 2]| [cpsi * n + spsi * e, -spsi * n + cpsi * e];
    drag_load_body(&flow.parts, flow.rho_kg_m3, to_body(flow_ne), to_body(barge_ne))
}

/// The waves' heading relative to the barge at heading `psi_rad`, `β − (ψ − ψ₀)` wrapped (rad).
fn relative_heading(beta_rad: f64, psi_rad: f64, psi0_rad: f64) -> f64 {
    wrap_pi(beta_rad - (psi_rad - psi0_rad))
}

/// Euler-angle kinematics `J(η)`: body velocities → (NED position rates, Euler angle rates).
pub fn kinematics(eta: &[f64], nu: &[f64], out: &mut [f64]) {
    kinematics_sc(eta, nu, out);
}

/// [`kinematics`], returning `(sin ψ, cos ψ)` as well.
fn kinematics_sc(eta: &[f64], nu: &[f64], out: &mut [f64]) -> (f64, f64) {
    let (sphi, cphi) = eta[3].sin_cos();
    let (sth, cth) = eta[4].sin_cos();
    let (spsi, cpsi) = eta[5].sin_cos();
    let (u, v, w, p, q, r) = (nu[0], nu[1], nu[2], nu[3], nu[4], nu[5]);
    out[0] = cpsi * cth * u
        + (cpsi * sth * sphi - spsi * cphi) * v
        + (cpsi * cphi * sth + spsi * sphi) * w;
    out[1] = spsi * cth * u
        + (spsi * sth * sphi + cpsi * cphi) * v
        + (spsi * sth * cphi - cpsi * sphi) * w;
    out[2] = -sth * u + cth * sphi * v + cth * cphi * w;
    let cth = if cth.abs() < 1e-6 { 1e-6f64.copysign(cth) } else { cth };
    let tth = sth / cth;
    out[3] = p + sphi * tth * q + cphi * tth * r;
    out[4] = cphi * q - sphi * r;
    out[5] = sphi / cth * q + cphi / cth * r;
    (spsi, cpsi)
}

impl Plant {
    /// Build a plant: fits the radiation model about the CoG of the loading condition, builds
    /// the wave components, checks the configuration.
    pub fn new(db: &HydroDatabase, cfg: &PlantConfig) -> Result<Plant> {
        let lc = &cfg.loading;
        lc.validate()?;
        if !(cfg.h_s > 0.0 && cfg.h_s.is_finite()) {
            return Err(PlantError::invalid("step h_s must be positive"));
        }
        let h_us = (cfg.h_s * 1e6).round() as u64;
        if h_us == 0 || ((h_us as f64) * 1e-6 - cfg.h_s).abs() > 1e-12 {
            return Err(PlantError::invalid("step h_s must be a whole number of microseconds"));
        }
        let h = point_transform(&lc.cog());
        let ht = h.transpose();
        let a_inf = ht * to_m6(&db.added_mass_inf) * h;
        let mass = lc.mass_matrix_cog() + a_inf;
        let minv =
            mass.try_inverse().ok_or_else(|| PlantError::invalid("M_RB + A∞ is singular"))?;
        let restoring_ref = db.restoring(lc) + to_m6(&lc.external_stiffness);
        let restoring = ht * restoring_ref * h;
        let mut damping = ht * to_m6(&lc.external_damping) * h;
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
        let data = KernelData::from_db(db, &h);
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
        let gusts = match &cfg.wind_gusts {
            None => None,
            Some(g) => {
                let mut f = GustField::new(cfg.wind.speed_mps, g)?;
                f.set_step(cfg.h_s);
                Some(f)
            }
        };
        for (name, flow) in [("wind", &cfg.wind), ("current", &cfg.current)] {
            if !(flow.speed_mps.is_finite() && flow.heading_rad.is_finite()) {
                return Err(PlantError::invalid(format!(
                    "{name}: speed {} m/s and heading {} rad must be finite",
                    flow.speed_mps, flow.heading_rad
                )));
            }
        }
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
        let mut p = Plant {
            h_s: cfg.h_s,
            h_us,
            ramp_s: cfg.wave_ramp_s.max(0.0),
            drift_on: cfg.wave_drift,
            tick_us: 0,
            minv,
            mass,
            damping,
            restoring,
            rad,
            fit,
            waves,
            wave_stages: cfg.wave_stages,
            wave_loads: [[0.0; 6]; 3],
            wave2_loads: [[0.0; 6]; 3],
            wave_history: [([0.0; 6], [0.0; 6]); 4],
            wave_history_len: 0,
            wind: cfg.wind.clone(),
            current: cfg.current.clone(),
            current_ne: [cfg.current.speed_mps * current_cs, cfg.current.speed_mps * current_sn],
            gusts,
            wind_unit_ne: [wind_cs, wind_sn],
            wind_ne: [wind_mean_ne; 3],
            thruster_decay: specs
                .iter()
                .map(|t| (-cfg.h_s / t.time_constant_s.max(1e-9)).exp())
                .collect(),
            thruster_trig: vec![(0.0, 0.0, 1.0); nthr],
            fenders: cfg.fenders.clone(),
            thruster_specs: specs,
            thrusters: vec![ThrusterState::default(); nthr],
            thruster_cmd: vec![(0.0, 0.0); nthr],
            tau_paper: [0.0; 6],
            tau_thrust: [0.0; 6],
            psi0: cfg.initial_heading_rad,
            wave_pose: [[cfg.initial_north_m, cfg.initial_east_m, cfg.initial_heading_rad]; 2],
            wave_pose_decay: if cfg.wave_pose_lowpass_s > 0.0 {
                (-cfg.h_s / cfg.wave_pose_lowpass_s).exp()
            } else {
                0.0
            },
            cog_from_ref: lc.cog(),
            y,
            k: [vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]],
            tmp: vec![0.0; n],
            accel: [0.0; 6],
            last_wave1: [0.0; 6],
            last_wave2: [0.0; 6],
        };
        let s = p.wave_position();
        if let Some(w) = p.waves.as_mut() {
            w.sync(0.0, s);
        }
        Ok(p)
    }

    /// The radiation fit used (for its report).
    pub fn radiation_fit(&self) -> &RadiationFit {
        &self.fit
    }

    /// Step (s).
    pub fn step_s(&self) -> f64 {
        self.h_s
    }

    /// Simulated time (µs).
    pub fn tick_us(&self) -> u64 {
        self.tick_us
    }

    /// Set the paper-mode force (surge N, sway N, yaw N·m, body axes), held until changed.
    pub fn set_tau(&mut self, tau: [f64; 3]) {
        let ok = tau.iter().all(|v| v.is_finite());
        self.tau_paper = if ok { [tau[0], tau[1], 0.0, 0.0, 0.0, tau[2]] } else { [0.0; 6] };
    }

    /// Set the per-thruster commands (thrust N, azimuth rad), held until changed. Non-finite
    /// values command zero thrust / hold the azimuth. Errors if the count does not match.
    pub fn set_thruster_commands(&mut self, cmds: &[(f64, f64)]) -> Result<()> {
        if cmds.len() != self.thrusters.len() {
            return Err(PlantError::invalid(format!(
                "{} thruster commands for {} thrusters",
                cmds.len(),
                self.thrusters.len()
            )));
        }
        self.thruster_cmd.copy_from_slice(cmds);
        Ok(())
    }

    /// Inject (or clear, with [`ThrusterFault::None`]) a fault on thruster `idx`.
    pub fn set_thruster_fault(&mut self, idx: usize, fault: ThrusterFault) -> Result<()> {
        let t = self
            .thrusters
            .get_mut(idx)
            .ok_or_else(|| PlantError::invalid(format!("no thruster {idx}")))?;
        t.fault = fault;
        Ok(())
    }

    /// Thruster states (delivered thrust, azimuth, fault).
    pub fn thrusters(&self) -> &[ThrusterState] {
        &self.thrusters
    }

    /// CoG position (north, east, down-from-equilibrium, m) and Euler angles (φ, θ, ψ rad).
    pub fn eta(&self) -> [f64; 6] {
        let mut e = [0.0; 6];
        e.copy_from_slice(&self.y[..6]);
        e
    }

    /// Body velocities (u, v, w m/s, p, q, r rad/s).
    pub fn nu(&self) -> [f64; 6] {
        let mut e = [0.0; 6];
        e.copy_from_slice(&self.y[6..12]);
        e
    }

    /// Set the CoG position/attitude and body velocities (radiation states are left alone).
    pub fn set_state(&mut self, eta: [f64; 6], nu: [f64; 6]) {
        self.y[..6].copy_from_slice(&eta);
        self.y[6..12].copy_from_slice(&nu);
        self.wave_pose = [[eta[0], eta[1], eta[5]]; 2];
        let s = self.wave_position();
        let t = self.tick_us as f64 * 1e-6;
        if let Some(w) = self.waves.as_mut() {
            w.sync(t, s);
        }
        self.wave_history_len = 0;
    }

    /// Body accelerations ν̇ at the start of the last step (m/s², rad/s²).
    pub fn body_acceleration(&self) -> [f64; 6] {
        self.accel
    }

    /// First- and second-order wave loads at the start of the last step (body axes, CoG).
    pub fn wave_loads(&self) -> ([f64; 6], [f64; 6]) {
        (self.last_wave1, self.last_wave2)
    }

    /// The spectrum's mean drift at the barge's current relative heading (body axes, CoG; N,
    /// N·m): [`WaveField::mean_drift`], what the second-order load averages to over a long
    /// record at this heading. Zeros without waves or with the drift off.
    pub fn spectral_mean_drift(&self) -> [f64; 6] {
        match &self.waves {
            Some(w) if self.drift_on => {
                w.mean_drift(relative_heading(w.beta_rad, self.wave_pose[1][2], self.psi0))
            }
            _ => [0.0; 6],
        }
    }

    /// The 3-DOF model for the controller.
    pub fn controller_model(&self) -> ControllerModel {
        let idx = [0usize, 1, 5];
        let m = Matrix3::from_fn(|a, b| self.mass[(idx[a], idx[b])]);
        let d = Matrix3::from_fn(|a, b| self.damping[(idx[a], idx[b])]);
        ControllerModel { mass: m, damping: d }
    }

    /// Moves the pose the waves see one step towards the barge's
    /// ([`PlantConfig::wave_pose_lowpass_s`]).
    fn follow_wave_pose(&mut self) {
        let g = 1.0 - self.wave_pose_decay;
        let target = [self.y[0], self.y[1], self.y[5]];
        let [first, second] = &mut self.wave_pose;
        for (i, (a, t)) in first.iter_mut().zip(target).enumerate() {
            let d = t - *a;
            *a += g * if i == 2 { wrap_pi(d) } else { d };
        }
        for (i, (b, a)) in second.iter_mut().zip(*first).enumerate() {
            let d = a - *b;
            *b += g * if i == 2 { wrap_pi(d) } else { d };
        }
        self.wave_pose[1][2] = wrap_pi(self.wave_pose[1][2]);
    }

    fn wave_position(&self) -> f64 {
        // reference point of the database in the earth frame (horizontal), at the pose the
        // waves see
        let [north, east, psi] = self.wave_pose[1];
        let (s, c) = psi.sin_cos();
        let rx = -self.cog_from_ref.x;
        let ry = -self.cog_from_ref.y;
        let n = north + c * rx - s * ry;
        let e = east + s * rx + c * ry;
        self.waves.as_ref().map(|w| w.along(n, e)).unwrap_or(0.0)
    }

    fn deriv(&self, stage: usize, y: &[f64], out: &mut [f64]) {
        let eta = &y[..6];
        let nu_s = &y[6..12];
        let nu = [nu_s[0], nu_s[1], nu_s[2], nu_s[3], nu_s[4], nu_s[5]];
        let mut mu = [0.0; 6];
        let (head, tail) = out.split_at_mut(12);
        self.rad.eval(&y[12..], &nu, tail, &mut mu);
        let mut tau = [0.0; 6];
        for i in 0..6 {
            tau[i] = self.wave_loads[stage][i]
                + self.wave2_loads[stage][i]
                + self.tau_paper[i]
                + self.tau_thrust[i];
        }
        // barge earth velocity (horizontal) for the relative flows
        let mut eta_dot = [0.0; 6];
        let (spsi, cpsi) = kinematics_sc(eta, &nu, &mut eta_dot);
        let flow_ne = [&self.wind_ne[stage], &self.current_ne];
        for (flow, ne) in [&self.wind, &self.current].into_iter().zip(flow_ne) {
            if !flow.parts.is_empty() {
                let f = flow_load(flow, *ne, [eta_dot[0], eta_dot[1]], spsi, cpsi);
                for i in 0..6 {
                    tau[i] += f[i];
                }
            }
        }
        if let Some(fl) = &self.fenders {
            let f = fl.load(eta[0], eta[1], eta[5], nu[0], nu[1], nu[5]);
            for i in 0..6 {
                tau[i] += f[i];
            }
        }
        let delta = Vector6::new(0.0, 0.0, eta[2], eta[3], eta[4], 0.0);
        let rhs = Vector6::from_fn(|i, _| tau[i] - mu[i])
            - self.damping * Vector6::from_row_slice(&nu)
            - self.restoring * delta;
        let acc = self.minv * rhs;
        head[..6].copy_from_slice(&eta_dot);
        for i in 0..6 {
            head[6 + i] = acc[i];
        }
    }

    /// Advance one step. No allocation.
    pub fn step(&mut self) {
        let h = self.h_s;
        // thrusters
        if !self.thrusters.is_empty() {
            let mut tau = [0.0; 6];
            for ((((st, spec), cmd), decay), trig) in self
                .thrusters
                .iter_mut()
                .zip(&self.thruster_specs)
                .zip(&self.thruster_cmd)
                .zip(&self.thruster_decay)
                .zip(self.thruster_trig.iter_mut())
            {
                st.step_with_decay(spec, cmd.0, cmd.1, h, *decay);
                // ThrusterState::load with the azimuth's (sin, cos) kept while it is unchanged
                if trig.0 != st.azimuth_rad {
                    let (sn, cs) = st.azimuth_rad.sin_cos();
                    *trig = (st.azimuth_rad, sn, cs);
                }
                let fx = st.thrust_n * trig.2;
                let fy = st.thrust_n * trig.1;
                tau[0] += fx;
                tau[1] += fy;
                tau[5] += spec.x_m * fy - spec.y_m * fx;
            }
            self.tau_thrust = tau;
        }
        // waves at the start, middle and end of the step
        if let Some(w) = self.waves.as_mut() {
            let beta_rel = relative_heading(w.beta_rad, self.wave_pose[1][2], self.psi0);
            let t0 = self.tick_us as f64 * 1e-6;
            let hist = &mut self.wave_history;
            let extrapolate =
                self.wave_stages == WaveStages::Extrapolated && self.wave_history_len >= 3;
            if extrapolate {
                let (mut f1, mut f2) = ([0.0; 6], [0.0; 6]);
                w.loads1(beta_rel, self.drift_on, &mut f1, &mut f2);
                hist.rotate_right(1);
                hist[0] = (f1, f2);
                self.wave_loads[0] = f1;
                self.wave2_loads[0] = f2;
                for (stage, wts) in [(1, &EXTRAPOLATE_HALF), (2, &EXTRAPOLATE_FULL)] {
                    let (mut g1, mut g2) = ([0.0; 6], [0.0; 6]);
                    for (wt, (a1, a2)) in wts.iter().zip(hist.iter()) {
                        for i in 0..6 {
                            g1[i] += wt * a1[i];
                            g2[i] += wt * a2[i];
                        }
                    }
                    self.wave_loads[stage] = g1;
                    self.wave2_loads[stage] = g2;
                }
            } else {
                w.loads3(beta_rel, self.drift_on, &mut self.wave_loads, &mut self.wave2_loads);
                hist.rotate_right(1);
                hist[0] = (self.wave_loads[0], self.wave2_loads[0]);
            }
            self.wave_history_len = (self.wave_history_len + 1).min(4);
            for half in 0..3 {
                let t = t0 + 0.5 * h * half as f64;
                if t < self.ramp_s {
                    let g = 0.5 * (1.0 - (std::f64::consts::PI * t / self.ramp_s).cos());
                    for i in 0..6 {
                        self.wave_loads[half][i] *= g;
                        self.wave2_loads[half][i] *= g;
                    }
                }
            }
            self.last_wave1 = self.wave_loads[0];
            self.last_wave2 = self.wave2_loads[0];
        }
        // gusts at the start, middle and end of the step
        if let Some(g) = self.gusts.as_mut() {
            let u = g.step((self.tick_us + self.h_us) as f64 * 1e-6);
            for (ne, u) in self.wind_ne.iter_mut().zip(u) {
                *ne = [self.wind_unit_ne[0] * u, self.wind_unit_ne[1] * u];
            }
        }
        let n = self.y.len();
        let mut k = std::mem::take(&mut self.k);
        let mut tmp = std::mem::take(&mut self.tmp);
        let axpy = |out: &mut [f64], y: &[f64], a: f64, k: &[f64]| {
            for ((o, y), k) in out.iter_mut().zip(y).zip(k) {
                *o = y + a * k;
            }
        };
        self.deriv(0, &self.y, &mut k[0]);
        axpy(&mut tmp, &self.y, 0.5 * h, &k[0]);
        self.deriv(1, &tmp, &mut k[1]);
        axpy(&mut tmp, &self.y, 0.5 * h, &k[1]);
        self.deriv(1, &tmp, &mut k[2]);
        axpy(&mut tmp, &self.y, h, &k[2]);
        self.deriv(2, &tmp, &mut k[3]);
        let [k0, k1, k2, k3] = &k;
        for ((((y, a), b), c), d) in self.y[..n].iter_mut().zip(k0).zip(k1).zip(k2).zip(k3) {
            *y += h / 6.0 * (a + 2.0 * b + 2.0 * c + d);
        }
        self.accel.copy_from_slice(&k[0][6..12]);
        self.k = k;
        self.tmp = tmp;
        self.y[5] = wrap_pi(self.y[5]);
        self.tick_us += self.h_us;
        self.follow_wave_pose();
        let s = self.wave_position();
        let t = self.tick_us as f64 * 1e-6;
        if let Some(w) = self.waves.as_mut() {
            w.advance(t, s);
        }
    }

    /// The wind speed at the current time (m/s): the mean speed, plus the gusts if any. Negative
    /// if a gust has reversed the wind (not with the NPD spectrum at realistic speeds).
    pub fn wind_speed_mps(&self) -> f64 {
        self.gusts.as_ref().map_or(self.wind.speed_mps, |g| g.now_mps())
    }

    /// The wind load at the current state and time (body axes, about the CoG; N, N·m): the
    /// load the step applies at its start.
    pub fn wind_load(&self) -> [f64; 6] {
        let mut eta_dot = [0.0; 6];
        let (spsi, cpsi) = kinematics_sc(&self.y[..6], &self.y[6..12], &mut eta_dot);
        let u = self.wind_speed_mps();
        let wind_ne = [self.wind_unit_ne[0] * u, self.wind_unit_ne[1] * u];
        flow_load(&self.wind, wind_ne, [eta_dot[0], eta_dot[1]], spsi, cpsi)
    }

    /// The current load at the current state (body axes, about the CoG; N, N·m): the load the
    /// step applies at its start.
    pub fn current_load(&self) -> [f64; 6] {
        let mut eta_dot = [0.0; 6];
        let (spsi, cpsi) = kinematics_sc(&self.y[..6], &self.y[6..12], &mut eta_dot);
        flow_load(&self.current, self.current_ne, [eta_dot[0], eta_dot[1]], spsi, cpsi)
    }

    /// A sensor sample of the CoG state (true values, all valid), wind as measured at rest (the
    /// instantaneous speed, gusts included: [`Plant::wind_speed_mps`]).
    pub fn sensor_sample(&self, seq: u32, tick_us: u64) -> protocol::SensorSample {
        let e = self.eta();
        let v = self.nu();
        let u = self.wind_speed_mps();
        // a reversed wind is reported as a positive speed from the other side
        let towards = self.wind_unit_ne[1].atan2(self.wind_unit_ne[0]);
        let towards = if u < 0.0 { towards + std::f64::consts::PI } else { towards };
        protocol::SensorSample {
            seq,
            tick_us,
            north_m: e[0] as f32,
            east_m: e[1] as f32,
            down_m: e[2] as f32,
            roll_rad: e[3] as f32,
            pitch_rad: e[4] as f32,
            heading_rad: e[5] as f32,
            body_velocity: Some(protocol::BodyVelocity {
                u_mps: v[0] as f32,
                v_mps: v[1] as f32,
                w_mps: v[2] as f32,
            }),
            yaw_rate_radps: Some(v[5] as f32),
            wind_speed_mps: u.abs() as f32,
            wind_from_rad: wrap_pi(towards + std::f64::consts::PI) as f32,
            valid: protocol::valid::ALL,
        }
    }

    /// Thruster feedback; an error if there are more than [`protocol::MAX_THRUSTERS`]
    /// thrusters (rather than dropping some silently).
    pub fn thruster_feedback(&self, seq: u32, tick_us: u64) -> Result<protocol::ThrusterFeedback> {
        let mut fb = protocol::ThrusterFeedback { seq, tick_us, thrusters: Default::default() };
        for t in &self.thrusters {
            let status = match t.fault {
                ThrusterFault::None => protocol::ThrusterStatus::Available,
                ThrusterFault::Trip => protocol::ThrusterStatus::Tripped,
                _ => protocol::ThrusterStatus::Degraded,
            };
            fb.thrusters
                .push(protocol::ThrusterState {
                    thrust_n: t.thrust_n as f32,
                    azimuth_rad: t.azimuth_rad as f32,
                    status,
                })
                .map_err(|_| {
                    PlantError::invalid(format!("more than {} thrusters", protocol::MAX_THRUSTERS))
                })?;
        }
        Ok(fb)
    }

    /// Mass matrix `M_RB + A∞` about the CoG (6×6).
    pub fn mass_matrix(&self) -> Matrix6<f64> {
        self.mass
    }

    /// Linear damping (viscous + external) about the CoG (6×6).
    pub fn linear_damping(&self) -> Matrix6<f64> {
        self.damping
    }

    /// Restoring matrix about the CoG (6×6).
    pub fn restoring_matrix(&self) -> Matrix6<f64> {
        self.restoring
    }

    /// The gusts, if any.
    pub fn gust_field(&self) -> Option<&GustField> {
        self.gusts.as_ref()
    }

    /// The wave field, if any.
    pub fn wave_field(&self) -> Option<&WaveField> {
        self.waves.as_ref()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn extrapolation_weights_are_cubic_lagrange_and_accurate_for_waves() {
        // exact for cubics through the nodes 0, −1, −2, −3 (step units)
        for (wts, tau) in [(&EXTRAPOLATE_HALF, 0.5), (&EXTRAPOLATE_FULL, 1.0)] {
            for p in 0..4 {
                let f = |t: f64| t.powi(p);
                let e: f64 = wts.iter().enumerate().map(|(m, w)| w * f(-(m as f64))).sum();
                assert!((e - f(tau)).abs() < 1e-12, "degree {p}");
            }
        }
        // a sinusoid at ω h = 0.0925 (1.85 rad/s at h = 0.05 s): error below (ωh)⁴ of the
        // amplitude at the step end and below 0.28 (ωh)⁴ at the middle (the WaveStages docs)
        let wh: f64 = 0.0925;
        for (wts, tau, bound) in [(&EXTRAPOLATE_HALF, 0.5, 0.28), (&EXTRAPOLATE_FULL, 1.0, 1.0)] {
            for phase in [0.0, 0.7, 2.1] {
                let f = |t: f64| (wh * t + phase).cos();
                let e: f64 = wts.iter().enumerate().map(|(m, w)| w * f(-(m as f64))).sum();
                assert!((e - f(tau)).abs() < bound * wh.powi(4), "{tau} {phase}: {}", e - f(tau));
            }
        }
    }
}
