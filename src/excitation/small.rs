//! Small dense kernels used at construction time by the excitation filters (module-private):
//! the real solve (the crate's LU), complex Gaussian elimination for frequency responses, and
//! the eigenvalue-based stability check.

use crate::error::{Error, Result};
use crate::linalg::small::lu::solve_once;
use faer::{Mat, MatRef};

/// Solves `a x = b` in place (`a` is `n × n`) with the crate's LU
/// ([`crate::linalg::small::lu`]). `b` is overwritten with `x`.
pub(crate) fn solve_real(what: &'static str, a: Mat<f64>, b: &mut [f64]) -> Result<()> {
    solve_once(
        what,
        "the filter must be observable and stable (no two eigenvalues of F summing to zero)",
        a.as_ref(),
        b,
    )
}

/// A complex number as `(re, im)`, enough arithmetic for frequency responses.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Cx {
    pub re: f64,
    pub im: f64,
}

impl Cx {
    pub(crate) const ZERO: Cx = Cx { re: 0.0, im: 0.0 };
    pub(crate) fn new(re: f64, im: f64) -> Self {
        Self { re, im }
    }
    pub(crate) fn add(self, o: Cx) -> Cx {
        Cx::new(self.re + o.re, self.im + o.im)
    }
    pub(crate) fn sub(self, o: Cx) -> Cx {
        Cx::new(self.re - o.re, self.im - o.im)
    }
    pub(crate) fn mul(self, o: Cx) -> Cx {
        Cx::new(
            self.re * o.re - self.im * o.im,
            self.re * o.im + self.im * o.re,
        )
    }
    pub(crate) fn div(self, o: Cx) -> Cx {
        // Smith's algorithm, robust against overflow.
        if o.re.abs() >= o.im.abs() {
            let r = o.im / o.re;
            let d = o.re + o.im * r;
            Cx::new((self.re + self.im * r) / d, (self.im - self.re * r) / d)
        } else {
            let r = o.re / o.im;
            let d = o.re * r + o.im;
            Cx::new((self.re * r + self.im) / d, (self.im * r - self.re) / d)
        }
    }
    pub(crate) fn norm_sqr(self) -> f64 {
        self.re * self.re + self.im * self.im
    }
    pub(crate) fn abs(self) -> f64 {
        self.re.hypot(self.im)
    }
}

/// Evaluates the real polynomial with ascending coefficients `c` at `z` (Horner).
pub(crate) fn horner(c: &[f64], z: Cx) -> Cx {
    let mut acc = Cx::ZERO;
    for &ck in c.iter().rev() {
        acc = acc.mul(z).add(Cx::new(ck, 0.0));
    }
    acc
}

/// `h (iω I − f)⁻¹ g` for an `n × n` real `f`, by complex Gaussian elimination with partial
/// pivoting. Returns zero if the matrix is exactly singular (ω on an undamped pole, which the
/// stable filters here exclude).
pub(crate) fn transfer(f: MatRef<'_, f64>, g: &[f64], h: &[f64], omega: f64) -> Cx {
    let n = f.nrows();
    let mut a: Vec<Cx> = (0..n * n)
        .map(|idx| {
            let (i, j) = (idx % n, idx / n);
            let diag = if i == j { omega } else { 0.0 };
            Cx::new(-f[(i, j)], diag)
        })
        .collect();
    let mut x: Vec<Cx> = g.iter().map(|&v| Cx::new(v, 0.0)).collect();
    let at = |i: usize, j: usize| i + j * n;
    for k in 0..n {
        let mut p = k;
        for i in (k + 1)..n {
            if a[at(i, k)].abs() > a[at(p, k)].abs() {
                p = i;
            }
        }
        let pivot = a[at(p, k)];
        if pivot.norm_sqr() == 0.0 {
            return Cx::ZERO;
        }
        if p != k {
            for j in 0..n {
                a.swap(at(k, j), at(p, j));
            }
            x.swap(k, p);
        }
        for i in (k + 1)..n {
            let l = a[at(i, k)].div(pivot);
            for j in k..n {
                let v = a[at(i, j)].sub(l.mul(a[at(k, j)]));
                a[at(i, j)] = v;
            }
            x[i] = x[i].sub(l.mul(x[k]));
        }
    }
    for k in (0..n).rev() {
        let mut s = x[k];
        for j in (k + 1)..n {
            s = s.sub(a[at(k, j)].mul(x[j]));
        }
        x[k] = s.div(a[at(k, k)]);
    }
    let mut y = Cx::ZERO;
    for (hk, xk) in h.iter().zip(x.iter()) {
        y = y.add(Cx::new(*hk, 0.0).mul(*xk));
    }
    y
}

