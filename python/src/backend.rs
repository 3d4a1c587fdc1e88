//! One model behind one object-safe face, whichever code evaluates it: the runtime's compiled
//! code for a bundled model, or the generator's tapes for a model derived in-process
//! (`unicycle_cli::interpreted`). Everything the simulator and linearizer do is reached
//! through `unicycle_sim::System`, so Python runs a model exactly as the CLI does.

use nalgebra::DMatrix;
use unicycle_cli::interpreted::TaskSpace;
use unicycle_sim::linearize::linearize;
use unicycle_sim::{Controller, Options, Sample, State, Summary, System};

/// The inputs at `(t, q, u)`, written to the last argument: the simulator's controller.
pub type Torque<'a> = dyn FnMut(f64, &[f64], &[f64], &mut [f64]) + 'a;

/// A model's dynamics, sizes and names known at run time.
pub trait Backend: Send + Sync {
    fn name(&self) -> String;
    fn coordinates(&self) -> Vec<String>;
    fn speeds(&self) -> Vec<String>;
    fn inputs(&self) -> Vec<String>;
    fn parameters(&self) -> Vec<String>;
    fn param_values(&self) -> Vec<f64>;
    fn nq(&self) -> usize;
    fn nv(&self) -> usize;
    fn constrained(&self) -> bool;
    fn with_params(&self, values: &[f64]) -> Result<Box<dyn Backend>, String>;
    fn forward_dynamics_into(
        &self,
        q: &[f64],
        u: &[f64],
        tau: &[f64],
        out: &mut [f64],
    ) -> Result<(), String>;
    fn inverse_dynamics(&self, q: &[f64], u: &[f64], udot: &[f64]) -> Vec<f64>;
    /// `∂u̇/∂q`, `∂u̇/∂u` (`nv × nv`) and `∂u̇/∂τ` (`nv × inputs`), each row-major, one after
    /// the other.
    fn forward_dynamics_derivatives(
        &self,
        q: &[f64],
        u: &[f64],
        tau: &[f64],
    ) -> Result<Vec<f64>, String>;
    /// `∂τ/∂q` and `∂τ/∂u` (`nv × nv`), each row-major, one after the other; `None` with
    /// wheels.
    fn inverse_dynamics_derivatives(&self, q: &[f64], u: &[f64], udot: &[f64]) -> Option<Vec<f64>>;
    /// Row-major, `nv × nv`.
    fn mass_matrix(&self, q: &[f64]) -> Vec<f64>;
    fn energy(&self, q: &[f64], u: &[f64]) -> f64;
    /// `q` moved by `u` for `dt`: a free joint by SE(3)'s exponential map, the rest `q + u dt`.
    fn integrate(&self, q: &[f64], u: &[f64], dt: f64) -> Vec<f64>;
    /// The speeds that move `q0` to `q1` in unit time (`integrate`'s inverse).
    fn difference(&self, q0: &[f64], q1: &[f64]) -> Vec<f64>;
    /// `(q, u)` completed on the constraints in place; the holonomic residual left.
    fn consistent(&self, q: &mut [f64], u: &mut [f64]) -> Result<f64, String>;
    /// The state named by `name=value` pairs (the rest neutral), as `--init` reads it.
    fn point(&self, init: &[String]) -> Result<State, String>;
    /// `(A, B, state names, input names)`.
    fn linearize(&self, q: &[f64], u: &[f64], tau: &[f64]) -> Result<Linear, String>;
    fn simulate(
        &self,
        x0: State,
        opts: &Options,
        torque: &mut Torque<'_>,
        sample: &mut dyn FnMut(&Sample),
    ) -> Result<Summary, String>;
    /// The task-space functions at `(q, u)`, where the model has them.
    fn task_space(&self, q: &[f64], u: &[f64]) -> Result<TaskSpace, String>;
}

/// A linearization: `ẋ = A x + B τ` about the operating point.
pub struct Linear {
    pub a: DMatrix<f64>,
    pub b: DMatrix<f64>,
    pub states: Vec<String>,
    pub inputs: Vec<String>,
}

/// A Python callback as the simulator's controller.
struct Callback<'a, 'b>(&'a mut Torque<'b>);

impl Controller for Callback<'_, '_> {
    fn torque(&mut self, t: f64, q: &[f64], u: &[f64], tau: &mut [f64]) {
        (self.0)(t, q, u, tau)
    }
}

/// What differs between the two kinds of system: the task space (interpreted models only).
pub trait Kinematics {
    fn kinematics(&self, q: &[f64], u: &[f64]) -> Option<Result<TaskSpace, String>>;
}

impl Kinematics for unicycle_cli::interpreted::Interpreted {
    fn kinematics(&self, q: &[f64], u: &[f64]) -> Option<Result<TaskSpace, String>> {
        Some(self.task_space(q, u))
    }
}

