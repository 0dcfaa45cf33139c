//! Parameter sweeps: case order whatever the thread count, failing and panicking cases
//! recorded with their errors, the CSV table, and simulated ranks (partition, compute, bytes,
//! merge) giving the single-process table exactly.

use randvib::sweep::{Axis, Cases, Sweep, Table};
use randvib::{Error, Result};

/// A case with work that depends on the parameters (so threads finish out of order), an
/// error for negative `a` and a panic for `a = 13`.
fn case(p: &[f64]) -> Result<Vec<f64>> {
    let (a, b) = (p[0], p[1]);
    if a < 0.0 {
        return Err(Error::Negative {
            what: "parameter a",
            value: a,
        });
    }
    if a == 13.0 {
        panic!("unlucky case a = {a}");
    }
    let n = 1000 + (a as usize * 7919) % 20_000;
    let mut s = 0.0f64;
    for i in 0..n {
        s += ((i as f64) * b).sin() / (1.0 + i as f64);
    }
    Ok(vec![s, a * b, (a + b).sqrt()])
}

fn sweep() -> Sweep {
    let cases = Cases::grid(vec![
        Axis::new("a", &[-1.0, 0.0, 2.0, 5.0, 13.0, 20.0, 31.0]),
        Axis::new("b", &[0.1, 0.25, 1.5]),
        Axis::labelled("kind", &["plain", "with, comma"]),
    ])
    .unwrap();
    Sweep::new(cases, &["sum", "product", "root"]).unwrap()
}

fn wide_case(p: &[f64]) -> Result<Vec<f64>> {
    case(&p[..2])
}

fn assert_same(a: &Table, b: &Table) {
    assert_eq!(a.rows().len(), b.rows().len());
    for (ra, rb) in a.rows().iter().zip(b.rows()) {
        assert_eq!(ra.case, rb.case);
        match (&ra.outcome, &rb.outcome) {
            (Ok(x), Ok(y)) => {
                let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(x), bits(y), "case {}", ra.case);
            }
            (Err(_), Err(_)) => {}
            _ => panic!("case {}: outcomes differ", ra.case),
        }
    }
    assert_eq!(a.to_csv(), b.to_csv());
}

#[test]
fn rows_come_in_case_order_whatever_the_thread_count() {
    let s = sweep();
    let reference = s.run(wide_case);
    assert_eq!(reference.rows().len(), 42);
    for (i, r) in reference.rows().iter().enumerate() {
        assert_eq!(r.case, i);
    }
    for threads in [1, 2, 5] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let t = pool.install(|| s.run(wide_case));
        assert_same(&t, &reference);
        assert_eq!(t, reference);
    }
}

#[test]
fn failures_are_recorded_and_the_other_cases_complete() {
    let t = sweep().run(wide_case);
    let failed: Vec<usize> = t.failures().map(|r| r.case).collect();
    // a = -1 is cases 0..6, a = 13 is cases 24..30.
    assert_eq!(failed, [0, 1, 2, 3, 4, 5, 24, 25, 26, 27, 28, 29]);
    assert!(matches!(
        t.rows()[0].outcome,
        Err(Error::Negative { value, .. }) if value == -1.0
    ));
    match &t.rows()[24].outcome {
        Err(Error::CasePanicked { case, message }) => {
            assert_eq!(*case, 24);
            assert_eq!(message, "unlucky case a = 13");
        }
        other => panic!("expected a caught panic, got {other:?}"),
    }
    assert_eq!(t.rows().iter().filter(|r| r.outcome.is_ok()).count(), 30);
    // A case that returns the wrong number of values.
    let short = sweep().run(|_| Ok(vec![1.0]));
    assert!(matches!(
        short.rows()[3].outcome,
        Err(Error::DimensionMismatch {
            expected: (1, 3),
            found: (1, 1),
            ..
        })
    ));
}

