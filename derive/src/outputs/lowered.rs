//! One IR for code generation, whichever form derived the model: an expression graph with
//! named roots — `M`, `C`, `G`, `Q`, the energy, the contact rates, the joint reactions and,
//! with rolling wheels, `h`, `∂h/∂q_D`, `A` and `b`. The structured form's graph is taken as
//! it is; the expanded form's polynomials are built into a graph in Horner form (what the
//! generated code evaluates) and kept beside their nodes, so that rows derived from them
//! (`Q − C − G`, Jacobians, `∂M/∂q u̇`) are formed on the canonical polynomials, exactly as
//! compact as before. Code generation reads only this: it never asks which form it was.

use std::collections::HashMap;

use crate::constrained::ConstraintRows;
use crate::error::Error;
use crate::graph::{Graph, Id};
use crate::ir::{Poly, Rational, Var};
use crate::structured::{PairTerms, Rows, Structured};
use crate::{Derivation, Derived, Model};

/// A derivation as code generation reads it (see the module doc).
pub struct Lowered {
    pub graph: Graph,
    /// `M u̇ + C + G = Q`, the form the generated code is built from.
    pub rows: Rows,
    /// `T + V`.
    pub energy: Id,
    /// `ẋ, ẏ` of the contact point (none for a fixed base).
    pub contact_rates: Vec<Id>,
    /// Per joint, the force on its child, components in the joint's frame, in q, u, u̇ (and,
    /// with rolling wheels, their contact forces `λ`).
    pub reactions: Vec<[Id; 3]>,
    /// The joints' reaction moments about the blocked axes of their frames, named
    /// `<joint>_M<axis>`, in q, u, u̇, τ (and `λ`).
    pub moments: Vec<(String, Id)>,
    /// With rolling wheels: the constraint functions.
    pub constraints: Option<ConstraintRows>,
    /// `M u̇ + C + G` of these rows by the recursive Newton–Euler algorithm, where the model
    /// is a tree of joints (`Structured::inverse_dynamics`).
    pub inverse_dynamics: Option<Vec<Id>>,
    /// `(∂τ/∂q, ∂τ/∂u)` of [`Lowered::inverse_dynamics`] (row-major), by the analytical
    /// derivatives of the recursion (`structured::rnea_derivatives`), where the model has them.
    pub inverse_dynamics_derivatives: Option<(Vec<Id>, Vec<Id>)>,
    /// `M` (row-major) from the composite inertias those derivatives take, a dot product per
    /// pair of coordinates (the composite rigid body algorithm in world axes); present with
    /// them, checked against the recursion's `∂/∂u̇` at random states.
    pub composite_mass: Option<Vec<Id>>,
    /// The same derivatives as pair terms for loops ([`PairTerms`]), present with them, and
    /// what is added to the pairs' sums: `−∂/∂q` and `−∂/∂u` of the state forces moved to C
    /// and G (row-major `n × n`, zero without joint dampers).
    pub pair_terms: Option<(PairTerms, Vec<Id>, Vec<Id>)>,
    /// `u̇` by the articulated-body algorithm, where the model is a tree of one-speed joints
    /// (`Structured::forward_dynamics`; it solves `M u̇ = Q − C − G`, which the split of the
    /// state forces leaves unchanged).
    pub forward_dynamics: Option<Vec<Id>>,
    /// `M u` by the link-frame recursion (`Structured::momentum`).
    pub momentum: Option<Vec<Id>>,
    /// The output frames' placements and Jacobians, the centre of mass and the centroidal
    /// map (`None` for a model with contact coordinates).
    pub task_space: Option<crate::structured::TaskSpace>,
    /// The canonical polynomial of each node built from the expanded form.
    polys: HashMap<Id, Poly>,
    /// Per free joint, its first local coordinate (`Model::free`): derivatives along it are
    /// taken in the tangent space ([`Lowered::partial_q`]).
    free: Vec<usize>,
}

/// A derivation that can be lowered: either form, or [`Derived`] holding one.
pub trait Lower {
    fn model(&self) -> &Model;
    fn lower(&self) -> Result<Lowered, Error>;
}

impl Lower for Derivation {
    fn model(&self) -> &Model {
        &self.model
    }

