//! Special functions the response statistics need: the standard normal density and
//! distribution function (through `erf`/`erfc`) and the gamma function.

use std::f64::consts::PI;

/// Standard normal density `φ(x)`.
pub(crate) fn norm_pdf(x: f64) -> f64 {
    (-0.5 * x * x).exp() / (2.0 * PI).sqrt()
}

/// Standard normal distribution function `Φ(x)`, accurate in both tails.
pub(crate) fn norm_cdf(x: f64) -> f64 {
    if x == f64::INFINITY {
        1.0
    } else if x == f64::NEG_INFINITY {
        0.0
    } else {
        0.5 * erfc(-x / std::f64::consts::SQRT_2)
    }
}

/// `φ(x)` and `Φ(x)` sharing one exponential `e^{−x²/2}` (the density's is the one the
/// series and the continued fraction of `erfc(−x/√2)` need): the values of [`norm_pdf`] and
/// [`norm_cdf`] to within an ulp or two of the exponent's argument.
pub(crate) fn norm_pdf_cdf(x: f64) -> (f64, f64) {
    let e = (-0.5 * x * x).exp();
    let pdf = e / (2.0 * PI).sqrt();
    let cdf = if x.is_infinite() {
        if x > 0.0 { 1.0 } else { 0.0 }
    } else {
        0.5 * erfc_with(-x / std::f64::consts::SQRT_2, e)
    };
    (pdf, cdf)
}

/// The Maclaurin coefficients `c_m = (−1)^m/(2^m m! (2m + 1)(2m + 2))`, `m = 0 … 7`, of
/// `√(2π) g(η) = 1 + √(2π) η/2 + Σ c_m η^{2m+2}` (`g = φ + ηΦ`, from `g'' = φ`).
pub(crate) const CROSSING_SERIES: [f64; 8] = [
    0.5,
    -1.0 / 24.0,
    1.0 / 240.0,
    -1.0 / 2688.0,
    1.0 / 34560.0,
    -1.0 / 506880.0,
    1.0 / 8386560.0,
    -1.0 / 154828800.0,
];

/// `g(η) = φ(η) + η Φ(η)`, the factor of the crossing rate `ν⁺ = φ(u)/σ_x · s g(μ/s)`
/// (`s φ(η) + μ Φ(η) = s g(η)` for `η = μ/s`). For `|η| ≤ 1/4` by its Maclaurin series:
/// `g'' = φ`, so `g = η/2 + φ(0) Σ_k c_k η^{2k}` with `c₀ = 1`,
/// `c_k = (−1)^{k−1} (2k−3)!!/(2k)!`, alternating and decreasing there, truncated after
/// `η^{16}` (the first omitted term is below `5·10⁻²¹` of `φ(0)`); beyond, from
/// [`norm_pdf_cdf`]. A nearly stationary output has `ρ ≈ 0`, so `η = ρ u/√(1 − ρ²)` is
/// small at every level: no exponential, no `erfc`.
pub(crate) fn crossing_factor(eta: f64) -> f64 {
    const C: [f64; 8] = CROSSING_SERIES;
    if eta.abs() <= 0.25 {
        let e2 = eta * eta;
        let mut sum = 0.0;
        for &c in C.iter().rev() {
            sum = sum * e2 + c;
        }
        0.5 * eta + (1.0 + sum * e2) / (2.0 * PI).sqrt()
    } else {
        let (pdf, cdf) = norm_pdf_cdf(eta);
        pdf + eta * cdf
    }
}

/// `1/(2n + 1)` for `n = 1, 2, …`.
const INV_ODD: [f64; 96] = {
    let mut a = [0.0; 96];
    let mut i = 0;
    while i < 96 {
        a[i] = 1.0 / (2 * i + 3) as f64;
        i += 1;
    }
    a
};

/// Complementary error function: the positive-term Maclaurin series of `erf` below 2.5,
/// Lentz's continued fraction above (relative error near 1e-15 in both ranges).
pub(crate) fn erfc(x: f64) -> f64 {
    erfc_with(x, (-x * x).exp())
}

