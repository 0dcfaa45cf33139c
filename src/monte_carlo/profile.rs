//! Monte Carlo with one spatial profile per path: a vehicle whose axles read one realized
//! profile, with no delay model anywhere.
//!
//! Each path realizes the profile of a spatial shaping filter `ds/dx = F s + G ξ`, `u = H s`,
//! **exactly** at every position an axle visits, `ξ_{kj} = x(t_k) − d_j` (all of them, sorted
//! into one increasing sequence): between consecutive positions `Δ` apart,
//!
//! $$ s_{i+1} = e^{F\Delta} s_i + L_i z_i, \qquad L_i L_i^\mathsf T = P - e^{F\Delta} P e^{F^\mathsf T \Delta}, $$
//!
//! `P` the stationary covariance and `z_i` standard normal, starting from `s ~ N(0, P)` behind
//! the rear axle. Axle `j` then reads `u_j(t_k) = H s` and `u̇_j(t_k) = v(t_k) H F s` at its own
//! position, and the vehicle `ẋ = A_s x + E_s r`, `r = [u; u̇]`, is advanced with the exact
//! transition for an input linear over each step (first-order hold):
//!
//! $$ x_{k+1} = \Phi x_k + (\Gamma_a - \Gamma_b) r_k + \Gamma_b r_{k+1}, \qquad
//!    \exp\\!\begin{bmatrix} A_s h & E_s h & 0 \\\\ 0 & 0 & I \\\\ 0 & 0 & 0 \end{bmatrix}
//!    = \begin{bmatrix} \Phi & \Gamma_a & \Gamma_b \\\\ 0 & I & I \\\\ 0 & 0 & I \end{bmatrix}. $$
//!
//! The profile is exact at every sample; the only discretization error is the hold of `r`
//! within a step (the slope `u'` is continuous but rough, so it shrinks like `h`). Paths run in
//! batches in parallel; each path's normals come from its own stream keyed by
//! `(seed, path index)` and partial sums are merged in batch order, so results depend only on
//! the seed and the number of paths, not on the thread count.
//!
//! The kernel advances [`LANES`] paths at once in structure-of-arrays layout. It runs the
//! structure's recursion in the real Schur basis of `Φ = Q T Qᵀ`: with `ζ_k = Qᵀ(x_k − Γ_b r_k)`,
//!
//! $$ \zeta_{k+1} = T \zeta_k + Q^\mathsf T(\Phi\Gamma_b + \Gamma_a - \Gamma_b)\\, r_k, \qquad
//!    y_k = C_x Q \zeta_k + (C_x \Gamma_b + C_r)\\, r_k, $$
//!
//! the same recursion (one input product per step instead of two, a quasi-triangular `T`
//! instead of the dense `Φ`), so results differ from the plain recursion by rounding only.

use super::LANES;
use super::stats::Moments;
use crate::error::{Error, Result};
use crate::excitation::{ShapingFilter, SpeedProfile};
use crate::linalg::RealSchur;
use crate::linalg::expm::expm;
use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, MatRef, Par};
use rayon::prelude::*;

mod kernel;

