//! Models as data: parameters, coordinates, frames (products of `Trans`, `RotX`, `RotY`,
//! `RotZ` and earlier frames), bodies, joints, rolling wheels and generalized forces, as the
//! loader ([`crate::loader`]) validated them from a model file.

use std::path::PathBuf;

use serde::Deserialize;

use crate::expr::{self, Ast};

/// The thesis numbers of a model's printed matrix form (for the equations documents).
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Printed {
    pub mass: String,
    pub coriolis: String,
    pub gravity: String,
    pub forces: String,
}

/// A parameter with its default value (thesis symbol, e.g. `Iw1`).
#[derive(Clone, Debug)]
pub struct Param {
    pub name: String,
    pub value: f64,
    pub doc: String,
    /// Must be > 0: declared `positive = true`, or used as a body's mass or inertia.
    pub positive: bool,
}

/// One factor of a frame's transform product.
#[derive(Clone, Debug)]
pub enum Factor {
    /// An earlier frame, by index.
    Frame(usize),
    Trans([Ast; 3]),
    /// Rotation about axis 0 (X), 1 (Y) or 2 (Z) by an angle.
    Rot(usize, Angle),
    /// Free joint `f`'s motion ([`Free`]): its configuration at the instant (`Var::Pose`), then
    /// its six local coordinates as `Trans(vx, vy, vz) · RotX(wx) · RotY(wy) · RotZ(wz)`.
    Free(usize),
}

/// The angle of a rotation factor: a coordinate, or a parameter (a constant angle, such as a
/// tilted axis).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Angle {
    Coord(usize),
    Param(usize),
    /// Minus a parameter (`RotY(-lambda)`): a constant angle the other way.
    NegParam(usize),
    /// `k` quarter turns, exact: `RotX(pi/2)` (k = 1), `RotX(pi)` (2, to turn axes over),
    /// `RotX(-pi/2)` (3).
    Quarter(u8),
}

impl Angle {
    /// The sine and cosine of `k` quarter turns.
    pub fn quarter(k: u8) -> (i64, i64) {
        match k % 4 {
            0 => (0, 1),
            1 => (1, 0),
            2 => (0, -1),
            _ => (-1, 0),
        }
    }
}

#[derive(Clone, Debug)]
pub struct Frame {
    pub name: String,
    pub factors: Vec<Factor>,
    pub thesis: String,
}

/// A rigid body: its frame, its centre of mass in that frame (default: the origin) and its
/// inertia matrix about the centre of mass in the frame's axes (diagonal `inertia`, optional
/// off-diagonal `products`).
#[derive(Clone, Debug)]
pub struct Body {
    pub name: String,
    pub frame: usize,
    pub mass: Ast,
    pub inertia: [Ast; 3],
    /// `[Ixy, Ixz, Iyz]`, if any.
    pub products: Option<[Ast; 3]>,
    /// Centre of mass in the body's frame, if not its origin.
    pub com: Option<[Ast; 3]>,
    /// The body's angular velocity, components in its frame, if the file writes it (else
    /// derived: the frame's rate plus the rotor's spin; where written, checked against that).
    pub omega: Option<Declared<[Ast; 3]>>,
    /// The angular velocity of the frame the components are taken in (for Euler's equations),
    /// if written (else derived, Rᵀ Ṙ; where written, checked).
    pub frame_omega: Option<Declared<[Ast; 3]>>,
    /// Applied torque on the body, components in its frame.
    pub torque: [Ast; 3],
    /// Applied force through the centre of mass, components in the body's frame (a push, a
    /// thruster); its generalized forces are its virtual power, as for torques.
    pub force: [Ast; 3],
    /// Loads written in ground axes (`[[loads]]` with `in = "world"`: wind, a tether):
    /// turned into the body's axes by the derivation (structured form only).
    pub world_loads: Vec<WorldLoad>,
    /// Thesis labels of the body's Euler equations about its X, Y, Z axes.
    pub euler: [String; 3],
    /// Set when the inertia is written in a frame that does not spin with the body.
    pub spin: Option<Spin>,
    /// How to draw it; `None`: the box with the body's inertia.
    pub shape: Option<Shape>,
    /// Where the shape's centre is in the body's frame (`center`; default: the frame origin).
    pub shape_center: Option<[Ast; 3]>,
    pub thesis: String,
}

