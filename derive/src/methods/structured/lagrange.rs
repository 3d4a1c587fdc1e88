//! Lagrange's equations from `T` and `V` built on the same kinematics, the rolling
//! constraints' multipliers eliminated.

use super::*;

impl Builder<'_> {
    /// Lagrange's equations with the multipliers of the rolling constraints eliminated.
    pub(super) fn lagrange(
        &mut self,
        kin: &[Kin],
        gravity: &V3,
        contact: &HashMap<Var, Id>,
        rates: &[(usize, Id)],
    ) -> Result<(Rows, Id), Error> {
        let model = self.model;
        let n = model.n();
        let half = self.g.num(Rational { num: 1, den: 2 });
        let (mut t, mut v) = (self.g.zero(), self.g.zero());
        for k in kin {
            let vv = self.g.dot(&k.v_free, &k.v_free);
            let trans = self.g.mul(k.mass, vv);
            // The Lagrangian before the constraints: every speed free (Maggi's equations below
            // eliminate the multipliers).
            let iw = self.mat_vec(&k.inertia, &k.omega_free);
            let rot = self.g.dot(&k.omega_free, &iw);
            let e = self.g.add(trans, rot);
            let e = self.g.mul(half, e);
            t = self.g.add(t, e);
            let gp = self.g.dot(gravity, &k.p);
            let pe = self.g.mul(k.mass, gp);
            v = self.g.sub(v, pe);
        }
        // E_i for every coordinate, contact ones included (their speeds still free).
        let mut e_t = Vec::with_capacity(model.coords.len());
        let mut e_v = Vec::with_capacity(model.coords.len());
        let mut momenta = Vec::with_capacity(model.coords.len());
        for i in 0..model.coords.len() {
            let p = self.g.partial(t, Var::Rate(i))?;
            momenta.push(p);
            let dp = self.g.dt(p)?;
            let dq = self.g.partial(t, Var::Coord(i))?;
            e_t.push(self.g.sub(dp, dq));
            e_v.push(self.g.partial(v, Var::Coord(i))?);
        }
        let zero_accel = self.no_accel();
        let mut rows = Rows {
            mass: Vec::with_capacity(n),
            coriolis: Vec::with_capacity(n),
            gravity: Vec::with_capacity(n),
            forces: Vec::with_capacity(n),
        };
        // The applied torques' and forces' virtual power along each speed, τ·∂ω/∂u_j +
        // F·∂v/∂u_j (exact also for loads that depend on the speeds).
        let mut applied = Vec::with_capacity(n);
        for j in 0..n {
            let mut q = self.g.zero();
            for k in kin {
                let dw = self.partial3(&k.omega, Var::Rate(j))?;
                let p = self.g.dot(&k.torque, &dw);
                q = self.g.add(q, p);
                let dv = self.partial3(&k.v_body, Var::Rate(j))?;
                let p = self.g.dot(&k.force, &dv);
                q = self.g.add(q, p);
            }
            applied.push(q);
        }
        for j in 0..n {
            let (mut rt, mut rv) = (e_t[j], e_v[j]);
            for &(k, rate) in rates {
                let b = self.g.partial(rate, Var::Rate(j))?;
                let x = self.g.mul(b, e_t[k]);
                rt = self.g.add(rt, x);
                let y = self.g.mul(b, e_v[k]);
                rv = self.g.add(rv, y);
            }
            let rt = self.g.substitute(&[rt], contact)[0];
            let m: Vec<Id> = if rates.is_empty() {
                // No contact speeds: M_jk = ∂²T/∂u_j∂u_k, the momentum's rate coefficient —
                // a derivative of the momentum, not of its larger time derivative, and once
                // per pair (M is symmetric).
                (0..n)
                    .map(|k| match k < j {
                        true => Ok(rows.mass[k][j]),
                        false => self.g.partial(momenta[j], Var::Rate(k)),
                    })
                    .collect::<Result<_, _>>()?
            } else {
                (0..n)
                    .map(|i| self.g.partial(rt, Var::Accel(i)))
                    .collect::<Result<_, _>>()?
            };
            rows.mass.push(m);
            rows.coriolis.push(self.g.substitute(&[rt], &zero_accel)[0]);
            rows.gravity.push(rv);
            let q = match &model.forces {
                Some(f) => self.ast(&f.value[j])?,
                None => applied[j],
            };
            let spring = self.ast(&model.joint_force(j))?;
            rows.forces.push(self.g.add(q, spring));
        }
        // The springs' potential is in the energy (their forces are in the rows).
        let tv = self.g.add(t, v);
        let springs = self.ast(&model.joint_energy())?;
        let tv = self.g.add(tv, springs);
        let energy = self.g.substitute(&[tv], contact)[0];
        Ok((rows, energy))
    }
}
