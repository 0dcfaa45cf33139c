//! Positivity is guarded in every stepper: a step given something that is not a covariance,
//! or producing one outside the positive semidefinite cone, returns a typed error naming the
//! step; it never clamps or returns a negative variance as `Ok`.

use crate::common;

use common::oscillator;
use faer::{Mat, mat};
use randvib::covariance::{CovarianceSolver, CrankNicolson, Exponential, ThetaMethod};
use randvib::{Error, LinearSystem, StateSpace};

fn ou() -> StateSpace {
    StateSpace::new(mat![[-1.0]], mat![[1.0]], mat![[1.0]]).unwrap()
}

fn steppers<S: LinearSystem>(sys: &S) -> Vec<Box<dyn CovarianceSolver<S>>> {
    vec![
        Box::new(CrankNicolson::new(sys).unwrap()),
        Box::new(ThetaMethod::new(sys, 1.0).unwrap()),
        Box::new(ThetaMethod::new(sys, 0.75).unwrap()),
        Box::new(Exponential::new(sys).unwrap()),
    ]
}

#[test]
fn crank_nicolson_at_a_huge_step_is_an_error_not_a_negative_variance() {
    // y' = −y + w, K₀ = 10, h = 20: the Crank–Nicolson amplification (1 − h/2)/(1 + h/2) is
    // −0.82, so K₁ = 0.67·10 − … would be −8.10.
    let sys = ou();
    let mut k = mat![[10.0]];
    let e = CrankNicolson::new(&sys)
        .unwrap()
        .step(&sys, 0.0, 20.0, k.as_mut())
        .unwrap_err();
    match e {
        Error::LostPositivity {
            scheme,
            t,
            h,
            row,
            col,
            ..
        } => {
            assert_eq!(
                (scheme, t, h, row, col),
                ("crank-nicolson", 0.0, 20.0, 0, 0)
            );
        }
        other => panic!("{other}"),
    }
    assert!(e.to_string().contains("exponential stepper"));
    assert_eq!(k[(0, 0)], 10.0, "K keeps the last good covariance");
    // The exponential step is exact here: e^{−40}·10 + (1 − e^{−40})/2.
    let mut k = mat![[10.0]];
    Exponential::new(&sys)
        .unwrap()
        .step(&sys, 0.0, 20.0, k.as_mut())
        .unwrap();
    assert!((k[(0, 0)] - 0.5).abs() < 1e-15);
}

#[test]
fn every_stepper_rejects_an_input_that_is_not_a_covariance() {
    let sys = oscillator(2.0, 0.1);
    for mut s in steppers(&sys) {
        let name = s.name();
        let mut indefinite = mat![[-1.0, 0.0], [0.0, 1.0]];
        let e = s.step(&sys, 0.0, 0.01, indefinite.as_mut()).unwrap_err();
        assert!(
            matches!(
                e,
                Error::NotCovariance {
                    violation: "negative variance",
                    row: 0,
                    col: 0,
                    ..
                }
            ),
            "{name}: {e}"
        );
        let mut correlated = mat![[1.0, 2.0], [2.0, 1.0]];
        let e = s.step(&sys, 0.0, 0.01, correlated.as_mut()).unwrap_err();
        assert!(
            matches!(
                e,
                Error::NotCovariance {
                    violation: "correlation beyond ±1",
                    row: 1,
                    col: 0,
                    ..
                }
            ),
            "{name}: {e}"
        );
        let mut asymmetric = mat![[1.0, 0.5], [0.0, 1.0]];
        let e = s.step(&sys, 0.0, 0.01, asymmetric.as_mut()).unwrap_err();
        assert!(matches!(e, Error::NotSymmetric { .. }), "{name}: {e}");
        // Round-off asymmetry and a singular covariance are accepted.
        let mut fine = mat![[1.0, 1.0 + 1e-15], [1.0, 1.0]];
        s.step(&sys, 0.0, 0.01, fine.as_mut()).unwrap();
        let mut zero = Mat::<f64>::zeros(2, 2);
        s.step(&sys, 0.0, 0.01, zero.as_mut()).unwrap();
    }
}

