//! Helpers shared by the derive crate's integration tests.
#![allow(dead_code)]

use std::path::PathBuf;

use unicycle_derive::Model;

pub const MODELS: [&str; 3] = ["wheel", "wheel_frame", "unicycle"];

pub fn model_path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../models")
        .join(format!("{name}.toml"))
}

pub fn load(name: &str) -> Model {
    Model::load(&model_path(name)).unwrap_or_else(|e| panic!("{e}"))
}
