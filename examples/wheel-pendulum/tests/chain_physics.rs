//! The structured derivation's generated code against physics: the six-link chain on the
//! wheel (nine coordinates, six torques).
//! - power balance `d(T + V)/dt = u · Q(τ)` at random states, torques and parameters;
//! - torque-free energy conservation over 2 s of RK4 at dt = 0.25 ms (3.6e-9 measured; at
//!   0.5 ms it is 5.6e-8, 15.5× more: RK4's h⁴, not the model).

mod common;

use common::{step, Rng};
use unicycle_dynamics::Dynamics;
use wheel_pendulum::wheel_chain_6::{Model, Params, DOF, INPUTS};

type State = [f64; DOF];

#[test]
fn energy_rate_is_the_power_of_the_torques() {
    let mut rng = Rng(0x2545_F491_4F6C_DD1D);
    let mut worst = 0.0f64;
    for _ in 0..300 {
        let p = Params::default()
            .to_array()
            .map(|v| v * rng.uniform(0.7, 1.3));
        let m = Model::new(Params::from_array(p)).unwrap();
        let q: State =
            std::array::from_fn(|i| rng.uniform(-1.0, 1.0) * if i == 1 { 0.8 } else { 3.0 });
        let u: State = std::array::from_fn(|_| rng.uniform(-2.0, 2.0));
        let tau: [f64; INPUTS] = std::array::from_fn(|_| rng.uniform(-1.0, 1.0));
        let a = m.forward_dynamics(&q, &u, &tau).unwrap();
        let h = 1e-6;
        let e = |s: f64| {
            let qs: State = std::array::from_fn(|i| q[i] + s * u[i] + 0.5 * s * s * a[i]);
            let us: State = std::array::from_fn(|i| u[i] + s * a[i]);
            m.energy(&qs, &us)
        };
        let rate = (e(h) - e(-h)) / (2.0 * h);
        let qf = m.generalized_forces(&q, &tau);
        let power: f64 = u.iter().zip(&qf).map(|(a, b)| a * b).sum();
        let scale = 1.0 + power.abs() + m.energy(&q, &u).abs();
        let err = (rate - power).abs() / scale;
        worst = worst.max(err);
        assert!(err < 1e-6, "dE/dt = {rate}, u.Q = {power}");
    }
    eprintln!("chain of 6, power balance: worst relative residual {worst:.1e}");
}

#[test]
fn torque_free_energy_is_conserved() {
    let m = Model::new(Params::default()).unwrap();
    let mut q: State = [0.0, 0.05, 0.0, 0.2, -0.1, 0.15, -0.2, 0.1, 0.05];
    let mut u: State = [6.0, 0.0, 0.3, 0.0, 0.5, 0.0, -0.3, 0.0, 0.2];
    let e0 = m.energy(&q, &u);
    let mut drift = 0.0f64;
    for _ in 0..8000 {
        (q, u) = step(&m, &q, &u, 2.5e-4);
        drift = drift.max(((m.energy(&q, &u) - e0) / e0).abs());
    }
    eprintln!("chain of 6, energy drift over 2 s: {drift:.1e}");
    assert!(drift <= 1e-8, "{drift:e}");
    assert!((q[8] - 0.05).abs() > 0.01, "the chain moved: {q:?}");
    assert_eq!(<Model as Dynamics<DOF, INPUTS>>::NAME, "wheel_chain_6");
}
