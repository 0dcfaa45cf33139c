//! The quarter car on an ISO 8608 road, against the independent SciPy solution of
//! `tests/reference/quarter_car.py` (stationary Lyapunov at constant speed, confirmed by a
//! frequency-domain quadrature; output in `tests/reference/quarter_car.txt`), and the output
//! vocabulary (relative motion, element forces, combinations) it uses.

use faer::Mat;
use randvib::covariance::{
    CrankNicolson, Schedule, TimeGrid, output_std, stationary_covariance,
    stationary_output_covariance,
};
use randvib::excitation::{
    ConstantSpeed, Iso8608, MovingInput, PiecewiseLinearSpeed, RoadClass, SpeedProfile,
};
use randvib::system::{Location, MechanicalBuilder, Output};
use randvib::vehicles::{QuarterCar, QuarterCarParameters};
use randvib::{Error, LinearSystem, OutputMap};

/// `quarter_car.txt`: v, σ(body acceleration), σ(travel), σ(tyre load), σ(road).
const SCIPY: [[f64; 5]; 3] = [
    [
        10.0,
        7.806601772677787e-01,
        8.568701624924735e-03,
        5.319416898069147e+02,
        1.911981028004708e-02,
    ],
    [
        20.0,
        1.098438053659709e+00,
        1.196121475057826e-02,
        7.50841618302505e+02,
        1.911981028004708e-02,
    ],
    [
        30.0,
        1.335068034595537e+00,
        1.43635512247734e-02,
        9.169669790343056e+02,
        1.911981028004708e-02,
    ],
];

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

#[test]
fn stationary_outputs_match_the_scipy_lyapunov_solution() {
    let car = QuarterCar::passenger_car();
    let road = Iso8608::class(RoadClass::C);
    for row in SCIPY {
        for model in [MovingInput::Exact, MovingInput::Frozen] {
            let m = car
                .on_road(&road, ConstantSpeed::new(row[0]).unwrap(), model)
                .unwrap();
            assert_eq!(m.state_dim(), 5);
            let cov = stationary_output_covariance(&m, &m, 0.0).unwrap();
            for k in 0..3 {
                let s = cov[(k, k)].sqrt();
                assert!(
                    rel(s, row[k + 1]) < 1e-9,
                    "v = {} output {k}: {s} vs {}",
                    row[0],
                    row[k + 1]
                );
            }
            let with_road = m
                .clone()
                .with_outputs(&[Output::input(QuarterCar::ROAD)])
                .unwrap();
            let s =
                stationary_output_covariance(&with_road, &with_road, 0.0).unwrap()[(0, 0)].sqrt();
            assert!(rel(s, row[4]) < 1e-9);
        }
    }
}

#[test]
fn output_labels_and_parameters() {
    let car = QuarterCar::passenger_car();
    assert_eq!(car.parameters(), QuarterCarParameters::PASSENGER_CAR);
    let m = car
        .on_road(
            &Iso8608::class(RoadClass::A),
            ConstantSpeed::new(15.0).unwrap(),
            MovingInput::Exact,
        )
        .unwrap();
    assert_eq!(m.output_labels(), QuarterCar::OUTPUT_LABELS.to_vec());
    let modes = car.structure().modes().unwrap();
    assert!(
        (modes[0].frequency_hz - 1.07).abs() < 0.05,
        "{:?}",
        modes[0]
    );
    assert!((modes[1].frequency_hz - 11.2).abs() < 0.3, "{:?}", modes[1]);
    // Class A is 16 times below class C in density: σ four times smaller.
    let mc = car
        .on_road(
            &Iso8608::class(RoadClass::C),
            ConstantSpeed::new(15.0).unwrap(),
            MovingInput::Exact,
        )
        .unwrap();
    let a = stationary_output_covariance(&m, &m, 0.0).unwrap();
    let c = stationary_output_covariance(&mc, &mc, 0.0).unwrap();
    for k in 0..3 {
        assert!(rel(c[(k, k)], 16.0 * a[(k, k)]) < 1e-10);
    }
}