/// A force and a torque in ground axes on a body, the force at a point of the body's frame
/// (`None`: the centre of mass).
#[derive(Clone, Debug)]
pub struct WorldLoad {
    pub force: [Ast; 3],
    pub torque: [Ast; 3],
    pub at: Option<[Ast; 3]>,
}

/// Where something stands in the model file (1-based).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Position {
    pub line: usize,
    pub column: usize,
}

/// A quantity the tool derives but the model file may also write (the thesis models do, with
/// their equation numbers): the written value, and where each of its components stands, so
/// that a mismatch with the derived value can be reported there.
#[derive(Clone, Debug)]
pub struct Declared<T> {
    pub value: T,
    pub at: Vec<Position>,
}

/// How a body is drawn (for animations), dimensions as parameter expressions, axes of the
/// body's frame (0 = X, 1 = Y, 2 = Z).
#[derive(Clone, Debug)]
pub enum Shape {
    /// A thin disk (a wheel) about `axis`; `thickness` defaults to a tenth of the radius.
    Disk {
        radius: Ast,
        thickness: Option<Ast>,
        axis: usize,
    },
    /// A cylinder (a rod) along `axis`, centred on the frame origin.
    Cylinder {
        radius: Ast,
        length: Ast,
        axis: usize,
    },
    /// A box with edges along the frame's axes, centred on the frame origin.
    Box { size: [Ast; 3] },
    /// A ball.
    Sphere { radius: Ast },
}

/// A body whose inertia is written in a non-spinning frame is a gyrostat: a housing that
/// turns with the frame and a rotor symmetric about `axis`, spun by coordinate `coord`.
/// Exact for a symmetric rotor; for unequal transverse inertias the housing needs the
/// constraint moments `housing` (directions in the body frame, unknown magnitudes): written, or
/// (`None`) derived as the directions the frame cannot turn about.
#[derive(Clone, Debug)]
pub struct Spin {
    pub coord: usize,
    pub axis: usize,
    pub housing: Option<Vec<[Ast; 3]>>,
    /// Where each written housing direction stands (checked against the derived ones).
    pub housing_at: Vec<Position>,
}

/// A connection of `child` to `parent` (`None`: the ground) at the origin of frame `at`:
/// an unknown force (components in `at`, named `forces`) and unknown reaction moments along
/// `moments` (directions in the child's frame), equal and opposite on the parent.
#[derive(Clone, Debug)]
pub struct Joint {
    pub name: String,
    pub parent: Option<usize>,
    pub child: usize,
    pub at: usize,
    pub forces: [String; 3],
    pub moments: Vec<[Ast; 3]>,
    pub thesis: String,
}

/// A row of the thesis' transformation: `Σ coefficient · (Euler equation of body, axis)`.
#[derive(Clone, Debug)]
pub struct Row {
    pub thesis: String,
    /// `(body, axis, coefficient)`.
    pub terms: Vec<(usize, usize, Ast)>,
}

/// A knife-edge wheel rolling without slip on the ground plane `Z = 0`: the body (its frame's
/// origin is the wheel's centre), the axle axis of the body's frame, the radius.
#[derive(Clone, Debug)]
pub struct Wheel {
    pub body: usize,
    pub axle: usize,
    pub radius: Ast,
}

/// A joint that closes a kinematic loop (`[[loops]]`): point `a_at` of body `a` and point
/// `b_at` of body `b` (`None`: the ground; its points in ground axes) coincide, and for a
/// hinge one axis of their frames stays parallel; a slider keeps the points on a line along
/// an axis of `a` and the frames aligned. The holonomic constraints (`p_a − p_b = 0` or
/// `(p_a − p_b) × e_a = 0`, `e_a × e_b = 0` per parallel axis, ground axes), of which the
/// derivation keeps an independent set (a planar loop keeps two); their multipliers are the
/// joint's force on `a` and its couple, ground axes.
#[derive(Clone, Debug)]
pub struct Loop {
    pub name: String,
    pub a: Option<usize>,
    pub a_at: [Ast; 3],
    pub b: Option<usize>,
    pub b_at: [Ast; 3],
    pub kind: LoopKind,
}

