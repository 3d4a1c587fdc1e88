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

use crate::graph::{children, Arith, FastMap, Graph, Id, Node};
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

fn residue(n: i128) -> u64 {
    n.rem_euclid(P as i128) as u64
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

/// A prime field the graph is evaluated in: integers modulo a Mersenne prime `2^bits − 1`
/// (`≡ 3 mod 4`, so `1 + t²` never vanishes).
trait Field: Arith + PartialEq {
    const BITS: u32;
    /// What degree bounds are counted in (see [`Degree`]).
    type Degree: Degree;
    /// Uniform in `1..P`.
    fn random(rng: &mut Rng) -> Self;
}

/// One random point: a value for every variable, consistent on the unit circle.
struct Point<F> {
    values: HashMap<Var, F>,
    rng: Rng,
}

impl<F: Field> Point<F> {
    fn value(&mut self, v: Var) -> F {
        if let Some(&x) = self.values.get(&v) {
            return x;
        }
        match v {
            Var::Sin(i) | Var::Cos(i) => self.circle(Var::Sin(i), Var::Cos(i)),
            Var::SinP(i) | Var::CosP(i) => self.circle(Var::SinP(i), Var::CosP(i)),
            Var::Pose(i) if i % 7 >= 3 => self.sphere(i - i % 7 + 3),
            Var::InvP(i) => {
                let p = self.value(Var::Param(i));
                self.values.insert(v, p.inv());
            }
            _ => {
                let x = F::random(&mut self.rng);
                self.values.insert(v, x);
            }
        }
        self.values[&v]
    }

    /// A unit quaternion `Var::Pose(first..first + 4)`: `(2 t, 1 − |t|²) / (1 + |t|²)` for a
    /// random `t` of three components (`1 + |t|²` vanishes with a chance of about `1 / P`,
    /// then the point is drawn again).
    fn sphere(&mut self, first: usize) {
        let t: [F; 3] = std::array::from_fn(|_| F::random(&mut self.rng));
        let one = F::from_rational(Rational::integer(1));
        let two = F::from_rational(Rational::integer(2));
        let tt = t[0].mul(t[0]).add(t[1].mul(t[1])).add(t[2].mul(t[2]));
        let d = one.add(tt).inv();
        for (k, x) in t.iter().enumerate() {
            self.values.insert(Var::Pose(first + k), two.mul(*x).mul(d));
        }
        self.values
            .insert(Var::Pose(first + 3), one.add(tt.neg()).mul(d));
    }

    fn circle(&mut self, s: Var, c: Var) {
        let t = F::random(&mut self.rng);
        let t2 = t.mul(t);
        let one = F::from_rational(Rational::integer(1));
        let two = F::from_rational(Rational::integer(2));
        let d = one.add(t2).inv();
        self.values.insert(s, two.mul(t).mul(d));
        self.values.insert(c, one.add(t2.neg()).mul(d));
    }
}

/// What decided an agreement, for the output: `points` random points modulo [`P`], degree
/// bound `degree` of the largest difference, so a false pass has probability ≤
/// `(degree / P)^points`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Agreement {
    pub points: usize,
    pub degree: u128,
    /// The prime modulus is `2^bits − 1` (61, or 127 for fractions of large degree).
    pub bits: u32,
    pub entries: usize,
}

impl Agreement {
    /// The chance that unequal equations passed.
    pub fn bound(&self) -> f64 {
        (self.degree as f64 / 2f64.powi(self.bits as i32)).powi(self.points as i32)
    }

    pub fn describe(&self) -> String {
        format!(
            "exact randomized identity test: {} entries at {} random points modulo 2^{}-1 \
             (angles on rational points of the unit circle), degree <= {}, \
             chance that unequal equations pass <= {:.1e} (Schwartz-Zippel)",
            self.entries,
            self.points,
            self.bits,
            self.degree,
            self.bound()
        )
    }
}

impl Field for Residue {
    const BITS: u32 = 61;
    type Degree = u32;
    fn random(rng: &mut Rng) -> Residue {
        Residue(rng.nonzero())
    }
}

/// The Mersenne prime `2^127 − 1`, for fractions whose degree bound outgrows `2^61 − 1`.
const P127: u128 = (1 << 127) - 1;

/// A residue modulo [`P127`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Residue127(u128);

