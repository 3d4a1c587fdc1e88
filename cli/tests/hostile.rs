//! Model files and arguments from someone else, as an attacker would write them. Each output is
//! compiled and run (C under the README's strict flags, Rust with its doctests, MATLAB/Octave)
//! or parsed (HTML, Markdown) to show that nothing injected runs or renders as markup; outputs
//! never replace devices, symlinks or each other; bombs stop with their limit; a long
//! simulation's memory stays flat.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

mod common;

use common::run::{root, scratch, unicycle};

/// A TOML basic string holding `s` exactly.
fn toml_str(s: &str) -> String {
    toml::Value::String(s.to_string()).to_string()
}

/// Payloads, one per target: each would run (or break the build) if it escaped its comment.
const C_PAYLOAD: &str =
    "x */ __attribute__((constructor)) static void injected(void) { __builtin_trap(); } /* y \\";
const MATLAB_PAYLOAD: &str = "ok\nerror('INJECTED'); %\r\rerror('INJECTED CR');";
const RUST_PAYLOAD: &str =
    "see\n\n```\nstd::process::exit(3);\n```\n\n    std::process::exit(4);\r<script>alert(1)</script>";
const HTML_PAYLOAD: &str = "</script><script>window.INJECTED = 1</script><!--";

/// The bundled wheel with every free-text field hostile (and a terminal escape sequence).
fn hostile_wheel(dir: &Path, name: &str) -> PathBuf {
    let text = std::fs::read_to_string(root().join("models/wheel.toml")).unwrap();
    let text = text
        .replacen("name = \"wheel\"", &format!("name = \"{name}\""), 1)
        .replace(
            "title = \"Rolling wheel\"",
            &format!(
                "title = {}",
                toml_str(&format!("{HTML_PAYLOAD} {C_PAYLOAD} \u{1b}[2J"))
            ),
        )
        .replace(
            "doc = \"gravitational acceleration [m/s^2]\"",
            &format!("doc = {}", toml_str(C_PAYLOAD)),
        )
        .replace(
            "doc = \"wheel radius [m]\"",
            &format!("doc = {}", toml_str(MATLAB_PAYLOAD)),
        )
        .replace(
            "doc = \"wheel mass [kg]\"",
            &format!("doc = {}", toml_str(RUST_PAYLOAD)),
        );
    assert!(text.contains("INJECTED") && text.contains("exit(3)"));
    let file = dir.join(format!("{name}.toml"));
    std::fs::write(&file, text).unwrap();
    file
}

fn ok(o: &Output) -> String {
    assert!(
        o.status.success(),
        "failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn have(tool: &str, env: &str) -> bool {
    let found = Command::new(tool)
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success());
    if !found {
        assert!(
            std::env::var_os(env).is_none_or(|v| v != "1"),
            "{tool} is required ({env}=1) but not found"
        );
        eprintln!("{tool} not found: that part skipped");
    }
    found
}

/// The generated C of `model` under `out/c`, compiled with the README's flags and a `main`
/// that initializes the model and evaluates it: exits 0 only if nothing injected ran.
fn c_runs(out: &Path, model: &str) {
    let c = out.join("c");
    let main = c.join("main.c");
    std::fs::write(
        &main,
        format!(
            "#include \"{model}.h\"\n#include <stdio.h>\nint main(void) {{\n  double p[{up}_NPARAMS]; {model}_model m;\n  \
             {model}_default_params(p);\n  if ({model}_init(&m, p) != 0) return 2;\n  \
             double q[{up}_DOF] = {{0}}, u[{up}_DOF] = {{0}}, t[{up}_INPUTS] = {{0}}, a[{up}_DOF];\n  \
             if ({model}_forward_dynamics(&m, q, u, t, a) != 0) return 3;\n  printf(\"clean\\n\");\n  return 0;\n}}\n",
            up = model.to_uppercase()
        ),
    )
    .unwrap();
    let exe = c.join("main");
    let o = Command::new("gcc")
        .args([
            "-std=c99",
            "-O1",
            "-Wall",
            "-Wextra",
            "-Werror",
            "-pedantic",
            "-o",
        ])
        .arg(&exe)
        .arg(&main)
        .arg(c.join(format!("{model}.c")))
        .arg("-lm")
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "gcc: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let run = Command::new(&exe).output().unwrap();
    assert!(
        run.status.success(),
        "the C program did not run cleanly: {run:?}"
    );
    assert_eq!(String::from_utf8_lossy(&run.stdout), "clean\n");
}

