//! Direct solve of `A X + X Aᵀ = C` (the operator of [`super::Lyapunov`] with the known term on
//! the right; the caller supplies the sign) for small `n` on the `n(n+1)/2` symmetric unknowns.
//!
//! The Lyapunov operator `L(X) = A X + X Aᵀ` maps symmetric matrices to symmetric ones and
//! skew-symmetric matrices to skew-symmetric ones. Writing `C = S + K` (symmetric plus skew
//! part), `X = L⁻¹(S) + L⁻¹(K)`, and each part is a dense linear system of `n(n+1)/2`
//! (respectively `n(n−1)/2`) unknowns, the upper triangle of `X`, solved by LU with partial
//! pivoting. For `n ≤ 8` this is cheaper than a Schur decomposition; see the crossover in
//! [`super::DIRECT_AUTO_MAX`]. The skew system is only factored when a non-symmetric `C`
//! actually arrives.

use crate::linalg::small::{LuInfo, by_size, lu_factor, lu_solve, simd};

/// Position of the symmetric unknown `X(i, j)`, `i ≤ j`, in packed upper storage.
#[inline(always)]
const fn sym_index(i: usize, j: usize) -> usize {
    j * (j + 1) / 2 + i
}

/// Position of the skew unknown `X(i, j)`, `i < j`.
#[inline(always)]
const fn skew_index(i: usize, j: usize) -> usize {
    j * (j.wrapping_sub(1)) / 2 + i
}

/// Builds the `m×m` matrix (`m = n(n+1)/2`) of `L` on symmetric matrices.
#[inline(always)]
fn build_sym(a: &[f64], n: usize, mat: &mut [f64]) {
    let m = n * (n + 1) / 2;
    let mat = &mut mat[..m * m];
    let a = &a[..n * n];
    mat.fill(0.0);
    for j in 0..n {
        for i in 0..=j {
            let row = sym_index(i, j);
            for k in 0..n {
                // (A X)(i, j) = Σ_k A(i, k) X(k, j)
                let col = if k <= j {
                    sym_index(k, j)
                } else {
                    sym_index(j, k)
                };
                mat[row + m * col] += a[i + n * k];
                // (X Aᵀ)(i, j) = Σ_k X(i, k) A(j, k)
                let col = if i <= k {
                    sym_index(i, k)
                } else {
                    sym_index(k, i)
                };
                mat[row + m * col] += a[j + n * k];
            }
        }
    }
}

/// Builds the `m×m` matrix (`m = n(n−1)/2`) of `L` on skew-symmetric matrices.
#[inline(always)]
fn build_skew(a: &[f64], n: usize, mat: &mut [f64]) {
    let m = n * n.saturating_sub(1) / 2;
    let mat = &mut mat[..m * m];
    mat.fill(0.0);
    for j in 0..n {
        for i in 0..j {
            let row = skew_index(i, j);
            for k in 0..n {
                // X(k, j): +X[k<j], −X[j<k], 0 on the diagonal.
                if k < j {
                    mat[row + m * skew_index(k, j)] += a[i + n * k];
                } else if k > j {
                    mat[row + m * skew_index(j, k)] -= a[i + n * k];
                }
                // X(i, k)
                if i < k {
                    mat[row + m * skew_index(i, k)] += a[j + n * k];
                } else if k < i {
                    mat[row + m * skew_index(k, i)] -= a[j + n * k];
                }
            }
        }
    }
}

/// Factors the symmetric system for `A` (`n×n` column-major); `N = 0` stands for "size
/// known only at run time" (taken from `a.len()`).
#[inline(always)]
fn factor_sym_with<const N: usize>(a: &[f64], mat: &mut [f64], piv: &mut [usize]) -> LuInfo {
    let n = if N == 0 { a.len().isqrt() } else { N };
    build_sym(a, n, mat);
    lu_factor::<0>(n * (n + 1) / 2, mat, piv)
}

