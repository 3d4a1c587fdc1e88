//! LQR: the continuous algebraic Riccati equation `AᵀX + XA − XBR⁻¹BᵀX + Q = 0`, solved by the
//! matrix sign function of the Hamiltonian (Roberts; Byers' determinant scaling), and the balance
//! controller `τ = τ₀ − K (x − x₀)` on the states that the linearization can move.

use nalgebra::DMatrix;

use crate::linearize::{linearize, Linearization};
use crate::simulate::Controller;
use crate::system::System;
use crate::Error;

/// The stabilising solution `X` of the CARE, checked by its residual and the closed loop.
pub fn care(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
) -> Result<DMatrix<f64>, Error> {
    let n = a.nrows();
    let r_inv = r
        .clone()
        .try_inverse()
        .ok_or_else(|| Error::Design("R is singular".into()))?;
    let g = b * &r_inv * b.transpose();
    let mut h = DMatrix::zeros(2 * n, 2 * n);
    h.view_mut((0, 0), (n, n)).copy_from(a);
    h.view_mut((0, n), (n, n)).copy_from(&(-&g));
    h.view_mut((n, 0), (n, n)).copy_from(&(-q));
    h.view_mut((n, n), (n, n)).copy_from(&(-a.transpose()));
    let mut z = h;
    let mut converged = false;
    for _ in 0..100 {
        let det = z.determinant();
        let inv = z.clone().try_inverse().ok_or_else(|| {
            Error::Design(
                "the Hamiltonian has eigenvalues on the imaginary axis (a mode that is neither stabilisable nor detectable)".into(),
            )
        })?;
        let c = det.abs().powf(1.0 / (2 * n) as f64);
        let c = if c.is_finite() && c > 0.0 { c } else { 1.0 };
        let next = (&z / c + &inv * c) * 0.5;
        let change = (&next - &z).norm();
        z = next;
        if change <= 1e-12 * z.norm() {
            converged = true;
            break;
        }
    }
    if !converged {
        return Err(Error::Design("the sign iteration did not converge".into()));
    }
    let eye = DMatrix::<f64>::identity(n, n);
    let w11 = z.view((0, 0), (n, n)).into_owned();
    let w12 = z.view((0, n), (n, n)).into_owned();
    let w21 = z.view((n, 0), (n, n)).into_owned();
    let w22 = z.view((n, n), (n, n)).into_owned();
    let mut lhs = DMatrix::zeros(2 * n, n);
    lhs.view_mut((0, 0), (n, n)).copy_from(&w12);
    lhs.view_mut((n, 0), (n, n)).copy_from(&(w22 + &eye));
    let mut rhs = DMatrix::zeros(2 * n, n);
    rhs.view_mut((0, 0), (n, n)).copy_from(&(-(w11 + &eye)));
    rhs.view_mut((n, 0), (n, n)).copy_from(&(-w21));
    let x = lhs
        .svd(true, true)
        .solve(&rhs, 1e-14)
        .map_err(|e| Error::Design(format!("least squares for X: {e}")))?;
    let x = (&x + x.transpose()) * 0.5;
    let residual = a.transpose() * &x + &x * a - &x * &g * &x + q;
    let scale = 1.0 + q.norm() + (a.transpose() * &x).norm();
    let small = residual.norm() <= 1e-8 * scale; // false for NaN too
    if !small {
        return Err(Error::Design(format!(
            "Riccati residual {:e} too large (no stabilising solution)",
            residual.norm()
        )));
    }
    Ok(x)
}

pub use crate::linearize::StateRef;

/// A full-state LQR on a subset of the states.
#[derive(Clone, Debug)]
pub struct Lqr {
    pub states: Vec<StateRef>,
    pub names: Vec<String>,
    /// `I × states.len()`.
    pub gain: DMatrix<f64>,
    pub q0: Vec<f64>,
    pub u0: Vec<f64>,
    pub tau0: Vec<f64>,
    /// Closed-loop eigenvalues of the linearization on the chosen states.
    pub closed_loop: Vec<(f64, f64)>,
}

