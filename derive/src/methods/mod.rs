//! Stage 3, the two methods: Lagrange ([`lagrange`](mod@lagrange)) and Newton–Euler
//! ([`newton_euler`](mod@newton_euler)) in expanded form, split into `M, C, G, Q`
//! ([`equations`]); both on the expression graph ([`structured`]); and the rolling wheels'
//! constraints ([`constrained`]).

pub mod constrained;
pub mod equations;
pub(crate) mod lagrange;
pub mod newton_euler;
pub mod structured;
