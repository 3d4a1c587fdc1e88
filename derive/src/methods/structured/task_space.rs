//! Task-space kinematics for controllers: each output frame's placement, Jacobian and
//! acceleration bias, the centre of mass with its Jacobian, and the centroidal momentum
//! matrix — all in ground (world) axes, Pinocchio's `LOCAL_WORLD_ALIGNED` convention. They
//! are read off the one recursive pass of [`Builder::frames`] (each frame built from its
//! parent's), so no frame is derived twice; a Jacobian column is a partial derivative of the
//! frame's velocity, taken node by node.

use super::*;

/// One output frame: `R` (row-major, frame to ground), its origin `p`, the Jacobian `J`
/// (6 × n row-major: the origin's linear velocity, then the angular velocity, per speed) and
/// the bias `J̇ u` (the origin's classical acceleration and the angular acceleration at
/// `u̇ = 0`).
#[derive(Clone, Debug)]
pub struct FrameRoots {
    pub rotation: [Id; 9],
    pub origin: [Id; 3],
    pub jacobian: Vec<Id>,
    pub bias: [Id; 6],
}

/// The task-space kinematics of a model (see the module doc), as graph roots in `q` (and `u`
/// for the biases).
#[derive(Clone, Debug)]
pub struct TaskSpace {
    /// Per entry of `Model::frames_out`, in order.
    pub frames: Vec<FrameRoots>,
    /// The centre of mass of all bodies.
    pub com: [Id; 3],
    /// `∂ċ/∂u`, 3 × n row-major.
    pub com_jacobian: Vec<Id>,
    /// Pinocchio's `Ag`: the linear momentum and the angular momentum about the centre of
    /// mass per speed, 6 × n row-major.
    pub centroidal: Vec<Id>,
}

/// The task-space kinematics of `model`, built into `graph` (either form's IR: the
/// kinematics are the structured ones, whichever form derived the equations). `None` for a
/// model with contact coordinates (a rolling base: its placements would depend on the
/// contact point's `x, y`, which are not in `q`) or without mass.
pub fn task_space(model: &Model, graph: &mut Graph) -> Result<Option<TaskSpace>, Error> {
    if model.coords.len() > model.n() {
        return Ok(None);
    }
    let mut b = Builder {
        model,
        g: std::mem::take(graph),
    };
    let result = (|| {
        let (contact, _) = b.contact()?;
        let frames = b.frames(&contact)?;
        let kin = b.kinematics(&frames, &contact)?;
        b.task_space(&frames, &kin)
    })();
    *graph = b.g;
    result
}

impl Builder<'_> {
    fn task_space(&mut self, frames: &[Pose], kin: &[Kin]) -> Result<Option<TaskSpace>, Error> {
        let model = self.model;
        let n = model.n();
        let still = self.no_accel();
        let mut out = Vec::with_capacity(model.frames_out.len());
        for f in &model.frames_out {
            let pose = frames[f.frame];
            // World axes: R times the own-axes rates.
            let v = self.mat_vec(&pose.r, &pose.v);
            let w = self.mat_vec(&pose.r, &pose.w);
            let mut jacobian = vec![0; 6 * n];
            for (row, x) in v.iter().chain(&w).enumerate() {
                for j in 0..n {
                    jacobian[row * n + j] = self.g.partial(*x, Var::Rate(j))?;
                }
            }
            let a = self.subst3(&pose.a, &still);
            let al = self.subst3(&pose.al, &still);
            let a = self.mat_vec(&pose.r, &a);
            let al = self.mat_vec(&pose.r, &al);
            let r = pose.r;
            out.push(FrameRoots {
                rotation: [
                    r[0][0], r[0][1], r[0][2], r[1][0], r[1][1], r[1][2], r[2][0], r[2][1], r[2][2],
                ],
                origin: pose.o,
                jacobian,
                bias: [a[0], a[1], a[2], al[0], al[1], al[2]],
            });
        }
        // Centre of mass: Σ m p / Σ m, the reciprocal of the total mass a parameter of its own
        // (`Model::total_mass_index`), computed once with the model's constants.
        if model.total_mass().is_zero() {
            return Ok(None);
        }
        let inv = self.g.var(Var::InvP(model.total_mass_index()));
        let mut moment = self.zeros();
        // Per speed: the linear momentum Σ m ∂v/∂u_j and Σ (p × m ∂v/∂u_j + R I ∂ω/∂u_j).
        let mut linear = vec![self.zeros(); n];
        let mut angular = vec![self.zeros(); n];
        for (body, k) in model.bodies.iter().zip(kin) {
            if self.g.is_zero(k.mass) {
                continue;
            }
            let mp = self.scale3(k.mass, &k.p);
            moment = self.add3(&moment, &mp);
            let r = frames[body.frame].r;
            for j in 0..n {
                let dv = self.partial3(&k.v, Var::Rate(j))?;
                let dw = self.partial3(&k.omega, Var::Rate(j))?;
                let mdv = self.scale3(k.mass, &dv);
                linear[j] = self.add3(&linear[j], &mdv);
                let pm = self.cross(&k.p, &mdv);
                let iw = self.mat_vec(&k.inertia, &dw);
                let spin = self.mat_vec(&r, &iw);
                let h = self.add3(&pm, &spin);
                angular[j] = self.add3(&angular[j], &h);
            }
        }
        let com = self.scale3(inv, &moment);
        let (mut com_jacobian, mut centroidal) = (vec![0; 3 * n], vec![0; 6 * n]);
        for j in 0..n {
            // About the centre of mass: Σ p × m v − c × Σ m v.
            let cl = self.cross(&com, &linear[j]);
            let about = self.sub3(&angular[j], &cl);
            let dc = self.scale3(inv, &linear[j]);
            for axis in 0..3 {
                com_jacobian[axis * n + j] = dc[axis];
                centroidal[axis * n + j] = linear[j][axis];
                centroidal[(3 + axis) * n + j] = about[axis];
            }
        }
        Ok(Some(TaskSpace {
            frames: out,
            com,
            com_jacobian,
            centroidal,
        }))
    }
}
