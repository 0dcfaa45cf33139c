//! The continuous Lyapunov equation $$ A X + X A^\mathsf T + Q = 0 $$ ([`Lyapunov`],
//! [`lyap`]): the direct path for small `n` and Bartels–Stewart above.

use super::balanced::Exponents;
use super::direct::Direct;
use super::triangular::{block_starts, lyapunov_tri};
use super::{
    DIRECT_AUTO_MAX, DIRECT_MAX, DIRECT_PIVOT_TRIGGER, balance_normalize, check_pairs, diagnose,
    frobenius,
};
use crate::check;
use crate::error::{Error, Result};
use crate::linalg::RealSchur;
use crate::linalg::balance::ldexp;
use crate::linalg::small::{Op, load_checked, matmul, max_abs, store_checked};
use faer::{Mat, MatMut, MatRef};

/// How [`Lyapunov`] solves its equation.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum LyapunovMethod {
    /// Direct for `n ≤` [`DIRECT_AUTO_MAX`], Bartels–Stewart above.
    #[default]
    Auto,
    /// Dense LU on the `n(n+1)/2` symmetric unknowns (`n ≤` [`DIRECT_MAX`]).
    Direct,
    /// Bartels–Stewart on the real Schur form.
    BartelsStewart,
}

/// Bartels–Stewart workspace for one `n×n` Lyapunov operator.
#[derive(Clone, Debug)]
struct LyapSchur {
    schur: RealSchur,
    blocks: Vec<usize>,
    nb: usize,
    smin: f64,
    /// Balancing exponents: `A = 2^α D Â D⁻¹`, `D = diag(2^{e_i})`.
    e: Vec<i32>,
    /// The normalizing exponent `α`.
    alpha: i32,
    /// Whether the balancing changed `A` (some `e_i ≠ 0`).
    balanced: bool,
    /// The balanced, normalized `Â` (for [`Lyapunov::solve_with_info`]).
    a_hat: Vec<f64>,
}

#[derive(Clone, Debug)]
enum Path {
    Direct(Box<Direct>),
    Schur(Box<LyapSchur>),
}

const WHAT_LYAP: &str = "Lyapunov equation A X + X Aᵀ + C = 0";

/// Solver for `A X + X Aᵀ + C = 0` with a factored `A`, reusable for many known terms `C` and
/// many matrices `A` of one dimension.
///
/// [`Lyapunov::factor`] prepares `A` (a real Schur decomposition, or for small `n` the LU
/// factors of the direct system), [`Lyapunov::solve`] solves for one `C`. For a symmetric `C`
/// (bitwise `C = Cᵀ`) the returned `X` is exactly symmetric. All workspace is allocated by
/// [`Lyapunov::new`]; `factor` and `solve` allocate nothing.
///
/// ```
/// use randvib::faer::{Mat, mat};
/// use randvib::lyapunov::Lyapunov;
///
/// // Stationary covariance of x' = -x + w with unit white noise: -2 X + 1 = 0.
/// let a = mat![[-1.0]];
/// let mut lyap = Lyapunov::new(1);
/// lyap.factor(a.as_ref())?;
/// let mut x = Mat::zeros(1, 1);
/// lyap.solve(mat![[1.0]].as_ref(), x.as_mut())?;
/// assert_eq!(x[(0, 0)], 0.5);
/// # Ok::<(), randvib::Error>(())
/// ```
#[derive(Clone, Debug)]
pub struct Lyapunov {
    n: usize,
    path: Path,
    factored: bool,
    norm_a: f64,
    /// Direct path: a small Schur workspace for the singularity diagnosis.
    diag: Option<RealSchur>,
    /// Direct path: balancing exponents of the diagnosis.
    ex: Vec<i32>,
    w1: Vec<f64>,
    w2: Vec<f64>,
}

impl Lyapunov {
    /// Workspace for `n×n` equations, choosing the method by size ([`LyapunovMethod::Auto`]).
    pub fn new(n: usize) -> Self {
        Self::build(n, n <= DIRECT_AUTO_MAX)
    }

