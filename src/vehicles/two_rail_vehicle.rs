//! The four-axle railway vehicle on two rails: the [`RailVehicle`](super::RailVehicle) with
//! roll of the car body, the bogies and the wheelsets, so that the cross-level of the track
//! excites it.
//!
//! Every suspension of [`RailVehicleParameters`] is split into two equal halves, one on each
//! side at the lateral positions `η = ±s` (secondary `s_s`, primary `s_p`), and the track
//! support into two halves under the wheel–rail contact points at `η = ±b`. A point at
//! `(ξ, η)` on a body moves with `z = y + ξ θ + η φ` (bounce, pitch, roll; `η` positive to the
//! left, so `φ > 0` lifts the left side). The equations of the
//! [`RailVehicle`](super::RailVehicle) hold for the bounce and pitch coordinates unchanged;
//! the roll coordinates obey
//!
//! $$ \begin{aligned}
//! I_c \ddot\varphi_c &= -\textstyle\sum_{i,\pm} (\pm s_s) F^\pm_{s,i}, &
//! I_b \ddot\varphi_{b,i} &= \textstyle\sum_\pm (\pm s_s) F^\pm_{s,i}
//!    \- \textstyle\sum_{j\in i,\pm} (\pm s_p) F^\pm_{p,j}, \\\\
//! I_w \ddot\varphi_{w,j} &= \textstyle\sum_\pm (\pm s_p) F^\pm_{p,j} - \sum_\pm (\pm b) F^\pm_{t,j}, &
//! F^\pm_{t,j} &= \tfrac{k_t}{2} (y_{w,j} \pm b\varphi_{w,j} - u^\pm_j) + \tfrac{c_t}{2} (\dots),
//! \end{aligned} $$
//!
//! with the left and right rails `u^± = z_v ± b θ_c` from the vertical level and the
//! cross-level of the track ([`MultiProfileInput::two_rails`]). The model is the vertical–roll
//! model of a symmetric vehicle: lateral motion, yaw, the gravity stiffness of roll and the
//! coupling of roll with sway through the lateral suspension are not in it. For a symmetric
//! vehicle bounce–pitch and roll decouple, so the bounce and pitch outputs are those of the
//! [`RailVehicle`](super::RailVehicle) on the vertical level alone (a test checks it).
//!
//! **Data** ([`TwoRailParameters::PASSENGER`]): the [`RailVehicleParameters::PASSENGER`]
//! coach with roll inertias of the order of the Manchester benchmark passenger vehicle
//! (S. Iwnicki, *Vehicle System Dynamics* 30 (1998) 295–313, as quoted in the
//! vehicle-dynamics literature: car body `5.68·10⁴`, bogie frame `1.722·10³`, wheelset
//! `1.12·10³` kg m²; not checked against the paper itself), suspensions at `s_s = s_p = 1.0` m
//! from the centre line and the contact points at `b = 0.75` m (standard gauge). Treat the set
//! as representative, not as the data of one vehicle.

use super::multi_axle::MultiAxleModel;
use super::rail_vehicle::RailVehicleParameters;
use super::rigid::{Body, Link, Point, RigidModel};
use crate::error::Result;
use crate::excitation::{
    CrossLevelForm, DelayOptions, MultiProfileInput, SpeedProfile, ToShapingFilter,
};

/// Parameters of the [`TwoRailVehicle`]: the vertical data and the roll data (SI units).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TwoRailParameters {
    /// Masses, pitch inertias, suspensions (both sides together) and geometry.
    pub vertical: RailVehicleParameters,
    /// Car-body roll inertia `I_c` (kg m²).
    pub body_roll_inertia: f64,
    /// Bogie-frame roll inertia `I_b` (kg m²).
    pub bogie_roll_inertia: f64,
    /// Wheelset roll inertia `I_w` (kg m²).
    pub wheelset_roll_inertia: f64,
    /// Lateral distance `s_s` of each secondary spring from the centre line (m).
    pub secondary_semi_spacing: f64,
    /// Lateral distance `s_p` of each primary spring from the centre line (m).
    pub primary_semi_spacing: f64,
    /// Lateral distance `b` of each wheel–rail contact point from the centre line (m).
    pub contact_semi_spacing: f64,
}

