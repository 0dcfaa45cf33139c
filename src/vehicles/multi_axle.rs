//! A multi-axle vehicle on one random profile: a [`RigidModel`] fed by a
//! [`MultiPointInput`] through a [`Series`], with named output rows.
//!
//! An output is a row `c = [c_x, c_u, c_u̇]` over the structure's state and input vector
//! `[x; u; u̇]` (point accelerations, suspension travel, element forces); on the series
//! state `y = [x; z]` it is
//!
//! $$ c_y(t) = \big[\\, c_x,\\; c_u \mathbb H + v(t)\\, c_{\dot u} \mathbb H \mathbb F \\,\big], $$
//!
//! precomputed as two constant rows so that evaluating `C(t)` allocates nothing.

use super::rigid::RigidModel;
use crate::error::{Error, Result, name_list};
use crate::excitation::{ContactInput, MultiPointInput, SpeedProfile};
use crate::system::{LinearSystem, OutputMap, Series};
use faer::{ColMut, Mat, MatMut, MatRef};

/// A multi-axle vehicle on one random profile: a [`RigidModel`] fed by a
/// [`MultiPointInput`] through a [`Series`], with named output rows.
///
/// An output is a row `c = [c_x, c_u, c_u̇]` over the structure's state and input vector
/// `[x; u; u̇]` (point accelerations, suspension travel, element forces); on the series
/// state `y = [x; z]` it is
///
/// $$ c_y(t) = \big[\\, c_x,\\; c_u \mathbb H + v(t)\\, c_{\dot u} \mathbb H \mathbb F \\,\big], $$
///
/// precomputed as two constant rows so that evaluating `C(t)` allocates nothing.
///
/// A vehicle of several axles on one profile at speed profile `P`: the
/// [`LinearSystem`] `y = [x; z]` of [`Series`]`<`[`MultiPointInput`]`<P>, RigidModel>` with
/// the vehicle's named outputs. With `I = `[`MultiProfileInput`](crate::excitation::MultiProfileInput)`<P>`
/// the axles read several profiles (two rails), through the same [`ContactInput`] rows.
#[derive(Clone, Debug)]
pub struct MultiAxleModel<P, I = MultiPointInput<P>> {
    series: Series<I, RigidModel>,
    catalogue: Vec<(String, Vec<f64>)>,
    labels: Vec<String>,
    /// `c_x` rows (outputs × nx).
    cx: Mat<f64>,
    /// `c_u ℍ` (outputs × nz).
    cu: Mat<f64>,
    /// `c_u̇ ℍ𝔽` (outputs × nz).
    cv: Mat<f64>,
    speed: std::marker::PhantomData<P>,
}

impl<P: SpeedProfile, I: ContactInput<Speed = P>> MultiAxleModel<P, I> {
    /// Connects `input` to `structure`; `catalogue` lists every named output as a row over
    /// `[x; u; u̇]`; all are selected.
    pub(crate) fn new(
        input: I,
        structure: RigidModel,
        catalogue: Vec<(String, Vec<f64>)>,
    ) -> Result<Self> {
        let series = Series::new(input, structure)?;
        let labels: Vec<String> = catalogue.iter().map(|(l, _)| l.clone()).collect();
        let mut m = Self {
            series,
            catalogue,
            labels: Vec::new(),
            cx: Mat::zeros(0, 0),
            cu: Mat::zeros(0, 0),
            cv: Mat::zeros(0, 0),
            speed: std::marker::PhantomData,
        };
        let refs: Vec<&str> = labels.iter().map(String::as_str).collect();
        m.select(&refs)?;
        Ok(m)
    }

    /// Selects the outputs by label, in this order.
    ///
    /// # Errors
    /// [`Error::UnknownName`] for a label the vehicle does not define, [`Error::InvalidModel`]
    /// for an empty list.
    pub fn with_outputs(mut self, labels: &[&str]) -> Result<Self> {
        self.select(labels)?;
        Ok(self)
    }

