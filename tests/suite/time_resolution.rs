//! Steps below the resolution of the time axis, and a noise term that overflows.

use faer::{Mat, MatMut, mat};
use randvib::covariance::{
    AdaptiveOptions, CrankNicolson, Exponential, Schedule, TimeGrid, propagate, propagate_adaptive,
};
use randvib::{Error, LinearSystem, StateSpace, SystemMatrices};

/// y' = w, E[w w] = δ: from K(0) = 0, K(t) = t − t0 exactly (whatever the step).
fn integrator() -> StateSpace {
    StateSpace::new(mat![[0.0]], mat![[1.0]], mat![[1.0]]).unwrap()
}

/// K at every observation of `schedule` for the integrator on `grid` (exponential stepper).
fn integrated(grid: &TimeGrid, schedule: &Schedule) -> Vec<(f64, f64)> {
    let sys = integrator();
    let mut k = Mat::<f64>::zeros(1, 1);
    let mut seen = Vec::new();
    propagate(
        &sys,
        &mut Exponential::new(&sys).unwrap(),
        grid,
        k.as_mut(),
        schedule,
        |_, t, k| seen.push((t, k[(0, 0)])),
    )
    .unwrap();
    seen
}

fn assert_unresolved(result: randvib::Result<TimeGrid>, h: f64, case: &str) {
    match result {
        Err(Error::OutOfRange {
            what, value, min, ..
        }) => {
            assert!(what.starts_with("step h"), "{case}: {what}");
            assert!(what.contains("shift the time origin"), "{case}: {what}");
            assert_eq!(value, h, "{case}");
            assert!(min > h, "{case}: {min}");
        }
        other => panic!("{case}: expected OutOfRange for an unresolvable step, got {other:?}"),
    }
}

/// The review's cases: each step is below the resolution of its time axis (10³ ε |t|), and
/// used to run to a silently wrong duration (K = 1.001 instead of 2 at t0 = 10¹⁶).
#[test]
fn every_constructor_refuses_a_step_the_time_axis_cannot_resolve() {
    let (t0, t_end) = (1e16, 1e16 + 2.0);
    assert_unresolved(TimeGrid::new(t0, 1e-3, 2000), 1e-3, "new at 1e16");
    assert_unresolved(
        TimeGrid::spanning(t0, t_end, 1e-3),
        2.0 / 2000.0,
        "spanning",
    );
    assert_unresolved(TimeGrid::ending_at(t0, t_end, 1e-3), 1e-3, "ending_at");
    assert_unresolved(TimeGrid::new(1e9, 1e-8, 1000), 1e-8, "new at 1e9");
    // Negative times are measured by their magnitude too.
    assert_unresolved(TimeGrid::new(-1e16, 1e-3, 2000), 1e-3, "new at −1e16");
    // The message says what to do.
    let e = TimeGrid::new(t0, 1e-3, 2000).unwrap_err().to_string();
    assert!(e.contains("shift the time origin"), "{e}");
}

/// Just above the threshold (10³ ε · 10⁹ ≈ 2.2e-4 < h = 10⁻³): the run integrates exactly
/// the duration the grid reports, at the end and at observation times between grid points
/// (where the rounding of t0 + i h, up to 6e-8 here, used to leak into the duration).
#[test]
fn a_resolved_step_far_from_zero_integrates_the_exact_duration() {
    let (t0, h) = (1e9, 1e-3);
    let t_end = t0 + 2.0;
    let grids = [
        TimeGrid::new(t0, h, 2000).unwrap(),
        TimeGrid::spanning(t0, t_end, h).unwrap(),
        TimeGrid::ending_at(t0, t_end, h).unwrap(),
    ];
    for grid in &grids {
        assert_eq!(grid.steps(), 2000, "{grid:?}");
        assert_eq!(grid.t_end(), t_end, "{grid:?}");
        let seen = integrated(grid, &Schedule::End);
        assert_eq!(seen.len(), 1);
        assert_eq!(seen[0].0, t_end);
        assert!(
            (seen[0].1 - 2.0).abs() <= 1e-12 * 2.0,
            "{grid:?}: K = {}",
            seen[0].1
        );

        // Off-grid observation times (exactly representable: t − t0 is exact).
        let times: Vec<f64> = [0.1234567, 0.5000003, 1.2345678, 1.9999]
            .iter()
            .map(|d| t0 + d)
            .collect();
        let seen = integrated(grid, &Schedule::Times(times.clone()));
        assert_eq!(seen.len(), times.len());
        for (&(t, k), &want) in seen.iter().zip(&times) {
            assert_eq!(t, want, "observed as requested");
            let d = t - t0;
            assert!(
                (k - d).abs() <= 1e-12 * d,
                "{grid:?}: K({t}) = {k}, want {d}"
            );
        }
    }
}

/// `ending_at` reports the steps a run takes, also when `t_end − tol` rounds to `t_end` (a
/// long grid from 0, or a short one far from 0): it used to count one step more than the
/// run took.
#[test]
fn ending_at_reports_the_steps_a_run_takes() {
    let g = TimeGrid::ending_at(0.0, 33_554_432.0, 1.0).unwrap(); // 2²⁵ steps of 1
    assert_eq!(g.steps(), 1 << 25);
    assert_eq!(g.t_end(), 33_554_432.0);
    let g = TimeGrid::ending_at(1e9, 1e9 + 2.0, 1e-3).unwrap();
    assert_eq!(g.steps(), 2000);
    // Every 100th grid point is observed, the last at t_end, with K = i h.
    let seen = integrated(&g, &Schedule::EverySteps(100));
    assert_eq!(seen.len(), 21);
    assert_eq!(seen[20].0, 1e9 + 2.0);
    for (i, &(t, k)) in seen.iter().enumerate() {
        assert_eq!(t, g.time(100 * i));
        assert!((k - 0.1 * i as f64).abs() <= 1e-12, "K({t}) = {k}");
    }
}

