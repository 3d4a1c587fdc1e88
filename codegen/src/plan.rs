//! The language-neutral plan of a model's generated code: one hash-consed DAG per function,
//! the hoisted parameter constants, the LDLᵀ solve. Every printer (Rust, C, MATLAB) prints
//! this same plan, so all languages share the CSE, the hoisting and the operation counts.

use std::collections::BTreeSet;

use unicycle_derive::constrained::ConstraintRows;
use unicycle_derive::graph::{Graph, Id as GraphId};
use unicycle_derive::ir::{Poly, Var};
use unicycle_derive::structured::Structured;
use unicycle_derive::{Derivation, Derived, Model};

use crate::dag::{Dag, Id, Node, Ops};
use crate::horner::{build, Constants};
use crate::ldlt::{self, Solve};
use crate::Error;

/// The tolerances of a constrained model's runtime, printed into its C and MATLAB (the Rust
/// runtime's `unicycle_dynamics::constrained` holds the same values; a test compares them).
pub mod tolerance {
    /// The largest `|h(q)|` forward dynamics accepts (the model's length unit).
    pub const HOLONOMIC: f64 = 1e-3;
    /// Per velocity-constraint row at most `VELOCITY_ABS + VELOCITY · Σ_j |A_rj u_j|`.
    pub const VELOCITY: f64 = 1e-2;
    pub const VELOCITY_ABS: f64 = 1e-3;
    /// The holonomic residual that completing a state must reach, in double precision.
    pub const CONVERGED: f64 = 1e-10;
    /// The same in single precision (about a hundred ulps of a unit length).
    pub const CONVERGED_F32: f64 = 1e-5;
}

/// Which arguments a generated function takes.
#[derive(Clone, Copy, Debug)]
pub struct Args {
    pub u: bool,
    pub tau: bool,
    pub a: bool,
}

const Q: Args = Args {
    u: false,
    tau: false,
    a: false,
};
const QU: Args = Args { u: true, ..Q };
const QT: Args = Args { tau: true, ..Q };
const QUT: Args = Args {
    u: true,
    tau: true,
    a: false,
};
const QA: Args = Args { a: true, ..Q };
const QUA: Args = Args { a: true, ..QU };

/// One generated function: straight-line code over its DAG.
pub struct Function {
    pub args: Args,
    pub dag: Dag,
    /// The nodes to evaluate, children first.
    pub live: Vec<Id>,
    /// One root per output (`None`: the output is zero).
    pub roots: Vec<Option<Id>>,
    pub ops: Ops,
    /// Coordinates whose sin or cos is used, and which of the two.
    pub angles: BTreeSet<usize>,
    pub used_trig: BTreeSet<Node>,
    /// Coordinates whose value itself is used (polynomially: a slider, a free height).
    pub coords: BTreeSet<usize>,
    pub rates: BTreeSet<usize>,
    pub inputs: BTreeSet<usize>,
    pub accels: BTreeSet<usize>,
    /// Hoisted constants used, by index.
    pub consts: BTreeSet<usize>,
}

