//! An unrolled LDLᵀ solve specialised to the mass matrix's structural zeros.
//!
//! Pivots whose diagonal entry is a parameter-only constant and which are mutually uncoupled
//! come first: their pivot is that constant, so its reciprocal is hoisted into `Model::new`
//! (the constants' `inv<i>`) and costs no division per call. The other rows follow by density (sparse
//! rows first, the dense yaw row last), which keeps fill-in and the chain of dependent
//! divisions short — for the unicycle ψ, η hoisted, then θ and β independent, then φ: two
//! divisions deep. Structurally zero entries of L are never computed. No square roots:
//! `M = L D Lᵀ` with unit lower triangular L.

/// Pivot order: hoisted rows first, then rows with fewer structural non-zeros (ties: original
/// order).
fn order(nz: &[Vec<bool>], hoisted: &[usize]) -> Vec<usize> {
    let mut p: Vec<usize> = (0..nz.len()).collect();
    p.sort_by_key(|&i| {
        (
            !hoisted.contains(&i),
            nz[i].iter().filter(|&&b| b).count(),
            i,
        )
    });
    p
}

/// The rows whose pivots can be hoisted: constant diagonal (`constant[i]`), greedily chosen so
/// that no two are coupled (then no elimination step changes them).
pub fn hoistable(nz: &[Vec<bool>], constant: &[bool]) -> Vec<usize> {
    let mut out: Vec<usize> = Vec::new();
    for i in 0..nz.len() {
        if constant[i] && nz[i][i] && out.iter().all(|&j| !nz[i][j]) {
            out.push(i);
        }
    }
    out
}

/// The solve of `m x = rhs` as language-neutral steps.
#[derive(Clone, Debug)]
pub struct Solve {
    /// Entries `(r, c)`, `c <= r`, of M's lower triangle that the solve reads (`m<r>_<c>`).
    pub reads: Vec<(usize, usize)>,
    pub steps: Vec<Step>,
    /// The solution's variables in the original coordinate order.
    pub outputs: Vec<String>,
}

/// One step of the solve. Names: `m<r>_<c>` (entries of M), `b<i>` (rhs), then the steps' own.
#[derive(Clone, Debug)]
pub enum Step {
    /// `name = base − Σ a·b`.
    Let {
        name: String,
        base: Base,
        minus: Vec<(String, String)>,
    },
    /// Fail unless `d` is positive and finite (`NotPositiveDefinite`); then `inv = 1 / d`.
    Pivot { d: String, inv: String },
}

impl Solve {
    /// Its operations: a multiplication and a subtraction per term subtracted, a
    /// multiplication per product, a division per pivot.
    pub fn ops(&self) -> crate::dag::Ops {
        let mut ops = crate::dag::Ops::default();
        for step in &self.steps {
            match step {
                Step::Let { base, minus, .. } => {
                    ops.muls += minus.len() + usize::from(matches!(base, Base::Product(..)));
                    ops.adds += minus.len();
                }
                Step::Pivot { .. } => ops.divs += 1,
            }
        }
        ops
    }
}

/// The first term of a [`Step::Let`].
#[derive(Clone, Debug)]
pub enum Base {
    Var(String),
    Zero,
    Product(String, String),
    /// The hoisted reciprocal pivot of this row of M (`inv<row>` of the constants).
    Hoisted(usize),
}

/// Solves `m x = rhs`; a non-positive or non-finite pivot fails. The `hoisted` rows take
/// their reciprocal pivot from the constants.
pub fn solve(nz: &[Vec<bool>], hoisted: &[usize]) -> Solve {
    let n = nz.len();
    let p = order(nz, hoisted);
    let a = |i: usize, j: usize| nz[p[i]][p[j]];
    // Structural pattern of L (strictly lower), with fill-in.
    let mut l = vec![vec![false; n]; n];
    for j in 0..n {
        for i in (j + 1)..n {
            l[i][j] = a(i, j) || (0..j).any(|k| l[i][k] && l[j][k]);
        }
    }
    let m_at = |i: usize, j: usize| format!("m{}_{}", p[i].max(p[j]), p[i].min(p[j]));
    let mut reads = Vec::new();
    for r in 0..n {
        for c in 0..=r {
            if nz[r][c] && !(r == c && hoisted.contains(&r)) {
                reads.push((r, c));
            }
        }
    }
    let mut steps = Vec::new();
    let let_ =
        |name: String, base: Base, minus: Vec<(String, String)>| Step::Let { name, base, minus };
    for j in 0..n {
        let (d, inv) = (format!("d{j}"), format!("inv{j}"));
        if hoisted.contains(&p[j]) {
            steps.push(let_(inv.clone(), Base::Hoisted(p[j]), vec![]));
        } else {
            let minus = (0..j)
                .filter(|&k| l[j][k])
                .map(|k| (format!("l{j}_{k}"), format!("w{j}_{k}")))
                .collect();
            steps.push(let_(d.clone(), Base::Var(m_at(j, j)), minus));
            steps.push(Step::Pivot {
                d,
                inv: inv.clone(),
            });
        }
        for i in (j + 1)..n {
            if !l[i][j] {
                continue;
            }
            let base = if a(i, j) {
                Base::Var(m_at(i, j))
            } else {
                Base::Zero
            };
            let minus = (0..j)
                .filter(|&k| l[i][k] && l[j][k])
                .map(|k| (format!("l{i}_{k}"), format!("w{j}_{k}")))
                .collect();
            // w = L·D, kept for the later columns.
            let (lij, wij) = (format!("l{i}_{j}"), format!("w{i}_{j}"));
            steps.push(let_(wij.clone(), base, minus));
            steps.push(let_(lij, Base::Product(wij, inv.clone()), vec![]));
        }
    }
    // L y = P b; z = D⁻¹ y; Lᵀ x = z.
    for i in 0..n {
        let minus = (0..i)
            .filter(|&k| l[i][k])
            .map(|k| (format!("l{i}_{k}"), format!("y{k}")))
            .collect();
        steps.push(let_(
            format!("y{i}"),
            Base::Var(format!("b{}", p[i])),
            minus,
        ));
    }
    for i in (0..n).rev() {
        let minus = ((i + 1)..n)
            .filter(|&k| l[k][i])
            .map(|k| (format!("l{k}_{i}"), format!("x{k}")))
            .collect();
        steps.push(let_(
            format!("x{i}"),
            Base::Product(format!("y{i}"), format!("inv{i}")),
            minus,
        ));
    }
    let mut inv_p = vec![0; n];
    for (i, &pi) in p.iter().enumerate() {
        inv_p[pi] = i;
    }
    Solve {
        reads,
        steps,
        outputs: (0..n).map(|r| format!("x{}", inv_p[r])).collect(),
    }
}
