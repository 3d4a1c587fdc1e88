//! The derived mass matrices and gravity vectors equal the thesis' printed ones exactly
//! ((2-48), (2-50), (3-50), (3-52), (4-53), (4-55)), after sin² + cos² = 1.
#![allow(clippy::needless_range_loop)] // entries are compared by row and column

mod common;

use std::collections::BTreeMap;

use serde::Deserialize;
use unicycle_derive::{derive, normal_forms};

#[derive(Deserialize)]
struct Printed {
    equation_mass: String,
    equation_gravity: String,
    mass: Vec<[String; 3]>,
    gravity: Vec<String>,
}

fn printed() -> BTreeMap<String, Printed> {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/thesis_printed.toml"
    );
    toml::from_str(&std::fs::read_to_string(path).expect("test data")).expect("valid test data")
}

#[test]
fn mass_matrices_are_symmetric() {
    for name in common::MODELS {
        let d = derive(&common::load(name)).unwrap();
        let m = &d.lagrange.mass;
        for i in 0..m.len() {
            for j in 0..i {
                assert_eq!(m[i][j], m[j][i], "{name}: M[{i}][{j}] != M[{j}][{i}]");
            }
        }
    }
}

#[test]
fn mass_and_gravity_equal_the_printed_thesis() {
    for (name, p) in printed() {
        let model = common::load(&name);
        let d = derive(&model).unwrap();
        let n = model.n();
        let idx = |q: &str| {
            model
                .coords
                .iter()
                .position(|c| c == q)
                .expect("coordinate")
        };
        // Printed matrix: listed upper-triangle entries, mirrored; all others zero.
        let mut texts = vec![vec!["0".to_string(); n]; n];
        for [a, b, e] in &p.mass {
            texts[idx(a)][idx(b)] = e.clone();
            texts[idx(b)][idx(a)] = e.clone();
        }
        let asts: Vec<_> = texts
            .iter()
            .flatten()
            .chain(&p.gravity)
            .map(|t| {
                model
                    .expression(t)
                    .unwrap_or_else(|e| panic!("test data: {e}"))
            })
            .collect();
        let forms = normal_forms(&model, &asts).unwrap();
        let names = model.names();
        for i in 0..n {
            for j in 0..n {
                let printed = &forms[i * n + j];
                let derived = &d.lagrange.mass[i][j];
                assert_eq!(
                    printed,
                    derived,
                    "{name} ({}): M[{},{}] printed {} but derived {}",
                    p.equation_mass,
                    model.coords[i],
                    model.coords[j],
                    printed.display(&names),
                    derived.display(&names)
                );
            }
            let printed = &forms[n * n + i];
            assert_eq!(
                printed,
                &d.lagrange.gravity[i],
                "{name} ({}): G[{}] printed {} but derived {}",
                p.equation_gravity,
                model.coords[i],
                printed.display(&names),
                d.lagrange.gravity[i].display(&names)
            );
        }
    }
}

#[test]
fn a_wrong_printed_entry_is_caught() {
    // The comparison must be able to fail: perturb (2-48)'s M[phi,phi] by the sign of Iw3.
    let model = common::load("wheel");
    let d = derive(&model).unwrap();
    let wrong = model
        .expression("m*R^2 + Iw2 + (-Iw3 - Iw2 - m*R^2)*cos(theta)^2")
        .unwrap();
    let right = model
        .expression(
            "m*R^2 + Iw2 + (Iw3 - Iw2 - m*R^2)*(1 - sin(theta)^2)*(sin(theta)^2 + cos(theta)^2)",
        )
        .unwrap();
    let forms = normal_forms(&model, &[wrong, right]).unwrap();
    assert_ne!(forms[0], d.lagrange.mass[2][2]);
    // An equal expression written with sin^2 and cos^2 differently has the same normal form.
    assert_eq!(forms[1], d.lagrange.mass[2][2]);
}
