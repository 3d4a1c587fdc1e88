//! The generated models behind one trait: [`System`] is the runtime's
//! [`Dynamics`](unicycle_dynamics::Dynamics), generic over the number of coordinates `N` and
//! inputs `I`, so that integrators, linearization and LQR are written once for any model.

pub use unicycle_dynamics::Dynamics as System;

use crate::Error;

/// Index of a name in a list, for the coordinates and reactions.
pub fn index_of(names: &[&str], name: &str) -> Option<usize> {
    names.iter().position(|n| *n == name)
}

/// The model with parameter values in [`System::PARAMETERS`] order; an invalid value is an
/// input error naming the model.
pub fn with_params<const N: usize, const I: usize, S: System<N, I>>(
    values: &[f64],
) -> Result<S, Error> {
    S::from_params(values).map_err(|e| Error::Input(format!("{}: {e}", S::NAME)))
}
