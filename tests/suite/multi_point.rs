//! The multi-point profile input: Padé delay accuracy against the exact cross-covariance of
//! the spatial filter (`H e^{Fd} P Hᵀ`) and against the frequency-domain integral
//! `∫ S(Ω) cos(Ωd) dΩ`, and the bad-input errors.

use randvib::Error;
use randvib::excitation::{
    ConstantSpeed, Convention, DelayOptions, IrregularityLevel, MultiPointInput, OreB176,
    PadeDelay, SinusoidalSpeed, Spectrum,
};
use randvib::{LinearSystem, OutputMap};

fn low() -> OreB176 {
    OreB176::paper(IrregularityLevel::Low)
}

/// `∫_{−∞}^{∞} S₂(Ω) cos(Ωd) dΩ` by the substitution `Ω = tan θ · Ω_c` and a composite
/// Simpson rule (independent of the state-space route).
fn frequency_domain_cross(track: &OreB176, d: f64) -> f64 {
    let n = 400_000;
    let (a, b) = (0.0, std::f64::consts::FRAC_PI_2 * (1.0 - 1e-9));
    let h = (b - a) / n as f64;
    let wc = OreB176::OMEGA_C;
    let f = |th: f64| {
        let om = wc * th.tan();
        let jac = wc / th.cos().powi(2);
        track.density_in(om, Convention::TWO_SIDED_ANGULAR) * (om * d).cos() * jac
    };
    let mut s = f(a) + f(b);
    for k in 1..n {
        let w = if k % 2 == 1 { 4.0 } else { 2.0 };
        s += w * f(a + k as f64 * h);
    }
    2.0 * s * h / 3.0
}

fn rel_error(track: &OreB176, offsets: &[f64], options: DelayOptions) -> (f64, usize) {
    let input =
        MultiPointInput::new(track, ConstantSpeed::new(30.0).unwrap(), offsets, options).unwrap();
    let acc = input.accuracy();
    (acc.covariance_error, acc.states)
}

#[test]
fn exact_cross_covariance_matches_the_frequency_domain_integral() {
    let track = low();
    let input = MultiPointInput::new(
        &track,
        ConstantSpeed::new(30.0).unwrap(),
        &[0.0],
        DelayOptions::new(),
    )
    .unwrap();
    let var = input.exact_cross_covariance(0.0).unwrap();
    for d in [0.0, 2.5, 17.5, 20.0] {
        let fd = frequency_domain_cross(&track, d);
        let ss = input.exact_cross_covariance(d).unwrap();
        assert!((fd - ss).abs() < 1e-6 * var, "d = {d}: {fd} vs {ss}");
    }
}

#[test]
fn one_section_and_cascades_on_ore_b176() {
    let track = low();
    // One [4/4] section over 2.5 m and over 17.5 m.
    let one = |l: f64| rel_error(&track, &[0.0, l], DelayOptions::new().max_section_length(l)).0;
    let (e25, e175) = (one(2.5), one(17.5));
    eprintln!("one [4/4] section: L = 2.5 m: {e25:.2e}, L = 17.5 m: {e175:.2e}");
    assert!(e25 < 1e-6, "{e25}");
    assert!(e175 > 1e-4 && e175 < 1e-2, "{e175}");
    // Four sections over 17.5 m (16 states).
    let (e4, states) = rel_error(
        &track,
        &[0.0, 17.5],
        DelayOptions::new().max_section_length(17.5 / 4.0),
    );
    eprintln!("four [4/4] sections over 17.5 m ({states} states): {e4:.2e}");
    assert_eq!(states, 16);
    assert!(e4 < 1e-7, "{e4}");
}

#[test]
fn automatic_choice_meets_the_tolerance_for_a_four_axle_vehicle() {
    let track = low();
    let offsets = [0.0, 2.5, 17.5, 20.0];
    for tol in [1e-4, 1e-6, 1e-8] {
        let input = MultiPointInput::new(
            &track,
            SinusoidalSpeed::paper(),
            &offsets,
            DelayOptions::new().tolerance(tol),
        )
        .unwrap();
        let acc = input.accuracy();
        eprintln!(
            "tol {tol:.0e}: sections {:?}, {} states, u error {:.2e}, slope error {:.2e}",
            acc.sections, acc.states, acc.covariance_error, acc.slope_covariance_error
        );
        assert!(acc.covariance_error <= tol && acc.slope_covariance_error <= tol);
        // Independent check of every pair against the frequency-domain integral.
        let p = input.stationary_covariance().unwrap();
        let h = input.profile_rows();
        let var = input.exact_cross_covariance(0.0).unwrap();
        for i in 0..4 {
            for j in i..4 {
                let mut model = 0.0;
                for a in 0..p.nrows() {
                    for b in 0..p.nrows() {
                        model += h[(i, a)] * p[(a, b)] * h[(j, b)];
                    }
                }
                let exact = input
                    .exact_cross_covariance(offsets[j] - offsets[i])
                    .unwrap();
                assert!(
                    (model - exact).abs() <= tol * var * 1.0001 + 1e-12 * var,
                    "{i},{j}"
                );
            }
        }
    }
}

