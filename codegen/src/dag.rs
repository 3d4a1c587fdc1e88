//! A hash-consed expression DAG: equal subexpressions get one node, so they are computed once
//! per call however many outputs share them.

/// Index of a node in a [`Dag`].
pub type Id = usize;

/// A leaf or an operation. Leaves name the inputs of a generated function.
#[derive(Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Node {
    /// A literal, by its f64 bits (for hashing).
    Lit(u64),
    /// A hoisted parameter-only constant `k.k<i>`.
    Const(usize),
    Sin(usize),
    Cos(usize),
    Rate(usize),
    Accel(usize),
    Input(usize),
    /// A multiplier `λ_k` of the wheels' constraints (the reactions of a model with wheels).
    Multiplier(usize),
    /// A coordinate's value itself (a slider, a free height), where it enters polynomially.
    Coord(usize),
    Add(Id, Id),
    Sub(Id, Id),
    Mul(Id, Id),
    Neg(Id),
    /// `1 / a` and `√a` of state expressions (a wheel's contact geometry): checked, so the
    /// functions that hold them return `Result`.
    Inv(Id),
    Sqrt(Id),
}

#[derive(Default)]
pub struct Dag {
    pub nodes: Vec<Node>,
    /// The ids of the nodes, found by a node's hash (the node itself is `nodes[id]`).
    index: hashbrown::HashTable<Id>,
    hasher: foldhash::fast::FixedState,
}

/// A node with a pending sign, so that sums of negative terms become subtractions.
#[derive(Clone, Copy, Debug)]
pub struct Signed {
    pub id: Id,
    pub neg: bool,
}

impl Dag {
    pub fn intern(&mut self, n: Node) -> Id {
        use std::hash::BuildHasher;
        let hash = self.hasher.hash_one(&n);
        let nodes = &self.nodes;
        if let Some(&id) = self.index.find(hash, |&id| nodes[id] == n) {
            return id;
        }
        let id = self.nodes.len();
        self.nodes.push(n);
        let (nodes, hasher) = (&self.nodes, &self.hasher);
        self.index
            .insert_unique(hash, id, |&id| hasher.hash_one(&nodes[id]));
        id
    }

    pub fn lit(&mut self, v: f64) -> Id {
        self.intern(Node::Lit(v.to_bits()))
    }

    /// Commutative product with a canonical operand order.
    pub fn mul(&mut self, a: Id, b: Id) -> Id {
        self.intern(Node::Mul(a.min(b), a.max(b)))
    }

    pub fn add_signed(&mut self, a: Signed, b: Signed) -> Signed {
        match (a.neg, b.neg) {
            (false, false) => Signed {
                id: self.intern(Node::Add(a.id.min(b.id), a.id.max(b.id))),
                neg: false,
            },
            (false, true) => Signed {
                id: self.intern(Node::Sub(a.id, b.id)),
                neg: false,
            },
            (true, false) => Signed {
                id: self.intern(Node::Sub(b.id, a.id)),
                neg: false,
            },
            (true, true) => Signed {
                id: self.intern(Node::Add(a.id.min(b.id), a.id.max(b.id))),
                neg: true,
            },
        }
    }

    /// A plain node for a signed one (a negation only when needed).
    pub fn resolve(&mut self, s: Signed) -> Id {
        if s.neg {
            self.intern(Node::Neg(s.id))
        } else {
            s.id
        }
    }

    /// Nodes reachable from `roots`, in evaluation order (children first).
    pub fn reachable(&self, roots: &[Id]) -> Vec<Id> {
        let mut seen = vec![false; self.nodes.len()];
        let mut stack: Vec<Id> = roots.to_vec();
        while let Some(id) = stack.pop() {
            if seen[id] {
                continue;
            }
            seen[id] = true;
            match self.nodes[id] {
                Node::Add(a, b) | Node::Sub(a, b) | Node::Mul(a, b) => stack.extend([a, b]),
                Node::Neg(a) | Node::Inv(a) | Node::Sqrt(a) => stack.push(a),
                _ => {}
            }
        }
        (0..self.nodes.len()).filter(|&i| seen[i]).collect()
    }
}

/// Operation counts of generated code, as reported beside SymPy's.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Ops {
    pub adds: usize,
    pub muls: usize,
    pub negs: usize,
    /// sin_cos evaluations (each gives both sin and cos of one angle).
    pub trig: usize,
    /// Divisions and square roots.
    pub divs: usize,
}

impl Ops {
    pub fn total(&self) -> usize {
        self.adds + self.muls + self.negs + self.trig + self.divs
    }

    pub fn of(dag: &Dag, nodes: &[Id]) -> Ops {
        let mut ops = Ops::default();
        let mut angles = std::collections::BTreeSet::new();
        for &id in nodes {
            match dag.nodes[id] {
                Node::Add(..) | Node::Sub(..) => ops.adds += 1,
                Node::Mul(..) => ops.muls += 1,
                Node::Neg(_) => ops.negs += 1,
                Node::Inv(_) | Node::Sqrt(_) => ops.divs += 1,
                Node::Sin(i) | Node::Cos(i) => {
                    angles.insert(i);
                }
                _ => {}
            }
        }
        ops.trig = angles.len();
        ops
    }
}

impl std::fmt::Display for Ops {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} operations: {} adds/subs, {} muls, {} negs, {} sin_cos",
            self.total(),
            self.adds,
            self.muls,
            self.negs,
            self.trig
        )?;
        if self.divs > 0 {
            write!(f, ", {} divs/sqrts", self.divs)?;
        }
        Ok(())
    }
}
