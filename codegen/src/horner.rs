//! From polynomials to the DAG: parameter-only coefficients are hoisted into constants
//! (computed once in `Model::new`), and the state part is factored greedily (multivariate
//! Horner), the variable in most terms first.

use std::collections::BTreeMap;

use unicycle_derive::ir::{Monomial, Poly, Rational, Var};

use crate::dag::{Dag, Id, Node, Signed};
use crate::Error;

/// Hoisted parameter-only coefficients, shared by every function of a model.
#[derive(Default)]
pub struct Constants {
    pub polys: Vec<Poly>,
    index: BTreeMap<Vec<(Monomial, Rational)>, usize>,
}

/// A coefficient: a literal, or a hoisted constant with a sign.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Coef {
    Lit(f64),
    Const(usize, bool),
}

impl Constants {
    /// Hoists `k` (parameters only); `k` and `-k` share one constant.
    pub(crate) fn coef(&mut self, k: Poly) -> Coef {
        if k.terms.len() == 1 {
            if let Some((m, c)) = k.terms.iter().next() {
                if m.is_empty() {
                    return Coef::Lit(c.to_f64());
                }
            }
        }
        let neg = k.terms.values().next().is_some_and(|c| c.num < 0);
        let key: Vec<(Monomial, Rational)> = k
            .terms
            .iter()
            .map(|(m, c)| (m.clone(), if neg { -*c } else { *c }))
            .collect();
        let next = self.polys.len();
        let idx = *self.index.entry(key.clone()).or_insert(next);
        if idx == next {
            self.polys.push(Poly {
                terms: key.into_iter().collect(),
            });
        }
        Coef::Const(idx, neg)
    }
}

type Term = (Monomial, Coef);

/// Builds `p` into `dag`; `None` for the zero polynomial.
pub fn build(dag: &mut Dag, consts: &mut Constants, p: &Poly) -> Result<Option<Id>, Error> {
    let mut groups: BTreeMap<Monomial, Poly> = BTreeMap::new();
    for (m, c) in &p.terms {
        let (params, state): (Monomial, Monomial) = m.iter().partition(|(v, _)| v.is_parameter());
        if let Some((v, _)) = state.iter().find(|(v, _)| {
            !matches!(
                v,
                Var::Sin(_)
                    | Var::Cos(_)
                    | Var::Coord(_)
                    | Var::Rate(_)
                    | Var::Accel(_)
                    | Var::Input(_)
            )
        }) {
            return Err(Error(format!("cannot generate code for variable {v:?}")));
        }
        let k = groups.entry(state).or_default();
        k.add_term(params, *c)
            .ok_or_else(|| Error("coefficient overflow".into()))?;
    }
    let terms: Vec<Term> = groups
        .into_iter()
        .filter(|(_, k)| !k.is_zero())
        .map(|(m, k)| (m, consts.coef(k)))
        .collect();
    if terms.is_empty() {
        return Ok(None);
    }
    let s = horner(dag, terms);
    Ok(Some(dag.resolve(s)))
}

fn leaf(dag: &mut Dag, v: Var) -> Id {
    dag.intern(match v {
        Var::Sin(i) => Node::Sin(i),
        Var::Cos(i) => Node::Cos(i),
        Var::Rate(i) => Node::Rate(i),
        Var::Accel(i) => Node::Accel(i),
        Var::Input(i) => Node::Input(i),
        Var::Coord(i) => Node::Coord(i),
        _ => unreachable!("state variables only"),
    })
}

/// The product of a monomial's variables, prefixes shared.
fn monomial(dag: &mut Dag, m: &Monomial) -> Option<Id> {
    let mut acc: Option<Id> = None;
    for &(v, e) in m {
        for _ in 0..e {
            let l = leaf(dag, v);
            acc = Some(match acc {
                None => l,
                Some(a) => dag.mul(a, l),
            });
        }
    }
    acc
}

#[allow(clippy::redundant_guards)] // float guards, not float patterns: meant as `==`
fn term(dag: &mut Dag, (m, c): Term) -> Signed {
    let mono = monomial(dag, &m);
    let (cid, neg) = match c {
        Coef::Lit(v) if v == 1.0 => (None, false),
        Coef::Lit(v) if v == -1.0 => (None, true),
        Coef::Lit(v) if v < 0.0 => (Some(dag.lit(-v)), true),
        Coef::Lit(v) => (Some(dag.lit(v)), false),
        Coef::Const(i, neg) => (Some(dag.intern(Node::Const(i))), neg),
    };
    let id = match (cid, mono) {
        (Some(a), Some(b)) => dag.mul(a, b),
        (Some(a), None) => a,
        (None, Some(b)) => b,
        (None, None) => dag.lit(1.0),
    };
    Signed { id, neg }
}

fn horner(dag: &mut Dag, terms: Vec<Term>) -> Signed {
    // The state variable that occurs in most terms (ties: the first in variable order).
    let mut counts: BTreeMap<Var, usize> = BTreeMap::new();
    for (m, _) in &terms {
        for &(v, _) in m {
            *counts.entry(v).or_default() += 1;
        }
    }
    let best = counts.iter().max_by(|a, b| a.1.cmp(b.1).then(b.0.cmp(a.0)));
    match best {
        Some((&v, &n)) if n >= 2 => {
            let (with, without): (Vec<Term>, Vec<Term>) = terms
                .into_iter()
                .partition(|(m, _)| m.iter().any(|&(w, _)| w == v));
            let divided: Vec<Term> = with
                .into_iter()
                .map(|(m, c)| {
                    let m = m
                        .into_iter()
                        .filter_map(|(w, e)| match (w == v, e) {
                            (true, 1) => None,
                            (true, e) => Some((w, e - 1)),
                            _ => Some((w, e)),
                        })
                        .collect();
                    (m, c)
                })
                .collect();
            let inner = horner(dag, divided);
            let l = leaf(dag, v);
            let prod = Signed {
                id: dag.mul(inner.id, l),
                neg: inner.neg,
            };
            if without.is_empty() {
                prod
            } else {
                let rest = horner(dag, without);
                dag.add_signed(prod, rest)
            }
        }
        _ => {
            let mut it = terms.into_iter();
            let first = it.next().expect("horner of at least one term");
            let mut acc = term(dag, first);
            for t in it {
                let s = term(dag, t);
                acc = dag.add_signed(acc, s);
            }
            acc
        }
    }
}
