//! The `unicycle` command's library: model arguments, the interpreted path (a model file
//! derived in-process and evaluated by the code generator's tapes), simulation, linearization,
//! sweeps and reports. The command (`main.rs`) parses arguments and calls in here; the Python
//! package (`python/`) calls the same functions, so that both run one model the same way.

pub mod animate;
pub mod interpreted;
pub mod kinematics;
pub mod report;
pub mod run;
pub mod sweep;

use std::path::{Path, PathBuf};

/// The bundled models' folder: ./models when run from the project root, else beside the crate.
pub fn models_dir() -> PathBuf {
    let local = Path::new("models");
    if local.is_dir() {
        local.to_path_buf()
    } else {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../models")
    }
}
