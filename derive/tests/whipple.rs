//! The Whipple bicycle benchmark (Meijaard, Papadopoulos, Ruina & Schwab 2007): the linearized
//! equations `M q̈ + v C1 q̇ + (g K0 + v² K2) q = f` in (lean, steer), obtained from the
//! nonlinear model derived from the model file (front contact, holonomic and rolling
//! constraints all derived), against the paper's published values (14 decimals).

use std::path::PathBuf;

use unicycle_derive::constrained::Constrained;
use unicycle_derive::{structured, Model};

fn model() -> Model {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../models/whipple.toml");
    Model::load(&path).unwrap_or_else(|e| panic!("{e}"))
}

const M: [[f64; 2]; 2] = [
    [80.81722, 2.31941332208709],
    [2.31941332208709, 0.29784188199686],
];
const C1: [[f64; 2]; 2] = [
    [0.0, 33.86641391492494],
    [-0.85035641456978, 1.68540397397560],
];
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
    for (name, got, want) in [
        ("M", b.m, M),
        ("C1", b.c1, C1),
        ("K0", b.k0, K0),
        ("K2", b.k2, K2),
    ] {
        for i in 0..2 {
            for j in 0..2 {
                let err = (got[i][j] - want[i][j]).abs();
                worst = worst.max(err);
                assert!(
                    err <= 1e-12,
                    "{name}[{i}][{j}] = {} (published {})",
                    got[i][j],
                    want[i][j]
                );
            }
        }
    }
    eprintln!("Whipple benchmark: worst absolute error {worst:.1e}");
}

/// The eigenvalues of the linearization at each speed (Table 2 of the paper), and the speeds
/// where the weave becomes stable and the capsize unstable: the self-stable range.
#[test]
fn eigenvalues_and_the_self_stable_range_are_the_papers() {
    use nalgebra::{Complex, Matrix2, Matrix4};
    let m = model();
    let s = structured::derive(&m).unwrap();
    let c = Constrained::new(&s).unwrap();
    let idx = |name: &str| m.coords.iter().position(|c| c == name).unwrap();
    let params = m.default_values();
    let r_r = params[m.params.iter().position(|q| q.name == "rR").unwrap()];
    let eig = |v: f64| -> Vec<Complex<f64>> {
        let l = c
            .linear2(
                &params,
                [idx("lean"), idx("steer")],
                idx("rear_wheel"),
                r_r,
                v,
            )
            .unwrap();
        let mm = Matrix2::new(l.m[0][0], l.m[0][1], l.m[1][0], l.m[1][1]);
        let inv = mm.try_inverse().unwrap();
        let k = -inv * Matrix2::new(l.k[0][0], l.k[0][1], l.k[1][0], l.k[1][1]);
        let cc = -inv * Matrix2::new(l.c[0][0], l.c[0][1], l.c[1][0], l.c[1][1]);
        #[rustfmt::skip]
        let a = Matrix4::new(
            0.0, 0.0, 1.0, 0.0,
            0.0, 0.0, 0.0, 1.0,
            k[(0, 0)], k[(0, 1)], cc[(0, 0)], cc[(0, 1)],
            k[(1, 0)], k[(1, 1)], cc[(1, 0)], cc[(1, 1)],
        );
        let mut e: Vec<Complex<f64>> = a.complex_eigenvalues().iter().copied().collect();
        e.sort_by(|x, y| x.re.total_cmp(&y.re).then(x.im.total_cmp(&y.im)));
        e
    };
    let table: [(f64, [Complex<f64>; 4]); 4] = [
        (
            0.0,
            [
                Complex::new(-5.53094371765393, 0.0),
                Complex::new(-3.13164324790656, 0.0),
                Complex::new(3.13164324790656, 0.0),
                Complex::new(5.53094371765393, 0.0),
            ],
        ),
        (
            4.0,
            [
                Complex::new(-12.15861426576447, 0.0),
                Complex::new(-1.42944427361326, 0.0),
                Complex::new(0.41325331521125, -3.07910818603206),
                Complex::new(0.41325331521125, 3.07910818603206),
            ],
        ),
        (
            5.0,
            [
                Complex::new(-14.07838969279822, 0.0),
                Complex::new(-0.77534188219585, -4.46486771378823),
                Complex::new(-0.77534188219585, 4.46486771378823),
                Complex::new(-0.32286642900409, 0.0),
            ],
        ),
        (
            10.0,
            [
                Complex::new(-24.62459635017404, 0.0),
                Complex::new(-3.72016840437287, -10.90681139476287),
                Complex::new(-3.72016840437287, 10.90681139476287),
                Complex::new(0.16105338653172, 0.0),
            ],
        ),
    ];
    let mut worst = 0.0f64;
    for (v, want) in table {
        let got = eig(v);
        for w in want {
            let d = got
                .iter()
                .map(|g| (g - w).norm())
                .fold(f64::INFINITY, f64::min);
            worst = worst.max(d);
            assert!(d < 1e-10, "v = {v}: no eigenvalue near {w} in {got:?}");
        }
    }
    // Weave and capsize speeds: where the largest real part crosses zero.
    let abscissa = |v: f64| {
        eig(v)
            .iter()
            .map(|e| e.re)
            .fold(f64::NEG_INFINITY, f64::max)
    };
    let crossing = |mut lo: f64, mut hi: f64| {
        let up = abscissa(lo) > 0.0;
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if (abscissa(mid) > 0.0) == up {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi)
    };
    let weave = crossing(4.0, 5.0);
    let capsize = crossing(5.0, 7.0);
    eprintln!("eigenvalues: worst distance to Table 2 {worst:.1e}; weave {weave:.14} m/s, capsize {capsize:.14} m/s");
    assert!(
        (weave - 4.29238253634111).abs() < 1e-9,
        "weave speed {weave}"
    );
    assert!(
        (capsize - 6.02426201538837).abs() < 1e-9,
        "capsize speed {capsize}"
    );
}

