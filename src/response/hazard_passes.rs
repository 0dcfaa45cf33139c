//! The integrated hazards `H(b) = Σᵢ wᵢ h(b, tᵢ)` of a history at one level `b`: the pass
//! that the extremes quadrature makes some hundred times per request
//! ([`HazardLevels`](super::hazard_levels::HazardLevels)), with each point's level-free
//! arithmetic done once ([`PointHazard`]) and the zero-mean points taken eight at a time.
//!
//! A zero-mean point with `s = σ_ẋ√(1 − ρ²) > 0` (every point of a response without forcing
//! that is not deterministic) has, with `u = b/σ_x`, `G = e^{−u²/2}` and `η = ρu/√(1 − ρ²)`,
//!
//! ```text
//! ν(b) + ν(−b) = 2 G (s/(σ_x√(2π))) g(η),        g(η) = φ(η) + ηΦ(η),
//! h_V = (ν(b) + ν(−b)) (1 − e^{−c u}) / (1 − G),  c = √(π/2) q^{1.2}
//! ```
//!
//! (Poisson and Vanmarcke double barrier, [`hazard`](super::hazard)). Such points are packed
//! eight to a [`Block`] in structure-of-arrays form and evaluated with straight-line
//! arithmetic that the compiler turns into vector instructions (AVX2 where the CPU has it,
//! through the crate's one dispatch, `linalg::small::simd`; no fused multiply-add, so both
//! builds give the same bits):
//!
//! - `e^y` and `e^y − 1` (`y ≤ 0`) from one reduction `y = k ln 2 + r`, `|r| ≤ ln2/2`, and
//!   `p = e^r − 1` by its Taylor polynomial to `r¹³` (truncation below `2·10⁻¹⁷` relative):
//!   `e^y = 2^k (1 + p)`, `e^y − 1 = 2^k p + (2^k − 1)`, both to a few ulps and without
//!   cancellation; `G` and the denominator `1 − G` share one reduction;
//! - `g(η)` from its Maclaurin series: 8 terms (those of
//!   [`crossing_factor`](super::special::crossing_factor)) where every lane of the block has
//!   `|η| ≤ 1/4`, 16 terms where every lane has `|η| ≤ 1`; beyond, the block goes through
//!   the scalar [`PointHazard::hazards`], as do points with a mean or with `s = 0` (the blocks
//!   are sorted by that limit, so few straddle it);
//! - both polynomials by Estrin's scheme, whose short dependency chains keep the vector
//!   units busy (Horner's 12 dependent steps made the lanes wait on latency).
//!
//! The values agree with the scalar arithmetic and with [`hazard`](super::hazard) to
//! `10⁻¹³` relative per level (tested); the sum is taken in another order.

use super::first_passage::{ResponsePoint, clumped};
use super::special::{CROSSING_SERIES, crossing_factor};
use crate::linalg::small::simd::dispatch;

/// Points per block.
const L: usize = 8;

/// `1/√(2π)`.
const FRAC_1_SQRT_2PI: f64 = 0.398_942_280_401_432_7;

/// Eight zero-mean points in structure-of-arrays form (a last, partial block repeats its
/// first point with weight 0).
#[derive(Clone, Debug)]
struct Block {
    w: [f64; L],
    inv_sigma: [f64; L],
    /// `η/u = ρ/√(1 − ρ²)`.
    kappa: [f64; L],
    /// `2 s/(σ_x √(2π))`.
    front: [f64; L],
    /// `√(π/2) q^{1.2}`.
    cq: [f64; L],
    /// The largest `b` at which every lane has `|η| ≤ 1/4`.
    series_limit: f64,
    /// The smallest and largest `1/σ_x` of the lanes: the block takes the scalar path where
    /// some `u = b/σ_x` is below `10⁻¹⁰⁰` (`1 − G` would underflow) or above `10¹⁵⁰` (`u²`
    /// would overflow).
    min_inv_sigma: f64,
    max_inv_sigma: f64,
    /// The block's points for the scalar path: `HazardSet::lanes[start..start + len]`.
    start: usize,
    len: usize,
}

/// A history's points for [`integrated`](Self::integrated): blocks of zero-mean points,
/// the rest scalar.
#[derive(Clone, Debug)]
pub(super) struct HazardSet {
    blocks: Vec<Block>,
    /// The blocks' points, in block order.
    lanes: Vec<PointHazard>,
    scalar: Vec<PointHazard>,
}