#[test]
fn a_lightly_damped_oscillator_at_a_coarse_step_is_caught_or_positive() {
    // Sweep step sizes and rank-deficient starts: every Ok result is a covariance; the
    // θ-method must fail somewhere in the sweep (it is not positive for large h‖A‖), the
    // exponential stepper never.
    let sys = oscillator(10.0, 0.01);
    let mut theta_failed = 0;
    for h in [0.01, 0.05, 0.1, 0.2, 0.5, 1.0, 2.0] {
        for k0 in [mat![[1.0, 0.0], [0.0, 0.0]], mat![[0.0, 0.0], [0.0, 100.0]]] {
            for mut s in steppers(&sys) {
                let mut k = k0.clone();
                let mut failed = false;
                for i in 0..50 {
                    match s.step(&sys, i as f64 * h, h, k.as_mut()) {
                        Ok(()) => {
                            assert!(k[(0, 0)] >= 0.0 && k[(1, 1)] >= 0.0, "{}", s.name());
                            assert!(k[(1, 0)].powi(2) <= k[(0, 0)] * k[(1, 1)] * (1.0 + 1e-9));
                        }
                        Err(Error::LostPositivity { .. }) => {
                            failed = true;
                            break;
                        }
                        Err(e) => panic!("{}: {e}", s.name()),
                    }
                }
                if failed {
                    assert_ne!(s.name(), "exponential");
                    theta_failed += 1;
                }
            }
        }
    }
    assert!(theta_failed > 0);
}

/// Every stepper that recognises its own last result on entry (and skips re-validating it)
/// still validates a covariance the caller changed after the step, and continuing from its
/// result gives bit for bit what a fresh stepper gives from the same matrix.
#[test]
fn a_result_changed_between_steps_is_validated_again() {
    use randvib::covariance::{Magnus4, Magnus6};
    fn all<S: LinearSystem>(sys: &S) -> Vec<Box<dyn CovarianceSolver<S>>> {
        let mut v = steppers(sys);
        v.push(Box::new(Magnus4::new(sys).unwrap()));
        v.push(Box::new(Magnus6::new(sys).unwrap()));
        v
    }
    fn check<S: LinearSystem>(sys: &S) {
        let (h, k0) = (0.01, mat![[0.3, 0.1], [0.1, 0.5]]);
        for (mut s, mut fresh) in all(sys).into_iter().zip(all(sys)) {
            let name = s.name();
            let mut k = k0.clone();
            s.step(sys, 0.0, h, k.as_mut()).unwrap();
            let mut reference = k.clone();
            fresh.step(sys, h, h, reference.as_mut()).unwrap();
            s.step(sys, h, h, k.as_mut()).unwrap();
            for j in 0..2 {
                for i in 0..2 {
                    assert_eq!(k[(i, j)].to_bits(), reference[(i, j)].to_bits(), "{name}");
                }
            }
            let t = 2.0 * h;
            let mut bad = k.clone();
            bad[(0, 1)] += 0.5;
            let e = s.step(sys, t, h, bad.as_mut()).unwrap_err();
            assert!(matches!(e, Error::NotSymmetric { .. }), "{name}: {e}");
            s.step(sys, t, h, k.as_mut()).unwrap();
            let mut bad = k.clone();
            bad[(0, 0)] = -bad[(0, 0)];
            let e = s.step(sys, t + h, h, bad.as_mut()).unwrap_err();
            assert!(
                matches!(
                    e,
                    Error::NotCovariance {
                        violation: "negative variance",
                        ..
                    }
                ),
                "{name}: {e}"
            );
            s.step(sys, t + h, h, k.as_mut()).unwrap();
            let mut bad = k.clone();
            bad[(1, 1)] = f64::NAN;
            let e = s.step(sys, t + 2.0 * h, h, bad.as_mut()).unwrap_err();
            assert!(matches!(e, Error::NonFinite { .. }), "{name}: {e}");
            let mut bad = k.clone();
            bad[(1, 0)] = 10.0;
            bad[(0, 1)] = 10.0;
            let e = s.step(sys, t + 2.0 * h, h, bad.as_mut()).unwrap_err();
            assert!(
                matches!(
                    e,
                    Error::NotCovariance {
                        violation: "correlation beyond ±1",
                        ..
                    }
                ),
                "{name}: {e}"
            );
            // An unchanged result after a failed step is checked again and accepted.
            s.step(sys, t + 2.0 * h, h, k.as_mut()).unwrap();
        }
    }
    check(&oscillator(2.0, 0.1));
    check(&common::time_varying_oscillator());
}
