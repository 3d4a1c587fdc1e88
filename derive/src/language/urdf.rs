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

use std::collections::{HashMap, HashSet};
use std::fmt::Write as _;
use std::path::Path;

use crate::error::Error;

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
}

/// A URDF robot as model-language text (TOML), for [`crate::Model::parse`] with the same path.
pub fn model_text(path: &Path, text: &str) -> Result<String, Error> {
    model_text_on(path, text, &Base::default())
}

/// As [`model_text`], with the root link on `base`.
pub fn model_text_on(path: &Path, text: &str, base: &Base) -> Result<String, Error> {
    let at = |offset: usize, message: String| Error::at(path, text, offset, message);
    // Nesting bounded and numbers checked before the parser, which recurses per element and
    // tells its errors without a place.
    super::urdf_scan::scan(text).map_err(|(offset, why)| at(offset, why))?;
    let robot = urdf_rs::read_from_string(&without_empty_textures(text))
        .map_err(|e| at(0, format!("not a valid URDF: {}", one_line(&e.to_string()))))?;
    // Bounded work: every element is looked up in the text for its line.
    let most = 4 * crate::loader::MAX_BODIES;
    if robot.links.len() > most || robot.joints.len() > most {
        return Err(at(
            0,
            format!(
                "{} links and {} joints: more than the limit of {most} each",
                robot.links.len(),
                robot.joints.len()
            ),
        ));
    }
    let where_is = |tag: &str, name: &str| element_offset(text, tag, name);
    let link_at = |name: &str| where_is("link", name);
    let joint_at = |name: &str| where_is("joint", name);

    // Links and the tree the joints make of them.
    let mut links: HashMap<&str, usize> = HashMap::new();
    for (i, l) in robot.links.iter().enumerate() {
        if links.insert(l.name.as_str(), i).is_some() {
            return Err(at(
                link_at(&l.name),
                format!("link '{}' is defined twice", l.name),
            ));
        }
    }
    let mut parent_joint: Vec<Option<usize>> = vec![None; robot.links.len()];
    let mut joint_names = HashSet::new();
    use urdf_rs::JointType as T;
    for (ji, j) in robot.joints.iter().enumerate() {
        let here = joint_at(&j.name);
        if !joint_names.insert(j.name.as_str()) {
            return Err(at(here, format!("joint '{}' is defined twice", j.name)));
        }
        for (role, link) in [("parent", &j.parent.link), ("child", &j.child.link)] {
            if !links.contains_key(link.as_str()) {
                return Err(at(
                    here,
                    format!(
                        "joint '{}': its {role} link '{link}' is not defined",
                        j.name
                    ),
                ));
            }
        }
        let child = links[j.child.link.as_str()];
        if let Some(other) = parent_joint[child] {
            return Err(at(
                here,
                format!(
                    "joint '{}': link '{}' already hangs from joint '{}' (a closed loop, which URDF cannot describe and this tool does not take)",
                    j.name, j.child.link, robot.joints[other].name
                ),
            ));
        }
        parent_joint[child] = Some(ji);
        let kind = match j.joint_type {
            T::Revolute | T::Continuous | T::Prismatic | T::Fixed => None,
            T::Floating => Some("floating"),
            T::Planar => Some("planar"),
            T::Spherical => Some("spherical"),
        };
        if let Some(kind) = kind {
            return Err(at(
                here,
                format!(
                    "joint '{}' is {kind}: only revolute, continuous, prismatic and fixed joints are taken (write a floating base as a model file with its own coordinates)",
                    j.name
                ),
            ));
        }
        // A fixed joint stays fixed, mimic or not (as urdfdom reads it).
        if let Some(m) = j.mimic.as_ref().filter(|_| j.joint_type != T::Fixed) {
            // A joint that follows another: a slider's travel `multiplier q + offset` is
            // polynomial in that joint's coordinate; a turning joint's angle is too when the
            // multiplier is whole (the rotation by n q is n rotations by q), not otherwise.
            let target = robot.joints.iter().find(|k| k.name == m.joint);
            let mult = m.multiplier.unwrap_or(1.0);
            let turning = matches!(j.joint_type, T::Revolute | T::Continuous);
            let why = match target {
                _ if !(mult.is_finite() && m.offset.unwrap_or(0.0).is_finite()) => {
                    Some("its multiplier or offset is not finite".to_string())
                }
                _ if turning && !whole_multiplier(mult) => Some(format!(
                    "a turning joint follows with a whole multiplier (±1 to ±{MAX_MULTIPLIER}: n rotations by the coordinate, exact), not {mult}"
                )),
                None => Some("that joint is not defined".to_string()),
                Some(t) if t.joint_type == T::Fixed || t.mimic.is_some() => {
                    Some("that joint is fixed or a mimic itself".to_string())
                }
                Some(_) => None,
            };
            if let Some(why) = why {
                return Err(at(
                    here,
                    format!(
                        "joint '{}' mimics joint '{}': {why} (make it a joint of its own, or fixed)",
                        j.name, m.joint
                    ),
                ));
            }
        }
        for v in j
            .origin
            .xyz
            .0
            .iter()
            .chain(&j.origin.rpy.0)
            .chain(&j.axis.xyz.0)
        {
            if !v.is_finite() {
                return Err(at(
                    here,
                    format!("joint '{}': a number is not finite", j.name),
                ));
            }
        }
        if j.joint_type != T::Fixed {
            let a = j.axis.xyz.0;
            let norm = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
            if (norm - 1.0).abs() > 1e-6 {
                return Err(at(
                    element_offset_after(text, here, "axis"),
                    format!(
                        "joint '{}': axis ({} {} {}) is not a unit vector (length {norm})",
                        j.name, a[0], a[1], a[2]
                    ),
                ));
            }
        }
    }
    let roots: Vec<usize> = (0..robot.links.len())
        .filter(|&i| parent_joint[i].is_none())
        .collect();
    let root = match roots.as_slice() {
        [r] => *r,
        [] if robot.links.is_empty() => {
            return Err(at(0, "the robot has no links".into()));
        }
        [] => {
            return Err(at(
                0,
                "no root link: every link hangs from a joint (a cycle)".into(),
            ))
        }
        many => {
            let names: Vec<&str> = many.iter().map(|&i| robot.links[i].name.as_str()).collect();
            return Err(at(
                link_at(&robot.links[many[1]].name),
                format!(
                    "several root links ({}): a robot is one tree hanging from one root",
                    names.join(", ")
                ),
            ));
        }
    };

    // Depth-first from the root; a link's children in the order of their joints' names (the
    // order urdfdom keeps them in, and so Pinocchio's; for a chain, the file's).
    let mut order = Vec::new();
    let mut stack = vec![root];
    while let Some(l) = stack.pop() {
        order.push(l);
        let mut children: Vec<&urdf_rs::Joint> = robot
            .joints
            .iter()
            .filter(|j| j.parent.link == robot.links[l].name)
            .collect();
        children.sort_by(|a, b| a.name.cmp(&b.name));
        stack.extend(
            children
                .into_iter()
                .rev()
                .map(|j| links[j.child.link.as_str()]),
        );
    }
    if order.len() != robot.links.len() {
        return Err(at(
            0,
            "the joints do not connect every link to the root".into(),
        ));
    }

    // The loader's limits, said here in the URDF's terms.
    let movable_joints: Vec<&urdf_rs::Joint> = robot
        .joints
        .iter()
        .filter(|j| j.joint_type != urdf_rs::JointType::Fixed && j.mimic.is_none())
        .collect();
    if movable_joints.len() > crate::loader::MAX_COORDINATES {
        let j = movable_joints[crate::loader::MAX_COORDINATES];
        return Err(at(
            joint_at(&j.name),
            format!(
                "{} movable joints: more than the limit of {} coordinates (joint '{}' is one too many)",
                movable_joints.len(),
                crate::loader::MAX_COORDINATES,
                j.name
            ),
        ));
    }

    if movable_joints.is_empty() && base.frame.is_none() {
        return Err(at(
            0,
            format!(
                "robot '{}' has no revolute, continuous or prismatic joint: welded to the ground, it does not move (import it in a model file with a moving `base`, e.g. a quadrotor's)",
                robot.name
            ),
        ));
    }

    // Identifiers: link and joint names as the model language takes them.
    let mut used = HashSet::new();
    let mut ident = |name: &str, what: &str, offset: usize| -> Result<String, Error> {
        let id = identifier(name);
        if !used.insert(id.clone()) {
            return Err(at(
                offset,
                format!("{what} '{name}' is named '{id}' in the model, as is another element"),
            ));
        }
        Ok(id)
    };
    let joint_id: Vec<String> = robot
        .joints
        .iter()
        .map(|j| ident(&j.name, "joint", joint_at(&j.name)))
        .collect::<Result<_, _>>()?;
    // URDF keeps links and joints apart; here both name things in the same expressions: a
    // link named like a joint is `<name>_link`.
    let taken: HashSet<String> = joint_id.iter().cloned().collect();
    let link_id: Vec<String> = robot
        .links
        .iter()
        .map(|l| {
            let id = identifier(&l.name);
            let name = if taken.contains(&id) {
                format!("{}_link", l.name)
            } else {
                l.name.clone()
            };
            ident(&name, "link", link_at(&l.name))
        })
        .collect::<Result<_, _>>()?;

    // What moves: a link moves when a joint with a coordinate lies between it and the root.
    let movable = |ji: usize| robot.joints[ji].joint_type != urdf_rs::JointType::Fixed;
    // A joint with a coordinate and a drive of its own (a mimic joint follows another's).
    let driven = |ji: usize| movable(ji) && robot.joints[ji].mimic.is_none();
    let mut moves = vec![false; robot.links.len()];
    moves[root] = base.frame.is_some();
    for &l in &order {
        if let Some(ji) = parent_joint[l] {
            let p = links[robot.joints[ji].parent.link.as_str()];
            moves[l] = moves[p] || movable(ji);
        }
    }
    // Which links are bodies: moving, with an inertial; or moved by a joint of their own
    // without one (a massless link between joints: a spherical hip as three hinges) where a
    // link with mass hangs below, whose inertia the coordinate then moves. A moving link
    // with nothing massive below is refused: its coordinate would have no inertia.
    let inertial_of = |l: usize| -> bool {
        let link = &robot.links[l];
        // An inertial of zero mass and zero inertia is a frame only, as no inertial is.
        let written = element_has_child(text, link_at(&link.name), "link", "inertial");
        let i = &link.inertial.inertia;
        let nothing = link.inertial.mass.value == 0.0
            && [i.ixx, i.iyy, i.izz, i.ixy, i.ixz, i.iyz]
                .iter()
                .all(|v| *v == 0.0);
        written && !nothing
    };
    let has_inertial: Vec<bool> = (0..robot.links.len()).map(inertial_of).collect();
    let mut massive_below = has_inertial.clone();
    for &l in order.iter().rev() {
        if let Some(ji) = parent_joint[l] {
            let p = links[robot.joints[ji].parent.link.as_str()];
            massive_below[p] |= massive_below[l];
        }
    }
    let mut body = vec![false; robot.links.len()];
    let mut massless = vec![false; robot.links.len()];
    for &l in &order {
        let link = &robot.links[l];
        let has_inertial = has_inertial[l];
        if has_inertial {
            let m = link.inertial.mass.value;
            if !(m > 0.0 && m.is_finite()) {
                return Err(at(
                    element_offset_after(text, link_at(&link.name), "mass"),
                    format!("link '{}': mass {m} is not positive", link.name),
                ));
            }
        }
        if !moves[l] {
            continue;
        }
        if !has_inertial {
            // The root (on a moving base) without an inertial is a frame only.
            let Some(ji) = parent_joint[l] else { continue };
            if !movable(ji) {
                continue;
            }
            // Moved by another joint's coordinate (a mimic) with nothing below: a frame.
            if !massive_below[l] && !driven(ji) {
                continue;
            }
            if !massive_below[l] {
                return Err(at(
                    link_at(&link.name),
                    format!(
                        "link '{}' has no <inertial>, and no link with one hangs below it, but joint '{}' moves it: its coordinate would move no mass",
                        link.name, robot.joints[ji].name
                    ),
                ));
            }
            massless[l] = true;
        }
        body[l] = true;
    }
    // The model text.
    let mut params = String::new();
    let mut frames = String::new();
    let mut bodies = String::new();
    let mut joints = String::new();
    let mut coords = Vec::new();
    let mut inputs = Vec::new();
    let mut param = |name: &str, value: f64, doc: &str| -> String {
        let _ = writeln!(
            params,
            "{name} = {{ value = {}, doc = {} }}",
            float(value),
            toml_string(doc)
        );
        name.to_string()
    };
    let _ = param("g", 9.81, "gravitational acceleration [m/s^2]");
    let mut frame_of: Vec<Option<String>> = vec![None; robot.links.len()];
    // The nearest body above a link (its joints' parent), or the ground.
    let mut carrier: Vec<Option<usize>> = vec![None; robot.links.len()];
    // On a moving base the root is a frame welded to the base's, and a body if it has an
    // inertial (with no joint: the base's coordinates move it).
    if let Some(frame) = &base.frame {
        let lid = &link_id[root];
        let _ = writeln!(
            frames,
            "[[frames]]\nname = {}\ntransform = {}\n",
            toml_string(lid),
            toml_string(frame)
        );
        frame_of[root] = Some(lid.clone());
        if body[root] {
            bodies.push_str(&body_entry(
                &robot.links[root],
                lid,
                &mut param,
                &at,
                text,
                &link_at,
            )?);
        }
    }
    // What the joints on a massless root act on: the base's body; the ground, unless the
    // root rides on a moving base without one (then nothing carries them).
    let ground = match (&base.frame, &base.body) {
        (_, Some(b)) => Some(b.clone()),
        (None, None) => Some("ground".to_string()),
        (Some(_), None) => None,
    };
    for &l in &order {
        let link = &robot.links[l];
        let lid = &link_id[l];
        let Some(ji) = parent_joint[l] else {
            continue;
        };
        let j = &robot.joints[ji];
        let jid = &joint_id[ji];
        let p = links[j.parent.link.as_str()];
        carrier[l] = if body[p] { Some(p) } else { carrier[p] };
        // Frames: the parent's, the joint's origin, then its motion.
        let mut factors: Vec<String> = frame_of[p].iter().cloned().collect();
        let o = j.origin.xyz.0;
        if o.iter().any(|v| *v != 0.0) {
            let names = ["x", "y", "z"];
            let parts: Vec<String> = (0..3)
                .map(|k| match o[k] {
                    0.0 => "0".to_string(),
                    v => param(
                        &format!("{jid}_{}", names[k]),
                        v,
                        &format!("joint {}: origin {} [m]", j.name, names[k]),
                    ),
                })
                .collect();
            factors.push(format!("Trans({})", parts.join(", ")));
        }
        // URDF rpy: R = Rz(yaw) Ry(pitch) Rx(roll).
        let r = j.origin.rpy.0;
        for (k, axis, what) in [(2, "Z", "yaw"), (1, "Y", "pitch"), (0, "X", "roll")] {
            if r[k] == 0.0 {
                continue;
            }
            // A quarter turn (the double nearest ±π/2, π) is exact: its sine and cosine are
            // 0 and ±1, which the generated code then multiplies out.
            if let Some(turn) = quarter_turn(r[k]) {
                factors.push(format!("Rot{axis}({turn})"));
                continue;
            }
            let name = param(
                &format!("{jid}_{what}"),
                r[k],
                &format!("joint {}: origin {what} [rad]", j.name),
            );
            factors.push(format!("Rot{axis}({name})"));
        }
        let a = j.axis.xyz.0;
        let mut joint_frame = None;
        use urdf_rs::JointType as T;
        match j.joint_type {
            T::Revolute | T::Continuous => {
                // The angle: its own coordinate, or `n q + offset` of the joint it mimics.
                let (q, times, offset) = match &j.mimic {
                    None => {
                        coords.push(jid.clone());
                        (jid.clone(), 1i32, None)
                    }
                    Some(m) => {
                        let target = mimicked(&robot, m, ji);
                        let off = m.offset.unwrap_or(0.0);
                        let offset = (off != 0.0).then(|| {
                            param(
                                &format!("{jid}_offset"),
                                off,
                                &format!("joint {}: mimic offset [rad]", j.name),
                            )
                        });
                        let n = m.multiplier.unwrap_or(1.0).round() as i32;
                        (joint_id[target].clone(), n, offset)
                    }
                };
                // About `sign` times the frame's axis: by `sign n q`, then `sign offset`.
                let rotations = |axis: &str, sign: f64| -> Vec<String> {
                    let minus = |negative: bool| if negative { "-" } else { "" };
                    let turn_by_q = minus((sign < 0.0) != (times < 0));
                    let mut v: Vec<String> = (0..times.unsigned_abs())
                        .map(|_| format!("Rot{axis}({turn_by_q}{q})"))
                        .collect();
                    if let Some(o) = &offset {
                        v.push(format!("Rot{axis}({}{o})", minus(sign < 0.0)));
                    }
                    v
                };
                match unit_axis(&a) {
                    Some((k, sign)) => {
                        factors.extend(rotations(["X", "Y", "Z"][k], sign));
                    }
                    None => {
                        // About a tilted axis: turn Z onto it, turn about Z, turn back; the
                        // joint's own frame (Z along the axis) carries its reactions.
                        let azimuth = a[1].atan2(a[0]);
                        let polar = a[2].clamp(-1.0, 1.0).acos();
                        let az = param(
                            &format!("{jid}_azimuth"),
                            azimuth,
                            &format!("joint {}: its axis' azimuth [rad]", j.name),
                        );
                        let po = param(
                            &format!("{jid}_polar"),
                            polar,
                            &format!("joint {}: its axis' angle from Z [rad]", j.name),
                        );
                        let mut jf = factors.clone();
                        jf.extend([format!("RotZ({az})"), format!("RotY({po})")]);
                        jf.extend(rotations("Z", 1.0));
                        let name = format!("{jid}_axis_frame");
                        let _ = writeln!(
                            frames,
                            "[[frames]]\nname = {}\ntransform = {}\n",
                            toml_string(&name),
                            toml_string(&jf.join(" * "))
                        );
                        joint_frame = Some(name.clone());
                        factors = vec![name, format!("RotY(-{po})"), format!("RotZ(-{az})")];
                    }
                }
            }
            T::Prismatic => {
                // The travel: its own coordinate, or `multiplier q + offset` of the joint it
                // mimics.
                let travel = match &j.mimic {
                    None => {
                        coords.push(jid.clone());
                        jid.clone()
                    }
                    Some(m) => {
                        let target = mimicked(&robot, m, ji);
                        let q = &joint_id[target];
                        let mult = m.multiplier.unwrap_or(1.0);
                        let off = m.offset.unwrap_or(0.0);
                        let scaled = if mult == 1.0 {
                            q.clone()
                        } else {
                            let n = param(
                                &format!("{jid}_multiplier"),
                                mult,
                                &format!("joint {}: mimic multiplier", j.name),
                            );
                            format!("{n}*{q}")
                        };
                        if off == 0.0 {
                            scaled
                        } else {
                            let n = param(
                                &format!("{jid}_offset"),
                                off,
                                &format!("joint {}: mimic offset [m]", j.name),
                            );
                            format!("({scaled} + {n})")
                        }
                    }
                };
                let names = ["x", "y", "z"];
                let parts: Vec<String> = (0..3)
                    .map(|k| {
                        if a[k].abs() < UNIT_TOLERANCE {
                            "0".to_string()
                        } else if (a[k].abs() - 1.0).abs() < UNIT_TOLERANCE {
                            format!("{}{travel}", if a[k] < 0.0 { "-" } else { "" })
                        } else {
                            let n = param(
                                &format!("{jid}_axis_{}", names[k]),
                                a[k],
                                &format!("joint {}: axis {}", j.name, names[k]),
                            );
                            format!("{n}*{travel}")
                        }
                    })
                    .collect();
                factors.push(format!("Trans({})", parts.join(", ")));
            }
            _ => {}
        }
        if factors.is_empty() {
            // Welded to the ground at its origin: no frame of its own.
            continue;
        }
        let _ = writeln!(
            frames,
            "[[frames]]\nname = {}\ntransform = {}\n",
            toml_string(lid),
            toml_string(&factors.join(" * "))
        );
        frame_of[l] = Some(lid.clone());
        if driven(ji) {
            inputs.push(format!("tau_{jid}"));
        }
        if !body[l] {
            continue;
        }
        if massless[l] {
            // A frame for its joint only: no mass, no inertia, nothing drawn.
            let _ = writeln!(
                bodies,
                "[[bodies]]\nname = {}\nframe = {}\nmass = \"0\"\ninertia = [\"0\", \"0\", \"0\"]\n",
                toml_string(lid),
                toml_string(lid)
            );
        } else {
            bodies.push_str(&body_entry(link, lid, &mut param, &at, text, &link_at)?);
        }
        // Its joint: from the nearest body above (or the ground), at the joint's origin.
        let parent = match (carrier[l], &ground) {
            (Some(b), _) => link_id[b].clone(),
            (None, Some(g)) => g.clone(),
            (None, None) => {
                let root_name = &robot.links[root].name;
                return Err(at(
                    joint_at(&j.name),
                    format!(
                        "joint '{}' hangs from the root link '{root_name}', which has no <inertial> and rides on frame '{}' of the importing file, which carries no body: the joint needs a body to act on (give '{root_name}' an <inertial>, or write a body on that frame)",
                        j.name,
                        base.frame.as_deref().unwrap_or_default()
                    ),
                ));
            }
        };
        let forces: Vec<String> = ["FX", "FY", "FZ"]
            .iter()
            .map(|f| format!("{jid}_{f}"))
            .collect();
        let kind = match j.joint_type {
            T::Prismatic => "prismatic",
            T::Fixed => "fixed",
            _ => "revolute",
        };
        let at_frame = joint_frame.unwrap_or_else(|| lid.clone());
        let _ = writeln!(
            joints,
            "[[joints]]\nname = {}\nparent = {}\nchild = {}\nat = {}\nforces = {}\nkind = {}",
            toml_string(jid),
            toml_string(&parent),
            toml_string(lid),
            toml_string(&at_frame),
            toml_list(&forces),
            toml_string(kind)
        );
        if driven(ji) {
            let _ = writeln!(joints, "drive = {}", toml_string(&format!("tau_{jid}")));
            if let Some(d) = j.dynamics.as_ref().filter(|d| d.damping != 0.0) {
                let n = param(
                    &format!("{jid}_damping"),
                    d.damping,
                    &format!("joint {}: viscous damping", j.name),
                );
                let _ = writeln!(joints, "damping = {}", toml_string(&n));
            }
        }
        joints.push('\n');
    }
    let file = path
        .file_name()
        .map_or_else(|| "URDF".to_string(), |f| f.to_string_lossy().into_owned());
    let name = snake_case(&robot.name);
    let mut out = String::new();
    let _ = writeln!(
        out,
        "# Written from the URDF {} by unicycle (urdf import).",
        toml_string(&file)
    );
    let _ = writeln!(out, "name = {}", toml_string(&name));
    let _ = writeln!(
        out,
        "title = {}",
        toml_string(&format!("{} (from {file})", robot.name))
    );
    let _ = writeln!(out, "inputs = {}", toml_list(&inputs));
    let _ = writeln!(out, "gravity = [\"0\", \"0\", \"-g\"]");
    // The expanded form would multiply out every constant rotation's sine and cosine: the
    // structured form keeps them as they come (and a robot's canonical text is no reading).
    let _ = writeln!(out, "derivation = \"structured\"");
    // A massless robot on a moving base: the importing file brings the bodies.
    if bodies.is_empty() {
        let _ = writeln!(out, "bodies = []");
    }
    out.push('\n');
    let _ = writeln!(out, "[parameters]\n{params}");
    let _ = writeln!(out, "[coordinates]\ngeneralized = {}\n", toml_list(&coords));
    out.push_str(&frames);
    out.push_str(&bodies);
    out.push_str(&joints);
    Ok(out)
}

