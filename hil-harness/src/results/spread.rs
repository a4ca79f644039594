//! The spread of a statistic over the seeds of a case: mean, standard deviation and the
//! most-probable maximum, whether two cases differ by more than that spread, and the verdicts
//! on the paper's claims built on it ([`Verdict`]).
//!
//! **Most-probable maximum (MPM).** Each seed's maximum over its record is one draw of the
//! record's extreme; extremes of long records follow a Gumbel law,
//! `F(x) = exp(−exp(−(x − μ)/β))`, whose mode — the most probable maximum — is μ. The law is
//! fitted by the method of moments to the N per-seed maxima: `β = s √6 / π`, `μ = m − γ β`
//! (`m`, `s` the mean and the sample standard deviation, γ Euler's constant), so
//! `MPM = m − γ √6 / π · s ≈ m − 0.450 s`. It is the MPM of a record as long as one run's
//! statistics window (3 h for standby). At least two seeds are needed (one has no spread).

/// Euler's constant γ.
const EULER_GAMMA: f64 = 0.577_215_664_901_532_9;

/// Mean, sample standard deviation and Gumbel MPM of `values` (see the module doc).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Spread {
    /// Values taken.
    pub n: usize,
    /// Their mean.
    pub mean: f64,
    /// Their sample standard deviation (N − 1 in the denominator); NaN for one value.
    pub std: f64,
    /// The Gumbel most-probable maximum; NaN for fewer than two values.
    pub mpm: f64,
}

impl Spread {
    /// The spread of `values`; every field NaN when there are none or one is not finite
    /// (a diverged seed has no statistics: the case then has none either).
    pub fn of(values: &[f64]) -> Spread {
        let n = values.len();
        let nan = Spread { n, mean: f64::NAN, std: f64::NAN, mpm: f64::NAN };
        if n == 0 || values.iter().any(|v| !v.is_finite()) {
            return nan;
        }
        let mean = values.iter().sum::<f64>() / n as f64;
        if n < 2 {
            return Spread { mean, ..nan };
        }
        let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
        let std = var.sqrt();
        let beta = std * 6f64.sqrt() / std::f64::consts::PI;
        Spread { n, mean, std, mpm: mean - EULER_GAMMA * beta }
    }

    /// The standard error of the mean (s / √N).
    pub fn standard_error(&self) -> f64 {
        self.std / (self.n as f64).sqrt()
    }
}

/// Whether the means of `a` and `b` differ significantly: by more than twice the standard error
/// of their difference, `√(s_a²/N_a + s_b²/N_b)` (about a 95 % two-sided level for a normal
/// mean). `None` when either has fewer than two values: a single seed cannot tell.
pub fn differs(a: &Spread, b: &Spread) -> Option<bool> {
    if a.n < 2 || b.n < 2 || !a.std.is_finite() || !b.std.is_finite() {
        return None;
    }
    let se = a.standard_error().hypot(b.standard_error());
    Some((a.mean - b.mean).abs() > 2.0 * se)
}

/// What the spread over the seeds says of a claim of the paper's.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// The runs bear it out beyond their spread.
    Agrees,
    /// The runs contradict it beyond their spread.
    Differs,
    /// The spread cannot tell (or a case diverged or has one seed).
    NotResolved,
}

impl Verdict {
    /// Its word in a report.
    pub fn word(self) -> &'static str {
        match self {
            Verdict::Agrees => "agrees",
            Verdict::Differs => "differs",
            Verdict::NotResolved => "not resolved",
        }
    }
}

/// "The mean of `a` is larger than that of `b`", by [`differs`].
pub fn greater(a: &Spread, b: &Spread) -> Verdict {
    match differs(a, b) {
        Some(true) if a.mean > b.mean => Verdict::Agrees,
        Some(true) => Verdict::Differs,
        _ => Verdict::NotResolved,
    }
}

/// "One realisation is about `p`": the paper's single run, whose value `p` is one draw of the
/// quantity whose spread over our seeds is `sp`, agrees when `p` lies within the mean ± twice
/// the sample standard deviation (about 95 % of single realisations, for a normal spread), and
/// differs otherwise.
pub fn about(sp: &Spread, p: f64) -> Verdict {
    if !(sp.mean.is_finite() && sp.std.is_finite()) {
        Verdict::NotResolved
    } else if (sp.mean - p).abs() <= 2.0 * sp.std {
        Verdict::Agrees
    } else {
        Verdict::Differs
    }
}

