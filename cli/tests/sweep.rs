//! `unicycle sweep` against published and closed-form stability boundaries:
//! - the Whipple bicycle's self-stable window: weave speed 4.29238253634111 m/s and capsize
//!   speed 6.02426201538837 m/s (Meijaard, Papadopoulos, Ruina & Schwab 2007, Table 2's
//!   benchmark; speed v = rR · rear_wheel_dot with rR = 0.3 m), also for a copy of the model
//!   file (derived in-process, linearized on its constraint manifold);
//! - the upright rolling wheel's critical spin, Routh's `Ω_c² = m g R I_w3 / (I_w2 (mR² + I_w2))`;
//! - the SVG renders (valid XML with the marked crossings), CSV and text forms, bad input.

use std::process::Output;

mod common;

use common::run::{scratch, unicycle};

fn json(out: &Output, file: &std::path::Path) -> serde_json::Value {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_str(&std::fs::read_to_string(file).unwrap()).unwrap()
}

/// The crossings of a sweep's JSON: `(value, kind)`.
fn crossings(v: &serde_json::Value) -> Vec<(f64, String)> {
    v["crossings"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| {
            (
                c["value"].as_f64().unwrap(),
                c["kind"].as_str().unwrap().to_string(),
            )
        })
        .collect()
}

const WEAVE: f64 = 4.29238253634111;
const CAPSIZE: f64 = 6.02426201538837;
const RR: f64 = 0.3;

fn check_bicycle(v: &serde_json::Value) {
    let c = crossings(v);
    assert_eq!(c.len(), 2, "{c:?}");
    let (weave, capsize) = (c[0].0 * RR, c[1].0 * RR);
    eprintln!("weave {weave:.14} m/s (paper {WEAVE}), capsize {capsize:.14} m/s (paper {CAPSIZE})");
    assert_eq!(c[0].1, "oscillatory");
    assert_eq!(c[1].1, "real");
    assert!((weave - WEAVE).abs() < 1e-12 * WEAVE, "weave {weave}");
    assert!(
        (capsize - CAPSIZE).abs() < 1e-12 * CAPSIZE,
        "capsize {capsize}"
    );
    let stable = v["stable"].as_array().unwrap();
    assert_eq!(stable.len(), 1);
    assert_eq!(stable[0][0].as_f64().unwrap(), c[0].0);
    assert_eq!(stable[0][1].as_f64().unwrap(), c[1].0);
    // The weave's frequency at the boundary, and the ignorable coordinates named once.
    assert!(v["crossings"][0]["frequency"].as_f64().unwrap() > 1.0);
    let zeros: Vec<&str> = v["structural_zeros"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s.as_str().unwrap())
        .collect();
    assert!(
        zeros.contains(&"yaw") && zeros.contains(&"rear_wheel"),
        "{zeros:?}"
    );
    // Four eigenvalues remain (lean, steer and their rates), as in the paper.
    assert_eq!(v["eigenvalues"][0].as_array().unwrap().len(), 4);
}

#[test]
fn bicycle_self_stable_window_is_the_papers() {
    let dir = scratch("bicycle");
    let (out, svg) = (dir.join("w.json"), dir.join("w.svg"));
    let o = unicycle(&[
        "sweep",
        "whipple",
        "--vary",
        "rear_wheel_dot=0:33.3333333333",
        "--steps",
        "41",
        "--format",
        "json",
        "--out",
        out.to_str().unwrap(),
        "--plot",
        svg.to_str().unwrap(),
    ]);
    let v = json(&o, &out);
    check_bicycle(&v);
    let s = std::fs::read_to_string(&svg).unwrap();
    assert!(s.starts_with("<svg") && s.trim_end().ends_with("</svg>"));
    assert!(s.contains("oscillatory 14.307942") && s.contains("real 20.080873"));
    assert!(s.contains("structural: yaw"));
}

#[test]
fn a_copied_bicycle_file_sweeps_like_the_compiled_one() {
    let dir = scratch("copy");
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
    let out = dir.join("w.json");
    let o = unicycle(&[
        "sweep",
        file.to_str().unwrap(),
        "--vary",
        "rear_wheel_dot=0:33.3333333333",
        "--steps",
        "21",
        "--format",
        "json",
        "--out",
        out.to_str().unwrap(),
    ]);
    check_bicycle(&json(&o, &out));
}

