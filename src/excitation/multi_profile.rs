//! Several independent random profiles, each read at every contact point, mixed into the
//! contact inputs: two rails (vertical level and cross-level), or two road tracks.
//!
//! Profile `k` (`k = 0 … K−1`) is a [`MultiPointInput`] on the state `z_k`, read at the same
//! offsets `d_j` under the same speed `v(t)`, driven by its own spatial white noise. A vehicle
//! has `C` input channels at every contact point (left and right rail: `C = 2`), and channel
//! `c` at point `j` reads the constant combination
//!
//! $$ u_{jc} = \sum_k M_{ck}\\, u_k(x - d_j), \qquad \dot u_{jc} = \sum_k M_{ck}\\, \dot u_{k,j}, $$
//!
//! `M` the `C × K` mixing matrix. The state is `z = [z_0; …; z_{K−1}]`, the drift and noise
//! input are block diagonal (`v(t) 𝔽_k`, `√v(t) 𝔾_k`), the noise intensities `diag(W_k)`,
//! and the inputs are ordered point by point: `u = [u_{00}, u_{01}, …, u_{0,C−1}, u_{10}, …]`,
//! then the same order for `u̇`. A structure declares its input points in that order.
//!
//! **Two rails.** With the vertical level `z_v` and the cross-level `c` of the track, the left
//! and right rails are `z_v ± b θ_c` for a cross-level angle `θ_c` over `2b`, or `z_v ± Δ/2`
//! for a height difference `Δ` ([`CrossLevelForm`]): the mixing matrix is
//! `[[1, b], [1, −b]]` or `[[1, ½], [1, −½]]`. Level and cross-level are taken as independent
//! (their cross-spectrum is not part of the standard spectra). Left and right road tracks
//! with a coherence `γ²(Ω)` are the same construction on the half-sum and half-difference
//! profiles (`M = [[1, 1], [1, −1]]`, densities `(1 ± γ) S/2`); independent tracks are
//! `M = I`.
//!
//! **Conventions.** Each spectrum becomes a shaping filter in its own convention (one- or
//! two-sided, cyclic or angular), so profiles of different conventions combine correctly.
//! What cannot be reconciled is a profile of the wrong kind: [`MultiProfileInput::two_rails`]
//! refuses a level that is not a vertical level and a cross-level that is not the declared
//! form ([`ProfileQuantity`]), as an [`Error::Incompatible`].
//!
//! Every profile's delays are sized by the same [`DelayOptions`]; each reports its own
//! [`DelayAccuracy`] ([`MultiProfileInput::accuracy`]). Because the profiles are independent,
//! the whole is exact with respect to the spatial models except for the Padé delays, for any
//! speed history, and its stationary covariance is block diagonal.

use super::multi_point::{DelayAccuracy, DelayOptions, MultiPointInput};
use super::shaping::{ProfileQuantity, ToShapingFilter};
use super::speed::SpeedProfile;
use crate::error::{Error, Result};
use crate::system::{LinearSystem, OutputMap};
use faer::{Mat, MatMut, MatRef};

/// The unit of the cross-level profile given to [`MultiProfileInput::two_rails`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum CrossLevelForm {
    /// An angle (rad) over the distance `2b` between the contact points (ORE B176): rails at
    /// `z_v ± b θ_c`.
    Angle {
        /// The half gauge `b` (m) the angle spectrum is defined over — for ORE B176
        /// [`OreB176Rails::HALF_GAUGE`](super::OreB176Rails::HALF_GAUGE) = 0.75, whatever the
        /// vehicle's own contact spacing: the rails are `z_v ± b θ_c` with this `b`.
        half_gauge: f64,
    },
    /// A height difference `Δ` of the rails (m, FRA): rails at `z_v ± Δ/2`.
    HeightDifference,
}

