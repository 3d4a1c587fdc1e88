//! A model large enough that `forward_dynamics_derivatives` solves its columns by loops after
//! the straight-line code (a 24-link spatial chain: `M` dense, about 81,000 operations of an
//! unrolled solve) and both derivatives take their pair terms by loops (300 pairs), their C
//! bodies cut into part functions (`--c-split 20000`), in every output: the C against central differences of its own `forward_dynamics` (the
//! articulated-body algorithm, which shares no code with the derivatives' solve) and
//! `inverse_dynamics` (the link-frame recursion, which shares none with the pair terms); the
//! interpreted path (`unicycle linearize`, whose `A` and `B` are the forward derivatives), the
//! generated Rust (which calls the runtime's `unicycle_dynamics::columns` and `pairs`),
//! MATLAB/Octave and the f32 C and Rust against the C.

mod common;

use std::process::Command;

use common::run::{c_driver, json_of, root, run_with_input, scratch, unicycle};

const N: usize = 24;

/// The spatial chain of `benches/chains_pinocchio.py`: the axes x, y, z in turn, each link's
/// centre of mass off its axis, the next joint 0.3 m along.
fn chain() -> String {
    let mut s = String::from(
        "<?xml version=\"1.0\"?>\n<robot name=\"chain24\">\n  <link name=\"base\"/>\n",
    );
    for k in 1..=N {
        let parent = if k == 1 {
            "base".to_string()
        } else {
            format!("link{}", k - 1)
        };
        let origin = if k == 1 {
            "0 0 0".to_string()
        } else {
            format!(
                "{:.2} {:.2} 0.3",
                0.02 * (k % 3) as f64,
                0.01 * (k % 2) as f64
            )
        };
        let axis = ["1 0 0", "0 1 0", "0 0 1"][(k - 1) % 3];
        let m = 1.0 + 0.13 * k as f64;
        let (ixx, iyy, izz) = (
            0.01 + 0.001 * k as f64,
            0.012 + 0.0013 * k as f64,
            0.008 + 0.0007 * k as f64,
        );
        s += &format!(
            "  <link name=\"link{k}\">\n    <inertial>\n      <origin xyz=\"{:.2} {:.3} 0.15\"/>\n      \
             <mass value=\"{m:.2}\"/>\n      <inertia ixx=\"{ixx:.4}\" ixy=\"0\" ixz=\"0\" iyy=\"{iyy:.4}\" \
             iyz=\"0\" izz=\"{izz:.4}\"/>\n    </inertial>\n  </link>\n  <joint name=\"j{k:02}\" \
             type=\"revolute\">\n    <parent link=\"{parent}\"/>\n    <child link=\"link{k}\"/>\n    \
             <origin xyz=\"{origin}\"/>\n    <axis xyz=\"{axis}\"/>\n    <limit lower=\"-3\" upper=\"3\" \
             effort=\"100\" velocity=\"10\"/>\n  </joint>\n",
            0.01 * (1 + k % 2) as f64,
            -0.015 * (1 + k % 3) as f64,
        );
    }
    s + "</robot>\n"
}

/// The state: every joint turned and moving, every input set (and, for the inverse
/// dynamics, every acceleration: the fourth).
fn state() -> (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>) {
    let q = (0..N).map(|i| 0.3 * ((i as f64) * 1.7).sin()).collect();
    let u = (0..N).map(|i| 0.5 * ((i as f64) * 0.9).cos()).collect();
    let tau = (0..N).map(|i| 0.2 * ((i as f64) * 2.3).sin()).collect();
    let udot = (0..N).map(|i| 0.7 * ((i as f64) * 1.3).cos()).collect();
    (q, u, tau, udot)
}

