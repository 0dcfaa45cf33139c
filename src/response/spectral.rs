//! Stationary spectral moments, frequency response and output PSD of a system frozen at one
//! time.

use super::moments::{FEEDTHROUGH_RTOL, feedthrough, variance};
use crate::covariance::stationary_covariance_of;
use crate::error::{Error, Result};
use crate::{LinearSystem, SystemMatrices, check};
use faer::{Mat, c64};
use std::f64::consts::PI;

/// The one-sided spectral moments `λ_j = ∫₀^∞ ω^j G(ω) dω` of an output (`G = 2S`, `S` the
/// two-sided PSD per rad/s), `λ₄ = None` where it is infinite.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpectralMoments {
    /// `λ₀ = σ_x²`.
    pub l0: f64,
    /// `λ₁` (needs the Hilbert transform of the output).
    pub l1: f64,
    /// `λ₂ = σ_ẋ²`.
    pub l2: f64,
    /// `λ₄ = σ_ẍ²`, `None` when the output is fewer than three integrations from the noise.
    pub l4: Option<f64>,
}

impl SpectralMoments {
    /// Moments given by value (for instance from a measured spectrum).
    ///
    /// # Errors
    /// [`Error::Negative`] / [`Error::NonFinite`] for a negative or non-finite moment, and
    /// [`Error::OutOfRange`] if `λ₁² > λ₀ λ₂` or `λ₂² > λ₀ λ₄` (Cauchy–Schwarz, checked as
    /// `λ₁ ≤ √λ₀ √λ₂`: no product of moments, which would over- or underflow).
    pub fn new(l0: f64, l1: f64, l2: f64, l4: Option<f64>) -> Result<Self> {
        check::non_negative("spectral moment λ₀", l0)?;
        check::non_negative("spectral moment λ₁", l1)?;
        check::non_negative("spectral moment λ₂", l2)?;
        if let Some(l4) = l4 {
            check::non_negative("spectral moment λ₄", l4)?;
            let max = l0.sqrt() * l4.sqrt();
            if l2 > max * (1.0 + 1e-12) {
                return Err(Error::OutOfRange {
                    what: "spectral moment λ₂ (must satisfy λ₂² ≤ λ₀λ₄)",
                    value: l2,
                    min: 0.0,
                    max,
                });
            }
        }
        let max = l0.sqrt() * l2.sqrt();
        if l1 > max * (1.0 + 1e-12) {
            return Err(Error::OutOfRange {
                what: "spectral moment λ₁ (must satisfy λ₁² ≤ λ₀λ₂)",
                value: l1,
                min: 0.0,
                max,
            });
        }
        Ok(Self { l0, l1, l2, l4 })
    }

    /// Vanmarcke's bandwidth `q = √(1 − λ₁²/(λ₀λ₂))` (0 for a deterministic output), with
    /// `λ₁/√(λ₀λ₂) = (λ₁/√λ₀)/√λ₂` (no product of moments: any finite moments).
    pub fn q(&self) -> f64 {
        if self.l0 > 0.0 && self.l2 > 0.0 {
            let a1 = self.l1 / self.l0.sqrt() / self.l2.sqrt();
            (1.0 - a1 * a1).max(0.0).sqrt()
        } else {
            0.0
        }
    }

    /// Mean zero up-crossing rate `ν₀⁺ = √(λ₂/λ₀)/(2π)` (0 for a deterministic output; as
    /// `√λ₂/√λ₀` where the quotient `λ₂/λ₀` is not a normal number).
    pub fn zero_upcrossing_rate(&self) -> f64 {
        if self.l0 > 0.0 {
            let ratio = self.l2 / self.l0;
            let root = if ratio.is_normal() || self.l2 == 0.0 {
                ratio.sqrt()
            } else {
                self.l2.sqrt() / self.l0.sqrt()
            };
            root / (2.0 * PI)
        } else {
            0.0
        }
    }
}

/// `x` as a complex number.
fn cx(re: f64) -> c64 {
    c64::new(re, 0.0)
}

