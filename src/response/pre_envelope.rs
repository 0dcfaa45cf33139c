//! The pre-envelope covariance `C(t) = E[y ỹᵀ]` of any linear system, time-varying or not,
//! propagated alongside the covariance with the memory kernel as auxiliary states.
//!
//! With `ỹ` the response to the Hilbert transform of the noise (Di Paola & Petrucci 1990),
//! $$ \dot C = A C + C A^\mathsf T + D(t), \qquad
//!    D(t) = \frac{1}{\pi}\int_{-\infty}^t
//!    \frac{\Phi(t,s)B(s)WB(t)^\mathsf T - B(t)WB(s)^\mathsf T\Phi(t,s)^\mathsf T}{t-s}\\, ds. $$
//! The kernel is split as `1/τ = K(τ) + (1/τ − K(τ))` with the exponential sum
//! `K(τ) = Σ_l a_l e^{−b_l τ}` (trapezoidal rule in `x = ln u` of `∫₀^∞ e^{−uτ} du`, step
//! `Δx = 0.5`, `b_l` from `10⁻⁶/T` to `b_max = 100/h`: relative error `≈ e^{−π²/Δx} ≈ 3·10⁻⁹`
//! on `10/b_max ≤ τ ≤ T`). The first part is exact through the auxiliary states
//! $$ G_l(t) = \int_{-\infty}^t e^{-b_l (t-s)}\Phi(t,s) B(s) W\\, ds, \qquad
//!    \dot G_l = (A - b_l I) G_l + B W, $$
//! `D_K = (1/π) (S Bᵀ − B Sᵀ)`, `S = Σ a_l G_l`; the second part lives at `τ ≲ 1/b_max`, where
//! `g(τ) = Φ B W Bᵀ − …` is `τ g₁ + O(τ²)` with `g₁ = A Q − Q Aᵀ − Ḃ W Bᵀ + B W Ḃᵀ`, so it
//! adds `(c₁/π) g₁`, `c₁ = ∫ (1 − τK) dτ` (an error `O((‖A‖/b_max)²)` relative).
//!
//! Measured (`tests/suite/response_envelope.rs`): against the exponential-integral closed form of
//! time-invariant systems from rest, at most 2.7·10⁻⁸ relative at `h = 0.01`; against a direct
//! double quadrature for a time-varying oscillator, 6.9·10⁻⁷ at `h = 0.01`, 2.0·10⁻⁷ at
//! `h = 0.005` (second order in `h`).
//!
//! Each step of length `h` is two half-steps; on each, `A` and `B` are frozen at the mean of
//! their end values and `G_l` advanced exactly for the frozen coefficients,
//! $$ G_l \leftarrow e^{-b_l\eta} e^{A\eta} G_l + \sum_{k\ge 0} \gamma_k(b_l \eta)\\, \eta^{k+1} A^k B W,
//!    \qquad \gamma_k(x) = \int_0^1 e^{-xu}\frac{u^k}{k!}\\, du, $$
//! (stiff and slow terms alike), and `C ← Φ C Φᵀ + (h/6)(Φ D₀ Φᵀ + 4 Φ₂ D_{1/2} Φ₂ᵀ + D₁)`
//! (Simpson on the forcing). Exact but for the kernel for time-invariant systems; second order
//! in `h` for time-varying ones.

use crate::error::{Error, Result};
use crate::linalg::expm::Expm;
use crate::{LinearSystem, SystemMatrices, check};
use faer::{Mat, MatRef};
use std::f64::consts::PI;

/// Step `Δx` of the exponential sum in `x = ln u`.
const KERNEL_DX: f64 = 0.5;
/// Largest number of Taylor terms of the input integral of a half-step.
const MAX_TERMS: usize = 60;
/// Largest `‖A‖₁ η` of a half-step (more sub-steps beyond).
const MAX_NORM_STEP: f64 = 4.0;
/// Fastest kernel rate times the largest step: `b_max = B_MAX_STEP/max_step`.
const B_MAX_STEP: f64 = 100.0;

