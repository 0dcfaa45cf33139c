//! Owned workspace holding a system's matrices at one time.

use super::LinearSystem;
use crate::check;
use crate::error::Result;
use crate::linalg::small::product;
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
    /// if `A(t)`, `B(t)` or `f(t)` has a non-finite entry.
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
        // Q = (B W) Bᵀ, then symmetrized exactly.
        product(&mut self.bw, &self.b, &self.w, false);
        product(&mut self.q, &self.bw, &self.b, true);
        for j in 0..n {
            for i in (j + 1)..n {
                let s = 0.5 * (self.q[(i, j)] + self.q[(j, i)]);
                self.q[(i, j)] = s;
                self.q[(j, i)] = s;
            }
        }
        if system.has_forcing() {
            system.forcing_into(t, self.f.as_mut());
            finite_at("forcing f(t)", t, self.f.as_ref().as_mat())?;
        }
        Ok(())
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
