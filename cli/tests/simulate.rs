//! `unicycle simulate`: the CSV and plot, bad requests by name, a fall that stops with its
//! reason, model files that are not compiled in (interpreted) against the compiled models.

mod common;

use common::run::*;
#[allow(unused_imports)]
use std::path::{Path, PathBuf};
#[allow(unused_imports)]
use std::process::Command;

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

/// The cart-pole's LQR regulates every state it can move, the cart's position among them
/// (cyclic: no force depends on it, but the push moves its speed), prints its gain, and holds
/// the cart within 1 cm of its start after 60 s; the unicycle's says what it leaves out.
#[test]
fn the_lqr_regulates_what_it_can_and_says_what_it_leaves_out() {
    let dir = scratch("lqr-cart");
    let csv = dir.join("cp.csv");
    let o = unicycle(&[
        "simulate",
        "cli/tests/data/cart_pole.toml",
        "--init",
        "th=0.1",
        "--t-end",
        "60",
        "--dt",
        "0.002",
        "--controller",
        "lqr",
        "--out",
        csv.to_str().unwrap(),
    ]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{e}");
    assert!(e.contains("LQR on s, th, s_dot, th_dot"), "{e}");
    assert!(e.contains("LQR gain") && !e.contains("leaves out"), "{e}");
    let (header, rows) = csv_rows(&csv);
    assert_eq!(header[1], "s");
    let last = rows.last().unwrap();
    assert_eq!(last[0], 60.0);
    eprintln!("cart after 60 s under LQR: s = {:e} m", last[1]);
    assert!(last[1].abs() < 0.01, "the cart drifted to {} m", last[1]);
    // A 0.1 s run of `model` with `extra` arguments.
    let short = |model: &str, extra: &[&str]| {
        let out = dir.join("short.csv");
        let mut args = vec!["simulate", model, "--t-end", "0.1", "--dt", "0.01"];
        args.extend(extra);
        args.extend(["--out", out.to_str().unwrap()]);
        let o = unicycle(&args);
        (
            o.status.code(),
            String::from_utf8_lossy(&o.stderr).into_owned(),
        )
    };
    // The unicycle: its rotors' angles and the neutral heading are left out, each said why.
    let (code, e) = short("unicycle", &["--init", "theta=0.05", "--controller", "lqr"]);
    assert_eq!(code, Some(0), "{e}");
    assert!(
        e.contains("LQR leaves out psi: a rotor's spin angle"),
        "{e}"
    );
    assert!(e.contains("LQR leaves out phi: cyclic"), "{e}");
    // Weights: a named state is regulated; misnamed ones and weights without an LQR are refused.
    let cart = "cli/tests/data/cart_pole.toml";
    let (code, e) = short(cart, &["--controller", "lqr", "--q-weight", "s=0"]);
    assert_eq!(code, Some(0), "{e}");
    assert!(e.contains("LQR leaves out s: weight 0 given"), "{e}");
    for (args, says) in [
        (
            vec!["--controller", "lqr", "--q-weight", "z=1"],
            "not a state",
        ),
        (
            vec!["--controller", "lqr", "--r-weight", "G=1"],
            "not an input",
        ),
        (vec!["--q-weight", "s=1"], "add --controller lqr"),
        (vec!["--input", "G=1"], "'G' is not an input"),
    ] {
        let (code, e) = short(cart, &args);
        assert_eq!(code, Some(1), "{e}");
        assert!(e.contains(says), "{says}: {e}");
    }
}

/// `--input` (constant) and `--inputs` (a time series) push the cart-pole: the change of its
/// horizontal momentum `(mc + mp) s_dot + mp l cos(th) th_dot` equals the impulse of the push
/// (the rail is frictionless and gravity vertical).
#[test]
fn inputs_given_push_with_their_impulse() {
    let dir = scratch("inputs");
    let (mc, mp, l) = (1.0, 0.1, 0.5);
    let momentum = |r: &[f64]| (mc + mp) * r[3] + mp * l * r[2].cos() * r[4];
    let series = dir.join("push.csv");
    // 0 N at t = 0 rising to 2 N at t = 1, then held: impulse 1 + 2 (T - 1).
    std::fs::write(&series, "t,F\n0,0\n1,2\n").unwrap();
    for (args, impulse) in [
        (vec!["--input", "F=0.5"], 0.5 * 3.0),
        (vec!["--inputs", series.to_str().unwrap()], 1.0 + 2.0 * 2.0),
    ] {
        let csv = dir.join("p.csv");
        let mut all = vec![
            "simulate",
            "cli/tests/data/cart_pole.toml",
            "--init",
            "th=0.3",
            "--t-end",
            "3",
            "--dt",
            "0.001",
            "--out",
            csv.to_str().unwrap(),
        ];
        all.extend(args.iter().copied());
        let o = unicycle(&all);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let (header, rows) = csv_rows(&csv);
        assert_eq!(header[..5], ["t", "s", "th", "s_dot", "th_dot"]);
        let got = momentum(rows.last().unwrap()) - momentum(&rows[0]);
        assert!(
            (got - impulse).abs() < 1e-6,
            "{args:?}: {got} against {impulse}"
        );
    }
    // A bad series names its file and line.
    std::fs::write(&series, "t,F\n0,0\n0,1\n").unwrap();
    let o = unicycle(&[
        "simulate",
        "cli/tests/data/cart_pole.toml",
        "--t-end",
        "1",
        "--dt",
        "0.01",
        "--inputs",
        series.to_str().unwrap(),
        "--out",
        dir.join("q.csv").to_str().unwrap(),
    ]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(e.contains("push.csv:3: time 0 does not increase"), "{e}");
}
