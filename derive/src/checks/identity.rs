//! An exact randomized identity test for expression graphs too large to expand.
//!
//! Both sides are evaluated in the integers modulo the prime `p = 2^61 − 1` at random points.
//! Each angle sits on a rational point of the unit circle, `sin = 2t/(1+t²)`,
//! `cos = (1−t²)/(1+t²)`, so `sin² + cos² = 1` holds exactly and two expressions that are equal
//! as functions of the angles evaluate equal at every point (`1 + t²` never vanishes: `p ≡ 3
//! mod 4`, so −1 is not a square). If they differ, the difference, with the parametrization's
//! denominators cleared, is a nonzero polynomial of degree at most `D` (bounded per variable
//! below), and by Schwartz–Zippel it vanishes at a uniformly random point with probability at
//! most `D / p`; at `k` independent points, at most `(D / p)^k`. Square roots of parameter
//! formulas are independent symbols here, as in the expanded normal form.

use std::collections::HashMap;

use crate::graph::{Arith, Graph, Id, Node};
use crate::ir::{Rational, Var};

/// The prime modulus, `2^61 − 1`.
pub const P: u64 = (1 << 61) - 1;

fn add(a: u64, b: u64) -> u64 {
    let s = a + b;
    if s >= P {
        s - P
    } else {
        s
    }
}

fn mul(a: u64, b: u64) -> u64 {
    ((a as u128 * b as u128) % P as u128) as u64
}

fn neg(a: u64) -> u64 {
    if a == 0 {
        0
    } else {
        P - a
    }
}

fn pow(mut a: u64, mut e: u64) -> u64 {
    let mut r = 1;
    while e > 0 {
        if e & 1 == 1 {
            r = mul(r, a);
        }
        a = mul(a, a);
        e >>= 1;
    }
    r
}

/// `a^{-1}` by Fermat (`a ≠ 0`).
fn inv(a: u64) -> u64 {
    pow(a, P - 2)
}

fn residue(n: i64) -> u64 {
    let r = (n as i128).rem_euclid(P as i128);
    r as u64
}

fn rational(r: Rational) -> u64 {
    mul(residue(r.num), inv(residue(r.den)))
}

/// A small deterministic generator, seeded from the process' random hash keys (so each run
/// draws fresh points, and the bound holds for points chosen independently of the equations).
struct Rng(u64);

impl Rng {
    fn new() -> Rng {
        use std::hash::{BuildHasher, Hasher};
        let mut h = std::collections::hash_map::RandomState::new().build_hasher();
        h.write_u64(0x5eed);
        Rng(h.finish())
    }

    fn next(&mut self) -> u64 {
        // splitmix64
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform in `1..P`.
    fn nonzero(&mut self) -> u64 {
        loop {
            let x = self.next() & P;
            if x != 0 && x != P {
                return x;
            }
        }
    }
}

/// One random point: a value for every variable, consistent on the unit circle.
struct Point {
    values: HashMap<Var, u64>,
    rng: Rng,
}

impl Point {
    fn value(&mut self, v: Var) -> u64 {
        if let Some(&x) = self.values.get(&v) {
            return x;
        }
        match v {
            Var::Sin(i) | Var::Cos(i) => self.circle(Var::Sin(i), Var::Cos(i)),
            Var::SinP(i) | Var::CosP(i) => self.circle(Var::SinP(i), Var::CosP(i)),
            Var::InvP(i) => {
                let p = self.value(Var::Param(i));
                self.values.insert(v, inv(p));
            }
            _ => {
                let x = self.rng.nonzero();
                self.values.insert(v, x);
            }
        }
        self.values[&v]
    }

    fn circle(&mut self, s: Var, c: Var) {
        let t = self.rng.nonzero();
        let t2 = mul(t, t);
        let d = inv(add(1, t2));
        self.values.insert(s, mul(mul(2, t), d));
        self.values.insert(c, mul(add(1, neg(t2)), d));
    }
}

/// What decided an agreement, for the output: `points` random points modulo [`P`], degree
/// bound `degree` of the largest difference, so a false pass has probability ≤
/// `(degree / P)^points`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Agreement {
    pub points: usize,
    pub degree: u64,
    pub entries: usize,
}

