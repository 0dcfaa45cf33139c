//! The two path schemes: what one step does to a path, `y₁ = Φ y₀ + g + L z`.
//!
//! A [`PathScheme`] is shaped like the covariance stepper: `step(system, t, h, out)` fills
//! the step's transition `Φ`, noise factor `L` (rank `r`) and forcing response `g` from the
//! system's matrices, evaluated through [`SystemMatrices`]. The batch kernel then applies
//! them to every path.

use crate::discretize::Discretization;
use crate::error::Result;
use crate::linalg::small::cholesky::PivotedCholesky;
use crate::system::{LinearSystem, SystemMatrices};
use crate::time::Stepper;
use std::ops::Range;

/// Relative pivot tolerance of the rank-revealing factor of `Q_d`.
pub(super) const RANK_RTOL: f64 = 1e-13;

/// How paths advance over one step.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Scheme {
    /// Exact discretization with `A`, `Q`, `f` frozen at the step midpoint (unbiased for
    /// time-invariant systems).
    #[default]
    Exact,
    /// Euler–Maruyama. Biased at first order in `h`; for comparison only.
    EulerMaruyama,
}

impl Scheme {
    /// A per-thread workspace of this scheme for `system`.
    pub(super) fn stepper<S: LinearSystem + ?Sized>(
        self,
        system: &S,
    ) -> Result<Box<dyn PathScheme<S> + Send>> {
        Ok(match self {
            Scheme::Exact => Box::new(ExactStep::new(system)?),
            Scheme::EulerMaruyama => Box::new(EulerMaruyamaStep::new(system)?),
        })
    }
}

/// One step of a chunk: its time, length, transition, noise factor and forcing response
/// (column-major `n × n` `phi` and `lf`, of which `lf`'s first `rank` columns are used).
pub(super) struct StepEntry {
    pub(super) t: f64,
    pub(super) h: f64,
    /// Observation slots (of the chunk) at the end of the step.
    pub(super) obs: Range<usize>,
    pub(super) rank: usize,
    pub(super) phi: Vec<f64>,
    pub(super) lf: Vec<f64>,
    pub(super) g: Vec<f64>,
}

impl StepEntry {
    pub(super) fn new(n: usize) -> Self {
        Self {
            t: 0.0,
            h: 0.0,
            obs: 0..0,
            rank: 0,
            phi: vec![0.0; n * n],
            lf: vec![0.0; n * n],
            g: vec![0.0; n],
        }
    }
}

/// One step of a path scheme: fills `out` with the transition of `system` from `t` to
/// `t + h`. Allocates nothing after construction.
pub(super) trait PathScheme<S: LinearSystem + ?Sized>: Stepper {
    /// # Errors
    /// The system's evaluation errors ([`SystemMatrices::evaluate`]) and discretization
    /// errors.
    fn step(&mut self, system: &S, t: f64, h: f64, out: &mut StepEntry) -> Result<()>;
}

/// The exact step with `A`, `Q`, `f` frozen at the midpoint: `Φ = e^{Ah}`, `L Lᵀ = Q_d`,
/// `g = Γ f(t + h/2)`; `Φ`, `L`, `Γ` cached for time-invariant systems.
struct ExactStep {
    sys: SystemMatrices,
    disc: Discretization,
    factor: PivotedCholesky,
    /// Step length whose Φ, L, Γ are cached (time-invariant systems only).
    cached_h: Option<f64>,
    c_phi: Vec<f64>,
    c_lf: Vec<f64>,
    c_gamma: Vec<f64>,
    c_rank: usize,
}

impl ExactStep {
    fn new<S: LinearSystem + ?Sized>(system: &S) -> Result<Self> {
        let n = system.state_dim();
        Ok(Self {
            sys: SystemMatrices::for_system(system)?,
            disc: Discretization::new(n),
            factor: PivotedCholesky::new(n),
            cached_h: None,
            c_phi: vec![0.0; n * n],
            c_lf: vec![0.0; n * n],
            c_gamma: vec![0.0; n * n],
            c_rank: 0,
        })
    }
}

impl Stepper for ExactStep {
    fn name(&self) -> &'static str {
        "exact"
    }

    fn order(&self) -> u32 {
        2
    }
}

impl<S: LinearSystem + ?Sized> PathScheme<S> for ExactStep {
    fn step(&mut self, system: &S, t: f64, h: f64, e: &mut StepEntry) -> Result<()> {
        let n = self.sys.state_dim();
        let forcing = system.has_forcing();
        let tm = t + 0.5 * h;
        let cache_hit = system.is_time_invariant() && self.cached_h == Some(h);
        if !cache_hit {
            self.sys.evaluate(system, tm)?;
            let (a, q) = (self.sys.a.as_ref(), self.sys.q.as_ref());
            if forcing {
                self.disc.compute_with_input(a, q, h)?;
            } else {
                self.disc.compute(a, q, h)?;
            }
            self.c_phi.copy_from_slice(self.disc.phi_slice());
            self.c_rank = self
                .factor
                .factor(n, self.disc.qd_slice(), RANK_RTOL, &mut self.c_lf);
            if forcing {
                self.c_gamma.copy_from_slice(self.disc.gamma_slice());
            }
            self.cached_h = if system.is_time_invariant() {
                Some(h)
            } else {
                None
            };
        } else if forcing {
            self.sys.evaluate(system, tm)?;
        }
        e.phi.copy_from_slice(&self.c_phi);
        e.lf.copy_from_slice(&self.c_lf);
        e.rank = self.c_rank;
        if forcing {
            let f = &self.sys.f;
            for i in 0..n {
                let mut s = 0.0;
                for j in 0..n {
                    s += self.c_gamma[i + j * n] * f[j];
                }
                e.g[i] = s;
            }
        } else {
            e.g.fill(0.0);
        }
        Ok(())
    }
}

/// Euler–Maruyama: `Φ = I + h A(t)`, `L Lᵀ = h Q(t)`, `g = h f(t)`.
struct EulerMaruyamaStep {
    sys: SystemMatrices,
    qv: Vec<f64>,
    factor: PivotedCholesky,
}

impl EulerMaruyamaStep {
    fn new<S: LinearSystem + ?Sized>(system: &S) -> Result<Self> {
        let n = system.state_dim();
        Ok(Self {
            sys: SystemMatrices::for_system(system)?,
            qv: vec![0.0; n * n],
            factor: PivotedCholesky::new(n),
        })
    }
}

impl Stepper for EulerMaruyamaStep {
    fn name(&self) -> &'static str {
        "euler-maruyama"
    }

    fn order(&self) -> u32 {
        1
    }
}

impl<S: LinearSystem + ?Sized> PathScheme<S> for EulerMaruyamaStep {
    fn step(&mut self, system: &S, t: f64, h: f64, e: &mut StepEntry) -> Result<()> {
        let n = self.sys.state_dim();
        self.sys.evaluate(system, t)?;
        let (a, q) = (&self.sys.a, &self.sys.q);
        for j in 0..n {
            for i in 0..n {
                e.phi[i + j * n] = if i == j { 1.0 } else { 0.0 } + h * a[(i, j)];
                self.qv[i + j * n] = h * q[(i, j)];
            }
        }
        e.rank = self.factor.factor(n, &self.qv, RANK_RTOL, &mut e.lf);
        if system.has_forcing() {
            for i in 0..n {
                e.g[i] = h * self.sys.f[i];
            }
        } else {
            e.g.fill(0.0);
        }
        Ok(())
    }
}
