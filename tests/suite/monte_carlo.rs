//! Monte Carlo engine against closed-form and independently computed moments.
//!
//! All runs are seeded; path counts are small so the file runs in a few seconds.

use faer::{Col, Mat, MatMut, MatRef, mat};
use randvib::discretize::Discretization;
use randvib::monte_carlo::{Ensemble, MonteCarlo, Progress, Scheme, Snapshot};
use randvib::{Error, FnSystem, LinearSystem, OutputMap, StateSpace};
use std::f64::consts::PI;

use crate::common;

use common::lyapunov_kron;

// --- helpers ------------------------------------------------------------------------------

/// Checks the sample standard deviations against exact ones: the exact value must lie in the
/// 95 % interval for at least 90 % of the (output, time) pairs and never be more than 4.5
/// standard errors away. Returns the covered fraction.
fn check_std(ens: &Ensemble, exact: &dyn Fn(usize, f64) -> f64, label: &str) -> f64 {
    let (mut inside, mut total) = (0usize, 0usize);
    for s in ens.snapshots() {
        for (o, m) in s.outputs().iter().enumerate() {
            let want = exact(o, s.time());
            if want == 0.0 {
                assert!(
                    m.std_dev().abs() < 1e-12,
                    "{label}: output {o} at t = {}",
                    s.time()
                );
                continue;
            }
            let (lo, hi) = m.std_dev_ci(0.95).unwrap();
            let z = (m.std_dev() - want) / m.std_dev_std_error();
            assert!(
                z.abs() < 4.5,
                "{label}: output {o} at t = {}: std {} vs exact {want} ({z:.2} standard errors)",
                s.time(),
                m.std_dev()
            );
            total += 1;
            if lo <= want && want <= hi {
                inside += 1;
            }
        }
    }
    let frac = inside as f64 / total as f64;
    eprintln!("{label}: {inside} of {total} 95 % intervals cover the exact value");
    assert!(
        frac >= 0.9,
        "{label}: only {inside} of {total} intervals cover the exact value"
    );
    frac
}

/// SDOF oscillator x'' + 2ζω x' + ω² x = w, E[w w] = 2π S₀ δ.
fn sdof(omega: f64, zeta: f64, s0: f64) -> StateSpace {
    StateSpace::new(
        mat![[0.0, 1.0], [-omega * omega, -2.0 * zeta * omega]],
        mat![[0.0], [1.0]],
        mat![[2.0 * PI * s0]],
    )
    .unwrap()
}

/// Closed-form E[x²](t) of the SDOF oscillator started at rest.
fn sdof_var_x(omega: f64, zeta: f64, s0: f64, t: f64) -> f64 {
    let wd = omega * (1.0 - zeta * zeta).sqrt();
    let r = zeta * omega / wd;
    let s = (wd * t).sin();
    PI * s0 / (2.0 * zeta * omega.powi(3))
        * (1.0
            - (-2.0 * zeta * omega * t).exp()
                * (1.0 + r * (2.0 * wd * t).sin() + 2.0 * r * r * s * s))
}

/// The paper's vehicle (MODEL.md) on the frozen-speed filter F at constant speed `v`:
/// state [x1, x2, u, x1', x2', u'].
fn vehicle_f(v: f64) -> (Mat<f64>, Mat<f64>, f64) {
    let (m1, m2, k1, b1, k2, b2) = (3000.0, 13000.0, 3.0e6, 1.2e5, 1.5e6, 1.0e5);
    let (a, b) = (0.0206, 0.8246);
    let s0 = 4.032e-7 * b * b;
    let mut am = Mat::<f64>::zeros(6, 6);
    am[(0, 3)] = 1.0;
    am[(1, 4)] = 1.0;
    am[(2, 5)] = 1.0;
    let r3 = [
        -(k1 + k2) / m1,
        k2 / m1,
        k1 / m1,
        -(b1 + b2) / m1,
        b2 / m1,
        b1 / m1,
    ];
    let r4 = [k2 / m2, -k2 / m2, 0.0, b2 / m2, -b2 / m2, 0.0];
    let r5 = [0.0, 0.0, -a * b * v * v, 0.0, 0.0, -(a + b) * v];
    for j in 0..6 {
        am[(3, j)] = r3[j];
        am[(4, j)] = r4[j];
        am[(5, j)] = r5[j];
    }
    let mut bm = Mat::<f64>::zeros(6, 1);
    bm[(5, 0)] = v.powf(1.5);
    (am, bm, 2.0 * PI * s0)
}

