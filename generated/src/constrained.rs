//! Models whose wheels close kinematic loops (a bicycle's front wheel): the constraints
//! `A(q) u = 0` (no slip, the wheel's height constant) stay as equations, and
//! `M u̇ = r + Aᵀ λ`, `A u̇ + b = 0` are solved together. The generated `forward_dynamics` of
//! such a model calls [`solve`]; [`consistent`] completes a state (dependent coordinates by
//! Newton on the holonomic constraints, dependent speeds from `A u = 0`). No allocation: the
//! work arrays are fixed-size (up to [`MAX`] constraints).

use crate::{Dynamics, Error};

/// The most constraints a model may have here.
pub const MAX: usize = 8;

/// `1 / x` where `x` is a state expression of the contact geometry: `Err` when it vanishes.
#[inline(always)]
pub fn inv(x: f64) -> Result<f64, Error> {
    let r = 1.0 / x;
    if r.is_finite() {
        Ok(r)
    } else {
        Err(Error::Degenerate {
            what: "a denominator of the contact geometry vanishes (a wheel lies flat?)",
        })
    }
}

/// `√x` of a state expression of the contact geometry: `Err` when `x < 0`.
#[inline(always)]
pub fn root(x: f64) -> Result<f64, Error> {
    if x >= 0.0 {
        Ok(crate::trig::sqrt(x))
    } else {
        Err(Error::Degenerate {
            what: "a radicand of the contact geometry is negative",
        })
    }
}

/// Cholesky factor of a symmetric positive definite `k × k` block of `a` (in place, lower).
fn cholesky<const N: usize>(a: &mut [[f64; N]; N], k: usize) -> Result<(), Error> {
    for j in 0..k {
        let mut d = a[j][j];
        for p in 0..j {
            d -= a[j][p] * a[j][p];
        }
        if !(d > 0.0 && d.is_finite()) {
            return Err(Error::NotPositiveDefinite);
        }
        let d = crate::trig::sqrt(d);
        a[j][j] = d;
        for i in j + 1..k {
            let mut s = a[i][j];
            for p in 0..j {
                s -= a[i][p] * a[j][p];
            }
            a[i][j] = s / d;
        }
    }
    Ok(())
}

/// Solves `L Lᵀ x = b` with the factor of [`cholesky`].
fn cholesky_solve<const N: usize>(l: &[[f64; N]; N], k: usize, b: &mut [f64; N]) {
    for i in 0..k {
        let mut s = b[i];
        for p in 0..i {
            s -= l[i][p] * b[p];
        }
        b[i] = s / l[i][i];
    }
    for i in (0..k).rev() {
        let mut s = b[i];
        for p in i + 1..k {
            s -= l[p][i] * b[p];
        }
        b[i] = s / l[i][i];
    }
}

/// `u̇` of `M u̇ = r + Aᵀ λ`, `A u̇ + b = 0` (first `m` rows of `a` and `b`): with `M = L Lᵀ`,
/// `(A M⁻¹ Aᵀ) λ = −b − A M⁻¹ r`, then `u̇ = M⁻¹ (r + Aᵀ λ)`.
pub fn solve<const N: usize>(
    mass: [[f64; N]; N],
    rhs: [f64; N],
    a: &[[f64; N]; MAX],
    b: &[f64; MAX],
    m: usize,
) -> Result<[f64; N], Error> {
    let mut l = mass;
    cholesky(&mut l, N)?;
    let mut y = rhs;
    cholesky_solve(&l, N, &mut y);
    // X = M⁻¹ Aᵀ, column by column; S = A X.
    let mut x = [[0.0; N]; MAX];
    for k in 0..m {
        x[k] = a[k];
        cholesky_solve(&l, N, &mut x[k]);
    }
    let mut s = [[0.0; MAX]; MAX];
    let mut lam = [0.0; MAX];
    for i in 0..m {
        for j in 0..m {
            s[i][j] = (0..N).map(|c| a[i][c] * x[j][c]).sum();
        }
        lam[i] = -b[i] - (0..N).map(|c| a[i][c] * y[c]).sum::<f64>();
    }
    cholesky(&mut s, m).map_err(|_| Error::Degenerate {
        what: "the constraints are dependent (their matrix A M⁻¹ Aᵀ is singular)",
    })?;
    cholesky_solve(&s, m, &mut lam);
    let mut out = y;
    for k in 0..m {
        for c in 0..N {
            out[c] += x[k][c] * lam[k];
        }
    }
    if out.iter().all(|v| v.is_finite()) {
        Ok(out)
    } else {
        Err(Error::NotPositiveDefinite)
    }
}

