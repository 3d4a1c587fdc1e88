//! Free joints (`kind = "free"`: a position and a unit quaternion, body-axes speeds), against
//! independent physics:
//!
//! - a torque-free body spun near its intermediate axis flips over and back (the Dzhanibekov
//!   effect) through pitch ±π/2, simulated on the manifold: energy and angular momentum kept
//!   to 1e-9, the quaternion's norm to 1e-12;
//! - a quadrotor (four thrusts and drag torques as `[[loads]]`) hovers at `m g / 4` a rotor at
//!   any heading, and its accelerations at a random state are Newton's and Euler's equations
//!   in the body's axes — in C, MATLAB and the interpreted path;
//! - `integrate` and `difference` are SE(3)'s exponential and logarithm; a quaternion off unit
//!   norm is refused in every output.
//!
//! (URDF robots on a free joint are compared with Pinocchio's free flyer in `urdf.rs`.)

mod common;

use std::process::Command;

use common::run::{c_driver, csv_rows, derive_emit, run_with_input, scratch, unicycle};

type V3 = [f64; 3];

fn cross(a: V3, b: V3) -> V3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// The rotation of the unit quaternion `[x, y, z, w]`, rows.
fn rotation(q: &[f64]) -> [V3; 3] {
    let (x, y, z, w) = (q[0], q[1], q[2], q[3]);
    [
        [
            1.0 - 2.0 * (y * y + z * z),
            2.0 * (x * y - z * w),
            2.0 * (x * z + y * w),
        ],
        [
            2.0 * (x * y + z * w),
            1.0 - 2.0 * (x * x + z * z),
            2.0 * (y * z - x * w),
        ],
        [
            2.0 * (x * z - y * w),
            2.0 * (y * z + x * w),
            1.0 - 2.0 * (x * x + y * y),
        ],
    ]
}

fn mat_vec(r: &[V3; 3], v: V3) -> V3 {
    std::array::from_fn(|i| (0..3).map(|j| r[i][j] * v[j]).sum())
}

fn mat_t_vec(r: &[V3; 3], v: V3) -> V3 {
    std::array::from_fn(|i| (0..3).map(|j| r[j][i] * v[j]).sum())
}

