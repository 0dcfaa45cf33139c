//! Mechanical second-order models built from named masses, springs and dampers.
//!
//! A [`MechanicalBuilder`] takes the description a vehicle engineer writes — named degrees of
//! freedom (DOFs) with lumped masses, named input points (the track, a road wheel contact), and
//! springs and dampers between two DOFs, between a DOF and an input point, or between a DOF and
//! the fixed ground (the reserved node name `"ground"`) — and assembles
//!
//! $$ M \ddot q + C \dot q + K q = F_0 u + F_1 \dot u , $$
//!
//! with `q ∈ ℝⁿ` the DOF displacements, `u ∈ ℝᵖ` the prescribed input-point displacements, `M`
//! diagonal, `C` and `K` symmetric. A spring of stiffness `k` between DOFs `i` and `j` adds `k`
//! to `K[i,i]` and `K[j,j]` and `-k` to `K[i,j]` and `K[j,i]`; between DOF `i` and input point
//! `p` it adds `k` to `K[i,i]` and to `F₀[i,p]`; to ground it adds `k` to `K[i,i]`. Dampers fill
//! `C` and `F₁` the same way. Elements between the same two nodes act in parallel (they add).
//!
//! The built [`Structure`] is the first-order system, with `x = [q; q̇]` and input vector
//! `r = [u; u̇]`,
//!
//! $$ \dot x = A_s x + E_s r, \qquad
//!    A_s = \begin{bmatrix} 0 & I \\\\ -M^{-1}K & -M^{-1}C \end{bmatrix}, \qquad
//!    E_s = \begin{bmatrix} 0 & 0 \\\\ M^{-1}F_0 & M^{-1}F_1 \end{bmatrix}. $$
//!
//! The accelerations are the lower `n` rows of `[A_s, E_s]` applied to `[x; r]`: they have no
//! direct noise term when `r` is the output of a shaping filter (see
//! [`series`](super::series)), so their variances are finite.
//!
//! ```
//! use randvib::system::MechanicalBuilder;
//! // The paper's two-mass vehicle on a track.
//! let s = MechanicalBuilder::new()
//!     .mass("bogie", 3000.0)?
//!     .mass("body", 13000.0)?
//!     .input("track")?
//!     .spring("track", "bogie", 3.0e6)?
//!     .damper("track", "bogie", 1.2e5)?
//!     .spring("bogie", "body", 1.5e6)?
//!     .damper("bogie", "body", 1.0e5)?
//!     .build()?;
//! assert_eq!((s.dof_count(), s.input_count(), s.state_dim(), s.input_dim()), (2, 1, 4, 2));
//! # Ok::<(), randvib::Error>(())
//! ```
//!
//! ## Validation and free bodies
//! The builder rejects, with a typed error naming the element: a non-positive or non-finite
//! mass, a negative or non-finite stiffness or damping, an unknown or duplicate name, an element
//! with both ends on the same node or with no DOF end, a DOF declared with [`dof`] but never
//! given a mass, a DOF connected to nothing, an input point that reaches no DOF (every element
//! at it is zero or there is none), and a model with no DOF.
//!
//! A DOF that is connected, but has no *stiffness* path to ground or to an input point (held
//! only by dampers, or a chain of masses linked to nothing fixed) is allowed: it is a free rigid
//! body, `K` is singular and `A_s` has an eigenvalue at zero. Its transient covariance is well
//! defined, but no stationary covariance exists (the displacement variance grows without
//! bound); a stationary Lyapunov solve on such a model reports the singular equation.
//! [`Structure::floating_dofs`] lists such DOFs so a caller can check beforehand.
//!
//! [`dof`]: MechanicalBuilder::dof

use super::StateSpace;
use super::driven::{DrivenSystem, Location, Output, combine};
use crate::check;
use crate::error::{Error, Result, name_list};
use faer::{Mat, MatMut, MatRef};

