//! The recursive Newton–Euler algorithm (inverse dynamics) on the joints' tree: `O(bodies)`
//! nodes where the rows `M u̇ + C + G` take `O(n² bodies)`, proved equal to them by the exact
//! identity test before it is used.

use super::joints::{root_first, JointMotion};
use super::welded::Part;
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
        let welded = &motion.welded;
        // Each body's inertial wrench about its centre, ground axes (no applied loads); welded
        // bodies with their cluster's root (`welded`).
        let mut wrench: Vec<(V3, V3)> = Vec::with_capacity(kin.len());
        // The point each wrench is about: a body's centre, a cluster's root frame's origin.
        let mut centre: Vec<V3> = Vec::with_capacity(kin.len());
        for (b, k) in kin.iter().enumerate() {
            let pose = frames[model.bodies[b].frame];
            match welded.part[b] {
                Part::Merged => {
                    wrench.push((self.zeros(), self.zeros()));
                    centre.push(k.p);
                }
                Part::Alone => {
                    let f = self.weight_and_inertia(k, gravity);
                    let euler = self.angular_momentum_rate(k);
                    let m = self.mat_vec(&pose.r, &euler);
                    wrench.push((f, m));
                    centre.push(k.p);
                }
                Part::Cluster {
                    mass,
                    first,
                    inertia,
                } => {
                    let g_local = self.mat_t_vec(&pose.r, gravity);
                    let (f, m) = self.cluster_wrench(&pose, (mass, first, inertia), &g_local);
                    wrench.push((self.mat_vec(&pose.r, &f), self.mat_vec(&pose.r, &m)));
                    centre.push(pose.o);
                }
            }
        }
        // From the leaves inwards, each joint's wrench about its point.
        let mut carried: Vec<Option<(V3, V3)>> = vec![None; model.joints.len()];
        for &j in root_first(model).iter().rev() {
            let joint = &model.joints[j];
            let o = frames[joint.at].o;
            let no: V3 = std::array::from_fn(|i| self.g.neg(o[i]));
            let (fc, mc) = wrench[joint.child];
            let arm = self.add3(&centre[joint.child], &no);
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
        self.project_and_prove(&wrenches, ne, motion)
    }

    /// The same algorithm in link frames (Featherstone's way): each body's wrench about its
    /// own frame's origin in its own axes (gravity as the ground accelerating upwards at `−g`,
    /// Featherstone's trick, rather than `Rᵀ g` turned into each body's axes),
    /// carried inwards by each child's frame as seen from its parent's — a product of the
    /// few factors between them, no rotation from the ground — and to each joint's frame.
    /// `None` where a frame is not written from its parent's (then only the ground-axes form
    /// applies), or where the result is not proved equal to the rows.
    pub(super) fn link_inverse_dynamics(
        &mut self,
        contact: &HashMap<Var, Id>,
        gravity: &V3,
        ne: &Rows,
        motion: &JointMotion,
    ) -> Result<Option<Vec<Id>>, Error> {
        let model = self.model;
        // The frames with the ground lifted at `−g`: each acceleration less gravity.
        let lift = gravity.map(|x| self.g.neg(x));
        let frames = self.lifted_frames(contact, lift)?;
        let kin = self.kinematics(&frames, contact)?;
        let still = self.zeros();
        // Each body's wrench about its frame's origin, its own axes: m (a − Rᵀ g) at the
        // centre and the rate of angular momentum, plus the centre's arm; welded bodies with
        // their cluster's root (`welded`).
        let welded = &motion.welded;
        let mut own: Vec<(V3, V3)> = Vec::with_capacity(kin.len());
        for ((body, k), part) in model.bodies.iter().zip(&kin).zip(&welded.part) {
            match *part {
                Part::Merged => {
                    own.push((self.zeros(), self.zeros()));
                    continue;
                }
                Part::Cluster {
                    mass,
                    first,
                    inertia,
                } => {
                    let w =
                        self.cluster_wrench(&frames[body.frame], (mass, first, inertia), &still);
                    own.push(w);
                    continue;
                }
                Part::Alone => {}
            }
            let f = self.scale3(k.mass, &k.a_body);
            let mut m = self.angular_momentum_rate(k);
            let cf = self.cross(&k.centre, &f);
            m = self.add3(&m, &cf);
            own.push((f, m));
        }
        let Some(wrenches) = self.link_wrenches(&own, &welded.root)? else {
            return Ok(None);
        };
        self.project_and_prove(&wrenches, ne, motion)
    }

    /// The generalized momentum `M u` by the same link-frame recursion: each body's linear
    /// momentum `m v` at its centre and angular momentum `I ω` (its own axes; a rotor's spin
    /// in `ω`), about its frame's origin, carried inwards and projected on the joints'
    /// motions (`p = ∂T/∂u` is each speed's twist paired with the momentum it moves); proved
    /// equal to the rows' `M u`. `O(bodies)` where `M u` from the mass matrix takes `O(n²)`.
    pub(super) fn link_momentum(
        &mut self,
        kin: &[Kin],
        ne: &Rows,
        motion: &JointMotion,
    ) -> Result<Option<Vec<Id>>, Error> {
        let model = self.model;
        let mut own: Vec<(V3, V3)> = Vec::with_capacity(kin.len());
        for (body, k) in model.bodies.iter().zip(kin) {
            let l = self.scale3(k.mass, &k.v_body);
            let mut h = self.mat_vec(&k.inertia, &k.omega);
            if let Some(c) = &body.com {
                let c = self.vec3(c)?;
                let cl = self.cross(&c, &l);
                h = self.add3(&h, &cl);
            }
            own.push((l, h));
        }
        let alone: Vec<usize> = (0..model.bodies.len()).collect();
        let Some(wrenches) = self.link_wrenches(&own, &alone)? else {
            return Ok(None);
        };
        let p = self.project(&wrenches, motion)?;
        let n = self.model.n();
        let mut pairs = Vec::with_capacity(n);
        for (i, &t) in p.iter().enumerate() {
            let mut row = self.g.zero();
            for (k, &mik) in ne.mass[i].iter().enumerate() {
                let u = self.g.var(Var::Rate(k));
                let x = self.g.mul(mik, u);
                row = self.g.add(row, x);
            }
            pairs.push(((), t, row));
        }
        if identity::agree(&self.g, &pairs, POINTS).is_err() {
            return Ok(None);
        }
        Ok(Some(p))
    }

    /// Per joint, the sum over the subtree it carries of the bodies' `own` (force, moment)
    /// pairs (each about its body frame's origin, its axes), about the joint's point in its
    /// frame's axes: carried inwards through each child's frame as seen from its parent's.
    /// `None` where a frame is not written from its parent's.
    /// Each joint's wrench (its frame's axes, about its point): each body's own (`own`, in its
    /// frame) and those carried from the joints below, a welded body's with its cluster's
    /// root (`root`: one hop from the root's frame to each joint below the cluster, and a
    /// welded joint's wrench zero: it moves nothing).
    fn link_wrenches(
        &mut self,
        own: &[(V3, V3)],
        root: &[usize],
    ) -> Result<Option<Vec<[Id; 6]>>, Error> {
        let model = self.model;
        let welded = |j: usize| root[model.joints[j].child] != model.joints[j].child;
        // A pair in frame `to`'s axes about its origin, seen from frame `from`.
        let carry = |b: &mut Self, from: usize, to: usize, (f, m): (V3, V3)| {
            let Some((r, o)) = b.relative(from, to)? else {
                return Ok::<_, Error>(None);
            };
            let f = b.mat_vec(&r, &f);
            let m = b.mat_vec(&r, &m);
            let of = b.cross(&o, &f);
            Ok(Some((f, b.add3(&m, &of))))
        };
        let mut carried: Vec<Option<(V3, V3)>> = vec![None; model.joints.len()];
        for &j in root_first(model).iter().rev() {
            let child = model.joints[j].child;
            if welded(j) {
                continue;
            }
            let (mut f, mut m) = own[child];
            for (k, below) in model.joints.iter().enumerate() {
                if welded(k) || below.parent.map(|p| root[p]) != Some(child) {
                    continue;
                }
                let (Some(w), to) = (carried[k], model.bodies[below.child].frame) else {
                    return Ok(None);
                };
                let Some((fk, mk)) = carry(self, model.bodies[child].frame, to, w)? else {
                    return Ok(None);
                };
                f = self.add3(&f, &fk);
                m = self.add3(&m, &mk);
            }
            carried[j] = Some((f, m));
        }
        let mut wrenches: Vec<[Id; 6]> = Vec::with_capacity(model.joints.len());
        for (j, joint) in model.joints.iter().enumerate() {
            if welded(j) {
                let z = self.g.zero();
                wrenches.push([z; 6]);
                continue;
            }
            let Some(w) = carried[j] else {
                return Ok(None);
            };
            let Some((f, m)) = carry(self, joint.at, model.bodies[joint.child].frame, w)? else {
                return Ok(None);
            };
            wrenches.push([m[0], m[1], m[2], f[0], f[1], f[2]]);
        }
        Ok(Some(wrenches))
    }

    /// Each joint's wrench (moment, force; its frame's axes, about its point) projected on its
    /// motion: the generalized forces, kept where they equal the rows' `M u̇ + C + G` by the
    /// exact identity test.
    fn project_and_prove(
        &mut self,
        wrenches: &[[Id; 6]],
        ne: &Rows,
        motion: &JointMotion,
    ) -> Result<Option<Vec<Id>>, Error> {
        let n = self.model.n();
        let tau = self.project(wrenches, motion)?;
        // Proved against the rows: M u̇ + C + G.
        let mut pairs = Vec::with_capacity(n);
        for (i, &t) in tau.iter().enumerate() {
            let row = self.mass_times_accel_plus_bias(ne, i);
            pairs.push(((), t, row));
        }
        // A welded cluster's centre divides by its mass (a constant): then the test of
        // rational functions.
        let roots: Vec<Id> = pairs.iter().flat_map(|&(_, a, b)| [a, b]).collect();
        let agreed = match self.g.is_rational_or_algebraic(&roots) {
            false => identity::agree(&self.g, &pairs, POINTS).is_ok(),
            true => identity::agree_rational_within(&self.g, &pairs, 1e-30).is_ok(),
        };
        if !agreed {
            return Ok(None);
        }
        Ok(Some(tau))
    }

    /// Each joint's wrench projected on its motion: `τ_i = Σ_r (coefficient of u_i in the
    /// joint's relative twist r) · wrench_r`.
    fn project(&mut self, wrenches: &[[Id; 6]], motion: &JointMotion) -> Result<Vec<Id>, Error> {
        let n = self.model.n();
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
        Ok(tau)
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
