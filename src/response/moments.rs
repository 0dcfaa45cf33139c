//! Output rows, their time derivatives, and the second moments of an output and its
//! derivatives read from the state covariance.

use crate::error::{Error, Result};
use crate::system::finite_at;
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
    /// The output's row index in the map (names the output in errors).
    pub index: usize,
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
pub(crate) fn feedthrough(row: &[f64], b: MatRef<'_, f64>, w: MatRef<'_, f64>) -> f64 {
    let nb = b.ncols();
    // `(c B)_j` and `Σ_i |c_i B_ij|` in one pass over column `j` (contiguous where `B`
    // has contiguous columns); `c B` kept on the stack for up to SMALL_NOISE inputs.
    let column = |j: usize| -> (f64, f64) {
        let (mut dot, mut abs) = (0.0, 0.0);
        let mut add = |r: f64, v: f64| {
            dot += r * v;
            abs += (r * v).abs();
        };
        match b.col(j).try_as_col_major() {
            Some(col) => row
                .iter()
                .zip(col.as_slice())
                .for_each(|(&r, &v)| add(r, v)),
            None => (0..row.len()).for_each(|i| add(row[i], b[(i, j)])),
        }
        (dot, abs)
    };
    let dot = |j: usize| column(j).0;
    let mut cb = [0.0f64; SMALL_NOISE];
    let mut ab = [0.0f64; SMALL_NOISE];
    // The ratio is homogeneous of degree 0 in `c B` and in `W`: both are scaled to a largest
    // entry of 1 first, so that the squares and the products with `W` neither underflow nor
    // overflow (`B` of 1e-170 with `W` of 1e300 is a feedthrough of order 1).
    let (mut scale, mut w_scale) = (0.0f64, 0.0f64);
    for j in 0..nb {
        let (cj, aj) = column(j);
        scale = scale.max(aj);
        w_scale = w_scale.max(w[(j, j)].abs());
        if j < SMALL_NOISE {
            cb[j] = cj;
            ab[j] = aj;
        }
    }
    if scale == 0.0 || w_scale == 0.0 {
        return 0.0;
    }
    let at = |j: usize| (if j < SMALL_NOISE { cb[j] } else { dot(j) }) / scale;
    let mut den = 0.0;
    for j in 0..nb {
        let aj = (if j < SMALL_NOISE { ab[j] } else { column(j).1 }) / scale;
        den += aj * aj * (w[(j, j)] / w_scale);
    }
    if den <= 0.0 {
        return 0.0;
    }
    // c Q cᵀ = (c B) W (c B)ᵀ: O(n m + m²) instead of the O(n²) of Q.
    let mut num = 0.0;
    for j in 0..nb {
        let cj = at(j);
        num += cj * (0..nb).map(|l| (w[(l, j)] / w_scale) * at(l)).sum::<f64>();
    }
    num.max(0.0).sqrt() / den.sqrt()
}

/// Up to this many noise inputs [`feedthrough`] keeps `c B` on the stack (beyond, the
/// further entries are recomputed where needed).
const SMALL_NOISE: usize = 8;

/// `out = row · a`.
fn row_times_into(row: &[f64], a: MatRef<'_, f64>, out: &mut [f64]) {
    let n = row.len();
    if let Some(ac) = a.try_as_col_major() {
        for (j, o) in out.iter_mut().enumerate().take(n) {
            *o = row
                .iter()
                .zip(ac.col(j).as_slice())
                .map(|(r, v)| r * v)
                .sum();
        }
        return;
    }
    for (j, o) in out.iter_mut().enumerate().take(n) {
        *o = (0..n).map(|i| row[i] * a[(i, j)]).sum();
    }
}

