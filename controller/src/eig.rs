//! Eigenvalues of the configuration check's small matrices, written out for fixed sizes so that
//! the check has no panic path on the firmware (nalgebra's `SymmetricEigen`, `Cholesky` and
//! `Schur` work on dynamically sized views whose shape assertions and `unwrap`s the compiler
//! cannot remove, so the firmware linked `core::panicking` through them).
//!
//! Every access is to a fixed-size array with a constant index or through `get`; a failure to
//! converge gives NaN, which the callers treat as a refusal or report as it is. Only the check
//! (accept or refuse, and the reported [`crate::DesignReport`]) uses these; nothing here feeds
//! the controller's step.

/// A symmetric 3×3 matrix, read from the lower triangle of `a` (as nalgebra's
/// `symmetric_eigenvalues` reads it).
#[derive(Clone, Copy)]
struct Sym3 {
    d: [f64; 3],
    /// (1,0), (2,0), (2,1).
    o10: f64,
    o20: f64,
    o21: f64,
}

/// One Jacobi rotation annihilating the off-diagonal `apq`, with `arp`, `arq` the other row's
/// entries in columns p and q. The classic Rutishauser formulation (Golub & Van Loan 8.5.2).
#[inline(always)]
fn rotate(app: &mut f64, aqq: &mut f64, apq: &mut f64, arp: &mut f64, arq: &mut f64) {
    if *apq == 0.0 {
        return;
    }
    let theta = (*aqq - *app) / (2.0 * *apq);
    let t = if libm::fabs(theta) > 1e150 {
        0.5 / theta
    } else {
        let t = 1.0 / (libm::fabs(theta) + libm::sqrt(theta * theta + 1.0));
        if theta < 0.0 { -t } else { t }
    };
    let c = 1.0 / libm::sqrt(t * t + 1.0);
    let s = t * c;
    *app -= t * *apq;
    *aqq += t * *apq;
    *apq = 0.0;
    let (rp, rq) = (*arp, *arq);
    *arp = c * rp - s * rq;
    *arq = s * rp + c * rq;
}

/// The eigenvalues of the symmetric matrix whose lower triangle is that of `a`, ascending
/// (cyclic Jacobi to full precision; NaN for a non-finite input or no convergence in 64 sweeps).
pub fn sym3_eigenvalues(a: &[[f64; 3]; 3]) -> [f64; 3] {
    let [r0, r1, r2] = a;
    let mut m = Sym3 { d: [r0[0], r1[1], r2[2]], o10: r1[0], o20: r2[0], o21: r2[1] };
    if !(m.d.iter().all(|x| x.is_finite())
        && m.o10.is_finite()
        && m.o20.is_finite()
        && m.o21.is_finite())
    {
        return [f64::NAN; 3];
    }
    let mut converged = false;
    for _ in 0..64 {
        let off = m.o10 * m.o10 + m.o20 * m.o20 + m.o21 * m.o21;
        let diag = m.d[0] * m.d[0] + m.d[1] * m.d[1] + m.d[2] * m.d[2];
        if off == 0.0 || off <= (f64::EPSILON * f64::EPSILON) * 1e-4 * diag {
            converged = true;
            break;
        }
        let [d0, d1, d2] = &mut m.d;
        // (p, q, r) = (0, 1, 2), (0, 2, 1), (1, 2, 0).
        rotate(d0, d1, &mut m.o10, &mut m.o20, &mut m.o21);
        rotate(d0, d2, &mut m.o20, &mut m.o10, &mut m.o21);
        rotate(d1, d2, &mut m.o21, &mut m.o10, &mut m.o20);
    }
    if !converged {
        return [f64::NAN; 3];
    }
    let mut d = m.d;
    // Three-element sort, ascending.
    if d[0] > d[1] {
        d.swap(0, 1);
    }
    if d[1] > d[2] {
        d.swap(1, 2);
    }
    if d[0] > d[1] {
        d.swap(0, 1);
    }
    d
}

/// The lower-triangular Cholesky factor L of the symmetric matrix whose lower triangle is that
/// of `a` (A = L Lᵀ), or `None` when A is not positive definite (a pivot ≤ 0 or not finite), as
/// nalgebra's `cholesky`.
pub fn cholesky3(a: &[[f64; 3]; 3]) -> Option<[[f64; 3]; 3]> {
    let [r0, r1, r2] = a;
    let sqrt_pos = |x: f64| if x > 0.0 && x.is_finite() { Some(libm::sqrt(x)) } else { None };
    let l00 = sqrt_pos(r0[0])?;
    let l10 = r1[0] / l00;
    let l20 = r2[0] / l00;
    let l11 = sqrt_pos(r1[1] - l10 * l10)?;
    let l21 = (r2[1] - l20 * l10) / l11;
    let l22 = sqrt_pos(r2[2] - l20 * l20 - l21 * l21)?;
    Some([[l00, 0.0, 0.0], [l10, l11, 0.0], [l20, l21, l22]])
}

