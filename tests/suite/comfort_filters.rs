//! Comfort weightings: frequency responses against the standards' check values and tables,
//! stability, and the state-space realization against the transfer function.

use faer::Mat;
use randvib::comfort::{IsoParameters, Weighting};
use randvib::response::frequency_response;
use randvib::system::DrivenSystem;
use randvib::{Error, StateSpace};
use std::f64::consts::PI;

/// ISO 2631-1:1997 Table 3, one-third-octave nominal frequencies 0.1–400 Hz.
const BANDS: [f64; 37] = [
    0.1, 0.125, 0.16, 0.2, 0.25, 0.315, 0.4, 0.5, 0.63, 0.8, 1.0, 1.25, 1.6, 2.0, 2.5, 3.15, 4.0,
    5.0, 6.3, 8.0, 10.0, 12.5, 16.0, 20.0, 25.0, 31.5, 40.0, 50.0, 63.0, 80.0, 100.0, 125.0, 160.0,
    200.0, 250.0, 315.0, 400.0,
];

/// ISO 2631-1 Table 3, `Wk` factors × 1000 as printed.
const TABLE_WK: [f64; 37] = [
    31.2, 48.6, 79.0, 121.0, 182.0, 263.0, 352.0, 418.0, 459.0, 477.0, 482.0, 484.0, 494.0, 531.0,
    631.0, 804.0, 967.0, 1039.0, 1054.0, 1036.0, 988.0, 902.0, 768.0, 636.0, 513.0, 405.0, 314.0,
    246.0, 186.0, 132.0, 88.7, 54.0, 28.5, 15.2, 7.90, 3.98, 1.95,
];

/// ISO 2631-1 Table 3, `Wd` factors × 1000 as printed. At 10 Hz: 202 (a reproduction of the
/// table consulted reads 212, a transcription error: the check value |Wd(10 Hz)| = 0.2017 and
/// the geometric mean of the neighbours 253 and 161, 201.8, both give 202).
const TABLE_WD: [f64; 37] = [
    62.4, 97.3, 158.0, 243.0, 365.0, 530.0, 713.0, 853.0, 944.0, 992.0, 1011.0, 1008.0, 968.0,
    890.0, 776.0, 642.0, 512.0, 409.0, 323.0, 253.0, 202.0, 161.0, 125.0, 100.0, 80.0, 63.2, 49.4,
    38.8, 29.5, 21.1, 14.1, 8.63, 4.55, 2.43, 1.26, 0.64, 0.31,
];

/// The unit of the last printed digit of a table value (×1000): integers from 100, one
/// decimal from 10, two decimals below.
fn last_digit(v: f64) -> f64 {
    if v >= 100.0 {
        1.0
    } else if v >= 10.0 {
        0.1
    } else {
        0.01
    }
}

fn check_table(w: &Weighting, table: &[f64; 37], one_unit: &[f64]) {
    for (&f, &v) in BANDS.iter().zip(table) {
        let got = 1000.0 * w.magnitude(f);
        let unit = last_digit(v);
        // Half a unit of the last printed digit: the table value is the rounded response.
        // The listed bands agree to one unit (the table was not computed exactly at the
        // nominal frequency there).
        let tol = if one_unit.contains(&f) {
            unit
        } else {
            0.5 * unit
        };
        assert!(
            (got - v).abs() <= tol + 1e-9,
            "{} at {f} Hz: {got:.4} vs table {v} (tolerance {tol})",
            w.name()
        );
    }
}

#[test]
fn wk_check_values() {
    let w = Weighting::wk();
    let cases = [
        (0.5, 0.4182),
        (1.0, 0.4825),
        (2.0, 0.5314),
        (4.0, 0.9672),
        (6.3, 1.0544),
        (16.0, 0.7687),
        (80.0, 0.1324),
    ];
    for (f, v) in cases {
        assert!(
            (w.magnitude(f) - v).abs() < 5e-5,
            "Wk({f}) = {}",
            w.magnitude(f)
        );
    }
}

#[test]
fn wd_check_values() {
    let w = Weighting::wd();
    for (f, v) in [(1.0, 1.0110), (2.0, 0.8902), (4.0, 0.5119), (10.0, 0.2017)] {
        assert!(
            (w.magnitude(f) - v).abs() < 5e-5,
            "Wd({f}) = {}",
            w.magnitude(f)
        );
    }
}

#[test]
fn wk_against_iso_2631_1_table_3() {
    check_table(&Weighting::wk(), &TABLE_WK, &[1.25, 16.0]);
}

#[test]
fn wd_against_iso_2631_1_table_3() {
    check_table(&Weighting::wd(), &TABLE_WD, &[]);
}

#[test]
fn extra_step_factor_would_double_wk() {
    // The known error: an extra (ω₆/ω₅)² on H_s. Our Wk at 1 Hz is 0.4825; with the factor it
    // would be 0.4825 · (3.35/2.37)² ≈ 0.964, twice the standard's value.
    let w = Weighting::wk();
    let factor = (3.35f64 / 2.37).powi(2);
    assert!((factor - 1.998).abs() < 1e-3);
    assert!((w.magnitude(1.0) * factor - 0.964).abs() < 1e-3);
    // High-frequency asymptote of H_s is 1, so the mid-band peak stays near 1.05.
    assert!(w.magnitude(6.3) < 1.06);
}

