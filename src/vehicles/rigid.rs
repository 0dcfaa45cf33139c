//! Rigid bodies with bounce, pitch and roll on top of the mechanical builder.
//!
//! The [`MechanicalBuilder`] assembles springs and dampers between named *points* (unit
//! placeholder masses), which gives the stiffness and damping of the elements in point
//! coordinates `z` (`K_z`, `C_z`, `F₀_z`, `F₁_z`). Each point lies on a rigid body with
//! generalized coordinates bounce `y_b` and (optionally) pitch `θ_b` and roll `φ_b`; a point
//! at the longitudinal position `ξ` (m, positive forward) and lateral position `η` (m,
//! positive to the left) moves with `z = y_b + ξ θ_b + η φ_b` (small angles), so `z = T q`. The rigid-body model is the congruence
//!
//! $$ M_q \ddot q + T^\mathsf T C_z T\\, \dot q + T^\mathsf T K_z T\\, q
//!    = T^\mathsf T F_{0,z}\\, u + T^\mathsf T F_{1,z}\\, \dot u, \qquad
//!    M_q = \mathrm{diag}(m_b, J_b, I_b, …), $$
//!
//! with first-order form `ẋ = A_s x + E_s r`, `x = [q; q̇]`, `r = [u; u̇]`, as for a
//! [`Structure`]. Output rows over `[x; r]` are built from `T` and the element list (point
//! accelerations, relative displacements of two points, element forces).

use crate::error::{Error, Result, name_list};
use crate::system::{DrivenSystem, Location, MechanicalBuilder, Output, Structure};
use faer::{Mat, MatMut, MatRef};

/// One spring–damper pair of a [`RigidModel`], between two points or a point and an input.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Link {
    pub a: String,
    pub b: String,
    pub k: f64,
    pub c: f64,
}

/// A body: name, mass, pitch inertia (`None`: no pitch), roll inertia (`None`: no roll).
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Body {
    pub name: String,
    pub mass: f64,
    pub inertia: Option<f64>,
    pub roll_inertia: Option<f64>,
}

/// A point on a body at longitudinal position `xi` (positive forward) and lateral position
/// `eta` (positive to the left).
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Point {
    pub name: String,
    pub body: usize,
    pub xi: f64,
    pub eta: f64,
}

/// Rigid bodies with bounce, pitch and roll on top of the mechanical builder.
///
/// The [`MechanicalBuilder`] assembles springs and dampers between named *points* (unit
/// placeholder masses), which gives the stiffness and damping of the elements in point
/// coordinates `z` (`K_z`, `C_z`, `F₀_z`, `F₁_z`). Each point lies on a rigid body with
/// generalized coordinates bounce `y_b` and (optionally) pitch `θ_b` and roll `φ_b`; a point
/// at the longitudinal position `ξ` (m, positive forward) and lateral position `η` (m,
/// positive to the left) moves with `z = y_b + ξ θ_b + η φ_b` (small angles), so `z = T q`. The rigid-body model is the congruence
///
/// $$ M_q \ddot q + T^\mathsf T C_z T\\, \dot q + T^\mathsf T K_z T\\, q
///    = T^\mathsf T F_{0,z}\\, u + T^\mathsf T F_{1,z}\\, \dot u, \qquad
///    M_q = \mathrm{diag}(m_b, J_b, I_b, …), $$
///
/// with first-order form `ẋ = A_s x + E_s r`, `x = [q; q̇]`, `r = [u; u̇]`, as for a
/// [`Structure`]. Output rows over `[x; r]` are built from `T` and the element list (point
/// accelerations, relative displacements of two points, element forces).
///
/// A rigid-body model: a [`DrivenSystem`] on
/// `x = [q; q̇]`, `q` the bounce (named after the body), pitch (`"<body> pitch"`) and roll
/// (`"<body> roll"`) coordinates, driven by `r = [u; u̇]` at its input points.
#[derive(Clone, Debug)]
pub struct RigidModel {
    coords: Vec<String>,
    points: Vec<Point>,
    inputs: Vec<String>,
    links: Vec<Link>,
    /// `T` (points × coordinates).
    t: Mat<f64>,
    a: Mat<f64>,
    e: Mat<f64>,
    structure: Structure,
}

