//! Exact discretization of a linear system over one step (Van Loan).
//!
//! For `y' = A y + B w + f` with `A`, `Q = B W Bᵀ` and `f` held constant over a step `h`,
//!
//! $$ y(t+h) = \Phi\\, y(t) + \Gamma f + \eta, \qquad \eta \sim \mathcal N(0, Q_d), $$
//!
//! $$ \Phi = e^{A h}, \qquad Q_d = \int_0^h e^{A s} Q e^{A^\mathsf T s}\\, ds, \qquad
//!    \Gamma = \int_0^h e^{A s}\\, ds . $$
//!
//! `Φ` and `Q_d` come from one block exponential (Van Loan 1978, "Computing integrals involving
//! the matrix exponential", IEEE TAC 23(3)):
//!
//! $$ \exp\\!\left( \begin{bmatrix} -A & Q \\\\ 0 & A^\mathsf T \end{bmatrix} h \right)
//!    = \begin{bmatrix} F_{11} & F_{12} \\\\ 0 & F_{22} \end{bmatrix}, \qquad
//!    \Phi = F_{22}^\mathsf T, \quad Q_d = \Phi F_{12} . $$
//!
//! The exponential is evaluated by scaling and squaring with Padé approximants of degree
//! 3, 5, 7, 9 or 13, chosen from the exact `d_p = ‖M^p‖₁^{1/p}` of the block matrix with the
//! ℓ safeguard (Al-Mohy & Higham 2009, "A new scaling and squaring algorithm for the matrix
//! exponential", SIAM J. Matrix Anal. Appl. 31(3), Algorithm 5.1), which matters for the
//! strongly non-normal `A h` of mechanical systems. The structure is exploited: every even
//! power of the block matrix has the form `[[P, R], [0, Pᵀ]]`, so a product of two of them
//! needs 3 of the 8 block products, and the Padé solve reduces to one `n × n` LU factorization
//! shared by `Φ` and `Q_d`. The `2^s` squarings are replaced by the equivalent doubling
//!
//! $$ \Phi(2\tau) = \Phi(\tau)^2, \qquad Q_d(2\tau) = Q_d(\tau) + \Phi(\tau) Q_d(\tau) \Phi(\tau)^\mathsf T , $$
//!
//! which never forms the growing block `e^{-A h}` and keeps `Q_d` exactly symmetric (it is
//! symmetrized after every stage). `Q` is rescaled by a power of two (making `‖Q h‖₁ ≈ ‖A h‖₁`)
//! before the degree selection, so the size of the noise intensity does not drive the scaling. `Γ` comes from the Taylor series of
//! `φ₁(X) = Σ Xᵏ/(k+1)!` at a scaled step `‖A τ‖₁ ≤ 1/2` and the doubling
//! `Γ(2τ) = Γ(τ) + e^{Aτ} Γ(τ)`, so singular `A` (free rigid-body modes) is fine.
//!
//! [`Discretization`] keeps all buffers; sizes up to 12 run on loops specialized per size.

#![allow(clippy::needless_range_loop)] // index loops read best in these dense kernels

use crate::error::{Error, Result};
use crate::linalg::balance::{exponent, ldexp};
use crate::linalg::expm::{B3, B5, B7, B9, B13, DEGREES, THETA, lincomb, pow2};
use crate::linalg::small::{Acc, Op, by_size, dim, gemm, lu_factor, lu_solve, norm1};
use faer::MatRef;

/// Number of `n × n` buffers the workspace holds.
const BUFFERS: usize = 24;

/// Workspace and result of an exact discretization for state dimension `n`.
///
/// ```
/// use faer::mat;
/// use randvib::discretize::Discretization;
/// // Scalar y' = -y + w, E[w w] = 2 δ: Φ = e^{-h}, Q_d = 1 − e^{-2h}.
/// let mut d = Discretization::new(1);
/// d.compute(mat![[-1.0]].as_ref(), mat![[2.0]].as_ref(), 0.1)?;
/// assert!((d.phi()[(0, 0)] - (-0.1f64).exp()).abs() < 1e-15);
/// assert!((d.qd()[(0, 0)] - (1.0 - (-0.2f64).exp())).abs() < 1e-15);
/// # Ok::<(), randvib::Error>(())
/// ```
#[derive(Clone, Debug)]
pub struct Discretization {
    n: usize,
    phi: Vec<f64>,
    qd: Vec<f64>,
    gamma: Vec<f64>,
    ws: Vec<f64>,
    perm: Vec<usize>,
    has_gamma: bool,
}

