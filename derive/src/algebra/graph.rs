//! A hash-consed expression graph: the structured form of a derivation.
//!
//! Expanding every equation into sums of products of sines and cosines makes the cost grow
//! exponentially with the depth of a chain (`cos(b1 + … + bk)` alone has `2^(k-1)` terms). Here
//! an expression is a node whose children are shared: a frame's rotation is built once from its
//! parent's, derivatives are taken node by node (memoized, so `d/dt` of a frame reuses `d/dt`
//! of its parent), and equal subexpressions are one node. Nothing is expanded, and nothing here
//! needs the CAS. Leaves are the [`Var`]s of the polynomial IR, so that a graph can be evaluated
//! at the same points as a [`Poly`] and turned into code by the same printers.

use std::collections::{BTreeMap, HashMap};

/// Hash maps keyed by nodes and ids: a fast hash with a fixed seed (SipHash's DoS resistance
/// buys nothing here, and its cost was a fifth of a large robot's derivation).
pub(crate) type FastMap<K, V> = HashMap<K, V, foldhash::fast::FixedState>;

/// The polynomials of constant nodes found so far (see [`Graph::constant_poly_in`]).
#[derive(Default)]
pub struct PolyMemo(FastMap<Id, Poly>);
type FastSet<K> = std::collections::HashSet<K, foldhash::fast::FixedState>;

use crate::error::Error;
use crate::ir::{Monomial, Poly, Rational, Var};

/// Index of a node; children always have smaller ids than their parents.
pub type Id = u32;

/// A number, a variable, or an operation on earlier nodes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Node {
    /// A number, by its place in the graph's table of numbers ([`Graph::number`]): a node
    /// stays 24 bytes while numbers are 128-bit rationals.
    Num(u32),
    Var(Var),
    Add(Id, Id),
    Mul(Id, Id),
    Neg(Id),
    /// `1 / a` of a state expression (a contact point's normalization), never constant.
    Inv(Id),
    /// `√a` of a state expression, never constant.
    Sqrt(Id),
}

/// Two writes per node (its kind with its first operand, its second): nodes are interned by
/// the million.
impl std::hash::Hash for Node {
    fn hash<H: std::hash::Hasher>(&self, state: &mut H) {
        let (kind, a, b) = match *self {
            Node::Num(k) => (0u64, u64::from(k), 0),
            Node::Var(v) => (1, v.code(), 0),
            Node::Add(a, b) => (2, u64::from(a), u64::from(b)),
            Node::Mul(a, b) => (3, u64::from(a), u64::from(b)),
            Node::Neg(a) => (4, u64::from(a), 0),
            Node::Inv(a) => (5, u64::from(a), 0),
            Node::Sqrt(a) => (6, u64::from(a), 0),
        };
        state.write_u64(a.rotate_left(3) ^ kind);
        state.write_u64(b);
    }
}

/// The arithmetic a graph can be evaluated in (f64, dual numbers for exact derivatives).
pub trait Arith: Copy {
    fn from_rational(r: Rational) -> Self;
    fn add(self, o: Self) -> Self;
    fn mul(self, o: Self) -> Self;
    fn neg(self) -> Self;
    fn inv(self) -> Self;
    fn sqrt(self) -> Self;
}

impl Arith for f64 {
    fn from_rational(r: Rational) -> f64 {
        r.to_f64()
    }
    fn add(self, o: f64) -> f64 {
        self + o
    }
    fn mul(self, o: f64) -> f64 {
        self * o
    }
    fn neg(self) -> f64 {
        -self
    }
    fn inv(self) -> f64 {
        1.0 / self
    }
    fn sqrt(self) -> f64 {
        f64::sqrt(self)
    }
}

/// The children of a node.
pub fn children(n: Node) -> impl Iterator<Item = Id> {
    let (a, b) = match n {
        Node::Add(a, b) | Node::Mul(a, b) => (Some(a), Some(b)),
        Node::Neg(a) | Node::Inv(a) | Node::Sqrt(a) => (Some(a), None),
        Node::Num(_) | Node::Var(_) => (None, None),
    };
    a.into_iter().chain(b)
}

/// From this many roots on, [`Graph::reachable`] marks a bit per node instead of hashing.
const DENSE_ROOTS: usize = 16;

/// A variable's bit in a node's dependency mask: coordinates (their sin and cos too) and
/// speeds one bit each modulo 48, accelerations modulo 24, everything else in eight shared
/// bits. Shared bits only make a mask say "may depend" more often, never wrongly "does not".
fn dependency_bit(v: Var) -> u128 {
    let bit = match v {
        Var::Sin(i) | Var::Cos(i) | Var::Coord(i) => i % 48,
        Var::Rate(i) => 48 + i % 48,
        Var::Accel(i) => 96 + i % 24,
        Var::Param(i) | Var::SinP(i) | Var::CosP(i) | Var::InvP(i) => 120 + i % 4,
        Var::Input(i) | Var::Extra(i) | Var::Multiplier(i) | Var::Pose(i) => 124 + i % 4,
    };
    1 << bit
}