/// A link's `[[bodies]]` entry: mass, centre and inertia in the link's frame (the inertial
/// frame's rotation applied to the tensor here); its numbers become parameters by `param`.
fn body_entry(
    link: &urdf_rs::Link,
    lid: &str,
    param: &mut dyn FnMut(&str, f64, &str) -> String,
    at: &dyn Fn(usize, String) -> Error,
    text: &str,
    link_at: &dyn Fn(&str) -> usize,
) -> Result<String, Error> {
    let mut bodies = String::new();
    let inertial = &link.inertial;
    let mass = param(
        &format!("{lid}_mass"),
        inertial.mass.value,
        &format!("link {}: mass [kg]", link.name),
    );
    let c = inertial.origin.xyz.0;
    let com: Vec<String> = (0..3)
        .map(|k| match c[k] {
            0.0 => "0".to_string(),
            v => param(
                &format!("{lid}_com_{}", ["x", "y", "z"][k]),
                v,
                &format!(
                    "link {}: centre of mass {} [m]",
                    link.name,
                    ["x", "y", "z"][k]
                ),
            ),
        })
        .collect();
    let t = rotated_inertia(&inertial.inertia, &inertial.origin.rpy.0);
    let names = ["ixx", "iyy", "izz"];
    let mut diag = Vec::new();
    for k in 0..3 {
        // A zero written with roundoff (iCub's `-5.42101e-20`) is zero: 10⁻¹² kg m² is a
        // milligram a millimetre off the axis.
        if t[k][k] == 0.0 || (t[k][k] < 0.0 && t[k][k] > -NEGLIGIBLE_INERTIA) {
            diag.push("0".to_string());
            continue;
        }
        if !(t[k][k] > 0.0 && t[k][k].is_finite()) {
            return Err(at(
                element_offset_after(text, link_at(&link.name), "inertia"),
                format!(
                    "link '{}': its inertia about the link's {} axis is {}, neither zero nor positive",
                    link.name,
                    ["X", "Y", "Z"][k],
                    t[k][k]
                ),
            ));
        }
        diag.push(param(
            &format!("{lid}_{}", names[k]),
            t[k][k],
            &format!(
                "link {}: inertia {} in the link's axes [kg m^2]",
                link.name, names[k]
            ),
        ));
    }
    let off = [(0, 1, "ixy"), (0, 2, "ixz"), (1, 2, "iyz")];
    let products: Vec<String> = off
        .iter()
        .map(|&(r, k, n)| {
            // Roundoff next to the diagonal, or a product written with roundoff beside
            // moments that are themselves zero (iCub's `1.35525e-20`). A small product beside
            // small moments is kept: hextilt's arm writes 5.1e-13 beside 2.4e-5.
            let beside_zero = t[r][r].max(t[k][k]) < NEGLIGIBLE_INERTIA;
            if t[r][k].abs() <= 1e-15 * (t[r][r] + t[k][k])
                || (beside_zero && t[r][k].abs() < NEGLIGIBLE_INERTIA)
            {
                "0".to_string()
            } else {
                param(
                    &format!("{lid}_{n}"),
                    t[r][k],
                    &format!(
                        "link {}: product of inertia {n} in the link's axes [kg m^2]",
                        link.name
                    ),
                )
            }
        })
        .collect();
    let _ = writeln!(
        bodies,
        "[[bodies]]\nname = {}\nframe = {}\nmass = {}\ninertia = {}",
        toml_string(lid),
        toml_string(lid),
        toml_string(&mass),
        toml_list(&diag)
    );
    if products.iter().any(|p| p != "0") {
        let _ = writeln!(bodies, "products = {}", toml_list(&products));
    }
    if com.iter().any(|p| p != "0") {
        let _ = writeln!(bodies, "com = {}", toml_list(&com));
    }
    if let Some(shape) = link.visual.iter().find_map(visual_shape) {
        let _ = writeln!(bodies, "shape = {shape}");
    }
    bodies.push('\n');
    Ok(bodies)
}