/// What a loop-closing joint keeps (axes `X`, `Y`, `Z` = 0, 1, 2 of both bodies' frames).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LoopKind {
    /// The two points coincide.
    Point,
    /// The points coincide and this axis of the two frames stays parallel.
    Hinge(usize),
    /// The points stay on a line along this axis of `a`'s frame, and the two frames do not
    /// turn relative to each other (their other two axes stay parallel).
    Slider(usize),
}

/// A free joint (`kind = "free"`, from the ground): its body moves in six degrees of freedom.
/// Its configuration is the position and a unit quaternion, `[x, y, z, qx, qy, qz, qw]`
/// (`Var::Pose(7 f ..)`), its speeds the body's linear and angular velocity in its own axes
/// (Pinocchio's layout). The derivation places the body at the configuration of the instant
/// times six local coordinates, `Trans(vx, vy, vz) · RotX(wx) · RotY(wy) · RotZ(wz)`, which
/// are zero at the instant and whose rates are the speeds there (a chart that moves with the
/// body: no Euler-angle singularity anywhere); their accelerations differ from the speeds'
/// rates by a product of speeds, which the derivation accounts for.
#[derive(Clone, Debug)]
pub struct Free {
    pub name: String,
    pub body: usize,
    /// The frame it places (named after its body, first among the frames).
    pub frame: usize,
    /// The first of its six local coordinates (named after its speeds, `base_vx`, ...,
    /// `base_wz`).
    pub coord: usize,
}

/// The suffixes of a free joint's configuration and of its speeds.
pub const FREE_POSE: [&str; 7] = ["x", "y", "z", "qx", "qy", "qz", "qw"];
pub const FREE_SPEEDS: [&str; 6] = ["vx", "vy", "vz", "wx", "wy", "wz"];

/// A rolling constraint `d(coordinate)/dt = rate`, for a contact coordinate.
#[derive(Clone, Debug)]
pub struct Constraint {
    pub coord: usize,
    pub rate: Ast,
    pub thesis: String,
}

/// A validated model.
#[derive(Clone, Debug)]
pub struct Model {
    pub file: PathBuf,
    /// The model file's text (what it was loaded from, to tell one file from another).
    pub source: String,
    /// The files the model file imports (its URDF): a build script reruns when they change.
    pub imports: Vec<PathBuf>,
    pub name: String,
    pub title: String,
    pub chapter: Option<u32>,
    pub params: Vec<Param>,
    /// Generalized coordinates first (thesis equation order), then contact coordinates.
    pub coords: Vec<String>,
    pub n_generalized: usize,
    pub inputs: Vec<String>,
    /// Gravitational acceleration, components in the ground frame.
    pub gravity: [Ast; 3],
    pub constraints: Vec<Constraint>,
    pub frames: Vec<Frame>,
    pub bodies: Vec<Body>,
    /// Generalized force per generalized coordinate, if the file writes them (else derived: the
    /// applied torques' virtual power; where written, checked).
    pub forces: Option<Declared<Vec<Ast>>>,
    pub joints: Vec<Joint>,
    /// The thesis' transformations of the Euler equations, one row per coordinate, if given.
    pub transformations: Option<Vec<Row>>,
    pub printed: Option<Printed>,
    /// The radicands of the model's `sqrt(...)` calls (parameter-only), in order of first use:
    /// each square root is a constant the derivation treats as its own parameter, numbered
    /// after the declared ones.
    pub derived: Vec<Ast>,
    /// The derivation the file asks for (`derivation = "expanded" | "structured"`), if any.
    pub form: Option<crate::Form>,
    /// Rolling wheels whose contact the tool derives (holonomic and velocity constraints).
    pub wheels: Vec<Wheel>,
    /// Joints that close kinematic loops (holonomic constraints).
    pub loops: Vec<Loop>,
    /// Generalized coordinates and speeds the wheels' constraints make dependent.
    pub dependent: Vec<usize>,
    pub dependent_speeds: Vec<usize>,
    /// Joints' springs, dampers and drives (`stiffness`, `damping`, `rest`, `drive` on a
    /// joint).
    pub joint_loads: Vec<JointLoad>,
    /// The frames whose placement, Jacobian and acceleration bias the generated code gives
    /// (`frames_out`; default: every body's frame, by the body's name).
    pub frames_out: Vec<FrameOut>,
    /// Free joints, whose local coordinates come first among the coordinates (and their
    /// configurations first in `q`).
    pub free: Vec<Free>,
}

