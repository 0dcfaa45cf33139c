//! One random profile seen at several contact points (the axles of a vehicle), at any speed.
//!
//! The contact points trail the first one by the offsets `0 = d₀ < d₁ < … < d_{p−1}` (m): at
//! position `x` of the first, point `j` reads `u_j(x) = u(x − d_j)`. Between consecutive
//! points the profile is delayed in space by the segment `d_j − d_{j−1}`, each segment a
//! cascade of balanced Padé sections ([`PadeDelay`](super::PadeDelay)) driven by the previous
//! point's profile. With the shaping filter `ds/dx = F s + G ξ`, `u = H s`, the whole is one
//! spatial system on `z = [s; q₁; …]`:
//!
//! $$ \frac{dz}{dx} = \mathbb F z + \mathbb G\\, \xi(x), \qquad u_j = \mathbb H_j z, \qquad
//!    \frac{du_j}{dx} = \mathbb H_j \mathbb F z \quad (\mathbb H_j \mathbb G = 0), $$
//!
//! moved into time by the exact transformation of [`ProfileInput`](super::ProfileInput)
//! (model X, `dx/dt = v(t)`):
//!
//! $$ \dot z = v(t)\\, \mathbb F z + \sqrt{v(t)}\\, \mathbb G\\, w(t), \qquad
//!    r = \begin{bmatrix} u_0 \\\\ \vdots \\\\ u_{p-1} \\\\ \dot u_0 \\\\ \vdots \\\\ \dot u_{p-1}
//!    \end{bmatrix} = \begin{bmatrix} \mathbb H \\\\ v(t)\\, \mathbb H \mathbb F \end{bmatrix} z . $$
//!
//! Because the delay is a *spatial* model, this is exact with respect to the spatial model
//! for any speed profile: the only approximation is Padé's, and it does not depend on `v(t)`.
//! The output order `[u; u̇]` is the input vector of a mechanical structure whose input points
//! are declared front to rear.
//!
//! **Accuracy.** The all-pass sections reproduce every point's own spectrum exactly; only the
//! cross-covariances between points carry the Padé error. The exact stationary
//! cross-covariance of the profile at a distance `d` is
//!
//! $$ R(d) = \mathrm E[u(x+d)\\,u(x)] = H e^{F d} P H^\mathsf T
//!    = \int_{-\infty}^{\infty} S(\Omega) \cos(\Omega d)\\, d\Omega , $$
//!
//! with `F P + P Fᵀ + G W Gᵀ = 0` (two-sided `S`). [`MultiPointInput::new`] raises the number
//! of sections until both `max_{i<j} |𝔼_Padé[u_i u_j] − R(d_j − d_i)| / σ_u²` and the same
//! measure for the slopes `u'` (whose spectrum is wider, so their error is larger; dampers
//! and wheel–rail forces see it) are below the requested tolerance, and reports what it
//! achieved ([`DelayAccuracy`]).
//!
//! **Start of the run.** The stationary covariance ([`MultiPointInput::stationary_covariance`])
//! assumes that the profile is stationary and extends behind the start: at `t = 0` every
//! contact point already rolls on it. A profile that begins at the start of the run (nothing
//! behind it) cannot be represented; [`MultiPointInput::starting_at`] checks that the first
//! contact point is far enough along (`x₀ ≥ d_{p−1}`) for every point to be on the profile.

use super::delay::{cascade, check_order};
use super::shaping::{ShapingFilter, ToShapingFilter};
use super::speed::SpeedProfile;
use crate::error::{Error, Result};
use crate::system::{LinearSystem, OutputMap};
use faer::{Mat, MatMut, MatRef};

/// How the Padé delays of a [`MultiPointInput`] are sized.
///
/// By default: sections of order 4, as many as needed for cross-covariance errors below
/// `1e−6 σ_u²` for the profile and `1e−6 σ_{u'}²` for its slope, at most 400 delay states.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DelayOptions {
    order: usize,
    tolerance: f64,
    max_section_length: Option<f64>,
    max_states: usize,
}

