//! One harness runs every covariance stepper against every reference problem.

use crate::common;

use common::*;
use faer::Mat;
use randvib::covariance::{CovarianceSolver, Exponential, ThetaMethod, stationary_covariance};
use randvib::{LinearSystem, lyapunov};

/// Runs `solver` on the SDOF from rest for 20 s at h = 1e-3; returns the worst error of each
/// moment scaled by its stationary value, and the worst pointwise relative error for t ≥ 1 s.
fn caughey_stumpf_errors<S: randvib::LinearSystem>(
    osc: &Sdof,
    sys: &S,
    solver: &mut dyn CovarianceSolver<S>,
) -> ([f64; 3], f64) {
    let (sxx, svv) = osc.stationary();
    let h = 1e-3;
    let mut k = Mat::<f64>::zeros(2, 2);
    let mut worst = [0.0f64; 3];
    let mut pointwise = 0.0f64;
    for i in 0..20_000 {
        let t = i as f64 * h;
        solver.step(sys, t, h, k.as_mut()).unwrap();
        let (xx, xv, vv) = osc.moments(t + h);
        worst[0] = worst[0].max((k[(0, 0)] - xx).abs() / sxx);
        worst[1] = worst[1].max((k[(0, 1)] - xv).abs() / (sxx * svv).sqrt());
        worst[2] = worst[2].max((k[(1, 1)] - vv).abs() / svv);
        if t + h >= 1.0 {
            pointwise = pointwise
                .max((k[(0, 0)] - xx).abs() / xx)
                .max((k[(1, 1)] - vv).abs() / vv);
        }
    }
    println!(
        "{} ω={:.3} ζ={}: scaled errors {worst:.2?}, pointwise (t ≥ 1 s) {pointwise:.2e}",
        solver.name(),
        osc.omega,
        osc.zeta
    );
    (worst, pointwise)
}

/// Caughey–Stumpf: every second-order stepper reproduces the closed-form transient moments of
/// an SDOF oscillator from rest to 1e-6 relative at h = 1e-3 over 0–20 s (ω = 1 and 2 rad/s,
/// ζ = 0.05 and 0.02): errors scaled by the stationary moments everywhere, and pointwise
/// relative errors for t ≥ 1 s at ω = 1.
#[test]
fn caughey_stumpf_transient() {
    for &(omega, zeta) in &[(1.0, 0.05), (1.0, 0.02), (2.0, 0.05), (2.0, 0.02)] {
        let osc = Sdof {
            omega,
            zeta,
            s0: 0.7,
        };
        let sys = osc.system();
        for mut solver in second_order_solvers(&sys) {
            let (worst, pointwise) = caughey_stumpf_errors(&osc, &sys, solver.as_mut());
            for w in worst {
                assert!(w <= 1e-6, "{}: {worst:?}", solver.name());
            }
            // Pointwise relative error away from the start, where the moments are not small.
            if omega == 1.0 {
                assert!(pointwise <= 1e-6, "{}: {pointwise}", solver.name());
            }
        }
    }
}

/// At a higher frequency (ω = 2π) the exponential stepper stays exact (to round-off) while
/// Crank–Nicolson's error follows its truncation law, about (ωh)²/12 relative.
#[test]
fn caughey_stumpf_high_frequency() {
    let h = 1e-3;
    for zeta in [0.05, 0.02] {
        let osc = Sdof {
            omega: 2.0 * std::f64::consts::PI,
            zeta,
            s0: 0.7,
        };
        let sys = osc.system();
        let (worst, pointwise) =
            caughey_stumpf_errors(&osc, &sys, &mut Exponential::new(&sys).unwrap());
        assert!(
            worst.iter().all(|&w| w <= 1e-10) && pointwise <= 1e-9,
            "{worst:?} {pointwise}"
        );
        let (worst, _) =
            caughey_stumpf_errors(&osc, &sys, &mut ThetaMethod::crank_nicolson(&sys).unwrap());
        let law = (osc.omega * h).powi(2) / 12.0;
        for w in worst {
            assert!(
                w > 0.3 * law && w < 3.0 * law,
                "CN error {w:e} vs (ωh)²/12 = {law:e}"
            );
        }
    }
}

