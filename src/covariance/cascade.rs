//! The exponential step of a cascade: a stationary autonomous input block driving a
//! structure.
//!
//! The state is split `y = [x; z]` (`x` the first `n_x` states, `z` the other `n_z`) and the
//! system has the cascade form
//!
//! $$ A(t) = \begin{bmatrix} A_v(t) & G(t) \\\\ 0 & A_z(t) \end{bmatrix}, \qquad
//!    Q(t) = \begin{bmatrix} Q_v(t) & 0 \\\\ 0 & Q_z(t) \end{bmatrix}, \qquad
//!    A_z(t) P + P A_z(t)^\mathsf T + Q_z(t) = 0 \quad \text{for every } t , $$
//!
//! the input block `z` autonomous (nothing feeds back into it) and stationary with one
//! covariance `P` at every time. A spatial profile moved into time at speed `v(t)` has this
//! form (`A_z = v(t) 𝔽`, `Q_z = v(t) 𝔾 W 𝔾ᵀ`, so `P` does not depend on the speed), and so
//! has any filter whose parameters change only its time scale. Started from `K_zz = P`, the
//! input block stays at `P` for any `v(t)`, and only the structure block `K_vv` and the cross
//! block `K_vz` evolve:
//!
//! $$ \dot K_{vz} = A_v K_{vz} + K_{vz} A_z^\mathsf T + G P, \qquad
//!    \dot K_{vv} = A_v K_{vv} + K_{vv} A_v^\mathsf T + G K_{vz}^\mathsf T + K_{vz} G^\mathsf T + Q_v . $$
//!
//! **The step.** Let `K_∞(t)` be the stationary covariance of the system frozen at `t`
//! (`L_t[K_∞] + Q(t) = 0`, `L_t[K] = A(t) K + K A(t)ᵀ`). Its input block is `P`, its other
//! blocks solve the Sylvester equation `A_v X + X A_zᵀ + G P = 0` (`X_∞`) and the Lyapunov
//! equation `A_v Y + Y A_vᵀ + G X_∞ᵀ + X_∞ Gᵀ + Q_v = 0` (`Y_∞`). The deviation
//! `D = K − K_∞` obeys `Ḋ = L_t[D] − K̇_∞` and has a zero input block. Over a step the
//! generator is frozen at the midpoint `t_m` (`Φ = e^{A(t_m) h}`) and `K_∞` is taken linear,
//! `K_∞(t_m) + (t − t_m) K̇_∞`; both are integrated exactly:
//!
//! $$ D_1 = \Phi D_0 \Phi^\mathsf T - Z, \qquad
//!    Z = \int_0^h e^{(h-s) \mathcal L}(\dot K_\infty)\\, ds, \qquad
//!    \mathcal L(Z) = \Phi \dot K_\infty \Phi^\mathsf T - \dot K_\infty , $$
//!
//! `D_0 = K_0 − K_∞(t_m) + (h/2) K̇_∞`, `K_1 = K_∞(t_m) + (h/2) K̇_∞ + D_1`. `Z` is one more
//! Sylvester and Lyapunov solve with the factorizations `K_∞(t_m)` already needed; `K̇_∞` is the
//! difference quotient of `K_∞` at consecutive midpoints. With
//! `Φ = [[Φ_v, Φ_vz], [0, Φ_z]]` and `M = Φ_v D_vz`, a congruence of a matrix with a zero input
//! block is
//!
//! $$ (\Phi D \Phi^\mathsf T)_{vz} = M \Phi_z^\mathsf T, \qquad
//!    (\Phi D \Phi^\mathsf T)_{vv} = \Phi_v D_{vv} \Phi_v^\mathsf T + \Phi_{vz} M^\mathsf T + M \Phi_{vz}^\mathsf T , $$
//!
//! so no Van Loan block of twice the state dimension is formed: one exponential of `A h`
//! (`n × n`, its products on the three non-zero blocks of the block-triangular `A`, its
//! balancing started from the previous step's), one Sylvester factorization (`n_x`, `n_z`),
//! three Sylvester and two Lyapunov solves per step. The Lyapunov factorization of `A_v` is
//! kept while `A_v` does not change, and so is the Sylvester one while `A_v` does not change
//! and `A_z = c A_z0` (a spatial filter at speed `v(t)`): the Schur form of `c A_z0ᵀ` is the
//! kept one scaled, with no new decomposition. Together these took a third off the step of
//! the two-rail vehicle (callgrind, docs/benchmarks.md).
//!
//! **Accuracy.** Exact for time-invariant systems (then `K̇_∞ = 0` and everything is computed
//! once per step size). For time-varying ones the step is second order *uniformly in the
//! stiffness*: the frozen-midpoint exponential alone ([`Exponential`](super::Exponential))
//! leaves a fast mode (`|λ| h ≫ 1`) at its equilibrium of the step midpoint instead of the
//! step end, an error `(h/2) K̇_∞` that makes it first order once the steps are longer than
//! the fastest time constants; the `K̇_∞` term removes it.
//!
//! **Checks.** Every step verifies the cascade form at the midpoint: the block `A_zv` and the
//! noise coupling `Q_vz` are zero, and `P` is stationary for `A_z(t)`, `Q_z(t)` (cheaply when
//! `A_z`, `Q_z` are one positive multiple of the matrices `P` was computed from, otherwise by
//! the residual); on entry `K_zz` must be `P`. A violation is an error, never a silently
//! wrong step.
//!
//! **Positivity.** Unlike [`Exponential`](super::Exponential) (a congruence plus a Gramian), the
//! step is not positive semidefinite by construction: `K_zz = P` is exact, and the structure
//! blocks carry the step's truncation error, which in the directions where `P` is nearly
//! singular (the Padé delay states) shows as slightly negative eigenvalues of the whole `K` —
//! about `−2·10⁻¹⁰` against a largest eigenvalue of `5·10⁻³` for the four-axle rail vehicle
//! 0.5 s after a start from rest at 0.1 s steps, `−9·10⁻¹³` at 1 s, `−8·10⁻¹⁷` at 12.5 ms
//! steps. Every step checks the necessary conditions (variances, 2 × 2 minors) to
//! `10⁻¹⁰` of the largest variance; the full eigenvalue test that
//! [`propagate`](super::propagate) applies to its initial `K` allows only `10⁻¹⁰` of the
//! largest entry, so restarting a propagation from a coarse-step result early in a transient
//! can be refused: continue with the same stepper instead (or refine the start with
//! [`SubSteps`](super::SubSteps)).

