//! A body cut into parts, each to be a function of its own (C: gcc's register allocation grows
//! faster than the function it allocates; `c.rs`'s `SPLIT_ABOVE`). The values that cross a cut
//! are carried in an array `w` the caller owns.

use std::cmp::Reverse;
use std::collections::{BTreeSet, BinaryHeap, HashMap};
use std::fmt::Write;

use super::{allocate, declare, is_op, Names, Spelling, Statements};
use crate::dag::{Id, Node};
use crate::plan::Function;

/// A body in parts of at most so many operations.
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
#[derive(Default)]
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

/// Not live, or not read.
const NONE: usize = usize::MAX;

/// [`super::body`] in parts of at most `ops` operations, the values that cross a part carried
/// in `w` (spelled `w[k]`); [`Statements::compact`] style (which it requires), each part's
/// slots its own. A guard must put nothing in the parts (a part cannot return the caller's
/// error): it is given the spelling of its argument after the parts, for the caller's check.
pub fn pieces(f: &Function, sp: &Spelling<'_>, st: &Statements<'_>, ops: usize) -> Pieces {
    let cuts = Cuts::new(f, st, ops);
    let parts = (0..cuts.by_part.len())
        .map(|p| cuts.print(f, sp, st, p))
        .collect();
    let outs = f
        .roots
        .iter()
        .map(|r| r.map_or_else(|| (sp.lit)(0.0), |id| cuts.after(f, sp, id)))
        .collect();
    Pieces {
        parts,
        outs,
        carried: cuts.size,
    }
}

/// Where the schedule is cut, and what crosses a cut.
struct Cuts {
    /// The part of each live node's definition (a sin and cos set at once: the first's).
    part: Vec<usize>,
    /// The nodes of each part in schedule order.
    by_part: Vec<Vec<Id>>,
    /// Whether an operation's or a sin's or cos's value is stored in `w`: read in another
    /// part, or after the parts.
    carried: Vec<bool>,
    /// Its slot in `w`.
    w: Vec<usize>,
    /// The leaves other than literals that the caller reads after the parts, stored by the
    /// last part, and their slots.
    leaves: Vec<(Id, usize)>,
    /// The length of `w`.
    size: usize,
}

/// A value held in `w` across a cut (and a slot for it).
fn crosses(n: &Node) -> bool {
    is_op(n) || matches!(n, Node::Sin(_) | Node::Cos(_))
}

impl Cuts {
    fn new(f: &Function, st: &Statements<'_>, ops: usize) -> Cuts {
        let nodes = &f.dag.nodes;
        let len = nodes.len();
        let mut part = vec![NONE; len];
        let mut angle_part: HashMap<usize, usize> = HashMap::new();
        let mut count = 0usize;
        for &id in &f.live {
            let p = count / ops.max(1);
            part[id] = match nodes[id] {
                Node::Sin(i) | Node::Cos(i) if st.both(f, i) => *angle_part.entry(i).or_insert(p),
                _ => p,
            };
            if is_op(&nodes[id]) {
                count += 1;
            }
        }
        let parts = f.live.iter().map(|&id| part[id] + 1).max().unwrap_or(1);
        let mut by_part: Vec<Vec<Id>> = vec![Vec::new(); parts];
        for &id in &f.live {
            by_part[part[id]].push(id);
        }
        // The last part that reads each value; `end` for what the caller reads after them.
        let end = parts;
        let mut last = vec![NONE; len];
        let mut carried = vec![false; len];
        for &id in &f.live {
            for a in nodes[id].operands() {
                if crosses(&nodes[a]) && part[a] != part[id] {
                    carried[a] = true;
                }
                last[a] = match last[a] {
                    NONE => part[id],
                    l => l.max(part[id]),
                };
            }
        }
        // After the parts the caller reads the outputs and the guarded arguments (its checks).
        let guarded = f
            .live
            .iter()
            .filter_map(|&id| match (&nodes[id], st.guard) {
                (Node::Inv(a) | Node::Sqrt(a), Some(_)) => Some(*a),
                _ => None,
            });
        let read_after: Vec<Id> = f.roots.iter().flatten().copied().chain(guarded).collect();
        let mut leaves_after: Vec<Id> = Vec::new();
        for &id in &read_after {
            if crosses(&nodes[id]) {
                carried[id] = true;
            } else if !matches!(nodes[id], Node::Lit(_)) && !leaves_after.contains(&id) {
                leaves_after.push(id);
            }
            last[id] = end;
        }
        // Slots of `w`: taken at a value's definition, free from the part after its last
        // reader (never, for what the caller reads).
        let mut w = vec![NONE; len];
        let mut free: BinaryHeap<Reverse<usize>> = BinaryHeap::new();
        let mut release: Vec<Vec<usize>> = vec![Vec::new(); end + 1];
        let mut size = 0usize;
        let mut take = |free: &mut BinaryHeap<Reverse<usize>>| match free.pop() {
            Some(Reverse(k)) => k,
            None => {
                size += 1;
                size - 1
            }
        };
        let mut current = 0usize;
        for &id in by_part.iter().flatten() {
            while current < part[id] {
                current += 1;
                free.extend(
                    std::mem::take(&mut release[current])
                        .into_iter()
                        .map(Reverse),
                );
            }
            if carried[id] && crosses(&nodes[id]) && w[id] == NONE {
                let k = take(&mut free);
                w[id] = k;
                if last[id] < end {
                    release[last[id] + 1].push(k);
                }
            }
        }
        let leaves = leaves_after
            .into_iter()
            .map(|id| (id, take(&mut free)))
            .collect();
        Cuts {
            part,
            by_part,
            carried,
            w,
            leaves,
            size,
        }
    }

