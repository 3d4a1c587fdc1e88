//! The derivatives of the dynamics for optimal control (`inverse_dynamics_derivatives`,
//! `forward_dynamics_derivatives`), as roots of the IR's graph.
//!
//! Inverse dynamics is differentiated through the recursion that computes it (forward mode,
//! node by node: O(n) nodes per direction, O(n²) in all), or taken from the recursion's
//! analytical derivatives (`structured::rnea_derivatives`, Pinocchio's
//! `computeRNEADerivatives`), whichever the plan finds cheaper. The forward dynamics follows
//! from it as Pinocchio's
//! `computeABADerivatives` does: with `E(q, u, u̇, τ) = Q − τ_ID(q, u, u̇)`, zero along the
//! motion, `M ∂u̇/∂x = ∂E/∂x` at `u̇` of the forward dynamics, for `x` = `q` (in the tangent
//! space of a free joint), `u` and `τ`. The accelerations and the columns are solved by one
//! LDLᵀ of `M` built in the graph (its reciprocal pivots checked positive by the printers),
//! leaves first, so that a tree's mass matrix fills in nothing.

use std::collections::HashMap;

use unicycle_derive::graph::{Graph, Id};
use unicycle_derive::ir::Var;
use unicycle_derive::Error;

use crate::plan::{Columns, Pairs, PAIR_OPS};
use crate::table::Ctx;

/// Above this many operations of their unrolled solve (`w (4 nnz(L) + n)` for `w` columns:
/// `6n³` for a chain) `forward_dynamics_derivatives` leaves its columns to loops after the
/// straight-line code ([`Columns`]), where unrolled they would be code larger than the
/// caches. Measured (C, gcc -O3 -march=native, spatial chains, alternating, loops in blocks of
/// 32 columns): 8 links (2,900 operations) 2.2 µs unrolled against 3.0 by loops, 12 (9,900)
/// 4.2 against 5.5, 14 (15,900) 6.6 against 7.5, 16 (23,800) 9.8 against 7.2; at 32 links
/// (193,000) unrolled took 3.69× Pinocchio's time, by loops in blocks of 8 1.23×.
pub const COLUMNS_BY_LOOPS_ABOVE: usize = 20_000;

/// At and above this many operations of the pair loops ([`PAIR_OPS`] per pair of motions)
/// `inverse_dynamics_derivatives` and `forward_dynamics_derivatives` (where it solves its
/// columns by loops) leave the pair terms to loops after the straight-line code
/// ([`Pairs`]), where the loops' operations are at most [`PAIRS_AT_MOST`] tenths of the
/// unrolled pair terms' (the planar chains' vectors have zeros that unrolled code skips:
/// planar chain 24's whole inverse derivatives take 10,933 operations, its loops would take
/// 24,000). Measured (spatial chain 16, C, gcc -O3 -march=native, alternating; loops 10,880
/// operations where unrolled about 7,500): forward derivatives 6.3 µs by loops against 7.3
/// unrolled, inverse 4.4 against 4.3, gcc 29 s against 61 s for the two.
pub const PAIRS_BY_LOOPS_ABOVE: usize = 10_000;

/// The loops' operations at most this many tenths of the unrolled pair terms'.
const PAIRS_AT_MOST: usize = 20;

/// How a row's derivatives are taken.
#[derive(Clone, Copy, PartialEq, Eq)]
pub enum How {
    /// Node by node through the recursive Newton–Euler algorithm where the model has it, else
    /// through the rows' `M u̇ + C + G`.
    ForwardMode,
    /// The recursion's analytical derivatives (`Lowered::inverse_dynamics_derivatives`;
    /// empty without them).
    Analytical,
}

/// `M u̇ + C + G`: the recursive Newton–Euler algorithm's where the model has it, else the
/// rows'.
fn inverse(c: &mut Ctx) -> Result<Vec<Id>, Error> {
    match c.ir.inverse_dynamics.clone() {
        Some(tau) => Ok(tau),
        None => crate::table::rows_inverse_dynamics(c),
    }
}