/// Relative difference below which two half-step lengths share the cached `γ_k(b_l η)` table
/// (and, for a time-invariant system, the transition and the input powers).
///
/// [`PreEnvelope::advance`] splits each span into equal steps, but the lengths it computes
/// (`t_{s+1} − t_s`, spans between recorded times `i·Δ`) differ in the last bits, which used to
/// rebuild the table at every half-step (half the cost of the propagation). The table is a
/// smooth function of `η` (`|∂γ_k/∂η| η ≤ (k + 1 + b_l η) γ_k`, `b_l η ≤ 50`), so reusing it
/// for an `η` within `10⁻⁹` relative changes a term by at most about `5·10⁻⁸` relative (the
/// fastest, most damped kernel terms; about `10⁻⁹` for the slow ones that carry `λ₁`), below
/// the kernel's own error.
const SAME_STEP_RTOL: f64 = 1e-9;

fn same_step(cached: f64, eta: f64) -> bool {
    (cached - eta).abs() <= SAME_STEP_RTOL * eta
}

/// How the pre-envelope covariance starts.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EnvelopeStart {
    /// From rest: `C = 0`, no memory.
    Rest,
    /// Stationary for the system frozen at the start time (memory from `−∞`).
    Stationary,
}

/// `γ_k(x) = ∫₀¹ e^{−xu} u^k/k! du` for `k = 0..out.len()`, `x ≥ 0`.
fn gammas(x: f64, out: &mut [f64]) {
    if x <= 40.0 {
        // e^{−x} Σ_j x^j/(j + k + 1)!, positive terms.
        let mut inv_fact = 1.0; // 1/(k + 1)!
        for (k, o) in out.iter_mut().enumerate() {
            inv_fact /= (k + 1) as f64;
            let (mut term, mut sum) = (inv_fact, 0.0);
            let mut j = 0usize;
            while term > 1e-18 * sum || j == 0 {
                sum += term;
                j += 1;
                term *= x / (j + k + 1) as f64;
                if j > 400 {
                    break;
                }
            }
            *o = (-x).exp() * sum;
        }
    } else {
        // Forward recurrence γ_k = (γ_{k−1} − e^{−x}/k!)/x, stable for x > 40.
        let e = (-x).exp();
        let mut g = (1.0 - e) / x;
        let mut inv_fact = 1.0;
        for (k, o) in out.iter_mut().enumerate() {
            if k > 0 {
                inv_fact /= k as f64;
                g = (g - e * inv_fact) / x;
            }
            *o = g;
        }
    }
}

/// The pre-envelope covariance `C(t) = E[y ỹᵀ]` of a linear system (see the module docs),
/// advanced in time with [`advance`](Self::advance); allocation-free after construction.
///
/// With `C`, the first spectral moment of an output `x = c y` with derivative row `d₁` is
/// `λ₁(t) = c C d₁ᵀ` ([`lambda1`](Self::lambda1)), and the bandwidth
/// `q(t) = √(1 − λ₁²/(λ₀λ₂))` with `λ₀ = σ_x²`, `λ₂ = σ_ẋ²` from the covariance.
///
/// ```
/// use randvib::faer::mat;
/// use randvib::response::{EnvelopeStart, PreEnvelope, spectral_moments};
/// use randvib::StateSpace;
/// let sys = StateSpace::new(mat![[0.0, 1.0], [-4.0, -0.2]], mat![[0.0], [1.0]],
///                           mat![[2.0 * std::f64::consts::PI]])?;
/// // Stationary start: λ₁ is the stationary value at once and stays there.
/// let mut env = PreEnvelope::new(&sys, 0.0, 10.0, 0.01, EnvelopeStart::Stationary)?;
/// env.advance(&sys, 10.0)?;
/// let l1 = env.lambda1(&[1.0, 0.0], &[0.0, 1.0])?;
/// let sm = spectral_moments(&sys, 0.0, &[1.0, 0.0])?;
/// assert!((l1 / sm.l1 - 1.0).abs() < 1e-6);
/// # Ok::<(), randvib::Error>(())
/// ```
#[derive(Clone, Debug)]
pub struct PreEnvelope {
    n: usize,
    m: usize,
    t: f64,
    max_step: f64,
    /// Exponential-sum rates `b_l` and weights `a_l`.
    rates: Vec<f64>,
    weights: Vec<f64>,
    /// `c₁ = ∫ (1 − τK) dτ`, the near-kernel correction.
    c1: f64,
    /// `G_l`, stacked as one `n × (L m)` column-major matrix.
    g: Vec<f64>,
    tmp: Vec<f64>,
    /// `η^{k+1} A^k B W` for `k < used`, each `n × m` column-major.
    powers: Vec<f64>,
    used: usize,
    /// `γ_k(b_l η)`, `L × MAX_TERMS`, for `gamma_eta`.
    gamma: Vec<f64>,
    gamma_eta: f64,
    c: Mat<f64>,
    d0: Mat<f64>,
    dm: Mat<f64>,
    d1: Mat<f64>,
    /// The system at the newest end point, and `A`, `B` at the one before.
    mats: SystemMatrices,
    a_prev: Mat<f64>,
    b_prev: Mat<f64>,
    a_eta: Mat<f64>,
    /// Half-step transitions: the last computed one, the first and second half of a step.
    e: Mat<f64>,
    e1: Mat<f64>,
    e2: Mat<f64>,
    phi: Mat<f64>,
    work: Mat<f64>,
    work2: Mat<f64>,
    expm: Expm,
    /// For time-invariant systems: `η` of the cached `e`, `powers` (NaN: none).
    cached_eta: f64,
}

