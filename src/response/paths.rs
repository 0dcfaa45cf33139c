//! Sample-path statistics as standalone, mergeable accumulators: level-crossing counts per
//! time bin, first-passage times, the largest `|x|` and rainflow fatigue damage.
//!
//! Every accumulator follows [`PathAccumulator`]: `begin_path`, `push(t, x)` per sample (no
//! allocation beyond the rainflow residue), `end_path`; shards of a run merge with
//! [`PathAccumulator::merge`] into exactly the accumulator of their union (paths of `self`
//! first, then those of `other`).

use super::fatigue::SnCurve;
use super::first_passage::Barrier;
use super::rainflow::Rainflow;
use crate::check;
use crate::error::{Error, Result};

/// A statistic accumulated sample by sample over many paths.
pub trait PathAccumulator {
    /// Starts a new path (discarding a path in progress).
    fn begin_path(&mut self);
    /// Adds the sample `x` at time `t` (times increasing within a path).
    fn push(&mut self, t: f64, x: f64);
    /// Ends the current path.
    fn end_path(&mut self);
    /// Whether a path is in progress.
    fn in_path(&self) -> bool;
    /// Merges the paths of `other` (ended paths only) after those of `self`.
    ///
    /// # Errors
    /// [`Error::Incompatible`] if the configurations differ or a path is in progress.
    fn merge(&mut self, other: &Self) -> Result<()>;

    /// Accumulates one whole path.
    ///
    /// # Errors
    /// [`Error::DimensionMismatch`] if `t` and `x` differ in length, [`Error::NonFinite`] for
    /// a non-finite sample, [`Error::NonPositive`] for times that do not increase.
    fn add_path(&mut self, t: &[f64], x: &[f64]) -> Result<()> {
        if t.len() != x.len() {
            return Err(Error::DimensionMismatch {
                what: "path samples x (one per time)",
                expected: (t.len(), 1),
                found: (x.len(), 1),
            });
        }
        for (i, (&ti, &xi)) in t.iter().zip(x).enumerate() {
            if !(ti.is_finite() && xi.is_finite()) {
                return Err(Error::NonFinite {
                    what: "path sample (t, x)",
                    row: i,
                    col: usize::from(ti.is_finite()),
                    value: if ti.is_finite() { xi } else { ti },
                });
            }
        }
        for w in t.windows(2) {
            if w[1] <= w[0] {
                return Err(Error::NonPositive {
                    what: "time step between path samples (times must increase)",
                    value: w[1] - w[0],
                });
            }
        }
        self.begin_path();
        for (&ti, &xi) in t.iter().zip(x) {
            self.push(ti, xi);
        }
        self.end_path();
        Ok(())
    }
}

fn ensure_mergeable(same: bool, busy: bool) -> Result<()> {
    if !same {
        return Err(Error::Incompatible {
            what: "path accumulators with different configurations",
            hint: "merge only accumulators built with the same level, barrier, bins or S–N curve",
        });
    }
    if busy {
        return Err(Error::Incompatible {
            what: "path accumulator with a path in progress",
            hint: "call end_path on both accumulators before merging",
        });
    }
    Ok(())
}

/// Uniform time bins `[t₀ + i w, t₀ + (i + 1) w)`, `i < count` (the last bin includes its end).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TimeBins {
    t0: f64,
    width: f64,
    count: usize,
}

impl TimeBins {
    /// `count` bins of `width` from `t0`.
    ///
    /// # Errors
    /// [`Error::NonFinite`] for `t0`, [`Error::NonPositive`] for a bad width or zero count,
    /// [`Error::OutOfRange`] for more than 10⁹ bins.
    pub fn new(t0: f64, width: f64, count: usize) -> Result<Self> {
        check::finite("first bin start t0", t0)?;
        check::positive("bin width", width)?;
        check::positive("number of bins", count as f64)?;
        check::count("number of bins", count)?;
        Ok(Self { t0, width, count })
    }

    /// Number of bins.
    pub fn count(&self) -> usize {
        self.count
    }

    /// Bin width.
    pub fn width(&self) -> f64 {
        self.width
    }

    /// End of bin `i`.
    pub fn end(&self, i: usize) -> f64 {
        self.t0 + (i + 1) as f64 * self.width
    }

    /// The bin holding time `t`, `None` outside.
    pub fn bin_of(&self, t: f64) -> Option<usize> {
        let u = (t - self.t0) / self.width;
        if u.is_nan() || u < 0.0 {
            return None;
        }
        let i = u.floor() as usize;
        if i < self.count {
            Some(i)
        } else if u <= self.count as f64 {
            Some(self.count - 1)
        } else {
            None
        }
    }
}

