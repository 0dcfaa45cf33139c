//! The frozen bandwidth `q(t)` of a time-varying system under a tolerance, for the
//! reliability recorder's [`Bandwidth::Frozen`](super::Bandwidth) requests.
//!
//! The frozen `q` at `t` is the stationary bandwidth `√(1 − λ₁²/(λ₀λ₂))` of the system frozen
//! at `t` ([`FrozenSpectra`]: a Lyapunov solve and an eigen-decomposition, about a dozen
//! Crank–Nicolson steps of the paper's vehicle). Recorded every few steps, one analysis per
//! record costs more than the propagation it observes. Between the system's breakpoints
//! `q(t)` is as smooth as `A(t)`, so the analyses are placed adaptively instead:
//!
//! * The time line is cut into panels `[a, b]`, none crossing a breakpoint of the system
//!   ([`LinearSystem::breakpoints`]). A panel is analysed at five equally spaced times
//!   `a, a + h/4, m = a + h/2, a + 3h/4, b`.
//! * The error estimate is that of the quadratic `P` through `a, m, b` at the quarter
//!   points, `e = maxᵢ max(|P(a + h/4) − qᵢ(a + h/4)|, |P(a + 3h/4) − qᵢ(a + 3h/4)|)` over the
//!   outputs. It sees both the odd and the even terms of the error (a midpoint test alone
//!   misses the cubic term at an inflection of `q`). A panel is accepted when `e ≤ τ`, the
//!   tolerance; `q` at a recorded time inside it is then the quadratic through the three
//!   nodes of its half, whose error is about `e/8` (half the width, third order).
//! * A rejected panel is halved: its nodes `a, a + h/4, m` are the new panel's `a, m, b`
//!   (two new analyses); where the error predicts a smaller width, `h · 0.9 (τ/e)^{1/3}`,
//!   that one. An accepted one sets the next width `h · min(4, 0.9 (τ/e)^{1/3})`. The first panel
//!   spans sixty-four record spacings.
//! * When the next recorded time lies beyond the width the tolerance allows (sparse records,
//!   or `q` varying fast), or beyond the next breakpoint, or an analysis ahead of it fails,
//!   the recorder analyses the system at the recorded time itself, exactly as with `τ = 0`;
//!   an error there is the record's error. Nothing is extrapolated.
//!
//! A constant system (and constant output map) is analysed once.

use super::spectral::FrozenSpectra;
use crate::error::Result;
use crate::system::{LinearSystem, OutputMap};
use faer::Mat;

/// The first panel's width in record spacings.
const FIRST_WIDTH: f64 = 64.0;

/// The largest growth of the width from one accepted panel to the next.
const MAX_GROWTH: f64 = 4.0;

/// `q` of every frozen output at one time.
struct Node {
    t: f64,
    q: Vec<f64>,
}

/// The frozen bandwidth of a set of outputs, interpolated between adaptively placed
/// analyses of the frozen system (see the [module docs](self)).
pub(crate) struct FrozenBandwidth {
    tolerance: f64,
    /// The distinct output indices with a frozen request.
    outputs: Vec<usize>,
    /// The system's breakpoints, sorted.
    breakpoints: Vec<f64>,
    constant: bool,
    /// `C(t)` storage and one row of it.
    c: Mat<f64>,
    row: Vec<f64>,
    /// The current panel: five nodes, or one analysed time.
    panel: Vec<Node>,
    /// Nodes of a rejected panel that the halved one reuses.
    spare: Vec<Node>,
    /// The width of the next panel (0 until two records have been seen).
    width: f64,
    /// `q` per output at [`Self::time`].
    values: Vec<f64>,
    time: Option<f64>,
    analyses: usize,
}

