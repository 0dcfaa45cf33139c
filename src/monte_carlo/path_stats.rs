//! Path statistics computed by the engine on every step of every path, in the same pass as
//! the moments: level-crossing counts per time bin, first-passage times, the largest `|x|`
//! and rainflow-counted fatigue damage.
//!
//! ## What is accumulated
//! For an output `x = c(t) y` (a row of the run's output map), sampled at **every step end**
//! of the time spine (and at `t₀`):
//!
//! - **crossings** of a level `b`: a sign change of `x − b` between consecutive samples is an
//!   up- or down-crossing at the linearly interpolated time; per uniform time bin `i` of width
//!   `w` the engine keeps the totals `Σ_paths N_i` and `Σ_paths N_i²` of the per-path counts,
//!   so the mean rate `ν̂_i = Σ N_i /(N w)` comes with the sample standard error
//!   `se = sqrt(Var(N_i)/N)/w` and a normal confidence interval;
//! - **first passage** of a barrier (`x > b`, or `|x| > b` for a double barrier): each path's
//!   first exit time (interpolated; `t₀` for a path starting outside, `+∞` for a survivor),
//!   so `P̂_f(t) = #{τ ≤ t}/N` with the Wilson score interval;
//! - **maximum** of `|x|` over the run per path (the sample of the extreme-value distribution);
//! - **rainflow** damage per path: ASTM E1049-85 four-point counting of the sampled series
//!   (residue as half cycles) with Miner's rule `D = Σ n_i s_iᵏ / C`, `s_i` the amplitude.
//!
//! ## Single pass, no allocation, exact merging
//! Each batch of [`LANES`](super::LANES) paths carries one lane state per statistic; after
//! every step the batch kernel forms the requested outputs from the state it just computed
//! and updates the lanes (no second pass, no stored path). The rows `c(t)` of every step of a
//! chunk are evaluated once per chunk and shared by all batches. All storage (bins, rainflow
//! stacks of [`RAINFLOW_CAPACITY`] turning points per lane) is reserved when a round starts;
//! the kernel allocates nothing.
//!
//! Merging is **exact and order-free**: counts are integer sums, and the per-path values
//! (exit times, maxima, damages) are kept sorted, so every derived number depends only on
//! the set of paths — identical for any thread count, paths in flight or sharding
//! ([`Ensemble::merge`](super::Ensemble::merge)).
//!
//! Memory: per batch `4 × bins` counters per crossing statistic and `256 × 32` turning points
//! per rainflow statistic; per path 8 bytes for each first-passage, maximum and rainflow
//! statistic (the sorted per-path values).
//!
//! A rainflow residue longer than [`RAINFLOW_CAPACITY`] turning points (never seen for
//! Gaussian responses; the residue of a stationary series grows like `log` of its length)
//! counts its oldest range as a half cycle and drops its first point, as ASTM E1049 does with
//! the starting point.

use super::LANES;
use super::quantile::normal_quantile;
use crate::check;
use crate::error::{Error, Result};
use crate::system::OutputMap;
use faer::Mat;

/// Turning points a rainflow lane holds in its residue (see the module notes).
pub const RAINFLOW_CAPACITY: usize = 256;

/// One requested statistic.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Spec {
    Crossings {
        output: usize,
        level: f64,
        bins: usize,
    },
    FirstPassage {
        output: usize,
        barrier: f64,
        double: bool,
    },
    Maximum {
        output: usize,
    },
    Rainflow {
        output: usize,
        k: f64,
        c: f64,
    },
}

impl Spec {
    fn output(&self) -> usize {
        match *self {
            Spec::Crossings { output, .. }
            | Spec::FirstPassage { output, .. }
            | Spec::Maximum { output }
            | Spec::Rainflow { output, .. } => output,
        }
    }
}

/// The path statistics a Monte Carlo run computes, built by chaining; pass it to
/// [`MonteCarlo::with_path_statistics`](super::MonteCarlo::with_path_statistics). Outputs
/// are row indices of the run's output map.
///
/// ```
/// use faer::mat;
/// use randvib::monte_carlo::{MonteCarlo, PathStatistics};
/// use randvib::StateSpace;
/// let sys = StateSpace::new(mat![[0.0, 1.0], [-4.0, -0.4]], mat![[0.0], [1.0]], mat![[1.0]])?;
/// let stats = PathStatistics::new()
///     .crossings(0, 0.5, 10)
///     .first_passage(0, 1.0, true)
///     .maximum(0)
///     .rainflow(0, 3.0, 1.0);
/// let mc = MonteCarlo::new(0.0, 10.0, 0.01, 256)?.with_path_statistics(stats)?;
/// let ens = mc.run(&sys, &mat![[1.0, 0.0]])?;
/// let ps = ens.path_statistics();
/// assert_eq!(ps.crossings()[0].up_counts().len(), 10);
/// assert!(ps.first_passage()[0].probability(10.0) <= 1.0);
/// assert!(ps.maxima()[0].mean() > 0.0);
/// assert!(ps.rainflow()[0].mean() > 0.0);
/// # Ok::<(), randvib::Error>(())
/// ```
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PathStatistics {
    specs: Vec<Spec>,
}

