//! The cascade exponential step (`CascadeExponential`): a stationary input block driving a
//! structure. Checked against the full-system exponential step (same frozen-midpoint step,
//! Van Loan block of twice the size) and against the constant-speed stationary covariance.

use faer::Mat;
use randvib::covariance::{
    AdaptiveOptions, CascadeExponential, CovarianceSolver, Exponential, MAX_SUBSTEPS, Schedule,
    StartUp, Stepper, SubSteps, TimeGrid, propagate, propagate_adaptive,
};
use randvib::excitation::{
    ConstantSpeed, DelayOptions, IrregularityLevel, OreB176, SinusoidalSpeed, SpeedProfile,
};
use randvib::vehicles::{HalfCar, MultiAxleModel, RailVehicle};
use randvib::{Error, LinearSystem, StateSpace};
use std::time::Instant;

fn half_car<P: SpeedProfile>(speed: P) -> MultiAxleModel<P> {
    HalfCar::sedan()
        .on_road(
            &OreB176::paper(IrregularityLevel::Low),
            speed,
            DelayOptions::new().tolerance(1e-4),
        )
        .unwrap()
}

fn rail<P: SpeedProfile>(speed: P) -> MultiAxleModel<P> {
    RailVehicle::passenger()
        .on_track(
            &OreB176::paper(IrregularityLevel::High),
            speed,
            DelayOptions::new(),
        )
        .unwrap()
}

fn split<P: SpeedProfile>(m: &MultiAxleModel<P>) -> usize {
    2 * m.structure().coordinate_count()
}

fn rel_diff(a: &Mat<f64>, b: &Mat<f64>) -> f64 {
    let mut worst = 0.0f64;
    for i in 0..a.nrows() {
        for j in 0..a.ncols() {
            let s = (a[(i, i)] * a[(j, j)]).sqrt().max(1e-300);
            worst = worst.max((a[(i, j)] - b[(i, j)]).abs() / s);
        }
    }
    worst
}

/// Output σ of a run with the given stepper and step, at the observation times.
fn run<P: SpeedProfile, C: CovarianceSolver<MultiAxleModel<P>>>(
    m: &MultiAxleModel<P>,
    solver: &mut C,
    t_end: f64,
    dt: f64,
    every: f64,
) -> Vec<Vec<f64>> {
    let mut k = m.initial_covariance().unwrap();
    let grid = TimeGrid::spanning(0.0, t_end, dt).unwrap();
    let mut out = Vec::new();
    propagate(
        m,
        solver,
        &grid,
        k.as_mut(),
        &Schedule::EverySeconds(every),
        |_, t, k| -> randvib::Result<()> {
            out.push(m.output_std(t, k)?);
            Ok(())
        },
    )
    .unwrap();
    out
}

fn worst_rel(a: &[Vec<f64>], b: &[Vec<f64>], skip: usize) -> f64 {
    let mut w = 0.0f64;
    for (ra, rb) in a.iter().zip(b).skip(skip) {
        for (x, y) in ra.iter().zip(rb) {
            w = w.max((x / y - 1.0).abs());
        }
    }
    w
}

/// Time-invariant (constant speed): both steps are exact, so they agree to round-off.
#[test]
fn constant_speed_agrees_with_the_full_exponential_step() {
    let m = half_car(ConstantSpeed::new(25.0).unwrap());
    let mut cascade = CascadeExponential::new(&m, split(&m)).unwrap();
    let mut full = Exponential::new(&m).unwrap();
    let mut k1 = m.initial_covariance().unwrap();
    let mut k2 = k1.clone();
    let mut worst = 0.0f64;
    for i in 0..40 {
        let t = 0.05 * i as f64;
        cascade.step(&m, t, 0.05, k1.as_mut()).unwrap();
        full.step(&m, t, 0.05, k2.as_mut()).unwrap();
        worst = worst.max(rel_diff(&k2, &k1));
    }
    eprintln!("constant speed: worst relative difference {worst:.2e}");
    assert!(worst < 1e-9, "{worst}");
    // And it reaches the stationary covariance of the frozen system.
    let mut k = m.initial_covariance().unwrap();
    let grid = TimeGrid::spanning(0.0, 40.0, 0.5).unwrap();
    propagate(
        &m,
        &mut cascade,
        &grid,
        k.as_mut(),
        &Schedule::End,
        |_, _, _| {},
    )
    .unwrap();
    let ks = m.stationary_covariance_at(0.0).unwrap();
    let d = rel_diff(&ks, &k);
    eprintln!("constant speed: after 40 s, relative difference to K∞ {d:.2e}");
    assert!(d < 1e-8, "{d}");
}

