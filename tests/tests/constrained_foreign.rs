//! The bicycle (a model whose front wheel closes a kinematic loop) in C and MATLAB/Octave
//! equals the Rust runtime: at 300 random states and parameter sets, `consistent` completes
//! the same state from the same start, and at that consistent state every function — M, C, G,
//! Q, the energy, the contact velocity, `h`, `∂h/∂q_D`, `A`, `b`, the constrained forward
//! dynamics, the constraint forces and the joints' reactions (with the wheel's contact force) — agrees (double and Octave: relative error ≤ 1e-12 of each function's output;
//! float: ≤ 1e-4). A NaN coordinate and a state off the constraints return the documented
//! codes (errors in Octave); the tolerances printed into C equal the Rust runtime's.

use std::path::Path;
use std::process::Command;

use rand::{rngs::StdRng, Rng, SeedableRng};
use unicycle_dynamics::whipple::{Model, Params, DOF, INPUTS};
use unicycle_dynamics::{constrained, Error};
use unicycle_tests::foreign::{c_driver_output, compare_segments, octave_available, run, Segment};
use unicycle_tests::root;

const NH: usize = Model::DEPENDENT.len();
const NC: usize = Model::DEPENDENT_SPEEDS.len();
const NR: usize = unicycle_dynamics::whipple::REACTIONS.len();

/// A start state, its inputs, and the Rust runtime's consistent completion of it.
#[derive(Clone)]
struct Case {
    params: Vec<f64>,
    q0: [f64; DOF],
    u0: [f64; DOF],
    tau: [f64; INPUTS],
    q: [f64; DOF],
    u: [f64; DOF],
}

impl Case {
    fn line(&self) -> String {
        let all: Vec<String> = self
            .params
            .iter()
            .chain(&self.q0)
            .chain(&self.u0)
            .chain(&self.tau)
            .chain(&self.q)
            .chain(&self.u)
            .map(|v| format!("{v:?}"))
            .collect();
        all.join(" ")
    }
}

fn code(e: &Error) -> f64 {
    match e {
        Error::NonFinite { .. } => -1.0,
        Error::NotPositiveDefinite => -2.0,
        Error::Degenerate { .. } => -4.0,
        Error::OffConstraints { .. } => -5.0,
        Error::NotConverged { .. } => -6.0,
        other => panic!("unexpected {other}"),
    }
}

/// Random parameters (0.8..1.2 of the defaults) and states (lean up to 0.6 rad, steer up to
/// 0.8 rad, pitch started at 0), completed by the Rust runtime; then a NaN coordinate and a
/// state off the constraints (pitch 0.1 rad off).
fn cases(count: usize, seed: u64) -> Vec<Case> {
    let defaults = Params::default().to_array();
    let mut rng = StdRng::seed_from_u64(seed);
    let mut out = Vec::new();
    while out.len() < count {
        let params: Vec<f64> = defaults
            .iter()
            .map(|v| v * rng.random_range(0.8..1.2))
            .collect();
        let mut q0 = [0.0; DOF];
        for (i, x) in q0.iter_mut().enumerate() {
            *x = match unicycle_dynamics::whipple::COORDINATES[i] {
                "lean" => rng.random_range(-0.6..0.6),
                "steer" => rng.random_range(-0.8..0.8),
                "pitch" => 0.0,
                _ => rng.random_range(-3.0..3.0),
            };
        }
        let u0: [f64; DOF] = std::array::from_fn(|_| rng.random_range(-5.0..5.0));
        let tau: [f64; INPUTS] = std::array::from_fn(|_| rng.random_range(-2.0..2.0));
        let m = Model::new(Params::from_array(params.clone().try_into().unwrap())).unwrap();
        let (mut q, mut u) = (q0, u0);
        if constrained::consistent(&m, &mut q, &mut u).is_err() {
            continue;
        }
        out.push(Case {
            params,
            q0,
            u0,
            tau,
            q,
            u,
        });
    }
    let mut nan = out[0].clone();
    nan.q0[1] = f64::NAN;
    nan.q[1] = f64::NAN;
    let mut off = out[1].clone();
    off.q[Model::DEPENDENT[0]] += 0.1;
    out.extend([nan, off]);
    out
}

