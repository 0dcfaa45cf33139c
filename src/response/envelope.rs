//! The non-stationary first spectral moment `λ₁(t)` of a system started from rest, through the
//! pre-envelope covariance (Di Paola & Petrucci 1990), on a uniform grid.

use super::moments::{OutputRows, variance};
use super::pre_envelope::{EnvelopeStart, PreEnvelope};
use crate::covariance::{CovarianceSolver, Exponential};
use crate::error::{Error, Result};
use crate::{LinearSystem, check};
use faer::Mat;

/// Non-stationary moments of an output at one time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EnvelopeMoments {
    /// Time.
    pub t: f64,
    /// `λ₀(t) = σ_x²`.
    pub l0: f64,
    /// `λ₁(t) = c C(t) d₁ᵀ`, `C` the pre-envelope covariance.
    pub l1: f64,
    /// `λ₂(t) = σ_ẋ²`.
    pub l2: f64,
}

/// How far `λ₁²/(λ₀λ₂)` may exceed 1 in [`EnvelopeMoments::q`] before it is an error.
///
/// For true moments `|λ₁| ≤ √(λ₀λ₂)` holds exactly (Cauchy–Schwarz for `x` and the Hilbert
/// transform of `ẋ`). [`envelope_moments`] computes `λ₀, λ₂` and `λ₁` by two propagations of
/// the same system from the same start with the same step; their relative errors (measured
/// in `tests/suite/response_envelope.rs`: at most 7·10⁻⁷ for a time-varying oscillator at
/// `h = 0.01`, second order in `h`) enter the ratio about twice, so `10⁻⁵` covers them with
/// a margin while a ratio from unrelated moments (another system, start or scaling) is far
/// beyond it. Within the allowance `q = 0`.
pub const ENVELOPE_RATIO_ALLOWANCE: f64 = 1e-5;

impl EnvelopeMoments {
    /// Bandwidth `q(t) = √(1 − λ₁²/(λ₀λ₂))` (0 while `λ₀λ₂ = 0`, and 0 for a ratio above 1
    /// within [`ENVELOPE_RATIO_ALLOWANCE`]).
    ///
    /// # Errors
    /// [`Error::InconsistentCovariance`] if `λ₁²/(λ₀λ₂)` exceeds 1 by more than the
    /// allowance or is NaN: the moments do not belong to one process (not all from
    /// [`envelope_moments`] of one system), so no `q` can be given.
    pub fn q(&self) -> Result<f64> {
        bandwidth(
            self.l0,
            self.l1,
            self.l2,
            ENVELOPE_RATIO_ALLOWANCE,
            Site {
                what: "EnvelopeMoments (λ₀, λ₁, λ₂)",
                output: 0,
                t: self.t,
                hint: "take λ₀, λ₂ from the covariance and λ₁ from the pre-envelope covariance of the same system from the same start (envelope_moments does), or use the quasi-stationary q of spectral_moments",
            },
        )
    }
}

/// Where a bandwidth is computed, for the error message.
pub(crate) struct Site {
    pub(crate) what: &'static str,
    pub(crate) output: usize,
    pub(crate) t: f64,
    pub(crate) hint: &'static str,
}

/// `q = √(1 − λ₁²/(λ₀λ₂))`: 0 while `λ₀λ₂ = 0`; a ratio above `1 + allowance` (or NaN) is
/// [`Error::InconsistentCovariance`], one within it gives `q = 0`. The ratio is formed as
/// `a²`, `a = (λ₁/√λ₀)/√λ₂` (no product of moments, which would over- or underflow: any
/// finite positive `λ₀, λ₂`).
pub(crate) fn bandwidth(l0: f64, l1: f64, l2: f64, allowance: f64, site: Site) -> Result<f64> {
    if l0 > 0.0 && l2 > 0.0 && l0.is_finite() && l2.is_finite() {
        let a = l1 / l0.sqrt() / l2.sqrt();
        let ratio = a * a;
        if ratio <= 1.0 + allowance {
            return Ok((1.0 - ratio).max(0.0).sqrt());
        }
        return Err(Error::InconsistentCovariance {
            what: site.what,
            output: site.output,
            t: site.t,
            quantity: "λ₁²/(λ₀λ₂) (Cauchy–Schwarz requires ≤ 1)",
            ratio,
            allowance,
            hint: site.hint,
        });
    }
    let zero = |x: f64, other: f64| x == 0.0 && other.is_finite();
    if (zero(l0, l2) || zero(l2, l0)) && l1.is_finite() {
        return Ok(0.0);
    }
    Err(Error::InconsistentCovariance {
        what: site.what,
        output: site.output,
        t: site.t,
        quantity: "λ₀λ₂ (must be finite and ≥ 0)",
        ratio: l0 * l2,
        allowance,
        hint: site.hint,
    })
}

