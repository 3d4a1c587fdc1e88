//! The tolerances of the constrained solver, in one place: the runtime's `constrained` module
//! and `Real` read them here, and the code generator (`unicycle-codegen`, which includes this
//! file by path: it cannot depend on the runtime, whose `build.rs` depends on it) prints the
//! same values into the generated C and MATLAB.

/// The largest `|h(q)|` a constrained model's `forward_dynamics` accepts (in the model's
/// length unit): a wheel that far above (or into) the ground is off the model.
pub const HOLONOMIC: f64 = 1e-3;
/// Per velocity-constraint row, `A(q) u` at most `VELOCITY_ABS + VELOCITY · Σ_j |A_rj u_j|`
/// (a contact point sliding that fast is off the rolling model): loose enough for the stages
/// of RK4 at ordinary steps, tight enough to catch dependent speeds left unsolved.
pub const VELOCITY: f64 = 1e-2;
pub const VELOCITY_ABS: f64 = 1e-3;
/// The holonomic residual that completing a state (`consistent`) must reach, in double
/// precision.
pub const CONVERGED: f64 = 1e-10;
/// The same in single precision (about a hundred ulps of a unit length).
pub const CONVERGED_F32: f64 = 1e-5;
/// Newton on `h(q) = 0` stops below `NEWTON_STOP`, or below `NEWTON_LATE` after 30
/// iterations, in double and in single precision.
pub const NEWTON_STOP: f64 = 1e-14;
pub const NEWTON_LATE: f64 = 1e-12;
pub const NEWTON_STOP_F32: f64 = 1e-7;
pub const NEWTON_LATE_F32: f64 = 1e-6;
/// Below this a pivot of the constraint solves counts as zero (double, single precision).
pub const PIVOT: f64 = 1e-300;
pub const PIVOT_F32: f64 = 1e-30;
/// How far from 1 the norm of a free joint's quaternion may be (`Error::NotUnit` beyond).
pub const UNIT_QUATERNION: f64 = 1e-6;
