//! Tests of the mechanical builder: assembly of `M, C, K, F₀, F₁`, the first-order form, modes
//! against an independent reference, free-body detection, white-force use, and every
//! validation error with its message.

use faer::{Mat, MatRef, mat};
use randvib::system::{Location, MechanicalBuilder, Output, Structure};
use randvib::{Error, LinearSystem};

use crate::common;

use common::lyapunov_kron;

fn paper_builder() -> MechanicalBuilder {
    MechanicalBuilder::new()
        .mass("bogie", 3000.0)
        .and_then(|b| b.mass("body", 13000.0))
        .and_then(|b| b.input("track"))
        .and_then(|b| b.spring("track", "bogie", 3.0e6))
        .and_then(|b| b.damper("track", "bogie", 1.2e5))
        .and_then(|b| b.spring("bogie", "body", 1.5e6))
        .and_then(|b| b.damper("bogie", "body", 1.0e5))
        .unwrap()
}

fn assert_mat_eq(what: &str, got: MatRef<'_, f64>, want: MatRef<'_, f64>) {
    assert_eq!(
        (got.nrows(), got.ncols()),
        (want.nrows(), want.ncols()),
        "{what}: shape"
    );
    for i in 0..want.nrows() {
        for j in 0..want.ncols() {
            assert_eq!(got[(i, j)], want[(i, j)], "{what}[{i},{j}]");
        }
    }
}

/// Paper eq. (15), typed from the paper (its F₁ u̇ and F₀ u columns for the single input).
#[test]
fn builder_reproduces_paper_eq_15_exactly() {
    let s = paper_builder().build().unwrap();
    let (m1, m2, k1, b1, k2, b2) = (3000.0, 13000.0, 3.0e6, 1.2e5, 1.5e6, 1.0e5);
    assert_mat_eq("M", s.mass_matrix(), mat![[m1, 0.0], [0.0, m2]].as_ref());
    assert_mat_eq(
        "C",
        s.damping_matrix(),
        mat![[b1 + b2, -b2], [-b2, b2]].as_ref(),
    );
    assert_mat_eq(
        "K",
        s.stiffness_matrix(),
        mat![[k1 + k2, -k2], [-k2, k2]].as_ref(),
    );
    assert_mat_eq("F0", s.f0(), mat![[k1], [0.0]].as_ref());
    assert_mat_eq("F1", s.f1(), mat![[b1], [0.0]].as_ref());
    assert_eq!(s.dof_names(), ["bogie", "body"]);
    assert_eq!(s.input_names(), ["track"]);
    assert_eq!(s.element_labels().len(), 4);
    assert_eq!(s.element_labels()[0], "track–bogie");
    // First-order form, x = [x1, x2, x1', x2'], r = [u, u'].
    let a = mat![
        [0.0, 0.0, 1.0, 0.0],
        [0.0, 0.0, 0.0, 1.0],
        [-(k1 + k2) / m1, k2 / m1, -(b1 + b2) / m1, b2 / m1],
        [k2 / m2, -k2 / m2, b2 / m2, -b2 / m2],
    ];
    let e = mat![[0.0, 0.0], [0.0, 0.0], [k1 / m1, b1 / m1], [0.0, 0.0]];
    assert_mat_eq("A_s", s.a(), a.as_ref());
    assert_mat_eq("E_s", s.e(), e.as_ref());
    assert!(s.floating_dofs().is_empty());
}

/// Modes against the roots of det(M s² + C s + K) from numpy
/// (tests/reference/vehicle_modes.py) and MODEL.md's rounded 1.39 Hz / 0.245, 6.2 Hz / 0.98.
#[test]
fn paper_modes_match_characteristic_polynomial_roots() {
    let s = paper_builder().build().unwrap();
    let modes = s.modes().unwrap();
    assert_eq!(modes.len(), 2);
    let reference = [
        (
            1.386723239111538e+00,
            2.446675868909142e-01,
            -2.131798246461437e+00,
            8.448223852700396e+00,
        ),
        (
            6.204751932912831e+00,
            9.844921248517164e-01,
            -3.838102226635908e+01,
            6.839197246602414e+00,
        ),
    ];
    for (m, (f, z, re, im)) in modes.iter().zip(reference) {
        assert!((m.frequency_hz - f).abs() < 1e-10 * f, "{m:?}");
        assert!((m.damping_ratio - z).abs() < 1e-10, "{m:?}");
        assert!((m.re - re).abs() < 1e-9 * re.abs(), "{m:?}");
        assert!((m.im - im).abs() < 1e-9 * im.abs(), "{m:?}");
    }
    assert_eq!(format!("{:.2}", modes[0].frequency_hz), "1.39");
    assert_eq!(format!("{:.3}", modes[0].damping_ratio), "0.245");
    assert_eq!(format!("{:.1}", modes[1].frequency_hz), "6.2");
    assert_eq!(format!("{:.2}", modes[1].damping_ratio), "0.98");
}