impl Agreement {
    /// The chance that unequal equations passed.
    pub fn bound(&self) -> f64 {
        (self.degree as f64 / P as f64).powi(self.points as i32)
    }

    pub fn describe(&self) -> String {
        format!(
            "exact randomized identity test: {} entries at {} random points modulo 2^61-1 \
             (angles on rational points of the unit circle), degree <= {}, \
             chance that unequal equations pass <= {:.1e} (Schwartz-Zippel)",
            self.entries,
            self.points,
            self.degree,
            self.bound()
        )
    }
}

/// A residue modulo [`P`], the arithmetic the graph is evaluated in here.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Residue(u64);

impl Arith for Residue {
    fn from_rational(r: Rational) -> Residue {
        Residue(rational(r))
    }
    fn add(self, o: Residue) -> Residue {
        Residue(add(self.0, o.0))
    }
    fn mul(self, o: Residue) -> Residue {
        Residue(mul(self.0, o.0))
    }
    fn neg(self) -> Residue {
        Residue(neg(self.0))
    }
    fn inv(self) -> Residue {
        Residue(inv(self.0))
    }
    /// Never met: [`agree`] refuses graphs with square roots (not polynomials).
    fn sqrt(self) -> Residue {
        Residue(0)
    }
}

/// A degree variable: an angle (its sin and cos together), or one other variable (a
/// parameter together with its reciprocal).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
enum Key {
    Angle(usize),
    ParamAngle(usize),
    Param(usize),
    Other(Var),
}

fn key(v: Var) -> (Key, u64) {
    match v {
        Var::Sin(i) | Var::Cos(i) => (Key::Angle(i), 2),
        Var::SinP(i) | Var::CosP(i) => (Key::ParamAngle(i), 2),
        Var::Param(i) | Var::InvP(i) => (Key::Param(i), 1),
        other => (Key::Other(other), 1),
    }
}

type Degrees = Vec<(Key, u64)>;

fn merge(a: &Degrees, b: &Degrees, f: fn(u64, u64) -> u64) -> Degrees {
    let mut out = Vec::with_capacity(a.len().max(b.len()));
    let (mut i, mut j) = (0, 0);
    while i < a.len() || j < b.len() {
        match (a.get(i), b.get(j)) {
            (Some(x), Some(y)) if x.0 == y.0 => {
                out.push((x.0, f(x.1, y.1)));
                i += 1;
                j += 1;
            }
            (Some(x), Some(y)) if x.0 < y.0 => {
                out.push(*x);
                i += 1;
            }
            (Some(x), None) => {
                out.push(*x);
                i += 1;
            }
            (_, Some(y)) => {
                out.push(*y);
                j += 1;
            }
            (None, None) => break,
        }
    }
    out
}

/// Per-variable degree bounds of every node reachable from `roots` (a sum: the larger, a
/// product: the sum).
fn degrees(graph: &Graph, roots: &[Id]) -> HashMap<Id, Degrees> {
    let mut deg: HashMap<Id, Degrees> = HashMap::new();
    for id in graph.reachable(roots) {
        let d = match graph.node(id) {
            Node::Num(_) => Vec::new(),
            Node::Var(v) => vec![(key(v).0, 1)],
            Node::Add(a, b) => merge(&deg[&a], &deg[&b], u64::max),
            Node::Mul(a, b) => merge(&deg[&a], &deg[&b], |x, y| x + y),
            Node::Neg(a) => deg[&a].clone(),
            Node::Inv(_) | Node::Sqrt(_) => Vec::new(),
        };
        deg.insert(id, d);
    }
    deg
}