use super::{CovarianceSolver, Stepper, check_step_args_with, check_system};
use crate::error::{Error, Result};
use crate::lyapunov::{Lyapunov, Sylvester};
use crate::system::system_id;
use crate::{LinearSystem, SystemMatrices};
use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, MatMut, MatRef, Par};

/// Relative tolerance of the structural checks (stationarity of `P`, `K_zz = P`).
const STRUCTURE_TOL: f64 = 1e-9;

/// Round-off allowance of the positivity check of a step's result, relative to the largest
/// variance. The structure blocks are sums `K_∞ + (h/2) K̇_∞ + Φ D Φᵀ − Z` of terms as large as
/// the stationary covariance, each from a Sylvester or Lyapunov solve; early in a start from
/// rest (`K_vv ≈ 0`, exactly on the boundary of the cone to leading order: the structure is
/// driven by the input block alone) their cancellation leaves round-off of the solves'
/// condition times `ε |K_∞|`, measured above `10⁻¹²` for the half car at `h` = 12.5 ms.
const POSITIVITY_SLACK: f64 = 1e-10;

/// The exponential step of a cascade: a stationary autonomous input block driving a
/// structure.
///
/// The state is split `y = [x; z]` (`x` the first `n_x` states, `z` the other `n_z`) and the
/// system has the cascade form
///
/// $$ A(t) = \begin{bmatrix} A_v(t) & G(t) \\\\ 0 & A_z(t) \end{bmatrix}, \qquad
///    Q(t) = \begin{bmatrix} Q_v(t) & 0 \\\\ 0 & Q_z(t) \end{bmatrix}, \qquad
///    A_z(t) P + P A_z(t)^\mathsf T + Q_z(t) = 0 \quad \text{for every } t , $$
///
/// the input block `z` autonomous (nothing feeds back into it) and stationary with one
/// covariance `P` at every time. A spatial profile moved into time at speed `v(t)` has this
/// form (`A_z = v(t) 𝔽`, `Q_z = v(t) 𝔾 W 𝔾ᵀ`, so `P` does not depend on the speed), and so
/// has any filter whose parameters change only its time scale. Started from `K_zz = P`, the
/// input block stays at `P` for any `v(t)`, and only the structure block `K_vv` and the cross
/// block `K_vz` evolve:
///
/// $$ \dot K_{vz} = A_v K_{vz} + K_{vz} A_z^\mathsf T + G P, \qquad
///    \dot K_{vv} = A_v K_{vv} + K_{vv} A_v^\mathsf T + G K_{vz}^\mathsf T + K_{vz} G^\mathsf T + Q_v . $$
///
/// **The step.** Let `K_∞(t)` be the stationary covariance of the system frozen at `t`
/// (`L_t[K_∞] + Q(t) = 0`, `L_t[K] = A(t) K + K A(t)ᵀ`). Its input block is `P`, its other
/// blocks solve the Sylvester equation `A_v X + X A_zᵀ + G P = 0` (`X_∞`) and the Lyapunov
/// equation `A_v Y + Y A_vᵀ + G X_∞ᵀ + X_∞ Gᵀ + Q_v = 0` (`Y_∞`). The deviation
/// `D = K − K_∞` obeys `Ḋ = L_t[D] − K̇_∞` and has a zero input block. Over a step the
/// generator is frozen at the midpoint `t_m` (`Φ = e^{A(t_m) h}`) and `K_∞` is taken linear,
/// `K_∞(t_m) + (t − t_m) K̇_∞`; both are integrated exactly:
///
/// $$ D_1 = \Phi D_0 \Phi^\mathsf T - Z, \qquad
///    Z = \int_0^h e^{(h-s) \mathcal L}(\dot K_\infty)\\, ds, \qquad
///    \mathcal L(Z) = \Phi \dot K_\infty \Phi^\mathsf T - \dot K_\infty , $$
///
/// `D_0 = K_0 − K_∞(t_m) + (h/2) K̇_∞`, `K_1 = K_∞(t_m) + (h/2) K̇_∞ + D_1`. `Z` is one more
/// Sylvester and Lyapunov solve with the factorizations `K_∞(t_m)` already needed; `K̇_∞` is the
/// difference quotient of `K_∞` at consecutive midpoints. With
/// `Φ = [[Φ_v, Φ_vz], [0, Φ_z]]` and `M = Φ_v D_vz`, a congruence of a matrix with a zero input
/// block is
///
/// $$ (\Phi D \Phi^\mathsf T)_{vz} = M \Phi_z^\mathsf T, \qquad
///    (\Phi D \Phi^\mathsf T)_{vv} = \Phi_v D_{vv} \Phi_v^\mathsf T + \Phi_{vz} M^\mathsf T + M \Phi_{vz}^\mathsf T , $$
///
/// so no Van Loan block of twice the state dimension is formed: one exponential of `A h`
/// (`n × n`, its products on the three non-zero blocks of the block-triangular `A`, its
/// balancing started from the previous step's), one Sylvester factorization (`n_x`, `n_z`),
/// three Sylvester and two Lyapunov solves per step. The Lyapunov factorization of `A_v` is
/// kept while `A_v` does not change, and so is the Sylvester one while `A_v` does not change
/// and `A_z = c A_z0` (a spatial filter at speed `v(t)`): the Schur form of `c A_z0ᵀ` is the
/// kept one scaled, with no new decomposition. Together these took a third off the step of
/// the two-rail vehicle (callgrind, docs/benchmarks.md).
///
/// **Accuracy.** Exact for time-invariant systems (then `K̇_∞ = 0` and everything is computed
/// once per step size). For time-varying ones the step is second order *uniformly in the
/// stiffness*: the frozen-midpoint exponential alone ([`Exponential`](super::Exponential))
/// leaves a fast mode (`|λ| h ≫ 1`) at its equilibrium of the step midpoint instead of the
/// step end, an error `(h/2) K̇_∞` that makes it first order once the steps are longer than
/// the fastest time constants; the `K̇_∞` term removes it.
///
/// **Checks.** Every step verifies the cascade form at the midpoint: the block `A_zv` and the
/// noise coupling `Q_vz` are zero, and `P` is stationary for `A_z(t)`, `Q_z(t)` (cheaply when
/// `A_z`, `Q_z` are one positive multiple of the matrices `P` was computed from, otherwise by
/// the residual); on entry `K_zz` must be `P`. A violation is an error, never a silently
/// wrong step.
///
/// **Positivity.** Unlike [`Exponential`](super::Exponential) (a congruence plus a Gramian), the
/// step is not positive semidefinite by construction: `K_zz = P` is exact, and the structure
/// blocks carry the step's truncation error, which in the directions where `P` is nearly
/// singular (the Padé delay states) shows as slightly negative eigenvalues of the whole `K` —
/// about `−2·10⁻¹⁰` against a largest eigenvalue of `5·10⁻³` for the four-axle rail vehicle
/// 0.5 s after a start from rest at 0.1 s steps, `−9·10⁻¹³` at 1 s, `−8·10⁻¹⁷` at 12.5 ms
/// steps. Every step checks the necessary conditions (variances, 2 × 2 minors) to
/// `10⁻¹⁰` of the largest variance; the full eigenvalue test that
/// [`propagate`](super::propagate) applies to its initial `K` allows only `10⁻¹⁰` of the
/// largest entry, so restarting a propagation from a coarse-step result early in a transient
/// can be refused: continue with the same stepper instead (or refine the start with
/// [`SubSteps`](super::SubSteps)).
///
///
/// ```
/// use faer::{mat, Mat};
/// use randvib::covariance::{CascadeExponential, CovarianceSolver, Exponential};
/// use randvib::StateSpace;
/// // x' = -x + z, z' = -2 z + w (W = 4): z is stationary with P = 1.
/// let sys = StateSpace::new(mat![[-1.0, 1.0], [0.0, -2.0]], mat![[0.0], [1.0]], mat![[4.0]])?;
/// let mut cascade = CascadeExponential::new(&sys, 1)?;
/// let mut k = mat![[0.0, 0.0], [0.0, 1.0]];
/// let mut reference = k.clone();
/// cascade.step(&sys, 0.0, 0.5, k.as_mut())?;
/// Exponential::new(&sys)?.step(&sys, 0.0, 0.5, reference.as_mut())?;
/// assert!((k[(0, 0)] - reference[(0, 0)]).abs() < 1e-14);
/// # Ok::<(), randvib::Error>(())
/// ```
pub struct CascadeExponential {
    n: usize,
    nx: usize,
    /// Stationary covariance `P` of the input block.
    p: Mat<f64>,
    /// `A_z`, `Q_z` at the time `P` was computed (for the cheap proportionality check).
    az0: Mat<f64>,
    qz0: Mat<f64>,
    /// The system at the step midpoint, and at the step start when no previous midpoint is
    /// known.
    mid: SystemMatrices,
    aux: SystemMatrices,
    taylor: TaylorExp,
    /// `A h` balanced (column-major), its balancing exponents, and `Φ`.
    ah: Vec<f64>,
    ah_exp: Vec<i32>,
    /// The balancing found on top of the previous step's (warm start), and whether
    /// `ah_exp` holds a previous step's balancing.
    ah_inc: Vec<i32>,
    ah_warm: bool,
    phi: Mat<f64>,
    syl: Sylvester,
    syl_aux: Sylvester,
    /// The kept bases of `syl` and `syl_aux`.
    syl_base: SylBase,
    aux_base: SylBase,
    lyap: Lyapunov,
    /// `A_v` the Lyapunov solver was factored for.
    lyap_av: Mat<f64>,
    lyap_ready: bool,
    /// `K_∞` at the midpoint (`X_∞`, `Y_∞`) and at the previous midpoint (or the step start).
    xinf: Mat<f64>,
    yinf: Mat<f64>,
    xprev: Mat<f64>,
    yprev: Mat<f64>,
    /// `(t_m, t + h, system)` of the last completed step of a time-varying system.
    prev: Option<(f64, f64, usize)>,
    /// `K̇_∞` blocks, `Z` blocks, congruence outputs, deviation blocks.
    dx: Mat<f64>,
    dy: Mat<f64>,
    zx: Mat<f64>,
    zy: Mat<f64>,
    ox: Mat<f64>,
    oy: Mat<f64>,
    ex: Mat<f64>,
    ey: Mat<f64>,
    /// Scratch: `G P` / known terms (`n_x × n_z`, `n_x × n_x`), `M`, `Φ_v D_vv`, residual.
    gp: Mat<f64>,
    cvv: Mat<f64>,
    m: Mat<f64>,
    pd: Mat<f64>,
    res: Mat<f64>,
    current: Mat<f64>,
    next: Mat<f64>,
    time_invariant: bool,
    cached_h: Option<f64>,
}

