//! US FRA track classes 1–6, and the FRA four-parameter geometry spectrum.
//!
//! ## Class spectra
//! The class spectra as commonly implemented (V. K. Garg and R. V. Dukkipati, *Dynamics of
//! Railway Vehicle Systems*, Academic Press 1984, §"track irregularities", from the FRA
//! track-geometry measurements), spatial angular frequency `Ω` (rad/m):
//!
//! $$ S_v = \frac{k A_v \Omega_c^2}{\Omega^2 (\Omega^2 + \Omega_c^2)},\quad
//!    S_a = \frac{k A_a \Omega_c^2}{\Omega^2 (\Omega^2 + \Omega_c^2)},\quad
//!    S_c = S_g = \frac{4 k A_v \Omega_c^2}{(\Omega^2 + \Omega_c^2)(\Omega^2 + \Omega_s^2)}, $$
//!
//! `k = 0.25`, `Ω_c = 0.8245` rad/m, in cm²/(rad/m) (converted here to m²/(rad/m)):
//!
//! | class | `A_v` (cm²·rad/m) | `A_a` (cm²·rad/m) | `Ω_s` (rad/m) |
//! |-------|-------------------|-------------------|---------------|
//! | 1     | 1.2107            | 3.3634            | 0.6046        |
//! | 2     | 1.0181            | 1.2107            | 0.9308        |
//! | 3     | 0.6816            | 0.4128            | 0.8520        |
//! | 4     | 0.5376            | 0.3027            | 1.1312        |
//! | 5     | 0.2095            | 0.0762            | 0.8209        |
//! | 6     | 0.0339            | 0.0339            | 0.4380        |
//!
//! ## The FRA geometry spectra, per class
//! The FRA analytical description of track geometry (A. Hamid, K. Rasmussen, M. Baluja,
//! T.-L. Yang, *Analytical descriptions of track geometry variations*, FRA report
//! DOT/FRA/ORD-83/03, 1983) in the SI form of L. Frýba, *Dynamics of Railway Bridges*,
//! Thomas Telford / Academia 1996, p. 125 ([`FraGeometry`]). In the source's variable, the
//! cyclic spatial frequency `n = 1/λ` (cycle/m), the vertical profile and the alignment
//! have the four-parameter form and the cross-level and the gauge a bounded one:
//!
//! $$ G_{v,a}(n) = \frac{A\\, n_2^2 (n^2 + n_1^2)}{n^4 (n^2 + n_2^2)},\qquad
//!    G_{c,g}(n) = \frac{A\\, n_2^2}{(n^2 + n_1^2)(n^2 + n_2^2)}, $$
//!
//! in m²/(cycle/m) with `A` in m (m²·cycle/m: `A ≈ G n²` for `n₁ ≪ n ≪ n₂` in the
//! four-parameter form; the transcriptions label it m³, the unit of `G`, and 1/m³):
//!
//! | class | `A` profile (10⁻⁸ m) | `A` alignment | `A` cross-level | `A` gauge |
//! |-------|----------------------|---------------|-----------------|-----------|
//! | 1     | 15.53                | 9.83          | 4.52            | 9.83      |
//! | 2     | 8.85                 | 5.51          | 3.15            | 5.51      |
//! | 3     | 4.92                 | 3.15          | 2.16            | 3.15      |
//! | 4     | 2.75                 | 1.77          | 1.38            | 1.77      |
//! | 5     | 1.57                 | 0.98          | 0.98            | 0.98      |
//! | 6     | 0.98                 | 0.59          | 0.59            | 0.59      |
//!
//! | component   | `n₁` (cycle/m) | `n₂` (cycle/m) |
//! |-------------|----------------|----------------|
//! | profile     | 23.3e-3        | 13.1e-2        |
//! | alignment   | 32.8e-3        | 18.4e-2        |
//! | cross-level | 23.3e-3        | 13.1e-2        |
//! | gauge       | 29.2e-3        | 23.3e-2        |
//!
//! Cross-level is the height difference between the rails and gauge the gauge deviation,
//! both in m, as the transcriptions use them.
//!
//! **Units.** The frequencies are per metre of wavelength, not radians per metre: the
//! profile's `n₂ = 0.131` cycle/m is `2π · 0.131 = 0.823` rad/m, the `Ω_c = 0.8245` rad/m
//! corner of the class spectra above and of ORE B176 (to the three digits given). This crate
//! states every rail spectrum in rad/m, so with `Ω = 2π n` and `S(Ω) = G(Ω/2π)/(2π)` (which
//! keeps `∫ S dΩ = ∫ G dn`):
//!
//! $$ S_{v,a}(\Omega) = \frac{A_\Omega\\, \Omega_2^2 (\Omega^2 + \Omega_1^2)}
//!    {\Omega^4 (\Omega^2 + \Omega_2^2)},\qquad
//!    S_{c,g}(\Omega) = \frac{A_\Omega\\, \Omega_2^2}{(\Omega^2 + \Omega_1^2)
//!    (\Omega^2 + \Omega_2^2)},\qquad
//!    \Omega_{1,2} = 2\pi n_{1,2},\quad A_\Omega = 2\pi A, $$
//!
//! in m²/(rad/m) with `A_Ω` in m²·rad/m (both forms are `A` times a ratio of degree `−2` in
//! the frequency, so the change of variable multiplies `A` by `(2π)² / (2π)`).
//!
//! **Provenance and doubts.** The report itself was not available to check; the values
//! above are the table of Frýba p. 125 as two independent published transcriptions give it
//! (the FRA option of the TTB-2D train–track–bridge tool, D. Cantero, *SoftwareX* 20, 2022,
//! and a vehicle–bridge interaction code citing the same page). The profile's values (`A` of
//! all six classes, `n₁`, `n₂`) are in both and agree digit for digit; the alignment,
//! cross-level and gauge values and the bounded form are in one of them only. The gauge's
//! `n₂ = 23.3e-2` repeats the digits of the profile's `n₁` and is the least certain number
//! of the table. Neither transcription states the sidedness; it is the caller's choice
//! ([`Sidedness`]), as for the class spectra.
//!
//! ## Regularization at long wavelengths
//! `1/Ω²` and `1/Ω⁴` have infinite variance: the displacement of a profile with such a density
//! is not a stationary process. Both are regularized with a **cut-on** `Ω₀`: `Ω² → Ω² + Ω₀²`
//! (class spectra `S_v`, `S_a`) and `Ω⁴ → (Ω² + Ω₀²)²` (the geometry spectra `S_v`, `S_a`;
//! the bounded `S_c`, `S_g` need none), which leaves
//! the density unchanged to `O((Ω₀/Ω)²)` above the cut-on and flat below it. The default
//! `Ω₀ = 0.0206` rad/m (wavelength 305 m, the lower corner of ORE B176) is below every
//! wavelength a vehicle body responds to at road or rail speeds; the displacement variance
//! depends on it (like `1/Ω₀` and `1/Ω₀³`), accelerations hardly. Choose it with
//! `with_cut_on`.
//!
//! **Sidedness.** The class spectra are mostly read one-sided; the choice is a
//! [`Sidedness`] value, as for [`OreB176`](super::OreB176).

