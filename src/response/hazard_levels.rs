//! The integrated hazards `H(b) = ∫ h(b, t) dt` of both methods as functions of the level
//! `b`, interpolated from exact passes over the history at a few tens of levels, so that the
//! extremes quadrature ([`max_abs_stats`](super::max_abs_stats)) evaluates `1 − F(b)` at
//! hundreds of levels for the price of a few tens of passes.
//!
//! `log H(b)` is smooth in `b` (exactly quadratic for a stationary Poisson history, a
//! log-sum-exp of quadratics for a non-stationary one), so on each panel `[a, c]` of `[0, U]`
//! it is interpolated by a Chebyshev polynomial at [`NODES`] Chebyshev points of the first
//! kind (interior points: `H = ∞` at a panel's end, Vanmarcke's `r = 0`, is never met). A
//! panel is accepted per method when
//!
//! - every node has `H ≥ 40`: then `1 − F = 1 − L₀ e^{−H}` is 1 to double precision
//!   (`e^{−40} < 2^{−54}`), the panel is taken as saturated;
//! - every node has `H ≤ 10⁻²⁰`: `1 − F = 1 − L₀` to within `10⁻²⁰`;
//! - otherwise every node is finite and positive and the estimated interpolation error of
//!   `log H`, `δ = 2(|a_{N−2}| + |a_{N−1}|)` (the last two Chebyshev coefficients), times the
//!   largest `H e^{−H}` over the panel (the sensitivity `∂(1 − F)/∂ log H = L₀ H e^{−H}`, at
//!   most `1/e`), is at most [`INTERPOLATION_TOLERANCE`] — times `U/(64 w)` for a panel
//!   of width `w < U/64`, whose share of the integrals' error is then still that of a
//!   `U/64` panel (a history from rest has structure near `b = 0` at every scale: its
//!   first points' small `σ_x` and crossing rates `∝ 1/t`).
//!
//! Two things keep the number of exact passes down where a history builds up from rest (its
//! first records have a tiny `σ_x` and crossing rates `∝ 1/t`, which give `H(b)` features of
//! width `σ_x(tᵢ)` near `b = 0`, far narrower than any panel):
//!
//! - the **narrow points** — those with `0 < σ_x < σ_max/4` ([`NARROW_FRACTION`], at most
//!   [`MAX_NARROW`] of them, the smallest `σ_x` first) — are left out of the interpolated
//!   `H`: their hazards are added exactly at every level the quadrature asks for
//!   (`1 − F = 1 − L₀ e^{−(H_broad + H_narrow)}`), so that what is interpolated is smooth on
//!   the scale of `σ_max/4`; the sensitivity `L₀ H_broad e^{−H}` is at most
//!   `H_broad e^{−H_broad}`, so the acceptance test above holds as it stands;
//! - the panels start **graded toward `b = 0`** (`[0, U/8]`, `[U/8, U/4]`, `[U/4, U/2]`,
//!   `[U/2, U]`, [`START_GRADING`]), where bisecting from `[0, U]` used to spend three refused
//!   panels (48 passes) before reaching the same grid.
//!
//! The paper's vehicle from rest (`benches/reference/icount_response.sh`) then needs 4 and 5
//! panels for its two outputs instead of 9 and 19.
//!
//! A panel not accepted for both methods is bisected; one still refused after
//! [`MAX_DEPTH`] bisections is evaluated exactly at every level the quadrature asks for (no
//! interpolation there). The Vanmarcke hazard is infinite for `b ≤ max |m(t)|` (the
//! double-barrier `r ≤ 0`), so that level is a panel boundary from the start. Features of
//! `H(b)` narrower than the node spacing are seen only through the coefficients, as with any
//! quadrature; the tests compare with a dense exact rule.

use super::first_passage::{Barrier, Method, ResponsePoint, Start, start_probability};
use super::hazard_passes::{HAZARD_SATURATED, HazardSet, PointHazard};

/// `L₀(b)` of both methods.
fn start_both(first: &ResponsePoint, b: f64, start: Start) -> [f64; 2] {
    [Method::Poisson, Method::Vanmarcke]
        .map(|m| start_probability(first, Barrier::Double(b), b, m, start))
}

