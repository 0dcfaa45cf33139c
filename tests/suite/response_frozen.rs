//! The frozen bandwidth under a tolerance (`Bandwidth::Frozen`, `Bandwidth::FrozenWithin`):
//! the recorder's interpolated `q` against the frozen system's own `q` from
//! `spectral_moments` at every recorded time, on smooth, kinked and fast-varying systems.

use super::common::{time_varying_oscillator, vehicle_rows};
use randvib::covariance::{Exponential, Schedule, TimeGrid, propagate};
use randvib::excitation::{IrregularityLevel, MovingInput, OreB176, PiecewiseLinearSpeed};
use randvib::faer::{Mat, mat};
use randvib::response::*;
use randvib::vehicles::{TwoMassVehicle, paper_case};
use randvib::{Error, LinearSystem, OutputMap};

/// Runs the recorder with one request per output row of `c` under `bandwidth`, recording
/// every step of `steps` exponential steps of `dt` from rest.
fn run<S: LinearSystem, O: OutputMap>(
    sys: &S,
    c: &O,
    bandwidth: Bandwidth,
    dt: f64,
    steps: usize,
) -> ReliabilityTable {
    let reqs = (0..c.output_dim())
        .map(|o| ReliabilityRequest::new(o, 1.0, Barrier::Double(1.0)).with_bandwidth(bandwidth))
        .collect();
    let mut rec = ReliabilityRecorder::new(sys, c, reqs).unwrap();
    let n = sys.state_dim();
    let mut k = Mat::<f64>::zeros(n, n);
    propagate(
        sys,
        &mut Exponential::new(sys).unwrap(),
        &TimeGrid::new(0.0, dt, steps).unwrap(),
        k.as_mut(),
        &Schedule::EverySteps(1),
        rec.observer(),
    )
    .unwrap();
    rec.finish().unwrap()
}

/// The largest distance of the recorded `q` from `spectral_moments` of the frozen system at
/// the recorded times, over all requests.
fn worst_error<S: LinearSystem>(sys: &S, c: &Mat<f64>, table: &ReliabilityTable) -> f64 {
    let mut worst: f64 = 0.0;
    for r in &table.results {
        let row: Vec<f64> = (0..c.ncols()).map(|j| c[(r.request.output, j)]).collect();
        for (&t, &q) in r.series.t.iter().zip(&r.series.q) {
            let exact = spectral_moments(sys, t, &row).unwrap().q();
            worst = worst.max((q - exact).abs());
        }
    }
    worst
}

#[test]
fn frozen_q_meets_its_tolerance_on_the_paper_vehicle() {
    // The paper's run: 120 s at sinusoidal speed, recorded every 50 ms (2,400 times).
    let sys = paper_case(MovingInput::Exact, IrregularityLevel::High).unwrap();
    let c = vehicle_rows(&sys);
    let records = 2400;
    for (bandwidth, tol) in [
        (Bandwidth::FrozenWithin(1e-3), 1e-3),
        (Bandwidth::Frozen, FROZEN_BANDWIDTH_TOLERANCE),
        (Bandwidth::FrozenWithin(1e-7), 1e-7),
    ] {
        let table = run(&sys, &c, bandwidth, 0.05, records);
        let worst = worst_error(&sys, &c, &table);
        eprintln!(
            "paper vehicle, tolerance {tol:e}: {} analyses for {records} records, worst |Δq| {worst:.2e}",
            table.frozen_analyses
        );
        assert!(worst <= tol, "tolerance {tol}: worst {worst}");
        // The point of the tolerance: far fewer analyses than records.
        if tol >= FROZEN_BANDWIDTH_TOLERANCE {
            assert!(
                table.frozen_analyses * 20 < records,
                "{}",
                table.frozen_analyses
            );
        }
    }
}

