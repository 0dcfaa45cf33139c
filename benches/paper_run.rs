//! The paper's whole run: 120 s of simulated time at dt = 1 ms (120,000 steps) of the
//! two-mass vehicle on ORE B176 track at variable speed, covariance propagation only.
//! Ids: `paper_run/crank-nicolson`, `paper_run/exponential`.

use criterion::{Criterion, criterion_group, criterion_main};
use faer::Mat;
use randvib::covariance::{CovarianceSolver, CrankNicolson, Exponential, propagate};
use randvib::excitation::{IrregularityLevel, MovingInput};
use randvib::time::{Schedule, TimeGrid};
use randvib::vehicles::{PaperModel, paper_case};
use std::time::Duration;

fn run(system: &PaperModel, solver: &mut dyn CovarianceSolver<PaperModel>) -> f64 {
    let grid = TimeGrid::spanning(0.0, 120.0, 1e-3).unwrap();
    let mut k = Mat::<f64>::zeros(6, 6);
    propagate(
        system,
        solver,
        &grid,
        k.as_mut(),
        &Schedule::End,
        |_, _, _| {},
    )
    .unwrap();
    k[(0, 0)]
}

fn bench_paper_run(c: &mut Criterion) {
    let system = paper_case(MovingInput::Exact, IrregularityLevel::Low).unwrap();
    let mut group = c.benchmark_group("paper_run");
    group.sample_size(10);
    group.warm_up_time(Duration::from_millis(500));
    group.measurement_time(Duration::from_secs(4));
    group.bench_function("crank-nicolson", |b| {
        b.iter(|| run(&system, &mut CrankNicolson::new(&system).unwrap()))
    });
    group.bench_function("exponential", |b| {
        b.iter(|| run(&system, &mut Exponential::new(&system).unwrap()))
    });
    group.finish();
}

criterion_group!(benches, bench_paper_run);
criterion_main!(benches);
