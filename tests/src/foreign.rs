//! The generated C and MATLAB/Octave code against the Rust runtime: random samples, the Rust
//! reference lines, and the comparison of another language's output lines with them.
//!
//! One line per sample: the init code (0, or the C `ERR_PARAM - i`), then — when 0 — `M`
//! (row-major), `C`, `G`, `Q`, the energy, the contact velocity, the forward dynamics code
//! (0, −1 non-finite input, −2 not positive definite) and, when 0, the accelerations.

use rand::{rngs::StdRng, Rng, SeedableRng};

/// One random evaluation point: parameters in model-file order, state and inputs.
#[derive(Clone, Debug)]
pub struct Sample {
    pub params: Vec<f64>,
    pub q: Vec<f64>,
    pub u: Vec<f64>,
    pub tau: Vec<f64>,
}

impl Sample {
    /// The sample as one whitespace-separated line (shortest round-trip decimals; C's
    /// `strtod` and Octave's `load` read them back exactly; NaN as `NaN`).
    pub fn line(&self) -> String {
        let all: Vec<String> = self
            .params
            .iter()
            .chain(&self.q)
            .chain(&self.u)
            .chain(&self.tau)
            .map(|v| format!("{v:?}"))
            .collect();
        all.join(" ")
    }
}

/// `count` random samples (parameters scaled by 0.5..1.5 from the defaults; angles with
/// tilt up to `tilt`), followed by error cases: a negative parameter, a NaN coordinate.
pub fn samples(
    defaults: &[f64],
    dof: usize,
    inputs: usize,
    count: usize,
    tilt: f64,
    seed: u64,
) -> Vec<Sample> {
    let mut rng = StdRng::seed_from_u64(seed);
    let mut out: Vec<Sample> = (0..count)
        .map(|_| Sample {
            params: defaults
                .iter()
                .map(|v| v * rng.random_range(0.5..1.5))
                .collect(),
            q: (0..dof)
                .map(|i| {
                    if i == 1 || i == 3 {
                        rng.random_range(-tilt..tilt)
                    } else {
                        rng.random_range(-3.0..3.0)
                    }
                })
                .collect(),
            u: (0..dof).map(|_| rng.random_range(-5.0..5.0)).collect(),
            tau: (0..inputs).map(|_| rng.random_range(-2.0..2.0)).collect(),
        })
        .collect();
    let mut bad_param = out[0].clone();
    // The last parameter is an inertia in every bundled model: must be positive.
    *bad_param.params.last_mut().expect("parameters") = -1.0;
    let mut nan_state = out[1].clone();
    nan_state.q[1] = f64::NAN;
    out.extend([bad_param, nan_state]);
    out
}

/// Sizes of a line's segments after the init code: M, C, G, Q, energy, contact velocity,
/// forward-dynamics code, accelerations, the reactions at those accelerations.
pub fn segments(dof: usize, inputs: usize, contact: usize, reactions: usize) -> [usize; 14] {
    let nn = dof * dof;
    [
        nn,
        dof,
        dof,
        dof,
        1,
        contact,
        1,
        dof,
        reactions,
        nn,
        nn,
        dof * inputs,
        nn,
        nn,
    ]
}