/// `text` with each `<texture/>` that names no file blanked out (same length, so every offset
/// and line stays): urdfdom takes such an empty material texture, `urdf-rs` does not, and a
/// material is no part of the dynamics (iCub's and Romeo's files have them).
fn without_empty_textures(text: &str) -> std::borrow::Cow<'_, str> {
    let mut out: Option<String> = None;
    let mut from = 0;
    while let Some(k) = text[from..].find("<texture") {
        let start = from + k;
        let Some(len) = text[start..].find('>') else {
            break;
        };
        let end = start + len + 1;
        let element = &text[start..end];
        let after = element["<texture".len()..].chars().next();
        let empty = element.ends_with("/>")
            && !element.contains("filename")
            && after.is_some_and(|c| c.is_whitespace() || c == '/');
        if empty {
            let o = out.get_or_insert_with(|| text.to_string());
            o.replace_range(start..end, &" ".repeat(end - start));
        }
        from = end;
    }
    match out {
        Some(o) => std::borrow::Cow::Owned(o),
        None => std::borrow::Cow::Borrowed(text),
    }
}

/// The joint that `m` (of joint `ji`) follows (checked to exist before).
fn mimicked(robot: &urdf_rs::Robot, m: &urdf_rs::Mimic, ji: usize) -> usize {
    robot
        .joints
        .iter()
        .position(|k| k.name == m.joint)
        .unwrap_or(ji)
}

