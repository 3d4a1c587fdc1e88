//! Newton–Euler per body, as the thesis does it (2-25..2-34, 3-19..3-39, 4-19..4-45).
//!
//! Each body has Newton's equation `m a = m g + F_in − Σ F_children` with the unknown force
//! `F_in` of the joint it hangs from, and Euler's equation in its frame,
//! `I Ω̇ + ω × (I Ω) = τ + moments of the joint forces + reaction moments`. The bodies form a
//! tree, so Newton's equations are triangular: from the outermost body inwards each gives its
//! joint force, `F_in(b) = m_b (a_b − g) + Σ F_in(children)`, with no solve. Substituted into
//! the Euler equations, that leaves the unknown reaction moments, which the transformations
//! (sums of Euler equations weighted by partial angular velocities) cancel.
//!
//! A body whose inertia is written in a non-spinning frame (the thesis' wheel and disk) is a
//! gyrostat: housing plus symmetric rotor. Its spin row is the rotor's own axial equation
//! `I_a Ω̇_a = (moments on the rotor)_a` — the applied torque and what comes through the joint
//! the body hangs from (the wheel's contact acts on its rim); bodies hung from it sit on the
//! housing. The total Euler equation serves the other rows. With a symmetric rotor the spin
//! row is the thesis' equation.

use std::collections::BTreeMap;

use symbolica::atom::{Atom, AtomCore};

use crate::equations::{Equations, Method};
use crate::error::Error;
use crate::ir::{Poly, Var};
use crate::kinematics::{frames, origin, rotation_of, to_ground, Rates};
use crate::lagrange::contact;
use crate::symbolic::{Ctx, Vec3};

/// One Euler equation: body, axis (0..3 = X, Y, Z), and whether it is the rotor's own.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub struct EqKey {
    pub body: usize,
    pub axis: usize,
    pub rotor: bool,
}

/// Which Euler equation a spinning body's spin row uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Variant {
    /// The rotor's axial equation, with the housing's constraint moments as unknowns.
    Gyrostat,
    /// The thesis as printed: the total equation about the spin axis, no housing moments.
    AsPrinted,
}

/// The result of the Newton–Euler derivation.
pub struct NewtonEuler {
    pub equations: Equations,
    /// Per joint, its force on the child, components in the joint's frame `at`, in q, u, u̇.
    pub reactions: Vec<[Poly; 3]>,
    /// The transformations found from the partial angular velocities: per row, the
    /// coefficient of each Euler equation.
    pub found: Vec<BTreeMap<EqKey, Poly>>,
    /// Each Euler equation `I Ω̇ + ω × (I Ω) − moments` with the joint forces substituted
    /// (the unknown reaction moments remain).
    pub euler: BTreeMap<EqKey, Poly>,
}

/// `Rᵀ v`: ground components to frame components.
fn to_frame(r: &[[Atom; 3]; 3], v: &Vec3) -> Vec3 {
    std::array::from_fn(|i| (&r[0][i] * &v[0] + &r[1][i] * &v[1] + &r[2][i] * &v[2]).expand())
}

fn cross(a: &Vec3, b: &Vec3) -> Vec3 {
    [
        (&a[1] * &b[2] - &a[2] * &b[1]).expand(),
        (&a[2] * &b[0] - &a[0] * &b[2]).expand(),
        (&a[0] * &b[1] - &a[1] * &b[0]).expand(),
    ]
}

fn sub(a: &Vec3, b: &Vec3) -> Vec3 {
    std::array::from_fn(|i| (&a[i] - &b[i]).expand())
}

fn zero3() -> Vec3 {
    [Atom::num(0), Atom::num(0), Atom::num(0)]
}

/// Σ μ_k d_k over unknown magnitudes `first..` and directions `dirs` (frame components).
fn unknown_moment(ctx: &Ctx<'_>, first: usize, dirs: &[Vec3]) -> Vec3 {
    let mut m = zero3();
    for (k, d) in dirs.iter().enumerate() {
        let mu = ctx.extra(first + k);
        m = std::array::from_fn(|i| &m[i] + &mu * &d[i]);
    }
    m
}

