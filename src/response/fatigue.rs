//! Spectral fatigue damage for an S–N curve `N sᵏ = C` (`s` the cycle amplitude).
//!
//! Every rate is `ν · (√(2λ₀))ᵏ Γ(1 + k/2)/C` times a dimensionless factor, and the moments
//! enter only through square roots and quotients (`α₂ = (λ₂/√λ₀)/√λ₄`, never `λ₀λ₄`): the
//! rates hold for any finite moments. The amplitude factor is evaluated as a product where
//! every intermediate is a normal number, else as `exp` of its logarithm
//! (`k/2 · ln 2λ₀ + ln Γ(1 + k/2) − ln C`), so neither `Γ(1 + k/2)` overflowing nor
//! `λ₀^{k/2}` underflowing makes a finite rate infinite, zero or NaN.

use super::spectral::SpectralMoments;
use crate::check;
use crate::error::{Error, Result};
use crate::special::{gamma, ln_gamma};
use std::f64::consts::{LN_2, PI};

/// An S–N curve `N sᵏ = C`: `N` cycles of amplitude `s` to failure.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SnCurve {
    k: f64,
    c: f64,
    /// `Γ(1 + k/2)` (infinite beyond `k ≈ 340`), its logarithm, and `ln Γ(1 + k)`, which
    /// every damage rate needs: computed once.
    gamma_half: f64,
    ln_gamma_half: f64,
    ln_gamma_full: f64,
}

impl SnCurve {
    /// The curve with exponent `k` and constant `C`.
    ///
    /// # Errors
    /// [`Error::NonPositive`] unless both are finite and `> 0`.
    pub fn new(k: f64, c: f64) -> Result<Self> {
        let k = check::positive("S–N exponent k", k)?;
        Ok(Self {
            k,
            c: check::positive("S–N constant C", c)?,
            gamma_half: gamma(1.0 + k / 2.0),
            ln_gamma_half: ln_gamma(1.0 + k / 2.0),
            ln_gamma_full: ln_gamma(1.0 + k),
        })
    }

    /// The exponent `k`.
    pub fn k(&self) -> f64 {
        self.k
    }

    /// The constant `C`.
    pub fn c(&self) -> f64 {
        self.c
    }

    /// Miner damage `sᵏ/C` of one cycle of amplitude `s`: `|s|ᵏ/C` where `|s|ᵏ` is a normal
    /// number, else `exp(k ln|s| − ln C)` (so `sᵏ` beyond the double range does not make a
    /// finite damage infinite or zero); `+∞` only where `sᵏ/C` itself exceeds the largest
    /// double.
    pub fn cycle_damage(&self, s: f64) -> f64 {
        let s = s.abs();
        let p = s.powf(self.k);
        if p.is_normal() || s == 0.0 || s.is_nan() {
            return p / self.c;
        }
        (self.k * s.ln() - self.c.ln()).exp()
    }

    /// `rate · (√(2λ₀))ᵏ Γ(1 + k/2) / C` for `λ₀ > 0` and a finite `rate`: the product where
    /// every intermediate is a normal number, else `± exp(ln|rate| + k/2 (ln 2 + ln λ₀) +
    /// ln Γ(1 + k/2) − ln C)`.
    ///
    /// # Errors
    /// [`Error::OutOfRange`] if the result exceeds the largest double.
    fn times_amplitude(&self, rate: f64, l0: f64) -> Result<f64> {
        if rate == 0.0 || l0 == 0.0 {
            return Ok(0.0);
        }
        let p = (2.0 * l0).sqrt().powf(self.k);
        let a = rate * p;
        let b = a * self.gamma_half;
        let d = b / self.c;
        if [p, a, self.gamma_half, b, d].iter().all(|v| v.is_normal()) {
            return Ok(d);
        }
        let ln =
            rate.abs().ln() + 0.5 * self.k * (LN_2 + l0.ln()) + self.ln_gamma_half - self.c.ln();
        let d = ln.exp();
        if !d.is_finite() {
            return Err(Error::OutOfRange {
                what: "decimal logarithm of the fatigue damage rate (the rate overflows a double: express the stresses in larger units, with C rescaled by that factor to the power k)",
                value: ln / std::f64::consts::LN_10,
                min: f64::NEG_INFINITY,
                max: f64::MAX.log10(),
            });
        }
        Ok(d.copysign(rate))
    }
}

