//! Property tests of the algebraic kernels at the scales the robustness issue lists as
//! broken: badly scaled Bartels–Stewart (`D A D⁻¹`, D spanning `10^±4`), tiny matrices
//! (`10⁻³⁰⁰`) through the real Schur form, huge-norm `expm`, and the Padé degree selection
//! at `‖Ah‖ ≳ 10¹¹` reached from the exponential steppers and the Monte Carlo exact scheme.
//!
//! Each property asserts a correct answer (by backward error or against a Kronecker solve,
//! relative to the conditioning) or a typed error, and never a panic.
//!
//! Each property here failed on the kernels before balancing and scaling (the issue's
//! known-broken cases); they now run in every `cargo test`. The long sweep:
//! `RANDVIB_PROP_SWEEP=40 cargo test --release --test suite properties_kernels::`.

use crate::common_props;

use common_props::*;
use faer::Mat;
use proptest::prelude::*;
use randvib::StateSpace;
use randvib::covariance::{CovarianceSolver, Exponential, stationary_covariance};
use randvib::discretize::Discretization;
use randvib::linalg::RealSchur;
use randvib::linalg::expm::expm;
use randvib::lyapunov::{Lyapunov, LyapunovMethod, lyap};
use randvib::mean::{ExponentialMean, MeanSolver};
use randvib::monte_carlo::MonteCarlo;

/// A stable `n × n` matrix `D (S − c I) D⁻¹` with `D` spanning `10^±d`: well conditioned
/// before the similarity, badly scaled after it.
fn badly_scaled(n: usize, d: i32) -> impl Strategy<Value = (Mat<f64>, Vec<f64>)> {
    (matrix(n, n, 0, 1.0), prop::collection::vec(-d..=d, n)).prop_map(move |(s, e)| {
        let shift = norm1(s.as_ref()) + 0.5;
        let dd: Vec<f64> = e.iter().map(|&k| 10f64.powi(k)).collect();
        let a = Mat::from_fn(n, n, |i, j| {
            (s[(i, j)] - if i == j { shift } else { 0.0 }) * dd[i] / dd[j]
        });
        (a, dd)
    })
}