/// Prints `da_dq`, `da_du`, `da_dtau` (row-major), then each column of the three by central
/// differences of `forward_dynamics` (step 1e-6); then `dtau_dq`, `dtau_du` at the
/// accelerations (the fourth vector read), and each column of the two by central differences
/// of `inverse_dynamics`.
const DRIVER: &str = r#"
#include <stdio.h>
#include <string.h>
#include "chain24.h"
#define N CHAIN24_DOF
int main(void) {
    double p[CHAIN24_NPARAMS], q[N], u[N], tau[N], dq[N * N], du[N * N], dt[N * N];
    double x[4][N], ap[N], am[N], h = 1e-6;
    chain24_model m;
    int i, j, w;
    for (w = 0; w < 4; ++w) for (i = 0; i < N; ++i) if (scanf("%lf", &x[w][i]) != 1) return 3;
    memcpy(q, x[0], sizeof q); memcpy(u, x[1], sizeof u); memcpy(tau, x[2], sizeof tau);
    chain24_default_params(p);
    if (chain24_init(&m, p)) return 2;
    if (chain24_forward_dynamics_derivatives(&m, q, u, tau, dq, du, dt)) return 4;
    for (i = 0; i < N * N; ++i) printf("%.17g ", dq[i]);
    for (i = 0; i < N * N; ++i) printf("%.17g ", du[i]);
    for (i = 0; i < N * N; ++i) printf("%.17g ", dt[i]);
    printf("\n");
    for (w = 0; w < 3; ++w) {
        for (j = 0; j < N; ++j) {
            double xp[3][N], xm[3][N];
            memcpy(xp, x, sizeof x); memcpy(xm, x, sizeof x);
            xp[w][j] += h; xm[w][j] -= h;
            if (chain24_forward_dynamics(&m, xp[0], xp[1], xp[2], ap)) return 5;
            if (chain24_forward_dynamics(&m, xm[0], xm[1], xm[2], am)) return 5;
            for (i = 0; i < N; ++i) printf("%.17g ", (ap[i] - am[i]) / (2 * h));
        }
    }
    printf("\n");
    chain24_inverse_dynamics_derivatives(&m, q, u, x[3], dq, du);
    for (i = 0; i < N * N; ++i) printf("%.17g ", dq[i]);
    for (i = 0; i < N * N; ++i) printf("%.17g ", du[i]);
    printf("\n");
    for (w = 0; w < 2; ++w) {
        for (j = 0; j < N; ++j) {
            double xp[4][N], xm[4][N];
            memcpy(xp, x, sizeof x); memcpy(xm, x, sizeof x);
            xp[w][j] += h; xm[w][j] -= h;
            chain24_inverse_dynamics(&m, xp[0], xp[1], xp[3], ap);
            chain24_inverse_dynamics(&m, xm[0], xm[1], xm[3], am);
            for (i = 0; i < N; ++i) printf("%.17g ", (ap[i] - am[i]) / (2 * h));
        }
    }
    printf("\n");
    return 0;
}
"#;

/// The f32 C's `forward_dynamics_derivatives` at the state on standard input.
const F32_DRIVER: &str = r#"
#include <stdio.h>
#include "chain24_f32.h"
#define N CHAIN24_F32_DOF
int main(void) {
    double p[CHAIN24_F32_NPARAMS], v;
    float x[4][N], dq[N * N], du[N * N], dt[N * N];
    chain24_f32_model m;
    int i, w;
    for (w = 0; w < 4; ++w) for (i = 0; i < N; ++i) {
        if (scanf("%lf", &v) != 1) return 3;
        x[w][i] = (float)v;
    }
    chain24_f32_default_params(p);
    if (chain24_f32_init(&m, p)) return 2;
    if (chain24_f32_forward_dynamics_derivatives(&m, x[0], x[1], x[2], dq, du, dt)) return 4;
    for (i = 0; i < N * N; ++i) printf("%.9g ", dq[i]);
    for (i = 0; i < N * N; ++i) printf("%.9g ", du[i]);
    for (i = 0; i < N * N; ++i) printf("%.9g ", dt[i]);
    chain24_f32_inverse_dynamics_derivatives(&m, x[0], x[1], x[3], dq, du);
    for (i = 0; i < N * N; ++i) printf("%.9g ", dq[i]);
    for (i = 0; i < N * N; ++i) printf("%.9g ", du[i]);
    printf("\n");
    return 0;
}
"#;

