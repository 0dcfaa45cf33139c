//! A stepper reused with another system of the same size must not reuse the first system's
//! cached matrices or factorizations: its result equals that of a fresh stepper, bit for bit.

use crate::common;

use common::oscillator;
use faer::{Col, Mat, MatMut, mat};
use randvib::covariance::{CovarianceSolver, CrankNicolson, Exponential, ThetaMethod};
use randvib::mean::{ExponentialMean, MeanSolver, Trapezoidal};
use randvib::{FnSystem, LinearSystem, StateSpace};

fn run<S: LinearSystem + ?Sized, C: CovarianceSolver<S>>(
    solver: &mut C,
    sys: &S,
    t0: f64,
) -> Mat<f64> {
    // A non-zero start, so that the drift at the first step's start matters.
    let mut k = mat![[0.1, 0.01], [0.01, 0.2]];
    let h = 0.01;
    for i in 0..200 {
        solver.step(sys, t0 + i as f64 * h, h, k.as_mut()).unwrap();
    }
    k
}

/// Steps `first`, then `second` with the same stepper, and compares with a fresh stepper on
/// `second`.
fn check_reuse<S: LinearSystem, C: CovarianceSolver<S>>(
    make: impl Fn(&S) -> C,
    first: &S,
    second: &S,
    t_second: f64,
) {
    let mut reused = make(first);
    let k_first = run(&mut reused, first, 0.0);
    let k_reused = run(&mut reused, second, t_second);
    let k_fresh = run(&mut make(second), second, t_second);
    assert_ne!(
        k_first, k_fresh,
        "the two systems must differ for the test to mean anything"
    );
    assert_eq!(k_reused, k_fresh);
}

#[test]
fn time_invariant_systems_of_the_same_size() {
    let (a, b) = (oscillator(2.0, 0.05), oscillator(2.5, 0.05));
    for t in [0.0, 2.0] {
        check_reuse(|s| CrankNicolson::new(s).unwrap(), &a, &b, t);
        check_reuse(|s| ThetaMethod::new(s, 1.0).unwrap(), &a, &b, t);
        check_reuse(|s| ThetaMethod::new(s, 0.7).unwrap(), &a, &b, t);
        check_reuse(|s| Exponential::new(s).unwrap(), &a, &b, t);
    }
}

#[test]
fn a_new_system_in_the_same_place_is_noticed() {
    // The usual loop: one stepper, a new system per case, built where the last one was.
    let mut cn = CrankNicolson::new(&oscillator(1.0, 0.1)).unwrap();
    let mut ex = Exponential::new(&oscillator(1.0, 0.1)).unwrap();
    for omega in [1.0, 3.0, 1.5] {
        let sys = oscillator(omega, 0.1);
        assert_eq!(
            run(&mut cn, &sys, 0.0),
            run(&mut CrankNicolson::new(&sys).unwrap(), &sys, 0.0)
        );
        assert_eq!(
            run(&mut ex, &sys, 0.0),
            run(&mut Exponential::new(&sys).unwrap(), &sys, 0.0)
        );
    }
}

type Drift = fn(f64, MatMut<'_, f64>);
type Diffusion = fn(f64, MatMut<'_, f64>);

fn drift_slow(t: f64, mut a: MatMut<'_, f64>) {
    let w2 = 4.0 * (1.0 + 0.2 * t.sin());
    a.copy_from(mat![[0.0, 1.0], [-w2, -0.2]]);
}

fn drift_fast(t: f64, mut a: MatMut<'_, f64>) {
    let w2 = 9.0 * (1.0 + 0.2 * t.cos());
    a.copy_from(mat![[0.0, 1.0], [-w2, -0.3]]);
}

fn diffusion(_t: f64, mut b: MatMut<'_, f64>) {
    b.copy_from(mat![[0.0], [1.0]]);
}

#[test]
fn time_varying_systems_continuing_in_time() {
    // The second system continues exactly where the first stopped (t = 2): the end-of-step
    // matrices of the first must not be taken as the start of the second's first step.
    let first: FnSystem<Drift, Diffusion> = FnSystem::new(
        2,
        1,
        drift_slow as Drift,
        diffusion as Diffusion,
        mat![[1.0]],
    )
    .unwrap();
    let second: FnSystem<Drift, Diffusion> = FnSystem::new(
        2,
        1,
        drift_fast as Drift,
        diffusion as Diffusion,
        mat![[1.0]],
    )
    .unwrap();
    check_reuse(|s| CrankNicolson::new(s).unwrap(), &first, &second, 2.0);
    check_reuse(|s| ThetaMethod::new(s, 1.0).unwrap(), &first, &second, 2.0);
    check_reuse(|s| Exponential::new(s).unwrap(), &first, &second, 2.0);
}

#[test]
fn switching_between_time_invariant_and_time_varying() {
    let lti = oscillator(2.0, 0.1);
    let ltv: FnSystem<Drift, Diffusion> = FnSystem::new(
        2,
        1,
        drift_slow as Drift,
        diffusion as Diffusion,
        mat![[1.0]],
    )
    .unwrap();
    let boxed: [&dyn LinearSystem; 2] = [&lti, &ltv];
    let mut cn = CrankNicolson::new(boxed[0]).unwrap();
    let mut ex = Exponential::new(boxed[0]).unwrap();
    for order in [[0, 1], [1, 0]] {
        for &i in &order {
            let sys = boxed[i];
            assert_eq!(
                run(&mut cn, sys, 0.0),
                run(&mut CrankNicolson::new(sys).unwrap(), sys, 0.0)
            );
            assert_eq!(
                run(&mut ex, sys, 0.0),
                run(&mut Exponential::new(sys).unwrap(), sys, 0.0)
            );
        }
    }
}

fn forced(omega: f64) -> StateSpace {
    oscillator(omega, 0.1)
        .with_forcing(faer::col![0.0, 1.0])
        .unwrap()
}

fn run_mean<S: LinearSystem + ?Sized, M: MeanSolver<S>>(
    solver: &mut M,
    sys: &S,
    t0: f64,
) -> Col<f64> {
    let mut m = faer::col![0.3, -0.2];
    let h = 0.01;
    for i in 0..200 {
        solver.step(sys, t0 + i as f64 * h, h, m.as_mut()).unwrap();
    }
    m
}

#[test]
fn mean_steppers_notice_another_system() {
    let (a, b) = (forced(2.0), forced(2.5));
    for t in [0.0, 2.0] {
        let mut tr = Trapezoidal::new(&a).unwrap();
        let mut ex = ExponentialMean::new(&a).unwrap();
        run_mean(&mut tr, &a, 0.0);
        run_mean(&mut ex, &a, 0.0);
        assert_eq!(
            run_mean(&mut tr, &b, t),
            run_mean(&mut Trapezoidal::new(&b).unwrap(), &b, t)
        );
        assert_eq!(
            run_mean(&mut ex, &b, t),
            run_mean(&mut ExponentialMean::new(&b).unwrap(), &b, t)
        );
    }
}