impl Default for DelayOptions {
    fn default() -> Self {
        Self {
            order: 4,
            tolerance: 1e-6,
            max_section_length: None,
            max_states: 400,
        }
    }
}

impl DelayOptions {
    /// The defaults (order 4, tolerance `1e−6`, at most 400 delay states).
    pub fn new() -> Self {
        Self::default()
    }

    /// Padé order `m` of every section (`1..=10`, checked when the input is built).
    pub fn order(mut self, order: usize) -> Self {
        self.order = order;
        self
    }

    /// Requested accuracy: largest cross-covariance error of the profile and of its slope
    /// between two contact points, relative to their variances (checked when the input is
    /// built: finite, in `(0, 1)`).
    pub fn tolerance(mut self, tolerance: f64) -> Self {
        self.tolerance = tolerance;
        self
    }

    /// Fixes the section length instead: every segment gets `⌈segment / length⌉` sections and
    /// the accuracy is only reported, not enforced.
    pub fn max_section_length(mut self, length: f64) -> Self {
        self.max_section_length = Some(length);
        self
    }

    /// Largest number of delay states the automatic choice may use.
    pub fn max_states(mut self, states: usize) -> Self {
        self.max_states = states;
        self
    }
}

/// What the Padé delays of a [`MultiPointInput`] achieve.
#[derive(Clone, Debug, PartialEq)]
pub struct DelayAccuracy {
    /// Section order `m`.
    pub order: usize,
    /// Number of sections per segment (between consecutive contact points).
    pub sections: Vec<usize>,
    /// Number of delay states (all segments).
    pub states: usize,
    /// `max_{i<j} |E_Padé[u_i u_j] − R(d_j − d_i)| / σ_u²`.
    pub covariance_error: f64,
    /// The same for the slopes: `max_{i<j} |E_Padé[u_i' u_j'] − R_{u'}(d_j − d_i)| / σ_{u'}²`.
    pub slope_covariance_error: f64,
}

