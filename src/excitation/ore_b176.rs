//! The ORE B176 (ERRI B176) track irregularity spectrum.
//!
//! $$ S(\Omega) = \frac{A\\, \Omega_c^2}{(\Omega^2 + \Omega_r^2)(\Omega^2 + \Omega_c^2)},
//!    \qquad \Omega_r = 0.0206\ \text{rad/m},\ \Omega_c = 0.8246\ \text{rad/m}, $$
//!
//! with `Ω` the spatial angular frequency (rad/m) and `A` in m·rad:
//!
//! | component                    | low irregularity | high irregularity |
//! |------------------------------|------------------|-------------------|
//! | vertical level `A_v`         | 4.032e-7         | 1.080e-6          |
//! | lateral alignment `A_a`      | 2.119e-7         | 6.125e-7          |
//!
//! **Erratum in the source paper.** It prints `A = 1.08e-8` for its "bad track". That is a
//! misprint for the high-irregularity level `1.080e-6`: `1.08e-8` would make the "bad" track
//! 37 times smoother in variance than the "good" one (`4.032e-7`).
//!
//! **Alignment corners.** The lateral alignment uses the same `Ω_r`, `Ω_c` as the vertical
//! level in the form in which the ERRI B176 spectra are commonly implemented (published
//! vehicle-dynamics codes and the literature quoting the report use one pair for both). The
//! report itself was not available to check; a user who needs other corner frequencies can
//! give them with [`OreB176::with_corners`].
//!
//! **Sidedness.** In practice the density is mostly read as one-sided,
//! `σ² = ∫_0^∞ S dΩ = π A Ω_c / (2 Ω_r (Ω_r + Ω_c))` (σ = 5.48 mm at the low vertical level);
//! the source paper reads it as two-sided, `σ² = ∫_{−∞}^{∞} S dΩ`, twice as much. The choice
//! is a [`Sidedness`] value carried by the spectrum; [`OreB176::paper`] gives the paper's.
//!
//! The spectral factor is `S = A Ω_c² / |(iΩ + Ω_r)(iΩ + Ω_c)|²`, so the shaping filter is
//! exactly second order: `u'' + (Ω_r + Ω_c) u' + Ω_r Ω_c u = ξ(x)` (primes: d/dx), driven by
//! white noise of density `S₀ = A Ω_c²` (`W = 2π S₀` two-sided, `π S₀` one-sided).

use super::rational::RationalSpectrum;
use super::shaping::{ProfileQuantity, ShapingFilter, ToShapingFilter};
use super::spectrum::{Convention, FrequencyUnit, Sidedness, SpectralLevel, Spectrum};
use crate::check;
use crate::error::Result;
use std::f64::consts::PI;

/// Which irregularity of the track.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum TrackComponent {
    /// Vertical level (longitudinal level), coefficient `A_v`.
    VerticalLevel,
    /// Lateral alignment, coefficient `A_a`.
    LateralAlignment,
}

/// The two standard irregularity levels of ORE/ERRI B176.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum IrregularityLevel {
    /// Low irregularity (the source paper's "good track").
    Low,
    /// High irregularity (the source paper's "bad track", misprinted there as `1.08e-8`).
    High,
}

/// The ORE B176 spectrum with coefficient `A`, corners `Ω_r`, `Ω_c` and a sidedness.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OreB176 {
    a: f64,
    omega_r: f64,
    omega_c: f64,
    sidedness: Sidedness,
    /// The standard component, `None` for user coefficients or corners.
    component: Option<TrackComponent>,
}

impl OreB176 {
    /// Lower corner `Ω_r` (rad/m).
    pub const OMEGA_R: f64 = 0.0206;
    /// Upper corner `Ω_c` (rad/m).
    pub const OMEGA_C: f64 = 0.8246;
    /// Vertical level, low irregularity (m·rad).
    pub const A_VERTICAL_LOW: f64 = 4.032e-7;
    /// Vertical level, high irregularity (m·rad).
    pub const A_VERTICAL_HIGH: f64 = 1.080e-6;
    /// Lateral alignment, low irregularity (m·rad).
    pub const A_ALIGNMENT_LOW: f64 = 2.119e-7;
    /// Lateral alignment, high irregularity (m·rad).
    pub const A_ALIGNMENT_HIGH: f64 = 6.125e-7;

    /// The standard coefficient `A` of a component at a level.
    pub fn coefficient_for(component: TrackComponent, level: IrregularityLevel) -> f64 {
        match (component, level) {
            (TrackComponent::VerticalLevel, IrregularityLevel::Low) => Self::A_VERTICAL_LOW,
            (TrackComponent::VerticalLevel, IrregularityLevel::High) => Self::A_VERTICAL_HIGH,
            (TrackComponent::LateralAlignment, IrregularityLevel::Low) => Self::A_ALIGNMENT_LOW,
            (TrackComponent::LateralAlignment, IrregularityLevel::High) => Self::A_ALIGNMENT_HIGH,
        }
    }

    /// The standard spectrum of `component` at `level`, read with `sidedness`.
    pub fn new(component: TrackComponent, level: IrregularityLevel, sidedness: Sidedness) -> Self {
        Self {
            a: Self::coefficient_for(component, level),
            omega_r: Self::OMEGA_R,
            omega_c: Self::OMEGA_C,
            sidedness,
            component: Some(component),
        }
    }

