//! Closed loops (`[[loops]]`): a four-bar linkage's generated C — its state completed on the
//! constraint manifold by `consistent`, its crank acceleration by the constrained forward
//! dynamics — against the exact one-degree-of-freedom Lagrange form, written here from the
//! linkage's geometry alone (closure solved by Newton, velocity ratios from its derivative,
//! `m(θ) θ̈ + m'(θ) θ̇² / 2 + V'(θ) = τ`), for crank-rocker and double-crank proportions.

mod common;

use std::process::Command;

use common::run::{c_driver, derive_emit, run_with_input, scratch, unicycle};

const DRIVER: &str = r#"
#include <stdio.h>
#include "four_bar.h"
/* Reads: a b c d, then per line th1 th2 th3 (guesses) th1dot tau; prints the completed
   th2 th3, their rates and the crank acceleration. */
int main(void) {
    double p[FOUR_BAR_NPARAMS], q[3], u[3], tau[1], udot[3], lambda[FOUR_BAR_NCONSTRAINTS];
    double geo[4];
    four_bar_model m;
    int i, rc;
    four_bar_default_params(p);
    for (i = 0; i < 4; ++i) if (scanf("%lf", &geo[i]) != 1) return 3;
    for (i = 0; i < FOUR_BAR_NPARAMS; ++i) {
        const char *n = four_bar_param_names(i);
        if (n[0] >= 'a' && n[0] <= 'd' && n[1] == 0) p[i] = geo[n[0] - 'a'];
    }
    if (four_bar_init(&m, p)) return 2;
    while (scanf("%lf %lf %lf %lf %lf", &q[0], &q[1], &q[2], &u[0], &tau[0]) == 5) {
        u[1] = u[2] = 0.0;
        rc = four_bar_consistent(&m, q, u);
        if (rc) { printf("consistent %d\n", rc); continue; }
        rc = four_bar_forward_dynamics(&m, q, u, tau, udot);
        if (rc) { printf("forward %d\n", rc); continue; }
        rc = four_bar_constraint_forces(&m, q, u, tau, lambda);
        printf("%.17g %.17g %.17g %.17g %.17g %d\n", q[1], q[2], u[1], u[2], udot[0], rc);
    }
    return 0;
}
"#;

/// The four-bar's geometry and masses (the model file's defaults but for the lengths).
struct Linkage {
    a: f64,
    b: f64,
    c: f64,
    d: f64,
}

const M: [f64; 3] = [0.5, 1.2, 0.9];
const I: [f64; 3] = [0.0004, 0.012, 0.007];
const G: f64 = 9.81;

/// Unit vector of a link turned by `RotY(φ)` (its X axis) and its derivative, in (x, z).
fn dir(phi: f64) -> ([f64; 2], [f64; 2]) {
    ([phi.cos(), -phi.sin()], [-phi.sin(), -phi.cos()])
}

impl Linkage {
    /// Closes the loop at crank angle `t1`: the coupler's absolute angle and the rocker's, by
    /// Newton from a guess.
    fn close(&self, t1: f64, mut x: [f64; 2]) -> [f64; 2] {
        for _ in 0..50 {
            let (e1, _) = dir(t1);
            let (e2, d2) = dir(x[0]);
            let (e3, d3) = dir(x[1]);
            let r = [
                self.a * e1[0] + self.b * e2[0] - self.d - self.c * e3[0],
                self.a * e1[1] + self.b * e2[1] - self.c * e3[1],
            ];
            let j = [
                [self.b * d2[0], -self.c * d3[0]],
                [self.b * d2[1], -self.c * d3[1]],
            ];
            let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
            x[0] -= (j[1][1] * r[0] - j[0][1] * r[1]) / det;
            x[1] -= (-j[1][0] * r[0] + j[0][0] * r[1]) / det;
        }
        x
    }

    /// The coupler's and rocker's rates per unit crank rate at a closed configuration.
    fn ratios(&self, t1: f64, x: [f64; 2]) -> [f64; 2] {
        let (_, d1) = dir(t1);
        let (_, d2) = dir(x[0]);
        let (_, d3) = dir(x[1]);
        // a d1 + b d2 φ̇ − c d3 θ̇3 = 0.
        let j = [
            [self.b * d2[0], -self.c * d3[0]],
            [self.b * d2[1], -self.c * d3[1]],
        ];
        let r = [-self.a * d1[0], -self.a * d1[1]];
        let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
        [
            (j[1][1] * r[0] - j[0][1] * r[1]) / det,
            (-j[1][0] * r[0] + j[0][0] * r[1]) / det,
        ]
    }

    /// `m(θ)` and `V(θ)` of the reduced Lagrangian at crank angle `t1`.
    fn reduced(&self, t1: f64, x: [f64; 2]) -> (f64, f64) {
        let w = self.ratios(t1, x);
        let (e1, d1) = dir(t1);
        let (e2, d2) = dir(x[0]);
        let (e3, d3) = dir(x[1]);
        // Centres (x, z) and their velocities per unit crank rate.
        let c1 = [self.a / 2.0 * e1[0], self.a / 2.0 * e1[1]];
        let v1 = [self.a / 2.0 * d1[0], self.a / 2.0 * d1[1]];
        let c2 = [
            self.a * e1[0] + self.b / 2.0 * e2[0],
            self.a * e1[1] + self.b / 2.0 * e2[1],
        ];
        let v2 = [
            self.a * d1[0] + self.b / 2.0 * d2[0] * w[0],
            self.a * d1[1] + self.b / 2.0 * d2[1] * w[0],
        ];
        let c3 = [self.d + self.c / 2.0 * e3[0], self.c / 2.0 * e3[1]];
        let v3 = [self.c / 2.0 * d3[0] * w[1], self.c / 2.0 * d3[1] * w[1]];
        let sq = |v: [f64; 2]| v[0] * v[0] + v[1] * v[1];
        let m = M[0] * sq(v1)
            + I[0]
            + M[1] * sq(v2)
            + I[1] * w[0] * w[0]
            + M[2] * sq(v3)
            + I[2] * w[1] * w[1];
        let v = G * (M[0] * c1[1] + M[1] * c2[1] + M[2] * c3[1]);
        (m, v)
    }