/// Scratch space of [`OutputRows::refresh`]: the system at one time, its drift rate `Ȧ(t)`,
/// the drift at the finite-difference neighbours `t ± h` (for a system that does not provide
/// `Ȧ`, or a map that varies), the output map, the forcing and four rows; built
/// once, so refreshing the rows allocates nothing. The evaluations are kept with the time
/// they belong to: the rows of several outputs at one time (one workspace shared by them)
/// evaluate the system once, not once per output.
#[derive(Clone, Debug)]
pub(crate) struct RowsWorkspace {
    /// `A(t)` and `B(t)` (not `Q = B W Bᵀ`: the rows need only `B` and `W`).
    a: Mat<f64>,
    b: Mat<f64>,
    /// The noise intensity (time-invariant), read and validated once.
    w: Mat<f64>,
    /// The time `a`, `b` and `f` hold (`None`: nothing valid).
    m_at: Option<f64>,
    /// `A(t + h)`, `A(t − h)` and the `t` they were taken around.
    a_plus: Mat<f64>,
    a_minus: Mat<f64>,
    a_pm_at: Option<f64>,
    /// `Ȧ(t)` (the system's own or by central differences) and the `t` it belongs to.
    a_dot: Mat<f64>,
    a_dot_at: Option<f64>,
    cmat: Mat<f64>,
    f: Col<f64>,
    plus: Vec<f64>,
    minus: Vec<f64>,
    plus2: Vec<f64>,
    minus2: Vec<f64>,
}

impl RowsWorkspace {
    pub(crate) fn new<S, O>(system: &S, outputs: &O) -> Result<Self>
    where
        S: LinearSystem + ?Sized,
        O: OutputMap + ?Sized,
    {
        let n = system.state_dim();
        // Validates W (symmetric positive semidefinite, finite) once.
        let m = SystemMatrices::for_system(system)?;
        Ok(Self {
            a: Mat::zeros(n, n),
            b: Mat::zeros(n, system.noise_dim()),
            w: m.w,
            m_at: None,
            a_plus: Mat::zeros(n, n),
            a_minus: Mat::zeros(n, n),
            a_pm_at: None,
            a_dot: Mat::zeros(n, n),
            a_dot_at: None,
            cmat: Mat::zeros(outputs.output_dim(), n),
            f: Col::zeros(n),
            plus: vec![0.0; n],
            minus: vec![0.0; n],
            plus2: vec![0.0; n],
            minus2: vec![0.0; n],
        })
    }

    /// The system matrices and the forcing at `t` (evaluated unless already held).
    fn at<S: LinearSystem + ?Sized>(&mut self, system: &S, t: f64) -> Result<()> {
        if self.m_at == Some(t) {
            return Ok(());
        }
        self.m_at = None;
        system.drift_into(t, self.a.as_mut());
        finite_at("drift A(t)", t, self.a.as_ref())?;
        system.diffusion_into(t, self.b.as_mut());
        finite_at("diffusion B(t)", t, self.b.as_ref())?;
        self.f.fill(0.0);
        if system.has_forcing() {
            system.forcing_into(t, self.f.as_mut());
            finite_at("forcing f(t)", t, self.f.as_ref().as_mat())?;
        }
        self.m_at = Some(t);
        Ok(())
    }

    /// The drift at `t ± h` (evaluated unless already held for this `t`).
    fn drift_around<S: LinearSystem + ?Sized>(&mut self, system: &S, t: f64) -> Result<()> {
        if self.a_pm_at == Some(t) {
            return Ok(());
        }
        self.a_pm_at = None;
        let h = fd_step(t);
        system.drift_into(t + h, self.a_plus.as_mut());
        finite_at("drift A(t)", t + h, self.a_plus.as_ref())?;
        system.drift_into(t - h, self.a_minus.as_mut());
        finite_at("drift A(t)", t - h, self.a_minus.as_ref())?;
        self.a_pm_at = Some(t);
        Ok(())
    }

    /// `Ȧ(t)`: the system's [`drift_rate_into`](LinearSystem::drift_rate_into) where it
    /// provides one, else `(A(t + h) − A(t − h))/(2h)` (evaluated unless already held for
    /// this `t`).
    fn drift_rate<S: LinearSystem + ?Sized>(&mut self, system: &S, t: f64) -> Result<()> {
        if self.a_dot_at == Some(t) {
            return Ok(());
        }
        self.a_dot_at = None;
        if system.drift_rate_into(t, self.a_dot.as_mut()) {
            finite_at("drift rate Ȧ(t)", t, self.a_dot.as_ref())?;
        } else {
            self.drift_around(system, t)?;
            let h = fd_step(t);
            let n = self.a_dot.nrows();
            for j in 0..n {
                for i in 0..n {
                    self.a_dot[(i, j)] = (self.a_plus[(i, j)] - self.a_minus[(i, j)]) / (2.0 * h);
                }
            }
        }
        self.a_dot_at = Some(t);
        Ok(())
    }
}

