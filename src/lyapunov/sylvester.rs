//! The Sylvester equation $$ A X + X B + C = 0 $$ ([`Sylvester`], [`sylvester`]) by
//! Bartels–Stewart.

use super::balanced::Exponents;
use super::triangular::{block_starts, sylvester_tri};
use super::{check_pairs, frobenius};
use crate::check;
use crate::error::{Error, Result};
use crate::linalg::RealSchur;
use crate::linalg::balance::{balance, max_exponent, scale_all};
use crate::linalg::small::{Op, load_checked, matmul, max_abs, store_checked};
use faer::{Mat, MatMut, MatRef};

/// Names the equation in [`Error::SingularEquation`]; singularity is a property of the
/// operator `X ↦ A X + X B` alone, and the text is the one the error tests pin.
const WHAT_SYL: &str = "Sylvester equation A X + X B + C = 0";

/// Solver for `A X + X B + C = 0` (`A` `m×m`, `B` `n×n`, `X` and `C` `m×n`) by Bartels–Stewart,
/// reusable for many right-hand sides and many matrices of the same dimensions. All
/// workspace is allocated by [`Sylvester::new`].
///
/// ```
/// use randvib::faer::{Mat, mat};
/// use randvib::lyapunov::Sylvester;
///
/// let a = mat![[1.0, 2.0], [0.0, 3.0]];
/// let b = mat![[5.0]];
/// let c = mat![[-1.0], [-2.0]]; // A X + X B + C = 0
/// let mut syl = Sylvester::new(2, 1);
/// syl.factor(a.as_ref(), b.as_ref())?;
/// let mut x = Mat::zeros(2, 1);
/// syl.solve(c.as_ref(), x.as_mut())?;
/// assert!((x[(1, 0)] - 0.25).abs() < 1e-15 && (x[(0, 0)] - (1.0 - 0.5) / 6.0).abs() < 1e-15);
/// # Ok::<(), randvib::Error>(())
/// ```
#[derive(Clone, Debug)]
pub struct Sylvester {
    m: usize,
    n: usize,
    sa: RealSchur,
    sb: RealSchur,
    ba: Vec<usize>,
    bb: Vec<usize>,
    nba: usize,
    nbb: usize,
    smin: f64,
    /// Balancing exponents of `A` and `B` (`A = 2^α Dₐ Â Dₐ⁻¹`, `B = 2^α D_b B̂ D_b⁻¹`).
    ea: Vec<i32>,
    eb: Vec<i32>,
    /// The common normalizing exponent `α`.
    alpha: i32,
    factored: bool,
    w1: Vec<f64>,
    w2: Vec<f64>,
}

impl Sylvester {
    /// Workspace for `A` `m×m` and `B` `n×n`.
    pub fn new(m: usize, n: usize) -> Self {
        Self {
            m,
            n,
            sa: RealSchur::new(m),
            sb: RealSchur::new(n),
            ba: vec![0; m + 1],
            bb: vec![0; n + 1],
            nba: 0,
            nbb: 0,
            smin: 0.0,
            ea: vec![0; m],
            eb: vec![0; n],
            alpha: 0,
            factored: false,
            w1: vec![0.0; m * n],
            w2: vec![0.0; m * n],
        }
    }

    /// The dimensions `(m, n)` of `X`.
    pub fn dims(&self) -> (usize, usize) {
        (self.m, self.n)
    }

    /// Prepares `A` and `B` (two real Schur decompositions).
    ///
    /// # Errors
    /// [`Error::DimensionMismatch`] for wrong shapes; [`Error::NonFinite`] for a NaN or
    /// infinite entry; [`Error::NoConvergence`] if a Schur iteration fails;
    /// [`Error::SingularEquation`] if an eigenvalue of `A` and one of `B` sum to (nearly) zero.
    pub fn factor(&mut self, a: MatRef<'_, f64>, b: MatRef<'_, f64>) -> Result<()> {
        self.factored = false;
        let (m, n) = (self.m, self.n);
        check::shape("A of the Sylvester equation", a, m, m)?;
        check::shape("B of the Sylvester equation", b, n, n)?;
        self.sa.load_named("A of the Sylvester equation", a)?;
        self.sb.load_named("B of the Sylvester equation", b)?;
        // Balance each matrix (its own D), normalize both by one power of two (exact).
        balance(self.sa.t_mut(), m, &mut self.ea);
        balance(self.sb.t_mut(), n, &mut self.eb);
        let alpha = match (
            max_exponent(self.sa.t_slice()),
            max_exponent(self.sb.t_slice()),
        ) {
            (Some(x), Some(y)) => x.max(y),
            (Some(x), None) | (None, Some(x)) => x,
            (None, None) => 0,
        };
        scale_all(self.sa.t_mut(), -alpha);
        scale_all(self.sb.t_mut(), -alpha);
        self.alpha = alpha;
        let norms = frobenius(self.sa.t_slice()) + frobenius(self.sb.t_slice());
        self.sa.compute_loaded(true)?;
        self.sb.compute_loaded(true)?;
        check_pairs(
            WHAT_SYL,
            (self.sa.wr_slice(), self.sa.wi_slice()),
            (self.sb.wr_slice(), self.sb.wi_slice()),
            norms,
            false,
            alpha,
        )?;
        self.nba = block_starts(self.sa.t_slice(), m, &mut self.ba);
        self.nbb = block_starts(self.sb.t_slice(), n, &mut self.bb);
        let big = max_abs(self.sa.t_slice()).max(max_abs(self.sb.t_slice()));
        self.smin = (f64::EPSILON * big).max(f64::MIN_POSITIVE);
        self.factored = true;
        Ok(())
    }

