//! The sixth-order Magnus covariance step with an embedded fourth-order error estimate.
//!
//! On the Van Loan generator `M(t) = [[A(t), Q(t)], [0, −A(t)ᵀ]]` (see [`Magnus4`](super::Magnus4)),
//! three Gauss–Legendre nodes `c = 1/2 − √15/10, 1/2, 1/2 + √15/10`, `M_i = M(t + c_i h)`, and
//! the combinations (Blanes, Casas & Ros 2000, "Improved high order integrators based on the
//! Magnus expansion", BIT 40(3); Blanes, Casas, Oteo & Ros 2009, Phys. Rep. 470, §5)
//!
//! $$ \alpha_1 = h M_2, \quad \alpha_2 = \tfrac{\sqrt{15}}{3} h (M_3 - M_1), \quad
//!    \alpha_3 = \tfrac{10}{3} h (M_3 - 2 M_2 + M_1) $$
//!
//! (`α_k = h^k M^{(k−1)}(t + h/2)/(k−1)! + O(h^{k+2})`) give, with `C₁ = [α₁, α₂]` and
//! `C₂ = −[α₁, 2α₃ + C₁]/60`,
//!
//! $$ \Omega^{[6]} = \alpha_1 + \tfrac1{12}\alpha_3 +
//!    \tfrac1{240}\big[-20\alpha_1 - \alpha_3 + C_1,\ \alpha_2 + C_2\big], \qquad
//!    \Omega^{[4]} = \alpha_1 + \tfrac1{12}\alpha_3 - \tfrac1{12} C_1 . $$
//!
//! `e^{Ω^{[6]}}` has local error `O(h⁷)`, `e^{Ω^{[4]}}` `O(h⁵)`, from the same three
//! evaluations: `δΩ = Ω^{[6]} − Ω^{[4]}` estimates the local error of the fourth-order
//! companion, the step advances with the sixth-order one (local extrapolation, as in
//! Dormand–Prince pairs). Both members integrate `M` by the same Gauss rule, so `δΩ` misses
//! the quadrature error and is exactly zero wherever the `M(t)` commute; the adaptive driver
//! therefore adds the difference of that rule and Simpson's rule on the step's ends and
//! midpoint, `h [5/18 (M₁ + M₃) − 2/9 M₂ − 1/6 (M(t) + M(t + h))]` (`O(h⁵)`, the companion's
//! order), from one more evaluation per step (`M(t)` is the previous step's end). The
//! commutators keep the block form — for
//! `Ω_k = [[X_k, Y_k], [0, −X_kᵀ]]` with `Y_k` symmetric,
//!
//! $$ [\Omega_1, \Omega_2] = \begin{bmatrix} X_1 X_2 - X_2 X_1 & P + P^\mathsf T - R - R^\mathsf T \\\\
//!    0 & -(X_1 X_2 - X_2 X_1)^\mathsf T \end{bmatrix}, \qquad P = X_1 Y_2,\ R = X_2 Y_1 , $$
//!
//! four `n × n` products each — so `Ω^{[6]}` is again a Van Loan pair `(X, Y)` and one
//! structured block exponential ([`Discretization`] over a unit step) gives `Φ = e^X` and
//! `Q_d`. The estimate maps `δΩ = [[δX, δY], [0, −δXᵀ]]` to the covariance to first order,
//! `δK ≈ δY + δX K₁ + K₁ δXᵀ` (the derivative of `e^{Ω}` at `Ω = 0`; for a stable `X` the
//! exact derivative is this one damped by `e^{Xs}`, `s ∈ [0, 1]`, so the estimate errs on the
//! large side in stiff directions).
//!
//! **Positivity** is as for [`Magnus4`](super::Magnus4): `K₁ ⪰ 0` whenever `Y ⪰ 0`, always for
//! time-invariant systems (`Y = hQ`); the commutators can make `Y` indefinite when `Q(t)` is
//! rank deficient and varies fast over the step, and the guard then reports
//! [`Error::LostPositivity`](crate::Error::LostPositivity) — no clamping.

