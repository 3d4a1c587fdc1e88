//! The generated reaction forces against physics computed another way: the weight at rest, and
//! the normal force as the rate of the vertical momentum along an integrated motion,
//! `N = Σ m_b (g + z̈_b)`, with `z̈_b` by finite differences of the body heights.

use unicycle_dynamics::unicycle::{Model, Params, DOF, REACTIONS};

fn index(name: &str) -> usize {
    REACTIONS.iter().position(|r| *r == name).unwrap()
}

#[test]
fn at_rest_each_joint_carries_the_weight_above_it() {
    let p = Params::default();
    let model = Model::new(p).unwrap();
    let z = [0.0; DOF];
    let r = model.reactions(&z, &z, &z, &[0.0; 2]);
    let total = (p.m + p.m2 + p.md) * p.g;
    assert!((r[index("N")] - total).abs() < 1e-12, "{r:?}");
    assert!((r[index("S_Z")] - (p.m2 + p.md) * p.g).abs() < 1e-12);
    assert!((r[index("Sd_Z")] - p.md * p.g).abs() < 1e-12);
    for name in ["F_X", "F_Y", "S_X", "S_Y", "Sd_X", "Sd_Y"] {
        assert_eq!(r[index(name)], 0.0, "{name}");
    }
}

fn rhs(model: &Model, x: &[f64; 2 * DOF]) -> [f64; 2 * DOF] {
    let q: [f64; DOF] = core::array::from_fn(|i| x[i]);
    let u: [f64; DOF] = core::array::from_fn(|i| x[DOF + i]);
    let a = model.forward_dynamics(&q, &u, &[0.0, 0.0]).unwrap();
    core::array::from_fn(|i| if i < DOF { u[i] } else { a[i - DOF] })
}

fn rk4(model: &Model, x: &[f64; 2 * DOF], h: f64) -> [f64; 2 * DOF] {
    let add = |a: &[f64; 2 * DOF], b: &[f64; 2 * DOF], s: f64| -> [f64; 2 * DOF] {
        core::array::from_fn(|i| a[i] + s * b[i])
    };
    let k1 = rhs(model, x);
    let k2 = rhs(model, &add(x, &k1, h / 2.0));
    let k3 = rhs(model, &add(x, &k2, h / 2.0));
    let k4 = rhs(model, &add(x, &k3, h));
    core::array::from_fn(|i| x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]))
}

#[test]
fn normal_force_is_the_rate_of_vertical_momentum() {
    let p = Params::default();
    let model = Model::new(p).unwrap();
    // Heights of the centres: wheel R cosθ, rod and disk (R + l cosβ) cosθ (frames A-5, B-3, C-2).
    let heights = |x: &[f64; 2 * DOF]| {
        let (th, be) = (x[1], x[3]);
        p.m * p.r * th.cos()
            + p.m2 * (p.r + p.l * be.cos()) * th.cos()
            + p.md * (p.r + p.ld * be.cos()) * th.cos()
    };
    // Tilted, leaning rod, spinning wheel and disk: a motion with large vertical accelerations.
    let mut x = [0.0, 0.3, 0.0, 0.4, 0.0, 6.0, -0.5, 1.2, 0.8, 20.0];
    let h = 1e-3;
    let mut worst: f64 = 0.0;
    for _ in 0..200 {
        let before = x;
        let now = rk4(&model, &before, h);
        let after = rk4(&model, &now, h);
        let zdd = (heights(&after) - 2.0 * heights(&now) + heights(&before)) / (h * h);
        let q: [f64; DOF] = core::array::from_fn(|i| now[i]);
        let u: [f64; DOF] = core::array::from_fn(|i| now[DOF + i]);
        let a = model.forward_dynamics(&q, &u, &[0.0, 0.0]).unwrap();
        let n = model.reactions(&q, &u, &a, &[0.0, 0.0])[index("N")];
        let expect = (p.m + p.m2 + p.md) * p.g + zdd;
        worst = worst.max((n - expect).abs() / expect.abs());
        x = now;
    }
    eprintln!("N against the momentum rate: worst relative error {worst:e}");
    assert!(worst < 1e-4, "worst relative error of N: {worst:e}");
}

