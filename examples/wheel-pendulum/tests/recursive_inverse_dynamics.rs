//! The generated inverse dynamics of a five-link spatial chain (axes X, Y, a tilted one, X and
//! a slider along Y; centres of mass off all three axes; a damper on the third joint), which
//! the code generator takes from the recursive Newton–Euler algorithm over the joints'
//! subtrees, against that algorithm written here from the URDF's numbers (forward pass of
//! the links' rates and accelerations, backward pass of the forces and moments, projected on
//! the joints' axes), and against the mass-matrix route of the same generated model
//! (`M u̇ + C + G`, and `forward_dynamics` inverted: `τ` comes back).

use wheel_pendulum::spatial_chain::{Model, Params, DOF};

mod common;

use common::{apply, cross, dot, mul, Rng, M, V};

/// Per link: joint origin in the parent's frame, axis, whether it slides, mass, centre of
/// mass and principal inertia (models/spatial_chain.urdf).
struct Link {
    origin: V,
    axis: V,
    slides: bool,
    mass: f64,
    com: V,
    inertia: V,
}

fn links() -> Vec<Link> {
    let l = |origin: V, axis: V, slides, mass, com: V, inertia: V| Link {
        origin,
        axis,
        slides,
        mass,
        com,
        inertia,
    };
    vec![
        l(
            [0.0; 3],
            [1.0, 0.0, 0.0],
            false,
            1.13,
            [0.02, -0.030, 0.15],
            [0.0110, 0.0133, 0.0087],
        ),
        l(
            [0.04, 0.0, 0.3],
            [0.0, 1.0, 0.0],
            false,
            1.26,
            [0.01, -0.045, 0.15],
            [0.0120, 0.0146, 0.0094],
        ),
        l(
            [0.0, 0.01, 0.3],
            [0.6, 0.0, 0.8],
            false,
            1.39,
            [0.02, -0.015, 0.15],
            [0.0130, 0.0159, 0.0101],
        ),
        l(
            [0.02, 0.0, 0.3],
            [1.0, 0.0, 0.0],
            false,
            1.52,
            [0.01, -0.030, 0.15],
            [0.0140, 0.0172, 0.0108],
        ),
        l(
            [0.04, 0.01, 0.3],
            [0.0, 1.0, 0.0],
            true,
            1.65,
            [0.02, -0.045, 0.15],
            [0.0150, 0.0185, 0.0115],
        ),
    ]
}

/// Rodrigues: the rotation by `q` about the unit axis `a`.
fn about(a: &V, q: f64) -> M {
    let (s, c) = q.sin_cos();
    let k = [[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]];
    core::array::from_fn(|i| {
        core::array::from_fn(|j| {
            let kk: f64 = (0..3).map(|m| k[i][m] * k[m][j]).sum();
            f64::from(u8::from(i == j)) + s * k[i][j] + (1.0 - c) * kk
        })
    })
}

fn add(a: &V, b: &V) -> V {
    core::array::from_fn(|i| a[i] + b[i])
}
fn sub(a: &V, b: &V) -> V {
    core::array::from_fn(|i| a[i] - b[i])
}
fn scale(k: f64, a: &V) -> V {
    a.map(|x| k * x)
}