#[test]
fn sperling_check_values() {
    let bz = Weighting::sperling_vertical();
    for (f, v) in [(1.0, 0.4891), (4.0, 0.7728), (10.0, 0.4930)] {
        assert!(
            (bz.magnitude(f) - v).abs() < 5e-5,
            "Bz({f}) = {}",
            bz.magnitude(f)
        );
    }
    let by = Weighting::sperling_lateral();
    for f in [0.3, 1.0, 4.0, 10.0, 30.0] {
        assert!((by.magnitude(f) - 1.25 * bz.magnitude(f)).abs() < 1e-12);
    }
    assert_eq!(bz.order(), 3);
    // The defining formula, directly.
    for f in [0.1f64, 0.7, 2.0, 5.5, 20.0] {
        let p = faer::c64::new(0.0, f);
        let num = (p * 1.3824 + p * p * 0.25) * 0.588;
        let den = p * 1.563 + p * p * 0.277 + p * p * p * 0.0368 + 1.0;
        let h = num / den;
        assert!((bz.response(f) - h).norm() < 1e-12 * h.norm().max(1.0));
    }
}

#[test]
fn wb_en12299_differs_from_iso_2631_4() {
    let iso = Weighting::wb();
    let en = Weighting::wb_en12299();
    let mut worst: f64 = 0.0;
    for i in 0..=1200 {
        let f = 4.0 + 12.0 * i as f64 / 1200.0;
        worst = worst.max((en.magnitude(f) / iso.magnitude(f) - 1.0).abs());
    }
    // Up to 13 % over 4–16 Hz (13.3 % at 16 Hz).
    assert!(worst > 0.12 && worst < 0.14, "worst {worst}");
    // Same band limits and gain: they agree at 1 Hz and below to a few per cent.
    assert!((en.magnitude(0.5) / iso.magnitude(0.5) - 1.0).abs() < 0.02);
}

#[test]
fn other_iso_weightings_have_their_shapes() {
    // Wc: flat (≈1) between the band limit and 8 Hz; Wf: peaks near 0.16 Hz.
    let wc = Weighting::wc();
    assert!((wc.magnitude(4.0) - 1.0).abs() < 0.1);
    let wf = Weighting::wf();
    let peak = (1..200)
        .map(|i| 0.01 * i as f64)
        .max_by(|a, b| wf.magnitude(*a).total_cmp(&wf.magnitude(*b)))
        .unwrap();
    assert!(peak > 0.1 && peak < 0.25, "Wf peak at {peak} Hz");
    assert!(wf.magnitude(2.0) < 0.1 * wf.magnitude(peak));
}

fn as_state_space(w: &Weighting) -> StateSpace {
    let n = w.state_dim();
    let mut a = Mat::zeros(n, n);
    w.drift_into(0.0, a.as_mut());
    let mut e = Mat::zeros(n, 1);
    w.input_matrix_into(0.0, e.as_mut());
    StateSpace::new(a, e, Mat::identity(1, 1)).unwrap()
}

#[test]
fn realization_matches_transfer_function_and_is_stable() {
    let all = [
        Weighting::wk(),
        Weighting::wd(),
        Weighting::wc(),
        Weighting::wf(),
        Weighting::wb(),
        Weighting::wb_en12299(),
        Weighting::sperling_vertical(),
        Weighting::sperling_lateral(),
    ];
    for w in &all {
        let ss = as_state_space(w);
        let n = w.state_dim();
        let mut c = vec![0.0; n];
        c[w.output_state()] = 1.0;
        for f in [0.03, 0.2, 1.0, 3.0, 9.0, 40.0, 150.0] {
            let h = frequency_response(&ss, 0.0, &c, 2.0 * PI * f).unwrap()[0];
            let r = w.response(f);
            assert!(
                (h - r).norm() <= 1e-10 * r.norm() + 1e-14,
                "{} at {f} Hz: state space {h:?}, transfer function {r:?}",
                w.name()
            );
        }
        // Stable: the stationary covariance of the filter driven by white noise exists.
        randvib::covariance::stationary_covariance(&ss, 0.0).unwrap();
    }
}

#[test]
fn bad_parameters_are_errors() {
    let mut p = IsoParameters::WK;
    p.f4 = Some(-1.0);
    assert!(matches!(
        Weighting::iso(&p, "bad"),
        Err(Error::NonPositive { .. })
    ));
    assert!(matches!(
        Weighting::new("empty", vec![]),
        Err(Error::InvalidModel { .. })
    ));
    let hp = randvib::comfort::Section::second_order([0.0, 0.0, 1.0], 1.0, 1.0).unwrap();
    assert!(matches!(
        Weighting::new("direct term", vec![hp]),
        Err(Error::InvalidModel { .. })
    ));
    assert!(randvib::comfort::Section::second_order([1.0, 0.0, 0.0], -1.0, 1.0).is_err());
}