#[test]
fn tyre_damping_needs_a_differentiable_road() {
    let p = QuarterCarParameters {
        tyre_damping: 150.0,
        ..QuarterCarParameters::PASSENGER_CAR
    };
    let car = QuarterCar::new(p).unwrap();
    let v = ConstantSpeed::new(20.0).unwrap();
    let rough = Iso8608::class(RoadClass::C);
    assert!(matches!(
        car.on_road(&rough, v, MovingInput::Exact),
        Err(Error::InvalidModel { .. })
    ));
    let smooth = rough.with_roll_off(3.0).unwrap();
    let m = car.on_road(&smooth, v, MovingInput::Exact).unwrap();
    // The tyre load includes the damper term c_t (u̇ − ẋ_w): check the row against the parts.
    let parts = m
        .clone()
        .with_outputs(&[
            Output::spring_force(QuarterCar::ROAD, QuarterCar::WHEEL),
            Output::damper_force(QuarterCar::ROAD, QuarterCar::WHEEL),
            Output::relative_velocity(QuarterCar::ROAD, QuarterCar::WHEEL),
        ])
        .unwrap();
    let n = m.state_dim();
    let mut c = Mat::<f64>::zeros(3, n);
    m.output_into(0.0, c.as_mut());
    let mut d = Mat::<f64>::zeros(3, n);
    parts.output_into(0.0, d.as_mut());
    for j in 0..n {
        assert!((c[(2, j)] - d[(0, j)] - d[(1, j)]).abs() < 1e-9 * 180e3);
        assert!((d[(1, j)] - 150.0 * d[(2, j)]).abs() < 1e-12 * 180e3);
    }
    assert!(
        QuarterCar::new(QuarterCarParameters {
            sprung_mass: 0.0,
            ..p
        })
        .is_err()
    );
}

#[test]
fn variable_speed_starts_stationary_and_grows_with_speed() {
    // The user case: 10 → 30 m/s over 20 s on class C, model X, from the stationary
    // state at 10 m/s; the body acceleration at the end approaches the 30 m/s value.
    let car = QuarterCar::passenger_car();
    let road = Iso8608::class(RoadClass::C);
    let speed = PiecewiseLinearSpeed::new(vec![0.0, 20.0, 40.0], vec![10.0, 30.0, 30.0]).unwrap();
    assert!((speed.speed(10.0) - 20.0).abs() < 1e-12);
    let m = car.on_road(&road, speed, MovingInput::Exact).unwrap();
    let k0 = stationary_covariance(&m, 0.0).unwrap();
    let grid = TimeGrid::spanning(0.0, 40.0, 2e-3).unwrap();
    let mut cn = CrankNicolson::new(&m).unwrap();
    let h = output_std(
        &m,
        &mut cn,
        k0.as_ref(),
        &grid,
        &m,
        &Schedule::Times(vec![0.0, 40.0]),
    )
    .unwrap();
    let first = &h.std[0];
    let last = h.std.last().unwrap();
    assert!(rel(first[0], SCIPY[0][1]) < 1e-9);
    assert!(
        rel(last[0], SCIPY[2][1]) < 2e-3,
        "{} vs {}",
        last[0],
        SCIPY[2][1]
    );
    assert!(rel(last[2], SCIPY[2][3]) < 2e-3);
    assert!(rel(last[1], SCIPY[2][2]) < 2e-2);
}

#[test]
fn relative_motions_forces_and_combinations_resolve_to_rows() {
    let s = MechanicalBuilder::new()
        .mass("a", 2.0)
        .unwrap()
        .mass("b", 1.0)
        .unwrap()
        .input("base")
        .unwrap()
        .spring("base", "a", 10.0)
        .unwrap()
        .spring("base", "a", 5.0)
        .unwrap()
        .damper("base", "a", 0.5)
        .unwrap()
        .spring("a", "b", 3.0)
        .unwrap()
        .damper("b", "ground", 0.25)
        .unwrap()
        .build()
        .unwrap();
    // [x; r] = [qa, qb, va, vb, u, u̇].
    let rows = s
        .output_rows(&[
            Output::relative_displacement("a", "b"),
            Output::relative_velocity("base", "a"),
            Output::spring_force("base", "a"),
            Output::damper_force("base", "a"),
            Output::element_force("base", "a"),
            Output::damper_force("b", "ground"),
            Output::relative_displacement("b", "ground"),
            Output::combination(
                "2 qa − qb + accel a",
                vec![
                    (2.0, Output::displacement("a")),
                    (-1.0, Output::displacement("b")),
                    (1.0, Output::acceleration("a")),
                ],
            ),
        ])
        .unwrap();
    let expect: [[f64; 6]; 7] = [
        [1.0, -1.0, 0.0, 0.0, 0.0, 0.0],
        [0.0, 0.0, -1.0, 0.0, 0.0, 1.0],
        [-15.0, 0.0, 0.0, 0.0, 15.0, 0.0],
        [0.0, 0.0, -0.5, 0.0, 0.0, 0.5],
        [-15.0, 0.0, -0.5, 0.0, 15.0, 0.5],
        [0.0, 0.0, 0.0, 0.25, 0.0, 0.0],
        [0.0, 1.0, 0.0, 0.0, 0.0, 0.0],
    ];
    for (i, e) in expect.iter().enumerate() {
        for j in 0..6 {
            assert_eq!(rows[(i, j)], e[j], "row {i} col {j}");
        }
    }
    // Acceleration of a: (-(15+3) qa + 3 qb - 0.5 va + 15 u + 0.5 u̇) / 2.
    let acc = [-9.0, 1.5, -0.25, 0.0, 7.5, 0.25];
    let two = [2.0, -1.0, 0.0, 0.0, 0.0, 0.0];
    for j in 0..6 {
        assert!((rows[(7, j)] - (two[j] + acc[j])).abs() < 1e-15);
    }
    // Labels, unknown elements, and single-location resolution.
    assert_eq!(Output::spring_force("a", "b").label(), "a–b spring force");
    assert_eq!(Output::displacement("a").labelled("qa_m").label(), "qa_m");
    let e = s
        .output_rows(&[Output::spring_force("a", "ground")])
        .unwrap_err();
    assert!(matches!(e, Error::UnknownName { .. }), "{e}");
    let e = s
        .output_rows(&[Output::damper_force("a", "b")])
        .unwrap_err();
    assert!(e.to_string().contains("a–b"), "{e}");
    assert!(matches!(
        s.output_rows(&[Output::relative_displacement("a", "nowhere")]),
        Err(Error::UnknownName { .. })
    ));
    assert!(matches!(
        s.output_rows(&[Output::combination("empty", vec![])]),
        Err(Error::InvalidModel { .. })
    ));
    assert!(matches!(
        s.output_rows(&[Output::combination(
            "loc",
            vec![(1.0, Output::Location(Location::State(0)))]
        )]),
        Err(Error::InvalidModel { .. })
    ));
}

