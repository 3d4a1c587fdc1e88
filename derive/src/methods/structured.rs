//! The structured derivation: both methods on an expression [`Graph`], nothing expanded, no
//! CAS. Its cost grows polynomially with the number of bodies (the expanded form's grows
//! exponentially with the depth of the chain), so it is the one for large models.
//!
//! - Kinematics are recursive: each frame's rotation, origin, angular velocity and
//!   acceleration and its origin's velocity and acceleration are built from its parent's
//!   (`ω = R_Bᵀ ω_A + ω_B` for a product `A·B`, and the like), so a body reuses its parent's;
//!   partial velocities are derivatives taken node by node (memoized).
//! - **Newton–Euler**, projected on the partial velocities (Kane's form of d'Alembert's
//!   principle, the projection the thesis' transformations perform): per body the Newton
//!   residual `m (a − g)` and the Euler residual `I α + Ω × I ω` (in the body's frame, `Ω`
//!   the frame's rate), dotted with `∂v/∂u_j` and `∂ω/∂u_j`. The joint and contact forces do no
//!   work along them and drop out; they are found afterwards from Newton's equation of each
//!   joint's subtree.
//! - **Lagrange**: `T` and `V` from the same kinematics, `d/dt ∂T/∂q̇ − ∂T/∂q + ∂V/∂q` for every
//!   coordinate, the rolling constraints' multipliers eliminated (row `j` plus `∂ẋ_k/∂u_j`
//!   times contact row `k`).
//! - The two agree when every entry of `M`, `C`, `G`, `Q` agrees in the exact randomized
//!   identity test of [`crate::identity`].

use std::collections::HashMap;

use crate::error::Error;
use crate::expr::Ast;
use crate::graph::{Graph, Id};
use crate::identity::{self, Agreement};
use crate::ir::{Rational, Var};
use crate::model::{Angle, Factor, Model, Symbol};

#[path = "recursive.rs"]
mod recursive;

/// Random points of the agreement test.
pub const POINTS: usize = 2;

/// `M u̇ + C + G = Q` as graph nodes (`mass[i][j]` is the coefficient of `u̇_j` in row `i`).
#[derive(Clone, Debug)]
pub struct Rows {
    pub mass: Vec<Vec<Id>>,
    pub coriolis: Vec<Id>,
    pub gravity: Vec<Id>,
    pub forces: Vec<Id>,
}

/// A model derived in structured form.
#[derive(Clone, Debug)]
pub struct Structured {
    pub model: Model,
    pub graph: Graph,
    /// The equations the generated code is built from.
    pub newton_euler: Rows,
    pub lagrange: Rows,
    /// `T + V`, contact speeds eliminated.
    pub energy: Id,
    /// `ẋ, ẏ` of the contact point.
    pub contact_rates: Vec<Id>,
    /// Per joint, the force on its child, components in the joint's frame, in q, u, u̇.
    pub reactions: Vec<[Id; 3]>,
    /// The joints' reaction moments, named (see `Builder::reaction_moments`), in q, u, u̇, τ.
    pub moments: Vec<(String, Id)>,
    /// How Newton–Euler = Lagrange was decided.
    pub agreement: Agreement,
    /// Per `[[wheels]]` entry, its contact with the ground (derived).
    pub contacts: Vec<Contact>,
    /// With wheels: the methods compared with the constraints (set by `crate::derive_as`).
    pub manifold: Option<crate::identity::ManifoldCheck>,
    /// `M u̇ + C + G` (Newton–Euler's, inputs and applied loads left out) by the recursive
    /// Newton–Euler algorithm over the joints' subtrees, proved equal to the rows' by the
    /// exact identity test; `None` where the model is not a tree of such joints.
    pub inverse_dynamics: Option<Vec<Id>>,
    /// `u̇` of `M u̇ + C + G = Q` by the articulated-body algorithm, proved to satisfy the rows
    /// by the exact identity test of rational functions; `None` where the model is not a tree
    /// of one-speed joints.
    pub forward_dynamics: Option<Vec<Id>>,
    /// How `forward_dynamics` was proved to satisfy the rows.
    pub forward_agreement: Option<Agreement>,
}

/// A knife-edge wheel's contact with the ground plane. With `e` the axle (unit, ground axes)
/// and `k` the vertical, the rim point lowest along `k` is `c + r (e_z e − k) / √(1 − e_z²)`
/// (`c` the centre): it needs a square root once the wheel is leaned and steered.
#[derive(Clone, Debug)]
pub struct Contact {
    /// The contact point's height, `c_z − r √(1 − e_z²)`: zero is a holonomic constraint
    /// (identically zero for a wheel whose frame starts at its contact point).
    pub height: Id,
    /// The velocity of the wheel's material point at the contact, components in the wheel's
    /// frame (rolling without slip: zero; its vertical part is the height's rate), linear in
    /// the speeds.
    pub velocity: [Id; 3],
    /// `b` of `d/dt velocity = A u̇ + b` (the rate of those components with u̇ = 0).
    pub bias: [Id; 3],
    /// The wheel frame's rotation from the ground and its angular velocity (own axes): to
    /// take the contact velocity in ground axes where the height holds identically.
    pub rotation: [[Id; 3]; 3],
    pub frame_rate: [Id; 3],
    /// From the wheel's centre to its contact point, ground axes.
    pub arm: [Id; 3],
}

/// A wheel's contact force on its body in ground axes, in the multipliers `λ` of its rows
/// (see [`Builder::wheel_forces`]), and where it acts.
struct WheelForce {
    body: usize,
    /// The contact point, ground axes.
    point: V3,
    force: V3,
}

/// Contact speeds and accelerations by variable, and each contact coordinate's rate.
type ContactRates = (HashMap<Var, Id>, Vec<(usize, Id)>);

type V3 = [Id; 3];
type M3 = [[Id; 3]; 3];

/// A frame: rotation from the ground, origin in ground axes; in its own axes its angular
/// velocity and the velocity of its origin (contact speeds eliminated). For a factor of a
/// product, the same relative to the frame before it.
#[derive(Clone, Copy)]
struct Pose {
    r: M3,
    o: V3,
    w: V3,
    v: V3,
    /// Angular acceleration and the origin's acceleration (inertial, own axes); for a factor,
    /// `al` is its relative angular acceleration and `a` the second derivative of its offset.
    al: V3,
    a: V3,
}

/// One body's kinematics, contact speeds eliminated.
struct Kin {
    mass: Id,
    inertia: M3,
    /// Centre of mass (ground axes), its velocity and acceleration.
    p: V3,
    v: V3,
    a: V3,
    /// Velocity with the contact speeds still free (for Lagrange's `T`).
    v_free: V3,
    /// Velocity and acceleration of the centre of mass, in the body's frame.
    v_body: V3,
    a_body: V3,
    /// d/dt of the components of `omega`.
    omega_rate: V3,
    /// Angular velocity of the body and of its frame, body axes.
    omega: V3,
    frame: V3,
    torque: V3,
    /// The applied force, body axes and ground axes.
    force: V3,
    force_ground: V3,
    /// For a gyrostat: the spin coordinate and axis.
    spin: Option<(usize, usize)>,
}

