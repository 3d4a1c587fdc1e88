//! The generated forward dynamics of a 9-joint tree (`models/branched_arm.urdf`: a six-link
//! trunk carrying a one-link and a two-link branch; axes along X, Y, Z and tilted, two
//! sliders, a joint origin and an inertial frame turned, products of inertia, a damper, a hand
//! welded on), which
//! the code generator takes from the articulated-body algorithm, against
//! - the mass-matrix route of the same generated model: `M u̇ = Q − C − G` solved by nalgebra's
//!   Cholesky factorization (the rows that both methods derived and the exact check compared);
//! - physics: along the motion `d(T + V)/dt = u · τ − c u₄²` (the drives' power less the
//!   damper's), `dE/dt` by a central difference along the flow (`u₄` here);
//! - single precision: the f32 twin within 1e-3 of the f64 result.

mod common;

use common::Rng;
use nalgebra::{DMatrix, DVector};
use wheel_pendulum::branched_arm::{f32, Model, Params, DOF, INPUTS};

/// The damper of joint `j04` (N m s; its `<dynamics damping>`), the fourth coordinate.
const DAMPING: f64 = 0.3;

fn state(rng: &mut Rng) -> ([f64; DOF], [f64; DOF], [f64; INPUTS]) {
    let q = std::array::from_fn(|_| rng.uniform(-1.5, 1.5));
    let u = std::array::from_fn(|_| rng.uniform(-2.0, 2.0));
    let tau = std::array::from_fn(|_| rng.uniform(-3.0, 3.0));
    (q, u, tau)
}

#[test]
fn the_recursion_equals_the_mass_matrix_route() {
    let m = Model::new(Params::default()).unwrap();
    let m32 = f32::Model::new(Params::default()).unwrap();
    let mut rng = Rng(0x1234_5678_9ABC_DEF1);
    let (mut worst, mut worst32) = (0.0f64, 0.0f64);
    for _ in 0..300 {
        let (q, u, tau) = state(&mut rng);
        let got = m.forward_dynamics(&q, &u, &tau).unwrap();
        let mass = DMatrix::from_fn(DOF, DOF, |i, j| m.mass_matrix(&q)[i][j]);
        let (qf, c, g) = (
            m.generalized_forces(&q, &tau),
            m.coriolis(&q, &u),
            m.gravity(&q),
        );
        let rhs = DVector::from_fn(DOF, |i, _| qf[i] - c[i] - g[i]);
        let want = mass.cholesky().expect("positive definite").solve(&rhs);
        let scale = want.amax().max(1.0);
        for i in 0..DOF {
            worst = worst.max((got[i] - want[i]).abs() / scale);
        }
        let c32 = |v: &[f64]| -> [f32; DOF] { std::array::from_fn(|i| v[i] as f32) };
        let t32: [f32; INPUTS] = std::array::from_fn(|i| tau[i] as f32);
        let got32 = m32.forward_dynamics(&c32(&q), &c32(&u), &t32).unwrap();
        for i in 0..DOF {
            worst32 = worst32.max((got32[i] as f64 - want[i]).abs() / scale);
        }
    }
    eprintln!("articulated-body algorithm = Cholesky of M: {worst:.1e} (f32 {worst32:.1e})");
    assert!(worst < 1e-12, "{worst:e}");
    assert!(worst32 < 1e-3, "f32: {worst32:e}");
}

#[test]
fn energy_rate_is_the_drives_power_less_the_dampers() {
    let m = Model::new(Params::default()).unwrap();
    let mut rng = Rng(0x0F1E_2D3C_4B5A_6978);
    let mut worst = 0.0f64;
    for _ in 0..200 {
        let (q, u, tau) = state(&mut rng);
        let a = m.forward_dynamics(&q, &u, &tau).unwrap();
        let h = 1e-6;
        let e = |s: f64| {
            let qs: [f64; DOF] = std::array::from_fn(|i| q[i] + s * u[i] + 0.5 * s * s * a[i]);
            let us: [f64; DOF] = std::array::from_fn(|i| u[i] + s * a[i]);
            m.energy(&qs, &us)
        };
        let rate = (e(h) - e(-h)) / (2.0 * h);
        let power: f64 =
            u.iter().zip(&tau).map(|(a, b)| a * b).sum::<f64>() - DAMPING * u[3] * u[3];
        let scale = 1.0 + power.abs() + m.energy(&q, &u).abs();
        worst = worst.max((rate - power).abs() / scale);
    }
    eprintln!("power balance: worst relative residual {worst:.1e}");
    assert!(worst < 1e-6, "{worst:e}");
}