/// The largest multiplier of a turning mimic joint (n rotations by its coordinate).
const MAX_MULTIPLIER: i32 = 4;

/// A turning mimic joint's multiplier that is a whole number, not zero, at most
/// [`MAX_MULTIPLIER`].
fn whole_multiplier(m: f64) -> bool {
    m == m.round() && m != 0.0 && m.abs() <= f64::from(MAX_MULTIPLIER)
}

/// How a link is drawn (`--animate`): its first `<visual>` that is a box, a cylinder turned
/// onto X, Y or Z, or a sphere, placed at the visual's origin; a mesh or another turn draws the
/// link as its inertia box instead.
fn visual_shape(v: &urdf_rs::Visual) -> Option<String> {
    let r = v.origin.rpy.0;
    let c = v.origin.xyz.0;
    let num = |x: f64| toml_string(&float(x));
    let positive = |x: f64| x > 0.0 && x.is_finite();
    if !c.iter().chain(&r).all(|x| x.is_finite()) {
        return None;
    }
    let center = format!("center = [{}, {}, {}]", num(c[0]), num(c[1]), num(c[2]));
    let quarter = |x: f64| x != 0.0 && quarter_turn(x).is_some_and(|t| t != "pi");
    match &v.geometry {
        urdf_rs::Geometry::Box { size } if r == [0.0; 3] && size.0.iter().all(|x| positive(*x)) => {
            let s = size.0;
            Some(format!(
                "{{ kind = \"box\", size = [{}, {}, {}], {center} }}",
                num(s[0]),
                num(s[1]),
                num(s[2])
            ))
        }
        urdf_rs::Geometry::Cylinder { radius, length }
            if positive(*radius) && positive(*length) =>
        {
            // Along the visual's Z: turned a quarter about X it lies along Y, about Y along X.
            let axis = match r {
                [0.0, 0.0, _] => "Z",
                [x, 0.0, 0.0] if quarter(x) => "Y",
                [0.0, y, 0.0] if quarter(y) => "X",
                _ => return None,
            };
            Some(format!(
                "{{ kind = \"cylinder\", radius = {}, length = {}, axis = \"{axis}\", {center} }}",
                num(*radius),
                num(*length)
            ))
        }
        urdf_rs::Geometry::Sphere { radius } if positive(*radius) => Some(format!(
            "{{ kind = \"sphere\", radius = {}, {center} }}",
            num(*radius)
        )),
        _ => None,
    }
}