fn mul(dst: MatMut<'_, f64>, acc: Accum, a: MatRef<'_, f64>, b: MatRef<'_, f64>, alpha: f64) {
    matmul(dst, acc, a, b, alpha, Par::Seq);
}

/// `dst (=|+=) a b` for block upper-triangular `a`, `b` (first `nx` rows and columns the
/// `v` block, `a_zv = b_zv = 0`): the three non-zero blocks only; `dst_zv` is left as it is
/// (zero for the workspaces of [`TaylorExp`], which start at zero and are never written
/// there).
fn mul_upper(
    nx: usize,
    dst: MatMut<'_, f64>,
    acc: Accum,
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    alpha: f64,
) {
    let n = a.nrows();
    let nz = n - nx;
    let mut dst = dst;
    let (av, avz, az) = (
        a.submatrix(0, 0, nx, nx),
        a.submatrix(0, nx, nx, nz),
        a.submatrix(nx, nx, nz, nz),
    );
    let (bv, bvz, bz) = (
        b.submatrix(0, 0, nx, nx),
        b.submatrix(0, nx, nx, nz),
        b.submatrix(nx, nx, nz, nz),
    );
    mul(dst.as_mut().submatrix_mut(0, 0, nx, nx), acc, av, bv, alpha);
    mul(
        dst.as_mut().submatrix_mut(nx, nx, nz, nz),
        acc,
        az,
        bz,
        alpha,
    );
    let mut dvz = dst.as_mut().submatrix_mut(0, nx, nx, nz);
    mul(dvz.as_mut(), acc, av, bvz, alpha);
    mul(dvz, Accum::Add, avz, bz, alpha);
}

