//! Input validation shared by every constructor (crate-internal).
//!
//! Each function returns the crate's typed [`Error`] naming the argument, so constructors read
//! as a list of checks and inner loops can stay infallible.

use crate::error::{Error, Result};
use faer::{ColRef, MatRef};

/// Relative tolerance used for symmetry checks of user-supplied matrices.
pub(crate) const SYMMETRY_RTOL: f64 = 1e-10;
/// Relative tolerance used for positive-semidefiniteness checks of user-supplied matrices.
pub(crate) const PSD_RTOL: f64 = 1e-10;

/// The most steps, grid points or panels any loop of the crate runs for one call (time grids,
/// speed-closure validation, quadrature panels, Monte Carlo steps): a larger count is a
/// mistyped argument, and would run for hours instead of returning.
pub(crate) const MAX_COUNT: usize = 1_000_000_000;

/// `count` if it is at most [`MAX_COUNT`].
pub(crate) fn count(what: &'static str, count: usize) -> Result<usize> {
    if count > MAX_COUNT {
        return Err(Error::OutOfRange {
            what,
            value: count as f64,
            min: 0.0,
            max: MAX_COUNT as f64,
        });
    }
    Ok(count)
}

/// `x` must be finite and `> 0`.
pub(crate) fn positive(what: &'static str, x: f64) -> Result<f64> {
    if x.is_finite() && x > 0.0 {
        Ok(x)
    } else {
        Err(Error::NonPositive { what, value: x })
    }
}

/// `x` must be finite and `>= 0`.
#[allow(dead_code)]
pub(crate) fn non_negative(what: &'static str, x: f64) -> Result<f64> {
    if x.is_finite() && x >= 0.0 {
        Ok(x)
    } else if x.is_nan() || x.is_infinite() {
        Err(Error::NonFinite {
            what,
            row: 0,
            col: 0,
            value: x,
        })
    } else {
        Err(Error::Negative { what, value: x })
    }
}

/// `x` must be finite.
#[allow(dead_code)]
pub(crate) fn finite(what: &'static str, x: f64) -> Result<f64> {
    if x.is_finite() {
        Ok(x)
    } else {
        Err(Error::NonFinite {
            what,
            row: 0,
            col: 0,
            value: x,
        })
    }
}

/// `m` must have shape `rows × cols`.
pub(crate) fn shape(
    what: &'static str,
    m: MatRef<'_, f64>,
    rows: usize,
    cols: usize,
) -> Result<()> {
    if m.nrows() == rows && m.ncols() == cols {
        Ok(())
    } else {
        Err(Error::DimensionMismatch {
            what,
            expected: (rows, cols),
            found: (m.nrows(), m.ncols()),
        })
    }
}

/// `v` must have length `len`.
pub(crate) fn len(what: &'static str, v: ColRef<'_, f64>, len: usize) -> Result<()> {
    if v.nrows() == len {
        Ok(())
    } else {
        Err(Error::DimensionMismatch {
            what,
            expected: (len, 1),
            found: (v.nrows(), 1),
        })
    }
}

/// Every entry of `m` must be finite.
pub(crate) fn finite_mat(what: &'static str, m: MatRef<'_, f64>) -> Result<()> {
    for j in 0..m.ncols() {
        for i in 0..m.nrows() {
            let value = m[(i, j)];
            if !value.is_finite() {
                return Err(Error::NonFinite {
                    what,
                    row: i,
                    col: j,
                    value,
                });
            }
        }
    }
    Ok(())
}

/// Every entry of `v` must be finite.
pub(crate) fn finite_col(what: &'static str, v: ColRef<'_, f64>) -> Result<()> {
    for i in 0..v.nrows() {
        let value = v[i];
        if !value.is_finite() {
            return Err(Error::NonFinite {
                what,
                row: i,
                col: 0,
                value,
            });
        }
    }
    Ok(())
}

/// Largest absolute entry.
pub(crate) fn max_abs(m: MatRef<'_, f64>) -> f64 {
    let mut s = 0.0f64;
    for j in 0..m.ncols() {
        for i in 0..m.nrows() {
            s = s.max(m[(i, j)].abs());
        }
    }
    s
}

/// The pair `(i, j)`, `i > j`, of a square `m` with the largest `|m_ij − m_ji|`, and that
/// difference (`(0, 0, 0)` for a symmetric matrix). Contiguous columns are read as slices.
pub(crate) fn worst_asymmetry(m: MatRef<'_, f64>) -> (usize, usize, f64) {
    let n = m.nrows();
    let mut worst = (0usize, 0usize, 0.0f64);
    if let Some(c) = m.try_as_col_major() {
        let col = |j: usize| c.col(j).as_slice();
        for j in 0..n {
            let cj = col(j);
            for i in (j + 1)..n {
                let d = (cj[i] - col(i)[j]).abs();
                if d > worst.2 {
                    worst = (i, j, d);
                }
            }
        }
        return worst;
    }
    for j in 0..n {
        for i in (j + 1)..n {
            let d = (m[(i, j)] - m[(j, i)]).abs();
            if d > worst.2 {
                worst = (i, j, d);
            }
        }
    }
    worst
}

/// `m` must be square, finite and symmetric to `SYMMETRY_RTOL` relative to its largest entry.
pub(crate) fn symmetric(what: &'static str, m: MatRef<'_, f64>) -> Result<()> {
    shape(what, m, m.nrows(), m.nrows())?;
    if m.ncols() != m.nrows() {
        return Err(Error::DimensionMismatch {
            what,
            expected: (m.nrows(), m.nrows()),
            found: (m.nrows(), m.ncols()),
        });
    }
    finite_mat(what, m)?;
    let scale = max_abs(m);
    let worst = worst_asymmetry(m);
    if worst.2 > SYMMETRY_RTOL * scale {
        return Err(Error::NotSymmetric {
            what,
            row: worst.0,
            col: worst.1,
            difference: worst.2,
        });
    }
    Ok(())
}

/// Smallest eigenvalue of a symmetric matrix (allocates; for validation, not for hot loops).
pub(crate) fn min_eigenvalue(m: MatRef<'_, f64>) -> Result<f64> {
    if m.nrows() == 0 {
        return Ok(0.0);
    }
    let evd = m
        .self_adjoint_eigen(faer::Side::Lower)
        .map_err(|_| Error::NoConvergence {
            what: "symmetric eigenvalue decomposition",
            iterations: 0,
            hint: "the matrix may contain extreme values; rescale it",
        })?;
    let s = evd.S();
    let mut lo = f64::INFINITY;
    for i in 0..s.dim() {
        lo = lo.min(s[i]);
    }
    Ok(lo)
}

/// `m` must be symmetric positive semidefinite (smallest eigenvalue `>= -PSD_RTOL * max|m|`).
pub(crate) fn psd(what: &'static str, m: MatRef<'_, f64>) -> Result<()> {
    symmetric(what, m)?;
    let lo = min_eigenvalue(m)?;
    if lo < -PSD_RTOL * max_abs(m) {
        return Err(Error::NotPositiveSemidefinite {
            what,
            min_eigenvalue: lo,
        });
    }
    Ok(())
}
