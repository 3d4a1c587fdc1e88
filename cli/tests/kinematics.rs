//! The task-space functions (`frame_placement`, `frame_jacobian`, `frame_acceleration_bias`,
//! `center_of_mass`, `com_jacobian`, `centroidal_momentum_matrix`) of a double pendulum's
//! generated C and MATLAB against its closed form, their Jacobians against central finite
//! differences of the placements, `J̇ u` against the derivative of `J` along `u`, a frame out
//! of range refused. (The URDF robots are compared with Pinocchio in `urdf.rs`.)

mod common;

use std::process::Command;

use common::run::{c_driver, derive_emit, run_with_input, scratch, unicycle};

const DRIVER: &str = r#"
#include <stdio.h>
#include <math.h>
#include "double_pendulum.h"
static double p[DOUBLE_PENDULUM_NPARAMS];
static double_pendulum_model m;
static void place(const double q[2], int k, double R[9], double o[3]) {
    if (double_pendulum_frame_placement(&m, q, k, R, o)) { printf("fail\n"); }
}
int main(void) {
    const double q[2] = {0.4, -1.1}, u[2] = {0.8, 1.7}, h = 1e-6;
    double R[9], o[3], J[12], a[6], c[3], Jc[6], A[12], Rp[9], op[3], Rm[9], om[3];
    double Jp[12], Jm[12], R2[9], o2[3], J2[12], c2[3], Jc2[6];
    int k, i, j;
    double_pendulum_default_params(p);
    if (double_pendulum_init(&m, p)) return 2;
    printf("%d %d\n", double_pendulum_frame_placement(&m, q, 2, R, o),
           double_pendulum_frame_acceleration_bias(&m, q, u, -1, a));
    for (k = 0; k < DOUBLE_PENDULUM_NFRAMES; ++k) {
        place(q, k, R, o);
        double_pendulum_frame_jacobian(&m, q, k, J);
        double_pendulum_frame_acceleration_bias(&m, q, u, k, a);
        printf("%s", double_pendulum_frame_names(k));
        for (i = 0; i < 9; ++i) printf(" %.17g", R[i]);
        for (i = 0; i < 3; ++i) printf(" %.17g", o[i]);
        for (i = 0; i < 12; ++i) printf(" %.17g", J[i]);
        for (i = 0; i < 6; ++i) printf(" %.17g", a[i]);
        /* Finite differences: column j of J from the placements at q +- h e_j (the angular
           part from dR R^T), and J-dot u from J at q +- h u. */
        for (j = 0; j < 2; ++j) {
            double qp[2] = {q[0], q[1]}, qm[2] = {q[0], q[1]};
            qp[j] += h; qm[j] -= h;
            place(qp, k, Rp, op);
            place(qm, k, Rm, om);
            for (i = 0; i < 3; ++i) printf(" %.17g", (op[i] - om[i]) / (2 * h));
            {
                double W[9];
                int r, s, t;
                for (r = 0; r < 3; ++r) for (s = 0; s < 3; ++s) {
                    W[3 * r + s] = 0;
                    for (t = 0; t < 3; ++t) W[3 * r + s] += (Rp[3 * r + t] - Rm[3 * r + t]) / (2 * h) * R[3 * s + t];
                }
                printf(" %.17g %.17g %.17g", W[7], W[2], W[3]);
            }
        }
        {
            double qp[2] = {q[0] + h * u[0], q[1] + h * u[1]}, qm[2] = {q[0] - h * u[0], q[1] - h * u[1]};
            double_pendulum_frame_jacobian(&m, qp, k, Jp);
            double_pendulum_frame_jacobian(&m, qm, k, Jm);
            for (i = 0; i < 6; ++i)
                printf(" %.17g", ((Jp[2 * i] - Jm[2 * i]) * u[0] + (Jp[2 * i + 1] - Jm[2 * i + 1]) * u[1]) / (2 * h));
        }
        /* The placement and Jacobian again, in one pass. */
        if (double_pendulum_frame_kinematics(&m, q, k, R2, o2, J2)) { printf("fail\n"); }
        for (i = 0; i < 9; ++i) printf(" %.17g", R2[i]);
        for (i = 0; i < 3; ++i) printf(" %.17g", o2[i]);
        for (i = 0; i < 12; ++i) printf(" %.17g", J2[i]);
        printf("\n");
    }
    double_pendulum_center_of_mass(&m, q, c);
    double_pendulum_com_jacobian(&m, q, Jc);
    double_pendulum_centroidal_momentum_matrix(&m, q, A);
    for (i = 0; i < 3; ++i) printf("%.17g ", c[i]);
    for (i = 0; i < 6; ++i) printf("%.17g ", Jc[i]);
    for (i = 0; i < 12; ++i) printf("%.17g ", A[i]);
    double_pendulum_com_kinematics(&m, q, c2, Jc2);
    for (i = 0; i < 3; ++i) printf("%.17g ", c2[i]);
    for (i = 0; i < 6; ++i) printf("%.17g ", Jc2[i]);
    printf("%d\n", double_pendulum_frame_kinematics(&m, q, 2, R2, o2, J2));
    return 0;
}
"#;

