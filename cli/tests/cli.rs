//! The `unicycle` binary: outputs, bad input, and queuing for Symbolica across processes.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn unicycle(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_unicycle"))
        .args(args)
        .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
        .output()
        .expect("run unicycle")
}

/// `unicycle derive FILE --out OUT`.
fn derive_to(file: &Path, out: &Path) -> Output {
    unicycle(&[
        "derive",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ])
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("unicycle-cli-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// `unicycle ARGS --format json --out OUT`, which must succeed: the JSON it wrote.
fn json_of(args: &[&str], out: &Path) -> serde_json::Value {
    let mut all = args.to_vec();
    all.extend(["--format", "json", "--out", out.to_str().unwrap()]);
    let o = unicycle(&all);
    assert!(
        o.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    serde_json::from_str(&std::fs::read_to_string(out).unwrap()).unwrap()
}

/// A C file compiles under the README's strict flags (when gcc is there).
fn gcc_strict(c: &Path, object: &Path) {
    if let Ok(g) = Command::new("gcc")
        .args([
            "-std=c99",
            "-O2",
            "-Wall",
            "-Wextra",
            "-Werror",
            "-pedantic",
            "-c",
            "-o",
        ])
        .arg(object)
        .arg(c)
        .output()
    {
        assert!(
            g.status.success(),
            "{}: {}",
            c.display(),
            String::from_utf8_lossy(&g.stderr)
        );
    }
}

fn files_in(dir: &Path) -> Vec<String> {
    match std::fs::read_dir(dir) {
        Ok(rd) => rd
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect(),
        Err(_) => Vec::new(),
    }
}

#[test]
fn derive_all_bundled_models() {
    let out = scratch("all");
    let o = unicycle(&["derive", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for m in common::MODELS {
        let text = std::fs::read_to_string(out.join(format!("{m}.lagrange.txt"))).unwrap();
        assert!(text.starts_with(&format!("# method: lagrange\n# {m}: equations of motion")));
        assert!(text.contains("M[psi,psi] = "));
        let ne = std::fs::read_to_string(out.join(format!("{m}.newton_euler.txt"))).unwrap();
        assert!(ne.contains("\nN = "), "{ne}");
    }
    let _ = std::fs::remove_dir_all(&out);
}

/// Each malformed model, with the text that must appear in the error.
fn bad_models() -> Vec<(&'static str, Vec<u8>, &'static str)> {
    let good = std::fs::read_to_string(common::model_path("unicycle")).unwrap();
    let replace = |a: &str, b: &str| {
        assert!(good.contains(a), "fixture: '{a}' not in the model");
        good.replacen(a, b, 1).into_bytes()
    };
    let cut = good.len() / 2 + 7;
    vec![
        (
            "truncated",
            good.as_bytes()[..cut].to_vec(),
            "invalid model",
        ),
        ("empty", Vec::new(), "empty model file"),
        (
            "garbage",
            vec![0x89, b'P', b'N', b'G', 0xff, 0xfe, 0x00, 0x13, 0x37],
            "not a text file",
        ),
        ("nul", b"name = \"x\"\n\0\0\0".to_vec(), "not a text file"),
        (
            "transform",
            replace("RotY(beta) * Trans(0, 0, l)", "RotW(beta) * Trans(0, 0, l)"),
            "unknown transform 'RotW'",
        ),
        (
            "paren",
            replace("R*cos(phi)*psi_dot", "R*cos(phi*psi_dot"),
            "unbalanced parenthesis",
        ),
        (
            "symbol",
            replace("mass = \"m2\"", "mass = \"m3\""),
            "unknown symbol 'm3'",
        ),
        (
            "duplicate",
            replace("\"beta\", \"eta\"]", "\"beta\", \"beta\"]"),
            "duplicate coordinate 'beta'",
        ),
        // (A body without `inertia` is a point mass; one without `mass` is an error.)
        (
            "mass",
            replace("mass = \"m2\"\n", ""),
            "missing field `mass`",
        ),
        (
            "short-inertia",
            replace("[\"Il1\", \"Il2\", \"Il3\"]", "[\"Il1\", \"Il2\"]"),
            "inertia needs 3 components",
        ),
        (
            "negative",
            replace("m = { value = 2.0", "m = { value = -2.0"),
            "mass \"m\" must be positive",
        ),
        (
            "bad-frame-rate",
            replace(
                "frame_angular_velocity = [\"theta_dot\", \"phi_dot*sin(theta)\"",
                "frame_angular_velocity = [\"theta_dot\", \"phi_dot*cos(theta)\"",
            ),
            "frame_angular_velocity[1]",
        ),
        (
            "bad-force",
            replace("beta = \"-tau2\"", "beta = \"tau2\""),
            "generalized force for 'beta'",
        ),
        (
            "joint-unknown-body",
            replace("parent = \"rod\"", "parent = \"frame\""),
            "unknown body 'frame' (or \"ground\")",
        ),
        (
            "joint-loop",
            replace("parent = \"wheel\"", "parent = \"disk\""),
            "joint 'axle' is part of a loop",
        ),
        (
            "body-without-joint",
            replace("child = \"disk\"", "child = \"rod\""),
            "body 'rod' hangs from two joints",
        ),
        (
            "transformation-label",
            replace("[\"4-39\", \"sin(beta)\"]", "[\"4-99\", \"sin(beta)\"]"),
            "unknown Euler equation '4-99'",
        ),
        (
            "spin-axis",
            replace("axis = \"X\", housing", "axis = \"W\", housing"),
            "spin axis 'W': expected X, Y or Z",
        ),
        (
            "shape-kind",
            replace("kind = \"cylinder\"", "kind = \"cone\""),
            "unknown shape kind 'cone' (expected disk, cylinder, box or sphere)",
        ),
        (
            "shape-missing-radius",
            replace("kind = \"disk\", radius = \"R\",", "kind = \"disk\","),
            "a disk shape needs 'radius'",
        ),
        (
            "shape-negative",
            replace("length = \"2*l\"", "length = \"-l\""),
            "shape length \"-l\" must be positive",
        ),
        (
            "shape-coordinate",
            replace("length = \"2*l\"", "length = \"2*theta\""),
            "shape length must depend on parameters only",
        ),
        (
            "sqrt-of-coordinate",
            replace("Trans(0, 0, l)", "Trans(0, 0, sqrt(theta))"),
            "sqrt() takes one expression of parameters only",
        ),
        (
            "sqrt-of-negative",
            replace("Trans(0, 0, l)", "Trans(0, 0, sqrt(-l))"),
            "sqrt() of a quantity that is not positive with the default parameter values",
        ),
        (
            "divide-by-coordinate",
            replace("Trans(0, 0, l)", "Trans(0, 0, l/theta)"),
            "division by 'theta': only numbers and parameters may divide",
        ),
        (
            "divide-by-free-parameter",
            replace("Trans(0, 0, l)", "Trans(0, 0, 1/l)"),
            "division by parameter 'l': declare it `positive = true`",
        ),
        (
            "rotation-by-input",
            replace(
                "WCF * RotY(beta) * Trans(0, 0, l)",
                "WCF * RotY(tau2) * Trans(0, 0, l)",
            ),
            "RotY(tau2): 'tau2' is neither a coordinate nor a parameter",
        ),
        (
            "com-coordinate",
            replace(
                "inertia = [\"Il1\", \"Il2\", \"Il3\"]\n",
                "inertia = [\"Il1\", \"Il2\", \"Il3\"]\ncom = [\"0\", \"theta\", \"0\"]\n",
            ),
            "com (centre of mass) must depend on parameters only",
        ),
        (
            "products-rotor",
            replace(
                "inertia = [\"Iw1\", \"Iw2\", \"Iw3\"]\n",
                "inertia = [\"Iw1\", \"Iw2\", \"Iw3\"]\nproducts = [\"0.001\", \"0\", \"0\"]\n",
            ),
            "a rotor (`spin`) must be symmetric about its axis: no products of inertia",
        ),
        (
            "products-not-definite",
            replace(
                "inertia = [\"Il1\", \"Il2\", \"Il3\"]\n",
                "inertia = [\"Il1\", \"Il2\", \"Il3\"]\nproducts = [\"0.5\", \"0\", \"0\"]\n",
            ),
            "the inertia matrix of body 'rod' is not positive definite",
        ),
        (
            "shape-axis",
            replace(
                "thickness = \"0.02\", axis = \"X\"",
                "thickness = \"0.02\", axis = \"V\"",
            ),
            "shape axis 'V': expected X, Y or Z",
        ),
        (
            "derivation-form",
            replace("derivation = \"expanded\"", "derivation = \"fast\""),
            "derivation = \"fast\": choose \"expanded\" or \"structured\"",
        ),
    ]
}

#[test]
fn bad_input_names_file_line_column_and_leaves_no_output() {
    let dir = scratch("bad");
    for (name, bytes, expected) in bad_models() {
        let file = dir.join(format!("{name}.toml"));
        std::fs::write(&file, &bytes).unwrap();
        let out = dir.join(format!("out-{name}"));
        let o = derive_to(&file, &out);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{name}: accepted");
        assert!(
            !err.contains("panicked") && !err.contains("RUST_BACKTRACE"),
            "{name}: panic: {err}"
        );
        assert!(
            err.contains(expected),
            "{name}: expected '{expected}' in: {err}"
        );
        assert!(
            err.lines().count() <= 3,
            "{name}: error is not short: {err}"
        );
        if !name.starts_with("bad-") {
            let prefix = format!("error: {}:", file.display());
            let rest = err
                .strip_prefix(&prefix)
                .unwrap_or_else(|| panic!("{name}: no file in: {err}"));
            let mut parts = rest.splitn(3, ':');
            let line: usize = parts
                .next()
                .unwrap()
                .parse()
                .unwrap_or_else(|_| panic!("{name}: no line: {err}"));
            let col: usize = parts
                .next()
                .unwrap()
                .parse()
                .unwrap_or_else(|_| panic!("{name}: no column: {err}"));
            assert!(line >= 1 && col >= 1);
        }
        assert!(files_in(&out).is_empty(), "{name}: left files in --out");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn error_positions_point_at_the_mistake() {
    let dir = scratch("pos");
    for (name, bytes, _) in bad_models() {
        let text = String::from_utf8_lossy(&bytes).into_owned();
        let (needle, col_of) = match name {
            "symbol" => ("mass = \"m3\"", "m3"),
            "paren" => ("rate = \"R*cos(phi*psi_dot\"", "(phi"),
            "transform" => ("RotW", "RotW"),
            _ => continue,
        };
        let line_no = text.lines().position(|l| l.contains(needle)).unwrap() + 1;
        let line = text.lines().nth(line_no - 1).unwrap();
        let col = line.find(col_of).unwrap() + 1;
        let file = dir.join(format!("{name}.toml"));
        std::fs::write(&file, &bytes).unwrap();
        let o = derive_to(&file, &dir.join("o"));
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            err.contains(&format!("{}:{line_no}:{col}:", file.display())),
            "{name}: want {line_no}:{col} in {err}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn two_processes_queue_and_agree() {
    let dir = scratch("procs");
    let spawn = |sub: &str| {
        Command::new(env!("CARGO_BIN_EXE_unicycle"))
            .args([
                "derive",
                "models/unicycle.toml",
                "--out",
                dir.join(sub).to_str().unwrap(),
            ])
            .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
            .stdout(std::process::Stdio::null())
            .spawn()
            .expect("spawn")
    };
    let (a, b) = (spawn("a"), spawn("b"));
    let (a, b) = (a.wait_with_output().unwrap(), b.wait_with_output().unwrap());
    assert!(
        a.status.success() && b.status.success(),
        "a process failed (aborted?)"
    );
    let ta = std::fs::read(dir.join("a/unicycle.lagrange.txt")).unwrap();
    let tb = std::fs::read(dir.join("b/unicycle.lagrange.txt")).unwrap();
    assert_eq!(ta, tb);
    let _ = std::fs::remove_dir_all(&dir);
}

/// A fourth assembly written as data only: the wheel with a mast fixed above its axle.
fn mast_model() -> String {
    let wheel = std::fs::read_to_string(common::model_path("wheel")).unwrap();
    // No transformations written: they are found from the partial angular velocities.
    let cut = wheel.find("[transformations]").unwrap();
    let end = cut + wheel[cut..].find("\n\n").unwrap();
    let wheel = format!("{}{}", &wheel[..cut], &wheel[end..]);
    wheel
        .replacen("name = \"wheel\"", "name = \"wheel_with_mast\"", 1)
        .replace(
            "[generalized_forces]",
            "[[joints]]\nname = \"mount\"\nparent = \"wheel\"\nchild = \"mast\"\nat = \"MCF\"\nforces = [\"Sm_X\", \"Sm_Y\", \"Sm_Z\"]\nmoments = [[\"1\", \"0\", \"0\"], [\"0\", \"1\", \"0\"], [\"0\", \"0\", \"1\"]]\nthesis = \"-\"\n\n[generalized_forces]",
        )
        .replace(
            "[[bodies]]",
            "[[frames]]\nname = \"MCF\"\ntransform = \"WCF * Trans(0, 0, h)\"\nthesis = \"-\"\n\n[[bodies]]\nname = \"mast\"\nframe = \"MCF\"\nmass = \"mm\"\ninertia = [\"Im\", \"Im\", \"Im\"]\nangular_velocity = [\"theta_dot\", \"phi_dot*sin(theta)\", \"phi_dot*cos(theta)\"]\nframe_angular_velocity = [\"theta_dot\", \"phi_dot*sin(theta)\", \"phi_dot*cos(theta)\"]\ntorque = [\"0\", \"0\", \"0\"]\nthesis = \"-\"\n\n[[bodies]]",
        )
        .replace(
            "Iw1 = {",
            "h = { value = 0.4, doc = \"mast height\" }\nmm = { value = 0.3, doc = \"mast mass\" }\nIm = { value = 0.001, doc = \"mast inertia\" }\nIw1 = {",
        )
}

#[test]
fn a_new_model_needs_no_rust_code() {
    let text = mast_model();
    let dir = scratch("fourth");
    let file = dir.join("wheel_with_mast.toml");
    std::fs::write(&file, text).unwrap();
    let o = derive_to(&file, &dir);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = std::fs::read_to_string(dir.join("wheel_with_mast.lagrange.txt")).unwrap();
    // The mast adds mm (R + h)^2 to the tilt inertia and mm g (R + h) to the gravity term.
    assert!(out.contains("M[theta,theta] = "), "{out}");
    let theta_row = out.lines().find(|l| l.starts_with("G[theta]")).unwrap();
    assert!(theta_row.contains("g*h*mm*sin(theta)"), "{theta_row}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn emit_prints_a_new_model_in_c_and_matlab() {
    let dir = scratch("emit");
    let file = dir.join("wheel_with_mast.toml");
    std::fs::write(&file, mast_model()).unwrap();
    let out = dir.join("out");
    let o = unicycle(&[
        "derive",
        file.to_str().unwrap(),
        "--emit",
        "c,matlab,rust",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in [
        "c/wheel_with_mast.h",
        "c/wheel_with_mast.c",
        "c/wheel_with_mast_f32.c",
        "matlab/wheel_with_mast/wheel_with_mast_forward_dynamics.m",
        "rust/wheel_with_mast.rs",
    ] {
        assert!(out.join(f).is_file(), "missing {f}");
    }
    // The C compiles as strictly as the bundled models' does.
    for unit in ["wheel_with_mast", "wheel_with_mast_f32"] {
        let c = Command::new("gcc")
            .args([
                "-std=c99",
                "-O2",
                "-Wall",
                "-Wextra",
                "-Werror",
                "-pedantic",
                "-c",
            ])
            .arg(out.join(format!("c/{unit}.c")))
            .arg("-o")
            .arg(dir.join(format!("{unit}.o")))
            .output()
            .expect("gcc runs");
        assert!(c.status.success(), "{}", String::from_utf8_lossy(&c.stderr));
    }
    let header = std::fs::read_to_string(out.join("c/wheel_with_mast.h")).unwrap();
    assert!(
        header.contains("#define WHEEL_WITH_MAST_NPARAMS 9"),
        "{header}"
    );
    // An unknown language is refused before anything is written.
    let bad = dir.join("bad");
    let o = unicycle(&[
        "derive",
        file.to_str().unwrap(),
        "--emit",
        "c,fortran",
        "--out",
        bad.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--emit fortran: unknown language"));
    assert!(!bad.exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn methods_that_disagree_fail_the_run() {
    // The rod's joint placed at its own centre: Newton–Euler would no longer describe the
    // machine of the frames. The loader now refuses the joint where it is written, before the
    // methods part (derive/tests/newton_euler.rs still sees their disagreement named); the
    // run fails and writes nothing.
    let good = std::fs::read_to_string(common::model_path("wheel_frame")).unwrap();
    let bad = good.replacen(
        "child = \"rod\"\nat = \"WCF\"",
        "child = \"rod\"\nat = \"LCF\"",
        1,
    );
    assert_ne!(good, bad);
    let dir = scratch("disagree");
    let file = dir.join("wheel_frame.toml");
    std::fs::write(&file, bad).unwrap();
    let out = dir.join("out");
    let o = derive_to(&file, &out);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("wheel_frame.toml:109:6: joint 'axle': its point (the origin of frame 'LCF') moves relative to its parent 'wheel'"),
        "{err}"
    );
    assert!(files_in(&out).is_empty());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn simulate_writes_the_csv_and_plot() {
    let dir = scratch("simulate");
    let (csv, svg) = (dir.join("run.csv"), dir.join("run.svg"));
    let o = unicycle(&[
        "simulate",
        "unicycle",
        "--init",
        "theta=0.0873",
        "--init",
        "beta=0.0873",
        "--t-end",
        "5",
        "--dt",
        "0.01",
        "--controller",
        "lqr",
        "--out",
        csv.to_str().unwrap(),
        "--plot",
        svg.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next().unwrap(),
        "t,psi,theta,phi,beta,eta,x,y,psi_dot,theta_dot,phi_dot,beta_dot,eta_dot,energy"
    );
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 501);
    assert!(rows.iter().flatten().all(|v| v.is_finite()));
    // One summary line in plain words.
    let summary = err
        .lines()
        .find(|l| l.starts_with("simulated "))
        .unwrap_or_else(|| panic!("{err}"));
    assert!(
        summary.starts_with("simulated 5 s of unicycle: 501 samples, "),
        "{summary}"
    );
    for words in [
        "evaluations of the dynamics",
        "the energy changed by at most",
        "the smallest normal force was",
    ] {
        assert!(summary.contains(words), "{summary}");
    }
    // The controller has brought the tilt down from 5°.
    assert!(rows.last().unwrap()[2].abs() < 0.02, "{:?}", rows.last());
    assert!(std::fs::read_to_string(&svg).unwrap().starts_with("<svg"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn simulate_rejects_bad_requests_by_name() {
    let dir = scratch("simulate-bad");
    let out = dir.join("x.csv");
    let o_ = out.to_str().unwrap();
    let cases: [(&[&str], &str); 5] = [
        (
            &["--set", "Q=1"],
            "'Q' is not a parameter of wheel (parameters: g, R, m, Iw1, Iw2, Iw3)",
        ),
        (&["--set", "R=-1"], "parameter R: must be positive"),
        (&["--set", "R=abc"], "--set R=abc: 'abc' is not a number"),
        (
            &["--init", "omega=1"],
            "'omega' is not a coordinate of wheel",
        ),
        (&["--dt", "0"], "--dt must be a positive number"),
    ];
    for (extra, expect) in cases {
        let mut args = vec!["simulate", "wheel", "--t-end", "1", "--out", o_];
        if !extra.contains(&"--dt") {
            args.extend(["--dt", "0.01"]);
        }
        args.extend(extra);
        let o = unicycle(&args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{extra:?}: {err}");
        assert!(err.contains(expect), "{extra:?}: {err}");
        assert!(!out.exists(), "{extra:?} left a file");
    }
    let o = unicycle(&[
        "simulate", "bicycle", "--t-end", "1", "--dt", "0.1", "--out", o_,
    ]);
    assert!(String::from_utf8_lossy(&o.stderr).contains("unknown model 'bicycle'"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_falling_wheel_stops_with_the_reason_and_keeps_the_samples() {
    let dir = scratch("simulate-fall");
    let out = dir.join("fall.csv");
    let o = unicycle(&[
        "simulate",
        "wheel",
        "--init",
        "theta=0.1",
        "--t-end",
        "5",
        "--dt",
        "0.01",
        "--out",
        out.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("the wheel leaves the ground"), "{err}");
    let rows = std::fs::read_to_string(&out).unwrap().lines().count();
    assert!(rows > 10 && rows < 100, "{rows}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn linearize_prints_a_b_and_eigenvalues() {
    let o = unicycle(&[
        "linearize",
        "wheel",
        "--at",
        "psi_dot=10",
        "--set",
        "Iw3=0.045",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("\nA   ") && text.contains("\nB   ") && text.contains("\neigenvalues of A ")
    );
    // Above the critical spin the tilt-yaw pair is imaginary: ±11.29i for these values.
    assert!(
        text.contains("+1.129135172e+01i  oscillates at 1.7971 Hz"),
        "{text}"
    );
    // One number style, never a negative zero; the pair sorts before the zero eigenvalues.
    assert!(
        text.contains("3.164516e+01") && !text.contains("-0.0"),
        "{text}"
    );
    let osc = text.find("oscillates").unwrap();
    assert!(text.find("neutral").unwrap() > osc, "{text}");

    let o = unicycle(&[
        "linearize",
        "wheel",
        "--at",
        "psi_dot=10",
        "--set",
        "Iw3=0.045",
        "--format",
        "json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("one JSON object");
    assert_eq!(v["state"][1], "theta");
    assert_eq!(v["inputs"][0], "tau2");
    assert_eq!(v["A"].as_array().unwrap().len(), 6);
    assert!((v["A"][4][1].as_f64().unwrap() - 31.64516129032258).abs() < 1e-12);
    assert!((v["eigenvalues"][0][1].as_f64().unwrap() - 11.291351719608864).abs() < 1e-9);
}

#[test]
fn every_subcommand_help_shows_an_example() {
    for sub in ["derive", "simulate", "linearize", "family"] {
        let o = unicycle(&[sub, "--help"]);
        let text = String::from_utf8_lossy(&o.stdout);
        assert!(o.status.success());
        assert!(
            text.contains("Example") && text.contains(&format!("unicycle {sub} ")),
            "{sub}: {text}"
        );
        // Help serves every model: no word of one model's parts.
        for word in ["disk", "τ1", "lateral", "wheel τ2"] {
            assert!(
                !text.contains(word),
                "{sub} --help speaks of '{word}': {text}"
            );
        }
    }
}

fn csv_rows(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let head = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_string)
        .collect();
    let rows = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    (head, rows)
}

#[test]
fn a_model_file_that_is_not_compiled_in_simulates_and_linearizes() {
    // The example crate's model: a wheel with a two-link pendulum, not in the runtime.
    let file = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../examples/wheel-pendulum/models/wheel_pendulum.toml"
    );
    let dir = scratch("interpreted");
    let csv = dir.join("run.csv");
    let o = unicycle(&[
        "simulate",
        file,
        "--init",
        "theta=0.05",
        "--init",
        "b1=0.1",
        "--init",
        "b2=-0.05",
        "--init",
        "psi_dot=6",
        "--init",
        "phi_dot=0.3",
        "--init",
        "b2_dot=0.2",
        "--t-end",
        "3",
        "--dt",
        "0.001",
        "--out",
        csv.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("derived in-process"), "{err}");
    let (head, rows) = csv_rows(&csv);
    assert_eq!(rows.len(), 3001);
    assert!(head.contains(&"b2_dot".to_string()));
    // Torque free: the energy is conserved (RK4, 1 ms, 3 s).
    let e = head.iter().position(|h| h == "energy").unwrap();
    let e0 = rows[0][e];
    let drift = rows
        .iter()
        .map(|r| ((r[e] - e0) / e0).abs())
        .fold(0.0, f64::max);
    assert!(drift <= 1e-9, "relative energy drift {drift:e}");

    let json = dir.join("lin.json");
    let o = unicycle(&[
        "linearize",
        file,
        "--at",
        "psi_dot=6",
        "--format",
        "json",
        "--out",
        json.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(v["model"], "wheel_pendulum");
    assert_eq!(v["state"].as_array().unwrap().len(), 10);
    // The hanging pendulum swings: a pair of imaginary eigenvalues near sqrt(g / length).
    let ev = v["eigenvalues"].as_array().unwrap();
    assert!(ev.iter().any(|p| p[1].as_f64().unwrap() > 5.0), "{ev:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn an_interpreted_model_file_moves_like_the_compiled_model() {
    // The bundled unicycle, copied elsewhere with a comment added (another text, the same
    // machine): the CLI derives and interprets it. An exact copy runs the compiled model.
    let dir = scratch("same");
    let copy = dir.join("unicycle.toml");
    let text = std::fs::read_to_string(common::model_path("unicycle")).unwrap();
    std::fs::write(&copy, format!("# my copy\n{text}")).unwrap();
    let exact = dir.join("exact.toml");
    std::fs::write(&exact, &text).unwrap();
    let run = |model: &str, out: &Path| {
        let o = unicycle(&[
            "simulate",
            model,
            "--init",
            "theta=0.0873",
            "--init",
            "beta=0.0873",
            "--t-end",
            "2",
            "--dt",
            "0.005",
            "--controller",
            "lqr",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8_lossy(&o.stderr).into_owned()
    };
    let (a, b) = (dir.join("compiled.csv"), dir.join("interpreted.csv"));
    assert!(!run("unicycle", &a).contains("derived in-process"));
    assert!(run(copy.to_str().unwrap(), &b).contains("derived in-process"));
    assert!(!run(exact.to_str().unwrap(), &dir.join("exact.csv")).contains("derived in-process"));
    let ((_, ra), (_, rb)) = (csv_rows(&a), csv_rows(&b));
    assert_eq!(ra.len(), rb.len());
    let worst = ra
        .iter()
        .flatten()
        .zip(rb.iter().flatten())
        .map(|(x, y)| (x - y).abs() / (1.0 + x.abs()))
        .fold(0.0, f64::max);
    assert!(worst < 1e-9, "compiled and interpreted differ by {worst:e}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_large_model_is_derived_in_structured_form_and_says_how_it_was_checked() {
    let dir = scratch("structured");
    let file = dir.join("chain.toml");
    let o = unicycle(&["family", "--links", "4", "--out", file.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = dir.join("out");
    let o = unicycle(&[
        "derive",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--emit",
        "rust,c",
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(
        err.contains("wheel_chain_4: Newton-Euler = Lagrange: exact randomized identity test"),
        "{err}"
    );
    assert!(
        err.contains("chance that unequal equations pass <= "),
        "{err}"
    );
    let ne = std::fs::read_to_string(out.join("wheel_chain_4.newton_euler.txt")).unwrap();
    assert!(ne.starts_with("# method: newton_euler, structured"), "{ne}");
    assert!(
        ne.contains("\nM[beta4,beta4] = ") && ne.contains("\nS4_Z = "),
        "{ne}"
    );
    assert!(out.join("rust/wheel_chain_4.rs").is_file());
    assert!(out.join("c/wheel_chain_4.c").is_file());
    // The equations document of a structured model: every entry of M (upper triangle), C,
    // G, Q and the reactions over shared subexpressions, with the identity test's verdict.
    let o = unicycle(&[
        "derive",
        file.to_str().unwrap(),
        "--docs",
        dir.join("docs").to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let doc = std::fs::read_to_string(dir.join("docs/wheel_chain_4.md")).unwrap();
    let n = 7; // psi, theta, phi and four links
    assert_eq!(doc.matches("$$M_{").count(), n * (n + 1) / 2, "{doc}");
    for part in ["$$C_{", "$$G_{", "$$Q_{"] {
        assert_eq!(doc.matches(part).count(), n, "{part}");
    }
    assert!(doc.contains("$$t_{1} = ") && doc.contains("chance that unequal equations pass"));
    let o = unicycle(&["family", "--links", "0", "--out", file.to_str().unwrap()]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("from 1 to 61 links"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_bicycle_linearizes_on_its_constraint_manifold_and_simulates_from_a_consistent_state() {
    let dir = scratch("whipple");
    let json = dir.join("lin.json");
    // 5 m/s: rear_wheel_dot = v / rR.
    let o = unicycle(&[
        "linearize",
        "whipple",
        "--at",
        "rear_wheel_dot=16.666666666666668",
        "--format",
        "json",
        "--out",
        json.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let states: Vec<&str> = v["state"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s.as_str().unwrap())
        .collect();
    assert!(
        states.contains(&"lean") && states.contains(&"steer_dot"),
        "{states:?}"
    );
    assert!(
        !states.contains(&"pitch") && !states.contains(&"yaw_dot"),
        "{states:?}"
    );
    assert_eq!(
        v["inputs"],
        serde_json::json!(["lean_torque", "steer_torque"])
    );
    // Table 2 of Meijaard et al. (2007) at 5 m/s.
    let ev: Vec<(f64, f64)> = v["eigenvalues"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| (p[0].as_f64().unwrap(), p[1].as_f64().unwrap()))
        .collect();
    for (re, im) in [
        (-14.07838969279822, 0.0),
        (-0.77534188219585, 4.46486771378823),
        (-0.32286642900409, 0.0),
    ] {
        assert!(
            ev.iter()
                .any(|e| (e.0 - re).abs() < 1e-9 && (e.1 - im).abs() < 1e-9),
            "{re} {im}i not in {ev:?}"
        );
    }
    let csv = dir.join("run.csv");
    let o = unicycle(&[
        "simulate",
        "whipple",
        "--init",
        "lean=0.05",
        "--init",
        "rear_wheel_dot=16.666666666666668",
        "--t-end",
        "1",
        "--dt",
        "0.001",
        "--out",
        csv.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(
        err.contains("consistent state from the constraints"),
        "{err}"
    );
    assert!(err.contains("front_wheel_dot = 14.285714"), "{err}");
    assert!(err.contains("holonomic drift along the motion"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A copy of the bicycle's model file (not compiled in) linearizes on its constraint manifold
/// exactly as the compiled bicycle does (it used to print the unconstrained eigenvalues,
/// +1.95 and +0.61 ± 0.41i at 5 m/s, without a warning), and simulates along the same
/// trajectory (it used to panic).
#[test]
fn copied_bicycle_file_linearizes_like_the_compiled_one() {
    let dir = scratch("bicycle-copy");
    let file = dir.join("my_bicycle.toml");
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../models/whipple.toml"
    ))
    .unwrap();
    std::fs::write(
        &file,
        text.replace("name = \"whipple\"", "name = \"my_bicycle\""),
    )
    .unwrap();
    let eig = |model: &str, out: &Path| -> Vec<(f64, f64)> {
        let o = unicycle(&[
            "linearize",
            model,
            "--at",
            "rear_wheel_dot=16.6667",
            "--format",
            "json",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out).unwrap()).unwrap();
        v["eigenvalues"]
            .as_array()
            .unwrap()
            .iter()
            .map(|p| (p[0].as_f64().unwrap(), p[1].as_f64().unwrap()))
            .collect()
    };
    let compiled = eig("whipple", &dir.join("a.json"));
    let copied = eig(file.to_str().unwrap(), &dir.join("b.json"));
    assert_eq!(compiled.len(), copied.len());
    for (a, b) in compiled.iter().zip(&copied) {
        assert!(
            (a.0 - b.0).abs() < 1e-12 && (a.1 - b.1).abs() < 1e-12,
            "{a:?} vs {b:?}"
        );
    }
    // Stable at 5 m/s: the weave pair is -0.78 ± 4.46i.
    assert!(copied.iter().all(|(re, _)| *re < 1e-9), "{copied:?}");
    assert!(copied
        .iter()
        .any(|(re, im)| (re + 0.775).abs() < 0.01 && (im.abs() - 4.46).abs() < 0.01));
    // And it simulates as the compiled bicycle does (it used to panic, then was refused): the
    // interpreted path runs the compiled runtime's constrained solve over the plan's tapes, so
    // the trajectories agree to roundoff.
    let sim = |model: &str, out: &Path| {
        let o = unicycle(&[
            "simulate",
            model,
            "--init",
            "lean=0.05",
            "--init",
            "rear_wheel_dot=16.6667",
            "--t-end",
            "1",
            "--dt",
            "0.001",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        csv_rows(out)
    };
    let (ha, ra) = sim("whipple", &dir.join("a.csv"));
    let (hb, rb) = sim(file.to_str().unwrap(), &dir.join("b.csv"));
    assert_eq!(ha, hb);
    assert_eq!(ra.len(), rb.len());
    let worst = ra
        .iter()
        .flatten()
        .zip(rb.iter().flatten())
        .map(|(x, y)| (x - y).abs() / (1.0 + x.abs()))
        .fold(0.0, f64::max);
    eprintln!("copied bicycle: trajectory differs from the compiled one by {worst:.1e}");
    assert!(worst < 1e-13, "{worst}");
}

/// `unicycle derive NAME` takes a bundled model's name, as `simulate` and `linearize` do; an
/// unknown name lists the bundled ones.
#[test]
fn derive_takes_a_bundled_name() {
    let dir = scratch("by-name");
    let o = unicycle(&["derive", "wheel", "--out", dir.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(dir.join("wheel.lagrange.txt").is_file());
    let o = unicycle(&["derive", "nosuch", "--out", dir.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("bundled: wheel, wheel_frame"));
}

/// A bicycle whose front wheel cannot reach the ground: the error names the wheel where it is
/// written, what the last attempt said and what to check (it used to say only "too few
/// consistent states found").
#[test]
fn a_wheel_that_cannot_touch_the_ground_is_named() {
    let dir = scratch("mutated-bicycle");
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../models/whipple.toml"
    ))
    .unwrap()
    .replace("radius = \"rF\"\n", "radius = \"rF + 3\"\n");
    let file = dir.join("bike.toml");
    std::fs::write(&file, text).unwrap();
    let o = unicycle(&[
        "derive",
        file.to_str().unwrap(),
        "--out",
        dir.join("o").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("bike.toml:") && e.contains("wheel(s) 'front_wheel'"),
        "{e}"
    );
    assert!(e.contains("check the wheels' radius"), "{e}");
    assert!(!dir.join("o").exists());
}

/// A cart on a rail whose vertical reaction changes sign (the pendulum whirls over it): the
/// lift-off rule is for rolling contacts, so it simulates (it used to stop at t = 0 with "the
/// wheel leaves the ground"). Checked against physics: the horizontal momentum
/// `(mc + mp) s' + mp l cos(th) th'` and the energy are conserved.
#[test]
fn a_rail_is_not_a_rolling_contact() {
    let dir = scratch("rail");
    let out = dir.join("c.csv");
    let o = unicycle(&[
        "simulate",
        "cli/tests/data/cart_pendulum.toml",
        "--init",
        "th=0.1",
        "--init",
        "th_dot=12",
        "--init",
        "s_dot=0.3",
        "--t-end",
        "2",
        "--dt",
        "0.001",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (header, rows) = csv_rows(&out);
    let col = |n: &str| header.iter().position(|h| h == n).unwrap();
    let (s_dot, th, th_dot, e) = (col("s_dot"), col("th"), col("th_dot"), col("energy"));
    let (mc, mp, l) = (0.2, 1.0, 0.5);
    let p = |r: &Vec<f64>| (mc + mp) * r[s_dot] + mp * l * r[th].cos() * r[th_dot];
    let (p0, e0) = (p(&rows[0]), rows[0][e]);
    let dp = rows.iter().map(|r| (p(r) - p0).abs()).fold(0.0, f64::max);
    let de = rows.iter().map(|r| (r[e] - e0).abs()).fold(0.0, f64::max);
    eprintln!("rail: momentum drift {dp:.1e} kg m/s (p0 = {p0:.4}), energy drift {de:.1e} J (E0 = {e0:.3})");
    assert!(rows.len() == 2001, "{}", rows.len());
    // RK4 at 1 ms: integration error only (wrong dynamics would break these at O(1)).
    assert!(dp < 1e-6 * (1.0 + p0.abs()), "{dp}");
    assert!(de < 1e-6 * e0.abs(), "{de}");
}

/// `RotX(-theta)` of a coordinate (it was refused): the wheel tilted the other way, started at
/// `theta = -0.1`, moves exactly as the bundled wheel started at `+0.1`, with `theta` mirrored.
#[test]
fn a_rotation_by_minus_a_coordinate_is_the_mirror_image() {
    let dir = scratch("minus-coordinate");
    let text = std::fs::read_to_string(common::model_path("wheel")).unwrap();
    let mut t = text
        .replacen("name = \"wheel\"", "name = \"wheel_neg\"", 1)
        .replace("RotX(theta)", "RotX(-theta)")
        .replace(", housing = [[\"0\", \"cos(theta)\", \"-sin(theta)\"]]", "");
    // The thesis' declared rates and forces are written for +theta: leave them to be derived.
    t = t
        .lines()
        .filter(|l| !l.starts_with("angular_velocity") && !l.starts_with("frame_angular_velocity"))
        .collect::<Vec<_>>()
        .join("\n");
    t.truncate(t.find("[generalized_forces]").unwrap());
    let file = dir.join("wheel_neg.toml");
    std::fs::write(&file, t).unwrap();
    let run = |model: &str, theta: &str, out: &Path| {
        let o = unicycle(&[
            "simulate",
            model,
            "--init",
            theta,
            "--init",
            "psi_dot=8",
            "--init",
            "phi_dot=0.3",
            "--t-end",
            "2",
            "--dt",
            "0.001",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        csv_rows(out)
    };
    let (h, neg) = run(file.to_str().unwrap(), "theta=-0.1", &dir.join("neg.csv"));
    let (_, pos) = run("wheel", "theta=0.1", &dir.join("pos.csv"));
    let mirrored: Vec<usize> = ["theta", "theta_dot"]
        .iter()
        .map(|n| h.iter().position(|c| c == n).unwrap())
        .collect();
    let mut worst = 0.0f64;
    for (a, b) in neg.iter().zip(&pos) {
        for (k, (x, y)) in a.iter().zip(b).enumerate() {
            let x = if mirrored.contains(&k) { -x } else { *x };
            worst = worst.max((x - y).abs());
        }
    }
    assert_eq!(neg.len(), pos.len());
    assert!(worst < 1e-12, "{worst}");
}

/// A coordinate outside sin and cos (a bead sliding on a swinging rod: `r` enters M as
/// `m r² + I`) derives, prints in every language and linearizes (code generation used to fail
/// with "cannot generate code for variable Coord(..)"). `A` and `B` against the closed form
/// `r'' = r th'² + g cos th`, `th'' = (tau − 2 m r r' th' − m g r sin th) / (m r² + I)`,
/// differentiated by central differences here.
#[test]
fn a_coordinate_outside_sin_and_cos_is_code() {
    let dir = scratch("slider");
    let file = "cli/tests/data/slider_pendulum.toml";
    let o = unicycle(&[
        "derive",
        file,
        "--emit",
        "rust,c,matlab",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let rs = std::fs::read_to_string(dir.join("rust/slider_pendulum.rs")).unwrap();
    assert!(rs.contains("let [q0, q1] = *q;"), "r is read as a value");
    gcc_strict(&dir.join("c/slider_pendulum.c"), &dir.join("s.o"));
    let (g, m, i) = (9.81, 0.5, 0.01);
    let f = |x: [f64; 4], tau: f64| {
        let [r, th, rd, thd] = x;
        [
            rd,
            thd,
            r * thd * thd + g * th.cos(),
            (tau - 2.0 * m * r * rd * thd - m * g * r * th.sin()) / (m * r * r + i),
        ]
    };
    let x0 = [0.8, 0.3, 0.2, 1.1];
    let out = dir.join("lin.json");
    let v = json_of(
        &[
            "linearize",
            file,
            "--at",
            "r=0.8",
            "--at",
            "th=0.3",
            "--at",
            "r_dot=0.2",
            "--at",
            "th_dot=1.1",
        ],
        &out,
    );
    let h = 1e-6;
    let mut worst = 0.0f64;
    for col in 0..4 {
        let (mut xp, mut xm) = (x0, x0);
        xp[col] += h;
        xm[col] -= h;
        let (fp, fm) = (f(xp, 0.0), f(xm, 0.0));
        for row in 0..4 {
            let want = (fp[row] - fm[row]) / (2.0 * h);
            let got = v["A"][row][col].as_f64().unwrap();
            worst = worst.max((got - want).abs() / (1.0 + want.abs()));
        }
    }
    let b = (f(x0, h)[3] - f(x0, -h)[3]) / (2.0 * h);
    let got_b = v["B"][3][0].as_f64().unwrap();
    eprintln!("slider: A worst {worst:.1e}, B {got_b} vs {b}");
    assert!(worst < 1e-7, "{worst}");
    assert!((got_b - b).abs() < 1e-7 * b.abs());
}

/// An applied force (`force = ["F", "0", "0"]` on the cart of `cart_pendulum.toml`): its
/// generalized force by virtual power. `A` and `B` against the closed form of the cart-pole,
/// `[[mc + mp, mp l cos th], [mp l cos th, mp l² + Ip]] (s'', th'') =
/// (F + mp l sin th th'², tau + mp g l sin th)`, differentiated by central differences.
#[test]
fn a_pushed_cart_moves_by_the_closed_form() {
    let dir = scratch("pushed-cart");
    let (g, mc, mp, ip, l) = (9.81, 0.2, 1.0, 0.002, 0.5);
    let f = |x: [f64; 4], u: [f64; 2]| {
        let [_, th, _, thd] = x;
        let (a, b, d) = (mc + mp, mp * l * th.cos(), mp * l * l + ip);
        let (r1, r2) = (
            u[0] + mp * l * th.sin() * thd * thd,
            u[1] + mp * g * l * th.sin(),
        );
        let det = a * d - b * b;
        [x[2], x[3], (d * r1 - b * r2) / det, (a * r2 - b * r1) / det]
    };
    let x0 = [0.1, 0.4, 0.2, 1.3];
    let out = dir.join("lin.json");
    let v = json_of(
        &[
            "linearize",
            "cli/tests/data/cart_pendulum.toml",
            "--at",
            "s=0.1",
            "--at",
            "th=0.4",
            "--at",
            "s_dot=0.2",
            "--at",
            "th_dot=1.3",
        ],
        &out,
    );
    assert_eq!(v["inputs"][0], "F");
    let h = 1e-6;
    let mut worst = 0.0f64;
    for col in 0..6 {
        let (mut xp, mut xm, mut up, mut um) = (x0, x0, [0.0; 2], [0.0; 2]);
        if col < 4 {
            xp[col] += h;
            xm[col] -= h;
        } else {
            up[col - 4] += h;
            um[col - 4] -= h;
        }
        let (fp, fm) = (f(xp, up), f(xm, um));
        for row in 0..4 {
            let want = (fp[row] - fm[row]) / (2.0 * h);
            let got = if col < 4 {
                &v["A"][row][col]
            } else {
                &v["B"][row][col - 4]
            };
            worst = worst.max((got.as_f64().unwrap() - want).abs() / (1.0 + want.abs()));
        }
    }
    eprintln!("pushed cart: A, B worst {worst:.1e} against the closed form");
    assert!(worst < 1e-7, "{worst}");
}

/// A force on the thesis wheel (a push `Fx` along its forward axis at the hub and a lateral
/// damping force `-c theta_dot`), in the expanded form: Newton–Euler (the force in Newton's
/// equation, its moment through the contact) and Lagrange (its virtual power along partial
/// velocities) agree exactly, and the push gives `Q[psi] = R Fx`, as a push at the hub of a
/// rolling wheel must; the damping, depending on the speed, lands in C; the structured form
/// agrees by the identity test.
#[test]
fn forces_on_the_thesis_wheel_agree_by_both_methods() {
    let dir = scratch("wheel-force");
    let text = std::fs::read_to_string(common::model_path("wheel")).unwrap();
    let mut t = text
        .replacen("name = \"wheel\"", "name = \"wheel_pushed\"", 1)
        .replace("inputs = [\"tau2\"]", "inputs = [\"tau2\", \"Fx\"]")
        .replace(
            "Iw3 = { value = 0.03,",
            "c = { value = 0.3, doc = \"damping [N s]\" }\nIw3 = { value = 0.03,",
        )
        .replace(
            "torque = [\"0\", \"tau2\", \"0\"]",
            "torque = [\"0\", \"tau2\", \"0\"]\nforce = [\"Fx\", \"-c*theta_dot\", \"0\"]",
        );
    // The thesis' written generalized forces do not know the push: let them be derived.
    let (i, j) = (
        t.find("[generalized_forces]").unwrap(),
        t.find("[transformations]").unwrap(),
    );
    t.replace_range(i..j, "");
    let file = dir.join("wheel_pushed.toml");
    std::fs::write(&file, &t).unwrap();
    for form in ["expanded", "structured"] {
        let out = dir.join(form);
        let o = unicycle(&[
            "derive",
            file.to_str().unwrap(),
            "--form",
            form,
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(
            o.status.success(),
            "{form}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        if form == "expanded" {
            let eq = std::fs::read_to_string(out.join("wheel_pushed.lagrange.txt")).unwrap();
            assert!(eq.contains("Q[psi] = R*Fx + tau2\n"), "{eq}");
            assert!(eq.contains("R*c*theta_dot"), "damping in C: {eq}");
        }
    }
    // Written generalized forces that forget the push are caught where they are written.
    let bad = t.replace("[transformations]", "[generalized_forces]\npsi = \"tau2\"\ntheta = \"0\"\nphi = \"tau2*sin(theta)\"\n\n[transformations]");
    std::fs::write(&file, bad).unwrap();
    let o = unicycle(&[
        "derive",
        file.to_str().unwrap(),
        "--out",
        dir.join("bad").to_str().unwrap(),
    ]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && e.contains("applied torques and forces give"),
        "{e}"
    );
}

/// A fixed-base robot is a first-class model (no contact coordinates, no dummies): the double
/// pendulum derives exactly by both methods, prints C that compiles under the strict flags
/// (no zero-size array) in double and float, simulates with CSV columns of its own
/// coordinates only, conserving energy, and linearizes to the closed form of its small
/// oscillations, `det(K − ω² M0) = 0` with `M0 = [[I1 + m1 a1² + m2 l1², m2 l1 a2],
/// [m2 l1 a2, I2 + m2 a2²]]`, `K = g diag(m1 a1 + m2 l1, m2 a2)`.
#[test]
fn a_fixed_base_pendulum_is_a_model_of_its_own() {
    let dir = scratch("fixed-base");
    let file = "cli/tests/data/double_pendulum.toml";
    let o = unicycle(&[
        "derive",
        file,
        "--emit",
        "rust,c,matlab",
        "--out",
        dir.to_str().unwrap(),
    ]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        o.status.success() && e.contains("exact symbolic difference zero"),
        "{e}"
    );
    for c in ["double_pendulum.c", "double_pendulum_f32.c"] {
        gcc_strict(&dir.join("c").join(c), &dir.join("x.o"));
    }
    let h = std::fs::read_to_string(dir.join("c/double_pendulum.h")).unwrap();
    assert!(h.contains("DOUBLE_PENDULUM_NCONTACT 0") && !h.contains("contact_velocity"));
    let csv = dir.join("s.csv");
    let o = unicycle(&[
        "simulate",
        file,
        "--init",
        "b1=1.0",
        "--init",
        "b2=-0.5",
        "--t-end",
        "3",
        "--dt",
        "0.001",
        "--out",
        csv.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (header, rows) = csv_rows(&csv);
    assert_eq!(header, ["t", "b1", "b2", "b1_dot", "b2_dot", "energy"]);
    // The animation and plot of a fixed base (the contact point stays at the origin).
    let page = dir.join("a.html");
    let o = unicycle(&[
        "simulate",
        file,
        "--init",
        "b1=1.0",
        "--t-end",
        "0.2",
        "--dt",
        "0.01",
        "--out",
        dir.join("a.csv").to_str().unwrap(),
        "--plot",
        dir.join("a.svg").to_str().unwrap(),
        "--animate",
        page.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(std::fs::read_to_string(&page)
        .unwrap()
        .contains("\"model\":\"double_pendulum\""));
    let e0 = rows[0][5];
    let drift = rows.iter().map(|r| (r[5] - e0).abs()).fold(0.0, f64::max);
    assert!(drift < 1e-8 * e0.abs(), "{drift}");
    let out = dir.join("lin.json");
    let v = json_of(&["linearize", file], &out);
    let mut w: Vec<f64> = v["eigenvalues"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p[1].as_f64().unwrap())
        .filter(|im| *im > 0.0)
        .collect();
    w.sort_by(f64::total_cmp);
    let (g, m1, m2, l1, a1, a2, i1, i2): (f64, f64, f64, f64, f64, f64, f64, f64) =
        (9.81, 1.0, 0.7, 0.6, 0.3, 0.25, 0.03, 0.02);
    let (m11, m12, m22) = (
        i1 + m1 * a1 * a1 + m2 * l1 * l1,
        m2 * l1 * a2,
        i2 + m2 * a2 * a2,
    );
    let (k1, k2) = (g * (m1 * a1 + m2 * l1), g * m2 * a2);
    // det(K − λ M0) = 0 for λ = ω²: (m11 m22 − m12²) λ² − (k1 m22 + k2 m11) λ + k1 k2 = 0.
    let (qa, qb, qc) = (m11 * m22 - m12 * m12, -(k1 * m22 + k2 * m11), k1 * k2);
    let d = (qb * qb - 4.0 * qa * qc).sqrt();
    let want = [
        ((-qb - d) / (2.0 * qa)).sqrt(),
        ((-qb + d) / (2.0 * qa)).sqrt(),
    ];
    eprintln!("fixed base: frequencies {w:?} rad/s, closed form {want:?}");
    assert_eq!(w.len(), 2);
    for (a, b) in w.iter().zip(want) {
        assert!((a - b).abs() < 1e-9 * b, "{a} vs {b}");
    }
}

/// The least a model file says (no title, parameters, inputs or inertia: a point mass on a
/// massless rod, numbers inline) derives, prints strict C (one unused parameter slot: ISO C
/// has no empty arrays), simulates conserving energy, and linearizes to the small
/// oscillations of a simple pendulum, `ω = √(g / l)`.
#[test]
fn the_least_a_model_file_says_derives_everywhere() {
    let dir = scratch("bare");
    let file = "cli/tests/data/bare_pendulum.toml";
    let o = unicycle(&[
        "derive",
        file,
        "--emit",
        "rust,c,matlab",
        "--out",
        dir.to_str().unwrap(),
    ]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{e}");
    for c in ["bare_pendulum.c", "bare_pendulum_f32.c"] {
        gcc_strict(&dir.join("c").join(c), &dir.join("x.o"));
    }
    assert!(dir.join("rust/bare_pendulum.rs").is_file());
    let v = json_of(&["linearize", file, "--at", "q=0"], &dir.join("lin.json"));
    let w: Vec<f64> = v["eigenvalues"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p[1].as_f64().unwrap())
        .filter(|im| *im > 0.0)
        .collect();
    let want = (9.81f64 / 0.5).sqrt();
    assert!(
        w.len() == 1 && (w[0] - want).abs() < 1e-9 * want,
        "{w:?} vs {want}"
    );
    let csv = dir.join("s.csv");
    let o = unicycle(&[
        "simulate",
        file,
        "--init",
        "q=2.5",
        "--t-end",
        "2",
        "--dt",
        "0.001",
        "--out",
        csv.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (header, rows) = csv_rows(&csv);
    assert_eq!(header, ["t", "q", "q_dot", "energy"]);
    let e0 = rows[0][3];
    let drift = rows.iter().map(|r| (r[3] - e0).abs()).fold(0.0, f64::max);
    assert!(drift < 1e-8 * e0.abs(), "{drift}");
}

/// Springs and dampers are expressions of the state in torques (or forces): a torsional
/// spring-damper at the elbow, `-k b2 - c b2_dot` on link 2 and its reaction on link 1. The
/// spring lands in G, the damper in C, both methods agree exactly; undamped, the frequencies
/// are the closed form's with the spring `k [[1, -1], [-1, 1]]` added to K (absolute angles);
/// damped, every mode decays.
#[test]
fn a_spring_damper_is_an_expression() {
    let dir = scratch("spring");
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/double_pendulum.toml"
    ))
    .unwrap();
    let sprung = |c: f64| {
        text.replacen("name = \"double_pendulum\"", "name = \"sprung\"", 1)
            .replace(
                "I2 = { value = 0.02,",
                &format!("k = {{ value = 3.0, doc = \"elbow spring\" }}\nc = {{ value = {c:?}, doc = \"elbow damper\" }}\nI2 = {{ value = 0.02,"),
            )
            .replace("torque = [\"0\", \"tau1 - tau2\", \"0\"]", "torque = [\"0\", \"tau1 - tau2 + k*b2 + c*b2_dot\", \"0\"]")
            .replace("torque = [\"0\", \"tau2\", \"0\"]", "torque = [\"0\", \"tau2 - k*b2 - c*b2_dot\", \"0\"]")
    };
    let eig = |c: f64| -> Vec<(f64, f64)> {
        let file = dir.join(format!("sprung_{c}.toml"));
        std::fs::write(&file, sprung(c)).unwrap();
        let out = dir.join(format!("lin_{c}.json"));
        let o = unicycle(&[
            "linearize",
            file.to_str().unwrap(),
            "--format",
            "json",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
        v["eigenvalues"]
            .as_array()
            .unwrap()
            .iter()
            .map(|p| (p[0].as_f64().unwrap(), p[1].as_f64().unwrap()))
            .collect()
    };
    let (g, m1, m2, l1, a1, a2, i1, i2, k): (f64, f64, f64, f64, f64, f64, f64, f64, f64) =
        (9.81, 1.0, 0.7, 0.6, 0.3, 0.25, 0.03, 0.02, 3.0);
    let (m11, m12, m22) = (
        i1 + m1 * a1 * a1 + m2 * l1 * l1,
        m2 * l1 * a2,
        i2 + m2 * a2 * a2,
    );
    let (k11, k12, k22) = (g * (m1 * a1 + m2 * l1) + k, -k, g * m2 * a2 + k);
    let (qa, qb, qc) = (
        m11 * m22 - m12 * m12,
        -(k11 * m22 + k22 * m11 - 2.0 * k12 * m12),
        k11 * k22 - k12 * k12,
    );
    let d = (qb * qb - 4.0 * qa * qc).sqrt();
    let want = [
        ((-qb - d) / (2.0 * qa)).sqrt(),
        ((-qb + d) / (2.0 * qa)).sqrt(),
    ];
    let mut w: Vec<f64> = eig(0.0)
        .iter()
        .map(|p| p.1)
        .filter(|im| *im > 0.0)
        .collect();
    w.sort_by(f64::total_cmp);
    eprintln!("spring: frequencies {w:?}, closed form {want:?}");
    assert_eq!(w.len(), 2);
    for (a, b) in w.iter().zip(want) {
        assert!((a - b).abs() < 1e-9 * b, "{a} vs {b}");
    }
    let damped = eig(0.05);
    assert!(damped.iter().all(|(re, _)| *re < -1e-6), "{damped:?}");
    // The derivation states the spring in G and the damper in C.
    let out = dir.join("eq");
    let file = dir.join("sprung_0.05.toml");
    let o = unicycle(&[
        "derive",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success());
    let eq = std::fs::read_to_string(out.join("sprung.lagrange.txt")).unwrap();
    assert!(
        eq.contains("+ k*b2\n") && eq.contains("+ c*b2_dot\n"),
        "{eq}"
    );
}

/// A joint whose point is not on the hinge (the rod's hinge placed at the rod's centre of
/// mass instead of the axle) is refused where it is written, naming the joint and the body it
/// moves against (it used to surface as the methods disagreeing about some M entry).
#[test]
fn a_joint_off_its_hinge_is_named() {
    let dir = scratch("joint-off-hinge");
    let text = std::fs::read_to_string(common::model_path("wheel_frame"))
        .unwrap()
        .replace("at = \"WCF\"\n", "at = \"LCF\"\n");
    let file = dir.join("wf.toml");
    std::fs::write(&file, text).unwrap();
    let o = unicycle(&[
        "derive",
        file.to_str().unwrap(),
        "--out",
        dir.join("o").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("wf.toml:")
            && e.contains("joint 'axle'")
            && e.contains("moves relative to its parent 'wheel'"),
        "{e}"
    );
}

/// A lone rolling disc by `[[wheels]]` needs no invented joint (it used to be refused: "hangs
/// from no [[joints]] entry"). Its upright rolling loses stability below Routh's critical
/// spin `Ω_c² = m g r A / (C (m r² + C))` (A about a diameter, C about the axle), found by
/// `sweep` on the constraint manifold. (This crossing is a pair meeting at zero, located by
/// the unstable count to about the square of the roundoff band: 1e-8 here.)
#[test]
fn a_lone_rolling_disc_needs_no_joint() {
    let dir = scratch("disc");
    let out = dir.join("sweep.json");
    let v = json_of(
        &[
            "sweep",
            "cli/tests/data/rolling_disc.toml",
            "--vary",
            "spin_dot=0.5:10",
            "--steps",
            "20",
        ],
        &out,
    );
    let c = v["crossings"].as_array().unwrap();
    assert_eq!(c.len(), 1, "{c:?}");
    let (m, g, r, a, cc): (f64, f64, f64, f64, f64) = (2.0, 9.81, 0.3, 0.045, 0.09);
    let want = (m * g * r * a / (cc * (m * r * r + cc))).sqrt();
    let got = c[0]["value"].as_f64().unwrap();
    eprintln!("rolling disc: critical spin {got} rad/s, Routh {want}");
    assert!((got - want).abs() < 1e-8 * want, "{got} vs {want}");
    assert_eq!(c[0]["unstable_below"], 1);
    assert_eq!(c[0]["unstable_above"], 0);
}

/// Sliders in the expanded form (the default for small models): a coordinate that turns no
/// body gets Newton's equation projected on what it moves, so both methods agree exactly (the
/// expanded Newton–Euler used to take a rail's three force components as reactions and fail
/// with "disagree: row s"); the linearization equals the structured form's.
#[test]
fn sliders_agree_in_the_expanded_form() {
    let dir = scratch("sliders-expanded");
    for (name, at) in [
        (
            "cart_pendulum",
            ["s=0.1", "th=0.4", "s_dot=0.2", "th_dot=1.3"],
        ),
        (
            "slider_pendulum",
            ["r=0.8", "th=0.3", "r_dot=0.2", "th_dot=1.1"],
        ),
    ] {
        let text = std::fs::read_to_string(format!(
            "{}/tests/data/{name}.toml",
            env!("CARGO_MANIFEST_DIR")
        ))
        .unwrap();
        let expanded = dir.join(format!("{name}.toml"));
        std::fs::write(
            &expanded,
            text.replace("derivation = \"structured\"", "derivation = \"expanded\""),
        )
        .unwrap();
        let lin = |file: &str, out: &Path| -> serde_json::Value {
            let mut args = vec!["linearize", file];
            for a in &at {
                args.extend(["--at", a]);
            }
            args.extend(["--format", "json", "--out", out.to_str().unwrap()]);
            let o = unicycle(&args);
            assert!(
                o.status.success(),
                "{file}: {}",
                String::from_utf8_lossy(&o.stderr)
            );
            serde_json::from_str(&std::fs::read_to_string(out).unwrap()).unwrap()
        };
        let a = lin(
            expanded.to_str().unwrap(),
            &dir.join(format!("{name}-x.json")),
        );
        let b = lin(
            &format!("cli/tests/data/{name}.toml"),
            &dir.join(format!("{name}-s.json")),
        );
        for key in ["A", "B"] {
            let (x, y) = (a[key].as_array().unwrap(), b[key].as_array().unwrap());
            for (rx, ry) in x.iter().zip(y) {
                for (p, q) in rx.as_array().unwrap().iter().zip(ry.as_array().unwrap()) {
                    let (p, q) = (p.as_f64().unwrap(), q.as_f64().unwrap());
                    assert!(
                        (p - q).abs() <= 1e-12 * (1.0 + q.abs()),
                        "{name} {key}: {p} vs {q}"
                    );
                }
            }
        }
    }
}

/// `force_at`: a force at a point of the body (here at link 1's tip, a distance l1 below the
/// pivot, pointing along the link's X): the same force at the centre plus the couple r × F,
/// so the generalized force on the pivot angle is the moment about the pivot, `-l1 F`; both
/// methods agree exactly.
#[test]
fn a_force_at_a_point_has_its_moment() {
    let dir = scratch("force-at");
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/double_pendulum.toml"))
        .unwrap()
        .replacen("name = \"double_pendulum\"", "name = \"pushed_pendulum\"", 1)
        .replace("inputs = [\"tau1\", \"tau2\"]", "inputs = [\"tau1\", \"tau2\", \"F\"]")
        .replace(
            "torque = [\"0\", \"tau1 - tau2\", \"0\"]",
            "torque = [\"0\", \"tau1 - tau2\", \"0\"]\nforce = [\"F\", \"0\", \"0\"]\nforce_at = [\"0\", \"0\", \"a1 - l1\"]",
        );
    let file = dir.join("pushed.toml");
    std::fs::write(&file, text).unwrap();
    let o = unicycle(&[
        "derive",
        file.to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
    ]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        o.status.success() && e.contains("exact symbolic difference zero"),
        "{e}"
    );
    let eq = std::fs::read_to_string(dir.join("pushed_pendulum.lagrange.txt")).unwrap();
    assert!(
        eq.contains("Q[b1] = -l1*F + tau1\n") && eq.contains("Q[b2] = tau2\n"),
        "{eq}"
    );
}

/// A `[[wheels]]` disc whose frames keep it on the ground (its frame starts at the contact
/// point: the height is identically zero) needs no dependent coordinate (it used to be "1
/// wheel(s) fix 1 coordinate(s): `dependent` lists 0"): the tool sees it, takes two rows of
/// the contact velocity in ground axes, and the disc's critical spin is Routh's.
#[test]
fn a_grounded_disc_needs_no_dependent_coordinate() {
    let dir = scratch("grounded-disc");
    let v = json_of(
        &[
            "sweep",
            "cli/tests/data/grounded_disc.toml",
            "--vary",
            "spin_dot=0.5:10",
            "--steps",
            "20",
        ],
        &dir.join("sweep.json"),
    );
    let c = v["crossings"].as_array().unwrap();
    assert_eq!(c.len(), 1, "{c:?}");
    let (m, g, r, a, cc): (f64, f64, f64, f64, f64) = (2.0, 9.81, 0.3, 0.045, 0.09);
    let want = (m * g * r * a / (cc * (m * r * r + cc))).sqrt();
    let got = c[0]["value"].as_f64().unwrap();
    eprintln!("grounded disc: critical spin {got}, Routh {want}");
    assert!((got - want).abs() < 1e-7 * want, "{got} vs {want}");
    assert_eq!(c[0]["kind"], "real");
    // Written with a dependent coordinate it does not have, it is refused naming the wheel.
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/grounded_disc.toml"
    ))
    .unwrap()
    .replace(
        "dependent_speeds = [\"x\", \"y\"]",
        "dependent = [\"lean\"]\ndependent_speeds = [\"x\", \"y\", \"yaw\"]",
    );
    let file = dir.join("bad.toml");
    std::fs::write(&file, text).unwrap();
    let o = unicycle(&[
        "derive",
        file.to_str().unwrap(),
        "--out",
        dir.join("o").to_str().unwrap(),
    ]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && e.contains("kept on the ground by its frames"),
        "{e}"
    );
}

/// Joints by what they let move: `kind = "prismatic"` between two bodies (a bead on a swinging
/// arm; its point is fixed in the bead and slides along the arm) and `kind = "revolute"` are
/// checked against the frames; the equations are the closed form
/// `M = diag(ma la² + Ia + m r² + I, m)`, `Q = (tau, F)`, by both methods exactly; a kind the
/// frames contradict is refused where it is written.
#[test]
fn joint_kinds_are_what_the_frames_let_move() {
    let dir = scratch("kinds");
    let file = "cli/tests/data/arm_bead.toml";
    let o = unicycle(&["derive", file, "--out", dir.to_str().unwrap()]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        o.status.success() && e.contains("exact symbolic difference zero"),
        "{e}"
    );
    let eq = std::fs::read_to_string(dir.join("arm_bead.lagrange.txt")).unwrap();
    for line in [
        "M[th,th] = ma*la^2 + Ia + m*r^2 + I\n",
        "M[th,r] = 0\n",
        "M[r,r] = m\n",
        "Q[th] = tau\n",
        "Q[r] = F\n",
    ] {
        assert!(eq.contains(line), "{line}: {eq}");
    }
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/arm_bead.toml"
    ))
    .unwrap();
    for (from, to, says) in [
        (
            "kind = \"prismatic\"",
            "kind = \"revolute\"",
            "but its frames let 'bead' slide without turning (prismatic)",
        ),
        (
            "kind = \"revolute\"",
            "kind = \"fixed\"",
            "but its frames let 'arm' turn (revolute)",
        ),
        (
            "kind = \"prismatic\"",
            "kind = \"spherical\"",
            "kind 'spherical' (revolute, prismatic or fixed)",
        ),
    ] {
        let bad = dir.join("bad.toml");
        std::fs::write(&bad, text.replacen(from, to, 1)).unwrap();
        let o = unicycle(&[
            "derive",
            bad.to_str().unwrap(),
            "--out",
            dir.join("o").to_str().unwrap(),
        ]);
        let e = String::from_utf8_lossy(&o.stderr);
        assert!(
            !o.status.success() && e.contains("bad.toml:") && e.contains(says),
            "{e}"
        );
    }
}

/// A model without inputs (a free double pendulum): its C takes `tau` as a pointer, since ISO
/// C has no zero-size arrays, and compiles under the strict flags in double and float.
#[test]
fn a_model_without_inputs_prints_strict_c() {
    let dir = scratch("no-inputs");
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/double_pendulum.toml"
    ))
    .unwrap()
    .replacen("name = \"double_pendulum\"", "name = \"free_pendulum\"", 1)
    .replace("inputs = [\"tau1\", \"tau2\"]", "inputs = []")
    .replace("torque = [\"0\", \"tau1 - tau2\", \"0\"]", "")
    .replace("torque = [\"0\", \"tau2\", \"0\"]", "");
    let file = dir.join("free.toml");
    std::fs::write(&file, text).unwrap();
    let o = unicycle(&[
        "derive",
        file.to_str().unwrap(),
        "--emit",
        "c,matlab",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for c in ["free_pendulum.c", "free_pendulum_f32.c"] {
        gcc_strict(&dir.join("c").join(c), &dir.join("x.o"));
    }
    let h = std::fs::read_to_string(dir.join("c/free_pendulum.h")).unwrap();
    assert!(h.contains("const double *tau"), "{h}");
}

/// A user's model with rolling `[[wheels]]` prints C (double and float) that compiles under the
/// strict flags and whose `consistent` and forward dynamics are the physics, checked in closed
/// form: the disc with a height coordinate gets `z = r cos(lean)` and the centre velocity
/// `ω × ρ` (ρ from the contact to the centre); the grounded disc's contact moves at `r·spin_dot`
/// along its heading; released at rest, either falls with `(A + m r²) lean_ddot = m g r sin(lean)`
/// and no other acceleration.
#[test]
fn a_users_wheeled_model_prints_c_that_rolls() {
    let dir = scratch("wheeled-c");
    let (g, r, m, a) = (9.81f64, 0.3f64, 2.0f64, 0.045f64);
    let (yaw, lean, yaw_dot, lean_dot, spin_dot) = (0.3f64, 0.4f64, 0.7f64, 0.2f64, 3.0f64);
    for (name, q, u) in [
        (
            "rolling_disc",
            vec![0.1, 0.2, 0.0, yaw, lean, 0.5],
            vec![0.0, 0.0, 0.0, yaw_dot, lean_dot, spin_dot],
        ),
        (
            "grounded_disc",
            vec![0.1, 0.2, yaw, lean, 0.5],
            vec![0.0, 0.0, 0.0, 0.0, spin_dot],
        ),
    ] {
        let o = unicycle(&[
            "derive",
            &format!("cli/tests/data/{name}.toml"),
            "--emit",
            "c,matlab",
            "--out",
            dir.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        for c in [format!("{name}.c"), format!("{name}_f32.c")] {
            gcc_strict(&dir.join("c").join(c), &dir.join("x.o"));
        }
        for f in [
            "consistent",
            "holonomic",
            "constraint_matrix",
            "forward_dynamics",
        ] {
            assert!(
                dir.join(format!("matlab/{name}/{name}_{f}.m")).exists(),
                "{name}_{f}.m"
            );
        }
        if Command::new("gcc").arg("--version").output().is_err() {
            continue;
        }
        let up = name.to_uppercase();
        let list = |v: &[f64]| {
            v.iter()
                .map(|x| format!("{x:?}"))
                .collect::<Vec<_>>()
                .join(", ")
        };
        let n = q.len();
        let mut rest = q.clone();
        rest[n - 2] = lean;
        let driver = format!(
            r#"#include <stdio.h>
#include "{name}.h"
static void pr(const double *x, int n) {{ int i; for (i = 0; i < n; ++i) printf(" %.17g", x[i]); printf("\n"); }}
int main(void) {{
    double params[{up}_NPARAMS], q[{up}_DOF] = {{{q}}}, u[{up}_DOF] = {{{u}}}, tau[1] = {{0}}, out[{up}_DOF];
    double q0[{up}_DOF] = {{{rest}}}, u0[{up}_DOF] = {{0}};
    {name}_model m;
    {name}_default_params(params);
    if ({name}_init(&m, params)) return 1;
    printf("%d\n", {name}_consistent(&m, q, u));
    pr(q, {up}_DOF); pr(u, {up}_DOF);
    printf("%d\n", {name}_consistent(&m, q0, u0));
    printf("%d\n", {name}_forward_dynamics(&m, q0, u0, tau, out));
    pr(out, {up}_DOF);
    q[{n1}] += 0.2;
    printf("%d\n", {name}_forward_dynamics(&m, q, u, tau, out));
    return 0;
}}
"#,
            q = list(&q),
            u = list(&u),
            rest = list(&rest),
            n1 = n - 2,
        );
        let src = dir.join(format!("{name}_driver.c"));
        std::fs::write(&src, driver).unwrap();
        let exe = dir.join(format!("{name}_driver"));
        let b = Command::new("gcc")
            .args(["-std=c99", "-O2", "-I"])
            .arg(dir.join("c"))
            .arg(&src)
            .arg(dir.join(format!("c/{name}.c")))
            .args(["-lm", "-o"])
            .arg(&exe)
            .output()
            .unwrap();
        assert!(b.status.success(), "{}", String::from_utf8_lossy(&b.stderr));
        let run = Command::new(&exe).output().unwrap();
        let text = String::from_utf8_lossy(&run.stdout).into_owned();
        let lines: Vec<Vec<f64>> = text
            .lines()
            .map(|l| l.split_whitespace().map(|t| t.parse().unwrap()).collect())
            .collect();
        assert_eq!(lines[0], [0.0], "{name}: consistent: {text}");
        let (qc, uc) = (&lines[1], &lines[2]);
        let close = |x: f64, y: f64, what: &str| {
            assert!((x - y).abs() < 1e-12, "{name}: {what} = {x}, want {y}");
        };
        // The disc's axle and the angular velocity in ground axes.
        let (sy, cy, sl, cl) = (yaw.sin(), yaw.cos(), lean.sin(), lean.cos());
        let axle = [-sy * cl, cy * cl, sl];
        // ρ: from the contact up to the centre, in the disc's plane, perpendicular to the axle.
        let up_perp = [
            -axle[2] * axle[0],
            -axle[2] * axle[1],
            1.0 - axle[2] * axle[2],
        ];
        let norm = (up_perp.iter().map(|v| v * v).sum::<f64>()).sqrt();
        let rho = up_perp.map(|v| r * v / norm);
        let cross = |w: [f64; 3], p: [f64; 3]| {
            [
                w[1] * p[2] - w[2] * p[1],
                w[2] * p[0] - w[0] * p[2],
                w[0] * p[1] - w[1] * p[0],
            ]
        };
        let fall = m * g * r * lean.sin() / (a + m * r * r);
        // Released at rest: only the lean accelerates (about the contact line), and the centre
        // with it (α × ρ); the contact point does not.
        let mut want = vec![0.0; n];
        want[n - 2] = fall;
        if name == "rolling_disc" {
            close(qc[2], r * cl, "z");
            let alpha = cross([fall * cy, fall * sy, 0.0], rho);
            want[..3].copy_from_slice(&alpha);
            let w = [
                lean_dot * cy + spin_dot * axle[0],
                lean_dot * sy + spin_dot * axle[1],
                yaw_dot + spin_dot * axle[2],
            ];
            let v = cross(w, rho);
            for i in 0..3 {
                close(uc[i], v[i], &format!("centre velocity {i}"));
            }
        } else {
            close(uc[0].hypot(uc[1]), r * spin_dot.abs(), "contact speed");
            close(
                uc[0] * sy - uc[1] * cy,
                0.0,
                "contact velocity across the heading",
            );
        }
        assert_eq!(lines[3], [0.0], "{name}: consistent at rest");
        assert_eq!(lines[4], [0.0], "{name}: forward dynamics at rest");
        for (i, (x, y)) in lines[5].iter().zip(&want).enumerate() {
            close(*x, *y, &format!("udot[{i}] released at rest"));
        }
        // Tilted 0.2 rad off the state `consistent` made: off the constraints (height) or not
        // (the grounded disc has none to be off).
        let code = if name == "rolling_disc" { -5.0 } else { 0.0 };
        assert_eq!(
            lines[6],
            [code],
            "{name}: forward dynamics off the constraints: {text}"
        );
    }
}

/// A model file of the largest size the loader takes (the CLI used to stop at 3 inputs, then
/// at 12 coordinates): 64 independent pendulums, each with its own torque (64 coordinates,
/// 64 inputs), linearizes to the closed form — eigenvalues `±i ω_k`,
/// `ω_k² = m_k g a_k / (I_k + m_k a_k²)`, and `B` with `1 / (I_k + m_k a_k²)` where torque k
/// drives pendulum k — and simulates, conserving its energy.
#[test]
fn a_model_of_the_largest_size_is_interpreted() {
    let dir = scratch("many-inputs");
    let k = unicycle_derive::loader::MAX_COORDINATES;
    let (g, m, a, inertia) = (
        9.81,
        |i: usize| 1.0 + 0.3 * i as f64,
        |i: usize| 0.2 + 0.05 * i as f64,
        |i: usize| 0.01 + 0.004 * i as f64,
    );
    let mut t = String::from(
        "name = \"pendulums\"\ntitle = \"Independent pendulums\"\ngravity = [\"0\", \"0\", \"-g\"]\n",
    );
    let inputs: Vec<String> = (0..k).map(|i| format!("\"tau{i}\"")).collect();
    t.push_str(&format!(
        "inputs = [{}]\n\n[parameters]\ng = {{ value = {g:?} }}\n",
        inputs.join(", ")
    ));
    for i in 0..k {
        t.push_str(&format!(
            "m{i} = {{ value = {:?} }}\na{i} = {{ value = {:?} }}\nI{i} = {{ value = {:?} }}\n",
            m(i),
            a(i),
            inertia(i)
        ));
    }
    let coords: Vec<String> = (0..k).map(|i| format!("\"b{i}\"")).collect();
    t.push_str(&format!(
        "\n[coordinates]\ngeneralized = [{}]\n",
        coords.join(", ")
    ));
    for i in 0..k {
        t.push_str(&format!(
            "\n[[frames]]\nname = \"H{i}\"\ntransform = \"Trans({i}, 0, 0) * RotY(b{i})\"\n\n[[frames]]\nname = \"L{i}\"\ntransform = \"H{i} * Trans(0, 0, -a{i})\"\n\n[[bodies]]\nname = \"p{i}\"\nframe = \"L{i}\"\nmass = \"m{i}\"\ninertia = [\"I{i}\", \"I{i}\", \"I{i}\"]\ntorque = [\"0\", \"tau{i}\", \"0\"]\n\n[[joints]]\nname = \"pivot{i}\"\nparent = \"ground\"\nchild = \"p{i}\"\nat = \"H{i}\"\nforces = [\"P{i}_X\", \"P{i}_Y\", \"P{i}_Z\"]\naxis = \"Y\"\n"
        ));
    }
    let file = dir.join("pendulums.toml");
    std::fs::write(&file, t).unwrap();
    let v = json_of(
        &["linearize", file.to_str().unwrap()],
        &dir.join("lin.json"),
    );
    let mut want: Vec<f64> = (0..k)
        .map(|i| (m(i) * g * a(i) / (inertia(i) + m(i) * a(i) * a(i))).sqrt())
        .collect();
    want.sort_by(f64::total_cmp);
    let mut got: Vec<f64> = v["eigenvalues"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e[1].as_f64().unwrap())
        .filter(|w| *w > 0.0)
        .collect();
    got.sort_by(f64::total_cmp);
    eprintln!("pendulums: frequencies {got:?}, closed form {want:?}");
    assert_eq!(got.len(), k, "{v}");
    for (x, y) in got.iter().zip(&want) {
        assert!((x - y).abs() < 1e-9 * y, "{x} vs {y}");
    }
    for i in 0..k {
        for j in 0..k {
            let b = v["B"][k + i][j].as_f64().unwrap();
            let want = if i == j {
                1.0 / (inertia(i) + m(i) * a(i) * a(i))
            } else {
                0.0
            };
            assert!((b - want).abs() < 1e-12 * (1.0 + want), "B[{i}][{j}] = {b}");
        }
    }
    let o = unicycle(&[
        "simulate",
        file.to_str().unwrap(),
        "--init",
        "b0=0.3",
        "--init",
        "b4=-0.2",
        "--t-end",
        "1",
        "--dt",
        "0.001",
        "--out",
        dir.join("s.csv").to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    // "the energy changed by at most X J": RK4 at 1 ms over 1 s.
    let drift: f64 = err
        .split("the energy changed by at most ")
        .nth(1)
        .and_then(|r| r.split(' ').next())
        .and_then(|x| x.parse().ok())
        .unwrap_or_else(|| panic!("{err}"));
    eprintln!("{k} pendulums: energy drift {drift:e} J over 1 s");
    assert!(drift < 1e-9, "{drift}");
}

/// `stiffness`, `damping` and `rest` on a joint: a spring-damper on the coordinate that turns
/// (or slides) it. At the double pendulum's elbow the frequencies are the closed form's with
/// the spring, as for the same spring written as torques; undamped with a rest angle the
/// energy (with the spring's potential) is conserved; damped it falls at the rate `c b2_dot²`;
/// on the cart's rail (a slider) the frequencies are the closed form's too.
#[test]
fn joint_springs_and_dampers() {
    let dir = scratch("joint-springs");
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/double_pendulum.toml"
    ))
    .unwrap();
    let sprung = |c: f64, rest: f64| {
        text.replacen("name = \"double_pendulum\"", "name = \"sprung\"", 1)
            .replace(
                "I2 = { value = 0.02,",
                &format!("k = {{ value = 3.0, doc = \"elbow spring\" }}\nc = {{ value = {c:?}, doc = \"elbow damper\" }}\nr0 = {{ value = {rest:?}, doc = \"rest angle\" }}\nI2 = {{ value = 0.02,"),
            )
            .replace(
                "forces = [\"E_X\", \"E_Y\", \"E_Z\"]",
                "forces = [\"E_X\", \"E_Y\", \"E_Z\"]\nstiffness = \"k\"\ndamping = \"c\"\nrest = \"r0\"",
            )
    };
    let write = |name: &str, body: String| {
        let f = dir.join(name);
        std::fs::write(&f, body).unwrap();
        f
    };
    // Frequencies against the closed form (absolute-angle-free coordinates: the spring adds k
    // to K22 only).
    let f = write("sprung.toml", sprung(0.0, 0.0));
    let v = json_of(&["linearize", f.to_str().unwrap()], &dir.join("lin.json"));
    let mut w: Vec<f64> = v["eigenvalues"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p[1].as_f64().unwrap())
        .filter(|im| *im > 0.0)
        .collect();
    w.sort_by(f64::total_cmp);
    let (g, m1, m2, l1, a1, a2, i1, i2, k): (f64, f64, f64, f64, f64, f64, f64, f64, f64) =
        (9.81, 1.0, 0.7, 0.6, 0.3, 0.25, 0.03, 0.02, 3.0);
    let m22 = i2 + m2 * a2 * a2;
    let m12 = m22 + m2 * l1 * a2;
    let m11 = i1 + m1 * a1 * a1 + m2 * l1 * l1 + m22 + 2.0 * m2 * l1 * a2;
    let (k11, k12, k22) = (
        g * (m1 * a1 + m2 * l1 + m2 * a2),
        g * m2 * a2,
        g * m2 * a2 + k,
    );
    let (qa, qb, qc) = (
        m11 * m22 - m12 * m12,
        -(k11 * m22 + k22 * m11 - 2.0 * k12 * m12),
        k11 * k22 - k12 * k12,
    );
    let d = (qb * qb - 4.0 * qa * qc).sqrt();
    let want = [
        ((-qb - d) / (2.0 * qa)).sqrt(),
        ((-qb + d) / (2.0 * qa)).sqrt(),
    ];
    eprintln!("elbow spring: frequencies {w:?}, closed form {want:?}");
    assert_eq!(w.len(), 2);
    for (a, b) in w.iter().zip(want) {
        assert!((a - b).abs() < 1e-9 * b, "{a} vs {b}");
    }
    // The structured form's rows and energy take the spring the same way.
    let f = write(
        "structured.toml",
        sprung(0.0, 0.0).replacen("gravity =", "derivation = \"structured\"\ngravity =", 1),
    );
    let vs = json_of(&["linearize", f.to_str().unwrap()], &dir.join("lin_s.json"));
    assert_eq!(vs["eigenvalues"].as_array().unwrap().len(), 4);
    for (a, b) in vs["eigenvalues"]
        .as_array()
        .unwrap()
        .iter()
        .zip(v["eigenvalues"].as_array().unwrap())
    {
        for k in 0..2 {
            let (x, y) = (a[k].as_f64().unwrap(), b[k].as_f64().unwrap());
            assert!(
                (x - y).abs() < 1e-9 * (1.0 + y.abs()),
                "structured {x} vs expanded {y}"
            );
        }
    }
    // The derivation states the spring in G and the damper in C.
    let eq = dir.join("eq");
    let f = write("damped.toml", sprung(0.05, 0.4));
    let o = derive_to(&f, &eq);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text_eq = std::fs::read_to_string(eq.join("sprung.lagrange.txt")).unwrap();
    assert!(
        text_eq.contains("k*b2") && text_eq.contains("c*b2_dot"),
        "{text_eq}"
    );
    // Energy: conserved undamped (a rest angle off zero), falling at c b2_dot² damped.
    let run = |file: &Path, csv: &Path| {
        let o = unicycle(&[
            "simulate",
            file.to_str().unwrap(),
            "--init",
            "b1=0.8",
            "--init",
            "b2=-0.6",
            "--t-end",
            "2",
            "--dt",
            "0.0005",
            "--out",
            csv.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        csv_rows(csv).1
    };
    let f = write("rest.toml", sprung(0.0, 0.4));
    let rows = run(&f, &dir.join("rest.csv"));
    let e0 = rows[0][5];
    let drift = rows.iter().map(|r| (r[5] - e0).abs()).fold(0.0, f64::max);
    eprintln!("elbow spring with a rest angle: energy drift {drift:e} of {e0}");
    assert!(drift < 1e-8 * e0.abs(), "{drift}");
    let rows = run(
        &write("damped.toml", sprung(0.05, 0.4)),
        &dir.join("damped.csv"),
    );
    let mut dissipated = 0.0;
    for p in rows.windows(2) {
        let (a, b) = (&p[0], &p[1]);
        dissipated += 0.05 * (a[4] * a[4] + b[4] * b[4]) / 2.0 * (b[0] - a[0]);
    }
    let lost = rows[0][5] - rows[rows.len() - 1][5];
    eprintln!("elbow damper: energy lost {lost}, dissipated c b2_dot² {dissipated}");
    assert!(
        lost > 0.0 && (lost - dissipated).abs() < 1e-5 * lost,
        "{lost} vs {dissipated}"
    );
    // A slider's spring: the cart on its rail tied to the ground, the pendulum upright
    // (unstable): det(M λ² + K) = 0 with K = diag(k, −mp g l).
    let cart = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/cart_pendulum.toml"
    ))
    .unwrap()
    .replace(
        "l = { value = 0.5,",
        "k = { value = 40.0, doc = \"rail spring [N/m]\" }\nl = { value = 0.5,",
    )
    .replace(
        "forces = [\"F_X\", \"F_Y\", \"N\"]",
        "forces = [\"F_X\", \"F_Y\", \"N\"]\nstiffness = \"k\"",
    );
    let f = write("cart.toml", cart);
    let v = json_of(&["linearize", f.to_str().unwrap()], &dir.join("cart.json"));
    let (mc, mp, ip, l, kc): (f64, f64, f64, f64, f64) = (0.2, 1.0, 0.002, 0.5, 40.0);
    let (m11, m12, m22) = (mc + mp, mp * l, ip + mp * l * l);
    let (k11, k22) = (kc, -mp * g * l);
    let (qa, qb, qc) = (m11 * m22 - m12 * m12, m11 * k22 + m22 * k11, k11 * k22);
    let d = (qb * qb - 4.0 * qa * qc).sqrt();
    // λ² = (−qb ± d) / (2 qa): one negative (an oscillation), one positive (the fall).
    let (osc, fall) = ((-qb - d) / (2.0 * qa), (-qb + d) / (2.0 * qa));
    assert!(osc < 0.0 && fall > 0.0);
    let eig: Vec<(f64, f64)> = v["eigenvalues"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| (p[0].as_f64().unwrap(), p[1].as_f64().unwrap()))
        .collect();
    let has = |re: f64, im: f64| {
        eig.iter().any(|(a, b)| {
            (a - re).abs() < 1e-9 * (1.0 + re.abs()) && (b - im).abs() < 1e-9 * (1.0 + im.abs())
        })
    };
    eprintln!(
        "rail spring: eigenvalues {eig:?}, closed form ±{} i, ±{}",
        (-osc).sqrt(),
        fall.sqrt()
    );
    assert!(
        has(0.0, (-osc).sqrt()) && has(fall.sqrt(), 0.0) && has(-fall.sqrt(), 0.0),
        "{eig:?}"
    );
}

/// A spring needs the joint's own angle or travel as a coordinate, and constants.
#[test]
fn joint_springs_are_refused_where_they_cannot_be() {
    let dir = scratch("joint-springs-bad");
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/double_pendulum.toml"
    ))
    .unwrap();
    for (what, from, to, message) in [
        (
            "state",
            "forces = [\"E_X\", \"E_Y\", \"E_Z\"]",
            "forces = [\"E_X\", \"E_Y\", \"E_Z\"]\nstiffness = \"l1*b1\"",
            "joint 'elbow': stiffness must depend on parameters only",
        ),
        (
            "twice the angle",
            "transform = \"H1 * Trans(0, 0, -l1) * RotY(b2)\"",
            "transform = \"H1 * Trans(0, 0, -l1) * RotY(b2) * RotY(b2)\"",
            "coordinate 'b2' turns the joint by 2.000000 per unit",
        ),
        (
            "rest alone",
            "forces = [\"P_X\", \"P_Y\", \"P_Z\"]",
            "forces = [\"P_X\", \"P_Y\", \"P_Z\"]\nrest = \"0.1\"",
            "joint 'pivot': rest without stiffness",
        ),
    ] {
        let mut body = text.replace(from, to);
        if what == "twice the angle" {
            body = body.replace(
                "forces = [\"E_X\", \"E_Y\", \"E_Z\"]",
                "forces = [\"E_X\", \"E_Y\", \"E_Z\"]\nstiffness = \"1\"",
            );
        }
        assert_ne!(body, text, "{what}");
        let f = dir.join(format!("{}.toml", what.replace(' ', "_")));
        std::fs::write(&f, body).unwrap();
        let o = derive_to(&f, &dir.join("out"));
        let e = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success() && e.contains(message), "{what}: {e}");
        assert!(
            e.contains(&format!("{}:", f.display())),
            "{what}: names the file: {e}"
        );
    }
    // A joint that several coordinates move (the wheel's rolling contact).
    let wheel = std::fs::read_to_string(common::model_path("wheel"))
        .unwrap()
        .replace(
            "forces = [\"F_X\", \"F_Y\", \"N\"]",
            "forces = [\"F_X\", \"F_Y\", \"N\"]\ndamping = \"1\"",
        );
    let f = dir.join("wheel.toml");
    std::fs::write(&f, wheel).unwrap();
    let o = derive_to(&f, &dir.join("out"));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && e.contains("joint 'contact': a spring, damper or drive acts on the one coordinate that moves the joint, but"), "{e}");
}
