//! The functions of a constrained model (wheels that roll, loops that close), written once as
//! lists of steps that every printer spells: C (`c/constraints.rs`), MATLAB
//! (`matlab/constraints.rs`), Rust (`rust.rs`, over the runtime's
//! `unicycle_dynamics::constrained`) and the CLI's interpreted path (over the same runtime).
//! Tolerances and pivot bounds are the runtime's `unicycle_dynamics::tolerance`, everywhere.
//!
//! A new constrained function is one entry in [`steps`] (and its row in the table); a new kind
//! of constraint supplies the rows `h(q)`, `∂h/∂q_D`, `A(q)`, `b(q, u)`
//! (`unicycle_derive::constrained::ConstraintRows`) and touches neither.
//!
//! The equations: `M u̇ + C + G = Q + Aᵀ λ` with `A(q) u = 0`, `A u̇ + b = 0`, and
//! `h(q) = 0` fixing the dependent coordinates `q_D`; `A_D` is `A`'s columns of the dependent
//! speeds.

use crate::table::Kind;

/// One step of a constrained function: what it computes and what it refuses.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Step {
    /// Refuse a non-finite entry of the inputs (`NonFinite`). A function that completes `q`
    /// and `u` in place works on copies from here on, written back only on success.
    Finite,
    /// `M`, `r = Q − C − G`, `A` and `b` at the state, in one pass that shares subexpressions
    /// (the `ConstrainedTerms` row); `Degenerate` where the contact geometry is.
    Terms,
    /// Refuse a state off `h(q) = 0`, `A(q) u = 0` beyond the tolerances (`OffConstraints`):
    /// there the accelerations mean nothing.
    OnConstraints,
    /// `u̇` by eliminating the dependent speeds: `u̇_D = B u̇_I + c` with `B = −A_D⁻¹ A_I`,
    /// `c = −A_D⁻¹ b` (`Degenerate` where `A_D` is singular), then
    /// `(Tᵀ M T) u̇_I = Tᵀ (r − M c)` by Cholesky (`NotPositiveDefinite`), the columns of `T`
    /// being `e_i` on the independent speeds and `B` on the dependent ones. The multipliers
    /// drop out.
    Eliminate,
    /// The steps of [`SOLVE`], keeping `M`, `r` and `A` for the steps after it.
    Solve,
    /// `λ` of `(A Aᵀ) λ = A (M u̇ − r)` at the accelerations of [`Step::Solve`]
    /// (`Degenerate`): per wheel the ground's force on it. The last step of its function,
    /// whose value it is.
    Multipliers,
    /// The dependent coordinates by Newton on `h(q) = 0` from the values given, at most 50
    /// iterations (`Degenerate` where `∂h/∂q_D` is singular).
    Newton,
    /// The dependent speeds from `A(q) u = 0`, the others as given (`Degenerate` where `A_D`
    /// is singular); `NotConverged` unless Newton reached `max |h| ≤ CONVERGED` and every
    /// speed is finite. The last step of its function: it writes the completed state back.
    DependentSpeeds,
}

/// The constrained forward dynamics, which [`Step::Solve`] stands for.
pub const SOLVE: &[Step] = &[
    Step::Finite,
    Step::Terms,
    Step::OnConstraints,
    Step::Eliminate,
];

/// The steps of a constrained model's function of this kind; `None` for the kinds that are
/// not written as steps (straight-line rows, per-frame rows).
pub fn steps(kind: Kind) -> Option<&'static [Step]> {
    match kind {
        Kind::ForwardDynamics => Some(&[Step::Solve]),
        Kind::ConstraintForces => Some(&[Step::Solve, Step::Multipliers]),
        Kind::Consistent => Some(&[Step::Finite, Step::Newton, Step::DependentSpeeds]),
        _ => None,
    }
}
