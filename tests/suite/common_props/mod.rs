//! Shared generators and checks of the property suites (`tests/suite/properties.rs`,
//! `tests/suite/properties_kernels.rs`).
//!
//! Cases are drawn from a fixed seed, so `cargo test` is reproducible; set
//! `RANDVIB_PROP_SEED=<u64>` for another draw and `RANDVIB_PROP_SWEEP=<factor>` to multiply
//! the number of cases (the long sweep, e.g. `RANDVIB_PROP_SWEEP=40 cargo test --release
//! --test suite properties:: --test suite properties_kernels::`).

#![allow(dead_code)]

use faer::linalg::solvers::{DenseSolveCore, Solve};
use faer::{Mat, MatRef};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};

/// A runner configuration with `cases` cases (times the sweep factor), a fixed seed and no
/// failure files.
pub fn config(cases: u32) -> Config {
    let factor: u32 = std::env::var("RANDVIB_PROP_SWEEP")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1);
    let seed: u64 = std::env::var("RANDVIB_PROP_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(0x5EED_0010);
    Config {
        cases: cases.saturating_mul(factor.max(1)),
        rng_seed: RngSeed::Fixed(seed),
        failure_persistence: None,
        max_shrink_iters: 256,
        ..Config::default()
    }
}

/// `u · 10^e`, `u` uniform in `[-1, 1]`, `e` uniform in `[-spread, spread]`.
pub fn entry(spread: i32) -> impl Strategy<Value = f64> {
    (-1.0f64..=1.0, -spread..=spread).prop_map(|(u, e)| u * 10f64.powi(e))
}

/// An `r × c` matrix of [`entry`]s times `scale`.
pub fn matrix(r: usize, c: usize, spread: i32, scale: f64) -> impl Strategy<Value = Mat<f64>> {
    prop::collection::vec(entry(spread), r * c)
        .prop_map(move |v| Mat::from_fn(r, c, |i, j| scale * v[i + j * r]))
}

/// A random state-space triple `(A, B, W)`: `n ≤ 4` states, `m ≤ 2` noise inputs, `A`'s
/// entries of size `10^sa` spread over `10^±spread`, optionally shifted to be (more) stable,
/// `B` of size `10^sb`, `W = G Gᵀ` positive semidefinite.
#[derive(Clone, Debug)]
pub struct RandomSystem {
    pub a: Mat<f64>,
    pub b: Mat<f64>,
    pub w: Mat<f64>,
    /// `‖A‖₁`.
    pub norm_a: f64,
}

pub fn system(max_exp: i32, spread: i32) -> impl Strategy<Value = RandomSystem> {
    (
        1usize..=4,
        1usize..=2,
        -max_exp..=max_exp,
        -max_exp..=max_exp,
        any::<bool>(),
    )
        .prop_flat_map(move |(n, m, ea, eb, shift)| {
            let (sa, sb) = (10f64.powi(ea), 10f64.powi(eb));
            (
                matrix(n, n, spread, sa),
                matrix(n, m, spread, sb),
                matrix(m, m, 0, 1.0),
            )
                .prop_map(move |(mut a, b, g)| {
                    if shift {
                        let s = norm1(a.as_ref());
                        for i in 0..n {
                            a[(i, i)] -= s;
                        }
                    }
                    let w = &g * g.transpose();
                    let w = Mat::from_fn(m, m, |i, j| 0.5 * (w[(i, j)] + w[(j, i)]));
                    RandomSystem {
                        norm_a: norm1(a.as_ref()),
                        a,
                        b,
                        w,
                    }
                })
        })
}

/// A random covariance `L Lᵀ` of dimension `n`, rank `≤ n`, of size `10^e`.
pub fn covariance(n: usize, max_exp: i32) -> impl Strategy<Value = Mat<f64>> {
    (1usize..=n.max(1), -max_exp..=max_exp).prop_flat_map(move |(r, e)| {
        matrix(n, r, 1, 10f64.powi(e)).prop_map(move |l| {
            let k = &l * l.transpose();
            Mat::from_fn(n, n, |i, j| 0.5 * (k[(i, j)] + k[(j, i)]))
        })
    })
}

/// `‖M‖₁` (largest absolute column sum).
pub fn norm1(m: MatRef<'_, f64>) -> f64 {
    (0..m.ncols())
        .map(|j| (0..m.nrows()).map(|i| m[(i, j)].abs()).sum::<f64>())
        .fold(0.0, f64::max)
}