    /// Workspace for `n×n` equations with an explicit method.
    ///
    /// # Errors
    /// [`Error::OutOfRange`] if [`LyapunovMethod::Direct`] is requested for `n >`
    /// [`DIRECT_MAX`].
    pub fn with_method(n: usize, method: LyapunovMethod) -> Result<Self> {
        match method {
            LyapunovMethod::Auto => Ok(Self::new(n)),
            LyapunovMethod::BartelsStewart => Ok(Self::build(n, false)),
            LyapunovMethod::Direct => {
                if n > DIRECT_MAX {
                    return Err(Error::OutOfRange {
                        what: "dimension for the direct Lyapunov method",
                        value: n as f64,
                        min: 0.0,
                        max: DIRECT_MAX as f64,
                    });
                }
                Ok(Self::build(n, true))
            }
        }
    }

    fn build(n: usize, direct: bool) -> Self {
        let path = if direct {
            Path::Direct(Box::new(Direct::new(n)))
        } else {
            Path::Schur(Box::new(LyapSchur {
                schur: RealSchur::new(n),
                blocks: vec![0; n + 1],
                nb: 0,
                smin: 0.0,
                e: vec![0; n],
                alpha: 0,
                balanced: false,
                a_hat: vec![0.0; n * n],
            }))
        };
        Self {
            n,
            ex: vec![0; n],
            diag: direct.then(|| RealSchur::new(n)),
            path,
            factored: false,
            norm_a: 0.0,
            w1: vec![0.0; n * n],
            w2: vec![0.0; n * n],
        }
    }

    /// The dimension `n`.
    pub fn dim(&self) -> usize {
        self.n
    }

    /// The method in use ([`LyapunovMethod::Direct`] or [`LyapunovMethod::BartelsStewart`]).
    pub fn method(&self) -> LyapunovMethod {
        match self.path {
            Path::Direct(_) => LyapunovMethod::Direct,
            Path::Schur(_) => LyapunovMethod::BartelsStewart,
        }
    }

    /// Prepares `A` for [`Lyapunov::solve`].
    ///
    /// # Errors
    /// [`Error::DimensionMismatch`] if `a` is not `n×n`; [`Error::NonFinite`] for a NaN or
    /// infinite entry; [`Error::NoConvergence`] if the Schur iteration fails;
    /// [`Error::SingularEquation`] if two eigenvalues of `A` sum to (nearly) zero. After an
    /// error the solver holds no factorization until the next successful `factor`.
    pub fn factor(&mut self, a: MatRef<'_, f64>) -> Result<()> {
        self.factored = false;
        let n = self.n;
        check::shape("A of the Lyapunov equation", a, n, n)?;
        match &mut self.path {
            Path::Direct(d) => {
                load_checked("A of the Lyapunov equation", a, 1.0, d.a_mut())?;
                let info = d.factor();
                if info.pivot_below(DIRECT_PIVOT_TRIGGER) {
                    let a = MatRef::from_column_major_slice(d.a(), n, n);
                    let force = info.min_pivot == 0.0;
                    diagnose(WHAT_LYAP, self.diag.as_mut(), &mut self.ex, a, force)?;
                }
            }
            Path::Schur(s) => {
                // Balance and normalize (exact), then decompose Â = 2^{−α} D⁻¹ A D.
                s.schur.load_named("A of the Lyapunov equation", a)?;
                (s.balanced, s.alpha) = balance_normalize(s.schur.t_mut(), n, &mut s.e);
                s.a_hat.copy_from_slice(s.schur.t_slice());
                s.schur.compute_loaded(true)?;
                self.norm_a = frobenius(s.schur.t_slice());
                let (wr, wi) = (s.schur.wr_slice(), s.schur.wi_slice());
                let norms = 2.0 * self.norm_a;
                check_pairs(WHAT_LYAP, (wr, wi), (wr, wi), norms, false, s.alpha)?;
                s.nb = block_starts(s.schur.t_slice(), n, &mut s.blocks);
                s.smin = (f64::EPSILON * max_abs(s.schur.t_slice())).max(f64::MIN_POSITIVE);
            }
        }
        self.factored = true;
        Ok(())
    }

