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
    use std::cmp::Reverse;
    use std::collections::BinaryHeap;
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
    let mut slot = vec![0u32; nodes.len()];
    let mut free = BinaryHeap::new();
    let mut count = 0u32;
    for (p, &id) in f.live.iter().enumerate() {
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
        if count > 0 {
            // The slots' declaration, wrapped at about 100 columns.
            let mut line = c.declare.to_string();
            for k in 0..count {
                let item = format!("t{k}{}", if k + 1 < count { "," } else { ";" });
                if line.len() + item.len() > 100 {
                    s.push_str(line.trim_end());
                    s.push('\n');
                    line = " ".repeat(c.declare.len());
                }
                line.push_str(&item);
                line.push(' ');
            }
            s.push_str(line.trim_end());
            s.push('\n');
        }
    }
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
    // The angles whose sin and cos are both used, where they are set at once.
    let both = |i: usize| {
        st.sincos.is_some()
            && f.used_trig.contains(&Node::Sin(i))
            && f.used_trig.contains(&Node::Cos(i))
    };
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

/// A body cut into parts of at most so many operations, each to be its own function (C: gcc's
/// register allocation grows faster than the function it allocates; `c.rs`'s `PART_OPS`).
pub struct Pieces {
    /// Each part's body: its slots' declaration, its loads and statements, and after each
    /// value that a later part or the outputs read, its store into `w`.
    pub parts: Vec<Part>,
    /// One expression per output (`w[k]`, a literal).
    pub outs: Vec<String>,
    /// The length of `w`: the carried values' slots, each reused once its value is dead.
    pub carried: usize,
}

/// One part of [`Pieces`]: its text and the arguments it reads.
pub struct Part {
    pub text: String,
    pub q: bool,
    pub u: bool,
    pub tau: bool,
    pub udot: bool,
    pub lambda: bool,
    /// Whether it reads the hoisted constants `k`.
    pub k: bool,
}

