//! The two representations a derivation computes in: Symbolica expressions on one worker
//! thread at a time (`cas`, `symbolic`), turned into backend-neutral exact polynomials
//! ([`ir`]), and the hash-consed expression graph of large models ([`graph`]).

pub(crate) mod cas;
pub mod dual;
pub mod graph;
pub mod ir;
pub(crate) mod symbolic;
