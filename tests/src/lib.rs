//! Shared helpers for the cross-crate tests in `tests/tests/`.

pub mod foreign;

use std::path::PathBuf;

use unicycle_derive::{derive, derive_as, Derivation, Derived, Model};

/// The workspace root.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// Loads and derives a bundled model.
pub fn derived(name: &str) -> Derivation {
    let path = root().join("models").join(format!("{name}.toml"));
    let model = Model::load(&path).unwrap_or_else(|e| panic!("{e}"));
    derive(&model).unwrap_or_else(|e| panic!("{e}"))
}

/// Loads and derives a bundled model in the form its size calls for (structured for the
/// bicycle).
pub fn derived_any(name: &str) -> Derived {
    let path = root().join("models").join(format!("{name}.toml"));
    let model = Model::load(&path).unwrap_or_else(|e| panic!("{e}"));
    derive_as(&model, None).unwrap_or_else(|e| panic!("{e}"))
}
