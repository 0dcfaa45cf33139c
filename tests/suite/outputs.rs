//! Results that can be taken away: labelled histories, the CSV writer, and seeded sample
//! paths that are the Monte Carlo run's own paths.

use faer::{Col, Mat, mat};
use randvib::covariance::{Exponential, Schedule, StdHistory, TimeGrid, output_std};
use randvib::excitation::{IrregularityLevel, MovingInput};
use randvib::io::{Label, Table, save_csv, unit_token, write_csv};
use randvib::monte_carlo::{MonteCarlo, SamplePath, Scheme};
use randvib::vehicles::{TwoMassVehicle, paper_case};
use randvib::{Error, StateSpace};

/// A damped oscillator x'' + 2ζω x' + ω² x = w with a forcing-free, time-invariant model.
fn sdof() -> StateSpace {
    let (omega, zeta) = (2.0, 0.1);
    StateSpace::new(
        mat![[0.0, 1.0], [-omega * omega, -2.0 * zeta * omega]],
        mat![[0.0], [1.0]],
        mat![[2.0]],
    )
    .unwrap()
}

#[test]
fn std_history_carries_labels_into_the_csv_header() {
    let sys = sdof();
    let grid = TimeGrid::spanning(0.0, 1.0, 0.01).unwrap();
    let c = mat![[1.0, 0.0], [0.0, 1.0]];
    let h = output_std(
        &sys,
        &mut Exponential::new(&sys).unwrap(),
        Mat::zeros(2, 2).as_ref(),
        &grid,
        &c,
        &Schedule::EverySeconds(0.5),
    )
    .unwrap();
    assert_eq!(h.labels, Label::defaults(2));
    let h = h
        .with_labels(Label::list(&[("x", "m"), ("v", "m/s")]))
        .unwrap();
    assert_eq!(h.by_name("v"), Some(h.output(1)));
    assert_eq!(h.by_name("a"), None);
    let mut out = Vec::new();
    write_csv(&h, &mut out).unwrap();
    let text = String::from_utf8(out).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("t_s,x_m,v_m_per_s"));
    // Every value reads back to the same f64.
    for (i, line) in lines.enumerate() {
        let fields: Vec<f64> = line.split(',').map(|f| f.parse().unwrap()).collect();
        assert_eq!(fields[0], h.times[i]);
        assert_eq!(&fields[1..], &h.std[i][..]);
    }
    let wrong = h.clone().with_labels(Label::defaults(3));
    assert!(matches!(wrong, Err(Error::DimensionMismatch { .. })));
}

#[test]
fn paper_labels_give_si_columns() {
    let labels = TwoMassVehicle::paper_output_labels();
    let columns: Vec<String> = labels.iter().map(Label::column).collect();
    assert_eq!(
        columns,
        [
            "x1_m",
            "x2_m",
            "u_m",
            "v1_m_per_s",
            "v2_m_per_s",
            "a1_m_per_s2",
            "a2_m_per_s2"
        ]
    );
    assert_eq!(labels[5].display(), "a1 [m/s²]");
    assert_eq!(unit_token("N·m"), "N_m");
    assert_eq!(unit_token("m³/Hz"), "m3_per_Hz");
    assert_eq!(Label::unitless("ratio").column(), "ratio");
}

#[test]
fn inconsistent_tables_and_unwritable_files_are_typed_errors() {
    let bad = StdHistory {
        times: vec![0.0],
        std: vec![vec![1.0, 2.0]],
        labels: Label::defaults(1),
    };
    assert!(matches!(
        write_csv(&bad, Vec::new()),
        Err(Error::DimensionMismatch { .. })
    ));
    let short = StdHistory {
        times: vec![0.0, 1.0],
        std: vec![vec![1.0]],
        labels: Label::defaults(1),
    };
    assert!(matches!(
        write_csv(&short, Vec::new()),
        Err(Error::DimensionMismatch { .. })
    ));
    let dir = std::env::temp_dir().join("randvib-no-such-dir-7d1f");
    let err = save_csv(&short, dir.join("x.csv")).unwrap_err();
    match &err {
        Error::Io { what, kind, .. } => {
            assert!(what.contains("randvib-no-such-dir-7d1f"));
            assert_eq!(*kind, std::io::ErrorKind::NotFound);
        }
        e => panic!("expected an I/O error, got {e:?}"),
    }
    assert!(err.to_string().contains("check that the directory exists"));
}

#[test]
fn quoted_labels_survive() {
    let h = StdHistory {
        times: vec![0.0],
        std: vec![vec![1.0]],
        labels: vec![Label::new("a,b", "")],
    };
    let mut out = Vec::new();
    write_csv(&h, &mut out).unwrap();
    assert_eq!(String::from_utf8(out).unwrap(), "t_s,\"a,b\"\n0,1e0\n");
}

#[test]
fn save_csv_writes_a_file() {
    let path = std::env::temp_dir().join(format!("randvib-outputs-{}.csv", std::process::id()));
    let h = StdHistory {
        times: vec![0.0, 0.5],
        std: vec![vec![0.0], vec![0.125]],
        labels: Label::list(&[("x1", "m")]),
    };
    save_csv(&h, &path).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    std::fs::remove_file(&path).unwrap();
    assert_eq!(text, "t_s,x1_m\n0,0e0\n0.5,1.25e-1\n");
}

