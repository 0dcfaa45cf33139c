//! The distribution of the largest `|x|` over a run, its mean and standard deviation, and the
//! classical stationary peak factors.

use super::crossing::CrossingMoments;
use super::first_passage::{
    Barrier, Method, ResponsePoint, Start, final_survival, validate_history,
};
use super::hazard_levels::{HazardLevels, HistoryPoints, tails};
use super::hazard_passes::point_hazards;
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

/// The relative accuracy of [`max_abs_stats`]' mean and standard deviation: the adaptive
/// rule refines until its error estimate is below a tenth of this, and it is tested
/// against a dense composite rule of 8192 levels (`tests/suite/response.rs`,
/// `extremes_quadrature_against_the_dense_rule`: stationary runs of 10 to 10⁴ zero
/// crossings, a history from rest, one with a mean, both starts and methods). A negative
/// variance `E[max²] − E[max]²` within this tolerance of `E[max²]` is round-off and clamped
/// to 0; a more negative one is an error.
pub const EXTREMES_QUADRATURE_TOLERANCE: f64 = 1e-7;

/// Gauss–Kronrod 15-point nodes on [0, 1] (symmetric about 0), their Kronrod weights, and
/// the weights of the embedded 7-point Gauss rule at the odd-indexed nodes.
const GK15_X: [f64; 8] = [
    0.991_455_371_120_812_6,
    0.949_107_912_342_758_5,
    0.864_864_423_359_769_1,
    0.741_531_185_599_394_4,
    0.586_087_235_467_691_1,
    0.405_845_151_377_397_2,
    0.207_784_955_007_898_5,
    0.0,
];
const GK15_W: [f64; 8] = [
    0.022_935_322_010_529_22,
    0.063_092_092_629_978_55,
    0.104_790_010_322_250_2,
    0.140_653_259_715_525_9,
    0.169_004_726_639_267_9,
    0.190_350_578_064_785_4,
    0.204_432_940_075_298_9,
    0.209_482_141_084_727_8,
];
const G7_W: [f64; 4] = [
    0.129_484_966_168_869_7,
    0.279_705_391_489_276_7,
    0.381_830_050_505_118_9,
    0.417_959_183_673_469_4,
];

/// Initial panels of the adaptive rule over `[0, U]`, and the deepest bisection.
const GK_START_PANELS: usize = 8;
const GK_MAX_DEPTH: u32 = 14;

/// Mean and standard deviation of `max |x|` over the history:
/// `E[max] = ∫₀^∞ [1 − F(b)] db`, `E[max²] = ∫₀^∞ 2b [1 − F(b)] db` up to the level `U`
/// where `1 − F < 10⁻¹⁴`, by adaptive Gauss–Kronrod quadrature (15 levels a panel, eight
/// initial panels, a panel bisected while its Kronrod–Gauss difference exceeds its share of
/// a tenth of [`EXTREMES_QUADRATURE_TOLERANCE`]). The quadrature's levels do not each cost a
/// pass over the history: `1 − F(b) = 1 − L₀(b) e^{−H(b)}` is taken from a piecewise
/// Chebyshev interpolant of `log H(b)` in `b` built from exact passes at 16 levels a panel,
/// panels (starting graded toward `b = 0`) bisected until the estimated interpolation error
/// of `1 − F` is below `10⁻⁹` (see `response/hazard_levels.rs`; a panel the estimate never
/// accepts is evaluated exactly). The few points of a build-up whose `σ_x` is below a quarter
/// of the largest (crossing rates `∝ 1/t`, features of `H` narrower than any panel near
/// `b = 0`) are not interpolated: their hazards are added exactly at every level. Each exact
/// pass serves both methods, with the level-independent parts of the hazard computed once
/// per point, and it stops once both integrated hazards exceed 40 (`1 − F` is then 1 to
/// double precision). A stationary history or one that builds up from rest needs about
/// 64–100 passes, one whose mean sweeps through the levels about 180, against about 500
/// levels of the quadrature.
///
/// # Errors
/// The history errors of [`first_passage`](super::first_passage);
/// [`Error::IllConditioned`] if `E[max²] − E[max]²` is negative beyond
/// [`EXTREMES_QUADRATURE_TOLERANCE`] relative to `E[max²]` (within it the standard deviation
/// is 0).
pub fn max_abs_stats(
    history: &[ResponsePoint],
    method: Method,
    start: Start,
) -> Result<ExtremeStats> {
    let [p, v] = max_abs_stats_both(history, start)?;
    Ok(match method {
        Method::Poisson => p,
        Method::Vanmarcke => v,
    })
}

/// [`max_abs_stats`] for `[Poisson, Vanmarcke]` at the cost of one.
pub(crate) fn max_abs_stats_both(
    history: &[ResponsePoint],
    start: Start,
) -> Result<[ExtremeStats; 2]> {
    stats_with(history, start, None)
}

