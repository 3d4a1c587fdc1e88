//! The Riccati solver against closed forms, and the LQR balance of the upright unicycle.

use nalgebra::DMatrix;
use unicycle_dynamics::unicycle;
use unicycle_sim::lqr::{care, Lqr};
use unicycle_sim::{simulate, Compiled, Method, Options, State};

#[test]
fn care_matches_closed_forms() {
    // Scalar: 2x − x² + 1 = 0 → x = 1 + √2.
    let one = DMatrix::from_element(1, 1, 1.0);
    let x = care(&one, &one, &one, &one).unwrap();
    assert!((x[(0, 0)] - (1.0 + 2f64.sqrt())).abs() < 1e-12, "{x}");
    // Double integrator, Q = I, R = 1: X = [[√3, 1], [1, √3]].
    let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]);
    let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
    let x = care(&a, &b, &DMatrix::identity(2, 2), &one).unwrap();
    let s3 = 3f64.sqrt();
    let want = DMatrix::from_row_slice(2, 2, &[s3, 1.0, 1.0, s3]);
    assert!((&x - &want).norm() < 1e-10, "{x}");
    // An unstabilisable system has no solution: ẋ = x with no input.
    let zero = DMatrix::from_element(1, 1, 0.0);
    assert!(care(&one, &zero, &one, &one).is_err());
}

/// From 5° of tilt and a 5° rod offset, the LQR (disk τ1 lateral, wheel τ2 longitudinal)
/// brings the unicycle upright and keeps it there, with the wheel on the ground throughout.
#[test]
fn lqr_balances_the_unicycle() {
    let sys = Compiled(unicycle::Model::new(unicycle::Params::default()).unwrap());
    let mut lqr = Lqr::design(&sys, &[0.0; 5]).unwrap();
    assert_eq!(
        lqr.names,
        [
            "theta",
            "beta",
            "psi_dot",
            "theta_dot",
            "beta_dot",
            "eta_dot"
        ]
    );
    let deg = std::f64::consts::PI / 180.0;
    let x0 = State {
        q: vec![0.0, 5.0 * deg, 0.0, 5.0 * deg, 0.0],
        u: vec![0.0; 5],
        xy: [0.0; 2],
    };
    let opts = Options {
        t_end: 20.0,
        dt: 1e-3,
        method: Method::Rk4,
        mu: Some(1.0),
    };
    let mut late: f64 = 0.0;
    let mut peak_tau: f64 = 0.0;
    let mut slip: f64 = 0.0;
    simulate(&sys, &mut lqr, x0, &opts, |s| {
        peak_tau = peak_tau.max(s.tau[0].abs()).max(s.tau[1].abs());
        let c = s.contact.expect("the unicycle touches the ground");
        slip = slip.max(c[0].hypot(c[1]) / c[2]);
        if s.t >= 17.0 {
            late = late.max(s.state.q[1].abs()).max(s.state.q[3].abs());
        }
        Ok(())
    })
    .unwrap();
    eprintln!(
        "LQR: max |theta|, |beta| over 17..20 s = {late:e} rad; peak torque {peak_tau:.3} N m; max |F_t|/N = {slip:.3}"
    );
    assert!(late < 1e-4, "{late:e}");
    assert!(slip < 0.5 && peak_tau < 10.0);
}

/// The bicycle standing still (its wheels' constraints: the LQR designs on the manifold's
/// independent states, from the generated code's linearization) is balanced by lean and steer
/// torques from a lean of 0.05 rad, its front wheel staying on the ground.
#[test]
fn lqr_balances_the_standing_bicycle() {
    use unicycle_dynamics::whipple;
    use unicycle_sim::System;
    let sys = Compiled(whipple::Model::new(whipple::Params::default()).unwrap());
    let mut lqr = Lqr::design(&sys, &[0.0; 6]).unwrap();
    assert_eq!(lqr.names, ["lean", "steer", "lean_dot", "steer_dot"]);
    let lean = sys.coordinates().iter().position(|c| *c == "lean").unwrap();
    let mut x0 = State::zero(6);
    x0.q[lean] = 0.05;
    sys.make_consistent(&mut x0.q, &mut x0.u).unwrap();
    let opts = Options {
        t_end: 5.0,
        dt: 1e-3,
        method: Method::Rk4,
        mu: None,
    };
    let (mut late, mut drift): (f64, f64) = (0.0, 0.0);
    simulate(&sys, &mut lqr, x0, &opts, |s| {
        if s.t >= 4.0 {
            late = late.max(s.state.q[lean].abs());
        }
        drift = drift.max(sys.holonomic_residual(&s.state.q).unwrap());
        Ok(())
    })
    .unwrap();
    eprintln!(
        "standing bicycle under LQR: max |lean| over 4..5 s = {late:e}, holonomic drift {drift:e}"
    );
    assert!(late < 1e-5, "{late:e}");
    assert!(drift < 1e-8, "{drift:e}");
}
