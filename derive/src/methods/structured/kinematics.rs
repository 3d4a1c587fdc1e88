//! Recursive kinematics: each frame's rotation, origin, angular velocity and acceleration and
//! its origin's velocity and acceleration from its parent's, and per body its kinematics with
//! the contact speeds eliminated.

use super::*;

impl Builder<'_> {
    /// `A·B` of two frames: `ω = R_Bᵀ ω_A + ω_B`, `v = R_Bᵀ (v_A + ω_A × o_B) + v_B`: each
    /// frame's rates from its parent's in a few operations.
    ///
    /// Accelerations the same way (the recursion of Newton–Euler algorithms):
    /// `α = R_Bᵀ α_A + (R_Bᵀ ω_A) × ω_B + α_B` and
    /// `a = R_Bᵀ (a_A + α_A × o_B + ω_A × (ω_A × o_B) + 2 ω_A × ȯ_B + ö_B)`. `b` is a primitive
    /// factor: a translation (`R_B = I`) or a rotation (`o_B = 0`).
    pub(super) fn compose(&mut self, a: &Pose, b: &Pose) -> Pose {
        let r = self.mat_mul(&a.r, &b.r);
        let ro = self.mat_vec(&a.r, &b.o);
        let o = self.add3(&a.o, &ro);
        let wa = self.mat_t_vec(&b.r, &a.w);
        let w = self.add3(&wa, &b.w);
        let wo = self.cross(&a.w, &b.o);
        let va = self.add3(&a.v, &wo);
        let va = self.add3(&va, &b.v);
        let v = self.mat_t_vec(&b.r, &va);
        let ala = self.mat_t_vec(&b.r, &a.al);
        let transport = self.cross(&wa, &b.w);
        let al = self.add3(&ala, &transport);
        let al = self.add3(&al, &b.al);
        let alo = self.cross(&a.al, &b.o);
        let wwo = self.cross(&a.w, &wo);
        let wv = self.cross(&a.w, &b.v);
        let two = self.g.int(2);
        let cor = self.scale3(two, &wv);
        let mut acc = self.add3(&a.a, &alo);
        acc = self.add3(&acc, &wwo);
        acc = self.add3(&acc, &cor);
        acc = self.add3(&acc, &b.a);
        let acc = self.mat_t_vec(&b.r, &acc);
        Pose {
            r,
            o,
            w,
            v,
            al,
            a: acc,
        }
    }

    /// A frame's factors with named frames after the first spelled out (so that every factor
    /// `compose` meets is primitive).
    pub(super) fn primitive_factors(&self, factors: &[Factor], first: bool) -> Vec<(Factor, bool)> {
        let mut out = Vec::new();
        for (k, f) in factors.iter().enumerate() {
            match f {
                Factor::Frame(i) if !(first && k == 0) => {
                    out.extend(self.primitive_factors(&self.model.frames[*i].factors, false))
                }
                other => out.push((other.clone(), first && k == 0)),
            }
        }
        out
    }

    /// Each frame of the model, built from the frames it names.
    pub(super) fn frames(&mut self, contact: &HashMap<Var, Id>) -> Result<Vec<Pose>, Error> {
        Ok(self.frames_and_chain(contact)?.0)
    }

    /// [`Builder::frames`], and the motions that move each frame (for the task-space
    /// Jacobians).
    pub(super) fn frames_and_chain(
        &mut self,
        contact: &HashMap<Var, Id>,
    ) -> Result<(Vec<Pose>, Chain), Error> {
        let still = self.zeros();
        self.frames_from(contact, still)
    }

    /// [`Builder::frames`] with the ground accelerating at `lift` (its axes): with `−g`, each
    /// frame's acceleration less gravity (Featherstone's trick), which the link-frame inverse
    /// dynamics takes in place of turning `g` into each body's axes.
    pub(super) fn lifted_frames(
        &mut self,
        contact: &HashMap<Var, Id>,
        lift: V3,
    ) -> Result<Vec<Pose>, Error> {
        Ok(self.frames_from(contact, lift)?.0)
    }

    fn frames_from(
        &mut self,
        contact: &HashMap<Var, Id>,
        ground: V3,
    ) -> Result<(Vec<Pose>, Chain), Error> {
        let mut out: Vec<Pose> = Vec::with_capacity(self.model.frames.len());
        let mut chain = Chain {
            motions: Vec::new(),
            heads: Vec::with_capacity(self.model.frames.len()),
        };
        for frame in &self.model.frames {
            let mut head = None;
            let mut pose = Pose {
                r: self.identity(),
                o: self.zeros(),
                w: self.zeros(),
                v: self.zeros(),
                al: self.zeros(),
                a: ground,
            };
            let mut pending: Vec<(Pose, bool)> = Vec::new();
            for (f, first) in self.free_factors(self.primitive_factors(&frame.factors, true)) {
                let factor = match &f {
                    // A named frame first is that frame.
                    Factor::Frame(i) if first => {
                        pose = out[*i];
                        head = chain.heads[*i];
                        continue;
                    }
                    Factor::Frame(_) => {
                        return Err(Error::Derivation("a named frame inside a product".into()))
                    }
                    // A free joint: in the chart (for Lagrange) its configuration at the
                    // instant, which does not move (its local coordinates after it do); at
                    // the instant its motion itself, by its speeds (the frame's first factor).
                    Factor::Free(k) if self.chart => {
                        let placed = self.placement(*k);
                        pending.push((placed, false));
                        continue;
                    }
                    Factor::Free(k) => {
                        // Its frame's one factor from the ground, or after the frame it is
                        // measured from (the loader writes it so).
                        pose = self.constant_run(&pose, &mut pending);
                        let relative = self.free_motion(*k);
                        pose = self.compose_free(&pose, &relative);
                        // Its motions for the Jacobians: slides along its axes, turns about
                        // them through its origin (world axes).
                        let c = self.model.free[*k].coord;
                        for i in 0..3 {
                            let mut offset = self.zeros();
                            offset[i] = self.g.var(Var::Coord(c + i));
                            chain
                                .motions
                                .push((head, Motion::Slide { r: pose.r, offset }));
                            head = Some(chain.motions.len() - 1);
                        }
                        for i in 0..3 {
                            let axis = [pose.r[0][i], pose.r[1][i], pose.r[2][i]];
                            let turn = Motion::Turn {
                                coord: c + 3 + i,
                                axis,
                                origin: pose.o,
                            };
                            chain.motions.push((head, turn));
                            head = Some(chain.motions.len() - 1);
                        }
                        continue;
                    }
                    Factor::Trans(t) => {
                        let o = self.local_slide(t)?;
                        let rate = self.dt3(&o)?;
                        let rate = self.subst3(&rate, contact);
                        let acc = self.dt3(&rate)?;
                        Pose {
                            r: self.identity(),
                            o,
                            w: self.zeros(),
                            v: rate,
                            al: self.zeros(),
                            a: self.subst3(&acc, contact),
                        }
                    }
                    Factor::Rot(axis, angle) => {
                        let r = self.rotation(*axis, *angle);
                        let rate = match *angle {
                            Angle::Coord(q) => Some(Var::Rate(q)),
                            _ => None,
                        };
                        let mut w = self.zeros();
                        let mut al = self.zeros();
                        if let Some(Var::Rate(q)) = rate {
                            let (u, ud) = (self.g.var(Var::Rate(q)), self.g.var(Var::Accel(q)));
                            let sub = self.g.substitute(&[u, ud], contact);
                            w[*axis] = sub[0];
                            al[*axis] = sub[1];
                        }
                        Pose {
                            r,
                            o: self.zeros(),
                            w,
                            v: self.zeros(),
                            al,
                            a: self.zeros(),
                        }
                    }
                };
                let constant = match &f {
                    Factor::Rot(_, angle) => !matches!(angle, Angle::Coord(_)),
                    _ => factor.o.iter().all(|&x| self.g.is_constant(x)),
                };
                if constant {
                    let by_parameter =
                        matches!(&f, Factor::Rot(_, Angle::Param(_) | Angle::NegParam(_)));
                    pending.push((factor, by_parameter));
                    continue;
                }
                pose = self.constant_run(&pose, &mut pending);
                let motion = match f {
                    // The axis is the frame's before it turns (a turn keeps its own axis).
                    Factor::Rot(axis, Angle::Coord(q)) => Motion::Turn {
                        coord: q,
                        axis: [pose.r[0][axis], pose.r[1][axis], pose.r[2][axis]],
                        origin: pose.o,
                    },
                    _ => Motion::Slide {
                        r: pose.r,
                        offset: factor.o,
                    },
                };
                chain.motions.push((head, motion));
                head = Some(chain.motions.len() - 1);
                pose = self.compose(&pose, &factor);
            }
            pose = self.constant_run(&pose, &mut pending);
            out.push(pose);
            chain.heads.push(head);
        }
        Ok((out, chain))
    }

    /// A free joint spelled out: `Free(k)` (its placement at the instant, see
    /// [`Builder::placement`]), then its local coordinates as slides along X, Y, Z
    /// (`Trans` of [`local_coordinate`] markers) and turns about X, Y, Z.
    pub(super) fn free_factors(&self, factors: Vec<(Factor, bool)>) -> Vec<(Factor, bool)> {
        if !self.chart {
            return factors;
        }
        let mut out = Vec::with_capacity(factors.len());
        for (f, first) in factors {
            let Factor::Free(k) = f else {
                out.push((f, first));
                continue;
            };
            let c = self.model.free[k].coord;
            out.push((Factor::Free(k), false));
            let zero = || Ast::Num(Rational::ZERO);
            for i in 0..3 {
                let mut t = [zero(), zero(), zero()];
                t[i] = local_coordinate(c + i);
                out.push((Factor::Trans(t), false));
            }
            for i in 0..3 {
                out.push((Factor::Rot(i, Angle::Coord(c + 3 + i)), false));
            }
        }
        out
    }

    /// A frame `a` followed by a free joint's relative motion `b` (its pose relative to `a`,
    /// its speeds in its own axes: [`Builder::free_motion`]). From the ground (`a` the
    /// identity at rest) that is `b` itself; else the parent's motion carried as
    /// [`Builder::compose`] does, the offset's rates `R_b v`, `R_b (v̇ + ω × v)` in `a`'s axes.
    fn compose_free(&mut self, a: &Pose, b: &Pose) -> Pose {
        let at_rest = |x: &[Id; 3], g: &Graph| x.iter().all(|&i| g.is_zero(i));
        let identity = self.identity();
        if a.r == identity
            && [&a.o, &a.w, &a.v, &a.al, &a.a]
                .iter()
                .all(|x| at_rest(x, &self.g))
        {
            return *b;
        }
        let rel = Pose {
            r: b.r,
            o: b.o,
            w: b.w,
            v: self.mat_vec(&b.r, &b.v),
            al: b.al,
            a: self.mat_vec(&b.r, &b.a),
        };
        self.compose(a, &rel)
    }

    /// Free joint `k`'s frame at the instant relative to the frame it is measured from,
    /// moved by its speeds (body axes): `ω = (u₃, u₄, u₅)`, the origin's velocity `(u₀, u₁,
    /// u₂)`, `α = u̇₃..₅`, the origin's acceleration `u̇₀..₂ + ω × v` (the rates of body-axes
    /// components).
    pub(super) fn free_motion(&mut self, k: usize) -> Pose {
        let c = self.model.free[k].coord;
        let placed = self.placement(k);
        let speed = |b: &mut Self, i: usize| b.g.var(Var::Rate(c + i));
        let rate = |b: &mut Self, i: usize| b.g.var(Var::Accel(c + i));
        let v: V3 = std::array::from_fn(|i| speed(self, i));
        let w: V3 = std::array::from_fn(|i| speed(self, 3 + i));
        let vd: V3 = std::array::from_fn(|i| rate(self, i));
        let al: V3 = std::array::from_fn(|i| rate(self, 3 + i));
        let wv = self.cross(&w, &v);
        let a = self.add3(&vd, &wv);
        Pose {
            r: placed.r,
            o: placed.o,
            w,
            v,
            al,
            a,
        }
    }

    /// Free joint `k`'s placement at the instant: origin `(x, y, z)` and the rotation of the
    /// unit quaternion `(qx, qy, qz, qw)` (the identity test samples unit quaternions; the
    /// generated code refuses others), constant in time.
    pub(super) fn placement(&mut self, k: usize) -> Pose {
        let p: Vec<Id> = (0..7).map(|i| self.g.var(Var::Pose(7 * k + i))).collect();
        // In the base's own frame (`Builder::in_base_frame`) the base stands at the origin.
        let (r, o) = match self.base_frame {
            true => (self.identity(), self.zeros()),
            false => (self.quaternion_rotation(k), [p[0], p[1], p[2]]),
        };
        Pose {
            r,
            o,
            w: self.zeros(),
            v: self.zeros(),
            al: self.zeros(),
            a: self.zeros(),
        }
    }

    /// The rotation of free joint `k`'s unit quaternion ([`quaternion_rotation`]).
    pub(super) fn quaternion_rotation(&mut self, k: usize) -> M3 {
        quaternion_rotation(&mut self.g, k)
    }

    /// A translation factor's offset, with [`local_coordinate`] markers read as the free
    /// joint's local coordinates.
    fn local_slide(&mut self, t: &[Ast; 3]) -> Result<V3, Error> {
        let mut o = self.zeros();
        for i in 0..3 {
            o[i] = match local_index(&t[i]) {
                Some(c) => self.g.var(Var::Coord(c)),
                None => self.ast(&t[i])?,
            };
        }
        Ok(o)
    }

    /// The matrix of a rotation factor about axis 0 (X), 1 (Y) or 2 (Z) by `angle`.
    pub(super) fn rotation(&mut self, axis: usize, angle: Angle) -> M3 {
        let (s, c) = match angle {
            Angle::Coord(q) => (self.g.var(Var::Sin(q)), self.g.var(Var::Cos(q))),
            Angle::Param(p) => (self.g.var(Var::SinP(p)), self.g.var(Var::CosP(p))),
            Angle::NegParam(p) => {
                let s = self.g.var(Var::SinP(p));
                (self.g.neg(s), self.g.var(Var::CosP(p)))
            }
            Angle::Quarter(k) => {
                let (s, c) = Angle::quarter(k);
                (self.g.int(s), self.g.int(c))
            }
        };
        let mut r = self.identity();
        let (i, j) = plane(axis);
        let ns = self.g.neg(s);
        r[i][i] = c;
        r[j][j] = c;
        r[i][j] = ns;
        r[j][i] = s;
        r
    }

    /// Frame `to` seen from frame `from`: `(R, o)` with `x_from = R x_to + o`, where `to`'s
    /// product starts from `from` (directly or through the frames it names first): the
    /// factors between them composed, without a rotation from the ground. `None` where `to`
    /// does not descend from `from`.
    pub(super) fn relative(&mut self, from: usize, to: usize) -> Result<Option<(M3, V3)>, Error> {
        let Some(hops) = self.hops(from, to)? else {
            return Ok(None);
        };
        let (mut r, mut o) = (self.identity(), self.zeros());
        for h in hops {
            match h {
                Hop::Shift(t) => {
                    let rt = self.mat_vec(&r, &t);
                    o = self.add3(&o, &rt);
                }
                Hop::Turn { r: b, .. } => r = self.mat_mul(&r, &b),
            }
        }
        Ok(Some((r, o)))
    }

    /// The factors from frame `from` to frame `to`, outermost first, each a turn or a shift:
    /// `x_from = h₁(h₂(… h_k(x_to)))` — what [`Builder::relative`] composes, kept apart so that
    /// a spatial inertia carried through them meets each sparse factor on its own (a joint's
    /// one-axis turn, an offset) rather than their dense product. `None` where `to` does not
    /// descend from `from`.
    pub(super) fn hops(&mut self, from: usize, to: usize) -> Result<Option<Vec<Hop>>, Error> {
        if from == to {
            return Ok(Some(Vec::new()));
        }
        let factors = &self.model.frames[to].factors;
        let Some(Factor::Frame(first)) = factors.first() else {
            return Ok(None);
        };
        let Some(mut out) = self.hops(from, *first)? else {
            return Ok(None);
        };
        for (f, _) in self.free_factors(self.primitive_factors(&factors[1..], false)) {
            match f {
                Factor::Free(k) => {
                    let placed = self.placement(k);
                    out.push(Hop::Shift(placed.o));
                    out.push(Hop::Turn {
                        r: placed.r,
                        spin: None,
                    });
                }
                Factor::Trans(t) => out.push(Hop::Shift(self.local_slide(&t)?)),
                Factor::Rot(axis, angle) => {
                    let r = self.rotation(axis, angle);
                    let spin = match angle {
                        Angle::Quarter(_) => None,
                        _ => {
                            let (i, j) = plane(axis);
                            Some((axis, r[j][i], r[i][i]))
                        }
                    };
                    out.push(Hop::Turn { r, spin });
                }
                Factor::Frame(_) => return Ok(None),
            }
        }
        Ok(Some(out))
    }

    /// Composes a run of constant factors (parameter offsets and angles, quarter turns) onto
    /// `pose`. With two or more rotations by parameters (a URDF origin's rpy) the run's product
    /// is formed first — constants, which code generation hoists — and the moving frame is
    /// multiplied by it once; otherwise factor by factor, each sparse.
    pub(super) fn constant_run(&mut self, pose: &Pose, run: &mut Vec<(Pose, bool)>) -> Pose {
        let mut out = *pose;
        if run.iter().filter(|(_, by_parameter)| *by_parameter).count() >= 2 {
            let mut product = run[0].0;
            for (f, _) in &run[1..] {
                product = self.compose(&product, f);
            }
            out = self.compose(&out, &product);
        } else {
            for (f, _) in run.iter() {
                out = self.compose(&out, f);
            }
        }
        run.clear();
        out
    }

    pub(super) fn inertia(&mut self, b: &crate::model::Body) -> Result<M3, Error> {
        let d = self.vec3(&b.inertia)?;
        let p = match &b.products {
            Some(p) => self.vec3(p)?,
            None => self.zeros(),
        };
        Ok([[d[0], p[0], p[1]], [p[0], d[1], p[2]], [p[1], p[2], d[2]]])
    }

    /// Contact speeds and accelerations in terms of the generalized ones.
    pub(super) fn contact(&mut self) -> Result<ContactRates, Error> {
        let mut map = HashMap::new();
        let mut rates = Vec::new();
        for c in &self.model.constraints {
            let r = self.ast(&c.rate)?;
            let a = self.g.dt(r)?;
            map.insert(Var::Rate(c.coord), r);
            map.insert(Var::Accel(c.coord), a);
            rates.push((c.coord, r));
        }
        // A rate that depends on a contact coordinate (the heading of a rolling base) brings
        // that coordinate's rate into its derivative: eliminated too.
        let n = self.model.n();
        for &(k, r) in &rates {
            let on_contact = self.g.reachable(&[r]).into_iter().any(|id| {
                matches!(self.g.node(id), Node::Var(Var::Sin(i) | Var::Cos(i) | Var::Coord(i)) if i >= n)
            });
            if on_contact {
                let a = self.g.substitute(&[map[&Var::Accel(k)]], &map)[0];
                map.insert(Var::Accel(k), a);
            }
        }
        Ok((map, rates))
    }

    pub(super) fn kinematics(
        &mut self,
        frames: &[Pose],
        contact: &HashMap<Var, Id>,
    ) -> Result<Vec<Kin>, Error> {
        let model = self.model;
        let mut out = Vec::with_capacity(model.bodies.len());
        // Where a contact coordinate turns a frame (a heading of the rolling base), Lagrange's
        // `T` needs the angular velocities with the contact speeds still free, as the
        // velocities are: the frames once more without the substitution.
        let n = model.n();
        let turns =
            (0..model.frames.len()).any(|f| model.rotations(f).iter().any(|&(_, q)| q >= n));
        let free = match turns {
            true => Some(self.frames(&HashMap::new())?),
            false => None,
        };
        for b in &model.bodies {
            let pose = frames[b.frame];
            let p = match &b.com {
                None => pose.o,
                Some(c) => {
                    let c = self.vec3(c)?;
                    let rc = self.mat_vec(&pose.r, &c);
                    self.add3(&pose.o, &rc)
                }
            };
            // Ground axes: gravity's partials simplify best from d/dt of the position (at a
            // free joint's instant its motion is in its frame's rates: below).
            let at_instant = !self.chart && !model.free.is_empty();
            let mut v_free = match at_instant {
                true => self.zeros(),
                false => self.dt3(&p)?,
            };
            let mut v = self.subst3(&v_free, contact);
            let mut omega = pose.w;
            if let Some(s) = &b.spin {
                let u = self.g.var(Var::Rate(s.coord));
                omega[s.axis] = self.g.add(omega[s.axis], u);
            }
            let omega_free = match &free {
                None => omega,
                Some(f) => {
                    let mut w = f[b.frame].w;
                    if let Some(s) = &b.spin {
                        let u = self.g.var(Var::Rate(s.coord));
                        w[s.axis] = self.g.add(w[s.axis], u);
                    }
                    w
                }
            };
            let omega = self.subst3(&omega, contact);
            let frame = self.subst3(&pose.w, contact);
            // In the body's frame: v = v_o + ω × c, a = a_o + α × c + ω × (ω × c) (the frame's
            // ω and α; the centre is fixed in the frame).
            let (v_body, a_body) = match &b.com {
                None => (pose.v, pose.a),
                Some(c) => {
                    let c = self.vec3(c)?;
                    let wc = self.cross(&pose.w, &c);
                    let v = self.add3(&pose.v, &wc);
                    let alc = self.cross(&pose.al, &c);
                    let wwc = self.cross(&pose.w, &wc);
                    let a = self.add3(&pose.a, &alc);
                    (v, self.add3(&a, &wwc))
                }
            };
            if at_instant {
                v = self.mat_vec(&pose.r, &v_body);
                v_free = v;
            }
            // d/dt of the body's ω components: the frame's α (the rate of its own ω
            // components), plus the rotor's spin acceleration about its axis.
            let mut omega_rate = pose.al;
            if let Some(s) = &b.spin {
                let ud = self.g.var(Var::Accel(s.coord));
                omega_rate[s.axis] = self.g.add(omega_rate[s.axis], ud);
            }
            let omega_rate = self.subst3(&omega_rate, contact);
            // The centre's acceleration in ground axes (for the reactions).
            let a = self.mat_vec(&pose.r, &a_body);
            let mut force = self.vec3(&b.force)?;
            let mut torque = self.vec3(&b.torque)?;
            // Loads in ground axes, turned into the body's: `Rᵀ F`, `Rᵀ T + (x − c) × Rᵀ F`
            // (in the free base's frame, `R` is the base's then the body's in it).
            for w in &b.world_loads {
                let mut f = self.vec3(&w.force)?;
                let mut t = self.vec3(&w.torque)?;
                if self.base_frame {
                    let base = self.quaternion_rotation(0);
                    f = self.mat_t_vec(&base, &f);
                    t = self.mat_t_vec(&base, &t);
                }
                let f = self.mat_t_vec(&pose.r, &f);
                let t = self.mat_t_vec(&pose.r, &t);
                force = self.add3(&force, &f);
                torque = self.add3(&torque, &t);
                if let Some(at) = &w.at {
                    let x = self.vec3(at)?;
                    let c = match &b.com {
                        Some(c) => self.vec3(c)?,
                        None => self.zeros(),
                    };
                    let arm = self.sub3(&x, &c);
                    let m = self.cross(&arm, &f);
                    torque = self.add3(&torque, &m);
                }
            }
            let force_ground = self.mat_vec(&pose.r, &force);
            out.push(Kin {
                v_body,
                a_body,
                omega_rate,
                mass: self.ast(&b.mass)?,
                inertia: self.inertia(b)?,
                p,
                v,
                a,
                v_free,
                omega,
                omega_free,
                frame,
                torque,
                force,
                force_ground,
                spin: b.spin.as_ref().map(|s| (s.coord, s.axis)),
                centre: match &b.com {
                    Some(c) => self.vec3(c)?,
                    None => self.zeros(),
                },
            });
        }
        Ok(out)
    }
}