struct Builder<'m> {
    model: &'m Model,
    g: Graph,
}

impl Builder<'_> {
    fn ast(&mut self, a: &Ast) -> Result<Id, Error> {
        Ok(match a {
            Ast::Num(r) => self.g.num(*r),
            Ast::Ident(name, _) => {
                let v = match self.model.lookup(name) {
                    Some(Symbol::Param(i)) => Var::Param(i),
                    Some(Symbol::Coord(i)) => Var::Coord(i),
                    Some(Symbol::Rate(i)) => Var::Rate(i),
                    Some(Symbol::Accel(i)) => Var::Accel(i),
                    Some(Symbol::Input(i)) => Var::Input(i),
                    None => return Err(Error::Derivation(format!("unknown symbol '{name}'"))),
                };
                self.g.var(v)
            }
            Ast::Neg(x) => {
                let x = self.ast(x)?;
                self.g.neg(x)
            }
            Ast::Add(x, y) => {
                let (x, y) = (self.ast(x)?, self.ast(y)?);
                self.g.add(x, y)
            }
            Ast::Sub(x, y) => {
                let (x, y) = (self.ast(x)?, self.ast(y)?);
                self.g.sub(x, y)
            }
            Ast::Mul(x, y) => {
                let (x, y) = (self.ast(x)?, self.ast(y)?);
                self.g.mul(x, y)
            }
            Ast::Div(x, y) => {
                let x = self.ast(x)?;
                let y = self.inverse(y)?;
                self.g.mul(x, y)
            }
            Ast::Pow(x, e) => {
                let x = self.ast(x)?;
                let mut p = self.g.one();
                for _ in 0..*e {
                    p = self.g.mul(p, x);
                }
                p
            }
            Ast::Call(f, args, _) => match (f.as_str(), args.as_slice()) {
                ("sqrt", [r]) => match self.model.derived_index(r) {
                    Some(k) => self.g.var(Var::Param(self.model.params.len() + k)),
                    None => {
                        return Err(Error::Derivation(
                            "sqrt of an unregistered expression".into(),
                        ))
                    }
                },
                (fname @ ("sin" | "cos"), [Ast::Ident(c, _)]) => match self.model.lookup(c) {
                    Some(Symbol::Coord(i)) if fname == "sin" => self.g.var(Var::Sin(i)),
                    Some(Symbol::Coord(i)) => self.g.var(Var::Cos(i)),
                    Some(Symbol::Param(i)) if fname == "sin" => self.g.var(Var::SinP(i)),
                    Some(Symbol::Param(i)) => self.g.var(Var::CosP(i)),
                    _ => return Err(Error::Derivation(format!("{f}({c}): not a coordinate"))),
                },
                _ => return Err(Error::Derivation(format!("unexpected call '{f}'"))),
            },
        })
    }

    /// `1 / a` for a divisor (the loader admits numbers and powers of positive parameters).
    fn inverse(&mut self, a: &Ast) -> Result<Id, Error> {
        Ok(match a {
            Ast::Num(r) => {
                let inv = Rational::new(r.den as i128, r.num as i128)
                    .ok_or_else(|| Error::Derivation("division by zero".into()))?;
                self.g.num(inv)
            }
            Ast::Ident(name, _) => match self.model.lookup(name) {
                Some(Symbol::Param(i)) => self.g.var(Var::InvP(i)),
                _ => return Err(Error::Derivation(format!("division by '{name}'"))),
            },
            Ast::Neg(x) => {
                let x = self.inverse(x)?;
                self.g.neg(x)
            }
            Ast::Mul(x, y) => {
                let (x, y) = (self.inverse(x)?, self.inverse(y)?);
                self.g.mul(x, y)
            }
            Ast::Div(x, y) => {
                let (x, y) = (self.inverse(x)?, self.ast(y)?);
                self.g.mul(x, y)
            }
            Ast::Pow(x, e) => {
                let x = self.inverse(x)?;
                let mut p = self.g.one();
                for _ in 0..*e {
                    p = self.g.mul(p, x);
                }
                p
            }
            _ => return Err(Error::Derivation("unsupported divisor".into())),
        })
    }

    fn vec3(&mut self, v: &[Ast; 3]) -> Result<V3, Error> {
        Ok([self.ast(&v[0])?, self.ast(&v[1])?, self.ast(&v[2])?])
    }

    /// Every acceleration set to zero (the bias parts of accelerations).
    fn no_accel(&mut self) -> HashMap<Var, Id> {
        let z = self.g.zero();
        (0..self.model.coords.len())
            .map(|i| (Var::Accel(i), z))
            .collect()
    }

    fn zeros(&mut self) -> V3 {
        let z = self.g.zero();
        [z; 3]
    }

    fn identity(&mut self) -> M3 {
        let (z, o) = (self.g.zero(), self.g.one());
        std::array::from_fn(|i| std::array::from_fn(|j| if i == j { o } else { z }))
    }

    fn mat_vec(&mut self, m: &M3, v: &V3) -> V3 {
        std::array::from_fn(|i| self.g.dot(&m[i], v))
    }

    /// `mᵀ v`.
    fn mat_t_vec(&mut self, m: &M3, v: &V3) -> V3 {
        std::array::from_fn(|i| {
            let col = [m[0][i], m[1][i], m[2][i]];
            self.g.dot(&col, v)
        })
    }

    fn mat_mul(&mut self, a: &M3, b: &M3) -> M3 {
        std::array::from_fn(|i| {
            std::array::from_fn(|j| {
                let col = [b[0][j], b[1][j], b[2][j]];
                self.g.dot(&a[i], &col)
            })
        })
    }

    fn add3(&mut self, a: &V3, b: &V3) -> V3 {
        std::array::from_fn(|i| self.g.add(a[i], b[i]))
    }

    fn sub3(&mut self, a: &V3, b: &V3) -> V3 {
        std::array::from_fn(|i| self.g.sub(a[i], b[i]))
    }

    fn scale3(&mut self, k: Id, a: &V3) -> V3 {
        std::array::from_fn(|i| self.g.mul(k, a[i]))
    }

    fn cross(&mut self, a: &V3, b: &V3) -> V3 {
        std::array::from_fn(|i| {
            let (j, k) = ((i + 1) % 3, (i + 2) % 3);
            let x = self.g.mul(a[j], b[k]);
            let y = self.g.mul(a[k], b[j]);
            self.g.sub(x, y)
        })
    }

    fn dt3(&mut self, a: &V3) -> Result<V3, Error> {
        Ok([self.g.dt(a[0])?, self.g.dt(a[1])?, self.g.dt(a[2])?])
    }

    fn partial3(&mut self, a: &V3, v: Var) -> Result<V3, Error> {
        Ok([
            self.g.partial(a[0], v)?,
            self.g.partial(a[1], v)?,
            self.g.partial(a[2], v)?,
        ])
    }

    fn subst3(&mut self, a: &V3, map: &HashMap<Var, Id>) -> V3 {
        let r = self.g.substitute(a, map);
        [r[0], r[1], r[2]]
    }

    /// `A·B` of two frames: `ω = R_Bᵀ ω_A + ω_B`, `v = R_Bᵀ (v_A + ω_A × o_B) + v_B`: each
    /// frame's rates from its parent's in a few operations.
    ///
    /// Accelerations the same way (the recursion of Newton–Euler algorithms):
    /// `α = R_Bᵀ α_A + (R_Bᵀ ω_A) × ω_B + α_B` and
    /// `a = R_Bᵀ (a_A + α_A × o_B + ω_A × (ω_A × o_B) + 2 ω_A × ȯ_B + ö_B)`. `b` is a primitive
    /// factor: a translation (`R_B = I`) or a rotation (`o_B = 0`).
    fn compose(&mut self, a: &Pose, b: &Pose) -> Pose {
        let r = self.mat_mul(&a.r, &b.r);
        let ro = self.mat_vec(&a.r, &b.o);
        let o = self.add3(&a.o, &ro);
        let wa = self.mat_t_vec(&b.r, &a.w);
        let w = self.add3(&wa, &b.w);
        let wo = self.cross(&a.w, &b.o);
        let va = self.add3(&a.v, &wo);
        let va = self.add3(&va, &b.v);
        let v = self.mat_t_vec(&b.r, &va);
        let ala = self.mat_t_vec(&b.r, &a.al);
        let transport = self.cross(&wa, &b.w);
        let al = self.add3(&ala, &transport);
        let al = self.add3(&al, &b.al);
        let alo = self.cross(&a.al, &b.o);
        let wwo = self.cross(&a.w, &wo);
        let wv = self.cross(&a.w, &b.v);
        let two = self.g.int(2);
        let cor = self.scale3(two, &wv);
        let mut acc = self.add3(&a.a, &alo);
        acc = self.add3(&acc, &wwo);
        acc = self.add3(&acc, &cor);
        acc = self.add3(&acc, &b.a);
        let acc = self.mat_t_vec(&b.r, &acc);
        Pose {
            r,
            o,
            w,
            v,
            al,
            a: acc,
        }
    }

    /// A frame's factors with named frames after the first spelled out (so that every factor
    /// `compose` meets is primitive).
    fn primitive_factors(&self, factors: &[Factor], first: bool) -> Vec<(Factor, bool)> {
        let mut out = Vec::new();
        for (k, f) in factors.iter().enumerate() {
            match f {
                Factor::Frame(i) if !(first && k == 0) => {
                    out.extend(self.primitive_factors(&self.model.frames[*i].factors, false))
                }
                other => out.push((other.clone(), first && k == 0)),
            }
        }
        out
    }

    /// Each frame of the model, built from the frames it names.
    fn frames(&mut self, contact: &HashMap<Var, Id>) -> Result<Vec<Pose>, Error> {
        let mut out: Vec<Pose> = Vec::with_capacity(self.model.frames.len());
        for frame in &self.model.frames {
            let mut pose = Pose {
                r: self.identity(),
                o: self.zeros(),
                w: self.zeros(),
                v: self.zeros(),
                al: self.zeros(),
                a: self.zeros(),
            };
            let mut pending: Vec<(Pose, bool)> = Vec::new();
            for (f, first) in self.primitive_factors(&frame.factors, true) {
                let factor = match &f {
                    // A named frame first is that frame.
                    Factor::Frame(i) if first => {
                        pose = out[*i];
                        continue;
                    }
                    Factor::Frame(_) => {
                        return Err(Error::Derivation("a named frame inside a product".into()))
                    }
                    Factor::Trans(t) => {
                        let o = self.vec3(t)?;
                        let rate = self.dt3(&o)?;
                        let rate = self.subst3(&rate, contact);
                        let acc = self.dt3(&rate)?;
                        Pose {
                            r: self.identity(),
                            o,
                            w: self.zeros(),
                            v: rate,
                            al: self.zeros(),
                            a: self.subst3(&acc, contact),
                        }
                    }
                    Factor::Rot(axis, angle) => {
                        let (s, c, rate) = match *angle {
                            Angle::Coord(q) => (
                                self.g.var(Var::Sin(q)),
                                self.g.var(Var::Cos(q)),
                                Some(Var::Rate(q)),
                            ),
                            Angle::Param(p) => {
                                (self.g.var(Var::SinP(p)), self.g.var(Var::CosP(p)), None)
                            }
                            Angle::NegParam(p) => {
                                let s = self.g.var(Var::SinP(p));
                                (self.g.neg(s), self.g.var(Var::CosP(p)), None)
                            }
                            Angle::Quarter(k) => {
                                let (s, c) = Angle::quarter(k);
                                (self.g.int(s), self.g.int(c), None)
                            }
                        };
                        let mut r = self.identity();
                        let (i, j) = match axis {
                            0 => (1, 2),
                            1 => (2, 0),
                            _ => (0, 1),
                        };
                        let ns = self.g.neg(s);
                        r[i][i] = c;
                        r[j][j] = c;
                        r[i][j] = ns;
                        r[j][i] = s;
                        let mut w = self.zeros();
                        let mut al = self.zeros();
                        if let Some(Var::Rate(q)) = rate {
                            let (u, ud) = (self.g.var(Var::Rate(q)), self.g.var(Var::Accel(q)));
                            let sub = self.g.substitute(&[u, ud], contact);
                            w[*axis] = sub[0];
                            al[*axis] = sub[1];
                        }
                        Pose {
                            r,
                            o: self.zeros(),
                            w,
                            v: self.zeros(),
                            al,
                            a: self.zeros(),
                        }
                    }
                };
                let constant = match &f {
                    Factor::Rot(_, angle) => !matches!(angle, Angle::Coord(_)),
                    _ => factor.o.iter().all(|&x| self.g.is_constant(x)),
                };
                if constant {
                    let by_parameter =
                        matches!(&f, Factor::Rot(_, Angle::Param(_) | Angle::NegParam(_)));
                    pending.push((factor, by_parameter));
                    continue;
                }
                pose = self.constant_run(&pose, &mut pending);
                pose = self.compose(&pose, &factor);
            }
            pose = self.constant_run(&pose, &mut pending);
            out.push(pose);
        }
        Ok(out)
    }

    /// Composes a run of constant factors (parameter offsets and angles, quarter turns) onto
    /// `pose`. With two or more rotations by parameters (a URDF origin's rpy) the run's product
    /// is formed first — constants, which code generation hoists — and the moving frame is
    /// multiplied by it once; otherwise factor by factor, each sparse.
    fn constant_run(&mut self, pose: &Pose, run: &mut Vec<(Pose, bool)>) -> Pose {
        let mut out = *pose;
        if run.iter().filter(|(_, by_parameter)| *by_parameter).count() >= 2 {
            let mut product = run[0].0;
            for (f, _) in &run[1..] {
                product = self.compose(&product, f);
            }
            out = self.compose(&out, &product);
        } else {
            for (f, _) in run.iter() {
                out = self.compose(&out, f);
            }
        }
        run.clear();
        out
    }

    fn inertia(&mut self, b: &crate::model::Body) -> Result<M3, Error> {
        let d = self.vec3(&b.inertia)?;
        let p = match &b.products {
            Some(p) => self.vec3(p)?,
            None => self.zeros(),
        };
        Ok([[d[0], p[0], p[1]], [p[0], d[1], p[2]], [p[1], p[2], d[2]]])
    }

    /// Contact speeds and accelerations in terms of the generalized ones.
    fn contact(&mut self) -> Result<ContactRates, Error> {
        let mut map = HashMap::new();
        let mut rates = Vec::new();
        for c in &self.model.constraints {
            let r = self.ast(&c.rate)?;
            let a = self.g.dt(r)?;
            map.insert(Var::Rate(c.coord), r);
            map.insert(Var::Accel(c.coord), a);
            rates.push((c.coord, r));
        }
        Ok((map, rates))
    }

    fn kinematics(
        &mut self,
        frames: &[Pose],
        contact: &HashMap<Var, Id>,
    ) -> Result<Vec<Kin>, Error> {
        let model = self.model;
        let mut out = Vec::with_capacity(model.bodies.len());
        for b in &model.bodies {
            let pose = frames[b.frame];
            let p = match &b.com {
                None => pose.o,
                Some(c) => {
                    let c = self.vec3(c)?;
                    let rc = self.mat_vec(&pose.r, &c);
                    self.add3(&pose.o, &rc)
                }
            };
            // Ground axes: gravity's partials simplify best from d/dt of the position.
            let v_free = self.dt3(&p)?;
            let v = self.subst3(&v_free, contact);
            let mut omega = pose.w;
            if let Some(s) = &b.spin {
                let u = self.g.var(Var::Rate(s.coord));
                omega[s.axis] = self.g.add(omega[s.axis], u);
            }
            let omega = self.subst3(&omega, contact);
            let frame = self.subst3(&pose.w, contact);
            // In the body's frame: v = v_o + ω × c, a = a_o + α × c + ω × (ω × c) (the frame's
            // ω and α; the centre is fixed in the frame).
            let (v_body, a_body) = match &b.com {
                None => (pose.v, pose.a),
                Some(c) => {
                    let c = self.vec3(c)?;
                    let wc = self.cross(&pose.w, &c);
                    let v = self.add3(&pose.v, &wc);
                    let alc = self.cross(&pose.al, &c);
                    let wwc = self.cross(&pose.w, &wc);
                    let a = self.add3(&pose.a, &alc);
                    (v, self.add3(&a, &wwc))
                }
            };
            // d/dt of the body's ω components: the frame's α (the rate of its own ω
            // components), plus the rotor's spin acceleration about its axis.
            let mut omega_rate = pose.al;
            if let Some(s) = &b.spin {
                let ud = self.g.var(Var::Accel(s.coord));
                omega_rate[s.axis] = self.g.add(omega_rate[s.axis], ud);
            }
            let omega_rate = self.subst3(&omega_rate, contact);
            // The centre's acceleration in ground axes (for the reactions).
            let a = self.mat_vec(&pose.r, &a_body);
            let force = self.vec3(&b.force)?;
            let force_ground = self.mat_vec(&pose.r, &force);
            out.push(Kin {
                v_body,
                a_body,
                omega_rate,
                mass: self.ast(&b.mass)?,
                inertia: self.inertia(b)?,
                p,
                v,
                a,
                v_free,
                omega,
                frame,
                torque: self.vec3(&b.torque)?,
                force,
                force_ground,
                spin: b.spin.as_ref().map(|s| (s.coord, s.axis)),
            });
        }
        Ok(out)
    }

    /// Newton–Euler projected on the partial velocities. A gyrostat's Euler equation (housing
    /// and symmetric rotor together) is projected on its frame's partial angular velocities,
    /// and the spin row adds the rotor's own axial equation `(I α)_axis`.
    fn newton_euler(&mut self, kin: &[Kin], gravity: &V3) -> Result<Rows, Error> {
        let n = self.model.n();
        let zero_accel = self.no_accel();
        let mut partial_v: Vec<Vec<V3>> = Vec::new();
        let mut partial_w: Vec<Vec<V3>> = Vec::new();
        let mut partial_f: Vec<Vec<V3>> = Vec::new();
        let mut inertial: Vec<(V3, V3, V3)> = Vec::new();
        for k in kin {
            let pv: Vec<V3> = (0..n)
                .map(|j| self.partial3(&k.v_body, Var::Rate(j)))
                .collect::<Result<_, _>>()?;
            let pw: Vec<V3> = (0..n)
                .map(|j| self.partial3(&k.omega, Var::Rate(j)))
                .collect::<Result<_, _>>()?;
            let pf: Vec<V3> = (0..n)
                .map(|j| self.partial3(&k.frame, Var::Rate(j)))
                .collect::<Result<_, _>>()?;
            partial_f.push(pf);
            // The residuals with u̇ = 0: m a₀ and I α₀ + Ω × I ω.
            let a0 = self.subst3(&k.a_body, &zero_accel);
            let ma0 = self.scale3(k.mass, &a0);
            let alpha0 = self.subst3(&k.omega_rate, &zero_accel);
            let i_alpha = self.mat_vec(&k.inertia, &alpha0);
            let i_omega = self.mat_vec(&k.inertia, &k.omega);
            let gyro = self.cross(&k.frame, &i_omega);
            let euler = self.add3(&i_alpha, &gyro);
            partial_v.push(pv);
            partial_w.push(pw);
            inertial.push((ma0, euler, i_alpha));
        }
        let mut rows = Rows {
            mass: vec![Vec::with_capacity(n); n],
            coriolis: Vec::with_capacity(n),
            gravity: Vec::with_capacity(n),
            forces: Vec::with_capacity(n),
        };
        let mut mv: Vec<Vec<V3>> = Vec::new();
        let mut iw: Vec<Vec<V3>> = Vec::new();
        for (b, k) in kin.iter().enumerate() {
            mv.push(
                (0..n)
                    .map(|j| self.scale3(k.mass, &partial_v[b][j]))
                    .collect(),
            );
            iw.push(
                (0..n)
                    .map(|j| self.mat_vec(&k.inertia, &partial_w[b][j]))
                    .collect(),
            );
        }
        for i in 0..n {
            // Symmetric: the lower triangle repeats the upper.
            for j in 0..n {
                if j < i {
                    let m = rows.mass[j][i];
                    rows.mass[i].push(m);
                    continue;
                }
                let mut s = self.g.zero();
                for b in 0..kin.len() {
                    let t = self.g.dot(&mv[b][i], &partial_v[b][j]);
                    let r = self.g.dot(&partial_w[b][i], &iw[b][j]);
                    s = self.g.add(s, t);
                    s = self.g.add(s, r);
                }
                rows.mass[i].push(s);
            }
            let (mut c, mut gr, mut q) = (self.g.zero(), self.g.zero(), self.g.zero());
            for (b, k) in kin.iter().enumerate() {
                let t = self.g.dot(&partial_v[b][i], &inertial[b].0);
                let r = self.g.dot(&partial_f[b][i], &inertial[b].1);
                c = self.g.add(c, t);
                c = self.g.add(c, r);
                if let Some((coord, axis)) = k.spin {
                    if coord == i {
                        c = self.g.add(c, inertial[b].2[axis]);
                    }
                }
                // Gravity in ground axes, where it has one component.
                let pv = self.partial3(&k.v, Var::Rate(i))?;
                let mg = self.scale3(k.mass, gravity);
                let w = self.g.dot(&pv, &mg);
                gr = self.g.sub(gr, w);
                let f = self.g.dot(&partial_w[b][i], &k.torque);
                q = self.g.add(q, f);
                // The applied force on the centre: its virtual power along this speed.
                let pvb = self.partial3(&k.v_body, Var::Rate(i))?;
                let f = self.g.dot(&pvb, &k.force);
                q = self.g.add(q, f);
            }
            rows.coriolis.push(c);
            rows.gravity.push(gr);
            // A joint's spring and damper: its torque (force) pair's virtual power.
            let spring = self.ast(&self.model.joint_force(i))?;
            rows.forces.push(self.g.add(q, spring));
        }
        Ok(rows)
    }

    /// Lagrange's equations with the multipliers of the rolling constraints eliminated.
    fn lagrange(
        &mut self,
        kin: &[Kin],
        gravity: &V3,
        contact: &HashMap<Var, Id>,
        rates: &[(usize, Id)],
    ) -> Result<(Rows, Id), Error> {
        let model = self.model;
        let n = model.n();
        let half = self.g.num(Rational { num: 1, den: 2 });
        let (mut t, mut v) = (self.g.zero(), self.g.zero());
        for k in kin {
            let vv = self.g.dot(&k.v_free, &k.v_free);
            let trans = self.g.mul(k.mass, vv);
            let iw = self.mat_vec(&k.inertia, &k.omega);
            let rot = self.g.dot(&k.omega, &iw);
            let e = self.g.add(trans, rot);
            let e = self.g.mul(half, e);
            t = self.g.add(t, e);
            let gp = self.g.dot(gravity, &k.p);
            let pe = self.g.mul(k.mass, gp);
            v = self.g.sub(v, pe);
        }
        // E_i for every coordinate, contact ones included (their speeds still free).
        let mut e_t = Vec::with_capacity(model.coords.len());
        let mut e_v = Vec::with_capacity(model.coords.len());
        let mut momenta = Vec::with_capacity(model.coords.len());
        for i in 0..model.coords.len() {
            let p = self.g.partial(t, Var::Rate(i))?;
            momenta.push(p);
            let dp = self.g.dt(p)?;
            let dq = self.g.partial(t, Var::Coord(i))?;
            e_t.push(self.g.sub(dp, dq));
            e_v.push(self.g.partial(v, Var::Coord(i))?);
        }
        let zero_accel = self.no_accel();
        let mut rows = Rows {
            mass: Vec::with_capacity(n),
            coriolis: Vec::with_capacity(n),
            gravity: Vec::with_capacity(n),
            forces: Vec::with_capacity(n),
        };
        // The applied torques' and forces' virtual power along each speed, τ·∂ω/∂u_j +
        // F·∂v/∂u_j (exact also for loads that depend on the speeds).
        let mut applied = Vec::with_capacity(n);
        for j in 0..n {
            let mut q = self.g.zero();
            for k in kin {
                let dw = self.partial3(&k.omega, Var::Rate(j))?;
                let p = self.g.dot(&k.torque, &dw);
                q = self.g.add(q, p);
                let dv = self.partial3(&k.v_body, Var::Rate(j))?;
                let p = self.g.dot(&k.force, &dv);
                q = self.g.add(q, p);
            }
            applied.push(q);
        }
        for j in 0..n {
            let (mut rt, mut rv) = (e_t[j], e_v[j]);
            for &(k, rate) in rates {
                let b = self.g.partial(rate, Var::Rate(j))?;
                let x = self.g.mul(b, e_t[k]);
                rt = self.g.add(rt, x);
                let y = self.g.mul(b, e_v[k]);
                rv = self.g.add(rv, y);
            }
            let rt = self.g.substitute(&[rt], contact)[0];
            let m: Vec<Id> = if rates.is_empty() {
                // No contact speeds: M_jk = ∂²T/∂u_j∂u_k, the momentum's rate coefficient —
                // a derivative of the momentum, not of its larger time derivative, and once
                // per pair (M is symmetric).
                (0..n)
                    .map(|k| match k < j {
                        true => Ok(rows.mass[k][j]),
                        false => self.g.partial(momenta[j], Var::Rate(k)),
                    })
                    .collect::<Result<_, _>>()?
            } else {
                (0..n)
                    .map(|i| self.g.partial(rt, Var::Accel(i)))
                    .collect::<Result<_, _>>()?
            };
            rows.mass.push(m);
            rows.coriolis.push(self.g.substitute(&[rt], &zero_accel)[0]);
            rows.gravity.push(rv);
            let q = match &model.forces {
                Some(f) => self.ast(&f.value[j])?,
                None => applied[j],
            };
            let spring = self.ast(&model.joint_force(j))?;
            rows.forces.push(self.g.add(q, spring));
        }
        // The springs' potential is in the energy (their forces are in the rows).
        let tv = self.g.add(t, v);
        let springs = self.ast(&model.joint_energy())?;
        let tv = self.g.add(tv, springs);
        let energy = self.g.substitute(&[tv], contact)[0];
        Ok((rows, energy))
    }

    /// The wheels' contact forces in their multipliers: the rows of `A` are, per wheel, the
    /// contact point's velocity in the wheel's axes (three) or, for a wheel its frames keep on
    /// the ground, in ground X and Y (two), so `Aᵀ λ` is the virtual power of the force with
    /// those components at the contact point (in the order of the rows).
    fn wheel_forces(&mut self, contacts: &[Contact], frames: &[Pose]) -> Vec<WheelForce> {
        let model = self.model;
        let mut out = Vec::new();
        let mut next = 0;
        for (w, c) in model.wheels.iter().zip(contacts) {
            let grounded = crate::constrained::identically_zero(&self.g, model, c.height);
            let lambda: V3 = std::array::from_fn(|k| match (grounded, k) {
                (true, 2) => self.g.zero(),
                _ => self.g.var(Var::Multiplier(next + k)),
            });
            next += if grounded { 2 } else { 3 };
            let force = match grounded {
                true => lambda,
                false => self.mat_vec(&c.rotation, &lambda),
            };
            let centre = frames[model.bodies[w.body].frame].o;
            let point = self.add3(&centre, &c.arm);
            out.push(WheelForce {
                body: w.body,
                point,
                force,
            });
        }
        out
    }

    /// Per joint, Newton's equation of the subtree it carries: the force on the child (the
    /// wheels' contact forces in it included).
    fn reactions(
        &mut self,
        kin: &[Kin],
        frames: &[Pose],
        gravity: &V3,
        wheels: &[WheelForce],
    ) -> Vec<[Id; 3]> {
        let model = self.model;
        let mut out = Vec::with_capacity(model.joints.len());
        for joint in &model.joints {
            let inside = subtree(model, joint.child);
            let mut f = self.zeros();
            for (_, k) in kin.iter().enumerate().filter(|(b, _)| inside[*b]) {
                let carried = self.carried_force(k, gravity);
                f = self.add3(&f, &carried);
            }
            for w in wheels.iter().filter(|w| inside[w.body]) {
                let nf = std::array::from_fn(|i| self.g.neg(w.force[i]));
                f = self.add3(&f, &nf);
            }
            let local = self.mat_t_vec(&frames[joint.at].r, &f);
            out.push(local);
        }
        out
    }

    /// What a joint must carry for one body of its subtree by Newton's equation: `m (a − g)`
    /// less the applied force (ground axes).
    fn carried_force(&mut self, k: &Kin, gravity: &V3) -> V3 {
        let mf = self.weight_and_inertia(k, gravity);
        let nf = std::array::from_fn(|i| self.g.neg(k.force_ground[i]));
        self.add3(&mf, &nf)
    }

    /// `m (a − g)` of one body (ground axes): Newton's equation without the applied force.
    fn weight_and_inertia(&mut self, k: &Kin, gravity: &V3) -> V3 {
        let ng = std::array::from_fn(|i| self.g.neg(gravity[i]));
        let acc = self.add3(&k.a, &ng);
        self.scale3(k.mass, &acc)
    }

    /// `I ω̇ + Ω × I ω` of one body (its axes; Ω its frame's angular velocity, which a rotor's
    /// spin leaves out): the rate of its angular momentum about its centre.
    fn angular_momentum_rate(&mut self, k: &Kin) -> V3 {
        let i_rate = self.mat_vec(&k.inertia, &k.omega_rate);
        let i_omega = self.mat_vec(&k.inertia, &k.omega);
        let gyro = self.cross(&k.frame, &i_omega);
        self.add3(&i_rate, &gyro)
    }

    /// Per joint, the moment its parent exerts on the subtree it carries, about the joint's
    /// point, along each axis of its frame `at` about which the child cannot turn relative to
    /// the parent (the relative angular velocity's component is identically zero): Euler's
    /// equation of the subtree, `Σ [R (I ω̇ + ω × I ω) + (p − o) × m (a − g) − R τ − (p − o) × F]`.
    /// Named `<joint>_MX`, `_MY`, `_MZ`; a free axis has no reaction moment (its component is
    /// zero by the equations of motion, not identically).
    fn reaction_moments(
        &mut self,
        kin: &[Kin],
        frames: &[Pose],
        gravity: &V3,
        wheels: &[WheelForce],
    ) -> Result<Vec<(String, Id)>, Error> {
        let model = self.model;
        let mut out = Vec::new();
        // The contact coordinates place the whole mechanism on the ground: the arms from a
        // joint's point to the centres do not depend on them (checked), the generated
        // functions do not take them.
        let zero = self.g.zero();
        let placed: HashMap<Var, Id> = (model.n()..model.coords.len())
            .map(|i| (Var::Coord(i), zero))
            .collect();
        for joint in &model.joints {
            let at = frames[joint.at];
            // The child's angular velocity relative to the parent, in the axes of `at`: the
            // child's own (a rotor's spin included), the parent's frame's (a child hangs from
            // the frames, not from a spinning rotor).
            let child = &model.bodies[joint.child];
            let wc = self.mat_vec(&frames[child.frame].r, &kin[joint.child].omega);
            let rel = match joint.parent {
                None => wc,
                Some(p) => {
                    let wp = self.mat_vec(&frames[model.bodies[p].frame].r, &kin[p].frame);
                    std::array::from_fn(|i| self.g.sub(wc[i], wp[i]))
                }
            };
            let rel = self.mat_t_vec(&at.r, &rel);
            let blocked: Vec<usize> = (0..3)
                .filter(|&k| {
                    self.g.is_zero(rel[k])
                        || identity::agree(&self.g, &[((), rel[k], zero)], POINTS).is_ok()
                })
                .collect();
            if blocked.is_empty() {
                continue;
            }
            let inside = subtree(model, joint.child);
            let mut m = self.zeros();
            for (b, k) in kin.iter().enumerate().filter(|(b, _)| inside[*b]) {
                let r = frames[model.bodies[b].frame].r;
                // The rate of angular momentum about the centre, less the applied torque.
                let euler = self.angular_momentum_rate(k);
                let nt = std::array::from_fn(|i| self.g.neg(k.torque[i]));
                let net = self.add3(&euler, &nt);
                let net = self.mat_vec(&r, &net);
                m = self.add3(&m, &net);
                // The moment about the joint's point of what Newton's equation leaves.
                let f = self.carried_force(k, gravity);
                let no = std::array::from_fn(|i| self.g.neg(at.o[i]));
                let arm = self.add3(&k.p, &no);
                let local_arm = self.subst3(&arm, &placed);
                if !placed.is_empty() {
                    let pairs: Vec<_> = (0..3).map(|i| ((), arm[i], local_arm[i])).collect();
                    if identity::agree(&self.g, &pairs, POINTS).is_err() {
                        return Err(Error::Derivation(format!(
                            "{}: joint '{}': the arm from its point to body '{}' depends on \
                             the contact coordinates, which should only place the mechanism on \
                             the ground",
                            model.file.display(),
                            joint.name,
                            model.bodies[b].name
                        )));
                    }
                }
                let mo = self.cross(&local_arm, &f);
                m = self.add3(&m, &mo);
            }
            // Less the moments of the wheels' contact forces in the subtree.
            for w in wheels.iter().filter(|w| inside[w.body]) {
                let no = std::array::from_fn(|i| self.g.neg(at.o[i]));
                let arm = self.add3(&w.point, &no);
                let arm = self.subst3(&arm, &placed);
                let mo = self.cross(&arm, &w.force);
                let nmo = std::array::from_fn(|i| self.g.neg(mo[i]));
                m = self.add3(&m, &nmo);
            }
            let local = self.mat_t_vec(&at.r, &m);
            for k in blocked {
                out.push((format!("{}_M{}", joint.name, ["X", "Y", "Z"][k]), local[k]));
            }
        }
        Ok(out)
    }
}

