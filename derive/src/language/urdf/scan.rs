//! A pass over a URDF's text before the XML parser sees it. The parser (urdf-rs, through
//! serde) recurses once per nested element and reports its errors without a place: a file of
//! 100,000 nested elements would overflow the stack, and a malformed number would be told at
//! `1:1`. This pass bounds the nesting and checks every numeric attribute URDF defines, each
//! problem told at its element's offset (the caller turns it into `file:line:column`). It also
//! checks what the parser would refuse without a place: elements not properly nested, a
//! required attribute missing, a joint type URDF does not define, a joint without its links.

/// Elements nested deeper than this are refused (real URDFs nest 5 deep: robot, link,
/// visual, geometry, mesh; Gazebo extensions a few more).
pub const MAX_NESTING: usize = 100;

/// The attributes URDF reads as numbers (a list of them, separated by spaces), on the
/// elements that carry them.
const NUMERIC: [(&str, &[&str]); 14] = [
    ("origin", &["xyz", "rpy"]),
    ("mass", &["value"]),
    ("inertia", &["ixx", "ixy", "ixz", "iyy", "iyz", "izz"]),
    ("axis", &["xyz"]),
    ("limit", &["lower", "upper", "effort", "velocity"]),
    ("dynamics", &["damping", "friction"]),
    ("mimic", &["multiplier", "offset"]),
    ("calibration", &["rising", "falling"]),
    (
        "safety_controller",
        &[
            "soft_lower_limit",
            "soft_upper_limit",
            "k_position",
            "k_velocity",
        ],
    ),
    ("box", &["size"]),
    ("cylinder", &["radius", "length"]),
    ("sphere", &["radius"]),
    ("mesh", &["scale"]),
    ("color", &["rgba"]),
];

/// A problem at a byte offset of the text.
pub type Problem = (usize, String);

/// Attributes URDF requires, on elements in their place (`parent` the enclosing element):
/// a link's and a joint's of the robot, a joint's parent and child links, an inertial's mass
/// and inertia.
const REQUIRED: [(&str, &str, &[&str]); 6] = [
    ("robot", "link", &["name"]),
    ("robot", "joint", &["name", "type"]),
    ("joint", "parent", &["link"]),
    ("joint", "child", &["link"]),
    ("inertial", "mass", &["value"]),
    (
        "inertial",
        "inertia",
        &["ixx", "ixy", "ixz", "iyy", "iyz", "izz"],
    ),
];

/// The joint types URDF defines.
const JOINT_TYPES: [&str; 7] = [
    "revolute",
    "continuous",
    "prismatic",
    "fixed",
    "floating",
    "planar",
    "spherical",
];

/// An element being read: its name, where its tag opens, the elements it holds.
struct Open<'a> {
    name: &'a str,
    at: usize,
    children: Vec<&'a str>,
}

/// Checks the structure, the nesting, the required attributes, the joint types and the
/// numeric attributes of a URDF's text, each problem at its element.
pub fn scan(text: &str) -> Result<(), Problem> {
    let line = |offset: usize| crate::error::line_col(text, offset).0;
    let mut stack: Vec<Open<'_>> = Vec::new();
    let mut i = 0;
    while let Some(k) = text[i..].find('<') {
        let start = i + k;
        let rest = &text[start..];
        // Comments, processing instructions, CDATA and declarations hold no elements.
        let skip = [
            ("<!--", "-->"),
            ("<?", "?>"),
            ("<![CDATA[", "]]>"),
            ("<!", ">"),
        ]
        .into_iter()
        .find(|(open, _)| rest.starts_with(open));
        if let Some((open, close)) = skip {
            match rest[open.len()..].find(close) {
                Some(e) => i = start + open.len() + e + close.len(),
                None => return Err((start, format!("'{open}' is not closed"))),
            }
            continue;
        }
        let end =
            tag_end(rest).ok_or((start, "an element's tag is not closed by '>'".to_string()))?;
        let tag = &rest[1..end];
        i = start + end + 1;
        if let Some(closing) = tag.strip_prefix('/') {
            let closing = closing.trim();
            let Some(open) = stack.pop() else {
                return Err((start, format!("</{closing}> closes no element")));
            };
            if open.name != closing {
                return Err((
                    start,
                    format!(
                        "</{closing}> closes <{}> of line {} (elements not properly nested)",
                        open.name,
                        line(open.at)
                    ),
                ));
            }
            let in_robot = stack.last().is_some_and(|p| p.name == "robot");
            if open.name == "joint" && in_robot {
                for needed in ["parent", "child"] {
                    if !open.children.contains(&needed) {
                        return Err((open.at, format!("<joint> has no <{needed}>")));
                    }
                }
            }
            continue;
        }
        let name_len = tag
            .find(|c: char| c.is_whitespace() || c == '/')
            .unwrap_or(tag.len());
        let name = &tag[..name_len];
        let attrs = attributes(&tag[name_len..]);
        let parent = stack.last().map(|p| p.name);
        if let Some((_, _, needed)) = REQUIRED
            .iter()
            .find(|(p, n, _)| Some(*p) == parent && *n == name)
        {
            if let Some(missing) = needed.iter().find(|a| !attrs.iter().any(|(k, _)| k == *a)) {
                return Err((start, format!("<{name}> has no attribute '{missing}'")));
            }
        }
        if name == "joint" && parent == Some("robot") {
            let kind = attrs
                .iter()
                .find(|(k, _)| *k == "type")
                .map_or("", |(_, v)| *v);
            if !JOINT_TYPES.contains(&kind) {
                return Err((
                    start,
                    format!(
                        "<joint type=\"{}\">: not a URDF joint type (one of {})",
                        crate::escape::line(&crate::loader::shorten(kind)),
                        JOINT_TYPES.join(", ")
                    ),
                ));
            }
        }
        if let Some(top) = stack.last_mut() {
            top.children.push(name);
        }
        if !tag.ends_with('/') {
            if stack.len() >= MAX_NESTING {
                return Err((
                    start,
                    format!("elements nest deeper than the limit of {MAX_NESTING} levels"),
                ));
            }
            stack.push(Open {
                name,
                at: start,
                children: Vec::new(),
            });
        }
        let Some((_, numeric)) = NUMERIC.iter().find(|(n, _)| *n == name) else {
            continue;
        };
        for (attr, value) in attrs {
            if !numeric.contains(&attr) {
                continue;
            }
            if let Some(bad) = value.split_whitespace().find(|t| t.parse::<f64>().is_err()) {
                return Err((
                    start,
                    format!(
                        "<{name} {attr}=\"{}\">: '{}' is not a number",
                        crate::escape::line(&crate::loader::shorten(value)),
                        crate::escape::line(&crate::loader::shorten(bad))
                    ),
                ));
            }
        }
    }
    if let Some(open) = stack.last() {
        return Err((open.at, format!("<{}> is never closed", open.name)));
    }
    Ok(())
}