/// Up- and down-crossings of a level per time bin. A crossing between samples `(t₀, x₀)` and
/// `(t₁, x₁)` (`x₀ ≤ b < x₁` up, `x₀ > b ≥ x₁` down) is placed at the linearly interpolated
/// time; crossings outside the bins are not counted.
#[derive(Clone, Debug, PartialEq)]
pub struct CrossingCounter {
    level: f64,
    bins: TimeBins,
    up: Vec<u64>,
    down: Vec<u64>,
    paths: u64,
    prev: Option<(f64, f64)>,
    busy: bool,
}

impl CrossingCounter {
    /// A counter for level `b`.
    ///
    /// # Errors
    /// [`Error::NonFinite`] for a non-finite level.
    pub fn new(level: f64, bins: TimeBins) -> Result<Self> {
        check::finite("crossing level b", level)?;
        Ok(Self {
            level,
            bins,
            up: vec![0; bins.count],
            down: vec![0; bins.count],
            paths: 0,
            prev: None,
            busy: false,
        })
    }

    /// Up-crossing counts per bin (over all paths).
    pub fn up_counts(&self) -> &[u64] {
        &self.up
    }

    /// Down-crossing counts per bin.
    pub fn down_counts(&self) -> &[u64] {
        &self.down
    }

    /// Number of paths ended.
    pub fn paths(&self) -> u64 {
        self.paths
    }

    /// Mean up-crossing rate per bin: count / (paths · width).
    pub fn up_rate(&self) -> Vec<f64> {
        let d = self.paths.max(1) as f64 * self.bins.width;
        self.up.iter().map(|&c| c as f64 / d).collect()
    }

    /// Mean down-crossing rate per bin.
    pub fn down_rate(&self) -> Vec<f64> {
        let d = self.paths.max(1) as f64 * self.bins.width;
        self.down.iter().map(|&c| c as f64 / d).collect()
    }
}

impl PathAccumulator for CrossingCounter {
    fn begin_path(&mut self) {
        self.prev = None;
        self.busy = true;
    }

    fn push(&mut self, t: f64, x: f64) {
        let b = self.level;
        if let Some((t0, x0)) = self.prev
            && (x0 <= b) != (x <= b)
        {
            let tc = t0 + (b - x0) / (x - x0) * (t - t0);
            if let Some(i) = self.bins.bin_of(tc) {
                if x > b {
                    self.up[i] += 1;
                } else {
                    self.down[i] += 1;
                }
            }
        }
        self.prev = Some((t, x));
    }

    fn end_path(&mut self) {
        if self.busy {
            self.paths += 1;
        }
        self.prev = None;
        self.busy = false;
    }

    fn in_path(&self) -> bool {
        self.busy
    }

    fn merge(&mut self, other: &Self) -> Result<()> {
        ensure_mergeable(
            self.level == other.level && self.bins == other.bins,
            self.busy || other.busy,
        )?;
        for (a, b) in self.up.iter_mut().zip(&other.up) {
            *a += b;
        }
        for (a, b) in self.down.iter_mut().zip(&other.down) {
            *a += b;
        }
        self.paths += other.paths;
        Ok(())
    }
}

/// First-passage times of a barrier: per bin, the number of paths that first leave the safe
/// domain in it (a path starting outside fails at its first sample; the crossing time is
/// interpolated linearly between samples).
#[derive(Clone, Debug, PartialEq)]
pub struct FirstPassageCounter {
    barrier: Barrier,
    bins: TimeBins,
    first: Vec<u64>,
    outside: u64,
    paths: u64,
    prev: Option<(f64, f64)>,
    failed: bool,
    busy: bool,
}

impl FirstPassageCounter {
    /// A counter for `barrier`.
    ///
    /// # Errors
    /// [`Error::NonPositive`] for a barrier level that is not finite and `> 0`.
    pub fn new(barrier: Barrier, bins: TimeBins) -> Result<Self> {
        barrier.level()?;
        Ok(Self {
            barrier,
            bins,
            first: vec![0; bins.count],
            outside: 0,
            paths: 0,
            prev: None,
            failed: false,
            busy: false,
        })
    }

    /// Number of paths ended.
    pub fn paths(&self) -> u64 {
        self.paths
    }

    /// First passages per bin.
    pub fn counts(&self) -> &[u64] {
        &self.first
    }

    /// Empirical `P_f` at the end of each bin (first passages up to then over all paths).
    pub fn probability(&self) -> Vec<f64> {
        let n = self.paths.max(1) as f64;
        let mut acc = 0u64;
        self.first
            .iter()
            .map(|&c| {
                acc += c;
                acc as f64 / n
            })
            .collect()
    }
}

impl PathAccumulator for FirstPassageCounter {
    fn begin_path(&mut self) {
        self.prev = None;
        self.failed = false;
        self.busy = true;
    }

    fn push(&mut self, t: f64, x: f64) {
        if !self.failed && self.barrier.exceeded(x) {
            self.failed = true;
            let tc = match self.prev {
                None => t,
                Some((t0, x0)) => {
                    let b = match self.barrier {
                        Barrier::Single(b) => b,
                        Barrier::Double(b) => b.copysign(x),
                    };
                    t0 + (b - x0) / (x - x0) * (t - t0)
                }
            };
            match self.bins.bin_of(tc) {
                Some(i) => self.first[i] += 1,
                None => self.outside += 1,
            }
        }
        self.prev = Some((t, x));
    }

