//! The time spine: grids, observation schedules, observers and the one propagation loop that
//! covariance, mean and Monte Carlo runs share.
//!
//! A run advances a state `x` over a [`TimeGrid`] `t_i = t_0 + i h`. A [`Schedule`] names the
//! times at which an observer sees the state; the loop (`for_each_chunk`, crate-internal) turns
//! grid and observation times into one sequence of steps:
//!
//! - an observation time within $10^{-9} h$ of a grid point is taken at that grid point (as
//!   is one between the exact grid time `t0 + i·h` and its rounded value, which `time(i)`
//!   and [`Schedule::EverySteps`] report);
//! - an observation time between grid points is **landed on exactly**: the step it falls in
//!   is split in two, `[t_i, t_obs]` and `[t_obs, t_{i+1}]`, and the grid continues unchanged
//!   afterwards (the split never shifts later grid points);
//! - every other step has length exactly `h`, so time-invariant systems reuse one cached
//!   factorization.
//!
//! **Resolution.** A grid's step must be resolvable on its time axis: every constructor
//! refuses `h < 10³ ε max(|t0|, |t_end|)` (the floor the adaptive driver puts under its steps),
//! so the rounding of any grid time is below 10⁻³ of a step. The step sequence advances by
//! offsets from `t0` (whole steps of exactly `h`, split steps measured from `t0`), so the
//! duration integrated to a grid point `i` is `i·h` and to an observation time `t` is
//! `t − t0`, and a run takes exactly [`TimeGrid::steps`] grid steps. Start times far from zero
//! (a date in seconds, say) are best shifted: measure time from `t0 = 0`.
//!
//! The observer receives the time **as requested** (`3.3`, not `3.3000000000000003`), so a
//! history keyed by time returns the times the user asked for.
//!
//! ## Observers
//! Every run hands its state to an observer of one shape, `(index, t, value)`:
//! `index` is the grid index nearest to `t`, `t` the observation time, `value` a view of the
//! state (`MatRef` of the covariance, `ColRef` of the mean, `&Snapshot` of Monte Carlo
//! statistics). Plain closures work without type annotations; a covariance or mean observer
//! may also return a [`Result`] (see [`Observed`]), whose error stops the run:
//!
//! ```
//! use faer::{mat, Mat};
//! use randvib::covariance::{propagate, Exponential};
//! use randvib::time::{Schedule, TimeGrid};
//! use randvib::StateSpace;
//! let sys = StateSpace::new(mat![[-1.0]], mat![[1.0]], mat![[2.0]])?;
//! let grid = TimeGrid::new(0.0, 0.1, 20)?;
//! let mut k = Mat::<f64>::zeros(1, 1);
//! let mut seen = Vec::new();
//! propagate(&sys, &mut Exponential::new(&sys)?, &grid, k.as_mut(),
//!           &Schedule::Times(vec![0.25, 1.0]), |i, t, k| seen.push((i, t, k[(0, 0)])))?;
//! assert_eq!((seen[0].0, seen[0].1), (3, 0.25)); // landed exactly on 0.25, nearest index 3
//! assert!((seen[1].2 - (1.0 - (-2.0f64).exp())).abs() < 1e-12);
//! # Ok::<(), randvib::Error>(())
//! ```

use crate::check;
use crate::error::{Error, Result};
use std::ops::Range;

/// Most steps a grid accepts: the crate's shared loop cap [`check::MAX_COUNT`] (10⁹; a larger
/// count is a mistyped step, and would run for hours).
const MAX_STEPS: f64 = check::MAX_COUNT as f64;
/// Most observation times a [`Schedule`] generates (10⁸: 800 MB of times alone; a larger count
/// is a mistyped interval). Observation times are materialized, so this cap, not the grid's,
/// bounds the memory a schedule takes.
pub const MAX_OBSERVATIONS: usize = 100_000_000;
/// Relative tolerance, in units of `h`, for matching a time to a grid point.
pub(crate) const TIME_RTOL: f64 = 1e-9;
/// Smallest step a grid accepts, relative to `max(|t0|, |t_end|)`: `10³ ε`, as the adaptive
/// driver's floor. A grid time `t0 + i·h` is rounded by up to `ε max(|t0|, |t_end|)`, so this
/// keeps the times a run reports within 10⁻³ of a step of the times it integrates to.
pub(crate) const TIME_RESOLUTION: f64 = 1e3 * f64::EPSILON;

