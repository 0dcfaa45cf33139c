//! Scale robustness of the algebraic kernels: badly scaled Lyapunov equations against an
//! extended-precision reference (`tests/reference/lyapunov_balanced.py`, data in
//! `tests/reference/lyapunov_balanced.txt`), the real Schur form, the Lyapunov and Sylvester
//! solvers and the stationary covariance across the floating-point range (checked by
//! backward error), the exponential and the discretization at huge norms (a typed error or a
//! correct answer, no panic in overflow-checked builds), and the messages of the errors.

use randvib::faer::{Mat, MatRef, mat};
use randvib::linalg::RealSchur;
use randvib::linalg::expm::expm;
use randvib::lyapunov::{Lyapunov, LyapunovMethod, lyap, sylvester};
use randvib::{Error, StateSpace};

use crate::common;

use common::fro;

/// The generator of `tests/reference/lyapunov_balanced.py` (bit for bit).
struct SplitMix(u64);

impl SplitMix {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }
}

const P10: [f64; 9] = [1e-4, 1e-3, 1e-2, 1e-1, 1.0, 1e1, 1e2, 1e3, 1e4];

/// `A = D Â D⁻¹`, `Q = D Q̂ D` as the reference script builds them.
fn badly_scaled(n: usize, seed: u64) -> (Mat<f64>, Mat<f64>) {
    let mut r = SplitMix(seed);
    let d: Vec<f64> = (0..n)
        .map(|_| {
            let k = (r.next_u64() % 9) as usize;
            P10[k] * (1.0 + r.uniform() / 2.0)
        })
        .collect();
    let mut ah = Mat::<f64>::zeros(n, n);
    for j in 0..n {
        for i in 0..n {
            ah[(i, j)] = r.uniform();
        }
    }
    let shift = (n as f64).sqrt() + 1.0;
    for i in 0..n {
        ah[(i, i)] -= shift;
    }
    let mut qh = Mat::<f64>::zeros(n, n);
    for j in 0..n {
        for i in 0..=j {
            let u = r.uniform();
            if i == j {
                qh[(i, i)] = n as f64 + u;
            } else {
                qh[(i, j)] = u / 2.0;
                qh[(j, i)] = u / 2.0;
            }
        }
    }
    let a = Mat::from_fn(n, n, |i, j| (ah[(i, j)] * d[i]) / d[j]);
    let q = Mat::from_fn(n, n, |i, j| (qh[(i, j)] * d[i]) * d[j]);
    (a, q)
}

/// The cases of `tests/reference/lyapunov_balanced.txt`: `(n, seed, X)`.
fn reference_cases() -> Vec<(usize, u64, Mat<f64>)> {
    let text = include_str!("../reference/lyapunov_balanced.txt");
    let mut out = Vec::new();
    let mut cur: Option<(usize, u64, Vec<f64>)> = None;
    let finish = |c: (usize, u64, Vec<f64>), out: &mut Vec<(usize, u64, Mat<f64>)>| {
        let (n, seed, v) = c;
        assert_eq!(
            v.len(),
            n * (n + 1) / 2,
            "case {n} {seed}: wrong number of values"
        );
        let mut x = Mat::zeros(n, n);
        let mut k = 0;
        for j in 0..n {
            for i in 0..=j {
                x[(i, j)] = v[k];
                x[(j, i)] = v[k];
                k += 1;
            }
        }
        out.push((n, seed, x));
    };
    for line in text.lines() {
        if line.starts_with('#') || line.trim().is_empty() {
            continue;
        }
        if let Some(rest) = line.strip_prefix("case ") {
            if let Some(c) = cur.take() {
                finish(c, &mut out);
            }
            let mut it = rest.split_whitespace();
            let n = it.next().unwrap().parse().unwrap();
            let seed = it.next().unwrap().parse().unwrap();
            cur = Some((n, seed, Vec::new()));
        } else {
            let c = cur.as_mut().expect("values before the first case");
            c.2.extend(line.split_whitespace().map(|s| s.parse::<f64>().unwrap()));
        }
    }
    if let Some(c) = cur.take() {
        finish(c, &mut out);
    }
    out
}

fn rel_err(x: MatRef<'_, f64>, r: MatRef<'_, f64>) -> f64 {
    fro((x - r).as_ref()) / fro(r)
}