/// The reference line: `0`, consistent's code then q and u, the functions at the case's
/// consistent state (in `$t` precision's rounding of it), the forward dynamics' code and
/// accelerations. A non-zero code ends the line.
fn reference(c: &Case, round: fn(f64) -> f64) -> Vec<f64> {
    let m = Model::new(Params::from_array(c.params.clone().try_into().unwrap())).unwrap();
    let mut line = vec![0.0];
    let (mut q, mut u) = (c.q0, c.u0);
    match constrained::consistent(&m, &mut q, &mut u) {
        Ok(_) => {
            line.push(0.0);
            line.extend(q);
            line.extend(u);
        }
        Err(e) => {
            line.push(code(&e));
            return line;
        }
    }
    let q = c.q.map(round);
    let u = c.u.map(round);
    let tau = c.tau.map(round);
    line.extend(m.mass_matrix(&q).iter().flatten());
    line.extend(m.coriolis(&q, &u));
    line.extend(m.gravity(&q));
    line.extend(m.generalized_forces(&q, &tau));
    line.push(m.energy(&q, &u));
    line.extend(m.contact_velocity(&q, &u));
    line.extend(m.holonomic(&q).unwrap());
    line.extend(m.holonomic_jacobian(&q).unwrap());
    line.extend(m.constraint_matrix(&q).unwrap().iter().flatten());
    line.extend(m.constraint_bias(&q, &u).unwrap());
    match m.forward_dynamics(&q, &u, &tau) {
        Ok(a) => {
            line.push(0.0);
            line.extend(a);
            let l = m.constraint_forces(&q, &u, &tau).unwrap();
            line.extend(l);
            line.extend(m.reactions(&q, &u, &a, &tau, &l).unwrap());
        }
        Err(e) => line.push(code(&e)),
    }
    line
}

fn segments() -> Vec<Segment> {
    let s = |name, len, code| Segment {
        name,
        len,
        code,
        floor: 0.0,
        slack: 1.0,
    };
    vec![
        s("consistent code", 1, true),
        s("consistent q", DOF, false),
        s("consistent u", DOF, false),
        s("mass_matrix", DOF * DOF, false),
        s("coriolis", DOF, false),
        s("gravity", DOF, false),
        s("generalized_forces", DOF, false),
        s("energy", 1, false),
        s("contact_velocity", 2, false),
        // Zero on the manifold: compared in the model's length unit (metres).
        Segment {
            floor: 1.0,
            slack: 1.0,
            ..s("holonomic", NH, false)
        },
        s("holonomic_jacobian", NH * NH, false),
        s("constraint_matrix", NC * DOF, false),
        s("constraint_bias", NC, false),
        s("forward_dynamics code", 1, true),
        s("forward_dynamics", DOF, false),
        s("constraint_forces", NC, false),
        s("reactions", NR, false),
    ]
}

fn driver(prefix: &str, ty: &str) -> String {
    let up = prefix.to_uppercase();
    format!(
        r#"#include <stdio.h>
#include "{prefix}.h"
static int rd(FILE *f, double *v) {{ return fscanf(f, "%lf", v) == 1; }}
static int vec(FILE *f, {ty} *x, int n) {{
    int i; double v;
    for (i = 0; i < n; ++i) {{ if (!rd(f, &v)) return 0; x[i] = ({ty})v; }}
    return 1;
}}
static void pr(const {ty} *x, int n) {{ int i; for (i = 0; i < n; ++i) printf(" %.17g", (double)x[i]); }}
int main(int argc, char **argv) {{
    FILE *f = fopen(argv[argc - 1], "r");
    double params[{up}_NPARAMS];
    {ty} q0[{up}_DOF], u0[{up}_DOF], tau[{up}_INPUTS], q[{up}_DOF], u[{up}_DOF], out[{up}_DOF * {up}_DOF];
    {ty} a[{up}_DOF], l[{up}_NCONSTRAINTS], r[{up}_NREACTIONS];
    {prefix}_model m;
    int i, rc;
    if (!f) return 2;
    while (rd(f, &params[0])) {{
        for (i = 1; i < {up}_NPARAMS; ++i) if (!rd(f, &params[i])) return 3;
        if (!vec(f, q0, {up}_DOF) || !vec(f, u0, {up}_DOF) || !vec(f, tau, {up}_INPUTS)) return 3;
        if (!vec(f, q, {up}_DOF) || !vec(f, u, {up}_DOF)) return 3;
        rc = {prefix}_init(&m, params);
        printf("%d", rc);
        if (rc != 0) {{ printf("\n"); continue; }}
        rc = {prefix}_consistent(&m, q0, u0);
        printf(" %d", rc);
        if (rc != 0) {{ printf("\n"); continue; }}
        pr(q0, {up}_DOF); pr(u0, {up}_DOF);
        {prefix}_mass_matrix(&m, q, out); pr(out, {up}_DOF * {up}_DOF);
        {prefix}_coriolis(&m, q, u, out); pr(out, {up}_DOF);
        {prefix}_gravity(&m, q, out); pr(out, {up}_DOF);
        {prefix}_generalized_forces(&m, q, tau, out); pr(out, {up}_DOF);
        printf(" %.17g", (double){prefix}_energy(&m, q, u));
        {prefix}_contact_velocity(&m, q, u, out); pr(out, {up}_NCONTACT);
        if ({prefix}_holonomic(&m, q, out)) return 4; pr(out, {up}_NHOLONOMIC);
        if ({prefix}_holonomic_jacobian(&m, q, out)) return 4; pr(out, {up}_NHOLONOMIC * {up}_NHOLONOMIC);
        if ({prefix}_constraint_matrix(&m, q, out)) return 4; pr(out, {up}_NCONSTRAINTS * {up}_DOF);
        if ({prefix}_constraint_bias(&m, q, u, out)) return 4; pr(out, {up}_NCONSTRAINTS);
        rc = {prefix}_forward_dynamics(&m, q, u, tau, out);
        printf(" %d", rc);
        if (rc == 0) {{
            pr(out, {up}_DOF);
            for (i = 0; i < {up}_DOF; ++i) a[i] = out[i];
            if ({prefix}_constraint_forces(&m, q, u, tau, l)) return 5;
            pr(l, {up}_NCONSTRAINTS);
            if ({prefix}_reactions(&m, q, u, a, tau, l, r)) return 6;
            pr(r, {up}_NREACTIONS);
        }}
        printf("\n");
    }}
    fclose(f);
    return 0;
}}
"#
    )
}

