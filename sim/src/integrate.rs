//! Fixed-step RK4 and adaptive Dormand–Prince 5(4) over the state `(q, u, x, y)`.
//!
//! Hand-written rather than taken from an ODE crate because every stage can fail (the dynamics
//! return `Err` for a singular `M` or non-finite input) and that error must stop the run with
//! its time, not turn into NaN inside a solver that cannot report it.

use crate::Error;

/// The integrated state: coordinates, speeds and the contact point.
#[derive(Clone, Debug, PartialEq)]
pub struct State {
    pub q: Vec<f64>,
    pub u: Vec<f64>,
    /// Contact point `x, y`, from the rolling constraints.
    pub xy: [f64; 2],
}

impl State {
    /// The state of `n` coordinates at rest at zero.
    pub fn zero(n: usize) -> State {
        State {
            q: vec![0.0; n],
            u: vec![0.0; n],
            xy: [0.0; 2],
        }
    }

    /// The state at `q`, `u` with the contact point at the origin.
    pub fn new(q: &[f64], u: &[f64]) -> State {
        State {
            q: q.to_vec(),
            u: u.to_vec(),
            xy: [0.0; 2],
        }
    }

    /// `self + h · d`.
    pub fn add(&self, h: f64, d: &State) -> State {
        let mut out = self.clone();
        out.add_scaled(h, d);
        out
    }

    /// `self += h · d`.
    fn add_scaled(&mut self, h: f64, d: &State) {
        for (x, dx) in self.q.iter_mut().zip(&d.q) {
            *x += h * dx;
        }
        for (x, dx) in self.u.iter_mut().zip(&d.u) {
            *x += h * dx;
        }
        for (x, dx) in self.xy.iter_mut().zip(&d.xy) {
            *x += h * dx;
        }
    }

    /// `self = x + h Σ w_k d_k`, in place (no allocation).
    fn set_weighted(&mut self, x: &State, h: f64, w: &[f64], d: &[State]) {
        self.q.copy_from_slice(&x.q);
        self.u.copy_from_slice(&x.u);
        self.xy = x.xy;
        for (c, d) in w.iter().zip(d) {
            if *c != 0.0 {
                self.add_scaled(h * c, d);
            }
        }
    }

    fn values(&self) -> impl Iterator<Item = f64> + '_ {
        self.q.iter().chain(&self.u).chain(&self.xy).copied()
    }
}

/// Time derivative of the state at `(t, x)`, written to `dx` (of the same sizes); errors stop
/// the integration.
pub trait Rhs {
    fn eval(&mut self, t: f64, x: &State, dx: &mut State) -> Result<(), Error>;
}

impl<F: FnMut(f64, &State, &mut State) -> Result<(), Error>> Rhs for F {
    fn eval(&mut self, t: f64, x: &State, dx: &mut State) -> Result<(), Error> {
        self(t, x, dx)
    }
}

/// The work states of an integrator, allocated once for a run: a step allocates nothing.
#[derive(Clone, Debug)]
pub struct Stages {
    k: Vec<State>,
    xs: State,
    x4: State,
}

impl Stages {
    /// For states of `n` coordinates.
    pub fn new(n: usize) -> Stages {
        Stages {
            k: vec![State::zero(n); 7],
            xs: State::zero(n),
            x4: State::zero(n),
        }
    }
}

/// How to advance between output times.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Method {
    /// Classical fourth-order Runge–Kutta with the output step.
    Rk4,
    /// Dormand–Prince 5(4) with error control (relative and absolute tolerance).
    DormandPrince { rtol: f64, atol: f64 },
}

/// One RK4 step of size `h`, `x` advanced in place.
pub fn rk4_step(
    f: &mut impl Rhs,
    w: &mut Stages,
    t: f64,
    x: &mut State,
    h: f64,
) -> Result<(), Error> {
    let Stages { k, xs, .. } = w;
    f.eval(t, x, &mut k[0])?;
    xs.set_weighted(x, h / 2.0, &[1.0], &k[..1]);
    f.eval(t + h / 2.0, xs, &mut k[1])?;
    xs.set_weighted(x, h / 2.0, &[0.0, 1.0], &k[..2]);
    f.eval(t + h / 2.0, xs, &mut k[2])?;
    xs.set_weighted(x, h, &[0.0, 0.0, 1.0], &k[..3]);
    f.eval(t + h, xs, &mut k[3])?;
    for (c, d) in [1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0]
        .iter()
        .zip(&k[..4])
    {
        x.add_scaled(h * c, d);
    }
    Ok(())
}

