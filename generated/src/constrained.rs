//! Models whose wheels close kinematic loops (a bicycle's front wheel): the constraints
//! `A(q) u = 0` (the wheel's contact point at rest) stay as equations, and
//! `M u̇ = r + Aᵀ λ`, `A u̇ + b = 0` are solved together (the dependent speeds eliminated). The generated `forward_dynamics` of
//! such a model calls [`solve`]; [`consistent`] completes a state (dependent coordinates by
//! Newton on the holonomic constraints, dependent speeds from `A u = 0`). No allocation: the
//! work arrays are fixed-size (up to [`MAX`] constraints). The functions the generated code
//! calls (the solve, the checks, the guarded division and root) are public for modules
//! generated into other crates, and hidden from the documentation.
//!
//! These are the Rust spelling of the steps that the code generator's `constrained` module
//! lists for every printer: [`on_constraints`] and [`solve`] (its `OnConstraints` and
//! `Eliminate`), [`multipliers`], and [`complete`] (`Finite`, `Newton`, `DependentSpeeds`).

// Matrix code indexes rows and columns together, as the formulas do.
#![allow(clippy::needless_range_loop)]

use crate::{Dynamics, Error, Real};

/// The most constraints a model may have here.
pub const MAX: usize = 8;

/// `1 / x` where `x` is a state expression of the contact geometry: `Err` when it vanishes.
#[doc(hidden)]
#[inline(always)]
pub fn inv<T: Real>(x: T) -> Result<T, Error> {
    let r = T::ONE / x;
    if r.finite() {
        Ok(r)
    } else {
        Err(Error::Degenerate {
            what: "a denominator of the contact geometry vanishes (a wheel lies flat?)",
        })
    }
}

/// `√x` of a state expression of the contact geometry: `Err` when `x < 0`.
#[doc(hidden)]
#[inline(always)]
pub fn root<T: Real>(x: T) -> Result<T, Error> {
    if x >= T::ZERO {
        Ok(x.sqrt())
    } else {
        Err(Error::Degenerate {
            what: "a radicand of the contact geometry is negative",
        })
    }
}

