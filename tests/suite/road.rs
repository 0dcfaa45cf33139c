//! ISO 8608 road spectra: class levels, the regularized formula, the closed-form and the
//! numerically integrated variance, the rational fit for w ≠ 2 and its stated error, and
//! rough (first-order) profiles under a moving structure that does or does not read u̇.

use randvib::excitation::{
    ConstantSpeed, Convention, Iso8608, Iso8608Parameters, MovingInput, ProfileInput, RoadClass,
    Spectrum,
};
use randvib::system::{MechanicalBuilder, Output, Series};
use randvib::{Error, LinearSystem, OutputMap};
use std::f64::consts::PI;

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// ∫₀^∞ f(n) dn for a density `∝ (n² + n_c²)^(−w/2)`-like `f`: `n = n_c cot φ`,
/// `φ = (π/2) ψ⁴` (which smooths the endpoint behaviour `φ^(w−2)` for `w ≥ 1.5`), composite
/// Simpson in `ψ ∈ [0, 1]`.
fn integrate_half_line(f: &dyn Fn(f64) -> f64, nc: f64) -> f64 {
    let k = 100_000;
    let h = 1.0 / k as f64;
    let g = |psi: f64| {
        if psi <= 0.0 {
            return 0.0;
        }
        let phi = 0.5 * PI * psi.powi(4);
        let s = phi.sin();
        f(nc * phi.cos() / s) * nc / (s * s) * 2.0 * PI * psi.powi(3)
    };
    let mut s = g(0.0) + g(1.0);
    for i in 1..k {
        s += g(i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 };
    }
    s * h / 3.0
}

#[test]
fn class_levels_are_geometric_means_not_upper_bounds() {
    let expect = [
        16.0, 64.0, 256.0, 1024.0, 4096.0, 16384.0, 65536.0, 262144.0,
    ];
    for (c, e) in RoadClass::ALL.iter().zip(expect) {
        assert!(rel(c.reference_level(), e * 1e-6) < 1e-15);
        assert!(rel(c.upper_bound(), 2.0 * e * 1e-6) < 1e-15);
        let r = Iso8608::class(*c);
        assert_eq!(r.parameters().waviness, 2.0);
        assert_eq!(r.fit_error(), 0.0);
        assert_eq!(r.convention(), Convention::ONE_SIDED_CYCLIC);
    }
    assert_eq!(RoadClass::A.lower_bound(), 0.0);
    assert!(rel(RoadClass::C.lower_bound(), 128e-6) < 1e-15);
    assert_eq!(RoadClass::from_letter('c').unwrap(), RoadClass::C);
    assert!(matches!(
        RoadClass::from_letter('J'),
        Err(Error::UnknownName { .. })
    ));
}

#[test]
fn class_density_is_the_regularized_formula() {
    for c in RoadClass::ALL {
        let r = Iso8608::class(c);
        let g0 = c.reference_level();
        for n in [1e-4, 0.011, 0.05, 0.1, 0.5, 1.0, 2.83, 10.0] {
            let formula = g0 * 0.01 / (n * n + 0.011 * 0.011);
            assert!(rel(r.density(n), formula) < 1e-13, "{c:?} {n}");
            assert!(rel(r.target_density(n), formula) < 1e-13);
        }
        // The standard's density, far above the cut-on.
        assert!(rel(r.density(1.0), r.standard_density(1.0)) < 1.3e-4);
        assert!(rel(r.standard_density(0.1), g0) < 1e-15);
        // Other conventions: two-sided angular S(Ω) = G(Ω/2π) / (2 · 2π).
        let om = 2.0;
        let s = r.density_in(om, Convention::TWO_SIDED_ANGULAR);
        assert!(rel(s, r.density(om / (2.0 * PI)) / (4.0 * PI)) < 1e-13);
    }
}

#[test]
fn class_variance_closed_form_lyapunov_and_quadrature_agree() {
    for c in RoadClass::ALL {
        let r = Iso8608::class(c);
        let closed = PI * c.reference_level() * 0.01 / (2.0 * 0.011);
        let lyap = r.variance().unwrap();
        assert!(rel(lyap, closed) < 1e-12, "{c:?}");
        assert!(rel(r.target_variance(), closed) < 1e-13);
        let num = integrate_half_line(&|n| r.density(n), 0.011);
        assert!(rel(num, closed) < 1e-9, "{c:?} {num} {closed}");
    }
    // Class C, default cut-on: σ = 19.12 mm; halving the cut-on multiplies σ² by 2.
    let c = Iso8608::class(RoadClass::C);
    assert!((c.variance().unwrap().sqrt() - 19.119810280047e-3).abs() < 1e-14);
    let half = c.with_cut_on(0.0055).unwrap();
    assert!(rel(half.variance().unwrap(), 2.0 * c.variance().unwrap()) < 1e-12);
}

#[test]
fn pure_power_law_needs_a_cut_on() {
    let e = Iso8608::new(256e-6, 2.0, 0.0).unwrap_err();
    assert!(matches!(e, Error::InvalidModel { .. }));
    let msg = e.to_string();
    assert!(msg.contains("cut-on") && msg.contains("0.011"), "{msg}");
    assert!(matches!(
        Iso8608::new(256e-6, 2.0, -1.0),
        Err(Error::NonPositive { .. })
    ));
    assert!(matches!(
        Iso8608::new(256e-6, 1.0, 0.011),
        Err(Error::OutOfRange { .. })
    ));
    assert!(matches!(
        Iso8608::new(-1.0, 2.0, 0.011),
        Err(Error::Negative { .. })
    ));
}