    /// The crank acceleration of `m θ̈ + m' θ̇² / 2 + V' = τ` (derivatives along the closed
    /// loop by central differences).
    fn accel(&self, t1: f64, x: [f64; 2], rate: f64, tau: f64) -> f64 {
        let h = 1e-5;
        let (m, _) = self.reduced(t1, x);
        let (mp, vp) = self.reduced(t1 + h, self.close(t1 + h, x));
        let (mm, vm) = self.reduced(t1 - h, self.close(t1 - h, x));
        let dm = (mp - mm) / (2.0 * h);
        let dv = (vp - vm) / (2.0 * h);
        (tau - 0.5 * dm * rate * rate - dv) / m
    }
}

/// The four-bar's MATLAB functions in Octave (`None` without it): the crank acceleration at
/// crank angle 0.3, rate 2, torque 0.5, from a rough guess completed by `four_bar_consistent`.
fn octave_four_bar(out: &std::path::Path, dir: &std::path::Path) -> Option<f64> {
    if Command::new("octave").arg("--version").output().is_err() {
        assert!(
            std::env::var_os("UNICYCLE_REQUIRE_OCTAVE").is_none_or(|v| v != "1"),
            "Octave is required"
        );
        return None;
    }
    let answer = dir.join("octave.txt");
    let script = format!(
        "p = four_bar_default_params(); [q, u] = four_bar_consistent(p, [0.3; 0.9; 1.9], [2; 0; 0]); \
         a = four_bar_forward_dynamics(p, q, u, 0.5); f = fopen('{}', 'w'); fprintf(f, '%.17g', a(1)); fclose(f);",
        answer.display()
    );
    let o = Command::new("octave")
        .args(["--no-gui", "--quiet", "--eval", &script])
        .current_dir(out.join("matlab/four_bar"))
        .output()
        .unwrap();
    let text = std::fs::read_to_string(&answer).unwrap_or_else(|_| {
        panic!(
            "Octave wrote nothing: {}",
            String::from_utf8_lossy(&o.stderr)
        )
    });
    Some(text.trim().parse().unwrap())
}

#[test]
fn four_bar_matches_its_one_degree_of_freedom_lagrange_form() {
    let dir_ = scratch("four-bar");
    let out = derive_emit("cli/tests/data/four_bar.toml", "c,matlab", &dir_);
    let Some(exe) = c_driver(&out, "four_bar", DRIVER) else {
        return;
    };
    // MATLAB/Octave, where installed: the same completion and crank acceleration.
    if let Some(v) = octave_four_bar(&out, &dir_) {
        let l = Linkage {
            a: 0.1,
            b: 0.35,
            c: 0.3,
            d: 0.4,
        };
        let x = l.close(0.3, [0.5, 1.5]);
        let want = l.accel(0.3, x, 2.0, 0.5);
        assert!(
            (v - want).abs() <= 1e-7 * (1.0 + want.abs()),
            "MATLAB crank acceleration {v} against {want}"
        );
    }
    // Crank-rocker (a + d < b + c, the crank shortest) and double crank (the ground link
    // shortest): the crank turns all the way round in both.
    for (what, l) in [
        (
            "crank-rocker",
            Linkage {
                a: 0.1,
                b: 0.35,
                c: 0.3,
                d: 0.4,
            },
        ),
        (
            "double crank",
            Linkage {
                a: 0.3,
                b: 0.35,
                c: 0.4,
                d: 0.1,
            },
        ),
    ] {
        // States round the crank's turn, each closed by the tool from a rough guess (the
        // test's own closure from the same guess picks the same branch).
        let mut input = format!("{} {} {} {}\n", l.a, l.b, l.c, l.d);
        let mut cases = Vec::new();
        let mut x = l.close(0.3, [0.5, 1.5]);
        for k in 0..12 {
            let t1 = 0.3 + k as f64 * std::f64::consts::TAU / 12.0;
            x = l.close(t1, x);
            let (rate, tau) = (1.5 - 0.2 * k as f64, 0.4 * (k as f64 - 5.0));
            // The tool's coordinates: th2 is the coupler's angle relative to the crank.
            let guess = [x[0] - t1 + 0.02, x[1] - 0.03];
            input.push_str(&format!("{t1} {} {} {rate} {tau}\n", guess[0], guess[1]));
            cases.push((t1, x, rate, tau));
        }
        let text = run_with_input(&exe, &input);
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), cases.len(), "{what}: {text}");
        for ((t1, x, rate, tau), line) in cases.iter().zip(lines) {
            let v: Vec<f64> = line
                .split_whitespace()
                .map(|s| s.parse().unwrap_or(f64::NAN))
                .collect();
            assert_eq!(v.len(), 6, "{what} at {t1}: {line}");
            assert_eq!(v[5], 0.0, "{what}: constraint forces failed");
            // The completed state is the closed loop.
            let wrap = |a: f64| (a + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU);
            assert!(
                (wrap(v[0] + t1) - wrap(x[0])).abs() < 1e-9,
                "{what} at {t1}: coupler angle {} against {}",
                v[0] + t1,
                x[0]
            );
            assert!(
                (wrap(v[1]) - wrap(x[1])).abs() < 1e-9,
                "{what}: rocker angle"
            );
            let w = l.ratios(*t1, *x);
            assert!(
                ((v[2] + rate) - w[0] * rate).abs() < 1e-9 * (1.0 + rate.abs()),
                "{what}: coupler rate"
            );
            assert!(
                (v[3] - w[1] * rate).abs() < 1e-9 * (1.0 + rate.abs()),
                "{what}: rocker rate"
            );
            let want = l.accel(*t1, *x, *rate, *tau);
            assert!(
                (v[4] - want).abs() <= 1e-7 * (1.0 + want.abs()),
                "{what} at crank angle {t1}: crank acceleration {} against the reduced Lagrange form's {want}",
                v[4]
            );
        }
    }
}