#[test]
fn a_linear_combination_of_states_on_a_series() {
    let car = QuarterCar::passenger_car();
    let m = car
        .on_road(
            &Iso8608::class(RoadClass::B),
            ConstantSpeed::new(25.0).unwrap(),
            MovingInput::Exact,
        )
        .unwrap();
    // Travel as a combination of states 0 and 1 equals the named travel.
    let comb = m
        .clone()
        .with_outputs(&[
            Output::combination(
                "travel by hand",
                vec![
                    (1.0, Output::Location(Location::State(0))),
                    (-1.0, Output::Location(Location::State(1))),
                ],
            ),
            Output::relative_displacement("body", "wheel"),
        ])
        .unwrap();
    let cov = stationary_output_covariance(&comb, &comb, 0.0).unwrap();
    assert!(rel(cov[(0, 0)], cov[(1, 1)]) < 1e-14);
    assert!(rel(cov[(0, 1)], cov[(0, 0)]) < 1e-14);
    assert_eq!(comb.output_labels()[0], "travel by hand");
    // A multi-term output has no single location.
    assert!(matches!(
        comb.locate(&Output::relative_displacement("body", "wheel")),
        Err(Error::InvalidModel { .. })
    ));
    assert_eq!(
        comb.locate_terms(&Output::relative_displacement("body", "wheel"))
            .unwrap()
            .len(),
        2
    );
    // The helper checks the output map's width.
    let bad = Mat::<f64>::zeros(1, 3);
    assert!(matches!(
        stationary_output_covariance(&m, &bad, 0.0),
        Err(Error::DimensionMismatch { .. })
    ));
}

/// `quarter_car_wk.txt` (`tests/reference/quarter_car_wk.py`: ISO 2631-1 Wk written from the
/// standard as a rational function, cascaded with the car; Lyapunov and quadrature agree to
/// 5e-14): v, σ of the Wk-weighted body acceleration.
const SCIPY_WK: [[f64; 2]; 3] = [
    [10.0, 6.411784151382978e-01],
    [20.0, 9.050117563230153e-01],
    [30.0, 1.105109264994268e+00],
];

#[test]
fn wk_weighted_acceleration_matches_the_scipy_cascade_and_passes_the_other_outputs_through() {
    use randvib::comfort::{Weighting, weigh_outputs};
    let car = QuarterCar::passenger_car();
    let road = Iso8608::class(RoadClass::C);
    for (wk, row) in SCIPY_WK.iter().zip(SCIPY) {
        let m = car
            .on_road(
                &road,
                ConstantSpeed::new(wk[0]).unwrap(),
                MovingInput::Exact,
            )
            .unwrap();
        let w = weigh_outputs(m, vec![(0, Weighting::wk())]).unwrap();
        assert_eq!(w.output_dim(), 4);
        let cov = stationary_output_covariance(&w, &w, 0.0).unwrap();
        let aw = cov[(0, 0)].sqrt();
        assert!(
            rel(aw, wk[1]) < 1e-9,
            "v = {}: a_w {aw} vs {}",
            wk[0],
            wk[1]
        );
        for k in 0..3 {
            let s = cov[(k + 1, k + 1)].sqrt();
            assert!(rel(s, row[k + 1]) < 1e-9, "v = {} output {k}: {s}", wk[0]);
        }
    }
    // An output the car does not have is refused, naming the index.
    let m = car
        .on_road(&road, ConstantSpeed::new(20.0).unwrap(), MovingInput::Exact)
        .unwrap();
    let err = weigh_outputs(m, vec![(3, Weighting::wk())]).unwrap_err();
    assert!(
        matches!(err, Error::OutOfRange { value, max, .. } if value == 3.0 && max == 2.0),
        "{err}"
    );
}
