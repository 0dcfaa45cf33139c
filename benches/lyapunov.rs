//! Benches of the algebraic Lyapunov and Sylvester solvers.
//!
//! - `lyap/{n}`: `factor(A)` + `solve(Q)` of `A X + X Aᵀ + Q = 0` (automatic method choice);
//! - `sylvester/{n}`: `factor(A, B)` + `solve(C)` of `A X + X B + C = 0`;
//! - `lyap_factor_solve_cn/6`: the Crank–Nicolson covariance step's equation, `N K + K Nᵀ = R`
//!   with `N = (I − hA)/2` and a fresh `A` every iteration (generation not timed);
//! - `lyap_method/{direct,schur}/{n}`: both methods for small `n`, to locate the crossover
//!   recorded in `randvib::lyapunov::DIRECT_AUTO_MAX`.
//!
//! The matrices are those of `benches/reference/scipy_lyap.py`, which times SciPy on them.

use criterion::{BatchSize, BenchmarkId, Criterion, criterion_group, criterion_main};
use randvib::faer::Mat;
use randvib::lyapunov::{Lyapunov, LyapunovMethod, Sylvester};
use std::hint::black_box;
use std::time::Duration;

#[path = "../tests/suite/common/mod.rs"]
mod common;

use common::SplitMix as SplitMix64;

/// (A, Q, B, C) as in the SciPy script: A stable, Q = G Gᵀ, B stable, C random (this crate
/// puts the known term on the left: `A X + X Aᵀ + Q = 0`, `A X + X B + C = 0`).
fn problem(n: usize) -> (Mat<f64>, Mat<f64>, Mat<f64>, Mat<f64>) {
    let mut rng = SplitMix64(n as u64);
    let a = rng.stable(n);
    let g = rng.matrix(n, n);
    let q = &g * g.transpose();
    let b = rng.stable(n);
    let c = rng.matrix(n, n);
    (a, q, b, c)
}

fn configure(
    group: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
    n: usize,
) {
    group.measurement_time(Duration::from_secs(2));
    group.warm_up_time(Duration::from_millis(500));
    group.sample_size(if n >= 200 {
        10
    } else if n >= 50 {
        30
    } else {
        100
    });
}

fn bench_lyap(cr: &mut Criterion) {
    let mut group = cr.benchmark_group("lyap");
    for n in [6usize, 12, 50, 200] {
        configure(&mut group, n);
        let (a, c, _, _) = problem(n);
        let mut solver = Lyapunov::new(n);
        let mut x = Mat::zeros(n, n);
        group.bench_function(BenchmarkId::from_parameter(n), |bch| {
            bch.iter(|| {
                solver.factor(black_box(a.as_ref())).unwrap();
                solver.solve(black_box(c.as_ref()), x.as_mut()).unwrap();
            })
        });
    }
    group.finish();
}

fn bench_sylvester(cr: &mut Criterion) {
    let mut group = cr.benchmark_group("sylvester");
    for n in [6usize, 12, 50, 200] {
        configure(&mut group, n);
        let (a, _, b, c) = problem(n);
        let mut solver = Sylvester::new(n, n);
        let mut x = Mat::zeros(n, n);
        group.bench_function(BenchmarkId::from_parameter(n), |bch| {
            bch.iter(|| {
                solver
                    .factor(black_box(a.as_ref()), black_box(b.as_ref()))
                    .unwrap();
                solver.solve(black_box(c.as_ref()), x.as_mut()).unwrap();
            })
        });
    }
    group.finish();
}

fn bench_cn(cr: &mut Criterion) {
    let mut group = cr.benchmark_group("lyap_factor_solve_cn");
    configure(&mut group, 6);
    let n = 6;
    let h = 1e-3;
    let mut rng = SplitMix64(2024);
    let g = rng.matrix(n, n);
    // N K + K Nᵀ = R is `solve(−R)` in the crate's convention.
    let minus_r = -(&g * g.transpose());
    let mut solver = Lyapunov::new(n);
    let mut k = Mat::zeros(n, n);
    group.bench_function(BenchmarkId::from_parameter(n), |bch| {
        bch.iter_batched(
            || {
                let a = rng.stable(n);
                Mat::from_fn(n, n, |i, j| 0.5 * (f64::from(i == j) - h * a[(i, j)]))
            },
            |nmat| {
                solver.factor(nmat.as_ref()).unwrap();
                solver.solve(minus_r.as_ref(), k.as_mut()).unwrap();
            },
            BatchSize::SmallInput,
        )
    });
    group.finish();
}

fn bench_methods(cr: &mut Criterion) {
    let mut group = cr.benchmark_group("lyap_method");
    for n in [2usize, 3, 4, 5, 6, 7, 8, 10, 12] {
        configure(&mut group, n);
        let (a, c, _, _) = problem(n);
        let mut x = Mat::zeros(n, n);
        for (name, method) in [
            ("direct", LyapunovMethod::Direct),
            ("schur", LyapunovMethod::BartelsStewart),
        ] {
            let mut solver = Lyapunov::with_method(n, method).unwrap();
            group.bench_function(BenchmarkId::new(name, n), |bch| {
                bch.iter(|| {
                    solver.factor(black_box(a.as_ref())).unwrap();
                    solver.solve(black_box(c.as_ref()), x.as_mut()).unwrap();
                })
            });
        }
    }
    group.finish();
}

criterion_group!(
    benches,
    bench_lyap,
    bench_sylvester,
    bench_cn,
    bench_methods
);
criterion_main!(benches);
