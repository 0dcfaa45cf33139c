//! Exact scalings by powers of two: diagonal similarity balancing (the scaling step of
//! LAPACK's `gebal`) and the range-safe `x · 2^k` the balanced solvers use to move data in
//! and out of their balanced, normalized coordinates.
//!
//! Balancing finds `D = diag(2^{e_i})` such that `Â = D⁻¹ A D` has rows and columns of
//! comparable norm. Since every factor is a power of two, `Â` is computed exactly (barring
//! underflow to subnormals), and undoing the scaling on a solution is exact too.

/// Radix of the scaling (a power of two, so the scaling is exact).
const RADIX: f64 = 2.0;
/// A scaling step is kept only if it reduces `‖col‖ + ‖row‖` below this fraction.
const FACTOR: f64 = 0.95;
/// Sweep cap (LAPACK iterates until no change; the cap only guards against cycling).
const MAX_SWEEPS: usize = 200;
/// Scale factors stay within `2^{±MAX_EXP}` so that scaled entries stay representable.
const MAX_EXP: i32 = 400;

/// `2^k` for `k ∈ [−1022, 1023]` (exact).
#[inline(always)]
fn pow2i(k: i32) -> f64 {
    f64::from_bits(((1023 + k) as u64) << 52)
}

/// `x · 2^k` without spurious intermediate overflow or underflow (exact unless the result
/// is subnormal, underflows or overflows).
#[inline]
pub(crate) fn ldexp(x: f64, k: i32) -> f64 {
    if (-1022..=1023).contains(&k) {
        return x * pow2i(k);
    }
    let mut x = x;
    let mut k = k;
    while k > 1023 {
        x *= pow2i(1023);
        k -= 1023;
        if x.is_infinite() || x == 0.0 {
            return x;
        }
    }
    while k < -1022 {
        x *= pow2i(-1022);
        k += 1022;
        if x == 0.0 {
            return x;
        }
    }
    x * pow2i(k)
}

/// `⌊log₂ |x|⌋` for a finite non-zero `x` (subnormals report `−1023`, which is close enough
/// for choosing a scale); `None` for zero.
#[inline]
pub(crate) fn exponent(x: f64) -> Option<i32> {
    if x == 0.0 {
        return None;
    }
    let field = ((x.to_bits() >> 52) & 0x7ff) as i32;
    Some(field - 1023)
}

/// Largest [`exponent`] over a slice (`None` if every entry is zero).
#[inline]
pub(crate) fn max_exponent(a: &[f64]) -> Option<i32> {
    let m = a.iter().fold(0.0f64, |s, v| s.max(v.abs()));
    exponent(m)
}

/// 2-norm of row `i` of the column-major `n×n` `a` (plain sum of squares when it is safely
/// in range, a rescaled sum otherwise).
#[inline]
fn row_norm(a: &[f64], n: usize, i: usize) -> f64 {
    let mut ss = 0.0f64;
    for j in 0..n {
        let v = a[i + n * j];
        ss += v * v;
    }
    if ss > 1e-290 && ss < 1e290 {
        return ss.sqrt();
    }
    let mut big = 0.0f64;
    for j in 0..n {
        big = big.max(a[i + n * j].abs());
    }
    if big == 0.0 || !big.is_finite() {
        return big;
    }
    let mut ss = 0.0f64;
    for j in 0..n {
        let v = a[i + n * j] / big;
        ss += v * v;
    }
    big * ss.sqrt()
}

