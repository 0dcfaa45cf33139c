//! Moving a spatial shaping filter into time.
//!
//! A vehicle at position `x(t)`, speed `v(t) = ẋ(t) > 0`, sees the profile `u(x(t))` of a
//! spatial shaping filter `ds/dx = F s + G ξ(x)`, `u = H s`, `E[ξ(x₁) ξ(x₂)] = W δ(x₂ − x₁)`.
//! Two temporal models are offered, selected by [`MovingInput`]:
//!
//! **X — exact time transformation** ([`MovingInput::Exact`]). Since
//! `δ(x(t₁) − x(t₂)) = δ(t₁ − t₂) / v`, the spatial noise along the path is
//! `ξ(x(t)) = w(t)/√v(t)` with `E[w(t₁) w(t₂)] = W δ(t₂ − t₁)`, and `ds/dt = v ds/dx`:
//!
//! $$ \dot s = v(t) F s + \sqrt{v(t)}\\, G\\, w(t), \qquad u = H s, \qquad
//!    \dot u = v(t)\\, H F s \quad (H G = 0). $$
//!
//! It is exact for any speed history: the state covariance obeys
//! `K̇ = v(t) (F K + K Fᵀ + G W Gᵀ)`, so the spatial stationary covariance `P` stays
//! stationary whatever `v(t)` does. The output row of `u̇` is time-varying.
//!
//! **F — frozen speed** ([`MovingInput::Frozen`], the source paper's approach). At a constant
//! speed `v` the temporal filter is the one above; change to the coordinates
//! `z = O(v) s`, `O(v) = [H; H vF; …; H (vF)^{N−1}]`, i.e. `z = [u, u̇, ü, …]`, and then let
//! `v → v(t)` in the resulting matrices:
//!
//! $$ \dot z = O(v) vF O(v)^{-1} z + \sqrt v\\, O(v) G\\, w, \qquad u = z_0, \quad \dot u = z_1. $$
//!
//! With `O(v) = D(v) O(1)`, `D(v) = diag(1, v, …, v^{N−1})`, the drift is
//! `A_{ij}(v) = v^{1+i−j} M_{ij}` with the constant `M = O(1) F O(1)⁻¹`, and the noise input
//! is `B_i(v) = v^{i+1/2} (O(1) G)_i`, so no matrix is inverted after construction. For ORE
//! B176 (`a = Ω_r`, `b = Ω_c`) this is
//!
//! $$ \ddot u + (a+b) v(t) \dot u + a b v(t)^2 u = v(t)^{3/2} w(t), $$
//!
//! the corrected form of the paper's filter. It is exact at constant speed and drops the
//! `v̇/v` terms otherwise (0.04 % for the paper's profile, a few per cent for fast speed
//! changes).
//!
//! With [`OreB176::paper`](super::OreB176::paper) the noise intensity is the paper's,
//! `E[w(t₁) w(t₂)] = 2π S₀ δ(t₂ − t₁)`, `S₀ = A Ω_c²`.

use super::shaping::{ShapingFilter, ToShapingFilter};
use super::small::solve_real;
use super::speed::SpeedProfile;
use crate::error::{Error, Result};
use crate::system::{DrivenSystem, LinearSystem, OutputMap};
use faer::{Mat, MatMut, MatRef};

/// How a spatial filter is moved into time: the two moving-input models.
///
/// The same two words are used everywhere in the crate: the docs' "model F" / "model X", the
/// examples' `--model frozen|exact`, and these variants.
///
/// **Which to use.** [`Exact`](Self::Exact) (X) unless you need to reproduce frozen-speed
/// results: it is exact for any speed history, works for any filter order, and keeps a
/// stationary profile stationary. [`Frozen`](Self::Frozen) (F) is the classical approach (and
/// the source paper's): exact at constant speed, it drops the `v̇/v` terms, which costs 0.04 %
/// on the paper's slow 120 s speed cycle and a few per cent for a 5 s cycle; it needs a
/// filter of order ≥ 2 observable from `u`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum MovingInput {
    /// Model F, frozen speed: the constant-speed filter in derivative coordinates `[u, u̇, …]`
    /// with the speed then made time-varying (the source paper's approach).
    Frozen,
    /// Model X, exact time transformation: `ṡ = v(t) F s + √v(t) G w(t)`, exact for any speed
    /// history.
    Exact,
}