/// A 4×4 matrix, row-major, with checked access (an out-of-range index reads NaN and writes
/// nothing: the algorithms below never go out of range, but the compiler need not prove it).
struct M4([[f64; 4]; 4]);

impl M4 {
    #[inline(always)]
    fn g(&self, i: usize, j: usize) -> f64 {
        self.0.get(i).and_then(|r| r.get(j)).copied().unwrap_or(f64::NAN)
    }
    #[inline(always)]
    fn s(&mut self, i: usize, j: usize, v: f64) {
        if let Some(x) = self.0.get_mut(i).and_then(|r| r.get_mut(j)) {
            *x = v;
        }
    }
    #[inline(always)]
    fn sub(&mut self, i: usize, j: usize, v: f64) {
        let x = self.g(i, j);
        self.s(i, j, x - v);
    }
}

fn sign(a: f64, b: f64) -> f64 {
    if b >= 0.0 { libm::fabs(a) } else { -libm::fabs(a) }
}

/// The largest eigenvalue magnitude (spectral radius) of the real 4×4 matrix `a` (rows):
/// reduction to upper Hessenberg form by stabilised elementary similarity transformations, then
/// the shifted QR algorithm (Francis double shift) on it, as EISPACK's `elmhes` and `hqr`
/// (Numerical Recipes, 3rd ed., §11.6–11.7). NaN for a non-finite input or when an eigenvalue
/// does not converge in 60 iterations.
pub fn spectral_radius4(a: &[[f64; 4]; 4]) -> f64 {
    if !a.iter().flatten().all(|x| x.is_finite()) {
        return f64::NAN;
    }
    let mut a = M4(*a);
    elmhes(&mut a);
    hqr(&mut a)
}

const N: usize = 4;

/// `elmhes`: reduces `a` to upper Hessenberg form in place (zeros below the subdiagonal).
fn elmhes(a: &mut M4) {
    for m in 1..N - 1 {
        let mut x = 0.0;
        let mut i = m;
        for j in m..N {
            if libm::fabs(a.g(j, m - 1)) > libm::fabs(x) {
                x = a.g(j, m - 1);
                i = j;
            }
        }
        if i != m {
            for j in m - 1..N {
                let (p, q) = (a.g(i, j), a.g(m, j));
                a.s(i, j, q);
                a.s(m, j, p);
            }
            for j in 0..N {
                let (p, q) = (a.g(j, i), a.g(j, m));
                a.s(j, i, q);
                a.s(j, m, p);
            }
        }
        if x != 0.0 {
            for i in m + 1..N {
                let mut y = a.g(i, m - 1);
                if y != 0.0 {
                    y /= x;
                    a.s(i, m - 1, y);
                    for j in m..N {
                        let v = y * a.g(m, j);
                        a.sub(i, j, v);
                    }
                    for j in 0..N {
                        let v = y * a.g(j, i);
                        a.sub(j, m, -v);
                    }
                }
            }
        }
    }
    // Below the subdiagonal elmhes left its multipliers: the Hessenberg form has zeros there.
    for i in 2..N {
        for j in 0..i - 1 {
            a.s(i, j, 0.0);
        }
    }
}

/// `hqr`: the spectral radius of the upper Hessenberg matrix `a` (destroyed) from its
/// eigenvalues, deflating one or two roots at a time. NaN when one does not converge in 60
/// iterations.
fn hqr(a: &mut M4) -> f64 {
    let mut radius = 0.0f64;
    let mut note = |re: f64, im: f64| {
        let r = libm::hypot(re, im);
        radius = if r.is_nan() || radius.is_nan() { f64::NAN } else { radius.max(r) };
    };
    let mut anorm = 0.0;
    for i in 0..N {
        for j in i.saturating_sub(1)..N {
            anorm += libm::fabs(a.g(i, j));
        }
    }
    let mut nn = N as isize - 1;
    let mut t = 0.0;
    while nn >= 0 {
        let mut its = 0;
        loop {
            let n = nn as usize;
            let l = small_subdiagonal(a, n, anorm);
            let mut x = a.g(n, n);
            if l == n {
                // One root found.
                note(x + t, 0.0);
                nn -= 1;
                break;
            }
            let mut y = a.g(n - 1, n - 1);
            let mut w = a.g(n, n - 1) * a.g(n - 1, n);
            if l + 1 == n {
                // Two roots found.
                let p = 0.5 * (y - x);
                let q = p * p + w;
                let mut z = libm::sqrt(libm::fabs(q));
                x += t;
                if q >= 0.0 {
                    z = p + sign(z, p);
                    let r1 = x + z;
                    let r2 = if z != 0.0 { x - w / z } else { r1 };
                    note(r1, 0.0);
                    note(r2, 0.0);
                } else {
                    note(x + p, z);
                }
                nn -= 2;
                break;
            }
            // No roots found yet: continue the iteration.
            if its == 60 {
                return f64::NAN;
            }
            if its == 10 || its == 20 {
                // Exceptional shift.
                t += x;
                for i in 0..=n {
                    a.sub(i, i, x);
                }
                let s = libm::fabs(a.g(n, n - 1)) + libm::fabs(a.g(n - 1, n - 2));
                x = 0.75 * s;
                y = x;
                w = -0.4375 * s * s;
            }
            its += 1;
            let (m, p, q, r) = francis_shift(a, l, n, x, y, w);
            double_qr_step(a, l, m, n, p, q, r);
        }
    }
    radius
}

