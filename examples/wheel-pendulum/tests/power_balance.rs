//! The generated dynamics of the user's model against physics, not against themselves:
//! - power balance: along the motion `d(T + V)/dt = u · Q(τ)` (the torque's power), with
//!   `dE/dt` by a central difference along the flow, at random states, torques and parameters;
//! - torque-free energy conservation over 3 s of RK4 at dt = 1 ms (relative drift ≤ 1e-9).

mod common;

use common::{step, Rng};
use unicycle_dynamics::Dynamics;
use wheel_pendulum::wheel_pendulum::{Model, Params, DOF};

#[test]
fn energy_rate_is_the_power_of_the_torque() {
    let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
    let mut worst = 0.0f64;
    for _ in 0..300 {
        let p = Params::default()
            .to_array()
            .map(|v| v * rng.uniform(0.7, 1.3));
        let m = Model::new(Params::from_array(p)).unwrap();
        let q: [f64; DOF] =
            std::array::from_fn(|i| rng.uniform(-1.0, 1.0) * if i == 1 { 0.8 } else { 3.0 });
        let u: [f64; DOF] = std::array::from_fn(|_| rng.uniform(-2.0, 2.0));
        let tau = [rng.uniform(-1.0, 1.0)];
        let a = m.forward_dynamics(&q, &u, &tau).unwrap();
        let h = 1e-6;
        let e = |s: f64| {
            let qs: [f64; DOF] = std::array::from_fn(|i| q[i] + s * u[i] + 0.5 * s * s * a[i]);
            let us: [f64; DOF] = std::array::from_fn(|i| u[i] + s * a[i]);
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
    eprintln!("power balance: worst relative residual {worst:.1e}");
    // Not vacuous: the torque does work on these states.
    let m = Model::new(Params::default()).unwrap();
    let q = [0.0, 0.1, 0.0, 0.3, -0.2];
    assert!(m
        .generalized_forces(&q, &[1.0])
        .iter()
        .any(|f| f.abs() > 0.5));
}

#[test]
fn torque_free_energy_is_conserved() {
    let m =
        <Model as Dynamics<DOF, 1>>::from_params(<Model as Dynamics<DOF, 1>>::DEFAULTS).unwrap();
    // Rolling at 1.5 m/s, slightly tilted, the pendulum swinging by a few degrees (RK4's error
    // grows as (h ω)^4: halving dt divides this drift by 16, measured).
    let (mut q, mut u) = ([0.0, 0.05, 0.0, 0.1, -0.05], [6.0, 0.0, 0.3, 0.0, 0.2]);
    let e0 = m.energy(&q, &u);
    let mut drift = 0.0f64;
    for _ in 0..3000 {
        (q, u) = step(&m, &q, &u, 1e-3);
        drift = drift.max(((m.energy(&q, &u) - e0) / e0).abs());
    }
    eprintln!("energy drift over 3 s: {drift:.1e}");
    assert!(drift <= 1e-9, "{drift:e}");
    // The pendulum really swung.
    assert!(
        (q[3] - 0.1).abs() > 0.01 || (q[4] + 0.05).abs() > 0.01,
        "{q:?}"
    );
    assert_eq!(<Model as Dynamics<DOF, 1>>::NAME, "wheel_pendulum");
    assert_eq!(<Model as Dynamics<DOF, 1>>::SPIN_COORDINATES, &[0]);
    assert_eq!(<Model as Dynamics<DOF, 1>>::TILT, Some(1));
}
