//! One call from a propagation to the reliability table: an observer that turns each recorded
//! covariance `K(t)` (and mean, when there is forcing) into `σ_x`, `ν⁺(b)`, the cumulative
//! `P_f(b)` by Poisson and Vanmarcke, and at the end `E[max |x|]` and the fatigue damage —
//! without storing `K(t)`.
//!
//! Per recorded time and request the recorder keeps only a [`ResponsePoint`] (five numbers
//! and `q`) and, with an S–N curve, the quasi-stationary spectral moments; the hazards are
//! integrated on the fly (trapezoidal rule), the extremes and damage are integrated over the
//! stored points when the run ends ([`ReliabilityRecorder::finish`]).
//!
//! Bandwidth: [`Bandwidth::Envelope`] takes the non-stationary `q(t) = √(1 − λ₁²/(λ₀λ₂))`
//! with `λ₁ = c C d₁ᵀ` from the pre-envelope covariance `C(t)` ([`PreEnvelope`], advanced
//! between recorded times, shared by every request) and `λ₀ = σ_x²`, `λ₂ = σ_ẋ²` from `K(t)`;
//! [`Bandwidth::Frozen`] the stationary `q` of the system frozen at `t` (a Lyapunov solve and
//! an eigen-decomposition per analysis, shared by all requests, once for a constant system,
//! interpolated between adaptively placed analyses within [`FROZEN_BANDWIDTH_TOLERANCE`] for
//! a time-varying one; it ignores the build-up: from rest `q(t)` is larger while the
//! response builds up); [`Bandwidth::FrozenWithin`] the same under a tolerance of the
//! caller's (0: one analysis at every recorded time);
//! [`Bandwidth::Fixed`] a given value.
//!
//! Under [`Bandwidth::Envelope`] `q(t)` mixes the caller's `K(t)` with the recorder's own
//! `C(t)`, which is meaningful only when both describe one process: the same system from the
//! same start. The recorder does not trust this; it propagates its own covariance beside `C`
//! (exponential steps of at most `max_step`, from `0` or from the stationary covariance at
//! the first recorded time) and at every record checks the caller's `λ₀ = c K cᵀ` and
//! `λ₂ = d₁ K d₁ᵀ` against it (relative [`ENVELOPE_VARIANCE_TOLERANCE`], looser in the
//! first records from rest, where any second-order scheme is off by `O((h/t)²)`), and then
//! Cauchy–Schwarz `λ₁² ≤ λ₀λ₂` (exact for true moments) up to the discretization allowance
//! this leaves. Beyond either it returns [`Error::InconsistentCovariance`] instead of a
//! clamped `q`. Why check rather than use the own `K` for everything: the caller's `K` is
//! the run's answer (its `σ_x` is in the table, from the scheme and step the caller chose),
//! and a Cauchy–Schwarz test alone would miss a wrong `K` that keeps `λ₁² ≤ λ₀λ₂` (any `K`
//! too large); the comparison catches both at the cost of one covariance propagation
//! beside the pre-envelope one.
//!
//! Fatigue uses the non-stationary `λ₀ = σ_x²`,
//! `λ₂ = σ_ẋ²`, `λ₄ = σ_ẍ²` with `λ₁ = √(λ₀λ₂(1 − q²))`. These are the moments of a spectrum
//! only if `α₂ = λ₂/√(λ₀λ₄) ≤ α₁ = λ₁/√(λ₀λ₂)`; while the response builds up from rest they
//! may not be (the paper's vehicle recorded every 10 ms: `α₂` up to 1.46 in the first 40 ms).
//! There Dirlik and Tovo–Benasciutti are undefined: the recorder takes the narrow-band rate
//! at those times and reports how many there were and how much of the damage they carry
//! ([`ReliabilityResult::damage_fallback`]) — it does not alter `λ₄` to make them
//! admissible.
//!
//! Cost: after the first record, recording allocates nothing (with
//! [`reserve`](ReliabilityRecorder::reserve) for the table; [`Bandwidth::Frozen`] of a
//! time-varying system excepted); the output rows of a time-varying system are refreshed in
//! place.

use super::crossing::{CrossingMoments, up_crossing_rate};
use super::envelope::{ENVELOPE_RATIO_ALLOWANCE, Site, bandwidth};
use super::extremes::{ExtremeStats, max_abs_stats_both};
use super::fatigue::{SnCurve, alphas, dirlik, narrow_band, tovo_benasciutti_factor};
use super::first_passage::{Barrier, Method, ResponsePoint, Start, first_passage, hazards};
use super::frozen_bandwidth::FrozenBandwidth;
use super::moments::variance;
use super::moments::{OutputRows, RowsWorkspace};
use super::pre_envelope::{EnvelopeStart, PreEnvelope};
use super::spectral::SpectralMoments;
use crate::check;
use crate::covariance::{CovarianceSolver, Exponential, stationary_covariance};
use crate::error::{Error, Result};
use crate::system::{LinearSystem, OutputMap};
use faer::{Mat, MatRef};
use std::io::Write;

