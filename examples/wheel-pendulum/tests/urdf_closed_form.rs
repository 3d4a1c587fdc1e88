//! Robots from URDF files through `Config`, against physics computed here: the pendulum on a
//! tilted hinge against its closed form (the URDF conventions: origin `rpy` as Rz·Ry·Rx, the
//! axis in the joint's frame, the inertia in the rotated inertial frame), and the small arm's
//! power balance along a motion (`dE/dt = τ·u − c u²` with the shoulder's damping).

use wheel_pendulum::{tilted_arm, tilted_pendulum};

mod common;

use common::{apply, cross, dot, mul, M, V};

/// URDF's rpy: Rz(yaw) Ry(pitch) Rx(roll).
fn rpy(r: f64, p: f64, y: f64) -> M {
    let (sr, cr) = r.sin_cos();
    let (sp, cp) = p.sin_cos();
    let (sy, cy) = y.sin_cos();
    let rx = [[1.0, 0.0, 0.0], [0.0, cr, -sr], [0.0, sr, cr]];
    let ry = [[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]];
    let rz = [[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]];
    mul(&mul(&rz, &ry), &rx)
}
/// Rodrigues: the rotation by `q` about the unit axis `a`.
fn about(a: &V, q: f64) -> M {
    let (s, c) = q.sin_cos();
    core::array::from_fn(|i| {
        core::array::from_fn(|j| {
            let k = [[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]];
            let kk: f64 = (0..3).map(|m| k[i][m] * k[m][j]).sum();
            f64::from(u8::from(i == j)) + s * k[i][j] + (1.0 - c) * kk
        })
    })
}

#[test]
fn tilted_pendulum_matches_its_closed_form() {
    use tilted_pendulum::{Model, Params};
    let p = Params::default();
    let model = Model::new(p).unwrap();
    // The file's numbers.
    let (m, g) = (1.7, 9.81);
    let ro = rpy(0.3, -0.5, 0.7);
    let a = [0.0, 0.6, 0.8];
    let c = [0.05, 0.3, -0.4];
    let ri = rpy(0.2, 0.4, -0.6);
    let i_in = [
        [0.031, 0.002, -0.004],
        [0.002, 0.025, 0.003],
        [-0.004, 0.003, 0.018],
    ];
    let rit: M = core::array::from_fn(|i| core::array::from_fn(|j| ri[j][i]));
    let i_link = mul(&mul(&ri, &i_in), &rit);
    // M = aᵀ I a + m |a × c|² (the link turns about a through its origin).
    let ac = cross(&a, &c);
    let mass = dot(&a, &apply(&i_link, &a)) + m * dot(&ac, &ac);
    let mut worst: f64 = 0.0;
    for k in 0..24 {
        let q = -3.0 + 0.25 * f64::from(k);
        // V = m g z of the centre; G = dV/dq = m g [R_o (a × Rot(a, q) c)]_z.
        let rc = apply(&about(&a, q), &c);
        let grav = m * g * apply(&ro, &cross(&a, &rc))[2];
        let mm = model.mass_matrix(&[q])[0][0];
        let gg = model.gravity(&[q])[0];
        let tau = 0.3 * f64::from(k % 5) - 0.6;
        let acc = model.forward_dynamics(&[q], &[1.5], &[tau]).unwrap()[0];
        let cc = model.coriolis(&[q], &[1.5])[0];
        for (got, want) in [
            (mm, mass),
            (gg, grav),
            (acc, (tau - grav) / mass),
            (cc, 0.0),
        ] {
            let e = (got - want).abs() / (1.0 + want.abs());
            assert!(e < 1e-13, "q = {q}: {got} vs {want}");
            worst = worst.max(e);
        }
    }
    eprintln!("tilted pendulum from URDF against the closed form: worst {worst:e}");
}

#[test]
fn tilted_arm_keeps_its_power_balance() {
    use tilted_arm::{Model, Params, COORDINATES, DOF, INPUTS, REACTIONS};
    assert_eq!(COORDINATES, ["shoulder", "slide", "wrist"]);
    // The welded motor is a body on a fixed joint: its reactions are forces and moments.
    assert!(REACTIONS.contains(&"mount_MX") && REACTIONS.contains(&"mount_MZ"));
    let p = Params::default();
    let model = Model::new(p).unwrap();
    let c = p.shoulder_damping;
    let tau = [0.4, -0.5, 0.02];
    let rhs = |x: &[f64; 2 * DOF]| -> [f64; 2 * DOF] {
        let q: [f64; DOF] = core::array::from_fn(|i| x[i]);
        let u: [f64; DOF] = core::array::from_fn(|i| x[DOF + i]);
        let a = model.forward_dynamics(&q, &u, &tau).unwrap();
        core::array::from_fn(|i| if i < DOF { u[i] } else { a[i - DOF] })
    };
    let energy = |x: &[f64; 2 * DOF]| {
        let q: [f64; DOF] = core::array::from_fn(|i| x[i]);
        let u: [f64; DOF] = core::array::from_fn(|i| x[DOF + i]);
        model.energy(&q, &u)
    };
    // Power of the drives less the damper's: τ·u − c u_shoulder².
    let power = |x: &[f64; 2 * DOF]| {
        (0..INPUTS).map(|i| tau[i] * x[DOF + i]).sum::<f64>() - c * x[DOF] * x[DOF]
    };
    let mut x = [0.3, 0.05, -1.0, 0.8, 0.2, 6.0];
    let (h, steps) = (1e-3, 2000);
    let e0 = energy(&x);
    let mut work = 0.0;
    let add = |a: &[f64; 2 * DOF], b: &[f64; 2 * DOF], s: f64| -> [f64; 2 * DOF] {
        core::array::from_fn(|i| a[i] + s * b[i])
    };
    for _ in 0..steps {
        let k1 = rhs(&x);
        let k2 = rhs(&add(&x, &k1, h / 2.0));
        let k3 = rhs(&add(&x, &k2, h / 2.0));
        let k4 = rhs(&add(&x, &k3, h));
        let next: [f64; 2 * DOF] =
            core::array::from_fn(|i| x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]));
        // Simpson's rule on the power over the step (its midpoint from the RK4 stages).
        let mid = add(&x, &k2, h / 2.0);
        work += h / 6.0 * (power(&x) + 4.0 * power(&mid) + power(&next));
        x = next;
    }
    let gained = energy(&x) - e0;
    eprintln!(
        "tilted arm from URDF: energy gained {gained:.9}, work of drives and damper {work:.9}"
    );
    assert!(
        (gained - work).abs() < 1e-6 * (1.0 + work.abs()),
        "{gained} vs {work}"
    );
    assert!(
        work.abs() > 1e-2,
        "the motion must do work for the balance to mean something"
    );
}
