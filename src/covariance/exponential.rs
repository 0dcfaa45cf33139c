//! The exact exponential (Van Loan) covariance step.

use super::{CovarianceSolver, Stepper, check_system, enter_step, finish_transition};
use crate::discretize::Discretization;
use crate::error::Result;
use crate::{LinearSystem, SystemMatrices};
use faer::{Mat, MatMut};

/// The exponential step `K₁ = Φ K₀ Φᵀ + Q_d` of the system frozen at the step midpoint:
///
/// $$ \Phi = e^{A(t + h/2)\\,h}, \qquad
///    Q_d = \int_0^h e^{A s} Q(t + h/2)\\, e^{A^\mathsf T s}\\, ds, $$
///
/// both from one block matrix exponential (Van Loan, see [`Discretization`]). Exact for
/// time-invariant systems (`Φ`, `Q_d` are then computed once per step size), second order for
/// time-varying ones, and `K` stays symmetric positive semidefinite by construction.
pub struct Exponential {
    n: usize,
    mid: SystemMatrices,
    disc: Discretization,
    time_invariant: bool,
    cached_h: Option<f64>,
    tmp: Mat<f64>,
    phi: Mat<f64>,
    current: Mat<f64>,
    next: Mat<f64>,
    /// Whether `next` holds the result last stored into the caller's `K` (see `enter_step`).
    handed_out: bool,
}

impl Exponential {
    /// An exponential stepper for `system`.
    ///
    /// # Errors
    /// The validation errors of the system's noise intensity (see
    /// [`SystemMatrices::for_system`]).
    pub fn new<S: LinearSystem + ?Sized>(system: &S) -> Result<Self> {
        let n = system.state_dim();
        Ok(Self {
            n,
            mid: SystemMatrices::for_system(system)?,
            disc: Discretization::new(n),
            time_invariant: system.is_time_invariant(),
            cached_h: None,
            tmp: Mat::zeros(n, n),
            phi: Mat::zeros(n, n),
            current: Mat::zeros(n, n),
            next: Mat::zeros(n, n),
            handed_out: false,
        })
    }

    /// Forgets the cached transition. Never required for correctness (the cache is checked
    /// against the system passed to each step); it only drops the memory of the last step.
    pub fn reset(&mut self) {
        self.cached_h = None;
    }
}

impl<S: LinearSystem + ?Sized> CovarianceSolver<S> for Exponential {
    fn step(&mut self, system: &S, t: f64, h: f64, k: MatMut<'_, f64>) -> Result<()> {
        check_system(system, self.n, self.mid.noise_dim())?;
        enter_step(
            self.n,
            t,
            h,
            k.as_ref(),
            &mut self.current,
            (&self.next, &mut self.handed_out),
        )?;
        if system.is_time_invariant() != self.time_invariant {
            self.time_invariant = system.is_time_invariant();
            self.cached_h = None;
        }
        // A cached transition is checked against a fresh read of the system's A, B, W, so a
        // different system of the same size cannot reuse it.
        let cached = self.time_invariant
            && self.cached_h == Some(h)
            && !self.mid.evaluate_if_changed(system, t + 0.5 * h)?;
        if !cached {
            // Dropped first: a failed evaluation or discretization overwrites the workspace.
            self.cached_h = None;
            self.mid.evaluate(system, t + 0.5 * h)?;
            self.disc
                .compute(self.mid.a.as_ref(), self.mid.q.as_ref(), h)?;
            self.cached_h = if self.time_invariant { Some(h) } else { None };
        }
        // Positive by construction up to round-off; checked like every stepper's result.
        finish_transition(
            "exponential",
            t,
            h,
            &self.disc,
            &self.current,
            (&mut self.next, &mut self.tmp, &mut self.phi),
            k,
        )?;
        self.handed_out = true;
        Ok(())
    }
}

impl Stepper for Exponential {
    fn name(&self) -> &'static str {
        "exponential"
    }

    fn order(&self) -> u32 {
        2
    }
}
