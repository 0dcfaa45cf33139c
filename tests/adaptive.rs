//! The fourth-order Magnus stepper and the adaptive driver: order, exactness, positivity,
//! error control and bad input.

use faer::{Mat, MatMut, mat};
use randvib::covariance::{CovarianceSolver, Exponential, Magnus4, Stepper};
use randvib::{Error, FnSystem, LinearSystem, StateSpace};

/// A smooth time-varying 3-state system with a full-rank noise input.
fn ltv3() -> impl LinearSystem {
    FnSystem::new(
        3,
        2,
        |t: f64, mut a: MatMut<'_, f64>| {
            a[(0, 0)] = -1.0 + 0.5 * t.sin();
            a[(0, 1)] = 1.0;
            a[(0, 2)] = 0.0;
            a[(1, 0)] = -2.0 - t.cos();
            a[(1, 1)] = -0.5;
            a[(1, 2)] = 0.3 * (2.0 * t).sin();
            a[(2, 0)] = 0.2;
            a[(2, 1)] = 0.1 * t.cos();
            a[(2, 2)] = -1.5;
        },
        |t: f64, mut b: MatMut<'_, f64>| {
            b[(0, 0)] = 0.3 + 0.2 * t.cos();
            b[(1, 0)] = 1.0;
            b[(2, 0)] = 0.5 * t.sin();
            b[(0, 1)] = 0.0;
            b[(1, 1)] = 0.2;
            b[(2, 1)] = 0.7;
        },
        mat![[1.0, 0.0], [0.0, 0.5]],
    )
    .unwrap()
}

fn k0_3() -> Mat<f64> {
    mat![[0.2, 0.05, 0.0], [0.05, 0.3, -0.02], [0.0, -0.02, 0.1]]
}

/// `K(t_end)` from fixed steps of `solver`.
fn fixed<S: LinearSystem>(
    sys: &S,
    solver: &mut dyn CovarianceSolver<S>,
    k0: &Mat<f64>,
    t_end: f64,
    steps: usize,
) -> Mat<f64> {
    let mut k = k0.clone();
    let h = t_end / steps as f64;
    for i in 0..steps {
        solver.step(sys, i as f64 * h, h, k.as_mut()).unwrap();
    }
    k
}

fn max_diff(a: &Mat<f64>, b: &Mat<f64>) -> f64 {
    let mut d = 0.0f64;
    for j in 0..a.ncols() {
        for i in 0..a.nrows() {
            d = d.max((a[(i, j)] - b[(i, j)]).abs());
        }
    }
    d
}

/// Observed order from h, h/2, h/4 against a reference 64 times finer (its error is
/// 4⁻⁶·… of the coarsest: negligible), both within ±0.2 of 4.
#[test]
fn magnus4_observed_order_is_four() {
    let sys = ltv3();
    let k0 = k0_3();
    let t_end = 3.0;
    let mut m4 = Magnus4::new(&sys).unwrap();
    assert_eq!((m4.name(), m4.order()), ("magnus-4", 4));
    let reference = fixed(&sys, &mut m4, &k0, t_end, 30 * 64);
    let errors: Vec<f64> = [30, 60, 120]
        .iter()
        .map(|&s| max_diff(&fixed(&sys, &mut m4, &k0, t_end, s), &reference))
        .collect();
    let p1 = (errors[0] / errors[1]).log2();
    let p2 = (errors[1] / errors[2]).log2();
    println!("Magnus-4 errors {errors:?}, observed orders {p1:.3} {p2:.3}");
    assert!(
        (p1 - 4.0).abs() <= 0.2 && (p2 - 4.0).abs() <= 0.2,
        "{p1} {p2}"
    );
    // The midpoint exponential on the same problem is second order, for contrast.
    let mut ex = Exponential::new(&sys).unwrap();
    let e1 = max_diff(&fixed(&sys, &mut ex, &k0, t_end, 60), &reference);
    let e2 = max_diff(&fixed(&sys, &mut ex, &k0, t_end, 120), &reference);
    assert!(((e1 / e2).log2() - 2.0).abs() < 0.3);
    assert!(errors[2] < e2 / 100.0);
}