/// The variables whose derivative along `d` is not zero, as a dependency mask: time moves the
/// coordinates and speeds (and reaches the accelerations, an error).
fn derivative_mask(d: D) -> u128 {
    match d {
        D::Partial(v) => dependency_bit(v),
        D::Time => (1 << 120) - 1,
    }
}

/// What to differentiate by: one variable (a coordinate through its sin and cos), or time
/// along the motion (`q̇ = u`, `u̇` = the accelerations).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum D {
    Partial(Var),
    Time,
}

/// The node arena. Building the same expression twice gives the same id.
#[derive(Clone, Default)]
pub struct Graph {
    nodes: Vec<Node>,
    /// The numbers that `Node::Num` points into, each once.
    numbers: Vec<Rational>,
    number_index: FastMap<Rational, u32>,
    /// The ids of the nodes, found by a node's hash (the node itself is `nodes[id]`).
    index: hashbrown::HashTable<Id>,
    hasher: foldhash::fast::FixedState,
    /// Whether a node depends on parameters (and numbers) only.
    constant: Vec<bool>,
    /// Which variables a node may depend on, as a [`dependency_bit`] mask: a derivative or a
    /// substitution skips the subgraphs that cannot hold its variable (in a tree, the nodes
    /// of a joint's ancestors do not hold its coordinate).
    deps: Vec<u128>,
    /// Whether a division or square root of a state expression is reachable from a node.
    divides: Vec<bool>,
    /// Derivatives taken, per variable: node → its derivative.
    memo: FastMap<D, FastMap<Id, Id>>,
    /// Set when a node past [`MAX_NODES`] was asked for: the graph is then unusable, and
    /// [`Graph::check_size`] says so.
    full: bool,
}

/// The most nodes one derivation's graph holds (some 7 GB; a 32-link chain needs a fraction):
/// beyond, the derivation stops with this limit named instead of exhausting memory.
pub const MAX_NODES: usize = 100_000_000;

impl std::fmt::Debug for Graph {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Graph({} nodes)", self.nodes.len())
    }
}

fn overflow() -> Error {
    Error::Derivation("coefficient overflow in the expression graph".into())
}

impl Graph {
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// `Err` naming the limit once the graph has outgrown [`MAX_NODES`].
    pub fn check_size(&self, stage: &str) -> Result<(), Error> {
        if self.full {
            return Err(Error::Derivation(format!(
                "{stage}: the expression graph outgrew its limit of {MAX_NODES} nodes (the model is too large to derive here)"
            )));
        }
        Ok(())
    }

    pub fn node(&self, id: Id) -> Node {
        self.nodes[id as usize]
    }

    /// Whether `id` holds parameters and numbers only (a constant of the generated code).
    pub fn is_constant(&self, id: Id) -> bool {
        self.constant[id as usize]
    }

    fn intern(&mut self, n: Node) -> Id {
        use std::hash::BuildHasher;
        let hash = self.hasher.hash_one(n);
        let nodes = &self.nodes;
        if let Some(&id) = self.index.find(hash, |&id| nodes[id as usize] == n) {
            return id;
        }
        let constant = match n {
            Node::Num(_) => true,
            Node::Var(v) => v.is_parameter(),
            Node::Add(a, b) | Node::Mul(a, b) => self.is_constant(a) && self.is_constant(b),
            Node::Neg(a) => self.is_constant(a),
            Node::Inv(_) | Node::Sqrt(_) => false,
        };
        if self.nodes.len() >= MAX_NODES {
            self.full = true;
            return 0;
        }
        let deps = match n {
            Node::Num(_) => 0,
            Node::Var(v) => dependency_bit(v),
            Node::Add(a, b) | Node::Mul(a, b) => self.deps[a as usize] | self.deps[b as usize],
            Node::Neg(a) | Node::Inv(a) | Node::Sqrt(a) => self.deps[a as usize],
        };
        let divides = match n {
            Node::Num(_) | Node::Var(_) => false,
            Node::Inv(_) | Node::Sqrt(_) => true,
            Node::Add(a, b) | Node::Mul(a, b) => {
                self.divides[a as usize] || self.divides[b as usize]
            }
            Node::Neg(a) => self.divides[a as usize],
        };
        let id = self.nodes.len() as Id;
        self.nodes.push(n);
        self.constant.push(constant);
        self.deps.push(deps);
        self.divides.push(divides);
        let (nodes, hasher) = (&self.nodes, &self.hasher);
        self.index
            .insert_unique(hash, id, |&id| hasher.hash_one(nodes[id as usize]));
        id
    }

