//! Mean-response steppers against closed-form SDOF responses.

use faer::{Col, ColMut, MatMut, mat};
use randvib::covariance::{Schedule, TimeGrid};
use randvib::mean::{ExponentialMean, MeanSolver, Trapezoidal, propagate_mean};
use randvib::{Error, FnSystem, LinearSystem, StateSpace};

const OMEGA: f64 = 2.0;
const ZETA: f64 = 0.05;

fn oscillator_with_step(f0: f64) -> StateSpace {
    StateSpace::new(
        mat![[0.0, 1.0], [-OMEGA * OMEGA, -2.0 * ZETA * OMEGA]],
        mat![[0.0], [1.0]],
        mat![[0.0]],
    )
    .unwrap()
    .with_forcing(Col::from_fn(2, |i| if i == 1 { f0 } else { 0.0 }))
    .unwrap()
}

/// Unit-step response from rest: x = (F0/ω²)[1 − e^{−ζωt}(cos ω_d t + ζω/ω_d sin ω_d t)].
fn step_response(f0: f64, t: f64) -> f64 {
    let wd = OMEGA * (1.0 - ZETA * ZETA).sqrt();
    f0 / (OMEGA * OMEGA)
        * (1.0 - (-ZETA * OMEGA * t).exp() * ((wd * t).cos() + ZETA * OMEGA / wd * (wd * t).sin()))
}

/// Response from rest to F0 cos(Ωt): steady-state part plus the decaying transient.
fn harmonic_response(f0: f64, big: f64, t: f64) -> f64 {
    let wd = OMEGA * (1.0 - ZETA * ZETA).sqrt();
    let d = (OMEGA * OMEGA - big * big).powi(2) + (2.0 * ZETA * OMEGA * big).powi(2);
    let a = f0 * (OMEGA * OMEGA - big * big) / d;
    let b = f0 * 2.0 * ZETA * OMEGA * big / d;
    let c1 = -a;
    let c2 = (ZETA * OMEGA * c1 - b * big) / wd;
    a * (big * t).cos()
        + b * (big * t).sin()
        + (-ZETA * OMEGA * t).exp() * (c1 * (wd * t).cos() + c2 * (wd * t).sin())
}

fn harmonic_system(f0: f64, big: f64) -> impl LinearSystem {
    FnSystem::new(
        2,
        1,
        |_t, mut a: MatMut<'_, f64>| {
            a[(0, 0)] = 0.0;
            a[(0, 1)] = 1.0;
            a[(1, 0)] = -OMEGA * OMEGA;
            a[(1, 1)] = -2.0 * ZETA * OMEGA;
        },
        |_t, mut b: MatMut<'_, f64>| b.fill(0.0),
        mat![[0.0]],
    )
    .unwrap()
    .with_forcing(move |t, mut f: ColMut<'_, f64>| {
        f[0] = 0.0;
        f[1] = f0 * (big * t).cos();
    })
    .time_invariant()
}

fn max_error<S: LinearSystem>(
    sys: &S,
    solver: &mut dyn MeanSolver<S>,
    h: f64,
    t_end: f64,
    exact: &dyn Fn(f64) -> f64,
) -> f64 {
    let grid = TimeGrid::spanning(0.0, t_end, h).unwrap();
    let mut m = Col::<f64>::zeros(2);
    let mut worst = 0.0f64;
    propagate_mean(
        sys,
        solver,
        &grid,
        m.as_mut(),
        &Schedule::EverySteps(1),
        |_, t, m| {
            worst = worst.max((m[0] - exact(t)).abs());
        },
    )
    .unwrap();
    worst
}