    fn select(&mut self, labels: &[&str]) -> Result<()> {
        if labels.is_empty() {
            return Err(Error::InvalidModel {
                what: "no output selected",
                hint: "pass at least one output label (see MultiAxleModel::catalogue)",
            });
        }
        let s = self.series.structure();
        let (nq, p) = (s.coordinate_count(), s.input_names().len());
        let nx = 2 * nq;
        let input = self.series.filter();
        let nz = LinearSystem::state_dim(input);
        let (h, hf) = (input.profile_rows(), input.slope_rows());
        let m = labels.len();
        let (mut cx, mut cu, mut cv) = (
            Mat::<f64>::zeros(m, nx),
            Mat::<f64>::zeros(m, nz),
            Mat::<f64>::zeros(m, nz),
        );
        for (i, label) in labels.iter().enumerate() {
            let row = &self
                .catalogue
                .iter()
                .find(|(l, _)| l == label)
                .ok_or_else(|| Error::UnknownName {
                    kind: "vehicle output",
                    name: (*label).to_owned(),
                    known: name_list(self.catalogue.iter().map(|(l, _)| l.as_str())),
                })?
                .1;
            for j in 0..nx {
                cx[(i, j)] = row[j];
            }
            for q in 0..p {
                let (wu, wv) = (row[nx + q], row[nx + p + q]);
                for j in 0..nz {
                    cu[(i, j)] += wu * h[(q, j)];
                    cv[(i, j)] += wv * hf[(q, j)];
                }
            }
        }
        self.labels = labels.iter().map(|s| (*s).to_owned()).collect();
        self.cx = cx;
        self.cu = cu;
        self.cv = cv;
        Ok(())
    }

    /// The labels of the selected outputs, in order.
    pub fn labels(&self) -> &[String] {
        &self.labels
    }

    /// Every output the vehicle defines, with its row over `[x; u; u̇]`.
    pub fn catalogue(&self) -> &[(String, Vec<f64>)] {
        &self.catalogue
    }

    /// The [`catalogue`](Self::catalogue) as one matrix, a row per output over `[x; u; u̇]`
    /// (the output rows [`ProfileMonteCarlo`](crate::monte_carlo::ProfileMonteCarlo) and
    /// [`MultiProfileInput::single_profile_structure`](crate::excitation::MultiProfileInput::single_profile_structure)
    /// take).
    pub fn catalogue_rows(&self) -> Mat<f64> {
        let width = self.catalogue.first().map_or(0, |(_, r)| r.len());
        Mat::from_fn(self.catalogue.len(), width, |i, j| self.catalogue[i].1[j])
    }

    /// The series system `[x; z]`.
    pub fn series(&self) -> &Series<I, RigidModel> {
        &self.series
    }

    /// The input (one profile at every axle, or several mixed).
    pub fn input(&self) -> &I {
        self.series.filter()
    }

    /// The rigid-body structure.
    pub fn structure(&self) -> &RigidModel {
        self.series.structure()
    }

    /// The stationary start `K(0)`: the structure at rest (zero covariance) and the profile
    /// states in their stationary covariance (every axle on a stationary profile at `t = 0`).
    ///
    /// # Errors
    /// The errors of [`MultiPointInput::stationary_covariance`].
    pub fn initial_covariance(&self) -> Result<Mat<f64>> {
        let nx = self.series.filter_offset();
        let pz = self.input().stationary_covariance()?;
        let n = LinearSystem::state_dim(self);
        let mut k = Mat::<f64>::zeros(n, n);
        for j in 0..pz.ncols() {
            for i in 0..pz.nrows() {
                k[(nx + i, nx + j)] = pz[(i, j)];
            }
        }
        Ok(k)
    }

    /// The stationary state covariance at constant speed `v` (the structure's and profile's
    /// joint stationary covariance of the time-invariant system frozen at `v`).
    ///
    /// # Errors
    /// The errors of [`crate::lyapunov::lyap`].
    pub fn stationary_covariance_at(&self, t: f64) -> Result<Mat<f64>> {
        let n = LinearSystem::state_dim(self);
        let mut a = Mat::<f64>::zeros(n, n);
        self.drift_into(t, a.as_mut());
        let m = LinearSystem::noise_dim(self);
        let mut b = Mat::<f64>::zeros(n, m);
        self.diffusion_into(t, b.as_mut());
        let mut w = Mat::<f64>::zeros(m, m);
        self.noise_intensity_into(w.as_mut());
        let mut q = Mat::<f64>::zeros(n, n);
        for j in 0..n {
            for i in 0..n {
                let mut s = 0.0;
                for a in 0..m {
                    for c in 0..m {
                        s += b[(i, a)] * w[(a, c)] * b[(j, c)];
                    }
                }
                q[(i, j)] = s;
            }
        }
        crate::lyapunov::lyap(a.as_ref(), q.as_ref())
    }

