//! Cheap positivity checks of a covariance, on entry to and after every step.
//!
//! A symmetric positive semidefinite `K` has non-negative variances and correlations within
//! ±1. Each step checks both necessary conditions in `O(n²)`,
//!
//! $$ K_{ii} \ge -\varepsilon\, d, \qquad K_{ij}^2 \le (K_{ii}^+ + \varepsilon d)(K_{jj}^+ + \varepsilon d), \qquad d = \max_i K_{ii}, $$
//!
//! with `ε` at round-off level ([`SLACK`]). They are not sufficient (an indefinite matrix can
//! pass every 2×2 test), but they catch the way a time-stepping scheme leaves the cone: a
//! variance or a 2×2 minor going negative. A full eigenvalue test of the initial covariance is
//! done once by [`propagate`](crate::covariance::propagate).

use crate::error::{Error, Result};
use faer::MatRef;

/// Round-off allowance `ε` of the checks, relative to the largest variance.
pub(crate) const SLACK: f64 = 1e-12;

/// The first violation of the two necessary conditions: `(violation, row, col, excess)`.
/// `k` is read from its lower triangle (the steppers' workspaces are exactly symmetric).
pub(crate) fn first_violation(k: MatRef<'_, f64>) -> Option<(&'static str, usize, usize, f64)> {
    let n = k.nrows();
    let mut d = 0.0f64;
    for i in 0..n {
        d = d.max(k[(i, i)]);
    }
    if d == 0.0 {
        // All variances zero or negative: any negative one is a violation of any size.
        for i in 0..n {
            if k[(i, i)] < 0.0 {
                return Some(("negative variance", i, i, f64::INFINITY));
            }
        }
        for j in 0..n {
            for i in j + 1..n {
                if k[(i, j)] != 0.0 {
                    return Some(("correlation beyond ±1", i, j, f64::INFINITY));
                }
            }
        }
        return None;
    }
    let tol = SLACK * d;
    for i in 0..n {
        if k[(i, i)] < -tol {
            return Some(("negative variance", i, i, -k[(i, i)] / d));
        }
    }
    for j in 0..n {
        let kjj = k[(j, j)].max(0.0) + tol;
        for i in j + 1..n {
            let kij = k[(i, j)];
            let bound = (k[(i, i)].max(0.0) + tol) * kjj;
            if kij * kij > bound {
                return Some(("correlation beyond ±1", i, j, (kij * kij - bound) / (d * d)));
            }
        }
    }
    None
}

/// Validates a covariance handed to a step: symmetric to round-off (as the driver checks
/// `K(0)`), and the two positivity conditions.
pub(crate) fn check_input(what: &'static str, k: MatRef<'_, f64>) -> Result<()> {
    crate::check::symmetric(what, k)?;
    match first_violation(k) {
        Some((violation, row, col, excess)) => Err(Error::NotCovariance {
            what,
            violation,
            row,
            col,
            excess,
        }),
        None => Ok(()),
    }
}

/// Checks a step's result; a violation is [`Error::LostPositivity`] naming the step.
pub(crate) fn check_output(scheme: &'static str, t: f64, h: f64, k: MatRef<'_, f64>) -> Result<()> {
    match first_violation(k) {
        Some((violation, row, col, excess)) => Err(Error::LostPositivity {
            scheme,
            t,
            h,
            violation,
            row,
            col,
            excess,
        }),
        None => Ok(()),
    }
}
