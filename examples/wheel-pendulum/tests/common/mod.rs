//! Shared by the example crate's tests: a small deterministic generator, an RK4 step for
//! any generated model (torque-free) and 3-vector algebra for closed-form kinematics.
#![allow(dead_code)]

use unicycle_dynamics::Dynamics;

/// xorshift64*, uniform in [lo, hi) (no dependencies).
pub struct Rng(pub u64);

impl Rng {
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let x = (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64;
        lo + (hi - lo) * x
    }
}

/// One classical RK4 step of the torque-free motion.
pub fn step<D: Dynamics<N, I>, const N: usize, const I: usize>(
    m: &D,
    q: &[f64; N],
    u: &[f64; N],
    h: f64,
) -> ([f64; N], [f64; N]) {
    let f = |q: &[f64; N], u: &[f64; N]| m.forward_dynamics(q, u, &[0.0; I]).expect("regular");
    let add = |a: &[f64; N], b: &[f64; N], s: f64| -> [f64; N] {
        std::array::from_fn(|i| a[i] + s * b[i])
    };
    let (k1q, k1u) = (*u, f(q, u));
    let (q2, u2) = (add(q, &k1q, h / 2.0), add(u, &k1u, h / 2.0));
    let (k2q, k2u) = (u2, f(&q2, &u2));
    let (q3, u3) = (add(q, &k2q, h / 2.0), add(u, &k2u, h / 2.0));
    let (k3q, k3u) = (u3, f(&q3, &u3));
    let (q4, u4) = (add(q, &k3q, h), add(u, &k3u, h));
    let (k4q, k4u) = (u4, f(&q4, &u4));
    let comb = |x: &[f64; N], a: &[f64; N], b: &[f64; N], c: &[f64; N], d: &[f64; N]| -> [f64; N] {
        std::array::from_fn(|i| x[i] + h / 6.0 * (a[i] + 2.0 * b[i] + 2.0 * c[i] + d[i]))
    };
    (
        comb(q, &k1q, &k2q, &k3q, &k4q),
        comb(u, &k1u, &k2u, &k3u, &k4u),
    )
}

/// A 3-vector and a 3×3 matrix (rows), for kinematics written in closed form.
pub type V = [f64; 3];
pub type M = [[f64; 3]; 3];

pub fn mul(a: &M, b: &M) -> M {
    core::array::from_fn(|i| core::array::from_fn(|j| (0..3).map(|k| a[i][k] * b[k][j]).sum()))
}
pub fn apply(a: &M, v: &V) -> V {
    core::array::from_fn(|i| (0..3).map(|k| a[i][k] * v[k]).sum())
}
/// `aᵀ v`.
pub fn apply_t(a: &M, v: &V) -> V {
    core::array::from_fn(|i| (0..3).map(|k| a[k][i] * v[k]).sum())
}
pub fn cross(a: &V, b: &V) -> V {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
pub fn dot(a: &V, b: &V) -> f64 {
    (0..3).map(|i| a[i] * b[i]).sum()
}
/// `a + s b`.
pub fn add(a: &V, b: &V, s: f64) -> V {
    core::array::from_fn(|i| a[i] + s * b[i])
}
