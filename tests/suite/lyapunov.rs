//! Algebraic Lyapunov and Sylvester solvers: residuals on seeded random, defective and badly
//! scaled matrices, agreement with a Kronecker-product dense solve, with SciPy, between the
//! direct and the Bartels–Stewart paths, and every error variant.

use randvib::Error;
use randvib::faer::linalg::solvers::DenseSolveCore;
use randvib::faer::{Mat, MatRef};
use randvib::lyapunov::{DIRECT_MAX, Lyapunov, LyapunovMethod, Sylvester, lyap, sylvester};

use crate::common;

use common::{SplitMix as SplitMix64, fro, kronecker_sylvester};

/// ‖A X + X Aᵀ + Q‖ / (‖A‖‖X‖ + ‖Q‖).
fn lyap_residual(a: MatRef<'_, f64>, x: MatRef<'_, f64>, q: MatRef<'_, f64>) -> f64 {
    let r = a * x + x * a.transpose() + q;
    fro(r.as_ref()) / (2.0 * fro(a) * fro(x) + fro(q)).max(f64::MIN_POSITIVE)
}

/// ‖A X + X B − C‖ / ((‖A‖ + ‖B‖)‖X‖ + ‖C‖).
fn sylv_residual(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    x: MatRef<'_, f64>,
    c: MatRef<'_, f64>,
) -> f64 {
    let r = a * x + x * b - c;
    fro(r.as_ref()) / ((fro(a) + fro(b)) * fro(x) + fro(c)).max(f64::MIN_POSITIVE)
}

fn assert_exactly_symmetric(x: MatRef<'_, f64>) {
    for j in 0..x.ncols() {
        for i in 0..j {
            assert_eq!(
                x[(i, j)].to_bits(),
                x[(j, i)].to_bits(),
                "X not symmetric at ({i},{j})"
            );
        }
    }
}

/// Solves with a given method: factor + solve of A X + X Aᵀ + Q = 0.
fn solve_with(method: LyapunovMethod, a: MatRef<'_, f64>, q: MatRef<'_, f64>) -> Mat<f64> {
    let n = a.nrows();
    let mut solver = Lyapunov::with_method(n, method).unwrap();
    solver.factor(a).unwrap();
    let mut x = Mat::zeros(n, n);
    solver.solve(q, x.as_mut()).unwrap();
    x
}

#[test]
fn random_stable_all_sizes() {
    let mut rng = SplitMix64(42);
    let sizes: Vec<usize> = (1..=20).chain([31, 50, 64, 100, 200]).collect();
    for &n in &sizes {
        let a = rng.stable(n);
        let q = rng.psd(n);
        let x = lyap(a.as_ref(), q.as_ref()).unwrap();
        let r = lyap_residual(a.as_ref(), x.as_ref(), q.as_ref());
        assert!(r <= 1e-13, "n = {n}: residual {r:e}");
        assert_exactly_symmetric(x.as_ref());
        // The stationary covariance of a stable system with PSD noise is PSD.
        let min_eig = x
            .self_adjoint_eigenvalues(randvib::faer::Side::Lower)
            .unwrap()
            .into_iter()
            .fold(f64::INFINITY, f64::min);
        assert!(
            min_eig >= -1e-12 * fro(x.as_ref()),
            "n = {n}: min eigenvalue {min_eig:e}"
        );
        if n <= 12 {
            let xs = solve_with(LyapunovMethod::BartelsStewart, a.as_ref(), q.as_ref());
            let xd = solve_with(LyapunovMethod::Direct, a.as_ref(), q.as_ref());
            assert_exactly_symmetric(xs.as_ref());
            assert_exactly_symmetric(xd.as_ref());
            let d = fro((&xs - &xd).as_ref()) / fro(xs.as_ref());
            assert!(
                d <= 1e-13,
                "n = {n}: direct vs Bartels–Stewart differ by {d:e}"
            );
            for xm in [&xs, &xd] {
                let r = lyap_residual(a.as_ref(), xm.as_ref(), q.as_ref());
                assert!(r <= 1e-13, "n = {n}: residual {r:e}");
            }
        }
    }
}

