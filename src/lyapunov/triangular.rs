//! Quasi-triangular Sylvester and Lyapunov equations (the inner step of Bartels–Stewart).
//!
//! All matrices are column-major slices with the leading dimension equal to the number of
//! rows. `blocks` lists the first row of every diagonal block of a quasi-triangular matrix,
//! followed by its dimension as a sentinel.

/// Fills `blocks` with the block starts of the quasi-triangular `t` (`n×n`) and the sentinel
/// `n`; returns the number of blocks.
pub(crate) fn block_starts(t: &[f64], n: usize, blocks: &mut [usize]) -> usize {
    let mut nb = 0;
    let mut i = 0;
    while i < n {
        blocks[nb] = i;
        nb += 1;
        if i + 1 < n && t[i + 1 + n * i] != 0.0 {
            i += 2;
        } else {
            i += 1;
        }
    }
    blocks[nb] = n;
    nb
}

/// Solves `T_K Y + Y S = R` for one block pair, where `T_K` is `pk×pk` (entries `tk(a, a')`)
/// and `S` is `pl×pl` (entries `s(b, b')`): the `pk·pl` unknowns `Y(a, b)` are ordered
/// column-major. `rhs` holds `R` on entry and `Y` on exit.
#[inline]
fn block_pair(
    pk: usize,
    pl: usize,
    tk: impl Fn(usize, usize) -> f64,
    s: impl Fn(usize, usize) -> f64,
    rhs: &mut [f64; 4],
    smin: f64,
) {
    if pk == 1 && pl == 1 {
        let mut d = tk(0, 0) + s(0, 0);
        if d.abs() < smin {
            d = smin;
        }
        rhs[0] /= d;
        return;
    }
    let p = pk * pl;
    let mut m = [0.0f64; 16];
    for b in 0..pl {
        for a in 0..pk {
            let row = a + pk * b;
            for bb in 0..pl {
                for aa in 0..pk {
                    let col = aa + pk * bb;
                    let mut v = 0.0;
                    if b == bb {
                        v += tk(a, aa);
                    }
                    if a == aa {
                        // (Y S)(a, b) = Σ_b' Y(a, b') S(b', b)
                        v += s(bb, b);
                    }
                    m[row + 4 * col] = v;
                }
            }
        }
    }
    solve_small(p, &mut m, rhs, smin);
}

/// Solves `T Y + Y Tᵀ = C` for `Y` where `C` (and hence `Y`) is symmetric (`sign = 1`) or
/// skew-symmetric (`sign = −1`). Only the upper triangle of `c` is read; on exit `c` holds
/// the full `Y`. `t` is `n×n` upper quasi-triangular with block starts `blocks` (`nb` blocks).
pub(crate) fn lyapunov_tri(
    t: &[f64],
    n: usize,
    blocks: &[usize],
    nb: usize,
    c: &mut [f64],
    sign: f64,
    smin: f64,
) {
    let ld = n;
    for lb in (0..nb).rev() {
        let sl = blocks[lb];
        let pl = blocks[lb + 1] - sl;
        let tl = |b: usize, bb: usize| t[sl + b + ld * (sl + bb)];
        // Column block L: back substitution over the row blocks K = L, L−1, …, 0.
        for kb in (0..=lb).rev() {
            let sk = blocks[kb];
            let pk = blocks[kb + 1] - sk;
            let mut y = [0.0f64; 4];
            if kb == lb {
                if sign < 0.0 && pl == 1 {
                    // A skew-symmetric Y has a zero diagonal.
                    y[0] = 0.0;
                } else {
                    y[0] = c[sl + ld * sl];
                    if pl == 2 {
                        let upper = c[sl + ld * (sl + 1)];
                        y[1] = sign * upper;
                        y[2] = upper;
                        y[3] = c[sl + 1 + ld * (sl + 1)];
                        if sign < 0.0 {
                            y[0] = 0.0;
                            y[3] = 0.0;
                        }
                    }
                    // Y Tᵀ: S(b', b) = T_L(b, b')  ⇒  s(bb, b) = tl(b, bb).
                    block_pair(pl, pl, tl, |bb, b| tl(b, bb), &mut y, smin);
                    if pl == 2 {
                        if sign > 0.0 {
                            let off = 0.5 * (y[1] + y[2]);
                            y[1] = off;
                            y[2] = off;
                        } else {
                            let off = 0.5 * (y[2] - y[1]);
                            y[0] = 0.0;
                            y[3] = 0.0;
                            y[1] = -off;
                            y[2] = off;
                        }
                    }
                }
            } else {
                for b in 0..pl {
                    for a in 0..pk {
                        y[a + pk * b] = c[sk + a + ld * (sl + b)];
                    }
                }
                let tk = |a: usize, aa: usize| t[sk + a + ld * (sk + aa)];
                block_pair(pk, pl, tk, |bb, b| tl(b, bb), &mut y, smin);
            }
            for b in 0..pl {
                for a in 0..pk {
                    c[sk + a + ld * (sl + b)] = y[a + pk * b];
                }
            }
            // Rows above block K in column block L: R[0..sk, L] −= T[0..sk, K] Y_KL.
            for b in 0..pl {
                let (tcols, ccols) = (t, &mut *c);
                let ccol = &mut ccols[ld * (sl + b)..ld * (sl + b) + sk];
                for a in 0..pk {
                    let yab = y[a + pk * b];
                    if yab == 0.0 {
                        continue;
                    }
                    let tcol = &tcols[ld * (sk + a)..ld * (sk + a) + sk];
                    for (ci, ti) in ccol.iter_mut().zip(tcol) {
                        *ci -= ti * yab;
                    }
                }
            }
        }
        // Symmetric rank-2 update of the remaining upper triangle C[0..sl, 0..sl]:
        // C(r, j) −= sign·T(r, L) Y(j, L)ᵀ + Y(r, L) T(j, L)ᵀ  for r ≤ j < sl.
        for j in 0..sl {
            for b in 0..pl {
                let col = sl + b;
                let yjb = sign * c[j + ld * col];
                let tjb = t[j + ld * col];
                let (before, after) = c.split_at_mut(ld * col);
                let ycol = &after[..j + 1];
                let tcol = &t[ld * col..ld * col + j + 1];
                let ccol = &mut before[ld * j..ld * j + j + 1];
                for ((ci, ti), yi) in ccol.iter_mut().zip(tcol).zip(ycol) {
                    *ci -= ti * yjb + yi * tjb;
                }
            }
        }
    }
    // Mirror the upper triangle.
    for j in 0..n {
        for i in (j + 1)..n {
            c[i + ld * j] = sign * c[j + ld * i];
        }
        if sign < 0.0 {
            c[j + ld * j] = 0.0;
        }
    }
}

