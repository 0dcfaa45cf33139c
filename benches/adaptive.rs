//! Adaptive covariance propagation (sixth-order Magnus, embedded fourth-order error estimate):
//!
//! - `adaptive/paper_X_zero`, `adaptive/paper_F_zero`: the paper's whole 120 s run (model X
//!   or F, K(0) = 0) at the example's default tolerances `rtol = 1e-7`, `atol = 1e-14`
//!   (which meet 1e-6 relative on every output for t ≥ 1 s, see tests/suite/adaptive.rs), observed
//!   every 0.5 s like `examples/paper.rs`;
//! - `adaptive/ltv/{6,50,200}`: a seeded random stable time-varying system over 10 s at
//!   `rtol = 1e-6`, `atol = 1e-12`, K(0) = 0, observed at the end (within 1e-6 of a
//!   fixed-step reference: `ltv_bench_problem_meets_its_tolerance` in tests/suite/adaptive.rs;
//!   n = 200 runs through faer's level-3 products, `n > 16`).
//!
//! Compare with `paper_run/*` (fixed steps) and `benches/reference/scipy_dop853.py`.

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use faer::Mat;
use randvib::covariance::{AdaptiveMagnus, AdaptiveOptions, Schedule};
use randvib::excitation::{IrregularityLevel, MovingInput};
use randvib::vehicles::paper_case;
use std::hint::black_box;
use std::time::Duration;

#[path = "../tests/suite/common/mod.rs"]
mod common;

/// `A(t) = A₀ + 0.5 sin(t) E` (A₀ skew part minus the identity, so stable), `B` one column
/// (`common::Wobbling`, seeded per size).
fn ltv(n: usize) -> common::Wobbling {
    common::Wobbling::new(n, common::WOBBLING_SEED ^ n as u64, 0.5, false)
}

fn half_seconds(t_end: f64) -> Vec<f64> {
    (0..=(2.0 * t_end) as usize)
        .map(|i| 0.5 * i as f64)
        .collect()
}

fn bench_adaptive(c: &mut Criterion) {
    let mut group = c.benchmark_group("adaptive");
    group.sample_size(10);
    group.warm_up_time(Duration::from_millis(500));
    group.measurement_time(Duration::from_secs(4));
    let paper_options = AdaptiveOptions::new(1e-7, 1e-14);
    for (id, model) in [
        ("paper_X_zero", MovingInput::Exact),
        ("paper_F_zero", MovingInput::Frozen),
    ] {
        let system = paper_case(model, IrregularityLevel::Low).unwrap();
        let schedule = Schedule::Times(half_seconds(120.0));
        group.bench_function(id, |b| {
            b.iter(|| {
                let mut k = Mat::<f64>::zeros(6, 6);
                let mut last = 0.0;
                AdaptiveMagnus::new(&system)
                    .unwrap()
                    .propagate(
                        black_box(&system),
                        0.0,
                        120.0,
                        k.as_mut(),
                        &schedule,
                        &paper_options,
                        |_, _, k| last = k[(0, 0)],
                    )
                    .unwrap();
                last
            })
        });
    }
    let ltv_options = AdaptiveOptions::new(1e-6, 1e-12);
    for n in [6usize, 50, 200] {
        let system = ltv(n);
        group.bench_with_input(BenchmarkId::new("ltv", n), &n, |b, &n| {
            b.iter(|| {
                let mut k = Mat::<f64>::zeros(n, n);
                AdaptiveMagnus::new(&system)
                    .unwrap()
                    .propagate(
                        black_box(&system),
                        0.0,
                        10.0,
                        k.as_mut(),
                        &Schedule::End,
                        &ltv_options,
                        |_, _, _| {},
                    )
                    .unwrap();
                k[(0, 0)]
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench_adaptive);
criterion_main!(benches);