#[test]
fn csv_has_a_header_labels_and_quoted_errors() {
    let t = sweep().run(wide_case);
    let csv = t.to_csv();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines[0], "case,a,b,kind,sum,product,root,error");
    assert_eq!(lines.len(), 43);
    assert!(lines[1].starts_with("0,-1,0.1,plain,,,,"), "{}", lines[1]);
    assert!(lines[1].contains("parameter a must be non-negative"));
    assert!(lines[2].starts_with("1,-1,0.1,\"with, comma\",,,,"));
    // Values read back to the same bits.
    let row = lines[8 + 1]; // case 8: a = 0, b = 0.25, plain
    let fields: Vec<&str> = row.split(',').collect();
    let values = match &t.rows()[8].outcome {
        Ok(v) => v.clone(),
        Err(e) => panic!("{e}"),
    };
    for (f, v) in fields[4..7].iter().zip(&values) {
        assert_eq!(f.parse::<f64>().unwrap().to_bits(), v.to_bits());
    }
    assert_eq!(fields[7], "");
    let mut buf = Vec::new();
    t.write_csv(&mut buf).unwrap();
    assert_eq!(String::from_utf8(buf).unwrap(), csv);
}

#[test]
fn simulated_ranks_give_the_single_process_table() {
    let s = sweep();
    let whole = s.run(wide_case);
    for ranks in 1..=5 {
        let parts: Vec<Table> = (0..ranks)
            .map(|r| {
                let t = s.run_rank(r, ranks, wide_case).unwrap();
                for row in t.rows() {
                    assert_eq!(row.case % ranks, r);
                }
                s.table_from_bytes(&t.to_bytes()).unwrap()
            })
            .collect();
        let merged = s.merge_ranks(&parts).unwrap();
        assert_same(&merged, &whole);
        // A failed case of another rank arrives with its message.
        match &merged.rows()[24].outcome {
            Err(Error::Remote { rank, message }) => {
                assert_eq!(*rank, 24 % ranks);
                assert!(message.contains("unlucky case a = 13"));
            }
            other => panic!("expected a remote error, got {other:?}"),
        }
    }
    // Missing or duplicated cases, bytes of another sweep: typed errors.
    let p0 = s.run_rank(0, 2, wide_case).unwrap();
    assert!(matches!(
        s.merge_ranks(std::slice::from_ref(&p0)),
        Err(Error::Distributed { .. })
    ));
    assert!(matches!(
        s.merge_ranks(&[p0.clone(), p0.clone()]),
        Err(Error::Distributed { .. })
    ));
    let other = Sweep::new(
        Cases::list(&["a", "b", "kind"], &[vec![0.0, 1.0, 0.0]]).unwrap(),
        &["x", "y", "z"],
    )
    .unwrap();
    assert!(matches!(
        other.table_from_bytes(&p0.to_bytes()),
        Err(Error::Distributed { .. })
    ));
    let bytes = p0.to_bytes();
    assert!(s.table_from_bytes(&bytes[..bytes.len() - 3]).is_err());
    assert!(matches!(s.rank_cases(2, 2), Err(Error::OutOfRange { .. })));
    assert!(matches!(s.rank_cases(0, 0), Err(Error::NonPositive { .. })));
}

#[test]
fn bad_case_lists_are_typed_errors() {
    assert!(matches!(
        Cases::list(&["a"], &[]),
        Err(Error::NonPositive { .. })
    ));
    assert!(matches!(
        Cases::grid(vec![]),
        Err(Error::NonPositive { .. })
    ));
    assert!(matches!(
        Cases::grid(vec![Axis::new("a", &[1.0]), Axis::new("b", &[])]),
        Err(Error::NonPositive { .. })
    ));
    assert!(matches!(
        Cases::list(&["a", "b"], &[vec![1.0]]),
        Err(Error::DimensionMismatch { .. })
    ));
    assert!(matches!(
        Cases::list(&["a"], &[vec![f64::NAN]]),
        Err(Error::NonFinite { .. })
    ));
    let huge: Vec<f64> = (0..100_000).map(f64::from).collect();
    assert!(matches!(
        Cases::grid(vec![Axis::new("a", &huge), Axis::new("b", &huge)]),
        Err(Error::OutOfRange { .. })
    ));
    let one = Cases::list(&["a"], &[vec![1.0]]).unwrap();
    assert!(matches!(
        Sweep::new(one, &[]),
        Err(Error::NonPositive { .. })
    ));
}