impl Residue127 {
    fn reduce(x: u128) -> u128 {
        let r = (x & P127) + (x >> 127);
        if r >= P127 {
            r - P127
        } else {
            r
        }
    }

    /// `a b mod 2^127 − 1` from four 64-bit products (`2^128 ≡ 2`, `2^127 ≡ 1`).
    fn mul_mod(a: u128, b: u128) -> u128 {
        let (a1, a0) = (a >> 64, a & u64::MAX as u128);
        let (b1, b0) = (b >> 64, b & u64::MAX as u128);
        let mid = a1 * b0 + a0 * b1;
        let (lo, carry) = (a0 * b0).overflowing_add(mid << 64);
        let hi = a1 * b1 + (mid >> 64) + u128::from(carry);
        // hi < 2^126: 2 hi + the two halves of lo stays below 2^128.
        Self::reduce(2 * hi + (lo >> 127) + (lo & P127))
    }

    fn pow(mut a: u128, mut e: u128) -> u128 {
        let mut r = 1;
        while e > 0 {
            if e & 1 == 1 {
                r = Self::mul_mod(r, a);
            }
            a = Self::mul_mod(a, a);
            e >>= 1;
        }
        r
    }

    fn from_i128(n: i128) -> u128 {
        let m = n.unsigned_abs() % P127;
        if n >= 0 || m == 0 {
            m
        } else {
            P127 - m
        }
    }
}

impl Arith for Residue127 {
    fn from_rational(r: Rational) -> Residue127 {
        let den = Self::pow(Self::from_i128(r.den), P127 - 2);
        Residue127(Self::mul_mod(Self::from_i128(r.num), den))
    }
    fn add(self, o: Residue127) -> Residue127 {
        Residue127(Self::reduce(self.0 + o.0))
    }
    fn mul(self, o: Residue127) -> Residue127 {
        Residue127(Self::mul_mod(self.0, o.0))
    }
    fn neg(self) -> Residue127 {
        Residue127(if self.0 == 0 { 0 } else { P127 - self.0 })
    }
    fn inv(self) -> Residue127 {
        if self.0 == 0 {
            POLE.with(|p| p.set(true));
        }
        Residue127(Self::pow(self.0, P127 - 2))
    }
    /// Never met: square roots are refused before evaluation.
    fn sqrt(self) -> Residue127 {
        Residue127(0)
    }
}

impl Field for Residue127 {
    const BITS: u32 = 127;
    type Degree = u128;
    fn random(rng: &mut Rng) -> Residue127 {
        loop {
            let x = ((u128::from(rng.next()) << 64) | u128::from(rng.next())) & P127;
            if x != 0 && x != P127 {
                return Residue127(x);
            }
        }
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
        if self.0 == 0 {
            POLE.with(|p| p.set(true));
        }
        Residue(inv(self.0))
    }
    /// Never met: [`agree`] refuses graphs with square roots (not polynomials).
    fn sqrt(self) -> Residue {
        Residue(0)
    }
}

/// A degree variable as one sortable code: an angle (its sin and cos together), a parameter's
/// angle, a parameter (together with its reciprocal), or one other variable — the kind in
/// the top bits, the index below (indices are far below 2^27: models have at most
/// `MAX_COORDINATES` coordinates and the graph `MAX_NODES` nodes).
type Key = u32;

const INDEX_BITS: u32 = 27;

fn key(v: Var) -> Key {
    let (kind, i) = match v {
        Var::Sin(i) | Var::Cos(i) => (0, i),
        Var::SinP(i) | Var::CosP(i) => (1, i),
        Var::Param(i) | Var::InvP(i) => (2, i),
        Var::Coord(i) => (3, i),
        Var::Rate(i) => (4, i),
        Var::Accel(i) => (5, i),
        Var::Input(i) => (6, i),
        Var::Extra(i) => (7, i),
        Var::Multiplier(i) => (8, i),
        // A free joint's quaternion is one point of the unit sphere, parametrized together
        // (degree 2 in its three parameters, as an angle's sine and cosine in one).
        Var::Pose(i) if i % 7 >= 3 => (9, i / 7),
        Var::Pose(i) => (10, i),
    };
    (kind << INDEX_BITS) | (i as u32 & ((1 << INDEX_BITS) - 1))
}

/// Whether a key is an angle's (its parametrization has degree 2 in `t`).
fn is_angle(k: Key) -> bool {
    k >> INDEX_BITS <= 1 || k >> INDEX_BITS == 9
}

