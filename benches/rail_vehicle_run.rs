//! The four-axle railway vehicle (Padé wheelbase delays, 66 states: 20 structure, 2 filter,
//! 44 delay) over the paper's 120 s variable-speed run on ORE B176 high-level track,
//! covariance propagation only, and the profile-per-path Monte Carlo check.
//! Ids: `rail_vehicle_run/cascade` (`CascadeExponential`, fixed step `CASCADE_DT`, refined
//! `START_SUBSTEPS`-fold before `START_UNTIL` as in `examples/rail_vehicle.rs`),
//! `rail_vehicle_run/adaptive` (Magnus-6, rtol 1e-6), `rail_vehicle_run/crank-nicolson`
//! (fixed step `CN_DT`), `rail_vehicle_run/monte-carlo-256` (256 paths at dt = 1 ms; the
//! 4,000-path figure scales linearly), `rail_vehicle_run/two-rails-cascade` (the
//! `TwoRailVehicle` with roll on level and cross-level, 127 states, the same cascade run).
//! The adaptive and Crank–Nicolson runs take minutes (docs/benchmarks.md); run them alone
//! with a filter.

use criterion::{Criterion, criterion_group, criterion_main};
use randvib::covariance::{
    AdaptiveOptions, CascadeExponential, CrankNicolson, StartUp, SubSteps, propagate,
    propagate_adaptive,
};
use randvib::excitation::{
    CrossLevelForm, DelayOptions, IrregularityLevel, OreB176, OreB176Rails, Sidedness,
    SinusoidalSpeed,
};
use randvib::monte_carlo::ProfileMonteCarlo;
use randvib::time::{Schedule, TimeGrid};
use randvib::vehicles::{MultiAxleModel, RailVehicle, TwoRailVehicle};
use std::time::Duration;

/// Crank–Nicolson step that meets 1e-6 relative on the outputs against the adaptive run
/// (docs/benchmarks.md).
const CN_DT: f64 = 2e-3;

/// Cascade step (docs/benchmarks.md: its error on the outputs against a fine reference).
const CASCADE_DT: f64 = 0.1;

/// The start-up refinement of the cascade run (docs/benchmarks.md: with it the run meets 1e-6
/// from the first observation on).
const START_UNTIL: f64 = 2.0;
const START_SUBSTEPS: usize = 16;

fn model() -> (RailVehicle, MultiAxleModel<SinusoidalSpeed>) {
    let vehicle = RailVehicle::passenger();
    let track = OreB176::paper(IrregularityLevel::High);
    let m = vehicle
        .on_track(&track, SinusoidalSpeed::paper(), DelayOptions::new())
        .unwrap();
    (vehicle, m)
}

fn bench(c: &mut Criterion) {
    let (vehicle, m) = model();
    let k0 = m.initial_covariance().unwrap();
    let mut group = c.benchmark_group("rail_vehicle_run");
    group.sample_size(10);
    group.warm_up_time(Duration::from_millis(500));
    group.measurement_time(Duration::from_secs(5));
    group.bench_function("cascade", |b| {
        b.iter(|| {
            let mut k = k0.clone();
            let grid = TimeGrid::spanning(0.0, 120.0, CASCADE_DT).unwrap();
            let split = 2 * vehicle.structure().coordinate_count();
            let mut s = SubSteps::new(
                CascadeExponential::new(&m, split).unwrap(),
                StartUp::new(START_UNTIL, START_SUBSTEPS).unwrap(),
            );
            propagate(&m, &mut s, &grid, k.as_mut(), &Schedule::End, |_, _, _| {}).unwrap();
            k[(0, 0)]
        })
    });
    group.bench_function("adaptive", |b| {
        b.iter(|| {
            let mut k = k0.clone();
            propagate_adaptive(
                &m,
                0.0,
                120.0,
                k.as_mut(),
                &Schedule::End,
                &AdaptiveOptions::new(1e-6, 1e-14),
                |_, _, _| {},
            )
            .unwrap();
            k[(0, 0)]
        })
    });
    group.bench_function("crank-nicolson", |b| {
        b.iter(|| {
            let mut k = k0.clone();
            let grid = TimeGrid::spanning(0.0, 120.0, CN_DT).unwrap();
            let mut cn = CrankNicolson::new(&m).unwrap();
            propagate(&m, &mut cn, &grid, k.as_mut(), &Schedule::End, |_, _, _| {}).unwrap();
            k[(0, 0)]
        })
    });
    let two = TwoRailVehicle::passenger()
        .on_track(
            &OreB176::paper(IrregularityLevel::High),
            &OreB176Rails::cross_level(IrregularityLevel::High, Sidedness::TwoSided),
            CrossLevelForm::Angle {
                half_gauge: OreB176Rails::HALF_GAUGE,
            },
            SinusoidalSpeed::paper(),
            DelayOptions::new(),
        )
        .unwrap();
    let k2 = two.initial_covariance().unwrap();
    group.bench_function("two-rails-cascade", |b| {
        b.iter(|| {
            let mut k = k2.clone();
            let grid = TimeGrid::spanning(0.0, 120.0, CASCADE_DT).unwrap();
            let split = 2 * two.structure().coordinate_count();
            let mut s = SubSteps::new(
                CascadeExponential::new(&two, split).unwrap(),
                StartUp::new(START_UNTIL, START_SUBSTEPS).unwrap(),
            );
            propagate(
                &two,
                &mut s,
                &grid,
                k.as_mut(),
                &Schedule::End,
                |_, _, _| {},
            )
            .unwrap();
            k[(0, 0)]
        })
    });
    let s = vehicle.structure();
    let cm = m.catalogue_rows();
    let mc = ProfileMonteCarlo::new(
        m.input().filter(),
        &SinusoidalSpeed::paper(),
        &vehicle.parameters().offsets(),
        s.a(),
        s.e(),
        cm.as_ref(),
        1e-3,
        120_000,
        500,
    )
    .unwrap();
    group.bench_function("monte-carlo-256", |b| {
        b.iter(|| mc.run(256, 1).unwrap().std(1, 0))
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