/// The hazards of one history point with everything that does not depend on the level `b`
/// precomputed (the arithmetic of [`hazard`](super::hazard), except that
/// `s φ(η) + μ Φ(η)` is `s g(η)` from [`crossing_factor`] — a series for `|η| ≤ 1/4`, one
/// shared exponential beyond — and a zero-mean point's `1 − e^{−r²/2}` reuses the rate's
/// Gaussian for `r ≥ 1`: the same values to within a few ulps).
#[derive(Clone, Copy, Debug)]
pub(super) struct PointHazard {
    /// The trapezoidal weight of the point in `∫ h dt` over the history.
    w: f64,
    mean: f64,
    mean_rate: f64,
    pub(super) sigma_x: f64,
    inv_sigma: f64,
    /// `ρ σ_ẋ`, `σ_ẋ √(1 − ρ²)`.
    k: f64,
    s: f64,
    /// `√(π/2) q^{1.2}` (double barrier).
    cq: f64,
}

/// The points of a history with their trapezoidal weights `(t_{i+1} − t_{i−1})/2` (half
/// steps at the ends), so that `Σ wᵢ h(b, tᵢ)` is the trapezoidal `∫ h(b, t) dt`.
pub(super) fn point_hazards(history: &[ResponsePoint]) -> Vec<PointHazard> {
    let n = history.len();
    (0..n)
        .map(|i| {
            let before = if i > 0 {
                history[i].t - history[i - 1].t
            } else {
                0.0
            };
            let after = if i + 1 < n {
                history[i + 1].t - history[i].t
            } else {
                0.0
            };
            PointHazard::new(&history[i], 0.5 * (before + after))
        })
        .collect()
}

impl PointHazard {
    fn new(p: &ResponsePoint, w: f64) -> Self {
        let m = &p.moments;
        Self {
            w,
            mean: m.mean,
            mean_rate: m.mean_rate,
            sigma_x: m.sigma_x,
            inv_sigma: if m.sigma_x > 0.0 {
                1.0 / m.sigma_x
            } else {
                0.0
            },
            k: m.rho * m.sigma_dx,
            s: m.sigma_dx * (1.0 - m.rho * m.rho).max(0.0).sqrt(),
            cq: (std::f64::consts::PI / 2.0).sqrt() * p.q.powf(1.2),
        }
    }

    /// `ν⁺` of level `b` for mean `m` and mean rate `md` (as `crossing::rate`, with
    /// `s φ(η) + μ Φ(η) = s g(η)` from [`crossing_factor`]), and `e^{−u²/2}`,
    /// `u = (b − m)/σ_x`.
    #[inline]
    fn rate(&self, b: f64, m: f64, md: f64) -> (f64, f64) {
        let u = (b - m) / self.sigma_x;
        let mu = md + self.k * u;
        let gauss = (-0.5 * u * u).exp();
        let front = gauss / (2.0 * std::f64::consts::PI).sqrt() / self.sigma_x;
        if front == 0.0 {
            return (0.0, gauss);
        }
        if self.s == 0.0 {
            return (front * mu.max(0.0), gauss);
        }
        (
            (front * self.s * crossing_factor(mu / self.s)).max(0.0),
            gauss,
        )
    }

    /// The parameters of the vector path ([`HazardSet`]) for a zero-mean point with
    /// `s > 0`, `None` for any other point.
    pub(super) fn lane_parameters(&self) -> Option<LaneParameters> {
        if self.mean != 0.0 || self.mean_rate != 0.0 || !(self.sigma_x > 0.0 && self.s > 0.0) {
            return None;
        }
        let kappa = self.k / self.s;
        Some(LaneParameters {
            inv_sigma: self.inv_sigma,
            kappa,
            front: 2.0 * self.s * self.inv_sigma / (2.0 * std::f64::consts::PI).sqrt(),
            cq: self.cq,
            series_limit: if kappa == 0.0 {
                f64::INFINITY
            } else {
                0.25 / (kappa.abs() * self.inv_sigma)
            },
        })
    }

