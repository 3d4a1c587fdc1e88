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

impl Node {
    /// The operands of an operation (a square's once); none for a leaf.
    pub fn operands(&self) -> impl Iterator<Item = Id> {
        let (a, b) = match *self {
            Node::Add(a, b) | Node::Sub(a, b) | Node::Mul(a, b) => (Some(a), (a != b).then_some(b)),
            Node::Neg(a) | Node::Inv(a) | Node::Sqrt(a) => (Some(a), None),
            _ => (None, None),
        };
        a.into_iter().chain(b)
    }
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
            stack.extend(self.nodes[id].operands());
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
        const NONE: u32 = u32::MAX;
        let mut at = vec![NONE; self.nodes.len()];
        for (k, &id) in ops.iter().enumerate() {
            at[id] = k as u32;
        }
        // Each node's scheduled operands (by position; a square's once), and its users as
        // one flat list (`users[first[k]..first[k + 1]]`).
        let operands: Vec<[u32; 2]> = ops
            .iter()
            .map(|&id| {
                let mut xs = [NONE; 2];
                for (x, a) in xs.iter_mut().zip(self.nodes[id].operands()) {
                    *x = at[a];
                }
                xs
            })
            .collect();
        let n = ops.len();
        let mut first = vec![0u32; n + 1];
        for xs in &operands {
            for &x in xs.iter().filter(|&&x| x != NONE) {
                first[x as usize + 1] += 1;
            }
        }
        for k in 0..n {
            first[k + 1] += first[k];
        }
        let mut users = vec![0u32; first[n] as usize];
        let mut fill: Vec<u32> = first[..n].to_vec();
        let mut waiting = vec![0u8; n];
        for (k, xs) in operands.iter().enumerate() {
            for &x in xs.iter().filter(|&&x| x != NONE) {
                users[fill[x as usize] as usize] = k as u32;
                fill[x as usize] += 1;
                waiting[k] += 1;
            }
        }
        let users_of = |k: usize| &users[first[k] as usize..first[k + 1] as usize];
        let mut uses: Vec<u32> = (0..n).map(|k| first[k + 1] - first[k]).collect();
        let mut kept = vec![false; n];
        for &r in roots {
            if at[r] != NONE {
                kept[at[r] as usize] = true;
            }
        }
        // Each node's height: its longest path of latencies to an output (a product or a sum
        // 3 cycles, a division 13), by which the processor's overlap of independent chains is
        // kept where taking the latest values first would make one long chain.
        let mut height = vec![0u32; n];
        for k in (0..n).rev() {
            let latency = match self.nodes[ops[k]] {
                Node::Inv(_) | Node::Sqrt(_) => 13,
                Node::Add(..) | Node::Sub(..) | Node::Mul(..) | Node::Neg(_) => 3,
                _ => 1,
            };
            height[k] = users_of(k)
                .iter()
                .map(|&y| height[y as usize])
                .max()
                .unwrap_or(0)
                + latency;
        }
        let mut placed = vec![NONE; n];
        // The key to take the smallest of: the values it adds to the live set (1 minus the
        // operands it is the last use of), its height in steps of 64 (longest first), its latest
        // operand's place (latest first), its position.
        let key = |k: usize, uses: &[u32], placed: &[u32]| {
            let (mut ends, mut latest) = (0i8, -1i64);
            for &x in operands[k].iter().filter(|&&x| x != NONE) {
                let j = x as usize;
                if uses[j] == 1 && !kept[j] {
                    ends += 1;
                }
                latest = latest.max(i64::from(placed[j]));
            }
            Reverse((1 - ends, Reverse(height[k] / 64), Reverse(latest), k as u32))
        };
        let mut ready: BinaryHeap<_> = (0..n)
            .filter(|&k| waiting[k] == 0)
            .map(|k| key(k, &uses, &placed))
            .collect();
        let mut done = vec![false; n];
        while let Some(Reverse(entry)) = ready.pop() {
            let k = entry.3 as usize;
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
            placed[k] = order.len() as u32;
            order.push(ops[k]);
            for &x in operands[k].iter().filter(|&&x| x != NONE) {
                let j = x as usize;
                uses[j] -= 1;
                // Its last user left ends its life: that user's key gets better.
                if uses[j] == 1 && !kept[j] {
                    if let Some(&y) = users_of(j).iter().find(|&&y| !done[y as usize]) {
                        if waiting[y as usize] == 0 {
                            ready.push(key(y as usize, &uses, &placed));
                        }
                    }
                }
            }
            for &y in users_of(k) {
                let y = y as usize;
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

#[cfg(test)]
mod tests {
    use super::*;

    /// The schedule is an order of the same nodes with each after its operands, and reads an
    /// argument where it is first needed (`u1` after the chain that does not use it).
    #[test]
    fn schedule_is_topological_and_reads_late() {
        let mut d = Dag::default();
        let (s0, c0) = (d.intern(Node::Sin(0)), d.intern(Node::Cos(0)));
        let (u0, u1) = (d.intern(Node::Rate(0)), d.intern(Node::Rate(1)));
        let t1 = d.mul(s0, u0);
        let t2 = d.mul(t1, c0);
        let t3 = d.mul(t2, u1);
        let two = d.lit(2.0);
        let t4 = d.mul(t3, two);
        let live = d.reachable(&[t4]);
        let order = d.schedule(&live, &[t4]);
        let mut sorted = order.clone();
        sorted.sort_unstable();
        assert_eq!(sorted, live);
        let place = |id: Id| order.iter().position(|&x| x == id).unwrap();
        for &id in &order {
            if let Node::Add(a, b) | Node::Sub(a, b) | Node::Mul(a, b) = d.nodes[id] {
                assert!(place(a) < place(id) && place(b) < place(id));
            }
        }
        assert!(place(u1) > place(t2), "{order:?}");
        assert_eq!(order, d.schedule(&live, &[t4]));
    }
}
