//! The runtime's one error type.

use core::fmt;

/// Why a model could not be built or an evaluation could not be done.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Error {
    /// A parameter of `Params` is invalid (thesis symbol, and why).
    InvalidParameter {
        name: &'static str,
        reason: &'static str,
    },
    /// An input (`q`, `u` or `tau`) holds NaN or an infinity at `index`.
    NonFinite { what: &'static str, index: usize },
    /// The mass matrix is not (numerically) positive definite.
    NotPositiveDefinite,
    /// The state is outside where the contact geometry or the constraints are defined (a
    /// wheel lying flat, a vanishing denominator, a negative radicand), with what failed.
    Degenerate { what: &'static str },
    /// A constrained model's state is off its constraints beyond the documented tolerances
    /// ([`crate::constrained::HOLONOMIC_TOLERANCE`], [`crate::constrained::VELOCITY_TOLERANCE`]):
    /// `holonomic` is `max |h(q)|`, `velocity` is `max |A(q) u|` (a wheel's contact point
    /// sliding). Complete the state with [`crate::constrained::consistent`].
    OffConstraints { holonomic: f64, velocity: f64 },
    /// [`crate::constrained::consistent`] found no state on the constraints near the one
    /// given (Newton did not converge): the residuals it reached.
    NotConverged { holonomic: f64, velocity: f64 },
    /// A frame index past the model's output frames (`FRAME_NAMES`): `index` of `frames`.
    FrameIndex { index: usize, frames: usize },
    /// A free joint's quaternion (`q[index..index + 4]`) whose norm is off 1 by more than
    /// [`crate::tolerance::UNIT_QUATERNION`] (`norm`).
    NotUnit { index: usize, norm: f64 },
    /// The model has no such function (`function`): a model with wheels has no
    /// `forward_dynamics_derivatives`, its accelerations solving the constraints.
    Unavailable { function: &'static str },
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::InvalidParameter { name, reason } => write!(f, "parameter {name}: {reason}"),
            Error::NonFinite { what, index } => write!(f, "{what}[{index}] is not finite"),
            Error::NotPositiveDefinite => f.write_str("mass matrix is not positive definite"),
            Error::Degenerate { what } => write!(f, "degenerate state: {what}"),
            Error::OffConstraints { holonomic, velocity } => write!(
                f,
                "the state is off the constraints: max |h(q)| = {holonomic:e}, max |A(q) u| = {velocity:e} (complete it with constrained::consistent)"
            ),
            Error::NotConverged { holonomic, velocity } => write!(
                f,
                "no consistent state found near the one given: max |h(q)| = {holonomic:e}, max |A(q) u| = {velocity:e} after Newton's iterations"
            ),
            Error::FrameIndex { index, frames } => write!(
                f,
                "frame index {index} is out of range: the model has {frames} output frames (FRAME_NAMES)"
            ),
            Error::NotUnit { index, norm } => write!(
                f,
                "the quaternion q[{index}..{}] has norm {norm}, not 1 (normalize it, or integrate with the model's integrate)",
                index + 4
            ),
            Error::Unavailable { function } => {
                write!(f, "this model has no {function} (a model with wheels)")
            }
        }
    }
}

impl core::error::Error for Error {}
