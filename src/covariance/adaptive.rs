//! Adaptive covariance propagation: the sixth-order Magnus step with an embedded
//! fourth-order error estimate and a PI step-size controller.
//!
//! **Error estimate.** Each attempted step from `t` of size `h` is one [`Magnus6`] step: from
//! three evaluations of the system at the Gauss nodes it forms both the sixth-order Magnus
//! exponent `Ω⁽⁶⁾` and the fourth-order `Ω⁽⁴⁾`, advances with `Ω⁽⁶⁾` (one structured block
//! exponential) and maps `δΩ = Ω⁽⁶⁾ − Ω⁽⁴⁾ = [[δX, δY], [0, −δXᵀ]]` to the covariance,
//!
//! $$ \Delta = \delta Y + \delta X\\, K_1 + K_1\\, \delta X^\mathsf T , $$
//!
//! the local error of the fourth-order companion to leading order. As in Dormand–Prince
//! pairs the step keeps the higher-order result (local extrapolation), so `Δ` overestimates
//! the error of what is kept; it is exactly zero for time-invariant systems, where both are
//! exact. `δΩ` includes a quadrature term, the Gauss rule of both members against Simpson's
//! rule on the step's ends and midpoint (the start shared with the previous step's end: one
//! more evaluation), without which the estimate vanishes wherever the `M(t)` commute (a
//! scalar system, `A = 0` with a varying `Q`) and the run would take one step over
//! everything. This replaces step doubling (one Magnus-4 step of `h` and two of `h/2`, three
//! exponentials and six evaluations per accepted step) by one exponential and four
//! evaluations (docs/theory.md §14 compares the two).
//!
//! **Error norm.** Relative and absolute tolerances on `K`, scaled by the state's standard
//! deviations (the larger of the values at the two ends of the step): the embedded
//! difference in tolerance units is
//!
//! $$ e_4 = \max_{ij} \frac{|\Delta_{ij}|}{\mathrm{atol} + \mathrm{rtol}\\,\sqrt{K_{ii} K_{jj}}} , $$
//!
//! and the controller works on
//!
//! $$ \mathrm{err} = \kappa\\, \frac{(\mathrm{rtol}\\, e_4)^{6/5}}{\mathrm{rtol}}, \qquad \kappa = 0.1 ; $$
//!
//! the step is accepted if `err ≤ 1`.
//!
//! **Why this map (tolerance proportionality).** `Δ` is the `O(h⁵)` local error of the
//! companion, but the kept result errs by `O(h⁷)` per step and `O(h⁶)` over a run. Accepting
//! `e₄ ≤ 1` (the previous rule) gives `h ∝ tol^{1/5}` and a global error `∝ tol^{6/5}`: the
//! ratio actual/requested falls as the tolerance tightens and was 0.019 at worst on the
//! honesty test, i.e. steps ~50× too accurate. With `ρ = rtol e₄` (the difference relative
//! to the scale `atol/rtol + √(K_ii K_jj)`), `err ≤ 1` means `ρ ≤ (rtol/κ)^{5/6}`, so
//! `h ∝ (rtol/κ)^{1/6}` and the global error `∝ h⁶ ∝ rtol/κ`: proportional to the tolerance.
//! Equivalently, if the error constants grow geometrically with the order (`C_q ≈ s τ^{−q−1}`
//! for a time scale `τ`), `ρ^{6/5} ≈ (h/τ)⁶` is the sixth-order error per unit step,
//! the classic proportional control. `κ` is calibrated, not derived: the honesty test
//! (24 seeded problems × `rtol` 10⁻⁴ … 10⁻⁹) gives a worst actual/requested of 0.05 at
//! `κ = 1` and 0.47 at `κ = 0.1`, flat across the tolerances (docs/theory.md §14).
//!
//! **Controller.** The PI controller of Gustafsson (in the form of Hairer & Wanner, *Solving
//! ODEs II*, IV.2), with `k = 6` (`err ∝ h⁶`):
//!
//! $$ h_{\text{new}} = h \cdot \min\\!\big(5, \max(0.2,\ 0.9\\, \mathrm{err}_n^{-0.7/k}\\, \mathrm{err}_{n-1}^{0.4/k})\big) ; $$
//!
//! after a rejection the step shrinks by the factor `0.9 err^{-1/k}` clamped to `[0.2, 0.9]`,
//! and the step following a rejection does not grow.
//! A step that leaves the positive semidefinite cone ([`Error::LostPositivity`], possible for
//! large steps of a time-varying system) or whose result is not finite (an overflowing
//! exponential of a too large step) is rejected and retried at a quarter of the size; if that
//! goes on below the resolution of the time axis, the run stops with
//! [`Error::StepSizeUnderflow`] naming the time and the cause.
//!
//! **Stops.** Steps land exactly on every observation time, on every breakpoint (a time at
//! which the system is not smooth) and on the end time; no step straddles a breakpoint.
//! Breakpoints are the user's ([`AdaptiveOptions::breakpoints`]) and the system's own
//! ([`LinearSystem::breakpoints`]: the kinks of a
//! [`PiecewiseLinearSpeed`](crate::excitation::PiecewiseLinearSpeed) profile under a moving
//! input are found automatically).
//!
//! **Failures** keep what was observed: on an error, `K` holds the covariance at the last
//! accepted time and every observation before it has been delivered. A covariance that grows
//! to the edge of the floating-point range (a system turned unstable) stops the run with
//! [`Error::Diverged`] naming the time; a system that is not finite at some time, with
//! [`Error::SystemNotFinite`] naming that time.

