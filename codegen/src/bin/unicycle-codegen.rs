//! `unicycle-codegen [DIR]`: derive every model file in `models/` and write the generated code
//! into DIR (default `generated`): Rust in `DIR/src` (with `registry.rs`), C in `DIR/c`,
//! MATLAB/Octave in `DIR/matlab`, each file atomically. Run from the project root. Prints
//! operation counts on stderr.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use unicycle_codegen::Language;

fn main() -> ExitCode {
    let dir = PathBuf::from(
        std::env::args()
            .nth(1)
            .unwrap_or_else(|| "generated".into()),
    );
    let result =
        unicycle_codegen::emit_bundled(Path::new("models"), &Language::ALL, |name, ops| {
            for (f, o) in ops {
                eprintln!("{name}::{f}: {o}");
            }
        })
        .and_then(|files| unicycle_codegen::write_all(&dir, &files).map_err(|e| e.to_string()));
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