#[test]
fn nonsymmetric_right_hand_side_matches_kronecker() {
    let mut rng = SplitMix64(5);
    for n in 1..=9 {
        let a = rng.matrix(n, n); // not necessarily stable: only uniqueness matters
        let c = rng.matrix(n, n);
        let reference = kronecker_sylvester(a.as_ref(), a.transpose(), c.as_ref());
        for method in [LyapunovMethod::Direct, LyapunovMethod::BartelsStewart] {
            let mut solver = Lyapunov::with_method(n, method).unwrap();
            solver.factor(a.as_ref()).unwrap();
            let mut x = Mat::zeros(n, n);
            solver.solve((-&c).as_ref(), x.as_mut()).unwrap();
            let d = fro((&x - &reference).as_ref()) / fro(reference.as_ref());
            assert!(
                d <= 1e-11,
                "n = {n}, {method:?}: differs from Kronecker solve by {d:e}"
            );
            // A symmetric C afterwards still gives an exactly symmetric X (lazy skew factor).
            let s = &c + c.transpose();
            solver.solve((-&s).as_ref(), x.as_mut()).unwrap();
            assert_exactly_symmetric(x.as_ref());
            let sref = kronecker_sylvester(a.as_ref(), a.transpose(), s.as_ref());
            let d = fro((&x - &sref).as_ref()) / fro(sref.as_ref());
            assert!(
                d <= 1e-11,
                "n = {n}, {method:?}: symmetric C differs by {d:e}"
            );
        }
    }
}

#[test]
fn defective_and_badly_scaled() {
    let mut rng = SplitMix64(9);
    for n in [2usize, 4, 6, 8, 13, 30] {
        // Jordan block with eigenvalue -0.5, hidden by a random similarity.
        let mut j = Mat::<f64>::zeros(n, n);
        for i in 0..n {
            j[(i, i)] = -0.5;
            if i + 1 < n {
                j[(i, i + 1)] = 1.0;
            }
        }
        let mut s = rng.matrix(n, n);
        for i in 0..n {
            s[(i, i)] += 3.0;
        }
        let a = &s * &j * s.partial_piv_lu().inverse();
        // Badly scaled: D A D⁻¹ with D spanning six decades.
        let stable = rng.stable(n);
        let scaled = Mat::from_fn(n, n, |r, c| {
            stable[(r, c)] * 10f64.powf(6.0 * (r as f64 - c as f64) / (n as f64 - 1.0))
        });
        let q = rng.psd(n);
        for m in [j.clone(), a, scaled] {
            for method in [LyapunovMethod::Auto, LyapunovMethod::BartelsStewart] {
                let x = solve_with(method, m.as_ref(), q.as_ref());
                let r = lyap_residual(m.as_ref(), x.as_ref(), q.as_ref());
                assert!(r <= 1e-13, "n = {n}, {method:?}: residual {r:e}");
                assert_exactly_symmetric(x.as_ref());
            }
        }
    }
}

#[test]
fn crank_nicolson_matrices_reuse_the_workspace() {
    // N = (I − hA)/2 with h‖A‖ small, a fresh A every call: the covariance stepper's pattern.
    let mut rng = SplitMix64(77);
    let n = 6;
    let mut solver = Lyapunov::new(n);
    let mut x = Mat::zeros(n, n);
    for _ in 0..50 {
        let a = rng.stable(n);
        let h = 1e-3;
        let nmat = Mat::from_fn(n, n, |i, j| 0.5 * (f64::from(i == j) - h * a[(i, j)]));
        let r = rng.psd(n);
        solver.factor(nmat.as_ref()).unwrap();
        solver.solve((-&r).as_ref(), x.as_mut()).unwrap();
        let res = lyap_residual(nmat.as_ref(), x.as_ref(), (-&r).as_ref());
        assert!(res <= 1e-14, "residual {res:e}");
        assert_exactly_symmetric(x.as_ref());
    }
}