/// Derives the model's equations by Newton–Euler and the transformations.
pub(crate) fn derive(ctx: &Ctx<'_>, variant: Variant) -> Result<NewtonEuler, Error> {
    let model = ctx.model;
    let file = model.file.display().to_string();
    let names = model.names();
    let n = model.n();
    let tf = frames(ctx)?;
    let rolling = contact(ctx)?;
    let gravity = ctx.vec3(&model.gravity)?;
    let nb = model.bodies.len();

    // Kinematics of each body: rotation, centre, acceleration of the centre (ground).
    let rot: Vec<_> = model
        .bodies
        .iter()
        .map(|b| rotation_of(&tf[b.frame]))
        .collect();
    let centre: Vec<Vec3> = model
        .bodies
        .iter()
        .map(|b| crate::kinematics::centre(ctx, &tf[b.frame], b))
        .collect::<Result<_, _>>()?;
    let accel: Vec<Vec3> = centre
        .iter()
        .map(|c| {
            std::array::from_fn(|i| {
                let v = ctx.eliminate_contact(&ctx.dt(&c[i]), &rolling);
                ctx.eliminate_contact(&ctx.dt(&v), &rolling)
            })
        })
        .collect();

    // Newton, outermost body first: the force of each body's joint on it.
    let depth = |mut b: usize| {
        let mut d = 0;
        while let Some(p) = model.inbound(b).and_then(|j| j.parent) {
            b = p;
            d += 1;
        }
        d
    };
    let mut order: Vec<usize> = (0..nb).collect();
    order.sort_by_key(|&b| std::cmp::Reverse(depth(b)));
    let mut f_in: Vec<Vec3> = vec![zero3(); nb];
    for &b in &order {
        let body = &model.bodies[b];
        let m = ctx.atom(&body.mass)?;
        // The joint carries m (a − g) less the applied force (ground axes).
        let applied = to_ground(&rot[b], &ctx.vec3(&body.force)?);
        let mut f: Vec3 = std::array::from_fn(|i| &m * (&accel[b][i] - &gravity[i]) - &applied[i]);
        for j in model.joints.iter().filter(|j| j.parent == Some(b)) {
            f = std::array::from_fn(|i| &f[i] + &f_in[j.child][i]);
        }
        f_in[b] = f.map(|x| x.expand());
    }

    // Where each body's unknown moments start in the list of unknowns.
    let mut joint_first = Vec::new();
    let mut next = 0;
    for j in &model.joints {
        joint_first.push(next);
        next += j.moments.len();
    }
    let rates = crate::kinematics::rates(ctx, &tf)?;
    let mut housing_first = Vec::new();
    for b in &model.bodies {
        housing_first.push(next);
        next += model.housing_count(b);
    }
    let housing = |b: usize| -> Result<Vec3, Error> {
        match (&model.bodies[b].spin, variant) {
            (Some(s), Variant::Gyrostat) => {
                let dirs = match &s.housing {
                    Some(h) => h
                        .iter()
                        .map(|d| ctx.vec3(d))
                        .collect::<Result<Vec<_>, _>>()?,
                    None => housing_directions(ctx, b, &rates[b].frame)?,
                };
                Ok(unknown_moment(ctx, housing_first[b], &dirs))
            }
            _ => Ok(zero3()),
        }
    };
    let joint_moment = |ji: usize| -> Result<Vec3, Error> {
        let dirs = model.joints[ji]
            .moments
            .iter()
            .map(|d| ctx.vec3(d))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(unknown_moment(ctx, joint_first[ji], &dirs))
    };

    // Euler, per body, in its frame: E = I Ω̇ + ω × (I Ω) − moments.
    let mut euler: BTreeMap<EqKey, Atom> = BTreeMap::new();
    for (b, body) in model.bodies.iter().enumerate() {
        let r = &rot[b];
        // What acts on the body through the joint it hangs from, plus its applied torque:
        // for a gyrostat, the rotor's share (the contact acts on the wheel's rim).
        let mut own = ctx.vec3(&body.torque)?;
        // What its children's joints apply: on the housing of a gyrostat.
        let mut from_children = zero3();
        let mut housing_moment = housing(b)?;
        for (ji, j) in model.joints.iter().enumerate() {
            let at = origin(&tf[j.at]);
            if j.child == b {
                let arm = to_frame(r, &cross(&sub(&at, &centre[b]), &f_in[b]));
                let mu = joint_moment(ji)?;
                own = std::array::from_fn(|i| &own[i] + &arm[i] + &mu[i]);
            } else if j.parent == Some(b) {
                let c = j.child;
                let arm = to_frame(r, &cross(&sub(&at, &centre[b]), &f_in[c]));
                // The child's reaction moments and housing moments, seen from this body.
                let mu = to_frame(r, &to_ground(&rot[c], &joint_moment(ji)?));
                from_children = std::array::from_fn(|i| &from_children[i] - &arm[i] - &mu[i]);
                let h = to_frame(r, &to_ground(&rot[c], &housing(c)?));
                housing_moment = std::array::from_fn(|i| &housing_moment[i] - &h[i]);
            }
        }
        let moment: Vec3 = std::array::from_fn(|i| (&own[i] + &from_children[i]).expand());
        let inertia = crate::kinematics::inertia(ctx, body)?;
        let (big_omega, omega) = (&rates[b].omega, &rates[b].frame);
        let h = crate::kinematics::apply(&inertia, big_omega);
        let gyro = cross(omega, &h);
        let omega_dot: Vec3 = std::array::from_fn(|i| ctx.dt(&big_omega[i]));
        let i_omega_dot = crate::kinematics::apply(&inertia, &omega_dot);
        for axis in 0..3 {
            let rate = i_omega_dot[axis].clone();
            let total = &rate + &gyro[axis] - &moment[axis] - &housing_moment[axis];
            euler.insert(
                EqKey {
                    body: b,
                    axis,
                    rotor: false,
                },
                total.expand(),
            );
            if body.spin.as_ref().is_some_and(|s| s.axis == axis) {
                let rotor = match variant {
                    Variant::Gyrostat => &rate - &own[axis],
                    Variant::AsPrinted => rate + &gyro[axis] - &moment[axis],
                };
                euler.insert(
                    EqKey {
                        body: b,
                        axis,
                        rotor: true,
                    },
                    rotor.expand(),
                );
            }
        }
    }

    let found = partial_rates(ctx, &rates)?;
    if let Some(rows) = &model.transformations {
        check_thesis_rows(ctx, rows, &found)?;
    }

    // The transformed rows: Σ coefficient · Euler equation. A coordinate that turns no body
    // (a slider: no partial angular velocity) has no Euler row; its equation is Newton's,
    // projected on what it moves: Σ_b ∂v_b/∂u_j · (m_b (a_b − g) − F_b), the joint forces along
    // the slide being zero (frictionless) and the rest perpendicular to it.
    let mut rows = Vec::with_capacity(n);
    for (j, row) in found.iter().enumerate() {
        let mut sum = Atom::num(0);
        for (key, c) in row {
            sum += ctx.poly_atom(c) * &euler[key];
        }
        if row.is_empty() {
            for (b, body) in model.bodies.iter().enumerate() {
                let m = ctx.atom(&body.mass)?;
                let applied = to_ground(&rot[b], &ctx.vec3(&body.force)?);
                for i in 0..3 {
                    let v = ctx.eliminate_contact(&ctx.dt(&centre[b][i]), &rolling);
                    let dv = ctx.d_rate(&v, j);
                    sum += dv * (&m * (&accel[b][i] - &gravity[i]) - &applied[i]);
                }
            }
        }
        // A joint's spring and damper: its torque (force) pair's virtual power on this row.
        sum -= ctx.atom(&model.joint_force(j))?;
        let p = ctx.poly(&ctx.eliminate_contact(&sum, &rolling))?;
        if let Some((m, _)) = p
            .terms
            .iter()
            .find(|(m, _)| m.iter().any(|(v, _)| matches!(v, Var::Extra(_))))
        {
            let v = m
                .iter()
                .find(|(v, _)| matches!(v, Var::Extra(_)))
                .map(|x| x.0);
            return Err(Error::Mismatch(format!(
                "{file}: Newton-Euler row '{}': the reaction moment {} does not drop out",
                model.coords[j],
                v.map_or(String::new(), |v| names.var(v))
            )));
        }
        rows.push(p);
    }
    let equations = Equations::from_rows(&model.name, Method::NewtonEuler, names, &rows)?;

    let mut reactions = Vec::new();
    for j in &model.joints {
        let f = to_frame(&rotation_of(&tf[j.at]), &f_in[j.child]);
        let mut out = [Poly::zero(), Poly::zero(), Poly::zero()];
        for (o, x) in out.iter_mut().zip(&f) {
            *o = ctx.poly(&ctx.eliminate_contact(x, &rolling))?;
        }
        reactions.push(out);
    }
    let euler = euler
        .iter()
        .map(|(k, e)| Ok((*k, ctx.poly(&ctx.eliminate_contact(e, &rolling))?)))
        .collect::<Result<_, Error>>()?;
    Ok(NewtonEuler {
        equations,
        reactions,
        found,
        euler,
    })
}