/// The end of a tag (its `>`), outside quoted attribute values.
fn tag_end(rest: &str) -> Option<usize> {
    let mut quote = None;
    for (k, c) in rest.char_indices().skip(1) {
        match (quote, c) {
            (None, '"' | '\'') => quote = Some(c),
            (Some(q), _) if c == q => quote = None,
            (None, '>') => return Some(k),
            _ => {}
        }
    }
    None
}

/// The `name="value"` pairs of a tag's text after its name (quotes `"` or `'`).
fn attributes(mut s: &str) -> Vec<(&str, &str)> {
    let mut out = Vec::new();
    while let Some(eq) = s.find('=') {
        let name = s[..eq].trim();
        let after = s[eq + 1..].trim_start();
        let Some(q) = after.chars().next().filter(|c| *c == '"' || *c == '\'') else {
            break;
        };
        let Some(close) = after[1..].find(q) else {
            break;
        };
        out.push((name, &after[1..1 + close]));
        s = &after[close + 2..];
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nesting_and_numbers_are_checked_with_their_place() {
        let deep = format!("<robot>{}</robot>", "<a>".repeat(100_000));
        let (at, why) = scan(&deep).unwrap_err();
        assert!(why.contains("nest deeper"), "{why}");
        assert_eq!(at, 7 + 3 * (MAX_NESTING - 1));
        let text =
            "<robot name='r'>\n <link name=\"a\">\n  <inertial>\n   <mass value=\"0x10\"/>\n";
        let (at, why) = scan(text).unwrap_err();
        assert_eq!(&text[at..at + 5], "<mass");
        assert!(why.contains("'0x10' is not a number"), "{why}");
        let ok = "<?xml version='1.0'?><!-- <a <b --><robot><origin xyz='1e-3 0 -2.5' rpy=\"0 0 0\"/>\
                  <limit effort='10' lower=\"-1\" upper='1' velocity='2'/><mass value='1'/></robot>";
        // Structure, required attributes and joint types, at the element.
        let at = |t: &str, what: &str| {
            let (offset, why) = scan(t).unwrap_err();
            assert!(why.contains(what), "{why}");
            offset
        };
        let t = "<robot name='r'>\n  <link name='a'>\n  <link name='b'/>\n</robot>\n";
        assert_eq!(
            at(t, "closes <link> of line 2"),
            t.find("</robot>").unwrap()
        );
        let t = "<robot name='r'>\n  <link/>\n</robot>";
        assert_eq!(at(t, "no attribute 'name'"), t.find("<link").unwrap());
        let t = "<robot name='r'><joint name='j' type='hinge'><parent link='a'/><child link='b'/></joint></robot>";
        assert_eq!(at(t, "not a URDF joint type"), t.find("<joint").unwrap());
        let t = "<robot name='r'><joint name='j' type='fixed'><child link='b'/></joint></robot>";
        assert_eq!(at(t, "has no <parent>"), t.find("<joint").unwrap());
        assert!(scan("<robot name='r'><link name='a'>")
            .unwrap_err()
            .1
            .contains("never closed"));
        // A transmission's joint is no robot joint: it has no type.
        assert_eq!(
            scan("<robot name='r'><transmission name='t'><joint name='j'/></transmission></robot>"),
            Ok(())
        );
        assert_eq!(scan(ok), Ok(()));
        // A '>' inside a quoted value does not end the tag.
        assert_eq!(scan("<robot name='a>b'><mass value='2'/></robot>"), Ok(()));
        assert!(scan("<robot><origin xyz='0 0 x'/>")
            .unwrap_err()
            .1
            .contains("'x'"));
        assert!(scan("<robot><!-- open")
            .unwrap_err()
            .1
            .contains("not closed"));
    }
}