/// How the recorder obtains the bandwidth `q(t)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Bandwidth {
    /// A fixed `q ∈ [0, 1]`.
    Fixed(f64),
    /// The stationary `q` of the system frozen at each recorded time, within
    /// [`FROZEN_BANDWIDTH_TOLERANCE`]: [`FrozenWithin`](Self::FrozenWithin) with that
    /// tolerance.
    Frozen,
    /// The stationary `q` of the system frozen at each recorded time, interpolated (piecewise
    /// quadratic) between analyses placed so that each panel's estimated interpolation error
    /// is at most this absolute tolerance on `q` (`≥ 0`; 0: one analysis at every recorded
    /// time). Panels end at the system's breakpoints; a recorded time the tolerance does not
    /// let a panel reach is analysed itself. Requests sharing a recorder share the analyses,
    /// under the smallest of their tolerances.
    FrozenWithin(f64),
    /// The non-stationary `q(t)` from the pre-envelope covariance ([`PreEnvelope`]), advanced
    /// in steps of at most `max_step` over runs of up to `horizon` seconds. The recorded `K`
    /// must be the covariance of the same system from the same start (rest, or stationary
    /// at the first recorded time); it is checked (see [`ReliabilityRecorder::record`]):
    /// the recorder propagates its own covariance beside the pre-envelope one and compares.
    /// It checks rather than replaces `K` because the caller's `K` is the run's answer (the
    /// table's `σ_x`, from the caller's scheme and step), and checks more than Cauchy–Schwarz
    /// because `λ₁² ≤ λ₀λ₂` alone misses a `K` too large by any factor.
    Envelope {
        /// Largest step of the pre-envelope propagation.
        max_step: f64,
        /// Longest run (sets the slowest rate of the memory kernel).
        horizon: f64,
    },
}

/// What to compute for one output.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReliabilityRequest {
    /// The output row index.
    pub output: usize,
    /// The level of the up-crossing rate `ν⁺(b)`.
    pub level: f64,
    /// The barrier of the first-passage probability.
    pub barrier: Barrier,
    /// Rest or stationary start.
    pub start: Start,
    /// The bandwidth rule.
    pub bandwidth: Bandwidth,
    /// The S–N curve for fatigue damage (none: no damage).
    pub sn: Option<SnCurve>,
}

impl ReliabilityRequest {
    /// Output `output`, up-crossings of `level`, first passage of `barrier`; from rest,
    /// frozen bandwidth, no fatigue.
    pub fn new(output: usize, level: f64, barrier: Barrier) -> Self {
        Self {
            output,
            level,
            barrier,
            start: Start::Rest,
            bandwidth: Bandwidth::Frozen,
            sn: None,
        }
    }

    /// Sets the start.
    pub fn with_start(mut self, start: Start) -> Self {
        self.start = start;
        self
    }

    /// Sets the bandwidth rule.
    pub fn with_bandwidth(mut self, bandwidth: Bandwidth) -> Self {
        self.bandwidth = bandwidth;
        self
    }

    /// Adds fatigue damage for the S–N curve `sn`.
    pub fn with_fatigue(mut self, sn: SnCurve) -> Self {
        self.sn = Some(sn);
        self
    }
}

/// What one record computes for one request before anything is stored.
struct Pending {
    point: ResponsePoint,
    hazard: [f64; 2],
    l0: [f64; 2],
    spectrum: Option<DamagePoint>,
    up_rate: f64,
    sigma: f64,
    mean: f64,
}

struct State {
    req: ReliabilityRequest,
    points: Vec<ResponsePoint>,
    spectra: Vec<DamagePoint>,
    /// `L₀` per method (Poisson, Vanmarcke) and the running hazard integrals.
    l0: [f64; 2],
    integral: [f64; 2],
    hazard: [f64; 2],
    rows: Option<OutputRows>,
}

/// The rows of the time table of one request.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ReliabilitySeries {
    /// Recorded times.
    pub t: Vec<f64>,
    /// `σ_x(t)`.
    pub sigma: Vec<f64>,
    /// Mean `m(t)`.
    pub mean: Vec<f64>,
    /// `ν⁺(b, t)`.
    pub up_rate: Vec<f64>,
    /// Cumulative `P_f(t)`, Poisson.
    pub pf_poisson: Vec<f64>,
    /// Cumulative `P_f(t)`, Vanmarcke.
    pub pf_vanmarcke: Vec<f64>,
    /// The bandwidth `q(t)` used.
    pub q: Vec<f64>,
}

