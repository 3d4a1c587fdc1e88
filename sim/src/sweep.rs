//! Stability across a parameter: the eigenvalues of the linearization `A(v)` at evenly spaced
//! values of one quantity `v` (a speed, a parameter), the stability boundaries between them
//! found to 1e-12 relative, and the stable intervals. Independent of how `A` is obtained (the
//! CLI passes generated Jacobians or the constrained model's exact linearization).
//!
//! - **Structural zeros**: states whose columns of `A` are zero at every value (ignorable
//!   coordinates: yaw, wheel angles), found by repeatedly removing a zero column with its row.
//!   That removal is exact (the removed block is strictly triangular, so each contributes one
//!   zero eigenvalue); the remaining eigenvalues are those of the reduced matrix.
//! - **Unstable count**: eigenvalues with real part above `1e-7 · max(1, max |λ|)` (below that
//!   a real part is roundoff).
//! - **Crossings**: where the count changes between two steps, bisection on the count, then
//!   (a real part that passes the imaginary axis transversally) bisection on the sign of the
//!   real part nearest zero, to 1e-12 relative. A pair that meets at the origin and leaves
//!   along the imaginary axis (the rolling wheel's critical spin) has a real part that vanishes
//!   like a square root, so the count alone locates it to ~1e-14.

use nalgebra::DMatrix;

use crate::linearize::eigenvalues;
use crate::Error;

/// How an eigenvalue crosses the imaginary axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// A real eigenvalue through zero.
    Real,
    /// A complex pair through the imaginary axis (a Hopf point).
    Oscillatory,
}

impl Kind {
    pub fn name(self) -> &'static str {
        match self {
            Kind::Real => "real",
            Kind::Oscillatory => "oscillatory",
        }
    }
}

/// One stability boundary.
#[derive(Clone, Debug, PartialEq)]
pub struct Crossing {
    pub value: f64,
    pub kind: Kind,
    /// `|Im λ|` of the crossing eigenvalue there [rad/s] (0 for a real crossing).
    pub frequency: f64,
    /// Eigenvalues with positive real part just below and just above `value`.
    pub unstable_below: usize,
    pub unstable_above: usize,
}

/// The result of a sweep.
#[derive(Clone, Debug)]
pub struct Sweep {
    /// The varied quantity's name.
    pub vary: String,
    pub values: Vec<f64>,
    /// Per value, the eigenvalues without the structural zeros, matched from value to value
    /// (index `k` is one branch, continuous in `v`).
    pub eigenvalues: Vec<Vec<(f64, f64)>>,
    /// States whose columns of `A` are zero at every value: one zero eigenvalue each, left out
    /// of `eigenvalues`.
    pub structural: Vec<String>,
    /// Eigenvalues with positive real part, per value.
    pub unstable: Vec<usize>,
    pub crossings: Vec<Crossing>,
    /// Maximal intervals of `v` (within the swept range) where no eigenvalue has positive real
    /// part.
    pub stable: Vec<(f64, f64)>,
}

/// `steps` evenly spaced values from `from` to `to` (both included).
pub fn grid(from: f64, to: f64, steps: usize) -> Vec<f64> {
    if steps < 2 {
        return vec![from];
    }
    (0..steps)
        .map(|k| {
            if k + 1 == steps {
                to
            } else {
                from + (to - from) * k as f64 / (steps - 1) as f64
            }
        })
        .collect()
}

/// The states that [`Sweep::structural`] describes, as indices: repeatedly a column that is
/// zero (relative to the matrix' largest entry) in every matrix, among the rows still kept.
fn structural_states(mats: &[DMatrix<f64>]) -> Vec<usize> {
    let n = mats.first().map_or(0, |m| m.nrows());
    let zero = |m: &DMatrix<f64>, r: usize, c: usize| {
        let scale = m.amax().max(1.0);
        m[(r, c)].abs() <= 1e-12 * scale
    };
    let mut removed: Vec<usize> = Vec::new();
    loop {
        let next = (0..n).find(|&c| {
            !removed.contains(&c)
                && mats.iter().all(|m| {
                    (0..n)
                        .filter(|r| !removed.contains(r))
                        .all(|r| zero(m, r, c))
                })
        });
        match next {
            Some(c) => removed.push(c),
            None => break,
        }
    }
    removed.sort_unstable();
    removed
}

/// `A` without the rows and columns of `removed`.
fn reduced(a: &DMatrix<f64>, removed: &[usize]) -> DMatrix<f64> {
    let keep: Vec<usize> = (0..a.nrows()).filter(|k| !removed.contains(k)).collect();
    DMatrix::from_fn(keep.len(), keep.len(), |r, c| a[(keep[r], keep[c])])
}

