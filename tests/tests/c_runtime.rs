//! The committed C code (`generated/c/`) compiles with `gcc -std=c99 -O2 -Wall -Wextra
//! -Werror -pedantic` and, at 300 random states and parameter sets per model, every function
//! (the derivatives of the forward and inverse dynamics too) equals the Rust runtime (f64:
//! relative error ≤ 1e-12 of each function's output; f32:
//! ≤ 1e-4 at tilts up to 1 rad). The error paths — a negative inertia, a NaN coordinate —
//! return the codes the header documents.

use std::path::Path;

use unicycle_tests::foreign::{c_driver_output, compare, samples, segments, Sample};
use unicycle_tests::reference_line;

/// A driver that reads samples from argv[1] and prints one line per sample
/// (see `unicycle_tests::foreign`).
fn driver(prefix: &str, ty: &str) -> String {
    let up = prefix.to_uppercase();
    format!(
        r#"#include <stdio.h>
#include "{prefix}.h"
static int rd(FILE *f, double *v) {{ return fscanf(f, "%lf", v) == 1; }}
int main(int argc, char **argv) {{
    FILE *f = fopen(argv[argc - 1], "r");
    double params[{up}_NPARAMS], v;
    {ty} q[{up}_DOF], u[{up}_DOF], tau[{up}_INPUTS], out[{up}_DOF * {up}_DOF], r[{up}_NREACTIONS];
    {ty} dq[{up}_DOF * {up}_DOF], du[{up}_DOF * {up}_DOF], dt[{up}_DOF * {up}_INPUTS];
    {prefix}_model m;
    int i, rc;
    if (!f) return 2;
    while (rd(f, &params[0])) {{
        for (i = 1; i < {up}_NPARAMS; ++i) if (!rd(f, &params[i])) return 3;
        for (i = 0; i < {up}_DOF; ++i) {{ if (!rd(f, &v)) return 3; q[i] = ({ty})v; }}
        for (i = 0; i < {up}_DOF; ++i) {{ if (!rd(f, &v)) return 3; u[i] = ({ty})v; }}
        for (i = 0; i < {up}_INPUTS; ++i) {{ if (!rd(f, &v)) return 3; tau[i] = ({ty})v; }}
        rc = {prefix}_init(&m, params);
        printf("%d", rc);
        if (rc == 0) {{
            {prefix}_mass_matrix(&m, q, out);
            for (i = 0; i < {up}_DOF * {up}_DOF; ++i) printf(" %.17g", (double)out[i]);
            {prefix}_coriolis(&m, q, u, out);
            for (i = 0; i < {up}_DOF; ++i) printf(" %.17g", (double)out[i]);
            {prefix}_gravity(&m, q, out);
            for (i = 0; i < {up}_DOF; ++i) printf(" %.17g", (double)out[i]);
            {prefix}_generalized_forces(&m, q, tau, out);
            for (i = 0; i < {up}_DOF; ++i) printf(" %.17g", (double)out[i]);
            printf(" %.17g", (double){prefix}_energy(&m, q, u));
            {prefix}_contact_velocity(&m, q, u, out);
            for (i = 0; i < {up}_NCONTACT; ++i) printf(" %.17g", (double)out[i]);
            rc = {prefix}_forward_dynamics(&m, q, u, tau, out);
            printf(" %d", rc);
            if (rc == 0) {{
                for (i = 0; i < {up}_DOF; ++i) printf(" %.17g", (double)out[i]);
                {prefix}_reactions(&m, q, u, out, tau, r);
                for (i = 0; i < {up}_NREACTIONS; ++i) printf(" %.17g", (double)r[i]);
                if ({prefix}_forward_dynamics_derivatives(&m, q, u, tau, dq, du, dt) != 0) return 4;
                for (i = 0; i < {up}_DOF * {up}_DOF; ++i) printf(" %.17g", (double)dq[i]);
                for (i = 0; i < {up}_DOF * {up}_DOF; ++i) printf(" %.17g", (double)du[i]);
                for (i = 0; i < {up}_DOF * {up}_INPUTS; ++i) printf(" %.17g", (double)dt[i]);
                {prefix}_inverse_dynamics_derivatives(&m, q, u, out, dq, du);
                for (i = 0; i < {up}_DOF * {up}_DOF; ++i) printf(" %.17g", (double)dq[i]);
                for (i = 0; i < {up}_DOF * {up}_DOF; ++i) printf(" %.17g", (double)du[i]);
            }}
        }}
        printf("\n");
    }}
    fclose(f);
    return 0;
}}
"#
    )
}