proptest! {
    #![proptest_config(config(48))]

    /// Bartels–Stewart on badly scaled stable equations: within the conditioning of the
    /// *balanced* problem of a Kronecker reference, or a typed error.
    #[test]
    fn bartels_stewart_badly_scaled((a, _d) in (2usize..=4).prop_flat_map(|n| badly_scaled(n, 4))) {
        let n = a.nrows();
        let q = Mat::<f64>::identity(n, n);
        let mut lyapunov = Lyapunov::with_method(n, LyapunovMethod::BartelsStewart).unwrap();
        let mut x = Mat::<f64>::zeros(n, n);
        let r = lyapunov.factor(a.as_ref()).and_then(|()| lyapunov.solve(q.as_ref(), x.as_mut()));
        if let Err(e) = r { return check_error(&e) }
        let (xr, _) = sylvester_kron(a.as_ref(), a.transpose(), q.as_ref());
        // The reference is accurate entrywise here (the Kronecker LU is scale-invariant
        // under full pivoting up to the diagonal similarity); compare entrywise.
        for i in 0..n { for j in 0..n {
            let tol = 1e-8 * (xr[(i, i)].abs() * xr[(j, j)].abs()).sqrt();
            prop_assert!((x[(i, j)] - xr[(i, j)]).abs() <= tol,
                "X[{i},{j}] = {:e}, reference {:e}", x[(i, j)], xr[(i, j)]);
        }}
        check_covariance("Bartels–Stewart X", x.as_ref())?;
    }

    /// `lyap` and `stationary_covariance` on tiny systems (`10⁻³⁰⁰·A`, `10⁻³⁰⁰·Q`): the
    /// solution scales exactly (X(sA, sQ) = X(A, Q)), or a typed error.
    #[test]
    fn lyapunov_tiny_scale(s in system(1, 0), e in 280i32..=305) {
        let n = s.a.nrows();
        let scale = 10f64.powi(-e);
        let q = &s.b * &s.w * s.b.transpose() + Mat::<f64>::identity(n, n);
        let Ok(x) = lyap(s.a.as_ref(), q.as_ref()) else { return Ok(()) };
        let at = Mat::from_fn(n, n, |i, j| s.a[(i, j)] * scale);
        let qt = Mat::from_fn(n, n, |i, j| q[(i, j)] * scale);
        match lyap(at.as_ref(), qt.as_ref()) {
            Ok(xt) => {
                let err = max_abs((&xt - &x).as_ref());
                prop_assert!(err <= 1e-6 * max_abs(x.as_ref()), "tiny lyap off by {err:e}");
            }
            Err(er) => check_error(&er)?,
        }
        if let Ok(sys) = StateSpace::new(at.clone(), Mat::from_fn(n, n, |i, j| if i == j { scale.sqrt() } else { 0.0 }), Mat::identity(n, n)) {
            match stationary_covariance(&sys, 0.0) {
                Ok(k) => check_covariance("stationary_covariance (tiny)", k.as_ref())?,
                Err(er) => check_error(&er)?,
            }
        }
    }

    /// Real Schur of tiny and huge matrices: backward error at round-off, or a typed error.
    #[test]
    fn real_schur_extreme_scale(s in system(0, 1), e in prop_oneof![-308i32..=-280, 280i32..=307]) {
        let n = s.a.nrows();
        let a = Mat::from_fn(n, n, |i, j| s.a[(i, j)] * 10f64.powi(e));
        let mut schur = RealSchur::new(n);
        match schur.compute(a.as_ref()) {
            Ok(()) => {
                let (qm, t) = (schur.q(), schur.t());
                prop_assert!(all_finite(t) && all_finite(qm));
                // Compare at the matrix's own scale (the product would under/overflow).
                let sa = max_abs(a.as_ref());
                if sa == 0.0 {
                    prop_assert!(max_abs(t) == 0.0);
                    return Ok(());
                }
                let ts = Mat::from_fn(n, n, |i, j| t[(i, j)] / sa);
                let an = Mat::from_fn(n, n, |i, j| a[(i, j)] / sa);
                let back = fro((qm * &ts * qm.transpose() - &an).as_ref());
                prop_assert!(back <= 1e3 * n as f64 * f64::EPSILON, "Schur backward error {back:e}");
            }
            Err(er) => check_error(&er)?,
        }
    }

    /// `expm` of large-norm matrices: `e^{A} e^{−A} = I`, or a typed error, never zeros.
    #[test]
    fn expm_large_norm(s in system(0, 0), e in 1i32..=25) {
        let n = s.a.nrows();
        // Skew part only, so e^{A} is orthogonal and well defined at any norm.
        let a = Mat::from_fn(n, n, |i, j| (s.a[(i, j)] - s.a[(j, i)]) * 10f64.powi(e));
        let ma = Mat::from_fn(n, n, |i, j| -a[(i, j)]);
        match (expm(a.as_ref()), expm(ma.as_ref())) {
            (Ok(p), Ok(m)) => {
                let norm = norm1(a.as_ref());
                prop_assert!(all_finite(p.as_ref()) && all_finite(m.as_ref()));
                // e^A is orthogonal: ‖e^A‖_F = √n, never zeros.
                prop_assert!(fro(p.as_ref()) >= 0.5, "e^A = {p:?} at ‖A‖ = {norm:e}");
                // Accurate to about ε‖A‖ (the conditioning of e^A at a skew A).
                let tol = 1e-6 + 1e3 * n as f64 * f64::EPSILON * norm;
                let err = max_abs((&p * &m - Mat::<f64>::identity(n, n)).as_ref());
                prop_assert!(err <= tol, "e^A e^-A − I = {err:e} at ‖A‖ = {norm:e}");
            }
            (Err(er), _) | (_, Err(er)) => check_error(&er)?,
        }
    }

    /// The exponential steppers, the discretization and the Monte Carlo exact scheme at
    /// `‖Ah‖` up to `10¹⁸`: a covariance / a finite mean, or a typed error; never a panic
    /// (the Padé degree selection overflowed there).
    #[test]
    fn exponential_routes_at_huge_norm(s in system(0, 0), e in 9i32..=18) {
        let n = s.a.nrows();
        let Ok(sys) = StateSpace::new(s.a.clone(), s.b.clone(), s.w.clone()) else { return Ok(()) };
        let h = 10f64.powi(e) / s.norm_a.max(1e-3);
        let mut k = Mat::<f64>::identity(n, n);
        match Exponential::new(&sys).unwrap().step(&sys, 0.0, h, k.as_mut()) {
            Ok(()) => check_covariance("exponential", k.as_ref())?,
            Err(er) => check_error(&er)?,
        }
        let mut m = faer::Col::<f64>::ones(n);
        match ExponentialMean::new(&sys).unwrap().step(&sys, 0.0, h, m.as_mut()) {
            Ok(()) => prop_assert!(m.iter().all(|x| x.is_finite())),
            Err(er) => check_error(&er)?,
        }
        let q = &s.b * &s.w * s.b.transpose();
        let mut d = Discretization::new(n);
        match d.compute(s.a.as_ref(), q.as_ref(), h) {
            Ok(()) => { prop_assert!(all_finite(d.phi())); check_covariance("Q_d", d.qd())?; }
            Err(er) => check_error(&er)?,
        }
        if let Ok(mc) = MonteCarlo::new(0.0, 2.0 * h, h, 8) {
            let c = Mat::<f64>::identity(1, n);
            match mc.run(&sys, &c) {
                Ok(ens) => prop_assert!(ens.snapshots().iter().all(|sn| sn.std_dev(0).is_finite())),
                Err(er) => check_error(&er)?,
            }
        }
    }
}
