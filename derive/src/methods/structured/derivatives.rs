//! The derivatives of the recursive Newton–Euler algorithm, `∂τ/∂q` and `∂τ/∂u`, in O(n²)
//! with a few dot products per pair of coordinates — the analytical derivatives of Carpentier
//! and Mansard (Pinocchio's `computeRNEADerivatives`), written for this crate's motion tree.
//!
//! All spatial vectors are in world axes about a fixed point `r₀` (the first joint's origin
//! where it is fixed, else the world origin), angular part first: a motion
//! `x = (ω; v)`, a force `h = (n; f)`. Each coordinate `j` moves one motion of the tree (a
//! turn or a slide) whose axis is `S_j`. Moving `q_j` moves the subtree of `j` rigidly about
//! `S_j`, so each quantity of the subtree changes by `S_j ×` itself (`S_j ×*` for forces)
//! except for what the motion's parent contributes: with `V_λ`, `A_λ` the velocity and
//! acceleration (gravity as the base's `−g`) of the frame before `j`,
//! `w_j = S_j × V_λ`, `c_j = S_j × A_λ − w_j × V_λ`, and per body `k`
//! `∂f_k/∂q_j = S_j ×* f_k − I_k c_j + B_k w_j`, `∂f_k/∂u_j = −B_k S_j + 2 I_k Ṡ_j`, where
//! `B_k w = I_k (V_k × w) − w ×* h_k − V_k ×* (I_k w) = −İ_k w − w ×* h_k` (`İ` the rate of
//! the world inertia, `h` the momentum) and `Ṡ_j = V_λ × S_j`. Summed over a subtree (`Y`,
//! `Ẏ`, `H`, `F` the sums of `I`, `İ`, `h`, `f`), with `τ_i = S_i · F_i`:
//! - `j` at or above `i`: `∂τ_i/∂q_j = β_i·w_j − (Y_i S_i)·c_j` (the rigid part cancels),
//!   `∂τ_i/∂u_j = −β_i·S_j + 2 (Y_i S_i)·Ṡ_j`, with `β_i = B_iᵀ S_i = −Ẏ_i S_i + S_i ×* H_i`;
//! - `j` below `i`: `∂τ_i/∂q_j = S_i · (S_j ×* F_j − Y_j c_j − Ẏ_j w_j − w_j ×* H_j)`,
//!   `∂τ_i/∂u_j = S_i · (Ẏ_j S_j + S_j ×* H_j + 2 Y_j Ṡ_j)`.
//!
//! An inertia and its rate take nine and nine numbers (mass, first moment, rotational inertia
//! about `r₀`; the rates of the last two), so each subtree's sums cost O(1).
//!
//! For a fixed-base tree whose every coordinate moves one turn or one slide of constant
//! direction (no free joint, no mimic coupling, no rotor, no contact coordinate); `None`
//! otherwise, and where the result does not match central differences of the recursion itself
//! at random states (a safety net: the derivation proves the recursion, not this).

use super::*;

type S6 = [Id; 6];

/// `(∂τ/∂q, ∂τ/∂u)`, each row-major `n × n`, and the mass matrix `M` of the same
/// recursion's composite inertias (row-major `n × n`): `M_ij = S_j · (Y_i S_i)` for `j` at or
/// above `i` (the composite rigid body algorithm in world axes, a dot product per pair, from
/// the `Y_i S_i` the derivatives take anyway); and the per-motion vectors the pair terms of
/// the first two are dot products of ([`PairTerms`]).
pub struct Derivatives {
    pub dq: Vec<Id>,
    pub du: Vec<Id>,
    pub mass: Vec<Id>,
    pub pairs: PairTerms,
}

/// The pair terms of `(∂τ/∂q, ∂τ/∂u)` as data, for code that evaluates them by loops over the
/// pairs (`unicycle_dynamics::pairs`) instead of one unrolled dot product each: per motion `e`
/// (parents first) its coordinate, its parent motion and [`PAIR_VECTORS`] 6-vectors, in this
/// order: `w`, `c`, `S`, `Ṡ` (the column side, `j`), `β`, `Y S`, `φ`, `ψ` (the row side,
/// `i`). For `j` at or above `i` (`j = i`, then up the parents):
/// `∂τ_i/∂q_j += w_j·β_i − c_j·(Y S)_i`, `∂τ_i/∂u_j += 2 Ṡ_j·(Y S)_i − S_j·β_i`, and for
/// `j ≠ i` `∂τ_j/∂q_i += S_j·φ_i`, `∂τ_j/∂u_i += S_j·ψ_i`; every other entry is zero.
#[derive(Clone, Debug)]
pub struct PairTerms {
    pub coord: Vec<usize>,
    pub parent: Vec<Option<usize>>,
    /// `6 PAIR_VECTORS` entries per motion.
    pub vectors: Vec<Id>,
}