/// Several independent random profiles read at every contact point and mixed into `C` input
/// channels per point (see the [module docs](self)).
#[derive(Clone, Debug)]
pub struct MultiProfileInput<P> {
    parts: Vec<MultiPointInput<P>>,
    /// First state of each part.
    starts: Vec<usize>,
    /// `M` (channels × profiles).
    mix: Mat<f64>,
    /// Input rows `ℍ` ((points · channels) × N) and `ℍ𝔽`.
    h: Mat<f64>,
    hf: Mat<f64>,
}

impl<P: SpeedProfile + Clone> MultiProfileInput<P> {
    /// The profiles of `spectra` (independent), read at `offsets` behind the first contact
    /// point under `speed`, mixed by `mix` (`C × K`, channel `c` reads `Σ_k M_ck u_k`), every
    /// profile's delays sized by `delays`.
    ///
    /// # Errors
    /// [`Error::InvalidModel`] for no profile, no channel, or a profile that no channel reads
    /// (a zero column of `mix`); [`Error::DimensionMismatch`] if `mix` has not one column per
    /// profile; [`Error::NonFinite`] for a non-finite entry of `mix`; the errors of
    /// [`MultiPointInput::new`] (offsets, delays, filters).
    pub fn new(
        spectra: &[&dyn ToShapingFilter],
        mix: MatRef<'_, f64>,
        speed: P,
        offsets: &[f64],
        delays: DelayOptions,
    ) -> Result<Self> {
        if spectra.is_empty() {
            return Err(Error::InvalidModel {
                what: "no profile given to MultiProfileInput::new",
                hint: "pass at least one spectrum or shaping filter",
            });
        }
        if mix.nrows() == 0 {
            return Err(Error::InvalidModel {
                what: "the mixing matrix has no row (no input channel per contact point)",
                hint: "give one row per channel (for two rails: left and right)",
            });
        }
        crate::check::shape(
            "mixing matrix M (channels × profiles)",
            mix,
            mix.nrows(),
            spectra.len(),
        )?;
        crate::check::finite_mat("mixing matrix M (channels × profiles)", mix)?;
        for k in 0..mix.ncols() {
            if (0..mix.nrows()).all(|c| mix[(c, k)] == 0.0) {
                return Err(Error::InvalidModel {
                    what: "a profile is read by no input channel (a zero column of the mixing matrix M)",
                    hint: "drop the profile or give its column a non-zero weight",
                });
            }
        }
        let parts = spectra
            .iter()
            .map(|s| MultiPointInput::new(*s, speed.clone(), offsets, delays))
            .collect::<Result<Vec<_>>>()?;
        let mut starts = Vec::with_capacity(parts.len());
        let mut n = 0;
        for p in &parts {
            starts.push(n);
            n += LinearSystem::state_dim(p);
        }
        let (np, nc) = (offsets.len(), mix.nrows());
        let mut h = Mat::<f64>::zeros(np * nc, n);
        let mut hf = Mat::<f64>::zeros(np * nc, n);
        for (k, part) in parts.iter().enumerate() {
            let (hk, hfk) = (part.profile_rows(), part.slope_rows());
            for j in 0..np {
                for c in 0..nc {
                    let w = mix[(c, k)];
                    if w == 0.0 {
                        continue;
                    }
                    for s in 0..hk.ncols() {
                        h[(j * nc + c, starts[k] + s)] += w * hk[(j, s)];
                        hf[(j * nc + c, starts[k] + s)] += w * hfk[(j, s)];
                    }
                }
            }
        }
        Ok(Self {
            parts,
            starts,
            mix: mix.to_owned(),
            h,
            hf,
        })
    }

