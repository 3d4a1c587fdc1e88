//! `unicycle`: derive models (model files, URDF robots, the bundled ones) and write their
//! equations and code; simulate, linearize and sweep them.

use unicycle_cli::{kinematics, models_dir, run, sweep};

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use unicycle_codegen::Language;
use unicycle_derive::{derive_as, output, Error, Form, Model};

/// A large model's derivation allocates and frees millions of small nodes, strings and tables;
/// with mimalloc it runs 10–20 % faster than with glibc's allocator (TIAGo with its hand, a
/// 32-link chain), for some 80 MB more peak memory.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

#[derive(Parser)]
#[command(
    name = "unicycle",
    version,
    about = "Equations of motion of robots and vehicles (model files, URDF), derived by Lagrange and Newton-Euler, checked equal, generated as Rust, C and MATLAB",
    after_help = "Examples:\n  unicycle derive --out out\n  unicycle derive robot.urdf --emit c,rust,matlab --out out\n  unicycle simulate unicycle --init theta=0.1 --t-end 5 --dt 0.005 --out out/run.csv"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Derive models (all bundled ones when none is given) and write their equations to DIR.
    #[command(
        after_help = "Examples:\n  unicycle derive --out out\n  unicycle derive models/unicycle.toml --emit c,matlab --out out\n  unicycle derive robot.urdf --emit c --only forward_dynamics,inverse_dynamics --out out\n  unicycle derive robot.urdf --emit c --frames tool0,wrist_3_link --out out\n  unicycle derive solo12.urdf --base free --emit c --out out"
    )]
    Derive {
        /// Model files (TOML) or URDF robots; default: every model in models/ (the thesis'
        /// wheel, wheel_frame and unicycle, the Whipple bicycle)
        models: Vec<PathBuf>,
        /// Directory for the canonical equations `<model>.<method>.txt`, created if missing.
        #[arg(long, value_name = "DIR", required_unless_present = "docs")]
        out: Option<PathBuf>,
        /// Directory for the equations documents `<model>.md` (LaTeX; docs/equations).
        #[arg(long, value_name = "DIR")]
        docs: Option<PathBuf>,
        /// Also print the dynamics as code into `DIR/<language>/`: rust, c (double and f32),
        /// matlab (MATLAB/Octave functions), comma separated.
        #[arg(long, value_name = "LANGS", value_delimiter = ',', requires = "out")]
        emit: Vec<String>,
        /// Only these generated functions (comma separated, e.g.
        /// `forward_dynamics,inverse_dynamics`) and what they are built from; a large model's
        /// code then compiles in a fraction of the time. Rust: as methods of its `Model`,
        /// without the `Dynamics` trait (which needs them all).
        #[arg(
            long,
            value_name = "FUNCTIONS",
            value_delimiter = ',',
            requires = "emit"
        )]
        only: Vec<String>,
        /// C: cut function bodies of more statements than this into part functions of at most
        /// 16,000 each (gcc's register allocation grows faster than the function it
        /// allocates: fewer statements compile faster, and may run slower).
        #[arg(long, value_name = "STATEMENTS", default_value_t = unicycle_codegen::COptions::default().split_above, requires = "emit")]
        c_split: usize,
        /// The frames whose placement, Jacobian and acceleration the task-space functions give
        /// (comma separated: links of a URDF, frames or bodies of a model file), in this
        /// order; default: the model file's `frames_out`, else every leaf link of a URDF and
        /// every body of a model file.
        #[arg(long, value_name = "FRAMES", value_delimiter = ',')]
        frames: Vec<String>,
        /// Where a URDF robot's root link is: `fixed` to the ground (an arm), or `free`: a
        /// floating base (legged robots, humanoids, drones) placed by a free joint, its
        /// configuration `[x, y, z, qx, qy, qz, qw, joints...]` and velocity `[v, w (the
        /// base's own axes), joint rates...]` in Pinocchio's free-flyer layout.
        #[arg(long, value_enum, default_value = "fixed")]
        base: BaseArg,
        /// The derivation: `expanded` (canonical polynomials, compared term by term) or
        /// `structured` (shared subexpressions, compared by an exact randomized identity test);
        /// default: the model file's `derivation`, else expanded up to 4 coordinates.
        #[arg(long, value_enum)]
        form: Option<FormArg>,
    },
    /// Write a model file of a family used for benchmarks: the thesis' rolling wheel with an
    /// N-link planar chain (`--links 1` is the thesis' wheel with its rod).
    #[command(after_help = "Example:\n  unicycle family --links 6 --out chain6.toml")]
    Family {
        /// Number of links (1 to 61: the wheel's three coordinates and the chain's stay within
        /// the model file limit of 64).
        #[arg(long, value_name = "N")]
        links: usize,
        /// The model file to write.
        #[arg(long, value_name = "FILE")]
        out: PathBuf,
    },
    /// Simulate a model with the generated dynamics; write a CSV (and optionally an SVG plot).
    #[command(
        after_help = "Example:\n  unicycle simulate unicycle --init theta=0.0873 --init beta=0.0873 --t-end 20 --dt 0.005 \\\n      --controller lqr --out out/lqr.csv --plot out/lqr.svg --animate out/lqr.html"
    )]
    Simulate(run::SimulateArgs),
    /// Linearize a model about an operating point: print A, B and the eigenvalues of A.
    #[command(
        after_help = "Example:\n  unicycle linearize wheel --at psi_dot=10 --set Iw3=0.045 [--format json]"
    )]
    Linearize(run::LinearizeArgs),
    /// A model's task-space kinematics at one state, as JSON: each output frame's placement,
    /// Jacobian and acceleration bias, the centre of mass and its Jacobian, the centroidal map.
    #[command(
        after_help = "Example:\n  unicycle kinematics robot.urdf --at shoulder=0.3 --at elbow=-1 --out out/kin.json"
    )]
    Kinematics(kinematics::KinematicsArgs),
    /// Linearize at evenly spaced values of one quantity (a speed, a coordinate, a parameter):
    /// eigenvalues, stability boundaries (bisection to 1e-12) and stable intervals.
    #[command(
        after_help = "Examples:\n  unicycle sweep whipple --vary rear_wheel_dot=0:33.3333 --steps 101 --plot out/whipple_sweep.svg\n  unicycle sweep wheel --vary psi_dot=0:20 --steps 41 --format json --out out/wheel_sweep.json"
    )]
    Sweep(sweep::SweepArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            // Messages quote the model file; its control characters must not act.
            eprintln!(
                "error: {}",
                unicycle_derive::escape::terminal(&e.to_string())
            );
            ExitCode::FAILURE
        }
    }
}