/// Two inputs, ground elements, parallel elements and a declared-order DOF.
#[test]
fn general_assembly_with_ground_parallel_elements_and_two_inputs() {
    let s = MechanicalBuilder::new()
        .dof("a")
        .unwrap()
        .mass("b", 2.0)
        .unwrap()
        .mass("a", 4.0)
        .unwrap()
        .input("front")
        .unwrap()
        .input("rear")
        .unwrap()
        .spring("front", "a", 10.0)
        .unwrap()
        .spring("front", "a", 5.0) // parallel: adds
        .unwrap()
        .damper("rear", "b", 3.0)
        .unwrap()
        .spring("a", "b", 7.0)
        .unwrap()
        .spring_to_ground("b", 11.0)
        .unwrap()
        .damper_to_ground("a", 0.5)
        .unwrap()
        .spring("b", "ground", 1.0)
        .unwrap()
        .build()
        .unwrap();
    assert_eq!(s.dof_names(), ["a", "b"]);
    assert_eq!(
        (s.dof_index("b").unwrap(), s.input_index("rear").unwrap()),
        (1, 1)
    );
    assert_mat_eq("M", s.mass_matrix(), mat![[4.0, 0.0], [0.0, 2.0]].as_ref());
    assert_mat_eq(
        "K",
        s.stiffness_matrix(),
        mat![[22.0, -7.0], [-7.0, 19.0]].as_ref(),
    );
    assert_mat_eq(
        "C",
        s.damping_matrix(),
        mat![[0.5, 0.0], [0.0, 3.0]].as_ref(),
    );
    assert_mat_eq("F0", s.f0(), mat![[15.0, 0.0], [0.0, 0.0]].as_ref());
    assert_mat_eq("F1", s.f1(), mat![[0.0, 0.0], [0.0, 3.0]].as_ref());
    // r = [u_front, u_rear, u_front', u_rear'].
    assert_eq!(s.input_dim(), 4);
    assert_eq!(s.e()[(2, 0)], 15.0 / 4.0);
    assert_eq!(s.e()[(3, 3)], 3.0 / 2.0);
    assert_eq!(s.e()[(3, 1)], 0.0);
}

/// A mass held only by a damper is a free body: reported by `floating_dofs`, zero eigenvalue.
#[test]
fn free_body_is_detected_and_has_a_zero_eigenvalue() {
    let s = MechanicalBuilder::new()
        .mass("held", 1.0)
        .unwrap()
        .mass("loose", 1.0)
        .unwrap()
        .mass("dangling", 1.0)
        .unwrap()
        .input("base")
        .unwrap()
        .spring("base", "held", 4.0)
        .unwrap()
        .damper("held", "loose", 1.0)
        .unwrap()
        .spring("loose", "dangling", 2.0)
        .unwrap()
        .build()
        .unwrap();
    assert_eq!(s.floating_dofs(), ["loose", "dangling"]);
    let ev = s.a().eigenvalues().unwrap();
    let smallest = ev
        .iter()
        .map(|z| z.re.hypot(z.im))
        .fold(f64::INFINITY, f64::min);
    assert!(smallest < 1e-12, "{smallest}");
    // Chain anchored through a spring: nothing floats.
    let s = MechanicalBuilder::new()
        .mass("x", 1.0)
        .unwrap()
        .mass("y", 1.0)
        .unwrap()
        .spring("y", "x", 1.0)
        .unwrap()
        .spring_to_ground("x", 1.0)
        .unwrap()
        .build()
        .unwrap();
    assert!(s.floating_dofs().is_empty());
}

