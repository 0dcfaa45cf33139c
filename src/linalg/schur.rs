//! Real Schur decomposition `A = Q T Qᵀ` by Householder reduction to Hessenberg form and the
//! Francis double-shift QR iteration.

use crate::check;
use crate::error::{Error, Result};
use crate::linalg::balance::{max_exponent, scale_all};
use crate::linalg::small::{load_checked, norm2, pythag, simd};
use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::evd::hessenberg::{hessenberg_in_place, hessenberg_in_place_scratch};
use faer::linalg::householder::{
    apply_block_householder_sequence_on_the_right_in_place_scratch,
    apply_block_householder_sequence_on_the_right_in_place_with_conj,
};
use faer::{ColRef, Conj, Mat, MatMut, MatRef, Par};

/// From this dimension on, the Hessenberg reduction and the forming of its orthogonal factor
/// use faer's kernels (fused two-sided updates, blocked reflectors); below, the crate's own
/// loops, whose per-call cost is lower.
const FAER_HESSENBERG_MIN: usize = 24;

/// Exceptional shift every this many iterations without deflation.
const EXCEPTIONAL_EVERY: usize = 10;
/// Weights of the exceptional shift (the classical ad-hoc values).
const EXCEPTIONAL_DIAG: f64 = 0.75;
const EXCEPTIONAL_OFF: f64 = -0.4375;
/// Iteration budget per eigenvalue (times `max(10, n)`).
const ITERATIONS_PER_EIGENVALUE: usize = 30;
/// A matrix whose largest entry lies outside `[2^-SCALE_EXP, 2^SCALE_EXP]` is scaled by a
/// power of two to largest entry in `[1, 2)` before the QR iteration (and `T` and the
/// eigenvalues scaled back): the iteration's deflation test has an absolute floor near
/// `1e−292`, and its shift computations square entries.
const SCALE_EXP: i32 = 330;

/// Real Schur decomposition `A = Q T Qᵀ` of a real square matrix.
///
/// `Q` is orthogonal and `T` is upper quasi-triangular: upper triangular except for 2×2
/// diagonal blocks, one per complex-conjugate eigenvalue pair `α ± iβ`. Each such block is
/// *standardized*: its diagonal entries are equal (`α`) and its off-diagonal entries have
/// opposite signs (`β = √(−t₁₂ t₂₁)`). Real eigenvalues sit on the diagonal of `T`.
///
/// The algorithm is Householder reduction to upper Hessenberg form followed by the Francis
/// implicit double-shift QR iteration with the conservative (Ahues–Tisseur) deflation test,
/// exceptional shifts after 10 and 20 iterations without deflation, and a standardizing
/// rotation for every 2×2 block; `Q` accumulates every transformation. A matrix with
/// entries far from unit size (largest entry beyond `2^{±330}`) is scaled by a power of two
/// first, so the decomposition is backward stable across the whole floating-point range.
///
/// The struct is a workspace for one dimension `n`: [`RealSchur::new`] allocates everything,
/// [`RealSchur::compute`] allocates nothing and may be called repeatedly.
///
/// ```
/// use randvib::faer::mat;
/// use randvib::linalg::RealSchur;
///
/// let a = mat![[0.0, 1.0], [-4.0, -0.4]];
/// let mut schur = RealSchur::new(2);
/// schur.compute(a.as_ref())?;
/// let (re, im) = schur.eigenvalues();
/// assert!((re[0] + 0.2).abs() < 1e-14 && (im[0].abs() - (4.0f64 - 0.04).sqrt()).abs() < 1e-14);
/// # Ok::<(), randvib::Error>(())
/// ```
#[derive(Clone, Debug)]
pub struct RealSchur {
    n: usize,
    t: Vec<f64>,
    q: Vec<f64>,
    wr: Vec<f64>,
    wi: Vec<f64>,
    tau: Vec<f64>,
    /// faer's Householder factors and workspace (`n ≥ FAER_HESSENBERG_MIN` only).
    blocked: Option<Blocked>,
}

struct Blocked {
    factors: Mat<f64>,
    mem: MemBuffer,
}