/// The transformation rows from the partial angular velocities: in row `j`, the total Euler
/// equation of body `b` about axis `k` has coefficient `∂ω_b,k/∂u_j` (ω the rate of the frame
/// its components are taken in), and a rotor's own equation `∂(Ω_b − ω_b)_a/∂u_j`.
pub(crate) fn partial_rates(
    ctx: &Ctx<'_>,
    rates: &[Rates],
) -> Result<Vec<BTreeMap<EqKey, Poly>>, Error> {
    let model = ctx.model;
    let file = model.file.display().to_string();
    let mut rows = vec![BTreeMap::new(); model.n()];
    for (b, body) in model.bodies.iter().enumerate() {
        let (big, frame) = (&rates[b].omega, &rates[b].frame);
        for axis in 0..3 {
            let spin_here = body.spin.as_ref().is_some_and(|s| s.axis == axis);
            let rel = ctx.poly(&(&big[axis] - &frame[axis]).expand())?;
            if !spin_here && !rel.is_zero() {
                return Err(Error::Mismatch(format!(
                    "{file}: body '{}': angular_velocity and frame_angular_velocity differ about {} \
                     (declare `spin` for a body whose inertia is written in a non-spinning frame)",
                    body.name,
                    ["X", "Y", "Z"][axis]
                )));
            }
            for (j, row) in rows.iter_mut().enumerate() {
                let c = ctx.poly(&ctx.d_rate(&frame[axis], j))?;
                if !c.is_zero() {
                    row.insert(
                        EqKey {
                            body: b,
                            axis,
                            rotor: false,
                        },
                        c,
                    );
                }
                if spin_here {
                    let c = ctx.poly(&ctx.d_rate(&(&big[axis] - &frame[axis]), j))?;
                    if !c.is_zero() {
                        row.insert(
                            EqKey {
                                body: b,
                                axis,
                                rotor: true,
                            },
                            c,
                        );
                    }
                }
            }
        }
    }
    Ok(rows)
}