    pub fn num(&mut self, r: Rational) -> Id {
        let next = self.numbers.len() as u32;
        let k = *self.number_index.entry(r).or_insert(next);
        if k == next {
            self.numbers.push(r);
        }
        self.intern(Node::Num(k))
    }

    /// The number a `Node::Num(k)` stands for.
    pub fn number(&self, k: u32) -> Rational {
        self.numbers[k as usize]
    }

    pub fn int(&mut self, n: i64) -> Id {
        self.num(Rational::integer(n))
    }

    pub fn zero(&mut self) -> Id {
        self.int(0)
    }

    pub fn one(&mut self) -> Id {
        self.int(1)
    }

    pub fn var(&mut self, v: Var) -> Id {
        self.intern(Node::Var(v))
    }

    fn as_num(&self, id: Id) -> Option<Rational> {
        match self.node(id) {
            Node::Num(k) => Some(self.number(k)),
            _ => None,
        }
    }

    pub fn is_zero(&self, id: Id) -> bool {
        self.as_num(id).is_some_and(Rational::is_zero)
    }

    pub fn add(&mut self, a: Id, b: Id) -> Id {
        if self.is_zero(a) {
            return b;
        }
        if self.is_zero(b) {
            return a;
        }
        if let (Some(x), Some(y)) = (self.as_num(a), self.as_num(b)) {
            if let Some(s) = x.checked_add(y) {
                return self.num(s);
            }
        }
        // x + (−x) = 0, and (−x) + (−y) = −(x + y), so that signs meet and cancel.
        match (self.node(a), self.node(b)) {
            (Node::Neg(x), _) if x == b => return self.zero(),
            (_, Node::Neg(y)) if y == a => return self.zero(),
            (Node::Neg(x), Node::Neg(y)) => {
                let s = self.add(x, y);
                return self.neg(s);
            }
            _ => {}
        }
        self.intern(Node::Add(a.min(b), a.max(b)))
    }

    pub fn sub(&mut self, a: Id, b: Id) -> Id {
        let nb = self.neg(b);
        self.add(a, nb)
    }

    pub fn neg(&mut self, a: Id) -> Id {
        match self.node(a) {
            Node::Num(k) => self.num(-self.number(k)),
            Node::Neg(x) => x,
            _ => self.intern(Node::Neg(a)),
        }
    }

    pub fn mul(&mut self, a: Id, b: Id) -> Id {
        if self.is_zero(a) || self.is_zero(b) {
            return self.zero();
        }
        match (self.as_num(a), self.as_num(b)) {
            (Some(x), Some(y)) => {
                if let Some(p) = x.checked_mul(y) {
                    return self.num(p);
                }
            }
            (Some(x), None) if x == Rational::ONE => return b,
            (None, Some(y)) if y == Rational::ONE => return a,
            (Some(x), None) if x == -Rational::ONE => return self.neg(b),
            (None, Some(y)) if y == -Rational::ONE => return self.neg(a),
            _ => {}
        }
        // Negations move outwards, where sums can cancel them.
        if let Node::Neg(x) = self.node(a) {
            let p = self.mul(x, b);
            return self.neg(p);
        }
        if let Node::Neg(y) = self.node(b) {
            let p = self.mul(a, y);
            return self.neg(p);
        }
        self.intern(Node::Mul(a.min(b), a.max(b)))
    }

    /// `1 / a`; an error for a zero number.
    pub fn inv(&mut self, a: Id) -> Result<Id, Error> {
        match self.node(a) {
            Node::Num(k) => Rational::new(self.number(k).den, self.number(k).num)
                .map(|x| self.num(x))
                .ok_or_else(|| Error::Derivation("division by zero".into())),
            Node::Inv(x) => Ok(x),
            Node::Neg(x) => {
                let i = self.inv(x)?;
                Ok(self.neg(i))
            }
            _ => Ok(self.intern(Node::Inv(a))),
        }
    }

    pub fn sqrt(&mut self, a: Id) -> Id {
        self.intern(Node::Sqrt(a))
    }

    /// `Σ a_i b_i`.
    pub fn dot(&mut self, a: &[Id], b: &[Id]) -> Id {
        let mut s = self.zero();
        for (&x, &y) in a.iter().zip(b) {
            let p = self.mul(x, y);
            s = self.add(s, p);
        }
        s
    }

    pub fn sum(&mut self, terms: impl IntoIterator<Item = Id>) -> Id {
        let mut s = self.zero();
        for t in terms {
            s = self.add(s, t);
        }
        s
    }

    /// The derivative of `root` (memoized across calls, so shared structure is differentiated
    /// once). `d/dt` of an acceleration is an error: the equations are of second order.
    pub fn derivative(&mut self, root: Id, d: D) -> Result<Id, Error> {
        // This variable's memo, taken out while the graph grows (its keys are plain ids).
        let mut memo = self.memo.remove(&d).unwrap_or_default();
        let out = self.derivative_with(root, d, &mut memo);
        self.memo.insert(d, memo);
        out
    }