fn close(what: &str, got: &[f64], want: &[f64], tol: f64) {
    assert_eq!(got.len(), want.len(), "{what}");
    for (i, (g, w)) in got.iter().zip(want).enumerate() {
        assert!(
            (g - w).abs() <= tol * (1.0 + w.abs()),
            "{what}[{i}]: {g} against {w}"
        );
    }
}

#[test]
fn double_pendulum_frames_match_closed_form() {
    let dir = scratch("kinematics");
    let out = derive_emit("cli/tests/data/double_pendulum.toml", "c,matlab", &dir);
    let Some(exe) = c_driver(&out, "double_pendulum", DRIVER) else {
        return;
    };
    let text = run_with_input(&exe, "");
    let lines: Vec<&str> = text.lines().collect();
    // Out of range: the error code, nothing else.
    assert_eq!(lines[0], "-7 -7", "frame out of range");
    let q = [0.4f64, -1.1];
    let (m1, m2, l1, a1, a2, i1, i2) = (1.0, 0.7, 0.6, 0.3, 0.25, 0.03, 0.02);
    let (s1, c1, s12, c12) = (
        q[0].sin(),
        q[0].cos(),
        (q[0] + q[1]).sin(),
        (q[0] + q[1]).cos(),
    );
    // RotY(b): x' = x cos b + z sin b, z' = −x sin b + z cos b; the links hang along −Z.
    let p1 = [-a1 * s1, 0.0, -a1 * c1];
    let p2 = [-l1 * s1 - a2 * s12, 0.0, -l1 * c1 - a2 * c12];
    let frames = [("link1", q[0], p1), ("link2", q[0] + q[1], p2)];
    for (k, (name, angle, p)) in frames.iter().enumerate() {
        let v: Vec<&str> = lines[1 + k].split(' ').collect();
        assert_eq!(v[0], *name);
        let x: Vec<f64> = v[1..].iter().map(|s| s.parse().unwrap()).collect();
        let (s, c) = (angle.sin(), angle.cos());
        close(
            &format!("{name} R"),
            &x[0..9],
            &[c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c],
            1e-14,
        );
        close(&format!("{name} p"), &x[9..12], p, 1e-14);
        // frame_kinematics: the same placement (closed form) and Jacobian in one pass.
        close(
            &format!("{name} frame_kinematics R"),
            &x[48..57],
            &[c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c],
            1e-14,
        );
        close(&format!("{name} frame_kinematics p"), &x[57..60], p, 1e-14);
        close(
            &format!("{name} frame_kinematics J"),
            &x[60..72],
            &x[12..24],
            1e-15,
        );
        // The Jacobian, row-major 6 x 2, against the finite differences (linear, angular
        // per column).
        let jac = &x[12..24];
        let fd = &x[30..42];
        for j in 0..2 {
            let col: Vec<f64> = (0..6).map(|r| jac[2 * r + j]).collect();
            close(
                &format!("{name} J column {j}"),
                &col,
                &fd[6 * j..6 * j + 6],
                1e-7,
            );
        }
        // Angular velocity about Y only: 1 per hinge the frame rides on.
        let second = if k == 0 { 0.0 } else { 1.0 };
        close(
            &format!("{name} J angular"),
            &jac[6..12],
            &[0.0, 0.0, 1.0, second, 0.0, 0.0],
            0.0,
        );
        close(&format!("{name} J-dot u"), &x[24..30], &x[42..48], 1e-6);
    }
    let x: Vec<f64> = lines[3]
        .split_whitespace()
        .map(|s| s.parse().unwrap())
        .collect();
    let mt = m1 + m2;
    let com: Vec<f64> = (0..3).map(|i| (m1 * p1[i] + m2 * p2[i]) / mt).collect();
    close("center of mass", &x[0..3], &com, 1e-14);
    // d/dt of the centres, per speed.
    let dp1 = [[-a1 * c1, 0.0], [0.0, 0.0], [a1 * s1, 0.0]];
    let dp2 = [
        [-l1 * c1 - a2 * c12, -a2 * c12],
        [0.0, 0.0],
        [l1 * s1 + a2 * s12, a2 * s12],
    ];
    let jc: Vec<f64> = (0..3)
        .flat_map(|r| (0..2).map(move |j| (m1 * dp1[r][j] + m2 * dp2[r][j]) / mt))
        .collect();
    close("com Jacobian", &x[3..9], &jc, 1e-14);
    // Centroidal: the linear momentum, then Σ (p − c) × m v + I ω about Y.
    let mut a = vec![0.0; 12];
    for j in 0..2 {
        for r in 0..3 {
            a[2 * r + j] = m1 * dp1[r][j] + m2 * dp2[r][j];
        }
        let w1 = if j == 0 { 1.0 } else { 0.0 };
        let h = |p: [f64; 3], dp: [[f64; 2]; 3], m: f64| {
            let (rx, rz) = (p[0] - com[0], p[2] - com[2]);
            // (r × v)_y = r_z v_x − r_x v_z
            m * (rz * dp[0][j] - rx * dp[2][j])
        };
        a[2 * 4 + j] = h(p1, dp1, m1) + h(p2, dp2, m2) + i1 * w1 + i2 * 1.0;
    }
    close("centroidal map", &x[9..21], &a, 1e-13);
    close("com_kinematics c", &x[21..24], &com, 1e-14);
    close("com_kinematics J", &x[24..30], &jc, 1e-14);
    assert_eq!(x[30], -7.0, "frame_kinematics out of range");
    // MATLAB/Octave, where installed: the same placement and an error out of range.
    let octave = Command::new("octave").arg("--version").output();
    if octave.is_err() {
        assert!(
            std::env::var_os("UNICYCLE_REQUIRE_OCTAVE").is_none_or(|v| v != "1"),
            "Octave is required"
        );
        return;
    }
    let script = "p = double_pendulum_default_params(); \
        [R, o] = double_pendulum_frame_placement(p, [0.4; -1.1], 2); \
        printf('%.15g %.15g %.15g %.15g\\n', R(1,3), o(1), o(3), double_pendulum_center_of_mass(p, [0.4; -1.1])(3)); \
        [R2, o2, J2] = double_pendulum_frame_kinematics(p, [0.4; -1.1], 2); [c2, Jc2] = double_pendulum_com_kinematics(p, [0.4; -1.1]); \
        printf('%.15g %.15g %.15g %.15g %.15g\\n', R2(1,3), o2(1), o2(3), J2(5,2), c2(3)); \
        try, double_pendulum_frame_placement(p, [0.4; -1.1], 3); catch e, disp(e.identifier); end";
    let o = Command::new("octave")
        .args(["--no-gui", "--quiet", "--eval", script])
        .current_dir(out.join("matlab/double_pendulum"))
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&o.stdout);
    let v: Vec<f64> = text
        .lines()
        .next()
        .unwrap_or_default()
        .split_whitespace()
        .map(|s| s.parse().unwrap())
        .collect();
    close("MATLAB", &v, &[s12, p2[0], p2[2], com[2]], 1e-13);
    let v2: Vec<f64> = text
        .lines()
        .nth(1)
        .unwrap_or_default()
        .split_whitespace()
        .map(|s| s.parse().unwrap())
        .collect();
    // Link 2's angular velocity about Y per unit b2_dot: J(5, 2) = 1.
    close(
        "MATLAB frame_kinematics, com_kinematics",
        &v2,
        &[s12, p2[0], p2[2], 1.0, com[2]],
        1e-13,
    );
    assert!(
        text.contains("double_pendulum:frame"),
        "MATLAB frame out of range: {text}{}",
        String::from_utf8_lossy(&o.stderr)
    );
}