/// Variable speed (a fast change: ±40 % in 2 s): the cascade step against the full-system
/// adaptive Magnus-6 propagation at a tight tolerance, and its second-order convergence.
#[test]
fn variable_speed_agrees_with_full_system_propagation() {
    let m = half_car(SinusoidalSpeed::new(25.0, 0.4, 2.0).unwrap());
    let nx = split(&m);
    let t_end = 1.0;
    let mut reference = m.initial_covariance().unwrap();
    propagate_adaptive(
        &m,
        0.0,
        t_end,
        reference.as_mut(),
        &Schedule::End,
        &AdaptiveOptions::new(1e-11, 1e-16),
        |_, _, _| {},
    )
    .unwrap();
    let mut errors = Vec::new();
    let mut ks = Vec::new();
    for &dt in &[2e-3, 1e-3] {
        let mut k = m.initial_covariance().unwrap();
        let grid = TimeGrid::spanning(0.0, t_end, dt).unwrap();
        let mut cascade = CascadeExponential::new(&m, nx).unwrap();
        propagate(
            &m,
            &mut cascade,
            &grid,
            k.as_mut(),
            &Schedule::End,
            |_, _, _| {},
        )
        .unwrap();
        let e = rel_diff(&reference, &k);
        eprintln!("variable speed: dt {dt}: relative difference to adaptive Magnus-6 {e:.2e}");
        errors.push(e);
        ks.push(k);
    }
    assert!(errors[0] / errors[1] > 3.5, "second order: {errors:?}");
    assert!(errors[1] < 1e-7, "{errors:?}");
    // Second order with a smooth error: the extrapolation (4 K_{h/2} − K_h)/3 agrees with the
    // full-system propagation to the latter's accuracy.
    let mut ke = ks[1].clone();
    for j in 0..ke.ncols() {
        for i in 0..ke.nrows() {
            ke[(i, j)] = (4.0 * ks[1][(i, j)] - ks[0][(i, j)]) / 3.0;
        }
    }
    let e = rel_diff(&reference, &ke);
    eprintln!("variable speed: extrapolated: relative difference {e:.2e}");
    assert!(e < 2e-9, "{e}");
}

/// The step allocates nothing after construction (time-varying and time-invariant systems).
#[test]
fn steps_allocate_nothing() {
    fn count<P: SpeedProfile>(m: &MultiAxleModel<P>) -> usize {
        let mut s = CascadeExponential::new(m, split(m)).unwrap();
        let mut k = m.initial_covariance().unwrap();
        // Warm-up: the first evaluations grow per-thread scratch buffers.
        for i in 0..3 {
            s.step(m, 0.01 * i as f64, 0.01, k.as_mut()).unwrap();
        }
        crate::counting::thread_allocations(|| {
            for i in 3..20 {
                s.step(m, 0.01 * i as f64, 0.01, k.as_mut()).unwrap();
            }
        })
    }
    assert_eq!(
        count(&half_car(SinusoidalSpeed::new(25.0, 0.4, 2.0).unwrap())),
        0
    );
    assert_eq!(count(&half_car(ConstantSpeed::new(25.0).unwrap())), 0);
}

