//! `unicycle-codegen [DIR]`: derive the bundled models and write their generated code into
//! DIR (default `generated`): Rust in `DIR/src`, C in `DIR/c`, MATLAB/Octave in `DIR/matlab`,
//! each file atomically. Run from the project root. Prints operation counts on stderr.

use std::path::PathBuf;
use std::process::ExitCode;

use unicycle_codegen::Language;

fn main() -> ExitCode {
    let dir = PathBuf::from(
        std::env::args()
            .nth(1)
            .unwrap_or_else(|| "generated".into()),
    );
    for rel in unicycle_derive::model::BUNDLED {
        let name = rel.trim_start_matches("models/").trim_end_matches(".toml");
        let result = unicycle_derive::Model::load(rel.as_ref())
            .and_then(|m| unicycle_derive::derive(&m))
            .map_err(|e| e.to_string())
            .and_then(|d| {
                let ops = unicycle_codegen::generate(&d, rel)
                    .map_err(|e| e.to_string())?
                    .ops;
                let files =
                    unicycle_codegen::emit(&d, rel, &Language::ALL).map_err(|e| e.to_string())?;
                unicycle_codegen::write_all(&dir, &files).map_err(|e| e.to_string())?;
                Ok(ops)
            });
        match result {
            Ok(ops) => {
                for (f, ops) in &ops {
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