#[test]
fn outputs_are_u_then_u_dot() {
    let track = low();
    let v = 27.0;
    let input = MultiPointInput::new(
        &track,
        ConstantSpeed::new(v).unwrap(),
        &[0.0, 2.5],
        DelayOptions::new(),
    )
    .unwrap();
    let n = input.state_dim();
    let mut c = faer::Mat::<f64>::zeros(4, n);
    input.output_into(0.0, c.as_mut());
    let hf = input.slope_rows();
    for j in 0..n {
        assert_eq!(c[(0, j)], input.profile_rows()[(0, j)]);
        assert!((c[(3, j)] - v * hf[(1, j)]).abs() < 1e-12 * (1.0 + hf[(1, j)].abs()));
    }
    assert!(input.is_time_invariant());
    // Every point's own variance is exact (all-pass delays).
    let p = input.stationary_covariance().unwrap();
    let h = input.profile_rows();
    let mut var_rear = 0.0;
    for a in 0..n {
        for b in 0..n {
            var_rear += h[(1, a)] * p[(a, b)] * h[(1, b)];
        }
    }
    let var = track.variance().unwrap();
    assert!((var_rear - var).abs() < 1e-9 * var);
}

#[test]
fn bad_input_names_the_argument() {
    let track = low();
    let speed = || ConstantSpeed::new(30.0).unwrap();
    let new = |o: &[f64], opt: DelayOptions| MultiPointInput::new(&track, speed(), o, opt);
    let msg = |e: Error| e.to_string();
    let e = new(&[0.0, -2.5], DelayOptions::new()).unwrap_err();
    assert!(matches!(e, Error::NonPositive { .. }) && msg(e).contains("axle offset"));
    let e = new(&[0.0, 2.5, 2.5], DelayOptions::new()).unwrap_err();
    assert!(matches!(e, Error::InvalidModel { .. }) && msg(e).contains("zero axle spacing"));
    let e = new(&[0.0, 17.5, 2.5], DelayOptions::new()).unwrap_err();
    assert!(matches!(e, Error::InvalidModel { .. }) && msg(e).contains("wrong order"));
    let e = new(&[1.0, 2.5], DelayOptions::new()).unwrap_err();
    assert!(matches!(e, Error::OutOfRange { .. }) && msg(e).contains("first contact point"));
    let e = new(&[], DelayOptions::new()).unwrap_err();
    assert!(matches!(e, Error::InvalidModel { .. }));
    for order in [0, 11] {
        let e = new(&[0.0, 2.5], DelayOptions::new().order(order)).unwrap_err();
        assert!(matches!(e, Error::OutOfRange { .. }) && msg(e).contains("Padé section order"));
    }
    assert!(PadeDelay::new(0, 1, 1.0).is_err() && PadeDelay::new(4, 0, 1.0).is_err());
    assert!(PadeDelay::new(4, 1, -1.0).is_err());
    let e = new(&[0.0, 2.5], DelayOptions::new().tolerance(0.0)).unwrap_err();
    assert!(msg(e).contains("delay tolerance"));
    let e = new(&[0.0, 2.5], DelayOptions::new().max_section_length(-1.0)).unwrap_err();
    assert!(msg(e).contains("section length"));
    let e = new(
        &[0.0, 175.0],
        DelayOptions::new().tolerance(1e-12).max_states(8),
    )
    .unwrap_err();
    assert!(matches!(e, Error::NoConvergence { .. }));
    // The rear axle before the start of the profile.
    let input = new(&[0.0, 2.5, 17.5, 20.0], DelayOptions::new()).unwrap();
    let e = input.clone().starting_at(10.0).unwrap_err();
    assert!(matches!(e, Error::OutOfRange { .. }) && msg(e).contains("start position"));
    assert!(input.starting_at(20.0).is_ok());
}

/// A speed profile whose distance is not finite is an error of the profile-per-path Monte
/// Carlo (a NaN position used to be clamped into a zero-length profile step).
#[test]
fn profile_monte_carlo_rejects_a_non_finite_speed_profile() {
    struct Broken;
    impl randvib::excitation::SpeedProfile for Broken {
        fn speed(&self, t: f64) -> f64 {
            if t > 0.05 { f64::NAN } else { 20.0 }
        }
        fn acceleration(&self, _t: f64) -> f64 {
            0.0
        }
        fn distance(&self, t: f64) -> f64 {
            if t > 0.05 { f64::NAN } else { 20.0 * t }
        }
    }
    let vehicle = randvib::vehicles::RailVehicle::passenger();
    let track = randvib::excitation::OreB176::paper(randvib::excitation::IrregularityLevel::Low);
    let filter = randvib::excitation::ToShapingFilter::to_shaping_filter(&track).unwrap();
    let s = vehicle.structure();
    let rows = vehicle.catalogue();
    let mut c = faer::Mat::<f64>::zeros(rows.len(), rows[0].1.len());
    for (i, (_, r)) in rows.iter().enumerate() {
        for (j, &x) in r.iter().enumerate() {
            c[(i, j)] = x;
        }
    }
    let r = randvib::monte_carlo::ProfileMonteCarlo::new(
        &filter,
        &Broken,
        &vehicle.parameters().offsets(),
        s.a(),
        s.e(),
        c.as_ref(),
        1e-2,
        20,
        5,
    );
    let e = r.unwrap_err();
    assert!(matches!(e, Error::NonFinite { .. }), "{e}");
    assert!(e.to_string().contains("speed profile"), "{e}");
}