/// Simulated for 10 s from a state the tool completes, the four-bar stays closed (the loop's
/// gap, from the CSV by the linkage's own geometry, within 1e-9) and keeps its energy.
#[test]
fn four_bar_simulation_stays_closed_and_keeps_its_energy() {
    let dir_ = scratch("four-bar-sim");
    let csv = dir_.join("run.csv");
    let o = unicycle(&[
        "simulate",
        "cli/tests/data/four_bar.toml",
        "--init",
        "th1=0.3",
        "--init",
        "th2=0.9",
        "--init",
        "th3=1.9",
        "--init",
        "th1_dot=2",
        "--t-end",
        "10",
        "--dt",
        "0.001",
        "--out",
        csv.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (header, rows) = common::run::csv_rows(&csv);
    let col = |n: &str| header.iter().position(|h| h == n).unwrap();
    let (t1, t2, t3, e) = (col("th1"), col("th2"), col("th3"), col("energy"));
    let l = Linkage {
        a: 0.1,
        b: 0.35,
        c: 0.3,
        d: 0.4,
    };
    let e0 = rows[0][e];
    let mut worst: f64 = 0.0;
    for r in &rows {
        let (e1, _) = dir(r[t1]);
        let (e2, _) = dir(r[t1] + r[t2]);
        let (e3, _) = dir(r[t3]);
        let gap = [
            l.a * e1[0] + l.b * e2[0] - l.d - l.c * e3[0],
            l.a * e1[1] + l.b * e2[1] - l.c * e3[1],
        ];
        worst = worst.max(gap[0].abs()).max(gap[1].abs());
        assert!(
            (r[e] - e0).abs() <= 1e-8 * e0.abs(),
            "energy {} against {e0} at t = {}",
            r[e],
            r[0]
        );
    }
    assert!(worst <= 1e-9, "the loop opened by {worst} m");
    assert!(rows.len() == 10001 && rows[10000][0] == 10.0);
}

/// Linearized on the constraint manifold (the crank angle and rate its states), the four-bar's
/// `A` and `B` equal the reduced Lagrange form's derivatives, by central differences.
#[test]
fn four_bar_linearizes_on_its_manifold() {
    let dir_ = scratch("four-bar-lin");
    let json = dir_.join("lin.json");
    let v = common::run::json_of(
        &[
            "linearize",
            "cli/tests/data/four_bar.toml",
            "--at",
            "th1=0.3",
            "--at",
            "th2=0.9",
            "--at",
            "th3=1.9",
        ],
        &json,
    );
    let states: Vec<&str> = v["state"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s.as_str().unwrap())
        .collect();
    assert_eq!(states, ["th1", "th1_dot"]);
    let a = |i: usize, j: usize| v["A"][i][j].as_f64().unwrap();
    let b = v["B"][1][0].as_f64().unwrap();
    let l = Linkage {
        a: 0.1,
        b: 0.35,
        c: 0.3,
        d: 0.4,
    };
    let t1 = 0.3;
    let x = l.close(t1, [0.5, 1.5]);
    let h = 1e-4;
    let da_dt = (l.accel(t1 + h, l.close(t1 + h, x), 0.0, 0.0)
        - l.accel(t1 - h, l.close(t1 - h, x), 0.0, 0.0))
        / (2.0 * h);
    let da_du = (l.accel(t1, x, h, 0.0) - l.accel(t1, x, -h, 0.0)) / (2.0 * h);
    let da_dtau = (l.accel(t1, x, 0.0, h) - l.accel(t1, x, 0.0, -h)) / (2.0 * h);
    for (what, got, want) in [
        ("A[0][1]", a(0, 1), 1.0),
        ("A[1][0]", a(1, 0), da_dt),
        ("A[1][1]", a(1, 1), da_du),
        ("B[1]", b, da_dtau),
    ] {
        assert!(
            (got - want).abs() < 1e-5 * (1.0 + want.abs()),
            "{what}: {got} against {want}"
        );
    }
}

const HINGED: &str = r#"
#include <stdio.h>
#include "hinged_ball.h"
/* Per line: a b (guesses) c c_dot tau; prints a b c_ddot and the hinge's multipliers. */
int main(void) {
    double p[HINGED_BALL_NPARAMS], q[3], u[3], tau[1], udot[3], l[HINGED_BALL_NCONSTRAINTS];
    hinged_ball_model m;
    int rc;
    hinged_ball_default_params(p);
    if (hinged_ball_init(&m, p)) return 2;
    if (HINGED_BALL_NCONSTRAINTS != 2) return 5;
    while (scanf("%lf %lf %lf %lf %lf", &q[0], &q[1], &q[2], &u[2], &tau[0]) == 5) {
        u[0] = 0.3; u[1] = -0.2;
        if ((rc = hinged_ball_consistent(&m, q, u))) return 10 - rc;
        if ((rc = hinged_ball_forward_dynamics(&m, q, u, tau, udot))) return 20 - rc;
        if ((rc = hinged_ball_constraint_forces(&m, q, u, tau, l))) return 30 - rc;
        printf("%.17g %.17g %.17g %.17g %.17g %.17g %.17g\n", q[0], q[1], u[0], u[1], udot[2], l[0], l[1]);
    }
    return 0;
}
"#;

/// A hinge loop (`kind = "hinge"`, axis Z) on a body that hangs from a ball joint: the tool
/// completes the state to the hinge (the ball's tilts and their rates zero), the body swings
/// as the physical pendulum `(I_z + m l²) c̈ = τ − m g l cos c`, and the hinge's multipliers
/// are the couple its products of inertia need, from Euler's equations:
/// `R_z(c) (I_xz c̈ − I_yz ċ², I_yz c̈ + I_xz ċ²)`.
#[test]
fn a_hinge_loop_holds_a_pendulum_to_its_axis() {
    let dir_ = scratch("hinged-ball");
    let out = derive_emit("cli/tests/data/hinged_ball.toml", "c", &dir_);
    let Some(exe) = c_driver(&out, "hinged_ball", HINGED) else {
        return;
    };
    let cases: [(f64, f64, f64); 3] = [(0.3, 1.2, 0.5), (-1.0, -2.0, 0.0), (2.5, 0.7, -1.0)];
    let input: String = cases
        .iter()
        .map(|(c, w, tau)| format!("0.05 -0.03 {c} {w} {tau}\n"))
        .collect();
    let text = run_with_input(&exe, &input);
    let (g_, m, l, iz, ixz, iyz) = (9.81, 1.5, 0.4, 0.06, 0.004, -0.003);
    for ((c, w, tau), line) in cases.iter().zip(text.lines()) {
        let v: Vec<f64> = line
            .split_whitespace()
            .map(|x| x.parse().unwrap())
            .collect();
        for (what, x) in [("a", v[0]), ("b", v[1]), ("a_dot", v[2]), ("b_dot", v[3])] {
            assert!(
                x.abs() < 1e-10,
                "at c = {c}: {what} = {x}, not on the hinge"
            );
        }
        let cdd = (tau - m * g_ * l * c.cos()) / (iz + m * l * l);
        assert!(
            (v[4] - cdd).abs() < 1e-12 * (1.0 + cdd.abs()),
            "c_ddot {} against {cdd}",
            v[4]
        );
        let body = [ixz * cdd - iyz * w * w, iyz * cdd + ixz * w * w];
        let world = [
            c.cos() * body[0] - c.sin() * body[1],
            c.sin() * body[0] + c.cos() * body[1],
        ];
        for k in 0..2 {
            assert!(
                (v[5 + k] - world[k]).abs() < 1e-12,
                "at c = {c}: the hinge's couple {k}: {} against {}",
                v[5 + k],
                world[k]
            );
        }
    }
}

/// Bad loops are refused, naming what is wrong (and, for dependent coordinates the loops
/// cannot fix, a choice they can), with nothing written.
#[test]
fn bad_loops_are_refused_clearly() {
    let dir_ = scratch("bad-loops");
    let hinged = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/hinged_ball.toml"
    ))
    .unwrap();
    let cases = [
        (
            "singular",
            hinged
                .replace("dependent = [\"a\", \"b\"]", "dependent = [\"a\", \"c\"]")
                .replace(
                    "dependent_speeds = [\"a\", \"b\"]",
                    "dependent_speeds = [\"a\", \"c\"]",
                ),
            "a choice they fix: [a, b]",
        ),
        (
            "kind",
            hinged.replace("kind = \"hinge\"", "kind = \"ball\""),
            "kind 'ball' is not known",
        ),
        (
            "axis",
            hinged.replace("axis = \"Z\"\n", ""),
            "a hinge needs `axis`",
        ),
        (
            "body",
            hinged.replace("b = \"bob\"", "b = \"bobb\""),
            "unknown body 'bobb'",
        ),
        (
            "same",
            hinged.replace("a = \"ground\"", "a = \"bob\""),
            "the same body",
        ),
    ];
    for (what, text, want) in cases {
        assert_ne!(text, hinged, "{what}: the case changes the file");
        let file = dir_.join(format!("{what}.toml"));
        std::fs::write(&file, text).unwrap();
        let out = dir_.join(format!("{what}-out"));
        let o = unicycle(&[
            "derive",
            file.to_str().unwrap(),
            "--emit",
            "c",
            "--out",
            out.to_str().unwrap(),
        ]);
        let e = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success() && e.contains(want), "{what}: {e}");
        assert!(
            e.contains(&file.display().to_string()),
            "{what}: names the file: {e}"
        );
        assert!(!out.exists(), "{what}: nothing written");
    }
}

