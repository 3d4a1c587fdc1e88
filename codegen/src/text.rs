//! Pieces the text printers (C, MATLAB) share: how a DAG node, a parameter polynomial and an
//! LDLᵀ step read in an infix language whose statements differ only in their decoration.

use unicycle_derive::ir::{Poly, Var};

use crate::dag::{Dag, Id, Node};
use crate::ldlt::Base;
use crate::plan::Function;

/// How a language spells the leaves.
pub struct Spelling<'a> {
    /// A positive literal.
    pub lit: &'a dyn Fn(f64) -> String,
    /// Hoisted constant `i`.
    pub konst: &'a dyn Fn(usize) -> String,
    /// Parameter `i`, in constants' formulas.
    pub param: &'a dyn Fn(usize) -> String,
    /// The hoisted reciprocal pivot of row `i` of M.
    pub hoisted_inv: &'a dyn Fn(usize) -> String,
    /// The sine and cosine functions (for constant angles in parameter formulas).
    pub sin: &'a str,
    pub cos: &'a str,
}

fn unused(_: usize) -> String {
    String::new()
}

impl<'a> Spelling<'a> {
    /// For function bodies: literals and hoisted constants.
    pub fn body(
        lit: &'a dyn Fn(f64) -> String,
        konst: &'a dyn Fn(usize) -> String,
    ) -> Spelling<'a> {
        Spelling {
            lit,
            konst,
            param: &unused,
            hoisted_inv: &unused,
            sin: "sin",
            cos: "cos",
        }
    }

    /// For parameter formulas (the constants, the hoisted pivots).
    pub fn formulas(
        lit: &'a dyn Fn(f64) -> String,
        param: &'a dyn Fn(usize) -> String,
    ) -> Spelling<'a> {
        Spelling {
            lit,
            konst: &unused,
            param,
            hoisted_inv: &unused,
            sin: "sin",
            cos: "cos",
        }
    }

    /// For the LDLᵀ steps.
    pub fn solve(
        lit: &'a dyn Fn(f64) -> String,
        hoisted_inv: &'a dyn Fn(usize) -> String,
    ) -> Spelling<'a> {
        Spelling {
            lit,
            konst: &unused,
            param: &unused,
            hoisted_inv,
            sin: "sin",
            cos: "cos",
        }
    }
}

/// The name of a node: a leaf's spelling, or `t<id>` for an operation.
pub fn name(dag: &Dag, id: Id, sp: &Spelling<'_>) -> String {
    match dag.nodes[id] {
        Node::Lit(bits) => (sp.lit)(f64::from_bits(bits)),
        Node::Const(i) => (sp.konst)(i),
        Node::Sin(i) => format!("s{i}"),
        Node::Cos(i) => format!("c{i}"),
        Node::Rate(i) => format!("u{i}"),
        Node::Accel(i) => format!("a{i}"),
        Node::Input(i) => format!("tau{i}"),
        Node::Multiplier(i) => format!("lambda{i}"),
        Node::Coord(i) => format!("q{i}"),
        _ => format!("t{id}"),
    }
}

/// The right-hand side of an operation node (`None` for leaves).
pub fn rhs(dag: &Dag, id: Id, sp: &Spelling<'_>) -> Option<String> {
    let n = |i: Id| name(dag, i, sp);
    Some(match dag.nodes[id] {
        Node::Add(a, b) => format!("{} + {}", n(a), n(b)),
        Node::Sub(a, b) => format!("{} - {}", n(a), n(b)),
        Node::Mul(a, b) => format!("{} * {}", n(a), n(b)),
        Node::Neg(a) => format!("-{}", n(a)),
        Node::Inv(a) => format!("{} / {}", (sp.lit)(1.0), n(a)),
        Node::Sqrt(a) => format!("sqrt({})", n(a)),
        _ => return None,
    })
}

