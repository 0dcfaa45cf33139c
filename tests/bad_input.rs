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