fn solve_with(method: LyapunovMethod, a: &Mat<f64>, q: &Mat<f64>) -> Mat<f64> {
    let n = a.nrows();
    let mut s = Lyapunov::with_method(n, method).unwrap();
    s.factor(a.as_ref()).unwrap();
    let mut x = Mat::zeros(n, n);
    s.solve(q.as_ref(), x.as_mut()).unwrap();
    x
}

#[test]
fn badly_scaled_lyapunov_matches_the_refined_reference() {
    let cases = reference_cases();
    assert!(cases.len() >= 20 && cases.iter().any(|c| c.0 == 120));
    let mut worst: Vec<(usize, &str, f64)> = Vec::new();
    for (n, seed, xref) in &cases {
        let (a, q) = badly_scaled(*n, *seed);
        let mut errs = vec![
            (
                "lyap",
                rel_err(
                    lyap(a.as_ref(), q.as_ref()).unwrap().as_ref(),
                    xref.as_ref(),
                ),
            ),
            (
                "Bartels–Stewart",
                rel_err(
                    solve_with(LyapunovMethod::BartelsStewart, &a, &q).as_ref(),
                    xref.as_ref(),
                ),
            ),
        ];
        if *n <= randvib::lyapunov::DIRECT_MAX {
            errs.push((
                "direct",
                rel_err(
                    solve_with(LyapunovMethod::Direct, &a, &q).as_ref(),
                    xref.as_ref(),
                ),
            ));
        }
        for (what, e) in errs {
            assert!(
                e < 1e-10,
                "n = {n}, seed {seed}, {what}: relative error {e:e}"
            );
            match worst.iter_mut().find(|w| w.0 == *n && w.1 == what) {
                Some(w) => w.2 = w.2.max(e),
                None => worst.push((*n, what, e)),
            }
        }
    }
    for (n, what, e) in worst {
        println!("n = {n:3}, {what}: worst relative error {e:.1e}");
    }
}

#[test]
fn the_issue_example_is_solved_by_bartels_stewart() {
    // A X + X Aᵀ + Q = 0, Q = −[[1, 1], [1, 1]] (the issue's A X + X Aᵀ = [[1, 1], [1, 1]]);
    // exact values from a 50-digit solve of the 3×3 symmetric system.
    let a = mat![[-0.5, 1e-9], [-3e7, -0.5]];
    let q = mat![[-1.0, -1.0], [-1.0, -1.0]];
    let exact = mat![
        [-0.946_428_573_214_285_7, 26_785_713.392_857_14],
        [26_785_713.392_857_14, -1.607_142_803_571_43e15]
    ];
    for method in [LyapunovMethod::BartelsStewart, LyapunovMethod::Direct] {
        let x = solve_with(method, &a, &q);
        for (i, j) in [(0, 0), (0, 1), (1, 1)] {
            let e = (x[(i, j)] - exact[(i, j)]).abs() / exact[(i, j)].abs();
            assert!(
                e < 1e-12,
                "{method:?}: X({i},{j}) = {} off by {e:e}",
                x[(i, j)]
            );
        }
    }
}

/// ‖Q T Qᵀ − A‖_F / ‖A‖_F, computed on `A` scaled to unit size (so the check itself neither
/// underflows nor overflows).
fn schur_backward_error(a: &Mat<f64>) -> f64 {
    let n = a.nrows();
    let mut s = RealSchur::new(n);
    s.compute(a.as_ref()).unwrap();
    let big = a
        .col_iter()
        .flat_map(|c| c.iter().map(|v| v.abs()).collect::<Vec<_>>())
        .fold(0.0, f64::max);
    let k = big.log2().floor() as i32;
    let f = |x: f64| x * 2f64.powi(-k / 2) * 2f64.powi(-(k - k / 2));
    let t = Mat::from_fn(n, n, |i, j| f(s.t()[(i, j)]));
    let an = Mat::from_fn(n, n, |i, j| f(a[(i, j)]));
    let q = s.q();
    fro((q * &t * q.transpose() - &an).as_ref()) / fro(an.as_ref())
}

#[test]
fn schur_is_backward_stable_from_1e_minus_300_to_1e300() {
    let base = mat![[0.0, 1.0], [-1.0, 0.0]];
    let mut r = common::SplitMix(7);
    let b10 = r.stable(10);
    for scale in [1e-300, 1e-200, 1e-150, 1.0, 1e150, 1e200, 1e300] {
        for m in [&base, &b10] {
            let a = Mat::from_fn(m.nrows(), m.nrows(), |i, j| m[(i, j)] * scale);
            let e = schur_backward_error(&a);
            assert!(
                e < 1e-13,
                "scale {scale:e}, n = {}: backward error {e:e}",
                a.nrows()
            );
        }
    }
    // The eigenvalues of the tiny rotation generator are ±1e−300 i.
    let mut s = RealSchur::new(2);
    s.compute(mat![[0.0, 1e-300], [-1e-300, 0.0]].as_ref())
        .unwrap();
    let (_, im) = s.eigenvalues();
    assert!((im[0].abs() / 1e-300 - 1.0).abs() < 1e-14, "{}", im[0]);
}

