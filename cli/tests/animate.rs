//! `simulate --animate` in a real browser: headless Chromium opens the generated page offline
//! at `#t=0` and at a later time; the page reports ready with no console errors, the wheel's
//! pixels are where the model puts the wheel (its centre computed here from the CSV by the
//! closed form of the thesis' transforms and projected through the page's camera), and the two
//! screenshots differ where the wheel moved.
//!
//! Needs `chromium` on PATH. Without it the test says so and passes, unless
//! `UNICYCLE_REQUIRE_BROWSER=1` (set by `.ci/run`, which installs Chromium) makes it fail.

use std::path::Path;
use std::process::Command;

mod common;

use common::run::{scratch, unicycle};

const W: u32 = 800;
const H: u32 = 600;

fn chromium() -> Option<&'static str> {
    let found = ["chromium", "chromium-browser", "google-chrome"]
        .into_iter()
        .find(|c| {
            Command::new(c)
                .arg("--version")
                .output()
                .is_ok_and(|o| o.status.success())
        });
    if found.is_none() {
        assert!(
            std::env::var_os("UNICYCLE_REQUIRE_BROWSER").is_none_or(|v| v != "1"),
            "chromium is required (UNICYCLE_REQUIRE_BROWSER=1) but not found"
        );
        eprintln!("chromium not found: browser test skipped (apt-get install chromium)");
    }
    found
}

/// Opens `page#t=t` headless; `Some(png)` writes a screenshot there. Returns the console lines.
fn browse(browser: &str, page: &Path, t: f64, png: Option<&Path>, dir: &Path) -> (String, String) {
    let profile = dir.join(format!("profile-{t}"));
    let mut cmd = Command::new(browser);
    cmd.args([
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--use-angle=swiftshader",
        "--enable-unsafe-swiftshader",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        "--hide-scrollbars",
        "--enable-logging=stderr",
        "--v=0",
        "--virtual-time-budget=4000",
    ])
    .arg(format!("--window-size={W},{H}"))
    .arg(format!("--user-data-dir={}", profile.display()));
    match png {
        Some(p) => cmd.arg(format!("--screenshot={}", p.display())),
        None => cmd.arg("--dump-dom"),
    };
    cmd.arg(format!("file://{}#t={t}", page.display()));
    let out = cmd.output().expect("chromium runs");
    assert!(
        out.status.success(),
        "chromium failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let console: Vec<String> = String::from_utf8_lossy(&out.stderr)
        .lines()
        .filter(|l| l.contains("CONSOLE"))
        .map(str::to_string)
        .collect();
    (
        String::from_utf8_lossy(&out.stdout).into_owned(),
        console.join("\n"),
    )
}

/// The page's DATA object (JSON in a non-executing `<script type="application/json">`).
fn data(html: &str) -> serde_json::Value {
    let open = r#"<script type="application/json" id="data">"#;
    let start = html.find(open).expect("DATA in page") + open.len();
    let end = start + html[start..].find("</script>").expect("end of DATA");
    serde_json::from_str(&html[start..end]).expect("DATA is JSON")
}

fn v3(v: &serde_json::Value) -> [f64; 3] {
    [0, 1, 2].map(|i| v[i].as_f64().expect("number"))
}

/// Pixel of a ground point through a camera at `eye` looking at `target` (Z up), vertical
/// field of view `fov` degrees, the page's 800 × 600 viewport.
fn project(p: [f64; 3], eye: [f64; 3], target: [f64; 3], fov: f64) -> (f64, f64) {
    let sub = |a: [f64; 3], b: [f64; 3]| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let cross = |a: [f64; 3], b: [f64; 3]| {
        [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ]
    };
    let norm = |a: [f64; 3]| {
        let n = dot(a, a).sqrt();
        [a[0] / n, a[1] / n, a[2] / n]
    };
    let back = norm(sub(eye, target));
    let right = norm(cross([0.0, 0.0, 1.0], back));
    let up = cross(back, right);
    let d = sub(p, eye);
    let (x, y, z) = (dot(d, right), dot(d, up), -dot(d, back));
    let f = 1.0 / (fov.to_radians() / 2.0).tan();
    let aspect = f64::from(W) / f64::from(H);
    let (nx, ny) = (f * x / (aspect * z), f * y / z);
    (
        (nx + 1.0) / 2.0 * f64::from(W),
        (1.0 - ny) / 2.0 * f64::from(H),
    )
}

fn pixels(png: &Path) -> (u32, u32, Vec<u8>) {
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(png).unwrap()));
    let mut reader = decoder.read_info().expect("a PNG");
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).expect("a frame");
    buf.truncate(info.buffer_size());
    // As RGBA, whichever of RGB and RGBA the browser wrote.
    let rgba = match info.color_type {
        png::ColorType::Rgba => buf,
        png::ColorType::Rgb => buf
            .chunks(3)
            .flat_map(|p| [p[0], p[1], p[2], 255])
            .collect(),
        other => panic!("screenshot colour type {other:?}"),
    };
    (info.width, info.height, rgba)
}

