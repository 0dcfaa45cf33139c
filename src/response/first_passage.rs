//! First-passage probability over a time history of moments: Poisson and the non-stationary
//! Vanmarcke hazard, single and double barrier.

use super::crossing::{CrossingMoments, rate};
use super::special::norm_cdf;
use crate::check;
use crate::error::{Error, Result};
use std::f64::consts::PI;

/// A barrier: the single level `x = b` or the double barrier `|x| = b` (`b > 0`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Barrier {
    /// Failure when `x` first exceeds `b`.
    Single(f64),
    /// Failure when `|x|` first exceeds `b`.
    Double(f64),
}

impl Barrier {
    /// The level `b`, validated.
    ///
    /// # Errors
    /// [`Error::NonPositive`] unless the level is finite and `> 0`.
    pub fn level(&self) -> Result<f64> {
        match *self {
            Barrier::Single(b) => check::positive("single barrier level b", b),
            Barrier::Double(b) => check::positive("double barrier half-width b", b),
        }
    }

    /// Whether the value `x` is beyond the barrier.
    pub fn exceeded(&self, x: f64) -> bool {
        match *self {
            Barrier::Single(b) => x > b,
            Barrier::Double(b) => x.abs() > b,
        }
    }
}

/// The hazard model.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    /// Independent crossings: `h = ν`.
    Poisson,
    /// Crossings in clumps (Vanmarcke 1975), non-stationary through `q(t)` and `r(t)`.
    Vanmarcke,
}

/// The state at the start of the history.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Start {
    /// From rest (`σ_x(0) = 0`): `L₀ = 1`, or 0 for a mean already beyond the barrier.
    Rest,
    /// From a stationary state: `L₀ = 1 − e^{−r₀²/2}` (Vanmarcke), the Gaussian probability of
    /// starting inside the safe domain (Poisson).
    Stationary,
}

/// The moments of an output at one time, with its bandwidth `q ∈ [0, 1]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ResponsePoint {
    /// Time.
    pub t: f64,
    /// Mean, mean rate, standard deviations and correlation.
    pub moments: CrossingMoments,
    /// Vanmarcke's bandwidth `q = √(1 − λ₁²/(λ₀λ₂))` (stationary or quasi-stationary value).
    pub q: f64,
}

impl ResponsePoint {
    /// A validated point.
    ///
    /// # Errors
    /// [`Error::NonFinite`] for a non-finite time, [`Error::OutOfRange`] for `q ∉ [0, 1]`.
    pub fn new(t: f64, moments: CrossingMoments, q: f64) -> Result<Self> {
        check::finite("time t", t)?;
        if !(0.0..=1.0).contains(&q) {
            return Err(Error::OutOfRange {
                what: "bandwidth q",
                value: q,
                min: 0.0,
                max: 1.0,
            });
        }
        Ok(Self { t, moments, q })
    }
}

/// The hazard `h(t)` of first passage at one time (see the [module docs](super)).
///
/// # Errors
/// [`Error::NonPositive`] for a barrier level that is not finite and `> 0`.
pub fn hazard(p: &ResponsePoint, barrier: Barrier, method: Method) -> Result<f64> {
    let b = barrier.level()?;
    Ok(hazard_unchecked(p, barrier, b, method))
}

fn hazard_unchecked(p: &ResponsePoint, barrier: Barrier, b: f64, method: Method) -> f64 {
    let [poisson, vanmarcke] = hazards_unchecked(p, barrier, b);
    match method {
        Method::Poisson => poisson,
        Method::Vanmarcke => vanmarcke,
    }
}

/// `[Poisson, Vanmarcke]` hazards of `barrier` at `p`, the crossing rate computed once.
///
/// # Errors
/// As [`hazard`].
pub(crate) fn hazards(p: &ResponsePoint, barrier: Barrier) -> Result<[f64; 2]> {
    let b = barrier.level()?;
    Ok(hazards_unchecked(p, barrier, b))
}

fn hazards_unchecked(p: &ResponsePoint, barrier: Barrier, b: f64) -> [f64; 2] {
    let m = &p.moments;
    let (nu, r, c) = match barrier {
        Barrier::Single(_) => (rate(m, b), (b - m.mean) / m.sigma_x, (2.0 * PI).sqrt()),
        Barrier::Double(_) => (
            rate(m, b) + rate(&m.negated(), b),
            (b - m.mean.abs()) / m.sigma_x,
            (PI / 2.0).sqrt(),
        ),
    };
    let vanmarcke = if m.sigma_x == 0.0 {
        // A deterministic output: the hazard is the rate (0 unless the level is the mean).
        nu
    } else if r <= 0.0 {
        // The level at or below the mean: certain failure, however small the crossing rate
        // (which underflows to 0 once the level is some 38 σ below the mean).
        f64::INFINITY
    } else if nu == 0.0 {
        0.0
    } else {
        clumped(nu, c * p.q.powf(1.2), r)
    };
    [nu, vanmarcke]
}

