//! Monte Carlo path statistics allocate nothing per step: the extra allocations of a run with
//! path statistics over the same run without them do not grow with the number of steps.

use randvib::StateSpace;
use randvib::faer::mat;
use randvib::monte_carlo::{MonteCarlo, PathStatistics};

use crate::counting::thread_allocations;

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
        // The run's parallel work goes to the current rayon pool; in a one-thread pool all of
        // it runs on that pool's only worker, the thread that counts (checked), so the
        // per-thread count sees every allocation of the run and nothing else.
        pool.install(|| {
            assert_eq!(rayon::current_num_threads(), 1);
            assert_eq!(rayon::current_thread_index(), Some(0));
            // Warm-up (thread-local caches, the ziggurat tables).
            plain.run(&sys, &c).unwrap();
            let a = thread_allocations(|| {
                plain.run(&sys, &c).unwrap();
            });
            let b = thread_allocations(|| {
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

/// After the first record (and with room reserved), the reliability recorder allocates
/// nothing per record for a time-varying system with time-varying output rows (the paper's
/// vehicle, model X), with a fixed and with the pre-envelope bandwidth, from rest and from a
/// stationary start. The covariances recorded are the system's own (Crank–Nicolson at 1 ms
/// from the same start): the pre-envelope bandwidth refuses a `K` of another process.
#[test]
fn reliability_recorder_allocates_nothing_per_record() {
    use randvib::LinearSystem;
    use randvib::covariance::{
        CrankNicolson, Schedule, TimeGrid, propagate, stationary_covariance,
    };
    use randvib::excitation::{IrregularityLevel, MovingInput};
    use randvib::faer::Mat;
    use randvib::response::{
        Bandwidth, Barrier, ReliabilityRecorder, ReliabilityRequest, SnCurve, Start,
    };
    use randvib::vehicles::paper_case;
    let sys = paper_case(MovingInput::Exact, IrregularityLevel::High).unwrap();
    assert!(!sys.is_time_invariant());
    let n = sys.state_dim();
    // K(t) every 10 ms over 2 s, from rest and from the stationary covariance at t = 0.
    let history = |k0: Mat<f64>| {
        let mut k = k0;
        let mut out = Vec::new();
        propagate(
            &sys,
            &mut CrankNicolson::new(&sys).unwrap(),
            &TimeGrid::new(0.0, 1e-3, 2000).unwrap(),
            k.as_mut(),
            &Schedule::EverySteps(10),
            |_, _, k| out.push(k.to_owned()),
        )
        .unwrap();
        out
    };
    let from_rest = history(Mat::zeros(n, n));
    let stationary = history(stationary_covariance(&sys, 0.0).unwrap());
    let sn = SnCurve::new(5.0, 1e24).unwrap();
    let per_record = |records: usize| {
        let envelope = Bandwidth::Envelope {
            max_step: 2e-3,
            horizon: 10.0,
        };
        let reqs = vec![
            ReliabilityRequest::new(6, 0.9, Barrier::Double(0.9))
                .with_bandwidth(Bandwidth::Fixed(0.5)),
            ReliabilityRequest::new(6, 0.9, Barrier::Single(0.9)).with_bandwidth(envelope),
        ];
        let stationary_reqs = vec![
            ReliabilityRequest::new(1, 0.01, Barrier::Double(0.01))
                .with_bandwidth(envelope)
                .with_start(Start::Stationary)
                .with_fatigue(sn),
        ];
        let mut rec = ReliabilityRecorder::new(&sys, &sys, reqs).unwrap();
        let mut rec_st = ReliabilityRecorder::new(&sys, &sys, stationary_reqs).unwrap();
        rec.reserve(records + 1);
        rec_st.reserve(records + 1);
        rec.record(0.0, from_rest[0].as_ref()).unwrap();
        rec_st.record(0.0, stationary[0].as_ref()).unwrap();
        let a = thread_allocations(|| {
            for i in 1..=records {
                let t = i as f64 * 0.01;
                rec.record(t, from_rest[i].as_ref()).unwrap();
                rec_st.record(t, stationary[i].as_ref()).unwrap();
            }
        });
        rec.finish().unwrap();
        rec_st.finish().unwrap();
        a
    };
    // Warm-up (one-time lazy initialisations of the process: 2 allocations).
    per_record(2);
    let (short, long) = (per_record(20), per_record(200));
    assert_eq!((short, long), (0, 0), "allocations over 20 and 200 records");
}