    fn derivative_with(&mut self, root: Id, d: D, memo: &mut FastMap<Id, Id>) -> Result<Id, Error> {
        // Iterative post-order: chains are deep, recursion would overflow the stack.
        // A node whose mask misses d's variables has derivative zero: neither visited nor
        // remembered.
        let mask = derivative_mask(d);
        let zero = self.zero();
        let mut stack = vec![(root, false)];
        while let Some((id, ready)) = stack.pop() {
            if memo.contains_key(&id) {
                continue;
            }
            let node = self.node(id);
            let free = self.deps[id as usize] & mask == 0;
            if free || self.is_constant(id) && !matches!(d, D::Partial(v) if v.is_parameter()) {
                memo.insert(id, zero);
                continue;
            }
            if !ready {
                // Its children not yet differentiated go on the stack above it (no
                // allocation per node: this loop visits millions).
                let mark = stack.len();
                stack.push((id, true));
                let deps = &self.deps;
                stack.extend(
                    children(node)
                        .filter(|c| deps[*c as usize] & mask != 0 && !memo.contains_key(c))
                        .map(|c| (c, false)),
                );
                if stack.len() > mark + 1 {
                    continue;
                }
                stack.pop();
            }
            let deps = &self.deps;
            let get = |m: &FastMap<Id, Id>, c: Id| match deps[c as usize] & mask {
                0 => zero,
                _ => m[&c],
            };
            let out = match node {
                Node::Num(_) => self.zero(),
                Node::Var(v) => self.leaf_derivative(v, d)?,
                Node::Add(a, b) => {
                    let (da, db) = (get(memo, a), get(memo, b));
                    self.add(da, db)
                }
                Node::Neg(a) => {
                    let da = get(memo, a);
                    self.neg(da)
                }
                Node::Mul(a, b) => {
                    let (da, db) = (get(memo, a), get(memo, b));
                    let x = self.mul(da, b);
                    let y = self.mul(a, db);
                    self.add(x, y)
                }
                // d(1/a) = −da / a², d√a = da / (2√a)
                Node::Inv(a) => {
                    let da = get(memo, a);
                    let sq = self.mul(id, id);
                    let p = self.mul(da, sq);
                    self.neg(p)
                }
                Node::Sqrt(a) => {
                    let da = get(memo, a);
                    let i = self.inv(id)?;
                    let half = self.num(Rational { num: 1, den: 2 });
                    let p = self.mul(da, i);
                    self.mul(half, p)
                }
            };
            memo.insert(id, out);
        }
        Ok(memo[&root])
    }

    fn leaf_derivative(&mut self, v: Var, d: D) -> Result<Id, Error> {
        Ok(match (d, v) {
            (D::Partial(Var::Coord(i)), Var::Sin(j)) if i == j => self.var(Var::Cos(i)),
            (D::Partial(Var::Coord(i)), Var::Cos(j)) if i == j => {
                let s = self.var(Var::Sin(i));
                self.neg(s)
            }
            (D::Partial(w), v) if w == v => self.one(),
            (D::Partial(_), _) => self.zero(),
            (D::Time, Var::Sin(i)) => {
                let (c, u) = (self.var(Var::Cos(i)), self.var(Var::Rate(i)));
                self.mul(c, u)
            }
            (D::Time, Var::Cos(i)) => {
                let (s, u) = (self.var(Var::Sin(i)), self.var(Var::Rate(i)));
                let p = self.mul(s, u);
                self.neg(p)
            }
            (D::Time, Var::Coord(i)) => self.var(Var::Rate(i)),
            (D::Time, Var::Rate(i)) => self.var(Var::Accel(i)),
            (D::Time, Var::Accel(_)) => {
                return Err(Error::Derivation(
                    "d/dt of an acceleration: the equations must be of second order".into(),
                ))
            }
            (D::Time, _) => self.zero(),
        })
    }

    pub fn dt(&mut self, id: Id) -> Result<Id, Error> {
        self.derivative(id, D::Time)
    }

    pub fn partial(&mut self, id: Id, v: Var) -> Result<Id, Error> {
        self.derivative(id, D::Partial(v))
    }

