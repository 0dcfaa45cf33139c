//! First passage and extremes for levels far from the mean, starts beyond the barrier, and
//! the path statistics' input checks.

use randvib::StateSpace;
use randvib::faer::{Mat, mat};
use randvib::monte_carlo::{MonteCarlo, PathStatistics};
use randvib::response::paths::TimeBins;
use randvib::response::*;
use randvib::{Error, covariance::stationary_covariance};
use std::f64::consts::PI;

/// A point of mean `mean`, `σ_x = σ_ẋ = 1`, uncorrelated, bandwidth `q`.
fn point(t: f64, mean: f64, q: f64) -> ResponsePoint {
    ResponsePoint::new(
        t,
        CrossingMoments::new(mean, 0.0, 1.0, 1.0, 0.0).unwrap(),
        q,
    )
    .unwrap()
}

/// A level at or below the mean is certain failure for Vanmarcke's hazard at every distance:
/// also beyond some 38 σ, where the crossing rate itself underflows to 0.
#[test]
fn vanmarcke_hazard_is_infinite_for_a_level_far_below_the_mean() {
    for mean in [10.0, 20.0, 40.0, 100.0, 1e6] {
        let h = hazard(
            &point(0.0, mean, 0.5),
            Barrier::Double(10.0),
            Method::Vanmarcke,
        )
        .unwrap();
        assert_eq!(h, f64::INFINITY, "mean {mean}");
        let h = hazard(
            &point(0.0, mean, 0.5),
            Barrier::Single(10.0),
            Method::Vanmarcke,
        )
        .unwrap();
        assert_eq!(h, f64::INFINITY, "mean {mean}, single barrier");
    }
    // An output sitting at 100 ± 1 against ±10: failed from the first instant on.
    let hist: Vec<_> = (0..=10)
        .map(|i| point(i as f64 * 0.1, 100.0, 0.5))
        .collect();
    for start in [Start::Rest, Start::Stationary] {
        let pf = first_passage(&hist, Barrier::Double(10.0), Method::Vanmarcke, start).unwrap();
        assert!(pf[1..].iter().all(|&p| p == 1.0), "{start:?}: {pf:?}");
    }
    // Its largest |x| is about 100 (Jensen: E[max |x|] ≥ |m| = 100), not the 40 of a
    // hazard that vanished beyond 38 σ.
    let e = max_abs_stats(&hist, Method::Vanmarcke, Start::Stationary).unwrap();
    assert!(e.mean >= 100.0 && e.mean < 105.0, "{e:?}");
}

/// From rest the output is its mean: a mean already beyond the barrier is failure at the
/// start (`L₀ = 0`), for both methods, in `first_passage`, the extremes and the recorder.
#[test]
fn a_start_at_rest_beyond_the_barrier_has_failed() {
    let det = ResponsePoint::new(
        0.0,
        CrossingMoments::new(30.0, 0.0, 0.0, 0.0, 0.0).unwrap(),
        0.5,
    )
    .unwrap();
    let mut hist = vec![det];
    hist.extend((1..=20).map(|i| point(i as f64 * 0.1, 30.0, 0.5)));
    for method in [Method::Poisson, Method::Vanmarcke] {
        let pf = first_passage(&hist, Barrier::Double(10.0), method, Start::Rest).unwrap();
        assert!(pf.iter().all(|&p| p == 1.0), "{method:?}: {pf:?}");
        let e = max_abs_stats(&hist, method, Start::Rest).unwrap();
        assert!(
            e.mean >= 30.0,
            "{method:?}: E[max |x|] = {} below |m| = 30",
            e.mean
        );
        // Inside the barrier the start is safe, as before.
        let pf = first_passage(&hist, Barrier::Double(40.0), method, Start::Rest).unwrap();
        assert_eq!(pf[0], 0.0, "{method:?}");
    }
}

