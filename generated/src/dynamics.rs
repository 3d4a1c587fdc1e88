//! [`Dynamics`]: the one trait every generated model implements, so that simulation,
//! linearization, control and tools are written once for any model — generic over the number
//! of coordinates `N` and inputs `I`, with everything model-specific (names, which coordinate
//! tilts, which are rotor spins, where the ground contact force is) coming from the model.

use crate::Error;

/// A generated model: `M(q) u̇ + C(q, u) + G(q) = Q(q, τ)` with rolling contact.
pub trait Dynamics<const N: usize, const I: usize>: Sized {
    /// The model's name (its file's `name`).
    const NAME: &'static str;
    /// Generalized coordinates, in the model file's order.
    const COORDINATES: [&'static str; N];
    /// Inputs (applied torques), in order.
    const INPUTS: [&'static str; I];
    /// Parameter names (the model file's), in order.
    const PARAMETERS: &'static [&'static str];
    /// The model file's default parameter values, in the order of [`Dynamics::PARAMETERS`].
    const DEFAULTS: &'static [f64];
    /// Names of the reaction force components of [`Dynamics::reactions`].
    const REACTIONS: &'static [&'static str];
    /// Coordinates that are rotor spin angles (of gyrostat bodies).
    const SPIN_COORDINATES: &'static [usize];
    /// The coordinate that tilts the ground-contact body about its forward (X) axis, if its
    /// frame has one: at ±π/2 a wheel lies flat.
    const TILT: Option<usize>;
    /// The contact coordinates (the ground contact point's position, e.g. `x, y`), integrated
    /// from [`Dynamics::contact_velocity`]; empty for a fixed-base model.
    const CONTACT_COORDINATES: &'static [&'static str];

    /// The model with parameters in the order of [`Dynamics::PARAMETERS`] (validated).
    fn from_params(values: &[f64]) -> Result<Self, Error>;
    /// Writes the model's parameter values (in that order) to the front of `out`.
    fn write_params(&self, out: &mut [f64]);
    fn mass_matrix(&self, q: &[f64; N]) -> [[f64; N]; N];
    fn coriolis(&self, q: &[f64; N], u: &[f64; N]) -> [f64; N];
    fn gravity(&self, q: &[f64; N]) -> [f64; N];
    fn generalized_forces(&self, q: &[f64; N], tau: &[f64; I]) -> [f64; N];
    /// `u̇` from `M u̇ + C + G = Q`; errors on non-finite input or a singular `M`.
    fn forward_dynamics(
        &self,
        q: &[f64; N],
        u: &[f64; N],
        tau: &[f64; I],
    ) -> Result<[f64; N], Error>;
    fn energy(&self, q: &[f64; N], u: &[f64; N]) -> f64;
    /// Velocity of the ground contact point (its two coordinates' rates; zero for a fixed
    /// base).
    fn contact_velocity(&self, q: &[f64; N], u: &[f64; N]) -> [f64; 2];
    /// `(∂r/∂q, ∂r/∂u, ∂r/∂τ)` of `r = Q − C − G`.
    #[allow(clippy::type_complexity)]
    fn rhs_jacobian(
        &self,
        q: &[f64; N],
        u: &[f64; N],
        tau: &[f64; I],
    ) -> ([[f64; N]; N], [[f64; N]; N], [[f64; I]; N]);
    /// `Σ_j ∂M_ij/∂q_k · u̇_j`.
    fn mass_matrix_derivative(&self, q: &[f64; N], udot: &[f64; N]) -> [[f64; N]; N];
    /// The reaction forces and moments named by [`Dynamics::REACTIONS`], written to the front
    /// of `out` (applied forces may depend on the inputs `tau`; with wheels the contact forces
    /// are the multipliers of the accelerations `udot`). Errors at a degenerate contact
    /// geometry.
    fn reactions(
        &self,
        q: &[f64; N],
        u: &[f64; N],
        udot: &[f64; N],
        tau: &[f64; I],
        out: &mut [f64],
    ) -> Result<(), Error>;
    /// The ground contact force (components in the contact joint's frame, e.g. `F_X, F_Y, N`:
    /// the last is the normal force), if the model has a joint to the ground.
    fn contact_force(
        &self,
        q: &[f64; N],
        u: &[f64; N],
        udot: &[f64; N],
        tau: &[f64; I],
    ) -> Option<[f64; 3]>;

    /// Coordinates fixed by holonomic constraints (a wheel touching the ground), solved
    /// numerically ([`crate::constrained::consistent`]); empty for most models.
    const DEPENDENT: &'static [usize] = &[];
    /// Speeds fixed by the velocity constraints (`A(q) u = 0`).
    const DEPENDENT_SPEEDS: &'static [usize] = &[];
    /// The holonomic constraints `h(q)` (zero on the manifold), one per dependent coordinate.
    fn holonomic(&self, q: &[f64; N], out: &mut [f64]) -> Result<(), Error> {
        let _ = (q, out);
        Ok(())
    }
    /// `∂h/∂q` over the dependent coordinates, row-major.
    fn holonomic_jacobian(&self, q: &[f64; N], out: &mut [f64]) -> Result<(), Error> {
        let _ = (q, out);
        Ok(())
    }
    /// The rows of `A(q)` in `A u = 0`, one per dependent speed.
    fn constraint_matrix(&self, q: &[f64; N], out: &mut [[f64; N]]) -> Result<(), Error> {
        let _ = (q, out);
        Ok(())
    }
    /// `∂h/∂q` over every coordinate, row-major (`DEPENDENT.len()` rows of `N`).
    fn holonomic_gradient(&self, q: &[f64; N], out: &mut [f64]) -> Result<(), Error> {
        let _ = (q, out);
        Ok(())
    }
    /// `D_kl = Σ_j ∂A_kj/∂q_l · v_j`, one row per dependent speed.
    fn constraint_matrix_derivative(
        &self,
        q: &[f64; N],
        v: &[f64; N],
        out: &mut [[f64; N]],
    ) -> Result<(), Error> {
        let _ = (q, v, out);
        Ok(())
    }
    /// `(∂b/∂q, ∂b/∂u)` of the bias of `A u̇ + b = 0`, one row per dependent speed.
    fn constraint_bias_jacobian(
        &self,
        q: &[f64; N],
        u: &[f64; N],
        dq: &mut [[f64; N]],
        du: &mut [[f64; N]],
    ) -> Result<(), Error> {
        let _ = (q, u, dq, du);
        Ok(())
    }
}