fn max_abs(m: MatRef<'_, f64>) -> f64 {
    let mut s = 0.0f64;
    for j in 0..m.ncols() {
        for i in 0..m.nrows() {
            s = s.max(m[(i, j)].abs());
        }
    }
    s
}

fn symmetrize(mut m: MatMut<'_, f64>) {
    for j in 0..m.ncols() {
        for i in 0..j {
            let s = 0.5 * (m[(i, j)] + m[(j, i)]);
            m[(i, j)] = s;
            m[(j, i)] = s;
        }
    }
}

/// The cascade form at the evaluated time: `A_zv = 0` and `Q_vz = 0` exactly.
fn check_cascade(m: &SystemMatrices, nx: usize) -> Result<()> {
    let n = m.a.nrows();
    for j in 0..nx {
        for i in nx..n {
            if m.a[(i, j)] != 0.0 {
                return Err(Error::InvalidModel {
                    what: "the system is not a cascade: the structure block feeds back into the input block (A_zv ≠ 0)",
                    hint: "order the states [structure; input] and pass the number of structure states as the split; an input block driven by the structure needs Exponential or CrankNicolson",
                });
            }
            if m.q[(i, j)] != 0.0 {
                return Err(Error::InvalidModel {
                    what: "the system is not a cascade: the noise of the structure block is correlated with the input block's (Q_vz ≠ 0)",
                    hint: "the input block must have its own noise; use Exponential or CrankNicolson for correlated noise",
                });
            }
        }
    }
    Ok(())
}

/// Checks that `p` is stationary for the input block of `mats`; returns `Some(c)` when
/// `A_z = c A_z0` and `Q_z = c Q_z0` to `4ε` of their largest entries (then the Schur form of
/// `A_z` is that of `A_z0` scaled, see [`factor_syl`]).
fn check_stationary(
    mats: &SystemMatrices,
    nx: usize,
    p: &Mat<f64>,
    az0: &Mat<f64>,
    qz0: &Mat<f64>,
    res: &mut Mat<f64>,
) -> Result<Option<f64>> {
    let nz = p.nrows();
    let az = mats.a.as_ref().submatrix(nx, nx, nz, nz);
    let qz = mats.q.as_ref().submatrix(nx, nx, nz, nz);
    // Cheap path: A_z = c A_z0, Q_z = c Q_z0 for one c > 0.
    let (mut bi, mut bj, mut big) = (0, 0, 0.0f64);
    for j in 0..nz {
        for i in 0..nz {
            if az0[(i, j)].abs() > big {
                (bi, bj, big) = (i, j, az0[(i, j)].abs());
            }
        }
    }
    let c = az[(bi, bj)] / az0[(bi, bj)];
    if c.is_finite() && c > 0.0 {
        let (sa, sq) = (max_abs(az), max_abs(qz));
        let mut proportional = true;
        'outer: for j in 0..nz {
            for i in 0..nz {
                if (az[(i, j)] - c * az0[(i, j)]).abs() > 4.0 * f64::EPSILON * sa
                    || (qz[(i, j)] - c * qz0[(i, j)]).abs() > 4.0 * f64::EPSILON * sq
                {
                    proportional = false;
                    break 'outer;
                }
            }
        }
        if proportional {
            return Ok(Some(c));
        }
    }
    // General path: the residual A_z P + P A_zᵀ + Q_z.
    mul(res.as_mut(), Accum::Replace, az, p.as_ref(), 1.0);
    let mut worst = 0.0f64;
    for j in 0..nz {
        for i in 0..=j {
            let r = res[(i, j)] + res[(j, i)] + qz[(i, j)];
            worst = worst.max(r.abs());
        }
    }
    let scale = max_abs(az) * max_abs(p.as_ref()) * nz as f64 + max_abs(qz);
    if worst.is_nan() || worst > STRUCTURE_TOL * scale {
        return Err(Error::InvalidModel {
            what: "the input block of the cascade is not stationary at this time (A_z P + P A_zᵀ + Q_z ≠ 0 for the P of t = 0)",
            hint: "CascadeExponential needs an input block whose stationary covariance does not change (a spatial filter at any speed); use Exponential or CrankNicolson otherwise",
        });
    }
    Ok(None)
}

/// `e^X` by scaling and squaring of the degree-15 Taylor polynomial (Paterson–Stockmeyer,
/// six products), the products on faer's kernels: `X/2^s` has `‖·‖₁ ≤ 1/2`, where the
/// truncation error `2^{−15}/15! ≈ 2·10⁻¹⁷` is below the unit round-off.
///
/// `X` is block upper triangular (`X_zv = 0`, the cascade form), and so is every power and
/// polynomial of it: the products form only the three non-zero blocks,
/// `(AB)_v = A_v B_v`, `(AB)_vz = A_v B_vz + A_vz B_z`, `(AB)_z = A_z B_z`, and the zero block
/// stays exactly zero — `n_x³ + n_x² n_z + n_x n_z² + n_z³` multiplications instead of `n³`
/// (39 % fewer for the two-rail vehicle, `n_x = 34`, `n_z = 93`).
struct TaylorExp {
    nx: usize,
    x: Mat<f64>,
    x2: Mat<f64>,
    x3: Mat<f64>,
    x4: Mat<f64>,
    acc: Mat<f64>,
    tmp: Mat<f64>,
}

/// `1/k!`, `k = 0..=15`.
const INV_FACTORIAL: [f64; 16] = {
    let mut c = [1.0; 16];
    let mut k = 1;
    while k < 16 {
        c[k] = c[k - 1] / k as f64;
        k += 1;
    }
    c
};

impl TaylorExp {
    fn new(n: usize, nx: usize) -> Self {
        let z = || Mat::<f64>::zeros(n, n);
        Self {
            nx,
            x: z(),
            x2: z(),
            x3: z(),
            x4: z(),
            acc: z(),
            tmp: z(),
        }
    }

