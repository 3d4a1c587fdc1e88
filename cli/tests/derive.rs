//! `unicycle derive`: the bundled models, bad input named at its place, queuing for
//! Symbolica across processes, new models without Rust code, code in every language, methods
//! that disagree, the structured form and its verdict, help texts.

mod common;

use common::run::*;
#[allow(unused_imports)]
use std::path::{Path, PathBuf};
#[allow(unused_imports)]
use std::process::Command;

#[test]
fn derive_all_bundled_models() {
    let out = scratch("all");
    let o = unicycle(&["derive", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for m in common::MODELS {
        let text = std::fs::read_to_string(out.join(format!("{m}.lagrange.txt"))).unwrap();
        assert!(text.starts_with(&format!("# method: lagrange\n# {m}: equations of motion")));
        assert!(text.contains("M[psi,psi] = "));
        let ne = std::fs::read_to_string(out.join(format!("{m}.newton_euler.txt"))).unwrap();
        assert!(ne.contains("\nN = "), "{ne}");
    }
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn bad_input_names_file_line_column_and_leaves_no_output() {
    let dir = scratch("bad");
    for (name, bytes, expected) in bad_models() {
        let file = dir.join(format!("{name}.toml"));
        std::fs::write(&file, &bytes).unwrap();
        let out = dir.join(format!("out-{name}"));
        let o = derive_to(&file, &out);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{name}: accepted");
        assert!(
            !err.contains("panicked") && !err.contains("RUST_BACKTRACE"),
            "{name}: panic: {err}"
        );
        assert!(
            err.contains(expected),
            "{name}: expected '{expected}' in: {err}"
        );
        assert!(
            err.lines().count() <= 3,
            "{name}: error is not short: {err}"
        );
        if !name.starts_with("bad-") {
            let prefix = format!("error: {}:", file.display());
            let rest = err
                .strip_prefix(&prefix)
                .unwrap_or_else(|| panic!("{name}: no file in: {err}"));
            let mut parts = rest.splitn(3, ':');
            let line: usize = parts
                .next()
                .unwrap()
                .parse()
                .unwrap_or_else(|_| panic!("{name}: no line: {err}"));
            let col: usize = parts
                .next()
                .unwrap()
                .parse()
                .unwrap_or_else(|_| panic!("{name}: no column: {err}"));
            assert!(line >= 1 && col >= 1);
        }
        assert!(files_in(&out).is_empty(), "{name}: left files in --out");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn error_positions_point_at_the_mistake() {
    let dir = scratch("pos");
    for (name, bytes, _) in bad_models() {
        let text = String::from_utf8_lossy(&bytes).into_owned();
        let (needle, col_of) = match name {
            "symbol" => ("mass = \"m3\"", "m3"),
            "paren" => ("rate = \"R*cos(phi*psi_dot\"", "(phi"),
            "transform" => ("RotW", "RotW"),
            _ => continue,
        };
        let line_no = text.lines().position(|l| l.contains(needle)).unwrap() + 1;
        let line = text.lines().nth(line_no - 1).unwrap();
        let col = line.find(col_of).unwrap() + 1;
        let file = dir.join(format!("{name}.toml"));
        std::fs::write(&file, &bytes).unwrap();
        let o = derive_to(&file, &dir.join("o"));
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            err.contains(&format!("{}:{line_no}:{col}:", file.display())),
            "{name}: want {line_no}:{col} in {err}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn two_processes_queue_and_agree() {
    let dir = scratch("procs");
    let spawn = |sub: &str| {
        Command::new(env!("CARGO_BIN_EXE_unicycle"))
            .args([
                "derive",
                "models/unicycle.toml",
                "--out",
                dir.join(sub).to_str().unwrap(),
            ])
            .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
            .stdout(std::process::Stdio::null())
            .spawn()
            .expect("spawn")
    };
    let (a, b) = (spawn("a"), spawn("b"));
    let (a, b) = (a.wait_with_output().unwrap(), b.wait_with_output().unwrap());
    assert!(
        a.status.success() && b.status.success(),
        "a process failed (aborted?)"
    );
    let ta = std::fs::read(dir.join("a/unicycle.lagrange.txt")).unwrap();
    let tb = std::fs::read(dir.join("b/unicycle.lagrange.txt")).unwrap();
    assert_eq!(ta, tb);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_new_model_needs_no_rust_code() {
    let text = mast_model();
    let dir = scratch("fourth");
    let file = dir.join("wheel_with_mast.toml");
    std::fs::write(&file, text).unwrap();
    let o = derive_to(&file, &dir);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = std::fs::read_to_string(dir.join("wheel_with_mast.lagrange.txt")).unwrap();
    // The mast adds mm (R + h)^2 to the tilt inertia and mm g (R + h) to the gravity term.
    assert!(out.contains("M[theta,theta] = "), "{out}");
    let theta_row = out.lines().find(|l| l.starts_with("G[theta]")).unwrap();
    assert!(theta_row.contains("g*h*mm*sin(theta)"), "{theta_row}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn emit_prints_a_new_model_in_c_and_matlab() {
    let dir = scratch("emit");
    let file = dir.join("wheel_with_mast.toml");
    std::fs::write(&file, mast_model()).unwrap();
    let out = dir.join("out");
    let o = unicycle(&[
        "derive",
        file.to_str().unwrap(),
        "--emit",
        "c,matlab,rust",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in [
        "c/wheel_with_mast.h",
        "c/wheel_with_mast.c",
        "c/wheel_with_mast_f32.c",
        "matlab/wheel_with_mast/wheel_with_mast_forward_dynamics.m",
        "rust/wheel_with_mast.rs",
    ] {
        assert!(out.join(f).is_file(), "missing {f}");
    }
    // The C compiles as strictly as the bundled models' does.
    for unit in ["wheel_with_mast", "wheel_with_mast_f32"] {
        let c = Command::new("gcc")
            .args([
                "-std=c99",
                "-O2",
                "-Wall",
                "-Wextra",
                "-Werror",
                "-pedantic",
                "-c",
            ])
            .arg(out.join(format!("c/{unit}.c")))
            .arg("-o")
            .arg(dir.join(format!("{unit}.o")))
            .output()
            .expect("gcc runs");
        assert!(c.status.success(), "{}", String::from_utf8_lossy(&c.stderr));
    }
    let header = std::fs::read_to_string(out.join("c/wheel_with_mast.h")).unwrap();
    assert!(
        header.contains("#define WHEEL_WITH_MAST_NPARAMS 9"),
        "{header}"
    );
    // An unknown language is refused before anything is written.
    let bad = dir.join("bad");
    let o = unicycle(&[
        "derive",
        file.to_str().unwrap(),
        "--emit",
        "c,fortran",
        "--out",
        bad.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--emit fortran: unknown language"));
    assert!(!bad.exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn methods_that_disagree_fail_the_run() {
    // The rod's joint placed at its own centre: Newton–Euler would no longer describe the
    // machine of the frames. The loader now refuses the joint where it is written, before the
    // methods part (derive/tests/newton_euler.rs still sees their disagreement named); the
    // run fails and writes nothing.
    let good = std::fs::read_to_string(common::model_path("wheel_frame")).unwrap();
    let bad = good.replacen(
        "child = \"rod\"\nat = \"WCF\"",
        "child = \"rod\"\nat = \"LCF\"",
        1,
    );
    assert_ne!(good, bad);
    let dir = scratch("disagree");
    let file = dir.join("wheel_frame.toml");
    std::fs::write(&file, bad).unwrap();
    let out = dir.join("out");
    let o = derive_to(&file, &out);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("wheel_frame.toml:109:6: joint 'axle': its point (the origin of frame 'LCF') moves relative to its parent 'wheel'"),
        "{err}"
    );
    assert!(files_in(&out).is_empty());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn every_subcommand_help_shows_an_example() {
    for sub in ["derive", "simulate", "linearize", "family"] {
        let o = unicycle(&[sub, "--help"]);
        let text = String::from_utf8_lossy(&o.stdout);
        assert!(o.status.success());
        assert!(
            text.contains("Example") && text.contains(&format!("unicycle {sub} ")),
            "{sub}: {text}"
        );
        // Help serves every model: no word of one model's parts.
        for word in ["disk", "τ1", "lateral", "wheel τ2"] {
            assert!(
                !text.contains(word),
                "{sub} --help speaks of '{word}': {text}"
            );
        }
    }
}

#[test]
fn a_large_model_is_derived_in_structured_form_and_says_how_it_was_checked() {
    let dir = scratch("structured");
    let file = dir.join("chain.toml");
    let o = unicycle(&["family", "--links", "4", "--out", file.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = dir.join("out");
    let o = unicycle(&[
        "derive",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--emit",
        "rust,c",
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(
        err.contains("wheel_chain_4: Newton-Euler = Lagrange: exact randomized identity test"),
        "{err}"
    );
    assert!(
        err.contains("chance that unequal equations pass <= "),
        "{err}"
    );
    let ne = std::fs::read_to_string(out.join("wheel_chain_4.newton_euler.txt")).unwrap();
    assert!(ne.starts_with("# method: newton_euler, structured"), "{ne}");
    assert!(
        ne.contains("\nM[beta4,beta4] = ") && ne.contains("\nS4_Z = "),
        "{ne}"
    );
    assert!(out.join("rust/wheel_chain_4.rs").is_file());
    assert!(out.join("c/wheel_chain_4.c").is_file());
    // The equations document of a structured model: every entry of M (upper triangle), C,
    // G, Q and the reactions over shared subexpressions, with the identity test's verdict.
    let o = unicycle(&[
        "derive",
        file.to_str().unwrap(),
        "--docs",
        dir.join("docs").to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let doc = std::fs::read_to_string(dir.join("docs/wheel_chain_4.md")).unwrap();
    let n = 7; // psi, theta, phi and four links
    assert_eq!(doc.matches("$$M_{").count(), n * (n + 1) / 2, "{doc}");
    for part in ["$$C_{", "$$G_{", "$$Q_{"] {
        assert_eq!(doc.matches(part).count(), n, "{part}");
    }
    assert!(doc.contains("$$t_{1} = ") && doc.contains("chance that unequal equations pass"));
    let o = unicycle(&["family", "--links", "0", "--out", file.to_str().unwrap()]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("from 1 to 61 links"));
    let _ = std::fs::remove_dir_all(&dir);
}

/// `unicycle derive NAME` takes a bundled model's name, as `simulate` and `linearize` do; an
/// unknown name lists the bundled ones.
#[test]
fn derive_takes_a_bundled_name() {
    let dir = scratch("by-name");
    let o = unicycle(&["derive", "wheel", "--out", dir.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(dir.join("wheel.lagrange.txt").is_file());
    let o = unicycle(&["derive", "nosuch", "--out", dir.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("bundled: wheel, wheel_frame"));
}