#[test]
fn step_response_matches_closed_form() {
    let f0 = 3.0;
    let sys = oscillator_with_step(f0);
    let scale = f0 / (OMEGA * OMEGA);
    let exact = |t: f64| step_response(f0, t);
    let e_trap = max_error(
        &sys,
        &mut Trapezoidal::new(&sys).unwrap(),
        1e-3,
        20.0,
        &exact,
    ) / scale;
    let e_exp = max_error(
        &sys,
        &mut ExponentialMean::new(&sys).unwrap(),
        1e-3,
        20.0,
        &exact,
    ) / scale;
    println!("step: trapezoidal {e_trap:e}, exponential {e_exp:e}");
    // Crank–Nicolson's accumulated phase error is about ω³h²t/12 of the transient amplitude
    // (≈ 1e-5 at t = 15 s, times the decayed amplitude e^{−ζωt}); measured 2.5e-6.
    assert!(e_trap < 5e-6, "{e_trap}");
    // Exact for a time-invariant system under constant forcing.
    assert!(e_exp < 1e-12, "{e_exp}");
}

#[test]
fn harmonic_response_matches_closed_form_with_order_two() {
    let (f0, big) = (1.5, 1.3);
    let sys = harmonic_system(f0, big);
    let exact = |t: f64| harmonic_response(f0, big, t);
    let amp =
        f0 / (((OMEGA * OMEGA - big * big).powi(2) + (2.0 * ZETA * OMEGA * big).powi(2)).sqrt());
    for name in ["trapezoidal", "exponential"] {
        let err = |h: f64| {
            let mut s: Box<dyn MeanSolver<_>> = if name == "trapezoidal" {
                Box::new(Trapezoidal::new(&sys).unwrap())
            } else {
                Box::new(ExponentialMean::new(&sys).unwrap())
            };
            max_error(&sys, s.as_mut(), h, 10.0, &exact) / amp
        };
        let (e1, e2, e3) = (err(1e-3), err(2e-2), err(1e-2));
        let order = (e2 / e3).log2();
        println!("harmonic {name}: {e1:e} at h=1e-3, order {order:.3}");
        assert!(e1 < 1e-5, "{name}: {e1}");
        assert!((order - 2.0).abs() < 0.1, "{name}: {order}");
    }
}

#[test]
fn bad_inputs_are_typed_errors() {
    let sys = oscillator_with_step(1.0);
    let mut s = Trapezoidal::new(&sys).unwrap();
    let mut m = Col::<f64>::zeros(2);
    assert!(matches!(
        s.step(&sys, 0.0, 0.0, m.as_mut()),
        Err(Error::NonPositive { what: "step h", .. })
    ));
    assert!(matches!(
        s.step(&sys, 0.0, f64::NAN, m.as_mut()),
        Err(Error::NonPositive { .. })
    ));
    let mut short = Col::<f64>::zeros(3);
    assert!(matches!(
        s.step(&sys, 0.0, 0.1, short.as_mut()),
        Err(Error::DimensionMismatch { .. })
    ));
    m[1] = f64::INFINITY;
    assert!(matches!(
        ExponentialMean::new(&sys)
            .unwrap()
            .step(&sys, 0.0, 0.1, m.as_mut()),
        Err(Error::NonFinite { .. })
    ));
}

/// A failed factorization does not leave a stale cache behind: retrying at the old step gives
/// what a fresh stepper gives.
#[test]
fn retry_after_a_failed_step_is_exact() {
    // x' = 20 x + 1: I − h/2 A is singular at h = 0.1.
    let sys = StateSpace::new(mat![[20.0]], mat![[0.0]], mat![[0.0]])
        .unwrap()
        .with_forcing(Col::from_fn(1, |_| 1.0))
        .unwrap();
    let mut s = Trapezoidal::new(&sys).unwrap();
    let mut m = Col::<f64>::zeros(1);
    s.step(&sys, 0.0, 0.05, m.as_mut()).unwrap();
    assert!(matches!(
        s.step(&sys, 0.05, 0.1, m.as_mut()),
        Err(Error::Singular { .. })
    ));
    let mut fresh = m.clone();
    Trapezoidal::new(&sys)
        .unwrap()
        .step(&sys, 0.05, 0.05, fresh.as_mut())
        .unwrap();
    s.step(&sys, 0.05, 0.05, m.as_mut()).unwrap();
    assert_eq!(m[0], fresh[0]);
}