/// The states the LQR acts on, by index into the linearization's states: coordinates whose
/// column of `A` is non-zero in a speed's row (not cyclic), and speeds whose row of `[A B]` is
/// non-zero (the others, like the upright yaw rate, are neither driven nor driving: an
/// uncontrollable neutral mode that no Riccati solution can weigh).
pub fn chosen_states(lin: &Linearization) -> Vec<usize> {
    let tol = 1e-12;
    let ns = lin.refs.len();
    let speed = |r: usize| matches!(lin.refs[r], StateRef::Speed(_));
    let mut out = Vec::new();
    for c in (0..ns).filter(|&c| !speed(c)) {
        if (0..ns).any(|r| speed(r) && lin.a[(r, c)].abs() > tol) {
            out.push(c);
        }
    }
    for r in (0..ns).filter(|&r| speed(r)) {
        let row_a = (0..ns).any(|c| c != r && lin.a[(r, c)].abs() > tol);
        let row_b = (0..lin.b.ncols()).any(|c| lin.b[(r, c)].abs() > tol);
        if row_a || row_b {
            out.push(r);
        }
    }
    out
}

/// Diagonal LQR weights: `Q` on coordinates and on speeds, `R` on every input.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Weights {
    pub coordinate: f64,
    pub speed: f64,
    pub input: f64,
}

impl Default for Weights {
    /// Gentle enough that the default unicycle recovers from 5° of tilt and rod offset with
    /// under 9 N m and |F_t|/N < 0.4 (R = 10 needs 22 N m and |F_t|/N = 0.95).
    fn default() -> Weights {
        Weights {
            coordinate: 10.0,
            speed: 1.0,
            input: 100.0,
        }
    }
}

impl Lqr {
    /// Designs the controller about `(q0, u0 = 0, τ0 = 0)` with the default [`Weights`].
    pub fn design<S: System>(sys: &S, q0: &[f64]) -> Result<Lqr, Error> {
        Lqr::design_with(sys, q0, Weights::default())
    }

    /// Designs the controller with the given weights.
    pub fn design_with<S: System>(sys: &S, q0: &[f64], w: Weights) -> Result<Lqr, Error> {
        let ni = sys.input_count();
        let q0 = q0.to_vec();
        let u0 = vec![0.0; sys.dof()];
        let tau0 = vec![0.0; ni];
        let lin = linearize(sys, &q0, &u0, &tau0)?;
        let idx = chosen_states(&lin);
        let states: Vec<StateRef> = idx.iter().map(|&k| lin.refs[k]).collect();
        let m = idx.len();
        let a = DMatrix::from_fn(m, m, |i, j| lin.a[(idx[i], idx[j])]);
        let b = DMatrix::from_fn(m, ni, |i, j| lin.b[(idx[i], j)]);
        let q = DMatrix::from_fn(m, m, |i, j| {
            if i != j {
                0.0
            } else if matches!(states[i], StateRef::Coordinate(_)) {
                w.coordinate
            } else {
                w.speed
            }
        });
        let r = DMatrix::<f64>::identity(ni, ni) * w.input;
        let x = care(&a, &b, &q, &r)?;
        let gain = b.transpose() * &x / w.input;
        let closed_loop = crate::linearize::eigenvalues(&(&a - &b * &gain))?;
        if let Some(bad) = closed_loop.iter().find(|e| e.0 >= 0.0) {
            return Err(Error::Design(format!(
                "closed loop not stable: eigenvalue {} + {}i",
                bad.0, bad.1
            )));
        }
        Ok(Lqr {
            names: idx.iter().map(|&k| lin.states[k].clone()).collect(),
            states,
            gain,
            q0,
            u0,
            tau0,
            closed_loop,
        })
    }
}

impl Controller for Lqr {
    fn torque(&mut self, _t: f64, q: &[f64], u: &[f64], tau: &mut [f64]) {
        for (k, out) in tau.iter_mut().enumerate() {
            let mut t = self.tau0.get(k).copied().unwrap_or(0.0);
            for (j, s) in self.states.iter().enumerate() {
                let dev = match *s {
                    StateRef::Coordinate(i) => q.get(i).map_or(f64::NAN, |v| v - self.q0[i]),
                    StateRef::Speed(i) => u.get(i).map_or(f64::NAN, |v| v - self.u0[i]),
                };
                t -= self.gain[(k, j)] * dev;
            }
            *out = t;
        }
    }
}
