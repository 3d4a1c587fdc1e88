//! A model file that imports a URDF and adds what URDF cannot say: the thesis' unicycle from
//! `unicycle_robot.urdf` (its frame, wheel and reaction disk, their joints and inertias) and
//! `unicycle_robot.toml` (the frame's pose over the ground, the rolling wheel). Its constrained
//! accelerations equal those of the thesis' own model (`models/unicycle.toml`, whose equations
//! are checked against the thesis' printed matrices) at random states, through the change of
//! coordinates between the two: the URDF measures the wheel's turn on the frame
//! (`psi = beta + wheel_joint`), the thesis on the non-pitching wheel frame.

use rand::{rngs::StdRng, Rng, SeedableRng};
use unicycle_derive::constrained::Constrained;
use unicycle_derive::{structured, Model as File};
use unicycle_dynamics::unicycle::{Model, Params};
use unicycle_tests::root;

#[test]
fn the_unicycle_from_its_urdf_moves_as_the_thesis_unicycle() {
    let path = root().join("examples/wheel-pendulum/models/unicycle_robot.toml");
    let file = File::load(&path).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(file.inputs, ["tau_disk_joint", "tau_wheel_joint"]);
    assert_eq!(
        file.imports,
        [root().join("examples/wheel-pendulum/models/unicycle_robot.urdf")]
    );
    let worst = compare(&file, 0.0);
    assert!(worst < 1e-12, "{worst:e}");
}

/// An input the importing file adds (`push`) and loads it puts on the URDF's links (`push`
/// about X on the disk, its reaction on the frame) act as more disk torque: the thesis' `tau1
/// + push`.
#[test]
fn an_importing_file_adds_inputs_and_loads() {
    let models = root().join("examples/wheel-pendulum/models");
    let dir = tempfile::tempdir().unwrap();
    std::fs::copy(
        models.join("unicycle_robot.urdf"),
        dir.path().join("unicycle_robot.urdf"),
    )
    .unwrap();
    // A top-level key stands before the tables: `inputs` first, the loads last.
    let text = "inputs = [\"push\"]\n".to_string()
        + std::fs::read_to_string(models.join("unicycle_robot.toml"))
            .unwrap()
            .as_str()
        + "\n[[loads]]\nbody = \"disk\"\ntorque = [\"push\", \"0\", \"0\"]\n"
        + "\n[[loads]]\nbody = \"frame\"\ntorque = [\"-push\", \"0\", \"0\"]\n";
    let path = dir.path().join("pushed.toml");
    std::fs::write(&path, &text).unwrap();
    let file = File::load(&path).unwrap_or_else(|e| panic!("{e}\n{text}"));
    assert_eq!(file.inputs, ["tau_disk_joint", "tau_wheel_joint", "push"]);
    let worst = compare(&file, 1.0);
    assert!(worst < 1e-12, "{worst:e}");
}

/// The worst relative difference of the constrained accelerations of `file` (the imported
/// unicycle, with `push` as a third input if `push` is not zero) and the thesis model's.
fn compare(file: &File, push: f64) -> f64 {
    assert_eq!(
        file.coords,
        [
            "x",
            "y",
            "phi",
            "theta",
            "beta",
            "disk_joint",
            "wheel_joint"
        ],
        "base coordinates first, then the URDF's joints"
    );
    let s = structured::derive(file).unwrap_or_else(|e| panic!("{e}"));
    let c = Constrained::new(&s).unwrap_or_else(|e| panic!("{e}"));
    let params = file.default_values();
    let thesis = Model::new(Params::default()).unwrap();
    let mut rng = StdRng::seed_from_u64(5);
    let (mut worst, mut rolling) = (0.0f64, 0.0f64);
    for _ in 0..200 {
        // Thesis order: psi, theta, phi, beta, eta; inputs tau1 (disk), tau2 (wheel).
        let q: [f64; 5] = std::array::from_fn(|_| rng.random_range(-1.2..1.2));
        let u: [f64; 5] = std::array::from_fn(|_| rng.random_range(-4.0..4.0));
        let tau: [f64; 2] = std::array::from_fn(|_| rng.random_range(-2.0..2.0));
        let p = push * rng.random_range(-2.0..2.0);
        let want = thesis
            .forward_dynamics(&q, &u, &[tau[0] + p, tau[1]])
            .unwrap();
        let mut inputs = tau.to_vec();
        if push != 0.0 {
            inputs.push(p);
        }
        let [psi, theta, phi, beta, eta] = q;
        let [dpsi, dtheta, dphi, dbeta, deta] = u;
        let (x, y) = (rng.random_range(-5.0..5.0), rng.random_range(-5.0..5.0));
        let got = c
            .solve(
                &params,
                vec![x, y, phi, theta, beta, eta, psi - beta],
                vec![0.0, 0.0, dphi, dtheta, dbeta, deta, dpsi - dbeta],
                &inputs,
            )
            .unwrap_or_else(|e| panic!("{e}"));
        let a = &got.udot;
        let mapped = [a[4] + a[6], a[3], a[2], a[4], a[5]];
        let scale = want.iter().fold(1.0f64, |m, v| m.max(v.abs()));
        for k in 0..5 {
            worst = worst.max((mapped[k] - want[k]).abs() / scale);
        }
        // The contact point's speed: the thesis' rolling constraints (4-46, 4-47).
        let r = 0.25;
        rolling = rolling
            .max((got.u[0] - r * phi.cos() * dpsi).abs())
            .max((got.u[1] - r * phi.sin() * dpsi).abs());
    }
    eprintln!(
        "{}: against the thesis model: accelerations {worst:.1e}, contact speeds {rolling:.1e}",
        file.name
    );
    assert!(rolling < 1e-12, "{rolling:e}");
    worst
}