impl PathStatistics {
    /// No statistics.
    pub fn new() -> Self {
        Self::default()
    }

    /// Up- and down-crossings of `level` by output `output`, counted in `bins` uniform time
    /// bins over the run.
    pub fn crossings(mut self, output: usize, level: f64, bins: usize) -> Self {
        self.specs.push(Spec::Crossings {
            output,
            level,
            bins,
        });
        self
    }

    /// First-passage times of output `output` beyond `barrier` (`x > b`; `|x| > b` when
    /// `double`).
    pub fn first_passage(mut self, output: usize, barrier: f64, double: bool) -> Self {
        self.specs.push(Spec::FirstPassage {
            output,
            barrier,
            double,
        });
        self
    }

    /// The largest `|x|` of output `output` over the run, per path.
    pub fn maximum(mut self, output: usize) -> Self {
        self.specs.push(Spec::Maximum { output });
        self
    }

    /// Rainflow-counted Miner damage of output `output` for the S–N curve `N sᵏ = C`
    /// (`s` the amplitude), per path.
    pub fn rainflow(mut self, output: usize, k: f64, c: f64) -> Self {
        self.specs.push(Spec::Rainflow { output, k, c });
        self
    }

    /// Whether no statistic is requested.
    pub fn is_empty(&self) -> bool {
        self.specs.is_empty()
    }

    /// Checks the parameters (not the output indices, checked when a run starts).
    pub(super) fn validate(&self) -> Result<()> {
        for s in &self.specs {
            match *s {
                Spec::Crossings { level, bins, .. } => {
                    check::finite("crossing level", level)?;
                    if bins == 0 {
                        return Err(Error::NonPositive {
                            what: "number of crossing time bins",
                            value: 0.0,
                        });
                    }
                    check::count("number of crossing time bins", bins)?;
                }
                Spec::FirstPassage { barrier, .. } => {
                    check::finite("first-passage barrier", barrier)?;
                    check::positive("first-passage barrier (a level b > 0)", barrier)?;
                }
                Spec::Maximum { .. } => {}
                Spec::Rainflow { k, c, .. } => {
                    check::finite("S–N exponent k", k)?;
                    check::positive("S–N exponent k", k)?;
                    check::finite("S–N constant C", c)?;
                    check::positive("S–N constant C", c)?;
                }
            }
        }
        Ok(())
    }

    /// Checks the output indices against the output map.
    pub(super) fn check_outputs(&self, p: usize) -> Result<()> {
        for s in &self.specs {
            let o = s.output();
            if o >= p {
                return Err(Error::OutOfRange {
                    what: "path statistic output index (a row of the output map)",
                    value: o as f64,
                    min: 0.0,
                    max: p.saturating_sub(1) as f64,
                });
            }
        }
        Ok(())
    }

    /// Distinct outputs, in first-use order, and each spec's index into them.
    fn outputs(&self) -> (Vec<usize>, Vec<usize>) {
        let mut outs: Vec<usize> = Vec::new();
        let mut which = Vec::with_capacity(self.specs.len());
        for s in &self.specs {
            let o = s.output();
            match outs.iter().position(|&u| u == o) {
                Some(i) => which.push(i),
                None => {
                    which.push(outs.len());
                    outs.push(o);
                }
            }
        }
        (outs, which)
    }

    /// The empty results of a run over `[t0, t_end]`.
    pub(super) fn empty_results(&self, t0: f64, t_end: f64) -> PathResults {
        let mut r = PathResults::default();
        for s in &self.specs {
            match *s {
                Spec::Crossings {
                    output,
                    level,
                    bins,
                } => r.crossings.push(CrossingStats {
                    output,
                    level,
                    t0,
                    width: (t_end - t0) / bins as f64,
                    paths: 0,
                    up: vec![0; bins],
                    up_sq: vec![0; bins],
                    down: vec![0; bins],
                    down_sq: vec![0; bins],
                }),
                Spec::FirstPassage {
                    output,
                    barrier,
                    double,
                } => r.first_passage.push(FirstPassageStats {
                    output,
                    barrier,
                    double,
                    times: Vec::new(),
                }),
                Spec::Maximum { output } => r.maxima.push(MaximumStats {
                    output,
                    maxima: Vec::new(),
                }),
                Spec::Rainflow { output, k, c } => r.rainflow.push(RainflowStats {
                    output,
                    k,
                    c,
                    damages: Vec::new(),
                }),
            }
        }
        r
    }
}

/// Wilson score interval of a binomial proportion `x / n` at confidence `level`.
fn wilson(x: u64, n: u64, level: f64) -> Result<(f64, f64)> {
    let z = z_of(level)?;
    if n == 0 {
        return Ok((0.0, 1.0));
    }
    let (nf, p) = (n as f64, x as f64 / n as f64);
    let z2 = z * z;
    let centre = (p + z2 / (2.0 * nf)) / (1.0 + z2 / nf);
    let half = z / (1.0 + z2 / nf) * (p * (1.0 - p) / nf + z2 / (4.0 * nf * nf)).sqrt();
    Ok(((centre - half).max(0.0), (centre + half).min(1.0)))
}