#![allow(clippy::needless_range_loop)] // index loops read best in these dense kernels

use super::{CovarianceSolver, Stepper, check_system, enter_step, finish_transition};
use crate::discretize::Discretization;
use crate::error::Result;
use crate::linalg::small::{Acc, Op, by_size, dim, gemm};
use crate::system::system_id;
use crate::{LinearSystem, SystemMatrices};
use faer::{Mat, MatMut, MatRef};

/// Offset of the outer Gauss nodes from the step midpoint, `√15/10`.
const GAUSS_OFFSET: f64 = 0.387_298_334_620_741_7;
/// `√15/3`.
const ALPHA2: f64 = 1.290_994_448_735_805_6;
/// `10/3`.
const ALPHA3: f64 = 10.0 / 3.0;

/// Workspace buffers (`n × n`, column-major): the pairs `α₁, α₂, α₃, C₁, C₂`, the two
/// commutator arguments, `Ω⁽⁶⁾`, `δΩ` (an `X` and a `Y` each), one product scratch and one
/// copy of `K₁`.
const BUFFERS: usize = 20;
/// Buffer indices of `Ω⁽⁶⁾` and `δΩ` (`X`; `Y` is the next one).
const OMEGA: usize = 14;
const DELTA: usize = 16;
const SCRATCH: usize = 18;

/// The sixth-order Magnus step `K₁ = Φ K₀ Φᵀ + Q_d` (three Gauss nodes, three block
/// commutators, one structured block exponential), with the embedded estimate of its
/// fourth-order companion's local error that [`AdaptiveMagnus`](super::AdaptiveMagnus) uses
/// to choose steps. See the module notes and docs/theory.md §14.
///
/// Sixth order for smooth time-varying systems, exact for time-invariant ones (`Φ`, `Q_d`
/// then computed once per step size and reused while the system passed is unchanged).
/// Allocates only in its constructor.
///
/// ```
/// use faer::{mat, Mat};
/// use randvib::covariance::{CovarianceSolver, Magnus6, Stepper};
/// use randvib::StateSpace;
/// let sys = StateSpace::new(mat![[-1.0]], mat![[1.0]], mat![[2.0]])?;
/// let mut m6 = Magnus6::new(&sys)?;
/// let mut k = Mat::<f64>::zeros(1, 1);
/// m6.step(&sys, 0.0, 0.5, k.as_mut())?;
/// assert!((k[(0, 0)] - (1.0 - (-1.0f64).exp())).abs() < 1e-15); // exact for constant A, Q
/// assert_eq!((m6.name(), m6.order()), ("magnus-6", 6));
/// # Ok::<(), randvib::Error>(())
/// ```
pub struct Magnus6 {
    n: usize,
    nodes: [SystemMatrices; 3],
    disc: Discretization,
    time_invariant: bool,
    cached_h: Option<f64>,
    ws: Vec<f64>,
    tmp: Mat<f64>,
    phi: Mat<f64>,
    current: Mat<f64>,
    next: Mat<f64>,
    /// Whether `next` holds the result last stored into the caller's `K` (see `enter_step`).
    handed_out: bool,
    /// Whether `delta` holds the estimate of the last step (false: time-invariant, zero).
    has_delta: bool,
    /// Whether the estimate includes the quadrature term (the adaptive driver's setting:
    /// two more evaluations, at the ends of the step, the start one shared with the previous
    /// step's end).
    quadrature_estimate: bool,
    /// The system at the ends of steps, and the time and system each slot holds.
    ends: [SystemMatrices; 2],
    end_at: [Option<(f64, usize)>; 2],
    evaluations: usize,
}