/// One end of a spring or damper.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Node {
    Dof(usize),
    Input(usize),
    Ground,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kind {
    Spring,
    Damper,
}

#[derive(Clone, Debug)]
struct Element {
    kind: Kind,
    a: Node,
    b: Node,
    value: f64,
    label: String,
}

/// Name used for the fixed ground in element labels.
const GROUND: &str = "ground";

/// Builder of a mechanical [`Structure`] from named masses, springs, dampers and input points.
///
/// Every method validates its arguments at once and returns the builder, so a model reads as a
/// chain of `?`. DOFs and input points are numbered in the order they are declared; that order
/// is the order of `q` and `u`.
///
/// # Errors
/// See the [module documentation](self#validation-and-free-bodies).
#[derive(Clone, Debug, Default)]
pub struct MechanicalBuilder {
    dofs: Vec<(String, Option<f64>)>,
    inputs: Vec<String>,
    elements: Vec<Element>,
}

impl MechanicalBuilder {
    /// An empty model.
    pub fn new() -> Self {
        Self::default()
    }

    fn name_taken(&self, name: &str) -> bool {
        name == GROUND
            || self.dofs.iter().any(|(n, _)| n == name)
            || self.inputs.iter().any(|n| n == name)
    }

    fn check_new_name(&self, kind: &'static str, name: &str) -> Result<()> {
        if name.is_empty() {
            return Err(Error::InvalidElement {
                kind,
                name: String::new(),
                problem: "has an empty name: give every degree of freedom and input point a name",
            });
        }
        if self.name_taken(name) {
            return Err(Error::DuplicateName {
                kind,
                name: name.to_owned(),
            });
        }
        Ok(())
    }

    /// Declares a degree of freedom without its mass yet (to fix the order of `q`); give it a
    /// mass later with [`mass`](Self::mass).
    ///
    /// # Errors
    /// [`Error::DuplicateName`] if `name` is taken (or is `"ground"`),
    /// [`Error::InvalidElement`] for an empty name.
    pub fn dof(mut self, name: &str) -> Result<Self> {
        self.check_new_name("degree of freedom", name)?;
        self.dofs.push((name.to_owned(), None));
        Ok(self)
    }

    /// Adds a degree of freedom `name` carrying the lumped mass `mass` (kg), or gives the mass
    /// to a DOF declared with [`dof`](Self::dof).
    ///
    /// # Errors
    /// [`Error::InvalidElement`] if `mass` is not finite and strictly positive,
    /// [`Error::DuplicateName`] if `name` already has a mass or names an input point.
    pub fn mass(mut self, name: &str, mass: f64) -> Result<Self> {
        if !(mass.is_finite() && mass > 0.0) {
            return Err(Error::InvalidElement {
                kind: "mass",
                name: name.to_owned(),
                problem: "mass must be finite and strictly positive (kg)",
            });
        }
        if let Some(slot) = self.dofs.iter_mut().find(|(n, _)| n == name) {
            if slot.1.is_some() {
                return Err(Error::DuplicateName {
                    kind: "mass",
                    name: name.to_owned(),
                });
            }
            slot.1 = Some(mass);
            return Ok(self);
        }
        self.check_new_name("degree of freedom", name)?;
        self.dofs.push((name.to_owned(), Some(mass)));
        Ok(self)
    }

    /// Adds an input point `name` whose displacement `u` is prescribed (by a shaping filter,
    /// say). Its velocity `u̇` enters through dampers.
    ///
    /// # Errors
    /// [`Error::DuplicateName`] if `name` is taken, [`Error::InvalidElement`] for an empty name.
    pub fn input(mut self, name: &str) -> Result<Self> {
        self.check_new_name("input point", name)?;
        self.inputs.push(name.to_owned());
        Ok(self)
    }

