//! Newton–Euler in Kane's form: per body the Newton and Euler residuals projected on its
//! partial velocities (the joint and contact forces drop out).

use super::*;

impl Builder<'_> {
    /// Newton–Euler projected on the partial velocities. A gyrostat's Euler equation (housing
    /// and symmetric rotor together) is projected on its frame's partial angular velocities,
    /// and the spin row adds the rotor's own axial equation `(I α)_axis`.
    pub(super) fn newton_euler(&mut self, kin: &[Kin], gravity: &V3) -> Result<Rows, Error> {
        let n = self.model.n();
        let zero_accel = self.no_accel();
        let mut partial_v: Vec<Vec<V3>> = Vec::new();
        let mut partial_w: Vec<Vec<V3>> = Vec::new();
        let mut partial_f: Vec<Vec<V3>> = Vec::new();
        let mut inertial: Vec<(V3, V3, V3)> = Vec::new();
        for k in kin {
            let pv: Vec<V3> = (0..n)
                .map(|j| self.partial3(&k.v_body, Var::Rate(j)))
                .collect::<Result<_, _>>()?;
            let pw: Vec<V3> = (0..n)
                .map(|j| self.partial3(&k.omega, Var::Rate(j)))
                .collect::<Result<_, _>>()?;
            let pf: Vec<V3> = (0..n)
                .map(|j| self.partial3(&k.frame, Var::Rate(j)))
                .collect::<Result<_, _>>()?;
            partial_f.push(pf);
            // The residuals with u̇ = 0: m a₀ and I α₀ + Ω × I ω.
            let a0 = self.subst3(&k.a_body, &zero_accel);
            let ma0 = self.scale3(k.mass, &a0);
            let alpha0 = self.subst3(&k.omega_rate, &zero_accel);
            let i_alpha = self.mat_vec(&k.inertia, &alpha0);
            let i_omega = self.mat_vec(&k.inertia, &k.omega);
            let gyro = self.cross(&k.frame, &i_omega);
            let euler = self.add3(&i_alpha, &gyro);
            partial_v.push(pv);
            partial_w.push(pw);
            inertial.push((ma0, euler, i_alpha));
        }
        let mut rows = Rows {
            mass: vec![Vec::with_capacity(n); n],
            coriolis: Vec::with_capacity(n),
            gravity: Vec::with_capacity(n),
            forces: Vec::with_capacity(n),
        };
        let mut mv: Vec<Vec<V3>> = Vec::new();
        let mut iw: Vec<Vec<V3>> = Vec::new();
        for (b, k) in kin.iter().enumerate() {
            mv.push(
                (0..n)
                    .map(|j| self.scale3(k.mass, &partial_v[b][j]))
                    .collect(),
            );
            iw.push(
                (0..n)
                    .map(|j| self.mat_vec(&k.inertia, &partial_w[b][j]))
                    .collect(),
            );
        }
        for i in 0..n {
            // Symmetric: the lower triangle repeats the upper.
            for j in 0..n {
                if j < i {
                    let m = rows.mass[j][i];
                    rows.mass[i].push(m);
                    continue;
                }
                let mut s = self.g.zero();
                for b in 0..kin.len() {
                    let t = self.g.dot(&mv[b][i], &partial_v[b][j]);
                    let r = self.g.dot(&partial_w[b][i], &iw[b][j]);
                    s = self.g.add(s, t);
                    s = self.g.add(s, r);
                }
                rows.mass[i].push(s);
            }
            let (mut c, mut gr, mut q) = (self.g.zero(), self.g.zero(), self.g.zero());
            for (b, k) in kin.iter().enumerate() {
                let t = self.g.dot(&partial_v[b][i], &inertial[b].0);
                let r = self.g.dot(&partial_f[b][i], &inertial[b].1);
                c = self.g.add(c, t);
                c = self.g.add(c, r);
                if let Some((coord, axis)) = k.spin {
                    if coord == i {
                        c = self.g.add(c, inertial[b].2[axis]);
                    }
                }
                // Gravity in ground axes, where it has one component.
                let pv = self.partial3(&k.v, Var::Rate(i))?;
                let mg = self.scale3(k.mass, gravity);
                let w = self.g.dot(&pv, &mg);
                gr = self.g.sub(gr, w);
                let f = self.g.dot(&partial_w[b][i], &k.torque);
                q = self.g.add(q, f);
                // The applied force on the centre: its virtual power along this speed.
                let pvb = self.partial3(&k.v_body, Var::Rate(i))?;
                let f = self.g.dot(&pvb, &k.force);
                q = self.g.add(q, f);
            }
            rows.coriolis.push(c);
            rows.gravity.push(gr);
            // A joint's spring and damper: its torque (force) pair's virtual power.
            let spring = self.ast(&self.model.joint_force(i))?;
            rows.forces.push(self.g.add(q, spring));
        }
        Ok(rows)
    }
}
