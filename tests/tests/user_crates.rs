//! Users' crates outside this workspace, as the README tells users to write them, built from a
//! fresh lock file (no `Cargo.lock` of ours, so cargo resolves every dependency anew, as it
//! does for a user) in cargo's default dev profile (with debug info), and run:
//!
//! - `my-robot`: `unicycle_codegen::Config` in its `build.rs` generates its own copies of the
//!   unicycle and of the bicycle (a rolling front wheel: the constrained runtime) (Symbolica
//!   runs in that build script only); `main` prints `forward_dynamics` at given states, and the
//!   bicycle's `consistent` state, accelerations and constraint forces;
//! - `my-app`: depends on `unicycle-dynamics` alone (no CAS in its dependency tree) and prints
//!   the bundled unicycle's and bicycle's accelerations.
//!
//! Their output must equal this workspace's generated code bit for bit (the same code compiled
//! twice; Rust does not contract or reorder floating point). The two share one target folder
//! under this workspace's `target/`, so a second run rebuilds nothing.
//!
//! The fresh resolution needs the crates.io index (network), as a user's first build does.

use std::path::{Path, PathBuf};
use std::process::Command;

use rand::{Rng, SeedableRng};
use unicycle_dynamics::{constrained, unicycle, whipple, Dynamics};
use unicycle_tests::root;

/// Random states of the unicycle: `(q, u, tau)`.
fn unicycle_states() -> Vec<([f64; 5], [f64; 5], [f64; 2])> {
    let mut rng = rand::rngs::StdRng::seed_from_u64(24);
    (0..20)
        .map(|_| {
            let mut q: [f64; 5] = std::array::from_fn(|_| rng.random_range(-3.0..3.0));
            q[1] = rng.random_range(-0.8..0.8);
            let u = std::array::from_fn(|_| rng.random_range(-2.0..2.0));
            let tau = std::array::from_fn(|_| rng.random_range(-1.0..1.0));
            (q, u, tau)
        })
        .collect()
}

/// What both crates' `main` print for the unicycle, one line per state, computed here.
fn unicycle_lines(m: &unicycle::Model) -> Vec<String> {
    unicycle_states()
        .iter()
        .map(|(q, u, tau)| format!("{:?}", m.forward_dynamics(q, u, tau).unwrap()))
        .collect()
}

/// `const STATES: [([f64; 5], [f64; 5], [f64; 2]); N]` as Rust source (Debug of f64 round-trips).
fn states_source() -> String {
    let s = unicycle_states();
    let items: Vec<String> = s
        .iter()
        .map(|(q, u, t)| format!("    ({q:?}, {u:?}, {t:?}),"))
        .collect();
    format!(
        "const STATES: [([f64; 5], [f64; 5], [f64; 2]); {}] = [\n{}\n];\n",
        s.len(),
        items.join("\n")
    )
}

/// The bicycle at 5 m/s, leaning and steering a little, completed to a consistent state.
fn bicycle_line() -> String {
    let m = whipple::Model::new(whipple::Params::default()).unwrap();
    let mut q = [0.1, 0.05, 0.0, 0.1, 0.3, 0.2];
    let mut u = [0.0, 0.1, 0.0, -0.2, 16.6667, 0.0];
    constrained::consistent(&m, &mut q, &mut u).unwrap();
    let a = <whipple::Model as Dynamics<6, 2>>::forward_dynamics(&m, &q, &u, &[0.0, 0.0]).unwrap();
    format!("{a:?}")
}

const BICYCLE_MAIN: &str = r#"
    let b = unicycle_dynamics::whipple::Model::new(Default::default()).unwrap();
    let mut q = [0.1, 0.05, 0.0, 0.1, 0.3, 0.2];
    let mut u = [0.0, 0.1, 0.0, -0.2, 16.6667, 0.0];
    unicycle_dynamics::constrained::consistent(&b, &mut q, &mut u).unwrap();
    let a = <unicycle_dynamics::whipple::Model as Dynamics<6, 2>>::forward_dynamics(&b, &q, &u, &[0.0, 0.0]).unwrap();
    println!("{a:?}");
"#;

fn manifest(name: &str, build_dep: bool) -> String {
    let r = root().canonicalize().unwrap();
    let path = |p: &str| format!("{:?}", r.join(p).display().to_string());
    let mut s = format!(
        "[package]\nname = \"{name}\"\nversion = \"0.1.0\"\nedition = \"2021\"\npublish = false\n\n\
         [dependencies]\nunicycle-dynamics = {{ path = {} }}\n",
        path("generated")
    );
    if build_dep {
        s += &format!(
            "\n[build-dependencies]\nunicycle-codegen = {{ path = {} }}\n",
            path("codegen")
        );
    }
    // Its own workspace: not part of whatever folder holds it.
    s + "\n[workspace]\n"
}

