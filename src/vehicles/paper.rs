//! The source paper's case assembled: the two-mass vehicle at the paper's variable speed over
//! ORE B176 vertical track irregularity.

use super::{TwoMassVehicle, VehicleModel};
use crate::error::Result;
use crate::excitation::{IrregularityLevel, MovingInput, OreB176, SinusoidalSpeed};

/// The paper's full model: [`TwoMassVehicle::paper`] on a [`ProfileInput`](crate::excitation::ProfileInput) moving at
/// [`SinusoidalSpeed::paper`] (`v(t) = (100/3.6)(1 + 0.4 sin(πt/120))` m/s), state
/// `y = [x₁, x₂, ẋ₁, ẋ₂, s]` with `s` the two track-filter states, outputs in the paper's order
/// `x₁, x₂, u, v₁, v₂, a₁, a₂` ([`TwoMassVehicle::PAPER_OUTPUT_LABELS`]).
pub type PaperModel = VehicleModel<SinusoidalSpeed>;

/// Builds the paper's case with the moving-input `model` (the paper's frozen-speed filter
/// [`MovingInput::Frozen`], or the exact time transformation [`MovingInput::Exact`]) and the
/// track irregularity `level`, in the paper's convention: the ORE B176 density read as
/// two-sided, white noise `E[w(t₁)w(t₂)] = 2π S₀ δ(t₂ − t₁)`, `S₀ = A Ωc²`.
///
/// ```
/// use randvib::excitation::{IrregularityLevel, MovingInput};
/// use randvib::vehicles::paper_case;
/// use randvib::LinearSystem;
/// let model = paper_case(MovingInput::Exact, IrregularityLevel::Low)?;
/// assert_eq!(model.state_dim(), 6);
/// # Ok::<(), randvib::Error>(())
/// ```
///
/// # Errors
/// None for the built-in parameters; the signature carries the construction errors of the
/// pieces it composes.
pub fn paper_case(model: MovingInput, level: IrregularityLevel) -> Result<PaperModel> {
    TwoMassVehicle::paper().on_profile(&OreB176::paper(level), SinusoidalSpeed::paper(), model)
}