use super::rational::RationalSpectrum;
use super::shaping::{ProfileQuantity, ShapingFilter, ToShapingFilter};
use super::spectrum::{Convention, FrequencyUnit, Sidedness, Spectrum};
use crate::check;
use crate::error::{Error, Result};
use std::f64::consts::PI;

/// cm² → m².
const CM2: f64 = 1e-4;

/// Which irregularity of an FRA class track.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum FraComponent {
    /// Vertical profile (surface), `S_v`.
    VerticalProfile,
    /// Alignment, `S_a`.
    Alignment,
    /// Cross-level, `S_c`.
    CrossLevel,
    /// Gauge, `S_g = S_c`.
    Gauge,
}

impl FraComponent {
    /// The physical quantity: FRA cross-level is the rail height difference (m).
    pub fn quantity(self) -> ProfileQuantity {
        match self {
            FraComponent::VerticalProfile => ProfileQuantity::VerticalLevel,
            FraComponent::Alignment => ProfileQuantity::LateralAlignment,
            FraComponent::CrossLevel => ProfileQuantity::CrossLevelHeight,
            FraComponent::Gauge => ProfileQuantity::Gauge,
        }
    }
}

/// A US FRA track class spectrum (see the [module docs](self)).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FraTrack {
    class: u8,
    component: FraComponent,
    cut_on: f64,
    sidedness: Sidedness,
}