    /// The double-barrier hazards `[Poisson, Vanmarcke]` of level `b`.
    #[inline]
    pub(super) fn hazards(&self, b: f64) -> [f64; 2] {
        if self.sigma_x == 0.0 {
            return [0.0; 2];
        }
        // A zero-mean point crosses ±b alike: ν(b) + ν(−b) = 2ν(b) exactly; its `r` is `u`,
        // and `e^{−r²/2}` is the rate's Gaussian.
        let (nu, gauss) = if self.mean == 0.0 && self.mean_rate == 0.0 {
            let (nu, gauss) = self.rate(b, 0.0, 0.0);
            (2.0 * nu, Some(gauss))
        } else {
            (
                self.rate(b, self.mean, self.mean_rate).0
                    + self.rate(b, -self.mean, -self.mean_rate).0,
                None,
            )
        };
        let r = (b - self.mean.abs()) * self.inv_sigma;
        let v = if r <= 0.0 {
            // At or below the mean: certain failure (as `first_passage::hazard`), even
            // where the rate has underflowed to 0.
            f64::INFINITY
        } else if nu == 0.0 {
            0.0
        } else {
            match gauss {
                // 1 − e^{−r²/2} from the Gaussian where it is at most e^{−1/2} (no
                // cancellation beyond a factor 2.6).
                Some(g) if r >= 1.0 && self.cq != 0.0 => {
                    nu * (-(-self.cq * r).exp_m1()) / (1.0 - g)
                }
                _ => clumped(nu, self.cq, r),
            }
        };
        [nu, v]
    }
}

/// Beyond this integrated hazard `F < e^{−40} < 2^{−54}`, so `1 − F` is 1 in double
/// precision and the rest of the history cannot change it.
pub(super) const HAZARD_SATURATED: f64 = 40.0;

impl HazardSet {
    pub(super) fn new(points: &[PointHazard]) -> Self {
        let mut lanes: Vec<(LaneParameters, PointHazard)> = Vec::with_capacity(points.len());
        let mut scalar = Vec::new();
        for p in points {
            match p.lane_parameters() {
                Some(lp) => lanes.push((lp, *p)),
                None => scalar.push(*p),
            }
        }
        // The points whose series holds up to the highest levels first, so that a pass at
        // a high level leaves the vector path for few blocks.
        lanes.sort_unstable_by(|a, b| b.0.series_limit.total_cmp(&a.0.series_limit));
        let blocks = lanes
            .chunks(L)
            .enumerate()
            .map(|(i, chunk)| {
                let lane = |j: usize| &chunk.get(j).unwrap_or(&chunk[0]).0;
                let field = |f: fn(&LaneParameters) -> f64| std::array::from_fn(|j| f(lane(j)));
                let inv_sigma: [f64; L] = field(|p| p.inv_sigma);
                Block {
                    w: std::array::from_fn(|j| chunk.get(j).map_or(0.0, |c| c.1.w)),
                    inv_sigma,
                    kappa: field(|p| p.kappa),
                    front: field(|p| p.front),
                    cq: field(|p| p.cq),
                    // The last lane has the smallest limit (sorted).
                    series_limit: chunk[chunk.len() - 1].0.series_limit,
                    min_inv_sigma: inv_sigma.iter().copied().fold(f64::INFINITY, f64::min),
                    max_inv_sigma: inv_sigma.iter().copied().fold(0.0, f64::max),
                    start: i * L,
                    len: chunk.len(),
                }
            })
            .collect();
        Self {
            blocks,
            lanes: lanes.into_iter().map(|(_, p)| p).collect(),
            scalar,
        }
    }

    /// The integrated hazards `[Poisson, Vanmarcke]` at `b`; with `stop`, the pass ends once
    /// both exceed [`HAZARD_SATURATED`] (the values returned are then lower bounds, and the
    /// flag is set).
    pub(super) fn integrated(&self, b: f64, stop: bool) -> ([f64; 2], bool) {
        dispatch(
            #[inline(always)]
            || self.integrated_kernel(b, stop),
        )
    }

