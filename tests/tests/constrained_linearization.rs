//! The bicycle's linearization on its constraint manifold from the generated code
//! (`unicycle_sim::linearize`: the generated derivatives of `M`, `r`, `A`, `b` and `h`) equals
//! the one by dual numbers through the CAS-free structured derivation of its model file
//! (`Constrained::linearize`, which differentiates the numbers, not the formulas) at random
//! consistent states — leaning, steering, accelerating, pushed — and reproduces the
//! eigenvalues of Meijaard et al. (2007), Table 2, at four speeds.

use rand::{rngs::StdRng, Rng, SeedableRng};
use unicycle_derive::constrained::Constrained;
use unicycle_derive::{structured, Model as File};
use unicycle_dynamics::whipple::{Model, Params, DOF, INPUTS};
use unicycle_dynamics::Dynamics;
use unicycle_sim::linearize::{eigenvalues, linearize};
use unicycle_sim::{Compiled, System};
use unicycle_tests::root;

fn dual_model() -> Constrained {
    let file = File::load(&root().join("models/whipple.toml")).unwrap_or_else(|e| panic!("{e}"));
    let s = structured::derive(&file).unwrap_or_else(|e| panic!("{e}"));
    Constrained::new(&s).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn generated_linearization_equals_dual_numbers_at_random_states() {
    let c = dual_model();
    let sys = Compiled(Model::new(Params::default()).unwrap());
    let params = <Model as Dynamics<DOF, INPUTS>>::DEFAULTS;
    let mut rng = StdRng::seed_from_u64(7);
    let mut worst = 0.0f64;
    let mut done = 0;
    while done < 40 {
        let mut q: [f64; DOF] = std::array::from_fn(|_| rng.random_range(-0.4..0.4));
        let mut u: [f64; DOF] = std::array::from_fn(|_| rng.random_range(-3.0..3.0));
        let tau: [f64; INPUTS] = std::array::from_fn(|_| rng.random_range(-1.0..1.0));
        if sys.make_consistent(&mut q, &mut u).is_err() {
            continue;
        }
        let ours = linearize(&sys, &q, &u, &tau).unwrap_or_else(|e| panic!("{e}"));
        let mut full = q.to_vec();
        full.extend([0.0, 0.0]);
        let dual = c
            .linearize(params, &full, &u, &tau)
            .unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(ours.states, dual.states);
        let scale = ours
            .a
            .iter()
            .chain(ours.b.iter())
            .fold(1.0f64, |m, v| m.max(v.abs()));
        for r in 0..ours.states.len() {
            for k in 0..ours.states.len() {
                worst = worst.max((ours.a[(r, k)] - dual.a[r][k]).abs() / scale);
            }
            for k in 0..INPUTS {
                worst = worst.max((ours.b[(r, k)] - dual.b[r][k]).abs() / scale);
            }
        }
        done += 1;
    }
    eprintln!("bicycle: generated vs dual-number linearization, worst relative {worst:.1e}");
    assert!(worst < 1e-11, "{worst:e}");
}

#[test]
fn generated_linearization_gives_the_papers_eigenvalues() {
    let sys = Compiled(Model::new(Params::default()).unwrap());
    let coords = sys.coordinates();
    let at = |n: &str| coords.iter().position(|c| *c == n).unwrap();
    let table: [(f64, &[(f64, f64)]); 4] = [
        (
            0.0,
            &[
                (-5.53094371765393, 0.0),
                (-3.13164324790656, 0.0),
                (3.13164324790656, 0.0),
                (5.53094371765393, 0.0),
            ],
        ),
        (
            4.0,
            &[
                (-12.15861426576447, 0.0),
                (-1.42944427361326, 0.0),
                (0.41325331521125, 3.07910818603206),
                (0.41325331521125, -3.07910818603206),
            ],
        ),
        (
            5.0,
            &[
                (-14.07838969279822, 0.0),
                (-0.77534188219585, 4.46486771378823),
                (-0.77534188219585, -4.46486771378823),
                (-0.32286642900409, 0.0),
            ],
        ),
        (
            10.0,
            &[
                (-24.62459635017404, 0.0),
                (-3.72016840437287, 10.90681139476287),
                (-3.72016840437287, -10.90681139476287),
                (0.16105338653172, 0.0),
            ],
        ),
    ];
    let mut worst = 0.0f64;
    for (v, want) in table {
        let (mut q, mut u) = ([0.0; DOF], [0.0; DOF]);
        u[at("rear_wheel")] = v / 0.3;
        sys.make_consistent(&mut q, &mut u).unwrap();
        let l = linearize(&sys, &q, &u, &[0.0; INPUTS]).unwrap();
        let ev = eigenvalues(&l.a).unwrap();
        for &(re, im) in want {
            let d = ev
                .iter()
                .map(|e| (e.0 - re).hypot(e.1 - im))
                .fold(f64::INFINITY, f64::min);
            worst = worst.max(d);
            assert!(d < 1e-9, "v = {v}: {re} {im}i not in {ev:?}");
        }
    }
    eprintln!("bicycle eigenvalues from the generated code: worst distance to Table 2 {worst:.1e}");
}
