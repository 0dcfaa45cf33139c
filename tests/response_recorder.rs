//! The reliability recorder (an observer of the covariance propagation) against the offline
//! response functions on the stored history, and its CSV table.

use randvib::covariance::{Exponential, Schedule, TimeGrid, propagate};
use randvib::faer::{Mat, MatRef, mat};
use randvib::response::*;
use randvib::{Error, StateSpace};
use std::f64::consts::PI;

fn sdof() -> StateSpace {
    StateSpace::new(
        mat![[0.0, 1.0], [-4.0, -0.2]],
        mat![[0.0], [1.0]],
        mat![[2.0 * PI]],
    )
    .unwrap()
}

#[test]
fn recorder_equals_offline_functions() {
    let sys = sdof();
    let c = mat![[1.0, 0.0], [2.0, 0.0]];
    let sm = spectral_moments(&sys, 0.0, &[1.0, 0.0]).unwrap();
    let sigma = sm.l0.sqrt();
    let sn = SnCurve::new(3.0, 1.0).unwrap();
    let reqs = vec![
        ReliabilityRequest::new(0, 1.5 * sigma, Barrier::Double(2.0 * sigma)).with_fatigue(sn),
        ReliabilityRequest::new(0, sigma, Barrier::Single(2.0 * sigma))
            .with_bandwidth(Bandwidth::Fixed(0.3)),
        ReliabilityRequest::new(1, 0.0, Barrier::Double(3.0)),
    ];
    let mut rec = ReliabilityRecorder::new(&sys, &c, reqs).unwrap();
    let grid = TimeGrid::new(0.0, 0.01, 2000).unwrap();
    let rows = OutputRows::new(&sys, &c, 0, 0.0).unwrap();
    let mut hist = Vec::new();
    let mut k = Mat::<f64>::zeros(2, 2);
    let mut solver = Exponential::new(&sys).unwrap();
    propagate(
        &sys,
        &mut solver,
        &grid,
        k.as_mut(),
        &Schedule::EverySteps(2),
        |_i: usize, t: f64, k: MatRef<'_, f64>| {
            rec.record(t, k).unwrap();
            let m = rows.moments(k).unwrap();
            hist.push(ResponsePoint::new(t, CrossingMoments::from_moments(&m), sm.q()).unwrap());
        },
    )
    .unwrap();
    let table = rec.finish().unwrap();
    assert_eq!(table.results.len(), 3);
    let r = &table.results[0];
    let b = Barrier::Double(2.0 * sigma);
    let pf_p = first_passage(&hist, b, Method::Poisson, Start::Rest).unwrap();
    let pf_v = first_passage(&hist, b, Method::Vanmarcke, Start::Rest).unwrap();
    assert_eq!(r.series.t.len(), hist.len());
    for i in 0..hist.len() {
        assert!((r.series.pf_poisson[i] - pf_p[i]).abs() < 1e-12);
        assert!((r.series.pf_vanmarcke[i] - pf_v[i]).abs() < 1e-12);
        assert!((r.series.sigma[i] - hist[i].moments.sigma_x).abs() < 1e-14);
        let nu = up_crossing_rate(&hist[i].moments, 1.5 * sigma).unwrap();
        assert!((r.series.up_rate[i] - nu).abs() < 1e-14);
        assert!((r.series.q[i] - sm.q()).abs() < 1e-9);
    }
    let ex = max_abs_stats(&hist, Method::Vanmarcke, Start::Rest).unwrap();
    assert!((r.max_vanmarcke.mean - ex.mean).abs() < 1e-9 * ex.mean);
    // Damage: the narrow-band rate of the non-stationary moments; near the stationary value
    // times the duration minus the build-up.
    let d_nb = narrow_band(&sm, &sn).unwrap() * 20.0;
    let d = r.damage[0].unwrap();
    assert!(d < d_nb && d > 0.6 * d_nb, "{d} vs {d_nb}");
    // The same integral offline (the first point, at rest, has rate 0).
    let q = sm.q();
    let spec: Vec<SpectralMoments> = hist[1..]
        .iter()
        .map(|p| {
            let (l0, l2) = (p.moments.sigma_x.powi(2), p.moments.sigma_dx.powi(2));
            SpectralMoments::new(l0, (l0 * l2 * (1.0 - q * q)).sqrt(), l2, None).unwrap()
        })
        .collect();
    let times: Vec<f64> = hist[1..].iter().map(|p| p.t).collect();
    let first = 0.5 * narrow_band(&spec[0], &sn).unwrap() * (hist[1].t - hist[0].t);
    let off = damage_history(&times, &spec, &sn, FatigueMethod::NarrowBand).unwrap() + first;
    assert!((d / off - 1.0).abs() < 1e-12, "{d} vs {off}");
    // λ₄ is infinite for a displacement driven by white noise: no Dirlik / TB.
    assert_eq!(r.damage[1], None);
    assert_eq!(r.damage[2], None);
    assert_eq!(table.results[1].series.q[0], 0.3);
    // CSV: header plus one line per request and time.
    let mut buf = Vec::new();
    table.write_csv(&mut buf).unwrap();
    let text = String::from_utf8(buf).unwrap();
    assert_eq!(text.lines().count(), 1 + 3 * hist.len());
    assert!(text.starts_with("request,output,t,sigma,mean,up_rate,pf_poisson,pf_vanmarcke,q"));
    let mut buf = Vec::new();
    table.write_summary_csv(&mut buf).unwrap();
    let text = String::from_utf8(buf).unwrap();
    assert_eq!(text.lines().count(), 4);
    assert!(text.lines().nth(2).unwrap().ends_with(",,,"));
}