/// `λ₀(t), λ₁(t), λ₂(t)` of the constant output row `c` of `system` (time-invariant or not)
/// started from rest, at `t = 0, h, …, steps·h`: `λ₀ = c K cᵀ`, `λ₂ = d₁ K d₁ᵀ` from the
/// covariance (exponential stepper) and `λ₁ = c C d₁ᵀ` from the pre-envelope covariance `C`
/// of [`PreEnvelope`] (step `h`, horizon `steps·h`), `d₁ = c A(t)`:
///
/// $$ \dot C = A C + C A^\mathsf T + D(t), \qquad
///    D(t) = \frac{1}{\pi} \int_0^t \frac{\Phi(t,s)B(s)WB(t)^\mathsf T
///    \- B(t)WB(s)^\mathsf T\Phi(t,s)^\mathsf T}{t - s}\\, ds. $$
///
/// For a time-invariant system `λ₁` tends to the stationary value of
/// [`spectral_moments`](super::spectral_moments).
///
/// # Errors
/// [`Error::NoDerivative`] if `c B ≠ 0`, [`Error::NonPositive`] for a bad step or zero
/// steps, [`Error::OutOfRange`] for more than 10⁹ steps, [`Error::InvalidVariance`] for a `λ₀` or `λ₂` that is NaN, infinite or negative
/// beyond round-off (`8nε |c| |K| |c|ᵀ`; within it the value is 0; output index 0 names the
/// row `c`), [`Error::DimensionMismatch`] for a row of the wrong length, and the errors of the
/// steppers and of the system's evaluation.
pub fn envelope_moments<S: LinearSystem + ?Sized>(
    system: &S,
    c: &[f64],
    h: f64,
    steps: usize,
) -> Result<Vec<EnvelopeMoments>> {
    check::positive("time step h", h)?;
    check::positive("number of steps", steps as f64)?;
    check::count("number of steps", steps)?;
    let n = system.state_dim();
    if c.len() != n {
        return Err(Error::DimensionMismatch {
            what: "output row c",
            expected: (1, n),
            found: (1, c.len()),
        });
    }
    let invariant = system.is_time_invariant();
    let mut rows = OutputRows::constant(system, c, 0.0)?;
    rows.d1.clone()?;
    let mut env = PreEnvelope::new(system, 0.0, h * steps as f64, h, EnvelopeStart::Rest)?;
    let mut cov = Exponential::new(system)?;
    let mut k = Mat::<f64>::zeros(n, n);
    // Reserved up to a bound: the run may stop early with an error.
    let mut out = Vec::with_capacity(steps.min(1 << 16) + 1);
    out.push(EnvelopeMoments {
        t: 0.0,
        l0: 0.0,
        l1: 0.0,
        l2: 0.0,
    });
    for s in 1..=steps {
        let (t0, t) = ((s - 1) as f64 * h, s as f64 * h);
        cov.step(system, t0, t - t0, k.as_mut())?;
        env.advance(system, t)?;
        if !invariant {
            rows = OutputRows::constant(system, c, t)?;
        }
        let d1 = rows.d1.as_ref().map_err(Clone::clone)?;
        out.push(EnvelopeMoments {
            t,
            l0: variance(c, k.as_ref(), 0, t)?,
            l1: env.lambda1(c, d1)?,
            l2: variance(d1, k.as_ref(), 0, t)?,
        });
    }
    Ok(out)
}
