//! Excitation: spectra with explicit conventions, shaping filters (ORE B176, Kanai–Tajimi),
//! speed profiles and the moving-input transformations.
//!
//! * [`spectrum`]: [`Sidedness`], [`FrequencyUnit`], [`Convention`] and [`SpectralLevel`] make
//!   the conventions of a density values, with explicit conversions and the link
//!   `W = 2π S₀` (two-sided, per rad/s) between a white-noise level and its intensity
//!   `E[w(t₁) w(t₂)] = W δ(t₂ − t₁)`. The [`Spectrum`] trait evaluates a density in any
//!   convention.
//! * [`OreB176`]: the ORE/ERRI B176 vertical level and lateral alignment spectra
//!   `A Ω_c² / ((Ω² + Ω_r²)(Ω² + Ω_c²))` with closed-form variance (and the source paper's
//!   misprinted "bad track" level corrected to `1.080e-6`).
//! * [`OreB176Rails`]: the ORE B176 cross-level and gauge spectra (third order, closed-form
//!   variance); [`FraTrack`]: the US FRA track classes 1–6 (vertical profile, alignment,
//!   cross-level, gauge) and [`FraGeometry`], the FRA geometry spectra per class (Frýba's
//!   table of the FRA report), both regularized at long wavelengths by a documented cut-on.
//! * [`RationalSpectrum`]: any `κ |n(iΩ)|² / |d(iΩ)|²`, from a ratio of polynomials in `Ω²`
//!   (spectral factorization), from factor coefficients or from
//!   first/second-order [`Factor`]s, and its exact [`ShapingFilter`]
//!   `ds/dx = F s + G ξ(x)`, `u = H s`, with PSD and stationary covariance.
//! * [`Iso8608`]: ISO 8608 road classes A–H ([`RoadClass`], geometric-mean levels), one-sided
//!   cyclic `G_d(n₀)(n/n₀)^{−w}` regularized by a cut-on `n_c`; exact first-order filter for
//!   `w = 2`, a rational fit with its error stated otherwise.
//! * [`KanaiTajimi`]: `m_e ü + b_e u̇ + k_e u = w(t)`, its frequency response, output PSD,
//!   and the exact parameter match to a two-pole spectrum seen at speed `v`.
//! * [`SpeedProfile`]: [`ConstantSpeed`], the paper's [`SinusoidalSpeed`],
//!   [`PiecewiseLinearSpeed`] and closures ([`FnSpeed`]).
//! * [`ProfileInput`]: a random profile (track or road) — a spatial filter — seen at speed `v(t)` as a temporal [`LinearSystem`](crate::LinearSystem)
//!   with outputs `[u, u̇]`, by the frozen-speed model F or the exact transformation X
//!   ([`MovingInput`]); for a rough profile (density `∝ Ω⁻²`, like a road) `u̇` is not
//!   defined and only a structure that does not read it accepts it
//!   ([`ProfileInput::for_structure`]).
//! * [`MultiPointInput`]: one profile read at several contact points (the axles of a
//!   vehicle), the wheelbase delays `e^{−sL}` as cascades of balanced Padé sections
//!   ([`PadeDelay`]) in space, moved into time exactly for any speed history.
//! * [`MultiProfileInput`]: several independent profiles at the same contact points mixed
//!   into several channels per point — the left and right rails from vertical level and
//!   cross-level ([`MultiProfileInput::two_rails`]), or two road tracks — so that roll is
//!   excited; [`ContactInput`] is what a multi-axle vehicle needs of either input.
//!
//! ```
//! use randvib::excitation::{IrregularityLevel, OreB176, Spectrum};
//! // The paper's convention (two-sided), low irregularity: σ_u = 7.745 mm at any speed.
//! let track = OreB176::paper(IrregularityLevel::Low);
//! let sigma = track.variance().unwrap().sqrt();
//! assert!((sigma - 7.745393895949e-3).abs() < 1e-14);
//! ```

pub mod contact;
mod delay;
pub mod fra;
mod kanai_tajimi;
mod moving;
mod multi_point;
pub mod multi_profile;
mod ore_b176;
pub mod ore_b176_rails;
mod rational;
pub mod road;
mod shaping;
mod small;
pub mod spectrum;
mod speed;

pub use contact::ContactInput;
pub use delay::{MAX_PADE_ORDER, MAX_PADE_SECTIONS, PadeDelay};
pub use fra::{FraComponent, FraGeometry, FraTrack};
pub use kanai_tajimi::KanaiTajimi;
#[allow(deprecated)]
pub use moving::{MovingInput, ProfileInput, TrackInput};
pub(crate) use multi_point::check_offsets as check_contact_offsets;
pub use multi_point::{DelayAccuracy, DelayOptions, MultiPointInput};
pub use multi_profile::{CrossLevelForm, MultiProfileInput};
pub use ore_b176::{IrregularityLevel, OreB176, TrackComponent};
pub use ore_b176_rails::{OreB176Rails, RailDifference};
pub use rational::{Factor, RationalSpectrum};
pub use road::{Iso8608, Iso8608Parameters, RoadClass};
pub use shaping::{ProfileQuantity, ShapingFilter, ToShapingFilter};
pub use spectrum::{Convention, FrequencyUnit, Sidedness, SpectralLevel, Spectrum};
pub use speed::{ConstantSpeed, FnSpeed, PiecewiseLinearSpeed, SinusoidalSpeed, SpeedProfile};