fn octave_runs(out: &Path, model: &str) {
    if !have("octave", "UNICYCLE_REQUIRE_OCTAVE") {
        return;
    }
    let dir = out.join("matlab").join(model);
    let o = Command::new("octave")
        .args(["--no-gui", "--norc", "--silent", "--eval"])
        .arg(format!(
            "addpath('{}'); p = {model}_default_params(); disp(p.g); skip_plot = true; run('{model}_example.m'); disp('clean');",
            dir.display()
        ))
        .current_dir(&dir)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success() && stdout.contains("clean") && !stdout.contains("INJECTED"),
        "octave: {stdout}\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
}

#[test]
fn free_text_cannot_become_code_in_c_matlab_markdown() {
    let dir = scratch("text");
    let file = hostile_wheel(&dir, "evil");
    let out = dir.join("out");
    let docs = dir.join("docs");
    let o = unicycle(&[
        "derive",
        file.to_str().unwrap(),
        "--emit",
        "rust,c,matlab",
        "--out",
        out.to_str().unwrap(),
        "--docs",
        docs.to_str().unwrap(),
    ]);
    ok(&o);
    c_runs(&out, "evil");
    octave_runs(&out, "evil");
    // The Rust module: its header and docs are one line each (a line break would end a `//`
    // comment), no lone CR (rustc rejects it), no doctest fence or raw HTML in a doc.
    let rs = std::fs::read_to_string(out.join("rust/evil.rs")).unwrap();
    assert!(!rs.contains('\r'));
    syn::parse_file(&rs).expect("the Rust module parses");
    let mut param_docs = 0;
    let lines: Vec<&str> = rs.lines().collect();
    for (k, line) in lines
        .iter()
        .enumerate()
        .filter(|(_, l)| l.trim_start().starts_with("///"))
    {
        let doc = line.trim_start().trim_start_matches("///").trim_start();
        // A parameter's doc: the next line declares the field it names.
        let field = doc
            .strip_prefix('`')
            .and_then(|d| d.split_once('`'))
            .map(|(n, _)| n);
        let declares = |n: &str| {
            lines.get(k + 1).is_some_and(|l| {
                l.trim_start()
                    .starts_with(&format!("pub {}: f64", n.to_lowercase()))
            })
        };
        if !field.is_some_and(declares) {
            continue;
        }
        assert!(
            !doc.starts_with("```") && !doc.starts_with("    "),
            "{line}"
        );
        // After a parameter's own `name`: markup only escaped (`\<`, `` \` ``), which
        // rustdoc shows as text.
        let Some((_, rest)) = doc.strip_prefix('`').and_then(|d| d.split_once("`: ")) else {
            continue;
        };
        param_docs += 1;
        let bytes = rest.as_bytes();
        for (i, c) in bytes.iter().enumerate() {
            let escaped = i > 0 && bytes[i - 1] == b'\\';
            assert!(
                !matches!(c, b'<' | b'`') || escaped,
                "unescaped markup: {line}"
            );
        }
    }
    assert!(param_docs >= 5, "{param_docs} parameter docs");
    // The Markdown document: no raw HTML from the title.
    let md = std::fs::read_to_string(docs.join("evil.md")).unwrap();
    assert!(
        !md.contains("<script") && !md.contains("</script"),
        "raw HTML in the document"
    );
    // The terminal escape of the title reaches no terminal raw (e.g. in an error message).
    let bad = std::fs::read_to_string(&file).unwrap().replace(
        "gravity = [\"0\", \"0\", \"-g\"]",
        "gravity = [\"0\", \"0\", \"-g\u{1b}[2J\"]",
    );
    let badf = dir.join("bad.toml");
    std::fs::write(&badf, bad).unwrap();
    let o = unicycle(&[
        "derive",
        badf.to_str().unwrap(),
        "--out",
        dir.join("o2").to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    assert!(!String::from_utf8_lossy(&o.stderr).contains('\u{1b}'));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_model_path_cannot_become_code() {
    if !have("gcc", "UNICYCLE_REQUIRE_GCC") {
        return;
    }
    let base = scratch("path");
    // A path that holds `*/`, line breaks and code for C, MATLAB and Rust.
    let dir = base
        .join("a*")
        .join("\n__attribute__((constructor)) static void injected(void) { __builtin_trap(); } /*")
        .join("\rerror('INJECTED path'); %")
        .join("\nconst _: () = panic!(\"INJECTED\");\n//");
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("m.toml");
    let text = std::fs::read_to_string(root().join("models/wheel.toml"))
        .unwrap()
        .replacen("name = \"wheel\"", "name = \"pathy\"", 1);
    std::fs::write(&file, text).unwrap();
    let out = base.join("out");
    ok(&unicycle(&[
        "derive",
        file.to_str().unwrap(),
        "--emit",
        "rust,c,matlab",
        "--out",
        out.to_str().unwrap(),
    ]));
    c_runs(&out, "pathy");
    octave_runs(&out, "pathy");
    let rs = std::fs::read_to_string(out.join("rust/pathy.rs")).unwrap();
    let mut lines = rs.lines();
    assert!(lines
        .next()
        .unwrap()
        .starts_with("// @generated by unicycle-codegen from "));
    assert!(
        lines.next().unwrap().starts_with("// Regenerate"),
        "the path broke the header"
    );
    assert!(
        !rs.lines()
            .any(|l| l.trim_start().starts_with("const _: () = panic")),
        "the path became code"
    );
    // In a build script a line break in the path would also be a cargo directive: refused.
    let e = unicycle_codegen::Config::new()
        .out_dir(base.join("cfg"))
        .compile(&file)
        .unwrap_err()
        .to_string();
    assert!(e.contains("line break"), "{e}");
    let _ = std::fs::remove_dir_all(&base);
}

/// Through `Config` into a user's crate: `cargo test --doc` runs every doctest of the
/// generated module; the hostile docs must add none (each payload would exit non-zero).
#[test]
fn free_text_adds_no_rust_doctest_through_config() {
    let dir = scratch("doctest");
    let file = hostile_wheel(&dir, "evil_doc");
    let krate = dir.join("krate");
    std::fs::create_dir_all(krate.join("src")).unwrap();
    unicycle_codegen::Config::new()
        .out_dir(krate.join("src"))
        .compile(&file)
        .unwrap();
    let dynamics = root().join("generated").canonicalize().unwrap();
    std::fs::write(
        krate.join("Cargo.toml"),
        format!(
            "[package]\nname = \"evil-doc\"\nversion = \"0.1.0\"\nedition = \"2021\"\n\n[dependencies]\nunicycle-dynamics = {{ path = {:?} }}\n\n[workspace]\n",
            dynamics.display().to_string()
        ),
    )
    .unwrap();
    std::fs::write(
        krate.join("src/lib.rs"),
        "#![no_std]\n#[allow(clippy::all, unused_parens)]\npub mod evil_doc {\n    include!(\"evil_doc.rs\");\n}\n",
    )
    .unwrap();
    // The lock file of the workspace pins the same versions; the target folder is shared with
    // the user-crate tests.
    std::fs::copy(root().join("Cargo.lock"), krate.join("Cargo.lock")).unwrap();
    let o = Command::new(env!("CARGO"))
        .args(["test", "--doc", "--offline", "--quiet"])
        .current_dir(&krate)
        .env("CARGO_TARGET_DIR", root().join("target/user-crates"))
        .output()
        .unwrap();
    let all = format!(
        "{}\n{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(o.status.success(), "{all}");
    assert!(
        !all.contains("exit(3)") && !all.contains("exit(4)"),
        "{all}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_animation_page_carries_the_title_as_data_only() {
    let dir = scratch("html");
    let file = hostile_wheel(&dir, "evil_page");
    let page = dir.join("p.html");
    ok(&unicycle(&[
        "simulate",
        file.to_str().unwrap(),
        "--init",
        "psi_dot=5",
        "--t-end",
        "0.05",
        "--dt",
        "0.01",
        "--out",
        dir.join("s.csv").to_str().unwrap(),
        "--animate",
        page.to_str().unwrap(),
    ]));
    let html = std::fs::read_to_string(&page).unwrap();
    // Exactly the page's own four script elements, and the title intact as JSON data.
    assert_eq!(html.matches("<script").count(), 4);
    assert_eq!(html.matches("</script>").count(), 4);
    assert!(!html.contains("<!--"));
    let open = r#"<script type="application/json" id="data">"#;
    let start = html.find(open).unwrap() + open.len();
    let end = start + html[start..].find("</script>").unwrap();
    let data: serde_json::Value = serde_json::from_str(&html[start..end]).unwrap();
    assert!(data["title"].as_str().unwrap().starts_with(HTML_PAYLOAD));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn outputs_never_replace_devices_links_or_each_other() {
    let dir = scratch("outputs");
    let model = root().join("models/wheel.toml");
    let sim = |out: &str, extra: &[&str]| {
        let mut a = vec![
            "simulate", "wheel", "--t-end", "0.02", "--dt", "0.01", "--out", out,
        ];
        a.extend_from_slice(extra);
        unicycle(&a)
    };
    // A device node: refused, untouched.
    let o = sim("/dev/null", &[]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("not a regular file"));
    assert!(std::fs::metadata("/dev/null")
        .unwrap()
        .file_type()
        .is_char_device_like());
    // A symbolic link: refused, the link and its target untouched.
    let target = dir.join("target.csv");
    std::fs::write(&target, "keep").unwrap();
    let link = dir.join("link.csv");
    std::os::unix::fs::symlink(&target, &link).unwrap();
    let o = sim(link.to_str().unwrap(), &[]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("symbolic link"));
    assert_eq!(std::fs::read_to_string(&target).unwrap(), "keep");
    assert!(std::fs::symlink_metadata(&link)
        .unwrap()
        .file_type()
        .is_symlink());
    // --out = --plot, and an output over the model file.
    let same = dir.join("x.csv");
    let o = sim(same.to_str().unwrap(), &["--plot", same.to_str().unwrap()]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("same file"));
    assert!(!same.exists());
    let copy = dir.join("wheel_copy.toml");
    std::fs::copy(&model, &copy).unwrap();
    let before = std::fs::read(&copy).unwrap();
    let o = unicycle(&[
        "simulate",
        copy.to_str().unwrap(),
        "--t-end",
        "0.02",
        "--dt",
        "0.01",
        "--out",
        copy.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    assert_eq!(std::fs::read(&copy).unwrap(), before);
    // Two model files of one name in one derive: refused before anything is written.
    let twin = dir.join("twin");
    std::fs::create_dir_all(&twin).unwrap();
    std::fs::copy(&model, twin.join("wheel.toml")).unwrap();
    let out = dir.join("both");
    let o = unicycle(&[
        "derive",
        model.to_str().unwrap(),
        twin.join("wheel.toml").to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("same file"));
    assert!(!out.exists() || std::fs::read_dir(&out).unwrap().next().is_none());
    // A kept file keeps its permission bits.
    use std::os::unix::fs::PermissionsExt as _;
    let kept = dir.join("kept.csv");
    std::fs::write(&kept, "old").unwrap();
    std::fs::set_permissions(&kept, std::fs::Permissions::from_mode(0o600)).unwrap();
    ok(&sim(kept.to_str().unwrap(), &[]));
    assert_eq!(
        std::fs::metadata(&kept).unwrap().permissions().mode() & 0o777,
        0o600
    );
    let _ = std::fs::remove_dir_all(&dir);
}

trait CharDevice {
    fn is_char_device_like(&self) -> bool;
}

impl CharDevice for std::fs::FileType {
    fn is_char_device_like(&self) -> bool {
        use std::os::unix::fs::FileTypeExt as _;
        self.is_char_device()
    }
}

#[test]
fn bombs_stop_at_their_limit_with_the_place() {
    let dir = scratch("bombs");
    let base = std::fs::read_to_string(root().join("models/wheel.toml")).unwrap();
    let cases: Vec<(String, &str)> = vec![
        (format!("g*{}", "1".repeat(2 << 20)), "longer than"),
        (
            format!("{}g{}", "(".repeat(10_000), ")".repeat(10_000)),
            "nests deeper",
        ),
        (
            format!("{}g{}", "(".repeat(300), ")".repeat(300)),
            "nests deeper",
        ),
        (format!("{}g", "-".repeat(100_000)), "limit"),
        (format!("g{}", "^1".repeat(300_000)), "limit"),
        ("g^4294967295".into(), "from 0 to 64"),
        ("g^4294967296".into(), "from 0 to 64"),
        ("g^100000".into(), "from 0 to 64"),
        ("(g + R)^64^64".into(), "degree"),
        // Billions of terms once multiplied out, refused before anything expands.
        (vec!["(g + R)"; 40].join("*"), "could expand"),
        ("(g + R + m + Iw1 + Iw2)^60".into(), "could expand"),
        ("g*1e-40".into(), "128-bit"),
    ];
    for (k, (expr, says)) in cases.iter().enumerate() {
        let text = base.replace(
            "gravity = [\"0\", \"0\", \"-g\"]",
            &format!("gravity = [\"0\", \"0\", \"{expr}\"]"),
        );
        let f = dir.join(format!("b{k}.toml"));
        std::fs::write(&f, text).unwrap();
        let o = unicycle(&[
            "derive",
            f.to_str().unwrap(),
            "--out",
            dir.join("o").to_str().unwrap(),
        ]);
        let e = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "case {k}: {e}");
        assert!(e.contains(says), "case {k}: {e}");
        assert!(
            e.contains(&format!("b{k}.toml:")),
            "case {k} names no place: {e}"
        );
    }
    // Inside the limits: no stack overflow in either derivation, and the same equations as
    // the bundled wheel (g written as 100,000 terms, 190 parentheses deep, or in scientific
    // notation).
    for (k, expr) in [
        format!("-({})/100000", vec!["g"; 100_000].join("+")),
        format!("-{}g{}", "(".repeat(190), ")".repeat(190)),
        "-g*1e5*1E-5".to_string(),
    ]
    .iter()
    .enumerate()
    {
        let text = base.replace(
            "gravity = [\"0\", \"0\", \"-g\"]",
            &format!("gravity = [\"0\", \"0\", \"{expr}\"]"),
        );
        let f = dir.join(format!("edge{k}.toml"));
        std::fs::write(&f, text).unwrap();
        for form in ["expanded", "structured"] {
            let out = dir.join(format!("edge{k}-{form}"));
            ok(&unicycle(&[
                "derive",
                f.to_str().unwrap(),
                "--form",
                form,
                "--out",
                out.to_str().unwrap(),
            ]));
            let reference = dir.join(format!("ref-{form}"));
            ok(&unicycle(&[
                "derive",
                "models/wheel.toml",
                "--form",
                form,
                "--out",
                reference.to_str().unwrap(),
            ]));
            // The structured form's text is a program (it keeps the 100,000 terms); the expanded
            // form's canonical text must equal the wheel's.
            if form == "structured" {
                continue;
            }
            for method in ["lagrange", "newton_euler"] {
                let body = |d: &Path| {
                    std::fs::read_to_string(d.join(format!("wheel.{method}.txt")))
                        .unwrap()
                        .lines()
                        .filter(|l| !l.starts_with('#'))
                        .collect::<Vec<_>>()
                        .join("\n")
                };
                assert_eq!(body(&out), body(&reference), "edge {k}, {form}, {method}");
            }
        }
    }
    // Refused in bounded memory: the 2 MB expression and the product of 40 sums.
    for k in [0, 9] {
        let f = dir.join(format!("b{k}.toml"));
        let kib = peak_kib(&[
            "derive",
            f.to_str().unwrap(),
            "--out",
            dir.join("o").to_str().unwrap(),
        ]);
        assert!(kib < 300 << 10, "case {k}: peak {kib} KiB");
    }
    let o = unicycle(&[
        "family",
        "--links",
        "100000000",
        "--out",
        dir.join("f.toml").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("from 1 to 61"));
    // A model file that never ends (a character device of zeros) is refused, not read whole.
    let o = unicycle(&[
        "derive",
        "/dev/zero",
        "--out",
        dir.join("o").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    let _ = std::fs::remove_dir_all(&dir);
}

/// A URDF of 100,000 nested elements (the XML parser would recurse once per level), one whose
/// mass is not a number, elements not properly nested, a link without a name, a joint type
/// URDF does not define, a joint without its parent: each refused with the element's line
/// (the XML parser's own errors name no place), without a crash.
#[test]
fn urdf_bombs_and_bad_numbers_are_refused_at_their_element() {
    let dir = scratch("urdf-bombs");
    let deep = format!(
        "<?xml version=\"1.0\"?>\n<robot name=\"r\">\n{}\n</robot>\n",
        "<link name=\"a\">\n".repeat(100_000)
    );
    let hex = "<robot name=\"r\">\n  <link name=\"base\"/>\n  <link name=\"arm\">\n    <inertial>\n      <mass value=\"0x10\"/>\n      <inertia ixx=\"1\" ixy=\"0\" ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"1\"/>\n    </inertial>\n  </link>\n  <joint name=\"j\" type=\"revolute\">\n    <parent link=\"base\"/>\n    <child link=\"arm\"/>\n    <axis xyz=\"0 0 1\"/>\n    <limit effort=\"1\" velocity=\"1\"/>\n  </joint>\n</robot>\n";
    let unclosed = "<robot name=\"r\">\n  <link name=\"a\">\n  <link name=\"b\"/>\n</robot>\n";
    let nameless = "<robot name=\"r\">\n  <link name=\"a\"/>\n  <link>\n  </link>\n</robot>\n";
    let good = hex.replace("0x10", "1");
    let hinge = good.replace("type=\"revolute\"", "type=\"hinge\"");
    let orphan = good.replace("    <parent link=\"base\"/>\n", "");
    assert!(hinge.contains("hinge") && !orphan.contains("<parent"));
    for (name, text, says, line) in [
        (
            "nested.urdf",
            deep.as_str(),
            "nest deeper than the limit",
            102,
        ),
        ("hex_mass.urdf", hex, "'0x10' is not a number", 5),
        ("unclosed.urdf", unclosed, "closes <link> of line 2", 4),
        (
            "nameless.urdf",
            nameless,
            "<link> has no attribute 'name'",
            3,
        ),
        ("hinge.urdf", hinge.as_str(), "not a URDF joint type", 9),
        ("orphan.urdf", orphan.as_str(), "<joint> has no <parent>", 9),
    ] {
        let f = dir.join(name);
        std::fs::write(&f, text).unwrap();
        let o = unicycle(&[
            "derive",
            f.to_str().unwrap(),
            "--out",
            dir.join("o").to_str().unwrap(),
        ]);
        let e = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{name}: {e}");
        assert!(e.contains(says), "{name}: {e}");
        assert!(e.contains(&format!("{name}:{line}:")), "{name}: {e}");
        assert!(!dir.join("o").exists(), "{name}: wrote output");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// The peak resident memory (`VmHWM`) of a run of the CLI, polled from `/proc` while it runs.
fn peak_kib(args: &[&str]) -> u64 {
    let mut child = Command::new(env!("CARGO_BIN_EXE_unicycle"))
        .args(args)
        .current_dir(root())
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let status = format!("/proc/{}/status", child.id());
    let mut peak = 0;
    loop {
        if let Ok(s) = std::fs::read_to_string(&status) {
            if let Some(v) = s
                .lines()
                .find(|l| l.starts_with("VmHWM:"))
                .and_then(|l| l.split_whitespace().nth(1))
                .and_then(|v| v.parse::<u64>().ok())
            {
                peak = peak.max(v);
            }
        }
        if child.try_wait().unwrap().is_some() {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    peak
}

#[test]
fn a_long_simulation_streams_in_flat_memory() {
    let dir = scratch("long");
    let run = |t_end: &str, out: &Path| {
        peak_kib(&[
            "simulate",
            "wheel",
            "--init",
            "psi_dot=10",
            "--t-end",
            t_end,
            "--dt",
            "0.001",
            "--out",
            out.to_str().unwrap(),
        ])
    };
    let (short, long) = (dir.join("short.csv"), dir.join("long.csv"));
    let a = run("20", &short);
    let b = run("400", &long);
    let rows = std::fs::read_to_string(&long).unwrap().lines().count();
    eprintln!("peak memory: 20 s {a} KiB, 400 s {b} KiB ({rows} CSV rows)");
    assert!(rows > 400_000, "{rows}");
    // 20x the samples (and 20x the file) in about the same memory.
    assert!(b < a + 8 * 1024, "{a} KiB vs {b} KiB");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_model_that_runs_is_the_one_named() {
    let dir = scratch("named");
    // A missing path is an error, not the bundled model of that name.
    let o = unicycle(&[
        "simulate",
        "/nonexistent/dir/wheel.toml",
        "--t-end",
        "0.01",
        "--dt",
        "0.01",
        "--out",
        dir.join("a.csv").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("no such model file"));
    // In a folder whose models/wheel.toml was edited, `models/wheel.toml` is that file.
    std::fs::create_dir_all(dir.join("models")).unwrap();
    let text = std::fs::read_to_string(root().join("models/wheel.toml")).unwrap();
    std::fs::write(
        dir.join("models/wheel.toml"),
        text.replace("m = { value = 2.0,", "m = { value = 3.0,"),
    )
    .unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_unicycle"))
        .args([
            "simulate",
            "models/wheel.toml",
            "--init",
            "psi_dot=5",
            "--t-end",
            "0.01",
            "--dt",
            "0.01",
            "--out",
            "b.csv",
        ])
        .current_dir(&dir)
        .output()
        .unwrap();
    let e = ok(&o);
    assert!(e.contains("derived in-process"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Another user's lock file at the shared place, held: the derivation neither blocks on it nor
/// uses it (it takes one of its own user's). Needs root to give the file to another user.
#[test]
fn another_users_lock_never_blocks() {
    use std::os::unix::fs::MetadataExt as _;
    if std::fs::metadata("/proc/self")
        .map(|m| m.uid())
        .unwrap_or(1)
        != 0
    {
        eprintln!("not root: cannot create another user's lock file; skipped");
        return;
    }
    let dir = scratch("lock");
    let (run, home) = (dir.join("run"), dir.join("home"));
    std::fs::create_dir_all(&run).unwrap();
    std::fs::create_dir_all(&home).unwrap();
    let theirs = run.join("unicycle-symbolica.lock");
    std::fs::write(&theirs, "").unwrap();
    std::os::unix::fs::chown(&theirs, Some(65534), Some(65534)).unwrap();
    let held = std::fs::File::open(&theirs).unwrap();
    held.lock().unwrap();
    // The child queues elsewhere: hold this user's usual lock meanwhile, so that no other
    // test's Symbolica runs at the same time (unlicensed Symbolica allows one per user).
    let usual = std::fs::OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(unicycle_derive::lock_path())
        .unwrap();
    usual.lock().unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_unicycle"))
        .args(["derive", "models/wheel.toml", "--out"])
        .arg(dir.join("out"))
        .current_dir(root())
        .env("XDG_RUNTIME_DIR", &run)
        .env("HOME", &home)
        .env_remove("UNICYCLE_CAS_LOCK")
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let start = std::time::Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if start.elapsed() > std::time::Duration::from_secs(300) {
            let _ = child.kill();
            panic!("the derivation waited on another user's lock");
        }
        std::thread::sleep(std::time::Duration::from_millis(50));
    };
    assert!(status.success());
    assert!(home.join(".cache/unicycle-symbolica.lock").is_file());
    drop((held, usual));
    let _ = std::fs::remove_dir_all(&dir);
}

/// Names become identifiers in every target: keywords (also in the lower case of a Rust
/// field), a leading digit or underscore, a model name that would be another's f32 twin, are
/// refused where they are written.
#[test]
fn names_that_would_break_a_target_are_refused() {
    let dir = scratch("names");
    let base = std::fs::read_to_string(root().join("models/wheel.toml")).unwrap();
    for (k, (from, to, says)) in [
        (
            "m = { value = 2.0,",
            "Type = { value = 2.0,",
            "keyword of Rust",
        ),
        (
            "m = { value = 2.0,",
            "end = { value = 2.0,",
            "keyword of MATLAB",
        ),
        (
            "m = { value = 2.0,",
            "double = { value = 2.0,",
            "keyword of C",
        ),
        (
            "m = { value = 2.0,",
            "_m = { value = 2.0,",
            "must be an identifier",
        ),
        (
            "name = \"wheel\"",
            "name = \"2wheel\"",
            "starting with a letter",
        ),
        (
            "name = \"wheel\"",
            "name = \"wheel_f32\"",
            "single-precision twin",
        ),
        ("name = \"wheel\"", "name = \"loop\"", "keyword of Rust"),
    ]
    .iter()
    .enumerate()
    {
        let f = dir.join(format!("n{k}.toml"));
        std::fs::write(&f, base.replacen(from, to, 1)).unwrap();
        let o = unicycle(&[
            "derive",
            f.to_str().unwrap(),
            "--out",
            dir.join("o").to_str().unwrap(),
        ]);
        let e = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{k}: {e}");
        assert!(
            e.contains(says) && e.contains(&format!("n{k}.toml:")),
            "{k}: {e}"
        );
    }
    assert!(!dir.join("o").exists());
    let _ = std::fs::remove_dir_all(&dir);
}