    fn node(&self, name: &str) -> Result<Node> {
        if name == GROUND {
            return Ok(Node::Ground);
        }
        if let Some(i) = self.dofs.iter().position(|(n, _)| n == name) {
            return Ok(Node::Dof(i));
        }
        if let Some(p) = self.inputs.iter().position(|n| n == name) {
            return Ok(Node::Input(p));
        }
        Err(Error::UnknownName {
            kind: "degree of freedom or input point",
            name: name.to_owned(),
            known: name_list(
                self.dofs
                    .iter()
                    .map(|(n, _)| n.as_str())
                    .chain(self.inputs.iter().map(String::as_str)),
            ),
        })
    }

    fn element(mut self, kind: Kind, a: &str, b: &str, value: f64) -> Result<Self> {
        let (what, problem) = match kind {
            Kind::Spring => ("spring", "stiffness must be finite and non-negative (N/m)"),
            Kind::Damper => ("damper", "damping must be finite and non-negative (N s/m)"),
        };
        let label = format!("{a}–{b}");
        if !(value.is_finite() && value >= 0.0) {
            return Err(Error::InvalidElement {
                kind: what,
                name: label,
                problem,
            });
        }
        let (na, nb) = (self.node(a)?, self.node(b)?);
        if na == nb {
            return Err(Error::InvalidElement {
                kind: what,
                name: label,
                problem: "connects a node to itself: its two ends must differ",
            });
        }
        if !matches!(na, Node::Dof(_)) && !matches!(nb, Node::Dof(_)) {
            return Err(Error::InvalidElement {
                kind: what,
                name: label,
                problem: "connects no degree of freedom: at least one end must be a mass",
            });
        }
        self.elements.push(Element {
            kind,
            a: na,
            b: nb,
            value,
            label,
        });
        Ok(self)
    }

    /// Adds a linear spring of stiffness `k` (N/m) between `a` and `b`: two DOFs, a DOF and an
    /// input point, or a DOF and `"ground"`.
    ///
    /// # Errors
    /// [`Error::InvalidElement`] for a negative or non-finite `k`, equal ends or no DOF end;
    /// [`Error::UnknownName`] for an undeclared name.
    pub fn spring(self, a: &str, b: &str, k: f64) -> Result<Self> {
        self.element(Kind::Spring, a, b, k)
    }

    /// Adds a linear viscous damper of coefficient `c` (N s/m) between `a` and `b` (as for
    /// [`spring`](Self::spring)).
    ///
    /// # Errors
    /// As for [`spring`](Self::spring).
    pub fn damper(self, a: &str, b: &str, c: f64) -> Result<Self> {
        self.element(Kind::Damper, a, b, c)
    }

    /// Adds a spring from DOF `dof` to the fixed ground (same as `spring(dof, "ground", k)`).
    ///
    /// # Errors
    /// As for [`spring`](Self::spring).
    pub fn spring_to_ground(self, dof: &str, k: f64) -> Result<Self> {
        self.element(Kind::Spring, dof, GROUND, k)
    }

    /// Adds a damper from DOF `dof` to the fixed ground.
    ///
    /// # Errors
    /// As for [`spring`](Self::spring).
    pub fn damper_to_ground(self, dof: &str, c: f64) -> Result<Self> {
        self.element(Kind::Damper, dof, GROUND, c)
    }

