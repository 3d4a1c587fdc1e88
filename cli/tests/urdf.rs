//! URDF in: robots derive straight from their files; bad files are refused naming the element
//! and its line, with nothing written; the generated C equals Pinocchio's `crba`, `rnea` (bias
//! and inverse dynamics) and `aba` (`benches/urdf_pinocchio.py`) on the committed robots and, where the pip package
//! `example-robot-data` is installed, on real ones.

use std::path::{Path, PathBuf};
use std::process::Command;

mod common;

use common::run::{root, scratch, unicycle};

const ARM: &str = "examples/wheel-pendulum/models/tilted_arm.urdf";

/// The committed arm derives, simulates and linearizes from its URDF file, by its joints'
/// names; its parameters are the file's numbers by name.
#[test]
fn a_urdf_robot_is_a_model() {
    let dir = scratch("model");
    let out = dir.join("eq");
    let o = unicycle(&[
        "derive",
        ARM,
        "--emit",
        "c,matlab",
        "--out",
        out.to_str().unwrap(),
    ]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        o.status.success() && e.contains("tilted_arm: Newton-Euler = Lagrange"),
        "{e}"
    );
    let h = std::fs::read_to_string(out.join("c/tilted_arm.h")).unwrap();
    assert!(h.contains("Coordinates: shoulder, slide, wrist."), "{h}");
    assert!(
        h.contains("upper_mass") && h.contains("shoulder_damping"),
        "{h}"
    );
    let csv = dir.join("s.csv");
    let o = unicycle(&[
        "simulate",
        ARM,
        "--init",
        "shoulder=0.3",
        "--t-end",
        "0.5",
        "--dt",
        "0.001",
        "--out",
        csv.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let head = std::fs::read_to_string(&csv).unwrap();
    assert!(
        head.starts_with("t,shoulder,slide,wrist,"),
        "{}",
        &head[..80]
    );
    let o = unicycle(&["linearize", ARM, "--set", "upper_mass=3.0"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// Bad robot descriptions: each refused with the element and its line, nothing written.
#[test]
fn bad_urdf_names_the_element_and_its_line() {
    let dir = scratch("bad");
    let arm = std::fs::read_to_string(root().join(ARM)).unwrap();
    let line_of =
        |text: &str, needle: &str| text[..text.find(needle).unwrap()].matches('\n').count() + 1;
    let cases: Vec<(&str, String, &str, &str)> = vec![
        (
            "unknown link",
            arm.replace("<parent link=\"upper\"/>", "<parent link=\"uper\"/>"),
            "<joint name=\"slide\"",
            "joint 'slide': its parent link 'uper' is not defined",
        ),
        (
            "two parents",
            arm.replace(
                "<child link=\"tcp\"/>",
                "<child link=\"tcp\"/>\n  </joint>\n  <joint name=\"loop\" type=\"fixed\">\n    <parent link=\"upper\"/>\n    <child link=\"hand\"/>",
            ),
            "<joint name=\"loop\"",
            "joint 'loop': link 'hand' already hangs from joint 'wrist'",
        ),
        (
            "missing inertial",
            {
                // The <inertial> elements of the hand and the finger below it removed (their
                // visuals stay): the wrist would move no mass. (Without the hand's alone, the
                // hand is a massless link carrying the finger.)
                let strip = |text: &str, link: &str| {
                    let start = text.find(&format!("<link name=\"{link}\">")).unwrap();
                    let open = start + text[start..].find("<inertial>").unwrap();
                    let close =
                        open + text[open..].find("</inertial>").unwrap() + "</inertial>".len();
                    format!("{}{}", &text[..open], &text[close..])
                };
                strip(&strip(&arm, "hand"), "finger_link")
            },
            "<link name=\"hand\"",
            "link 'hand' has no <inertial>, and no link with one hangs below it, but joint 'wrist' moves it",
        ),
        (
            "negative mass",
            arm.replace("<mass value=\"0.8\"/>", "<mass value=\"-0.8\"/>"),
            "<mass value=\"-0.8\"/>",
            "link 'carriage': mass -0.8 is not positive",
        ),
        (
            "non-unit axis",
            arm.replace("<axis xyz=\"1 0 0\"/>", "<axis xyz=\"1 1 0\"/>"),
            "<axis xyz=\"1 1 0\"/>",
            "joint 'slide': axis (1 1 0) is not a unit vector",
        ),
        (
            "floating joint",
            arm.replace("<joint name=\"wrist\" type=\"continuous\">", "<joint name=\"wrist\" type=\"floating\">"),
            "<joint name=\"wrist\"",
            "joint 'wrist' is floating",
        ),
        (
            "mimic",
            arm.replace("<axis xyz=\"0 0 -1\"/>", "<axis xyz=\"0 0 -1\"/>\n    <mimic joint=\"shoulder\" multiplier=\"0.5\"/>"),
            "<joint name=\"wrist\"",
            "joint 'wrist' mimics joint 'shoulder': a turning joint follows with a whole multiplier (±1 to ±4: n rotations by the coordinate, exact), not 0.5",
        ),
        (
            "too many links",
            {
                let mut t = String::from("<robot name=\"big\">\n<link name=\"l0\"/>\n");
                for i in 1..300 {
                    t.push_str(&format!(
                        "<link name=\"l{i}\"/>\n<joint name=\"j{i}\" type=\"fixed\"><parent link=\"l{}\"/><child link=\"l{i}\"/></joint>\n",
                        i - 1
                    ));
                }
                t + "</robot>\n"
            },
            "<robot",
            "300 links and 299 joints: more than the limit of 256 each",
        ),
        (
            "welded robot",
            "<robot name=\"statue\">\n  <link name=\"plinth\"/>\n</robot>\n".to_string(),
            "<robot",
            "robot 'statue' has no revolute, continuous or prismatic joint",
        ),
        (
            "no links",
            "<robot name=\"empty\">\n</robot>\n".to_string(),
            "<robot",
            "the robot has no links",
        ),
        (
            "not XML",
            "<robot name=\"x\"><link name=\"a\">".to_string(),
            "<link",
            "<link> is never closed",
        ),
    ];
    for (what, text, at, message) in cases {
        assert_ne!(text, arm, "{what}: the mutation applies");
        let file = dir.join(format!("{}.urdf", what.replace(' ', "_")));
        std::fs::write(&file, &text).unwrap();
        let out = dir.join(format!("out_{}", what.replace(' ', "_")));
        let o = unicycle(&[
            "derive",
            file.to_str().unwrap(),
            "--emit",
            "c",
            "--out",
            out.to_str().unwrap(),
        ]);
        let e = String::from_utf8_lossy(&o.stderr);
        let line = line_of(&text, at);
        assert!(!o.status.success() && e.contains(message), "{what}: {e}");
        assert!(
            e.contains(&format!("{}:{line}:", file.display())),
            "{what}: names line {line}: {e}"
        );
        assert!(!out.exists(), "{what}: nothing written");
    }
}

/// The Python that runs Pinocchio: `UNICYCLE_PINOCCHIO_PYTHON`, else `python3`. Without
/// Pinocchio the comparison says so and passes, unless `UNICYCLE_REQUIRE_PINOCCHIO=1` (set by
/// `.ci/run`, which installs it).
fn pinocchio_python() -> Option<String> {
    let py = std::env::var("UNICYCLE_PINOCCHIO_PYTHON").unwrap_or_else(|_| "python3".into());
    let ok = Command::new(&py)
        .args(["-c", "import pinocchio"])
        .output()
        .is_ok_and(|o| o.status.success());
    if !ok {
        assert!(
            std::env::var_os("UNICYCLE_REQUIRE_PINOCCHIO").is_none_or(|v| v != "1"),
            "Pinocchio is required (UNICYCLE_REQUIRE_PINOCCHIO=1) but `{py} -c 'import pinocchio'` fails"
        );
        eprintln!("Pinocchio not found ({py}): comparison skipped (pip install pin)");
        return None;
    }
    Some(py)
}

#[test]
fn urdf_robots_equal_pinocchio() {
    let Some(py) = pinocchio_python() else { return };
    let mut robots: Vec<PathBuf> = vec![
        root().join(ARM),
        root().join("examples/wheel-pendulum/models/tilted_pendulum.urdf"),
        // Its inverse dynamics is the recursive Newton–Euler algorithm's.
        root().join("examples/wheel-pendulum/models/spatial_chain.urdf"),
        // A massless link between two hinges, turning mimic joints (Pinocchio's mimic model).
        root().join("examples/wheel-pendulum/models/hip_gripper.urdf"),
        // A 9-joint tree: its forward dynamics is the articulated-body algorithm's.
        root().join("examples/wheel-pendulum/models/branched_arm.urdf"),
    ];
    let mut only: Vec<PathBuf> = Vec::new();
    // Real robots, where example-robot-data is installed.
    let share = Command::new(&py)
        .args(["-c", "import os, sysconfig; print(os.path.join(sysconfig.get_paths()['purelib'], 'cmeel.prefix', 'share', 'example-robot-data', 'robots'))"])
        .output()
        .ok()
        .map(|o| PathBuf::from(String::from_utf8_lossy(&o.stdout).trim()));
    if let Some(share) = share.filter(|s| s.is_dir()) {
        for r in [
            "panda_description/urdf/panda.urdf",
            "ur_description/urdf/ur5_robot.urdf",
            "kinova_description/robots/kinova.urdf",
            "baxter_description/urdf/baxter.urdf",
            // Gripper fingers that mimic, mirrored (multiplier -1), and a fixed joint with a
            // stray <mimic>.
            "talos_data/robots/talos_left_arm.urdf",
        ] {
            robots.push(share.join(r));
        }
        // Point masses (no rotational inertia) on 32 joints: some of its articulated-body
        // pivots came out negated in the generated code's sign folding, and the pivot check
        // refused every state (forward and inverse dynamics only: the whole C takes gcc long).
        // Its M is ill-conditioned (up to 3.8e8; Pinocchio's aba and its Cholesky of crba
        // differ by 7.2e-11): 1e-8 here (measured 1.1e-10 at these 30 states).
        only.push(share.join("icub_description/robots/icub.urdf"));
    } else {
        eprintln!("example-robot-data not found: the committed robots only");
    }
    let runs = robots
        .into_iter()
        .map(|r| (r, false))
        .chain(only.into_iter().map(|r| (r, true)));
    for (r, only) in runs {
        let o = Command::new(&py)
            .arg(root().join("benches/urdf_pinocchio.py"))
            .arg(&r)
            .args([
                "--states",
                "100",
                "--tol",
                "1e-10",
                "--unicycle",
                env!("CARGO_BIN_EXE_unicycle"),
            ])
            // argparse keeps the last of a repeated option.
            .args(if only {
                &["--only", "--states", "30", "--tol", "1e-8"][..]
            } else {
                &[][..]
            })
            .current_dir(root())
            .output()
            .unwrap();
        let out = String::from_utf8_lossy(&o.stdout);
        eprint!("{out}");
        assert!(
            o.status.success(),
            "{}: {out}{}",
            r.display(),
            String::from_utf8_lossy(&o.stderr)
        );
    }
}

/// Floating robots (`--base free`) against Pinocchio's free-flyer model, q and v in its own
/// layout (a position and quaternion first): M, C + G, aba, rnea, the momentum and the
/// task-space functions at random states with random unit quaternions — a committed robot
/// floated, and where example-robot-data is installed solo12, ANYmal C and the iris
/// quadrotor whole, TALOS (full: 50 joints, its mimic joints as their own) by forward and
/// inverse dynamics only.
#[test]
fn floating_urdf_robots_equal_pinocchios_free_flyer() {
    let Some(py) = pinocchio_python() else { return };
    // A pelvis with a massless link between two hinges and turning mimic joints (Pinocchio's
    // mimic model).
    let mut runs = vec![(
        root().join("examples/wheel-pendulum/models/hip_gripper.urdf"),
        false,
    )];
    let share = Command::new(&py)
        .args(["-c", "import os, sysconfig; print(os.path.join(sysconfig.get_paths()['purelib'], 'cmeel.prefix', 'share', 'example-robot-data', 'robots'))"])
        .output()
        .ok()
        .map(|o| PathBuf::from(String::from_utf8_lossy(&o.stdout).trim()));
    if let Some(share) = share.filter(|s| s.is_dir()) {
        for r in [
            "solo_description/robots/solo12.urdf",
            // A massless root carrying its welded links (one of semi-definite inertia).
            "anymal_c_simple_description/urdf/anymal.urdf",
            "iris_description/robots/iris.urdf",
        ] {
            runs.push((share.join(r), false));
        }
        runs.push((share.join("talos_data/robots/talos_full_v2.urdf"), true));
    }
    for (r, only) in runs {
        let o = Command::new(&py)
            .arg(root().join("benches/urdf_pinocchio.py"))
            .arg(&r)
            .args(["--base", "free", "--states", "60", "--tol", "1e-10"])
            .args(["--unicycle", env!("CARGO_BIN_EXE_unicycle")])
            // TALOS' grippers mimic, which Pinocchio 4.1 cannot build on a free flyer: each
            // joint its own there.
            .args(if only {
                &["--only", "--strip-mimic"][..]
            } else {
                &[][..]
            })
            .current_dir(root())
            .output()
            .unwrap();
        let out = String::from_utf8_lossy(&o.stdout);
        eprint!("{out}");
        assert!(
            o.status.success() && out.contains("random states against Pinocchio"),
            "{}: {out}{}",
            r.display(),
            String::from_utf8_lossy(&o.stderr)
        );
    }
}

/// Quarter turns are exact in the model language (`RotX(pi/2)`, `RotX(-pi/2)`, `RotX(pi)`):
/// a pendulum hinged in a frame turned by `RotX(pi/2) * RotZ(pi) * RotZ(-pi/2) * RotZ(-pi/2) *
/// RotX(-pi/2)` (the identity) moves as the plain one, and one turned by `RotZ(pi/2)` as one
/// turned by a parameter of that value.
#[test]
fn quarter_turns_are_exact() {
    let dir = scratch("quarter");
    let text = std::fs::read_to_string(root().join("cli/tests/data/double_pendulum.toml")).unwrap();
    let eig = |name: &str, body: String| -> Vec<(f64, f64)> {
        let f = dir.join(format!("{name}.toml"));
        std::fs::write(&f, body).unwrap();
        let out = dir.join(format!("{name}.json"));
        let o = unicycle(&[
            "linearize",
            f.to_str().unwrap(),
            "--format",
            "json",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(
            o.status.success(),
            "{name}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
        v["eigenvalues"]
            .as_array()
            .unwrap()
            .iter()
            .map(|p| (p[0].as_f64().unwrap(), p[1].as_f64().unwrap()))
            .collect()
    };
    let turned = |t: &str| {
        text.replace(
            "transform = \"RotY(b1)\"",
            &format!("transform = \"{t} * RotY(b1)\""),
        )
    };
    let plain = eig("plain", text.clone());
    let identity = eig(
        "identity",
        turned("RotX(pi/2) * RotZ(pi) * RotZ(-pi/2) * RotZ(-pi/2) * RotX(-pi/2)"),
    );
    let quarter = eig("quarter", turned("RotZ(pi/2)"));
    let param = eig(
        "param",
        turned("RotZ(h)").replace(
            "[parameters]",
            "[parameters]\nh = { value = 1.5707963267948966, doc = \"a quarter turn\" }",
        ),
    );
    let close = |a: &[(f64, f64)], b: &[(f64, f64)], tol: f64| {
        a.len() == b.len()
            && a.iter()
                .zip(b)
                .all(|(x, y)| (x.0 - y.0).abs() <= tol && (x.1 - y.1).abs() <= tol)
    };
    assert!(close(&plain, &identity, 1e-12), "{plain:?} vs {identity:?}");
    assert!(close(&quarter, &param, 1e-9), "{quarter:?} vs {param:?}");
    // Turned about Z the Y hinge becomes an X hinge: still a pendulum, the same frequencies.
    assert!(close(&plain, &quarter, 1e-9), "{plain:?} vs {quarter:?}");
}

/// `--animate` draws a URDF link's box, cylinder or sphere visual as itself, placed at the
/// visual's origin in the link's frame (a link without one as its inertia box about its centre
/// of mass): at the start (all coordinates zero) the upper arm's box is centred at the
/// shoulder's origin plus its rpy rotation applied to the visual's offset.
#[test]
fn urdf_visuals_are_drawn() {
    let dir = scratch("visuals");
    let page = dir.join("arm.html");
    let o = unicycle(&[
        "simulate",
        ARM,
        "--t-end",
        "0.1",
        "--dt",
        "0.01",
        "--out",
        dir.join("a.csv").to_str().unwrap(),
        "--animate",
        page.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let html = std::fs::read_to_string(&page).unwrap();
    let start = html.find("id=\"data\">").unwrap() + "id=\"data\">".len();
    let end = start + html[start..].find("</script>").unwrap();
    let data: serde_json::Value = serde_json::from_str(&html[start..end]).unwrap();
    let bodies = data["bodies"].as_array().unwrap();
    let kind = |name: &str| {
        let b = bodies.iter().find(|b| b["name"] == name).unwrap();
        b["solid"].clone()
    };
    assert_eq!(kind("upper")["kind"], "box");
    assert_eq!(kind("carriage")["kind"], "cylinder");
    assert_eq!(kind("carriage")["axis"], 0, "turned onto X");
    assert_eq!(kind("hand")["kind"], "sphere");
    assert_eq!(kind("motor")["kind"], "box", "no visual: its inertia box");
    // Rz(0.3) Ry(-0.2) Rx(0.1) applied to (0.15, 0, 0), plus (0, 0, 0.4).
    let (r, p, y) = (0.1f64, -0.2f64, 0.3f64);
    let col0 = [y.cos() * p.cos(), y.sin() * p.cos(), -p.sin()];
    let want = [0.15 * col0[0], 0.15 * col0[1], 0.4 + 0.15 * col0[2]];
    let _ = r;
    let k = bodies.iter().position(|b| b["name"] == "upper").unwrap();
    let pose = &data["poses"][0].as_array().unwrap()[12 * k..12 * k + 12];
    for i in 0..3 {
        let got = pose[9 + i].as_f64().unwrap();
        assert!(
            (got - want[i]).abs() < 1e-6,
            "upper's box centre {i}: {got} vs {}",
            want[i]
        );
    }
}

const IMPORT: &str = "examples/wheel-pendulum/models/unicycle_robot.toml";

/// A model file that imports a URDF (`urdf = "..."`) and adds a moving base and a rolling
/// wheel simulates like any model: no input acts and rolling does no work, so the energy
/// stays (RK4's error only); the contact point moves as the thesis' rolling constraints say
/// (`tests/tests/urdf_import.rs` compares its accelerations with the thesis model's).
#[test]
fn a_model_file_imports_a_urdf_and_adds_a_rolling_wheel() {
    let dir = scratch("import");
    let csv = dir.join("s.csv");
    let o = unicycle(&[
        "simulate",
        IMPORT,
        "--init",
        "theta=0.1",
        "--init",
        "wheel_joint_dot=5",
        "--init",
        "phi_dot=0.5",
        "--t-end",
        "1",
        "--dt",
        "0.001",
        "--out",
        csv.to_str().unwrap(),
    ]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{e}");
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |n: &str| head.iter().position(|h| *h == n).unwrap();
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    let e0 = rows[0][col("energy")];
    let drift = rows
        .iter()
        .map(|r| (r[col("energy")] - e0).abs())
        .fold(0.0, f64::max);
    assert!(drift < 1e-6 * e0.abs(), "energy drift {drift:e} of {e0}");
    // x' = R cos(phi) psi', psi' = beta' + wheel_joint' (R = 0.25).
    let mut rolling = 0.0f64;
    for r in &rows {
        let dpsi = r[col("beta_dot")] + r[col("wheel_joint_dot")];
        let phi = r[col("phi")];
        rolling = rolling
            .max((r[col("x_dot")] - 0.25 * phi.cos() * dpsi).abs())
            .max((r[col("y_dot")] - 0.25 * phi.sin() * dpsi).abs());
    }
    // The speeds are integrated (RK4 at 1 ms): the constraints hold to the step's error.
    assert!(rolling < 1e-7, "rolling {rolling:e}");
    // It moved: the lean grew from 0.1 and the heading turned.
    let last = rows.last().unwrap();
    assert!((last[col("theta")] - 0.1).abs() > 0.05 && last[col("phi")].abs() > 0.5);
}

/// A bad importing file, or a bad URDF under it: each refused naming the file and line it
/// is in; a URDF outside the model file's folder is not read.
#[test]
fn bad_imports_name_the_file_and_line() {
    let dir = scratch("bad_import");
    let models = root().join("examples/wheel-pendulum/models");
    let toml = std::fs::read_to_string(models.join("unicycle_robot.toml")).unwrap();
    let urdf = std::fs::read_to_string(models.join("unicycle_robot.urdf")).unwrap();
    std::fs::write(dir.join("unicycle_robot.urdf"), &urdf).unwrap();
    std::fs::write(dir.join("robot.txt"), &urdf).unwrap();
    let outside = scratch("bad_import_outside");
    std::fs::write(outside.join("secret.urdf"), &urdf).unwrap();
    #[cfg(unix)]
    std::os::unix::fs::symlink(outside.join("secret.urdf"), dir.join("link.urdf")).unwrap();
    let line_of =
        |text: &str, needle: &str| text[..text.find(needle).unwrap()].matches('\n').count() + 1;
    let key = "urdf = \"unicycle_robot.urdf\"";
    let mut cases: Vec<(&str, String, Option<String>, &str, &str)> = vec![
        (
            "parent folder",
            toml.replace(key, "urdf = \"../x/unicycle_robot.urdf\""),
            None,
            "urdf = ",
            "without '..' or a leading '/'",
        ),
        (
            "absolute",
            toml.replace(
                key,
                &format!("urdf = \"{}\"", outside.join("secret.urdf").display()),
            ),
            None,
            "urdf = ",
            "without '..' or a leading '/'",
        ),
        (
            "not urdf",
            toml.replace(key, "urdf = \"robot.txt\""),
            None,
            "urdf = ",
            "not a .urdf file",
        ),
        (
            "missing",
            toml.replace(key, "urdf = \"nothing.urdf\""),
            None,
            "urdf = ",
            "nothing.urdf",
        ),
        (
            "unknown base",
            toml.replace("base = \"axle\"", "base = \"chassis\""),
            None,
            "base = ",
            "base 'chassis' is not a frame of this file",
        ),
        (
            "unknown symbol",
            toml.replace("radius = \"R\"", "radius = \"Rw\""),
            None,
            "radius = ",
            "Rw",
        ),
        (
            "unknown key",
            toml.replace("[[wheels]]", "spokes = 3\n\n[[wheels]]"),
            None,
            "spokes",
            "unknown field `spokes`",
        ),
        (
            "load on no body",
            toml.clone()
                + "\n[[loads]]\nbody = \"disk\"\ntorque = [\"0\", \"0\", \"0\"]\n"
                + "\n[[loads]]\nbody = \"rim\"\nforce = [\"0\", \"0\", \"0\"]\n",
            None,
            "body = \"rim\"",
            "load on 'rim', which is no body",
        ),
        (
            "massless root",
            toml.clone(),
            Some({
                // The frame's <inertial> removed: nothing carries the joints on it.
                let open = urdf.find("<inertial>").unwrap();
                let close = open + urdf[open..].find("</inertial>").unwrap() + "</inertial>".len();
                format!("{}{}", &urdf[..open], &urdf[close..])
            }),
            "<joint name=\"disk_joint\"",
            "joint 'disk_joint' hangs from the root link 'frame', which has no <inertial> and rides on frame 'axle'",
        ),
        (
            "bad urdf",
            toml.clone(),
            Some(urdf.replace("<axis xyz=\"1 0 0\"/>", "<axis xyz=\"1 0 1\"/>")),
            "<axis xyz=\"1 0 1\"/>",
            "joint 'disk_joint': axis (1 0 1) is not a unit vector",
        ),
    ];
    #[cfg(unix)]
    cases.push((
        "symlink out",
        toml.replace(key, "urdf = \"link.urdf\""),
        None,
        "urdf = ",
        "a symbolic link leads outside this file's folder",
    ));
    for (what, text, robot, at, message) in cases {
        let file = dir.join(format!("{}.toml", what.replace(' ', "_")));
        std::fs::write(&file, &text).unwrap();
        // A broken URDF is its own file, beside its importer.
        let (shown, line) = match &robot {
            Some(r) => {
                let u = dir.join(format!("{}.urdf", what.replace(' ', "_")));
                std::fs::write(&u, r).unwrap();
                std::fs::write(
                    &file,
                    text.replace(
                        "unicycle_robot.urdf",
                        u.file_name().unwrap().to_str().unwrap(),
                    ),
                )
                .unwrap();
                (u, line_of(r, at))
            }
            None => (file.clone(), line_of(&text, at)),
        };
        let out = dir.join(format!("out_{}", what.replace(' ', "_")));
        let o = unicycle(&[
            "derive",
            file.to_str().unwrap(),
            "--emit",
            "c",
            "--out",
            out.to_str().unwrap(),
        ]);
        let e = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success() && e.contains(message), "{what}: {e}");
        assert!(
            e.contains(&format!("{}:{line}:", shown.display())),
            "{what}: names {}:{line}: {e}",
            shown.display()
        );
        assert!(!out.exists(), "{what}: nothing written");
        assert!(!e.contains("<robot"), "{what}: the URDF is not quoted: {e}");
    }
}

/// What real files carry that is no part of the dynamics changes nothing: an empty material
/// `<texture />` (urdfdom takes it; iCub's and Romeo's files have them) and moments and
/// products of inertia written as roundoff of zero (iCub's `-5.42101e-20`, `1.35525e-20`).
/// The generated C is the committed arm's, byte for byte, but for the file name it names.
#[test]
fn empty_textures_and_roundoff_inertias_change_nothing() {
    let dir = scratch("roundoff");
    let arm = std::fs::read_to_string(root().join(ARM)).unwrap();
    let noisy = arm
        .replacen(
            "<geometry><box size=\"0.3 0.04 0.04\"/></geometry>",
            "<geometry><box size=\"0.3 0.04 0.04\"/></geometry>\n      <material name=\"grey\"><color rgba=\"0.5 0.5 0.5 1\"/><texture /></material>",
            1,
        )
        .replacen(
            "<inertia ixx=\"0.001\" ixy=\"0\" ixz=\"0\"",
            "<inertia ixx=\"0.001\" ixy=\"-5.42101e-20\" ixz=\"1.35525e-20\"",
            1,
        );
    assert_ne!(noisy, arm);
    let (plain, odd) = (
        dir.join("tilted_arm.urdf"),
        dir.join("odd").join("tilted_arm.urdf"),
    );
    std::fs::create_dir_all(odd.parent().unwrap()).unwrap();
    std::fs::write(&plain, &arm).unwrap();
    std::fs::write(&odd, &noisy).unwrap();
    let c = |file: &Path, out: &str| {
        let out = dir.join(out);
        let o = unicycle(&[
            "derive",
            file.to_str().unwrap(),
            "--emit",
            "c",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        std::fs::read_to_string(out.join("c/tilted_arm.c"))
            .unwrap()
            .replace(file.to_str().unwrap(), "FILE")
    };
    assert!(c(&plain, "a") == c(&odd, "b"), "the generated C differs");
}

/// Two rolling wheels on one axle (a differential drive from its URDF) say the same
/// no-sideslip constraint twice: the dependent row is dropped and the robot derives; a file
/// that names four dependent speeds is told that three of the four constraints are
/// independent, with nothing written.
#[test]
fn dependent_wheel_constraints_drop_the_dependent_row() {
    let dir = scratch("diff_drive");
    let out = dir.join("out");
    let o = unicycle(&[
        "derive",
        "cli/tests/data/diff_drive/diff_drive.toml",
        "--emit",
        "c",
        "--out",
        out.to_str().unwrap(),
    ]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{e}");
    let h = std::fs::read_to_string(out.join("c/diff_drive.h")).unwrap();
    assert!(h.contains("#define DIFF_DRIVE_NCONSTRAINTS 3"), "{h}");
    let text = std::fs::read_to_string(root().join("cli/tests/data/diff_drive/diff_drive.toml"))
        .unwrap()
        .replace(
            "dependent_speeds = [\"x\", \"y\", \"yaw\"]",
            "dependent_speeds = [\"x\", \"y\", \"yaw\", \"right\"]",
        );
    // Beside its URDF, in the scratch folder (the URDF is read from the file's folder).
    std::fs::copy(
        root().join("cli/tests/data/diff_drive/diff_drive.urdf"),
        dir.join("diff_drive.urdf"),
    )
    .unwrap();
    let four = dir.join("four_speeds.toml");
    std::fs::write(&four, text).unwrap();
    let out4 = dir.join("out4");
    let o = unicycle(&[
        "derive",
        four.to_str().unwrap(),
        "--emit",
        "c",
        "--out",
        out4.to_str().unwrap(),
    ]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "{e}");
    assert!(
        e.contains("the wheels' 4 velocity constraints of which 3 independent"),
        "{e}"
    );
    assert!(!out4.exists(), "nothing written");
}

/// A 9-joint tree (trunk and two branches, tilted axes, sliders, a damper) takes its forward
/// dynamics from the articulated-body algorithm, in the C (said in its docs; `--only` prints
/// that function alone) and in the CLI's interpreted path, which keeps the power balance: at
/// zero torque the energy falls by the damper's work, `E(t) − E(0) = −∫ c u₄² dt` (c = 0.3 N m s
/// on `j04`), to 1e-5 of that work over 1 s of RK4.
#[test]
fn a_tree_moves_by_the_articulated_body_algorithm() {
    let tree = "examples/wheel-pendulum/models/branched_arm.urdf";
    let dir = scratch("aba");
    let out = dir.join("eq");
    let o = unicycle(&[
        "derive",
        tree,
        "--emit",
        "c",
        "--only",
        "forward_dynamics",
        "--out",
        out.to_str().unwrap(),
    ]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{e}");
    assert!(
        e.contains("the articulated-body algorithm's accelerations satisfy"),
        "{e}"
    );
    let c = std::fs::read_to_string(out.join("c/branched_arm.c")).unwrap();
    let h = std::fs::read_to_string(out.join("c/branched_arm.h")).unwrap();
    assert!(h.contains("By the articulated-body algorithm:"), "{h}");
    assert!(
        c.contains("branched_arm_forward_dynamics(") && !c.contains("branched_arm_mass_matrix(")
    );
    // The same selection in Rust: the methods asked for (and what they are built from), no
    // trait (which needs every function).
    let o = unicycle(&[
        "derive",
        tree,
        "--emit",
        "rust",
        "--only",
        "forward_dynamics",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let rs = std::fs::read_to_string(out.join("rust/branched_arm.rs")).unwrap();
    assert!(
        rs.contains("pub fn forward_dynamics(")
            && !rs.contains("pub fn mass_matrix(")
            && !rs.contains("Dynamics<DOF, INPUTS> for Model"),
        "{rs}"
    );
    let o = unicycle(&[
        "derive",
        tree,
        "--emit",
        "c",
        "--only",
        "mass_matrx",
        "--out",
        out.to_str().unwrap(),
    ]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success()
            && e.contains("unknown generated function 'mass_matrx' (known: mass_matrix, "),
        "{e}"
    );

    let csv = dir.join("s.csv");
    let o = unicycle(&[
        "simulate",
        tree,
        "--init",
        "j02=0.4",
        "--init",
        "j04=0.3",
        "--t-end",
        "1",
        "--dt",
        "0.001",
        "--out",
        csv.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| head.iter().position(|h| *h == name).unwrap();
    let (t, u4, energy) = (col("t"), col("j04_dot"), col("energy"));
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    let (mut work, mut worst) = (0.0, 0.0f64);
    for k in 1..rows.len() {
        let dt = rows[k][t] - rows[k - 1][t];
        work += 0.5 * dt * 0.3 * (rows[k][u4].powi(2) + rows[k - 1][u4].powi(2));
        worst = worst.max((rows[k][energy] - rows[0][energy] + work).abs());
    }
    eprintln!("damper's work {work:.4} J, worst power-balance residual {worst:.1e} J");
    assert!(work > 0.1 && worst < 1e-5 * work, "{worst:e} of {work}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// The articulated-body algorithm in MATLAB/Octave: `branched_arm_forward_dynamics` (its docs
/// say which algorithm) satisfies `M u̇ + C + G = Q` of the mass-matrix functions at 50 random
/// states to 1e-12 of the largest term, and a NaN raises `branched_arm:nonFinite`.
#[test]
fn the_articulated_body_algorithm_in_octave_satisfies_the_rows() {
    let found = Command::new("octave")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success());
    if !found {
        assert!(
            std::env::var_os("UNICYCLE_REQUIRE_OCTAVE").is_none_or(|v| v != "1"),
            "octave is required (UNICYCLE_REQUIRE_OCTAVE=1) but not found"
        );
        eprintln!("octave not found: test skipped");
        return;
    }
    let dir = scratch("aba-octave");
    let out = dir.join("eq");
    let only = "forward_dynamics,mass_matrix,coriolis,gravity,generalized_forces";
    let tree = "examples/wheel-pendulum/models/branched_arm.urdf";
    let o = unicycle(&[
        "derive",
        tree,
        "--emit",
        "matlab",
        "--only",
        only,
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let m = out.join("matlab/branched_arm");
    let fd = std::fs::read_to_string(m.join("branched_arm_forward_dynamics.m")).unwrap();
    assert!(
        fd.contains("(articulated-body algorithm)")
            && fd.contains("By the articulated-body algorithm:"),
        "{fd}"
    );
    let script = format!(
        r#"addpath('{dir}');
p = branched_arm_default_params();
rand('seed', 3);
worst = 0;
for k = 1:50
  q = 3 * rand(9, 1) - 1.5; u = 4 * rand(9, 1) - 2; tau = 6 * rand(9, 1) - 3;
  a = branched_arm_forward_dynamics(p, q, u, tau);
  M = branched_arm_mass_matrix(p, q);
  c = branched_arm_coriolis(p, q, u); g = branched_arm_gravity(p, q);
  Q = branched_arm_generalized_forces(p, q, tau);
  r = M * a + c + g - Q;
  worst = max(worst, max(abs(r)) / max([abs(M * a); abs(c); abs(g); abs(Q)]));
end
printf('worst %g\n', worst);
try
  branched_arm_forward_dynamics(p, [NaN; zeros(8, 1)], zeros(9, 1), zeros(9, 1));
  disp('no error');
catch err
  disp(err.identifier);
end
"#,
        dir = m.display()
    );
    let o = Command::new("octave")
        .args(["--no-gui", "--norc", "--silent", "--eval", &script])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "octave: {stdout}\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    eprint!("{stdout}");
    let worst: f64 = stdout
        .lines()
        .find_map(|l| l.strip_prefix("worst "))
        .and_then(|w| w.trim().parse().ok())
        .unwrap_or(f64::NAN);
    assert!(worst < 1e-12, "{stdout}");
    assert!(stdout.contains("branched_arm:nonFinite"), "{stdout}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// An 8-link spatial chain 27 m from the ground's origin, its distal links light (50 g,
/// 10⁻⁵ kg m²): the generated articulated-body algorithm equals the mass-matrix route —
/// `M` and `C + G` from the generated inverse dynamics (the recursive Newton–Euler
/// algorithm, accurate wherever it runs), solved by a Cholesky factorization in the driver —
/// to 1e-11 relative at 50 random states (measured 6.4e-13). Worked about the ground's
/// origin, as the first version did, the recursion's pivots lost digits to the lever arms'
/// `m |p|²`: 2.2e-10 here, which fails.
#[test]
fn the_articulated_body_algorithm_keeps_its_digits_far_from_the_origin() {
    let dir = scratch("aba-far");
    let n = 8;
    let mut urdf = String::from(
        "<?xml version=\"1.0\"?>\n<robot name=\"far_chain\">\n  <link name=\"base\"/>\n",
    );
    for k in 1..=n {
        let parent = if k == 1 {
            "base".to_string()
        } else {
            format!("l{}", k - 1)
        };
        let origin = if k == 1 {
            "25 -10 3".to_string()
        } else {
            format!("0.0{} 0.01 0.3", k % 3)
        };
        let axis = ["1 0 0", "0 1 0", "0 0 1"][(k - 1) % 3];
        let (mass, inertia) = if k <= 3 {
            (2.0 - 0.3 * k as f64, 0.02)
        } else {
            (0.05, 1e-5)
        };
        urdf.push_str(&format!(
            "  <link name=\"l{k}\">\n    <inertial>\n      <origin xyz=\"0.01 -0.02 0.12\"/>\n      <mass value=\"{mass}\"/>\n      <inertia ixx=\"{inertia}\" ixy=\"0\" ixz=\"0\" iyy=\"{}\" iyz=\"0\" izz=\"{}\"/>\n    </inertial>\n  </link>\n  <joint name=\"j{k}\" type=\"revolute\">\n    <parent link=\"{parent}\"/>\n    <child link=\"l{k}\"/>\n    <origin xyz=\"{origin}\"/>\n    <axis xyz=\"{axis}\"/>\n    <limit lower=\"-3\" upper=\"3\" effort=\"10\" velocity=\"10\"/>\n  </joint>\n",
            1.3 * inertia,
            0.7 * inertia
        ));
    }
    urdf.push_str("</robot>\n");
    let file = dir.join("far_chain.urdf");
    std::fs::write(&file, urdf).unwrap();
    let out = dir.join("eq");
    let o = unicycle(&[
        "derive",
        file.to_str().unwrap(),
        "--emit",
        "c",
        "--only",
        "forward_dynamics,inverse_dynamics",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let h = std::fs::read_to_string(out.join("c/far_chain.h")).unwrap();
    assert!(h.contains("By the articulated-body algorithm:"), "{h}");
    let driver = r#"
#include <math.h>
#include <stdio.h>
#include "far_chain.h"
enum { N = FAR_CHAIN_DOF };
static unsigned long long s = 12345;
static double rnd(void) { s = s * 6364136223846793005ULL + 1442695040888963407ULL; return (double)(s >> 11) / 9007199254740992.0 * 2.0 - 1.0; }
int main(void) {
    double p[FAR_CHAIN_NPARAMS], q[N], u[N], tau[N + 1], a[N], z[N] = {0}, e[N] = {0};
    double g[N], cg[N], col[N], m[N][N], l[N][N], x[N], worst = 0;
    far_chain_model mo;
    int i, j, k, t;
    far_chain_default_params(p);
    if (far_chain_init(&mo, p)) return 2;
    for (t = 0; t < 50; ++t) {
        for (i = 0; i < N; ++i) { q[i] = 3 * rnd(); u[i] = 2 * rnd(); tau[i] = rnd(); }
        if (far_chain_forward_dynamics(&mo, q, u, tau, a)) return 3;
        far_chain_inverse_dynamics(&mo, q, z, z, g);
        far_chain_inverse_dynamics(&mo, q, u, z, cg);
        for (j = 0; j < N; ++j) {
            e[j] = 1; far_chain_inverse_dynamics(&mo, q, z, e, col); e[j] = 0;
            for (i = 0; i < N; ++i) m[i][j] = col[i] - g[i];
        }
        for (j = 0; j < N; ++j) for (i = j; i < N; ++i) {
            double v = 0.5 * (m[i][j] + m[j][i]);
            for (k = 0; k < j; ++k) v -= l[i][k] * l[j][k];
            l[i][j] = i == j ? sqrt(v) : v / l[j][j];
        }
        for (i = 0; i < N; ++i) { x[i] = tau[i] - cg[i]; for (k = 0; k < i; ++k) x[i] -= l[i][k] * x[k]; x[i] /= l[i][i]; }
        for (i = N - 1; i >= 0; --i) { for (k = i + 1; k < N; ++k) x[i] -= l[k][i] * x[k]; x[i] /= l[i][i]; }
        { double big = 0, d = 0; for (i = 0; i < N; ++i) { if (fabs(x[i]) > big) big = fabs(x[i]); if (fabs(a[i] - x[i]) > d) d = fabs(a[i] - x[i]); } if (d / big > worst) worst = d / big; }
    }
    printf("%.3e\n", worst);
    return 0;
}
"#;
    let c = out.join("c");
    std::fs::write(c.join("driver.c"), driver).unwrap();
    let exe = dir.join("driver");
    let cc = Command::new("gcc")
        .args(["-std=c99", "-O2", "-I"])
        .arg(&c)
        .arg(c.join("driver.c"))
        .arg(c.join("far_chain.c"))
        .args(["-lm", "-o"])
        .arg(&exe)
        .output()
        .expect("gcc runs");
    assert!(
        cc.status.success(),
        "{}",
        String::from_utf8_lossy(&cc.stderr)
    );
    let run = Command::new(&exe).output().unwrap();
    assert!(run.status.success(), "driver exit {:?}", run.status);
    let worst: f64 = String::from_utf8_lossy(&run.stdout).trim().parse().unwrap();
    eprintln!("far chain: articulated-body algorithm against Cholesky of M: {worst:.1e}");
    assert!(worst < 1e-11, "{worst:e}");
    let _ = std::fs::remove_dir_all(&dir);
}
