//! Property tests of the public steppers and drivers over random systems with extreme scales
//! (entries `10^±200`), random steps and random initial covariances.
//!
//! Every property asserts: no panic; an `Ok` result is finite and, for a covariance, has no
//! negative variance or correlation beyond ±1; where cheap, the answer is right (agreement
//! of two independent routes: the θ-method against the exact exponential step at small
//! `h‖A‖`, one exponential step of `h` against two of `h/2`, the Lyapunov residual and a
//! Kronecker solve); otherwise a typed error.
//!
//! Cases the algebraic kernels are known to get wrong (badly scaled Bartels–Stewart, tiny
//! Schur, huge-norm `expm`, the Padé degree at `‖Ah‖ ≳ 10¹¹`) live in
//! `tests/suite/properties_kernels.rs`; here the exponential routes are exercised up to
//! `h‖A‖ = 10¹⁰`.
//!
//! `cargo test --test suite properties::` runs a fixed draw in seconds. The long sweep:
//! `RANDVIB_PROP_SWEEP=40 cargo test --release --test suite properties::` (cases × 40);
//! `RANDVIB_PROP_SEED=<u64>` draws other cases.

use crate::common_props;

use common_props::*;
use faer::{Col, Mat, MatRef};
use proptest::prelude::*;
use randvib::covariance::{
    CovarianceSolver, CrankNicolson, Exponential, Schedule, StdRecorder, ThetaMethod, TimeGrid,
    output_std, propagate, stationary_covariance,
};
use randvib::discretize::Discretization;
use randvib::linalg::RealSchur;
use randvib::linalg::expm::expm;
use randvib::lyapunov::{lyap, sylvester};
use randvib::mean::{ExponentialMean, MeanSolver, Trapezoidal};
use randvib::monte_carlo::{MonteCarlo, Scheme};
use randvib::{Error, StateSpace};

/// Largest `h‖A‖₁` at which the exponential routes are exercised here (the Padé degree
/// overflow above ≈ 2.6·10¹¹ is a kernel case).
const EXP_MAX: f64 = 1e10;

fn state_space(s: &RandomSystem) -> Option<StateSpace> {
    StateSpace::new(s.a.clone(), s.b.clone(), s.w.clone()).ok()
}

/// A step `h = 10^u / ‖A‖` (or `10^u` for `A = 0`): `h‖A‖` from `10⁻⁶` to `10³`.
fn step_for(norm_a: f64, u: f64) -> f64 {
    let h = 10f64.powf(u) / if norm_a > 0.0 { norm_a } else { 1.0 };
    if h.is_finite() && h > 0.0 { h } else { 1.0 }
}

fn steppers(
    sys: &StateSpace,
    theta: f64,
    with_exp: bool,
) -> Vec<Box<dyn CovarianceSolver<StateSpace>>> {
    let mut v: Vec<Box<dyn CovarianceSolver<StateSpace>>> = vec![
        Box::new(CrankNicolson::new(sys).unwrap()),
        Box::new(ThetaMethod::new(sys, theta).unwrap()),
    ];
    if with_exp {
        v.push(Box::new(Exponential::new(sys).unwrap()));
    }
    v
}