    /// Two rails: the vertical level `level` and the cross-level `cross_level` (independent),
    /// mixed into the left and right rails by `form` (channel 0 left, 1 right at every
    /// contact point).
    ///
    /// # Errors
    /// [`Error::Incompatible`] if `level` declares itself other than a vertical level, or
    /// `cross_level` other than a cross-level of `form` (an ORE B176 cross-level is an angle,
    /// an FRA cross-level a height difference; a gauge or alignment profile is lateral);
    /// [`Error::NonPositive`] for a half gauge that is not positive and finite; the errors of
    /// [`new`](Self::new).
    pub fn two_rails<L: ToShapingFilter, X: ToShapingFilter>(
        level: &L,
        cross_level: &X,
        form: CrossLevelForm,
        speed: P,
        offsets: &[f64],
        delays: DelayOptions,
    ) -> Result<Self> {
        match level.quantity() {
            ProfileQuantity::Unspecified | ProfileQuantity::VerticalLevel => {}
            _ => {
                return Err(Error::Incompatible {
                    what: "the `level` profile of two_rails is not a vertical level (it declares a cross-level, gauge or alignment spectrum)",
                    hint: "pass the vertical-level spectrum of the track as `level` (for example OreB176::vertical)",
                });
            }
        }
        let half = match form {
            CrossLevelForm::Angle { half_gauge } => {
                crate::check::positive("half gauge b of CrossLevelForm::Angle (m)", half_gauge)?;
                match cross_level.quantity() {
                    ProfileQuantity::Unspecified | ProfileQuantity::CrossLevelAngle => {}
                    ProfileQuantity::CrossLevelHeight => {
                        return Err(Error::Incompatible {
                            what: "the `cross_level` profile of two_rails is a rail height difference (m), but the form says an angle",
                            hint: "pass CrossLevelForm::HeightDifference for a height-difference spectrum (FRA), Angle { half_gauge } for an angle spectrum (ORE B176)",
                        });
                    }
                    _ => {
                        return Err(Error::Incompatible {
                            what: "the `cross_level` profile of two_rails is not a cross-level (it declares a vertical level, gauge or alignment spectrum)",
                            hint: "pass a cross-level spectrum (OreB176Rails::cross_level, FraGeometry with FraComponent::CrossLevel)",
                        });
                    }
                }
                half_gauge
            }
            CrossLevelForm::HeightDifference => {
                match cross_level.quantity() {
                    ProfileQuantity::Unspecified | ProfileQuantity::CrossLevelHeight => {}
                    ProfileQuantity::CrossLevelAngle => {
                        return Err(Error::Incompatible {
                            what: "the `cross_level` profile of two_rails is an angle (rad), but the form says a height difference",
                            hint: "pass CrossLevelForm::Angle { half_gauge } for an angle spectrum (ORE B176), HeightDifference for a height-difference spectrum (FRA)",
                        });
                    }
                    _ => {
                        return Err(Error::Incompatible {
                            what: "the `cross_level` profile of two_rails is not a cross-level (it declares a vertical level, gauge or alignment spectrum)",
                            hint: "pass a cross-level spectrum (OreB176Rails::cross_level, FraGeometry with FraComponent::CrossLevel)",
                        });
                    }
                }
                0.5
            }
        };
        let mix = faer::mat![[1.0, half], [1.0, -half]];
        Self::new(&[level, cross_level], mix.as_ref(), speed, offsets, delays)
    }
}

impl<P: SpeedProfile> MultiProfileInput<P> {
    /// Checks that with the first contact point at `x₀` (m from the start of the profiles) at
    /// `t = 0` every contact point is on them (`x₀ ≥ d_{p−1}`), as
    /// [`MultiPointInput::starting_at`], and returns the input unchanged.
    ///
    /// # Errors
    /// [`Error::OutOfRange`] if the rear contact point would start before the profiles begin.
    pub fn starting_at(self, x0: f64) -> Result<Self> {
        let mut parts = Vec::with_capacity(self.parts.len());
        for p in self.parts {
            parts.push(p.starting_at(x0)?);
        }
        Ok(Self { parts, ..self })
    }

    /// The profiles, each on the same offsets and speed.
    pub fn profiles(&self) -> &[MultiPointInput<P>] {
        &self.parts
    }

    /// What the delays of profile `k` achieve, for every profile.
    pub fn accuracy(&self) -> Vec<&DelayAccuracy> {
        self.parts.iter().map(MultiPointInput::accuracy).collect()
    }

