//! The fourth-order Magnus stepper and the adaptive driver: order, exactness, positivity,
//! error control and bad input.

use crate::common;

use faer::{Mat, MatMut, mat};
use randvib::covariance::{CovarianceSolver, Exponential, Magnus4, Stepper};
use randvib::{Error, FnSystem, LinearSystem, StateSpace};

/// A smooth time-varying 3-state system with a full-rank noise input.
fn ltv3() -> impl LinearSystem {
    FnSystem::new(
        3,
        2,
        |t: f64, mut a: MatMut<'_, f64>| {
            a[(0, 0)] = -1.0 + 0.5 * t.sin();
            a[(0, 1)] = 1.0;
            a[(0, 2)] = 0.0;
            a[(1, 0)] = -2.0 - t.cos();
            a[(1, 1)] = -0.5;
            a[(1, 2)] = 0.3 * (2.0 * t).sin();
            a[(2, 0)] = 0.2;
            a[(2, 1)] = 0.1 * t.cos();
            a[(2, 2)] = -1.5;
        },
        |t: f64, mut b: MatMut<'_, f64>| {
            b[(0, 0)] = 0.3 + 0.2 * t.cos();
            b[(1, 0)] = 1.0;
            b[(2, 0)] = 0.5 * t.sin();
            b[(0, 1)] = 0.0;
            b[(1, 1)] = 0.2;
            b[(2, 1)] = 0.7;
        },
        mat![[1.0, 0.0], [0.0, 0.5]],
    )
    .unwrap()
}

fn k0_3() -> Mat<f64> {
    mat![[0.2, 0.05, 0.0], [0.05, 0.3, -0.02], [0.0, -0.02, 0.1]]
}

/// `K(t_end)` from fixed steps of `solver`.
fn fixed<S: LinearSystem>(
    sys: &S,
    solver: &mut dyn CovarianceSolver<S>,
    k0: &Mat<f64>,
    t_end: f64,
    steps: usize,
) -> Mat<f64> {
    let mut k = k0.clone();
    let h = t_end / steps as f64;
    for i in 0..steps {
        solver.step(sys, i as f64 * h, h, k.as_mut()).unwrap();
    }
    k
}

fn max_diff(a: &Mat<f64>, b: &Mat<f64>) -> f64 {
    let mut d = 0.0f64;
    for j in 0..a.ncols() {
        for i in 0..a.nrows() {
            d = d.max((a[(i, j)] - b[(i, j)]).abs());
        }
    }
    d
}

/// Observed order from h, h/2, h/4 against a reference 64 times finer (its error is
/// 4⁻⁶·… of the coarsest: negligible), both within ±0.2 of 4.
#[test]
fn magnus4_observed_order_is_four() {
    let sys = ltv3();
    let k0 = k0_3();
    let t_end = 3.0;
    let mut m4 = Magnus4::new(&sys).unwrap();
    assert_eq!((m4.name(), m4.order()), ("magnus-4", 4));
    let reference = fixed(&sys, &mut m4, &k0, t_end, 30 * 64);
    let errors: Vec<f64> = [30, 60, 120]
        .iter()
        .map(|&s| max_diff(&fixed(&sys, &mut m4, &k0, t_end, s), &reference))
        .collect();
    let p1 = (errors[0] / errors[1]).log2();
    let p2 = (errors[1] / errors[2]).log2();
    println!("Magnus-4 errors {errors:?}, observed orders {p1:.3} {p2:.3}");
    assert!(
        (p1 - 4.0).abs() <= 0.2 && (p2 - 4.0).abs() <= 0.2,
        "{p1} {p2}"
    );
    // The midpoint exponential on the same problem is second order, for contrast.
    let mut ex = Exponential::new(&sys).unwrap();
    let e1 = max_diff(&fixed(&sys, &mut ex, &k0, t_end, 60), &reference);
    let e2 = max_diff(&fixed(&sys, &mut ex, &k0, t_end, 120), &reference);
    assert!(((e1 / e2).log2() - 2.0).abs() < 0.3);
    assert!(errors[2] < e2 / 100.0);
}

/// Independent reference: the vectorized covariance equation integrated by classical RK4 at
/// a tiny step (its own error ≪ 1e-12 here).
#[test]
fn magnus4_agrees_with_an_independent_solution() {
    let sys = ltv3();
    let n = 3;
    let k0 = k0_3();
    let t_end = 2.0;
    let (mut a, mut b) = (Mat::<f64>::zeros(n, n), Mat::<f64>::zeros(n, 2));
    let w = mat![[1.0, 0.0], [0.0, 0.5]];
    let mut rhs = |t: f64, k: &Mat<f64>| -> Mat<f64> {
        sys.drift_into(t, a.as_mut());
        sys.diffusion_into(t, b.as_mut());
        let ak = &a * k;
        &ak + ak.transpose() + &b * &w * b.transpose()
    };
    let steps = 20_000;
    let h = t_end / steps as f64;
    let mut k = k0.clone();
    for i in 0..steps {
        let t = i as f64 * h;
        let k1 = rhs(t, &k);
        let k2 = rhs(t + 0.5 * h, &(&k + &k1 * (0.5 * h)));
        let k3 = rhs(t + 0.5 * h, &(&k + &k2 * (0.5 * h)));
        let k4 = rhs(t + h, &(&k + &k3 * h));
        k = &k + (&k1 + &k2 * 2.0 + &k3 * 2.0 + &k4) * (h / 6.0);
    }
    let mut m4 = Magnus4::new(&sys).unwrap();
    let km = fixed(&sys, &mut m4, &k0, t_end, 400);
    let d = max_diff(&km, &k);
    println!("Magnus-4 at h = 5e-3 vs RK4 at h = 1e-4: {d:.3e}");
    assert!(d < 1e-10, "{d:e}");
}