/// A time grid `t_i = t0 + i h`, `i = 0..=steps`.
///
/// Grids from [`new`](Self::new) and [`spanning`](Self::spanning) are uniform; a grid from
/// [`ending_at`](Self::ending_at) has whole steps of `h` and a last step that ends exactly at
/// the given end time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TimeGrid {
    t0: f64,
    h: f64,
    steps: usize,
    /// The end time of a grid whose last step is set explicitly; `None` for uniform grids.
    end: Option<f64>,
}

impl TimeGrid {
    /// `steps` steps of size `h` from `t0`.
    ///
    /// # Errors
    /// [`Error::NonFinite`] for a non-finite `t0` or an end time `t0 + steps·h` that
    /// overflows, [`Error::NonPositive`] for a non-positive or non-finite `h`,
    /// [`Error::OutOfRange`] for more than 10⁹ steps or for a step the time axis cannot
    /// resolve, `h < 10³ ε max(|t0|, |t_end|)` (see the [module notes](crate::time): shift
    /// the time origin towards 0).
    pub fn new(t0: f64, h: f64, steps: usize) -> Result<Self> {
        check::finite("start time t0", t0)?;
        check::positive("step h", h)?;
        check_step_count(steps as f64)?;
        let t_end = t0 + steps as f64 * h;
        check::finite("end time t0 + steps·h", t_end)?;
        check_resolution(h, t0, t_end)?;
        Ok(Self {
            t0,
            h,
            steps,
            end: None,
        })
    }

    /// The grid from `t0` to `t_end` with steps as close to `h` as divide the interval
    /// evenly: `steps = round((t_end − t0)/h)` (at least 1) and the step adjusted to
    /// `(t_end − t0)/steps`.
    ///
    /// # Errors
    /// As [`TimeGrid::new`], [`Error::NonPositive`] if `t_end <= t0` (or the duration
    /// overflows), [`Error::OutOfRange`] for more than 10⁹ steps or for an adjusted step the
    /// time axis cannot resolve (as [`TimeGrid::new`]).
    pub fn spanning(t0: f64, t_end: f64, h: f64) -> Result<Self> {
        check::finite("start time t0", t0)?;
        check::finite("end time", t_end)?;
        check::positive("step h", h)?;
        check::positive("duration t_end − t0", t_end - t0)?;
        let steps = ((t_end - t0) / h).round().max(1.0);
        check_step_count(steps)?;
        let steps = steps as usize;
        Self::new(t0, (t_end - t0) / steps as f64, steps)
    }

    /// Steps of exactly `h` from `t0`, the last one ending exactly at `t_end`: shorter than
    /// `h`, or longer by at most 10⁻⁹ h when `t_end` is (nearly) a grid point.
    ///
    /// # Errors
    /// As [`TimeGrid::spanning`].
    pub fn ending_at(t0: f64, t_end: f64, h: f64) -> Result<Self> {
        check::finite("start time t0", t0)?;
        check::finite("end time", t_end)?;
        check::positive("step h", h)?;
        let duration = t_end - t0;
        check::positive("duration t_end − t0", duration)?;
        let tol = TIME_RTOL * h;
        let estimate = ((duration - tol) / h).ceil().max(1.0);
        check_step_count(estimate)?;
        check_resolution(h, t0, t_end)?;
        // The smallest k ≥ 1 with the offset k h at or past t_end − t0 − tol, in the offsets
        // the step loop uses (so the last step, from offset (k − 1) h to t_end − t0, is not
        // empty even where the subtraction of tol rounds away).
        let past = |k: usize| k as f64 * h >= duration - tol;
        let mut steps = estimate as usize;
        while steps > 1 && past(steps - 1) {
            steps -= 1;
        }
        while !past(steps) {
            steps += 1;
        }
        Ok(Self {
            t0,
            h,
            steps,
            end: Some(t_end),
        })
    }

    /// Start time.
    pub fn t0(&self) -> f64 {
        self.t0
    }

    /// Step size (of every whole step).
    pub fn h(&self) -> f64 {
        self.h
    }

    /// Number of steps.
    pub fn steps(&self) -> usize {
        self.steps
    }

    /// End time (`t0 + steps·h` for a uniform grid).
    pub fn t_end(&self) -> f64 {
        self.time(self.steps)
    }

    /// Time of grid point `i`.
    pub fn time(&self, i: usize) -> f64 {
        match self.end {
            Some(end) if i >= self.steps => end,
            _ => self.t0 + i as f64 * self.h,
        }
    }