impl RigidModel {
    /// Assembles the model; `links` refer to point and input names.
    pub(crate) fn new(
        bodies: &[Body],
        points: Vec<Point>,
        inputs: &[&str],
        links: Vec<Link>,
    ) -> Result<Self> {
        let mut coords = Vec::new();
        // Columns of each body's bounce, pitch and roll coordinates.
        let mut col_of = Vec::with_capacity(bodies.len());
        let mut masses = Vec::new();
        for b in bodies {
            crate::check::positive("body mass (kg)", b.mass)?;
            let bounce = coords.len();
            coords.push(b.name.clone());
            masses.push(b.mass);
            let pitch = match b.inertia {
                Some(j) => {
                    crate::check::positive("body pitch inertia (kg m²)", j)?;
                    coords.push(format!("{} pitch", b.name));
                    masses.push(j);
                    Some(coords.len() - 1)
                }
                None => None,
            };
            let roll = match b.roll_inertia {
                Some(j) => {
                    crate::check::positive("body roll inertia (kg m²)", j)?;
                    coords.push(format!("{} roll", b.name));
                    masses.push(j);
                    Some(coords.len() - 1)
                }
                None => None,
            };
            col_of.push((bounce, pitch, roll));
        }
        let (np, nq) = (points.len(), coords.len());
        let mut t = Mat::<f64>::zeros(np, nq);
        let mut builder = MechanicalBuilder::new();
        for (i, p) in points.iter().enumerate() {
            let (c, pitch, roll) = col_of[p.body];
            t[(i, c)] = 1.0;
            if let Some(cp) = pitch {
                t[(i, cp)] = p.xi;
            } else if p.xi != 0.0 {
                return Err(Error::InvalidElement {
                    kind: "point",
                    name: p.name.clone(),
                    problem: "lies off the centre of a body without pitch: give the body a pitch inertia or put the point at ξ = 0",
                });
            }
            if let Some(cr) = roll {
                t[(i, cr)] = p.eta;
            } else if p.eta != 0.0 {
                return Err(Error::InvalidElement {
                    kind: "point",
                    name: p.name.clone(),
                    problem: "lies off the centre line of a body without roll: give the body a roll inertia or put the point at η = 0",
                });
            }
            builder = builder.mass(&p.name, 1.0)?;
        }
        for name in inputs {
            builder = builder.input(name)?;
        }
        for l in &links {
            builder = builder.spring(&l.a, &l.b, l.k)?.damper(&l.a, &l.b, l.c)?;
        }
        let structure = builder.build()?;
        let congruence =
            |m: MatRef<'_, f64>| mat_mul(mat_mul(t.transpose(), m).as_ref(), t.as_ref());
        let kq = congruence(structure.stiffness_matrix());
        let cq = congruence(structure.damping_matrix());
        let f0 = mat_mul(t.transpose(), structure.f0());
        let f1 = mat_mul(t.transpose(), structure.f1());
        let p = inputs.len();
        let mut a = Mat::<f64>::zeros(2 * nq, 2 * nq);
        let mut e = Mat::<f64>::zeros(2 * nq, 2 * p);
        for i in 0..nq {
            a[(i, nq + i)] = 1.0;
            let inv = 1.0 / masses[i];
            for j in 0..nq {
                a[(nq + i, j)] = -kq[(i, j)] * inv;
                a[(nq + i, nq + j)] = -cq[(i, j)] * inv;
            }
            for q in 0..p {
                e[(nq + i, q)] = f0[(i, q)] * inv;
                e[(nq + i, p + q)] = f1[(i, q)] * inv;
            }
        }
        crate::check::finite_mat("rigid-body drift A_s", a.as_ref())?;
        crate::check::finite_mat("rigid-body input matrix E_s", e.as_ref())?;
        Ok(Self {
            coords,
            points,
            inputs: inputs.iter().map(|s| (*s).to_owned()).collect(),
            links,
            t,
            a,
            e,
            structure,
        })
    }