/// Outputs x1, x2, u, x1', x2', x1'', x2'' (the accelerations are rows 3 and 4 of A).
fn vehicle_outputs(a: &Mat<f64>) -> Mat<f64> {
    Mat::from_fn(7, 6, |o, j| match o {
        0..=4 => {
            if j == o {
                1.0
            } else {
                0.0
            }
        }
        5 => a[(3, j)],
        _ => a[(4, j)],
    })
}

fn quad(c: MatRef<'_, f64>, k: &Mat<f64>, o: usize) -> f64 {
    let n = k.nrows();
    let mut s = 0.0;
    for i in 0..n {
        for j in 0..n {
            s += c[(o, i)] * k[(i, j)] * c[(o, j)];
        }
    }
    s
}

// --- accuracy -------------------------------------------------------------------------------

#[test]
fn sdof_from_rest_matches_closed_form_and_covariance_recursion() {
    let (omega, zeta, s0) = (2.0 * PI, 0.2, 0.01);
    let sys = sdof(omega, zeta, s0);
    let h = 0.01;
    let times: Vec<f64> = (1..=20).map(|k| 0.5 * k as f64).collect();
    let mc = MonteCarlo::new(0.0, 10.0, h, 3000)
        .unwrap()
        .with_seed(11)
        .with_observation_times(&times)
        .unwrap();
    let ens = mc.run(&sys, &Mat::<f64>::identity(2, 2)).unwrap();
    assert_eq!(ens.paths(), 3000);
    assert_eq!(ens.snapshots().len(), 20);
    // Exact covariance on the grid by K ← Φ K Φᵀ + Q_d (exact for a time-invariant system).
    let mut d = Discretization::new(2);
    let q = mat![[0.0, 0.0], [0.0, 2.0 * PI * s0]];
    d.compute(sys.a(), q.as_ref(), h).unwrap();
    let mut k = Mat::<f64>::zeros(2, 2);
    let mut kvar = Vec::new();
    for step in 1..=1000 {
        k = d.phi() * &k * d.phi().transpose() + d.qd();
        if step % 50 == 0 {
            kvar.push((k[(0, 0)], k[(1, 1)]));
        }
    }
    // The recursion agrees with the closed form (independent check of the reference).
    for (i, &t) in times.iter().enumerate() {
        let cf = sdof_var_x(omega, zeta, s0, t);
        assert!((kvar[i].0 / cf - 1.0).abs() < 1e-9, "t = {t}");
    }
    check_std(
        &ens,
        &|o, t| {
            let i = (t / 0.5).round() as usize - 1;
            if o == 0 {
                sdof_var_x(omega, zeta, s0, t).sqrt()
            } else {
                kvar[i].1.sqrt()
            }
        },
        "SDOF",
    );
    // Means stay near zero.
    for s in ens.snapshots() {
        for m in s.outputs() {
            assert!(m.mean().abs() < 4.5 * m.mean_std_error());
        }
    }
}

#[test]
fn vehicle_stationary_start_keeps_stationary_std() {
    let v = 100.0 / 3.6;
    let (a, b, w) = vehicle_f(v);
    let q = &b * b.transpose() * faer::Scale(w);
    let k0 = lyapunov_kron(a.as_ref(), q.as_ref());
    let c = vehicle_outputs(&a);
    // The hand-typed model reproduces MODEL.md's stationary values.
    let model_md = [
        7.881883534697e-3,
        8.298397108084e-3,
        7.745393895949e-3,
        2.1907687623e-2,
        2.6608049895e-2,
        0.6326229024518,
        0.2452831883695,
    ];
    for (o, want) in model_md.iter().enumerate() {
        let got = quad(c.as_ref(), &k0, o).sqrt();
        assert!(
            (got / want - 1.0).abs() < 1e-8,
            "output {o}: {got} vs {want}"
        );
    }
    let sys = StateSpace::new(a.clone(), b, mat![[w]]).unwrap();
    let times: Vec<f64> = (0..=20).map(|k| 0.25 * k as f64).collect();
    let mc = MonteCarlo::new(0.0, 5.0, 2e-3, 2000)
        .unwrap()
        .with_seed(2026)
        .with_initial_covariance(k0)
        .unwrap()
        .with_observation_times(&times)
        .unwrap();
    let ens = mc.run(&sys, &c).unwrap();
    check_std(&ens, &|o, _| model_md[o], "vehicle F stationary");
}

