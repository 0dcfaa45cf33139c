//! The θ-method (Crank–Nicolson at θ = 1/2) for the differential Lyapunov equation.

use super::{CovarianceSolver, Stepper, check_system, enter_step, guard, kernels, same_time};
use crate::error::{Error, Result};
use crate::lyapunov::Lyapunov;
use crate::lyapunov::stein::Stein;
use crate::system::system_id;
use crate::{LinearSystem, SystemMatrices};
use faer::{Mat, MatMut};

/// The θ-method on `K' = A K + K Aᵀ + Q`:
///
/// $$ (\tfrac12 I - \theta h A_1) K_1 + K_1 (\tfrac12 I - \theta h A_1)^\mathsf T
///    = K_0 + (1-\theta) h (A_0 K_0 + K_0 A_0^\mathsf T) + h\big((1-\theta) Q_0 + \theta Q_1\big), $$
///
/// with subscripts 0 and 1 at `t` and `t + h`: one algebraic Lyapunov equation per step, solved
/// by [`Lyapunov`]. It is uniquely solvable unless two eigenvalues of `A₁` sum to `1/(θh)`
/// (never for a stable `A₁`).
///
/// `θ = 1/2` is Crank–Nicolson (the paper's eq. 9, written correctly; second order),
/// `θ = 1` backward Euler (first order). The end-of-step matrices are reused as the next
/// step's start when the next call begins where this one ended, and for a time-invariant
/// system the Lyapunov factorization is reused while `h` stays the same.
///
/// For a time-varying system each step's equation is first tried in its equivalent Stein
/// form `K₁ − S K₁ Sᵀ = P⁻¹ R P⁻ᵀ`, `P = I − θ h A₁`, `S = θ h P⁻¹ A₁`, by the squared Smith
/// iteration with a guaranteed round-off-level remainder bound (a few `n×n` products for the
/// usual small `h‖A‖`); when that bound is not reached the step falls back to [`Lyapunov`],
/// which also diagnoses singular equations.
pub struct ThetaMethod {
    theta: f64,
    n: usize,
    start: SystemMatrices,
    end: SystemMatrices,
    /// Time at which `start` holds the system (after a step: its end time).
    start_time: Option<f64>,
    /// The system object `start` was evaluated from ([`system_id`]).
    source: usize,
    /// For time-invariant systems: the `h` the factorization was built for.
    factored_h: Option<f64>,
    time_invariant: bool,
    lyap: Lyapunov,
    stein: Stein,
    /// Steps left before the Stein iteration is tried again after it declined.
    stein_pause: u32,
    lhs: Mat<f64>,
    rhs: Mat<f64>,
    tmp: Mat<f64>,
    current: Mat<f64>,
    next: Mat<f64>,
    /// Whether `next` holds the result last stored into the caller's `K` (see `enter_step`).
    handed_out: bool,
}

/// The scheme's name for a given θ.
fn scheme_name(theta: f64) -> &'static str {
    if theta == 0.5 {
        "crank-nicolson"
    } else if theta == 1.0 {
        "backward-euler"
    } else {
        "theta-method"
    }
}

/// Steps for which the Stein iteration is not tried again after it declined a step.
const STEIN_PAUSE: u32 = 64;

impl ThetaMethod {
    /// A θ-method stepper for `system`, with `θ ∈ [0, 1]`.
    ///
    /// # Errors
    /// [`Error::OutOfRange`] for θ outside `[0, 1]`, and the validation errors of the system's
    /// noise intensity (see [`SystemMatrices::for_system`]).
    pub fn new<S: LinearSystem + ?Sized>(system: &S, theta: f64) -> Result<Self> {
        if !(0.0..=1.0).contains(&theta) {
            return Err(Error::OutOfRange {
                what: "theta",
                value: theta,
                min: 0.0,
                max: 1.0,
            });
        }
        let n = system.state_dim();
        Ok(Self {
            theta,
            n,
            start: SystemMatrices::for_system(system)?,
            end: SystemMatrices::for_system(system)?,
            start_time: None,
            source: 0,
            factored_h: None,
            time_invariant: system.is_time_invariant(),
            lyap: Lyapunov::new(n),
            stein: Stein::new(n),
            stein_pause: 0,
            lhs: Mat::zeros(n, n),
            rhs: Mat::zeros(n, n),
            tmp: Mat::zeros(n, n),
            current: Mat::zeros(n, n),
            next: Mat::zeros(n, n),
            handed_out: false,
        })
    }