/// The start `l` of the active block ending at row `n`: the last row above which the
/// subdiagonal element is negligible (set to zero), or 0.
fn small_subdiagonal(a: &mut M4, n: usize, anorm: f64) -> usize {
    let mut l = n;
    while l > 0 {
        let mut s = libm::fabs(a.g(l - 1, l - 1)) + libm::fabs(a.g(l, l));
        if s == 0.0 {
            s = anorm;
        }
        if libm::fabs(a.g(l, l - 1)) <= f64::EPSILON * s {
            a.s(l, l - 1, 0.0);
            break;
        }
        l -= 1;
    }
    l
}

/// Forms the double shift of `x`, `y`, `w` and looks for two consecutive small subdiagonal
/// elements in rows `l..=n`: the row `m` the QR step starts at and its first Householder
/// vector (p, q, r), scaled.
fn francis_shift(a: &M4, l: usize, n: usize, x: f64, y: f64, w: f64) -> (usize, f64, f64, f64) {
    let eps = f64::EPSILON;
    let mut m = n - 2;
    loop {
        let z = a.g(m, m);
        let mut r = x - z;
        let s0 = y - z;
        let mut p = (r * s0 - w) / a.g(m + 1, m) + a.g(m, m + 1);
        let mut q = a.g(m + 1, m + 1) - z - r - s0;
        r = a.g(m + 2, m + 1);
        let s = libm::fabs(p) + libm::fabs(q) + libm::fabs(r);
        p /= s;
        q /= s;
        r /= s;
        if m == l {
            return (m, p, q, r);
        }
        let u = libm::fabs(a.g(m, m - 1)) * (libm::fabs(q) + libm::fabs(r));
        let v = libm::fabs(p)
            * (libm::fabs(a.g(m - 1, m - 1)) + libm::fabs(z) + libm::fabs(a.g(m + 1, m + 1)));
        if u <= eps * v {
            return (m, p, q, r);
        }
        m -= 1;
    }
}