    /// How the caller spells a value it reads after the parts.
    fn after(&self, f: &Function, sp: &Spelling<'_>, id: Id) -> String {
        match (self.leaves.iter().find(|(x, _)| *x == id), &f.dag.nodes[id]) {
            (Some((_, k)), _) => format!("w[{k}]"),
            (None, Node::Lit(bits)) => (sp.lit)(f64::from_bits(*bits)),
            (None, _) => format!("w[{}]", self.w[id]),
        }
    }

    /// Part `p`'s body: its slots (freed after their last reader in it: a value read later is
    /// in `w`), each argument loaded where the part first needs it, the stores into `w`.
    fn print(&self, f: &Function, sp: &Spelling<'_>, st: &Statements<'_>, p: usize) -> Part {
        let nodes = &f.dag.nodes;
        let live = &self.by_part[p];
        let mut last_here: Vec<Option<usize>> = vec![None; nodes.len()];
        for (pos, &id) in live.iter().enumerate() {
            for a in nodes[id].operands() {
                if self.part[a] == p {
                    last_here[a] = Some(pos);
                }
            }
        }
        let (slot, slots) = allocate(nodes, live, &last_here);
        let names = Names {
            dag: &f.dag,
            sp,
            slot,
            tight: true,
        };
        let (indent, decl) = st
            .compact
            .as_ref()
            .map_or(("    ", "    double "), |c| (c.indent, c.declare));
        let mut info = Part::default();
        let mut s = String::new();
        declare(&mut s, decl, slots);
        let mut loaded: BTreeSet<Node> = BTreeSet::new();
        let mut set_both = BTreeSet::new();
        // A leaf argument read here: loaded once, where first needed.
        let mut load = |s: &mut String, info: &mut Part, n: &Node| {
            let (target, e, reads) = match *n {
                Node::Coord(i) => (format!("q{i}"), (st.element)("q", i), &mut info.q),
                Node::Rate(i) => (format!("u{i}"), (st.element)("u", i), &mut info.u),
                Node::Input(i) => (format!("tau{i}"), (st.element)("tau", i), &mut info.tau),
                Node::Accel(i) => (format!("a{i}"), (st.element)("udot", i), &mut info.udot),
                Node::Multiplier(i) => {
                    let e = (st.element)("lambda", i);
                    (format!("lambda{i}"), e, &mut info.lambda)
                }
                Node::Const(_) => {
                    info.k = true;
                    return;
                }
                _ => return,
            };
            if loaded.insert(n.clone()) {
                *reads = true;
                st.line(s, &target, &e);
            }
        };
        let store = |s: &mut String, id: Id, value: &str| {
            if self.carried[id] {
                let _ = writeln!(s, "{indent}w[{}]={value};", self.w[id]);
            }
        };
        for &id in live {
            let node = &nodes[id];
            match *node {
                Node::Sin(i) | Node::Cos(i) => {
                    load(&mut s, &mut info, &Node::Coord(i));
                    if let (Some(sc), true) = (st.sincos, st.both(f, i)) {
                        if set_both.insert(i) {
                            s.push_str(&sc(i));
                            for &t in f.live.iter().filter(|&&t| trig_of(&nodes[t]) == Some(i)) {
                                store(&mut s, t, &names.name(t));
                            }
                        }
                        continue;
                    }
                    let (target, e) = match node {
                        Node::Sin(_) => (format!("s{i}"), format!("{}(q{i})", st.sin)),
                        _ => (format!("c{i}"), format!("{}(q{i})", st.cos)),
                    };
                    st.line(&mut s, &target, &e);
                    store(&mut s, id, &target);
                    continue;
                }
                _ if !is_op(node) => {
                    load(&mut s, &mut info, node);
                    continue;
                }
                _ => {}
            }
            for a in node.operands() {
                if self.part[a] != p || !crosses(&nodes[a]) {
                    load(&mut s, &mut info, &nodes[a]);
                }
            }
            let checked = match (node, st.guard) {
                (Node::Inv(a) | Node::Sqrt(a), Some(g)) => {
                    Some(g(node, &names.name(id), &self.after(f, sp, *a)))
                }
                _ => None,
            };
            if let Some((before, _)) = &checked {
                s.push_str(before);
            }
            s.push_str(indent);
            names.push_name(&mut s, id);
            s.push('=');
            // Each operand from `w` where an earlier part defined it.
            names.push_rhs_with(&mut s, id, &|s, a| {
                if self.part[a] != p && self.carried[a] {
                    let _ = write!(s, "w[{}]", self.w[a]);
                } else {
                    names.push_operand(s, a);
                }
            });
            s.push_str(st.close);
            s.push('\n');
            if let Some((_, after)) = &checked {
                s.push_str(after);
            }
            store(&mut s, id, &names.name(id));
        }
        if p + 1 == self.by_part.len() {
            for &(id, k) in &self.leaves {
                load(&mut s, &mut info, &nodes[id]);
                let _ = writeln!(s, "{indent}w[{k}]={};", names.name(id));
            }
        }
        info.text = s;
        info
    }
}

/// The angle of a sin or cos node.
fn trig_of(n: &Node) -> Option<usize> {
    match *n {
        Node::Sin(i) | Node::Cos(i) => Some(i),
        _ => None,
    }
}