    /// Solves `A X + X Aᵀ + C = 0` for the factored `A`, writing `X` into `x` (the module's
    /// sign convention; SciPy's `solve_continuous_lyapunov(a, q)` is `solve(−q)`).
    ///
    /// # Errors
    /// [`Error::DimensionMismatch`] if `c` or `x` is not `n×n`; [`Error::NonFinite`] if `c`
    /// has a NaN or infinite entry or the solution overflows; [`Error::InvalidModel`] if no
    /// successful [`Lyapunov::factor`] preceded; [`Error::SingularEquation`] (direct method
    /// only) if a non-symmetric `C` meets a singular skew-symmetric part of the operator.
    pub fn solve(&mut self, c: MatRef<'_, f64>, x: MatMut<'_, f64>) -> Result<()> {
        self.solve_signed(c, -1.0, x)
    }

    /// [`Lyapunov::solve`] plus conditioning information ([`LyapunovInfo`]): the condition
    /// estimate, whether balancing applied, the residual and error estimate in balanced
    /// coordinates, and a reliability flag.
    ///
    /// Costs about three more solves and a few matrix products, and allocates `O(n²)`
    /// workspace (unlike [`Lyapunov::solve`]): meant for a stationary solve, not for every
    /// step of a stepper.
    ///
    /// ```
    /// use randvib::faer::{Mat, mat};
    /// use randvib::lyapunov::{Lyapunov, LyapunovMethod};
    ///
    /// // Badly scaled but well conditioned after balancing.
    /// let a = mat![[-0.5, 1e-9], [-3e7, -0.5]];
    /// let mut lyap = Lyapunov::with_method(2, LyapunovMethod::BartelsStewart)?;
    /// lyap.factor(a.as_ref())?;
    /// let mut x = Mat::zeros(2, 2);
    /// let info = lyap.solve_with_info(mat![[1.0, 1.0], [1.0, 1.0]].as_ref(), x.as_mut())?;
    /// assert!(info.balanced && info.reliable);
    /// assert!((x[(1, 1)] / 1.6071428035714295e15 - 1.0).abs() < 1e-12);
    /// # Ok::<(), randvib::Error>(())
    /// ```
    ///
    /// # Errors
    /// As [`Lyapunov::solve`]. An untrustworthy answer is not an error: it is flagged by
    /// [`LyapunovInfo::reliable`].
    pub fn solve_with_info(
        &mut self,
        c: MatRef<'_, f64>,
        mut x: MatMut<'_, f64>,
    ) -> Result<LyapunovInfo> {
        self.solve(c, x.as_mut())?;
        let n = self.n;
        // The balanced, normalized Â with its exponents.
        let (a_hat, e, balanced, alpha) = match &self.path {
            Path::Schur(s) => (s.a_hat.clone(), s.e.clone(), s.balanced, s.alpha),
            Path::Direct(d) => {
                let mut t = d.a().to_vec();
                let mut e = vec![0i32; n];
                let (b, alpha) = balance_normalize(&mut t, n, &mut e);
                (t, e, b, alpha)
            }
        };
        let a_hat = Mat::from_fn(n, n, |i, j| a_hat[i + n * j]);
        let norm_a = 2.0 * frobenius_mat(a_hat.as_ref());
        // o_ij = −e_i − e_j: Ĉ = C 2^{o − E}, Ẑ = X 2^{o − E + α}.
        let off = |i: usize, j: usize| -e[i] - e[j];
        let mut c_hat = Mat::from_fn(n, n, |i, j| c[(i, j)]);
        let mut w = vec![0.0; n * n];
        for j in 0..n {
            for i in 0..n {
                w[i + n * j] = c_hat[(i, j)];
            }
        }
        let ex = Exponents {
            left: &e,
            right: &e,
            sigma: -1,
        };
        let big = ex.scale_known_term(&mut w, n, n).unwrap_or(0);
        for j in 0..n {
            for i in 0..n {
                c_hat[(i, j)] = w[i + n * j];
            }
        }
        let z = Mat::from_fn(n, n, |i, j| ldexp(x[(i, j)], off(i, j) - big + alpha));
        let r = &a_hat * &z + &z * a_hat.transpose() + &c_hat;
        let (nz, nc) = (frobenius_mat(z.as_ref()), frobenius_mat(c_hat.as_ref()));
        let denom = norm_a * nz + nc;
        let residual = if denom > 0.0 {
            frobenius_mat(r.as_ref()) / denom
        } else {
            0.0
        };
        // ‖L̂⁻¹‖ from below: the known term, L̂⁻¹(I) and one power step. A probe Ĉ_p is
        // solved in the user's coordinates as C_p = Ĉ_p 2^{α − o}, giving Ẑ_p = X_p 2^{o}.
        let mut inv = if nc > 0.0 { nz / nc } else { 0.0 };
        let mut probe = Mat::<f64>::identity(n, n);
        let mut xp = Mat::<f64>::zeros(n, n);
        for _ in 0..2 {
            let np = frobenius_mat(probe.as_ref());
            if np == 0.0 || !np.is_finite() {
                break;
            }
            let cp = Mat::from_fn(n, n, |i, j| ldexp(probe[(i, j)] / np, alpha - off(i, j)));
            if self.solve(cp.as_ref(), xp.as_mut()).is_err() {
                inv = f64::INFINITY;
                break;
            }
            probe = Mat::from_fn(n, n, |i, j| ldexp(xp[(i, j)], off(i, j)));
            inv = inv.max(frobenius_mat(probe.as_ref()));
        }
        let condition_estimate = norm_a * inv;
        let error_estimate = condition_estimate * residual.max(f64::EPSILON);
        Ok(LyapunovInfo {
            condition_estimate,
            balanced,
            residual,
            error_estimate,
            reliable: error_estimate <= RELIABLE_ERROR,
        })
    }

