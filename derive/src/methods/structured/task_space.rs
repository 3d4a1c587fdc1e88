//! Task-space kinematics for controllers: each output frame's placement, Jacobian and
//! acceleration bias, the centre of mass with its Jacobian, and the centroidal momentum
//! matrix — all in ground (world) axes, Pinocchio's `LOCAL_WORLD_ALIGNED` convention. They
//! are read off the one recursive pass of [`Builder::frames`] (each frame built from its
//! parent's), so no frame is derived twice. A Jacobian column is Pinocchio's: a turn's axis
//! `z` and `z × (p − o)` from its origin `o`, a slide's direction, in world axes; the centre
//! of mass' and the centroidal columns take each motion's subtree once, its mass, first
//! moment and inertia summed from the leaves up (the composite-rigid-body way), so each
//! column costs O(1).

use super::welded::Part;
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
    if model.coords.len() > model.n() || model.total_mass().is_zero() {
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
        // Welded bodies as one, as the recursions take them (a hand's fingers, a foot).
        let welded = match b.joint_motion(&frames, &kin)? {
            Some(motion) => motion.welded,
            None => super::welded::Welded::alone(model.bodies.len()),
        };
        b.task_space(&frames, &chain, &kin, &welded).map(Some)
    })();
    *graph = b.g;
    result
}

/// A motion's column for a point `p` moved rigidly by it: the point's velocity and the angular
/// velocity per unit speed of the motion's coordinate(s).
enum Column {
    /// `(axis × (p − origin), axis)` for coordinate `coord`.
    Turn { coord: usize, axis: V3, origin: V3 },
    /// `(r ∂offset/∂q_j, 0)` for each coordinate `j` the offset depends on.
    Slide(Vec<(usize, V3)>),
}