use super::{CovarianceSolver, Magnus6, Schedule, TimeGrid};
use crate::error::{Error, Result};
use crate::linalg::small::copy_mat;
use crate::time::{Observed, TIME_RESOLUTION};
use crate::{LinearSystem, check};
use faer::{Mat, MatMut, MatRef};

/// The controlled norm behaves like `h^{ORDER + 1} = h⁶` (module notes); the controller's
/// exponents are `1/(ORDER + 1)`.
const ORDER: i32 = 5;
/// Exponent `p` of the map `err6 = κ (rtol · err4)^p / rtol` from the embedded fourth-order
/// difference to the kept result's error: `6/5` makes the global error proportional to the
/// tolerance (module notes).
const MAP_EXPONENT: f64 = 6.0 / 5.0;
/// Calibration `κ` of that map (module notes; measured by the honesty test).
const MAP_FACTOR: f64 = 0.1;
/// Safety factor of the controller.
const SAFETY: f64 = 0.9;
/// Largest and smallest step-size ratio per step.
const GROW_MAX: f64 = 5.0;
const SHRINK_MAX: f64 = 0.2;
/// A largest variance beyond which a run stops with [`Error::Diverged`]: a few more steps of
/// growth would overflow.
const DIVERGED: f64 = 1e280;
/// The same, when a step's result is no longer finite at the smallest step (it overflowed).
const DIVERGED_SOON: f64 = 1e150;
/// Smallest admissible relative tolerance (round-off makes smaller ones unreachable).
const RTOL_MIN: f64 = 1e-13;

/// Tolerances and stops of an adaptive run.
#[derive(Clone, Debug, PartialEq)]
pub struct AdaptiveOptions {
    /// Relative tolerance on `K_ij` in units of `√(K_ii K_jj)`.
    pub rtol: f64,
    /// Absolute tolerance on `K_ij` (in the units of `K`).
    pub atol: f64,
    /// The first step to try (default: from the size of `A(t₀)` and the tolerance).
    pub initial_step: Option<f64>,
    /// The largest step (default: the whole run).
    pub max_step: Option<f64>,
    /// Times at which the system is not smooth; steps land on them and never straddle them.
    pub breakpoints: Vec<f64>,
    /// The most steps (accepted and rejected) a run may take before it stops with
    /// [`Error::StepBudget`] (default [`DEFAULT_MAX_STEPS`]): a tolerance a system cannot meet
    /// at a reasonable cost ends the run instead of running on for hours.
    pub max_steps: usize,
}