/// [`erfc`] with `e^{−x²}` given.
fn erfc_with(x: f64, exp_minus_x2: f64) -> f64 {
    if x < 0.0 {
        return 2.0 - erfc_with(-x, exp_minus_x2);
    }
    if x < 2.5 {
        // erf(x) = 2/√π e^{-x²} Σ 2ⁿ x^{2n+1} / (1·3···(2n+1)); every term positive.
        let x2 = x * x;
        let mut term = x;
        let mut sum = x;
        // term_n = term_{n−1} 2x²/(2n + 1), with the reciprocals from a table (no division in
        // the loop: 25–60 terms for 1 ≤ x < 2.5).
        let two_x2 = 2.0 * x2;
        let mut n = 0;
        while term > 1e-17 * sum {
            n += 1;
            let inv = match INV_ODD.get(n - 1) {
                Some(&v) => v,
                None => 1.0 / (2 * n + 1) as f64,
            };
            term *= two_x2 * inv;
            sum += term;
        }
        1.0 - 2.0 / PI.sqrt() * exp_minus_x2 * sum
    } else {
        // erfc(x) = e^{-x²}/√π · 1/(x + (1/2)/(x + 1/(x + (3/2)/(x + …)))), modified Lentz.
        let tiny = 1e-300;
        let mut f = x;
        let mut c = x;
        let mut d = 0.0;
        for j in 1..500 {
            let a = j as f64 / 2.0;
            d = x + a * d;
            d = if d.abs() < tiny { tiny } else { d };
            c = x + a / c;
            c = if c.abs() < tiny { tiny } else { c };
            d = 1.0 / d;
            let delta = c * d;
            f *= delta;
            if (delta - 1.0).abs() < 1e-16 {
                break;
            }
        }
        exp_minus_x2 / PI.sqrt() / f
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::special::gamma;

    #[test]
    fn reference_values() {
        // erfc and Γ values from the standard tables (Abramowitz & Stegun).
        assert!((erfc(0.5) - 0.479_500_122_186_953_5).abs() < 1e-15);
        assert!((erfc(3.0) / 2.209_049_699_858_544e-5 - 1.0).abs() < 1e-13);
        assert!((erfc(2.4) / 6.885_138_966_450_786e-4 - 1.0).abs() < 1e-12);
        assert!((erfc(2.6) / 2.360_344_165_293_492_5e-4 - 1.0).abs() < 1e-12);
        assert!((norm_cdf(-1.0) - 0.158_655_253_931_457_05).abs() < 1e-15);
        assert!((gamma(2.5) - 1.329_340_388_179_137).abs() < 1e-14);
        assert!((gamma(4.0) - 6.0).abs() < 1e-13);
        assert!((gamma(0.3) - 2.991_568_987_687_591).abs() < 1e-13);
    }

    /// The shared exponential changes `φ` by at most a few ulps relative and `Φ` by at most
    /// `10⁻¹⁵` absolute (the series of `erfc` below 2.5 subtracts, so an ulp of the
    /// exponential is up to ~10⁻¹² relative of a small `Φ` there, in either version) or
    /// `10⁻¹³` relative, in both tails and across the switch of `erfc` at 2.5.
    #[test]
    fn shared_exponential_matches() {
        for i in -1200..=1200 {
            let x = i as f64 * 0.01 + 0.003;
            let (p, c) = norm_pdf_cdf(x);
            let (p0, c0) = (norm_pdf(x), norm_cdf(x));
            // An ulp of exp's argument x²/2 ≤ 72: 72ε relative at most.
            assert!((p - p0).abs() <= 1e-13 * p0, "pdf {x}: {p} {p0}");
            assert!(
                (c - c0).abs() <= 1e-15 || (c - c0).abs() <= 1e-13 * c0,
                "cdf {x}: {c} {c0}"
            );
        }
        assert_eq!(norm_pdf_cdf(f64::INFINITY), (0.0, 1.0));
        assert_eq!(norm_pdf_cdf(f64::NEG_INFINITY), (0.0, 0.0));
    }

    /// The series of `φ(η) + ηΦ(η)` against the closed form, on both sides of its switch at
    /// `|η| = 1/4`, and check values (`φ(0)` at 0; `g(1) = φ(1) + Φ(1)` from the tables).
    #[test]
    fn crossing_factor_series() {
        for i in -400..=400 {
            let eta = i as f64 * 1e-3;
            let g = crossing_factor(eta);
            let g0 = norm_pdf(eta) + eta * norm_cdf(eta);
            assert!((g - g0).abs() <= 4e-16 * g0, "{eta}: {g} {g0}");
        }
        assert!((crossing_factor(0.0) - 0.398_942_280_401_432_7).abs() < 1e-17);
        let g1 = 0.241_970_724_519_143_37 + 0.841_344_746_068_542_9;
        assert!((crossing_factor(1.0) - g1).abs() < 4e-16);
    }
}
