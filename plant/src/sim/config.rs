//! What a [`Plant`](super::Plant) is built from: the configuration and its defaults.

use crate::env::waves::{SeaState, SlowDrift};
use crate::env::wind::GustConfig;
use crate::error::Result;
use crate::hydro::database::LoadingCondition;
use crate::hydro::radiation::FitOptions;
use crate::loads::{DragPart, FenderLayout, ThrusterSpec};

/// Default radiation fit of the plant: stricter than the R² ≥ 0.99 of [`FitOptions::default`],
/// because a fit at R² = 0.99 still leaves local errors of several per cent in B(ω), which give
/// a 6.6 % error of the tanker's heave RAO near resonance in the time domain; at 0.9995 (orders
/// up to 16) the time domain matches the frequency domain within 1.4 % (tests/cptdm.rs).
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
    /// The first three steps after the start (or after
    /// [`Plant::set_state`](super::Plant::set_state)) use the exact form. Three times cheaper
    /// than [`WaveStages::Exact`]; the default.
    #[default]
    Extrapolated,
}

/// Default time constant of [`PlantConfig::wave_pose_lowpass_s`] (s): each of the two lags
/// passes `1/(1 + (ωT)²)^½` of a motion at ω, so wave-frequency motion (periods of 4–12 s) is
/// attenuated at least 100-fold in power, while the slow drift of station keeping (periods of
/// minutes) passes with a small lag (a steady 0.02 m/s entry path lags by `2 T v` = 0.8 m,
/// 0.06 rad of wave phase at Tp 7 s).
pub const WAVE_POSE_LOWPASS_S: f64 = 20.0;

/// Everything needed to build a [`Plant`](super::Plant).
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
