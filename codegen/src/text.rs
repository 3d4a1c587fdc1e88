//! Pieces the text printers (C, MATLAB) share: how a DAG node, a parameter polynomial and an
//! LDLᵀ step read in an infix language whose statements differ only in their decoration.

use unicycle_derive::ir::{Poly, Var};

use crate::dag::{Dag, Id, Node};
use crate::ldlt::Base;
use crate::plan::Function;

mod pieces;
pub use pieces::{pieces, Part};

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

/// How operation nodes are named: `t<id>`, one name per node; or `t<slot>` where a slot is
/// reused once its value is dead ([`Statements::compact`]).
struct Names<'a> {
    dag: &'a Dag,
    sp: &'a Spelling<'a>,
    /// The slot of each operation node, by id (empty: named by id).
    slot: Vec<u32>,
    /// Operators without spaces around them.
    tight: bool,
}

impl Names<'_> {
    /// The name of a node: a leaf's spelling, or `t<id>` (`t<slot>`) for an operation.
    fn name(&self, id: Id) -> String {
        let mut s = String::new();
        self.push_name(&mut s, id);
        s
    }

    /// [`Names::name`], written onto `s` (a large model's body has a million of them).
    fn push_name(&self, s: &mut String, id: Id) {
        use std::fmt::Write;
        let sp = self.sp;
        let _ = match self.dag.nodes[id] {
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
            _ if self.slot.is_empty() => write!(s, "t{id}"),
            _ => write!(s, "t{}", self.slot[id]),
        };
    }

    /// An operand: a negative literal in parentheses where operators are tight (`t1-(-2.0)`,
    /// not the decrement `t1--2.0`).
    fn push_operand(&self, s: &mut String, id: Id) {
        let mark = s.len();
        self.push_name(s, id);
        if self.tight && s[mark..].starts_with('-') {
            s.insert(mark, '(');
            s.push(')');
        }
    }

    /// The right-hand side of an operation node, written onto `s` (nothing for a leaf).
    fn push_rhs(&self, s: &mut String, id: Id) {
        self.push_rhs_with(s, id, &|s, a| self.push_operand(s, a));
    }

    /// [`Names::push_rhs`] with each operand written by `operand`.
    fn push_rhs_with(&self, s: &mut String, id: Id, operand: &dyn Fn(&mut String, Id)) {
        let (a, op, b) = match self.dag.nodes[id] {
            Node::Add(a, b) => (a, "+", Some(b)),
            Node::Sub(a, b) => (a, "-", Some(b)),
            Node::Mul(a, b) => (a, "*", Some(b)),
            Node::Neg(a) => {
                s.push('-');
                (a, "", None)
            }
            Node::Inv(a) => {
                s.push_str(&(self.sp.lit)(1.0));
                s.push_str(if self.tight { "/" } else { " / " });
                (a, "", None)
            }
            Node::Sqrt(a) => {
                s.push_str("sqrt(");
                operand(s, a);
                s.push(')');
                return;
            }
            _ => return,
        };
        operand(s, a);
        if let Some(b) = b {
            if self.tight {
                s.push_str(op);
            } else {
                s.push(' ');
                s.push_str(op);
                s.push(' ');
            }
            operand(s, b);
        }
    }
}

/// Whether a node is an operation (has a statement) rather than a leaf.
fn is_op(n: &Node) -> bool {
    matches!(
        n,
        Node::Add(..) | Node::Sub(..) | Node::Mul(..) | Node::Neg(_) | Node::Inv(_) | Node::Sqrt(_)
    )
}

/// A slot for each operation node of `f`'s schedule, the smallest free one, freed after the
/// node's last reader; outputs, and the arguments of guarded divisions and square roots
/// (`keep`), are held to the end. Returns the slots by id and how many there are.
fn slots(f: &Function, keep: bool) -> (Vec<u32>, u32) {
    const END: Option<usize> = Some(usize::MAX);
    let nodes = &f.dag.nodes;
    // The position of each node's last reader in the schedule.
    let mut last: Vec<Option<usize>> = vec![None; nodes.len()];
    for (p, &id) in f.live.iter().enumerate() {
        for a in nodes[id].operands() {
            last[a] = Some(p);
        }
    }
    for id in f.roots.iter().flatten() {
        last[*id] = END;
    }
    if keep {
        for &id in &f.live {
            if let Node::Inv(a) | Node::Sqrt(a) = nodes[id] {
                last[a] = END;
            }
        }
    }
    allocate(nodes, &f.live, &last)
}

/// The slots of the operation nodes of the schedule `live`, given the position in `live` of
/// each node's last reader (`None`: read by nothing here).
fn allocate(nodes: &[Node], live: &[Id], last: &[Option<usize>]) -> (Vec<u32>, u32) {
    use std::cmp::Reverse;
    use std::collections::BinaryHeap;
    let mut slot = vec![0u32; nodes.len()];
    let mut free = BinaryHeap::new();
    let mut count = 0u32;
    for (p, &id) in live.iter().enumerate() {
        if !is_op(&nodes[id]) {
            continue;
        }
        for x in nodes[id].operands() {
            if last[x] == Some(p) && is_op(&nodes[x]) {
                free.push(Reverse(slot[x]));
            }
        }
        slot[id] = match free.pop() {
            Some(Reverse(s)) => s,
            None => {
                count += 1;
                count - 1
            }
        };
        if last[id].is_none() {
            // Read by nothing: its slot is free again at once.
            free.push(Reverse(slot[id]));
        }
    }
    (slot, count)
}