#[test]
fn bad_cascades_are_typed_errors() {
    let m = half_car(ConstantSpeed::new(25.0).unwrap());
    let n = m.state_dim();
    for split in [0, n] {
        assert!(matches!(
            CascadeExponential::new(&m, split),
            Err(Error::OutOfRange { .. })
        ));
    }
    // The structure feeds back into the input block.
    let fb = StateSpace::new(
        faer::mat![[-1.0, 1.0], [0.5, -2.0]],
        faer::mat![[0.0], [1.0]],
        faer::mat![[1.0]],
    )
    .unwrap();
    assert!(matches!(
        CascadeExponential::new(&fb, 1),
        Err(Error::InvalidModel { .. })
    ));
    // A start with the input block off its stationary covariance.
    let mut cascade = CascadeExponential::new(&m, split(&m)).unwrap();
    let mut k = Mat::<f64>::zeros(n, n);
    let e = cascade.step(&m, 0.0, 0.01, k.as_mut()).unwrap_err();
    assert!(matches!(e, Error::InvalidModel { .. }), "{e}");
    assert!(e.to_string().contains("K_zz"), "{e}");
}

/// The 120 s paper run of the rail vehicle: the step that meets 1e-6 on every output.
#[test]
#[ignore = "exploration"]
fn explore_step_sizes() {
    let m = rail(SinusoidalSpeed::paper());
    let nx = split(&m);
    let t0 = Instant::now();
    let reference = run(
        &m,
        &mut CascadeExponential::new(&m, nx).unwrap(),
        120.0,
        0.01,
        0.5,
    );
    println!("reference 0.01: {:.2} s", t0.elapsed().as_secs_f64());
    for &dt in &[0.25, 0.1, 0.05, 0.025] {
        let mut s = CascadeExponential::new(&m, nx).unwrap();
        let t0 = Instant::now();
        let r = run(&m, &mut s, 120.0, dt, 0.5);
        println!(
            "dt {dt}: {:.3} s, worst rel {:.3e} (t >= 0.5 s), {:.3e} (t >= 5 s)",
            t0.elapsed().as_secs_f64(),
            worst_rel(&r, &reference, 1),
            worst_rel(&r, &reference, 10)
        );
    }
}

/// ` t<time>:<worst relative deviation>[<output>]` per observation (every 0.5 s, from 0.5 s).
fn per_time(a: &[Vec<f64>], b: &[Vec<f64>]) -> String {
    let mut line = String::new();
    for (ti, (ra, rb)) in a.iter().zip(b).enumerate().skip(1) {
        let (mut w, mut wo) = (0.0f64, 0);
        for (o, (x, y)) in ra.iter().zip(rb).enumerate() {
            let e = (x / y - 1.0).abs();
            if e > w {
                (w, wo) = (e, o);
            }
        }
        line += &format!(" t{:.1}:{w:.1e}[{wo}]", ti as f64 * 0.5);
    }
    line
}

/// The start-up transient of the rail run: each step size against the next finer one, and the
/// finest against the full-system adaptive Magnus-6 propagation, per output and time.
#[test]
#[ignore = "exploration"]
fn explore_start_up() {
    let m = rail(SinusoidalSpeed::paper());
    let nx = split(&m);
    let t_end = 5.0;
    let dts = [0.1, 0.05, 0.025, 0.0125, 0.00625, 0.003125];
    let runs: Vec<_> = dts
        .iter()
        .map(|&dt| {
            run(
                &m,
                &mut CascadeExponential::new(&m, nx).unwrap(),
                t_end,
                dt,
                0.5,
            )
        })
        .collect();
    for (i, &dt) in dts.iter().enumerate() {
        let r = &runs[i];
        let fine = &runs[dts.len() - 1];
        let mut line = format!("dt {dt:<9}");
        line += &per_time(r, fine);
        println!("{line}");
    }
    let mut ad = Vec::new();
    let mut k = m.initial_covariance().unwrap();
    propagate_adaptive(
        &m,
        0.0,
        2.0,
        k.as_mut(),
        &Schedule::EverySeconds(0.5),
        &AdaptiveOptions::new(1e-10, 1e-16),
        |_, t, k| ad.push(m.output_std(t, k).unwrap()),
    )
    .unwrap();
    for (i, &dt) in dts.iter().enumerate() {
        let mut line = format!("vs magnus dt {dt:<9}");
        line += &per_time(&runs[i], &ad);
        println!("{line}");
    }
}