/// The same integrals by the dense composite eight-point Gauss–Legendre rule of `panels`
/// panels over `[0, U]` (the reference of the tests; 256 panels was the rule before the
/// adaptive one), `[Poisson, Vanmarcke]`.
///
/// # Errors
/// As [`max_abs_stats`].
#[doc(hidden)]
pub fn max_abs_stats_panels(
    history: &[ResponsePoint],
    start: Start,
    panels: usize,
) -> Result<[ExtremeStats; 2]> {
    stats_with(history, start, Some(panels.max(1)))
}

/// `x · 2ᵉ`, exact where the result and `x · 2^{⌊e/2⌋}` are normal numbers (the factors are
/// exact powers of two for any `|e| ≤ 2148`).
fn times_pow2(x: f64, e: i32) -> f64 {
    let h = e / 2;
    x * 2f64.powi(h) * 2f64.powi(e - h)
}

/// The history in units of `2ᵉ` (means, mean rates and standard deviations times `2⁻ᵉ`;
/// times and correlations unchanged): the same process measured in other units, exactly.
fn rescaled(history: &[ResponsePoint], e: i32) -> Vec<ResponsePoint> {
    history
        .iter()
        .map(|p| {
            let m = &p.moments;
            ResponsePoint {
                moments: CrossingMoments {
                    mean: times_pow2(m.mean, -e),
                    mean_rate: times_pow2(m.mean_rate, -e),
                    sigma_x: times_pow2(m.sigma_x, -e),
                    sigma_dx: times_pow2(m.sigma_dx, -e),
                    rho: m.rho,
                },
                ..*p
            }
        })
        .collect()
}

/// [`stats_at_unit_scale`] in units of the power of two `2ᵉ` nearest below the largest
/// `|m| + σ_x` of the history (so that `E[max²]` and the levels neither overflow nor
/// underflow), the mean and standard deviation multiplied back by `2ᵉ`: exact scalings, so a
/// history already of order one gives the same bits as without them.
fn stats_with(
    history: &[ResponsePoint],
    start: Start,
    panels: Option<usize>,
) -> Result<[ExtremeStats; 2]> {
    validate_history(history)?;
    let scale = history
        .iter()
        .map(|p| p.moments.mean.abs() + p.moments.sigma_x)
        .fold(0.0f64, f64::max);
    if scale == 0.0 {
        let zero = ExtremeStats {
            mean: 0.0,
            std: 0.0,
        };
        return Ok([zero; 2]);
    }
    // |m| + σ_x may overflow to ∞ (each is finite): its half does not.
    let e = if scale.is_finite() {
        scale.log2().floor() as i32
    } else {
        1023
    };
    if e == 0 {
        return stats_at_unit_scale(history, start, panels);
    }
    let mut out = stats_at_unit_scale(&rescaled(history, e), start, panels)?;
    for s in &mut out {
        s.mean = times_pow2(s.mean, e);
        s.std = times_pow2(s.std, e);
        if !s.mean.is_finite() {
            return Err(Error::OutOfRange {
                what: "mean of the largest |x| (beyond the largest double: express the output in larger units)",
                value: s.mean,
                min: 0.0,
                max: f64::MAX,
            });
        }
    }
    Ok(out)
}

/// [`max_abs_stats`] (both methods) of a history whose largest `|m| + σ_x` is of order one.
fn stats_at_unit_scale(
    history: &[ResponsePoint],
    start: Start,
    panels: Option<usize>,
) -> Result<[ExtremeStats; 2]> {
    let scale = history
        .iter()
        .map(|p| p.moments.mean.abs() + p.moments.sigma_x)
        .fold(0.0f64, f64::max);
    let zero = ExtremeStats {
        mean: 0.0,
        std: 0.0,
    };
    if scale == 0.0 {
        return Ok([zero; 2]);
    }
    let points = point_hazards(history);
    let set = HistoryPoints::new(&points);
    let first = &history[0];
    let tail = |b: f64| tails(&set, first, b, start);
    let mut upper = 4.0 * scale;
    loop {
        let t = tail(upper);
        if t[0] <= 1e-14 && t[1] <= 1e-14 {
            break;
        }
        upper *= 1.5;
        if upper > 1e3 * scale {
            break;
        }
    }
    // [∫T, ∫2bT] per method.
    let (m1, m2) = match panels {
        Some(panels) => dense(&tail, upper, panels),
        None => {
            // Vanmarcke's hazard is infinite below the largest |m| (r ≤ 0 there).
            let split = history
                .iter()
                .filter(|p| p.moments.sigma_x > 0.0)
                .map(|p| p.moments.mean.abs())
                .fold(0.0f64, f64::max);
            let levels = HazardLevels::new(&set, first, start, upper, split);
            adaptive(&|b: f64| levels.tails(b), upper)
        }
    };
    let mut out = [zero; 2];
    for i in 0..2 {
        let var = m2[i] - m1[i] * m1[i];
        let allowance = EXTREMES_QUADRATURE_TOLERANCE * m2[i];
        if var < -allowance || !var.is_finite() {
            return Err(Error::IllConditioned {
                what: "the variance E[max²] − E[max]² of the largest |x|",
                condition: m2[i] / var.abs(),
                hint: "the distribution of the largest value is narrower than the quadrature resolves (a nearly deterministic output: its σ_x is tiny against its mean); take the extremes of the mean-free output, or report the mean alone",
            });
        }
        out[i] = ExtremeStats {
            mean: m1[i],
            std: var.max(0.0).sqrt(),
        };
    }
    Ok(out)
}