impl TwoRailParameters {
    /// The representative passenger coach of [`TwoRailVehicle`].
    pub const PASSENGER: Self = Self {
        vertical: RailVehicleParameters::PASSENGER,
        body_roll_inertia: 5.68e4,
        bogie_roll_inertia: 1_722.0,
        wheelset_roll_inertia: 1_120.0,
        secondary_semi_spacing: 1.0,
        primary_semi_spacing: 1.0,
        contact_semi_spacing: 0.75,
    };
}

/// The four-axle railway vehicle on two rails: 17 coordinates (body and bogies in bounce,
/// pitch and roll; wheelsets in bounce and roll), eight rail inputs
/// (`rail1_left, rail1_right, …, rail4_right`, the order of
/// [`MultiProfileInput::two_rails`]).
///
/// ```
/// use randvib::vehicles::TwoRailVehicle;
/// let v = TwoRailVehicle::passenger();
/// assert_eq!(v.structure().coordinate_count(), 17);
/// assert_eq!(v.structure().input_names().len(), 8);
/// # Ok::<(), randvib::Error>(())
/// ```
#[derive(Clone, Debug)]
pub struct TwoRailVehicle {
    parameters: TwoRailParameters,
    structure: RigidModel,
    catalogue: Vec<(String, Vec<f64>)>,
}

impl TwoRailVehicle {
    /// Labels of the outputs, in the default order: the nine of
    /// [`RailVehicle::OUTPUT_LABELS`](super::RailVehicle::OUTPUT_LABELS) (centre-line body
    /// accelerations, secondary travel, wheel–rail forces of both rails together), then the
    /// vertical body acceleration on the left side (`η = s_s`) above the front and the rear
    /// pivot (m/s²), the body roll angle (rad) and roll acceleration (rad/s²), the left and
    /// right secondary travel of the front bogie (m), and the left and right wheel–rail
    /// forces of the leading and the trailing wheelset (N).
    pub const OUTPUT_LABELS: [&'static str; 19] = [
        "a_body_front",
        "a_body_centre",
        "a_body_rear",
        "travel_front",
        "travel_rear",
        "force_w1",
        "force_w2",
        "force_w3",
        "force_w4",
        "a_body_front_left",
        "a_body_rear_left",
        "roll_body",
        "roll_acc_body",
        "travel_front_left",
        "travel_front_right",
        "force_w1_left",
        "force_w1_right",
        "force_w4_left",
        "force_w4_right",
    ];

    /// The representative passenger coach ([`TwoRailParameters::PASSENGER`]).
    pub fn passenger() -> Self {
        match Self::new(TwoRailParameters::PASSENGER) {
            Ok(v) => v,
            Err(e) => unreachable!("the passenger coach's parameters are valid: {e}"),
        }
    }

