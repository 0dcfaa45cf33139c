//! Rank-revealing factor of a symmetric positive semidefinite matrix by diagonally pivoted
//! Cholesky.
//!
//! For `Q = Qᵀ ⪰ 0` (`n × n`, column-major) the factorization picks the largest remaining
//! diagonal as pivot at each stage and stops once it falls to `rtol · max diag Q` or below:
//!
//! $$ Q \approx L L^\mathsf T, \qquad L \in \mathbb R^{n \times r}, $$
//!
//! with `r` the numerical rank. Rows of `L` come out in the original order, so `L z` with
//! `z ~ N(0, I_r)` samples `N(0, Q)` with only `r` normals.

/// Workspace of the pivoted Cholesky factorization (allocated once for a dimension `n`).
pub(crate) struct PivotedCholesky {
    work: Vec<f64>,
    l: Vec<f64>,
    piv: Vec<usize>,
}

impl PivotedCholesky {
    /// A workspace for `n × n` matrices.
    pub(crate) fn new(n: usize) -> Self {
        Self {
            work: vec![0.0; n * n],
            l: vec![0.0; n * n],
            piv: vec![0; n],
        }
    }

    /// Factors the symmetric PSD column-major `q` into `out` (`n × n`, columns `0..rank`
    /// used, rows in the original order; the rest zeroed); returns the numerical rank (pivots
    /// at or below `rtol · max diag q`, or NaN, end the factorization). Allocates nothing.
    pub(crate) fn factor(&mut self, n: usize, q: &[f64], rtol: f64, out: &mut [f64]) -> usize {
        let (work, l, piv) = (&mut self.work, &mut self.l, &mut self.piv);
        work.copy_from_slice(&q[..n * n]);
        l.fill(0.0);
        for (i, p) in piv.iter_mut().enumerate() {
            *p = i;
        }
        let mut maxdiag = 0.0f64;
        for i in 0..n {
            maxdiag = maxdiag.max(work[i + i * n]);
        }
        let tol = rtol * maxdiag;
        let mut rank = 0;
        for k in 0..n {
            let mut p = k;
            for i in (k + 1)..n {
                if work[i + i * n] > work[p + p * n] {
                    p = i;
                }
            }
            let d = work[p + p * n];
            if d.is_nan() || d <= tol {
                break;
            }
            if p != k {
                for j in 0..n {
                    work.swap(k + j * n, p + j * n);
                }
                for i in 0..n {
                    work.swap(i + k * n, i + p * n);
                }
                for j in 0..k {
                    l.swap(k + j * n, p + j * n);
                }
                piv.swap(k, p);
            }
            let s = d.sqrt();
            l[k + k * n] = s;
            for i in (k + 1)..n {
                l[i + k * n] = work[i + k * n] / s;
            }
            for j in (k + 1)..n {
                let ljk = l[j + k * n];
                for i in (k + 1)..n {
                    work[i + j * n] -= l[i + k * n] * ljk;
                }
            }
            rank = k + 1;
        }
        out[..n * n].fill(0.0);
        for c in 0..rank {
            for i in 0..n {
                out[piv[i] + c * n] = l[i + c * n];
            }
        }
        rank
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pivoted_cholesky_reveals_rank() {
        // Rank-2 3 × 3: v1 v1ᵀ + v2 v2ᵀ.
        let v1 = [1.0, 2.0, 3.0];
        let v2 = [0.0, 1e-3, -1e-3];
        let mut q = vec![0.0; 9];
        for i in 0..3 {
            for j in 0..3 {
                q[i + j * 3] = v1[i] * v1[j] + v2[i] * v2[j];
            }
        }
        let mut fw = PivotedCholesky::new(3);
        let mut l = vec![0.0; 9];
        let r = fw.factor(3, &q, 1e-13, &mut l);
        assert_eq!(r, 2);
        for i in 0..3 {
            for j in 0..3 {
                let s: f64 = (0..r).map(|k| l[i + k * 3] * l[j + k * 3]).sum();
                assert!((s - q[i + j * 3]).abs() < 1e-14, "{i} {j}");
            }
        }
        assert_eq!(fw.factor(3, &[0.0; 9], 1e-13, &mut l), 0);
    }
}