/// `1 − F(b)` for both methods in one pass over the history.
pub(super) fn tails(
    points: &HistoryPoints,
    first: &ResponsePoint,
    b: f64,
    start: Start,
) -> [f64; 2] {
    let (integral, saturated) = points.integrated(b, true);
    if saturated {
        return [1.0, 1.0];
    }
    let l0 = start_both(first, b, start);
    [0, 1].map(|i| 1.0 - l0[i] * (-integral[i]).exp())
}

/// Chebyshev points per panel.
pub(super) const NODES: usize = 16;

/// The estimated absolute error of the interpolated `1 − F(b)` a panel may have (see the
/// module notes); far below the quadrature's own tolerance.
pub(crate) const INTERPOLATION_TOLERANCE: f64 = 1e-9;

/// The panels the bisection starts from: `[U/2, U]`, `[U/4, U/2]`, … , `[0, U/2^{k−1}]`
/// for `k` = this (graded toward `b = 0`, where the structure of `H` is).
const START_GRADING: u32 = 4;

/// Deepest bisection of a panel before it is evaluated exactly.
pub(super) const MAX_DEPTH: u32 = 12;

/// Below this `H` at every node, `1 − F` is `1 − L₀`.
const NEGLIGIBLE: f64 = 1e-20;

#[derive(Clone, Copy, Debug)]
enum Piece {
    Saturated,
    Negligible,
    /// Chebyshev coefficients of `log H` on the panel (`a₀` halved).
    Chebyshev([f64; NODES]),
}

#[derive(Clone, Copy, Debug)]
struct Panel {
    a: f64,
    c: f64,
    /// Per method; `None`: evaluated exactly.
    pieces: Option<[Piece; 2]>,
}

/// The interpolant over `[0, U]`.
pub(super) struct HazardLevels<'a> {
    points: &'a HistoryPoints,
    first: &'a ResponsePoint,
    start: Start,
    panels: Vec<Panel>,
    /// Vanmarcke's `max |m|` (0 when it is not a panel boundary).
    split: f64,
    /// Exact passes over the history made while building it (read by the tests).
    #[cfg_attr(not(test), allow(dead_code))]
    pub(super) passes: usize,
}

/// `cos(π (k + ½)/N)`, the nodes on `[−1, 1]`, and `cos(π j (k + ½)/N)`.
struct Basis {
    x: [f64; NODES],
    cos: [[f64; NODES]; NODES],
}

impl Basis {
    fn new() -> Self {
        let mut x = [0.0; NODES];
        let mut cos = [[0.0; NODES]; NODES];
        for k in 0..NODES {
            let theta = std::f64::consts::PI * (k as f64 + 0.5) / NODES as f64;
            x[k] = theta.cos();
            for (j, row) in cos.iter_mut().enumerate() {
                row[k] = (j as f64 * theta).cos();
            }
        }
        Self { x, cos }
    }

    /// Coefficients `a_j = (2/N) Σ_k f_k cos(π j (k + ½)/N)`, `a₀` halved.
    fn coefficients(&self, f: &[f64; NODES]) -> [f64; NODES] {
        let mut a = [0.0; NODES];
        for (j, aj) in a.iter_mut().enumerate() {
            let s: f64 = (0..NODES).map(|k| f[k] * self.cos[j][k]).sum();
            *aj = 2.0 * s / NODES as f64;
        }
        a[0] *= 0.5;
        a
    }
}

/// `Σ_j a_j T_j(x)` by Clenshaw's recurrence.
fn clenshaw(a: &[f64; NODES], x: f64) -> f64 {
    let (mut b1, mut b2) = (0.0, 0.0);
    for &aj in a[1..].iter().rev() {
        let b0 = 2.0 * x * b1 - b2 + aj;
        b2 = b1;
        b1 = b0;
    }
    x * b1 - b2 + a[0]
}

/// The largest `H e^{−H}` for `H` between `lo` and `hi`.
fn sensitivity(lo: f64, hi: f64) -> f64 {
    if lo <= 1.0 && 1.0 <= hi {
        (-1.0f64).exp()
    } else {
        (lo * (-lo).exp()).max(hi * (-hi).exp())
    }
}