/// Exact for a time-invariant system at any step: matches the exponential stepper (also
/// exact) and the closed form of a scalar equation.
#[test]
fn magnus4_is_exact_for_time_invariant_systems() {
    let sys = StateSpace::new(
        mat![[0.0, 1.0], [-40.0, -0.8]],
        mat![[0.0], [1.0]],
        mat![[3.0]],
    )
    .unwrap();
    let k0 = mat![[0.01, 0.0], [0.0, 0.2]];
    let mut m4 = Magnus4::new(&sys).unwrap();
    let mut ex = Exponential::new(&sys).unwrap();
    for (steps, t_end) in [(1, 2.0), (4, 2.0), (10, 5.0)] {
        let a = fixed(&sys, &mut m4, &k0, t_end, steps);
        let b = fixed(&sys, &mut ex, &k0, t_end, steps);
        let fine = fixed(&sys, &mut ex, &k0, t_end, steps * 16);
        let scale = b[(1, 1)].abs();
        assert!(max_diff(&a, &b) <= 1e-12 * scale);
        assert!(max_diff(&a, &fine) <= 1e-11 * scale);
    }
    // A different system of the same size does not reuse the cached transition.
    let other = StateSpace::new(
        mat![[0.0, 1.0], [-10.0, -0.8]],
        mat![[0.0], [1.0]],
        mat![[3.0]],
    )
    .unwrap();
    let mut k = k0.clone();
    m4.step(&sys, 0.0, 0.5, k.as_mut()).unwrap();
    let mut k_other = k0.clone();
    m4.step(&other, 0.0, 0.5, k_other.as_mut()).unwrap();
    let mut k_ref = k0.clone();
    Exponential::new(&other)
        .unwrap()
        .step(&other, 0.0, 0.5, k_ref.as_mut())
        .unwrap();
    assert!(max_diff(&k_other, &k_ref) < 1e-13);
    let sc = StateSpace::new(mat![[-1.0]], mat![[1.0]], mat![[2.0]]).unwrap();
    let mut m = Magnus4::new(&sc).unwrap();
    let mut k = Mat::<f64>::zeros(1, 1);
    m.step(&sc, 0.0, 3.0, k.as_mut()).unwrap();
    assert!((k[(0, 0)] - (1.0 - (-6.0f64).exp())).abs() < 1e-15);
}

fn min_eigenvalue(k: &Mat<f64>) -> f64 {
    k.self_adjoint_eigenvalues(faer::Side::Lower)
        .unwrap()
        .into_iter()
        .fold(f64::INFINITY, f64::min)
}

/// Positivity: `Φ K Φᵀ + Q_d` with `Q_d` a positive combination of congruences of `Ω₁₂`.
/// Time-invariant (`Ω₁₂ = h Q`) and time-varying with full-rank `Q` at resolved steps: the
/// result stays positive semidefinite from a rank-deficient start.
#[test]
fn magnus4_keeps_covariances_positive_when_omega12_is() {
    let sys = ltv3();
    let mut m4 = Magnus4::new(&sys).unwrap();
    let mut k = Mat::<f64>::zeros(3, 3);
    let h = 0.05;
    for i in 0..200 {
        m4.step(&sys, i as f64 * h, h, k.as_mut()).unwrap();
        let norm = k[(0, 0)].max(k[(1, 1)]).max(k[(2, 2)]);
        assert!(min_eigenvalue(&k) >= -1e-14 * norm, "step {i}");
    }
    let ti = StateSpace::new(
        mat![[0.0, 1.0, 0.0], [-40.0, -0.8, 5.0], [0.0, 0.0, -3.0]],
        mat![[0.0], [0.0], [1.0]],
        mat![[3.0]],
    )
    .unwrap();
    let mut m4 = Magnus4::new(&ti).unwrap();
    let mut k = Mat::<f64>::zeros(3, 3);
    for i in 0..50 {
        m4.step(&ti, i as f64 * 0.3, 0.3, k.as_mut()).unwrap();
        let norm = k[(0, 0)].max(k[(1, 1)]).max(k[(2, 2)]);
        assert!(min_eigenvalue(&k) >= -1e-14 * norm, "step {i}");
    }
}

/// When the commutator makes `Ω₁₂` indefinite (rank-one `Q(t)` varying fast over a large
/// step), `Q_d` is indefinite: the step reports it and never clamps.
#[test]
fn magnus4_reports_lost_positivity_instead_of_clamping() {
    let sys = FnSystem::new(
        2,
        1,
        |_t: f64, mut a: MatMut<'_, f64>| {
            a[(0, 0)] = -1.053029680230474 - 3.0;
            a[(0, 1)] = -2.5289855816394247;
            a[(1, 0)] = 1.0375698417559283;
            a[(1, 1)] = -2.285036035304984 - 3.0;
        },
        |t: f64, mut b: MatMut<'_, f64>| {
            b[(0, 0)] = (1.0 + 0.9 * (9.594296488908604 * t).sin()).sqrt();
            b[(1, 0)] = 0.0;
        },
        mat![[1.0]],
    )
    .unwrap();
    let mut m4 = Magnus4::new(&sys).unwrap();
    let mut k = Mat::<f64>::zeros(2, 2);
    let h = 0.4793681015899891;
    match m4.step(&sys, 0.0, h, k.as_mut()) {
        Err(Error::LostPositivity { scheme, t, .. }) => {
            assert_eq!((scheme, t), ("magnus-4", 0.0));
        }
        other => panic!("expected LostPositivity, got {other:?}"),
    }
    // K is untouched by the failed step; smaller steps resolve Q(t) and stay positive.
    assert_eq!(k, Mat::<f64>::zeros(2, 2));
    let steps = 48;
    for i in 0..steps {
        let hs = h / steps as f64;
        m4.step(&sys, i as f64 * hs, hs, k.as_mut()).unwrap();
    }
    assert!(min_eigenvalue(&k) >= -1e-14 * k[(0, 0)]);
}

// ---------------------------------------------------------------------------------------
// The adaptive driver.

use randvib::covariance::{AdaptiveMagnus, AdaptiveOptions, Schedule, propagate_adaptive};

/// Deterministic pseudo-random numbers in [-1, 1) (xorshift64*).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let x = self.0.wrapping_mul(0x2545_f491_4f6c_dd1d);
        (x >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }
}