impl FraTrack {
    /// `k`.
    pub const K: f64 = 0.25;
    /// `Ω_c` (rad/m).
    pub const OMEGA_C: f64 = 0.8245;
    /// Default cut-on `Ω₀` (rad/m).
    pub const DEFAULT_CUT_ON: f64 = 0.0206;
    /// `A_v` of classes 1–6 (cm²·rad/m).
    pub const A_V: [f64; 6] = [1.2107, 1.0181, 0.6816, 0.5376, 0.2095, 0.0339];
    /// `A_a` of classes 1–6 (cm²·rad/m).
    pub const A_A: [f64; 6] = [3.3634, 1.2107, 0.4128, 0.3027, 0.0762, 0.0339];
    /// `Ω_s` of classes 1–6 (rad/m).
    pub const OMEGA_S: [f64; 6] = [0.6046, 0.9308, 0.8520, 1.1312, 0.8209, 0.4380];

    /// `component` of FRA class `class` (1–6), read with `sidedness`, default cut-on.
    ///
    /// # Errors
    /// [`Error::OutOfRange`] for a class outside 1–6.
    pub fn new(class: u8, component: FraComponent, sidedness: Sidedness) -> Result<Self> {
        if !(1..=6).contains(&class) {
            return Err(Error::OutOfRange {
                what: "FRA track class",
                value: f64::from(class),
                min: 1.0,
                max: 6.0,
            });
        }
        Ok(Self {
            class,
            component,
            cut_on: Self::DEFAULT_CUT_ON,
            sidedness,
        })
    }

    /// The same spectrum with cut-on `Ω₀ > 0` (rad/m; it regularizes the vertical profile
    /// and the alignment, cross-level and gauge need none).
    ///
    /// # Errors
    /// [`Error::NonPositive`] for `Ω₀ ≤ 0` or non-finite.
    pub fn with_cut_on(self, omega0: f64) -> Result<Self> {
        check::positive("FRA cut-on Ω₀ (rad/m)", omega0)?;
        Ok(Self {
            cut_on: omega0,
            ..self
        })
    }

    /// The class (1–6).
    pub fn class(&self) -> u8 {
        self.class
    }

    /// The component.
    pub fn component(&self) -> FraComponent {
        self.component
    }

    /// The cut-on `Ω₀` (rad/m).
    pub fn cut_on(&self) -> f64 {
        self.cut_on
    }

    fn index(&self) -> usize {
        usize::from(self.class - 1)
    }

    /// `Ω_s` of the class (rad/m).
    pub fn omega_s(&self) -> f64 {
        Self::OMEGA_S[self.index()]
    }

    /// The coefficient in front of the shape, in m²·(rad/m)…: `k A_v Ω_c²` or `k A_a Ω_c²`
    /// for profile and alignment, `4 k A_v Ω_c²` for cross-level and gauge (SI units).
    pub fn level(&self) -> f64 {
        let i = self.index();
        let oc2 = Self::OMEGA_C * Self::OMEGA_C;
        match self.component {
            FraComponent::VerticalProfile => Self::K * Self::A_V[i] * CM2 * oc2,
            FraComponent::Alignment => Self::K * Self::A_A[i] * CM2 * oc2,
            FraComponent::CrossLevel | FraComponent::Gauge => {
                4.0 * Self::K * Self::A_V[i] * CM2 * oc2
            }
        }
    }