/// What a function is built from: expanded polynomials, or nodes of a structured graph.
enum Exprs<'a> {
    Polys(Vec<&'a Poly>),
    Graph(&'a Graph, Vec<GraphId>),
}

impl Function {
    fn new(polys: &[&Poly], consts: &mut Constants, args: Args) -> Result<Function, Error> {
        Function::build(Exprs::Polys(polys.to_vec()), consts, args)
    }

    fn build(exprs: Exprs<'_>, consts: &mut Constants, args: Args) -> Result<Function, Error> {
        let mut dag = Dag::default();
        let roots: Vec<Option<Id>> = match exprs {
            Exprs::Polys(polys) => polys
                .iter()
                .map(|p| build(&mut dag, consts, p))
                .collect::<Result<_, _>>()?,
            Exprs::Graph(g, ids) => crate::from_graph::build(&mut dag, consts, g, &ids)?,
        };
        let live: Vec<Id> = dag.reachable(&roots.iter().flatten().copied().collect::<Vec<_>>());
        let ops = Ops::of(&dag, &live);
        let mut f = Function {
            args,
            dag,
            live,
            roots,
            ops,
            angles: BTreeSet::new(),
            used_trig: BTreeSet::new(),
            coords: BTreeSet::new(),
            rates: BTreeSet::new(),
            inputs: BTreeSet::new(),
            accels: BTreeSet::new(),
            consts: BTreeSet::new(),
        };
        for &id in &f.live {
            match f.dag.nodes[id] {
                Node::Sin(i) | Node::Cos(i) => {
                    f.angles.insert(i);
                    f.used_trig.insert(f.dag.nodes[id].clone());
                }
                Node::Rate(i) => {
                    f.rates.insert(i);
                }
                Node::Input(i) => {
                    f.inputs.insert(i);
                }
                Node::Coord(i) => {
                    f.coords.insert(i);
                }
                Node::Accel(i) => {
                    f.accels.insert(i);
                }
                Node::Const(i) => {
                    f.consts.insert(i);
                }
                _ => {}
            }
        }
        Ok(f)
    }
}

/// A derivation in either form.
#[derive(Clone, Copy)]
pub enum Source<'a> {
    Expanded(&'a Derivation),
    Structured(&'a Structured),
}

impl<'a> From<&'a Derivation> for Source<'a> {
    fn from(d: &'a Derivation) -> Self {
        Source::Expanded(d)
    }
}

impl<'a> From<&'a Structured> for Source<'a> {
    fn from(s: &'a Structured) -> Self {
        Source::Structured(s)
    }
}

impl<'a> From<&'a Derived> for Source<'a> {
    fn from(d: &'a Derived) -> Self {
        match d {
            Derived::Expanded(d) => Source::Expanded(d),
            Derived::Structured(s) => Source::Structured(s),
        }
    }
}

impl Source<'_> {
    pub fn model(&self) -> &Model {
        match self {
            Source::Expanded(d) => &d.model,
            Source::Structured(s) => &s.model,
        }
    }
}

/// Everything the printers need for one model.
pub struct Plan<'a> {
    pub model: &'a Model,
    /// The diagonal entries of M that are constants (parameters only), as polynomials (zero
    /// where not constant): the hoisted pivots' values.
    pub pivots: Vec<Poly>,
    pub n: usize,
    pub n_in: usize,
    /// Upper-triangle entries of M, in the order of `mass` outputs.
    pub upper: Vec<(usize, usize)>,
    pub consts: Constants,
    pub mass: Function,
    pub coriolis: Function,
    pub gravity: Function,
    pub forces: Function,
    /// M (upper triangle) then `Q − C − G`, sharing subexpressions.
    pub fused: Function,
    pub energy: Function,
    pub contact: Function,
    /// `∂r/∂q`, `∂r/∂u`, `∂r/∂τ` of `r = Q − C − G`, row-major blocks.
    pub jac: Function,
    /// `(∂M/∂q_k u̇)_i`, row-major.
    pub dm: Function,
    pub reactions: Function,
    /// The mass matrix's constant, uncoupled pivot rows (reciprocals hoisted).
    pub hoisted: Vec<usize>,
    pub solve: Solve,
    pub ops: Vec<(&'static str, Ops)>,
    /// A model with wheels: its constraint functions (forward dynamics solves with them).
    pub constraints: Option<Constraints>,
}

/// The constraint functions of a model with wheels (see `unicycle_derive::constrained`).
pub struct Constraints {
    /// `h(q)`, one per dependent coordinate.
    pub holonomic: Function,
    /// `∂h/∂q_D`, row-major.
    pub holonomic_jacobian: Function,
    /// `A(q)`, row-major (rows: constraints, columns: generalized speeds).
    pub matrix: Function,
    /// `b(q, u)` of `A u̇ + b = 0`.
    pub bias: Function,
    /// M (upper triangle), `Q − C − G`, A (row-major) and b in one pass (the forward
    /// dynamics' inputs, sharing subexpressions).
    pub fused: Function,
}