/// The bodies a joint's child carries (itself included), through the joints below it.
fn subtree(model: &Model, child: usize) -> Vec<bool> {
    let mut inside = vec![false; model.bodies.len()];
    inside[child] = true;
    // Joints list parents before children or not: repeat until nothing changes.
    loop {
        let mut changed = false;
        for j in &model.joints {
            if let Some(p) = j.parent {
                if inside[p] && !inside[j.child] {
                    inside[j.child] = true;
                    changed = true;
                }
            }
        }
        if !changed {
            return inside;
        }
    }
}

/// The label of one compared entry.
fn entry(model: &Model, part: &str, i: usize, j: Option<usize>) -> String {
    match j {
        Some(j) => format!("{part}[{},{}]", model.coords[i], model.coords[j]),
        None => format!("{part}[{}]", model.coords[i]),
    }
}

/// Checks Newton–Euler against Lagrange entry by entry (upper triangle of `M`).
pub fn agreement(model: &Model, graph: &Graph, ne: &Rows, l: &Rows) -> Result<Agreement, Error> {
    let n = model.n();
    let mut pairs = Vec::new();
    for i in 0..n {
        for j in i..n {
            pairs.push((entry(model, "M", i, Some(j)), ne.mass[i][j], l.mass[i][j]));
        }
    }
    for i in 0..n {
        pairs.push((entry(model, "C", i, None), ne.coriolis[i], l.coriolis[i]));
        pairs.push((entry(model, "G", i, None), ne.gravity[i], l.gravity[i]));
        pairs.push((entry(model, "Q", i, None), ne.forces[i], l.forces[i]));
    }
    identity::agree(graph, &pairs, POINTS).map_err(|label| {
        Error::Mismatch(format!(
            "{}: Newton-Euler and Lagrange disagree: {label} differs (exact modular evaluation \
             at a random point)",
            model.file.display()
        ))
    })
}

