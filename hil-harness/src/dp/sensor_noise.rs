//! Measurement noise of the position reference and the heading sensor (scenario `[sensors]`).
//!
//! The paper's sensors are perfect, and so are this harness's by default. A real DP computer
//! sees a DGNSS position with centimetre to decimetre noise and a gyrocompass heading with a
//! few hundredths of a degree; without it, a head or following sea (where nothing excites yaw)
//! gives an exactly constant heading, and the controller's frozen-heading alarm trips on a
//! healthy sensor.
//!
//! Each measured quantity (north, east, heading, yaw rate) gets an independent first-order
//! Gauss–Markov error `x`, discretised exactly for the time `Δt` since the previous sample:
//! `x ← a x + σ √(1 − a²) n`, `a = exp(−Δt / T)`, n standard normal, so that its stationary
//! standard deviation is σ and its autocorrelation `exp(−|τ| / T)` whatever the sample rate;
//! `T = 0` gives white noise. The processes start in their stationary distribution. The
//! normal draws come from the run's seed (its own substream, [`STREAM_SENSOR_NOISE`]) by the
//! Box–Muller transform, so a run is reproducible bit for bit.

use serde::{Deserialize, Serialize};

use crate::engine::rng::SplitMix64;

/// Seed substream of the sensor noise (the links use 1 and 2, [`crate::engine::run::STREAM_SENSOR`],
/// [`crate::engine::run::STREAM_COMMAND`]; the gusts 3, [`crate::dp::setup::STREAM_GUSTS`]).
pub const STREAM_SENSOR_NOISE: u64 = 4;

/// Noise levels (standard deviations) and correlation time; all zero: perfect sensors.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorNoise {
    /// Of the north and of the east position, each (m).
    pub position_noise_m: f64,
    /// Of the heading (deg).
    pub heading_noise_deg: f64,
    /// Of the yaw rate, when the sample carries one (deg/s).
    pub yaw_rate_noise_degps: f64,
    /// Correlation time T of the errors (s); 0: white.
    pub noise_time_constant_s: f64,
}

impl SensorNoise {
    /// Whether every level is zero.
    pub fn is_off(&self) -> bool {
        self.position_noise_m == 0.0
            && self.heading_noise_deg == 0.0
            && self.yaw_rate_noise_degps == 0.0
    }

    /// Checks the ranges; the message names the `[sensors]` key at fault.
    pub fn validate(&self) -> Result<(), String> {
        for (name, v) in [
            ("sensors.position_noise_m", self.position_noise_m),
            ("sensors.heading_noise_deg", self.heading_noise_deg),
            ("sensors.yaw_rate_noise_degps", self.yaw_rate_noise_degps),
            ("sensors.noise_time_constant_s", self.noise_time_constant_s),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(format!("{name} = {v}: must be finite and >= 0"));
            }
        }
        Ok(())
    }
}

/// One first-order Gauss–Markov error.
#[derive(Debug, Clone)]
struct Process {
    sigma: f64,
    x: f64,
}

/// The noise generator of one run.
#[derive(Debug, Clone)]
pub struct SensorNoiseGen {
    cfg: SensorNoise,
    rng: SplitMix64,
    spare: Option<f64>,
    /// north, east (m), heading (rad), yaw rate (rad/s)
    p: [Process; 4],
    last_us: Option<u64>,
}

impl SensorNoiseGen {
    /// A generator for `cfg` seeded from the run seed `seed`.
    pub fn new(cfg: SensorNoise, seed: u64) -> Self {
        let sig = [
            cfg.position_noise_m,
            cfg.position_noise_m,
            cfg.heading_noise_deg.to_radians(),
            cfg.yaw_rate_noise_degps.to_radians(),
        ];
        let mut g = SensorNoiseGen {
            cfg,
            rng: SplitMix64::substream(seed, STREAM_SENSOR_NOISE),
            spare: None,
            p: sig.map(|sigma| Process { sigma, x: 0.0 }),
            last_us: None,
        };
        for k in 0..4 {
            g.p[k].x = g.p[k].sigma * g.normal();
        }
        g
    }

    /// A standard normal draw (Box–Muller, both values used).
    fn normal(&mut self) -> f64 {
        if let Some(z) = self.spare.take() {
            return z;
        }
        // u1 in (0, 1] so that the logarithm is finite
        let u1 = 1.0 - self.rng.next_f64();
        let u2 = self.rng.next_f64();
        let r = (-2.0 * u1.ln()).sqrt();
        let (s, c) = (2.0 * std::f64::consts::PI * u2).sin_cos();
        self.spare = Some(r * s);
        r * c
    }

    /// Moves the errors on to the time `now_us` and returns them: north, east (m), heading
    /// (rad), yaw rate (rad/s).
    pub fn errors_at(&mut self, now_us: u64) -> [f64; 4] {
        let dt = self.last_us.map_or(0.0, |l| now_us.saturating_sub(l) as f64 * 1e-6);
        self.last_us = Some(now_us);
        if dt > 0.0 {
            let t = self.cfg.noise_time_constant_s;
            let a = if t > 0.0 { (-dt / t).exp() } else { 0.0 };
            let b = (1.0 - a * a).sqrt();
            for k in 0..4 {
                let n = self.normal();
                self.p[k].x = a * self.p[k].x + self.p[k].sigma * b * n;
            }
        }
        core::array::from_fn(|k| self.p[k].x)
    }

