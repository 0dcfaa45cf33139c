//! A half car: body bounce and pitch on two axles (front and rear wheel), on one road track.
//!
//! Body (mass `m`, pitch inertia `J`) with the front axle at `ξ = a` and the rear at `ξ = −b`
//! from its centre of mass; suspension `k_f, c_f` and `k_r, c_r` between the body and the
//! unsprung masses `m_f, m_r`, tyres `k_tf, k_tr` between the unsprung masses and the road:
//!
//! $$ \begin{aligned}
//! m \ddot y &= -F_f - F_r, \qquad J \ddot\theta = -a F_f + b F_r, \\\\
//! m_f \ddot y_f &= F_f - k_{tf} (y_f - u_f), \qquad
//! m_r \ddot y_r = F_r - k_{tr} (y_r - u_r),
//! \end{aligned} $$
//!
//! `F_f = k_f (y + aθ − y_f) + c_f (…)`, `F_r = k_r (y − bθ − y_r) + c_r (…)`. The rear wheel
//! trails the front by the wheelbase `a + b`.
//!
//! **Data** ([`HalfCarParameters::SEDAN`]): rounded values representative of a mid-size
//! passenger car (one side of the axle's two wheels summed: body 1200 kg and `1800 kg m²`,
//! `a = 1.2 m`, `b = 1.5 m`, unsprung 80 kg per axle, suspension `40/35 kN/m` and
//! `3.0/2.6 kN s/m`, tyres `400 kN/m` per axle), in the ranges tabulated by T. D. Gillespie,
//! *Fundamentals of Vehicle Dynamics* (SAE, 1992), ch. 5. Representative, not one car's data.

use super::multi_axle::MultiAxleModel;
use super::rigid::{Body, Link, Point, RigidModel};
use crate::error::Result;
use crate::excitation::{DelayOptions, MultiPointInput, SpeedProfile, ToShapingFilter};

/// A half car: body bounce and pitch on two axles (front and rear wheel), on one road track.
///
/// Body (mass `m`, pitch inertia `J`) with the front axle at `ξ = a` and the rear at `ξ = −b`
/// from its centre of mass; suspension `k_f, c_f` and `k_r, c_r` between the body and the
/// unsprung masses `m_f, m_r`, tyres `k_tf, k_tr` between the unsprung masses and the road:
///
/// $$ \begin{aligned}
/// m \ddot y &= -F_f - F_r, \qquad J \ddot\theta = -a F_f + b F_r, \\\\
/// m_f \ddot y_f &= F_f - k_{tf} (y_f - u_f), \qquad
/// m_r \ddot y_r = F_r - k_{tr} (y_r - u_r),
/// \end{aligned} $$
///
/// `F_f = k_f (y + aθ − y_f) + c_f (…)`, `F_r = k_r (y − bθ − y_r) + c_r (…)`. The rear wheel
/// trails the front by the wheelbase `a + b`.
///
/// **Data** ([`HalfCarParameters::SEDAN`]): rounded values representative of a mid-size
/// passenger car (one side of the axle's two wheels summed: body 1200 kg and `1800 kg m²`,
/// `a = 1.2 m`, `b = 1.5 m`, unsprung 80 kg per axle, suspension `40/35 kN/m` and
/// `3.0/2.6 kN s/m`, tyres `400 kN/m` per axle), in the ranges tabulated by T. D. Gillespie,
/// *Fundamentals of Vehicle Dynamics* (SAE, 1992), ch. 5. Representative, not one car's data.
///
/// Parameters of the [`HalfCar`] (SI units, per axle).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HalfCarParameters {
    /// Body mass `m` (kg).
    pub body_mass: f64,
    /// Body pitch inertia `J` (kg m²).
    pub body_inertia: f64,
    /// Distance `a` from the centre of mass to the front axle (m).
    pub a: f64,
    /// Distance `b` from the centre of mass to the rear axle (m).
    pub b: f64,
    /// Unsprung mass front `m_f` (kg).
    pub front_unsprung: f64,
    /// Unsprung mass rear `m_r` (kg).
    pub rear_unsprung: f64,
    /// Suspension stiffness front `k_f` (N/m).
    pub front_stiffness: f64,
    /// Suspension damping front `c_f` (N s/m).
    pub front_damping: f64,
    /// Suspension stiffness rear `k_r` (N/m).
    pub rear_stiffness: f64,
    /// Suspension damping rear `c_r` (N s/m).
    pub rear_damping: f64,
    /// Tyre stiffness front `k_tf` (N/m).
    pub front_tyre: f64,
    /// Tyre stiffness rear `k_tr` (N/m).
    pub rear_tyre: f64,
}

impl HalfCarParameters {
    /// The representative mid-size car of [`HalfCar`].
    pub const SEDAN: Self = Self {
        body_mass: 1200.0,
        body_inertia: 1800.0,
        a: 1.2,
        b: 1.5,
        front_unsprung: 80.0,
        rear_unsprung: 80.0,
        front_stiffness: 40.0e3,
        front_damping: 3.0e3,
        rear_stiffness: 35.0e3,
        rear_damping: 2.6e3,
        front_tyre: 400.0e3,
        rear_tyre: 400.0e3,
    };
}