const WHEELED: &str = r#"
#include <stdio.h>
#include <string.h>
#include "diff_drive_wheels.h"
/* Per line: psi thL_dot thR_dot tL tR; completes x, y, psi rates, prints the accelerations,
   the speeds and the wheels' multipliers. */
int main(void) {
    double p[DIFF_DRIVE_WHEELS_NPARAMS], q[5] = {0.3, -0.2, 0, 0.4, -1.0}, u[5], tau[2], a[5];
    double l[DIFF_DRIVE_WHEELS_NCONSTRAINTS];
    diff_drive_wheels_model m;
    int i, rc;
    diff_drive_wheels_default_params(p);
    if (diff_drive_wheels_init(&m, p)) return 2;
    if (DIFF_DRIVE_WHEELS_NCONSTRAINTS != 3) return 5;
    while (scanf("%lf %lf %lf %lf %lf", &q[2], &u[3], &u[4], &tau[0], &tau[1]) == 5) {
        u[0] = u[1] = u[2] = 0.0;
        if ((rc = diff_drive_wheels_consistent(&m, q, u))) return 10 - rc;
        if ((rc = diff_drive_wheels_forward_dynamics(&m, q, u, tau, a))) return 20 - rc;
        if ((rc = diff_drive_wheels_constraint_forces(&m, q, u, tau, l))) return 30 - rc;
        for (i = 0; i < 5; ++i) printf("%.17g ", a[i]);
        for (i = 0; i < 5; ++i) printf("%.17g ", u[i]);
        for (i = 0; i < 3; ++i) printf("%.17g ", l[i]);
        {
            double r[DIFF_DRIVE_WHEELS_NREACTIONS];
            if ((rc = diff_drive_wheels_reactions(&m, q, u, a, tau, l, r))) return 40 - rc;
            for (i = 0; i < DIFF_DRIVE_WHEELS_NREACTIONS; ++i) {
                const char *n = diff_drive_wheels_reaction_names(i);
                if (!strcmp(n, "axleL_FY") || !strcmp(n, "axleR_FY")) printf("%.17g ", r[i]);
            }
        }
        printf("\n");
    }
    return 0;
}
"#;