/// One random profile seen at several contact points (the axles of a vehicle), at any speed.
///
/// The contact points trail the first one by the offsets `0 = d₀ < d₁ < … < d_{p−1}` (m): at
/// position `x` of the first, point `j` reads `u_j(x) = u(x − d_j)`. Between consecutive
/// points the profile is delayed in space by the segment `d_j − d_{j−1}`, each segment a
/// cascade of balanced Padé sections ([`PadeDelay`](super::PadeDelay)) driven by the previous
/// point's profile. With the shaping filter `ds/dx = F s + G ξ`, `u = H s`, the whole is one
/// spatial system on `z = [s; q₁; …]`:
///
/// $$ \frac{dz}{dx} = \mathbb F z + \mathbb G\\, \xi(x), \qquad u_j = \mathbb H_j z, \qquad
///    \frac{du_j}{dx} = \mathbb H_j \mathbb F z \quad (\mathbb H_j \mathbb G = 0), $$
///
/// moved into time by the exact transformation of [`ProfileInput`](super::ProfileInput)
/// (model X, `dx/dt = v(t)`):
///
/// $$ \dot z = v(t)\\, \mathbb F z + \sqrt{v(t)}\\, \mathbb G\\, w(t), \qquad
///    r = \begin{bmatrix} u_0 \\\\ \vdots \\\\ u_{p-1} \\\\ \dot u_0 \\\\ \vdots \\\\ \dot u_{p-1}
///    \end{bmatrix} = \begin{bmatrix} \mathbb H \\\\ v(t)\\, \mathbb H \mathbb F \end{bmatrix} z . $$
///
/// Because the delay is a *spatial* model, this is exact with respect to the spatial model
/// for any speed profile: the only approximation is Padé's, and it does not depend on `v(t)`.
/// The output order `[u; u̇]` is the input vector of a mechanical structure whose input points
/// are declared front to rear.
///
/// **Accuracy.** The all-pass sections reproduce every point's own spectrum exactly; only the
/// cross-covariances between points carry the Padé error. The exact stationary
/// cross-covariance of the profile at a distance `d` is
///
/// $$ R(d) = \mathrm E[u(x+d)\\,u(x)] = H e^{F d} P H^\mathsf T
///    = \int_{-\infty}^{\infty} S(\Omega) \cos(\Omega d)\\, d\Omega , $$
///
/// with `F P + P Fᵀ + G W Gᵀ = 0` (two-sided `S`). [`MultiPointInput::new`] raises the number
/// of sections until both `max_{i<j} |𝔼_Padé[u_i u_j] − R(d_j − d_i)| / σ_u²` and the same
/// measure for the slopes `u'` (whose spectrum is wider, so their error is larger; dampers
/// and wheel–rail forces see it) are below the requested tolerance, and reports what it
/// achieved ([`DelayAccuracy`]).
///
/// **Start of the run.** The stationary covariance ([`MultiPointInput::stationary_covariance`])
/// assumes that the profile is stationary and extends behind the start: at `t = 0` every
/// contact point already rolls on it. A profile that begins at the start of the run (nothing
/// behind it) cannot be represented; [`MultiPointInput::starting_at`] checks that the first
/// contact point is far enough along (`x₀ ≥ d_{p−1}`) for every point to be on the profile.
///
/// A random profile read at several contact points of a vehicle at speed profile `P`, as a
/// temporal [`LinearSystem`] with outputs `r = [u₀ … u_{p−1}, u̇₀ … u̇_{p−1}]` (see the
/// [`MultiPointInput`]).
///
/// ```
/// use randvib::excitation::{DelayOptions, IrregularityLevel, MultiPointInput, OreB176, SinusoidalSpeed};
/// use randvib::{LinearSystem, OutputMap};
/// let track = OreB176::paper(IrregularityLevel::Low);
/// // A two-axle bogie: the rear wheelset 2.5 m behind the front one.
/// let input = MultiPointInput::new(&track, SinusoidalSpeed::paper(), &[0.0, 2.5], DelayOptions::new())?;
/// assert!(input.accuracy().covariance_error < 1e-6 && input.accuracy().slope_covariance_error < 1e-6);
/// assert_eq!((input.output_dim(), input.noise_dim()), (4, 1));
/// # Ok::<(), randvib::Error>(())
/// ```
#[derive(Clone, Debug)]
pub struct MultiPointInput<P> {
    filter: ShapingFilter,
    speed: P,
    offsets: Vec<f64>,
    /// `𝔽` (per metre).
    f: Mat<f64>,
    /// `𝔾`.
    g: Vec<f64>,
    /// `ℍ` (`p × N`).
    h: Mat<f64>,
    /// `ℍ 𝔽` (`p × N`).
    hf: Mat<f64>,
    accuracy: DelayAccuracy,
}

/// The spatial system `(𝔽, 𝔾, ℍ)` of a filter and delay cascades.
struct Spatial {
    f: Mat<f64>,
    g: Vec<f64>,
    h: Mat<f64>,
}

fn mat_mul(a: MatRef<'_, f64>, b: MatRef<'_, f64>) -> Mat<f64> {
    let mut c = Mat::<f64>::zeros(a.nrows(), b.ncols());
    faer::linalg::matmul::matmul(c.as_mut(), faer::Accum::Replace, a, b, 1.0, faer::Par::Seq);
    c
}

/// Validates contact-point offsets `0 = d₀ < d₁ < …`.
pub(crate) fn check_offsets(offsets: &[f64]) -> Result<()> {
    if offsets.is_empty() {
        return Err(Error::InvalidModel {
            what: "no contact point: the axle offsets are empty",
            hint: "pass the offsets of the contact points behind the first one, starting with 0",
        });
    }
    for (j, &d) in offsets.iter().enumerate() {
        crate::check::finite("axle offset d_j (m)", d)?;
        if j == 0 && d != 0.0 {
            return Err(Error::OutOfRange {
                what: "offset d₀ of the first contact point (it is the reference: pass 0 first and the other offsets behind it)",
                value: d,
                min: 0.0,
                max: 0.0,
            });
        }
        if j > 0 {
            let spacing = d - offsets[j - 1];
            if d < 0.0 {
                return Err(Error::NonPositive {
                    what: "axle offset d_j behind the first contact point (m; offsets are distances behind the front axle, all positive)",
                    value: d,
                });
            }
            if spacing <= 0.0 {
                return Err(Error::InvalidModel {
                    what: if spacing == 0.0 {
                        "two contact points have the same offset (zero axle spacing)"
                    } else {
                        "the axle offsets are in the wrong order (they must increase from the front axle to the rear)"
                    },
                    hint: "list the offsets front to rear, strictly increasing: [0, d₁, d₂, …] with d₁ < d₂ < …",
                });
            }
        }
    }
    Ok(())
}