#[test]
fn sylvester_residuals_rectangular() {
    let mut rng = SplitMix64(17);
    for (m, n) in [
        (1, 1),
        (1, 3),
        (3, 1),
        (2, 5),
        (5, 8),
        (12, 7),
        (17, 4),
        (40, 25),
        (60, 90),
    ] {
        let a = rng.stable(m);
        let b = rng.stable(n);
        let c = rng.matrix(m, n);
        let x = sylvester(a.as_ref(), b.as_ref(), (-&c).as_ref()).unwrap();
        let r = sylv_residual(a.as_ref(), b.as_ref(), x.as_ref(), c.as_ref());
        assert!(r <= 1e-13, "({m}, {n}): residual {r:e}");
        if m * n <= 64 {
            let reference = kronecker_sylvester(a.as_ref(), b.as_ref(), c.as_ref());
            let d = fro((&x - &reference).as_ref()) / fro(reference.as_ref());
            assert!(d <= 1e-12, "({m}, {n}): differs from Kronecker by {d:e}");
        }
    }
    // Indefinite A and B (only λ + μ ≠ 0 matters), with complex pairs on both sides.
    let mut solver = Sylvester::new(7, 5);
    assert_eq!(solver.dims(), (7, 5));
    for _ in 0..3 {
        let a = rng.matrix(7, 7);
        let b = Mat::from_fn(5, 5, |i, j| rng.uniform() + 3.0 * f64::from(i == j));
        let c = rng.matrix(7, 5);
        solver.factor(a.as_ref(), b.as_ref()).unwrap();
        let mut x = Mat::zeros(7, 5);
        solver.solve((-&c).as_ref(), x.as_mut()).unwrap();
        let reference = kronecker_sylvester(a.as_ref(), b.as_ref(), c.as_ref());
        let d = fro((&x - &reference).as_ref()) / fro(reference.as_ref());
        assert!(d <= 1e-11, "differs from Kronecker by {d:e}");
    }
}

#[test]
fn closed_forms() {
    // Scalar: a x + x a + q = 0 ⇒ x = −q/(2a).
    let x = lyap(
        Mat::from_fn(1, 1, |_, _| -2.0).as_ref(),
        Mat::from_fn(1, 1, |_, _| 3.0).as_ref(),
    )
    .unwrap();
    assert_eq!(x[(0, 0)], 0.75);
    // Oscillator x'' + 2ζω x' + ω² x = w, E[w w] = S δ: var x = S/(4ζω³), var v = S/(4ζω).
    let (omega, zeta, s) = (3.0f64, 0.05f64, 2.0f64);
    let a = Mat::from_fn(2, 2, |i, j| match (i, j) {
        (0, 1) => 1.0,
        (1, 0) => -omega * omega,
        (1, 1) => -2.0 * zeta * omega,
        _ => 0.0,
    });
    let q = Mat::from_fn(2, 2, |i, j| if i == 1 && j == 1 { s } else { 0.0 });
    for method in [LyapunovMethod::Direct, LyapunovMethod::BartelsStewart] {
        let x = solve_with(method, a.as_ref(), q.as_ref());
        let vx = s / (4.0 * zeta * omega.powi(3));
        let vv = s / (4.0 * zeta * omega);
        assert!((x[(0, 0)] - vx).abs() <= 1e-14 * vx, "{method:?}");
        assert!((x[(1, 1)] - vv).abs() <= 1e-14 * vv, "{method:?}");
        assert!(x[(0, 1)].abs() <= 1e-14 * vv, "{method:?}");
    }
}

