//! Numeric kinematics of a model file, without the CAS: each frame's transform and each
//! body's pose at given parameter and coordinate values, and the sizes to draw bodies with.
//! For animations and tools that need where things are, not the equations.

use crate::expr::Ast;
use crate::model::{Angle, Factor, Model, Shape, Symbol};

/// A rigid transform: rotation (rows) and origin, in ground coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose {
    pub rotation: [[f64; 3]; 3],
    pub origin: [f64; 3],
}

impl Pose {
    const IDENTITY: Pose = Pose {
        rotation: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        origin: [0.0; 3],
    };

    /// `self · other` (apply `other` first, in `self`'s frame).
    fn then(&self, other: &Pose) -> Pose {
        let mut out = Pose::IDENTITY;
        for i in 0..3 {
            for j in 0..3 {
                out.rotation[i][j] = (0..3)
                    .map(|k| self.rotation[i][k] * other.rotation[k][j])
                    .sum();
            }
            out.origin[i] = self.origin[i]
                + (0..3)
                    .map(|k| self.rotation[i][k] * other.origin[k])
                    .sum::<f64>();
        }
        out
    }

    /// A rotation by `angle` about axis 0, 1, 2 (X, Y, Z), as the thesis' RotX, RotY, RotZ.
    pub fn rotation_about(axis: usize, angle: f64) -> Pose {
        let (s, c) = angle.sin_cos();
        Pose::rotation_sc(axis, s, c)
    }

    /// The rotation whose angle has sine `s` and cosine `c`.
    pub fn rotation_sc(axis: usize, s: f64, c: f64) -> Pose {
        let (a, b) = match axis {
            0 => (1, 2),
            1 => (2, 0),
            _ => (0, 1),
        };
        let mut p = Pose::IDENTITY;
        p.rotation[a][a] = c;
        p.rotation[b][b] = c;
        p.rotation[a][b] = -s;
        p.rotation[b][a] = s;
        p
    }
}

/// Values to evaluate at: parameters (model order) and coordinates (generalized, then contact).
pub struct At<'a> {
    pub params: &'a [f64],
    pub coords: &'a [f64],
    /// The free joints' configurations, seven each (`Model::pose_names`); missing ones are
    /// the identity.
    pub poses: &'a [f64],
}

impl Pose {
    /// The placement `[x, y, z, qx, qy, qz, qw]` (the quaternion normalized).
    pub fn from_configuration(c: &[f64]) -> Pose {
        let n = (c[3] * c[3] + c[4] * c[4] + c[5] * c[5] + c[6] * c[6]).sqrt();
        let (x, y, z, w) = (c[3] / n, c[4] / n, c[5] / n, c[6] / n);
        Pose {
            rotation: [
                [
                    1.0 - 2.0 * (y * y + z * z),
                    2.0 * (x * y - z * w),
                    2.0 * (x * z + y * w),
                ],
                [
                    2.0 * (x * y + z * w),
                    1.0 - 2.0 * (x * x + z * z),
                    2.0 * (y * z - x * w),
                ],
                [
                    2.0 * (x * z - y * w),
                    2.0 * (y * z + x * w),
                    1.0 - 2.0 * (x * x + y * y),
                ],
            ],
            origin: [c[0], c[1], c[2]],
        }
    }
}

/// Evaluates an expression of parameters and coordinates (`None` for anything else: rates,
/// inputs, unknown names or a wrong number of values).
pub fn eval(model: &Model, ast: &Ast, at: &At<'_>) -> Option<f64> {
    let e = |a: &Ast| eval(model, a, at);
    Some(match ast {
        Ast::Num(r) => r.to_f64(),
        Ast::Ident(n, _) => match model.lookup(n)? {
            Symbol::Param(i) => *at.params.get(i)?,
            Symbol::Coord(i) => *at.coords.get(i)?,
            _ => return None,
        },
        Ast::Neg(a) => -e(a)?,
        Ast::Add(a, b) => e(a)? + e(b)?,
        Ast::Sub(a, b) => e(a)? - e(b)?,
        Ast::Mul(a, b) => e(a)? * e(b)?,
        Ast::Div(a, b) => e(a)? / e(b)?,
        Ast::Pow(a, k) => e(a)?.powi(i32::try_from(*k).ok()?),
        Ast::Call(f, args, _) => match (f.as_str(), args.as_slice()) {
            ("sin", [a]) => e(a)?.sin(),
            ("cos", [a]) => e(a)?.cos(),
            ("sqrt", [a]) => {
                let v = e(a)?;
                if v < 0.0 {
                    return None;
                }
                v.sqrt()
            }
            _ => return None,
        },
    })
}

