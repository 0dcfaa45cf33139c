//! Bad input to the public constructors and getters: a typed error, never a panic, a hang,
//! an infinite or NaN value returned as `Ok`.

use faer::{Mat, mat};
use randvib::Error;
use randvib::StateSpace;
use randvib::excitation::{
    Convention, FnSpeed, IrregularityLevel, MovingInput, OreB176, ProfileInput, RationalSpectrum,
    ShapingFilter, SinusoidalSpeed, SpectralLevel, SpeedProfile,
};

#[test]
fn spectral_levels_whose_conversions_overflow_are_rejected() {
    for c in [
        Convention::TWO_SIDED_ANGULAR,
        Convention::ONE_SIDED_ANGULAR,
        Convention::TWO_SIDED_CYCLIC,
        Convention::ONE_SIDED_CYCLIC,
    ] {
        assert!(matches!(
            SpectralLevel::new(1e308, c),
            Err(Error::OutOfRange { .. })
        ));
        assert!(matches!(
            SpectralLevel::from_intensity(1e308, c),
            Err(Error::OutOfRange { .. })
        ));
        // Large but representable levels stay accepted, and every getter is finite.
        let level = SpectralLevel::new(1e300, c).unwrap();
        assert!(level.intensity().is_finite());
        for to in [Convention::ONE_SIDED_CYCLIC, Convention::TWO_SIDED_ANGULAR] {
            assert!(level.to(to).value().is_finite());
        }
    }
}

#[test]
fn an_overflowing_stationary_variance_is_an_error() {
    // A stable filter whose stationary variance exceeds f64::MAX.
    let f = ShapingFilter::new(mat![[-1e-300]], vec![1.0], vec![1.0], 1e10).unwrap();
    match f.stationary_variance() {
        Err(_) => {}
        Ok(v) => panic!("returned Ok({v})"),
    }
}

#[test]
fn stationary_covariance_of_a_moving_input_at_a_non_finite_time() {
    let track = OreB176::paper(IrregularityLevel::Low);
    for model in [MovingInput::Frozen, MovingInput::Exact] {
        let input = ProfileInput::new(&track, SinusoidalSpeed::paper(), model).unwrap();
        for t in [f64::NAN, f64::INFINITY] {
            assert!(matches!(
                input.stationary_covariance(t),
                Err(Error::NonFinite { .. })
            ));
        }
        let k = input.stationary_covariance(3.0).unwrap();
        assert!(k.col_iter().all(|c| c.iter().all(|x| x.is_finite())));
    }
}

#[test]
fn speed_closures_with_absurd_grids_return() {
    // Far more validation points than any analysis uses: an error, not a run of hours.
    assert!(matches!(
        FnSpeed::new(|_| 10.0, 0.0, 1.0, usize::MAX),
        Err(Error::OutOfRange { .. })
    ));
    // The distance far outside the validated interval returns (panels widen).
    let v = FnSpeed::new(|_| 10.0, 0.0, 1.0, 1001).unwrap();
    let x = v.distance(1e300);
    assert!(x.is_finite() && (x / 1e301 - 1.0).abs() < 1e-10, "{x}");
    assert!((v.distance(0.5) - 5.0).abs() < 1e-12);
}

#[test]
fn a_state_space_with_no_state_is_rejected() {
    let r = StateSpace::new(Mat::zeros(0, 0), Mat::zeros(0, 1), mat![[1.0]]);
    assert!(matches!(r, Err(Error::NonPositive { .. })), "{r:?}");
}

#[test]
fn rational_spectra_reject_non_finite_coefficients() {
    let c = Convention::TWO_SIDED_ANGULAR;
    assert!(RationalSpectrum::new(1.0, &[1.0], &[1.0, f64::NAN], c).is_err());
    assert!(RationalSpectrum::new(f64::INFINITY, &[1.0], &[1.0, 1.0], c).is_err());
}