fn build_spatial(
    filter: &ShapingFilter,
    offsets: &[f64],
    order: usize,
    sections: &[usize],
) -> Result<Spatial> {
    let nf = filter.order();
    let p = offsets.len();
    let mut blocks = Vec::with_capacity(p.saturating_sub(1));
    let mut n = nf;
    for j in 1..p {
        let seg = offsets[j] - offsets[j - 1];
        let blk = cascade(order, sections[j - 1], seg / sections[j - 1] as f64)?;
        n += blk.1.len();
        blocks.push(blk);
    }
    let mut f = Mat::<f64>::zeros(n, n);
    for j in 0..nf {
        for i in 0..nf {
            f[(i, j)] = filter.f()[(i, j)];
        }
    }
    let mut g = vec![0.0; n];
    g[..nf].copy_from_slice(filter.g());
    let mut h = Mat::<f64>::zeros(p, n);
    for (j, &hj) in filter.h().iter().enumerate() {
        h[(0, j)] = hj;
    }
    let mut off = nf;
    for (k, (a, b, c, d)) in blocks.iter().enumerate() {
        let m = b.len();
        // dq/dx = A q + B y_prev,   y = C q + D y_prev.
        for j in 0..m {
            for i in 0..m {
                f[(off + i, off + j)] = a[(i, j)];
            }
        }
        for i in 0..m {
            for col in 0..n {
                f[(off + i, col)] += b[i] * h[(k, col)];
            }
        }
        for col in 0..n {
            h[(k + 1, col)] = d * h[(k, col)];
        }
        for i in 0..m {
            h[(k + 1, off + i)] += c[i];
        }
        off += m;
    }
    Ok(Spatial { f, g, h })
}

/// Largest relative errors of the cross-covariances of `u` and of `u'` between every pair of
/// contact points.
fn errors(filter: &ShapingFilter, offsets: &[f64], sp: &Spatial) -> Result<(f64, f64)> {
    let n = sp.f.nrows();
    let w = filter.intensity();
    let mut q = Mat::<f64>::zeros(n, n);
    for j in 0..n {
        for i in 0..n {
            q[(i, j)] = sp.g[i] * w * sp.g[j];
        }
    }
    let pz = crate::lyapunov::lyap(sp.f.as_ref(), q.as_ref())?;
    let hf = mat_mul(sp.h.as_ref(), sp.f.as_ref());
    let model_u = mat_mul(
        mat_mul(sp.h.as_ref(), pz.as_ref()).as_ref(),
        sp.h.transpose(),
    );
    let model_s = mat_mul(mat_mul(hf.as_ref(), pz.as_ref()).as_ref(), hf.transpose());
    let pf = filter.stationary_covariance()?;
    let (var_u, var_s) = (
        cross(filter, pf.as_ref(), 0.0, false)?,
        cross(filter, pf.as_ref(), 0.0, true)?,
    );
    let p = offsets.len();
    let (mut eu, mut es) = (0.0f64, 0.0f64);
    for i in 0..p {
        for j in i + 1..p {
            let d = offsets[j] - offsets[i];
            let ru = cross(filter, pf.as_ref(), d, false)?;
            let rs = cross(filter, pf.as_ref(), d, true)?;
            eu = eu.max((model_u[(i, j)] - ru).abs() / var_u);
            es = es.max((model_s[(i, j)] - rs).abs() / var_s);
        }
    }
    Ok((eu, es))
}