    /// The vehicle with the given parameters.
    ///
    /// # Errors
    /// The errors of [`RailVehicle::new`](super::RailVehicle::new) for the vertical data;
    /// [`Error::NonPositive`](crate::Error::NonPositive) for a roll inertia or a lateral
    /// spacing that is not positive.
    pub fn new(p: TwoRailParameters) -> Result<Self> {
        let v = p.vertical;
        // The vertical checks (masses, geometry, elements) are those of the RailVehicle.
        super::RailVehicle::new(v)?;
        let ab = v.wheelbase / 2.0;
        let ac = v.bogie_distance / 2.0;
        let ss =
            crate::check::positive("secondary semi-spacing s_s (m)", p.secondary_semi_spacing)?;
        let sp = crate::check::positive("primary semi-spacing s_p (m)", p.primary_semi_spacing)?;
        let b = crate::check::positive("contact semi-spacing b (m)", p.contact_semi_spacing)?;
        for (what, x) in [
            ("car-body roll inertia I_c (kg m²)", p.body_roll_inertia),
            ("bogie roll inertia I_b (kg m²)", p.bogie_roll_inertia),
            ("wheelset roll inertia I_w (kg m²)", p.wheelset_roll_inertia),
        ] {
            crate::check::positive(what, x)?;
        }
        let body = |name: &str, mass: f64, pitch: Option<f64>, roll: f64| Body {
            name: name.into(),
            mass,
            inertia: pitch,
            roll_inertia: Some(roll),
        };
        let mut bodies = vec![
            body(
                "body",
                v.body_mass,
                Some(v.body_inertia),
                p.body_roll_inertia,
            ),
            body(
                "bogie1",
                v.bogie_mass,
                Some(v.bogie_inertia),
                p.bogie_roll_inertia,
            ),
            body(
                "bogie2",
                v.bogie_mass,
                Some(v.bogie_inertia),
                p.bogie_roll_inertia,
            ),
        ];
        for j in 1..=4 {
            bodies.push(body(
                &format!("wheelset{j}"),
                v.wheelset_mass,
                None,
                p.wheelset_roll_inertia,
            ));
        }
        let mut points = Vec::new();
        let mut links = Vec::new();
        let mut pt = |name: String, body: usize, xi: f64, eta: f64| {
            points.push(Point {
                name,
                body,
                xi,
                eta,
            });
        };
        let sides = [("left", 1.0), ("right", -1.0)];
        for (side, sign) in sides {
            pt(format!("body@front_{side}"), 0, ac, sign * ss);
            pt(format!("body@rear_{side}"), 0, -ac, sign * ss);
            for i in 1..=2 {
                pt(format!("bogie{i}@centre_{side}"), i, 0.0, sign * ss);
                pt(format!("bogie{i}@front_{side}"), i, ab, sign * sp);
                pt(format!("bogie{i}@rear_{side}"), i, -ab, sign * sp);
            }
            for j in 1..=4 {
                pt(format!("wheelset{j}@spring_{side}"), 2 + j, 0.0, sign * sp);
                pt(format!("wheelset{j}@contact_{side}"), 2 + j, 0.0, sign * b);
            }
        }
        let half = |x: f64| 0.5 * x;
        let mut link = |a: String, b: String, k: f64, c: f64| links.push(Link { a, b, k, c });
        for (side, _) in sides {
            for (i, end) in [(1, "front"), (2, "rear")] {
                link(
                    format!("body@{end}_{side}"),
                    format!("bogie{i}@centre_{side}"),
                    half(v.secondary_stiffness),
                    half(v.secondary_damping),
                );
            }
            for (j, (i, end)) in [(1, "front"), (1, "rear"), (2, "front"), (2, "rear")]
                .into_iter()
                .enumerate()
            {
                link(
                    format!("bogie{i}@{end}_{side}"),
                    format!("wheelset{}@spring_{side}", j + 1),
                    half(v.primary_stiffness),
                    half(v.primary_damping),
                );
            }
            for j in 1..=4 {
                link(
                    format!("rail{j}_{side}"),
                    format!("wheelset{j}@contact_{side}"),
                    half(v.track_stiffness),
                    half(v.track_damping),
                );
            }
        }
        let inputs: Vec<String> = (1..=4)
            .flat_map(|j| [format!("rail{j}_left"), format!("rail{j}_right")])
            .collect();
        let input_refs: Vec<&str> = inputs.iter().map(String::as_str).collect();
        let structure = RigidModel::new(&bodies, points, &input_refs, links)?;
        let s = &structure;
        let body_point = |xi: f64, eta: f64, order: usize| {
            s.coordinates_row(
                &[("body", 1.0), ("body pitch", xi), ("body roll", eta)],
                order,
            )
        };
        let sum = |a: Vec<f64>, b: Vec<f64>, w: f64| -> Vec<f64> {
            a.iter().zip(&b).map(|(x, y)| x + w * y).collect()
        };
        let force = |j: usize, side: &str| {
            s.link_force_row(
                &format!("wheelset{j}@contact_{side}"),
                &format!("rail{j}_{side}"),
            )
        };
        let mut catalogue = vec![
            ("a_body_front".to_owned(), body_point(ac, 0.0, 2)?),
            ("a_body_centre".to_owned(), body_point(0.0, 0.0, 2)?),
            ("a_body_rear".to_owned(), body_point(-ac, 0.0, 2)?),
            (
                "travel_front".to_owned(),
                sum(
                    body_point(ac, 0.0, 0)?,
                    s.coordinates_row(&[("bogie1", 1.0)], 0)?,
                    -1.0,
                ),
            ),
            (
                "travel_rear".to_owned(),
                sum(
                    body_point(-ac, 0.0, 0)?,
                    s.coordinates_row(&[("bogie2", 1.0)], 0)?,
                    -1.0,
                ),
            ),
        ];
        for j in 1..=4 {
            catalogue.push((
                format!("force_w{j}"),
                sum(force(j, "left")?, force(j, "right")?, 1.0),
            ));
        }
        catalogue.extend([
            ("a_body_front_left".to_owned(), body_point(ac, ss, 2)?),
            ("a_body_rear_left".to_owned(), body_point(-ac, ss, 2)?),
            (
                "roll_body".to_owned(),
                s.coordinates_row(&[("body roll", 1.0)], 0)?,
            ),
            (
                "roll_acc_body".to_owned(),
                s.coordinates_row(&[("body roll", 1.0)], 2)?,
            ),
            (
                "travel_front_left".to_owned(),
                s.travel_row("body@front_left", "bogie1@centre_left")?,
            ),
            (
                "travel_front_right".to_owned(),
                s.travel_row("body@front_right", "bogie1@centre_right")?,
            ),
            ("force_w1_left".to_owned(), force(1, "left")?),
            ("force_w1_right".to_owned(), force(1, "right")?),
            ("force_w4_left".to_owned(), force(4, "left")?),
            ("force_w4_right".to_owned(), force(4, "right")?),
        ]);
        Ok(Self {
            parameters: p,
            structure,
            catalogue,
        })
    }

