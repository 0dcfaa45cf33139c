//! Time-invariant state-space systems.

use super::{LinearSystem, OutputMap};
use crate::check;
use crate::error::Result;
use faer::{Col, ColMut, Mat, MatMut, MatRef};

/// A linear time-invariant system `y' = A y + B w + f`, `E[w wᵀ] = W δ`, with optional constant
/// forcing `f` and output matrix `C`.
///
/// ```
/// use faer::mat;
/// use randvib::system::{LinearSystem, StateSpace};
/// // SDOF oscillator x'' + 2ζω x' + ω² x = w, state [x, x'], W = 2π S₀.
/// let (omega, zeta, s0) = (2.0, 0.05, 1.0);
/// let a = mat![[0.0, 1.0], [-omega * omega, -2.0 * zeta * omega]];
/// let b = mat![[0.0], [1.0]];
/// let w = mat![[2.0 * std::f64::consts::PI * s0]];
/// let sys = StateSpace::new(a, b, w)?;
/// assert_eq!(sys.state_dim(), 2);
/// # Ok::<(), randvib::Error>(())
/// ```
#[derive(Clone, Debug)]
pub struct StateSpace {
    a: Mat<f64>,
    b: Mat<f64>,
    w: Mat<f64>,
    f: Option<Col<f64>>,
    c: Option<Mat<f64>>,
}

impl StateSpace {
    /// Builds the system from `A` (`n × n`), `B` (`n × m`) and `W` (`m × m`).
    ///
    /// # Errors
    /// [`Error::DimensionMismatch`](crate::Error::DimensionMismatch) for inconsistent shapes,
    /// [`Error::NonFinite`](crate::Error::NonFinite) for NaN or infinite entries,
    /// [`Error::NotSymmetric`](crate::Error::NotSymmetric) /
    /// [`Error::NotPositiveSemidefinite`](crate::Error::NotPositiveSemidefinite) for a bad `W`.
    pub fn new(a: Mat<f64>, b: Mat<f64>, w: Mat<f64>) -> Result<Self> {
        let n = a.nrows();
        check::positive("state dimension n (rows of A)", n as f64)?;
        check::shape("A", a.as_ref(), n, n)?;
        check::finite_mat("A", a.as_ref())?;
        check::shape("B", b.as_ref(), n, b.ncols())?;
        check::finite_mat("B", b.as_ref())?;
        check::shape("W", w.as_ref(), b.ncols(), b.ncols())?;
        check::psd("W", w.as_ref())?;
        Ok(Self {
            a,
            b,
            w,
            f: None,
            c: None,
        })
    }

    /// Adds a constant deterministic forcing `f` (length `n`).
    ///
    /// # Errors
    /// Wrong length or non-finite entries.
    pub fn with_forcing(mut self, f: Col<f64>) -> Result<Self> {
        check::len("forcing f", f.as_ref(), self.a.nrows())?;
        check::finite_col("forcing f", f.as_ref())?;
        self.f = Some(f);
        Ok(self)
    }

    /// Adds an output matrix `C` (`p × n`), making the system a [`Filter`](super::Filter).
    ///
    /// # Errors
    /// Wrong number of columns or non-finite entries.
    pub fn with_outputs(mut self, c: Mat<f64>) -> Result<Self> {
        check::shape("output matrix C", c.as_ref(), c.nrows(), self.a.nrows())?;
        check::finite_mat("output matrix C", c.as_ref())?;
        self.c = Some(c);
        Ok(self)
    }

    /// The drift matrix `A`.
    pub fn a(&self) -> MatRef<'_, f64> {
        self.a.as_ref()
    }

    /// The noise input matrix `B`.
    pub fn b(&self) -> MatRef<'_, f64> {
        self.b.as_ref()
    }

    /// The noise intensity `W`.
    pub fn w(&self) -> MatRef<'_, f64> {
        self.w.as_ref()
    }
}

impl LinearSystem for StateSpace {
    fn state_dim(&self) -> usize {
        self.a.nrows()
    }

    fn noise_dim(&self) -> usize {
        self.b.ncols()
    }

    fn drift_into(&self, _t: f64, a: MatMut<'_, f64>) {
        let mut a = a;
        a.copy_from(&self.a);
    }

    fn diffusion_into(&self, _t: f64, b: MatMut<'_, f64>) {
        let mut b = b;
        b.copy_from(&self.b);
    }

    fn noise_intensity_into(&self, w: MatMut<'_, f64>) {
        let mut w = w;
        w.copy_from(&self.w);
    }

    fn forcing_into(&self, _t: f64, f: ColMut<'_, f64>) {
        let mut f = f;
        match &self.f {
            Some(v) => f.copy_from(v),
            None => f.fill(0.0),
        }
    }

    fn has_forcing(&self) -> bool {
        self.f.is_some()
    }

    fn is_time_invariant(&self) -> bool {
        true
    }
}

impl OutputMap for StateSpace {
    /// Number of rows of `C`; the identity (every state) if no output matrix was given.
    fn output_dim(&self) -> usize {
        self.c.as_ref().map_or(self.a.nrows(), |c| c.nrows())
    }

    fn output_into(&self, _t: f64, c: MatMut<'_, f64>) {
        let mut c = c;
        match &self.c {
            Some(m) => c.copy_from(m),
            None => {
                c.fill(0.0);
                for i in 0..self.a.nrows() {
                    c[(i, i)] = 1.0;
                }
            }
        }
    }

    fn is_output_constant(&self) -> bool {
        true
    }

    fn columns(&self) -> Option<usize> {
        Some(self.a.nrows())
    }
}
