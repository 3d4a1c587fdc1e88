//! The structured derivation against the expanded one (which is checked against the thesis'
//! printed matrices): every entry of both methods' M, C, G, Q, the energy, the contact rates
//! and the reactions, compared exactly by the randomized identity test.

mod common;

use unicycle_derive::graph::Id;
use unicycle_derive::{derive, identity, structured};

#[test]
fn structured_equals_expanded_on_the_thesis_models() {
    for name in common::MODELS {
        let model = common::load(name);
        let expanded = derive(&model).unwrap();
        let mut s = structured::derive(&model).unwrap();
        let e = &expanded.lagrange;
        let n = model.n();
        let mut pairs: Vec<(String, Id, Id)> = Vec::new();
        for rows in [s.newton_euler.clone(), s.lagrange.clone()] {
            for i in 0..n {
                for j in 0..n {
                    let want = s.graph.poly(&e.mass[i][j]);
                    pairs.push((format!("M[{i},{j}]"), rows.mass[i][j], want));
                }
                for (part, got, want) in [
                    ("C", rows.coriolis[i], &e.coriolis[i]),
                    ("G", rows.gravity[i], &e.gravity[i]),
                    ("Q", rows.forces[i], &e.forces[i]),
                ] {
                    let want = s.graph.poly(want);
                    pairs.push((format!("{part}[{i}]"), got, want));
                }
            }
        }
        let want = s.graph.poly(&expanded.energy);
        pairs.push(("energy".into(), s.energy, want));
        for (k, r) in expanded.contact_rates.iter().enumerate() {
            let want = s.graph.poly(r);
            pairs.push((format!("contact rate {k}"), s.contact_rates[k], want));
        }
        for (k, r) in expanded.reactions.iter().enumerate() {
            for (c, rc) in r.iter().enumerate() {
                let want = s.graph.poly(rc);
                pairs.push((format!("reaction {k}.{c}"), s.reactions[k][c], want));
            }
        }
        let a = identity::agree(&s.graph, &pairs, 3)
            .unwrap_or_else(|label| panic!("{name}: structured and expanded differ at {label}"));
        assert!(a.bound() < 1e-40, "{name}: {}", a.describe());
    }
}

/// The family's first member is the thesis' wheel with its rod, and its second (small enough
/// to expand) derives the same by both routes.
#[test]
fn the_chain_family_starts_at_wheel_frame_and_agrees_with_the_expanded_form() {
    use std::path::Path;
    use unicycle_derive::{family, Model};
    let chain = |n: usize| {
        Model::parse(Path::new("wheel_chain.toml"), &family::wheel_chain(n))
            .unwrap_or_else(|e| panic!("{e}"))
    };
    let one = derive(&chain(1)).unwrap();
    let bundled = derive(&common::load("wheel_frame")).unwrap();
    assert_eq!(one.lagrange.mass, bundled.lagrange.mass);
    assert_eq!(one.lagrange.coriolis, bundled.lagrange.coriolis);
    assert_eq!(one.lagrange.gravity, bundled.lagrange.gravity);
    assert_eq!(one.lagrange.forces, bundled.lagrange.forces);

    let model = chain(2);
    let expanded = derive(&model).unwrap();
    let mut s = structured::derive(&model).unwrap();
    let e = &expanded.newton_euler;
    let n = model.n();
    let mut pairs = Vec::new();
    for i in 0..n {
        for j in 0..n {
            let want = s.graph.poly(&e.mass[i][j]);
            pairs.push((format!("M[{i},{j}]"), s.newton_euler.mass[i][j], want));
        }
        let want = s.graph.poly(&e.coriolis[i]);
        pairs.push((format!("C[{i}]"), s.newton_euler.coriolis[i], want));
        let want = s.graph.poly(&e.gravity[i]);
        pairs.push((format!("G[{i}]"), s.newton_euler.gravity[i], want));
        let want = s.graph.poly(&e.forces[i]);
        pairs.push((format!("Q[{i}]"), s.newton_euler.forces[i], want));
    }
    identity::agree(&s.graph, &pairs, 3)
        .unwrap_or_else(|label| panic!("chain 2: structured and expanded differ at {label}"));
}

/// At six links (nine coordinates) the agreement is decided by the identity test alone; a
/// one-term difference injected into Newton–Euler's result must be caught, in any entry.
#[test]
fn a_perturbed_term_is_caught_at_six_links() {
    use std::path::Path;
    use unicycle_derive::ir::{Rational, Var};
    use unicycle_derive::{family, Model};
    let model = Model::parse(Path::new("wheel_chain_6.toml"), &family::wheel_chain(6)).unwrap();
    let mut s = structured::derive(&model).unwrap();
    let n = model.n();
    assert!(structured::agreement(&model, &s.graph, &s.newton_euler, &s.lagrange).is_ok());
    // 1e-9 · m2 · sin(beta3) · u_theta · u_beta6, once in C and once in M.
    let g = &mut s.graph;
    let tiny = g.num(Rational::new(1, 1_000_000_000).unwrap());
    let factors = [Var::Param(3), Var::Sin(5), Var::Rate(1), Var::Rate(n - 1)];
    let mut term = tiny;
    for v in factors {
        let x = g.var(v);
        term = g.mul(term, x);
    }
    let mut ne = s.newton_euler.clone();
    ne.coriolis[4] = g.add(ne.coriolis[4], term);
    let e = structured::agreement(&model, g, &ne, &s.lagrange).unwrap_err();
    assert!(e.to_string().contains("C[beta2] differs"), "{e}");

    let mut ne = s.newton_euler.clone();
    let cos_phi = g.var(Var::Cos(2));
    let small = g.mul(tiny, cos_phi);
    ne.mass[2][7] = g.add(ne.mass[2][7], small);
    let e = structured::agreement(&model, g, &ne, &s.lagrange).unwrap_err();
    assert!(e.to_string().contains("M[phi,beta5] differs"), "{e}");
}
