//! A four-axle railway vehicle in the vertical plane: car body (bounce, pitch), two bogies
//! (bounce, pitch), four wheelsets on the track.
//!
//! Longitudinal positions `ξ` are positive forward, from the car-body centre; a point at `ξ`
//! on a body moves with `z = y + ξ θ`. The bogie pivots are at `ξ = ±a_c` on the body
//! (`2a_c` the bogie-centre distance), the wheelsets at `±a_b` from their bogie's centre
//! (`2a_b` the bogie wheelbase). Secondary suspension (`k_s`, `c_s` per bogie) between body
//! pivot and bogie centre, primary suspension (`k_p`, `c_p` per wheelset) between bogie and
//! wheelset, and the track support (`k_t`, `c_t` per wheelset, the rail, pad and ballast
//! in series with the contact, linearized) between wheelset and rail:
//!
//! $$ \begin{aligned}
//! m_c \ddot y_c &= -\textstyle\sum_{i} F_{s,i}, &
//! J_c \ddot\theta_c &= -\textstyle\sum_i \xi_i F_{s,i}, \\\\
//! m_b \ddot y_{b,i} &= F_{s,i} - \textstyle\sum_{j \in i} F_{p,j}, &
//! J_b \ddot\theta_{b,i} &= -\textstyle\sum_{j\in i} \eta_j F_{p,j}, \\\\
//! m_w \ddot y_{w,j} &= F_{p,j} - F_{t,j}, &
//! F_{t,j} &= k_t (y_{w,j} - u_j) + c_t (\dot y_{w,j} - \dot u_j),
//! \end{aligned} $$
//!
//! with `F_s = k_s (z_pivot − y_b) + c_s (ż_pivot − ẏ_b)` and `F_p = k_p (z_bogie − y_w) + …`.
//! Wheelset `j = 1` leads: the contact points trail it by `[0, 2a_b, 2a_c, 2a_c + 2a_b]`.
//!
//! **Data** ([`RailVehicleParameters::PASSENGER`]). The geometry is the usual one of a
//! passenger coach on two two-axle bogies (2.5 m wheelbase, 17.5 m between bogie centres).
//! Masses, inertias and suspension values are rounded values of the order of the passenger
//! vehicle of the Manchester benchmarks (S. Iwnicki, "Manchester benchmarks for rail vehicle
//! simulation", *Vehicle System Dynamics* 30 (1998) 295–313), summed over the two sides:
//! car body 32 t and `1.97·10⁶ kg m²`, bogie frame 2.6 t and `1.48·10³ kg m²`, wheelset
//! 1.8 t, secondary `0.86 MN/m`, `40 kN s/m` per bogie, primary `2.44 MN/m`, `8 kN s/m` per
//! wheelset. The track support under a wheelset, `140 MN/m` and `120 kN s/m`, is a typical
//! ballasted-track value (not from that source). Treat the set as representative, not as
//! the data of one vehicle.

use super::multi_axle::MultiAxleModel;
use super::rigid::{Body, Link, Point, RigidModel};
use crate::error::Result;
use crate::excitation::{DelayOptions, MultiPointInput, SpeedProfile, ToShapingFilter};

