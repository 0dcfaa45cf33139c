//! The stationary covariance of a system frozen at one time.

use crate::error::{Error, Result};
use crate::{LinearSystem, SystemMatrices, lyapunov};
use faer::Mat;

/// The stationary covariance `K∞` of the system frozen at time `t`: the solution of
///
/// $$ A(t) K_\infty + K_\infty A(t)^\mathsf T + Q(t) = 0, $$
///
/// the limit of `K(s)` as `s → ∞` if `A`, `Q` stayed at their values at `t`. Used as the
/// initial covariance of a process that has been running at the conditions of `t` for a long
/// time.
///
/// # Errors
/// [`Error::Unstable`] (with the offending eigenvalue) if `A(t)` has an eigenvalue with
/// non-negative real part, the system's validation errors, and the Lyapunov solver's errors.
pub fn stationary_covariance<S: LinearSystem + ?Sized>(system: &S, t: f64) -> Result<Mat<f64>> {
    crate::check::finite("time t", t)?;
    let mut m = SystemMatrices::for_system(system)?;
    m.evaluate(system, t)?;
    // Eigenvalues of the balanced A (scale-invariant: a stable A with entries of 1e−300 is
    // stable).
    let (re, im) = crate::linalg::balance::balanced_eigenvalues("drift A(t)", m.a.as_ref())?;
    for (&re, &im) in re.iter().zip(&im) {
        if re.is_nan() || re >= 0.0 {
            return Err(Error::Unstable {
                what: "drift A(t)",
                re,
                im,
            });
        }
    }
    lyapunov::lyap(m.a.as_ref(), m.q.as_ref())
}
