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