/// Fine steps through the start-up transient, then the coarse step.
#[test]
#[ignore = "exploration"]
fn explore_graded_start() {
    let m = rail(SinusoidalSpeed::paper());
    let nx = split(&m);
    let t_end = 10.0;
    let graded = |dt_f: f64, t_s: f64, dt: f64| -> Vec<Vec<f64>> {
        let mut s = CascadeExponential::new(&m, nx).unwrap();
        let mut k = m.initial_covariance().unwrap();
        let mut out = vec![m.output_std(0.0, k.as_ref()).unwrap()];
        let steps = (t_end / dt).round() as usize;
        let every = (0.5 / dt).round() as usize;
        for i in 0..steps {
            let t = i as f64 * dt;
            let sub = if t < t_s - 1e-9 {
                (dt / dt_f).round() as usize
            } else {
                1
            };
            let h = dt / sub as f64;
            for j in 0..sub {
                s.step(&m, t + j as f64 * h, h, k.as_mut()).unwrap();
            }
            if (i + 1) % every == 0 {
                out.push(m.output_std((i + 1) as f64 * dt, k.as_ref()).unwrap());
            }
        }
        out
    };
    let reference = run(
        &m,
        &mut CascadeExponential::new(&m, nx).unwrap(),
        t_end,
        0.0015625,
        0.5,
    );
    for &(dt_f, t_s, dt) in &[
        (0.1, 0.5, 0.1),
        (0.0125, 1.0, 0.1),
        (0.0125, 2.0, 0.1),
        (0.00625, 1.0, 0.1),
        (0.00625, 2.0, 0.1),
        (0.00625, 3.0, 0.1),
        (0.003125, 2.0, 0.1),
        (0.00625, 2.0, 0.05),
    ] {
        let r = graded(dt_f, t_s, dt);
        assert_eq!(r.len(), reference.len());
        let mut line = format!("fine {dt_f} to {t_s} s, then {dt}:");
        for (ti, (ra, rb)) in r.iter().zip(&reference).enumerate().skip(1) {
            let w = ra
                .iter()
                .zip(rb)
                .map(|(x, y)| (x / y - 1.0).abs())
                .fold(0.0, f64::max);
            line += &format!(" {:.1e}", w);
            let _ = ti;
        }
        println!("{line}");
    }
}

/// `SubSteps` takes exactly the steps its rule asks for: bit-identical to the same sub-steps
/// taken by hand (time-varying cascade, a start-up rule).
#[test]
fn substeps_equal_the_sub_steps_taken_by_hand() {
    let m = half_car(SinusoidalSpeed::new(25.0, 0.4, 2.0).unwrap());
    let nx = split(&m);
    let (dt, t_end, until, count) = (0.05, 1.0, 0.5, 4);
    let mut refined = SubSteps::new(
        CascadeExponential::new(&m, nx).unwrap(),
        StartUp::new(until, count).unwrap(),
    );
    let mut k = m.initial_covariance().unwrap();
    let grid = TimeGrid::spanning(0.0, t_end, dt).unwrap();
    propagate(
        &m,
        &mut refined,
        &grid,
        k.as_mut(),
        &Schedule::End,
        |_, _, _| {},
    )
    .unwrap();
    let mut by_hand = CascadeExponential::new(&m, nx).unwrap();
    let mut kh = m.initial_covariance().unwrap();
    for i in 0..grid.steps() {
        let t = grid.time(i);
        let sub = if t < until { count } else { 1 };
        let h = dt / sub as f64;
        for j in 0..sub {
            by_hand.step(&m, t + j as f64 * h, h, kh.as_mut()).unwrap();
        }
    }
    assert_eq!(k, kh);
    assert_eq!(refined.name(), "cascade exponential");
    assert_eq!(refined.order(), 2);
}