/// An angle that is the double nearest a nonzero multiple of π/2 (within 1e-15: a rounded
/// literal such as 3.14159265359 stays the number it is), as the model language writes it
/// exactly.
fn quarter_turn(angle: f64) -> Option<&'static str> {
    let quarters = angle / std::f64::consts::FRAC_PI_2;
    let k = quarters.round();
    if (angle - k * std::f64::consts::FRAC_PI_2).abs() > 1e-15 {
        return None;
    }
    match (k as i64).rem_euclid(4) {
        1 => Some("pi/2"),
        2 => Some("pi"),
        3 => Some("-pi/2"),
        _ => None,
    }
}

/// `(axis, sign)` when `a` is ±X, ±Y or ±Z.
fn unit_axis(a: &[f64; 3]) -> Option<(usize, f64)> {
    (0..3).find_map(|k| {
        let others = (0..3)
            .filter(|&i| i != k)
            .all(|i| a[i].abs() < UNIT_TOLERANCE);
        ((a[k].abs() - 1.0).abs() < UNIT_TOLERANCE && others).then_some((k, a[k].signum()))
    })
}

/// The inertia tensor of an `<inertial>` in its link's axes: `R I Rᵀ` with `R` its rpy.
fn rotated_inertia(i: &urdf_rs::Inertia, rpy: &[f64; 3]) -> [[f64; 3]; 3] {
    let t = [
        [i.ixx, i.ixy, i.ixz],
        [i.ixy, i.iyy, i.iyz],
        [i.ixz, i.iyz, i.izz],
    ];
    let (sr, cr) = rpy[0].sin_cos();
    let (sp, cp) = rpy[1].sin_cos();
    let (sy, cy) = rpy[2].sin_cos();
    let rx = [[1.0, 0.0, 0.0], [0.0, cr, -sr], [0.0, sr, cr]];
    let ry = [[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]];
    let rz = [[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]];
    let mul = |a: &[[f64; 3]; 3], b: &[[f64; 3]; 3]| -> [[f64; 3]; 3] {
        std::array::from_fn(|r| std::array::from_fn(|c| (0..3).map(|k| a[r][k] * b[k][c]).sum()))
    };
    let r = mul(&mul(&rz, &ry), &rx);
    let rt: [[f64; 3]; 3] = std::array::from_fn(|a| std::array::from_fn(|b| r[b][a]));
    let out = mul(&mul(&r, &t), &rt);
    // Symmetric by construction; average away the rounding.
    std::array::from_fn(|a| std::array::from_fn(|b| (out[a][b] + out[b][a]) / 2.0))
}

