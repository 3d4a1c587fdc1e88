//! The model text: parameters (every URDF number named), coordinates, frames (origin,
//! rotation, motion), bodies, joints with their drives and dampers.

use std::fmt::Write as _;

use super::bodies::Bodies;
use super::names::{snake_case, Names};
use super::read::{element_offset_after, Source};
use super::tree::Tree;
use super::{Base, NEGLIGIBLE_INERTIA, UNIT_TOLERANCE};
use crate::error::Error;

/// The model text of the robot.
pub(super) fn write(
    src: &Source<'_>,
    tree: &Tree<'_>,
    names: &Names,
    bodies_of: &Bodies,
    base: &Base,
) -> Result<String, Error> {
    let robot = &src.robot;
    let text = src.text;
    let path = src.path;
    let at = |offset: usize, message: String| src.at(offset, message);
    let link_at = |name: &str| src.link_at(name);
    let joint_at = |name: &str| src.joint_at(name);
    let (links, parent_joint, root) = (&tree.links, &tree.parent_joint, tree.root);
    let order = tree.order.clone();
    let (joint_id, link_id) = (&names.joint_id, &names.link_id);
    let (body, massless) = (&bodies_of.body, &bodies_of.massless);
    let driven = |ji: usize| src.driven(ji);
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
    // A floating base: the root a body placed by a free joint from the ground.
    if base.free {
        let lid = &link_id[root];
        let link = &robot.links[root];
        // The free joint places it: no frame of its own (its frame is named after it). A
        // root without an inertial is a body of no mass, carrying the links welded to it
        // (ANYmal's `base` and its `base_inertia`), as Pinocchio's free flyer does.
        // Without an inertial the root must carry a massive link welded to it: else the free
        // joint would turn it with no inertia about a child joint's axis (M singular).
        if !body[root] {
            let mut welded = vec![false; robot.links.len()];
            welded[root] = true;
            for &l in &order {
                if let Some(ji) = parent_joint[l] {
                    let p = links[robot.joints[ji].parent.link.as_str()];
                    welded[l] = welded[p] && !src.movable(ji);
                }
            }
            if !(0..robot.links.len()).any(|l| l != root && welded[l] && body[l]) {
                return Err(at(
                    link_at(&link.name),
                    format!(
                        "root link '{}' has no <inertial> and no link with one is welded to it: a floating base (--base free) needs a mass of its own (its free joint would turn it about a child joint's axis with no inertia)",
                        link.name
                    ),
                ));
            }
        }
        let entry = match body[root] {
            true => body_entry(link, lid, &mut param, &at, text, &link_at)?.replacen(
                &format!("frame = {}\n", toml_string(lid)),
                "",
                1,
            ),
            false => format!("[[bodies]]\nname = {}\nmass = \"0\"\n\n", toml_string(lid)),
        };
        bodies.push_str(&entry);
        frame_of[root] = Some(lid.clone());
        let taken = |n: &str| joint_id.iter().chain(link_id.iter()).any(|x| x == n);
        let name = ["base", "root", "floating"]
            .into_iter()
            .find(|n| !taken(n))
            .unwrap_or("floating_base");
        let _ = writeln!(
            joints,
            "[[joints]]\nname = {}\nkind = \"free\"\nparent = \"ground\"\nchild = {}\n",
            toml_string(name),
            toml_string(lid)
        );
    }
    // What the joints on a massless root act on: the base's body; the ground, unless the
    // root rides on a moving base without one (then nothing carries them).
    let ground = match (&base.frame, &base.body) {
        // A floating root is always a body (of no mass without an inertial).
        _ if base.free => Some(link_id[root].clone()),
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
                        let target = mimicked(robot, m, ji);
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
                        let target = mimicked(robot, m, ji);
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
    // The frames the generated code places: the leaf links (an end effector, a foot), in
    // the tree's order; a leaf welded to the ground at its origin has no frame to give.
    let leaves: Vec<String> = order
        .iter()
        .filter(|&&l| {
            !robot
                .joints
                .iter()
                .any(|j| links[j.parent.link.as_str()] == l)
        })
        .filter_map(|&l| frame_of[l].clone())
        .collect();
    let _ = writeln!(out, "frames_out = {}", toml_list(&leaves));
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

/// The joint that `m` (of joint `ji`) follows (checked to exist before).
fn mimicked(robot: &urdf_rs::Robot, m: &urdf_rs::Mimic, ji: usize) -> usize {
    robot
        .joints
        .iter()
        .position(|k| k.name == m.joint)
        .unwrap_or(ji)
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
