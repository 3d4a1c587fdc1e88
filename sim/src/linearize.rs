//! State-space `ẋ = A x + B τ` about an operating point from the generated exact Jacobians
//! (no finite differences). Without constraints `x = (q, u)` and `∂u̇/∂q = M⁻¹ (∂r/∂q −
//! ∂M/∂q · u̇)`, `∂u̇/∂u = M⁻¹ ∂r/∂u`, `∂u̇/∂τ = M⁻¹ ∂r/∂τ` with `r = Q − C − G`. With wheel
//! constraints `x` is the independent coordinates and speeds (the dependent ones follow from
//! `h(q) = 0` and `A(q) u = 0`), and the variation of `M u̇ = r + Aᵀ λ, A u̇ + b = 0` is solved
//! for `δu̇` with the generated derivatives of `A` and `b`. (`x, y` do not feed back and are
//! left out.)

use nalgebra::{DMatrix, DVector};

use crate::system::System;
use crate::Error;

/// One state of a linearization (and of a controller on it): a coordinate or a speed, by
/// index into `q` or `u`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StateRef {
    Coordinate(usize),
    Speed(usize),
}

/// The linearization and the names of its states and inputs.
#[derive(Clone, Debug)]
pub struct Linearization {
    pub a: DMatrix<f64>,
    pub b: DMatrix<f64>,
    /// Coordinates, then speeds (`<coordinate>_dot`): every one without constraints, the
    /// independent ones with them.
    pub states: Vec<String>,
    /// What each state is, by index into `q` or `u`.
    pub refs: Vec<StateRef>,
    pub inputs: Vec<String>,
}

/// `A` and `B` about `(q, u, τ)`; with wheel constraints the state must be on them
/// ([`System::make_consistent`]).
pub fn linearize<S: System>(
    sys: &S,
    q: &[f64],
    u: &[f64],
    tau: &[f64],
) -> Result<Linearization, Error> {
    let (n, ni, nq) = (sys.dof(), sys.input_count(), sys.nq());
    if q.len() != nq || u.len() != n || tau.len() != ni {
        return Err(Error::Input(format!(
            "linearize: {} coordinates, {} speeds and {} inputs given; {} has {nq}, {n} and {ni}",
            q.len(),
            u.len(),
            tau.len(),
            sys.name()
        )));
    }
    if sys.is_constrained() {
        return on_manifold(sys, q, u, tau);
    }
    // The generated derivatives of the forward dynamics (O(n²), through the recursions).
    let (dq, du, dt) = sys
        .forward_dynamics_derivatives(q, u, tau)
        .map_err(|e| Error::Design(format!("at the operating point: {e}")))?;
    let mut a = DMatrix::zeros(2 * n, 2 * n);
    let mut b = DMatrix::zeros(2 * n, ni);
    for i in 0..n {
        a[(i, n + i)] = 1.0;
    }
    a.view_mut((n, 0), (n, n)).copy_from(&dq);
    a.view_mut((n, n), (n, n)).copy_from(&du);
    b.view_mut((n, 0), (n, ni)).copy_from(&dt);
    // A free joint's states are the tangent `δ` of `q0 ⊕ δ` (SE(3), body axes of q0):
    // `δ̇ = ξ − ½ ad_ξ δ` to first order, `ad_ξ = [[ω×, v×], [0, ω×]]` of its speeds ξ = (v, ω).
    for k in 0..sys.quaternions().len() {
        let (v, w) = (&u[6 * k..6 * k + 3], &u[6 * k + 3..6 * k + 6]);
        let cross = |x: &[f64], i: usize, j: usize| -> f64 {
            // [x]× row i, column j.
            match (i, j) {
                (0, 1) => -x[2],
                (0, 2) => x[1],
                (1, 0) => x[2],
                (1, 2) => -x[0],
                (2, 0) => -x[1],
                (2, 1) => x[0],
                _ => 0.0,
            }
        };
        let o = 6 * k;
        for i in 0..3 {
            for j in 0..3 {
                a[(o + i, o + j)] -= 0.5 * cross(w, i, j);
                a[(o + i, o + 3 + j)] -= 0.5 * cross(v, i, j);
                a[(o + 3 + i, o + 3 + j)] -= 0.5 * cross(w, i, j);
            }
        }
    }
    let refs: Vec<StateRef> = (0..n)
        .map(StateRef::Coordinate)
        .chain((0..n).map(StateRef::Speed))
        .collect();
    Ok(Linearization {
        a,
        b,
        states: names(sys, &refs),
        refs,
        inputs: sys.inputs().iter().map(|s| s.to_string()).collect(),
    })
}

