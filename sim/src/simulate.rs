//! The simulation loop: integrate, sample at the output step, stop with a reason.

use crate::integrate::{dopri_to, rk4_step, Method, Stages, State, Stats};
use crate::system::System;
use crate::Error;

/// Torques as a function of time and state (evaluated at every stage of the integrator),
/// one per input of the model.
pub trait Controller {
    fn torque(&mut self, t: f64, q: &[f64], u: &[f64], tau: &mut [f64]);
}

/// No torque at all.
pub struct ZeroTorque;

impl Controller for ZeroTorque {
    fn torque(&mut self, _t: f64, _q: &[f64], _u: &[f64], tau: &mut [f64]) {
        tau.fill(0.0);
    }
}

/// What to integrate and what to check.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Options {
    pub t_end: f64,
    /// Output step (and the step of RK4).
    pub dt: f64,
    pub method: Method,
    /// Friction coefficient for the slip check; `None` checks only `N > 0`.
    pub mu: Option<f64>,
}

/// One output row.
#[derive(Clone, Debug, PartialEq)]
pub struct Sample {
    pub t: f64,
    pub state: State,
    pub energy: f64,
    pub tau: Vec<f64>,
    /// Contact force (components in the contact joint's frame, normal last), if the model has
    /// a joint to the ground.
    pub contact: Option<[f64; 3]>,
}

/// What a finished run measured.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Summary {
    pub samples: usize,
    /// Right-hand-side evaluations.
    pub evaluations: usize,
    /// Largest `|E(t) − E(0)|` seen at the samples.
    pub max_energy_drift: f64,
    pub min_normal: f64,
    pub stats: Stats,
}

fn dyn_err(t: f64, e: unicycle_dynamics::Error) -> Error {
    Error::Dynamics {
        t,
        message: e.to_string(),
    }
}

/// Runs a simulation from `x0`, calling `sample` at `t = 0, dt, 2 dt, ...`.
pub fn simulate<S, C>(
    sys: &S,
    ctrl: &mut C,
    x0: State,
    opts: &Options,
    mut sample: impl FnMut(&Sample) -> Result<(), Error>,
) -> Result<Summary, Error>
where
    S: System,
    C: Controller,
{
    let Options {
        t_end, dt, method, ..
    } = *opts;
    if !(dt.is_finite() && dt > 0.0) {
        return Err(Error::Input(format!(
            "--dt must be a positive number, is {dt}"
        )));
    }
    if !(t_end.is_finite() && t_end > 0.0) {
        return Err(Error::Input(format!(
            "--t-end must be a positive number, is {t_end}"
        )));
    }
    let steps = (t_end / dt).round();
    if steps > 1e9 {
        return Err(Error::Input(format!(
            "t_end / dt = {steps} steps is too many (the limit is 1e9 output steps)"
        )));
    }
    let steps = steps.max(1.0) as usize;
    if let Some(mu) = opts.mu {
        if !(mu.is_finite() && mu >= 0.0) {
            return Err(Error::Input(format!(
                "--mu must be a non-negative number, is {mu}"
            )));
        }
    }
    // The tilt of the ground-contact body (the model's RotX of that body's frame): flat at ±π/2.
    let theta = sys.tilt();
    let (n, nq) = (sys.dof(), sys.nq());
    if x0.q.len() != nq || x0.u.len() != n {
        return Err(Error::Input(format!(
            "the initial state has {} coordinates and {} speeds, {} has {nq} and {n}",
            x0.q.len(),
            x0.u.len(),
            sys.name()
        )));
    }
    let mut tau = vec![0.0; sys.input_count()];
    let mut stages = Stages::new(n);
    // Each step in a chart centred on its start (the identity without free joints; see
    // `crate::manifold`): the integrator's state has the speeds' size.
    let mut chart = crate::manifold::Chart::new(sys.quaternions());
    let mut local = State::zero(n);
    let mut q_at = vec![0.0; nq];
    let mut evaluations = 0usize;
    let mut summary = Summary {
        min_normal: f64::INFINITY,
        ..Summary::default()
    };
    let constrained = !sys.dependent().is_empty() || !sys.dependent_speeds().is_empty();
    let e0 = sys.energy(&x0.q, &x0.u);
    let mut x = x0;
    let mut h = dt;
    for k in 0..=steps {
        let t = k as f64 * dt;
        if k > 0 {
            let t0 = (k - 1) as f64 * dt;
            chart.centre(&x.q, &mut local.q);
            local.u.copy_from_slice(&x.u);
            local.xy = x.xy;
            let mut rhs = |t: f64, x: &State, dx: &mut State| -> Result<(), Error> {
                evaluations += 1;
                chart.configuration(&x.q, &mut q_at);
                ctrl.torque(t, &q_at, &x.u, &mut tau);
                sys.forward_dynamics_into(&q_at, &x.u, &tau, &mut dx.u)
                    .map_err(|e| dyn_err(t, e))?;
                chart.rate(&x.q, &q_at, &x.u, &mut dx.q);
                dx.xy = sys.contact_velocity(&q_at, &x.u);
                Ok(())
            };

            match method {
                Method::Rk4 => rk4_step(&mut rhs, &mut stages, t0, &mut local, dt)?,
                Method::DormandPrince { rtol, atol } => dopri_to(
                    &mut rhs,
                    &mut stages,
                    t0,
                    t,
                    &mut local,
                    &mut h,
                    rtol,
                    atol,
                    &mut summary.stats,
                )?,
            }
            chart.configuration(&local.q, &mut x.q);
            x.u.copy_from_slice(&local.u);
            x.xy = local.xy;
            // Coordinate partitioning: the dependent coordinates and speeds solved again from
            // the independent ones after each step, so the state stays on the constraints
            // (to Newton's tolerance) instead of drifting off with the integration error.
            if constrained {
                sys.make_consistent(&mut x.q, &mut x.u)
                    .map_err(|e| dyn_err(t, e))?;
            }
        }
        if let Some(i) = theta {
            if x.q[i].abs() >= std::f64::consts::FRAC_PI_2 {
                return Err(Error::Fell {
                    t,
                    name: sys.coordinates()[i].to_string(),
                    theta: x.q[i],
                });
            }
        }
        // The torque and the contact force at the sample (outside the integrator's count).
        ctrl.torque(t, &x.q, &x.u, &mut tau);
        let a = sys
            .forward_dynamics(&x.q, &x.u, &tau)
            .map_err(|e| dyn_err(t, e))?;
        // A model without a joint to the ground has no contact force to check.
        let contact = sys.contact_force(&x.q, &x.u, &a, &tau);
        let normal = contact.map_or(f64::INFINITY, |c| c[2]);
        if let Some(c) = contact {
            if normal <= 0.0 {
                return Err(Error::LostContact { t, normal });
            }
            if let Some(mu) = opts.mu {
                let ratio = c[0].hypot(c[1]) / normal;
                if ratio > mu {
                    return Err(Error::Slipping { t, ratio, mu });
                }
            }
        }
        let energy = sys.energy(&x.q, &x.u);
        summary.max_energy_drift = summary.max_energy_drift.max((energy - e0).abs());
        summary.min_normal = summary.min_normal.min(normal);
        summary.samples += 1;
        // (The sample owns its state and torques: moved back after the callback.)
        let s = Sample {
            t,
            state: x,
            energy,
            tau,
            contact,
        };
        sample(&s)?;
        (x, tau) = (s.state, s.tau);
    }
    summary.evaluations = evaluations;
    Ok(summary)
}
