//! Each joint's motion relative to its parent, as the recursions read it, on a fixed-base
//! tree of joints (what [`super::rnea`] and [`super::aba`] need).

use super::*;
use crate::dual::{Dual, K};

/// Each joint's motion relative to its parent, as the recursions read it.
pub(super) struct JointMotion {
    /// Per joint, six nodes: the relative angular velocity and the relative velocity at the
    /// joint's point, in its frame's axes (linear in the speeds).
    pub(super) rel: Vec<Id>,
    /// `coeff[c][r][i]`: at configuration and parameter set `c`, the coefficient of speed `i`
    /// in component `r` of `rel`.
    pub(super) coeff: Vec<Vec<Vec<f64>>>,
    /// The bodies as the recursions take them: welded ones merged ([`Builder::welded`]).
    pub(super) welded: super::welded::Welded,
}

impl JointMotion {
    /// The coefficient of speed `i` in component `r`, where it is the same integer at every
    /// configuration and parameter set (a joint along a constant axis of its frame).
    pub(super) fn integer(&self, r: usize, i: usize) -> Option<i64> {
        let x = self.coeff[0][r][i];
        let steady = self.coeff.iter().all(|cc| (cc[r][i] - x).abs() < 1e-9);
        (steady && (x - x.round()).abs() < 1e-9).then(|| x.round() as i64)
    }
}

/// A fixed-base tree without rotors in which every body is one joint's child: what both
/// recursions need.
pub(super) fn is_tree(model: &Model) -> bool {
    !model.constrained()
        && model.n() == model.coords.len()
        && model.n() > 0
        && model.bodies.iter().all(|b| b.spin.is_none())
        && (0..model.bodies.len())
            .all(|b| model.joints.iter().filter(|j| j.child == b).count() == 1)
}

/// The joints, parents before children (by the length of their chain of parents).
pub(super) fn root_first(model: &Model) -> Vec<usize> {
    let joint_of = |b: usize| model.joints.iter().position(|j| j.child == b);
    let depth = |mut j: usize| {
        let mut d = 0;
        while let Some(p) = model.joints[j].parent.and_then(joint_of) {
            d += 1;
            j = p;
            if d > model.joints.len() {
                break;
            }
        }
        d
    };
    let mut order: Vec<usize> = (0..model.joints.len()).collect();
    order.sort_by_key(|&j| depth(j));
    order
}

impl Builder<'_> {
    /// Each joint's relative motion and its coefficients of the speeds, by dual numbers (K
    /// speeds per evaluation), at two configurations and parameter sets; `None` where the
    /// model is not such a tree.
    pub(super) fn joint_motion(
        &mut self,
        frames: &[Pose],
        kin: &[Kin],
    ) -> Result<Option<JointMotion>, Error> {
        let model = self.model;
        let n = model.n();
        if !is_tree(model) {
            return Ok(None);
        }
        let Some(params) = model.with_derived(&model.default_values()) else {
            return Ok(None);
        };
        let mut rel: Vec<Id> = Vec::with_capacity(6 * model.joints.len());
        for joint in &model.joints {
            let at = frames[joint.at];
            let child = frames[model.bodies[joint.child].frame];
            let point = |b: &mut Self, f: &Pose| {
                // Velocity of the point of frame `f` at the joint's point, and `f`'s ω, ground.
                let w = b.mat_vec(&f.r, &f.w);
                let v = b.mat_vec(&f.r, &f.v);
                let nf: V3 = std::array::from_fn(|i| b.g.neg(f.o[i]));
                let arm = b.add3(&at.o, &nf);
                let wr = b.cross(&w, &arm);
                (w, b.add3(&v, &wr))
            };
            let (wc, vc) = point(self, &child);
            let (rel_w, rel_v) = match joint.parent {
                None => (wc, vc),
                Some(p) => {
                    let (wp, vp) = point(self, &frames[model.bodies[p].frame]);
                    let dw = std::array::from_fn(|i| self.g.sub(wc[i], wp[i]));
                    let dv = std::array::from_fn(|i| self.g.sub(vc[i], vp[i]));
                    (dw, dv)
                }
            };
            rel.extend(self.mat_t_vec(&at.r, &rel_w));
            rel.extend(self.mat_t_vec(&at.r, &rel_v));
        }
        let mut sampler = crate::sample::Sampler::new(0x2545_f491_4f6c_dd1d);
        let configs: Vec<(Vec<f64>, Vec<f64>)> = (0..2)
            .map(|c| {
                let q = (0..model.coords.len())
                    .map(|_| sampler.uniform(-1.0, 1.0))
                    .collect();
                let p = params
                    .iter()
                    .map(|v| {
                        if c == 0 {
                            *v
                        } else {
                            v * sampler.uniform(1.1, 1.3)
                        }
                    })
                    .collect();
                (q, p)
            })
            .collect();
        let mut coeff = vec![vec![vec![0.0; n]; rel.len()]; configs.len()];
        for (c, (q, params)) in configs.iter().enumerate() {
            for block in (0..n).step_by(K) {
                let val = self.g.eval(&rel, |v| match v {
                    Var::Param(k) => Dual::constant(params[k]),
                    Var::InvP(k) => Dual::constant(1.0 / params[k]),
                    Var::SinP(k) => Dual::constant(params[k].sin()),
                    Var::CosP(k) => Dual::constant(params[k].cos()),
                    Var::Sin(k) => Dual::constant(q[k].sin()),
                    Var::Cos(k) => Dual::constant(q[k].cos()),
                    Var::Coord(k) => Dual::constant(q[k]),
                    Var::Rate(k) if (block..block + K).contains(&k) => {
                        Dual::variable(0.0, k - block)
                    }
                    _ => Dual::constant(0.0),
                });
                for (r, d) in val.iter().enumerate() {
                    for i in block..(block + K).min(n) {
                        coeff[c][r][i] = d.d[i - block];
                    }
                }
            }
        }
        let mut motion = JointMotion {
            rel,
            coeff,
            welded: super::welded::Welded::alone(model.bodies.len()),
        };
        motion.welded = self.welded(kin, &motion)?;
        Ok(Some(motion))
    }
}