/// The interpreted path (`unicycle kinematics`, the plan's tapes) gives the same closed form:
/// link 2's placement and angular Jacobian, the centre of mass and its Jacobian; a bundled
/// rolling model is told it has none.
#[test]
fn the_kinematics_command_interprets_the_same_functions() {
    let dir = scratch("kinematics-cli");
    let out = dir.join("kin.json");
    let o = unicycle(&[
        "kinematics",
        "cli/tests/data/double_pendulum.toml",
        "--at",
        "b1=0.4",
        "--at",
        "b2=-1.1",
        "--at",
        "b1_dot=0.8",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    let nums = |x: &serde_json::Value| -> Vec<f64> {
        x.as_array()
            .unwrap()
            .iter()
            .map(|e| e.as_f64().unwrap())
            .collect()
    };
    let q = [0.4f64, -1.1];
    let (m1, m2, l1, a1, a2) = (1.0, 0.7, 0.6, 0.3, 0.25);
    let (s1, c1, s12, c12) = (
        q[0].sin(),
        q[0].cos(),
        (q[0] + q[1]).sin(),
        (q[0] + q[1]).cos(),
    );
    let p1 = [-a1 * s1, 0.0, -a1 * c1];
    let p2 = [-l1 * s1 - a2 * s12, 0.0, -l1 * c1 - a2 * c12];
    let f = &v["frames"][1];
    assert_eq!(f["name"], "link2");
    close(
        "R",
        &nums(&f["R"]),
        &[c12, 0.0, s12, 0.0, 1.0, 0.0, -s12, 0.0, c12],
        1e-14,
    );
    close("origin", &nums(&f["origin"]), &p2, 1e-14);
    close(
        "angular",
        &nums(&f["jacobian"])[6..12],
        &[0.0, 0.0, 1.0, 1.0, 0.0, 0.0],
        0.0,
    );
    let com: Vec<f64> = (0..3)
        .map(|i| (m1 * p1[i] + m2 * p2[i]) / (m1 + m2))
        .collect();
    close("com", &nums(&v["com"]), &com, 1e-14);
    let jc = nums(&v["com_jacobian"]);
    let want = [
        (m1 * -a1 * c1 + m2 * (-l1 * c1 - a2 * c12)) / (m1 + m2),
        m2 * (-a2 * c12) / (m1 + m2),
    ];
    close("com Jacobian x", &jc[0..2], &want, 1e-14);
    let o = unicycle(&[
        "kinematics",
        "unicycle",
        "--out",
        dir.join("u.json").to_str().unwrap(),
    ]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && e.contains("no task-space kinematics"),
        "{e}"
    );
}