/// Declared angular velocities must equal the derived ones (as in the expanded derivation).
fn check_declared(model: &Model, b: &mut Builder<'_>, kin: &[Kin]) -> Result<(), Error> {
    for (body, k) in model.bodies.iter().zip(kin) {
        for (key, declared, want) in [
            ("frame_angular_velocity", &body.frame_omega, k.frame),
            ("angular_velocity", &body.omega, k.omega),
        ] {
            let Some(d) = declared else { continue };
            let got = b.vec3(&d.value)?;
            for axis in 0..3 {
                let pair = [((), got[axis], want[axis])];
                if identity::agree(&b.g, &pair, POINTS).is_err() {
                    let message = format!(
                        "body '{}': {key}[{axis}] does not match the kinematics",
                        body.name
                    );
                    return Err(match d.at.get(axis) {
                        Some(p) => Error::Model {
                            file: model.file.clone(),
                            line: p.line,
                            column: p.column,
                            message,
                        },
                        None => Error::Mismatch(message),
                    });
                }
            }
        }
    }
    Ok(())
}

/// Derives a model in structured form, by both methods, and checks that they agree.
pub fn derive(model: &Model) -> Result<Structured, Error> {
    let mut b = Builder {
        model,
        g: Graph::default(),
    };
    let gravity = b.vec3(&model.gravity)?;
    let (contact, rates) = b.contact()?;
    let frames = b.frames(&contact)?;
    let kin = b.kinematics(&frames, &contact)?;
    b.g.check_size("kinematics")?;
    check_declared(model, &mut b, &kin)?;
    let ne = b.newton_euler(&kin, &gravity)?;
    b.g.check_size("Newton-Euler")?;
    let (lagrange, energy) = b.lagrange(&kin, &gravity, &contact, &rates)?;
    b.g.check_size("Lagrange")?;
    if let Some(f) = &model.forces {
        for j in 0..model.n() {
            if identity::agree(&b.g, &[((), lagrange.forces[j], ne.forces[j])], POINTS).is_err() {
                let message = format!(
                    "generalized force for '{}' does not match the applied torques' and forces' virtual power",
                    model.coords[j]
                );
                return Err(match f.at.get(j) {
                    Some(p) => Error::Model {
                        file: model.file.clone(),
                        line: p.line,
                        column: p.column,
                        message,
                    },
                    None => Error::Mismatch(message),
                });
            }
        }
    }
    // A joint's subtree also feels the contact forces of its wheels: the multipliers `λ`.
    let contacts = b.contacts(&kin, &frames)?;
    let wheels = b.wheel_forces(&contacts, &frames);
    let reactions = b.reactions(&kin, &frames, &gravity, &wheels);
    let moments = b.reaction_moments(&kin, &frames, &gravity, &wheels)?;
    let (inverse_dynamics, forward) = match b.joint_motion(&frames)? {
        Some(motion) => {
            let inverse = b.subtree_inverse_dynamics(&kin, &frames, &gravity, &ne, &motion)?;
            let forward =
                b.articulated_body(&kin, &frames, &gravity, &ne, &motion, inverse.as_deref())?;
            (inverse, forward)
        }
        None => (None, None),
    };
    let (forward_dynamics, forward_agreement) = forward.unzip();
    b.g.check_size("reactions and contacts")?;
    let agreement = agreement(model, &b.g, &ne, &lagrange)?;
    Ok(Structured {
        model: model.clone(),
        graph: b.g,
        newton_euler: ne,
        lagrange,
        energy,
        contact_rates: rates.into_iter().map(|(_, r)| r).collect(),
        reactions,
        moments,
        agreement,
        contacts,
        manifold: None,
        inverse_dynamics,
        forward_dynamics,
        forward_agreement,
    })
}