fn z_of(level: f64) -> Result<f64> {
    if !(level > 0.0 && level < 1.0) {
        return Err(Error::OutOfRange {
            what: "confidence level",
            value: level,
            min: 0.0,
            max: 1.0,
        });
    }
    Ok(normal_quantile(0.5 + 0.5 * level))
}

/// Mean and unbiased standard deviation of sorted values (summed in sorted order).
fn mean_std(v: &[f64]) -> (f64, f64) {
    if v.is_empty() {
        return (0.0, 0.0);
    }
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    if v.len() < 2 {
        return (m, 0.0);
    }
    let s = (v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (n - 1.0)).sqrt();
    (m, s)
}

fn merge_sorted(a: &mut Vec<f64>, b: &[f64]) {
    a.extend_from_slice(b);
    a.sort_by(f64::total_cmp);
}

/// Crossing counts of one level per time bin.
#[derive(Clone, Debug, PartialEq)]
pub struct CrossingStats {
    output: usize,
    level: f64,
    t0: f64,
    width: f64,
    paths: u64,
    up: Vec<u64>,
    up_sq: Vec<u64>,
    down: Vec<u64>,
    down_sq: Vec<u64>,
}

/// Rate, standard error from per-path counts.
fn rate_se(sum: u64, sq: u64, paths: u64, width: f64) -> (f64, f64) {
    if paths == 0 {
        return (0.0, 0.0);
    }
    let n = paths as f64;
    let mean = sum as f64 / n;
    let var = if paths > 1 {
        ((sq as f64 - sum as f64 * mean) / (n - 1.0)).max(0.0)
    } else {
        0.0
    };
    (mean / width, (var / n).sqrt() / width)
}

impl CrossingStats {
    /// The output row.
    pub fn output(&self) -> usize {
        self.output
    }

    /// The level `b`.
    pub fn level(&self) -> f64 {
        self.level
    }

    /// Number of paths.
    pub fn paths(&self) -> u64 {
        self.paths
    }

    /// Bin width.
    pub fn bin_width(&self) -> f64 {
        self.width
    }

    /// Centre of bin `i`.
    pub fn bin_centre(&self, i: usize) -> f64 {
        self.t0 + (i as f64 + 0.5) * self.width
    }

    /// Up-crossings per bin, summed over the paths.
    pub fn up_counts(&self) -> &[u64] {
        &self.up
    }

    /// Down-crossings per bin, summed over the paths.
    pub fn down_counts(&self) -> &[u64] {
        &self.down
    }

    /// Mean up-crossing rate per bin, `Σ N_i / (N w)`.
    pub fn up_rate(&self) -> Vec<f64> {
        (0..self.up.len())
            .map(|i| rate_se(self.up[i], self.up_sq[i], self.paths, self.width).0)
            .collect()
    }

    /// Mean down-crossing rate per bin.
    pub fn down_rate(&self) -> Vec<f64> {
        (0..self.down.len())
            .map(|i| rate_se(self.down[i], self.down_sq[i], self.paths, self.width).0)
            .collect()
    }

    /// Standard error of the up-crossing rate of each bin (from the sample variance of the
    /// per-path counts).
    pub fn up_rate_std_error(&self) -> Vec<f64> {
        (0..self.up.len())
            .map(|i| rate_se(self.up[i], self.up_sq[i], self.paths, self.width).1)
            .collect()
    }

    /// Standard error of the down-crossing rate of each bin.
    pub fn down_rate_std_error(&self) -> Vec<f64> {
        (0..self.down.len())
            .map(|i| rate_se(self.down[i], self.down_sq[i], self.paths, self.width).1)
            .collect()
    }

    /// Normal confidence interval of the up-crossing rate of bin `i` at `level`.
    ///
    /// # Errors
    /// [`Error::OutOfRange`] for a level outside `(0, 1)` or a bin index past the last.
    pub fn up_rate_ci(&self, i: usize, level: f64) -> Result<(f64, f64)> {
        let z = z_of(level)?;
        if i >= self.up.len() {
            return Err(Error::OutOfRange {
                what: "crossing bin index",
                value: i as f64,
                min: 0.0,
                max: self.up.len().saturating_sub(1) as f64,
            });
        }
        let (r, se) = rate_se(self.up[i], self.up_sq[i], self.paths, self.width);
        Ok(((r - z * se).max(0.0), r + z * se))
    }

    fn merge(&mut self, o: &Self) {
        for (a, b) in [
            (&mut self.up, &o.up),
            (&mut self.up_sq, &o.up_sq),
            (&mut self.down, &o.down),
            (&mut self.down_sq, &o.down_sq),
        ] {
            for (x, y) in a.iter_mut().zip(b) {
                *x += y;
            }
        }
        self.paths += o.paths;
    }
}

/// First-passage times of one barrier.
#[derive(Clone, Debug, PartialEq)]
pub struct FirstPassageStats {
    output: usize,
    barrier: f64,
    double: bool,
    /// Sorted exit times (`+∞` for survivors).
    times: Vec<f64>,
}

impl FirstPassageStats {
    /// The output row.
    pub fn output(&self) -> usize {
        self.output
    }