/// The spectral damage methods.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FatigueMethod {
    /// Rayleigh amplitudes at the zero up-crossing rate (needs λ₀, λ₂).
    NarrowBand,
    /// Dirlik (1985) (needs λ₀, λ₁, λ₂, λ₄).
    Dirlik,
    /// Tovo–Benasciutti (2005) (needs λ₀, λ₁, λ₂, λ₄).
    TovoBenasciutti,
}

/// Narrow-band damage rate `d = ν₀⁺ (√(2λ₀))ᵏ Γ(1 + k/2) / C`.
///
/// # Errors
/// [`Error::OutOfRange`] if the rate exceeds the largest double.
pub fn narrow_band(m: &SpectralMoments, sn: &SnCurve) -> Result<f64> {
    sn.times_amplitude(m.zero_upcrossing_rate(), m.l0)
}

/// `α₁ = λ₁/√(λ₀λ₂)` and `α₂ = λ₂/√(λ₀λ₄)` from quotients of square roots (no product of
/// moments, which would over- or underflow), for positive `λ₀, λ₂, λ₄`.
pub(super) fn alphas(m: &SpectralMoments, l4: f64) -> (f64, f64) {
    let (r0, r2) = (m.l0.sqrt(), m.l2.sqrt());
    (m.l1 / r0 / r2, (r2 / r0) * (r2 / l4.sqrt()))
}

fn l4_of(m: &SpectralMoments, what: &'static str) -> Result<f64> {
    m.l4.ok_or(Error::InfiniteSpectralMoment {
        what,
        order: 4,
        needed: 3,
    })
}

/// Dirlik's damage rate (see the [module docs](super) for the coefficients), evaluated as
/// `d = ν_p (√(2λ₀))ᵏ Γ(1 + k/2)/C · [g + D₂|R|ᵏ + D₃]` with
/// `g = D₁ (Q/√2)ᵏ Γ(1 + k)/Γ(1 + k/2)` from logarithms. With `x_m = α₁α₂`,
/// `D₁ = 2α₂(α₁ − α₂)/(1 + α₂²)` and the numerator of `Q` reduces exactly to `D₁²`
/// (`α₂ − D₃ − D₂R = α₂ − 1 + D₁ + D₂(1 − R) = D₁²`), so `Q = 1.25 D₁`: no `0/0` where
/// `α₁ = α₂` (there `g = 0`, `R = α₂`, `D₂ = 1`, `D₃ = 0`, `d = α₂^{k−1} d_NB`).
/// `D₂|R|ᵏ + D₃ = 1 − D₁ + D₂(|R|ᵏ − 1)` with `D₂ = den²/(den − num)` (`R = num/den`):
/// both vanish only as `α₂ → 1`, where every `D` tends to the Rayleigh limit
/// (`D₁ → 0`, the bracket → 1, `ν_p → ν₀⁺`) and the rate to the narrow-band one, which is
/// returned where `den` or `den − num` is not positive (`α₂ = 1` to round-off).
///
/// # Errors
/// [`Error::InfiniteSpectralMoment`] if `λ₄` is infinite, [`Error::OutOfRange`] if
/// `α₂ > α₁` beyond round-off (`10⁻¹²` relative: the moments are not those of a
/// non-negative spectrum, `λ₂³ ≤ λ₁²λ₄`) or if the rate exceeds the largest double.
pub fn dirlik(m: &SpectralMoments, sn: &SnCurve) -> Result<f64> {
    let l4 = l4_of(m, "Dirlik's fatigue damage")?;
    if m.l0 == 0.0 || m.l2 == 0.0 || l4 == 0.0 {
        return Ok(0.0);
    }
    let k = sn.k;
    let nu_p = (l4.sqrt() / m.l2.sqrt()) / (2.0 * PI);
    let (a1, a2) = alphas(m, l4);
    if a2 > a1 * (1.0 + 1e-12) {
        return Err(Error::OutOfRange {
            what: "bandwidth α₂ = λ₂/√(λ₀λ₄) of Dirlik's damage (must not exceed α₁ = λ₁/√(λ₀λ₂), λ₂³ ≤ λ₁²λ₄, for the moments of a non-negative spectrum)",
            value: a2,
            min: 0.0,
            max: a1,
        });
    }
    // Within round-off α₁ = α₂: D₁ = 0.
    let d1 = 2.0 * a2 * (a1 - a2).max(0.0) / (1.0 + a2 * a2);
    let num = a2 * (1.0 - a1) - d1 * d1;
    let den = (1.0 - a2) - d1 + d1 * d1;
    if !(den > 0.0 && den - num > 0.0) {
        // α₂ = 1 to round-off: the narrow-band (Rayleigh) limit.
        return narrow_band(m, sn);
    }
    let r = num / den;
    let d2 = den * den / (den - num);
    let tail = (1.0 - d1) + d2 * (k * r.abs().ln()).exp_m1();
    let g = if d1 > 0.0 {
        let q = 1.25 * d1;
        d1 * (k * (q / std::f64::consts::SQRT_2).ln() + sn.ln_gamma_full - sn.ln_gamma_half).exp()
    } else {
        0.0
    };
    let factor = g + tail;
    if !factor.is_finite() {
        return Err(Error::OutOfRange {
            what: "Dirlik's damage factor D₁(Q/√2)ᵏ Γ(1 + k)/Γ(1 + k/2) + D₂|R|ᵏ + D₃ (overflows a double: the S–N exponent k is too large for these moments)",
            value: factor,
            min: 0.0,
            max: f64::MAX,
        });
    }
    sn.times_amplitude(nu_p * factor, m.l0)
}

