//! The wheels' contact with the ground: the lowest rim point, its height (a holonomic
//! constraint), its velocity and the velocity constraints' bias.

use super::*;

impl Builder<'_> {
    /// Each `[[wheels]]` entry's contact: height, velocity of the material point, its bias.
    pub(super) fn contacts(&mut self, kin: &[Kin], frames: &[Pose]) -> Result<Vec<Contact>, Error> {
        let model = self.model;
        let mut out = Vec::new();
        for w in &model.wheels {
            let body = &model.bodies[w.body];
            let pose = frames[body.frame];
            let k = &kin[w.body];
            let r = self.ast(&w.radius)?;
            let e: V3 = std::array::from_fn(|i| pose.r[i][w.axle]);
            let ez2 = self.g.mul(e[2], e[2]);
            let one = self.g.one();
            let rad = self.g.sub(one, ez2);
            let s = self.g.sqrt(rad);
            let inv_s = self.g.inv(s)?;
            let rs = self.g.mul(r, s);
            let height = self.g.sub(pose.o[2], rs);
            // d = (e_z e − k) / s, the unit vector from the centre to the contact. The material
            // point v_c + ω × (r d), in the wheel's own axes, where the centre's
            // velocity and ω already are: d there is (e_z e − k_w) / s with e the axle and
            // k_w = Rᵀ k the vertical (few operations, and cheap to differentiate).
            let k_w: V3 = std::array::from_fn(|i| pose.r[2][i]);
            let mut d_w: V3 = std::array::from_fn(|i| self.g.neg(k_w[i]));
            d_w[w.axle] = self.g.add(d_w[w.axle], e[2]);
            let rd_w = self.scale3(r, &d_w);
            let rd_w = self.scale3(inv_s, &rd_w);
            let w_rd = self.cross(&k.omega, &rd_w);
            let velocity = self.add3(&pose.v, &w_rd);
            // b = d/dt of those components at u̇ = 0, by the same recursion instead of
            // differentiating them: v̇_o = a_o − ω_f × v_o, k̇_w = −ω_f × k_w, so
            // ė_z = k̇_w[axle], ṡ = −e_z ė_z / s, ḋ = (ė_z e − k̇_w)/s − d ṡ/s.
            let no_accel = self.no_accel();
            let a_o = self.subst3(&pose.a, &no_accel);
            let w_rate = self.subst3(&k.omega_rate, &no_accel);
            let wv = self.cross(&pose.w, &pose.v);
            let nwv = std::array::from_fn(|i| self.g.neg(wv[i]));
            let vo_rate = self.add3(&a_o, &nwv);
            let wk = self.cross(&pose.w, &k_w);
            let k_rate: V3 = std::array::from_fn(|i| self.g.neg(wk[i]));
            let ez_rate = k_rate[w.axle];
            let ez_ezr = self.g.mul(e[2], ez_rate);
            let p = self.g.mul(ez_ezr, inv_s);
            let s_rate = self.g.neg(p);
            let mut n_rate = k_rate.map(|x| self.g.neg(x));
            n_rate[w.axle] = self.g.add(n_rate[w.axle], ez_rate);
            let d_w_unit = self.scale3(inv_s, &d_w);
            let t1 = self.scale3(inv_s, &n_rate);
            let f = self.g.mul(s_rate, inv_s);
            let t2 = self.scale3(f, &d_w_unit);
            let nt2: V3 = std::array::from_fn(|i| self.g.neg(t2[i]));
            let d_rate = self.add3(&t1, &nt2);
            let rd_rate = self.scale3(r, &d_rate);
            let b1 = self.cross(&w_rate, &rd_w);
            let b2 = self.cross(&k.omega, &rd_rate);
            let bias = self.add3(&vo_rate, &b1);
            let bias = self.add3(&bias, &b2);
            let arm = self.mat_vec(&pose.r, &rd_w);
            out.push(Contact {
                height,
                velocity,
                bias,
                rotation: pose.r,
                frame_rate: pose.w,
                arm,
                axle: w.axle,
            });
        }
        Ok(out)
    }
}