fn write(path: &Path, text: &str) {
    std::fs::create_dir_all(path.parent().unwrap()).unwrap();
    std::fs::write(path, text).unwrap();
}

/// `cargo generate-lockfile`, then `cargo run`: the program's stdout lines.
fn build_and_run(dir: &Path, target: &Path) -> (Vec<String>, String) {
    let cargo = |args: &[&str]| {
        let o = Command::new(env!("CARGO"))
            .args(args)
            .current_dir(dir)
            .env("CARGO_TARGET_DIR", target)
            .env_remove("RUSTFLAGS")
            .env_remove("CARGO_ENCODED_RUSTFLAGS")
            .output()
            .expect("cargo runs");
        assert!(
            o.status.success(),
            "cargo {} in {} failed:\n{}",
            args.join(" "),
            dir.display(),
            String::from_utf8_lossy(&o.stderr)
        );
        o
    };
    assert!(!dir.join("Cargo.lock").exists());
    cargo(&["generate-lockfile", "--quiet"]);
    let lock = std::fs::read_to_string(dir.join("Cargo.lock")).unwrap();
    let out = cargo(&["run", "--quiet"]);
    let lines = String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(str::to_string)
        .collect();
    (lines, lock)
}

/// The version cargo locked for `name`, if the lock file has it.
fn locked_version(lock: &str, name: &str) -> Option<String> {
    let key = format!("name = \"{name}\"\nversion = \"");
    let at = lock.find(&key)? + key.len();
    Some(lock[at..].split('"').next()?.to_string())
}

/// A bicycle state the user's crate completes and evaluates (lean, steer, rolling).
const BIKE_Q: [f64; 6] = [0.0, 0.1, 0.0, 0.2, 0.0, 0.0];
const BIKE_U: [f64; 6] = [0.0, 0.3, 0.0, 0.1, -10.0, 0.0];

fn target_dir() -> PathBuf {
    root().join("target/user-crates")
}

/// The four-bar of `cli/tests/data/four_bar.toml` (a 0.1, b 0.35, c 0.3, d 0.4; masses, inertias
/// as there): the coupler's and rocker's absolute angles closing it at crank angle `t`.
fn four_bar_closure(t: f64, mut x: [f64; 2]) -> (f64, f64) {
    let (a, b, c, d) = (0.1, 0.35, 0.3, 0.4);
    for _ in 0..60 {
        let r = [
            a * t.cos() + b * x[0].cos() - d - c * x[1].cos(),
            -a * t.sin() - b * x[0].sin() + c * x[1].sin(),
        ];
        let j = [
            [-b * x[0].sin(), c * x[1].sin()],
            [-b * x[0].cos(), c * x[1].cos()],
        ];
        let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
        x[0] -= (j[1][1] * r[0] - j[0][1] * r[1]) / det;
        x[1] -= (-j[1][0] * r[0] + j[0][0] * r[1]) / det;
    }
    (x[0], x[1])
}

/// The four-bar's reduced mass `m(t)` and potential `V(t)` at crank angle `t`.
fn four_bar_reduced(t: f64, guess: [f64; 2]) -> (f64, f64, [f64; 2]) {
    let (a, b, c, d) = (0.1, 0.35, 0.3, 0.4);
    let (m, i) = ([0.5, 1.2, 0.9], [0.0004, 0.012, 0.007]);
    let (p, r) = four_bar_closure(t, guess);
    // Rates per unit crank rate: a e'(t) + b e'(p) ṗ = c e'(r) ṙ, e'(φ) = (−sin φ, −cos φ).
    let j = [[-b * p.sin(), c * r.sin()], [-b * p.cos(), c * r.cos()]];
    let rhs = [a * t.sin(), a * t.cos()];
    let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
    let dp = (j[1][1] * rhs[0] - j[0][1] * rhs[1]) / det;
    let dr = (-j[1][0] * rhs[0] + j[0][0] * rhs[1]) / det;
    let e = |f: f64| [-f.sin(), -f.cos()];
    let v1 = e(t).map(|x| a / 2.0 * x);
    let v2 = [
        a * e(t)[0] + b / 2.0 * e(p)[0] * dp,
        a * e(t)[1] + b / 2.0 * e(p)[1] * dp,
    ];
    let v3 = e(r).map(|x| c / 2.0 * x * dr);
    let sq = |v: [f64; 2]| v[0] * v[0] + v[1] * v[1];
    let mass =
        m[0] * sq(v1) + i[0] + m[1] * sq(v2) + i[1] * dp * dp + m[2] * sq(v3) + i[2] * dr * dr;
    let z = [
        -a / 2.0 * t.sin(),
        -a * t.sin() - b / 2.0 * p.sin(),
        -c / 2.0 * r.sin(),
    ];
    let _ = d;
    (
        mass,
        9.81 * (m[0] * z[0] + m[1] * z[1] + m[2] * z[2]),
        [p, r],
    )
}