/// `log(b − s)` for `b > s`, else 0: added to Vanmarcke's `log H`, it cancels the pole of
/// the hazard at `r = 0` (`h ≈ 2ν c q^{1.2}/r` as `r → 0`), so that what is interpolated is
/// smooth at a zero-mean history's `b = 0`.
fn vanmarcke_offset(b: f64, s: f64) -> f64 {
    if b > s { (b - s).ln() } else { 0.0 }
}

/// How one method's node values `h` are interpolated on a panel, `None` if they cannot be
/// within the tolerance.
fn classify(basis: &Basis, h: &[f64; NODES], offset: &[f64; NODES], allowed: f64) -> Option<Piece> {
    if h.iter().all(|&v| v >= HAZARD_SATURATED) {
        return Some(Piece::Saturated);
    }
    if h.iter().all(|&v| v <= NEGLIGIBLE) {
        return Some(Piece::Negligible);
    }
    if !h.iter().all(|&v| v.is_finite() && v > 0.0) {
        return None;
    }
    let mut logs = h.map(f64::ln);
    for (l, o) in logs.iter_mut().zip(offset) {
        *l += o;
    }
    let a = basis.coefficients(&logs);
    let delta = 2.0 * (a[NODES - 2].abs() + a[NODES - 1].abs());
    let (lo, hi) = h.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), &v| {
        (lo.min(v), hi.max(v))
    });
    (delta * sensitivity(lo, hi) <= allowed).then_some(Piece::Chebyshev(a))
}

/// A point is narrow when its `σ_x` is below this fraction of the history's largest.
const NARROW_FRACTION: f64 = 0.25;

/// At most this many narrow points (the smallest `σ_x` first).
const MAX_NARROW: usize = 24;

/// The points of the history split into the narrow ones (`0 < σ_x < σ_max/4`, at most
/// [`MAX_NARROW`] of the smallest `σ_x`) and the rest; points with `σ_x = 0` (hazard 0) are
/// dropped.
fn partition(points: &[PointHazard]) -> (Vec<PointHazard>, Vec<PointHazard>) {
    let sigma_max = points.iter().map(|p| p.sigma_x).fold(0.0f64, f64::max);
    let cut = NARROW_FRACTION * sigma_max;
    let mut small: Vec<(f64, usize)> = points
        .iter()
        .enumerate()
        .filter(|(_, p)| p.sigma_x > 0.0 && p.sigma_x < cut)
        .map(|(i, p)| (p.sigma_x, i))
        .collect();
    small.sort_by(|x, y| x.0.total_cmp(&y.0));
    small.truncate(MAX_NARROW);
    let mut is_narrow = vec![false; points.len()];
    for &(_, i) in &small {
        is_narrow[i] = true;
    }
    let mut narrow = Vec::with_capacity(small.len());
    let mut broad = Vec::with_capacity(points.len() - small.len());
    for (p, &n) in points.iter().zip(&is_narrow) {
        if n {
            narrow.push(*p);
        } else if p.sigma_x > 0.0 {
            broad.push(*p);
        }
    }
    (narrow, broad)
}

/// A history's points for the passes: the narrow ones (see [`partition`]) and the rest,
/// each a [`HazardSet`].
pub(super) struct HistoryPoints {
    narrow: HazardSet,
    broad: HazardSet,
    #[cfg(test)]
    narrow_len: usize,
}

impl HistoryPoints {
    pub(super) fn new(points: &[PointHazard]) -> Self {
        let (narrow, broad) = partition(points);
        Self {
            #[cfg(test)]
            narrow_len: narrow.len(),
            narrow: HazardSet::new(&narrow),
            broad: HazardSet::new(&broad),
        }
    }

    /// The integrated hazards of all points at `b` (as [`HazardSet::integrated`]).
    fn integrated(&self, b: f64, stop: bool) -> ([f64; 2], bool) {
        let (mut v, saturated) = self.broad.integrated(b, stop);
        if saturated {
            return (v, true);
        }
        let (w, _) = self.narrow.integrated(b, false);
        v[0] += w[0];
        v[1] += w[1];
        (
            v,
            stop && v[0] > HAZARD_SATURATED && v[1] > HAZARD_SATURATED,
        )
    }
}

