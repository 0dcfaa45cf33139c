//! `LinearSystem::drift_rate_into` and `OutputMap::output_rate_into`: the crate's own rates
//! against central differences of `drift_into` / `output_into`, the defaults, and the
//! second-derivative row of `OutputRows` (for `λ₄`) by the analytic route against the
//! finite-difference one.

use super::common::{time_varying_oscillator, vehicle_rows};
use randvib::excitation::{
    CrossLevelForm, DelayOptions, IrregularityLevel, MovingInput, OreB176, OreB176Rails,
    PiecewiseLinearSpeed, ProfileInput, Sidedness, SinusoidalSpeed, SpeedProfile,
};
use randvib::faer::{Col, Mat, MatMut};
use randvib::response::OutputRows;
use randvib::vehicles::{RailVehicle, TwoMassVehicle, TwoRailVehicle, paper_case};
use randvib::{LinearSystem, OutputMap, StateSpace};

/// `(X(t + h) − X(t − h))/(2h)` extrapolated to `O(h⁴)` from `h` and `h/2`.
fn richardson(eval: &dyn Fn(f64, MatMut<'_, f64>), rows: usize, cols: usize, t: f64) -> Mat<f64> {
    let central = |h: f64| {
        let (mut p, mut m) = (Mat::zeros(rows, cols), Mat::zeros(rows, cols));
        eval(t + h, p.as_mut());
        eval(t - h, m.as_mut());
        Mat::from_fn(rows, cols, |i, j| (p[(i, j)] - m[(i, j)]) / (2.0 * h))
    };
    let (d1, d2) = (central(1e-3), central(5e-4));
    Mat::from_fn(rows, cols, |i, j| (4.0 * d2[(i, j)] - d1[(i, j)]) / 3.0)
}

/// The largest entry difference relative to the largest entry of `reference`.
fn relative(a: &Mat<f64>, reference: &Mat<f64>) -> f64 {
    let scale = (0..reference.ncols())
        .flat_map(|j| (0..reference.nrows()).map(move |i| (i, j)))
        .map(|(i, j)| reference[(i, j)].abs())
        .fold(0.0f64, f64::max);
    let worst = (0..a.ncols())
        .flat_map(|j| (0..a.nrows()).map(move |i| (i, j)))
        .map(|(i, j)| (a[(i, j)] - reference[(i, j)]).abs())
        .fold(0.0f64, f64::max);
    worst / scale
}

fn check_drift_rate<S: LinearSystem>(name: &str, sys: &S, times: &[f64]) {
    let n = sys.state_dim();
    for &t in times {
        let mut rate = Mat::<f64>::zeros(n, n);
        assert!(sys.drift_rate_into(t, rate.as_mut()), "{name}: provided");
        let fd = richardson(&|s, a| sys.drift_into(s, a), n, n, t);
        let err = relative(&rate, &fd);
        eprintln!("{name} t = {t}: Ȧ against central differences {err:.1e}");
        assert!(err < 1e-8, "{name} t = {t}: {err:e}");
    }
}

fn check_output_rate<O: OutputMap>(name: &str, map: &O, n: usize, times: &[f64]) {
    let p = map.output_dim();
    for &t in times {
        let mut rate = Mat::<f64>::zeros(p, n);
        assert!(map.output_rate_into(t, rate.as_mut()), "{name}: provided");
        let fd = richardson(&|s, c| map.output_into(s, c), p, n, t);
        let scale = (0..n)
            .flat_map(|j| (0..p).map(move |i| (i, j)))
            .map(|(i, j)| fd[(i, j)].abs())
            .fold(0.0f64, f64::max);
        let err = (0..n)
            .flat_map(|j| (0..p).map(move |i| (i, j)))
            .map(|(i, j)| (rate[(i, j)] - fd[(i, j)]).abs())
            .fold(0.0f64, f64::max);
        eprintln!("{name} t = {t}: Ċ against central differences {err:.1e} (scale {scale:.1e})");
        assert!(err <= 1e-8 * scale, "{name} t = {t}: {err:e}");
    }
}

/// The paper's speed (sinusoidal, 120 s) and a two-ramp table, sampled away from its kinks.
fn kinked() -> PiecewiseLinearSpeed {
    PiecewiseLinearSpeed::new(vec![0.0, 4.0, 4.5, 12.0], vec![20.0, 20.0, 44.0, 30.0]).unwrap()
}

#[test]
fn profile_input_rates_are_the_derivatives_of_its_matrices() {
    let track = OreB176::paper(IrregularityLevel::High);
    let times = [0.3, 4.2, 7.7, 41.0, 95.5];
    for model in [MovingInput::Exact, MovingInput::Frozen] {
        let sine = ProfileInput::new(&track, SinusoidalSpeed::paper(), model).unwrap();
        check_drift_rate(&format!("sinusoidal {model:?}"), &sine, &times);
        check_output_rate(
            &format!("sinusoidal {model:?}"),
            &sine,
            LinearSystem::state_dim(&sine),
            &times,
        );
        let ramps = ProfileInput::new(&track, kinked(), model).unwrap();
        check_drift_rate(&format!("ramps {model:?}"), &ramps, &[4.2, 7.7, 11.0]);
    }
}

#[test]
fn multi_axle_rates_are_the_derivatives_of_their_matrices() {
    let track = OreB176::paper(IrregularityLevel::High);
    let speed = SinusoidalSpeed::new(25.0, 0.4, 5.0).unwrap();
    let one = RailVehicle::passenger()
        .on_track(&track, speed, DelayOptions::new())
        .unwrap();
    let times = [0.4, 2.2, 6.9];
    check_drift_rate("rail vehicle", &one, &times);
    check_output_rate("rail vehicle", &one, one.state_dim(), &times);
    check_drift_rate("its track input", one.input(), &times);
    let cross = OreB176Rails::cross_level(IrregularityLevel::High, Sidedness::TwoSided);
    let two = TwoRailVehicle::passenger()
        .on_track(
            &track,
            &cross,
            CrossLevelForm::Angle { half_gauge: 0.75 },
            speed,
            DelayOptions::new(),
        )
        .unwrap();
    check_drift_rate("two-rail vehicle", &two, &times);
    check_output_rate("two-rail vehicle", &two, two.state_dim(), &times);
}

#[test]
fn multi_axle_models_have_the_speed_kinks_as_breakpoints() {
    let track = OreB176::paper(IrregularityLevel::High);
    let model = RailVehicle::passenger()
        .on_track(&track, kinked(), DelayOptions::new())
        .unwrap();
    let mut kinks = model.breakpoints();
    kinks.sort_by(f64::total_cmp);
    assert_eq!(kinks, kinked().kinks().to_vec());
    check_drift_rate("rail vehicle on ramps", &model, &[4.2, 7.7]);
}

#[test]
fn vehicle_drift_rate_is_the_derivative_of_its_drift() {
    for model in [MovingInput::Exact, MovingInput::Frozen] {
        let sys = paper_case(model, IrregularityLevel::Low).unwrap();
        check_drift_rate(
            &format!("paper vehicle {model:?}"),
            &sys,
            &[0.5, 30.0, 61.0, 110.0],
        );
        let ramps = TwoMassVehicle::paper()
            .on_profile(&OreB176::paper(IrregularityLevel::High), kinked(), model)
            .unwrap();
        check_drift_rate(&format!("ramps vehicle {model:?}"), &ramps, &[4.2, 7.7]);
    }
}

#[test]
fn drift_rate_at_a_kink_is_the_right_hand_slope() {
    // v is linear on each segment and A linear in v (exact input): the forward difference
    // is the right-hand derivative to round-off.
    let sys = TwoMassVehicle::paper()
        .on_profile(
            &OreB176::paper(IrregularityLevel::High),
            kinked(),
            MovingInput::Exact,
        )
        .unwrap();
    let n = sys.state_dim();
    for t in [4.0, 4.5] {
        let mut rate = Mat::<f64>::zeros(n, n);
        assert!(sys.drift_rate_into(t, rate.as_mut()));
        let h = 1e-3;
        let (mut a0, mut a1) = (Mat::<f64>::zeros(n, n), Mat::<f64>::zeros(n, n));
        sys.drift_into(t, a0.as_mut());
        sys.drift_into(t + h, a1.as_mut());
        let forward = Mat::from_fn(n, n, |i, j| (a1[(i, j)] - a0[(i, j)]) / h);
        let err = relative(&rate, &forward);
        assert!(err < 1e-9, "t = {t}: {err:e}");
    }
}

#[test]
fn rate_defaults_zero_when_constant_and_absent_otherwise() {
    let lti = StateSpace::new(
        randvib::faer::mat![[0.0, 1.0], [-4.0, -0.4]],
        randvib::faer::mat![[0.0], [1.0]],
        randvib::faer::mat![[1.0]],
    )
    .unwrap();
    let mut rate = Mat::from_fn(2, 2, |_, _| f64::NAN);
    assert!(lti.drift_rate_into(3.0, rate.as_mut()));
    assert!((0..2).all(|j| (0..2).all(|i| rate[(i, j)] == 0.0)));
    assert!(!time_varying_oscillator().drift_rate_into(3.0, rate.as_mut()));
    let c = Mat::<f64>::from_fn(1, 2, |_, j| j as f64 + 1.0);
    let mut c_dot = Mat::from_fn(1, 2, |_, _| f64::NAN);
    assert!(c.output_rate_into(1.0, c_dot.as_mut()));
    assert!(c_dot[(0, 0)] == 0.0 && c_dot[(0, 1)] == 0.0);
}

/// The paper vehicle with its `drift_rate_into` hidden: the response rows then take central
/// differences of `A`.
struct Hidden<S>(S);

impl<S: LinearSystem> LinearSystem for Hidden<S> {
    fn state_dim(&self) -> usize {
        self.0.state_dim()
    }
    fn noise_dim(&self) -> usize {
        self.0.noise_dim()
    }
    fn drift_into(&self, t: f64, a: MatMut<'_, f64>) {
        self.0.drift_into(t, a);
    }
    fn diffusion_into(&self, t: f64, b: MatMut<'_, f64>) {
        self.0.diffusion_into(t, b);
    }
    fn noise_intensity_into(&self, w: MatMut<'_, f64>) {
        self.0.noise_intensity_into(w);
    }
    fn forcing_into(&self, t: f64, f: randvib::faer::ColMut<'_, f64>) {
        self.0.forcing_into(t, f);
    }
}

/// The second-derivative rows of `c` by `sys` (its own `Ȧ`) and by `hidden` (central
/// differences) at `times`: they agree to `2·10⁻⁸` of their size wherever both exist (and
/// neither exists where one does not); returns how many rows were compared and the largest
/// `|c Ȧ|` part found, relative to `d₂`.
fn compare_routes<S: LinearSystem, H: LinearSystem>(
    name: &str,
    sys: &S,
    hidden: &H,
    c: &Mat<f64>,
    times: &[f64],
) -> (usize, f64) {
    let n = sys.state_dim();
    let (mut compared, mut largest) = (0, 0.0f64);
    for &t in times {
        for index in 0..c.nrows() {
            let exact = OutputRows::new(sys, c, index, t).unwrap();
            let fd = OutputRows::new(hidden, c, index, t).unwrap();
            let (a, b) = match (exact.d2.clone(), fd.d2) {
                (Ok(a), Ok(b)) => (a, b),
                (Err(_), Err(_)) => continue,
                _ => panic!("{name} t = {t} output {index}: the routes disagree"),
            };
            let scale = b.iter().fold(0.0f64, |s, v| s.max(v.abs()));
            let err = a
                .iter()
                .zip(&b)
                .fold(0.0f64, |s, (x, y)| s.max((x - y).abs()));
            // What Ȧ contributes: d₂ − d₁ A = c Ȧ (constant c).
            let mut a_t = Mat::<f64>::zeros(n, n);
            sys.drift_into(t, a_t.as_mut());
            let d1 = exact.d1.as_ref().unwrap();
            let part: Col<f64> = Col::from_fn(n, |j| {
                a[j] - (0..n).map(|i| d1[i] * a_t[(i, j)]).sum::<f64>()
            });
            eprintln!(
                "{name} t = {t} output {index}: d₂ routes differ by {:.1e}, c Ȧ part {:.1e}",
                err / scale,
                part.norm_max() / scale
            );
            // The central differences err by h²/6 |k⃛| (h = 10⁻⁴ max(1, t)): 6·10⁻⁹ at most here.
            assert!(
                err <= 2e-8 * scale,
                "{name} t = {t} output {index}: {err:e}"
            );
            largest = largest.max(part.norm_max() / scale);
            compared += 1;
        }
    }
    (compared, largest)
}

#[test]
fn second_derivative_rows_of_the_vehicle_agree_by_either_route() {
    for model in [MovingInput::Exact, MovingInput::Frozen] {
        let sys = paper_case(model, IrregularityLevel::High).unwrap();
        let hidden = Hidden(paper_case(model, IrregularityLevel::High).unwrap());
        // Body acceleration (no second derivative) and relative displacement (whose `c Ȧ` is
        // zero: `Ȧ` is non-zero only in the filter's columns and the velocity rows).
        let c = vehicle_rows(&sys);
        let (compared, part) = compare_routes(
            &format!("paper vehicle {model:?}"),
            &sys,
            &hidden,
            &c,
            &[0.7, 33.0, 87.0],
        );
        assert_eq!(compared, 3, "{model:?}");
        assert!(part < 1e-12, "{model:?}: {part:e}");
    }
}

/// A chain `ẋ₁ = k(t) x₂, ẋ₂ = x₃, ẋ₃ = x₄, ẋ₄ = −x₁ − x₂ − 2x₃ − x₄ + w`, `k = 2 + sin t`,
/// that provides its `Ȧ`: `x₁` has a second derivative with a `c Ȧ = k̇ e₂` part.
struct Chain;

impl LinearSystem for Chain {
    fn state_dim(&self) -> usize {
        4
    }
    fn noise_dim(&self) -> usize {
        1
    }
    fn drift_into(&self, t: f64, a: MatMut<'_, f64>) {
        let mut a = a;
        a.fill(0.0);
        a[(0, 1)] = 2.0 + t.sin();
        a[(1, 2)] = 1.0;
        a[(2, 3)] = 1.0;
        for (j, v) in [-1.0, -1.0, -2.0, -1.0].into_iter().enumerate() {
            a[(3, j)] = v;
        }
    }
    fn diffusion_into(&self, _t: f64, b: MatMut<'_, f64>) {
        let mut b = b;
        b.fill(0.0);
        b[(3, 0)] = 1.0;
    }
    fn noise_intensity_into(&self, w: MatMut<'_, f64>) {
        let mut w = w;
        w[(0, 0)] = 1.0;
    }
    fn drift_rate_into(&self, t: f64, a_dot: MatMut<'_, f64>) -> bool {
        let mut a_dot = a_dot;
        a_dot.fill(0.0);
        a_dot[(0, 1)] = t.cos();
        true
    }
}

#[test]
fn a_systems_own_drift_rate_is_used_for_the_second_derivative() {
    let c = Mat::<f64>::from_fn(1, 4, |_, j| if j == 0 { 1.0 } else { 0.0 });
    let (compared, part) = compare_routes("chain", &Chain, &Hidden(Chain), &c, &[0.3, 1.4, 2.9]);
    assert_eq!(compared, 3);
    // k̇ = cos t against d₂ = k e₃ + k̇ e₂: a dropped or wrong Ȧ would fail the comparison.
    assert!(part > 0.05, "{part}");
}
