//! The split of a run's horizontal offset into its low-frequency (slow drift) and
//! wave-frequency parts.
//!
//! The filter: a second-order Butterworth low-pass at [`LF_CUTOFF_HZ`] (bilinear transform with
//! the cut-off pre-warped), run forward and then backward over the record (zero phase, so the
//! low-frequency part is not delayed against the total; the magnitude response is the
//! Butterworth's squared, `1 / (1 + (f/f_c)⁴)`). Each pass starts in the filter's steady state
//! for the record's first (last) value, so a record that starts off zero has no start-up
//! transient. The cut-off, a 25 s period, lies between the wave periods of every preset
//! (Tp 5–10 s: the response is 0.025 at 0.1 Hz, 0.0026 at 0.2 Hz) and the slow motions of a
//! station-keeping vessel (periods of a minute and more: 0.975 at 1/63 s).
//!
//! The north and east errors are filtered separately; the low-frequency offset is the distance
//! of the filtered point from the reference, the wave-frequency offset that of the rest.

/// Cut-off of the low-pass (Hz): a 25 s period.
pub const LF_CUTOFF_HZ: f64 = 0.04;

/// A biquad's coefficients (a0 = 1).
#[derive(Debug, Clone, Copy)]
struct Biquad {
    b: [f64; 3],
    a: [f64; 2],
}

impl Biquad {
    /// The second-order Butterworth low-pass at `fc_hz` for samples `dt_s` apart.
    fn butterworth(fc_hz: f64, dt_s: f64) -> Biquad {
        let k = (std::f64::consts::PI * fc_hz * dt_s).tan();
        let s2 = std::f64::consts::SQRT_2;
        let norm = 1.0 / (1.0 + s2 * k + k * k);
        let b0 = k * k * norm;
        Biquad {
            b: [b0, 2.0 * b0, b0],
            a: [2.0 * (k * k - 1.0) * norm, (1.0 - s2 * k + k * k) * norm],
        }
    }

    /// `x` filtered in place (direct form II transposed), from the steady state of `x[0]`.
    fn run(&self, x: &mut [f64]) {
        let Some(&x0) = x.first() else { return };
        let [b0, b1, b2] = self.b;
        let [a1, a2] = self.a;
        // The state a constant input x0 leaves (the DC gain is 1).
        let mut z2 = (b2 - a2) * x0;
        let mut z1 = (b1 - a1) * x0 + z2;
        for v in x.iter_mut() {
            let xi = *v;
            let y = b0 * xi + z1;
            z1 = b1 * xi - a1 * y + z2;
            z2 = b2 * xi - a2 * y;
            *v = y;
        }
    }
}

/// `x` low-passed at `fc_hz` forward and backward (zero phase), `dt_s` apart. The record is
/// extended at each end by its odd reflection (`2 x₀ − x_k`, which continues its level and
/// slope) for three time constants of the filter, `3 / f_c`, and the passes start in the
/// steady state of the extension's first value: the ends then carry no start-up transient of
/// their own (the `odd` padding of SciPy's `filtfilt`).
pub fn zero_phase_low_pass(x: &[f64], fc_hz: f64, dt_s: f64) -> Vec<f64> {
    let n = x.len();
    if n == 0 {
        return Vec::new();
    }
    let pad = ((3.0 / (fc_hz * dt_s)).ceil() as usize).min(n - 1);
    let (first, last) = (x[0], x[n - 1]);
    let mut y: Vec<f64> = Vec::with_capacity(n + 2 * pad);
    y.extend((1..=pad).rev().map(|k| 2.0 * first - x[k]));
    y.extend_from_slice(x);
    y.extend((1..=pad).map(|k| 2.0 * last - x[n - 1 - k]));
    let f = Biquad::butterworth(fc_hz, dt_s);
    f.run(&mut y);
    y.reverse();
    f.run(&mut y);
    y.reverse();
    y.drain(..pad);
    y.truncate(n);
    y
}

/// The largest and RMS low- and wave-frequency offsets (m); NaN for an empty record.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OffsetSplit {
    /// Largest low-frequency offset.
    pub max_lf_m: f64,
    /// RMS low-frequency offset.
    pub rms_lf_m: f64,
    /// Largest wave-frequency offset.
    pub max_wf_m: f64,
    /// RMS wave-frequency offset.
    pub rms_wf_m: f64,
}

