//! The fourth-order Magnus covariance step.
//!
//! The covariance equation `K' = A K + K Aᵀ + Q` is the `(1,2)` block of the linear matrix ODE
//! `U' = M(t) U` with the Van Loan generator
//!
//! $$ M(t) = \begin{bmatrix} A(t) & Q(t) \\\\ 0 & -A(t)^\mathsf T \end{bmatrix}, \qquad
//!    U(t_0) = I, \qquad \Phi = U_{11}, \quad Q_d = U_{12} U_{11}^\mathsf T , $$
//!
//! and `K(t) = Φ K(t₀) Φᵀ + Q_d`. The fourth-order Magnus expansion with the two Gauss nodes
//! `c₁,₂ = 1/2 ∓ √3/6` (`M_i = M(t + c_i h)`) is
//!
//! $$ \Omega = \tfrac h2 (M_1 + M_2) + \tfrac{\sqrt3}{12} h^2 [M_2, M_1], \qquad U \approx e^{\Omega}, $$
//!
//! and the commutator keeps the block structure, `Ω = [[Ω₁₁, Ω₁₂], [0, −Ω₁₁ᵀ]]` with
//!
//! $$ \Omega_{11} = \tfrac h2 (A_1 + A_2) + \tfrac{\sqrt3}{12} h^2 (A_2 A_1 - A_1 A_2), $$
//! $$ \Omega_{12} = \tfrac h2 (Q_1 + Q_2) + \tfrac{\sqrt3}{12} h^2
//!    (A_2 Q_1 + Q_1 A_2^\mathsf T - A_1 Q_2 - Q_2 A_1^\mathsf T) $$
//!
//! (symmetric). A block exponential of that form with unit "step" is exactly a Van Loan
//! discretization of the constant pair `(Ω₁₁, Ω₁₂)`:
//!
//! $$ \Phi = e^{\Omega_{11}}, \qquad Q_d = \int_0^1 e^{\Omega_{11} s}\\, \Omega_{12}\\, e^{\Omega_{11}^\mathsf T s}\\, ds , $$
//!
//! which [`Discretization`] evaluates with its structure-exploiting scaling and squaring (no
//! Lyapunov solve, so no failure when `Ω₁₁` has eigenvalue pairs summing to zero, e.g. rigid
//! body modes).
//!
//! **Positivity.** `Φ K₀ Φᵀ` is positive semidefinite for any `K₀ ⪰ 0`. `Q_d` is a positive
//! combination of congruences of `Ω₁₂`, so it is positive semidefinite whenever `Ω₁₂` is, in
//! particular for time-invariant systems (the commutator vanishes, `Ω₁₂ = h Q`). For a
//! time-varying system the commutator term `O(h² ‖A‖ ‖Q‖)` can make `Ω₁₂`, hence `Q_d`,
//! indefinite when `Q(t)` is rank deficient; then `K₁` may leave the cone by that much. The
//! step never clamps: the guard of every stepper checks the result and reports
//! [`Error::LostPositivity`](crate::Error::LostPositivity) instead.

use super::{CovarianceSolver, Stepper, check_system, enter_step, finish_transition};
use crate::discretize::Discretization;
use crate::error::Result;
use crate::linalg::small::product;
use crate::{LinearSystem, SystemMatrices};
use faer::{Mat, MatMut};

/// Offset of the Gauss nodes from the step midpoint, `√3/6`.
const GAUSS_OFFSET: f64 = 0.288_675_134_594_812_9;
/// Coefficient of the commutator, `√3/12`.
const COMMUTATOR: f64 = 0.144_337_567_297_406_44;

/// The fourth-order Magnus step `K₁ = Φ K₀ Φᵀ + Q_d` on the Van Loan generator
/// `M(t) = [[A, Q], [0, −Aᵀ]]`: with `A_i`, `Q_i` at the Gauss nodes `t + (1/2 ∓ √3/6) h`,
///
/// $$ \Omega_{11} = \tfrac h2 (A_1 + A_2) + \tfrac{\sqrt3}{12} h^2 (A_2 A_1 - A_1 A_2), \quad
///    \Omega_{12} = \tfrac h2 (Q_1 + Q_2) + \tfrac{\sqrt3}{12} h^2
///    (A_2 Q_1 + Q_1 A_2^\mathsf T - A_1 Q_2 - Q_2 A_1^\mathsf T), $$
///
/// `Φ = e^{Ω₁₁}` and `Q_d = ∫₀¹ e^{Ω₁₁ s} Ω₁₂ e^{Ω₁₁ᵀ s} ds` from one structured block
/// exponential ([`Discretization`] of the pair `(Ω₁₁, Ω₁₂)` over a unit step). Two
/// evaluations of the system per step, four `n × n` products, one exponential.
///
/// **Positivity.** `K₁ ⪰ 0` whenever `K₀ ⪰ 0` and `Ω₁₂ ⪰ 0` (always for time-invariant
/// systems). For time-varying systems the commutator can make `Ω₁₂` indefinite where `Q(t)` is
/// rank deficient and varies fast over the step; the result is then checked and the step
/// returns [`Error::LostPositivity`](crate::Error::LostPositivity) — it never clamps. See docs/theory.md §14.
///
/// Fourth order for smooth time-varying systems, exact for time-invariant ones (`Φ`, `Q_d`
/// are then computed once per step size and reused while the system passed is unchanged).
/// Allocates only in its constructor.
///
/// ```
/// use faer::{mat, Mat};
/// use randvib::covariance::{CovarianceSolver, Magnus4, Stepper};
/// use randvib::StateSpace;
/// let sys = StateSpace::new(mat![[-1.0]], mat![[1.0]], mat![[2.0]])?;
/// let mut m4 = Magnus4::new(&sys)?;
/// let mut k = Mat::<f64>::zeros(1, 1);
/// m4.step(&sys, 0.0, 0.5, k.as_mut())?;
/// assert!((k[(0, 0)] - (1.0 - (-1.0f64).exp())).abs() < 1e-15); // exact for constant A, Q
/// assert_eq!((m4.name(), m4.order()), ("magnus-4", 4));
/// # Ok::<(), randvib::Error>(())
/// ```
pub struct Magnus4 {
    n: usize,
    first: SystemMatrices,
    second: SystemMatrices,
    disc: Discretization,
    time_invariant: bool,
    cached_h: Option<f64>,
    omega: Mat<f64>,
    omega_q: Mat<f64>,
    prod_a: Mat<f64>,
    prod_b: Mat<f64>,
    tmp: Mat<f64>,
    phi: Mat<f64>,
    current: Mat<f64>,
    next: Mat<f64>,
    /// Whether `next` holds the result last stored into the caller's `K` (see `enter_step`).
    handed_out: bool,
    /// Evaluations of the system's matrices so far.
    evaluations: usize,
}