    /// The parameters.
    pub fn parameters(&self) -> TwoRailParameters {
        self.parameters
    }

    /// The rigid-body structure (coordinates `body`, `body pitch`, `body roll`, `bogie1`, …,
    /// `wheelset4 roll`; inputs `rail1_left`, `rail1_right`, …, `rail4_right`).
    pub fn structure(&self) -> &RigidModel {
        &self.structure
    }

    /// Every output ([`OUTPUT_LABELS`](Self::OUTPUT_LABELS)) as a row over `[x; u; u̇]`.
    pub fn catalogue(&self) -> &[(String, Vec<f64>)] {
        &self.catalogue
    }

    /// The vehicle on a track of vertical level `level` and cross-level `cross_level` (of
    /// form `form`; for ORE B176 `CrossLevelForm::Angle { half_gauge: 0.75 }`) at speed
    /// profile `speed`: the four wheelsets read both profiles at the offsets
    /// [`RailVehicleParameters::offsets`], the delays of each sized by `delays`; every output
    /// of [`OUTPUT_LABELS`](Self::OUTPUT_LABELS) selected.
    ///
    /// # Errors
    /// The errors of [`MultiProfileInput::two_rails`] (among them
    /// [`Error::Incompatible`](crate::Error::Incompatible) for profiles of the wrong kind) and
    /// of the series connection.
    pub fn on_track<L: ToShapingFilter, X: ToShapingFilter, P: SpeedProfile + Clone>(
        &self,
        level: &L,
        cross_level: &X,
        form: CrossLevelForm,
        speed: P,
        delays: DelayOptions,
    ) -> Result<MultiAxleModel<P, MultiProfileInput<P>>> {
        let input = MultiProfileInput::two_rails(
            level,
            cross_level,
            form,
            speed,
            &self.parameters.vertical.offsets(),
            delays,
        )?;
        MultiAxleModel::new(input, self.structure.clone(), self.catalogue.clone())
    }
}