/// The wheel's colour (#e07020) under the page's lights: red well above green above blue.
fn is_wheel(p: &[u8]) -> bool {
    let (r, g, b) = (i32::from(p[0]), i32::from(p[1]), i32::from(p[2]));
    r > 100 && r - g > 40 && g - b > 15
}

/// Wheel-coloured pixels within `radius` of `(cx, cy)`.
fn wheel_pixels(img: &(u32, u32, Vec<u8>), (cx, cy): (f64, f64), radius: f64) -> usize {
    let (w, h, buf) = img;
    let mut n = 0;
    for y in 0..*h {
        for x in 0..*w {
            let (dx, dy) = (f64::from(x) - cx, f64::from(y) - cy);
            if dx * dx + dy * dy <= radius * radius {
                let i = 4 * (y * w + x) as usize;
                n += usize::from(is_wheel(&buf[i..i + 4]));
            }
        }
    }
    n
}

/// Pixels that differ between the two images within `radius` of `(cx, cy)`.
fn changed(
    a: &(u32, u32, Vec<u8>),
    b: &(u32, u32, Vec<u8>),
    (cx, cy): (f64, f64),
    radius: f64,
) -> usize {
    let (w, h, _) = a;
    let mut n = 0;
    for y in 0..*h {
        for x in 0..*w {
            let (dx, dy) = (f64::from(x) - cx, f64::from(y) - cy);
            if dx * dx + dy * dy <= radius * radius {
                let i = 4 * (y * w + x) as usize;
                n += usize::from(a.2[i..i + 3] != b.2[i..i + 3]);
            }
        }
    }
    n
}