/// An output frame: its name in the outputs and the model frame it is.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FrameOut {
    pub name: String,
    pub frame: usize,
}

/// A joint's spring, damper and drive, acting on the one generalized coordinate that turns or
/// slides the joint (its angle or its travel, checked by the loader): the generalized force
/// `drive − k (q − rest) − c q̇` on that coordinate, the potential energy `k (q − rest)² / 2`.
/// Both methods add the force to the coordinate's row (a torque pair about the axis, or a
/// force pair along it, has exactly that virtual power); the stiffness lands in `G`, the
/// damping in `C`, the drive (an expression of the inputs: an actuator's torque or force) in
/// `Q`, the potential in the energy.
#[derive(Clone, Debug)]
pub struct JointLoad {
    pub joint: usize,
    pub coord: usize,
    pub stiffness: Ast,
    pub rest: Ast,
    pub damping: Ast,
    pub drive: Ast,
}

impl Model {
    /// The joints' springs', dampers' and drives' generalized force on coordinate `j`.
    pub fn joint_force(&self, j: usize) -> Ast {
        let mut total = Ast::Num(crate::ir::Rational::integer(0));
        for s in self.joint_loads.iter().filter(|s| s.coord == j) {
            let q = Ast::Ident(self.coords[j].clone(), 0);
            let rate = Ast::Ident(format!("{}_dot", self.coords[j]), 0);
            let stretch = Ast::Sub(Box::new(q), Box::new(s.rest.clone()));
            let spring = Ast::Mul(Box::new(s.stiffness.clone()), Box::new(stretch));
            let damper = Ast::Mul(Box::new(s.damping.clone()), Box::new(rate));
            let both = Ast::Add(Box::new(spring), Box::new(damper));
            let driven = Ast::Add(Box::new(total), Box::new(s.drive.clone()));
            total = Ast::Sub(Box::new(driven), Box::new(both));
        }
        total
    }

    /// The springs' potential energy, `Σ k (q − rest)² / 2`.
    pub fn joint_energy(&self) -> Ast {
        let mut total = Ast::Num(crate::ir::Rational::integer(0));
        for s in &self.joint_loads {
            let q = Ast::Ident(self.coords[s.coord].clone(), 0);
            let stretch = Ast::Sub(Box::new(q), Box::new(s.rest.clone()));
            let square = Ast::Pow(Box::new(stretch), 2);
            let k = Ast::Mul(Box::new(s.stiffness.clone()), Box::new(square));
            let two = Ast::Num(crate::ir::Rational::integer(2));
            total = Ast::Add(
                Box::new(total),
                Box::new(Ast::Div(Box::new(k), Box::new(two))),
            );
        }
        total
    }
}

/// What a name in an expression refers to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Symbol {
    Param(usize),
    Coord(usize),
    Rate(usize),
    /// `<coordinate>_ddot`: only in expressions given to [`Model::expression`].
    Accel(usize),
    Input(usize),
}

impl Model {
    pub fn n(&self) -> usize {
        self.n_generalized
    }

    /// The free joint and component (0..6) whose local coordinate `i` is, if it is one.
    pub fn free_local(&self, i: usize) -> Option<(usize, usize)> {
        let f = self
            .free
            .iter()
            .position(|f| (f.coord..f.coord + 6).contains(&i))?;
        Some((f, i - self.free[f].coord))
    }

