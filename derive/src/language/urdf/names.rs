//! Identifiers: link and joint names as the model language takes them (distinct; a link
//! named like a joint is `<name>_link`).

use std::collections::HashSet;

use super::read::Source;
use crate::error::Error;

/// The model's name of each joint and link.
pub(super) struct Names {
    pub joint_id: Vec<String>,
    pub link_id: Vec<String>,
}

impl Names {
    pub fn of(src: &Source<'_>) -> Result<Names, Error> {
        let robot = &src.robot;
        let at = |offset: usize, message: String| src.at(offset, message);
        let link_at = |name: &str| src.link_at(name);
        let joint_at = |name: &str| src.joint_at(name);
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
        Ok(Names { joint_id, link_id })
    }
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
pub(super) fn snake_case(name: &str) -> String {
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