impl Magnus6 {
    /// A sixth-order Magnus stepper for `system`.
    ///
    /// # Errors
    /// The validation errors of the system's noise intensity (see
    /// [`SystemMatrices::for_system`]).
    pub fn new<S: LinearSystem + ?Sized>(system: &S) -> Result<Self> {
        let n = system.state_dim();
        let z = || Mat::zeros(n, n);
        Ok(Self {
            n,
            nodes: [
                SystemMatrices::for_system(system)?,
                SystemMatrices::for_system(system)?,
                SystemMatrices::for_system(system)?,
            ],
            disc: Discretization::new(n),
            time_invariant: system.is_time_invariant(),
            cached_h: None,
            ws: vec![0.0; BUFFERS * n * n],
            tmp: z(),
            phi: z(),
            current: z(),
            next: z(),
            handed_out: false,
            has_delta: false,
            quadrature_estimate: false,
            ends: [
                SystemMatrices::for_system(system)?,
                SystemMatrices::for_system(system)?,
            ],
            end_at: [None, None],
            evaluations: 0,
        })
    }

    /// Makes the embedded estimate see the error of the Gauss quadrature as well (module
    /// notes): the adaptive driver's setting. Forgets the end evaluations held.
    pub(crate) fn with_quadrature_estimate(mut self) -> Self {
        self.quadrature_estimate = true;
        self.end_at = [None, None];
        self
    }

    /// Forgets the end evaluations held (a new run: the system may have changed).
    pub(crate) fn forget_ends(&mut self) {
        self.end_at = [None, None];
    }

    /// The system at `t` (kept from the last step's end if that was `t`) and at `t + h` into
    /// the two end slots; returns the slot of `t`.
    fn evaluate_ends<S: LinearSystem + ?Sized>(
        &mut self,
        system: &S,
        t: f64,
        h: f64,
    ) -> Result<usize> {
        let id = system_id(system);
        let start = match self.end_at.iter().position(|&e| e == Some((t, id))) {
            Some(i) => i,
            None => {
                self.end_at[0] = None;
                self.evaluations += 1;
                self.ends[0].evaluate(system, t)?;
                self.end_at[0] = Some((t, id));
                0
            }
        };
        let end = 1 - start;
        self.end_at[end] = None;
        self.evaluations += 1;
        self.ends[end].evaluate(system, t + h)?;
        self.end_at[end] = Some((t + h, id));
        Ok(start)
    }

    /// Forgets the cached transition of a time-invariant system. Never required for
    /// correctness (the cache is checked against the system passed to each step).
    pub fn reset(&mut self) {
        self.cached_h = None;
    }

    /// How many times this stepper has evaluated a system's matrices (`A`, `B`, `W` at one
    /// time): three per step of a time-varying system (one more, at the step's end, inside
    /// the adaptive driver), one per change of step size of a time-invariant one.
    pub fn evaluations(&self) -> usize {
        self.evaluations
    }

    /// The embedded estimate of the last successful step, `δK = δY + δX K₁ + K₁ δXᵀ` (module
    /// notes), written into `out` (`n × n`, symmetric); `k1` is the step's result. Zero for a
    /// time-invariant system (both members are exact). `work` is an `n × n` workspace.
    #[inline]
    pub(crate) fn estimate_into(&mut self, k1: &Mat<f64>, out: &mut Mat<f64>) {
        let n = self.n;
        if !self.has_delta {
            out.fill(0.0);
            return;
        }
        if n == 0 {
            return;
        }
        by_size!(n, N => self.estimate::<N>(k1, out));
    }

    #[inline(always)]
    fn estimate<const N: usize>(&mut self, k1: &Mat<f64>, out: &mut Mat<f64>) {
        let n = dim::<N>(self.n);
        let nn = n * n;
        let (head, tail) = self.ws.split_at_mut(SCRATCH * nn);
        let (dx, dy) = head[DELTA * nn..(DELTA + 2) * nn].split_at(nn);
        let (work, kb) = tail[..2 * nn].split_at_mut(nn);
        for j in 0..n {
            kb[j * n..(j + 1) * n].copy_from_slice(&k1.col_as_slice(j)[..n]);
        }
        gemm::<N>(n, work, dx, Op::N, kb, Op::N, Acc::Replace);
        for j in 0..n {
            for i in j..n {
                let v = dy[i + j * n] + work[i + j * n] + work[j + i * n];
                out[(i, j)] = v;
                out[(j, i)] = v;
            }
        }
    }