/// The declaration of `count` slots, `declare t0, t1, ...;`, wrapped at about 100 columns.
fn declare(s: &mut String, declare: &str, count: u32) {
    if count == 0 {
        return;
    }
    let mut line = declare.to_string();
    for k in 0..count {
        let item = format!("t{k}{}", if k + 1 < count { "," } else { ";" });
        if line.len() + item.len() > 100 {
            s.push_str(line.trim_end());
            s.push('\n');
            line = " ".repeat(declare.len());
        }
        line.push_str(&item);
        line.push(' ');
    }
    s.push_str(line.trim_end());
    s.push('\n');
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
    /// CasADi's compact style, where the language declares its variables: an operation's
    /// statement is `indent t<slot>=expression close`, without spaces, each slot reused once
    /// its value is dead and all declared in one line at the top, `declare t0, t1, ...;`.
    /// About half the bytes of one declaration per operation (the C of a 32-link chain), and
    /// nearly the same machine code, since the compiler renames them anyway (that chain's
    /// forward dynamics: 17,716 instructions against 17,708).
    pub compact: Option<Compact<'a>>,
    /// The lines that set `s<i>` and `c<i>` from `q<i>` at once, where a body uses both (at
    /// the first of the two): C's `sincos`, which the compiler does not merge from a `sin` and
    /// a `cos` apart. `None`: one statement each.
    pub sincos: Option<&'a dyn Fn(usize) -> String>,
}

impl Statements<'_> {
    /// A statement line, `open target = e close`.
    fn line(&self, s: &mut String, target: &str, e: &str) {
        s.push_str(self.open);
        s.push_str(target);
        s.push_str(" = ");
        s.push_str(e);
        s.push_str(self.close);
        s.push('\n');
    }

    /// Whether angle `i`'s sin and cos are set at once ([`Statements::sincos`]): where `f`
    /// uses both.
    fn both(&self, f: &Function, i: usize) -> bool {
        self.sincos.is_some()
            && f.used_trig.contains(&Node::Sin(i))
            && f.used_trig.contains(&Node::Cos(i))
    }
}

/// The decoration of [`Statements::compact`].
pub struct Compact<'a> {
    /// Before each operation's statement.
    pub indent: &'a str,
    /// Before the list of slots (`    double `).
    pub declare: &'a str,
}

/// A planned function's body in its schedule's order: each argument read (a coordinate with its
/// sin and cos, a speed, an input, an acceleration) where it is first needed, one statement
/// per operation; and one expression per output.
pub fn body(f: &Function, sp: &Spelling<'_>, st: &Statements<'_>) -> (String, Vec<String>) {
    use std::fmt::Write;
    let (slot, count) = match st.compact {
        Some(_) => slots(f, st.guard.is_some()),
        None => (Vec::new(), 0),
    };
    let names = Names {
        dag: &f.dag,
        sp,
        slot,
        tight: st.compact.is_some(),
    };
    let mut s = String::new();
    if let Some(c) = &st.compact {
        declare(&mut s, c.declare, count);
    }
    let line = |s: &mut String, target: &str, e: &str| st.line(s, target, e);
    // The arguments are read where the schedule first needs them (a coordinate once, before
    // its first sin, cos or value).
    let mut read_q = std::collections::BTreeSet::new();
    let both = |i: usize| st.both(f, i);
    let mut set_both = std::collections::BTreeSet::new();
    for &id in &f.live {
        let node = &f.dag.nodes[id];
        let load = match *node {
            Node::Sin(i) | Node::Cos(i) | Node::Coord(i) => {
                if read_q.insert(i) {
                    line(&mut s, &format!("q{i}"), &(st.element)("q", i));
                }
                if let (Some(sc), Node::Sin(_) | Node::Cos(_)) = (st.sincos, node) {
                    if both(i) {
                        if set_both.insert(i) {
                            s.push_str(&sc(i));
                        }
                        continue;
                    }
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
        if !is_op(node) {
            continue;
        }
        let checked = match (node, st.guard) {
            (Node::Inv(a) | Node::Sqrt(a), Some(g)) => {
                Some(g(node, &names.name(id), &names.name(*a)))
            }
            _ => None,
        };
        if let Some((before, _)) = &checked {
            s.push_str(before);
        }
        // The statement straight onto the body: no string per operand or line.
        match &st.compact {
            Some(c) => {
                s.push_str(c.indent);
                names.push_name(&mut s, id);
                s.push('=');
            }
            None => {
                s.push_str(st.open);
                let _ = write!(s, "t{id} = ");
            }
        }
        names.push_rhs(&mut s, id);
        s.push_str(st.close);
        s.push('\n');
        if let Some((_, after)) = &checked {
            s.push_str(after);
        }
    }
    let outs = f
        .roots
        .iter()
        .map(|r| r.map_or_else(|| (sp.lit)(0.0), |id| names.name(id)))
        .collect();
    (s, outs)
}
