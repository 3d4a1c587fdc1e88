//! Which links are bodies: moving, with an inertial; or moved by a joint of their own without
//! one where a link with mass hangs below (a massless link between joints); masses checked.

use super::read::{element_has_child, element_offset_after, Source};
use super::tree::Tree;
use super::Base;
use crate::error::Error;

/// Per link: whether it is a body, and whether a massless one (a frame for its joint).
pub(super) struct Bodies {
    pub body: Vec<bool>,
    pub massless: Vec<bool>,
}

impl Bodies {
    pub fn of(src: &Source<'_>, tree: &Tree<'_>, base: &Base) -> Result<Bodies, Error> {
        let robot = &src.robot;
        let text = src.text;
        let at = |offset: usize, message: String| src.at(offset, message);
        let link_at = |name: &str| src.link_at(name);
        let (links, parent_joint, root) = (&tree.links, &tree.parent_joint, tree.root);
        let order = tree.order.clone();
        // What moves: a link moves when a joint with a coordinate lies between it and the root.
        let movable = |ji: usize| src.movable(ji);
        let driven = |ji: usize| src.driven(ji);
        let mut moves = vec![false; robot.links.len()];
        moves[root] = base.frame.is_some() || base.free;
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
        Ok(Bodies { body, massless })
    }
}
