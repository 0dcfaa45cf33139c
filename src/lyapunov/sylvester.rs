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
    /// The factored `B` kept by [`keep_b_base`](Self::keep_b_base): its normalized Schur
    /// form and eigenvalues (empty until kept).
    tb_base: Vec<f64>,
    wrb_base: Vec<f64>,
    wib_base: Vec<f64>,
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
            tb_base: Vec::with_capacity(n * n),
            wrb_base: Vec::with_capacity(n),
            wib_base: Vec::with_capacity(n),
        }
    }

    /// Keeps the currently factored `B` as the base of [`rescale_b`](Self::rescale_b) (into
    /// workspace reserved by [`new`](Self::new)); requires a successful
    /// [`factor`](Self::factor).
    pub(crate) fn keep_b_base(&mut self) {
        if !self.factored {
            self.tb_base.clear();
            return;
        }
        self.tb_base.clear();
        self.tb_base.extend_from_slice(self.sb.t_slice());
        self.wrb_base.clear();
        self.wrb_base.extend_from_slice(self.sb.wr_slice());
        self.wib_base.clear();
        self.wib_base.extend_from_slice(self.sb.wi_slice());
    }

    /// Re-factors for the same `A` and `B = r B_base` (`B_base` the `B` kept by
    /// [`keep_b_base`](Self::keep_b_base), `r > 0`) without a new Schur decomposition:
    /// `r B = 2^α D_b Q (r T̂) Qᵀ D_b⁻¹`. The separation of the spectra is checked again.
    ///
    /// # Errors
    /// [`Error::InvalidModel`] without a kept base; [`Error::OutOfRange`] for `r` not
    /// positive and finite; [`Error::SingularEquation`] as for [`factor`](Self::factor).
    pub(crate) fn rescale_b(&mut self, r: f64) -> Result<()> {
        self.factored = false;
        if self.tb_base.len() != self.n * self.n {
            return Err(Error::InvalidModel {
                what: "Sylvester::rescale_b was called without a kept base",
                hint: "factor(a, b) and keep_b_base() first",
            });
        }
        if !(r.is_finite() && r > 0.0) {
            return Err(Error::OutOfRange {
                what: "scale r of Sylvester::rescale_b",
                value: r,
                min: f64::MIN_POSITIVE,
                max: f64::MAX,
            });
        }
        self.sb
            .set_scaled(&self.tb_base, &self.wrb_base, &self.wib_base, r);
        let norms = frobenius(self.sa.t_slice()) + frobenius(self.sb.t_slice());
        self.finish_factor(norms)
    }

    /// The last part of a factorization, on the Schur forms in place: the separation of the
    /// spectra (`norms` the Frobenius norms of the normalized `A` and `B`), the pivot floor,
    /// the factored flag.
    fn finish_factor(&mut self, norms: f64) -> Result<()> {
        check_pairs(
            WHAT_SYL,
            (self.sa.wr_slice(), self.sa.wi_slice()),
            (self.sb.wr_slice(), self.sb.wi_slice()),
            norms,
            false,
            self.alpha,
        )?;
        let big = max_abs(self.sa.t_slice()).max(max_abs(self.sb.t_slice()));
        self.smin = (f64::EPSILON * big).max(f64::MIN_POSITIVE);
        self.factored = true;
        Ok(())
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
        self.nba = block_starts(self.sa.t_slice(), m, &mut self.ba);
        self.nbb = block_starts(self.sb.t_slice(), n, &mut self.bb);
        self.finish_factor(norms)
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

#[cfg(test)]
mod tests {
    use super::*;

    /// A rescaled kept factorization solves the equation of the scaled `B` as a fresh one
    /// does, and refuses a missing base or a bad scale.
    #[test]
    fn rescaled_base_matches_a_fresh_factorization() {
        let a = faer::mat![[-1.0, 2.0, 0.0], [0.5, -3.0, 1.0], [0.0, 0.2, -0.7]];
        let b0 = faer::mat![[-2.0, 1.0], [-4.0, -1.5]];
        let c = faer::mat![[1.0, -2.0], [0.3, 0.7], [-1.1, 2.5]];
        let mut kept = Sylvester::new(3, 2);
        assert!(matches!(
            kept.rescale_b(2.0),
            Err(Error::InvalidModel { .. })
        ));
        kept.factor(a.as_ref(), b0.as_ref()).unwrap();
        kept.keep_b_base();
        for r in [0.3, 1.0, 2.7, 11.0] {
            let b = Mat::<f64>::from_fn(2, 2, |i, j| r * b0[(i, j)]);
            let mut fresh = Sylvester::new(3, 2);
            fresh.factor(a.as_ref(), b.as_ref()).unwrap();
            kept.rescale_b(r).unwrap();
            let (mut x1, mut x2) = (Mat::<f64>::zeros(3, 2), Mat::<f64>::zeros(3, 2));
            fresh.solve(c.as_ref(), x1.as_mut()).unwrap();
            kept.solve(c.as_ref(), x2.as_mut()).unwrap();
            // And the residual of the rescaled solution itself.
            let res = &a * &x2 + &x2 * &b + &c;
            for i in 0..3 {
                for j in 0..2 {
                    assert!((x1[(i, j)] - x2[(i, j)]).abs() < 1e-13, "r = {r}");
                    assert!(res[(i, j)].abs() < 1e-13, "r = {r}");
                }
            }
        }
        for r in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            assert!(matches!(kept.rescale_b(r), Err(Error::OutOfRange { .. })));
        }
    }
}