/// Long runs converge to the algebraic Lyapunov solution.
#[test]
fn steady_state_is_algebraic_lyapunov() {
    for (n, seed) in [(2usize, 1u64), (6, 2), (13, 3)] {
        let sys = random_system(n, 2, seed);
        let kinf = lyapunov::lyap(
            sys.a(),
            {
                let mut m = randvib::SystemMatrices::for_system(&sys).unwrap();
                m.evaluate(&sys, 0.0).unwrap();
                m.q
            }
            .as_ref(),
        )
        .unwrap();
        let kinf2 = stationary_covariance(&sys, 0.0).unwrap();
        assert!(max_diff(&kinf, &kinf2) <= 1e-14 * max_abs(&kinf));
        for mut solver in all_solvers(&sys) {
            let mut k = Mat::<f64>::zeros(n, n);
            let h = 0.01;
            for i in 0..20_000 {
                solver.step(&sys, i as f64 * h, h, k.as_mut()).unwrap();
            }
            let rel = max_diff(&k, &kinf) / max_abs(&kinf);
            assert!(rel <= 1e-10, "{} n={n}: {rel:e}", solver.name());
        }
    }
}

fn run_to<S: LinearSystem>(
    solver: &mut dyn CovarianceSolver<S>,
    sys: &S,
    h: f64,
    t_end: f64,
) -> Mat<f64> {
    let steps = (t_end / h).round() as usize;
    let mut k = Mat::<f64>::zeros(2, 2);
    for i in 0..steps {
        solver.step(sys, i as f64 * h, h, k.as_mut()).unwrap();
    }
    k
}

fn check_order<S: LinearSystem>(
    name: &str,
    expected: f64,
    hs: &[f64],
    sys: &S,
    make: &dyn Fn() -> Box<dyn CovarianceSolver<S>>,
) {
    let t_end = 4.0;
    // Reference: the same scheme at a much finer step, Richardson-extrapolated.
    let fine = 1.0 / 2048.0;
    let k1 = run_to(make().as_mut(), sys, fine, t_end);
    let k2 = run_to(make().as_mut(), sys, fine / 2.0, t_end);
    let p = 2f64.powf(expected);
    let reference = Mat::from_fn(2, 2, |i, j| (p * k2[(i, j)] - k1[(i, j)]) / (p - 1.0));
    let errs: Vec<f64> = hs
        .iter()
        .map(|&h| max_diff(&run_to(make().as_mut(), sys, h, t_end), &reference))
        .collect();
    for w in errs.windows(2) {
        let order = (w[0] / w[1]).log2();
        println!("{name}: observed order {order:.3}");
        assert!(
            (order - expected).abs() < 0.15,
            "{name}: order {order} (errors {errs:?})"
        );
    }
}

/// Measured convergence order 2 for Crank–Nicolson and the exponential stepper (order 1 for
/// backward Euler) on a time-varying problem.
#[test]
fn convergence_orders_on_time_varying_problem() {
    let sys = time_varying_oscillator();
    check_order(
        "crank-nicolson",
        2.0,
        &[0.04, 0.02, 0.01, 0.005],
        &sys,
        &|| Box::new(ThetaMethod::crank_nicolson(&sys).unwrap()),
    );
    check_order(
        "exponential",
        2.0,
        &[0.04, 0.02, 0.01, 0.005],
        &sys,
        &|| Box::new(Exponential::new(&sys).unwrap()),
    );
    check_order("backward-euler", 1.0, &[0.004, 0.002, 0.001], &sys, &|| {
        Box::new(ThetaMethod::backward_euler(&sys).unwrap())
    });
}

/// K stays exactly symmetric (bitwise) for every stepper.
#[test]
fn symmetry_is_exact() {
    let sys = random_system(7, 3, 11);
    for mut solver in all_solvers(&sys) {
        let mut k = Mat::<f64>::zeros(7, 7);
        for i in 0..500 {
            solver
                .step(&sys, i as f64 * 0.01, 0.01, k.as_mut())
                .unwrap();
            for r in 0..7 {
                for c in 0..7 {
                    assert_eq!(
                        k[(r, c)].to_bits(),
                        k[(c, r)].to_bits(),
                        "{}",
                        solver.name()
                    );
                }
            }
        }
    }
}