#[test]
fn wheel_critical_spin_is_rouths() {
    let dir = scratch("wheel");
    let out = dir.join("w.json");
    let o = unicycle(&[
        "sweep",
        "wheel",
        "--vary",
        "psi_dot=0.5:20",
        "--steps",
        "40",
        "--format",
        "json",
        "--out",
        out.to_str().unwrap(),
    ]);
    let v = json(&o, &out);
    // The bundled wheel's defaults (models/wheel.toml).
    let p = unicycle_dynamics::wheel::Params::default();
    let mr2 = p.m * p.r * p.r;
    let crit = (p.m * p.g * p.r * p.iw3 / (p.iw2 * (mr2 + p.iw2))).sqrt();
    let c = crossings(&v);
    assert_eq!(c.len(), 1, "{c:?}");
    eprintln!("critical spin {:.15} rad/s, Routh {crit:.15}", c[0].0);
    assert_eq!(c[0].1, "real");
    assert!((c[0].0 - crit).abs() < 1e-12 * crit, "{} vs {crit}", c[0].0);
    assert_eq!(v["crossings"][0]["unstable_below"], 1);
    assert_eq!(v["crossings"][0]["unstable_above"], 0);
}

#[test]
fn varying_a_parameter_moves_the_boundary_as_the_closed_form_says() {
    // The critical spin against the wheel's radius at a fixed spin: Ω_c(R) = Ω crosses where
    // m g R I_w3 = Ω² I_w2 (m R² + I_w2), a quadratic in R.
    let p = unicycle_dynamics::wheel::Params::default();
    // Two real roots need Ω⁴ < m g² I_w3² / (4 I_w2³).
    let omega = 0.8 * (p.m * p.g * p.g * p.iw3 * p.iw3 / (4.0 * p.iw2.powi(3))).powf(0.25);
    let (a, b, c) = (
        omega * omega * p.iw2 * p.m,
        -p.m * p.g * p.iw3,
        omega * omega * p.iw2 * p.iw2,
    );
    let disc = (b * b - 4.0 * a * c).sqrt();
    let roots = [(-b - disc) / (2.0 * a), (-b + disc) / (2.0 * a)];
    let dir = scratch("param");
    let out = dir.join("r.json");
    let at = format!("psi_dot={omega}");
    let range = format!("R={}:{}", 0.5 * roots[0], 1.5 * roots[1]);
    let o = unicycle(&[
        "sweep",
        "wheel",
        "--vary",
        &range,
        "--at",
        &at,
        "--steps",
        "30",
        "--format",
        "json",
        "--out",
        out.to_str().unwrap(),
    ]);
    let v = json(&o, &out);
    let found = crossings(&v);
    eprintln!("radius boundaries {found:?}, closed form {roots:?}");
    assert_eq!(found.len(), 2, "{found:?}");
    for ((r, _), want) in found.iter().zip(roots) {
        assert!((r - want).abs() < 1e-11 * want, "{r} vs {want}");
    }
    let stable = v["stable"].as_array().unwrap();
    assert_eq!(stable.len(), 2, "{stable:?}");
}

#[test]
fn text_and_csv_forms() {
    let o = unicycle(&["sweep", "wheel", "--vary", "psi_dot=0:10", "--steps", "11"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let t = String::from_utf8_lossy(&o.stdout);
    assert!(t.contains("a real eigenvalue through zero"), "{t}");
    assert!(t.contains("stable for psi_dot from 3.6409"), "{t}");
    let dir = scratch("csv");
    let out = dir.join("w.csv");
    let o = unicycle(&[
        "sweep",
        "wheel",
        "--vary",
        "psi_dot=0:10",
        "--steps",
        "11",
        "--format",
        "csv",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success());
    let csv = std::fs::read_to_string(&out).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 12);
    assert!(lines[0].starts_with("psi_dot,unstable,re0,im0"));
    assert!(lines[1].starts_with("0,1,"));
}

#[test]
fn bad_requests_are_named() {
    for (args, says) in [
        (vec!["--vary", "nope=0:1"], "'nope' is neither a coordinate"),
        (vec!["--vary", "psi_dot=0"], "expected NAME=FROM:TO"),
        (vec!["--vary", "psi_dot=1:1"], "the range is empty"),
        (vec!["--vary", "psi_dot=0:x"], "'x' is not a finite number"),
        (vec!["--vary", "psi_dot=0:1", "--steps", "1"], "--steps 1"),
    ] {
        let mut a = vec!["sweep", "wheel"];
        a.extend(args);
        let o = unicycle(&a);
        assert!(!o.status.success());
        let e = String::from_utf8_lossy(&o.stderr);
        assert!(e.contains(says), "{a:?}: {e}");
    }
}