#[test]
fn mean_under_deterministic_forcing_matches_closed_form() {
    // x'' + 2ζω x' + ω² x = F0 + w: mean (F0/ω²)(1 − e^{−ζωt}(cos ω_d t + r sin ω_d t)).
    let (omega, zeta, f0): (f64, f64, f64) = (3.0, 0.1, 2.0);
    let wd = omega * (1.0 - zeta * zeta).sqrt();
    let r = zeta * omega / wd;
    let mean_x = |t: f64| {
        f0 / (omega * omega)
            * (1.0 - (-zeta * omega * t).exp() * ((wd * t).cos() + r * (wd * t).sin()))
    };
    // Observation times off the grid split steps; the output map C(t) = [cos t, 0] varies.
    struct Rotating;
    impl OutputMap for Rotating {
        fn output_dim(&self) -> usize {
            2
        }
        fn output_into(&self, t: f64, mut c: MatMut<'_, f64>) {
            c[(0, 0)] = 1.0;
            c[(0, 1)] = 0.0;
            c[(1, 0)] = t.cos();
            c[(1, 1)] = 0.0;
        }
    }
    let times = [0.0, 0.333, 1.0, 2.0101, 4.5, 7.0];
    for (s0, paths) in [(0.0, 64), (0.02, 2000)] {
        let sys = sdof(omega, zeta, s0)
            .with_forcing(Col::from_fn(2, |i| if i == 1 { f0 } else { 0.0 }))
            .unwrap();
        let mc = MonteCarlo::new(0.0, 7.0, 0.01, paths)
            .unwrap()
            .with_seed(5)
            .with_observation_times(&times)
            .unwrap();
        let ens = mc.run(&sys, &Rotating).unwrap();
        for s in ens.snapshots() {
            let t = s.time();
            let (m0, m1) = (s.outputs()[0], s.outputs()[1]);
            if s0 == 0.0 {
                // Without noise every path is the exact mean (Γ is exact for constant forcing).
                assert!((m0.mean() - mean_x(t)).abs() < 1e-12, "t = {t}");
                assert!((m1.mean() - t.cos() * mean_x(t)).abs() < 1e-12, "t = {t}");
            } else if t > 0.0 {
                let z = (m0.mean() - mean_x(t)) / m0.mean_std_error();
                assert!(z.abs() < 4.5, "t = {t}: {z}");
            }
        }
    }
}

#[test]
fn euler_maruyama_is_visibly_biased_at_a_coarse_step() {
    let v = 100.0 / 3.6;
    let (a, b, w) = vehicle_f(v);
    let q = &b * b.transpose() * faer::Scale(w);
    let k0 = lyapunov_kron(a.as_ref(), q.as_ref());
    let c = vehicle_outputs(&a);
    let exact_std = quad(c.as_ref(), &k0, 5).sqrt();
    let sys = StateSpace::new(a.clone(), b, mat![[w]]).unwrap();
    let h = 5e-3;
    let run = |scheme| {
        MonteCarlo::new(0.0, 3.0, h, 1500)
            .unwrap()
            .with_seed(9)
            .with_scheme(scheme)
            .with_initial_covariance(k0.clone())
            .unwrap()
            .with_observation_times(&[3.0])
            .unwrap()
            .run(&sys, &c)
            .unwrap()
    };
    let ex = run(Scheme::Exact).snapshots()[0].outputs()[5];
    let em = run(Scheme::EulerMaruyama).snapshots()[0].outputs()[5];
    let z_ex = (ex.std_dev() - exact_std) / ex.std_dev_std_error();
    let z_em = (em.std_dev() - exact_std) / em.std_dev_std_error();
    eprintln!(
        "x1'' std: exact {exact_std}, exact scheme {} ({z_ex:.2} se), Euler-Maruyama {} ({z_em:.2} se)",
        ex.std_dev(),
        em.std_dev()
    );
    assert!(z_ex.abs() < 4.5, "exact: {z_ex}");
    assert!(
        z_em > 6.0,
        "Euler–Maruyama should overestimate x1'' std: {} vs {exact_std} ({z_em})",
        em.std_dev()
    );
}

// --- reproducibility and merging ------------------------------------------------------------

fn ou_run(paths: usize) -> MonteCarlo {
    MonteCarlo::new(0.0, 1.0, 0.01, paths)
        .unwrap()
        .with_seed(77)
        .with_observation_times(&[0.1, 0.5, 1.0])
        .unwrap()
}