/// Roundoff level of real parts: `1e-7 · max(1, max |λ|)`.
fn tolerance(ev: &[(f64, f64)]) -> f64 {
    1e-7 * ev.iter().map(|(r, i)| r.hypot(*i)).fold(1.0f64, f64::max)
}

fn unstable_count(ev: &[(f64, f64)]) -> usize {
    let t = tolerance(ev);
    ev.iter().filter(|(re, _)| *re > t).count()
}

/// The eigenvalue nearest the imaginary axis (of two with the same distance, the one with the
/// larger real part).
fn nearest_axis(ev: &[(f64, f64)]) -> Option<(f64, f64)> {
    ev.iter().copied().min_by(|a, b| {
        a.0.abs()
            .total_cmp(&b.0.abs())
            .then(b.0.total_cmp(&a.0))
            .then(b.1.abs().total_cmp(&a.1.abs()))
    })
}

/// Orders `next` so that entry `k` continues branch `k` of `prev`: greedily the closest pairs
/// first (in the complex plane).
fn match_branches(prev: &[(f64, f64)], next: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let n = prev.len().min(next.len());
    if prev.len() != next.len() {
        return next.to_vec();
    }
    let mut pairs: Vec<(f64, usize, usize)> = Vec::with_capacity(n * n);
    for (i, p) in prev.iter().enumerate() {
        for (j, q) in next.iter().enumerate() {
            pairs.push(((p.0 - q.0).hypot(p.1 - q.1), i, j));
        }
    }
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2)));
    let mut out = vec![None; n];
    let mut used = vec![false; n];
    for (_, i, j) in pairs {
        if out[i].is_none() && !used[j] {
            out[i] = Some(next[j]);
            used[j] = true;
        }
    }
    out.into_iter().map(|v| v.unwrap_or((0.0, 0.0))).collect()
}

/// Linearizes at every value of `values` (`a_at(v)` is `A` at `v`; `states` names its rows),
/// finds the crossings between steps and the stable intervals.
pub fn sweep(
    vary: &str,
    values: &[f64],
    states: &[String],
    mut a_at: impl FnMut(f64) -> Result<DMatrix<f64>, Error>,
) -> Result<Sweep, Error> {
    if values.is_empty() {
        return Err(Error::Input("sweep: no values".into()));
    }
    let at = |v: f64, e: Error| Error::Design(format!("at {vary} = {v}: {e}"));
    let mats: Vec<DMatrix<f64>> = values
        .iter()
        .map(|&v| a_at(v).map_err(|e| at(v, e)))
        .collect::<Result<_, _>>()?;
    if let Some(m) = mats
        .iter()
        .find(|m| m.nrows() != states.len() || !m.is_square())
    {
        return Err(Error::Design(format!(
            "sweep: A is {}x{} for {} states",
            m.nrows(),
            m.ncols(),
            states.len()
        )));
    }
    let removed = structural_states(&mats);
    let eig = |v: f64, a: &DMatrix<f64>| -> Result<Vec<(f64, f64)>, Error> {
        let r = reduced(a, &removed);
        if r.nrows() == 0 {
            return Ok(Vec::new());
        }
        eigenvalues(&r).map_err(|e| at(v, e))
    };
    let mut ev: Vec<Vec<(f64, f64)>> = Vec::with_capacity(values.len());
    for (v, a) in values.iter().zip(&mats) {
        let e = eig(*v, a)?;
        let e = match ev.last() {
            Some(prev) => match_branches(prev, &e),
            None => e,
        };
        ev.push(e);
    }
    let unstable: Vec<usize> = ev.iter().map(|e| unstable_count(e)).collect();
    let mut eval = |v: f64| -> Result<Vec<(f64, f64)>, Error> {
        let a = a_at(v).map_err(|e| at(v, e))?;
        eig(v, &a)
    };
    let mut crossings = Vec::new();
    for k in 1..values.len() {
        if unstable[k] != unstable[k - 1] {
            crossings.push(locate(
                &mut eval,
                (values[k - 1], unstable[k - 1]),
                (values[k], unstable[k]),
            )?);
        }
    }
    let stable = stable_intervals(values, &crossings, &mut eval)?;
    Ok(Sweep {
        vary: vary.to_string(),
        values: values.to_vec(),
        eigenvalues: ev,
        structural: removed.iter().map(|&k| states[k].clone()).collect(),
        unstable,
        crossings,
        stable,
    })
}