/// Exact `R(d) = H e^{Fd} P Hᵀ` (or with `H F` for the slope).
fn cross(filter: &ShapingFilter, pf: MatRef<'_, f64>, d: f64, slope: bool) -> Result<f64> {
    let nf = filter.order();
    let row = if slope {
        filter.slope_row()
    } else {
        filter.h().to_vec()
    };
    let mut fd = filter.f().to_owned();
    for j in 0..nf {
        for i in 0..nf {
            fd[(i, j)] *= d;
        }
    }
    let e = crate::linalg::expm::expm(fd.as_ref())?;
    let ep = mat_mul(e.as_ref(), pf);
    let mut s = 0.0;
    for i in 0..nf {
        for j in 0..nf {
            s += row[i] * ep[(i, j)] * row[j];
        }
    }
    Ok(s)
}

impl<P: SpeedProfile> MultiPointInput<P> {
    /// The profile of `spectrum` (anything with a shaping filter) read at contact points with
    /// offsets `offsets = [0, d₁, …]` (m, strictly increasing, front to rear) under `speed`,
    /// the delays sized by `options`.
    ///
    /// # Errors
    /// [`Error::InvalidModel`] for no offsets, offsets in the wrong order or repeated (zero
    /// spacing), or a profile that is not differentiable (`H G ≠ 0`) or of order 1;
    /// [`Error::OutOfRange`] for a first offset other than 0, a Padé order outside `1..=10`, a
    /// tolerance outside `(0, 1)` or too many sections; [`Error::NonPositive`] for a negative
    /// offset or a bad section length; [`Error::NoConvergence`] if the tolerance needs more
    /// than the allowed number of delay states; the errors of the spectrum's filter.
    pub fn new<S: ToShapingFilter + ?Sized>(
        spectrum: &S,
        speed: P,
        offsets: &[f64],
        options: DelayOptions,
    ) -> Result<Self> {
        check_offsets(offsets)?;
        let order = check_order(options.order)?;
        let tol = options.tolerance;
        if !(tol.is_finite() && tol > 0.0 && tol < 1.0) {
            return Err(Error::OutOfRange {
                what: "delay tolerance (relative cross-covariance error, e.g. 1e-6)",
                value: tol,
                min: 0.0,
                max: 1.0,
            });
        }
        let filter = spectrum.to_shaping_filter()?;
        if filter.order() < 2 {
            return Err(Error::InvalidModel {
                what: "a first-order shaping filter has no differentiable output",
                hint: "the vehicle needs u and its time derivative; use a spectrum decaying at least like Ω⁻⁴",
            });
        }
        let scale_hg = filter.h().iter().map(|x| x.abs()).fold(0.0, f64::max)
            * filter.g().iter().map(|x| x.abs()).fold(0.0, f64::max);
        if filter.feedthrough_of_slope().abs() > 1e-12 * scale_hg {
            return Err(Error::InvalidModel {
                what: "the shaping filter's output slope carries white noise (H G ≠ 0)",
                hint: "the spectrum must decay at least like Ω⁻⁴ for u̇ to exist; raise the relative degree",
            });
        }
        let segments: Vec<f64> = offsets.windows(2).map(|w| w[1] - w[0]).collect();
        let seg_max = segments.iter().copied().fold(0.0, f64::max);
        let count = |ell: f64| -> Vec<usize> {
            segments
                .iter()
                .map(|&s| ((s / ell) * (1.0 - 1e-12)).ceil().max(1.0) as usize)
                .collect()
        };
        let (spatial, sections, eu, es) = if segments.is_empty() {
            let sp = build_spatial(&filter, offsets, order, &[])?;
            (sp, Vec::new(), 0.0, 0.0)
        } else if let Some(ell) = options.max_section_length {
            crate::check::positive("maximum Padé section length (m)", ell)?;
            let sections = count(ell);
            for &s in &sections {
                super::delay::check_sections(s)?;
            }
            let sp = build_spatial(&filter, offsets, order, &sections)?;
            let (eu, es) = errors(&filter, offsets, &sp)?;
            (sp, sections, eu, es)
        } else {
            let mut k = 1usize;
            loop {
                let sections = count(seg_max / k as f64);
                let states: usize = sections.iter().sum::<usize>() * order;
                if states > options.max_states {
                    return Err(Error::NoConvergence {
                        what: "choice of the number of Padé sections for the requested delay tolerance",
                        iterations: k,
                        hint: "loosen DelayOptions::tolerance or raise DelayOptions::max_states",
                    });
                }
                let sp = build_spatial(&filter, offsets, order, &sections)?;
                let (eu, es) = errors(&filter, offsets, &sp)?;
                if eu.max(es) <= tol {
                    break (sp, sections, eu, es);
                }
                k += 1;
            }
        };
        let hf = mat_mul(spatial.h.as_ref(), spatial.f.as_ref());
        let states = spatial.f.nrows() - filter.order();
        Ok(Self {
            filter,
            speed,
            offsets: offsets.to_vec(),
            f: spatial.f,
            g: spatial.g,
            h: spatial.h,
            hf,
            accuracy: DelayAccuracy {
                order,
                sections,
                states,
                covariance_error: eu,
                slope_covariance_error: es,
            },
        })
    }