#[test]
fn a_rolling_wheel_plays_in_chromium_where_the_model_puts_it() {
    let Some(browser) = chromium() else { return };
    let dir = scratch("wheel");
    let (csv, page) = (dir.join("wheel.csv"), dir.join("wheel.html"));
    let o = unicycle(&[
        "simulate",
        "wheel",
        "--init",
        "theta=0.05",
        "--init",
        "psi_dot=8",
        "--t-end",
        "1.5",
        "--dt",
        "0.005",
        "--out",
        csv.to_str().unwrap(),
        "--animate",
        page.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let html = std::fs::read_to_string(&page).unwrap();
    // Self-contained: no external script, style or module (the library is inlined).
    assert!(
        !html.contains("<script src") && !html.contains("<link") && !html.contains("https://cdn")
    );
    let d = data(&html);
    let (eye, target, fov) = (
        v3(&d["camera"]["position"]),
        v3(&d["camera"]["target"]),
        d["camera"]["fov"].as_f64().unwrap(),
    );

    // The wheel centre from the CSV: (x + R sin(theta) sin(phi), y - R sin(theta) cos(phi),
    // R cos(theta)), R = 0.25 (the default), by Trans(x, y, 0) RotZ(phi) RotX(theta) Trans(0, 0, R).
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |n: &str| head.iter().position(|h| *h == n).unwrap();
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    let centre = |r: &[f64]| {
        let (x, y, th, ph) = (r[col("x")], r[col("y")], r[col("theta")], r[col("phi")]);
        [
            x + 0.25 * th.sin() * ph.sin(),
            y - 0.25 * th.sin() * ph.cos(),
            0.25 * th.cos(),
        ]
    };
    let (first, last) = (&rows[0], rows.last().unwrap());
    let t1 = last[col("t")];
    let (c0, c1) = (centre(first), centre(last));
    let moved = ((c1[0] - c0[0]).powi(2) + (c1[1] - c0[1]).powi(2)).sqrt();
    assert!(moved > 1.0, "the wheel should roll away: moved {moved} m");
    let (p0, p1) = (project(c0, eye, target, fov), project(c1, eye, target, fov));
    // The wheel's radius on screen, from a point on its rim.
    let rim = project([c0[0], c0[1], c0[2] + 0.25], eye, target, fov);
    let r_px = ((rim.0 - p0.0).powi(2) + (rim.1 - p0.1).powi(2)).sqrt();
    assert!(r_px > 5.0, "wheel too small on screen: {r_px} px");

    let (dom, console) = browse(browser, &page, 0.0, None, &dir);
    assert!(
        dom.contains("data-status=\"ready\""),
        "page not ready:\n{console}"
    );
    assert!(
        console.contains("animation ready: wheel"),
        "console not captured:\n{console}"
    );
    for bad in ["Uncaught", ":ERROR:CONSOLE", "error:"] {
        assert!(!console.contains(bad), "console error:\n{console}");
    }
    let (s0, s1) = (dir.join("t0.png"), dir.join("t1.png"));
    browse(browser, &page, 0.0, Some(&s0), &dir);
    browse(browser, &page, t1, Some(&s1), &dir);
    let (i0, i1) = (pixels(&s0), pixels(&s1));
    assert_eq!((i0.0, i0.1), (W, H));
    let area = std::f64::consts::PI * r_px * r_px;
    // The wheel is where the model puts it, at both times, and not where it is not.
    let at0 = wheel_pixels(&i0, p0, 1.3 * r_px);
    let at1 = wheel_pixels(&i1, p1, 1.3 * r_px);
    eprintln!("wheel radius {r_px:.1} px; wheel pixels at t=0: {at0}, at t={t1}: {at1} (disk area {area:.0})");
    assert!(
        at0 as f64 > 0.15 * area,
        "t = 0: {at0} wheel pixels near {p0:?}"
    );
    assert!(
        at1 as f64 > 0.15 * area,
        "t = {t1}: {at1} wheel pixels near {p1:?}"
    );
    assert!(
        wheel_pixels(&i0, p1, 0.8 * r_px) * 10 < at1,
        "t = 0: a wheel where it arrives later"
    );
    // The screenshots differ where it moved.
    let diff = changed(&i0, &i1, p1, r_px);
    assert!(
        diff as f64 > 0.3 * area,
        "only {diff} pixels changed near {p1:?}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn every_bundled_model_and_default_shapes_animate() {
    let Some(browser) = chromium() else { return };
    let dir = scratch("all");
    // A model file without any `shape`: every body is drawn as its inertia box.
    let unicycle_toml = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../models/unicycle.toml"
    ))
    .unwrap();
    let plain: String = unicycle_toml
        .lines()
        .filter(|l| !l.starts_with("shape = "))
        .map(|l| format!("{l}\n"))
        .collect();
    let plain_dir = dir.join("plain");
    std::fs::create_dir_all(&plain_dir).unwrap();
    let plain_file = plain_dir.join("unicycle.toml");
    std::fs::write(&plain_file, plain).unwrap();
    // The unicycle as in the README's LQR example (5° of tilt and rod offset, balanced).
    let lqr = ["--init", "beta=0.0873", "--controller", "lqr", "--mu", "1"];
    for (model, init, more) in [
        ("wheel", "psi_dot=5", &[][..]),
        ("wheel_frame", "beta=0.1", &[][..]),
        ("unicycle", "theta=0.0873", &lqr[..]),
        (plain_file.to_str().unwrap(), "theta=0.02", &[][..]),
    ] {
        let page = dir.join(format!("{}.html", model.replace('/', "_")));
        let csv = dir.join("run.csv");
        let mut args = vec![
            "simulate",
            model,
            "--init",
            init,
            "--t-end",
            "0.5",
            "--dt",
            "0.005",
            "--out",
            csv.to_str().unwrap(),
            "--animate",
            page.to_str().unwrap(),
        ];
        args.extend(more);
        let o = unicycle(&args);
        assert!(
            o.status.success(),
            "{model}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let html = std::fs::read_to_string(&page).unwrap();
        let kinds: Vec<String> = data(&html)["bodies"]
            .as_array()
            .unwrap()
            .iter()
            .map(|b| b["solid"]["kind"].as_str().unwrap().to_string())
            .collect();
        if model.ends_with(".toml") {
            assert!(kinds.iter().all(|k| k == "box"), "{kinds:?}");
        } else {
            assert_eq!(kinds[0], "disk", "{model}: the wheel is a disk");
        }
        let (dom, console) = browse(browser, &page, 0.25, None, &dir);
        assert!(
            dom.contains("data-status=\"ready\""),
            "{model}: not ready:\n{console}"
        );
        assert!(!console.contains("Uncaught"), "{model}:\n{console}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