/// The results of one request.
#[derive(Clone, Debug, PartialEq)]
pub struct ReliabilityResult {
    /// The request.
    pub request: ReliabilityRequest,
    /// The table over time.
    pub series: ReliabilitySeries,
    /// `E[max |x|]` and its standard deviation over the run, Poisson.
    pub max_poisson: ExtremeStats,
    /// The same, Vanmarcke.
    pub max_vanmarcke: ExtremeStats,
    /// Damage over the run per method (narrow-band, Dirlik, Tovo–Benasciutti); `None`
    /// without an S–N curve or where the method needs an infinite `λ₄`.
    pub damage: [Option<f64>; 3],
    /// The recorded times at which the quasi-stationary moments are not the moments of any
    /// spectrum (`α₂ = λ₂/√(λ₀λ₄) > α₁ = λ₁/√(λ₀λ₂)`, which includes `λ₂² > λ₀λ₄`; typical
    /// of the first records of a run from rest, where `K(t)` is far from stationary): Dirlik
    /// and Tovo–Benasciutti are undefined there and take the narrow-band rate (their limit
    /// `α₁ = α₂ = 1`, an upper bound of both for the usual `k ≥ 2`).
    pub damage_fallback_times: usize,
    /// The part of each [`damage`](Self::damage) integrated next to those times (the
    /// trapezoidal halves of the intervals that touch them); 0 for narrow-band, which needs
    /// only `λ₀, λ₂`. A share that matters says the quasi-stationary damage is not to be
    /// trusted for that run (record less densely at the start, or start from a stationary
    /// covariance).
    pub damage_fallback: [Option<f64>; 3],
}

/// The quasi-stationary moments of one recorded time for the damage: `λ₀, λ₁, λ₂` (always a
/// valid narrow-band input), `λ₄` (`None`: infinite) and whether all four are the moments of
/// a spectrum.
#[derive(Clone, Copy)]
struct DamagePoint {
    moments: SpectralMoments,
    l4: Option<f64>,
    spectral: bool,
}

impl DamagePoint {
    /// `λ₀ = σ_x²`, `λ₂ = σ_ẋ²`, `λ₁ = √(λ₀λ₂(1 − q²))`, `λ₄ = σ_ẍ²`: spectral when
    /// `α₂ ≤ α₁` (Hölder: `λ₂³ ≤ λ₁²λ₄` for any spectrum; with `α₁ ≤ 1` it gives
    /// `λ₂² ≤ λ₀λ₄`) to within `10⁻¹²` relative.
    fn new(l0: f64, l2: f64, q: f64, l4: Option<f64>) -> Result<Self> {
        // q ∈ [0, 1], so the factor is ≥ 0; square roots of each factor, so that no product
        // of moments over- or underflows.
        let l1 = l0.sqrt() * l2.sqrt() * (1.0 - q * q).sqrt();
        let moments = SpectralMoments::new(l0, l1, l2, None)?;
        let spectral = match l4 {
            Some(l4) if l0 > 0.0 && l2 > 0.0 => {
                // α₂ = ∞ for λ₄ = 0 (a variance zero to round-off while λ₂ > 0): not spectral.
                let (a1, a2) = alphas(&moments, l4);
                a2 <= a1 * (1.0 + 1e-12)
            }
            // A deterministic instant (its rate is 0) or an infinite λ₄ (the methods that
            // need it are not available for the run).
            _ => true,
        };
        Ok(Self {
            moments,
            l4,
            spectral,
        })
    }

    /// The damage rates `[narrow band, Dirlik, Tovo–Benasciutti]` at this time, each with
    /// whether it is the narrow-band fallback; `None` for a method that needs an infinite
    /// `λ₄`. The narrow-band rate is computed once (Tovo–Benasciutti is a factor on it).
    fn rates(&self, sn: &SnCurve) -> Result<DamageRates> {
        let m = &self.moments;
        if m.l0 == 0.0 || m.l2 == 0.0 {
            return Ok([Some((0.0, false)); 3]);
        }
        let nb = narrow_band(m, sn)?;
        let Some(l4) = self.l4 else {
            return Ok([Some((nb, false)), None, None]);
        };
        if !self.spectral {
            return Ok([Some((nb, false)), Some((nb, true)), Some((nb, true))]);
        }
        let full = SpectralMoments::new(m.l0, m.l1, m.l2, Some(l4))?;
        let dk = dirlik(&full, sn)?;
        let tb = tovo_benasciutti_factor(&full, sn)? * nb;
        if !(dk.is_finite() && dk >= 0.0 && tb.is_finite() && tb >= 0.0) {
            return Err(Error::InvalidModel {
                what: "quasi-stationary fatigue damage rate (not finite or negative for spectral moments)",
                hint: "the moments are at the edge of the method's range (α₁ = α₂); use the narrow-band damage for this output",
            });
        }
        Ok([Some((nb, false)), Some((dk, false)), Some((tb, false))])
    }
}

/// Per method `[narrow band, Dirlik, Tovo–Benasciutti]`: the rate and whether it is the
/// narrow-band fallback, `None` where the method is unavailable.
type DamageRates = [Option<(f64, bool)>; 3];

/// The table of a run, one [`ReliabilityResult`] per request.
#[derive(Clone, Debug, PartialEq)]
pub struct ReliabilityTable {
    /// In request order.
    pub results: Vec<ReliabilityResult>,
    /// How many times the frozen system was analysed for the [`Bandwidth::Frozen`] and
    /// [`Bandwidth::FrozenWithin`] requests (0 without them).
    pub frozen_analyses: usize,
}

