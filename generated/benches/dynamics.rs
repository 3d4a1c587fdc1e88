//! Time per call of each generated function. Run: `cargo bench -p unicycle-dynamics`.
//! The side-by-side comparison with SymPy's cse-optimized Rust is
//! `../shared/bench/compare-with-sympy.sh` (run from the project root).

use divan::black_box as bb;

fn main() {
    divan::Divan::from_args()
        .sample_count(200)
        .sample_size(2000)
        .main();
}

macro_rules! bench_model {
    ($m:ident, $q:expr, $u:expr, $tau:expr) => {
        mod $m {
            use super::bb;
            use unicycle_dynamics::$m::{Model, Params};

            fn model() -> Model {
                Model::new(Params::default()).unwrap()
            }

            #[divan::bench]
            fn mass_matrix(b: divan::Bencher) {
                let m = model();
                b.bench(|| m.mass_matrix(bb(&$q)));
            }

            #[divan::bench]
            fn coriolis(b: divan::Bencher) {
                let m = model();
                b.bench(|| m.coriolis(bb(&$q), bb(&$u)));
            }

            #[divan::bench]
            fn gravity(b: divan::Bencher) {
                let m = model();
                b.bench(|| m.gravity(bb(&$q)));
            }

            #[divan::bench]
            fn generalized_forces(b: divan::Bencher) {
                let m = model();
                b.bench(|| m.generalized_forces(bb(&$q), bb(&$tau)));
            }

            #[divan::bench]
            fn m_c_g_q(b: divan::Bencher) {
                let m = model();
                b.bench(|| {
                    let q = bb($q);
                    let u = bb($u);
                    (
                        m.mass_matrix(&q),
                        m.coriolis(&q, &u),
                        m.gravity(&q),
                        m.generalized_forces(&q, bb(&$tau)),
                    )
                });
            }

            #[divan::bench]
            fn forward_dynamics(b: divan::Bencher) {
                let m = model();
                b.bench(|| m.forward_dynamics(bb(&$q), bb(&$u), bb(&$tau)));
            }

            /// The single-precision twin, at the same state rounded to f32.
            #[divan::bench]
            fn forward_dynamics_f32(b: divan::Bencher) {
                let m = unicycle_dynamics::$m::f32::Model::new(Params::default()).unwrap();
                let (q, u, tau) = (
                    $q.map(|v: f64| v as f32),
                    $u.map(|v: f64| v as f32),
                    $tau.map(|v: f64| v as f32),
                );
                b.bench(|| m.forward_dynamics(bb(&q), bb(&u), bb(&tau)));
            }

            #[divan::bench]
            fn energy(b: divan::Bencher) {
                let m = model();
                b.bench(|| m.energy(bb(&$q), bb(&$u)));
            }
        }
    };
}

bench_model!(wheel, [0.1, 0.2, 0.3], [1.0, 0.5, -0.3], [0.2]);
bench_model!(
    wheel_frame,
    [0.1, 0.2, 0.3, 0.4],
    [1.0, 0.5, -0.3, 0.2],
    [0.2]
);
bench_model!(
    unicycle,
    [0.1, 0.2, 0.3, 0.4, 0.5],
    [1.0, 0.5, -0.3, 0.2, 3.0],
    [0.1, 0.2]
);

/// The Whipple bicycle (constrained: the forward dynamics solve with the front wheel's
/// constraints), at a consistent state rolling at 5 m/s, leaned and steered a little.
mod whipple {
    use super::bb;
    use unicycle_dynamics::whipple::{Model, Params};

    fn state() -> (Model, [f64; 6], [f64; 6]) {
        let m = Model::new(Params::default()).unwrap();
        let mut q = [0.0, 0.05, 0.0, 0.02, 0.0, 0.0];
        let mut u = [0.0, 0.1, 0.0, 0.05, 5.0 / 0.3, 0.0];
        unicycle_dynamics::constrained::consistent(&m, &mut q, &mut u).unwrap();
        (m, q, u)
    }

    #[divan::bench]
    fn forward_dynamics(b: divan::Bencher) {
        let (m, q, u) = state();
        b.bench(|| m.forward_dynamics(bb(&q), bb(&u), bb(&[0.1, 0.2])));
    }

    #[divan::bench]
    fn m_c_g_q(b: divan::Bencher) {
        let (m, q, u) = state();
        b.bench(|| {
            let q = bb(q);
            let u = bb(u);
            (
                m.mass_matrix(&q),
                m.coriolis(&q, &u),
                m.gravity(&q),
                m.generalized_forces(&q, bb(&[0.1, 0.2])),
            )
        });
    }
}
