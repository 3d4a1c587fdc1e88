//! Derive, don't declare: a model file that gives only frames, bodies (mass, inertia, torque,
//! rotor spin), joints (with their axis) and rolling constraints derives the angular
//! velocities, the joints' reaction-moment directions, the housing moments, the generalized
//! forces and the transformations itself — and for the thesis' wheel_frame the equations equal
//! the bundled ones, where all of these are written. Written values are checked: a wrong one is
//! reported at its file, line and column, with the derived value.

mod common;

use std::path::Path;

use unicycle_derive::{derive, Error, Model};

fn bundled_text(name: &str) -> String {
    std::fs::read_to_string(common::model_path(name)).unwrap()
}

/// wheel_frame.toml without anything the tool derives.
fn minimal_wheel_frame() -> String {
    minimal("wheel_frame")
}

/// A bundled model file without anything the tool derives.
fn minimal(name: &str) -> String {
    let text = bundled_text(name);
    let mut out = String::new();
    let mut skipping = false;
    for line in text.lines() {
        if line.starts_with('[') {
            skipping = ["[generalized_forces]", "[transformations]", "[printed]"].contains(&line);
        }
        if skipping {
            continue;
        }
        let derived = [
            "angular_velocity",
            "frame_angular_velocity",
            "euler",
            "thesis",
            "moments",
        ];
        if derived.iter().any(|k| line.starts_with(&format!("{k} = "))) {
            continue;
        }
        if let Some(rest) = line.strip_prefix("spin = ") {
            // Keep the rotor's coordinate and axis; drop the housing directions.
            let cut = rest.find(", housing").unwrap_or(rest.len() - 2);
            out.push_str(&format!("spin = {} }}\n", &rest[..cut]));
            continue;
        }
        out.push_str(line);
        out.push('\n');
    }
    // The joint's axis stays: it is what the moments are derived from.
    assert!(
        out.contains("axis = \"Y\"\nthesis")
            || out.contains("forces = [\"S_X\", \"S_Y\", \"S_Z\"]\naxis = \"Y\""),
        "{out}"
    );
    out
}

fn parse(text: &str) -> Result<Model, Error> {
    Model::parse(Path::new("models/wheel_frame.toml"), text)
}

#[test]
fn minimal_unicycle_gives_the_bundled_equations() {
    // Two gyrostats: the wheel, whose non-spinning frame cannot turn about one direction, and
    // the reaction disk, whose frame (the rod's) turns every way; both housings derived.
    let text = minimal("unicycle");
    let written: String = text
        .lines()
        .filter(|l| !l.starts_with('#'))
        .collect::<Vec<_>>()
        .join("\n");
    assert!(
        !written.contains("housing") && !written.contains("angular_velocity"),
        "{written}"
    );
    let m =
        Model::parse(Path::new("models/unicycle.toml"), &text).unwrap_or_else(|e| panic!("{e}"));
    let minimal = derive(&m).unwrap_or_else(|e| panic!("{e}"));
    let bundled = derive(&common::load("unicycle")).unwrap();
    assert_eq!(minimal.lagrange.canonical(), bundled.lagrange.canonical());
    assert_eq!(
        minimal.newton_euler.canonical(),
        bundled.newton_euler.canonical()
    );
    assert_eq!(minimal.reactions, bundled.reactions);
}

#[test]
fn a_wrong_housing_direction_is_rejected_where_it_is_written() {
    let text = bundled_text("wheel_frame").replacen(
        "housing = [[\"0\", \"cos(theta)\", \"-sin(theta)\"]]",
        "housing = [[\"0\", \"sin(theta)\", \"cos(theta)\"]]",
        1,
    );
    let e = error_at(&text, "housing = [[\"0\", \"sin(theta)\"");
    assert!(e.contains("body 'wheel': housing moment direction [0, sin(theta), cos(theta)] is not along the derived one"), "{e}");
}