    /// Assembles `M, C, K, F₀, F₁` and the first-order matrices `A_s, E_s`.
    ///
    /// # Errors
    /// [`Error::InvalidModel`] for a model with no DOF; [`Error::InvalidElement`] for a DOF
    /// without mass, a DOF connected to nothing, or an input point that reaches no DOF.
    pub fn build(self) -> Result<Structure> {
        let n = self.dofs.len();
        let p = self.inputs.len();
        if n == 0 {
            return Err(Error::InvalidModel {
                what: "the structure has no degree of freedom",
                hint: "add at least one mass with MechanicalBuilder::mass",
            });
        }
        let mut masses = Vec::with_capacity(n);
        for (name, m) in &self.dofs {
            match m {
                Some(m) => masses.push(*m),
                None => {
                    return Err(Error::InvalidElement {
                        kind: "degree of freedom",
                        name: name.clone(),
                        problem: "has no mass: give it one with MechanicalBuilder::mass",
                    });
                }
            }
        }
        let mut mm = Mat::<f64>::zeros(n, n);
        for (i, m) in masses.iter().enumerate() {
            mm[(i, i)] = *m;
        }
        let mut kk = Mat::<f64>::zeros(n, n);
        let mut cc = Mat::<f64>::zeros(n, n);
        let mut f0 = Mat::<f64>::zeros(n, p);
        let mut f1 = Mat::<f64>::zeros(n, p);
        let mut touched = vec![false; n];
        for e in &self.elements {
            let (mat, inp) = match e.kind {
                Kind::Spring => (&mut kk, &mut f0),
                Kind::Damper => (&mut cc, &mut f1),
            };
            let v = e.value;
            for (x, y) in [(e.a, e.b), (e.b, e.a)] {
                if let Node::Dof(i) = x {
                    if v != 0.0 {
                        touched[i] = true;
                    }
                    mat[(i, i)] += v;
                    match y {
                        Node::Dof(j) => mat[(i, j)] -= v,
                        Node::Input(q) => inp[(i, q)] += v,
                        Node::Ground => {}
                    }
                }
            }
        }
        for (i, t) in touched.iter().enumerate() {
            if !t {
                return Err(Error::InvalidElement {
                    kind: "degree of freedom",
                    name: self.dofs[i].0.clone(),
                    problem: "is connected to nothing (no non-zero spring or damper): connect it or remove it",
                });
            }
        }
        for q in 0..p {
            let reaches = (0..n).any(|i| f0[(i, q)] != 0.0 || f1[(i, q)] != 0.0);
            if !reaches {
                return Err(Error::InvalidElement {
                    kind: "input point",
                    name: self.inputs[q].clone(),
                    problem: "reaches no degree of freedom (no non-zero spring or damper at it): connect it or remove it",
                });
            }
        }
        // First-order form.
        let mut a = Mat::<f64>::zeros(2 * n, 2 * n);
        let mut e = Mat::<f64>::zeros(2 * n, 2 * p);
        for i in 0..n {
            a[(i, n + i)] = 1.0;
            let inv = 1.0 / masses[i];
            for j in 0..n {
                a[(n + i, j)] = -kk[(i, j)] * inv;
                a[(n + i, n + j)] = -cc[(i, j)] * inv;
            }
            for q in 0..p {
                e[(n + i, q)] = f0[(i, q)] * inv;
                e[(n + i, p + q)] = f1[(i, q)] * inv;
            }
        }
        // Stiffness connectivity to something fixed (ground or an input point).
        let mut anchored: Vec<bool> = (0..n)
            .map(|i| {
                self.elements.iter().any(|el| {
                    el.kind == Kind::Spring
                        && el.value > 0.0
                        && ((el.a == Node::Dof(i) && !matches!(el.b, Node::Dof(_)))
                            || (el.b == Node::Dof(i) && !matches!(el.a, Node::Dof(_))))
                })
            })
            .collect();
        loop {
            let mut changed = false;
            for el in &self.elements {
                if let (Kind::Spring, Node::Dof(i), Node::Dof(j)) = (el.kind, el.a, el.b)
                    && el.value > 0.0
                    && anchored[i] != anchored[j]
                {
                    anchored[i] = true;
                    anchored[j] = true;
                    changed = true;
                }
            }
            if !changed {
                break;
            }
        }
        let floating = (0..n).filter(|&i| !anchored[i]).collect();
        let check_finite = |what: &'static str, m: MatRef<'_, f64>| check::finite_mat(what, m);
        check_finite("drift A_s (overflow in M⁻¹K or M⁻¹C)", a.as_ref())?;
        check_finite("input matrix E_s (overflow in M⁻¹F)", e.as_ref())?;
        Ok(Structure {
            dof_names: self.dofs.into_iter().map(|(n, _)| n).collect(),
            input_names: self.inputs,
            element_labels: self.elements.iter().map(|e| e.label.clone()).collect(),
            elements: self
                .elements
                .into_iter()
                .map(|e| (e.kind, e.a, e.b, e.value))
                .collect(),
            m: mm,
            c: cc,
            k: kk,
            f0,
            f1,
            a,
            e,
            floating,
        })
    }
}