proptest! {
    #![proptest_config(config(256))]

    /// Every covariance stepper, a few steps from a random covariance: a covariance or a typed
    /// error; at small `h‖A‖` the θ-method agrees with the exact step.
    #[test]
    fn covariance_steppers(
        s in system(200, 3),
        u in -6.0f64..3.0,
        theta in 0.5f64..=1.0,
        k0 in (1usize..=4).prop_flat_map(|n| covariance(n, 200)),
    ) {
        let Some(sys) = state_space(&s) else { return Ok(()) };
        let n = s.a.nrows();
        let k0 = if k0.nrows() == n { k0 } else { Mat::identity(n, n) };
        let h = step_for(s.norm_a, u);
        let mut results = Vec::new();
        for mut st in steppers(&sys, theta, h * s.norm_a <= EXP_MAX) {
            let mut k = k0.clone();
            let mut ok = true;
            for i in 0..3 {
                match st.step(&sys, i as f64 * h, h, k.as_mut()) {
                    Ok(()) => check_covariance(st.name(), k.as_ref())?,
                    Err(e) => { check_error(&e)?; ok = false; break; }
                }
            }
            results.push((st.name(), ok.then_some(k)));
        }
        // Correctness at small h‖A‖: θ-method against the exact step (error O((h‖A‖)²)).
        let hn = h * s.norm_a;
        let exact = results.iter().find(|r| r.0 == "exponential").and_then(|r| r.1.as_ref());
        // Skipped where the products A·K underflow (‖A‖·‖K‖ below ~10⁻²⁸⁰): the θ-method
        // forms h·(A K), which then loses the term entirely; a known limitation.
        let k_scale = max_abs(k0.as_ref());
        if hn <= 1e-3
            && s.norm_a * k_scale > 1e-280
            && let Some(ke) = exact
        {
            // The first-order error of θ ≠ ½ is about (θ − ½) h‖A‖ (h‖A‖ ‖K‖ + h‖Q‖) per step.
            let q = max_abs((&s.b * &s.w * s.b.transpose()).as_ref());
            for (name, k) in &results {
                let Some(k) = k else { continue };
                let scale = max_abs(ke.as_ref()).max(max_abs(k0.as_ref()));
                let err = max_abs((k - ke).as_ref());
                prop_assert!(err <= 30.0 * hn * (hn * scale + 3.0 * h * q) + 1e-9 * scale,
                    "{name} vs exponential: {err:e} of {scale:e} at h‖A‖ = {hn:e}");
            }
        }
    }

    /// One exponential step of `h` equals two of `h/2` (time-invariant: the step is exact).
    #[test]
    fn exponential_semigroup(
        s in system(3, 1),
        u in -3.0f64..1.0,
        k0 in (1usize..=4).prop_flat_map(|n| covariance(n, 2)),
    ) {
        let Some(sys) = state_space(&s) else { return Ok(()) };
        let n = s.a.nrows();
        let k0 = if k0.nrows() == n { k0 } else { Mat::identity(n, n) };
        let h = step_for(s.norm_a, u);
        let mut one = k0.clone();
        let mut two = k0.clone();
        let r1 = Exponential::new(&sys).unwrap().step(&sys, 0.0, h, one.as_mut());
        let mut e2 = Exponential::new(&sys).unwrap();
        let r2 = e2.step(&sys, 0.0, h / 2.0, two.as_mut())
            .and_then(|()| e2.step(&sys, h / 2.0, h / 2.0, two.as_mut()));
        if let (Ok(()), Ok(())) = (r1, r2) {
            check_covariance("exponential", one.as_ref())?;
            let phi = expm_taylor(Mat::from_fn(n, n, |i, j| s.a[(i, j)] * h).as_ref());
            let scale = max_abs(phi.as_ref()).powi(2) * max_abs(k0.as_ref()) * n as f64
                + max_abs(one.as_ref());
            let err = max_abs((&one - &two).as_ref());
            prop_assert!(err <= 1e-9 * scale, "{err:e} of {scale:e}");
        }
    }

    /// Indefinite, asymmetric or non-finite `K` handed to a step: a typed error, never Ok.
    #[test]
    fn steps_reject_what_is_not_a_covariance(
        s in system(3, 1),
        kind in 0usize..3,
        big in 1e-3f64..1e3,
    ) {
        let Some(sys) = state_space(&s) else { return Ok(()) };
        let n = s.a.nrows();
        let mut k = Mat::<f64>::identity(n, n);
        match kind {
            0 => k[(0, 0)] = -big,
            1 if n > 1 => { k[(1, 0)] = 1.0 + big; k[(0, 1)] = 1.0 + big; } // correlation > 1
            1 => k[(0, 0)] = f64::NAN,
            _ if n > 1 => k[(1, 0)] = big,                                    // asymmetric
            _ => k[(0, 0)] = f64::INFINITY,
        }
        for mut st in steppers(&sys, 1.0, true) {
            let mut kk = k.clone();
            let r = st.step(&sys, 0.0, 0.01, kk.as_mut());
            prop_assert!(r.is_err(), "{} accepted {k:?}", st.name());
        }
    }

    /// Both mean steppers: finite or a typed error; at small `h‖A‖` they agree.
    #[test]
    fn mean_steppers(
        s in system(200, 3),
        u in -6.0f64..3.0,
        f in prop::collection::vec(entry(3), 4),
        m0 in prop::collection::vec(entry(200), 4),
    ) {
        let n = s.a.nrows();
        let Some(sys) = state_space(&s) else { return Ok(()) };
        let Ok(sys) = sys.with_forcing(Col::from_fn(n, |i| f[i])) else { return Ok(()) };
        let h = step_for(s.norm_a, u);
        let m0 = Col::from_fn(n, |i| m0[i]);
        let mut out: Vec<Option<Col<f64>>> = Vec::new();
        let mut solvers: Vec<Box<dyn MeanSolver<StateSpace>>> = vec![Box::new(Trapezoidal::new(&sys).unwrap())];
        if h * s.norm_a <= EXP_MAX {
            solvers.push(Box::new(ExponentialMean::new(&sys).unwrap()));
        }
        for mut st in solvers {
            let mut m = m0.clone();
            match st.step(&sys, 0.0, h, m.as_mut()) {
                Ok(()) => {
                    prop_assert!(m.iter().all(|x| x.is_finite()), "{}: {m:?}", st.name());
                    out.push(Some(m));
                }
                Err(e) => { check_error(&e)?; out.push(None); }
            }
        }
        let hn = h * s.norm_a;
        if let [Some(a), Some(b)] = &out[..]
            && hn <= 1e-3
        {
            {
                let scale = m0.iter().chain(b.iter()).fold(h * 1e3, |x, y| x.max(y.abs()));
                let err = a.iter().zip(b.iter()).fold(0.0f64, |x, (p, q)| x.max((p - q).abs()));
                prop_assert!(err <= (30.0 * hn * hn + 1e-9) * scale, "{err:e} of {scale:e}");
            }
        }
    }

    /// `propagate` and `output_std` on random schedules: standard deviations finite and
    /// non-negative, times as scheduled, or a typed error.
    #[test]
    fn propagate_and_output_std(
        s in system(200, 2),
        u in -4.0f64..1.0,
        steps in 1usize..12,
        which in 0usize..4,
        c in matrix(2, 4, 2, 1.0),
        use_exp in any::<bool>(),
    ) {
        let Some(sys) = state_space(&s) else { return Ok(()) };
        let n = s.a.nrows();
        let h = step_for(s.norm_a, u);
        let Ok(grid) = TimeGrid::new(0.0, h, steps) else { return Ok(()) };
        let schedule = match which {
            0 => Schedule::EverySteps(1 + steps / 3),
            1 => Schedule::EverySeconds(grid.t_end() / 3.3),
            2 => Schedule::Times(vec![grid.t_end() * 0.37, grid.t_end()]),
            _ => Schedule::End,
        };
        let c = Mat::from_fn(2, n, |i, j| c[(i, j)]);
        let k0 = Mat::<f64>::zeros(n, n);
        let result = if use_exp && h * s.norm_a <= EXP_MAX {
            output_std(&sys, &mut Exponential::new(&sys).unwrap(), k0.as_ref(), &grid, &c, &schedule)
        } else {
            output_std(&sys, &mut CrankNicolson::new(&sys).unwrap(), k0.as_ref(), &grid, &c, &schedule)
        };
        match result {
            Ok(hist) => {
                let expected = schedule.times(&grid).unwrap();
                prop_assert_eq!(&hist.times, &expected);
                for row in &hist.std {
                    prop_assert!(row.iter().all(|x| x.is_finite() && *x >= 0.0), "{row:?}");
                }
            }
            Err(e) => check_error(&e)?,
        }
        // The same through `propagate` with a recorder observer.
        let mut rec = StdRecorder::new(&c, n).unwrap();
        let mut k = Mat::<f64>::zeros(n, n);
        let r = propagate(&sys, &mut CrankNicolson::new(&sys).unwrap(), &grid, k.as_mut(),
            &schedule, |_, t, k| rec.record(t, k));
        if let Err(e) = r { check_error(&e)?; } else { check_covariance("propagate", k.as_ref())?; }
    }

    /// `stationary_covariance` and `lyap` on well-scaled stable systems: the answer agrees
    /// with a Kronecker solve to within the equation's conditioning, and is a covariance.
    #[test]
    fn lyapunov_against_kronecker(s in system(6, 1)) {
        let Some(sys) = state_space(&s) else { return Ok(()) };
        let q = &s.b * &s.w * s.b.transpose();
        let x = match lyap(s.a.as_ref(), q.as_ref()) {
            Ok(x) => x,
            Err(e) => return check_error(&e),
        };
        prop_assert!(all_finite(x.as_ref()));
        let (xr, cond) = sylvester_kron(s.a.as_ref(), s.a.transpose(), q.as_ref());
        if cond * f64::EPSILON < 1e-4 {
            let err = fro((&x - &xr).as_ref());
            prop_assert!(err <= 1e3 * cond * f64::EPSILON * fro(xr.as_ref()) + f64::MIN_POSITIVE,
                "lyap off by {err:e} (cond {cond:e})");
        }
        if s.a.eigenvalues().map(|e| e.iter().all(|z| z.re < 0.0)).unwrap_or(false) {
            match stationary_covariance(&sys, 0.0) {
                Ok(k) => {
                    check_covariance("stationary_covariance", k.as_ref())?;
                    if cond * f64::EPSILON < 1e-4 {
                        let err = fro((&k - &xr).as_ref());
                        prop_assert!(err <= 1e3 * cond * f64::EPSILON * fro(xr.as_ref()) + f64::MIN_POSITIVE);
                    }
                }
                Err(e) => check_error(&e)?,
            }
        }
    }

    /// `sylvester` against the Kronecker solve.
    #[test]
    fn sylvester_against_kronecker(
        (a, b, c) in (1usize..=4, 1usize..=4).prop_flat_map(|(m, n)|
            (matrix(m, m, 1, 1.0), matrix(n, n, 1, 1.0), matrix(m, n, 1, 1.0))),
    ) {
        match sylvester(a.as_ref(), b.as_ref(), c.as_ref()) {
            Ok(x) => {
                prop_assert!(all_finite(x.as_ref()));
                let (xr, cond) = sylvester_kron(a.as_ref(), b.as_ref(), c.as_ref());
                if cond * f64::EPSILON < 1e-4 {
                    let err = fro((&x - &xr).as_ref());
                    prop_assert!(err <= 1e3 * cond * f64::EPSILON * fro(xr.as_ref()) + f64::MIN_POSITIVE,
                        "sylvester off by {err:e} (cond {cond:e})");
                }
            }
            Err(e) => check_error(&e)?,
        }
    }

    /// `expm` against scaled Taylor series, `RealSchur` by its backward error, and the
    /// Van Loan `Discretization` by the identity `A Q_d + Q_d Aᵀ = Φ Q Φᵀ − Q`.
    #[test]
    fn expm_schur_discretization(s in system(1, 1), h in 0.01f64..1.0) {
        let n = s.a.nrows();
        let ah = Mat::from_fn(n, n, |i, j| s.a[(i, j)] * h);
        let norm = norm1(ah.as_ref());
        let e = expm(ah.as_ref()).unwrap();
        let er = expm_taylor(ah.as_ref());
        let err = max_abs((&e - &er).as_ref());
        prop_assert!(err <= 1e-12 * n as f64 * (1.0 + norm) * norm.exp(), "expm off by {err:e}");

        let mut schur = RealSchur::new(n);
        schur.compute(s.a.as_ref()).unwrap();
        let (qm, t) = (schur.q(), schur.t());
        let back = fro((qm * t * qm.transpose() - &s.a).as_ref());
        prop_assert!(back <= 1e2 * n as f64 * f64::EPSILON * fro(s.a.as_ref()).max(f64::MIN_POSITIVE),
            "Schur backward error {back:e}");
        let orth = fro((qm.transpose() * qm - Mat::<f64>::identity(n, n)).as_ref());
        prop_assert!(orth <= 1e2 * n as f64 * f64::EPSILON);

        let q = &s.b * &s.w * s.b.transpose();
        let mut d = Discretization::new(n);
        d.compute(s.a.as_ref(), q.as_ref(), h).unwrap();
        let (phi, qd) = (d.phi(), d.qd());
        check_covariance("Q_d", qd)?;
        let lhs = &s.a * qd + qd * s.a.transpose();
        let rhs = phi * &q * phi.transpose() - &q;
        let scale = norm1(s.a.as_ref()) * max_abs(qd) + max_abs(phi).powi(2) * max_abs(q.as_ref()) * n as f64 + max_abs(q.as_ref());
        let res = max_abs((&lhs - &rhs).as_ref());
        prop_assert!(res <= 1e-10 * scale + f64::MIN_POSITIVE, "Van Loan identity off by {res:e} of {scale:e}");
        let phi_err = max_abs((phi - &er).as_ref());
        prop_assert!(phi_err <= 1e-12 * n as f64 * (1.0 + norm) * norm.exp());
    }
}