    /// `root` with variables replaced by expressions (memoized within the call).
    pub fn substitute(&mut self, roots: &[Id], map: &HashMap<Var, Id>) -> Vec<Id> {
        let mut done: FastMap<Id, Id> = FastMap::default();
        let mut out = Vec::with_capacity(roots.len());
        // A node whose mask misses every substituted variable stays itself.
        let mask = map.keys().fold(0, |m, &v| m | dependency_bit(v));
        for &root in roots {
            let mut stack = vec![(root, false)];
            while let Some((id, ready)) = stack.pop() {
                if done.contains_key(&id) {
                    continue;
                }
                let node = self.node(id);
                if self.is_constant(id) || self.deps[id as usize] & mask == 0 {
                    done.insert(id, id);
                    continue;
                }
                if !ready && children(node).any(|c| !done.contains_key(&c)) {
                    stack.push((id, true));
                    stack.extend(children(node).map(|c| (c, false)));
                    continue;
                }
                let r = match node {
                    Node::Num(_) => id,
                    Node::Var(v) => map.get(&v).copied().unwrap_or(id),
                    Node::Add(a, b) => self.add(done[&a], done[&b]),
                    Node::Mul(a, b) => self.mul(done[&a], done[&b]),
                    Node::Neg(a) => self.neg(done[&a]),
                    // A substitution cannot make a state expression a zero number here
                    // (only speeds and accelerations are substituted).
                    Node::Inv(a) => self.inv(done[&a]).unwrap_or(id),
                    Node::Sqrt(a) => self.sqrt(done[&a]),
                };
                done.insert(id, r);
            }
            out.push(done[&root]);
        }
        out
    }

    /// The nodes reachable from `roots`, children first.
    pub fn reachable(&self, roots: &[Id]) -> Vec<Id> {
        // In time proportional to what is reached, not to the graph: each hoisted constant
        // of a large robot is a small subgraph of a big graph. Ids ascend children first.
        // Many roots (a function's outputs, an identity test's pairs) reach much of the
        // graph: then a bit per node beats hashing.
        if roots.len() >= DENSE_ROOTS {
            return self.reachable_dense(roots);
        }
        let mut seen: FastSet<Id> = FastSet::default();
        let mut stack: Vec<Id> = roots.to_vec();
        while let Some(id) = stack.pop() {
            if seen.insert(id) {
                stack.extend(children(self.node(id)));
            }
        }
        let mut out: Vec<Id> = seen.into_iter().collect();
        out.sort_unstable();
        out
    }

    /// [`Graph::reachable`] with a bit per node of the graph.
    fn reachable_dense(&self, roots: &[Id]) -> Vec<Id> {
        let mut seen = vec![0u64; self.nodes.len() / 64 + 1];
        let mut stack: Vec<Id> = roots.to_vec();
        while let Some(id) = stack.pop() {
            let (w, b) = (id as usize / 64, id % 64);
            if seen[w] & (1 << b) == 0 {
                seen[w] |= 1 << b;
                stack.extend(children(self.node(id)));
            }
        }
        let mut out = Vec::new();
        for (w, &bits) in seen.iter().enumerate() {
            let mut rest = bits;
            while rest != 0 {
                out.push((w * 64) as Id + rest.trailing_zeros());
                rest &= rest - 1;
            }
        }
        out
    }

    /// Evaluates `roots` in any arithmetic, with `leaf` giving each variable's value (once;
    /// [`Graph::program`] for repeated evaluation).
    pub fn eval<T: Arith>(&self, roots: &[Id], leaf: impl FnMut(Var) -> T) -> Vec<T> {
        self.program(roots).eval(leaf, &mut Vec::new())
    }

    /// The nodes reachable from `roots` as a compact program, for repeated evaluation.
    pub fn program(&self, roots: &[Id]) -> Program {
        let live = self.reachable(roots);
        let mut slot: FastMap<Id, u32> =
            FastMap::with_capacity_and_hasher(live.len(), Default::default());
        let mut code = Vec::with_capacity(live.len());
        for (k, &id) in live.iter().enumerate() {
            let s = |c: Id| slot[&c];
            code.push(match self.node(id) {
                Node::Num(k) => Node::Num(k),
                Node::Var(v) => Node::Var(v),
                Node::Add(a, b) => Node::Add(s(a), s(b)),
                Node::Mul(a, b) => Node::Mul(s(a), s(b)),
                Node::Neg(a) => Node::Neg(s(a)),
                Node::Inv(a) => Node::Inv(s(a)),
                Node::Sqrt(a) => Node::Sqrt(s(a)),
            });
            slot.insert(id, k as u32);
        }
        Program {
            code,
            numbers: self.numbers.clone(),
            roots: roots.iter().map(|r| slot[r]).collect(),
        }
    }

    /// Evaluates `roots` in floating point.
    pub fn eval_f64(&self, roots: &[Id], leaf: impl Fn(Var) -> f64) -> Vec<f64> {
        self.eval(roots, leaf)
    }

    /// Whether a division or square root of a state expression is reachable from `roots`.
    pub fn is_rational_or_algebraic(&self, roots: &[Id]) -> bool {
        roots.iter().any(|&id| self.divides[id as usize])
    }

