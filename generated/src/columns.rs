//! `M X = B` for many columns at once, by loops, with a factor of `M` the straight-line code
//! has already taken: what a large model's `forward_dynamics_derivatives` does after its
//! straight-line part (its `3n` columns solved unrolled are `O(n³)` operations of code that
//! outgrows the caches: 32 links, about 200,000 operations). The CLI's interpreted path
//! includes this file too (by path: the code generator cannot depend on this crate), so that
//! it is written once; the C and MATLAB printers spell the same loops.
//!
//! The factor is `M = Lᵀ D L` eliminated from the last coordinate to the first (the order the
//! generated code takes: a tree's factor then has no fill-in): elimination row `i` is
//! coordinate `n − 1 − i`; `l` holds the strict lower triangle row by row (entry `(i, k)`,
//! `k < i`, at `i (i − 1) / 2 + k`), `d` the reciprocal pivots. Zero entries of `l` (a tree's
//! structural zeros) are skipped.

/// Columns at a time: 32, then 16, then 8, then the rest. Each accumulator is a chain of
/// dependent multiply-adds, so a block needs as many independent vectors as the processor
/// keeps in flight (2 units × 4 cycles): 32 doubles are eight AVX2 registers. Measured (C,
/// gcc -O3 -march=native, the 32-link chain's 96 columns): 13.3 µs in blocks of 8, 5.1 µs in
/// blocks of 32.
const BLOCKS: [usize; 3] = [32, 16, 8];

/// Solves `M X = B` in place for the `n × w` row-major `x` (row `r`: coordinate `r`).
#[inline(never)]
pub fn solve<T>(l: &[T], d: &[T], x: &mut [T], n: usize, w: usize)
where
    T: Copy + Default + PartialEq + core::ops::Sub<Output = T> + core::ops::Mul<Output = T>,
{
    if l.len() < n * n.saturating_sub(1) / 2 || d.len() < n || x.len() < n * w {
        return;
    }
    let mut c0 = 0;
    for width in BLOCKS {
        while w - c0 >= width {
            match width {
                32 => block::<T, 32>(l, d, x, n, w, c0, 32),
                16 => block::<T, 16>(l, d, x, n, w, c0, 16),
                _ => block::<T, 8>(l, d, x, n, w, c0, 8),
            }
            c0 += width;
        }
    }
    if c0 < w {
        block::<T, 8>(l, d, x, n, w, c0, w - c0);
    }
}

/// Columns `c0..c0 + nc` (`nc ≤ B`) of [`solve`], with `B` accumulators.
#[inline(always)]
fn block<T, const B: usize>(l: &[T], d: &[T], x: &mut [T], n: usize, w: usize, c0: usize, nc: usize)
where
    T: Copy + Default + PartialEq + core::ops::Sub<Output = T> + core::ops::Mul<Output = T>,
{
    let zero = T::default();
    let at = |i: usize| (n - 1 - i) * w + c0;
    // Forward: y_i = b_i − Σ_{k<i} l_ik y_k.
    for i in 0..n {
        let mut acc = [zero; B];
        acc[..nc].copy_from_slice(&x[at(i)..at(i) + nc]);
        for k in 0..i {
            let a = l[i * (i - 1) / 2 + k];
            if a != zero {
                let xk = &x[at(k)..at(k) + nc];
                for (s, &v) in acc.iter_mut().zip(xk) {
                    *s = *s - a * v;
                }
            }
        }
        x[at(i)..at(i) + nc].copy_from_slice(&acc[..nc]);
    }
    // Back: x_i = y_i d_i − Σ_{k>i} l_ki x_k.
    for i in (0..n).rev() {
        let mut acc = [zero; B];
        for (s, &v) in acc.iter_mut().zip(&x[at(i)..at(i) + nc]) {
            *s = v * d[i];
        }
        for k in i + 1..n {
            let a = l[k * (k - 1) / 2 + i];
            if a != zero {
                let xk = &x[at(k)..at(k) + nc];
                for (s, &v) in acc.iter_mut().zip(xk) {
                    *s = *s - a * v;
                }
            }
        }
        x[at(i)..at(i) + nc].copy_from_slice(&acc[..nc]);
    }
}

#[cfg(test)]
mod tests {
    /// `M X = B` holds for the solved `X`, with `M` a symmetric positive definite matrix
    /// whose last rows couple to nothing above them (the zeros of `L` a tree gives), over
    /// widths below, at and above a block.
    #[test]
    fn solves_m_x_equal_b() {
        const N: usize = 11;
        let mut seed = 7u64;
        let mut rand = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let mut m = [[0.0f64; N]; N];
        let a: [[f64; N]; N] = core::array::from_fn(|_| core::array::from_fn(|_| rand()));
        for i in 0..N {
            for j in 0..N {
                m[i][j] = (0..N).map(|k| a[i][k] * a[j][k]).sum::<f64>();
            }
            m[i][i] += N as f64;
        }
        // Coordinates 0 and N − 1 uncoupled: zeros in L.
        m[0][1..].fill(0.0);
        for row in m.iter_mut().skip(1) {
            row[0] = 0.0;
        }
        // M = Lᵀ D L eliminated from the last coordinate: row i is coordinate N − 1 − i.
        let e = |i: usize, j: usize| m[N - 1 - i][N - 1 - j];
        let mut l = [0.0; N * (N - 1) / 2];
        let mut w = [[0.0; N]; N];
        let mut d = [0.0; N];
        let at = |i: usize, k: usize| i * (i - 1) / 2 + k;
        for j in 0..N {
            let dj = e(j, j) - (0..j).map(|k| l[at(j, k)] * w[j][k]).sum::<f64>();
            d[j] = 1.0 / dj;
            for i in j + 1..N {
                w[i][j] = e(i, j) - (0..j).map(|k| l[at(i, k)] * w[j][k]).sum::<f64>();
                l[at(i, j)] = w[i][j] * d[j];
            }
        }
        assert!(l.iter().filter(|&&v| v == 0.0).count() >= N - 1);
        for width in [1, 8, 19, 61] {
            let b: [f64; N * 61] = core::array::from_fn(|_| rand());
            let mut x = b;
            super::solve(&l, &d, &mut x[..N * width], N, width);
            for r in 0..N {
                for c in 0..width {
                    let mx: f64 = (0..N).map(|k| m[r][k] * x[k * width + c]).sum();
                    assert!((mx - b[r * width + c]).abs() < 1e-12, "{width}: {r} {c}");
                }
            }
        }
    }
}