/// Tovo–Benasciutti damage rate `d = [b + (1 − b) α₂^{k−1}] d_NB` (see the
/// [module docs](super) for `b`).
///
/// # Errors
/// [`Error::InfiniteSpectralMoment`] if `λ₄` is infinite, [`Error::OutOfRange`] if the rate
/// exceeds the largest double.
pub fn tovo_benasciutti(m: &SpectralMoments, sn: &SnCurve) -> Result<f64> {
    let factor = tovo_benasciutti_factor(m, sn)?;
    match narrow_band(m, sn) {
        Ok(nb) if (factor * nb).is_normal() || factor == 0.0 => Ok(factor * nb),
        // The narrow-band rate overflows or `factor · d_NB` is not a normal number: one
        // product from logarithms.
        _ => sn.times_amplitude(factor * m.zero_upcrossing_rate(), m.l0),
    }
}

/// `b + (1 − b) α₂^{k−1}`, the factor of [`tovo_benasciutti`] on the narrow-band rate (0
/// where that rate is 0).
///
/// # Errors
/// As [`tovo_benasciutti`].
pub(crate) fn tovo_benasciutti_factor(m: &SpectralMoments, sn: &SnCurve) -> Result<f64> {
    let l4 = l4_of(m, "Tovo–Benasciutti fatigue damage")?;
    if m.l0 == 0.0 || m.l2 == 0.0 || l4 == 0.0 {
        return Ok(0.0);
    }
    let (a1, a2) = alphas(m, l4);
    let b = if (1.0 - a2).abs() < 1e-12 {
        1.0
    } else {
        (a1 - a2) * (1.112 * (1.0 + a1 * a2 - (a1 + a2)) * (2.11 * a2).exp() + (a1 - a2))
            / ((a2 - 1.0) * (a2 - 1.0))
    };
    Ok(b + (1.0 - b) * a2.powf(sn.k - 1.0))
}

/// The damage rate of `method`.
///
/// # Errors
/// As the method.
pub fn damage_rate(m: &SpectralMoments, sn: &SnCurve, method: FatigueMethod) -> Result<f64> {
    match method {
        FatigueMethod::NarrowBand => narrow_band(m, sn),
        FatigueMethod::Dirlik => dirlik(m, sn),
        FatigueMethod::TovoBenasciutti => tovo_benasciutti(m, sn),
    }
}

/// Damage over a time history of (quasi-stationary) moments, `D = ∫ d(t) dt` by the
/// trapezoidal rule.
///
/// # Errors
/// [`Error::DimensionMismatch`] if `times` and `moments` differ in length,
/// [`Error::NonPositive`] for non-increasing times, and the method's errors.
pub fn damage_history(
    times: &[f64],
    moments: &[SpectralMoments],
    sn: &SnCurve,
    method: FatigueMethod,
) -> Result<f64> {
    if times.len() != moments.len() {
        return Err(Error::DimensionMismatch {
            what: "spectral moments history (one per time)",
            expected: (times.len(), 1),
            found: (moments.len(), 1),
        });
    }
    let mut total = 0.0;
    let mut prev: Option<(f64, f64)> = None;
    for (&t, m) in times.iter().zip(moments) {
        check::finite("time t", t)?;
        let d = damage_rate(m, sn, method)?;
        if let Some((t0, d0)) = prev {
            if t <= t0 {
                return Err(Error::NonPositive {
                    what: "time step between consecutive history points (times must increase)",
                    value: t - t0,
                });
            }
            total += 0.5 * (d + d0) * (t - t0);
        }
        prev = Some((t, d));
    }
    Ok(total)
}
