//! Spatial shaping filters.
//!
//! A spatial shaping filter turns spatial white noise `ξ(x)`,
//! `E[ξ(x₁) ξ(x₂)] = W δ(x₂ − x₁)`, into a stationary random profile `u(x)`:
//!
//! $$ \frac{ds}{dx} = F s + G\\, \xi(x), \qquad u = H s, $$
//!
//! whose two-sided density per rad/m is `S₂(Ω) = (W / 2π) |H (iΩ I − F)⁻¹ G|²` and whose
//! stationary covariance `P` solves `F P + P Fᵀ + G W Gᵀ = 0` (so `σ²_u = H P Hᵀ`).
//!
//! [`RationalSpectrum::shaping_filter`](super::RationalSpectrum::shaping_filter) builds the
//! exact filter of a rational spectrum
//! `κ |n(iΩ)|²/|d(iΩ)|²` in controllable canonical form: `s = [u₀, u₀', …, u₀^{(N−1)}]` with
//! `d(d/dx) u₀ = ξ`, `u = n(d/dx) u₀`, so `F` is the companion matrix of `d`, `G = e_N`,
//! `H = [n₀, n₁, …, 0]`, and `W` is the intensity of white noise of constant density `κ` in
//! the spectrum's convention (`W = 2π κ` two-sided, `π κ` one-sided).
//!
//! A shaping filter is itself a [`LinearSystem`] in the independent variable `x` (read `t` as
//! the distance), with the single output `u`.

use super::small::{require_stable, transfer};
use super::spectrum::Convention;
use crate::check;
use crate::error::{Error, Result};
use crate::system::{LinearSystem, OutputMap};
use faer::{Mat, MatMut, MatRef};

/// A spatial shaping filter `ds/dx = F s + G ξ(x)`, `u = H s`, `E[ξ ξ] = W δ`.
#[derive(Clone, Debug, PartialEq)]
pub struct ShapingFilter {
    f: Mat<f64>,
    g: Vec<f64>,
    h: Vec<f64>,
    intensity: f64,
}

impl ShapingFilter {
    /// A filter from its matrices: `F` (`N × N`, asymptotically stable), `G` and `H` (length
    /// `N`) and the spatial white-noise intensity `W ≥ 0`.
    ///
    /// # Errors
    /// [`Error::DimensionMismatch`] for inconsistent sizes, [`Error::NonFinite`] for NaN or
    /// infinite entries, [`Error::Negative`] for `W < 0`, [`Error::Unstable`] if `F` has an
    /// eigenvalue with non-negative real part (no stationary profile exists),
    /// [`Error::NonPositive`] for an empty filter.
    pub fn new(f: Mat<f64>, g: Vec<f64>, h: Vec<f64>, intensity: f64) -> Result<Self> {
        let n = f.nrows();
        check::positive("shaping filter order", n as f64)?;
        check::shape("shaping filter F", f.as_ref(), n, n)?;
        check::finite_mat("shaping filter F", f.as_ref())?;
        for (what, v) in [("shaping filter G", &g), ("shaping filter H", &h)] {
            if v.len() != n {
                return Err(Error::DimensionMismatch {
                    what,
                    expected: (n, 1),
                    found: (v.len(), 1),
                });
            }
            for (i, &x) in v.iter().enumerate() {
                if !x.is_finite() {
                    return Err(Error::NonFinite {
                        what,
                        row: i,
                        col: 0,
                        value: x,
                    });
                }
            }
        }
        check::non_negative("spatial white-noise intensity W", intensity)?;
        require_stable("shaping filter matrix F", f.as_ref())?;
        Ok(Self { f, g, h, intensity })
    }

    /// A filter from matrices the caller has already validated (a realization built by this
    /// crate from a validated spectrum).
    pub(crate) fn from_validated(f: Mat<f64>, g: Vec<f64>, h: Vec<f64>, intensity: f64) -> Self {
        Self { f, g, h, intensity }
    }

    /// Filter order `N` (state dimension).
    pub fn order(&self) -> usize {
        self.f.nrows()
    }