    fn exp(&mut self, a: MatRef<'_, f64>, mut out: MatMut<'_, f64>) -> Result<()> {
        let (n, nx) = (a.nrows(), self.nx);
        let mut norm = 0.0f64;
        for j in 0..n {
            let mut c = 0.0;
            for i in 0..n {
                c += a[(i, j)].abs();
            }
            norm = norm.max(c);
        }
        if !norm.is_finite() {
            return Err(Error::NonFinite {
                what: "generator A h of the cascade step",
                row: 0,
                col: 0,
                value: norm,
            });
        }
        let s = if norm > 0.5 {
            (norm / 0.5).log2().ceil() as i32
        } else {
            0
        };
        if s > 1000 {
            return Err(Error::IllConditioned {
                what: "matrix exponential of the cascade step",
                condition: norm,
                hint: "take smaller steps",
            });
        }
        for j in 0..n {
            for i in 0..n {
                self.x[(i, j)] = crate::linalg::balance::ldexp(a[(i, j)], -s);
            }
        }
        mul_upper(
            nx,
            self.x2.as_mut(),
            Accum::Replace,
            self.x.as_ref(),
            self.x.as_ref(),
            1.0,
        );
        mul_upper(
            nx,
            self.x3.as_mut(),
            Accum::Replace,
            self.x2.as_ref(),
            self.x.as_ref(),
            1.0,
        );
        mul_upper(
            nx,
            self.x4.as_mut(),
            Accum::Replace,
            self.x2.as_ref(),
            self.x2.as_ref(),
            1.0,
        );
        // B_j = Σ_{i<4} c_{4j+i} X^i; T = B0 + X⁴(B1 + X⁴(B2 + X⁴ B3)).
        let block = |dst: &mut Mat<f64>, j: usize, x: &Mat<f64>, x2: &Mat<f64>, x3: &Mat<f64>| {
            let c = &INV_FACTORIAL[4 * j..4 * j + 4];
            for col in 0..n {
                for row in 0..n {
                    let mut v =
                        c[1] * x[(row, col)] + c[2] * x2[(row, col)] + c[3] * x3[(row, col)];
                    if row == col {
                        v += c[0];
                    }
                    dst[(row, col)] = v;
                }
            }
        };
        block(&mut self.acc, 3, &self.x, &self.x2, &self.x3);
        for j in (0..3).rev() {
            block(&mut self.tmp, j, &self.x, &self.x2, &self.x3);
            mul_upper(
                nx,
                self.tmp.as_mut(),
                Accum::Add,
                self.x4.as_ref(),
                self.acc.as_ref(),
                1.0,
            );
            std::mem::swap(&mut self.tmp, &mut self.acc);
        }
        for _ in 0..s {
            mul_upper(
                nx,
                self.tmp.as_mut(),
                Accum::Replace,
                self.acc.as_ref(),
                self.acc.as_ref(),
                1.0,
            );
            std::mem::swap(&mut self.tmp, &mut self.acc);
        }
        out.copy_from(self.acc.as_ref());
        Ok(())
    }
}

/// The stationary-solve workspace borrowed from the stepper's fields.
macro_rules! solves {
    ($s:ident) => {
        Solves {
            lyap: &mut $s.lyap,
            lyap_av: &mut $s.lyap_av,
            lyap_ready: &mut $s.lyap_ready,
            gp: &mut $s.gp,
            cvv: &mut $s.cvv,
        }
    };
}

/// What a Sylvester workspace of the stepper keeps for [`factor_syl`]: the `A_v` and the
/// factor `c` (`A_z = c A_z0`) of its kept base.
#[derive(Clone, Debug)]
struct SylBase {
    av: Mat<f64>,
    c: Option<f64>,
    /// Factorizations served by rescaling (for the tests).
    rescaled: usize,
}

/// Largest ratio `c / c_base` (and its inverse) for which the kept Schur form is rescaled
/// instead of recomputed (the normalization of the factorization stays well inside range).
const MAX_RESCALE: f64 = 16.0;

/// Factors `syl` for `A_v`, `A_zᵀ`. When `A_v` is the one of the kept base and
/// `A_z = c A_z0` (`c` from [`check_stationary`]), the Schur form of `A_zᵀ` is the kept one
/// scaled by `c / c_base` (a spatial filter at another speed: `A_z = v(t) 𝔽`), and no Schur
/// decomposition is computed; otherwise both are factored and kept as the new base.
fn factor_syl(
    syl: &mut Sylvester,
    base: &mut SylBase,
    av: MatRef<'_, f64>,
    az: MatRef<'_, f64>,
    c: Option<f64>,
) -> Result<()> {
    if let (Some(c), Some(c0)) = (c, base.c) {
        let r = c / c0;
        if (1.0 / MAX_RESCALE..=MAX_RESCALE).contains(&r) && base.av.as_ref() == av {
            base.rescaled += 1;
            return syl.rescale_b(r);
        }
    }
    base.c = None;
    syl.factor(av, az.transpose())?;
    if c.is_some() {
        syl.keep_b_base();
        base.av.copy_from(av);
        base.c = c;
    }
    Ok(())
}

/// Workspace of the stationary solves.
struct Solves<'a> {
    lyap: &'a mut Lyapunov,
    lyap_av: &'a mut Mat<f64>,
    lyap_ready: &'a mut bool,
    gp: &'a mut Mat<f64>,
    cvv: &'a mut Mat<f64>,
}