/// The degree of the cleared numerator of `a − b`, bounded: `Σ weight · degree` over the
/// variables, an angle weighing 2 (its parametrization has degree 2 in `t`).
fn difference_degree(deg: &HashMap<Id, Degrees>, a: Id, b: Id) -> u64 {
    merge(&deg[&a], &deg[&b], u64::max)
        .iter()
        .map(|&(k, d)| {
            let w = match k {
                Key::Angle(_) | Key::ParamAngle(_) => 2,
                _ => 1,
            };
            w * d
        })
        .sum()
}

/// Tests `a == b` for every pair at `points` random points; on a difference, the label of the
/// first pair that differs. Polynomials only: a pair that holds a division or square root of
/// a state expression fails (its label is returned).
pub fn agree<L: Clone>(
    graph: &Graph,
    pairs: &[(L, Id, Id)],
    points: usize,
) -> Result<Agreement, L> {
    if let Some((label, _, _)) = pairs
        .iter()
        .find(|(_, a, b)| graph.is_rational_or_algebraic(&[*a, *b]))
    {
        return Err(label.clone());
    }
    let roots: Vec<Id> = pairs.iter().flat_map(|(_, a, b)| [*a, *b]).collect();
    let program = graph.program(&roots);
    let mut scratch = Vec::new();
    let mut rng = Rng::new();
    for _ in 0..points {
        let mut point = Point {
            values: HashMap::new(),
            rng: Rng(rng.next()),
        };
        let val = program.eval(|v| Residue(point.value(v)), &mut scratch);
        // The roots come in pairs (a, b), in the order of `pairs`.
        if let Some(k) = (0..pairs.len()).find(|&k| val[2 * k] != val[2 * k + 1]) {
            return Err(pairs[k].0.clone());
        }
    }
    let deg = degrees(graph, &roots);
    let degree = pairs
        .iter()
        .map(|(_, a, b)| difference_degree(&deg, *a, *b))
        .max()
        .unwrap_or(0);
    Ok(Agreement {
        points,
        degree,
        entries: pairs.len(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_unit_circle_holds_exactly_and_differences_are_caught() {
        let mut g = Graph::default();
        let (s, c) = (g.var(Var::Sin(0)), g.var(Var::Cos(0)));
        let ss = g.mul(s, s);
        let cc = g.mul(c, c);
        let lhs = g.add(ss, cc);
        let one = g.one();
        let ok = agree(&g, &[("pythagoras", lhs, one)], 3).unwrap();
        assert_eq!(ok.degree, 4);
        assert!(ok.bound() < 1e-50);
        // sin(2a) = 2 sin a cos a, but not 2 sin a cos a + a tiny multiple of cos a
        let two = g.int(2);
        let sc = g.mul(s, c);
        let double = g.mul(two, sc);
        let small = g.num(Rational::new(1, 1_000_000).unwrap());
        let tc = g.mul(small, c);
        let wrong = g.add(double, tc);
        assert_eq!(agree(&g, &[("off", double, wrong)], 2), Err("off"));
    }

    #[test]
    fn modular_inverse() {
        for a in [1, 2, 3, 12345, P - 1] {
            assert_eq!(mul(a, inv(a)), 1);
        }
        assert_eq!(rational(Rational::new(1, 2).unwrap()), inv(2));
        assert_eq!(add(rational(Rational::new(-1, 3).unwrap()), inv(3)), 0);
    }
}

/// The relative bound the methods' constrained accelerations must meet.
pub const MANIFOLD_BOUND: f64 = 1e-12;

/// How the two methods were compared on the constraint manifold: both methods' constrained
/// accelerations at `states` random consistent states (dependent coordinates and speeds
/// solved), worst relative difference `worst`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ManifoldCheck {
    pub states: usize,
    pub worst: f64,
}

impl ManifoldCheck {
    pub fn describe(&self) -> String {
        format!(
            "constrained accelerations of both methods at {} random consistent states (dependent \
             coordinates and speeds solved), worst relative difference {:.1e} (bound {:.0e}; the \
             square root of the contact point has no exact normal form here)",
            self.states, self.worst, MANIFOLD_BOUND
        )
    }
}
