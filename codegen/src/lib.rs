//! Rust code generation for the runtime crate `unicycle-dynamics`.
//!
//! A derivation of either form, lowered to one IR ([`unicycle_derive::Lowered`]: an expression
//! graph with named roots), becomes one model module: `Params`, a `Model`
//! whose `new` hoists every parameter-only coefficient, and flattened, allocation-free
//! functions for `M`, `C`, `G`, `Q`, the energy and the contact velocity. Built with `quote`,
//! checked by `syn`, formatted by `prettyplease`: the output is byte-identical on every run.
// Matrix code indexes rows and columns together, as the formulas do.
#![allow(clippy::needless_range_loop)]

mod c;
pub use c::Options as COptions;
mod config;
pub mod constants;
pub mod constrained;
pub mod dag;
mod derivatives;
pub mod dynamics_trait;
mod from_graph;
mod ldlt;
mod matlab;
pub mod plan;
pub mod registry;
mod rust;
pub mod table;
pub mod tape;
mod text;

use std::fmt;

pub use config::Config;
pub use dag::Ops;

/// A code generation failure.
#[derive(Debug)]
pub enum Error {
    /// The model file, its derivation, or an output file: the derive crate's error, which
    /// names the file (and the line and column where the model file is wrong).
    Model(unicycle_derive::Error),
    /// The derived model cannot be printed as asked (a name that is no identifier in a target
    /// language, parameters that collide in snake case, an unknown `--only` function, ...).
    Generate(String),
}

impl From<unicycle_derive::Error> for Error {
    fn from(e: unicycle_derive::Error) -> Error {
        Error::Model(e)
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::Model(e) => write!(f, "{e}"),
            Error::Generate(m) => write!(f, "code generation failed: {m}"),
        }
    }
}

impl std::error::Error for Error {}

/// One generated model module.
pub struct Module {
    /// The module's file name, e.g. `unicycle.rs`.
    pub file_name: String,
    /// The formatted source.
    pub code: String,
    /// Operation counts per generated function.
    pub ops: Vec<(&'static str, Ops)>,
}

/// Generates the module for a derivation; `source` names the model file in the header.
pub fn generate<D: unicycle_derive::Lower + ?Sized>(d: &D, source: &str) -> Result<Module, Error> {
    rust::module(&plan::plan(d)?, source, None)
}

/// The languages printed from one plan.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Language {
    /// `<model>.rs` for the runtime crate.
    Rust,
    /// `<model>.h`, `<model>.c` and the single-precision `<model>_f32.h`, `<model>_f32.c`.
    C,
    /// A folder `<model>/` of MATLAB/Octave function files and an example script.
    Matlab,
}

impl Language {
    /// Every language, in the order `--emit` lists them.
    pub const ALL: [Language; 3] = [Language::Rust, Language::C, Language::Matlab];

    /// The language for a name on the command line (`rust`, `c`, `matlab`).
    pub fn parse(s: &str) -> Option<Language> {
        match s.trim().to_ascii_lowercase().as_str() {
            "rust" | "rs" => Some(Language::Rust),
            "c" => Some(Language::C),
            "matlab" | "octave" | "m" => Some(Language::Matlab),
            _ => None,
        }
    }

    /// The language's name on the command line and its folder under `--out`.
    pub fn name(self) -> &'static str {
        match self {
            Language::Rust => "rust",
            Language::C => "c",
            Language::Matlab => "matlab",
        }
    }

    /// The folder under `generated/` this language's files go to.
    pub fn dir(self) -> &'static str {
        match self {
            Language::Rust => "src/models",
            Language::C => "c",
            Language::Matlab => "matlab",
        }
    }
}

/// One generated file: its path relative to the language's folder, and its contents.
pub struct File {
    pub language: Language,
    pub path: String,
    pub code: String,
}

/// Prints a derivation in the given languages, all from one plan (same CSE, hoisting and
/// operation counts).
pub fn emit<D: unicycle_derive::Lower + ?Sized>(
    d: &D,
    source: &str,
    languages: &[Language],
) -> Result<Vec<File>, Error> {
    print(&plan::plan(d)?, source, languages)
}

/// [`emit`] of some generated functions only (see [`plan::plan_only`]): a large model's
/// forward dynamics without the Jacobians' code, say. The Rust module then has them as methods
/// of its `Model`, without the runtime's `Dynamics` trait (which needs them all).
pub fn emit_only<D: unicycle_derive::Lower + ?Sized>(
    d: &D,
    source: &str,
    languages: &[Language],
    only: &[String],
) -> Result<Vec<File>, Error> {
    print(&plan::plan_only(d, Some(only))?, source, languages)
}

/// Prints a plan in the given languages.
pub fn print(
    plan: &plan::Plan<'_>,
    source: &str,
    languages: &[Language],
) -> Result<Vec<File>, Error> {
    print_with(plan, source, languages, &COptions::default())
}

/// [`print`] with the C printed as `c` says.
pub fn print_with(
    plan: &plan::Plan<'_>,
    source: &str,
    languages: &[Language],
    c: &COptions,
) -> Result<Vec<File>, Error> {
    let mut out = Vec::new();
    for &language in languages {
        let files = match language {
            Language::Rust => {
                let m = rust::module(plan, source, None)?;
                vec![(m.file_name, m.code)]
            }
            Language::C => c::files(plan, source, c)?,
            Language::Matlab => matlab::files(plan, source)?,
        };
        out.extend(files.into_iter().map(|(path, code)| File {
            language,
            path,
            code,
        }));
    }
    Ok(out)
}

/// Derives every model file of `models` (in the registry's order) and prints each in `languages`,
/// plus the runtime's `registry.rs` when Rust is among them: the one code path of the
/// `unicycle-codegen` binary and of the runtime's build.rs. `on_model` sees each derivation's
/// operation counts.
pub fn emit_bundled(
    models: &std::path::Path,
    languages: &[Language],
    mut on_model: impl FnMut(&str, &[(&'static str, Ops)]),
) -> Result<Vec<File>, String> {
    let found = unicycle_derive::loader::bundled(models).map_err(|e| e.to_string())?;
    let mut out = Vec::new();
    for model in &found {
        let file = model
            .file
            .file_name()
            .map_or_else(String::new, |f| f.to_string_lossy().into_owned());
        let source = format!("models/{file}");
        let d = unicycle_derive::derive_as(model, None).map_err(|e| e.to_string())?;
        let plan = plan::plan(&d).map_err(|e| e.to_string())?;
        on_model(&model.name, &plan.ops);
        out.extend(print(&plan, &source, languages).map_err(|e| e.to_string())?);
    }
    if languages.contains(&Language::Rust) {
        out.push(File {
            language: Language::Rust,
            path: "registry.rs".into(),
            code: registry::source(&found.iter().collect::<Vec<_>>()),
        });
        out.push(File {
            language: Language::Rust,
            path: "dynamics.rs".into(),
            code: dynamics_trait::source().map_err(|e| e.to_string())?,
        });
    }
    Ok(out)
}

/// Writes each file to `root/<language dir>/<path>`, creating folders, each file atomically
/// (whole or not at all).
pub fn write_all(root: &std::path::Path, files: &[File]) -> Result<(), unicycle_derive::Error> {
    for f in files {
        let path = root.join(f.language.dir()).join(&f.path);
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir).map_err(|e| unicycle_derive::Error::io(dir, e))?;
        }
        unicycle_derive::output::write_atomic(&path, f.code.as_bytes())?;
    }
    Ok(())
}
