//! Power spectral densities of a run's records by Welch's method: the record cut into segments
//! overlapping by half, each with its mean removed and a Hann window applied, their
//! periodograms averaged. One-sided, per rad/s, scaled so that the density integrates to the
//! variance of the record (Parseval), the convention of a wave spectrum `S(ω)` (m²·s/rad).

/// Why a spectrum could not be estimated.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SpectrumError {
    /// Too few samples for one segment.
    #[error("{what}: {n} samples, a spectrum needs at least {min}")]
    TooShort {
        /// The record.
        what: String,
        /// Its samples.
        n: usize,
        /// The fewest taken.
        min: usize,
    },
    /// The sample interval is not finite and > 0, or a value is not finite.
    #[error("{what}: {why}")]
    Bad {
        /// The record.
        what: String,
        /// What is wrong.
        why: String,
    },
}

/// The fewest samples of a segment.
pub const MIN_SEGMENT: usize = 16;

/// An estimated spectrum: frequencies (rad/s) and densities (unit² · s/rad) from 0 to the
/// Nyquist frequency, in steps of 2π / (segment length × dt).
#[derive(Debug, Clone, PartialEq)]
pub struct Spectrum {
    /// Frequencies (rad/s).
    pub omega: Vec<f64>,
    /// One-sided densities at `omega`.
    pub density: Vec<f64>,
    /// Segments averaged.
    pub segments: usize,
}

impl Spectrum {
    /// ∫ S dω over the estimate (rectangle rule on its grid): the record's variance, less what
    /// the window's leakage spreads.
    pub fn variance(&self) -> f64 {
        let dw = self.omega.get(1).copied().unwrap_or(0.0);
        self.density.iter().sum::<f64>() * dw
    }
}

/// In-place radix-2 FFT of (re, im) of a power-of-two length.
fn fft(re: &mut [f64], im: &mut [f64]) {
    let n = re.len();
    let mut j = 0;
    for i in 1..n {
        let mut bit = n >> 1;
        while j & bit != 0 {
            j ^= bit;
            bit >>= 1;
        }
        j |= bit;
        if i < j {
            re.swap(i, j);
            im.swap(i, j);
        }
    }
    let mut len = 2;
    while len <= n {
        let ang = -std::f64::consts::TAU / len as f64;
        for start in (0..n).step_by(len) {
            for k in 0..len / 2 {
                let (s, c) = (ang * k as f64).sin_cos();
                let (a, b) = (start + k, start + k + len / 2);
                let (xr, xi) = (re[b] * c - im[b] * s, re[b] * s + im[b] * c);
                re[b] = re[a] - xr;
                im[b] = im[a] - xi;
                re[a] += xr;
                im[a] += xi;
            }
        }
        len <<= 1;
    }
}

