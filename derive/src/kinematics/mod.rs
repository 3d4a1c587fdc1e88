//! Stage 2, kinematics: frames, positions and velocities from the thesis' products of
//! homogeneous transforms, in Symbolica (here) and numerically without the CAS ([`pose`]);
//! the structured form builds the same on its graph (`crate::structured`).
//!
//! Symbolic: Frames, positions and velocities from the thesis' products of homogeneous transforms.

pub mod pose;

use symbolica::atom::{Atom, AtomCore};

use crate::error::Error;
use crate::model::{Angle, Factor, Model};
use crate::symbolic::{identity, mat_mul, Ctx, Mat4, Vec3};

/// Each frame's 4×4 transform from the ground frame, in model order.
pub fn frames(ctx: &Ctx<'_>) -> Result<Vec<Mat4>, Error> {
    let model: &Model = ctx.model;
    let mut out: Vec<Mat4> = Vec::with_capacity(model.frames.len());
    for frame in &model.frames {
        let mut t = identity();
        for f in &frame.factors {
            let m = match f {
                Factor::Frame(i) => out[*i].clone(),
                Factor::Trans(v) => {
                    let mut m = identity();
                    for (r, a) in v.iter().enumerate() {
                        m[r][3] = ctx.atom(a)?;
                    }
                    m
                }
                Factor::Rot(axis, Angle::Coord(q)) => rotation(*axis, ctx.sin(*q), ctx.cos(*q)),
                Factor::Rot(axis, Angle::Param(p)) => rotation(*axis, ctx.sin_p(*p), ctx.cos_p(*p)),
                Factor::Rot(axis, Angle::Quarter(k)) => {
                    let (s, c) = Angle::quarter(*k);
                    rotation(*axis, Atom::num(s), Atom::num(c))
                }
                Factor::Rot(axis, Angle::NegParam(p)) => {
                    rotation(*axis, -ctx.sin_p(*p), ctx.cos_p(*p))
                }
                Factor::Free(_) => {
                    return Err(Error::Derivation(
                        "a free joint derives in structured form only".into(),
                    ))
                }
            };
            t = mat_mul(&t, &m);
        }
        out.push(t);
    }
    Ok(out)
}

/// `RotX`, `RotY`, `RotZ` of, (B-2), (A-3), by the angle whose sine and cosine are given.
fn rotation(axis: usize, s: Atom, c: Atom) -> Mat4 {
    let mut m = identity();
    let (a, b) = match axis {
        0 => (1, 2),
        1 => (2, 0),
        _ => (0, 1),
    };
    m[a][a] = c.clone();
    m[b][b] = c;
    m[a][b] = -s.clone();
    m[b][a] = s;
    m
}

/// The origin of a frame (its translation column).
pub fn origin(m: &Mat4) -> Vec3 {
    [m[0][3].clone(), m[1][3].clone(), m[2][3].clone()]
}

/// The angular velocity of a frame, components in that frame: the axial vector of Rᵀ·Ṙ.
pub fn frame_rate(ctx: &Ctx<'_>, m: &Mat4) -> Vec3 {
    let rd: Vec<Vec<Atom>> = (0..3)
        .map(|i| (0..3).map(|j| ctx.dt(&m[i][j])).collect())
        .collect();
    let w = |i: usize, j: usize| {
        let mut s = Atom::num(0);
        for k in 0..3 {
            s += &m[k][i] * &rd[k][j];
        }
        s.expand()
    };
    [w(2, 1), w(0, 2), w(1, 0)]
}

pub fn dot(a: &Vec3, b: &Vec3) -> Atom {
    (&a[0] * &b[0] + &a[1] * &b[1] + &a[2] * &b[2]).expand()
}

/// A body's angular velocity and its frame's, components in the body's frame.
pub struct Rates {
    pub omega: Vec3,
    pub frame: Vec3,
}

/// Each body's rates as the kinematics give them: the frame's `Rᵀ Ṙ`, and for a gyrostat the
/// rotor's spin rate added about its axis.
pub fn derived_rates(ctx: &Ctx<'_>, frames: &[Mat4]) -> Vec<Rates> {
    ctx.model
        .bodies
        .iter()
        .map(|b| {
            let frame = frame_rate(ctx, &frames[b.frame]);
            let mut omega = frame.clone();
            if let Some(s) = &b.spin {
                omega[s.axis] = (&omega[s.axis] + ctx.rate(s.coord)).expand();
            }
            Rates { omega, frame }
        })
        .collect()
}

/// The rates the derivation uses: the model file's where it writes them (checked equal to the
/// derived ones before any derivation, see `crate::derive`), else the derived ones.
pub fn rates(ctx: &Ctx<'_>, frames: &[Mat4]) -> Result<Vec<Rates>, Error> {
    let derived = derived_rates(ctx, frames);
    ctx.model
        .bodies
        .iter()
        .zip(derived)
        .map(|(b, d)| {
            Ok(Rates {
                omega: match &b.omega {
                    Some(w) => ctx.vec3(&w.value)?,
                    None => d.omega,
                },
                frame: match &b.frame_omega {
                    Some(w) => ctx.vec3(&w.value)?,
                    None => d.frame,
                },
            })
        })
        .collect()
}

/// A body's centre of mass in ground coordinates: its frame's origin plus `R · com`.
pub fn centre(ctx: &Ctx<'_>, frame: &Mat4, body: &crate::model::Body) -> Result<Vec3, Error> {
    let o = origin(frame);
    Ok(match &body.com {
        None => o,
        Some(c) => {
            let c = ctx.vec3(c)?;
            std::array::from_fn(|i| {
                (&o[i] + &frame[i][0] * &c[0] + &frame[i][1] * &c[1] + &frame[i][2] * &c[2])
                    .expand()
            })
        }
    })
}

/// A body's inertia matrix about its centre of mass, frame axes.
pub fn inertia(ctx: &Ctx<'_>, body: &crate::model::Body) -> Result<[[Atom; 3]; 3], Error> {
    let d = ctx.vec3(&body.inertia)?;
    let p = match &body.products {
        Some(p) => ctx.vec3(p)?,
        None => [Atom::num(0), Atom::num(0), Atom::num(0)],
    };
    Ok([
        [d[0].clone(), p[0].clone(), p[1].clone()],
        [p[0].clone(), d[1].clone(), p[2].clone()],
        [p[1].clone(), p[2].clone(), d[2].clone()],
    ])
}

/// `I v` for an inertia matrix.
pub fn apply(i: &[[Atom; 3]; 3], v: &Vec3) -> Vec3 {
    std::array::from_fn(|r| (&i[r][0] * &v[0] + &i[r][1] * &v[1] + &i[r][2] * &v[2]).expand())
}

/// The rotation part of a homogeneous transform: columns are the frame's axes in ground.
pub(crate) fn rotation_of(m: &Mat4) -> [[Atom; 3]; 3] {
    std::array::from_fn(|i| std::array::from_fn(|j| m[i][j].clone()))
}

/// `R v`: frame components to ground components.
pub(crate) fn to_ground(r: &[[Atom; 3]; 3], v: &Vec3) -> Vec3 {
    std::array::from_fn(|i| (&r[i][0] * &v[0] + &r[i][1] * &v[1] + &r[i][2] * &v[2]).expand())
}