impl Solves<'_> {
    /// Factors the Lyapunov solver for `A_v` unless it already is.
    fn lyapunov_for(&mut self, av: MatRef<'_, f64>) -> Result<()> {
        if !*self.lyap_ready || self.lyap_av.as_ref() != av {
            *self.lyap_ready = false;
            self.lyap.factor(av)?;
            self.lyap_av.copy_from(av);
            *self.lyap_ready = true;
        }
        Ok(())
    }

    /// Solves `A_v X + X A_zᵀ + C_x = 0`, then
    /// `A_v Y + Y A_vᵀ + G Xᵀ + X Gᵀ + C_y = 0` (`syl` factored for `A_v`, `A_zᵀ`; `c_y`
    /// symmetric).
    #[allow(clippy::too_many_arguments)]
    fn solve(
        &mut self,
        syl: &mut Sylvester,
        a: MatRef<'_, f64>,
        nx: usize,
        c_x: MatRef<'_, f64>,
        c_y: MatRef<'_, f64>,
        x: &mut Mat<f64>,
        y: &mut Mat<f64>,
    ) -> Result<()> {
        let nz = a.nrows() - nx;
        let g = a.submatrix(0, nx, nx, nz);
        syl.solve(c_x, x.as_mut())?;
        mul(
            self.cvv.as_mut(),
            Accum::Replace,
            g,
            x.as_ref().transpose(),
            1.0,
        );
        for j in 0..nx {
            for i in 0..=j {
                let s = self.cvv[(i, j)] + self.cvv[(j, i)] + 0.5 * (c_y[(i, j)] + c_y[(j, i)]);
                self.cvv[(i, j)] = s;
                self.cvv[(j, i)] = s;
            }
        }
        self.lyapunov_for(a.submatrix(0, 0, nx, nx))?;
        self.lyap.solve(self.cvv.as_ref(), y.as_mut())?;
        symmetrize(y.as_mut());
        Ok(())
    }

    /// `K_∞` of the frozen system in `mats` into `x`, `y` (factoring `syl` through
    /// [`factor_syl`] with its kept base `base` and the proportionality factor `c`).
    #[allow(clippy::too_many_arguments)]
    fn stationary(
        &mut self,
        syl: &mut Sylvester,
        base: &mut SylBase,
        c: Option<f64>,
        mats: &SystemMatrices,
        nx: usize,
        p: &Mat<f64>,
        x: &mut Mat<f64>,
        y: &mut Mat<f64>,
    ) -> Result<()> {
        let a = mats.a.as_ref();
        let nz = a.nrows() - nx;
        let (av, g, az) = (
            a.submatrix(0, 0, nx, nx),
            a.submatrix(0, nx, nx, nz),
            a.submatrix(nx, nx, nz, nz),
        );
        factor_syl(syl, base, av, az, c)?;
        mul(self.gp.as_mut(), Accum::Replace, g, p.as_ref(), 1.0);
        let gp = std::mem::replace(self.gp, Mat::new());
        let r = self.solve(
            syl,
            a,
            nx,
            gp.as_ref(),
            mats.q.as_ref().submatrix(0, 0, nx, nx),
            x,
            y,
        );
        *self.gp = gp;
        r
    }
}

/// `(Φ D Φᵀ)_vz → ox`, `(Φ D Φᵀ)_vv → oy` for `D` with blocks `dx` (vz), `dy` (vv) and a zero
/// input block.
#[allow(clippy::too_many_arguments)]
fn congruence(
    phi: MatRef<'_, f64>,
    nx: usize,
    dx: MatRef<'_, f64>,
    dy: MatRef<'_, f64>,
    m: &mut Mat<f64>,
    pd: &mut Mat<f64>,
    ox: &mut Mat<f64>,
    oy: &mut Mat<f64>,
) {
    let nz = phi.nrows() - nx;
    let phv = phi.submatrix(0, 0, nx, nx);
    let phvz = phi.submatrix(0, nx, nx, nz);
    let phz = phi.submatrix(nx, nx, nz, nz);
    mul(m.as_mut(), Accum::Replace, phv, dx, 1.0);
    mul(pd.as_mut(), Accum::Replace, phv, dy, 1.0);
    mul(
        ox.as_mut(),
        Accum::Replace,
        m.as_ref(),
        phz.transpose(),
        1.0,
    );
    mul(
        oy.as_mut(),
        Accum::Replace,
        pd.as_ref(),
        phv.transpose(),
        1.0,
    );
    // 2 Φ_vz Mᵀ, symmetrized: Φ_vz Mᵀ + M Φ_vzᵀ.
    mul(oy.as_mut(), Accum::Add, phvz, m.as_ref().transpose(), 2.0);
    symmetrize(oy.as_mut());
}

impl CascadeExponential {
    /// A cascade stepper for `system` with the structure block the first `split` states and
    /// the stationary input block the rest. `P` is computed from the input block at `t = 0`
    /// (`A_z(0) P + P A_z(0)ᵀ + Q_z(0) = 0`); every step checks that it stays stationary.
    ///
    /// # Errors
    /// [`Error::OutOfRange`] for `split` not in `1..n` (both blocks must be non-empty);
    /// [`Error::InvalidModel`] if the system is not a cascade at `t = 0` (`A_zv ≠ 0` or
    /// `Q_vz ≠ 0`); [`Error::Unstable`] if the input block is not stable (it has no
    /// stationary covariance); the system's validation and evaluation errors.
    pub fn new<S: LinearSystem + ?Sized>(system: &S, split: usize) -> Result<Self> {
        let n = system.state_dim();
        if split == 0 || split >= n {
            return Err(Error::OutOfRange {
                what: "split of a cascade (number of structure states before the input block; both blocks non-empty)",
                value: split as f64,
                min: 1.0,
                max: n.saturating_sub(1) as f64,
            });
        }
        let (nx, nz) = (split, n - split);
        let mut mid = SystemMatrices::for_system(system)?;
        mid.evaluate(system, 0.0)?;
        check_cascade(&mid, nx)?;
        let az0 = mid.a.as_ref().submatrix(nx, nx, nz, nz).to_owned();
        let qz0 = mid.q.as_ref().submatrix(nx, nx, nz, nz).to_owned();
        let (re, im) =
            crate::linalg::balance::balanced_eigenvalues("input block A_z(0)", az0.as_ref())?;
        for (&re, &im) in re.iter().zip(&im) {
            if re.is_nan() || re >= 0.0 {
                return Err(Error::Unstable {
                    what: "input block A_z(0) of the cascade (it has no stationary covariance)",
                    re,
                    im,
                });
            }
        }
        let p = crate::lyapunov::lyap(az0.as_ref(), qz0.as_ref())?;
        let z = |r: usize, c: usize| Mat::<f64>::zeros(r, c);
        Ok(Self {
            n,
            nx,
            p,
            az0,
            qz0,
            aux: mid.clone(),
            mid,
            taylor: TaylorExp::new(n, nx),
            ah: vec![0.0; n * n],
            ah_exp: vec![0; n],
            ah_inc: vec![0; n],
            ah_warm: false,
            phi: z(n, n),
            syl: Sylvester::new(nx, nz),
            syl_aux: Sylvester::new(nx, nz),
            syl_base: SylBase {
                av: z(nx, nx),
                c: None,
                rescaled: 0,
            },
            aux_base: SylBase {
                av: z(nx, nx),
                c: None,
                rescaled: 0,
            },
            lyap: Lyapunov::new(nx),
            lyap_av: z(nx, nx),
            lyap_ready: false,
            xinf: z(nx, nz),
            yinf: z(nx, nx),
            xprev: z(nx, nz),
            yprev: z(nx, nx),
            prev: None,
            dx: z(nx, nz),
            dy: z(nx, nx),
            zx: z(nx, nz),
            zy: z(nx, nx),
            ox: z(nx, nz),
            oy: z(nx, nx),
            ex: z(nx, nz),
            ey: z(nx, nx),
            gp: z(nx, nz),
            cvv: z(nx, nx),
            m: z(nx, nz),
            pd: z(nx, nx),
            res: z(nz, nz),
            current: z(n, n),
            next: z(n, n),
            time_invariant: system.is_time_invariant(),
            cached_h: None,
        })
    }