/// `out = x y` (`n × n`).
fn mul(x: &Mat<f64>, y: &Mat<f64>, out: &mut Mat<f64>) {
    let n = x.nrows();
    for j in 0..n {
        for i in 0..n {
            let mut s = 0.0;
            for k in 0..n {
                s += x[(i, k)] * y[(k, j)];
            }
            out[(i, j)] = s;
        }
    }
}

/// `out = f x fᵀ` through `work = f x`.
fn sandwich(f: &Mat<f64>, x: &Mat<f64>, out: &mut Mat<f64>, work: &mut Mat<f64>) {
    mul(f, x, work);
    let n = f.nrows();
    for j in 0..n {
        for i in 0..n {
            let mut s = 0.0;
            for k in 0..n {
                s += work[(i, k)] * f[(j, k)];
            }
            out[(i, j)] = s;
        }
    }
}

impl PreEnvelope {
    /// A pre-envelope covariance of `system` at time `t0`, to be advanced in steps of at most
    /// `max_step` over runs of up to `horizon` seconds (the slowest kernel rate is
    /// `10⁻⁶/horizon`; beyond the horizon the kernel's relative error grows like
    /// `10⁻⁶ τ/horizon`). The number of auxiliary states is
    /// `⌈ln(10⁸ horizon/max_step)/0.5⌉ + 1` (≈ 55 for 10 s at 1 ms).
    ///
    /// # Errors
    /// [`Error::NonFinite`] for a non-finite `t0` or `horizon`; [`Error::NonPositive`] for a
    /// `horizon` or `max_step` that is not positive; the system's evaluation errors; for a
    /// stationary start, [`Error::Unstable`] for an unstable `A(t0)` and the Sylvester
    /// solver's errors.
    pub fn new<S: LinearSystem + ?Sized>(
        system: &S,
        t0: f64,
        horizon: f64,
        max_step: f64,
        start: EnvelopeStart,
    ) -> Result<Self> {
        check::finite("start time t0", t0)?;
        check::finite("envelope horizon", horizon)?;
        check::positive("envelope horizon", horizon)?;
        check::finite("envelope max_step", max_step)?;
        check::positive("envelope max_step", max_step)?;
        let (n, m) = (system.state_dim(), system.noise_dim());
        let mut mats = SystemMatrices::for_system(system)?;
        mats.evaluate(system, t0)?;
        let (x_lo, x_hi) = ((1e-6 / horizon).ln(), (B_MAX_STEP / max_step).ln());
        let terms = ((x_hi - x_lo) / KERNEL_DX).ceil().max(1.0) as usize + 1;
        let rates: Vec<f64> = (0..terms)
            .map(|l| (x_lo + l as f64 * KERNEL_DX).exp())
            .collect();
        let weights: Vec<f64> = rates.iter().map(|b| KERNEL_DX * b).collect();
        // c₁ = T* − Σ a_l [1 − e^{−bT*}(1 + bT*)]/b², T* = 50/b_max (K accurate beyond).
        let t_star = 50.0 / rates[terms - 1];
        let mut c1 = t_star;
        for (&b, &a) in rates.iter().zip(&weights) {
            let x = b * t_star;
            let f = if x < 1e-3 {
                x * x * (0.5 - x / 3.0 + x * x / 8.0)
            } else {
                1.0 - (-x).exp() * (1.0 + x)
            };
            c1 -= a * f / (b * b);
        }
        let mut me = Self {
            n,
            m,
            t: t0,
            max_step,
            rates,
            weights,
            c1,
            g: vec![0.0; n * m * terms],
            tmp: vec![0.0; n * m * terms],
            powers: vec![0.0; n * m * MAX_TERMS],
            used: 0,
            gamma: vec![0.0; terms * MAX_TERMS],
            gamma_eta: f64::NAN,
            c: Mat::zeros(n, n),
            d0: Mat::zeros(n, n),
            dm: Mat::zeros(n, n),
            d1: Mat::zeros(n, n),
            a_prev: mats.a.clone(),
            b_prev: mats.b.clone(),
            mats,
            a_eta: Mat::zeros(n, n),
            e: Mat::zeros(n, n),
            e1: Mat::zeros(n, n),
            e2: Mat::zeros(n, n),
            phi: Mat::zeros(n, n),
            work: Mat::zeros(n, n),
            work2: Mat::zeros(n, n),
            expm: Expm::new(n),
            cached_eta: f64::NAN,
        };
        if start == EnvelopeStart::Stationary {
            me.stationary_start()?;
        }
        Ok(me)
    }

