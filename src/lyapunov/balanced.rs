//! Moving known terms and solutions into and out of the balanced, normalized coordinates of
//! the Bartels–Stewart solvers.
//!
//! With `A = 2^α D_l Â D_l⁻¹` and `B = 2^α D_r B̂ D_r⁻¹` (`D = diag(2^{e_i})`, [`balance`],
//! `2^α` the power of two normalizing the largest entry of the balanced matrices), the
//! equation `A X + X B + C = 0` becomes `Â Z + Z B̂ + Ĉ = 0` with
//!
//! $$ \hat C_{ij} = C_{ij}\, 2^{\,o_{ij} - E}, \qquad X_{ij} = Z_{ij}\, 2^{\,E - α - o_{ij}}, $$
//!
//! where `o_ij = −e^l_i + σ e^r_j` (`σ = −1` for Lyapunov, `B = Aᵀ`, `D_r = D_l⁻¹`; `σ = +1`
//! for Sylvester) and `E = max_ij (⌊log₂|C_ij|⌋ + o_ij)` puts the largest entry of `Ĉ` in
//! `[1, 2)`. Every factor is a power of two, so both moves are exact unless an entry
//! underflows; an overflow on the way out is reported by the caller's checked store.
//!
//! [`balance`]: crate::linalg::balance::balance

use crate::linalg::balance::{exponent, ldexp};

/// Offset `o_ij` of entry `(i, j)`.
#[inline(always)]
fn offset(el: &[i32], er: &[i32], sigma: i32, i: usize, j: usize) -> i32 {
    sigma * er[j] - el[i]
}

/// `w` (`m×n` column-major) ← `Ĉ`; returns `E`, or `None` if `w` is zero.
pub(super) fn into_balanced(
    w: &mut [f64],
    m: usize,
    n: usize,
    el: &[i32],
    er: &[i32],
    sigma: i32,
) -> Option<i32> {
    let mut emax: Option<i32> = None;
    for j in 0..n {
        for i in 0..m {
            if let Some(k) = exponent(w[i + m * j]) {
                let k = k + offset(el, er, sigma, i, j);
                emax = Some(emax.map_or(k, |e| e.max(k)));
            }
        }
    }
    let e = emax?;
    for j in 0..n {
        for i in 0..m {
            let v = &mut w[i + m * j];
            *v = ldexp(*v, offset(el, er, sigma, i, j) - e);
        }
    }
    Some(e)
}

/// `w` (`m×n`) ← `X` from `Z`, with `k = E − α`.
pub(super) fn out_of_balanced(
    w: &mut [f64],
    m: usize,
    n: usize,
    el: &[i32],
    er: &[i32],
    sigma: i32,
    k: i32,
) {
    for j in 0..n {
        for i in 0..m {
            let v = &mut w[i + m * j];
            *v = ldexp(*v, k - offset(el, er, sigma, i, j));
        }
    }
}