impl Builder<'_> {
    /// Each `[[wheels]]` entry's contact: height, velocity of the material point, its bias.
    fn contacts(&mut self, kin: &[Kin], frames: &[Pose]) -> Result<Vec<Contact>, Error> {
        let model = self.model;
        let mut out = Vec::new();
        for w in &model.wheels {
            let body = &model.bodies[w.body];
            let pose = frames[body.frame];
            let k = &kin[w.body];
            let r = self.ast(&w.radius)?;
            let e: V3 = std::array::from_fn(|i| pose.r[i][w.axle]);
            let ez2 = self.g.mul(e[2], e[2]);
            let one = self.g.one();
            let rad = self.g.sub(one, ez2);
            let s = self.g.sqrt(rad);
            let inv_s = self.g.inv(s)?;
            let rs = self.g.mul(r, s);
            let height = self.g.sub(pose.o[2], rs);
            // d = (e_z e − k) / s, the unit vector from the centre to the contact. The material
            // point v_c + ω × (r d), in the wheel's own axes, where the centre's
            // velocity and ω already are: d there is (e_z e − k_w) / s with e the axle and
            // k_w = Rᵀ k the vertical (few operations, and cheap to differentiate).
            let k_w: V3 = std::array::from_fn(|i| pose.r[2][i]);
            let mut d_w: V3 = std::array::from_fn(|i| self.g.neg(k_w[i]));
            d_w[w.axle] = self.g.add(d_w[w.axle], e[2]);
            let rd_w = self.scale3(r, &d_w);
            let rd_w = self.scale3(inv_s, &rd_w);
            let w_rd = self.cross(&k.omega, &rd_w);
            let velocity = self.add3(&pose.v, &w_rd);
            // b = d/dt of those components at u̇ = 0, by the same recursion instead of
            // differentiating them: v̇_o = a_o − ω_f × v_o, k̇_w = −ω_f × k_w, so
            // ė_z = k̇_w[axle], ṡ = −e_z ė_z / s, ḋ = (ė_z e − k̇_w)/s − d ṡ/s.
            let no_accel = self.no_accel();
            let a_o = self.subst3(&pose.a, &no_accel);
            let w_rate = self.subst3(&k.omega_rate, &no_accel);
            let wv = self.cross(&pose.w, &pose.v);
            let nwv = std::array::from_fn(|i| self.g.neg(wv[i]));
            let vo_rate = self.add3(&a_o, &nwv);
            let wk = self.cross(&pose.w, &k_w);
            let k_rate: V3 = std::array::from_fn(|i| self.g.neg(wk[i]));
            let ez_rate = k_rate[w.axle];
            let ez_ezr = self.g.mul(e[2], ez_rate);
            let p = self.g.mul(ez_ezr, inv_s);
            let s_rate = self.g.neg(p);
            let mut n_rate = k_rate.map(|x| self.g.neg(x));
            n_rate[w.axle] = self.g.add(n_rate[w.axle], ez_rate);
            let d_w_unit = self.scale3(inv_s, &d_w);
            let t1 = self.scale3(inv_s, &n_rate);
            let f = self.g.mul(s_rate, inv_s);
            let t2 = self.scale3(f, &d_w_unit);
            let nt2: V3 = std::array::from_fn(|i| self.g.neg(t2[i]));
            let d_rate = self.add3(&t1, &nt2);
            let rd_rate = self.scale3(r, &d_rate);
            let b1 = self.cross(&w_rate, &rd_w);
            let b2 = self.cross(&k.omega, &rd_rate);
            let bias = self.add3(&vo_rate, &b1);
            let bias = self.add3(&bias, &b2);
            let arm = self.mat_vec(&pose.r, &rd_w);
            out.push(Contact {
                height,
                velocity,
                bias,
                rotation: pose.r,
                frame_rate: pose.w,
                arm,
            });
        }
        Ok(out)
    }
}

