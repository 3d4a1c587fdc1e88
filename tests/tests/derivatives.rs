//! The generated derivatives of the bundled models' forward and inverse dynamics against
//! central differences of `forward_dynamics` and `inverse_dynamics` themselves, at random
//! states (tilt up to 1 rad) and parameters: each matrix within 1e-6 of its largest entry
//! (the differences' own error, step 1e-5, is about 1e-9). The f32 twins agree with the f64
//! functions to 1e-3. (URDF robots: against Pinocchio's `computeABADerivatives` and
//! `computeRNEADerivatives`, `benches/urdf_pinocchio.py`, run by `cli/tests/urdf.rs`.)

use unicycle_tests::foreign::samples;

/// The largest `|a − b|` over the largest `|b|` (1 where `b` vanishes).
fn relative(a: &[f64], b: &[f64]) -> f64 {
    let scale = b.iter().fold(1e-300f64, |m, v| m.max(v.abs()));
    a.iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
        / scale
}

macro_rules! check {
    ($m:ident) => {{
        use unicycle_dynamics::$m::{Model, Params, DOF, INPUTS};
        const H: f64 = 1e-5;
        let defaults = Params::default().to_array();
        let s = samples(&defaults, DOF, INPUTS, 60, 1.0, 31);
        let (mut worst, mut worst32, mut tested) = (0.0f64, 0.0f64, 0);
        // The last two samples are the error cases of the foreign tests.
        for x in &s[..s.len() - 2] {
            let Ok(m) = Model::new(Params::from_array(x.params.clone().try_into().unwrap())) else {
                continue;
            };
            let q: [f64; DOF] = x.q.clone().try_into().unwrap();
            let u: [f64; DOF] = x.u.clone().try_into().unwrap();
            let tau: [f64; INPUTS] = x.tau.clone().try_into().unwrap();
            let Ok(a) = m.forward_dynamics(&q, &u, &tau) else {
                continue;
            };
            tested += 1;
            let (dq, du, dt) = m.forward_dynamics_derivatives(&q, &u, &tau).unwrap();
            let (iq, iu) = m.inverse_dynamics_derivatives(&q, &u, &a);
            // Column l of each derivative: the central difference along argument l.
            let fd = |which: usize, l: usize| -> Vec<f64> {
                let (mut q1, mut u1, mut t1) = (q, u, tau);
                let (mut q2, mut u2, mut t2) = (q, u, tau);
                match which {
                    0 => (q1[l] += H, q2[l] -= H),
                    1 => (u1[l] += H, u2[l] -= H),
                    _ => (t1[l] += H, t2[l] -= H),
                };
                let (p, n) = (
                    m.forward_dynamics(&q1, &u1, &t1).unwrap(),
                    m.forward_dynamics(&q2, &u2, &t2).unwrap(),
                );
                (0..DOF).map(|i| (p[i] - n[i]) / (2.0 * H)).collect()
            };
            let id = |which: usize, l: usize| -> Vec<f64> {
                let (mut q1, mut u1, mut q2, mut u2) = (q, u, q, u);
                match which {
                    0 => (q1[l] += H, q2[l] -= H),
                    _ => (u1[l] += H, u2[l] -= H),
                };
                let (p, n) = (
                    m.inverse_dynamics(&q1, &u1, &a),
                    m.inverse_dynamics(&q2, &u2, &a),
                );
                (0..DOF).map(|i| (p[i] - n[i]) / (2.0 * H)).collect()
            };
            // Row-major generated matrices against the differences, column by column.
            let columns = |g: &dyn Fn(usize, usize) -> f64, cols: usize, d: &dyn Fn(usize) -> Vec<f64>| {
                let (mut got, mut want) = (Vec::new(), Vec::new());
                for l in 0..cols {
                    want.extend(d(l));
                    got.extend((0..DOF).map(|i| g(i, l)));
                }
                relative(&got, &want)
            };
            let errs = [
                columns(&|i, l| dq[i][l], DOF, &|l| fd(0, l)),
                columns(&|i, l| du[i][l], DOF, &|l| fd(1, l)),
                columns(&|i, l| dt[i][l], INPUTS, &|l| fd(2, l)),
                columns(&|i, l| iq[i][l], DOF, &|l| id(0, l)),
                columns(&|i, l| iu[i][l], DOF, &|l| id(1, l)),
            ];
            for (k, e) in errs.iter().enumerate() {
                assert!(
                    *e < 1e-6,
                    "{}: derivative block {k} off its central difference by {e:e} at q {q:?}, u {u:?}",
                    stringify!($m)
                );
                worst = worst.max(*e);
            }
            // The single-precision twins.
            let m32 = unicycle_dynamics::$m::f32::Model::new(Params::from_array(x.params.clone().try_into().unwrap())).unwrap();
            let c = |v: &[f64]| -> Vec<f32> { v.iter().map(|x| *x as f32).collect() };
            let (q32, u32, t32): ([f32; DOF], [f32; DOF], [f32; INPUTS]) = (
                c(&q).try_into().unwrap(),
                c(&u).try_into().unwrap(),
                c(&tau).try_into().unwrap(),
            );
            let (dq32, _, _) = m32.forward_dynamics_derivatives(&q32, &u32, &t32).unwrap();
            let flat = |g: &[[f64; DOF]; DOF]| g.iter().flatten().copied().collect::<Vec<_>>();
            let flat32: Vec<f64> = dq32.iter().flatten().map(|v| *v as f64).collect();
            worst32 = worst32.max(relative(&flat32, &flat(&dq)));
        }
        assert!(tested > 40, "{}: only {tested} states", stringify!($m));
        assert!(worst32 < 1e-3, "{}: f32 derivatives off by {worst32:e}", stringify!($m));
        eprintln!(
            "{}: derivatives at {tested} states within {worst:.1e} of central differences; f32 {worst32:.1e}",
            stringify!($m)
        );
    }};
}

#[test]
fn derivatives_are_those_of_the_dynamics() {
    check!(wheel);
    check!(wheel_frame);
    check!(unicycle);
}