impl core::fmt::Debug for Blocked {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("Blocked")
            .field("block_size", &self.factors.nrows())
            .finish_non_exhaustive()
    }
}

impl Clone for Blocked {
    fn clone(&self) -> Self {
        Blocked::new(self.factors.ncols() + 1)
    }
}

impl Blocked {
    fn new(n: usize) -> Self {
        let bs = faer::linalg::qr::no_pivoting::factor::recommended_block_size::<f64>(n - 1, n - 1);
        let req = StackReq::any_of(&[
            hessenberg_in_place_scratch::<f64>(n, bs, Par::Seq, Default::default()),
            apply_block_householder_sequence_on_the_right_in_place_scratch::<f64>(n - 1, bs, n - 1),
        ]);
        Self {
            factors: Mat::zeros(bs, n - 1),
            mem: MemBuffer::new(req),
        }
    }
}

impl RealSchur {
    /// Workspace for `n×n` matrices.
    pub fn new(n: usize) -> Self {
        Self {
            n,
            t: vec![0.0; n * n],
            q: vec![0.0; n * n],
            wr: vec![0.0; n],
            wi: vec![0.0; n],
            tau: vec![0.0; n],
            blocked: (n >= FAER_HESSENBERG_MIN).then(|| Blocked::new(n)),
        }
    }

    /// The dimension `n` this workspace was built for.
    pub fn dim(&self) -> usize {
        self.n
    }

    /// Computes `A = Q T Qᵀ`.
    ///
    /// # Errors
    /// [`Error::DimensionMismatch`] if `a` is not `n×n`; [`Error::NonFinite`] if `a` has a NaN
    /// or infinite entry; [`Error::NoConvergence`] if the QR iteration exhausts its budget of
    /// `30·max(10, n)` iterations (practically never for finite input).
    pub fn compute(&mut self, a: MatRef<'_, f64>) -> Result<()> {
        self.load(a)?;
        self.compute_loaded(true)
    }

    /// Copies `a` into `T` after validating it.
    pub(crate) fn load(&mut self, a: MatRef<'_, f64>) -> Result<()> {
        self.load_named("matrix to decompose (A)", a)
    }

    /// [`RealSchur::load`] naming the argument `what` in its errors.
    pub(crate) fn load_named(&mut self, what: &'static str, a: MatRef<'_, f64>) -> Result<()> {
        let n = self.n;
        check::shape(what, a, n, n)?;
        load_checked(what, a, 1.0, &mut self.t)
    }

    /// The matrix held in `T` (before [`RealSchur::compute_loaded`]: the loaded matrix).
    pub(crate) fn t_mut(&mut self) -> &mut [f64] {
        &mut self.t
    }

    /// Decomposes the matrix already held in `T` (with `Q` if `want_q`).
    pub(crate) fn compute_loaded(&mut self, want_q: bool) -> Result<()> {
        let shift = match max_exponent(&self.t) {
            Some(k) if !(-SCALE_EXP..=SCALE_EXP).contains(&k) => k,
            _ => 0,
        };
        scale_all(&mut self.t, -shift);
        let result = self.decompose(want_q);
        if shift != 0 {
            scale_all(&mut self.t, shift);
            scale_all(&mut self.wr, shift);
            scale_all(&mut self.wi, shift);
        }
        result
    }

