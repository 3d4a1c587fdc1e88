//! With feature `regenerate`: derive every model file of `../models` and print it into
//! `OUT_DIR` — Rust in `OUT_DIR/src/models` (the models and `registry.rs`, which the crate then
//! compiles), C in `OUT_DIR/c`, MATLAB/Octave in `OUT_DIR/matlab` (which `tests/fresh.rs`
//! compares with the committed copies). With `UNICYCLE_BLESS=1` the committed copies under
//! `generated/` are updated too. Without the feature nothing happens and no CAS is compiled.

fn main() {
    #[cfg(feature = "regenerate")]
    regenerate::run();
}

#[cfg(feature = "regenerate")]
mod regenerate {
    use std::path::PathBuf;

    pub fn run() {
        let root = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").expect("cargo sets it"));
        let out = PathBuf::from(std::env::var("OUT_DIR").expect("cargo sets it"));
        let bless = std::env::var_os("UNICYCLE_BLESS").is_some_and(|v| v == "1");
        let models = root.join("../models");
        println!("cargo:rerun-if-env-changed=UNICYCLE_BLESS");
        println!("cargo:rerun-if-changed={}", models.display());
        if let Ok(entries) = std::fs::read_dir(&models) {
            for e in entries.flatten() {
                println!("cargo:rerun-if-changed={}", e.path().display());
            }
        }
        let lang = unicycle_codegen::Language::ALL;
        let result = unicycle_codegen::emit_bundled(&models, &lang, |_, _| {}).and_then(|files| {
            for dir in std::iter::once(out.clone()).chain(bless.then(|| root.clone())) {
                unicycle_codegen::write_all(&dir, &files).map_err(|e| e.to_string())?;
            }
            Ok(())
        });
        if let Err(e) = result {
            // cargo shows this line as the build error.
            println!("cargo:warning={e}");
            std::process::exit(1);
        }
    }
}
