//! Bodies welded together (a fixed joint: the child does not move relative to its parent) as
//! one body for the recursions, as Pinocchio merges them when it loads a URDF: each cluster's
//! mass, centre and inertia summed once in its root body's frame — parameter-only sums that
//! the generated code computes when the model is built — so that a legged robot's shells,
//! cameras and feet (ANYmal's 65 welded links) cost nothing per call. The recursions that take
//! them are proved against the rows, which keep every body: the merge is checked with them.

use super::joints::JointMotion;
use super::*;

/// The recursions' bodies (see [`Builder::welded`]).
pub(super) struct Welded {
    /// Per body, what the recursions take of it.
    pub part: Vec<Part>,
    /// Per body, the body it is merged into (itself where it is not).
    pub root: Vec<usize>,
}

impl Welded {
    /// Every one of `bodies` on its own.
    pub(super) fn alone(bodies: usize) -> Welded {
        Welded {
            part: vec![Part::Alone; bodies],
            root: (0..bodies).collect(),
        }
    }
}

/// A body as the recursions take it.
#[derive(Clone, Copy)]
pub(super) enum Part {
    /// On its own (its `Kin`).
    Alone,
    /// Merged into its cluster's root: nothing of its own.
    Merged,
    /// A cluster's root, with the cluster's mass, first moment `Σ m x` and inertia about the
    /// root frame's origin (its axes), all constants: no division by the mass.
    Cluster { mass: Id, first: V3, inertia: M3 },
}