/// Monte Carlo with one spatial profile per path: a vehicle whose axles read one realized
/// profile, with no delay model anywhere.
///
/// Each path realizes the profile of a spatial shaping filter `ds/dx = F s + G ξ`, `u = H s`,
/// **exactly** at every position an axle visits, `ξ_{kj} = x(t_k) − d_j` (all of them, sorted
/// into one increasing sequence): between consecutive positions `Δ` apart,
///
/// $$ s_{i+1} = e^{F\Delta} s_i + L_i z_i, \qquad L_i L_i^\mathsf T = P - e^{F\Delta} P e^{F^\mathsf T \Delta}, $$
///
/// `P` the stationary covariance and `z_i` standard normal, starting from `s ~ N(0, P)` behind
/// the rear axle. Axle `j` then reads `u_j(t_k) = H s` and `u̇_j(t_k) = v(t_k) H F s` at its own
/// position, and the vehicle `ẋ = A_s x + E_s r`, `r = [u; u̇]`, is advanced with the exact
/// transition for an input linear over each step (first-order hold):
///
/// $$ x_{k+1} = \Phi x_k + (\Gamma_a - \Gamma_b) r_k + \Gamma_b r_{k+1}, \qquad
///    \exp\\!\begin{bmatrix} A_s h & E_s h & 0 \\\\ 0 & 0 & I \\\\ 0 & 0 & 0 \end{bmatrix}
///    = \begin{bmatrix} \Phi & \Gamma_a & \Gamma_b \\\\ 0 & I & I \\\\ 0 & 0 & I \end{bmatrix}. $$
///
/// The profile is exact at every sample; the only discretization error is the hold of `r`
/// within a step (the slope `u'` is continuous but rough, so it shrinks like `h`). Paths run in
/// batches in parallel; each path's normals come from its own stream keyed by
/// `(seed, path index)` and partial sums are merged in batch order, so results depend only on
/// the seed and the number of paths, not on the thread count.
///
/// A profile-per-path Monte Carlo run.
///
/// ```no_run
/// # use randvib::monte_carlo::ProfileMonteCarlo;
/// # fn demo(mc: ProfileMonteCarlo) -> randvib::Result<()> {
/// let run = mc.run(4000, 1)?;
/// println!("σ of output 0 at the end: {}", run.std(run.times().len() - 1, 0));
/// # Ok(()) }
/// ```
#[derive(Clone, Debug)]
pub struct ProfileMonteCarlo {
    nf: usize,
    nx: usize,
    p: usize,
    steps: usize,
    h: f64,
    every: usize,
    speeds: Vec<f64>,
    /// Sorted position index of (step k, axle j): `pos[k * p + j]`.
    pos: Vec<u32>,
    /// Per sorted position i ≥ 1: `Φ_i` then `L_i` (column-major, nf × nf each).
    trans: Vec<f64>,
    /// Cholesky factor of `P`.
    l0: Vec<f64>,
    /// `H` and `H F`.
    h_row: Vec<f64>,
    hf_row: Vec<f64>,
    /// Ring-buffer capacity (positions between the rear and the front axle, plus margin).
    ring: usize,
    /// `[T | Qᵀ(ΦΓ_b + Γ_a − Γ_b)]` (nx × (nx + 2p), row-major) with `Φ = Q T Qᵀ` (real
    /// Schur form): `ζ_{k+1}` from `[ζ_k; r_k]`, `ζ = Qᵀ ξ`.
    advance: Vec<f64>,
    /// First non-zero column of each row of `T`.
    advance_from: Vec<usize>,
    /// `−Qᵀ Γ_b` (nx × 2p, row-major): `ζ_0` from `r_0` (the structure starts at rest).
    start: Vec<f64>,
    /// `[C_x Q | C_x Γ_b + C_r]` (outputs × (nx + 2p), row-major): `y_k` from `[ζ_k; r_k]`.
    out_rows: Vec<f64>,
    /// `C_r` (outputs × 2p, row-major): `y_0` from `r_0`.
    out_start: Vec<f64>,
    /// Number of outputs.
    no: usize,
    /// `Φ`, `[Γ_a − Γ_b, Γ_b]` and the output rows as given, for the reference recursion of
    /// the tests.
    #[cfg(test)]
    hold: (Mat<f64>, Mat<f64>, Mat<f64>),
}

/// The statistics of a [`ProfileMonteCarlo`] run at its observation times.
#[derive(Clone, Debug, PartialEq)]
pub struct ProfileRun {
    times: Vec<f64>,
    paths: usize,
    /// Means, `times × outputs` row-major.
    mean: Vec<f64>,
    /// Unbiased variances, same layout.
    var: Vec<f64>,
    outputs: usize,
}

impl ProfileRun {
    /// Observation times.
    pub fn times(&self) -> &[f64] {
        &self.times
    }
    /// Number of paths.
    pub fn paths(&self) -> usize {
        self.paths
    }
    /// Sample mean of output `j` at observation `i`.
    pub fn mean(&self, i: usize, j: usize) -> f64 {
        self.mean[i * self.outputs + j]
    }
    /// Unbiased sample variance of output `j` at observation `i`.
    pub fn variance(&self, i: usize, j: usize) -> f64 {
        self.var[i * self.outputs + j]
    }
    /// Sample standard deviation of output `j` at observation `i`.
    pub fn std(&self, i: usize, j: usize) -> f64 {
        self.variance(i, j).sqrt()
    }
    /// Half-width of the approximate 95 % confidence interval of the standard deviation,
    /// relative to it: `1.96 / √(2 (N − 1))` (Gaussian outputs).
    pub fn relative_std_ci95(&self) -> f64 {
        1.96 / (2.0 * (self.paths as f64 - 1.0)).sqrt()
    }
}

/// Largest `‖F̂ Δ‖₁` (`F̂` the balanced filter matrix, see [`ShortGaps`]) for which a gap's
/// noise covariance is integrated from the series ([`ShortGaps::noise`]) directly; longer
/// gaps are halved until it holds and doubled back ([`ShortGaps::noise_by_doubling`]).
const QUADRATURE_NORM: f64 = 1.0;

