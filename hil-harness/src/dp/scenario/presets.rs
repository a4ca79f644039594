//! The paper's presets (docs/MODEL.md §6): the base every scenario starts from.

use crate::dp::scenario::{
    Actuation, Environment, Estimator, Law, LinkSpec, ObrcTuning, PathSpec, Preset, Scenario,
    Timing,
};
use crate::dp::sensor_noise::SensorNoise;

impl Scenario {
    /// The preset's defaults: docs/MODEL.md §6 (paper Tables 4 and 6), OBRC, paper actuation, β = 90°,
    /// Tp = 7 s.
    pub fn preset(preset: Preset) -> Scenario {
        let (environment, path, duration_s) = match preset {
            // Standby: Hs 2 m, wind 15 m/s, current 1 m/s; 600 s ramp-up + 3 h (assumption of
            // docs/MODEL.md §6: the usual length of a sea-state realisation; the paper does not say).
            Preset::Standby => (
                Environment {
                    heading_deg: 90.0,
                    hs_m: 2.0,
                    tp_s: 7.0,
                    gamma: 1.4,
                    wind_ms: 15.0,
                    current_ms: 1.0,
                    wave_components: 200,
                    wind_gusts: false,
                    wind_gust_components: default_gust_components(),
                    wind_heading_deg: None,
                    current_heading_deg: None,
                    wind_profile_exponent: default_wind_profile_exponent(),
                },
                None,
                600.0 + 3.0 * 3600.0,
            ),
            // Entry: Hs 1.5 m, Tp 7 s, wind 10 m/s, current 0.6 m/s; 600 s at the start point,
            // 80 m at 0.02 m/s (4000 s), then holding: 5000 s in all.
            Preset::EntryBow | Preset::EntryStern => (
                Environment {
                    heading_deg: 90.0,
                    hs_m: 1.5,
                    tp_s: 7.0,
                    gamma: 1.4,
                    wind_ms: 10.0,
                    current_ms: 0.6,
                    wave_components: 200,
                    wind_gusts: false,
                    wind_gust_components: default_gust_components(),
                    wind_heading_deg: None,
                    current_heading_deg: None,
                    wind_profile_exponent: default_wind_profile_exponent(),
                },
                Some(PathSpec { start_s: 600.0, length_m: 80.0, speed_mps: 0.02 }),
                5000.0,
            ),
        };
        Scenario {
            preset,
            controller: Law::Obrc,
            actuation: Actuation::Paper,
            estimator: Estimator::Passthrough,
            environment,
            timing: Timing {
                controller_period_s: 0.1,
                plant_step_s: 0.05,
                controller_phase_ms: 0.0,
            },
            link: LinkSpec::default(),
            path,
            duration_s,
            init_s: 600.0,
            seed: 1,
            faults: Vec::new(),
            obrc: ObrcTuning::paper(),
            thruster_monitor: true,
            sensors: SensorNoise::default(),
            vessel: crate::dp::vessel::Vessel::tu_barge(),
            measurement_point: None,
        }
    }
}

/// The presets' wind profile exponent: open sea ([`plant::env::wind::WindProfile::open_sea`]).
fn default_wind_profile_exponent() -> f64 {
    plant::env::wind::WindProfile::open_sea().exponent
}

/// The presets' number of gust components ([`plant::env::wind::GustConfig::npd`]).
fn default_gust_components() -> usize {
    plant::env::wind::GustConfig::npd(0).n_components
}
