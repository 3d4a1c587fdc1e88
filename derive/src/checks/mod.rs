//! Stage 4, the checks that the methods agree: the exact randomized identity test on graphs
//! and on the constraint manifold ([`identity`]), over deterministic samples (`sample`).

pub mod identity;
pub(crate) mod sample;