/// The noise covariance of a gap without cancellation (the difference
/// `P − e^{FΔ} P e^{FᵀΔ}` cancels for gaps short against the filter's correlation lengths:
/// its Cholesky lost up to 10⁻⁵ of `P` per millimetre gap for the ORE B176 cross-level
/// filter, and the Monte Carlo profile's σ drifted by 13 %).
///
/// In the balanced coordinates `ŝ = D⁻¹ s` (`D = diag(2^{e_i})`, an exact similarity
/// `F̂ = D⁻¹ F D`, `ĝ = D⁻¹ g`; balancing keeps a companion matrix's norm near its spectral
/// radius), `e^{F̂s} ĝ = Σ_j s^j v_j` with `v_j = F̂^j ĝ / j!`, and the truncated series is
/// integrated exactly:
///
/// $$ \hat q = W \int_0^\Delta e^{\hat F s} \hat g \hat g^\mathsf T e^{\hat F^\mathsf T s} ds
///    = W \sum_{i,j} rac{\Delta^{i+j+1}}{i+j+1}\\, v_i v_j^\mathsf T, \qquad q = D \hat q D . $$
///
/// With `‖F̂Δ‖₁ ≤ 1` and `N + 24` terms (`N` the filter order) the remainder is below
/// `1/25!` of every entry's leading term, also for the entries of the slow states of a
/// companion form, whose series start at `Δ^{2N−1}`; every entry is then a sum of accurately
/// computed terms, so even those keep their relative accuracy, which the difference
/// `P − e^{FΔ} P e^{FᵀΔ}` cannot (it carries an absolute error of `ε ‖P‖`).
struct ShortGaps {
    n: usize,
    terms: usize,
    /// `v_j`, one vector after the other.
    v: Vec<f64>,
    /// The balancing exponents `e_i`.
    e: Vec<i32>,
    /// `‖F̂‖₁`.
    norm: f64,
    w: f64,
}

impl ShortGaps {
    fn new(f: MatRef<'_, f64>, g: &[f64], w: f64) -> Self {
        let n = g.len();
        let terms = n + 24;
        let mut fb: Vec<f64> = (0..n * n).map(|k| f[(k % n, k / n)]).collect();
        let mut e = vec![0i32; n];
        crate::linalg::balance::balance(&mut fb, n, &mut e);
        let norm = (0..n)
            .map(|c| (0..n).map(|r| fb[r + c * n].abs()).sum::<f64>())
            .fold(0.0, f64::max);
        let mut v = Vec::with_capacity(n * terms);
        v.extend((0..n).map(|i| crate::linalg::balance::ldexp(g[i], -e[i])));
        for j in 1..terms {
            for r in 0..n {
                let mut s = 0.0;
                for c in 0..n {
                    s += fb[r + c * n] * v[(j - 1) * n + c];
                }
                v.push(s / j as f64);
            }
        }
        Self {
            n,
            terms,
            v,
            e,
            norm,
            w,
        }
    }

    /// Whether a gap `Δ` is short enough for [`noise`](Self::noise) alone.
    #[cfg(test)]
    fn applies(&self, delta: f64) -> bool {
        self.norm * delta <= QUADRATURE_NORM
    }

    /// `q` of any gap `Δ`: the series on `Δ / 2^k` with `‖F̂Δ‖₁ / 2^k ≤ 1`, then `k`
    /// doublings `q(2δ) = q(δ) + e^{Fδ} q(δ) e^{Fᵀδ}` — sums of positive semidefinite terms,
    /// so no cancellation at any gap length.
    ///
    /// # Errors
    /// [`Error::NonFinite`] for a gap whose length times `‖F̂‖₁` is not finite (at most about
    /// 1,030 doublings otherwise); the errors of the matrix exponential.
    fn noise_by_doubling(&self, f: MatRef<'_, f64>, delta: f64) -> Result<Mat<f64>> {
        let x = self.norm * delta;
        // A gap whose length overflowed (positions far apart) would ask for 2³¹ doublings.
        if !x.is_finite() {
            return Err(Error::NonFinite {
                what: "length of a gap between profile samples times ‖F‖ (the distances travelled are too far apart)",
                row: 0,
                col: 0,
                value: x,
            });
        }
        let k = if x <= QUADRATURE_NORM {
            0
        } else {
            (x / QUADRATURE_NORM).log2().ceil() as i32
        };
        let d0 = crate::linalg::balance::ldexp(delta, -k);
        let mut q = self.noise(d0);
        if k > 0 {
            let n = self.n;
            let mut e = expm(Mat::<f64>::from_fn(n, n, |r, c| f[(r, c)] * d0).as_ref())?;
            for _ in 0..k {
                let eq = mat_mul(e.as_ref(), q.as_ref());
                let eqe = mat_mul(eq.as_ref(), e.transpose());
                for c in 0..n {
                    for r in 0..n {
                        q[(r, c)] += 0.5 * (eqe[(r, c)] + eqe[(c, r)]);
                    }
                }
                e = mat_mul(e.as_ref(), e.as_ref());
            }
        }
        Ok(q)
    }

    /// `q` of a gap `Δ` with `‖F̂Δ‖₁ ≤ 1` (see the type's docs).
    fn noise(&self, delta: f64) -> Mat<f64> {
        let (n, t) = (self.n, self.terms);
        // u_j = Δ^j v_j, then q̂ = W Δ Σ u_i u_jᵀ / (i + j + 1).
        let mut u = self.v.clone();
        let mut p = 1.0;
        for j in 0..t {
            for r in 0..n {
                u[j * n + r] *= p;
            }
            p *= delta;
        }
        let mut q = Mat::<f64>::zeros(n, n);
        for c in 0..n {
            for r in 0..=c {
                let mut s = 0.0;
                for i in 0..t {
                    let ui = u[i * n + r];
                    if ui == 0.0 {
                        continue;
                    }
                    for j in 0..t {
                        s += ui * u[j * n + c] / (i + j + 1) as f64;
                    }
                }
                let v = crate::linalg::balance::ldexp(self.w * delta * s, self.e[r] + self.e[c]);
                q[(r, c)] = v;
                q[(c, r)] = v;
            }
        }
        q
    }
}