    /// Solves `A X + X Aᵀ = R` (the known term on the right, as the θ-method's step equation
    /// is written): [`Lyapunov::solve`] without the sign flip, at the same cost.
    ///
    /// # Errors
    /// As [`Lyapunov::solve`].
    pub(crate) fn solve_rhs(&mut self, r: MatRef<'_, f64>, x: MatMut<'_, f64>) -> Result<()> {
        self.solve_signed(r, 1.0, x)
    }

    /// Solves `A X + X Aᵀ = sign · c` (`sign` is `±1`; the flip happens in the checked load).
    fn solve_signed(&mut self, c: MatRef<'_, f64>, sign: f64, x: MatMut<'_, f64>) -> Result<()> {
        let n = self.n;
        check::shape("C of the Lyapunov equation", c, n, n)?;
        check::shape("X of the Lyapunov equation", x.as_ref(), n, n)?;
        if !self.factored {
            return Err(Error::InvalidModel {
                what: "Lyapunov::solve was called without a factored matrix",
                hint: "call factor(a) successfully before solve(c, x)",
            });
        }
        load_checked("C of the Lyapunov equation", c, sign, &mut self.w1)?;
        let w1 = &mut self.w1;
        let w2 = &mut self.w2;
        let mut symmetric = true;
        'outer: for j in 0..n {
            for i in 0..j {
                if w1[i + n * j] != w1[j + n * i] {
                    symmetric = false;
                    break 'outer;
                }
            }
        }
        match &mut self.path {
            Path::Direct(d) => {
                if symmetric {
                    d.solve_sym(w1, w2);
                } else {
                    if !d.skew_ready() {
                        let info = d.factor_skew();
                        if info.pivot_below(DIRECT_PIVOT_TRIGGER) {
                            let a = MatRef::from_column_major_slice(d.a(), n, n);
                            let force = info.min_pivot == 0.0;
                            if let Err(e) =
                                diagnose(WHAT_LYAP, self.diag.as_mut(), &mut self.ex, a, force)
                            {
                                self.factored = false;
                                return Err(e);
                            }
                        }
                    }
                    // w1 ← symmetric part (upper triangle suffices), skew part kept in w1's
                    // strict lower triangle as −K.
                    split_sym_skew(w1, n);
                    d.solve_sym(w1, w2);
                    // Skew part K(i, j) = −w1(j, i) for i < j: move it to the upper triangle.
                    for j in 0..n {
                        for i in 0..j {
                            w1[i + n * j] = -w1[j + n * i];
                        }
                    }
                    d.add_solve_skew(w1, w2);
                }
                store_checked("solution X of the Lyapunov equation", w2, x)
            }
            Path::Schur(s) => {
                // Ĉ = 2^{−E} D⁻¹ C D⁻¹ (exact); a zero C has the zero solution.
                let ex = Exponents {
                    left: &s.e,
                    right: &s.e,
                    sigma: -1,
                };
                let Some(big) = ex.scale_known_term(w1, n, n) else {
                    let mut x = x;
                    x.fill(0.0);
                    return Ok(());
                };
                let q = s.schur.q_slice();
                let t = s.schur.t_slice();
                // C̃ = Qᵀ C Q
                matmul(w2, n, n, n, q, Op::T, w1, Op::N);
                matmul(w1, n, n, n, w2, Op::N, q, Op::N);
                if symmetric {
                    lyapunov_tri(t, n, &s.blocks, s.nb, w1, 1.0, s.smin);
                } else {
                    // Symmetric part in w1, skew part in w2, solved separately and summed.
                    for j in 0..n {
                        for i in 0..n {
                            w2[i + n * j] = 0.5 * (w1[i + n * j] - w1[j + n * i]);
                        }
                    }
                    for j in 0..n {
                        for i in 0..=j {
                            w1[i + n * j] -= w2[i + n * j];
                        }
                    }
                    lyapunov_tri(t, n, &s.blocks, s.nb, w1, 1.0, s.smin);
                    lyapunov_tri(t, n, &s.blocks, s.nb, w2, -1.0, s.smin);
                    for (a, b) in w1.iter_mut().zip(w2.iter()) {
                        *a += b;
                    }
                }
                // X = Q Y Qᵀ
                matmul(w2, n, n, n, q, Op::N, w1, Op::N);
                matmul(w1, n, n, n, w2, Op::N, q, Op::T);
                if symmetric {
                    for j in 0..n {
                        for i in (j + 1)..n {
                            w1[i + n * j] = w1[j + n * i];
                        }
                    }
                }
                // X = 2^{E−α} D Z D (exact up to over- and underflow; the store checks).
                ex.unscale_solution(w1, n, n, big - s.alpha);
                store_checked("solution X of the Lyapunov equation", w1, x)
            }
        }
    }
}

