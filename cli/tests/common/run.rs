//! Helpers of the command-line tests: running the binary, scratch folders, JSON and CSV
//! outputs, strict C compilation, the bad models of the error tests.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The repository's root (the tests' paths are relative to it).
pub fn root() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
}

pub fn unicycle(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_unicycle"))
        .args(args)
        .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
        .output()
        .expect("run unicycle")
}

/// `unicycle derive FILE --out OUT`.
pub fn derive_to(file: &Path, out: &Path) -> Output {
    unicycle(&[
        "derive",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ])
}

pub fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("unicycle-cli-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// `unicycle ARGS --format json --out OUT`, which must succeed: the JSON it wrote.
pub fn json_of(args: &[&str], out: &Path) -> serde_json::Value {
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
pub fn gcc_strict(c: &Path, object: &Path) {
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

pub fn files_in(dir: &Path) -> Vec<String> {
    match std::fs::read_dir(dir) {
        Ok(rd) => rd
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect(),
        Err(_) => Vec::new(),
    }
}

/// Each malformed model, with the text that must appear in the error.
pub fn bad_models() -> Vec<(&'static str, Vec<u8>, &'static str)> {
    let good = std::fs::read_to_string(super::model_path("unicycle")).unwrap();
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

/// A fourth assembly written as data only: the wheel with a mast fixed above its axle.
pub fn mast_model() -> String {
    let wheel = std::fs::read_to_string(super::model_path("wheel")).unwrap();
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

pub fn csv_rows(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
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

/// `unicycle derive FILE --emit LANGS --out DIR/out`, which must succeed: the output folder.
pub fn derive_emit(file: &str, langs: &str, dir: &Path) -> PathBuf {
    let out = dir.join("out");
    let o = unicycle(&[
        "derive",
        file,
        "--emit",
        langs,
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(
        o.status.success(),
        "{file}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    out
}

/// A C driver (`source`) built against model `name`'s generated C in `out/c`, that C also
/// compiled under the strict flags: the executable, or `None` where gcc is missing.
pub fn c_driver(out: &Path, name: &str, source: &str) -> Option<PathBuf> {
    let c = out.join("c");
    let dir = out.parent().unwrap_or(out);
    gcc_strict(&c.join(format!("{name}.c")), &dir.join(format!("{name}.o")));
    let driver = dir.join(format!("{name}_driver.c"));
    std::fs::write(&driver, source).unwrap();
    let exe = dir.join(format!("{name}_driver"));
    let Ok(g) = Command::new("gcc")
        .args(["-std=c99", "-O2", "-I"])
        .arg(&c)
        .arg(&driver)
        .arg(c.join(format!("{name}.c")))
        .args(["-lm", "-o"])
        .arg(&exe)
        .output()
    else {
        eprintln!("no gcc: skipped");
        return None;
    };
    assert!(g.status.success(), "{}", String::from_utf8_lossy(&g.stderr));
    Some(exe)
}

/// Runs `exe` with `input` on its standard input: its standard output (the run must succeed).
pub fn run_with_input(exe: &Path, input: &str) -> String {
    use std::io::Write;
    let run = Command::new(exe)
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .spawn()
        .and_then(|mut child| {
            child.stdin.take().unwrap().write_all(input.as_bytes())?;
            child.wait_with_output()
        })
        .unwrap();
    assert!(
        run.status.success(),
        "{} exited {:?}",
        exe.display(),
        run.status.code()
    );
    String::from_utf8(run.stdout).unwrap()
}