    /// Standard deviations of the selected outputs for a state covariance `k` at time `t`.
    ///
    /// # Errors
    /// [`Error::InvalidVariance`] when an output variance `c K cᵀ` is not finite or is negative
    /// beyond round-off (then `k` is not a covariance); round-off-sized negatives give 0.
    pub fn output_std(&self, t: f64, k: MatRef<'_, f64>) -> Result<Vec<f64>> {
        let n = LinearSystem::state_dim(self);
        let mut c = Mat::<f64>::zeros(self.labels.len(), n);
        self.output_into(t, c.as_mut());
        let d = (0..n).map(|a| k[(a, a)].abs()).fold(0.0, f64::max);
        (0..c.nrows())
            .map(|i| {
                let (mut s, mut abs, mut c2) = (0.0, 0.0, 0.0);
                for a in 0..n {
                    let ca = c[(i, a)];
                    if ca == 0.0 {
                        continue;
                    }
                    c2 += ca * ca;
                    for b in 0..n {
                        let term = ca * k[(a, b)] * c[(i, b)];
                        s += term;
                        abs += term.abs();
                    }
                }
                let allowance = crate::covariance::guard::SLACK * d * c2
                    + 4.0 * (n as f64) * f64::EPSILON * abs;
                if !s.is_finite() || s < -allowance {
                    return Err(Error::InvalidVariance {
                        output: i,
                        t,
                        variance: s,
                        allowance,
                    });
                }
                Ok(s.max(0.0).sqrt())
            })
            .collect()
    }
}

impl<P: SpeedProfile, I: ContactInput<Speed = P>> LinearSystem for MultiAxleModel<P, I> {
    fn state_dim(&self) -> usize {
        self.series.state_dim()
    }
    fn noise_dim(&self) -> usize {
        self.series.noise_dim()
    }
    fn drift_into(&self, t: f64, a: MatMut<'_, f64>) {
        self.series.drift_into(t, a)
    }
    fn diffusion_into(&self, t: f64, b: MatMut<'_, f64>) {
        self.series.diffusion_into(t, b)
    }
    fn noise_intensity_into(&self, w: MatMut<'_, f64>) {
        self.series.noise_intensity_into(w)
    }
    fn forcing_into(&self, t: f64, f: ColMut<'_, f64>) {
        self.series.forcing_into(t, f)
    }
    fn has_forcing(&self) -> bool {
        self.series.has_forcing()
    }
    fn is_time_invariant(&self) -> bool {
        self.series.is_time_invariant()
    }
    fn breakpoints(&self) -> Vec<f64> {
        self.series.breakpoints()
    }
    fn drift_rate_into(&self, t: f64, a_dot: MatMut<'_, f64>) -> bool {
        self.series.drift_rate_into(t, a_dot)
    }
}

impl<P: SpeedProfile, I: ContactInput<Speed = P>> OutputMap for MultiAxleModel<P, I> {
    fn output_dim(&self) -> usize {
        self.labels.len()
    }

    fn output_into(&self, t: f64, c: MatMut<'_, f64>) {
        let mut c = c;
        let v = self.input().speed_profile().speed(t);
        let nx = self.cx.ncols();
        for i in 0..self.labels.len() {
            for j in 0..nx {
                c[(i, j)] = self.cx[(i, j)];
            }
            for j in 0..self.cu.ncols() {
                c[(i, nx + j)] = self.cu[(i, j)] + v * self.cv[(i, j)];
            }
        }
    }

    fn is_output_constant(&self) -> bool {
        self.input().speed_profile().is_constant()
    }

    fn columns(&self) -> Option<usize> {
        Some(LinearSystem::state_dim(self))
    }

    /// `[0, v̇ C_v]`: only the input velocities' part of a row varies.
    fn output_rate_into(&self, t: f64, c_dot: MatMut<'_, f64>) -> bool {
        let mut c_dot = c_dot;
        let dv = self.input().speed_profile().acceleration(t);
        let nx = self.cx.ncols();
        for i in 0..self.labels.len() {
            for j in 0..nx {
                c_dot[(i, j)] = 0.0;
            }
            for j in 0..self.cv.ncols() {
                c_dot[(i, nx + j)] = dv * self.cv[(i, j)];
            }
        }
        true
    }
}
