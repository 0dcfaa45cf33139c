//! The time spine: one grid, schedule and observer shape for covariance, mean and Monte
//! Carlo; stepper names and orders without type annotations.

use faer::{Col, Mat, mat};
use randvib::StateSpace;
use randvib::covariance::{
    CovarianceSolver, CrankNicolson, Exponential, ThetaMethod, output_std, propagate,
};
use randvib::mean::{ExponentialMean, MeanSolver, Trapezoidal, propagate_mean};
use randvib::monte_carlo::MonteCarlo;
use randvib::time::{Schedule, Stepper, TimeGrid};

/// Ornstein–Uhlenbeck y' = -y + w, E[w w] = 2 δ: K(t) = 1 − e^{−2t} from K(0) = 0.
fn ou() -> StateSpace {
    StateSpace::new(mat![[-1.0]], mat![[1.0]], mat![[2.0]]).unwrap()
}

#[test]
fn name_and_order_need_no_annotations() -> randvib::Result<()> {
    let sys = ou();
    assert_eq!(CrankNicolson::new(&sys)?.name(), "crank-nicolson");
    assert_eq!(CrankNicolson::new(&sys)?.order(), 2);
    assert_eq!(Exponential::new(&sys)?.name(), "exponential");
    assert_eq!(ThetaMethod::new(&sys, 1.0)?.order(), 1);
    assert_eq!(Trapezoidal::new(&sys)?.name(), "trapezoidal");
    assert_eq!(ExponentialMean::new(&sys)?.order(), 2);
    // Still object-safe, still reporting.
    let mut boxed: Vec<Box<dyn CovarianceSolver<StateSpace>>> = vec![
        Box::new(CrankNicolson::new(&sys)?),
        Box::new(Exponential::new(&sys)?),
    ];
    let names: Vec<_> = boxed.iter().map(|s| (s.name(), s.order())).collect();
    assert_eq!(names, [("crank-nicolson", 2), ("exponential", 2)]);
    let mut k = Mat::<f64>::zeros(1, 1);
    for s in &mut boxed {
        s.step(&sys, 0.0, 0.1, k.as_mut())?;
    }
    let mean: Box<dyn MeanSolver<StateSpace>> = Box::new(Trapezoidal::new(&sys)?);
    assert_eq!((mean.name(), mean.order()), ("trapezoidal", 2));
    Ok(())
}

#[test]
fn plain_closures_observe_every_kind_of_run() -> randvib::Result<()> {
    let sys = ou();
    let grid = TimeGrid::new(0.0, 0.1, 10)?;
    let mut cov = Vec::new();
    propagate(
        &sys,
        &mut Exponential::new(&sys)?,
        &grid,
        Mat::zeros(1, 1).as_mut(),
        &Schedule::EverySteps(5),
        |i, t, k| cov.push((i, t, k[(0, 0)])),
    )?;
    assert_eq!(cov.iter().map(|c| c.0).collect::<Vec<_>>(), [0, 5, 10]);
    let mut mean = Vec::new();
    propagate_mean(
        &sys,
        &mut ExponentialMean::new(&sys)?,
        &grid,
        Col::from_fn(1, |_| 1.0).as_mut(),
        &Schedule::End,
        |i, t, m| mean.push((i, t, m[0])),
    )?;
    assert_eq!(mean.len(), 1);
    assert!((mean[0].2 - (-1.0f64).exp()).abs() < 1e-12);
    let mut mc = Vec::new();
    MonteCarlo::new(0.0, 1.0, 0.1, 64)?
        .with_observation_times(&[0.5, 1.0])?
        .run_with(
            &sys,
            &mat![[1.0]],
            0..64,
            &mut |i, t, s| mc.push((i, t, s.outputs()[0].count())),
            &mut |_| {},
        )?;
    assert_eq!(mc, [(5, 0.5, 64), (10, 1.0, 64)]);
    Ok(())
}

#[test]
fn histories_keep_the_requested_times() -> randvib::Result<()> {
    let sys = ou();
    let grid = TimeGrid::new(0.0, 0.1, 40)?;
    assert_ne!(grid.time(33), 3.3);
    let h = output_std(
        &sys,
        &mut Exponential::new(&sys)?,
        Mat::zeros(1, 1).as_ref(),
        &grid,
        &mat![[1.0]],
        &Schedule::Times(vec![3.3, 1.0]),
    )?;
    assert_eq!(h.times, [1.0, 3.3]);
    assert!(h.at(3.3).is_some());
    Ok(())
}

#[test]
fn off_grid_times_are_landed_on_exactly() -> randvib::Result<()> {
    // The exponential step is exact for a time-invariant system, so landing on 0.25 exactly
    // reproduces K(0.25), where rounding to a grid point would not.
    let sys = ou();
    let grid = TimeGrid::new(0.0, 0.1, 10)?;
    let mut seen = Vec::new();
    let mut k = Mat::<f64>::zeros(1, 1);
    propagate(
        &sys,
        &mut Exponential::new(&sys)?,
        &grid,
        k.as_mut(),
        &Schedule::EverySeconds(0.25),
        |i, t, k| seen.push((i, t, k[(0, 0)])),
    )?;
    let times: Vec<f64> = seen.iter().map(|s| s.1).collect();
    assert_eq!(times, [0.0, 0.25, 0.5, 0.75, 1.0]);
    assert_eq!(
        seen.iter().map(|s| s.0).collect::<Vec<_>>(),
        [0, 3, 5, 8, 10]
    );
    for &(_, t, v) in &seen {
        assert!((v - (1.0 - (-2.0 * t).exp())).abs() < 1e-13, "t = {t}");
    }
    // The run still ends on the grid's end time.
    assert!((k[(0, 0)] - (1.0 - (-2.0f64).exp())).abs() < 1e-13);
    Ok(())
}

#[test]
fn schedule_errors_are_typed() {
    let grid = TimeGrid::new(0.0, 0.1, 10).unwrap();
    assert!(matches!(
        Schedule::EverySeconds(0.0).times(&grid),
        Err(randvib::Error::NonPositive { .. })
    ));
    assert!(matches!(
        Schedule::EverySeconds(1e-300).times(&grid),
        Err(randvib::Error::OutOfRange { .. })
    ));
    assert!(matches!(
        Schedule::Times(vec![1.5]).times(&grid),
        Err(randvib::Error::OutOfRange { .. })
    ));
    assert!(matches!(
        TimeGrid::ending_at(0.0, 1.0, 1e-300),
        Err(randvib::Error::OutOfRange { .. })
    ));
}