/// Writes `c(t)` for row `index` of `outputs` into `out`.
fn output_row_into<O: OutputMap + ?Sized>(
    outputs: &O,
    index: usize,
    t: f64,
    cmat: &mut Mat<f64>,
    out: &mut [f64],
) {
    outputs.output_into(t, cmat.as_mut());
    for (j, o) in out.iter_mut().enumerate() {
        *o = cmat[(index, j)];
    }
}

/// `d₁(t) = c(t) A + ċ(t)` into `out`, `A` the drift at `t` (ċ by central differences when
/// the map is not constant); `c` and `d` are scratch rows.
#[allow(clippy::too_many_arguments)]
fn first_row_into<O: OutputMap + ?Sized>(
    outputs: &O,
    index: usize,
    t: f64,
    a: MatRef<'_, f64>,
    cmat: &mut Mat<f64>,
    c: &mut [f64],
    d: &mut [f64],
    out: &mut [f64],
) {
    output_row_into(outputs, index, t, cmat, c);
    row_times_into(c, a, out);
    if !outputs.is_output_constant() {
        let h = fd_step(t);
        output_row_into(outputs, index, t + h, cmat, c);
        output_row_into(outputs, index, t - h, cmat, d);
        for (j, o) in out.iter_mut().enumerate() {
            *o += (c[j] - d[j]) / (2.0 * h);
        }
    }
}

/// The `Ok` row of `slot` for reuse (a fresh one of length `n` if it held an error).
fn take_row(slot: &mut Result<Vec<f64>>, n: usize) -> Vec<f64> {
    match std::mem::replace(slot, Ok(Vec::new())) {
        Ok(v) if v.len() == n => v,
        _ => vec![0.0; n],
    }
}