#[test]
fn results_do_not_depend_on_thread_count_or_grouping() {
    let sys = sdof(5.0, 0.3, 0.1);
    let c = Mat::<f64>::identity(2, 2);
    let mc = ou_run(300);
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let three = rayon::ThreadPoolBuilder::new()
        .num_threads(3)
        .build()
        .unwrap();
    let a = one.install(|| mc.run(&sys, &c).unwrap());
    let b = three.install(|| mc.run(&sys, &c).unwrap());
    assert_eq!(a, b, "bitwise identical across thread counts");
    // Fewer paths in flight: the same paths, merged in a different association.
    let small = mc
        .clone()
        .with_paths_in_flight(64)
        .unwrap()
        .run(&sys, &c)
        .unwrap();
    for (sa, sb) in a.snapshots().iter().zip(small.snapshots()) {
        for (ma, mb) in sa.outputs().iter().zip(sb.outputs()) {
            assert!((ma.mean() - mb.mean()).abs() < 1e-13 * ma.std_dev());
            assert!((ma.std_dev() / mb.std_dev() - 1.0).abs() < 1e-12);
            assert!((ma.kurtosis() / mb.kurtosis() - 1.0).abs() < 1e-10);
        }
    }
}

#[test]
fn merged_shards_equal_one_run() {
    let sys = sdof(5.0, 0.3, 0.1);
    let c = Mat::<f64>::identity(2, 2);
    let mc = ou_run(250);
    let whole = mc.run(&sys, &c).unwrap();
    let mut shards = mc.run_paths(&sys, &c, 0..70).unwrap();
    shards
        .merge(&mc.run_paths(&sys, &c, 70..200).unwrap())
        .unwrap();
    shards
        .merge(&mc.run_paths(&sys, &c, 200..250).unwrap())
        .unwrap();
    assert_eq!(shards.paths(), 250);
    for (sa, sb) in whole.snapshots().iter().zip(shards.snapshots()) {
        for (ma, mb) in sa.outputs().iter().zip(sb.outputs()) {
            assert_eq!(ma.count(), mb.count());
            assert!((ma.mean() - mb.mean()).abs() < 1e-13 * ma.std_dev());
            assert!((ma.std_dev() / mb.std_dev() - 1.0).abs() < 1e-12);
            assert!((ma.skewness() - mb.skewness()).abs() < 1e-10);
        }
    }
    // Mismatched ensembles do not merge.
    let other = MonteCarlo::new(0.0, 1.0, 0.01, 10)
        .unwrap()
        .run(&sys, &c)
        .unwrap();
    assert!(matches!(
        shards.merge(&other),
        Err(Error::DimensionMismatch { .. })
    ));
}

#[test]
fn value_stability_of_a_seeded_run() {
    // One path of the SDOF oscillator, seed 12345: the path itself is the "mean". These numbers
    // pin the random streams (xoshiro256++ / SplitMix64 seeding / ziggurat) and the stepping;
    // a change here changes every seeded result users have recorded.
    let sys = sdof(2.0 * PI, 0.05, 1.0);
    let mc = MonteCarlo::new(0.0, 0.03, 0.01, 1)
        .unwrap()
        .with_seed(12345)
        .with_observation_times(&[0.01, 0.02, 0.03])
        .unwrap();
    let ens = mc.run(&sys, &Mat::<f64>::identity(2, 2)).unwrap();
    let got: Vec<[f64; 2]> = ens
        .snapshots()
        .iter()
        .map(|s| [s.mean(0), s.mean(1)])
        .collect();
    let pinned: [[f64; 2]; 3] = PINNED;
    for (g, p) in got.iter().zip(pinned.iter()) {
        for k in 0..2 {
            assert!((g[k] - p[k]).abs() <= 1e-12 * p[k].abs(), "got {got:?}");
        }
    }
}

/// Recorded from the first release of the engine.
const PINNED: [[f64; 2]; 3] = [
    [0.0008479729424826485, 0.04180775686498088],
    [0.0025874541868545937, -0.02282018976219863],
    [0.004037595132240539, 0.3037722767513845],
];

// --- callbacks --------------------------------------------------------------------------------

