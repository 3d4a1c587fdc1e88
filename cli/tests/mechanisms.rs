//! Model constructs through the whole command line (derive, emit, simulate, linearize), each
//! against a closed form or a physical law: wheels and rails, mirrored rotations, coordinates as
//! code, carts, forces, fixed bases, minimal files, springs and dampers, sliders, joint kinds.

mod common;

use common::run::*;
#[allow(unused_imports)]
use std::path::{Path, PathBuf};
#[allow(unused_imports)]
use std::process::Command;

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
    // On the ground of a fixed base: the bare pendulum's joint written at the bob (whose
    // Newton–Euler then took moments about a moving point) is named, not derived.
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/bare_pendulum.toml"
    ))
    .unwrap()
    .replace("at = \"pivot\"", "at = \"bob\"");
    let file = dir.join("bob.toml");
    std::fs::write(&file, text).unwrap();
    let o = unicycle(&[
        "derive",
        file.to_str().unwrap(),
        "--out",
        dir.join("o").to_str().unwrap(),
    ]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(
        e.contains("bob.toml:")
            && e.contains("joint 'pivot'")
            && e.contains("moves relative to the ground"),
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