/// White force on a grounded SDOF: var x = W/(2 c k), var x' = W/(2 c m) (closed form).
#[test]
fn white_force_noise_gives_closed_form_stationary_variances() {
    let (m, c, k, w) = (2.0, 0.6, 50.0, 3.0);
    let s = MechanicalBuilder::new()
        .mass("m", m)
        .unwrap()
        .spring_to_ground("m", k)
        .unwrap()
        .damper_to_ground("m", c)
        .unwrap()
        .build()
        .unwrap();
    let sys = s.with_force_noise(&["m"], mat![[w]]).unwrap();
    assert!(sys.is_time_invariant());
    let mut a = Mat::zeros(2, 2);
    let mut b = Mat::zeros(2, 1);
    sys.drift_into(0.0, a.as_mut());
    sys.diffusion_into(0.0, b.as_mut());
    assert_eq!(b[(1, 0)], 1.0 / m);
    let q = &b * mat![[w]] * b.transpose();
    let kk = lyapunov_kron(a.as_ref(), q.as_ref());
    let vx = w / (2.0 * c * k);
    let vv = w / (2.0 * c * m);
    assert!((kk[(0, 0)] - vx).abs() < 1e-12 * vx, "{}", kk[(0, 0)]);
    assert!((kk[(1, 1)] - vv).abs() < 1e-12 * vv, "{}", kk[(1, 1)]);
    assert!(kk[(0, 1)].abs() < 1e-12 * vx);

    assert_eq!(
        s.with_force_noise(&["nope"], mat![[w]])
            .unwrap_err()
            .to_string(),
        "unknown degree of freedom `nope` (defined: m): define it before referring to it"
    );
    assert!(matches!(
        s.with_force_noise(&[], mat![[w]]).unwrap_err(),
        Error::InvalidModel { .. }
    ));
    assert!(matches!(
        s.with_force_noise(&["m"], mat![[-1.0]]).unwrap_err(),
        Error::NotPositiveSemidefinite { .. }
    ));
}

fn err(r: Result<impl std::fmt::Debug, Error>) -> Error {
    r.expect_err("expected an error")
}

fn err_s(r: Result<Structure, Error>) -> Error {
    r.expect_err("expected an error")
}

#[test]
fn mass_values_are_validated_and_named() {
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let e = err(MechanicalBuilder::new().mass("bogie", bad));
        assert_eq!(
            e,
            Error::InvalidElement {
                kind: "mass",
                name: "bogie".into(),
                problem: "mass must be finite and strictly positive (kg)"
            }
        );
        assert_eq!(
            e.to_string(),
            "invalid mass `bogie`: mass must be finite and strictly positive (kg)"
        );
    }
}

#[test]
fn spring_and_damper_values_are_validated_and_named() {
    let b = MechanicalBuilder::new()
        .mass("bogie", 1.0)
        .unwrap()
        .input("track")
        .unwrap();
    for bad in [-1.0, f64::NAN, f64::NEG_INFINITY] {
        assert_eq!(
            err(b.clone().spring("track", "bogie", bad)).to_string(),
            "invalid spring `track–bogie`: stiffness must be finite and non-negative (N/m)"
        );
        assert_eq!(
            err(b.clone().damper("bogie", "track", bad)).to_string(),
            "invalid damper `bogie–track`: damping must be finite and non-negative (N s/m)"
        );
    }
    // Zero is admissible for a single element.
    assert!(b.clone().spring("track", "bogie", 0.0).is_ok());
}

#[test]
fn unknown_and_duplicate_names() {
    let b = MechanicalBuilder::new()
        .mass("bogie", 1.0)
        .unwrap()
        .input("track")
        .unwrap();
    let e = err(b.clone().spring("track", "boogie", 1.0));
    assert_eq!(
        e,
        Error::UnknownName {
            kind: "degree of freedom or input point",
            name: "boogie".into(),
            known: "bogie, track".into()
        }
    );
    assert_eq!(
        e.to_string(),
        "unknown degree of freedom or input point `boogie` (defined: bogie, track): define it before referring to it"
    );
    assert_eq!(
        err(b.clone().mass("bogie", 2.0)).to_string(),
        "mass `bogie` is defined twice: names must be unique"
    );
    assert_eq!(
        err(b.clone().input("bogie")).to_string(),
        "input point `bogie` is defined twice: names must be unique"
    );
    assert_eq!(
        err(b.clone().mass("track", 2.0)).to_string(),
        "degree of freedom `track` is defined twice: names must be unique"
    );
    assert_eq!(
        err(b.clone().dof("ground")).to_string(),
        "degree of freedom `ground` is defined twice: names must be unique"
    );
    assert_eq!(
        err(b.clone().input("")).to_string(),
        "invalid input point ``: has an empty name: give every degree of freedom and input point a name"
    );
    let s = b.spring("track", "bogie", 1.0).unwrap().build().unwrap();
    assert_eq!(
        s.dof_index("body").unwrap_err().to_string(),
        "unknown degree of freedom `body` (defined: bogie): define it before referring to it"
    );
    assert_eq!(
        s.input_index("rail").unwrap_err().to_string(),
        "unknown input point `rail` (defined: track): define it before referring to it"
    );
}

