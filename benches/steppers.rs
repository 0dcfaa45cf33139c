//! One covariance step of a system whose `A` changes every step, for every stepper:
//! `cn_step/{n}` (Crank–Nicolson) and `exp_step/{n}` (exponential), n ∈ {6, 12, 50, 200}.
//! `mean_step/{n}` times the trapezoidal mean step for comparison.

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use faer::Mat;
use randvib::covariance::{CovarianceSolver, CrankNicolson, Exponential};
use randvib::mean::{MeanSolver, Trapezoidal};
use std::hint::black_box;
use std::time::Duration;

#[path = "../tests/suite/common/mod.rs"]
mod common;

use common::Wobbling;

/// `A(t) = A₀ + 0.1 sin(t) E` with forcing `cos(t)`: a stable system whose drift changes at
/// every step (`common::Wobbling`).
fn wobbling(n: usize) -> Wobbling {
    Wobbling::new(n, common::WOBBLING_SEED, 0.1, true)
}

fn bench_steppers(c: &mut Criterion) {
    let h = 1e-3;
    for (name, make) in [
        (
            "cn_step",
            (|s: &Wobbling| {
                Box::new(CrankNicolson::new(s).unwrap()) as Box<dyn CovarianceSolver<Wobbling>>
            }) as fn(&Wobbling) -> Box<dyn CovarianceSolver<Wobbling>>,
        ),
        ("exp_step", |s: &Wobbling| {
            Box::new(Exponential::new(s).unwrap()) as Box<dyn CovarianceSolver<Wobbling>>
        }),
    ] {
        let mut group = c.benchmark_group(name);
        group.warm_up_time(Duration::from_millis(500));
        group.measurement_time(Duration::from_secs(2));
        for n in [6usize, 12, 50, 200] {
            if n == 200 {
                group.sample_size(10);
            }
            let sys = wobbling(n);
            let mut solver = make(&sys);
            let mut k = Mat::<f64>::zeros(n, n);
            let mut t = 0.0;
            group.bench_with_input(BenchmarkId::from_parameter(n), &n, |bch, _| {
                bch.iter(|| {
                    solver.step(black_box(&sys), t, h, k.as_mut()).unwrap();
                    t += h;
                })
            });
        }
        group.finish();
    }
    let mut group = c.benchmark_group("mean_step");
    group.warm_up_time(Duration::from_millis(500));
    group.measurement_time(Duration::from_secs(1));
    for n in [6usize, 50] {
        let sys = wobbling(n);
        let mut solver = Trapezoidal::new(&sys).unwrap();
        let mut m = faer::Col::<f64>::zeros(n);
        let mut t = 0.0;
        group.bench_with_input(BenchmarkId::from_parameter(n), &n, |bch, _| {
            bch.iter(|| {
                solver.step(black_box(&sys), t, h, m.as_mut()).unwrap();
                t += h;
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench_steppers);
criterion_main!(benches);
