//! Stage 4, the checks: what a model file declares and the expanded form's term-by-term
//! agreement (`declared`), the exact randomized identity test on graphs and on the constraint
//! manifold ([`identity`]), over deterministic samples (`sample`).

pub(crate) mod declared;
pub mod identity;
pub(crate) mod sample;