/// "One realisation is below `limit`": agrees when the mean + 2 standard deviations is below
/// it, differs when the mean − 2 standard deviations is above it, else not resolved.
pub fn below(sp: &Spread, limit: f64) -> Verdict {
    if !(sp.mean.is_finite() && sp.std.is_finite()) {
        Verdict::NotResolved
    } else if sp.mean + 2.0 * sp.std < limit {
        Verdict::Agrees
    } else if sp.mean - 2.0 * sp.std > limit {
        Verdict::Differs
    } else {
        Verdict::NotResolved
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::rng::SplitMix64;

    #[test]
    fn verdicts_follow_the_spread() {
        let s = |v: &[f64]| Spread::of(v);
        let (low, high) = (s(&[1.0, 1.1, 0.9, 1.0, 1.0]), s(&[2.0, 2.1, 1.9, 2.0, 2.0]));
        assert_eq!(greater(&high, &low), Verdict::Agrees);
        assert_eq!(greater(&low, &high), Verdict::Differs);
        let wide = s(&[0.0, 2.0, 4.0, 1.0, 3.0]);
        assert_eq!(greater(&wide, &low), Verdict::NotResolved);
        assert_eq!(greater(&s(&[3.0]), &low), Verdict::NotResolved, "one seed cannot tell");
        // sd of `low` is 0.0707: 1.14 is within 2 sd of the mean 1.0, 1.15 is not.
        assert_eq!(about(&low, 1.14), Verdict::Agrees);
        assert_eq!(about(&low, 1.15), Verdict::Differs);
        assert_eq!(below(&low, 1.2), Verdict::Agrees);
        assert_eq!(below(&low, 0.8), Verdict::Differs);
        assert_eq!(below(&low, 1.1), Verdict::NotResolved);
        assert_eq!(about(&s(&[f64::NAN, 1.0]), 1.0), Verdict::NotResolved, "a diverged seed");
    }

    #[test]
    fn mean_std_of_known_values() {
        let s = Spread::of(&[1.0, 2.0, 3.0, 4.0]);
        assert_eq!(s.mean, 2.5);
        assert!((s.std - (5.0f64 / 3.0).sqrt()).abs() < 1e-15);
        assert!(
            (s.mpm - (2.5 - EULER_GAMMA * s.std * 6f64.sqrt() / std::f64::consts::PI)).abs()
                < 1e-15
        );
        let one = Spread::of(&[7.0]);
        assert_eq!(one.mean, 7.0);
        assert!(one.std.is_nan() && one.mpm.is_nan());
        assert!(Spread::of(&[1.0, f64::NAN]).mean.is_nan());
        assert!(Spread::of(&[]).mean.is_nan());
    }

    /// The exact mode of the largest of `n` Rayleigh peaks of unit σ: where the density of the
    /// maximum, `n F^(n−1) f`, is stationary, `(n − 1) x² e^(−x²/2) = (x² − 1) F(x)` with
    /// `F = 1 − e^(−x²/2)` (bisection; the asymptotic closed form is `√(2 ln n)`).
    fn rayleigh_max_mode(n: f64) -> f64 {
        let g = |x: f64| {
            let e = (-x * x / 2.0).exp();
            (n - 1.0) * x * x * e - (x * x - 1.0) * (1.0 - e)
        };
        let (mut lo, mut hi) = (1.5, 10.0);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if g(mid) > 0.0 { lo = mid } else { hi = mid }
        }
        0.5 * (lo + hi)
    }

    /// Synthetic records of 1000 Rayleigh peaks (σ = 1, the peaks of a narrow-band Gaussian
    /// record): the Gumbel MPM of 400 records' maxima against the closed form. The maximum of
    /// Rayleigh peaks converges to the Gumbel law slowly, so the moment fit is biased by about
    /// 1 % at 1000 peaks; with the sampling error of 400 records (s/√400 ≈ 0.4 % of the mean)
    /// the test allows 3 % from the exact mode, and the same of √(2 ln n).
    #[test]
    fn the_mpm_of_rayleigh_records_is_the_closed_form() {
        let peaks = 1000;
        let mut rng = SplitMix64::new(7);
        let maxima: Vec<f64> = (0..400)
            .map(|_| {
                (0..peaks).map(|_| (-2.0 * (1.0 - rng.next_f64()).ln()).sqrt()).fold(0.0, f64::max)
            })
            .collect();
        let s = Spread::of(&maxima);
        let exact = rayleigh_max_mode(peaks as f64);
        let asymptotic = (2.0 * (peaks as f64).ln()).sqrt();
        assert!((s.mpm - exact).abs() / exact < 0.03, "MPM {} against the exact {exact}", s.mpm);
        assert!((s.mpm - asymptotic).abs() / asymptotic < 0.03, "{} against {asymptotic}", s.mpm);
    }

    #[test]
    fn differences_within_the_spread_are_not_significant() {
        let a = Spread::of(&[0.408, 0.390, 0.420, 0.401]);
        let b = Spread::of(&[0.400, 0.415, 0.385, 0.405]);
        assert_eq!(differs(&a, &b), Some(false));
        let c = Spread::of(&[0.50, 0.51, 0.49, 0.50]);
        assert_eq!(differs(&a, &c), Some(true));
        assert_eq!(differs(&a, &Spread::of(&[0.4])), None);
    }
}