    fn decompose(&mut self, want_q: bool) -> Result<()> {
        let n = self.n;
        if let Some(b) = self.blocked.as_mut() {
            let stack = MemStack::new(&mut b.mem);
            let mut t = MatMut::from_column_major_slice_mut(&mut self.t, n, n);
            hessenberg_in_place(
                t.as_mut(),
                b.factors.as_mut(),
                Par::Seq,
                stack,
                Default::default(),
            );
            if want_q {
                let mut q = MatMut::from_column_major_slice_mut(&mut self.q, n, n);
                q.fill(0.0);
                q.as_mut().diagonal_mut().fill(1.0);
                apply_block_householder_sequence_on_the_right_in_place_with_conj(
                    t.as_ref().submatrix(1, 0, n - 1, n - 1),
                    b.factors.as_ref(),
                    Conj::No,
                    q.submatrix_mut(1, 1, n - 1, n - 1),
                    Par::Seq,
                    stack,
                );
            }
        } else {
            hessenberg(&mut self.t, n, &mut self.tau, &mut self.wr);
            if want_q {
                form_q(&self.t, n, &self.tau, &mut self.q);
            }
        }
        for j in 0..n {
            for i in (j + 2)..n {
                self.t[i + n * j] = 0.0;
            }
        }
        let z = if want_q { Some(&mut self.q[..]) } else { None };
        hqr(&mut self.t, n, z, &mut self.wr, &mut self.wi).map_err(|iterations| {
            Error::NoConvergence {
                what: "real Schur decomposition (Francis double-shift QR)",
                iterations,
                hint: "the matrix may have entries of wildly different magnitudes; rescale it",
            }
        })
    }

    /// The quasi-upper-triangular factor `T`.
    pub fn t(&self) -> MatRef<'_, f64> {
        MatRef::from_column_major_slice(&self.t, self.n, self.n)
    }

    /// The orthogonal factor `Q`.
    pub fn q(&self) -> MatRef<'_, f64> {
        MatRef::from_column_major_slice(&self.q, self.n, self.n)
    }

    /// Eigenvalues `(re, im)` in the order they appear on the diagonal of `T`; a complex pair
    /// is stored as `α + iβ` followed by `α − iβ` with `β > 0`.
    pub fn eigenvalues(&self) -> (ColRef<'_, f64>, ColRef<'_, f64>) {
        (ColRef::from_slice(&self.wr), ColRef::from_slice(&self.wi))
    }

    pub(crate) fn t_slice(&self) -> &[f64] {
        &self.t
    }

    pub(crate) fn q_slice(&self) -> &[f64] {
        &self.q
    }

    pub(crate) fn wr_slice(&self) -> &[f64] {
        &self.wr
    }

    pub(crate) fn wi_slice(&self) -> &[f64] {
        &self.wi
    }

    /// The Schur form of `r A` from a saved one of `A` (`t`, `wr`, `wi` as the slices of
    /// this workspace returned them) and the same `Q`: `r A = Q (r T) Qᵀ`, `r > 0` (a real
    /// Schur form stays one under a positive scaling, its 2 × 2 blocks standardized).
    pub(crate) fn set_scaled(&mut self, t: &[f64], wr: &[f64], wi: &[f64], r: f64) {
        debug_assert!(r > 0.0 && r.is_finite());
        for (d, &x) in self.t.iter_mut().zip(t) {
            *d = r * x;
        }
        for (d, &x) in self.wr.iter_mut().zip(wr) {
            *d = r * x;
        }
        for (d, &x) in self.wi.iter_mut().zip(wi) {
            *d = r * x;
        }
    }
}

/// Householder vector: given `alpha` and `x`, returns `(beta, tau)` and overwrites `x` with `v₂..`
/// so that `(I − τ v vᵀ) [alpha; x] = [beta; 0]` with `v = [1; x]`.
#[inline(always)]
fn householder(alpha: f64, x: &mut [f64]) -> (f64, f64) {
    let xnorm = norm2(x);
    if xnorm == 0.0 {
        return (alpha, 0.0);
    }
    let beta = -pythag(alpha, xnorm).copysign(alpha);
    let tau = (beta - alpha) / beta;
    let scale = 1.0 / (alpha - beta);
    for v in x.iter_mut() {
        *v *= scale;
    }
    (beta, tau)
}