impl Builder<'_> {
    /// Per body, what the recursions take: a cluster of bodies welded to a root (constant
    /// relative poses) as one, its mass, first moment and inertia about the root frame's
    /// origin; a body stays alone where its frame is not written from its root's (a model
    /// file's frame from the ground: no constant relative pose to read) or a rotor spins in it.
    pub(super) fn welded(&mut self, kin: &[Kin], motion: &JointMotion) -> Result<Welded, Error> {
        let model = self.model;
        let n = model.n();
        let welded_joint = |j: usize| {
            model.joints[j].parent.is_some()
                && (0..6).all(|r| (0..n).all(|i| motion.integer(6 * j + r, i) == Some(0)))
        };
        // Each body's cluster root: up through welded joints to a moving (or ground) one.
        let mut root: Vec<usize> = (0..model.bodies.len()).collect();
        for b in 0..model.bodies.len() {
            let mut at = b;
            for _ in 0..=model.joints.len() {
                let Some(j) = model.joints.iter().position(|j| j.child == at) else {
                    break;
                };
                match model.joints[j].parent {
                    Some(p) if welded_joint(j) => at = p,
                    _ => break,
                }
            }
            root[b] = at;
        }
        let mut part = vec![Part::Alone; model.bodies.len()];
        let mut into: Vec<usize> = (0..model.bodies.len()).collect();
        for r in 0..model.bodies.len() {
            if kin[r].spin.is_some() {
                continue;
            }
            let mut merged = Vec::new();
            // The root's own: mass, first moment and inertia about its frame's origin.
            let (mut mass, mut first, mut inertia) = self.moments_about_origin(&kin[r], None)?;
            for b in (0..model.bodies.len()).filter(|&b| b != r && root[b] == r) {
                let Some(pose) = self.relative(model.bodies[r].frame, model.bodies[b].frame)?
                else {
                    continue;
                };
                if kin[b].spin.is_some() {
                    continue;
                }
                let (m, h, j) = self.moments_about_origin(&kin[b], Some(pose))?;
                mass = self.g.add(mass, m);
                first = self.add3(&first, &h);
                for a in 0..3 {
                    for c in 0..3 {
                        inertia[a][c] = self.g.add(inertia[a][c], j[a][c]);
                    }
                }
                merged.push(b);
            }
            if merged.is_empty() {
                continue;
            }
            part[r] = Part::Cluster {
                mass,
                first,
                inertia,
            };
            for b in merged {
                part[b] = Part::Merged;
                into[b] = r;
            }
        }
        Ok(Welded { part, root: into })
    }

    /// A body's mass, first moment `m x` and inertia about an origin, in its axes: its own
    /// frame's (`at` None) or a frame it is seen from by `(R, o)`: `x = o + R c`,
    /// `J = R I Rᵀ + m (|x|² 1 − x xᵀ)`.
    fn moments_about_origin(
        &mut self,
        k: &Kin,
        at: Option<(M3, V3)>,
    ) -> Result<(Id, V3, M3), Error> {
        let (x, rot_i) = match at {
            None => (k.centre, k.inertia),
            Some((rot, o)) => {
                let rc = self.mat_vec(&rot, &k.centre);
                let ri = self.mat_mul(&rot, &k.inertia);
                let i: M3 =
                    std::array::from_fn(|a| std::array::from_fn(|c| self.g.dot(&ri[a], &rot[c])));
                (self.add3(&o, &rc), i)
            }
        };
        let first = self.scale3(k.mass, &x);
        let xx = self.g.dot(&x, &x);
        let mut j = rot_i;
        for a in 0..3 {
            for c in 0..3 {
                let mut t = self.g.mul(x[a], x[c]);
                t = self.g.neg(t);
                if a == c {
                    t = self.g.add(t, xx);
                }
                let mt = self.g.mul(k.mass, t);
                j[a][c] = self.g.add(rot_i[a][c], mt);
            }
        }
        Ok((k.mass, first, j))
    }

    /// A cluster's inertial wrench about its root frame's origin, the frame's axes: `f = m a_O
    /// + α × h + ω × (ω × h)`, `n = J α + ω × J ω + h × a_O` with `a_O` the origin's
    /// acceleration less gravity `g` (its axes), `h` the first moment, `J` the inertia there.
    pub(super) fn cluster_wrench(
        &mut self,
        pose: &Pose,
        (mass, first, inertia): (Id, V3, M3),
        g_local: &V3,
    ) -> (V3, V3) {
        let a = self.sub3(&pose.a, g_local);
        let ma = self.scale3(mass, &a);
        let ah = self.cross(&pose.al, &first);
        let wh = self.cross(&pose.w, &first);
        let wwh = self.cross(&pose.w, &wh);
        let f = self.add3(&ma, &ah);
        let f = self.add3(&f, &wwh);
        let ja = self.mat_vec(&inertia, &pose.al);
        let jw = self.mat_vec(&inertia, &pose.w);
        let wjw = self.cross(&pose.w, &jw);
        let ha = self.cross(&first, &a);
        let n = self.add3(&ja, &wjw);
        (f, self.add3(&n, &ha))
    }

    /// A cluster's spatial inertia in ground axes about the point `point`, its root frame at
    /// `pose`: `[[R J Rᵀ, [R h]×], [[R h]×ᵀ, m 1]]` about the frame's origin, shifted.
    pub(super) fn cluster_inertia(
        &mut self,
        pose: &Pose,
        (mass, first, inertia): (Id, V3, M3),
        point: &V3,
    ) -> [[Id; 6]; 6] {
        let zero = self.g.zero();
        let r = pose.r;
        let rj = self.mat_mul(&r, &inertia);
        let h = self.mat_vec(&r, &first);
        let mut out = [[zero; 6]; 6];
        for i in 0..3 {
            for j in i..3 {
                let x = self.g.dot(&rj[i], &r[j]);
                out[i][j] = x;
                out[j][i] = x;
            }
            out[3 + i][3 + i] = mass;
        }
        // [h]× in the upper right (the spatial inertia's m [c]×), its transpose below.
        for i in 0..3 {
            let (j, l) = ((i + 1) % 3, (i + 2) % 3);
            let neg = self.g.neg(h[l]);
            for (row, col, x) in [(i, j, neg), (i, l, h[j])] {
                out[row][3 + col] = x;
                out[3 + col][row] = x;
            }
        }
        let lever = self.sub3(&pose.o, point);
        self.shift_inertia(&out, &lever)
    }
}