    /// The barrier level `b`.
    pub fn barrier(&self) -> f64 {
        self.barrier
    }

    /// Whether the barrier is double (`|x| > b`).
    pub fn is_double(&self) -> bool {
        self.double
    }

    /// Number of paths.
    pub fn paths(&self) -> u64 {
        self.times.len() as u64
    }

    /// The sorted first-passage times (`+∞` for paths that never left the safe domain).
    pub fn times(&self) -> &[f64] {
        &self.times
    }

    /// Number of paths that failed by time `t`.
    pub fn failures(&self, t: f64) -> u64 {
        self.times.partition_point(|&x| x <= t) as u64
    }

    /// Empirical `P_f(t)`, the fraction of paths that failed by `t` (0 without paths).
    pub fn probability(&self, t: f64) -> f64 {
        if self.times.is_empty() {
            0.0
        } else {
            self.failures(t) as f64 / self.times.len() as f64
        }
    }

    /// Wilson score interval of `P_f(t)` at confidence `level`.
    ///
    /// # Errors
    /// [`Error::OutOfRange`] for a level outside `(0, 1)`.
    pub fn probability_ci(&self, t: f64, level: f64) -> Result<(f64, f64)> {
        wilson(self.failures(t), self.paths(), level)
    }
}

/// The largest `|x|` of every path.
#[derive(Clone, Debug, PartialEq)]
pub struct MaximumStats {
    output: usize,
    /// Sorted maxima.
    maxima: Vec<f64>,
}

impl MaximumStats {
    /// The output row.
    pub fn output(&self) -> usize {
        self.output
    }

    /// The sorted maxima, one per path.
    pub fn maxima(&self) -> &[f64] {
        &self.maxima
    }

    /// Empirical `F(b) = P(max |x| ≤ b)`.
    pub fn cdf(&self, b: f64) -> f64 {
        if self.maxima.is_empty() {
            return 0.0;
        }
        self.maxima.partition_point(|&m| m <= b) as f64 / self.maxima.len() as f64
    }

    /// Sample mean of the maxima (0 without paths).
    pub fn mean(&self) -> f64 {
        mean_std(&self.maxima).0
    }

    /// Sample standard deviation of the maxima.
    pub fn std_dev(&self) -> f64 {
        mean_std(&self.maxima).1
    }

    /// Standard error of [`mean`](Self::mean).
    pub fn mean_std_error(&self) -> f64 {
        self.std_dev() / (self.maxima.len().max(1) as f64).sqrt()
    }
}

/// Rainflow-counted Miner damage of every path.
#[derive(Clone, Debug, PartialEq)]
pub struct RainflowStats {
    output: usize,
    k: f64,
    c: f64,
    /// Sorted damages.
    damages: Vec<f64>,
}

impl RainflowStats {
    /// The output row.
    pub fn output(&self) -> usize {
        self.output
    }

    /// The S–N curve `(k, C)`.
    pub fn sn(&self) -> (f64, f64) {
        (self.k, self.c)
    }

    /// The sorted damages, one per path.
    pub fn damages(&self) -> &[f64] {
        &self.damages
    }

    /// Mean damage per path over the run.
    pub fn mean(&self) -> f64 {
        mean_std(&self.damages).0
    }

    /// Standard error of [`mean`](Self::mean).
    pub fn mean_std_error(&self) -> f64 {
        mean_std(&self.damages).1 / (self.damages.len().max(1) as f64).sqrt()
    }
}

/// The path statistics of a run ([`Ensemble::path_statistics`](super::Ensemble::path_statistics)),
/// each kind in the order it was requested.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PathResults {
    crossings: Vec<CrossingStats>,
    first_passage: Vec<FirstPassageStats>,
    maxima: Vec<MaximumStats>,
    rainflow: Vec<RainflowStats>,
}

impl PathResults {
    /// Crossing statistics, in request order.
    pub fn crossings(&self) -> &[CrossingStats] {
        &self.crossings
    }

    /// First-passage statistics, in request order.
    pub fn first_passage(&self) -> &[FirstPassageStats] {
        &self.first_passage
    }

    /// Maxima, in request order.
    pub fn maxima(&self) -> &[MaximumStats] {
        &self.maxima
    }

    /// Rainflow damages, in request order.
    pub fn rainflow(&self) -> &[RainflowStats] {
        &self.rainflow
    }

    /// Whether the run computed no path statistics.
    pub fn is_empty(&self) -> bool {
        self.crossings.is_empty()
            && self.first_passage.is_empty()
            && self.maxima.is_empty()
            && self.rainflow.is_empty()
    }

    /// Whether `other` holds the same statistics (same configuration).
    pub(super) fn same_shape(&self, o: &Self) -> bool {
        self.crossings.len() == o.crossings.len()
            && self.first_passage.len() == o.first_passage.len()
            && self.maxima.len() == o.maxima.len()
            && self.rainflow.len() == o.rainflow.len()
            && self.crossings.iter().zip(&o.crossings).all(|(a, b)| {
                a.output == b.output
                    && a.level == b.level
                    && a.t0 == b.t0
                    && a.width == b.width
                    && a.up.len() == b.up.len()
            })
            && self
                .first_passage
                .iter()
                .zip(&o.first_passage)
                .all(|(a, b)| {
                    a.output == b.output && a.barrier == b.barrier && a.double == b.double
                })
            && self
                .maxima
                .iter()
                .zip(&o.maxima)
                .all(|(a, b)| a.output == b.output)
            && self
                .rainflow
                .iter()
                .zip(&o.rainflow)
                .all(|(a, b)| a.output == b.output && a.k == b.k && a.c == b.c)
    }

