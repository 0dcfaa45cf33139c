//! Output rows, their time derivatives, and the second moments of an output and its
//! derivatives read from the state covariance.

use crate::error::{Error, Result};
use crate::{LinearSystem, OutputMap, SystemMatrices, check};
use faer::{Col, Mat, MatRef};

/// Relative feedthrough `|row · B W^{1/2}|` below which a row counts as not seeing the noise.
pub const FEEDTHROUGH_RTOL: f64 = 1e-8;

/// An output `x = c(t) y` at one time with the rows of its derivatives:
/// `ẋ = d₁ y + c f` with `d₁ = c A + ċ` (when `c B = 0`) and `ẍ = d₂ y + …` with
/// `d₂ = d₁ A + ḋ₁` (when also `d₁ B = 0`).
#[derive(Clone, Debug, PartialEq)]
pub struct OutputRows {
    /// Time the rows belong to.
    pub t: f64,
    /// The output row `c(t)`.
    pub c: Vec<f64>,
    /// `d₁ = c A + ċ`, or the error that says why the derivative does not exist.
    pub d1: Result<Vec<f64>>,
    /// `d₂ = d₁ A + ḋ₁`, or the error that says why the second derivative does not exist.
    pub d2: Result<Vec<f64>>,
    /// `c f(t)`: the forcing's direct contribution to the mean rate `ṁ`.
    pub cf: f64,
}

/// Second moments of an output and its derivatives at one time (central moments: the mean is
/// removed).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OutputMoments {
    /// `σ_x = √(c K cᵀ)`.
    pub sigma_x: f64,
    /// `σ_ẋ = √(d₁ K d₁ᵀ)`.
    pub sigma_dx: f64,
    /// `ρ = c K d₁ᵀ / (σ_x σ_ẋ)`; 0 when either standard deviation is 0.
    pub rho: f64,
    /// `σ_ẍ = √(d₂ K d₂ᵀ)`, `None` where the second derivative does not exist.
    pub sigma_ddx: Option<f64>,
}

/// Central-difference step for the time derivative of time-dependent rows and matrices.
fn fd_step(t: f64) -> f64 {
    1e-4 * t.abs().max(1.0)
}

/// Relative feedthrough of `row` into the noise: `√(row Q rowᵀ) / √(Σ_j (Σ_i |row_i B_ij|)² W_jj)`.
pub(crate) fn feedthrough(row: &[f64], m: &SystemMatrices) -> f64 {
    let n = row.len();
    let mut num = 0.0;
    for i in 0..n {
        for j in 0..n {
            num += row[i] * m.q[(i, j)] * row[j];
        }
    }
    let mut den = 0.0;
    for j in 0..m.b.ncols() {
        let a: f64 = (0..n).map(|i| (row[i] * m.b[(i, j)]).abs()).sum();
        den += a * a * m.w[(j, j)];
    }
    if den <= 0.0 {
        0.0
    } else {
        num.max(0.0).sqrt() / den.sqrt()
    }
}

fn row_times(row: &[f64], a: MatRef<'_, f64>) -> Vec<f64> {
    let n = row.len();
    (0..n)
        .map(|j| (0..n).map(|i| row[i] * a[(i, j)]).sum())
        .collect()
}

/// Evaluates `c(t)` for row `index` of `outputs`.
fn output_row<O: OutputMap + ?Sized>(outputs: &O, index: usize, n: usize, t: f64) -> Vec<f64> {
    let mut c = Mat::zeros(outputs.output_dim(), n);
    outputs.output_into(t, c.as_mut());
    (0..n).map(|j| c[(index, j)]).collect()
}

/// `d₁(t) = c(t) A(t) + ċ(t)` (ċ by central differences when the map is not constant).
fn first_row<S, O>(
    system: &S,
    outputs: &O,
    index: usize,
    t: f64,
    m: &mut SystemMatrices,
) -> Result<Vec<f64>>
where
    S: LinearSystem + ?Sized,
    O: OutputMap + ?Sized,
{
    let n = system.state_dim();
    m.evaluate(system, t)?;
    let c = output_row(outputs, index, n, t);
    let mut d = row_times(&c, m.a.as_ref());
    if !outputs.is_output_constant() {
        let h = fd_step(t);
        let cp = output_row(outputs, index, n, t + h);
        let cm = output_row(outputs, index, n, t - h);
        for j in 0..n {
            d[j] += (cp[j] - cm[j]) / (2.0 * h);
        }
    }
    Ok(d)
}

