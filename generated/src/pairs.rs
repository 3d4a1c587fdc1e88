//! The pair terms of the inverse dynamics' derivatives `(∂τ/∂q, ∂τ/∂u)` by loops over the
//! pairs of motions, from per-motion vectors the straight-line code has computed: what a
//! large model's `inverse_dynamics_derivatives` and `forward_dynamics_derivatives` do after
//! their straight-line part (unrolled, a 32-link chain's pair terms are about 38,000
//! operations of code, a dot product of 6-vectors at a time, that outgrows the caches). The
//! CLI's interpreted path includes this file too (by path), so that it is written once; the C
//! and MATLAB printers spell the same loops.
//!
//! The vectors are those of the analytical derivatives (Carpentier and Mansard's, in world
//! axes; `unicycle_derive`'s `structured::PairTerms`): per motion `e`, [`STRIDE`] numbers, the
//! 6-vectors `w`, `c`, `S`, `Ṡ` (the column side) and `β`, `Y S`, `φ`, `ψ` (the row side).
//! For each motion `i` and each `j` at or above it (`i`, then up the parents):
//! `∂τ_i/∂q_j += w_j·β_i − c_j·(Y S)_i`, `∂τ_i/∂u_j += 2 Ṡ_j·(Y S)_i − S_j·β_i`, and for
//! `j ≠ i`, `∂τ_j/∂q_i += S_j·φ_i`, `∂τ_j/∂u_i += S_j·ψ_i`.

/// Numbers per motion: eight 6-vectors.
pub const STRIDE: usize = 48;

/// The parent of a motion on the base.
pub const NONE: usize = usize::MAX;

/// Adds `sign` times the pair terms to the row-major `n × n` `dq` and `du` (which hold what
/// the straight-line code put there: zero, or a joint damper's part). `coord[e]` is motion
/// `e`'s coordinate and `parent[e]` its parent motion (before it) or [`NONE`]. Tables that do
/// not fit (a coordinate out of range, a parent not before its child, arrays too short) leave
/// `dq` and `du` as they are.
#[inline(never)]
pub fn accumulate<T>(
    p: &[T],
    coord: &[usize],
    parent: &[usize],
    n: usize,
    sign: T,
    dq: &mut [T],
    du: &mut [T],
) where
    T: Copy
        + Default
        + core::ops::Add<Output = T>
        + core::ops::Sub<Output = T>
        + core::ops::Mul<Output = T>,
{
    let count = coord.len();
    let fits = p.len() >= STRIDE * count
        && parent.len() == count
        && dq.len() >= n * n
        && du.len() >= n * n
        && coord.iter().all(|&c| c < n)
        && parent.iter().enumerate().all(|(e, &p)| p == NONE || p < e);
    if !fits {
        return;
    }
    let six = |v: &[T], at: usize| -> [T; 6] { core::array::from_fn(|k| v[at + k]) };
    let dot = |a: &[T; 6], b: &[T; 6]| {
        let mut s = a[0] * b[0];
        for k in 1..6 {
            s = s + a[k] * b[k];
        }
        s
    };
    for i in 0..count {
        let at = STRIDE * i;
        let (beta, gamma) = (six(p, at + 24), six(p, at + 30));
        let (phi, psi) = (six(p, at + 36), six(p, at + 42));
        let ci = coord[i];
        let mut j = i;
        loop {
            let at = STRIDE * j;
            let (w, c, s, sd) = (six(p, at), six(p, at + 6), six(p, at + 12), six(p, at + 18));
            let cj = coord[j];
            let (k, kt) = (ci * n + cj, cj * n + ci);
            dq[k] = dq[k] + sign * (dot(&w, &beta) - dot(&c, &gamma));
            let sdg = dot(&sd, &gamma);
            du[k] = du[k] + sign * (sdg + sdg - dot(&s, &beta));
            if j != i {
                dq[kt] = dq[kt] + sign * dot(&s, &phi);
                du[kt] = du[kt] + sign * dot(&s, &psi);
            }
            match parent[j] {
                NONE => break,
                up => j = up,
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Against the formulas written out for a small tree (motion 2 and 1 both on 0, coordinates
    /// permuted): every entry, the untouched ones (1 and 2 are not related) kept.
    #[test]
    fn sums_the_pairs_of_a_tree() {
        let mut seed = 11u64;
        let mut rand = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let p: [f64; 3 * STRIDE] = core::array::from_fn(|_| rand());
        let (coord, parent) = ([2, 0, 1], [NONE, 0, 0]);
        let n = 3;
        let start: [f64; 9] = core::array::from_fn(|_| rand());
        let (mut dq, mut du) = (start, start);
        accumulate(&p, &coord, &parent, n, -1.0, &mut dq, &mut du);
        let v = |e: usize, which: usize| -> [f64; 6] {
            core::array::from_fn(|k| p[STRIDE * e + 6 * which + k])
        };
        let dot = |a: [f64; 6], b: [f64; 6]| (0..6).map(|k| a[k] * b[k]).sum::<f64>();
        let (mut want_q, mut want_u) = (start, start);
        for (i, j) in [(0, 0), (1, 1), (2, 2), (1, 0), (2, 0)] {
            let (ci, cj) = (coord[i], coord[j]);
            want_q[ci * n + cj] -= dot(v(j, 0), v(i, 4)) - dot(v(j, 1), v(i, 5));
            want_u[ci * n + cj] -= 2.0 * dot(v(j, 3), v(i, 5)) - dot(v(j, 2), v(i, 4));
            if i != j {
                want_q[cj * n + ci] -= dot(v(j, 2), v(i, 6));
                want_u[cj * n + ci] -= dot(v(j, 2), v(i, 7));
            }
        }
        for k in 0..n * n {
            assert!((dq[k] - want_q[k]).abs() < 1e-14, "dq {k}");
            assert!((du[k] - want_u[k]).abs() < 1e-14, "du {k}");
        }
        // A parent after its child: nothing written.
        let before = dq;
        accumulate(&p, &coord, &[1, NONE, 0], n, 1.0, &mut dq, &mut du);
        assert_eq!(dq, before);
    }
}