/// The exponential stepper keeps K positive semidefinite on seeded random stable systems.
#[test]
fn exponential_keeps_psd() {
    for seed in 0..20u64 {
        let n = 2 + (seed as usize % 9);
        let sys = random_system(n, 1, 100 + seed);
        let mut solver = Exponential::new(&sys).unwrap();
        let mut k = Mat::<f64>::zeros(n, n);
        let h = 1e-3 * (1 + seed % 5) as f64;
        for i in 0..300 {
            solver.step(&sys, i as f64 * h, h, k.as_mut()).unwrap();
            let lo = k
                .self_adjoint_eigen(faer::Side::Lower)
                .unwrap()
                .S()
                .column_vector()
                .iter()
                .copied()
                .fold(f64::INFINITY, f64::min);
            assert!(lo >= -1e-14 * max_abs(&k), "seed {seed} step {i}: {lo:e}");
        }
    }
}

/// Cached matrices and factorizations never go stale: stepping with time jumps and changing
/// step sizes gives exactly what a fresh stepper gives for each step.
#[test]
fn caches_follow_time_jumps_and_step_changes() {
    let tv = time_varying_oscillator();
    let lti = Sdof {
        omega: 2.0,
        zeta: 0.1,
        s0: 1.0,
    }
    .system();
    let schedule = [
        (0.0, 0.01),
        (0.01, 0.01),
        (0.5, 0.02),
        (0.52, 0.01),
        (0.53, 0.01),
        (3.0, 0.05),
        (0.1, 0.01),
    ];
    fn check<S: LinearSystem>(sys: &S, schedule: &[(f64, f64)]) {
        let mut k0 = Mat::<f64>::zeros(2, 2);
        k0[(0, 0)] = 0.3;
        k0[(1, 1)] = 0.7;
        type Maker<S> = fn(&S) -> Box<dyn CovarianceSolver<S>>;
        let makers: [Maker<S>; 3] = [
            |s| Box::new(ThetaMethod::crank_nicolson(s).unwrap()),
            |s| Box::new(ThetaMethod::backward_euler(s).unwrap()),
            |s| Box::new(Exponential::new(s).unwrap()),
        ];
        for make in makers {
            let mut cached = make(sys);
            let mut k = k0.clone();
            for &(t, h) in schedule {
                let mut fresh_k = k.clone();
                make(sys).step(sys, t, h, fresh_k.as_mut()).unwrap();
                cached.step(sys, t, h, k.as_mut()).unwrap();
                assert!(
                    max_diff(&k, &fresh_k) <= 1e-15 * max_abs(&k),
                    "{} at t = {t}",
                    cached.name()
                );
            }
        }
    }
    check(&tv, &schedule);
    check(&lti, &schedule);
}

/// A stepper handed a system of other dimensions reports it, also on the time-invariant path.
#[test]
fn other_system_is_a_typed_error() {
    let two = Sdof {
        omega: 2.0,
        zeta: 0.1,
        s0: 1.0,
    }
    .system();
    let three = random_system(3, 1, 5);
    let mut cn = ThetaMethod::crank_nicolson(&two).unwrap();
    let mut k = Mat::<f64>::zeros(2, 2);
    cn.step(&two, 0.0, 0.1, k.as_mut()).unwrap();
    let err = cn.step(&three, 0.1, 0.1, k.as_mut()).unwrap_err();
    assert!(
        matches!(
            err,
            randvib::Error::DimensionMismatch {
                expected: (2, 1),
                found: (3, 1),
                ..
            }
        ),
        "{err}"
    );
    let mut ex = Exponential::new(&two).unwrap();
    ex.step(&two, 0.0, 0.1, k.as_mut()).unwrap();
    assert!(matches!(
        ex.step(&three, 0.1, 0.1, k.as_mut()),
        Err(randvib::Error::DimensionMismatch { .. })
    ));
}
