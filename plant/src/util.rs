//! Small numeric helpers.

/// Linear interpolation of `y(x)` at `x0`, `x` ascending; clamped at the ends.
pub fn interp1(x: &[f64], y: &[f64], x0: f64) -> f64 {
    let n = x.len().min(y.len());
    if n == 0 {
        return 0.0;
    }
    if x0 <= x[0] {
        return y[0];
    }
    if x0 >= x[n - 1] {
        return y[n - 1];
    }
    // binary search for the interval
    let mut lo = 0;
    let mut hi = n - 1;
    while hi - lo > 1 {
        let mid = (lo + hi) / 2;
        if x[mid] <= x0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let w = (x0 - x[lo]) / (x[hi] - x[lo]);
    y[lo] * (1.0 - w) + y[hi] * w
}

/// Coefficient of determination `R² = 1 − Σ(y − ŷ)² / Σ(y − ȳ)²`; 1 when y is constant and
/// matched exactly, −∞-like (large negative) when constant and not matched.
pub fn r_squared(y: &[f64], yhat: &[f64]) -> f64 {
    let n = y.len().min(yhat.len());
    if n == 0 {
        return 1.0;
    }
    let mean = y[..n].iter().sum::<f64>() / n as f64;
    let ss_tot: f64 = y[..n].iter().map(|v| (v - mean).powi(2)).sum();
    let ss_res: f64 = y[..n].iter().zip(&yhat[..n]).map(|(a, b)| (a - b).powi(2)).sum();
    if ss_tot == 0.0 {
        return if ss_res == 0.0 { 1.0 } else { f64::MIN };
    }
    1.0 - ss_res / ss_tot
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn interp_and_r2() {
        let x = [0.0, 1.0, 3.0];
        let y = [0.0, 2.0, 6.0];
        assert_eq!(interp1(&x, &y, 2.0), 4.0);
        assert_eq!(interp1(&x, &y, -1.0), 0.0);
        assert_eq!(interp1(&x, &y, 9.0), 6.0);
        assert_eq!(r_squared(&y, &y), 1.0);
        assert!(r_squared(&y, &[0.0, 0.0, 0.0]) < 0.0);
    }
}