/// Reduces the `n×n` column-major `a` to upper Hessenberg form `Hᵀ… A …H` in place. The
/// Householder vectors are left below the subdiagonal and their factors in `tau`; `w` is an
/// `n`-vector of scratch.
pub(crate) fn hessenberg(a: &mut [f64], n: usize, tau: &mut [f64], w: &mut [f64]) {
    if n < 3 {
        tau.iter_mut().for_each(|t| *t = 0.0);
        return;
    }
    for k in 0..(n - 2) {
        let r0 = k + 1;
        let alpha = a[r0 + n * k];
        let (beta, t) = householder(alpha, &mut a[r0 + 1 + n * k..n * (k + 1)]);
        tau[k] = t;
        a[r0 + n * k] = beta;
        if t == 0.0 {
            continue;
        }
        // Split the storage so that the vector (column k) can be read while other columns change.
        let (head, tail) = a.split_at_mut(n * (k + 1));
        let v = &head[n * k + r0 + 1..n * (k + 1)];
        // Right: A[:, r0..] ← A[:, r0..] (I − τ v vᵀ).
        let w = &mut w[..n];
        w.copy_from_slice(&tail[..n]);
        for (jj, &vj) in v.iter().enumerate() {
            let col = &tail[n * (jj + 1)..n * (jj + 2)];
            for (wi, ci) in w.iter_mut().zip(col) {
                *wi += vj * ci;
            }
        }
        for (wi, ci) in w.iter().zip(tail[..n].iter_mut()) {
            *ci -= t * wi;
        }
        for (jj, &vj) in v.iter().enumerate() {
            let f = t * vj;
            let col = &mut tail[n * (jj + 1)..n * (jj + 2)];
            for (wi, ci) in w.iter().zip(col.iter_mut()) {
                *ci -= f * wi;
            }
        }
        // Left: A[r0.., r0..] ← (I − τ v vᵀ) A[r0.., r0..].
        for j in 0..(n - r0) {
            let col = &mut tail[n * j + r0..n * (j + 1)];
            let mut s = col[0];
            for (ci, vi) in col[1..].iter().zip(v) {
                s += ci * vi;
            }
            let f = t * s;
            col[0] -= f;
            for (ci, vi) in col[1..].iter_mut().zip(v) {
                *ci -= f * vi;
            }
        }
    }
    tau[n - 2] = 0.0;
    tau[n - 1] = 0.0;
}

/// Forms `Q = H₀ H₁ ⋯` from the reflectors left by [`hessenberg`].
pub(crate) fn form_q(a: &[f64], n: usize, tau: &[f64], q: &mut [f64]) {
    q[..n * n].fill(0.0);
    for i in 0..n {
        q[i + n * i] = 1.0;
    }
    if n < 3 {
        return;
    }
    for k in (0..(n - 2)).rev() {
        let t = tau[k];
        if t == 0.0 {
            continue;
        }
        let r0 = k + 1;
        let v = &a[n * k + r0 + 1..n * (k + 1)];
        for j in r0..n {
            let col = &mut q[n * j + r0..n * (j + 1)];
            let mut s = col[0];
            for (ci, vi) in col[1..].iter().zip(v) {
                s += ci * vi;
            }
            if s == 0.0 {
                continue;
            }
            let f = t * s;
            col[0] -= f;
            for (ci, vi) in col[1..].iter_mut().zip(v) {
                *ci -= f * vi;
            }
        }
    }
}

