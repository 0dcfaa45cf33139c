//! Distributed Monte Carlo without MPI: the paths partitioned over simulated ranks, each
//! rank's ensemble sent through its byte form, merged in rank order, equal bit for bit to the
//! single-process run for any rank count (the MPI entry points move the same bytes).

use faer::{Mat, mat};
use randvib::monte_carlo::{Ensemble, LANES, MonteCarlo, PathStatistics};
use randvib::{Error, StateSpace};
use std::f64::consts::PI;

fn sdof(omega: f64, zeta: f64) -> StateSpace {
    StateSpace::new(
        mat![[0.0, 1.0], [-omega * omega, -2.0 * zeta * omega]],
        mat![[0.0], [1.0]],
        mat![[2.0 * PI * 0.05]],
    )
    .unwrap()
}

fn config(paths: usize) -> MonteCarlo {
    MonteCarlo::new(0.0, 2.0, 0.01, paths)
        .unwrap()
        .with_seed(2024)
        .with_observation_times(&[0.0, 0.25, 1.0, 1.37, 2.0])
        .unwrap()
        .with_path_statistics(
            PathStatistics::new()
                .crossings(0, 0.05, 4)
                .first_passage(0, 0.1, true)
                .maximum(1)
                .rainflow(0, 3.0, 1.0),
        )
        .unwrap()
}

/// Runs `ranks` simulated ranks: partition, compute, bytes, merge in rank order.
fn simulated(mc: &MonteCarlo, sys: &StateSpace, c: &Mat<f64>, ranks: usize) -> Ensemble {
    let parts: Vec<Ensemble> = (0..ranks)
        .map(|r| {
            let e = mc.run_rank(sys, c, r, ranks).unwrap();
            let back = mc.ensemble_from_bytes(c.nrows(), &e.to_bytes()).unwrap();
            assert_eq!(back, e, "byte form round-trips");
            back
        })
        .collect();
    mc.merge_ranks(&parts).unwrap()
}

fn assert_bits(a: &Ensemble, b: &Ensemble, what: &str) {
    assert_eq!(a.paths(), b.paths(), "{what}");
    for (sa, sb) in a.snapshots().iter().zip(b.snapshots()) {
        for (ma, mb) in sa.outputs().iter().zip(sb.outputs()) {
            assert_eq!(ma.count(), mb.count(), "{what}");
            for (x, y) in [
                (ma.mean(), mb.mean()),
                (ma.variance(), mb.variance()),
                (ma.skewness(), mb.skewness()),
                (ma.kurtosis(), mb.kurtosis()),
            ] {
                assert_eq!(x.to_bits(), y.to_bits(), "{what} at t = {}", sa.time());
            }
        }
    }
    assert_eq!(a.path_statistics(), b.path_statistics(), "{what}");
}

#[test]
fn merged_ranks_are_bit_identical_to_one_run() {
    let sys = sdof(2.0 * PI, 0.1);
    let c = Mat::<f64>::identity(2, 2);
    for paths in [1, 31, 32, 100, 1000] {
        let mc = config(paths);
        let whole = mc.run(&sys, &c).unwrap();
        for ranks in [1, 2, 3, 4, 7] {
            let merged = simulated(&mc, &sys, &c, ranks);
            assert_bits(&merged, &whole, &format!("{paths} paths on {ranks} ranks"));
            assert_eq!(merged, whole);
        }
    }
}

#[test]
fn thread_count_and_paths_in_flight_do_not_change_a_bit() {
    let sys = sdof(3.0, 0.2);
    let c = Mat::<f64>::identity(2, 2);
    let mc = config(700);
    let whole = mc.run(&sys, &c).unwrap();
    for threads in [1, 3] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let e = pool.install(|| simulated(&mc, &sys, &c, 4));
        assert_bits(&e, &whole, &format!("{threads} threads"));
    }
    for in_flight in [32, 96, 256] {
        let e = mc
            .clone()
            .with_paths_in_flight(in_flight)
            .unwrap()
            .run(&sys, &c)
            .unwrap();
        assert_bits(&e, &whole, &format!("{in_flight} paths in flight"));
    }
}

#[test]
fn aligned_shards_merge_exactly_in_either_order() {
    let sys = sdof(2.0 * PI, 0.1);
    let c = Mat::<f64>::identity(2, 2);
    let mc = config(300);
    let whole = mc.run(&sys, &c).unwrap();
    let a = mc.run_paths(&sys, &c, 0..3 * LANES).unwrap();
    let b = mc.run_paths(&sys, &c, 3 * LANES..7 * LANES).unwrap();
    let z = mc.run_paths(&sys, &c, 7 * LANES..300).unwrap();
    let mut fwd = a.clone();
    fwd.merge(&b).unwrap();
    fwd.merge(&z).unwrap();
    assert_bits(&fwd, &whole, "in order");
    let mut back = z.clone();
    back.merge(&b).unwrap();
    back.merge(&a).unwrap();
    assert_bits(&back, &whole, "reverse order");
}

#[test]
fn partition_covers_the_paths_in_whole_batches() {
    let mc = config(1000);
    for ranks in 1..=9 {
        let mut next = 0;
        for r in 0..ranks {
            let p = mc.rank_paths(r, ranks).unwrap();
            assert_eq!(p.start, next);
            assert!(p.start.is_multiple_of(LANES));
            next = p.end;
        }
        assert_eq!(next, 1000);
    }
    assert!(matches!(
        mc.rank_paths(0, 0),
        Err(Error::NonPositive { .. })
    ));
    assert!(matches!(mc.rank_paths(3, 3), Err(Error::OutOfRange { .. })));
    // Bytes of another configuration or truncated bytes are typed errors.
    let sys = sdof(2.0 * PI, 0.1);
    let c = Mat::<f64>::identity(2, 2);
    let bytes = mc.run_rank(&sys, &c, 0, 8).unwrap().to_bytes();
    assert!(matches!(
        mc.ensemble_from_bytes(2, &bytes[..bytes.len() - 1]),
        Err(Error::Distributed { .. })
    ));
    assert!(matches!(
        mc.ensemble_from_bytes(1, &bytes),
        Err(Error::Distributed { .. })
    ));
    let other = MonteCarlo::new(0.0, 2.0, 0.01, 10).unwrap();
    assert!(other.ensemble_from_bytes(2, &bytes).is_err());
}