/// The 6-vectors per motion of [`PairTerms`].
pub const PAIR_VECTORS: usize = 8;

/// A composite rigid body about `r₀` (`p` measured from it): its mass, first moment `Σ m p` and
/// rotational inertia `Σ (R I Rᵀ + m [p]ᵀ[p])`.
#[derive(Clone, Copy)]
struct Inertia {
    mass: Id,
    first: V3,
    j: M3,
}

/// `(∂τ/∂q, ∂τ/∂u, M)` (row-major `n × n`) of `raw`, the recursion's `M u̇ + C + G` without
/// applied loads, built into `graph` (see the module doc).
pub fn rnea_derivatives(
    model: &Model,
    graph: &mut Graph,
    raw: &[Id],
) -> Result<Option<Derivatives>, Error> {
    let n = model.n();
    if !model.free.is_empty()
        || model.coords.len() > n
        || model.constrained()
        || raw.len() != n
        || model.bodies.iter().any(|b| b.spin.is_some())
    {
        return Ok(None);
    }
    let mut b = Builder {
        model,
        g: std::mem::take(graph),
        base_frame: false,
        chart: false,
    };
    let result = (|| {
        let (contact, _) = b.contact()?;
        let (frames, chain) = b.frames_and_chain(&contact)?;
        let kin = b.kinematics(&frames, &contact)?;
        let gravity = b.gravity()?;
        let Some(d) = b.rnea_derivatives(&frames, &chain, &kin, &gravity)? else {
            return Ok(None);
        };
        Ok(b.matches_differences(raw, &d).then_some(d))
    })();
    *graph = b.g;
    result
}

