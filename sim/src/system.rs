//! [`System`]: what the simulation, linearization and LQR need of a model, with its sizes known
//! at run time, so that they are written once for any model — a generated one (through
//! [`Compiled`], over its [`Dynamics`] impl) or one interpreted from a model file (the CLI's),
//! of any number of coordinates and inputs. Names and the rest of the model's description are
//! methods, so that a model known only at run time can answer them.
//!
//! Slices in, vectors out: a slice of the wrong length is a programming error, answered
//! without a panic (missing entries read as NaN, which `forward_dynamics` refuses).

use nalgebra::DMatrix;
use unicycle_dynamics::{Dynamics, Error as DynError};

use crate::Error;

/// A model the simulation can run.
pub trait System: Sized {
    /// The model's name.
    fn name(&self) -> &str;
    /// Generalized coordinates: the entries of `q` (a free joint's seven, `x, y, z, qx, qy,
    /// qz, qw`, for its six speeds).
    fn coordinates(&self) -> Vec<&str>;
    fn inputs(&self) -> Vec<&str>;
    /// The number of speeds (and of coordinates, but with free joints).
    fn dof(&self) -> usize {
        self.coordinates().len()
    }
    /// The length of `q`.
    fn nq(&self) -> usize {
        self.coordinates().len()
    }
    /// The speeds' names: `<coordinate>_dot`, a free joint's its own (`base_vx`, ...).
    fn speeds(&self) -> Vec<String> {
        self.coordinates()
            .iter()
            .map(|c| format!("{c}_dot"))
            .collect()
    }
    /// Where each free joint's quaternion stands in `q`. The free joints come first: joint
    /// `k`'s position at `q[7k..]`, its speeds at `u[6k..]`; each other coordinate `q[i + F]`
    /// moves at `u[i]` (`F` free joints).
    fn quaternions(&self) -> Vec<usize> {
        Vec::new()
    }
    /// The neutral configuration: zero, each quaternion the identity.
    fn neutral(&self) -> Vec<f64> {
        let mut q = vec![0.0; self.nq()];
        for k in self.quaternions() {
            q[k + 3] = 1.0;
        }
        q
    }
    /// `q` moved by the speeds `u` for `dt`: a free joint by SE(3)'s exponential map
    /// (`unicycle_dynamics::lie`), the rest `q + u dt`.
    fn integrate(&self, q: &[f64], u: &[f64], dt: f64) -> Vec<f64> {
        crate::manifold::integrate(&self.quaternions(), q, u, dt)
    }
    /// The speeds that [`System::integrate`] moves `q0` to `q1` with in unit time.
    fn difference(&self, q0: &[f64], q1: &[f64]) -> Vec<f64> {
        crate::manifold::difference(&self.quaternions(), q0, q1)
    }
    /// The number of inputs.
    fn input_count(&self) -> usize {
        self.inputs().len()
    }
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
    fn forward_dynamics(&self, q: &[f64], u: &[f64], tau: &[f64]) -> Result<Vec<f64>, DynError>;
    /// [`System::forward_dynamics`] written to `out` (the integrator's form: no allocation
    /// where the model allows).
    fn forward_dynamics_into(
        &self,
        q: &[f64],
        u: &[f64],
        tau: &[f64],
        out: &mut [f64],
    ) -> Result<(), DynError> {
        for (o, v) in out.iter_mut().zip(self.forward_dynamics(q, u, tau)?) {
            *o = v;
        }
        Ok(())
    }
    fn mass_matrix(&self, q: &[f64]) -> DMatrix<f64>;
    /// The generalized forces that give the accelerations `udot`: `M u̇ + C + G`, less any
    /// generalized force the model applies at zero inputs. (A model interpreted from its plan
    /// evaluates its generated `inverse_dynamics`, `M u̇ + C + G`, where it has one.)
    fn inverse_dynamics(&self, q: &[f64], u: &[f64], udot: &[f64]) -> Vec<f64> {
        inverse_by_rows(self, q, u, udot)
    }
    fn energy(&self, q: &[f64], u: &[f64]) -> f64;
    fn contact_velocity(&self, q: &[f64], u: &[f64]) -> [f64; 2];
    /// The ground contact force (normal last), if the model has a joint to the ground.
    fn contact_force(&self, q: &[f64], u: &[f64], a: &[f64], tau: &[f64]) -> Option<[f64; 3]>;
    /// `r = Q − C − G`.
    fn rhs(&self, q: &[f64], u: &[f64], tau: &[f64]) -> Vec<f64>;
    /// `(∂r/∂q, ∂r/∂u, ∂r/∂τ)` of a model with wheels (the linearization on their
    /// constraints); `None` without (its forward dynamics has derivatives of its own).
    fn rhs_jacobian(&self, q: &[f64], u: &[f64], tau: &[f64]) -> Option<ForwardDerivatives>;
    /// `D_ik = Σ_j ∂M_ij/∂q_k · a_j` of a model with wheels; `None` without.
    fn mass_matrix_derivative(&self, q: &[f64], a: &[f64]) -> Option<DMatrix<f64>>;
    /// `(∂u̇/∂q, ∂u̇/∂u, ∂u̇/∂τ)` of the forward dynamics (`∂/∂q` in the tangent space of a
    /// free joint): the generated `forward_dynamics_derivatives`. Errors as
    /// `forward_dynamics`, and `Unavailable` for a model with wheels.
    fn forward_dynamics_derivatives(
        &self,
        q: &[f64],
        u: &[f64],
        tau: &[f64],
    ) -> Result<ForwardDerivatives, DynError>;
    /// `(∂τ/∂q, ∂τ/∂u)` of the inverse dynamics at `(q, u, u̇)` (`∂τ/∂u̇` is `M`): the
    /// generated `inverse_dynamics_derivatives`; `None` for a model with wheels.
    fn inverse_dynamics_derivatives(
        &self,
        q: &[f64],
        u: &[f64],
        udot: &[f64],
    ) -> Option<(DMatrix<f64>, DMatrix<f64>)>;
    /// Whether the model has wheel constraints (dependent coordinates and speeds).
    fn is_constrained(&self) -> bool {
        !self.dependent().is_empty() || !self.dependent_speeds().is_empty()
    }
    /// The coordinates solved from the holonomic constraints (none without wheels).
    fn dependent(&self) -> Vec<usize> {
        Vec::new()
    }
    /// The speeds solved from the velocity constraints `A(q) u = 0`.
    fn dependent_speeds(&self) -> Vec<usize> {
        Vec::new()
    }
    /// Completes a state on the constraint manifold (dependent coordinates and speeds);
    /// returns the remaining holonomic residual.
    fn make_consistent(&self, q: &mut [f64], u: &mut [f64]) -> Result<f64, DynError> {
        let _ = (q, u);
        Ok(0.0)
    }
    /// The largest holonomic residual `|h(q)|` (0 without constraints).
    fn holonomic_residual(&self, q: &[f64]) -> Result<f64, DynError> {
        let _ = q;
        Ok(0.0)
    }
    /// `∂h/∂q` over every coordinate (one row per dependent coordinate).
    fn holonomic_gradient(&self, q: &[f64]) -> Result<DMatrix<f64>, DynError> {
        Ok(DMatrix::zeros(0, q.len()))
    }
    /// `A(q)`, one row per dependent speed.
    fn constraint_matrix(&self, q: &[f64]) -> Result<DMatrix<f64>, DynError> {
        Ok(DMatrix::zeros(0, q.len()))
    }
    /// `D_kl = Σ_j ∂A_kj/∂q_l · v_j`.
    fn constraint_matrix_derivative(&self, q: &[f64], v: &[f64]) -> Result<DMatrix<f64>, DynError> {
        let _ = v;
        Ok(DMatrix::zeros(0, q.len()))
    }
    /// `(∂b/∂q, ∂b/∂u)` of `A u̇ + b = 0`.
    fn constraint_bias_jacobian(
        &self,
        q: &[f64],
        u: &[f64],
    ) -> Result<(DMatrix<f64>, DMatrix<f64>), DynError> {
        let _ = u;
        Ok((DMatrix::zeros(0, q.len()), DMatrix::zeros(0, q.len())))
    }
}