    /// Writes the accumulated data (not the configuration, which every rank holds).
    pub(super) fn encode(&self, w: &mut crate::wire::Writer) {
        for c in &self.crossings {
            w.u64(c.paths);
            for v in [&c.up, &c.up_sq, &c.down, &c.down_sq] {
                w.u64s(v);
            }
        }
        for f in &self.first_passage {
            w.f64s(&f.times);
        }
        for m in &self.maxima {
            w.f64s(&m.maxima);
        }
        for r in &self.rainflow {
            w.f64s(&r.damages);
        }
    }

    /// Reads data written by [`encode`](Self::encode) into a copy of this configuration;
    /// `None` for a message of another shape.
    pub(super) fn decode(&self, r: &mut crate::wire::Reader<'_>) -> Option<Self> {
        let mut out = self.clone();
        for c in &mut out.crossings {
            c.paths = r.u64()?;
            let bins = c.up.len();
            for v in [&mut c.up, &mut c.up_sq, &mut c.down, &mut c.down_sq] {
                *v = r.u64s()?;
                if v.len() != bins {
                    return None;
                }
            }
        }
        for f in &mut out.first_passage {
            f.times = r.f64s()?;
        }
        for m in &mut out.maxima {
            m.maxima = r.f64s()?;
        }
        for d in &mut out.rainflow {
            d.damages = r.f64s()?;
        }
        Some(out)
    }

    /// Merges the statistics of disjoint paths (same configuration, checked by the caller).
    pub(super) fn merge(&mut self, o: &Self) {
        for (a, b) in self.crossings.iter_mut().zip(&o.crossings) {
            a.merge(b);
        }
        for (a, b) in self.first_passage.iter_mut().zip(&o.first_passage) {
            merge_sorted(&mut a.times, &b.times);
        }
        for (a, b) in self.maxima.iter_mut().zip(&o.maxima) {
            merge_sorted(&mut a.maxima, &b.maxima);
        }
        for (a, b) in self.rainflow.iter_mut().zip(&o.rainflow) {
            merge_sorted(&mut a.damages, &b.damages);
        }
    }

    /// Adds the finished paths of a round's batches.
    pub(super) fn absorb(&mut self, lanes: &[&LaneStats]) {
        for (ci, cs) in self.crossings.iter_mut().enumerate() {
            for l in lanes {
                let lc = &l.crossings[ci];
                for (x, y) in [
                    (&mut cs.up, &lc.up),
                    (&mut cs.up_sq, &lc.up_sq),
                    (&mut cs.down, &lc.down),
                    (&mut cs.down_sq, &lc.down_sq),
                ] {
                    for (a, b) in x.iter_mut().zip(y) {
                        *a += b;
                    }
                }
                cs.paths += l.valid as u64;
            }
        }
        for (i, fp) in self.first_passage.iter_mut().enumerate() {
            for l in lanes {
                fp.times.extend_from_slice(&l.passages[i].tau[..l.valid]);
            }
            fp.times.sort_by(f64::total_cmp);
        }
        for (i, m) in self.maxima.iter_mut().enumerate() {
            for l in lanes {
                m.maxima.extend_from_slice(&l.maxima[i][..l.valid]);
            }
            m.maxima.sort_by(f64::total_cmp);
        }
        for (i, r) in self.rainflow.iter_mut().enumerate() {
            for l in lanes {
                r.damages
                    .extend_from_slice(&l.rainflow[i].damage[..l.valid]);
            }
            r.damages.sort_by(f64::total_cmp);
        }
    }
}

/// The output rows `c(t)` of the requested outputs at every step end of a chunk (and the
/// times), shared by all batches.
pub(super) struct StepRows {
    outs: Vec<usize>,
    n: usize,
    constant: bool,
    scratch: Mat<f64>,
    /// `rows[(s * outs + o) * n + j]`.
    rows: Vec<f64>,
    times: Vec<f64>,
}

impl StepRows {
    pub(super) fn new(stats: &PathStatistics, p: usize, n: usize, chunk: usize) -> Self {
        let (outs, _) = stats.outputs();
        let no = outs.len();
        Self {
            outs,
            n,
            constant: false,
            scratch: Mat::zeros(p, n),
            rows: vec![0.0; chunk.max(1) * no * n],
            times: vec![0.0; chunk.max(1)],
        }
    }

    fn copy_rows(&mut self, slot: usize) {
        let (n, no) = (self.n, self.outs.len());
        for (o, &row) in self.outs.iter().enumerate() {
            for j in 0..n {
                self.rows[(slot * no + o) * n + j] = self.scratch[(row, j)];
            }
        }
    }