/// The split of the horizontal errors `error_ne` (north, east from the reference, m), sampled
/// `dt_s` apart, at [`LF_CUTOFF_HZ`].
pub fn split_offset(error_ne: &[[f64; 2]], dt_s: f64) -> OffsetSplit {
    if error_ne.is_empty() || dt_s.is_nan() || dt_s <= 0.0 {
        let nan = f64::NAN;
        return OffsetSplit { max_lf_m: nan, rms_lf_m: nan, max_wf_m: nan, rms_wf_m: nan };
    }
    let col = |k: usize| -> Vec<f64> { error_ne.iter().map(|e| e[k]).collect() };
    let (north, east) = (col(0), col(1));
    let lf_n = zero_phase_low_pass(&north, LF_CUTOFF_HZ, dt_s);
    let lf_e = zero_phase_low_pass(&east, LF_CUTOFF_HZ, dt_s);
    let (mut max_lf, mut sq_lf, mut max_wf, mut sq_wf) = (0.0f64, 0.0, 0.0f64, 0.0);
    for i in 0..north.len() {
        let lf = lf_n[i].hypot(lf_e[i]);
        let wf = (north[i] - lf_n[i]).hypot(east[i] - lf_e[i]);
        max_lf = max_lf.max(lf);
        max_wf = max_wf.max(wf);
        sq_lf += lf * lf;
        sq_wf += wf * wf;
    }
    let n = north.len() as f64;
    OffsetSplit {
        max_lf_m: max_lf,
        rms_lf_m: (sq_lf / n).sqrt(),
        max_wf_m: max_wf,
        rms_wf_m: (sq_wf / n).sqrt(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::TAU;

    /// A two-tone record: a 200 s slow motion of 2 m and an 8 s wave motion of 0.5 m. The
    /// filter's response (module doc) passes the slow tone to 5e-4 m and leaks 0.5 × 0.0104 =
    /// 5.2e-3 m of the wave tone; away from the record's ends the split must recover each tone to
    /// within the sum of those, 0.006 m, which the test rounds to 0.01 m.
    #[test]
    fn the_split_separates_a_two_tone_signal() {
        let dt = 0.1;
        let n = 36_000;
        let slow = |t: f64| 2.0 * (TAU * t / 200.0).sin();
        let wave = |t: f64| 0.5 * (TAU * t / 8.0).sin();
        let x: Vec<f64> = (0..n).map(|i| slow(i as f64 * dt) + wave(i as f64 * dt)).collect();
        let lf = zero_phase_low_pass(&x, LF_CUTOFF_HZ, dt);
        let mut worst_lf = 0.0f64;
        let mut worst_wf = 0.0f64;
        for i in 3000..n - 3000 {
            let t = i as f64 * dt;
            worst_lf = worst_lf.max((lf[i] - slow(t)).abs());
            worst_wf = worst_wf.max((x[i] - lf[i] - wave(t)).abs());
        }
        assert!(worst_lf < 0.01, "low-frequency part off by {worst_lf} m");
        assert!(worst_wf < 0.01, "wave-frequency part off by {worst_wf} m");
        // The bounds hold with the slow tone undelayed: a delay of 1 s would be 0.063 m.
        // A constant passes unchanged, ends included, to the rounding of the recursion.
        let c = zero_phase_low_pass(&[3.0; 5000], LF_CUTOFF_HZ, dt);
        let worst = c.iter().map(|v| (v - 3.0).abs()).fold(0.0, f64::max);
        assert!(worst < 1e-9, "a constant comes out off by {worst}");
    }

    #[test]
    fn the_offsets_of_a_split_are_the_tones_amplitudes() {
        let dt = 0.1;
        let e: Vec<[f64; 2]> = (0..36_000)
            .map(|i| {
                let t = i as f64 * dt;
                [2.0 * (TAU * t / 200.0).sin(), 0.5 * (TAU * t / 8.0).sin()]
            })
            .collect();
        let s = split_offset(&e, dt);
        assert!((s.max_lf_m - 2.0).abs() < 0.01, "{s:?}");
        assert!((s.max_wf_m - 0.5).abs() < 0.01, "{s:?}");
        assert!((s.rms_lf_m - 2.0 / 2f64.sqrt()).abs() < 0.01, "{s:?}");
        assert!(split_offset(&[], dt).max_lf_m.is_nan());
    }
}