fn chol_psd(a: MatRef<'_, f64>) -> Vec<f64> {
    // Cholesky of a symmetric PSD matrix, zero columns where the pivot vanishes: relative to
    // its own diagonal entry (the diagonal of a short gap's noise spans many decades, so a
    // floor relative to the largest one would drop genuine pivots).
    let n = a.nrows();
    let mut l = vec![0.0; n * n];
    for j in 0..n {
        let mut d = a[(j, j)];
        for k in 0..j {
            d -= l[j + k * n] * l[j + k * n];
        }
        if d.is_nan() || d <= 4.0 * n as f64 * f64::EPSILON * a[(j, j)].abs() {
            continue;
        }
        let dj = d.sqrt();
        l[j + j * n] = dj;
        for i in j + 1..n {
            let mut s = a[(i, j)];
            for k in 0..j {
                s -= l[i + k * n] * l[j + k * n];
            }
            l[i + j * n] = s / dj;
        }
    }
    l
}

impl ProfileMonteCarlo {
    /// A run of `steps` steps of length `h` from `t = 0` for the structure `ẋ = A_s x + E_s r`
    /// (`a_s`, `e_s` with `r = [u₀…u_{p−1}, u̇₀…u̇_{p−1}]`), its contact points at `offsets`
    /// behind the first on the profile of `filter` under `speed`, reporting the outputs
    /// `outputs` (rows over `[x; u; u̇]`) every `every` steps (and at `t = 0`). The structure
    /// starts at rest, the profile stationary.
    ///
    /// # Errors
    /// [`Error::DimensionMismatch`] for inconsistent shapes; [`Error::NonPositive`] for a bad
    /// `h`, zero steps or `every`; [`Error::InvalidModel`] for offsets not strictly increasing
    /// from 0 or a profile that is not differentiable; [`Error::OutOfRange`] for more than
    /// `u32::MAX` profile samples; the errors of the matrix exponential.
    #[allow(clippy::too_many_arguments)]
    pub fn new<P: SpeedProfile>(
        filter: &ShapingFilter,
        speed: &P,
        offsets: &[f64],
        a_s: MatRef<'_, f64>,
        e_s: MatRef<'_, f64>,
        outputs: MatRef<'_, f64>,
        h: f64,
        steps: usize,
        every: usize,
    ) -> Result<Self> {
        crate::excitation::check_contact_offsets(offsets)?;
        crate::check::positive("Monte Carlo step h (s)", h)?;
        crate::check::positive("number of steps", steps as f64)?;
        crate::check::positive("observation interval `every` (steps)", every as f64)?;
        let (nf, p, nx) = (filter.order(), offsets.len(), a_s.nrows());
        crate::check::shape("structure drift A_s", a_s, nx, nx)?;
        crate::check::shape("structure input matrix E_s", e_s, nx, 2 * p)?;
        crate::check::shape(
            "output rows over [x; u; u̇]",
            outputs,
            outputs.nrows(),
            nx + 2 * p,
        )?;
        if filter.feedthrough_of_slope() != 0.0 {
            return Err(Error::InvalidModel {
                what: "the shaping filter's output slope carries white noise (H G ≠ 0)",
                hint: "the spectrum must decay at least like Ω⁻⁴ for u̇ to exist",
            });
        }
        let total = (steps + 1)
            .checked_mul(p)
            .filter(|&t| t < u32::MAX as usize)
            .ok_or(Error::OutOfRange {
                what: "number of profile samples (steps + 1) × axles",
                value: (steps as f64 + 1.0) * p as f64,
                min: 1.0,
                max: u32::MAX as f64,
            })?;
        // Positions x_k − d_j, merged in increasing order.
        let xs: Vec<f64> = (0..=steps).map(|k| speed.distance(k as f64 * h)).collect();
        let speeds: Vec<f64> = (0..=steps).map(|k| speed.speed(k as f64 * h)).collect();
        // A NaN position would sort anywhere and give a meaningless profile: refuse it.
        for (&x, &v) in xs.iter().zip(&speeds) {
            crate::check::finite("distance travelled x(t_k) of the speed profile (m)", x)?;
            crate::check::positive("speed v(t_k) of the speed profile (m/s)", v)?;
        }
        let mut all: Vec<(f64, u32)> = Vec::with_capacity(total);
        for (k, &x) in xs.iter().enumerate() {
            for (j, &d) in offsets.iter().enumerate() {
                all.push((x - d, (k * p + j) as u32));
            }
        }
        all.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        let mut pos = vec![0u32; total];
        for (i, &(_, id)) in all.iter().enumerate() {
            pos[id as usize] = i as u32;
        }
        // Transitions between consecutive positions.
        let pf = filter.stationary_covariance()?;
        let nn = nf * nf;
        // One transition per gap, computed in parallel (each depends on its gap only) and
        // checked in order, so the error reported is the first one whatever the thread count.
        let mut trans = vec![0.0; total * 2 * nn];
        let f = filter.f();
        let short = ShortGaps::new(f, filter.g(), filter.intensity());
        let status: Vec<Result<()>> = trans
            .par_chunks_mut(2 * nn)
            .enumerate()
            .skip(1)
            .map(|(i, dst)| {
                // Sorted finite positions: the difference of a ≥ b is ≥ 0 exactly (IEEE
                // subtraction is correctly rounded), so no clamp is needed or hides anything.
                let delta = all[i].0 - all[i - 1].0;
                debug_assert!(delta >= 0.0);
                let mut fd = Mat::<f64>::zeros(nf, nf);
                for c in 0..nf {
                    for r in 0..nf {
                        fd[(r, c)] = f[(r, c)] * delta;
                    }
                }
                let e = expm(fd.as_ref())?;
                // The gap's noise covariance without the cancelling difference
                // P − e^{FΔ} P e^{FᵀΔ} (see ShortGaps).
                let q = short.noise_by_doubling(f, delta)?;
                crate::check::finite_mat("noise covariance of a profile gap", q.as_ref())?;
                let l = chol_psd(q.as_ref());
                for c in 0..nf {
                    for r in 0..nf {
                        dst[r + c * nf] = e[(r, c)];
                    }
                }
                dst[nn..].copy_from_slice(&l);
                Ok(())
            })
            .collect();
        status.into_iter().collect::<Result<()>>()?;
        // Ring capacity: from the rear axle's sample at step k to the front axle's at k + 1.
        let ring = (0..steps)
            .map(|k| (pos[(k + 1) * p] - pos[k * p + p - 1]) as usize + 1)
            .chain(std::iter::once((pos[0] - pos[p - 1]) as usize + 1))
            .max()
            .unwrap_or(1);
        // First-order-hold transition of the structure.
        let m = 2 * p;
        let dim = nx + 2 * m;
        let mut z = Mat::<f64>::zeros(dim, dim);
        for c in 0..nx {
            for r in 0..nx {
                z[(r, c)] = a_s[(r, c)] * h;
            }
        }
        for c in 0..m {
            for r in 0..nx {
                z[(r, nx + c)] = e_s[(r, c)] * h;
            }
            z[(nx + c, nx + m + c)] = 1.0;
        }
        let ez = expm(z.as_ref())?;
        let mut phi = Mat::<f64>::zeros(nx, nx);
        let mut gam = Mat::<f64>::zeros(nx, 2 * m);
        for c in 0..nx {
            for r in 0..nx {
                phi[(r, c)] = ez[(r, c)];
            }
        }
        for c in 0..m {
            for r in 0..nx {
                let (ga, gb) = (ez[(r, nx + c)], ez[(r, nx + m + c)]);
                gam[(r, c)] = ga - gb;
                gam[(r, m + c)] = gb;
            }
        }
        crate::check::finite_mat("Monte Carlo transition of the structure", phi.as_ref())?;
        // The recursion in ξ_k = x_k − Γ_b r_k needs one input product per step:
        // ξ_{k+1} = Φ ξ_k + (Φ Γ_b + Γ_a − Γ_b) r_k and y_k = C_x ξ_k + (C_x Γ_b + C_r) r_k.
        // It runs in the real Schur basis of Φ = Q T Qᵀ (Q orthogonal, so no accuracy is
        // lost): ζ = Qᵀ ξ advances by the quasi-triangular T, about half the products of Φ.
        let mut schur = RealSchur::new(nx);
        schur.compute(phi.as_ref())?;
        let (t, q) = (schur.t(), schur.q());
        let gb = gam.as_ref().subcols(m, m);
        let pgb = mat_mul(phi.as_ref(), gb);
        let mut gp = Mat::<f64>::zeros(nx, m);
        for j in 0..m {
            for i in 0..nx {
                // Γ_a − Γ_b is stored, so this is Γ_a − Γ_b + Φ Γ_b.
                gp[(i, j)] = gam[(i, j)] + pgb[(i, j)];
            }
        }
        let qgp = mat_mul(q.transpose(), gp.as_ref());
        let qgb = mat_mul(q.transpose(), gb);
        let no = outputs.nrows();
        let nv = nx + m;
        let mut advance = vec![0.0; nx * nv];
        let mut advance_from = vec![0usize; nx];
        let mut start = vec![0.0; nx * m];
        for i in 0..nx {
            for j in 0..nx {
                advance[i * nv + j] = t[(i, j)];
            }
            // T is zero below its first subdiagonal: row i starts at its first non-zero.
            advance_from[i] = (0..nx).find(|&j| t[(i, j)] != 0.0).unwrap_or(nx);
            for j in 0..m {
                advance[i * nv + nx + j] = qgp[(i, j)];
                start[i * m + j] = -qgb[(i, j)];
            }
        }
        let cq = mat_mul(outputs.subcols(0, nx), q);
        let cgb = mat_mul(outputs.subcols(0, nx), gb);
        let mut out_rows = vec![0.0; no * nv];
        let mut out_start = vec![0.0; no * m];
        for o in 0..no {
            for j in 0..nx {
                out_rows[o * nv + j] = cq[(o, j)];
            }
            for j in 0..m {
                out_rows[o * nv + nx + j] = outputs[(o, nx + j)] + cgb[(o, j)];
                out_start[o * m + j] = outputs[(o, nx + j)];
            }
        }
        crate::check::finite_mat(
            "Monte Carlo input transition of the structure",
            qgp.as_ref(),
        )?;
        Ok(Self {
            nf,
            nx,
            p,
            steps,
            h,
            every,
            speeds,
            pos,
            trans,
            l0: chol_psd(pf.as_ref()),
            h_row: filter.h().to_vec(),
            hf_row: filter.slope_row(),
            ring,
            advance,
            advance_from,
            start,
            out_rows,
            out_start,
            no,
            #[cfg(test)]
            hold: (phi, gam, outputs.to_owned()),
        })
    }