#[test]
fn elements_must_touch_a_dof_and_have_distinct_ends() {
    let b = MechanicalBuilder::new()
        .mass("bogie", 1.0)
        .unwrap()
        .input("left")
        .unwrap()
        .input("right")
        .unwrap();
    assert_eq!(
        err(b.clone().spring("bogie", "bogie", 1.0)).to_string(),
        "invalid spring `bogie–bogie`: connects a node to itself: its two ends must differ"
    );
    assert_eq!(
        err(b.clone().damper("left", "right", 1.0)).to_string(),
        "invalid damper `left–right`: connects no degree of freedom: at least one end must be a mass"
    );
    assert_eq!(
        err(b.clone().spring("left", "ground", 1.0)).to_string(),
        "invalid spring `left–ground`: connects no degree of freedom: at least one end must be a mass"
    );
}

#[test]
fn structural_errors_at_build() {
    assert_eq!(
        err_s(MechanicalBuilder::new().build()).to_string(),
        "invalid model: the structure has no degree of freedom: add at least one mass with MechanicalBuilder::mass"
    );
    assert_eq!(
        err_s(
            MechanicalBuilder::new()
                .dof("bogie")
                .unwrap()
                .spring_to_ground("bogie", 1.0)
                .unwrap()
                .build()
        )
        .to_string(),
        "invalid degree of freedom `bogie`: has no mass: give it one with MechanicalBuilder::mass"
    );
    assert_eq!(
        err_s(
            MechanicalBuilder::new()
                .mass("bogie", 1.0)
                .unwrap()
                .mass("lonely", 1.0)
                .unwrap()
                .spring_to_ground("bogie", 1.0)
                .unwrap()
                .build()
        )
        .to_string(),
        "invalid degree of freedom `lonely`: is connected to nothing (no non-zero spring or damper): connect it or remove it"
    );
    // Only zero-valued elements: still connected to nothing.
    assert!(matches!(
        err_s(
            MechanicalBuilder::new()
                .mass("m", 1.0)
                .unwrap()
                .spring_to_ground("m", 0.0)
                .unwrap()
                .build()
        ),
        Error::InvalidElement {
            kind: "degree of freedom",
            ..
        }
    ));
    let unreached = "invalid input point `rail`: reaches no degree of freedom (no non-zero spring or damper at it): connect it or remove it";
    assert_eq!(
        err_s(
            MechanicalBuilder::new()
                .mass("m", 1.0)
                .unwrap()
                .input("rail")
                .unwrap()
                .spring_to_ground("m", 1.0)
                .unwrap()
                .build()
        )
        .to_string(),
        unreached
    );
    assert_eq!(
        err_s(
            MechanicalBuilder::new()
                .mass("m", 1.0)
                .unwrap()
                .input("rail")
                .unwrap()
                .spring_to_ground("m", 1.0)
                .unwrap()
                .spring("rail", "m", 0.0)
                .unwrap()
                .damper("m", "rail", 0.0)
                .unwrap()
                .build()
        )
        .to_string(),
        unreached
    );
}

/// Extreme but finite values that overflow in M⁻¹K are reported, not returned.
#[test]
fn overflow_in_first_order_form_is_reported() {
    let e = err_s(
        MechanicalBuilder::new()
            .mass("m", 1e-300)
            .unwrap()
            .spring_to_ground("m", 1e300)
            .unwrap()
            .build(),
    );
    assert!(
        matches!(e, Error::NonFinite { what, .. } if what.starts_with("drift A_s")),
        "{e}"
    );
}

/// Output rows over [x; r]: unit rows and the acceleration row of [A_s, E_s].
#[test]
fn structure_output_rows() {
    let s = paper_builder().build().unwrap();
    let rows = s
        .output_rows(&[
            Output::displacement("body"),
            Output::velocity("bogie"),
            Output::input("track"),
            Output::input_velocity("track"),
            Output::acceleration("bogie"),
        ])
        .unwrap();
    let (m1, k1, b1, k2, b2) = (3000.0, 3.0e6, 1.2e5, 1.5e6, 1.0e5);
    let want = mat![
        [0.0, 1.0, 0.0, 0.0, 0.0, 0.0],
        [0.0, 0.0, 1.0, 0.0, 0.0, 0.0],
        [0.0, 0.0, 0.0, 0.0, 1.0, 0.0],
        [0.0, 0.0, 0.0, 0.0, 0.0, 1.0],
        [
            -(k1 + k2) / m1,
            k2 / m1,
            -(b1 + b2) / m1,
            b2 / m1,
            k1 / m1,
            b1 / m1
        ],
    ];
    assert_mat_eq("rows", rows.as_ref(), want.as_ref());
    assert_eq!(
        s.output_rows(&[Output::acceleration("car")])
            .unwrap_err()
            .to_string(),
        "unknown degree of freedom `car` (defined: bogie, body): define it before referring to it"
    );
    assert!(matches!(
        s.output_rows(&[Output::Location(Location::State(0))])
            .unwrap_err(),
        Error::InvalidModel { .. }
    ));
}