/// Standardized Schur factorization of a real 2×2 matrix `[a b; c d]`.
///
/// Returns `(a, b, c, d, cs, sn)` with `[a b; c d]_in = R [a b; c d]_out Rᵀ`,
/// `R = [cs −sn; sn cs]`, where the output is upper triangular (real eigenvalues) or has
/// `a = d` and `b c < 0` (complex pair).
pub(crate) fn standardize_2x2(
    mut a: f64,
    mut b: f64,
    mut c: f64,
    mut d: f64,
) -> (f64, f64, f64, f64, f64, f64) {
    let eps = f64::EPSILON;
    let (mut cs, mut sn);
    if c == 0.0 {
        cs = 1.0;
        sn = 0.0;
    } else if b == 0.0 {
        // Swap rows and columns.
        cs = 0.0;
        sn = 1.0;
        core::mem::swap(&mut a, &mut d);
        b = -c;
        c = 0.0;
    } else if a - d == 0.0 && b.signum() != c.signum() {
        cs = 1.0;
        sn = 0.0;
    } else {
        let temp = a - d;
        let mut p = 0.5 * temp;
        let bcmax = b.abs().max(c.abs());
        let bcmis = b.abs().min(c.abs()) * b.signum() * c.signum();
        let scale = p.abs().max(bcmax);
        let mut z = (p / scale) * p + (bcmax / scale) * bcmis;
        if z >= 4.0 * eps {
            // Real eigenvalues.
            z = p + (scale.sqrt() * z.sqrt()).copysign(p);
            let det = a * d - bcmax * bcmis;
            a = d + z;
            d -= (bcmax / z) * bcmis;
            // The eigenvalue of smaller modulus from the product of both (the sum above
            // cancels for a graded block, e.g. roots −1 and −1e300 of a companion matrix):
            // relative accuracy where the determinant has it, the same absolute error
            // otherwise.
            if a.abs() < d.abs() {
                a = det / d;
            } else if d.abs() < a.abs() {
                d = det / a;
            }
            let tau = pythag(c, z);
            cs = z / tau;
            sn = c / tau;
            b -= c;
            c = 0.0;
        } else {
            // Complex or nearly equal real eigenvalues: equalize the diagonal.
            let sigma = b + c;
            let tau = pythag(sigma, temp);
            cs = (0.5 * (1.0 + sigma.abs() / tau)).sqrt();
            sn = -(p / (tau * cs)) * if sigma >= 0.0 { 1.0 } else { -1.0 };
            let aa = a * cs + b * sn;
            let bb = -a * sn + b * cs;
            let cc = c * cs + d * sn;
            let dd = -c * sn + d * cs;
            a = aa * cs + cc * sn;
            b = bb * cs + dd * sn;
            c = -aa * sn + cc * cs;
            d = -bb * sn + dd * cs;
            let mid = 0.5 * (a + d);
            a = mid;
            d = mid;
            if c != 0.0 {
                if b != 0.0 {
                    if b.signum() == c.signum() {
                        // Real eigenvalues after all: triangularize.
                        let sab = b.abs().sqrt();
                        let sac = c.abs().sqrt();
                        p = (sab * sac).copysign(c);
                        let tau = 1.0 / (b + c).abs().sqrt();
                        a = mid + p;
                        d = mid - p;
                        b -= c;
                        c = 0.0;
                        let cs1 = sab * tau;
                        let sn1 = sac * tau;
                        let tmp = cs * cs1 - sn * sn1;
                        sn = cs * sn1 + sn * cs1;
                        cs = tmp;
                    }
                } else {
                    b = -c;
                    c = 0.0;
                    let tmp = cs;
                    cs = -sn;
                    sn = tmp;
                }
            }
        }
    }
    (a, b, c, d, cs, sn)
}

/// Francis double-shift QR on the upper Hessenberg `h` (`n×n`, column-major), computing the
/// full Schur form and, if `z` is given, accumulating the transformations into it
/// (`z ← z Q`). Eigenvalues go to `wr`, `wi`. On failure returns the iterations spent.
pub(crate) fn hqr(
    h: &mut [f64],
    n: usize,
    z: Option<&mut [f64]>,
    wr: &mut [f64],
    wi: &mut [f64],
) -> core::result::Result<(), usize> {
    // Wider vectors in the column updates of `H` and `Z` where the CPU has them.
    simd::dispatch(
        #[inline(always)]
        || hqr_impl(h, n, z, wr, wi),
    )
}