/// Solves `Tₐ Y + Y T_b = C` (`Tₐ` `m×m`, `T_b` `n×n`, both upper quasi-triangular with block
/// starts `ba` / `bb`); `c` (`m×n`) holds `C` on entry and `Y` on exit.
#[allow(clippy::too_many_arguments)]
pub(crate) fn sylvester_tri(
    ta: &[f64],
    m: usize,
    ba: &[usize],
    nba: usize,
    tb: &[f64],
    n: usize,
    bb: &[usize],
    nbb: usize,
    c: &mut [f64],
    smin: f64,
) {
    for lb in 0..nbb {
        let sl = bb[lb];
        let pl = bb[lb + 1] - sl;
        let el = sl + pl;
        let s = |b1: usize, b2: usize| tb[sl + b1 + n * (sl + b2)];
        for kb in (0..nba).rev() {
            let sk = ba[kb];
            let pk = ba[kb + 1] - sk;
            let mut y = [0.0f64; 4];
            for b in 0..pl {
                for a in 0..pk {
                    y[a + pk * b] = c[sk + a + m * (sl + b)];
                }
            }
            let tk = |a: usize, aa: usize| ta[sk + a + m * (sk + aa)];
            block_pair(pk, pl, tk, s, &mut y, smin);
            for b in 0..pl {
                let ccol = &mut c[m * (sl + b)..m * (sl + b + 1)];
                for a in 0..pk {
                    ccol[sk + a] = y[a + pk * b];
                }
                for a in 0..pk {
                    let yab = y[a + pk * b];
                    if yab == 0.0 {
                        continue;
                    }
                    let tcol = &ta[m * (sk + a)..m * (sk + a) + sk];
                    for (ci, ti) in ccol[..sk].iter_mut().zip(tcol) {
                        *ci -= ti * yab;
                    }
                }
            }
        }
        // Later columns: C[:, j] −= Y[:, L] T_b[L, j] for j ≥ el.
        let (done, rest) = c.split_at_mut(m * el);
        for j in el..n {
            let ccol = &mut rest[m * (j - el)..m * (j - el + 1)];
            for b in 0..pl {
                let f = tb[sl + b + n * j];
                if f == 0.0 {
                    continue;
                }
                let ycol = &done[m * (sl + b)..m * (sl + b + 1)];
                for (ci, yi) in ccol.iter_mut().zip(ycol) {
                    *ci -= yi * f;
                }
            }
        }
    }
}

/// Solves the `p×p` system `M x = b` (`p ≤ 4`, `M` column-major with leading dimension 4) by
/// Gaussian elimination with complete pivoting. A pivot smaller than `smin` is replaced by
/// `smin` (so the result stays finite); the return value says whether that happened.
///
/// This is deliberately not the shared partial-pivoting LU of
/// [`crate::linalg::small::lu`]: the Bartels–Stewart block solves follow LAPACK's `dlasy2`,
/// whose complete pivoting and perturbation of tiny pivots to `smin` keep the block solution
/// finite and bounded for nearly singular blocks (close eigenvalue pairs `λ + μ ≈ 0`), where
/// the singularity decision has already been taken from the eigenvalues.
fn solve_small(p: usize, m: &mut [f64; 16], b: &mut [f64; 4], smin: f64) -> bool {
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