    /// `G_l = (b_l I − A)⁻¹ B W`, `C` from `A C + C Aᵀ + D = 0` (frozen at the start).
    fn stationary_start(&mut self) -> Result<()> {
        let (n, m) = (self.n, self.m);
        let a = self.mats.a.clone();
        let eig = a.eigenvalues().map_err(|_| Error::NoConvergence {
            what: "eigenvalues of A",
            iterations: 0,
            hint: "A may contain extreme values; rescale the model",
        })?;
        for z in &eig {
            if z.re >= 0.0 {
                return Err(Error::Unstable {
                    what: "drift A at the envelope's start",
                    re: z.re,
                    im: z.im,
                });
            }
        }
        let bw = &self.mats.b * &self.mats.w;
        for (l, &b) in self.rates.iter().enumerate() {
            let shifted = Mat::from_fn(n, n, |i, j| if i == j { b } else { 0.0 } - a[(i, j)]);
            let lu = faer::linalg::solvers::PartialPivLu::new(shifted.as_ref());
            let sol = faer::linalg::solvers::Solve::solve(&lu, bw.as_ref());
            for j in 0..m {
                for i in 0..n {
                    self.g[(l * m + j) * n + i] = sol[(i, j)];
                }
            }
        }
        // D from G at the start (Ḃ = 0 for the frozen system).
        let mut d = Mat::zeros(n, n);
        self.memory(0.0, &mut d);
        let c = crate::lyapunov::sylvester(a.as_ref(), a.transpose(), d.as_ref())?;
        for j in 0..n {
            for i in 0..n {
                self.c[(i, j)] = 0.5 * (c[(i, j)] - c[(j, i)]);
            }
        }
        self.d0 = d;
        Ok(())
    }

    /// The time `C` belongs to.
    pub fn time(&self) -> f64 {
        self.t
    }

    /// The number of exponential terms (auxiliary `n × m` states).
    pub fn terms(&self) -> usize {
        self.rates.len()
    }