/// Independent reference: the vectorized covariance equation integrated by classical RK4 at
/// a tiny step (its own error ≪ 1e-12 here).
#[test]
fn magnus4_agrees_with_an_independent_solution() {
    let sys = ltv3();
    let n = 3;
    let k0 = k0_3();
    let t_end = 2.0;
    let (mut a, mut b) = (Mat::<f64>::zeros(n, n), Mat::<f64>::zeros(n, 2));
    let w = mat![[1.0, 0.0], [0.0, 0.5]];
    let mut rhs = |t: f64, k: &Mat<f64>| -> Mat<f64> {
        sys.drift_into(t, a.as_mut());
        sys.diffusion_into(t, b.as_mut());
        let ak = &a * k;
        &ak + ak.transpose() + &b * &w * b.transpose()
    };
    let steps = 20_000;
    let h = t_end / steps as f64;
    let mut k = k0.clone();
    for i in 0..steps {
        let t = i as f64 * h;
        let k1 = rhs(t, &k);
        let k2 = rhs(t + 0.5 * h, &(&k + &k1 * (0.5 * h)));
        let k3 = rhs(t + 0.5 * h, &(&k + &k2 * (0.5 * h)));
        let k4 = rhs(t + h, &(&k + &k3 * h));
        k = &k + (&k1 + &k2 * 2.0 + &k3 * 2.0 + &k4) * (h / 6.0);
    }
    let mut m4 = Magnus4::new(&sys).unwrap();
    let km = fixed(&sys, &mut m4, &k0, t_end, 400);
    let d = max_diff(&km, &k);
    println!("Magnus-4 at h = 5e-3 vs RK4 at h = 1e-4: {d:.3e}");
    assert!(d < 1e-10, "{d:e}");
}

/// Exact for a time-invariant system at any step: matches the exponential stepper (also
/// exact) and the closed form of a scalar equation.
#[test]
fn magnus4_is_exact_for_time_invariant_systems() {
    let sys = StateSpace::new(
        mat![[0.0, 1.0], [-40.0, -0.8]],
        mat![[0.0], [1.0]],
        mat![[3.0]],
    )
    .unwrap();
    let k0 = mat![[0.01, 0.0], [0.0, 0.2]];
    let mut m4 = Magnus4::new(&sys).unwrap();
    let mut ex = Exponential::new(&sys).unwrap();
    for (steps, t_end) in [(1, 2.0), (4, 2.0), (10, 5.0)] {
        let a = fixed(&sys, &mut m4, &k0, t_end, steps);
        let b = fixed(&sys, &mut ex, &k0, t_end, steps);
        let fine = fixed(&sys, &mut ex, &k0, t_end, steps * 16);
        let scale = b[(1, 1)].abs();
        assert!(max_diff(&a, &b) <= 1e-12 * scale);
        assert!(max_diff(&a, &fine) <= 1e-11 * scale);
    }
    // A different system of the same size does not reuse the cached transition.
    let other = StateSpace::new(
        mat![[0.0, 1.0], [-10.0, -0.8]],
        mat![[0.0], [1.0]],
        mat![[3.0]],
    )
    .unwrap();
    let mut k = k0.clone();
    m4.step(&sys, 0.0, 0.5, k.as_mut()).unwrap();
    let mut k_other = k0.clone();
    m4.step(&other, 0.0, 0.5, k_other.as_mut()).unwrap();
    let mut k_ref = k0.clone();
    Exponential::new(&other)
        .unwrap()
        .step(&other, 0.0, 0.5, k_ref.as_mut())
        .unwrap();
    assert!(max_diff(&k_other, &k_ref) < 1e-13);
    let sc = StateSpace::new(mat![[-1.0]], mat![[1.0]], mat![[2.0]]).unwrap();
    let mut m = Magnus4::new(&sc).unwrap();
    let mut k = Mat::<f64>::zeros(1, 1);
    m.step(&sc, 0.0, 3.0, k.as_mut()).unwrap();
    assert!((k[(0, 0)] - (1.0 - (-6.0f64).exp())).abs() < 1e-15);
}