    /// The length of `q`: the coordinates, with seven per free joint for its six.
    pub fn nq(&self) -> usize {
        self.coords.len() + self.free.len()
    }

    /// Where coordinate `i` stands in `q`; `None` for a free joint's local coordinate (zero at
    /// every instant, not in `q`: its joint's `Var::Pose` are).
    pub fn q_index(&self, i: usize) -> Option<usize> {
        match self.free_local(i) {
            Some(_) => None,
            None => Some(i + self.free.len()),
        }
    }

    /// Where `Var::Pose(k)` stands in `q` (the free joints' configurations come first).
    pub fn pose_q_index(&self, k: usize) -> usize {
        k
    }

    /// The names of `q`'s entries, in order.
    pub fn configuration_names(&self) -> Vec<String> {
        let mut out: Vec<String> = self.pose_names();
        out.extend(
            (0..self.coords.len())
                .filter(|&i| self.free_local(i).is_none())
                .map(|i| self.coords[i].clone()),
        );
        out
    }

    /// The free joints' configuration components (`Var::Pose` order).
    pub fn pose_names(&self) -> Vec<String> {
        self.free
            .iter()
            .flat_map(|f| FREE_POSE.iter().map(move |c| format!("{}_{c}", f.name)))
            .collect()
    }

    /// The speeds' names: `<coordinate>_dot`, or a free joint's (`base_vx`, ...).
    pub fn speed_names(&self) -> Vec<String> {
        (0..self.coords.len())
            .map(|i| match self.free_local(i) {
                Some(_) => self.coords[i].clone(),
                None => format!("{}_dot", self.coords[i]),
            })
            .collect()
    }

    /// Whether the model has constraints that the generated code solves with (`[[wheels]]`,
    /// `[[loops]]`): dependent coordinates and speeds, multipliers.
    pub fn constrained(&self) -> bool {
        !self.wheels.is_empty() || !self.loops.is_empty()
    }

    /// Resolves a name used in an expression.
    pub fn lookup(&self, name: &str) -> Option<Symbol> {
        if let Some(i) = self.params.iter().position(|p| p.name == name) {
            return Some(Symbol::Param(i));
        }
        // A free joint's local coordinates are named after its speeds (zero at the instant,
        // they are nothing an expression could use): `base_vx` is the speed, `base_vx_dot` its
        // rate.
        if let Some(i) = self.coords.iter().position(|c| c == name) {
            return Some(match self.free_local(i) {
                Some(_) => Symbol::Rate(i),
                None => Symbol::Coord(i),
            });
        }
        if let Some(base) = name.strip_suffix("_ddot") {
            if let Some(i) = self.coords.iter().position(|c| c == base) {
                return match self.free_local(i) {
                    Some(_) => None,
                    None => Some(Symbol::Accel(i)),
                };
            }
        }
        if let Some(base) = name.strip_suffix("_dot") {
            if let Some(i) = self.coords.iter().position(|c| c == base) {
                return Some(match self.free_local(i) {
                    Some(_) => Symbol::Accel(i),
                    None => Symbol::Rate(i),
                });
            }
        }
        self.inputs
            .iter()
            .position(|c| c == name)
            .map(Symbol::Input)
    }

    /// The names used when printing results.
    pub fn names(&self) -> crate::ir::Names {
        crate::ir::Names {
            params: self
                .params
                .iter()
                .map(|p| p.name.clone())
                .chain(self.derived.iter().map(root_name))
                .collect(),
            coords: self.coords.clone(),
            inputs: self.inputs.clone(),
            extras: self.moment_unknowns(),
            speeds: match self.free.is_empty() {
                true => Vec::new(),
                false => self.speed_names(),
            },
            poses: self.pose_names(),
        }
    }

    /// The unknown reaction moments of the joints and housings, in derivation order.
    pub fn moment_unknowns(&self) -> Vec<String> {
        let mut out = Vec::new();
        for j in &self.joints {
            for k in 0..j.moments.len() {
                out.push(format!("M_{}_{}", j.name, k + 1));
            }
        }
        for b in &self.bodies {
            for k in 0..self.housing_count(b) {
                out.push(format!("H_{}_{}", b.name, k + 1));
            }
        }
        out
    }

