//! Every bad input to the system types, the steppers and the driver gets its typed error.

use crate::common;

use common::*;
use faer::{Mat, MatMut, mat};
use randvib::covariance::{
    CovarianceSolver, CrankNicolson, Exponential, Schedule, ThetaMethod, TimeGrid, propagate,
    stationary_covariance,
};
use randvib::{Error, FnSystem, StateSpace};

fn sdof() -> StateSpace {
    Sdof {
        omega: 2.0,
        zeta: 0.1,
        s0: 1.0,
    }
    .system()
}

#[test]
fn state_space_validation() {
    let a = mat![[0.0, 1.0], [-1.0, -0.1]];
    let b = mat![[0.0], [1.0]];
    let w = mat![[1.0]];
    let nan_a = mat![[0.0, f64::NAN], [-1.0, -0.1]];
    assert!(matches!(
        StateSpace::new(nan_a, b.clone(), w.clone()),
        Err(Error::NonFinite { what: "A", row: 0, col: 1, value }) if value.is_nan()
    ));
    assert!(matches!(
        StateSpace::new(a.clone(), mat![[0.0], [1.0], [2.0]], w.clone()),
        Err(Error::DimensionMismatch {
            what: "B",
            expected: (2, 1),
            found: (3, 1)
        })
    ));
    assert!(matches!(
        StateSpace::new(mat![[0.0, 1.0]], b.clone(), w.clone()),
        Err(Error::DimensionMismatch { what: "A", .. })
    ));
    assert!(matches!(
        StateSpace::new(a.clone(), b.clone(), mat![[-1.0]]),
        Err(Error::NotPositiveSemidefinite { what: "W", .. })
    ));
    let b2 = mat![[0.0, 1.0], [1.0, 0.0]];
    assert!(matches!(
        StateSpace::new(a.clone(), b2, mat![[1.0, 0.5], [0.4, 1.0]]),
        Err(Error::NotSymmetric {
            what: "W",
            row: 1,
            col: 0,
            ..
        })
    ));
    let e = StateSpace::new(a, b, w)
        .unwrap()
        .with_forcing(faer::Col::zeros(3))
        .unwrap_err();
    assert!(matches!(
        e,
        Error::DimensionMismatch {
            what: "forcing f",
            ..
        }
    ));
}

#[test]
fn messages_say_what_and_how() {
    let e = StateSpace::new(mat![[f64::INFINITY]], mat![[1.0]], mat![[1.0]]).unwrap_err();
    assert_eq!(
        e.to_string(),
        "A has a non-finite entry inf at (0, 0): every entry must be a finite number"
    );
    let sys = sdof();
    let mut cn = CrankNicolson::new(&sys).unwrap();
    let mut k = Mat::<f64>::zeros(2, 2);
    let e = cn.step(&sys, 0.0, -0.1, k.as_mut()).unwrap_err();
    assert_eq!(
        e.to_string(),
        "step h must be strictly positive and finite, got -0.1"
    );
}

#[test]
fn closure_system_validation() {
    let ok_b = |_t: f64, mut b: MatMut<'_, f64>| b.fill(1.0);
    assert!(matches!(
        FnSystem::new(0, 1, |_t, _a: MatMut<'_, f64>| {}, ok_b, mat![[1.0]]),
        Err(Error::NonPositive {
            what: "state dimension n",
            ..
        })
    ));
    assert!(matches!(
        FnSystem::new(
            1,
            1,
            |_t, mut a: MatMut<'_, f64>| a.fill(f64::NAN),
            ok_b,
            mat![[1.0]]
        ),
        Err(Error::NonFinite {
            what: "A(0) from the drift closure",
            ..
        })
    ));
    assert!(matches!(
        FnSystem::new(
            1,
            2,
            |_t, mut a: MatMut<'_, f64>| a.fill(-1.0),
            ok_b,
            mat![[1.0]]
        ),
        Err(Error::DimensionMismatch { what: "W", .. })
    ));
}

#[test]
fn step_arguments() {
    let sys = sdof();
    for mut s in all_solvers(&sys) {
        let mut k = Mat::<f64>::zeros(2, 2);
        for h in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            assert!(
                matches!(
                    s.step(&sys, 0.0, h, k.as_mut()),
                    Err(Error::NonPositive { what: "step h", .. })
                ),
                "{}",
                s.name()
            );
        }
        assert!(matches!(
            s.step(&sys, f64::NAN, 0.1, k.as_mut()),
            Err(Error::NonFinite { what: "time t", .. })
        ));
        let mut k3 = Mat::<f64>::zeros(3, 3);
        assert!(matches!(
            s.step(&sys, 0.0, 0.1, k3.as_mut()),
            Err(Error::DimensionMismatch {
                what: "covariance K",
                expected: (2, 2),
                found: (3, 3)
            })
        ));
        k[(1, 0)] = f64::NAN;
        assert!(matches!(
            s.step(&sys, 0.0, 0.1, k.as_mut()),
            Err(Error::NonFinite { row: 1, col: 0, .. })
        ));
    }
    assert!(matches!(
        ThetaMethod::new(&sys, 1.5),
        Err(Error::OutOfRange { what: "theta", .. })
    ));
    assert!(matches!(
        ThetaMethod::new(&sys, f64::NAN),
        Err(Error::OutOfRange { what: "theta", .. })
    ));
}