/// The generated Rust's `forward_dynamics_derivatives` at the state `input` (`q u tau udot`),
/// built in a scratch crate on the runtime crate: `da_dq`, `da_du`, `da_dtau`, then the inverse
/// derivatives `dtau_dq`, `dtau_du` at `udot`, row-major, in f64 and in f32.
fn rust_values(out: &std::path::Path, dir: &std::path::Path, input: &str) -> (Vec<f64>, Vec<f64>) {
    let krate = dir.join("krate");
    std::fs::create_dir_all(krate.join("src")).unwrap();
    let dynamics = root().join("generated").canonicalize().unwrap();
    std::fs::write(
        krate.join("Cargo.toml"),
        format!(
            "[package]\nname = \"chain24\"\nversion = \"0.1.0\"\nedition = \"2021\"\n\n[dependencies]\nunicycle-dynamics = {{ path = {:?} }}\n\n[workspace]\n",
            dynamics.display().to_string()
        ),
    )
    .unwrap();
    let module = out.join("rust/chain24.rs").canonicalize().unwrap();
    let main = format!(
        "// The generated module's `crate::` paths, from the runtime crate.\n\
         pub use unicycle_dynamics::{{check_inputs, columns, lazy_pivot, pairs, trig, Error}};\n\
         #[path = {:?}]\n#[allow(dead_code, clippy::all)]\nmod model;\n\
         use std::io::Read;\n\
         fn main() {{\n\
         \x20   let mut s = String::new();\n\
         \x20   std::io::stdin().read_to_string(&mut s).unwrap();\n\
         \x20   let v: Vec<f64> = s.split_whitespace().map(|x| x.parse().unwrap()).collect();\n\
         \x20   let n = model::DOF;\n\
         \x20   let part = |k: usize| -> [f64; model::DOF] {{ std::array::from_fn(|i| v[k * n + i]) }};\n\
         \x20   let m = model::Model::new(model::Params::default()).unwrap();\n\
         \x20   let (dq, du, dt) = m.forward_dynamics_derivatives(&part(0), &part(1), &part(2)).unwrap();\n\
         \x20   let (iq, iu) = m.inverse_dynamics_derivatives(&part(0), &part(1), &part(3));\n\
         \x20   let all: Vec<String> = dq.iter().chain(&du).flatten().chain(dt.iter().flatten()).chain(iq.iter().chain(&iu).flatten()).map(|x| format!(\"{{x:e}}\")).collect();\n\
         \x20   println!(\"{{}}\", all.join(\" \"));\n\
         \x20   let m = model::f32::Model::new(model::Params::default()).unwrap();\n\
         \x20   let f = |k: usize| -> [f32; model::DOF] {{ part(k).map(|x| x as f32) }};\n\
         \x20   let (dq, du, dt) = m.forward_dynamics_derivatives(&f(0), &f(1), &f(2)).unwrap();\n\
         \x20   let (iq, iu) = m.inverse_dynamics_derivatives(&f(0), &f(1), &f(3));\n\
         \x20   let all: Vec<String> = dq.iter().chain(&du).flatten().chain(dt.iter().flatten()).chain(iq.iter().chain(&iu).flatten()).map(|x| format!(\"{{x:e}}\")).collect();\n\
         \x20   println!(\"{{}}\", all.join(\" \"));\n\
         }}\n",
        module.display().to_string()
    );
    std::fs::write(krate.join("src/main.rs"), main).unwrap();
    // The lock file of the workspace pins the same versions; the target folder is shared with
    // the user-crate tests.
    std::fs::copy(root().join("Cargo.lock"), krate.join("Cargo.lock")).unwrap();
    let o = Command::new(env!("CARGO"))
        .args(["build", "--offline", "--quiet"])
        .current_dir(&krate)
        .env("CARGO_TARGET_DIR", root().join("target/user-crates"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let exe = root().join("target/user-crates/debug/chain24");
    let text = run_with_input(&exe, input);
    let mut lines = text.lines().map(numbers);
    (
        lines.next().unwrap_or_default(),
        lines.next().unwrap_or_default(),
    )
}

fn numbers(line: &str) -> Vec<f64> {
    line.split_whitespace()
        .map(|v| v.parse().unwrap())
        .collect()
}

/// The largest `|a − b|` over the largest `|b|`.
fn relative(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    let scale = b.iter().fold(1e-300f64, |m, v| m.max(v.abs()));
    a.iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
        / scale
}

/// [`relative`] of the forward derivatives (the first `3 N²` entries) and of the inverse
/// ones (the rest), the larger.
fn relative_each(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    let k = 3 * N * N;
    relative(&a[..k], &b[..k]).max(relative(&a[k..], &b[k..]))
}

#[test]
fn derivatives_solved_by_loops_agree_everywhere() {
    let dir = scratch("columns");
    let urdf = dir.join("chain24.urdf");
    std::fs::write(&urdf, chain()).unwrap();
    let out = dir.join("out");
    let o = unicycle(&[
        "derive",
        urdf.to_str().unwrap(),
        "--emit",
        "c,matlab,rust",
        "--only",
        "forward_dynamics,forward_dynamics_derivatives,inverse_dynamics,inverse_dynamics_derivatives",
        "--c-split",
        "20000",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let c = std::fs::read_to_string(out.join("c/chain24.c")).unwrap();
    assert!(
        c.contains("chain24_columns(l_, d_, x_ + 0, 24);"),
        "the columns are not solved by loops"
    );
    for call in [
        "chain24_pairs(p_, x_, x_ + 576, -1.0);",
        "chain24_pairs(p_, dtau_dq, dtau_du, 1.0);",
    ] {
        assert!(
            c.contains(call),
            "the pair terms are not taken by loops: {call}"
        );
    }
    // Both derivatives' bodies (about 34,000 and 23,000 statements) cut into parts.
    for call in ["(m, q, u, tau, w);", "(m, q, u, udot, w);"] {
        assert!(c.contains(call), "the body is not cut into parts: {call}");
    }
    let (q, u, tau, udot) = state();
    let input: Vec<String> = q
        .iter()
        .chain(&u)
        .chain(&tau)
        .chain(&udot)
        .map(|v| format!("{v:.17e}"))
        .collect();
    let Some(exe) = c_driver(&out, "chain24", DRIVER) else {
        return;
    };
    let text = run_with_input(&exe, &input.join(" "));
    let mut lines = text.lines();
    let got = numbers(lines.next().unwrap());
    let fd = numbers(lines.next().unwrap());
    // The differences column by column, as the derivatives' row-major blocks.
    let mut want = vec![0.0; 3 * N * N];
    for w in 0..3 {
        for j in 0..N {
            for i in 0..N {
                want[w * N * N + i * N + j] = fd[(w * N + j) * N + i];
            }
        }
    }
    for (w, name) in ["da_dq", "da_du", "da_dtau"].iter().enumerate() {
        let r = relative(
            &got[w * N * N..(w + 1) * N * N],
            &want[w * N * N..(w + 1) * N * N],
        );
        eprintln!("C {name} against central differences: {r:.1e}");
        assert!(r < 1e-6, "C {name}: {r:e}");
    }
    // The inverse derivatives: line 3 against line 4, column by column.
    let inverse = numbers(lines.next().unwrap());
    let fd = numbers(lines.next().unwrap());
    for (w, name) in ["dtau_dq", "dtau_du"].iter().enumerate() {
        let want: Vec<f64> = (0..N * N)
            .map(|k| fd[(w * N + k % N) * N + k / N])
            .collect();
        let r = relative(&inverse[w * N * N..(w + 1) * N * N], &want);
        eprintln!("C {name} against central differences: {r:.1e}");
        assert!(r < 1e-7, "C {name}: {r:e}");
    }
    let got: Vec<f64> = got.into_iter().chain(inverse).collect();

    // The interpreted path: A = [0 I; da_dq da_du], B = [0; da_dtau].
    let mut args = vec!["linearize".to_string(), urdf.to_str().unwrap().to_string()];
    for i in 0..N {
        args.push("--at".into());
        args.push(format!("j{:02}={:.17e}", i + 1, q[i]));
        args.push("--at".into());
        args.push(format!("j{:02}_dot={:.17e}", i + 1, u[i]));
        args.push("--input".into());
        args.push(format!("tau_j{:02}={:.17e}", i + 1, tau[i]));
    }
    let refs: Vec<&str> = args.iter().map(String::as_str).collect();
    let lin = json_of(&refs, &dir.join("lin.json"));
    let row = |m: &serde_json::Value, r: usize| -> Vec<f64> {
        m[r].as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect()
    };
    let mut interpreted = vec![0.0; 3 * N * N];
    for i in 0..N {
        let a = row(&lin["A"], N + i);
        let b = row(&lin["B"], N + i);
        interpreted[i * N..(i + 1) * N].copy_from_slice(&a[..N]);
        interpreted[N * N + i * N..N * N + (i + 1) * N].copy_from_slice(&a[N..]);
        interpreted[2 * N * N + i * N..2 * N * N + (i + 1) * N].copy_from_slice(&b);
    }
    let r = relative(&interpreted, &got[..3 * N * N]);
    eprintln!("interpreted against C: {r:.1e}");
    assert!(r < 1e-11, "interpreted: {r:e}");

    // The generated Rust, in a crate of its own on the runtime crate (which solves the
    // columns with `unicycle_dynamics::columns`).
    let (rust, rust32) = rust_values(&out, &dir, &input.join(" "));
    let r = relative_each(&rust, &got);
    eprintln!("Rust against C: {r:.1e}");
    assert!(r < 1e-11, "Rust: {r:e}");

    // The f32 twins against the f64 C (measured 1.5e-3 in C: a 24-link chain's M is far from
    // the identity, and f32 carries about 7 digits).
    let exe32 = c_driver(&out, "chain24_f32", F32_DRIVER).expect("gcc ran above");
    let c32 = numbers(run_with_input(&exe32, &input.join(" ")).trim());
    for (name, v) in [("C f32", &c32), ("Rust f32", &rust32)] {
        assert_eq!(v.len(), got.len(), "{name}");
        let r = relative_each(v, &got);
        eprintln!("{name} against C: {r:.1e}");
        assert!(r < 1e-2, "{name}: {r:e}");
    }

    // MATLAB/Octave, where installed.
    if Command::new("octave").arg("--version").output().is_err() {
        assert!(
            std::env::var_os("UNICYCLE_REQUIRE_OCTAVE").is_none_or(|v| v != "1"),
            "Octave is required"
        );
        return;
    }
    let vec = |v: &[f64]| {
        let s: Vec<String> = v.iter().map(|x| format!("{x:.17e}")).collect();
        format!("[{}]'", s.join(", "))
    };
    let script = format!(
        "p = chain24_default_params(); [dq, du, dt] = chain24_forward_dynamics_derivatives(p, {q}, {u}, {t}); \
         [iq, iu] = chain24_inverse_dynamics_derivatives(p, {q}, {u}, {a}); \
         x = [reshape(dq', 1, []), reshape(du', 1, []), reshape(dt', 1, []), reshape(iq', 1, []), reshape(iu', 1, [])]; \
         printf('%.17g ', x); printf('\\n');",
        q = vec(&q),
        u = vec(&u),
        t = vec(&tau),
        a = vec(&udot)
    );
    let mfile = out.join("matlab/chain24/chain24_forward_dynamics_derivatives.m");
    assert!(
        std::fs::read_to_string(&mfile)
            .unwrap()
            .contains("% M X = B by loops"),
        "{}: the columns are not solved by loops",
        mfile.display()
    );
    let o = Command::new("octave")
        .args(["--no-gui", "--quiet", "--eval", &script])
        .current_dir(out.join("matlab/chain24"))
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{text}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let m = numbers(text.lines().next().unwrap_or_default());
    assert_eq!(m.len(), got.len(), "MATLAB");
    let r = relative_each(&m, &got);
    eprintln!("MATLAB against C: {r:.1e}");
    assert!(r < 1e-11, "MATLAB: {r:e}");
}
