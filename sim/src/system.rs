//! [`System`]: the generated models behind one trait, generic over the number of coordinates
//! `N` and inputs `I`, so that integrators, linearization and LQR are written once.

use unicycle_dynamics::{unicycle, wheel, wheel_frame};

use crate::Error;

/// What the simulation needs of a generated model.
pub trait System<const N: usize, const I: usize>: Sized {
    /// The model's name (`wheel`, `wheel_frame`, `unicycle`).
    const NAME: &'static str;
    const COORDINATES: [&'static str; N];
    const INPUTS: [&'static str; I];
    /// Parameter names: the model file's thesis symbols (`R`, `Iw1`, ...).
    fn param_names() -> &'static [&'static str];
    fn default_params() -> Vec<f64>;
    /// Builds the model; the values follow [`System::param_names`].
    fn with_params(values: &[f64]) -> Result<Self, Error>;
    fn forward_dynamics(
        &self,
        q: &[f64; N],
        u: &[f64; N],
        tau: &[f64; I],
    ) -> Result<[f64; N], unicycle_dynamics::Error>;
    fn mass_matrix(&self, q: &[f64; N]) -> [[f64; N]; N];
    fn energy(&self, q: &[f64; N], u: &[f64; N]) -> f64;
    fn contact_velocity(&self, q: &[f64; N], u: &[f64; N]) -> [f64; 2];
    /// The contact force `(F_X, F_Y, N)` at the accelerations `a`.
    fn contact_force(&self, q: &[f64; N], u: &[f64; N], a: &[f64; N]) -> [f64; 3];
    #[allow(clippy::type_complexity)]
    fn rhs_jacobian(
        &self,
        q: &[f64; N],
        u: &[f64; N],
        tau: &[f64; I],
    ) -> ([[f64; N]; N], [[f64; N]; N], [[f64; I]; N]);
    fn mass_matrix_derivative(&self, q: &[f64; N], a: &[f64; N]) -> [[f64; N]; N];
}

/// Index of a name in a list, for the coordinates and reactions.
pub fn index_of(names: &[&str], name: &str) -> Option<usize> {
    names.iter().position(|n| *n == name)
}

macro_rules! system {
    ($m:ident, $n:literal, $i:literal) => {
        impl System<$n, $i> for $m::Model {
            const NAME: &'static str = stringify!($m);
            const COORDINATES: [&'static str; $n] = $m::COORDINATES;
            const INPUTS: [&'static str; $i] = $m::INPUT_NAMES;
            fn param_names() -> &'static [&'static str] {
                &$m::Params::NAMES
            }
            fn default_params() -> Vec<f64> {
                $m::Params::default().to_array().to_vec()
            }
            fn with_params(values: &[f64]) -> Result<Self, Error> {
                let arr = values.try_into().map_err(|_| {
                    Error::Input(format!(
                        "{} takes {} parameters, got {}",
                        stringify!($m),
                        $m::Params::NAMES.len(),
                        values.len()
                    ))
                })?;
                $m::Model::new($m::Params::from_array(arr))
                    .map_err(|e| Error::Input(format!("{}: {e}", stringify!($m))))
            }
            fn forward_dynamics(
                &self,
                q: &[f64; $n],
                u: &[f64; $n],
                tau: &[f64; $i],
            ) -> Result<[f64; $n], unicycle_dynamics::Error> {
                $m::Model::forward_dynamics(self, q, u, tau)
            }
            fn mass_matrix(&self, q: &[f64; $n]) -> [[f64; $n]; $n] {
                $m::Model::mass_matrix(self, q)
            }
            fn energy(&self, q: &[f64; $n], u: &[f64; $n]) -> f64 {
                $m::Model::energy(self, q, u)
            }
            fn contact_velocity(&self, q: &[f64; $n], u: &[f64; $n]) -> [f64; 2] {
                $m::Model::contact_velocity(self, q, u)
            }
            fn contact_force(&self, q: &[f64; $n], u: &[f64; $n], a: &[f64; $n]) -> [f64; 3] {
                let r = $m::Model::reactions(self, q, u, a);
                let at = |name: &str| index_of(&$m::REACTIONS, name).map_or(f64::NAN, |k| r[k]);
                [at("F_X"), at("F_Y"), at("N")]
            }
            fn rhs_jacobian(
                &self,
                q: &[f64; $n],
                u: &[f64; $n],
                tau: &[f64; $i],
            ) -> ([[f64; $n]; $n], [[f64; $n]; $n], [[f64; $i]; $n]) {
                $m::Model::rhs_jacobian(self, q, u, tau)
            }
            fn mass_matrix_derivative(&self, q: &[f64; $n], a: &[f64; $n]) -> [[f64; $n]; $n] {
                $m::Model::mass_matrix_derivative(self, q, a)
            }
        }
    };
}

system!(wheel, 3, 1);
system!(wheel_frame, 4, 1);
system!(unicycle, 5, 2);
