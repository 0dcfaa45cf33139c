//! Tests of the series connection and of the paper's two-mass vehicle on a model-F ORE B176
//! track filter: combined matrices, stationary standard deviations against MODEL.md (a
//! frequency-domain integral, cross-checked with scipy in tests/reference/vehicle_modes.py),
//! acceleration rows, time-varying filter outputs, and the typed errors.

use faer::{Col, Mat, MatMut, mat};
use randvib::system::{
    DrivenSystem, Location, MechanicalBuilder, Output, Series, StateSpace, SystemMatrices,
};
use randvib::vehicles::{TwoMassParameters, TwoMassVehicle};
use randvib::{Error, LinearSystem, OutputMap};
use std::f64::consts::PI;

use crate::common;

use common::lyapunov_kron;

const ORE_A: f64 = 4.032e-7;
const ORE_RA: f64 = 0.0206;
const ORE_RC: f64 = 0.8246;
const V: f64 = 100.0 / 3.6;

/// MODEL.md "Checks anyone can run": stationary std at v = 100/3.6, two-sided convention.
const REF_X1: f64 = 7.881883534697e-3;
const REF_X2: f64 = 8.298397108084e-3;
const REF_V1: f64 = 2.1907687623e-2;
const REF_V2: f64 = 2.6608049895e-2;
const REF_A1: f64 = 0.6326229024518;
const REF_A2: f64 = 0.2452831883695;
const REF_U: f64 = 7.745393895949e-3;

/// The model-F track filter at constant speed, hand-built: s = [u, u'].
fn model_f(v: f64) -> StateSpace {
    let (a, b) = (ORE_RA, ORE_RC);
    StateSpace::new(
        mat![[0.0, 1.0], [-a * b * v * v, -(a + b) * v]],
        mat![[0.0], [v.powf(1.5)]],
        mat![[2.0 * PI * ORE_A * b * b]],
    )
    .unwrap()
}

/// Model X with speed history `v(t)`: s = [u, p], u' = v p (a time-varying output row).
struct ModelX<V: Fn(f64) -> f64> {
    v: V,
}

impl<V: Fn(f64) -> f64> LinearSystem for ModelX<V> {
    fn state_dim(&self) -> usize {
        2
    }
    fn noise_dim(&self) -> usize {
        1
    }
    fn drift_into(&self, t: f64, a: MatMut<'_, f64>) {
        let mut a = a;
        let v = (self.v)(t);
        a[(0, 0)] = 0.0;
        a[(0, 1)] = v;
        a[(1, 0)] = -ORE_RA * ORE_RC * v;
        a[(1, 1)] = -(ORE_RA + ORE_RC) * v;
    }
    fn diffusion_into(&self, t: f64, b: MatMut<'_, f64>) {
        let mut b = b;
        b[(0, 0)] = 0.0;
        b[(1, 0)] = (self.v)(t).sqrt();
    }
    fn noise_intensity_into(&self, w: MatMut<'_, f64>) {
        let mut w = w;
        w[(0, 0)] = 2.0 * PI * ORE_A * ORE_RC * ORE_RC;
    }
}

impl<V: Fn(f64) -> f64> OutputMap for ModelX<V> {
    fn output_dim(&self) -> usize {
        2
    }
    fn output_into(&self, t: f64, c: MatMut<'_, f64>) {
        let mut c = c;
        c.fill(0.0);
        c[(0, 0)] = 1.0;
        c[(1, 1)] = (self.v)(t);
    }
}

fn eval_a<S: LinearSystem>(s: &S, t: f64) -> Mat<f64> {
    let mut a = Mat::zeros(s.state_dim(), s.state_dim());
    s.drift_into(t, a.as_mut());
    a
}

fn eval_b<S: LinearSystem>(s: &S, t: f64) -> Mat<f64> {
    let mut b = Mat::zeros(s.state_dim(), s.noise_dim());
    s.diffusion_into(t, b.as_mut());
    b
}