    fn lower(&self) -> Result<Lowered, Error> {
        Lowered::from_expanded(self)
    }
}

impl Lower for Structured {
    fn model(&self) -> &Model {
        &self.model
    }

    fn lower(&self) -> Result<Lowered, Error> {
        Lowered::from_structured(self)
    }
}

impl Lower for Derived {
    fn model(&self) -> &Model {
        Derived::model(self)
    }

    fn lower(&self) -> Result<Lowered, Error> {
        match self {
            Derived::Expanded(d) => d.lower(),
            Derived::Structured(s) => s.lower(),
        }
    }
}

/// The structured rows keep every applied load in `Q`; code generation wants `Q(q, τ)` of the
/// inputs only, as the expanded form splits it: the part of `Q` without inputs moves to `C`
/// (what depends on the speeds, a damper) and `G` (the rest, a spring), and `Q` becomes
/// `Σ_k τ_k ∂Q/∂τ_k` (loads are linear in the inputs; checked exactly, else `Q` is left
/// whole). `Q − C − G` is unchanged. Also returned: per row the part of `Q` moved (`None`
/// where nothing moved), which `M u̇ + C + G` now holds with a minus sign.
fn split_state_forces(
    graph: &mut Graph,
    rows: &Rows,
    model: &Model,
) -> Result<(Rows, Vec<Option<Id>>), Error> {
    let mut out = rows.clone();
    let mut moved = vec![None; rows.forces.len()];
    let zero = graph.zero();
    let no_inputs: HashMap<Var, Id> = (0..model.inputs.len())
        .map(|i| (Var::Input(i), zero))
        .collect();
    let at_rest: HashMap<Var, Id> = (0..model.coords.len())
        .map(|i| (Var::Rate(i), zero))
        .collect();
    for i in 0..rows.forces.len() {
        let state = graph.substitute(&[rows.forces[i]], &no_inputs)[0];
        if graph.is_zero(state) {
            continue;
        }
        let mut inputs = zero;
        for k in 0..model.inputs.len() {
            let d = graph.partial(rows.forces[i], Var::Input(k))?;
            let tau = graph.var(Var::Input(k));
            let term = graph.mul(tau, d);
            inputs = graph.add(inputs, term);
        }
        let whole = graph.add(state, inputs);
        let pair = [((), whole, rows.forces[i])];
        if crate::identity::agree(graph, &pair, crate::structured::POINTS).is_err() {
            continue;
        }
        let position = graph.substitute(&[state], &at_rest)[0];
        let speed = graph.sub(state, position);
        out.forces[i] = inputs;
        out.coriolis[i] = graph.sub(rows.coriolis[i], speed);
        out.gravity[i] = graph.sub(rows.gravity[i], position);
        moved[i] = Some(state);
    }
    Ok((out, moved))
}

fn overflow() -> Error {
    Error::Derivation("coefficient overflow".into())
}

