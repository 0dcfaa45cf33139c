//! The ORE B176 (ERRI B176) cross-level and gauge spectra: the irregularities that differ
//! between the two rails.
//!
//! $$ S_c(\Omega) = \frac{A_v}{b^2}\\,
//!      \frac{\Omega_c^2\\, \Omega^2}{(\Omega^2 + \Omega_r^2)(\Omega^2 + \Omega_c^2)(\Omega^2 + \Omega_s^2)},
//!    \qquad
//!    S_g(\Omega) = A_g\\,
//!      \frac{\Omega_c^2\\, \Omega^2}{(\Omega^2 + \Omega_r^2)(\Omega^2 + \Omega_c^2)(\Omega^2 + \Omega_s^2)}, $$
//!
//! with `Ω_r = 0.0206`, `Ω_c = 0.8246`, `Ω_s = 0.4380` rad/m, `b = 0.75` m (half the distance
//! between the wheel–rail contact points), `A_v` the vertical-level coefficient of
//! [`OreB176`] and the gauge coefficient `A_g`:
//!
//! | coefficient (m·rad)  | low irregularity | high irregularity |
//! |----------------------|------------------|-------------------|
//! | vertical `A_v`       | 4.032e-7         | 1.080e-6          |
//! | gauge `A_g`          | 0.532e-7         | 1.032e-7          |
//!
//! `S_c` is the density of the cross-level **angle** (rad²/(rad/m)); the height difference of
//! the rails is `2b` times the angle (density `4b² S_c`). `S_g` is the density of the gauge
//! deviation (m²/(rad/m)).
//!
//! **Sources.** ORE B176 RP1 (1989) and ERRI B176 DT 290 (1993), in the form quoted by the
//! vehicle-dynamics literature that uses these spectra (W. Zhai, *Vehicle–Track Coupled
//! Dynamics*, Springer 2020, §"German track spectra"; the "German high/low irregularity"
//! spectra of high-speed rail studies). The report itself was not available to check; the
//! corner and coefficient values are those of the quoting literature, where they are
//! consistent.
//!
//! **Variance.** The factor `Ω²/((Ω² + a²)(Ω² + b²)(Ω² + c²))` integrates in closed form,
//! `∫₀^∞ = π / (2 (a + b)(b + c)(c + a))`, so one-sided
//! `σ² = π κ Ω_c² / (2 (Ω_r + Ω_c)(Ω_c + Ω_s)(Ω_s + Ω_r))` with `κ = A_v/b²` or `A_g`; twice
//! that two-sided. The spectral factor `√κ Ω_c s / ((s + Ω_r)(s + Ω_c)(s + Ω_s))` gives an
//! exact third-order shaping filter.

use super::ore_b176::{IrregularityLevel, OreB176};
use super::rational::RationalSpectrum;
use super::shaping::{ProfileQuantity, ShapingFilter, ToShapingFilter};
use super::spectrum::{Convention, FrequencyUnit, Sidedness, Spectrum};
use crate::check;
use crate::error::Result;
use std::f64::consts::PI;

/// Which two-rail irregularity.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum RailDifference {
    /// Cross-level (difference of the rail heights, as an angle over `2b`).
    CrossLevel,
    /// Gauge (difference of the lateral rail positions).
    Gauge,
}

/// The ORE B176 cross-level or gauge spectrum (see the [module docs](self)).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OreB176Rails {
    kappa: f64,
    omega_r: f64,
    omega_c: f64,
    omega_s: f64,
    sidedness: Sidedness,
    /// The standard component, `None` for user parameters.
    component: Option<RailDifference>,
}

impl OreB176Rails {
    /// The third corner `Ω_s` (rad/m).
    pub const OMEGA_S: f64 = 0.4380;
    /// Half the distance between the contact points `b` (m).
    pub const HALF_GAUGE: f64 = 0.75;
    /// Gauge coefficient, low irregularity (m·rad).
    pub const A_GAUGE_LOW: f64 = 0.532e-7;
    /// Gauge coefficient, high irregularity (m·rad).
    pub const A_GAUGE_HIGH: f64 = 1.032e-7;

