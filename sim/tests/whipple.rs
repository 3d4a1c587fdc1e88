//! The nonlinear Whipple bicycle (generated runtime, wheel constraints solved with the
//! dynamics): from a consistent state, a lean perturbation of 0.05 rad decays at 5 m/s (inside
//! the self-stable range 4.29–6.02 m/s) and grows at 3 m/s (weave); energy is conserved and the
//! holonomic constraint stays satisfied along the motion; a degenerate state is an error.

use unicycle_dynamics::whipple::{Model, Params};
use unicycle_dynamics::{Dynamics, Error as DynError};
use unicycle_sim::{simulate, Compiled, Method, Options, State, System, ZeroTorque};

const R_R: f64 = 0.3;

/// Lean and the holonomic residual along a torque-free run from lean 0.05 at speed `v`.
fn run(v: f64, t_end: f64) -> (Vec<(f64, f64)>, f64, f64) {
    let sys = Compiled(Model::new(Params::default()).unwrap());
    let coords = sys.coordinates();
    let at = |n: &str| coords.iter().position(|c| *c == n).unwrap();
    let mut x0 = State {
        q: vec![0.0; 6],
        u: vec![0.0; 6],
        xy: [0.0; 2],
    };
    x0.q[at("lean")] = 0.05;
    x0.u[at("rear_wheel")] = v / R_R;
    let h0 = sys.make_consistent(&mut x0.q, &mut x0.u).unwrap();
    assert!(h0 < 1e-14, "{h0}");
    // Rolling straight: the front wheel turns at v / rF, the yaw rate is zero.
    assert!(
        (x0.u[at("front_wheel")] - v / 0.35).abs() < 1e-12,
        "{:?}",
        x0.u
    );
    let e0 = sys.energy(&x0.q, &x0.u);
    let mut lean = Vec::new();
    let mut drift = 0.0f64;
    let opts = Options {
        t_end,
        dt: 1e-3,
        method: Method::Rk4,
        mu: None,
    };
    let summary = simulate(&sys, &mut ZeroTorque, x0, &opts, |s| {
        lean.push((s.t, s.state.q[at("lean")]));
        drift = drift.max(sys.holonomic_residual(&s.state.q).unwrap());
        Ok(())
    })
    .unwrap();
    (lean, drift, summary.max_energy_drift / e0)
}

/// The largest |lean| over the last second.
fn late_amplitude(lean: &[(f64, f64)], t_end: f64) -> f64 {
    lean.iter()
        .filter(|(t, _)| *t >= t_end - 1.0)
        .map(|(_, l)| l.abs())
        .fold(0.0, f64::max)
}

#[test]
fn at_five_metres_per_second_a_lean_perturbation_decays() {
    let (lean, drift, energy) = run(5.0, 8.0);
    let late = late_amplitude(&lean, 8.0);
    eprintln!("5 m/s: |lean| over the last second {late:.4} rad; holonomic drift {drift:.1e} m; energy drift {energy:.1e}");
    assert!(late < 0.02, "{late}");
    assert!(drift < 1e-9, "{drift}");
    assert!(energy < 1e-9, "{energy}");
}

#[test]
fn at_three_metres_per_second_the_weave_grows() {
    // Over 1.2 s, before the growing weave becomes a fall.
    let (lean, drift, energy) = run(3.0, 1.2);
    let late = late_amplitude(&lean, 1.2);
    eprintln!("3 m/s: |lean| over the last second {late:.4} rad; holonomic drift {drift:.1e} m; energy drift {energy:.1e}");
    assert!(late > 0.07, "{late}");
    assert!(drift < 1e-9, "{drift}");
    assert!(energy < 1e-9, "{energy}");
}

#[test]
fn a_degenerate_contact_geometry_is_an_error_not_nan() {
    let m = Model::new(Params::default()).unwrap();
    // Lying flat: the front axle is vertical and its contact point undefined.
    let mut q = [0.0; 6];
    q[1] = std::f64::consts::FRAC_PI_2;
    let e = m.constraint_matrix(&q).unwrap_err();
    assert!(matches!(e, DynError::Degenerate { .. }), "{e}");
    assert!(e.to_string().contains("degenerate state"), "{e}");
    let u = [0.0, 0.0, 0.0, 0.0, 1.0, 0.0];
    assert!(m.forward_dynamics(&q, &u, &[0.0, 0.0]).is_err());
    assert_eq!(<Model as Dynamics<6, 2>>::DEPENDENT, &[2]);
}