/// Every public constructor of the time spine, the steppers, the drivers, Monte Carlo and the
/// excitation models, fed bad input: a typed error, not a panic, not an `Ok`. One row per
/// case, named so a failure says which.
#[test]
fn every_public_constructor_rejects_bad_input() {
    use randvib::FnSystem;
    use randvib::covariance::{CrankNicolson, Exponential, StdRecorder, ThetaMethod};
    use randvib::excitation::{ConstantSpeed, KanaiTajimi};
    use randvib::mean::{ExponentialMean, Trapezoidal};
    use randvib::monte_carlo::MonteCarlo;
    use randvib::time::{Schedule, TimeGrid};

    let ok_sys = StateSpace::new(mat![[-1.0]], mat![[1.0]], mat![[1.0]]).unwrap();
    // A system whose W is indefinite cannot be built; one whose W turns NaN is caught by the
    // steppers' constructors through `SystemMatrices::for_system`.
    struct BadW;
    impl randvib::LinearSystem for BadW {
        fn state_dim(&self) -> usize {
            1
        }
        fn noise_dim(&self) -> usize {
            1
        }
        fn drift_into(&self, _t: f64, mut a: faer::MatMut<'_, f64>) {
            a[(0, 0)] = -1.0;
        }
        fn diffusion_into(&self, _t: f64, mut b: faer::MatMut<'_, f64>) {
            b[(0, 0)] = 1.0;
        }
        fn noise_intensity_into(&self, mut w: faer::MatMut<'_, f64>) {
            w[(0, 0)] = -1.0;
        }
    }
    let grid = TimeGrid::new(0.0, 0.1, 10).unwrap();
    let tiny = TimeGrid::spanning(0.0, 1.0, 1e-9).unwrap();
    let mc = MonteCarlo::new(0.0, 1.0, 0.1, 4).unwrap();
    let c_wrong = Mat::<f64>::zeros(1, 3);
    let unit = |r: randvib::Result<()>| r;
    let table: Vec<(&str, randvib::Result<()>)> = vec![
        // Time grids: non-finite, non-positive, overflowing, too many steps.
        (
            "TimeGrid::new NaN t0",
            TimeGrid::new(f64::NAN, 0.1, 1).map(|_| ()),
        ),
        (
            "TimeGrid::new h = 0",
            TimeGrid::new(0.0, 0.0, 1).map(|_| ()),
        ),
        (
            "TimeGrid::new h = −1",
            TimeGrid::new(0.0, -1.0, 1).map(|_| ()),
        ),
        (
            "TimeGrid::new h = inf",
            TimeGrid::new(0.0, f64::INFINITY, 1).map(|_| ()),
        ),
        (
            "TimeGrid::new end overflows",
            TimeGrid::new(1e308, 1e306, 1_000_000).map(|_| ()),
        ),
        (
            "TimeGrid::new usize::MAX steps",
            TimeGrid::new(1e308, 1e300, usize::MAX).map(|_| ()),
        ),
        (
            "TimeGrid::new 10⁹ + 1 steps",
            TimeGrid::new(0.0, 1.0, 1_000_000_001).map(|_| ()),
        ),
        (
            "TimeGrid::spanning 10¹² steps",
            TimeGrid::spanning(0.0, 1.0, 1e-12).map(|_| ()),
        ),
        (
            "TimeGrid::spanning reversed",
            TimeGrid::spanning(1.0, 0.0, 0.1).map(|_| ()),
        ),
        (
            "TimeGrid::spanning inf end",
            TimeGrid::spanning(0.0, f64::INFINITY, 0.1).map(|_| ()),
        ),
        (
            "TimeGrid::spanning overflowing span",
            TimeGrid::spanning(-f64::MAX, f64::MAX, 1e300).map(|_| ()),
        ),
        (
            "TimeGrid::ending_at 10³⁰⁰ steps",
            TimeGrid::ending_at(0.0, 1.0, 1e-300).map(|_| ()),
        ),
        (
            "TimeGrid::ending_at NaN h",
            TimeGrid::ending_at(0.0, 1.0, f64::NAN).map(|_| ()),
        ),
        // Schedules.
        (
            "Schedule::EverySteps(0)",
            Schedule::EverySteps(0).times(&grid).map(|_| ()),
        ),
        (
            "Schedule::EverySteps(1) on 10⁹ steps",
            Schedule::EverySteps(1).times(&tiny).map(|_| ()),
        ),
        (
            "Schedule::EverySeconds(0)",
            Schedule::EverySeconds(0.0).times(&grid).map(|_| ()),
        ),
        (
            "Schedule::EverySeconds(NaN)",
            Schedule::EverySeconds(f64::NAN).times(&grid).map(|_| ()),
        ),
        (
            "Schedule::EverySeconds(1e-300)",
            Schedule::EverySeconds(1e-300).times(&grid).map(|_| ()),
        ),
        (
            "Schedule::Times outside",
            Schedule::Times(vec![2.0]).times(&grid).map(|_| ()),
        ),
        (
            "Schedule::Times NaN",
            Schedule::Times(vec![f64::NAN]).times(&grid).map(|_| ()),
        ),
        // Systems.
        (
            "StateSpace::new NaN A",
            StateSpace::new(mat![[f64::NAN]], mat![[1.0]], mat![[1.0]]).map(|_| ()),
        ),
        (
            "StateSpace::new indefinite W",
            StateSpace::new(mat![[-1.0]], mat![[1.0]], mat![[-1.0]]).map(|_| ()),
        ),
        (
            "StateSpace::new B shape",
            StateSpace::new(mat![[-1.0]], mat![[1.0, 1.0]], mat![[1.0]]).map(|_| ()),
        ),
        (
            "StateSpace::with_forcing inf",
            ok_sys
                .clone()
                .with_forcing(faer::Col::from_fn(1, |_| f64::INFINITY))
                .map(|_| ()),
        ),
        (
            "FnSystem::new n = 0",
            FnSystem::new(0, 1, |_, _| {}, |_, _| {}, mat![[1.0]]).map(|_| ()),
        ),
        (
            "FnSystem::new NaN A(0)",
            FnSystem::new(
                1,
                1,
                |_, mut a: faer::MatMut<'_, f64>| a[(0, 0)] = f64::NAN,
                |_, _| {},
                mat![[1.0]],
            )
            .map(|_| ()),
        ),
        // Steppers.
        (
            "ThetaMethod::new θ = 2",
            ThetaMethod::new(&ok_sys, 2.0).map(|_| ()),
        ),
        (
            "ThetaMethod::new θ = NaN",
            ThetaMethod::new(&ok_sys, f64::NAN).map(|_| ()),
        ),
        (
            "CrankNicolson::new bad W",
            CrankNicolson::new(&BadW).map(|_| ()),
        ),
        (
            "Exponential::new bad W",
            Exponential::new(&BadW).map(|_| ()),
        ),
        (
            "Trapezoidal::new bad W",
            Trapezoidal::new(&BadW).map(|_| ()),
        ),
        (
            "ExponentialMean::new bad W",
            ExponentialMean::new(&BadW).map(|_| ()),
        ),
        (
            "StdRecorder::new wrong columns",
            StdRecorder::new(&c_wrong, 2).map(|_| ()),
        ),
        // Monte Carlo.
        (
            "MonteCarlo::new usize::MAX paths",
            MonteCarlo::new(0.0, 1.0, 0.01, usize::MAX).map(|_| ()),
        ),
        (
            "MonteCarlo::new 0 paths",
            MonteCarlo::new(0.0, 1.0, 0.01, 0).map(|_| ()),
        ),
        (
            "MonteCarlo::new h = 1e-300",
            MonteCarlo::new(0.0, 1.0, 1e-300, 32).map(|_| ()),
        ),
        (
            "MonteCarlo::new NaN end",
            MonteCarlo::new(0.0, f64::NAN, 0.1, 4).map(|_| ()),
        ),
        (
            "MonteCarlo::run_paths near usize::MAX (too many)",
            mc.run_paths(&ok_sys, &mat![[1.0]], 0..usize::MAX)
                .map(|_| ()),
        ),
        (
            "MonteCarlo::with_observation_times empty",
            mc.clone().with_observation_times(&[]).map(|_| ()),
        ),
        (
            "MonteCarlo::with_initial_covariance indefinite",
            mc.clone().with_initial_covariance(mat![[-1.0]]).map(|_| ()),
        ),
        (
            "MonteCarlo::with_paths_in_flight(0)",
            mc.clone().with_paths_in_flight(0).map(|_| ()),
        ),
        // Excitation.
        (
            "ConstantSpeed::new(−1)",
            ConstantSpeed::new(-1.0).map(|_| ()),
        ),
        (
            "ConstantSpeed::new(NaN)",
            ConstantSpeed::new(f64::NAN).map(|_| ()),
        ),
        (
            "SinusoidalSpeed::new negative speed",
            SinusoidalSpeed::new(1.0, 2.0, 1.0).map(|_| ()),
        ),
        (
            "FnSpeed::new usize::MAX points",
            FnSpeed::new(|_| 1.0, 0.0, 1.0, usize::MAX).map(|_| ()),
        ),
        (
            "FnSpeed::new negative speed",
            FnSpeed::new(|_| -1.0, 0.0, 1.0, 11).map(|_| ()),
        ),
        (
            "SpectralLevel::new(−1)",
            SpectralLevel::new(-1.0, Convention::TWO_SIDED_ANGULAR).map(|_| ()),
        ),
        (
            "RationalSpectrum::new NaN",
            RationalSpectrum::new(1.0, &[1.0], &[1.0, f64::NAN], Convention::TWO_SIDED_ANGULAR)
                .map(|_| ()),
        ),
        (
            "RationalSpectrum::new unstable",
            RationalSpectrum::new(1.0, &[1.0], &[-1.0, 1.0], Convention::TWO_SIDED_ANGULAR)
                .map(|_| ()),
        ),
        (
            "ShapingFilter::new unstable",
            ShapingFilter::new(mat![[1.0]], vec![1.0], vec![1.0], 1.0).map(|_| ()),
        ),
        (
            "ShapingFilter::new NaN",
            ShapingFilter::new(mat![[f64::NAN]], vec![1.0], vec![1.0], 1.0).map(|_| ()),
        ),
        (
            "KanaiTajimi::new negative mass",
            KanaiTajimi::new(
                -1.0,
                1.0,
                1.0,
                SpectralLevel::new(1.0, Convention::TWO_SIDED_ANGULAR).unwrap(),
            )
            .map(|_| ()),
        ),
        (
            "unit",
            unit(Err(Error::NonPositive {
                what: "row of the table itself",
                value: 0.0,
            })),
        ),
    ];
    let mut accepted = Vec::new();
    for (name, result) in &table {
        match result {
            Ok(()) => accepted.push(*name),
            Err(e) => assert!(!e.to_string().is_empty(), "{name}"),
        }
    }
    assert!(accepted.is_empty(), "accepted bad input: {accepted:?}");
}