impl FrozenBandwidth {
    /// For `outputs` (indices into the output map, in any order, repeats allowed) under the
    /// absolute tolerance `tolerance` on `q` (0: an analysis at every recorded time), of
    /// `system`, whose output map has `output_dim` rows; `constant` if neither the system
    /// nor the map depends on time (one analysis).
    pub(crate) fn new<S: LinearSystem + ?Sized>(
        system: &S,
        output_dim: usize,
        outputs: impl IntoIterator<Item = usize>,
        tolerance: f64,
        constant: bool,
    ) -> Self {
        let mut outputs: Vec<usize> = outputs.into_iter().collect();
        outputs.sort_unstable();
        outputs.dedup();
        let mut breakpoints: Vec<f64> = system
            .breakpoints()
            .into_iter()
            .filter(|t| t.is_finite())
            .collect();
        breakpoints.sort_by(f64::total_cmp);
        let n = system.state_dim();
        Self {
            tolerance,
            values: vec![0.0; outputs.len()],
            outputs,
            breakpoints,
            constant,
            c: Mat::zeros(output_dim, n),
            row: vec![0.0; n],
            panel: Vec::with_capacity(5),
            spare: Vec::with_capacity(2),
            width: 0.0,
            time: None,
            analyses: 0,
        }
    }

    /// How many times the frozen system has been analysed.
    pub(crate) fn analyses(&self) -> usize {
        self.analyses
    }

    /// `q` of output `output` at the time of the last [`at`](Self::at).
    pub(crate) fn q(&self, output: usize) -> f64 {
        match self.outputs.binary_search(&output) {
            Ok(i) => self.values[i],
            Err(_) => unreachable!("q of an output without a frozen request"),
        }
    }

    /// Makes `q` at `t` available (times increasing; a repeated `t` is free).
    ///
    /// # Errors
    /// The errors of the frozen analysis at `t` (the system's evaluation, the stationary
    /// covariance, the eigen-decomposition, an output without a derivative) when the
    /// recorder analyses `t` itself.
    pub(crate) fn at<S, O>(&mut self, system: &S, outputs: &O, t: f64) -> Result<()>
    where
        S: LinearSystem + ?Sized,
        O: OutputMap + ?Sized,
    {
        if self.time == Some(t) || (self.constant && self.time.is_some()) {
            return Ok(());
        }
        if self.tolerance == 0.0 || self.constant {
            return self.exact(system, outputs, t);
        }
        loop {
            let Some(last) = self.panel.last() else {
                return self.exact(system, outputs, t);
            };
            let a = last.t;
            if t <= a {
                self.interpolate(t);
                return Ok(());
            }
            if self.width == 0.0 {
                // The second record: start from sixty-four record spacings.
                self.width = FIRST_WIDTH * (t - a);
            }
            let mut end = a + self.width;
            let next = self.breakpoints.partition_point(|&bp| bp <= a);
            if let Some(&bp) = self.breakpoints.get(next) {
                if bp <= t {
                    // A breakpoint before the record: no panel reaches it smoothly.
                    return self.exact(system, outputs, t);
                }
                end = end.min(bp);
            }
            if end <= t {
                // The record is beyond the width the tolerance allows: analyse it itself,
                // and let the width grow again slowly.
                self.width *= 1.25;
                return self.exact(system, outputs, t);
            }
            if !self.try_panel(system, outputs, end) {
                return self.exact(system, outputs, t);
            }
        }
    }

