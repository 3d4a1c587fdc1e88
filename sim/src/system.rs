//! [`System`]: what the simulation, linearization and LQR need of a model, generic over the
//! number of coordinates `N` and inputs `I`, so that they are written once. Every generated
//! model is one (through its [`Dynamics`] impl); a model interpreted at run time from a model
//! file (the CLI's) is another. Names and the rest of the model's description are methods, so
//! that a model known only at run time can answer them.

use unicycle_dynamics::Dynamics;

use crate::Error;

/// A model the simulation can run. Every generated model is one (blanket impl over
/// [`Dynamics`]).
pub trait System<const N: usize, const I: usize>: Sized {
    /// The model's name.
    fn name(&self) -> &str;
    fn coordinates(&self) -> [&str; N];
    fn inputs(&self) -> [&str; I];
    /// Parameter names, in the model file's order.
    fn parameters(&self) -> Vec<&str>;
    /// The parameter values this model was built with, in that order.
    fn param_values(&self) -> Vec<f64>;
    /// The same model with other parameter values (validated).
    fn with_params(&self, values: &[f64]) -> Result<Self, Error>;
    /// Coordinates that are rotor spin angles.
    fn spin_coordinates(&self) -> Vec<usize>;
    /// The contact coordinates (the ground contact point, e.g. `x, y`); empty for a fixed
    /// base, whose contact velocity is zero.
    fn contact_coordinates(&self) -> Vec<&str>;
    /// The coordinate that tilts the ground-contact body about its forward axis, if any.
    fn tilt(&self) -> Option<usize>;
    fn forward_dynamics(
        &self,
        q: &[f64; N],
        u: &[f64; N],
        tau: &[f64; I],
    ) -> Result<[f64; N], unicycle_dynamics::Error>;
    fn mass_matrix(&self, q: &[f64; N]) -> [[f64; N]; N];
    fn energy(&self, q: &[f64; N], u: &[f64; N]) -> f64;
    fn contact_velocity(&self, q: &[f64; N], u: &[f64; N]) -> [f64; 2];
    /// The ground contact force (normal last), if the model has a joint to the ground.
    fn contact_force(
        &self,
        q: &[f64; N],
        u: &[f64; N],
        a: &[f64; N],
        tau: &[f64; I],
    ) -> Option<[f64; 3]>;
    #[allow(clippy::type_complexity)]
    fn rhs_jacobian(
        &self,
        q: &[f64; N],
        u: &[f64; N],
        tau: &[f64; I],
    ) -> ([[f64; N]; N], [[f64; N]; N], [[f64; I]; N]);
    fn mass_matrix_derivative(&self, q: &[f64; N], a: &[f64; N]) -> [[f64; N]; N];
    /// Whether the model has wheel constraints (dependent coordinates and speeds).
    fn is_constrained(&self) -> bool {
        false
    }
    /// Completes a state on the constraint manifold (dependent coordinates and speeds);
    /// returns the remaining holonomic residual.
    fn make_consistent(
        &self,
        q: &mut [f64; N],
        u: &mut [f64; N],
    ) -> Result<f64, unicycle_dynamics::Error> {
        let _ = (q, u);
        Ok(0.0)
    }
    /// The coordinates solved from the holonomic constraints (none without wheels).
    fn dependent(&self) -> Vec<usize> {
        Vec::new()
    }
    /// The speeds solved from the velocity constraints `A(q) u = 0`.
    fn dependent_speeds(&self) -> Vec<usize> {
        Vec::new()
    }
    /// `r = Q − C − G`.
    fn rhs(&self, q: &[f64; N], u: &[f64; N], tau: &[f64; I]) -> [f64; N];
    /// `∂h/∂q` over every coordinate, row-major (one row per dependent coordinate).
    fn holonomic_gradient(
        &self,
        q: &[f64; N],
        out: &mut [f64],
    ) -> Result<(), unicycle_dynamics::Error> {
        let _ = (q, out);
        Ok(())
    }
    /// The rows of `A(q)`, one per dependent speed.
    fn constraint_matrix(
        &self,
        q: &[f64; N],
        out: &mut [[f64; N]],
    ) -> Result<(), unicycle_dynamics::Error> {
        let _ = (q, out);
        Ok(())
    }
    /// `D_kl = Σ_j ∂A_kj/∂q_l · v_j`.
    fn constraint_matrix_derivative(
        &self,
        q: &[f64; N],
        v: &[f64; N],
        out: &mut [[f64; N]],
    ) -> Result<(), unicycle_dynamics::Error> {
        let _ = (q, v, out);
        Ok(())
    }
    /// `(∂b/∂q, ∂b/∂u)` of `A u̇ + b = 0`.
    fn constraint_bias_jacobian(
        &self,
        q: &[f64; N],
        u: &[f64; N],
        dq: &mut [[f64; N]],
        du: &mut [[f64; N]],
    ) -> Result<(), unicycle_dynamics::Error> {
        let _ = (q, u, dq, du);
        Ok(())
    }
    /// The largest holonomic residual `|h(q)|` (0 without constraints).
    fn holonomic_residual(&self, q: &[f64; N]) -> Result<f64, unicycle_dynamics::Error> {
        let _ = q;
        Ok(0.0)
    }
}