/// Solves `M x = r` in place (Gaussian elimination with partial pivoting, `M` row-major
/// `n × n`); returns the smallest pivot magnitude relative to the largest entry.
pub(crate) fn complex_solve(mut m: Vec<c64>, n: usize, rhs: &mut [Vec<c64>]) -> f64 {
    let scale = m.iter().fold(0.0f64, |s, z| s.max(z.norm()));
    let mut min_pivot = f64::INFINITY;
    for col in 0..n {
        let p = (col..n)
            .max_by(|&a, &b| m[a * n + col].norm().total_cmp(&m[b * n + col].norm()))
            .unwrap_or(col);
        if p != col {
            for j in 0..n {
                m.swap(p * n + j, col * n + j);
            }
            for r in rhs.iter_mut() {
                r.swap(p, col);
            }
        }
        let piv = m[col * n + col];
        min_pivot = min_pivot.min(piv.norm() / scale.max(f64::MIN_POSITIVE));
        if piv.norm() == 0.0 {
            continue;
        }
        for i in col + 1..n {
            let f = m[i * n + col] / piv;
            if f.norm() != 0.0 {
                for j in col..n {
                    let v = m[col * n + j];
                    m[i * n + j] -= f * v;
                }
                for r in rhs.iter_mut() {
                    let v = r[col];
                    r[i] -= f * v;
                }
            }
        }
    }
    for r in rhs.iter_mut() {
        for i in (0..n).rev() {
            let mut s = r[i];
            for j in i + 1..n {
                s -= m[i * n + j] * r[j];
            }
            r[i] = s / m[i * n + i];
        }
    }
    min_pivot
}

/// Frequency response of the output row `c` of `system` frozen at `t` to each noise input:
/// `H_c(ω) = c (iωI − A)⁻¹ B` (length `m`).
///
/// # Errors
/// [`Error::DimensionMismatch`] for a row of the wrong length, [`Error::NonFinite`] for a
/// non-finite `ω` or `t`, [`Error::Singular`] if `iω` is an eigenvalue of `A`, and the
/// system's evaluation errors.
pub fn frequency_response<S: LinearSystem + ?Sized>(
    system: &S,
    t: f64,
    c: &[f64],
    omega: f64,
) -> Result<Vec<c64>> {
    let mut m = frozen(system, t, c)?;
    check::finite("frequency ω", omega)?;
    response_at(&mut m, c, omega)
}

fn frozen<S: LinearSystem + ?Sized>(system: &S, t: f64, c: &[f64]) -> Result<SystemMatrices> {
    check::finite("time t", t)?;
    check_row(system.state_dim(), c)?;
    let mut m = SystemMatrices::for_system(system)?;
    m.evaluate(system, t)?;
    Ok(m)
}

/// An output row of length `n` with finite entries.
fn check_row(n: usize, c: &[f64]) -> Result<()> {
    if c.len() != n {
        return Err(Error::DimensionMismatch {
            what: "output row c",
            expected: (1, n),
            found: (1, c.len()),
        });
    }
    for (j, &v) in c.iter().enumerate() {
        if !v.is_finite() {
            return Err(Error::NonFinite {
                what: "output row c",
                row: 0,
                col: j,
                value: v,
            });
        }
    }
    Ok(())
}

fn response_at(m: &mut SystemMatrices, c: &[f64], omega: f64) -> Result<Vec<c64>> {
    let n = c.len();
    // z solves (iωI − A)ᵀ z = cᵀ, so zᵀ = c (iωI − A)⁻¹.
    let mat: Vec<c64> = (0..n * n)
        .map(|k| {
            let (i, j) = (k / n, k % n);
            let d = if i == j {
                c64::new(0.0, omega)
            } else {
                cx(0.0)
            };
            d - cx(m.a[(j, i)])
        })
        .collect();
    let mut rhs = vec![c.iter().map(|&v| cx(v)).collect::<Vec<_>>()];
    let piv = complex_solve(mat, n, &mut rhs);
    if piv < 1e-14 {
        return Err(Error::Singular {
            what: "iωI − A of the frequency response",
            col: 0,
            pivot: piv,
            hint: "iω is (nearly) an eigenvalue of A: the undamped system resonates there; add damping or move ω",
        });
    }
    let z = &rhs[0];
    Ok((0..m.b.ncols())
        .map(|j| (0..n).map(|i| z[i] * m.b[(i, j)]).sum())
        .collect())
}