    /// Index of the grid point nearest to `t`.
    ///
    /// # Errors
    /// [`Error::OutOfRange`] if `t` lies outside `[t0, t_end]` by more than half a step.
    pub fn index_of(&self, t: f64) -> Result<usize> {
        let x = (t - self.t0) / self.h;
        if !x.is_finite() || x < -0.5 || x > self.steps as f64 + 0.5 {
            return Err(Error::OutOfRange {
                what: "observation time",
                value: t,
                min: self.t0,
                max: self.t_end(),
            });
        }
        Ok(self.nearest_index(t))
    }

    /// The grid index nearest to `t`, clamped to the grid.
    pub(crate) fn nearest_index(&self, t: f64) -> usize {
        let x = ((t - self.t0) / self.h).round();
        if x.is_nan() || x <= 0.0 {
            0
        } else {
            (x as usize).min(self.steps)
        }
    }

    /// Tolerance for matching a time to a grid point.
    pub(crate) fn tol(&self) -> f64 {
        TIME_RTOL * self.h
    }
}

/// Refuses a step `h` below the resolution of the time axis from `t0` to `t_end`,
/// `10³ ε max(|t0|, |t_end|)`: its grid times `t0 + i·h` would be rounded by a sizeable
/// fraction of a step (or collapse onto each other), so the times a run reports and the
/// duration it integrates would disagree.
fn check_resolution(h: f64, t0: f64, t_end: f64) -> Result<()> {
    let h_min = TIME_RESOLUTION * t0.abs().max(t_end.abs());
    if h < h_min {
        return Err(Error::OutOfRange {
            what: "step h (below the resolution of the time axis, 10³ ε max(|t0|, |t_end|): \
                   shift the time origin, e.g. measure time from t0 = 0, or take a larger step)",
            value: h,
            min: h_min,
            max: f64::INFINITY,
        });
    }
    Ok(())
}

impl TimeGrid {
    /// Offset from `t0` of grid point `i`: `i·h`, or `t_end − t0` for the explicitly placed
    /// end of an [`ending_at`](Self::ending_at) grid.
    fn offset(&self, i: usize) -> f64 {
        match self.end {
            Some(end) if i >= self.steps => end - self.t0,
            _ => i as f64 * self.h,
        }
    }

    /// Checks that the observation time `t` lies in `[t0, t_end]` (within the matching
    /// tolerance).
    pub(crate) fn check_observation(&self, t: f64) -> Result<()> {
        let slack = self.tol();
        if !(t >= self.t0 - slack && t <= self.t_end() + slack) {
            return Err(Error::OutOfRange {
                what: "observation time",
                value: t,
                min: self.t0,
                max: self.t_end(),
            });
        }
        Ok(())
    }
}

fn check_observation_count(count: f64) -> Result<()> {
    if count.is_nan() || count > MAX_OBSERVATIONS as f64 {
        return Err(Error::OutOfRange {
            what: "number of observation times (observe less often: a larger interval)",
            value: count,
            min: 1.0,
            max: MAX_OBSERVATIONS as f64,
        });
    }
    Ok(())
}

fn check_step_count(steps: f64) -> Result<()> {
    if steps.is_nan() || steps > MAX_STEPS {
        return Err(Error::OutOfRange {
            what: "number of steps (t_end − t0)/h (take a larger step h or a shorter run)",
            value: steps,
            min: 1.0,
            max: MAX_STEPS,
        });
    }
    Ok(())
}

/// When a run hands its state to the observer.
#[derive(Clone, Debug, PartialEq)]
pub enum Schedule {
    /// Every `n` grid steps: at grid points `0, n, 2n, …` and at the last point.
    EverySteps(usize),
    /// Every `dt` seconds: at `t0, t0 + dt, t0 + 2 dt, …` and at the end time; times between
    /// grid points are landed on exactly (see the [module notes](crate::time)).
    EverySeconds(f64),
    /// At these times (any order; each distinct time once, in time order); times between
    /// grid points are landed on exactly.
    Times(Vec<f64>),
    /// Only at the end time.
    End,
}