#[test]
fn frozen_q_with_zero_tolerance_is_the_frozen_systems_q_at_every_record() {
    let sys = paper_case(MovingInput::Exact, IrregularityLevel::High).unwrap();
    let c = vehicle_rows(&sys);
    let table = run(&sys, &c, Bandwidth::FrozenWithin(0.0), 0.05, 200);
    assert_eq!(table.frozen_analyses, 201);
    assert_eq!(worst_error(&sys, &c, &table), 0.0);
    // Requests on the same output share the analyses; a constant system is analysed once.
    let osc = time_varying_oscillator();
    let c2 = mat![[1.0, 0.0], [1.0, 0.0]];
    assert_eq!(
        run(&osc, &c2, Bandwidth::FrozenWithin(0.0), 0.1, 50).frozen_analyses,
        51
    );
    let lti = randvib::StateSpace::new(
        mat![[0.0, 1.0], [-4.0, -0.2]],
        mat![[0.0], [1.0]],
        mat![[1.0]],
    )
    .unwrap();
    assert_eq!(
        run(&lti, &c2, Bandwidth::Frozen, 0.1, 50).frozen_analyses,
        1
    );
}

#[test]
fn frozen_q_panels_stop_at_speed_kinks() {
    // A sharp speed change (20 → 40 m/s over 0.5 s): q has kinks at 4 s and 4.5 s, which
    // are breakpoints of the model; no panel crosses them.
    let speed =
        PiecewiseLinearSpeed::new(vec![0.0, 4.0, 4.5, 12.0], vec![20.0, 20.0, 40.0, 40.0]).unwrap();
    let sys = TwoMassVehicle::paper()
        .on_profile(
            &OreB176::paper(IrregularityLevel::High),
            speed,
            MovingInput::Exact,
        )
        .unwrap();
    let c = vehicle_rows(&sys);
    let records = 1200;
    for tol in [1e-4, 1e-6] {
        let table = run(&sys, &c, Bandwidth::FrozenWithin(tol), 0.01, records);
        let worst = worst_error(&sys, &c, &table);
        eprintln!(
            "kinked speed, tolerance {tol:e}: {} analyses for {records} records, worst |Δq| {worst:.2e}",
            table.frozen_analyses
        );
        assert!(worst <= tol, "tolerance {tol}: worst {worst}");
        assert!(table.frozen_analyses * 4 < records);
    }
}

#[test]
fn frozen_q_falls_back_to_the_records_where_q_varies_fast() {
    // The oscillator's stiffness varies by ±50 % with period 2π s; recorded every 0.7 s a
    // panel of the tolerance's width cannot reach the next record, so each record is analysed
    // itself: the values are exact.
    let osc = time_varying_oscillator();
    let c = mat![[1.0, 0.0]];
    let table = run(&osc, &c, Bandwidth::FrozenWithin(1e-9), 0.7, 60);
    assert_eq!(worst_error(&osc, &c, &table), 0.0);
    // The rejected panels that find this out cost a bounded share more than an analysis at
    // every record.
    eprintln!(
        "oscillator every 0.7 s, tolerance 1e-9: {} analyses for 61 records",
        table.frozen_analyses
    );
    assert!(
        table.frozen_analyses <= 61 + 61 / 2,
        "{}",
        table.frozen_analyses
    );
    // Densely recorded, the same tolerance is met by interpolation.
    let table = run(&osc, &c, Bandwidth::FrozenWithin(1e-6), 0.01, 2000);
    let worst = worst_error(&osc, &c, &table);
    eprintln!(
        "oscillator, tolerance 1e-6: {} analyses for 2000 records, worst |Δq| {worst:.2e}",
        table.frozen_analyses
    );
    assert!(worst <= 1e-6, "{worst}");
    assert!(table.frozen_analyses < 1000);
}

#[test]
fn frozen_q_tolerance_is_validated() {
    let osc = time_varying_oscillator();
    let c = mat![[1.0, 0.0]];
    for (tol, negative) in [(-1e-3, true), (f64::NAN, false), (f64::INFINITY, false)] {
        let req = ReliabilityRequest::new(0, 1.0, Barrier::Double(1.0))
            .with_bandwidth(Bandwidth::FrozenWithin(tol));
        match ReliabilityRecorder::new(&osc, &c, vec![req]) {
            Err(Error::Negative { what, .. }) if negative => {
                assert!(what.contains("frozen bandwidth tolerance"))
            }
            Err(Error::NonFinite { what, .. }) if !negative => {
                assert!(what.contains("frozen bandwidth tolerance"))
            }
            other => panic!("tolerance {tol}: {:?}", other.err()),
        }
    }
}
