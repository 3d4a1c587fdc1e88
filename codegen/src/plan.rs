//! The language-neutral plan of a model's generated code: one hash-consed DAG per function,
//! the hoisted parameter constants, the LDLᵀ solve. Every printer (Rust, C, MATLAB) prints
//! this same plan, so all languages share the CSE, the hoisting and the operation counts.

use std::collections::BTreeSet;

use unicycle_derive::graph::{Graph, Id as GraphId};
use unicycle_derive::ir::{Poly, Var};
use unicycle_derive::{Lower, Model};

use crate::constants::Constants;
use crate::dag::{Dag, Id, Node, Ops};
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

impl Function {
    /// The function of some roots of `g`, its parameter-only subgraphs hoisted into `consts`.
    fn build(
        g: &Graph,
        ids: &[GraphId],
        consts: &mut Constants,
        args: Args,
    ) -> Result<Function, Error> {
        let mut dag = Dag::default();
        let roots = crate::from_graph::build(&mut dag, consts, g, ids)?;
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

/// Plans a derivation's generated functions from its [`unicycle_derive::Lowered`] IR, either
/// form alike (the order fixes the constants' numbering).
pub fn plan<D: Lower + ?Sized>(d: &D) -> Result<Plan<'_>, Error> {
    let model = d.model();
    let der = |e: unicycle_derive::Error| Error(e.to_string());
    let mut ir = d.lower().map_err(der)?;
    let n = model.n();
    let n_in = model.inputs.len();
    let mut consts = Constants::default();
    let mut ops = Vec::new();
    // A function, its operation count listed under its name (none: not listed).
    let mut function = |g: &Graph, ids: &[GraphId], args: Args, name: Option<&'static str>| {
        let f = Function::build(g, ids, &mut consts, args)?;
        if let Some(name) = name {
            ops.push((name, f.ops));
        }
        Ok::<Function, Error>(f)
    };
    let rows = ir.rows.clone();

    let upper: Vec<(usize, usize)> = (0..n).flat_map(|i| (i..n).map(move |j| (i, j))).collect();
    let mass_ids: Vec<GraphId> = upper.iter().map(|&(i, j)| rows.mass[i][j]).collect();
    let mass = function(&ir.graph, &mass_ids, Q, Some("mass_matrix"))?;
    let coriolis = function(&ir.graph, &rows.coriolis, QU, Some("coriolis"))?;
    let gravity = function(&ir.graph, &rows.gravity, Q, Some("gravity"))?;
    let forces = function(&ir.graph, &rows.forces, QT, Some("generalized_forces"))?;
    // r = Q − C − G.
    let rhs: Vec<GraphId> = (0..n)
        .map(|i| {
            ir.combine(&[
                (1, rows.forces[i], None),
                (-1, rows.coriolis[i], None),
                (-1, rows.gravity[i], None),
            ])
        })
        .collect::<Result<_, _>>()
        .map_err(der)?;
    let mut fused_ids = mass_ids.clone();
    fused_ids.extend(&rhs);
    let fused = function(&ir.graph, &fused_ids, QUT, Some("mass_and_rhs"))?;
    let energy = function(&ir.graph, &[ir.energy], QU, Some("energy"))?;
    let contact = function(&ir.graph, &ir.contact_rates, QU, Some("contact_velocity"))?;
    let mut jac_ids = Vec::new();
    for vars in [
        (0..n).map(Var::Coord).collect::<Vec<_>>(),
        (0..n).map(Var::Rate).collect(),
        (0..n_in).map(Var::Input).collect(),
    ] {
        for &r in &rhs {
            for &v in &vars {
                jac_ids.push(ir.partial(r, v).map_err(der)?);
            }
        }
    }
    let jac = function(&ir.graph, &jac_ids, QUT, Some("rhs_jacobian"))?;
    // (∂M/∂q_k u̇)_i = Σ_j ∂M_ij/∂q_k u̇_j.
    let mut dm_ids = Vec::new();
    for i in 0..n {
        for k in 0..n {
            let mut terms = Vec::new();
            for j in 0..n {
                let d = ir.partial(rows.mass[i][j], Var::Coord(k)).map_err(der)?;
                terms.push((1, d, Some(Var::Accel(j))));
            }
            dm_ids.push(ir.combine(&terms).map_err(der)?);
        }
    }
    let dm = function(&ir.graph, &dm_ids, QA, Some("mass_matrix_derivative"))?;
    let reaction_ids: Vec<GraphId> = ir.reactions.iter().flatten().copied().collect();
    let reactions = function(&ir.graph, &reaction_ids, QUA, Some("reactions"))?;

    let g = &ir.graph;
    let pattern: Vec<Vec<bool>> = (0..n)
        .map(|i| (0..n).map(|j| !g.is_zero(rows.mass[i][j])).collect())
        .collect();
    let constant: Vec<bool> = (0..n).map(|i| g.is_constant(rows.mass[i][i])).collect();
    let pivots = (0..n)
        .map(|i| {
            Ok(g.constant_poly(rows.mass[i][i])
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
    let constraints = match &ir.constraints {
        None => None,
        Some(k) => {
            let mut all = fused_ids.clone();
            all.extend(k.a.iter().flatten());
            all.extend(&k.b);
            let hj: Vec<GraphId> = k.height_jac.iter().flatten().copied().collect();
            let a: Vec<GraphId> = k.a.iter().flatten().copied().collect();
            Some(Constraints {
                holonomic: function(g, &k.height, Q, Some("holonomic"))?,
                holonomic_jacobian: function(g, &hj, Q, None)?,
                matrix: function(g, &a, Q, Some("constraint_matrix"))?,
                bias: function(g, &k.b, QU, Some("constraint_bias"))?,
                fused: function(g, &all, QUT, Some("constrained_terms"))?,
            })
        }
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
