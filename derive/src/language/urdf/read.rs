//! The URDF's text checked before parsing (nesting, numbers: [`super::scan`]), parsed by
//! `urdf-rs`, and bounded; where its elements are written, for errors that name their line.

use std::path::Path;

use crate::error::Error;

/// A parsed URDF with its text and path: every later phase's errors point into the text.
pub(super) struct Source<'a> {
    pub path: &'a Path,
    pub text: &'a str,
    pub robot: urdf_rs::Robot,
}

impl<'a> Source<'a> {
    /// Checks, parses and bounds the URDF `text` of `path`.
    pub fn read(path: &'a Path, text: &'a str) -> Result<Source<'a>, Error> {
        let at = |offset: usize, message: String| Error::at(path, text, offset, message);
        // Nesting bounded and numbers checked before the parser, which recurses per element
        // and tells its errors without a place.
        super::scan::scan(text).map_err(|(offset, why)| at(offset, why))?;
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
        Ok(Source { path, text, robot })
    }

    /// An error at byte `offset` of the URDF.
    pub fn at(&self, offset: usize, message: String) -> Error {
        Error::at(self.path, self.text, offset, message)
    }

    /// Where `<link name="NAME"` opens (0 when not found).
    pub fn link_at(&self, name: &str) -> usize {
        element_offset(self.text, "link", name)
    }

    /// Where `<joint name="NAME"` opens (0 when not found).
    pub fn joint_at(&self, name: &str) -> usize {
        element_offset(self.text, "joint", name)
    }

    /// Whether joint `ji` moves (is not fixed).
    pub fn movable(&self, ji: usize) -> bool {
        self.robot.joints[ji].joint_type != urdf_rs::JointType::Fixed
    }

    /// Whether joint `ji` has a coordinate and a drive of its own (a mimic joint follows
    /// another's).
    pub fn driven(&self, ji: usize) -> bool {
        self.movable(ji) && self.robot.joints[ji].mimic.is_none()
    }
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
pub(super) fn element_offset_after(text: &str, offset: usize, tag: &str) -> usize {
    text.get(offset..)
        .and_then(|t| t.find(&format!("<{tag}")))
        .map_or(offset, |i| offset + i)
}

/// Whether the element `<outer ...>` opening at `offset` holds a `<child` before it closes.
pub(super) fn element_has_child(text: &str, offset: usize, outer: &str, child: &str) -> bool {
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