    /// The rotations of a frame's transform chain, in order: `(axis, coordinate)`.
    pub fn rotations(&self, frame: usize) -> Vec<(usize, usize)> {
        let mut out = Vec::new();
        for f in &self.frames[frame].factors {
            match f {
                Factor::Frame(i) => out.extend(self.rotations(*i)),
                Factor::Rot(axis, Angle::Coord(q)) => out.push((*axis, *q)),
                Factor::Rot(_, Angle::Param(_) | Angle::NegParam(_) | Angle::Quarter(_)) => {}
                Factor::Trans(_) => {}
                Factor::Free(k) => {
                    let c = self.free[*k].coord;
                    out.extend([(0, c + 3), (1, c + 4), (2, c + 5)]);
                }
            }
        }
        out
    }

    /// How many housing constraint moments a gyrostat body has: as written, or as derived
    /// ([`Model::derived_housing_count`]).
    pub fn housing_count(&self, b: &Body) -> usize {
        match &b.spin {
            None => 0,
            Some(Spin {
                housing: Some(h), ..
            }) => h.len(),
            Some(_) => self.derived_housing_count(b),
        }
    }

    /// The derived number of housing moments: one per direction the housing frame cannot turn
    /// about (3 minus the distinct coordinates it turns by); a frame that turns every way
    /// carries the rotor's axial moment, about the spin axis (one).
    pub fn derived_housing_count(&self, b: &Body) -> usize {
        if b.spin.is_none() {
            return 0;
        }
        let mut coords: Vec<usize> = self.rotations(b.frame).iter().map(|r| r.1).collect();
        coords.sort_unstable();
        coords.dedup();
        match 3usize.saturating_sub(coords.len()) {
            0 => 1,
            k => k,
        }
    }

    /// The index among the derived square roots of `sqrt(radicand)`.
    pub fn derived_index(&self, radicand: &Ast) -> Option<usize> {
        let key = canonical(radicand);
        self.derived.iter().position(|r| canonical(r) == key)
    }

    /// The joint that connects a body to the ground (the rolling contact), if any.
    pub fn ground_joint(&self) -> Option<usize> {
        self.joints.iter().position(|j| j.parent.is_none())
    }

    /// The ground joint when it is a rolling contact (a contact coordinate moves at a rate that
    /// is not identically zero): where lift-off (`N <= 0`) and slipping (the friction cone) end
    /// the rolling model. A joint to the ground that is a rail or a pin (contact rates "0") is
    /// not one: its reaction may take either sign.
    pub fn rolling_ground_joint(&self) -> Option<usize> {
        let rolls = self.constraints.iter().any(|c| !c.rate.is_zero());
        if rolls {
            self.ground_joint()
        } else {
            None
        }
    }

    /// The generalized coordinate that tilts the ground-contact body about its forward (X)
    /// axis — the first `RotX` of its frame's chain — if there is one: at ±π/2 a wheel lies flat.
    pub fn tilt(&self) -> Option<usize> {
        let body = self.joints[self.ground_joint()?].child;
        self.rotations(self.bodies[body].frame)
            .into_iter()
            .find(|&(axis, q)| axis == 0 && q < self.n())
            .map(|(_, q)| q)
    }

    /// The coordinates that are rotor spins (of the gyrostat bodies), in body order.
    pub fn spin_coordinates(&self) -> Vec<usize> {
        self.bodies
            .iter()
            .filter_map(|b| b.spin.as_ref().map(|s| s.coord))
            .collect()
    }

    /// The joint that carries body `b`.
    pub fn inbound(&self, b: usize) -> Option<&Joint> {
        self.joints.iter().find(|j| j.child == b)
    }

    /// The sum of the bodies' masses (zero masses left out): the centre of mass divides by it.
    pub fn total_mass(&self) -> Ast {
        let masses = self.bodies.iter().map(|b| &b.mass).filter(|m| !m.is_zero());
        masses
            .cloned()
            .reduce(|a, b| Ast::Add(Box::new(a), Box::new(b)))
            .unwrap_or(Ast::Num(crate::ir::Rational::integer(0)))
    }