/// Each frame's pose, in model order.
pub fn frames(model: &Model, at: &At<'_>) -> Option<Vec<Pose>> {
    let mut out: Vec<Pose> = Vec::with_capacity(model.frames.len());
    for frame in &model.frames {
        let mut t = Pose::IDENTITY;
        for f in &frame.factors {
            let m = match f {
                Factor::Frame(i) => *out.get(*i)?,
                Factor::Trans(v) => Pose {
                    origin: [
                        eval(model, &v[0], at)?,
                        eval(model, &v[1], at)?,
                        eval(model, &v[2], at)?,
                    ],
                    ..Pose::IDENTITY
                },
                Factor::Rot(axis, Angle::Coord(q)) => {
                    Pose::rotation_about(*axis, *at.coords.get(*q)?)
                }
                Factor::Rot(axis, Angle::Param(p)) => {
                    Pose::rotation_about(*axis, *at.params.get(*p)?)
                }
                Factor::Rot(axis, Angle::Quarter(k)) => {
                    let (s, c) = Angle::quarter(*k);
                    Pose::rotation_sc(*axis, s as f64, c as f64)
                }
                Factor::Rot(axis, Angle::NegParam(p)) => {
                    Pose::rotation_about(*axis, -*at.params.get(*p)?)
                }
                Factor::Free(k) => {
                    let c = model.free[*k].coord;
                    let placed = match at.poses.get(7 * k..7 * k + 7) {
                        Some(p) => Pose::from_configuration(p),
                        None => Pose::IDENTITY,
                    };
                    let l = at.coords.get(c..c + 6)?;
                    let shift = Pose {
                        origin: [l[0], l[1], l[2]],
                        ..Pose::IDENTITY
                    };
                    let turn = Pose::rotation_about(0, l[3])
                        .then(&Pose::rotation_about(1, l[4]))
                        .then(&Pose::rotation_about(2, l[5]));
                    placed.then(&shift).then(&turn)
                }
            };
            t = t.then(&m);
        }
        out.push(t);
    }
    Some(out)
}

/// Each body's pose: its frame's, turned by the rotor's spin for a gyrostat (whose frame does
/// not spin), so that a drawn mark turns with the body.
pub fn bodies(model: &Model, at: &At<'_>) -> Option<Vec<Pose>> {
    let frames = frames(model, at)?;
    model
        .bodies
        .iter()
        .map(|b| {
            let f = frames.get(b.frame)?;
            Some(match &b.spin {
                Some(s) => f.then(&Pose::rotation_about(s.axis, *at.coords.get(s.coord)?)),
                None => *f,
            })
        })
        .collect()
}

/// A shape with its dimensions evaluated.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Solid {
    Disk {
        radius: f64,
        thickness: f64,
        axis: usize,
    },
    Cylinder {
        radius: f64,
        length: f64,
        axis: usize,
    },
    Box {
        size: [f64; 3],
    },
    Sphere {
        radius: f64,
    },
}

/// How to draw each body at these parameters: its declared shape, or the uniform box with the
/// same principal inertias (`a² = 6 (I_y + I_z − I_x) / m`, ...), so that any model draws.
pub fn solids(model: &Model, params: &[f64]) -> Option<Vec<Solid>> {
    let at = At {
        params,
        coords: &[],
        poses: &[],
    };
    let e = |a: &Ast| eval(model, a, &at);
    model
        .bodies
        .iter()
        .map(|b| {
            Some(match &b.shape {
                Some(Shape::Disk {
                    radius,
                    thickness,
                    axis,
                }) => {
                    let radius = e(radius)?;
                    let thickness = match thickness {
                        Some(t) => e(t)?,
                        None => 0.1 * radius,
                    };
                    Solid::Disk {
                        radius,
                        thickness,
                        axis: *axis,
                    }
                }
                Some(Shape::Cylinder {
                    radius,
                    length,
                    axis,
                }) => Solid::Cylinder {
                    radius: e(radius)?,
                    length: e(length)?,
                    axis: *axis,
                },
                Some(Shape::Box { size }) => Solid::Box {
                    size: [e(&size[0])?, e(&size[1])?, e(&size[2])?],
                },
                Some(Shape::Sphere { radius }) => Solid::Sphere { radius: e(radius)? },
                None => {
                    let m = e(&b.mass)?;
                    let i = [e(&b.inertia[0])?, e(&b.inertia[1])?, e(&b.inertia[2])?];
                    let edge = |k: usize| {
                        let sq = 6.0 * (i[(k + 1) % 3] + i[(k + 2) % 3] - i[k]) / m;
                        // A flat body (a triangle inequality met with equality) still shows.
                        sq.max(1e-4).sqrt()
                    };
                    Solid::Box {
                        size: [edge(0), edge(1), edge(2)],
                    }
                }
            })
        })
        .collect()
}

impl Model {
    /// The parameter values followed by the derived square roots (what the derivation's
    /// polynomials are evaluated at) and the total mass (whose reciprocal, `Var::InvP` at
    /// [`Model::total_mass_index`], the centre of mass takes); `None` if a radicand is not
    /// positive.
    pub fn with_derived(&self, params: &[f64]) -> Option<Vec<f64>> {
        let mut out = params.to_vec();
        let at = crate::pose::At {
            params,
            coords: &[],
            poses: &[],
        };
        for r in &self.derived {
            let v = crate::pose::eval(self, r, &at)?;
            if !(v > 0.0 && v.is_finite()) {
                return None;
            }
            out.push(v.sqrt());
        }
        out.push(crate::pose::eval(self, &self.total_mass(), &at)?);
        Some(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotations_compose_like_the_thesis_matrices() {
        // RotZ(pi/2) then RotX(pi/2): the frame's Z axis ends along ground +X... checked by
        // the images of the unit vectors.
        let p = Pose::rotation_about(2, std::f64::consts::FRAC_PI_2)
            .then(&Pose::rotation_about(0, std::f64::consts::FRAC_PI_2));
        let z = [p.rotation[0][2], p.rotation[1][2], p.rotation[2][2]];
        for (a, b) in z.iter().zip([1.0, 0.0, 0.0]) {
            assert!((a - b).abs() < 1e-15, "{z:?}");
        }
    }
}
