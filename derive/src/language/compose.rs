//! A model file that imports a URDF (`urdf = "arm.urdf"`) and adds what URDF cannot say: a
//! moving base the robot rides on (`base`, one of this file's frames), rolling `[[wheels]]` on
//! its links, more inputs, forces, bodies and parameters. The URDF is written as model text
//! ([`crate::urdf`]) on that base and the two are merged table by table. The loader reads one
//! text — this file, then the written model — so that each error is told in the file it
//! points into.
//!
//! The URDF is read only from this file's folder or below it (no absolute path, no `..`, no
//! symbolic link that leads out): a model file from someone else cannot make the tool read
//! (and quote in its errors) a file elsewhere.

use std::path::Component;

use indexmap::IndexMap;

use super::*;

/// Whether a model file imports a URDF (every other key is left to the schema).
#[derive(Deserialize)]
pub(super) struct Probe {
    pub urdf: Option<toml::Value>,
}

/// A model file that imports a URDF: every table optional, added to the URDF's.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawImport {
    /// The URDF, relative to this file's folder.
    urdf: Spanned<String>,
    /// The frame (of this file) the URDF's root link is welded to; default: the ground.
    base: Option<Spanned<String>>,
    /// Default: the URDF robot's name in snake case.
    name: Option<Spanned<String>>,
    title: Option<String>,
    /// Inputs besides the URDF joints' `tau_<joint>`.
    #[serde(default)]
    inputs: Vec<Spanned<String>>,
    /// More parameters; one named as a URDF number replaces its value.
    #[serde(default)]
    parameters: IndexMap<String, Spanned<RawParam>>,
    /// The base's coordinates (before the URDF joints'), contact coordinates, and what the
    /// wheels fix.
    #[serde(default)]
    coordinates: RawCoordinates,
    gravity: Option<Spanned<Vec<Spanned<Expr>>>>,
    #[serde(default)]
    constraints: Vec<RawConstraint>,
    #[serde(default)]
    frames: Vec<RawFrame>,
    #[serde(default)]
    bodies: Vec<RawBody>,
    #[serde(default)]
    joints: Vec<RawJoint>,
    #[serde(default)]
    wheels: Vec<RawWheel>,
    /// Joints that close loops among the URDF's links (a parallel robot's).
    #[serde(default)]
    loops: Vec<RawLoop>,
    /// Forces and torques on the URDF's links.
    #[serde(default)]
    loads: Vec<RawLoad>,
    generalized_forces: Option<IndexMap<String, Spanned<Expr>>>,
    derivation: Option<Spanned<String>>,
    /// Replaces the URDF's (its leaf links).
    frames_out: Option<Vec<Spanned<String>>>,
}

/// Loads the model file `path` (text `text`), which imports a URDF.
pub(super) fn parse(path: &Path, text: &str) -> Result<Model, Error> {
    let own = Loader::plain(path, text);
    let import: RawImport = toml::from_str(text).map_err(|e| own.invalid(e))?;
    let key = &import.urdf;
    let urdf = resolve(path, key.get_ref()).map_err(|m| own.err(key.span().start, m))?;
    let urdf_text = read_text(&urdf, "a URDF")?;
    let base = match &import.base {
        None => crate::urdf::Base::default(),
        // A floating base (unless the file names a frame so).
        Some(b)
            if b.get_ref() == "free"
                && !import.frames.iter().any(|f| f.name.get_ref() == "free") =>
        {
            crate::urdf::Base {
                free: true,
                ..Default::default()
            }
        }
        Some(b) => {
            if !import
                .frames
                .iter()
                .any(|f| f.name.get_ref() == b.get_ref())
            {
                return Err(own.err(
                    b.span().start,
                    format!(
                        "base '{}' is not a frame of this file: the URDF's root link is welded to a frame written in this file's [[frames]]",
                        b.get_ref()
                    ),
                ));
            }
            crate::urdf::Base {
                free: false,
                frame: Some(b.get_ref().clone()),
                body: import
                    .bodies
                    .iter()
                    .find(|x| x.frame.as_ref().is_some_and(|f| f.get_ref() == b.get_ref()))
                    .map(|x| x.name.get_ref().clone()),
            }
        }
    };
    let written = crate::urdf::model_text_on(&urdf, &urdf_text, &base)?;
    // One text for the loader's spans: this file, a line break, the written model (parsed
    // behind as many spaces, so that its spans count from where it stands).
    let start = text.len() + 1;
    let all = format!("{text}\n{written}");
    let loader = Loader {
        path,
        text: &all,
        own: text.len(),
        written: Some((&urdf, start)),
        accels_ok: false,
        semidefinite: Default::default(),
        anchored: Default::default(),
    };
    let padded = format!("{}{written}", " ".repeat(start));
    let from_urdf: RawModel = toml::from_str(&padded).map_err(|e| loader.invalid(e))?;
    let mut model = loader.build(merge(import, from_urdf))?;
    model.imports.push(urdf);
    Ok(model)
}