/// A random stable time-varying system: `A(t) = A₀ + sin(ωt + φ) A₁` with `A₀` shifted so
/// its symmetric part is negative definite beyond `‖A₁‖`, `B(t) = B₀ + cos(ω₂ t) B₁`.
#[allow(clippy::type_complexity)]
fn random_ltv(seed: u64) -> (usize, Box<dyn LinearSystem>) {
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15 ^ seed.wrapping_mul(0x1000_0000_01b3));
    let n = 2 + (seed as usize % 4);
    let m = 1 + (seed as usize % 2);
    let a0 = Mat::from_fn(n, n, |_, _| 2.0 * rng.next());
    let a1 = Mat::from_fn(n, n, |_, _| 0.5 * rng.next());
    let b0 = Mat::from_fn(n, m, |_, _| rng.next());
    let b1 = Mat::from_fn(n, m, |_, _| 0.5 * rng.next());
    let (w1, w2, phase) = (
        1.0 + 2.0 * rng.next().abs(),
        0.5 + rng.next().abs(),
        rng.next(),
    );
    // Shift: the largest eigenvalue of the symmetric part of A₀ + ‖A₁‖ + 0.3.
    let sym = Mat::from_fn(n, n, |i, j| 0.5 * (a0[(i, j)] + a0[(j, i)]));
    let top = sym
        .self_adjoint_eigenvalues(faer::Side::Lower)
        .unwrap()
        .into_iter()
        .fold(f64::NEG_INFINITY, f64::max);
    let norm1: f64 = (0..n)
        .map(|j| (0..n).map(|i| a1[(i, j)].abs()).sum::<f64>())
        .fold(0.0, f64::max);
    let shift = top + norm1 + 0.3;
    let sys = FnSystem::new(
        n,
        m,
        move |t: f64, mut a: MatMut<'_, f64>| {
            let s = (w1 * t + phase).sin();
            for j in 0..n {
                for i in 0..n {
                    a[(i, j)] = a0[(i, j)] + s * a1[(i, j)] - if i == j { shift } else { 0.0 };
                }
            }
        },
        move |t: f64, mut b: MatMut<'_, f64>| {
            let c = (w2 * t).cos();
            for j in 0..m {
                for i in 0..n {
                    b[(i, j)] = b0[(i, j)] + c * b1[(i, j)];
                }
            }
        },
        Mat::identity(m, m),
    )
    .unwrap();
    (n, Box::new(sys))
}

/// Fixed-step Magnus-4 observed every `every` seconds.
fn fixed_history(
    sys: &dyn LinearSystem,
    k0: &Mat<f64>,
    t_end: f64,
    h: f64,
    every: f64,
) -> Vec<Mat<f64>> {
    let mut m4 = Magnus4::new(sys).unwrap();
    let mut k = k0.clone();
    let steps = (t_end / h).round() as usize;
    let per = (every / h).round() as usize;
    let mut out = vec![k.clone()];
    for i in 0..steps {
        m4.step(sys, i as f64 * h, h, k.as_mut()).unwrap();
        if (i + 1) % per == 0 {
            out.push(k.clone());
        }
    }
    out
}

/// `max_ij |K − K_ref| / (atol + rtol √(K_ref,ii K_ref,jj))`.
fn scaled_error(k: MatRef<'_, f64>, r: &Mat<f64>, rtol: f64, atol: f64) -> f64 {
    let mut e = 0.0f64;
    for j in 0..r.ncols() {
        for i in 0..r.nrows() {
            let s = (r[(i, i)] * r[(j, j)]).abs().sqrt();
            e = e.max((k[(i, j)] - r[(i, j)]).abs() / (atol + rtol * s));
        }
    }
    e
}

use faer::MatRef;

/// The controller is honest: over 24 seeded random time-varying problems and tolerances
/// 1e-4 … 1e-9, the actual error at every observation is within 10× the requested tolerance
/// (in the norm the tolerance is stated in), against fixed-step Magnus-4 at h = 1e-3.
#[test]
fn adaptive_error_control_is_honest() {
    honesty(0..24);
}

/// The same on 24 problems the error norm's constant κ was *not* calibrated on (seeds
/// 100–123; κ was chosen on seeds 0–23, theory §14): the calibration holds out of sample.
#[test]
fn adaptive_error_control_is_honest_on_problems_outside_the_calibration() {
    honesty(100..124);
}

fn honesty(seeds: std::ops::Range<u64>) {
    let t_end = 5.0;
    let every = 0.5;
    let mut worst_overall = 0.0f64;
    let mut total_steps = 0;
    for seed in seeds {
        let (n, sys) = random_ltv(seed);
        // Half the runs from K(0) = 0 (rank-deficient start), half from a full covariance.
        let k0 = if seed % 2 == 0 {
            Mat::<f64>::zeros(n, n)
        } else {
            Mat::from_fn(n, n, |i, j| if i == j { 0.5 } else { 0.1 })
        };
        let reference = fixed_history(&*sys, &k0, t_end, 1e-3, every);
        for tol in [1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9] {
            let (rtol, atol) = (tol, 1e-3 * tol);
            let mut k = k0.clone();
            let mut worst = 0.0f64;
            let stats = propagate_adaptive(
                &*sys,
                0.0,
                t_end,
                k.as_mut(),
                &Schedule::EverySeconds(every),
                &AdaptiveOptions::new(rtol, atol),
                |i, t, k| {
                    assert!((t - i as f64 * every).abs() < 1e-12);
                    worst = worst.max(scaled_error(k, &reference[i], rtol, atol));
                },
            )
            .unwrap();
            assert_eq!(stats.observations.len(), reference.len());
            total_steps += stats.accepted;
            println!(
                "seed {seed:2} n {n} tol {tol:.0e}: error/tol {worst:.3} ({} accepted, {} rejected)",
                stats.accepted, stats.rejected
            );
            worst_overall = worst_overall.max(worst);
            assert!(
                worst <= 10.0,
                "seed {seed} tol {tol:e}: error/tol = {worst}"
            );
        }
    }
    println!("worst error/tol over all runs: {worst_overall:.3}, {total_steps} accepted steps");
}

/// Observations land exactly on the requested times; a time-invariant system is exact with
/// few steps.
#[test]
fn adaptive_lands_on_observations_and_is_exact_for_time_invariant_systems() {
    let sys = StateSpace::new(
        mat![[0.0, 1.0], [-40.0, -0.8]],
        mat![[0.0], [1.0]],
        mat![[3.0]],
    )
    .unwrap();
    let k0 = mat![[0.01, 0.0], [0.0, 0.2]];
    let times = vec![0.3, 1.7, 1.0 / 3.0, 9.0];
    let mut seen = Vec::new();
    let mut k = k0.clone();
    let mut adaptive = AdaptiveMagnus::new(&sys).unwrap();
    let stats = adaptive
        .propagate(
            &sys,
            0.0,
            10.0,
            k.as_mut(),
            &Schedule::Times(times),
            &AdaptiveOptions::new(1e-8, 1e-14),
            |i, t, k| seen.push((i, t, k.to_owned())),
        )
        .unwrap();
    let got: Vec<f64> = seen.iter().map(|s| s.1).collect();
    assert_eq!(got, [0.3, 1.0 / 3.0, 1.7, 9.0]);
    assert!(stats.accepted < 40, "{stats:?}");
    let mut ex = Exponential::new(&sys).unwrap();
    for (_, t, kt) in &seen {
        let mut r = k0.clone();
        ex.step(&sys, 0.0, *t, r.as_mut()).unwrap();
        assert!(max_diff(kt, &r) < 1e-12 * r[(1, 1)], "t = {t}");
    }
    assert_eq!(stats.observations.len(), 4);
    assert!(stats.evaluations > 0);
}

