//! Series connection: an excitation filter feeding a driven structure, as one
//! [`LinearSystem`].
//!
//! The filter is any [`Filter`] (a [`LinearSystem`] with an [`OutputMap`]),
//!
//! $$ \dot s = A_f(t)\\, s + B_f(t)\\, w + f_f(t), \qquad z = C_f(t)\\, s , $$
//!
//! and the structure any [`DrivenSystem`] `ẋ = A_s(t) x + E_s(t) r` whose input vector `r` is the
//! filter's output `z` (for a mechanical [`Structure`], `r = [u; u̇]`). With the combined state
//! `y = [x; s]`:
//!
//! $$ \dot y = \begin{bmatrix} A_s & E_s C_f \\\\ 0 & A_f \end{bmatrix} y
//!          + \begin{bmatrix} 0 \\\\ B_f \end{bmatrix} w
//!          + \begin{bmatrix} 0 \\\\ f_f \end{bmatrix}, \qquad W = W_f . $$
//!
//! The filter's output matrix may depend on time (the exact time transformation of a spatial
//! track filter has `u̇ = v(t) p`), so the series system is time-invariant only if `A_s`, `E_s`,
//! `A_f`, `B_f` and `C_f` all are.
//!
//! Outputs ([`Output`]) are rows of a time-varying `C(t)` over `y`: displacement and velocity of
//! a DOF are unit rows; the acceleration of a DOF is its row of the combined `A(t)` (no direct
//! noise term, because the structure sees the filtered input); the filter outputs (`u`, `u̇`)
//! are the rows of `[0, C_f(t)]`. The series system is itself an [`OutputMap`] for the outputs
//! chosen with [`Series::with_outputs`] (by default the whole state), so it is a [`Filter`]
//! again and can feed a further stage.
//!
//! ```
//! use faer::mat;
//! use randvib::system::{MechanicalBuilder, Output, Series, StateSpace};
//! use randvib::OutputMap;
//! // A single mass on a spring and damper; its base follows a second-order filtered noise
//! // u'' + 1.4 u' + u = w with state s = [u, u'], so the filter's outputs (the identity, a
//! // StateSpace's default) are exactly the structure's input vector r = [u; u'].
//! let structure = MechanicalBuilder::new()
//!     .mass("m", 1.0)?
//!     .input("base")?
//!     .spring("base", "m", 4.0)?
//!     .damper("base", "m", 0.4)?
//!     .build()?;
//! let filter = StateSpace::new(mat![[0.0, 1.0], [-1.0, -1.4]], mat![[0.0], [1.0]], mat![[1.0]])?;
//! let series = Series::new(filter, structure)?
//!     .with_outputs(&[Output::displacement("m"), Output::acceleration("m"), Output::input("base")])?;
//! assert_eq!(series.output_dim(), 3);
//! # Ok::<(), randvib::Error>(())
//! ```

use super::driven::{DrivenSystem, Location, Output};
use super::mechanical::Structure;
use super::{Filter, LinearSystem, OutputMap};
use crate::check;
use crate::error::{Error, Result};
use crate::linalg::small::product::SMALL_MATMUL_MAX;
use faer::linalg::matmul::matmul;
use faer::{Accum, ColMut, Mat, MatMut, MatRef, Par};
use std::cell::RefCell;

thread_local! {
    /// Per-thread pool of scratch buffers for `E_s(t)`, `C_f(t)` and the combined `A(t)`: a
    /// buffer is taken for a call and returned after it, so nested series (a filter that is
    /// itself a series) each get their own; allocation-free once the pool holds one buffer per
    /// nesting level.
    static SCRATCH: RefCell<Vec<Vec<f64>>> = const { RefCell::new(Vec::new()) };
}

/// Runs `f` on a scratch slice of length `len` (allocation-free after the first use on a thread
/// at each nesting depth; re-entrant).
fn with_scratch<R>(len: usize, f: impl FnOnce(&mut [f64]) -> R) -> R {
    let mut buf = SCRATCH.with(|s| s.borrow_mut().pop()).unwrap_or_default();
    if buf.len() < len {
        buf.resize(len, 0.0);
    }
    let r = f(&mut buf[..len]);
    SCRATCH.with(|s| s.borrow_mut().push(buf));
    r
}

