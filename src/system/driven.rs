//! Driven systems and the names of their outputs.
//!
//! A [`DrivenSystem`] is a structure `ẋ = A_s(t) x + E_s(t) r` whose input vector `r` comes
//! from outside (in a [`Series`](super::Series), from a filter). [`Output`] names what a user
//! reads off such a structure (displacement, velocity or acceleration of a degree of freedom,
//! an input point's displacement or velocity); [`Location`] is where that output lives, by
//! index, in the series state.

use crate::error::{Error, Result};
use faer::MatMut;

/// What [`DrivenSystem::locate`]'s default reports as the defined names.
const NO_NAMES: &str = "none; this structure names nothing, select its outputs by Output::Location";

/// A system driven by a deterministic input vector `r`: `ẋ = A_s(t) x + E_s(t) r`.
///
/// Implemented by the mechanical [`Structure`](super::Structure); implement it for any other
/// structure to feed it from a filter with [`Series`](super::Series). Like
/// [`LinearSystem`](super::LinearSystem), methods write into storage of the right
/// shape and must overwrite all of it.
pub trait DrivenSystem {
    /// Dimension of the state `x`.
    fn state_dim(&self) -> usize;

    /// Dimension of the input vector `r`.
    fn input_dim(&self) -> usize;

    /// Writes `A_s(t)` (`state_dim × state_dim`) into `a`.
    fn drift_into(&self, t: f64, a: MatMut<'_, f64>);

    /// Writes `E_s(t)` (`state_dim × input_dim`) into `e`.
    fn input_matrix_into(&self, t: f64, e: MatMut<'_, f64>);

    /// Whether `A_s` and `E_s` are constant. Default: `false`.
    fn is_time_invariant(&self) -> bool {
        false
    }

    /// Resolves an [`Output`] (displacement, velocity or acceleration of a DOF, an input
    /// point's displacement or velocity, or an index [`Location`]) to a location in the series
    /// system. Default: index locations pass through unchanged and no names are known.
    ///
    /// # Errors
    /// [`Error::UnknownName`] for a name the structure does not define.
    fn locate(&self, output: &Output) -> Result<Location> {
        match (output, output.named()) {
            (Output::Location(l), _) => Ok(*l),
            (_, Some((kind, name))) => Err(Error::UnknownName {
                kind,
                name: name.to_owned(),
                known: NO_NAMES.to_owned(),
            }),
            (_, None) => Err(Error::UnknownName {
                kind: "output",
                name: output.label(),
                known: NO_NAMES.to_owned(),
            }),
        }
    }
}

macro_rules! forward_driven_system {
    ($($ty:ty),*) => {$(
        impl<S: DrivenSystem + ?Sized> DrivenSystem for $ty {
            fn state_dim(&self) -> usize { (**self).state_dim() }
            fn input_dim(&self) -> usize { (**self).input_dim() }
            fn drift_into(&self, t: f64, a: MatMut<'_, f64>) { (**self).drift_into(t, a) }
            fn input_matrix_into(&self, t: f64, e: MatMut<'_, f64>) {
                (**self).input_matrix_into(t, e)
            }
            fn is_time_invariant(&self) -> bool { (**self).is_time_invariant() }
            fn locate(&self, output: &Output) -> Result<Location> { (**self).locate(output) }
        }
    )*};
}

forward_driven_system!(&S, Box<S>, std::sync::Arc<S>);

/// Where an output of a [`Series`](super::Series) system lives, by index.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Location {
    /// Component `k` of the series state `y = [x; s]`.
    State(usize),
    /// Time derivative of component `k` of `y`: row `k` of the combined `A(t)`.
    StateRate(usize),
    /// Filter output `j` (component `j` of the structure's input vector `r`): row `j` of
    /// `[0, C_f(t)]`.
    FilterOutput(usize),
}

/// An output of a [`Series`](super::Series) system, by name or by [`Location`].
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Output {
    /// Displacement `q` of a named DOF.
    Displacement(String),
    /// Velocity `q̇` of a named DOF.
    Velocity(String),
    /// Acceleration `q̈` of a named DOF (its row of `A(t)`).
    Acceleration(String),
    /// Displacement `u` of a named input point (a filter output).
    InputDisplacement(String),
    /// Velocity `u̇` of a named input point (a filter output).
    InputVelocity(String),
    /// An output given by index.
    Location(Location),
}

impl Output {
    /// Displacement of DOF `name`.
    pub fn displacement(name: impl Into<String>) -> Self {
        Self::Displacement(name.into())
    }

    /// Velocity of DOF `name`.
    pub fn velocity(name: impl Into<String>) -> Self {
        Self::Velocity(name.into())
    }

    /// Acceleration of DOF `name`.
    pub fn acceleration(name: impl Into<String>) -> Self {
        Self::Acceleration(name.into())
    }

    /// Displacement `u` of input point `name`.
    pub fn input(name: impl Into<String>) -> Self {
        Self::InputDisplacement(name.into())
    }

    /// Velocity `u̇` of input point `name`.
    pub fn input_velocity(name: impl Into<String>) -> Self {
        Self::InputVelocity(name.into())
    }

    /// The kind and name of a named output, `None` for [`Output::Location`].
    pub fn named(&self) -> Option<(&'static str, &str)> {
        match self {
            Output::Displacement(n) | Output::Velocity(n) | Output::Acceleration(n) => {
                Some(("degree of freedom", n))
            }
            Output::InputDisplacement(n) | Output::InputVelocity(n) => Some(("input point", n)),
            Output::Location(_) => None,
        }
    }

    /// A short label such as `"bogie acceleration"` or `"state 3"`.
    pub fn label(&self) -> String {
        match self {
            Output::Displacement(n) => format!("{n} displacement"),
            Output::Velocity(n) => format!("{n} velocity"),
            Output::Acceleration(n) => format!("{n} acceleration"),
            Output::InputDisplacement(n) => format!("{n} input displacement"),
            Output::InputVelocity(n) => format!("{n} input velocity"),
            Output::Location(Location::State(k)) => format!("state {k}"),
            Output::Location(Location::StateRate(k)) => format!("rate of state {k}"),
            Output::Location(Location::FilterOutput(j)) => format!("filter output {j}"),
        }
    }
}