    /// The stationary covariance `P` of the input block (the `K_zz` every step expects).
    pub fn input_covariance(&self) -> MatRef<'_, f64> {
        self.p.as_ref()
    }

    /// The number of structure states (the split).
    pub fn split(&self) -> usize {
        self.nx
    }

    /// Forgets the cached step and the previous midpoint. Never required for correctness
    /// (the cache is checked against the system passed to each step, the previous midpoint
    /// against the system and the step's start time).
    pub fn reset(&mut self) {
        self.cached_h = None;
        self.prev = None;
        self.forget_warm_start();
    }

    /// Drops what only speeds up a step that continues the previous one (the balancing's warm
    /// start, the kept Sylvester bases), so that a step that does not continue computes
    /// exactly what a fresh stepper would.
    fn forget_warm_start(&mut self) {
        self.ah_warm = false;
        self.syl_base.c = None;
        self.aux_base.c = None;
    }

    /// Checks that the loaded `K₀` has the input block `P`.
    fn check_input_block(&self) -> Result<()> {
        let (nx, nz) = (self.nx, self.n - self.nx);
        let scale = max_abs(self.p.as_ref());
        for j in 0..nz {
            for i in 0..nz {
                let d = (self.current[(nx + i, nx + j)] - self.p[(i, j)]).abs();
                if d.is_nan() || d > STRUCTURE_TOL * scale {
                    return Err(Error::InvalidModel {
                        what: "the input block K_zz of the covariance is not the input's stationary covariance P",
                        hint: "start from K(0) with K_zz = P (CascadeExponential::input_covariance, or the model's stationary initial covariance); a non-stationary input needs Exponential or CrankNicolson",
                    });
                }
            }
        }
        Ok(())
    }

    /// Evaluates the system at the midpoint and computes `Φ`, `K_∞(t_m)` (or reuses them for
    /// a time-invariant system and the same `h`). Returns whether they were reused.
    fn prepare<S: LinearSystem + ?Sized>(&mut self, system: &S, t: f64, h: f64) -> Result<bool> {
        let tm = t + 0.5 * h;
        if system.is_time_invariant() != self.time_invariant {
            self.time_invariant = system.is_time_invariant();
            self.cached_h = None;
        }
        let cached = self.time_invariant
            && self.cached_h == Some(h)
            && !self.mid.evaluate_if_changed(system, tm)?;
        if cached {
            return Ok(true);
        }
        self.cached_h = None;
        self.mid.evaluate(system, tm)?;
        let n = self.n;
        check_cascade(&self.mid, self.nx)?;
        let c = check_stationary(
            &self.mid,
            self.nx,
            &self.p,
            &self.az0,
            &self.qz0,
            &mut self.res,
        )?;
        // Φ = D e^{D⁻¹ A h D} D⁻¹ with the balancing D = diag(2^{e_i}) (exact): a mechanical
        // A has entries like k/m ≫ its eigenvalues, and balancing saves most squarings.
        for j in 0..n {
            for i in 0..n {
                self.ah[i + n * j] = self.mid.a[(i, j)] * h;
            }
        }
        // Warm start: consecutive steps' generators differ little, so the previous step's
        // balancing (exact powers of two) is applied first and refined, which takes one or
        // two sweeps instead of many.
        if self.ah_warm {
            for j in 0..n {
                for i in 0..n {
                    let e = self.ah_exp[j] - self.ah_exp[i];
                    if e != 0 {
                        self.ah[i + n * j] = crate::linalg::balance::ldexp(self.ah[i + n * j], e);
                    }
                }
            }
        } else {
            self.ah_exp.fill(0);
        }
        crate::linalg::balance::balance(&mut self.ah, n, &mut self.ah_inc);
        for (e, &d) in self.ah_exp.iter_mut().zip(&self.ah_inc) {
            *e += d;
        }
        self.ah_warm = true;
        self.taylor.exp(
            MatRef::from_column_major_slice(&self.ah, n, n),
            self.phi.as_mut(),
        )?;
        for j in 0..n {
            for i in 0..n {
                let e = self.ah_exp[i] - self.ah_exp[j];
                if e != 0 {
                    self.phi[(i, j)] = crate::linalg::balance::ldexp(self.phi[(i, j)], e);
                }
            }
        }
        let nx = self.nx;
        solves!(self).stationary(
            &mut self.syl,
            &mut self.syl_base,
            c,
            &self.mid,
            nx,
            &self.p,
            &mut self.xinf,
            &mut self.yinf,
        )?;
        self.cached_h = if self.time_invariant { Some(h) } else { None };
        Ok(false)
    }
}