    /// The standard spectrum of `component` at `level`, read with `sidedness`.
    pub fn new(component: RailDifference, level: IrregularityLevel, sidedness: Sidedness) -> Self {
        let kappa = match (component, level) {
            (RailDifference::CrossLevel, l) => {
                OreB176::vertical(l, sidedness).coefficient()
                    / (Self::HALF_GAUGE * Self::HALF_GAUGE)
            }
            (RailDifference::Gauge, IrregularityLevel::Low) => Self::A_GAUGE_LOW,
            (RailDifference::Gauge, IrregularityLevel::High) => Self::A_GAUGE_HIGH,
        };
        Self {
            kappa,
            omega_r: OreB176::OMEGA_R,
            omega_c: OreB176::OMEGA_C,
            omega_s: Self::OMEGA_S,
            sidedness,
            component: Some(component),
        }
    }

    /// Cross-level at `level`.
    pub fn cross_level(level: IrregularityLevel, sidedness: Sidedness) -> Self {
        Self::new(RailDifference::CrossLevel, level, sidedness)
    }

    /// Gauge at `level`.
    pub fn gauge(level: IrregularityLevel, sidedness: Sidedness) -> Self {
        Self::new(RailDifference::Gauge, level, sidedness)
    }

    /// Any coefficient `κ ≥ 0` (`A_v/b²` for cross-level, `A_g` for gauge) and corners
    /// `Ω_r, Ω_c, Ω_s > 0` (rad/m).
    ///
    /// # Errors
    /// [`Error::Negative`](crate::Error::Negative) /
    /// [`Error::NonFinite`](crate::Error::NonFinite) for a bad `κ`,
    /// [`Error::NonPositive`](crate::Error::NonPositive) for a bad corner.
    pub fn with_parameters(
        kappa: f64,
        omega_r: f64,
        omega_c: f64,
        omega_s: f64,
        sidedness: Sidedness,
    ) -> Result<Self> {
        check::non_negative("ORE B176 two-rail coefficient κ", kappa)?;
        check::positive("ORE B176 corner Ω_r", omega_r)?;
        check::positive("ORE B176 corner Ω_c", omega_c)?;
        check::positive("ORE B176 corner Ω_s", omega_s)?;
        Ok(Self {
            kappa,
            omega_r,
            omega_c,
            omega_s,
            sidedness,
            component: None,
        })
    }

    /// The coefficient `κ` in front of the shape.
    pub fn coefficient(&self) -> f64 {
        self.kappa
    }

    /// How the density is read.
    pub fn sidedness(&self) -> Sidedness {
        self.sidedness
    }

    /// Closed-form variance (see the module docs).
    pub fn closed_form_variance(&self) -> f64 {
        let (a, b, c) = (self.omega_r, self.omega_c, self.omega_s);
        let one = PI * self.kappa * b * b / (2.0 * (a + b) * (b + c) * (c + a));
        match self.sidedness {
            Sidedness::OneSided => one,
            Sidedness::TwoSided => 2.0 * one,
        }
    }

    /// As a rational spectrum `κ Ω_c² |s|² / |(s + Ω_r)(s + Ω_c)(s + Ω_s)|²`.
    pub fn rational(&self) -> RationalSpectrum {
        let (a, b, c) = (self.omega_r, self.omega_c, self.omega_s);
        // (s + a)(s + b)(s + c), ascending; roots −a, −b, −c are validated negative.
        RationalSpectrum::angular_unchecked(
            self.kappa * b * b,
            vec![0.0, 1.0],
            vec![a * b * c, a * b + b * c + c * a, a + b + c, 1.0],
            self.convention(),
        )
    }

    /// The exact third-order spatial shaping filter.
    pub fn shaping_filter(&self) -> ShapingFilter {
        self.rational().shaping_filter()
    }
}

impl Spectrum for OreB176Rails {
    fn convention(&self) -> Convention {
        Convention::new(self.sidedness, FrequencyUnit::Angular)
    }

    fn density(&self, omega: f64) -> f64 {
        let o2 = omega * omega;
        let (a, b, c) = (self.omega_r, self.omega_c, self.omega_s);
        self.kappa * b * b * o2 / ((o2 + a * a) * (o2 + b * b) * (o2 + c * c))
    }

    fn variance(&self) -> Option<f64> {
        Some(self.closed_form_variance())
    }
}

impl ToShapingFilter for OreB176Rails {
    fn to_shaping_filter(&self) -> Result<ShapingFilter> {
        Ok(self.shaping_filter())
    }

    fn quantity(&self) -> ProfileQuantity {
        match self.component {
            Some(RailDifference::CrossLevel) => ProfileQuantity::CrossLevelAngle,
            Some(RailDifference::Gauge) => ProfileQuantity::Gauge,
            None => ProfileQuantity::Unspecified,
        }
    }
}