/// The bicycle (front wheel rolling on the ground: the subtrees' forces include its contact
/// force, the multipliers `λ`), standing upright at rest, against the statics of Meijaard et
/// al.'s Table 1 geometry written here (centres of mass `(x, 0, height)`, the steer axis
/// through the ground at `w + c`, tilted by `λ_s`): each joint carries the weight of its
/// subtree less the front contact's `N_F = g Σ m x / w`, and the moments of those forces
/// about the joint's point.
#[test]
fn the_bicycle_at_rest_carries_its_weights() {
    use nalgebra::{Rotation3, Vector3};
    use unicycle_dynamics::whipple::{self, REACTIONS};
    use unicycle_dynamics::Dynamics;
    let p = whipple::Params::default();
    let model = whipple::Model::new(p).unwrap();
    let at = |name: &str| REACTIONS.iter().position(|r| *r == name).unwrap();
    let (z, tau) = ([0.0; whipple::DOF], [0.0; whipple::INPUTS]);
    let a = model.forward_dynamics(&z, &z, &tau).unwrap();
    let mut r = [0.0; REACTIONS.len()];
    Dynamics::reactions(&model, &z, &z, &a, &tau, &mut r).unwrap();
    let (g, w) = (p.g, p.w);
    let front = g * (p.mb * p.xb + p.mh * p.xh + p.mf * w) / w;
    let up = Vector3::z();
    // Centres (ground axes, z up) and weights.
    let bodies = [
        (Vector3::new(p.xb, 0.0, -p.zb), p.mb),
        (Vector3::new(p.xh, 0.0, -p.zh), p.mh),
        (Vector3::new(w, 0.0, p.rf), p.mf),
    ];
    let contact = Vector3::new(w, 0.0, 0.0);
    // The force and moment (about `o`) a joint exerts on the bodies `from..` of its subtree.
    let carried = |from: usize, o: Vector3<f64>| {
        let mut f = -front * up;
        let mut m = -(contact - o).cross(&(front * up));
        for (c, mass) in &bodies[from..] {
            f += mass * g * up;
            m += (c - o).cross(&(mass * g * up));
        }
        (f, m)
    };
    let steer = Rotation3::from_axis_angle(&Vector3::y_axis(), -p.lambda)
        * Rotation3::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI);
    let hub = Vector3::new(0.0, 0.0, p.rr);
    let (f_rear, m_rear) = carried(0, hub);
    let (f_steer, m_steer) = carried(1, Vector3::new(w + p.c, 0.0, 0.0));
    let (f_front, _) = carried(2, Vector3::new(w, 0.0, p.rf));
    let (f_steer, m_steer) = (steer.inverse() * f_steer, steer.inverse() * m_steer);
    let want = [
        ("NR", f_rear.z + p.mr * g),
        ("FR_X", 0.0),
        ("FR_Y", 0.0),
        ("SR_X", f_rear.x),
        ("SR_Y", f_rear.y),
        ("SR_Z", f_rear.z),
        ("rear_hub_MX", m_rear.x),
        ("rear_hub_MZ", m_rear.z),
        ("SH_X", f_steer.x),
        ("SH_Y", f_steer.y),
        ("SH_Z", f_steer.z),
        ("steer_bearing_MX", m_steer.x),
        ("steer_bearing_MY", m_steer.y),
        ("SF_X", f_front.x),
        ("SF_Y", f_front.y),
        ("SF_Z", f_front.z),
        ("front_hub_MX", 0.0),
        ("front_hub_MZ", 0.0),
    ];
    for (name, v) in want {
        let got = r[at(name)];
        eprintln!("bicycle at rest: {name} = {got:.9} (statics {v:.9})");
        assert!(
            (got - v).abs() < 1e-9 * (1.0 + v.abs()),
            "{name} = {got}, statics {v}"
        );
    }
}