impl Discretization {
    /// A workspace for state dimension `n`; `Φ = I`, `Q_d = 0`, `Γ = 0` until the first
    /// [`compute`](Self::compute).
    pub fn new(n: usize) -> Self {
        let mut phi = vec![0.0; n * n];
        for i in 0..n {
            phi[i + i * n] = 1.0;
        }
        Self {
            n,
            phi,
            qd: vec![0.0; n * n],
            gamma: vec![0.0; n * n],
            ws: vec![0.0; BUFFERS * n * n],
            perm: vec![0; n],
            has_gamma: false,
        }
    }

    /// State dimension.
    pub fn dim(&self) -> usize {
        self.n
    }

    /// Computes `Φ = e^{A h}` and `Q_d = ∫₀ʰ e^{A s} Q e^{Aᵀ s} ds` (exactly symmetric).
    ///
    /// `q` should be symmetric; its symmetric part `(Q + Qᵀ)/2` is used.
    ///
    /// # Errors
    /// [`Error::NonPositive`] if `h` is not finite and positive;
    /// [`Error::DimensionMismatch`] if `a` or `q` is not `n × n`;
    /// [`Error::NonFinite`] for non-finite entries of `a` or `q`, or an overflowing result;
    /// [`Error::Singular`] if the Padé denominator cannot be factored.
    pub fn compute(&mut self, a: MatRef<'_, f64>, q: MatRef<'_, f64>, h: f64) -> Result<()> {
        self.validate(a, q, h)?;
        self.has_gamma = false;
        self.dispatch(a, q, h, false)
    }

    /// As [`compute`](Self::compute), and also `Γ = ∫₀ʰ e^{A s} ds`, the response to a forcing
    /// held constant over the step.
    ///
    /// # Errors
    /// As [`compute`](Self::compute).
    pub fn compute_with_input(
        &mut self,
        a: MatRef<'_, f64>,
        q: MatRef<'_, f64>,
        h: f64,
    ) -> Result<()> {
        self.validate(a, q, h)?;
        self.has_gamma = false;
        self.dispatch(a, q, h, true)?;
        self.has_gamma = true;
        Ok(())
    }

