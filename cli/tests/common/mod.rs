//! Helpers shared with the derive crate's integration tests (one file, included by path).

#[path = "../../../derive/tests/common/mod.rs"]
mod shared;
#[allow(unused_imports)]
pub use shared::*;
pub mod run;