/// `q = 0` makes Vanmarcke's hazard 0 at every level, and a level so small that `r²/2`
/// underflows takes the ratio's limit `2 ν c / r`: no 0/0.
#[test]
fn vanmarcke_hazard_at_zero_bandwidth_and_tiny_levels_is_not_nan() {
    for b in [1e-200, 1e-120, 1e-20, 0.5] {
        let h = hazard(&point(0.0, 0.0, 0.0), Barrier::Double(b), Method::Vanmarcke).unwrap();
        assert_eq!(h, 0.0, "q = 0, b = {b}");
    }
    // q > 0: continuous across the switch to the limit at r = 1e-100.
    let (lo, hi) = (0.999_999e-100, 1.000_001e-100);
    let h = |b: f64| hazard(&point(0.0, 0.0, 0.5), Barrier::Double(b), Method::Vanmarcke).unwrap();
    let (a, c) = (h(lo) * lo, h(hi) * hi);
    assert!(a.is_finite() && (a - c).abs() <= 1e-12 * a, "{a} {c}");
    // The limit: ν (1 − e^{−c r})/(1 − e^{−r²/2}) · r → 2 ν c, `ν` the Poisson hazard.
    let cq = (PI / 2.0).sqrt() * 0.5f64.powf(1.2);
    let nu = hazard(
        &point(0.0, 0.0, 0.5),
        Barrier::Double(1e-200),
        Method::Poisson,
    )
    .unwrap();
    assert!(
        (h(1e-200) * 1e-200 - 2.0 * nu * cq).abs() <= 1e-14 * nu,
        "limit"
    );
    let hist: Vec<_> = (0..=10).map(|i| point(i as f64, 0.0, 0.0)).collect();
    let pf = first_passage(
        &hist,
        Barrier::Double(1e-200),
        Method::Vanmarcke,
        Start::Rest,
    )
    .unwrap();
    assert!(pf.iter().all(|p| p.is_finite()), "{pf:?}");

    // The recorder with a fixed q = 0 and the tiny barrier: no NaN in its series.
    let sys = filtered();
    let k = stationary_covariance(&sys, 0.0).unwrap();
    let out = mat![[1.0, 0.0, 0.0]];
    let req = ReliabilityRequest::new(0, 0.1, Barrier::Double(1e-200))
        .with_bandwidth(Bandwidth::Fixed(0.0));
    let mut rec = ReliabilityRecorder::new(&sys, &out, vec![req]).unwrap();
    for i in 0..=10 {
        rec.record(i as f64 * 0.1, k.as_ref()).unwrap();
    }
    let table = rec.finish().unwrap();
    let s = &table.results[0].series;
    assert!(
        s.pf_vanmarcke
            .iter()
            .chain(&s.pf_poisson)
            .all(|p| p.is_finite()),
        "{s:?}"
    );
}

fn filtered() -> StateSpace {
    StateSpace::new(
        mat![[0.0, 1.0, 0.0], [-4.0, -0.2, 1.0], [0.0, 0.0, -3.0]],
        mat![[0.0], [0.0], [1.0]],
        mat![[2.0 * PI]],
    )
    .unwrap()
}

/// The feedthrough test is homogeneous in `B` and `W`: an oscillator driven with `B` of
/// 1e-170 and `W` of 1e300 (or `B` of 1e160, `W` of 1e-300) has the same velocity
/// feedthrough as at unit scale — `ẋ` has no derivative, `x` no λ₄.
#[test]
fn feedthrough_is_found_at_any_scale_of_b_and_w() {
    for (bs, ws) in [(1.0, 1.0), (1e-170, 1e300), (1e160, 1e-300)] {
        let sys = StateSpace::new(
            mat![[0.0, 1.0], [-4.0, -0.2]],
            mat![[0.0], [bs]],
            mat![[ws]],
        )
        .unwrap();
        match spectral_moments(&sys, 0.0, &[0.0, 1.0]) {
            Err(Error::NoDerivative { .. }) => {}
            other => panic!("B = {bs}, W = {ws}: expected NoDerivative, got {other:?}"),
        }
        let m = spectral_moments(&sys, 0.0, &[1.0, 0.0]).unwrap();
        assert!(
            m.l4.is_none(),
            "B = {bs}, W = {ws}: λ₄ of x is infinite, got {:?}",
            m.l4
        );
    }
}

/// Cycle means near `f64::MAX` do not overflow.
#[test]
fn rainflow_means_near_the_largest_double_are_finite() {
    let cycles = rainflow(&[1e308, 1.5e308, 1e308]).unwrap();
    assert!(!cycles.is_empty());
    for c in &cycles {
        assert_eq!(c.mean, 1.25e308, "{c:?}");
        assert_eq!(c.range, 0.5e308);
    }
}

/// Counts of bins are bounded like every other count of the crate: a typed error, not an
/// allocation panic.
#[test]
fn absurd_bin_counts_are_refused() {
    assert!(matches!(
        TimeBins::new(0.0, 1.0, usize::MAX),
        Err(Error::OutOfRange { .. })
    ));
    let stats = PathStatistics::new().crossings(0, 0.5, usize::MAX);
    let mc = MonteCarlo::new(0.0, 1.0, 0.01, 16).unwrap();
    assert!(matches!(
        mc.with_path_statistics(stats),
        Err(Error::OutOfRange { .. })
    ));
}

