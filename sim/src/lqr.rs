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
    /// The inputs, the gain's rows.
    pub inputs: Vec<String>,
    /// The states left out, each with the reason.
    pub left_out: Vec<(String, String)>,
    /// Where the free joints' quaternions stand in `q` (their states are tangent: `q ⊖ q0`).
    pub quaternions: Vec<usize>,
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

/// Cyclic coordinates the LQR can regulate too: a coordinate that no force depends on but
/// whose own speed is chosen (a cart's position, whose speed the force drives: its integral),
/// unless it is a rotor's spin angle (whose rate is what a balance controller regulates).
fn reachable_cyclic(lin: &Linearization, chosen: &[usize], spins: &[usize]) -> Vec<usize> {
    (0..lin.refs.len())
        .filter(|k| !chosen.contains(k))
        .filter(|&k| match lin.refs[k] {
            StateRef::Coordinate(i) => {
                !spins.contains(&i)
                    && lin
                        .refs
                        .iter()
                        .position(|r| *r == StateRef::Speed(i))
                        .is_some_and(|s| chosen.contains(&s))
            }
            StateRef::Speed(_) => false,
        })
        .collect()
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

/// Per-state and per-input weights over [`Weights`]: `(name, weight)` of a state
/// (`theta`, `theta_dot`) or of an input. A state named here is regulated even where the
/// default choice leaves it out (a rotor's angle); weight 0 leaves it out.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Overrides {
    pub states: Vec<(String, f64)>,
    pub inputs: Vec<(String, f64)>,
}

impl Lqr {
    /// Designs the controller about `(q0, u0 = 0, τ0 = 0)` with the default [`Weights`].
    pub fn design<S: System>(sys: &S, q0: &[f64]) -> Result<Lqr, Error> {
        Lqr::design_with(sys, q0, Weights::default())
    }

    /// Designs the controller with the given weights.
    pub fn design_with<S: System>(sys: &S, q0: &[f64], w: Weights) -> Result<Lqr, Error> {
        Lqr::design_weighted(sys, q0, w, &Overrides::default())
    }

    /// Designs the controller with the given weights and overrides. The states: those
    /// [`chosen_states`] finds, the cyclic coordinates whose speed is among them (unless a
    /// rotor's angle), and any the overrides name; the others are left out, each with the
    /// reason in [`Lqr::left_out`].
    pub fn design_weighted<S: System>(
        sys: &S,
        q0: &[f64],
        w: Weights,
        over: &Overrides,
    ) -> Result<Lqr, Error> {
        let ni = sys.input_count();
        let q0 = q0.to_vec();
        let u0 = vec![0.0; sys.dof()];
        if q0.len() != sys.nq() {
            return Err(Error::Input(format!(
                "{} coordinates given, {} has {}",
                q0.len(),
                sys.name(),
                sys.nq()
            )));
        }
        let tau0 = vec![0.0; ni];
        let lin = linearize(sys, &q0, &u0, &tau0)?;
        for (name, _) in &over.states {
            if !lin.states.contains(name) {
                return Err(Error::Design(format!(
                    "--q-weight {name}: not a state of the linearization (states: {})",
                    lin.states.join(", ")
                )));
            }
        }
        for (name, _) in &over.inputs {
            if !lin.inputs.contains(name) {
                return Err(Error::Design(format!(
                    "--r-weight {name}: not an input (inputs: {})",
                    lin.inputs.join(", ")
                )));
            }
        }
        let weight_of = |k: usize| over.states.iter().find(|(n, _)| *n == lin.states[k]);
        let mut chosen = chosen_states(&lin);
        let spins = sys.spin_coordinates();
        let extra = reachable_cyclic(&lin, &chosen, &spins);
        // Named in the overrides: in with a positive weight, out with zero.
        let named: Vec<usize> = (0..lin.states.len())
            .filter(|&k| weight_of(k).is_some_and(|(_, w)| *w > 0.0))
            .filter(|k| !chosen.contains(k) && !extra.contains(k))
            .collect();
        chosen.retain(|&k| weight_of(k).is_none_or(|(_, w)| *w > 0.0));
        let extra: Vec<usize> = extra
            .into_iter()
            .filter(|&k| weight_of(k).is_none_or(|(_, w)| *w > 0.0))
            .collect();
        let with_all: Vec<usize> = chosen.iter().chain(&extra).chain(&named).copied().collect();
        let mut failed_extra = None;
        let design = match solve(&lin, &sort(with_all), w, over) {
            Ok(d) => d,
            Err(e) if !extra.is_empty() && named.is_empty() => {
                failed_extra = Some(e.to_string());
                solve(&lin, &sort(chosen.clone()), w, over)?
            }
            Err(e) => return Err(e),
        };
        let (idx, states, gain, closed_loop) = design;
        let left_out = (0..lin.states.len())
            .filter(|k| !idx.contains(k))
            .map(|k| {
                let why = if weight_of(k).is_some() {
                    "weight 0 given".to_string()
                } else if let Some(e) = failed_extra.as_ref().filter(|_| extra.contains(&k)) {
                    format!("cyclic; the design with it failed ({e})")
                } else {
                    match lin.refs[k] {
                        StateRef::Coordinate(i) if spins.contains(&i) => {
                            "a rotor's spin angle (its rate is regulated; --q-weight NAME=W regulates the angle too)".to_string()
                        }
                        StateRef::Coordinate(_) => {
                            "cyclic, and no input moves its speed (a neutral mode)".to_string()
                        }
                        StateRef::Speed(_) => {
                            "neither moved by the inputs nor moving any other state (a neutral mode)"
                                .to_string()
                        }
                    }
                };
                (lin.states[k].clone(), why)
            })
            .collect();
        Ok(Lqr {
            names: idx.iter().map(|&k| lin.states[k].clone()).collect(),
            inputs: lin.inputs.clone(),
            states,
            gain,
            q0,
            u0,
            tau0,
            closed_loop,
            left_out,
            quaternions: sys.quaternions(),
        })
    }