fn eval_w<S: LinearSystem>(s: &S) -> Mat<f64> {
    let mut w = Mat::zeros(s.noise_dim(), s.noise_dim());
    s.noise_intensity_into(w.as_mut());
    w
}

fn eval_c<S: LinearSystem + OutputMap>(s: &S, t: f64) -> Mat<f64> {
    let mut c = Mat::zeros(s.output_dim(), s.state_dim());
    s.output_into(t, c.as_mut());
    c
}

/// Stationary covariance of a time-invariant (or frozen at `t`) system.
fn stationary<S: LinearSystem>(s: &S, t: f64) -> Mat<f64> {
    let a = eval_a(s, t);
    let b = eval_b(s, t);
    let q = &b * eval_w(s) * b.transpose();
    lyapunov_kron(a.as_ref(), q.as_ref())
}

/// Output standard deviations sqrt(diag(C K Cᵀ)).
fn output_std<S: LinearSystem + OutputMap>(s: &S, k: &Mat<f64>, t: f64) -> Vec<f64> {
    let c = eval_c(s, t);
    let ckc = &c * k * c.transpose();
    (0..c.nrows()).map(|i| ckc[(i, i)].sqrt()).collect()
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

#[test]
fn paper_vehicle_is_built_from_paper_parameters() {
    let v = TwoMassVehicle::paper();
    assert_eq!(v.parameters(), TwoMassParameters::PAPER);
    let s = v.structure();
    let (m1, m2, k1, b1, k2, b2) = (3000.0, 13000.0, 3.0e6, 1.2e5, 1.5e6, 1.0e5);
    let want = [
        (s.mass_matrix(), mat![[m1, 0.0], [0.0, m2]]),
        (s.damping_matrix(), mat![[b1 + b2, -b2], [-b2, b2]]),
        (s.stiffness_matrix(), mat![[k1 + k2, -k2], [-k2, k2]]),
        (s.f0(), mat![[k1], [0.0]]),
        (s.f1(), mat![[b1], [0.0]]),
    ];
    for (got, want) in want {
        assert_eq!(got.to_owned(), want);
    }
    assert_eq!(s.dof_names(), [TwoMassVehicle::BOGIE, TwoMassVehicle::BODY]);
    let modes = s.modes().unwrap();
    assert!(rel(modes[0].frequency_hz, 1.386723239111538) < 1e-10);
    assert!(rel(modes[1].frequency_hz, 6.204751932912831) < 1e-10);
    assert!((modes[0].damping_ratio - 0.2446675868909142).abs() < 1e-10);
    assert!((modes[1].damping_ratio - 0.9844921248517164).abs() < 1e-10);
}

#[test]
fn invalid_vehicle_parameters_name_the_element() {
    let mut p = TwoMassParameters::PAPER;
    p.m2 = -1.0;
    assert_eq!(
        TwoMassVehicle::new(p).unwrap_err().to_string(),
        "invalid mass `body`: mass must be finite and strictly positive (kg)"
    );
    let mut p = TwoMassParameters::PAPER;
    p.b2 = f64::NAN;
    assert_eq!(
        TwoMassVehicle::new(p).unwrap_err().to_string(),
        "invalid damper `bogie–body`: damping must be finite and non-negative (N s/m)"
    );
    let mut p = TwoMassParameters::PAPER;
    p.k1 = 0.0;
    p.b1 = 0.0;
    assert!(matches!(
        TwoMassVehicle::new(p).unwrap_err(),
        Error::InvalidElement {
            kind: "input point",
            ..
        }
    ));
}

/// The series matrices equal the paper's eq. (17) (corrected filter row, reordered to
/// y = [x1, x2, x1', x2', u, u']).
#[test]
fn series_matrices_match_hand_typed_model_f_system() {
    let sys = TwoMassVehicle::paper().on_track(model_f(V)).unwrap();
    let (m1, m2, k1, b1, k2, b2) = (3000.0, 13000.0, 3.0e6, 1.2e5, 1.5e6, 1.0e5);
    let (a, b) = (ORE_RA, ORE_RC);
    let want = mat![
        [0.0, 0.0, 1.0, 0.0, 0.0, 0.0],
        [0.0, 0.0, 0.0, 1.0, 0.0, 0.0],
        [
            -(k1 + k2) / m1,
            k2 / m1,
            -(b1 + b2) / m1,
            b2 / m1,
            k1 / m1,
            b1 / m1
        ],
        [k2 / m2, -k2 / m2, b2 / m2, -b2 / m2, 0.0, 0.0],
        [0.0, 0.0, 0.0, 0.0, 0.0, 1.0],
        [0.0, 0.0, 0.0, 0.0, -a * b * V * V, -(a + b) * V],
    ];
    assert_eq!(eval_a(&sys, 3.0), want);
    assert_eq!(
        eval_b(&sys, 3.0),
        mat![[0.0], [0.0], [0.0], [0.0], [0.0], [V.powf(1.5)]]
    );
    assert_eq!(eval_w(&sys), mat![[2.0 * PI * ORE_A * b * b]]);
    assert_eq!(
        (sys.state_dim(), sys.noise_dim(), sys.output_dim()),
        (6, 1, 7)
    );
    assert_eq!(sys.filter_offset(), 4);
    assert!(sys.is_time_invariant());
    assert!(sys.is_output_constant());
    assert!(!sys.has_forcing());
    let labels: Vec<String> = sys.outputs().iter().map(Output::label).collect();
    assert_eq!(
        labels,
        [
            "bogie displacement",
            "body displacement",
            "track input displacement",
            "bogie velocity",
            "body velocity",
            "bogie acceleration",
            "body acceleration"
        ]
    );
    assert_eq!(TwoMassVehicle::PAPER_OUTPUT_LABELS.len(), sys.output_dim());
}

/// All of MODEL.md's stationary std values to 1e-9 relative.
#[test]
fn stationary_std_matches_model_md() {
    let sys = TwoMassVehicle::paper().on_track(model_f(V)).unwrap();
    let k = stationary(&sys, 0.0);
    let std = output_std(&sys, &k, 0.0);
    let want = [REF_X1, REF_X2, REF_U, REF_V1, REF_V2, REF_A1, REF_A2];
    let worst = std
        .iter()
        .zip(want)
        .map(|(g, w)| rel(*g, w))
        .fold(0.0, f64::max);
    eprintln!("largest relative deviation from MODEL.md: {worst:e}");
    for (i, (g, w)) in std.iter().zip(want).enumerate() {
        assert!(
            rel(*g, w) <= 1e-9,
            "{}: {g:.13e} vs {w:.13e} (rel {:e})",
            TwoMassVehicle::PAPER_OUTPUT_LABELS[i],
            rel(*g, w)
        );
    }
}

/// Acceleration output rows are the DOF rows of the combined A; displacement/velocity/filter
/// rows are unit rows.
#[test]
fn output_rows_are_unit_rows_and_rows_of_a() {
    let sys = TwoMassVehicle::paper().on_track(model_f(V)).unwrap();
    let a = eval_a(&sys, 1.0);
    let c = eval_c(&sys, 1.0);
    for (out, state) in [(0, 0), (1, 1), (2, 4), (3, 2), (4, 3)] {
        for j in 0..6 {
            assert_eq!(c[(out, j)], if j == state { 1.0 } else { 0.0 });
        }
    }
    for (out, row) in [(5, 2), (6, 3)] {
        for j in 0..6 {
            assert_eq!(c[(out, j)], a[(row, j)], "output {out}, column {j}");
        }
    }
    // Index-based outputs agree with the named ones.
    let sys = sys
        .with_outputs(&[
            Output::Location(Location::StateRate(2)),
            Output::Location(Location::FilterOutput(1)),
            Output::input_velocity("track"),
            Output::Location(Location::State(5)),
        ])
        .unwrap();
    let c = eval_c(&sys, 1.0);
    for j in 0..6 {
        assert_eq!(c[(0, j)], a[(2, j)]);
        let unit = if j == 5 { 1.0 } else { 0.0 };
        assert_eq!((c[(1, j)], c[(2, j)], c[(3, j)]), (unit, unit, unit));
    }
}

/// A filter whose output matrix depends on t: the series drift and output rows follow C(t).
#[test]
fn time_varying_filter_outputs_are_honoured() {
    let speed = |t: f64| V * (1.0 + 0.4 * (PI * t / 120.0).sin());
    let sys = TwoMassVehicle::paper()
        .on_track(ModelX { v: speed })
        .unwrap();
    assert!(!sys.is_time_invariant());
    assert!(!sys.is_output_constant());
    let (m1, b1, k1) = (3000.0, 1.2e5, 3.0e6);
    let velocity_out = TwoMassVehicle::paper()
        .on_track(ModelX { v: speed })
        .and_then(|s| s.with_outputs(&[Output::input_velocity("track")]));
    for t in [0.0, 17.0, 60.0, 101.5] {
        let v = speed(t);
        let a = eval_a(&sys, t);
        // E_s C(t): bogie row gets k1/m1 · u and b1/m1 · (v p).
        assert_eq!(a[(2, 4)], k1 / m1);
        assert!((a[(2, 5)] - b1 / m1 * v).abs() < 1e-12 * b1 / m1 * v);
        assert_eq!(a[(3, 4)], 0.0);
        assert_eq!(a[(3, 5)], 0.0);
        assert!((a[(4, 5)] - v).abs() < 1e-14 * v);
        assert!((a[(5, 5)] + (ORE_RA + ORE_RC) * v).abs() < 1e-12 * v);
        let b = eval_b(&sys, t);
        assert!((b[(5, 0)] - v.sqrt()).abs() < 1e-14);
        let c = eval_c(&sys, t);
        for j in 0..6 {
            assert_eq!(c[(5, j)], a[(2, j)], "t = {t}");
            assert_eq!(c[(6, j)], a[(3, j)], "t = {t}");
        }
        assert_eq!(c[(2, 4)], 1.0);
        let uv = velocity_out.as_ref().map(|s| eval_c(s, t)).unwrap();
        assert_eq!(uv.nrows(), 1);
        for j in 0..6 {
            let want = if j == 5 { v } else { 0.0 };
            assert!(
                (uv[(0, j)] - want).abs() <= 1e-14 * v,
                "t = {t}, column {j}"
            );
        }
    }
    // Displacement-only outputs stay constant even with a time-varying filter.
    let d = TwoMassVehicle::paper()
        .on_track(ModelX { v: speed })
        .unwrap()
        .with_outputs(&[Output::displacement("body")])
        .unwrap();
    assert!(d.is_output_constant());
}

/// At constant speed, model X (time-transformed spatial filter) and model F have the same
/// stationary statistics: both reproduce MODEL.md.
#[test]
fn model_x_at_constant_speed_matches_model_md() {
    let sys = TwoMassVehicle::paper()
        .on_track(ModelX { v: |_t: f64| V })
        .unwrap();
    let k = stationary(&sys, 0.0);
    let std = output_std(&sys, &k, 0.0);
    let want = [REF_X1, REF_X2, REF_U, REF_V1, REF_V2, REF_A1, REF_A2];
    for (g, w) in std.iter().zip(want) {
        assert!(rel(*g, w) <= 1e-9, "{g:.13e} vs {w:.13e}");
    }
}

#[test]
fn filter_output_dimension_must_match_structure_inputs() {
    let three = StateSpace::new(
        Mat::<f64>::identity(3, 3) * -1.0,
        Mat::zeros(3, 1),
        mat![[1.0]],
    )
    .unwrap();
    let e = TwoMassVehicle::paper().on_track(three).unwrap_err();
    assert_eq!(
        e,
        Error::DimensionMismatch {
            what: "filter outputs (they must be the structure's input vector r = [u; u'])",
            expected: (2, 1),
            found: (3, 1)
        }
    );
    assert_eq!(
        e.to_string(),
        "filter outputs (they must be the structure's input vector r = [u; u']) has shape (3, 1) but (2, 1) is required: pass a matrix of the system's dimensions"
    );
    // A 3-state filter with two outputs is fine.
    let ok = StateSpace::new(
        Mat::<f64>::identity(3, 3) * -1.0,
        Mat::zeros(3, 1),
        mat![[1.0]],
    )
    .unwrap()
    .with_outputs(mat![[1.0, 0.0, 0.0], [0.0, 1.0, 1.0]])
    .unwrap();
    let sys = TwoMassVehicle::paper().on_track(ok).unwrap();
    assert_eq!(sys.state_dim(), 7);
    // Bogie row: k1/m1 · u + b1/m1 · (s1 + s2).
    let a = eval_a(&sys, 0.0);
    assert_eq!((a[(2, 4)], a[(2, 5)], a[(2, 6)]), (1000.0, 40.0, 40.0));
}

#[test]
fn output_selection_errors() {
    let sys = Series::new(model_f(V), TwoMassVehicle::paper().structure().clone()).unwrap();
    // Default outputs: the whole state.
    assert_eq!(eval_c(&sys, 0.0), Mat::<f64>::identity(6, 6));
    assert!(sys.is_output_constant());
    let sys2 = Series::new(model_f(V), TwoMassVehicle::paper().structure().clone()).unwrap();
    assert_eq!(
        sys2.with_outputs(&[Output::acceleration("wheel")])
            .unwrap_err()
            .to_string(),
        "unknown degree of freedom `wheel` (defined: bogie, body): define it before referring to it"
    );
    assert_eq!(
        sys.locate(&Output::input("rail")).unwrap_err().to_string(),
        "unknown input point `rail` (defined: track): define it before referring to it"
    );
    assert_eq!(
        sys.locate(&Output::Location(Location::StateRate(6)))
            .unwrap_err()
            .to_string(),
        "state-rate index (structure states only) = 6 is outside the admissible range [0, 3]"
    );
    // The rate of a filter state carries white noise: not an output.
    assert!(
        sys.locate(&Output::Location(Location::StateRate(4)))
            .is_err()
    );
    assert!(
        sys.locate(&Output::Location(Location::StateRate(3)))
            .is_ok()
    );
    assert_eq!(
        sys.locate(&Output::Location(Location::FilterOutput(2)))
            .unwrap_err()
            .to_string(),
        "filter output index = 2 is outside the admissible range [0, 1]"
    );
    assert!(matches!(
        sys.with_outputs(&[]).unwrap_err(),
        Error::InvalidModel { .. }
    ));
}

/// A filter that writes NaN is caught when the series is built.
#[test]
fn non_finite_filter_is_rejected() {
    let nan = ModelX {
        v: |_t: f64| f64::NAN,
    };
    let Err(e) = TwoMassVehicle::paper().on_track(nan) else {
        panic!("a NaN filter must be rejected")
    };
    assert!(
        matches!(
            e,
            Error::NonFinite {
                what: "filter drift A_f(0)",
                ..
            }
        ),
        "{e}"
    );
}

/// The filter's forcing and noise enter the filter block only.
#[test]
fn forcing_and_noise_are_routed_to_the_filter_block() {
    let f = model_f(V)
        .with_forcing(Col::from_fn(2, |i| (i + 1) as f64))
        .unwrap();
    let sys = TwoMassVehicle::paper().on_track(f).unwrap();
    assert!(sys.has_forcing());
    let mut g = Col::<f64>::from_fn(6, |_| f64::NAN);
    sys.forcing_into(2.0, g.as_mut());
    assert_eq!(g, Col::from_fn(6, |i| [0.0, 0.0, 0.0, 0.0, 1.0, 2.0][i]));
}

/// A series system is a filter again: it can feed a further structure (the scratch buffer is
/// re-entrant).
#[test]
fn series_of_series() {
    // Stage 1: the vehicle on the track, outputs the body displacement and velocity.
    let stage1 = TwoMassVehicle::paper()
        .on_track(model_f(V))
        .unwrap()
        .with_outputs(&[Output::displacement("body"), Output::velocity("body")])
        .unwrap();
    // Stage 2: a 50 kg seat on the body (10 kN/m, 300 N s/m).
    let seat = MechanicalBuilder::new()
        .mass("seat", 50.0)
        .unwrap()
        .input("floor")
        .unwrap()
        .spring("floor", "seat", 1.0e4)
        .unwrap()
        .damper("floor", "seat", 300.0)
        .unwrap()
        .build()
        .unwrap();
    let sys = Series::new(stage1, seat)
        .unwrap()
        .with_outputs(&[Output::acceleration("seat")])
        .unwrap();
    assert_eq!(sys.state_dim(), 8);
    let a = eval_a(&sys, 0.0);
    // Seat row: -k/m z - c/m z' + k/m x2 + c/m x2'; y = [z, z', x1, x2, x1', x2', u, u'].
    assert_eq!(a[(1, 0)], -200.0);
    assert_eq!(a[(1, 1)], -6.0);
    assert_eq!(a[(1, 3)], 200.0);
    assert_eq!(a[(1, 5)], 6.0);
    // The vehicle block sits at offset 2.
    let inner = eval_a(sys.filter(), 0.0);
    for i in 0..6 {
        for j in 0..6 {
            assert_eq!(a[(2 + i, 2 + j)], inner[(i, j)]);
        }
    }
    let c = eval_c(&sys, 0.0);
    for j in 0..8 {
        assert_eq!(c[(0, j)], a[(1, j)]);
    }
    // One-way coupling: the vehicle block of the stationary covariance is the vehicle's own.
    let k = stationary(&sys, 0.0);
    let k_inner = stationary(sys.filter(), 0.0);
    for i in 0..6 {
        for j in 0..6 {
            let (g, w) = (k[(2 + i, 2 + j)], k_inner[(i, j)]);
            assert!(
                (g - w).abs() <= 1e-9 * k_inner[(i, i)].max(k_inner[(j, j)]),
                "{i},{j}"
            );
        }
    }
    let seat_acc = output_std(&sys, &k, 0.0)[0];
    assert!(seat_acc.is_finite() && seat_acc > 0.0, "{seat_acc}");
}

/// A structure written by hand (not from the builder) plugs into the series connection too:
/// a unit-mass oscillator on a base, x'' = -4 (x - u) - 0.4 (x' - u').
struct Oscillator;

impl DrivenSystem for Oscillator {
    fn state_dim(&self) -> usize {
        2
    }
    fn input_dim(&self) -> usize {
        2
    }
    fn drift_into(&self, _t: f64, a: MatMut<'_, f64>) {
        let mut a = a;
        a.copy_from(mat![[0.0, 1.0], [-4.0, -0.4]]);
    }
    fn input_matrix_into(&self, _t: f64, e: MatMut<'_, f64>) {
        let mut e = e;
        e.copy_from(mat![[0.0, 0.0], [4.0, 0.4]]);
    }
}

#[test]
fn user_driven_system_with_index_outputs() {
    let sys = Series::new(model_f(V), Oscillator).unwrap();
    // The default trait methods: time-varying (not declared invariant), no names.
    assert!(!sys.is_time_invariant());
    assert_eq!(
        sys.locate(&Output::displacement("x"))
            .unwrap_err()
            .to_string(),
        "unknown degree of freedom `x` (defined: none; this structure names nothing, select its outputs by Output::Location): define it before referring to it"
    );
    let sys = sys
        .with_outputs(&[Output::Location(Location::StateRate(1))])
        .unwrap();
    let a = eval_a(&sys, 0.0);
    let (ab, apb) = (ORE_RA * ORE_RC * V * V, (ORE_RA + ORE_RC) * V);
    assert_eq!(
        a,
        mat![
            [0.0, 1.0, 0.0, 0.0],
            [-4.0, -0.4, 4.0, 0.4],
            [0.0, 0.0, 0.0, 1.0],
            [0.0, 0.0, -ab, -apb]
        ]
    );
    let c = eval_c(&sys, 0.0);
    assert_eq!(c, mat![[-4.0, -0.4, 4.0, 0.4]]);
    // By reference, too.
    let by_ref = Series::new(model_f(V), &Oscillator).unwrap();
    assert_eq!(eval_a(&by_ref, 0.0), a);
}

/// The crate's evaluation workspace accepts a series system: Q = B W Bᵀ in the filter block.
#[test]
fn system_matrices_evaluate_a_series_system() {
    let speed = |t: f64| V * (1.0 + 0.4 * (PI * t / 120.0).sin());
    let sys = TwoMassVehicle::paper()
        .on_track(ModelX { v: speed })
        .unwrap();
    let mut m = SystemMatrices::for_system(&sys).unwrap();
    m.evaluate(&sys, 30.0).unwrap();
    assert_eq!(m.a, eval_a(&sys, 30.0));
    let w = 2.0 * PI * ORE_A * ORE_RC * ORE_RC;
    for i in 0..6 {
        for j in 0..6 {
            let want = if (i, j) == (5, 5) {
                w * speed(30.0)
            } else {
                0.0
            };
            assert!((m.q[(i, j)] - want).abs() <= 1e-15 * w * V, "{i},{j}");
        }
    }
}

/// Series systems can be shared across threads (parallel Monte Carlo).
#[test]
fn series_is_send_and_sync() {
    fn assert_send_sync<T: Send + Sync>(_: &T) {}
    let sys = TwoMassVehicle::paper().on_track(model_f(V)).unwrap();
    assert_send_sync(&sys);
    let a0 = eval_a(&sys, 0.0);
    let c0 = eval_c(&sys, 0.0);
    std::thread::scope(|s| {
        for _ in 0..2 {
            s.spawn(|| {
                assert_eq!(eval_a(&sys, 0.0), a0);
                assert_eq!(eval_c(&sys, 0.0), c0);
            });
        }
    });
}

/// The oscillator above whose input matrix turns infinite in the column of `u̇` after
/// `t = 0.5`: a structure fault that `A(t)`'s finiteness check must see even when the
/// filter does not drive that input (its `u̇` row of `C_f` is zero, and `0 · ∞` is NaN).
struct BrokenInput;

impl DrivenSystem for BrokenInput {
    fn state_dim(&self) -> usize {
        2
    }
    fn input_dim(&self) -> usize {
        2
    }
    fn drift_into(&self, t: f64, a: MatMut<'_, f64>) {
        Oscillator.drift_into(t, a);
    }
    fn input_matrix_into(&self, t: f64, e: MatMut<'_, f64>) {
        let mut e = e;
        let damper = if t > 0.5 { f64::INFINITY } else { 0.4 };
        e.copy_from(mat![[0.0, 0.0], [4.0, damper]]);
    }
}

#[test]
fn a_non_finite_input_matrix_is_caught_where_the_filter_does_not_drive_it() {
    let filter = model_f(V)
        .with_outputs(mat![[1.0, 0.0], [0.0, 0.0]])
        .unwrap();
    let sys = Series::new(filter, BrokenInput).unwrap();
    let mut m = SystemMatrices::for_system(&sys).unwrap();
    m.evaluate(&sys, 0.0).unwrap();
    match m.evaluate(&sys, 1.0) {
        Err(Error::SystemNotFinite { what, t, row, .. }) => {
            assert_eq!((what, t, row), ("drift A(t)", 1.0, 1));
        }
        other => panic!("expected SystemNotFinite, got {other:?}"),
    }
}
