//! The profile-per-path Monte Carlo allocates nothing per step: the suite's counting allocator
//! sees the same number of heap allocations for a run of 200 steps as for one of 2,000 (the
//! work buffers are set up once per batch of paths, before its first step).

use faer::Mat;
use randvib::excitation::{IrregularityLevel, OreB176, SinusoidalSpeed};
use randvib::monte_carlo::ProfileMonteCarlo;
use randvib::vehicles::RailVehicle;

use crate::counting::thread_allocations;

fn rail(steps: usize) -> ProfileMonteCarlo {
    let filter = OreB176::paper(IrregularityLevel::High).shaping_filter();
    let vehicle = RailVehicle::passenger();
    let s = vehicle.structure();
    let rows = vehicle.catalogue();
    let mut c = Mat::<f64>::zeros(rows.len(), rows[0].1.len());
    for (i, (_, r)) in rows.iter().enumerate() {
        for (j, &x) in r.iter().enumerate() {
            c[(i, j)] = x;
        }
    }
    ProfileMonteCarlo::new(
        &filter,
        &SinusoidalSpeed::paper(),
        &vehicle.parameters().offsets(),
        s.a(),
        s.e(),
        c.as_ref(),
        1e-3,
        steps,
        100,
    )
    .unwrap()
}

#[test]
fn profile_monte_carlo_allocates_nothing_per_step() {
    // One worker thread: the same batches run in the same order every time.
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let (short, long) = (rail(200), rail(2000));
    let count = |mc: &ProfileMonteCarlo| {
        // `install` runs the closure on the pool's only worker, where the run's batches run
        // too: that thread's count is the run's.
        pool.install(|| {
            assert_eq!(rayon::current_num_threads(), 1);
            assert_eq!(rayon::current_thread_index(), Some(0));
            // Warm-up: the pool's and the sampler's one-time set-up.
            mc.run(64, 1).unwrap();
            let mut run = None;
            let n = thread_allocations(|| run = Some(mc.run(64, 1).unwrap()));
            drop(run);
            n
        })
    };
    let (a, b) = (count(&short), count(&long));
    eprintln!("allocations per run of 64 paths: {a} (200 steps), {b} (2,000 steps)");
    assert!(a > 0, "the counter must see the run's set-up");
    assert_eq!(a, b, "allocations grow with the number of steps");
}
