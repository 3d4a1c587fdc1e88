//! Simulation, linearization and LQR balance on the generated dynamics (`unicycle-dynamics`).
//!
//! - [`system`]: one trait, [`System`], for generated models ([`Compiled`]) and models known
//!   only at run time, so that everything here is written once for any size.
//! - [`integrate`]: fixed-step RK4 and adaptive Dormand–Prince 5(4); the state carries the
//!   contact point `x, y`, integrated from the rolling constraints.
//! - [`simulate`](mod@simulate): the loop with its stop conditions (singular `M`, non-finite values, the
//!   wheel flat on the ground, lost contact or slip) and a [`Controller`] for the torques.
//! - [`linearize`]: `A, B` about an operating point from the generated exact Jacobians.
//! - [`lqr`]: the continuous algebraic Riccati equation and the balance controller.
//! - [`output`]: CSV and SVG plots.

pub mod error;
pub mod integrate;
pub mod linearize;
pub mod lqr;
pub mod manifold;
pub mod output;
pub mod simulate;
pub mod sweep;
pub mod system;

pub use error::Error;
pub use integrate::{Method, State};
pub use simulate::{simulate, Controller, Options, Sample, Summary, ZeroTorque};
pub use system::{Compiled, ForwardDerivatives, System};