/// A four-axle railway vehicle in the vertical plane: car body (bounce, pitch), two bogies
/// (bounce, pitch), four wheelsets on the track.
///
/// Longitudinal positions `ξ` are positive forward, from the car-body centre; a point at `ξ`
/// on a body moves with `z = y + ξ θ`. The bogie pivots are at `ξ = ±a_c` on the body
/// (`2a_c` the bogie-centre distance), the wheelsets at `±a_b` from their bogie's centre
/// (`2a_b` the bogie wheelbase). Secondary suspension (`k_s`, `c_s` per bogie) between body
/// pivot and bogie centre, primary suspension (`k_p`, `c_p` per wheelset) between bogie and
/// wheelset, and the track support (`k_t`, `c_t` per wheelset, the rail, pad and ballast
/// in series with the contact, linearized) between wheelset and rail:
///
/// $$ \begin{aligned}
/// m_c \ddot y_c &= -\textstyle\sum_{i} F_{s,i}, &
/// J_c \ddot\theta_c &= -\textstyle\sum_i \xi_i F_{s,i}, \\\\
/// m_b \ddot y_{b,i} &= F_{s,i} - \textstyle\sum_{j \in i} F_{p,j}, &
/// J_b \ddot\theta_{b,i} &= -\textstyle\sum_{j\in i} \eta_j F_{p,j}, \\\\
/// m_w \ddot y_{w,j} &= F_{p,j} - F_{t,j}, &
/// F_{t,j} &= k_t (y_{w,j} - u_j) + c_t (\dot y_{w,j} - \dot u_j),
/// \end{aligned} $$
///
/// with `F_s = k_s (z_pivot − y_b) + c_s (ż_pivot − ẏ_b)` and `F_p = k_p (z_bogie − y_w) + …`.
/// Wheelset `j = 1` leads: the contact points trail it by `[0, 2a_b, 2a_c, 2a_c + 2a_b]`.
///
/// **Data** ([`RailVehicleParameters::PASSENGER`]). The geometry is the usual one of a
/// passenger coach on two two-axle bogies (2.5 m wheelbase, 17.5 m between bogie centres).
/// Masses, inertias and suspension values are rounded values of the order of the passenger
/// vehicle of the Manchester benchmarks (S. Iwnicki, "Manchester benchmarks for rail vehicle
/// simulation", *Vehicle System Dynamics* 30 (1998) 295–313), summed over the two sides:
/// car body 32 t and `1.97·10⁶ kg m²`, bogie frame 2.6 t and `1.48·10³ kg m²`, wheelset
/// 1.8 t, secondary `0.86 MN/m`, `40 kN s/m` per bogie, primary `2.44 MN/m`, `8 kN s/m` per
/// wheelset. The track support under a wheelset, `140 MN/m` and `120 kN s/m`, is a typical
/// ballasted-track value (not from that source). Treat the set as representative, not as
/// the data of one vehicle.
///
/// Parameters of the [`RailVehicle`] (SI units; suspension values per bogie or wheelset,
/// both sides together).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RailVehicleParameters {
    /// Car-body mass `m_c` (kg).
    pub body_mass: f64,
    /// Car-body pitch inertia `J_c` (kg m²).
    pub body_inertia: f64,
    /// Bogie-frame mass `m_b` (kg).
    pub bogie_mass: f64,
    /// Bogie-frame pitch inertia `J_b` (kg m²).
    pub bogie_inertia: f64,
    /// Wheelset mass `m_w` (kg).
    pub wheelset_mass: f64,
    /// Secondary stiffness per bogie `k_s` (N/m).
    pub secondary_stiffness: f64,
    /// Secondary damping per bogie `c_s` (N s/m).
    pub secondary_damping: f64,
    /// Primary stiffness per wheelset `k_p` (N/m).
    pub primary_stiffness: f64,
    /// Primary damping per wheelset `c_p` (N s/m).
    pub primary_damping: f64,
    /// Track support stiffness under a wheelset `k_t` (N/m).
    pub track_stiffness: f64,
    /// Track support damping under a wheelset `c_t` (N s/m).
    pub track_damping: f64,
    /// Bogie wheelbase `2a_b` (m).
    pub wheelbase: f64,
    /// Bogie-centre distance `2a_c` (m).
    pub bogie_distance: f64,
}

impl RailVehicleParameters {
    /// The representative passenger coach of [`RailVehicle`].
    pub const PASSENGER: Self = Self {
        body_mass: 32_000.0,
        body_inertia: 1.97e6,
        bogie_mass: 2_615.0,
        bogie_inertia: 1_476.0,
        wheelset_mass: 1_813.0,
        secondary_stiffness: 0.86e6,
        secondary_damping: 40.0e3,
        primary_stiffness: 2.44e6,
        primary_damping: 8.0e3,
        track_stiffness: 1.4e8,
        track_damping: 1.2e5,
        wheelbase: 2.5,
        bogie_distance: 17.5,
    };

    /// Contact-point offsets behind the leading wheelset: `[0, 2a_b, 2a_c, 2a_c + 2a_b]`.
    pub fn offsets(&self) -> [f64; 4] {
        let (b, c) = (self.wheelbase, self.bogie_distance);
        [0.0, b, c, c + b]
    }
}

