//! The reaction forces and moments of a user's model, through `Config`, against Newton's and
//! Euler's laws for a kinematics written here in closed form (rotation matrices, no generated
//! code): the force a joint transmits is the rate of its subtree's momentum less gravity and
//! the applied force, the moment is the rate of its angular momentum about the joint's point
//! less the moments of gravity, the push and the applied torques. The rates are central
//! differences of the closed-form momenta along `q̇ = u` plus their exact part in `u̇`.

use unicycle_dynamics::Dynamics;
use wheel_pendulum::gyro_arm::{Model, Params, DOF, INPUTS, REACTIONS};

mod common;

use common::{add, apply, apply_t, cross, mul, Rng, M, V};

fn rot_y(t: f64) -> M {
    let (s, c) = t.sin_cos();
    [[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]]
}
fn rot_z(t: f64) -> M {
    let (s, c) = t.sin_cos();
    [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]
}

/// The closed-form kinematics: for the arm and the disk, the centre, its velocity, the
/// rotation and the angular velocity (ground axes).
struct Pose {
    r: V,
    v: V,
    rot: M,
    w: V,
}

fn poses(p: &Params, q: &[f64; DOF], u: &[f64; DOF]) -> [Pose; 2] {
    let rh = rot_y(q[0]);
    let wh = [0.0, u[0], 0.0];
    let ra = apply(&rh, &[0.0, p.d, -p.a]);
    let rd = apply(&rh, &[0.0, 0.0, -p.l]);
    let rot_d = mul(&rh, &rot_z(q[1]));
    let wd = add(&wh, &apply(&rh, &[0.0, 0.0, 1.0]), u[1]);
    [
        Pose {
            r: ra,
            v: cross(&wh, &ra),
            rot: rh,
            w: wh,
        },
        Pose {
            r: rd,
            v: cross(&wh, &rd),
            rot: rot_d,
            w: wd,
        },
    ]
}

/// A body's angular momentum about its centre, ground axes.
fn spin_momentum(pose: &Pose, inertia: V) -> V {
    let body = apply_t(&pose.rot, &pose.w);
    let i_body: V = core::array::from_fn(|k| inertia[k] * body[k]);
    apply(&pose.rot, &i_body)
}

/// d/dt of `x(q, u)`, linear in `u`, along `q̇ = u`, at the accelerations `a`.
fn rate(
    x: impl Fn(&[f64; DOF], &[f64; DOF]) -> V,
    q: &[f64; DOF],
    u: &[f64; DOF],
    a: &[f64; DOF],
) -> V {
    let h = 1e-5;
    let qp: [f64; DOF] = core::array::from_fn(|i| q[i] + h * u[i]);
    let qm: [f64; DOF] = core::array::from_fn(|i| q[i] - h * u[i]);
    let (xp, xm, xa) = (x(&qp, u), x(&qm, u), x(q, a));
    core::array::from_fn(|i| (xp[i] - xm[i]) / (2.0 * h) + xa[i])
}

fn index(name: &str) -> usize {
    REACTIONS
        .iter()
        .position(|r| *r == name)
        .unwrap_or_else(|| panic!("{name} in {REACTIONS:?}"))
}

