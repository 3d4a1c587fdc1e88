//! The joints' reaction forces (Newton's equation of each joint's subtree) and moments, and
//! the wheels' contact forces in their multipliers.

use super::*;

impl Builder<'_> {
    /// The wheels' contact forces in their multipliers: the rows of `A` are, per wheel, the
    /// contact point's velocity in the wheel's axes (three) or, for a wheel its frames keep on
    /// the ground, along `k × e` and `k × (k × e)` (two, `e` the axle), so `Aᵀ λ` is the virtual
    /// power of the force `Σ λ_r d_r` at the contact point (in the order of the rows kept, `kept`: see
    /// [`Builder::independent_wheel_rows`]). Also how many multipliers they take.
    pub(super) fn wheel_forces(
        &mut self,
        contacts: &[Contact],
        frames: &[Pose],
        kept: &[bool],
        split: Option<&[Vec<Rational>]>,
    ) -> (Vec<WheelForce>, usize) {
        let model = self.model;
        let mut out = Vec::new();
        let count = kept.iter().filter(|&&k| k).count();
        let multipliers: Vec<Id> = (0..count).map(|k| self.g.var(Var::Multiplier(k))).collect();
        // Each row's multiplier: its own where it is kept; with a dependent row, the
        // minimum-norm split of the kept ones over all rows where it is known (`split`: per
        // row, over the kept ones), else nothing (its force stays with the first row that
        // says it).
        let mut row_multiplier = Vec::with_capacity(kept.len());
        let mut next = 0;
        for (r, &keep) in kept.iter().enumerate() {
            let m = match split {
                Some(p) => {
                    let mut sum = self.g.zero();
                    for (k, &coef) in p[r].iter().enumerate() {
                        if !coef.is_zero() {
                            let c = self.g.num(coef);
                            let t = self.g.mul(c, multipliers[k]);
                            sum = self.g.add(sum, t);
                        }
                    }
                    sum
                }
                None if keep => multipliers[next],
                None => self.g.zero(),
            };
            if keep {
                next += 1;
            }
            row_multiplier.push(m);
        }
        let mut row = 0;
        for (w, c) in model.wheels.iter().zip(contacts) {
            let grounded = crate::constrained::identically_zero(&self.g, model, c.height);
            let mut lambda = self.zeros();
            for (k, l) in lambda
                .iter_mut()
                .enumerate()
                .take(if grounded { 2 } else { 3 })
            {
                if let Some(&m) = row_multiplier.get(row + k) {
                    *l = m;
                }
            }
            row += if grounded { 2 } else { 3 };
            // A grounded wheel's rows are along d₁ = k × e and d₂ = k × d₁ (e the axle, ground
            // axes; see `constrained::wheel_velocity_rows`).
            let force = match grounded {
                true => {
                    let e: V3 = std::array::from_fn(|i| c.rotation[i][c.axle]);
                    let z = self.g.zero();
                    let d1 = [self.g.neg(e[1]), e[0], z];
                    let d2 = [self.g.neg(e[0]), self.g.neg(e[1]), z];
                    let f1 = self.scale3(lambda[0], &d1);
                    let f2 = self.scale3(lambda[1], &d2);
                    self.add3(&f1, &f2)
                }
                false => self.mat_vec(&c.rotation, &lambda),
            };
            let centre = frames[model.bodies[w.body].frame].o;
            let point = self.add3(&centre, &c.arm);
            out.push(WheelForce {
                body: w.body,
                point,
                force,
                torque: None,
            });
        }
        (out, count)
    }

    /// Per joint, Newton's equation of the subtree it carries: the force on the child (the
    /// wheels' contact forces in it included).
    pub(super) fn reactions(
        &mut self,
        kin: &[Kin],
        frames: &[Pose],
        gravity: &V3,
        wheels: &[WheelForce],
    ) -> Vec<[Id; 3]> {
        let model = self.model;
        let mut out = Vec::with_capacity(model.joints.len());
        for joint in &model.joints {
            let inside = subtree(model, joint.child);
            let mut f = self.zeros();
            for (_, k) in kin.iter().enumerate().filter(|(b, _)| inside[*b]) {
                let carried = self.carried_force(k, gravity);
                f = self.add3(&f, &carried);
            }
            for w in wheels.iter().filter(|w| inside[w.body]) {
                let nf = std::array::from_fn(|i| self.g.neg(w.force[i]));
                f = self.add3(&f, &nf);
            }
            let local = self.mat_t_vec(&frames[joint.at].r, &f);
            out.push(local);
        }
        out
    }

    /// What a joint must carry for one body of its subtree by Newton's equation: `m (a − g)`
    /// less the applied force (ground axes).
    pub(super) fn carried_force(&mut self, k: &Kin, gravity: &V3) -> V3 {
        let mf = self.weight_and_inertia(k, gravity);
        let nf = std::array::from_fn(|i| self.g.neg(k.force_ground[i]));
        self.add3(&mf, &nf)
    }

    /// `m (a − g)` of one body (ground axes): Newton's equation without the applied force.
    pub(super) fn weight_and_inertia(&mut self, k: &Kin, gravity: &V3) -> V3 {
        let ng = std::array::from_fn(|i| self.g.neg(gravity[i]));
        let acc = self.add3(&k.a, &ng);
        self.scale3(k.mass, &acc)
    }

    /// `I ω̇ + Ω × I ω` of one body (its axes; Ω its frame's angular velocity, which a rotor's
    /// spin leaves out): the rate of its angular momentum about its centre.
    pub(super) fn angular_momentum_rate(&mut self, k: &Kin) -> V3 {
        let i_rate = self.mat_vec(&k.inertia, &k.omega_rate);
        let i_omega = self.mat_vec(&k.inertia, &k.omega);
        let gyro = self.cross(&k.frame, &i_omega);
        self.add3(&i_rate, &gyro)
    }

    /// Per joint, the moment its parent exerts on the subtree it carries, about the joint's
    /// point, along each axis of its frame `at` about which the child cannot turn relative to
    /// the parent (the relative angular velocity's component is identically zero): Euler's
    /// equation of the subtree, `Σ [R (I ω̇ + ω × I ω) + (p − o) × m (a − g) − R τ − (p − o) × F]`.
    /// Named `<joint>_MX`, `_MY`, `_MZ`; a free axis has no reaction moment (its component is
    /// zero by the equations of motion, not identically).
    pub(super) fn reaction_moments(
        &mut self,
        kin: &[Kin],
        frames: &[Pose],
        gravity: &V3,
        wheels: &[WheelForce],
    ) -> Result<Vec<(String, Id)>, Error> {
        let model = self.model;
        let mut out = Vec::new();
        // The contact coordinates place the whole mechanism on the ground: the arms from a
        // joint's point to the centres do not depend on them (checked), the generated
        // functions do not take them.
        let zero = self.g.zero();
        let placed: HashMap<Var, Id> = (model.n()..model.coords.len())
            .map(|i| (Var::Coord(i), zero))
            .collect();
        for joint in &model.joints {
            let at = frames[joint.at];
            // The child's angular velocity relative to the parent, in the axes of `at`: the
            // child's own (a rotor's spin included), the parent's frame's (a child hangs from
            // the frames, not from a spinning rotor).
            let child = &model.bodies[joint.child];
            let wc = self.mat_vec(&frames[child.frame].r, &kin[joint.child].omega);
            let rel = match joint.parent {
                None => wc,
                Some(p) => {
                    let wp = self.mat_vec(&frames[model.bodies[p].frame].r, &kin[p].frame);
                    std::array::from_fn(|i| self.g.sub(wc[i], wp[i]))
                }
            };
            let rel = self.mat_t_vec(&at.r, &rel);
            let blocked: Vec<usize> = (0..3)
                .filter(|&k| {
                    self.g.is_zero(rel[k])
                        || identity::agree(&self.g, &[((), rel[k], zero)], POINTS).is_ok()
                })
                .collect();
            if blocked.is_empty() {
                continue;
            }
            let inside = subtree(model, joint.child);
            let mut m = self.zeros();
            for (b, k) in kin.iter().enumerate().filter(|(b, _)| inside[*b]) {
                let r = frames[model.bodies[b].frame].r;
                // The rate of angular momentum about the centre, less the applied torque.
                let euler = self.angular_momentum_rate(k);
                let nt = std::array::from_fn(|i| self.g.neg(k.torque[i]));
                let net = self.add3(&euler, &nt);
                let net = self.mat_vec(&r, &net);
                m = self.add3(&m, &net);
                // The moment about the joint's point of what Newton's equation leaves.
                let f = self.carried_force(k, gravity);
                let no = std::array::from_fn(|i| self.g.neg(at.o[i]));
                let arm = self.add3(&k.p, &no);
                let local_arm = self.subst3(&arm, &placed);
                if !placed.is_empty() {
                    let pairs: Vec<_> = (0..3).map(|i| ((), arm[i], local_arm[i])).collect();
                    if identity::agree(&self.g, &pairs, POINTS).is_err() {
                        return Err(Error::Derivation(format!(
                            "{}: joint '{}': the arm from its point to body '{}' depends on \
                             the contact coordinates, which should only place the mechanism on \
                             the ground",
                            model.file.display(),
                            joint.name,
                            model.bodies[b].name
                        )));
                    }
                }
                let mo = self.cross(&local_arm, &f);
                m = self.add3(&m, &mo);
            }
            // Less the moments of the constraint forces (and couples) in the subtree.
            for w in wheels.iter().filter(|w| inside[w.body]) {
                let no = std::array::from_fn(|i| self.g.neg(at.o[i]));
                let arm = self.add3(&w.point, &no);
                let arm = self.subst3(&arm, &placed);
                let mut mo = self.cross(&arm, &w.force);
                if let Some(t) = &w.torque {
                    mo = self.add3(&mo, t);
                }
                let nmo = std::array::from_fn(|i| self.g.neg(mo[i]));
                m = self.add3(&m, &nmo);
            }
            let local = self.mat_t_vec(&at.r, &m);
            for k in blocked {
                out.push((format!("{}_M{}", joint.name, ["X", "Y", "Z"][k]), local[k]));
            }
        }
        Ok(out)
    }
}