    /// `Ω⁽⁶⁾` and `δΩ = Ω⁽⁶⁾ − Ω⁽⁴⁾` into their buffers, from the matrices at the three
    /// nodes.
    #[inline(always)]
    fn magnus_generator<const N: usize>(&mut self, h: f64, start: Option<usize>) {
        let n = dim::<N>(self.n);
        let nn = n * n;
        let mut bufs = self.ws[..BUFFERS * nn].chunks_exact_mut(nn);
        let mut next = || bufs.next().expect("BUFFERS chunks");
        let (a1x, a1y, a2x, a2y, a3x, a3y) = (next(), next(), next(), next(), next(), next());
        let (c1x, c1y, c2x, c2y, lx, ly) = (next(), next(), next(), next(), next(), next());
        let (rx, ry, ox, oy, dx, dy) = (next(), next(), next(), next(), next(), next());
        let t = next();
        let [m1, m2, m3] = &self.nodes;
        for j in 0..n {
            let ([x1, x2, x3], [y1, y2, y3]) = columns([m1, m2, m3], j);
            for i in 0..n {
                let k = i + j * n;
                a1x[k] = h * x2[i];
                a1y[k] = h * y2[i];
                a2x[k] = ALPHA2 * h * (x3[i] - x1[i]);
                a2y[k] = ALPHA2 * h * (y3[i] - y1[i]);
                a3x[k] = ALPHA3 * h * ((x3[i] - x2[i]) + (x1[i] - x2[i]));
                a3y[k] = ALPHA3 * h * ((y3[i] - y2[i]) + (y1[i] - y2[i]));
            }
        }
        // C₁ = [α₁, α₂].
        commutator::<N>(n, (a1x, a1y), (a2x, a2y), (c1x, c1y), t);
        // C₂ = −[α₁, 2α₃ + C₁]/60.
        for k in 0..nn {
            lx[k] = 2.0 * a3x[k] + c1x[k];
            ly[k] = 2.0 * a3y[k] + c1y[k];
        }
        commutator::<N>(n, (a1x, a1y), (lx, ly), (c2x, c2y), t);
        // D = [−20α₁ − α₃ + C₁, α₂ + C₂] into (dx, dy).
        for k in 0..nn {
            lx[k] = -20.0 * a1x[k] - a3x[k] + c1x[k];
            ly[k] = -20.0 * a1y[k] - a3y[k] + c1y[k];
            rx[k] = a2x[k] - c2x[k] / 60.0;
            ry[k] = a2y[k] - c2y[k] / 60.0;
        }
        commutator::<N>(n, (lx, ly), (rx, ry), (dx, dy), t);
        // Ω⁽⁶⁾ = α₁ + α₃/12 + D/240, δΩ = D/240 + C₁/12.
        for k in 0..nn {
            ox[k] = a1x[k] + a3x[k] / 12.0 + dx[k] / 240.0;
            oy[k] = a1y[k] + a3y[k] / 12.0 + dy[k] / 240.0;
            dx[k] = dx[k] / 240.0 + c1x[k] / 12.0;
            dy[k] = dy[k] / 240.0 + c1y[k] / 12.0;
        }
        // The quadrature term: Gauss (α₁ + α₃/12) less Simpson's rule on the ends and the
        // midpoint, `h (M₀ + 4 M₂ + M_h)/6`, whose error `h⁵ M⁗/2880` is the fourth-order
        // companion's own (the commutator terms vanish where the `M(t)` commute).
        if let Some(start) = start {
            let (ms, me) = (&self.ends[start], &self.ends[1 - start]);
            for j in 0..n {
                let ([xs, x2, xe], [ys, y2, ye]) = columns([ms, m2, me], j);
                for i in 0..n {
                    let k = i + j * n;
                    let simpson_x = h * (xs[i] + 4.0 * x2[i] + xe[i]) / 6.0;
                    let simpson_y = h * (ys[i] + 4.0 * y2[i] + ye[i]) / 6.0;
                    dx[k] += (a1x[k] + a3x[k] / 12.0) - simpson_x;
                    dy[k] += (a1y[k] + a3y[k] / 12.0) - simpson_y;
                }
            }
        }
    }
}