    /// `Φ = e^{A h}` of the last computation.
    pub fn phi(&self) -> MatRef<'_, f64> {
        MatRef::from_column_major_slice(&self.phi, self.n, self.n)
    }

    /// `Q_d` of the last computation (symmetric positive semidefinite up to round-off).
    pub fn qd(&self) -> MatRef<'_, f64> {
        MatRef::from_column_major_slice(&self.qd, self.n, self.n)
    }

    /// `Γ = ∫₀ʰ e^{A s} ds` of the last [`compute_with_input`](Self::compute_with_input)
    /// (zero if only [`compute`](Self::compute) was called since).
    pub fn gamma(&self) -> MatRef<'_, f64> {
        MatRef::from_column_major_slice(&self.gamma, self.n, self.n)
    }

    /// Whether [`gamma`](Self::gamma) holds the result of the last computation.
    pub fn has_gamma(&self) -> bool {
        self.has_gamma
    }

    /// Column-major `Φ`.
    pub(crate) fn phi_slice(&self) -> &[f64] {
        &self.phi
    }

    /// Column-major `Q_d`.
    pub(crate) fn qd_slice(&self) -> &[f64] {
        &self.qd
    }

    /// Column-major `Γ`.
    pub(crate) fn gamma_slice(&self) -> &[f64] {
        &self.gamma
    }

    fn validate(&self, a: MatRef<'_, f64>, q: MatRef<'_, f64>, h: f64) -> Result<()> {
        crate::check::positive("discretization step h", h)?;
        crate::check::shape("drift matrix A", a, self.n, self.n)?;
        crate::check::shape("noise covariance Q", q, self.n, self.n)?;
        crate::check::finite_mat("drift matrix A", a)?;
        crate::check::finite_mat("noise covariance Q", q)?;
        Ok(())
    }

    fn dispatch(&mut self, a: MatRef<'_, f64>, q: MatRef<'_, f64>, h: f64, g: bool) -> Result<()> {
        if self.n == 0 {
            return Ok(());
        }
        by_size!(self.n, N => {
            self.van_loan::<N>(a, q, h)?;
            if g {
                self.gamma_run::<N>(a, h)?;
            }
        });
        Ok(())
    }

    #[inline(always)]
    fn van_loan<const N: usize>(
        &mut self,
        a: MatRef<'_, f64>,
        q: MatRef<'_, f64>,
        h: f64,
    ) -> Result<()> {
        let n = dim::<N>(self.n);
        let nn = n * n;
        let ws = &mut self.ws[..BUFFERS * nn];
        let (x, ws) = ws.split_at_mut(nn);
        let (qt, ws) = ws.split_at_mut(nn);
        let (m2a, ws) = ws.split_at_mut(nn);
        let (m2b, ws) = ws.split_at_mut(nn);
        let (m4a, ws) = ws.split_at_mut(nn);
        let (m4b, ws) = ws.split_at_mut(nn);
        let (m6a, ws) = ws.split_at_mut(nn);
        let (m6b, ws) = ws.split_at_mut(nn);
        let (ta, ws) = ws.split_at_mut(nn);
        let (tb, ws) = ws.split_at_mut(nn);
        let (wa, ws) = ws.split_at_mut(nn);
        let (wb, ws) = ws.split_at_mut(nn);
        let (va, ws) = ws.split_at_mut(nn);
        let (vb, ws) = ws.split_at_mut(nn);
        let (u, ws) = ws.split_at_mut(nn);
        let (u12, ws) = ws.split_at_mut(nn);
        let (den, ws) = ws.split_at_mut(nn);
        let (rhs, _) = ws.split_at_mut(nn);
        let phi = &mut self.phi[..nn];
        let qd = &mut self.qd[..nn];

        // X = A h, Q̃ = c Q h with c a power of two making ‖Q̃‖₁ comparable to ‖X‖₁.
        for j in 0..n {
            for i in 0..n {
                x[i + j * n] = a[(i, j)] * h;
                qt[i + j * n] = 0.5 * (q[(i, j)] + q[(j, i)]) * h;
            }
        }
        let nx = norm1::<N>(n, x);
        let nq = norm1::<N>(n, qt);
        if !nx.is_finite() || !nq.is_finite() {
            return Err(Error::NonFinite {
                what: "norm of A h or Q h in the discretization (overflow)",
                row: 0,
                col: 0,
                value: if nx.is_finite() { nq } else { nx },
            });
        }
        let mut c = 1.0;
        if nq > 0.0 {
            let target = if nx > 0.0 { nx } else { 1.0 };
            let e = (target / nq).log2().round().clamp(-1000.0, 1000.0) as i32;
            c = 2f64.powi(e);
            for v in qt.iter_mut() {
                *v *= c;
            }
        }
        // Powers M², M⁴, M⁶ of M̃ = [[-X, Q̃], [0, Xᵀ]] (even powers are [[P, R], [0, Pᵀ]]).
        // M² = [[X², −X Q̃ + Q̃ Xᵀ], [0, (X²)ᵀ]].
        gemm::<N>(n, m2a, x, Op::N, x, Op::N, Acc::Replace);
        gemm::<N>(n, m2b, x, Op::N, qt, Op::N, Acc::Replace);
        for v in m2b.iter_mut() {
            *v = -*v;
        }
        gemm::<N>(n, m2b, qt, Op::N, x, Op::T, Acc::Add(1.0));
        ev_mul::<N>(n, m4a, m4b, m2a, m2b, m2a, m2b);
        ev_mul::<N>(n, m6a, m6b, m4a, m4b, m2a, m2b);
        // Degree and scaling from d_p = ‖M^p‖₁^{1/p} (Al-Mohy & Higham 2009, Algorithm 5.1,
        // with exact norms), with their ℓ safeguard against overscaling non-normal matrices.
        let norm_m = ev_norm1::<N>(n, x, qt, false);
        let d4 = ev_norm1::<N>(n, m4a, m4b, true).powf(0.25);
        let d6 = ev_norm1::<N>(n, m6a, m6b, true).powf(1.0 / 6.0);
        if !norm_m.is_finite() || !d4.is_finite() || !d6.is_finite() {
            return Err(Error::NonFinite {
                what: "powers of the Van Loan block matrix (overflow: reduce the step h)",
                row: 0,
                col: 0,
                value: f64::INFINITY,
            });
        }
        // |X|, |X|ᵀ and |Q̃| for the ℓ safeguard, in buffers that are free until the Padé step.
        for ((ax, aq), (vx, vq)) in u.iter_mut().zip(u12.iter_mut()).zip(x.iter().zip(&*qt)) {
            *ax = vx.abs();
            *aq = vq.abs();
        }
        for j in 0..n {
            for i in 0..n {
                rhs[j + i * n] = u[i + j * n];
            }
        }
        let abs = AbsPair {
            x: &*u,
            xt: &*rhs,
            q: &*u12,
        };
        let mut powers = PowerNorms::new();
        let mut ell = |m: usize, log2_scale: f64| -> u32 {
            ell_vl::<N>(n, &abs, m, norm_m, log2_scale, &mut powers)
        };
        let eta1 = d4.max(d6);
        let mut s = 0u32;
        let idx;
        if norm_m == 0.0 || (eta1 <= THETA[0] && ell(3, 0.0) == 0) {
            idx = 0;
        } else if eta1 <= THETA[1] && ell(5, 0.0) == 0 {
            idx = 1;
        } else {
            // M⁸ into (ta, tb).
            ev_mul::<N>(n, ta, tb, m4a, m4b, m4a, m4b);
            let d8 = ev_norm1::<N>(n, ta, tb, true).powf(0.125);
            let eta3 = d6.max(d8);
            if eta3 <= THETA[2] && ell(7, 0.0) == 0 {
                idx = 2;
            } else if eta3 <= THETA[3] && ell(9, 0.0) == 0 {
                idx = 3;
            } else {
                // M¹⁰ = M⁴ M⁶ into (wa, wb) (overwritten later).
                ev_mul::<N>(n, wa, wb, m4a, m4b, m6a, m6b);
                let d10 = ev_norm1::<N>(n, wa, wb, true).powf(0.1);
                let eta5 = eta3.min(d8.max(d10));
                s = if eta5 > THETA[4] {
                    (eta5 / THETA[4]).log2().ceil() as u32
                } else {
                    0
                };
                s = s.saturating_add(ell(13, -(s as f64)));
                idx = 4;
            }
        }
        if !norm_m.is_finite() || s > 1100 {
            return Err(Error::NonFinite {
                what: "norm of the Van Loan block matrix (overflow: reduce the step h)",
                row: 0,
                col: 0,
                value: norm_m,
            });
        }
        if s > 0 {
            let f = 1.0 / pow2(s);
            for v in x.iter_mut().chain(qt.iter_mut()) {
                *v *= f;
            }
            let f2 = f * f;
            for v in m2a.iter_mut().chain(m2b.iter_mut()) {
                *v *= f2;
            }
            let f4 = f2 * f2;
            for v in m4a.iter_mut().chain(m4b.iter_mut()) {
                *v *= f4;
            }
            let f6 = f4 * f2;
            for v in m6a.iter_mut().chain(m6b.iter_mut()) {
                *v *= f6;
            }
        }

        match DEGREES[idx] {
            3 => {
                let b = &B3;
                lincomb::<N>(n, wa, &[(b[3], m2a)], b[1]);
                lincomb::<N>(n, wb, &[(b[3], m2b)], 0.0);
                lincomb::<N>(n, va, &[(b[2], m2a)], b[0]);
                lincomb::<N>(n, vb, &[(b[2], m2b)], 0.0);
            }
            5 => {
                let b = &B5;
                lincomb::<N>(n, wa, &[(b[5], m4a), (b[3], m2a)], b[1]);
                lincomb::<N>(n, wb, &[(b[5], m4b), (b[3], m2b)], 0.0);
                lincomb::<N>(n, va, &[(b[4], m4a), (b[2], m2a)], b[0]);
                lincomb::<N>(n, vb, &[(b[4], m4b), (b[2], m2b)], 0.0);
            }
            7 => {
                let b = &B7;
                lincomb::<N>(n, wa, &[(b[7], m6a), (b[5], m4a), (b[3], m2a)], b[1]);
                lincomb::<N>(n, wb, &[(b[7], m6b), (b[5], m4b), (b[3], m2b)], 0.0);
                lincomb::<N>(n, va, &[(b[6], m6a), (b[4], m4a), (b[2], m2a)], b[0]);
                lincomb::<N>(n, vb, &[(b[6], m6b), (b[4], m4b), (b[2], m2b)], 0.0);
            }
            9 => {
                let b = &B9;
                lincomb::<N>(
                    n,
                    wa,
                    &[(b[9], ta), (b[7], m6a), (b[5], m4a), (b[3], m2a)],
                    b[1],
                );
                lincomb::<N>(
                    n,
                    wb,
                    &[(b[9], tb), (b[7], m6b), (b[5], m4b), (b[3], m2b)],
                    0.0,
                );
                lincomb::<N>(
                    n,
                    va,
                    &[(b[8], ta), (b[6], m6a), (b[4], m4a), (b[2], m2a)],
                    b[0],
                );
                lincomb::<N>(
                    n,
                    vb,
                    &[(b[8], tb), (b[6], m6b), (b[4], m4b), (b[2], m2b)],
                    0.0,
                );
            }
            _ => {
                let b = &B13;
                // W = M⁶ (b13 M⁶ + b11 M⁴ + b9 M²) + b7 M⁶ + b5 M⁴ + b3 M² + b1 I.
                lincomb::<N>(n, ta, &[(b[13], m6a), (b[11], m4a), (b[9], m2a)], 0.0);
                lincomb::<N>(n, tb, &[(b[13], m6b), (b[11], m4b), (b[9], m2b)], 0.0);
                ev_mul::<N>(n, wa, wb, m6a, m6b, ta, tb);
                lincomb::<N>(
                    n,
                    ta,
                    &[(1.0, wa), (b[7], m6a), (b[5], m4a), (b[3], m2a)],
                    b[1],
                );
                lincomb::<N>(
                    n,
                    tb,
                    &[(1.0, wb), (b[7], m6b), (b[5], m4b), (b[3], m2b)],
                    0.0,
                );
                wa.copy_from_slice(ta);
                wb.copy_from_slice(tb);
                // V = M⁶ (b12 M⁶ + b10 M⁴ + b8 M²) + b6 M⁶ + b4 M⁴ + b2 M² + b0 I.
                lincomb::<N>(n, ta, &[(b[12], m6a), (b[10], m4a), (b[8], m2a)], 0.0);
                lincomb::<N>(n, tb, &[(b[12], m6b), (b[10], m4b), (b[8], m2b)], 0.0);
                ev_mul::<N>(n, va, vb, m6a, m6b, ta, tb);
                lincomb::<N>(
                    n,
                    ta,
                    &[(1.0, va), (b[6], m6a), (b[4], m4a), (b[2], m2a)],
                    b[0],
                );
                lincomb::<N>(
                    n,
                    tb,
                    &[(1.0, vb), (b[6], m6b), (b[4], m4b), (b[2], m2b)],
                    0.0,
                );
                va.copy_from_slice(ta);
                vb.copy_from_slice(tb);
            }
        }
        // U = M W: U₁₁ = −X W₁ =: −u, U₁₂ = −X W₂ + Q̃ W₁ᵀ.
        gemm::<N>(n, u, x, Op::N, wa, Op::N, Acc::Replace);
        gemm::<N>(n, u12, x, Op::N, wb, Op::N, Acc::Replace);
        for v in u12.iter_mut() {
            *v = -*v;
        }
        gemm::<N>(n, u12, qt, Op::N, wa, Op::T, Acc::Add(1.0));
        // Φ = (V₁ − u)⁻¹ (V₁ + u).
        for k in 0..nn {
            den[k] = va[k] - u[k];
            phi[k] = va[k] + u[k];
        }
        let perm = &mut self.perm[..n];
        lu_factor::<N>(n, den, perm).check(
            "Padé denominator of the Van Loan exponential",
            "the matrix is too ill-conditioned for its Padé approximant; check the input for extreme or non-finite values",
        )?;
        lu_solve::<N>(n, den, perm, phi, n);
        // Q_d = (V₁ − u)⁻¹ [V₂ + U₁₂ − (V₂ − U₁₂) Φᵀ] / c.
        for k in 0..nn {
            rhs[k] = vb[k] + u12[k];
            ta[k] = vb[k] - u12[k];
        }
        gemm::<N>(n, rhs, ta, Op::N, phi, Op::T, Acc::Add(-1.0));
        lu_solve::<N>(n, den, perm, rhs, n);
        let inv_c = 1.0 / c;
        for j in 0..n {
            for i in 0..=j {
                let v = 0.5 * (rhs[i + j * n] + rhs[j + i * n]) * inv_c;
                qd[i + j * n] = v;
                qd[j + i * n] = v;
            }
        }
        // Doubling.
        for _ in 0..s {
            gemm::<N>(n, ta, phi, Op::N, qd, Op::N, Acc::Replace); // Φ Q
            tb.copy_from_slice(qd);
            gemm::<N>(n, tb, ta, Op::N, phi, Op::T, Acc::Add(1.0)); // Q + Φ Q Φᵀ
            for j in 0..n {
                for i in 0..=j {
                    let v = 0.5 * (tb[i + j * n] + tb[j + i * n]);
                    qd[i + j * n] = v;
                    qd[j + i * n] = v;
                }
            }
            gemm::<N>(n, ta, phi, Op::N, phi, Op::N, Acc::Replace);
            phi.copy_from_slice(ta);
        }
        for (k, &v) in phi.iter().chain(qd.iter()).enumerate() {
            if !v.is_finite() {
                let k = k % nn;
                return Err(Error::NonFinite {
                    what: "discretized transition matrix or noise covariance (overflow: reduce the step h)",
                    row: k % n,
                    col: k / n,
                    value: v,
                });
            }
        }
        Ok(())
    }

    #[inline(always)]
    fn gamma_run<const N: usize>(&mut self, a: MatRef<'_, f64>, h: f64) -> Result<()> {
        let n = dim::<N>(self.n);
        let nn = n * n;
        let ws = &mut self.ws[..BUFFERS * nn];
        let (x, ws) = ws.split_at_mut(nn);
        let (g, ws) = ws.split_at_mut(nn);
        let (p, ws) = ws.split_at_mut(nn);
        let (t, _) = ws.split_at_mut(nn);
        let gamma = &mut self.gamma[..nn];
        for j in 0..n {
            for i in 0..n {
                x[i + j * n] = a[(i, j)] * h;
            }
        }
        let nx = norm1::<N>(n, x);
        // Scale so that ‖X‖₁ ≤ 1/2.
        let mut s = 0u32;
        while nx / pow2(s) > 0.5 {
            s += 1;
        }
        let f = 1.0 / pow2(s);
        let tau = h * f;
        for v in x.iter_mut() {
            *v *= f;
        }
        let nu = nx * f;
        // Terms k = 0..=kmax of φ₁(X) = Σ Xᵏ/(k+1)!; truncation ≤ ν^{kmax+1}/(kmax+2)! ≤ 1e-17.
        let mut kmax = 0usize;
        let mut term = 1.0f64; // ν^{k+1}/(k+2)! for k = kmax
        loop {
            term *= nu / (kmax as f64 + 2.0);
            if term <= 1e-17 || kmax >= 30 {
                break;
            }
            kmax += 1;
        }
        // Horner: G = I/(kmax+1)!, then G ← X G + I/(k+1)!.
        let mut fact = 1.0f64;
        for k in 1..=(kmax + 1) {
            fact *= k as f64;
        }
        lincomb::<N>(n, g, &[], 1.0 / fact);
        for k in (0..kmax).rev() {
            fact /= (k + 2) as f64;
            gemm::<N>(n, t, x, Op::N, g, Op::N, Acc::Replace);
            lincomb::<N>(n, g, &[(1.0, t)], 1.0 / fact);
        }
        // Γ_τ = τ G, Φ_τ = I + X G.
        for k in 0..nn {
            gamma[k] = tau * g[k];
        }
        gemm::<N>(n, p, x, Op::N, g, Op::N, Acc::Replace);
        for i in 0..n {
            p[i + i * n] += 1.0;
        }
        for _ in 0..s {
            g.copy_from_slice(gamma);
            gemm::<N>(n, gamma, p, Op::N, g, Op::N, Acc::Add(1.0));
            gemm::<N>(n, t, p, Op::N, p, Op::N, Acc::Replace);
            p.copy_from_slice(t);
        }
        for (k, &v) in gamma.iter().enumerate() {
            if !v.is_finite() {
                return Err(Error::NonFinite {
                    what: "discretized input matrix Γ (overflow: reduce the step h)",
                    row: k % n,
                    col: k / n,
                    value: v,
                });
            }
        }
        Ok(())
    }
}

