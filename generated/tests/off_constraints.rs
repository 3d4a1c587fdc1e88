//! The constrained runtime refuses states off its constraints instead of returning numbers that
//! mean nothing: the bicycle's `forward_dynamics` with the front wheel lifted or with the
//! dependent speeds left unsolved is `Err(OffConstraints)` with the residuals; `consistent`
//! says `NotConverged` (with both residuals) when no contact is near, instead of giving up
//! silently.

use unicycle_dynamics::constrained::{consistent, HOLONOMIC_TOLERANCE};
use unicycle_dynamics::whipple::{Model, Params};
use unicycle_dynamics::{Dynamics, Error};

const PITCH: usize = 2;

fn at_5ms() -> (Model, [f64; 6], [f64; 6]) {
    let m = Model::new(Params::default()).unwrap();
    let mut q = [0.0, 0.05, 0.0, 0.1, 0.0, 0.0];
    let mut u = [0.0, 0.1, 0.0, -0.2, 16.6667, 0.0];
    let h = consistent(&m, &mut q, &mut u).unwrap();
    assert!(h < 1e-12);
    (m, q, u)
}

#[test]
fn consistent_states_are_accepted() {
    let (m, q, u) = at_5ms();
    let a = Dynamics::forward_dynamics(&m, &q, &u, &[0.0, 0.0]).unwrap();
    assert!(a.iter().all(|v| v.is_finite()));
}

#[test]
fn a_lifted_front_wheel_is_refused_with_its_height() {
    let (m, mut q, u) = at_5ms();
    // Pitch the frame until the front wheel is well off the ground.
    q[PITCH] -= 0.3;
    let h = m.holonomic(&q).unwrap();
    assert!(h[0].abs() > 0.1, "{h:?}");
    match Dynamics::forward_dynamics(&m, &q, &u, &[0.0, 0.0]) {
        Err(Error::OffConstraints { holonomic, .. }) => {
            assert!((holonomic - h[0].abs()).abs() < 1e-12);
            assert!(holonomic > HOLONOMIC_TOLERANCE);
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn unsolved_dependent_speeds_are_refused() {
    let (m, q, mut u) = at_5ms();
    for &j in <Model as Dynamics<6, 2>>::DEPENDENT_SPEEDS {
        u[j] = 0.0;
    }
    match Dynamics::forward_dynamics(&m, &q, &u, &[0.0, 0.0]) {
        Err(Error::OffConstraints { velocity, .. }) => assert!(velocity > 0.5, "{velocity}"),
        other => panic!("{other:?}"),
    }
    let e = Dynamics::forward_dynamics(&m, &q, &u, &[0.0, 0.0])
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("max |A(q) u|") && e.contains("consistent"),
        "{e}"
    );
}

#[test]
fn no_contact_near_is_an_error_not_a_state() {
    let m = Model::new(Params::default()).unwrap();
    // Lying almost flat and steered hard: Newton finds no contact of the front wheel.
    let mut q = [0.0, 1.5, 3.0, 1.5, 0.0, 0.0];
    let mut u = [0.0; 6];
    match consistent(&m, &mut q, &mut u) {
        Err(Error::NotConverged { holonomic, .. }) => assert!(holonomic > 0.1, "{holonomic}"),
        other => panic!("a state off the ground was accepted: {other:?}"),
    }
}

/// The README's conventions: upright and unsteered, the bicycle is on the ground at pitch 0;
/// rolling forward is positive rear_wheel_dot, v = rR · rear_wheel_dot, with the front wheel
/// turning the same way at rR / rF of the rate.
#[test]
fn upright_pitch_is_zero_and_forward_is_positive() {
    let p = Params::default();
    let m = Model::new(p).unwrap();
    let mut q = [0.0, 0.0, 0.2, 0.0, 0.0, 0.0];
    let mut u = [0.0, 0.0, 0.0, 0.0, 10.0, 0.0];
    consistent(&m, &mut q, &mut u).unwrap();
    assert!(q[PITCH].abs() < 1e-12, "pitch {}", q[PITCH]);
    assert!(
        (u[5] - 10.0 * p.rr / p.rf).abs() < 1e-12,
        "front wheel rate {}",
        u[5]
    );
    assert!(u[0].abs() < 1e-12 && u[PITCH].abs() < 1e-12);
}