/// A degree or exponent, saturating: a saturated value stays saturated and reads as
/// unbounded. Polynomials (modulo 2^61 − 1) count in `u32`, which keeps the per-node tables
/// of a large graph small; fractions (modulo 2^127 − 1), whose nested divisions' bounds grow
/// geometrically, in `u128`.
pub(crate) trait Degree: Copy + Ord + Default + std::hash::Hash + std::fmt::Debug {
    const ONE: Self;
    /// Unbounded.
    const SATURATED: Self;
    fn plus(self, o: Self) -> Self;
    fn times(self, o: Self) -> Self;
    /// `self − o` for `o < self`; saturated stays saturated.
    fn minus(self, o: Self) -> Self;
    /// As a `u128`, a saturated value as `u128::MAX`.
    fn wide(self) -> u128;
}

/// Saturating unsigned degrees: the type's `MAX` is the saturated value.
macro_rules! saturating_degree {
    ($t:ty) => {
        impl Degree for $t {
            const ONE: $t = 1;
            const SATURATED: $t = <$t>::MAX;
            fn plus(self, o: $t) -> $t {
                self.saturating_add(o)
            }
            fn times(self, o: $t) -> $t {
                self.saturating_mul(o)
            }
            fn minus(self, o: $t) -> $t {
                if self == <$t>::MAX {
                    self
                } else {
                    self - o
                }
            }
            fn wide(self) -> u128 {
                if self == <$t>::MAX {
                    u128::MAX
                } else {
                    u128::from(self)
                }
            }
        }
    };
}

saturating_degree!(u32);
saturating_degree!(u128);

type Degrees<T> = Vec<(Key, T)>;

fn merge<T: Degree>(a: &Degrees<T>, b: &Degrees<T>, f: fn(T, T) -> T) -> Degrees<T> {
    let mut out = Vec::with_capacity(a.len().max(b.len()));
    let (mut i, mut j) = (0, 0);
    while i < a.len() && j < b.len() {
        let (x, y) = (a[i], b[j]);
        match x.0.cmp(&y.0) {
            std::cmp::Ordering::Equal => {
                out.push((x.0, f(x.1, y.1)));
                i += 1;
                j += 1;
            }
            std::cmp::Ordering::Less => {
                out.push(x);
                i += 1;
            }
            std::cmp::Ordering::Greater => {
                out.push(y);
                j += 1;
            }
        }
    }
    out.extend_from_slice(&a[i..]);
    out.extend_from_slice(&b[j..]);
    out
}

/// A node as a fraction: per-variable degree bounds of its numerator, and its denominator as
/// a product of the graph's reciprocals' arguments (`Inv` nodes, with exponents).
#[derive(Clone, Debug, Default)]
struct Fraction<T> {
    num: Degrees<T>,
    den: Vec<(Id, T)>,
}

/// The degrees of the numerators of the reciprocals' arguments, the factors of denominators,
/// and the degrees of the products of them asked for so far (the same few products of a
/// deep tree's pivots are asked for at many of its sums).
#[derive(Default)]
struct Factors<T> {
    of: FastMap<Id, Degrees<T>>,
    products: FastMap<Vec<(Id, T)>, Degrees<T>>,
}

impl<T: Degree> Factors<T> {
    /// Per-variable degree of a product of factors.
    fn degree(&mut self, den: &[(Id, T)]) -> &Degrees<T> {
        let of = &self.of;
        self.products.entry(den.to_vec()).or_insert_with(|| {
            let mut out = Vec::new();
            for &(k, e) in den {
                let scaled: Degrees<T> = match of.get(&k) {
                    Some(factor) => factor.iter().map(|&(v, d)| (v, d.times(e))).collect(),
                    // A factor is recorded at its reciprocal, before any denominator holds
                    // it; were one missing, there would be no bound.
                    None => vec![(0, T::SATURATED)],
                };
                out = merge(&out, &scaled, T::plus);
            }
            out
        })
    }
}