/// An excitation filter `F` feeding a driven structure `S` (by default a mechanical
/// [`Structure`]), as one [`LinearSystem`] on `y = [x; s]` (see the
/// [module documentation](self)).
///
/// Evaluating `A(t)` or `C(t)` uses a per-thread scratch buffer for `E_s(t)` and `C_f(t)`,
/// allocated on the first evaluation on each thread and reused afterwards.
#[derive(Clone, Debug)]
pub struct Series<F, S = Structure> {
    structure: S,
    filter: F,
    outputs: Vec<Output>,
    /// Each selected output as `Σ cₖ ℓₖ`.
    terms: Vec<Vec<(f64, Location)>>,
}

impl<F: Filter, S: DrivenSystem> Series<F, S> {
    /// Connects `filter`'s outputs to `structure`'s inputs (arguments in signal-flow order,
    /// as in the type `Series<F, S>`). The output selection starts as the
    /// whole state `y` (identity).
    ///
    /// # Errors
    /// [`Error::DimensionMismatch`] if the filter's output dimension differs from the
    /// structure's input dimension; [`Error::InvalidModel`] if the structure reads a filter
    /// output that the filter does not define ([`OutputMap::output_defined`]: the slope `u̇`
    /// of a profile decaying only like `Ω⁻²`, read by a damper at the input point) — decided
    /// from the columns of `E_s(0)`; [`Error::NonFinite`] if `A_s(0)`, `E_s(0)`, `A_f(0)`,
    /// `B_f(0)` or `C_f(0)` has a non-finite entry; [`Error::NotSymmetric`] or
    /// [`Error::NotPositiveSemidefinite`] for a filter noise intensity `W` that is not symmetric
    /// positive semidefinite.
    pub fn new(filter: F, structure: S) -> Result<Self> {
        let (nx, p) = (structure.state_dim(), structure.input_dim());
        let (nf, m) = (filter.state_dim(), filter.noise_dim());
        if filter.output_dim() != p {
            return Err(Error::DimensionMismatch {
                what: "filter outputs (they must be the structure's input vector r = [u; u'])",
                expected: (p, 1),
                found: (filter.output_dim(), 1),
            });
        }
        let mut a_s = Mat::zeros(nx, nx);
        structure.drift_into(0.0, a_s.as_mut());
        check::finite_mat("structure drift A_s(0)", a_s.as_ref())?;
        let mut e_s = Mat::zeros(nx, p);
        structure.input_matrix_into(0.0, e_s.as_mut());
        check::finite_mat("structure input matrix E_s(0)", e_s.as_ref())?;
        let mut a_f = Mat::zeros(nf, nf);
        filter.drift_into(0.0, a_f.as_mut());
        check::finite_mat("filter drift A_f(0)", a_f.as_ref())?;
        let mut b_f = Mat::zeros(nf, m);
        filter.diffusion_into(0.0, b_f.as_mut());
        check::finite_mat("filter diffusion B_f(0)", b_f.as_ref())?;
        let mut c_f = Mat::zeros(p, nf);
        filter.output_into(0.0, c_f.as_mut());
        check::finite_mat("filter output matrix C_f(0)", c_f.as_ref())?;
        let mut w = Mat::zeros(m, m);
        filter.noise_intensity_into(w.as_mut());
        check::psd("filter noise intensity W", w.as_ref())?;
        for j in 0..p {
            if !filter.output_defined(j) && (0..nx).any(|i| e_s[(i, j)] != 0.0) {
                return Err(Error::InvalidModel {
                    what: "the structure reads a filter output that the filter does not define (the input velocity u̇ of a profile whose density decays only like Ω⁻²: a damper at the input point)",
                    hint: "remove the damper at the input point, or use a spectrum that decays at least like Ω⁻⁴ (for a road: Iso8608::with_roll_off)",
                });
            }
        }
        let locations = (0..nx + nf).map(Location::State).collect::<Vec<_>>();
        Ok(Self {
            structure,
            filter,
            outputs: locations.iter().map(|l| Output::Location(*l)).collect(),
            terms: locations.into_iter().map(|l| vec![(1.0, l)]).collect(),
        })
    }

    /// Selects the outputs the series system reports as an [`OutputMap`], in this order.
    ///
    /// # Errors
    /// [`Error::UnknownName`] for a name the structure does not define,
    /// [`Error::OutOfRange`] for an index [`Location`] out of range,
    /// [`Error::InvalidModel`] for an empty list, an empty combination, or an output that
    /// reads a filter output the filter does not define (`u̇` of a rough profile).
    pub fn with_outputs(mut self, outputs: &[Output]) -> Result<Self> {
        if outputs.is_empty() {
            return Err(Error::InvalidModel {
                what: "no output selected",
                hint: "pass at least one Output",
            });
        }
        let mut terms = Vec::with_capacity(outputs.len());
        for o in outputs {
            terms.push(self.locate_terms(o)?);
        }
        self.outputs = outputs.to_vec();
        self.terms = terms;
        Ok(self)
    }

