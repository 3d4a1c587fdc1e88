//! From a structured derivation's expression graph to the code DAG: the graph's shared nodes
//! stay shared, its maximal parameter-only nodes become hoisted constants (computed once in
//! `Model::new`), and negations are folded into subtractions where they meet a sum.

use std::collections::HashMap;

use unicycle_derive::graph::{self, Graph};
use unicycle_derive::ir::Var;
use unicycle_derive::Model;

use crate::constants::{Coef, Constants};
use crate::dag::{Dag, Id, Node, Signed};
use crate::Error;

/// Builds each root of `g` into `dag`; `None` for a root that is zero. Coordinates become
/// entries of `q` ([`Model::q_index`]: a free joint's configuration takes seven entries for
/// its six speeds), so that the DAG's `Coord(i)`, `Sin(i)`, `Cos(i)` read `q[i]`.
pub fn build(
    dag: &mut Dag,
    consts: &mut Constants,
    memo: &mut graph::PolyMemo,
    g: &Graph,
    roots: &[graph::Id],
    model: &Model,
) -> Result<Vec<Option<Id>>, Error> {
    let mut done: HashMap<graph::Id, Signed, foldhash::fast::FixedState> = HashMap::default();
    let mut bound: HashMap<graph::Id, u64, foldhash::fast::FixedState> = HashMap::default();
    for &root in roots {
        // Iterative post-order; constants are leaves here.
        let mut stack = vec![(root, false)];
        while let Some((id, ready)) = stack.pop() {
            if done.contains_key(&id) {
                continue;
            }
            let node = g.node(id);
            let hoist = g.is_constant(id) && small(g, id, memo, &mut bound)?;
            // Children not yet built go on the stack above it (no allocation per node).
            if !ready && !hoist {
                let mark = stack.len();
                stack.push((id, true));
                stack.extend(
                    graph::children(node)
                        .filter(|c| !done.contains_key(c))
                        .map(|c| (c, false)),
                );
                if stack.len() > mark + 1 {
                    continue;
                }
                stack.pop();
            }
            let s = if hoist {
                constant(dag, consts, memo, g, id)?
            } else {
                match node {
                    graph::Node::Var(v) => Signed {
                        id: leaf(dag, v, model)?,
                        neg: false,
                    },
                    graph::Node::Neg(a) => {
                        let x = done[&a];
                        Signed {
                            id: x.id,
                            neg: !x.neg,
                        }
                    }
                    graph::Node::Add(a, b) => dag.add_signed(done[&a], done[&b]),
                    graph::Node::Mul(a, b) => {
                        let (x, y) = (done[&a], done[&b]);
                        Signed {
                            id: dag.mul(x.id, y.id),
                            neg: x.neg != y.neg,
                        }
                    }
                    // A reciprocal, like a square root, takes the resolved sign: its argument
                    // is the value itself, as the articulated-body algorithm's pivot checks
                    // (`> 0`) need (`1/(−x) = −(1/x)` would check `x`, the pivot's negative).
                    graph::Node::Inv(a) => {
                        let x = dag.resolve(done[&a]);
                        Signed {
                            id: dag.intern(Node::Inv(x)),
                            neg: false,
                        }
                    }
                    graph::Node::Sqrt(a) => {
                        let x = dag.resolve(done[&a]);
                        Signed {
                            id: dag.intern(Node::Sqrt(x)),
                            neg: false,
                        }
                    }
                    graph::Node::Num(_) => unreachable!("numbers are constants"),
                }
            };
            done.insert(id, s);
        }
    }
    Ok(roots
        .iter()
        .map(|r| {
            if g.is_zero(*r) {
                None
            } else {
                Some(dag.resolve(done[r]))
            }
        })
        .collect())
}

/// The most terms a hoisted constant may multiply out to. A larger parameter-only node (a
/// welded chain's inertia through many constant rotations, whose product has millions of
/// terms) is built from its parts instead, each hoisted where it is small.
const HOIST_TERMS: usize = 256;

/// Whether the constant `id` multiplies out to at most [`HOIST_TERMS`] terms: first by a
/// bound that needs no expansion (sums add, products multiply), then, where that bound is
/// not decisive, by the polynomial itself.
fn small(
    g: &Graph,
    id: graph::Id,
    memo: &mut graph::PolyMemo,
    bound: &mut HashMap<graph::Id, u64, foldhash::fast::FixedState>,
) -> Result<bool, Error> {
    // Iterative post-order over the constant subgraph.
    let mut stack = vec![(id, false)];
    while let Some((n, ready)) = stack.pop() {
        if bound.contains_key(&n) {
            continue;
        }
        let node = g.node(n);
        if !ready {
            stack.push((n, true));
            stack.extend(
                graph::children(node)
                    .filter(|c| !bound.contains_key(c))
                    .map(|c| (c, false)),
            );
            continue;
        }
        let b = |c: graph::Id| bound.get(&c).copied().unwrap_or(1);
        let v = match node {
            graph::Node::Add(a, c) => b(a).saturating_add(b(c)),
            graph::Node::Mul(a, c) => b(a).saturating_mul(b(c)),
            graph::Node::Neg(a) => b(a),
            _ => 1,
        };
        bound.insert(n, v);
    }
    if bound[&id] <= HOIST_TERMS as u64 {
        return Ok(true);
    }
    // Beyond a million by the bound, the expansion itself is the danger: built from parts.
    if bound[&id] > 1 << 20 {
        return Ok(false);
    }
    let p = g.constant_poly_in(id, memo).map_err(Error::Model)?;
    Ok(p.is_none_or(|p| p.terms.len() <= HOIST_TERMS))
}

fn constant(
    dag: &mut Dag,
    consts: &mut Constants,
    memo: &mut graph::PolyMemo,
    g: &Graph,
    id: graph::Id,
) -> Result<Signed, Error> {
    let p = g
        .constant_poly_in(id, memo)
        .map_err(Error::Model)?
        .unwrap_or_default();
    if p.is_zero() {
        return Ok(Signed {
            id: dag.lit(0.0),
            neg: false,
        });
    }
    Ok(match consts.coef(p) {
        Coef::Lit(v) if v < 0.0 => Signed {
            id: dag.lit(-v),
            neg: true,
        },
        Coef::Lit(v) => Signed {
            id: dag.lit(v),
            neg: false,
        },
        Coef::Const(i, neg) => Signed {
            id: dag.intern(Node::Const(i)),
            neg,
        },
    })
}

fn leaf(dag: &mut Dag, v: Var, model: &Model) -> Result<Id, Error> {
    let q = |i: usize| {
        model.q_index(i).ok_or_else(|| {
            Error::Generate(format!(
                "free joint's local coordinate '{}' left in an expression",
                model.coords[i]
            ))
        })
    };
    Ok(dag.intern(match v {
        Var::Sin(i) => Node::Sin(q(i)?),
        Var::Cos(i) => Node::Cos(q(i)?),
        Var::Rate(i) => Node::Rate(i),
        Var::Accel(i) => Node::Accel(i),
        Var::Input(i) => Node::Input(i),
        Var::Multiplier(i) => Node::Multiplier(i),
        Var::Coord(i) => Node::Coord(q(i)?),
        Var::Pose(k) => Node::Coord(model.pose_q_index(k)),
        other => {
            return Err(Error::Generate(format!(
                "cannot generate code for variable {other:?}"
            )))
        }
    }))
}