/// The least common multiple of two denominators (larger exponents), and what each side's
/// numerator is multiplied by to reach it.
#[allow(clippy::type_complexity)]
fn common<T: Degree>(
    a: &Fraction<T>,
    b: &Fraction<T>,
    factors: &mut Factors<T>,
) -> (Vec<(Id, T)>, Degrees<T>, Degrees<T>) {
    let mut lcm: Vec<(Id, T)> = Vec::with_capacity(a.den.len().max(b.den.len()));
    let (mut extra_a, mut extra_b) = (Vec::new(), Vec::new());
    let (mut i, mut j) = (0, 0);
    while i < a.den.len() || j < b.den.len() {
        let (x, y) = (a.den.get(i), b.den.get(j));
        match (x, y) {
            (Some(&(k, e)), Some(&(l, f))) if k == l => {
                lcm.push((k, e.max(f)));
                if e < f {
                    extra_a.push((k, f.minus(e)));
                } else if f < e {
                    extra_b.push((k, e.minus(f)));
                }
                i += 1;
                j += 1;
            }
            (Some(&(k, e)), Some(&(l, _))) if k < l => {
                lcm.push((k, e));
                extra_b.push((k, e));
                i += 1;
            }
            (Some(&(k, e)), None) => {
                lcm.push((k, e));
                extra_b.push((k, e));
                i += 1;
            }
            (_, Some(&(l, f))) => {
                lcm.push((l, f));
                extra_a.push((l, f));
                j += 1;
            }
            (None, None) => break,
        }
    }
    let na = merge(&a.num, factors.degree(&extra_a), T::plus);
    let nb = merge(&b.num, factors.degree(&extra_b), T::plus);
    (lcm, na, nb)
}

/// The weighted degree of the cleared numerator of `a − b` (over their least common
/// denominator), bounded: `Σ weight · degree` over the variables, an angle weighing 2 (its
/// parametrization has degree 2 in `t`).
fn difference_degree<T: Degree>(
    fa: &Fraction<T>,
    fb: &Fraction<T>,
    factors: &mut Factors<T>,
) -> u128 {
    let (_, na, nb) = common(fa, fb, factors);
    merge(&na, &nb, T::max)
        .iter()
        .map(|&(k, d)| d.wide().saturating_mul(if is_angle(k) { 2 } else { 1 }))
        .fold(0, u128::saturating_add)
}

/// Per-variable degree bounds of every node reachable from the pairs as a fraction — a sum
/// over the least common denominator, a product the sums, a reciprocal `1/(n/d) = d/n` with
/// `n` a new factor — and the largest [`difference_degree`] of the pairs. A node's table is
/// dropped once its last parent has read it (the tables of a large graph would not fit
/// otherwise). Saturating: a bound too large to be useful says so (see [`agree_rational`]).
fn pairs_degree<T: Degree, L>(graph: &Graph, pairs: &[(L, Id, Id)]) -> u128 {
    let roots: Vec<Id> = pairs.iter().flat_map(|(_, a, b)| [*a, *b]).collect();
    let order = graph.reachable(&roots);
    let mut readers: FastMap<Id, u32> = FastMap::default();
    for &id in &order {
        for c in children(graph.node(id)) {
            *readers.entry(c).or_default() += 1;
        }
    }
    for &r in &roots {
        // Roots are read by the pairs at the end.
        *readers.entry(r).or_default() += 1;
    }
    let mut deg: FastMap<Id, Fraction<T>> = FastMap::default();
    let mut factors: Factors<T> = Factors::default();
    for id in order {
        let node = graph.node(id);
        let d = match node {
            Node::Num(_) | Node::Sqrt(_) => Fraction::default(),
            Node::Var(v) => Fraction {
                num: vec![(key(v), T::ONE)],
                den: Vec::new(),
            },
            Node::Add(a, b) => {
                let (fa, fb) = (&deg[&a], &deg[&b]);
                if fa.den.is_empty() && fb.den.is_empty() {
                    Fraction {
                        num: merge(&fa.num, &fb.num, T::max),
                        den: Vec::new(),
                    }
                } else {
                    let (den, na, nb) = common(fa, fb, &mut factors);
                    Fraction {
                        num: merge(&na, &nb, T::max),
                        den,
                    }
                }
            }
            Node::Mul(a, b) => {
                let (fa, fb) = (&deg[&a], &deg[&b]);
                let mut den = fa.den.clone();
                for &(k, e) in &fb.den {
                    match den.binary_search_by_key(&k, |x| x.0) {
                        Ok(i) => den[i].1 = den[i].1.plus(e),
                        Err(i) => den.insert(i, (k, e)),
                    }
                }
                Fraction {
                    num: merge(&fa.num, &fb.num, T::plus),
                    den,
                }
            }
            Node::Neg(a) => deg[&a].clone(),
            Node::Inv(a) => {
                let fa = &deg[&a];
                let num = factors.degree(&fa.den).clone();
                factors.of.insert(a, fa.num.clone());
                Fraction {
                    num,
                    den: vec![(a, T::ONE)],
                }
            }
        };
        deg.insert(id, d);
        for c in children(node) {
            release(&mut readers, &mut deg, c);
        }
    }
    pairs
        .iter()
        .map(|(_, a, b)| difference_degree(&deg[a], &deg[b], &mut factors))
        .max()
        .unwrap_or(0)
}

