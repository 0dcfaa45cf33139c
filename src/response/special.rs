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

/// `φ(x)` and `Φ(x)` sharing one exponential `e^{−x²/2}` (the density's is the factor
/// `e^{−y²}` of `erfc(y) = e^{−y²} erfcx(y)`, `y = −x/√2`): the values of [`norm_pdf`] and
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

/// Complementary error function, `erfc(x) = e^{−x²} erfcx(x)` with the scaled function
/// from [`erfcx_nonnegative`] (`erfc(x) = 2 − erfc(−x)` below zero); relative error a few
/// ulps (tested against 40-digit values).
pub(crate) fn erfc(x: f64) -> f64 {
    erfc_with(x, (-x * x).exp())
}

/// [`erfc`] with `e^{−x²}` given.
fn erfc_with(x: f64, exp_minus_x2: f64) -> f64 {
    if x < 0.0 {
        2.0 - exp_minus_x2 * erfcx_nonnegative(-x)
    } else {
        exp_minus_x2 * erfcx_nonnegative(x)
    }
}

/// `erfcx(x) = e^{x²} erfc(x)` for `x ≥ 0` (and `+∞`): on `[i/2, (i + 1)/2)`, `i < 8`, a
/// 15-term Chebyshev series in `s = 4(x − i/2) − 1`; from `x = 4`, `x erfcx(x)` as one in
/// `s = 32/x² − 1` (smooth in `1/x²` down to its limit `1/√π` at infinity). The coefficients
/// interpolate the function at 40 Chebyshev points to 40 digits and those left off are below
/// `10⁻¹⁷` of it (`benches/reference/erfcx_coefficients.py`); Clenshaw's recurrence adds a
/// few ulps. No division but the one by `x` beyond 4: a pass over a history calls it for
/// every point with a mean or a large `|η|`.
fn erfcx_nonnegative(x: f64) -> f64 {
    if x < 4.0 {
        // `x` is not NaN here (NaN compares false): the index is 0..=7.
        let i = ((2.0 * x) as usize).min(7);
        clenshaw15(&ERFCX_PIECES[i], 4.0 * x - 2.0 * i as f64 - 1.0)
    } else if x.is_finite() {
        clenshaw15(&ERFCX_TAIL, 32.0 / (x * x) - 1.0) / x
    } else if x.is_nan() {
        f64::NAN
    } else {
        0.0
    }
}

/// `Σ_j a_j T_j(s)` by Clenshaw's recurrence.
#[inline]
fn clenshaw15(a: &[f64; 15], s: f64) -> f64 {
    let (mut b1, mut b2) = (0.0, 0.0);
    let two_s = 2.0 * s;
    for &aj in a[1..].iter().rev() {
        let b0 = two_s * b1 - b2 + aj;
        b2 = b1;
        b1 = b0;
    }
    s * b1 - b2 + a[0]
}