    /// Observation times.
    pub fn times(&self) -> Vec<f64> {
        (0..=self.steps)
            .step_by(self.every)
            .map(|k| k as f64 * self.h)
            .collect()
    }

    /// Runs paths `0..paths` with seed `seed`.
    ///
    /// # Errors
    /// [`Error::NonPositive`] for fewer than two paths.
    pub fn run(&self, paths: usize, seed: u64) -> Result<ProfileRun> {
        if paths < 2 {
            return Err(Error::NonPositive {
                what: "number of Monte Carlo paths minus one (at least two paths for a variance)",
                value: paths as f64 - 1.0,
            });
        }
        crate::check::count("number of Monte Carlo paths", paths)?;
        let times = self.times();
        let (nobs, no) = (times.len(), self.no);
        let batches = paths.div_ceil(LANES);
        let partial: Vec<Vec<Moments>> = (0..batches)
            .into_par_iter()
            .map(|b| {
                let lo = b * LANES;
                let hi = (lo + LANES).min(paths);
                let mut sums = vec![Moments::new(); nobs * no];
                self.batch(lo, hi - lo, seed, &mut sums);
                sums
            })
            .collect();
        // Each batch's moments are two-pass (mean, then central sums) and batches merge in
        // batch order by the pairwise update: no cancellation, so no variance can come out
        // negative, and the result does not depend on the thread count.
        let mut total = vec![Moments::new(); nobs * no];
        for part in &partial {
            for (t, m) in total.iter_mut().zip(part) {
                t.merge(m);
            }
        }
        let mean: Vec<f64> = total.iter().map(Moments::mean).collect();
        let var: Vec<f64> = total.iter().map(Moments::variance).collect();
        Ok(ProfileRun {
            times,
            paths,
            mean,
            var,
            outputs: no,
        })
    }
}