impl Plan<'_> {
    /// Index into `upper` (and the mass outputs) of entry `(i, j)` of the symmetric M.
    pub fn upper_index(&self, i: usize, j: usize) -> usize {
        let key = (i.min(j), i.max(j));
        self.upper
            .iter()
            .position(|&p| p == key)
            .unwrap_or_default()
    }
}

fn ovf() -> Error {
    Error("coefficient overflow".into())
}

/// Plans a derivation's generated functions (the order fixes the constants' numbering).
pub fn plan<'a>(d: impl Into<Source<'a>>) -> Result<Plan<'a>, Error> {
    match d.into() {
        Source::Expanded(d) => plan_expanded(d),
        Source::Structured(s) => plan_structured(s),
    }
}

fn plan_expanded(d: &Derivation) -> Result<Plan<'_>, Error> {
    let model = &d.model;
    let n = model.n();
    let n_in = model.inputs.len();
    let eq = &d.lagrange;
    let mut consts = Constants::default();
    let mut ops = Vec::new();

    let upper: Vec<(usize, usize)> = (0..n).flat_map(|i| (i..n).map(move |j| (i, j))).collect();
    let mass_polys: Vec<&Poly> = upper.iter().map(|&(i, j)| &eq.mass[i][j]).collect();
    let mass = Function::new(&mass_polys, &mut consts, Q)?;
    ops.push(("mass_matrix", mass.ops));
    let coriolis = Function::new(&eq.coriolis.iter().collect::<Vec<_>>(), &mut consts, QU)?;
    ops.push(("coriolis", coriolis.ops));
    let gravity = Function::new(&eq.gravity.iter().collect::<Vec<_>>(), &mut consts, Q)?;
    ops.push(("gravity", gravity.ops));
    let forces = Function::new(&eq.forces.iter().collect::<Vec<_>>(), &mut consts, QT)?;
    ops.push(("generalized_forces", forces.ops));
    let rhs: Vec<Poly> = (0..n)
        .map(|i| {
            let mut r = eq.forces[i].clone();
            for p in [&eq.coriolis[i], &eq.gravity[i]] {
                for (m, c) in &p.terms {
                    r.add_term(m.clone(), -*c).ok_or_else(ovf)?;
                }
            }
            Ok(r)
        })
        .collect::<Result<_, Error>>()?;
    let mut fused_polys = mass_polys.clone();
    fused_polys.extend(rhs.iter());
    let fused = Function::new(&fused_polys, &mut consts, QUT)?;
    ops.push(("mass_and_rhs", fused.ops));
    let energy = Function::new(&[&d.energy], &mut consts, QU)?;
    ops.push(("energy", energy.ops));
    let contact = Function::new(&d.contact_rates.iter().collect::<Vec<_>>(), &mut consts, QU)?;
    ops.push(("contact_velocity", contact.ops));
    let mut jac_polys: Vec<Poly> = Vec::new();
    for vars in [
        (0..n).map(Var::Coord).collect::<Vec<_>>(),
        (0..n).map(Var::Rate).collect(),
        (0..n_in).map(Var::Input).collect(),
    ] {
        for r in &rhs {
            for &v in &vars {
                jac_polys.push(r.derivative(v).ok_or_else(ovf)?);
            }
        }
    }
    let jac = Function::new(&jac_polys.iter().collect::<Vec<_>>(), &mut consts, QUT)?;
    ops.push(("rhs_jacobian", jac.ops));
    let mut dm_polys: Vec<Poly> = Vec::new();
    for i in 0..n {
        for k in 0..n {
            let mut p = Poly::zero();
            for j in 0..n {
                let dm = eq.mass[i][j].derivative(Var::Coord(k)).ok_or_else(ovf)?;
                for (m, c) in &dm.terms {
                    let mut t = m.clone();
                    t.push((Var::Accel(j), 1));
                    t.sort();
                    p.add_term(t, *c).ok_or_else(ovf)?;
                }
            }
            dm_polys.push(p);
        }
    }
    let dm = Function::new(&dm_polys.iter().collect::<Vec<_>>(), &mut consts, QA)?;
    ops.push(("mass_matrix_derivative", dm.ops));
    let reaction_polys: Vec<&Poly> = d.reactions.iter().flatten().collect();
    let reactions = Function::new(&reaction_polys, &mut consts, QUA)?;
    ops.push(("reactions", reactions.ops));

    let pattern: Vec<Vec<bool>> = (0..n)
        .map(|i| (0..n).map(|j| !eq.mass[i][j].is_zero()).collect())
        .collect();
    let constant: Vec<bool> = (0..n)
        .map(|i| {
            eq.mass[i][i]
                .terms
                .keys()
                .flatten()
                .all(|(v, _)| v.is_parameter())
        })
        .collect();
    let hoisted = ldlt::hoistable(&pattern, &constant);
    let solve = ldlt::solve(&pattern, &hoisted);
    let pivots = (0..n)
        .map(|i| {
            if constant[i] {
                eq.mass[i][i].clone()
            } else {
                Poly::zero()
            }
        })
        .collect();
    Ok(Plan {
        model,
        pivots,
        n,
        n_in,
        upper,
        consts,
        mass,
        coriolis,
        gravity,
        forces,
        fused,
        energy,
        contact,
        jac,
        dm,
        reactions,
        hoisted,
        solve,
        ops,
        constraints: None,
    })
}

