//! The articulated-body algorithm in link frames (Featherstone's own coordinates): each body's
//! quantities in its frame's axes about its origin, carried between a body and its parent
//! through the factors that place one frame in the other (`Builder::hops`). Against the
//! ground-axes form (`aba.rs`) no body's inertia is turned into the ground's axes — it is a
//! constant, hoisted — and a joint's axis is a constant of its frame; what it pays instead is
//! carrying each articulated inertia through its joint's turn and offset. Both are built and
//! the one of fewer operations is kept; both are proved by the same test.

use super::aba::{Pivot, I6, S6};
use super::joints::{root_first, JointMotion};
use super::welded::Part;
use super::*;

impl Builder<'_> {
    /// The articulated-body algorithm in link frames: outwards each body's velocity `v` (its
    /// frame's twist, own axes), its axis `s` (the joint's twist per unit speed, carried from
    /// the joint's frame into the body's), velocity-product acceleration `c = v × s u` and
    /// bias force `v ×* I v` with the constant spatial inertia `I`; inwards `U = Iᴬ s`,
    /// `D = sᵀ U`, `Iᵃ = Iᴬ − U Uᵀ / D`, `pᵃ = pᴬ + Iᵃ c + U (Q − sᵀ pᴬ) / D`, carried into the
    /// parent's frame factor by factor; outwards again `u̇ = (Q − sᵀ pᴬ − Uᵀ a₁) / D` from
    /// the ground's `−g` in the root's axes. `None` where a frame is not written from its
    /// parent's or the joints are not one speed each (see `joint_speeds`), or where the
    /// result is not proved.
    pub(super) fn link_articulated_body(
        &mut self,
        kin: &[Kin],
        frames: &[Pose],
        gravity: &V3,
        ne: &Rows,
        motion: &JointMotion,
        inverse: Option<&[Id]>,
    ) -> Result<Option<(Vec<Id>, Agreement)>, Error> {
        let model = self.model;
        let n = model.n();
        let free = self.free_root();
        let Some(speed_of) = self.joint_speeds(motion, free) else {
            return Ok(None);
        };
        let root = &motion.welded.root;
        let welded = |j: usize| root[model.joints[j].child] != model.joints[j].child;
        let order = root_first(model);
        let zero = self.g.zero();
        let joints = model.joints.len();
        let bodies = model.bodies.len();
        let mut inertia: Vec<I6> = vec![[[zero; 6]; 6]; bodies];
        let mut bias_force: Vec<S6> = vec![[zero; 6]; bodies];
        let mut axis: Vec<Option<(usize, S6)>> = vec![None; joints];
        let mut bias_accel: Vec<S6> = vec![[zero; 6]; joints];
        // Each joint's factors from its parent's frame (a welded cluster's root's) to its
        // child's; a free root's motion subspace in its child's frame.
        let mut up: Vec<Vec<Hop>> = vec![Vec::new(); joints];
        let mut free_cols: Option<[S6; 6]> = None;
        for &j in &order {
            if welded(j) {
                continue;
            }
            let joint = &model.joints[j];
            let c = joint.child;
            let fc = model.bodies[c].frame;
            if let Some(p) = joint.parent {
                let Some(h) = self.hops(model.bodies[root[p]].frame, fc)? else {
                    return Ok(None);
                };
                up[j] = h;
            }
            let pose = frames[fc];
            let v: S6 = [
                pose.w[0], pose.w[1], pose.w[2], pose.v[0], pose.v[1], pose.v[2],
            ];
            // The joint's twists are in its frame's axes about its origin: into the body's.
            let Some(to_body) = self.hops(joint.at, fc)? else {
                return Ok(None);
            };
            if free.is_some_and(|(fj, _)| fj == j) {
                let one = self.g.int(1);
                let cols: [S6; 6] = std::array::from_fn(|k| {
                    let mut e = [zero; 6];
                    // Speeds v_x, v_y, v_z, then ω_x, ω_y, ω_z.
                    e[if k < 3 { 3 + k } else { k - 3 }] = one;
                    e
                });
                free_cols = Some(cols.map(|e| self.motion_in(&e, &to_body)));
            }
            if let Some((i, k)) = speed_of[j] {
                let twist: S6 = std::array::from_fn(|r| self.g.int(k[r]));
                let s = self.motion_in(&twist, &to_body);
                let u = self.g.var(Var::Rate(i));
                let su = s.map(|x| self.g.mul(u, x));
                bias_accel[j] = self.motion_cross(&v, &su);
                axis[j] = Some((i, s));
            }
            let own = match welded_part(&motion.welded.part[c]) {
                None => continue,
                Some(None) => {
                    let id = self.identity();
                    self.spatial_inertia(&kin[c], &id, &kin[c].centre)
                }
                Some(Some(cluster)) => {
                    let mut local = pose;
                    local.r = self.identity();
                    local.o = self.zeros();
                    let origin = self.zeros();
                    self.cluster_inertia(&local, cluster, &origin)
                }
            };
            inertia[c] = own;
            let h = self.mat6_vec(&own, &v);
            bias_force[c] = self.force_cross(&v, &h);
        }
        // Inwards: articulated inertias and bias forces, each carried into its parent's frame.
        let mut pivots: Vec<Option<Pivot>> = vec![None; joints];
        for &j in order.iter().rev() {
            if welded(j) {
                continue;
            }
            let joint = &model.joints[j];
            let c = joint.child;
            let (ic, pc) = (inertia[c], bias_force[c]);
            let (up_i, up_p) = match axis[j] {
                None => (ic, pc),
                Some((i, s)) => {
                    let (ia, pa, pivot) =
                        self.project_articulated(&ic, &pc, &s, &bias_accel[j], ne.forces[i])?;
                    pivots[j] = Some(pivot);
                    (ia, pa)
                }
            };
            if let Some(p) = joint.parent {
                let p = root[p];
                let up_i = self.inertia_out(up_i, &up[j]);
                let up_p = self.force_out(up_p, &up[j]);
                self.add_articulated(&mut inertia[p], &mut bias_force[p], &up_i, &up_p);
            }
        }
        // Outwards again: accelerations, from the ground's `−g` (gravity as a lift) in each
        // root body's axes.
        let mut accel: Vec<S6> = vec![[zero; 6]; bodies];
        let mut udot: Vec<Id> = vec![zero; n];
        for &j in &order {
            if welded(j) {
                continue;
            }
            let joint = &model.joints[j];
            let c = joint.child;
            let parent = match joint.parent {
                Some(p) => self.motion_in(&accel[root[p]], &up[j]),
                None => {
                    let r = frames[model.bodies[c].frame].r;
                    let lift: V3 = gravity.map(|x| self.g.neg(x));
                    let l = self.mat_t_vec(&r, &lift);
                    [zero, zero, zero, l[0], l[1], l[2]]
                }
            };
            let a1: S6 = std::array::from_fn(|r| self.g.add(parent[r], bias_accel[j][r]));
            if let (Some((fj, first)), Some(cols)) = (free, free_cols) {
                if fj == j {
                    let (ia, pa) = (inertia[c], bias_force[c]);
                    let forces = &ne.forces[first..first + 6];
                    let (a, rates) = self.free_root_accel(&cols, &ia, &pa, &a1, forces)?;
                    udot[first..first + 6].copy_from_slice(&rates);
                    accel[c] = a;
                    continue;
                }
            }
            accel[c] = self.joint_accel(axis[j], pivots[j], &a1, &mut udot);
        }
        self.prove_forward(udot, ne, inverse)
    }

    /// A motion `(ω, v)` in the outer frame's axes about its origin, in the inner frame's
    /// (the factors `hops`, outermost first): a turn `R` takes `(Rᵀ ω, Rᵀ v)`, a shift `t`
    /// moves the point, `(ω, v + ω × t)`.
    pub(super) fn motion_in(&mut self, m: &S6, hops: &[Hop]) -> S6 {
        let mut m = *m;
        for h in hops {
            m = match h {
                Hop::Turn { r, .. } => {
                    let w = self.mat_t_vec(r, &[m[0], m[1], m[2]]);
                    let v = self.mat_t_vec(r, &[m[3], m[4], m[5]]);
                    [w[0], w[1], w[2], v[0], v[1], v[2]]
                }
                Hop::Shift(t) => self.shift_motion(&m, t),
            };
        }
        m
    }

    /// A force `(n, f)` in the inner frame's axes about its origin, in the outer frame's:
    /// through the factors innermost first, a turn `(R n, R f)`, a shift `(n + t × f, f)`.
    fn force_out(&mut self, x: S6, hops: &[Hop]) -> S6 {
        let mut x = x;
        for h in hops.iter().rev() {
            x = match h {
                Hop::Turn { r, .. } => {
                    let n = self.mat_vec(r, &[x[0], x[1], x[2]]);
                    let f = self.mat_vec(r, &[x[3], x[4], x[5]]);
                    [n[0], n[1], n[2], f[0], f[1], f[2]]
                }
                Hop::Shift(t) => self.shift_force(&x, t),
            };
        }
        x
    }

    /// A spatial inertia in the inner frame's axes about its origin, in the outer frame's:
    /// each block turned (`R A Rᵀ`), then moved by each shift (`shift_inertia`).
    fn inertia_out(&mut self, m: I6, hops: &[Hop]) -> I6 {
        let mut m = m;
        for h in hops.iter().rev() {
            m = match h {
                Hop::Turn {
                    spin: Some((axis, s, c)),
                    ..
                } => self.spin_inertia(&m, *axis, *s, *c),
                Hop::Turn { r, spin: None } => self.turn_inertia(&m, r),
                Hop::Shift(t) => self.shift_inertia(&m, t),
            };
        }
        m
    }

    /// `[[R A Rᵀ, R B Rᵀ], [R Bᵀ Rᵀ, R C Rᵀ]]` of a symmetric `[[A, B], [Bᵀ, C]]` (the
    /// graph folds a one-axis turn's zeros and ones).
    fn turn_inertia(&mut self, m: &I6, r: &M3) -> I6 {
        let block = |i0: usize, j0: usize| -> M3 {
            std::array::from_fn(|i| std::array::from_fn(|j| m[i0 + i][j0 + j]))
        };
        let (a, b, c) = (block(0, 0), block(0, 3), block(3, 3));
        let turned = |s: &mut Self, x: &M3, symmetric: bool| -> M3 {
            // R X, then (R X) Rᵀ: entry (i, j) is row i of R X dotted with row j of R.
            let rx = s.mat_mul(r, x);
            let mut out = [[s.g.zero(); 3]; 3];
            for i in 0..3 {
                let from = if symmetric { i } else { 0 };
                for j in from..3 {
                    out[i][j] = s.g.dot(&rx[i], &r[j]);
                    if symmetric {
                        out[j][i] = out[i][j];
                    }
                }
            }
            out
        };
        let (a, b, c) = (
            turned(self, &a, true),
            turned(self, &b, false),
            turned(self, &c, true),
        );
        let mut out = *m;
        for i in 0..3 {
            for j in 0..3 {
                out[i][j] = a[i][j];
                out[i][3 + j] = b[i][j];
                out[3 + j][i] = b[i][j];
                out[3 + i][3 + j] = c[i][j];
            }
        }
        out
    }
}

