//! Free joints at the instant. The derivation places a free joint's body at its configuration
//! of the instant (`Var::Pose`, constant) times six local coordinates, `Trans(vx, vy, vz) ·
//! RotX(wx) · RotY(wy) · RotZ(wz)`, and derives as for any coordinates. At the instant the
//! local coordinates are zero and their rates are the joint's speeds (the body's linear and
//! angular velocity in its own axes, Pinocchio's); their second derivatives are the speeds'
//! rates less a product of speeds, `q̈ = u̇ − h(u)`. [`Builder::at_instant`] is that
//! substitution; applied to every result it gives the equations in `q = [x, y, z, qx, qy, qz,
//! qw, ...]` and the speeds, with no angle of the base anywhere (no gimbal lock).

use super::*;

impl Builder<'_> {
    /// Whether a model derives in its free base's frame: one free joint that carries every
    /// body. Its equations in body-axes speeds do not depend on where the base is, only on
    /// gravity's direction in its axes, so the derivation places the base at the origin,
    /// unturned, with gravity `Rᵀ g` (`R` of its quaternion): every frame's rotation then
    /// starts from the base's instead of a dense product with `R` (Pinocchio's link frames'
    /// saving), and only the energy's `−m g·p` needs the position.
    pub(super) fn in_base_frame(model: &Model) -> bool {
        let [free] = model.free.as_slice() else {
            return false;
        };
        (0..model.bodies.len()).all(|b| {
            let mut at = Some(b);
            for _ in 0..=model.joints.len() {
                match at {
                    Some(x) if x == free.body => return true,
                    Some(x) => at = model.inbound(x).and_then(|j| j.parent),
                    None => return false,
                }
            }
            false
        })
    }

    /// Gravity in the derivation's axes: the ground's, or the base's ([`Builder::in_base_frame`]).
    pub(super) fn gravity(&mut self) -> Result<V3, Error> {
        let g = self.vec3(&self.model.gravity)?;
        if !self.base_frame {
            return Ok(g);
        }
        let r = self.quaternion_rotation(0);
        Ok(self.mat_t_vec(&r, &g))
    }

    /// `T + V` in the ground's frame: in the base's, `V` lacks `−m g·p` of the base's position
    /// `p` (`m` the total mass).
    pub(super) fn world_energy(&mut self, energy: Id) -> Result<Id, Error> {
        if !self.base_frame {
            return Ok(energy);
        }
        let g = self.vec3(&self.model.gravity)?;
        let p: V3 = std::array::from_fn(|i| self.g.var(Var::Pose(i)));
        let gp = self.g.dot(&g, &p);
        let mut mass = self.g.zero();
        for b in &self.model.bodies {
            let m = self.ast(&b.mass)?;
            mass = self.g.add(mass, m);
        }
        let v = self.g.mul(mass, gp);
        Ok(self.g.sub(energy, v))
    }

    /// Per free joint's local coordinate `c + i`, `h_i` of `q̈ = u̇ − h`: the rate of the
    /// speeds' components at `q̈ = 0`, local coordinates zero — for the angular speeds the
    /// relative angular acceleration `α`, for the linear ones `a − ω × v` (the rate of the
    /// own-axes components of the origin's velocity).
    fn free_bias(&mut self) -> Vec<(usize, Id)> {
        let mut out = Vec::new();
        for f in &self.model.free {
            let c = f.coord;
            let mut pose = self.still_pose();
            for i in 0..3 {
                let mut slide = self.still_pose();
                slide.o[i] = self.g.var(Var::Coord(c + i));
                slide.v[i] = self.g.var(Var::Rate(c + i));
                slide.a[i] = self.g.var(Var::Accel(c + i));
                pose = self.compose(&pose, &slide);
            }
            for i in 0..3 {
                let mut turn = self.still_pose();
                turn.r = self.rotation(i, Angle::Coord(c + 3 + i));
                turn.w[i] = self.g.var(Var::Rate(c + 3 + i));
                turn.al[i] = self.g.var(Var::Accel(c + 3 + i));
                pose = self.compose(&pose, &turn);
            }
            let wv = self.cross(&pose.w, &pose.v);
            let lin = self.sub3(&pose.a, &wv);
            let still = self.local_zero(true);
            let lin = self.subst3(&lin, &still);
            let ang = self.subst3(&pose.al, &still);
            for i in 0..3 {
                out.push((c + i, lin[i]));
                out.push((c + 3 + i, ang[i]));
            }
        }
        out
    }

    /// The identity, at rest.
    fn still_pose(&mut self) -> Pose {
        Pose {
            r: self.identity(),
            o: self.zeros(),
            w: self.zeros(),
            v: self.zeros(),
            al: self.zeros(),
            a: self.zeros(),
        }
    }

    /// `M q̈ + C + G = Q` at the instant: `M u̇ + (C − M h) + G = Q` (see
    /// [`Builder::at_instant`]).
    pub(super) fn rows_at_instant(&mut self, map: &HashMap<Var, Id>, rows: &mut Rows) {
        let bias = self.free_bias();
        for row in rows.mass.iter_mut() {
            self.read_at_instant(map, row);
        }
        self.read_at_instant(map, &mut rows.coriolis);
        self.read_at_instant(map, &mut rows.gravity);
        self.read_at_instant(map, &mut rows.forces);
        for (i, c) in rows.coriolis.iter_mut().enumerate() {
            for &(j, h) in &bias {
                let mh = self.g.mul(rows.mass[i][j], h);
                *c = self.g.sub(*c, mh);
            }
        }
    }

    /// The local coordinates zero (their sines 0, cosines 1), and with `still` their
    /// accelerations too.
    pub(super) fn local_zero(&mut self, still: bool) -> HashMap<Var, Id> {
        let (z, o) = (self.g.zero(), self.g.one());
        let mut map = HashMap::new();
        for f in &self.model.free {
            for i in f.coord..f.coord + 6 {
                map.insert(Var::Coord(i), z);
                map.insert(Var::Sin(i), z);
                map.insert(Var::Cos(i), o);
                if still {
                    map.insert(Var::Accel(i), z);
                }
            }
        }
        map
    }

    /// The substitution that reads a result at the instant: local coordinates zero, and
    /// their accelerations `u̇ − h(u)` (`Var::Accel` of a free joint's local coordinate then
    /// stands for its speed's rate). Empty without free joints.
    pub(super) fn at_instant(&mut self) -> HashMap<Var, Id> {
        let bias = self.free_bias();
        let mut map = self.local_zero(false);
        for (i, h) in bias {
            let a = self.g.var(Var::Accel(i));
            map.insert(Var::Accel(i), self.g.sub(a, h));
        }
        map
    }

    /// `ids` at the instant (see [`Builder::at_instant`]), in place.
    pub(super) fn read_at_instant(&mut self, map: &HashMap<Var, Id>, ids: &mut [Id]) {
        if map.is_empty() {
            return;
        }
        let out = self.g.substitute(ids, map);
        ids.copy_from_slice(&out);
    }
}