/// A natural mode of a [`Structure`]: a complex-conjugate eigenvalue pair `λ = -ζω ± iω√(1-ζ²)`
/// of `A_s` (or a real eigenvalue, reported with `ζ ≥ 1`).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Mode {
    /// Undamped natural frequency `ω/2π = |λ|/2π` (Hz).
    pub frequency_hz: f64,
    /// Damping ratio `ζ = -Re λ / |λ|` (1 for a real eigenvalue, negative if unstable).
    pub damping_ratio: f64,
    /// Real part of the eigenvalue (1/s).
    pub re: f64,
    /// Imaginary part of the eigenvalue (rad/s), non-negative.
    pub im: f64,
}

/// A mechanical structure `x' = A_s x + E_s r`, `x = [q; q̇]`, `r = [u; u̇]`, assembled by a
/// [`MechanicalBuilder`] (see the [module documentation](self)).
///
/// Feed it from a shaping filter with [`Series`](super::series::Series), or drive it with white
/// force noise on chosen DOFs via [`with_force_noise`](Self::with_force_noise).
#[derive(Clone, Debug)]
pub struct Structure {
    dof_names: Vec<String>,
    input_names: Vec<String>,
    element_labels: Vec<String>,
    /// `(kind, end a, end b, value)` of every element, in the order added.
    elements: Vec<(Kind, Node, Node, f64)>,
    m: Mat<f64>,
    c: Mat<f64>,
    k: Mat<f64>,
    f0: Mat<f64>,
    f1: Mat<f64>,
    a: Mat<f64>,
    e: Mat<f64>,
    floating: Vec<usize>,
}

impl Structure {
    /// Number `n` of degrees of freedom.
    pub fn dof_count(&self) -> usize {
        self.dof_names.len()
    }

    /// Number `p` of input points.
    pub fn input_count(&self) -> usize {
        self.input_names.len()
    }

    /// State dimension `2n` of `x = [q; q̇]`.
    pub fn state_dim(&self) -> usize {
        2 * self.dof_count()
    }

    /// Dimension `2p` of the input vector `r = [u; u̇]`.
    pub fn input_dim(&self) -> usize {
        2 * self.input_count()
    }

    /// DOF names in the order of `q`.
    pub fn dof_names(&self) -> &[String] {
        &self.dof_names
    }

    /// Input-point names in the order of `u`.
    pub fn input_names(&self) -> &[String] {
        &self.input_names
    }

    /// Labels `"a–b"` of the springs and dampers in the order they were added.
    pub fn element_labels(&self) -> &[String] {
        &self.element_labels
    }

    /// Index of DOF `name` in `q`.
    ///
    /// # Errors
    /// [`Error::UnknownName`] if there is no such DOF.
    pub fn dof_index(&self, name: &str) -> Result<usize> {
        self.dof_names
            .iter()
            .position(|n| n == name)
            .ok_or_else(|| Error::UnknownName {
                kind: "degree of freedom",
                name: name.to_owned(),
                known: name_list(self.dof_names.iter().map(String::as_str)),
            })
    }

    /// Index of input point `name` in `u`.
    ///
    /// # Errors
    /// [`Error::UnknownName`] if there is no such input point.
    pub fn input_index(&self, name: &str) -> Result<usize> {
        self.input_names
            .iter()
            .position(|n| n == name)
            .ok_or_else(|| Error::UnknownName {
                kind: "input point",
                name: name.to_owned(),
                known: name_list(self.input_names.iter().map(String::as_str)),
            })
    }