/// An ordinary grid from 0 keeps its counts, times, tolerance-free landing and results
/// (a regression guard: this passed before the fix too).
#[test]
fn an_ordinary_grid_is_unchanged() {
    let g = TimeGrid::new(0.0, 0.1, 10).unwrap();
    assert_eq!(
        (g.steps(), g.t_end(), g.time(3)),
        (10, 0.1 * 10.0, 3.0 * 0.1)
    );
    let g2 = TimeGrid::ending_at(0.0, 1.05, 0.1).unwrap();
    assert_eq!((g2.steps(), g2.t_end(), g2.h()), (11, 1.05, 0.1));
    let g3 = TimeGrid::spanning(0.0, 1.0, 0.03).unwrap();
    assert_eq!(g3.steps(), 33);
    // The module example: landed exactly on 0.25 (nearest index 3), K(1) = 1 − e^{−2}.
    let sys = StateSpace::new(mat![[-1.0]], mat![[1.0]], mat![[2.0]]).unwrap();
    let mut k = Mat::<f64>::zeros(1, 1);
    let mut seen = Vec::new();
    propagate(
        &sys,
        &mut Exponential::new(&sys).unwrap(),
        &g,
        k.as_mut(),
        &Schedule::Times(vec![0.25, 1.0]),
        |i, t, k| seen.push((i, t, k[(0, 0)])),
    )
    .unwrap();
    assert_eq!((seen[0].0, seen[0].1), (3, 0.25));
    assert!((seen[0].2 - (1.0 - (-0.5f64).exp())).abs() < 1e-12);
    assert!((seen[1].2 - (1.0 - (-2.0f64).exp())).abs() < 1e-12);
    // A tiny step on a grid from 0 is not a resolution problem (only the step cap applies).
    assert!(TimeGrid::spanning(0.0, 1.0, 1e-9).is_ok());
    assert!(TimeGrid::new(1e300, 1e290, 1000).is_ok());
}

/// y' = −y + B(t) w with W = 1 and B(t) = 1 before t = 1.3, 10²⁰⁰ from then on: B and W are
/// finite, but Q = B W Bᵀ = 10⁴⁰⁰ overflows.
struct OverflowingNoise;

impl LinearSystem for OverflowingNoise {
    fn state_dim(&self) -> usize {
        1
    }
    fn noise_dim(&self) -> usize {
        1
    }
    fn drift_into(&self, _t: f64, mut a: MatMut<'_, f64>) {
        a[(0, 0)] = -1.0;
    }
    fn diffusion_into(&self, t: f64, mut b: MatMut<'_, f64>) {
        b[(0, 0)] = if t >= 1.3 { 1e200 } else { 1.0 };
    }
    fn noise_intensity_into(&self, mut w: MatMut<'_, f64>) {
        w[(0, 0)] = 1.0;
    }
}

fn assert_q_not_finite(result: randvib::Result<()>, t_min: f64, t_max: f64, case: &str) -> f64 {
    match result {
        Err(Error::SystemNotFinite { what, t, value, .. }) => {
            assert!(
                what.starts_with("noise term Q(t) = B W Bᵀ"),
                "{case}: {what}"
            );
            assert!((t_min..=t_max).contains(&t), "{case}: t = {t}");
            assert!(!value.is_finite(), "{case}");
            t
        }
        other => panic!("{case}: expected SystemNotFinite for Q, got {other:?}"),
    }
}

#[test]
fn an_overflowing_noise_term_is_system_not_finite_at_its_time() {
    let sys = OverflowingNoise;
    let mut m = SystemMatrices::for_system(&sys).unwrap();
    m.evaluate(&sys, 1.0).unwrap();
    assert_eq!(m.q[(0, 0)], 1.0);
    let t = assert_q_not_finite(m.evaluate(&sys, 1.3), 1.3, 1.3, "evaluate");
    assert_eq!(t, 1.3);
    // A cache that compares A, B and W does not take the failed evaluation for a valid one.
    assert_q_not_finite(
        m.evaluate_if_changed(&sys, 1.3).map(|_| ()),
        1.3,
        1.3,
        "evaluate_if_changed after the failure",
    );

    // Fixed-step runs stop at the first evaluation at t ≥ 1.3 (the exponential stepper
    // evaluates mid-step, Crank–Nicolson at the step's ends), not later and not vaguely.
    let grid = TimeGrid::new(0.0, 0.1, 20).unwrap();
    let mut k = Mat::<f64>::zeros(1, 1);
    let r = propagate(
        &sys,
        &mut Exponential::new(&sys).unwrap(),
        &grid,
        k.as_mut(),
        &Schedule::End,
        |_, _, _| {},
    );
    assert_q_not_finite(r, 1.3, 1.35 + 1e-12, "exponential");
    let mut k = Mat::<f64>::zeros(1, 1);
    let r = propagate(
        &sys,
        &mut CrankNicolson::new(&sys).unwrap(),
        &grid,
        k.as_mut(),
        &Schedule::End,
        |_, _, _| {},
    );
    assert_q_not_finite(r, 1.3, 1.4 + 1e-12, "crank-nicolson");

    // The adaptive run names the time too, instead of a step-size underflow.
    let mut k = Mat::<f64>::zeros(1, 1);
    let r = propagate_adaptive(
        &sys,
        0.0,
        2.0,
        k.as_mut(),
        &Schedule::End,
        &AdaptiveOptions::new(1e-6, 1e-9),
        |_, _, _| {},
    )
    .map(|_| ());
    assert_q_not_finite(r, 1.3, 2.0, "adaptive");
}