    /// Builds and tests the panel from the current panel's last node to `end`: accepted, it
    /// becomes the current panel; rejected, the start node stays as a one-node panel with
    /// at most half the width, its first nodes kept for the halved panel (the caller's loop
    /// tries again). `false` if an analysis ahead failed.
    fn try_panel<S, O>(&mut self, system: &S, outputs: &O, end: f64) -> bool
    where
        S: LinearSystem + ?Sized,
        O: OutputMap + ?Sized,
    {
        let Some(start) = self.panel.pop() else {
            return false;
        };
        self.panel.clear();
        let a = start.t;
        let h = end - a;
        let mut nodes = Vec::with_capacity(4);
        for f in [0.25, 0.5, 0.75, 1.0] {
            let t = if f == 1.0 { end } else { a + f * h };
            match self.analyse(system, outputs, t) {
                Ok(node) => nodes.push(node),
                Err(_) => {
                    self.spare.clear();
                    self.panel.push(start);
                    return false;
                }
            }
        }
        self.spare.clear();
        // The quadratic through a, m, b at the quarter points: (3, 6, −1)/8 and (−1, 6, 3)/8.
        let (q1, qm, q3, qb) = (&nodes[0].q, &nodes[1].q, &nodes[2].q, &nodes[3].q);
        let mut error: f64 = 0.0;
        for i in 0..start.q.len() {
            let (pa, pm, pb) = (start.q[i], qm[i], qb[i]);
            let p1 = (3.0 * pa + 6.0 * pm - pb) / 8.0;
            let p3 = (-pa + 6.0 * pm + 3.0 * pb) / 8.0;
            error = error.max((p1 - q1[i]).abs()).max((p3 - q3[i]).abs());
        }
        if error <= self.tolerance {
            let growth = if error == 0.0 {
                MAX_GROWTH
            } else {
                (0.9 * (self.tolerance / error).cbrt()).min(MAX_GROWTH)
            };
            self.width = h * growth;
            self.panel.push(start);
            self.panel.extend(nodes);
        } else {
            // Halved, or less where the error predicts it (third order): far beyond the
            // tolerance, the next records are analysed themselves until the width has grown
            // back to their spacing, instead of a rejected panel at every record.
            self.width = h * (0.9 * (self.tolerance / error).cbrt()).min(0.5);
            nodes.truncate(2);
            self.spare = nodes;
            self.panel.push(start);
        }
        true
    }

    /// The analysis of the frozen system at `t` becomes the current (one-node) panel and `q`.
    fn exact<S, O>(&mut self, system: &S, outputs: &O, t: f64) -> Result<()>
    where
        S: LinearSystem + ?Sized,
        O: OutputMap + ?Sized,
    {
        self.spare.clear();
        let node = self.analyse(system, outputs, t)?;
        self.values.copy_from_slice(&node.q);
        self.time = Some(t);
        self.panel.clear();
        self.panel.push(node);
        Ok(())
    }

    /// `q` of every output of the system frozen at `t` (a kept node of a rejected panel if
    /// it is at `t`).
    fn analyse<S, O>(&mut self, system: &S, outputs: &O, t: f64) -> Result<Node>
    where
        S: LinearSystem + ?Sized,
        O: OutputMap + ?Sized,
    {
        // The halved panel's times are the kept nodes' up to the rounding of `a + h/2`.
        if let Some(i) = self
            .spare
            .iter()
            .position(|n| (n.t - t).abs() <= 1e-12 * t.abs())
        {
            return Ok(self.spare.swap_remove(i));
        }
        self.analyses += 1;
        let spectra = FrozenSpectra::new(system, t)?;
        outputs.output_into(t, self.c.as_mut());
        let mut q = Vec::with_capacity(self.outputs.len());
        for &o in &self.outputs {
            for (j, r) in self.row.iter_mut().enumerate() {
                *r = self.c[(o, j)];
            }
            q.push(spectra.moments(&self.row)?.q());
        }
        Ok(Node { t, q })
    }

    /// `q` at `t` inside the current panel: the quadratic through the three nodes of its
    /// half, within `[0, 1]` (the nodes are; the interpolant is within the tolerance of values
    /// that are).
    fn interpolate(&mut self, t: f64) {
        self.time = Some(t);
        if self.panel.len() < 5 {
            if let Some(node) = self.panel.first() {
                self.values.copy_from_slice(&node.q);
            }
            return;
        }
        let half = if t <= self.panel[2].t { 0 } else { 2 };
        let [n0, n1, n2] = [
            &self.panel[half],
            &self.panel[half + 1],
            &self.panel[half + 2],
        ];
        let (a, m, b) = (n0.t, n1.t, n2.t);
        let la = (t - m) * (t - b) / ((a - m) * (a - b));
        let lm = (t - a) * (t - b) / ((m - a) * (m - b));
        let lb = (t - a) * (t - m) / ((b - a) * (b - m));
        for (i, v) in self.values.iter_mut().enumerate() {
            let q = la * n0.q[i] + lm * n1.q[i] + lb * n2.q[i];
            *v = q.clamp(0.0, 1.0);
        }
    }
}