    /// Crank–Nicolson (θ = 1/2).
    ///
    /// # Errors
    /// As [`ThetaMethod::new`].
    pub fn crank_nicolson<S: LinearSystem + ?Sized>(system: &S) -> Result<Self> {
        Self::new(system, 0.5)
    }

    /// Backward Euler (θ = 1).
    ///
    /// # Errors
    /// As [`ThetaMethod::new`].
    pub fn backward_euler<S: LinearSystem + ?Sized>(system: &S) -> Result<Self> {
        Self::new(system, 1.0)
    }

    /// The θ parameter.
    pub fn theta(&self) -> f64 {
        self.theta
    }

    /// Forgets cached system matrices and factorizations. Never required for correctness
    /// (see [`CovarianceSolver::step`]: caches are checked against the system passed); it
    /// only drops the memory of the last step.
    pub fn reset(&mut self) {
        self.start_time = None;
        self.factored_h = None;
        self.stein_pause = 0;
    }

    /// One step; on any error the caches are dropped, so a retry starts afresh (a failed
    /// factorization or evaluation may have overwritten the workspace).
    fn advance<S: LinearSystem + ?Sized>(
        &mut self,
        system: &S,
        t: f64,
        h: f64,
        k: MatMut<'_, f64>,
    ) -> Result<()> {
        let result = self.advance_inner(system, t, h, k);
        if result.is_err() {
            self.start_time = None;
            self.factored_h = None;
        }
        result
    }

    fn advance_inner<S: LinearSystem + ?Sized>(
        &mut self,
        system: &S,
        t: f64,
        h: f64,
        k: MatMut<'_, f64>,
    ) -> Result<()> {
        check_system(system, self.n, self.start.noise_dim())?;
        enter_step(
            self.n,
            t,
            h,
            k.as_ref(),
            &mut self.current,
            (&self.next, &mut self.handed_out),
        )?;
        let theta = self.theta;
        // Caches are keyed on the system actually passed: a time-invariant cache is checked
        // against a fresh read of A, B, W; a time-varying start is reused only for the same
        // object at the same time.
        let id = system_id(system);
        if system.is_time_invariant() != self.time_invariant {
            self.time_invariant = system.is_time_invariant();
            self.start_time = None;
            self.factored_h = None;
        }
        if self.time_invariant {
            let changed = if self.start_time.is_none() {
                self.start.evaluate(system, t)?;
                true
            } else {
                self.start.evaluate_if_changed(system, t)?
            };
            if changed {
                self.factored_h = None;
            }
            self.start_time = Some(t);
        } else {
            if !(self.source == id && self.start_time.is_some_and(|s| same_time(s, t, h))) {
                self.start.evaluate(system, t)?;
            }
            self.end.evaluate(system, t + h)?;
        }
        self.source = id;
        let end = if self.time_invariant {
            &self.start
        } else {
            &self.end
        };
        kernels::explicit_part(
            &mut self.rhs,
            &mut self.tmp,
            &self.start.a,
            &self.current,
            (1.0 - theta) * h,
            &self.start.q,
            (1.0 - theta) * h,
            &end.q,
            theta * h,
        );
        let mut solved = false;
        if !self.time_invariant {
            if self.stein_pause == 0 {
                solved = self
                    .stein
                    .solve(&end.a, theta * h, &self.rhs, &mut self.next);
                if !solved {
                    self.stein_pause = STEIN_PAUSE;
                }
            } else {
                self.stein_pause -= 1;
            }
        }
        if !solved {
            if !(self.time_invariant && self.factored_h == Some(h)) {
                // N = I/2 − θ h A₁
                for j in 0..self.n {
                    for i in 0..self.n {
                        self.lhs[(i, j)] = -theta * h * end.a[(i, j)];
                    }
                    self.lhs[(j, j)] += 0.5;
                }
                self.lyap
                    .factor(self.lhs.as_ref())
                    .map_err(|e| super::singular_step(e, scheme_name(theta), t, h, theta))?;
                self.factored_h = if self.time_invariant { Some(h) } else { None };
            }
            self.lyap
                .solve_rhs(self.rhs.as_ref(), self.next.as_mut())
                .map_err(|e| super::singular_step(e, scheme_name(theta), t, h, theta))?;
        }
        guard::check_output(scheme_name(theta), t, h, &self.next)?;
        if solved {
            // The Stein path has checked every entry of K₁ for finiteness.
            crate::linalg::small::copy_mat(k, self.next.as_ref());
        } else if let Some((row, col, value)) = kernels::store_checked(k, &self.next) {
            return Err(Error::NonFinite {
                what: "covariance K after a θ-method step",
                row,
                col,
                value,
            });
        }
        self.handed_out = true;
        if !self.time_invariant {
            core::mem::swap(&mut self.start, &mut self.end);
            self.start_time = Some(t + h);
        }
        Ok(())
    }
}