    /// Coordinate names in the order of `q` (`"<body>"` bounce, `"<body> pitch"`,
    /// `"<body> roll"`).
    pub fn coordinates(&self) -> &[String] {
        &self.coords
    }

    /// Input-point names in the order of `u`.
    pub fn input_names(&self) -> &[String] {
        &self.inputs
    }

    /// The point-coordinate structure the elements were assembled in (unit placeholder
    /// masses; its stiffness and damping matrices are `K_z`, `C_z`).
    pub fn point_structure(&self) -> &Structure {
        &self.structure
    }

    /// `T` (points × coordinates), `z = T q`.
    pub fn kinematics(&self) -> MatRef<'_, f64> {
        self.t.as_ref()
    }

    /// `A_s`.
    pub fn a(&self) -> MatRef<'_, f64> {
        self.a.as_ref()
    }

    /// `E_s`.
    pub fn e(&self) -> MatRef<'_, f64> {
        self.e.as_ref()
    }

    /// Number of coordinates `n`.
    pub fn coordinate_count(&self) -> usize {
        self.coords.len()
    }

    fn coord_index(&self, name: &str) -> Result<usize> {
        self.coords
            .iter()
            .position(|c| c == name)
            .ok_or_else(|| Error::UnknownName {
                kind: "coordinate",
                name: name.to_owned(),
                known: name_list(self.coords.iter().map(String::as_str)),
            })
    }

    fn point_index(&self, name: &str) -> Result<usize> {
        self.points
            .iter()
            .position(|p| p.name == name)
            .ok_or_else(|| Error::UnknownName {
                kind: "point",
                name: name.to_owned(),
                known: name_list(self.points.iter().map(|p| p.name.as_str())),
            })
    }

    fn input_index(&self, name: &str) -> Result<usize> {
        self.inputs
            .iter()
            .position(|p| p == name)
            .ok_or_else(|| Error::UnknownName {
                kind: "input point",
                name: name.to_owned(),
                known: name_list(self.inputs.iter().map(String::as_str)),
            })
    }

    fn width(&self) -> usize {
        2 * self.coords.len() + 2 * self.inputs.len()
    }

    /// Row over `[x; r]` of the displacement (`order = 0`), velocity (1) or acceleration (2)
    /// of a point or input `name`.
    pub(crate) fn node_row(&self, name: &str, order: usize) -> Result<Vec<f64>> {
        let (nq, p) = (self.coords.len(), self.inputs.len());
        let mut row = vec![0.0; self.width()];
        if let Ok(q) = self.input_index(name) {
            match order {
                0 => row[2 * nq + q] = 1.0,
                1 => row[2 * nq + p + q] = 1.0,
                _ => {
                    return Err(Error::InvalidModel {
                        what: "the acceleration of an input point is not a finite-variance output",
                        hint: "ask for the displacement or velocity of the input point",
                    });
                }
            }
            return Ok(row);
        }
        let i = self.point_index(name)?;
        for c in 0..nq {
            let tic = self.t[(i, c)];
            if tic == 0.0 {
                continue;
            }
            match order {
                0 => row[c] += tic,
                1 => row[nq + c] += tic,
                _ => {
                    for j in 0..2 * nq {
                        row[j] += tic * self.a[(nq + c, j)];
                    }
                    for j in 0..2 * p {
                        row[2 * nq + j] += tic * self.e[(nq + c, j)];
                    }
                }
            }
        }
        Ok(row)
    }

    /// Row over `[x; r]` of the displacement (`order = 0`), velocity (1) or acceleration (2)
    /// of `Σ w_c q_c`, a combination of coordinates (a point of a body that carries no
    /// element: `y + ξ θ + η φ`).
    pub(crate) fn coordinates_row(&self, terms: &[(&str, f64)], order: usize) -> Result<Vec<f64>> {
        let (nq, p) = (self.coords.len(), self.inputs.len());
        let mut row = vec![0.0; self.width()];
        for &(name, w) in terms {
            let c = self.coord_index(name)?;
            match order {
                0 => row[c] += w,
                1 => row[nq + c] += w,
                _ => {
                    for j in 0..2 * nq {
                        row[j] += w * self.a[(nq + c, j)];
                    }
                    for j in 0..2 * p {
                        row[2 * nq + j] += w * self.e[(nq + c, j)];
                    }
                }
            }
        }
        Ok(row)
    }

    /// Row over `[x; r]` of the force of the link between `a` and `b` on `b`'s side, acting
    /// towards `a`: `k (z_a − z_b) + c (ż_a − ż_b)` (positive in compression when `a` is
    /// below `b`).
    pub(crate) fn link_force_row(&self, a: &str, b: &str) -> Result<Vec<f64>> {
        let l = self
            .links
            .iter()
            .find(|l| (l.a == a && l.b == b) || (l.a == b && l.b == a))
            .ok_or_else(|| Error::UnknownName {
                kind: "link",
                name: format!("{a}–{b}"),
                known: name_list(self.links.iter().map(|l| l.a.as_str())),
            })?;
        let (za, zb) = (self.node_row(a, 0)?, self.node_row(b, 0)?);
        let (va, vb) = (self.node_row(a, 1)?, self.node_row(b, 1)?);
        Ok((0..self.width())
            .map(|j| l.k * (za[j] - zb[j]) + l.c * (va[j] - vb[j]))
            .collect())
    }

    /// Row over `[x; r]` of `z_a − z_b`.
    pub(crate) fn travel_row(&self, a: &str, b: &str) -> Result<Vec<f64>> {
        let (za, zb) = (self.node_row(a, 0)?, self.node_row(b, 0)?);
        Ok(za.iter().zip(&zb).map(|(x, y)| x - y).collect())
    }
}