/// Two `[[wheels]]` on one axle (a differential drive): their four velocity constraints have
/// rank three, the dependent one is dropped, and the accelerations equal the closed form
/// `(m_c + 2 m_w + 2 I_w / r²) v̇ − m_c d ω² = (τ_L + τ_R) / r`,
/// `(I_c + m_c d² + 2 I_d + (m_w + I_w / r²) b² / 2) ω̇ + m_c d v ω = b (τ_R − τ_L) / (2 r)`;
/// the contact forces sum to what Newton's law asks of the robot: `m v̇ − m_c d ω²` along its
/// heading, `m v ω + m_c d ω̇` across (`m = m_c + 2 m_w`).
#[test]
fn two_wheels_on_one_axle_drive_as_the_closed_form() {
    let dir_ = scratch("diff-drive-wheels");
    let out = derive_emit("cli/tests/data/diff_drive_wheels.toml", "c", &dir_);
    let Some(exe) = c_driver(&out, "diff_drive_wheels", WHEELED) else {
        return;
    };
    let cases: [[f64; 5]; 5] = [
        [0.5, 0.8, -0.4, 0.2, -0.1],
        [-1.2, 3.0, 1.0, 0.0, 0.0],
        [2.0, -2.0, 4.0, 0.5, 0.3],
        // Heading along Y: the rows kept stay independent at every heading.
        [std::f64::consts::FRAC_PI_2, 1.0, 2.0, 0.1, 0.2],
        [std::f64::consts::PI, -0.5, 0.5, 0.0, 0.3],
    ];
    let input: String = cases
        .iter()
        .map(|c| format!("{} {} {} {} {}\n", c[0], c[1], c[2], c[3], c[4]))
        .collect();
    let text = run_with_input(&exe, &input);
    let (r, b, d, mc, mw, ic, iw, id) = (0.1, 0.4, 0.05, 5.0, 0.5, 0.1, 0.002, 0.001);
    for (s, line) in cases.iter().zip(text.lines()) {
        let x: Vec<f64> = line
            .split_whitespace()
            .map(|v| v.parse().unwrap())
            .collect();
        let (a, u) = (&x[0..5], &x[5..10]);
        // The completed speeds: the chassis rolls with its wheels.
        let (v, w) = (r / 2.0 * (s[1] + s[2]), r / b * (s[2] - s[1]));
        for (what, got, want) in [
            ("x_dot", u[0], v * s[0].cos()),
            ("y_dot", u[1], v * s[0].sin()),
            ("psi_dot", u[2], w),
        ] {
            assert!((got - want).abs() < 1e-12, "{what} {got} against {want}");
        }
        let (fv, fw) = ((s[3] + s[4]) / r, b * (s[4] - s[3]) / (2.0 * r));
        let mass = mc + 2.0 * mw + 2.0 * iw / (r * r);
        let yaw = ic + mc * d * d + 2.0 * id + (mw + iw / (r * r)) * b * b / 2.0;
        let vdot = (fv + mc * d * w * w) / mass;
        let wdot = (fw - mc * d * v * w) / yaw;
        let (got_v, got_w) = (r / 2.0 * (a[3] + a[4]), a[2]);
        assert!(
            (got_v - vdot).abs() < 1e-10 * (1.0 + vdot.abs()),
            "forward acceleration {got_v} against {vdot}"
        );
        assert!(
            (got_w - wdot).abs() < 1e-10 * (1.0 + wdot.abs()),
            "yaw acceleration {got_w} against {wdot}"
        );
        assert!(
            (r / b * (a[4] - a[3]) - a[2]).abs() < 1e-10,
            "the yaw acceleration rolls with the wheels"
        );
        // Newton for the whole robot in the ground plane: the contact forces are its only
        // horizontal forces. The rows kept: the left wheel's along d₁ = k × e and
        // d₂ = k × d₁ (e its axle), the right wheel's along d₁ (its sideways row is the
        // left's said again, dropped).
        let l = &x[10..13];
        let (e, n) = ([s[0].cos(), s[0].sin()], [-s[0].sin(), s[0].cos()]);
        let axle = n;
        let d1 = [-axle[1], axle[0]];
        let d2 = [-axle[0], -axle[1]];
        let (fx, fy) = (
            (l[0] + l[2]) * d1[0] + l[1] * d2[0],
            (l[0] + l[2]) * d1[1] + l[1] * d2[1],
        );
        let mt = mc + 2.0 * mw;
        let along = mt * vdot - mc * d * w * w;
        let across = mt * v * w + mc * d * wdot;
        for (what, got, want) in [
            ("along", fx * e[0] + fy * e[1], along),
            ("across", fx * n[0] + fy * n[1], across),
        ] {
            assert!(
                (got - want).abs() < 1e-10 * (1.0 + want.abs()),
                "contact force {what} the heading: {got} against {want}"
            );
        }
        // The sideways force the two rows share is split by the least norm: half on each
        // wheel. Each wheel's axle then holds the rest of its own sideways need,
        // `m_w v_w ω − across / 2` (v_w = v ∓ b ω / 2), along the axle (its joint's Y).
        let (al, ar) = (x[13], x[14]);
        for (what, got, vw) in [
            ("left", al, v - b * w / 2.0),
            ("right", ar, v + b * w / 2.0),
        ] {
            let want = mw * vw * w - across / 2.0;
            assert!(
                (got - want).abs() < 1e-10 * (1.0 + want.abs()),
                "{what} axle's sideways reaction {got} against {want}"
            );
        }
    }
}

const SLIDER: &str = r#"
#include <stdio.h>
#include "slider_crank.h"
/* Per line th1 th1dot tau: completes th2, s from a guess, prints s, the rates, th1_ddot. */
int main(void) {
    double p[SLIDER_CRANK_NPARAMS], q[3], u[3], tau[1], a[3];
    slider_crank_model m;
    int rc;
    slider_crank_default_params(p);
    if (slider_crank_init(&m, p)) return 2;
    while (scanf("%lf %lf %lf", &q[0], &u[0], &tau[0]) == 3) {
        q[1] = -q[0]; q[2] = 0.35; u[1] = u[2] = 0.0;
        if ((rc = slider_crank_consistent(&m, q, u))) return 10 - rc;
        if ((rc = slider_crank_forward_dynamics(&m, q, u, tau, a))) return 20 - rc;
        printf("%.17g %.17g %.17g %.17g\n", q[2], u[1], u[2], a[0]);
    }
    return 0;
}
"#;