/// The hang and overflow cases of the time spine and Monte Carlo: each returns
/// promptly with a typed error.
#[test]
fn no_hang_no_overflow_in_the_time_spine() {
    use randvib::covariance::{CrankNicolson, Schedule, TimeGrid, propagate};
    use randvib::monte_carlo::MonteCarlo;
    // The end time of a huge grid would overflow to inf: rejected at construction.
    assert!(TimeGrid::new(1e308, 1e300, usize::MAX).is_err());
    assert!(TimeGrid::new(1e308, 1e306, 1000).is_err());
    let g = TimeGrid::new(1e300, 1e290, 1000).unwrap();
    assert!(g.t_end().is_finite());
    // A grid of 10⁹ steps is accepted; observing every step of it is a typed error, not an
    // allocation of gigabytes; observing its end is fine.
    let grid = TimeGrid::spanning(0.0, 1.0, 1e-9).unwrap();
    assert!(matches!(
        Schedule::EverySteps(1).times(&grid),
        Err(Error::OutOfRange { .. })
    ));
    let sys = StateSpace::new(mat![[-1.0]], mat![[1.0]], mat![[1.0]]).unwrap();
    let mut k = Mat::<f64>::zeros(1, 1);
    let r = propagate(
        &sys,
        &mut CrankNicolson::new(&sys).unwrap(),
        &grid,
        k.as_mut(),
        &Schedule::EverySteps(1),
        |_, _, _| {},
    );
    assert!(matches!(r, Err(Error::OutOfRange { .. })), "{r:?}");
    // Monte Carlo caps.
    assert!(matches!(
        MonteCarlo::new(0.0, 1.0, 0.01, usize::MAX),
        Err(Error::OutOfRange { .. })
    ));
    assert!(matches!(
        MonteCarlo::new(0.0, 1.0, 1e-300, 32),
        Err(Error::OutOfRange { .. })
    ));
    // Shards at the top of the index range do not overflow.
    let mc = MonteCarlo::new(0.0, 0.1, 0.01, 4).unwrap();
    let top = mc
        .run_paths(&sys, &mat![[1.0]], usize::MAX - 5..usize::MAX)
        .unwrap();
    assert_eq!(top.paths(), 5);
    assert!(top.snapshots()[0].std_dev(0).is_finite());
}

