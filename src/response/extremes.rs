//! The distribution of the largest `|x|` over a run, its mean and standard deviation, and the
//! classical stationary peak factors.

use super::first_passage::{
    Barrier, Method, ResponsePoint, Start, final_survival, validate_history,
};
use super::spectral::SpectralMoments;
use crate::check;
use crate::error::{Error, Result};

/// Mean and standard deviation of the largest value (or of a peak factor).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ExtremeStats {
    /// Mean.
    pub mean: f64,
    /// Standard deviation.
    pub std: f64,
}

/// `F(b) = P(max |x| ≤ b)` over the history: `L₀(b) exp(−∫ h(b, t) dt)` with the double-barrier
/// hazard of `method`.
///
/// # Errors
/// [`Error::NonPositive`] for a level that is not finite and `> 0`, and the history errors of
/// [`first_passage`](super::first_passage).
pub fn max_abs_cdf(history: &[ResponsePoint], b: f64, method: Method, start: Start) -> Result<f64> {
    let b = check::positive("level b of the largest |x|", b)?;
    validate_history(history)?;
    Ok(final_survival(
        history,
        Barrier::Double(b),
        b,
        method,
        start,
    ))
}

/// Gauss–Legendre nodes and weights on [−1, 1], eight points.
const GL8: [(f64, f64); 4] = [
    (0.183_434_642_495_649_8, 0.362_683_783_378_362),
    (0.525_532_409_916_329, 0.313_706_645_877_887_3),
    (0.796_666_477_413_626_7, 0.222_381_034_453_374_5),
    (0.960_289_856_497_536_3, 0.101_228_536_290_376_3),
];

/// Mean and standard deviation of `max |x|` over the history:
/// `E[max] = ∫₀^∞ [1 − F(b)] db`, `E[max²] = ∫₀^∞ 2b [1 − F(b)] db`, by composite eight-point
/// Gauss–Legendre quadrature (256 panels) up to the level where `1 − F < 10⁻¹⁴`.
///
/// # Errors
/// The history errors of [`first_passage`](super::first_passage).
pub fn max_abs_stats(
    history: &[ResponsePoint],
    method: Method,
    start: Start,
) -> Result<ExtremeStats> {
    validate_history(history)?;
    let scale = history
        .iter()
        .map(|p| p.moments.mean.abs() + p.moments.sigma_x)
        .fold(0.0f64, f64::max);
    if scale == 0.0 {
        return Ok(ExtremeStats {
            mean: 0.0,
            std: 0.0,
        });
    }
    let tail = |b: f64| 1.0 - final_survival(history, Barrier::Double(b), b, method, start);
    let mut upper = 4.0 * scale;
    while tail(upper) > 1e-14 {
        upper *= 1.5;
        if upper > 1e3 * scale {
            break;
        }
    }
    let panels = 256;
    let w = upper / panels as f64;
    let (mut m1, mut m2) = (0.0, 0.0);
    for p in 0..panels {
        let mid = (p as f64 + 0.5) * w;
        for &(x, wt) in &GL8 {
            for b in [mid - 0.5 * w * x, mid + 0.5 * w * x] {
                let g = tail(b) * wt * 0.5 * w;
                m1 += g;
                m2 += 2.0 * b * g;
            }
        }
    }
    Ok(ExtremeStats {
        mean: m1,
        std: (m2 - m1 * m1).max(0.0).sqrt(),
    })
}

/// Euler's constant γ.
const EULER_GAMMA: f64 = 0.577_215_664_901_532_9;

fn crossings(m: &SpectralMoments, duration: f64, what: &'static str) -> Result<f64> {
    check::positive("duration T", duration)?;
    let nt = 2.0 * m.zero_upcrossing_rate() * duration;
    if nt.is_nan() || nt <= 1.0 {
        return Err(Error::OutOfRange {
            what,
            value: nt,
            min: 1.0,
            max: f64::INFINITY,
        });
    }
    Ok(nt)
}

/// Davenport's (1964) peak factor of the largest `|x|` of a stationary Gaussian output over a
/// duration `T`: with `ν T`, `ν = 2ν₀⁺` the zero-crossing rate,
/// `p = √(2 ln νT) + γ/√(2 ln νT)`, `σ_p = π/(√6 √(2 ln νT))`. Multiply by `σ_x = √λ₀` for the
/// largest value.
///
/// # Errors
/// [`Error::NonPositive`] for a bad duration, [`Error::OutOfRange`] if `νT ≤ 1`.
pub fn davenport(m: &SpectralMoments, duration: f64) -> Result<ExtremeStats> {
    let nt = crossings(
        m,
        duration,
        "expected zero crossings νT of Davenport's peak factor",
    )?;
    let a = (2.0 * nt.ln()).sqrt();
    Ok(ExtremeStats {
        mean: a + EULER_GAMMA / a,
        std: std::f64::consts::PI / (6.0f64.sqrt() * a),
    })
}

/// Der Kiureghian's (1980) peak factor of the largest `|x|`: with the effective rate
/// `ν_e = (1.63 q^{0.45} − 0.38) ν` for `q < 0.69` (`ν_e = ν` otherwise, `ν = 2ν₀⁺`),
/// `p = √(2 ln ν_eT) + γ/√(2 ln ν_eT)`, `σ_p = 1.2/√(2 ln ν_eT) − 5.4/(13 + (2 ln ν_eT)^{3.2})`.
///
/// # Errors
/// [`Error::NonPositive`] for a bad duration, [`Error::OutOfRange`] if `ν_eT ≤ 1`.
pub fn der_kiureghian(m: &SpectralMoments, duration: f64) -> Result<ExtremeStats> {
    let nt = crossings(
        m,
        duration,
        "expected zero crossings νT of Der Kiureghian's peak factor",
    )?;
    let q = m.q();
    let ne = if q < 0.69 {
        (1.63 * q.powf(0.45) - 0.38) * nt
    } else {
        nt
    };
    if ne.is_nan() || ne <= 1.0 {
        return Err(Error::OutOfRange {
            what: "effective crossings ν_e T of Der Kiureghian's peak factor",
            value: ne,
            min: 1.0,
            max: f64::INFINITY,
        });
    }
    let l = 2.0 * ne.ln();
    let a = l.sqrt();
    Ok(ExtremeStats {
        mean: a + EULER_GAMMA / a,
        std: 1.2 / a - 5.4 / (13.0 + l.powf(3.2)),
    })
}
