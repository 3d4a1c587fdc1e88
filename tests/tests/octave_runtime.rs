//! The committed MATLAB/Octave code (`generated/matlab/`) in GNU Octave equals the Rust
//! runtime at 300 random states and parameter sets per model, every function, relative
//! error ≤ 1e-12 of each function's output; a NaN coordinate raises `<model>:nonFinite`; each
//! model's `ode45` example runs and conserves energy.
//!
//! Needs `octave` on PATH. Without it the test says so and passes, unless
//! `UNICYCLE_REQUIRE_OCTAVE=1` (set by `.ci/run`, which installs Octave) makes it fail.

use std::process::Command;

use unicycle_tests::foreign::{compare, octave_available, samples, segments, Sample};
use unicycle_tests::{reference_line, root};

/// An Octave script: reads the samples, prints one line per sample, then runs the example.
fn script(name: &str, params: &[&str], dof: usize, inputs: usize, input: &str) -> String {
    let names: Vec<String> = params.iter().map(|p| format!("'{p}'")).collect();
    let np = params.len();
    format!(
        r#"addpath('{dir}');
names = {{{names}}};
X = load('{input}');
for r = 1:size(X, 1)
  row = X(r, :);
  p = struct();
  for i = 1:{np}
    p.(names{{i}}) = row(i);
  end
  q = row({np} + (1:{dof}))';
  u = row({np} + {dof} + (1:{dof}))';
  tau = row({np} + 2 * {dof} + (1:{inputs}))';
  M = {name}_mass_matrix(p, q);
  v = [0, reshape(M', 1, []), {name}_coriolis(p, q, u)', {name}_gravity(p, q)', ...
       {name}_generalized_forces(p, q, tau)', {name}_energy(p, q, u), {name}_contact_velocity(p, q, u)'];
  try
    a = {name}_forward_dynamics(p, q, u, tau);
    v = [v, 0, a', {name}_reactions(p, q, u, a, tau)'];
    [dq, du, dt] = {name}_forward_dynamics_derivatives(p, q, u, tau);
    [iq, iu] = {name}_inverse_dynamics_derivatives(p, q, u, a);
    v = [v, reshape(dq', 1, []), reshape(du', 1, []), reshape(dt', 1, []), ...
         reshape(iq', 1, []), reshape(iu', 1, [])];
  catch err
    if strcmp(err.identifier, '{name}:nonFinite')
      v = [v, -1];
    else
      v = [v, -2];
    end
  end
  fprintf('%.17g ', v);
  fprintf('\n');
end
skip_plot = true;
{name}_example;
if ~(abs(drift) < 1e-8)
  error('example: energy drift %g', drift);
end
"#,
        dir = root().join("generated/matlab").join(name).display(),
        names = names.join(", "),
    )
}

macro_rules! check {
    ($name:literal, $m:ident) => {{
        use unicycle_dynamics::$m::{Params, DOF, INPUTS};
        let dir = tempfile::tempdir().unwrap();
        let defaults = Params::default().to_array();
        let mut s = samples(&defaults, DOF, INPUTS, 300, 1.5, 21);
        // MATLAB's functions take p as given (no validation): drop the bad-parameter case.
        s.remove(s.len() - 2);
        let want: Vec<Vec<f64>> = s
            .iter()
            .map(|x| reference_line!($m, unicycle_dynamics::$m::Model, f64, x))
            .collect();
        let input = dir.path().join("samples.txt");
        let text: Vec<String> = s.iter().map(Sample::line).collect();
        std::fs::write(&input, text.join("\n") + "\n").unwrap();
        let file = dir.path().join("check.m");
        std::fs::write(
            &file,
            script(
                $name,
                &Params::NAMES,
                DOF,
                INPUTS,
                &input.display().to_string(),
            ),
        )
        .unwrap();
        let out = Command::new("octave")
            .args(["--no-gui", "--quiet", "--no-window-system"])
            .arg(&file)
            .output()
            .expect("octave runs");
        let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
        assert!(
            out.status.success(),
            "{}: octave failed:\n{stdout}{}",
            $name,
            String::from_utf8_lossy(&out.stderr)
        );
        // The last line is the example's report.
        let (data, report) = stdout.trim_end().rsplit_once('\n').expect("lines");
        assert!(report.starts_with(concat!($name, ":")), "{report}");
        eprintln!("{report}");
        let worst = compare(
            concat!($name, " (Octave)"),
            &want,
            data,
            &segments(DOF, INPUTS, 2, unicycle_dynamics::$m::REACTIONS.len()),
            1e-12,
        )
        .unwrap_or_else(|e| panic!("{e}"));
        eprintln!(
            "{} (Octave): worst relative difference from Rust {worst:.1e}",
            $name
        );
        assert!(
            data.trim_end().ends_with(" -1"),
            "{}: NaN coordinate not rejected",
            $name
        );
    }};
}

#[test]
fn octave_equals_rust_runtime() {
    if !octave_available() {
        return;
    }
    check!("wheel", wheel);
    check!("wheel_frame", wheel_frame);
    check!("unicycle", unicycle);
}
