//! Integrating on the configuration manifold of free joints, where `q` (a position and a unit
//! quaternion per free joint) is not moved by `q̇ = u`. Each step runs in a chart centred on
//! the step's start: a free joint's position in ground axes and a rotation vector `θ` with
//! `R = R₀ exp([θ]×)` (zero at the start), the other coordinates as they are. In the chart the
//! state is a vector of the speeds' size moved by `ṗ = R v`, `θ̇ = J_r(θ)⁻¹ ω` (exact, so the
//! integrator keeps its order), and the step ends back on the manifold by `R₀ exp([θ]×)`: a
//! product of unit quaternions, never renormalized.

use unicycle_dynamics::lie;

/// `q ⊕ u dt` (see [`crate::System::integrate`]): SE(3)'s exponential map per free joint.
pub fn integrate(quaternions: &[usize], q: &[f64], u: &[f64], dt: f64) -> Vec<f64> {
    let f = quaternions.len();
    let mut out = q.to_vec();
    for (k, &at) in quaternions.iter().enumerate() {
        let (a, b) = (at - 3, 6 * k);
        let (Some(x), Some(nu)) = (q.get(a..a + 7), u.get(b..b + 6)) else {
            continue;
        };
        let y = lie::integrate(&array(x), &array(nu), dt);
        out[a..a + 7].copy_from_slice(&y);
    }
    for (i, v) in u.iter().enumerate().skip(6 * f) {
        if let Some(x) = out.get_mut(i + f) {
            *x += v * dt;
        }
    }
    out
}

/// `q1 ⊖ q0` (see [`crate::System::difference`]).
pub fn difference(quaternions: &[usize], q0: &[f64], q1: &[f64]) -> Vec<f64> {
    let f = quaternions.len();
    let n = q0.len().saturating_sub(f);
    let mut out = vec![0.0; n];
    for (k, &at) in quaternions.iter().enumerate() {
        let a = at - 3;
        let (Some(x0), Some(x1)) = (q0.get(a..a + 7), q1.get(a..a + 7)) else {
            continue;
        };
        let d = lie::difference(&array(x0), &array(x1));
        out[6 * k..6 * k + 6].copy_from_slice(&d);
    }
    for (i, o) in out.iter_mut().enumerate().skip(6 * f) {
        let at = |q: &[f64]| q.get(i + f).copied().unwrap_or(f64::NAN);
        *o = at(q1) - at(q0);
    }
    out
}

fn array<const K: usize>(s: &[f64]) -> [f64; K] {
    std::array::from_fn(|i| s.get(i).copied().unwrap_or(f64::NAN))
}

/// The chart of one step (see the module doc): the free joints' quaternions at its start.
#[derive(Clone, Debug, Default)]
pub struct Chart {
    quaternions: Vec<usize>,
    start: Vec<[f64; 4]>,
}

impl Chart {
    pub fn new(quaternions: Vec<usize>) -> Chart {
        Chart {
            start: vec![[0.0, 0.0, 0.0, 1.0]; quaternions.len()],
            quaternions,
        }
    }

    /// Centres the chart on `q` and writes its coordinates there (`θ = 0`) to `local`, of the
    /// speeds' length.
    pub fn centre(&mut self, q: &[f64], local: &mut [f64]) {
        let f = self.quaternions.len();
        for (k, &at) in self.quaternions.iter().enumerate() {
            self.start[k] = array(&q[at..at + 4]);
            local[6 * k..6 * k + 3].copy_from_slice(&q[at - 3..at]);
            local[6 * k + 3..6 * k + 6].fill(0.0);
        }
        let n = local.len();
        local[6 * f..].copy_from_slice(&q[7 * f..n + f]);
    }

    /// The configuration `q` of chart coordinates `local`.
    pub fn configuration(&self, local: &[f64], q: &mut [f64]) {
        let f = self.quaternions.len();
        for (k, &at) in self.quaternions.iter().enumerate() {
            q[at - 3..at].copy_from_slice(&local[6 * k..6 * k + 3]);
            let turn = lie::exp(&array(&local[6 * k + 3..6 * k + 6]));
            q[at..at + 4].copy_from_slice(&lie::product(&self.start[k], &turn));
        }
        let n = local.len();
        q[7 * f..n + f].copy_from_slice(&local[6 * f..]);
    }

    /// The chart coordinates' rates at `local` (configuration `q`) and speeds `u`.
    pub fn rate(&self, local: &[f64], q: &[f64], u: &[f64], out: &mut [f64]) {
        let f = self.quaternions.len();
        for (k, &at) in self.quaternions.iter().enumerate() {
            let rot: [f64; 4] = array(&q[at..at + 4]);
            let v = lie::rotate(&rot, &array(&u[6 * k..6 * k + 3]));
            out[6 * k..6 * k + 3].copy_from_slice(&v);
            let theta = array(&local[6 * k + 3..6 * k + 6]);
            let w = lie::rotation_vector_rate(&theta, &array(&u[6 * k + 3..6 * k + 6]));
            out[6 * k + 3..6 * k + 6].copy_from_slice(&w);
        }
        out[6 * f..].copy_from_slice(&u[6 * f..]);
    }
}