/// A parameter polynomial as `c * a * b + ... - ...`.
pub fn param_poly(p: &Poly, sp: &Spelling<'_>) -> String {
    let mut out = String::new();
    for (i, (m, c)) in p.terms.iter().enumerate() {
        let mag = c.to_f64().abs();
        let mut factors: Vec<String> = Vec::new();
        if mag != 1.0 || m.is_empty() {
            factors.push((sp.lit)(mag));
        }
        for &(v, e) in m {
            let factor = match v {
                Var::Param(k) => (sp.param)(k),
                Var::SinP(k) => format!("{}({})", sp.sin, (sp.param)(k)),
                Var::CosP(k) => format!("{}({})", sp.cos, (sp.param)(k)),
                Var::InvP(k) => format!("(1.0 / {})", (sp.param)(k)),
                _ => continue,
            };
            for _ in 0..e {
                factors.push(factor.clone());
            }
        }
        let term = factors.join(" * ");
        match (i, c.num < 0) {
            (0, false) => out.push_str(&term),
            (0, true) => out.push_str(&format!("-{term}")),
            (_, false) => out.push_str(&format!(" + {term}")),
            (_, true) => out.push_str(&format!(" - {term}")),
        }
    }
    if out.is_empty() {
        (sp.lit)(0.0)
    } else {
        out
    }
}

/// The right-hand side of an LDLᵀ [`Step::Let`]: `base − Σ a·b`.
pub fn let_rhs(base: &Base, minus: &[(String, String)], sp: &Spelling<'_>) -> String {
    let mut e = match base {
        Base::Var(v) => v.clone(),
        Base::Zero => (sp.lit)(0.0),
        Base::Product(a, b) => format!("{a} * {b}"),
        Base::Hoisted(row) => (sp.hoisted_inv)(*row),
    };
    for (a, b) in minus {
        e.push_str(&format!(" - {a} * {b}"));
    }
    e
}

/// The check of a division or square root: given the node, its target and its argument, the
/// lines before and after its statement.
pub type Guard = dyn Fn(&Node, &str, &str) -> (String, String);

/// How a language writes a function body's statements.
pub struct Statements<'a> {
    /// `target = expression` as one statement line.
    pub assign: &'a dyn Fn(&str, &str) -> String,
    /// Element `i` (0-based) of argument array `array`.
    pub element: &'a dyn Fn(&str, usize) -> String,
    /// The sine and cosine functions.
    pub sin: &'a str,
    pub cos: &'a str,
    /// The check of a constraint function's division or square root (which may fail at a
    /// degenerate contact geometry): given the node, its target and its argument, the lines to
    /// put before and after its statement. `None` where the function has neither.
    pub guard: Option<&'a Guard>,
}

/// A planned function's body: the loads of the angles (with their sin and cos), speeds,
/// inputs and accelerations it uses, one statement per operation; and one expression per output.
pub fn body(f: &Function, sp: &Spelling<'_>, st: &Statements<'_>) -> (String, Vec<String>) {
    let mut s = String::new();
    let line = |s: &mut String, target: &str, e: &str| {
        s.push_str(&(st.assign)(target, e));
        s.push('\n');
    };
    for &i in f.coords.difference(&f.angles) {
        line(&mut s, &format!("q{i}"), &(st.element)("q", i));
    }
    for &i in &f.angles {
        line(&mut s, &format!("q{i}"), &(st.element)("q", i));
        if f.used_trig.contains(&Node::Sin(i)) {
            line(&mut s, &format!("s{i}"), &format!("{}(q{i})", st.sin));
        }
        if f.used_trig.contains(&Node::Cos(i)) {
            line(&mut s, &format!("c{i}"), &format!("{}(q{i})", st.cos));
        }
    }
    for &i in &f.rates {
        line(&mut s, &format!("u{i}"), &(st.element)("u", i));
    }
    for &i in &f.inputs {
        line(&mut s, &format!("tau{i}"), &(st.element)("tau", i));
    }
    for &i in &f.accels {
        line(&mut s, &format!("a{i}"), &(st.element)("udot", i));
    }
    for &i in &f.multipliers {
        line(&mut s, &format!("lambda{i}"), &(st.element)("lambda", i));
    }
    for &id in &f.live {
        if let Some(r) = rhs(&f.dag, id, sp) {
            let target = format!("t{id}");
            let node = &f.dag.nodes[id];
            let checked = match (node, st.guard) {
                (Node::Inv(a) | Node::Sqrt(a), Some(g)) => {
                    Some(g(node, &target, &name(&f.dag, *a, sp)))
                }
                _ => None,
            };
            match checked {
                Some((before, after)) => {
                    s.push_str(&before);
                    line(&mut s, &target, &r);
                    s.push_str(&after);
                }
                None => line(&mut s, &target, &r),
            }
        }
    }
    let outs = f
        .roots
        .iter()
        .map(|r| r.map_or_else(|| (sp.lit)(0.0), |id| name(&f.dag, id, sp)))
        .collect();
    (s, outs)
}