/// A random profile (rail track or road) under a moving vehicle: a spatial shaping filter seen
/// from a vehicle with a speed profile `P`, as a temporal [`LinearSystem`] with outputs
/// `z = [u, u̇]`, by the frozen-speed model F or the exact model X ([`MovingInput`]).
///
/// ```
/// use randvib::excitation::{IrregularityLevel, MovingInput, OreB176, SinusoidalSpeed, ProfileInput};
/// use randvib::{LinearSystem, OutputMap};
/// let track = OreB176::paper(IrregularityLevel::Low);
/// let input = ProfileInput::new(&track, SinusoidalSpeed::paper(), MovingInput::Frozen)?;
/// assert_eq!((input.state_dim(), input.noise_dim(), input.output_dim()), (2, 1, 2));
/// # Ok::<(), randvib::Error>(())
/// ```
#[derive(Clone, Debug)]
pub struct ProfileInput<P> {
    filter: ShapingFilter,
    speed: P,
    model: MovingInput,
    /// `H F` (slope row).
    slope: Vec<f64>,
    /// `O(1)`.
    obs: Mat<f64>,
    /// `M = O(1) F O(1)⁻¹`.
    m: Mat<f64>,
    /// `O(1) G`.
    og: Vec<f64>,
    /// Whether `u̇` exists (`H G = 0` and order ≥ 2).
    slope_defined: bool,
}

/// `H G = 0` to round-off: the filter's profile is differentiable.
fn slope_is_defined(filter: &ShapingFilter) -> bool {
    let scale_hg = filter.h().iter().map(|x| x.abs()).fold(0.0, f64::max)
        * filter.g().iter().map(|x| x.abs()).fold(0.0, f64::max);
    filter.feedthrough_of_slope().abs() <= 1e-12 * scale_hg
}

/// Whether column `col` of the structure's input matrix `E_s(0)` has a non-zero entry.
fn uses_input<D: DrivenSystem + ?Sized>(structure: &D, col: usize) -> bool {
    let mut e = Mat::<f64>::zeros(structure.state_dim(), structure.input_dim());
    structure.input_matrix_into(0.0, e.as_mut());
    (0..e.nrows()).any(|i| e[(i, col)] != 0.0)
}

/// The former name of [`ProfileInput`] (a road is not a track).
#[deprecated(since = "0.2.0", note = "renamed `ProfileInput`")]
pub type TrackInput<P> = ProfileInput<P>;

impl<P: SpeedProfile> ProfileInput<P> {
    /// `s F` into `out` (the exact input's `A = v F` and `Ȧ = v̇ F`).
    fn scaled_f(&self, s: f64, out: MatMut<'_, f64>) {
        let mut out = out;
        let (f, n) = (self.filter.f(), self.filter.order());
        for j in 0..n {
            for i in 0..n {
                out[(i, j)] = s * f[(i, j)];
            }
        }
    }

    /// Index of the output `u`.
    pub const U: usize = 0;
    /// Index of the output `u̇` (time derivative).
    pub const U_DOT: usize = 1;