    /// The pre-envelope covariance `C(t)` (antisymmetric).
    pub fn covariance(&self) -> MatRef<'_, f64> {
        self.c.as_ref()
    }

    /// `λ₁ = c C d₁ᵀ` for an output row `c` and its derivative row `d₁` (from
    /// [`OutputRows`](super::OutputRows)).
    ///
    /// # Errors
    /// [`Error::DimensionMismatch`] for rows of the wrong length.
    pub fn lambda1(&self, c: &[f64], d1: &[f64]) -> Result<f64> {
        for (what, r) in [("output row c", c), ("derivative row d₁", d1)] {
            if r.len() != self.n {
                return Err(Error::DimensionMismatch {
                    what,
                    expected: (1, self.n),
                    found: (1, r.len()),
                });
            }
        }
        Ok(super::moments::quad(c, self.c.as_ref(), d1))
    }

    /// Advances `C` from [`time`](Self::time) to `t` in equal steps of at most `max_step`
    /// (and at most `8/‖A‖₁`). Allocates nothing.
    ///
    /// # Errors
    /// [`Error::NonPositive`] for `t` before the current time, [`Error::NonFinite`] for a
    /// non-finite `t`, the system's evaluation errors and the matrix exponential's.
    pub fn advance<S: LinearSystem + ?Sized>(&mut self, system: &S, t: f64) -> Result<()> {
        check::finite("envelope time t", t)?;
        let span = t - self.t;
        if span < 0.0 {
            return Err(Error::NonPositive {
                what: "envelope advance span (times must not decrease)",
                value: span,
            });
        }
        if span == 0.0 {
            return Ok(());
        }
        let mut norm = 0.0f64;
        for j in 0..self.n {
            norm = norm.max((0..self.n).map(|i| self.a_prev[(i, j)].abs()).sum());
        }
        let steps = (span / self.max_step)
            .max(0.5 * span * norm / MAX_NORM_STEP)
            .ceil()
            .max(1.0);
        check::count("envelope steps", steps as usize)?;
        let steps = steps as usize;
        let h = span / steps as f64;
        let t0 = self.t;
        for s in 0..steps {
            let ta = t0 + s as f64 * h;
            let tb = if s + 1 == steps {
                t
            } else {
                t0 + (s + 1) as f64 * h
            };
            self.step(system, ta, tb - ta)?;
            self.t = tb;
        }
        Ok(())
    }

    /// One step `ta → ta + h`: two half-steps, Simpson on the forcing of `C`.
    fn step<S: LinearSystem + ?Sized>(&mut self, system: &S, ta: f64, h: f64) -> Result<()> {
        let eta = 0.5 * h;
        self.half_step(system, ta + eta, eta)?;
        self.e1.copy_from(&self.e);
        let mut dm = std::mem::replace(&mut self.dm, Mat::new());
        self.memory(eta, &mut dm);
        self.dm = dm;
        self.shift_end();
        self.half_step(system, ta + h, eta)?;
        self.e2.copy_from(&self.e);
        let mut d1 = std::mem::replace(&mut self.d1, Mat::new());
        self.memory(eta, &mut d1);
        self.shift_end();
        // Φ = E₂ E₁; C ← Φ (C + h/6 D₀) Φᵀ + (h/6)(4 E₂ D_m E₂ᵀ + D₁).
        let n = self.n;
        mul(&self.e2, &self.e1, &mut self.phi);
        for j in 0..n {
            for i in 0..n {
                self.work[(i, j)] = self.c[(i, j)] + h / 6.0 * self.d0[(i, j)];
            }
        }
        sandwich(&self.phi, &self.work, &mut self.c, &mut self.work2);
        sandwich(&self.e2, &self.dm, &mut self.work, &mut self.work2);
        for j in 0..n {
            self.c[(j, j)] = 0.0;
            for i in (j + 1)..n {
                let add = |r: usize, c: usize| 4.0 * self.work[(r, c)] + d1[(r, c)];
                // Kept exactly antisymmetric.
                let v =
                    0.5 * ((self.c[(i, j)] - self.c[(j, i)]) + h / 6.0 * (add(i, j) - add(j, i)));
                self.c[(i, j)] = v;
                self.c[(j, i)] = -v;
            }
        }
        std::mem::swap(&mut self.d0, &mut d1);
        self.d1 = d1;
        Ok(())
    }

    /// After a half-step: the newest end point becomes the previous one.
    fn shift_end(&mut self) {
        self.a_prev.copy_from(&self.mats.a);
        self.b_prev.copy_from(&self.mats.b);
    }

    /// `D` at the newest end point: `(1/π)[S Bᵀ − B Sᵀ + c₁ g₁]`, `S = Σ a_l G_l`,
    /// `g₁ = A Q − Q Aᵀ − Ḃ W Bᵀ + B W Ḃᵀ` with `Ḃ = (B − B_prev)/η` (0 for `η = 0`).
    fn memory(&mut self, eta: f64, d: &mut Mat<f64>) {
        let (n, m) = (self.n, self.m);
        let nm = n * m;
        let s = &mut self.tmp[..nm];
        s.fill(0.0);
        for (l, &a) in self.weights.iter().enumerate() {
            let g = &self.g[l * nm..(l + 1) * nm];
            for idx in 0..nm {
                s[idx] += a * g[idx];
            }
        }
        let mats = &self.mats;
        // S Bᵀ + c₁ (A Q − Ḃ W Bᵀ) = (S + c₁ (A B − Ḃ) W) Bᵀ: fold into s.
        let inv = if eta > 0.0 { 1.0 / eta } else { 0.0 };
        for j in 0..m {
            for i in 0..n {
                let mut v = 0.0;
                for k in 0..m {
                    let mut ab = 0.0;
                    for r in 0..n {
                        ab += mats.a[(i, r)] * mats.b[(r, k)];
                    }
                    let bdot = (mats.b[(i, k)] - self.b_prev[(i, k)]) * inv;
                    v += (ab - bdot) * mats.w[(k, j)];
                }
                s[j * n + i] += self.c1 * v;
            }
        }
        for j in 0..n {
            for i in 0..n {
                let mut v = 0.0;
                for k in 0..m {
                    v += s[k * n + i] * mats.b[(j, k)];
                }
                d[(i, j)] = v;
            }
        }
        for j in 0..n {
            d[(j, j)] = 0.0;
            for i in (j + 1)..n {
                let v = (d[(i, j)] - d[(j, i)]) / PI;
                d[(i, j)] = v;
                d[(j, i)] = -v;
            }
        }
    }

    /// Advances every `G_l` over a half-step of length `eta` ending at `te`, with `A`, `B`
    /// frozen at the mean of their end values; leaves the end point in `self.mats` and the
    /// half-step transition in `self.e`.
    fn half_step<S: LinearSystem + ?Sized>(&mut self, system: &S, te: f64, eta: f64) -> Result<()> {
        let (n, m, terms) = (self.n, self.m, self.rates.len());
        let invariant = system.is_time_invariant();
        let fresh = if invariant {
            self.mats.evaluate_if_changed(system, te)?
        } else {
            self.mats.evaluate(system, te)?;
            true
        };
        if !(invariant && !fresh && same_step(self.cached_eta, eta)) {
            self.frozen(eta)?;
            self.cached_eta = if invariant { eta } else { f64::NAN };
        }
        if !same_step(self.gamma_eta, eta) {
            for (l, &b) in self.rates.iter().enumerate() {
                gammas(b * eta, &mut self.gamma[l * MAX_TERMS..(l + 1) * MAX_TERMS]);
            }
            self.gamma_eta = eta;
        }
        // G ← e^{−bη} E G + Σ_k γ_k(bη) P_k.
        for col in 0..m * terms {
            let g = &self.g[col * n..(col + 1) * n];
            let out = &mut self.tmp[col * n..(col + 1) * n];
            for (i, o) in out.iter_mut().enumerate() {
                let mut s = 0.0;
                for (k, gk) in g.iter().enumerate() {
                    s += self.e[(i, k)] * gk;
                }
                *o = s;
            }
        }
        let nm = n * m;
        let powers = &self.powers[..self.used * nm];
        for l in 0..terms {
            let decay = (-self.rates[l] * eta).exp();
            let gam = &self.gamma[l * MAX_TERMS..l * MAX_TERMS + self.used];
            let g = &mut self.g[l * nm..(l + 1) * nm];
            let tmp = &self.tmp[l * nm..(l + 1) * nm];
            for idx in 0..nm {
                let mut v = decay * tmp[idx];
                for (k, &gk) in gam.iter().enumerate() {
                    v += gk * powers[k * nm + idx];
                }
                g[idx] = v;
            }
        }
        Ok(())
    }

    /// `e = e^{A_f η}` and the powers `η^{k+1} A_f^k B_f W` for the frozen
    /// `A_f = (A_prev + A)/2`, `B_f = (B_prev + B)/2`.
    fn frozen(&mut self, eta: f64) -> Result<()> {
        let (n, m) = (self.n, self.m);
        for j in 0..n {
            for i in 0..n {
                self.a_eta[(i, j)] = 0.5 * (self.a_prev[(i, j)] + self.mats.a[(i, j)]) * eta;
            }
        }
        self.expm.compute(self.a_eta.as_ref(), self.e.as_mut())?;
        let nm = n * m;
        for j in 0..m {
            for i in 0..n {
                let mut s = 0.0;
                for k in 0..m {
                    s += 0.5 * (self.b_prev[(i, k)] + self.mats.b[(i, k)]) * self.mats.w[(k, j)];
                }
                self.powers[j * n + i] = eta * s;
            }
        }
        let p0 = self.powers[..nm].iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let mut used = 1;
        let mut inv_fact = 1.0;
        while used < MAX_TERMS {
            let (done, rest) = self.powers.split_at_mut(used * nm);
            let prev = &done[(used - 1) * nm..];
            let next = &mut rest[..nm];
            let mut big = 0.0f64;
            for j in 0..m {
                for i in 0..n {
                    let mut s = 0.0;
                    for k in 0..n {
                        s += self.a_eta[(i, k)] * prev[j * n + k];
                    }
                    next[j * n + i] = s;
                    big = big.max(s.abs());
                }
            }
            used += 1;
            inv_fact /= used as f64;
            if big * inv_fact <= 1e-17 * p0 {
                break;
            }
        }
        self.used = used;
        Ok(())
    }
}