/// The bundled model files: every model file in the models folder, in chapter order.
fn bundled() -> Result<Vec<PathBuf>, Error> {
    Ok(unicycle_derive::loader::bundled(&models_dir())?
        .into_iter()
        .map(|m| m.file)
        .collect())
}

/// A model argument: a path as given, or a bundled model's name (`whipple`) as its file, as
/// the other subcommands take it.
fn bundled_by_name(arg: &Path) -> Result<PathBuf, Error> {
    let s = arg.to_string_lossy();
    let bare = !s.contains(['/', '\\']) && arg.extension().is_none();
    if bare && !arg.exists() {
        let file = models_dir().join(format!("{s}.toml"));
        if file.is_file() {
            return Ok(file);
        }
        let names: Vec<String> = bundled()?
            .iter()
            .filter_map(|f| f.file_stem().map(|n| n.to_string_lossy().into_owned()))
            .collect();
        return Err(Error::Io {
            path: arg.to_path_buf(),
            message: format!(
                "neither a model file nor a bundled model (bundled: {})",
                names.join(", ")
            ),
        });
    }
    Ok(arg.to_path_buf())
}

fn run(cli: Cli) -> Result<(), Box<dyn std::error::Error>> {
    match cli.command {
        Command::Simulate(a) => Ok(run::simulate(&a)?),
        Command::Linearize(a) => Ok(run::linearize(&a)?),
        Command::Kinematics(a) => Ok(kinematics::run(&a)?),
        Command::Sweep(a) => Ok(sweep::run(&a)?),
        Command::Derive {
            models,
            out,
            docs,
            emit,
            only,
            c_split,
            frames,
            base,
            form,
        } => Ok(derive_models(
            models,
            out,
            docs,
            Emitting {
                emit: &emit,
                only: &only,
                c: unicycle_codegen::COptions {
                    split_above: c_split,
                },
            },
            Loading {
                frames: &frames,
                floating: base == BaseArg::Free,
            },
            form.map(FormArg::form),
        )?),
        Command::Family { links, out } => {
            // The wheel adds three coordinates to the chain's.
            let most = unicycle_derive::loader::MAX_COORDINATES - 3;
            if links == 0 || links > most {
                return Err(format!(
                    "--links {links}: a chain has from 1 to {most} links (the model file limit of {} coordinates)",
                    unicycle_derive::loader::MAX_COORDINATES
                )
                .into());
            }
            let text = unicycle_derive::family::wheel_chain(links);
            output::write_atomic(&out, text.as_bytes())?;
            eprintln!("wrote {}", out.display());
            Ok(())
        }
    }
}