    /// The moving input of `spectrum` (anything with a shaping filter: [`OreB176`](super::OreB176),
    /// [`RationalSpectrum`](super::RationalSpectrum), [`ShapingFilter`]) under `speed`, with
    /// model `model`.
    ///
    /// # Errors
    /// [`Error::InvalidModel`] if the filter's profile is not differentiable (`H G ≠ 0`: the
    /// spectrum decays only like `Ω⁻²`, so `u̇` would contain white noise) or has order 1;
    /// [`Error::Singular`] if the filter is not observable from `u` (model F needs the
    /// derivative coordinates); errors of the spectrum's own filter construction.
    pub fn new<S: ToShapingFilter + ?Sized>(
        spectrum: &S,
        speed: P,
        model: MovingInput,
    ) -> Result<Self> {
        let filter = spectrum.to_shaping_filter()?;
        if filter.order() < 2 {
            return Err(Error::InvalidModel {
                what: "a first-order shaping filter has no differentiable output",
                hint: "this structure needs u and its time derivative; use a spectrum decaying at least like Ω⁻⁴, or ProfileInput::for_structure / displacement_only when no damper sits at the input point",
            });
        }
        if !slope_is_defined(&filter) {
            return Err(Error::InvalidModel {
                what: "the shaping filter's output slope carries white noise (H G ≠ 0)",
                hint: "the spectrum must decay at least like Ω⁻⁴ for u̇ to exist; raise the relative degree, or use ProfileInput::for_structure / displacement_only when no damper sits at the input point",
            });
        }
        Self::build(filter, speed, model, true)
    }

    /// The moving input of `spectrum` for a structure that may not need `u̇`: decided from the
    /// structure's input matrix. If column [`U_DOT`](Self::U_DOT) of `E_s(0)` is zero (no
    /// damper at the input point: a quarter car without tyre damping), any filter is accepted
    /// ([`displacement_only`](Self::displacement_only)); otherwise `u̇` is really needed and
    /// this is [`new`](Self::new). A time-varying structure must keep that column zero at all
    /// times; [`Series::new`](crate::system::Series::new) checks it again at `t = 0`.
    ///
    /// # Errors
    /// [`Error::DimensionMismatch`] if the structure does not take the two inputs `[u, u̇]`;
    /// the errors of [`new`](Self::new) when the structure uses `u̇`, and of
    /// [`displacement_only`](Self::displacement_only) otherwise.
    pub fn for_structure<S: ToShapingFilter + ?Sized, D: DrivenSystem + ?Sized>(
        spectrum: &S,
        speed: P,
        model: MovingInput,
        structure: &D,
    ) -> Result<Self> {
        if structure.input_dim() != 2 {
            return Err(Error::DimensionMismatch {
                what: "structure inputs (a moving profile feeds r = [u, u̇])",
                expected: (2, 1),
                found: (structure.input_dim(), 1),
            });
        }
        if uses_input(structure, Self::U_DOT) {
            Self::new(spectrum, speed, model)
        } else {
            Self::displacement_only(spectrum, speed, model)
        }
    }

    /// The moving input of any shaping filter, including first-order ones (a road density
    /// `∝ Ω⁻²`) and filters with `H G ≠ 0`, whose slope carries white noise: the output
    /// [`U`](Self::U) is `u` as always, the output [`U_DOT`](Self::U_DOT) is then not defined
    /// ([`output_defined`](OutputMap::output_defined) is `false`, its row is written as zeros)
    /// and a [`Series`](crate::system::Series) refuses a structure that uses it. For a
    /// differentiable filter this is the same input as [`new`](Self::new).
    ///
    /// # Errors
    /// [`Error::Singular`] if model F is asked for and the filter is not observable from `u`;
    /// errors of the spectrum's own filter construction.
    pub fn displacement_only<S: ToShapingFilter + ?Sized>(
        spectrum: &S,
        speed: P,
        model: MovingInput,
    ) -> Result<Self> {
        let filter = spectrum.to_shaping_filter()?;
        let defined = filter.order() >= 2 && slope_is_defined(&filter);
        Self::build(filter, speed, model, defined)
    }

    /// Whether the output `u̇` exists (the filter's profile is differentiable).
    pub fn has_slope(&self) -> bool {
        self.slope_defined
    }

