//! Covariance propagation for linear time-varying systems.
//!
//! For `y' = A(t) y + B(t) w(t) + f(t)` with `E[w(t) w(s)ᵀ] = W δ(t − s)`, the covariance
//! `K(t) = E[(y − m)(y − m)ᵀ]` obeys the differential Lyapunov equation
//!
//! $$ \dot K = A(t) K + K A(t)^\mathsf T + Q(t), \qquad Q = B W B^\mathsf T. $$
//!
//! A [`CovarianceSolver`] advances `K` by one step in place; users call
//! [`CovarianceSolver::step`] in their own loops, or let [`propagate`] run a [`TimeGrid`] and
//! hand `K` to an observer closure `(index, t, K)` on a [`Schedule`] (the time spine,
//! [`crate::time`], shared with the mean and Monte Carlo). [`StdRecorder`] turns
//! `K` into output standard deviations `sqrt(c K cᵀ)` for the rows `c` of an
//! [`OutputMap`](crate::OutputMap).
//!
//! Steppers:
//! - [`ThetaMethod`] / [`CrankNicolson`]: the θ-method on the matrix ODE; each step is one
//!   algebraic Lyapunov equation
//!   `(I/2 − θhA₁) K₁ + K₁ (I/2 − θhA₁)ᵀ = K₀ + (1−θ)h (A₀K₀ + K₀A₀ᵀ) + h((1−θ)Q₀ + θQ₁)`.
//!   `θ = 1/2` is Crank–Nicolson (second order), `θ = 1` backward Euler (first order, L-stable).
//! - [`Exponential`]: the exact step of the system frozen at the step midpoint,
//!   `K₁ = Φ K₀ Φᵀ + Q_d`, `Φ = e^{Ah}`, `Q_d = ∫₀ʰ e^{As} Q e^{Aᵀs} ds` (Van Loan); second order
//!   for time-varying systems, exact for time-invariant ones, and positive semidefinite by
//!   construction.
//! - [`Magnus4`]: the fourth-order Magnus step on the Van Loan generator (two Gauss nodes,
//!   one commutator, one structured block exponential); exact for time-invariant systems.
//!
//! - [`Magnus6`]: the sixth-order Magnus step (three Gauss nodes, three block commutators,
//!   one structured block exponential) with an embedded fourth-order error estimate.
//!
//! [`SubSteps`] refines any stepper where a rule says so (for example [`StartUp`]: finer steps
//! through a start-up transient) on an unchanged outer grid.
//!
//! [`AdaptiveMagnus`] (or [`propagate_adaptive`]) chooses the steps itself: `Magnus6` steps
//! with their embedded error estimate, relative and absolute tolerances on `K`, a PI
//! controller, steps landing on observation times and breakpoints (the user's and the
//! system's own), and the observer shape of [`propagate`].
//!
//! Every stepper allocates only in its constructor, keeps `K` exactly symmetric, caches
//! factorizations for systems that declare themselves time-invariant, and returns
//! [`Error::NonFinite`](crate::Error::NonFinite) instead of a NaN.

mod adaptive;
mod cascade;
mod driver;
mod exponential;
pub(crate) mod guard;
pub(crate) mod kernels;
mod magnus;
mod magnus6;
mod stationary;
mod substeps;
mod theta;

pub use crate::time::{Schedule, Stepper, TimeGrid};
pub use adaptive::{
    AdaptiveMagnus, AdaptiveOptions, AdaptiveStats, DEFAULT_MAX_STEPS, ObservationError,
    propagate_adaptive,
};
pub use cascade::CascadeExponential;
pub use driver::{StdHistory, StdRecorder, output_std, propagate};
pub use exponential::Exponential;
pub use magnus::Magnus4;
pub use magnus6::Magnus6;
pub(crate) use stationary::stationary_covariance_of;
pub use stationary::{stationary_covariance, stationary_output_covariance};
pub use substeps::{MAX_SUBSTEPS, StartUp, SubStepRule, SubSteps};
pub use theta::{CrankNicolson, ThetaMethod};

use crate::LinearSystem;
use crate::error::Result;
use faer::MatMut;

