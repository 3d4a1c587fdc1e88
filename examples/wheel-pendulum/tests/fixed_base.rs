//! The fixed-base double pendulum through `Config`, as a user's crate gets it: the runtime
//! trait says it has no contact coordinates, its contact velocity is zero, and its mass matrix
//! at rest and its accelerations equal the closed form of a compound double pendulum.

use unicycle_dynamics::Dynamics;
use wheel_pendulum::double_pendulum::{Model, Params, DOF};

#[test]
fn fixed_base_matches_the_closed_form() {
    let p = Params::default();
    let m = Model::new(p).unwrap();
    assert!(<Model as Dynamics<DOF, 2>>::CONTACT_COORDINATES.is_empty());
    let (q, u) = ([0.7, -0.4], [0.3, 1.1]);
    assert_eq!(Dynamics::contact_velocity(&m, &q, &u), [0.0, 0.0]);
    // M(q) = [[I1 + m1 a1² + m2 l1² + I2 + m2 a2² + 2 m2 l1 a2 cos b2, I2 + m2 a2² + m2 l1 a2 cos b2],
    //         [.., I2 + m2 a2²]] for absolute-angle-free (relative) coordinates b1, b2.
    let c2 = q[1].cos();
    let m22 = p.i2 + p.m2 * p.a2 * p.a2;
    let m12 = m22 + p.m2 * p.l1 * p.a2 * c2;
    let m11 = p.i1 + p.m1 * p.a1 * p.a1 + p.m2 * p.l1 * p.l1 + m22 + 2.0 * p.m2 * p.l1 * p.a2 * c2;
    let mm = m.mass_matrix(&q);
    for (got, want) in [(mm[0][0], m11), (mm[0][1], m12), (mm[1][1], m22)] {
        assert!((got - want).abs() < 1e-13, "{got} vs {want}");
    }
    // Accelerations: M a = tau − C − G with the closed-form C and G of the same pendulum.
    let s2 = q[1].sin();
    let h = p.m2 * p.l1 * p.a2 * s2;
    let c = [-h * (2.0 * u[0] * u[1] + u[1] * u[1]), h * u[0] * u[0]];
    let (s1, s12) = (q[0].sin(), (q[0] + q[1]).sin());
    let g = [
        p.g * ((p.m1 * p.a1 + p.m2 * p.l1) * s1 + p.m2 * p.a2 * s12),
        p.g * p.m2 * p.a2 * s12,
    ];
    let tau = [0.2, -0.1];
    let a = m.forward_dynamics(&q, &u, &tau).unwrap();
    for i in 0..2 {
        let lhs = mm[i][0] * a[0] + mm[i][1] * a[1] + c[i] + g[i];
        let rhs = [tau[0], tau[1]][i];
        assert!((lhs - rhs).abs() < 1e-12, "row {i}: {lhs} vs {rhs}");
    }
}
