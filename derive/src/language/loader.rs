//! Loading a model file: the TOML schema of `models/*.toml` and its validation. Every
//! expression is checked against the declared symbols, so that the derivation that follows
//! cannot meet an unknown name; each error names `file:line:column`. The semantic checks that
//! evaluate the frames (joint points, wheels touching the ground) use [`crate::pose`].

use std::collections::HashSet;
use std::path::{Path, PathBuf};

use serde::Deserialize;
use toml::Spanned;

use crate::error::Error;
use crate::expr::{self, Ast};
use crate::model::*;

/// An expression as a model file writes it: a TOML string (`"m*l^2"`), or a TOML number
/// (`mass = 2.5`, `gravity = [0, 0, -9.81]`, as scripts write numbers), read as the
/// expression of that number.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(super) struct Expr {
    text: String,
    /// Written as a string: its text starts one byte after the value's span (the quote).
    quoted: bool,
}

impl Expr {
    /// Where the text starts, for a value whose span starts at `span_start`.
    fn start(&self, span_start: usize) -> usize {
        span_start + usize::from(self.quoted)
    }
}

/// Where an expression's text starts (after the opening quote of a string).
fn text_at(s: &Spanned<Expr>) -> usize {
    s.get_ref().start(s.span().start)
}

impl std::fmt::Display for Expr {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.text)
    }
}

impl AsRef<str> for Expr {
    fn as_ref(&self) -> &str {
        &self.text
    }
}

impl std::ops::Deref for Expr {
    type Target = String;
    fn deref(&self) -> &String {
        &self.text
    }
}