impl<S: LinearSystem + ?Sized> CovarianceSolver<S> for ThetaMethod {
    fn step(&mut self, system: &S, t: f64, h: f64, k: MatMut<'_, f64>) -> Result<()> {
        self.advance(system, t, h, k)
    }
}

impl Stepper for ThetaMethod {
    fn name(&self) -> &'static str {
        scheme_name(self.theta)
    }

    fn order(&self) -> u32 {
        if self.theta == 0.5 { 2 } else { 1 }
    }
}

/// Crank–Nicolson: the [`ThetaMethod`] with θ = 1/2, the paper's scheme (eq. 9 written
/// correctly, see `docs/theory.md`).
///
/// ```
/// use faer::{mat, Mat};
/// use randvib::covariance::{CovarianceSolver, CrankNicolson};
/// use randvib::StateSpace;
/// let sys = StateSpace::new(mat![[0.0, 1.0], [-4.0, -0.2]], mat![[0.0], [1.0]], mat![[1.0]])?;
/// let mut cn = CrankNicolson::new(&sys)?;
/// let mut k = Mat::<f64>::zeros(2, 2);
/// let h = 1e-2;
/// for i in 0..10_000 {
///     cn.step(&sys, i as f64 * h, h, k.as_mut())?;
/// }
/// // After 100 s (20 decay times): stationary E[x'^2] = W / (2 c) = 1 / 0.4 for x'' + c x' + k x = w.
/// assert!((k[(1, 1)] - 2.5).abs() < 1e-2);
/// # Ok::<(), randvib::Error>(())
/// ```
pub struct CrankNicolson(ThetaMethod);

impl CrankNicolson {
    /// A Crank–Nicolson stepper for `system`.
    ///
    /// # Errors
    /// As [`ThetaMethod::new`].
    pub fn new<S: LinearSystem + ?Sized>(system: &S) -> Result<Self> {
        ThetaMethod::crank_nicolson(system).map(Self)
    }

    /// Forgets cached system matrices and factorizations (never required for correctness,
    /// see [`ThetaMethod::reset`]).
    pub fn reset(&mut self) {
        self.0.reset();
    }
}

impl<S: LinearSystem + ?Sized> CovarianceSolver<S> for CrankNicolson {
    fn step(&mut self, system: &S, t: f64, h: f64, k: MatMut<'_, f64>) -> Result<()> {
        self.0.advance(system, t, h, k)
    }
}

impl Stepper for CrankNicolson {
    fn name(&self) -> &'static str {
        "crank-nicolson"
    }

    fn order(&self) -> u32 {
        2
    }
}