/// [`body`] in parts of at most `ops` operations ([`Pieces`]), the values that cross a part
/// carried in `w` (spelled `w[k]`); [`Statements::compact`] style, each part's slots its own.
/// A guard is given the carried spelling of its argument (the check is the caller's, after
/// the parts).
pub fn pieces(f: &Function, sp: &Spelling<'_>, st: &Statements<'_>, ops: usize) -> Pieces {
    use std::cmp::Reverse;
    use std::collections::{BTreeSet, BinaryHeap};
    use std::fmt::Write;
    let nodes = &f.dag.nodes;
    let len = nodes.len();
    const NONE: usize = usize::MAX;
    let both = |i: usize| {
        st.sincos.is_some()
            && f.used_trig.contains(&Node::Sin(i))
            && f.used_trig.contains(&Node::Cos(i))
    };
    let trig = |n: &Node| matches!(n, Node::Sin(_) | Node::Cos(_));
    // The part of each node's definition (a sin and cos set at once: the first of the two's).
    let mut part = vec![NONE; len];
    let mut angle_part: std::collections::HashMap<usize, usize> = Default::default();
    let mut count = 0usize;
    for &id in &f.live {
        let p = count / ops.max(1);
        part[id] = match nodes[id] {
            Node::Sin(i) | Node::Cos(i) if both(i) => *angle_part.entry(i).or_insert(p),
            _ => p,
        };
        if is_op(&nodes[id]) {
            count += 1;
        }
    }
    let parts = part
        .iter()
        .filter(|&&p| p != NONE)
        .max()
        .map_or(1, |p| p + 1);
    // The sin and cos nodes of each angle.
    let mut trig_ids: std::collections::HashMap<usize, Vec<Id>> = Default::default();
    for &id in &f.live {
        if let Node::Sin(i) | Node::Cos(i) = nodes[id] {
            trig_ids.entry(i).or_default().push(id);
        }
    }
    // The last part that reads each value; the outputs (and guarded arguments) are read after
    // all parts.
    let end = parts;
    let mut last = vec![NONE; len];
    let mut carried = vec![false; len];
    let carries = |n: &Node| is_op(n) || trig(n);
    for &id in &f.live {
        for a in nodes[id].operands() {
            if carries(&nodes[a]) && part[a] != part[id] {
                carried[a] = true;
            }
            last[a] = match last[a] {
                NONE => part[id],
                l => l.max(part[id]),
            };
        }
    }
    // What the caller reads after the parts: the outputs, and the guarded arguments (its
    // checks). Operations carried; leaves other than literals stored by the last part.
    let guarded = f
        .live
        .iter()
        .filter_map(|&id| match (&nodes[id], st.guard) {
            (Node::Inv(a) | Node::Sqrt(a), Some(_)) => Some(*a),
            _ => None,
        });
    let read_after: Vec<Id> = f.roots.iter().flatten().copied().chain(guarded).collect();
    let mut stored_last: Vec<Id> = Vec::new();
    for &id in &read_after {
        if carries(&nodes[id]) {
            carried[id] = true;
        } else if !matches!(nodes[id], Node::Lit(_)) && !stored_last.contains(&id) {
            stored_last.push(id);
        }
        last[id] = end;
    }
    // Slots of `w`: taken at a value's definition, free from the part after its last reader.
    let mut w = vec![NONE; len];
    let mut free: BinaryHeap<Reverse<usize>> = BinaryHeap::new();
    let mut release: Vec<Vec<usize>> = vec![Vec::new(); end + 1];
    let mut size = 0usize;
    let mut current = 0usize;
    let take = |free: &mut BinaryHeap<Reverse<usize>>, size: &mut usize| match free.pop() {
        Some(Reverse(k)) => k,
        None => {
            *size += 1;
            *size - 1
        }
    };
    // The nodes of each part in schedule order (a sin and cos set at once in the first's).
    let by_part = {
        let mut v: Vec<Vec<Id>> = vec![Vec::new(); parts];
        for &id in &f.live {
            v[part[id]].push(id);
        }
        v
    };
    for &id in by_part.iter().flatten() {
        while current < part[id] {
            current += 1;
            for k in std::mem::take(&mut release[current]) {
                free.push(Reverse(k));
            }
        }
        if carried[id] && carries(&nodes[id]) && w[id] == NONE {
            let k = take(&mut free, &mut size);
            w[id] = k;
            // Free for the part after the last reader (never, for the outputs).
            if last[id] < end {
                release[last[id] + 1].push(k);
            }
        }
    }
    let mut leaf_slot = Vec::new();
    for &id in &stored_last {
        leaf_slot.push((id, take(&mut free, &mut size)));
    }
    // How the caller spells a value it reads after the parts.
    let after = |id: Id| -> String {
        match leaf_slot.iter().find(|(x, _)| *x == id) {
            Some((_, k)) => format!("w[{k}]"),
            None if matches!(nodes[id], Node::Lit(_)) => {
                let bits = match nodes[id] {
                    Node::Lit(b) => b,
                    _ => 0,
                };
                (sp.lit)(f64::from_bits(bits))
            }
            None => format!("w[{}]", w[id]),
        }
    };
    // The parts, one after the other.
    let mut out_parts: Vec<Part> = Vec::with_capacity(parts);
    for (p, live) in by_part.iter().enumerate() {
        // This part's slots: freed after their last reader here (a value read later is in `w`).
        let mut last_here: Vec<Option<usize>> = vec![None; len];
        for (pos, &id) in live.iter().enumerate() {
            for a in nodes[id].operands() {
                if part[a] == p {
                    last_here[a] = Some(pos);
                }
            }
        }
        let mut slot = vec![0u32; len];
        let mut free_slots: BinaryHeap<Reverse<u32>> = BinaryHeap::new();
        let mut slots = 0u32;
        for (pos, &id) in live.iter().enumerate() {
            if !is_op(&nodes[id]) {
                continue;
            }
            for x in nodes[id].operands() {
                if part[x] == p && last_here[x] == Some(pos) && is_op(&nodes[x]) {
                    free_slots.push(Reverse(slot[x]));
                }
            }
            slot[id] = match free_slots.pop() {
                Some(Reverse(s)) => s,
                None => {
                    slots += 1;
                    slots - 1
                }
            };
            if last_here[id].is_none() {
                free_slots.push(Reverse(slot[id]));
            }
        }
        let names = Names {
            dag: &f.dag,
            sp,
            slot,
            tight: true,
        };
        let mut s = String::new();
        let mut info = Part {
            text: String::new(),
            q: false,
            u: false,
            tau: false,
            udot: false,
            lambda: false,
            k: false,
        };
        let indent = st.compact.as_ref().map_or("    ", |c| c.indent);
        if slots > 0 {
            let declare = st.compact.as_ref().map_or("    double ", |c| c.declare);
            let mut line = declare.to_string();
            for k in 0..slots {
                let item = format!("t{k}{}", if k + 1 < slots { "," } else { ";" });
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
        let mut loaded: BTreeSet<Node> = BTreeSet::new();
        let mut set_both = BTreeSet::new();
        let line = |s: &mut String, target: &str, e: &str| {
            s.push_str(st.open);
            s.push_str(target);
            s.push_str(" = ");
            s.push_str(e);
            s.push_str(st.close);
            s.push('\n');
        };
        // A leaf argument read here: loaded once, where first needed.
        let mut load = |s: &mut String, info: &mut Part, n: &Node| {
            let (target, e) = match *n {
                Node::Coord(i) => (format!("q{i}"), (st.element)("q", i)),
                Node::Rate(i) => (format!("u{i}"), (st.element)("u", i)),
                Node::Input(i) => (format!("tau{i}"), (st.element)("tau", i)),
                Node::Accel(i) => (format!("a{i}"), (st.element)("udot", i)),
                Node::Multiplier(i) => (format!("lambda{i}"), (st.element)("lambda", i)),
                Node::Const(_) => {
                    info.k = true;
                    return;
                }
                _ => return,
            };
            if loaded.insert(n.clone()) {
                match n {
                    Node::Coord(_) => info.q = true,
                    Node::Rate(_) => info.u = true,
                    Node::Input(_) => info.tau = true,
                    Node::Accel(_) => info.udot = true,
                    _ => info.lambda = true,
                }
                line(s, &target, &e);
            }
        };
        // An operand: `w[k]` where it was defined in an earlier part.
        let operand = |id: Id| -> Option<String> {
            (part[id] != p && carried[id]).then(|| format!("w[{}]", w[id]))
        };
        for &id in live {
            let node = &nodes[id];
            match *node {
                Node::Sin(i) | Node::Cos(i) => {
                    if part[id] != p {
                        continue;
                    }
                    load(&mut s, &mut info, &Node::Coord(i));
                    if let (Some(sc), true) = (st.sincos, both(i)) {
                        if set_both.insert(i) {
                            s.push_str(&sc(i));
                            for &tid in trig_ids.get(&i).into_iter().flatten() {
                                if carried[tid] {
                                    let _ =
                                        writeln!(s, "{indent}w[{}]={};", w[tid], names.name(tid));
                                }
                            }
                        }
                        continue;
                    }
                    let (target, e) = match node {
                        Node::Sin(_) => (format!("s{i}"), format!("{}(q{i})", st.sin)),
                        _ => (format!("c{i}"), format!("{}(q{i})", st.cos)),
                    };
                    line(&mut s, &target, &e);
                    if carried[id] {
                        let _ = writeln!(s, "{indent}w[{}]={target};", w[id]);
                    }
                    continue;
                }
                _ if !is_op(node) => {
                    load(&mut s, &mut info, node);
                    continue;
                }
                _ => {}
            }
            for a in node.operands() {
                if part[a] != p || !carries(&nodes[a]) {
                    load(&mut s, &mut info, &nodes[a].clone());
                }
            }
            let checked = match (node, st.guard) {
                (Node::Inv(a) | Node::Sqrt(a), Some(g)) => {
                    Some(g(node, &names.name(id), &after(*a)))
                }
                _ => None,
            };
            if let Some((before, _)) = &checked {
                s.push_str(before);
            }
            s.push_str(indent);
            names.push_name(&mut s, id);
            s.push('=');
            // The right-hand side, each operand from `w` where an earlier part defined it.
            names.push_rhs_with(&mut s, id, &|s, a| match operand(a) {
                Some(c) => s.push_str(&c),
                None => names.push_operand(s, a),
            });
            s.push_str(st.close);
            s.push('\n');
            if let Some((_, after)) = &checked {
                s.push_str(after);
            }
            if carried[id] {
                let _ = writeln!(s, "{indent}w[{}]={};", w[id], names.name(id));
            }
        }
        if p + 1 == parts {
            for &(id, k) in &leaf_slot {
                load(&mut s, &mut info, &nodes[id].clone());
                let _ = writeln!(s, "{indent}w[{k}]={};", names.name(id));
            }
        }
        info.text = s;
        out_parts.push(info);
    }
    let outs = f
        .roots
        .iter()
        .map(|r| r.map_or_else(|| (sp.lit)(0.0), after))
        .collect();
    Pieces {
        parts: out_parts,
        outs,
        carried: size,
    }
}