/// Two-sided power spectral density (per rad/s) of the output row `c` of `system` frozen at
/// `t`: `S(ω) = H_c(ω) W H_c(ω)* / (2π)`, so that `σ_x² = ∫_{−∞}^{∞} S dω` (the crate's
/// convention `E[w wᵀ] = W δ`, `W = 2π S₀` for a white noise of two-sided PSD `S₀`). The
/// one-sided PSD is `G(ω) = 2 S(ω)`, `ω ≥ 0`.
///
/// # Errors
/// As [`frequency_response`].
pub fn output_psd<S: LinearSystem + ?Sized>(
    system: &S,
    t: f64,
    c: &[f64],
    omega: f64,
) -> Result<f64> {
    let mut m = frozen(system, t, c)?;
    check::finite("frequency ω", omega)?;
    let h = response_at(&mut m, c, omega)?;
    let mut s = 0.0;
    for i in 0..h.len() {
        for j in 0..h.len() {
            s += (h[i] * h[j].conj()).re * m.w[(i, j)];
        }
    }
    Ok(s / (2.0 * PI))
}

/// Stationary spectral moments of the output row `c` (constant) of `system` frozen at `t`:
/// `λ₀, λ₂, λ₄` from the stationary covariance, `λ₁` from the eigen-decomposition closed form
/// (see the [module docs](super)).
///
/// # Errors
/// [`Error::Unstable`] if `A(t)` is not stable, [`Error::NoDerivative`] if `c B ≠ 0` (then
/// `λ₁` and `λ₂` are infinite; append a filter), [`Error::IllConditioned`] if `A` is (nearly)
/// defective, [`Error::NoConvergence`] if the eigen-decomposition fails,
/// [`Error::InvalidVariance`] (output 0) if `λ₀`, `λ₂` or `λ₄` (quadratic forms of the
/// stationary covariance) is NaN, infinite or negative beyond the round-off
/// `8 n ε Σ|u_i K_ij u_j|` (within it, 0), and the errors of [`stationary_covariance`](crate::covariance::stationary_covariance).
pub fn spectral_moments<S: LinearSystem + ?Sized>(
    system: &S,
    t: f64,
    c: &[f64],
) -> Result<SpectralMoments> {
    check::finite("time t", t)?;
    check_row(system.state_dim(), c)?;
    FrozenSpectra::new(system, t)?.moments(c)
}

/// What the spectral moments of every output row share at one time: the system frozen at
/// `t`, its stationary covariance and the eigen-decomposition part of `λ₁`
/// (`P_jk = M_jk I_jk`, see [`lambda1_basis`]). One analysis serves any number of rows
/// (the reliability recorder's requests under [`Bandwidth::Frozen`](super::Bandwidth)).
pub(crate) struct FrozenSpectra {
    t: f64,
    m: SystemMatrices,
    k: Mat<f64>,
    /// The eigen-decomposition part of `λ₁`, or why it failed (reported only to a row that
    /// has a derivative, as [`spectral_moments`] does).
    basis: Result<Lambda1Basis>,
}

/// `V` (row-major), `P_jk = M_jk I_jk` and the condition estimate of `V`.
struct Lambda1Basis {
    v: Vec<c64>,
    p: Vec<c64>,
    condition: f64,
}

impl FrozenSpectra {
    /// The analysis of `system` frozen at `t`.
    ///
    /// # Errors
    /// The system's evaluation errors and those of [`stationary_covariance`](crate::covariance::stationary_covariance).
    pub(crate) fn new<S: LinearSystem + ?Sized>(system: &S, t: f64) -> Result<Self> {
        check::finite("time t", t)?;
        let mut m = SystemMatrices::for_system(system)?;
        m.evaluate(system, t)?;
        let k = stationary_covariance_of(&m)?;
        let basis = lambda1_basis(&m);
        Ok(Self { t, m, k, basis })
    }