/// Gaussian elimination with partial pivoting on the leading `k × k` block.
fn lu_solve(a: &mut [[f64; MAX]; MAX], b: &mut [f64; MAX], k: usize) -> Result<(), Error> {
    for col in 0..k {
        let mut p = col;
        for r in col + 1..k {
            if a[r][col].abs() > a[p][col].abs() {
                p = r;
            }
        }
        if !(a[p][col].abs() > 1e-300) {
            return Err(Error::Degenerate {
                what: "the constraints do not fix the dependent coordinates or speeds here",
            });
        }
        a.swap(col, p);
        b.swap(col, p);
        for r in col + 1..k {
            let f = a[r][col] / a[col][col];
            for c in col..k {
                a[r][c] -= f * a[col][c];
            }
            b[r] -= f * b[col];
        }
    }
    for r in (0..k).rev() {
        let mut s = b[r];
        for c in r + 1..k {
            s -= a[r][c] * b[c];
        }
        b[r] = s / a[r][r];
    }
    Ok(())
}

/// Completes a state on the constraint manifold: the dependent coordinates (starting from the
/// values in `q`) by Newton on `h(q) = 0`, then the dependent speeds from `A(q) u = 0` (the
/// other speeds as given). Returns the remaining `max |h|`.
pub fn consistent<D: Dynamics<N, I>, const N: usize, const I: usize>(
    model: &D,
    q: &mut [f64; N],
    u: &mut [f64; N],
) -> Result<f64, Error> {
    let dep = D::DEPENDENT;
    let speeds = D::DEPENDENT_SPEEDS;
    let (nh, m) = (dep.len(), speeds.len());
    if nh > MAX || m > MAX {
        return Err(Error::Degenerate {
            what: "more constraints than the runtime's fixed work arrays hold",
        });
    }
    let mut h = [0.0; MAX];
    let mut residual = 0.0;
    for it in 0..50 {
        model.holonomic(q, &mut h[..nh])?;
        residual = h[..nh].iter().fold(0.0f64, |a, v| a.max(v.abs()));
        if residual < 1e-14 || (it > 0 && residual < 1e-12 && it > 30) {
            break;
        }
        let mut jac = [0.0; MAX * MAX];
        model.holonomic_jacobian(q, &mut jac[..nh * nh])?;
        let mut a = [[0.0; MAX]; MAX];
        for i in 0..nh {
            for j in 0..nh {
                a[i][j] = jac[i * nh + j];
            }
        }
        let mut step = h;
        lu_solve(&mut a, &mut step, nh)?;
        for (k, &i) in dep.iter().enumerate() {
            q[i] -= step[k];
        }
    }
    let mut rows = [[0.0; N]; MAX];
    model.constraint_matrix(q, &mut rows[..m])?;
    let mut a = [[0.0; MAX]; MAX];
    let mut rhs = [0.0; MAX];
    for i in 0..m {
        for (k, &j) in speeds.iter().enumerate() {
            a[i][k] = rows[i][j];
        }
        rhs[i] = -(0..N)
            .filter(|j| !speeds.contains(j))
            .map(|j| rows[i][j] * u[j])
            .sum::<f64>();
    }
    lu_solve(&mut a, &mut rhs, m)?;
    for (k, &j) in speeds.iter().enumerate() {
        u[j] = rhs[k];
    }
    Ok(residual)
}