    /// The second corner of the denominator: `Ω₀` (regularized profile and alignment) or `Ω_s`.
    fn low_corner(&self) -> f64 {
        match self.component {
            FraComponent::VerticalProfile | FraComponent::Alignment => self.cut_on,
            FraComponent::CrossLevel | FraComponent::Gauge => self.omega_s(),
        }
    }

    /// Closed-form variance (m²): `π κ / (2 a c (a + c))` one-sided for
    /// `κ / ((Ω² + a²)(Ω² + c²))`, twice that two-sided.
    pub fn closed_form_variance(&self) -> f64 {
        let (a, c) = (self.low_corner(), Self::OMEGA_C);
        let one = PI * self.level() / (2.0 * a * c * (a + c));
        match self.sidedness {
            Sidedness::OneSided => one,
            Sidedness::TwoSided => 2.0 * one,
        }
    }

    /// As a rational spectrum `κ / |(s + a)(s + Ω_c)|²`.
    pub fn rational(&self) -> RationalSpectrum {
        let (a, c) = (self.low_corner(), Self::OMEGA_C);
        RationalSpectrum::angular_unchecked(
            self.level(),
            vec![1.0],
            vec![a * c, a + c, 1.0],
            self.convention(),
        )
    }

    /// The exact second-order spatial shaping filter.
    pub fn shaping_filter(&self) -> ShapingFilter {
        self.rational().shaping_filter()
    }
}

impl Spectrum for FraTrack {
    fn convention(&self) -> Convention {
        Convention::new(self.sidedness, FrequencyUnit::Angular)
    }

    fn density(&self, omega: f64) -> f64 {
        let o2 = omega * omega;
        let (a, c) = (self.low_corner(), Self::OMEGA_C);
        self.level() / ((o2 + a * a) * (o2 + c * c))
    }

    fn variance(&self) -> Option<f64> {
        Some(self.closed_form_variance())
    }
}

impl ToShapingFilter for FraTrack {
    fn to_shaping_filter(&self) -> Result<ShapingFilter> {
        Ok(self.shaping_filter())
    }

    fn quantity(&self) -> ProfileQuantity {
        self.component.quantity()
    }
}

/// An FRA geometry spectrum in rad/m (see the [module docs](self)): the four-parameter form
/// `S = A Ω₂² (Ω² + Ω₁²) / ((Ω² + Ω₀²)² (Ω² + Ω₂²))`, regularized by a cut-on `Ω₀`, for the
/// vertical profile and the alignment, and the bounded form
/// `S = A Ω₂² / ((Ω² + Ω₁²)(Ω² + Ω₂²))` for the cross-level and the gauge; `A` in m²·rad/m.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FraGeometry {
    component: FraComponent,
    a: f64,
    omega1: f64,
    omega2: f64,
    cut_on: f64,
    sidedness: Sidedness,
}

impl FraGeometry {
    /// `Ω₁` of the vertical profile (rad/m): `2π · 23.3e-3` cycle/m.
    pub const OMEGA_1: f64 = 2.0 * PI * 23.3e-3;
    /// `Ω₂` of the vertical profile (rad/m): `2π · 13.1e-2` cycle/m.
    pub const OMEGA_2: f64 = 2.0 * PI * 13.1e-2;
    /// Frýba's `A` of the vertical profile, classes 1–6, in 10⁻⁸ m (m²·cycle/m).
    pub const A_PROFILE: [f64; 6] = [15.53, 8.85, 4.92, 2.75, 1.57, 0.98];
    /// Frýba's `A` of the alignment, classes 1–6, in 10⁻⁸ m (m²·cycle/m).
    pub const A_ALIGNMENT: [f64; 6] = [9.83, 5.51, 3.15, 1.77, 0.98, 0.59];
    /// Frýba's `A` of the cross-level, classes 1–6, in 10⁻⁸ m (m²·cycle/m).
    pub const A_CROSS_LEVEL: [f64; 6] = [4.52, 3.15, 2.16, 1.38, 0.98, 0.59];
    /// Frýba's `A` of the gauge, classes 1–6, in 10⁻⁸ m (m²·cycle/m).
    pub const A_GAUGE: [f64; 6] = [9.83, 5.51, 3.15, 1.77, 0.98, 0.59];