/// A kink of `A(t)` given as a breakpoint: steps land on it; the run stays accurate.
#[test]
fn adaptive_lands_on_breakpoints() {
    let sys = FnSystem::new(
        2,
        1,
        |t: f64, mut a: MatMut<'_, f64>| {
            a[(0, 0)] = 0.0;
            a[(0, 1)] = 1.0;
            a[(1, 0)] = -4.0 - 6.0 * (t - 1.37).max(0.0);
            a[(1, 1)] = -0.7;
        },
        |_t: f64, mut b: MatMut<'_, f64>| {
            b[(0, 0)] = 0.0;
            b[(1, 0)] = 1.0;
        },
        mat![[1.0]],
    )
    .unwrap();
    let k0 = mat![[0.1, 0.0], [0.0, 0.1]];
    let reference = fixed_history(&sys, &k0, 3.0, 1e-4, 0.25);
    let run = |bps: Vec<f64>| {
        let mut k = k0.clone();
        let mut worst = 0.0f64;
        let stats = propagate_adaptive(
            &sys,
            0.0,
            3.0,
            k.as_mut(),
            &Schedule::EverySeconds(0.25),
            &AdaptiveOptions::new(1e-9, 1e-12).with_breakpoints(bps),
            |i, _, k| worst = worst.max(scaled_error(k, &reference[i], 1e-9, 1e-12)),
        )
        .unwrap();
        (worst, stats)
    };
    let (with, s_with) = run(vec![1.37]);
    let (without, s_without) = run(vec![]);
    println!(
        "kink: error/tol {with:.3} with the breakpoint ({} accepted, {} rejected), {without:.3} without ({} accepted, {} rejected)",
        s_with.accepted, s_with.rejected, s_without.accepted, s_without.rejected
    );
    assert!(with <= 10.0);
    // Without the breakpoint the step-doubling estimate misses part of the kink's error:
    // breakpoints are needed for honest error control at a kink.
    assert!(without > with);
}

#[test]
fn adaptive_rejects_bad_input() {
    let sys = StateSpace::new(mat![[-1.0]], mat![[1.0]], mat![[2.0]]).unwrap();
    let run = |opts: AdaptiveOptions, schedule: Schedule| {
        let mut k = Mat::<f64>::zeros(1, 1);
        propagate_adaptive(&sys, 0.0, 2.0, k.as_mut(), &schedule, &opts, |_, _, _| {})
    };
    for (rtol, atol) in [(0.0, 1e-9), (-1e-6, 1e-9), (f64::NAN, 1e-9), (1e-6, 0.0)] {
        assert!(
            matches!(
                run(AdaptiveOptions::new(rtol, atol), Schedule::End),
                Err(Error::NonPositive { .. })
            ),
            "{rtol} {atol}"
        );
    }
    assert!(matches!(
        run(AdaptiveOptions::new(1e-6, f64::INFINITY), Schedule::End),
        Err(Error::NonPositive { .. })
    ));
    assert!(matches!(
        run(AdaptiveOptions::new(1e-16, 1e-9), Schedule::End),
        Err(Error::OutOfRange { .. })
    ));
    for bp in [-0.1, 2.5, f64::NAN] {
        assert!(matches!(
            run(
                AdaptiveOptions::new(1e-6, 1e-9).with_breakpoints(vec![bp]),
                Schedule::End
            ),
            Err(Error::OutOfRange {
                what: "breakpoint",
                ..
            })
        ));
    }
    assert!(matches!(
        run(AdaptiveOptions::new(1e-6, 1e-9), Schedule::EverySteps(3)),
        Err(Error::Incompatible { .. })
    ));
    assert!(matches!(
        run(AdaptiveOptions::new(1e-6, 1e-9), Schedule::Times(vec![3.0])),
        Err(Error::OutOfRange { .. })
    ));
}

/// From t = 1.1 on, `A(t)` oscillates at 10¹³ rad/s with amplitude 10¹³, unresolvable at any
/// step the time axis allows: the step underflows there; the error names the time and the observations before it were
/// delivered.
#[test]
fn adaptive_reports_step_size_underflow_with_earlier_observations_delivered() {
    let sys = FnSystem::new(
        1,
        1,
        |t: f64, mut a: MatMut<'_, f64>| {
            a[(0, 0)] = if t < 1.1 {
                -1.0
            } else {
                -1.0 + 1e13 * (1e13 * t).sin()
            }
        },
        |_t: f64, mut b: MatMut<'_, f64>| b[(0, 0)] = 1.0,
        mat![[1.0]],
    )
    .unwrap();
    let mut k = mat![[1.0]];
    let mut seen = Vec::new();
    let result = propagate_adaptive(
        &sys,
        0.0,
        2.0,
        k.as_mut(),
        &Schedule::EverySeconds(0.25),
        &AdaptiveOptions::new(1e-13, 1e-300),
        |_, t, _| seen.push(t),
    );
    match result {
        Err(Error::StepSizeUnderflow { t, h, h_min, .. }) => {
            assert!((1.0..=1.101).contains(&t), "t = {t}");
            assert!(h < h_min);
        }
        other => panic!("expected StepSizeUnderflow, got {other:?}"),
    }
    assert_eq!(seen, [0.0, 0.25, 0.5, 0.75, 1.0]);
}

// ---------------------------------------------------------------------------------------
// The paper's run against the independent reference.

use randvib::covariance::{StdHistory, StdRecorder, stationary_covariance};
use randvib::excitation::{IrregularityLevel, MovingInput};
use randvib::vehicles::{PaperModel, paper_case};

const PAPER_REFERENCE: &str = include_str!("../reference/paper_reference.csv");

/// The default tolerances of `examples/paper.rs --solver adaptive` (and of the
/// `adaptive/paper_*` benches).
const PAPER_RTOL: f64 = 1e-7;
const PAPER_ATOL: f64 = 1e-14;

fn paper_reference(model: &str, init: &str) -> Vec<(f64, [f64; 7])> {
    PAPER_REFERENCE
        .lines()
        .filter(|l| !l.starts_with('#') && !l.starts_with("model"))
        .filter_map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            (f[0] == model && f[1] == init).then(|| {
                let mut v = [0.0; 7];
                for (j, x) in f[3..].iter().enumerate() {
                    v[j] = x.parse().unwrap();
                }
                (f[2].parse().unwrap(), v)
            })
        })
        .collect()
}

