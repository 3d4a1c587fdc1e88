//! The unicycle a model file builds from its URDF (`models/unicycle_robot.toml` importing
//! `unicycle_robot.urdf`), compiled through `Config` as a user's crate gets it, moves as the
//! thesis' unicycle compiled into the runtime (whose equations are checked against the
//! thesis' printed matrices): equal accelerations at random states, through the change of
//! coordinates `psi = beta + wheel_joint` (the URDF measures the wheel's turn on the frame).

use rand::{rngs::StdRng, Rng, SeedableRng};
use wheel_pendulum::unicycle_robot::{Model, Params, COORDINATES, INPUTS};

#[test]
fn the_compiled_unicycle_from_urdf_equals_the_thesis_unicycle() {
    assert_eq!(
        COORDINATES,
        [
            "x",
            "y",
            "phi",
            "theta",
            "beta",
            "disk_joint",
            "wheel_joint"
        ]
    );
    assert_eq!(INPUTS, 2);
    let ours = Model::new(Params::default()).unwrap();
    let thesis = unicycle_dynamics::unicycle::Model::new(Default::default()).unwrap();
    let r = Params::default().r;
    let mut rng = StdRng::seed_from_u64(3);
    let mut worst = 0.0f64;
    for _ in 0..300 {
        let q: [f64; 5] = std::array::from_fn(|_| rng.random_range(-1.2..1.2));
        let u: [f64; 5] = std::array::from_fn(|_| rng.random_range(-4.0..4.0));
        let tau: [f64; 2] = std::array::from_fn(|_| rng.random_range(-2.0..2.0));
        let want = thesis.forward_dynamics(&q, &u, &tau).unwrap();
        let [psi, theta, phi, beta, eta] = q;
        let [dpsi, dtheta, dphi, dbeta, deta] = u;
        // A consistent state: the contact point rolls (thesis 4-46, 4-47).
        let qq = [0.3, -0.2, phi, theta, beta, eta, psi - beta];
        let uu = [
            r * phi.cos() * dpsi,
            r * phi.sin() * dpsi,
            dphi,
            dtheta,
            dbeta,
            deta,
            dpsi - dbeta,
        ];
        let a = ours.forward_dynamics(&qq, &uu, &tau).unwrap();
        let mapped = [a[4] + a[6], a[3], a[2], a[4], a[5]];
        let scale = want.iter().fold(1.0f64, |m, v| m.max(v.abs()));
        for k in 0..5 {
            worst = worst.max((mapped[k] - want[k]).abs() / scale);
        }
    }
    eprintln!("unicycle_robot (compiled) against the thesis unicycle: {worst:.1e}");
    assert!(worst < 1e-12, "{worst:e}");
}