/// The crank acceleration of `m θ̈ + m' θ̇² / 2 + V' = τ`.
fn four_bar_accel(t: f64, rate: f64, tau: f64) -> f64 {
    let (p, r) = four_bar_closure(t, [0.5 + t, 1.8]);
    let h = 1e-5;
    let (m, _, x) = four_bar_reduced(t, [p, r]);
    let (mp, vp, _) = four_bar_reduced(t + h, x);
    let (mm, vm, _) = four_bar_reduced(t - h, x);
    (tau - 0.5 * (mp - mm) / (2.0 * h) * rate * rate - (vp - vm) / (2.0 * h)) / m
}

#[test]
fn config_user_crate_builds_from_a_fresh_lock_file_and_matches() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("my-robot");
    write(&dir.join("Cargo.toml"), &manifest("my-robot", true));
    // The README's build.rs, with the user's copy of a model file.
    std::fs::create_dir_all(dir.join("models")).unwrap();
    // And the bicycle: a model with a rolling front wheel (the constrained runtime, its f32
    // twin), compiled in the user's dev profile with full debug information.
    for model in ["unicycle", "whipple"] {
        std::fs::copy(
            root().join(format!("models/{model}.toml")),
            dir.join(format!("models/{model}.toml")),
        )
        .unwrap();
    }
    // And a fixed-base mechanism: the task-space functions (f64, f32, the trait).
    std::fs::copy(
        root().join("cli/tests/data/double_pendulum.toml"),
        dir.join("models/double_pendulum.toml"),
    )
    .unwrap();
    // And a closed loop: the four-bar's constrained runtime (f64, f32).
    std::fs::copy(
        root().join("cli/tests/data/four_bar.toml"),
        dir.join("models/four_bar.toml"),
    )
    .unwrap();
    // And a free joint: q of seven entries for six speeds (f64, f32, the trait's NQ).
    std::fs::copy(
        root().join("cli/tests/data/quadrotor.toml"),
        dir.join("models/quadrotor.toml"),
    )
    .unwrap();
    write(
        &dir.join("build.rs"),
        "fn main() {\n    let models = [\"models/unicycle.toml\", \"models/whipple.toml\", \"models/double_pendulum.toml\", \"models/four_bar.toml\", \"models/quadrotor.toml\"];\n    \
         if let Err(e) = unicycle_codegen::Config::new().include_file(\"models.rs\").compile_all(&models) {\n        \
         println!(\"cargo:warning={e}\");\n        std::process::exit(1);\n    }\n}\n",
    );
    // One include for every model: the include file declares the modules.
    write(
        &dir.join("src/main.rs"),
        &format!(
            "include!(concat!(env!(\"OUT_DIR\"), \"/models.rs\"));\n\n{}\n\
             fn main() {{\n    let m = unicycle::Model::new(unicycle::Params::default()).unwrap();\n    \
             for (q, u, tau) in &STATES {{\n        println!(\"{{:?}}\", m.forward_dynamics(q, u, tau).unwrap());\n    }}\n    \
             let b = whipple::Model::new(whipple::Params::default()).unwrap();\n    \
             let (mut q, mut u) = ({BIKE_Q:?}, {BIKE_U:?});\n    \
             b.consistent(&mut q, &mut u).unwrap();\n    \
             println!(\"{{:?}}\", b.forward_dynamics(&q, &u, &[0.1, -0.2]).unwrap());\n    \
             println!(\"{{:?}}\", b.constraint_forces(&q, &u, &[0.1, -0.2]).unwrap());\n    \
             use unicycle_dynamics::Dynamics;\n    \
             let p = double_pendulum::Model::new(Default::default()).unwrap();\n    \
             let (r, o) = p.frame_placement(&[0.4, -1.1], 1).unwrap();\n    \
             let (_, o32) = double_pendulum::f32::Model::new(Default::default()).unwrap().frame_placement(&[0.4, -1.1], 1).unwrap();\n    \
             let c = Dynamics::center_of_mass(&p, &[0.4, -1.1]).unwrap();\n    \
             let j = Dynamics::frame_jacobian(&p, &[0.4, -1.1], 1).unwrap();\n    \
             let e = p.frame_jacobian(&[0.4, -1.1], 2).unwrap_err();\n    \
             let (r2, o2, j2) = Dynamics::frame_kinematics(&p, &[0.4, -1.1], 1).unwrap();\n    \
             let (c32, _) = double_pendulum::f32::Model::new(Default::default()).unwrap().com_kinematics(&[0.4, -1.1]);\n    \
             println!(\"pendulum {{:?}} {{}} {{}} {{}} {{}} {{}} {{}} {{}} {{}} {{}} {{}} {{}} {{}}\", <double_pendulum::Model as Dynamics<2, 2>>::FRAME_NAMES, r[0][2], o[0], o[2], o32[0], c[2], j[4][0], j[4][1], r2[0][2], o2[2], j2[4][1], c32[2], e);\n    \
             let fb = four_bar::Model::new(Default::default()).unwrap();\n    \
             let (mut q, mut u) = ([0.3, 0.9, 1.9], [2.0, 0.0, 0.0]);\n    \
             fb.consistent(&mut q, &mut u).unwrap();\n    \
             let a = fb.forward_dynamics(&q, &u, &[0.5]).unwrap();\n    \
             let fb32 = four_bar::f32::Model::new(Default::default()).unwrap();\n    \
             let (mut q32, mut u32) = ([0.3f32, 0.9, 1.9], [2.0f32, 0.0, 0.0]);\n    \
             fb32.consistent(&mut q32, &mut u32).unwrap();\n    \
             let a32 = fb32.forward_dynamics(&q32, &u32, &[0.5]).unwrap();\n    \
             println!(\"four_bar {{}} {{}} {{}} {{}} {{}}\", q[1], q[2], u[1], a[0], a32[0]);\n    \
             let qd = quadrotor::Model::new(Default::default()).unwrap();\n    \
             let hover = [1.2 * 9.81 / 4.0; 4];\n    \
             let q = [0.3, -0.2, 1.0, 0.0, 0.0, 0.5f64.sin(), 0.5f64.cos()];\n    \
             let a = qd.forward_dynamics(&q, &[0.0; 6], &hover).unwrap();\n    \
             let q32 = q.map(|x| x as f32);\n    \
             let a32 = quadrotor::f32::Model::new(Default::default()).unwrap().forward_dynamics(&q32, &[0.0; 6], &hover.map(|x| x as f32)).unwrap();\n    \
             let q1 = <quadrotor::Model as Dynamics<6, 4, 7>>::integrate(&qd, &q, &[1.0, 0.0, 0.0, 0.3, 0.0, 1.0], 0.5);\n    \
             let norm = (q1[3] * q1[3] + q1[4] * q1[4] + q1[5] * q1[5] + q1[6] * q1[6]).sqrt();\n    \
             let bad = qd.forward_dynamics(&[0.0; 7], &[0.0; 6], &hover).unwrap_err();\n    \
             println!(\"quadrotor {{}} {{}} {{}} {{}} {{}}\", a.iter().fold(0.0f64, |m, x| m.max(x.abs())), a32.iter().fold(0.0f32, |m, x| m.max(x.abs())), (norm - 1.0).abs(), quadrotor::NQ, bad);\n}}\n",
            states_source()
        ),
    );
    let (mut lines, lock) = build_and_run(&dir, &target_dir());
    // The quadrotor's line: hovering at m g / 4 a rotor it does not accelerate (f64, f32),
    // integrate keeps its quaternion unit, a zero quaternion is refused.
    let at = lines
        .iter()
        .position(|l| l.starts_with("quadrotor "))
        .expect("the quadrotor's line");
    let line = lines.remove(at);
    let v: Vec<&str> = line["quadrotor ".len()..].splitn(5, ' ').collect();
    let num = |k: usize| v[k].parse::<f64>().unwrap();
    assert!(num(0) < 1e-13 && num(1) < 1e-4 && num(2) < 1e-15, "{line}");
    assert_eq!(v[3], "7", "{line}");
    assert!(v[4].contains("norm 0"), "{line}");
    // The four-bar's line: completed on its loop and driven, in f64 and f32, against the
    // exact one-degree-of-freedom Lagrange form (closure by Newton, the reduced mass and
    // potential by central differences along the loop).
    let at = lines
        .iter()
        .position(|l| l.starts_with("four_bar "))
        .expect("the four-bar's line");
    let line = lines.remove(at);
    let v: Vec<f64> = line["four_bar ".len()..]
        .split(' ')
        .map(|x| x.parse().unwrap())
        .collect();
    let (th1, rate, tau) = (0.3f64, 2.0f64, 0.5f64);
    let (phi, rocker) = four_bar_closure(th1, [0.5 + th1, 1.8]);
    assert!(
        (v[0] + th1 - phi).abs() < 1e-9 && (v[1] - rocker).abs() < 1e-9,
        "four-bar closed: {line}"
    );
    let want = four_bar_accel(th1, rate, tau);
    assert!(
        (v[3] - want).abs() < 1e-7 * (1.0 + want.abs()),
        "four-bar f64: {} against {want}",
        v[3]
    );
    assert!(
        (v[4] - want).abs() < 1e-3 * (1.0 + want.abs()),
        "four-bar f32: {} against {want}",
        v[4]
    );
    // The double pendulum's line: link 2's placement against its closed form.
    let at = lines
        .iter()
        .position(|l| l.starts_with("pendulum "))
        .expect("the pendulum's line");
    let pendulum = lines.remove(at);
    let (names, values) = pendulum["pendulum ".len()..]
        .split_once("] ")
        .expect("names, then values");
    assert_eq!(names, "[\"link1\", \"link2\"");
    let v: Vec<&str> = values.split(' ').collect();
    let num = |i: usize| v[i].parse::<f64>().unwrap();
    let (b1, b12) = (0.4f64, 0.4f64 - 1.1);
    let x2 = -0.6 * b1.sin() - 0.25 * b12.sin();
    let z2 = -0.6 * b1.cos() - 0.25 * b12.cos();
    let zc = (1.0 * (-0.3 * b1.cos()) + 0.7 * z2) / 1.7;
    for (i, want, tol) in [
        (0, b12.sin(), 1e-15),
        (1, x2, 1e-15),
        (2, z2, 1e-15),
        (3, x2, 1e-6),
        (4, zc, 1e-15),
        (5, 1.0, 0.0),
        (6, 1.0, 0.0),
        // frame_kinematics (the trait's) and com_kinematics (f32): the same in one pass.
        (7, b12.sin(), 1e-15),
        (8, z2, 1e-15),
        (9, 1.0, 0.0),
        (10, zc, 1e-6),
    ] {
        assert!(
            (num(i) - want).abs() <= tol,
            "pendulum value {i}: {} against {want}",
            v[i]
        );
    }
    assert!(values.contains("frame index 2 is out of range"), "{values}");
    for (name, want) in [
        ("symbolica", "3.0.0"),
        ("numerica", "3.0.0"),
        ("graphica", "3.0.0"),
    ] {
        assert_eq!(
            locked_version(&lock, name).as_deref(),
            Some(want),
            "fresh resolution of {name}"
        );
    }
    let m = unicycle::Model::new(unicycle::Params::default()).unwrap();
    let mut want = unicycle_lines(&m);
    let b = unicycle_dynamics::whipple::Model::new(Default::default()).unwrap();
    let (mut q, mut u) = (BIKE_Q, BIKE_U);
    b.consistent(&mut q, &mut u).unwrap();
    want.push(format!(
        "{:?}",
        b.forward_dynamics(&q, &u, &[0.1, -0.2]).unwrap()
    ));
    want.push(format!(
        "{:?}",
        b.constraint_forces(&q, &u, &[0.1, -0.2]).unwrap()
    ));
    assert_eq!(lines.len(), want.len(), "output: {lines:?}");
    for (i, (got, want)) in lines.iter().zip(&want).enumerate() {
        assert_eq!(
            got, want,
            "line {i}: the user's generated unicycle or bicycle differs"
        );
    }
}

#[test]
fn runtime_only_user_crate_builds_without_the_cas_and_matches() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("my-app");
    write(&dir.join("Cargo.toml"), &manifest("my-app", false));
    write(
        &dir.join("src/main.rs"),
        &format!(
            "use unicycle_dynamics::Dynamics;\n\n{}\nfn main() {{\n    \
             let m = unicycle_dynamics::unicycle::Model::new(Default::default()).unwrap();\n    \
             for (q, u, tau) in &STATES {{\n        println!(\"{{:?}}\", m.forward_dynamics(q, u, tau).unwrap());\n    }}\n{BICYCLE_MAIN}}}\n",
            states_source()
        ),
    );
    let (lines, lock) = build_and_run(&dir, &target_dir());
    assert_eq!(
        locked_version(&lock, "symbolica"),
        None,
        "the runtime pulled in the CAS"
    );
    let m = unicycle::Model::new(unicycle::Params::default()).unwrap();
    let mut want = unicycle_lines(&m);
    want.push(bicycle_line());
    assert_eq!(lines, want);
}
