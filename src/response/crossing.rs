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
/// Any finite moments: at extreme magnitudes (where `η` or `φ(u)/σ_x` over- or underflows)
/// the rate is formed in logarithms.
///
/// # Errors
/// [`Error::NonFinite`] for a non-finite level, [`Error::OutOfRange`] if the rate exceeds
/// the largest double.
pub fn up_crossing_rate(m: &CrossingMoments, b: f64) -> Result<f64> {
    check::finite("crossing level b", b)?;
    representable(rate(m, b))
}

/// A rate that exceeds the largest double is an error.
fn representable(nu: f64) -> Result<f64> {
    if nu.is_finite() {
        Ok(nu)
    } else {
        Err(Error::OutOfRange {
            what: "crossing rate (beyond the largest double: σ_ẋ/σ_x or ṁ/σ_x is too large; express the time in longer units)",
            value: nu,
            min: 0.0,
            max: f64::MAX,
        })
    }
}

/// `ν⁺` of level `b` (`+∞` only where the true rate exceeds the largest double). The product
/// `φ(u)/σ_x · s g(μ/s)` where `φ(u)/σ_x`, `φ(u)/σ_x · s` are normal numbers and `η = μ/s`
/// and the result are finite (the ordinary case); otherwise [`rate_extreme`].
pub(crate) fn rate(m: &CrossingMoments, b: f64) -> f64 {
    if m.sigma_x == 0.0 {
        return 0.0;
    }
    let u = (b - m.mean) / m.sigma_x;
    let s = m.sigma_dx * (1.0 - m.rho * m.rho).max(0.0).sqrt();
    let mu = m.mean_rate + m.rho * m.sigma_dx * u;
    let front = norm_pdf(u) / m.sigma_x;
    if front == 0.0 && u.abs() > EXTREME_U {
        return 0.0;
    }
    if front.is_normal() && front.is_finite() {
        if s == 0.0 {
            let nu = front * mu.max(0.0);
            if nu.is_finite() && (nu.is_normal() || nu == 0.0) {
                return nu;
            }
        } else {
            let fs = front * s;
            let eta = mu / s;
            if fs.is_normal() && eta.is_finite() {
                // s φ(η) + μ Φ(η) = s g(η), g = φ + ηΦ (a series near η = 0, one shared
                // exponential beyond).
                let nu = fs * crossing_factor(eta);
                if nu.is_finite() {
                    return nu.max(0.0);
                }
            }
        }
    }
    rate_extreme(m, u)
}

/// Beyond this `|u|` the rate is below the smallest double for any finite moments:
/// `ln ν ≤ −u²/2 + ln(1 + |u|) + ln(f64::MAX) − ln(5·10⁻³²⁴) < −745`.
const EXTREME_U: f64 = 70.0;

/// `ν⁺` at extreme magnitudes (`u = (b − m)/σ_x`), where `φ(u)/σ_x` or `μ` over- or
/// underflows or `η = μ/s` overflows: in units of `w = max(|ṁ|, σ_ẋ)`,
/// `Y = s g(η)/w = (s/w) g(η)` (`max(μ/w, 0)` where `s/w = 0` or `η = ±∞`: there
/// `s g(η) = μΦ(η) + sφ(η)` is `μ` for `η → +∞` and `0` for `η → −∞`), and
/// `ν = exp(ln φ(u) + ln Y + ln w − ln σ_x)` (`−∞` for `Y = 0`).
fn rate_extreme(m: &CrossingMoments, u: f64) -> f64 {
    let w = m.mean_rate.abs().max(m.sigma_dx);
    if u.abs() > EXTREME_U || u.is_nan() || w == 0.0 {
        return 0.0;
    }
    let sd = m.sigma_dx / w;
    let s = sd * ((1.0 - m.rho) * (1.0 + m.rho)).max(0.0).sqrt();
    let mu = m.mean_rate / w + m.rho * sd * u;
    let eta = mu / s;
    let y = if s == 0.0 || !eta.is_finite() {
        mu.max(0.0)
    } else {
        (s * crossing_factor(eta)).max(0.0)
    };
    if y == 0.0 {
        return 0.0;
    }
    let ln_pdf = -0.5 * u * u - 0.5 * (2.0 * std::f64::consts::PI).ln();
    (ln_pdf + y.ln() + w.ln() - m.sigma_x.ln()).exp()
}

/// Mean rate of down-crossings of level `b` (the up-crossings of `−b` by `−x`).
///
/// # Errors
/// [`Error::NonFinite`] for a non-finite level, [`Error::OutOfRange`] if the rate exceeds
/// the largest double.
pub fn down_crossing_rate(m: &CrossingMoments, b: f64) -> Result<f64> {
    check::finite("crossing level b", b)?;
    representable(rate(&m.negated(), -b))
}

/// Mean rate of out-crossings of the double barrier `±b`: `ν⁺(b) + ν⁻(−b)`.
///
/// # Errors
/// [`Error::NonPositive`] unless `b` is finite and `> 0`, [`Error::OutOfRange`] if the rate
/// exceeds the largest double.
pub fn out_crossing_rate(m: &CrossingMoments, b: f64) -> Result<f64> {
    check::positive("double-barrier half-width b", b)?;
    representable(rate(m, b) + rate(&m.negated(), b))
}