fn paper_adaptive(
    model: MovingInput,
    stationary: bool,
    options: &AdaptiveOptions,
) -> (StdHistory, randvib::covariance::AdaptiveStats) {
    let sys: PaperModel = paper_case(model, IrregularityLevel::Low).unwrap();
    let mut k = if stationary {
        stationary_covariance(&sys, 0.0).unwrap()
    } else {
        Mat::zeros(6, 6)
    };
    let mut rec = StdRecorder::new(&sys, 6).unwrap();
    let stats = propagate_adaptive(
        &sys,
        0.0,
        120.0,
        k.as_mut(),
        &Schedule::EverySeconds(0.5),
        options,
        |_, t, k| rec.record(t, k),
    )
    .unwrap();
    (rec.into_history(), stats)
}

fn worst_paper_error(h: &StdHistory, reference: &[(f64, [f64; 7])]) -> f64 {
    assert_eq!(h.times.len(), reference.len());
    let mut worst = 0.0f64;
    for ((t, r), (t2, row)) in reference.iter().zip(h.times.iter().zip(&h.std)) {
        assert!((t - t2).abs() < 1e-9);
        if *t >= 1.0 {
            for j in 0..7 {
                worst = worst.max((row[j] - r[j]).abs() / r[j]);
            }
        }
    }
    worst
}

/// The paper's run (both models, both initial conditions, 120 s) at the example's default
/// tolerances (`PAPER_RTOL`, `PAPER_ATOL`): every output std within 1e-6 relative of the
/// independent reference for t ≥ 1 s.
#[test]
fn paper_case_adaptive_matches_independent_reference() {
    for (model, mname) in [(MovingInput::Frozen, "F"), (MovingInput::Exact, "X")] {
        for (stationary, iname) in [(false, "zero"), (true, "stationary")] {
            let options = AdaptiveOptions::new(PAPER_RTOL, PAPER_ATOL);
            let (h, s) = paper_adaptive(model, stationary, &options);
            let worst = worst_paper_error(&h, &paper_reference(mname, iname));
            println!(
                "adaptive, model {mname}, K(0) {iname}: worst relative error {worst:.3e} ({} accepted, {} rejected, {} evaluations)",
                s.accepted, s.rejected, s.evaluations
            );
            assert!(worst <= 1e-6, "model {mname} init {iname}: {worst:e}");
        }
    }
}

/// The two routes to `Q_d` of a Magnus step on the paper's model at h = 0.02 s (timing only;
/// `cargo test --release --test suite adaptive:: route_timing -- --ignored --nocapture`): the
/// structured block exponential (what `Magnus4` uses) against `Φ = e^{Ω₁₁}` plus the Lyapunov
/// solve `Ω₁₁ X + X Ω₁₁ᵀ + Ω₁₂ = 0`, `Q_d = X − Φ X Φᵀ`.
#[test]
#[ignore]
fn route_timing() {
    use randvib::SystemMatrices;
    use randvib::discretize::Discretization;
    use randvib::linalg::expm::Expm;
    use randvib::lyapunov::Lyapunov;
    let sys = paper_case(MovingInput::Exact, IrregularityLevel::Low).unwrap();
    let mut m = SystemMatrices::for_system(&sys).unwrap();
    m.evaluate(&sys, 30.0).unwrap();
    let h = 0.02;
    let omega = &m.a * h;
    let omega_q = &m.q * h;
    let reps = 20_000;
    let mut disc = Discretization::new(6);
    let t = std::time::Instant::now();
    for _ in 0..reps {
        disc.compute(omega.as_ref(), omega_q.as_ref(), 1.0).unwrap();
    }
    let block = t.elapsed().as_secs_f64() / reps as f64;
    let (mut expm, mut lyap) = (Expm::new(6), Lyapunov::new(6));
    let (mut phi, mut x) = (Mat::<f64>::zeros(6, 6), Mat::<f64>::zeros(6, 6));
    let t = std::time::Instant::now();
    let mut qd = Mat::<f64>::zeros(6, 6);
    for _ in 0..reps {
        expm.compute(omega.as_ref(), phi.as_mut()).unwrap();
        lyap.factor(omega.as_ref()).unwrap();
        lyap.solve(omega_q.as_ref(), x.as_mut()).unwrap();
        qd = &x - &phi * &x * phi.transpose();
    }
    let route = t.elapsed().as_secs_f64() / reps as f64;
    let d = max_diff(&qd, &disc.qd().to_owned()) / check_scale(&qd);
    println!(
        "block exponential {:.2} µs, exponential + Lyapunov {:.2} µs, relative difference {d:.2e}",
        block * 1e6,
        route * 1e6
    );
}

fn check_scale(m: &Mat<f64>) -> f64 {
    max_diff(m, &Mat::zeros(m.nrows(), m.ncols()))
}

/// The `adaptive/ltv/{6,50}` bench problem (same construction as benches/adaptive.rs): the
/// adaptive run at the bench's tolerances (`rtol = 1e-6`, `atol = 1e-12`) is within 1e-6 of
/// fixed-step Magnus-4 at h = 5e-3, in the norm of the tolerance.
#[test]
fn ltv_bench_problem_meets_its_tolerance() {
    for n in [6usize, 50] {
        let (a0, e, b0) = common::wobbling_matrices(n, common::WOBBLING_SEED ^ n as u64);
        let sys = FnSystem::new(
            n,
            1,
            move |t: f64, mut a: MatMut<'_, f64>| {
                let s = 0.5 * t.sin();
                for j in 0..n {
                    for i in 0..n {
                        a[(i, j)] = a0[(i, j)] + s * e[(i, j)];
                    }
                }
            },
            move |_t: f64, mut b: MatMut<'_, f64>| b.copy_from(&b0),
            Mat::identity(1, 1),
        )
        .unwrap();
        let k0 = Mat::<f64>::zeros(n, n);
        let reference = fixed_history(&sys, &k0, 10.0, 5e-3, 10.0);
        let mut k = k0.clone();
        let stats = propagate_adaptive(
            &sys,
            0.0,
            10.0,
            k.as_mut(),
            &Schedule::End,
            &AdaptiveOptions::new(1e-6, 1e-12),
            |_, _, _| {},
        )
        .unwrap();
        let err = scaled_error(k.as_ref(), &reference[1], 1e-6, 1e-12) * 1e-6;
        println!(
            "ltv/{n}: error {err:.3e} in units of √(K_ii K_jj) ({} accepted, {} rejected)",
            stats.accepted, stats.rejected
        );
        assert!(err <= 1e-6, "n = {n}: {err:e}");
    }
}