/// A speed that turns negative mid-run: the error names the time.
#[test]
fn a_system_not_finite_mid_run_names_the_time() {
    use randvib::FnSystem;
    use randvib::covariance::{CovarianceSolver, CrankNicolson};
    let sys = FnSystem::new(
        1,
        1,
        |_t: f64, mut a: faer::MatMut<'_, f64>| a[(0, 0)] = -1.0,
        |t: f64, mut b: faer::MatMut<'_, f64>| b[(0, 0)] = (1.0 - t).sqrt(),
        mat![[1.0]],
    )
    .unwrap();
    let mut cn = CrankNicolson::new(&sys).unwrap();
    let mut k = Mat::<f64>::zeros(1, 1);
    let mut failed = None;
    for i in 0..20 {
        if let Err(e) = cn.step(&sys, i as f64 * 0.1, 0.1, k.as_mut()) {
            failed = Some(e);
            break;
        }
    }
    let e = failed.expect("B(t) = sqrt(1 − t) is NaN past t = 1");
    match &e {
        Error::SystemNotFinite { what, t, .. } => {
            assert_eq!(*what, "diffusion B(t)");
            assert!(*t > 1.0 && *t < 1.2, "{t}");
        }
        other => panic!("{other}"),
    }
    assert!(e.to_string().contains("at t = 1.1"), "{e}");
}