/// The thesis' transformations, as the model file lists them, must be the ones found. In the
/// row of a body's spin coordinate, that body's spin-axis label names its rotor's equation.
fn check_thesis_rows(
    ctx: &Ctx<'_>,
    rows: &[crate::model::Row],
    found: &[BTreeMap<EqKey, Poly>],
) -> Result<(), Error> {
    let model = ctx.model;
    let names = model.names();
    for (j, (row, auto)) in rows.iter().zip(found).enumerate() {
        let mut listed: BTreeMap<EqKey, Poly> = BTreeMap::new();
        for (b, axis, c) in &row.terms {
            let rotor = model.bodies[*b]
                .spin
                .as_ref()
                .is_some_and(|s| s.coord == j && s.axis == *axis);
            let key = EqKey {
                body: *b,
                axis: *axis,
                rotor,
            };
            let c = ctx
                .poly(&(ctx.poly_atom(listed.get(&key).unwrap_or(&Poly::zero())) + ctx.atom(c)?))?;
            listed.insert(key, c);
        }
        listed.retain(|_, c| !c.is_zero());
        if &listed != auto {
            let keys: std::collections::BTreeSet<_> = listed.keys().chain(auto.keys()).collect();
            for key in keys {
                let zero = Poly::zero();
                let (a, b) = (
                    listed.get(key).unwrap_or(&zero),
                    auto.get(key).unwrap_or(&zero),
                );
                if a != b {
                    return Err(Error::Mismatch(format!(
                        "{}: transformation row '{}' (thesis {}): equation ({}){} has coefficient {} in the model file, but the partial angular velocities give {}",
                        model.file.display(),
                        model.coords[j],
                        row.thesis,
                        model.bodies[key.body].euler[key.axis],
                        if key.rotor { " (rotor)" } else { "" },
                        a.display(&names),
                        b.display(&names)
                    )));
                }
            }
        }
    }
    Ok(())
}