    /// A constant node as a polynomial in the parameters (for the generated code's hoisted
    /// constants); `None` for a node that is not constant.
    pub fn constant_poly(&self, id: Id) -> Result<Option<Poly>, Error> {
        if !self.is_constant(id) {
            return Ok(None);
        }
        let mut polys: FastMap<Id, Poly> = FastMap::default();
        for n in self.reachable(&[id]) {
            let p = match self.node(n) {
                Node::Num(k) => Poly::constant(self.number(k)),
                Node::Var(v) => Poly::variable(v),
                Node::Add(a, b) => polys[&a].plus(&polys[&b]).ok_or_else(overflow)?,
                Node::Mul(a, b) => polys[&a].times(&polys[&b]).ok_or_else(overflow)?,
                Node::Neg(a) => polys[&a].scaled(-Rational::ONE).ok_or_else(overflow)?,
                Node::Inv(_) | Node::Sqrt(_) => return Ok(None),
            };
            polys.insert(n, p);
        }
        Ok(polys.remove(&id))
    }

    /// [`Graph::constant_poly`] through a memo of the polynomials already found (hoisted
    /// constants share parameter subexpressions, and every generated function meets them
    /// again): each constant node is expanded once per memo.
    pub fn constant_poly_in(&self, id: Id, memo: &mut PolyMemo) -> Result<Option<Poly>, Error> {
        if !self.is_constant(id) {
            return Ok(None);
        }
        // Iterative post-order that stops at the nodes already known.
        let mut stack = vec![(id, false)];
        while let Some((n, ready)) = stack.pop() {
            if memo.0.contains_key(&n) {
                continue;
            }
            let node = self.node(n);
            if !ready {
                let mark = stack.len();
                stack.push((n, true));
                stack.extend(
                    children(node)
                        .filter(|c| !memo.0.contains_key(c))
                        .map(|c| (c, false)),
                );
                if stack.len() > mark + 1 {
                    continue;
                }
                stack.pop();
            }
            let m = &memo.0;
            let p = match node {
                Node::Num(k) => Poly::constant(self.number(k)),
                Node::Var(v) => Poly::variable(v),
                Node::Add(a, b) => m[&a].plus(&m[&b]).ok_or_else(overflow)?,
                Node::Mul(a, b) => m[&a].times(&m[&b]).ok_or_else(overflow)?,
                Node::Neg(a) => m[&a].scaled(-Rational::ONE).ok_or_else(overflow)?,
                Node::Inv(_) | Node::Sqrt(_) => return Ok(None),
            };
            memo.0.insert(n, p);
        }
        Ok(memo.0.get(&id).cloned())
    }

    /// Builds a polynomial into the graph as generated code evaluates it: the parameter-only
    /// coefficient of each state monomial as one constant subgraph (hoisted by the code
    /// generator), the state part factored greedily (multivariate Horner, the variable in most
    /// terms first; ties: the first in variable order).
    pub fn horner(&mut self, p: &Poly) -> Result<Id, Error> {
        let mut groups: BTreeMap<Monomial, Poly> = BTreeMap::new();
        for (m, c) in &p.terms {
            let (params, state): (Monomial, Monomial) =
                m.iter().partition(|(v, _)| v.is_parameter());
            groups
                .entry(state)
                .or_default()
                .add_term(params, *c)
                .ok_or_else(overflow)?;
        }
        let terms: Vec<(Monomial, Id)> = groups
            .into_iter()
            .filter(|(_, k)| !k.is_zero())
            .map(|(m, k)| (m, self.poly(&k)))
            .collect();
        Ok(if terms.is_empty() {
            self.zero()
        } else {
            self.horner_terms(terms)
        })
    }

    fn horner_terms(&mut self, terms: Vec<(Monomial, Id)>) -> Id {
        let mut counts: BTreeMap<Var, usize> = BTreeMap::new();
        for (m, _) in &terms {
            for &(v, _) in m {
                *counts.entry(v).or_default() += 1;
            }
        }
        let best = counts.iter().max_by(|a, b| a.1.cmp(b.1).then(b.0.cmp(a.0)));
        match best {
            Some((&v, &n)) if n >= 2 => {
                let (with, without): (Vec<_>, Vec<_>) = terms
                    .into_iter()
                    .partition(|(m, _)| m.iter().any(|&(w, _)| w == v));
                let divided = with
                    .into_iter()
                    .map(|(m, k)| {
                        let m = m
                            .into_iter()
                            .filter_map(|(w, e)| match (w == v, e) {
                                (true, 1) => None,
                                (true, e) => Some((w, e - 1)),
                                _ => Some((w, e)),
                            })
                            .collect();
                        (m, k)
                    })
                    .collect();
                let inner = self.horner_terms(divided);
                let x = self.var(v);
                let prod = self.mul(inner, x);
                if without.is_empty() {
                    prod
                } else {
                    let rest = self.horner_terms(without);
                    self.add(prod, rest)
                }
            }
            _ => {
                let mut acc = self.zero();
                for (m, k) in terms {
                    let mut t = k;
                    let mut mono: Option<Id> = None;
                    for &(v, e) in &m {
                        let x = self.var(v);
                        for _ in 0..e {
                            mono = Some(match mono {
                                None => x,
                                Some(a) => self.mul(a, x),
                            });
                        }
                    }
                    if let Some(mono) = mono {
                        t = self.mul(t, mono);
                    }
                    acc = self.add(acc, t);
                }
                acc
            }
        }
    }