impl<const N: usize, const I: usize, D: Dynamics<N, I>> System<N, I> for D {
    fn name(&self) -> &str {
        D::NAME
    }
    fn is_constrained(&self) -> bool {
        !D::DEPENDENT.is_empty() || !D::DEPENDENT_SPEEDS.is_empty()
    }
    fn make_consistent(
        &self,
        q: &mut [f64; N],
        u: &mut [f64; N],
    ) -> Result<f64, unicycle_dynamics::Error> {
        if System::is_constrained(self) {
            unicycle_dynamics::constrained::consistent(self, q, u)
        } else {
            Ok(0.0)
        }
    }
    fn holonomic_residual(&self, q: &[f64; N]) -> Result<f64, unicycle_dynamics::Error> {
        let mut h = [0.0; unicycle_dynamics::constrained::MAX];
        let k = D::DEPENDENT.len().min(h.len());
        self.holonomic(q, &mut h[..k])?;
        Ok(h[..k].iter().fold(0.0, |a, v| a.max(v.abs())))
    }
    fn dependent(&self) -> Vec<usize> {
        D::DEPENDENT.to_vec()
    }
    fn dependent_speeds(&self) -> Vec<usize> {
        D::DEPENDENT_SPEEDS.to_vec()
    }
    fn rhs(&self, q: &[f64; N], u: &[f64; N], tau: &[f64; I]) -> [f64; N] {
        let (c, g, f) = (
            self.coriolis(q, u),
            self.gravity(q),
            self.generalized_forces(q, tau),
        );
        std::array::from_fn(|i| f[i] - c[i] - g[i])
    }
    fn holonomic_gradient(
        &self,
        q: &[f64; N],
        out: &mut [f64],
    ) -> Result<(), unicycle_dynamics::Error> {
        Dynamics::holonomic_gradient(self, q, out)
    }
    fn constraint_matrix(
        &self,
        q: &[f64; N],
        out: &mut [[f64; N]],
    ) -> Result<(), unicycle_dynamics::Error> {
        Dynamics::constraint_matrix(self, q, out)
    }
    fn constraint_matrix_derivative(
        &self,
        q: &[f64; N],
        v: &[f64; N],
        out: &mut [[f64; N]],
    ) -> Result<(), unicycle_dynamics::Error> {
        Dynamics::constraint_matrix_derivative(self, q, v, out)
    }
    fn constraint_bias_jacobian(
        &self,
        q: &[f64; N],
        u: &[f64; N],
        dq: &mut [[f64; N]],
        du: &mut [[f64; N]],
    ) -> Result<(), unicycle_dynamics::Error> {
        Dynamics::constraint_bias_jacobian(self, q, u, dq, du)
    }
    fn coordinates(&self) -> [&str; N] {
        D::COORDINATES
    }
    fn inputs(&self) -> [&str; I] {
        D::INPUTS
    }
    fn parameters(&self) -> Vec<&str> {
        D::PARAMETERS.to_vec()
    }
    fn param_values(&self) -> Vec<f64> {
        let mut v = vec![0.0; D::PARAMETERS.len()];
        self.write_params(&mut v);
        v
    }
    fn with_params(&self, values: &[f64]) -> Result<Self, Error> {
        D::from_params(values).map_err(|e| Error::Input(format!("{}: {e}", D::NAME)))
    }
    fn spin_coordinates(&self) -> Vec<usize> {
        D::SPIN_COORDINATES.to_vec()
    }
    fn contact_coordinates(&self) -> Vec<&str> {
        D::CONTACT_COORDINATES.to_vec()
    }
    fn tilt(&self) -> Option<usize> {
        D::TILT
    }
    fn forward_dynamics(
        &self,
        q: &[f64; N],
        u: &[f64; N],
        tau: &[f64; I],
    ) -> Result<[f64; N], unicycle_dynamics::Error> {
        Dynamics::forward_dynamics(self, q, u, tau)
    }
    fn mass_matrix(&self, q: &[f64; N]) -> [[f64; N]; N] {
        Dynamics::mass_matrix(self, q)
    }
    fn energy(&self, q: &[f64; N], u: &[f64; N]) -> f64 {
        Dynamics::energy(self, q, u)
    }
    fn contact_velocity(&self, q: &[f64; N], u: &[f64; N]) -> [f64; 2] {
        Dynamics::contact_velocity(self, q, u)
    }
    fn contact_force(
        &self,
        q: &[f64; N],
        u: &[f64; N],
        a: &[f64; N],
        tau: &[f64; I],
    ) -> Option<[f64; 3]> {
        Dynamics::contact_force(self, q, u, a, tau)
    }
    fn rhs_jacobian(
        &self,
        q: &[f64; N],
        u: &[f64; N],
        tau: &[f64; I],
    ) -> ([[f64; N]; N], [[f64; N]; N], [[f64; I]; N]) {
        Dynamics::rhs_jacobian(self, q, u, tau)
    }
    fn mass_matrix_derivative(&self, q: &[f64; N], a: &[f64; N]) -> [[f64; N]; N] {
        Dynamics::mass_matrix_derivative(self, q, a)
    }
}