/// Chebyshev coefficients of `erfcx` on `[i/2, (i + 1)/2)`, `i = 0 … 7`.
#[rustfmt::skip]
#[allow(clippy::excessive_precision)] // 17 digits: the nearest double to each 40-digit value
const ERFCX_PIECES: [[f64; 15]; 8] = [
    [7.8897420432983188e-1, -1.9054959076559183e-1, 1.8748766414046566e-2, -1.5967385395194618e-3, 1.2165370853879293e-4, -8.4655607079541557e-6, 5.4576345805536026e-7, -3.2936085321716833e-8, 1.87534689888528e-9, -1.0137357663517626e-10, 5.2284505652553844e-12, -2.5835414602093492e-13, 1.227302524636248e-14, -5.6215578912286297e-16, 2.4890188568030208e-17],
    [5.1425403004481406e-1, -9.3534361576316469e-2, 7.3495435679659607e-3, -5.1702876831709545e-4, 3.3274891810398319e-5, -1.9877609419315704e-6, 1.1137198399251981e-7, -5.8986496093891293e-9, 2.9712990142852805e-10, -1.4304881857762571e-11, 6.6086162842655768e-13, -2.9395552899978546e-14, 1.2625028540389157e-15, -5.2483535009959204e-17, 2.1162858025358237e-18],
    [3.7119279434207158e-1, -5.2799551940465686e-2, 3.3807623615918897e-3, -1.9896338415156292e-4, 1.0911979120987142e-5, -5.6323720661959361e-7, 2.7564656102315983e-8, -1.2864435796900214e-9, 5.7518943436920402e-11, -2.473180238194912e-12, 1.0258794609509988e-13, -4.1161816337273053e-15, 1.6012087659273513e-16, -6.0509378290474905e-18, 2.2252450701543162e-19],
    [2.8672723893640484e-1, -3.3006801084811476e-2, 1.759147788684076e-3, -8.7881957186246638e-5, 4.1516102756111997e-6, -1.8669721329085599e-7, 8.0337844615388626e-9, -3.321836144278999e-10, 1.3243525744778221e-11, -5.1055788923347435e-13, 1.9079334307984005e-14, -6.9258207597226783e-16, 2.4466018310021199e-17, -8.4243580029741978e-19, 2.8314528279063073e-20],
    [2.3209235631383532e-1, -2.2251257622195112e-2, 1.0068780404189429e-3, -4.3327905521453392e-5, 1.783140732436e-6, -7.0497778462409332e-8, 2.687293297212188e-9, -9.9062969718492746e-11, 3.5405028248059042e-12, -1.2294649407955318e-13, 4.1560224390309088e-15, -1.3698097771178357e-16, 4.4084828683227656e-18, -1.3871407881015811e-19, 4.2722014453070194e-21],
    [1.9428208127450812e-1, -1.5879247883337609e-2, 6.2082966168782894e-4, -2.3328859409806276e-5, 8.4567458351331166e-7, -2.9663701263111686e-8, 1.0094101754255728e-9, -3.3394274912569375e-11, 1.0760912211208994e-12, -3.3830198203698856e-14, 1.0391025776861439e-15, -3.1221953414400624e-17, 9.1875507528542772e-19, -2.6504390948969152e-20, 7.5026060327029983e-22],
    [1.6674094078984744e-1, -1.1840246176534596e-2, 4.0602706605389184e-4, -1.3487936862426612e-5, 4.3512076938565678e-7, -1.366034448088095e-8, 4.1810593877867704e-10, -1.249586682885637e-11, 3.6517479634204643e-13, -1.0447676413633131e-14, 2.929516020050166e-16, -8.0584889510451535e-18, 2.1765870687733285e-19, -5.7771136163793645e-21, 1.5079097266156889e-22],
    [1.4586789942996811e-1, -9.13882677497607e-3, 2.7841748283800254e-4, -8.2654268960625527e-6, 2.395159038287142e-7, -6.7849288502505445e-9, 1.8813155805500704e-10, -5.1119026897157314e-12, 1.3625532798777336e-13, -3.565943642783521e-15, 9.1707948617290467e-17, -2.3194193951852585e-18, 5.7728590344033297e-20, -1.4148699169639509e-21, 3.4167132845292847e-23],
];
/// Chebyshev coefficients of `x erfcx(x)` in `s = 32/x² − 1`, `x ≥ 4`.
#[rustfmt::skip]
#[allow(clippy::excessive_precision)] // 17 digits: the nearest double to each 40-digit value
const ERFCX_TAIL: [f64; 15] = [5.5592569342517597e-1, -8.090332092115713e-3, 1.6776836928685167e-4, -5.531041633808364e-6, 2.4436936404634719e-7, -1.3327004395823597e-8, 8.5502748917201479e-10, -6.2540076013495206e-11, 5.1017351668693379e-12, -4.5669484777033402e-13, 4.4310635988433544e-14, -4.6146100764621053e-15, 5.1180308718668582e-16, -6.0064595094112053e-17, 7.4191438631428901e-18];

#[cfg(test)]
mod tests {
    use super::*;
    use crate::special::gamma;

    /// `erfc` against 40-digit values (mpmath, `benches/reference/erfcx_coefficients.py`)
    /// across every piece of `erfcx` and both sides of zero, to a few ulps beyond the
    /// function's own conditioning.
    #[test]
    #[allow(clippy::excessive_precision)] // 17 digits: the nearest double to each value
    fn erfc_against_forty_digit_values() {
        let table: [(f64, f64); 23] = [
            (-3.0, 1.9999779095030014),
            (-1.2, 1.9103139782296354),
            (-0.3, 1.3286267594591274),
            (0.0, 1.0),
            (1e-8, 9.9999998871620833e-1),
            (0.1, 8.8753708398171511e-1),
            (0.37, 6.0079401595700077e-1),
            (0.5, 4.7950012218695346e-1),
            (0.99, 1.614919304446302e-1),
            (1.0, 1.5729920705028513e-1),
            (1.7, 1.6209541409225436e-2),
            (2.2, 1.8628462979818914e-3),
            (2.5, 4.0695201744495894e-4),
            (2.9, 4.1097878099458836e-5),
            (3.6, 3.558629930076853e-7),
            (3.999, 1.5544749490995006e-8),
            (4.0, 1.5417257900280019e-8),
            (4.5, 1.9661604415428875e-10),
            (6.1, 6.3146021501936904e-18),
            (9.0, 4.1370317465138102e-37),
            (13.5, 2.9494331132579883e-81),
            (20.0, 5.3958656116079009e-176),
            (26.0, 5.6631924088561428e-296),
        ];
        for (x, want) in table {
            let got = erfc(x);
            // erfc's own condition number is about 2x² (the rounding of x² in e^{−x²}).
            let rel = ((got - want) / want).abs();
            let allowed = (4.0 + 2.0 * x * x) * f64::EPSILON;
            assert!(rel < allowed, "erfc({x}) = {got:e}, want {want:e}: {rel:e}");
        }
        // erfcx is continuous across the pieces' ends (an ulp or two apart).
        for k in 1..=8 {
            let x = 0.5 * k as f64;
            let (below, above) = (
                erfcx_nonnegative(x - x * f64::EPSILON),
                erfcx_nonnegative(x),
            );
            assert!(((below - above) / above).abs() < 1e-15, "at {x}");
        }
        assert_eq!(erfc(f64::INFINITY), 0.0);
        assert_eq!(erfc(f64::NEG_INFINITY), 2.0);
        assert!(erfc(f64::NAN).is_nan());
    }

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