/// One step of a covariance propagation scheme: `K(t) → K(t + h)` in place.
///
/// Implement it (and [`Stepper`] for the name and order) for your own scheme and the driver,
/// observers and benches work with it unchanged. The trait is generic over the system type so
/// it stays object-safe: `Box<dyn CovarianceSolver<MySystem>>` selects a scheme at run time.
/// The name and order live in the non-generic supertrait [`Stepper`], so they need no type
/// annotations on a concrete stepper.
pub trait CovarianceSolver<S: LinearSystem + ?Sized>: Stepper {
    /// Advances the covariance `k` (`n × n`, symmetric) from time `t` to `t + h`.
    ///
    /// Implementations allocate nothing after construction.
    ///
    /// # Errors
    /// [`Error::NonPositive`](crate::Error::NonPositive) for a non-positive or non-finite `h`,
    /// [`Error::DimensionMismatch`](crate::Error::DimensionMismatch) if `k` or the system do
    /// not match the stepper's dimension, [`Error::NonFinite`](crate::Error::NonFinite) if the
    /// system or the result is not finite, and the errors of the underlying algebraic solver.
    fn step(&mut self, system: &S, t: f64, h: f64, k: MatMut<'_, f64>) -> Result<()>;
}

impl<S: LinearSystem + ?Sized, C: CovarianceSolver<S> + ?Sized> CovarianceSolver<S> for Box<C> {
    fn step(&mut self, system: &S, t: f64, h: f64, k: MatMut<'_, f64>) -> Result<()> {
        (**self).step(system, t, h, k)
    }
}

/// Shared argument checks of every stepper: `t`, `h`, the shape of `k`; loads `k` (symmetrized)
/// into the workspace `k0` and checks that it is a covariance ([`guard::check_input_with`]).
pub(crate) fn check_step_args(
    n: usize,
    t: f64,
    h: f64,
    k: faer::MatRef<'_, f64>,
    k0: &mut faer::Mat<f64>,
) -> Result<()> {
    check_step_args_with(n, t, h, k, k0, guard::SLACK)
}

/// [`check_step_args`] with the positivity round-off allowance `slack` of a scheme whose own
/// results carry more round-off (so that it accepts what it produced).
pub(crate) fn check_step_args_with(
    n: usize,
    t: f64,
    h: f64,
    k: faer::MatRef<'_, f64>,
    k0: &mut faer::Mat<f64>,
    slack: f64,
) -> Result<()> {
    crate::check::finite("time t", t)?;
    crate::check::positive("step h", h)?;
    crate::check::shape("covariance K", k, n, n)?;
    if let Some((row, col, value)) = kernels::load_symmetric(k0, k) {
        return Err(crate::Error::NonFinite {
            what: "covariance K on entry to the step",
            row,
            col,
            value,
        });
    }
    guard::check_input_with("covariance K on entry to the step", k, k0, slack)
}

/// [`check_step_args`] that recognises the stepper's own last result: when `handed_out` is
/// set and `k` is bit for bit the symmetric matrix whose lower triangle is `last` (the result
/// the previous step validated with the same round-off allowance and stored), `k` is copied
/// into `k0` without being checked again; otherwise every check runs. `handed_out` is cleared
/// either way: the stepper sets it again once it has stored a validated result. The outcome
/// is the same as [`check_step_args`]' on every input; the saving is the symmetrizing load and
/// the two positivity passes per step of an unbroken propagation (about 7 % of a
/// Crank–Nicolson step of the paper's vehicle, docs/benchmarks.md).
pub(crate) fn enter_step(
    n: usize,
    t: f64,
    h: f64,
    k: faer::MatRef<'_, f64>,
    k0: &mut faer::Mat<f64>,
    (last, handed_out): (&faer::Mat<f64>, &mut bool),
) -> Result<()> {
    if core::mem::take(handed_out)
        && crate::check::finite("time t", t).is_ok()
        && crate::check::positive("step h", h).is_ok()
        && k.nrows() == n
        && k.ncols() == n
        && last.nrows() == n
        && is_lower_of(k, last)
    {
        crate::linalg::small::copy_mat(k0.as_mut(), k);
        return Ok(());
    }
    check_step_args(n, t, h, k, k0)
}

/// Whether `k` equals, bit for bit, the symmetric matrix with the lower triangle of `last`.
fn is_lower_of(k: faer::MatRef<'_, f64>, last: &faer::Mat<f64>) -> bool {
    let n = last.nrows();
    let same = |a: f64, b: f64| a.to_bits() == b.to_bits();
    match k.try_as_col_major() {
        Some(kc) => (0..n).all(|j| {
            let (kj, lj) = (kc.col(j).as_slice(), last.col_as_slice(j));
            (j..n).all(|i| same(kj[i], lj[i]) && same(kc.col(i).as_slice()[j], lj[i]))
        }),
        None => (0..n).all(|j| {
            let lj = last.col_as_slice(j);
            (j..n).all(|i| same(k[(i, j)], lj[i]) && same(k[(j, i)], lj[i]))
        }),
    }
}

/// Shared end of a transition step `K₁ = Φ K₀ Φᵀ + Q_d` (exponential, Magnus-4): forms `K₁`
/// from the loaded `K₀` (`current`), checks that it is a covariance (an error naming `scheme`,
/// `t`, `h`) and finite, and only then stores it into the caller's `k`.
pub(crate) fn finish_transition(
    scheme: &'static str,
    t: f64,
    h: f64,
    disc: &crate::discretize::Discretization,
    current: &faer::Mat<f64>,
    work: (
        &mut faer::Mat<f64>,
        &mut faer::Mat<f64>,
        &mut faer::Mat<f64>,
    ),
    k: MatMut<'_, f64>,
) -> Result<()> {
    let (next, tmp, phi) = work;
    kernels::congruence_plus(next, tmp, disc.phi(), phi, current, disc.qd());
    guard::check_output(scheme, t, h, next)?;
    if let Some((row, col, value)) = kernels::store_checked(k, next) {
        return Err(crate::Error::NonFinite {
            what: "covariance K after a transition step",
            row,
            col,
            value,
        });
    }
    Ok(())
}

/// Maps the algebraic solver's singularity of a θ-method step's equation
/// `N K + K Nᵀ = R`, `N = I/2 − θ h A`, to [`Error::SingularStep`](crate::Error::SingularStep)
/// naming the step, `h`, `θ` and the eigenvalue sum of `A` that makes it singular
/// (`ν + μ = 0` for eigenvalues `ν = 1/2 − θhλ` of `N`). Other errors pass through.
pub(crate) fn singular_step(
    e: crate::Error,
    scheme: &'static str,
    t: f64,
    h: f64,
    theta: f64,
) -> crate::Error {
    match e {
        crate::Error::SingularEquation {
            lambda_re, mu_re, ..
        } => crate::Error::SingularStep {
            scheme,
            t,
            h,
            theta,
            eigenvalue_sum: (1.0 - lambda_re - mu_re) / (theta * h),
            critical: 1.0 / (theta * h),
        },
        e => e,
    }
}

pub(crate) use crate::system::system_dims as check_system;
pub(crate) use crate::time::same_time;