#[test]
fn system_turning_non_finite_is_reported_not_returned() {
    let sys = FnSystem::new(
        1,
        1,
        |t, mut a: MatMut<'_, f64>| a[(0, 0)] = if t > 0.5 { f64::NAN } else { -1.0 },
        |_t, mut b: MatMut<'_, f64>| b[(0, 0)] = 1.0,
        mat![[1.0]],
    )
    .unwrap();
    let mut cn = ThetaMethod::crank_nicolson(&sys).unwrap();
    let mut ex = Exponential::new(&sys).unwrap();
    let mut k = Mat::<f64>::zeros(1, 1);
    let grid = TimeGrid::new(0.0, 0.1, 10).unwrap();
    let e = propagate(
        &sys,
        &mut cn,
        &grid,
        k.as_mut(),
        &Schedule::End,
        &mut |_, _, _: faer::MatRef<'_, f64>| {},
    )
    .unwrap_err();
    assert!(
        matches!(
            e,
            Error::SystemNotFinite {
                what: "drift A(t)",
                ..
            }
        ),
        "{e}"
    );
    // K keeps the last good value.
    assert!(k[(0, 0)].is_finite() && k[(0, 0)] > 0.0);
    let mut k = Mat::<f64>::zeros(1, 1);
    let e = propagate(
        &sys,
        &mut ex,
        &grid,
        k.as_mut(),
        &Schedule::End,
        &mut |_, _, _: faer::MatRef<'_, f64>| {},
    )
    .unwrap_err();
    assert!(
        matches!(
            e,
            Error::SystemNotFinite {
                what: "drift A(t)",
                ..
            }
        ),
        "{e}"
    );
}

#[test]
fn initial_covariance_and_schedule() {
    let sys = sdof();
    let mut cn = CrankNicolson::new(&sys).unwrap();
    let grid = TimeGrid::new(0.0, 0.1, 10).unwrap();
    let mut noop = |_: usize, _: f64, _: faer::MatRef<'_, f64>| {};
    let mut k = mat![[1.0, 0.5], [0.0, 1.0]];
    assert!(matches!(
        propagate(&sys, &mut cn, &grid, k.as_mut(), &Schedule::End, &mut noop),
        Err(Error::NotSymmetric {
            what: "initial covariance K(0)",
            ..
        })
    ));
    let mut k = mat![[1.0, 2.0], [2.0, 1.0]];
    assert!(matches!(
        propagate(&sys, &mut cn, &grid, k.as_mut(), &Schedule::End, &mut noop),
        Err(Error::NotPositiveSemidefinite {
            what: "initial covariance K(0)",
            ..
        })
    ));
    let mut k = Mat::<f64>::zeros(3, 3);
    assert!(matches!(
        propagate(&sys, &mut cn, &grid, k.as_mut(), &Schedule::End, &mut noop),
        Err(Error::DimensionMismatch { .. })
    ));
    let mut k = Mat::<f64>::zeros(2, 2);
    assert!(matches!(
        propagate(
            &sys,
            &mut cn,
            &grid,
            k.as_mut(),
            &Schedule::EverySteps(0),
            &mut noop
        ),
        Err(Error::NonPositive { .. })
    ));
    assert!(matches!(
        propagate(
            &sys,
            &mut cn,
            &grid,
            k.as_mut(),
            &Schedule::Times(vec![0.5, 7.0]),
            &mut noop
        ),
        Err(Error::OutOfRange {
            what: "observation time",
            value: 7.0,
            ..
        })
    ));
    assert!(matches!(
        TimeGrid::new(0.0, 0.0, 3),
        Err(Error::NonPositive { .. })
    ));
    assert!(matches!(
        TimeGrid::spanning(1.0, 1.0, 0.1),
        Err(Error::NonPositive { .. })
    ));
}