/// The states' names: a coordinate's, a speed's (`<coordinate>_dot`, a free joint's own);
/// a free joint's tangent states are its speeds' with `t` for `v` and `r` for `w`
/// (`base_tx` ... `base_rz`: displacement and rotation in the body's axes at the operating
/// point).
fn names<S: System>(sys: &S, refs: &[StateRef]) -> Vec<String> {
    let (coords, speeds) = (sys.coordinates(), sys.speeds());
    let f = sys.quaternions().len();
    refs.iter()
        .map(|r| match *r {
            StateRef::Coordinate(i) if i < 6 * f => {
                let s = &speeds[i];
                let (head, tail) = s.split_at(s.len() - 2);
                format!("{head}{}", tail.replacen('v', "t", 1).replacen('w', "r", 1))
            }
            StateRef::Coordinate(i) => coords[i + f].to_string(),
            StateRef::Speed(i) => speeds[i].clone(),
        })
        .collect()
}

/// The linearization of a model with wheel constraints in its independent coordinates and
/// speeds, at a state on the constraints (`forward_dynamics` refuses others).
fn on_manifold<S: System>(
    sys: &S,
    q: &[f64],
    u: &[f64],
    tau: &[f64],
) -> Result<Linearization, Error> {
    let at = |e: unicycle_dynamics::Error| Error::Design(format!("at the operating point: {e}"));
    let (n, ni) = (sys.dof(), sys.input_count());
    let (dep, deps) = (sys.dependent(), sys.dependent_speeds());
    let m = deps.len();
    if m == 0 {
        return Err(Error::Design(
            "a model with wheel constraints and no dependent speeds".into(),
        ));
    }
    let free_q: Vec<usize> = (0..n).filter(|i| !dep.contains(i)).collect();
    let free_u: Vec<usize> = (0..n).filter(|i| !deps.contains(i)).collect();
    let accel = sys.forward_dynamics(q, u, tau).map_err(at)?;
    let a_c = sys.constraint_matrix(q).map_err(at)?;
    let mass = sys.mass_matrix(q);
    // λ from M u̇ − r = Aᵀ λ (A has full row rank).
    let r = DVector::from_vec(sys.rhs(q, u, tau));
    let resid = &mass * DVector::from_column_slice(&accel) - r;
    let lambda = (&a_c * a_c.transpose())
        .lu()
        .solve(&(&a_c * resid))
        .ok_or_else(|| {
            Error::Design("the constraint rows are dependent at the operating point".into())
        })?;
    // Derivatives of A contracted with u̇, with u, and with λ over its rows.
    let d_accel = sys.constraint_matrix_derivative(q, &accel).map_err(at)?;
    let d_speed = sys.constraint_matrix_derivative(q, u).map_err(at)?;
    let mut d_lambda = DMatrix::zeros(n, n);
    for j in 0..n {
        let mut e = vec![0.0; n];
        e[j] = 1.0;
        let d = sys.constraint_matrix_derivative(q, &e).map_err(at)?;
        d_lambda.set_row(j, &(lambda.transpose() * d).row(0));
    }
    let (bq, bu) = sys.constraint_bias_jacobian(q, u).map_err(at)?;
    let missing = || Error::Design(format!("{} has no rhs_jacobian", sys.name()));
    let (jq, ju, jt) = sys.rhs_jacobian(q, u, tau).ok_or_else(missing)?;
    let dm = sys.mass_matrix_derivative(q, &accel).ok_or_else(missing)?;
    // [M −Aᵀ; A 0] [δu̇; δλ] = [δr − (∂M/∂q u̇) δq + (∂Aᵀ/∂q λ) δq; −δb − (∂A/∂q u̇) δq].
    let mut kkt = DMatrix::zeros(n + m, n + m);
    kkt.view_mut((0, 0), (n, n)).copy_from(&mass);
    kkt.view_mut((0, n), (n, m)).copy_from(&(-a_c.transpose()));
    kkt.view_mut((n, 0), (m, n)).copy_from(&a_c);
    let lu = kkt.lu();
    let solve = |top: DMatrix<f64>, bottom: DMatrix<f64>| -> Result<DMatrix<f64>, Error> {
        let mut rhs = DMatrix::zeros(n + m, top.ncols());
        rhs.view_mut((0, 0), (n, top.ncols())).copy_from(&top);
        rhs.view_mut((n, 0), (m, top.ncols())).copy_from(&bottom);
        lu.solve(&rhs)
            .map(|x| x.rows(0, n).into_owned())
            .ok_or_else(|| {
                Error::Design(
                    "the constrained equations are singular at the operating point".into(),
                )
            })
    };
    let p_q = solve(jq - dm + &d_lambda, -(&bq + &d_accel))?;
    let p_u = solve(ju, -&bu)?;
    let p_t = solve(jt, DMatrix::zeros(m, ni))?;
    // The manifold: δq = Zq δq_free (h(q) = 0), δu = Zu δu_free + Wq δq (A(q) u = 0).
    let hg = sys.holonomic_gradient(q).map_err(at)?;
    let z_q = tangent(&hg, &dep, &free_q, "holonomic")?;
    let z_u = tangent(&a_c, &deps, &free_u, "velocity")?;
    let a_dep = DMatrix::from_fn(m, m, |r, c| a_c[(r, deps[c])]);
    let w_dep = -a_dep.lu().solve(&d_speed).ok_or_else(|| {
        Error::Design("the velocity constraints are singular at the operating point".into())
    })?;
    let mut w_q = DMatrix::zeros(n, n);
    for (r, &i) in deps.iter().enumerate() {
        w_q.set_row(i, &w_dep.row(r));
    }
    let du_dq = &w_q * &z_q;
    let da_dq = (&p_q + &p_u * &w_q) * &z_q;
    let da_du = &p_u * &z_u;
    let (nq, nu) = (free_q.len(), free_u.len());
    let mut a = DMatrix::zeros(nq + nu, nq + nu);
    let mut b = DMatrix::zeros(nq + nu, ni);
    for (r, &i) in free_q.iter().enumerate() {
        a.view_mut((r, 0), (1, nq)).copy_from(&du_dq.row(i));
        a.view_mut((r, nq), (1, nu)).copy_from(&z_u.row(i));
    }
    for (r, &j) in free_u.iter().enumerate() {
        a.view_mut((nq + r, 0), (1, nq)).copy_from(&da_dq.row(j));
        a.view_mut((nq + r, nq), (1, nu)).copy_from(&da_du.row(j));
        b.set_row(nq + r, &p_t.row(j));
    }
    let refs: Vec<StateRef> = free_q
        .iter()
        .map(|&i| StateRef::Coordinate(i))
        .chain(free_u.iter().map(|&j| StateRef::Speed(j)))
        .collect();
    Ok(Linearization {
        a,
        b,
        states: names(sys, &refs),
        refs,
        inputs: sys.inputs().iter().map(|s| s.to_string()).collect(),
    })
}