type Moments2 = ([f64; 2], [f64; 2]);

fn dense(tail: &impl Fn(f64) -> [f64; 2], upper: f64, panels: usize) -> Moments2 {
    let w = upper / panels as f64;
    let (mut m1, mut m2) = ([0.0; 2], [0.0; 2]);
    for p in 0..panels {
        let mid = (p as f64 + 0.5) * w;
        for &(x, wt) in &GL8 {
            for b in [mid - 0.5 * w * x, mid + 0.5 * w * x] {
                let t = tail(b);
                for i in 0..2 {
                    let g = t[i] * wt * 0.5 * w;
                    m1[i] += g;
                    m2[i] += 2.0 * b * g;
                }
            }
        }
    }
    (m1, m2)
}

/// Kronrod and Gauss estimates of `[∫T, ∫2bT]` for both methods over `[a, b]`.
fn gk15(tail: &impl Fn(f64) -> [f64; 2], a: f64, b: f64) -> ([f64; 4], [f64; 4]) {
    let (mid, half) = (0.5 * (a + b), 0.5 * (b - a));
    let (mut k, mut g) = ([0.0; 4], [0.0; 4]);
    for (j, (&x, &wk)) in GK15_X.iter().zip(&GK15_W).enumerate() {
        let levels: &[f64] = if x == 0.0 {
            &[mid]
        } else {
            &[mid - half * x, mid + half * x]
        };
        for &lv in levels {
            let t = tail(lv);
            let f = [t[0], t[1], 2.0 * lv * t[0], 2.0 * lv * t[1]];
            for i in 0..4 {
                k[i] += wk * f[i] * half;
                if j % 2 == 1 {
                    g[i] += G7_W[j / 2] * f[i] * half;
                }
            }
        }
    }
    (k, g)
}

fn adaptive(tail: &impl Fn(f64) -> [f64; 2], upper: f64) -> Moments2 {
    // Absolute targets over [0, U]: ∫T ≤ U, ∫2bT ≤ U².
    let eps = 0.1 * EXTREMES_QUADRATURE_TOLERANCE;
    let goal = [
        eps * upper,
        eps * upper,
        eps * upper * upper,
        eps * upper * upper,
    ];
    let mut sum = [0.0; 4];
    let w0 = upper / GK_START_PANELS as f64;
    let mut todo: Vec<(f64, f64, u32)> = (0..GK_START_PANELS)
        .rev()
        .map(|p| (p as f64 * w0, (p + 1) as f64 * w0, 0))
        .collect();
    while let Some((a, b, depth)) = todo.pop() {
        let (k, g) = gk15(tail, a, b);
        let share = (b - a) / upper;
        let fine = (0..4).all(|i| (k[i] - g[i]).abs() <= goal[i] * share);
        if fine || depth >= GK_MAX_DEPTH {
            for i in 0..4 {
                sum[i] += k[i];
            }
        } else {
            let m = 0.5 * (a + b);
            todo.push((m, b, depth + 1));
            todo.push((a, m, depth + 1));
        }
    }
    ([sum[0], sum[1]], [sum[2], sum[3]])
}

/// Euler's constant γ.
const EULER_GAMMA: f64 = 0.577_215_664_901_532_9;

fn crossings(m: &SpectralMoments, duration: f64, what: &'static str) -> Result<f64> {
    check::positive("duration T", duration)?;
    let nt = 2.0 * m.zero_upcrossing_rate() * duration;
    if !nt.is_finite() {
        return Err(Error::NonFinite {
            what: "expected zero crossings νT (the rate times the duration overflows)",
            row: 0,
            col: 0,
            value: nt,
        });
    }
    if nt <= 1.0 {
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
/// [`Error::NonPositive`] for a bad duration, [`Error::OutOfRange`] if `νT ≤ 1`,
/// [`Error::NonFinite`] if `νT` overflows.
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
/// [`Error::NonPositive`] for a bad duration, [`Error::OutOfRange`] if `ν_eT ≤ 1`,
/// [`Error::NonFinite`] if `νT` overflows.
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