/// One read of `id`'s table done; the table dropped after the last.
fn release<T>(readers: &mut FastMap<Id, u32>, deg: &mut FastMap<Id, Fraction<T>>, id: Id) {
    if let Some(n) = readers.get_mut(&id) {
        *n -= 1;
        if *n == 0 {
            deg.remove(&id);
        }
    }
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
    test(graph, pairs, points)
}

/// [`agree`] for rational functions: divisions allowed (square roots not). Two fractions are
/// equal when the cleared numerator of their difference is zero: the same Schwartz–Zippel
/// bound on its degree, at points where no denominator vanishes (a point where one does, a
/// chance of at most its degree over the modulus, is drawn again). Modulo `2^127 − 1`: the
/// degree bound of nested divisions grows quickly (the articulated-body algorithm's about
/// threefold per joint of depth, as no cancellation is assumed).
pub fn agree_rational<L: Clone>(
    graph: &Graph,
    pairs: &[(L, Id, Id)],
    points: usize,
) -> Result<Agreement, L> {
    if let Some((label, _, _)) = pairs.first().filter(|_| has_root(graph, pairs)) {
        return Err(label.clone());
    }
    test_in::<Residue127, L>(graph, pairs, points)
}

/// [`agree_rational`] at as many points as it takes for the chance that unequal functions pass
/// to be at most `bound` (a fraction's degree bound grows with the nesting of its divisions);
/// fails (with the first label) where the degree bound is too large to give one.
pub fn agree_rational_within<L: Clone>(
    graph: &Graph,
    pairs: &[(L, Id, Id)],
    bound: f64,
) -> Result<Agreement, L> {
    // Without pairs neither refusal below can happen (no root, degree 0).
    let refuse = || pairs.first().map(|p| Err(p.0.clone()));
    if let Some(err) = refuse().filter(|_| has_root(graph, pairs)) {
        return err;
    }
    // The degree first (once; in a deep tree it is the larger part of the work), then as
    // many points as it takes.
    let degree = pairs_degree::<u128, L>(graph, pairs);
    let per_point = degree as f64 / P127 as f64;
    let points = if degree == 0 {
        2.0
    } else {
        (bound.ln() / per_point.ln()).ceil().max(2.0)
    };
    if let Some(err) = refuse().filter(|_| !(per_point < 0.5 && points <= 32.0)) {
        return err;
    }
    evaluate::<Residue127, L>(graph, pairs, points as usize)?;
    Ok(Agreement {
        points: points as usize,
        degree,
        entries: pairs.len(),
        bits: Residue127::BITS,
    })
}

/// Whether a square root is reachable from the pairs (the rational test does not take one).
fn has_root<L>(graph: &Graph, pairs: &[(L, Id, Id)]) -> bool {
    let roots: Vec<Id> = pairs.iter().flat_map(|(_, a, b)| [*a, *b]).collect();
    graph
        .reachable(&roots)
        .iter()
        .any(|&id| matches!(graph.node(id), Node::Sqrt(_)))
}