    /// Rows at the start time `t` (slot 0).
    pub(super) fn fill_start<O: OutputMap + ?Sized>(&mut self, outputs: &O, t: f64) -> Result<()> {
        outputs.output_into(t, self.scratch.as_mut());
        check::finite_mat("output map C(t)", self.scratch.as_ref())?;
        self.copy_rows(0);
        self.times[0] = t;
        self.constant = outputs.is_output_constant();
        Ok(())
    }

    /// Rows at the step ends `t_ends` (a constant map is evaluated once and copied).
    pub(super) fn fill<O: OutputMap + ?Sized>(
        &mut self,
        outputs: &O,
        t_ends: impl Iterator<Item = f64>,
    ) -> Result<()> {
        let per = self.outs.len() * self.n;
        for (s, t) in t_ends.enumerate() {
            self.times[s] = t;
            if self.constant {
                if s > 0 {
                    self.rows.copy_within(0..per, s * per);
                }
                continue;
            }
            outputs.output_into(t, self.scratch.as_mut());
            check::finite_mat("output map C(t)", self.scratch.as_ref())?;
            self.copy_rows(s);
        }
        Ok(())
    }
}

struct LaneCrossing {
    level: f64,
    t0: f64,
    width: f64,
    bins: usize,
    prev: [f64; LANES],
    cur: [usize; LANES],
    n_up: [u64; LANES],
    n_down: [u64; LANES],
    up: Vec<u64>,
    up_sq: Vec<u64>,
    down: Vec<u64>,
    down_sq: Vec<u64>,
}

impl LaneCrossing {
    fn bin_of(&self, t: f64) -> usize {
        let u = ((t - self.t0) / self.width).floor();
        if u <= 0.0 {
            0
        } else {
            (u as usize).min(self.bins - 1)
        }
    }

    fn flush(&mut self, l: usize) {
        let (i, u, d) = (self.cur[l], self.n_up[l], self.n_down[l]);
        self.up[i] += u;
        self.up_sq[i] += u * u;
        self.down[i] += d;
        self.down_sq[i] += d * d;
        self.n_up[l] = 0;
        self.n_down[l] = 0;
    }
}

struct LanePassage {
    barrier: f64,
    double: bool,
    prev: [f64; LANES],
    tau: [f64; LANES],
}

struct LaneRainflow {
    k: f64,
    /// The S–N constant `C` (divided by, not multiplied by its reciprocal: `1/C` overflows
    /// for a subnormal `C`).
    c: f64,
    stack: Vec<f64>,
    len: [usize; LANES],
    pending: [f64; LANES],
    dir: [f64; LANES],
    damage: [f64; LANES],
}

impl LaneRainflow {
    #[inline]
    fn cycle(&mut self, l: usize, range: f64, count: f64) {
        self.damage[l] += count * (0.5 * range).powf(self.k) / self.c;
    }

    fn turning_point(&mut self, l: usize, x: f64) {
        let base = l * RAINFLOW_CAPACITY;
        if self.len[l] == RAINFLOW_CAPACITY {
            // Bounded residue: the oldest range becomes a half cycle.
            let r = (self.stack[base + 1] - self.stack[base]).abs();
            self.cycle(l, r, 0.5);
            self.stack
                .copy_within(base + 1..base + RAINFLOW_CAPACITY, base);
            self.len[l] -= 1;
        }
        self.stack[base + self.len[l]] = x;
        self.len[l] += 1;
        while self.len[l] >= 4 {
            let e = base + self.len[l];
            let (a, b, c, d) = (
                self.stack[e - 4],
                self.stack[e - 3],
                self.stack[e - 2],
                self.stack[e - 1],
            );
            let inner = (c - b).abs();
            if inner <= (b - a).abs() && inner <= (d - c).abs() {
                self.cycle(l, inner, 1.0);
                self.stack[e - 3] = d;
                self.len[l] -= 2;
            } else {
                break;
            }
        }
    }

    fn start(&mut self, l: usize, x: f64) {
        self.stack[l * RAINFLOW_CAPACITY] = x;
        self.len[l] = 1;
        self.pending[l] = x;
        self.dir[l] = 0.0;
        self.damage[l] = 0.0;
    }

    #[inline]
    fn push(&mut self, l: usize, x: f64) {
        let pend = self.pending[l];
        if x == pend {
            return;
        }
        let dir = self.dir[l];
        if dir == 0.0 {
            self.dir[l] = (x - pend).signum();
            self.pending[l] = x;
        } else if (x - pend) * dir > 0.0 {
            self.pending[l] = x;
        } else {
            self.turning_point(l, pend);
            self.dir[l] = -dir;
            self.pending[l] = x;
        }
    }

    fn finish(&mut self, l: usize) {
        if self.dir[l] != 0.0 {
            let p = self.pending[l];
            self.turning_point(l, p);
        }
        let base = l * RAINFLOW_CAPACITY;
        for i in 1..self.len[l] {
            let r = (self.stack[base + i] - self.stack[base + i - 1]).abs();
            self.cycle(l, r, 0.5);
        }
        self.len[l] = 0;
    }
}