/// The URDF named `named` by the model file `model`: relative to its folder, inside it.
fn resolve(model: &Path, named: &str) -> Result<PathBuf, String> {
    let shown = crate::escape::line(named);
    let relative = Path::new(named);
    let plain = relative
        .components()
        .all(|c| matches!(c, Component::Normal(_) | Component::CurDir));
    if named.is_empty() || !plain {
        return Err(format!(
            "urdf = \"{shown}\": name the URDF relative to this file's folder, without '..' or a leading '/' (a model file reads only files beside or below it)"
        ));
    }
    if !relative
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("urdf"))
    {
        return Err(format!("urdf = \"{shown}\": not a .urdf file"));
    }
    let dir = model
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let full = dir.join(relative);
    let inside = dir
        .canonicalize()
        .map_err(|e| format!("the model file's folder {}: {e}", dir.display()))?;
    let target = full
        .canonicalize()
        .map_err(|e| format!("urdf = \"{shown}\": {}: {e}", full.display()))?;
    if !target.starts_with(&inside) {
        return Err(format!(
            "urdf = \"{shown}\": a symbolic link leads outside this file's folder (to {}): refused",
            target.display()
        ));
    }
    if !target.is_file() {
        return Err(format!("urdf = \"{shown}\": not a regular file"));
    }
    Ok(full)
}

/// The URDF's model with this file's tables added. Base coordinates come first; a frame of
/// this file that uses a URDF frame (or such a frame of this file) goes after the URDF's
/// frames, every other before them (the base must be defined before the URDF's links).
/// This file's bodies and joints come after the URDF's; its loads go onto the URDF's bodies.
fn merge(import: RawImport, mut m: RawModel) -> RawModel {
    if let Some(n) = import.name {
        m.name = n;
    }
    if let Some(t) = import.title {
        m.title = Some(t);
    }
    m.inputs.extend(import.inputs);
    for (name, p) in import.parameters {
        m.parameters.insert(name, p);
    }
    let mut c = import.coordinates;
    c.generalized.append(&mut m.coordinates.generalized);
    m.coordinates = c;
    if let Some(g) = import.gravity {
        m.gravity = Some(g);
    }
    m.constraints = import.constraints;
    let mut after: HashSet<String> = m.frames.iter().map(|f| f.name.get_ref().clone()).collect();
    let (mut before, mut behind) = (Vec::new(), Vec::new());
    for f in import.frames {
        let uses_urdf = identifiers(f.transform.get_ref()).any(|n| after.contains(n));
        if uses_urdf {
            after.insert(f.name.get_ref().clone());
            behind.push(f);
        } else {
            before.push(f);
        }
    }
    before.append(&mut m.frames);
    before.append(&mut behind);
    m.frames = before;
    m.bodies.extend(import.bodies);
    m.joints.extend(import.joints);
    m.wheels = import.wheels;
    m.loops = import.loops;
    // The loads go onto the URDF's bodies (and this file's), after the URDF's own.
    m.loads.extend(import.loads);
    m.generalized_forces = import.generalized_forces;
    if let Some(d) = import.derivation {
        m.derivation = Some(d);
    }
    if let Some(f) = import.frames_out {
        m.frames_out = Some(f);
    }
    m
}

/// The names in an expression (words of letters, digits and `_`).
fn identifiers(text: &str) -> impl Iterator<Item = &str> {
    text.split(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
        .filter(|w| w.starts_with(|c: char| c.is_ascii_alphabetic()))
}
