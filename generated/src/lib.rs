//! Dynamics of the thesis' unicycle models, `M(q) u̇ + C(q, u) + G(q) = Q(q, τ)`, as flattened,
//! allocation-free code generated from `models/` by `unicycle-codegen`.
//!
//! `#![no_std]`, no heap, no panics, no unsafe, no CAS, no dependencies (its sin and cos are
//! pure Rust, [`trig`]): import it on a microcontroller or in a simulator. Coordinates are in
//! the thesis' equation order (ψ, θ, φ, β, η).
//!
//! ```
//! use unicycle_dynamics::unicycle::{Model, Params};
//! let model = Model::new(Params::default()).unwrap();
//! let q = [0.0, 0.05, 0.0, 0.1, 0.0];
//! let u = [1.0, 0.0, 0.2, 0.0, 3.0];
//! let accel = model.forward_dynamics(&q, &u, &[0.0, 0.1]).unwrap();
//! assert!(accel.iter().all(|a| a.is_finite()));
//! ```
#![no_std]
#![forbid(unsafe_code)]

#[cfg(feature = "std")]
extern crate std;

pub mod constrained;
mod dynamics;
mod error;
#[cfg(feature = "nalgebra")]
pub mod na;
pub mod trig;

pub use dynamics::Dynamics;
pub use error::Error;

// The models, one module each, `MODELS` and `dispatch!`: generated from the files in models/.
#[cfg(not(feature = "regenerate"))]
include!("registry.rs");
#[cfg(feature = "regenerate")]
include!(concat!(env!("OUT_DIR"), "/src/registry.rs"));

/// The float types the generated models come in (f64, f32).
pub trait Real:
    Copy + PartialEq + core::ops::Add<Output = Self> + core::ops::Mul<Output = Self>
{
    const ZERO: Self;
    fn finite(self) -> bool;
}

impl Real for f64 {
    const ZERO: f64 = 0.0;
    #[inline(always)]
    fn finite(self) -> bool {
        self.is_finite()
    }
}

impl Real for f32 {
    const ZERO: f32 = 0.0;
    #[inline(always)]
    fn finite(self) -> bool {
        self.is_finite()
    }
}

/// `Err` naming the argument and index of the first non-finite value of `q`, `u`, `tau`:
/// the input check of every generated `forward_dynamics` (public, so that modules generated
/// into other crates by `unicycle_codegen::Config` use it too).
///
/// The hot path is one sum of `x * 0.0` (0 for finite x, NaN otherwise) and one predicted
/// branch; the search for the culprit runs only when something is not finite.
#[inline(always)]
pub fn check_inputs<T: Real, const N: usize, const M: usize>(
    q: &[T; N],
    u: &[T; N],
    tau: &[T; M],
) -> Result<(), Error> {
    let probe = q
        .iter()
        .chain(u)
        .chain(tau)
        .fold(T::ZERO, |acc, &x| acc + x * T::ZERO);
    if probe == T::ZERO {
        Ok(())
    } else {
        first_non_finite(q, u, tau)
    }
}

#[cold]
#[inline(never)]
fn first_non_finite<T: Real, const N: usize, const M: usize>(
    q: &[T; N],
    u: &[T; N],
    tau: &[T; M],
) -> Result<(), Error> {
    for (what, v) in [("q", &q[..]), ("u", &u[..]), ("tau", &tau[..])] {
        if let Some(index) = v.iter().position(|x| !x.finite()) {
            return Err(Error::NonFinite { what, index });
        }
    }
    Ok(())
}