impl OutputRows {
    /// The rows of output `index` of `outputs` (a constant matrix or any [`OutputMap`]) for
    /// `system` at time `t`. Time derivatives of `c(t)` and `A(t)` are taken by central
    /// differences (step `10⁻⁴ max(1, |t|)`, error `O(h²)`) only when the map or the system is
    /// not constant; for constant ones the rows are exact.
    ///
    /// # Errors
    /// [`Error::OutOfRange`] for an `index` beyond the outputs,
    /// [`Error::DimensionMismatch`] if the map's column count is not the state dimension,
    /// [`Error::NonFinite`] for a non-finite `t`, and the system's evaluation errors. A
    /// missing derivative is not an error here: it is stored in [`d1`](Self::d1) /
    /// [`d2`](Self::d2) as [`Error::NoDerivative`].
    pub fn new<S, O>(system: &S, outputs: &O, index: usize, t: f64) -> Result<Self>
    where
        S: LinearSystem + ?Sized,
        O: OutputMap + ?Sized,
    {
        check::finite("time t", t)?;
        let n = system.state_dim();
        crate::system::output_columns("output map C", outputs, n)?;
        if index >= outputs.output_dim() {
            return Err(Error::OutOfRange {
                what: "output index",
                value: index as f64,
                min: 0.0,
                max: outputs.output_dim() as f64 - 1.0,
            });
        }
        let mut m = SystemMatrices::for_system(system)?;
        m.evaluate(system, t)?;
        let c = output_row(outputs, index, n, t);
        check::finite_col("output row c", Col::from_fn(n, |j| c[j]).as_ref())?;
        let mut f = Col::zeros(n);
        system.forcing_into(t, f.as_mut());
        let cf: f64 = (0..n).map(|j| c[j] * f[j]).sum();
        let ft1 = feedthrough(&c, &m);
        let d1 = if ft1 > FEEDTHROUGH_RTOL {
            Err(Error::NoDerivative {
                what: "output derivative ẋ = (c A + ċ) y",
                order: 1,
                feedthrough: ft1,
            })
        } else {
            first_row(system, outputs, index, t, &mut m)
        };
        let d2 = match &d1 {
            Err(e) => Err(e.clone()),
            Ok(d) => {
                m.evaluate(system, t)?;
                let ft2 = feedthrough(d, &m);
                if ft2 > FEEDTHROUGH_RTOL {
                    Err(Error::NoDerivative {
                        what: "output second derivative ẍ = (d₁ A + ḋ₁) y",
                        order: 2,
                        feedthrough: ft2,
                    })
                } else {
                    let mut d2 = row_times(d, m.a.as_ref());
                    if !(outputs.is_output_constant() && system.is_time_invariant()) {
                        let h = fd_step(t);
                        let dp = first_row(system, outputs, index, t + h, &mut m)?;
                        let dm = first_row(system, outputs, index, t - h, &mut m)?;
                        for j in 0..n {
                            d2[j] += (dp[j] - dm[j]) / (2.0 * h);
                        }
                    }
                    Ok(d2)
                }
            }
        };
        Ok(Self { t, c, d1, d2, cf })
    }

    /// The rows of a constant output row `c` (length `n`) at time `t`; as [`new`](Self::new).
    ///
    /// # Errors
    /// As [`new`](Self::new), and [`Error::DimensionMismatch`] for a row of the wrong length.
    pub fn constant<S: LinearSystem + ?Sized>(system: &S, c: &[f64], t: f64) -> Result<Self> {
        let n = system.state_dim();
        if c.len() != n {
            return Err(Error::DimensionMismatch {
                what: "output row c",
                expected: (1, n),
                found: (1, c.len()),
            });
        }
        Self::new(system, &Mat::from_fn(1, n, |_, j| c[j]), 0, t)
    }

    /// Second moments from the state covariance `K` at [`t`](Self::t).
    ///
    /// # Errors
    /// [`Error::DimensionMismatch`] for a `K` of the wrong shape, [`Error::NoDerivative`] if
    /// the first derivative does not exist (a missing second derivative gives
    /// `sigma_ddx = None`).
    pub fn moments(&self, k: MatRef<'_, f64>) -> Result<OutputMoments> {
        let n = self.c.len();
        check::shape("state covariance K", k, n, n)?;
        let d1 = self.d1.as_ref().map_err(Clone::clone)?;
        let sigma_x = quad(&self.c, k, &self.c).max(0.0).sqrt();
        let sigma_dx = quad(d1, k, d1).max(0.0).sqrt();
        let rho = if sigma_x > 0.0 && sigma_dx > 0.0 {
            (quad(&self.c, k, d1) / (sigma_x * sigma_dx)).clamp(-1.0, 1.0)
        } else {
            0.0
        };
        let sigma_ddx = self
            .d2
            .as_ref()
            .ok()
            .map(|d2| quad(d2, k, d2).max(0.0).sqrt());
        Ok(OutputMoments {
            sigma_x,
            sigma_dx,
            rho,
            sigma_ddx,
        })
    }

    /// The output's mean and mean rate `(m, ṁ) = (c m_y, d₁ m_y + c f)` from the state mean.
    ///
    /// # Errors
    /// [`Error::DimensionMismatch`] for a mean of the wrong length, [`Error::NoDerivative`]
    /// if the derivative does not exist.
    pub fn mean(&self, mean_y: &[f64]) -> Result<(f64, f64)> {
        let n = self.c.len();
        if mean_y.len() != n {
            return Err(Error::DimensionMismatch {
                what: "state mean",
                expected: (n, 1),
                found: (mean_y.len(), 1),
            });
        }
        let d1 = self.d1.as_ref().map_err(Clone::clone)?;
        let m = (0..n).map(|i| self.c[i] * mean_y[i]).sum();
        let md: f64 = (0..n).map(|i| d1[i] * mean_y[i]).sum();
        Ok((m, md + self.cf))
    }
}

/// `u K vᵀ`.
pub(crate) fn quad(u: &[f64], k: MatRef<'_, f64>, v: &[f64]) -> f64 {
    let n = u.len();
    let mut s = 0.0;
    for i in 0..n {
        if u[i] != 0.0 {
            let mut r = 0.0;
            for j in 0..n {
                r += k[(i, j)] * v[j];
            }
            s += u[i] * r;
        }
    }
    s
}
