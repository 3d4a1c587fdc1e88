//! LQR balance of the upright unicycle from 5° of tilt and a 5° rod offset, with the library
//! API: design, simulate, and print the gain and how the angles settle.
//!
//! `cargo run -p unicycle-sim --example lqr_balance`

use unicycle_dynamics::unicycle::{Model, Params};
use unicycle_sim::lqr::Lqr;
use unicycle_sim::{simulate, Compiled, Error, Method, Options, State};

fn main() -> Result<(), Error> {
    let model = Compiled(Model::new(Params::default()).map_err(|e| Error::Input(e.to_string()))?);
    let mut lqr = Lqr::design(&model, &[0.0; 5])?;
    println!("states: {}", lqr.names.join(", "));
    println!("gain K (tau1, tau2 rows):{}", lqr.gain);
    let deg = std::f64::consts::PI / 180.0;
    let x0 = State {
        q: vec![0.0, 5.0 * deg, 0.0, 5.0 * deg, 0.0],
        u: vec![0.0; 5],
        xy: [0.0; 2],
    };
    let opts = Options {
        t_end: 20.0,
        dt: 1e-3,
        method: Method::Rk4,
        mu: Some(1.0),
    };
    simulate(&model, &mut lqr, x0, &opts, |s| {
        if ((s.t * 1000.0).round() as u64).is_multiple_of(2000) {
            println!(
                "t = {:5.1} s  theta = {:+.2e}  beta = {:+.2e}  tau = ({:+.3}, {:+.3}) N m  N = {:.2} N",
                s.t, s.state.q[1], s.state.q[3], s.tau[0], s.tau[1], s.contact.map_or(f64::NAN, |c| c[2])
            );
        }
        Ok(())
    })?;
    Ok(())
}
