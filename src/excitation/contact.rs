//! What a vehicle needs of the input that feeds its contact points: the rows that read the
//! profile and its slope from the input's state, the speed, and the stationary start.
//!
//! An input on the state `z` drives a structure whose input vector is `r = [u; u̇]`, with
//!
//! $$ u = \mathbb H z, \qquad \dot u = v(t)\\, \mathbb H \mathbb F z , $$
//!
//! `ℍ` the [`profile_rows`](ContactInput::profile_rows) and `ℍ𝔽` the
//! [`slope_rows`](ContactInput::slope_rows) (the spatial derivative). The input is an
//! autonomous, stationary [`LinearSystem`] whose covariance
//! [`stationary_covariance`](ContactInput::stationary_covariance) does not depend on the
//! speed: [`MultiPointInput`](super::MultiPointInput) (one profile at several points) and
//! [`MultiProfileInput`](super::MultiProfileInput) (several independent profiles mixed into
//! several channels per point) are the crate's.

use super::speed::SpeedProfile;
use crate::error::Result;
use crate::system::{LinearSystem, OutputMap};
use faer::{Mat, MatRef};

/// The input of a multi-axle vehicle (see the [module docs](self)).
pub trait ContactInput: LinearSystem + OutputMap {
    /// The speed profile.
    type Speed: SpeedProfile;

    /// The speed profile `v(t)`.
    fn speed_profile(&self) -> &Self::Speed;

    /// `ℍ` (inputs × N): `u = ℍ z`.
    fn profile_rows(&self) -> MatRef<'_, f64>;

    /// `ℍ𝔽` (inputs × N): `du/dx = ℍ𝔽 z`, so `u̇ = v(t) ℍ𝔽 z`.
    fn slope_rows(&self) -> MatRef<'_, f64>;

    /// The stationary covariance of `z` (the same at every speed).
    ///
    /// # Errors
    /// Implementation-specific (the errors of the Lyapunov solve for the crate's inputs).
    fn stationary_covariance(&self) -> Result<Mat<f64>>;
}

impl<P: SpeedProfile> ContactInput for super::MultiPointInput<P> {
    type Speed = P;
    fn speed_profile(&self) -> &P {
        super::MultiPointInput::speed_profile(self)
    }
    fn profile_rows(&self) -> MatRef<'_, f64> {
        super::MultiPointInput::profile_rows(self)
    }
    fn slope_rows(&self) -> MatRef<'_, f64> {
        super::MultiPointInput::slope_rows(self)
    }
    fn stationary_covariance(&self) -> Result<Mat<f64>> {
        super::MultiPointInput::stationary_covariance(self)
    }
}

impl<P: SpeedProfile> ContactInput for super::MultiProfileInput<P> {
    type Speed = P;
    fn speed_profile(&self) -> &P {
        super::MultiProfileInput::speed_profile(self)
    }
    fn profile_rows(&self) -> MatRef<'_, f64> {
        super::MultiProfileInput::profile_rows(self)
    }
    fn slope_rows(&self) -> MatRef<'_, f64> {
        super::MultiProfileInput::slope_rows(self)
    }
    fn stationary_covariance(&self) -> Result<Mat<f64>> {
        super::MultiProfileInput::stationary_covariance(self)
    }
}