/// The default step budget of an adaptive run (the paper's 120 s run takes 4,500–7,400 steps).
pub const DEFAULT_MAX_STEPS: usize = 10_000_000;

impl AdaptiveOptions {
    /// Relative tolerance `rtol` and absolute tolerance `atol`, no breakpoints.
    pub fn new(rtol: f64, atol: f64) -> Self {
        Self {
            rtol,
            atol,
            initial_step: None,
            max_step: None,
            breakpoints: Vec::new(),
            max_steps: DEFAULT_MAX_STEPS,
        }
    }

    /// With this step budget (accepted and rejected steps).
    pub fn with_max_steps(mut self, steps: usize) -> Self {
        self.max_steps = steps;
        self
    }

    /// With these breakpoints (any order).
    pub fn with_breakpoints(mut self, breakpoints: Vec<f64>) -> Self {
        self.breakpoints = breakpoints;
        self
    }

    /// With this first step.
    pub fn with_initial_step(mut self, h: f64) -> Self {
        self.initial_step = Some(h);
        self
    }

    /// With this largest step.
    pub fn with_max_step(mut self, h: f64) -> Self {
        self.max_step = Some(h);
        self
    }

    fn validate(&self, t0: f64, t_end: f64) -> Result<()> {
        check::positive("relative tolerance rtol", self.rtol)?;
        check::positive("absolute tolerance atol", self.atol)?;
        if self.rtol < RTOL_MIN {
            return Err(Error::OutOfRange {
                what: "relative tolerance rtol (below round-off)",
                value: self.rtol,
                min: RTOL_MIN,
                max: f64::INFINITY,
            });
        }
        if let Some(h) = self.initial_step {
            check::positive("initial step", h)?;
        }
        if let Some(h) = self.max_step {
            check::positive("largest step", h)?;
            // The smallest step the run can resolve anywhere in [t0, t_end] (the driver's
            // `h_min` at the end time): a smaller largest step would not advance `t`.
            let resolution = TIME_RESOLUTION * t0.abs().max(t_end.abs()).max(t_end - t0);
            if h < resolution {
                return Err(Error::OutOfRange {
                    what: "largest step (below the resolution of the time axis over the run: shift the time origin or allow a larger step)",
                    value: h,
                    min: resolution,
                    max: f64::INFINITY,
                });
            }
        }
        check::positive("step budget max_steps", self.max_steps as f64)?;
        for &b in &self.breakpoints {
            if !(b >= t0 && b <= t_end) {
                return Err(Error::OutOfRange {
                    what: "breakpoint",
                    value: b,
                    min: t0,
                    max: t_end,
                });
            }
        }
        Ok(())
    }
}

/// The error estimate at one observation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ObservationError {
    /// Observation time.
    pub t: f64,
    /// Scaled error norm (≤ 1) of the accepted step that ended at `t` (0 at the start).
    pub last_step: f64,
    /// Sum of the local error estimates `max_ij |Δ_ij|` of all accepted steps up to `t`, in
    /// the units of `K`: a bound on the global error that ignores the damping of earlier
    /// errors by the system (so usually far above the actual error).
    pub accumulated: f64,
}

/// Statistics of an adaptive run.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct AdaptiveStats {
    /// Accepted steps.
    pub accepted: usize,
    /// Rejected step attempts.
    pub rejected: usize,
    /// Evaluations of the system's matrices (`A`, `B`, `W` at one time).
    pub evaluations: usize,
    /// Breakpoints inside the run that steps landed on (the options' and the system's own,
    /// [`LinearSystem::breakpoints`], counted once each).
    pub breakpoints: usize,
    /// The error estimate at each observation, in time order.
    pub observations: Vec<ObservationError>,
}