#[test]
fn waviness_fit_meets_its_stated_error() {
    for (w, bound) in [
        (1.5, 0.013),
        (1.75, 0.0075),
        (2.25, 0.0038),
        (2.5, 0.0071),
        (3.0, 0.0111),
        (3.5, 0.0095),
    ] {
        let r = Iso8608::new(256e-6, w, 0.011).unwrap();
        let err = r.fit_error();
        assert!(err > 0.0 && err < bound, "w = {w}: fit error {err}");
        // The stated error holds on a finer grid than the one it was computed on.
        let mut worst: f64 = 0.0;
        for k in 0..=3000 {
            let n = 0.011 * (2.83f64 / 0.011).powf(k as f64 / 3000.0);
            worst = worst.max(rel(r.density(n), r.target_density(n)));
        }
        assert!(
            worst < 1.02 * err + 1e-12,
            "w = {w}: {worst} vs stated {err}"
        );
        // Its variance: the Lyapunov value of the fit against the closed form of the target
        // (the fit's density departs from the target only above 10 n_h and within err).
        let v_fit = r.variance().unwrap();
        let v_target = r.target_variance();
        assert!(
            rel(v_fit, v_target) < 2.0 * err,
            "w = {w}: {v_fit} vs {v_target}"
        );
        let num = integrate_half_line(&|n| r.target_density(n), 0.011);
        assert!(rel(num, v_target) < 1e-8, "w = {w}");
        // At n₀ the standard's level is recovered up to the regularization and the fit.
        let at_n0 = r.density(0.1) / r.standard_density(0.1);
        assert!((at_n0 - 1.0).abs() < err + 0.025, "w = {w}: {at_n0}");
    }
    // More pairs per decade: a smaller error.
    let r2 = Iso8608::new(256e-6, 2.5, 0.011).unwrap();
    let r3 = r2.with_pairs_per_decade(3).unwrap();
    assert!(r3.fit_error() < 0.5 * r2.fit_error());
}

#[test]
fn roll_off_makes_the_profile_differentiable() {
    let r = Iso8608::class(RoadClass::B).with_roll_off(3.0).unwrap();
    for n in [0.01, 0.3, 3.0, 30.0] {
        assert!(rel(r.density(n), r.target_density(n)) < 1e-13);
    }
    let p = ProfileInput::new(&r, ConstantSpeed::new(20.0).unwrap(), MovingInput::Exact).unwrap();
    assert!(p.has_slope());
}

fn quarter(tyre_damping: f64) -> randvib::system::Structure {
    MechanicalBuilder::new()
        .mass("body", 400.0)
        .unwrap()
        .mass("wheel", 40.0)
        .unwrap()
        .input("road")
        .unwrap()
        .spring("wheel", "body", 20e3)
        .unwrap()
        .damper("wheel", "body", 1.5e3)
        .unwrap()
        .spring("road", "wheel", 180e3)
        .unwrap()
        .damper("road", "wheel", tyre_damping)
        .unwrap()
        .build()
        .unwrap()
}

#[test]
fn rough_profile_is_accepted_where_u_dot_is_not_read() {
    let road = Iso8608::class(RoadClass::C);
    let v = ConstantSpeed::new(20.0).unwrap();
    // The strict constructor still refuses it (the structure is unknown there).
    assert!(matches!(
        ProfileInput::new(&road, v, MovingInput::Exact),
        Err(Error::InvalidModel { .. })
    ));
    for model in [MovingInput::Exact, MovingInput::Frozen] {
        let car = quarter(0.0);
        let input = ProfileInput::for_structure(&road, v, model, &car).unwrap();
        assert!(!input.has_slope());
        assert!(input.output_defined(ProfileInput::<ConstantSpeed>::U));
        assert!(!input.output_defined(ProfileInput::<ConstantSpeed>::U_DOT));
        let series = Series::new(input, car).unwrap();
        assert_eq!(series.state_dim(), 5);
        // u̇ itself cannot be selected.
        let e = series
            .clone()
            .with_outputs(&[Output::input_velocity("road")])
            .unwrap_err();
        assert!(matches!(e, Error::InvalidModel { .. }), "{e}");
        series.with_outputs(&[Output::input("road")]).unwrap();
    }
    // With a tyre damper u̇ is really needed: the error names it.
    let damped = quarter(100.0);
    let e = ProfileInput::for_structure(&road, v, MovingInput::Exact, &damped).unwrap_err();
    assert!(matches!(e, Error::InvalidModel { .. }));
    // And a rough input built directly is refused by the series connection.
    let rough = ProfileInput::displacement_only(&road, v, MovingInput::Exact).unwrap();
    let e = Series::new(rough, damped.clone()).unwrap_err();
    assert!(e.to_string().contains("u̇"), "{e}");
    // A differentiable road (roll-off) feeds the damped car.
    let smooth = road.with_roll_off(3.0).unwrap();
    let input = ProfileInput::for_structure(&smooth, v, MovingInput::Exact, &damped).unwrap();
    assert!(input.has_slope());
    Series::new(input, damped).unwrap();
}

#[test]
fn parameters_round_trip_through_their_struct() {
    let p = Iso8608Parameters {
        waviness: 2.5,
        roll_off: Some(4.0),
        ..Iso8608Parameters::class(RoadClass::D)
    };
    let r = Iso8608::from_parameters(p).unwrap();
    assert_eq!(r.parameters(), p);
    assert_eq!(Iso8608::try_from(p).unwrap(), r);
}
