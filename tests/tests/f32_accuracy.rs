//! The single-precision models against the f64 ones: forward dynamics at random states with
//! tilt up to 1 rad, relative error of the accelerations ≤ 1e-4 (the constants are computed
//! in f64 and rounded once). Both are evaluated at the same (f32-representable) inputs, so
//! what is measured is the error of the f32 arithmetic, not of rounding the state.

use rand::{rngs::StdRng, Rng, SeedableRng};

/// The bound the issue sets and the README states.
const BOUND: f64 = 1e-4;

macro_rules! worst_error {
    ($m:ident) => {{
        use unicycle_dynamics::$m::{f32, Model, Params, DOF, INPUTS};
        let mut rng = StdRng::seed_from_u64(32);
        let mut worst = 0.0f64;
        for _ in 0..2000 {
            let pv = Params::default()
                .to_array()
                .map(|v| v * rng.random_range(0.7..1.3));
            let p = Params::from_array(pv);
            let (m64, m32) = (Model::new(p).unwrap(), f32::Model::new(p).unwrap());
            // Tilt (theta) and the other angles within 1 rad of upright; spin angles anywhere.
            let q32: [f32; DOF] = core::array::from_fn(|i| {
                if i == 1 || i == 3 {
                    rng.random_range(-1.0..1.0)
                } else {
                    rng.random_range(-3.2..3.2)
                }
            });
            let u32: [f32; DOF] = core::array::from_fn(|_| rng.random_range(-3.0..3.0));
            let t32: [f32; INPUTS] = core::array::from_fn(|_| rng.random_range(-1.0..1.0));
            let (q, u, tau) = (q32.map(f64::from), u32.map(f64::from), t32.map(f64::from));
            let a64 = m64.forward_dynamics(&q, &u, &tau).unwrap();
            let a32 = m32.forward_dynamics(&q32, &u32, &t32).unwrap();
            let norm = a64.iter().fold(0.0f64, |m, a| m.max(a.abs()));
            let err = a64
                .iter()
                .zip(&a32)
                .fold(0.0f64, |m, (a, b)| m.max((a - f64::from(*b)).abs()));
            worst = worst.max(err / norm);
        }
        worst
    }};
}

#[test]
fn f32_forward_dynamics_within_1e_4_of_f64() {
    for (name, worst) in [
        ("wheel", worst_error!(wheel)),
        ("wheel_frame", worst_error!(wheel_frame)),
        ("unicycle", worst_error!(unicycle)),
    ] {
        eprintln!("{name}: worst relative error of f32 forward dynamics {worst:.2e}");
        assert!(worst <= BOUND, "{name}: {worst:e} > {BOUND:e}");
        // Not trivially equal: the f32 path really is single precision.
        assert!(worst > 1e-9, "{name}: f32 error {worst:e} looks like f64");
    }
}

#[test]
fn f32_model_rejects_what_the_f64_model_rejects() {
    use unicycle_dynamics::unicycle::{f32, Params};
    let p = Params {
        m: -1.0,
        ..Params::default()
    };
    assert!(f32::Model::new(p).is_err());
    let m = f32::Model::new(Params::default()).unwrap();
    let e = m.forward_dynamics(&[0.0, f32::NAN, 0.0, 0.0, 0.0], &[0.0; 5], &[0.0; 2]);
    assert_eq!(
        e,
        Err(unicycle_dynamics::Error::NonFinite {
            what: "q",
            index: 1
        })
    );
}

/// The bicycle's f32 twin (a model with a rolling front wheel): at 1000 random states made
/// consistent in f64, then rounded to f32, the f32 forward dynamics is within 1e-4 of the f64
/// one; the f32 `consistent` completes a perturbed state to the f64 one within 1e-5 (its
/// convergence bound, `constrained::CONVERGED_F32`).
#[test]
fn f32_bicycle_within_1e_4_of_f64() {
    use unicycle_dynamics::whipple::{f32, Model, Params, DOF, INPUTS};
    let (m64, m32) = (
        Model::new(Params::default()).unwrap(),
        f32::Model::new(Params::default()).unwrap(),
    );
    let mut rng = StdRng::seed_from_u64(33);
    let (mut worst, mut worst_q) = (0.0f64, 0.0f64);
    let mut n = 0;
    while n < 1000 {
        let mut q: [f64; DOF] = core::array::from_fn(|_| rng.random_range(-3.0..3.0));
        q[1] = rng.random_range(-0.5..0.5);
        q[2] = 0.0;
        q[3] = rng.random_range(-0.8..0.8);
        let mut u: [f64; DOF] = core::array::from_fn(|_| rng.random_range(-5.0..5.0));
        let tau: [f64; INPUTS] = core::array::from_fn(|_| rng.random_range(-2.0..2.0));
        let (q0, u0) = (q, u);
        if m64.consistent(&mut q, &mut u).is_err() {
            continue;
        }
        n += 1;
        let (q32, u32, t32) = (
            q.map(|v| v as f32),
            u.map(|v| v as f32),
            tau.map(|v| v as f32),
        );
        let a64 = m64
            .forward_dynamics(
                &q32.map(f64::from),
                &u32.map(f64::from),
                &t32.map(f64::from),
            )
            .unwrap();
        let a32 = m32.forward_dynamics(&q32, &u32, &t32).unwrap();
        let norm = a64.iter().fold(0.0f64, |m, a| m.max(a.abs()));
        let err = a64
            .iter()
            .zip(&a32)
            .fold(0.0f64, |m, (a, b)| m.max((a - f64::from(*b)).abs()));
        worst = worst.max(err / norm);
        let (mut qc, mut uc) = (q0.map(|v| v as f32), u0.map(|v| v as f32));
        m32.consistent(&mut qc, &mut uc).unwrap();
        let dq = q
            .iter()
            .zip(&qc)
            .fold(0.0f64, |m, (a, b)| m.max((a - f64::from(*b)).abs()));
        worst_q = worst_q.max(dq);
    }
    eprintln!(
        "whipple f32: forward dynamics within {worst:.2e}, consistent q within {worst_q:.2e}"
    );
    assert!(worst <= BOUND, "{worst:e} > {BOUND:e}");
    assert!(worst > 1e-9, "f32 error {worst:e} looks like f64");
    assert!(worst_q <= 1e-5, "consistent: {worst_q:e}");
}