/// The half car: coordinates `body`, `body pitch`,
/// `front wheel`, `rear wheel`; inputs `road front`, `road rear`.
#[derive(Clone, Debug)]
pub struct HalfCar {
    parameters: HalfCarParameters,
    structure: RigidModel,
    catalogue: Vec<(String, Vec<f64>)>,
}

impl HalfCar {
    /// Labels of the outputs: body acceleration at the centre of mass, over the front and the
    /// rear axle (m/s²), suspension travel front and rear (m), dynamic tyre forces front and
    /// rear (N, `k_t (y_wheel − u)`).
    pub const OUTPUT_LABELS: [&'static str; 7] = [
        "a_body_centre",
        "a_body_front",
        "a_body_rear",
        "travel_front",
        "travel_rear",
        "tyre_force_front",
        "tyre_force_rear",
    ];

    /// The representative mid-size car ([`HalfCarParameters::SEDAN`]).
    pub fn sedan() -> Self {
        match Self::new(HalfCarParameters::SEDAN) {
            Ok(v) => v,
            Err(e) => unreachable!("the sedan's parameters are valid: {e}"),
        }
    }

    /// The half car with the given parameters.
    ///
    /// # Errors
    /// [`Error::NonPositive`](crate::Error::NonPositive) for a non-positive mass, inertia or
    /// axle distance; [`Error::InvalidElement`](crate::Error::InvalidElement) for a negative or
    /// non-finite stiffness or damping.
    pub fn new(p: HalfCarParameters) -> Result<Self> {
        let a = crate::check::positive(
            "distance a from the centre of mass to the front axle (m)",
            p.a,
        )?;
        let b = crate::check::positive(
            "distance b from the centre of mass to the rear axle (m)",
            p.b,
        )?;
        let bodies = vec![
            Body {
                name: "body".into(),
                mass: p.body_mass,
                inertia: Some(p.body_inertia),
                roll_inertia: None,
            },
            Body {
                name: "front wheel".into(),
                mass: p.front_unsprung,
                inertia: None,
                roll_inertia: None,
            },
            Body {
                name: "rear wheel".into(),
                mass: p.rear_unsprung,
                inertia: None,
                roll_inertia: None,
            },
        ];
        let pt = |name: &str, body: usize, xi: f64| Point {
            name: name.into(),
            body,
            xi,
            eta: 0.0,
        };
        let points = vec![
            pt("body@front", 0, a),
            pt("body@rear", 0, -b),
            pt("front wheel", 1, 0.0),
            pt("rear wheel", 2, 0.0),
        ];
        let link = |x: &str, y: &str, k: f64, c: f64| Link {
            a: x.into(),
            b: y.into(),
            k,
            c,
        };
        let links = vec![
            link(
                "body@front",
                "front wheel",
                p.front_stiffness,
                p.front_damping,
            ),
            link("body@rear", "rear wheel", p.rear_stiffness, p.rear_damping),
            link("road front", "front wheel", p.front_tyre, 0.0),
            link("road rear", "rear wheel", p.rear_tyre, 0.0),
        ];
        let structure = RigidModel::new(&bodies, points, &["road front", "road rear"], links)?;
        let n = structure.coordinate_count();
        let mut centre = vec![0.0; 2 * n + 4];
        for j in 0..2 * n {
            centre[j] = structure.a()[(n, j)];
        }
        for j in 0..4 {
            centre[2 * n + j] = structure.e()[(n, j)];
        }
        let catalogue = vec![
            ("a_body_centre".to_owned(), centre),
            (
                "a_body_front".to_owned(),
                structure.node_row("body@front", 2)?,
            ),
            (
                "a_body_rear".to_owned(),
                structure.node_row("body@rear", 2)?,
            ),
            (
                "travel_front".to_owned(),
                structure.travel_row("body@front", "front wheel")?,
            ),
            (
                "travel_rear".to_owned(),
                structure.travel_row("body@rear", "rear wheel")?,
            ),
            (
                "tyre_force_front".to_owned(),
                structure.link_force_row("front wheel", "road front")?,
            ),
            (
                "tyre_force_rear".to_owned(),
                structure.link_force_row("rear wheel", "road rear")?,
            ),
        ];
        Ok(Self {
            parameters: p,
            structure,
            catalogue,
        })
    }

    /// The parameters.
    pub fn parameters(&self) -> HalfCarParameters {
        self.parameters
    }

    /// The rigid-body structure.
    pub fn structure(&self) -> &RigidModel {
        &self.structure
    }

    /// The wheelbase `a + b` (m): the rear wheel's offset behind the front one.
    pub fn wheelbase(&self) -> f64 {
        self.parameters.a + self.parameters.b
    }

    /// The car on the road profile of `spectrum` at `speed`, both wheels on one track.
    ///
    /// # Errors
    /// The errors of [`MultiPointInput::new`] and of the series connection.
    pub fn on_road<S: ToShapingFilter + ?Sized, P: SpeedProfile>(
        &self,
        spectrum: &S,
        speed: P,
        delays: DelayOptions,
    ) -> Result<MultiAxleModel<P>> {
        let input = MultiPointInput::new(spectrum, speed, &[0.0, self.wheelbase()], delays)?;
        MultiAxleModel::new(input, self.structure.clone(), self.catalogue.clone())
    }
}