/// Column `j` of `A` and of `Q` of three evaluations.
#[inline(always)]
fn columns(m: [&SystemMatrices; 3], j: usize) -> ([&[f64]; 3], [&[f64]; 3]) {
    (
        m.map(|m| m.a.col_as_slice(j)),
        m.map(|m| m.q.col_as_slice(j)),
    )
}

/// `(X, Y) = [Ω₁, Ω₂]` of two Van Loan pairs (module notes): `X = X₁X₂ − X₂X₁`,
/// `Y = T + Tᵀ` with `T = X₁Y₂ − X₂Y₁` (exactly symmetric); `t` is scratch.
#[inline(always)]
fn commutator<const N: usize>(
    n: usize,
    (x1, y1): (&[f64], &[f64]),
    (x2, y2): (&[f64], &[f64]),
    (ox, oy): (&mut [f64], &mut [f64]),
    t: &mut [f64],
) {
    gemm::<N>(n, ox, x1, Op::N, x2, Op::N, Acc::Replace);
    gemm::<N>(n, ox, x2, Op::N, x1, Op::N, Acc::Add(-1.0));
    gemm::<N>(n, t, x1, Op::N, y2, Op::N, Acc::Replace);
    gemm::<N>(n, t, x2, Op::N, y1, Op::N, Acc::Add(-1.0));
    for j in 0..n {
        for i in j..n {
            let v = t[i + j * n] + t[j + i * n];
            oy[i + j * n] = v;
            oy[j + i * n] = v;
        }
    }
}

impl<S: LinearSystem + ?Sized> CovarianceSolver<S> for Magnus6 {
    fn step(&mut self, system: &S, t: f64, h: f64, k: MatMut<'_, f64>) -> Result<()> {
        check_system(system, self.n, self.nodes[0].noise_dim())?;
        enter_step(
            self.n,
            t,
            h,
            k.as_ref(),
            &mut self.current,
            (&self.next, &mut self.handed_out),
        )?;
        self.has_delta = false;
        if system.is_time_invariant() != self.time_invariant {
            self.time_invariant = system.is_time_invariant();
            self.cached_h = None;
        }
        if self.time_invariant {
            // Every commutator vanishes: Ω = h (A, Q), the exact step; the cache is checked
            // against a fresh read of the system passed.
            let cached = self.cached_h == Some(h)
                && !self.nodes[1].evaluate_if_changed(system, t + 0.5 * h)?;
            if !cached {
                self.cached_h = None;
                self.evaluations += 1;
                self.nodes[1].evaluate(system, t + 0.5 * h)?;
                self.disc
                    .compute(self.nodes[1].a.as_ref(), self.nodes[1].q.as_ref(), h)?;
                self.cached_h = Some(h);
            }
        } else {
            self.cached_h = None;
            self.evaluations += 3;
            for (node, c) in self
                .nodes
                .iter_mut()
                .zip([-GAUSS_OFFSET, 0.0, GAUSS_OFFSET])
            {
                node.evaluate(system, t + (0.5 + c) * h)?;
            }
            let start = if self.quadrature_estimate {
                Some(self.evaluate_ends(system, t, h)?)
            } else {
                None
            };
            let n = self.n;
            if n > 0 {
                by_size!(n, N => self.magnus_generator::<N>(h, start));
            }
            let nn = n * n;
            let (ox, oy) = self.ws[OMEGA * nn..(OMEGA + 2) * nn].split_at(nn);
            self.disc.compute(
                MatRef::from_column_major_slice(ox, n, n),
                MatRef::from_column_major_slice(oy, n, n),
                1.0,
            )?;
        }
        finish_transition(
            "magnus-6",
            t,
            h,
            &self.disc,
            &self.current,
            (&mut self.next, &mut self.tmp, &mut self.phi),
            k,
        )?;
        self.handed_out = true;
        self.has_delta = !self.time_invariant;
        Ok(())
    }
}

impl Stepper for Magnus6 {
    fn name(&self) -> &'static str {
        "magnus-6"
    }

    fn order(&self) -> u32 {
        6
    }
}