    /// `F`.
    pub fn f(&self) -> MatRef<'_, f64> {
        self.f.as_ref()
    }

    /// `G`.
    pub fn g(&self) -> &[f64] {
        &self.g
    }

    /// `H` (the output row, `u = H s`).
    pub fn h(&self) -> &[f64] {
        &self.h
    }

    /// The spatial white-noise intensity `W`, `E[ξ(x₁) ξ(x₂)] = W δ(x₂ − x₁)`.
    pub fn intensity(&self) -> f64 {
        self.intensity
    }

    /// The slope row `H F`, so that `du/dx = H F s` whenever `H G = 0` (relative degree ≥ 2).
    pub fn slope_row(&self) -> Vec<f64> {
        let n = self.order();
        (0..n)
            .map(|j| (0..n).map(|k| self.h[k] * self.f[(k, j)]).sum())
            .collect()
    }

    /// `H G`: zero exactly when the profile `u` is differentiable (its slope carries no
    /// white noise).
    pub fn feedthrough_of_slope(&self) -> f64 {
        self.h.iter().zip(&self.g).map(|(a, b)| a * b).sum()
    }

    /// Output density at wavenumber `omega` (rad/m), two-sided:
    /// `(W/2π) |H (iΩ I − F)⁻¹ G|²`, computed from the state-space matrices.
    pub fn output_psd(&self, omega: f64) -> f64 {
        let t = transfer(self.f.as_ref(), &self.g, &self.h, omega);
        Convention::TWO_SIDED_ANGULAR.white_noise_level(self.intensity) * t.norm_sqr()
    }

    /// Output density in convention `to`, at `frequency` in the unit of `to`.
    pub fn output_psd_in(&self, frequency: f64, to: Convention) -> f64 {
        let omega = to.convert_frequency(frequency, Convention::TWO_SIDED_ANGULAR);
        Convention::TWO_SIDED_ANGULAR.convert_density(self.output_psd(omega), to)
    }

    /// The stationary covariance `P` of the state: `F P + P Fᵀ + G W Gᵀ = 0`
    /// ([`crate::lyapunov::lyap`]).
    ///
    /// # Errors
    /// [`Error::SingularEquation`] if the Lyapunov operator is singular (cannot happen for a
    /// filter that passed the stability check, barring extreme scaling).
    pub fn stationary_covariance(&self) -> Result<Mat<f64>> {
        let n = self.order();
        let mut q = Mat::<f64>::zeros(n, n);
        for j in 0..n {
            for i in 0..n {
                q[(i, j)] = self.g[i] * self.intensity * self.g[j];
            }
        }
        crate::lyapunov::lyap(self.f.as_ref(), q.as_ref())
    }

    /// The stationary variance `σ²_u = H P Hᵀ`.
    ///
    /// # Errors
    /// As [`stationary_covariance`](Self::stationary_covariance).
    pub fn stationary_variance(&self) -> Result<f64> {
        let p = self.stationary_covariance()?;
        let n = self.order();
        let mut s = 0.0;
        for i in 0..n {
            for j in 0..n {
                s += self.h[i] * p[(i, j)] * self.h[j];
            }
        }
        if !s.is_finite() {
            return Err(Error::NonFinite {
                what: "stationary variance H P Hᵀ of the shaping filter (it overflows: rescale the units of the profile or the level)",
                row: 0,
                col: 0,
                value: s,
            });
        }
        Ok(s)
    }
}

impl LinearSystem for ShapingFilter {
    fn state_dim(&self) -> usize {
        self.order()
    }

    fn noise_dim(&self) -> usize {
        1
    }

    fn drift_into(&self, _x: f64, a: MatMut<'_, f64>) {
        let mut a = a;
        a.copy_from(&self.f);
    }

    fn diffusion_into(&self, _x: f64, b: MatMut<'_, f64>) {
        let mut b = b;
        for (i, &gi) in self.g.iter().enumerate() {
            b[(i, 0)] = gi;
        }
    }

    fn noise_intensity_into(&self, w: MatMut<'_, f64>) {
        let mut w = w;
        w[(0, 0)] = self.intensity;
    }

    fn is_time_invariant(&self) -> bool {
        true
    }
}

impl OutputMap for ShapingFilter {
    fn output_dim(&self) -> usize {
        1
    }

    fn output_into(&self, _x: f64, c: MatMut<'_, f64>) {
        let mut c = c;
        for (j, &hj) in self.h.iter().enumerate() {
            c[(0, j)] = hj;
        }
    }

    fn is_output_constant(&self) -> bool {
        true
    }
    fn columns(&self) -> Option<usize> {
        Some(LinearSystem::state_dim(self))
    }
}

/// What physical quantity a profile is, so that inputs combining several profiles (two rails,
/// [`MultiProfileInput::two_rails`](super::MultiProfileInput::two_rails)) can refuse one of
/// the wrong kind or unit.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ProfileQuantity {
    /// Not declared (a user filter or a spectrum with user parameters): the caller's
    /// declaration is taken as it is.
    Unspecified,
    /// Vertical level of a rail, or the elevation of a road track (m).
    VerticalLevel,
    /// Lateral alignment of a rail (m).
    LateralAlignment,
    /// Cross-level as an angle: the rail height difference over the distance `2b` of the
    /// contact points (rad).
    CrossLevelAngle,
    /// Cross-level as the rail height difference (m).
    CrossLevelHeight,
    /// Gauge deviation (m, lateral).
    Gauge,
}

/// Anything that yields a spatial shaping filter: a spectrum with an exact finite-state
/// realization, or a filter itself.
pub trait ToShapingFilter {
    /// The spatial shaping filter.
    ///
    /// # Errors
    /// Implementation-specific (none for the crate's own spectra).
    fn to_shaping_filter(&self) -> Result<ShapingFilter>;

    /// What the profile is ([`ProfileQuantity::Unspecified`] unless the spectrum knows).
    fn quantity(&self) -> ProfileQuantity {
        ProfileQuantity::Unspecified
    }
}

impl ToShapingFilter for ShapingFilter {
    fn to_shaping_filter(&self) -> Result<ShapingFilter> {
        Ok(self.clone())
    }
}