    /// Checks that with the first contact point at `x₀` (m from the start of the profile) at
    /// `t = 0` every contact point is on the profile, `x₀ ≥ d_{p−1}`, and returns the input
    /// unchanged. The model assumes a stationary profile under every point from `t = 0` on
    ///.
    ///
    /// # Errors
    /// [`Error::OutOfRange`] if the rear contact point would start before the profile begins
    /// (the delay is longer than the distance travelled at the start).
    pub fn starting_at(self, x0: f64) -> Result<Self> {
        crate::check::finite("start position x₀ of the first contact point (m)", x0)?;
        let last = *self.offsets.last().unwrap_or(&0.0);
        if x0 < last {
            return Err(Error::OutOfRange {
                what: "start position x₀ of the first contact point (m): the rear axle would start before the profile begins; the model assumes every axle on a stationary profile at t = 0, so start at least the largest axle offset along the profile",
                value: x0,
                min: last,
                max: f64::INFINITY,
            });
        }
        Ok(self)
    }

    /// The spatial shaping filter.
    pub fn filter(&self) -> &ShapingFilter {
        &self.filter
    }

    /// The speed profile.
    pub fn speed_profile(&self) -> &P {
        &self.speed
    }

    /// The contact-point offsets `[0, d₁, …]` (m).
    pub fn offsets(&self) -> &[f64] {
        &self.offsets
    }

    /// Number `p` of contact points.
    pub fn points(&self) -> usize {
        self.offsets.len()
    }

    /// What the delays achieve (sections, states, cross-covariance errors).
    pub fn accuracy(&self) -> &DelayAccuracy {
        &self.accuracy
    }

    /// The spatial drift `𝔽` (per metre).
    pub fn spatial_drift(&self) -> MatRef<'_, f64> {
        self.f.as_ref()
    }

    /// The spatial noise input `𝔾`.
    pub fn spatial_input(&self) -> &[f64] {
        &self.g
    }

    /// The rows `ℍ` (`p × N`): `u_j = ℍ_j z`.
    pub fn profile_rows(&self) -> MatRef<'_, f64> {
        self.h.as_ref()
    }

    /// The rows `ℍ 𝔽` (`p × N`): `du_j/dx = ℍ_j 𝔽 z` (so `u̇_j = v(t) ℍ_j 𝔽 z`).
    pub fn slope_rows(&self) -> MatRef<'_, f64> {
        self.hf.as_ref()
    }

    /// The stationary covariance of `z` (independent of speed): `𝔽 P + P 𝔽ᵀ + 𝔾 W 𝔾ᵀ = 0`.
    /// Use it as `K(0)`: it assumes every contact point on a stationary profile at `t = 0`.
    ///
    /// # Errors
    /// The errors of [`crate::lyapunov::lyap`].
    pub fn stationary_covariance(&self) -> Result<Mat<f64>> {
        let n = self.f.nrows();
        let w = self.filter.intensity();
        let mut q = Mat::<f64>::zeros(n, n);
        for j in 0..n {
            for i in 0..n {
                q[(i, j)] = self.g[i] * w * self.g[j];
            }
        }
        crate::lyapunov::lyap(self.f.as_ref(), q.as_ref())
    }

    /// The exact stationary cross-covariance `R(d) = E[u(x + d) u(x)] = H e^{Fd} P Hᵀ` of the
    /// profile (no delay approximation), for `d ≥ 0`.
    ///
    /// # Errors
    /// [`Error::Negative`] for a negative or non-finite `d`; the errors of the matrix
    /// exponential and of the stationary covariance.
    pub fn exact_cross_covariance(&self, d: f64) -> Result<f64> {
        crate::check::non_negative("distance d between two contact points (m)", d)?;
        let pf = self.filter.stationary_covariance()?;
        cross(&self.filter, pf.as_ref(), d, false)
    }
}

