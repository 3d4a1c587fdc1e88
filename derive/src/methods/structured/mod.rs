//! The structured derivation: both methods on an expression [`Graph`], nothing expanded, no
//! CAS. Its cost grows polynomially with the number of bodies (the expanded form's grows
//! exponentially with the depth of the chain), so it is the one for large models.
//!
//! - Kinematics are recursive: each frame's rotation, origin, angular velocity and
//!   acceleration and its origin's velocity and acceleration are built from its parent's
//!   (`ω = R_Bᵀ ω_A + ω_B` for a product `A·B`, and the like), so a body reuses its parent's;
//!   partial velocities are derivatives taken node by node (memoized).
//! - **Newton–Euler**, projected on the partial velocities (Kane's form of d'Alembert's
//!   principle, the projection the thesis' transformations perform): per body the Newton
//!   residual `m (a − g)` and the Euler residual `I α + Ω × I ω` (in the body's frame, `Ω`
//!   the frame's rate), dotted with `∂v/∂u_j` and `∂ω/∂u_j`. The joint and contact forces do no
//!   work along them and drop out; they are found afterwards from Newton's equation of each
//!   joint's subtree.
//! - **Lagrange**: `T` and `V` from the same kinematics, `d/dt ∂T/∂q̇ − ∂T/∂q + ∂V/∂q` for every
//!   coordinate, the rolling constraints' multipliers eliminated (row `j` plus `∂ẋ_k/∂u_j`
//!   times contact row `k`).
//! - The two agree when every entry of `M`, `C`, `G`, `Q` agrees in the exact randomized
//!   identity test of [`crate::identity`].
//!
//! One algorithm per file: [`builder`] turns model expressions into graph nodes (with the
//! 3-vector algebra), [`kinematics`] builds every frame's pose recursively, [`newton_euler`]
//! and [`lagrange`] are the two methods, [`reactions`] the joint forces and moments,
//! [`contacts`] the wheels' contact geometry; on a tree of joints [`joints`] reads each
//! joint's motion for the recursive Newton–Euler algorithm ([`rnea`]) and the
//! articulated-body algorithm ([`aba`]); [`task_space`] gives the output frames' placements
//! and Jacobians, the centre of mass and the centroidal map. This file holds the shared types and
//! [`derive`], which runs them in order and proves the results equal.

use std::collections::HashMap;

use crate::error::Error;
use crate::expr::Ast;
use crate::graph::{Graph, Id, Node};
use crate::identity::{self, Agreement};
use crate::ir::{Rational, Var};
use crate::model::{Angle, Factor, Model, Symbol};

mod aba;
mod builder;
mod contacts;
mod derivatives;
mod free;
mod joints;
mod kinematics;
mod lagrange;
mod link_aba;
mod loops;
mod newton_euler;
mod reactions;
mod rnea;
mod task_space;
mod welded;

pub use derivatives::{rnea_derivatives, Derivatives, PairTerms, PAIR_VECTORS};
pub use kinematics::quaternion_rotation;
pub use loops::LoopRows;
pub use reactions::reaction_moments;
pub use task_space::{task_space, FrameRoots, TaskSpace};

/// Random points of the agreement test.
pub const POINTS: usize = 2;

/// `M u̇ + C + G = Q` as graph nodes (`mass[i][j]` is the coefficient of `u̇_j` in row `i`).
#[derive(Clone, Debug)]
pub struct Rows {
    pub mass: Vec<Vec<Id>>,
    pub coriolis: Vec<Id>,
    pub gravity: Vec<Id>,
    pub forces: Vec<Id>,
}