    #[inline(always)]
    fn integrated_kernel(&self, b: f64, stop: bool) -> ([f64; 2], bool) {
        let mut integral = [0.0f64; 2];
        let saturated = |i: &[f64; 2]| stop && i[0] > HAZARD_SATURATED && i[1] > HAZARD_SATURATED;
        for p in &self.scalar {
            let h = p.hazards(b);
            integral[0] += p.w * h[0];
            integral[1] += p.w * h[1];
            if saturated(&integral) {
                return (integral, true);
            }
        }
        for blk in &self.blocks {
            let vector = b * blk.min_inv_sigma >= 1e-100 && b * blk.max_inv_sigma <= 1e150;
            if vector && b <= blk.series_limit {
                let h = block_hazards::<false>(blk, b);
                integral[0] += h[0];
                integral[1] += h[1];
            } else if vector && b <= LONG_RANGE * blk.series_limit {
                let h = block_hazards::<true>(blk, b);
                integral[0] += h[0];
                integral[1] += h[1];
            } else {
                for p in &self.lanes[blk.start..blk.start + blk.len] {
                    let h = p.hazards(b);
                    integral[0] += p.w * h[0];
                    integral[1] += p.w * h[1];
                }
            }
            if saturated(&integral) {
                return (integral, true);
            }
        }
        (integral, false)
    }
}

/// The parameters of a zero-mean point with `s > 0` for a lane (see the module notes).
#[derive(Clone, Copy, Debug)]
pub(super) struct LaneParameters {
    pub(super) inv_sigma: f64,
    pub(super) kappa: f64,
    pub(super) front: f64,
    pub(super) cq: f64,
    pub(super) series_limit: f64,
}

/// `Σ_lanes w [h_P, h_V]` of one block at `b` (every lane within its series range, `b > 0`).
#[inline(always)]
fn block_hazards<const LONG: bool>(blk: &Block, b: f64) -> [f64; 2] {
    let mut hp = [0.0; L];
    let mut hv = [0.0; L];
    for j in 0..L {
        let u = b * blk.inv_sigma[j];
        let (scale, p) = exp_parts(-0.5 * u * u);
        let gauss = scale + scale * p;
        // 1 − G = (1 − 2^k) − 2^k p.
        let den = (1.0 - scale) - scale * p;
        let eta = blk.kappa[j] * u;
        let e2 = eta * eta;
        // Σ c_i e2^i by Estrin's scheme (short dependency chains): 8 terms for |η| ≤ 1/4,
        // 16 for |η| ≤ 1.
        let e4 = e2 * e2;
        let e8 = e4 * e4;
        let sum = if LONG {
            let c = &LONG_SERIES;
            let lo = ((c[0] + c[1] * e2) + (c[2] + c[3] * e2) * e4)
                + ((c[4] + c[5] * e2) + (c[6] + c[7] * e2) * e4) * e8;
            let hi = ((c[8] + c[9] * e2) + (c[10] + c[11] * e2) * e4)
                + ((c[12] + c[13] * e2) + (c[14] + c[15] * e2) * e4) * e8;
            lo + hi * (e8 * e8)
        } else {
            let c = &CROSSING_SERIES;
            ((c[0] + c[1] * e2) + (c[2] + c[3] * e2) * e4)
                + ((c[4] + c[5] * e2) + (c[6] + c[7] * e2) * e4) * e8
        };
        let g = 0.5 * eta + (1.0 + sum * e2) * FRAC_1_SQRT_2PI;
        // g > 0.08 for |η| ≤ 1 and the other factors are ≥ 0: no clamp needed.
        let nu = gauss * blk.front[j] * g;
        let (cs, cp) = exp_parts(-blk.cq[j] * u);
        // 1 − e^{−c u} = (1 − 2^k) − 2^k p.
        let num = (1.0 - cs) - cs * cp;
        hp[j] = blk.w[j] * nu;
        hv[j] = blk.w[j] * (nu * num / den);
    }
    let mut out = [0.0; 2];
    for j in 0..L {
        out[0] += hp[j];
        out[1] += hv[j];
    }
    out
}

/// `1/(i + 2)!`, `i = 0 … 11`: the Taylor coefficients of `(e^r − 1 − r)/r²` to `r¹¹`.
const EXP_COEFFICIENTS: [f64; 12] = [
    1.0 / 2.0,
    1.0 / 6.0,
    1.0 / 24.0,
    1.0 / 120.0,
    1.0 / 720.0,
    1.0 / 5_040.0,
    1.0 / 40_320.0,
    1.0 / 362_880.0,
    1.0 / 3_628_800.0,
    1.0 / 39_916_800.0,
    1.0 / 479_001_600.0,
    1.0 / 6_227_020_800.0,
];

