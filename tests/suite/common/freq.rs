//! Frequency-domain reference for vehicles on profiles at constant speed, independent of any
//! delay model: the exact delays `e^{−iω d_j / v}` enter the input vector.

use faer::Mat;

/// A complex number (just what the reference needs).
#[derive(Clone, Copy)]
pub struct C(pub f64, pub f64);
impl C {
    pub fn add(self, o: C) -> C {
        C(self.0 + o.0, self.1 + o.1)
    }
    pub fn sub(self, o: C) -> C {
        C(self.0 - o.0, self.1 - o.1)
    }
    pub fn mul(self, o: C) -> C {
        C(self.0 * o.0 - self.1 * o.1, self.0 * o.1 + self.1 * o.0)
    }
    pub fn div(self, o: C) -> C {
        let d = o.0 * o.0 + o.1 * o.1;
        C(
            (self.0 * o.0 + self.1 * o.1) / d,
            (self.1 * o.0 - self.0 * o.1) / d,
        )
    }
    pub fn norm2(self) -> f64 {
        self.0 * self.0 + self.1 * self.1
    }
}

/// Solves `(iω I − A) X = B` for the columns of `B` (complex Gaussian elimination with
/// partial pivoting).
pub fn solve(a: &Mat<f64>, rhs: &mut [Vec<C>], omega: f64) {
    let n = a.nrows();
    let mut m: Vec<C> = (0..n * n)
        .map(|k| {
            let (i, j) = (k / n, k % n);
            C(-a[(i, j)], if i == j { omega } else { 0.0 })
        })
        .collect();
    for col in 0..n {
        let piv = (col..n)
            .max_by(|&x, &y| m[x * n + col].norm2().total_cmp(&m[y * n + col].norm2()))
            .unwrap();
        if piv != col {
            for j in 0..n {
                m.swap(col * n + j, piv * n + j);
            }
            for b in rhs.iter_mut() {
                b.swap(col, piv);
            }
        }
        let d = m[col * n + col];
        for i in col + 1..n {
            let f = m[i * n + col].div(d);
            if f.norm2() == 0.0 {
                continue;
            }
            for j in col..n {
                let v = m[col * n + j];
                m[i * n + j] = m[i * n + j].sub(f.mul(v));
            }
            for b in rhs.iter_mut() {
                b[i] = b[i].sub(f.mul(b[col]));
            }
        }
    }
    for b in rhs.iter_mut() {
        for i in (0..n).rev() {
            let mut s = b[i];
            for j in i + 1..n {
                s = s.sub(m[i * n + j].mul(b[j]));
            }
            b[i] = s.div(m[i * n + i]);
        }
    }
}

/// `σ²` of every output row at constant speed `v` for independent profiles `k` of two-sided
/// angular densities `densities[k](Ω)`, read at `offsets` and mixed into `C = mix.len()`
/// channels per point (`u_{jc} = Σ_k mix[c][k] u_k(x − d_j)`, inputs ordered `j C + c`):
/// `Σ_k 2 ∫_0^∞ |c_x (iωI − A)⁻¹ E ρ_k + c_r ρ_k|² S_k(ω/v)/v dω`,
/// `ρ_k = [mix[c][k] e^{−iωd_j/v}; iω (…)]`, on a log grid of `n` points over
/// `[10⁻⁴, 10⁶]` rad/s (trapezoid in ln ω).
#[allow(clippy::too_many_arguments)]
pub fn output_variances(
    a: &Mat<f64>,
    e: &Mat<f64>,
    rows: &[(String, Vec<f64>)],
    offsets: &[f64],
    mix: &[Vec<f64>],
    densities: &[&dyn Fn(f64) -> f64],
    v: f64,
    n: usize,
) -> Vec<f64> {
    let (nx, np, nc, nk) = (a.nrows(), offsets.len(), mix.len(), densities.len());
    let p = np * nc;
    let (lo, hi) = (1e-4f64.ln(), 1e6f64.ln());
    let dl = (hi - lo) / n as f64;
    let mut out = vec![0.0; rows.len()];
    for step in 0..=n {
        let w = (lo + step as f64 * dl).exp();
        let weight = if step == 0 || step == n { 0.5 } else { 1.0 } * dl * w;
        let rhos: Vec<Vec<C>> = (0..nk)
            .map(|k| {
                let mut rho = vec![C(0.0, 0.0); 2 * p];
                for j in 0..np {
                    let ph = -w * offsets[j] / v;
                    for c in 0..nc {
                        let r = C(mix[c][k] * ph.cos(), mix[c][k] * ph.sin());
                        rho[j * nc + c] = r;
                        rho[p + j * nc + c] = C(0.0, w).mul(r);
                    }
                }
                rho
            })
            .collect();
        let mut xs: Vec<Vec<C>> = rhos
            .iter()
            .map(|rho| {
                (0..nx)
                    .map(|i| {
                        (0..2 * p)
                            .fold(C(0.0, 0.0), |acc, j| acc.add(C(e[(i, j)], 0.0).mul(rho[j])))
                    })
                    .collect()
            })
            .collect();
        solve(a, &mut xs, w);
        for k in 0..nk {
            let s = densities[k](w / v) / v;
            for (o, (_, row)) in rows.iter().enumerate() {
                let mut y = C(0.0, 0.0);
                for i in 0..nx {
                    y = y.add(C(row[i], 0.0).mul(xs[k][i]));
                }
                for j in 0..2 * p {
                    y = y.add(C(row[nx + j], 0.0).mul(rhos[k][j]));
                }
                out[o] += 2.0 * weight * y.norm2() * s;
            }
        }
    }
    out
}