#[test]
#[allow(clippy::excessive_precision)] // the digits exactly as SciPy printed them
fn matches_scipy() {
    // Values from tests/reference/lyapunov_scipy.py (SciPy 1.17.1,
    // solve_continuous_lyapunov(A, -Q) and solve_sylvester(A, B, C); this crate's convention
    // puts the known term on the left, so the inputs are Q and −C).
    let a = Mat::from_fn(4, 4, |i, j| {
        [
            [-1.0, 2.0, 0.5, 0.0],
            [-3.0, -0.5, 0.0, 1.0],
            [0.25, 0.0, -2.0, 0.75],
            [0.0, -1.5, 0.5, -4.0],
        ][i][j]
    });
    let q = Mat::from_fn(4, 4, |i, j| {
        [
            [2.0, 0.5, 0.0, 0.1],
            [0.5, 1.0, 0.2, 0.0],
            [0.0, 0.2, 3.0, -0.4],
            [0.1, 0.0, -0.4, 0.5],
        ][i][j]
    });
    let b = Mat::from_fn(3, 3, |i, j| {
        [[0.5, 1.0, 0.0], [-2.0, 0.5, 0.3], [0.0, 0.1, 3.0]][i][j]
    });
    let c = Mat::from_fn(4, 3, |i, j| {
        [
            [1.0, 2.0, 3.0],
            [-1.0, 0.5, 0.0],
            [0.25, -0.75, 1.5],
            [2.0, 0.0, -1.0],
        ][i][j]
    });
    let x_lyap = [
        [
            8.58601855451629814e-01,
            -9.75376007196165767e-02,
            1.07354113781721411e-01,
            -4.81719151401503801e-02,
        ],
        [
            -9.75376007196165212e-02,
            1.01976078852882779e+00,
            -1.23700993284088609e-01,
            -2.82732407894435767e-01,
        ],
        [
            1.07354113781721452e-01,
            -1.23700993284088609e-01,
            7.81885600811093373e-01,
            4.92435642356744210e-02,
        ],
        [
            -4.81719151401503939e-02,
            -2.82732407894435767e-01,
            4.92435642356744488e-02,
            1.74680098489872482e-01,
        ],
    ];
    let x_sylv = [
        [
            -5.73971978519555726e-01,
            -2.96150650381231118e-01,
            7.40982047741161276e-01,
        ],
        [
            1.56239725690041048e-01,
            1.18598142276960461e+00,
            5.59535806009056946e-01,
        ],
        [
            -3.83533482804639669e-01,
            -4.03287939687610036e-02,
            9.75618975227870555e-01,
        ],
        [
            -3.49953090019455793e-01,
            -6.00645257434641144e-01,
            4.68312201369957826e-01,
        ],
    ];
    for method in [LyapunovMethod::Direct, LyapunovMethod::BartelsStewart] {
        let x = solve_with(method, a.as_ref(), q.as_ref());
        for i in 0..4 {
            for j in 0..4 {
                assert!(
                    (x[(i, j)] - x_lyap[i][j]).abs() <= 1e-14,
                    "{method:?} ({i},{j}): {} vs {}",
                    x[(i, j)],
                    x_lyap[i][j]
                );
            }
        }
    }
    let x = sylvester(a.as_ref(), b.as_ref(), (-&c).as_ref()).unwrap();
    for i in 0..4 {
        for j in 0..3 {
            assert!((x[(i, j)] - x_sylv[i][j]).abs() <= 1e-14, "({i},{j})");
        }
    }
}

#[test]
fn singular_equations() {
    // Eigenvalues ±1 (hidden by a rotation): λ + μ = 1 + (−1) = 0.
    let (c, s) = (0.6f64, 0.8f64);
    let a = Mat::from_fn(2, 2, |i, j| {
        // R diag(1, −1) Rᵀ
        let r = [[c, -s], [s, c]];
        r[i][0] * r[j][0] - r[i][1] * r[j][1]
    });
    for method in [LyapunovMethod::Direct, LyapunovMethod::BartelsStewart] {
        let mut solver = Lyapunov::with_method(2, method).unwrap();
        match solver.factor(a.as_ref()) {
            Err(Error::SingularEquation {
                lambda_re,
                lambda_im,
                mu_re,
                mu_im,
                ..
            }) => {
                assert!((lambda_re + mu_re).abs() < 1e-12, "{method:?}");
                assert!((lambda_re.abs() - 1.0).abs() < 1e-12, "{method:?}");
                assert_eq!((lambda_im, mu_im), (0.0, 0.0));
            }
            other => panic!("{method:?}: expected SingularEquation, got {other:?}"),
        }
        // After a failed factor, solve refuses to run.
        let mut x = Mat::zeros(2, 2);
        assert!(matches!(
            solver.solve(Mat::<f64>::identity(2, 2).as_ref(), x.as_mut()),
            Err(Error::InvalidModel { .. })
        ));
    }
    // A pure oscillator: eigenvalues ±2i, λ + λ̄ = 0.
    let osc = Mat::from_fn(2, 2, |i, j| [[0.0, 1.0], [-4.0, 0.0]][i][j]);
    match lyap(osc.as_ref(), Mat::<f64>::identity(2, 2).as_ref()) {
        Err(Error::SingularEquation {
            lambda_re,
            lambda_im,
            mu_re,
            mu_im,
            ..
        }) => {
            assert!(lambda_re.abs() < 1e-14 && mu_re.abs() < 1e-14);
            assert!((lambda_im + mu_im).abs() < 1e-14 && (lambda_im.abs() - 2.0).abs() < 1e-14);
        }
        other => panic!("expected SingularEquation, got {other:?}"),
    }
    // Large n, Bartels–Stewart path: a stable matrix with one eigenvalue moved to +|λ|.
    let mut rng = SplitMix64(4);
    let n = 20;
    let mut d = Mat::<f64>::zeros(n, n);
    for i in 0..n {
        d[(i, i)] = -1.0 - i as f64;
    }
    d[(0, 0)] = 5.0; // pairs with −5
    let mut sim = rng.matrix(n, n);
    for i in 0..n {
        sim[(i, i)] += 5.0;
    }
    let a20 = &sim * &d * sim.partial_piv_lu().inverse();
    assert!(matches!(
        lyap(a20.as_ref(), Mat::<f64>::identity(n, n).as_ref()),
        Err(Error::SingularEquation { .. })
    ));
    // Sylvester: A = [1], B = [−1].
    let one = Mat::from_fn(1, 1, |_, _| 1.0);
    let minus = Mat::from_fn(1, 1, |_, _| -1.0);
    assert_eq!(
        sylvester(one.as_ref(), minus.as_ref(), one.as_ref()),
        Err(Error::SingularEquation {
            what: "Sylvester equation A X + X B + C = 0",
            lambda_re: 1.0,
            lambda_im: 0.0,
            mu_re: -1.0,
            mu_im: 0.0
        })
    );
}