/// Product of even-structured blocks: `(P, R)(P', R') = (P P', P R' + R P'ᵀ)`, where
/// `(P, R)` stands for `[[P, R], [0, Pᵀ]]` and `P`, `P'` commute.
#[inline(always)]
fn ev_mul<const N: usize>(
    n: usize,
    oa: &mut [f64],
    ob: &mut [f64],
    pa: &[f64],
    pb: &[f64],
    ra: &[f64],
    rb: &[f64],
) {
    gemm::<N>(n, oa, pa, Op::N, ra, Op::N, Acc::Replace);
    gemm::<N>(n, ob, pa, Op::N, rb, Op::N, Acc::Replace);
    gemm::<N>(n, ob, pb, Op::N, ra, Op::T, Acc::Add(1.0));
}

/// 1-norm of `[[±P, R], [0, Pᵀ]]`: columns of the first block are columns of `P`, those of
/// the second block are columns of `R` plus rows of `P`. (`even` only documents the caller's
/// intent; the sign of the first block does not change the norm.)
#[inline(always)]
fn ev_norm1<const N: usize>(n: usize, p: &[f64], r: &[f64], even: bool) -> f64 {
    let _ = even;
    let n = dim::<N>(n);
    let mut best = norm1::<N>(n, p);
    for j in 0..n {
        let mut s = 0.0;
        for i in 0..n {
            s += r[i + j * n].abs() + p[j + i * n].abs();
        }
        if s > best || s.is_nan() {
            best = s;
        }
    }
    best
}