/// Recursive Newton–Euler in ground axes: `τ = M(q) u̇ + C(q, u) + G(q)` of the rigid chain.
fn rnea(q: &[f64; DOF], u: &[f64; DOF], a: &[f64; DOF]) -> [f64; DOF] {
    let links = links();
    let g = [0.0, 0.0, -9.81];
    let (mut r, mut o) = (
        [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        [0.0; 3],
    );
    let (mut w, mut wd, mut ao) = ([0.0; 3], [0.0; 3], [0.0; 3]);
    let mut fwd = Vec::new();
    for (k, l) in links.iter().enumerate() {
        // The joint's axis in ground axes (its frame is the parent's, moved to the origin).
        let e = apply(&r, &l.axis);
        let mut d = l.origin;
        if l.slides {
            d = add(&d, &scale(q[k], &l.axis));
        }
        let rd = apply(&r, &d);
        // The new origin's acceleration, from the parent's frame.
        let mut a_new = add(&add(&ao, &cross(&wd, &rd)), &cross(&w, &cross(&w, &rd)));
        if l.slides {
            let ev = scale(u[k], &e);
            a_new = add(&add(&a_new, &scale(2.0, &cross(&w, &ev))), &scale(a[k], &e));
        } else {
            wd = add(&add(&wd, &scale(a[k], &e)), &cross(&w, &scale(u[k], &e)));
            w = add(&w, &scale(u[k], &e));
            r = mul(&r, &about(&l.axis, q[k]));
        }
        o = add(&o, &rd);
        ao = a_new;
        let c = apply(&r, &l.com);
        let ac = add(&add(&ao, &cross(&wd, &c)), &cross(&w, &cross(&w, &c)));
        // I in ground axes: R diag(I) Rᵀ.
        let ig = |v: &V| {
            let b: V = core::array::from_fn(|i| (0..3).map(|m| r[m][i] * v[m]).sum());
            apply(&r, &core::array::from_fn(|i| l.inertia[i] * b[i]))
        };
        let f = scale(l.mass, &sub(&ac, &g));
        let n = add(&ig(&wd), &cross(&w, &ig(&w)));
        fwd.push((e, o, add(&o, &c), f, n));
    }
    let mut tau = [0.0; DOF];
    let (mut f_out, mut n_out, mut o_out) = ([0.0; 3], [0.0; 3], [0.0; 3]);
    for k in (0..DOF).rev() {
        let (e, o, c, f, n) = fwd[k];
        // About this link's origin: its own wrench and the one of the links it carries.
        let n_here = add(
            &add(&n, &cross(&sub(&c, &o), &f)),
            &add(&n_out, &cross(&sub(&o_out, &o), &f_out)),
        );
        let f_here = add(&f, &f_out);
        tau[k] = if links[k].slides {
            dot(&e, &f_here)
        } else {
            dot(&e, &n_here)
        };
        (f_out, n_out, o_out) = (f_here, n_here, o);
    }
    tau
}

#[test]
fn the_recursive_inverse_dynamics_is_newton_euler_s() {
    let source = std::fs::read_to_string(concat!(env!("OUT_DIR"), "/spatial_chain.rs")).unwrap();
    assert!(
        source.contains("By the recursive Newton-Euler algorithm"),
        "the inverse dynamics should be the recursion's"
    );
    let p = Params::default();
    let model = Model::new(p).unwrap();
    let damping = 0.05;
    let mut rng = Rng(0x1234_5678);
    let (mut against_rnea, mut against_rows, mut round_trip) = (0.0f64, 0.0f64, 0.0f64);
    for _ in 0..300 {
        let q: [f64; DOF] = core::array::from_fn(|_| rng.uniform(-2.0, 2.0));
        let u: [f64; DOF] = core::array::from_fn(|_| rng.uniform(-3.0, 3.0));
        let a: [f64; DOF] = core::array::from_fn(|_| rng.uniform(-5.0, 5.0));
        let tau: [f64; DOF] = core::array::from_fn(|_| rng.uniform(-2.0, 2.0));
        let got = model.inverse_dynamics(&q, &u, &a);
        // The damper's torque -c u moved into C: + c u here.
        let mut want = rnea(&q, &u, &a);
        want[2] += damping * u[2];
        let scale = want.iter().fold(1.0f64, |m, v| m.max(v.abs()));
        let (mm, c, g) = (
            model.mass_matrix(&q),
            model.coriolis(&q, &u),
            model.gravity(&q),
        );
        for i in 0..DOF {
            against_rnea = against_rnea.max((got[i] - want[i]).abs() / scale);
            let rows: f64 = (0..DOF).map(|j| mm[i][j] * a[j]).sum::<f64>() + c[i] + g[i];
            against_rows = against_rows.max((got[i] - rows).abs() / scale);
        }
        let accel = model.forward_dynamics(&q, &u, &tau).unwrap();
        let back = model.inverse_dynamics(&q, &u, &accel);
        let q_in = model.generalized_forces(&q, &tau);
        for i in 0..DOF {
            round_trip = round_trip.max((back[i] - q_in[i]).abs() / scale);
        }
    }
    eprintln!(
        "spatial chain: recursive inverse dynamics against Newton-Euler written here {against_rnea:.1e}, \
         against M u̇ + C + G {against_rows:.1e}, ∘ forward dynamics = Q to {round_trip:.1e}"
    );
    assert!(against_rnea < 1e-12, "{against_rnea:e}");
    assert!(against_rows < 1e-12, "{against_rows:e}");
    assert!(round_trip < 1e-11, "{round_trip:e}");
}
