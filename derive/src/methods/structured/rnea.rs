//! The recursive Newton–Euler algorithm (inverse dynamics) on the joints' tree: `O(bodies)`
//! nodes where the rows `M u̇ + C + G` take `O(n² bodies)`, proved equal to them by the exact
//! identity test before it is used.

use super::joints::{root_first, JointMotion};
use super::*;

impl Builder<'_> {
    /// The recursive Newton–Euler algorithm on the joints' tree: each body's inertial wrench
    /// (`m (a − g)` and the rate of angular momentum), summed from the leaves inwards about
    /// each joint's point, projected on the joint's motion. For a tree in which each joint
    /// turns (or slides) by its coordinates along constant axes of its frame (a coefficient
    /// that is not a constant integer, a mimic multiplier, is taken exactly from the graph);
    /// the result must equal the rows' `M u̇ + C + G` by the exact identity test.
    pub(super) fn subtree_inverse_dynamics(
        &mut self,
        kin: &[Kin],
        frames: &[Pose],
        gravity: &V3,
        ne: &Rows,
        motion: &JointMotion,
    ) -> Result<Option<Vec<Id>>, Error> {
        let model = self.model;
        let n = model.n();
        // Each body's inertial wrench about its centre, ground axes (no applied loads).
        let mut wrench: Vec<(V3, V3)> = Vec::with_capacity(kin.len());
        for (b, k) in kin.iter().enumerate() {
            let f = self.weight_and_inertia(k, gravity);
            let euler = self.angular_momentum_rate(k);
            let m = self.mat_vec(&frames[model.bodies[b].frame].r, &euler);
            wrench.push((f, m));
        }
        // From the leaves inwards, each joint's wrench about its point.
        let mut carried: Vec<Option<(V3, V3)>> = vec![None; model.joints.len()];
        for &j in root_first(model).iter().rev() {
            let joint = &model.joints[j];
            let o = frames[joint.at].o;
            let no: V3 = std::array::from_fn(|i| self.g.neg(o[i]));
            let (fc, mc) = wrench[joint.child];
            let arm = self.add3(&kin[joint.child].p, &no);
            let mo = self.cross(&arm, &fc);
            let (mut f, mut m) = (fc, self.add3(&mc, &mo));
            for (k, below) in model.joints.iter().enumerate() {
                if below.parent != Some(joint.child) {
                    continue;
                }
                let Some((fk, mk)) = carried[k] else {
                    return Ok(None);
                };
                let ok = frames[below.at].o;
                let arm = self.add3(&ok, &no);
                let mo = self.cross(&arm, &fk);
                f = self.add3(&f, &fk);
                m = self.add3(&m, &mk);
                m = self.add3(&m, &mo);
            }
            carried[j] = Some((f, m));
        }
        let mut wrenches: Vec<[Id; 6]> = Vec::with_capacity(model.joints.len());
        for (j, joint) in model.joints.iter().enumerate() {
            let at = frames[joint.at];
            let Some((f, m)) = carried[j] else {
                return Ok(None);
            };
            let f = self.mat_t_vec(&at.r, &f);
            let m = self.mat_t_vec(&at.r, &m);
            wrenches.push([m[0], m[1], m[2], f[0], f[1], f[2]]);
        }
        let mut tau: Vec<Id> = (0..n).map(|_| self.g.zero()).collect();
        for r in 0..motion.rel.len() {
            for i in 0..n {
                let w = wrenches[r / 6][r % 6];
                let t = match motion.integer(r, i) {
                    Some(0) => continue,
                    Some(1) => w,
                    Some(-1) => self.g.neg(w),
                    Some(whole) => {
                        let k = self.g.int(whole);
                        self.g.mul(k, w)
                    }
                    None => {
                        // Not a constant integer (a mimic joint's multiplier, a parameter):
                        // the coefficient itself, exactly.
                        let d = self.g.partial(motion.rel[r], Var::Rate(i))?;
                        self.g.mul(d, w)
                    }
                };
                tau[i] = self.g.add(tau[i], t);
            }
        }
        // Proved against the rows: M u̇ + C + G.
        let mut pairs = Vec::with_capacity(n);
        for (i, &t) in tau.iter().enumerate() {
            let row = self.mass_times_accel_plus_bias(ne, i);
            pairs.push(((), t, row));
        }
        if identity::agree(&self.g, &pairs, POINTS).is_err() {
            return Ok(None);
        }
        Ok(Some(tau))
    }

    /// Row `i` of `M u̇ + C + G`.
    pub(super) fn mass_times_accel_plus_bias(&mut self, rows: &Rows, i: usize) -> Id {
        let mut row = self.g.add(rows.coriolis[i], rows.gravity[i]);
        for (k, &mij) in rows.mass[i].iter().enumerate() {
            let a = self.g.var(Var::Accel(k));
            let p = self.g.mul(mij, a);
            row = self.g.add(row, p);
        }
        row
    }
}