/// Relative error estimate above which [`LyapunovInfo::reliable`] is `false`.
pub const RELIABLE_ERROR: f64 = 1e-8;

/// Conditioning information returned by [`Lyapunov::solve_with_info`], measured on the
/// balanced, normalized equation `Â Ẑ + Ẑ Âᵀ + Ĉ = 0` (`A = 2^α D Â D⁻¹`, `X = 2^{E−α} D Ẑ D`
/// with powers of two; see the module documentation), so every number here is invariant
/// under diagonal similarity and scaling of the equation.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub struct LyapunovInfo {
    /// Estimate of the relative condition number `κ = ‖L̂‖ ‖L̂⁻¹‖` of the balanced operator
    /// `L̂(Z) = Â Z + Z Âᵀ` (Frobenius norms, `‖L̂‖ ≤ 2‖Â‖_F`). `‖L̂⁻¹‖` is estimated from below
    /// by solves: `L̂⁻¹(I)` (exact for a stable `Â`, whose inverse operator is a positive
    /// map), one power step from it, and the known term itself; typically within a small
    /// factor of the true value. `inf` if a probe solve overflows.
    pub condition_estimate: f64,
    /// Whether balancing changed `A` (some `D_ii ≠ 1`). The Bartels–Stewart path solves the
    /// balanced equation; the direct path solves the original one (partial pivoting on its
    /// Kronecker system copes with the grading), and the information is still measured in
    /// the balanced coordinates.
    pub balanced: bool,
    /// Relative residual `‖Â Ẑ + Ẑ Âᵀ + Ĉ‖_F / (2‖Â‖_F ‖Ẑ‖_F + ‖Ĉ‖_F)` of the returned `X`,
    /// in the balanced coordinates (where it is meaningful: in the original coordinates a
    /// badly scaled equation can show a round-off residual with a wrong `X`).
    pub residual: f64,
    /// `condition_estimate · max(residual, ε)`: an estimate of the relative error of `Ẑ`
    /// (the solution in the balanced coordinates).
    pub error_estimate: f64,
    /// `false` when `error_estimate >` [`RELIABLE_ERROR`]: fewer than about eight digits of
    /// the solution can be trusted.
    pub reliable: bool,
}