// ---------------------------------------------------------------------------------------
// The sixth-order Magnus step behind the adaptive driver.

use randvib::covariance::Magnus6;

/// Observed order from h, h/2, h/4 against a reference 64 times finer, both within ±0.3 of 6;
/// far more accurate than Magnus-4 at the same step.
#[test]
fn magnus6_observed_order_is_six() {
    let sys = ltv3();
    let k0 = k0_3();
    let t_end = 3.0;
    let mut m6 = Magnus6::new(&sys).unwrap();
    assert_eq!((m6.name(), m6.order()), ("magnus-6", 6));
    let reference = fixed(&sys, &mut m6, &k0, t_end, 15 * 64);
    let errors: Vec<f64> = [15, 30, 60]
        .iter()
        .map(|&s| max_diff(&fixed(&sys, &mut m6, &k0, t_end, s), &reference))
        .collect();
    let p1 = (errors[0] / errors[1]).log2();
    let p2 = (errors[1] / errors[2]).log2();
    println!("Magnus-6 errors {errors:?}, observed orders {p1:.3} {p2:.3}");
    assert!(
        (p1 - 6.0).abs() <= 0.3 && (p2 - 6.0).abs() <= 0.3,
        "{p1} {p2}"
    );
    let mut m4 = Magnus4::new(&sys).unwrap();
    let e4 = max_diff(&fixed(&sys, &mut m4, &k0, t_end, 30), &reference);
    assert!(errors[1] < e4 / 10.0, "{e4:e} {:e}", errors[1]);
}

/// Exact for a time-invariant system at any step (matches the exponential stepper), and
/// agrees with the independent RK4 solution of the time-varying problem.
#[test]
fn magnus6_is_exact_for_time_invariant_systems_and_agrees_with_magnus4() {
    let sys = StateSpace::new(
        mat![[0.0, 1.0], [-4.0, -0.4]],
        mat![[0.0], [1.0]],
        mat![[0.8]],
    )
    .unwrap();
    let k0 = mat![[0.1, 0.0], [0.0, 0.2]];
    for h in [0.01, 0.3, 2.0] {
        let a = fixed(&sys, &mut Magnus6::new(&sys).unwrap(), &k0, 8.0 * h, 8);
        let b = fixed(&sys, &mut Exponential::new(&sys).unwrap(), &k0, 8.0 * h, 8);
        assert!(
            max_diff(&a, &b) <= 1e-12 * b[(1, 1)].abs().max(1e-3),
            "h = {h}"
        );
    }
    let tv = ltv3();
    let a = fixed(&tv, &mut Magnus6::new(&tv).unwrap(), &k0_3(), 2.0, 400);
    let b = fixed(&tv, &mut Magnus4::new(&tv).unwrap(), &k0_3(), 2.0, 4000);
    assert!(max_diff(&a, &b) < 1e-12, "{:e}", max_diff(&a, &b));
}

// ---------------------------------------------------------------------------------------
// Breakpoints from the system, and failures mid-run.

use randvib::excitation::{OreB176, PiecewiseLinearSpeed, SpeedProfile};
use randvib::vehicles::TwoMassVehicle;

/// The kinks of a `PiecewiseLinearSpeed` profile become breakpoints of the vehicle model
/// automatically: the adaptive run lands on each one inside the run (counted in the
/// statistics) and meets its tolerance against fixed steps aligned with the kinks.
#[test]
fn speed_kinks_are_breakpoints_automatically() {
    let speed =
        PiecewiseLinearSpeed::new(vec![0.0, 1.3, 2.1, 3.0], vec![20.0, 32.0, 24.0, 24.0]).unwrap();
    assert_eq!(speed.times(), [0.0, 1.3, 2.1, 3.0]);
    assert_eq!(speed.kinks(), [0.0, 1.3, 2.1, 3.0]);
    let sys = TwoMassVehicle::paper()
        .on_profile(
            &OreB176::paper(IrregularityLevel::Low),
            speed,
            MovingInput::Exact,
        )
        .unwrap();
    assert_eq!(sys.breakpoints(), [0.0, 1.3, 2.1, 3.0]);
    assert!(
        paper_case(MovingInput::Exact, IrregularityLevel::Low)
            .unwrap()
            .breakpoints()
            .is_empty()
    );
    let (rtol, atol) = (1e-7, 1e-14);
    let mut k = Mat::<f64>::zeros(6, 6);
    let stats = propagate_adaptive(
        &sys,
        0.0,
        2.5,
        k.as_mut(),
        &Schedule::End,
        &AdaptiveOptions::new(rtol, atol),
        |_, _, _| {},
    )
    .unwrap();
    // 1.3 and 2.1 lie inside (0, 2.5); 0 is the start, 3 beyond the end.
    assert_eq!(stats.breakpoints, 2, "{stats:?}");
    let mut m4 = Magnus4::new(&sys).unwrap();
    let mut r = Mat::<f64>::zeros(6, 6);
    let h = 1e-3;
    for i in 0..2500 {
        m4.step(&sys, i as f64 * h, h, r.as_mut()).unwrap();
    }
    let err = scaled_error(k.as_ref(), &r, rtol, atol);
    assert!(err <= 10.0, "{err}");
}

/// A system that turns unstable at t = 1 (`A = +300`): the covariance grows like `e^{600 t}`
/// and the run stops with `Error::Diverged` naming the time before anything overflows; every
/// observation before that time was delivered.
#[test]
fn adaptive_reports_a_system_turning_unstable() {
    let sys = FnSystem::new(
        1,
        1,
        |t: f64, mut a: MatMut<'_, f64>| a[(0, 0)] = if t < 1.0 { -1.0 } else { 300.0 },
        |_t: f64, mut b: MatMut<'_, f64>| b[(0, 0)] = 1.0,
        mat![[1.0]],
    )
    .unwrap();
    let mut k = mat![[1.0]];
    let mut seen = Vec::new();
    let result = propagate_adaptive(
        &sys,
        0.0,
        5.0,
        k.as_mut(),
        &Schedule::EverySeconds(0.25),
        &AdaptiveOptions::new(1e-6, 1e-12).with_breakpoints(vec![1.0]),
        |_, t, _| seen.push(t),
    );
    match result {
        Err(Error::Diverged { t, variance }) => {
            assert!((1.0..3.0).contains(&t), "t = {t}");
            assert!(variance.is_finite() && variance > 1e200);
            assert!(k[(0, 0)].is_finite());
            let expected: Vec<f64> = (0..=((t / 0.25) as usize))
                .map(|i| 0.25 * i as f64)
                .collect();
            assert_eq!(seen, expected);
            assert!(seen.len() > 5);
        }
        other => panic!("expected Diverged, got {other:?}"),
    }
}

