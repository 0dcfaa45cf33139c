//! Monte Carlo path statistics allocate nothing per step: the extra allocations of a run with
//! path statistics over the same run without them do not grow with the number of steps.

use randvib::StateSpace;
use randvib::faer::mat;
use randvib::monte_carlo::{MonteCarlo, PathStatistics};
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

// SAFETY: forwards to the system allocator; the counter is a plain atomic.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        // SAFETY: same contract as the caller's.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations(f: impl FnOnce()) -> usize {
    let before = ALLOCATIONS.load(Ordering::SeqCst);
    f();
    ALLOCATIONS.load(Ordering::SeqCst) - before
}

#[test]
fn path_statistics_allocate_nothing_per_step() {
    let sys = StateSpace::new(
        mat![[0.0, 1.0], [-4.0, -0.2]],
        mat![[0.0], [1.0]],
        mat![[1.0]],
    )
    .unwrap();
    let c = mat![[1.0, 0.0], [0.0, 1.0]];
    let stats = PathStatistics::new()
        .crossings(0, 0.3, 4)
        .first_passage(0, 0.5, true)
        .maximum(1)
        .rainflow(0, 3.0, 1.0);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let extra = |t_end: f64| {
        let plain = MonteCarlo::new(0.0, t_end, 0.01, 64).unwrap();
        let with = plain.clone().with_path_statistics(stats.clone()).unwrap();
        pool.install(|| {
            // Warm-up (thread-local caches, the ziggurat tables).
            plain.run(&sys, &c).unwrap();
            let a = allocations(|| {
                plain.run(&sys, &c).unwrap();
            });
            let b = allocations(|| {
                with.run(&sys, &c).unwrap();
            });
            b as i64 - a as i64
        })
    };
    let (short, long) = (extra(5.0), extra(40.0));
    assert!(short >= 0);
    assert_eq!(
        short, long,
        "extra allocations: {short} for 500 steps, {long} for 4000"
    );
}
