//! The generated momentum `p = M(q) u` of every bundled model against the derivative of the
//! generated energy with respect to the speeds, `∂(T + V)/∂u` (central differences, exact up
//! to rounding for the kinetic energy, which is quadratic in `u`), at random states — and
//! against `M u` from the generated mass matrix.

use rand::{rngs::StdRng, Rng, SeedableRng};
use unicycle_dynamics::Dynamics;

fn check<const N: usize, const I: usize, D: Dynamics<N, I>>() -> (f64, f64) {
    let m = D::from_params(D::DEFAULTS).unwrap();
    let mut rng = StdRng::seed_from_u64(11);
    let (mut by_energy, mut by_mass) = (0.0f64, 0.0f64);
    for _ in 0..200 {
        let q: [f64; N] = std::array::from_fn(|_| rng.random_range(-1.0..1.0));
        let u: [f64; N] = std::array::from_fn(|_| rng.random_range(-3.0..3.0));
        let p = m.momentum(&q, &u);
        let mass = m.mass_matrix(&q);
        let scale = p.iter().fold(1.0f64, |a, v| a.max(v.abs()));
        for i in 0..N {
            let h = 1e-3;
            let (mut up, mut dn) = (u, u);
            up[i] += h;
            dn[i] -= h;
            let de = (m.energy(&q, &up) - m.energy(&q, &dn)) / (2.0 * h);
            by_energy = by_energy.max((p[i] - de).abs() / scale);
            let mu: f64 = (0..N).map(|j| mass[i][j] * u[j]).sum();
            by_mass = by_mass.max((p[i] - mu).abs() / scale);
        }
    }
    (by_energy, by_mass)
}

#[test]
fn momentum_is_the_speed_gradient_of_the_energy() {
    for name in unicycle_dynamics::MODELS {
        let (e, m) = unicycle_dynamics::dispatch!(name, check()).unwrap();
        eprintln!("{name}: momentum against dE/du {e:.1e}, against M u {m:.1e}");
        assert!(e < 1e-9, "{name}: {e:e}");
        assert!(m < 1e-13, "{name}: {m:e}");
    }
}