/// A slider-crank (`[[loops]]` between the rod's end and a slider on a prismatic rail):
/// its crank acceleration against the exact one-degree-of-freedom Lagrange form, the
/// closure in closed form (`sin φ = −(a/b) sin θ`, `s = a cos θ + b cos φ`).
#[test]
fn slider_crank_matches_its_one_degree_of_freedom_lagrange_form() {
    let dir_ = scratch("slider-crank");
    let out = derive_emit("cli/tests/data/slider_crank.toml", "c", &dir_);
    let Some(exe) = c_driver(&out, "slider_crank", SLIDER) else {
        return;
    };
    let (a, b, m1, m2, m3, i1, i2) = (0.1f64, 0.3f64, 0.5, 0.8, 1.5, 0.0005, 0.006);
    // The rod's absolute angle φ and the slider's travel s at crank angle θ; m(θ), V(θ).
    let closure = |t: f64| {
        let phi = (-(a / b) * t.sin()).asin();
        (phi, a * t.cos() + b * phi.cos())
    };
    let reduced = |t: f64| {
        let (phi, _) = closure(t);
        let dphi = -(a / b) * t.cos() / phi.cos();
        let ds = -a * t.sin() - b * phi.sin() * dphi;
        // Centres (x, z) and their rates per unit crank rate.
        let v1 = [-a / 2.0 * t.sin(), -a / 2.0 * t.cos()];
        let v2 = [
            -a * t.sin() - b / 2.0 * phi.sin() * dphi,
            -a * t.cos() - b / 2.0 * phi.cos() * dphi,
        ];
        let sq = |v: [f64; 2]| v[0] * v[0] + v[1] * v[1];
        let m = m1 * sq(v1) + i1 + m2 * sq(v2) + i2 * dphi * dphi + m3 * ds * ds;
        let z1 = -a / 2.0 * t.sin();
        let z2 = -a * t.sin() - b / 2.0 * phi.sin();
        (m, 9.81 * (m1 * z1 + m2 * z2), dphi, ds)
    };
    let cases: [(f64, f64, f64); 4] = [
        (0.3, 2.0, 0.5),
        (1.9, -1.0, 0.0),
        (3.5, 4.0, -1.0),
        (5.0, 0.5, 2.0),
    ];
    let input: String = cases
        .iter()
        .map(|(t, w, tau)| format!("{t} {w} {tau}\n"))
        .collect();
    let text = run_with_input(&exe, &input);
    for ((t, w, tau), line) in cases.iter().zip(text.lines()) {
        let v: Vec<f64> = line
            .split_whitespace()
            .map(|x| x.parse().unwrap())
            .collect();
        let (_, s) = closure(*t);
        let (m, _, dphi, ds) = reduced(*t);
        assert!(
            (v[0] - s).abs() < 1e-10,
            "at {t}: travel {} against {s}",
            v[0]
        );
        assert!(((v[1] + w) - dphi * w).abs() < 1e-9, "at {t}: rod rate");
        assert!((v[2] - ds * w).abs() < 1e-9, "at {t}: slider rate");
        let h = 1e-5;
        let (mp, vp, _, _) = reduced(t + h);
        let (mm, vm, _, _) = reduced(t - h);
        let want = (tau - 0.5 * (mp - mm) / (2.0 * h) * w * w - (vp - vm) / (2.0 * h)) / m;
        assert!(
            (v[3] - want).abs() <= 1e-7 * (1.0 + want.abs()),
            "at crank angle {t}: {} against the reduced Lagrange form's {want}",
            v[3]
        );
    }
}

