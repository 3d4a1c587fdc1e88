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
            for c in 0..3 {
                let want = s.graph.poly(&r[c]);
                pairs.push((format!("reaction {k}.{c}"), s.reactions[k][c], want));
            }
        }
        let a = identity::agree(&s.graph, &pairs, 3)
            .unwrap_or_else(|label| panic!("{name}: structured and expanded differ at {label}"));
        assert!(a.bound() < 1e-40, "{name}: {}", a.describe());
    }
}