#[test]
fn joints_carry_the_rates_of_momentum_and_angular_momentum() {
    // The complement of what each joint lets turn: the hinge (about Y) has moments about X
    // and Z of its frame, the spindle (about Z) about X and Y.
    let moments: Vec<&str> = REACTIONS
        .iter()
        .copied()
        .filter(|r| r.contains("_M"))
        .collect();
    assert_eq!(
        moments,
        ["hinge_MX", "hinge_MZ", "spindle_MX", "spindle_MY"]
    );
    let p = Params::default();
    let model = Model::new(p).unwrap();
    let g = [0.0, 0.0, -p.g];
    let inertia = [[p.iax, p.iay, p.iaz], [p.id, p.id, p.jd]];
    let mass = [p.ma, p.md];
    let mut worst: f64 = 0.0;
    let mut free: f64 = 0.0;
    let mut rng = Rng(0x2545_f491_4f6c_dd1d);
    let mut next = || rng.uniform(-1.0, 1.0);
    for case in 0..40 {
        let q = [3.0 * next(), 3.0 * next()];
        let u = [4.0 * next(), 40.0 * next()];
        let tau: [f64; INPUTS] = [0.5 * next(), 3.0 * next()];
        // Any accelerations for the blocked components; those of the motion for the free ones.
        let motion = case % 2 == 0;
        let a = match motion {
            true => model.forward_dynamics(&q, &u, &tau).unwrap(),
            false => [10.0 * next(), 10.0 * next()],
        };
        let mut got = [0.0; REACTIONS.len()];
        Dynamics::reactions(&model, &q, &u, &a, &tau, &mut got).unwrap();
        let [arm, disk] = poses(&p, &q, &u);
        let push = apply(&disk.rot, &[tau[1], 0.0, 0.0]);
        // The hinge carries both bodies: momentum and angular momentum about the hinge's point
        // (the ground's origin); the motor's torques on arm and disk cancel.
        let momentum = |q: &[f64; DOF], u: &[f64; DOF]| {
            let b = poses(&p, q, u);
            core::array::from_fn(|i| mass[0] * b[0].v[i] + mass[1] * b[1].v[i])
        };
        let angular = |q: &[f64; DOF], u: &[f64; DOF]| {
            let b = poses(&p, q, u);
            let mut h = [0.0; 3];
            for k in 0..2 {
                h = add(&h, &spin_momentum(&b[k], inertia[k]), 1.0);
                h = add(&h, &cross(&b[k].r, &b[k].v), mass[k]);
            }
            h
        };
        let weight: V = core::array::from_fn(|i| (mass[0] + mass[1]) * g[i]);
        let f_hinge = add(
            &add(&rate(momentum, &q, &u, &a), &weight, -1.0),
            &push,
            -1.0,
        );
        let mut m_hinge = rate(angular, &q, &u, &a);
        for (k, b) in [&arm, &disk].into_iter().enumerate() {
            m_hinge = add(&m_hinge, &cross(&b.r, &g), -mass[k]);
        }
        m_hinge = add(&m_hinge, &cross(&disk.r, &push), -1.0);
        let (fh, mh) = (apply_t(&arm.rot, &f_hinge), apply_t(&arm.rot, &m_hinge));
        // The spindle carries the disk: its momentum, and its angular momentum about its centre
        // (the spindle's point) less the motor's torque.
        let disk_momentum = |q: &[f64; DOF], u: &[f64; DOF]| {
            let b = poses(&p, q, u);
            core::array::from_fn(|i| mass[1] * b[1].v[i])
        };
        let disk_angular =
            |q: &[f64; DOF], u: &[f64; DOF]| spin_momentum(&poses(&p, q, u)[1], inertia[1]);
        let md_g: V = core::array::from_fn(|i| mass[1] * g[i]);
        let f_spindle = add(
            &add(&rate(disk_momentum, &q, &u, &a), &md_g, -1.0),
            &push,
            -1.0,
        );
        let motor = apply(&disk.rot, &[0.0, 0.0, tau[0]]);
        let m_spindle = add(&rate(disk_angular, &q, &u, &a), &motor, -1.0);
        let (fs, ms) = (
            apply_t(&disk.rot, &f_spindle),
            apply_t(&disk.rot, &m_spindle),
        );
        let want = [
            ("H_X", fh[0]),
            ("H_Y", fh[1]),
            ("H_Z", fh[2]),
            ("S_X", fs[0]),
            ("S_Y", fs[1]),
            ("S_Z", fs[2]),
            ("hinge_MX", mh[0]),
            ("hinge_MZ", mh[2]),
            ("spindle_MX", ms[0]),
            ("spindle_MY", ms[1]),
        ];
        let scale = 1.0 + want.iter().fold(0.0f64, |m, (_, v)| m.max(v.abs()));
        for (name, w) in want {
            let e = (got[index(name)] - w).abs() / scale;
            assert!(e < 1e-7, "case {case}, {name}: {} vs {w}", got[index(name)]);
            worst = worst.max(e);
        }
        // About the free axes nothing is transmitted along the motion.
        if motion {
            free = free.max(mh[1].abs().max(ms[2].abs()) / scale);
        }
    }
    eprintln!("reactions against the momentum rates: worst {worst:e}; free axes {free:e}");
    assert!(
        free < 1e-7,
        "moment about a free axis along the motion: {free:e}"
    );
}

/// The disk written as a rotor spinning in a frame that does not (a gyrostat) gives the same
/// reactions as the disk whose frame spins, the push off: the spindle's moments are about the
/// non-spinning frame's axes, so they are compared after turning them by the spin angle.
#[test]
fn a_rotor_has_the_reactions_of_a_spinning_frame() {
    use wheel_pendulum::gyro_arm_rotor as rotor;
    let p = Params::default();
    let framed = Model::new(p).unwrap();
    let r = rotor::Params::default();
    let spun = rotor::Model::new(r).unwrap();
    let mut worst: f64 = 0.0;
    for k in 0..20 {
        let t = f64::from(k);
        let q = [(0.7 * t).sin() * 2.0, 0.3 * t];
        let u = [(1.3 * t).cos() * 3.0, 25.0 - 2.0 * t];
        let tau = [0.4 * (0.9 * t).sin()];
        let a = framed.forward_dynamics(&q, &u, &[tau[0], 0.0]).unwrap();
        let b = spun.forward_dynamics(&q, &u, &tau).unwrap();
        let mut x = [0.0; REACTIONS.len()];
        let mut y = [0.0; rotor::REACTIONS.len()];
        Dynamics::reactions(&framed, &q, &u, &a, &[tau[0], 0.0], &mut x).unwrap();
        Dynamics::reactions(&spun, &q, &u, &b, &tau, &mut y).unwrap();
        assert_eq!(rotor::REACTIONS, REACTIONS);
        // Spindle components: the framed ones are in the spinning axes, the rotor's in the
        // arm's; turn the rotor's by the spin angle into the spinning axes.
        let (s, c) = q[1].sin_cos();
        let turn = |x: f64, y: f64| (c * x + s * y, -s * x + c * y);
        let (sx, sy) = turn(y[index("S_X")], y[index("S_Y")]);
        let (mx, my) = turn(y[index("spindle_MX")], y[index("spindle_MY")]);
        let rotated = [
            ("S_X", sx),
            ("S_Y", sy),
            ("spindle_MX", mx),
            ("spindle_MY", my),
        ];
        let scale = 1.0 + x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for (i, name) in REACTIONS.iter().enumerate() {
            let want = rotated
                .iter()
                .find(|(n, _)| n == name)
                .map_or(y[i], |(_, v)| *v);
            let e = (x[i] - want).abs() / scale;
            assert!(e < 1e-12, "{name}: {} vs {want}", x[i]);
            worst = worst.max(e);
        }
        for i in 0..DOF {
            assert!((a[i] - b[i]).abs() < 1e-12 * (1.0 + a[i].abs()));
        }
    }
    eprintln!("rotor against spinning frame: worst {worst:e}");
}
