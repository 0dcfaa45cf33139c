//! Owned workspace holding a system's matrices at one time.

use super::LinearSystem;
use crate::check;
use crate::error::Result;
use crate::linalg::small::product;
use crate::linalg::small::product::SMALL_MATMUL_MAX;
use faer::{Col, Mat};

/// The matrices of a [`LinearSystem`] evaluated at one time `t`: `A(t)`, `B(t)`, `W`, the
/// state-space noise intensity `Q(t) = B(t) W B(t)ᵀ` and the forcing `f(t)`.
///
/// Allocated once for a system's dimensions; [`evaluate`](Self::evaluate) then overwrites the
/// storage without allocating. Steppers hold one or two of these.
#[derive(Clone, Debug)]
pub struct SystemMatrices {
    /// Drift `A(t)`, `n × n`.
    pub a: Mat<f64>,
    /// Noise input `B(t)`, `n × m`.
    pub b: Mat<f64>,
    /// Noise intensity `W`, `m × m`.
    pub w: Mat<f64>,
    /// `Q(t) = B(t) W B(t)ᵀ`, `n × n`, symmetric.
    pub q: Mat<f64>,
    /// Forcing `f(t)`, length `n` (zero when the system has none).
    pub f: Col<f64>,
    bw: Mat<f64>,
    /// The rows of `B(t)` with a nonzero entry (capacity `n`, filled by `evaluate`).
    rows: Vec<usize>,
    /// Fresh reads of `A`, `B`, `W` for [`evaluate_if_changed`](Self::evaluate_if_changed).
    probe_a: Mat<f64>,
    probe_b: Mat<f64>,
    probe_w: Mat<f64>,
}

impl SystemMatrices {
    /// Workspace sized for `system`; validates its noise intensity `W` once (symmetric
    /// positive semidefinite, finite).
    ///
    /// # Errors
    /// [`Error::NonFinite`](crate::Error::NonFinite),
    /// [`Error::NotSymmetric`](crate::Error::NotSymmetric) or
    /// [`Error::NotPositiveSemidefinite`](crate::Error::NotPositiveSemidefinite) for a bad `W`.
    pub fn for_system<S: LinearSystem + ?Sized>(system: &S) -> Result<Self> {
        let n = system.state_dim();
        let m = system.noise_dim();
        let mut s = Self {
            a: Mat::zeros(n, n),
            b: Mat::zeros(n, m),
            w: Mat::zeros(m, m),
            q: Mat::zeros(n, n),
            f: Col::zeros(n),
            bw: Mat::zeros(n, m),
            rows: Vec::with_capacity(n),
            probe_a: Mat::zeros(n, n),
            probe_b: Mat::zeros(n, m),
            probe_w: Mat::zeros(m, m),
        };
        system.noise_intensity_into(s.w.as_mut());
        check::psd("noise intensity W", s.w.as_ref())?;
        Ok(s)
    }

    /// State dimension `n`.
    pub fn state_dim(&self) -> usize {
        self.a.nrows()
    }

    /// Noise dimension `m`.
    pub fn noise_dim(&self) -> usize {
        self.b.ncols()
    }

    /// Evaluates `A(t)`, `B(t)`, `Q(t)` (and `f(t)` if the system has forcing) in place.
    ///
    /// # Errors
    /// [`Error::DimensionMismatch`](crate::Error::DimensionMismatch) if the system's dimensions
    /// differ from the workspace's, [`Error::NonFinite`](crate::Error::NonFinite) for a
    /// non-finite `W`, [`Error::SystemNotFinite`](crate::Error::SystemNotFinite) (naming `t`)
    /// if `A(t)`, `B(t)`, `f(t)` or the noise term `Q(t) = B W Bᵀ` has a non-finite entry
    /// (`Q` overflows for a finite but huge `B(t)` or `W`). After an error the workspace's
    /// matrices are unspecified, and [`evaluate_if_changed`](Self::evaluate_if_changed)
    /// evaluates afresh.
    pub fn evaluate<S: LinearSystem + ?Sized>(&mut self, system: &S, t: f64) -> Result<()> {
        let n = self.state_dim();
        let m = self.noise_dim();
        if system.state_dim() != n || system.noise_dim() != m {
            return Err(crate::Error::DimensionMismatch {
                what: "system (state_dim, noise_dim)",
                expected: (n, m),
                found: (system.state_dim(), system.noise_dim()),
            });
        }
        system.noise_intensity_into(self.w.as_mut());
        check::finite_mat("noise intensity W", self.w.as_ref())?;
        system.drift_into(t, self.a.as_mut());
        finite_at("drift A(t)", t, self.a.as_ref())?;
        system.diffusion_into(t, self.b.as_mut());
        finite_at("diffusion B(t)", t, self.b.as_ref())?;
        if !self.noise_term()
            && let Err(e) = finite_at(
                "noise term Q(t) = B W Bᵀ (it overflows although B(t) and W are finite: rescale \
             the units of the states or of the noise)",
                t,
                self.q.as_ref(),
            )
        {
            // A, B and W are finite and would compare equal on the next call: spoil B so that
            // `evaluate_if_changed` evaluates (and fails) again instead of trusting a cache.
            self.b.fill(f64::NAN);
            return Err(e);
        }
        if system.has_forcing() {
            system.forcing_into(t, self.f.as_mut());
            finite_at("forcing f(t)", t, self.f.as_ref().as_mat())?;
        }
        Ok(())
    }