    /// Solves `A X + X B + C = 0` for the factored `A`, `B`, writing `X` into `x` (the
    /// module's sign convention; SciPy's `solve_sylvester(a, b, q)` is `solve(−q)`).
    ///
    /// # Errors
    /// [`Error::DimensionMismatch`] if `c` or `x` is not `m×n`; [`Error::NonFinite`] if `c`
    /// has a NaN or infinite entry or the solution overflows; [`Error::InvalidModel`] if no
    /// successful [`Sylvester::factor`] preceded.
    pub fn solve(&mut self, c: MatRef<'_, f64>, x: MatMut<'_, f64>) -> Result<()> {
        let (m, n) = (self.m, self.n);
        check::shape("C of the Sylvester equation", c, m, n)?;
        check::shape("X of the Sylvester equation", x.as_ref(), m, n)?;
        if !self.factored {
            return Err(Error::InvalidModel {
                what: "Sylvester::solve was called without factored matrices",
                hint: "call factor(a, b) successfully before solve(c, x)",
            });
        }
        load_checked("C of the Sylvester equation", c, -1.0, &mut self.w1)?;
        // Ĉ = 2^{−E} Dₐ⁻¹ C D_b (exact); a zero C has the zero solution.
        let ex = Exponents {
            left: &self.ea,
            right: &self.eb,
            sigma: 1,
        };
        let Some(big) = ex.scale_known_term(&mut self.w1, m, n) else {
            let mut x = x;
            x.fill(0.0);
            return Ok(());
        };
        let (qa, qb) = (self.sa.q_slice(), self.sb.q_slice());
        // C̃ = −Qₐᵀ C Q_b (the sign flipped in the load)
        matmul(&mut self.w2, m, n, m, qa, Op::T, &self.w1, Op::N);
        matmul(&mut self.w1, m, n, n, &self.w2, Op::N, qb, Op::N);
        sylvester_tri(
            self.sa.t_slice(),
            m,
            &self.ba,
            self.nba,
            self.sb.t_slice(),
            n,
            &self.bb,
            self.nbb,
            &mut self.w1,
            self.smin,
        );
        // X = Qₐ Y Q_bᵀ
        matmul(&mut self.w2, m, n, m, qa, Op::N, &self.w1, Op::N);
        matmul(&mut self.w1, m, n, n, &self.w2, Op::N, qb, Op::T);
        // X = 2^{E−α} Dₐ Z D_b⁻¹.
        ex.unscale_solution(&mut self.w1, m, n, big - self.alpha);
        store_checked("solution X of the Sylvester equation", &self.w1, x)
    }
}

/// Solves `A X + X B + C = 0` (allocating convenience around [`Sylvester`]).
///
/// # Errors
/// As [`Sylvester::factor`] and [`Sylvester::solve`]; non-square `a` or `b` give
/// [`Error::DimensionMismatch`].
pub fn sylvester(a: MatRef<'_, f64>, b: MatRef<'_, f64>, c: MatRef<'_, f64>) -> Result<Mat<f64>> {
    let (m, n) = (a.nrows(), b.nrows());
    check::shape("A of the Sylvester equation", a, m, m)?;
    check::shape("B of the Sylvester equation", b, n, n)?;
    let mut solver = Sylvester::new(m, n);
    solver.factor(a, b)?;
    let mut x = Mat::zeros(m, n);
    solver.solve(c, x.as_mut())?;
    Ok(x)
}
