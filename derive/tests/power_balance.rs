//! Power balance along random states: with u̇ solved from M u̇ = Q − C − G, the rate of
//! T + V equals u·Q, since rolling does no work. A wrong C breaks it; the thesis cannot
//! check its printed C (damaged in the text), this check does.

mod common;

use nalgebra::{DMatrix, DVector};
use rand::{rngs::StdRng, Rng, SeedableRng};
use unicycle_derive::{derive, Derivation, Poly, Values};

struct State {
    params: Vec<f64>,
    q: Vec<f64>,
    u: Vec<f64>,
    tau: Vec<f64>,
}

fn random_state(d: &Derivation, rng: &mut StdRng) -> State {
    let m = &d.model;
    // Defaults scaled by random factors, so that all nine inertias are distinct.
    let params = m
        .params
        .iter()
        .map(|p| p.value * rng.random_range(0.5..1.5))
        .collect();
    let q = (0..m.coords.len())
        .map(|_| rng.random_range(-1.2..1.2))
        .collect();
    let u = (0..m.coords.len())
        .map(|_| rng.random_range(-3.0..3.0))
        .collect();
    let tau = (0..m.inputs.len())
        .map(|_| rng.random_range(-1.0..1.0))
        .collect();
    State { params, q, u, tau }
}

/// Returns (dE/dt, u·Q) at a state, with u̇ from the equations (C optionally replaced).
fn balance(d: &Derivation, s: &State, coriolis: &[Poly]) -> (f64, f64) {
    let n = d.model.n();
    let v = Values {
        params: &s.params,
        coords: &s.q,
        rates: &s.u,
        accels: &[],
        inputs: &s.tau,
        extras: &[],
    };
    let e = &d.lagrange;
    let m = DMatrix::from_fn(n, n, |i, j| e.mass[i][j].eval(&v));
    let q: Vec<f64> = e.forces.iter().map(|p| p.eval(&v)).collect();
    let rhs = DVector::from_fn(n, |i, _| {
        q[i] - coriolis[i].eval(&v) - e.gravity[i].eval(&v)
    });
    let ud = m.cholesky().expect("M positive definite").solve(&rhs);
    let with_accel = Values {
        accels: ud.as_slice(),
        ..v
    };
    let de = d.energy_rate.eval(&with_accel);
    let power: f64 = (0..n).map(|i| s.u[i] * q[i]).sum();
    (de, power)
}

#[test]
fn energy_rate_equals_input_power() {
    let mut rng = StdRng::seed_from_u64(7);
    for name in common::MODELS {
        let d = derive(&common::load(name)).unwrap();
        let mut worst: f64 = 0.0;
        for _ in 0..200 {
            let s = random_state(&d, &mut rng);
            let (de, p) = balance(&d, &s, &d.lagrange.coriolis);
            let scale = 1.0 + de.abs().max(p.abs());
            worst = worst.max((de - p).abs() / scale);
        }
        assert!(worst < 1e-10, "{name}: power balance off by {worst:e}");
    }
}

#[test]
fn a_wrong_coriolis_term_breaks_the_balance() {
    let mut rng = StdRng::seed_from_u64(11);
    let d = derive(&common::load("unicycle")).unwrap();
    // Drop one term of C[theta]: the check must notice.
    let mut c = d.lagrange.coriolis.clone();
    let first = c[1].terms.keys().next().cloned().unwrap();
    c[1].terms.remove(&first);
    let s = random_state(&d, &mut rng);
    let (de, p) = balance(&d, &s, &c);
    assert!((de - p).abs() > 1e-6, "a wrong C went unnoticed");
}