/// Plans a structured derivation: the same functions, built from Newton–Euler's graph
/// (derivatives for the Jacobians taken on a copy of it).
fn plan_structured(s: &Structured) -> Result<Plan<'_>, Error> {
    let model = &s.model;
    let n = model.n();
    let n_in = model.inputs.len();
    let mut g = s.graph.clone();
    let eq = &s.newton_euler;
    let der = |e: unicycle_derive::Error| Error(e.to_string());
    let mut consts = Constants::default();
    let mut ops = Vec::new();
    let mut function =
        |g: &Graph, ids: Vec<GraphId>, args: Args, name: &'static str, ops: &mut Vec<_>| {
            let f = Function::build(Exprs::Graph(g, ids), &mut consts, args)?;
            ops.push((name, f.ops));
            Ok::<Function, Error>(f)
        };

    let upper: Vec<(usize, usize)> = (0..n).flat_map(|i| (i..n).map(move |j| (i, j))).collect();
    let mass_ids: Vec<GraphId> = upper.iter().map(|&(i, j)| eq.mass[i][j]).collect();
    let mass = function(&g, mass_ids.clone(), Q, "mass_matrix", &mut ops)?;
    let coriolis = function(&g, eq.coriolis.clone(), QU, "coriolis", &mut ops)?;
    let gravity = function(&g, eq.gravity.clone(), Q, "gravity", &mut ops)?;
    let forces = function(&g, eq.forces.clone(), QT, "generalized_forces", &mut ops)?;
    let rhs: Vec<GraphId> = (0..n)
        .map(|i| {
            let cg = g.add(eq.coriolis[i], eq.gravity[i]);
            g.sub(eq.forces[i], cg)
        })
        .collect();
    let mut fused_ids = mass_ids;
    fused_ids.extend(&rhs);
    let fused = function(&g, fused_ids, QUT, "mass_and_rhs", &mut ops)?;
    let energy = function(&g, vec![s.energy], QU, "energy", &mut ops)?;
    let contact = function(
        &g,
        s.contact_rates.clone(),
        QU,
        "contact_velocity",
        &mut ops,
    )?;
    let mut jac_ids = Vec::new();
    for vars in [
        (0..n).map(Var::Coord).collect::<Vec<_>>(),
        (0..n).map(Var::Rate).collect(),
        (0..n_in).map(Var::Input).collect(),
    ] {
        for &r in &rhs {
            for &v in &vars {
                jac_ids.push(g.partial(r, v).map_err(der)?);
            }
        }
    }
    let jac = function(&g, jac_ids, QUT, "rhs_jacobian", &mut ops)?;
    let mut dm_ids = Vec::new();
    for i in 0..n {
        for k in 0..n {
            let mut p = g.zero();
            for j in 0..n {
                let dm = g.partial(eq.mass[i][j], Var::Coord(k)).map_err(der)?;
                let a = g.var(Var::Accel(j));
                let t = g.mul(dm, a);
                p = g.add(p, t);
            }
            dm_ids.push(p);
        }
    }
    let dm = function(&g, dm_ids, QA, "mass_matrix_derivative", &mut ops)?;
    let reaction_ids: Vec<GraphId> = s.reactions.iter().flatten().copied().collect();
    let reactions = function(&g, reaction_ids, QUA, "reactions", &mut ops)?;

    let pattern: Vec<Vec<bool>> = (0..n)
        .map(|i| (0..n).map(|j| !g.is_zero(eq.mass[i][j])).collect())
        .collect();
    let constant: Vec<bool> = (0..n).map(|i| g.is_constant(eq.mass[i][i])).collect();
    let pivots = (0..n)
        .map(|i| {
            Ok(g.constant_poly(eq.mass[i][i])
                .map_err(der)?
                .unwrap_or_default())
        })
        .collect::<Result<_, Error>>()?;
    let hoisted = ldlt::hoistable(&pattern, &constant);
    let solve = ldlt::solve(&pattern, &hoisted);
    for (name, f) in [
        ("mass_matrix", &mass),
        ("mass_and_rhs", &fused),
        ("energy", &energy),
        ("rhs_jacobian", &jac),
    ] {
        if f.live
            .iter()
            .any(|&id| matches!(f.dag.nodes[id], Node::Inv(_) | Node::Sqrt(_)))
        {
            return Err(Error(format!(
                "{name} holds a division or square root of the state: only the constraint \
                 functions may"
            )));
        }
    }
    let constraints = if model.wheels.is_empty() {
        None
    } else {
        let rows = ConstraintRows::new(s, &mut g).map_err(der)?;
        let c = Constraints {
            holonomic: Function::build(Exprs::Graph(&g, rows.height.clone()), &mut consts, Q)?,
            holonomic_jacobian: Function::build(
                Exprs::Graph(&g, rows.height_jac.iter().flatten().copied().collect()),
                &mut consts,
                Q,
            )?,
            matrix: Function::build(
                Exprs::Graph(&g, rows.a.iter().flatten().copied().collect()),
                &mut consts,
                Q,
            )?,
            bias: Function::build(Exprs::Graph(&g, rows.b.clone()), &mut consts, QU)?,
            fused: {
                let mut all: Vec<GraphId> = upper.iter().map(|&(i, j)| eq.mass[i][j]).collect();
                all.extend(&rhs);
                all.extend(rows.a.iter().flatten());
                all.extend(&rows.b);
                Function::build(Exprs::Graph(&g, all), &mut consts, QUT)?
            },
        };
        ops.push(("holonomic", c.holonomic.ops));
        ops.push(("constraint_matrix", c.matrix.ops));
        ops.push(("constraint_bias", c.bias.ops));
        ops.push(("constrained_terms", c.fused.ops));
        Some(c)
    };
    Ok(Plan {
        model,
        pivots,
        n,
        n_in,
        upper,
        consts,
        mass,
        coriolis,
        gravity,
        forces,
        fused,
        energy,
        contact,
        jac,
        dm,
        reactions,
        hoisted,
        solve,
        ops,
        constraints,
    })
}