/// `Z` with `J Z = 0` and the free entries the identity: `Z[free] = I`, `Z[dep] = −J_dep⁻¹ J_free`.
fn tangent(
    j: &DMatrix<f64>,
    dep: &[usize],
    free: &[usize],
    what: &str,
) -> Result<DMatrix<f64>, Error> {
    let n = j.ncols();
    let k = dep.len();
    let mut z = DMatrix::zeros(n, free.len());
    for (c, &i) in free.iter().enumerate() {
        z[(i, c)] = 1.0;
    }
    // (nalgebra's LU does not take an empty matrix.)
    if k == 0 {
        return Ok(z);
    }
    let j_dep = DMatrix::from_fn(j.nrows(), k, |r, c| j[(r, dep[c])]);
    let j_free = DMatrix::from_fn(j.nrows(), free.len(), |r, c| j[(r, free[c])]);
    let x = j_dep.lu().solve(&j_free).ok_or_else(|| {
        Error::Design(format!(
            "the {what} constraints are singular at the operating point"
        ))
    })?;
    for (r, &i) in dep.iter().enumerate() {
        z.set_row(i, &(-x.row(r)));
    }
    Ok(z)
}

/// Eigenvalues of `A` as `(re, im)`, sorted by real part then imaginary part.
///
/// The Schur iteration is bounded and run on `A + sI` (then shifted back): nalgebra's QR
/// iteration does not converge on the exactly structured `A` of a model with cyclic
/// coordinates (defective zero eigenvalues), and need not return at all when unbounded. The
/// defective zeros come out as a cluster of size ~1e-8 (√ε), as for any eigen solver.
pub fn eigenvalues(a: &DMatrix<f64>) -> Result<Vec<(f64, f64)>, Error> {
    let n = a.nrows();
    let schur = [0.0, 0.7, 1.9, 0.31]
        .into_iter()
        .find_map(|s| {
            let shifted = a + DMatrix::<f64>::identity(n, n) * s;
            shifted.try_schur(1e-15, 10_000).map(|sch| (s, sch))
        })
        .ok_or_else(|| Error::Design("the eigenvalue iteration did not converge".into()))?;
    let (shift, schur) = schur;
    let mut ev: Vec<(f64, f64)> = schur
        .complex_eigenvalues()
        .iter()
        .map(|c| (c.re - shift, c.im))
        .collect();
    ev.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.total_cmp(&y.1)));
    Ok(ev)
}