/// A system that is not finite from t = 1.3 on: `Error::SystemNotFinite` names the time of the
/// evaluation; the observations before it were delivered and `k` holds the last accepted
/// covariance.
#[test]
fn adaptive_reports_a_system_turning_non_finite() {
    let sys = FnSystem::new(
        1,
        1,
        |t: f64, mut a: MatMut<'_, f64>| a[(0, 0)] = if t < 1.3 { -1.0 } else { f64::NAN },
        |_t: f64, mut b: MatMut<'_, f64>| b[(0, 0)] = 1.0,
        mat![[1.0]],
    )
    .unwrap();
    let mut k = mat![[1.0]];
    let mut seen = Vec::new();
    let result = propagate_adaptive(
        &sys,
        0.0,
        2.0,
        k.as_mut(),
        &Schedule::EverySeconds(0.25),
        &AdaptiveOptions::new(1e-8, 1e-12),
        |_, t, _| seen.push(t),
    );
    match result {
        Err(Error::SystemNotFinite { t, .. }) => assert!((1.3..=2.0).contains(&t), "t = {t}"),
        other => panic!("expected SystemNotFinite, got {other:?}"),
    }
    assert_eq!(seen, [0.0, 0.25, 0.5, 0.75, 1.0, 1.25]);
    assert!(k[(0, 0)].is_finite() && k[(0, 0)] > 0.0);
}

// ---------------------------------------------------------------------------------------
// The fast speed change.

use randvib::excitation::SinusoidalSpeed;

/// The paper's profile with T = 5 s instead of 120 s over a 5 s run: the adaptive run at
/// the example's default tolerances, with no step chosen by the user, is within 1e-6
/// relative of fixed-step Magnus-4 at h = 1e-3 on every output std for t ≥ 1 s (both
/// models); the models F and X differ by far more (≈ 0.85 %).
#[test]
fn fast_speed_change_adaptive_within_1e6() {
    let t_end = 5.0;
    let mut histories = Vec::new();
    for model in [MovingInput::Frozen, MovingInput::Exact] {
        let sys = TwoMassVehicle::paper()
            .on_profile(
                &OreB176::paper(IrregularityLevel::Low),
                SinusoidalSpeed::new(100.0 / 3.6, 0.4, 5.0).unwrap(),
                model,
            )
            .unwrap();
        let mut k = Mat::<f64>::zeros(6, 6);
        let mut rec = StdRecorder::new(&sys, 6).unwrap();
        let stats = propagate_adaptive(
            &sys,
            0.0,
            t_end,
            k.as_mut(),
            &Schedule::EverySeconds(0.5),
            &AdaptiveOptions::new(PAPER_RTOL, PAPER_ATOL),
            |_, t, k| rec.record(t, k),
        )
        .unwrap();
        let adaptive = rec.into_history();
        let mut rec = StdRecorder::new(&sys, 6).unwrap();
        let mut m4 = Magnus4::new(&sys).unwrap();
        let mut r = Mat::<f64>::zeros(6, 6);
        let h = 1e-3;
        rec.record(0.0, r.as_ref()).unwrap();
        for i in 0..5000 {
            m4.step(&sys, i as f64 * h, h, r.as_mut()).unwrap();
            if (i + 1) % 500 == 0 {
                rec.record((i + 1) as f64 * h, r.as_ref()).unwrap();
            }
        }
        let reference = rec.into_history();
        let mut worst = 0.0f64;
        for ((t, a), b) in adaptive.times.iter().zip(&adaptive.std).zip(&reference.std) {
            if *t >= 1.0 {
                for j in 0..7 {
                    worst = worst.max((a[j] - b[j]).abs() / b[j]);
                }
            }
        }
        println!(
            "fast speed change, {model:?}: worst relative error {worst:.3e} ({} accepted, {} rejected)",
            stats.accepted, stats.rejected
        );
        assert!(worst <= 1e-6, "{model:?}: {worst:e}");
        histories.push(adaptive);
    }
    let mut diff = 0.0f64;
    for (a, b) in histories[0].std.iter().zip(&histories[1].std) {
        for j in 0..7 {
            diff = diff.max((a[j] - b[j]).abs() / b[j]);
        }
    }
    println!(
        "fast speed change: models F and X differ by up to {:.3} %",
        100.0 * diff
    );
    assert!(diff > 1e-3, "{diff}");
}

/// The `adaptive/ltv/200` bench problem (faer's level-3 products above 16 states): within
/// 1e-6 of fixed-step Magnus-6 at h = 0.02 s. Ignored because it is expensive: the 500
/// reference steps of n = 200 dominate, and one run took 82 s under the test profile
/// (opt-level 2) on the shared machine at load 8 (error 6.4e-7, 73 accepted steps); run it
/// with `cargo test --release --test suite adaptive:: ltv200 -- --ignored --nocapture`.
#[test]
#[ignore]
fn ltv200_bench_problem_meets_its_tolerance() {
    let n = 200;
    let sys = common::Wobbling::new(n, common::WOBBLING_SEED ^ n as u64, 0.5, false);
    let mut m6 = Magnus6::new(&sys).unwrap();
    let mut r = Mat::<f64>::zeros(n, n);
    for i in 0..500 {
        m6.step(&sys, i as f64 * 0.02, 0.02, r.as_mut()).unwrap();
    }
    let mut k = Mat::<f64>::zeros(n, n);
    let stats = propagate_adaptive(
        &sys,
        0.0,
        10.0,
        k.as_mut(),
        &Schedule::End,
        &AdaptiveOptions::new(1e-6, 1e-12),
        |_, _, _| {},
    )
    .unwrap();
    let err = scaled_error(k.as_ref(), &r, 1e-6, 1e-12) * 1e-6;
    println!(
        "ltv/200: error {err:.3e} ({} accepted, {} rejected)",
        stats.accepted, stats.rejected
    );
    assert!(err <= 1e-6, "{err:e}");
}