/// A free joint's local coordinate `c` in a `Trans` factor: a marker no model expression can
/// spell (an identifier with a space), read by [`Builder::local_slide`] as `Var::Coord(c)`.
fn local_coordinate(c: usize) -> Ast {
    Ast::Ident(format!("local {c}"), 0)
}

fn local_index(a: &Ast) -> Option<usize> {
    match a {
        Ast::Ident(n, _) => n.strip_prefix("local ")?.parse().ok(),
        _ => None,
    }
}

/// The rotation of free joint `k`'s unit quaternion `Var::Pose(7 k + 3 ..)`, rows: `I + 2 [[−(y²
/// + z²), xy − zw, xz + yw], [xy + zw, −(x² + z²), yz − xw], [xz − yw, yz + xw, −(x² + y²)]]`
/// (the identity test samples unit quaternions; the generated code refuses others). Shared
/// by the derivation and the tangent-space derivatives (`Lowered::partial_q`).
pub fn quaternion_rotation(g: &mut Graph, k: usize) -> [[Id; 3]; 3] {
    let p: Vec<Id> = (3..7).map(|i| g.var(Var::Pose(7 * k + i))).collect();
    let (x, y, z, w) = (p[0], p[1], p[2], p[3]);
    let (xx, yy, zz) = (g.mul(x, x), g.mul(y, y), g.mul(z, z));
    let (xy, xz, yz) = (g.mul(x, y), g.mul(x, z), g.mul(y, z));
    let (xw, yw, zw) = (g.mul(x, w), g.mul(y, w), g.mul(z, w));
    let two = g.int(2);
    // (i, j) ↦ (a, b, sign of b) of the bracket's entry.
    let entries = [
        [(yy, zz, 1), (xy, zw, -1), (xz, yw, 1)],
        [(xy, zw, 1), (xx, zz, 1), (yz, xw, -1)],
        [(xz, yw, -1), (yz, xw, 1), (xx, yy, 1)],
    ];
    std::array::from_fn(|i| {
        std::array::from_fn(|j| {
            let (a, b, sign) = entries[i][j];
            let b = if sign < 0 { g.neg(b) } else { b };
            let sum = g.add(a, b);
            let t = g.mul(two, sum);
            match i == j {
                true => {
                    let one = g.one();
                    g.sub(one, t)
                }
                false => t,
            }
        })
    })
}

/// The plane a turn about axis `axis` turns, in the order its matrix takes: `(i, j)` with
/// `R_ij = −sin`, `R_ji = sin`.
pub(super) fn plane(axis: usize) -> (usize, usize) {
    match axis {
        0 => (1, 2),
        1 => (2, 0),
        _ => (0, 1),
    }
}