    fn build(
        filter: ShapingFilter,
        speed: P,
        model: MovingInput,
        slope_defined: bool,
    ) -> Result<Self> {
        let n = filter.order();
        let f = filter.f();
        // Observability matrix O(1) = [H; H F; …].
        let mut obs = Mat::<f64>::zeros(n, n);
        let mut row = filter.h().to_vec();
        for i in 0..n {
            for j in 0..n {
                obs[(i, j)] = row[j];
            }
            row = (0..n)
                .map(|j| (0..n).map(|k| row[k] * f[(k, j)]).sum())
                .collect();
        }
        // M = O F O⁻¹: solve Mᵀ from Oᵀ Mᵀ = (O F)ᵀ, column by column.
        let of = mat_mul(obs.as_ref(), f);
        let mut m = Mat::<f64>::zeros(n, n);
        for i in 0..n {
            let mut rhs: Vec<f64> = (0..n).map(|j| of[(i, j)]).collect();
            solve_real(
                "observability matrix of the shaping filter (the profile must be observable from u)",
                obs.transpose().to_owned(),
                &mut rhs,
            )?;
            for j in 0..n {
                m[(i, j)] = rhs[j];
            }
        }
        let og: Vec<f64> = (0..n)
            .map(|i| (0..n).map(|k| obs[(i, k)] * filter.g()[k]).sum())
            .collect();
        let slope = filter.slope_row();
        Ok(Self {
            filter,
            speed,
            model,
            slope,
            obs,
            m,
            og,
            slope_defined,
        })
    }

    /// The spatial filter.
    pub fn filter(&self) -> &ShapingFilter {
        &self.filter
    }

    /// The speed profile.
    pub fn speed_profile(&self) -> &P {
        &self.speed
    }

    /// The model in use.
    pub fn model(&self) -> MovingInput {
        self.model
    }

    /// The same input with the other (or the same) model.
    pub fn with_model(mut self, model: MovingInput) -> Self {
        self.model = model;
        self
    }

    /// The stationary state covariance at the speed `v(t)`: for model X the spatial `P`
    /// (independent of speed), for model F `O(v) P O(v)ᵀ`. Use it as `K(0)` to start a
    /// covariance analysis in the stationary state.
    ///
    /// # Errors
    /// [`Error::NonFinite`] for a non-finite `t` or a covariance that overflows (the model F
    /// transformation scales by powers of `v(t)`), and the errors of
    /// [`ShapingFilter::stationary_covariance`].
    pub fn stationary_covariance(&self, t: f64) -> Result<Mat<f64>> {
        crate::check::finite("time t of the stationary covariance", t)?;
        let p = self.filter.stationary_covariance()?;
        let k = match self.model {
            MovingInput::Exact => p,
            MovingInput::Frozen => {
                let n = self.filter.order();
                let v = self.speed.speed(t);
                let mut o = self.obs.clone();
                for i in 0..n {
                    let s = v.powi(i as i32);
                    for j in 0..n {
                        o[(i, j)] *= s;
                    }
                }
                let op = mat_mul(o.as_ref(), p.as_ref());
                mat_mul(op.as_ref(), o.transpose())
            }
        };
        crate::check::finite_mat(
            "stationary covariance of the moving input (it overflows: rescale the units)",
            k.as_ref(),
        )?;
        Ok(k)
    }
}

fn mat_mul(a: MatRef<'_, f64>, b: MatRef<'_, f64>) -> Mat<f64> {
    let mut c = Mat::<f64>::zeros(a.nrows(), b.ncols());
    for j in 0..b.ncols() {
        for k in 0..a.ncols() {
            let bkj = b[(k, j)];
            for i in 0..a.nrows() {
                c[(i, j)] += a[(i, k)] * bkj;
            }
        }
    }
    c
}

impl<P: SpeedProfile> LinearSystem for ProfileInput<P> {
    fn state_dim(&self) -> usize {
        self.filter.order()
    }

    fn noise_dim(&self) -> usize {
        1
    }

    fn drift_into(&self, t: f64, a: MatMut<'_, f64>) {
        let mut a = a;
        let v = self.speed.speed(t);
        let n = self.filter.order();
        match self.model {
            MovingInput::Exact => self.scaled_f(v, a),
            MovingInput::Frozen => {
                for j in 0..n {
                    for i in 0..n {
                        a[(i, j)] = v.powi(1 + i as i32 - j as i32) * self.m[(i, j)];
                    }
                }
            }
        }
    }