/// The absolute tolerance on `q` of [`Bandwidth::Frozen`] (see
/// [`Bandwidth::FrozenWithin`]). Vanmarcke's hazard moves by at most about `1.2 δq/q`
/// relative for an error `δq`, far below the approximation's own error.
pub const FROZEN_BANDWIDTH_TOLERANCE: f64 = 1e-4;

impl ReliabilityTable {
    /// Writes the table over time as CSV, one line per (request, time):
    /// `request,output,t,sigma,mean,up_rate,pf_poisson,pf_vanmarcke,q`.
    ///
    /// # Errors
    /// The writer's I/O error.
    pub fn write_csv<W: Write>(&self, mut w: W) -> std::io::Result<()> {
        writeln!(
            w,
            "request,output,t,sigma,mean,up_rate,pf_poisson,pf_vanmarcke,q"
        )?;
        for (i, r) in self.results.iter().enumerate() {
            let s = &r.series;
            for j in 0..s.t.len() {
                writeln!(
                    w,
                    "{i},{},{},{:e},{:e},{:e},{:e},{:e},{:e}",
                    r.request.output,
                    s.t[j],
                    s.sigma[j],
                    s.mean[j],
                    s.up_rate[j],
                    s.pf_poisson[j],
                    s.pf_vanmarcke[j],
                    s.q[j]
                )?;
            }
        }
        Ok(())
    }

    /// Writes the run summary as CSV, one line per request:
    /// `request,output,max_poisson,max_vanmarcke,damage_nb,damage_dirlik,damage_tb,damage_fallback_times`
    /// (empty fields where a damage is not available; the last column is
    /// [`ReliabilityResult::damage_fallback_times`]).
    ///
    /// # Errors
    /// The writer's I/O error.
    pub fn write_summary_csv<W: Write>(&self, mut w: W) -> std::io::Result<()> {
        writeln!(
            w,
            "request,output,max_poisson,max_vanmarcke,damage_nb,damage_dirlik,damage_tb,damage_fallback_times"
        )?;
        let f = |d: Option<f64>| d.map_or(String::new(), |v| format!("{v:e}"));
        for (i, r) in self.results.iter().enumerate() {
            writeln!(
                w,
                "{i},{},{:e},{:e},{},{},{},{}",
                r.request.output,
                r.max_poisson.mean,
                r.max_vanmarcke.mean,
                f(r.damage[0]),
                f(r.damage[1]),
                f(r.damage[2]),
                r.damage_fallback_times
            )?;
        }
        Ok(())
    }
}

/// An observer for [`covariance::propagate`](crate::covariance::propagate) (or any loop that
/// has `K(t)`) computing the reliability table on the fly.
///
/// ```
/// use randvib::faer::{mat, Mat};
/// use randvib::covariance::{propagate, Exponential};
/// use randvib::time::{Schedule, TimeGrid};
/// use randvib::response::{Barrier, ReliabilityRecorder, ReliabilityRequest, SnCurve};
/// use randvib::StateSpace;
/// let sys = StateSpace::new(mat![[0.0, 1.0], [-4.0, -0.2]], mat![[0.0], [1.0]],
///                           mat![[2.0 * std::f64::consts::PI]])?;
/// let c = mat![[1.0, 0.0]];
/// let req = ReliabilityRequest::new(0, 1.0, Barrier::Double(1.5))
///     .with_fatigue(SnCurve::new(3.0, 1.0)?);
/// let mut rec = ReliabilityRecorder::new(&sys, &c, vec![req])?;
/// let grid = TimeGrid::new(0.0, 0.01, 1000)?;
/// let mut k = Mat::<f64>::zeros(2, 2);
/// propagate(&sys, &mut Exponential::new(&sys)?, &grid, k.as_mut(),
///           &Schedule::EverySteps(10), rec.observer())?;
/// let table = rec.finish()?;
/// let r = &table.results[0];
/// assert!(r.series.pf_vanmarcke.last().unwrap() < r.series.pf_poisson.last().unwrap());
/// assert!(r.damage[0].unwrap() > 0.0);
/// # Ok::<(), randvib::Error>(())
/// ```
pub struct ReliabilityRecorder<'a, S: ?Sized, O: ?Sized> {
    system: &'a S,
    outputs: &'a O,
    states: Vec<State>,
    series: Vec<ReliabilitySeries>,
    error: Option<Error>,
    constant: bool,
    /// Pre-envelope covariances (with the recorder's own covariance) from rest and from a
    /// stationary start, made at the first record that needs one.
    envelopes: [Option<EnvelopeSlot>; 2],
    /// The system evaluations behind the output rows, shared by the requests: one per
    /// recorded time, not one per request.
    ws: Option<RowsWorkspace>,
    /// The frozen bandwidth of the [`Bandwidth::Frozen`] and [`Bandwidth::FrozenWithin`]
    /// requests, shared by them.
    frozen: Option<FrozenBandwidth>,
    /// One record's results per request, stored once all of them succeeded (capacity kept).
    pending: Vec<Pending>,
}