/// The adaptive propagator: [`Magnus6`] steps with their embedded fourth-order estimate
/// `Δ = δY + δX K₁ + K₁ δXᵀ` (from `δΩ = Ω⁽⁶⁾ − Ω⁽⁴⁾` with its quadrature term), the norm
/// `e₄ = max_ij |Δ_ij| / (atol + rtol √(K_ii K_jj))` mapped to the sixth-order result's error
/// `κ (rtol e₄)^{6/5} / rtol` (tolerance proportional, module notes), a PI step-size controller with
/// rejected-step handling, and steps landing exactly on observation times, on
/// [`AdaptiveOptions::breakpoints`] and on the system's own
/// [`breakpoints`](LinearSystem::breakpoints). See
/// docs/theory.md §14. Holds all workspaces; a run allocates only its list of observation
/// times and its statistics.
///
/// ```
/// use faer::{mat, Mat};
/// use randvib::covariance::{AdaptiveMagnus, AdaptiveOptions, Schedule};
/// use randvib::StateSpace;
/// let sys = StateSpace::new(mat![[-1.0]], mat![[1.0]], mat![[2.0]])?;
/// let mut k = Mat::<f64>::zeros(1, 1);
/// let mut seen = Vec::new();
/// let stats = AdaptiveMagnus::new(&sys)?.propagate(
///     &sys, 0.0, 4.0, k.as_mut(), &Schedule::EverySeconds(1.0),
///     &AdaptiveOptions::new(1e-8, 1e-12), |_, t, k| seen.push((t, k[(0, 0)])))?;
/// assert_eq!(seen.iter().map(|v| v.0).collect::<Vec<_>>(), [0.0, 1.0, 2.0, 3.0, 4.0]);
/// assert!((seen[4].1 - (1.0 - (-8.0f64).exp())).abs() < 1e-12);
/// assert_eq!(stats.observations.len(), 5);
/// # Ok::<(), randvib::Error>(())
/// ```
pub struct AdaptiveMagnus {
    n: usize,
    stepper: Magnus6,
    full: Mat<f64>,
    half: Mat<f64>,
}

/// Outcome of one attempted step.
#[derive(Clone, Copy)]
enum Attempt {
    /// Scaled error norm and `max |Δ|`.
    Done(f64, f64),
    /// The step left the positive semidefinite cone.
    LostPositivity,
    /// The step's result (or the system within the step) was not finite.
    NonFinite,
}

impl AdaptiveMagnus {
    /// An adaptive propagator for `system`.
    ///
    /// # Errors
    /// As [`Magnus6::new`].
    pub fn new<S: LinearSystem + ?Sized>(system: &S) -> Result<Self> {
        let n = system.state_dim();
        Ok(Self {
            n,
            stepper: Magnus6::new(system)?.with_quadrature_estimate(),
            full: Mat::zeros(n, n),
            half: Mat::zeros(n, n),
        })
    }

