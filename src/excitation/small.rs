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
pub(crate) fn require_stable(what: &'static str, f: MatRef<'_, f64>) -> Result<()> {
    let eig = f
        .to_owned()
        .eigenvalues()
        .map_err(|_| Error::NoConvergence {
            what: "eigenvalues of the shaping filter matrix",
            iterations: 0,
            hint: "the matrix may contain extreme values; rescale it",
        })?;
    for e in eig {
        if e.re.is_nan() || e.re >= 0.0 {
            return Err(Error::Unstable {
                what,
                re: e.re,
                im: e.im,
            });
        }
    }
    Ok(())
}
