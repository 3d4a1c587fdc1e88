//! The runtime's one error type.

use core::fmt;

/// Why a model could not be built or an evaluation could not be done.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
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
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::InvalidParameter { name, reason } => write!(f, "parameter {name}: {reason}"),
            Error::NonFinite { what, index } => write!(f, "{what}[{index}] is not finite"),
            Error::NotPositiveDefinite => f.write_str("mass matrix is not positive definite"),
            Error::Degenerate { what } => write!(f, "degenerate state: {what}"),
        }
    }
}

impl core::error::Error for Error {}