impl Builder<'_> {
    fn rnea_derivatives(
        &mut self,
        frames: &[Pose],
        chain: &Chain,
        kin: &[Kin],
        gravity: &V3,
    ) -> Result<Option<Derivatives>, Error> {
        let model = self.model;
        let n = model.n();
        let count = chain.motions.len();
        let zero = self.g.zero();
        // About a fixed point near the tree rather than the world origin: the first motion's
        // origin where it is constant (a fixed base's first joint), so that the lever arms in
        // the composite inertias stay short. (Measured on an 8-link chain 27 m from the
        // origin, its distal links light: against Pinocchio, the inverse derivatives within
        // 1.0e-12 about the world origin, 3.3e-13 about r0; `M` within 9.7e-15, where the
        // rows' is within 5.8e-16.)
        let r0: V3 = match chain.motions.first() {
            Some((_, Motion::Turn { origin, .. }))
                if origin.iter().all(|&x| self.g.is_constant(x)) =>
            {
                *origin
            }
            _ => [zero; 3],
        };
        // Each motion's coordinate and axis S (world axes, about r0).
        let mut coord_of = Vec::with_capacity(count);
        let mut axis: Vec<S6> = Vec::with_capacity(count);
        for (_, m) in &chain.motions {
            match *m {
                Motion::Turn {
                    coord,
                    axis: z,
                    origin,
                } => {
                    let o = self.sub3(&origin, &r0);
                    let v = self.cross(&o, &z);
                    coord_of.push(coord);
                    axis.push([z[0], z[1], z[2], v[0], v[1], v[2]]);
                }
                Motion::Slide { r, offset } => {
                    let mut by = Vec::new();
                    for j in 0..n {
                        let d = self.partial3(&offset, Var::Coord(j))?;
                        if !d.iter().all(|&x| self.g.is_zero(x)) {
                            by.push((j, d));
                        }
                    }
                    // One coordinate along a direction of the frame before it.
                    let [(j, d)] = by.as_slice() else {
                        return Ok(None);
                    };
                    let dd = self.partial3(d, Var::Coord(*j))?;
                    if !dd.iter().all(|&x| self.g.is_zero(x)) {
                        return Ok(None);
                    }
                    let v = self.mat_vec(&r, d);
                    coord_of.push(*j);
                    axis.push([zero, zero, zero, v[0], v[1], v[2]]);
                }
            }
        }
        // Every coordinate moves exactly one motion.
        let mut motion_of = vec![None; n];
        for (e, &c) in coord_of.iter().enumerate() {
            if c >= n || motion_of[c].is_some() {
                return Ok(None);
            }
            motion_of[c] = Some(e);
        }
        if motion_of.iter().any(Option::is_none) {
            return Ok(None);
        }
        // The frames' velocity and acceleration after each motion, from the root (parents
        // come first); gravity as the base's acceleration −g.
        let ng: V3 = std::array::from_fn(|i| self.g.neg(gravity[i]));
        let base_acc: S6 = [zero, zero, zero, ng[0], ng[1], ng[2]];
        let mut v_after: Vec<S6> = Vec::with_capacity(count);
        let mut a_after: Vec<S6> = Vec::with_capacity(count);
        let (mut v_before, mut a_before) = (Vec::with_capacity(count), Vec::with_capacity(count));
        for (e, (parent, _)) in chain.motions.iter().enumerate() {
            let (vb, ab) = match parent {
                Some(p) => (v_after[*p], a_after[*p]),
                None => ([zero; 6], base_acc),
            };
            let c = coord_of[e];
            let (u, ud) = (self.g.var(Var::Rate(c)), self.g.var(Var::Accel(c)));
            let su = self.s_scale(u, &axis[e]);
            let v = self.s_add(&vb, &su);
            let sud = self.s_scale(ud, &axis[e]);
            let vs = self.s_cross(&v, &axis[e]);
            let vsu = self.s_scale(u, &vs);
            let a = self.s_add(&ab, &sud);
            let a = self.s_add(&a, &vsu);
            v_before.push(vb);
            a_before.push(ab);
            v_after.push(v);
            a_after.push(a);
        }
        // Per motion, over its subtree: the composite inertia, the composite B and the force.
        let none = Inertia {
            mass: zero,
            first: [zero; 3],
            j: [[zero; 3]; 3],
        };
        let mut inertia = vec![none; count];
        let mut rate = vec![none; count];
        let mut momentum = vec![[zero; 6]; count];
        let mut force = vec![[zero; 6]; count];
        for (body, k) in model.bodies.iter().zip(kin) {
            let Some(e) = chain.heads[body.frame] else {
                continue;
            };
            if self.g.is_zero(k.mass) {
                continue;
            }
            let r = frames[body.frame].r;
            let w = self.mat_vec(&r, &k.omega);
            let p = self.sub3(&k.p, &r0);
            let (y, yd) = self.body_inertia(&r, k, &p, &w);
            // Spatial velocity (ω; v_c + p × ω), momentum and the inertial force with gravity.
            let pw = self.cross(&p, &w);
            let vo = self.add3(&k.v, &pw);
            let vel: S6 = [w[0], w[1], w[2], vo[0], vo[1], vo[2]];
            let h = self.apply(&y, &vel);
            let f = self.weight_and_inertia(k, gravity);
            let euler = self.angular_momentum_rate(k);
            let ne = self.mat_vec(&r, &euler);
            let pf = self.cross(&p, &f);
            let no = self.add3(&ne, &pf);
            let fb: S6 = [no[0], no[1], no[2], f[0], f[1], f[2]];
            force[e] = self.s_add(&force[e], &fb);
            momentum[e] = self.s_add(&momentum[e], &h);
            inertia[e] = self.add_inertia(&inertia[e], &y);
            rate[e] = self.add_inertia(&rate[e], &yd);
        }
        for e in (0..count).rev() {
            if let Some(p) = chain.motions[e].0 {
                force[p] = self.s_add(&force[p], &force[e]);
                momentum[p] = self.s_add(&momentum[p], &momentum[e]);
                inertia[p] = self.add_inertia(&inertia[p], &inertia[e]);
                rate[p] = self.add_inertia(&rate[p], &rate[e]);
            }
        }
        // Per motion: w, c, Ṡ; BᵀS and Y S; the column vectors of the motions below.
        let mut w_ = Vec::with_capacity(count);
        let mut c_ = Vec::with_capacity(count);
        let mut sdot = Vec::with_capacity(count);
        let mut beta = Vec::with_capacity(count);
        let mut gamma = Vec::with_capacity(count);
        let mut phi = Vec::with_capacity(count);
        let mut psi = Vec::with_capacity(count);
        for e in 0..count {
            let s = axis[e];
            let w = self.s_cross(&s, &v_before[e]);
            let sa = self.s_cross(&s, &a_before[e]);
            let wv = self.s_cross(&w, &v_before[e]);
            let c = self.s_sub(&sa, &wv);
            // Ṡ = V_λ × S = −w (the motion cross product is antisymmetric), without the
            // products again.
            let sd: S6 = std::array::from_fn(|k| self.g.neg(w[k]));
            let (y, yd, h) = (inertia[e], rate[e], momentum[e]);
            // β = −Ẏ S + S ×* H.
            let yds = self.apply_rate(&yd, &s);
            let sh = self.s_cross_star(&s, &h);
            let bt = self.s_sub(&sh, &yds);
            let ys = self.apply(&y, &s);
            // S ×* F − Y c − Ẏ w − w ×* H.
            let sf = self.s_cross_star(&s, &force[e]);
            let yc = self.apply(&y, &c);
            let ydw = self.apply_rate(&yd, &w);
            let wh = self.s_cross_star(&w, &h);
            let p = self.s_sub(&sf, &yc);
            let p = self.s_sub(&p, &ydw);
            let p = self.s_sub(&p, &wh);
            // Ẏ S + S ×* H + 2 Y Ṡ.
            let ysd = self.apply(&y, &sd);
            let two = self.g.int(2);
            let ysd2 = self.s_scale(two, &ysd);
            let q = self.s_add(&yds, &sh);
            let q = self.s_add(&q, &ysd2);
            w_.push(w);
            c_.push(c);
            sdot.push(sd);
            beta.push(bt);
            gamma.push(ys);
            phi.push(p);
            psi.push(q);
        }
        let mut dq = vec![zero; n * n];
        let mut du = vec![zero; n * n];
        let mut mass = vec![zero; n * n];
        for i in 0..count {
            let ci = coord_of[i];
            // j at or above i.
            let mut at = Some(i);
            while let Some(j) = at {
                let cj = coord_of[j];
                let bw = self.s_dot(&w_[j], &beta[i]);
                let gc = self.s_dot(&c_[j], &gamma[i]);
                dq[ci * n + cj] = self.g.sub(bw, gc);
                let bs = self.s_dot(&axis[j], &beta[i]);
                let gs = self.s_dot(&sdot[j], &gamma[i]);
                let two = self.g.int(2);
                let gs2 = self.g.mul(two, gs);
                du[ci * n + cj] = self.g.sub(gs2, bs);
                let m = self.s_dot(&axis[j], &gamma[i]);
                mass[ci * n + cj] = m;
                mass[cj * n + ci] = m;
                if j != i {
                    // i below j: the row of j, column i.
                    dq[cj * n + ci] = self.s_dot(&axis[j], &phi[i]);
                    du[cj * n + ci] = self.s_dot(&axis[j], &psi[i]);
                }
                at = chain.motions[j].0;
            }
        }
        let vectors = (0..count)
            .flat_map(|e| {
                [
                    w_[e], c_[e], axis[e], sdot[e], beta[e], gamma[e], phi[e], psi[e],
                ]
            })
            .flatten()
            .collect();
        let pairs = PairTerms {
            coord: coord_of,
            parent: chain.motions.iter().map(|(p, _)| *p).collect(),
            vectors,
        };
        Ok(Some(Derivatives {
            dq,
            du,
            mass,
            pairs,
        }))
    }

    /// A body about `r₀`, `p` its centre of mass from there (see [`Inertia`]), and its rate:
    /// `ċ = m v`, `J̇ = P + Pᵀ + m (2 (p·v) 1 − v pᵀ − p vᵀ)` with `P = [ω]× R I Rᵀ` (`ω` world
    /// axes), mass rate 0.
    fn body_inertia(&mut self, r: &M3, k: &Kin, p: &V3, w: &V3) -> (Inertia, Inertia) {
        let ri = self.mat_mul(r, &k.inertia);
        let zero = self.g.zero();
        let mut rot = [[zero; 3]; 3];
        for a in 0..3 {
            for c in a..3 {
                let row = [ri[a][0], ri[a][1], ri[a][2]];
                let col = [r[c][0], r[c][1], r[c][2]];
                rot[a][c] = self.g.dot(&row, &col);
                rot[c][a] = rot[a][c];
            }
        }
        let (p, v) = (*p, k.v);
        let pp = self.g.dot(&p, &p);
        let pv = self.g.dot(&p, &v);
        let two = self.g.int(2);
        let pv2 = self.g.mul(two, pv);
        // Columns of P = [ω]× K.
        let cols: Vec<V3> = (0..3)
            .map(|c| {
                let col = [rot[0][c], rot[1][c], rot[2][c]];
                self.cross(w, &col)
            })
            .collect();
        let (mut j, mut jd) = ([[zero; 3]; 3], [[zero; 3]; 3]);
        for a in 0..3 {
            for c in a..3 {
                let mut x = self.g.mul(p[a], p[c]);
                x = self.g.neg(x);
                let (vp, pvv) = (self.g.mul(v[a], p[c]), self.g.mul(p[a], v[c]));
                let mut xd = self.g.add(vp, pvv);
                xd = self.g.neg(xd);
                if a == c {
                    x = self.g.add(x, pp);
                    xd = self.g.add(xd, pv2);
                }
                let mx = self.g.mul(k.mass, x);
                j[a][c] = self.g.add(rot[a][c], mx);
                j[c][a] = j[a][c];
                let sym = self.g.add(cols[c][a], cols[a][c]);
                let mxd = self.g.mul(k.mass, xd);
                jd[a][c] = self.g.add(sym, mxd);
                jd[c][a] = jd[a][c];
            }
        }
        let y = Inertia {
            mass: k.mass,
            first: self.scale3(k.mass, &p),
            j,
        };
        let yd = Inertia {
            mass: zero,
            first: self.scale3(k.mass, &v),
            j: jd,
        };
        (y, yd)
    }

    /// `Ẏ x = (J̇ ω + ċ × v; ω × ċ)`: the rate of [`Builder::apply`] at a fixed `x`.
    fn apply_rate(&mut self, yd: &Inertia, x: &S6) -> S6 {
        let (w, v) = ([x[0], x[1], x[2]], [x[3], x[4], x[5]]);
        let jw = self.mat_vec(&yd.j, &w);
        let cv = self.cross(&yd.first, &v);
        let n = self.add3(&jw, &cv);
        let f = self.cross(&w, &yd.first);
        [n[0], n[1], n[2], f[0], f[1], f[2]]
    }

    fn add_inertia(&mut self, a: &Inertia, b: &Inertia) -> Inertia {
        let mut j = a.j;
        for (row, brow) in j.iter_mut().zip(&b.j) {
            for (x, y) in row.iter_mut().zip(brow) {
                *x = self.g.add(*x, *y);
            }
        }
        Inertia {
            mass: self.g.add(a.mass, b.mass),
            first: self.add3(&a.first, &b.first),
            j,
        }
    }

    /// `Y x = (J ω + c × v; m v + ω × c)`: the momentum of the composite moving with `x`.
    fn apply(&mut self, y: &Inertia, x: &S6) -> S6 {
        let (w, v) = ([x[0], x[1], x[2]], [x[3], x[4], x[5]]);
        let jw = self.mat_vec(&y.j, &w);
        let cv = self.cross(&y.first, &v);
        let n = self.add3(&jw, &cv);
        let mv = self.scale3(y.mass, &v);
        let wc = self.cross(&w, &y.first);
        let f = self.add3(&mv, &wc);
        [n[0], n[1], n[2], f[0], f[1], f[2]]
    }

    fn s_add(&mut self, a: &S6, b: &S6) -> S6 {
        std::array::from_fn(|i| self.g.add(a[i], b[i]))
    }

    fn s_sub(&mut self, a: &S6, b: &S6) -> S6 {
        std::array::from_fn(|i| self.g.sub(a[i], b[i]))
    }

    fn s_scale(&mut self, k: Id, a: &S6) -> S6 {
        std::array::from_fn(|i| self.g.mul(k, a[i]))
    }

    fn s_dot(&mut self, a: &S6, b: &S6) -> Id {
        self.g.dot(a, b)
    }

    /// `(ω, v) × (a, b) = (ω × a, ω × b + v × a)`.
    fn s_cross(&mut self, x: &S6, y: &S6) -> S6 {
        let (w, v) = ([x[0], x[1], x[2]], [x[3], x[4], x[5]]);
        let (a, b) = ([y[0], y[1], y[2]], [y[3], y[4], y[5]]);
        let top = self.cross(&w, &a);
        let wb = self.cross(&w, &b);
        let va = self.cross(&v, &a);
        let bottom = self.add3(&wb, &va);
        [top[0], top[1], top[2], bottom[0], bottom[1], bottom[2]]
    }

    /// `(ω, v) ×* (n, f) = (ω × n + v × f, ω × f)`.
    fn s_cross_star(&mut self, x: &S6, h: &S6) -> S6 {
        let (w, v) = ([x[0], x[1], x[2]], [x[3], x[4], x[5]]);
        let (n, f) = ([h[0], h[1], h[2]], [h[3], h[4], h[5]]);
        let wn = self.cross(&w, &n);
        let vf = self.cross(&v, &f);
        let top = self.add3(&wn, &vf);
        let bottom = self.cross(&w, &f);
        [top[0], top[1], top[2], bottom[0], bottom[1], bottom[2]]
    }

    /// Whether the derivatives match central differences of the recursion `raw` at random
    /// states and the default parameters (relative 1e-6 of each matrix's largest entry), and
    /// the mass matrix its columns `raw(u̇ = e_k) − raw(u̇ = 0)` (`raw` is linear in `u̇`;
    /// relative 1e-9).
    fn matches_differences(&mut self, raw: &[Id], d: &Derivatives) -> bool {
        let (dq, du, mass) = (&d.dq, &d.du, &d.mass);
        let model = self.model;
        let n = model.n();
        let Some(params) = model.with_derived(&model.default_values()) else {
            return false;
        };
        let mut sampler = crate::sample::Sampler::new(0x5eed_d1ff_0f7a_c7c7);
        for _ in 0..2 {
            let q: Vec<f64> = (0..n).map(|_| sampler.uniform(-1.5, 1.5)).collect();
            let u: Vec<f64> = (0..n).map(|_| sampler.uniform(-1.0, 1.0)).collect();
            let a: Vec<f64> = (0..n).map(|_| sampler.uniform(-1.0, 1.0)).collect();
            let eval_at = |g: &Graph, roots: &[Id], q: &[f64], u: &[f64], a: &[f64]| {
                g.eval_f64(roots, |v| match v {
                    Var::Param(k) => params[k],
                    Var::InvP(k) => 1.0 / params[k],
                    Var::SinP(k) => params[k].sin(),
                    Var::CosP(k) => params[k].cos(),
                    Var::Sin(k) => q[k].sin(),
                    Var::Cos(k) => q[k].cos(),
                    Var::Coord(k) => q[k],
                    Var::Rate(k) => u[k],
                    Var::Accel(k) => a[k],
                    _ => 0.0,
                })
            };
            let eval = |g: &Graph, roots: &[Id], q: &[f64], u: &[f64]| eval_at(g, roots, q, u, &a);
            let gm = eval(&self.g, mass, &q, &u);
            let rest = eval_at(&self.g, raw, &q, &u, &vec![0.0; n]);
            let mut want_m = vec![0.0; n * n];
            for k in 0..n {
                let mut e = vec![0.0; n];
                e[k] = 1.0;
                let col = eval_at(&self.g, raw, &q, &u, &e);
                for i in 0..n {
                    want_m[i * n + k] = col[i] - rest[i];
                }
            }
            let scale = want_m.iter().fold(1e-9f64, |m, v| m.max(v.abs()));
            let off = gm
                .iter()
                .zip(&want_m)
                .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
            if off.is_nan() || off > 1e-9 * scale {
                return false;
            }
            let (gq, gu) = (eval(&self.g, dq, &q, &u), eval(&self.g, du, &q, &u));
            let h = 1e-6;
            let mut want_q = vec![0.0; n * n];
            let mut want_u = vec![0.0; n * n];
            for l in 0..n {
                for (want, which) in [(&mut want_q, 0), (&mut want_u, 1)] {
                    let (mut q1, mut u1, mut q2, mut u2) =
                        (q.clone(), u.clone(), q.clone(), u.clone());
                    match which {
                        0 => (q1[l] += h, q2[l] -= h),
                        _ => (u1[l] += h, u2[l] -= h),
                    };
                    let (p, m) = (eval(&self.g, raw, &q1, &u1), eval(&self.g, raw, &q2, &u2));
                    for i in 0..n {
                        want[i * n + l] = (p[i] - m[i]) / (2.0 * h);
                    }
                }
            }
            for (got, want) in [(&gq, &want_q), (&gu, &want_u)] {
                let scale = want.iter().fold(1e-9f64, |m, v| m.max(v.abs()));
                let off = got
                    .iter()
                    .zip(want.iter())
                    .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
                if off.is_nan() || off > 1e-6 * scale {
                    return false;
                }
            }
        }
        true
    }
}
