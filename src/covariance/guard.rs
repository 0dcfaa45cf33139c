//! Cheap positivity checks of a covariance, on entry to and after every step.
//!
//! A symmetric positive semidefinite `K` has non-negative variances and correlations within
//! ±1. Each step checks both necessary conditions in `O(n²)`,
//!
//! $$ K_{ii} \ge -\varepsilon\\, d, \qquad K_{ij}^2 \le (K_{ii}^+ + \varepsilon d)(K_{jj}^+ + \varepsilon d), \qquad d = \max_i K_{ii}, $$
//!
//! with `ε` at round-off level ([`SLACK`]). They are not sufficient (an indefinite matrix can
//! pass every 2×2 test), but they catch the way a time-stepping scheme leaves the cone: a
//! variance or a 2×2 minor going negative. A full eigenvalue test of the initial covariance is
//! done once by [`propagate`](crate::covariance::propagate). The entry checks are skipped only
//! for the stepper's own last result handed back unchanged, which passed the same conditions
//! after its step (`covariance::enter_step`).

use crate::check::{SYMMETRY_RTOL, worst_asymmetry};
use crate::error::{Error, Result};
use faer::{Mat, MatRef};

/// Round-off allowance `ε` of the checks, relative to the largest variance.
pub(crate) const SLACK: f64 = 1e-12;

/// The first violation of the two necessary conditions, with the round-off allowance
/// `slack` (relative to the largest variance; [`SLACK`] for one congruence):
/// `(violation, row, col, excess)`. `k` is an exactly symmetric workspace; its lower triangle
/// is read.
pub(crate) fn first_violation_with(
    k: &Mat<f64>,
    slack: f64,
) -> Option<(&'static str, usize, usize, f64)> {
    let n = k.nrows();
    let mut d = 0.0f64;
    for i in 0..n {
        d = d.max(k.col_as_slice(i)[i]);
    }
    if d == 0.0 {
        // No positive variance: any negative variance or non-zero covariance is a violation.
        for j in 0..n {
            let cj = k.col_as_slice(j);
            if cj[j] < 0.0 {
                return Some(("negative variance", j, j, f64::INFINITY));
            }
            if let Some(i) = (j + 1..n).find(|&i| cj[i] != 0.0) {
                return Some(("correlation beyond ±1", i, j, f64::INFINITY));
            }
        }
        return None;
    }
    let tol = slack * d;
    for j in 0..n {
        let cj = k.col_as_slice(j);
        if cj[j] < -tol {
            return Some(("negative variance", j, j, -cj[j] / d));
        }
        let kjj = cj[j].max(0.0) + tol;
        for i in j + 1..n {
            let kij = cj[i];
            let bound = (k.col_as_slice(i)[i].max(0.0) + tol) * kjj;
            if kij * kij > bound {
                return Some(("correlation beyond ±1", i, j, (kij * kij - bound) / (d * d)));
            }
        }
    }
    None
}

/// Validates a covariance handed to a step: the caller's `raw` matrix symmetric to round-off
/// (as the driver checks `K(0)`), and the two positivity conditions on its symmetrized,
/// finite copy `loaded`, with the positivity round-off allowance `slack`.
pub(crate) fn check_input_with(
    what: &'static str,
    raw: MatRef<'_, f64>,
    loaded: &Mat<f64>,
    slack: f64,
) -> Result<()> {
    let (row, col, difference) = worst_asymmetry(raw);
    if difference > 0.0 {
        let mut scale = 0.0f64;
        for j in 0..loaded.ncols() {
            for &v in loaded.col_as_slice(j) {
                scale = scale.max(v.abs());
            }
        }
        // `loaded` holds the averages; the caller's entries differ from them by half the
        // asymmetry at most.
        if difference > SYMMETRY_RTOL * (scale + 0.5 * difference) {
            return Err(Error::NotSymmetric {
                what,
                row,
                col,
                difference,
            });
        }
    }
    match first_violation_with(loaded, slack) {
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
pub(crate) fn check_output(scheme: &'static str, t: f64, h: f64, k: &Mat<f64>) -> Result<()> {
    check_output_with(scheme, t, h, k, SLACK)
}

/// [`check_output`] with the round-off allowance `slack` (relative to the largest variance) of
/// a scheme whose result carries more round-off than one congruence.
pub(crate) fn check_output_with(
    scheme: &'static str,
    t: f64,
    h: f64,
    k: &Mat<f64>,
    slack: f64,
) -> Result<()> {
    match first_violation_with(k, slack) {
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