/// A model derived in structured form.
#[derive(Clone, Debug)]
pub struct Structured {
    pub model: Model,
    pub graph: Graph,
    /// The equations the generated code is built from.
    pub newton_euler: Rows,
    pub lagrange: Rows,
    /// `T + V`, contact speeds eliminated.
    pub energy: Id,
    /// `ẋ, ẏ` of the contact point.
    pub contact_rates: Vec<Id>,
    /// Per joint, the force on its child, components in the joint's frame, in q, u, u̇.
    pub reactions: Vec<[Id; 3]>,
    /// The joints' reaction moments, named (see `Builder::reaction_moments`), in q, u, u̇, τ.
    pub moments: Vec<(String, Id)>,
    /// How Newton–Euler = Lagrange was decided.
    pub agreement: Agreement,
    /// Per `[[wheels]]` entry, its contact with the ground (derived).
    pub contacts: Vec<Contact>,
    /// Per `[[loops]]` entry, its constraints (derived).
    pub loops: Vec<LoopRows>,
    /// Per velocity row of the wheels (three per wheel, two for one its frames keep on the
    /// ground), whether it is independent of the ones before: the rows kept.
    pub wheel_rows: Vec<bool>,
    /// With wheels: the methods compared with the constraints (set by `crate::derive_as`).
    pub manifold: Option<crate::identity::ManifoldCheck>,
    /// `M u̇ + C + G` (Newton–Euler's, inputs and applied loads left out) by the recursive
    /// Newton–Euler algorithm over the joints' subtrees, proved equal to the rows' by the
    /// exact identity test; `None` where the model is not a tree of such joints.
    pub inverse_dynamics: Option<Vec<Id>>,
    /// `u̇` of `M u̇ + C + G = Q` by the articulated-body algorithm, proved to satisfy the rows
    /// by the exact identity test of rational functions; `None` where the model is not a tree
    /// of one-speed joints.
    pub forward_dynamics: Option<Vec<Id>>,
    /// How `forward_dynamics` was proved to satisfy the rows.
    pub forward_agreement: Option<Agreement>,
    /// `M u` by the link-frame recursion over the joints' subtrees, proved equal to the rows';
    /// `None` where the model is not such a tree.
    pub momentum: Option<Vec<Id>>,
}

/// A knife-edge wheel's contact with the ground plane. With `e` the axle (unit, ground axes)
/// and `k` the vertical, the rim point lowest along `k` is `c + r (e_z e − k) / √(1 − e_z²)`
/// (`c` the centre): it needs a square root once the wheel is leaned and steered.
#[derive(Clone, Debug)]
pub struct Contact {
    /// The contact point's height, `c_z − r √(1 − e_z²)`: zero is a holonomic constraint
    /// (identically zero for a wheel whose frame starts at its contact point).
    pub height: Id,
    /// The velocity of the wheel's material point at the contact, components in the wheel's
    /// frame (rolling without slip: zero; its vertical part is the height's rate), linear in
    /// the speeds.
    pub velocity: [Id; 3],
    /// `b` of `d/dt velocity = A u̇ + b` (the rate of those components with u̇ = 0).
    pub bias: [Id; 3],
    /// The wheel frame's rotation from the ground and its angular velocity (own axes): to
    /// take the contact velocity in ground axes where the height holds identically.
    pub rotation: [[Id; 3]; 3],
    pub frame_rate: [Id; 3],
    /// From the wheel's centre to its contact point, ground axes.
    pub arm: [Id; 3],
    /// The axle: X, Y or Z (0, 1, 2) of the wheel's frame.
    pub axle: usize,
}

/// A constraint force on a body in ground axes, in the multipliers `λ` of its rows (a wheel's
/// contact force, see [`Builder::wheel_forces`]; a loop's joint force, `Builder::loop_forces`),
/// and where it acts.
struct WheelForce {
    body: usize,
    /// The contact point, ground axes.
    point: V3,
    force: V3,
    /// A couple with it (a hinge loop's, keeping two axes parallel), ground axes.
    torque: Option<V3>,
}

/// Contact speeds and accelerations by variable, and each contact coordinate's rate.
type ContactRates = (HashMap<Var, Id>, Vec<(usize, Id)>);

type V3 = [Id; 3];
type M3 = [[Id; 3]; 3];

/// A frame: rotation from the ground, origin in ground axes; in its own axes its angular
/// velocity and the velocity of its origin (contact speeds eliminated). For a factor of a
/// product, the same relative to the frame before it.
#[derive(Clone, Copy)]
struct Pose {
    r: M3,
    o: V3,
    w: V3,
    v: V3,
    /// Angular acceleration and the origin's acceleration (inertial, own axes); for a factor,
    /// `al` is its relative angular acceleration and `a` the second derivative of its offset.
    al: V3,
    a: V3,
}

/// What moves a frame: one moving factor of its transform product, in world axes.
#[derive(Clone, Copy)]
enum Motion {
    /// A turn by coordinate `coord` about `axis` through `origin`.
    Turn { coord: usize, axis: V3, origin: V3 },
    /// A translation by `offset` (a function of the coordinates) in the axes `r` of the frame
    /// before it.
    Slide { r: M3, offset: V3 },
}

/// The motions of every frame: a tree, each motion after the one before it in its frame's
/// product (`None`: the first from the ground), and per model frame its last motion.
struct Chain {
    motions: Vec<(Option<usize>, Motion)>,
    heads: Vec<Option<usize>>,
}