impl Schedule {
    /// The observation times this schedule selects on `grid`, sorted and distinct.
    ///
    /// # Errors
    /// [`Error::NonPositive`] for `EverySteps(0)` or a non-positive `EverySeconds` interval,
    /// [`Error::OutOfRange`] for a time outside the grid or for more than
    /// [`MAX_OBSERVATIONS`] (10⁸) observation times.
    pub fn times(&self, grid: &TimeGrid) -> Result<Vec<f64>> {
        let mut times = match self {
            Schedule::EverySteps(n) => {
                check::positive("observation interval (steps)", *n as f64)?;
                check_observation_count((grid.steps() / *n) as f64 + 2.0)?;
                let mut v: Vec<f64> = (0..=grid.steps())
                    .step_by(*n)
                    .map(|i| grid.time(i))
                    .collect();
                if !grid.steps().is_multiple_of(*n) {
                    v.push(grid.t_end());
                }
                return Ok(v);
            }
            Schedule::EverySeconds(dt) => {
                check::positive("observation interval (seconds)", *dt)?;
                let (t0, t_end, tol) = (grid.t0(), grid.t_end(), grid.tol());
                let count = ((t_end - t0 + tol) / dt).floor();
                check_observation_count(count + 2.0)?;
                let mut v: Vec<f64> = (0..=count as usize)
                    .map(|k| t0 + k as f64 * dt)
                    .filter(|&t| t <= t_end + tol)
                    .collect();
                if v.last().is_none_or(|&t| t < t_end - tol) {
                    v.push(t_end);
                }
                return Ok(v);
            }
            Schedule::Times(ts) => {
                for &t in ts {
                    grid.check_observation(t)?;
                }
                ts.clone()
            }
            Schedule::End => vec![grid.t_end()],
        };
        times.sort_by(f64::total_cmp);
        times.dedup();
        Ok(times)
    }
}

/// What an observer returns: nothing (a plain closure such as `|_, t, k| v.push(t)`) or a
/// [`Result`], whose error stops the run and is returned by it (a recorder that finds a
/// negative variance, say: `|_, t, k| recorder.record(t, k)`).
pub trait Observed {
    /// The observer's verdict: `Ok` to go on, `Err` to stop the run with this error.
    fn into_result(self) -> Result<()>;
}

impl Observed for () {
    fn into_result(self) -> Result<()> {
        Ok(())
    }
}

impl Observed for Result<()> {
    fn into_result(self) -> Result<()> {
        self
    }
}

/// Whether two times are the same instant for a step of size `h` (the end of the previous
/// step recognised as this step's start).
pub(crate) fn same_time(a: f64, b: f64, h: f64) -> bool {
    (a - b).abs()
        <= 1e-9 * h.abs().max(f64::MIN_POSITIVE) + 4.0 * f64::EPSILON * a.abs().max(b.abs())
}

/// A one-step time-integration scheme's identity: what every stepper reports, whatever
/// system it steps.
///
/// The supertrait of [`CovarianceSolver`](crate::covariance::CovarianceSolver) and
/// [`MeanSolver`](crate::mean::MeanSolver); it is not generic, so `name()` and `order()`
/// need no type annotations on a concrete stepper:
///
/// ```
/// use faer::mat;
/// use randvib::covariance::{CovarianceSolver, CrankNicolson};
/// use randvib::time::Stepper;
/// use randvib::StateSpace;
/// let sys = StateSpace::new(mat![[-1.0]], mat![[1.0]], mat![[2.0]])?;
/// let cn = CrankNicolson::new(&sys)?;
/// assert_eq!((cn.name(), cn.order()), ("crank-nicolson", 2));
/// // Still object-safe: a boxed stepper chosen at run time reports the same.
/// let boxed: Box<dyn CovarianceSolver<StateSpace>> = Box::new(cn);
/// assert_eq!((boxed.name(), boxed.order()), ("crank-nicolson", 2));
/// # Ok::<(), randvib::Error>(())
/// ```
pub trait Stepper {
    /// A short human-readable name of the scheme (for logs and bench ids).
    fn name(&self) -> &'static str;

    /// The scheme's order of accuracy for time-varying systems.
    fn order(&self) -> u32;
}

impl<T: Stepper + ?Sized> Stepper for Box<T> {
    fn name(&self) -> &'static str {
        (**self).name()
    }

    fn order(&self) -> u32 {
        (**self).order()
    }
}

/// One step of a run, from `t` to `t + h`; the observations `obs` (indices into the run's
/// sorted observation times) fall at its end.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Step {
    pub t: f64,
    pub h: f64,
    pub obs: Range<usize>,
}

