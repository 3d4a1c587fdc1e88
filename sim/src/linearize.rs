//! State-space `ẋ = A x + B τ` about an operating point, `x = (q, u)`, from the generated exact
//! Jacobians: `∂u̇/∂q = M⁻¹ (∂r/∂q − ∂M/∂q · u̇)`, `∂u̇/∂u = M⁻¹ ∂r/∂u`, `∂u̇/∂τ = M⁻¹ ∂r/∂τ`
//! with `r = Q − C − G`. No finite differences. (`x, y` do not feed back and are left out.)

use nalgebra::DMatrix;

use crate::system::System;
use crate::Error;

/// The linearization and the names of its states and inputs.
#[derive(Clone, Debug)]
pub struct Linearization {
    pub a: DMatrix<f64>,
    pub b: DMatrix<f64>,
    /// `q...` then `q_dot...`.
    pub states: Vec<String>,
    pub inputs: Vec<String>,
}

pub fn linearize<const N: usize, const I: usize, S: System<N, I>>(
    sys: &S,
    q: &[f64; N],
    u: &[f64; N],
    tau: &[f64; I],
) -> Result<Linearization, Error> {
    let accel = sys
        .forward_dynamics(q, u, tau)
        .map_err(|e| Error::Design(format!("at the operating point: {e}")))?;
    let mq = sys.mass_matrix(q);
    let m = DMatrix::from_fn(N, N, |i, j| mq[i][j]);
    let chol = m
        .cholesky()
        .ok_or_else(|| Error::Design("M is not positive definite at the operating point".into()))?;
    let (jq, ju, jt) = sys.rhs_jacobian(q, u, tau);
    let dm = sys.mass_matrix_derivative(q, &accel);
    let dq = chol.solve(&DMatrix::from_fn(N, N, |i, k| jq[i][k] - dm[i][k]));
    let du = chol.solve(&DMatrix::from_fn(N, N, |i, k| ju[i][k]));
    let dt = chol.solve(&DMatrix::from_fn(N, I, |i, k| jt[i][k]));
    let mut a = DMatrix::zeros(2 * N, 2 * N);
    let mut b = DMatrix::zeros(2 * N, I);
    for i in 0..N {
        a[(i, N + i)] = 1.0;
    }
    a.view_mut((N, 0), (N, N)).copy_from(&dq);
    a.view_mut((N, N), (N, N)).copy_from(&du);
    b.view_mut((N, 0), (N, I)).copy_from(&dt);
    let coords = sys.coordinates();
    let mut states: Vec<String> = coords.iter().map(|c| c.to_string()).collect();
    states.extend(coords.iter().map(|c| format!("{c}_dot")));
    Ok(Linearization {
        a,
        b,
        states,
        inputs: sys.inputs().iter().map(|s| s.to_string()).collect(),
    })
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