/// The bodies a joint's child carries (itself included), through the joints below it.
fn subtree(model: &Model, child: usize) -> Vec<bool> {
    let mut inside = vec![false; model.bodies.len()];
    inside[child] = true;
    // Joints list parents before children or not: repeat until nothing changes.
    loop {
        let mut changed = false;
        for j in &model.joints {
            if let Some(p) = j.parent {
                if inside[p] && !inside[j.child] {
                    inside[j.child] = true;
                    changed = true;
                }
            }
        }
        if !changed {
            return inside;
        }
    }
}

/// The joints' reaction moments of a model (see `Builder::reaction_moments`), built into
/// `graph`: how the expanded form's IR gets them from the same kinematics. The expanded form
/// has no rolling wheels (a model with them is derived in structured form): none for one.
pub fn reaction_moments(model: &Model, graph: &mut Graph) -> Result<Vec<(String, Id)>, Error> {
    if model.constrained() {
        return Ok(Vec::new());
    }
    let mut b = Builder {
        model,
        g: std::mem::take(graph),
        base_frame: false,
        chart: false,
    };
    let result = (|| {
        let gravity = b.vec3(&model.gravity)?;
        let (contact, _) = b.contact()?;
        let frames = b.frames(&contact)?;
        let kin = b.kinematics(&frames, &contact)?;
        b.reaction_moments(&kin, &frames, &gravity, &[])
    })();
    *graph = b.g;
    result
}
