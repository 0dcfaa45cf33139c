//! Algebraic Lyapunov and Sylvester equations, in one sign convention.
//!
//! Every solver of this module puts the known term on the left, as it appears in the
//! covariance equations (the stationary covariance of `x' = A x + B w` is
//! `lyap(A, B W Bᵀ)`):
//!
//! - [`Lyapunov`] (for a factored `A`, reused for many right-hand sides; the covariance
//!   steppers call it with a new `A` at every step) and [`lyap`] (allocating convenience)
//!   solve $$ A X + X A^\mathsf T + Q = 0 ; $$
//! - [`Sylvester`] and [`sylvester`] solve $$ A X + X B + C = 0 $$ with `A` `m×m`, `B` `n×n`.
//!
//! **Compared with SciPy.** `scipy.linalg.solve_continuous_lyapunov(a, q)` solves
//! `A X + X Aᴴ = Q` and `scipy.linalg.solve_sylvester(a, b, q)` solves `A X + X B = Q`, both
//! with the known term on the right. So `lyap(a, q)` equals
//! `solve_continuous_lyapunov(a, −q)` and `sylvester(a, b, c)` equals
//! `solve_sylvester(a, b, −c)` (MATLAB's `lyap(A, Q)` uses the same form as this module).
//!
//! The files follow the equations: `continuous` (`Lyapunov`, `lyap`, the direct and
//! Bartels–Stewart paths), `sylvester` (`Sylvester`, `sylvester`), `triangular` (the
//! quasi-triangular inner solves), `direct` (the small-`n` linear system), `stein` (the
//! θ-method's equation in Stein form); this file holds what they share: the singularity test
//! and its diagnosis.
//!
//! # Methods
//! *Bartels–Stewart*: with the real Schur forms `A = Qₐ Tₐ Qₐᵀ`, `B = Q_b T_b Q_bᵀ`
//! ([`RealSchur`]) the equation becomes `Tₐ Y + Y T_b + Qₐᵀ C Q_b = 0`, which is solved block
//! by block (1×1 and 2×2 diagonal blocks, so at most 4×4 systems); then `X = Qₐ Y Q_bᵀ`. The
//! Lyapunov version exploits the symmetry of `Y` (only one triangle is solved, with a
//! symmetric rank-2 update) and returns an exactly symmetric `X` for a symmetric `Q`.
//!
//! *Direct* (small Lyapunov equations): the symmetric part of the equation is a dense
//! linear system in the `n(n+1)/2` entries of the upper triangle of `X` (21 at `n = 6`), the
//! skew-symmetric part one in `n(n−1)/2` entries; both are solved by LU with partial pivoting on
//! workspace allocated once. For `n ≤` [`DIRECT_AUTO_MAX`] this is faster than the Schur
//! decomposition; [`LyapunovMethod`] overrides the choice.
//!
//! Matrices up to 16×16 are multiplied by the crate's own loops, larger ones by faer's
//! kernel with `Par::Seq`. Nothing allocates after construction.
//!
//! # Balancing and scaling
//! Before the Schur path, `A` (and `B`) are balanced by a diagonal similarity of powers of two
//! (the scaling step of LAPACK's `gebal`) and normalized by one power of two:
//! `A = 2^α D Â D⁻¹`. The known term is moved into the same coordinates and normalized,
//! `Ĉ = 2^{−E} D⁻¹ C D⁻¹` (Sylvester: `D_A⁻¹ C D_B`), and the solution moved back,
//! `X = 2^{E−α} D Ẑ D` (Sylvester: `D_A Ẑ D_B⁻¹`). All of it is exact, costs `O(n²)` per
//! solve, and makes the solvers accurate on badly scaled equations (`D` spanning many
//! decades) and for entries anywhere between `1e−300` and `1e300`. The direct path solves
//! the original equation (partial pivoting on its Kronecker system copes with the grading);
//! its diagnosis balances. [`Lyapunov::solve_with_info`] returns a condition estimate of the
//! balanced equation and a reliability flag ([`LyapunovInfo`]).
//!
//! # Uniqueness
//! The solution is unique iff no eigenvalue `λ` of `A` and `μ` of `B` (of `Aᵀ` for Lyapunov)
//! satisfy `λ + μ = 0`. The solvers report [`Error::SingularEquation`] with the offending pair
//! (in the user's units) when `|λ + μ| ≤` [`SINGULAR_RTOL`]` · (‖Â‖_F + ‖B̂‖_F)` for the
//! eigenvalues of the balanced, normalized matrices: the test is invariant under scaling and
//! diagonal similarity. For the direct path the eigenvalues are only computed when an LU pivot
//! falls below `1e−10` of the largest matrix entry.
//!
//! # Errors
//! [`Error::DimensionMismatch`] for wrong shapes, [`Error::NonFinite`] for NaN or infinite
//! input (or a solution that overflows), [`Error::NoConvergence`] if the Schur iteration
//! fails, [`Error::SingularEquation`] as above, [`Error::InvalidModel`] if `solve` is called
//! without a successful `factor`, [`Error::OutOfRange`] for a direct method requested above
//! its size limit.