    /// Frýba's corners `(n₁, n₂)` of `component`, in cycle/m.
    pub fn source_corners(component: FraComponent) -> (f64, f64) {
        match component {
            FraComponent::VerticalProfile | FraComponent::CrossLevel => (23.3e-3, 13.1e-2),
            FraComponent::Alignment => (32.8e-3, 18.4e-2),
            FraComponent::Gauge => (29.2e-3, 23.3e-2),
        }
    }

    /// Frýba's `A` of `component` for FRA class `class` (1–6), in m (m²·cycle/m).
    ///
    /// # Errors
    /// [`Error::OutOfRange`] for a class outside 1–6.
    pub fn source_roughness(class: u8, component: FraComponent) -> Result<f64> {
        if !(1..=6).contains(&class) {
            return Err(Error::OutOfRange {
                what: "FRA track class",
                value: f64::from(class),
                min: 1.0,
                max: 6.0,
            });
        }
        let table = match component {
            FraComponent::VerticalProfile => &Self::A_PROFILE,
            FraComponent::Alignment => &Self::A_ALIGNMENT,
            FraComponent::CrossLevel => &Self::A_CROSS_LEVEL,
            FraComponent::Gauge => &Self::A_GAUGE,
        };
        Ok(table[usize::from(class - 1)] * 1e-8)
    }

    /// The vertical-profile form with roughness `a ≥ 0` (m²·rad/m) and the profile's corners
    /// [`OMEGA_1`](Self::OMEGA_1), [`OMEGA_2`](Self::OMEGA_2), cut-on `omega0 > 0` (rad/m;
    /// [`FraTrack::DEFAULT_CUT_ON`] is the usual choice), read with `sidedness`.
    ///
    /// # Errors
    /// [`Error::Negative`] / [`Error::NonFinite`] for a bad `a`, [`Error::NonPositive`] for a
    /// bad cut-on.
    pub fn new(a: f64, omega0: f64, sidedness: Sidedness) -> Result<Self> {
        check::non_negative("FRA roughness A (m²·rad/m)", a)?;
        check::positive("FRA cut-on Ω₀ (rad/m)", omega0)?;
        Ok(Self {
            component: FraComponent::VerticalProfile,
            a,
            omega1: Self::OMEGA_1,
            omega2: Self::OMEGA_2,
            cut_on: omega0,
            sidedness,
        })
    }

    /// `component` of FRA class `class` (1–6) from Frýba's table, converted to rad/m
    /// (`A_Ω = 2π A`, `Ω₁,₂ = 2π n₁,₂`), default cut-on [`FraTrack::DEFAULT_CUT_ON`] (used by
    /// the profile and the alignment only), read with `sidedness`.
    ///
    /// # Errors
    /// [`Error::OutOfRange`] for a class outside 1–6.
    pub fn class(class: u8, component: FraComponent, sidedness: Sidedness) -> Result<Self> {
        let a = 2.0 * PI * Self::source_roughness(class, component)?;
        let (n1, n2) = Self::source_corners(component);
        Ok(Self {
            component,
            a,
            omega1: 2.0 * PI * n1,
            omega2: 2.0 * PI * n2,
            cut_on: FraTrack::DEFAULT_CUT_ON,
            sidedness,
        })
    }

    /// The same spectrum with cut-on `Ω₀ > 0` (rad/m; the cross-level and gauge forms need
    /// none and ignore it).
    ///
    /// # Errors
    /// [`Error::NonPositive`] for `Ω₀ ≤ 0` or non-finite.
    pub fn with_cut_on(self, omega0: f64) -> Result<Self> {
        check::positive("FRA cut-on Ω₀ (rad/m)", omega0)?;
        Ok(Self {
            cut_on: omega0,
            ..self
        })
    }

    /// The component (its form: four-parameter for the profile and the alignment, bounded
    /// for the cross-level and the gauge).
    pub fn component(&self) -> FraComponent {
        self.component
    }