/// One factor between two frames (see [`Builder::hops`]): `x_outer = R x_inner` or
/// `x_outer = x_inner + t`; a turn about one of the frame's axes by an angle other than
/// quarter turns keeps that axis and the angle's sine and cosine (`spin`), so that a symmetric
/// matrix turned by it can take the double angle.
#[derive(Clone, Copy)]
enum Hop {
    Turn {
        r: M3,
        spin: Option<(usize, Id, Id)>,
    },
    Shift(V3),
}

/// One body's kinematics, contact speeds eliminated.
#[derive(Clone)]
struct Kin {
    mass: Id,
    inertia: M3,
    /// Centre of mass (ground axes), its velocity and acceleration.
    p: V3,
    v: V3,
    a: V3,
    /// Velocity with the contact speeds still free (for Lagrange's `T`).
    v_free: V3,
    /// Velocity and acceleration of the centre of mass, in the body's frame.
    v_body: V3,
    a_body: V3,
    /// d/dt of the components of `omega`.
    omega_rate: V3,
    /// Angular velocity of the body and of its frame, body axes.
    omega: V3,
    /// The body's angular velocity with the contact speeds still free (for Lagrange's `T`;
    /// `omega` itself where no contact coordinate turns a frame).
    omega_free: V3,
    frame: V3,
    torque: V3,
    /// The applied force, body axes and ground axes.
    force: V3,
    force_ground: V3,
    /// For a gyrostat: the spin coordinate and axis.
    spin: Option<(usize, usize)>,
    /// The centre of mass in the body's frame.
    centre: V3,
}

struct Builder<'m> {
    model: &'m Model,
    g: Graph,
    /// Derive in the free base's own frame at the instant (see [`Builder::in_base_frame`]):
    /// its placement the identity, gravity turned into its axes.
    base_frame: bool,
    /// Free joints in their chart (six local coordinates, for Lagrange's `∂T/∂q`) rather than
    /// at the instant (moved by their speeds; see `free`).
    chart: bool,
}

/// The label of one compared entry.
fn entry(model: &Model, part: &str, i: usize, j: Option<usize>) -> String {
    match j {
        Some(j) => format!("{part}[{},{}]", model.coords[i], model.coords[j]),
        None => format!("{part}[{}]", model.coords[i]),
    }
}

/// Checks Newton–Euler against Lagrange entry by entry (upper triangle of `M`).
pub fn agreement(model: &Model, graph: &Graph, ne: &Rows, l: &Rows) -> Result<Agreement, Error> {
    let n = model.n();
    let mut pairs = Vec::new();
    for i in 0..n {
        for j in i..n {
            pairs.push((entry(model, "M", i, Some(j)), ne.mass[i][j], l.mass[i][j]));
        }
    }
    for i in 0..n {
        pairs.push((entry(model, "C", i, None), ne.coriolis[i], l.coriolis[i]));
        pairs.push((entry(model, "G", i, None), ne.gravity[i], l.gravity[i]));
        pairs.push((entry(model, "Q", i, None), ne.forces[i], l.forces[i]));
    }
    identity::agree(graph, &pairs, POINTS).map_err(|label| {
        Error::Mismatch(format!(
            "{}: Newton-Euler and Lagrange disagree: {label} differs (exact modular evaluation \
             at a random point)",
            model.file.display()
        ))
    })
}

/// Declared angular velocities must equal the derived ones (as in the expanded derivation).
fn check_declared(model: &Model, b: &mut Builder<'_>, kin: &[Kin]) -> Result<(), Error> {
    for (body, k) in model.bodies.iter().zip(kin) {
        for (key, declared, want) in [
            ("frame_angular_velocity", &body.frame_omega, k.frame),
            ("angular_velocity", &body.omega, k.omega),
        ] {
            let Some(d) = declared else { continue };
            let got = b.vec3(&d.value)?;
            for axis in 0..3 {
                let pair = [((), got[axis], want[axis])];
                if identity::agree(&b.g, &pair, POINTS).is_err() {
                    let message = format!(
                        "body '{}': {key}[{axis}] does not match the kinematics",
                        body.name
                    );
                    return Err(match d.at.get(axis) {
                        Some(p) => Error::Model {
                            file: model.file.clone(),
                            line: p.line,
                            column: p.column,
                            message,
                        },
                        None => Error::Mismatch(message),
                    });
                }
            }
        }
    }
    Ok(())
}