/// A history's points are checked as their constructors check them (their fields are
/// public), and a time span that overflows is refused.
#[test]
fn histories_with_bad_points_or_overflowing_spans_are_refused() {
    let good = point(0.0, 0.0, 0.5);
    let mut nan_t = good;
    nan_t.t = f64::NAN;
    let mut nan_q = good;
    nan_q.q = f64::NAN;
    let mut nan_s = good;
    nan_s.moments.sigma_x = f64::NAN;
    let later = point(1.0, 0.0, 0.5);
    for bad in [nan_t, nan_q, nan_s] {
        for hist in [vec![bad, later], vec![good, bad]] {
            let r = first_passage(&hist, Barrier::Double(1.0), Method::Poisson, Start::Rest);
            assert!(r.is_err(), "{hist:?}: {r:?}");
            assert!(max_abs_stats(&hist, Method::Vanmarcke, Start::Rest).is_err());
        }
    }
    let wide = [point(-1e308, 0.0, 0.5), point(1e308, 0.0, 0.5)];
    let r = first_passage(&wide, Barrier::Double(1.0), Method::Vanmarcke, Start::Rest);
    assert!(matches!(r, Err(Error::NonFinite { .. })), "{r:?}");
}

/// A record that fails for one request stores nothing for any: the requests' series stay in
/// step, and recording goes on from the same state. The second request's pre-envelope
/// bandwidth refuses a covariance three times the system's own; the first (fixed q) would
/// have taken it.
#[test]
fn a_failed_record_leaves_every_request_as_it_was() {
    use randvib::covariance::{Exponential, Schedule, TimeGrid, propagate};
    let sys = StateSpace::new(
        mat![[0.0, 1.0], [-4.0, -0.2]],
        mat![[0.0], [1.0]],
        mat![[2.0 * PI]],
    )
    .unwrap();
    let c = mat![[1.0, 0.0]];
    let reqs = vec![
        ReliabilityRequest::new(0, 1.0, Barrier::Double(1.5)).with_bandwidth(Bandwidth::Fixed(0.3)),
        ReliabilityRequest::new(0, 1.0, Barrier::Double(1.5)).with_bandwidth(Bandwidth::Envelope {
            max_step: 0.01,
            horizon: 5.0,
        }),
    ];
    let mut rec = ReliabilityRecorder::new(&sys, &c, reqs).unwrap();
    let mut k = Mat::<f64>::zeros(2, 2);
    let grid = TimeGrid::new(0.0, 0.01, 300).unwrap();
    let mut failures = 0;
    propagate(
        &sys,
        &mut Exponential::new(&sys).unwrap(),
        &grid,
        k.as_mut(),
        &Schedule::EverySteps(10),
        |i, t, k| {
            if i == 20 {
                let wrong = Mat::from_fn(2, 2, |r, s| 3.0 * k[(r, s)]);
                match rec.record(t, wrong.as_ref()) {
                    Err(Error::InconsistentCovariance { .. }) => failures += 1,
                    other => panic!("expected InconsistentCovariance, got {other:?}"),
                }
            }
            rec.record(t, k).unwrap();
        },
    )
    .unwrap();
    assert_eq!(failures, 1);
    let table = rec.finish().unwrap();
    let (a, b) = (&table.results[0].series, &table.results[1].series);
    assert_eq!(a.t.len(), 31);
    assert_eq!(a.t, b.t, "the requests' times stay in step");
    assert!(a.t.windows(2).all(|w| w[1] > w[0]));
    // The first request's σ at the failed time is the system's, not the refused 3K's.
    let i = a.t.iter().position(|&t| (t - 2.0).abs() < 1e-9).unwrap();
    assert_eq!(a.sigma[i], b.sigma[i]);
}

/// A whole path with times that do not increase is refused before anything is counted; a
/// stationary peak factor whose `νT` overflows is an error, not an infinite mean.
#[test]
fn decreasing_path_times_and_overflowing_crossing_counts_are_refused() {
    let mut c = CrossingCounter::new(0.0, TimeBins::new(0.0, 1.0, 4).unwrap()).unwrap();
    let r = c.add_path(&[0.0, 2.0, 1.0, 3.0], &[-1.0, 1.0, -1.0, 1.0]);
    assert!(matches!(r, Err(Error::NonPositive { .. })), "{r:?}");
    assert_eq!(c.paths(), 0);
    assert!(c.up_counts().iter().all(|&n| n == 0));
    c.add_path(&[0.0, 1.0, 2.0, 3.0], &[-1.0, 1.0, -1.0, 1.0])
        .unwrap();
    assert_eq!(c.up_counts().iter().sum::<u64>(), 2);

    // ν = 2 · √(λ₂/λ₀)/(2π) ≈ 3.2: νT overflows for T = 1.7e308.
    let m = SpectralMoments::new(1.0, 5.0, 100.0, Some(2e4)).unwrap();
    assert!(davenport(&m, 100.0).is_ok());
    for r in [davenport(&m, 1.7e308), der_kiureghian(&m, 1.7e308)] {
        assert!(matches!(r, Err(Error::NonFinite { .. })), "{r:?}");
    }
}