#[test]
fn minimal_wheel_frame_gives_the_bundled_equations() {
    let text = minimal_wheel_frame();
    let written: String = text
        .lines()
        .filter(|l| !l.starts_with('#'))
        .collect::<Vec<_>>()
        .join("\n");
    for gone in [
        "angular_velocity",
        "moments",
        "housing",
        "[generalized_forces]",
        "[transformations]",
        "thesis",
    ] {
        assert!(!written.contains(gone), "{gone} still written:\n{written}");
    }
    let minimal =
        derive(&parse(&text).unwrap_or_else(|e| panic!("{e}"))).unwrap_or_else(|e| panic!("{e}"));
    let bundled = derive(&common::load("wheel_frame")).unwrap();
    assert_eq!(minimal.lagrange.canonical(), bundled.lagrange.canonical());
    assert_eq!(
        minimal.newton_euler.canonical(),
        bundled.newton_euler.canonical()
    );
    assert_eq!(minimal.energy, bundled.energy);
    assert_eq!(minimal.reactions, bundled.reactions);
}

/// The error of deriving `text`, which must point at `needle`'s line (1-based).
fn error_at(text: &str, needle: &str) -> String {
    let want_line = text
        .lines()
        .position(|l| l.contains(needle))
        .expect("needle")
        + 1;
    let e = match parse(text) {
        Err(e) => e,
        Ok(m) => derive(&m).expect_err("rejected"),
    };
    let s = e.to_string();
    match e {
        Error::Model { line, column, .. } => {
            assert_eq!(line, want_line, "{s}");
            assert!(column >= 1);
        }
        other => panic!("no position: {other}"),
    }
    s
}

#[test]
fn a_wrong_spin_component_is_rejected_where_it_is_written() {
    // The sign of the rotor's spin in the wheel's angular velocity: both methods would agree on
    // the wrong equations, so only the check against the kinematics catches it.
    let text = bundled_text("wheel_frame").replacen(
        "\"psi_dot + phi_dot*sin(theta)\"",
        "\"-psi_dot + phi_dot*sin(theta)\"",
        1,
    );
    let e = error_at(&text, "-psi_dot + phi_dot*sin(theta)");
    assert!(
        e.contains("body 'wheel': angular_velocity[1] does not match the kinematics"),
        "{e}"
    );
    assert!(
        e.contains("plus psi_dot about Y gives sin(theta)*phi_dot + psi_dot"),
        "{e}"
    );
}

#[test]
fn a_wrong_frame_rate_is_rejected_where_it_is_written() {
    let text = bundled_text("wheel_frame").replacen(
        "frame_angular_velocity = [\"theta_dot\", \"phi_dot*sin(theta)\", \"phi_dot*cos(theta)\"]",
        "frame_angular_velocity = [\"theta_dot\", \"phi_dot*sin(theta)\", \"phi_dot\"]",
        1,
    );
    let e = error_at(&text, "\"phi_dot\"]");
    assert!(
        e.contains("frame_angular_velocity[2] does not match the kinematics"),
        "{e}"
    );
    assert!(e.contains("gives cos(theta)*phi_dot"), "{e}");
}

#[test]
fn a_wrong_generalized_force_is_rejected_where_it_is_written() {
    let text = bundled_text("wheel_frame").replacen("beta = \"-tau2\"", "beta = \"tau2\"", 1);
    let e = error_at(&text, "beta = \"tau2\"");
    assert!(
        e.contains(
            "generalized force for 'beta' is declared as tau2, but the applied torques and forces give -tau2"
        ),
        "{e}"
    );
}

#[test]
fn a_wrong_moment_direction_is_rejected_where_it_is_written() {
    let text = bundled_text("wheel_frame").replacen(
        "moments = [[\"1\", \"0\", \"0\"], [\"0\", \"0\", \"1\"]]",
        "moments = [[\"1\", \"0\", \"0\"], [\"0\", \"1\", \"0\"]]",
        1,
    );
    let e = error_at(&text, "moments = [[");
    assert!(
        e.contains("joint 'axle': the reaction moments of a joint turning about Y are along"),
        "{e}"
    );
    // The bundled file writes the axis and the right moments: accepted.
    assert!(bundled_text("wheel_frame").contains("axis = \"Y\"\nmoments = [["));
    derive(&common::load("wheel_frame")).unwrap();
}
