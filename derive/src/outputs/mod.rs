//! Stage 5, what a derivation hands on: the one IR for code generation ([`lowered`]), the
//! equations documents ([`docs`], [`latex`]) and whole-or-nothing files ([`output`]).

pub mod docs;
pub mod latex;
pub mod lowered;
pub mod output;
