//! The links and the tree the joints make of them: every name defined once, one parent joint
//! per link, one root, the joints' kinds, mimics, numbers and axes checked, the links in
//! depth-first order from the root (a link's children in the order of their joints' names,
//! urdfdom's and so Pinocchio's), the loader's limits said in the URDF's terms.

use std::collections::{HashMap, HashSet};

use super::read::{element_offset_after, Source};
use super::Base;
use crate::error::Error;

/// The robot's tree.
pub(super) struct Tree<'a> {
    /// Link index by name.
    pub links: HashMap<&'a str, usize>,
    /// Per link, the joint it hangs from (none for the root).
    pub parent_joint: Vec<Option<usize>>,
    pub root: usize,
    /// The links, depth-first from the root.
    pub order: Vec<usize>,
}

impl<'a> Tree<'a> {
    pub fn of(src: &'a Source<'_>, base: &Base) -> Result<Tree<'a>, Error> {
        let robot = &src.robot;
        let text = src.text;
        let at = |offset: usize, message: String| src.at(offset, message);
        let link_at = |name: &str| src.link_at(name);
        let joint_at = |name: &str| src.joint_at(name);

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

        if movable_joints.is_empty() && base.frame.is_none() && !base.free {
            return Err(at(
                0,
                format!(
                    "robot '{}' has no revolute, continuous or prismatic joint: welded to the ground, it does not move (import it in a model file with a moving `base`, e.g. a quadrotor's)",
                    robot.name
                ),
            ));
        }
        Ok(Tree {
            links,
            parent_joint,
            root,
            order,
        })
    }
}

/// The largest multiplier of a turning mimic joint (n rotations by its coordinate).
const MAX_MULTIPLIER: i32 = 4;

/// A turning mimic joint's multiplier that is a whole number, not zero, at most
/// [`MAX_MULTIPLIER`].
fn whole_multiplier(m: f64) -> bool {
    m == m.round() && m != 0.0 && m.abs() <= f64::from(MAX_MULTIPLIER)
}
