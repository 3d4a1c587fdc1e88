//! Lagrange's equations with the rolling constraints (2-40): one equation per coordinate
//! (contact coordinates included), then the multipliers and the contact accelerations
//! eliminated with the constraints.
//!
//! With constraints `ẋ_k = Σ_j B_kj u_j`, the multiplier equations give `λ_k = E_k`, and row
//! `j` becomes `E_j + Σ_k B_kj E_k = Q_j`, where `E_i = d/dt ∂T/∂q̇_i − ∂T/∂q_i + ∂V/∂q_i`.

use symbolica::atom::{Atom, AtomCore};

use crate::equations::{Equations, Method};
use crate::error::Error;
use crate::ir::Poly;
use crate::kinematics::{dot, frames, rates, Rates};
use crate::symbolic::{Ctx, Mat4};

/// What the Lagrangian derivation hands on besides the equations.
pub struct Lagrangian {
    pub equations: Equations,
    /// Kinetic plus potential energy, contact speeds eliminated.
    pub energy: Poly,
    /// `d(T + V)/dt` along the motion, in the generalized speeds and accelerations.
    pub energy_rate: Poly,
    /// `ẋ, ẏ` of the contact point, from the constraints.
    pub contact_rates: Vec<Poly>,
    /// `ẍ, ÿ`: the time derivatives of the constraints, which, (A-26) print.
    pub contact_accels: Vec<Poly>,
    /// The applied torques' and forces' generalized forces (their virtual power), per row.
    pub applied: Vec<Poly>,
}

/// The constraint data: for each contact coordinate `k`, its rate and acceleration.
pub fn contact(ctx: &Ctx<'_>) -> Result<Vec<(usize, Atom, Atom)>, Error> {
    ctx.model
        .constraints
        .iter()
        .map(|c| {
            let rate = ctx.atom(&c.rate)?.expand();
            let accel = ctx.dt(&rate);
            Ok((c.coord, rate, accel))
        })
        .collect()
}

/// `T` and `V` of the model, with the contact speeds still free.
fn energies(ctx: &Ctx<'_>, frames: &[Mat4], rates: &[Rates]) -> Result<(Atom, Atom), Error> {
    let model = ctx.model;
    let gravity = ctx.vec3(&model.gravity)?;
    let mut t = Atom::num(0);
    let mut v = Atom::num(0);
    for (b, r) in model.bodies.iter().zip(rates) {
        let p = crate::kinematics::centre(ctx, &frames[b.frame], b)?;
        let vel = [ctx.dt(&p[0]), ctx.dt(&p[1]), ctx.dt(&p[2])];
        let mass = ctx.atom(&b.mass)?;
        let w = &r.omega;
        let rot = match &b.products {
            // Principal axes: the thesis' form, term by term.
            None => {
                let inertia = ctx.vec3(&b.inertia)?;
                &inertia[0] * &w[0] * &w[0]
                    + &inertia[1] * &w[1] * &w[1]
                    + &inertia[2] * &w[2] * &w[2]
            }
            Some(_) => dot(
                w,
                &crate::kinematics::apply(&crate::kinematics::inertia(ctx, b)?, w),
            ),
        };
        t += (&mass * dot(&vel, &vel) + rot) / Atom::num(2);
        v -= &mass * dot(&gravity, &p);
    }
    Ok((t.expand(), v.expand()))
}

/// Derives the model's equations by Lagrange's method.
pub fn derive(ctx: &Ctx<'_>) -> Result<Lagrangian, Error> {
    let model = ctx.model;
    let n = model.n();
    let frames = frames(ctx)?;
    let rates = rates(ctx, &frames)?;
    let (t, v) = energies(ctx, &frames, &rates)?;
    let rolling = contact(ctx)?;

    let e = |i: usize| -> Atom {
        let p = ctx.d_rate(&t, i);
        (ctx.dt(&p) - ctx.d_coord(&t, i) + ctx.d_coord(&v, i)).expand()
    };
    let e_contact: Vec<Atom> = rolling.iter().map(|(k, _, _)| e(*k)).collect();
    // The applied torques' and forces' generalized forces, Σ τ·∂Ω/∂u_j + F·∂v/∂u_j (their
    // virtual power; exact also when they depend on the speeds). The model file's, where
    // written, are checked against them.
    let mut centres_v: Vec<Option<([Atom; 3], [Atom; 3])>> = Vec::new();
    for b in &model.bodies {
        if b.force.iter().all(crate::expr::Ast::is_zero) {
            centres_v.push(None);
            continue;
        }
        let tf = &frames[b.frame];
        let f_ground =
            crate::kinematics::to_ground(&crate::kinematics::rotation_of(tf), &ctx.vec3(&b.force)?);
        let c = crate::kinematics::centre(ctx, tf, b)?;
        let v: [Atom; 3] = std::array::from_fn(|i| ctx.eliminate_contact(&ctx.dt(&c[i]), &rolling));
        centres_v.push(Some((f_ground, v)));
    }
    let applied: Vec<Atom> = (0..n)
        .map(|j| -> Result<Atom, Error> {
            let mut q = Atom::num(0);
            for ((b, r), fv) in model.bodies.iter().zip(&rates).zip(&centres_v) {
                let dw: [Atom; 3] = std::array::from_fn(|k| ctx.d_rate(&r.omega[k], j));
                q += dot(&ctx.vec3(&b.torque)?, &dw);
                if let Some((f, v)) = fv {
                    let dv: [Atom; 3] = std::array::from_fn(|k| ctx.d_rate(&v[k], j));
                    q += dot(f, &dv);
                }
            }
            Ok(q.expand())
        })
        .collect::<Result<_, _>>()?;
    let mut rows = Vec::with_capacity(n);
    for j in 0..n {
        let mut row = e(j);
        for ((_, rate, _), ek) in rolling.iter().zip(&e_contact) {
            row += ctx.d_rate(rate, j) * ek;
        }
        let forces = match &model.forces {
            Some(f) => ctx.atom(&f.value[j])?,
            None => applied[j].clone(),
        } + ctx.atom(&model.joint_force(j))?;
        let row = ctx.eliminate_contact(&(row - forces), &rolling);
        rows.push(ctx.poly(&row)?);
    }
    let equations = Equations::from_rows(&model.name, Method::Lagrange, model.names(), &rows)?;

    // The springs' potential is in the energy; their forces are in the rows (not in V, which
    // would count them twice).
    let energy_atom = ctx.eliminate_contact(&(t + v + ctx.atom(&model.joint_energy())?), &rolling);
    let energy = ctx.poly(&energy_atom)?;
    let energy_rate = ctx.poly(&ctx.dt(&energy_atom))?;
    let contact_accels = rolling
        .iter()
        .map(|(_, _, a)| ctx.poly(a))
        .collect::<Result<_, _>>()?;
    let contact_rates = rolling
        .iter()
        .map(|(_, r, _)| ctx.poly(r))
        .collect::<Result<_, _>>()?;
    Ok(Lagrangian {
        equations,
        energy,
        energy_rate,
        contact_rates,
        contact_accels,
        applied: applied
            .iter()
            .map(|a| ctx.poly(a))
            .collect::<Result<_, _>>()?,
    })
}
