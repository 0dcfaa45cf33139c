//! ASTM E1049-85 rainflow counting (four-point form, streaming) and Miner damage.

use super::fatigue::SnCurve;
use crate::error::{Error, Result};

/// One counted cycle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cycle {
    /// Range `|peak − valley|` (twice the amplitude).
    pub range: f64,
    /// Mean `(peak + valley)/2`.
    pub mean: f64,
    /// 1 for a closed cycle, ½ for a half cycle of the residue.
    pub count: f64,
}

impl Cycle {
    /// Miner damage `count · (range/2)ᵏ / C` of the cycle (amplitude convention of
    /// [`SnCurve`]).
    pub fn damage(&self, sn: &SnCurve) -> f64 {
        self.count * sn.cycle_damage(0.5 * self.range)
    }
}

/// Streaming rainflow counter: extracts turning points sample by sample and closes cycles by
/// the four-point rule; [`finish`](Self::finish) counts the residue as half cycles (ASTM
/// E1049-85 §5.4.4 gives the same cycle table).
#[derive(Clone, Debug, Default)]
pub struct Rainflow {
    stack: Vec<f64>,
    pending: f64,
    dir: f64,
    started: bool,
}

impl Rainflow {
    /// An empty counter.
    pub fn new() -> Self {
        Self::default()
    }

    /// Discards the series in progress (keeps the storage).
    pub fn reset(&mut self) {
        self.stack.clear();
        self.started = false;
    }

    /// Whether no sample has been pushed since construction or the last
    /// [`finish`](Self::finish).
    pub fn is_empty(&self) -> bool {
        !self.started
    }

    /// Adds the next sample, passing every cycle it closes to `sink`.
    pub fn push(&mut self, x: f64, sink: &mut impl FnMut(Cycle)) {
        if !self.started {
            self.started = true;
            self.stack.clear();
            self.stack.push(x);
            self.pending = x;
            self.dir = 0.0;
            return;
        }
        if x == self.pending {
            return;
        }
        if self.dir == 0.0 {
            self.dir = (x - self.pending).signum();
            self.pending = x;
        } else if (x - self.pending) * self.dir > 0.0 {
            self.pending = x;
        } else {
            let tp = self.pending;
            self.turning_point(tp, sink);
            self.dir = -self.dir;
            self.pending = x;
        }
    }

    fn turning_point(&mut self, x: f64, sink: &mut impl FnMut(Cycle)) {
        self.stack.push(x);
        while self.stack.len() >= 4 {
            let l = self.stack.len();
            let (a, b, c, d) = (
                self.stack[l - 4],
                self.stack[l - 3],
                self.stack[l - 2],
                self.stack[l - 1],
            );
            let inner = (c - b).abs();
            if inner <= (b - a).abs() && inner <= (d - c).abs() {
                sink(Cycle {
                    range: inner,
                    mean: midpoint(b, c),
                    count: 1.0,
                });
                self.stack.truncate(l - 3);
                self.stack.push(d);
            } else {
                break;
            }
        }
    }

    /// Ends the series: the last sample is a turning point and the residue is counted as half
    /// cycles. The counter is then empty and ready for a new series.
    pub fn finish(&mut self, sink: &mut impl FnMut(Cycle)) {
        if !self.started {
            return;
        }
        if self.dir != 0.0 {
            let tp = self.pending;
            self.turning_point(tp, sink);
        }
        for w in self.stack.windows(2) {
            sink(Cycle {
                range: (w[1] - w[0]).abs(),
                mean: midpoint(w[0], w[1]),
                count: 0.5,
            });
        }
        self.stack.clear();
        self.started = false;
    }
}

/// `(a + b)/2` without overflow of the sum (for finite samples near `f64::MAX`).
#[inline]
fn midpoint(a: f64, b: f64) -> f64 {
    let s = a + b;
    if s.is_finite() {
        0.5 * s
    } else {
        0.5 * a + 0.5 * b
    }
}

/// All cycles of a finite series (closed cycles in the order they close, then the residue's
/// half cycles).
///
/// # Errors
/// [`Error::NonFinite`] for a non-finite sample.
pub fn rainflow(series: &[f64]) -> Result<Vec<Cycle>> {
    let mut out = Vec::new();
    let mut rf = Rainflow::new();
    for (i, &x) in series.iter().enumerate() {
        if !x.is_finite() {
            return Err(Error::NonFinite {
                what: "rainflow series",
                row: i,
                col: 0,
                value: x,
            });
        }
        rf.push(x, &mut |c| out.push(c));
    }
    rf.finish(&mut |c| out.push(c));
    Ok(out)
}

/// Miner damage `Σ nᵢ sᵢᵏ / C` of the rainflow cycles of a series (`sᵢ` the amplitudes).
///
/// # Errors
/// As [`rainflow`].
pub fn miner_damage(series: &[f64], sn: &SnCurve) -> Result<f64> {
    Ok(rainflow(series)?.iter().map(|c| c.damage(sn)).sum())
}