/// Newton–Euler's contact force at the front wheel, standing upright: statics gives the normal
/// force `g Σ m x / w` (the moment of the weights about the rear contact), no friction force.
#[test]
fn the_front_contact_force_is_the_statics_of_the_weights() {
    use unicycle_derive::constrained::Dual;
    let m = model();
    let s = structured::derive(&m).unwrap();
    let c = Constrained::new(&s).unwrap();
    let params = m.default_values();
    let p = |name: &str| params[m.params.iter().position(|q| q.name == name).unwrap()];
    let zero = |k: usize| vec![Dual::constant(0.0); k];
    let state = c
        .solve(
            &params,
            zero(m.coords.len()),
            zero(m.n()),
            &zero(m.inputs.len()),
        )
        .unwrap();
    let lam: Vec<f64> = state.lambda.iter().map(|x| x.v).collect();
    let statics = p("g") * (p("mB") * p("xB") + p("mH") * p("xH") + p("mF") * p("w")) / p("w");
    eprintln!("front contact force at rest (wheel axes): {lam:?}; statics: normal {statics}");
    // Upright and unsteered the wheel's axes are the ground's: x forward, y left, z up.
    assert!(lam[0].abs() < 1e-9 && lam[1].abs() < 1e-9, "{lam:?}");
    assert!(
        (lam[2] - statics).abs() < 1e-9 * statics,
        "{} vs {statics}",
        lam[2]
    );
}

/// Each wheel fixes one coordinate and three speeds; a file that declares otherwise is told
/// where.
#[test]
fn dependent_coordinates_and_speeds_must_match_the_wheels() {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../models/whipple.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    let bad = text.replace(
        "dependent_speeds = [\"yaw\", \"pitch\", \"front_wheel\"]",
        "dependent_speeds = [\"yaw\", \"pitch\"]",
    );
    assert_ne!(bad, text);
    let e = Model::parse(&path, &bad).unwrap_err().to_string();
    let line = bad
        .lines()
        .position(|l| l.starts_with("dependent_speeds"))
        .unwrap()
        + 1;
    assert!(e.contains(&format!("whipple.toml:{line}:")), "{e}");
    assert!(
        e.contains("1 wheel(s) fix 3 speed(s): `dependent_speeds` lists 2"),
        "{e}"
    );
}