    /// The labels of the selected outputs ([`Output::label`]), in order.
    pub fn output_labels(&self) -> Vec<String> {
        self.outputs.iter().map(Output::label).collect()
    }

    /// Resolves `output` to a single [`Location`] in this series system.
    ///
    /// # Errors
    /// As for [`with_outputs`](Self::with_outputs); [`Error::InvalidModel`] for an output that
    /// combines several locations (use [`locate_terms`](Self::locate_terms)).
    pub fn locate(&self, output: &Output) -> Result<Location> {
        let loc = self.structure.locate(output)?;
        self.check_location(loc)
    }

    /// Resolves `output` to a linear combination `Σ cₖ ℓₖ` of [`Location`]s in this series
    /// system (relative motions, element forces, combinations).
    ///
    /// # Errors
    /// As for [`with_outputs`](Self::with_outputs).
    pub fn locate_terms(&self, output: &Output) -> Result<Vec<(f64, Location)>> {
        let terms = self.structure.locate_terms(output)?;
        for &(_, l) in &terms {
            self.check_location(l)?;
        }
        Ok(terms)
    }

    fn check_location(&self, loc: Location) -> Result<Location> {
        let n = self.dim();
        let (idx, max, what) = match loc {
            Location::State(k) => (k, n, "state index"),
            // The rate of a filter state contains white noise (infinite variance): only
            // structure states have rates that are outputs.
            Location::StateRate(k) => (
                k,
                self.structure.state_dim(),
                "state-rate index (structure states only)",
            ),
            Location::FilterOutput(j) => (j, self.structure.input_dim(), "filter output index"),
        };
        if idx >= max {
            return Err(Error::OutOfRange {
                what,
                value: idx as f64,
                min: 0.0,
                max: max as f64 - 1.0,
            });
        }
        if let Location::FilterOutput(j) = loc
            && !self.filter.output_defined(j)
        {
            return Err(Error::InvalidModel {
                what: "this output reads a filter output that the filter does not define (the input velocity u̇ of a profile whose density decays only like Ω⁻²)",
                hint: "select the input displacement, or use a spectrum that decays at least like Ω⁻⁴ (for a road: Iso8608::with_roll_off)",
            });
        }
        Ok(loc)
    }

    /// The selected outputs, in order.
    pub fn outputs(&self) -> &[Output] {
        &self.outputs
    }

    /// The structure.
    pub fn structure(&self) -> &S {
        &self.structure
    }

    /// The filter.
    pub fn filter(&self) -> &F {
        &self.filter
    }

    /// Offset of the filter state `s` in `y = [x; s]` (the structure's state dimension).
    pub fn filter_offset(&self) -> usize {
        self.structure.state_dim()
    }

    fn dim(&self) -> usize {
        self.structure.state_dim() + self.filter.state_dim()
    }

    /// Length of scratch `drift_with` needs.
    fn drift_scratch_len(&self) -> usize {
        let (nx, p, nf) = (
            self.structure.state_dim(),
            self.structure.input_dim(),
            self.filter.state_dim(),
        );
        nx * p + p * nf
    }

    /// Writes the combined `A(t)` into `a` using `scratch` (length ≥ `drift_scratch_len`).
    fn drift_with(&self, t: f64, a: MatMut<'_, f64>, scratch: &mut [f64]) {
        let mut a = a;
        let (nx, p, nf) = (
            self.structure.state_dim(),
            self.structure.input_dim(),
            self.filter.state_dim(),
        );
        let (es, rest) = scratch.split_at_mut(nx * p);
        let mut es = MatMut::from_column_major_slice_mut(es, nx, p);
        let mut cf = MatMut::from_column_major_slice_mut(&mut rest[..p * nf], p, nf);
        self.structure.input_matrix_into(t, es.as_mut());
        self.filter.output_into(t, cf.as_mut());
        a.fill(0.0);
        self.structure
            .drift_into(t, a.as_mut().submatrix_mut(0, 0, nx, nx));
        self.filter
            .drift_into(t, a.as_mut().submatrix_mut(nx, nx, nf, nf));
        add_coupling(a, es.as_ref(), cf.as_ref());
    }
}