#[inline(always)]
fn hqr_impl(
    h: &mut [f64],
    n: usize,
    mut z: Option<&mut [f64]>,
    wr: &mut [f64],
    wi: &mut [f64],
) -> core::result::Result<(), usize> {
    if n == 0 {
        return Ok(());
    }
    let ld = n;
    macro_rules! at {
        ($i:expr, $j:expr) => {
            h[($i) + ld * ($j)]
        };
    }
    let ulp = f64::EPSILON;
    let safmin = f64::MIN_POSITIVE;
    let smlnum = safmin * (n as f64 / ulp);
    let itmax = ITERATIONS_PER_EIGENVALUE * n.max(10);
    let mut kdefl = 0usize;
    let mut total_its = 0usize;
    let mut i = n - 1;
    loop {
        let mut l = 0usize;
        let mut converged = false;
        for _its in 0..=itmax {
            // Look for a single small subdiagonal element.
            let mut k = i;
            while k > l {
                let hkk1 = at!(k, k - 1).abs();
                if hkk1 <= smlnum {
                    break;
                }
                let mut tst = at!(k - 1, k - 1).abs() + at!(k, k).abs();
                if tst == 0.0 {
                    if k >= 2 {
                        tst += at!(k - 1, k - 2).abs();
                    }
                    if k + 1 < n {
                        tst += at!(k + 1, k).abs();
                    }
                }
                if hkk1 <= ulp * tst {
                    let hk1k = at!(k - 1, k).abs();
                    let ab = hkk1.max(hk1k);
                    let ba = hkk1.min(hk1k);
                    let hkk = at!(k, k).abs();
                    let dif = (at!(k - 1, k - 1) - at!(k, k)).abs();
                    let aa = hkk.max(dif);
                    let bb = hkk.min(dif);
                    let s = aa + ab;
                    if ba * (ab / s) <= smlnum.max(ulp * (bb * (aa / s))) {
                        break;
                    }
                }
                k -= 1;
            }
            l = k;
            if l > 0 {
                at!(l, l - 1) = 0.0;
            }
            if l + 1 >= i {
                converged = true;
                break;
            }
            kdefl += 1;
            total_its += 1;

            // Shifts.
            let (h11, h21, h12, h22);
            if kdefl.is_multiple_of(2 * EXCEPTIONAL_EVERY) {
                let s = at!(i, i - 1).abs() + at!(i - 1, i - 2).abs();
                h11 = EXCEPTIONAL_DIAG * s + at!(i, i);
                h12 = EXCEPTIONAL_OFF * s;
                h21 = s;
                h22 = h11;
            } else if kdefl.is_multiple_of(EXCEPTIONAL_EVERY) {
                let s = at!(l + 1, l).abs() + at!(l + 2, l + 1).abs();
                h11 = EXCEPTIONAL_DIAG * s + at!(l, l);
                h12 = EXCEPTIONAL_OFF * s;
                h21 = s;
                h22 = h11;
            } else {
                h11 = at!(i - 1, i - 1);
                h21 = at!(i, i - 1);
                h12 = at!(i - 1, i);
                h22 = at!(i, i);
            }
            let s = h11.abs() + h12.abs() + h21.abs() + h22.abs();
            let (rt1r, rt1i, rt2r, rt2i);
            if s == 0.0 {
                rt1r = 0.0;
                rt1i = 0.0;
                rt2r = 0.0;
                rt2i = 0.0;
            } else {
                let (h11, h12, h21, h22) = (h11 / s, h12 / s, h21 / s, h22 / s);
                let tr = 0.5 * (h11 + h22);
                let det = (h11 - tr) * (h22 - tr) - h12 * h21;
                let rtdisc = det.abs().sqrt();
                if det >= 0.0 {
                    rt1r = tr * s;
                    rt2r = rt1r;
                    rt1i = rtdisc * s;
                    rt2i = -rt1i;
                } else {
                    let a = tr + rtdisc;
                    let b = tr - rtdisc;
                    let r = if (a - h22).abs() <= (b - h22).abs() {
                        a * s
                    } else {
                        b * s
                    };
                    rt1r = r;
                    rt2r = r;
                    rt1i = 0.0;
                    rt2i = 0.0;
                }
            }

            // Look for two consecutive small subdiagonal elements.
            let mut m = i - 2;
            let mut v = [0.0f64; 3];
            loop {
                let h21s = at!(m + 1, m);
                let s = (at!(m, m) - rt2r).abs() + rt2i.abs() + h21s.abs();
                let h21s = h21s / s;
                v[0] = h21s * at!(m, m + 1) + (at!(m, m) - rt1r) * ((at!(m, m) - rt2r) / s)
                    - rt1i * (rt2i / s);
                v[1] = h21s * (at!(m, m) + at!(m + 1, m + 1) - rt1r - rt2r);
                v[2] = h21s * at!(m + 2, m + 1);
                let s = v[0].abs() + v[1].abs() + v[2].abs();
                v[0] /= s;
                v[1] /= s;
                v[2] /= s;
                if m == l {
                    break;
                }
                let h00 = at!(m, m - 1).abs() * (v[1].abs() + v[2].abs());
                let h11 = v[0].abs()
                    * (at!(m - 1, m - 1).abs() + at!(m, m).abs() + at!(m + 1, m + 1).abs());
                if h00 <= ulp * h11 {
                    break;
                }
                m -= 1;
            }

            // Double-shift QR sweep.
            let mut pending: Option<(usize, f64, f64, f64)> = None;
            for k in m..i {
                let nr = 3.min(i - k + 1);
                if k > m {
                    for (jj, vj) in v.iter_mut().enumerate().take(nr) {
                        *vj = at!(k + jj, k - 1);
                    }
                }
                let (beta, t1) = {
                    let (head, tail) = v.split_at_mut(1);
                    householder(head[0], &mut tail[..nr - 1])
                };
                v[0] = beta;
                if k > m {
                    at!(k, k - 1) = beta;
                    at!(k + 1, k - 1) = 0.0;
                    if k + 1 < i {
                        at!(k + 2, k - 1) = 0.0;
                    }
                } else if m > l {
                    at!(k, k - 1) *= 1.0 - t1;
                }
                let v2 = v[1];
                let t2 = t1 * v2;
                if nr == 3 {
                    let v3 = v[2];
                    let t3 = t1 * v3;
                    for j in k..n {
                        let col = &mut h[ld * j + k..ld * j + k + 3];
                        let sum = col[0] + v2 * col[1] + v3 * col[2];
                        col[0] -= sum * t1;
                        col[1] -= sum * t2;
                        col[2] -= sum * t3;
                    }
                    let rows = (k + 4).min(i + 1);
                    apply_cols3(h, ld, k, rows, v2, v3, t1, t2, t3);
                    if let Some(z) = z.as_deref_mut() {
                        // Z is not read by the chase: apply its reflectors in pairs.
                        if let Some((pk, p2, p3, pt1)) = pending.take() {
                            apply_cols3_pair(z, n, pk, [p2, p3, pt1], [v2, v3, t1]);
                        } else {
                            pending = Some((k, v2, v3, t1));
                        }
                    }
                } else if nr == 2 {
                    for j in k..n {
                        let col = &mut h[ld * j + k..ld * j + k + 2];
                        let sum = col[0] + v2 * col[1];
                        col[0] -= sum * t1;
                        col[1] -= sum * t2;
                    }
                    apply_cols2(h, ld, k, i + 1, v2, t1, t2);
                    if let Some(z) = z.as_deref_mut() {
                        if let Some((pk, p2, p3, pt1)) = pending.take() {
                            apply_cols3(z, n, pk, n, p2, p3, pt1, pt1 * p2, pt1 * p3);
                        }
                        apply_cols2(z, n, k, n, v2, t1, t2);
                    }
                }
            }
            if let (Some(z), Some((pk, p2, p3, pt1))) = (z.as_deref_mut(), pending) {
                apply_cols3(z, n, pk, n, p2, p3, pt1, pt1 * p2, pt1 * p3);
            }
        }
        if !converged {
            return Err(total_its);
        }
        if l == i {
            wr[i] = at!(i, i);
            wi[i] = 0.0;
        } else {
            // l == i - 1: a 2×2 block.
            let (a, b, c, d, cs, sn) =
                standardize_2x2(at!(i - 1, i - 1), at!(i - 1, i), at!(i, i - 1), at!(i, i));
            at!(i - 1, i - 1) = a;
            at!(i - 1, i) = b;
            at!(i, i - 1) = c;
            at!(i, i) = d;
            wr[i - 1] = a;
            wr[i] = d;
            if c == 0.0 {
                wi[i - 1] = 0.0;
                wi[i] = 0.0;
            } else {
                let im = b.abs().sqrt() * c.abs().sqrt();
                wi[i - 1] = im;
                wi[i] = -im;
            }
            // Rows i-1, i right of the block.
            for j in (i + 1)..n {
                let x = at!(i - 1, j);
                let y = at!(i, j);
                at!(i - 1, j) = cs * x + sn * y;
                at!(i, j) = cs * y - sn * x;
            }
            // Columns i-1, i above the block.
            rotate_cols(h, ld, i - 1, i - 1, cs, sn);
            if let Some(z) = z.as_deref_mut() {
                rotate_cols(z, n, i - 1, n, cs, sn);
            }
        }
        kdefl = 0;
        if l == 0 {
            break;
        }
        i = l - 1;
    }
    Ok(())
}