impl<'a> HazardLevels<'a> {
    /// Builds the interpolant over `[0, upper]`; `split` (Vanmarcke's `max |m|`) is a panel
    /// boundary when it lies inside.
    pub(super) fn new(
        points: &'a HistoryPoints,
        first: &'a ResponsePoint,
        start: Start,
        upper: f64,
        split: f64,
    ) -> Self {
        let basis = Basis::new();
        let broad = &points.broad;
        let split = if split > 0.0 && split < upper {
            split
        } else {
            0.0
        };
        let mut bounds: Vec<f64> = (0..START_GRADING)
            .map(|k| upper / f64::from(1u32 << k))
            .collect();
        bounds.push(0.0);
        if split > 0.0 {
            bounds.push(split);
        }
        bounds.sort_by(f64::total_cmp);
        bounds.dedup();
        // In decreasing order on the stack: the panels are taken from b = 0 upwards.
        let mut todo: Vec<(f64, f64, u32)> = bounds
            .windows(2)
            .rev()
            .map(|w| (w[0], w[1], (upper / (w[1] - w[0])).log2().floor() as u32))
            .collect();
        let mut panels = Vec::new();
        let mut passes = 0;
        while let Some((a, c, depth)) = todo.pop() {
            let (mid, half) = (0.5 * (a + c), 0.5 * (c - a));
            let nodes = basis.x.map(|x| mid + half * x);
            let mut h = [[0.0; NODES]; 2];
            let mut stopped = [false; NODES];
            // The highest node (k = 0) first: `H` falls with `b` above the lowest levels, so
            // when its pass runs to the end the panel is interpolated for some method and
            // every node needs its full sum; the other passes then do not stop early only
            // to be redone below.
            let mut stop = true;
            for k in 0..NODES {
                let (v, s) = broad.integrated(nodes[k], stop);
                h[0][k] = v[0];
                h[1][k] = v[1];
                stopped[k] = s;
                stop &= k > 0 || s;
            }
            passes += NODES;
            let pieces = if stopped.iter().all(|&s| s) {
                Some([Piece::Saturated; 2])
            } else {
                // A stopped pass gives a lower bound only: redo it in full where the values
                // are to be interpolated.
                for k in 0..NODES {
                    if stopped[k] {
                        let (v, _) = broad.integrated(nodes[k], false);
                        h[0][k] = v[0];
                        h[1][k] = v[1];
                        passes += 1;
                    }
                }
                // A panel narrower than U/64 may be that much less accurate pointwise: its
                // share of the integrals' error stays that of a U/64 panel.
                let allowed = INTERPOLATION_TOLERANCE * (upper / (c - a) / 64.0).max(1.0);
                let offset = nodes.map(|b| vanmarcke_offset(b, split));
                match (
                    classify(&basis, &h[0], &[0.0; NODES], allowed),
                    classify(&basis, &h[1], &offset, allowed),
                ) {
                    (Some(p), Some(v)) => Some([p, v]),
                    _ => None,
                }
            };
            if pieces.is_some() || depth >= MAX_DEPTH {
                panels.push(Panel { a, c, pieces });
            } else {
                todo.push((mid, c, depth + 1));
                todo.push((a, mid, depth + 1));
            }
        }
        // The stack order already yields increasing panels; keep it explicit.
        panels.sort_by(|p, q| p.a.total_cmp(&q.a));
        Self {
            points,
            first,
            start,
            panels,
            split,
            passes,
        }
    }