/// Adds `E C` (`E` of `nx × p`, `C` of `p × nf`) into the coupling block
/// `a[0..nx, nx..nx + nf]` of a series drift (or its rate). At the small products' sizes by
/// plain loops (a general product's set-up, which allocates there in faer, cost more than
/// the product at every evaluation), beyond by faer's kernel. No term is skipped: a
/// non-finite entry of `E` reaches `A` even where `C` is zero (`0 · ∞` is NaN), so that the
/// caller's finiteness check of `A(t)` sees it.
#[inline(always)]
fn add_coupling(a: MatMut<'_, f64>, e: MatRef<'_, f64>, c: MatRef<'_, f64>) {
    let mut a = a;
    let (nx, p, nf) = (e.nrows(), e.ncols(), c.ncols());
    if nx.max(p).max(nf) > SMALL_MATMUL_MAX {
        matmul(
            a.submatrix_mut(0, nx, nx, nf),
            Accum::Add,
            e,
            c,
            1.0,
            Par::Seq,
        );
        return;
    }
    for j in 0..nf {
        for k in 0..p {
            let ckj = c[(k, j)];
            for i in 0..nx {
                a[(i, nx + j)] += e[(i, k)] * ckj;
            }
        }
    }
}

impl<F: Filter, S: DrivenSystem> LinearSystem for Series<F, S> {
    fn state_dim(&self) -> usize {
        self.dim()
    }

    fn noise_dim(&self) -> usize {
        self.filter.noise_dim()
    }

    fn drift_into(&self, t: f64, a: MatMut<'_, f64>) {
        with_scratch(self.drift_scratch_len(), |s| self.drift_with(t, a, s));
    }

    fn diffusion_into(&self, t: f64, b: MatMut<'_, f64>) {
        let mut b = b;
        let (nx, nf, m) = (
            self.structure.state_dim(),
            self.filter.state_dim(),
            self.filter.noise_dim(),
        );
        b.fill(0.0);
        self.filter.diffusion_into(t, b.submatrix_mut(nx, 0, nf, m));
    }

    fn noise_intensity_into(&self, w: MatMut<'_, f64>) {
        self.filter.noise_intensity_into(w);
    }

    fn forcing_into(&self, t: f64, f: ColMut<'_, f64>) {
        let mut f = f;
        let (nx, nf) = (self.structure.state_dim(), self.filter.state_dim());
        f.fill(0.0);
        if self.filter.has_forcing() {
            self.filter.forcing_into(t, f.subrows_mut(nx, nf));
        }
    }

    fn has_forcing(&self) -> bool {
        self.filter.has_forcing()
    }

    fn is_time_invariant(&self) -> bool {
        self.structure.is_time_invariant()
            && self.filter.is_time_invariant()
            && self.filter.is_output_constant()
    }

    /// The filter's breakpoints (a kink of the filter's matrices is one of the series'
    /// matrices).
    fn breakpoints(&self) -> Vec<f64> {
        self.filter.breakpoints()
    }

    /// `Ȧ = [[0, E_s Ċ_f], [0, Ȧ_f]]` for a time-invariant structure, from the filter's
    /// [`drift_rate_into`](LinearSystem::drift_rate_into) and
    /// [`output_rate_into`](OutputMap::output_rate_into); not provided when the structure
    /// varies or the filter does not provide both.
    fn drift_rate_into(&self, t: f64, a_dot: MatMut<'_, f64>) -> bool {
        if !self.structure.is_time_invariant() {
            return false;
        }
        let mut a_dot = a_dot;
        let (nx, p, nf) = (
            self.structure.state_dim(),
            self.structure.input_dim(),
            self.filter.state_dim(),
        );
        a_dot.fill(0.0);
        if !self
            .filter
            .drift_rate_into(t, a_dot.as_mut().submatrix_mut(nx, nx, nf, nf))
        {
            return false;
        }
        with_scratch(self.drift_scratch_len(), |scratch| {
            let (es, rest) = scratch.split_at_mut(nx * p);
            let mut es = MatMut::from_column_major_slice_mut(es, nx, p);
            let mut cf_dot = MatMut::from_column_major_slice_mut(&mut rest[..p * nf], p, nf);
            if !self.filter.output_rate_into(t, cf_dot.as_mut()) {
                return false;
            }
            self.structure.input_matrix_into(t, es.as_mut());
            add_coupling(a_dot.as_mut(), es.as_ref(), cf_dot.as_ref());
            true
        })
    }
}