    /// `Q = (B W) Bᵀ`, exactly symmetric. For at most [`FEW_NOISE_INPUTS`] noise inputs
    /// reaching at most 16 states (the small products' limit) it is formed from the rows of
    /// `B` that have a nonzero entry (a shaping filter drives only its own states: two of the
    /// paper vehicle's six), its lower triangle mirrored, and is zero elsewhere:
    /// `r m² + r² m/2` products for `r` such rows, against `n m² + n² m` for the full
    /// product, which larger cases keep.
    ///
    /// Returns whether `Q` is known to be finite: the entries it formed from the nonzero rows
    /// are (the rest are zero); the blocked products' result is not inspected (`false`).
    fn noise_term(&mut self) -> bool {
        let (n, m) = (self.state_dim(), self.noise_dim());
        // The rows of B that have a nonzero entry.
        self.rows.clear();
        if m <= FEW_NOISE_INPUTS {
            let b = &self.b;
            if m == 1 {
                let col = b.col_as_slice(0);
                self.rows.extend((0..n).filter(|&i| col[i] != 0.0));
            } else {
                self.rows
                    .extend((0..n).filter(|&i| (0..m).any(|k| b.col_as_slice(k)[i] != 0.0)));
            }
        }
        if m > FEW_NOISE_INPUTS || self.rows.len() > SMALL_MATMUL_MAX {
            // Many inputs or many driven states: the blocked products, then symmetrized
            // exactly.
            product(&mut self.bw, &self.b, &self.w, false);
            product(&mut self.q, &self.bw, &self.b, true);
            for j in 0..n {
                for i in (j + 1)..n {
                    let s = 0.5 * (self.q[(i, j)] + self.q[(j, i)]);
                    self.q[(i, j)] = s;
                    self.q[(j, i)] = s;
                }
            }
            return false;
        }
        // Column slices (a `Mat`'s columns are contiguous): no per-entry index checks.
        let (b, w) = (&self.b, &self.w);
        for k in 0..m {
            let bw = self.bw.col_as_slice_mut(k);
            let wk = w.col_as_slice(k);
            for &i in &self.rows {
                bw[i] = (0..m).map(|l| b.col_as_slice(l)[i] * wk[l]).sum();
            }
        }
        for j in 0..n {
            self.q.col_as_slice_mut(j).fill(0.0);
        }
        let mut finite = true;
        for (r, &i) in self.rows.iter().enumerate() {
            for &j in &self.rows[..=r] {
                let s: f64 = (0..m)
                    .map(|k| self.bw.col_as_slice(k)[i] * b.col_as_slice(k)[j])
                    .sum();
                finite &= s.is_finite();
                self.q.col_as_slice_mut(j)[i] = s;
                self.q.col_as_slice_mut(i)[j] = s;
            }
        }
        finite
    }

    /// For a cache of a time-invariant system: re-reads `A(t)`, `B(t)` and `W` from `system`
    /// and, if any entry differs from what this workspace holds (another system of the same
    /// size was passed, or the last evaluation failed), evaluates `system` afresh. Returns
    /// whether it did, i.e. whether anything derived from these matrices is stale.
    ///
    /// Costs three matrix reads and a comparison, no `B W Bᵀ` product: cheap beside a step.
    ///
    /// # Errors
    /// As [`evaluate`](Self::evaluate), when a re-evaluation is needed.
    pub fn evaluate_if_changed<S: LinearSystem + ?Sized>(
        &mut self,
        system: &S,
        t: f64,
    ) -> Result<bool> {
        if system.state_dim() != self.state_dim() || system.noise_dim() != self.noise_dim() {
            self.evaluate(system, t)?;
            return Ok(true);
        }
        system.drift_into(t, self.probe_a.as_mut());
        system.diffusion_into(t, self.probe_b.as_mut());
        system.noise_intensity_into(self.probe_w.as_mut());
        let same = self.probe_a == self.a && self.probe_b == self.b && self.probe_w == self.w;
        if !same {
            self.evaluate(system, t)?;
        }
        Ok(!same)
    }
}