/// The step sequence of a run: the grid, with steps split at observation times between grid
/// points (see the module notes). Generated lazily; cheap per step.
///
/// It advances by offsets from `t0` (`i·h` at grid point `i`, `t − t0` at an observation
/// time `t`), not by differences of rounded times: step lengths add up to the offset reached,
/// a step is split only where both parts have positive length in these offsets, and it stops
/// after exactly `grid.steps()` grid steps.
pub(crate) struct Steps<'a> {
    grid: TimeGrid,
    tol: f64,
    times: &'a [f64],
    /// Grid points passed.
    k: usize,
    /// The time reached (a grid time `t0 + k·h` or an observation time).
    t: f64,
    /// Its offset from `t0`.
    offset: f64,
    next_obs: usize,
    prev_on_grid: bool,
    /// Largest number of observation times within `2 tol` (plus the rounding of a grid time)
    /// of each other: a step collects every time within `tol` of its end.
    max_same: usize,
    /// The observations at the start time.
    initial: Range<usize>,
}

impl<'a> Steps<'a> {
    /// The steps over `grid` observing at the sorted `times` (duplicates allowed).
    pub fn new(grid: &TimeGrid, times: &'a [f64]) -> Self {
        let tol = grid.tol();
        let t0 = grid.t0();
        // A step to a grid point also collects the times up to that point as rounded.
        let window = 2.0 * tol + 4.0 * f64::EPSILON * t0.abs().max(grid.t_end().abs());
        let mut max_same = 1;
        let mut lo = 0;
        for hi in 0..times.len() {
            while (times[hi] - t0) - (times[lo] - t0) > window {
                lo += 1;
            }
            max_same = max_same.max(hi - lo + 1);
        }
        let mut steps = Self {
            grid: *grid,
            tol,
            times,
            k: 0,
            t: t0,
            offset: 0.0,
            next_obs: 0,
            prev_on_grid: true,
            max_same,
            initial: 0..0,
        };
        steps.initial = steps.take_observations();
        steps
    }

    /// The observations at the start time (before the first step).
    pub fn initial(&self) -> Range<usize> {
        self.initial.clone()
    }

    /// The largest number of observations a single step can carry.
    pub fn max_same(&self) -> usize {
        self.max_same
    }

    /// The time reached so far.
    pub fn time(&self) -> f64 {
        self.t
    }

    /// The observations at the current time not yet handed out.
    fn take_observations(&mut self) -> Range<usize> {
        let lo = self.next_obs;
        while let Some(&t_obs) = self.times.get(self.next_obs) {
            if !(t_obs <= self.t || t_obs - self.grid.t0 <= self.offset + self.tol) {
                break;
            }
            self.next_obs += 1;
        }
        lo..self.next_obs
    }
}

impl Iterator for Steps<'_> {
    type Item = Step;

    fn next(&mut self) -> Option<Step> {
        if self.k >= self.grid.steps {
            return None;
        }
        let last = self.k + 1 == self.grid.steps;
        let mut target = self.grid.time(self.k + 1);
        let mut target_offset = self.grid.offset(self.k + 1);
        let mut on_grid = true;
        if let Some(&t_obs) = self.times.get(self.next_obs) {
            // Split at t_obs if it lies before the grid point both as an offset (so both
            // parts are non-empty) and as a time (a time at or past the grid point as rounded,
            // `t0 + (k + 1)·h`, is that grid point: no sliver step for `EverySteps`).
            let obs_offset = t_obs - self.grid.t0;
            if obs_offset < target_offset - self.tol && t_obs < target {
                (target, target_offset, on_grid) = (t_obs, obs_offset, false);
            }
        }
        let t = self.t;
        // A whole grid step has length exactly h (so time-invariant systems reuse one
        // factorization); the explicitly placed last step of an `ending_at` grid does not.
        let whole = on_grid && self.prev_on_grid && !(last && self.grid.end.is_some());
        let h = if whole {
            self.h()
        } else {
            target_offset - self.offset
        };
        self.prev_on_grid = on_grid;
        self.t = target;
        self.offset = target_offset;
        if on_grid {
            self.k += 1;
        }
        let obs = self.take_observations();
        Some(Step { t, h, obs })
    }
}

impl Steps<'_> {
    fn h(&self) -> f64 {
        self.grid.h
    }
}

/// Limits of one chunk of steps.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Chunking {
    /// Most steps per chunk.
    pub steps: usize,
    /// Most observations per chunk (at least [`Steps::max_same`]).
    pub observations: usize,
}