impl<'a, S, O> ReliabilityRecorder<'a, S, O>
where
    S: LinearSystem + ?Sized,
    O: OutputMap + ?Sized,
{
    /// A recorder for `requests` on outputs of `outputs` of `system`.
    ///
    /// # Errors
    /// [`Error::NonFinite`] for a non-finite level; [`Error::NonPositive`] for a bad
    /// barrier; [`Error::OutOfRange`] for an output index beyond the map or a fixed `q`
    /// outside `[0, 1]`; [`Error::DimensionMismatch`] if the map does not act on the state;
    /// for [`Bandwidth::Envelope`], [`Error::NonPositive`] or [`Error::NonFinite`] for a bad
    /// `max_step` or `horizon`.
    pub fn new(system: &'a S, outputs: &'a O, requests: Vec<ReliabilityRequest>) -> Result<Self> {
        crate::system::output_columns("output map C", outputs, system.state_dim())?;
        let mut states = Vec::with_capacity(requests.len());
        for req in requests {
            check::finite("crossing level b", req.level)?;
            req.barrier.level()?;
            if req.output >= outputs.output_dim() {
                return Err(Error::OutOfRange {
                    what: "reliability request output index",
                    value: req.output as f64,
                    min: 0.0,
                    max: outputs.output_dim() as f64 - 1.0,
                });
            }
            if let Bandwidth::Fixed(q) = req.bandwidth
                && !(0.0..=1.0).contains(&q)
            {
                return Err(Error::OutOfRange {
                    what: "fixed bandwidth q",
                    value: q,
                    min: 0.0,
                    max: 1.0,
                });
            }
            if let Bandwidth::FrozenWithin(tol) = req.bandwidth {
                check::non_negative("frozen bandwidth tolerance", tol)?;
            }
            if let Bandwidth::Envelope { max_step, horizon } = req.bandwidth {
                check::finite("envelope max_step", max_step)?;
                check::positive("envelope max_step", max_step)?;
                check::finite("envelope horizon", horizon)?;
                check::positive("envelope horizon", horizon)?;
            }
            states.push(State {
                req,
                points: Vec::new(),
                spectra: Vec::new(),
                l0: [1.0; 2],
                integral: [0.0; 2],
                hazard: [0.0; 2],
                rows: None,
            });
        }
        let n = states.len();
        let constant = system.is_time_invariant() && outputs.is_output_constant();
        let tolerance = states
            .iter()
            .filter_map(|st| frozen_tolerance(st.req.bandwidth))
            .reduce(f64::min);
        let frozen = tolerance.map(|tol| {
            FrozenBandwidth::new(
                system,
                outputs.output_dim(),
                states
                    .iter()
                    .filter(|st| frozen_tolerance(st.req.bandwidth).is_some())
                    .map(|st| st.req.output),
                tol,
                constant,
            )
        });
        Ok(Self {
            system,
            outputs,
            states,
            series: vec![ReliabilitySeries::default(); n],
            error: None,
            constant,
            envelopes: [None, None],
            frozen,
            ws: None,
            pending: Vec::with_capacity(n),
        })
    }

    /// Reserves room for `records` more recorded times, so that recording allocates nothing.
    pub fn reserve(&mut self, records: usize) {
        for (st, ser) in self.states.iter_mut().zip(&mut self.series) {
            st.points.reserve(records);
            if st.req.sn.is_some() {
                st.spectra.reserve(records);
            }
            for v in [
                &mut ser.t,
                &mut ser.sigma,
                &mut ser.mean,
                &mut ser.up_rate,
                &mut ser.pf_poisson,
                &mut ser.pf_vanmarcke,
                &mut ser.q,
            ] {
                v.reserve(records);
            }
        }
    }

    /// Records the zero-mean covariance `k` at time `t` (times increasing).
    ///
    /// # Errors
    /// [`Error::NonPositive`] for a non-increasing time, [`Error::NoDerivative`] for an
    /// output without a derivative, the errors of [`OutputRows::new`] and, with
    /// [`Bandwidth::Frozen`], of [`spectral_moments`](super::spectral_moments). With [`Bandwidth::Envelope`]:
    /// [`Error::InconsistentCovariance`] if `k` does not belong to the system and start of
    /// the pre-envelope covariance — an output variance `λ₀` or `λ₂` differing from the
    /// system's own by more than [`ENVELOPE_VARIANCE_TOLERANCE`] plus
    /// `min(1, (Δ/(t − t₀))²)` relative (`Δ` the shortest span between recorded times), or
    /// `λ₁²/(λ₀λ₂)` above 1 by more than twice that allowance plus
    /// [`ENVELOPE_RATIO_ALLOWANCE`](super::ENVELOPE_RATIO_ALLOWANCE); the errors of the
    /// pre-envelope and the own covariance propagation.
    pub fn record(&mut self, t: f64, k: MatRef<'_, f64>) -> Result<()> {
        self.record_with_mean(t, k, None)
    }

    /// Records covariance `k` and state mean `mean_y` at time `t`.
    ///
    /// # Errors
    /// As [`record`](Self::record), and [`Error::DimensionMismatch`] for a mean of the
    /// wrong length.
    pub fn record_with_mean(
        &mut self,
        t: f64,
        k: MatRef<'_, f64>,
        mean_y: Option<&[f64]>,
    ) -> Result<()> {
        if !self.constant && self.ws.is_none() {
            self.ws = Some(RowsWorkspace::new(self.system, self.outputs)?);
        }
        // Everything that can fail is computed for every request first; only then is
        // anything stored, so that an error leaves every request's history as it was (a
        // later record goes on from the same state for all of them).
        self.pending.clear();
        for st in self.states.iter_mut() {
            if let Some(prev) = st.points.last()
                && t <= prev.t
            {
                return Err(Error::NonPositive {
                    what: "time step between recorded times (times must increase)",
                    value: t - prev.t,
                });
            }
            match &mut st.rows {
                None => {
                    st.rows = Some(OutputRows::new(
                        self.system,
                        self.outputs,
                        st.req.output,
                        t,
                    )?);
                }
                Some(rows) => {
                    if let Some(ws) = &mut self.ws {
                        rows.refresh(self.system, self.outputs, st.req.output, t, ws)?;
                    }
                }
            }
            let rows = match &st.rows {
                Some(rows) => rows,
                None => unreachable!("rows set above"),
            };
            let m = rows.moments(k)?;
            let (mean, mean_rate) = match mean_y {
                Some(my) => rows.mean(my)?,
                None => (0.0, 0.0),
            };
            let cm = CrossingMoments::with_mean(&m, mean, mean_rate);
            let q = match st.req.bandwidth {
                Bandwidth::Fixed(q) => q,
                Bandwidth::Frozen | Bandwidth::FrozenWithin(_) => match &mut self.frozen {
                    // Shared by every frozen request: the first one at `t` does the work.
                    Some(frozen) => {
                        frozen.at(self.system, self.outputs, t)?;
                        frozen.q(st.req.output)
                    }
                    None => unreachable!("a frozen request has the shared frozen bandwidth"),
                },
                Bandwidth::Envelope { max_step, horizon } => {
                    let slot = usize::from(st.req.start == Start::Stationary);
                    let env = match &mut self.envelopes[slot] {
                        Some(env) => env,
                        empty => empty.insert(EnvelopeSlot::new(
                            self.system,
                            t,
                            horizon,
                            max_step,
                            slot == 1,
                        )?),
                    };
                    env.advance(self.system, t)?;
                    let d1 = rows.d1.as_ref().map_err(Clone::clone)?;
                    env.bandwidth(&m, &rows.c, d1, st.req.output, t)?
                }
            };
            let p = ResponsePoint::new(t, cm, q)?;
            let hazard = hazards(&p, st.req.barrier)?;
            let mut l0 = st.l0;
            if st.points.is_empty() {
                // `L₀` (from rest: 0 only for a mean already beyond the barrier).
                for (i, method) in [Method::Poisson, Method::Vanmarcke].iter().enumerate() {
                    l0[i] = 1.0 - first_passage(&[p], st.req.barrier, *method, st.start())?[0];
                }
            }
            let spectrum = match st.req.sn {
                Some(_) => Some(DamagePoint::new(
                    m.sigma_x * m.sigma_x,
                    m.sigma_dx * m.sigma_dx,
                    q,
                    m.sigma_ddx.map(|s| s * s),
                )?),
                None => None,
            };
            let up_rate = up_crossing_rate(&cm, st.req.level)?;
            self.pending.push(Pending {
                point: p,
                hazard,
                l0,
                spectrum,
                up_rate,
                sigma: m.sigma_x,
                mean,
            });
        }
        for ((st, ser), pen) in self
            .states
            .iter_mut()
            .zip(&mut self.series)
            .zip(self.pending.drain(..))
        {
            if let Some(prev) = st.points.last() {
                let dt = t - prev.t;
                for i in 0..2 {
                    st.integral[i] += 0.5 * (st.hazard[i] + pen.hazard[i]) * dt;
                }
            }
            st.l0 = pen.l0;
            st.hazard = pen.hazard;
            if let Some(sp) = pen.spectrum {
                st.spectra.push(sp);
            }
            st.points.push(pen.point);
            let pf = |i: usize| 1.0 - st.l0[i] * (-st.integral[i]).exp();
            ser.t.push(t);
            ser.sigma.push(pen.sigma);
            ser.mean.push(pen.mean);
            ser.up_rate.push(pen.up_rate);
            ser.pf_poisson.push(pf(0));
            ser.pf_vanmarcke.push(pf(1));
            ser.q.push(pen.point.q);
        }
        Ok(())
    }

    /// An observer `(index, t, K)` for [`covariance::propagate`](crate::covariance::propagate);
    /// the first error is kept and returned by [`finish`](Self::finish).
    pub fn observer(&mut self) -> impl FnMut(usize, f64, MatRef<'_, f64>) + '_ {
        move |_i, t, k| {
            if self.error.is_none()
                && let Err(e) = self.record(t, k)
            {
                self.error = Some(e);
            }
        }
    }

    /// Ends the run: integrates the extremes and damage over the recorded points.
    ///
    /// # Errors
    /// The first error met while recording; [`Error::InvalidModel`] if nothing was recorded.
    pub fn finish(self) -> Result<ReliabilityTable> {
        if let Some(e) = self.error {
            return Err(e);
        }
        let frozen_analyses = self.frozen.as_ref().map_or(0, FrozenBandwidth::analyses);
        let mut results = Vec::with_capacity(self.states.len());
        for (st, series) in self.states.into_iter().zip(self.series) {
            let start = st.start();
            let [max_poisson, max_vanmarcke] = max_abs_stats_both(&st.points, start)?;
            let mut damage = [None; 3];
            let mut damage_fallback = [None; 3];
            let damage_fallback_times = st.spectra.iter().filter(|p| !p.spectral).count();
            if let Some(sn) = st.req.sn {
                for (i, part) in integrate_damage(&st.points, &st.spectra, &sn)?
                    .into_iter()
                    .enumerate()
                {
                    if let Some((total, fallback)) = part {
                        damage[i] = Some(total);
                        damage_fallback[i] = Some(fallback);
                    }
                }
            }
            results.push(ReliabilityResult {
                request: st.req,
                series,
                max_poisson,
                max_vanmarcke,
                damage,
                damage_fallback_times,
                damage_fallback,
            });
        }
        Ok(ReliabilityTable {
            results,
            frozen_analyses,
        })
    }
}

/// The tolerance of a frozen bandwidth rule, `None` for the others.
fn frozen_tolerance(bandwidth: Bandwidth) -> Option<f64> {
    match bandwidth {
        Bandwidth::Frozen => Some(FROZEN_BANDWIDTH_TOLERANCE),
        Bandwidth::FrozenWithin(tol) => Some(tol),
        _ => None,
    }
}

impl State {
    fn start(&self) -> Start {
        self.req.start
    }
}

/// `∫ d(t) dt` (trapezoidal) and the part of it from the fallback times (see
/// [`ReliabilityResult::damage_fallback`]) of `[narrow band, Dirlik, Tovo–Benasciutti]`, in
/// one pass; a deterministic instant (`λ₀ = 0` or `λ₂ = 0`) has rate 0; `None` for a method
/// that needs an infinite `λ₄`.
fn integrate_damage(
    points: &[ResponsePoint],
    spectra: &[DamagePoint],
    sn: &SnCurve,
) -> Result<[Option<(f64, f64)>; 3]> {
    let mut sums = [Some((0.0, 0.0)); 3];
    let mut prev: Option<(f64, DamageRates)> = None;
    for (p, s) in points.iter().zip(spectra) {
        let rates = s.rates(sn)?;
        if let Some((t0, rates0)) = prev {
            let half = 0.5 * (p.t - t0);
            for i in 0..3 {
                sums[i] = match (sums[i], rates[i], rates0[i]) {
                    (Some((total, fallback)), Some((d, fell_back)), Some((d0, fell_back0))) => {
                        let part = |on: bool, rate: f64| if on { rate } else { 0.0 };
                        Some((
                            total + half * (d + d0),
                            fallback + half * (part(fell_back, d) + part(fell_back0, d0)),
                        ))
                    }
                    _ => None,
                };
            }
        } else {
            for i in 0..3 {
                if rates[i].is_none() {
                    sums[i] = None;
                }
            }
        }
        prev = Some((p.t, rates));
    }
    Ok(sums)
}

/// How far the output variances `λ₀ = c K cᵀ` and `λ₂ = d₁ K d₁ᵀ` of the caller's `K` may
/// differ, relative to the larger, from those of the covariance the recorder propagates
/// itself under [`Bandwidth::Envelope`] (exponential steps of at most `max_step`, the same
/// system from the same start), once the run is well past its start; see
/// [`ReliabilityRecorder::record`] for the allowance near the start and for
/// `λ₁²/(λ₀λ₂)`.
///
/// The caller propagates `K` with a scheme and step of its own choice, so the two agree only
/// to the discretization error of both (Crank–Nicolson at `h = 0.01` on the oscillator of
/// `tests/suite/response_recorder.rs` and at 1 ms on the paper's vehicle stay far inside it); a `K`
/// of another system, another start or another scaling differs by far more.
pub const ENVELOPE_VARIANCE_TOLERANCE: f64 = 1e-2;

const ENVELOPE_HINT: &str = "pass the covariance of the same system from the same start (rest: K(t₀) = 0; stationary: the stationary covariance at t₀), as the propagation of this system gives it at t, or use Bandwidth::Frozen (quasi-stationary q) or Bandwidth::Fixed, which take q from elsewhere";

/// Why the recorder propagates its own covariance beside the pre-envelope covariance: `q(t)`
/// combines `λ₁` of `C(t)` with `λ₀`, `λ₂` of the caller's `K(t)`, which is only meaningful
/// when both describe the same process. The Cauchy–Schwarz test alone misses a wrong `K` that
/// keeps `λ₁² ≤ λ₀λ₂` (a `K` too large by any factor), so `K` is also compared with one the
/// recorder knows to belong to `C`. The caller's `K` still gives `λ₀`, `λ₂` (it is the run's
/// answer, the `σ_x` of the table); the own one only checks it.
struct EnvelopeSlot {
    env: PreEnvelope,
    cov: Exponential,
    k: Mat<f64>,
    t0: f64,
    t: f64,
    /// The shortest span between recorded times so far (an upper bound of the caller's step).
    spacing: f64,
    max_step: f64,
}

impl EnvelopeSlot {
    fn new<S: LinearSystem + ?Sized>(
        system: &S,
        t0: f64,
        horizon: f64,
        max_step: f64,
        stationary: bool,
    ) -> Result<Self> {
        let start = if stationary {
            EnvelopeStart::Stationary
        } else {
            EnvelopeStart::Rest
        };
        let env = PreEnvelope::new(system, t0, horizon, max_step, start)?;
        let n = system.state_dim();
        let k = if stationary {
            stationary_covariance(system, t0)?
        } else {
            Mat::zeros(n, n)
        };
        Ok(Self {
            env,
            cov: Exponential::new(system)?,
            k,
            t0,
            t: t0,
            spacing: f64::INFINITY,
            max_step,
        })
    }

    /// Advances `C` and the own `K` to `t`.
    fn advance<S: LinearSystem + ?Sized>(&mut self, system: &S, t: f64) -> Result<()> {
        self.env.advance(system, t)?;
        let span = t - self.t;
        if span > 0.0 {
            let steps = (span / self.max_step).ceil().max(1.0);
            check::count("envelope covariance steps", steps as usize)?;
            let steps = steps as usize;
            let t0 = self.t;
            for s in 0..steps {
                let ta = t0 + span * s as f64 / steps as f64;
                let tb = if s + 1 == steps {
                    t
                } else {
                    t0 + span * (s + 1) as f64 / steps as f64
                };
                self.cov.step(system, ta, tb - ta, self.k.as_mut())?;
            }
            self.spacing = self.spacing.min(span);
            self.t = t;
        }
        Ok(())
    }

    /// The relative allowance of the caller's variances at `t`: [`ENVELOPE_VARIANCE_TOLERANCE`]
    /// plus `min(1, (Δ/(t − t₀))²)`, `Δ` the shortest span between recorded times (at least
    /// the caller's step): from rest every second-order scheme's relative error of `K` is
    /// `O((h/(t − t₀))²)` in the first steps, as the variances build up from zero.
    fn tolerance(&self, t: f64) -> f64 {
        let early = (self.spacing / (t - self.t0)).powi(2);
        ENVELOPE_VARIANCE_TOLERANCE + if early.is_nan() { 1.0 } else { early.min(1.0) }
    }

    /// `q(t)` from the caller's moments `m` and `λ₁ = c C d₁ᵀ`, after checking `m` against
    /// the own covariance.
    fn bandwidth(
        &self,
        m: &super::moments::OutputMoments,
        c: &[f64],
        d1: &[f64],
        output: usize,
        t: f64,
    ) -> Result<f64> {
        let l0 = m.sigma_x * m.sigma_x;
        let l2 = m.sigma_dx * m.sigma_dx;
        let tau = self.tolerance(t);
        for (what, caller, row) in [
            (
                "λ₀ = c k cᵀ over the same from the system's own covariance",
                l0,
                c,
            ),
            (
                "λ₂ = d₁ k d₁ᵀ over the same from the system's own covariance",
                l2,
                d1,
            ),
        ] {
            let own = variance(row, self.k.as_ref(), output, t)?;
            let big = caller.max(own);
            if big == 0.0 {
                continue;
            }
            // NaN (a non-finite k) fails this too.
            let within = (caller - own).abs() <= tau * big;
            if !within {
                return Err(Error::InconsistentCovariance {
                    what: "covariance k passed to ReliabilityRecorder::record",
                    output,
                    t,
                    quantity: what,
                    ratio: caller / own,
                    allowance: tau,
                    hint: ENVELOPE_HINT,
                });
            }
        }
        let l1 = self.env.lambda1(c, d1)?;
        bandwidth(
            l0,
            l1,
            l2,
            2.0 * tau + ENVELOPE_RATIO_ALLOWANCE,
            Site {
                what: "covariance k passed to ReliabilityRecorder::record",
                output,
                t,
                hint: ENVELOPE_HINT,
            },
        )
    }
}