#[test]
fn recorder_stationary_start_and_observer() {
    let sys = sdof();
    let c = mat![[1.0, 0.0]];
    let k_inf = randvib::covariance::stationary_covariance(&sys, 0.0).unwrap();
    let sigma = k_inf[(0, 0)].sqrt();
    let b = Barrier::Double(2.0 * sigma);
    let req = ReliabilityRequest::new(0, sigma, b).with_start(Start::Stationary);
    let mut rec = ReliabilityRecorder::new(&sys, &c, vec![req]).unwrap();
    let grid = TimeGrid::new(0.0, 0.01, 500).unwrap();
    let mut k = k_inf.clone();
    propagate(
        &sys,
        &mut Exponential::new(&sys).unwrap(),
        &grid,
        k.as_mut(),
        &Schedule::EverySteps(5),
        rec.observer(),
    )
    .unwrap();
    let table = rec.finish().unwrap();
    let s = &table.results[0].series;
    // At t = 0 only the start term: 1 − L₀ = e^{−r²/2} (Vanmarcke).
    assert!((s.pf_vanmarcke[0] - (-2.0f64).exp()).abs() < 1e-9);
    assert!(s.pf_vanmarcke.windows(2).all(|w| w[1] >= w[0]));
}

#[test]
fn recorder_bad_input() {
    let sys = sdof();
    let c = mat![[1.0, 0.0]];
    let bad = [
        ReliabilityRequest::new(1, 1.0, Barrier::Double(1.0)),
        ReliabilityRequest::new(0, f64::NAN, Barrier::Double(1.0)),
        ReliabilityRequest::new(0, 1.0, Barrier::Double(0.0)),
        ReliabilityRequest::new(0, 1.0, Barrier::Double(1.0)).with_bandwidth(Bandwidth::Fixed(2.0)),
    ];
    for r in bad {
        assert!(ReliabilityRecorder::new(&sys, &c, vec![r]).is_err());
    }
    // An output without a derivative (the velocity of a white-noise-driven oscillator).
    let v = mat![[0.0, 1.0]];
    let mut rec = ReliabilityRecorder::new(
        &sys,
        &v,
        vec![ReliabilityRequest::new(0, 1.0, Barrier::Double(1.0))],
    )
    .unwrap();
    let k = Mat::<f64>::identity(2, 2);
    assert!(matches!(
        rec.record(0.0, k.as_ref()),
        Err(Error::NoDerivative { .. })
    ));
    // Times must increase; nothing recorded is an error at the end.
    let mut rec = ReliabilityRecorder::new(
        &sys,
        &c,
        vec![ReliabilityRequest::new(0, 1.0, Barrier::Double(1.0))],
    )
    .unwrap();
    rec.record(1.0, k.as_ref()).unwrap();
    assert!(matches!(
        rec.record(1.0, k.as_ref()),
        Err(Error::NonPositive { .. })
    ));
    let empty = ReliabilityRecorder::new(
        &sys,
        &c,
        vec![ReliabilityRequest::new(0, 1.0, Barrier::Double(1.0))],
    )
    .unwrap();
    assert!(empty.finish().is_err());
}
