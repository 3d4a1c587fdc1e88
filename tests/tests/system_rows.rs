//! The set of model functions is written once: the generator's table
//! (`unicycle_codegen::table::ROWS`), from which the `Dynamics` trait and the interpreted tapes
//! are printed. The simulation's `unicycle_sim::System` (by hand: run-time sizes, slices in,
//! vectors out) takes what simulation, linearization and LQR need. Every row of the trait is
//! either a `System` method of the same name or listed below with the reason it is not, so that
//! a new row is a decision rather than an omission.

use unicycle_codegen::table::ROWS;

/// Trait rows `System` does not have, and where they are served instead.
const NOT_IN_SYSTEM: &[(&str, &str)] = &[
    ("coriolis", "System::rhs gives Q - C - G in one pass"),
    ("gravity", "System::rhs gives Q - C - G in one pass"),
    (
        "generalized_forces",
        "System::rhs gives Q - C - G in one pass",
    ),
    (
        "holonomic",
        "System::holonomic_residual and make_consistent use it",
    ),
    ("holonomic_jacobian", "System::make_consistent uses it"),
    (
        "momentum",
        "not needed to simulate; the trait and C have it",
    ),
    (
        "frame_placement",
        "task space: the CLI's and Python's kinematics",
    ),
    (
        "frame_kinematics",
        "task space: the CLI's and Python's kinematics",
    ),
    (
        "com_kinematics",
        "task space: the CLI's and Python's kinematics",
    ),
    (
        "frame_jacobian",
        "task space: the CLI's and Python's kinematics",
    ),
    (
        "frame_acceleration_bias",
        "task space: the CLI's and Python's kinematics",
    ),
    (
        "center_of_mass",
        "task space: the CLI's and Python's kinematics",
    ),
    (
        "com_jacobian",
        "task space: the CLI's and Python's kinematics",
    ),
    (
        "centroidal_momentum_matrix",
        "task space: the CLI's and Python's kinematics",
    ),
];

#[test]
fn every_trait_row_is_a_system_method_or_listed() {
    let system = include_str!("../../sim/src/system.rs");
    let mut missing = Vec::new();
    let mut stale = Vec::new();
    for row in ROWS.iter().filter(|r| r.in_trait) {
        let name = row.name();
        let method = system.contains(&format!("fn {name}("));
        let listed = NOT_IN_SYSTEM.iter().any(|(n, _)| *n == name);
        if !method && !listed {
            missing.push(name);
        }
        if method && listed {
            stale.push(name);
        }
    }
    assert!(
        missing.is_empty(),
        "trait rows neither in sim::System nor in NOT_IN_SYSTEM: {missing:?}"
    );
    assert!(
        stale.is_empty(),
        "rows in NOT_IN_SYSTEM that System now has: {stale:?}"
    );
    // Every listed name is a row of the trait (no leftovers of renamed rows).
    for (name, _) in NOT_IN_SYSTEM {
        assert!(
            ROWS.iter().any(|r| r.in_trait && r.name() == *name),
            "{name} is listed but is no trait row"
        );
    }
}