/// Up to this many noise inputs `Q` is formed by plain loops over the nonzero rows of `B`;
/// beyond, by the blocked products.
const FEW_NOISE_INPUTS: usize = 8;

/// The exponent bits of an `f64`: all set for an infinity or a NaN.
const EXPONENT: u64 = 0x7ff0_0000_0000_0000;

/// Every entry of the matrix `m`, evaluated at time `t`, must be finite.
pub(crate) fn finite_at(what: &'static str, t: f64, m: faer::MatRef<'_, f64>) -> Result<()> {
    // The common case, every entry finite, in one branch-free pass per column (an integer
    // AND reduction the compiler vectorizes); the entry is located only on failure.
    let all_finite = (0..m.ncols()).all(|j| match m.col(j).try_as_col_major() {
        Some(col) => col
            .as_slice()
            .iter()
            .fold(true, |ok, v| ok & (v.to_bits() & EXPONENT != EXPONENT)),
        None => false,
    });
    if all_finite {
        return Ok(());
    }
    match crate::linalg::small::sym::first_non_finite(m) {
        Some((row, col, value)) => Err(crate::Error::SystemNotFinite {
            what,
            t,
            row,
            col,
            value,
        }),
        None => Ok(()),
    }
}

/// The identity of a system object, to key caches that are valid for one system only (its
/// address; a different object at the same address is caught where it matters by
/// [`SystemMatrices::evaluate_if_changed`]).
pub(crate) fn system_id<S: ?Sized>(system: &S) -> usize {
    (system as *const S).cast::<()>() as usize
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::system::StateSpace;

    /// `B W Bᵀ` summed in plain double loops.
    fn reference(b: &Mat<f64>, w: &Mat<f64>) -> Mat<f64> {
        let (n, m) = (b.nrows(), b.ncols());
        Mat::from_fn(n, n, |i, j| {
            let mut s = 0.0;
            for k in 0..m {
                for l in 0..m {
                    s += b[(i, k)] * w[(k, l)] * b[(j, l)];
                }
            }
            s
        })
    }

    /// `Q` against `B W Bᵀ` for one input, a few correlated inputs, more inputs than
    /// [`FEW_NOISE_INPUTS`] and more driven states than [`SMALL_MATMUL_MAX`], with zero rows
    /// of `B` among nonzero ones: within round-off, exactly symmetric, and exactly zero in the
    /// rows and columns `B` does not reach; a second evaluation after `B` changed its zero
    /// rows leaves nothing of the first.
    #[test]
    fn noise_term_matches_the_full_product() {
        for (n, m) in [
            (7, 1),
            (7, 3),
            (7, FEW_NOISE_INPUTS + 1),
            (SMALL_MATMUL_MAX + 4, 2),
        ] {
            let w = Mat::from_fn(m, m, |i, j| {
                if i == j {
                    2.0 + i as f64
                } else {
                    0.3 / (1.0 + (i + j) as f64)
                }
            });
            let mut first: Option<SystemMatrices> = None;
            for zero_rows in [[0usize, 3], [2, 6]] {
                let b = Mat::from_fn(n, m, |i, k| {
                    if zero_rows.contains(&i) {
                        0.0
                    } else {
                        (1.0 + i as f64) * if (i + k) % 2 == 0 { 1.5 } else { -0.7 }
                    }
                });
                let a = Mat::from_fn(n, n, |i, j| if i == j { -1.0 } else { 0.0 });
                let sys = StateSpace::new(a, b.clone(), w.clone()).unwrap();
                let mut mats = match first.take() {
                    Some(mats) => mats,
                    None => SystemMatrices::for_system(&sys).unwrap(),
                };
                mats.evaluate(&sys, 0.0).unwrap();
                let want = reference(&b, &w);
                for i in 0..n {
                    for j in 0..n {
                        let (q, r) = (mats.q[(i, j)], want[(i, j)]);
                        assert!(
                            (q - r).abs() <= 1e-14 * r.abs().max(1.0),
                            "m = {m} ({i}, {j}): {q} {r}"
                        );
                        assert_eq!(q.to_bits(), mats.q[(j, i)].to_bits(), "m = {m}: symmetric");
                        if zero_rows.contains(&i) || zero_rows.contains(&j) {
                            assert_eq!(q, 0.0, "m = {m} ({i}, {j}) outside B's rows");
                        }
                    }
                }
                first = Some(mats);
            }
        }
    }
}