/// A name as an identifier of the model language: letters, digits and `_`, starting with a
/// letter (others become `_`; a leading digit gets a `j_` prefix).
fn identifier(name: &str) -> String {
    let mut s: String = name
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect();
    if !s.starts_with(|c: char| c.is_ascii_alphabetic()) {
        s.insert_str(0, "j_");
    }
    s
}

/// The robot's name in snake case, as the model's name.
fn snake_case(name: &str) -> String {
    let mut out = String::new();
    let mut prev_lower = false;
    for c in name.chars() {
        if c.is_ascii_uppercase() {
            if prev_lower {
                out.push('_');
            }
            out.push(c.to_ascii_lowercase());
            prev_lower = false;
        } else if c.is_ascii_alphanumeric() {
            out.push(c);
            prev_lower = c.is_ascii_lowercase() || c.is_ascii_digit();
        } else {
            if !out.ends_with('_') && !out.is_empty() {
                out.push('_');
            }
            prev_lower = false;
        }
    }
    let out = out.trim_matches('_').to_string();
    match out.chars().next() {
        Some(c) if c.is_ascii_alphabetic() => out,
        _ => format!("robot_{out}"),
    }
}

/// A TOML basic string.
fn toml_string(s: &str) -> String {
    toml::Value::String(s.to_string()).to_string()
}

