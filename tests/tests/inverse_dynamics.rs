//! `inverse_dynamics(q, u, u̇) = M u̇ + C + G` (a row of the generator's table, printed in
//! Rust f64 and f32, C and MATLAB alike) inverts `forward_dynamics`: at 300 random states and
//! inputs per model, the generalized forces it returns for the accelerations that
//! `forward_dynamics` computed equal `generalized_forces(q, τ)` — in Rust (f64: 1e-12 of the
//! balance's largest term, f32: 1e-4) and in the generated C (double, 1e-12), compiled under
//! the strict flags.

use std::process::Command;

use rand::{rngs::StdRng, Rng, SeedableRng};
use unicycle_tests::foreign::c_driver_output;

/// The largest difference relative to the largest term of the balance `M u̇ + C + G = Q`
/// (`Q` alone can be small where the others cancel).
fn rel(got: &[f64], want: &[f64], terms: &[&[f64]]) -> f64 {
    let scale = want
        .iter()
        .chain(terms.iter().flat_map(|t| t.iter()))
        .fold(1e-300f64, |m, v| m.max(v.abs()));
    got.iter()
        .zip(want)
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs() / scale))
}

macro_rules! rust_check {
    ($m:ident) => {{
        use unicycle_dynamics::$m::{f32, Model, Params, DOF, INPUTS};
        let m = Model::new(Params::default()).unwrap();
        let m32 = f32::Model::new(Params::default()).unwrap();
        let mut rng = StdRng::seed_from_u64(7);
        let (mut worst, mut worst32) = (0.0f64, 0.0f64);
        for _ in 0..300 {
            let q: [f64; DOF] = std::array::from_fn(|i| {
                if i == 1 {
                    rng.random_range(-1.0..1.0)
                } else {
                    rng.random_range(-3.0..3.0)
                }
            });
            let u: [f64; DOF] = std::array::from_fn(|_| rng.random_range(-5.0..5.0));
            let tau: [f64; INPUTS] = std::array::from_fn(|_| rng.random_range(-2.0..2.0));
            let a = m.forward_dynamics(&q, &u, &tau).unwrap();
            let want = m.generalized_forces(&q, &tau);
            let (cc, gg) = (m.coriolis(&q, &u), m.gravity(&q));
            let terms: [&[f64]; 2] = [&cc, &gg];
            worst = worst.max(rel(&m.inverse_dynamics(&q, &u, &a), &want, &terms));
            let c = |v: &[f64]| -> Vec<f32> { v.iter().map(|x| *x as f32).collect() };
            let (q32, u32_, a32) = (c(&q), c(&u), c(&a));
            let got32 = m32.inverse_dynamics(
                &q32.try_into().unwrap(),
                &u32_.try_into().unwrap(),
                &a32.try_into().unwrap(),
            );
            let got32: Vec<f64> = got32.iter().map(|v| *v as f64).collect();
            worst32 = worst32.max(rel(&got32, &want, &terms));
        }
        eprintln!(
            "{}: inverse_dynamics ∘ forward_dynamics = Q to {worst:.1e} (f32 {worst32:.1e})",
            stringify!($m)
        );
        assert!(worst < 1e-12, "{}: {worst:e}", stringify!($m));
        assert!(worst32 < 1e-4, "{} f32: {worst32:e}", stringify!($m));
    }};
}

#[test]
fn inverse_dynamics_inverts_forward_dynamics_in_rust() {
    rust_check!(wheel);
    rust_check!(wheel_frame);
    rust_check!(unicycle);
}

#[test]
fn inverse_dynamics_inverts_forward_dynamics_in_c() {
    if Command::new("gcc").arg("--version").output().is_err() {
        eprintln!("gcc not found: C check skipped");
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    for name in ["wheel", "wheel_frame", "unicycle"] {
        let up = name.to_uppercase();
        let driver = format!(
            r#"#include <stdio.h>
#include <stdlib.h>
#include <math.h>
#include "{name}.h"
int main(void) {{
    double params[{up}_NPARAMS], q[{up}_DOF], u[{up}_DOF], tau[{up}_INPUTS], a[{up}_DOF], f[{up}_DOF], want[{up}_DOF], cc[{up}_DOF], gg[{up}_DOF];
    double worst = 0.0;
    {name}_model m;
    int k, i;
    srand(11);
    {name}_default_params(params);
    if ({name}_init(&m, params)) return 1;
    for (k = 0; k < 300; ++k) {{
        double scale = 1e-300;
        for (i = 0; i < {up}_DOF; ++i) {{
            q[i] = (i == 1 ? 2.0 : 6.0) * ((double)rand() / RAND_MAX - 0.5);
            u[i] = 10.0 * ((double)rand() / RAND_MAX - 0.5);
        }}
        for (i = 0; i < {up}_INPUTS; ++i) tau[i] = 4.0 * ((double)rand() / RAND_MAX - 0.5);
        if ({name}_forward_dynamics(&m, q, u, tau, a)) return 2;
        {name}_inverse_dynamics(&m, q, u, a, f);
        {name}_generalized_forces(&m, q, tau, want);
        {name}_coriolis(&m, q, u, cc);
        {name}_gravity(&m, q, gg);
        for (i = 0; i < {up}_DOF; ++i) {{
            if (fabs(want[i]) > scale) scale = fabs(want[i]);
            if (fabs(cc[i]) > scale) scale = fabs(cc[i]);
            if (fabs(gg[i]) > scale) scale = fabs(gg[i]);
        }}
        for (i = 0; i < {up}_DOF; ++i) if (fabs(f[i] - want[i]) / scale > worst) worst = fabs(f[i] - want[i]) / scale;
    }}
    printf("%.3e\n", worst);
    return 0;
}}
"#
        );
        let out = c_driver_output(dir.path(), name, &driver, &[]);
        let worst: f64 = out.trim().parse().unwrap();
        eprintln!("{name}.c: inverse_dynamics ∘ forward_dynamics = Q to {worst:.1e}");
        assert!(worst < 1e-12, "{name}.c: {worst:e}");
    }
}