/// Bit `l` set for `l < valid` (`valid ≤ LANES = 32`).
fn lane_mask(valid: usize) -> u32 {
    const _: () = assert!(LANES == 32);
    if valid >= LANES {
        u32::MAX
    } else {
        (1u32 << valid) - 1
    }
}

/// The per-lane state of every requested statistic in one batch, plus the batch's partial
/// totals. Reserved once per round; the step update allocates nothing.
pub(super) struct LaneStats {
    valid: usize,
    /// Index of each spec's output among the distinct outputs, by kind.
    crossing_out: Vec<usize>,
    passage_out: Vec<usize>,
    maximum_out: Vec<usize>,
    rainflow_out: Vec<usize>,
    /// `x[o][lane]` of the distinct outputs at the current sample.
    x: Vec<[f64; LANES]>,
    /// Bit `l` set for the valid lanes `l < valid`.
    valid_mask: u32,
    crossings: Vec<LaneCrossing>,
    passages: Vec<LanePassage>,
    maxima: Vec<[f64; LANES]>,
    rainflow: Vec<LaneRainflow>,
}

impl LaneStats {
    pub(super) fn new(stats: &PathStatistics, valid: usize, t0: f64, t_end: f64) -> Self {
        let (outs, which) = stats.outputs();
        let mut s = Self {
            valid,
            crossing_out: Vec::new(),
            passage_out: Vec::new(),
            maximum_out: Vec::new(),
            rainflow_out: Vec::new(),
            x: vec![[0.0; LANES]; outs.len()],
            valid_mask: lane_mask(valid),
            crossings: Vec::new(),
            passages: Vec::new(),
            maxima: Vec::new(),
            rainflow: Vec::new(),
        };
        for (spec, &w) in stats.specs.iter().zip(&which) {
            match *spec {
                Spec::Crossings { level, bins, .. } => {
                    s.crossing_out.push(w);
                    s.crossings.push(LaneCrossing {
                        level,
                        t0,
                        width: (t_end - t0) / bins as f64,
                        bins,
                        prev: [0.0; LANES],
                        cur: [0; LANES],
                        n_up: [0; LANES],
                        n_down: [0; LANES],
                        up: vec![0; bins],
                        up_sq: vec![0; bins],
                        down: vec![0; bins],
                        down_sq: vec![0; bins],
                    });
                }
                Spec::FirstPassage {
                    barrier, double, ..
                } => {
                    s.passage_out.push(w);
                    s.passages.push(LanePassage {
                        barrier,
                        double,
                        prev: [0.0; LANES],
                        tau: [f64::INFINITY; LANES],
                    });
                }
                Spec::Maximum { .. } => {
                    s.maximum_out.push(w);
                    s.maxima.push([0.0; LANES]);
                }
                Spec::Rainflow { k, c, .. } => {
                    s.rainflow_out.push(w);
                    s.rainflow.push(LaneRainflow {
                        k,
                        c,
                        stack: vec![0.0; LANES * RAINFLOW_CAPACITY],
                        len: [0; LANES],
                        pending: [0.0; LANES],
                        dir: [0.0; LANES],
                        damage: [0.0; LANES],
                    });
                }
            }
        }
        s
    }

    /// Forms the outputs of slot `slot` of `rows` from the state `y` (`y[i * LANES + lane]`,
    /// `n` states). A zero row entry is skipped: its products `0 · y` are `±0`, and adding
    /// `±0` to a sum that started at `+0` changes no bit (the sum is never `−0`), so the
    /// outputs are those of the full product for every finite state (a non-finite state
    /// fails the run).
    #[inline(always)]
    fn outputs(&mut self, rows: &StepRows, slot: usize, y: &[f64], n: usize) {
        let no = rows.outs.len();
        let base = slot * no * n;
        let all = &rows.rows[base..base + no * n];
        let y = &y[..n * LANES];
        for (x, r) in self.x.iter_mut().zip(all.chunks_exact(n)) {
            let mut acc = [0.0; LANES];
            for (&cj, yj) in r.iter().zip(y.chunks_exact(LANES)) {
                if cj == 0.0 {
                    continue;
                }
                for l in 0..LANES {
                    acc[l] += cj * yj[l];
                }
            }
            *x = acc;
        }
    }

    /// The first sample of every path (rows in slot 0 of `rows`).
    pub(super) fn begin(&mut self, rows: &StepRows, y: &[f64]) {
        self.outputs(rows, 0, y, rows.n);
        let t = rows.times[0];
        let valid = self.valid;
        for (c, &o) in self.crossings.iter_mut().zip(&self.crossing_out) {
            for l in 0..valid {
                c.prev[l] = self.x[o][l];
                c.cur[l] = 0;
                c.n_up[l] = 0;
                c.n_down[l] = 0;
            }
        }
        for (p, &o) in self.passages.iter_mut().zip(&self.passage_out) {
            for l in 0..valid {
                let x = self.x[o][l];
                p.prev[l] = x;
                let out = if p.double { x.abs() } else { x };
                p.tau[l] = if out > p.barrier { t } else { f64::INFINITY };
            }
        }
        for (m, &o) in self.maxima.iter_mut().zip(&self.maximum_out) {
            for l in 0..valid {
                m[l] = self.x[o][l].abs();
            }
        }
        for (r, &o) in self.rainflow.iter_mut().zip(&self.rainflow_out) {
            for l in 0..valid {
                r.start(l, self.x[o][l]);
            }
        }
    }