    /// The roughness `A` (m²·rad/m).
    pub fn roughness(&self) -> f64 {
        self.a
    }

    /// The corners `(Ω₁, Ω₂)` (rad/m).
    pub fn corners(&self) -> (f64, f64) {
        (self.omega1, self.omega2)
    }

    /// The cut-on `Ω₀` (rad/m).
    pub fn cut_on(&self) -> f64 {
        self.cut_on
    }

    fn bounded(&self) -> bool {
        matches!(
            self.component,
            FraComponent::CrossLevel | FraComponent::Gauge
        )
    }

    /// The unregularized density: `A Ω₂² (Ω² + Ω₁²)/(Ω⁴ (Ω² + Ω₂²))` (infinite at `Ω = 0`)
    /// for the profile and the alignment, the density itself for the bounded forms.
    pub fn unregularized_density(&self, omega: f64) -> f64 {
        let o2 = omega * omega;
        let (w1, w2) = (self.omega1, self.omega2);
        if self.bounded() {
            self.a * w2 * w2 / ((o2 + w1 * w1) * (o2 + w2 * w2))
        } else {
            self.a * w2 * w2 * (o2 + w1 * w1) / (o2 * o2 * (o2 + w2 * w2))
        }
    }

    /// As a rational spectrum: `A Ω₂² |s + Ω₁|² / |(s + Ω₀)² (s + Ω₂)|²` (profile, alignment)
    /// or `A Ω₂² / |(s + Ω₁)(s + Ω₂)|²` (cross-level, gauge).
    pub fn rational(&self) -> RationalSpectrum {
        let (w0, w1, w2) = (self.cut_on, self.omega1, self.omega2);
        if self.bounded() {
            return RationalSpectrum::angular_unchecked(
                self.a * w2 * w2,
                vec![1.0],
                vec![w1 * w2, w1 + w2, 1.0],
                self.convention(),
            );
        }
        // (s + w0)²(s + w2) = s³ + (2w0 + w2) s² + (w0² + 2 w0 w2) s + w0² w2.
        RationalSpectrum::angular_unchecked(
            self.a * w2 * w2,
            vec![w1, 1.0],
            vec![w0 * w0 * w2, w0 * w0 + 2.0 * w0 * w2, 2.0 * w0 + w2, 1.0],
            self.convention(),
        )
    }

    /// The exact spatial shaping filter (third order for the profile and the alignment,
    /// second order for the cross-level and the gauge).
    pub fn shaping_filter(&self) -> ShapingFilter {
        self.rational().shaping_filter()
    }
}

impl Spectrum for FraGeometry {
    fn convention(&self) -> Convention {
        Convention::new(self.sidedness, FrequencyUnit::Angular)
    }

    fn density(&self, omega: f64) -> f64 {
        let o2 = omega * omega;
        let (w0, w1, w2) = (self.cut_on, self.omega1, self.omega2);
        if self.bounded() {
            return self.unregularized_density(omega);
        }
        let d = o2 + w0 * w0;
        self.a * w2 * w2 * (o2 + w1 * w1) / (d * d * (o2 + w2 * w2))
    }

    /// The variance: closed form `π A Ω₂ / (2 Ω₁ (Ω₁ + Ω₂))` one-sided (twice that
    /// two-sided) for the cross-level and the gauge, from the shaping filter's stationary
    /// Lyapunov equation for the profile and the alignment.
    fn variance(&self) -> Option<f64> {
        if self.bounded() {
            let (w1, w2) = (self.omega1, self.omega2);
            let one = PI * self.a * w2 / (2.0 * w1 * (w1 + w2));
            return Some(match self.sidedness {
                Sidedness::OneSided => one,
                Sidedness::TwoSided => 2.0 * one,
            });
        }
        self.rational().variance()
    }
}

impl ToShapingFilter for FraGeometry {
    fn to_shaping_filter(&self) -> Result<ShapingFilter> {
        Ok(self.shaping_filter())
    }

    fn quantity(&self) -> ProfileQuantity {
        self.component.quantity()
    }
}