/// The double QR step on rows `l..=n` and columns `m..=n`, from the Householder vector
/// (p, q, r) of [`francis_shift`].
fn double_qr_step(a: &mut M4, l: usize, m: usize, n: usize, p: f64, q: f64, r: f64) {
    let (mut p, mut q, mut r) = (p, q, r);
    let mut x = 0.0;
    for i in m..n - 1 {
        a.s(i + 2, i, 0.0);
        if i != m {
            a.s(i + 2, i - 1, 0.0);
        }
    }
    for k in m..n {
        if k != m {
            p = a.g(k, k - 1);
            q = a.g(k + 1, k - 1);
            r = if k + 1 != n { a.g(k + 2, k - 1) } else { 0.0 };
            x = libm::fabs(p) + libm::fabs(q) + libm::fabs(r);
            if x != 0.0 {
                p /= x;
                q /= x;
                r /= x;
            }
        }
        let s = sign(libm::sqrt(p * p + q * q + r * r), p);
        if s != 0.0 {
            if k == m {
                if l != m {
                    let v = a.g(k, k - 1);
                    a.s(k, k - 1, -v);
                }
            } else {
                a.s(k, k - 1, -s * x);
            }
            p += s;
            x = p / s;
            let y = q / s;
            let z = r / s;
            q /= p;
            r /= p;
            for j in k..=n {
                p = a.g(k, j) + q * a.g(k + 1, j);
                if k + 1 != n {
                    p += r * a.g(k + 2, j);
                    a.sub(k + 2, j, p * z);
                }
                a.sub(k + 1, j, p * y);
                a.sub(k, j, p * x);
            }
            let mmin = if n < k + 3 { n } else { k + 3 };
            for i in l..=mmin {
                p = x * a.g(i, k) + y * a.g(i, k + 1);
                if k + 1 != n {
                    p += z * a.g(i, k + 2);
                    a.sub(i, k + 2, p * r);
                }
                a.sub(i, k + 1, p * q);
                a.sub(i, k, p);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix3, Matrix4};

    /// A small deterministic generator (xorshift64*), so the test needs no dependency.
    struct Rng(u64);
    impl Rng {
        fn next(&mut self) -> f64 {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            let v = self.0.wrapping_mul(0x2545_F491_4F6C_DD1D);
            (v >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        }
    }

    #[test]
    fn symmetric_eigenvalues_agree_with_nalgebra() {
        let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
        for case in 0..20_000 {
            let scale = libm::pow(10.0, (rng.next() * 12.0).round());
            let off = if case % 3 == 0 { 1e-6 } else { 1.0 };
            let (d0, d1, d2) = (rng.next(), rng.next(), rng.next());
            let (o10, o20, o21) = (rng.next() * off, rng.next() * off, rng.next() * off);
            let a = [[d0, o10, o20], [o10, d1, o21], [o20, o21, d2]].map(|r| r.map(|x| x * scale));
            let ours = sym3_eigenvalues(&a);
            let m = Matrix3::from_fn(|i, j| a[i][j]);
            let mut theirs: [f64; 3] = m.symmetric_eigenvalues().into();
            theirs.sort_by(f64::total_cmp);
            let norm = m.norm();
            for (o, t) in ours.iter().zip(theirs.iter()) {
                assert!((o - t).abs() <= 1e-13 * norm, "{a:?}: {ours:?} vs {theirs:?}");
            }
        }
    }

    #[test]
    fn cholesky_agrees_with_nalgebra() {
        let mut rng = Rng(7);
        for _ in 0..5_000 {
            let b = Matrix3::from_fn(|_, _| rng.next());
            let mut a = b * b.transpose();
            if rng.next() < -0.5 {
                a[(2, 2)] = -a[(2, 2)];
            }
            let arr = [
                [a[(0, 0)], a[(0, 1)], a[(0, 2)]],
                [a[(1, 0)], a[(1, 1)], a[(1, 2)]],
                [a[(2, 0)], a[(2, 1)], a[(2, 2)]],
            ];
            match (cholesky3(&arr), a.cholesky()) {
                (Some(l), Some(c)) => {
                    let cl = c.l();
                    for i in 0..3 {
                        for j in 0..3 {
                            assert!((l[i][j] - cl[(i, j)]).abs() <= 1e-12 * (1.0 + cl.norm()));
                        }
                    }
                }
                (None, None) => {}
                (x, y) => panic!("{a}: {x:?} vs {:?}", y.map(|c| c.l())),
            }
        }
    }

    #[test]
    fn spectral_radius_agrees_with_nalgebra() {
        let mut rng = Rng(12345);
        for case in 0..20_000 {
            let mut a = [[0.0; 4]; 4];
            for row in a.iter_mut() {
                for x in row.iter_mut() {
                    *x = rng.next() * if case % 4 == 0 { 1e-3 } else { 1.0 };
                }
            }
            if case % 5 == 0 {
                // Near the identity: clustered eigenvalues, as the sampled-data loop at small h.
                for (i, row) in a.iter_mut().enumerate() {
                    for x in row.iter_mut() {
                        *x *= 1e-4;
                    }
                    row[i] += 1.0;
                }
            }
            let m = Matrix4::from_fn(|i, j| a[i][j]);
            let theirs =
                m.complex_eigenvalues().iter().map(|z| libm::hypot(z.re, z.im)).fold(0.0, f64::max);
            let ours = spectral_radius4(&a);
            assert!((ours - theirs).abs() <= 1e-9 * (1.0 + theirs), "{m}: {ours} vs {theirs}");
        }
        // Exact cases: a rotation (|z| = 1 twice) and a Jordan-like block.
        let c = 0.6;
        let s = 0.8;
        let rot = [[c, -s, 0.0, 0.0], [s, c, 0.0, 0.0], [0.0, 0.0, 0.5, 1.0], [0.0, 0.0, 0.0, 0.5]];
        assert!((spectral_radius4(&rot) - 1.0).abs() < 1e-14);
        assert!(spectral_radius4(&[[f64::NAN; 4]; 4]).is_nan());
        assert_eq!(spectral_radius4(&[[0.0; 4]; 4]), 0.0);
    }
}