impl<D, const N: usize, const I: usize, const Q: usize> Kinematics
    for unicycle_sim::Compiled<D, N, I, Q>
{
    fn kinematics(&self, _: &[f64], _: &[f64]) -> Option<Result<TaskSpace, String>> {
        None
    }
}

impl<S: System + Kinematics + Send + Sync + 'static> Backend for S {
    fn name(&self) -> String {
        System::name(self).to_string()
    }
    fn coordinates(&self) -> Vec<String> {
        System::coordinates(self)
            .iter()
            .map(|s| s.to_string())
            .collect()
    }
    fn speeds(&self) -> Vec<String> {
        System::speeds(self)
    }
    fn inputs(&self) -> Vec<String> {
        System::inputs(self).iter().map(|s| s.to_string()).collect()
    }
    fn parameters(&self) -> Vec<String> {
        System::parameters(self)
            .iter()
            .map(|s| s.to_string())
            .collect()
    }
    fn param_values(&self) -> Vec<f64> {
        System::param_values(self)
    }
    fn nq(&self) -> usize {
        System::nq(self)
    }
    fn nv(&self) -> usize {
        self.dof()
    }
    fn constrained(&self) -> bool {
        self.is_constrained()
    }
    fn with_params(&self, values: &[f64]) -> Result<Box<dyn Backend>, String> {
        System::with_params(self, values)
            .map(|s| Box::new(s) as Box<dyn Backend>)
            .map_err(|e| e.to_string())
    }
    fn forward_dynamics_into(
        &self,
        q: &[f64],
        u: &[f64],
        tau: &[f64],
        out: &mut [f64],
    ) -> Result<(), String> {
        System::forward_dynamics_into(self, q, u, tau, out).map_err(|e| e.to_string())
    }
    fn inverse_dynamics(&self, q: &[f64], u: &[f64], udot: &[f64]) -> Vec<f64> {
        System::inverse_dynamics(self, q, u, udot)
    }
    fn forward_dynamics_derivatives(
        &self,
        q: &[f64],
        u: &[f64],
        tau: &[f64],
    ) -> Result<Vec<f64>, String> {
        let (dq, du, dt) =
            System::forward_dynamics_derivatives(self, q, u, tau).map_err(|e| e.to_string())?;
        Ok([dq, du, dt].iter().flat_map(row_major).collect())
    }
    fn inverse_dynamics_derivatives(&self, q: &[f64], u: &[f64], udot: &[f64]) -> Option<Vec<f64>> {
        let (dq, du) = System::inverse_dynamics_derivatives(self, q, u, udot)?;
        Some([dq, du].iter().flat_map(row_major).collect())
    }
    fn mass_matrix(&self, q: &[f64]) -> Vec<f64> {
        let m = System::mass_matrix(self, q);
        // nalgebra stores columns; the matrix is symmetric, but say row-major anyway.
        m.transpose().as_slice().to_vec()
    }
    fn energy(&self, q: &[f64], u: &[f64]) -> f64 {
        System::energy(self, q, u)
    }
    fn integrate(&self, q: &[f64], u: &[f64], dt: f64) -> Vec<f64> {
        System::integrate(self, q, u, dt)
    }
    fn difference(&self, q0: &[f64], q1: &[f64]) -> Vec<f64> {
        System::difference(self, q0, q1)
    }
    fn consistent(&self, q: &mut [f64], u: &mut [f64]) -> Result<f64, String> {
        self.make_consistent(q, u).map_err(|e| e.to_string())
    }
    fn point(&self, init: &[String]) -> Result<State, String> {
        unicycle_cli::run::point(self, init, "init").map_err(|e| e.to_string())
    }
    fn linearize(&self, q: &[f64], u: &[f64], tau: &[f64]) -> Result<Linear, String> {
        let l = linearize(self, q, u, tau).map_err(|e| e.to_string())?;
        Ok(Linear {
            a: l.a,
            b: l.b,
            states: l.states,
            inputs: l.inputs,
        })
    }
    fn simulate(
        &self,
        x0: State,
        opts: &Options,
        torque: &mut Torque<'_>,
        sample: &mut dyn FnMut(&Sample),
    ) -> Result<Summary, String> {
        unicycle_sim::simulate(self, &mut Callback(torque), x0, opts, |s| {
            sample(s);
            Ok(())
        })
        .map_err(|e| e.to_string())
    }
    fn task_space(&self, q: &[f64], u: &[f64]) -> Result<TaskSpace, String> {
        match self.kinematics(q, u) {
            Some(r) => r,
            None => Err(format!(
                "{}: the task-space functions are evaluated for models derived in-process (load its model file)",
                System::name(self)
            )),
        }
    }
}

/// A matrix's entries row by row (nalgebra stores columns).
fn row_major(m: &DMatrix<f64>) -> Vec<f64> {
    m.transpose().as_slice().to_vec()
}
