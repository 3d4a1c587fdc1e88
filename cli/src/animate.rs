//! `simulate --animate FILE.html`: one self-contained page that plays the simulated motion in
//! 3D. The bodies are drawn from the model file (`shape`, or the box with the body's inertia),
//! posed at each sample by the model's own frame transforms (`unicycle_derive::pose`), with
//! three.js inlined (vendored under `cli/vendor/three`, see its README) — no CDN, no server.

use serde_json::{json, Value};
use unicycle_derive::escape;
use unicycle_derive::pose::{self, At, Solid};
use unicycle_derive::Model;

/// three.js r187 and OrbitControls, bundled into one classic script (see vendor/three/README.md).
const THREE: &str = include_str!("../vendor/three/three-bundle.min.js");
const PLAYER: &str = include_str!("animate.js");

/// Frames per second of simulated time kept in the page (the samples in between are dropped).
const FPS: f64 = 60.0;
const COLORS: [&str; 6] = [
    "#e07020", "#3070c0", "#30a050", "#a040a0", "#c0a020", "#606060",
];

/// The camera the page opens with: it frames the whole trajectory.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    pub position: [f64; 3],
    pub target: [f64; 3],
    /// Vertical field of view, degrees.
    pub fov: f64,
}

/// The page for a simulated motion: `rows` are `(t, coordinates (generalized, then contact))`.
pub fn page(model: &Model, params: &[f64], rows: &[(f64, Vec<f64>)]) -> Result<String, String> {
    let solids = pose::solids(model, params)
        .ok_or_else(|| format!("{}: cannot evaluate the body shapes", model.name))?;
    // A body drawn as its inertia box (no declared shape: a robot's link from URDF, say) is
    // drawn about its centre of mass; a declared shape about its `center` (default: the
    // body's frame origin).
    let centre: Vec<[f64; 3]> = model
        .bodies
        .iter()
        .map(|b| match (&b.shape, &b.com, &b.shape_center) {
            (None, Some(c), _) | (Some(_), _, Some(c)) => {
                let at = At {
                    params,
                    coords: &[],
                    poses: &[],
                };
                let v = |k: usize| pose::eval(model, &c[k], &at);
                match (v(0), v(1), v(2)) {
                    (Some(x), Some(y), Some(z)) => Ok([x, y, z]),
                    _ => Err(format!(
                        "{}: cannot evaluate the centre of '{}'",
                        model.name, b.name
                    )),
                }
            }
            _ => Ok([0.0; 3]),
        })
        .collect::<Result<_, _>>()?;
    let mut times = Vec::new();
    let mut poses: Vec<Vec<f64>> = Vec::new();
    let mut track = Vec::new();
    let contact = model.ground_joint().map(|g| model.joints[g].at);
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    let mut next = f64::NEG_INFINITY;
    for (k, (t, coords)) in rows.iter().enumerate() {
        if *t < next && k + 1 != rows.len() {
            continue;
        }
        next = t + 1.0 / FPS;
        // With free joints a row is `q`: their configurations first, then the coordinates
        // (their local ones zero at every instant).
        let nf = 7 * model.free.len();
        let local: Vec<f64> = match nf {
            0 => Vec::new(),
            _ => std::iter::repeat_n(0.0, 6 * model.free.len())
                .chain(coords.iter().skip(nf).copied())
                .collect(),
        };
        let at = match nf {
            0 => At {
                params,
                coords,
                poses: &[],
            },
            _ => At {
                params,
                coords: &local,
                poses: &coords[..nf.min(coords.len())],
            },
        };
        let bodies = pose::bodies(model, &at)
            .ok_or_else(|| format!("{}: cannot evaluate the body poses at t = {t}", model.name))?;
        let mut flat = Vec::with_capacity(12 * bodies.len());
        for (b, c) in bodies.iter().zip(&centre) {
            let o: [f64; 3] = std::array::from_fn(|i| {
                b.origin[i] + (0..3).map(|k| b.rotation[i][k] * c[k]).sum::<f64>()
            });
            flat.extend(b.rotation.iter().flatten().map(|v| round(*v)));
            flat.extend(o.iter().map(|v| round(*v)));
            for i in 0..3 {
                lo[i] = lo[i].min(o[i]);
                hi[i] = hi[i].max(o[i]);
            }
        }
        if let Some(f) = contact {
            let frames = pose::frames(model, &at).ok_or("frames")?;
            let o = frames[f].origin;
            track.push(json!([round(o[0]), round(o[1])]));
        }
        times.push(round(*t));
        poses.push(flat);
    }
    let reach = solids.iter().map(extent).fold(0.0, f64::max);
    let camera = camera(lo, hi, reach);
    let grid_size = ((hi[0] - lo[0]).max(hi[1] - lo[1]) + 4.0 * reach + 1.0).ceil();
    let data = json!({
        "model": model.name,
        "title": model.title,
        "times": times,
        "poses": poses,
        "track": track,
        "bodies": model.bodies.iter().zip(&solids).enumerate().map(|(i, (b, s))| {
            json!({ "name": b.name, "color": COLORS[i % COLORS.len()], "solid": solid_json(s) })
        }).collect::<Vec<Value>>(),
        "camera": { "position": camera.position, "target": camera.target, "fov": camera.fov },
        "grid": {
            "center": [round(0.5 * (lo[0] + hi[0])), round(0.5 * (lo[1] + hi[1]))],
            "size": grid_size,
            "divisions": (grid_size * 4.0) as u32,
        },
    });
    let title = escape::html(&format!("{} — {}", model.title, model.name));
    // The data is JSON in a non-executing element, read by JSON.parse: the model file's text
    // can never become script (`<` and `>` are escaped, so no `</script>` appears).
    let data = escape::json_in_html(&data.to_string());
    Ok(format!(
        "<!doctype html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>{title}</title>\n\
<style>\nhtml, body {{ margin: 0; height: 100%; overflow: hidden; font: 14px system-ui, sans-serif; }}\n\
#ui {{ position: fixed; left: 0; right: 0; bottom: 0; display: flex; gap: 12px; align-items: center; padding: 8px 12px; background: rgba(255,255,255,0.85); }}\n\
#slider {{ flex: 1; }}\n#time {{ font-variant-numeric: tabular-nums; min-width: 7em; }}\n\
#title {{ position: fixed; left: 12px; top: 8px; color: #333; }}\n</style>\n</head>\n<body>\n\
<div id=\"title\">{title}</div>\n<div id=\"ui\">\n<button id=\"play\" type=\"button\">Pause</button>\n\
<label>speed <select id=\"speed\"><option>0.25</option><option>0.5</option><option selected>1</option><option>2</option><option>4</option></select></label>\n\
<input id=\"slider\" type=\"range\" min=\"0\" max=\"1\" step=\"any\" value=\"0\" aria-label=\"time\">\n<span id=\"time\">t = 0.00 s</span>\n</div>\n\
<script>\n{THREE}\n</script>\n<script type=\"application/json\" id=\"data\">{data}</script>\n<script>\nconst DATA = JSON.parse(document.getElementById('data').textContent);\n</script>\n<script>\n{PLAYER}\n</script>\n</body>\n</html>\n"
    ))
}