    /// Mass matrix `M` (`n × n`, diagonal).
    pub fn mass_matrix(&self) -> MatRef<'_, f64> {
        self.m.as_ref()
    }

    /// Damping matrix `C` (`n × n`, symmetric).
    pub fn damping_matrix(&self) -> MatRef<'_, f64> {
        self.c.as_ref()
    }

    /// Stiffness matrix `K` (`n × n`, symmetric).
    pub fn stiffness_matrix(&self) -> MatRef<'_, f64> {
        self.k.as_ref()
    }

    /// Input stiffness matrix `F₀` (`n × p`), multiplying `u`.
    pub fn f0(&self) -> MatRef<'_, f64> {
        self.f0.as_ref()
    }

    /// Input damping matrix `F₁` (`n × p`), multiplying `u̇`.
    pub fn f1(&self) -> MatRef<'_, f64> {
        self.f1.as_ref()
    }

    /// First-order drift `A_s` (`2n × 2n`).
    pub fn a(&self) -> MatRef<'_, f64> {
        self.a.as_ref()
    }

    /// First-order input matrix `E_s` (`2n × 2p`), multiplying `r = [u; u̇]`.
    pub fn e(&self) -> MatRef<'_, f64> {
        self.e.as_ref()
    }

    /// Names of the DOFs with no stiffness path to ground or to an input point (free rigid
    /// bodies). If any, `A_s` is singular and no stationary covariance exists.
    pub fn floating_dofs(&self) -> Vec<&str> {
        self.floating
            .iter()
            .map(|&i| self.dof_names[i].as_str())
            .collect()
    }

    /// Natural modes from the eigenvalues of `A_s`, sorted by increasing frequency: one entry
    /// per complex-conjugate pair (taken with `Im λ > 0`) and one per real eigenvalue.
    ///
    /// # Errors
    /// [`Error::NoConvergence`] if the eigenvalue iteration fails (extreme parameter values).
    pub fn modes(&self) -> Result<Vec<Mode>> {
        let ev = self.a.eigenvalues().map_err(|_| Error::NoConvergence {
            what: "eigenvalues of the structure's drift A_s",
            iterations: 0,
            hint: "masses, stiffnesses or dampings span too many orders of magnitude; rescale the units",
        })?;
        let mut modes: Vec<Mode> = ev
            .iter()
            .filter(|z| z.im >= 0.0)
            .map(|z| {
                let r = z.re.hypot(z.im);
                Mode {
                    frequency_hz: r / (2.0 * core::f64::consts::PI),
                    damping_ratio: if r > 0.0 { -z.re / r } else { 0.0 },
                    re: z.re,
                    im: z.im,
                }
            })
            .collect();
        modes.sort_by(|x, y| x.frequency_hz.total_cmp(&y.frequency_hz));
        Ok(modes)
    }

    /// Output rows over `[x; r] = [q; q̇; u; u̇]` (`outputs.len() × (2n + 2p)`): unit rows for
    /// displacements, velocities and input-point values, the DOF's row of `[A_s, E_s]` for
    /// an acceleration, and their combinations for relative motions, element forces and
    /// [`Output::Combination`]s. Use them with any model of the input `r`; fed by a filter,
    /// [`Series`](super::series::Series) builds the same rows over its own state.
    ///
    /// # Errors
    /// [`Error::UnknownName`] for an unknown DOF, input point or element;
    /// [`Error::InvalidModel`] for an index [`Location`], which only a series system resolves.
    pub fn output_rows(&self, outputs: &[Output]) -> Result<Mat<f64>> {
        let (n, p) = (self.dof_count(), self.input_count());
        let width = 2 * n + 2 * p;
        let mut rows = Mat::<f64>::zeros(outputs.len(), width);
        for (i, o) in outputs.iter().enumerate() {
            if contains_location(o) {
                return Err(Error::InvalidModel {
                    what: "an index location names a row of a series system, not of a structure",
                    hint: "use a named output here, or select it on the Series",
                });
            }
            for (c, loc) in self.locate_terms(o)? {
                match loc {
                    Location::State(k) => rows[(i, k)] += c,
                    Location::FilterOutput(j) => rows[(i, 2 * n + j)] += c,
                    Location::StateRate(r) => {
                        for j in 0..2 * n {
                            rows[(i, j)] += c * self.a[(r, j)];
                        }
                        for j in 0..2 * p {
                            rows[(i, 2 * n + j)] += c * self.e[(r, j)];
                        }
                    }
                }
            }
        }
        Ok(rows)
    }

    /// A node by name: a DOF, an input point or the ground.
    fn node_by_name(&self, name: &str) -> Result<Node> {
        if name == GROUND {
            return Ok(Node::Ground);
        }
        if let Some(i) = self.dof_names.iter().position(|n| n == name) {
            return Ok(Node::Dof(i));
        }
        if let Some(q) = self.input_names.iter().position(|n| n == name) {
            return Ok(Node::Input(q));
        }
        Err(Error::UnknownName {
            kind: "degree of freedom or input point",
            name: name.to_owned(),
            known: name_list(
                self.dof_names
                    .iter()
                    .chain(&self.input_names)
                    .map(String::as_str)
                    .chain([GROUND]),
            ),
        })
    }

    /// Displacement (`rate = false`) or velocity of a node, as locations (none for ground).
    fn node_terms(&self, node: Node, rate: bool) -> Option<Location> {
        let (n, p) = (self.dof_count(), self.input_count());
        let off = usize::from(rate);
        match node {
            Node::Dof(i) => Some(Location::State(off * n + i)),
            Node::Input(q) => Some(Location::FilterOutput(off * p + q)),
            Node::Ground => None,
        }
    }

    /// `x_a − x_b` (or the velocity difference), scaled by `c`.
    fn relative_terms(&self, a: &str, b: &str, rate: bool, c: f64) -> Result<Vec<(f64, Location)>> {
        let (na, nb) = (self.node_by_name(a)?, self.node_by_name(b)?);
        if na == nb {
            return Err(Error::InvalidModel {
                what: "a relative motion of a node with itself",
                hint: "name two different nodes (DOFs, input points or \"ground\")",
            });
        }
        let mut out = Vec::with_capacity(2);
        if let Some(l) = self.node_terms(na, rate) {
            out.push((c, l));
        }
        if let Some(l) = self.node_terms(nb, rate) {
            out.push((-c, l));
        }
        Ok(out)
    }

    /// Total stiffness (`Kind::Spring`) or damping of the elements between `a` and `b`.
    fn element_total(&self, kind: Kind, a: &str, b: &str) -> Result<Option<f64>> {
        let (na, nb) = (self.node_by_name(a)?, self.node_by_name(b)?);
        let mut found = false;
        let mut total = 0.0;
        for &(k, x, y, v) in &self.elements {
            if k == kind && ((x, y) == (na, nb) || (x, y) == (nb, na)) {
                found = true;
                total += v;
            }
        }
        Ok(found.then_some(total))
    }

    fn element_terms(
        &self,
        a: &str,
        b: &str,
        spring: bool,
        damper: bool,
    ) -> Result<Vec<(f64, Location)>> {
        let mut out = Vec::new();
        let mut any = false;
        for (wanted, kind, rate) in [(spring, Kind::Spring, false), (damper, Kind::Damper, true)] {
            if !wanted {
                continue;
            }
            if let Some(v) = self.element_total(kind, a, b)? {
                any = true;
                if v != 0.0 {
                    out.extend(self.relative_terms(a, b, rate, v)?);
                }
            }
        }
        if !any {
            let kind = match (spring, damper) {
                (true, false) => "spring",
                (false, true) => "damper",
                _ => "spring or damper",
            };
            return Err(Error::UnknownName {
                kind,
                name: format!("{a}–{b}"),
                known: name_list(self.element_labels.iter().map(String::as_str)),
            });
        }
        Ok(out)
    }

    /// The structure driven by white noise forces instead of its input points (which are then
    /// held fixed): `M q̈ + C q̇ + K q = Σᵢ e_{dofᵢ} wᵢ(t)`, `E[w wᵀ] = W δ`, as a
    /// [`StateSpace`] on `x = [q; q̇]` with `B = [0; M⁻¹ [e_{dof₁} … e_{dofₘ}]]`.
    ///
    /// Accelerations of such a system contain white noise directly and have no finite variance;
    /// displacements and velocities do.
    ///
    /// # Errors
    /// [`Error::UnknownName`] for an unknown DOF, [`Error::InvalidModel`] for an empty list,
    /// and the [`StateSpace::new`] errors for a bad `W` (it must be `m × m`, symmetric positive
    /// semidefinite).
    pub fn with_force_noise(&self, dofs: &[&str], w: Mat<f64>) -> Result<StateSpace> {
        if dofs.is_empty() {
            return Err(Error::InvalidModel {
                what: "no degree of freedom receives the noise force",
                hint: "name at least one DOF",
            });
        }
        let n = self.dof_count();
        let mut b = Mat::<f64>::zeros(2 * n, dofs.len());
        for (col, name) in dofs.iter().enumerate() {
            let i = self.dof_index(name)?;
            b[(n + i, col)] = 1.0 / self.m[(i, i)];
        }
        StateSpace::new(self.a.clone(), b, w)
    }
}