impl<F: Filter, S: DrivenSystem> OutputMap for Series<F, S> {
    fn output_dim(&self) -> usize {
        self.terms.len()
    }

    /// Writes the selected output rows: unit rows for states, rows of the combined `A(t)` for
    /// rates (accelerations), rows of `[0, C_f(t)]` for filter outputs.
    fn output_into(&self, t: f64, c: MatMut<'_, f64>) {
        let mut c = c;
        let n = self.dim();
        let (nx, p, nf) = (
            self.structure.state_dim(),
            self.structure.input_dim(),
            self.filter.state_dim(),
        );
        c.fill(0.0);
        let dynamic = self
            .terms
            .iter()
            .flatten()
            .any(|(_, l)| !matches!(l, Location::State(_)));
        if !dynamic {
            for (i, terms) in self.terms.iter().enumerate() {
                for &(w, loc) in terms {
                    if let Location::State(k) = loc {
                        c[(i, k)] += w;
                    }
                }
            }
            return;
        }
        with_scratch(n * n + self.drift_scratch_len(), |scratch| {
            let (a_buf, rest) = scratch.split_at_mut(n * n);
            self.drift_with(t, MatMut::from_column_major_slice_mut(a_buf, n, n), rest);
            // `drift_with` leaves E_s(t) and then C_f(t) in `rest`.
            let a = MatRef::from_column_major_slice(a_buf, n, n);
            let cf = MatRef::from_column_major_slice(&rest[nx * p..nx * p + p * nf], p, nf);
            for (i, terms) in self.terms.iter().enumerate() {
                for &(w, loc) in terms {
                    match loc {
                        Location::State(k) => c[(i, k)] += w,
                        Location::StateRate(k) => {
                            for j in 0..n {
                                c[(i, j)] += w * a[(k, j)];
                            }
                        }
                        Location::FilterOutput(r) => {
                            for j in 0..nf {
                                c[(i, nx + j)] += w * cf[(r, j)];
                            }
                        }
                    }
                }
            }
        });
    }

    fn columns(&self) -> Option<usize> {
        Some(self.dim())
    }

    fn is_output_constant(&self) -> bool {
        self.terms.iter().flatten().all(|(_, l)| match l {
            Location::State(_) => true,
            Location::StateRate(_) => LinearSystem::is_time_invariant(self),
            Location::FilterOutput(_) => self.filter.is_output_constant(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::add_coupling;
    use crate::linalg::small::product::SMALL_MATMUL_MAX;
    use faer::Mat;

    /// The coupling block at the loops' sizes and beyond them (faer's kernel) against a
    /// plain triple sum, added onto what the block held, the rest of `a` untouched; and a
    /// non-finite entry of `E` reaches `A` where `C` is zero.
    #[test]
    fn coupling_block_adds_e_times_c_at_every_size() {
        for (nx, p, nf) in [
            (4, 1, 2),
            (4, 2, 3),
            (SMALL_MATMUL_MAX + 3, 2, 5),
            (3, 2, 20),
        ] {
            let n = nx + nf;
            let e = Mat::from_fn(nx, p, |i, k| 0.5 + i as f64 - 0.7 * k as f64);
            let c = Mat::from_fn(p, nf, |k, j| {
                if (k + j) % 3 == 0 {
                    0.0
                } else {
                    1.0 + j as f64 * 0.1 - k as f64
                }
            });
            let start = Mat::from_fn(n, n, |i, j| (i * n + j) as f64 * 1e-3);
            let mut a = start.clone();
            add_coupling(a.as_mut(), e.as_ref(), c.as_ref());
            for j in 0..n {
                for i in 0..n {
                    let mut want = start[(i, j)];
                    if i < nx && j >= nx {
                        for k in 0..p {
                            want += e[(i, k)] * c[(k, j - nx)];
                        }
                    }
                    let got = a[(i, j)];
                    assert!(
                        (got - want).abs() <= 1e-13 * want.abs().max(1.0),
                        "({nx}, {p}, {nf}) at ({i}, {j}): {got} against {want}"
                    );
                }
            }
            let mut bad = e.clone();
            bad[(1, 0)] = f64::INFINITY;
            let zero = Mat::<f64>::zeros(p, nf);
            let mut a = start.clone();
            add_coupling(a.as_mut(), bad.as_ref(), zero.as_ref());
            assert!(a[(1, nx)].is_nan(), "({nx}, {p}, {nf}): 0 · ∞ must reach A");
        }
    }
}