fn c_output(dir: &Path, prefix: &str, ty: &str, input: &Path) -> String {
    c_driver_output(dir, prefix, &driver(prefix, ty), &[input])
}

fn write_cases(dir: &Path, cases: &[Case]) -> std::path::PathBuf {
    let input = dir.join("cases.txt");
    let text: Vec<String> = cases.iter().map(Case::line).collect();
    std::fs::write(&input, text.join("\n") + "\n").unwrap();
    input
}

/// The codes of the two error cases at the end of an output.
fn error_codes(out: &str) -> (String, String) {
    let lines: Vec<&str> = out.lines().filter(|l| !l.trim().is_empty()).collect();
    let n = lines.len();
    (lines[n - 2].to_string(), lines[n - 1].to_string())
}

#[test]
fn bicycle_c_equals_rust_runtime() {
    let dir = tempfile::tempdir().unwrap();
    let cases = cases(300, 31);
    let input = write_cases(dir.path(), &cases);
    let want: Vec<Vec<f64>> = cases.iter().map(|c| reference(c, |v| v)).collect();
    let got = c_output(dir.path(), "whipple", "double", &input);
    let worst = compare_segments("whipple.c", &want, &got, &segments(), 1e-12)
        .unwrap_or_else(|e| panic!("{e}"));
    eprintln!("whipple.c: worst relative difference from Rust {worst:.1e}");
    let (nan, off) = error_codes(&got);
    assert_eq!(
        nan, "0 -1",
        "a NaN coordinate: consistent returns ERR_NON_FINITE"
    );
    assert!(off.ends_with(" -5"), "off the constraints: {off}");

    // Single precision: the f64 runtime at the f32-rounded consistent state.
    let want: Vec<Vec<f64>> = cases
        .iter()
        .map(|c| reference(c, |v| v as f32 as f64))
        .collect();
    let got = c_output(dir.path(), "whipple_f32", "float", &input);
    let worst = compare_segments("whipple_f32.c", &want, &got, &segments(), 1e-4)
        .unwrap_or_else(|e| panic!("{e}"));
    eprintln!("whipple_f32.c: worst relative difference from the f64 runtime {worst:.1e}");
    assert!(
        worst > 1e-10,
        "whipple_f32.c does not look like single precision"
    );
}

/// The tolerances the C header states are the Rust runtime's.
#[test]
fn c_tolerances_are_the_runtimes() {
    let h = std::fs::read_to_string(root().join("generated/c/whipple.h")).unwrap();
    let value = |name: &str| -> f64 {
        let line = h
            .lines()
            .find(|l| l.starts_with(&format!("#define WHIPPLE_{name} ")))
            .unwrap_or_else(|| panic!("WHIPPLE_{name} in whipple.h"));
        line.rsplit(' ').next().unwrap().parse().unwrap()
    };
    assert_eq!(
        value("HOLONOMIC_TOLERANCE"),
        constrained::HOLONOMIC_TOLERANCE
    );
    assert_eq!(value("VELOCITY_TOLERANCE"), constrained::VELOCITY_TOLERANCE);
    assert_eq!(
        value("VELOCITY_TOLERANCE_ABS"),
        constrained::VELOCITY_TOLERANCE_ABS
    );
    assert_eq!(value("CONVERGED"), constrained::CONVERGED);
    assert_eq!(value("NHOLONOMIC") as usize, NH);
    assert_eq!(value("NCONSTRAINTS") as usize, NC);
}