    /// Builds a polynomial into the graph (each monomial as a product; sums in term order).
    pub fn poly(&mut self, p: &Poly) -> Id {
        let mut s = self.zero();
        for (m, c) in &p.terms {
            let mut t = self.num(*c);
            for &(v, e) in m {
                let x = self.var(v);
                for _ in 0..e {
                    t = self.mul(t, x);
                }
            }
            s = self.add(s, t);
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equal_expressions_share_a_node_and_cancel() {
        let mut g = Graph::default();
        let (s, c) = (g.var(Var::Sin(0)), g.var(Var::Cos(0)));
        let a = g.mul(s, c);
        let b = g.mul(c, s);
        assert_eq!(a, b);
        let z = g.sub(a, b);
        assert!(g.is_zero(z));
    }

    #[test]
    fn time_derivative_applies_the_chain_rule() {
        let mut g = Graph::default();
        let (s, c) = (g.var(Var::Sin(0)), g.var(Var::Cos(1)));
        let f = g.mul(s, c);
        let df = g.dt(f).unwrap();
        let at = |v: Var| match v {
            Var::Sin(0) => 0.3f64.sin(),
            Var::Cos(0) => 0.3f64.cos(),
            Var::Sin(1) => 0.7f64.sin(),
            Var::Cos(1) => 0.7f64.cos(),
            Var::Rate(0) => 2.0,
            Var::Rate(1) => -1.5,
            _ => 0.0,
        };
        let got = g.eval_f64(&[df], at)[0];
        let want = 0.3f64.cos() * 2.0 * 0.7f64.cos() - 0.3f64.sin() * 0.7f64.sin() * -1.5;
        assert!((got - want).abs() < 1e-15, "{got} vs {want}");
        let acc = g.var(Var::Accel(0));
        assert!(g.dt(acc).is_err());
    }

    #[test]
    fn constants_become_parameter_polynomials() {
        let mut g = Graph::default();
        let (m, l) = (g.var(Var::Param(0)), g.var(Var::Param(1)));
        let two = g.int(2);
        let ml = g.mul(m, l);
        let e = g.add(ml, two);
        let e2 = g.mul(e, l);
        let p = g.constant_poly(e2).unwrap().unwrap();
        // (m l + 2) l = m l² + 2 l
        assert_eq!(p.terms.len(), 2);
        assert_eq!(
            p.terms[&vec![(Var::Param(0), 1), (Var::Param(1), 2)]],
            Rational::ONE
        );
        let s = g.var(Var::Sin(0));
        let e3 = g.mul(e2, s);
        assert!(g.constant_poly(e3).unwrap().is_none());
    }
}

/// An expression of a listing and its precedence (0 sum, 1 product, 2 atom).
pub type Spelled = (String, u8);

/// How a straight-line listing of graph nodes ([`Graph::listing`]) is spelled: plain text
/// for the derivation's text outputs, LaTeX for the equations documents. An expression comes
/// with its precedence: 0 sum, 1 product, 2 atom.
pub struct Spelling<'a> {
    pub num: &'a dyn Fn(Rational) -> Spelled,
    pub var: &'a dyn Fn(Var) -> String,
    /// Between the factors of a product.
    pub times: &'a str,
    /// Parentheses around a lower-precedence operand.
    pub group: &'a dyn Fn(&str) -> String,
    pub inv: &'a dyn Fn(&Spelled) -> Spelled,
    pub sqrt: &'a dyn Fn(&str) -> String,
    /// The name of temporary `k` (from 1).
    pub temp: &'a dyn Fn(usize) -> String,
    /// One line of the listing: `lhs = rhs`.
    pub line: &'a dyn Fn(&str, &str) -> String,
}

impl Graph {
    /// The outputs as a straight-line listing: nodes used more than once become temporaries
    /// (in dependency order), the rest is written inline; then one line per output.
    pub fn listing(&self, outputs: &[(String, Id)], sp: &Spelling<'_>) -> String {
        let roots: Vec<Id> = outputs.iter().map(|(_, id)| *id).collect();
        let live = self.reachable(&roots);
        let mut uses: FastMap<Id, usize> = FastMap::default();
        for &id in &live {
            for c in children(self.node(id)) {
                *uses.entry(c).or_default() += 1;
            }
        }
        let kept: std::collections::HashSet<Id, foldhash::fast::FixedState> =
            roots.iter().copied().collect();
        // A node's text is moved into its one reader rather than copied (a long sum is then
        // written in linear time, not quadratic); an output's is kept for its line.
        let mut text: FastMap<Id, Text> = FastMap::default();
        let fetch = |text: &mut FastMap<Id, Text>, id: Id, keep: bool| -> Text {
            let t = if keep {
                text.get(&id).cloned()
            } else {
                text.remove(&id)
            };
            t.unwrap_or(Text::Ready((String::new(), 2)))
        };
        let spelled = |t: Text| match t {
            Text::Ready(e) => e,
            Text::Neg(e) => (format!("-{}", wrap(e, 1, sp).0), 1),
        };
        let take =
            |text: &mut FastMap<Id, Text>, id: Id, keep: bool| spelled(fetch(text, id, keep));
        let mut out = String::new();
        let mut temps = 0usize;
        for &id in &live {
            let once = |c: Id| uses.get(&c) == Some(&1) && !kept.contains(&c);
            let e = match self.node(id) {
                Node::Num(k) => (sp.num)(self.number(k)),
                Node::Var(v) => ((sp.var)(v), 2),
                Node::Add(a, b) => {
                    let (mut s, _) = take(&mut text, a, !once(a));
                    match fetch(&mut text, b, !once(b)) {
                        Text::Neg(nb) => {
                            s.push_str(" - ");
                            s.push_str(&wrap(nb, 1, sp).0);
                        }
                        t => {
                            s.push_str(" + ");
                            s.push_str(&spelled(t).0);
                        }
                    }
                    (s, 0)
                }
                Node::Mul(a, b) => {
                    let (mut s, _) = wrap(take(&mut text, a, !once(a)), 1, sp);
                    let t = wrap(take(&mut text, b, !once(b)), 1, sp);
                    s.push_str(sp.times);
                    s.push_str(&t.0);
                    (s, 1)
                }
                Node::Neg(a) => {
                    let e = take(&mut text, a, !once(a));
                    if uses.get(&id) == Some(&1) {
                        text.insert(id, Text::Neg(e));
                        continue;
                    }
                    (format!("-{}", wrap(e, 1, sp).0), 1)
                }
                Node::Inv(a) => (sp.inv)(&take(&mut text, a, !once(a))),
                Node::Sqrt(a) => ((sp.sqrt)(&take(&mut text, a, !once(a)).0), 2),
            };
            if uses.get(&id).copied().unwrap_or(0) > 1 && e.1 < 2 {
                temps += 1;
                let t = (sp.temp)(temps);
                out.push_str(&(sp.line)(&t, &e.0));
                text.insert(id, Text::Ready((t, 2)));
            } else {
                text.insert(id, Text::Ready(e));
            }
        }
        for (lhs, id) in outputs {
            let (rhs, _) = take(&mut text, *id, true);
            out.push_str(&(sp.line)(lhs, &rhs));
        }
        out
    }
}

/// A node's text while a listing is written: ready, or a negation `-e` read once, kept apart
/// until its reader says whether it is written `- e` (the second term of a sum) or `-e`.
#[derive(Clone)]
enum Text {
    Ready(Spelled),
    Neg(Spelled),
}

/// `e` in parentheses where its precedence is under `min`.
fn wrap(e: Spelled, min: u8, sp: &Spelling<'_>) -> Spelled {
    if e.1 < min {
        ((sp.group)(&e.0), e.1.max(min))
    } else {
        e
    }
}

/// Graph nodes in evaluation order with children as positions in the program: evaluating it
/// is one pass over a vector (what the constrained solver does thousands of times).
#[derive(Clone, Debug)]
pub struct Program {
    code: Vec<Node>,
    numbers: Vec<Rational>,
    roots: Vec<Id>,
}

impl Program {
    /// The roots' values; `scratch` is reused between calls.
    pub fn eval<T: Arith>(&self, mut leaf: impl FnMut(Var) -> T, scratch: &mut Vec<T>) -> Vec<T> {
        scratch.clear();
        for n in &self.code {
            let v = |i: Id| scratch[i as usize];
            let x = match *n {
                Node::Num(k) => T::from_rational(self.numbers[k as usize]),
                Node::Var(x) => leaf(x),
                Node::Add(a, b) => v(a).add(v(b)),
                Node::Mul(a, b) => v(a).mul(v(b)),
                Node::Neg(a) => v(a).neg(),
                Node::Inv(a) => v(a).inv(),
                Node::Sqrt(a) => v(a).sqrt(),
            };
            scratch.push(x);
        }
        self.roots.iter().map(|&r| scratch[r as usize]).collect()
    }
}
