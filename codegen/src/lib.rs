//! Rust code generation for the runtime crate `unicycle-dynamics`.
//!
//! A [`Derivation`] (backend-neutral polynomials) becomes one model module: `Params`, a `Model`
//! whose `new` hoists every parameter-only coefficient, and flattened, allocation-free
//! functions for `M`, `C`, `G`, `Q`, the energy and the contact velocity. Built with `quote`,
//! checked by `syn`, formatted by `prettyplease`: the output is byte-identical on every run.
// Matrix code indexes rows and columns together, as the formulas do.
#![allow(clippy::needless_range_loop)]

pub mod dag;
pub mod horner;
mod ldlt;
mod plan;
mod rust;

use std::fmt;

use unicycle_derive::Derivation;

pub use dag::Ops;

/// A code generation failure.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Error(pub String);

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "code generation failed: {}", self.0)
    }
}

impl std::error::Error for Error {}

/// One generated model module.
pub struct Module {
    /// The module's file name, e.g. `unicycle.rs`.
    pub file_name: String,
    /// The formatted source.
    pub code: String,
    /// Operation counts per generated function.
    pub ops: Vec<(&'static str, Ops)>,
}

/// Generates the module for a derivation; `source` names the model file in the header.
pub fn generate(d: &Derivation, source: &str) -> Result<Module, Error> {
    rust::module(&plan::plan(d)?, source)
}