// Dormand–Prince 5(4) coefficients (Hairer, Nørsett, Wanner, Solving ODE I, table 5.2).
const C: [f64; 7] = [0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0, 1.0];
const A: [[f64; 6]; 7] = [
    [0.0; 6],
    [1.0 / 5.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
    [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
    [
        19372.0 / 6561.0,
        -25360.0 / 2187.0,
        64448.0 / 6561.0,
        -212.0 / 729.0,
        0.0,
        0.0,
    ],
    [
        9017.0 / 3168.0,
        -355.0 / 33.0,
        46732.0 / 5247.0,
        49.0 / 176.0,
        -5103.0 / 18656.0,
        0.0,
    ],
    [
        35.0 / 384.0,
        0.0,
        500.0 / 1113.0,
        125.0 / 192.0,
        -2187.0 / 6784.0,
        11.0 / 84.0,
    ],
];
/// Fifth-order weights are the last row of `A` (first same as last); the embedded fourth order:
const E4: [f64; 7] = [
    5179.0 / 57600.0,
    0.0,
    7571.0 / 16695.0,
    393.0 / 640.0,
    -92097.0 / 339200.0,
    187.0 / 2100.0,
    1.0 / 40.0,
];

/// Adaptive step statistics.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Stats {
    pub accepted: usize,
    pub rejected: usize,
    pub evaluations: usize,
}

/// Advances `x` from `t0` to `t1` with Dormand–Prince; `h` carries the step size between calls.
#[allow(clippy::too_many_arguments)] // each is one quantity of the step; a struct would only rename them
pub fn dopri_to(
    f: &mut impl Rhs,
    w: &mut Stages,
    t0: f64,
    t1: f64,
    x: &mut State,
    h: &mut f64,
    rtol: f64,
    atol: f64,
    stats: &mut Stats,
) -> Result<(), Error> {
    let mut t = t0;
    let h_min = 1e-12 * (1.0 + t1.abs());
    let Stages { k, xs, x4 } = w;
    while t1 - t > 1e-14 * t1.abs().max(1.0) {
        // The last step lands exactly on t1 (no sliver steps that cannot advance t).
        let last = *h >= t1 - t;
        let step = if last { t1 - t } else { *h };
        f.eval(t, x, &mut k[0])?;
        for s in 1..7 {
            xs.set_weighted(x, step, &A[s][..s], &k[..s]);
            f.eval(t + C[s] * step, xs, &mut k[s])?;
        }
        stats.evaluations += 7;
        // xs: the fifth-order solution, x4: the embedded fourth order.
        xs.set_weighted(x, step, &A[6], &k[..6]);
        x4.set_weighted(x, step, &E4, k);
        // Scaled RMS error norm.
        let mut sum = 0.0;
        let mut count = 0.0;
        for ((a, b), y0) in xs.values().zip(x4.values()).zip(x.values()) {
            let sc = atol + rtol * a.abs().max(y0.abs());
            sum += ((a - b) / sc).powi(2);
            count += 1.0;
        }
        let err = (sum / count).sqrt();
        if !err.is_finite() {
            return Err(Error::Dynamics {
                t,
                message: "the state became non-finite".into(),
            });
        }
        let factor = if err == 0.0 {
            5.0
        } else {
            (0.9 * err.powf(-0.2)).clamp(0.2, 5.0)
        };
        if err <= 1.0 {
            t = if last { t1 } else { t + step };
            x.clone_from(xs);
            stats.accepted += 1;
            // A shortened last step says nothing about the step size that works.
            if !last {
                *h = step * factor;
            }
        } else {
            stats.rejected += 1;
            *h = step * factor.min(1.0);
            if *h < h_min {
                return Err(Error::StepTooSmall { t, h: *h });
            }
        }
    }
    Ok(())
}
