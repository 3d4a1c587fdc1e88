//! A free joint's configuration space, as Pinocchio's free flyer: `[x, y, z, qx, qy, qz, qw]`
//! (a position and a unit quaternion) moved by a velocity `[v, ω]` in the body's own axes.
//! [`integrate`] is the exponential map of SE(3) (`q · exp(ν dt)`), [`difference`] its
//! inverse (`log(q0⁻¹ q1)`), so that a state stepped by them stays on the manifold: the
//! quaternion's norm is kept by the product of unit quaternions, never renormalized. The
//! generated modules' `integrate` and `difference` apply these to each free joint and
//! `q + u dt`, `q1 − q0` to the other coordinates.

use crate::trig::{sin_cos, sqrt};

type V3 = [f64; 3];

fn cross(a: &V3, b: &V3) -> V3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn dot(a: &V3, b: &V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// `a + k b + l c`.
fn combine(a: &V3, k: f64, b: &V3, l: f64, c: &V3) -> V3 {
    core::array::from_fn(|i| a[i] + k * b[i] + l * c[i])
}

/// The Hamilton product `a ⊗ b` of quaternions `[x, y, z, w]`.
pub fn product(a: &[f64; 4], b: &[f64; 4]) -> [f64; 4] {
    let (va, vb) = ([a[0], a[1], a[2]], [b[0], b[1], b[2]]);
    let c = cross(&va, &vb);
    [
        a[3] * vb[0] + b[3] * va[0] + c[0],
        a[3] * vb[1] + b[3] * va[1] + c[1],
        a[3] * vb[2] + b[3] * va[2] + c[2],
        a[3] * b[3] - dot(&va, &vb),
    ]
}

/// `p` turned by the unit quaternion `q`: `p + 2 w (v × p) + 2 v × (v × p)`.
pub fn rotate(q: &[f64; 4], p: &V3) -> V3 {
    let v = [q[0], q[1], q[2]];
    let vp = cross(&v, p);
    let vvp = cross(&v, &vp);
    combine(p, 2.0 * q[3], &vp, 2.0, &vvp)
}

/// `(1 − cos θ) / θ²` and `(θ − sin θ) / θ³` at `θ² = t`, `θ` given: the coefficients of
/// SE(3)'s left Jacobian `V = I + a [ω]× + b [ω]×²` (series near zero, where the closed forms
/// cancel).
fn jacobian_coefficients(theta: f64, t: f64) -> (f64, f64) {
    if theta < 0.05 {
        (
            0.5 - t / 24.0 + t * t / 720.0,
            1.0 / 6.0 - t / 120.0 + t * t / 5040.0,
        )
    } else {
        let (s, _) = sin_cos(theta);
        let (sh, _) = sin_cos(0.5 * theta);
        (2.0 * sh * sh / t, (theta - s) / (t * theta))
    }
}

/// The unit quaternion of the rotation vector `w`: `(sin(θ/2) w/θ, cos(θ/2))`, `θ = |w|`.
pub fn exp(w: &[f64; 3]) -> [f64; 4] {
    let t = dot(w, w);
    let theta = sqrt(t);
    let (sh, ch) = sin_cos(0.5 * theta);
    let k = if theta < 1e-4 {
        0.5 - t / 48.0
    } else {
        sh / theta
    };
    [k * w[0], k * w[1], k * w[2], ch]
}

/// `J_r(θ)⁻¹ ω`: the rate of the rotation vector `θ` of `R = R₀ exp([θ]×)` at body angular
/// velocity `ω` (`I + ½ [θ]× + (1/θ² − (1 + cos θ)/(2 θ sin θ)) [θ]×²`, a series near zero).
pub fn rotation_vector_rate(theta: &[f64; 3], w: &[f64; 3]) -> [f64; 3] {
    let t = dot(theta, theta);
    let a = sqrt(t);
    let c = if a < 0.05 {
        1.0 / 12.0 + t / 720.0 + t * t / 30240.0
    } else {
        let (s, co) = sin_cos(a);
        1.0 / t - (1.0 + co) / (2.0 * a * s)
    };
    let tw = cross(theta, w);
    let ttw = cross(theta, &tw);
    combine(w, 0.5, &tw, c, &ttw)
}

/// `q · exp(ν dt)` for a free joint: `q = [x, y, z, qx, qy, qz, qw]`, `ν = [v, ω]` in the
/// body's axes (Pinocchio's `integrate` of a free flyer).
pub fn integrate(q: &[f64; 7], nu: &[f64; 6], dt: f64) -> [f64; 7] {
    let v = [nu[0] * dt, nu[1] * dt, nu[2] * dt];
    let w = [nu[3] * dt, nu[4] * dt, nu[5] * dt];
    let t = dot(&w, &w);
    let theta = sqrt(t);
    let (a, b) = jacobian_coefficients(theta, t);
    let wv = cross(&w, &v);
    let wwv = cross(&w, &wv);
    let shift = combine(&v, a, &wv, b, &wwv);
    let q0 = [q[3], q[4], q[5], q[6]];
    let moved = rotate(&q0, &shift);
    let turn = product(&q0, &exp(&w));
    [
        q[0] + moved[0],
        q[1] + moved[1],
        q[2] + moved[2],
        turn[0],
        turn[1],
        turn[2],
        turn[3],
    ]
}

/// `atan2(s, c)` for `s ≥ 0`, `c ≥ 0` (an angle in `[0, π/2]`) by Newton on `sin_cos`: each
/// step `x + sin(φ − x)` cubes the error (no `atan2` in `core`).
fn half_angle(s: f64, c: f64) -> f64 {
    let mut x = 2.0 * s / (1.0 + c + sqrt(s * s + c * c));
    for _ in 0..4 {
        let (sx, cx) = sin_cos(x);
        x += s * cx - c * sx;
    }
    x
}

/// `log(q0⁻¹ q1)`: the velocity `[v, ω]` (body axes of `q0`) that [`integrate`] turns `q0`
/// into `q1` with in unit time (Pinocchio's `difference` of a free flyer).
pub fn difference(q0: &[f64; 7], q1: &[f64; 7]) -> [f64; 6] {
    let a = [q0[3], q0[4], q0[5], q0[6]];
    let conj = [-a[0], -a[1], -a[2], a[3]];
    let mut d = product(&conj, &[q1[3], q1[4], q1[5], q1[6]]);
    if d[3] < 0.0 {
        d = [-d[0], -d[1], -d[2], -d[3]];
    }
    let dv = [d[0], d[1], d[2]];
    let s = sqrt(dot(&dv, &dv));
    let half = half_angle(s, d[3]);
    // ω = 2 φ/2 · v/|v| (2 (1 + s²/6) near zero, where φ/2 ≈ asin s).
    let k = if s < 1e-6 {
        2.0 * (1.0 + s * s / 6.0)
    } else {
        2.0 * half / s
    };
    let w = [k * dv[0], k * dv[1], k * dv[2]];
    let dp = [q1[0] - q0[0], q1[1] - q0[1], q1[2] - q0[2]];
    let p = rotate(&conj, &dp);
    // V⁻¹ = I − ½ [ω]× + c [ω]×², c = (1 − (θ/2) cot(θ/2)) / θ².
    let t = dot(&w, &w);
    let theta = 2.0 * half;
    let c = if theta < 0.05 {
        1.0 / 12.0 + t / 720.0 + t * t / 30240.0
    } else {
        let (sh, ch) = sin_cos(half);
        (1.0 - half * ch / sh) / t
    };
    let wp = cross(&w, &p);
    let wwp = cross(&w, &wp);
    let v = combine(&p, -0.5, &wp, c, &wwp);
    [v[0], v[1], v[2], w[0], w[1], w[2]]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit(q: [f64; 4]) -> [f64; 4] {
        let n = dot(&[q[0], q[1], q[2]], &[q[0], q[1], q[2]]) + q[3] * q[3];
        let n = sqrt(n);
        [q[0] / n, q[1] / n, q[2] / n, q[3] / n]
    }

    #[test]
    fn difference_inverts_integrate_at_every_angle() {
        let r = unit([0.3, -0.5, 0.2, 0.7]);
        let q0 = [0.1, -0.2, 0.3, r[0], r[1], r[2], r[3]];
        for scale in [1e-9, 1e-5, 0.01, 0.3, 1.0, 2.5, 3.1] {
            // ω of norm `scale`.
            let k = scale / sqrt(0.94);
            let nu = [0.4, -1.1, 0.7, 0.9 * k, -0.3 * k, 0.2 * k];
            let q1 = integrate(&q0, &nu, 1.0);
            let n = sqrt(q1[3..].iter().map(|x| x * x).sum::<f64>());
            assert!((n - 1.0).abs() < 1e-15, "norm {n}");
            let back = difference(&q0, &q1);
            for i in 0..6 {
                assert!((back[i] - nu[i]).abs() < 1e-12, "{scale}: {back:?} {nu:?}");
            }
        }
    }

    #[test]
    fn a_turn_about_z_by_a_quarter() {
        let q0 = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0];
        let half_pi = core::f64::consts::FRAC_PI_2;
        // Spinning about z while moving along x: a quarter circle of radius 2/π.
        let q1 = integrate(&q0, &[1.0, 0.0, 0.0, 0.0, 0.0, half_pi], 1.0);
        let r = 1.0 / half_pi;
        let want = [
            r,
            r,
            0.0,
            0.0,
            0.0,
            (half_pi / 2.0).sin(),
            (half_pi / 2.0).cos(),
        ];
        for i in 0..7 {
            assert!((q1[i] - want[i]).abs() < 1e-15, "{q1:?}");
        }
    }
}