impl Builder<'_> {
    fn task_space(
        &mut self,
        frames: &[Pose],
        chain: &Chain,
        kin: &[Kin],
        welded: &super::welded::Welded,
    ) -> Result<TaskSpace, Error> {
        let model = self.model;
        let n = model.n();
        let zero = self.g.zero();
        // Each motion's columns: Pinocchio's, in world axes (a turn's axis and origin, a
        // slide's direction), shared by every frame and body it moves.
        let mut columns = Vec::with_capacity(chain.motions.len());
        for (_, m) in &chain.motions {
            columns.push(match *m {
                Motion::Turn {
                    coord,
                    axis,
                    origin,
                } => Column::Turn {
                    coord,
                    axis,
                    origin,
                },
                Motion::Slide { r, offset } => {
                    let mut by = Vec::new();
                    for j in 0..n {
                        let d = self.partial3(&offset, Var::Coord(j))?;
                        if d.iter().all(|&x| self.g.is_zero(x)) {
                            continue;
                        }
                        by.push((j, self.mat_vec(&r, &d)));
                    }
                    Column::Slide(by)
                }
            });
        }
        let still = self.no_accel();
        let mut out = Vec::with_capacity(model.frames_out.len());
        for f in &model.frames_out {
            let pose = frames[f.frame];
            let mut jacobian = vec![zero; 6 * n];
            let mut at = chain.heads[f.frame];
            while let Some(k) = at {
                match &columns[k] {
                    Column::Turn {
                        coord,
                        axis,
                        origin,
                    } => {
                        let arm = self.sub3(&pose.o, origin);
                        let v = self.cross(axis, &arm);
                        for r in 0..3 {
                            let (lin, ang) = (r * n + coord, (3 + r) * n + coord);
                            jacobian[lin] = self.g.add(jacobian[lin], v[r]);
                            jacobian[ang] = self.g.add(jacobian[ang], axis[r]);
                        }
                    }
                    Column::Slide(by) => {
                        for (j, v) in by {
                            for r in 0..3 {
                                jacobian[r * n + j] = self.g.add(jacobian[r * n + j], v[r]);
                            }
                        }
                    }
                }
                at = chain.motions[k].0;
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
        // A cluster of welded bodies counts once, by its constant mass, first moment `h` and
        // inertia about its root frame's origin `o` (root axes): `Σ m p = M o + R h`.
        let inv = self.g.var(Var::InvP(model.total_mass_index()));
        let mut moment = self.zeros();
        let mut clusters = Vec::new();
        for (b, k) in kin.iter().enumerate() {
            let mp = match welded.part[b] {
                Part::Merged => continue,
                Part::Alone if self.g.is_zero(k.mass) => continue,
                Part::Alone => self.scale3(k.mass, &k.p),
                Part::Cluster {
                    mass,
                    first,
                    inertia,
                } => {
                    let pose = frames[model.bodies[b].frame];
                    let h = self.mat_vec(&pose.r, &first);
                    let mo = self.scale3(mass, &pose.o);
                    clusters.push((b, mass, h, inertia));
                    self.add3(&mo, &h)
                }
            };
            moment = self.add3(&moment, &mp);
        }
        let com = self.scale3(inv, &moment);
        // Per motion, of the bodies it moves (its subtree): the mass, the first moment and the
        // inertia about the centre of mass `c`, world axes — summed from the leaves up, as the
        // composite-rigid-body algorithm does, so that each column costs O(1).
        let count = chain.motions.len();
        let mut mass = vec![zero; count];
        let mut first = vec![self.zeros(); count];
        let mut inertia = vec![[[zero; 3]; 3]; count];
        let mut spins: Vec<(usize, V3)> = Vec::new();
        for &(b, m, h, inertia_o) in &clusters {
            let Some(e) = chain.heads[model.bodies[b].frame] else {
                continue;
            };
            // About c: R J_o Rᵀ + (2 h·d) 1 − h dᵀ − d hᵀ + M (|d|² 1 − d dᵀ), d = o − c.
            let pose = frames[model.bodies[b].frame];
            let world = self.rotate_inertia(&pose.r, &inertia_o);
            let d = self.sub3(&pose.o, &com);
            let hd = self.g.dot(&h, &d);
            let hd2 = self.g.add(hd, hd);
            let dd = self.g.dot(&d, &d);
            for i in 0..3 {
                for j in i..3 {
                    let a = self.g.mul(h[i], d[j]);
                    let c = self.g.mul(d[i], h[j]);
                    let ddij = self.g.mul(d[i], d[j]);
                    let mut point = self.g.neg(ddij);
                    if i == j {
                        point = self.g.add(point, dd);
                    }
                    let mut x = self.g.mul(m, point);
                    x = self.g.sub(x, a);
                    x = self.g.sub(x, c);
                    if i == j {
                        x = self.g.add(x, hd2);
                    }
                    let w = self.g.add(world[i][j], x);
                    inertia[e][i][j] = self.g.add(inertia[e][i][j], w);
                    if i != j {
                        inertia[e][j][i] = inertia[e][i][j];
                    }
                }
            }
            let mo = self.scale3(m, &pose.o);
            let f = self.add3(&mo, &h);
            mass[e] = self.g.add(mass[e], m);
            first[e] = self.add3(&first[e], &f);
        }
        for (b, (body, k)) in model.bodies.iter().zip(kin).enumerate() {
            if self.g.is_zero(k.mass) || !matches!(welded.part[b], Part::Alone) {
                continue;
            }
            let r = frames[body.frame].r;
            // R I Rᵀ plus the point mass' m ([ρ]ᵀ[ρ]) about c, ρ = p − c.
            let mut world = self.rotate_inertia(&r, &k.inertia);
            if let Some((coord, axis)) = k.spin {
                // A rotor spinning in its housing: `R I e_axis` per unit of its spin speed.
                let ri = self.mat_mul(&r, &k.inertia);
                let e = [ri[0][axis], ri[1][axis], ri[2][axis]];
                spins.push((coord, e));
            }
            let rho = self.sub3(&k.p, &com);
            let rr = self.g.dot(&rho, &rho);
            for i in 0..3 {
                for j in i..3 {
                    let mut x = self.g.mul(rho[i], rho[j]);
                    x = self.g.neg(x);
                    if i == j {
                        x = self.g.add(x, rr);
                    }
                    let mx = self.g.mul(k.mass, x);
                    let w = self.g.add(world[i][j], mx);
                    world[i][j] = w;
                    world[j][i] = w;
                }
            }
            let Some(e) = chain.heads[body.frame] else {
                continue;
            };
            let mp = self.scale3(k.mass, &k.p);
            mass[e] = self.g.add(mass[e], k.mass);
            first[e] = self.add3(&first[e], &mp);
            for i in 0..3 {
                for j in 0..3 {
                    inertia[e][i][j] = self.g.add(inertia[e][i][j], world[i][j]);
                }
            }
        }
        // Children come after their parents: the sums flow up in reverse order.
        for e in (0..count).rev() {
            if let Some(p) = chain.motions[e].0 {
                mass[p] = self.g.add(mass[p], mass[e]);
                first[p] = self.add3(&first[p], &first[e]);
                for i in 0..3 {
                    for j in 0..3 {
                        inertia[p][i][j] = self.g.add(inertia[p][i][j], inertia[e][i][j]);
                    }
                }
            }
        }
        // Columns: the linear momentum and the angular momentum about c per unit speed.
        let mut linear = vec![self.zeros(); n];
        let mut angular = vec![self.zeros(); n];
        for (e, column) in columns.iter().enumerate() {
            if self.g.is_zero(mass[e]) {
                continue;
            }
            // Σ m (p − c) over the subtree.
            let mc = self.scale3(mass[e], &com);
            let w = self.sub3(&first[e], &mc);
            match column {
                Column::Turn {
                    coord,
                    axis,
                    origin,
                } => {
                    // Σ m z × (p − o) = z × (first − m o).
                    let mo = self.scale3(mass[e], origin);
                    let arm = self.sub3(&first[e], &mo);
                    let l = self.cross(axis, &arm);
                    // Σ m (p − c) × (z × (p − o)) + R I Rᵀ z = K z + w × (z × (c − o)).
                    let kz = self.mat_vec(&inertia[e], axis);
                    let d = self.sub3(&com, origin);
                    let zd = self.cross(axis, &d);
                    let wzd = self.cross(&w, &zd);
                    let h = self.add3(&kz, &wzd);
                    linear[*coord] = self.add3(&linear[*coord], &l);
                    angular[*coord] = self.add3(&angular[*coord], &h);
                }
                Column::Slide(by) => {
                    for (j, v) in by {
                        let l = self.scale3(mass[e], v);
                        let h = self.cross(&w, v);
                        linear[*j] = self.add3(&linear[*j], &l);
                        angular[*j] = self.add3(&angular[*j], &h);
                    }
                }
            }
        }
        for (coord, e) in spins {
            angular[coord] = self.add3(&angular[coord], &e);
        }
        let (mut com_jacobian, mut centroidal) = (vec![zero; 3 * n], vec![zero; 6 * n]);
        for j in 0..n {
            let dc = self.scale3(inv, &linear[j]);
            for axis in 0..3 {
                com_jacobian[axis * n + j] = dc[axis];
                centroidal[axis * n + j] = linear[j][axis];
                centroidal[(3 + axis) * n + j] = angular[j][axis];
            }
        }
        Ok(TaskSpace {
            frames: out,
            com,
            com_jacobian,
            centroidal,
        })
    }

    /// `R I Rᵀ` of a symmetric `I`: the six distinct entries.
    fn rotate_inertia(&mut self, r: &M3, inertia: &M3) -> M3 {
        let zero = self.g.zero();
        let ri = self.mat_mul(r, inertia);
        let mut world = [[zero; 3]; 3];
        for i in 0..3 {
            for j in i..3 {
                world[i][j] = self.g.dot(&ri[i], &r[j]);
                world[j][i] = world[i][j];
            }
        }
        world
    }
}