/// Backward error of a Lyapunov solution on the equation scaled to unit size.
fn lyap_backward_error(a: &Mat<f64>, q: &Mat<f64>, x: &Mat<f64>, sa: f64, sq: f64) -> f64 {
    // A = sa Â, Q = sq Q̂, X = (sq/sa) X̂.
    let n = a.nrows();
    let ah = Mat::from_fn(n, n, |i, j| a[(i, j)] / sa);
    let qh = Mat::from_fn(n, n, |i, j| q[(i, j)] / sq);
    let xh = Mat::from_fn(n, n, |i, j| x[(i, j)] / (sq / sa));
    let r = &ah * &xh + &xh * ah.transpose() + &qh;
    fro(r.as_ref()) / (2.0 * fro(ah.as_ref()) * fro(xh.as_ref()) + fro(qh.as_ref()))
}

#[test]
fn lyapunov_and_sylvester_across_the_range() {
    let mut r = common::SplitMix(11);
    for n in [2usize, 5, 10, 30] {
        let a0 = r.stable(n);
        let q0 = r.psd(n);
        let x0 = lyap(a0.as_ref(), q0.as_ref()).unwrap();
        for (sa, sq) in [
            (1e-300, 1e-300),
            (1e300, 1e300),
            (1e-300, 1.0),
            (1e150, 1e-150),
            (1.0, 1e-300),
        ] {
            let a = Mat::from_fn(n, n, |i, j| a0[(i, j)] * sa);
            let q = Mat::from_fn(n, n, |i, j| q0[(i, j)] * sq);
            let x = lyap(a.as_ref(), q.as_ref())
                .unwrap_or_else(|e| panic!("n = {n}, A·{sa:e}, Q·{sq:e}: {e}"));
            let be = lyap_backward_error(&a, &q, &x, sa, sq);
            assert!(
                be < 1e-13,
                "n = {n}, A·{sa:e}, Q·{sq:e}: backward error {be:e}"
            );
            // The solution scales exactly like X₀ (powers of ten are not exact: 1e−12).
            let xs = Mat::from_fn(n, n, |i, j| x[(i, j)] / (sq / sa));
            let e = rel_err(xs.as_ref(), x0.as_ref());
            assert!(e < 1e-12, "n = {n}, A·{sa:e}, Q·{sq:e}: off by {e:e}");
        }
        // Sylvester A X + X B + C = 0 with both sides tiny.
        let b0 = r.stable(3);
        let c0 = r.matrix(n, 3);
        let y0 = sylvester(a0.as_ref(), b0.as_ref(), c0.as_ref()).unwrap();
        for s in [1e-300, 1e300] {
            let a = Mat::from_fn(n, n, |i, j| a0[(i, j)] * s);
            let b = Mat::from_fn(3, 3, |i, j| b0[(i, j)] * s);
            let c = Mat::from_fn(n, 3, |i, j| c0[(i, j)] * s);
            let y = sylvester(a.as_ref(), b.as_ref(), c.as_ref()).unwrap();
            let e = rel_err(y.as_ref(), y0.as_ref());
            assert!(e < 1e-12, "Sylvester n = {n}, scale {s:e}: off by {e:e}");
        }
    }
}

#[test]
fn stationary_covariance_of_a_tiny_system() {
    let mut r = common::SplitMix(5);
    for n in [2usize, 10] {
        let a0 = r.stable(n);
        let b = Mat::<f64>::identity(n, n);
        let w0 = r.psd(n);
        let sys0 = StateSpace::new(a0.clone(), b.clone(), w0.clone()).unwrap();
        let k0 = randvib::covariance::stationary_covariance(&sys0, 0.0).unwrap();
        let a = Mat::from_fn(n, n, |i, j| a0[(i, j)] * 1e-300);
        let w = Mat::from_fn(n, n, |i, j| w0[(i, j)] * 1e-300);
        let sys = StateSpace::new(a, b, w).unwrap();
        let k = randvib::covariance::stationary_covariance(&sys, 0.0).unwrap();
        let e = rel_err(k.as_ref(), k0.as_ref());
        assert!(e < 1e-12, "n = {n}: off by {e:e}");
    }
}

