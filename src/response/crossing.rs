//! Level-crossing rates of a Gaussian output (Rice's formula with mean and correlation).

use super::moments::OutputMoments;
use super::special::{crossing_factor, norm_pdf};
use crate::check;
use crate::error::{Error, Result};

/// The moments of an output and its derivative at one time that crossing rates need.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CrossingMoments {
    /// Mean `m`.
    pub mean: f64,
    /// Mean rate `ṁ`.
    pub mean_rate: f64,
    /// `σ_x ≥ 0`.
    pub sigma_x: f64,
    /// `σ_ẋ ≥ 0`.
    pub sigma_dx: f64,
    /// Correlation `ρ ∈ [−1, 1]` of `x` and `ẋ`.
    pub rho: f64,
}

impl CrossingMoments {
    /// Validated moments.
    ///
    /// # Errors
    /// [`Error::NonFinite`] for a non-finite mean or mean rate, [`Error::Negative`] /
    /// [`Error::NonFinite`] for a bad standard deviation, [`Error::OutOfRange`] for `|ρ| > 1`.
    pub fn new(mean: f64, mean_rate: f64, sigma_x: f64, sigma_dx: f64, rho: f64) -> Result<Self> {
        check::finite("mean m", mean)?;
        check::finite("mean rate ṁ", mean_rate)?;
        check::non_negative("standard deviation σ_x", sigma_x)?;
        check::non_negative("standard deviation σ_ẋ", sigma_dx)?;
        if rho.is_nan() || rho.abs() > 1.0 {
            return Err(Error::OutOfRange {
                what: "correlation ρ of x and ẋ",
                value: rho,
                min: -1.0,
                max: 1.0,
            });
        }
        Ok(Self {
            mean,
            mean_rate,
            sigma_x,
            sigma_dx,
            rho,
        })
    }

    /// Zero-mean moments from [`OutputMoments`].
    pub fn from_moments(m: &OutputMoments) -> Self {
        Self::with_mean(m, 0.0, 0.0)
    }

    /// Moments from [`OutputMoments`] and the output's mean and mean rate (see
    /// [`OutputRows::mean`](super::OutputRows::mean)).
    pub fn with_mean(m: &OutputMoments, mean: f64, mean_rate: f64) -> Self {
        Self {
            mean,
            mean_rate,
            sigma_x: m.sigma_x,
            sigma_dx: m.sigma_dx,
            rho: m.rho,
        }
    }

    /// The moments of `−x`.
    pub(crate) fn negated(&self) -> Self {
        Self {
            mean: -self.mean,
            mean_rate: -self.mean_rate,
            ..*self
        }
    }
}

/// Mean rate of up-crossings of level `b`:
/// `ν⁺ = φ(u)/σ_x · [s φ(η) + μ Φ(η)]`, `u = (b − m)/σ_x`, `s = σ_ẋ√(1 − ρ²)`,
/// `μ = ṁ + ρ σ_ẋ u`, `η = μ/s`. Degenerate cases: `s = 0` gives `φ(u)/σ_x · max(μ, 0)`;
/// `σ_x = 0` (a deterministic output) gives `0` — exact for `b ≠ m`, and at `b = m` the
/// crossing is a Dirac impulse in time that a rate cannot carry (also reported as 0).
///
/// # Errors
/// [`Error::NonFinite`] for a non-finite level.
pub fn up_crossing_rate(m: &CrossingMoments, b: f64) -> Result<f64> {
    check::finite("crossing level b", b)?;
    Ok(rate(m, b))
}

pub(crate) fn rate(m: &CrossingMoments, b: f64) -> f64 {
    if m.sigma_x == 0.0 {
        return 0.0;
    }
    let u = (b - m.mean) / m.sigma_x;
    let s = m.sigma_dx * (1.0 - m.rho * m.rho).max(0.0).sqrt();
    let mu = m.mean_rate + m.rho * m.sigma_dx * u;
    let front = norm_pdf(u) / m.sigma_x;
    if front == 0.0 {
        return 0.0;
    }
    if s == 0.0 {
        return front * mu.max(0.0);
    }
    // s φ(η) + μ Φ(η) = s g(η), g = φ + ηΦ (a series near η = 0, one shared exponential
    // beyond).
    (front * s * crossing_factor(mu / s)).max(0.0)
}

/// Mean rate of down-crossings of level `b` (the up-crossings of `−b` by `−x`).
///
/// # Errors
/// [`Error::NonFinite`] for a non-finite level.
pub fn down_crossing_rate(m: &CrossingMoments, b: f64) -> Result<f64> {
    check::finite("crossing level b", b)?;
    Ok(rate(&m.negated(), -b))
}

/// Mean rate of out-crossings of the double barrier `±b`: `ν⁺(b) + ν⁻(−b)`.
///
/// # Errors
/// [`Error::NonPositive`] unless `b` is finite and `> 0`.
pub fn out_crossing_rate(m: &CrossingMoments, b: f64) -> Result<f64> {
    check::positive("double-barrier half-width b", b)?;
    Ok(rate(m, b) + rate(&m.negated(), b))
}