/// Relative width at which the bisections stop.
const REL: f64 = 1e-13;

fn width_ok(lo: f64, hi: f64) -> bool {
    (hi - lo).abs() <= REL * lo.abs().max(hi.abs()).max(1e-300)
}

/// The crossing between `(lo, count)` and `(hi, count)` with different counts.
fn locate(
    eval: &mut impl FnMut(f64) -> Result<Vec<(f64, f64)>, Error>,
    (mut lo, c_lo): (f64, usize),
    (mut hi, c_hi): (f64, usize),
) -> Result<Crossing, Error> {
    let (lo0, hi0) = (lo, hi);
    // 1. Bisection on the count.
    for _ in 0..200 {
        if width_ok(lo, hi) {
            break;
        }
        let mid = 0.5 * (lo + hi);
        if mid <= lo.min(hi) || mid >= lo.max(hi) {
            break;
        }
        if unstable_count(&eval(mid)?) == c_lo {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let mut value = 0.5 * (lo + hi);
    // 2. A transversal crossing: the count changed where the real part passed the roundoff
    //    band, not zero; bisect on the sign of the real part nearest the axis.
    let real_nearest = |ev: &[(f64, f64)]| nearest_axis(ev).map(|(re, _)| re);
    let noise = |ev: &[(f64, f64)]| 1e-10 * ev.iter().map(|(r, i)| r.hypot(*i)).fold(1.0, f64::max);
    let span = (hi0 - lo0).abs();
    let mut d = 1e-9 * value.abs().max(span);
    while d <= 0.5 * span {
        let (a, b) = (value - d, value + d);
        let (ea, eb) = (eval(a)?, eval(b)?);
        if let (Some(ra), Some(rb)) = (real_nearest(&ea), real_nearest(&eb)) {
            if ra.signum() != rb.signum() && ra.abs() > noise(&ea) && rb.abs() > noise(&eb) {
                let (mut l, mut h, sl) = (a, b, ra.signum());
                for _ in 0..200 {
                    if width_ok(l, h) {
                        break;
                    }
                    let m = 0.5 * (l + h);
                    if m <= l || m >= h {
                        break;
                    }
                    match real_nearest(&eval(m)?) {
                        Some(r) if r.signum() == sl => l = m,
                        _ => h = m,
                    }
                }
                value = 0.5 * (l + h);
                break;
            }
        }
        d *= 10.0;
    }
    let ev = eval(value)?;
    let (_, im) = nearest_axis(&ev).unwrap_or((0.0, 0.0));
    // A pair meeting at zero and leaving along the imaginary axis is found where its
    // frequency is still of the order of the roundoff band (it grows like a square root
    // from the crossing): a Hopf pair crosses at a frequency far above that band, on both
    // sides. Both sides are looked at too: where the pair meets a neutral (zero) eigenvalue
    // the three are defective at the crossing, their roundoff grows like ε^(1/3), and the
    // count changes a little past it, on the imaginary side.
    let side = 1e-3 * span;
    let mut oscillatory = im.abs() > 100.0 * tolerance(&ev);
    for v in [value - side, value + side] {
        if oscillatory {
            let e = eval(v)?;
            let (_, im) = nearest_axis(&e).unwrap_or((0.0, 0.0));
            oscillatory = im.abs() > 100.0 * tolerance(&e);
        }
    }
    let ascending = hi0 > lo0;
    let (below, above) = if ascending {
        (c_lo, c_hi)
    } else {
        (c_hi, c_lo)
    };
    Ok(Crossing {
        value,
        kind: if oscillatory {
            Kind::Oscillatory
        } else {
            Kind::Real
        },
        frequency: if oscillatory { im.abs() } else { 0.0 },
        unstable_below: below,
        unstable_above: above,
    })
}

/// The stable pieces of the swept range between the crossings (each piece judged at its
/// midpoint), adjacent ones merged.
fn stable_intervals(
    values: &[f64],
    crossings: &[Crossing],
    eval: &mut impl FnMut(f64) -> Result<Vec<(f64, f64)>, Error>,
) -> Result<Vec<(f64, f64)>, Error> {
    let (first, last) = (values[0], values[values.len() - 1]);
    let (lo, hi) = (first.min(last), first.max(last));
    let mut cuts: Vec<f64> = vec![lo];
    let mut inner: Vec<f64> = crossings.iter().map(|c| c.value).collect();
    inner.sort_by(f64::total_cmp);
    cuts.extend(inner);
    cuts.push(hi);
    let mut out: Vec<(f64, f64)> = Vec::new();
    for w in cuts.windows(2) {
        let (a, b) = (w[0], w[1]);
        if b <= a {
            continue;
        }
        if unstable_count(&eval(0.5 * (a + b))?) == 0 {
            match out.last_mut() {
                Some(last) if last.1 == a => last.1 = b,
                _ => out.push((a, b)),
            }
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `A(v)` with eigenvalues `v - 1 ± 2i` (Hopf at v = 1), `3 - v` (real crossing at 3, from
    /// unstable to stable... then stable), and a structural zero state whose column is zero.
    fn a_of(v: f64) -> DMatrix<f64> {
        DMatrix::from_row_slice(
            4,
            4,
            &[
                v - 1.0,
                -2.0,
                0.0,
                0.0,
                2.0,
                v - 1.0,
                0.0,
                0.0,
                0.5,
                0.0,
                2.5 - v,
                0.0,
                1.0,
                0.3,
                0.2,
                0.0,
            ],
        )
    }

    #[test]
    fn hopf_and_real_crossings_to_1e12() {
        let states: Vec<String> = ["a", "b", "c", "z"].map(String::from).to_vec();
        let s = sweep("v", &grid(0.0, 4.0, 9), &states, |v| Ok(a_of(v))).unwrap();
        assert_eq!(s.structural, ["z"]);
        assert_eq!(s.crossings.len(), 2, "{:?}", s.crossings);
        let h = &s.crossings[0];
        assert_eq!(h.kind, Kind::Oscillatory);
        assert!((h.value - 1.0).abs() < 1e-12, "{}", h.value);
        assert!((h.frequency - 2.0).abs() < 1e-9);
        assert_eq!((h.unstable_below, h.unstable_above), (1, 3));
        let r = &s.crossings[1];
        assert_eq!(r.kind, Kind::Real);
        assert!((r.value - 2.5).abs() < 1e-12 * 2.5, "{}", r.value);
        assert_eq!((r.unstable_below, r.unstable_above), (3, 2));
        // Stable nowhere: below 1 the real root is positive, above 1 the pair.
        assert!(s.stable.is_empty(), "{:?}", s.stable);
    }

    #[test]
    fn stable_window_between_two_crossings() {
        // λ = (1 - v) ± i and λ = v - 3: stable for 1 < v < 3.
        let a = |v: f64| {
            DMatrix::from_row_slice(
                3,
                3,
                &[1.0 - v, -1.0, 0.0, 1.0, 1.0 - v, 0.0, 0.0, 0.0, v - 3.0],
            )
        };
        let states: Vec<String> = ["a", "b", "c"].map(String::from).to_vec();
        let s = sweep("v", &grid(0.0, 5.0, 11), &states, |v| Ok(a(v))).unwrap();
        assert!(s.structural.is_empty());
        assert_eq!(s.stable.len(), 1);
        let (lo, hi) = s.stable[0];
        assert!(
            (lo - 1.0).abs() < 1e-12 && (hi - 3.0).abs() < 3e-12,
            "{lo} {hi}"
        );
        assert_eq!(s.unstable[0], 2);
        assert_eq!(s.unstable[10], 1);
    }

    #[test]
    fn square_root_crossing_on_the_imaginary_axis() {
        // λ² = v - 2 (a pair meeting at 0 and leaving along the imaginary axis, as the rolling
        // wheel's at its critical spin): unstable for v < 2, marginal above.
        let a = |v: f64| DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 2.0 - v, 0.0]);
        let states: Vec<String> = ["x", "x_dot"].map(String::from).to_vec();
        let s = sweep("v", &grid(0.0, 4.0, 5), &states, |v| Ok(a(v))).unwrap();
        assert_eq!(s.crossings.len(), 1);
        let c = &s.crossings[0];
        assert_eq!(c.kind, Kind::Real);
        assert!((c.value - 2.0).abs() < 1e-12, "{}", c.value);
        assert_eq!(s.stable.len(), 1);
        assert!((s.stable[0].0 - 2.0).abs() < 1e-12 && s.stable[0].1 == 4.0);
    }

    #[test]
    fn branches_are_matched_between_values() {
        let prev = [(1.0, 0.0), (-1.0, 0.5), (-1.0, -0.5)];
        let next = [(-1.1, -0.52), (0.9, 0.0), (-1.1, 0.52)];
        assert_eq!(
            match_branches(&prev, &next),
            vec![(0.9, 0.0), (-1.1, 0.52), (-1.1, -0.52)]
        );
    }
}