/// Three Jacobians of a function of the state and the inputs, by `q`, `u` and `τ`: those of
/// the accelerations ([`System::forward_dynamics_derivatives`]) or of `Q − C − G`
/// ([`System::rhs_jacobian`]).
pub type ForwardDerivatives = (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>);

/// `M u̇ − (Q − C − G)` at zero inputs, from the rows: [`System::inverse_dynamics`] where a
/// model has no inverse dynamics of its own.
pub fn inverse_by_rows<S: System>(sys: &S, q: &[f64], u: &[f64], udot: &[f64]) -> Vec<f64> {
    let r = sys.rhs(q, u, &vec![0.0; sys.input_count()]);
    let m = sys.mass_matrix(q);
    if m.ncols() != udot.len() {
        return vec![f64::NAN; r.len()];
    }
    (m * nalgebra::DVector::from_column_slice(udot))
        .iter()
        .zip(&r)
        .map(|(ma, r)| ma - r)
        .collect()
}

/// A generated model as a [`System`]: `Compiled(unicycle_dynamics::unicycle::Model::new(p)?)`.
/// (The sizes `N`, `I` and `Q` (of `q`) are the model's own, inferred from its one
/// [`Dynamics`] impl.)
#[derive(Clone, Debug)]
pub struct Compiled<D, const N: usize, const I: usize, const Q: usize = N>(pub D);