/// How `derive` loads each model: its output frames (`--frames`), a URDF's floating base
/// (`--base free`).
struct Loading<'a> {
    frames: &'a [String],
    floating: bool,
}

/// What `derive` prints as code: the languages (`--emit`), the functions (`--only`), how the
/// C is cut (`--c-split`).
struct Emitting<'a> {
    emit: &'a [String],
    only: &'a [String],
    c: unicycle_codegen::COptions,
}

/// `--base`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
enum BaseArg {
    Fixed,
    Free,
}

/// `--form`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
enum FormArg {
    Expanded,
    Structured,
}

impl FormArg {
    fn form(self) -> Form {
        match self {
            FormArg::Expanded => Form::Expanded,
            FormArg::Structured => Form::Structured,
        }
    }
}

/// The languages of `--emit`, or an error naming the unknown one.
fn languages(emit: &[String]) -> Result<Vec<Language>, String> {
    emit.iter()
        .map(|s| {
            Language::parse(s).ok_or_else(|| {
                format!("--emit {s}: unknown language (choose from rust, c, matlab)")
            })
        })
        .collect()
}

fn derive_models(
    models: Vec<PathBuf>,
    out: Option<PathBuf>,
    docs: Option<PathBuf>,
    emitting: Emitting<'_>,
    loading: Loading<'_>,
    form: Option<Form>,
) -> Result<(), Box<dyn std::error::Error>> {
    let Loading { frames, floating } = loading;
    let Emitting { emit, only, c } = emitting;
    let langs = languages(emit)?;
    let models = if models.is_empty() {
        bundled()?
    } else {
        models
            .into_iter()
            .map(|m| bundled_by_name(&m))
            .collect::<Result<Vec<_>, _>>()?
    };
    // Derive everything first, so that a failing model leaves no output at all.
    let mut files = Vec::new();
    let mut verdicts = Vec::new();
    for path in &models {
        let mut model = match floating {
            true => Model::load_floating(path)?,
            false => Model::load(path)?,
        };
        if !frames.is_empty() {
            model.frames_out = model
                .frames_named(frames)
                .map_err(|(_, e)| format!("{}: --frames: {e}", path.display()))?;
        }
        let d = derive_as(&model, form).map_err(|e| named(e, path))?;
        verdicts.push(format!("{}: {}", model.name, d.verdict()));
        if let Some(out) = &out {
            for (slug, text) in d.outputs() {
                files.push((out.join(format!("{}.{slug}.txt", model.name)), text));
            }
        }
        if let Some(docs) = &docs {
            let text = d.document();
            files.push((docs.join(format!("{}.md", model.name)), text));
        }
        if let (Some(out), false) = (&out, langs.is_empty()) {
            let source = path.display().to_string();
            let only = (!only.is_empty()).then_some(only);
            let code = unicycle_codegen::plan::plan_only(&d, only)
                .and_then(|plan| unicycle_codegen::print_with(&plan, &source, &langs, &c))
                .map_err(|e| match e {
                    // Already names its file (and line, for a model file).
                    unicycle_codegen::Error::Model(e) => named(e, path),
                    e @ unicycle_codegen::Error::Generate(_) => {
                        Error::Derivation(format!("{}: {e}", path.display()))
                    }
                })?;
            for f in code {
                files.push((out.join(f.language.name()).join(&f.path), f.code));
            }
        }
    }
    // Two models of the same name, or an output over a model file, would clobber silently.
    let outputs: Vec<&Path> = files.iter().map(|(p, _)| p.as_path()).collect();
    let inputs: Vec<&Path> = models.iter().map(PathBuf::as_path).collect();
    output::distinct_outputs(&outputs, &inputs)?;
    for dir in out.iter().chain(&docs) {
        std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    }
    for (path, _) in &files {
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
        }
    }
    for (path, text) in &files {
        output::write_atomic(path, text.as_bytes())?;
    }
    for v in &verdicts {
        eprintln!("{v}");
    }
    for (path, _) in &files {
        eprintln!("wrote {}", path.display());
    }
    Ok(())
}

/// A derivation's error with the model file named, where its message does not name it yet
/// (with several models, "coefficient overflow" alone would not say which).
fn named(e: Error, path: &Path) -> Error {
    let shown = path.display().to_string();
    match e {
        Error::Derivation(m) if !m.contains(&shown) => Error::Derivation(format!("{shown}: {m}")),
        Error::Mismatch(m) if !m.contains(&shown) => Error::Mismatch(format!("{shown}: {m}")),
        e => e,
    }
}