/// Compiles `<prefix>.c` strictly, links the driver, runs it on the samples.
fn c_output(dir: &Path, prefix: &str, ty: &str, samples: &[Sample]) -> String {
    let input = dir.join(format!("{prefix}.in"));
    let text: Vec<String> = samples.iter().map(Sample::line).collect();
    std::fs::write(&input, text.join("\n") + "\n").unwrap();
    c_driver_output(dir, prefix, &driver(prefix, ty), &[&input])
}

macro_rules! check {
    ($name:literal, $m:ident) => {{
        use unicycle_dynamics::$m::{Params, DOF, INPUTS};
        let dir = tempfile::tempdir().unwrap();
        let segs = segments(DOF, INPUTS, 2, unicycle_dynamics::$m::REACTIONS.len());
        let defaults = Params::default().to_array();
        // f64: broad states (tilt up to 1.5 rad), all functions, 1e-12.
        let s = samples(&defaults, DOF, INPUTS, 300, 1.5, 12);
        let want: Vec<Vec<f64>> = s
            .iter()
            .map(|x| reference_line!($m, unicycle_dynamics::$m::Model, f64, x))
            .collect();
        let got = c_output(dir.path(), $name, "double", &s);
        let worst = compare(concat!($name, ".c"), &want, &got, &segs, 1e-12)
            .unwrap_or_else(|e| panic!("{e}"));
        eprintln!(
            "{}.c: worst relative difference from Rust {worst:.1e}",
            $name
        );
        // The error cases are in the output: a bad parameter and a NaN coordinate.
        let lines: Vec<&str> = got.lines().collect();
        let n = lines.len();
        let bad = (-100 - (defaults.len() as i64 - 1)).to_string();
        assert_eq!(
            lines[n - 2],
            bad,
            "{}: init code for a negative inertia",
            $name
        );
        assert!(
            lines[n - 1].ends_with(" -1"),
            "{}: NaN coordinate: {}",
            $name,
            lines[n - 1]
        );
        // f32: tilt up to 1 rad, against the f64 runtime, 1e-4.
        let s = samples(&defaults, DOF, INPUTS, 300, 1.0, 13);
        let want: Vec<Vec<f64>> = s
            .iter()
            .map(|x| {
                // The f64 reference at the f32-rounded state (the C code sees that state).
                let r = Sample {
                    q: x.q.iter().map(|v| *v as f32 as f64).collect(),
                    u: x.u.iter().map(|v| *v as f32 as f64).collect(),
                    tau: x.tau.iter().map(|v| *v as f32 as f64).collect(),
                    ..x.clone()
                };
                reference_line!($m, unicycle_dynamics::$m::Model, f64, &r)
            })
            .collect();
        let got = c_output(dir.path(), concat!($name, "_f32"), "float", &s);
        let worst = compare(concat!($name, "_f32.c"), &want, &got, &segs, 1e-4)
            .unwrap_or_else(|e| panic!("{e}"));
        eprintln!(
            "{}_f32.c: worst relative difference from the f64 runtime {worst:.1e}",
            $name
        );
        assert!(
            worst > 1e-10,
            "{}_f32.c: does not look like single precision",
            $name
        );
    }};
}