#[test]
fn observer_and_progress_are_called() {
    let sys = sdof(5.0, 0.3, 0.1);
    let c = Mat::<f64>::identity(2, 2);
    let mc = MonteCarlo::new(0.0, 3.0, 0.01, 100)
        .unwrap()
        .with_observation_times(&[3.0, 1.0, 2.0])
        .unwrap()
        .with_paths_in_flight(64)
        .unwrap();
    let mut seen = Vec::new();
    let mut prog: Vec<Progress> = Vec::new();
    let ens = mc
        .run_with(
            &sys,
            &c,
            0..100,
            &mut |_, _, s: &Snapshot| seen.push(s.time()),
            &mut |p| prog.push(p),
        )
        .unwrap();
    assert_eq!(seen, vec![1.0, 2.0, 3.0]);
    assert_eq!(ens.snapshots().len(), 3);
    assert!(prog.len() >= 4);
    assert!(prog.windows(2).all(|w| w[1].fraction >= w[0].fraction));
    let last = prog.last().unwrap();
    assert_eq!(
        (last.paths_done, last.paths_total, last.fraction),
        (100, 100, 1.0)
    );
    assert_eq!(mc.observation_times(), &[1.0, 2.0, 3.0]);
    assert_eq!(mc.paths(), 100);
}

// --- validation -------------------------------------------------------------------------------

#[test]
fn invalid_configurations_are_typed_errors() {
    assert!(matches!(
        MonteCarlo::new(0.0, 1.0, 0.01, 0),
        Err(Error::NonPositive {
            what: "number of paths",
            ..
        })
    ));
    for h in [0.0, -0.1, f64::NAN] {
        assert!(matches!(
            MonteCarlo::new(0.0, 1.0, h, 10),
            Err(Error::NonPositive {
                what: "time step h",
                ..
            })
        ));
    }
    assert!(matches!(
        MonteCarlo::new(1.0, 1.0, 0.1, 10),
        Err(Error::NonPositive { .. })
    ));
    assert!(matches!(
        MonteCarlo::new(f64::NAN, 1.0, 0.1, 10),
        Err(Error::NonFinite { .. })
    ));
    let mc = MonteCarlo::new(0.0, 1.0, 0.01, 10).unwrap();
    for t in [-0.5, 1.5, f64::NAN] {
        assert!(matches!(
            mc.clone().with_observation_times(&[0.5, t]),
            Err(Error::OutOfRange {
                what: "observation time",
                ..
            })
        ));
    }
    assert!(mc.clone().with_observation_times(&[]).is_err());
    assert!(mc.clone().with_paths_in_flight(0).is_err());
    assert!(
        mc.clone()
            .with_initial_mean(Col::from_fn(2, |_| f64::NAN))
            .is_err()
    );
    assert!(matches!(
        mc.clone()
            .with_initial_covariance(mat![[1.0, 0.0], [0.0, -1.0]]),
        Err(Error::NotPositiveSemidefinite { .. })
    ));
    let sys = sdof(5.0, 0.3, 0.1);
    let c = Mat::<f64>::identity(2, 2);
    assert!(matches!(
        mc.run_paths(&sys, &c, 5..5),
        Err(Error::NonPositive {
            what: "number of paths",
            ..
        })
    ));
    let wrong = mc.clone().with_initial_mean(Col::zeros(3)).unwrap();
    assert!(matches!(
        wrong.run(&sys, &c),
        Err(Error::DimensionMismatch { .. })
    ));
}

#[test]
fn non_finite_states_and_matrices_are_reported() {
    // An unstable system overflows: reported as a non-finite path state.
    let sys = StateSpace::new(mat![[800.0]], mat![[1.0]], mat![[1.0]]).unwrap();
    let mc = MonteCarlo::new(0.0, 2.0, 0.1, 4).unwrap();
    let err = mc.run(&sys, &mat![[1.0]]).unwrap_err();
    assert!(matches!(err, Error::NonFinite { .. }), "{err:?}");
    for scheme in [Scheme::Exact, Scheme::EulerMaruyama] {
        // A closure that produces NaN after t = 0.5.
        let sys = FnSystem::new(
            1,
            1,
            |t: f64, mut a: MatMut<'_, f64>| a[(0, 0)] = if t > 0.5 { f64::NAN } else { -1.0 },
            |_t: f64, mut b: MatMut<'_, f64>| b[(0, 0)] = 1.0,
            mat![[1.0]],
        )
        .unwrap();
        let mc = MonteCarlo::new(0.0, 1.0, 0.1, 4)
            .unwrap()
            .with_scheme(scheme);
        let err = mc.run(&sys, &mat![[1.0]]).unwrap_err();
        assert!(
            matches!(err, Error::SystemNotFinite { .. }),
            "{scheme:?}: {err:?}"
        );
        assert_eq!(sys.state_dim(), 1);
    }
}