/// Moving, the bicycle's vertical ground forces — the rear contact's `NR` and the vertical part
/// of the front contact force `λ` (wheel axes, turned to the ground by the frames' rotations
/// written here) — equal the weight plus the rate of vertical momentum, `M g + M z̈_G`, with
/// `M z_G = V(q) / g` from the generated energy at rest (its potential) differentiated twice
/// along an integrated motion: leaning, steering, pedalled.
#[test]
fn the_bicycle_s_ground_forces_are_the_rate_of_vertical_momentum() {
    use nalgebra::{Rotation3, Vector3};
    use unicycle_dynamics::whipple::{self, DOF, REACTIONS};
    use unicycle_dynamics::Dynamics;
    let p = whipple::Params::default();
    let model = whipple::Model::new(p).unwrap();
    let at = |name: &str| REACTIONS.iter().position(|r| *r == name).unwrap();
    let coord = |name: &str| {
        <whipple::Model as Dynamics<DOF, 2>>::COORDINATES
            .iter()
            .position(|c| *c == name)
            .unwrap()
    };
    let tau = [0.4, -0.8];
    let mass = p.mr + p.mb + p.mh + p.mf;
    let mut q = [0.0; DOF];
    let mut u = [0.0; DOF];
    q[coord("lean")] = 0.15;
    q[coord("steer")] = 0.2;
    u[coord("lean")] = -0.3;
    u[coord("steer")] = 0.5;
    u[coord("rear_wheel")] = 4.0 / p.rr;
    model.consistent(&mut q, &mut u).unwrap();
    let step = |q: &[f64; DOF], u: &[f64; DOF], h: f64| {
        let f = |q: &[f64; DOF], u: &[f64; DOF]| (*u, model.forward_dynamics(q, u, &tau).unwrap());
        let add = |x: &[f64; DOF], d: &[f64; DOF], s: f64| -> [f64; DOF] {
            std::array::from_fn(|i| x[i] + s * d[i])
        };
        let (k1q, k1u) = f(q, u);
        let (k2q, k2u) = f(&add(q, &k1q, h / 2.0), &add(u, &k1u, h / 2.0));
        let (k3q, k3u) = f(&add(q, &k2q, h / 2.0), &add(u, &k2u, h / 2.0));
        let (k4q, k4u) = f(&add(q, &k3q, h), &add(u, &k3u, h));
        let comb = |x: &[f64; DOF],
                    a: &[f64; DOF],
                    b: &[f64; DOF],
                    c: &[f64; DOF],
                    d: &[f64; DOF]|
         -> [f64; DOF] {
            std::array::from_fn(|i| x[i] + h / 6.0 * (a[i] + 2.0 * b[i] + 2.0 * c[i] + d[i]))
        };
        (
            comb(q, &k1q, &k2q, &k3q, &k4q),
            comb(u, &k1u, &k2u, &k3u, &k4u),
        )
    };
    let height = |q: &[f64; DOF]| model.energy(q, &[0.0; DOF]) / (mass * p.g);
    // The front wheel's axes: RotZ(yaw) RotX(lean) RotY(pitch) RotY(-λ) RotX(π) RotZ(steer)
    // RotX(π) RotY(λ) (models/whipple.toml, frames WR, B, SA, WF).
    let wheel_axes = |q: &[f64; DOF]| {
        let r = |axis: Vector3<f64>, a: f64| {
            Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(axis), a)
        };
        let (x, y, zz) = (Vector3::x(), Vector3::y(), Vector3::z());
        let pi = std::f64::consts::PI;
        r(zz, q[coord("yaw")])
            * r(x, q[coord("lean")])
            * r(y, q[coord("pitch")])
            * r(y, -p.lambda)
            * r(x, pi)
            * r(zz, q[coord("steer")])
            * r(x, pi)
            * r(y, p.lambda)
    };
    let h = 1e-3;
    let (mut q0, mut u0) = (q, u);
    let mut worst = 0.0f64;
    for _ in 0..300 {
        let (q1, u1) = step(&q0, &u0, h);
        let (q2, u2) = step(&q1, &u1, h);
        let zdd = (height(&q2) - 2.0 * height(&q1) + height(&q0)) / (h * h);
        let a = model.forward_dynamics(&q1, &u1, &tau).unwrap();
        let mut r = [0.0; REACTIONS.len()];
        Dynamics::reactions(&model, &q1, &u1, &a, &tau, &mut r).unwrap();
        let lambda = model.constraint_forces(&q1, &u1, &tau).unwrap();
        let front_z = (wheel_axes(&q1) * Vector3::from(lambda)).z;
        let expect = mass * (p.g + zdd);
        let got = r[at("NR")] + front_z;
        worst = worst.max((got - expect).abs() / expect);
        (q0, u0) = (q1, u1);
        let _ = u2;
    }
    eprintln!(
        "bicycle: vertical ground forces against the momentum rate: worst relative {worst:e}"
    );
    assert!(worst < 1e-5, "{worst:e}");
}
