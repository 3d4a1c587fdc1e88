//! The generated forward dynamics of a 9-joint tree (`models/branched_arm.urdf`: a six-link
//! trunk carrying a one-link and a two-link branch; axes along X, Y, Z and tilted, two
//! sliders, a joint origin and an inertial frame turned, products of inertia, a damper, a hand
//! welded on), which
//! the code generator takes from the articulated-body algorithm, against
//! - the mass-matrix route of the same generated model: `M u̇ = Q − C − G` solved by nalgebra's
//!   Cholesky factorization (the rows that both methods derived and the exact check compared);
//! - physics: along the motion `d(T + V)/dt = u · τ − c u₄²` (the drives' power less the
//!   damper's), `dE/dt` by a central difference along the flow (`u₄` here);
//! - single precision: the f32 twin within 1e-3 of the f64 result;
//! - the derivatives of the forward dynamics against central differences of it.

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

/// The generated Rust `forward_dynamics_derivatives` of this 9-coordinate tree (the sparse
/// factor of a branched tree, sliders, a damper) against central differences of its
/// `forward_dynamics`, column by column: within 1e-6 of each matrix's largest entry (the
/// differences' own error, step 1e-5, is about 1e-9); the f32 twin within 1e-3 of the f64
/// result. (The C is checked against Pinocchio by `cli/tests/urdf.rs`.)
#[test]
fn forward_derivatives_equal_central_differences() {
    let m = Model::new(Params::default()).unwrap();
    let m32 = f32::Model::new(Params::default()).unwrap();
    let mut rng = Rng(0x5EED_0FDE_217A_1100);
    let (mut worst, mut worst32) = (0.0f64, 0.0f64);
    const H: f64 = 1e-5;
    for _ in 0..20 {
        let (q, u, tau) = state(&mut rng);
        let (dq, du, dt) = m.forward_dynamics_derivatives(&q, &u, &tau).unwrap();
        for (which, got) in [(0, &dq[..]), (1, &du[..])] {
            let scale = got.iter().flatten().fold(1e-300f64, |s, v| s.max(v.abs()));
            for l in 0..DOF {
                let (mut q1, mut u1, mut q2, mut u2) = (q, u, q, u);
                match which {
                    0 => (q1[l] += H, q2[l] -= H),
                    _ => (u1[l] += H, u2[l] -= H),
                };
                let p = m.forward_dynamics(&q1, &u1, &tau).unwrap();
                let n = m.forward_dynamics(&q2, &u2, &tau).unwrap();
                for i in 0..DOF {
                    let fd = (p[i] - n[i]) / (2.0 * H);
                    worst = worst.max((got[i][l] - fd).abs() / scale);
                }
            }
        }
        let scale = dt.iter().flatten().fold(1e-300f64, |s, v| s.max(v.abs()));
        for k in 0..INPUTS {
            let (mut t1, mut t2) = (tau, tau);
            t1[k] += H;
            t2[k] -= H;
            let p = m.forward_dynamics(&q, &u, &t1).unwrap();
            let n = m.forward_dynamics(&q, &u, &t2).unwrap();
            for i in 0..DOF {
                worst = worst.max((dt[i][k] - (p[i] - n[i]) / (2.0 * H)).abs() / scale);
            }
        }
        let c32 = |v: &[f64]| -> [f32; DOF] { std::array::from_fn(|i| v[i] as f32) };
        let t32: [f32; INPUTS] = std::array::from_fn(|i| tau[i] as f32);
        let (eq, eu, et) = m32
            .forward_dynamics_derivatives(&c32(&q), &c32(&u), &t32)
            .unwrap();
        for (a, b) in [(&eq[..], &dq[..]), (&eu[..], &du[..])] {
            let scale = b.iter().flatten().fold(1.0f64, |s, v| s.max(v.abs()));
            for (x, y) in a.iter().flatten().zip(b.iter().flatten()) {
                worst32 = worst32.max((*x as f64 - y).abs() / scale);
            }
        }
        let scale = dt.iter().flatten().fold(1.0f64, |s, v| s.max(v.abs()));
        for (x, y) in et.iter().flatten().zip(dt.iter().flatten()) {
            worst32 = worst32.max((*x as f64 - y).abs() / scale);
        }
    }
    eprintln!("forward derivatives = central differences: {worst:.1e} (f32 {worst32:.1e})");
    assert!(worst < 1e-6, "{worst:e}");
    assert!(worst32 < 1e-3, "f32: {worst32:e}");
}