/// Spun at 6 rad/s about its intermediate axis with a 0.01 rad/s nudge about the others, the
/// body flips (its Y axis turns to −Y and back) twice in 10 s, passing pitch ±π/2 (where a
/// ZYX Euler-angle model is singular), by RK4 at 1 ms: `T` and the angular momentum in
/// ground axes, `R I ω`, stay to 1e-9 relative, the quaternion's norm to 1e-12.
#[test]
fn a_tumbling_body_flips_keeping_energy_momentum_and_a_unit_quaternion() {
    let dir = scratch("free-tumbling");
    let csv = dir.join("tumble.csv");
    let o = unicycle(&[
        "simulate",
        "cli/tests/data/tumbling_body.toml",
        "--init",
        "body_wx=0.01",
        "--init",
        "body_wy=6",
        "--init",
        "body_wz=0.01",
        "--t-end",
        "10",
        "--dt",
        "0.001",
        "--out",
        csv.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (head, rows) = csv_rows(&csv);
    let col = |n: &str| head.iter().position(|h| h == n).unwrap();
    let (qx, wx, e) = (col("body_qx"), col("body_wx"), col("energy"));
    assert_eq!(col("body_qw"), qx + 3);
    let inertia = [0.01, 0.02, 0.03];
    let momentum = |r: &[f64]| {
        let w = [r[wx], r[wx + 1], r[wx + 2]];
        let rot = rotation(&r[qx..qx + 4]);
        mat_vec(&rot, std::array::from_fn(|i| inertia[i] * w[i]))
    };
    let (l0, e0) = (momentum(&rows[0]), rows[0][e]);
    let size = l0.iter().map(|x| x * x).sum::<f64>().sqrt();
    let (mut drift_l, mut drift_e, mut norm, mut pitch, mut flip) =
        (0.0f64, 0.0f64, 0.0f64, 0.0f64, 1.0f64);
    let mut flips = 0;
    for r in &rows {
        let l = momentum(r);
        drift_l = drift_l.max((0..3).map(|i| (l[i] - l0[i]).abs()).fold(0.0, f64::max) / size);
        drift_e = drift_e.max((r[e] - e0).abs() / e0);
        let n = r[qx..qx + 4].iter().map(|x| x * x).sum::<f64>().sqrt();
        norm = norm.max((n - 1.0).abs());
        let rot = rotation(&r[qx..qx + 4]);
        // ZYX pitch = −asin(R₂₀): ±π/2 where |R₂₀| = 1.
        pitch = pitch.max(rot[2][0].abs());
        // The body's Y axis in ground axes against its start (ground Y).
        let y = rot[1][1];
        if y < -0.99 && flip > 0.0 || y > 0.99 && flip < 0.0 {
            flips += 1;
            flip = -flip;
        }
    }
    assert!(drift_e < 1e-9, "energy drift {drift_e:e}");
    assert!(drift_l < 1e-9, "angular momentum drift {drift_l:e}");
    assert!(norm < 1e-12, "quaternion norm off by {norm:e}");
    assert!(flips >= 2, "the body flipped {flips} times");
    assert!(
        pitch > 0.999,
        "largest |R20| {pitch}: pitch never near ±π/2"
    );
}

/// The quadrotor's closed form: `v̇ = (0, 0, Σf)/m − ω × v + Rᵀ g`, `ω̇ = I⁻¹ (τ − ω × I ω)`
/// with `τ = (l (f2 − f4), l (f3 − f1), k (f1 − f2 + f3 − f4))`, body axes.
fn quadrotor_accelerations(q: &[f64], u: &[f64], f: &[f64]) -> Vec<f64> {
    let (m, g, l, k) = (1.2, 9.81, 0.17, 0.016);
    let inertia = [0.011, 0.013, 0.021];
    let (v, w): (V3, V3) = ([u[0], u[1], u[2]], [u[3], u[4], u[5]]);
    let gb = mat_t_vec(&rotation(&q[3..7]), [0.0, 0.0, -g]);
    let wv = cross(w, v);
    let thrust: f64 = f.iter().sum();
    let tau = [
        l * (f[1] - f[3]),
        l * (f[2] - f[0]),
        k * (f[0] - f[1] + f[2] - f[3]),
    ];
    let iw = std::array::from_fn(|i| inertia[i] * w[i]);
    let wiw = cross(w, iw);
    let mut out: Vec<f64> = (0..3)
        .map(|i| [0.0, 0.0, thrust / m][i] - wv[i] + gb[i])
        .collect();
    out.extend((0..3).map(|i| (tau[i] - wiw[i]) / inertia[i]));
    out
}

const QUAD_DRIVER: &str = r#"
#include <stdio.h>
#include <math.h>
#include "quadrotor.h"
int main(void) {
    double p[QUADROTOR_NPARAMS], q[QUADROTOR_NQ], u[QUADROTOR_NV], f[QUADROTOR_INPUTS], a[QUADROTOR_NV];
    double q1[QUADROTOR_NQ], d[QUADROTOR_NV], dt;
    quadrotor_model m;
    int i;
    quadrotor_default_params(p);
    if (quadrotor_init(&m, p)) return 2;
    while (scanf("%lf", &q[0]) == 1) {
        for (i = 1; i < QUADROTOR_NQ; ++i) if (scanf("%lf", &q[i]) != 1) return 3;
        for (i = 0; i < QUADROTOR_NV; ++i) if (scanf("%lf", &u[i]) != 1) return 3;
        for (i = 0; i < QUADROTOR_INPUTS; ++i) if (scanf("%lf", &f[i]) != 1) return 3;
        if (scanf("%lf", &dt) != 1) return 3;
        printf("%d", quadrotor_forward_dynamics(&m, q, u, f, a));
        for (i = 0; i < QUADROTOR_NV; ++i) printf(" %.17g", a[i]);
        quadrotor_integrate(&m, q, u, dt, q1);
        quadrotor_difference(&m, q, q1, d);
        for (i = 0; i < QUADROTOR_NQ; ++i) printf(" %.17g", q1[i]);
        for (i = 0; i < QUADROTOR_NV; ++i) printf(" %.17g", d[i]);
        printf("\n");
    }
    return 0;
}
"#;

fn close(what: &str, got: &[f64], want: &[f64], tol: f64) {
    assert_eq!(got.len(), want.len(), "{what}: {got:?} against {want:?}");
    for (i, (g, w)) in got.iter().zip(want).enumerate() {
        assert!(
            (g - w).abs() <= tol * (1.0 + w.abs()),
            "{what}[{i}]: {g} against {w} (all: {got:?} against {want:?})"
        );
    }
}

/// A state of the quadrotor's driver: `q`, `u`, the thrusts, a time step.
type State = (Vec<f64>, Vec<f64>, Vec<f64>, f64);

/// A unit quaternion of the rotation vector `r`.
fn turned(r: V3) -> [f64; 4] {
    let a = r.iter().map(|x| x * x).sum::<f64>().sqrt();
    let k = (a / 2.0).sin() / a;
    [k * r[0], k * r[1], k * r[2], (a / 2.0).cos()]
}

/// The quadrotor's generated C: hovering at `m g / 4` a rotor, level at any heading, it does
/// not accelerate; at a random state its accelerations are the closed form's; a quaternion off
/// unit norm is `QUADROTOR_ERR_NOT_UNIT`; `integrate` moves a body spinning about Z along an
/// arc of a circle and `difference` takes it back. The same in MATLAB (Octave), and the
/// interpreted path hovers in place.
#[test]
fn a_quadrotor_hovers_and_follows_newton_and_euler_in_every_output() {
    let dir = scratch("free-quadrotor");
    let out = derive_emit("cli/tests/data/quadrotor.toml", "c,matlab", &dir);
    let hover = 1.2 * 9.81 / 4.0;
    let heading = turned([0.0, 0.0, 2.1]);
    let tilted = turned([0.7, -1.3, 0.4]);
    let states: Vec<State> = vec![
        (
            [&[0.3, -2.0, 5.0][..], &heading[..]].concat(),
            vec![0.0; 6],
            vec![hover; 4],
            0.01,
        ),
        (
            [&[1.0, 2.0, 3.0][..], &tilted[..]].concat(),
            vec![0.4, -0.7, 0.2, 1.3, -0.6, 2.2],
            vec![2.0, 3.5, 1.1, 4.0],
            0.3,
        ),
        // Not unit: refused.
        (
            vec![0.0, 0.0, 0.0, 0.0, 0.0, 0.1, 0.9],
            vec![0.0; 6],
            vec![hover; 4],
            0.1,
        ),
    ];
    if let Some(exe) = c_driver(&out, "quadrotor", QUAD_DRIVER) {
        let input: String = states
            .iter()
            .map(|(q, u, f, dt)| {
                let all: Vec<String> = q
                    .iter()
                    .chain(u)
                    .chain(f)
                    .chain([dt])
                    .map(|x| format!("{x:.17}"))
                    .collect();
                all.join(" ") + "\n"
            })
            .collect();
        let text = run_with_input(&exe, &input);
        let lines: Vec<Vec<f64>> = text
            .lines()
            .map(|l| l.split_whitespace().map(|x| x.parse().unwrap()).collect())
            .collect();
        assert_eq!(lines[0][0], 0.0);
        close("hover", &lines[0][1..7], &[0.0; 6], 1e-14);
        assert_eq!(lines[1][0], 0.0);
        let want = quadrotor_accelerations(&states[1].0, &states[1].1, &states[1].2);
        close("Newton-Euler", &lines[1][1..7], &want, 1e-13);
        let h = std::fs::read_to_string(out.join("c/quadrotor.h")).unwrap();
        assert!(h.contains("#define QUADROTOR_ERR_NOT_UNIT (-8)"), "{h}");
        assert_eq!(lines[2][0], -8.0, "a quaternion of norm 0.906");
        // integrate over dt of a state at rest: nothing moves; difference is u dt.
        close("integrate at rest", &lines[0][7..14], &states[0].0, 1e-15);
        let (u, dt) = (&states[1].1, states[1].3);
        let back: Vec<f64> = u.iter().map(|x| x * dt).collect();
        close("difference of integrate", &lines[1][14..20], &back, 1e-13);
        // The closed form of SE(3)'s exponential: turning by θ = |ω| dt about the unit axis
        // n while moving by v dt (body axes), the origin moves by R₀ (V v dt), V = I +
        // (1 − cos θ)/θ² [θn]× + (θ − sin θ)/θ³ [θn]×².
        let w: V3 = [u[3] * dt, u[4] * dt, u[5] * dt];
        let v: V3 = [u[0] * dt, u[1] * dt, u[2] * dt];
        let th = w.iter().map(|x| x * x).sum::<f64>().sqrt();
        let (a, b) = (
            (1.0 - th.cos()) / (th * th),
            (th - th.sin()) / (th * th * th),
        );
        let wv = cross(w, v);
        let wwv = cross(w, wv);
        let shift: V3 = std::array::from_fn(|i| v[i] + a * wv[i] + b * wwv[i]);
        let moved = mat_vec(&rotation(&states[1].0[3..7]), shift);
        let p1: Vec<f64> = (0..3).map(|i| states[1].0[i] + moved[i]).collect();
        close("integrate: position", &lines[1][7..10], &p1, 1e-14);
        let r1 = rotation(&lines[1][10..14]);
        let want_r = {
            let r0 = rotation(&states[1].0[3..7]);
            let e = rotation(&turned(w));
            let mut m = [[0.0; 3]; 3];
            for i in 0..3 {
                for j in 0..3 {
                    m[i][j] = (0..3).map(|k| r0[i][k] * e[k][j]).sum();
                }
            }
            m
        };
        close("integrate: rotation", &r1.concat(), &want_r.concat(), 1e-14);
    }
    // MATLAB (Octave), where installed: the random state's accelerations and the refusal.
    if Command::new("octave").arg("--version").output().is_ok() {
        let s = &states[1];
        let list = |v: &[f64]| {
            v.iter()
                .map(|x| format!("{x:.17}"))
                .collect::<Vec<_>>()
                .join("; ")
        };
        let script = format!(
            "p = quadrotor_default_params(); a = quadrotor_forward_dynamics(p, [{}], [{}], [{}]); \
             printf('%.17g ', a); printf('\\n'); \
             q1 = quadrotor_integrate([{}], [{}], {}); d = quadrotor_difference([{}], q1); \
             printf('%.17g ', d); printf('\\n'); \
             try, quadrotor_forward_dynamics(p, [0; 0; 0; 0; 0; 0.1; 0.9], zeros(6, 1), zeros(4, 1)); catch e, disp(e.identifier); end",
            list(&s.0),
            list(&s.1),
            list(&s.2),
            list(&s.0),
            list(&s.1),
            s.3,
            list(&s.0)
        );
        let o = Command::new("octave")
            .args(["--no-gui", "--quiet", "--eval", &script])
            .current_dir(out.join("matlab/quadrotor"))
            .output()
            .unwrap();
        let text = String::from_utf8_lossy(&o.stdout);
        let mut lines = text.lines();
        let nums = |l: Option<&str>| -> Vec<f64> {
            l.unwrap_or_default()
                .split_whitespace()
                .map(|x| x.parse().unwrap())
                .collect()
        };
        let want = quadrotor_accelerations(&s.0, &s.1, &s.2);
        close("MATLAB", &nums(lines.next()), &want, 1e-13);
        let back: Vec<f64> = s.1.iter().map(|x| x * s.3).collect();
        close(
            "MATLAB difference of integrate",
            &nums(lines.next()),
            &back,
            1e-13,
        );
        assert!(
            text.contains("quadrotor:notUnit"),
            "{text}{}",
            String::from_utf8_lossy(&o.stderr)
        );
    } else {
        assert!(
            std::env::var_os("UNICYCLE_REQUIRE_OCTAVE").is_none_or(|v| v != "1"),
            "Octave is required"
        );
    }
    // The interpreted path: hovering for 2 s at a heading, it stays (to 1e-9 m).
    let csv = dir.join("hover.csv");
    let mut args = vec![
        "simulate".to_string(),
        "cli/tests/data/quadrotor.toml".into(),
        "--init".into(),
        format!("base_qz={}", heading[2]),
        "--init".into(),
        format!("base_qw={}", heading[3]),
        "--init".into(),
        "base_z=1".into(),
    ];
    for f in ["f1", "f2", "f3", "f4"] {
        args.push("--input".into());
        args.push(format!("{f}={hover}"));
    }
    args.extend(["--t-end", "2", "--dt", "0.01", "--out"].map(String::from));
    args.push(csv.to_str().unwrap().into());
    let refs: Vec<&str> = args.iter().map(String::as_str).collect();
    let o = unicycle(&refs);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (head, rows) = csv_rows(&csv);
    let z = head.iter().position(|h| h == "base_z").unwrap();
    let last = rows.last().unwrap();
    close(
        "hover position",
        &last[z - 2..z + 1],
        &[0.0, 0.0, 1.0],
        1e-9,
    );
    // A quaternion typed off unit norm is made unit, saying so; a zero one is refused.
    let o = unicycle(&[
        "simulate",
        "cli/tests/data/quadrotor.toml",
        "--init",
        "base_qw=0.5",
        "--t-end",
        "0.1",
        "--dt",
        "0.01",
        "--out",
        dir.join("typed.csv").to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        o.status.success() && err.contains("normalized (its norm was 0.5)"),
        "{err}"
    );
    let o = unicycle(&[
        "simulate",
        "cli/tests/data/quadrotor.toml",
        "--init",
        "base_qw=0",
        "--t-end",
        "0.1",
        "--dt",
        "0.01",
        "--out",
        dir.join("bad.csv").to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success()
            && err.contains("quaternion base_qx, base_qy, base_qz, base_qw is zero"),
        "{err}"
    );
    assert!(
        !dir.join("bad.csv").exists(),
        "a refused run wrote its output"
    );
}

/// A free joint's model text is checked: a parent body, `at` or an axis on it, a body it
/// places with a frame of its own, and a body hanging from no joint are refused, saying so.
#[test]
fn free_joint_mistakes_are_refused_with_the_fix() {
    let dir = scratch("free-refused");
    let base =
        std::fs::read_to_string(common::run::root().join("cli/tests/data/quadrotor.toml")).unwrap();
    let cases = [
        (
            base.replace("parent = \"ground\"\nchild = \"airframe\"", "parent = \"ground\"\nchild = \"airframe\"\naxis = \"Z\""),
            "a free joint takes no 'axis'",
        ),
        (
            base.replace("name = \"airframe\"\nmass", "name = \"airframe\"\nframe = \"airframe\"\nmass"),
            "is placed by its free joint: it takes no frame",
        ),
        (
            base.replace("kind = \"free\"\n", ""),
            "no generalized coordinates (a body that flies or walks hangs from the ground by a joint of kind = \"free\")",
        ),
    ];
    for (k, (text, want)) in cases.iter().enumerate() {
        let file = dir.join(format!("bad{k}.toml"));
        std::fs::write(&file, text).unwrap();
        let o = unicycle(&[
            "derive",
            file.to_str().unwrap(),
            "--out",
            dir.join("o").to_str().unwrap(),
        ]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success() && err.contains(want), "case {k}: {err}");
        assert!(
            err.contains(&format!("bad{k}.toml:")),
            "case {k} names no file: {err}"
        );
    }
    // A body without a joint: the message names the free joint as the fix.
    let text = base.replace("[[joints]]\nname = \"base\"\nkind = \"free\"\nparent = \"ground\"\nchild = \"airframe\"\n", "")
        .replace("name = \"airframe\"\nmass", "name = \"airframe\"\nframe = \"f\"\nmass")
        .replace("[[bodies]]", "[[frames]]\nname = \"f\"\ntransform = \"Trans(0, 0, 0)\"\n\n[[bodies]]");
    let file = dir.join("nojoint.toml");
    std::fs::write(&file, text).unwrap();
    let o = unicycle(&[
        "derive",
        file.to_str().unwrap(),
        "--out",
        dir.join("o").to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("kind = \"free\""), "{err}");
}

/// Loads in ground axes (`in = "world"`): a lift of `m g` straight up at the centre holds the
/// quadrotor at any attitude; a ground-axes torque and a ground-axes force at a point of its
/// frame turn it as Euler's equations say, `I ω̇ = Rᵀ T + x × Rᵀ F` (at rest), `v̇ = Rᵀ (F/m + g)`.
#[test]
fn loads_in_ground_axes_turn_with_the_body() {
    let dir = scratch("free-world-loads");
    let base =
        std::fs::read_to_string(common::run::root().join("cli/tests/data/quadrotor.toml")).unwrap();
    let text = base.replace("inputs = [\"f1\", \"f2\", \"f3\", \"f4\"]", "inputs = [\"f1\", \"f2\", \"f3\", \"f4\", \"fx\", \"tz\", \"lift\"]")
        + "\n[[loads]]\nbody = \"airframe\"\nin = \"world\"\nforce = [\"0\", \"0\", \"lift\"]\n\n\
           [[loads]]\nbody = \"airframe\"\nin = \"world\"\nforce = [\"fx\", \"0\", \"0\"]\nforce_at = [\"0.1\", \"0.05\", \"-0.02\"]\ntorque = [\"0\", \"0\", \"tz\"]\n";
    let file = dir.join("quadrotor.toml");
    std::fs::write(&file, text).unwrap();
    let out = derive_emit(file.to_str().unwrap(), "c", &dir);
    let Some(exe) = c_driver(&out, "quadrotor", QUAD_DRIVER) else {
        return;
    };
    let q = [
        [0.0, 0.0, 1.0][..].to_vec(),
        turned([0.7, -1.3, 0.4]).to_vec(),
    ]
    .concat();
    let (m, g) = (1.2, 9.81);
    let lift = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, m * g];
    let turn = [0.0, 0.0, 0.0, 0.0, 0.8, 0.3, 0.0];
    let line = |f: &[f64]| {
        let all: Vec<String> = q
            .iter()
            .chain(&[0.0; 6])
            .chain(f)
            .chain(&[0.1])
            .map(|x| format!("{x:.17}"))
            .collect();
        all.join(" ") + "\n"
    };
    let text = run_with_input(&exe, &(line(&lift) + line(&turn).as_str()));
    let rows: Vec<Vec<f64>> = text
        .lines()
        .map(|l| l.split_whitespace().map(|x| x.parse().unwrap()).collect())
        .collect();
    close(
        "held by a lift in ground axes",
        &rows[0][1..7],
        &[0.0; 6],
        1e-13,
    );
    let r = rotation(&q[3..7]);
    let f = mat_t_vec(&r, [0.8, 0.0, 0.0]);
    let t = mat_t_vec(&r, [0.0, 0.0, 0.3]);
    let xf = cross([0.1, 0.05, -0.02], f);
    let gb = mat_t_vec(&r, [0.0, 0.0, -g]);
    let inertia = [0.011, 0.013, 0.021];
    let mut want: Vec<f64> = (0..3).map(|i| f[i] / m + gb[i]).collect();
    want.extend((0..3).map(|i| (t[i] + xf[i]) / inertia[i]));
    close("turned by ground-axes loads", &rows[1][1..7], &want, 1e-13);
}

/// The quadrotor linearized at hover in the tangent space (`2 · NV` states: a displacement and
/// a rotation in its axes, then its speeds) is the textbook one: `v̇_x = g θ_y`, `v̇_y = −g θ_x`,
/// and the thrusts' columns `1/m`, `± l/I`, `± k/I_z`.
#[test]
fn a_hovering_quadrotor_linearizes_in_the_tangent_space() {
    let dir = scratch("free-linearize");
    let hover = format!("{}", 1.2 * 9.81 / 4.0);
    let mut args = vec![
        "linearize",
        "cli/tests/data/quadrotor.toml",
        "--at",
        "base_z=1",
    ];
    let inputs: Vec<String> = ["f1", "f2", "f3", "f4"]
        .iter()
        .map(|f| format!("{f}={hover}"))
        .collect();
    for i in &inputs {
        args.extend(["--input", i.as_str()]);
    }
    let j = common::run::json_of(&args, &dir.join("lin.json"));
    let states: Vec<&str> = j["state"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s.as_str().unwrap())
        .collect();
    assert_eq!(
        &states[..6],
        &["base_tx", "base_ty", "base_tz", "base_rx", "base_ry", "base_rz"]
    );
    assert_eq!(states[6], "base_vx");
    let at = |m: &str, r: &str, c: usize| -> f64 {
        let r = states.iter().position(|s| *s == r).unwrap();
        j[m][r][c].as_f64().unwrap()
    };
    let (g, m, l, k) = (9.81, 1.2, 0.17, 0.016);
    let a = |r: &str, c: &str| at("A", r, states.iter().position(|s| *s == c).unwrap());
    let close = |got: f64, want: f64| assert!((got - want).abs() < 1e-12, "{got} against {want}");
    close(a("base_vx", "base_ry"), g);
    close(a("base_vy", "base_rx"), -g);
    close(a("base_tx", "base_vx"), 1.0);
    close(a("base_rz", "base_wz"), 1.0);
    close(a("base_vz", "base_rx"), 0.0);
    for c in 0..4 {
        close(at("B", "base_vz", c), 1.0 / m);
    }
    close(at("B", "base_wx", 1), l / 0.011);
    close(at("B", "base_wy", 0), -l / 0.013);
    close(at("B", "base_wz", 0), k / 0.021);
    close(at("B", "base_wz", 1), -k / 0.021);
}

/// LQR on the tangent space brings the quadrotor, tilted 0.2 rad and drifting at 0.5 m/s,
/// back to hover over the origin, level (its feedback on `q ⊖ q0`).
#[test]
fn lqr_brings_a_tilted_quadrotor_back_to_hover() {
    let dir = scratch("free-lqr");
    let csv = dir.join("lqr.csv");
    let hover = format!("{}", 1.2 * 9.81 / 4.0);
    let inputs: Vec<String> = ["f1", "f2", "f3", "f4"]
        .iter()
        .map(|f| format!("{f}={hover}"))
        .collect();
    let mut args = vec![
        "simulate",
        "cli/tests/data/quadrotor.toml",
        "--init",
        "base_qx=0.0998",
        "--init",
        "base_qw=0.995",
        "--init",
        "base_vx=0.5",
        "--controller",
        "lqr",
        "--t-end",
        "12",
        "--dt",
        "0.01",
        "--out",
        csv.to_str().unwrap(),
    ];
    for i in &inputs {
        args.extend(["--input", i.as_str()]);
    }
    let o = unicycle(&args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (head, rows) = csv_rows(&csv);
    let col = |n: &str| head.iter().position(|h| h == n).unwrap();
    let last = rows.last().unwrap();
    for (name, want) in [
        ("base_x", 0.0),
        ("base_y", 0.0),
        ("base_z", 0.0),
        ("base_qx", 0.0),
        ("base_qw", 1.0),
    ] {
        assert!(
            (last[col(name)] - want).abs() < 1e-3,
            "{name} = {} at the end",
            last[col(name)]
        );
    }
}

/// A free joint measured from a moving body: a cart pushed along X carries a passenger on a
/// free joint (its coordinates relative to the cart). Nothing passes between them, so the
/// passenger's centre flies the parabola of its start whatever pushes the cart, and the cart
/// moves as `F / M` alone.
#[test]
fn a_free_joint_from_a_moving_body_transmits_nothing() {
    let dir = scratch("free-passenger");
    let csv = dir.join("hop.csv");
    let o = unicycle(&[
        "simulate",
        "cli/tests/data/cart_passenger.toml",
        "--init",
        "hop_z=1",
        "--init",
        "hop_vx=0.3",
        "--init",
        "hop_vz=2",
        "--init",
        "hop_wy=1.5",
        "--input",
        "F=6",
        "--t-end",
        "1",
        "--dt",
        "0.001",
        "--out",
        csv.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (head, rows) = csv_rows(&csv);
    let col = |n: &str| head.iter().position(|h| h == n).unwrap();
    let (g, c) = (9.81, [0.05, 0.0, 0.02]);
    // At the start the centre is at (0, 0, 1) + c and moves at v + ω × c (the cart at rest).
    let w0 = [0.0, 1.5, 0.0];
    let wc = cross(w0, c);
    let (p0, v0) = ([c[0], 0.0, 1.0 + c[2]], [0.3 + wc[0], wc[1], 2.0 + wc[2]]);
    for r in &rows {
        let t = r[0];
        let rot = rotation(&r[col("hop_qx")..col("hop_qx") + 4]);
        let rc = mat_vec(&rot, c);
        let cart = r[col("s")];
        let centre: Vec<f64> = (0..3)
            .map(|i| [cart, 0.0, 0.0][i] + r[col("hop_x") + i] + rc[i])
            .collect();
        let want: Vec<f64> = (0..3)
            .map(|i| p0[i] + v0[i] * t - [0.0, 0.0, g / 2.0][i] * t * t)
            .collect();
        close("the passenger's centre", &centre, &want, 1e-9);
        close("the cart", &[cart], &[6.0 / 3.0 / 2.0 * t * t], 1e-9);
    }
}

/// A model file that imports a URDF floats it with `base = "free"`: Pinocchio's layout (the
/// base's seven, then the joints), and at rest in uniform gravity the whole robot falls as
/// one body (no internal force: its joints stay), `z = z₀ − g t²/2`.
#[test]
fn an_imported_urdf_floats_with_base_free() {
    let dir = scratch("free-import");
    std::fs::copy(
        common::run::root().join("examples/wheel-pendulum/models/hip_gripper.urdf"),
        dir.join("hip_gripper.urdf"),
    )
    .unwrap();
    let model = dir.join("floating.toml");
    std::fs::write(&model, "urdf = \"hip_gripper.urdf\"\nbase = \"free\"\n").unwrap();
    let csv = dir.join("fall.csv");
    let o = unicycle(&[
        "simulate",
        model.to_str().unwrap(),
        "--init",
        "base_z=2",
        "--t-end",
        "0.5",
        "--dt",
        "0.001",
        "--out",
        csv.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (head, rows) = csv_rows(&csv);
    assert_eq!(
        &head[1..8],
        &["base_x", "base_y", "base_z", "base_qx", "base_qy", "base_qz", "base_qw"]
    );
    // The joints: after the base's seven, before the speeds (`base_vx` first).
    let speeds = head.iter().position(|h| h == "base_vx").unwrap();
    assert!(speeds > 8, "{head:?}");
    let first = &rows[0];
    for r in &rows {
        let t = r[0];
        close("the base falls", &[r[3]], &[2.0 - 9.81 * t * t / 2.0], 1e-9);
        close("the joints stay", &r[8..speeds], &first[8..speeds], 1e-9);
    }
}
