//! Physics the equations must obey, checked by simulation and linearization: energy
//! conservation, the critical spin of the upright rolling wheel (closed form), steady circular
//! rolling, and the stop conditions.

use unicycle_dynamics::{unicycle, wheel};
use unicycle_sim::linearize::{eigenvalues, linearize};
use unicycle_sim::{
    simulate, Compiled, Controller, Error, Method, Options, State, System, ZeroTorque,
};

/// The samples of a run: time, state and energy.
type Samples = Vec<(f64, State, f64)>;

fn run<S: System>(
    sys: &S,
    ctrl: &mut impl Controller,
    x0: State,
    opts: Options,
) -> Result<(Samples, unicycle_sim::Summary), Error> {
    let mut out = Vec::new();
    let s = simulate(sys, ctrl, x0, &opts, |s| {
        out.push((s.t, s.state.clone(), s.energy));
        Ok(())
    })?;
    Ok((out, s))
}

fn rk4(t_end: f64, dt: f64) -> Options {
    Options {
        t_end,
        dt,
        method: Method::Rk4,
        mu: None,
    }
}

#[test]
fn torque_free_motion_conserves_energy() {
    // The unicycle while its rod falls (half a second, before the wheel would lift off).
    let sys = Compiled(unicycle::Model::new(unicycle::Params::default()).unwrap());
    let x0 = State {
        q: vec![0.0, 0.05, 0.0, 0.1, 0.0],
        u: vec![3.0, 0.0, 0.4, 0.0, 8.0],
        xy: [0.0, 0.0],
    };
    let e0 = sys.energy(&x0.q, &x0.u);
    let (_, s) = run(&sys, &mut ZeroTorque, x0.clone(), rk4(0.5, 1e-3)).unwrap();
    let rel = s.max_energy_drift / e0.abs();
    eprintln!("unicycle, RK4 dt = 1 ms, 0.5 s: energy drift {rel:e} (relative)");
    assert!(rel < 1e-9, "{rel:e}");
    let opts = Options {
        method: Method::DormandPrince {
            rtol: 1e-10,
            atol: 1e-12,
        },
        ..rk4(0.5, 1e-2)
    };
    let (_, s) = run(&sys, &mut ZeroTorque, x0, opts).unwrap();
    let rel = s.max_energy_drift / e0.abs();
    eprintln!(
        "unicycle, Dormand-Prince rtol 1e-10, 0.5 s: energy drift {rel:e}, {} steps, {} rejected",
        s.stats.accepted, s.stats.rejected
    );
    assert!(rel < 1e-8, "{rel:e}");
    // A spinning, wobbling gyrostat wheel for 20 s (stable above its critical spin).
    let (wheel, _) = gyro_wheel();
    let x0 = State {
        q: vec![0.0, 0.1, 0.0],
        u: vec![15.0, 0.3, 0.5],
        xy: [0.0, 0.0],
    };
    let e0 = wheel.energy(&x0.q, &x0.u);
    let (_, s) = run(&wheel, &mut ZeroTorque, x0, rk4(20.0, 1e-3)).unwrap();
    let rel = s.max_energy_drift / e0.abs();
    eprintln!("wheel, RK4 dt = 1 ms, 20 s: energy drift {rel:e} (relative)");
    assert!(rel < 1e-9, "{rel:e}");
}

/// Wheel with unequal diametral inertias (a gyrostat: Iw1 ≠ Iw3).
fn gyro_wheel() -> (Compiled<wheel::Model, 3, 1>, wheel::Params) {
    let p = wheel::Params {
        iw1: 0.03,
        iw3: 0.045,
        ..wheel::Params::default()
    };
    (Compiled(wheel::Model::new(p).unwrap()), p)
}

/// Upright rolling at spin Ω: linearizing the derived equations by hand, the yaw row gives
/// `I_w3 φ̈ = −I_w2 Ω θ̇` and the tilt row `(mR² + I_w1) θ̈ − (mR² + I_w2) Ω φ̇ − m g R θ = 0`,
/// so `λ² = (m g R − Ω² I_w2 (mR² + I_w2) / I_w3) / (mR² + I_w1)`: stable above
/// `Ω_c² = m g R I_w3 / (I_w2 (mR² + I_w2))` (Routh's result for the rolling disk, Greenwood;
/// `Ω_c² = g / 3R` for a thin disk).
#[test]
fn upright_wheel_is_stable_above_the_critical_spin() {
    let (sys, p) = gyro_wheel();
    let mr2 = p.m * p.r * p.r;
    let crit = (p.m * p.g * p.r * p.iw3 / (p.iw2 * (mr2 + p.iw2))).sqrt();
    for factor in [0.5, 0.9, 1.1, 2.0] {
        let omega = factor * crit;
        let lin = linearize(&sys, &[0.0; 3], &[omega, 0.0, 0.0], &[0.0]).unwrap();
        let ev = eigenvalues(&lin.a).unwrap();
        let lambda2 =
            (p.m * p.g * p.r - omega * omega * p.iw2 * (mr2 + p.iw2) / p.iw3) / (mr2 + p.iw1);
        let expect = lambda2.abs().sqrt();
        let largest = ev.iter().map(|(re, im)| re.hypot(*im)).fold(0.0, f64::max);
        assert!(
            (largest - expect).abs() < 1e-9 * expect,
            "Ω = {factor} Ω_c: {ev:?} vs {expect}"
        );
        // The tilt-yaw pair; the others are the defective zeros of the cyclic ψ, φ (|λ| ~ √ε).
        let pair: Vec<_> = ev.iter().filter(|e| e.0.hypot(e.1) > 1e-4).collect();
        assert_eq!(pair.len(), 2, "{ev:?}");
        let zeros = ev.iter().filter(|e| e.0.hypot(e.1) < 1e-6).count();
        assert_eq!(zeros, 4, "{ev:?}");
        let max_re = pair.iter().map(|e| e.0).fold(f64::NEG_INFINITY, f64::max);
        if factor < 1.0 {
            assert!(
                (max_re - expect).abs() < 1e-9 * expect,
                "unstable below: {ev:?}"
            );
        } else {
            assert!(
                max_re.abs() < 1e-9 * expect,
                "no growing mode above: {ev:?}"
            );
        }
    }
}