#[test]
fn shape_and_finiteness_errors() {
    let mut solver = Lyapunov::new(3);
    assert_eq!(solver.dim(), 3);
    assert_eq!(
        solver.factor(Mat::<f64>::zeros(3, 2).as_ref()),
        Err(Error::DimensionMismatch {
            what: "A of the Lyapunov equation",
            expected: (3, 3),
            found: (3, 2)
        })
    );
    let mut a = Mat::<f64>::identity(3, 3) * -1.0;
    let mut x = Mat::<f64>::zeros(3, 3);
    // Solve before any factor.
    assert!(matches!(
        solver.solve(Mat::<f64>::identity(3, 3).as_ref(), x.as_mut()),
        Err(Error::InvalidModel { .. })
    ));
    a[(1, 2)] = f64::NAN;
    for method in [LyapunovMethod::Direct, LyapunovMethod::BartelsStewart] {
        let mut s = Lyapunov::with_method(3, method).unwrap();
        assert_eq!(s.method(), method);
        assert!(matches!(
            s.factor(a.as_ref()),
            Err(Error::NonFinite { row: 1, col: 2, .. })
        ));
        s.factor((Mat::<f64>::identity(3, 3) * -1.0).as_ref())
            .unwrap();
        let mut c = Mat::<f64>::identity(3, 3);
        c[(0, 2)] = f64::INFINITY;
        assert!(matches!(
            s.solve(c.as_ref(), x.as_mut()),
            Err(Error::NonFinite { row: 0, col: 2, .. })
        ));
        assert_eq!(
            s.solve(Mat::<f64>::identity(2, 3).as_ref(), x.as_mut()),
            Err(Error::DimensionMismatch {
                what: "C of the Lyapunov equation",
                expected: (3, 3),
                found: (2, 3)
            })
        );
        let mut small = Mat::<f64>::zeros(3, 1);
        assert_eq!(
            s.solve(Mat::<f64>::identity(3, 3).as_ref(), small.as_mut()),
            Err(Error::DimensionMismatch {
                what: "X of the Lyapunov equation",
                expected: (3, 3),
                found: (3, 1)
            })
        );
        // Overflow of the solution is reported, not returned.
        let tiny = Mat::<f64>::identity(3, 3) * -1e-300;
        s.factor(tiny.as_ref()).unwrap();
        let big = Mat::<f64>::identity(3, 3) * 1e300;
        assert!(matches!(
            s.solve(big.as_ref(), x.as_mut()),
            Err(Error::NonFinite {
                what: "solution X of the Lyapunov equation",
                ..
            })
        ));
    }
    assert!(matches!(
        Lyapunov::with_method(DIRECT_MAX + 1, LyapunovMethod::Direct),
        Err(Error::OutOfRange { .. })
    ));
    assert!(matches!(
        lyap(
            Mat::<f64>::zeros(2, 3).as_ref(),
            Mat::<f64>::zeros(2, 2).as_ref()
        ),
        Err(Error::DimensionMismatch { .. })
    ));
    // Sylvester shapes and values.
    let mut syl = Sylvester::new(2, 3);
    assert!(matches!(
        syl.factor(
            Mat::<f64>::identity(2, 2).as_ref(),
            Mat::<f64>::identity(2, 2).as_ref()
        ),
        Err(Error::DimensionMismatch {
            what: "B of the Sylvester equation",
            ..
        })
    ));
    let mut xs = Mat::<f64>::zeros(2, 3);
    assert!(matches!(
        syl.solve(Mat::<f64>::zeros(2, 3).as_ref(), xs.as_mut()),
        Err(Error::InvalidModel { .. })
    ));
    syl.factor(
        Mat::<f64>::identity(2, 2).as_ref(),
        Mat::<f64>::identity(3, 3).as_ref(),
    )
    .unwrap();
    assert!(matches!(
        syl.solve(Mat::<f64>::zeros(3, 2).as_ref(), xs.as_mut()),
        Err(Error::DimensionMismatch {
            what: "C of the Sylvester equation",
            ..
        })
    ));
    let mut c = Mat::<f64>::zeros(2, 3);
    c[(1, 1)] = f64::NAN;
    assert!(matches!(
        syl.solve(c.as_ref(), xs.as_mut()),
        Err(Error::NonFinite { row: 1, col: 1, .. })
    ));
    let mut bad = Mat::<f64>::identity(3, 3);
    bad[(0, 0)] = f64::NEG_INFINITY;
    assert!(matches!(
        syl.factor(Mat::<f64>::identity(2, 2).as_ref(), bad.as_ref()),
        Err(Error::NonFinite { .. })
    ));
    // Empty problems are fine.
    assert_eq!(
        lyap(
            Mat::<f64>::zeros(0, 0).as_ref(),
            Mat::<f64>::zeros(0, 0).as_ref()
        )
        .unwrap()
        .nrows(),
        0
    );
}