/// Vanmarcke's hazard `ν (1 − e^{−c r})/(1 − e^{−r²/2})` for `r > 0`, `c = k q^{1.2}`: 0 for
/// `q = 0` (the ratio is 0 for every `r`), and for `r < 10⁻¹⁰⁰`, where `r²/2` would underflow
/// the denominator to 0, its limit `2 ν c / r` (relative error `c r/2`).
#[inline]
pub(super) fn clumped(nu: f64, c: f64, r: f64) -> f64 {
    if c == 0.0 {
        0.0
    } else if r < 1e-100 {
        nu * (2.0 * c / r)
    } else {
        let num = -(-c * r).exp_m1();
        let den = -(-0.5 * r * r).exp_m1();
        nu * num / den
    }
}

/// `L₀`, the probability of starting in the safe domain.
pub(crate) fn start_probability(
    p: &ResponsePoint,
    barrier: Barrier,
    b: f64,
    method: Method,
    start: Start,
) -> f64 {
    let m = &p.moments;
    match start {
        // At rest the output is its mean: inside the safe domain or, with a mean already
        // beyond the barrier, failed at the start.
        Start::Rest => {
            if barrier.exceeded(m.mean) {
                0.0
            } else {
                1.0
            }
        }
        Start::Stationary => {
            if m.sigma_x == 0.0 {
                return if barrier.exceeded(m.mean) { 0.0 } else { 1.0 };
            }
            match method {
                Method::Vanmarcke => {
                    let r = match barrier {
                        Barrier::Single(_) => (b - m.mean) / m.sigma_x,
                        Barrier::Double(_) => (b - m.mean.abs()) / m.sigma_x,
                    };
                    if r <= 0.0 {
                        0.0
                    } else {
                        -(-0.5 * r * r).exp_m1()
                    }
                }
                Method::Poisson => match barrier {
                    Barrier::Single(_) => norm_cdf((b - m.mean) / m.sigma_x),
                    Barrier::Double(_) => {
                        norm_cdf((b - m.mean) / m.sigma_x) - norm_cdf((-b - m.mean) / m.sigma_x)
                    }
                },
            }
        }
    }
}

pub(crate) fn validate_history(history: &[ResponsePoint]) -> Result<()> {
    if history.is_empty() {
        return Err(Error::InvalidModel {
            what: "empty history of response moments",
            hint: "pass at least one time point",
        });
    }
    // The fields are public: every point is checked as its constructors would.
    for p in history {
        let m = &p.moments;
        let moments = CrossingMoments::new(m.mean, m.mean_rate, m.sigma_x, m.sigma_dx, m.rho)?;
        ResponsePoint::new(p.t, moments, p.q)?;
    }
    for w in history.windows(2) {
        let dt = w[1].t - w[0].t;
        if dt.is_nan() || dt <= 0.0 {
            return Err(Error::NonPositive {
                what: "time step between consecutive history points (times must increase)",
                value: dt,
            });
        }
        if !dt.is_finite() {
            return Err(Error::NonFinite {
                what: "time step between consecutive history points (the span overflows; shift or rescale the times)",
                row: 0,
                col: 0,
                value: dt,
            });
        }
    }
    Ok(())
}

/// Cumulative first-passage probability `P_f(tᵢ) = 1 − L₀ exp(−∫₀^{tᵢ} h dt)` at every point of
/// the history (trapezoidal rule for the integral).
///
/// # Errors
/// [`Error::NonPositive`] for a bad barrier or non-increasing times, [`Error::NonFinite`] for
/// times whose span overflows, [`Error::InvalidModel`] for an empty history, and the errors of
/// [`CrossingMoments::new`] and [`ResponsePoint::new`] for a point whose (public) fields are
/// out of their range.
pub fn first_passage(
    history: &[ResponsePoint],
    barrier: Barrier,
    method: Method,
    start: Start,
) -> Result<Vec<f64>> {
    let b = barrier.level()?;
    validate_history(history)?;
    Ok(survival(history, barrier, b, method, start)
        .into_iter()
        .map(|s| 1.0 - s)
        .collect())
}

/// `L₀ exp(−∫h)` at every point.
pub(crate) fn survival(
    history: &[ResponsePoint],
    barrier: Barrier,
    b: f64,
    method: Method,
    start: Start,
) -> Vec<f64> {
    let l0 = start_probability(&history[0], barrier, b, method, start);
    let mut out = Vec::with_capacity(history.len());
    let mut integral = 0.0;
    let mut h_prev = hazard_unchecked(&history[0], barrier, b, method);
    out.push(l0);
    for w in history.windows(2) {
        let h = hazard_unchecked(&w[1], barrier, b, method);
        integral += 0.5 * (h_prev + h) * (w[1].t - w[0].t);
        h_prev = h;
        out.push(l0 * (-integral).exp());
    }
    out
}

/// `L₀ exp(−∫h)` at the end of the history (validated history assumed).
pub(crate) fn final_survival(
    history: &[ResponsePoint],
    barrier: Barrier,
    b: f64,
    method: Method,
    start: Start,
) -> f64 {
    let l0 = start_probability(&history[0], barrier, b, method, start);
    let mut integral = 0.0;
    let mut h_prev = hazard_unchecked(&history[0], barrier, b, method);
    for w in history.windows(2) {
        let h = hazard_unchecked(&w[1], barrier, b, method);
        integral += 0.5 * (h_prev + h) * (w[1].t - w[0].t);
        h_prev = h;
    }
    l0 * (-integral).exp()
}
