//! `unicycle`: derive the thesis' models and write their equations.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use unicycle_derive::{derive, output, Error, Model};

#[derive(Parser)]
#[command(
    name = "unicycle",
    version,
    about = "Equations of motion of the thesis' unicycle models"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Derive models (all bundled ones when none is given) and write their equations to DIR.
    Derive {
        /// Model files (TOML); default: models/wheel.toml, models/wheel_frame.toml, models/unicycle.toml
        models: Vec<PathBuf>,
        /// Output directory, created if missing.
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

/// The bundled model files: under ./models when run from the project root, else beside the crate.
fn bundled() -> Vec<PathBuf> {
    let local = Path::new("models");
    let root = if local.join("unicycle.toml").is_file() {
        PathBuf::new()
    } else {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
    };
    unicycle_derive::model::BUNDLED
        .iter()
        .map(|m| root.join(m))
        .collect()
}

fn run(cli: Cli) -> Result<(), Error> {
    match cli.command {
        Command::Derive { models, out } => {
            let models = if models.is_empty() { bundled() } else { models };
            // Derive everything first, so that a failing model leaves no output at all.
            let mut files = Vec::new();
            for path in &models {
                let model = Model::load(path)?;
                let d = derive(&model)?;
                for (slug, text) in unicycle_derive::outputs(&d) {
                    files.push((out.join(format!("{}.{slug}.txt", model.name)), text));
                }
            }
            std::fs::create_dir_all(&out).map_err(|e| Error::io(&out, e))?;
            for (path, text) in &files {
                output::write_atomic(path, text.as_bytes())?;
            }
            for (path, _) in &files {
                eprintln!("wrote {}", path.display());
            }
            Ok(())
        }
    }
}