/// A gyrostat's housing constraint moments, where the model does not write them: the
/// directions the housing frame cannot turn about, i.e. the complement of its partial angular
/// velocities `∂ω/∂u_j`. With two independent ones (a wheel's non-spinning frame, turned by
/// tilt and yaw) that is their cross product, later × earlier; with one constant axis, the
/// other two axes.
fn housing_directions(ctx: &Ctx<'_>, b: usize, frame_rate: &Vec3) -> Result<Vec<Vec3>, Error> {
    let model = ctx.model;
    let body = &model.bodies[b];
    let count = model.derived_housing_count(body);
    let mut partials: Vec<Vec3> = Vec::new();
    for j in 0..model.n() {
        let p: Vec3 = std::array::from_fn(|i| ctx.d_rate(&frame_rate[i], j).expand());
        let nonzero = p
            .iter()
            .map(|c| ctx.poly(c).map(|q| !q.is_zero()))
            .collect::<Result<Vec<_>, _>>()?;
        if nonzero.contains(&true) {
            partials.push(p);
        }
    }
    let fail = || {
        Error::Derivation(format!(
            "{}: body '{}': cannot derive its housing moments from the frame's rates; write `housing` in its `spin`",
            model.file.display(),
            body.name
        ))
    };
    match (count, partials.as_slice()) {
        (0, _) => Ok(Vec::new()),
        // The frame turns every way: the rotor's axial moment, about the spin axis.
        (1, [_, _, _, ..]) => {
            let axis = body.spin.as_ref().map_or(0, |s| s.axis);
            Ok(vec![std::array::from_fn(|i| {
                Atom::num(i64::from(i == axis))
            })])
        }
        (1, [p1, p2, ..]) => {
            let c = cross(p2, p1).map(|x| x.expand());
            let zero = c
                .iter()
                .map(|x| ctx.poly(x).map(|q| q.is_zero()))
                .collect::<Result<Vec<_>, _>>()?;
            if zero.iter().all(|z| *z) {
                Err(fail())
            } else {
                Ok(vec![c])
            }
        }
        (2, [p]) => {
            let polys = p
                .iter()
                .map(|x| ctx.poly(x))
                .collect::<Result<Vec<_>, _>>()?;
            let axis = (0..3).find(|&k| {
                (0..3).all(|i| (i == k) != polys[i].is_zero())
                    && polys[k].terms.keys().all(|m| m.is_empty())
            });
            let Some(axis) = axis else { return Err(fail()) };
            Ok((0..3)
                .filter(|&k| k != axis)
                .map(|k| std::array::from_fn(|i| Atom::num(i64::from(i == k))))
                .collect())
        }
        _ => Err(fail()),
    }
}

/// Written housing directions must be the derived ones (up to length and sign: the moments'
/// magnitudes are unknowns), reported at the written direction.
pub(crate) fn check_housing(ctx: &Ctx<'_>, rates: &[Rates]) -> Result<(), Error> {
    let model = ctx.model;
    let names = model.names();
    for (b, body) in model.bodies.iter().enumerate() {
        let Some(spin) = &body.spin else { continue };
        let Some(written) = &spin.housing else {
            continue;
        };
        let derived = housing_directions(ctx, b, &rates[b].frame)?;
        let at = |k: usize| spin.housing_at.get(k).copied();
        let fail = |k: usize, msg: String| match at(k) {
            Some(p) => Error::Model {
                file: model.file.clone(),
                line: p.line,
                column: p.column,
                message: msg,
            },
            None => Error::Mismatch(format!("{}: {msg}", model.file.display())),
        };
        let show = |v: &Vec3| -> Result<String, Error> {
            let parts = v
                .iter()
                .map(|c| ctx.poly(c).map(|p| p.display(&names)))
                .collect::<Result<Vec<_>, _>>()?;
            Ok(format!("[{}]", parts.join(", ")))
        };
        let wanted = derived
            .iter()
            .map(show)
            .collect::<Result<Vec<_>, _>>()?
            .join(" and ");
        if written.len() != derived.len() {
            return Err(fail(
                0,
                format!(
                    "body '{}': {} housing moment direction(s) written, but its frame blocks {} (derived: {wanted})",
                    body.name,
                    written.len(),
                    derived.len()
                ),
            ));
        }
        for (k, (w, d)) in written.iter().zip(&derived).enumerate() {
            let w = ctx.vec3(w)?;
            let c = cross(&w, d);
            let parallel = c
                .iter()
                .map(|x| ctx.poly(x).map(|p| p.is_zero()))
                .collect::<Result<Vec<_>, _>>()?;
            if parallel.contains(&false) {
                return Err(fail(
                    k,
                    format!(
                        "body '{}': housing moment direction {} is not along the derived one ({wanted})",
                        body.name,
                        show(&w)?
                    ),
                ));
            }
        }
    }
    Ok(())
}