    /// The parameter index whose reciprocal (`Var::InvP`) is `1 / total_mass()`: one past the
    /// declared parameters and the square roots, computed with them in `Model::new`.
    pub fn total_mass_index(&self) -> usize {
        self.params.len() + self.derived.len()
    }

    /// The output frame of a name (a `[[frames]]` entry, or a body: its frame); an unknown name
    /// is an error that lists the nearest known ones.
    pub fn frame_out(&self, name: &str) -> Result<FrameOut, String> {
        let frame = match self.bodies.iter().find(|b| b.name == name) {
            Some(b) => b.frame,
            None => match self.frames.iter().position(|f| f.name == name) {
                Some(f) => f,
                None => {
                    let mut known: Vec<&str> = self
                        .bodies
                        .iter()
                        .map(|b| b.name.as_str())
                        .chain(self.frames.iter().map(|f| f.name.as_str()))
                        .collect();
                    known.sort_by(|a, b| {
                        let d = |x: &str| strsim::damerau_levenshtein(name, x);
                        d(a).cmp(&d(b)).then(a.cmp(b))
                    });
                    known.dedup();
                    known.truncate(5);
                    return Err(format!(
                        "unknown frame '{name}' (nearest: {})",
                        known.join(", ")
                    ));
                }
            },
        };
        Ok(FrameOut {
            name: name.to_string(),
            frame,
        })
    }

    /// The output frames of a list of names (each a frame or a body, named once); an error
    /// says which entry (its index) and why.
    pub fn frames_named<S: AsRef<str>>(
        &self,
        names: &[S],
    ) -> Result<Vec<FrameOut>, (usize, String)> {
        let mut out: Vec<FrameOut> = Vec::with_capacity(names.len());
        for (k, name) in names.iter().enumerate() {
            let f = self.frame_out(name.as_ref()).map_err(|m| (k, m))?;
            if out.iter().any(|o| o.name == f.name) {
                return Err((k, format!("'{}' is named twice", f.name)));
            }
            out.push(f);
        }
        Ok(out)
    }

    /// Default parameter values, in declaration order.
    pub fn default_values(&self) -> Vec<f64> {
        self.params.iter().map(|p| p.value).collect()
    }
}

/// An expression's text without source positions (to tell equal radicands apart from others).
pub fn canonical(ast: &Ast) -> String {
    expr::infix(ast, &|n| n.to_string(), &|f, a| format!("{f}({a})"))
}

/// How a square root of a parameter formula is named in outputs: `sqrt(l2)`, `sqrt(a + b)`.
pub fn root_name(radicand: &Ast) -> String {
    let c = canonical(radicand);
    match c.strip_prefix('(').and_then(|s| s.strip_suffix(')')) {
        Some(inner) => format!("sqrt({inner})"),
        None => format!("sqrt({c})"),
    }
}

/// Evaluates a parameter-only expression at the default values.
pub fn eval_constant(model: &Model, ast: &Ast) -> Option<f64> {
    Some(match ast {
        Ast::Num(r) => r.to_f64(),
        Ast::Ident(n, _) => match model.lookup(n)? {
            Symbol::Param(i) => model.params[i].value,
            _ => return None,
        },
        Ast::Neg(a) => -eval_constant(model, a)?,
        Ast::Add(a, b) => eval_constant(model, a)? + eval_constant(model, b)?,
        Ast::Sub(a, b) => eval_constant(model, a)? - eval_constant(model, b)?,
        Ast::Mul(a, b) => eval_constant(model, a)? * eval_constant(model, b)?,
        Ast::Div(a, b) => eval_constant(model, a)? / eval_constant(model, b)?,
        Ast::Pow(a, e) => eval_constant(model, a)?.powi(*e as i32),
        Ast::Call(f, args, _) => match (f.as_str(), args.as_slice()) {
            ("sqrt", [a]) => {
                let v = eval_constant(model, a)?;
                if v < 0.0 {
                    return None;
                }
                v.sqrt()
            }
            _ => return None,
        },
    })
}
