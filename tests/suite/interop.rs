//! Optional interop: `serde` round trips of model parameters and results, and `nalgebra`
//! conversions. Each test runs only with its feature (`cargo test --all-features`).

#[cfg(feature = "nalgebra")]
#[test]
fn nalgebra_round_trips_are_exact() {
    use randvib::interop::{col_from_nalgebra, col_to_nalgebra, from_nalgebra, to_nalgebra};
    let a = faer::Mat::<f64>::from_fn(3, 4, |i, j| {
        (i as f64 + 1.0) * 0.1 + j as f64 * 1e-17 + j as f64
    });
    let n = to_nalgebra(a.as_ref());
    assert_eq!((n.nrows(), n.ncols()), (3, 4));
    for i in 0..3 {
        for j in 0..4 {
            assert_eq!(n[(i, j)].to_bits(), a[(i, j)].to_bits());
        }
    }
    assert_eq!(from_nalgebra(&n), a);
    // Fixed-size matrices and views convert too.
    let f = nalgebra::Matrix2::new(1.0, 2.0, 3.0, 4.0);
    let g = from_nalgebra(&f);
    assert_eq!(g[(0, 1)], 2.0);
    assert_eq!(
        from_nalgebra(&n.view((1, 1), (2, 2))),
        a.as_ref().submatrix(1, 1, 2, 2).to_owned()
    );
    let v = faer::Col::<f64>::from_fn(5, |i| i as f64 - 2.5);
    let nv = col_to_nalgebra(v.as_ref());
    assert_eq!(col_from_nalgebra(&nv), v);
    assert_eq!(
        col_from_nalgebra(&nalgebra::Vector3::new(1.0, 2.0, 3.0))[2],
        3.0
    );
    // A stationary covariance computed by the crate, handed to nalgebra and back.
    let sys = randvib::StateSpace::new(
        faer::mat![[-1.0, 0.5], [0.0, -2.0]],
        faer::mat![[0.0], [1.0]],
        faer::mat![[1.0]],
    )
    .unwrap();
    let k = randvib::covariance::stationary_covariance(&sys, 0.0).unwrap();
    let kn = to_nalgebra(k.as_ref());
    assert!(kn.clone().cholesky().is_some());
    assert_eq!(from_nalgebra(&kn), k);
}

#[cfg(feature = "serde")]
#[test]
fn serde_round_trips_models_and_results() {
    use randvib::covariance::StdHistory;
    use randvib::excitation::{Convention, IrregularityLevel, Iso8608, MovingInput, RoadClass};
    use randvib::system::{Location, Output};
    use randvib::vehicles::{QuarterCarParameters, TwoMassParameters};
    fn round<T: serde::Serialize + serde::de::DeserializeOwned>(x: &T) -> T {
        serde_json::from_str(&serde_json::to_string(x).unwrap()).unwrap()
    }
    let q = QuarterCarParameters::PASSENGER_CAR;
    assert_eq!(round(&q), q);
    assert_eq!(round(&TwoMassParameters::PAPER), TwoMassParameters::PAPER);
    let road = Iso8608::class(RoadClass::E).with_roll_off(3.0).unwrap();
    let back: Iso8608 = round(&road);
    assert_eq!(back, road);
    // A road is validated on the way in: a zero cut-on is refused with the remedy.
    let mut json: serde_json::Value = serde_json::to_value(&road).unwrap();
    json["cut_on"] = serde_json::json!(0.0);
    let e = serde_json::from_value::<Iso8608>(json)
        .unwrap_err()
        .to_string();
    assert!(e.contains("cut-on"), "{e}");
    assert_eq!(round(&RoadClass::H), RoadClass::H);
    assert_eq!(round(&IrregularityLevel::High), IrregularityLevel::High);
    assert_eq!(round(&MovingInput::Frozen), MovingInput::Frozen);
    assert_eq!(
        round(&Convention::ONE_SIDED_CYCLIC),
        Convention::ONE_SIDED_CYCLIC
    );
    let outs = vec![
        Output::relative_displacement("body", "wheel").labelled("travel_m"),
        Output::Location(Location::StateRate(2)),
    ];
    assert_eq!(round(&outs), outs);
    let h = StdHistory {
        times: vec![0.0, 0.5],
        std: vec![vec![1.0, 2.0], vec![3.0, 4.5e-300]],
    };
    let hb = round(&h);
    assert_eq!(hb.times, h.times);
    for (ra, rb) in hb.std.iter().zip(&h.std) {
        for (x, y) in ra.iter().zip(rb) {
            assert!((x - y).abs() <= 2.0 * f64::EPSILON * y.abs(), "{x} vs {y}");
        }
    }
    let modes = randvib::vehicles::QuarterCar::passenger_car()
        .structure()
        .modes()
        .unwrap();
    // serde_json's default float parsing may differ in the last bit.
    for (a, b) in round(&modes).iter().zip(&modes) {
        for (x, y) in [
            (a.frequency_hz, b.frequency_hz),
            (a.damping_ratio, b.damping_ratio),
            (a.re, b.re),
            (a.im, b.im),
        ] {
            assert!((x - y).abs() <= 2.0 * f64::EPSILON * y.abs(), "{x} vs {y}");
        }
    }
}