#[test]
fn expm_of_a_huge_rotation_is_an_error_not_zeros() {
    let err = expm(mat![[0.0, 1e20], [-1e20, 0.0]].as_ref()).unwrap_err();
    assert!(matches!(err, Error::IllConditioned { .. }), "{err}");
    assert!(err.to_string().contains("condition"), "{err}");
    // Large but resolvable norms still work: e^{A} of a rotation by 1e6 rad.
    let e = expm(mat![[0.0, 1e6], [-1e6, 0.0]].as_ref()).unwrap();
    let det = e[(0, 0)] * e[(1, 1)] - e[(0, 1)] * e[(1, 0)];
    assert!((det - 1.0).abs() < 1e-8, "det {det}");
    assert!((e[(0, 0)] - 1e6f64.cos()).abs() < 1e-8);
}

#[test]
fn discretization_of_huge_steps_does_not_overflow_the_degree_selection() {
    // ‖A h‖ from 1e11 to 1e300: Ok with finite entries or a typed error, never a panic
    // (the test profile checks integer overflow).
    let a = mat![[-1.0, 1.0], [0.0, -2.0]];
    let q = mat![[1.0, 0.0], [0.0, 1.0]];
    let mut d = randvib::discretize::Discretization::new(2);
    for h in [1e11, 2.6e11, 1e12, 1e15, 1e50, 1e300] {
        match d.compute(a.as_ref(), q.as_ref(), h) {
            Ok(()) => {
                let (phi, qd) = (d.phi(), d.qd());
                assert!(
                    phi.col_iter().all(|c| c.iter().all(|v| v.is_finite())),
                    "h = {h:e}"
                );
                // Strongly stable: e^{A h} ≈ 0 and Q_d ≈ the stationary covariance.
                assert!(
                    phi.col_iter().all(|c| c.iter().all(|v| v.abs() < 1e-12)),
                    "h = {h:e}"
                );
                let k = lyap(a.as_ref(), q.as_ref()).unwrap();
                let e = rel_err(qd, k.as_ref());
                assert!(
                    e < 1e-10,
                    "h = {h:e}: Q_d off the stationary covariance by {e:e}"
                );
            }
            Err(e) => assert!(
                matches!(e, Error::NonFinite { .. } | Error::IllConditioned { .. }),
                "h = {h:e}: {e}"
            ),
        }
    }
}

#[test]
fn a_stable_graded_matrix_is_not_reported_singular() {
    let a = mat![[-1.0, 1e150], [1e-150, -2.0]];
    let q = Mat::<f64>::identity(2, 2);
    for method in [LyapunovMethod::Direct, LyapunovMethod::BartelsStewart] {
        let x = solve_with(method, &a, &q);
        let be = lyap_backward_error(&a, &q, &x, 1.0, 1.0);
        assert!(be < 1e-14, "{method:?}: {be:e}");
    }
    let x = lyap(a.as_ref(), q.as_ref()).unwrap();
    // The balanced equation Â = [[−1, 1], [1, −2]] with Q̂ = D⁻¹ D⁻¹ ...: check the residual
    // in the balanced coordinates D = diag(1e75, 1e−75).
    let d = [1e75, 1e-75];
    let ah = mat![[-1.0, 1.0], [1.0, -2.0]];
    let xh = Mat::from_fn(2, 2, |i, j| x[(i, j)] / (d[i] * d[j]));
    let qh = Mat::from_fn(2, 2, |i, j| q[(i, j)] / (d[i] * d[j]));
    let r = &ah * &xh + &xh * ah.transpose() + &qh;
    let be = fro(r.as_ref()) / (2.0 * fro(ah.as_ref()) * fro(xh.as_ref()) + fro(qh.as_ref()));
    assert!(be < 1e-14, "balanced residual {be:e}");
}