impl<'de> Deserialize<'de> for Expr {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Expr, D::Error> {
        struct Visitor;
        impl serde::de::Visitor<'_> for Visitor {
            type Value = Expr;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str("an expression (a string) or a number")
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<Expr, E> {
                Ok(Expr {
                    text: v.to_string(),
                    quoted: true,
                })
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<Expr, E> {
                Ok(Expr {
                    text: v.to_string(),
                    quoted: false,
                })
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<Expr, E> {
                Ok(Expr {
                    text: v.to_string(),
                    quoted: false,
                })
            }
            fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<Expr, E> {
                // The shortest text that reads back as the same double, in scientific
                // notation (exact as a decimal; no 300-digit integers for 1e300).
                if !v.is_finite() {
                    return Err(E::custom(format!("{v} is not a finite number")));
                }
                Ok(Expr {
                    text: format!("{v:e}"),
                    quoted: false,
                })
            }
        }
        d.deserialize_any(Visitor)
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawModel {
    name: Spanned<String>,
    /// Documentation only; default: the name.
    title: Option<String>,
    chapter: Option<u32>,
    /// Default: none (a passive mechanism).
    #[serde(default)]
    inputs: Vec<Spanned<String>>,
    // Maps of tables are not `Spanned`: a standard TOML writer leaves their parent table
    // implicit (`[parameters.g]` without `[parameters]`), which has no span.
    /// Default: none (every number written in the expressions).
    #[serde(default)]
    parameters: indexmap::IndexMap<String, Spanned<RawParam>>,
    #[serde(default)]
    coordinates: RawCoordinates,
    /// Default: no gravity (only what the file writes acts).
    gravity: Option<Spanned<Vec<Spanned<Expr>>>>,
    #[serde(default)]
    constraints: Vec<RawConstraint>,
    #[serde(default)]
    frames: Vec<RawFrame>,
    bodies: Vec<RawBody>,
    #[serde(default)]
    joints: Vec<RawJoint>,
    /// Knife-edge wheels rolling on the ground (contact point and constraints derived).
    #[serde(default)]
    wheels: Vec<RawWheel>,
    /// Joints that close kinematic loops.
    #[serde(default)]
    loops: Vec<RawLoop>,
    /// Forces and torques on bodies, any number per body, each force at its own point.
    #[serde(default)]
    loads: Vec<RawLoad>,
    generalized_forces: Option<indexmap::IndexMap<String, Spanned<Expr>>>,
    transformations: Option<indexmap::IndexMap<String, RawRow>>,
    printed: Option<Printed>,
    /// `"expanded"` or `"structured"`; default: by size (see `crate::Form::for_model`).
    derivation: Option<Spanned<String>>,
    /// The frames (or bodies) whose placement and Jacobian the generated code gives; default:
    /// every body.
    frames_out: Option<Vec<Spanned<String>>>,
}

/// A load on a body: a torque, and a force at a point, components in the body's frame
/// (expressions of the inputs, coordinates and speeds; the point a parameter expression,
/// default the centre of mass). Added to the body's own, as the force at the centre of mass
/// and its couple.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawLoad {
    pub body: Spanned<String>,
    pub torque: Option<Spanned<Vec<Spanned<Expr>>>>,
    pub force: Option<Spanned<Vec<Spanned<Expr>>>>,
    pub force_at: Option<Spanned<Vec<Spanned<Expr>>>>,
    /// The axes of `force` and `torque`: `"body"` (the default) or `"world"` (ground axes).
    #[serde(rename = "in")]
    pub axes: Option<Spanned<String>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawJoint {
    name: Spanned<String>,
    parent: Spanned<String>,
    child: Spanned<String>,
    /// Required but for a free joint.
    at: Option<Spanned<String>>,
    /// The reaction force's component names; default `<joint>_FX`, `_FY`, `_FZ`.
    forces: Option<Spanned<Vec<Spanned<String>>>>,
    /// A revolute joint's axis in the child's frame (X, Y or Z): the reaction moments are
    /// then derived (the other two axes).
    axis: Option<Spanned<String>>,
    /// What the joint lets move, if written: "revolute", "prismatic" or "fixed" (checked
    /// against what its frames let move), or "free" (the joint places its child: six degrees
    /// of freedom, a quaternion).
    kind: Option<Spanned<String>>,
    #[serde(default)]
    moments: Vec<Spanned<Vec<Spanned<Expr>>>>,
    /// A spring about the joint's axis (revolute) or along it (prismatic), on the coordinate
    /// that moves the joint: `−stiffness (q − rest) − damping q̇` (parameter expressions).
    stiffness: Option<Spanned<Expr>>,
    damping: Option<Spanned<Expr>>,
    rest: Option<Spanned<Expr>>,
    /// An actuator on that coordinate: its torque (force) as an expression of the inputs.
    drive: Option<Spanned<Expr>>,
    #[serde(default)]
    thesis: String,
}

/// A loop-closing joint: points of two bodies (or the ground) that coincide.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawLoop {
    pub name: Spanned<String>,
    pub a: Spanned<String>,
    /// A point in `a`'s frame (parameter expressions); default: its origin.
    pub a_at: Option<Spanned<Vec<Spanned<Expr>>>>,
    pub b: Spanned<String>,
    pub b_at: Option<Spanned<Vec<Spanned<Expr>>>>,
    /// `"point"` (the default): the points coincide; `"hinge"`: and `axis` stays parallel;
    /// `"slider"`: the points on a line along `axis`, the frames aligned.
    pub kind: Option<Spanned<String>>,
    /// A hinge's or a slider's axis: X, Y or Z of both bodies' frames.
    pub axis: Option<Spanned<String>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawWheel {
    body: Spanned<String>,
    /// The axle: X, Y or Z of the body's frame.
    axle: Spanned<String>,
    radius: Spanned<Expr>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSpin {
    coordinate: Spanned<String>,
    axis: Spanned<String>,
    /// Omitted: derived (the directions the frame cannot turn about).
    housing: Option<Vec<Spanned<Vec<Spanned<Expr>>>>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRow {
    thesis: String,
    terms: Vec<Spanned<Vec<Spanned<Expr>>>>,
}

/// A parameter: `{ value = 0.3, doc = "...", positive = true }`, or just its value
/// (`l = 0.3`).
struct RawParam {
    value: f64,
    doc: String,
    positive: bool,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ParamTable {
    value: f64,
    #[serde(default)]
    doc: String,
    #[serde(default)]
    positive: bool,
}

impl<'de> Deserialize<'de> for RawParam {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<RawParam, D::Error> {
        struct Visitor;
        impl<'de> serde::de::Visitor<'de> for Visitor {
            type Value = RawParam;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str("a number or a table { value = ..., doc = \"...\" }")
            }
            fn visit_f64<E: serde::de::Error>(self, value: f64) -> Result<RawParam, E> {
                Ok(RawParam {
                    value,
                    doc: String::new(),
                    positive: false,
                })
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<RawParam, E> {
                self.visit_f64(v as f64)
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<RawParam, E> {
                self.visit_f64(v as f64)
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(self, map: A) -> Result<RawParam, A::Error> {
                let t = ParamTable::deserialize(serde::de::value::MapAccessDeserializer::new(map))?;
                Ok(RawParam {
                    value: t.value,
                    doc: t.doc,
                    positive: t.positive,
                })
            }
        }
        d.deserialize_any(Visitor)
    }
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawCoordinates {
    /// Required but for a file that imports a URDF (its joints' coordinates follow these).
    #[serde(default)]
    generalized: Vec<Spanned<String>>,
    #[serde(default)]
    contact: Vec<Spanned<String>>,
    /// Generalized coordinates fixed by the wheels' holonomic constraints (one per wheel whose
    /// height is not identically zero), solved numerically.
    #[serde(default)]
    dependent: Vec<Spanned<String>>,
    /// Generalized speeds fixed by the wheels' velocity constraints.
    #[serde(default)]
    dependent_speeds: Vec<Spanned<String>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawConstraint {
    coordinate: Spanned<String>,
    rate: Spanned<Expr>,
    #[serde(default)]
    thesis: String,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFrame {
    name: Spanned<String>,
    transform: Spanned<Expr>,
    #[serde(default)]
    thesis: String,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawBody {
    name: Spanned<String>,
    /// Required but for a body a free joint places.
    frame: Option<Spanned<String>>,
    mass: Spanned<Expr>,
    /// Principal moments about the centre of mass; default: none (a point mass).
    inertia: Option<Spanned<Vec<Spanned<Expr>>>>,
    /// Products of inertia `[Ixy, Ixz, Iyz]`: the off-diagonal entries of the inertia matrix
    /// about the centre of mass, in the body's frame.
    products: Option<Spanned<Vec<Spanned<Expr>>>>,
    /// The centre of mass in the body's frame (default: its origin).
    com: Option<Spanned<Vec<Spanned<Expr>>>>,
    angular_velocity: Option<Spanned<Vec<Spanned<Expr>>>>,
    frame_angular_velocity: Option<Spanned<Vec<Spanned<Expr>>>>,
    torque: Option<Spanned<Vec<Spanned<Expr>>>>,
    /// An applied force through the centre of mass, components in the body's frame.
    force: Option<Spanned<Vec<Spanned<Expr>>>>,
    /// Where the force acts, in the body's frame (default: the centre of mass).
    force_at: Option<Spanned<Vec<Spanned<Expr>>>>,
    euler: Option<Spanned<Vec<Spanned<String>>>>,
    spin: Option<RawSpin>,
    shape: Option<Spanned<RawShape>>,
    #[serde(default)]
    thesis: String,
}

/// How a body is drawn: `{ kind = "disk", radius = "R", axis = "Y" }` (optional
/// `thickness`), `{ kind = "cylinder", radius = "r", length = "2*l", axis = "Z" }`,
/// `{ kind = "box", size = ["a", "b", "c"] }` or `{ kind = "sphere", radius = "r" }`;
/// dimensions are parameter expressions; `center = [x, y, z]` (body frame) places it.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawShape {
    kind: Spanned<String>,
    center: Option<Spanned<Vec<Spanned<Expr>>>>,
    radius: Option<Spanned<Expr>>,
    thickness: Option<Spanned<Expr>>,
    length: Option<Spanned<Expr>>,
    axis: Option<Spanned<Expr>>,
    size: Option<Spanned<Vec<Spanned<Expr>>>>,
}

impl Model {
    /// Reads and validates a model file (TOML, or a URDF robot description).
    pub fn load(path: &Path) -> Result<Model, Error> {
        let text = read_text(path, "a TOML model or a URDF")?;
        Model::parse(path, &text)
    }

    /// A URDF robot with a floating base (`--base free`): its root link placed by a free
    /// joint from the ground, in Pinocchio's free-flyer layout.
    pub fn load_floating(path: &Path) -> Result<Model, Error> {
        let text = read_text(path, "a URDF")?;
        if !path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("urdf"))
        {
            return Err(Error::at(
                path,
                &text,
                0,
                "--base free floats a URDF robot; a model file writes kind = \"free\" on a joint (or base = \"free\" where it imports a URDF)",
            ));
        }
        let base = crate::urdf::Base {
            free: true,
            ..Default::default()
        };
        let written = crate::urdf::model_text_on(path, &text, &base)?;
        let loader = Loader::written(path, &written);
        let raw: RawModel = toml::from_str(&written).map_err(|e| loader.invalid(e))?;
        loader.build(raw)
    }

    /// Validates model text; `path` is only used in error messages (and to find a URDF the
    /// text imports, next to it).
    pub fn parse(path: &Path, text: &str) -> Result<Model, Error> {
        if text.contains('\0') {
            let at = text.find('\0').unwrap_or(0);
            return Err(Error::at(
                path,
                text,
                at,
                "not a text file: NUL byte (expected a TOML model)",
            ));
        }
        if text.trim().is_empty() {
            return Err(Error::at(path, text, 0, "empty model file"));
        }
        // A robot description: written as a model file first, then loaded like one.
        if path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("urdf"))
        {
            let written = crate::urdf::model_text(path, text)?;
            let loader = Loader::written(path, &written);
            let raw: RawModel = toml::from_str(&written).map_err(|e| loader.invalid(e))?;
            return loader.build(raw);
        }
        let loader = Loader::plain(path, text);
        let probe: compose::Probe = toml::from_str(text).map_err(|e| loader.invalid(e))?;
        if probe.urdf.is_some() {
            return compose::parse(path, text);
        }
        let raw: RawModel = toml::from_str(text).map_err(|e| loader.invalid(e))?;
        loader.build(raw)
    }

    /// Parses and checks an expression over this model's symbols (for tests and tools).
    pub fn expression(&self, text: &str) -> Result<Ast, Error> {
        let loader = Loader {
            accels_ok: true,
            ..Loader::plain(&self.file, text)
        };
        let spanned = Spanned::new(
            0..text.len(),
            Expr {
                text: text.to_string(),
                quoted: false,
            },
        );
        let (ast, _) = loader.parse_expr(&spanned)?;
        loader.check(self, &ast, 0, true)?;
        Ok(ast)
    }
}

struct Loader<'a> {
    path: &'a Path,
    /// What the spans point into: the model file's text, then (if it imports a URDF) the
    /// model written from the URDF.
    text: &'a str,
    /// The text the model keeps as its `source`, `text[..own]`: the model file's (or, for a
    /// URDF, the model written from it).
    own: usize,
    /// The URDF whose written model starts at this offset of `text`, if any.
    written: Option<(&'a Path, usize)>,
    /// Accelerations are for checking printed equations, not for model files.
    accels_ok: bool,
    /// Bodies whose inertia is only semi-definite (ANYmal's `hatch`), with where it is
    /// written: allowed on a fixed joint to a body (whose inertia then carries it), refused
    /// otherwise once the joints are known.
    semidefinite: std::cell::RefCell<Vec<(String, usize)>>,
    /// Free joints whose pose is measured from a frame (their parent body's, or `at`): the
    /// free joint and that frame's name, the joint's frame inserted right after it.
    anchored: std::cell::RefCell<Vec<Anchored>>,
}

impl<'a> Loader<'a> {
    /// A model file.
    fn plain(path: &'a Path, text: &'a str) -> Loader<'a> {
        Loader {
            path,
            text,
            own: text.len(),
            written: None,
            accels_ok: false,
            semidefinite: Default::default(),
            anchored: Default::default(),
        }
    }

    /// The model written from the URDF at `path`.
    fn written(path: &'a Path, text: &'a str) -> Loader<'a> {
        Loader {
            path,
            text,
            own: text.len(),
            written: Some((path, 0)),
            accels_ok: false,
            semidefinite: Default::default(),
            anchored: Default::default(),
        }
    }
}

/// A file's text, read bounded (a huge or endless file — a FIFO, /dev/zero — is refused
/// without being read whole) and checked to be UTF-8; `expected` says what it should be.
pub(crate) fn read_text(path: &Path, expected: &str) -> Result<String, Error> {
    use std::io::Read as _;
    let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let mut bytes = Vec::new();
    file.take(MAX_FILE_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| Error::io(path, e))?;
    if bytes.len() as u64 > MAX_FILE_BYTES {
        return Err(Error::Io {
            path: path.to_path_buf(),
            message: format!(
                "larger than the limit for a model file ({} MiB)",
                MAX_FILE_BYTES >> 20
            ),
        });
    }
    String::from_utf8(bytes).map_err(|e| {
        let valid = e.utf8_error().valid_up_to();
        let prefix = String::from_utf8_lossy(&e.as_bytes()[..valid]).into_owned();
        Error::at(
            path,
            &prefix,
            valid,
            format!("not a text file: invalid UTF-8 (expected {expected})"),
        )
    })
}

#[path = "compose.rs"]
mod compose;

/// An expression (or a value) as quoted in an error: at most 60 characters (the column points
/// at the place).
pub(crate) fn shorten(e: &str) -> String {
    if e.chars().count() <= 60 {
        e.to_string()
    } else {
        format!("{}...", e.chars().take(57).collect::<String>())
    }
}

/// The most generalized coordinates and bodies of a model (a 32-link chain on a wheel has 35
/// and 33).
pub const MAX_COORDINATES: usize = 64;
pub const MAX_BODIES: usize = 64;

/// The largest model file read (the bicycle's is 9 KB; a 32-link chain's 20 KB).
pub const MAX_FILE_BYTES: u64 = 16 << 20;

const KEYWORDS: [&str; 6] = ["sin", "cos", "Trans", "RotX", "RotY", "RotZ"];

/// Names become identifiers in Rust (module, fields), C (prefixes) and MATLAB/Octave (struct
/// fields, function names): the target in which `name` is a keyword, if any.
fn reserved_in(name: &str) -> Option<&'static str> {
    const RUST: &[&str] = &[
        "as", "async", "await", "break", "const", "continue", "crate", "dyn", "else", "enum",
        "extern", "false", "fn", "for", "gen", "if", "impl", "in", "let", "loop", "match", "mod",
        "move", "mut", "pub", "ref", "return", "self", "Self", "static", "struct", "super",
        "trait", "true", "type", "unsafe", "use", "where", "while", "abstract", "become", "box",
        "do", "final", "macro", "override", "priv", "try", "typeof", "unsized", "virtual", "yield",
        "union",
    ];
    const C: &[&str] = &[
        "auto",
        "break",
        "case",
        "char",
        "const",
        "continue",
        "default",
        "do",
        "double",
        "else",
        "enum",
        "extern",
        "float",
        "for",
        "goto",
        "if",
        "inline",
        "int",
        "long",
        "register",
        "restrict",
        "return",
        "short",
        "signed",
        "sizeof",
        "static",
        "struct",
        "switch",
        "typedef",
        "union",
        "unsigned",
        "void",
        "volatile",
        "while",
        "bool",
        "true",
        "false",
        "alignas",
        "alignof",
        "nullptr",
        "static_assert",
        "thread_local",
        "typeof",
    ];
    const MATLAB: &[&str] = &[
        "break",
        "case",
        "catch",
        "classdef",
        "continue",
        "else",
        "elseif",
        "end",
        "for",
        "function",
        "global",
        "if",
        "otherwise",
        "parfor",
        "persistent",
        "return",
        "spmd",
        "switch",
        "try",
        "while",
        "do",
        "until",
        "unwind_protect",
        "unwind_protect_cleanup",
        "end_try_catch",
        "end_unwind_protect",
        "endfor",
        "endfunction",
        "endif",
        "endparfor",
        "endswitch",
        "endwhile",
        "endclassdef",
        "endenumeration",
        "endevents",
        "endmethods",
        "endproperties",
        "enumeration",
        "events",
        "methods",
        "properties",
    ];
    [("Rust", RUST), ("C", C), ("MATLAB/Octave", MATLAB)]
        .into_iter()
        .find(|(_, list)| list.contains(&name))
        .map(|(lang, _)| lang)
}

impl Loader<'_> {
    /// A TOML error in this loader's text.
    fn invalid(&self, e: toml::de::Error) -> Error {
        let at = e.span().map_or(0, |s| s.start);
        self.err(
            at,
            format!("invalid model: {}", e.message().trim().replace('\n', " ")),
        )
    }

    fn err(&self, at: usize, msg: impl Into<String>) -> Error {
        match self.written {
            // Said in the written model's terms, which the URDF's author has not seen.
            Some((urdf, start)) if at >= start => {
                let (line, column) = crate::error::line_col(&self.text[start..], at - start);
                Error::Derivation(format!(
                    "{}: {} (line {line}, column {column} of the model written from this URDF)",
                    urdf.display(),
                    msg.into()
                ))
            }
            _ => Error::at(self.path, &self.text[..self.own], at, msg),
        }
    }

    /// Parses the expression in a TOML string (or number) whose value spans `span` (quotes
    /// included).
    fn parse_expr(&self, s: &Spanned<Expr>) -> Result<(Ast, usize), Error> {
        let base = text_at(s);
        expr::parse(s.get_ref()).map(|a| (a, base)).map_err(|e| {
            self.err(
                base + e.offset,
                format!("in expression \"{}\": {}", shorten(s.get_ref()), e.message),
            )
        })
    }

    fn name(
        &self,
        s: &Spanned<String>,
        what: &str,
        seen: &mut HashSet<String>,
    ) -> Result<String, Error> {
        let n = s.get_ref();
        let ok = n.chars().next().is_some_and(|c| c.is_ascii_alphabetic())
            && n.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
        if !ok {
            return Err(self.err(
                s.span().start,
                format!("{what} name '{n}' must be an identifier (letters, digits, _)"),
            ));
        }
        if KEYWORDS.contains(&n.as_str()) || n.ends_with("_dot") || n.ends_with("_ddot") {
            return Err(self.err(s.span().start, format!("{what} name '{n}' is reserved")));
        }
        // Also in lower case: parameters become snake-case fields (`Type` would be `type`).
        if let Some(lang) = reserved_in(n).or_else(|| reserved_in(&n.to_lowercase())) {
            return Err(self.err(
                s.span().start,
                format!(
                    "{what} name '{n}' is a keyword of {lang} (in lower case, as a field), a language the code is printed in"
                ),
            ));
        }
        if !seen.insert(n.clone()) {
            return Err(self.err(s.span().start, format!("duplicate name '{n}' ({what})")));
        }
        Ok(n.clone())
    }

    fn build(&self, raw: RawModel) -> Result<Model, Error> {
        let mut seen = HashSet::new();
        let mut model = self.skeleton(&raw, &mut seen)?;
        self.free_joints(&mut model, &raw, &mut seen)?;
        if let Some(g) = &raw.gravity {
            model.gravity = self.vector(&model, g, "gravity", false)?;
        }
        self.constraints(&mut model, &raw.constraints)?;
        self.frames(&mut model, &raw.frames)?;
        self.bodies(&mut model, &raw.bodies)?;
        self.loads(&mut model, &raw.loads)?;
        if model.bodies.is_empty() {
            return Err(self.err(0, "a model needs at least one [[bodies]] entry"));
        }
        let mut labels = HashSet::new();
        for (b, raw_b) in model.bodies.iter().zip(&raw.bodies) {
            for l in &b.euler {
                if !labels.insert(l.clone()) {
                    let at = raw_b.euler.as_ref().map_or(0, |e| e.span().start);
                    return Err(self.err(at, format!("Euler equation label '{l}' is used twice")));
                }
            }
        }
        let wheel_bodies: Vec<String> = raw
            .wheels
            .iter()
            .map(|w| w.body.get_ref().clone())
            .collect();
        self.joints(&mut model, &raw.joints, &wheel_bodies, &mut seen)?;
        for (name, at) in self.semidefinite.borrow().iter() {
            let b = model.bodies.iter().position(|b| &b.name == name);
            // On a fixed joint to another body, or placed by a free joint (a URDF's dummy root
            // inertial, go1's, with its trunk welded to it): the cluster's inertia carries it.
            let welded = b
                .and_then(|b| model.joints.iter().position(|j| j.child == b))
                .is_some_and(|j| {
                    let kind = raw.joints[j].kind.as_ref().map(|k| k.get_ref().as_str());
                    (model.joints[j].parent.is_some() && kind == Some("fixed"))
                        || kind == Some("free")
                });
            if !welded {
                return Err(self.err(
                    *at,
                    format!("the inertia matrix of body '{name}' is not positive definite with the default parameter values (a semi-definite one is taken only on a fixed joint to another body or on a free joint)"),
                ));
            }
        }
        self.loops(&mut model, &raw.loops, &mut seen)?;
        self.wheels(&mut model, &raw.wheels, &raw.coordinates)?;

        if let Some(gf) = &raw.generalized_forces {
            model.forces = Some(self.generalized_forces(&model, gf)?);
        }
        if let Some(t) = &raw.transformations {
            model.transformations = Some(self.transformations(&model, t)?);
        }
        model.derived = square_roots(&model);
        self.check_joint_points(&model, &raw.joints)?;
        model.joint_loads = self.joint_loads(&model, &raw.joints)?;
        model.derived = square_roots(&model);
        model.frames_out = self.frames_out(&model, raw.frames_out.as_deref())?;
        Ok(model)
    }

    /// The output frames: as written (each once, a frame or a body), or every body's.
    fn frames_out(
        &self,
        model: &Model,
        raw: Option<&[Spanned<String>]>,
    ) -> Result<Vec<FrameOut>, Error> {
        let Some(raw) = raw else {
            return Ok(model
                .bodies
                .iter()
                .map(|b| FrameOut {
                    name: b.name.clone(),
                    frame: b.frame,
                })
                .collect());
        };
        let names: Vec<&str> = raw.iter().map(|n| n.get_ref().as_str()).collect();
        model
            .frames_named(&names)
            .map_err(|(k, m)| self.err(raw[k].span().start, format!("frames_out: {m}")))
    }

    /// The model's parameters, coordinates and inputs (names unique across the three), its
    /// name, title and form: everything later sections refer to.
    fn skeleton(&self, raw: &RawModel, seen: &mut HashSet<String>) -> Result<Model, Error> {
        let mut params = Vec::new();
        for (name, p) in &raw.parameters {
            let at = p.span().start;
            let named = Spanned::new(at..at, name.clone());
            let name = self.name(&named, "parameter", seen)?;
            let v = p.get_ref().value;
            if !v.is_finite() {
                return Err(self.err(p.span().start, format!("parameter '{name}' must be finite")));
            }
            let positive = p.get_ref().positive;
            if positive && v <= 0.0 {
                return Err(self.err(
                    p.span().start,
                    format!("parameter '{name}' must be positive, is {v}"),
                ));
            }
            params.push(Param {
                name,
                value: v,
                doc: p.get_ref().doc.clone(),
                positive,
            });
        }
        let mut coords = Vec::new();
        for c in raw
            .coordinates
            .generalized
            .iter()
            .chain(&raw.coordinates.contact)
        {
            coords.push(self.name(c, "coordinate", seen).map_err(|e| match e {
                Error::Model {
                    file,
                    line,
                    column,
                    message,
                } if message.starts_with("duplicate") => Error::Model {
                    file,
                    line,
                    column,
                    message: format!("duplicate coordinate '{}'", c.get_ref()),
                },
                e => e,
            })?);
        }
        let n_generalized = raw.coordinates.generalized.len();
        if n_generalized == 0 && !raw.joints.iter().any(is_free) {
            return Err(self.err(
                0,
                "no generalized coordinates (a body that flies or walks hangs from the ground by a joint of kind = \"free\")",
            ));
        }
        if n_generalized > MAX_COORDINATES {
            return Err(self.err(
                raw.coordinates.generalized[MAX_COORDINATES].span().start,
                format!(
                    "{n_generalized} generalized coordinates: more than the limit of {MAX_COORDINATES} (the derivation's time and memory grow steeply with them: a 64-link spatial chain takes some 13 s and 1.3 GB)"
                ),
            ));
        }
        if raw.bodies.len() > MAX_BODIES {
            return Err(self.err(
                0,
                format!(
                    "{} bodies: more than the limit of {MAX_BODIES}",
                    raw.bodies.len()
                ),
            ));
        }
        let mut inputs = Vec::new();
        for i in &raw.inputs {
            inputs.push(self.name(i, "input", seen)?);
        }
        let model = Model {
            file: self.path.to_path_buf(),
            source: self.text[..self.own].to_string(),
            imports: Vec::new(),
            name: raw.name.get_ref().clone(),
            title: raw
                .title
                .clone()
                .unwrap_or_else(|| raw.name.get_ref().clone()),
            chapter: raw.chapter,
            params,
            coords,
            n_generalized,
            inputs,
            gravity: [
                Ast::Num(crate::ir::Rational::ZERO),
                Ast::Num(crate::ir::Rational::ZERO),
                Ast::Num(crate::ir::Rational::ZERO),
            ],
            constraints: Vec::new(),
            frames: Vec::new(),
            bodies: Vec::new(),
            forces: None,
            joints: Vec::new(),
            transformations: None,
            printed: raw.printed.clone(),
            derived: Vec::new(),
            wheels: Vec::new(),
            loops: Vec::new(),
            dependent: Vec::new(),
            dependent_speeds: Vec::new(),
            joint_loads: Vec::new(),
            frames_out: Vec::new(),
            free: Vec::new(),
            form: match &raw.derivation {
                None => None,
                Some(f) => Some(match f.get_ref().as_str() {
                    "expanded" => crate::Form::Expanded,
                    "structured" => crate::Form::Structured,
                    other => {
                        return Err(self.err(
                            f.span().start,
                            format!(
                                "derivation = \"{other}\": choose \"expanded\" or \"structured\""
                            ),
                        ))
                    }
                }),
            },
        };
        if !model
            .name
            .chars()
            .all(|c| c.is_ascii_lowercase() || c == '_' || c.is_ascii_digit())
            || !model.name.starts_with(|c: char| c.is_ascii_lowercase())
        {
            return Err(self.err(
                raw.name.span().start,
                format!(
                    "model name '{}' must be a snake_case identifier starting with a letter",
                    model.name
                ),
            ));
        }
        if let Some(lang) = reserved_in(&model.name) {
            return Err(self.err(
                raw.name.span().start,
                format!("model name '{}' is a keyword of {lang}", model.name),
            ));
        }
        if model.name.ends_with("_f32") {
            return Err(self.err(
                raw.name.span().start,
                format!(
                    "model name '{}' ends in _f32, which names the single-precision twin of model '{}'",
                    model.name,
                    model.name.trim_end_matches("_f32")
                ),
            ));
        }
        Ok(model)
    }

    /// The free joints (`kind = "free"`), before the frames that may name their bodies: each
    /// gets six local coordinates (first among the coordinates, named after its speeds) and a
    /// frame named after its body, `Free(k)` from the ground. What a free joint cannot have
    /// (a parent body, `at`, an axis, springs) is refused here.
    fn free_joints(
        &self,
        model: &mut Model,
        raw: &RawModel,
        seen: &mut HashSet<String>,
    ) -> Result<(), Error> {
        let mut local = Vec::new();
        for j in raw.joints.iter().filter(|j| is_free(j)) {
            let name = j.name.get_ref();
            let at = j.name.span().start;
            // Where its pose is measured from: `at`, else its parent body's frame (a body a
            // free joint places has its body's name as frame), else the ground.
            let anchor = match (&j.at, j.parent.get_ref().as_str()) {
                (Some(a), _) => Some((a.get_ref().clone(), a.span().start)),
                (None, "ground") => None,
                (None, parent) => {
                    let body = raw.bodies.iter().find(|b| b.name.get_ref() == parent);
                    let frame = match body.map(|b| &b.frame) {
                        Some(Some(f)) => f.get_ref().clone(),
                        Some(None) => parent.to_string(),
                        None => {
                            return Err(self.err(
                                j.parent.span().start,
                                format!("unknown body '{parent}' (or \"ground\")"),
                            ))
                        }
                    };
                    Some((frame, j.parent.span().start))
                }
            };
            let refused = [
                ("axis", j.axis.as_ref().map(|s| s.span().start)),
                ("forces", j.forces.as_ref().map(|s| s.span().start)),
                ("moments", j.moments.first().map(|s| s.span().start)),
                ("stiffness", j.stiffness.as_ref().map(|s| s.span().start)),
                ("damping", j.damping.as_ref().map(|s| s.span().start)),
                ("rest", j.rest.as_ref().map(|s| s.span().start)),
                ("drive", j.drive.as_ref().map(|s| s.span().start)),
            ];
            if let Some((key, Some(pos))) = refused.iter().find(|(_, p)| p.is_some()) {
                return Err(self.err(
                    *pos,
                    format!("joint '{name}': a free joint takes no '{key}' (it places its body, transmits nothing, and is driven by [[loads]])"),
                ));
            }
            if !raw.wheels.is_empty() || !raw.loops.is_empty() || !raw.constraints.is_empty() {
                return Err(self.err(
                    at,
                    format!("joint '{name}': free joints with [[wheels]], [[loops]] or [[constraints]] are not supported yet"),
                ));
            }
            for c in FREE_POSE {
                self.name(
                    &Spanned::new(at..at, format!("{name}_{c}")),
                    "free joint coordinate",
                    seen,
                )?;
            }
            let first = local.len();
            for c in FREE_SPEEDS {
                local.push(self.name(
                    &Spanned::new(at..at, format!("{name}_{c}")),
                    "free joint speed",
                    seen,
                )?);
            }
            let k = model.free.len();
            let frame = match anchor {
                // From the ground: first among the frames.
                None => {
                    model.frames.push(Frame {
                        name: j.child.get_ref().clone(),
                        factors: vec![Factor::Free(k)],
                        thesis: String::new(),
                    });
                    model.frames.len() - 1
                }
                // From a frame: right after it (`Loader::place_anchored`).
                Some((frame, pos)) => {
                    self.anchored.borrow_mut().push(Anchored {
                        free: k,
                        from: frame,
                        at: pos,
                        body: j.child.get_ref().clone(),
                    });
                    usize::MAX
                }
            };
            model.free.push(Free {
                name: name.clone(),
                body: usize::MAX,
                frame,
                coord: first,
            });
        }
        if model.n_generalized + local.len() > MAX_COORDINATES {
            return Err(self.err(0, format!("{} coordinates with the free joints' six each: more than the limit of {MAX_COORDINATES}", model.n_generalized + local.len())));
        }
        model.n_generalized += local.len();
        local.append(&mut model.coords);
        // Free joints measured from the frames just placed (a free body's free child).
        for f in 0..model.frames.len() {
            let name = model.frames[f].name.clone();
            self.place_anchored(model, &name, &mut HashSet::new())?;
        }
        model.coords = local;
        Ok(())
    }

    /// Rolling constraints written by hand: exactly one per contact coordinate.
    fn constraints(&self, model: &mut Model, raw: &[RawConstraint]) -> Result<(), Error> {
        let n_generalized = model.n_generalized;
        for c in raw {
            let idx = model
                .coords
                .iter()
                .position(|x| x == c.coordinate.get_ref());
            let idx = match idx {
                Some(i) if i >= n_generalized => i,
                _ => {
                    return Err(self.err(
                        c.coordinate.span().start,
                        format!(
                            "constraint coordinate '{}' is not a contact coordinate",
                            c.coordinate.get_ref()
                        ),
                    ))
                }
            };
            if model
                .constraints
                .iter()
                .any(|k: &Constraint| k.coord == idx)
            {
                return Err(self.err(
                    c.coordinate.span().start,
                    "second constraint for the same coordinate",
                ));
            }
            let rate = self.scalar(model, &c.rate, true)?;
            model.constraints.push(Constraint {
                coord: idx,
                rate,
                thesis: c.thesis.clone(),
            });
        }
        if model.constraints.len() != model.coords.len() - n_generalized {
            return Err(self.err(
                0,
                "every contact coordinate needs one [[constraints]] entry",
            ));
        }
        Ok(())
    }

    /// The frames, each a product of transforms and earlier frames.
    fn frames(&self, model: &mut Model, raw: &[RawFrame]) -> Result<(), Error> {
        let mut frame_names: HashSet<String> =
            model.frames.iter().map(|f| f.name.clone()).collect();
        for f in raw {
            let name = self.name(&f.name, "frame", &mut frame_names)?;
            let factors = self.transform(model, &f.transform)?;
            model.frames.push(Frame {
                name: name.clone(),
                factors,
                thesis: f.thesis.clone(),
            });
            self.place_anchored(model, &name, &mut frame_names)?;
        }
        if let Some(a) = self.anchored.borrow().first() {
            return Err(self.err(
                a.at,
                format!(
                    "joint '{}': its pose is measured from frame '{}', which is no frame of this file",
                    model.free[a.free].name, a.from
                ),
            ));
        }
        Ok(())
    }

    /// Inserts the frames of the free joints measured from frame `name` right after it (and
    /// those measured from them), each `name · Free(k)`, named after its body.
    fn place_anchored(
        &self,
        model: &mut Model,
        name: &str,
        frame_names: &mut HashSet<String>,
    ) -> Result<(), Error> {
        let ready: Vec<Anchored> = {
            let mut list = self.anchored.borrow_mut();
            let (now, later): (Vec<_>, Vec<_>) = list.drain(..).partition(|a| a.from == name);
            *list = later;
            now
        };
        let Some(anchor) = model.frames.iter().position(|f| f.name == name) else {
            return Ok(());
        };
        for Anchored {
            free: k,
            at: pos,
            body,
            ..
        } in ready
        {
            if model.frames.iter().any(|f| f.name == body) {
                return Err(self.err(pos, format!("frame '{body}' is written twice (a free joint's frame is named after its body)")));
            }
            frame_names.insert(body.clone());
            model.frames.push(Frame {
                name: body.clone(),
                factors: vec![Factor::Frame(anchor), Factor::Free(k)],
                thesis: String::new(),
            });
            model.free[k].frame = model.frames.len() - 1;
            self.place_anchored(model, &body, frame_names)?;
        }
        Ok(())
    }

    /// The bodies, in order.
    fn bodies(&self, model: &mut Model, raw: &[RawBody]) -> Result<(), Error> {
        let mut names = HashSet::new();
        for b in raw {
            let body = self.body(model, b, &mut names)?;
            model.bodies.push(body);
        }
        Ok(())
    }

    /// A 3-vector of parameter expressions (a centre of mass, a point): refused where a
    /// component depends on the state.
    fn constant_vector(
        &self,
        model: &Model,
        v: &Spanned<Vec<Spanned<Expr>>>,
        what: &str,
    ) -> Result<[Ast; 3], Error> {
        let a = self.vector(model, v, what, false)?;
        for (c, s) in a.iter().zip(v.get_ref()) {
            if eval_constant(model, c).is_none() {
                return Err(self.err(text_at(s), format!("{what} must depend on parameters only")));
            }
        }
        Ok(a)
    }

    /// The `[[loads]]` entries, each added to its body's torque and force: the force at the
    /// centre of mass plus the couple `(p − c) × F` of its point `p`.
    fn loads(&self, model: &mut Model, raw: &[RawLoad]) -> Result<(), Error> {
        for load in raw {
            let name = load.body.get_ref();
            let Some(b) = model.bodies.iter().position(|b| &b.name == name) else {
                return Err(self.err(
                    load.body.span().start,
                    format!(
                        "load on '{name}', which is no body (bodies: {})",
                        model
                            .bodies
                            .iter()
                            .map(|b| b.name.as_str())
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                ));
            };
            let zero = || Ast::Num(crate::ir::Rational::ZERO);
            let torque = match &load.torque {
                Some(t) => self.vector(model, t, "torque", true)?,
                None => std::array::from_fn(|_| zero()),
            };
            let force = match &load.force {
                Some(f) => self.vector(model, f, "force", true)?,
                None => std::array::from_fn(|_| zero()),
            };
            let world = match &load.axes {
                None => false,
                Some(a) => match a.get_ref().as_str() {
                    "body" => false,
                    "world" => true,
                    other => {
                        return Err(self.err(
                            a.span().start,
                            format!("in = \"{other}\": a load's axes are \"body\" or \"world\""),
                        ))
                    }
                },
            };
            if world {
                if model.form == Some(crate::Form::Expanded) {
                    return Err(self.err(
                        load.body.span().start,
                        "a load in ground axes (in = \"world\") derives in structured form: derivation = \"structured\"",
                    ));
                }
                let at = match &load.force_at {
                    None => None,
                    Some(p) => {
                        if load.force.is_none() {
                            return Err(self.err(p.span().start, "force_at without a force"));
                        }
                        Some(self.constant_vector(model, p, "force_at")?)
                    }
                };
                model.bodies[b]
                    .world_loads
                    .push(WorldLoad { force, torque, at });
                continue;
            }
            let moment = match &load.force_at {
                None => std::array::from_fn(|_| zero()),
                Some(p) => {
                    if load.force.is_none() {
                        return Err(self.err(p.span().start, "force_at without a force"));
                    }
                    let at = self.constant_vector(model, p, "force_at")?;
                    couple(&at, model.bodies[b].com.as_ref(), &force)
                }
            };
            let body = &mut model.bodies[b];
            let add = |a: &Ast, b: &Ast| Ast::Add(Box::new(a.clone()), Box::new(b.clone()));
            body.torque =
                std::array::from_fn(|i| add(&add(&body.torque[i], &torque[i]), &moment[i]));
            body.force = std::array::from_fn(|i| add(&body.force[i], &force[i]));
        }
        Ok(())
    }

    /// One body: its frame, mass and inertia (positive, or a literal 0), centre of mass and
    /// products (parameters only, positive definite at the defaults), declared rates, loads
    /// (a force at a point as the force and its couple), Euler labels, rotor and shape.
    fn body(
        &self,
        model: &mut Model,
        b: &RawBody,
        names: &mut HashSet<String>,
    ) -> Result<Body, Error> {
        let name = self.name(&b.name, "body", names)?;
        let placed = model
            .free
            .iter()
            .position(|f| model.frames[f.frame].name == name);
        let frame = match (&b.frame, placed) {
            (Some(f), Some(_)) => {
                return Err(self.err(
                    f.span().start,
                    format!("body '{name}' is placed by its free joint: it takes no frame"),
                ))
            }
            // A free joint's frame is named after its body (and stands first).
            (None, Some(k)) => model.free[k].frame,
            (None, None) => {
                return Err(self.err(
                    b.name.span().start,
                    format!(
                    "body '{name}' needs a frame (or a free joint, kind = \"free\", to place it)"
                ),
                ))
            }
            (Some(f), None) => model
                .frames
                .iter()
                .position(|fr| &fr.name == f.get_ref())
                .ok_or_else(|| {
                    self.err(f.span().start, format!("unknown frame '{}'", f.get_ref()))
                })?,
        };
        let mass = self.scalar(model, &b.mass, false)?;
        let inertia = match &b.inertia {
            Some(v) => self.vector(model, v, "inertia", false)?,
            None => std::array::from_fn(|_| Ast::Num(crate::ir::Rational::ZERO)),
        };
        // A literal 0 mass is a massless link (a frame between joints, as URDF files
        // write a spherical joint): no inertia, no centre, no products either.
        if mass.is_zero() {
            let nothing = inertia.iter().all(|a| a.is_zero())
                && b.com.is_none()
                && b.products.is_none()
                && b.spin.is_none();
            if !nothing {
                return Err(self.err(
                    text_at(&b.mass),
                    format!("body '{name}' has mass 0: a massless body has no inertia, centre of mass, products or rotor either"),
                ));
            }
        } else {
            self.positive(model, &mass, &b.mass, "mass")?;
        }
        // A literal 0 is a point or line mass about that axis (URDF files have them); any
        // other moment of inertia must be positive.
        for (a, s) in inertia
            .iter()
            .zip(b.inertia.iter().flat_map(|v| v.get_ref()))
        {
            if !a.is_zero() {
                self.positive(model, a, s, "inertia")?;
            }
        }
        let constant = |what: &str, v| self.constant_vector(model, v, what);
        let com = match &b.com {
            Some(v) => Some(constant("com (centre of mass)", v)?),
            None => None,
        };
        let products = match &b.products {
            Some(v) => {
                if b.spin.is_some() {
                    return Err(self.err(
                        v.span().start,
                        "a rotor (`spin`) must be symmetric about its axis: no products of inertia",
                    ));
                }
                let p = constant("products of inertia", v)?;
                // Positive definite at the defaults (Sylvester's criterion).
                let val = |a: &Ast| eval_constant(model, a).unwrap_or(f64::NAN);
                let (xx, yy, zz) = (val(&inertia[0]), val(&inertia[1]), val(&inertia[2]));
                let (xy, xz, yz) = (val(&p[0]), val(&p[1]), val(&p[2]));
                let minor2 = xx * yy - xy * xy;
                let det =
                    xx * (yy * zz - yz * yz) - xy * (xy * zz - yz * xz) + xz * (xy * yz - yy * xz);
                let scale = xx.abs().max(yy.abs()).max(zz.abs());
                let tiny = 1e-12 * scale * scale;
                if !(minor2 > 0.0 && det > 0.0) && minor2 >= -tiny && det >= -tiny * scale {
                    self.semidefinite
                        .borrow_mut()
                        .push((name.clone(), v.span().start));
                } else if !(minor2 > 0.0 && det > 0.0) {
                    return Err(self.err(
                        v.span().start,
                        format!("the inertia matrix of body '{name}' is not positive definite with the default parameter values"),
                    ));
                }
                Some(p)
            }
            None => None,
        };
        let omega = match &b.angular_velocity {
            Some(v) => Some(self.declared(model, v, "angular_velocity")?),
            None => None,
        };
        let frame_omega = match &b.frame_angular_velocity {
            Some(v) => Some(self.declared(model, v, "frame_angular_velocity")?),
            None => None,
        };
        let torque = match &b.torque {
            Some(t) => self.vector(model, t, "torque", true)?,
            None => std::array::from_fn(|_| Ast::Num(crate::ir::Rational::ZERO)),
        };
        let force = match &b.force {
            Some(t) => self.vector(model, t, "force", true)?,
            None => std::array::from_fn(|_| Ast::Num(crate::ir::Rational::ZERO)),
        };
        // A force at a point is the same force at the centre plus the couple r × F
        // (r from the centre to the point, body axes): both methods then take it as such.
        let torque = match &b.force_at {
            None => torque,
            Some(p) => {
                if b.force.is_none() {
                    return Err(self.err(p.span().start, "force_at without a force"));
                }
                let at = constant("force_at", p)?;
                let couple = couple(&at, com.as_ref(), &force);
                std::array::from_fn(|i| {
                    Ast::Add(Box::new(torque[i].clone()), Box::new(couple[i].clone()))
                })
            }
        };
        let euler = match &b.euler {
            None => ["X", "Y", "Z"].map(|a| format!("{name}.{a}")),
            Some(v) if v.get_ref().len() == 3 => {
                let l = v.get_ref();
                [0, 1, 2].map(|i| l[i].get_ref().clone())
            }
            Some(v) => {
                return Err(self.err(
                    v.span().start,
                    "euler needs 3 labels (the equations about X, Y, Z)",
                ))
            }
        };
        let spin = match &b.spin {
            None => None,
            Some(sp) => Some(self.spin(model, sp)?),
        };
        let shape = match &b.shape {
            None => None,
            Some(s) => Some(self.shape(model, s)?),
        };
        let shape_center = match b.shape.as_ref().and_then(|s| s.get_ref().center.as_ref()) {
            None => None,
            Some(c) => Some(constant("shape center", c)?),
        };
        Ok(Body {
            name,
            frame,
            mass,
            inertia,
            products,
            com,
            omega,
            frame_omega,
            torque,
            force,
            world_loads: Vec::new(),
            euler,
            spin,
            shape,
            shape_center,
            thesis: b.thesis.clone(),
        })
    }

    /// The generalized forces a file declares, one per generalized coordinate.
    fn generalized_forces(
        &self,
        model: &Model,
        gf: &indexmap::IndexMap<String, Spanned<Expr>>,
    ) -> Result<Declared<Vec<Ast>>, Error> {
        let n_generalized = model.n_generalized;
        let section = self.section("generalized_forces");
        let mut forces = Vec::new();
        let mut at = Vec::new();
        for (key, _) in gf {
            if !model.coords[..n_generalized].contains(key) {
                return Err(self.err(
                    section,
                    format!("generalized force for '{key}', which is not a generalized coordinate"),
                ));
            }
        }
        for q in &model.coords[..n_generalized] {
            let s = gf
                .get(q)
                .ok_or_else(|| self.err(section, format!("missing generalized force for '{q}'")))?;
            forces.push(self.scalar(model, s, true)?);
            at.push(self.position(text_at(s)));
        }
        Ok(Declared { value: forces, at })
    }

    /// The joints' springs, dampers and drives: each acts on the one generalized coordinate whose
    /// change turns (or slides) the joint, and that coordinate must be the joint's angle (or
    /// travel) itself — turning it by δ turns the child by δ relative to the parent — so that
    /// `−k (q − rest) − c q̇` is the torque (force) pair's virtual power. Checked at a random
    /// configuration with the default parameters.
    fn joint_loads(&self, model: &Model, raw: &[RawJoint]) -> Result<Vec<JointLoad>, Error> {
        let mut out = Vec::new();
        // Every frame at one random configuration and at each coordinate stepped from it,
        // evaluated once for all the joints (`None` where the frames cannot be evaluated).
        let step = 0.3;
        let mut sampled: Option<Option<Vec<Vec<crate::pose::Pose>>>> = None;
        for (ji, (joint, rj)) in model.joints.iter().zip(raw).enumerate() {
            let Some(key) = rj
                .stiffness
                .as_ref()
                .or(rj.damping.as_ref())
                .or(rj.drive.as_ref())
            else {
                if let Some(r) = &rj.rest {
                    return Err(self.err(
                        r.span().start,
                        format!("joint '{}': rest without stiffness", joint.name),
                    ));
                }
                continue;
            };
            let value = |s: &Option<Spanned<Expr>>, what: &str| -> Result<Ast, Error> {
                let Some(s) = s else {
                    return Ok(Ast::Num(crate::ir::Rational::integer(0)));
                };
                let a = self.scalar(model, s, false)?;
                if !params_only(model, &a) {
                    return Err(self.err(
                        text_at(s),
                        format!(
                            "joint '{}': {what} must depend on parameters only",
                            joint.name
                        ),
                    ));
                }
                Ok(a)
            };
            let stiffness = value(&rj.stiffness, "stiffness")?;
            let damping = value(&rj.damping, "damping")?;
            let rest = value(&rj.rest, "rest")?;
            let drive = match &rj.drive {
                None => Ast::Num(crate::ir::Rational::integer(0)),
                Some(s) => self.scalar(model, s, true)?,
            };
            let at = key.span().start;
            let Some(params) = model.with_derived(&model.default_values()) else {
                return Err(self.err(at, "a square root of the default parameters is not real"));
            };
            let frames = sampled.get_or_insert_with(|| {
                let mut sampler = crate::sample::Sampler::new(0x9e37_79b9_7f4a_7c15);
                let c0: Vec<f64> = (0..model.coords.len())
                    .map(|_| sampler.uniform(-0.5, 0.5))
                    .collect();
                (0..=model.n())
                    .map(|i| {
                        let mut c = c0.clone();
                        if i < model.n() {
                            c[i] += step;
                        }
                        let at = crate::pose::At {
                            params: &params,
                            coords: &c,
                            poses: &[],
                        };
                        crate::pose::frames(model, &at)
                    })
                    .collect()
            });
            let undefined = || {
                self.err(
                    at,
                    format!(
                        "joint '{}': its frames cannot be evaluated at a random configuration",
                        joint.name
                    ),
                )
            };
            let frames = frames.as_ref().ok_or_else(undefined)?;
            let pose = |f: &[crate::pose::Pose]| relative_pose(model, f, joint.parent, joint.child);
            // The last entry is the configuration itself, entry i has coordinate i stepped.
            let (r0, o0) = pose(&frames[model.n()]);
            let mut movers = Vec::new();
            for (i, f) in frames[..model.n()].iter().enumerate() {
                let (r, o) = pose(f);
                let (turn, slide) = change(&r0, &o0, &r, &o);
                if turn > 1e-9 || slide > 1e-9 {
                    movers.push((i, turn, slide));
                }
            }
            let name = &joint.name;
            let (coord, turn, slide) = match movers.as_slice() {
                [one] => *one,
                [] => {
                    return Err(self.err(
                        at,
                        format!("joint '{name}': a spring, damper or drive needs a joint that a coordinate turns or slides; its frames let no coordinate move it"),
                    ))
                }
                many => {
                    let names: Vec<&str> =
                        many.iter().map(|m| model.coords[m.0].as_str()).collect();
                    return Err(self.err(
                        at,
                        format!(
                            "joint '{name}': a spring, damper or drive acts on the one coordinate that moves the joint, but {} move it (write the torques instead)",
                            names.join(", ")
                        ),
                    ));
                }
            };
            // Revolute: the child turns by the coordinate's change; prismatic: it slides by it
            // without turning.
            let moved = if turn > 1e-9 { turn } else { slide };
            if (moved - step).abs() > 1e-9 {
                return Err(self.err(
                    at,
                    format!(
                        "joint '{name}': coordinate '{}' {} the joint by {:.6} per unit; a spring, damper or drive needs the joint's angle or travel itself as the coordinate (write the torques instead)",
                        model.coords[coord],
                        if turn > 1e-9 { "turns" } else { "slides" },
                        moved / step
                    ),
                ));
            }
            out.push(JointLoad {
                joint: ji,
                coord,
                stiffness,
                rest,
                damping,
                drive,
            });
        }
        Ok(out)
    }

    /// A joint between two bodies acts at a point fixed in both (a hinge's point on its
    /// axis): its `at` frame's origin must keep its place in the parent's and in the child's
    /// frame as the coordinates move (checked numerically at a few random configurations and
    /// the default parameters). Otherwise the Newton–Euler bookkeeping is wrong and the methods
    /// would disagree far from the cause; the error names the joint where it is written.
    fn check_joint_points(&self, model: &Model, raw: &[RawJoint]) -> Result<(), Error> {
        let Some(params) = model.with_derived(&model.default_values()) else {
            return Ok(());
        };
        let mut sampler = crate::sample::Sampler::new(0x2545_f491_4f6c_dd1d);
        let mut samples = Vec::new();
        for _ in 0..3 {
            let coords: Vec<f64> = (0..model.coords.len())
                .map(|_| sampler.uniform(-0.5, 0.5))
                .collect();
            let at = crate::pose::At {
                params: &params,
                coords: &coords,
                poses: &[],
            };
            match crate::pose::frames(model, &at) {
                Some(f) => samples.push(f),
                None => return Ok(()),
            }
        }
        // The origin of frame `p` in the axes of frame `b`: Rᵀ (o_p − o_b).
        let local = |f: &[crate::pose::Pose], p: usize, b: usize| -> [f64; 3] {
            let d: [f64; 3] = std::array::from_fn(|i| f[p].origin[i] - f[b].origin[i]);
            std::array::from_fn(|j| (0..3).map(|i| f[b].rotation[i][j] * d[i]).sum())
        };
        let relative = |f: &[crate::pose::Pose], parent: Option<usize>, child: usize| {
            relative_pose(model, f, parent, child)
        };
        let rolling = model.rolling_ground_joint();
        for (ji, (joint, rj)) in model.joints.iter().zip(raw).enumerate() {
            if is_free(rj) {
                continue;
            }
            // What the frames let the child do relative to the parent.
            let (r0, o0) = relative(&samples[0], joint.parent, joint.child);
            let (mut turns, mut slides) = (false, false);
            for s in &samples[1..] {
                let (r, o) = relative(s, joint.parent, joint.child);
                let dr = (0..9)
                    .map(|k| (r[k / 3][k % 3] - r0[k / 3][k % 3]).abs())
                    .fold(0.0, f64::max);
                let scale = 1.0 + o0.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                let dox = (0..3).map(|i| (o[i] - o0[i]).abs()).fold(0.0, f64::max);
                turns |= dr > 1e-9;
                slides |= dox > 1e-9 * scale;
            }
            // A rotor (`spin`) turns in its frame.
            turns |= model.bodies[joint.child].spin.is_some();
            let derived = if turns {
                "revolute"
            } else if slides {
                "prismatic"
            } else {
                "fixed"
            };
            if let Some(k) = &rj.kind {
                let written = k.get_ref().as_str();
                if !["revolute", "prismatic", "fixed"].contains(&written) {
                    return Err(self.err(
                        k.span().start,
                        format!(
                            "joint '{}': kind '{written}' (revolute, prismatic or fixed)",
                            joint.name
                        ),
                    ));
                }
                // A rolling contact (to the ground) turns and moves: not one of the three.
                if written != derived && rolling != Some(ji) {
                    return Err(self.err(
                        k.span().start,
                        format!(
                            "joint '{}' is written kind = \"{written}\", but its frames let '{}' {} relative to its parent",
                            joint.name,
                            model.bodies[joint.child].name,
                            match derived {
                                "revolute" => "turn (revolute)",
                                "prismatic" => "slide without turning (prismatic)",
                                _ => "neither turn nor slide (fixed)",
                            }
                        ),
                    ));
                }
            }
            // Where the joint's point must stay fixed: in the parent and the child (a
            // slider's, in the child only: it moves along the parent). On the ground of a
            // fixed-base model, in the ground (with contact coordinates the ground joint is
            // the contact's, at a point they place).
            let body = |who: &str, b: usize| {
                (
                    format!("its {who} '{}'", model.bodies[b].name),
                    Some(model.bodies[b].frame),
                )
            };
            let fixed_in: Vec<(String, Option<usize>)> = match joint.parent {
                None => {
                    let contact = model.coords.len() > model.n_generalized;
                    if contact || rolling == Some(ji) || derived == "prismatic" {
                        continue;
                    }
                    vec![("the ground".to_string(), None)]
                }
                Some(_) if derived == "prismatic" => vec![body("child", joint.child)],
                Some(parent) => vec![body("parent", parent), body("child", joint.child)],
            };
            // The point in the axes of `frame` (the ground's: None).
            let point = |f: &[crate::pose::Pose], frame: Option<usize>| match frame {
                None => f[joint.at].origin,
                Some(b) => local(f, joint.at, b),
            };
            for (what, frame) in &fixed_in {
                let first = point(&samples[0], *frame);
                for s in &samples[1..] {
                    let other = point(s, *frame);
                    let moved = (0..3)
                        .map(|i| (other[i] - first[i]).abs())
                        .fold(0.0, f64::max);
                    let scale = 1.0 + first.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                    if moved > 1e-9 * scale {
                        return Err(self.err(
                            rj.at.as_ref().map_or(0, |a| a.span().start),
                            format!(
                                "joint '{}': its point (the origin of frame '{}') moves relative to {what} (by {moved:.3} at random configurations): a joint acts at a point fixed in both bodies, e.g. on a hinge's axis",
                                joint.name,
                                model.frames[joint.at].name,
                            ),
                        ));
                    }
                }
            }
        }
        Ok(())
    }

    /// Where a top-level section is written (the line of its header or key), for errors
    /// about the section as a whole.
    fn section(&self, name: &str) -> usize {
        let mut at = 0;
        for line in self.text.split_inclusive('\n') {
            let l = line.trim_start();
            if l.strip_prefix('[')
                .unwrap_or(l)
                .trim_start()
                .starts_with(name)
            {
                return at + (line.len() - l.len());
            }
            at += line.len();
        }
        0
    }

    fn position(&self, offset: usize) -> Position {
        let (line, column) = match self.written {
            Some((_, start)) if offset >= start => {
                crate::error::line_col(&self.text[start..], offset - start)
            }
            _ => crate::error::line_col(&self.text[..self.own], offset),
        };
        Position { line, column }
    }

    /// A written 3-vector that is also derived: the value and where each component stands.
    fn declared(
        &self,
        model: &Model,
        v: &Spanned<Vec<Spanned<Expr>>>,
        what: &str,
    ) -> Result<Declared<[Ast; 3]>, Error> {
        let value = self.vector(model, v, what, true)?;
        let at = v
            .get_ref()
            .iter()
            .map(|s| self.position(text_at(s)))
            .collect();
        Ok(Declared { value, at })
    }

    /// `[[wheels]]` and the dependent coordinates and speeds their constraints fix.
    /// The loop-closing joints: two bodies (or a body and the ground) and their points.
    fn loops(
        &self,
        model: &mut Model,
        raw: &[RawLoop],
        seen: &mut HashSet<String>,
    ) -> Result<(), Error> {
        for l in raw {
            let name = self.name(&l.name, "loop", seen)?;
            let kind = match l.kind.as_ref().map(|k| (k, k.get_ref().as_str())) {
                None | Some((_, "point")) => {
                    if let Some(a) = &l.axis {
                        return Err(self.err(
                            a.span().start,
                            format!("loop '{name}': an axis is for kind = \"hinge\" or \"slider\""),
                        ));
                    }
                    LoopKind::Point
                }
                Some((k, which @ ("hinge" | "slider"))) => match &l.axis {
                    Some(a) => {
                        let axis = self.axis(a, "axis")?;
                        match which {
                            "hinge" => LoopKind::Hinge(axis),
                            _ => LoopKind::Slider(axis),
                        }
                    }
                    None => {
                        return Err(self.err(
                            k.span().start,
                            format!("loop '{name}': a {which} needs `axis` (X, Y or Z of both bodies' frames)"),
                        ))
                    }
                },
                Some((k, other)) => {
                    return Err(self.err(
                        k.span().start,
                        format!(
                            "loop '{name}': kind '{other}' is not known (\"point\": the two points coincide; \"hinge\": and an axis stays parallel; \"slider\": the points on a line along an axis, the frames aligned)"
                        ),
                    ))
                }
            };
            if model.coords.len() > model.n() {
                return Err(self.err(
                    l.name.span().start,
                    format!(
                        "loop '{name}': a model with contact coordinates cannot close loops yet"
                    ),
                ));
            }
            let body = |b: &Spanned<String>| -> Result<Option<usize>, Error> {
                if b.get_ref() == "ground" {
                    return Ok(None);
                }
                model
                    .bodies
                    .iter()
                    .position(|x| &x.name == b.get_ref())
                    .map(Some)
                    .ok_or_else(|| {
                        self.err(
                            b.span().start,
                            format!("loop '{name}': unknown body '{}'", b.get_ref()),
                        )
                    })
            };
            let (a, b) = (body(&l.a)?, body(&l.b)?);
            if a == b {
                return Err(self.err(
                    l.b.span().start,
                    format!("loop '{name}': `a` and `b` are the same body"),
                ));
            }
            let zero = || std::array::from_fn(|_| Ast::Num(crate::ir::Rational::integer(0)));
            let point = |p: &Option<Spanned<Vec<Spanned<Expr>>>>, key: &str| match p {
                Some(p) => self.constant_vector(model, p, key),
                None => Ok(zero()),
            };
            let (a_at, b_at) = (point(&l.a_at, "a_at")?, point(&l.b_at, "b_at")?);
            model.loops.push(Loop {
                name,
                a,
                a_at,
                b,
                b_at,
                kind,
            });
        }
        Ok(())
    }

    fn wheels(
        &self,
        model: &mut Model,
        wheels: &[RawWheel],
        coordinates: &RawCoordinates,
    ) -> Result<(), Error> {
        for w in wheels {
            let body = model
                .bodies
                .iter()
                .position(|b| &b.name == w.body.get_ref())
                .ok_or_else(|| {
                    self.err(
                        w.body.span().start,
                        format!("unknown body '{}'", w.body.get_ref()),
                    )
                })?;
            let axle = self.axis(&w.axle, "axle")?;
            let radius = self.scalar(model, &w.radius, false)?;
            if !params_only(model, &radius)
                || eval_constant(model, &radius).is_none_or(|v| v <= 0.0)
            {
                return Err(self.err(
                    w.radius.span().start,
                    "a wheel's radius must be a positive expression of parameters",
                ));
            }
            model.wheels.push(Wheel { body, axle, radius });
        }
        let generalized = |s: &Spanned<String>| -> Result<usize, Error> {
            match model.coords.iter().position(|c| c == s.get_ref()) {
                Some(i) if i < model.n_generalized => Ok(i),
                _ => Err(self.err(
                    s.span().start,
                    format!("'{}' is not a generalized coordinate", s.get_ref()),
                )),
            }
        };
        let dependent = coordinates
            .dependent
            .iter()
            .map(generalized)
            .collect::<Result<Vec<_>, _>>()?;
        let speeds = coordinates
            .dependent_speeds
            .iter()
            .map(generalized)
            .collect::<Result<Vec<_>, _>>()?;
        // Each wheel: one holonomic constraint (its height), three velocity constraints (its
        // contact point at rest).
        let at = |list: &[Spanned<String>]| list.first().map_or(0, |s| s.span().start);
        // A wheel kept on the ground by its frames fixes no coordinate and two speeds: the
        // exact counts are checked where the contact is derived (constrained::ConstraintRows).
        if model.loops.is_empty() && dependent.len() > model.wheels.len() {
            return Err(self.err(
                at(&coordinates.dependent),
                format!(
                    "{} wheel(s) fix {} coordinate(s): `dependent` lists {}",
                    model.wheels.len(),
                    model.wheels.len(),
                    dependent.len()
                ),
            ));
        }
        // A loop fixes as many coordinates as speeds (its independent constraints, counted
        // where they are derived: at most six, a rigid joint's).
        let most = model.wheels.len() + 6 * model.loops.len();
        if !model.loops.is_empty() && dependent.len() > most {
            return Err(self.err(
                at(&coordinates.dependent),
                format!(
                    "{} wheel(s) and {} loop(s) fix at most {most} coordinate(s): `dependent` lists {}",
                    model.wheels.len(),
                    model.loops.len(),
                    dependent.len()
                ),
            ));
        }
        // Each wheel fixes three speeds with its coordinate, or two without (kept on the ground
        // by its frames): 2 per wheel plus one per dependent coordinate.
        let want = 2 * model.wheels.len() + dependent.len();
        // Fewer where some of the wheels' rows are dependent (two on one axle): the exact
        // count, of the independent ones, is checked where they are derived.
        if speeds.len() > want || (model.wheels.len() < 2 && speeds.len() != want) {
            return Err(self.err(
                at(&coordinates.dependent_speeds),
                format!(
                    "{} fix {want} speed(s): `dependent_speeds` lists {}",
                    match model.loops.len() {
                        0 => format!("{} wheel(s)", model.wheels.len()),
                        l => format!(
                            "{} wheel(s) and {l} loop(s) with {} dependent coordinate(s)",
                            model.wheels.len(),
                            dependent.len()
                        ),
                    },
                    speeds.len()
                ),
            ));
        }
        model.dependent = dependent;
        model.dependent_speeds = speeds;
        Ok(())
    }

    fn axis<T: AsRef<str>>(&self, s: &Spanned<T>, what: &str) -> Result<usize, Error> {
        match s.get_ref().as_ref() {
            "X" => Ok(0),
            "Y" => Ok(1),
            "Z" => Ok(2),
            a => Err(self.err(s.span().start, format!("{what} '{a}': expected X, Y or Z"))),
        }
    }

    /// A shape dimension: a parameter expression, positive at the defaults.
    fn dimension(&self, model: &Model, s: &Spanned<Expr>, what: &str) -> Result<Ast, Error> {
        let ast = self.scalar(model, s, false)?;
        match eval_constant(model, &ast) {
            Some(v) if v > 0.0 && v.is_finite() => Ok(ast),
            Some(v) => Err(self.err(
                text_at(s),
                format!("shape {what} \"{}\" must be positive, is {v} with the default parameter values", s.get_ref()),
            )),
            None => Err(self.err(
                text_at(s),
                format!("shape {what} must depend on parameters only"),
            )),
        }
    }

    fn shape(&self, model: &Model, s: &Spanned<RawShape>) -> Result<Shape, Error> {
        let r = s.get_ref();
        let at = s.span().start;
        fn need_of<'a>(
            this: &Loader<'_>,
            at: usize,
            kind: &str,
            f: &'a Option<Spanned<Expr>>,
            what: &str,
        ) -> Result<&'a Spanned<Expr>, Error> {
            f.as_ref()
                .ok_or_else(|| this.err(at, format!("a {kind} shape needs '{what}'")))
        }
        let need = |f, what| need_of(self, at, r.kind.get_ref(), f, what);
        let no = |present: bool, what: &str| {
            if present {
                Err(self.err(
                    at,
                    format!("a {} shape takes no '{what}'", r.kind.get_ref()),
                ))
            } else {
                Ok(())
            }
        };
        match r.kind.get_ref().as_str() {
            "disk" => {
                no(r.length.is_some(), "length")?;
                no(r.size.is_some(), "size")?;
                Ok(Shape::Disk {
                    radius: self.dimension(model, need(&r.radius, "radius")?, "radius")?,
                    thickness: match &r.thickness {
                        Some(t) => Some(self.dimension(model, t, "thickness")?),
                        None => None,
                    },
                    axis: self.axis(need(&r.axis, "axis")?, "shape axis")?,
                })
            }
            "cylinder" => {
                no(r.thickness.is_some(), "thickness")?;
                no(r.size.is_some(), "size")?;
                Ok(Shape::Cylinder {
                    radius: self.dimension(model, need(&r.radius, "radius")?, "radius")?,
                    length: self.dimension(model, need(&r.length, "length")?, "length")?,
                    axis: self.axis(need(&r.axis, "axis")?, "shape axis")?,
                })
            }
            "sphere" => {
                for (p, w) in [
                    (r.thickness.is_some(), "thickness"),
                    (r.length.is_some(), "length"),
                    (r.axis.is_some(), "axis"),
                    (r.size.is_some(), "size"),
                ] {
                    no(p, w)?;
                }
                Ok(Shape::Sphere {
                    radius: self.dimension(model, need(&r.radius, "radius")?, "radius")?,
                })
            }
            "box" => {
                for (p, w) in [
                    (r.radius.is_some(), "radius"),
                    (r.thickness.is_some(), "thickness"),
                    (r.length.is_some(), "length"),
                    (r.axis.is_some(), "axis"),
                ] {
                    no(p, w)?;
                }
                let size = r
                    .size
                    .as_ref()
                    .ok_or_else(|| self.err(at, "a box shape needs 'size'"))?;
                let items = size.get_ref();
                if items.len() != 3 {
                    return Err(self.err(
                        size.span().start,
                        format!("size needs 3 edges (X, Y, Z), found {}", items.len()),
                    ));
                }
                Ok(Shape::Box {
                    size: [
                        self.dimension(model, &items[0], "size")?,
                        self.dimension(model, &items[1], "size")?,
                        self.dimension(model, &items[2], "size")?,
                    ],
                })
            }
            k => Err(self.err(
                r.kind.span().start,
                format!("unknown shape kind '{k}' (expected disk, cylinder, box or sphere)"),
            )),
        }
    }

    fn spin(&self, model: &Model, sp: &RawSpin) -> Result<Spin, Error> {
        let coord = match model.lookup(sp.coordinate.get_ref()) {
            Some(Symbol::Coord(i)) if i < model.n_generalized => i,
            _ => {
                return Err(self.err(
                    sp.coordinate.span().start,
                    format!(
                        "spin coordinate '{}' is not a generalized coordinate",
                        sp.coordinate.get_ref()
                    ),
                ))
            }
        };
        let axis = match sp.axis.get_ref().as_str() {
            "X" => 0,
            "Y" => 1,
            "Z" => 2,
            a => {
                return Err(self.err(
                    sp.axis.span().start,
                    format!("spin axis '{a}': expected X, Y or Z"),
                ))
            }
        };
        let housing = match &sp.housing {
            None => None,
            Some(h) => Some(
                h.iter()
                    .map(|v| self.vector(model, v, "housing moment direction", false))
                    .collect::<Result<_, _>>()?,
            ),
        };
        let housing_at = sp
            .housing
            .iter()
            .flatten()
            .map(|v| self.position(v.span().start))
            .collect();
        Ok(Spin {
            coord,
            axis,
            housing,
            housing_at,
        })
    }

    /// Joints: every body hangs from exactly one joint, and following parents reaches the
    /// ground (the bodies form a tree, which makes Newton's equations triangular).
    fn joints(
        &self,
        model: &mut Model,
        raw: &[RawJoint],
        wheel_bodies: &[String],
        seen: &mut HashSet<String>,
    ) -> Result<(), Error> {
        let body = |s: &Spanned<String>| model.bodies.iter().position(|b| &b.name == s.get_ref());
        let mut joint_names = HashSet::new();
        let mut joints = Vec::new();
        for j in raw {
            let name = self.name(&j.name, "joint", &mut joint_names)?;
            let parent = match j.parent.get_ref().as_str() {
                "ground" => None,
                _ => Some(body(&j.parent).ok_or_else(|| {
                    self.err(
                        j.parent.span().start,
                        format!("unknown body '{}' (or \"ground\")", j.parent.get_ref()),
                    )
                })?),
            };
            let child = body(&j.child).ok_or_else(|| {
                self.err(
                    j.child.span().start,
                    format!("unknown body '{}'", j.child.get_ref()),
                )
            })?;
            if is_free(j) {
                let Some(k) = model.free.iter().position(|f| f.name == name) else {
                    return Err(self.err(j.name.span().start, "free joint not registered"));
                };
                if model.bodies[child].frame != model.free[k].frame {
                    return Err(self.err(j.child.span().start, format!("joint '{name}': body '{}' has its own frame; the free joint places it (leave out its frame)", j.child.get_ref())));
                }
                model.free[k].body = child;
                let mut force = |c: &str| {
                    self.name(
                        &Spanned::new(j.name.span(), format!("{name}_{c}")),
                        "reaction force",
                        seen,
                    )
                };
                joints.push(Joint {
                    name: name.clone(),
                    parent,
                    child,
                    at: model.free[k].frame,
                    forces: [force("FX")?, force("FY")?, force("FZ")?],
                    moments: Vec::new(),
                    thesis: j.thesis.clone(),
                });
                continue;
            }
            if joints.iter().any(|k: &Joint| k.child == child) {
                return Err(self.err(
                    j.child.span().start,
                    format!(
                        "body '{}' hangs from two joints (the bodies must form a tree)",
                        j.child.get_ref()
                    ),
                ));
            }
            let Some(j_at) = &j.at else {
                return Err(self.err(
                    j.name.span().start,
                    format!("joint '{name}' needs 'at', the frame at its point"),
                ));
            };
            let at = model
                .frames
                .iter()
                .position(|f| &f.name == j_at.get_ref())
                .ok_or_else(|| {
                    self.err(
                        j_at.span().start,
                        format!("unknown frame '{}'", j_at.get_ref()),
                    )
                })?;
            let forces = match &j.forces {
                Some(forces) => {
                    let f = forces.get_ref();
                    if f.len() != 3 {
                        return Err(self.err(
                            forces.span().start,
                            "forces needs 3 names (the reaction force's components in frame 'at')",
                        ));
                    }
                    [
                        self.name(&f[0], "reaction force", seen)?,
                        self.name(&f[1], "reaction force", seen)?,
                        self.name(&f[2], "reaction force", seen)?,
                    ]
                }
                // Named after the joint, as the URDF import names them.
                None => {
                    let at = j.name.span();
                    let named =
                        |c: &str| Spanned::new(at.clone(), format!("{}_{c}", j.name.get_ref()));
                    [
                        self.name(&named("FX"), "reaction force", seen)?,
                        self.name(&named("FY"), "reaction force", seen)?,
                        self.name(&named("FZ"), "reaction force", seen)?,
                    ]
                }
            };
            let declared: Vec<[Ast; 3]> = j
                .moments
                .iter()
                .map(|v| self.vector(model, v, "reaction moment direction", false))
                .collect::<Result<_, _>>()?;
            let moments = match &j.axis {
                None => declared,
                Some(a) => {
                    // A revolute joint turns freely about its axis: the reaction moments are
                    // along the other two axes of the child's frame.
                    let axis = self.axis(a, "joint axis")?;
                    let unit = |k: usize| {
                        std::array::from_fn(|i| {
                            Ast::Num(crate::ir::Rational::integer(i64::from(i == k)))
                        })
                    };
                    let derived: Vec<[Ast; 3]> = (0..3).filter(|&k| k != axis).map(unit).collect();
                    if !j.moments.is_empty() {
                        let value = |d: &[Ast; 3]| d.each_ref().map(|c| eval_constant(model, c));
                        let same = declared.len() == derived.len()
                            && declared
                                .iter()
                                .zip(&derived)
                                .all(|(d, e)| value(d) == value(e));
                        if !same {
                            let names = ["X", "Y", "Z"];
                            let want: Vec<String> = (0..3)
                                .filter(|&k| k != axis)
                                .map(|k| {
                                    let v: Vec<&str> = (0..3)
                                        .map(|i| if i == k { "\"1\"" } else { "\"0\"" })
                                        .collect();
                                    format!("[{}] ({})", v.join(", "), names[k])
                                })
                                .collect();
                            return Err(self.err(
                                j.moments[0].span().start,
                                format!(
                                    "joint '{name}': the reaction moments of a joint turning about {} are along {} (in that order)",
                                    names[axis],
                                    want.join(" and ")
                                ),
                            ));
                        }
                    }
                    derived
                }
            };
            joints.push(Joint {
                name,
                parent,
                child,
                at,
                forces,
                moments,
                thesis: j.thesis.clone(),
            });
        }
        // A rolling wheel's connection to the ground is its derived contact; a body above a
        // rolling wheel (a URDF robot's root on a moving base) stands on the ground through it.
        let rolls = |b: usize| wheel_bodies.iter().any(|w| w == &model.bodies[b].name);
        let carried_by_wheel = |b: usize| {
            (0..model.bodies.len()).filter(|&w| rolls(w)).any(|w| {
                let mut at = Some(w);
                for _ in 0..=joints.len() {
                    match at {
                        Some(p) if p == b => return true,
                        Some(p) => at = joints.iter().find(|k| k.child == p).and_then(|k| k.parent),
                        None => break,
                    }
                }
                false
            })
        };
        for (b, body) in model.bodies.iter().enumerate() {
            if !rolls(b) && !carried_by_wheel(b) && !joints.iter().any(|j| j.child == b) {
                return Err(self.err(
                    0,
                    format!(
                        "body '{}' hangs from no [[joints]] entry (parent body or \"ground\"; a body that flies or walks hangs from the ground by a joint of kind = \"free\")",
                        body.name
                    ),
                ));
            }
        }
        for (i, j) in joints.iter().enumerate() {
            let mut at = j.parent;
            for _ in 0..=joints.len() {
                match at {
                    None => break,
                    Some(p) => at = joints.iter().find(|k| k.child == p).and_then(|k| k.parent),
                }
            }
            if at.is_some() {
                return Err(self.err(
                    raw[i].parent.span().start,
                    format!(
                        "joint '{}' is part of a loop (the bodies must form a tree)",
                        j.name
                    ),
                ));
            }
        }
        model.joints = joints;
        Ok(())
    }

    fn transformations(
        &self,
        model: &Model,
        t: &indexmap::IndexMap<String, RawRow>,
    ) -> Result<Vec<Row>, Error> {
        let n = model.n_generalized;
        let section = self.section("transformations");
        for key in t.keys() {
            if !model.coords[..n].contains(key) {
                return Err(self.err(
                    section,
                    format!("transformation row '{key}' is not a generalized coordinate"),
                ));
            }
        }
        let mut rows = Vec::new();
        for q in &model.coords[..n] {
            let raw = t.get(q).ok_or_else(|| {
                self.err(section, format!("missing transformation row for '{q}'"))
            })?;
            let mut terms = Vec::new();
            for term in &raw.terms {
                let [label, coefficient] = term.get_ref().as_slice() else {
                    return Err(self.err(
                        term.span().start,
                        "a term is [\"equation label\", \"coefficient\"]",
                    ));
                };
                let found = model.bodies.iter().enumerate().find_map(|(b, body)| {
                    body.euler
                        .iter()
                        .position(|l| l == label.get_ref().as_str())
                        .map(|axis| (b, axis))
                });
                let (b, axis) = found.ok_or_else(|| {
                    self.err(
                        label.span().start,
                        format!(
                            "unknown Euler equation '{}' (labels are set by each body's euler)",
                            label.get_ref()
                        ),
                    )
                })?;
                terms.push((b, axis, self.scalar(model, coefficient, false)?));
            }
            rows.push(Row {
                thesis: raw.thesis.clone(),
                terms,
            });
        }
        Ok(rows)
    }

    /// Parses a scalar expression and checks its names; `rates_ok` allows speeds and inputs.
    fn scalar(&self, model: &Model, s: &Spanned<Expr>, rates_ok: bool) -> Result<Ast, Error> {
        let (ast, base) = self.parse_expr(s)?;
        self.check(model, &ast, base, rates_ok)?;
        Ok(ast)
    }

    fn vector(
        &self,
        model: &Model,
        v: &Spanned<Vec<Spanned<Expr>>>,
        what: &str,
        rates_ok: bool,
    ) -> Result<[Ast; 3], Error> {
        let items = v.get_ref();
        if items.len() != 3 {
            return Err(self.err(
                v.span().start,
                format!("{what} needs 3 components (X, Y, Z), found {}", items.len()),
            ));
        }
        Ok([
            self.scalar(model, &items[0], rates_ok)?,
            self.scalar(model, &items[1], rates_ok)?,
            self.scalar(model, &items[2], rates_ok)?,
        ])
    }

    fn check(&self, model: &Model, ast: &Ast, base: usize, rates_ok: bool) -> Result<(), Error> {
        match ast {
            Ast::Num(_) => Ok(()),
            Ast::Ident(name, off) => match model.lookup(name) {
                Some(Symbol::Accel(_)) if !self.accels_ok => Err(self.err(
                    base + off,
                    format!("'{name}': accelerations are not allowed in a model file"),
                )),
                Some(Symbol::Rate(_) | Symbol::Input(_) | Symbol::Accel(_)) if !rates_ok => Err(self.err(
                    base + off,
                    format!("'{name}' is not allowed here: this expression may use parameters and coordinates only"),
                )),
                Some(_) => Ok(()),
                None => Err(self.err(base + off, format!("unknown symbol '{name}'"))),
            },
            Ast::Neg(a) | Ast::Pow(a, _) => self.check(model, a, base, rates_ok),
            Ast::Add(a, b) | Ast::Sub(a, b) | Ast::Mul(a, b) => {
                self.check(model, a, base, rates_ok)?;
                self.check(model, b, base, rates_ok)
            }
            Ast::Div(a, b) => {
                self.check(model, a, base, rates_ok)?;
                self.divisor(model, b, base)
            }
            Ast::Call(f, args, off) if f == "sin" || f == "cos" => match args.as_slice() {
                [Ast::Ident(c, _)] if matches!(model.lookup(c), Some(Symbol::Coord(_) | Symbol::Param(_))) => Ok(()),
                _ => Err(self.err(base + off, format!("{f}() takes one coordinate or parameter, e.g. {f}(theta)"))),
            },
            Ast::Call(f, args, off) if f == "sqrt" => match args.as_slice() {
                [a] if params_only(model, a) => match eval_constant(model, a) {
                    Some(v) if v > 0.0 => Ok(()),
                    _ => Err(self.err(base + off, "sqrt() of a quantity that is not positive with the default parameter values")),
                },
                _ => Err(self.err(base + off, "sqrt() takes one expression of parameters only (a constant length, say)")),
            },
            Ast::Call(f, _, off) => Err(self.err(base + off, format!("unknown function '{f}' (expected sin, cos or sqrt)"))),
        }
    }

    /// A divisor: a product of non-zero numbers and (powers of) parameters declared positive, so
    /// that nothing divides by zero and the equations stay polynomial in the reciprocals.
    fn divisor(&self, model: &Model, b: &Ast, base: usize) -> Result<(), Error> {
        match b {
            Ast::Num(r) if !r.is_zero() => Ok(()),
            Ast::Num(_) => Err(self.err(base, "division by zero")),
            Ast::Ident(name, off) => match model.lookup(name) {
                Some(Symbol::Param(i)) if model.params[i].positive => Ok(()),
                Some(Symbol::Param(_)) => Err(self.err(
                    base + off,
                    format!("division by parameter '{name}': declare it `positive = true` (a divisor must not be zero)"),
                )),
                _ => Err(self.err(
                    base + off,
                    format!("division by '{name}': only numbers and parameters may divide"),
                )),
            },
            Ast::Mul(x, y) => {
                self.divisor(model, x, base)?;
                self.divisor(model, y, base)
            }
            Ast::Pow(x, _) => self.divisor(model, x, base),
            _ => Err(self.err(base, "division is only allowed by numbers and parameters (and their products and powers)")),
        }
    }

    /// A frame transform: a product of earlier frames, `Trans(a, b, c)` and `RotX/RotY/RotZ(q)`.
    fn transform(&self, model: &Model, s: &Spanned<Expr>) -> Result<Vec<Factor>, Error> {
        let (ast, base) = self.parse_expr(s)?;
        let mut factors = Vec::new();
        self.factors(model, &ast, base, &mut factors)?;
        Ok(factors)
    }

    fn factors(
        &self,
        model: &Model,
        ast: &Ast,
        base: usize,
        out: &mut Vec<Factor>,
    ) -> Result<(), Error> {
        match ast {
            Ast::Mul(a, b) => {
                self.factors(model, a, base, out)?;
                self.factors(model, b, base, out)
            }
            Ast::Ident(name, off) => match model.frames.iter().position(|f| &f.name == name) {
                Some(i) => {
                    out.push(Factor::Frame(i));
                    Ok(())
                }
                None => Err(self.err(base + off, format!("unknown frame '{name}' (frames may only use frames defined above them)"))),
            },
            Ast::Call(f, args, off) => match (f.as_str(), args.as_slice()) {
                ("Trans", [a, b, c]) => {
                    for x in [a, b, c] {
                        self.check(model, x, base, false)?;
                    }
                    out.push(Factor::Trans([a.clone(), b.clone(), c.clone()]));
                    Ok(())
                }
                // Quarter turns, exact: RotX(pi/2), RotX(-pi/2).
                ("RotX" | "RotY" | "RotZ", [arg @ (Ast::Div(..) | Ast::Neg(_))])
                    if quarter_turn(arg).is_some() =>
                {
                    let axis = match f.as_str() {
                        "RotX" => 0,
                        "RotY" => 1,
                        _ => 2,
                    };
                    out.push(Factor::Rot(axis, Angle::Quarter(quarter_turn(arg).unwrap_or(1))));
                    Ok(())
                }
                ("RotX" | "RotY" | "RotZ", [arg @ (Ast::Ident(..) | Ast::Neg(_))]) => {
                    let (q, qoff, negative) = match arg {
                        Ast::Ident(q, qoff) => (q, *qoff, false),
                        Ast::Neg(inner) => match inner.as_ref() {
                            Ast::Ident(q, qoff) => (q, *qoff, true),
                            _ => return Err(self.err(base + off, format!("{f}() takes a coordinate, a parameter or minus a parameter"))),
                        },
                        _ => unreachable!("matched above"),
                    };
                    let axis = match f.as_str() {
                        "RotX" => 0,
                        "RotY" => 1,
                        _ => 2,
                    };
                    let angle = match (model.lookup(q), negative) {
                        (None, false) if q == "pi" => Angle::Quarter(2),
                        (None, true) if q == "pi" => Angle::Quarter(2),
                        (Some(Symbol::Coord(i)), false) => Angle::Coord(i),
                        (Some(Symbol::Coord(i)), true) => {
                            // Minus a coordinate: the rotation conjugated by a half turn about
                            // the next axis, which reverses this one (exact, and nothing
                            // downstream needs to know).
                            let other = (axis + 1) % 3;
                            out.push(Factor::Rot(other, Angle::Quarter(2)));
                            out.push(Factor::Rot(axis, Angle::Coord(i)));
                            out.push(Factor::Rot(other, Angle::Quarter(2)));
                            return Ok(());
                        }
                        (Some(Symbol::Param(i)), false) => Angle::Param(i),
                        (Some(Symbol::Param(i)), true) => Angle::NegParam(i),
                        (Some(_), _) => {
                            return Err(self.err(base + qoff, format!("{f}({}{q}): '{q}' is neither a coordinate nor a parameter (a rotation turns by a coordinate, a constant angle, or minus either)", if negative { "-" } else { "" })))
                        }
                        _ => return Err(self.err(base + qoff, format!("{f}({}{q}): '{q}' is not declared (a rotation turns by a coordinate, a parameter, minus either, or pi)", if negative { "-" } else { "" }))),
                    };
                    out.push(Factor::Rot(axis, angle));
                    Ok(())
                }
                ("Trans", _) => Err(self.err(base + off, "Trans() takes 3 arguments")),
                ("RotX" | "RotY" | "RotZ", _) => Err(self.err(base + off, format!("{f}() takes one coordinate"))),
                _ => Err(self.err(
                    base + off,
                    format!("unknown transform '{f}' (expected Trans, RotX, RotY, RotZ or a frame name)"),
                )),
            },
            _ => Err(self.err(base, "a transform must be a product of Trans(..), RotX/RotY/RotZ(..) and frame names")),
        }
    }

    /// Checks that a mass or inertia is positive at the default parameter values.
    fn positive(
        &self,
        model: &mut Model,
        ast: &Ast,
        s: &Spanned<Expr>,
        what: &str,
    ) -> Result<(), Error> {
        if let Ast::Ident(name, _) = ast {
            if let Some(Symbol::Param(i)) = model.lookup(name) {
                model.params[i].positive = true;
            }
        }
        let v = eval_constant(model, ast);
        match v {
            Some(v) if v > 0.0 && v.is_finite() => Ok(()),
            Some(v) => Err(self.err(
                text_at(s),
                format!(
                    "{what} \"{}\" must be positive, is {v} with the default parameter values",
                    s.get_ref()
                ),
            )),
            None => Err(self.err(text_at(s), format!("{what} must depend on parameters only"))),
        }
    }
}

/// `pi/2` is one quarter turn, `-pi/2` (either way it parses) three.
fn quarter_turn(a: &Ast) -> Option<u8> {
    let pi = |a: &Ast| matches!(a, Ast::Ident(p, _) if p == "pi");
    let two = |a: &Ast| matches!(a, Ast::Num(r) if *r == crate::ir::Rational::integer(2));
    match a {
        Ast::Div(n, d) if two(d) => match n.as_ref() {
            n if pi(n) => Some(1),
            Ast::Neg(inner) if pi(inner) => Some(3),
            _ => None,
        },
        Ast::Neg(inner) => match inner.as_ref() {
            Ast::Div(n, d) if pi(n) && two(d) => Some(3),
            _ => None,
        },
        _ => None,
    }
}

/// The child's frame seen from the parent's (or the ground's): rotation and origin.
fn relative_pose(
    model: &Model,
    f: &[crate::pose::Pose],
    parent: Option<usize>,
    child: usize,
) -> ([[f64; 3]; 3], [f64; 3]) {
    let c = f[model.bodies[child].frame];
    let Some(p) = parent.map(|p| f[model.bodies[p].frame]) else {
        return (c.rotation, c.origin);
    };
    let d: [f64; 3] = std::array::from_fn(|i| c.origin[i] - p.origin[i]);
    let o: [f64; 3] = std::array::from_fn(|j| (0..3).map(|i| p.rotation[i][j] * d[i]).sum());
    let r: [[f64; 3]; 3] = std::array::from_fn(|i| {
        std::array::from_fn(|j| (0..3).map(|k| p.rotation[k][i] * c.rotation[k][j]).sum())
    });
    (r, o)
}

/// How far a relative pose moved: the angle of the rotation between the two (rad) and the
/// distance between the origins.
fn change(r0: &[[f64; 3]; 3], o0: &[f64; 3], r: &[[f64; 3]; 3], o: &[f64; 3]) -> (f64, f64) {
    // D = R0ᵀ R: trace 1 + 2 cos(angle), its skew part sin(angle) times the axis (atan2 is
    // accurate near zero, where acos of the trace alone is not).
    let d: [[f64; 3]; 3] =
        std::array::from_fn(|i| std::array::from_fn(|j| (0..3).map(|k| r0[k][i] * r[k][j]).sum()));
    let cos = (d[0][0] + d[1][1] + d[2][2] - 1.0) / 2.0;
    let sin = [d[2][1] - d[1][2], d[0][2] - d[2][0], d[1][0] - d[0][1]]
        .iter()
        .map(|v| v * v)
        .sum::<f64>()
        .sqrt()
        / 2.0;
    let angle = sin.atan2(cos);
    let distance = (0..3).map(|i| (o[i] - o0[i]).powi(2)).sum::<f64>().sqrt();
    (angle, distance)
}

/// Whether an expression names parameters (and numbers) only.
fn params_only(model: &Model, ast: &Ast) -> bool {
    match ast {
        Ast::Num(_) => true,
        Ast::Ident(n, _) => matches!(model.lookup(n), Some(Symbol::Param(_))),
        Ast::Neg(a) | Ast::Pow(a, _) => params_only(model, a),
        Ast::Add(a, b) | Ast::Sub(a, b) | Ast::Mul(a, b) | Ast::Div(a, b) => {
            params_only(model, a) && params_only(model, b)
        }
        Ast::Call(f, args, _) => {
            matches!(f.as_str(), "sqrt" | "sin" | "cos")
                && args.iter().all(|a| params_only(model, a))
        }
    }
}

/// The radicands of every `sqrt(...)` in the model's expressions, in order of first use.
fn square_roots(model: &Model) -> Vec<Ast> {
    fn walk(ast: &Ast, out: &mut Vec<Ast>) {
        match ast {
            Ast::Num(_) | Ast::Ident(..) => {}
            Ast::Neg(a) | Ast::Pow(a, _) => walk(a, out),
            Ast::Add(a, b) | Ast::Sub(a, b) | Ast::Mul(a, b) | Ast::Div(a, b) => {
                walk(a, out);
                walk(b, out);
            }
            Ast::Call(f, args, _) => {
                for a in args {
                    walk(a, out);
                }
                if f == "sqrt" {
                    if let [a] = args.as_slice() {
                        if !out.iter().any(|r| canonical(r) == canonical(a)) {
                            out.push(a.clone());
                        }
                    }
                }
            }
        }
    }
    let mut out = Vec::new();
    let mut all: Vec<&Ast> = model.gravity.iter().collect();
    all.extend(model.constraints.iter().map(|c| &c.rate));
    for f in &model.frames {
        for factor in &f.factors {
            if let Factor::Trans(v) = factor {
                all.extend(v.iter());
            }
        }
    }
    for b in &model.bodies {
        all.push(&b.mass);
        all.extend(b.inertia.iter());
        all.extend(b.products.iter().flatten());
        all.extend(b.com.iter().flatten());
        all.extend(b.omega.iter().flat_map(|d| d.value.iter()));
        all.extend(b.frame_omega.iter().flat_map(|d| d.value.iter()));
        all.extend(b.torque.iter());
        all.extend(b.force.iter());
        if let Some(s) = &b.spin {
            all.extend(s.housing.iter().flatten().flatten());
        }
    }
    all.extend(model.forces.iter().flat_map(|f| f.value.iter()));
    for s in &model.joint_loads {
        all.extend([&s.stiffness, &s.damping, &s.rest, &s.drive]);
    }
    for j in &model.joints {
        all.extend(j.moments.iter().flatten());
    }
    for r in model.transformations.iter().flatten() {
        all.extend(r.terms.iter().map(|t| &t.2));
    }
    for a in all {
        walk(a, &mut out);
    }
    out
}

/// The model files of a folder (`models/`): every `*.toml` in it, in chapter order (models
/// without a chapter last), then by name. This is the one list of bundled models: the code
/// generator, the runtime's registry and the CLI all take it from here.
pub fn bundled(dir: &Path) -> Result<Vec<Model>, Error> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| Error::io(dir, e))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    let mut models = files
        .iter()
        .map(|f| Model::load(f))
        .collect::<Result<Vec<_>, _>>()?;
    models.sort_by(|a, b| {
        (a.chapter.unwrap_or(u32::MAX), &a.name).cmp(&(b.chapter.unwrap_or(u32::MAX), &b.name))
    });
    for w in models.windows(2) {
        if w[0].name == w[1].name {
            return Err(Error::Model {
                file: w[1].file.clone(),
                line: 1,
                column: 1,
                message: format!(
                    "model name '{}' is also used by {}",
                    w[1].name,
                    w[0].file.display()
                ),
            });
        }
    }
    Ok(models)
}

/// The couple `(p − c) × F` of a force `F` at the point `p` about the centre of mass `c`
/// (the origin where none is written): the force at a point is the force at the centre and
/// this couple, as both methods take it.
fn couple(at: &[Ast; 3], com: Option<&[Ast; 3]>, force: &[Ast; 3]) -> [Ast; 3] {
    let r: [Ast; 3] = std::array::from_fn(|i| {
        let c = com.map_or(Ast::Num(crate::ir::Rational::ZERO), |c| c[i].clone());
        Ast::Sub(Box::new(at[i].clone()), Box::new(c))
    });
    cross(&r, force)
}

/// `r × f` of two vectors of expressions.
fn cross(r: &[Ast; 3], f: &[Ast; 3]) -> [Ast; 3] {
    let mul = |a: &Ast, b: &Ast| Ast::Mul(Box::new(a.clone()), Box::new(b.clone()));
    let c = |i: usize, j: usize| Ast::Sub(Box::new(mul(&r[i], &f[j])), Box::new(mul(&r[j], &f[i])));
    [c(1, 2), c(2, 0), c(0, 1)]
}

/// Whether a joint is written `kind = "free"`.
fn is_free(j: &RawJoint) -> bool {
    j.kind.as_ref().is_some_and(|k| k.get_ref() == "free")
}

/// A free joint whose pose is measured from a frame (`Loader::place_anchored`).
struct Anchored {
    free: usize,
    /// The frame's name.
    from: String,
    /// Where the joint is written.
    at: usize,
    /// Its body (whose name its frame takes).
    body: String,
}
