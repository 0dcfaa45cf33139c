//! Small dense helpers on column-major slices (crate-internal).
//!
//! Everything here works on plain `&[f64]` storage with the leading dimension equal to the
//! number of rows, so the same code serves stack arrays, workspace vectors and the views the
//! public API hands out. Products of small matrices are hand-written loops: below
//! [`SMALL_MATMUL_MAX`] they beat a general matrix-multiply kernel, whose per-call dispatch
//! dominates at these sizes.

use faer::{Accum, MatMut, MatRef, Par};

pub(crate) mod cholesky;

/// Largest dimension for which [`matmul`] uses its own loops instead of faer's kernel.
pub(crate) const SMALL_MATMUL_MAX: usize = 16;

/// Whether an operand of [`matmul`] is used as stored or transposed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Op {
    /// As stored.
    N,
    /// Transposed.
    T,
}

/// `dst (m×n) = op(a) (m×k) · op(b) (k×n)`, all column-major with the leading dimension equal
/// to the stored number of rows (`a` is stored `m×k` for [`Op::N`], `k×m` for [`Op::T`]; `b` is
/// stored `k×n` for [`Op::N`], `n×k` for [`Op::T`]).
#[allow(clippy::too_many_arguments)]
pub(crate) fn matmul(
    dst: &mut [f64],
    m: usize,
    n: usize,
    k: usize,
    a: &[f64],
    opa: Op,
    b: &[f64],
    opb: Op,
) {
    debug_assert!(dst.len() >= m * n && a.len() >= m * k && b.len() >= k * n);
    if m.max(n).max(k) > SMALL_MATMUL_MAX {
        let av = match opa {
            Op::N => MatRef::from_column_major_slice(&a[..m * k], m, k),
            Op::T => MatRef::from_column_major_slice(&a[..m * k], k, m).transpose(),
        };
        let bv = match opb {
            Op::N => MatRef::from_column_major_slice(&b[..k * n], k, n),
            Op::T => MatRef::from_column_major_slice(&b[..k * n], n, k).transpose(),
        };
        let dv = MatMut::from_column_major_slice_mut(&mut dst[..m * n], m, n);
        faer::linalg::matmul::matmul(dv, Accum::Replace, av, bv, 1.0, Par::Seq);
        return;
    }
    match (opa, opb) {
        (Op::N, Op::N) => {
            for j in 0..n {
                let d = &mut dst[j * m..(j + 1) * m];
                d.fill(0.0);
                for p in 0..k {
                    let s = b[p + k * j];
                    let ac = &a[p * m..(p + 1) * m];
                    for (di, ai) in d.iter_mut().zip(ac) {
                        *di += s * ai;
                    }
                }
            }
        }
        (Op::T, Op::N) => {
            for j in 0..n {
                let bc = &b[j * k..(j + 1) * k];
                for i in 0..m {
                    let ac = &a[i * k..(i + 1) * k];
                    let mut s = 0.0;
                    for (x, y) in ac.iter().zip(bc) {
                        s += x * y;
                    }
                    dst[i + m * j] = s;
                }
            }
        }
        (Op::N, Op::T) => {
            for j in 0..n {
                let d = &mut dst[j * m..(j + 1) * m];
                d.fill(0.0);
                for p in 0..k {
                    let s = b[j + n * p];
                    let ac = &a[p * m..(p + 1) * m];
                    for (di, ai) in d.iter_mut().zip(ac) {
                        *di += s * ai;
                    }
                }
            }
        }
        (Op::T, Op::T) => {
            for j in 0..n {
                for i in 0..m {
                    let mut s = 0.0;
                    for p in 0..k {
                        s += a[p + k * i] * b[j + n * p];
                    }
                    dst[i + m * j] = s;
                }
            }
        }
    }
}

/// Euclidean norm without the cost of `hypot` in a loop: the plain sum of squares when it is
/// safely inside the normal range, a rescaled sum otherwise.
#[inline]
pub(crate) fn norm2(x: &[f64]) -> f64 {
    let ss: f64 = x.iter().map(|v| v * v).sum();
    if ss > 1e-290 && ss < 1e290 {
        return ss.sqrt();
    }
    let scale = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    if scale == 0.0 || !scale.is_finite() {
        return scale;
    }
    let inv = 1.0 / scale;
    let ss: f64 = x.iter().map(|v| (v * inv) * (v * inv)).sum();
    scale * ss.sqrt()
}

/// `√(a² + b²)` without spurious overflow or underflow (see [`norm2`]).
#[inline]
pub(crate) fn pythag(a: f64, b: f64) -> f64 {
    let ss = a * a + b * b;
    if ss > 1e-290 && ss < 1e290 {
        ss.sqrt()
    } else {
        a.hypot(b)
    }
}

/// Solves the `p×p` system `M x = b` (`p ≤ 4`, `M` column-major with leading dimension 4) by
/// Gaussian elimination with complete pivoting. A pivot smaller than `smin` is replaced by
/// `smin` (so the result stays finite); the return value says whether that happened.
pub(crate) fn solve_small(p: usize, m: &mut [f64; 16], b: &mut [f64; 4], smin: f64) -> bool {
    let mut perm = [0usize, 1, 2, 3];
    let mut perturbed = false;
    for k in 0..p {
        let (mut ip, mut jp, mut big) = (k, k, -1.0f64);
        for j in k..p {
            for i in k..p {
                let v = m[i + 4 * j].abs();
                if v > big {
                    big = v;
                    ip = i;
                    jp = j;
                }
            }
        }
        if ip != k {
            for j in 0..p {
                m.swap(k + 4 * j, ip + 4 * j);
            }
            b.swap(k, ip);
        }
        if jp != k {
            for i in 0..p {
                m.swap(i + 4 * k, i + 4 * jp);
            }
            perm.swap(k, jp);
        }
        if m[k + 4 * k].abs() < smin {
            m[k + 4 * k] = smin;
            perturbed = true;
        }
        let piv = m[k + 4 * k];
        for i in (k + 1)..p {
            let f = m[i + 4 * k] / piv;
            if f != 0.0 {
                for j in (k + 1)..p {
                    m[i + 4 * j] -= f * m[k + 4 * j];
                }
                b[i] -= f * b[k];
            }
        }
    }
    let mut x = [0.0f64; 4];
    for k in (0..p).rev() {
        let mut s = b[k];
        for j in (k + 1)..p {
            s -= m[k + 4 * j] * x[j];
        }
        x[k] = s / m[k + 4 * k];
    }
    for k in 0..p {
        b[perm[k]] = x[k];
    }
    perturbed
}