/// Renders graph nodes as a straight-line program: nodes used more than once become
/// temporaries `t1, t2, …` (in dependency order), the rest is written inline.
pub fn program(graph: &Graph, names: &crate::ir::Names, outputs: &[(String, Id)]) -> String {
    let sp = crate::graph::Spelling {
        num: &|r| (r.to_string(), if r.den == 1 && r.num >= 0 { 2 } else { 1 }),
        var: &|v| names.var(v),
        times: "*",
        group: &|s| format!("({s})"),
        inv: &|(s, p)| {
            (
                format!("1/{}", if *p < 2 { format!("({s})") } else { s.clone() }),
                1,
            )
        },
        sqrt: &|s| format!("sqrt({s})"),
        temp: &|k| format!("t{k}"),
        line: &|lhs, rhs| format!("{lhs} = {rhs}\n"),
    };
    graph.listing(outputs, &sp)
}

/// The named entries of a set of rows, as [`program`] takes them.
fn named_rows(model: &Model, rows: &Rows) -> Vec<(String, Id)> {
    let n = model.n();
    let mut out = Vec::new();
    for i in 0..n {
        for j in i..n {
            out.push((entry(model, "M", i, Some(j)), rows.mass[i][j]));
        }
    }
    for (part, list) in [
        ("C", &rows.coriolis),
        ("G", &rows.gravity),
        ("Q", &rows.forces),
    ] {
        for (i, id) in list.iter().enumerate() {
            out.push((entry(model, part, i, None), *id));
        }
    }
    out
}