impl Magnus4 {
    /// A fourth-order Magnus stepper for `system`.
    ///
    /// # Errors
    /// The validation errors of the system's noise intensity (see
    /// [`SystemMatrices::for_system`]).
    pub fn new<S: LinearSystem + ?Sized>(system: &S) -> Result<Self> {
        let n = system.state_dim();
        let z = || Mat::zeros(n, n);
        Ok(Self {
            n,
            first: SystemMatrices::for_system(system)?,
            second: SystemMatrices::for_system(system)?,
            disc: Discretization::new(n),
            time_invariant: system.is_time_invariant(),
            cached_h: None,
            omega: z(),
            omega_q: z(),
            prod_a: z(),
            prod_b: z(),
            tmp: z(),
            phi: z(),
            current: z(),
            next: z(),
            handed_out: false,
            evaluations: 0,
        })
    }

    /// Forgets the cached transition of a time-invariant system. Never required for
    /// correctness (the cache is checked against the system passed to each step).
    pub fn reset(&mut self) {
        self.cached_h = None;
    }

    /// How many times this stepper has evaluated a system's matrices (`A`, `B`, `W` at one
    /// time): two per step of a time-varying system, one per change of step size of a
    /// time-invariant one.
    pub fn evaluations(&self) -> usize {
        self.evaluations
    }

    /// `Ω₁₁` and `Ω₁₂` from the matrices at the two Gauss nodes (in `first`, `second`).
    fn magnus_generator(&mut self, h: f64) {
        let n = self.n;
        let (a1, a2) = (&self.first.a, &self.second.a);
        let (q1, q2) = (&self.first.q, &self.second.q);
        let c = COMMUTATOR * h * h;
        // Ω₁₁ = h/2 (A₁ + A₂) + c (A₂A₁ − A₁A₂).
        product(&mut self.prod_a, a2, a1, false);
        product(&mut self.prod_b, a1, a2, false);
        for j in 0..n {
            for i in 0..n {
                self.omega[(i, j)] = 0.5 * h * (a1[(i, j)] + a2[(i, j)])
                    + c * (self.prod_a[(i, j)] - self.prod_b[(i, j)]);
            }
        }
        // Ω₁₂ = h/2 (Q₁ + Q₂) + c (P + Pᵀ − R − Rᵀ), P = A₂Q₁, R = A₁Q₂: symmetric by
        // construction.
        product(&mut self.prod_a, a2, q1, false);
        product(&mut self.prod_b, a1, q2, false);
        let (p, r) = (&self.prod_a, &self.prod_b);
        for j in 0..n {
            for i in j..n {
                let v = 0.5 * h * (q1[(i, j)] + q2[(i, j)])
                    + c * (p[(i, j)] + p[(j, i)] - r[(i, j)] - r[(j, i)]);
                self.omega_q[(i, j)] = v;
                self.omega_q[(j, i)] = v;
            }
        }
    }
}

impl<S: LinearSystem + ?Sized> CovarianceSolver<S> for Magnus4 {
    fn step(&mut self, system: &S, t: f64, h: f64, k: MatMut<'_, f64>) -> Result<()> {
        check_system(system, self.n, self.first.noise_dim())?;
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
        if self.time_invariant {
            // The commutators vanish: Ω₁₁ = h A, Ω₁₂ = h Q, the exact step. The cache is
            // checked against a fresh read of the system passed.
            let cached =
                self.cached_h == Some(h) && !self.first.evaluate_if_changed(system, t + 0.5 * h)?;
            if !cached {
                self.cached_h = None;
                self.evaluations += 1;
                self.first.evaluate(system, t + 0.5 * h)?;
                self.disc
                    .compute(self.first.a.as_ref(), self.first.q.as_ref(), h)?;
                self.cached_h = Some(h);
            }
        } else {
            self.cached_h = None;
            self.evaluations += 2;
            self.first.evaluate(system, t + (0.5 - GAUSS_OFFSET) * h)?;
            self.second.evaluate(system, t + (0.5 + GAUSS_OFFSET) * h)?;
            self.magnus_generator(h);
            self.disc
                .compute(self.omega.as_ref(), self.omega_q.as_ref(), 1.0)?;
        }
        // Q_d can be indefinite for time-varying systems (module notes): detected, not clamped.
        finish_transition(
            "magnus-4",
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

impl Stepper for Magnus4 {
    fn name(&self) -> &'static str {
        "magnus-4"
    }

    fn order(&self) -> u32 {
        4
    }
}
