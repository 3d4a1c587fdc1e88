//! The thesis' printed unicycle mass matrix (4-53), evaluated numerically, equals the
//! generated `mass_matrix` at random states.

use rand::{rngs::StdRng, Rng, SeedableRng};
use serde::Deserialize;
use std::collections::BTreeMap;
use unicycle_derive::{normal_forms, Values};
use unicycle_dynamics::unicycle::{Model, Params};
use unicycle_tests::{derived, root};

#[derive(Deserialize)]
struct Printed {
    mass: Vec<[String; 3]>,
}

#[test]
fn printed_4_53_equals_generated_mass_matrix() {
    let path = root().join("derive/tests/data/thesis_printed.toml");
    let all: BTreeMap<String, Printed> =
        toml::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let d = derived("unicycle");
    let model = &d.model;
    let entries = &all["unicycle"].mass;
    let asts: Vec<_> = entries
        .iter()
        .map(|[_, _, e]| model.expression(e).unwrap())
        .collect();
    let printed = normal_forms(model, &asts).unwrap();
    let idx = |q: &str| model.coords.iter().position(|c| c == q).unwrap();
    let mut rng = StdRng::seed_from_u64(5);
    for _ in 0..100 {
        let pv: Vec<f64> = Params::default()
            .to_array()
            .iter()
            .map(|v| v * rng.random_range(0.5..1.5))
            .collect();
        let rt = Model::new(Params::from_array(pv.clone().try_into().unwrap())).unwrap();
        let q: [f64; 5] = core::array::from_fn(|_| rng.random_range(-3.0..3.0));
        let m = rt.mass_matrix(&q);
        let coords: Vec<f64> = q.iter().copied().chain([0.0, 0.0]).collect();
        let v = Values {
            params: &pv,
            coords: &coords,
            rates: &[],
            accels: &[],
            inputs: &[],
            extras: &[],
        };
        let mut listed = vec![vec![false; 5]; 5];
        for ([a, b, _], p) in entries.iter().zip(&printed) {
            let (i, j) = (idx(a), idx(b));
            listed[i][j] = true;
            listed[j][i] = true;
            let want = p.eval(&v);
            assert!(
                (m[i][j] - want).abs() <= 1e-12 * (1.0 + want.abs()),
                "Mass_{}{}: {} vs {want}",
                i + 1,
                j + 1,
                m[i][j]
            );
            assert_eq!(m[i][j], m[j][i]);
        }
        for i in 0..5 {
            for j in 0..5 {
                if !listed[i][j] {
                    assert_eq!(m[i][j], 0.0, "Mass_{}{} is printed as 0", i + 1, j + 1);
                }
            }
        }
    }
}