    /// One step ended at `rows.times[slot]` with state `y` (`n` states); `t_prev` is the
    /// step start.
    ///
    /// Each statistic first tests all lanes at once (branch-free comparisons into a lane
    /// mask) and does its per-lane work only on the lanes the mask selects — a crossing, a
    /// first exit, a rainflow reversal — in increasing lane order, with the same arithmetic
    /// as a lane-by-lane loop, so the results are identical. Lanes past `valid` are masked
    /// out where they could touch shared counters; their own slots are never read.
    #[inline(always)]
    pub(super) fn step(&mut self, rows: &StepRows, slot: usize, t_prev: f64, y: &[f64], n: usize) {
        self.outputs(rows, slot, y, n);
        let t = rows.times[slot];
        let h = t - t_prev;
        let valid_mask = self.valid_mask;
        for (c, &o) in self.crossings.iter_mut().zip(&self.crossing_out) {
            let b = c.level;
            let x = &self.x[o];
            let mut mask = 0u32;
            for l in 0..LANES {
                mask |= u32::from((c.prev[l] <= b) != (x[l] <= b)) << l;
            }
            let mut mask = mask & valid_mask;
            while mask != 0 {
                let l = mask.trailing_zeros() as usize;
                mask &= mask - 1;
                let (x0, x) = (c.prev[l], x[l]);
                let tc = t_prev + (b - x0) / (x - x0) * h;
                let i = c.bin_of(tc);
                if i != c.cur[l] {
                    c.flush(l);
                    c.cur[l] = i;
                }
                if x > b {
                    c.n_up[l] += 1;
                } else {
                    c.n_down[l] += 1;
                }
            }
            c.prev = *x;
        }
        for (p, &o) in self.passages.iter_mut().zip(&self.passage_out) {
            let bar = p.barrier;
            let x = &self.x[o];
            let mut mask = 0u32;
            if p.double {
                for l in 0..LANES {
                    mask |= u32::from(p.tau[l] == f64::INFINITY && x[l].abs() > bar) << l;
                }
            } else {
                for l in 0..LANES {
                    mask |= u32::from(p.tau[l] == f64::INFINITY && x[l] > bar) << l;
                }
            }
            let mut mask = mask & valid_mask;
            while mask != 0 {
                let l = mask.trailing_zeros() as usize;
                mask &= mask - 1;
                let (x0, x) = (p.prev[l], x[l]);
                let b = if p.double { bar.copysign(x) } else { bar };
                p.tau[l] = t_prev + ((b - x0) / (x - x0)).clamp(0.0, 1.0) * h;
            }
            p.prev = *x;
        }
        for (m, &o) in self.maxima.iter_mut().zip(&self.maximum_out) {
            let x = &self.x[o];
            for l in 0..LANES {
                m[l] = m[l].max(x[l].abs());
            }
        }
        for (r, &o) in self.rainflow.iter_mut().zip(&self.rainflow_out) {
            let x = &self.x[o];
            // A lane continuing its run, `(x − pending)·dir > 0`, only moves its pending
            // extreme; every other lane with `x ≠ pending` (a first direction or a
            // reversal) takes the full update.
            let mut mask = 0u32;
            for l in 0..LANES {
                let (pend, dir) = (r.pending[l], r.dir[l]);
                let run = (x[l] - pend) * dir > 0.0;
                r.pending[l] = if run { x[l] } else { pend };
                mask |= u32::from(!run && x[l] != pend) << l;
            }
            let mut mask = mask & valid_mask;
            while mask != 0 {
                let l = mask.trailing_zeros() as usize;
                mask &= mask - 1;
                r.push(l, x[l]);
            }
        }
    }

    /// Ends every path: flushes the crossing counts and closes the rainflow residues.
    pub(super) fn end(&mut self) {
        let valid = self.valid;
        for c in &mut self.crossings {
            for l in 0..valid {
                c.flush(l);
            }
        }
        for r in &mut self.rainflow {
            for l in 0..valid {
                r.finish(l);
            }
        }
    }
}

impl super::MonteCarlo {
    /// Computes `stats` on every step of every path, in the same pass as the moments; the
    /// results are in [`Ensemble::path_statistics`](super::Ensemble::path_statistics). An
    /// empty set is the same as none (no cost).
    ///
    /// # Errors
    /// [`Error::NonFinite`] for a non-finite level, barrier or S–N parameter;
    /// [`Error::NonPositive`] for zero bins, a barrier `≤ 0` or S–N parameters `≤ 0`. Output
    /// indices are checked against the output map when the run starts
    /// ([`Error::OutOfRange`]).
    pub fn with_path_statistics(mut self, stats: PathStatistics) -> Result<Self> {
        stats.validate()?;
        self.path_stats = (!stats.is_empty()).then_some(stats);
        Ok(self)
    }

    /// The path statistics the run computes, if any.
    pub fn path_statistics(&self) -> Option<&PathStatistics> {
        self.path_stats.as_ref()
    }
}
