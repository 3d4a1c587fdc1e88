//! Simulation throughput on one core: right-hand-side evaluations (forward dynamics plus the
//! contact velocity) and RK4 steps of the unicycle. Goal: ≥ 10⁷ evaluations per second.

use divan::{black_box, Bencher};
use unicycle_dynamics::unicycle::{Model, Params};
use unicycle_sim::integrate::{rk4_step, Stages};
use unicycle_sim::{Compiled, Error, State, System};

fn main() {
    divan::main();
}

fn x0() -> State {
    State {
        q: vec![0.1, 0.05, 0.2, 0.1, 0.3],
        u: vec![3.0, 0.1, 0.4, -0.2, 8.0],
        xy: [0.0, 0.0],
    }
}

/// The generated code called directly (typed arrays): what the interface adds is the
/// difference to `rhs_evaluation`.
#[divan::bench(sample_count = 200, sample_size = 2000)]
fn generated_call(b: Bencher) {
    let m = Model::new(Params::default()).unwrap();
    let (q, u) = ([0.1, 0.05, 0.2, 0.1, 0.3], [3.0, 0.1, 0.4, -0.2, 8.0]);
    b.counter(divan::counter::ItemsCount::new(1usize))
        .bench(|| {
            let (q, u) = black_box((&q, &u));
            let a = m.forward_dynamics(q, u, &[0.1, 0.2]).unwrap();
            (a, m.contact_velocity(q, u))
        });
}

/// Through the simulation's interface, as the integrator calls it.
#[divan::bench(sample_count = 200, sample_size = 2000)]
fn rhs_evaluation(b: Bencher) {
    let m = Compiled(Model::new(Params::default()).unwrap());
    let x = x0();
    let mut a = [0.0; 5];
    b.counter(divan::counter::ItemsCount::new(1usize))
        .bench_local(|| {
            let x = black_box(&x);
            m.forward_dynamics_into(&x.q, &x.u, &[0.1, 0.2], &mut a)
                .unwrap();
            (a[0], m.contact_velocity(&x.q, &x.u))
        });
}

#[divan::bench(sample_count = 200, sample_size = 2000)]
fn rk4_steps(b: Bencher) {
    let m = Compiled(Model::new(Params::default()).unwrap());
    let mut f = |_t: f64, x: &State, dx: &mut State| -> Result<(), Error> {
        m.forward_dynamics_into(&x.q, &x.u, &[0.1, 0.2], &mut dx.u)
            .map_err(|e| Error::Dynamics {
                t: 0.0,
                message: e.to_string(),
            })?;
        dx.q.copy_from_slice(&x.u);
        dx.xy = m.contact_velocity(&x.q, &x.u);
        Ok(())
    };
    let mut stages = Stages::new(5);
    let (init, mut x) = (x0(), x0());
    b.counter(divan::counter::ItemsCount::new(1usize))
        .bench_local(|| {
            x.clone_from(black_box(&init));
            rk4_step(&mut f, &mut stages, 0.0, &mut x, 1e-3).unwrap()
        });
}