fn mat_mul(a: MatRef<'_, f64>, b: MatRef<'_, f64>) -> Mat<f64> {
    let mut c = Mat::<f64>::zeros(a.nrows(), b.ncols());
    matmul(c.as_mut(), Accum::Replace, a, b, 1.0, Par::Seq);
    c
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::excitation::{IrregularityLevel, OreB176, SinusoidalSpeed};
    use crate::monte_carlo::rng::{Xoshiro256pp, Ziggurat};
    use crate::vehicles::RailVehicle;

    /// The transition of one gap as `ProfileMonteCarlo::new` forms it: `(E, L)`.
    fn gap(
        filter: &ShapingFilter,
        short: &ShortGaps,
        delta: f64,
    ) -> (Mat<f64>, Vec<f64>, Mat<f64>) {
        let (f, nf) = (filter.f(), filter.order());
        let p = filter.stationary_covariance().unwrap();
        let fd = Mat::<f64>::from_fn(nf, nf, |r, c| f[(r, c)] * delta);
        let e = expm(fd.as_ref()).unwrap();
        let epe = mat_mul(mat_mul(e.as_ref(), p.as_ref()).as_ref(), e.transpose());
        let q = short.noise_by_doubling(f, delta).unwrap();
        (epe, chol_psd(q.as_ref()), q)
    }

    /// A gap's transition must keep the profile stationary, `E P Eᵀ + L Lᵀ = P`, to round-off
    /// of every entry's scale, at every gap length from 0.1 µm to 1 m — also where
    /// `P − E P Eᵀ` cancels — for the ORE B176 cross-level filter and for a sixth-order
    /// filter whose poles span three decades.
    #[test]
    fn short_gaps_keep_the_profile_stationary() {
        use crate::excitation::{IrregularityLevel, OreB176Rails, Sidedness, ToShapingFilter};
        let cross = OreB176Rails::cross_level(IrregularityLevel::High, Sidedness::TwoSided)
            .to_shaping_filter()
            .unwrap();
        // Companion form of Π (s + p_k), g = e_N, u = s₁.
        let poles = [0.05, 0.3, 1.0, 3.0, 10.0, 40.0];
        let mut d = vec![1.0];
        for &pk in &poles {
            let mut next = vec![0.0; d.len() + 1];
            for (i, &c) in d.iter().enumerate() {
                next[i] += c * pk;
                next[i + 1] += c;
            }
            d = next;
        }
        let n6 = poles.len();
        let f6 = Mat::<f64>::from_fn(n6, n6, |r, c| {
            if r + 1 == c {
                1.0
            } else if r == n6 - 1 {
                -d[c]
            } else {
                0.0
            }
        });
        let mut g6 = vec![0.0; n6];
        g6[n6 - 1] = 1.0;
        let mut h6 = vec![0.0; n6];
        h6[0] = 1.0;
        let sixth = ShapingFilter::new(f6, g6, h6, 1.0).unwrap();
        for (name, filter, slowest) in [
            ("cross-level", &cross, OreB176::OMEGA_R),
            ("sixth order", &sixth, poles[0]),
        ] {
            let nf = filter.order();
            let p = filter.stationary_covariance().unwrap();
            let short = ShortGaps::new(filter.f(), filter.g(), filter.intensity());
            let mut used_series = 0;
            for delta in [1e-7, 1e-5, 1e-4, 1e-3, 5e-3, 0.02, 0.1, 1.0] {
                used_series += usize::from(short.applies(delta));
                let (epe, l, q) = gap(filter, &short, delta);
                for c in 0..nf {
                    for r in 0..nf {
                        let ll: f64 = (0..nf).map(|k| l[r + k * nf] * l[c + k * nf]).sum();
                        let scale = (p[(r, r)] * p[(c, c)]).sqrt();
                        let res = (epe[(r, c)] + ll - p[(r, c)]).abs() / scale;
                        // What matters is the bias the residual leaves in the stationary
                        // covariance: the residual of every gap, divided by the fraction
                        // 2 λ_min Δ the slowest state forgets per gap. With the difference
                        // P − E P Eᵀ the cross-level's bias was about 0.1 (2e-5 at Δ = 5 mm),
                        // the sixth-order filter's 3e-4 at Δ = 0.1.
                        // (Below 0.1 mm the residual is the round-off of forming E P Eᵀ
                        // itself, as in the recursion, not a property of the transition.)
                        if delta >= 1e-4 {
                            let bias = res / (2.0 * slowest * delta).min(1.0);
                            assert!(bias < 1e-9, "{name}, Δ = {delta}: ({r}, {c}) {bias:e}");
                        } else {
                            assert!(res < 1e-13, "{name}, Δ = {delta}: ({r}, {c}) {res:e}");
                        }
                        if short.applies(delta) {
                            // L Lᵀ reproduces q entry by entry (no genuine pivot dropped).
                            let sq = (q[(r, r)] * q[(c, c)]).sqrt();
                            let rel = (ll - q[(r, c)]).abs() / sq;
                            assert!(rel <= 1e-9, "{name}, Δ = {delta}: ({r}, {c}) {rel:e}");
                        }
                    }
                }
            }
            assert!(
                used_series >= 3,
                "{name}: the series was used for {used_series} gaps"
            );
        }
        // For short gaps the leading Taylor term is known in closed form (companion form,
        // `g = e_N`): `q_ij ≈ W Δ^{k} / ((N−i)! (N−j)! k)`, `k = 2N − i − j + 1` (1-based),
        // with a relative correction of order `‖F‖ Δ`.
        let short = ShortGaps::new(cross.f(), cross.g(), cross.intensity());
        let nf = cross.order();
        let fact = |k: usize| (1..=k).map(|x| x as f64).product::<f64>();
        for delta in [1e-6, 1e-4] {
            let q = short.noise(delta);
            for c in 0..nf {
                for r in 0..nf {
                    let (i, j) = (r + 1, c + 1);
                    let k = 2 * nf - i - j + 1;
                    let lead = cross.intensity() * delta.powi(k as i32)
                        / (fact(nf - i) * fact(nf - j) * k as f64);
                    let rel = (q[(r, c)] / lead - 1.0).abs();
                    assert!(rel < 10.0 * delta, "Δ = {delta}: ({r}, {c}) {rel:e}");
                }
            }
        }
    }

    fn rail(steps: usize, every: usize) -> ProfileMonteCarlo {
        let filter = OreB176::paper(IrregularityLevel::High).shaping_filter();
        let vehicle = RailVehicle::passenger();
        let s = vehicle.structure();
        let rows = vehicle.catalogue();
        let mut c = Mat::<f64>::zeros(rows.len(), rows[0].1.len());
        for (i, (_, r)) in rows.iter().enumerate() {
            for (j, &x) in r.iter().enumerate() {
                c[(i, j)] = x;
            }
        }
        ProfileMonteCarlo::new(
            &filter,
            &SinusoidalSpeed::paper(),
            &vehicle.parameters().offsets(),
            s.a(),
            s.e(),
            c.as_ref(),
            1e-3,
            steps,
            every,
        )
        .unwrap()
    }

    /// The outputs of path `index` at the observation steps by the plain recursion of the
    /// module docs: the whole profile realized first (scalar draws from the path's stream, in
    /// sorted order), then `x_{k+1} = Φ x_k + (Γ_a − Γ_b) r_k + Γ_b r_{k+1}`, `y = C [x; r]`.
    fn reference_path(mc: &ProfileMonteCarlo, seed: u64, index: usize) -> Vec<Vec<f64>> {
        let (nf, nx, p) = (mc.nf, mc.nx, mc.p);
        let (nn, m) = (nf * nf, 2 * p);
        let (phi, gam, c) = &mc.hold;
        let zig = Ziggurat::get();
        let mut g = Xoshiro256pp::for_path(seed, index as u64);
        let total = (mc.steps + 1) * p;
        let (mut u, mut du) = (vec![0.0; total], vec![0.0; total]);
        let mut s = vec![0.0; nf];
        for i in 0..total {
            let z: Vec<f64> = (0..nf).map(|_| zig.sample(&mut g)).collect();
            let (a, b): (&[f64], &[f64]) = if i == 0 {
                (&[0.0; 64][..nn], &mc.l0)
            } else {
                let t = &mc.trans[i * 2 * nn..(i + 1) * 2 * nn];
                (&t[..nn], &t[nn..])
            };
            s = (0..nf)
                .map(|r| {
                    (0..nf)
                        .map(|k| a[r + k * nf] * s[k] + b[r + k * nf] * z[k])
                        .sum()
                })
                .collect();
            u[i] = (0..nf).map(|k| mc.h_row[k] * s[k]).sum();
            du[i] = (0..nf).map(|k| mc.hf_row[k] * s[k]).sum();
        }
        let r_at = |k: usize| -> Vec<f64> {
            let mut r = vec![0.0; m];
            for j in 0..p {
                let i = mc.pos[k * p + j] as usize;
                r[j] = u[i];
                r[p + j] = mc.speeds[k] * du[i];
            }
            r
        };
        let mut x = vec![0.0; nx];
        let mut out = Vec::new();
        let mut rk = r_at(0);
        for k in 0..=mc.steps {
            if k % mc.every == 0 {
                out.push(
                    (0..c.nrows())
                        .map(|o| {
                            (0..nx).map(|j| c[(o, j)] * x[j]).sum::<f64>()
                                + (0..m).map(|j| c[(o, nx + j)] * rk[j]).sum::<f64>()
                        })
                        .collect(),
                );
            }
            if k == mc.steps {
                break;
            }
            let rn = r_at(k + 1);
            x = (0..nx)
                .map(|i| {
                    (0..nx).map(|j| phi[(i, j)] * x[j]).sum::<f64>()
                        + (0..m)
                            .map(|j| gam[(i, j)] * rk[j] + gam[(i, m + j)] * rn[j])
                            .sum::<f64>()
                })
                .collect();
            rk = rn;
        }
        out
    }

    #[test]
    fn batch_kernel_matches_the_plain_recursion() {
        // 40 paths: one full batch and one of 8 valid lanes.
        let (paths, seed) = (40, 11);
        let mc = rail(3000, 500);
        let run = mc.run(paths, seed).unwrap();
        let refs: Vec<Vec<Vec<f64>>> = (0..paths).map(|i| reference_path(&mc, seed, i)).collect();
        let nt = run.times().len();
        let stats = |t: usize, o: usize| {
            let ys: Vec<f64> = refs.iter().map(|r| r[t][o]).collect();
            let mean = ys.iter().sum::<f64>() / paths as f64;
            let var = ys.iter().map(|y| (y - mean) * (y - mean)).sum::<f64>() / (paths - 1) as f64;
            (mean, var)
        };
        let mut worst = 0.0f64;
        for o in 0..mc.no {
            // Deviations relative to the output's largest σ (some are exactly 0 at rest).
            let sd = (0..nt).map(|t| stats(t, o).1.sqrt()).fold(0.0, f64::max);
            assert!(sd > 0.0);
            for t in 0..nt {
                let (mean, var) = stats(t, o);
                let e_mean = (run.mean(t, o) - mean).abs() / sd;
                let e_std = (run.std(t, o) - var.sqrt()).abs() / sd;
                worst = worst.max(e_mean).max(e_std);
                assert!(
                    e_mean < 1e-9 && e_std < 1e-9,
                    "t {t} output {o}: mean {} vs {mean}, std {} vs {}",
                    run.mean(t, o),
                    run.std(t, o),
                    var.sqrt()
                );
            }
        }
        eprintln!("worst deviation from the plain recursion: {worst:.2e} σ");
    }

    #[test]
    fn statistics_do_not_depend_on_the_thread_count() {
        let mc = rail(400, 100);
        let on = |threads: usize| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| mc.run(70, 3).unwrap())
        };
        let one = on(1);
        assert_eq!(one, on(2));
        assert_eq!(one, on(3));
    }
}