/// [`CROSSING_SERIES`] to `m = 15` (`η³²`), whose terms are below `10⁻¹⁸` for `|η| ≤ 1`;
/// there `√(2π) g(η)` loses at most a factor 7 to cancellation (`g(−1) = 0.083`).
const LONG_SERIES: [f64; 16] = {
    let mut c = [0.0; 16];
    let mut m = 0;
    let mut pow2_fact = 1.0; // 2^m m!
    while m < 16 {
        if m > 0 {
            pow2_fact *= 2.0 * m as f64;
        }
        let sign = if m % 2 == 0 { 1.0 } else { -1.0 };
        c[m] = sign / (pow2_fact * ((2 * m + 1) * (2 * m + 2)) as f64);
        m += 1;
    }
    c
};

/// The long series holds up to this multiple of the short one's limit (`|η| ≤ 1` against
/// `1/4`).
const LONG_RANGE: f64 = 4.0;

/// `(2^k, e^r − 1)` with `y = k ln 2 + r`, `|r| ≤ ln 2/2`, for `y ≤ 0`: `e^y = 2^k (1 + p)`,
/// `e^y − 1 = 2^k p + (2^k − 1)`. Below `y = −708` (where `2^k` would leave the normal
/// range) `2^k` is returned as 0: `e^y` is then 0 (it is below `3·10⁻³⁰⁸`; a hazard is
/// never made of a clamped exponential times a huge `1/σ_x`) and `e^y − 1` is `−1`.
#[inline(always)]
fn exp_parts(y: f64) -> (f64, f64) {
    const LOG2_E: f64 = std::f64::consts::LOG2_E;
    // ln 2 split (as in fdlibm): the high part has 32 trailing zero bits, so `k ln2_hi`
    // is exact for every `k` used here.
    const LN2_HI: f64 = f64::from_bits(0x3FE6_2E42_FEE0_0000);
    const LN2_LO: f64 = f64::from_bits(0x3DEA_39EF_3579_3C76);
    // 1.5·2⁵²: adding it rounds to an integer held in the low bits of the mantissa.
    const MAGIC: f64 = 6_755_399_441_055_744.0;
    let y_in = y;
    let y = if y < -708.0 { -708.0 } else { y };
    let t = y * LOG2_E + MAGIC;
    let k = t - MAGIC;
    let r = (y - k * LN2_HI) - k * LN2_LO;
    // e^r − 1 = r + r² Σ_{i=0}^{11} r^i/(i + 2)!, the sum by Estrin's scheme (short
    // dependency chains: the lanes are latency-bound under Horner's).
    let a = &EXP_COEFFICIENTS;
    let r2 = r * r;
    let r4 = r2 * r2;
    let r8 = r4 * r4;
    let c0 = (a[0] + a[1] * r) + (a[2] + a[3] * r) * r2;
    let c1 = (a[4] + a[5] * r) + (a[6] + a[7] * r) * r2;
    let c2 = (a[8] + a[9] * r) + (a[10] + a[11] * r) * r2;
    let q = (c0 + c1 * r4) + c2 * r8;
    let p = r + r2 * q;
    let bits = t.to_bits().wrapping_sub(MAGIC.to_bits()).wrapping_add(1023) << 52;
    let scale = if y_in < -708.0 {
        0.0
    } else {
        f64::from_bits(bits)
    };
    (scale, p)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::response::first_passage::Barrier;
    use crate::response::{CrossingMoments, Method, hazard};

    /// A history of 203 points (not a multiple of the block): zero-mean points with
    /// `|ρ|` from 0 to 0.6 and `σ_x` over four decades, three with `σ_x` of 10⁻¹⁵⁰ to
    /// 10⁻³⁰⁰, one with a mean, one with `ρ = ±1` (`s = 0`) and one deterministic.
    fn history() -> Vec<ResponsePoint> {
        (0..203)
            .map(|i| {
                let t = 0.01 * i as f64;
                let sigma = 10f64.powf(-3.0 + 4.0 * ((i * 37) % 203) as f64 / 203.0);
                let rho = 0.6 * (((i * 11) % 17) as f64 / 8.0 - 1.0);
                let (mean, rate, rho, sigma) = match i {
                    50 => (0.3 * sigma, -0.1, rho, sigma),
                    90 => (0.0, 0.0, 1.0, sigma),
                    130 => (0.0, 0.0, 0.0, 0.0),
                    // Tiny σ_x: e^{−u²/2} underflows (u beyond 37.6) while 1/σ_x is huge,
                    // and at the highest levels u² would overflow.
                    140 => (0.0, 0.0, 0.0, 1e-150),
                    141 => (0.0, 0.0, 0.1, 1e-290),
                    142 => (0.0, 0.0, 0.0, 1e-300),
                    _ => (0.0, 0.0, rho, sigma),
                };
                let cm =
                    CrossingMoments::new(mean, rate, sigma, 3.0 * sigma.max(1e-3), rho).unwrap();
                ResponsePoint::new(t, cm, 0.2 + 0.7 * ((i * 5) % 13) as f64 / 13.0).unwrap()
            })
            .collect()
    }

    /// The vector path against the scalar hazards and against [`hazard`] point by point,
    /// summed: relative `10⁻¹³` at levels from `10⁻⁶ σ` to `40 σ` (both sides of every
    /// block's series limit), and the AVX2 and baseline builds bit for bit.
    #[test]
    fn blocks_match_the_scalar_hazards() {
        let hist = history();
        let points = point_hazards(&hist);
        let set = HazardSet::new(&points);
        assert_eq!(set.scalar.len(), 3);
        assert_eq!(set.blocks.len(), 200usize.div_ceil(L));
        for i in 0..=400 {
            let b = 1e-9 * 10f64.powf(i as f64 / 400.0 * 10.6);
            let fast = set.integrated(b, false).0;
            let plain = set.integrated_kernel(b, false).0;
            assert_eq!(fast.map(f64::to_bits), plain.map(f64::to_bits), "b = {b}");
            let mut exact = [0.0f64; 2];
            for (p, h) in points.iter().zip(&hist) {
                for (m, method) in [Method::Poisson, Method::Vanmarcke].into_iter().enumerate() {
                    exact[m] += p.w * hazard(h, Barrier::Double(b), method).unwrap();
                }
            }
            for m in 0..2 {
                let err = (fast[m] - exact[m]).abs();
                assert!(
                    fast[m] == exact[m]
                        || err <= 1e-13 * exact[m]
                        || (exact[m] < 1e-300 && err < 1e-300),
                    "b = {b}, method {m}: {} against {}",
                    fast[m],
                    exact[m]
                );
            }
        }
    }

    /// The 16-term series of `g(η) = φ(η) + ηΦ(η)` against the scalar `crossing_factor`
    /// (which takes `erfc` beyond `|η| = 1/4`) over `|η| ≤ 1`.
    #[test]
    fn long_series_matches_the_crossing_factor() {
        for m in 0..8 {
            let (a, b) = (LONG_SERIES[m], CROSSING_SERIES[m]);
            assert!((a - b).abs() <= 2e-16 * b.abs(), "c_{m}: {a} {b}");
        }
        for i in -1000..=1000 {
            let eta = i as f64 / 1000.0;
            let e2 = eta * eta;
            let sum: f64 = LONG_SERIES.iter().rev().fold(0.0, |acc, &c| acc * e2 + c);
            let g = 0.5 * eta + (1.0 + sum * e2) * FRAC_1_SQRT_2PI;
            let reference = crate::response::special::crossing_factor(eta);
            assert!(
                (g - reference).abs() <= 4e-15 * reference,
                "{eta}: {g} {reference}"
            );
        }
    }

    /// `e^y` and `e^y − 1` from the reduction against the standard library over the range
    /// the hazards use, relative.
    #[test]
    fn exponentials_match_the_standard_library() {
        let mut worst = [0.0f64; 2];
        for i in 0..=200_000 {
            let y = -750.0 * (i as f64 / 200_000.0).powi(3) - 1e-300 * (i % 3) as f64;
            let (s, p) = exp_parts(y);
            let (e, em1) = (s + s * p, s * p + (s - 1.0));
            if y >= -708.0 {
                worst[0] = worst[0].max((e - y.exp()).abs() / y.exp());
            }
            let m = y.exp_m1();
            if m != 0.0 {
                worst[1] = worst[1].max((em1 - m).abs() / m.abs());
            }
        }
        assert!(worst[0] < 4e-16 && worst[1] < 4e-16, "{worst:?}");
        // Small arguments keep their relative accuracy.
        for y in [-1e-300, -1e-20, -1e-8, -0.1, -0.3466, -0.3467, -0.7] {
            let (s, p) = exp_parts(y);
            let em1 = s * p + (s - 1.0);
            assert!((em1 - y.exp_m1()).abs() <= 4e-16 * y.exp_m1().abs(), "{y}");
        }
    }
}