/// A rule that asks for no sub-step or too many, and bad start-up parameters, are typed errors.
#[test]
fn bad_substep_rules_are_typed_errors() {
    let sys = StateSpace::new(
        faer::mat![[0.0, 1.0], [-4.0, -0.2]],
        faer::mat![[0.0], [1.0]],
        faer::mat![[1.0]],
    )
    .unwrap();
    let mut k = Mat::<f64>::zeros(2, 2);
    for bad in [0, MAX_SUBSTEPS + 1] {
        let mut s = SubSteps::new(Exponential::new(&sys).unwrap(), move |_: f64, _: f64| bad);
        let e = s.step(&sys, 0.0, 0.1, k.as_mut()).unwrap_err();
        assert!(matches!(e, Error::OutOfRange { .. }), "{e}");
    }
    assert_eq!(k, Mat::<f64>::zeros(2, 2), "a refused step leaves K alone");
    assert!(matches!(
        StartUp::new(f64::NAN, 4),
        Err(Error::NonFinite { .. })
    ));
    assert!(matches!(StartUp::new(-1.0, 4), Err(Error::Negative { .. })));
    assert!(matches!(
        StartUp::new(1.0, 0),
        Err(Error::OutOfRange { .. })
    ));
    let s = StartUp::new(2.0, 16).unwrap();
    assert_eq!((s.until(), s.count()), (2.0, 16));
}

/// The rail run's start-up transient (the vehicle starts at rest): at the run's 0.1 s step the
/// output σ err by 1.1e-5 in the first second; 16 sub-steps over the first 2 s bring every
/// observation within 1e-6 of a step 32 times finer (which agrees with the full-system
/// adaptive Magnus-6 propagation to 1.1e-7, `explore_start_up`).
#[test]
fn rail_start_up_meets_1e6_with_substeps() {
    let m = rail(SinusoidalSpeed::paper());
    let nx = split(&m);
    let t_end = 2.5;
    let reference = run(
        &m,
        &mut CascadeExponential::new(&m, nx).unwrap(),
        t_end,
        0.1 / 32.0,
        0.5,
    );
    let plain = run(
        &m,
        &mut CascadeExponential::new(&m, nx).unwrap(),
        t_end,
        0.1,
        0.5,
    );
    let mut refined = SubSteps::new(
        CascadeExponential::new(&m, nx).unwrap(),
        StartUp::new(2.0, 16).unwrap(),
    );
    let graded = run(&m, &mut refined, t_end, 0.1, 0.5);
    let (e_plain, e_graded) = (
        worst_rel(&plain, &reference, 1),
        worst_rel(&graded, &reference, 1),
    );
    eprintln!("start-up: 0.1 s steps {e_plain:.2e}, with 16 sub-steps before 2 s {e_graded:.2e}");
    assert!(
        e_plain > 5e-6,
        "the plain step errs in the start-up: {e_plain}"
    );
    assert!(e_graded < 1e-6, "{e_graded}");
}

/// A stepper reused on another system (here the same car at another speed profile, so the
/// kept Schur form and the balancing of the first run would apply) computes what a fresh
/// stepper computes: what only speeds up a continuing step is dropped when a step does not
/// continue the previous one. Not bit for bit: the reused stepper differs from a fresh one
/// by up to 7e-13 relative (also with the warm start and the rescaled factorization disabled:
/// a cache not found yet), so the comparison allows 1e-10.
#[test]
fn reused_cascade_stepper_equals_a_fresh_one() {
    let m1 = half_car(SinusoidalSpeed::new(25.0, 0.3, 4.0).unwrap());
    let m2 = half_car(SinusoidalSpeed::new(20.0, 0.4, 3.0).unwrap());
    let nx = split(&m1);
    let mut reused = CascadeExponential::new(&m1, nx).unwrap();
    let first = run(&m1, &mut reused, 2.0, 0.05, 0.5);
    let again = run(&m2, &mut reused, 2.0, 0.05, 0.5);
    let mut fresh_solver = CascadeExponential::new(&m2, nx).unwrap();
    let fresh = run(&m2, &mut fresh_solver, 2.0, 0.05, 0.5);
    assert!(
        worst_rel(&first, &fresh, 1) > 1e-3,
        "the two runs must differ for the test to mean anything"
    );
    let d = worst_rel(&again, &fresh, 1);
    eprintln!("reused against fresh: {d:.1e}");
    assert!(d < 1e-10, "{d}");
    // And after reset() on the same system.
    reused.reset();
    let after_reset = run(&m2, &mut reused, 2.0, 0.05, 0.5);
    assert!(worst_rel(&after_reset, &fresh, 1) < 1e-10);
}