#[test]
fn bicycle_octave_equals_rust_runtime() {
    if !octave_available() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let cases = cases(300, 41);
    let input = write_cases(dir.path(), &cases);
    let want: Vec<Vec<f64>> = cases.iter().map(|c| reference(c, |v| v)).collect();
    let names: Vec<String> = Params::NAMES.iter().map(|p| format!("'{p}'")).collect();
    let (np, n, ni) = (Params::NAMES.len(), DOF, INPUTS);
    let script = format!(
        r#"addpath('{dir}');
names = {{{names}}};
X = load('{input}');
for r = 1:size(X, 1)
  row = X(r, :);
  p = struct();
  for i = 1:{np}
    p.(names{{i}}) = row(i);
  end
  at = {np};
  q0 = row(at + (1:{n}))'; at = at + {n};
  u0 = row(at + (1:{n}))'; at = at + {n};
  tau = row(at + (1:{ni}))'; at = at + {ni};
  q = row(at + (1:{n}))'; at = at + {n};
  u = row(at + (1:{n}))';
  try
    [qc, uc] = whipple_consistent(p, q0, u0);
  catch err
    if strcmp(err.identifier, 'whipple:nonFinite')
      fprintf('0 -1\n');
    else
      fprintf('0 -6\n');
    end
    continue;
  end
  M = whipple_mass_matrix(p, q);
  v = [0, 0, qc', uc', reshape(M', 1, []), whipple_coriolis(p, q, u)', whipple_gravity(p, q)', ...
       whipple_generalized_forces(p, q, tau)', whipple_energy(p, q, u), whipple_contact_velocity(p, q, u)', ...
       whipple_holonomic(p, q)', reshape(whipple_holonomic_jacobian(p, q)', 1, []), ...
       reshape(whipple_constraint_matrix(p, q)', 1, []), whipple_constraint_bias(p, q, u)'];
  try
    a = whipple_forward_dynamics(p, q, u, tau);
    l = whipple_constraint_forces(p, q, u, tau);
    v = [v, 0, a', l', whipple_reactions(p, q, u, a, tau, l)'];
  catch err
    if strcmp(err.identifier, 'whipple:offConstraints')
      v = [v, -5];
    else
      v = [v, -2];
    end
  end
  fprintf('%.17g ', v);
  fprintf('\n');
end
skip_plot = true;
whipple_example;
if ~(abs(drift) < 1e-6)
  error('example: energy drift %g', drift);
end
"#,
        dir = root().join("generated/matlab/whipple").display(),
        names = names.join(", "),
        input = input.display(),
    );
    let file = dir.path().join("check.m");
    std::fs::write(&file, script).unwrap();
    let out = run(
        Command::new("octave")
            .args(["--no-gui", "--quiet", "--no-window-system"])
            .arg(&file),
        "octave",
    );
    let (data, report) = out.trim_end().rsplit_once('\n').expect("lines");
    assert!(report.starts_with("whipple:"), "{report}");
    eprintln!("{report}");
    let worst = compare_segments("whipple (Octave)", &want, data, &segments(), 1e-12)
        .unwrap_or_else(|e| panic!("{e}"));
    eprintln!("whipple (Octave): worst relative difference from Rust {worst:.1e}");
    let (nan, off) = error_codes(data);
    assert_eq!(nan.trim(), "0 -1", "a NaN coordinate: whipple:nonFinite");
    assert!(
        off.trim_end().ends_with(" -5"),
        "off the constraints: {off}"
    );
}

/// The constraint forces are the front wheel's contact force: at rest upright, and rolling
/// straight upright at constant speed, its magnitude is the static load of the front contact,
/// `N_F = g (m_B x_B + m_H x_H + m_F w) / w` (moments about the rear contact; the benchmark's
/// masses and centre positions), independent of speed.
#[test]
fn bicycle_constraint_forces_are_the_front_contact_load() {
    let p = Params::default();
    let m = Model::new(p).unwrap();
    let load = p.g * (p.mb * p.xb + p.mh * p.xh + p.mf * p.w) / p.w;
    let names = unicycle_dynamics::whipple::COORDINATES;
    let at = |n: &str| names.iter().position(|c| *c == n).unwrap();
    for speed in [0.0, 3.0, 6.0] {
        let mut q = [0.0; DOF];
        let mut u = [0.0; DOF];
        u[at("rear_wheel")] = -speed / p.rr;
        constrained::consistent(&m, &mut q, &mut u).unwrap();
        let l = m.constraint_forces(&q, &u, &[0.0; INPUTS]).unwrap();
        let norm = l.iter().map(|x| x * x).sum::<f64>().sqrt();
        eprintln!(
            "whipple at {speed} m/s: |front contact force| {norm:.12} N, static load {load:.12} N"
        );
        assert!((norm - load).abs() < 1e-9 * load, "{norm} vs {load}");
    }
}
