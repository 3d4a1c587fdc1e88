//! URDF in: a robot description (links, joints, inertials) written as this tool's model
//! language, then loaded like any model file. Each number of the URDF becomes a named
//! parameter (`<link>_mass`, `<joint>_x`, `<joint>_roll`, ...) so that `--set` and `Params`
//! reach it; an exact zero is left out (the sparsity the generated code keeps). Parsing is
//! `urdf-rs`'s; what it cannot tell (where an element is written) is found in the text, so
//! that every error names the element and its line.
//!
//! An origin angle that is the double nearest a multiple of π/2 is written as that exact turn
//! (`RotX(pi/2)`), not as a parameter: the generated code multiplies out its sine and cosine.
//!
//! The model: gravity along −Z; one generalized coordinate per revolute, continuous or
//! prismatic joint, named after the joint, in depth-first order from the root with a link's
//! children in the order of their joints' names (urdfdom's, so Pinocchio's: for a chain the
//! file's order), and one input `tau_<joint>` per such joint, its torque or force (a joint
//! `drive`). Links welded to the root are the ground; a massive link welded to a moving one is
//! a body on a fixed joint; a link without `<inertial>` (or with zero mass and inertia) is a
//! frame only, allowed where no joint of its own moves it. A joint's `<dynamics damping>` is
//! its damper (Coulomb `friction` is not modelled). A mimic joint moves by `multiplier q +
//! offset` of the joint it follows, with no coordinate or input of its own: a slider with any
//! multiplier, a turning joint with a whole one (±1 to ±4). Refused, naming the element:
//! `floating`, `planar` and `spherical` joints, turning mimic joints of another multiplier,
//! closed loops, an unknown link, several roots, a moving link without inertial, a
//! non-positive mass, a negative inertia, a non-unit axis.
//!
//! By phase, one file each: [`read`] (the text checked, parsed, bounded), [`tree`] (links,
//! joints and the tree they make), [`names`] (identifiers), [`bodies`] (which links are
//! bodies), [`text`] (the model text).

use std::path::Path;

use crate::error::Error;

mod bodies;
mod names;
mod read;
pub(crate) mod scan;
mod text;
mod tree;

/// A moment of inertia this small and negative is a zero written with roundoff [kg m^2].
const NEGLIGIBLE_INERTIA: f64 = 1e-12;

/// How close an axis component must be to 0 or ±1 to be written as that number (else it is a
/// parameter).
const UNIT_TOLERANCE: f64 = 1e-9;

/// Where the URDF's root link is: on the ground (a fixed-base robot), or riding on a frame of
/// the model file that imports it (a mobile base, a wheeled robot).
#[derive(Clone, Debug, Default)]
pub struct Base {
    /// The importing file's frame the root link is welded to; `None`: the ground.
    pub frame: Option<String>,
    /// The importing file's body of that frame, if any: the joints on a root link without
    /// an inertial act on it (on a root with one, they act on the root's body).
    pub body: Option<String>,
    /// A floating base: the root link hangs from the ground by a free joint (`--base free`,
    /// Pinocchio's free flyer), named `base` (or `root`, `floating` where a URDF name takes
    /// it).
    pub free: bool,
}

/// A URDF robot as model-language text (TOML), for [`crate::Model::parse`] with the same path.
pub fn model_text(path: &Path, text: &str) -> Result<String, Error> {
    model_text_on(path, text, &Base::default())
}

/// As [`model_text`], with the root link on `base`.
pub fn model_text_on(path: &Path, text: &str, base: &Base) -> Result<String, Error> {
    let src = read::Source::read(path, text)?;
    let tree = tree::Tree::of(&src, base)?;
    let names = names::Names::of(&src)?;
    let bodies = bodies::Bodies::of(&src, &tree, base)?;
    text::write(&src, &tree, &names, &bodies, base)
}