/// Applies the reflector `I − τ v vᵀ` (`v = [1, v2, v3]`) from the right to columns
/// `k..k+3`, rows `0..rows`.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn apply_cols3(
    a: &mut [f64],
    ld: usize,
    k: usize,
    rows: usize,
    v2: f64,
    v3: f64,
    t1: f64,
    t2: f64,
    t3: f64,
) {
    let (c0, rest) = a[ld * k..].split_at_mut(ld);
    let (c1, c2) = rest.split_at_mut(ld);
    for ((x, y), w) in c0[..rows]
        .iter_mut()
        .zip(c1[..rows].iter_mut())
        .zip(c2[..rows].iter_mut())
    {
        let sum = *x + v2 * *y + v3 * *w;
        *x -= sum * t1;
        *y -= sum * t2;
        *w -= sum * t3;
    }
}

/// Two consecutive 3-term reflectors `p = [v2, v3, τ]` at columns `k..k+3` and `q` at
/// `k+1..k+4`, applied from the right in one pass over the rows.
#[inline(always)]
fn apply_cols3_pair(a: &mut [f64], ld: usize, k: usize, p: [f64; 3], q: [f64; 3]) {
    let (c0, rest) = a[ld * k..].split_at_mut(ld);
    let (c1, rest) = rest.split_at_mut(ld);
    let (c2, rest) = rest.split_at_mut(ld);
    let c3 = &mut rest[..ld];
    let [pv2, pv3, pt1] = p;
    let (pt2, pt3) = (pt1 * pv2, pt1 * pv3);
    let [qv2, qv3, qt1] = q;
    let (qt2, qt3) = (qt1 * qv2, qt1 * qv3);
    for (((x0, x1), x2), x3) in c0[..ld]
        .iter_mut()
        .zip(c1.iter_mut())
        .zip(c2.iter_mut())
        .zip(c3.iter_mut())
    {
        let s = *x0 + pv2 * *x1 + pv3 * *x2;
        *x0 -= s * pt1;
        let y1 = *x1 - s * pt2;
        let y2 = *x2 - s * pt3;
        let s = y1 + qv2 * y2 + qv3 * *x3;
        *x1 = y1 - s * qt1;
        *x2 = y2 - s * qt2;
        *x3 -= s * qt3;
    }
}

/// Two-term version of [`apply_cols3`].
#[inline(always)]
fn apply_cols2(a: &mut [f64], ld: usize, k: usize, rows: usize, v2: f64, t1: f64, t2: f64) {
    let (c0, rest) = a[ld * k..].split_at_mut(ld);
    for (x, y) in c0[..rows].iter_mut().zip(rest[..rows].iter_mut()) {
        let sum = *x + v2 * *y;
        *x -= sum * t1;
        *y -= sum * t2;
    }
}

/// Plane rotation of columns `k` (x) and `k+1` (y), rows `0..rows`:
/// `x ← cs x + sn y`, `y ← cs y − sn x`.
#[inline(always)]
fn rotate_cols(a: &mut [f64], ld: usize, k: usize, rows: usize, cs: f64, sn: f64) {
    let (c0, rest) = a[ld * k..].split_at_mut(ld);
    for (x, y) in c0[..rows].iter_mut().zip(rest[..rows].iter_mut()) {
        let (xv, yv) = (*x, *y);
        *x = cs * xv + sn * yv;
        *y = cs * yv - sn * xv;
    }
}