/// Largest absolute entry.
pub fn max_abs(m: MatRef<'_, f64>) -> f64 {
    let mut s = 0.0f64;
    for j in 0..m.ncols() {
        for i in 0..m.nrows() {
            s = s.max(m[(i, j)].abs());
        }
    }
    s
}

/// Frobenius norm.
pub fn fro(m: MatRef<'_, f64>) -> f64 {
    m.norm_l2()
}

/// Whether every entry is finite.
pub fn all_finite(m: MatRef<'_, f64>) -> bool {
    (0..m.ncols()).all(|j| (0..m.nrows()).all(|i| m[(i, j)].is_finite()))
}

/// An `Ok` covariance must be finite, symmetric, with variances `≥ −10⁻¹² d` and
/// correlations within ±1 (the positivity guard's conditions, with slack for round-off).
pub fn check_covariance(what: &str, k: MatRef<'_, f64>) -> Result<(), TestCaseError> {
    prop_assert!(all_finite(k), "{what}: non-finite Ok {k:?}");
    let n = k.nrows();
    let d = (0..n).map(|i| k[(i, i)]).fold(0.0, f64::max);
    let scale = max_abs(k);
    for i in 0..n {
        prop_assert!(k[(i, i)] >= -1e-12 * d, "{what}: negative variance {k:?}");
        for j in 0..n {
            prop_assert!(
                (k[(i, j)] - k[(j, i)]).abs() <= 1e-10 * scale,
                "{what}: asymmetric {k:?}"
            );
        }
    }
    for i in 0..n {
        for j in 0..i {
            let bound = (k[(i, i)].max(0.0) + 1e-11 * d) * (k[(j, j)].max(0.0) + 1e-11 * d);
            prop_assert!(
                k[(i, j)] * k[(i, j)] <= bound * (1.0 + 1e-9),
                "{what}: correlation beyond ±1 {k:?}"
            );
        }
    }
    Ok(())
}

/// An error's message must render and be non-empty (formatting a typed error never panics).
pub fn check_error(e: &randvib::Error) -> Result<(), TestCaseError> {
    let s = e.to_string();
    prop_assert!(!s.is_empty());
    Ok(())
}

/// `e^{M}` by scaling and squaring of a 30-term Taylor series: an independent, slow route
/// for moderate `‖M‖`.
pub fn expm_taylor(m: MatRef<'_, f64>) -> Mat<f64> {
    let n = m.nrows();
    let norm = norm1(m);
    let mut s = 0;
    while norm / 2f64.powi(s) > 0.25 {
        s += 1;
    }
    let ms = Mat::from_fn(n, n, |i, j| m[(i, j)] / 2f64.powi(s));
    let mut e = Mat::<f64>::identity(n, n);
    let mut term = Mat::<f64>::identity(n, n);
    for k in 1..30 {
        term = &term * &ms * faer::Scale(1.0 / k as f64);
        e += &term;
    }
    for _ in 0..s {
        e = &e * &e;
    }
    e
}

/// Solves the Kronecker form `(I ⊗ A + Bᵀ ⊗ I) vec X = −vec C` of `A X + X B + C = 0` by LU
/// with full pivoting; returns `X` and a condition number of the Kronecker matrix (`∞` if
/// singular).
pub fn sylvester_kron(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    c: MatRef<'_, f64>,
) -> (Mat<f64>, f64) {
    let (m, n) = (a.nrows(), b.nrows());
    let big = m * n;
    let k = Mat::from_fn(big, big, |r, s| {
        let (i, j) = (r % m, r / m);
        let (p, q) = (s % m, s / m);
        let mut v = 0.0;
        if j == q {
            v += a[(i, p)];
        }
        if i == p {
            v += b[(q, j)];
        }
        v
    });
    let rhs = Mat::from_fn(big, 1, |r, _| -c[(r % m, r / m)]);
    let lu = k.full_piv_lu();
    let x = lu.solve(&rhs);
    let inv = lu.inverse();
    let cond = fro(k.as_ref()) * fro(inv.as_ref());
    let cond = if cond.is_finite() {
        cond
    } else {
        f64::INFINITY
    };
    (Mat::from_fn(m, n, |i, j| x[(i + j * m, 0)]), cond)
}