    fn end_path(&mut self) {
        if self.busy {
            self.paths += 1;
        }
        self.busy = false;
        self.failed = false;
        self.prev = None;
    }

    fn in_path(&self) -> bool {
        self.busy
    }

    fn merge(&mut self, other: &Self) -> Result<()> {
        ensure_mergeable(
            self.barrier == other.barrier && self.bins == other.bins,
            self.busy || other.busy,
        )?;
        for (a, b) in self.first.iter_mut().zip(&other.first) {
            *a += b;
        }
        self.outside += other.outside;
        self.paths += other.paths;
        Ok(())
    }
}

/// The largest `|x|` of every path (the sample of the extreme-value distribution).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MaxAbsRecorder {
    maxima: Vec<f64>,
    current: f64,
    busy: bool,
}

impl MaxAbsRecorder {
    /// An empty recorder.
    pub fn new() -> Self {
        Self::default()
    }

    /// The maxima of the ended paths, in order.
    pub fn maxima(&self) -> &[f64] {
        &self.maxima
    }

    /// Empirical `P(max |x| ≤ b)`.
    pub fn cdf(&self, b: f64) -> f64 {
        let n = self.maxima.len().max(1) as f64;
        self.maxima.iter().filter(|&&m| m <= b).count() as f64 / n
    }

    /// Sample mean of the maxima (0 without paths).
    pub fn mean(&self) -> f64 {
        mean(&self.maxima)
    }

    /// Sample standard deviation of the maxima (0 with fewer than two paths).
    pub fn std(&self) -> f64 {
        std(&self.maxima)
    }
}

fn mean(v: &[f64]) -> f64 {
    if v.is_empty() {
        0.0
    } else {
        v.iter().sum::<f64>() / v.len() as f64
    }
}

fn std(v: &[f64]) -> f64 {
    if v.len() < 2 {
        return 0.0;
    }
    let m = mean(v);
    (v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (v.len() - 1) as f64).sqrt()
}

impl PathAccumulator for MaxAbsRecorder {
    fn begin_path(&mut self) {
        self.current = 0.0;
        self.busy = true;
    }

    fn push(&mut self, _t: f64, x: f64) {
        self.current = self.current.max(x.abs());
    }

    fn end_path(&mut self) {
        if self.busy {
            self.maxima.push(self.current);
        }
        self.current = 0.0;
        self.busy = false;
    }

    fn in_path(&self) -> bool {
        self.busy
    }

    fn merge(&mut self, other: &Self) -> Result<()> {
        ensure_mergeable(true, self.busy || other.busy)?;
        self.maxima.extend_from_slice(&other.maxima);
        Ok(())
    }
}

/// Rainflow-counted Miner damage of every path (ASTM E1049-85, residue as half cycles).
#[derive(Clone, Debug)]
pub struct RainflowDamage {
    sn: SnCurve,
    counter: Rainflow,
    current: f64,
    damages: Vec<f64>,
    busy: bool,
}

impl PartialEq for RainflowDamage {
    fn eq(&self, other: &Self) -> bool {
        self.sn == other.sn && self.damages == other.damages && self.busy == other.busy
    }
}

impl RainflowDamage {
    /// An accumulator for the S–N curve `sn`.
    pub fn new(sn: SnCurve) -> Self {
        Self {
            sn,
            counter: Rainflow::new(),
            current: 0.0,
            damages: Vec::new(),
            busy: false,
        }
    }

    /// The damage of every ended path, in order.
    pub fn damages(&self) -> &[f64] {
        &self.damages
    }

    /// Mean damage per path.
    pub fn mean(&self) -> f64 {
        mean(&self.damages)
    }

    /// Standard error of the mean damage.
    pub fn std_error(&self) -> f64 {
        std(&self.damages) / (self.damages.len().max(1) as f64).sqrt()
    }
}

impl PathAccumulator for RainflowDamage {
    fn begin_path(&mut self) {
        self.counter.reset();
        self.current = 0.0;
        self.busy = true;
    }

    fn push(&mut self, _t: f64, x: f64) {
        let (sn, cur) = (&self.sn, &mut self.current);
        self.counter.push(x, &mut |c| *cur += c.damage(sn));
    }

    fn end_path(&mut self) {
        if self.busy {
            let (sn, cur) = (&self.sn, &mut self.current);
            self.counter.finish(&mut |c| *cur += c.damage(sn));
            self.damages.push(self.current);
        }
        self.busy = false;
    }

    fn in_path(&self) -> bool {
        self.busy
    }

    fn merge(&mut self, other: &Self) -> Result<()> {
        ensure_mergeable(self.sn == other.sn, self.busy || other.busy)?;
        self.damages.extend_from_slice(&other.damages);
        Ok(())
    }
}