proptest! {
    #![proptest_config(config(64))]

    /// A small Monte Carlo run of either scheme: finite statistics or a typed error.
    #[test]
    fn monte_carlo_small(
        s in system(200, 2),
        u in -3.0f64..1.0,
        exact in any::<bool>(),
        c in matrix(1, 4, 1, 1.0),
    ) {
        let Some(sys) = state_space(&s) else { return Ok(()) };
        let n = s.a.nrows();
        let h = step_for(s.norm_a, u);
        if exact && h * s.norm_a > EXP_MAX { return Ok(()) }
        let Ok(mc) = MonteCarlo::new(0.0, 6.0 * h, h, 16) else { return Ok(()) };
        let mc = mc.with_scheme(if exact { Scheme::Exact } else { Scheme::EulerMaruyama });
        let c = Mat::from_fn(1, n, |i, j| c[(i, j)]);
        match mc.run(&sys, &c) {
            Ok(ens) => {
                for snap in ens.snapshots() {
                    prop_assert!(snap.mean(0).is_finite() && snap.std_dev(0).is_finite() && snap.std_dev(0) >= 0.0);
                }
            }
            Err(e) => check_error(&e)?,
        }
    }
}

/// The issue's hand-found cases of this layer, one by one.
#[test]
fn issue_cases() {
    // A singular Crank–Nicolson step names h and θ.
    let sys = StateSpace::new(faer::mat![[1.0]], faer::mat![[1.0]], faer::mat![[1.0]]).unwrap();
    let mut k = Mat::<f64>::zeros(1, 1);
    let e = CrankNicolson::new(&sys)
        .unwrap()
        .step(&sys, 0.0, 1.0, k.as_mut())
        .unwrap_err();
    assert!(
        matches!(
            e,
            Error::SingularStep {
                h: 1.0,
                theta: 0.5,
                ..
            }
        ),
        "{e}"
    );
    let msg = e.to_string();
    assert!(
        msg.contains("h = 1") && msg.contains("θ = 0.5") && msg.contains("smaller step"),
        "{msg}"
    );
    let _ = MatRef::<f64>::from_row_major_slice(&[0.0], 1, 1);
}