impl<S: LinearSystem + ?Sized> CovarianceSolver<S> for CascadeExponential {
    fn step(&mut self, system: &S, t: f64, h: f64, k: MatMut<'_, f64>) -> Result<()> {
        let prev = self.prev.take();
        check_system(system, self.n, self.mid.noise_dim())?;
        check_step_args_with(
            self.n,
            t,
            h,
            k.as_ref(),
            &mut self.current,
            POSITIVITY_SLACK,
        )?;
        self.check_input_block()?;
        let id = system_id(system);
        let continues =
            matches!(prev, Some((_, end, pid)) if pid == id && crate::time::same_time(end, t, h));
        if !continues {
            self.forget_warm_start();
        }
        self.prepare(system, t, h)?;
        let (n, nx, nz) = (self.n, self.nx, self.n - self.nx);
        let tm = t + 0.5 * h;
        // K̇_∞: zero for a time-invariant system; else the difference quotient against the
        // previous midpoint (same system, this step starts where it ended) or the step start.
        let varying = !self.time_invariant;
        if varying {
            let dt = match prev {
                Some((tp, end, pid)) if pid == id && crate::time::same_time(end, t, h) => tm - tp,
                _ => {
                    self.aux.evaluate(system, t)?;
                    check_cascade(&self.aux, nx)?;
                    let c = check_stationary(
                        &self.aux,
                        nx,
                        &self.p,
                        &self.az0,
                        &self.qz0,
                        &mut self.res,
                    )?;
                    solves!(self).stationary(
                        &mut self.syl_aux,
                        &mut self.aux_base,
                        c,
                        &self.aux,
                        nx,
                        &self.p,
                        &mut self.xprev,
                        &mut self.yprev,
                    )?;
                    0.5 * h
                }
            };
            for j in 0..nz {
                for i in 0..nx {
                    self.dx[(i, j)] = (self.xinf[(i, j)] - self.xprev[(i, j)]) / dt;
                }
            }
            for j in 0..nx {
                for i in 0..nx {
                    self.dy[(i, j)] = (self.yinf[(i, j)] - self.yprev[(i, j)]) / dt;
                }
            }
            // Z: L[Z] = Φ K̇ Φᵀ − K̇, i.e. L[Z] + (K̇ − Φ K̇ Φᵀ) = 0 (zero input block).
            congruence(
                self.phi.as_ref(),
                nx,
                self.dx.as_ref(),
                self.dy.as_ref(),
                &mut self.m,
                &mut self.pd,
                &mut self.ox,
                &mut self.oy,
            );
            for j in 0..nz {
                for i in 0..nx {
                    self.ex[(i, j)] = self.dx[(i, j)] - self.ox[(i, j)];
                }
            }
            for j in 0..nx {
                for i in 0..nx {
                    self.ey[(i, j)] = self.dy[(i, j)] - self.oy[(i, j)];
                }
            }
            solves!(self).solve(
                &mut self.syl,
                self.mid.a.as_ref(),
                nx,
                self.ex.as_ref(),
                self.ey.as_ref(),
                &mut self.zx,
                &mut self.zy,
            )?;
        }
        // D₀ = K₀ − K_∞(t_m) + (h/2) K̇_∞ (vz, vv blocks).
        let half = if varying { 0.5 * h } else { 0.0 };
        for j in 0..nz {
            for i in 0..nx {
                let mut d = self.current[(i, nx + j)] - self.xinf[(i, j)];
                if varying {
                    d += half * self.dx[(i, j)];
                }
                self.ex[(i, j)] = d;
            }
        }
        for j in 0..nx {
            for i in 0..nx {
                let mut d = self.current[(i, j)] - self.yinf[(i, j)];
                if varying {
                    d += half * self.dy[(i, j)];
                }
                self.ey[(i, j)] = d;
            }
        }
        congruence(
            self.phi.as_ref(),
            nx,
            self.ex.as_ref(),
            self.ey.as_ref(),
            &mut self.m,
            &mut self.pd,
            &mut self.ox,
            &mut self.oy,
        );
        // K₁ = K_∞(t_m) + (h/2) K̇_∞ + Φ D₀ Φᵀ − Z.
        for j in 0..nz {
            for i in 0..nx {
                let mut v = self.xinf[(i, j)] + self.ox[(i, j)];
                if varying {
                    v += half * self.dx[(i, j)] - self.zx[(i, j)];
                }
                self.next[(i, nx + j)] = v;
                self.next[(nx + j, i)] = v;
            }
        }
        for j in 0..nx {
            for i in 0..nx {
                let mut v = self.yinf[(i, j)] + self.oy[(i, j)];
                if varying {
                    v += half * self.dy[(i, j)] - self.zy[(i, j)];
                }
                self.next[(i, j)] = v;
            }
        }
        symmetrize(self.next.as_mut().submatrix_mut(0, 0, nx, nx));
        for j in 0..nz {
            for i in 0..nz {
                self.next[(nx + i, nx + j)] = self.p[(i, j)];
            }
        }
        let _ = n;
        super::guard::check_output_with("cascade exponential", t, h, &self.next, POSITIVITY_SLACK)?;
        if let Some((row, col, value)) = super::kernels::store_checked(k, &self.next) {
            return Err(Error::NonFinite {
                what: "covariance K after a cascade step",
                row,
                col,
                value,
            });
        }
        if varying {
            std::mem::swap(&mut self.xprev, &mut self.xinf);
            std::mem::swap(&mut self.yprev, &mut self.yinf);
            self.prev = Some((tm, t + h, id));
        }
        Ok(())
    }
}

impl Stepper for CascadeExponential {
    fn name(&self) -> &'static str {
        "cascade exponential"
    }

    fn order(&self) -> u32 {
        2
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::excitation::{DelayOptions, IrregularityLevel, OreB176, SinusoidalSpeed};
    use crate::vehicles::HalfCar;

    /// A profile at variable speed (`A_z = v(t) 𝔽`, the structure unchanged) is stepped with
    /// the kept Schur form rescaled, not a new decomposition, after the first step; a
    /// non-continuing step starts afresh.
    #[test]
    fn variable_speed_steps_rescale_the_kept_factorization() {
        let m = HalfCar::sedan()
            .on_road(
                &OreB176::paper(IrregularityLevel::Low),
                SinusoidalSpeed::new(25.0, 0.3, 4.0).unwrap(),
                DelayOptions::new().tolerance(1e-4),
            )
            .unwrap();
        let nx = 2 * m.structure().coordinate_count();
        let mut s = CascadeExponential::new(&m, nx).unwrap();
        let mut k = m.initial_covariance().unwrap();
        for i in 0..10 {
            s.step(&m, 0.05 * i as f64, 0.05, k.as_mut()).unwrap();
        }
        assert_eq!(
            s.syl_base.rescaled, 9,
            "every step after the first rescales"
        );
        assert!(s.syl_base.c.is_some() && s.ah_warm);
        s.reset();
        assert!(s.syl_base.c.is_none() && !s.ah_warm);
    }
}