/// Swept along the crank angle (the loop completed by continuation from the nearest value
/// done), the four-bar's eigenvalues are `±√(∂θ̈/∂θ)` of the reduced Lagrange form.
#[test]
fn four_bar_sweeps_along_its_crank_angle() {
    let dir_ = scratch("four-bar-sweep");
    let csv = dir_.join("sweep.csv");
    let o = unicycle(&[
        "sweep",
        "cli/tests/data/four_bar.toml",
        "--vary",
        "th1=0.2:2.0",
        "--steps",
        "7",
        "--at",
        "th2=0.9",
        "--at",
        "th3=1.9",
        "--format",
        "csv",
        "--out",
        csv.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (_, rows) = common::run::csv_rows(&csv);
    assert_eq!(rows.len(), 7);
    let l = Linkage {
        a: 0.1,
        b: 0.35,
        c: 0.3,
        d: 0.4,
    };
    let mut x = l.close(0.2, [0.5, 1.5]);
    for r in &rows {
        let t1 = r[0];
        x = l.close(t1, x);
        let h = 1e-4;
        let k = (l.accel(t1 + h, l.close(t1 + h, x), 0.0, 0.0)
            - l.accel(t1 - h, l.close(t1 - h, x), 0.0, 0.0))
            / (2.0 * h);
        let got = r[2].hypot(r[3]).powi(2);
        assert!(
            (got - k.abs()).abs() < 1e-5 * (1.0 + k.abs()),
            "at crank angle {t1}: |λ|² = {got} against |∂θ̈/∂θ| = {}",
            k.abs()
        );
        assert_eq!(
            r[1],
            if k > 0.0 { 1.0 } else { 0.0 },
            "unstable count at {t1}"
        );
    }
}

const FIVE: &str = r#"
#include <stdio.h>
#include "five_bar.h"
/* Per line: t1 p1 t2 p2 (guesses for p) w1 w2 tau1 tau2; prints p1 p2 and the cranks'
   accelerations. */
int main(void) {
    double p[FIVE_BAR_NPARAMS], q[4], u[4], tau[2], a[4];
    five_bar_model m;
    int rc;
    five_bar_default_params(p);
    if (five_bar_init(&m, p)) return 2;
    while (scanf("%lf %lf %lf %lf %lf %lf %lf %lf", &q[0], &q[1], &q[2], &q[3], &u[0], &u[2], &tau[0], &tau[1]) == 8) {
        u[1] = u[3] = 0.0;
        if ((rc = five_bar_consistent(&m, q, u))) return 10 - rc;
        if ((rc = five_bar_forward_dynamics(&m, q, u, tau, a))) return 20 - rc;
        printf("%.17g %.17g %.17g %.17g\n", q[1], q[3], a[0], a[2]);
    }
    return 0;
}
"#;

/// The five-bar's geometry (its model file's defaults) and the reduced two-degree-of-freedom
/// Lagrange form in the crank angles.
struct FiveBar;

// Matrices by their indices, as the formulas write them.
#[allow(clippy::needless_range_loop)]
impl FiveBar {
    const D: f64 = 0.2;
    /// Lengths `l1, l2, l3, l4`.
    const L: [f64; 4] = [0.25, 0.25, 0.35, 0.35];
    /// Masses and inertias in body order: crank 1, distal 1, crank 2, distal 2.
    const M: [f64; 4] = [0.6, 0.4, 0.6, 0.4];
    const I: [f64; 4] = [0.003, 0.004, 0.003, 0.004];

    /// The distal links' absolute angles closing the loop at crank angles `t`, by Newton.
    fn close(t: [f64; 2], mut phi: [f64; 2]) -> [f64; 2] {
        let [l1, l2, l3, l4] = Self::L;
        for _ in 0..60 {
            let (e1, _) = dir(t[0]);
            let (e2, _) = dir(t[1]);
            let (f1, g1) = dir(phi[0]);
            let (f2, g2) = dir(phi[1]);
            let r = [
                l1 * e1[0] + l3 * f1[0] - Self::D - l2 * e2[0] - l4 * f2[0],
                l1 * e1[1] + l3 * f1[1] - l2 * e2[1] - l4 * f2[1],
            ];
            let j = [[l3 * g1[0], -l4 * g2[0]], [l3 * g1[1], -l4 * g2[1]]];
            let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
            phi[0] -= (j[1][1] * r[0] - j[0][1] * r[1]) / det;
            phi[1] -= (-j[1][0] * r[0] + j[0][0] * r[1]) / det;
        }
        phi
    }

    /// The reduced mass matrix and the potential at crank angles `t`.
    fn reduced(t: [f64; 2], phi: [f64; 2]) -> ([[f64; 2]; 2], f64) {
        let [l1, l2, l3, l4] = Self::L;
        let (e1, d1) = dir(t[0]);
        let (e2, d2) = dir(t[1]);
        let (f1, g1) = dir(phi[0]);
        let (f2, g2) = dir(phi[1]);
        // φ̇ = G ẇ from the closure's rate: l1 d1 w1 + l3 g1 φ̇1 = l2 d2 w2 + l4 g2 φ̇2.
        let j = [[l3 * g1[0], -l4 * g2[0]], [l3 * g1[1], -l4 * g2[1]]];
        let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
        let solve = |r: [f64; 2]| {
            [
                (j[1][1] * r[0] - j[0][1] * r[1]) / det,
                (-j[1][0] * r[0] + j[0][0] * r[1]) / det,
            ]
        };
        let c0 = solve([-l1 * d1[0], -l1 * d1[1]]);
        let c1 = solve([l2 * d2[0], l2 * d2[1]]);
        let g = [[c0[0], c1[0]], [c0[1], c1[1]]];
        // Per body: its centre's velocity and its angular velocity per unit crank rate k.
        let mut m = [[0.0; 2]; 2];
        let mut v = 0.0;
        for k in 0..2 {
            for l in 0..2 {
                let w = |b: usize, i: usize| -> f64 {
                    match b {
                        0 => f64::from(i == 0),
                        1 => g[0][i],
                        2 => f64::from(i == 1),
                        _ => g[1][i],
                    }
                };
                let vel = |b: usize, i: usize| -> [f64; 2] {
                    match b {
                        0 => [l1 / 2.0 * d1[0] * w(0, i), l1 / 2.0 * d1[1] * w(0, i)],
                        1 => [
                            l1 * d1[0] * w(0, i) + l3 / 2.0 * g1[0] * w(1, i),
                            l1 * d1[1] * w(0, i) + l3 / 2.0 * g1[1] * w(1, i),
                        ],
                        2 => [l2 / 2.0 * d2[0] * w(2, i), l2 / 2.0 * d2[1] * w(2, i)],
                        _ => [
                            l2 * d2[0] * w(2, i) + l4 / 2.0 * g2[0] * w(3, i),
                            l2 * d2[1] * w(2, i) + l4 / 2.0 * g2[1] * w(3, i),
                        ],
                    }
                };
                for b in 0..4 {
                    let (x, y) = (vel(b, k), vel(b, l));
                    m[k][l] +=
                        Self::M[b] * (x[0] * y[0] + x[1] * y[1]) + Self::I[b] * w(b, k) * w(b, l);
                }
            }
        }
        let z = [
            l1 / 2.0 * e1[1],
            l1 * e1[1] + l3 / 2.0 * f1[1],
            l2 / 2.0 * e2[1],
            l2 * e2[1] + l4 / 2.0 * f2[1],
        ];
        for b in 0..4 {
            v += 9.81 * Self::M[b] * z[b];
        }
        (m, v)
    }

    /// The cranks' accelerations: `M ẅ + c + ∇V = τ`, `c_i = Σ (∂M_ij/∂t_k − ∂M_jk/∂t_i / 2) w_j w_k`.
    fn accel(t: [f64; 2], phi: [f64; 2], w: [f64; 2], tau: [f64; 2]) -> [f64; 2] {
        let h = 1e-5;
        let (m, _) = Self::reduced(t, phi);
        let mut dm = [[[0.0; 2]; 2]; 2];
        let mut dv = [0.0; 2];
        for k in 0..2 {
            let (mut tp, mut tm) = (t, t);
            tp[k] += h;
            tm[k] -= h;
            let (mp, vp) = Self::reduced(tp, Self::close(tp, phi));
            let (mm, vm) = Self::reduced(tm, Self::close(tm, phi));
            dv[k] = (vp - vm) / (2.0 * h);
            for i in 0..2 {
                for j in 0..2 {
                    dm[k][i][j] = (mp[i][j] - mm[i][j]) / (2.0 * h);
                }
            }
        }
        let mut r = [0.0; 2];
        for i in 0..2 {
            let mut c = 0.0;
            for j in 0..2 {
                for k in 0..2 {
                    c += (dm[k][i][j] - 0.5 * dm[i][j][k]) * w[j] * w[k];
                }
            }
            r[i] = tau[i] - c - dv[i];
        }
        let det = m[0][0] * m[1][1] - m[0][1] * m[1][0];
        [
            (m[1][1] * r[0] - m[0][1] * r[1]) / det,
            (-m[1][0] * r[0] + m[0][0] * r[1]) / det,
        ]
    }
}

/// A planar five-bar parallel robot (two driven cranks, a `[[loops]]` joint at the
/// effector): the cranks' accelerations against the reduced two-degree-of-freedom Lagrange
/// form (closure by Newton, velocity ratios from its rate, `M ẅ + c + ∇V = τ` with the
/// Christoffel terms by central differences).
#[test]
fn five_bar_matches_its_two_degree_of_freedom_lagrange_form() {
    let dir_ = scratch("five-bar");
    let out = derive_emit("cli/tests/data/five_bar.toml", "c", &dir_);
    let Some(exe) = c_driver(&out, "five_bar", FIVE) else {
        return;
    };
    let cases: [([f64; 2], [f64; 2], [f64; 2]); 3] = [
        ([-2.0, -1.1], [1.5, -0.5], [0.3, -0.2]),
        ([-1.8, -1.3], [0.0, 0.0], [0.0, 0.0]),
        ([-2.2, -0.9], [-2.0, 3.0], [1.0, 0.5]),
    ];
    let mut input = String::new();
    let mut want = Vec::new();
    for (t, w, tau) in &cases {
        let phi = FiveBar::close(*t, [-0.6, -2.5]);
        // The tool's guesses: its relative angles, a little off.
        input.push_str(&format!(
            "{} {} {} {} {} {} {} {}\n",
            t[0],
            phi[0] - t[0] + 0.03,
            t[1],
            phi[1] - t[1] - 0.02,
            w[0],
            w[1],
            tau[0],
            tau[1]
        ));
        want.push((phi, FiveBar::accel(*t, phi, *w, *tau)));
    }
    let text = run_with_input(&exe, &input);
    for (((t, _, _), (phi, acc)), line) in cases.iter().zip(&want).zip(text.lines()) {
        let v: Vec<f64> = line
            .split_whitespace()
            .map(|x| x.parse().unwrap())
            .collect();
        assert!(
            (v[0] + t[0] - phi[0]).abs() < 1e-9,
            "at {t:?}: distal 1 angle"
        );
        assert!(
            (v[1] + t[1] - phi[1]).abs() < 1e-9,
            "at {t:?}: distal 2 angle"
        );
        for k in 0..2 {
            assert!(
                (v[2 + k] - acc[k]).abs() <= 1e-7 * (1.0 + acc[k].abs()),
                "at {t:?}: crank {} acceleration {} against the reduced form's {}",
                k + 1,
                v[2 + k],
                acc[k]
            );
        }
    }
}

const BEAD: &str = r#"
#include <stdio.h>
#include "bead_on_rod.h"
/* Per line: th x th_dot x_dot tau; prints y, y_dot, th_ddot, x_ddot and the carriage's
   reaction force (FX, FY, FZ) and moment about Z. */
int main(void) {
    double p[BEAD_ON_ROD_NPARAMS], q[3], u[3], tau[1], a[3], l[BEAD_ON_ROD_NCONSTRAINTS];
    double r[BEAD_ON_ROD_NREACTIONS];
    bead_on_rod_model m;
    int rc;
    bead_on_rod_default_params(p);
    if (bead_on_rod_init(&m, p)) return 2;
    while (scanf("%lf %lf %lf %lf %lf", &q[0], &q[1], &u[0], &u[1], &tau[0]) == 5) {
        q[2] = 0.05; u[2] = 0.3;
        if ((rc = bead_on_rod_consistent(&m, q, u))) return 10 - rc;
        if ((rc = bead_on_rod_forward_dynamics(&m, q, u, tau, a))) return 20 - rc;
        if ((rc = bead_on_rod_constraint_forces(&m, q, u, tau, l))) return 30 - rc;
        if ((rc = bead_on_rod_reactions(&m, q, u, a, tau, l, r))) return 40 - rc;
        printf("%.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g\n", q[2], u[2], a[0], a[1], r[3], r[4], r[5], r[10]);
    }
    return 0;
}
"#;

/// A slider loop (`kind = "slider"`, along the rod's X) keeps a bead on a turning rod: the
/// closed form `(I_r + I_b + m x²) θ̈ + 2 m x ẋ θ̇ = τ`, `ẍ = x θ̇²`; the bead's carriage
/// (free in the rod's plane) carries its weight only, the slider its sideways force, and
/// the carriage's moment about Z turns the bead, `I_b θ̈`.
#[test]
fn a_slider_loop_keeps_a_bead_on_a_turning_rod() {
    let dir_ = scratch("bead-on-rod");
    let out = derive_emit("cli/tests/data/bead_on_rod.toml", "c", &dir_);
    let Some(exe) = c_driver(&out, "bead_on_rod", BEAD) else {
        return;
    };
    let cases: [[f64; 5]; 3] = [
        [0.3, 0.4, 2.0, 0.5, 0.1],
        [2.0, -0.2, -1.0, 1.5, 0.0],
        [-1.0, 0.7, 0.5, -0.3, -0.4],
    ];
    let input: String = cases
        .iter()
        .map(|c| format!("{} {} {} {} {}\n", c[0], c[1], c[2], c[3], c[4]))
        .collect();
    let text = run_with_input(&exe, &input);
    let (m, ir, ib) = (0.3, 0.02, 0.0004);
    for (s, line) in cases.iter().zip(text.lines()) {
        let v: Vec<f64> = line
            .split_whitespace()
            .map(|x| x.parse().unwrap())
            .collect();
        assert!(
            v[0].abs() < 1e-12 && v[1].abs() < 1e-12,
            "off the rod: {line}"
        );
        let (x, w, xd, tau) = (s[1], s[2], s[3], s[4]);
        let thdd = (tau - 2.0 * m * x * xd * w) / (ir + ib + m * x * x);
        let xdd = x * w * w;
        assert!(
            (v[2] - thdd).abs() < 1e-12 * (1.0 + thdd.abs()),
            "th_ddot {} against {thdd}",
            v[2]
        );
        assert!(
            (v[3] - xdd).abs() < 1e-12 * (1.0 + xdd.abs()),
            "x_ddot {} against {xdd}",
            v[3]
        );
        for (what, got, want) in [
            ("carriage FX", v[4], 0.0),
            ("carriage FY", v[5], 0.0),
            ("carriage FZ", v[6], m * 9.81),
            ("carriage MZ", v[7], ib * thdd),
        ] {
            assert!((got - want).abs() < 1e-12, "{what} {got} against {want}");
        }
    }
}