    /// The mixing matrix `M` (channels × profiles).
    pub fn mix(&self) -> MatRef<'_, f64> {
        self.mix.as_ref()
    }

    /// Number `C` of input channels per contact point.
    pub fn channels(&self) -> usize {
        self.mix.nrows()
    }

    /// The contact-point offsets `[0, d₁, …]` (m).
    pub fn offsets(&self) -> &[f64] {
        self.parts[0].offsets()
    }

    /// The speed profile.
    pub fn speed_profile(&self) -> &P {
        self.parts[0].speed_profile()
    }

    /// The first state of profile `k` in `z`, for every profile.
    pub fn profile_starts(&self) -> &[usize] {
        &self.starts
    }

    /// The rows `ℍ` ((points · channels) × N): `u_{jc} = ℍ_{jC+c} z`.
    pub fn profile_rows(&self) -> MatRef<'_, f64> {
        self.h.as_ref()
    }

    /// The rows `ℍ𝔽`: `du_{jc}/dx = (ℍ𝔽)_{jC+c} z`.
    pub fn slope_rows(&self) -> MatRef<'_, f64> {
        self.hf.as_ref()
    }

    /// A structure driven through this input, as profile `k` alone sees it: with the
    /// structure's input matrix `E_s` over `r = [u; u̇]` (`u` point by point and channel by
    /// channel, `2 p C` columns) and output rows over `[x; u; u̇]`, returns `E_k` and the rows
    /// over `[x; u_k; u̇_k]` (`2p` input columns) in which profile `k` drives point `j`
    /// through `u_{jc} = M_ck u_k(x − d_j)`. Because the profiles are independent, the
    /// covariance of the outputs is the sum over `k` of the covariances of these
    /// single-profile systems; [`ProfileMonteCarlo`](crate::monte_carlo::ProfileMonteCarlo)
    /// runs each of them on realized profiles.
    ///
    /// # Errors
    /// [`Error::OutOfRange`] for `k` not below the number of profiles;
    /// [`Error::DimensionMismatch`] if `E_s` has not `2 p C` columns or the rows not
    /// `n_x + 2 p C`.
    pub fn single_profile_structure(
        &self,
        k: usize,
        e_s: MatRef<'_, f64>,
        rows: MatRef<'_, f64>,
    ) -> Result<(Mat<f64>, Mat<f64>)> {
        if k >= self.parts.len() {
            return Err(Error::OutOfRange {
                what: "profile index k of single_profile_structure",
                value: k as f64,
                min: 0.0,
                max: self.parts.len() as f64 - 1.0,
            });
        }
        let (np, nc, nx) = (self.offsets().len(), self.channels(), e_s.nrows());
        let p = np * nc;
        crate::check::shape("structure input matrix E_s", e_s, nx, 2 * p)?;
        crate::check::shape("output rows over [x; u; u̇]", rows, rows.nrows(), nx + 2 * p)?;
        let mut ek = Mat::<f64>::zeros(nx, 2 * np);
        let mut ck = Mat::<f64>::zeros(rows.nrows(), nx + 2 * np);
        for o in 0..rows.nrows() {
            for i in 0..nx {
                ck[(o, i)] = rows[(o, i)];
            }
        }
        for j in 0..np {
            for c in 0..nc {
                let w = self.mix[(c, k)];
                for i in 0..nx {
                    ek[(i, j)] += w * e_s[(i, j * nc + c)];
                    ek[(i, np + j)] += w * e_s[(i, p + j * nc + c)];
                }
                for o in 0..rows.nrows() {
                    ck[(o, nx + j)] += w * rows[(o, nx + j * nc + c)];
                    ck[(o, nx + np + j)] += w * rows[(o, nx + p + j * nc + c)];
                }
            }
        }
        Ok((ek, ck))
    }

    /// The stationary covariance of `z`: block diagonal, the profiles' own.
    ///
    /// # Errors
    /// The errors of [`MultiPointInput::stationary_covariance`].
    pub fn stationary_covariance(&self) -> Result<Mat<f64>> {
        let n = self.h.ncols();
        let mut k = Mat::<f64>::zeros(n, n);
        for (part, &s) in self.parts.iter().zip(&self.starts) {
            let pk = part.stationary_covariance()?;
            for j in 0..pk.ncols() {
                for i in 0..pk.nrows() {
                    k[(s + i, s + j)] = pk[(i, j)];
                }
            }
        }
        Ok(k)
    }
}

