//! Spectral fatigue damage for an S–N curve `N sᵏ = C` (`s` the cycle amplitude).

use super::spectral::SpectralMoments;
use crate::check;
use crate::error::{Error, Result};
use crate::special::gamma;
use std::f64::consts::{PI, SQRT_2};

/// An S–N curve `N sᵏ = C`: `N` cycles of amplitude `s` to failure.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SnCurve {
    k: f64,
    c: f64,
    /// `Γ(1 + k/2)`, `Γ(1 + k)` and `√2^k`, which every damage rate needs: computed once.
    gamma_half: f64,
    gamma_full: f64,
    sqrt2_k: f64,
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
            gamma_full: gamma(1.0 + k),
            sqrt2_k: SQRT_2.powf(k),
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

    /// Miner damage `sᵏ/C` of one cycle of amplitude `s`.
    pub fn cycle_damage(&self, s: f64) -> f64 {
        s.abs().powf(self.k) / self.c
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
/// None for validated inputs (kept fallible for symmetry with the other methods).
pub fn narrow_band(m: &SpectralMoments, sn: &SnCurve) -> Result<f64> {
    Ok(m.zero_upcrossing_rate() * (2.0 * m.l0).sqrt().powf(sn.k) * sn.gamma_half / sn.c)
}

fn l4_of(m: &SpectralMoments, what: &'static str) -> Result<f64> {
    m.l4.ok_or(Error::InfiniteSpectralMoment {
        what,
        order: 4,
        needed: 3,
    })
}

/// Dirlik's damage rate (see the [module docs](super) for the coefficients).
///
/// # Errors
/// [`Error::InfiniteSpectralMoment`] if `λ₄` is infinite.
pub fn dirlik(m: &SpectralMoments, sn: &SnCurve) -> Result<f64> {
    let l4 = l4_of(m, "Dirlik's fatigue damage")?;
    if m.l0 == 0.0 || m.l2 == 0.0 || l4 == 0.0 {
        return Ok(0.0);
    }
    let k = sn.k;
    let nu_p = (l4 / m.l2).sqrt() / (2.0 * PI);
    let xm = m.l1 / m.l0 * (m.l2 / l4).sqrt();
    let a2 = m.l2 / (m.l0 * l4).sqrt();
    let d1 = 2.0 * (xm - a2 * a2) / (1.0 + a2 * a2);
    let r = (a2 - xm - d1 * d1) / (1.0 - a2 - d1 + d1 * d1);
    let d2 = (1.0 - a2 - d1 + d1 * d1) / (1.0 - r);
    let d3 = 1.0 - d1 - d2;
    let q = 1.25 * (a2 - d3 - d2 * r) / d1;
    let bracket =
        d1 * q.powf(k) * sn.gamma_full + sn.sqrt2_k * sn.gamma_half * (d2 * r.abs().powf(k) + d3);
    Ok(nu_p * m.l0.sqrt().powf(k) * bracket / sn.c)
}

/// Tovo–Benasciutti damage rate `d = [b + (1 − b) α₂^{k−1}] d_NB` (see the
/// [module docs](super) for `b`).
///
/// # Errors
/// [`Error::InfiniteSpectralMoment`] if `λ₄` is infinite.
pub fn tovo_benasciutti(m: &SpectralMoments, sn: &SnCurve) -> Result<f64> {
    Ok(tovo_benasciutti_factor(m, sn)? * narrow_band(m, sn)?)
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
    let a1 = m.l1 / (m.l0 * m.l2).sqrt();
    let a2 = m.l2 / (m.l0 * l4).sqrt();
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
