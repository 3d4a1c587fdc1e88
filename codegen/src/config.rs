//! [`Config`]: code generation from a user's `build.rs`, in the manner of prost-build — derive
//! a model file and write its Rust module (and, if asked, C and MATLAB) where `include!` finds
//! it. The module uses the runtime through `::unicycle_dynamics` (its `Error`, `trig`,
//! `check_inputs` and the `Dynamics` trait), so the user's crate depends on that crate only at
//! run time; Symbolica runs in the build script alone.

use std::path::{Path, PathBuf};

use crate::{plan, rust, Error, Language};

/// Settings of one generation run. `Config::new().compile("models/robot.toml")` writes
/// `$OUT_DIR/robot.rs` for `include!(concat!(env!("OUT_DIR"), "/robot.rs"))`.
#[derive(Clone, Debug)]
pub struct Config {
    out_dir: Option<PathBuf>,
    runtime: String,
    languages: Vec<Language>,
}

impl Default for Config {
    fn default() -> Config {
        Config {
            out_dir: None,
            runtime: "::unicycle_dynamics".into(),
            languages: vec![Language::Rust],
        }
    }
}

impl Config {
    pub fn new() -> Config {
        Config::default()
    }

    /// Where to write (default: `$OUT_DIR`, as cargo sets it for build scripts).
    pub fn out_dir(&mut self, dir: impl Into<PathBuf>) -> &mut Config {
        self.out_dir = Some(dir.into());
        self
    }

    /// The path the generated Rust uses for the runtime crate (default `::unicycle_dynamics`;
    /// set it when the crate is renamed in Cargo.toml).
    pub fn runtime_path(&mut self, path: impl Into<String>) -> &mut Config {
        self.runtime = path.into();
        self
    }

    /// Also print C and/or MATLAB/Octave (into `c/` and `matlab/` under the output folder).
    pub fn languages(&mut self, languages: &[Language]) -> &mut Config {
        self.languages = languages.to_vec();
        self
    }

    /// Derives `model` and writes its files; returns the Rust module's path. Prints
    /// `cargo:rerun-if-changed` for the model file (and the URDF it imports). Errors name the model file's line and
    /// column for bad input; nothing is left half written.
    pub fn compile(&self, model: impl AsRef<Path>) -> Result<PathBuf, Error> {
        let path = model.as_ref();
        rerun_if_changed(path, "model path")?;
        let out = match &self.out_dir {
            Some(d) => d.clone(),
            None => PathBuf::from(std::env::var_os("OUT_DIR").ok_or_else(|| {
                Error("OUT_DIR is not set: call Config::out_dir outside a build script".into())
            })?),
        };
        let m = unicycle_derive::Model::load(path).map_err(|e| Error(e.to_string()))?;
        // The URDF a model file imports is an input of the build too.
        for import in &m.imports {
            rerun_if_changed(import, "URDF's path")?;
        }
        let d = unicycle_derive::derive_as(&m, None).map_err(|e| Error(e.to_string()))?;
        let source = path.display().to_string();
        let plan = plan::plan(&d)?;
        std::fs::create_dir_all(&out).map_err(|e| Error(format!("{}: {e}", out.display())))?;
        let module = rust::module(&plan, &source, Some(&self.runtime))?;
        let rs = out.join(&module.file_name);
        unicycle_derive::output::write_atomic(&rs, module.code.as_bytes())
            .map_err(|e| Error(e.to_string()))?;
        let others: Vec<Language> = self
            .languages
            .iter()
            .copied()
            .filter(|l| *l != Language::Rust)
            .collect();
        if !others.is_empty() {
            let files = crate::print(&plan, &source, &others)?;
            crate::write_all(&out, &files).map_err(|e| Error(e.to_string()))?;
        }
        Ok(rs)
    }
}

/// Prints `cargo:rerun-if-changed` for `path` (`what` names it in the error).
fn rerun_if_changed(path: &Path, what: &str) -> Result<(), Error> {
    let shown = path.display().to_string();
    // Cargo reads the build script's stdout line by line: a line break in the path would
    // start a directive of its own.
    if shown.contains(['\n', '\r']) {
        return Err(Error(format!(
            "{}: the {what} contains a line break, which cargo's build-script directives cannot name",
            unicycle_derive::escape::line(&shown)
        )));
    }
    println!("cargo:rerun-if-changed={shown}");
    Ok(())
}