/// The Rust reference line of a sample, for a generated model module (`$m`) or its `f32`
/// twin (`$m::f32`, with `$t = f32`).
#[macro_export]
macro_rules! reference_line {
    ($m:ident, $model:ty, $t:ty, $s:expr) => {{
        use unicycle_dynamics::$m as model_mod;
        let s: &$crate::foreign::Sample = $s;
        let params = model_mod::Params::from_array(s.params.clone().try_into().unwrap());
        let mut line: Vec<f64> = Vec::new();
        match <$model>::new(params) {
            Err(unicycle_dynamics::Error::InvalidParameter { name, .. }) => {
                let i = model_mod::Params::NAMES
                    .iter()
                    .position(|n| *n == name)
                    .unwrap();
                line.push(-100.0 - i as f64);
            }
            Err(e) => panic!("unexpected {e}"),
            Ok(m) => {
                let conv = |v: &[f64]| -> Vec<$t> { v.iter().map(|x| *x as $t).collect() };
                let q: [$t; model_mod::DOF] = conv(&s.q).try_into().unwrap();
                let u: [$t; model_mod::DOF] = conv(&s.u).try_into().unwrap();
                let tau: [$t; model_mod::INPUTS] = conv(&s.tau).try_into().unwrap();
                line.push(0.0);
                line.extend(m.mass_matrix(&q).iter().flatten().map(|v| *v as f64));
                line.extend(m.coriolis(&q, &u).iter().map(|v| *v as f64));
                line.extend(m.gravity(&q).iter().map(|v| *v as f64));
                line.extend(m.generalized_forces(&q, &tau).iter().map(|v| *v as f64));
                line.push(m.energy(&q, &u) as f64);
                line.extend(m.contact_velocity(&q, &u).iter().map(|v| *v as f64));
                match m.forward_dynamics(&q, &u, &tau) {
                    Ok(a) => {
                        line.push(0.0);
                        line.extend(a.iter().map(|v| *v as f64));
                        line.extend(m.reactions(&q, &u, &a, &tau).iter().map(|v| *v as f64));
                        // The derivatives of the forward dynamics here, of the inverse
                        // dynamics at its accelerations.
                        match m.forward_dynamics_derivatives(&q, &u, &tau) {
                            Ok((dq, du, dt)) => {
                                for v in dq.iter().chain(&du).flatten() {
                                    line.push(*v as f64);
                                }
                                line.extend(dt.iter().flatten().map(|v| *v as f64));
                            }
                            Err(_) => line.extend(std::iter::repeat_n(
                                f64::NAN,
                                model_mod::DOF * (2 * model_mod::DOF + model_mod::INPUTS),
                            )),
                        }
                        let (iq, iu) = m.inverse_dynamics_derivatives(&q, &u, &a);
                        for v in iq.iter().chain(&iu).flatten() {
                            line.push(*v as f64);
                        }
                    }
                    Err(unicycle_dynamics::Error::NonFinite { .. }) => line.push(-1.0),
                    Err(_) => line.push(-2.0),
                }
            }
        }
        line
    }};
}

/// Compares another language's output (one line per sample) with the reference lines.
/// Codes must be equal; values within `tol` relative to the largest magnitude of their
/// segment (a function's whole output), NaN where the reference is NaN. Returns the worst
/// relative error seen, or a message naming the sample, segment and values.
pub fn compare(
    what: &str,
    reference: &[Vec<f64>],
    output: &str,
    segs: &[usize; 14],
    tol: f64,
) -> Result<f64, String> {
    const NAMES: [&str; 14] = [
        "mass_matrix",
        "coriolis",
        "gravity",
        "generalized_forces",
        "energy",
        "contact_velocity",
        "forward_dynamics code",
        "forward_dynamics",
        "reactions",
        "forward_dynamics_derivatives da_dq",
        "forward_dynamics_derivatives da_du",
        "forward_dynamics_derivatives da_dtau",
        "inverse_dynamics_derivatives dtau_dq",
        "inverse_dynamics_derivatives dtau_du",
    ];
    let named: Vec<Segment> = NAMES
        .iter()
        .zip(segs)
        .map(|(&name, &len)| Segment {
            name,
            len,
            code: name.ends_with(" code"),
            floor: 0.0,
            // `M⁻¹` of the accelerations and again of their derivatives: near a wheel lying
            // flat (the samples tilt up to 1.5 rad) the condition number squared.
            slack: match name.starts_with("forward_dynamics_derivatives") {
                true => 100.0,
                false => 1.0,
            },
        })
        .collect();
    compare_segments(what, reference, output, &named, tol)
}

/// One segment of an output line after its leading code: a function's outputs, or a return
/// code that must match exactly (and ends the line when it is not 0).
pub struct Segment {
    pub name: &'static str,
    pub len: usize,
    pub code: bool,
    /// The least scale of the relative error: for outputs that vanish at the samples (the
    /// holonomic residual on the constraint manifold), their natural unit.
    pub floor: f64,
    /// This segment's tolerance as a multiple of the comparison's.
    pub slack: f64,
}