/// Derives a model in structured form, by both methods, and checks that they agree.
pub fn derive(model: &Model) -> Result<Structured, Error> {
    let mut b = Builder {
        model,
        g: Graph::default(),
        base_frame: Builder::in_base_frame(model),
        chart: false,
    };
    let gravity = b.gravity()?;
    let (contact, rates) = b.contact()?;
    let frames = b.frames(&contact)?;
    let kin = b.kinematics(&frames, &contact)?;
    b.g.check_size("kinematics")?;
    check_declared(model, &mut b, &kin)?;
    let ne = b.newton_euler(&kin, &gravity)?;
    b.g.check_size("Newton-Euler")?;
    // Lagrange differentiates by the coordinates: a free joint in its chart.
    let chart_kin = match model.free.is_empty() {
        true => None,
        false => {
            b.chart = true;
            let frames = b.frames(&contact)?;
            let k = b.kinematics(&frames, &contact)?;
            b.chart = false;
            Some(k)
        }
    };
    let (mut lagrange, energy) = b.lagrange(
        chart_kin.as_ref().unwrap_or(&kin),
        &gravity,
        &contact,
        &rates,
    )?;
    // With free joints, Lagrange's rows at the instant (its chart's coordinates zero, their
    // accelerations the speeds' rates less `h`): what Newton–Euler gives there directly.
    let instant = b.at_instant();
    let mut energy = b.world_energy(energy)?;
    if !instant.is_empty() {
        b.rows_at_instant(&instant, &mut lagrange);
        b.read_at_instant(&instant, std::slice::from_mut(&mut energy));
    }
    b.g.check_size("Lagrange")?;
    if let Some(f) = &model.forces {
        for j in 0..model.n() {
            if identity::agree(&b.g, &[((), lagrange.forces[j], ne.forces[j])], POINTS).is_err() {
                let message = format!(
                    "generalized force for '{}' does not match the applied torques' and forces' virtual power",
                    model.coords[j]
                );
                return Err(match f.at.get(j) {
                    Some(p) => Error::Model {
                        file: model.file.clone(),
                        line: p.line,
                        column: p.column,
                        message,
                    },
                    None => Error::Mismatch(message),
                });
            }
        }
    }
    // A joint's subtree also feels the contact forces of its wheels: the multipliers `λ`.
    let contacts = b.contacts(&kin, &frames)?;
    let loops = b.loops(&frames)?;
    let (wheel_rows, split) = b.independent_wheel_rows(&contacts)?;
    let (mut wheels, first) = b.wheel_forces(&contacts, &frames, &wheel_rows, split.as_deref());
    // The loops' multipliers follow the wheels'.
    let joined = b.loop_forces(&loops, first);
    wheels.extend(joined);
    let reactions = b.reactions(&kin, &frames, &gravity, &wheels);
    let moments = b.reaction_moments(&kin, &frames, &gravity, &wheels)?;
    let (inverse_dynamics, forward, momentum) = match b.joint_motion(&frames, &kin)? {
        Some(motion) => {
            // In ground axes and in link frames: the one of fewer nodes (the link frames'
            // where frames are written from their parents', as a URDF's are).
            let ground = b.subtree_inverse_dynamics(&kin, &frames, &gravity, &ne, &motion)?;
            let link = b.link_inverse_dynamics(&contact, &gravity, &ne, &motion)?;
            let inverse = match (ground, link) {
                (Some(g), Some(l)) if b.cost(&l) < b.cost(&g) => Some(l),
                (Some(g), _) => Some(g),
                (None, l) => l,
            };
            // The articulated-body algorithm likewise: the form of fewer nodes.
            let ground =
                b.articulated_body(&kin, &frames, &gravity, &ne, &motion, inverse.as_deref())?;
            let link =
                b.link_articulated_body(&kin, &frames, &gravity, &ne, &motion, inverse.as_deref())?;
            let forward = match (ground, link) {
                (Some(g), Some(l)) if b.cost(&l.0) < b.cost(&g.0) => Some(l),
                (Some(g), _) => Some(g),
                (None, l) => l,
            };
            let momentum = b.link_momentum(&kin, &ne, &motion)?;
            (inverse, forward, momentum)
        }
        None => (None, None, None),
    };
    let (forward_dynamics, forward_agreement) = forward.unzip();
    b.g.check_size("reactions and contacts")?;
    let agreement = agreement(model, &b.g, &ne, &lagrange)?;
    Ok(Structured {
        model: model.clone(),
        graph: b.g,
        newton_euler: ne,
        lagrange,
        energy,
        contact_rates: rates.into_iter().map(|(_, r)| r).collect(),
        reactions,
        moments,
        agreement,
        contacts,
        loops,
        wheel_rows,
        manifold: None,
        inverse_dynamics,
        forward_dynamics,
        forward_agreement,
        momentum,
    })
}