    /// Propagates the covariance in `k` from `t0` to `t_end`, calling
    /// `observer(index, t, k)` at the times `schedule` selects (`index` counts the
    /// observations). Steps land exactly on every observation time. On return `k` holds
    /// `K(t_end)`; on an error it holds the covariance at the last accepted time, and every
    /// observation before it has been delivered.
    ///
    /// # Errors
    /// [`Error::NonPositive`] for non-positive or non-finite tolerances or step limits, or
    /// `t_end ≤ t0`; [`Error::OutOfRange`] for an `rtol` below 10⁻¹³, a breakpoint or an
    /// observation time outside `[t0, t_end]`; [`Error::Incompatible`] for
    /// [`Schedule::EverySteps`] (an adaptive run has no grid); the checks of `K(0)` of
    /// [`propagate`](super::propagate); [`Error::StepSizeUnderflow`] naming the time when the
    /// tolerance cannot be met with a resolvable step; [`Error::Diverged`] naming the time
    /// when the covariance grows towards overflow (the system is unstable there);
    /// [`Error::StepBudget`] when [`AdaptiveOptions::max_steps`] steps did not reach the end;
    /// [`Error::SystemNotFinite`] naming the time at which the system is not finite; and the
    /// stepper's errors.
    #[allow(clippy::too_many_arguments)]
    pub fn propagate<S, O, R>(
        &mut self,
        system: &S,
        t0: f64,
        t_end: f64,
        k: MatMut<'_, f64>,
        schedule: &Schedule,
        options: &AdaptiveOptions,
        mut observer: O,
    ) -> Result<AdaptiveStats>
    where
        S: LinearSystem + ?Sized,
        O: FnMut(usize, f64, MatRef<'_, f64>) -> R,
        R: Observed,
    {
        let mut k = k;
        check::finite("start time t0", t0)?;
        check::finite("end time", t_end)?;
        check::positive("duration t_end − t0", t_end - t0)?;
        options.validate(t0, t_end)?;
        self.stepper.forget_ends();
        let n = self.n;
        check::shape("initial covariance K(0)", k.as_ref(), n, n)?;
        check::psd("initial covariance K(0)", k.as_ref())?;
        if let Schedule::EverySteps(_) = schedule {
            return Err(Error::Incompatible {
                what: "Schedule::EverySteps in an adaptive run",
                hint: "an adaptive run has no grid steps: use Schedule::EverySeconds, Schedule::Times or Schedule::End",
            });
        }
        let span = t_end - t0;
        let times = schedule.times(&TimeGrid::spanning(t0, t_end, span)?)?;
        // Breakpoints inside the run: the user's and the system's own
        // (`LinearSystem::breakpoints`, e.g. the kinks of a piecewise linear speed).
        let mut breakpoints: Vec<f64> = options
            .breakpoints
            .iter()
            .copied()
            .chain(system.breakpoints())
            .filter(|&b| b > t0 && b < t_end)
            .collect();
        breakpoints.sort_by(f64::total_cmp);
        breakpoints.dedup_by(|a, b| (*a - *b).abs() <= 1e-12 * span);
        // Stops: observation times, breakpoints and the end, sorted and distinct.
        let mut stops: Vec<f64> = times
            .iter()
            .copied()
            .chain(breakpoints.iter().copied())
            .filter(|&s| s > t0)
            .chain(std::iter::once(t_end))
            .map(|s| s.min(t_end))
            .collect();
        stops.sort_by(f64::total_cmp);
        stops.dedup_by(|a, b| (*a - *b).abs() <= 1e-12 * span);

        let mut stats = AdaptiveStats {
            breakpoints: breakpoints.len(),
            observations: Vec::with_capacity(times.len()),
            ..AdaptiveStats::default()
        };
        let evaluations_before = self.stepper.evaluations();
        let tol_match = 1e-9 * span;
        let mut next_obs = 0;
        let mut accumulated = 0.0;
        // Observations at the start.
        while next_obs < times.len() && times[next_obs] <= t0 + tol_match {
            observer(next_obs, times[next_obs], k.as_ref()).into_result()?;
            stats.observations.push(ObservationError {
                t: times[next_obs],
                last_step: 0.0,
                accumulated: 0.0,
            });
            next_obs += 1;
        }

        // The local tolerance is the requested one (module notes: local extrapolation).
        let (rtol, atol) = (options.rtol, options.atol);
        let h_max = options.max_step.unwrap_or(span).min(span);
        let mut h = match options.initial_step {
            Some(h) => h,
            None => self.initial_step(system, t0, span, options.rtol)?,
        }
        .min(h_max);
        let mut t = t0;
        let mut err_prev = 1e-4f64;
        let mut previous_variance = largest_variance(k.as_ref());
        let mut rejected_last = false;
        for &stop in &stops {
            while t < stop {
                if stats.accepted + stats.rejected >= options.max_steps {
                    stats.evaluations = self.stepper.evaluations() - evaluations_before;
                    return Err(Error::StepBudget {
                        t,
                        budget: options.max_steps,
                    });
                }
                let h_min = TIME_RESOLUTION * t.abs().max(span);
                let remaining = stop - t;
                // Land on the stop: stretch by up to 10 %, or halve the remainder rather than
                // leave a sliver.
                let (h_try, lands) = if h * 1.1 >= remaining {
                    (remaining, true)
                } else if 2.0 * h > remaining {
                    (0.5 * remaining, false)
                } else {
                    (h, false)
                };
                let attempt = self.attempt(system, t, h_try, k.as_ref(), rtol, atol)?;
                let (err, delta, failure) = match attempt {
                    Attempt::Done(err, delta) => (err, delta, None),
                    Attempt::LostPositivity => (
                        f64::INFINITY,
                        f64::INFINITY,
                        Some("the steps keep leaving the positive semidefinite cone"),
                    ),
                    Attempt::NonFinite => (
                        f64::INFINITY,
                        f64::INFINITY,
                        Some(
                            "the step's result is not finite: the system is not finite there, or its exponential overflows",
                        ),
                    ),
                };
                if err <= 1.0 {
                    stats.accepted += 1;
                    accumulated += delta;
                    t = if lands { stop } else { t + h_try };
                    copy_mat(k.as_mut(), self.half.as_ref());
                    let variance = largest_variance(k.as_ref());
                    // Large and growing: a large covariance that decays (a start near the
                    // edge of the range, a huge noise intensity) is not a divergence.
                    let growing = variance > previous_variance;
                    previous_variance = variance;
                    if variance > DIVERGED && growing {
                        stats.evaluations = self.stepper.evaluations() - evaluations_before;
                        return Err(Error::Diverged { t, variance });
                    }
                    // PI controller.
                    let e = err.max(1e-10);
                    let k5 = (ORDER + 1) as f64;
                    let mut fac = SAFETY * e.powf(-0.7 / k5) * err_prev.powf(0.4 / k5);
                    fac = fac.clamp(SHRINK_MAX, GROW_MAX);
                    if rejected_last {
                        fac = fac.min(1.0);
                    }
                    err_prev = e.max(1e-4);
                    rejected_last = false;
                    // A step shortened to land on a stop does not shrink the controller's
                    // proposal.
                    h = if h_try < h {
                        h.max(h_try * fac)
                    } else {
                        h_try * fac
                    }
                    .min(h_max);
                    while next_obs < times.len() && times[next_obs] <= t + tol_match {
                        observer(next_obs, times[next_obs], k.as_ref()).into_result()?;
                        stats.observations.push(ObservationError {
                            t: times[next_obs],
                            last_step: err,
                            accumulated,
                        });
                        next_obs += 1;
                    }
                } else {
                    stats.rejected += 1;
                    rejected_last = true;
                    let fac = if err.is_finite() {
                        (SAFETY * err.powf(-1.0 / (ORDER + 1) as f64)).clamp(SHRINK_MAX, SAFETY)
                    } else {
                        0.25
                    };
                    h = h_try * fac;
                    if h < h_min {
                        stats.evaluations = self.stepper.evaluations() - evaluations_before;
                        let variance = largest_variance(k.as_ref());
                        if matches!(attempt, Attempt::NonFinite) && variance > DIVERGED_SOON {
                            return Err(Error::Diverged { t, variance });
                        }
                        return Err(Error::StepSizeUnderflow {
                            t,
                            h,
                            h_min,
                            cause: failure
                                .unwrap_or("the error estimate stays above the tolerance"),
                        });
                    }
                }
            }
        }
        stats.evaluations = self.stepper.evaluations() - evaluations_before;
        Ok(stats)
    }

    /// One attempted step: `half` ← one [`Magnus6`] step of `h` from `k`, `full` ← its
    /// embedded estimate `δK`; the scaled norm of `δK` and `max |δK|`.
    fn attempt<S: LinearSystem + ?Sized>(
        &mut self,
        system: &S,
        t: f64,
        h: f64,
        k: MatRef<'_, f64>,
        rtol: f64,
        atol: f64,
    ) -> Result<Attempt> {
        copy_mat(self.half.as_mut(), k);
        match self.stepper.step(system, t, h, self.half.as_mut()) {
            Ok(()) => {}
            Err(Error::LostPositivity { .. }) => return Ok(Attempt::LostPositivity),
            Err(Error::NonFinite { .. }) => return Ok(Attempt::NonFinite),
            Err(e) => return Err(e),
        }
        self.stepper.estimate_into(&self.half, &mut self.full);
        let n = self.n;
        let (mut err, mut delta) = (0.0f64, 0.0f64);
        // `max` drops a NaN: a NaN entry of the estimate is caught here instead.
        let mut nan = false;
        for j in 0..n {
            let sj = k[(j, j)].abs().max(self.half[(j, j)].abs());
            for i in j..n {
                let si = k[(i, i)].abs().max(self.half[(i, i)].abs());
                let d = self.full[(i, j)].abs();
                nan |= d.is_nan();
                delta = delta.max(d);
                // √K_ii √K_jj: the product of the variances over- or underflows beyond
                // 1e±154.
                err = err.max(d / (atol + rtol * (si.sqrt() * sj.sqrt())));
            }
        }
        if nan || !err.is_finite() {
            return Ok(Attempt::NonFinite);
        }
        Ok(Attempt::Done(sixth_order_norm(err, rtol), delta))
    }

    /// A first step from the size of `A(t0)`: `‖A h‖ ≈ rtol^{1/6}`, within the run.
    fn initial_step<S: LinearSystem + ?Sized>(
        &self,
        system: &S,
        t0: f64,
        span: f64,
        rtol: f64,
    ) -> Result<f64> {
        let mut a = Mat::<f64>::zeros(self.n, self.n);
        system.drift_into(t0, a.as_mut());
        check::finite_mat("drift A(t0)", a.as_ref())?;
        let norm = check::max_abs(a.as_ref()) * self.n as f64;
        let h = rtol.powf(1.0 / (ORDER + 1) as f64) / norm.max(f64::MIN_POSITIVE);
        Ok(h.min(0.01 * span).max(1e-6 * span))
    }
}

/// The scaled norm the controller works on, from the scaled norm `err4` of the embedded
/// fourth-order difference (module notes): with `ρ = rtol · err4` the difference in units of
/// the scale `atol/rtol + √(K_ii K_jj)`, `err6 = κ ρ^{6/5} / rtol`.
#[inline]
fn sixth_order_norm(err4: f64, rtol: f64) -> f64 {
    MAP_FACTOR * (rtol * err4).powf(MAP_EXPONENT) / rtol
}

/// The largest diagonal entry of `k`.
fn largest_variance(k: MatRef<'_, f64>) -> f64 {
    (0..k.nrows()).map(|i| k[(i, i)]).fold(0.0, f64::max)
}

/// Convenience: [`AdaptiveMagnus::propagate`] with a propagator built for `system`.
///
/// # Errors
/// As [`AdaptiveMagnus::new`] and [`AdaptiveMagnus::propagate`].
#[allow(clippy::too_many_arguments)]
pub fn propagate_adaptive<S, O, R>(
    system: &S,
    t0: f64,
    t_end: f64,
    k: MatMut<'_, f64>,
    schedule: &Schedule,
    options: &AdaptiveOptions,
    observer: O,
) -> Result<AdaptiveStats>
where
    S: LinearSystem + ?Sized,
    O: FnMut(usize, f64, MatRef<'_, f64>) -> R,
    R: Observed,
{
    AdaptiveMagnus::new(system)?.propagate(system, t0, t_end, k, schedule, options, observer)
}
