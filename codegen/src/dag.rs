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

    /// The nodes of `live` (children first) reordered for the compiler: a greedy list
    /// schedule that takes, of the nodes whose operands are ready, the one that ends the most
    /// operands' lives (their last use), then one on a longer critical path, then the one
    /// whose operands were computed last, then the earliest in `live`. The loads of the
    /// arguments (a coordinate's sin and cos, a speed, an input) are scheduled too, so that
    /// each is read where it is first needed; literals and hoisted constants are read in
    /// place and stay first. A compiler spills what does not fit its registers and runs the
    /// rest mostly in the order given, so the order decides both the spills and how much
    /// independent work the processor can overlap. Measured (gcc -O3, 2-core AMD EPYC): the
    /// 32-link spatial chain's forward dynamics 10 % and inverse dynamics 18 % faster, the
    /// 16-link 4-9 %; the unicycle's Rust forward dynamics 78 → 51 ns. Deterministic: ties
    /// break by position.
    pub fn schedule(&self, live: &[Id], roots: &[Id]) -> Vec<Id> {
        use std::cmp::Reverse;
        use std::collections::BinaryHeap;
        let operands = |id: Id| -> ([Id; 2], usize) {
            match self.nodes[id] {
                Node::Add(a, b) | Node::Sub(a, b) | Node::Mul(a, b) if a == b => ([a, a], 1),
                Node::Add(a, b) | Node::Sub(a, b) | Node::Mul(a, b) => ([a, b], 2),
                Node::Neg(a) | Node::Inv(a) | Node::Sqrt(a) => ([a, a], 1),
                _ => ([0, 0], 0),
            }
        };
        // The nodes scheduled (all but literals and constants), each at its position for the
        // ties: the loads first, by argument and index (each angle's sin before its cos, as
        // they used to be read), then the operations as in `live`.
        let load = |id: Id| match self.nodes[id] {
            Node::Coord(i) => Some((0, i, 0)),
            Node::Sin(i) => Some((0, i, 1)),
            Node::Cos(i) => Some((0, i, 2)),
            Node::Rate(i) => Some((1, i, 0)),
            Node::Input(i) => Some((2, i, 0)),
            Node::Accel(i) => Some((3, i, 0)),
            Node::Multiplier(i) => Some((4, i, 0)),
            _ => None,
        };
        let mut order: Vec<Id> = Vec::with_capacity(live.len());
        let mut loads: Vec<Id> = Vec::new();
        let mut ops: Vec<Id> = Vec::new();
        for &id in live {
            match self.nodes[id] {
                Node::Lit(_) | Node::Const(_) => order.push(id),
                _ if load(id).is_some() => loads.push(id),
                _ => ops.push(id),
            }
        }
        loads.sort_by_key(|&id| load(id));
        let ops: Vec<Id> = loads.into_iter().chain(ops).collect();
        let mut at = vec![usize::MAX; self.nodes.len()];
        for (k, &id) in ops.iter().enumerate() {
            at[id] = k;
        }
        let internal = |x: Id| at[x] != usize::MAX;
        // Per operation: its users (each once), its unscheduled users, its unscheduled
        // operands.
        let mut users: Vec<Vec<usize>> = vec![Vec::new(); ops.len()];
        let mut waiting = vec![0usize; ops.len()];
        for (k, &id) in ops.iter().enumerate() {
            let (xs, n) = operands(id);
            for &x in &xs[..n] {
                if internal(x) {
                    users[at[x]].push(k);
                    waiting[k] += 1;
                }
            }
        }
        let mut uses: Vec<usize> = users.iter().map(Vec::len).collect();
        let mut kept = vec![false; ops.len()];
        for &r in roots {
            if internal(r) {
                kept[at[r]] = true;
            }
        }
        let mut placed = vec![usize::MAX; ops.len()];
        // Each node's height: its longest path of latencies to an output (a product or a sum
        // 3 cycles, a division 13), by which the processor's overlap of independent chains is
        // kept where taking the latest values first would make one long chain.
        let mut height = vec![0u32; ops.len()];
        for k in (0..ops.len()).rev() {
            let latency = match self.nodes[ops[k]] {
                Node::Inv(_) | Node::Sqrt(_) => 13,
                Node::Add(..) | Node::Sub(..) | Node::Mul(..) | Node::Neg(_) => 3,
                _ => 1,
            };
            height[k] = users[k].iter().map(|&y| height[y]).max().unwrap_or(0) + latency;
        }
        // The key to take the smallest of: the values it adds to the live set (1 minus the
        // operands it is the last use of), its height in steps of 64 (longest first), its latest
        // operand's place (latest first), its position.
        let key = |k: usize, uses: &[usize], placed: &[usize]| {
            let (xs, n) = operands(ops[k]);
            let (mut ends, mut latest) = (0i64, -1i64);
            for &x in &xs[..n] {
                if internal(x) {
                    let j = at[x];
                    if uses[j] == 1 && !kept[j] {
                        ends += 1;
                    }
                    latest = latest.max(placed[j] as i64);
                }
            }
            Reverse((1 - ends, Reverse(height[k] / 64), Reverse(latest), k))
        };
        let mut ready: BinaryHeap<_> = (0..ops.len())
            .filter(|&k| waiting[k] == 0)
            .map(|k| key(k, &uses, &placed))
            .collect();
        let mut done = vec![false; ops.len()];
        while let Some(Reverse(entry)) = ready.pop() {
            let k = entry.3;
            if done[k] {
                continue;
            }
            // Keys only get better (an operand's last use comes nearer): a stale one is
            // pushed again with its current key.
            let now = key(k, &uses, &placed);
            if now.0 != entry {
                ready.push(now);
                continue;
            }
            done[k] = true;
            placed[k] = order.len();
            order.push(ops[k]);
            let (xs, n) = operands(ops[k]);
            for &x in &xs[..n] {
                if internal(x) {
                    let j = at[x];
                    uses[j] -= 1;
                    if uses[j] == 1 {
                        for &y in &users[j] {
                            if !done[y] && waiting[y] == 0 {
                                ready.push(key(y, &uses, &placed));
                            }
                        }
                    }
                }
            }
            for i in 0..users[k].len() {
                let y = users[k][i];
                waiting[y] -= 1;
                if waiting[y] == 0 {
                    ready.push(key(y, &uses, &placed));
                }
            }
        }
        order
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