/// In-place LU factorization with partial pivoting of the `m×m` column-major matrix `a`
/// (`P a = L U`, unit lower `L`). Returns the smallest pivot magnitude. Inlined into
/// size-specialised callers so that `m` is a compile-time constant there.
#[inline(always)]
pub(crate) fn lu_in_place(a: &mut [f64], piv: &mut [usize], m: usize) -> f64 {
    let a = &mut a[..m * m];
    let piv = &mut piv[..m];
    let mut min_pivot = f64::INFINITY;
    for k in 0..m {
        let col = &a[k * m..(k + 1) * m];
        let mut ip = k;
        let mut big = col[k].abs();
        for (i, v) in col.iter().enumerate().skip(k + 1) {
            if v.abs() > big {
                big = v.abs();
                ip = i;
            }
        }
        piv[k] = ip;
        if ip != k {
            for j in 0..m {
                a.swap(k + m * j, ip + m * j);
            }
        }
        min_pivot = min_pivot.min(big);
        if big == 0.0 {
            continue;
        }
        let inv = 1.0 / a[k + m * k];
        for v in &mut a[k * m + k + 1..(k + 1) * m] {
            *v *= inv;
        }
        let (left, right) = a.split_at_mut((k + 1) * m);
        let lcol = &left[k * m + k + 1..(k + 1) * m];
        for j in (k + 1)..m {
            let c = &mut right[(j - k - 1) * m..(j - k) * m];
            let f = c[k];
            if f != 0.0 {
                for (ci, li) in c[k + 1..].iter_mut().zip(lcol) {
                    *ci -= f * li;
                }
            }
        }
    }
    min_pivot
}

/// Solves `a x = b` in place with the factors of [`lu_in_place`].
#[inline(always)]
pub(crate) fn lu_solve_in_place(a: &[f64], piv: &[usize], b: &mut [f64], m: usize) {
    let a = &a[..m * m];
    let b = &mut b[..m];
    for (k, &p) in piv[..m].iter().enumerate() {
        if p != k {
            b.swap(k, p);
        }
    }
    for k in 0..m {
        let bk = b[k];
        if bk != 0.0 {
            let col = &a[k * m + k + 1..(k + 1) * m];
            for (bi, li) in b[k + 1..].iter_mut().zip(col) {
                *bi -= bk * li;
            }
        }
    }
    for k in (0..m).rev() {
        let xk = b[k] / a[k + m * k];
        b[k] = xk;
        if xk != 0.0 {
            let col = &a[k * m..k * m + k];
            for (bi, ui) in b[..k].iter_mut().zip(col) {
                *bi -= xk * ui;
            }
        }
    }
}

/// Size below which plain loops beat faer's matmul dispatch.
const SMALL_PRODUCT_MAX: usize = 16;

/// `dst = lhs · rhs`, or `lhs · rhsᵀ` if `transpose_rhs`, on owned `Mat`s (whose columns may
/// be padded, so each column is read as its own slice); the twin of [`matmul`], which works on
/// packed column-major slices. Below `SMALL_PRODUCT_MAX` plain loops beat faer's dispatch.
pub(crate) fn product(
    dst: &mut faer::Mat<f64>,
    lhs: &faer::Mat<f64>,
    rhs: &faer::Mat<f64>,
    transpose_rhs: bool,
) {
    let (rows, inner) = (lhs.nrows(), lhs.ncols());
    let cols = dst.ncols();
    if rows.max(inner).max(cols) > SMALL_PRODUCT_MAX {
        let r = if transpose_rhs {
            rhs.transpose()
        } else {
            rhs.as_ref()
        };
        faer::linalg::matmul::matmul(dst.as_mut(), Accum::Replace, lhs.as_ref(), r, 1.0, Par::Seq);
        return;
    }
    for j in 0..cols {
        let d = &mut dst.col_as_slice_mut(j)[..rows];
        if inner == 0 {
            d.fill(0.0);
            continue;
        }
        if transpose_rhs {
            // rhs(j, p) = column p of rhs at row j.
            let r0 = rhs.col_as_slice(0)[j];
            for (di, li) in d.iter_mut().zip(&lhs.col_as_slice(0)[..rows]) {
                *di = li * r0;
            }
            for p in 1..inner {
                let r = rhs.col_as_slice(p)[j];
                let l = &lhs.col_as_slice(p)[..rows];
                for (di, li) in d.iter_mut().zip(l) {
                    *di += li * r;
                }
            }
        } else {
            let rcol = &rhs.col_as_slice(j)[..inner];
            for (di, li) in d.iter_mut().zip(&lhs.col_as_slice(0)[..rows]) {
                *di = li * rcol[0];
            }
            for (p, &r) in rcol.iter().enumerate().skip(1) {
                let l = &lhs.col_as_slice(p)[..rows];
                for (di, li) in d.iter_mut().zip(l) {
                    *di += li * r;
                }
            }
        }
    }
}
