//! `unicycle linearize`: A, B and eigenvalues, and the bicycle on its constraint manifold.

mod common;

use common::run::*;
#[allow(unused_imports)]
use std::path::{Path, PathBuf};
#[allow(unused_imports)]
use std::process::Command;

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