    /// The spectral moments of the output row `c` (errors as [`spectral_moments`]).
    pub(crate) fn moments(&self, c: &[f64]) -> Result<SpectralMoments> {
        let (m, t) = (&self.m, self.t);
        let ft = feedthrough(c, m.b.as_ref(), m.w.as_ref());
        if ft > FEEDTHROUGH_RTOL {
            return Err(Error::NoDerivative {
                what: "spectral moments λ₁, λ₂ of the output (ẋ = c A y)",
                order: 1,
                feedthrough: ft,
            });
        }
        let n = c.len();
        let row_a = |r: &[f64]| -> Vec<f64> {
            (0..n)
                .map(|j| (0..n).map(|i| r[i] * m.a[(i, j)]).sum())
                .collect()
        };
        let d1 = row_a(c);
        let d2 = row_a(&d1);
        // A variance below zero beyond round-off is an error (the stationary covariance is
        // not positive semidefinite in that direction), within it 0.
        let k = self.k.as_ref();
        let l0 = variance(c, k, 0, t)?;
        let l2 = variance(&d1, k, 0, t)?;
        let l4 = if feedthrough(&d1, m.b.as_ref(), m.w.as_ref()) <= FEEDTHROUGH_RTOL {
            Some(variance(&d2, k, 0, t)?)
        } else {
            None
        };
        let basis = self.basis.as_ref().map_err(Clone::clone)?;
        let (l1, magnitude) = basis.lambda1(c);
        let l1 = within_bounds(l1, l0.sqrt() * l2.sqrt(), basis.condition, magnitude, n)?;
        Ok(SpectralMoments { l0, l1, l2, l4 })
    }
}

/// `λ₁` checked against `0 ≤ λ₁ ≤ √(λ₀λ₂)` (the one-sided spectrum is non-negative;
/// Cauchy–Schwarz). The closed form sums complex terms of magnitude up to `Σ|·|/π` in a basis
/// of condition `κ(V)`, so its round-off is about `16 n ε κ(V) Σ|·|/π` (plus `8 n ε √(λ₀λ₂)`
/// for the bound itself): within that allowance an excess is round-off and the value is the
/// bound; beyond it the eigen-decomposition is not accurate enough for `λ₁`.
fn within_bounds(l1: f64, bound: f64, condition: f64, magnitude: f64, n: usize) -> Result<f64> {
    let eps = f64::EPSILON;
    let nf = n as f64;
    let allowance = 16.0 * nf * eps * condition * magnitude / PI + 8.0 * nf * eps * bound;
    if !l1.is_finite() || l1 < -allowance || l1 > bound + allowance {
        return Err(Error::IllConditioned {
            what: "λ₁ from the eigen-decomposition of A (outside 0 ≤ λ₁ ≤ √(λ₀λ₂) beyond its round-off)",
            condition,
            hint: "the eigenvector basis of A is too ill-conditioned for λ₁; rescale the states or integrate the output PSD numerically",
        });
    }
    Ok(l1.clamp(0.0, bound))
}