/// `|X|`, `|X|ᵀ` and `|Q̃|` (column-major, entrywise absolute values) of the Van Loan pair, for
/// the ℓ safeguard.
struct AbsPair<'a> {
    x: &'a [f64],
    xt: &'a [f64],
    q: &'a [f64],
}

/// The norms `‖1ᵀ |M|^p‖₁`, `p = 1, 2, …`, behind the ℓ safeguard of one block matrix.
struct PowerNorms {
    /// The current row vector `[v1 | v2]`, scaled by a power of two to a largest entry in
    /// `[1, 2)` (exact).
    v: [f64; 2 * 64],
    /// `Σ_{k ≤ p} e_k`, the exponents of those scalings, and `‖1ᵀ |M|^p‖₁ / 2^{Σ_{k<p} e_k}`
    /// (the largest entry of the unscaled product), for `p = 1 … done`.
    exps: [i32; 28],
    tops: [f64; 28],
    done: usize,
    /// The power at which the vector vanished or overflowed (the safeguard is then skipped).
    failed: bool,
}

impl PowerNorms {
    fn new() -> Self {
        Self {
            v: [1.0; 2 * 64],
            exps: [0; 28],
            tops: [0.0; 28],
            done: 0,
            failed: false,
        }
    }

    /// `log₂ ‖1ᵀ |M|^p‖₁`, extending the power sequence as far as needed (`p ≤ 27`); `None`
    /// if it vanished or overflowed on the way. `abs` holds `|X|`, `|X|ᵀ` and `|Q̃|`.
    fn log2_norm<const N: usize>(&mut self, n: usize, abs: &AbsPair<'_>, p: usize) -> Option<f64> {
        let n = dim::<N>(n);
        let mut w1 = [0.0f64; 2 * 64];
        let mut wq = [0.0f64; 64];
        while self.done < p && !self.failed {
            // [w1 | w2] = [v1 | v2] |M|: w1 = v1 |X| = Σᵢ v1ᵢ (column i of |X|ᵀ),
            // w2 = v1 |Q̃| + v2 |Xᵀ| = Σᵢ v1ᵢ (column i of |Q̃|, symmetric) + Σⱼ v2ⱼ (column j of
            // |X|): every product an axpy over a contiguous column (vectorizable, no reduction
            // chain), each sum accumulated in the order of the dot products it replaces.
            let (v1, v2) = self.v[..2 * n].split_at(n);
            let (o1, o2) = w1[..2 * n].split_at_mut(n);
            let oq = &mut wq[..n];
            o1.fill(0.0);
            o2.fill(0.0);
            oq.fill(0.0);
            let columns = abs.xt.chunks_exact(n).zip(abs.q.chunks_exact(n));
            for (((&s1, &s2), (cxt, cq)), cx) in v1
                .iter()
                .zip(v2.iter())
                .zip(columns)
                .zip(abs.x.chunks_exact(n))
            {
                for (o, c) in o1.iter_mut().zip(cxt) {
                    *o += s1 * c;
                }
                for (o, c) in oq.iter_mut().zip(cq) {
                    *o += s1 * c;
                }
                for (o, c) in o2.iter_mut().zip(cx) {
                    *o += s2 * c;
                }
            }
            for (o, q) in o2.iter_mut().zip(oq.iter()) {
                *o += q;
            }
            let big = w1[..2 * n].iter().fold(0.0f64, |acc, &v| acc.max(v));
            if big == 0.0 || !big.is_finite() {
                self.failed = true;
                break;
            }
            let previous = if self.done == 0 {
                0
            } else {
                self.exps[self.done - 1]
            };
            // ⌊log₂ big⌋ from the exponent field (`big` is finite and positive).
            let e = exponent(big).unwrap_or(0);
            self.exps[self.done] = previous + e;
            self.tops[self.done] = big;
            if (-1022..=1022).contains(&e) {
                let f = ldexp(1.0, -e);
                for (v, w) in self.v[..2 * n].iter_mut().zip(&w1[..2 * n]) {
                    *v = w * f;
                }
            } else {
                for (v, w) in self.v[..2 * n].iter_mut().zip(&w1[..2 * n]) {
                    *v = ldexp(*w, -e);
                }
            }
            self.done += 1;
        }
        if self.done >= p {
            let below = if p >= 2 { self.exps[p - 2] } else { 0 };
            Some(below as f64 + self.tops[p - 1].log2())
        } else {
            None
        }
    }
}