/// The four-axle railway vehicle: 10 coordinates
/// (body, bogies, wheelsets), four rail inputs.
///
/// ```
/// use randvib::vehicles::RailVehicle;
/// let v = RailVehicle::passenger();
/// assert_eq!(v.structure().coordinate_count(), 10);
/// # Ok::<(), randvib::Error>(())
/// ```
#[derive(Clone, Debug)]
pub struct RailVehicle {
    parameters: RailVehicleParameters,
    structure: RigidModel,
    catalogue: Vec<(String, Vec<f64>)>,
}

impl RailVehicle {
    /// Labels of the outputs, in the default order: body acceleration at the front pivot, the
    /// centre and the rear pivot (m/s²), secondary suspension travel front and rear (m,
    /// pivot minus bogie centre), dynamic wheel–rail forces of wheelsets 1–4 (N, the track
    /// support force `k_t (y_w − u) + c_t (ẏ_w − u̇)`).
    pub const OUTPUT_LABELS: [&'static str; 9] = [
        "a_body_front",
        "a_body_centre",
        "a_body_rear",
        "travel_front",
        "travel_rear",
        "force_w1",
        "force_w2",
        "force_w3",
        "force_w4",
    ];

    /// The representative passenger coach ([`RailVehicleParameters::PASSENGER`]).
    pub fn passenger() -> Self {
        match Self::new(RailVehicleParameters::PASSENGER) {
            Ok(v) => v,
            Err(e) => unreachable!("the passenger coach's parameters are valid: {e}"),
        }
    }