    fn diffusion_into(&self, t: f64, b: MatMut<'_, f64>) {
        let mut b = b;
        let v = self.speed.speed(t);
        let sv = v.sqrt();
        match self.model {
            MovingInput::Exact => {
                for (i, &gi) in self.filter.g().iter().enumerate() {
                    b[(i, 0)] = sv * gi;
                }
            }
            MovingInput::Frozen => {
                for (i, &ogi) in self.og.iter().enumerate() {
                    b[(i, 0)] = v.powi(i as i32) * sv * ogi;
                }
            }
        }
    }

    fn noise_intensity_into(&self, w: MatMut<'_, f64>) {
        let mut w = w;
        w[(0, 0)] = self.filter.intensity();
    }

    fn is_time_invariant(&self) -> bool {
        self.speed.is_constant()
    }

    /// The speed profile's kinks ([`SpeedProfile::kinks`]): `A(t)` and `B(t)` are functions
    /// of `v(t)`.
    fn breakpoints(&self) -> Vec<f64> {
        self.speed.kinks().to_vec()
    }

    /// `Ȧ = v̇ F` (exact input), `Ȧᵢⱼ = (1 + i − j) v^{i−j} v̇ mᵢⱼ` (frozen input), with
    /// `v̇` the profile's [`acceleration`](SpeedProfile::acceleration).
    fn drift_rate_into(&self, t: f64, a_dot: MatMut<'_, f64>) -> bool {
        let mut a_dot = a_dot;
        let (v, dv) = (self.speed.speed(t), self.speed.acceleration(t));
        let n = self.filter.order();
        match self.model {
            MovingInput::Exact => self.scaled_f(dv, a_dot),
            MovingInput::Frozen => {
                for j in 0..n {
                    for i in 0..n {
                        let power = 1 + i as i32 - j as i32;
                        a_dot[(i, j)] = if power == 0 {
                            0.0
                        } else {
                            f64::from(power) * v.powi(power - 1) * dv * self.m[(i, j)]
                        };
                    }
                }
            }
        }
        true
    }
}

impl<P: SpeedProfile> OutputMap for ProfileInput<P> {
    /// Outputs `[u, u̇]`.
    fn output_dim(&self) -> usize {
        2
    }

    fn output_into(&self, t: f64, c: MatMut<'_, f64>) {
        let mut c = c;
        match self.model {
            MovingInput::Exact => {
                let v = if self.slope_defined {
                    self.speed.speed(t)
                } else {
                    0.0
                };
                for (j, (&hj, &sj)) in self.filter.h().iter().zip(&self.slope).enumerate() {
                    c[(0, j)] = hj;
                    c[(1, j)] = v * sj;
                }
            }
            MovingInput::Frozen => {
                c.fill(0.0);
                c[(0, 0)] = 1.0;
                if self.slope_defined {
                    c[(1, 1)] = 1.0;
                }
            }
        }
    }

    fn is_output_constant(&self) -> bool {
        self.model == MovingInput::Frozen || self.speed.is_constant()
    }
    fn columns(&self) -> Option<usize> {
        Some(LinearSystem::state_dim(self))
    }

    /// `u` always; `u̇` only for a differentiable profile ([`ProfileInput::has_slope`]).
    fn output_defined(&self, index: usize) -> bool {
        index == Self::U || (index == Self::U_DOT && self.slope_defined)
    }

    /// Zero but for the exact input's slope row, `v̇ s`.
    fn output_rate_into(&self, t: f64, c_dot: MatMut<'_, f64>) -> bool {
        let mut c_dot = c_dot;
        c_dot.fill(0.0);
        if self.model == MovingInput::Exact && self.slope_defined {
            let dv = self.speed.acceleration(t);
            for (j, &sj) in self.slope.iter().enumerate() {
                c_dot[(1, j)] = dv * sj;
            }
        }
        true
    }
}