/// Welch's estimate of the spectrum of `x`, sampled every `dt_s`, with segments of about
/// `segment_s` seconds (rounded to a power of two of samples, at most the record).
pub fn welch(what: &str, x: &[f64], dt_s: f64, segment_s: f64) -> Result<Spectrum, SpectrumError> {
    let bad = |why: String| SpectrumError::Bad { what: what.to_string(), why };
    if !(dt_s.is_finite() && dt_s > 0.0) {
        return Err(bad(format!("sample interval {dt_s} s: must be finite and > 0")));
    }
    if let Some(k) = x.iter().position(|v| !v.is_finite()) {
        return Err(bad(format!("sample {k} is {}", x[k])));
    }
    if x.len() < MIN_SEGMENT {
        return Err(SpectrumError::TooShort {
            what: what.to_string(),
            n: x.len(),
            min: MIN_SEGMENT,
        });
    }
    let wanted = ((segment_s / dt_s).max(MIN_SEGMENT as f64) as usize).next_power_of_two();
    let mut n = wanted;
    while n > x.len() {
        n /= 2;
    }
    let window: Vec<f64> =
        (0..n).map(|k| 0.5 - 0.5 * (std::f64::consts::TAU * k as f64 / n as f64).cos()).collect();
    let w2: f64 = window.iter().map(|w| w * w).sum();
    let mut acc = vec![0.0; n / 2 + 1];
    let mut segments = 0;
    let (mut re, mut im) = (vec![0.0; n], vec![0.0; n]);
    let mut start = 0;
    while start + n <= x.len() {
        let seg = &x[start..start + n];
        let mean = seg.iter().sum::<f64>() / n as f64;
        for k in 0..n {
            re[k] = (seg[k] - mean) * window[k];
            im[k] = 0.0;
        }
        fft(&mut re, &mut im);
        for (k, a) in acc.iter_mut().enumerate() {
            *a += re[k] * re[k] + im[k] * im[k];
        }
        segments += 1;
        start += n / 2;
    }
    // |X_k|² dt / Σw² is the two-sided density per Hz; doubled for one side (but at 0 and at
    // the Nyquist frequency, which have no mirror), and over 2π for per rad/s.
    let scale = dt_s / (w2 * segments as f64 * std::f64::consts::TAU);
    let density = acc
        .iter()
        .enumerate()
        .map(|(k, a)| a * scale * if k == 0 || k == n / 2 { 1.0 } else { 2.0 })
        .collect();
    let dw = std::f64::consts::TAU / (n as f64 * dt_s);
    let omega = (0..=n / 2).map(|k| k as f64 * dw).collect();
    Ok(Spectrum { omega, density, segments })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A sinusoid of amplitude A has the power A²/2 (Parseval), all of it at its frequency.
    #[test]
    fn a_sinusoid_has_its_power_at_its_frequency() {
        let (a, w0, dt) = (2.0, 0.8, 0.5);
        let x: Vec<f64> = (0..20_000).map(|k| a * (w0 * k as f64 * dt + 0.3).sin()).collect();
        let s = welch("sine", &x, dt, 512.0).unwrap();
        let power = s.variance();
        assert!((power - a * a / 2.0).abs() < 0.01 * a * a / 2.0, "power {power}");
        let peak =
            (0..s.density.len()).max_by(|&i, &j| s.density[i].total_cmp(&s.density[j])).unwrap();
        let dw = s.omega[1];
        assert!((s.omega[peak] - w0).abs() <= dw, "peak at {} rad/s", s.omega[peak]);
        // within three bins of the line: the Hann window's main lobe holds it all
        let near: f64 = s
            .omega
            .iter()
            .zip(&s.density)
            .filter(|(w, _)| (**w - w0).abs() < 3.0 * dw)
            .map(|(_, d)| d * dw)
            .sum();
        assert!(near > 0.99 * power, "{near} of {power} near the line");
        assert!(s.segments > 30);
    }

    /// White noise of variance σ² sampled every dt has the flat one-sided density σ² dt / π
    /// per rad/s from 0 to the Nyquist frequency π / dt.
    #[test]
    fn white_noise_is_flat_at_its_level() {
        let dt = 0.25;
        // uniform on (−½, ½) by a xorshift generator: variance 1/12
        let mut state: u64 = 0x2545_f491_4f6c_dd1d;
        let x: Vec<f64> = (0..200_000)
            .map(|_| {
                state ^= state << 13;
                state ^= state >> 7;
                state ^= state << 17;
                (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
            })
            .collect();
        let s = welch("noise", &x, dt, 64.0).unwrap();
        let level = (1.0 / 12.0) * dt / std::f64::consts::PI;
        let inner = &s.density[2..s.density.len() - 2];
        let mean = inner.iter().sum::<f64>() / inner.len() as f64;
        assert!((mean - level).abs() < 0.01 * level, "mean density {mean}, expected {level}");
        // each bin averages some 780 segments: within ±15 % of the level
        for (k, d) in inner.iter().enumerate() {
            assert!((d / level - 1.0).abs() < 0.15, "bin {k}: {d} against {level}");
        }
    }

    #[test]
    fn bad_records_are_refused_by_name() {
        assert!(matches!(welch("x", &[1.0; 8], 1.0, 64.0), Err(SpectrumError::TooShort { .. })));
        let e = welch("heave", &[0.0, f64::NAN].repeat(20), 1.0, 8.0).unwrap_err();
        assert_eq!(e.to_string(), "heave: sample 1 is NaN");
        assert!(welch("x", &[0.0; 64], 0.0, 8.0).is_err());
    }
}