/// The ℓ safeguard of Al-Mohy & Higham (2009, eq. 5.5) for the block matrix
/// `M = [[−X, Q̃], [0, Xᵀ]]` scaled by `2^{log2_scale}`: the number of extra squarings that
/// keeps the rounding error of the degree-`m` Padé approximant at the unit roundoff,
/// `max(⌈log₂(α/u) / (2m)⌉, 0)` with `α = |c_{2m+1}| ‖|M|^{2m+1}‖₁ / ‖M‖₁`. The norm of the
/// non-negative power is exact: `1ᵀ |M|^p` by `p` vector–matrix products, shared through
/// `powers` by every degree tried for one matrix (the sequence is extended, never redone).
/// `abs` holds `|X|`, `|X|ᵀ` and `|Q̃|` (entrywise absolute values).
#[allow(clippy::too_many_arguments)]
fn ell_vl<const N: usize>(
    n: usize,
    abs: &AbsPair<'_>,
    m: usize,
    norm_m: f64,
    log2_scale: f64,
    powers: &mut PowerNorms,
) -> u32 {
    let p = 2 * m + 1;
    if n > 64 {
        // Too large for the stack buffers: skip the safeguard (the d_p bound still holds).
        return 0;
    }
    // log₂ of the normalizations: the power is kept at unit size so that it cannot overflow
    // for large ‖M‖ (‖M‖^{27} overflows from ‖M‖ ≈ 2.6e11 on).
    let Some(log2_norm) = powers.log2_norm::<N>(n, abs, p) else {
        return 0;
    };
    if norm_m == 0.0 {
        return 0;
    }
    // 1/|c_{2m+1}| = C(2m, m) (2m+1)!.
    let mut inv_c = 1.0f64;
    for k in 1..=m {
        inv_c *= (m + k) as f64 / k as f64;
    }
    for k in 1..=p {
        inv_c *= k as f64;
    }
    let log2_alpha = log2_norm - norm_m.log2() - inv_c.log2() + 2.0 * m as f64 * log2_scale;
    let value = ((log2_alpha + 53.0) / (2.0 * m as f64)).ceil();
    // Bounded (the caller rejects more than 1100 squarings); `as` saturates a NaN to 0.
    if value > 0.0 {
        value.min(4096.0) as u32
    } else {
        0
    }
}