/// The worst relative error of the paper's run per tolerance (to choose the example's
/// default; `cargo test --release --test suite adaptive:: paper_rtol_scan -- --ignored --nocapture`).
#[test]
#[ignore]
fn paper_rtol_scan() {
    for rtol in [1e-7, 1.5e-7, 2e-7, 3e-7, 1e-6, 1e-5] {
        for (model, mname) in [(MovingInput::Frozen, "F"), (MovingInput::Exact, "X")] {
            for (stationary, iname) in [(false, "zero"), (true, "stationary")] {
                let (h, s) = paper_adaptive(model, stationary, &AdaptiveOptions::new(rtol, 1e-14));
                let worst = worst_paper_error(&h, &paper_reference(mname, iname));
                println!(
                    "rtol {rtol:.1e} model {mname} K(0) {iname}: worst {worst:.3e} ({} accepted, {} rejected)",
                    s.accepted, s.rejected
                );
            }
        }
    }
}

/// Systems whose `M(t)` commute at all times, where every commutator of the Magnus exponents
/// vanishes and only the quadrature errs: a scalar `a(t) = −0.1 + sin t` without noise
/// (`K = K₀ e^{2∫a}`), noise `Q(t) = 1 + 0.9 cos 3t` on `A = 0` (`K = T + 0.3 sin 3T`), and a
/// nilpotent `A(t) = [[0, 1 + 0.5 sin t], [0, 0]]` without noise
/// (`K₀₁ = K₀₀ g + K₀₁`, `g = ∫(1 + 0.5 sin)`, from `K₀ = I`). The estimate sees the
/// quadrature error (Gauss against Simpson): within 10× the tolerance, where a commutator-only
/// estimate took four steps over the whole run and erred by 10⁴.
#[test]
fn adaptive_sees_the_quadrature_error_of_commuting_systems() {
    let t_end: f64 = 20.0;
    let scalar = FnSystem::new(
        1,
        1,
        |t: f64, mut a: MatMut<'_, f64>| a[(0, 0)] = -0.1 + t.sin(),
        |_t: f64, mut b: MatMut<'_, f64>| b[(0, 0)] = 0.0,
        mat![[1.0]],
    )
    .unwrap();
    let noise = FnSystem::new(
        1,
        1,
        |_t: f64, mut a: MatMut<'_, f64>| a[(0, 0)] = 0.0,
        |t: f64, mut b: MatMut<'_, f64>| b[(0, 0)] = (1.0 + 0.9 * (3.0 * t).cos()).sqrt(),
        mat![[1.0]],
    )
    .unwrap();
    let nilpotent = FnSystem::new(
        2,
        1,
        |t: f64, mut a: MatMut<'_, f64>| {
            a.fill(0.0);
            a[(0, 1)] = 1.0 + 0.5 * t.sin();
        },
        |_t: f64, mut b: MatMut<'_, f64>| b.fill(0.0),
        mat![[1.0]],
    )
    .unwrap();
    let g = t_end + 0.5 * (1.0 - t_end.cos());
    type Case<'a> = (&'a str, &'a dyn LinearSystem, Mat<f64>, Mat<f64>);
    let cases: [Case<'_>; 3] = [
        (
            "scalar",
            &scalar,
            mat![[1.0]],
            mat![[(2.0 * (-0.1 * t_end + 1.0 - t_end.cos())).exp()]],
        ),
        (
            "noise",
            &noise,
            mat![[0.0]],
            mat![[t_end + 0.3 * (3.0 * t_end).sin()]],
        ),
        (
            "nilpotent",
            &nilpotent,
            mat![[1.0, 0.0], [0.0, 1.0]],
            mat![[1.0 + g * g, g], [g, 1.0]],
        ),
    ];
    for (name, sys, k0, exact) in cases {
        for rtol in [1e-6, 1e-9] {
            let mut k = k0.clone();
            let stats = propagate_adaptive(
                sys,
                0.0,
                t_end,
                k.as_mut(),
                &Schedule::End,
                &AdaptiveOptions::new(rtol, 1e-300),
                |_, _, _| {},
            )
            .unwrap();
            let err = scaled_error(k.as_ref(), &exact, rtol, 1e-300);
            assert!(
                err <= 10.0,
                "{name}, rtol {rtol}: error {err:.3} × the tolerance in {} steps",
                stats.accepted
            );
        }
    }
}

/// A largest step the time axis cannot resolve is refused up front (it never advanced `t`:
/// the run hung); a run that needs more steps than its budget stops with
/// `Error::StepBudget` naming the time, observations before it delivered; a large covariance
/// that decays is not a divergence.
#[test]
fn adaptive_refuses_unresolvable_steps_spends_a_bounded_budget_and_lets_large_decays_be() {
    let sys = ltv3();
    let mut k = k0_3();
    let r = propagate_adaptive(
        &sys,
        1.0,
        2.0,
        k.as_mut(),
        &Schedule::End,
        &AdaptiveOptions::new(1e-6, 1e-12).with_max_step(1e-300),
        |_, _, _| {},
    );
    assert!(matches!(r, Err(Error::OutOfRange { .. })), "{r:?}");

    let mut k = k0_3();
    let mut seen = Vec::new();
    let r = propagate_adaptive(
        &sys,
        0.0,
        10.0,
        k.as_mut(),
        &Schedule::Times(vec![0.0, 1e-3, 9.0]),
        &AdaptiveOptions::new(1e-10, 1e-16).with_max_steps(20),
        |_, t, _| seen.push(t),
    );
    match r {
        Err(Error::StepBudget { t, budget }) => {
            assert_eq!(budget, 20);
            assert!(t > 0.0 && t < 9.0, "t = {t}");
        }
        other => panic!("expected StepBudget, got {other:?}"),
    }
    assert_eq!(
        seen,
        [0.0, 1e-3],
        "the observations before the stop are delivered"
    );
    assert!(matches!(
        propagate_adaptive(
            &sys,
            0.0,
            1.0,
            k0_3().as_mut(),
            &Schedule::End,
            &AdaptiveOptions::new(1e-6, 1e-12).with_max_steps(0),
            |_, _, _| {},
        ),
        Err(Error::NonPositive { .. })
    ));

    // y' = −y + w from K(0) = 1e290: K(t) = 1e290 e^{−2t} + (1 − e^{−2t}).
    let decay = StateSpace::new(mat![[-1.0]], mat![[1.0]], mat![[2.0]]).unwrap();
    let mut k = mat![[1e290]];
    propagate_adaptive(
        &decay,
        0.0,
        5.0,
        k.as_mut(),
        &Schedule::End,
        &AdaptiveOptions::new(1e-8, 1e-12),
        |_, _, _| {},
    )
    .unwrap();
    let exact = 1e290 * (-10.0f64).exp() + (1.0 - (-10.0f64).exp());
    assert!(
        (k[(0, 0)] - exact).abs() <= 1e-12 * exact,
        "{} {exact}",
        k[(0, 0)]
    );
}