/// The part of `λ₁ = (1/π) Re Σ_{jk} u_j M_jk ū_k I_jk` (`u = cV`, `M = V⁻¹ Q V⁻*`,
/// `I_jk = −[a Log(ia) + b̄ Log(−i b̄)]/(a + b̄)` with `a = λ_j`, `b = λ_k`) that does not
/// depend on the row: `V`, `P_jk = M_jk I_jk` and the condition estimate of `V`.
fn lambda1_basis(m: &SystemMatrices) -> Result<Lambda1Basis> {
    let n = m.a.nrows();
    let eig = m.a.eigen().map_err(|_| Error::NoConvergence {
        what: "eigen-decomposition of A for λ₁",
        iterations: 0,
        hint: "A may contain extreme values; rescale the model",
    })?;
    let v = eig.U();
    let s = eig.S();
    let lam: Vec<c64> = (0..n).map(|j| s[j]).collect();
    // V⁻¹ Q: solve V X = Q column by column; then M = X V⁻* from (V X*ᵀ… ) by a second solve.
    let vmat: Vec<c64> = (0..n * n).map(|k| v[(k / n, k % n)]).collect();
    let mut cols: Vec<Vec<c64>> = (0..n)
        .map(|j| (0..n).map(|i| cx(m.q[(i, j)])).collect())
        .collect();
    let piv = complex_solve(vmat.clone(), n, &mut cols);
    let vnorm = vmat.iter().fold(0.0f64, |s, z| s.max(z.norm()));
    let condition = 1.0 / piv.max(f64::MIN_POSITIVE);
    if condition.is_nan() || condition >= 1e10 || vnorm == 0.0 {
        return Err(Error::IllConditioned {
            what: "λ₁ from the eigen-decomposition of A",
            condition,
            hint: "A is defective or nearly so (e.g. a critically damped mode); perturb the damping slightly or integrate the output PSD numerically",
        });
    }
    // X = V⁻¹ Q (cols[j] is column j). M = X V⁻* ⇔ V Mᴴ = Xᴴ: solve for the columns of Mᴴ.
    let mut xh: Vec<Vec<c64>> = (0..n)
        .map(|j| (0..n).map(|i| cols[i][j].conj()).collect())
        .collect();
    complex_solve(vmat.clone(), n, &mut xh);
    // xh[j][i] = (Mᴴ)_{ij} ⇒ M_{ji} = conj(xh[j][i]).
    let i1 = c64::new(0.0, 1.0);
    let mut p = vec![cx(0.0); n * n];
    for j in 0..n {
        for k in 0..n {
            let a = lam[j];
            let bb = lam[k].conj();
            let ijk = -(a * (i1 * a).ln() + bb * (-i1 * bb).ln()) / (a + bb);
            p[j * n + k] = xh[j][k].conj() * ijk;
        }
    }
    Ok(Lambda1Basis {
        v: vmat,
        p,
        condition,
    })
}

impl Lambda1Basis {
    /// `λ₁` of the row `c` and `Σ_{jk} |u_j P_jk ū_k|` (for the round-off allowance).
    fn lambda1(&self, c: &[f64]) -> (f64, f64) {
        let n = c.len();
        let u: Vec<c64> = (0..n)
            .map(|j| (0..n).map(|i| self.v[i * n + j] * c[i]).sum())
            .collect();
        let mut sum = cx(0.0);
        let mut magnitude = 0.0;
        for j in 0..n {
            for k in 0..n {
                let term = u[j] * self.p[j * n + k] * u[k].conj();
                sum += term;
                magnitude += term.norm();
            }
        }
        (sum.re / PI, magnitude)
    }
}

#[cfg(test)]
mod tests {
    use super::within_bounds;
    use crate::Error;

    #[test]
    fn lambda1_bounds_allow_round_off_and_refuse_more() {
        // Inside: unchanged.
        assert_eq!(within_bounds(0.7, 1.0, 10.0, 2.0, 4).unwrap(), 0.7);
        // Round-off beyond either bound: the bound.
        let allowance = 16.0 * 4.0 * f64::EPSILON * 10.0 * 2.0 / std::f64::consts::PI;
        assert_eq!(
            within_bounds(1.0 + 0.5 * allowance, 1.0, 10.0, 2.0, 4).unwrap(),
            1.0
        );
        assert_eq!(
            within_bounds(-0.5 * allowance, 1.0, 10.0, 2.0, 4).unwrap(),
            0.0
        );
        // Beyond round-off, or not finite: an error, never a clamped value.
        for bad in [1.0 + 1e-9, -1e-9, f64::NAN, f64::INFINITY] {
            assert!(matches!(
                within_bounds(bad, 1.0, 10.0, 2.0, 4),
                Err(Error::IllConditioned { .. })
            ));
        }
        // The allowance grows with the condition of the eigenvector basis.
        assert_eq!(within_bounds(1.0 + 1e-9, 1.0, 1e8, 2.0, 4).unwrap(), 1.0);
    }
}