/// [`compare`] over named segments.
pub fn compare_segments(
    what: &str,
    reference: &[Vec<f64>],
    output: &str,
    segs: &[Segment],
    tol: f64,
) -> Result<f64, String> {
    let lines: Vec<&str> = output.lines().filter(|l| !l.trim().is_empty()).collect();
    if lines.len() != reference.len() {
        return Err(format!(
            "{what}: {} output lines for {} samples",
            lines.len(),
            reference.len()
        ));
    }
    let mut worst = 0.0f64;
    for (k, (line, want)) in lines.iter().zip(reference).enumerate() {
        let got: Vec<f64> = line
            .split_whitespace()
            .map(|t| {
                t.parse::<f64>()
                    .map_err(|_| format!("{what}: sample {k}: '{t}'"))
            })
            .collect::<Result<_, _>>()?;
        if got.len() != want.len() || got.first() != want.first() {
            return Err(format!(
                "{what}: sample {k}: codes or lengths differ: got {:?}.. ({} values), want {:?}.. ({} values)",
                got.first(),
                got.len(),
                want.first(),
                want.len()
            ));
        }
        let mut at = 1;
        for seg in segs {
            if at >= want.len() {
                break;
            }
            let (g, w) = (&got[at..at + seg.len], &want[at..at + seg.len]);
            at += seg.len;
            if seg.code {
                if g != w {
                    return Err(format!(
                        "{what}: sample {k}: {} {g:?}, want {w:?}",
                        seg.name
                    ));
                }
                continue;
            }
            let scale = w
                .iter()
                .filter(|v| !v.is_nan())
                .fold(seg.floor, |m, v| m.max(v.abs()));
            for (i, (a, b)) in g.iter().zip(w).enumerate() {
                if a.is_nan() && b.is_nan() {
                    continue;
                }
                let err = (a - b).abs();
                let rel = if scale > 0.0 { err / scale } else { err };
                let tol = tol * seg.slack;
                if rel.is_nan() || rel > tol {
                    return Err(format!(
                        "{what}: sample {k}: {}[{i}] = {a:e}, want {b:e} (relative {rel:e} > {tol:e})",
                        seg.name
                    ));
                }
                worst = worst.max(rel / seg.slack);
            }
        }
    }
    Ok(worst)
}

/// The README's strict gcc flags for a generated C file (compile only).
pub const STRICT: [&str; 7] = [
    "-std=c99",
    "-O2",
    "-Wall",
    "-Wextra",
    "-Werror",
    "-pedantic",
    "-c",
];

/// Runs a command; panics (a test helper) with its output when it fails. Returns stdout.
pub fn run(cmd: &mut std::process::Command, what: &str) -> String {
    let out = cmd
        .output()
        .unwrap_or_else(|e| panic!("{what}: cannot run ({e}); is it installed?"));
    assert!(
        out.status.success(),
        "{what} failed ({}):\n{}{}",
        out.status,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// Compiles the committed `generated/c/<prefix>.c` under [`STRICT`], links `driver` (C source)
/// against it and runs it with `args`: its stdout.
pub fn c_driver_output(
    dir: &std::path::Path,
    prefix: &str,
    driver: &str,
    args: &[&std::path::Path],
) -> String {
    use std::process::Command;
    let c_dir = crate::root().join("generated/c");
    let obj = dir.join(format!("{prefix}.o"));
    run(
        Command::new("gcc")
            .args(STRICT)
            .arg(c_dir.join(format!("{prefix}.c")))
            .arg("-o")
            .arg(&obj),
        &format!("gcc (strict) {prefix}.c"),
    );
    let drv = dir.join(format!("{prefix}_driver.c"));
    std::fs::write(&drv, driver).unwrap();
    let exe = dir.join(format!("{prefix}_driver"));
    run(
        Command::new("gcc")
            .args(["-std=c99", "-O2", "-Wall", "-I"])
            .arg(&c_dir)
            .arg(&drv)
            .arg(&obj)
            .arg("-lm")
            .arg("-o")
            .arg(&exe),
        &format!("gcc driver {prefix}"),
    );
    run(Command::new(&exe).args(args), &format!("{prefix}_driver"))
}

/// Whether GNU Octave runs here; without it a test says so and passes, unless
/// `UNICYCLE_REQUIRE_OCTAVE=1` (set by `.ci/run`, which installs Octave) makes it fail.
pub fn octave_available() -> bool {
    let found = std::process::Command::new("octave")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success());
    if !found {
        assert!(
            std::env::var_os("UNICYCLE_REQUIRE_OCTAVE").is_none_or(|v| v != "1"),
            "octave is required (UNICYCLE_REQUIRE_OCTAVE=1) but not found"
        );
        eprintln!("octave not found: MATLAB/Octave comparison skipped (apt-get install octave)");
    }
    found
}
