//! The Whipple bicycle benchmark (Meijaard, Papadopoulos, Ruina & Schwab 2007): the linearized
//! equations `M q̈ + v C1 q̇ + (g K0 + v² K2) q = f` in (lean, steer), obtained from the
//! nonlinear model derived from the model file (front contact, holonomic and rolling
//! constraints all derived), against the paper's published values (14 decimals).

use std::path::PathBuf;

use unicycle_derive::constrained::Constrained;
use unicycle_derive::{structured, Model};

fn model() -> Model {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/whipple.toml");
    Model::load(&path).unwrap_or_else(|e| panic!("{e}"))
}

const M: [[f64; 2]; 2] = [[80.81722, 2.31941332208709], [2.31941332208709, 0.29784188199686]];
const C1: [[f64; 2]; 2] = [[0.0, 33.86641391492494], [-0.85035641456978, 1.68540397397560]];
const K0: [[f64; 2]; 2] = [
    [-80.95, -2.59951685249872],
    [-2.59951685249872, -0.80329488458618],
];
const K2: [[f64; 2]; 2] = [[0.0, 76.59734589573222], [0.0, 2.65431523794604]];

#[test]
fn the_published_linearized_matrices_are_reproduced() {
    let m = model();
    let s = structured::derive(&m).unwrap_or_else(|e| panic!("{e}"));
    let c = Constrained::new(&s).unwrap_or_else(|e| panic!("{e}"));
    let idx = |name: &str| m.coords.iter().position(|c| c == name).unwrap();
    let p = |name: &str| m.params.iter().position(|q| q.name == name).unwrap();
    let params = m.default_values();
    let b = c
        .benchmark(
            &params,
            [idx("lean"), idx("steer")],
            idx("rear_wheel"),
            params[p("rR")],
            p("g"),
        )
        .unwrap_or_else(|e| panic!("{e}"));
    let mut worst = 0.0f64;
    for (name, got, want) in [("M", b.m, M), ("C1", b.c1, C1), ("K0", b.k0, K0), ("K2", b.k2, K2)] {
        for i in 0..2 {
            for j in 0..2 {
                let err = (got[i][j] - want[i][j]).abs();
                worst = worst.max(err);
                assert!(err <= 1e-12, "{name}[{i}][{j}] = {} (published {})", got[i][j], want[i][j]);
            }
        }
    }
    eprintln!("Whipple benchmark: worst absolute error {worst:.1e}");
}