    /// `1 − F(b)` of both methods, `0 ≤ b ≤ U`.
    pub(super) fn tails(&self, b: f64) -> [f64; 2] {
        let i = self
            .panels
            .partition_point(|p| p.c < b)
            .min(self.panels.len() - 1);
        let panel = &self.panels[i];
        let Some(pieces) = panel.pieces else {
            return tails(self.points, self.first, b, self.start);
        };
        let x = ((2.0 * b - panel.a - panel.c) / (panel.c - panel.a)).clamp(-1.0, 1.0);
        let l0 = start_both(self.first, b, self.start);
        let (narrow, _) = self.points.narrow.integrated(b, false);
        [0, 1].map(|m| match pieces[m] {
            Piece::Saturated => 1.0,
            Piece::Negligible => 1.0 - l0[m] * (-narrow[m]).exp(),
            Piece::Chebyshev(a) => {
                let offset = if m == 1 {
                    vanmarcke_offset(b, self.split)
                } else {
                    0.0
                };
                1.0 - l0[m] * (-((clenshaw(&a, x) - offset).exp() + narrow[m])).exp()
            }
        })
    }

    /// Panels evaluated exactly (refused by the error estimate at the deepest bisection).
    #[cfg(test)]
    pub(super) fn exact_panels(&self) -> usize {
        self.panels.iter().filter(|p| p.pieces.is_none()).count()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::response::CrossingMoments;
    use crate::response::hazard_passes::point_hazards;

    /// Chebyshev interpolation reproduces a quadratic (log H of a stationary Poisson history)
    /// to round-off, and its estimate is then at round-off too.
    #[test]
    fn chebyshev_reproduces_a_quadratic() {
        let basis = Basis::new();
        let f = basis.x.map(|x| 3.0 - 2.0 * x - 7.5 * x * x);
        let a = basis.coefficients(&f);
        for x in [-1.0, -0.3, 0.0, 0.45, 1.0] {
            let v = clenshaw(&a, x);
            assert!(
                (v - (3.0 - 2.0 * x - 7.5 * x * x)).abs() < 1e-13,
                "{x}: {v}"
            );
        }
        assert!(a[NODES - 1].abs() + a[NODES - 2].abs() < 1e-14);
    }

    fn history(build_up: bool, mean: f64) -> Vec<ResponsePoint> {
        (0..=200)
            .map(|i| {
                let t = 0.5 * i as f64;
                let g = if build_up {
                    (1.0 - (-0.2 * t).exp()).max(1e-3)
                } else {
                    1.0
                };
                let m = mean * (0.05 * t).sin();
                let md = mean * 0.05 * (0.05 * t).cos();
                let cm = CrossingMoments::new(m, md, g, 2.0 * g, 0.1 * g).unwrap();
                ResponsePoint::new(t, cm, 0.4).unwrap()
            })
            .collect()
    }

    /// The interpolated `1 − F(b)` against the exact one at 3000 levels over `[0, U]`: within
    /// the accepted panels' allowance (at most `64 ×` the tolerance, on panels of width
    /// `U/4096`), for a stationary history, one that builds up and one with a mean, from
    /// rest and from a stationary start; and far fewer passes than levels.
    #[test]
    fn interpolated_tails_against_the_exact_ones() {
        for (name, hist) in [
            ("stationary", history(false, 0.0)),
            ("build-up", history(true, 0.0)),
            ("with a mean", history(true, 1.5)),
        ] {
            let points = point_hazards(&hist);
            let split = hist
                .iter()
                .map(|p| p.moments.mean.abs())
                .fold(0.0f64, f64::max);
            for start in [Start::Rest, Start::Stationary] {
                let upper = 12.0;
                let set = HistoryPoints::new(&points);
                let levels = HazardLevels::new(&set, &hist[0], start, upper, split);
                let mut worst = 0.0f64;
                for i in 0..=3000 {
                    let b = upper * i as f64 / 3000.0;
                    let fast = levels.tails(b);
                    let exact = tails(&set, &hist[0], b, start);
                    for m in 0..2 {
                        worst = worst.max((fast[m] - exact[m]).abs());
                    }
                }
                eprintln!(
                    "{name} {start:?}: worst {worst:.1e}, {} passes, {} exact panels, {} narrow points",
                    levels.passes,
                    levels.exact_panels(),
                    set.narrow_len
                );
                assert!(
                    worst <= 64.0 * INTERPOLATION_TOLERANCE,
                    "{name} {start:?}: {worst:e}"
                );
                // 73, 73 and 176 measured (the build-up with 3 narrow points).
                assert!(levels.passes <= 200, "{name}: {} passes", levels.passes);
            }
        }
    }
}