impl Lowered {
    fn from_structured(s: &Structured) -> Result<Lowered, Error> {
        let mut graph = s.graph.clone();
        let constraints = if !s.model.constrained() {
            None
        } else {
            Some(ConstraintRows::new(s, &mut graph)?)
        };
        let (rows, moved) = split_state_forces(&mut graph, &s.newton_euler, &s.model)?;
        // The applied loads' state part moved from Q to C and G: the same on the recursion,
        // `M u̇ + C + G` less that part. (Not as `C_now − C_was`, which the graph does not
        // cancel: a joint damper would pull the whole Coriolis row into the recursion.)
        let inverse_dynamics = s.inverse_dynamics.as_ref().map(|tau| {
            tau.iter()
                .zip(&moved)
                .map(|(&t, part)| match part {
                    Some(state) => graph.sub(t, *state),
                    None => t,
                })
                .collect()
        });
        // Built last, so that the nodes of everything before keep their ids.
        let task_space = crate::structured::task_space(&s.model, &mut graph)?;
        // The recursion's derivatives, less those of the state forces moved to C and G.
        let inverse_dynamics_derivatives = match &s.inverse_dynamics {
            Some(raw) => crate::structured::rnea_derivatives(&s.model, &mut graph, raw)?,
            None => None,
        };
        let composite_mass = inverse_dynamics_derivatives
            .as_ref()
            .map(|d: &crate::structured::Derivatives| d.mass.clone());
        let mut pair_terms = None;
        let inverse_dynamics_derivatives = match inverse_dynamics_derivatives {
            Some(d) => {
                let (mut dq, mut du) = (d.dq, d.du);
                let n = s.model.n();
                let zero = graph.zero();
                let (mut extra_q, mut extra_u) = (vec![zero; n * n], vec![zero; n * n]);
                for (i, part) in moved.iter().enumerate() {
                    let Some(state) = *part else { continue };
                    for l in 0..n {
                        let d = graph.partial(state, Var::Coord(l))?;
                        dq[i * n + l] = graph.sub(dq[i * n + l], d);
                        extra_q[i * n + l] = graph.neg(d);
                        let d = graph.partial(state, Var::Rate(l))?;
                        du[i * n + l] = graph.sub(du[i * n + l], d);
                        extra_u[i * n + l] = graph.neg(d);
                    }
                }
                pair_terms = Some((d.pairs, extra_q, extra_u));
                Some((dq, du))
            }
            None => None,
        };
        Ok(Lowered {
            task_space,
            momentum: s.momentum.clone(),
            graph,
            rows,
            energy: s.energy,
            contact_rates: s.contact_rates.clone(),
            reactions: s.reactions.clone(),
            moments: s.moments.clone(),
            constraints,
            inverse_dynamics,
            inverse_dynamics_derivatives,
            composite_mass,
            pair_terms,
            forward_dynamics: s.forward_dynamics.clone(),
            polys: HashMap::new(),
            free: s.model.free.iter().map(|f| f.coord).collect(),
        })
    }

    fn from_expanded(d: &Derivation) -> Result<Lowered, Error> {
        let mut l = Lowered {
            graph: Graph::default(),
            rows: Rows {
                mass: Vec::new(),
                coriolis: Vec::new(),
                gravity: Vec::new(),
                forces: Vec::new(),
            },
            energy: 0,
            contact_rates: Vec::new(),
            reactions: Vec::new(),
            moments: Vec::new(),
            constraints: None,
            inverse_dynamics: None,
            inverse_dynamics_derivatives: None,
            composite_mass: None,
            pair_terms: None,
            forward_dynamics: None,
            momentum: None,
            task_space: None,
            polys: HashMap::new(),
            free: Vec::new(),
        };
        let eq = &d.lagrange;
        l.rows.mass = eq
            .mass
            .iter()
            .map(|row| row.iter().map(|p| l.node(p)).collect())
            .collect::<Result<_, _>>()?;
        l.rows.coriolis = eq
            .coriolis
            .iter()
            .map(|p| l.node(p))
            .collect::<Result<_, _>>()?;
        l.rows.gravity = eq
            .gravity
            .iter()
            .map(|p| l.node(p))
            .collect::<Result<_, _>>()?;
        l.rows.forces = eq
            .forces
            .iter()
            .map(|p| l.node(p))
            .collect::<Result<_, _>>()?;
        l.energy = l.node(&d.energy)?;
        l.contact_rates = d
            .contact_rates
            .iter()
            .map(|p| l.node(p))
            .collect::<Result<_, _>>()?;
        l.reactions = d
            .reactions
            .iter()
            .map(|r| Ok([l.node(&r[0])?, l.node(&r[1])?, l.node(&r[2])?]))
            .collect::<Result<_, Error>>()?;
        // Both forms' moments from the one kinematics (the expanded form has no moments of
        // its own: its Newton–Euler eliminates them).
        l.moments = crate::structured::reaction_moments(&d.model, &mut l.graph)?;
        l.task_space = crate::structured::task_space(&d.model, &mut l.graph)?;
        Ok(l)
    }

    /// A polynomial's node (Horner form), the polynomial kept.
    fn node(&mut self, p: &Poly) -> Result<Id, Error> {
        let id = self.graph.horner(p)?;
        self.polys.entry(id).or_insert_with(|| p.clone());
        Ok(id)
    }