impl OutputRows {
    /// The rows of output `index` of `outputs` (a constant matrix or any [`OutputMap`]) for
    /// `system` at time `t`. For a constant map, `ḋ₁ = c Ȧ` with the system's
    /// [`drift_rate_into`](LinearSystem::drift_rate_into) where it provides one. Otherwise
    /// time derivatives of `c(t)` and `A(t)` are taken by central differences (step
    /// `10⁻⁴ max(1, |t|)`, error `O(h²)`) only when the map or the system is not constant;
    /// for constant ones the rows are exact.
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
        let mut ws = RowsWorkspace::new(system, outputs)?;
        let mut rows = Self {
            t,
            index,
            c: vec![0.0; n],
            d1: Ok(vec![0.0; n]),
            d2: Ok(vec![0.0; n]),
            cf: 0.0,
        };
        // The row itself is read here; `refresh` reads it again only for a map that varies.
        check::finite("time t", t)?;
        output_row_into(outputs, index, t, &mut ws.cmat, &mut rows.c);
        for &v in &rows.c {
            check::finite("output row c", v)?;
        }
        rows.refresh(system, outputs, index, t, &mut ws)?;
        Ok(rows)
    }

    /// Recomputes the rows in place at time `t` (same system, map and index as at
    /// construction, checked there), allocating nothing while the derivatives keep existing.
    pub(crate) fn refresh<S, O>(
        &mut self,
        system: &S,
        outputs: &O,
        index: usize,
        t: f64,
        ws: &mut RowsWorkspace,
    ) -> Result<()>
    where
        S: LinearSystem + ?Sized,
        O: OutputMap + ?Sized,
    {
        check::finite("time t", t)?;
        let n = system.state_dim();
        ws.at(system, t)?;
        // A constant map's row was read (and checked) when the rows were made.
        let constant = outputs.is_output_constant();
        if !constant {
            output_row_into(outputs, index, t, &mut ws.cmat, &mut self.c);
            for &v in &self.c {
                check::finite("output row c", v)?;
            }
        }
        self.cf = (0..n).map(|j| self.c[j] * ws.f[j]).sum();
        self.t = t;
        let ft1 = feedthrough(&self.c, ws.b.as_ref(), ws.w.as_ref());
        if ft1 > FEEDTHROUGH_RTOL {
            let e = Error::NoDerivative {
                what: "output derivative ẋ = (c A + ċ) y",
                order: 1,
                feedthrough: ft1,
            };
            self.d1 = Err(e.clone());
            self.d2 = Err(e);
            return Ok(());
        }
        let mut d1 = take_row(&mut self.d1, n);
        if constant {
            row_times_into(&self.c, ws.a.as_ref(), &mut d1);
        } else {
            first_row_into(
                outputs,
                index,
                t,
                ws.a.as_ref(),
                &mut ws.cmat,
                &mut ws.plus,
                &mut ws.minus,
                &mut d1,
            );
        }
        let ft2 = feedthrough(&d1, ws.b.as_ref(), ws.w.as_ref());
        if ft2 > FEEDTHROUGH_RTOL {
            self.d2 = Err(Error::NoDerivative {
                what: "output second derivative ẍ = (d₁ A + ḋ₁) y",
                order: 2,
                feedthrough: ft2,
            });
        } else {
            let mut d2 = take_row(&mut self.d2, n);
            row_times_into(&d1, ws.a.as_ref(), &mut d2);
            if !(outputs.is_output_constant() && system.is_time_invariant()) {
                // ḋ₁ = c Ȧ for a constant map; else (d₁(t + h) − d₁(t − h))/(2h).
                let r = if constant {
                    ws.drift_rate(system, t).map(|()| {
                        row_times_into(&self.c, ws.a_dot.as_ref(), &mut ws.plus2);
                        for j in 0..n {
                            d2[j] += ws.plus2[j];
                        }
                    })
                } else {
                    let h = fd_step(t);
                    ws.drift_around(system, t).map(|()| {
                        first_row_into(
                            outputs,
                            index,
                            t + h,
                            ws.a_plus.as_ref(),
                            &mut ws.cmat,
                            &mut ws.plus,
                            &mut ws.minus,
                            &mut ws.plus2,
                        );
                        first_row_into(
                            outputs,
                            index,
                            t - h,
                            ws.a_minus.as_ref(),
                            &mut ws.cmat,
                            &mut ws.plus,
                            &mut ws.minus,
                            &mut ws.minus2,
                        );
                        for j in 0..n {
                            d2[j] += (ws.plus2[j] - ws.minus2[j]) / (2.0 * h);
                        }
                    })
                };
                self.d2 = Ok(d2);
                self.d1 = Ok(d1);
                return r;
            }
            self.d2 = Ok(d2);
        }
        self.d1 = Ok(d1);
        Ok(())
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
    /// A positive semidefinite `K` gives variances `u K uᵀ ≥ 0` and `|ρ| ≤ 1` exactly; the
    /// computed ones may miss by round-off only. A variance below zero within
    /// `8 n ε Σ|u_i K_ij u_j|` is 0; a correlation beyond ±1 is ±1 when the
    /// smallest eigenvalue of the computed `2 × 2` covariance `G = [c; d₁] K [c; d₁]ᵀ` of
    /// `(x, ẋ)` is above `−8 n ε ‖(Σ|u_i K_ij v_j|)_{uv}‖_F − 4ε (G₀₀ + G₁₁)` (Weyl: the
    /// round-off of the entries moves an eigenvalue by at most the norm of their errors).
    /// Anything beyond is an error, not a clamped value.
    ///
    /// # Errors
    /// [`Error::DimensionMismatch`] for a `K` of the wrong shape, [`Error::NoDerivative`] if
    /// the first derivative does not exist (a missing second derivative gives
    /// `sigma_ddx = None`); [`Error::InvalidVariance`] for a variance of `x`, `ẋ` or `ẍ` that
    /// is NaN, infinite or negative beyond round-off, and
    /// [`Error::NotPositiveSemidefinite`] for `|ρ| > 1` beyond round-off: in both cases `K`
    /// is not a covariance (not positive semidefinite in the directions of the rows).
    pub fn moments(&self, k: MatRef<'_, f64>) -> Result<OutputMoments> {
        let n = self.c.len();
        check::shape("state covariance K", k, n, n)?;
        let d1 = self.d1.as_ref().map_err(Clone::clone)?;
        let (output, t) = (self.index, self.t);
        let l0 = variance(&self.c, k, output, t)?;
        let l2 = variance(d1, k, output, t)?;
        let (sigma_x, sigma_dx) = (l0.sqrt(), l2.sqrt());
        let rho = if sigma_x > 0.0 && sigma_dx > 0.0 {
            let cross = quad(&self.c, k, d1);
            let rho = cross / (sigma_x * sigma_dx);
            if rho.abs() <= 1.0 {
                rho
            } else {
                correlation_roundoff(&self.c, d1, k, l0, l2, cross)?;
                rho.signum()
            }
        } else {
            0.0
        };
        let sigma_ddx = match self.d2.as_ref() {
            Ok(d2) => Some(variance(d2, k, output, t)?.sqrt()),
            Err(_) => None,
        };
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

/// `Σ_ij |u_i K_ij v_j|`, the scale of the round-off of `u K vᵀ`.
fn abs_quad(u: &[f64], k: MatRef<'_, f64>, v: &[f64]) -> f64 {
    let n = u.len();
    let mut abs = 0.0;
    for i in 0..n {
        for j in 0..n {
            abs += (u[i] * k[(i, j)] * v[j]).abs();
        }
    }
    abs
}

/// `Ok` if a correlation `cross / √(l0 l2)` beyond ±1 is round-off: the smallest eigenvalue
/// of `G = [[l0, cross], [cross, l2]]` is above `−8 n ε ‖A‖_F − 4ε (l0 + l2)`, `A` the
/// absolute values `Σ|u_i K_ij v_j|` of the three forms; else
/// [`Error::NotPositiveSemidefinite`] with that eigenvalue.
fn correlation_roundoff(
    c: &[f64],
    d1: &[f64],
    k: MatRef<'_, f64>,
    l0: f64,
    l2: f64,
    cross: f64,
) -> Result<()> {
    let n = c.len() as f64;
    let (a00, a01, a11) = (abs_quad(c, k, c), abs_quad(c, k, d1), abs_quad(d1, k, d1));
    let frobenius = (a00 * a00 + 2.0 * a01 * a01 + a11 * a11).sqrt();
    let allowance =
        VARIANCE_ROUNDOFF * n * f64::EPSILON * frobenius + 4.0 * f64::EPSILON * (l0 + l2);
    let half = 0.5 * (l0 - l2);
    let min_eigenvalue = 0.5 * (l0 + l2) - half.hypot(cross);
    if min_eigenvalue >= -allowance {
        Ok(())
    } else {
        Err(Error::NotPositiveSemidefinite {
            what: "state covariance K in the directions of an output x and its derivative ẋ (|ρ(x, ẋ)| > 1 beyond round-off; the eigenvalue is that of the 2 × 2 covariance [c; d₁] K [c; d₁]ᵀ)",
            min_eigenvalue,
        })
    }
}

/// `u K vᵀ`.
pub(crate) fn quad(u: &[f64], k: MatRef<'_, f64>, v: &[f64]) -> f64 {
    let n = u.len();
    // Σ_j v_j (Σ_i u_i K_ij): down the columns, contiguous in a column-major K.
    if let Some(kc) = k.try_as_col_major() {
        let mut s = 0.0;
        for j in 0..n {
            if v[j] != 0.0 {
                let r: f64 = u.iter().zip(kc.col(j).as_slice()).map(|(a, b)| a * b).sum();
                s += v[j] * r;
            }
        }
        return s;
    }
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

/// Round-off allowance of a quadratic form `u K uᵀ` below zero, in units of `ε |u| |K| |u|ᵀ`
/// (each of the `n²` products and sums rounds once; 8n covers the accumulated error of a
/// positive semidefinite `K` with a margin).
const VARIANCE_ROUNDOFF: f64 = 8.0;

/// The variance `u K uᵀ` of output `output` at time `t`: a value below zero within round-off
/// (`8 n ε |u| |K| |u|ᵀ`) is 0, a NaN, infinite or more negative one is
/// [`Error::InvalidVariance`]. The allowance is computed only for a negative value, so the
/// usual path costs one quadratic form.
pub(crate) fn variance(u: &[f64], k: MatRef<'_, f64>, output: usize, t: f64) -> Result<f64> {
    let v = quad(u, k, u);
    if v >= 0.0 && v.is_finite() {
        return Ok(v);
    }
    let allowance = VARIANCE_ROUNDOFF * u.len() as f64 * f64::EPSILON * abs_quad(u, k, u);
    if v.is_finite() && v >= -allowance {
        Ok(0.0)
    } else {
        Err(Error::InvalidVariance {
            output,
            t,
            variance: v,
            allowance,
        })
    }
}