#[test]
fn schedule_calls_observer_at_the_chosen_points() {
    let sys = sdof();
    let mut ex = Exponential::new(&sys).unwrap();
    let grid = TimeGrid::spanning(0.0, 1.0, 0.1).unwrap();
    let mut seen = Vec::new();
    let mut k = Mat::<f64>::zeros(2, 2);
    propagate(
        &sys,
        &mut ex,
        &grid,
        k.as_mut(),
        &Schedule::EverySteps(4),
        &mut |i: usize, t: f64, _k: faer::MatRef<'_, f64>| seen.push((i, t)),
    )
    .unwrap();
    assert_eq!(
        seen.iter().map(|p| p.0).collect::<Vec<_>>(),
        vec![0, 4, 8, 10]
    );
    let mut seen = Vec::new();
    let mut k = Mat::<f64>::zeros(2, 2);
    propagate(
        &sys,
        &mut ex,
        &grid,
        k.as_mut(),
        &Schedule::Times(vec![0.73, 0.2, 0.2]),
        &mut |i: usize, _t: f64, _k: faer::MatRef<'_, f64>| seen.push(i),
    )
    .unwrap();
    assert_eq!(seen, vec![2, 7]);
}

#[test]
fn unstable_system_has_no_stationary_covariance() {
    let sys = StateSpace::new(
        mat![[0.1, 1.0], [-1.0, 0.1]],
        mat![[0.0], [1.0]],
        mat![[1.0]],
    )
    .unwrap();
    match stationary_covariance(&sys, 0.0) {
        Err(Error::Unstable { re, im, .. }) => {
            assert!((re - 0.1).abs() < 1e-12 && (im.abs() - 1.0).abs() < 1e-12);
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn output_map_of_other_width_is_a_typed_error() {
    use randvib::covariance::output_std;
    use randvib::monte_carlo::MonteCarlo;
    let sys = sdof();
    let grid = TimeGrid::new(0.0, 0.1, 10).unwrap();
    let wide = Mat::<f64>::zeros(1, 3);
    let e = output_std(
        &sys,
        &mut CrankNicolson::new(&sys).unwrap(),
        Mat::zeros(2, 2).as_ref(),
        &grid,
        &wide,
        &Schedule::End,
    )
    .unwrap_err();
    assert!(
        matches!(
            e,
            Error::DimensionMismatch {
                what: "output map C",
                expected: (1, 2),
                found: (1, 3)
            }
        ),
        "{e}"
    );
    let e = MonteCarlo::new(0.0, 1.0, 0.1, 10)
        .unwrap()
        .run(&sys, &wide)
        .unwrap_err();
    assert!(
        matches!(
            e,
            Error::DimensionMismatch {
                what: "output map C",
                ..
            }
        ),
        "{e}"
    );
    assert!(matches!(
        TimeGrid::spanning(0.0, 1.0, 1e-300),
        Err(Error::OutOfRange { .. })
    ));
}

/// Observation times crowded within the grid-matching tolerance of one grid point do not
/// overflow the per-chunk observation buffer.
#[test]
fn crowded_observation_times_are_handled() {
    use randvib::monte_carlo::MonteCarlo;
    let sys = sdof();
    let h = 0.1;
    let tol = 1e-9 * h;
    let mut times: Vec<f64> = (1..=31).map(|k| k as f64 * h).collect();
    times.push(3.2 - 0.9 * tol);
    times.push(3.2 + 0.9 * tol);
    let ens = MonteCarlo::new(0.0, 4.0, h, 64)
        .unwrap()
        .with_observation_times(&times)
        .unwrap()
        .run(&sys, &Mat::<f64>::identity(2, 2))
        .unwrap();
    assert_eq!(ens.snapshots().len(), times.len());
    assert!(
        MonteCarlo::new(0.0, 1.0, 0.1, 10)
            .unwrap()
            .with_paths_in_flight(usize::MAX)
            .is_ok()
    );
}