/// `(∂τ/∂q, ∂τ/∂u)` of the inverse dynamics, the two blocks row-major one after the other
/// (`∂τ_i/∂q_l` with `q_l` in the tangent space of a free joint); empty where the model has
/// no analytical derivatives and they are asked.
pub fn inverse_dynamics(c: &mut Ctx, how: How) -> Result<Vec<Id>, Error> {
    if how == How::Analytical {
        return Ok(match &c.ir.inverse_dynamics_derivatives {
            Some((dq, du)) => dq.iter().chain(du).copied().collect(),
            None => Vec::new(),
        });
    }
    let tau = inverse(c)?;
    let n = c.n;
    let mut out = Vec::with_capacity(2 * n * n);
    for &t in &tau {
        for l in 0..n {
            out.push(c.ir.partial_q(t, l)?);
        }
    }
    for &t in &tau {
        for l in 0..n {
            out.push(c.ir.partial(t, Var::Rate(l))?);
        }
    }
    Ok(out)
}

/// Pair terms for loops: the per-motion vectors, what the loops add to (`∂τ/∂q`, `∂τ/∂u`
/// without the pairs) and the loops' plan.
struct Looped {
    vectors: Vec<Id>,
    extra_q: Vec<Id>,
    extra_u: Vec<Id>,
    plan: Pairs,
}

/// The analytical derivatives' pair terms and what is added to them (`Lowered::pair_terms`),
/// where loops over the pairs are worth it ([`PAIRS_BY_LOOPS_ABOVE`]).
fn pairs_by_loops(c: &Ctx) -> Option<Looped> {
    let (terms, extra_q, extra_u) = c.ir.pair_terms.as_ref()?;
    let (dq, du) = c.ir.inverse_dynamics_derivatives.as_ref()?;
    let plan = Pairs {
        n: c.n,
        coord: terms.coord.clone(),
        parent: terms.parent.clone(),
        negate: false,
        ops: 0,
    };
    let looped = PAIR_OPS * plan.pairs();
    if looped < PAIRS_BY_LOOPS_ABOVE {
        return None;
    }
    // The nodes only the unrolled pair terms need.
    let base: Vec<Id> = terms
        .vectors
        .iter()
        .chain(extra_q)
        .chain(extra_u)
        .copied()
        .collect();
    let all: Vec<Id> = base.iter().chain(dq).chain(du).copied().collect();
    let unrolled = c.ir.graph.reachable(&all).len() - c.ir.graph.reachable(&base).len();
    (10 * looped <= PAIRS_AT_MOST * unrolled).then(|| Looped {
        vectors: terms.vectors.clone(),
        extra_q: extra_q.clone(),
        extra_u: extra_u.clone(),
        plan,
    })
}

/// The row `inverse_dynamics_derivatives`: [`inverse_dynamics`], or where loops over the
/// pairs are worth it, the per-motion vectors and what the loops add to ([`Pairs`]).
pub fn inverse_dynamics_row(c: &mut Ctx, how: How) -> Result<Vec<Id>, Error> {
    if how == How::Analytical {
        if let Some(l) = pairs_by_loops(c) {
            c.pairs = Some(l.plan);
            return Ok(l
                .vectors
                .into_iter()
                .chain(l.extra_q)
                .chain(l.extra_u)
                .collect());
        }
    }
    inverse_dynamics(c, how)
}