impl DrivenSystem for Structure {
    fn state_dim(&self) -> usize {
        Structure::state_dim(self)
    }

    fn input_dim(&self) -> usize {
        Structure::input_dim(self)
    }

    fn drift_into(&self, _t: f64, a: MatMut<'_, f64>) {
        crate::linalg::small::copy_mat(a, self.a());
    }

    fn input_matrix_into(&self, _t: f64, e: MatMut<'_, f64>) {
        crate::linalg::small::copy_mat(e, self.e());
    }

    fn is_time_invariant(&self) -> bool {
        true
    }

    fn locate(&self, output: &Output) -> Result<Location> {
        let n = self.dof_count();
        let p = self.input_count();
        Ok(match output {
            Output::Displacement(name) => Location::State(self.dof_index(name)?),
            Output::Velocity(name) => Location::State(n + self.dof_index(name)?),
            Output::Acceleration(name) => Location::StateRate(n + self.dof_index(name)?),
            Output::InputDisplacement(name) => Location::FilterOutput(self.input_index(name)?),
            Output::InputVelocity(name) => Location::FilterOutput(p + self.input_index(name)?),
            Output::Location(l) => *l,
            other => match self.locate_terms(other)?.as_slice() {
                [(c, l)] if *c == 1.0 => *l,
                _ => {
                    return Err(Error::InvalidModel {
                        what: "this output is a combination of several state locations",
                        hint: "resolve it with DrivenSystem::locate_terms (Series::with_outputs does)",
                    });
                }
            },
        })
    }

    fn locate_terms(&self, output: &Output) -> Result<Vec<(f64, Location)>> {
        match output {
            Output::RelativeDisplacement(a, b) => self.relative_terms(a, b, false, 1.0),
            Output::RelativeVelocity(a, b) => self.relative_terms(a, b, true, 1.0),
            Output::SpringForce(a, b) => self.element_terms(a, b, true, false),
            Output::DamperForce(a, b) => self.element_terms(a, b, false, true),
            Output::ElementForce(a, b) => self.element_terms(a, b, true, true),
            Output::Combination { terms, .. } => combine(terms, |o| self.locate_terms(o)),
            other => Ok(vec![(1.0, self.locate(other)?)]),
        }
    }
}

/// Whether an output is, or combines, an index [`Output::Location`].
fn contains_location(o: &Output) -> bool {
    match o {
        Output::Location(_) => true,
        Output::Combination { terms, .. } => terms.iter().any(|(_, t)| contains_location(t)),
        _ => false,
    }
}