fn min_eigenvalue(k: &Mat<f64>) -> f64 {
    k.self_adjoint_eigenvalues(faer::Side::Lower)
        .unwrap()
        .into_iter()
        .fold(f64::INFINITY, f64::min)
}

/// Positivity: `Φ K Φᵀ + Q_d` with `Q_d` a positive combination of congruences of `Ω₁₂`.
/// Time-invariant (`Ω₁₂ = h Q`) and time-varying with full-rank `Q` at resolved steps: the
/// result stays positive semidefinite from a rank-deficient start.
#[test]
fn magnus4_keeps_covariances_positive_when_omega12_is() {
    let sys = ltv3();
    let mut m4 = Magnus4::new(&sys).unwrap();
    let mut k = Mat::<f64>::zeros(3, 3);
    let h = 0.05;
    for i in 0..200 {
        m4.step(&sys, i as f64 * h, h, k.as_mut()).unwrap();
        let norm = k[(0, 0)].max(k[(1, 1)]).max(k[(2, 2)]);
        assert!(min_eigenvalue(&k) >= -1e-14 * norm, "step {i}");
    }
    let ti = StateSpace::new(
        mat![[0.0, 1.0, 0.0], [-40.0, -0.8, 5.0], [0.0, 0.0, -3.0]],
        mat![[0.0], [0.0], [1.0]],
        mat![[3.0]],
    )
    .unwrap();
    let mut m4 = Magnus4::new(&ti).unwrap();
    let mut k = Mat::<f64>::zeros(3, 3);
    for i in 0..50 {
        m4.step(&ti, i as f64 * 0.3, 0.3, k.as_mut()).unwrap();
        let norm = k[(0, 0)].max(k[(1, 1)]).max(k[(2, 2)]);
        assert!(min_eigenvalue(&k) >= -1e-14 * norm, "step {i}");
    }
}

/// When the commutator makes `Ω₁₂` indefinite (rank-one `Q(t)` varying fast over a large
/// step), `Q_d` is indefinite: the step reports it and never clamps.
#[test]
fn magnus4_reports_lost_positivity_instead_of_clamping() {
    let sys = FnSystem::new(
        2,
        1,
        |_t: f64, mut a: MatMut<'_, f64>| {
            a[(0, 0)] = -1.053029680230474 - 3.0;
            a[(0, 1)] = -2.5289855816394247;
            a[(1, 0)] = 1.0375698417559283;
            a[(1, 1)] = -2.285036035304984 - 3.0;
        },
        |t: f64, mut b: MatMut<'_, f64>| {
            b[(0, 0)] = (1.0 + 0.9 * (9.594296488908604 * t).sin()).sqrt();
            b[(1, 0)] = 0.0;
        },
        mat![[1.0]],
    )
    .unwrap();
    let mut m4 = Magnus4::new(&sys).unwrap();
    let mut k = Mat::<f64>::zeros(2, 2);
    let h = 0.4793681015899891;
    match m4.step(&sys, 0.0, h, k.as_mut()) {
        Err(Error::LostPositivity { scheme, t, .. }) => {
            assert_eq!((scheme, t), ("magnus-4", 0.0));
        }
        other => panic!("expected LostPositivity, got {other:?}"),
    }
    // K is untouched by the failed step; smaller steps resolve Q(t) and stay positive.
    assert_eq!(k, Mat::<f64>::zeros(2, 2));
    let steps = 48;
    for i in 0..steps {
        let hs = h / steps as f64;
        m4.step(&sys, i as f64 * hs, hs, k.as_mut()).unwrap();
    }
    assert!(min_eigenvalue(&k) >= -1e-14 * k[(0, 0)]);
}