/// The text files of a structured derivation, as `crate::outputs` gives the expanded ones:
/// each method's equations as a straight-line program, then the energy and contact rates
/// (Lagrange) or the reaction forces (Newton–Euler).
pub fn outputs(s: &Structured) -> Vec<(&'static str, String)> {
    let model = &s.model;
    let names = model.names();
    let header = |method: &str| {
        format!(
            "# method: {method}, structured (shared subexpressions t1, t2, ...; not expanded)\n\
             # Newton-Euler = Lagrange: {}\n{}",
            s.agreement.describe(),
            match &s.manifold {
                Some(m) => format!("# with the wheels' constraints: {}\n", m.describe()),
                None => String::new(),
            }
        )
    };
    let mut l = named_rows(model, &s.lagrange);
    l.push(("T+V".into(), s.energy));
    for (c, r) in model.constraints.iter().zip(&s.contact_rates) {
        l.push((format!("{}_dot", model.coords[c.coord]), *r));
    }
    let mut ne = named_rows(model, &s.newton_euler);
    for (j, f) in model.joints.iter().zip(&s.reactions) {
        for (name, id) in j.forces.iter().zip(f) {
            ne.push((name.clone(), *id));
        }
    }
    vec![
        (
            "lagrange",
            format!("{}{}", header("lagrange"), program(&s.graph, &names, &l)),
        ),
        (
            "newton_euler",
            format!(
                "{}{}",
                header("newton_euler"),
                program(&s.graph, &names, &ne)
            ),
        ),
    ]
}

/// The joints' reaction moments of a model (see `Builder::reaction_moments`), built into
/// `graph`: how the expanded form's IR gets them from the same kinematics. The expanded form
/// has no rolling wheels (a model with them is derived in structured form): none for one.
pub fn reaction_moments(model: &Model, graph: &mut Graph) -> Result<Vec<(String, Id)>, Error> {
    if !model.wheels.is_empty() {
        return Ok(Vec::new());
    }
    let mut b = Builder {
        model,
        g: std::mem::take(graph),
    };
    let result = (|| {
        let gravity = b.vec3(&model.gravity)?;
        let (contact, _) = b.contact()?;
        let frames = b.frames(&contact)?;
        let kin = b.kinematics(&frames, &contact)?;
        b.reaction_moments(&kin, &frames, &gravity, &[])
    })();
    *graph = b.g;
    result
}