#[inline(always)]
fn solve_sym_with<const N: usize>(mat: &[f64], piv: &[usize], rhs: &mut [f64], n: usize) {
    let n = if N == 0 { n } else { N };
    lu_solve::<0>(n * (n + 1) / 2, mat, piv, rhs, 1);
}

fn factor_sym(a: &[f64], mat: &mut [f64], piv: &mut [usize], n: usize) -> LuInfo {
    simd::dispatch(
        #[inline(always)]
        || by_size!(n, N => factor_sym_with::<N>(a, mat, piv)),
    )
}

fn solve_sym(mat: &[f64], piv: &[usize], rhs: &mut [f64], n: usize) {
    simd::dispatch(
        #[inline(always)]
        || by_size!(n, N => solve_sym_with::<N>(mat, piv, rhs, n)),
    )
}

/// Workspace of the direct path.
#[derive(Clone, Debug)]
pub(crate) struct Direct {
    n: usize,
    a: Vec<f64>,
    sym: Vec<f64>,
    sym_piv: Vec<usize>,
    skew: Vec<f64>,
    skew_piv: Vec<usize>,
    skew_ready: bool,
    rhs: Vec<f64>,
}

impl Direct {
    pub(crate) fn new(n: usize) -> Self {
        let ms = n * (n + 1) / 2;
        let mk = n * n.saturating_sub(1) / 2;
        Self {
            n,
            a: vec![0.0; n * n],
            sym: vec![0.0; ms * ms],
            sym_piv: vec![0; ms],
            skew: vec![0.0; mk * mk],
            skew_piv: vec![0; mk],
            skew_ready: false,
            rhs: vec![0.0; ms],
        }
    }

    /// The copy of `A` the factors belong to (filled by the caller before [`Direct::factor`]).
    pub(crate) fn a_mut(&mut self) -> &mut [f64] {
        &mut self.a
    }

    pub(crate) fn a(&self) -> &[f64] {
        &self.a
    }

    /// Factors the symmetric system.
    pub(crate) fn factor(&mut self) -> LuInfo {
        self.skew_ready = false;
        factor_sym(&self.a, &mut self.sym, &mut self.sym_piv, self.n)
    }

    /// Whether the skew system is factored.
    pub(crate) fn skew_ready(&self) -> bool {
        self.skew_ready
    }

    /// Factors the skew system.
    pub(crate) fn factor_skew(&mut self) -> LuInfo {
        let n = self.n;
        let m = n * n.saturating_sub(1) / 2;
        build_skew(&self.a, n, &mut self.skew);
        let info = lu_factor::<0>(m, &mut self.skew, &mut self.skew_piv);
        self.skew_ready = true;
        info
    }

    /// Solves for the symmetric part: reads the upper triangle of `c` (`n×n` column-major)
    /// and writes the full symmetric solution into `x`.
    pub(crate) fn solve_sym(&mut self, c: &[f64], x: &mut [f64]) {
        let n = self.n;
        for j in 0..n {
            for i in 0..=j {
                self.rhs[sym_index(i, j)] = c[i + n * j];
            }
        }
        solve_sym(&self.sym, &self.sym_piv, &mut self.rhs, n);
        for j in 0..n {
            for i in 0..=j {
                let v = self.rhs[sym_index(i, j)];
                x[i + n * j] = v;
                x[j + n * i] = v;
            }
        }
    }

    /// Solves for the skew part (requires [`Direct::factor_skew`]): reads the strict upper
    /// triangle of `k` and adds the skew solution to `x`.
    pub(crate) fn add_solve_skew(&mut self, k: &[f64], x: &mut [f64]) {
        let n = self.n;
        let m = n * n.saturating_sub(1) / 2;
        for j in 0..n {
            for i in 0..j {
                self.rhs[skew_index(i, j)] = k[i + n * j];
            }
        }
        lu_solve::<0>(m, &self.skew, &self.skew_piv, &mut self.rhs, 1);
        for j in 0..n {
            for i in 0..j {
                let v = self.rhs[skew_index(i, j)];
                x[i + n * j] += v;
                x[j + n * i] -= v;
            }
        }
    }
}