impl<P: SpeedProfile> LinearSystem for MultiPointInput<P> {
    fn state_dim(&self) -> usize {
        self.f.nrows()
    }

    fn noise_dim(&self) -> usize {
        1
    }

    fn drift_into(&self, t: f64, a: MatMut<'_, f64>) {
        let mut a = a;
        let v = self.speed.speed(t);
        let n = self.f.nrows();
        for j in 0..n {
            for i in 0..n {
                a[(i, j)] = v * self.f[(i, j)];
            }
        }
    }

    fn diffusion_into(&self, t: f64, b: MatMut<'_, f64>) {
        let mut b = b;
        let sv = self.speed.speed(t).sqrt();
        for (i, &gi) in self.g.iter().enumerate() {
            b[(i, 0)] = sv * gi;
        }
    }

    fn noise_intensity_into(&self, w: MatMut<'_, f64>) {
        let mut w = w;
        w[(0, 0)] = self.filter.intensity();
    }

    fn is_time_invariant(&self) -> bool {
        self.speed.is_constant()
    }

    /// The speed profile's kinks: `A(t)` and `B(t)` are functions of `v(t)`.
    fn breakpoints(&self) -> Vec<f64> {
        self.speed.kinks().to_vec()
    }

    /// `Ȧ = v̇ F`.
    fn drift_rate_into(&self, t: f64, a_dot: MatMut<'_, f64>) -> bool {
        let mut a_dot = a_dot;
        let dv = self.speed.acceleration(t);
        let n = self.f.nrows();
        for j in 0..n {
            for i in 0..n {
                a_dot[(i, j)] = dv * self.f[(i, j)];
            }
        }
        true
    }
}

impl<P: SpeedProfile> OutputMap for MultiPointInput<P> {
    /// Outputs `[u₀ … u_{p−1}, u̇₀ … u̇_{p−1}]`.
    fn output_dim(&self) -> usize {
        2 * self.offsets.len()
    }

    fn output_into(&self, t: f64, c: MatMut<'_, f64>) {
        let mut c = c;
        let v = self.speed.speed(t);
        let (p, n) = (self.offsets.len(), self.f.nrows());
        for j in 0..n {
            for i in 0..p {
                c[(i, j)] = self.h[(i, j)];
                c[(p + i, j)] = v * self.hf[(i, j)];
            }
        }
    }

    fn is_output_constant(&self) -> bool {
        self.speed.is_constant()
    }

    fn columns(&self) -> Option<usize> {
        Some(self.f.nrows())
    }

    /// Zero for the displacements, `v̇` times the slope rows for the velocities.
    fn output_rate_into(&self, t: f64, c_dot: MatMut<'_, f64>) -> bool {
        let mut c_dot = c_dot;
        let dv = self.speed.acceleration(t);
        let (p, n) = (self.offsets.len(), self.f.nrows());
        for j in 0..n {
            for i in 0..p {
                c_dot[(i, j)] = 0.0;
                c_dot[(p + i, j)] = dv * self.hf[(i, j)];
            }
        }
        true
    }
}