    /// `Σ sign · node · var` (a missing var is 1): on the polynomials where every node has
    /// one, else on the graph.
    pub fn combine(&mut self, terms: &[(i64, Id, Option<Var>)]) -> Result<Id, Error> {
        if !terms.is_empty() && terms.iter().all(|(_, id, _)| self.polys.contains_key(id)) {
            let mut sum = Poly::zero();
            for &(sign, id, var) in terms {
                let mut p = self.polys[&id]
                    .scaled(Rational::integer(sign))
                    .ok_or_else(overflow)?;
                if let Some(v) = var {
                    p = p.times(&Poly::variable(v)).ok_or_else(overflow)?;
                }
                sum = sum.plus(&p).ok_or_else(overflow)?;
            }
            return self.node(&sum);
        }
        // On the graph: (Σ positive terms) − (Σ negative terms), so that a sign meets a sum.
        let g = &mut self.graph;
        let (mut plus, mut minus) = (g.zero(), g.zero());
        for &(sign, id, var) in terms {
            let mut t = id;
            if let Some(v) = var {
                let x = g.var(v);
                t = g.mul(t, x);
            }
            if sign.abs() != 1 {
                let k = g.int(sign.abs());
                t = g.mul(k, t);
            }
            if sign < 0 {
                minus = g.add(minus, t);
            } else {
                plus = g.add(plus, t);
            }
        }
        Ok(if g.is_zero(minus) {
            plus
        } else {
            g.sub(plus, minus)
        })
    }

    /// The derivative along coordinate `l` of the configuration: `∂/∂q_l`, or for a free
    /// joint's local coordinate the derivative along its speed's direction in the tangent
    /// space (Pinocchio's: `q ⊕ δ` moves the body by `δ` in its own axes) — by the chain rule
    /// on the joint's `Var::Pose`: a slide along body axis `i` moves the origin by `R e_i`, a
    /// turn about it the quaternion by `½ q ⊗ (e_i, 0)`.
    pub fn partial_q(&mut self, id: Id, l: usize) -> Result<Id, Error> {
        let Some(f) = self.free.iter().position(|&c| (c..c + 6).contains(&l)) else {
            return self.partial(id, Var::Coord(l));
        };
        let (k, base) = (l - self.free[f], 7 * f);
        let pose: Vec<Id> = (0..7)
            .map(|i| self.graph.var(Var::Pose(base + i)))
            .collect();
        let g = &mut self.graph;
        let half = g.num(Rational { num: 1, den: 2 });
        let (x, y, z, w) = (pose[3], pose[4], pose[5], pose[6]);
        // The direction in the configuration: (slot, coefficient) pairs.
        let dir: Vec<(usize, Id)> = if k < 3 {
            // Column k of R(q).
            let r = crate::structured::quaternion_rotation(g, f);
            (0..3).map(|j| (base + j, r[j][k])).collect()
        } else {
            // ½ (w e_i + v × e_i, −v_i), v = (x, y, z).
            let i = k - 3;
            let v = [x, y, z];
            let mut vec = [g.zero(); 3];
            vec[i] = w;
            let (a, b) = ((i + 1) % 3, (i + 2) % 3);
            // (v × e_i)_a = v_b, (v × e_i)_b = −v_a.
            vec[a] = g.add(vec[a], v[b]);
            let nva = g.neg(v[a]);
            vec[b] = g.add(vec[b], nva);
            let nvi = g.neg(v[i]);
            let mut out: Vec<(usize, Id)> = (0..3)
                .map(|j| (base + 3 + j, g.mul(half, vec[j])))
                .collect();
            out.push((base + 6, g.mul(half, nvi)));
            out
        };
        let mut sum = self.graph.zero();
        for (slot, coef) in dir {
            let d = self.partial(id, Var::Pose(slot))?;
            let t = self.graph.mul(coef, d);
            sum = self.graph.add(sum, t);
        }
        Ok(sum)
    }

    /// `∂node/∂v`: on the node's polynomial where it has one, else on the graph.
    pub fn partial(&mut self, id: Id, v: Var) -> Result<Id, Error> {
        match self.polys.get(&id) {
            Some(p) => {
                let d = p.derivative(v).ok_or_else(overflow)?;
                self.node(&d)
            }
            None => self.graph.partial(id, v),
        }
    }
}