    /// Vertical level at `level`, read with `sidedness`.
    pub fn vertical(level: IrregularityLevel, sidedness: Sidedness) -> Self {
        Self::new(TrackComponent::VerticalLevel, level, sidedness)
    }

    /// Lateral alignment at `level`, read with `sidedness`.
    pub fn alignment(level: IrregularityLevel, sidedness: Sidedness) -> Self {
        Self::new(TrackComponent::LateralAlignment, level, sidedness)
    }

    /// The source paper's reading: vertical level, **two-sided**, so that the driving white
    /// noise has `E[w(t₁) w(t₂)] = 2π S₀ δ(t₂ − t₁)` with `S₀ = A Ω_c²`.
    pub fn paper(level: IrregularityLevel) -> Self {
        Self::vertical(level, Sidedness::TwoSided)
    }

    /// Any user coefficient `A ≥ 0` (m·rad) with the standard corners.
    ///
    /// # Errors
    /// [`Error::Negative`](crate::Error::Negative) for `A < 0`,
    /// [`Error::NonFinite`](crate::Error::NonFinite) for NaN or infinite `A`.
    pub fn with_coefficient(a: f64, sidedness: Sidedness) -> Result<Self> {
        Self::with_corners(a, Self::OMEGA_R, Self::OMEGA_C, sidedness)
    }

    /// Any coefficient `A ≥ 0` and corners `0 < Ω_r`, `0 < Ω_c` (rad/m).
    ///
    /// # Errors
    /// As [`with_coefficient`](Self::with_coefficient), and
    /// [`Error::NonPositive`](crate::Error::NonPositive) for a non-positive corner.
    pub fn with_corners(a: f64, omega_r: f64, omega_c: f64, sidedness: Sidedness) -> Result<Self> {
        check::non_negative("ORE B176 coefficient A", a)?;
        check::positive("ORE B176 corner Ω_r", omega_r)?;
        check::positive("ORE B176 corner Ω_c", omega_c)?;
        Ok(Self {
            a,
            omega_r,
            omega_c,
            sidedness,
            component: None,
        })
    }

    /// Coefficient `A` (m·rad).
    pub fn coefficient(&self) -> f64 {
        self.a
    }

    /// Lower corner `Ω_r` (rad/m).
    pub fn omega_r(&self) -> f64 {
        self.omega_r
    }

    /// Upper corner `Ω_c` (rad/m).
    pub fn omega_c(&self) -> f64 {
        self.omega_c
    }

    /// How the density is read.
    pub fn sidedness(&self) -> Sidedness {
        self.sidedness
    }

    /// The same spectrum read with another sidedness (same formula, different variance).
    pub fn read_as(self, sidedness: Sidedness) -> Self {
        Self { sidedness, ..self }
    }

    /// Closed-form variance (m²): `π A Ω_c / (2 Ω_r (Ω_r + Ω_c))` one-sided, twice that
    /// two-sided.
    pub fn closed_form_variance(&self) -> f64 {
        let one = PI * self.a * self.omega_c / (2.0 * self.omega_r * (self.omega_r + self.omega_c));
        match self.sidedness {
            Sidedness::OneSided => one,
            Sidedness::TwoSided => 2.0 * one,
        }
    }

    /// The density level `S₀ = A Ω_c²` of the driving spatial white noise, in this
    /// spectrum's convention.
    pub fn white_noise_level(&self) -> SpectralLevel {
        // A ≥ 0 and the corners are validated finite, so the level is valid.
        SpectralLevel::new_unchecked(self.a * self.omega_c * self.omega_c, self.convention())
    }

    /// As a general rational spectrum (`A Ω_c² / |(s + Ω_r)(s + Ω_c)|²`).
    pub fn rational(&self) -> RationalSpectrum {
        // (s + Ω_r)(s + Ω_c) has the validated negative roots −Ω_r, −Ω_c.
        RationalSpectrum::angular_unchecked(
            self.a * self.omega_c * self.omega_c,
            vec![1.0],
            vec![
                self.omega_r * self.omega_c,
                self.omega_r + self.omega_c,
                1.0,
            ],
            self.convention(),
        )
    }

    /// The exact second-order spatial shaping filter, state `[u, du/dx]`.
    pub fn shaping_filter(&self) -> ShapingFilter {
        self.rational().shaping_filter()
    }
}

impl Spectrum for OreB176 {
    fn convention(&self) -> Convention {
        Convention::new(self.sidedness, FrequencyUnit::Angular)
    }

    fn density(&self, omega: f64) -> f64 {
        let o2 = omega * omega;
        self.a * self.omega_c * self.omega_c
            / ((o2 + self.omega_r * self.omega_r) * (o2 + self.omega_c * self.omega_c))
    }

    fn variance(&self) -> Option<f64> {
        Some(self.closed_form_variance())
    }
}

impl ToShapingFilter for OreB176 {
    fn to_shaping_filter(&self) -> Result<ShapingFilter> {
        Ok(self.shaping_filter())
    }

    fn quantity(&self) -> ProfileQuantity {
        match self.component {
            Some(TrackComponent::VerticalLevel) => ProfileQuantity::VerticalLevel,
            Some(TrackComponent::LateralAlignment) => ProfileQuantity::LateralAlignment,
            None => ProfileQuantity::Unspecified,
        }
    }
}