/// `s` as an array (NaN where it is short: a wrong length is refused downstream, not a panic).
#[inline(always)]
fn arr<const K: usize>(s: &[f64]) -> [f64; K] {
    match <[f64; K]>::try_from(s) {
        Ok(a) => a,
        Err(_) => std::array::from_fn(|i| s.get(i).copied().unwrap_or(f64::NAN)),
    }
}

fn grid<const C: usize>(rows: &[[f64; C]]) -> DMatrix<f64> {
    DMatrix::from_fn(rows.len(), C, |r, c| rows[r][c])
}

impl<const N: usize, const I: usize, const Q: usize, D: Dynamics<N, I, Q>> Compiled<D, N, I, Q> {
    /// The generated model with its default parameters.
    pub fn with_defaults() -> Result<Self, DynError> {
        D::from_params(D::DEFAULTS).map(Compiled)
    }
}

impl<const N: usize, const I: usize, const Q: usize, D: Dynamics<N, I, Q>> System
    for Compiled<D, N, I, Q>
{
    fn name(&self) -> &str {
        D::NAME
    }
    fn coordinates(&self) -> Vec<&str> {
        D::COORDINATES.to_vec()
    }
    fn inputs(&self) -> Vec<&str> {
        D::INPUT_NAMES.to_vec()
    }
    fn dof(&self) -> usize {
        N
    }
    fn nq(&self) -> usize {
        Q
    }
    fn speeds(&self) -> Vec<String> {
        match D::SPEEDS.is_empty() {
            true => D::COORDINATES.iter().map(|c| format!("{c}_dot")).collect(),
            false => D::SPEEDS.iter().map(|s| s.to_string()).collect(),
        }
    }
    fn quaternions(&self) -> Vec<usize> {
        D::QUATERNIONS.to_vec()
    }
    fn integrate(&self, q: &[f64], u: &[f64], dt: f64) -> Vec<f64> {
        self.0.integrate(&arr(q), &arr(u), dt).to_vec()
    }
    fn difference(&self, q0: &[f64], q1: &[f64]) -> Vec<f64> {
        self.0.difference(&arr(q0), &arr(q1)).to_vec()
    }
    fn input_count(&self) -> usize {
        I
    }
    fn parameters(&self) -> Vec<&str> {
        D::PARAMETERS.to_vec()
    }
    fn param_values(&self) -> Vec<f64> {
        let mut v = vec![0.0; D::PARAMETERS.len()];
        self.0.write_params(&mut v);
        v
    }
    fn with_params(&self, values: &[f64]) -> Result<Self, Error> {
        D::from_params(values)
            .map(Compiled)
            .map_err(|e| Error::Input(format!("{}: {e}", D::NAME)))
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
    #[inline]
    fn forward_dynamics(&self, q: &[f64], u: &[f64], tau: &[f64]) -> Result<Vec<f64>, DynError> {
        self.0
            .forward_dynamics(&arr(q), &arr(u), &arr(tau))
            .map(|a| a.to_vec())
    }
    #[inline]
    fn forward_dynamics_into(
        &self,
        q: &[f64],
        u: &[f64],
        tau: &[f64],
        out: &mut [f64],
    ) -> Result<(), DynError> {
        let a = self.0.forward_dynamics(&arr(q), &arr(u), &arr(tau))?;
        for (o, v) in out.iter_mut().zip(a) {
            *o = v;
        }
        Ok(())
    }
    fn mass_matrix(&self, q: &[f64]) -> DMatrix<f64> {
        grid(&self.0.mass_matrix(&arr(q)))
    }
    fn energy(&self, q: &[f64], u: &[f64]) -> f64 {
        self.0.energy(&arr(q), &arr(u))
    }
    #[inline]
    fn contact_velocity(&self, q: &[f64], u: &[f64]) -> [f64; 2] {
        self.0.contact_velocity(&arr(q), &arr(u))
    }
    fn contact_force(&self, q: &[f64], u: &[f64], a: &[f64], tau: &[f64]) -> Option<[f64; 3]> {
        self.0.contact_force(&arr(q), &arr(u), &arr(a), &arr(tau))
    }
    fn rhs(&self, q: &[f64], u: &[f64], tau: &[f64]) -> Vec<f64> {
        let (q, u) = (arr::<Q>(q), arr::<N>(u));
        let (c, g) = (self.0.coriolis(&q, &u), self.0.gravity(&q));
        let f = self.0.generalized_forces(&q, &arr(tau));
        (0..N).map(|i| f[i] - c[i] - g[i]).collect()
    }
    fn rhs_jacobian(&self, q: &[f64], u: &[f64], tau: &[f64]) -> Option<ForwardDerivatives> {
        let (jq, ju, jt) = self.0.rhs_jacobian(&arr(q), &arr(u), &arr(tau))?;
        Some((grid(&jq), grid(&ju), grid(&jt)))
    }
    fn mass_matrix_derivative(&self, q: &[f64], a: &[f64]) -> Option<DMatrix<f64>> {
        Some(grid(&self.0.mass_matrix_derivative(&arr(q), &arr(a))?))
    }
    fn forward_dynamics_derivatives(
        &self,
        q: &[f64],
        u: &[f64],
        tau: &[f64],
    ) -> Result<ForwardDerivatives, DynError> {
        let (dq, du, dt) = self
            .0
            .forward_dynamics_derivatives(&arr(q), &arr(u), &arr(tau))?;
        Ok((grid(&dq), grid(&du), grid(&dt)))
    }
    fn inverse_dynamics_derivatives(
        &self,
        q: &[f64],
        u: &[f64],
        udot: &[f64],
    ) -> Option<(DMatrix<f64>, DMatrix<f64>)> {
        let (dq, du) = self
            .0
            .inverse_dynamics_derivatives(&arr(q), &arr(u), &arr(udot))?;
        Some((grid(&dq), grid(&du)))
    }
    fn dependent(&self) -> Vec<usize> {
        D::DEPENDENT.to_vec()
    }
    fn dependent_speeds(&self) -> Vec<usize> {
        D::DEPENDENT_SPEEDS.to_vec()
    }
    fn make_consistent(&self, q: &mut [f64], u: &mut [f64]) -> Result<f64, DynError> {
        if !self.is_constrained() {
            return Ok(0.0);
        }
        let (mut qa, mut ua) = (arr::<Q>(q), arr::<N>(u));
        let r = unicycle_dynamics::constrained::consistent(&self.0, &mut qa, &mut ua)?;
        for (o, v) in q.iter_mut().zip(qa) {
            *o = v;
        }
        for (o, v) in u.iter_mut().zip(ua) {
            *o = v;
        }
        Ok(r)
    }
    fn holonomic_residual(&self, q: &[f64]) -> Result<f64, DynError> {
        let mut h = [0.0; unicycle_dynamics::constrained::MAX];
        let k = D::DEPENDENT.len().min(h.len());
        self.0.holonomic(&arr(q), &mut h[..k])?;
        Ok(h[..k].iter().fold(0.0, |a, v| a.max(v.abs())))
    }
    fn holonomic_gradient(&self, q: &[f64]) -> Result<DMatrix<f64>, DynError> {
        let nh = D::DEPENDENT.len();
        let mut g = vec![0.0; nh * N];
        self.0.holonomic_gradient(&arr(q), &mut g)?;
        Ok(DMatrix::from_row_slice(nh, N, &g))
    }
    fn constraint_matrix(&self, q: &[f64]) -> Result<DMatrix<f64>, DynError> {
        let mut rows = vec![[0.0; N]; D::DEPENDENT_SPEEDS.len()];
        self.0.constraint_matrix(&arr(q), &mut rows)?;
        Ok(grid(&rows))
    }
    fn constraint_matrix_derivative(&self, q: &[f64], v: &[f64]) -> Result<DMatrix<f64>, DynError> {
        let mut rows = vec![[0.0; N]; D::DEPENDENT_SPEEDS.len()];
        self.0
            .constraint_matrix_derivative(&arr(q), &arr(v), &mut rows)?;
        Ok(grid(&rows))
    }
    fn constraint_bias_jacobian(
        &self,
        q: &[f64],
        u: &[f64],
    ) -> Result<(DMatrix<f64>, DMatrix<f64>), DynError> {
        let m = D::DEPENDENT_SPEEDS.len();
        let (mut dq, mut du) = (vec![[0.0; N]; m], vec![[0.0; N]; m]);
        self.0
            .constraint_bias_jacobian(&arr(q), &arr(u), &mut dq, &mut du)?;
        Ok((grid(&dq), grid(&du)))
    }
}