mod balanced;
mod continuous;
mod direct;
pub(crate) mod stein;
mod sylvester;
mod triangular;

use crate::error::{Error, Result};
use crate::linalg::RealSchur;
use crate::linalg::balance::{balance, ldexp, max_exponent, scale_all};
use crate::linalg::small::{norm2, pythag};
use faer::MatRef;

pub use continuous::{Lyapunov, LyapunovInfo, LyapunovMethod, RELIABLE_ERROR, lyap};
pub use sylvester::{Sylvester, sylvester};

/// Relative tolerance of the singularity test: the equation is reported singular when some
/// eigenvalue pair of the balanced, normalized matrices has
/// `|λ + μ| ≤ SINGULAR_RTOL · (‖Â‖_F + ‖B̂‖_F)`.
pub const SINGULAR_RTOL: f64 = 1e3 * f64::EPSILON;

/// Largest `n` for which [`LyapunovMethod::Auto`] uses the direct method.
///
/// Measured crossover (`cargo bench --bench lyapunov -- lyap_method`, factor + solve, one
/// shared 2-core machine): direct / Bartels–Stewart = 0.12 / 0.32 µs at `n = 2`,
/// 2.8 / 6.0 µs at 6, 5.8 / 14 µs at 8, 17 / 13 µs at 10, 29 / 20 µs at 12.
pub const DIRECT_AUTO_MAX: usize = 8;

/// Largest `n` for which the direct method may be requested.
pub const DIRECT_MAX: usize = 12;

/// An LU pivot below this fraction of the largest entry triggers the eigenvalue test in the
/// direct path (a hint of near-singularity; the decision is the eigenvalue test).
const DIRECT_PIVOT_TRIGGER: f64 = 1e-10;

/// Smallest `|λᵢ + μⱼ|` over two spectra; returns the pair and its modulus.
fn closest_pair(wra: &[f64], wia: &[f64], wrb: &[f64], wib: &[f64]) -> ((f64, f64, f64, f64), f64) {
    let mut best = ((0.0, 0.0, 0.0, 0.0), f64::INFINITY);
    for (&ar, &ai) in wra.iter().zip(wia) {
        for (&br, &bi) in wrb.iter().zip(wib) {
            let d = pythag(ar + br, ai + bi);
            if d < best.1 {
                best = ((ar, ai, br, bi), d);
            }
        }
    }
    best
}

/// The singularity test shared by every solver. `a` and `b` are the spectra of the balanced,
/// normalized matrices (so `norms`, their Frobenius norms, make the test invariant under
/// diagonal similarity and scaling); the reported eigenvalues are scaled back by `2^shift`
/// to the user's units.
fn check_pairs(
    what: &'static str,
    a: (&[f64], &[f64]),
    b: (&[f64], &[f64]),
    norms: f64,
    force: bool,
    shift: i32,
) -> Result<()> {
    let ((lambda_re, lambda_im, mu_re, mu_im), d) = closest_pair(a.0, a.1, b.0, b.1);
    if force || d <= SINGULAR_RTOL * norms {
        return Err(Error::SingularEquation {
            what,
            lambda_re: ldexp(lambda_re, shift),
            lambda_im: ldexp(lambda_im, shift),
            mu_re: ldexp(mu_re, shift),
            mu_im: ldexp(mu_im, shift),
        });
    }
    Ok(())
}

fn frobenius(a: &[f64]) -> f64 {
    norm2(a)
}

/// Balances the square matrix in `t` (`n×n`, exponents into `e`) and normalizes its largest
/// entry to `[1, 2)`; returns the normalizing exponent `α` (`t ← 2^{−α} D⁻¹ A D`).
fn balance_normalize(t: &mut [f64], n: usize, e: &mut [i32]) -> (bool, i32) {
    let balanced = balance(t, n, e);
    let alpha = max_exponent(t).unwrap_or(0);
    scale_all(t, -alpha);
    (balanced, alpha)
}

/// Direct path: the LU met a tiny pivot; decide with the eigenvalues of the balanced `A`
/// whether the equation is singular by the common criterion (or unconditionally if the
/// pivot vanished).
fn diagnose(
    what: &'static str,
    schur: Option<&mut RealSchur>,
    e: &mut [i32],
    a: MatRef<'_, f64>,
    force: bool,
) -> Result<()> {
    let Some(schur) = schur else {
        return Ok(());
    };
    let n = a.nrows();
    schur.load(a)?;
    let (_, alpha) = balance_normalize(schur.t_mut(), n, e);
    let norm_a = frobenius(schur.t_slice());
    schur.compute_loaded(false)?;
    let (wr, wi) = (schur.wr_slice(), schur.wi_slice());
    check_pairs(what, (wr, wi), (wr, wi), 2.0 * norm_a, force, alpha)
}

fn frobenius_of(a: MatRef<'_, f64>) -> f64 {
    let mut s = 0.0f64;
    for j in 0..a.ncols() {
        for i in 0..a.nrows() {
            s = pythag(s, a[(i, j)]);
        }
    }
    s
}