    /// Adds the errors at the sample's time to a sensor sample (heading wrapped to (−π, π]).
    pub fn apply(&mut self, s: &mut protocol::SensorSample) {
        let [n, e, h, r] = self.errors_at(s.tick_us);
        s.north_m = (f64::from(s.north_m) + n) as f32;
        s.east_m = (f64::from(s.east_m) + e) as f32;
        s.heading_rad = crate::results::metrics::wrap_pi(f64::from(s.heading_rad) + h) as f32;
        if let Some(y) = s.yaw_rate_radps.as_mut() {
            *y = (f64::from(*y) + r) as f32;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn stats(x: &[f64]) -> (f64, f64, f64) {
        let n = x.len() as f64;
        let m = x.iter().sum::<f64>() / n;
        let v = x.iter().map(|a| (a - m).powi(2)).sum::<f64>() / n;
        let c1 = x.windows(2).map(|w| (w[0] - m) * (w[1] - m)).sum::<f64>() / (n - 1.0);
        (m, v.sqrt(), c1 / v)
    }

    /// Standard deviation σ and lag-one autocorrelation exp(−Δt/T) of the generated errors
    /// against the model (analytic), over 200,000 samples at 0.1 s: the standard error of the
    /// estimated σ is then about σ/√(2 N_eff), N_eff = N (1 − ρ)/(1 + ρ), under 1 % here.
    #[test]
    fn gauss_markov_errors_have_the_stated_sigma_and_correlation() {
        let cfg = SensorNoise {
            position_noise_m: 0.05,
            heading_noise_deg: 0.1,
            yaw_rate_noise_degps: 0.02,
            noise_time_constant_s: 2.0,
        };
        let mut g = SensorNoiseGen::new(cfg, 7);
        let n = 200_000;
        let mut rec: [Vec<f64>; 4] = Default::default();
        for k in 0..n {
            let e = g.errors_at(k as u64 * 100_000);
            for q in 0..4 {
                rec[q].push(e[q]);
            }
        }
        let rho = (-0.1f64 / 2.0).exp();
        let sig = [0.05, 0.05, 0.1f64.to_radians(), 0.02f64.to_radians()];
        for q in 0..4 {
            let (m, s, r1) = stats(&rec[q]);
            eprintln!(
                "error {q}: mean {m:.3e} σ {s:.4e} (model {:.4e}) ρ1 {r1:.4} ({rho:.4})",
                sig[q]
            );
            assert!((s - sig[q]).abs() < 0.03 * sig[q], "{q}: σ {s} vs {}", sig[q]);
            assert!((r1 - rho).abs() < 0.01, "{q}: ρ1 {r1} vs {rho}");
            assert!(m.abs() < 0.05 * sig[q], "{q}: mean {m}");
        }
        // north and east independent
        let (_, sn, _) = stats(&rec[0]);
        let (_, se, _) = stats(&rec[1]);
        let c = rec[0].iter().zip(&rec[1]).map(|(a, b)| a * b).sum::<f64>() / n as f64;
        assert!((c / (sn * se)).abs() < 0.03, "north-east correlation {}", c / (sn * se));
    }

    /// White noise (T = 0): no correlation from sample to sample.
    #[test]
    fn zero_time_constant_is_white() {
        let cfg = SensorNoise { heading_noise_deg: 0.05, ..SensorNoise::default() };
        let mut g = SensorNoiseGen::new(cfg, 3);
        let rec: Vec<f64> = (0..100_000).map(|k| g.errors_at(k * 100_000)[2]).collect();
        let (_, s, r1) = stats(&rec);
        assert!((s - 0.05f64.to_radians()).abs() < 0.02 * 0.05f64.to_radians());
        assert!(r1.abs() < 0.02, "{r1}");
    }

    #[test]
    fn same_seed_same_noise_other_seed_other_noise() {
        let cfg = SensorNoise { position_noise_m: 0.1, ..SensorNoise::default() };
        let run = |seed| {
            let mut g = SensorNoiseGen::new(cfg, seed);
            (0..100).map(|k| g.errors_at(k * 100_000)[0]).collect::<Vec<_>>()
        };
        assert_eq!(run(1), run(1));
        assert_ne!(run(1), run(2));
    }

    /// Every random process of a run draws from its own substream of the seed.
    #[test]
    fn seed_substreams_are_distinct() {
        let mut v = [
            crate::engine::run::STREAM_SENSOR,
            crate::engine::run::STREAM_COMMAND,
            crate::dp::setup::STREAM_GUSTS,
            STREAM_SENSOR_NOISE,
        ];
        v.sort_unstable();
        assert!(v.windows(2).all(|w| w[0] != w[1]), "{v:?}");
    }

    #[test]
    fn bad_levels_are_refused_by_name() {
        let e = SensorNoise { heading_noise_deg: -1.0, ..SensorNoise::default() }.validate();
        assert!(e.unwrap_err().contains("sensors.heading_noise_deg"));
        let e =
            SensorNoise { noise_time_constant_s: f64::NAN, ..SensorNoise::default() }.validate();
        assert!(e.unwrap_err().contains("sensors.noise_time_constant_s"));
        assert!(SensorNoise::default().validate().is_ok() && SensorNoise::default().is_off());
    }
}