/// `f` must be asymptotically stable: every eigenvalue in the open left half-plane.
///
/// The eigenvalues are computed on the balanced, normalized `f` (exact power-of-two
/// scalings), so the test is invariant under scaling and diagonal similarity. An eigenvalue
/// that is indistinguishable from zero relative to `‖f‖` (`|λ| ≤ 1e3 ε ‖f̂‖_F`, the
/// Lyapunov solver's singularity threshold; a backward-stable iteration may return it as
/// exactly `0`) is decided on `f⁻¹` instead, where it is among the largest
/// (`Re(1/λ) = Re(λ)/|λ|²` has the sign of `Re λ`): a companion matrix of `1 + s + 1e−300 s²`
/// (roots `−1` and about `−1e300`) is stable. A singular `f`, or an eigenvalue small on both
/// sides, is unstable (reported with the computed value). Whether the stationary variance is
/// then determined to working precision is for the Lyapunov solver to say
/// ([`crate::lyapunov::Lyapunov::solve_with_info`]).
pub(crate) fn require_stable(what: &'static str, f: MatRef<'_, f64>) -> Result<()> {
    let no_conv = |e: Error| match e {
        Error::NoConvergence { iterations, .. } => Error::NoConvergence {
            what: "eigenvalues of the shaping filter matrix",
            iterations,
            hint: "the matrix may contain extreme values; rescale it",
        },
        other => other,
    };
    let (re, im) = crate::linalg::balance::balanced_eigenvalues(what, f).map_err(no_conv)?;
    let tol = crate::lyapunov::SINGULAR_RTOL * balanced_norm(f);
    let mut ambiguous = None;
    let mut n_small = 0usize;
    for (&re, &im) in re.iter().zip(&im) {
        if re.is_nan() {
            return Err(Error::Unstable { what, re, im });
        }
        if re.hypot(im) <= tol {
            n_small += 1;
            ambiguous = Some((re, im));
        } else if re >= 0.0 {
            return Err(Error::Unstable { what, re, im });
        }
    }
    let Some((re0, im0)) = ambiguous else {
        return Ok(());
    };
    let unstable = Err(Error::Unstable {
        what,
        re: re0,
        im: im0,
    });
    use faer::linalg::solvers::DenseSolveCore;
    let inv = f.to_owned().partial_piv_lu().inverse();
    if !inv.col_iter().all(|c| c.iter().all(|v| v.is_finite())) {
        return unstable;
    }
    let (rei, imi) =
        crate::linalg::balance::balanced_eigenvalues(what, inv.as_ref()).map_err(no_conv)?;
    let tol_inv = crate::lyapunov::SINGULAR_RTOL * balanced_norm(inv.as_ref());
    let mut n_large = 0usize;
    for (&re, &im) in rei.iter().zip(&imi) {
        if re.hypot(im) > tol_inv {
            if re.is_nan() || re >= 0.0 {
                return unstable;
            }
            n_large += 1;
        }
    }
    if n_large < n_small { unstable } else { Ok(()) }
}

/// Frobenius norm of the balanced `f` (the scale the eigenvalues are accurate to).
fn balanced_norm(f: MatRef<'_, f64>) -> f64 {
    let n = f.nrows();
    let mut t: Vec<f64> = (0..n * n).map(|k| f[(k % n, k / n)]).collect();
    let mut e = vec![0i32; n];
    crate::linalg::balance::balance(&mut t, n, &mut e);
    let big = t.iter().fold(0.0f64, |s, v| s.max(v.abs()));
    if big == 0.0 {
        return 0.0;
    }
    let ss: f64 = t.iter().map(|v| (v / big) * (v / big)).sum();
    big * ss.sqrt()
}