/// How the constraints were taken and the methods compared with them: `wheels' constraints:
/// ...` as before for a model with wheels; with loops, each loop's independent constraints
/// kept (of its three, or six for a hinge) and the check.
pub fn constraints_verdict(s: &Structured, m: &crate::identity::ManifoldCheck) -> String {
    if s.model.loops.is_empty() {
        return format!("wheels' constraints: {}", m.describe());
    }
    let kept: Vec<String> = s
        .model
        .loops
        .iter()
        .zip(&s.loops)
        .map(|(l, r)| format!("'{}' keeps {} of {}", l.name, r.kept.len(), r.parts.len()))
        .collect();
    let wheels = match s.model.wheels.is_empty() {
        true => String::new(),
        false => format!(
            "the wheels' {} velocity constraints of which {} independent; ",
            s.wheel_rows.len(),
            s.wheel_rows.iter().filter(|&&k| k).count()
        ),
    };
    format!(
        "constraints ({wheels}loops: {}, the rest dependent on these): {}",
        kept.join(", "),
        match s.model.wheels.is_empty() {
            true => m.describe_loops(),
            false => m.describe(),
        }
    )
}

/// Renders graph nodes as a straight-line program: nodes used more than once become
/// temporaries `t1, t2, …` (in dependency order), the rest is written inline.
pub fn program(graph: &Graph, names: &crate::ir::Names, outputs: &[(String, Id)]) -> String {
    let sp = crate::graph::Spelling {
        num: &|r| (r.to_string(), if r.den == 1 && r.num >= 0 { 2 } else { 1 }),
        var: &|v| names.var(v),
        times: "*",
        group: &|s| format!("({s})"),
        inv: &|(s, p)| {
            (
                format!("1/{}", if *p < 2 { format!("({s})") } else { s.clone() }),
                1,
            )
        },
        sqrt: &|s| format!("sqrt({s})"),
        temp: &|k| format!("t{k}"),
        line: &|lhs, rhs| format!("{lhs} = {rhs}\n"),
    };
    graph.listing(outputs, &sp)
}

/// The named entries of a set of rows, as [`program`] takes them.
fn named_rows(model: &Model, rows: &Rows) -> Vec<(String, Id)> {
    let n = model.n();
    let mut out = Vec::new();
    for i in 0..n {
        for j in i..n {
            out.push((entry(model, "M", i, Some(j)), rows.mass[i][j]));
        }
    }
    for (part, list) in [
        ("C", &rows.coriolis),
        ("G", &rows.gravity),
        ("Q", &rows.forces),
    ] {
        for (i, id) in list.iter().enumerate() {
            out.push((entry(model, part, i, None), *id));
        }
    }
    out
}

/// The text files of a structured derivation, as `crate::outputs` gives the expanded ones:
/// each method's equations as a straight-line program, then the energy and contact rates
/// (Lagrange) or the reaction forces (Newton–Euler).
pub fn outputs(s: &Structured) -> Vec<(&'static str, String)> {
    let model = &s.model;
    let names = model.names();
    let header = |method: &str| {
        format!(
            "# method: {method}, structured (shared subexpressions t1, t2, ...; not expanded)\n\
             # Newton-Euler = Lagrange: {}\n{}",
            s.agreement.describe(),
            match &s.manifold {
                Some(m) => format!("# with the {}\n", constraints_verdict(s, m)),
                None => String::new(),
            }
        )
    };
    let mut l = named_rows(model, &s.lagrange);
    l.push(("T+V".into(), s.energy));
    for (c, r) in model.constraints.iter().zip(&s.contact_rates) {
        l.push((format!("{}_dot", model.coords[c.coord]), *r));
    }
    let mut ne = named_rows(model, &s.newton_euler);
    for (j, f) in model.joints.iter().zip(&s.reactions) {
        for (name, id) in j.forces.iter().zip(f) {
            ne.push((name.clone(), *id));
        }
    }
    vec![
        (
            "lagrange",
            format!("{}{}", header("lagrange"), program(&s.graph, &names, &l)),
        ),
        (
            "newton_euler",
            format!(
                "{}{}",
                header("newton_euler"),
                program(&s.graph, &names, &ne)
            ),
        ),
    ]
}