/// `(∂u̇/∂q, ∂u̇/∂u, ∂u̇/∂τ)` of the forward dynamics, row-major; empty where the model has
/// no analytical derivatives and they are asked.
pub fn forward_dynamics(c: &mut Ctx, how: How) -> Result<Vec<Id>, Error> {
    let (n, n_in) = (c.n, c.n_in);
    // M from the analytical derivatives' composite inertias where the model has them (a dot
    // product per pair, on the `Y S` the derivatives take anyway: spatial chains 8 / 16 / 32
    // 13,226 → 11,686, 56,554 → 45,495, 314,874 → 236,018 operations), else the rows'.
    // Forward mode keeps the rows' (measured: UR5, whose plan takes forward mode, 3,760
    // operations with the rows' M and 4,273 with the composite one, whose inertias forward
    // mode does not share).
    let mass: Vec<Vec<Id>> = match (&c.ir.composite_mass, how) {
        (Some(m), How::Analytical) => m.chunks(n.max(1)).map(<[Id]>::to_vec).collect(),
        (None, How::Analytical) => return Ok(Vec::new()),
        _ => c.ir.rows.mass.clone(),
    };
    let factor = factor(&mut c.ir.graph, &mass)?;
    let nonzero: usize = factor.l.iter().map(|r| r.iter().flatten().count()).sum();
    let by_loops = (2 * n + n_in) * (4 * nonzero + n) > COLUMNS_BY_LOOPS_ABOVE;
    // ∂τ_ID/∂q and ∂τ_ID/∂u, row-major; where the loops take the pair terms, only what is
    // added to them (the loops subtract them from the right-hand sides).
    let pairs = match (by_loops, how) {
        (true, How::Analytical) => pairs_by_loops(c),
        _ => None,
    };
    let (vectors, d) = match pairs {
        Some(mut l) => {
            l.plan.negate = true;
            c.pairs = Some(l.plan);
            (l.vectors, l.extra_q.into_iter().chain(l.extra_u).collect())
        }
        None => (Vec::new(), inverse_dynamics(c, how)?),
    };
    if d.is_empty() {
        return Ok(Vec::new());
    }
    let (tq, tu) = d.split_at(n * n);
    let forces = c.ir.rows.forces.clone();
    // ∂E/∂x, one column per x.
    let mut cols: Vec<Vec<Id>> = Vec::with_capacity(2 * n + n_in);
    for l in 0..n {
        let mut col = Vec::with_capacity(n);
        for i in 0..n {
            let f = c.ir.partial_q(forces[i], l)?;
            col.push(c.ir.graph.sub(f, tq[i * n + l]));
        }
        cols.push(col);
    }
    for l in 0..n {
        let mut col = Vec::with_capacity(n);
        for i in 0..n {
            let f = c.ir.partial(forces[i], Var::Rate(l))?;
            col.push(c.ir.graph.sub(f, tu[i * n + l]));
        }
        cols.push(col);
    }
    for k in 0..n_in {
        let col = (0..n)
            .map(|i| c.ir.partial(forces[i], Var::Input(k)))
            .collect::<Result<Vec<_>, _>>()?;
        cols.push(col);
    }
    // u̇ by the same LDLᵀ the columns take (one more column, where the articulated-body
    // algorithm would repeat the factorization's work): `Q − τ_ID(q, u, 0)` by the recursion
    // where the model has it.
    let rhs = match crate::table::recursive_rhs(c)? {
        Some(rhs) => rhs,
        None => c.rhs.clone(),
    };
    let accel = solve(&mut c.ir.graph, &factor, &[rhs], &[None]).remove(0);
    let at: HashMap<Var, Id> = (0..n).map(|j| (Var::Accel(j), accel[j])).collect();
    let flat: Vec<Id> = vectors
        .iter()
        .chain(cols.iter().flatten())
        .copied()
        .collect();
    let flat = c.ir.graph.substitute(&flat, &at);
    let (vectors, flat) = flat.split_at(vectors.len());
    let cols: Vec<Vec<Id>> = flat.chunks(n).map(<[Id]>::to_vec).collect();
    // ∂u̇/∂τ_k is column r of M⁻¹ where τ_k drives coordinate r alone: half of each such
    // column is another's row (M⁻¹ is symmetric), taken from it instead of solved.
    let units: Vec<Option<usize>> = cols
        .iter()
        .enumerate()
        .map(|(k, col)| match k < 2 * n {
            true => None,
            false => unit(&mut c.ir.graph, col),
        })
        .collect();
    // Row-major blocks: ∂u̇_i/∂q_l, then ∂u̇_i/∂u_l, then ∂u̇_i/∂τ_k.
    let blocks = [(0, n), (n, n), (2 * n, n_in)];
    if by_loops {
        // The pairs' vectors, the right-hand sides, then the factor: the printers add the
        // pairs and solve by loops.
        let mut out: Vec<Id> = vectors.to_vec();
        out.extend(blocks.iter().flat_map(|&(from, width)| {
            let cols = &cols[from..from + width];
            (0..n).flat_map(move |i| cols.iter().map(move |col| col[i]))
        }));
        out.extend(factor.packed(&mut c.ir.graph));
        c.columns = Some(Columns {
            n,
            widths: blocks.iter().map(|&(_, w)| w).collect(),
            ops: 0,
        });
        return Ok(out);
    }
    let x = solve(&mut c.ir.graph, &factor, &cols, &units);
    let mut out = Vec::with_capacity(n * (2 * n + n_in));
    for (from, width) in blocks {
        for i in 0..n {
            for col in &x[from..from + width] {
                out.push(col[i]);
            }
        }
    }
    Ok(out)
}

