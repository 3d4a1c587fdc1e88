//! `unicycle kinematics`: a model's task-space functions at one state, as JSON — each output
//! frame's placement, Jacobian and `J̇ u`, the centre of mass with its Jacobian, the centroidal
//! map — evaluated by the generated code's plan (the interpreted path), for a model file or a
//! URDF.

use std::path::PathBuf;

use clap::Args;
use serde_json::json;
use unicycle_sim::{Error, System};

use crate::run::{self, model_file_to_derive, write_atomic};

#[derive(Args, Debug)]
pub struct KinematicsArgs {
    /// A model file or a URDF (with fixed base: its frames placed by its coordinates).
    pub model: String,
    /// A parameter by name, e.g. --set l1=0.7.
    #[arg(long = "set", value_name = "NAME=VALUE")]
    pub set: Vec<String>,
    /// The state: coordinates and speeds, e.g. --at b1=0.4 --at b1_dot=1 (default 0; with
    /// constraints completed on them).
    #[arg(long = "at", value_name = "NAME=VALUE")]
    pub at: Vec<String>,
    /// The JSON file to write: `frames` (name, `R` row-major, `origin`, `jacobian` 6 × DOF
    /// row-major, `bias`), `com`, `com_jacobian` (3 × DOF), `centroidal` (6 × DOF), all in world
    /// axes.
    #[arg(long, value_name = "FILE.json")]
    pub out: PathBuf,
}

pub fn run(a: &KinematicsArgs) -> Result<(), Error> {
    run::distinct(&[Some(a.out.as_path())], &a.model)?;
    let Some(base) = model_file_to_derive(&a.model)? else {
        return Err(Error::Input(format!(
            "{}: a bundled model rolls on the ground: its contact coordinates are not in the state, so it has no task-space kinematics (give a model file or a URDF with a fixed base)",
            a.model
        )));
    };
    let sys = base.with_params(&run::param_values(&base, &a.set)?)?;
    let x = run::state(&sys, &a.at, "--at")?;
    let ts = sys.task_space(&x.q, &x.u).map_err(Error::Input)?;
    let frames: Vec<_> = ts
        .frames
        .iter()
        .map(|f| {
            json!({
                "name": f.name,
                "R": f.rotation,
                "origin": f.origin,
                "jacobian": f.jacobian,
                "bias": f.bias,
            })
        })
        .collect();
    let doc = json!({
        "model": sys.name(),
        "coordinates": sys.coordinates(),
        "q": x.q,
        "u": x.u,
        "frames": frames,
        "com": ts.com,
        "com_jacobian": ts.com_jacobian,
        "centroidal": ts.centroidal,
    });
    let text = serde_json::to_string_pretty(&doc).map_err(|e| Error::Input(e.to_string()))?;
    write_atomic(&a.out, text.as_bytes())?;
    eprintln!("wrote {}", a.out.display());
    Ok(())
}