/// Cholesky factor of a symmetric positive definite `k × k` block of `a` (in place, lower).
fn cholesky<T: Real, const N: usize>(a: &mut [[T; N]; N], k: usize) -> Result<(), Error> {
    for j in 0..k {
        let mut d = a[j][j];
        for p in 0..j {
            d -= a[j][p] * a[j][p];
        }
        if !(d > T::ZERO && d.finite()) {
            return Err(Error::NotPositiveDefinite);
        }
        let d = d.sqrt();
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
fn cholesky_solve<T: Real, const N: usize>(l: &[[T; N]; N], k: usize, b: &mut [T; N]) {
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

/// The largest `|h(q)|` a constrained model's `forward_dynamics` accepts (in the model's
/// length unit; [`crate::tolerance`] holds every tolerance).
pub const HOLONOMIC_TOLERANCE: f64 = crate::tolerance::HOLONOMIC;
/// `A(q) u` a constrained model's `forward_dynamics` accepts: per row at most
/// `VELOCITY_TOLERANCE_ABS + VELOCITY_TOLERANCE · Σ_j |A_rj u_j|`.
pub const VELOCITY_TOLERANCE: f64 = crate::tolerance::VELOCITY;
pub const VELOCITY_TOLERANCE_ABS: f64 = crate::tolerance::VELOCITY_ABS;
/// The holonomic residual `consistent` must reach in single precision.
pub const CONVERGED_F32: f64 = crate::tolerance::CONVERGED_F32;

/// `max |h|` and `max_r |Σ_j A_rj u_j|` of a state, and whether the velocity rows are within
/// their tolerance.
fn residuals<T: Real, const N: usize>(h: &[T], a: &[[T; N]], u: &[T; N]) -> (f64, f64, bool) {
    let hmax = h.iter().fold(0.0f64, |m, v| m.max(v.to_f64().abs()));
    let mut vmax = 0.0f64;
    let mut within = true;
    for row in a {
        let (mut s, mut scale) = (0.0f64, 0.0f64);
        for (x, v) in row.iter().zip(u) {
            let p = (*x * *v).to_f64();
            s += p;
            scale += p.abs();
        }
        vmax = vmax.max(s.abs());
        // NaN is outside too.
        let inside = s.abs() <= VELOCITY_TOLERANCE_ABS + VELOCITY_TOLERANCE * scale;
        if !inside {
            within = false;
        }
    }
    (hmax, vmax, within)
}

/// `Err(OffConstraints)` unless `h(q)` and `A(q) u` are within the tolerances: the check of
/// every constrained `forward_dynamics`, whose result means nothing off the constraints.
#[doc(hidden)]
pub fn on_constraints<T: Real, const N: usize>(
    h: &[T],
    a: &[[T; N]],
    u: &[T; N],
) -> Result<(), Error> {
    let (holonomic, velocity, within) = residuals(h, a, u);
    if holonomic <= HOLONOMIC_TOLERANCE && within {
        Ok(())
    } else {
        Err(Error::OffConstraints {
            holonomic,
            velocity,
        })
    }
}

/// `u̇` of `M u̇ = r + Aᵀ λ`, `A u̇ + b = 0` (the first `dep.len()` rows of `a` and `b`), by
/// eliminating the dependent speeds `dep`: `u̇_D = B u̇_I + c` with `B = −A_D⁻¹ A_I`,
/// `c = −A_D⁻¹ b`, then `(Bᵀ M B) u̇_I = Bᵀ (r − M c)` (the multipliers drop out), where
/// `Bᵀ M B` includes the identity block of the independent speeds.
#[doc(hidden)]
pub fn solve<T: Real, const N: usize>(
    mass: [[T; N]; N],
    rhs: [T; N],
    a: &[[T; N]; MAX],
    b: &[T; MAX],
    dep: &[usize],
) -> Result<[T; N], Error> {
    let m = dep.len();
    if m > MAX || m > N {
        return Err(Error::Degenerate {
            what: "more constraints than the runtime's fixed work arrays hold",
        });
    }
    let mut ind = [0usize; N];
    let mut ni = 0;
    for j in 0..N {
        if !dep.contains(&j) {
            ind[ni] = j;
            ni += 1;
        }
    }
    // A_D X = −[A_I | b]: the columns of B and c (column ni is c).
    let mut ad = [[T::ZERO; MAX]; MAX];
    for r in 0..m {
        for (k, &j) in dep.iter().enumerate() {
            ad[r][k] = a[r][j];
        }
    }
    let mut bc = [[T::ZERO; MAX]; N];
    for col in 0..=ni {
        let mut x = [T::ZERO; MAX];
        for r in 0..m {
            x[r] = -(if col < ni { a[r][ind[col]] } else { b[r] });
        }
        let mut lu = ad;
        lu_solve(&mut lu, &mut x, m)?;
        bc[col] = x;
    }
    // Columns of the full basis: e_i on the independent speed, B[:, i] on the dependent ones.
    let mut basis = [[T::ZERO; N]; N];
    for col in 0..ni {
        basis[col][ind[col]] = T::ONE;
        for (k, &d) in dep.iter().enumerate() {
            basis[col][d] = bc[col][k];
        }
    }
    // r − M c (c lives on the dependent speeds).
    let mut g = rhs;
    for i in 0..N {
        for (k, &d) in dep.iter().enumerate() {
            g[i] -= mass[i][d] * bc[ni][k];
        }
    }
    let mut mr = [[T::ZERO; N]; N];
    let mut rr = [T::ZERO; N];
    let mut mb = [[T::ZERO; N]; N];
    for j in 0..ni {
        for i in 0..N {
            mb[j][i] = (0..N).fold(T::ZERO, |s, c| s + mass[i][c] * basis[j][c]);
        }
    }
    for i in 0..ni {
        for j in 0..=i {
            let v = (0..N).fold(T::ZERO, |s, r| s + basis[i][r] * mb[j][r]);
            mr[i][j] = v;
            mr[j][i] = v;
        }
        rr[i] = (0..N).fold(T::ZERO, |s, r| s + basis[i][r] * g[r]);
    }
    cholesky(&mut mr, ni)?;
    cholesky_solve(&mr, ni, &mut rr);
    let mut out = [T::ZERO; N];
    for i in 0..ni {
        out[ind[i]] = rr[i];
    }
    for (k, &d) in dep.iter().enumerate() {
        out[d] = (0..ni).fold(bc[ni][k], |s, i| s + bc[i][k] * rr[i]);
    }
    if out.iter().all(|v| v.finite()) {
        Ok(out)
    } else {
        Err(Error::NotPositiveDefinite)
    }
}

/// The constraint forces `λ` of `M u̇ = r + Aᵀ λ` at accelerations `u̇` that satisfy it (from
/// [`solve`]): `(A Aᵀ) λ = A (M u̇ − r)` over the first `m` rows of `a` — per wheel the
/// ground's force on it at the contact, components as `A`'s rows are.
#[doc(hidden)]
pub fn multipliers<T: Real, const N: usize>(
    mass: &[[T; N]; N],
    rhs: &[T; N],
    a: &[[T; N]; MAX],
    m: usize,
    udot: &[T; N],
) -> Result<[T; MAX], Error> {
    if m > MAX {
        return Err(Error::Degenerate {
            what: "more constraints than the runtime's fixed work arrays hold",
        });
    }
    let g: [T; N] = core::array::from_fn(|i| (0..N).fold(-rhs[i], |s, j| s + mass[i][j] * udot[j]));
    let mut aat = [[T::ZERO; MAX]; MAX];
    let mut ag = [T::ZERO; MAX];
    for r in 0..m {
        for c in 0..m {
            aat[r][c] = (0..N).fold(T::ZERO, |s, j| s + a[r][j] * a[c][j]);
        }
        ag[r] = (0..N).fold(T::ZERO, |s, j| s + a[r][j] * g[j]);
    }
    lu_solve(&mut aat, &mut ag, m)?;
    Ok(ag)
}

/// Gaussian elimination with partial pivoting on the leading `k × k` block.
fn lu_solve<T: Real>(a: &mut [[T; MAX]; MAX], b: &mut [T; MAX], k: usize) -> Result<(), Error> {
    for col in 0..k {
        let mut p = col;
        for r in col + 1..k {
            if a[r][col].abs() > a[p][col].abs() {
                p = r;
            }
        }
        // NaN is degenerate too.
        let pivot = a[p][col].abs();
        if pivot.partial_cmp(&T::TINY) != Some(core::cmp::Ordering::Greater) {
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
/// other speeds as given). Returns the remaining `max |h|` (below 1e-12 of the model's
/// lengths); `Err(NonFinite)` for a NaN or infinite entry; `Err(NotConverged)` with both
/// residuals when Newton does not get there in 50 iterations (no contact near the
/// coordinates given).
pub fn consistent<D: Dynamics<N, I, Q>, const N: usize, const I: usize, const Q: usize>(
    model: &D,
    q: &mut [f64; Q],
    u: &mut [f64; N],
) -> Result<f64, Error> {
    complete(
        D::DEPENDENT,
        D::DEPENDENT_SPEEDS,
        |q, out| model.holonomic(q, out),
        |q, out| model.holonomic_jacobian(q, out),
        |q, out| model.constraint_matrix(q, out),
        q,
        u,
    )
}

/// [`consistent`] in either precision, from a model's constraint functions (`dep`, `speeds`:
/// its dependent coordinates and speeds; the functions write `h`, `∂h/∂q_D` row-major and
/// the rows of `A`). The f32 models' `consistent` calls it.
#[doc(hidden)]
pub fn complete<T: Real, const N: usize, const Q: usize>(
    dep: &[usize],
    speeds: &[usize],
    holonomic: impl Fn(&[T; Q], &mut [T]) -> Result<(), Error>,
    holonomic_jacobian: impl Fn(&[T; Q], &mut [T]) -> Result<(), Error>,
    constraint_matrix: impl Fn(&[T; Q], &mut [[T; N]]) -> Result<(), Error>,
    q: &mut [T; Q],
    u: &mut [T; N],
) -> Result<f64, Error> {
    let (nh, m) = (dep.len(), speeds.len());
    if nh > MAX || m > MAX {
        return Err(Error::Degenerate {
            what: "more constraints than the runtime's fixed work arrays hold",
        });
    }
    for (what, v) in [("q", &q[..]), ("u", &u[..])] {
        if let Some(index) = v.iter().position(|x| !x.finite()) {
            return Err(Error::NonFinite { what, index });
        }
    }
    let mut h = [T::ZERO; MAX];
    let mut residual = T::ZERO;
    for it in 0..50 {
        holonomic(q, &mut h[..nh])?;
        residual = h[..nh]
            .iter()
            .fold(T::ZERO, |a, v| if v.abs() > a { v.abs() } else { a });
        if residual < T::NEWTON_STOP || (it > 30 && residual < T::NEWTON_LATE) {
            break;
        }
        let mut jac = [T::ZERO; MAX * MAX];
        holonomic_jacobian(q, &mut jac[..nh * nh])?;
        let mut a = [[T::ZERO; MAX]; MAX];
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
    let mut rows = [[T::ZERO; N]; MAX];
    constraint_matrix(q, &mut rows[..m])?;
    let mut a = [[T::ZERO; MAX]; MAX];
    let mut rhs = [T::ZERO; MAX];
    for i in 0..m {
        for (k, &j) in speeds.iter().enumerate() {
            a[i][k] = rows[i][j];
        }
        rhs[i] = -(0..N)
            .filter(|j| !speeds.contains(j))
            .fold(T::ZERO, |s, j| s + rows[i][j] * u[j]);
    }
    lu_solve(&mut a, &mut rhs, m)?;
    for (k, &j) in speeds.iter().enumerate() {
        u[j] = rhs[k];
    }
    let (_, velocity, _) = residuals(&h[..nh], &rows[..m], u);
    let residual = residual.to_f64();
    let converged = residual.is_finite() && residual <= T::CONVERGED.to_f64();
    if !converged || !velocity.is_finite() {
        return Err(Error::NotConverged {
            holonomic: residual,
            velocity,
        });
    }
    Ok(residual)
}

/// The holonomic residual `consistent` must reach.
pub const CONVERGED: f64 = crate::tolerance::CONVERGED;
