//! Ready vehicle models, built with the [`MechanicalBuilder`](crate::system::MechanicalBuilder).
//!
//! - [`TwoMassVehicle`]: the source paper's two-mass railway vehicle (bogie on the track through
//!   the primary suspension, car body on the bogie through the secondary suspension).
//! - [`paper_case`]: that vehicle at the paper's variable speed over ORE B176 track, as one
//!   [`LinearSystem`](crate::LinearSystem).
//! - [`HalfCar`]: body bounce and pitch on two axles, one road track.
//! - [`RailVehicle`]: a four-axle railway vehicle (car body and two bogies in bounce and
//!   pitch, four wheelsets on the track).
//! - [`TwoRailVehicle`]: that vehicle on two rails, with roll of the body, the bogies and
//!   the wheelsets, excited by the cross-level of the track
//!   ([`MultiProfileInput::two_rails`](crate::excitation::MultiProfileInput::two_rails)).
//! - [`MultiAxleModel`]: such a vehicle on one profile read at every axle
//!   ([`MultiPointInput`](crate::excitation::MultiPointInput), Padé wheelbase delays), with
//!   named outputs.
//! - [`RigidModel`]: rigid bodies in bounce, pitch and roll, their springs and dampers assembled by
//!   the mechanical builder between points and moved to body coordinates.
//! - [`QuarterCar`]: body on wheel on road (optional tyre damping), with body acceleration,
//!   suspension travel and dynamic tyre load as named outputs, for an ISO 8608 road.

mod half_car;
mod multi_axle;
mod paper;
pub mod quarter_car;
mod rail_vehicle;
mod rigid;
mod two_mass;
mod two_rail_vehicle;

use crate::excitation::ProfileInput;
use crate::system::{Series, Structure};

/// A mechanical structure on a random profile (rail track or road) moving at speed profile `P`:
/// the type [`TwoMassVehicle::on_profile`] returns, spelled once so callers need not write
/// `Series<ProfileInput<P>, Structure>`.
pub type VehicleModel<P> = Series<ProfileInput<P>, Structure>;

pub use half_car::{HalfCar, HalfCarParameters};
pub use multi_axle::MultiAxleModel;
pub use paper::{PaperModel, paper_case};
pub use quarter_car::{QuarterCar, QuarterCarParameters};
pub use rail_vehicle::{RailVehicle, RailVehicleParameters};
pub use rigid::RigidModel;
pub use two_mass::{TwoMassParameters, TwoMassVehicle};
pub use two_rail_vehicle::{TwoRailParameters, TwoRailVehicle};