/// The coordinate `r` where `col` is the unit vector `e_r`, else `None`.
fn unit(g: &mut Graph, col: &[Id]) -> Option<usize> {
    let one = g.one();
    let mut nonzero = col.iter().enumerate().filter(|(_, &x)| !g.is_zero(x));
    match (nonzero.next(), nonzero.next()) {
        (Some((r, &x)), None) if x == one => Some(r),
        _ => None,
    }
}

/// `M = Lᵀ D L` eliminated from the last coordinate to the first (a tree numbers parents
/// before children, so its factor has no fill-in), structural zeros skipped by the graph's
/// folding: elimination index `i` is coordinate `p[i] = n − 1 − i`.
struct Factor {
    p: Vec<usize>,
    /// `l[i][k]`, `k < i`, in elimination indices (`None`: structurally zero).
    l: Vec<Vec<Option<Id>>>,
    /// The reciprocal pivots.
    inv: Vec<Id>,
}

fn factor(g: &mut Graph, m: &[Vec<Id>]) -> Result<Factor, Error> {
    let n = m.len();
    // Eliminating in reversed order is the usual LDLᵀ of the reversed matrix.
    let p: Vec<usize> = (0..n).rev().collect();
    let a = |i: usize, j: usize| m[p[i]][p[j]];
    let mut l = vec![vec![None::<Id>; n]; n];
    let mut w = vec![vec![None::<Id>; n]; n];
    let mut inv = Vec::with_capacity(n);
    for j in 0..n {
        let mut d = a(j, j);
        for k in 0..j {
            if let (Some(ljk), Some(wjk)) = (l[j][k], w[j][k]) {
                let t = g.mul(ljk, wjk);
                d = g.sub(d, t);
            }
        }
        let dj = g.inv(d)?;
        inv.push(dj);
        for i in j + 1..n {
            let mut s = a(i, j);
            for k in 0..j {
                if let (Some(lik), Some(wjk)) = (l[i][k], w[j][k]) {
                    let t = g.mul(lik, wjk);
                    s = g.sub(s, t);
                }
            }
            if !g.is_zero(s) {
                w[i][j] = Some(s);
                l[i][j] = Some(g.mul(s, dj));
            }
        }
    }
    Ok(Factor { p, l, inv })
}

