//! The generated runtime equals the derivation's polynomials evaluated directly (rel 1e-12),
//! at random states and parameters; M is symmetric positive definite there.

use rand::{rngs::StdRng, Rng, SeedableRng};
use unicycle_derive::{Derivation, Values};
use unicycle_tests::derived;

fn close(a: f64, b: f64, scale: f64) -> bool {
    (a - b).abs() <= 1e-12 * scale.max(1.0)
}

macro_rules! check_model {
    ($name:literal, $m:ident) => {{
        use unicycle_dynamics::$m::{Model, Params, DOF, INPUTS};
        let d: Derivation = derived($name);
        let mut rng = StdRng::seed_from_u64(3);
        for _ in 0..300 {
            let defaults = Params::default().to_array();
            let pv: Vec<f64> = defaults.iter().map(|v| v * rng.random_range(0.5..1.5)).collect();
            let model = Model::new(Params::from_array(pv.clone().try_into().unwrap())).unwrap();
            let q: [f64; DOF] = core::array::from_fn(|_| rng.random_range(-3.0..3.0));
            let u: [f64; DOF] = core::array::from_fn(|_| rng.random_range(-5.0..5.0));
            let tau: [f64; INPUTS] = core::array::from_fn(|_| rng.random_range(-2.0..2.0));
            let mut coords = q.to_vec();
            coords.extend([0.0, 0.0]);
            let v = Values { params: &pv, coords: &coords, rates: &u, accels: &[], inputs: &tau, extras: &[] };
            let e = &d.lagrange;
            let m = model.mass_matrix(&q);
            let c = model.coriolis(&q, &u);
            let g = model.gravity(&q);
            let f = model.generalized_forces(&q, &tau);
            let (mf, rhs) = model.mass_and_rhs(&q, &u, &tau);
            for i in 0..DOF {
                for j in 0..DOF {
                    let want = e.mass[i][j].eval(&v);
                    assert!(close(m[i][j], want, want.abs()), "{} M[{i}][{j}]: {} vs {want}", $name, m[i][j]);
                    assert_eq!(m[i][j], m[j][i]);
                    assert!(close(mf[i][j], want, want.abs()));
                }
                let (wc, wg, wf) = (e.coriolis[i].eval(&v), e.gravity[i].eval(&v), e.forces[i].eval(&v));
                let scale = 1.0 + wc.abs() + wg.abs() + wf.abs();
                assert!(close(c[i], wc, scale), "{} C[{i}]: {} vs {wc}", $name, c[i]);
                assert!(close(g[i], wg, scale), "{} G[{i}]", $name);
                assert!(close(f[i], wf, scale), "{} Q[{i}]", $name);
                assert!(close(rhs[i], wf - wc - wg, 10.0 * scale), "{} rhs[{i}]", $name);
            }
            let we = d.energy.eval(&v);
            assert!(close(model.energy(&q, &u), we, we.abs()), "{} energy", $name);
            let cv = model.contact_velocity(&q, &u);
            for k in 0..2 {
                let w = d.contact_rates[k].eval(&v);
                assert!(close(cv[k], w, w.abs()), "{} contact velocity", $name);
            }
            // Reaction forces at the accelerations of the motion.
            let udot = model.forward_dynamics(&q, &u, &tau).expect("M positive definite");
            let va = Values { accels: &udot, ..v };
            let react = model.reactions(&q, &u, &udot, &tau);
            let want: Vec<f64> = d.reactions.iter().flatten().map(|p| p.eval(&va)).collect();
            // The forces first; the moments after them are checked against physics in
            // examples/wheel-pendulum/tests/reaction_moments.rs.
            assert!(react.len() >= want.len());
            // Both sides evaluate the same polynomials in the same u̇: rounding grows with u̇.
            let scale: f64 = 1.0 + udot.iter().map(|a| a.abs()).sum::<f64>();
            for (k, (r, w)) in react.iter().zip(&want).enumerate() {
                assert!(close(*r, *w, scale * (1.0 + w.abs())), "{} reaction {k}: {r} vs {w}", $name);
            }
            // Symmetric positive definite: the LDLᵀ solve succeeds, and forward dynamics solves M a = rhs.
            let a = model.forward_dynamics(&q, &u, &tau).expect("M positive definite");
            for i in 0..DOF {
                let r: f64 = (0..DOF).map(|j| m[i][j] * a[j]).sum();
                assert!((r - rhs[i]).abs() <= 1e-9 * (1.0 + rhs[i].abs()), "{} M a != rhs", $name);
            }
        }
    }};
}

#[test]
fn wheel() {
    check_model!("wheel", wheel);
}

#[test]
fn wheel_frame() {
    check_model!("wheel_frame", wheel_frame);
}

#[test]
fn unicycle() {
    check_model!("unicycle", unicycle);
}