/// The double angle of a turn by `(s, c)`: `(cos 2θ / 2, sin 2θ / 2, cos 2θ, sin 2θ, ½)`.
struct Double {
    c: Id,
    s: Id,
    c2: Id,
    s2: Id,
    half: Id,
}

impl Builder<'_> {
    /// [`Builder::turn_inertia`] for a turn about frame axis `axis` by `(s, c)`: in the plane
    /// it turns, a symmetric 2 × 2 block by the double angle (`X'_ii = p + t`, `X'_jj = p − t`,
    /// `X'_ij = h sin 2θ / 2 + X_ij cos 2θ` with `p` the half sum, `h` the difference and
    /// `t = h cos 2θ / 2 − X_ij sin 2θ`: 12 operations where the products take 21), a
    /// general block's antisymmetric part unchanged, the entries off the plane as vectors.
    fn spin_inertia(&mut self, m: &I6, axis: usize, s: Id, c: Id) -> I6 {
        let (i, j) = super::kinematics::plane(axis);
        let half = self
            .g
            .num(Rational::new(1, 2).expect("a nonzero denominator"));
        let cc = self.g.mul(c, c);
        let dc = self.g.sub(cc, half);
        let ds = self.g.mul(c, s);
        let d = Double {
            c: dc,
            s: ds,
            c2: self.g.add(dc, dc),
            s2: self.g.add(ds, ds),
            half,
        };
        let mut out = *m;
        // The blocks A (0, 0), C (3, 3) symmetric; B (0, 3) general, Bᵀ below.
        for (r0, c0) in [(0, 0), (3, 3), (0, 3)] {
            let x = |a: usize, b: usize| m[r0 + a][c0 + b];
            let k = 3 - i - j;
            let (ii, jj, ij, ji) =
                self.spin_plane(&d, [x(i, i), x(j, j), x(i, j), x(j, i)], r0 == c0);
            // Off the plane: column k and row k turn as vectors.
            let (ik, jk) = self.spin_vector(s, c, x(i, k), x(j, k));
            let (ki, kj) = self.spin_vector(s, c, x(k, i), x(k, j));
            let set = |out: &mut I6, a: usize, b: usize, v: Id| {
                out[r0 + a][c0 + b] = v;
                out[c0 + b][r0 + a] = v;
            };
            set(&mut out, i, i, ii);
            set(&mut out, j, j, jj);
            set(&mut out, i, j, ij);
            set(&mut out, j, i, ji);
            set(&mut out, i, k, ik);
            set(&mut out, j, k, jk);
            set(&mut out, k, i, ki);
            set(&mut out, k, j, kj);
        }
        out
    }

    /// The turned plane block `(X'_ii, X'_jj, X'_ij, X'_ji)` of `[X_ii, X_jj, X_ij, X_ji]`
    /// (`symmetric`: `X_ij = X_ji`).
    fn spin_plane(&mut self, d: &Double, x: [Id; 4], symmetric: bool) -> (Id, Id, Id, Id) {
        let [xii, xjj, xij, xji] = x;
        let h = self.g.sub(xii, xjj);
        let sum = self.g.add(xii, xjj);
        let p = self.g.mul(d.half, sum);
        // σ2 = X_ij + X_ji (twice the symmetric part), α = (X_ij − X_ji) / 2.
        let (sigma2, alpha) = match symmetric {
            true => (self.g.add(xij, xij), self.g.zero()),
            false => {
                let a2 = self.g.sub(xij, xji);
                (self.g.add(xij, xji), self.g.mul(d.half, a2))
            }
        };
        let hc = self.g.mul(h, d.c);
        let ss = match symmetric {
            true => self.g.mul(xij, d.s2),
            false => self.g.mul(sigma2, d.s),
        };
        let t = self.g.sub(hc, ss);
        let hs = self.g.mul(h, d.s);
        let sc = match symmetric {
            true => self.g.mul(xij, d.c2),
            false => self.g.mul(sigma2, d.c),
        };
        let off = self.g.add(hs, sc);
        let ii = self.g.add(p, t);
        let jj = self.g.sub(p, t);
        let ij = self.g.add(off, alpha);
        let ji = self.g.sub(off, alpha);
        (ii, jj, ij, ji)
    }

    /// `(c a − s b, s a + c b)`: a vector's two components in the turned plane.
    fn spin_vector(&mut self, s: Id, c: Id, a: Id, b: Id) -> (Id, Id) {
        let ca = self.g.mul(c, a);
        let sb = self.g.mul(s, b);
        let sa = self.g.mul(s, a);
        let cb = self.g.mul(c, b);
        (self.g.sub(ca, sb), self.g.add(sa, cb))
    }
}

/// A body's part in its welded cluster: `None` merged into another (no inertia of its own),
/// `Some(None)` alone, `Some(Some(..))` a cluster's root with the cluster's mass, first moment
/// and inertia about its frame's origin.
fn welded_part(part: &Part) -> Option<Option<(Id, V3, M3)>> {
    match *part {
        Part::Merged => None,
        Part::Alone => Some(None),
        Part::Cluster {
            mass,
            first,
            inertia,
        } => Some(Some((mass, first, inertia))),
    }
}
