//! A `#![no_std]` staticlib with its own panic handler links the runtime crate, and a C program
//! calls it (when a C compiler is present).

use std::process::Command;
use unicycle_tests::root;

#[test]
fn no_std_staticlib_links() {
    let dir = root().join("tests/nostd-check");
    let target = std::env::temp_dir().join("unicycle-nostd-check-target");
    let o = Command::new(env!("CARGO"))
        .args([
            "build",
            "--release",
            "--offline",
            "--quiet",
            "--manifest-path",
        ])
        .arg(dir.join("Cargo.toml"))
        .env("CARGO_TARGET_DIR", &target)
        .output()
        .expect("cargo");
    assert!(
        o.status.success(),
        "no_std build failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let lib = target.join("release/libnostd_check.a");
    assert!(lib.is_file());
    let c = target.join("main.c");
    std::fs::write(
        &c,
        "int unicycle_accel(const double*, const double*, const double*, double*);\n\
         int main(void) { double q[5] = {0, 0.05, 0, 0.1, 0}, u[5] = {1, 0, 0.2, 0, 3}, t[2] = {0, 0.1}, a[5];\n\
         if (unicycle_accel(q, u, t, a)) return 3; return a[1] == a[1] ? 0 : 4; }\n",
    )
    .unwrap();
    let exe = target.join("main");
    // --gc-sections drops core's unused unwinding references (the staticlib aborts on panic).
    let linked = Command::new("cc")
        .arg(&c)
        .arg(&lib)
        .args(["-lm", "-Wl,--gc-sections", "-o"])
        .arg(&exe)
        .output();
    match linked {
        Ok(o) => {
            assert!(
                o.status.success(),
                "linking the staticlib into C failed: {}",
                String::from_utf8_lossy(&o.stderr)
            );
            let run = Command::new(&exe).status().unwrap();
            assert!(run.success(), "C caller got {run:?}");
        }
        Err(_) => eprintln!("no C compiler: built the staticlib only"),
    }
}