    /// The gain as text: a row per input, a column per state.
    pub fn gain_table(&self) -> String {
        let mut out = format!("{:>12}", "K");
        for n in &self.names {
            out.push_str(&format!(" {n:>14}"));
        }
        out.push('\n');
        for (r, input) in self.inputs.iter().enumerate() {
            out.push_str(&format!("{input:>12}"));
            for c in 0..self.names.len() {
                out.push_str(&format!(" {:>14.6e}", self.gain[(r, c)]));
            }
            out.push('\n');
        }
        out
    }
}

fn sort(mut v: Vec<usize>) -> Vec<usize> {
    v.sort_unstable();
    v.dedup();
    v
}

/// The Riccati design on the states `idx`: their refs, the gain and the closed-loop
/// eigenvalues; `Err` unless the closed loop is stable.
#[allow(clippy::type_complexity)]
fn solve(
    lin: &Linearization,
    idx: &[usize],
    w: Weights,
    over: &Overrides,
) -> Result<(Vec<usize>, Vec<StateRef>, DMatrix<f64>, Vec<(f64, f64)>), Error> {
    let ni = lin.b.ncols();
    let states: Vec<StateRef> = idx.iter().map(|&k| lin.refs[k]).collect();
    let m = idx.len();
    let a = DMatrix::from_fn(m, m, |i, j| lin.a[(idx[i], idx[j])]);
    let b = DMatrix::from_fn(m, ni, |i, j| lin.b[(idx[i], j)]);
    let q = DMatrix::from_fn(m, m, |i, j| {
        if i != j {
            return 0.0;
        }
        let name = &lin.states[idx[i]];
        match over.states.iter().find(|(n, _)| n == name) {
            Some((_, v)) => *v,
            None if matches!(states[i], StateRef::Coordinate(_)) => w.coordinate,
            None => w.speed,
        }
    });
    let r = DMatrix::from_fn(ni, ni, |i, j| {
        if i != j {
            return 0.0;
        }
        over.inputs
            .iter()
            .find(|(n, _)| *n == lin.inputs[i])
            .map_or(w.input, |(_, v)| *v)
    });
    // NaN is no weight either.
    if let Some(bad) =
        (0..ni).find(|&i| r[(i, i)].partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater))
    {
        return Err(Error::Design(format!(
            "the weight of input {} must be positive",
            lin.inputs[bad]
        )));
    }
    let x = care(&a, &b, &q, &r)?;
    let r_inv = DMatrix::from_fn(ni, ni, |i, j| if i == j { 1.0 / r[(i, i)] } else { 0.0 });
    let gain = &r_inv * b.transpose() * &x;
    let closed_loop = crate::linearize::eigenvalues(&(&a - &b * &gain))?;
    if let Some(bad) = closed_loop.iter().find(|e| e.0 >= 0.0) {
        return Err(Error::Design(format!(
            "closed loop not stable: eigenvalue {} + {}i",
            bad.0, bad.1
        )));
    }
    Ok((idx.to_vec(), states, gain, closed_loop))
}

impl Controller for Lqr {
    fn torque(&mut self, _t: f64, q: &[f64], u: &[f64], tau: &mut [f64]) {
        // With free joints the coordinates' deviation is in the tangent space: q ⊖ q0.
        let tangent = (!self.quaternions.is_empty())
            .then(|| crate::manifold::difference(&self.quaternions, &self.q0, q));
        for (k, out) in tau.iter_mut().enumerate() {
            let mut t = self.tau0.get(k).copied().unwrap_or(0.0);
            for (j, s) in self.states.iter().enumerate() {
                let dev = match *s {
                    StateRef::Coordinate(i) => match &tangent {
                        Some(d) => d.get(i).copied().unwrap_or(f64::NAN),
                        None => q.get(i).map_or(f64::NAN, |v| v - self.q0[i]),
                    },
                    StateRef::Speed(i) => u.get(i).map_or(f64::NAN, |v| v - self.u0[i]),
                };
                t -= self.gain[(k, j)] * dev;
            }
            *out = t;
        }
    }
}