#[test]
fn c_equals_rust_runtime() {
    check!("wheel", wheel);
    check!("wheel_frame", wheel_frame);
    check!("unicycle", unicycle);
}

/// The C files' own sin and cos of the coordinates (`codegen/src/c/trig.rs`: a Cody–Waite
/// reduction and fdlibm's kernels, Cephes' in float) against libm's, over ±1000 rad and at
/// the edges of their ranges: within 2^-52 in double (one ulp near ±1), 2^-22 in float, and
/// NaN for NaN and ±∞; `sincos` bit for bit the two apart. The committed `unicycle.c` is
/// included whole, so its helpers are exactly what a user compiles.
#[test]
fn c_trig_matches_libm() {
    use unicycle_tests::foreign::run;
    let dir = tempfile::tempdir().unwrap();
    let c_dir = unicycle_tests::root().join("generated/c");
    for (prefix, ty, tol) in [
        ("unicycle", "double", f64::EPSILON),
        ("unicycle_f32", "float", 2.0 * f64::from(f32::EPSILON)),
    ] {
        let program = format!(
            r#"#include <stdio.h>
#include "{prefix}.c"
static double worst = 0.0;
static int apart = 0;
static void at(double x) {{
    const {ty} t = ({ty})x;
    const double e = fabs((double){prefix}_sin(t) - sin((double)t));
    const double f = fabs((double){prefix}_cos(t) - cos((double)t));
    {ty} sn, cs;
    {prefix}_sincos(t, &sn, &cs);
    if (e > worst) worst = e;
    if (f > worst) worst = f;
    /* (float)1e300 is infinite: NaN there, from both. */
    if (!(sn == {prefix}_sin(t) || (isnan(sn) && isnan({prefix}_sin(t))))) apart = 1;
    if (!(cs == {prefix}_cos(t) || (isnan(cs) && isnan({prefix}_cos(t))))) apart = 1;
}}
int main(void) {{
    const double edges[] = {{0.0, 1e-300, 1e-8, 0.7853981633974483, 1.5707963267948966,
        3.141592653589793, 8191.9, 8192.0, 8192.5, 524287.9, 524288.0, 524288.1, 1e7, 1e300}};
    double x;
    unsigned i;
    for (x = -1000.0; x < 1000.0; x += 0.0012345678) at(x);
    for (i = 0; i < sizeof edges / sizeof edges[0]; ++i) {{ at(edges[i]); at(-edges[i]); }}
    {ty} sn, cs;
    {prefix}_sincos(({ty})NAN, &sn, &cs);
    printf("%.17g %d %d\n", worst,
           isnan((double){prefix}_sin(({ty})NAN)) && isnan((double){prefix}_cos(({ty})INFINITY))
               && isnan((double)sn) && isnan((double)cs),
           apart);
    return 0;
}}
"#
        );
        let src = dir.path().join(format!("{prefix}_trig.c"));
        std::fs::write(&src, program).unwrap();
        let exe = dir.path().join(format!("{prefix}_trig"));
        run(
            std::process::Command::new("gcc")
                .args(["-std=c99", "-O2", "-Wall", "-Werror", "-I"])
                .arg(&c_dir)
                .arg(&src)
                .arg("-lm")
                .arg("-o")
                .arg(&exe),
            &format!("gcc {prefix}_trig.c"),
        );
        let out = run(
            &mut std::process::Command::new(&exe),
            &exe.display().to_string(),
        );
        let mut it = out.split_whitespace();
        let worst: f64 = it.next().unwrap().parse().unwrap();
        assert!(
            worst <= tol,
            "{prefix}: sin/cos within {worst:e} of libm, want ≤ {tol:e}"
        );
        assert_eq!(it.next(), Some("1"), "{prefix}: NaN and ∞ give NaN");
        assert_eq!(
            it.next(),
            Some("0"),
            "{prefix}: sincos differs from sin and cos apart"
        );
    }
}