/// Upper triangle of `w` ← symmetric part `(C + Cᵀ)/2`; strict lower triangle ← `−K` with
/// `K = (C − Cᵀ)/2` the skew part (so `K(i, j) = −w(j, i)` for `i < j`).
fn split_sym_skew(w: &mut [f64], n: usize) {
    for j in 0..n {
        for i in 0..j {
            let u = w[i + n * j];
            let l = w[j + n * i];
            w[i + n * j] = 0.5 * (u + l);
            w[j + n * i] = -0.5 * (u - l);
        }
    }
}

/// Solves the stationary Lyapunov equation `A X + X Aᵀ + Q = 0` (allocating convenience
/// around [`Lyapunov`]). For a symmetric `Q` the result is exactly symmetric; for a stable `A`
/// and positive semidefinite `Q` it is the stationary covariance of `x' = A x + w`,
/// `E[w(t) w(s)ᵀ] = Q δ(t − s)`.
///
/// ```
/// use randvib::faer::mat;
/// use randvib::lyapunov::lyap;
///
/// let a = mat![[0.0, 1.0], [-4.0, -0.4]];
/// let q = mat![[0.0, 0.0], [0.0, 1.0]];
/// let x = lyap(a.as_ref(), q.as_ref())?;
/// // Oscillator ω² = 4, 2ζω = 0.4: var(x) = 1/(2·0.4·4), var(v) = 1/(2·0.4).
/// assert!((x[(0, 0)] - 0.3125).abs() < 1e-14 && (x[(1, 1)] - 1.25).abs() < 1e-14);
/// # Ok::<(), randvib::Error>(())
/// ```
///
/// # Errors
/// As [`Lyapunov::factor`] and [`Lyapunov::solve`]; a non-square `a` gives
/// [`Error::DimensionMismatch`].
pub fn lyap(a: MatRef<'_, f64>, q: MatRef<'_, f64>) -> Result<Mat<f64>> {
    let n = a.nrows();
    check::shape("A of the Lyapunov equation", a, n, n)?;
    check::shape("Q of the Lyapunov equation", q, n, n)?;
    let mut solver = Lyapunov::new(n);
    solver.factor(a)?;
    let mut x = Mat::zeros(n, n);
    solver.solve(q, x.as_mut())?;
    Ok(x)
}

/// Frobenius norm of a view (overflow-safe).
fn frobenius_mat(a: MatRef<'_, f64>) -> f64 {
    super::frobenius_of(a)
}