fn mat_mul(a: MatRef<'_, f64>, b: MatRef<'_, f64>) -> Mat<f64> {
    let mut c = Mat::<f64>::zeros(a.nrows(), b.ncols());
    faer::linalg::matmul::matmul(c.as_mut(), faer::Accum::Replace, a, b, 1.0, faer::Par::Seq);
    c
}

impl DrivenSystem for RigidModel {
    fn state_dim(&self) -> usize {
        2 * self.coords.len()
    }

    fn input_dim(&self) -> usize {
        2 * self.inputs.len()
    }

    fn drift_into(&self, _t: f64, a: MatMut<'_, f64>) {
        let mut a = a;
        a.copy_from(self.a.as_ref());
    }

    fn input_matrix_into(&self, _t: f64, e: MatMut<'_, f64>) {
        let mut e = e;
        e.copy_from(self.e.as_ref());
    }

    fn is_time_invariant(&self) -> bool {
        true
    }

    fn locate(&self, output: &Output) -> Result<Location> {
        let (n, p) = (self.coords.len(), self.inputs.len());
        Ok(match output {
            Output::Displacement(name) => Location::State(self.coord_index(name)?),
            Output::Velocity(name) => Location::State(n + self.coord_index(name)?),
            Output::Acceleration(name) => Location::StateRate(n + self.coord_index(name)?),
            Output::InputDisplacement(name) => Location::FilterOutput(self.input_index(name)?),
            Output::InputVelocity(name) => Location::FilterOutput(p + self.input_index(name)?),
            Output::Location(l) => *l,
            _ => {
                return Err(Error::InvalidModel {
                    what: "relative motions and element forces of a rigid-body model",
                    hint: "write the output as Output::Combination of the displacements and velocities of its coordinates and inputs",
                });
            }
        })
    }
}