impl Factor {
    /// Forward substitution of the column `b` (coordinate order), in elimination order.
    fn forward(&self, g: &mut Graph, b: &[Id]) -> Vec<Id> {
        let n = self.p.len();
        let mut y = vec![g.zero(); n];
        for i in 0..n {
            let mut s = b[self.p[i]];
            for k in 0..i {
                if let Some(lik) = self.l[i][k] {
                    let t = g.mul(lik, y[k]);
                    s = g.sub(s, t);
                }
            }
            y[i] = s;
        }
        y
    }

    /// The factor as the column solve by loops reads it (`unicycle_dynamics::columns`): the
    /// strict lower triangle row by row, then the reciprocal pivots.
    fn packed(&self, g: &mut Graph) -> Vec<Id> {
        let n = self.p.len();
        let zero = g.zero();
        let l = (0..n).flat_map(|i| (0..i).map(move |k| (i, k)));
        l.map(|(i, k)| self.l[i][k].unwrap_or(zero))
            .chain(self.inv.iter().copied())
            .collect()
    }
}

/// `M X = B` for the columns `B` by the [`Factor`] of `M`. A column that is the unit vector
/// `e_r` (`units`) is column `r` of `M⁻¹`: its entries in the rows eliminated before `r`'s
/// are taken from the other unit columns by symmetry where those are solved too (about
/// `n³/3` products fewer when every coordinate has one).
fn solve(g: &mut Graph, f: &Factor, cols: &[Vec<Id>], units: &[Option<usize>]) -> Vec<Vec<Id>> {
    let Factor { p, l, inv } = f;
    let n = p.len();
    // The elimination index of each unit column's coordinate, and the unit column of each
    // elimination index (where there is one).
    let mut pos = vec![0; n];
    for (i, &r) in p.iter().enumerate() {
        pos[r] = i;
    }
    let mut unit_at: Vec<Option<usize>> = vec![None; n];
    for (c, u) in units.iter().enumerate() {
        if let Some(r) = *u {
            unit_at[pos[r]].get_or_insert(c);
        }
    }
    // Forward substitution, and the back substitution's rows from the last down to the unit
    // column's own (all rows of a column that is not a unit).
    let mut xs: Vec<Vec<Option<Id>>> = Vec::with_capacity(cols.len());
    for (b, u) in cols.iter().zip(units) {
        let y = f.forward(g, b);
        let own = u.map_or(0, |r| pos[r]);
        let mut x = vec![None; n];
        for i in (own..n).rev() {
            x[i] = Some(back(g, l, inv, &y, &x, i));
        }
        xs.push(x);
    }
    // The rows above a unit column's own: by symmetry from the unit column of that row, or
    // solved where it has none. `y` is not needed again: those rows take `y_i = 0`, since
    // the forward substitution of `e_r` is zero before `r`'s index.
    let zero = g.zero();
    let y0 = vec![zero; n];
    let mut out = Vec::with_capacity(cols.len());
    for c in 0..cols.len() {
        if let Some(r) = units[c] {
            let j = pos[r];
            for i in (0..j).rev() {
                let v = match unit_at[i].and_then(|other| xs[other][j]) {
                    Some(v) => v,
                    None => back(g, l, inv, &y0, &xs[c], i),
                };
                xs[c][i] = Some(v);
            }
        }
        let mut col = vec![zero; n];
        for i in 0..n {
            col[p[i]] = xs[c][i].unwrap_or(zero);
        }
        out.push(col);
    }
    out
}

/// Row `i` of the back substitution `x_i = y_i / d_i − Σ_{k > i} l_ki x_k` (rows below `i`
/// already solved).
fn back(
    g: &mut Graph,
    l: &[Vec<Option<Id>>],
    inv: &[Id],
    y: &[Id],
    x: &[Option<Id>],
    i: usize,
) -> Id {
    let mut s = g.mul(y[i], inv[i]);
    for k in i + 1..l.len() {
        if let (Some(lki), Some(xk)) = (l[k][i], x[k]) {
            let t = g.mul(lki, xk);
            s = g.sub(s, t);
        }
    }
    s
}