/// Every public entry point solves its equation with the known term on the left:
/// `A X + X Aᵀ + Q = 0` and `A X + X B + C = 0` (SciPy's functions take `−Q`, `−C`).
#[test]
fn one_sign_convention_for_every_entry_point() {
    let scalar = |v: f64| Mat::from_fn(1, 1, |_, _| v);
    // −X − X + 2 = 0 ⇒ X = 1.
    let (a, q) = (scalar(-1.0), scalar(2.0));
    assert_eq!(lyap(a.as_ref(), q.as_ref()).unwrap()[(0, 0)], 1.0);
    for method in [
        LyapunovMethod::Auto,
        LyapunovMethod::Direct,
        LyapunovMethod::BartelsStewart,
    ] {
        let mut solver = Lyapunov::with_method(1, method).unwrap();
        solver.factor(a.as_ref()).unwrap();
        let mut x = scalar(0.0);
        solver.solve(q.as_ref(), x.as_mut()).unwrap();
        assert_eq!(x[(0, 0)], 1.0, "{method:?}");
    }
    // −X − 3 X + 4 = 0 ⇒ X = 1.
    let (b, c) = (scalar(-3.0), scalar(4.0));
    assert_eq!(
        sylvester(a.as_ref(), b.as_ref(), c.as_ref()).unwrap()[(0, 0)],
        1.0
    );
    let mut syl = Sylvester::new(1, 1);
    syl.factor(a.as_ref(), b.as_ref()).unwrap();
    let mut x = scalar(0.0);
    syl.solve(c.as_ref(), x.as_mut()).unwrap();
    assert_eq!(x[(0, 0)], 1.0);
    // Non-symmetric known terms: the residuals of the stated equations vanish.
    let mut rng = SplitMix64(3);
    for n in [2usize, 5, 10] {
        let a = rng.stable(n);
        let b = rng.stable(n);
        let c = rng.matrix(n, n);
        for method in [LyapunovMethod::Direct, LyapunovMethod::BartelsStewart] {
            let mut solver = Lyapunov::with_method(n, method).unwrap();
            solver.factor(a.as_ref()).unwrap();
            let mut x = Mat::zeros(n, n);
            solver.solve(c.as_ref(), x.as_mut()).unwrap();
            let r = lyap_residual(a.as_ref(), x.as_ref(), c.as_ref());
            assert!(r <= 1e-13, "n = {n}, {method:?}: residual {r:e}");
        }
        let x = sylvester(a.as_ref(), b.as_ref(), c.as_ref()).unwrap();
        let r = sylv_residual(a.as_ref(), b.as_ref(), x.as_ref(), (-&c).as_ref());
        assert!(r <= 1e-13, "n = {n}: Sylvester residual {r:e}");
    }
}
