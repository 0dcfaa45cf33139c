//! The stationary covariance of a system frozen at one time, and of its outputs.

use crate::error::{Error, Result};
use crate::{LinearSystem, OutputMap, SystemMatrices, lyapunov};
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
    stationary_covariance_of(&m)
}

/// [`stationary_covariance`] of a system already evaluated into `m`.
pub(crate) fn stationary_covariance_of(m: &SystemMatrices) -> Result<Mat<f64>> {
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

/// The stationary covariance of the outputs `z = C(t) y` of the system frozen at time `t`:
///
/// $$ \Sigma_z = C(t)\\, K_\infty\\, C(t)^\mathsf T, \qquad
///    A(t) K_\infty + K_\infty A(t)^\mathsf T + B(t) W B(t)^\mathsf T = 0, $$
///
/// what python-control's `covar(sys, W)` returns. Its `+ D W Dᵀ` term has no counterpart
/// here: an [`OutputMap`] has no direct noise feedthrough (an output that would carry white
/// noise, like the slope of a rough profile, is not defined: see
/// [`OutputMap::output_defined`]), so every output has a finite variance. The standard
/// deviations are the square roots of the diagonal.
///
/// ```
/// use faer::mat;
/// use randvib::covariance::stationary_output_covariance;
/// use randvib::StateSpace;
/// // dx = -x dt + dw, W = 2: K∞ = 1; z = [x, 2x] has covariance [[1, 2], [2, 4]].
/// let sys = StateSpace::new(mat![[-1.0]], mat![[1.0]], mat![[2.0]])?;
/// let c = mat![[1.0], [2.0]];
/// let s = stationary_output_covariance(&sys, &c, 0.0)?;
/// assert!((s[(1, 0)] - 2.0).abs() < 1e-12 && (s[(1, 1)] - 4.0).abs() < 1e-12);
/// # Ok::<(), randvib::Error>(())
/// ```
///
/// # Errors
/// [`Error::DimensionMismatch`] if `outputs` acts on another number of states than the
/// system has; the errors of [`stationary_covariance`].
pub fn stationary_output_covariance<S: LinearSystem + ?Sized, O: OutputMap + ?Sized>(
    system: &S,
    outputs: &O,
    t: f64,
) -> Result<Mat<f64>> {
    let n = system.state_dim();
    crate::system::output_columns("output map of the stationary output covariance", outputs, n)?;
    let k = stationary_covariance(system, t)?;
    let mut c = Mat::<f64>::zeros(outputs.output_dim(), n);
    outputs.output_into(t, c.as_mut());
    crate::check::finite_mat("output matrix C(t)", c.as_ref())?;
    let ck = &c * &k;
    let mut s = &ck * c.transpose();
    // Symmetric to the last bit.
    for j in 0..s.ncols() {
        for i in 0..j {
            let v = 0.5 * (s[(i, j)] + s[(j, i)]);
            s[(i, j)] = v;
            s[(j, i)] = v;
        }
    }
    Ok(s)
}
