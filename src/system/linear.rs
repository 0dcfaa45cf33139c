//! The [`LinearSystem`] and [`OutputMap`] traits.

use faer::{ColMut, Mat, MatMut};

/// A linear time-varying system driven by white noise,
/// `y' = A(t) y + B(t) w(t) + f(t)` with `E[w(t) w(s)ᵀ] = W δ(t − s)`.
///
/// Implementors write `A(t)`, `B(t)` and `W` into storage the caller provides (already of the
/// right shape), so a stepper can evaluate the system every step without allocating. The
/// methods are infallible: validate parameters in your constructor. Steppers check their own
/// results for non-finite values, so a NaN that slips through is reported, not returned.
///
/// Optional capabilities have defaults: no forcing, time-varying, no breakpoints, and `Ȧ(t)` not
/// provided (zeros for a time-invariant system).
pub trait LinearSystem {
    /// Dimension `n` of the state `y`.
    fn state_dim(&self) -> usize;

    /// Dimension `m` of the white noise `w`.
    fn noise_dim(&self) -> usize;

    /// Writes the drift matrix `A(t)` (`n × n`) into `a`.
    fn drift_into(&self, t: f64, a: MatMut<'_, f64>);

    /// Writes the noise input matrix `B(t)` (`n × m`) into `b`.
    fn diffusion_into(&self, t: f64, b: MatMut<'_, f64>);

    /// Writes the noise intensity `W` (`m × m`, symmetric positive semidefinite) into `w`,
    /// where `E[w(t) w(s)ᵀ] = W δ(t − s)`. For a scalar white noise of two-sided power spectral
    /// density `S₀` (per rad/s), `W = 2π S₀`.
    fn noise_intensity_into(&self, w: MatMut<'_, f64>);

    /// Writes the deterministic forcing `f(t)` (length `n`) into `f`. Default: zero.
    fn forcing_into(&self, t: f64, f: ColMut<'_, f64>) {
        let _ = t;
        let mut f = f;
        f.fill(0.0);
    }

    /// Whether [`forcing_into`](Self::forcing_into) can be non-zero. Default: `false`.
    fn has_forcing(&self) -> bool {
        false
    }

    /// Whether `A` and `B` are constant in time, so steppers may cache factorizations and
    /// transition matrices. Default: `false`.
    fn is_time_invariant(&self) -> bool {
        false
    }

    /// Times at which `A(t)`, `B(t)` or `f(t)` is not smooth (a kink or a jump, e.g. the
    /// table times of a [`PiecewiseLinearSpeed`](crate::excitation::PiecewiseLinearSpeed)),
    /// in any order. Adaptive runs land a step on each one inside the run and never step
    /// across it; fixed-step runs ignore them. Default: none.
    fn breakpoints(&self) -> Vec<f64> {
        Vec::new()
    }

    /// Writes the time derivative `Ȧ(t) = dA/dt` (`n × n`) into `a_dot` and returns `true`,
    /// or returns `false` (leaving `a_dot` unspecified) when the system does not provide it;
    /// callers that need `Ȧ` (the second derivative of an output, for the spectral moment
    /// `λ₄` of the [`response`](crate::response) statistics) then take central differences
    /// of [`drift_into`](Self::drift_into), two more evaluations. At a
    /// [breakpoint](Self::breakpoints) either one-sided derivative may be written.
    ///
    /// Default: zeros for a [time-invariant](Self::is_time_invariant) system, else not
    /// provided. An implementation must be the exact derivative: it is used as given (the
    /// tests of the crate's own systems compare theirs with central differences).
    fn drift_rate_into(&self, t: f64, a_dot: MatMut<'_, f64>) -> bool {
        let _ = t;
        if self.is_time_invariant() {
            let mut a_dot = a_dot;
            a_dot.fill(0.0);
            true
        } else {
            false
        }
    }
}

/// A linear output map `z(t) = C(t) y(t)` with no direct noise feedthrough.
///
/// The variance of output `i` is `cᵢ K cᵢᵀ` for row `cᵢ` of `C(t)` and state covariance `K`.
pub trait OutputMap {
    /// Number of outputs (rows of `C`).
    fn output_dim(&self) -> usize;

    /// Writes `C(t)` (`output_dim × n`) into `c`.
    fn output_into(&self, t: f64, c: MatMut<'_, f64>);

    /// Whether `C` is constant in time. Default: `false`.
    fn is_output_constant(&self) -> bool {
        false
    }

    /// The number of state components `n` the rows act on, when the map knows it (a constant
    /// matrix does). The propagation driver and the Monte Carlo engine check it against the
    /// system before writing `C(t)` into `output_dim × n` storage. Default: `None` (the map
    /// accepts whatever `n` it is given).
    fn columns(&self) -> Option<usize> {
        None
    }

    /// Whether output `index` exists as a row of `C(t)`: `false` for an output that would
    /// carry white noise directly (the slope `u̇` of a profile whose density decays only like
    /// `Ω⁻²`), whose row is then written as zeros. A [`Series`](crate::system::Series) refuses a
    /// structure that reads an undefined output. Default: `true`.
    fn output_defined(&self, index: usize) -> bool {
        let _ = index;
        true
    }

    /// Writes the time derivative `Ċ(t)` (`output_dim × n`) into `c_dot` and returns `true`,
    /// or returns `false` (leaving `c_dot` unspecified) when the map does not provide it.
    /// A [`Series`](crate::system::Series) needs it of its filter to provide its own
    /// [`drift_rate_into`](LinearSystem::drift_rate_into): the coupling block `E_s C_f(t)` varies
    /// with the filter's map.
    ///
    /// Default: zeros for a [constant](Self::is_output_constant) map, else not provided. An
    /// implementation must be the exact derivative.
    fn output_rate_into(&self, t: f64, c_dot: MatMut<'_, f64>) -> bool {
        let _ = t;
        if self.is_output_constant() {
            let mut c_dot = c_dot;
            c_dot.fill(0.0);
            true
        } else {
            false
        }
    }
}

/// A constant matrix is an output map.
impl OutputMap for Mat<f64> {
    fn output_dim(&self) -> usize {
        self.nrows()
    }

    fn output_into(&self, _t: f64, c: MatMut<'_, f64>) {
        let mut c = c;
        c.copy_from(self);
    }

    fn is_output_constant(&self) -> bool {
        true
    }

    fn columns(&self) -> Option<usize> {
        Some(self.ncols())
    }
}

/// A system with outputs: an excitation source (a shaping filter) whose outputs `z = C(t) s`
/// can drive another system through [`series`](crate::system::series).
pub trait Filter: LinearSystem + OutputMap {}

impl<T: LinearSystem + OutputMap + ?Sized> Filter for T {}

macro_rules! forward_linear_system {
    ($($ty:ty),*) => {$(
        impl<S: LinearSystem + ?Sized> LinearSystem for $ty {
            fn state_dim(&self) -> usize { (**self).state_dim() }
            fn noise_dim(&self) -> usize { (**self).noise_dim() }
            fn drift_into(&self, t: f64, a: MatMut<'_, f64>) { (**self).drift_into(t, a) }
            fn diffusion_into(&self, t: f64, b: MatMut<'_, f64>) { (**self).diffusion_into(t, b) }
            fn noise_intensity_into(&self, w: MatMut<'_, f64>) { (**self).noise_intensity_into(w) }
            fn forcing_into(&self, t: f64, f: ColMut<'_, f64>) { (**self).forcing_into(t, f) }
            fn has_forcing(&self) -> bool { (**self).has_forcing() }
            fn is_time_invariant(&self) -> bool { (**self).is_time_invariant() }
            fn breakpoints(&self) -> Vec<f64> { (**self).breakpoints() }
            fn drift_rate_into(&self, t: f64, a_dot: MatMut<'_, f64>) -> bool {
                (**self).drift_rate_into(t, a_dot)
            }
        }
        impl<S: OutputMap + ?Sized> OutputMap for $ty {
            fn output_dim(&self) -> usize { (**self).output_dim() }
            fn output_into(&self, t: f64, c: MatMut<'_, f64>) { (**self).output_into(t, c) }
            fn is_output_constant(&self) -> bool { (**self).is_output_constant() }
            fn columns(&self) -> Option<usize> { (**self).columns() }
            fn output_defined(&self, index: usize) -> bool { (**self).output_defined(index) }
            fn output_rate_into(&self, t: f64, c_dot: MatMut<'_, f64>) -> bool {
                (**self).output_rate_into(t, c_dot)
            }
        }
    )*};
}

forward_linear_system!(&S, Box<S>, std::sync::Arc<S>);
