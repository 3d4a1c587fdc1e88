//! Why a simulation or a design stopped: always a value, never NaN or a panic.

use std::fmt;

#[derive(Debug, Clone, PartialEq)]
pub enum Error {
    /// The dynamics refused the state (non-finite values, `M` not positive definite).
    Dynamics { t: f64, message: String },
    /// The wheel lies flat: `|θ| ≥ π/2`.
    Fell {
        t: f64,
        /// The tilt coordinate's name and value.
        name: String,
        theta: f64,
    },
    /// The normal force is not positive: the wheel would leave the ground.
    LostContact { t: f64, normal: f64 },
    /// The contact force leaves the friction cone `|F_t| ≤ μ N`: the wheel would slip.
    Slipping { t: f64, ratio: f64, mu: f64 },
    /// The adaptive integrator could not meet the tolerance with a step above the minimum.
    StepTooSmall { t: f64, h: f64 },
    /// A bad name or value in the user's request (parameter, coordinate, option).
    Input(String),
    /// The LQR design has no stabilising solution, or the linearization is unusable.
    Design(String),
    /// Writing an output file failed.
    Io { path: String, message: String },
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::Dynamics { t, message } => write!(f, "stopped at t = {t:.6} s: {message}"),
            Error::Fell { t, name, theta } => write!(
                f,
                "stopped at t = {t:.6} s: the wheel fell flat ({name} = {:.3} rad, |{name}| >= pi/2)",
                theta
            ),
            Error::LostContact { t, normal } => write!(
                f,
                "stopped at t = {t:.6} s: normal force N = {normal:.6} N <= 0, the wheel leaves the ground (the rolling model no longer holds)"
            ),
            Error::Slipping { t, ratio, mu } => write!(
                f,
                "stopped at t = {t:.6} s: |F_t| / N = {ratio:.4} exceeds the friction coefficient mu = {mu} (the wheel would slip; the rolling model no longer holds)"
            ),
            Error::StepTooSmall { t, h } => write!(
                f,
                "stopped at t = {t:.6} s: step size {h:e} s below the minimum; the motion is too stiff for the tolerance"
            ),
            Error::Input(m) => write!(f, "{m}"),
            Error::Design(m) => write!(f, "LQR design failed: {m}"),
            Error::Io { path, message } => write!(f, "{path}: {message}"),
        }
    }
}

impl std::error::Error for Error {}