fn round(v: f64) -> f64 {
    (v * 1e6).round() / 1e6
}

/// The largest half-size of a solid.
fn extent(s: &Solid) -> f64 {
    match *s {
        Solid::Disk { radius, .. } => radius,
        Solid::Cylinder { radius, length, .. } => radius.max(0.5 * length),
        Solid::Box { size } => 0.5 * size.iter().fold(0.0f64, |a, b| a.max(*b)),
        Solid::Sphere { radius } => radius,
    }
}

fn solid_json(s: &Solid) -> Value {
    match *s {
        Solid::Disk {
            radius,
            thickness,
            axis,
        } => json!({ "kind": "disk", "radius": radius, "thickness": thickness, "axis": axis }),
        Solid::Cylinder {
            radius,
            length,
            axis,
        } => json!({ "kind": "cylinder", "radius": radius, "length": length, "axis": axis }),
        Solid::Box { size } => json!({ "kind": "box", "size": size }),
        Solid::Sphere { radius } => json!({ "kind": "sphere", "radius": radius }),
    }
}

/// A camera looking at the centre of the trajectory's bounding box from the front right and
/// above, far enough that the box (grown by the bodies' reach) fits a 45° view.
pub fn camera(lo: [f64; 3], hi: [f64; 3], reach: f64) -> Camera {
    let target = [0, 1, 2].map(|i| round(0.5 * (lo[i] + hi[i])));
    let span = (0..3).map(|i| hi[i] - lo[i]).fold(0.0f64, f64::max) + 2.0 * reach;
    let dist = (1.6 * span).max(1.0);
    let dir = [0.55, -0.75, 0.37];
    let norm = dir.iter().map(|d| d * d).sum::<f64>().sqrt();
    Camera {
        position: [0, 1, 2].map(|i| round(target[i] + dist * dir[i] / norm)),
        target,
        fov: 45.0,
    }
}
