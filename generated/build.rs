//! With feature `regenerate`: derive every bundled model of `../models` and print it into
//! `OUT_DIR` — Rust in `OUT_DIR/src` (which the crate then compiles), C in `OUT_DIR/c`,
//! MATLAB/Octave in `OUT_DIR/matlab` (which `tests/fresh.rs` compares with the committed
//! copies). With `UNICYCLE_BLESS=1` the committed copies under `generated/` are updated too.
//! Without the feature nothing happens and no CAS is compiled.

fn main() {
    #[cfg(feature = "regenerate")]
    regenerate::run();
}

#[cfg(feature = "regenerate")]
mod regenerate {
    use std::path::{Path, PathBuf};

    pub fn run() {
        let root = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").expect("cargo sets it"));
        let out = PathBuf::from(std::env::var("OUT_DIR").expect("cargo sets it"));
        let bless = std::env::var_os("UNICYCLE_BLESS").is_some_and(|v| v == "1");
        println!("cargo:rerun-if-env-changed=UNICYCLE_BLESS");
        println!("cargo:rerun-if-changed=../models");
        for rel in unicycle_derive::model::BUNDLED {
            let path = root.join("..").join(rel);
            println!("cargo:rerun-if-changed={}", path.display());
            if let Err(e) = one(&path, rel, &out, bless.then(|| root.clone())) {
                // cargo shows this line as the build error.
                println!("cargo:warning={e}");
                std::process::exit(1);
            }
        }
    }

    fn one(path: &Path, rel: &str, out: &Path, bless: Option<PathBuf>) -> Result<(), String> {
        let model = unicycle_derive::Model::load(path).map_err(|e| e.to_string())?;
        let d = unicycle_derive::derive(&model).map_err(|e| e.to_string())?;
        let files = unicycle_codegen::emit(&d, rel, &unicycle_codegen::Language::ALL)
            .map_err(|e| e.to_string())?;
        for dir in std::iter::once(out.to_path_buf()).chain(bless) {
            unicycle_codegen::write_all(&dir, &files).map_err(|e| e.to_string())?;
        }
        Ok(())
    }
}
