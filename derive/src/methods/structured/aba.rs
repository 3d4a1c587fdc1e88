//! The articulated-body algorithm (forward dynamics) on the joints' tree, in ground axes about
//! each joint's origin, proved to satisfy the rows `M u̇ + C + G = Q` by the exact identity
//! test of rational functions before it is used.

use super::joints::{root_first, JointMotion};
use super::welded::Part;
use super::*;
/// The articulated-body algorithm's proof may pass unequal functions with at most this chance
/// (as many random points as its degree bound takes).
const CHANCE: f64 = 1e-30;

/// A spatial vector in ground axes about the ground's origin: `(ω, v)` of a motion (`v` the
/// velocity of the body's point at the origin), `(n, f)` of a force (`n` the moment about it).
pub(super) type S6 = [Id; 6];
/// A spatial inertia in the same coordinates (symmetric: `[r][c]` and `[c][r]` are one node).
pub(super) type I6 = [[Id; 6]; 6];
/// A joint's pivot for the outward pass: `(U, 1/D, u)`.
pub(super) type Pivot = (S6, Id, Id);
/// Each joint's one speed and its twist per unit speed (constant integers), if it moves.
pub(super) type Speeds = Vec<Option<(usize, [i64; 6])>>;

impl Builder<'_> {
    /// The articulated-body algorithm (Featherstone) on the joints' tree, in ground axes, each
    /// body's quantities about its joint's origin: no rotations between bodies, only the shift
    /// by the lever `r` from the parent's joint to the child's (`Tᵀ Iᴬ T`, `n + r × f`,
    /// `v + ω × r`). About the ground's origin instead, a light link far out carries inertia
    /// terms `m |p|²` many times its own and the pivots lose digits to their cancellation
    /// (TIAGo's forward dynamics: 2·10⁻¹⁰ against Pinocchio). Outwards the joints' axes `s`, the bodies'
    /// velocities `V = V_parent + s u` and velocity-product accelerations `c = V_parent × s u`;
    /// inwards the articulated inertias `Iᴬ` and bias forces `pᴬ = V ×* I V + Σ children`,
    /// with `U = Iᴬ s`, `D = sᵀ U`, `u = Q − sᵀ pᴬ`; outwards again
    /// `u̇ = (u − Uᵀ (a_parent + c)) / D` from the base's acceleration `−g`. For a tree in
    /// which each joint moves by at most one speed, along a constant axis of its frame, and
    /// each speed moves one joint (no mimic joints); proved to satisfy the rows
    /// `M u̇ + C + G = Q` by the exact identity test of rational functions (through `inverse`,
    /// the recursive inverse dynamics proved equal to the rows, where there is one).
    pub(super) fn articulated_body(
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
        // A free root joint moves by its six speeds (see `free_root`); its motion subspace is
        // its axes (the frames are at the instant: see `Builder::free_motion`).
        let free = self.free_root();
        let welded = &motion.welded;
        let Some(speed_of) = self.joint_speeds(motion, free) else {
            return Ok(None);
        };
        let order = root_first(model);
        let zero = self.g.zero();
        let bodies = model.bodies.len();
        let mut vel: Vec<S6> = vec![[zero; 6]; bodies];
        let mut inertia: Vec<I6> = vec![[[zero; 6]; 6]; bodies];
        let mut bias_force: Vec<S6> = vec![[zero; 6]; bodies];
        let mut axis: Vec<Option<(usize, S6)>> = vec![None; model.joints.len()];
        let mut bias_accel: Vec<S6> = vec![[zero; 6]; model.joints.len()];
        // Each body's reference point (its joint's origin) and each joint's lever from its
        // parent's point (the ground's origin for a root joint).
        let mut point: Vec<V3> = vec![[zero; 3]; bodies];
        let mut lever: Vec<V3> = vec![[zero; 3]; model.joints.len()];
        // Outwards: velocities, axes, the bodies' inertias and velocity-product forces.
        for &j in &order {
            let joint = &model.joints[j];
            let at = frames[joint.at];
            let from = joint.parent.map_or([zero; 3], |p| point[p]);
            lever[j] = self.sub3(&at.o, &from);
            let parent = match joint.parent {
                Some(p) => self.shift_motion(&vel[p], &lever[j]),
                None => [zero; 6],
            };
            let mut v = parent;
            if let Some(c) = free.filter(|&(fj, _)| fj == j).map(|(_, c)| c) {
                // The base's twist about its origin: `(R ω_b, R v_b)`, no velocity product
                // (its axes turn with it: `V × V = 0`).
                let cols = self.free_columns(&at.r);
                for (k, s) in cols.iter().enumerate() {
                    let u = self.g.var(Var::Rate(c + k));
                    for r in 0..6 {
                        let su = self.g.mul(u, s[r]);
                        v[r] = self.g.add(v[r], su);
                    }
                }
            }
            if let Some((i, k)) = speed_of[j] {
                let kw: V3 = std::array::from_fn(|r| self.g.int(k[r]));
                let kv: V3 = std::array::from_fn(|r| self.g.int(k[3 + r]));
                let a = self.mat_vec(&at.r, &kw);
                let b = self.mat_vec(&at.r, &kv);
                let s = [a[0], a[1], a[2], b[0], b[1], b[2]];
                let u = self.g.var(Var::Rate(i));
                let su = s.map(|x| self.g.mul(u, x));
                v = std::array::from_fn(|r| self.g.add(parent[r], su[r]));
                bias_accel[j] = self.motion_cross(&parent, &su);
                axis[j] = Some((i, s));
            }
            let c = joint.child;
            vel[c] = v;
            point[c] = at.o;
            let pose = frames[model.bodies[c].frame];
            let own = match welded.part[c] {
                Part::Merged => None,
                Part::Alone => {
                    let centre = self.sub3(&kin[c].p, &at.o);
                    Some(self.spatial_inertia(&kin[c], &pose.r, &centre))
                }
                Part::Cluster {
                    mass,
                    first,
                    inertia,
                } => Some(self.cluster_inertia(&pose, (mass, first, inertia), &at.o)),
            };
            if let Some(i) = own {
                inertia[c] = i;
                let h = self.mat6_vec(&inertia[c], &v);
                bias_force[c] = self.force_cross(&v, &h);
            }
        }
        // Inwards: articulated inertias and bias forces.
        let mut pivots: Vec<Option<Pivot>> = vec![None; model.joints.len()];
        for &j in order.iter().rev() {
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
                let up_i = self.shift_inertia(&up_i, &lever[j]);
                let up_p = self.shift_force(&up_p, &lever[j]);
                self.add_articulated(&mut inertia[p], &mut bias_force[p], &up_i, &up_p);
            }
        }
        // The free root's articulated inertia and bias, before the outward pass.
        let root = free.map(|(fj, _)| {
            let c = model.joints[fj].child;
            (inertia[c], bias_force[c])
        });
        // Outwards again: accelerations, from the base's `−g` (gravity as a lift).
        let base: S6 = std::array::from_fn(|r| {
            if r < 3 {
                zero
            } else {
                self.g.neg(gravity[r - 3])
            }
        });
        let mut accel: Vec<S6> = vec![[zero; 6]; bodies];
        let mut udot: Vec<Id> = vec![zero; n];
        for &j in &order {
            let joint = &model.joints[j];
            let parent = joint.parent.map_or(base, |p| accel[p]);
            let parent = self.shift_motion(&parent, &lever[j]);
            let a1: S6 = std::array::from_fn(|r| self.g.add(parent[r], bias_accel[j][r]));
            if let (Some((fj, c)), Some((ia, pa))) = (free, root) {
                if fj == j {
                    let at = frames[joint.at];
                    let cols = self.free_columns(&at.r);
                    let (a, rates) =
                        self.free_root_accel(&cols, &ia, &pa, &a1, &ne.forces[c..c + 6])?;
                    udot[c..c + 6].copy_from_slice(&rates);
                    accel[joint.child] = a;
                    continue;
                }
            }
            accel[joint.child] = self.joint_accel(axis[j], pivots[j], &a1, &mut udot);
        }
        self.prove_forward(udot, ne, inverse)
    }

    /// A joint's step of the last outward pass: `u̇ = (u − Uᵀ a₁) / D` and the child's
    /// acceleration `a₁ + s u̇`; `a₁` itself where the joint moves by no speed of its own.
    pub(super) fn joint_accel(
        &mut self,
        axis: Option<(usize, S6)>,
        pivot: Option<Pivot>,
        a1: &S6,
        udot: &mut [Id],
    ) -> S6 {
        let (Some((i, s)), Some((u_vec, d_inv, uu))) = (axis, pivot) else {
            return *a1;
        };
        let ua = self.g.dot(&u_vec, a1);
        let num = self.g.sub(uu, ua);
        let qdd = self.g.mul(d_inv, num);
        udot[i] = qdd;
        std::array::from_fn(|r| {
            let x = self.g.mul(qdd, s[r]);
            self.g.add(a1[r], x)
        })
    }

    /// A child's articulated inertia and bias force, already in its parent's coordinates,
    /// added to the parent's.
    pub(super) fn add_articulated(
        &mut self,
        inertia: &mut I6,
        bias: &mut S6,
        up_i: &I6,
        up_p: &S6,
    ) {
        for r in 0..6 {
            for cc in r..6 {
                let x = self.g.add(inertia[r][cc], up_i[r][cc]);
                inertia[r][cc] = x;
                inertia[cc][r] = x;
            }
            bias[r] = self.g.add(bias[r], up_p[r]);
        }
    }

    /// One joint's step of the inward pass: the articulated inertia `ic` and bias `pc` of its
    /// child, projected across its axis `s` (velocity-product acceleration `c`, generalized
    /// force `q`): `U = Iᴬ s`, `D = sᵀ U`, `u = q − sᵀ pᴬ`, `Iᵃ = Iᴬ − U Uᵀ / D`,
    /// `pᵃ = pᴬ + Iᵃ c + U u / D`; with `(U, 1/D, u)` for the outward pass.
    pub(super) fn project_articulated(
        &mut self,
        ic: &I6,
        pc: &S6,
        s: &S6,
        c: &S6,
        q: Id,
    ) -> Result<(I6, S6, Pivot), Error> {
        let u_vec = self.mat6_vec(ic, s);
        let d = self.g.dot(s, &u_vec);
        let d_inv = self.g.inv(d)?;
        let sp = self.g.dot(s, pc);
        let uu = self.g.sub(q, sp);
        let scaled = u_vec.map(|x| self.g.mul(d_inv, x));
        let mut ia = *ic;
        for r in 0..6 {
            for cc in r..6 {
                let t = self.g.mul(u_vec[r], scaled[cc]);
                let x = self.g.sub(ic[r][cc], t);
                ia[r][cc] = x;
                ia[cc][r] = x;
            }
        }
        // `Iᵃ s = 0` and `sᵀ pᵃ = q` hold exactly; where `s` is ±e_k (an axis along one of the
        // frame's own, as in link frames) that makes row and column k of `Iᵃ` zero and
        // `pᵃ_k = ±q`, which the graph cannot see from the entries' formulas: set so.
        let zero = self.g.zero();
        let (one, minus) = (self.g.int(1), self.g.int(-1));
        let along: Vec<usize> = (0..6).filter(|&r| !self.g.is_zero(s[r])).collect();
        let unit = match along[..] {
            [k] if s[k] == one || s[k] == minus => Some(k),
            _ => None,
        };
        if let Some(k) = unit {
            for r in 0..6 {
                ia[k][r] = zero;
                ia[r][k] = zero;
            }
        }
        let ic_c = self.mat6_vec(&ia, c);
        let ud = self.g.mul(uu, d_inv);
        let mut pa: S6 = std::array::from_fn(|r| {
            let x = self.g.add(pc[r], ic_c[r]);
            let y = self.g.mul(ud, u_vec[r]);
            self.g.add(x, y)
        });
        if let Some(k) = unit {
            pa[k] = if s[k] == one { q } else { self.g.neg(q) };
        }
        Ok((ia, pa, (u_vec, d_inv, uu)))
    }

    /// Each joint's speed and its constant integer coefficients (its twist per unit speed, in
    /// its frame's axes): `None` unless each joint but a free root moves by at most one speed
    /// and each speed moves one joint (no mimic joints, no rotors).
    pub(super) fn joint_speeds(
        &mut self,
        motion: &JointMotion,
        free: Option<(usize, usize)>,
    ) -> Option<Speeds> {
        let model = self.model;
        let n = model.n();
        let mut speed_of: Speeds = Vec::new();
        let mut moves = vec![0usize; n];
        for j in 0..model.joints.len() {
            if let Some((fj, c)) = free {
                if fj == j {
                    speed_of.push(None);
                    for m in &mut moves[c..c + 6] {
                        *m += 1;
                    }
                    continue;
                }
            }
            let mut found = None;
            for i in 0..n {
                let mut k = [0i64; 6];
                for (r, kr) in k.iter_mut().enumerate() {
                    *kr = motion.integer(6 * j + r, i)?;
                }
                if k.iter().all(|&x| x == 0) {
                    continue;
                }
                if found.is_some() {
                    return None;
                }
                found = Some((i, k));
                moves[i] += 1;
            }
            speed_of.push(found);
        }
        moves.iter().all(|&m| m == 1).then_some(speed_of)
    }

    /// Accelerations `udot` of the articulated-body algorithm, proved to satisfy the rows
    /// `M u̇ + C + G = Q` — through the recursive Newton–Euler algorithm where it was proved
    /// equal to `M u̇ + C + G` (an identity in u̇, so it holds at these u̇ too; O(n) nodes
    /// where M has O(n³)).
    pub(super) fn prove_forward(
        &mut self,
        udot: Vec<Id>,
        ne: &Rows,
        inverse: Option<&[Id]>,
    ) -> Result<Option<(Vec<Id>, Agreement)>, Error> {
        let n = self.model.n();
        let map: std::collections::HashMap<Var, Id> = udot
            .iter()
            .enumerate()
            .map(|(i, &a)| (Var::Accel(i), a))
            .collect();
        let mut pairs = Vec::with_capacity(n);
        for i in 0..n {
            let row = match inverse {
                Some(tau) => tau[i],
                None => self.mass_times_accel_plus_bias(ne, i),
            };
            let at = self.g.substitute(&[row], &map)[0];
            pairs.push(((), at, ne.forces[i]));
        }
        match identity::agree_rational_within(&self.g, &pairs, CHANCE) {
            Ok(agreement) => Ok(Some((udot, agreement))),
            Err(()) => Ok(None),
        }
    }

    /// The model's free root joint and its first speed, where the articulated-body algorithm
    /// takes it whole (one free joint; the rest a tree of one-speed joints).
    pub(super) fn free_root(&self) -> Option<(usize, usize)> {
        let [f] = self.model.free.as_slice() else {
            return None;
        };
        let j = self.model.joints.iter().position(|j| j.child == f.body)?;
        Some((j, f.coord))
    }

    /// A free joint's motion subspace in ground axes about its origin, a column per speed
    /// (`v_x, v_y, v_z, ω_x, ω_y, ω_z` in its axes `r`): `(0, r e_i)`, then `(r e_i, 0)`.
    pub(super) fn free_columns(&mut self, r: &M3) -> [S6; 6] {
        let zero = self.g.zero();
        std::array::from_fn(|k| {
            let i = k % 3;
            let e = [r[0][i], r[1][i], r[2][i]];
            match k < 3 {
                true => [zero, zero, zero, e[0], e[1], e[2]],
                false => [e[0], e[1], e[2], zero, zero, zero],
            }
        })
    }

    /// The free root's speeds' rates and its acceleration: `D u̇ = Q − Sᵀ (pᴬ + Iᴬ a₁)` with
    /// `D = Sᵀ Iᴬ S` (6 × 6, positive definite), solved by an unrolled LDLᵀ whose reciprocal
    /// pivots the generated code checks positive; `a = a₁ + S u̇`.
    pub(super) fn free_root_accel(
        &mut self,
        cols: &[S6; 6],
        ia: &I6,
        pa: &S6,
        a1: &S6,
        forces: &[Id],
    ) -> Result<(S6, [Id; 6]), Error> {
        let ia_a1 = self.mat6_vec(ia, a1);
        let bias: S6 = std::array::from_fn(|r| self.g.add(pa[r], ia_a1[r]));
        let u_cols: [S6; 6] = std::array::from_fn(|k| self.mat6_vec(ia, &cols[k]));
        let mut d = [[self.g.zero(); 6]; 6];
        for a in 0..6 {
            for b in a..6 {
                d[a][b] = self.g.dot(&cols[a], &u_cols[b]);
                d[b][a] = d[a][b];
            }
        }
        let rhs: [Id; 6] = std::array::from_fn(|k| {
            let sb = self.g.dot(&cols[k], &bias);
            self.g.sub(forces[k], sb)
        });
        let x = self.ldlt_solve(d, rhs)?;
        let mut a = *a1;
        for (k, s) in cols.iter().enumerate() {
            for r in 0..6 {
                let t = self.g.mul(x[k], s[r]);
                a[r] = self.g.add(a[r], t);
            }
        }
        Ok((a, x))
    }

    /// `x` of `m x = b` for a symmetric positive definite 6 × 6 `m`, by LDLᵀ (structural zeros
    /// skipped by the graph's folding).
    fn ldlt_solve(&mut self, m: [[Id; 6]; 6], b: [Id; 6]) -> Result<[Id; 6], Error> {
        let zero = self.g.zero();
        let mut l = [[zero; 6]; 6];
        let mut dinv = [zero; 6];
        let mut w = m;
        for j in 0..6 {
            // d_j = m_jj − Σ_k l_jk² d_k, with w_jk = l_jk d_k kept.
            let mut dj = m[j][j];
            for k in 0..j {
                let t = self.g.mul(l[j][k], w[j][k]);
                dj = self.g.sub(dj, t);
            }
            dinv[j] = self.g.inv(dj)?;
            for i in j + 1..6 {
                let mut x = m[i][j];
                for k in 0..j {
                    let t = self.g.mul(l[i][k], w[j][k]);
                    x = self.g.sub(x, t);
                }
                w[i][j] = x;
                l[i][j] = self.g.mul(x, dinv[j]);
            }
        }
        let mut y = b;
        for i in 0..6 {
            for k in 0..i {
                let t = self.g.mul(l[i][k], y[k]);
                y[i] = self.g.sub(y[i], t);
            }
        }
        let mut x = [zero; 6];
        for i in (0..6).rev() {
            let mut v = self.g.mul(y[i], dinv[i]);
            for k in i + 1..6 {
                let t = self.g.mul(l[k][i], x[k]);
                v = self.g.sub(v, t);
            }
            x[i] = v;
        }
        Ok(x)
    }

    /// A body's spatial inertia in ground axes about a point from which its centre lies at
    /// `p`: with `Ī = R I Rᵀ` about the centre, `[[Ī + m [p]× [p]×ᵀ, m [p]×], [m [p]×ᵀ, m 1]]`.
    pub(super) fn spatial_inertia(&mut self, k: &Kin, r: &M3, p: &V3) -> I6 {
        let zero = self.g.zero();
        let ri: M3 = std::array::from_fn(|i| {
            std::array::from_fn(|j| {
                let col = [k.inertia[0][j], k.inertia[1][j], k.inertia[2][j]];
                self.g.dot(&r[i], &col)
            })
        });
        let mp = self.scale3(k.mass, p);
        let mpp = self.g.dot(&mp, p);
        let mut out = [[zero; 6]; 6];
        for i in 0..3 {
            for j in i..3 {
                // (R I Rᵀ)_ij = Σ_k (R I)_ik R_jk.
                let ibar = self.g.dot(&ri[i], &r[j]);
                let t = self.g.mul(mp[i], p[j]);
                let mut x = self.g.sub(ibar, t);
                if i == j {
                    x = self.g.add(x, mpp);
                }
                out[i][j] = x;
                out[j][i] = x;
            }
            out[3 + i][3 + i] = k.mass;
        }
        // m [p]×: row i, column j of the cross-product matrix of m p, and its transpose.
        for i in 0..3 {
            let (j, l) = ((i + 1) % 3, (i + 2) % 3);
            let neg = self.g.neg(mp[l]);
            for (row, col, x) in [(i, j, neg), (i, l, mp[j])] {
                out[row][3 + col] = x;
                out[3 + col][row] = x;
            }
        }
        out
    }

    /// A motion `(ω, v)` about a point, about the point `r` further: `(ω, v + ω × r)`.
    pub(super) fn shift_motion(&mut self, m: &S6, r: &V3) -> S6 {
        let w = [m[0], m[1], m[2]];
        let wr = self.cross(&w, r);
        let v = self.add3(&[m[3], m[4], m[5]], &wr);
        [w[0], w[1], w[2], v[0], v[1], v[2]]
    }

    /// A force `(n, f)` about a point, about the point `r` back: `(n + r × f, f)`.
    pub(super) fn shift_force(&mut self, x: &S6, r: &V3) -> S6 {
        let f = [x[3], x[4], x[5]];
        let rf = self.cross(r, &f);
        let n = self.add3(&[x[0], x[1], x[2]], &rf);
        [n[0], n[1], n[2], f[0], f[1], f[2]]
    }

    /// An inertia `[[A, B], [Bᵀ, C]]` about a point, about the point `r` back: `Tᵀ I T` with
    /// `T = [[1, 0], [−[r]×, 1]]`, i.e. `B' = B + [r]× C`, `A' = A + [r]× B'ᵀ − B [r]×`
    /// (symmetric; `C` unchanged).
    pub(super) fn shift_inertia(&mut self, m: &I6, r: &V3) -> I6 {
        let zero = self.g.zero();
        let neg: V3 = r.map(|x| self.g.neg(x));
        // [r]× row by row.
        let rx: M3 = [
            [zero, neg[2], r[1]],
            [r[2], zero, neg[0]],
            [neg[1], r[0], zero],
        ];
        let b: M3 = std::array::from_fn(|i| std::array::from_fn(|j| m[i][3 + j]));
        let b2: M3 = std::array::from_fn(|i| {
            std::array::from_fn(|j| {
                let col = [m[3][3 + j], m[4][3 + j], m[5][3 + j]];
                let t = self.g.dot(&rx[i], &col);
                self.g.add(b[i][j], t)
            })
        });
        let mut out = *m;
        for i in 0..3 {
            for j in 0..3 {
                out[i][3 + j] = b2[i][j];
                out[3 + j][i] = b2[i][j];
            }
            for j in i..3 {
                // ([r]× B'ᵀ)_ij = Σ_k rx_ik B'_jk; (B [r]×)_ij = Σ_k B_ik rx_kj.
                let x = self.g.dot(&rx[i], &b2[j]);
                let col = [rx[0][j], rx[1][j], rx[2][j]];
                let y = self.g.dot(&b[i], &col);
                let t = self.g.sub(x, y);
                let a = self.g.add(m[i][j], t);
                out[i][j] = a;
                out[j][i] = a;
            }
        }
        out
    }

    pub(super) fn mat6_vec(&mut self, m: &I6, v: &S6) -> S6 {
        std::array::from_fn(|i| self.g.dot(&m[i], v))
    }

    /// `(ω, v) × (a, b) = (ω × a, ω × b + v × a)` of two motions.
    pub(super) fn motion_cross(&mut self, m: &S6, x: &S6) -> S6 {
        let (w, v) = ([m[0], m[1], m[2]], [m[3], m[4], m[5]]);
        let (a, b) = ([x[0], x[1], x[2]], [x[3], x[4], x[5]]);
        let wa = self.cross(&w, &a);
        let wb = self.cross(&w, &b);
        let va = self.cross(&v, &a);
        let lin = self.add3(&wb, &va);
        [wa[0], wa[1], wa[2], lin[0], lin[1], lin[2]]
    }

    /// `(ω, v) ×* (n, f) = (ω × n + v × f, ω × f)` of a motion and a force.
    pub(super) fn force_cross(&mut self, m: &S6, x: &S6) -> S6 {
        let (w, v) = ([m[0], m[1], m[2]], [m[3], m[4], m[5]]);
        let (n, f) = ([x[0], x[1], x[2]], [x[3], x[4], x[5]]);
        let wn = self.cross(&w, &n);
        let vf = self.cross(&v, &f);
        let wf = self.cross(&w, &f);
        let ang = self.add3(&wn, &vf);
        [ang[0], ang[1], ang[2], wf[0], wf[1], wf[2]]
    }
}