/// A TOML array of strings.
fn toml_list(v: &[String]) -> String {
    let q: Vec<String> = v.iter().map(|s| toml_string(s)).collect();
    format!("[{}]", q.join(", "))
}

/// A float as TOML writes it (finite: the callers check).
fn float(v: f64) -> String {
    toml::Value::Float(v).to_string()
}

fn one_line(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// Where `<tag ... name="NAME"` opens in the text (0 when not found).
fn element_offset(text: &str, tag: &str, name: &str) -> usize {
    let open = format!("<{tag}");
    let mut from = 0;
    while let Some(i) = text[from..].find(&open) {
        let start = from + i;
        let end = text[start..].find('>').map_or(text.len(), |e| start + e);
        let head = &text[start..end];
        let after = head.as_bytes().get(open.len()).copied().unwrap_or(b' ');
        if after.is_ascii_whitespace()
            && (head.contains(&format!("name=\"{name}\""))
                || head.contains(&format!("name='{name}'")))
        {
            return start;
        }
        from = start + open.len();
    }
    0
}

/// Where the first `<tag` after `offset` opens (or `offset`).
fn element_offset_after(text: &str, offset: usize, tag: &str) -> usize {
    text.get(offset..)
        .and_then(|t| t.find(&format!("<{tag}")))
        .map_or(offset, |i| offset + i)
}

/// Whether the element `<outer ...>` opening at `offset` holds a `<child` before it closes.
fn element_has_child(text: &str, offset: usize, outer: &str, child: &str) -> bool {
    let Some(rest) = text.get(offset..) else {
        return false;
    };
    let head_end = rest.find('>').unwrap_or(rest.len());
    if rest[..head_end].ends_with('/') {
        return false;
    }
    let close = rest.find(&format!("</{outer}")).unwrap_or(rest.len());
    rest[..close].contains(&format!("<{child}"))
}
