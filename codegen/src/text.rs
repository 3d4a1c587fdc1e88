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
    let mut s = String::new();
    push_name(&mut s, dag, id, sp);
    s
}

/// [`name`], written onto `s` (a large model's body has a million of them).
fn push_name(s: &mut String, dag: &Dag, id: Id, sp: &Spelling<'_>) {
    use std::fmt::Write;
    let _ = match dag.nodes[id] {
        Node::Lit(bits) => {
            s.push_str(&(sp.lit)(f64::from_bits(bits)));
            Ok(())
        }
        Node::Const(i) => {
            s.push_str(&(sp.konst)(i));
            Ok(())
        }
        Node::Sin(i) => write!(s, "s{i}"),
        Node::Cos(i) => write!(s, "c{i}"),
        Node::Rate(i) => write!(s, "u{i}"),
        Node::Accel(i) => write!(s, "a{i}"),
        Node::Input(i) => write!(s, "tau{i}"),
        Node::Multiplier(i) => write!(s, "lambda{i}"),
        Node::Coord(i) => write!(s, "q{i}"),
        _ => write!(s, "t{id}"),
    };
}

/// The right-hand side of an operation node, written onto `s` (`false`, nothing written, for
/// leaves).
fn push_rhs(s: &mut String, dag: &Dag, id: Id, sp: &Spelling<'_>) -> bool {
    let (a, op, b) = match dag.nodes[id] {
        Node::Add(a, b) => (a, " + ", Some(b)),
        Node::Sub(a, b) => (a, " - ", Some(b)),
        Node::Mul(a, b) => (a, " * ", Some(b)),
        Node::Neg(a) => {
            s.push('-');
            (a, "", None)
        }
        Node::Inv(a) => {
            s.push_str(&(sp.lit)(1.0));
            s.push_str(" / ");
            (a, "", None)
        }
        Node::Sqrt(a) => {
            s.push_str("sqrt(");
            push_name(s, dag, a, sp);
            s.push(')');
            return true;
        }
        _ => return false,
    };
    push_name(s, dag, a, sp);
    if let Some(b) = b {
        s.push_str(op);
        push_name(s, dag, b, sp);
    }
    true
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
    /// A statement line is `open target = expression close`.
    pub open: &'a str,
    pub close: &'a str,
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

/// A planned function's body in its schedule's order: each argument read (a coordinate with its
/// sin and cos, a speed, an input, an acceleration) where it is first needed, one statement
/// per operation; and one expression per output.
pub fn body(f: &Function, sp: &Spelling<'_>, st: &Statements<'_>) -> (String, Vec<String>) {
    use std::fmt::Write;
    let mut s = String::new();
    let line = |s: &mut String, target: &str, e: &str| {
        s.push_str(st.open);
        s.push_str(target);
        s.push_str(" = ");
        s.push_str(e);
        s.push_str(st.close);
        s.push('\n');
    };
    // The arguments are read where the schedule first needs them (a coordinate once, before
    // its first sin, cos or value).
    let mut read_q = std::collections::BTreeSet::new();
    for &id in &f.live {
        let node = &f.dag.nodes[id];
        let load = match *node {
            Node::Sin(i) | Node::Cos(i) | Node::Coord(i) => {
                if read_q.insert(i) {
                    line(&mut s, &format!("q{i}"), &(st.element)("q", i));
                }
                match node {
                    Node::Sin(_) => Some((format!("s{i}"), format!("{}(q{i})", st.sin))),
                    Node::Cos(_) => Some((format!("c{i}"), format!("{}(q{i})", st.cos))),
                    _ => None,
                }
            }
            Node::Rate(i) => Some((format!("u{i}"), (st.element)("u", i))),
            Node::Input(i) => Some((format!("tau{i}"), (st.element)("tau", i))),
            Node::Accel(i) => Some((format!("a{i}"), (st.element)("udot", i))),
            Node::Multiplier(i) => Some((format!("lambda{i}"), (st.element)("lambda", i))),
            _ => None,
        };
        if let Some((target, e)) = load {
            line(&mut s, &target, &e);
            continue;
        }
        let checked = match (node, st.guard) {
            (Node::Inv(a) | Node::Sqrt(a), Some(g)) => {
                Some(g(node, &format!("t{id}"), &name(&f.dag, *a, sp)))
            }
            _ => None,
        };
        if let Some((before, _)) = &checked {
            s.push_str(before);
        }
        // The statement straight onto the body: no string per operand or line.
        let mark = s.len();
        s.push_str(st.open);
        let _ = write!(s, "t{id} = ");
        if !push_rhs(&mut s, &f.dag, id, sp) {
            s.truncate(mark);
            continue;
        }
        s.push_str(st.close);
        s.push('\n');
        if let Some((_, after)) = &checked {
            s.push_str(after);
        }
    }
    let outs = f
        .roots
        .iter()
        .map(|r| r.map_or_else(|| (sp.lit)(0.0), |id| name(&f.dag, id, sp)))
        .collect();
    (s, outs)
}