impl<P: SpeedProfile> LinearSystem for MultiProfileInput<P> {
    fn state_dim(&self) -> usize {
        self.h.ncols()
    }

    fn noise_dim(&self) -> usize {
        self.parts.len()
    }

    fn drift_into(&self, t: f64, a: MatMut<'_, f64>) {
        let mut a = a;
        a.fill(0.0);
        for (part, &s) in self.parts.iter().zip(&self.starts) {
            let n = LinearSystem::state_dim(part);
            part.drift_into(t, a.as_mut().submatrix_mut(s, s, n, n));
        }
    }

    fn diffusion_into(&self, t: f64, b: MatMut<'_, f64>) {
        let mut b = b;
        b.fill(0.0);
        for (k, (part, &s)) in self.parts.iter().zip(&self.starts).enumerate() {
            let n = LinearSystem::state_dim(part);
            part.diffusion_into(t, b.as_mut().submatrix_mut(s, k, n, 1));
        }
    }

    fn noise_intensity_into(&self, w: MatMut<'_, f64>) {
        let mut w = w;
        w.fill(0.0);
        for (k, part) in self.parts.iter().enumerate() {
            part.noise_intensity_into(w.as_mut().submatrix_mut(k, k, 1, 1));
        }
    }

    fn is_time_invariant(&self) -> bool {
        self.speed_profile().is_constant()
    }

    /// The speed profile's kinks.
    fn breakpoints(&self) -> Vec<f64> {
        self.speed_profile().kinks().to_vec()
    }

    /// The profiles' rates on the diagonal blocks.
    fn drift_rate_into(&self, t: f64, a_dot: MatMut<'_, f64>) -> bool {
        let mut a_dot = a_dot;
        a_dot.fill(0.0);
        for (part, &s) in self.parts.iter().zip(&self.starts) {
            let n = LinearSystem::state_dim(part);
            if !part.drift_rate_into(t, a_dot.as_mut().submatrix_mut(s, s, n, n)) {
                return false;
            }
        }
        true
    }
}

impl<P: SpeedProfile> OutputMap for MultiProfileInput<P> {
    /// Outputs `[u; u̇]`, point by point and channel by channel within a point.
    fn output_dim(&self) -> usize {
        2 * self.h.nrows()
    }

    fn output_into(&self, t: f64, c: MatMut<'_, f64>) {
        let mut c = c;
        let v = self.speed_profile().speed(t);
        let (p, n) = (self.h.nrows(), self.h.ncols());
        for j in 0..n {
            for i in 0..p {
                c[(i, j)] = self.h[(i, j)];
                c[(p + i, j)] = v * self.hf[(i, j)];
            }
        }
    }

    fn is_output_constant(&self) -> bool {
        self.speed_profile().is_constant()
    }

    /// Zero for the displacements, `v̇` times the slope rows for the velocities.
    fn output_rate_into(&self, t: f64, c_dot: MatMut<'_, f64>) -> bool {
        let mut c_dot = c_dot;
        let dv = self.speed_profile().acceleration(t);
        let (p, n) = (self.h.nrows(), self.h.ncols());
        for j in 0..n {
            for i in 0..p {
                c_dot[(i, j)] = 0.0;
                c_dot[(p + i, j)] = dv * self.hf[(i, j)];
            }
        }
        true
    }

    fn columns(&self) -> Option<usize> {
        Some(self.h.ncols())
    }
}
