//! `unicycle-codegen [DIR]`: derive the bundled models and write their runtime modules into
//! DIR (default `generated/src`), atomically. Run from the project root. Prints operation
//! counts on stderr.

use std::path::PathBuf;
use std::process::ExitCode;

fn main() -> ExitCode {
    let dir = PathBuf::from(
        std::env::args()
            .nth(1)
            .unwrap_or_else(|| "generated/src".into()),
    );
    for name in ["wheel", "wheel_frame", "unicycle"] {
        let rel = format!("models/{name}.toml");
        let result = unicycle_derive::Model::load(rel.as_ref())
            .and_then(|m| unicycle_derive::derive(&m))
            .map_err(|e| e.to_string())
            .and_then(|d| unicycle_codegen::generate(&d, &rel).map_err(|e| e.to_string()))
            .and_then(|m| {
                unicycle_derive::output::write_atomic(&dir.join(&m.file_name), m.code.as_bytes())
                    .map_err(|e| e.to_string())?;
                Ok(m)
            });
        match result {
            Ok(m) => {
                for (f, ops) in &m.ops {
                    eprintln!("{name}::{f}: {ops}");
                }
            }
            Err(e) => {
                eprintln!("error: {e}");
                return ExitCode::FAILURE;
            }
        }
    }
    ExitCode::SUCCESS
}