thread_local! {
    /// Set when an evaluation took the reciprocal of zero (the point is then drawn again).
    static POLE: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

/// Tries at a point before giving up on avoiding the denominators' zeros.
const DRAWS: usize = 8;

fn test<L: Clone>(graph: &Graph, pairs: &[(L, Id, Id)], points: usize) -> Result<Agreement, L> {
    test_in::<Residue, L>(graph, pairs, points)
}

fn test_in<F: Field, L: Clone>(
    graph: &Graph,
    pairs: &[(L, Id, Id)],
    points: usize,
) -> Result<Agreement, L> {
    evaluate::<F, L>(graph, pairs, points)?;
    let degree = pairs_degree::<F::Degree, L>(graph, pairs);
    Ok(Agreement {
        points,
        degree,
        entries: pairs.len(),
        bits: F::BITS,
    })
}

/// Both sides of every pair at `points` random points (drawn again where a denominator
/// vanishes); the label of the first pair that differs.
fn evaluate<F: Field, L: Clone>(
    graph: &Graph,
    pairs: &[(L, Id, Id)],
    points: usize,
) -> Result<(), L> {
    let roots: Vec<Id> = pairs.iter().flat_map(|(_, a, b)| [*a, *b]).collect();
    let program = graph.program(&roots);
    let mut scratch = Vec::new();
    let mut rng = Rng::new();
    for _ in 0..points {
        let mut draws = 0;
        let val = loop {
            let mut point = Point::<F> {
                values: HashMap::new(),
                rng: Rng(rng.next()),
            };
            POLE.with(|p| p.set(false));
            let val = program.eval(|v| point.value(v), &mut scratch);
            if !POLE.with(|p| p.get()) {
                break val;
            }
            draws += 1;
            if draws == DRAWS {
                match pairs.first() {
                    Some(first) => return Err(first.0.clone()),
                    None => break val,
                }
            }
        };
        // The roots come in pairs (a, b), in the order of `pairs`.
        if let Some(k) = (0..pairs.len()).find(|&k| val[2 * k] != val[2 * k + 1]) {
            return Err(pairs[k].0.clone());
        }
    }
    Ok(())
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
    fn fractions_are_compared_by_their_cleared_numerators() {
        let mut g = Graph::default();
        let (x, y) = (g.var(Var::Coord(0)), g.var(Var::Coord(1)));
        // 1/x + 1/y = (x + y) / (x y), and not (x + y) / (x y) + 1/x².
        let (ix, iy) = (g.inv(x).unwrap(), g.inv(y).unwrap());
        let lhs = g.add(ix, iy);
        let s = g.add(x, y);
        let p = g.mul(x, y);
        let ip = g.inv(p).unwrap();
        let rhs = g.mul(s, ip);
        let ok = agree_rational(&g, &[("sum", lhs, rhs)], 2).unwrap();
        // n_a d_b − n_b d_a: (x + y)(x y) against (x + y)(x y), degree 2 in each.
        assert_eq!(ok.degree, 4);
        assert_eq!(agree(&g, &[("sum", lhs, rhs)], 2), Err("sum"));
        let ixx = g.mul(ix, ix);
        let wrong = g.add(rhs, ixx);
        assert_eq!(agree_rational(&g, &[("off", lhs, wrong)], 2), Err("off"));
        let root = g.sqrt(x);
        assert_eq!(agree_rational(&g, &[("root", root, root)], 2), Err("root"));
    }

    #[test]
    fn the_127_bit_field() {
        let r = |x: u128| Residue127(x);
        assert_eq!(r(P127 - 1).mul(r(P127 - 1)), r(1));
        assert_eq!(r(1 << 126).mul(r(2)), r(1));
        for a in [2u128, 3, 12345, 1 << 100, P127 - 2] {
            assert_eq!(r(a).mul(r(a).inv()), r(1));
        }
        let half = Residue127::from_rational(Rational::new(-1, 2).unwrap());
        assert_eq!(half.add(half), r(P127 - 1));
        // (2^64 + 3)² = 2^128 + 6·2^64 + 9 ≡ 2 + 6·2^64 + 9.
        let x = r((1 << 64) + 3);
        assert_eq!(x.mul(x), r(11 + (6 << 64)));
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
    /// For a model with loops only: the same check, said without the wheels' square root
    /// (the manifold itself is solved numerically).
    pub fn describe_loops(&self) -> String {
        format!(
            "constrained accelerations of both methods at {} random consistent states (dependent \
             coordinates and speeds solved numerically), worst relative difference {:.1e} (bound \
             {:.0e})",
            self.states, self.worst, MANIFOLD_BOUND
        )
    }

    pub fn describe(&self) -> String {
        format!(
            "constrained accelerations of both methods at {} random consistent states (dependent \
             coordinates and speeds solved), worst relative difference {:.1e} (bound {:.0e}; the \
             square root of the contact point has no exact normal form here)",
            self.states, self.worst, MANIFOLD_BOUND
        )
    }
}