/// Balances the column-major `n×n` matrix `a` in place: on return `a` holds `D⁻¹ A D` with
/// `D = diag(2^{e_i})`, the exponents in `e`. Returns whether any `e_i ≠ 0`.
///
/// The algorithm is LAPACK `dgebal`'s scaling loop (2-norms of the row and the column of
/// every index, the diagonal included; steps by the radix 2; a step is kept if it reduces
/// their sum by 5 %), without the permutation step.
pub(crate) fn balance(a: &mut [f64], n: usize, e: &mut [i32]) -> bool {
    let e = &mut e[..n];
    e.fill(0);
    if n < 2 {
        return false;
    }
    let mut any = false;
    for _ in 0..MAX_SWEEPS {
        let mut noconv = false;
        for i in 0..n {
            let c = crate::linalg::small::norm2(&a[n * i..n * (i + 1)]);
            let r = row_norm(a, n, i);
            if c == 0.0 || r == 0.0 || !c.is_finite() || !r.is_finite() {
                continue;
            }
            let s = c + r;
            let (mut c, mut r) = (c, r);
            let mut k = 0i32;
            let mut g = r / RADIX;
            while c < g && e[i] + k < MAX_EXP {
                k += 1;
                c *= RADIX;
                r /= RADIX;
                g /= RADIX;
            }
            g = c / RADIX;
            while g >= r && e[i] + k > -MAX_EXP {
                k -= 1;
                c /= RADIX;
                g /= RADIX;
                r *= RADIX;
            }
            if k == 0 || c + r >= FACTOR * s {
                continue;
            }
            // Â = D⁻¹ A D: row i by 2^{-k}, column i by 2^{k}.
            let (f, g) = (pow2i(k), pow2i(-k));
            for j in 0..n {
                a[i + n * j] *= g;
            }
            for v in &mut a[n * i..n * (i + 1)] {
                *v *= f;
            }
            e[i] += k;
            noconv = true;
            any = true;
        }
        if !noconv {
            break;
        }
    }
    any && e.iter().any(|&k| k != 0)
}

/// Eigenvalues `(re, im)` of the square `a` computed on its balanced, normalized form
/// (`2^{−α} D⁻¹ A D`, exact) and scaled back: eigenvalues that are tiny relative to `‖A‖`
/// keep their sign and most of their digits when `A` is graded (a companion matrix of a
/// polynomial with widely spread roots, say), where an unbalanced QR iteration returns
/// noise of size `ε‖A‖`. Errors are the Schur decomposition's, naming `what`.
pub(crate) fn balanced_eigenvalues(
    what: &'static str,
    a: faer::MatRef<'_, f64>,
) -> crate::error::Result<(Vec<f64>, Vec<f64>)> {
    let n = a.nrows();
    crate::check::shape(what, a, n, n)?;
    let mut schur = crate::linalg::RealSchur::new(n);
    schur.load_named(what, a)?;
    let mut e = vec![0i32; n];
    balance(schur.t_mut(), n, &mut e);
    let alpha = max_exponent(schur.t_slice()).unwrap_or(0);
    scale_all(schur.t_mut(), -alpha);
    schur.compute_loaded(false)?;
    let mut re = schur.wr_slice().to_vec();
    let mut im = schur.wi_slice().to_vec();
    scale_all(&mut re, alpha);
    scale_all(&mut im, alpha);
    Ok((re, im))
}

/// Multiplies every entry of `a` by `2^k` (exact up to underflow).
#[inline]
pub(crate) fn scale_all(a: &mut [f64], k: i32) {
    if k == 0 {
        return;
    }
    for v in a.iter_mut() {
        *v = ldexp(*v, k);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ldexp_and_exponent() {
        assert_eq!(ldexp(1.0, 1500), f64::INFINITY);
        assert_eq!(
            ldexp(1e300, -1500),
            1e300 * 2f64.powi(-1000) * 2f64.powi(-500)
        );
        assert_eq!(ldexp(3.0, 4), 48.0);
        assert_eq!(exponent(1.0), Some(0));
        assert_eq!(exponent(-3.0), Some(1));
        assert_eq!(exponent(0.0), None);
    }

    #[test]
    fn balance_is_an_exact_similarity() {
        // A = D Â D⁻¹ with D = diag(1, 2^20): the off-diagonal entries end within a factor
        // of 4 of each other, and Â = D⁻¹ A D holds exactly.
        let a0 = vec![-1.0, 2f64.powi(20), 2f64.powi(-20), -2.0];
        let mut a = a0.clone();
        let mut e = [0i32; 2];
        assert!(balance(&mut a, 2, &mut e));
        let ratio = a[1] / a[2];
        assert!((0.25..=4.0).contains(&ratio), "{a:?}");
        for j in 0..2 {
            for i in 0..2 {
                assert_eq!(a[i + 2 * j], ldexp(a0[i + 2 * j], e[j] - e[i]));
            }
        }
    }
}