/// Every value of the sample path at the observation times equals the one-path ensemble's
/// mean there: the same path, bit for bit.
fn check_same_path(mc: &MonteCarlo, sys: &StateSpace, c: &Mat<f64>, index: usize) -> SamplePath {
    let path = mc.sample_path(sys, c, index).unwrap();
    let ens = mc.run_paths(sys, c, index..index + 1).unwrap();
    for snap in ens.snapshots() {
        let i = path
            .times
            .iter()
            .position(|&t| t == snap.time())
            .expect("observation time recorded");
        for o in 0..c.nrows() {
            assert_eq!(
                path.values[i][o].to_bits(),
                snap.mean(o).to_bits(),
                "path {index}, output {o}, t = {}",
                snap.time()
            );
        }
    }
    path
}

#[test]
fn sample_path_is_the_runs_own_path() {
    let sys = sdof();
    let c = mat![[1.0, 0.0], [0.0, 1.0], [0.5, -0.25]];
    // Off-grid observation times split steps; a random initial state uses the stream first.
    let mc = MonteCarlo::new(0.0, 2.0, 0.01, 64)
        .unwrap()
        .with_seed(11)
        .with_observation_times(&[0.333, 1.0, 2.0])
        .unwrap()
        .with_initial_mean(Col::from_fn(2, |i| 0.1 * (i + 1) as f64))
        .unwrap()
        .with_initial_covariance(mat![[0.2, 0.05], [0.05, 0.1]])
        .unwrap();
    for index in [0, 5, 63, 1000] {
        check_same_path(&mc, &sys, &c, index);
    }
    let em = mc.clone().with_scheme(Scheme::EulerMaruyama);
    check_same_path(&em, &sys, &c, 3);

    let p = mc.sample_path(&sys, &c, 5).unwrap();
    // Start, 200 grid steps and the off-grid time 0.333.
    assert_eq!(p.times.len(), 202);
    assert_eq!((p.times[0], *p.times.last().unwrap()), (0.0, 2.0));
    assert!(p.times.windows(2).all(|w| w[0] < w[1]));
    assert!(p.times.contains(&0.333));
    assert_eq!((p.path, p.seed), (5, 11));
    // Reproducible, and different for another index or seed.
    assert_eq!(mc.sample_path(&sys, &c, 5).unwrap(), p);
    assert_ne!(mc.sample_path(&sys, &c, 6).unwrap().values, p.values);
    assert_ne!(
        mc.clone()
            .with_seed(12)
            .sample_path(&sys, &c, 5)
            .unwrap()
            .values,
        p.values
    );
    assert_eq!(p.row_count(), p.times.len());
}

#[test]
fn sample_path_of_the_paper_vehicle_has_the_covariance_statistics() {
    // 200 independent paths of the time-varying paper model over 2 s: the spread of the
    // sample-path values at t = 2 s agrees with the covariance propagation's standard
    // deviation (a loose check that the streamed path is a realization of the right process).
    let model = paper_case(MovingInput::Exact, IrregularityLevel::Low).unwrap();
    let mc = MonteCarlo::new(0.0, 2.0, 4e-3, 1).unwrap().with_seed(3);
    let labels = TwoMassVehicle::paper_output_labels();
    let paths = 200;
    let mut sum2 = [0.0f64; 7];
    for i in 0..paths {
        let p = mc
            .sample_path(&model, &model, i)
            .unwrap()
            .with_labels(labels.clone())
            .unwrap();
        let last = p.values.last().unwrap();
        for (s, v) in sum2.iter_mut().zip(last) {
            *s += v * v;
        }
        if i == 0 {
            assert_eq!(p.labels[6].column(), "a2_m_per_s2");
            assert_eq!(p.by_name("x1").unwrap().len(), 501);
        }
    }
    let grid = TimeGrid::spanning(0.0, 2.0, 4e-3).unwrap();
    let cov = output_std(
        &model,
        &mut Exponential::new(&model).unwrap(),
        Mat::zeros(6, 6).as_ref(),
        &grid,
        &model,
        &Schedule::Times(vec![2.0]),
    )
    .unwrap();
    for (j, s2) in sum2.iter().enumerate() {
        let sample = (s2 / paths as f64).sqrt();
        let exact = cov.std[0][j];
        // The sample std of 200 Gaussian values has a relative standard error of 1/sqrt(400).
        assert!(
            (sample / exact - 1.0).abs() < 5.0 / (2.0 * paths as f64).sqrt(),
            "output {j}: sample {sample} vs covariance {exact}"
        );
    }
}

#[test]
fn sample_path_observer_errors_stop_the_path() {
    let sys = sdof();
    let mc = MonteCarlo::new(0.0, 1.0, 0.01, 1).unwrap();
    let mut seen = 0;
    let r = mc.sample_path_with(&sys, &mat![[1.0, 0.0]], 0, |i, _, _| {
        seen += 1;
        if i == 10 {
            Err(Error::NonPositive {
                what: "test stop",
                value: 0.0,
            })
        } else {
            Ok(())
        }
    });
    assert!(matches!(r, Err(Error::NonPositive { .. })));
    assert_eq!(seen, 11);
    let bad = mc.sample_path(&sys, &mat![[1.0, 0.0, 0.0]], 0);
    assert!(matches!(bad, Err(Error::DimensionMismatch { .. })));
}