    /// The vehicle with the given parameters.
    ///
    /// # Errors
    /// [`Error::NonPositive`](crate::Error::NonPositive) for a non-positive mass, inertia,
    /// wheelbase or bogie distance; [`Error::InvalidModel`](crate::Error::InvalidModel) if the
    /// wheelbase is not shorter than the bogie distance (the bogies would overlap);
    /// [`Error::InvalidElement`](crate::Error::InvalidElement) for a negative or non-finite
    /// stiffness or damping, or a wheelset left unconnected.
    pub fn new(p: RailVehicleParameters) -> Result<Self> {
        let ab = crate::check::positive("bogie wheelbase 2a_b (m)", p.wheelbase)? / 2.0;
        let ac = crate::check::positive("bogie-centre distance 2a_c (m)", p.bogie_distance)? / 2.0;
        if p.wheelbase >= p.bogie_distance {
            return Err(crate::Error::InvalidModel {
                what: "the bogie wheelbase is not shorter than the bogie-centre distance (the bogies would overlap)",
                hint: "give the wheelbase 2a_b (about 2.5 m) and the bogie-centre distance 2a_c (about 17.5 m) in metres",
            });
        }
        let bodies = vec![
            Body {
                name: "body".into(),
                mass: p.body_mass,
                inertia: Some(p.body_inertia),
                roll_inertia: None,
            },
            Body {
                name: "bogie1".into(),
                mass: p.bogie_mass,
                inertia: Some(p.bogie_inertia),
                roll_inertia: None,
            },
            Body {
                name: "bogie2".into(),
                mass: p.bogie_mass,
                inertia: Some(p.bogie_inertia),
                roll_inertia: None,
            },
            Body {
                name: "wheelset1".into(),
                mass: p.wheelset_mass,
                inertia: None,
                roll_inertia: None,
            },
            Body {
                name: "wheelset2".into(),
                mass: p.wheelset_mass,
                inertia: None,
                roll_inertia: None,
            },
            Body {
                name: "wheelset3".into(),
                mass: p.wheelset_mass,
                inertia: None,
                roll_inertia: None,
            },
            Body {
                name: "wheelset4".into(),
                mass: p.wheelset_mass,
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
            pt("body@front", 0, ac),
            pt("body@centre", 0, 0.0),
            pt("body@rear", 0, -ac),
            pt("bogie1@centre", 1, 0.0),
            pt("bogie1@front", 1, ab),
            pt("bogie1@rear", 1, -ab),
            pt("bogie2@centre", 2, 0.0),
            pt("bogie2@front", 2, ab),
            pt("bogie2@rear", 2, -ab),
            pt("wheelset1", 3, 0.0),
            pt("wheelset2", 4, 0.0),
            pt("wheelset3", 5, 0.0),
            pt("wheelset4", 6, 0.0),
        ];
        let link = |a: &str, b: &str, k: f64, c: f64| Link {
            a: a.into(),
            b: b.into(),
            k,
            c,
        };
        let (ks, cs, kp, cp, kt, ct) = (
            p.secondary_stiffness,
            p.secondary_damping,
            p.primary_stiffness,
            p.primary_damping,
            p.track_stiffness,
            p.track_damping,
        );
        let links = vec![
            link("body@front", "bogie1@centre", ks, cs),
            link("body@rear", "bogie2@centre", ks, cs),
            link("bogie1@front", "wheelset1", kp, cp),
            link("bogie1@rear", "wheelset2", kp, cp),
            link("bogie2@front", "wheelset3", kp, cp),
            link("bogie2@rear", "wheelset4", kp, cp),
            link("rail1", "wheelset1", kt, ct),
            link("rail2", "wheelset2", kt, ct),
            link("rail3", "wheelset3", kt, ct),
            link("rail4", "wheelset4", kt, ct),
        ];
        // "body@centre" carries no element: the builder would reject an unconnected point,
        // so it is not declared there; its rows come from the body's coordinates.
        let structure_points: Vec<Point> = points
            .iter()
            .filter(|p| p.name != "body@centre")
            .cloned()
            .collect();
        let structure = RigidModel::new(
            &bodies,
            structure_points,
            &["rail1", "rail2", "rail3", "rail4"],
            links,
        )?;
        let centre = {
            // Row of the body's centre: its bounce coordinate.
            let mut row = vec![0.0; 2 * structure.coordinate_count() + 8];
            let n = structure.coordinate_count();
            for j in 0..2 * n {
                row[j] = structure.a()[(n, j)];
            }
            for j in 0..8 {
                row[2 * n + j] = structure.e()[(n, j)];
            }
            row
        };
        let catalogue = vec![
            (
                "a_body_front".to_owned(),
                structure.node_row("body@front", 2)?,
            ),
            ("a_body_centre".to_owned(), centre),
            (
                "a_body_rear".to_owned(),
                structure.node_row("body@rear", 2)?,
            ),
            (
                "travel_front".to_owned(),
                structure.travel_row("body@front", "bogie1@centre")?,
            ),
            (
                "travel_rear".to_owned(),
                structure.travel_row("body@rear", "bogie2@centre")?,
            ),
            (
                "force_w1".to_owned(),
                structure.link_force_row("wheelset1", "rail1")?,
            ),
            (
                "force_w2".to_owned(),
                structure.link_force_row("wheelset2", "rail2")?,
            ),
            (
                "force_w3".to_owned(),
                structure.link_force_row("wheelset3", "rail3")?,
            ),
            (
                "force_w4".to_owned(),
                structure.link_force_row("wheelset4", "rail4")?,
            ),
        ];
        Ok(Self {
            parameters: p,
            structure,
            catalogue,
        })
    }

    /// The parameters.
    pub fn parameters(&self) -> RailVehicleParameters {
        self.parameters
    }

    /// The rigid-body structure (coordinates `body`, `body pitch`, `bogie1`, `bogie1 pitch`,
    /// `bogie2`, `bogie2 pitch`, `wheelset1` … `wheelset4`; inputs `rail1` … `rail4`).
    pub fn structure(&self) -> &RigidModel {
        &self.structure
    }

    /// Every output ([`OUTPUT_LABELS`](Self::OUTPUT_LABELS)) as a row over `[x; u; u̇]`.
    pub fn catalogue(&self) -> &[(String, Vec<f64>)] {
        &self.catalogue
    }

    /// The vehicle on the track of `spectrum` at speed profile `speed`: the four wheelsets read
    /// one profile at the offsets [`RailVehicleParameters::offsets`], the delays sized by
    /// `delays`; every output of [`OUTPUT_LABELS`](Self::OUTPUT_LABELS) selected.
    ///
    /// # Errors
    /// The errors of [`MultiPointInput::new`] and of the series connection.
    pub fn on_track<S: ToShapingFilter + ?Sized, P: SpeedProfile>(
        &self,
        spectrum: &S,
        speed: P,
        delays: DelayOptions,
    ) -> Result<MultiAxleModel<P>> {
        let input = MultiPointInput::new(spectrum, speed, &self.parameters.offsets(), delays)?;
        MultiAxleModel::new(input, self.structure.clone(), self.catalogue.clone())
    }
}