/// The propagation loop: walks the step sequence of `grid` observed at the sorted `times`
/// and hands it to `chunk` in chunks, with the range of observations each carries and the
/// time reached, stopping at the first error. The first call has no steps: it carries the
/// observations at the start time (and is skipped if there are none).
///
/// `buffer` holds one chunk; it is refilled in place (allocated once by the caller).
pub(crate) fn for_each_chunk(
    grid: &TimeGrid,
    times: &[f64],
    limits: Chunking,
    buffer: &mut Vec<Step>,
    mut chunk: impl FnMut(&[Step], Range<usize>, f64) -> Result<()>,
) -> Result<()> {
    let mut steps = Steps::new(grid, times);
    let first = steps.initial();
    if !first.is_empty() {
        chunk(&[], first, steps.time())?;
    }
    let max_obs = limits.observations.max(steps.max_same());
    loop {
        buffer.clear();
        let obs_start = steps.next_obs;
        let mut nobs = 0;
        while buffer.len() < limits.steps.max(1) {
            let Some(step) = steps.next() else {
                break;
            };
            nobs += step.obs.len();
            buffer.push(step);
            if nobs + steps.max_same() > max_obs {
                break;
            }
        }
        if buffer.is_empty() {
            return Ok(());
        }
        chunk(buffer, obs_start..obs_start + nobs, steps.time())?;
    }
}

/// Sequential propagation of one state: `step(state, t, h)` over every step, `observe(index,
/// t, state)` at every observation time (the requested time and its nearest grid index).
pub(crate) fn propagate<X: ?Sized>(
    grid: &TimeGrid,
    times: &[f64],
    state: &mut X,
    mut step: impl FnMut(&mut X, f64, f64) -> Result<()>,
    mut observe: impl FnMut(usize, f64, &X) -> Result<()>,
) -> Result<()> {
    let mut buffer = Vec::with_capacity(SEQUENTIAL_CHUNK);
    let limits = Chunking {
        steps: SEQUENTIAL_CHUNK,
        observations: usize::MAX,
    };
    for_each_chunk(grid, times, limits, &mut buffer, |steps, obs, _| {
        if steps.is_empty() {
            for &t in &times[obs] {
                observe(grid.nearest_index(t), t, state)?;
            }
        }
        for s in steps {
            step(state, s.t, s.h)?;
            for &t in &times[s.obs.clone()] {
                observe(grid.nearest_index(t), t, state)?;
            }
        }
        Ok(())
    })
}

/// Steps per chunk of a sequential run (only the buffer size; results do not depend on it).
const SEQUENTIAL_CHUNK: usize = 64;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn steps_split_at_off_grid_observations() {
        let times = [0.0, 0.25, 0.3, 0.3, 1.0];
        let grid = TimeGrid::ending_at(0.0, 1.0, 0.1).unwrap();
        let mut g = Steps::new(&grid, &times);
        assert_eq!(g.initial(), 0..1);
        let segs: Vec<Step> = g.by_ref().collect();
        // 0, .1, .2, [.25 obs], .3 (2 obs), ... , 1.0 (obs)
        assert_eq!(segs.len(), 11);
        assert!((segs[2].h - 0.05).abs() < 1e-15 && segs[2].obs == (1..2));
        assert!((segs[3].h - 0.05).abs() < 1e-12 && segs[3].obs == (2..4));
        assert_eq!(segs[10].obs, 4..5);
        let total: f64 = segs.iter().map(|s| s.h).sum();
        assert!((total - 1.0).abs() < 1e-12);
    }

    #[test]
    fn uniform_grid_steps_are_whole() {
        let grid = TimeGrid::new(0.0, 0.1, 10).unwrap();
        let times = Schedule::EverySteps(4).times(&grid).unwrap();
        assert_eq!(times.len(), 4);
        let steps: Vec<Step> = Steps::new(&grid, &times).collect();
        assert_eq!(steps.len(), 10);
        for (i, s) in steps.iter().enumerate() {
            assert_eq!((s.t, s.h), (grid.time(i), 0.1));
        }
    }

    #[test]
    fn ending_at_counts_like_the_step_loop() {
        for (t_end, h, steps) in [(1.0, 0.1, 10), (0.03, 0.01, 3), (1.05, 0.1, 11)] {
            let g = TimeGrid::ending_at(0.0, t_end, h).unwrap();
            assert_eq!(g.steps(), steps, "{t_end} {h}");
            assert_eq!(g.t_end(), t_end);
        }
    }

    #[test]
    fn every_seconds_lands_on_the_requested_times() {
        let grid = TimeGrid::spanning(0.0, 1.0, 0.03).unwrap();
        let times = Schedule::EverySeconds(0.25).times(&grid).unwrap();
        assert_eq!(times.len(), 5);
        assert_eq!(times[1], 0.25);
    }
}