#[test]
fn messages_name_the_right_argument_and_value() {
    let a = mat![[-1.0, 0.0], [0.0, -2.0]];
    // A NaN in B blames B.
    let err = sylvester(
        a.as_ref(),
        mat![[f64::NAN]].as_ref(),
        mat![[1.0], [1.0]].as_ref(),
    )
    .unwrap_err();
    assert!(
        matches!(err, Error::NonFinite { what, .. } if what.contains("B of the Sylvester")),
        "{err}"
    );
    let err = sylvester(
        mat![[f64::NAN]].as_ref(),
        a.as_ref(),
        mat![[1.0, 1.0]].as_ref(),
    )
    .unwrap_err();
    assert!(
        matches!(err, Error::NonFinite { what, .. } if what.contains("A of the Sylvester")),
        "{err}"
    );
    // Q(1, 1) = +inf is reported as +inf (not the sign-flipped −inf), for both methods.
    let q = mat![[1.0, 0.0], [0.0, f64::INFINITY]];
    for method in [LyapunovMethod::Direct, LyapunovMethod::BartelsStewart] {
        let mut s = Lyapunov::with_method(2, method).unwrap();
        s.factor(a.as_ref()).unwrap();
        let mut x = Mat::zeros(2, 2);
        let err = s.solve(q.as_ref(), x.as_mut()).unwrap_err();
        assert!(
            matches!(err, Error::NonFinite { value, row: 1, col: 1, .. } if value == f64::INFINITY),
            "{method:?}: {err}"
        );
        assert!(!err.to_string().contains("-inf"), "{err}");
    }
    let err = lyap(a.as_ref(), q.as_ref()).unwrap_err();
    assert!(!err.to_string().contains("-inf"), "{err}");
}

#[test]
fn a_hurwitz_rational_spectrum_with_a_tiny_coefficient_is_stable() {
    use randvib::excitation::{Convention, RationalSpectrum};
    // d(s) = 1 + s + 1e−300 s²: roots −1 and about −1e300, both stable.
    let s = RationalSpectrum::new(
        1.0,
        &[1.0],
        &[1.0, 1.0, 1e-300],
        Convention::TWO_SIDED_ANGULAR,
    );
    assert!(s.is_ok(), "{:?}", s.err());
    // d(s) = 1e−300 + s: root −1e−300, stable.
    let s = RationalSpectrum::new(1.0, &[1.0], &[1e-300, 1.0], Convention::TWO_SIDED_ANGULAR);
    assert!(s.is_ok(), "{:?}", s.err());
    // A root at +1 is still rejected.
    let s = RationalSpectrum::new(1.0, &[1.0], &[-1.0, 1.0], Convention::TWO_SIDED_ANGULAR);
    assert!(matches!(s, Err(Error::Unstable { .. })));
}

#[test]
fn solve_with_info_reports_conditioning() {
    // Well conditioned after balancing, badly scaled before.
    let cases = reference_cases();
    for (n, seed, _) in cases.iter().filter(|c| [4usize, 24].contains(&c.0)) {
        let (a, q) = badly_scaled(*n, *seed);
        for method in [LyapunovMethod::Auto, LyapunovMethod::BartelsStewart] {
            let mut s = Lyapunov::with_method(*n, method).unwrap();
            s.factor(a.as_ref()).unwrap();
            let mut x = Mat::zeros(*n, *n);
            let info = s.solve_with_info(q.as_ref(), x.as_mut()).unwrap();
            assert!(
                info.balanced && info.reliable,
                "n = {n} {method:?}: {info:?}"
            );
            assert!(
                info.condition_estimate > 1.0 && info.condition_estimate < 1e4,
                "{info:?}"
            );
            assert!(info.residual < 1e-14, "{info:?}");
        }
    }
    // A nearly singular equation (eigenvalues ±(1e−12)) is flagged unreliable, invariant
    // under scaling of the equation.
    for scale in [1.0, 1e-200, 1e200] {
        let a = mat![
            [1e-12 * scale, 0.0, 0.0],
            [0.0, -1e-12 * scale, 0.0],
            [0.0, 0.0, -scale]
        ];
        let a = Mat::from_fn(3, 3, |i, j| {
            a[(i, j)] + if i < j { 0.5 * scale } else { 0.0 }
        });
        let mut s = Lyapunov::with_method(3, LyapunovMethod::BartelsStewart).unwrap();
        match s.factor(a.as_ref()) {
            Err(Error::SingularEquation { .. }) => {}
            Err(e) => panic!("{e}"),
            Ok(()) => {
                let mut x = Mat::zeros(3, 3);
                let info = s
                    .solve_with_info(Mat::<f64>::identity(3, 3).as_ref(), x.as_mut())
                    .unwrap();
                assert!(
                    !info.reliable && info.condition_estimate > 1e11,
                    "{scale:e}: {info:?}"
                );
            }
        }
    }
}