/// The steady turn of the gyrostat wheel at tilt 0.2 rad and yaw rate 4 rad/s: the spin from
/// the tilt row `(I_w3 − I_w2 − mR²) sin θ cos θ w² − (mR² + I_w2) cos θ Ω w − m g R sin θ = 0`.
fn steady_turn() -> (Compiled<wheel::Model, 3, 1>, wheel::Params, State) {
    let (sys, p) = gyro_wheel();
    let mr2 = p.m * p.r * p.r;
    let (th, w) = (0.2_f64, 4.0_f64);
    let omega = ((p.iw3 - p.iw2 - mr2) * th.sin() * th.cos() * w * w - p.m * p.g * p.r * th.sin())
        / ((mr2 + p.iw2) * th.cos() * w);
    let x0 = State {
        q: vec![0.0, th, 0.0],
        u: vec![omega, 0.0, w],
        xy: [0.0, 0.0],
    };
    (sys, p, x0)
}

/// Steady circular rolling of the tilted wheel: θ = θ₀, φ̇ = w, ψ̇ = Ω, θ̇ = 0 with
/// `(I_w3 − I_w2 − mR²) sin θ cos θ w² − (mR² + I_w2) cos θ Ω w − m g R sin θ = 0`
/// (the tilt row of the derived equations; the other rows vanish for θ̇ = 0). The contact point
/// then runs on a circle of radius `R Ω / w`.
#[test]
fn steady_circular_rolling_stays_steady() {
    let (sys, p, x0) = steady_turn();
    let (th, omega, w) = (x0.q[1], x0.u[0], x0.u[2]);
    let (out, _) = run(&sys, &mut ZeroTorque, x0, rk4(3.0, 1e-3)).unwrap();
    let rho = p.r * omega / w;
    let mut worst: f64 = 0.0;
    for (_, s, _) in &out {
        worst = worst
            .max((s.q[1] - th).abs())
            .max((s.u[0] - omega).abs() / omega.abs())
            .max((s.u[2] - w).abs() / w)
            .max(((s.xy[0]).hypot(s.xy[1] - rho) - rho.abs()).abs() / rho.abs());
    }
    eprintln!(
        "steady circle (Ω = {omega:.4} rad/s, radius {:.4} m): worst deviation {worst:e}",
        rho.abs()
    );
    assert!(worst < 1e-8, "{worst:e}");
}

#[test]
fn a_wheel_without_spin_falls_and_says_so() {
    let (sys, _) = gyro_wheel();
    // Falling from 0.1 rad: the normal force drops to zero before the wheel lies flat (the
    // rim would lift off), and the run stops there with the reason.
    let x0 = State {
        q: vec![0.0, 0.1, 0.0],
        u: vec![0.0; 3],
        xy: [0.0; 2],
    };
    let err = run(&sys, &mut ZeroTorque, x0.clone(), rk4(10.0, 1e-3)).unwrap_err();
    assert!(
        matches!(err, Error::LostContact { t, .. } if t > 0.3),
        "{err}"
    );
    assert!(err.to_string().contains("leaves the ground"), "{err}");
    let flat = State {
        q: vec![0.0, 1.6, 0.0],
        ..x0
    };
    let err = run(&sys, &mut ZeroTorque, flat, rk4(1.0, 1e-3)).unwrap_err();
    assert!(matches!(err, Error::Fell { t, .. } if t == 0.0), "{err}");
    assert!(err.to_string().contains("fell flat"), "{err}");
}

struct Nan;
impl Controller for Nan {
    fn torque(&mut self, t: f64, _q: &[f64], _u: &[f64], tau: &mut [f64]) {
        tau.fill(if t > 0.5 { f64::NAN } else { 0.0 });
    }
}

#[test]
fn non_finite_torque_stops_the_run() {
    let (sys, _) = gyro_wheel();
    let x0 = State {
        q: vec![0.0; 3],
        u: vec![20.0, 0.0, 0.0],
        xy: [0.0; 2],
    };
    let err = run(&sys, &mut Nan, x0, rk4(1.0, 1e-3)).unwrap_err();
    match err {
        Error::Dynamics { t, .. } => assert!((0.5..0.502).contains(&t), "{t}"),
        e => panic!("{e}"),
    }
}

#[test]
fn leaving_the_friction_cone_is_reported() {
    let (sys, _, x0) = steady_turn();
    // The steady turn needs |F_t| / N = tan(lean of the resultant); a slick floor cannot give it.
    let opts = Options {
        mu: Some(0.01),
        ..rk4(1.0, 1e-3)
    };
    let err = run(&sys, &mut ZeroTorque, x0.clone(), opts).unwrap_err();
    assert!(
        matches!(err, Error::Slipping { t, .. } if t == 0.0),
        "{err}"
    );
    assert!(run(
        &sys,
        &mut ZeroTorque,
        x0,
        Options {
            mu: Some(1.0),
            ..opts
        }
    )
    .is_ok());
}