#[cfg(test)]
mod tests {
    use super::{AbsPair, PowerNorms};

    /// `‖|M|^p‖₁` of `M = [[−X, Q], [0, Xᵀ]]` by dense products of the `2n × 2n` matrix.
    fn dense_norms(n: usize, x: &[f64], q: &[f64], pmax: usize) -> Vec<f64> {
        let m = 2 * n;
        let mut a = vec![0.0; m * m];
        for j in 0..n {
            for i in 0..n {
                a[i + j * m] = x[i + j * n].abs();
                a[(i + n) + (j + n) * m] = x[j + i * n].abs();
                a[i + (j + n) * m] = q[i + j * n].abs();
            }
        }
        let mut power = a.clone();
        let mut norms = Vec::new();
        for _ in 0..pmax {
            let col_sums = (0..m).map(|j| (0..m).map(|i| power[i + j * m]).sum::<f64>());
            norms.push(col_sums.fold(0.0f64, f64::max));
            let mut next = vec![0.0; m * m];
            for j in 0..m {
                for k in 0..m {
                    for i in 0..m {
                        next[i + j * m] += power[i + k * m] * a[k + j * m];
                    }
                }
            }
            power = next;
        }
        norms
    }

    #[test]
    fn power_norms_match_dense_powers_at_every_scale() {
        // A non-normal X (a large coupling above the diagonal) and a symmetric Q, at three
        // magnitudes: unit size, ‖M‖ ≈ 1e12 (the power overflows f64 from p ≈ 26 without the
        // scaling) and ‖M‖ ≈ 1e-12.
        let n = 4;
        let mut x = vec![0.0; n * n];
        let mut q = vec![0.0; n * n];
        for j in 0..n {
            for i in 0..n {
                x[i + j * n] =
                    ((i * 7 + j * 3) % 5) as f64 - 2.0 + if j == i + 1 { 40.0 } else { 0.0 };
                let s = ((i + j) % 3) as f64 + 0.5;
                q[i + j * n] = s;
            }
        }
        for scale in [1.0, 1e12, 1e-12] {
            let xs: Vec<f64> = x.iter().map(|v| v * scale).collect();
            let qs: Vec<f64> = q.iter().map(|v| v * scale).collect();
            let ax: Vec<f64> = xs.iter().map(|v| v.abs()).collect();
            let aq: Vec<f64> = qs.iter().map(|v| v.abs()).collect();
            let mut axt = vec![0.0; n * n];
            for j in 0..n {
                for i in 0..n {
                    axt[j + i * n] = ax[i + j * n];
                }
            }
            let abs = AbsPair {
                x: &ax,
                xt: &axt,
                q: &aq,
            };
            // Reference on the unit-size matrix, scaled: ‖|sM|^p‖ = s^p ‖|M|^p‖.
            let reference = dense_norms(n, &x, &q, 27);
            // The size-generic kernel and the one specialized for n = 4.
            let (mut generic, mut sized) = (PowerNorms::new(), PowerNorms::new());
            for (p, r) in reference.iter().enumerate().map(|(k, r)| (k + 1, r)) {
                let want = r.log2() + p as f64 * scale.log2();
                for got in [
                    generic.log2_norm::<0>(n, &abs, p),
                    sized.log2_norm::<4>(n, &abs, p),
                ] {
                    let got = got.expect("finite powers");
                    assert!(
                        (got - want).abs() <= 1e-12 * want.abs().max(1.0),
                        "scale {scale:e}, p = {p}: {got} against {want}"
                    );
                }
            }
        }
    }
}
