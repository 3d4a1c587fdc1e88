//! Models with rolling wheels ([`Contact`](crate::structured::Contact)): holonomic constraints
//! (a wheel touches the ground) make some coordinates dependent, velocity constraints (it rolls
//! without slip) some speeds. Here they are solved numerically at a state, and the motion on
//! the constraint manifold is linearized exactly: the structured derivation's graph is
//! evaluated in dual numbers, so every derivative is exact to rounding (no finite
//! differences), which is what reproducing published linearized matrices to 1e-12 needs.
//!
//! The equations: `M u̇ + C + G = Q + Aᵀ λ` (the model's rows, rear contact eliminated as
//! usual), `A(q) u = 0` (each wheel's contact point at rest, components in the wheel's
//! frame), `A u̇ + b = 0`;
//! `h(q) = 0` fixes the dependent coordinates.

use crate::error::Error;
use crate::graph::{Arith, Graph, Id, Program};
pub use crate::identity::{ManifoldCheck, MANIFOLD_BOUND};
use crate::ir::Var;
use crate::structured::Structured;

pub use crate::dual::{Dual, K};

/// A number the constrained solver works in: f64 for values, [`Dual`] for exact derivatives.
pub trait Scalar: Arith {
    fn constant(v: f64) -> Self;
    fn value(self) -> f64;
    fn sin(self) -> Self;
    fn cos(self) -> Self;
    fn sub(self, o: Self) -> Self {
        self.add(o.neg())
    }
}

impl Scalar for f64 {
    fn constant(v: f64) -> f64 {
        v
    }
    fn value(self) -> f64 {
        self
    }
    fn sin(self) -> f64 {
        f64::sin(self)
    }
    fn cos(self) -> f64 {
        f64::cos(self)
    }
}

impl Scalar for Dual {
    fn constant(v: f64) -> Dual {
        Dual::constant(v)
    }
    fn value(self) -> f64 {
        self.v
    }
    fn sin(self) -> Dual {
        Dual::sin(self)
    }
    fn cos(self) -> Dual {
        Dual::cos(self)
    }
}

/// Solves `a x = b` by Gaussian elimination with partial pivoting (on the values); `None` if
/// singular.
pub(crate) fn solve<T: Scalar>(mut a: Vec<Vec<T>>, mut b: Vec<T>) -> Option<Vec<T>> {
    let n = b.len();
    for col in 0..n {
        let p = (col..n)
            .max_by(|&i, &j| a[i][col].value().abs().total_cmp(&a[j][col].value().abs()))?;
        if a[p][col].value().abs() < 1e-300 {
            return None;
        }
        a.swap(col, p);
        b.swap(col, p);
        let inv = a[col][col].inv();
        for r in col + 1..n {
            let f = a[r][col].mul(inv);
            for c in col..n {
                a[r][c] = a[r][c].sub(f.mul(a[col][c]));
            }
            b[r] = b[r].sub(f.mul(b[col]));
        }
    }
    let mut x = vec![T::constant(0.0); n];
    for r in (0..n).rev() {
        let mut s = b[r];
        for c in r + 1..n {
            s = s.sub(a[r][c].mul(x[c]));
        }
        x[r] = s.mul(a[r][r].inv());
    }
    Some(x)
}

/// The constraint functions of a model with wheels, as graph nodes: the holonomic heights
/// `h(q)` and `∂h/∂q_D`, `A(q)` of `A u = 0` (per wheel: its contact point's velocity in its
/// frame) and `b` of `A u̇ + b = 0`. Both the numeric solver here and the code generator use
/// these; the loader has checked that they match the dependent coordinates and speeds.
pub struct ConstraintRows {
    pub height: Vec<Id>,
    pub height_jac: Vec<Vec<Id>>,
    pub a: Vec<Vec<Id>>,
    pub b: Vec<Id>,
}

impl ConstraintRows {
    /// Builds the rows into `g` (a copy of `s.graph`, which has room for derivatives).
    pub fn new(s: &Structured, g: &mut Graph) -> Result<ConstraintRows, Error> {
        let model = &s.model;
        let n = model.n();
        // A wheel whose frames already keep it on the ground (its height is identically zero,
        // e.g. a disc whose frame starts at its contact point) fixes no coordinate, and its
        // contact velocity has no vertical part: two rows, in ground axes, instead of three.
        let grounded: Vec<bool> = s
            .contacts
            .iter()
            .map(|c| identically_zero(g, model, c.height))
            .collect();
        let height: Vec<Id> = s
            .contacts
            .iter()
            .zip(&grounded)
            .filter(|(_, &z)| !z)
            .map(|(c, _)| c.height)
            .collect();
        let mut height = height;
        // Each loop's kept components: a holonomic constraint each.
        for l in &s.loops {
            height.extend(l.kept.iter().map(|&k| l.parts[k]));
        }
        let closing: usize = s.loops.iter().map(|l| l.kept.len()).sum();
        let wheel_rows = s.wheel_rows.iter().filter(|&&k| k).count();
        let rows = wheel_rows + closing;
        if height.len() != model.dependent.len() || rows != model.dependent_speeds.len() {
            let names: Vec<String> = model
                .wheels
                .iter()
                .zip(&grounded)
                .map(|(w, &z)| {
                    format!(
                        "'{}' ({})",
                        model.bodies[w.body].name,
                        if z {
                            "kept on the ground by its frames: fixes no coordinate and 2 speeds"
                        } else {
                            "fixes 1 coordinate and 3 speeds"
                        }
                    )
                })
                .chain((wheel_rows < s.wheel_rows.len()).then(|| {
                    format!(
                        "(the wheels' {} velocity constraints of which {wheel_rows} independent: two wheels on one axle say one twice)",
                        s.wheel_rows.len()
                    )
                }))
                .chain(model.loops.iter().zip(&s.loops).map(|(l, r)| {
                    format!(
                        "loop '{}' ({} independent constraint(s): fixes as many coordinates and speeds)",
                        l.name,
                        r.kept.len()
                    )
                }))
                .collect();
            return Err(Error::Derivation(format!(
                "{}: the constraints {} fix {} coordinate(s) and {rows} speed(s), but `dependent` lists {} and `dependent_speeds` {}",
                model.file.display(),
                names.join(", "),
                height.len(),
                model.dependent.len(),
                model.dependent_speeds.len()
            )));
        }
        let mut height_jac = Vec::new();
        for &h in &height {
            height_jac.push(
                model
                    .dependent
                    .iter()
                    .map(|&q| g.partial(h, Var::Coord(q)))
                    .collect::<Result<Vec<_>, _>>()?,
            );
        }
        let mut a = Vec::new();
        let mut b = Vec::new();
        // The independent ones only (two wheels on one axle say one constraint twice).
        let wheel_rows = wheel_velocity_rows(g, &s.contacts, &grounded);
        for ((v, bb), _) in wheel_rows
            .into_iter()
            .zip(&s.wheel_rows)
            .filter(|(_, &keep)| keep)
        {
            a.push(
                (0..n)
                    .map(|j| g.partial(v, Var::Rate(j)))
                    .collect::<Result<Vec<_>, _>>()?,
            );
            b.push(bb);
        }
        // A loop's rows: `A u = ḣ`, `b = ḧ` at `u̇ = 0` (ground axes, the kept components).
        let still: std::collections::HashMap<Var, Id> =
            (0..n).map(|j| (Var::Accel(j), g.zero())).collect();
        for l in &s.loops {
            for &k in &l.kept {
                let rate = g.dt(l.parts[k])?;
                a.push(
                    (0..n)
                        .map(|j| g.partial(rate, Var::Rate(j)))
                        .collect::<Result<Vec<_>, _>>()?,
                );
                let acc = g.dt(rate)?;
                b.push(g.substitute(&[acc], &still)[0]);
            }
        }
        Ok(ConstraintRows {
            height,
            height_jac,
            a,
            b,
        })
    }
}

/// The wheels' velocity constraints `A u = 0` as rows of the contact points' velocities, with
/// the bias `b` of each: per wheel its material contact point's velocity in the wheel's axes
/// (three rows) or, for a wheel its frames keep on the ground (`grounded`), two horizontal
/// components: along `d₁ = k × e` (rolling) and `d₂ = k × d₁` (sideways), `e` the axle in
/// ground axes — so that two wheels on one axle say their sideways constraint in the same
/// words at every heading, and the one said twice drops out everywhere. `v_g = R v`,
/// `d/dt v_g = R (v̇ + ω × v)`, `ḋ` from `ė = (R ω) × e`.
pub(crate) fn wheel_velocity_rows(
    g: &mut Graph,
    contacts: &[crate::structured::Contact],
    grounded: &[bool],
) -> Vec<(Id, Id)> {
    let mut out = Vec::new();
    for (c, &z) in contacts.iter().zip(grounded) {
        if !z {
            out.extend(c.velocity.iter().copied().zip(c.bias.iter().copied()));
            continue;
        }
        let wv = [
            cross_component(g, &c.frame_rate, &c.velocity, 0),
            cross_component(g, &c.frame_rate, &c.velocity, 1),
            cross_component(g, &c.frame_rate, &c.velocity, 2),
        ];
        let rate: [Id; 3] = std::array::from_fn(|k| g.add(c.bias[k], wv[k]));
        let rotate = |g: &mut Graph, x: &[Id; 3]| -> [Id; 3] {
            std::array::from_fn(|i| {
                let mut s = g.zero();
                for k in 0..3 {
                    let t = g.mul(c.rotation[i][k], x[k]);
                    s = g.add(s, t);
                }
                s
            })
        };
        let vg = rotate(g, &c.velocity);
        let bg = rotate(g, &rate);
        let w = rotate(g, &c.frame_rate);
        let e: [Id; 3] = std::array::from_fn(|i| c.rotation[i][c.axle]);
        let ed = [
            cross_component(g, &w, &e, 0),
            cross_component(g, &w, &e, 1),
            cross_component(g, &w, &e, 2),
        ];
        // d₁ = (−e_y, e_x, 0), d₂ = (−e_x, −e_y, 0), and their rates.
        let z0 = g.zero();
        let dirs = [
            ([g.neg(e[1]), e[0], z0], [g.neg(ed[1]), ed[0], z0]),
            (
                [g.neg(e[0]), g.neg(e[1]), z0],
                [g.neg(ed[0]), g.neg(ed[1]), z0],
            ),
        ];
        for (d, dd) in dirs {
            let v = g.dot(&d[..2], &vg[..2]);
            let x = g.dot(&dd[..2], &vg[..2]);
            let y = g.dot(&d[..2], &bg[..2]);
            out.push((v, g.add(x, y)));
        }
    }
    out
}

/// Whether `h` vanishes at every state: evaluated at eight random configurations (angles in
/// ±1 rad, where a wheel stands) at the default parameters. Its square root has no exact
/// normal form (`√(cos² θ)` is `cos θ` only where that is positive), so the test is numeric: a
/// height that is not identically zero is far from 1e-12 at random points.
pub(crate) fn identically_zero(g: &Graph, model: &crate::Model, h: Id) -> bool {
    let Some(params) = model.with_derived(&model.default_values()) else {
        return false;
    };
    let scale = 1.0 + params.iter().fold(0.0f64, |m, p| m.max(p.abs()));
    let mut sampler = crate::sample::Sampler::new(0x5851_f42d_4c95_7f2d);
    (0..8).all(|_| {
        let q: Vec<f64> = (0..model.coords.len())
            .map(|_| sampler.uniform(-1.0, 1.0))
            .collect();
        let v = g.eval_f64(&[h], crate::sample::at_configuration(&params, &q));
        v[0].abs() <= 1e-12 * scale
    })
}

/// Component `i` of `a × b`.
fn cross_component(g: &mut Graph, a: &[Id; 3], b: &[Id; 3], i: usize) -> Id {
    let (j, k) = ((i + 1) % 3, (i + 2) % 3);
    let p = g.mul(a[j], b[k]);
    let q = g.mul(a[k], b[j]);
    g.sub(p, q)
}

/// The graph nodes of a constrained model, ready to evaluate.
pub struct Constrained {
    /// The model (its dependent coordinates and speeds, its file for messages).
    pub model: crate::Model,
    /// `h(q)` then `∂h/∂q_D` (row-major).
    geometry: Program,
    /// `A` (rows: constraints, columns: generalized speeds), row-major.
    matrix: Program,
    /// `M` (row-major), `Q − C − G`, then `b` of `A u̇ + b = 0`.
    dynamics: Program,
    rows: usize,
    /// Generalized coordinates and speeds that stay independent.
    pub independent: Vec<usize>,
    pub independent_speeds: Vec<usize>,
}

/// A state on the constraint manifold with exact derivatives along the chosen directions.
pub struct Solved<T = Dual> {
    pub q: Vec<T>,
    pub u: Vec<T>,
    pub udot: Vec<T>,
    /// The constraints' multipliers `λ` of `M u̇ = Q − C − G + Aᵀ λ`: with the rows the contact
    /// point's velocity in the wheel's axes, the contact force on each wheel, components in
    /// its frame (Newton–Euler's contact forces).
    pub lambda: Vec<T>,
}

impl Constrained {
    /// The constrained model of Newton–Euler's equations (those the code is built from).
    pub fn new(s: &Structured) -> Result<Constrained, Error> {
        Constrained::with_rows(s, &s.newton_euler)
    }

    /// The constrained model of either method's equations.
    pub fn with_rows(s: &Structured, e: &crate::structured::Rows) -> Result<Constrained, Error> {
        let model = &s.model;
        let n = model.n();
        let mut g = s.graph.clone();
        let rows_of = ConstraintRows::new(s, &mut g)?;
        let rhs: Vec<Id> = (0..n)
            .map(|i| {
                let cg = g.add(e.coriolis[i], e.gravity[i]);
                g.sub(e.forces[i], cg)
            })
            .collect();
        let mut geometry = rows_of.height.clone();
        geometry.extend(rows_of.height_jac.iter().flatten());
        let matrix: Vec<Id> = rows_of.a.iter().flatten().copied().collect();
        let mut dynamics: Vec<Id> = e.mass.iter().flatten().copied().collect();
        dynamics.extend(&rhs);
        dynamics.extend(&rows_of.b);
        let independent = (0..n).filter(|i| !model.dependent.contains(i)).collect();
        let independent_speeds = (0..n)
            .filter(|i| !model.dependent_speeds.contains(i))
            .collect();
        Ok(Constrained {
            model: model.clone(),
            geometry: g.program(&geometry),
            matrix: g.program(&matrix),
            dynamics: g.program(&dynamics),
            rows: rows_of.a.len(),
            independent,
            independent_speeds,
        })
    }

    fn leaf<'a, T: Scalar>(
        &'a self,
        params: &'a [f64],
        q: &'a [T],
        u: &'a [T],
        tau: &'a [T],
    ) -> impl Fn(Var) -> T + 'a {
        move |v| match v {
            Var::Param(i) => T::constant(params[i]),
            Var::InvP(i) => T::constant(1.0 / params[i]),
            Var::SinP(i) => T::constant(params[i].sin()),
            Var::CosP(i) => T::constant(params[i].cos()),
            Var::Sin(i) => q[i].sin(),
            Var::Cos(i) => q[i].cos(),
            Var::Coord(i) => q.get(i).copied().unwrap_or(T::constant(0.0)),
            Var::Rate(i) => u.get(i).copied().unwrap_or(T::constant(0.0)),
            Var::Input(i) => tau[i],
            // Constraints are refused with free joints (`Loader`): no poses here.
            Var::Accel(_) | Var::Extra(_) | Var::Multiplier(_) | Var::Pose(_) => T::constant(0.0),
        }
    }

    /// Completes a state: the dependent coordinates from `h(q) = 0` (Newton, from the values
    /// given), the dependent speeds from `A u = 0`, and the accelerations. `q` holds every
    /// coordinate (contact ones too, which nothing depends on but the positions), `u` the
    /// generalized speeds (dependent ones are overwritten).
    pub fn solve<T: Scalar>(
        &self,
        params: &[f64],
        mut q: Vec<T>,
        mut u: Vec<T>,
        tau: &[T],
    ) -> Result<Solved<T>, Error> {
        let model = &self.model;
        let params = model
            .with_derived(params)
            .ok_or_else(|| Error::Derivation("a square root of a negative radicand".into()))?;
        let dep = &model.dependent;
        let singular = |what: &str| {
            Error::Derivation(format!(
                "{}: {what} is singular at this state",
                model.file.display()
            ))
        };
        let nh = dep.len();
        let mut scratch = Vec::new();
        for it in 0.. {
            let (h, jac) = {
                let leaf = self.leaf(&params, &q, &u, tau);
                let v = self.geometry.eval(&leaf, &mut scratch);
                let jac: Vec<Vec<T>> = (0..nh)
                    .map(|i| v[nh + i * nh..nh + (i + 1) * nh].to_vec())
                    .collect();
                (v[..nh].to_vec(), jac)
            };
            let step = solve(jac, h.clone()).ok_or_else(|| singular("the holonomic Jacobian"))?;
            for (k, &i) in dep.iter().enumerate() {
                q[i] = q[i].sub(step[k]);
            }
            let small = h.iter().all(|x| x.value().abs() < 1e-14);
            if small && it > 3 {
                break;
            }
            if it > 60 {
                return Err(Error::Derivation(format!(
                    "{}: the holonomic constraints have no solution near this state",
                    model.file.display()
                )));
            }
        }
        let n = model.n();
        let zero = T::constant(0.0);
        let a: Vec<Vec<T>> = {
            let leaf = self.leaf(&params, &q, &u, tau);
            let v = self.matrix.eval(&leaf, &mut scratch);
            v.chunks(n).map(|r| r.to_vec()).collect()
        };
        // A_D u_D = −A_I u_I
        let ds = &model.dependent_speeds;
        let a_d: Vec<Vec<T>> = a
            .iter()
            .map(|row| ds.iter().map(|&j| row[j]).collect())
            .collect();
        let rhs: Vec<T> = a
            .iter()
            .map(|row| {
                self.independent_speeds
                    .iter()
                    .fold(zero, |s, &j| s.sub(row[j].mul(u[j])))
            })
            .collect();
        let u_d = solve(a_d, rhs).ok_or_else(|| singular("the velocity constraints' matrix"))?;
        for (k, &j) in ds.iter().enumerate() {
            u[j] = u_d[k];
        }
        // [M Aᵀ; A 0] [u̇; −λ] = [Q − C − G; −b]
        let x = {
            let leaf = self.leaf(&params, &q, &u, tau);
            let rows = self.rows;
            let v = self.dynamics.eval(&leaf, &mut scratch);
            let mut big = vec![vec![zero; n + rows]; n + rows];
            for i in 0..n {
                big[i][..n].copy_from_slice(&v[i * n..(i + 1) * n]);
            }
            for (r, row) in a.iter().enumerate() {
                for j in 0..n {
                    big[n + r][j] = row[j];
                    big[j][n + r] = row[j];
                }
            }
            let mut rhs = v[n * n..n * n + n].to_vec();
            rhs.extend(v[n * n + n..].iter().map(|x| x.neg()));
            solve(big, rhs).ok_or_else(|| singular("the constrained mass matrix"))?
        };
        Ok(Solved {
            q,
            u,
            udot: x[..n].to_vec(),
            lambda: x[n..].iter().map(|v| v.neg()).collect(),
        })
    }

    /// The numerical rank of the velocity constraints' matrix `A` at `q` (every coordinate):
    /// elimination with full pivoting, pivots below 10⁻⁹ of the largest entry taken as zero.
    pub fn constraint_rank(&self, params: &[f64], q: &[f64]) -> Result<usize, Error> {
        let params = self
            .model
            .with_derived(params)
            .ok_or_else(|| Error::Derivation("a square root of a negative radicand".into()))?;
        let n = self.model.n();
        let leaf = self.leaf::<f64>(&params, q, &[], &[]);
        let v = self.matrix.eval(&leaf, &mut Vec::new());
        let mut a: Vec<Vec<f64>> = v.chunks(n.max(1)).map(|r| r.to_vec()).collect();
        let scale = v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let mut rank = 0;
        while rank < a.len() {
            let mut best = (0.0, rank, 0);
            for (r, row) in a.iter().enumerate().skip(rank) {
                for (c, x) in row.iter().enumerate() {
                    if x.abs() > best.0 {
                        best = (x.abs(), r, c);
                    }
                }
            }
            if best.0 <= 1e-9 * scale {
                break;
            }
            a.swap(rank, best.1);
            let (pivot, col) = (a[rank][best.2], best.2);
            for r in rank + 1..a.len() {
                let f = a[r][col] / pivot;
                for c in 0..n {
                    a[r][c] -= f * a[rank][c];
                }
            }
            rank += 1;
        }
        Ok(rank)
    }

    /// The holonomic constraints `h(q)` (zero on the manifold) at `q` (every coordinate).
    pub fn holonomic(&self, params: &[f64], q: &[f64]) -> Result<Vec<f64>, Error> {
        let params = self
            .model
            .with_derived(params)
            .ok_or_else(|| Error::Derivation("a square root of a negative radicand".into()))?;
        let nh = self.model.dependent.len();
        let leaf = self.leaf::<f64>(&params, q, &[], &[]);
        let v = self.geometry.eval(&leaf, &mut Vec::new());
        Ok(v[..nh].to_vec())
    }

    /// The reduced mass matrix `Bᵀ M B` at a solved state (values), `B` the map from the
    /// independent speeds to all speeds.
    pub fn reduced_mass(
        &self,
        params: &[f64],
        q: &[f64],
        u: &[f64],
    ) -> Result<Vec<Vec<f64>>, Error> {
        let model = &self.model;
        let params = model
            .with_derived(params)
            .ok_or_else(|| Error::Derivation("a square root of a negative radicand".into()))?;
        let n = model.n();
        let leaf = self.leaf::<f64>(&params, q, u, &[]);
        let mut scratch = Vec::new();
        let a: Vec<Vec<f64>> = self
            .matrix
            .eval(&leaf, &mut scratch)
            .chunks(n)
            .map(|r| r.to_vec())
            .collect();
        let ds = &model.dependent_speeds;
        let mut basis = Vec::new();
        for &i in &self.independent_speeds {
            let a_d: Vec<Vec<f64>> = a
                .iter()
                .map(|row| ds.iter().map(|&j| row[j]).collect())
                .collect();
            let rhs: Vec<f64> = a.iter().map(|row| -row[i]).collect();
            let x = solve(a_d, rhs).ok_or_else(|| {
                Error::Derivation("the velocity constraints' matrix is singular".into())
            })?;
            let mut col = vec![0.0; n];
            col[i] = 1.0;
            for (k, &j) in ds.iter().enumerate() {
                col[j] = x[k];
            }
            basis.push(col);
        }
        let tau = vec![0.0; model.inputs.len()];
        let leaf = self.leaf::<f64>(&params, q, u, &tau);
        let mass: Vec<Vec<f64>> = self.dynamics.eval(&leaf, &mut scratch)[..n * n]
            .chunks(n)
            .map(|r| r.to_vec())
            .collect();
        Ok(basis
            .iter()
            .map(|bi| {
                basis
                    .iter()
                    .map(|bj| {
                        (0..n)
                            .map(|r| (0..n).map(|c| bi[r] * mass[r][c] * bj[c]).sum::<f64>())
                            .sum()
                    })
                    .collect()
            })
            .collect())
    }
}

/// The linearized equations `M q̈ + v C1 q̇ + (g K0 + v² K2) q = f` of a bicycle-like model in
/// the coordinates `coords` (lean and steer, say), about upright running at speeds set by
/// `speed` (the independent speed that carries the forward speed `v = scale · speed`).
#[derive(Clone, Debug)]
pub struct Benchmark {
    pub m: [[f64; 2]; 2],
    pub c1: [[f64; 2]; 2],
    pub k0: [[f64; 2]; 2],
    pub k2: [[f64; 2]; 2],
}

/// The linearized equations `M q̈ + C q̇ + K q = f` in two coordinates at one speed.
#[derive(Clone, Copy, Debug)]
pub struct Linear2 {
    pub m: [[f64; 2]; 2],
    pub c: [[f64; 2]; 2],
    pub k: [[f64; 2]; 2],
}

impl Constrained {
    /// `M`, `C`, `K` in the two coordinates `coords` (their speeds independent) about the
    /// state where every coordinate is 0 but the dependent ones (solved), and the independent
    /// speed `speed` is `v / scale` (`scale`: the rear wheel radius for `v = rR · θ̇R`).
    pub fn linear2(
        &self,
        params: &[f64],
        coords: [usize; 2],
        speed: usize,
        scale: f64,
        v: f64,
    ) -> Result<Linear2, Error> {
        let model = &self.model;
        let mut u = vec![0.0; model.n()];
        u[speed] = v / scale;
        let tau = vec![0.0; model.inputs.len()];
        let l = self.linearize(params, &vec![0.0; model.coords.len()], &u, &tau)?;
        let (ci, si) = (&self.independent, &self.independent_speeds);
        let not_independent =
            || Error::Derivation("linearized coordinates must be independent".into());
        let qpos = |i: usize| {
            ci.iter()
                .position(|&j| j == coords[i])
                .ok_or_else(not_independent)
        };
        let upos = |i: usize| {
            si.iter()
                .position(|&j| j == coords[i])
                .ok_or_else(not_independent)
        };
        let (q0, q1, p0, p1) = (qpos(0)?, qpos(1)?, upos(0)?, upos(1)?);
        let mr = self.reduced_mass(params, &l.q, &l.u)?;
        // −M · ∂q̈/∂(q, q̇) = [K, C] (the bias vanishes at the equilibrium); the rows of q̈
        // follow the coordinates' rows in the state.
        let m = [[mr[p0][p0], mr[p0][p1]], [mr[p1][p0], mr[p1][p1]]];
        let acc = [&l.a[ci.len() + p0], &l.a[ci.len() + p1]];
        let (cq, cu) = ([q0, q1], [ci.len() + p0, ci.len() + p1]);
        let mut k = [[0.0; 2]; 2];
        let mut c = [[0.0; 2]; 2];
        for i in 0..2 {
            for j in 0..2 {
                k[i][j] = -(m[i][0] * acc[0][cq[j]] + m[i][1] * acc[1][cq[j]]);
                c[i][j] = -(m[i][0] * acc[0][cu[j]] + m[i][1] * acc[1][cu[j]]);
            }
        }
        Ok(Linear2 { m, c, k })
    }

    /// The benchmark form `M`, `C1`, `K0`, `K2` (Meijaard et al. 2007): `C = v C1`,
    /// `K = g K0 + v² K2`, separated from the linearizations at `v = 0` and `v = 1`;
    /// `gravity` is the parameter index of `g`.
    pub fn benchmark(
        &self,
        params: &[f64],
        coords: [usize; 2],
        speed: usize,
        scale: f64,
        gravity: usize,
    ) -> Result<Benchmark, Error> {
        let g = params[gravity];
        let still = self.linear2(params, coords, speed, scale, 0.0)?;
        let one = self.linear2(params, coords, speed, scale, 1.0)?;
        Ok(Benchmark {
            m: still.m,
            c1: one.c,
            k0: still.k.map(|r| r.map(|x| x / g)),
            k2: std::array::from_fn(|i| std::array::from_fn(|j| one.k[i][j] - still.k[i][j])),
        })
    }
}

/// Why no consistent states were found: the wheels, where the first is written, what the
/// last attempt said, and what to check.
fn no_contact(model: &crate::Model, found: usize, last: Option<Error>) -> Error {
    let wheels: Vec<String> = model
        .wheels
        .iter()
        .map(|w| format!("'{}'", model.bodies[w.body].name))
        .collect();
    let dependent: Vec<&str> = model
        .dependent
        .iter()
        .map(|&i| model.coords[i].as_str())
        .collect();
    let last = last.map_or_else(|| "none".to_string(), |e| e.to_string());
    let message = match wheels.is_empty() {
        false => format!(
            "wheel(s) {}: no state with them on the ground was found near moderate angles (|q| <= 0.5 rad, {found} of the methods' check states found; last attempt: {last}) - check the wheels' radius and the frames above them, and that the dependent coordinates [{}] can bring each wheel to the ground",
            wheels.join(", "),
            dependent.join(", ")
        ),
        true => format!(
            "loop(s) {}: no closed state was found near moderate angles (|q| <= 0.5 rad, {found} of the methods' check states found; last attempt: {last}) - check the loops' points and that the dependent coordinates [{}] can close each loop from there",
            model
                .loops
                .iter()
                .map(|l| format!("'{}'", l.name))
                .collect::<Vec<_>>()
                .join(", "),
            dependent.join(", ")
        ),
    };
    // Point at the first wheel's entry in the file.
    let first = model
        .wheels
        .first()
        .map(|w| model.bodies[w.body].name.as_str());
    let at = first.and_then(|name| {
        let start = model.source.find("[[wheels]]")?;
        let rel = model.source[start..].find(&format!("\"{name}\""))?;
        Some(start + rel)
    });
    match at {
        Some(offset) => {
            let (line, column) = crate::error::line_col(&model.source, offset);
            Error::Model {
                file: model.file.clone(),
                line,
                column,
                message,
            }
        }
        None => Error::Derivation(format!("{}: {message}", model.file.display())),
    }
}

/// Newton–Euler against Lagrange with the wheels' constraints: their accelerations at
/// `states` random consistent states (deterministic), relative to the largest; an error names
/// the first state beyond [`MANIFOLD_BOUND`].
pub fn check_methods(s: &Structured, states: usize) -> Result<ManifoldCheck, Error> {
    let model = &s.model;
    let ne = Constrained::new(s)?;
    let la = Constrained::with_rows(s, &s.lagrange)?;
    let n = model.n();
    let params = model.default_values();
    let mut sampler = crate::sample::Sampler::new(0x9e37_79b9_7f4a_7c15);
    let mut uniform = |lo: f64, hi: f64| sampler.uniform(lo, hi);
    // The constraints must be independent; two wheels on one axle (a differential drive)
    // both forbid sliding along it: one constraint written twice.
    let rows = ne.rows;
    let rank = (0..3)
        .map(|_| {
            let q: Vec<f64> = (0..model.coords.len())
                .map(|_| uniform(-0.5, 0.5))
                .collect();
            ne.constraint_rank(&params, &q)
        })
        .collect::<Result<Vec<_>, _>>()?
        .into_iter()
        .max()
        .unwrap_or(rows);
    if rank < rows {
        return Err(Error::Derivation(format!(
            "{}: the wheels' {rows} velocity constraints are not independent (rank {rank} at random configurations): two wheels whose rolling forbids the same motion — on one axle, both forbid sliding along it — say one constraint twice, which this tool does not take (model such a pair as one wheel, or give one a caster's freedom)",
            model.file.display()
        )));
    }
    let mut worst = 0.0f64;
    let mut done = 0;
    let mut tries = 0;
    let mut last: Option<Error> = None;
    while done < states {
        tries += 1;
        if tries > 20 * states {
            return Err(no_contact(model, done, last));
        }
        // Moderate angles (the wheels stay on the ground and upright enough), any speeds.
        let q: Vec<f64> = (0..model.coords.len())
            .map(|_| uniform(-0.5, 0.5))
            .collect();
        let u: Vec<f64> = (0..n).map(|_| uniform(-3.0, 3.0)).collect();
        let tau: Vec<f64> = model.inputs.iter().map(|_| uniform(-1.0, 1.0)).collect();
        let (a, b) = match (
            ne.solve(&params, q.clone(), u.clone(), &tau),
            la.solve(&params, q, u, &tau),
        ) {
            (Ok(a), Ok(b)) => (a, b),
            (Err(e), _) | (_, Err(e)) => {
                last = Some(e);
                continue;
            }
        };
        let scale = a.udot.iter().map(|x| x.abs()).fold(1.0, f64::max);
        let diff = a
            .udot
            .iter()
            .zip(&b.udot)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max)
            / scale;
        if diff.is_nan() || diff > MANIFOLD_BOUND {
            return Err(Error::Mismatch(format!(
                "{}: Newton-Euler and Lagrange disagree on the constraint manifold: relative \
                 difference {diff:.1e} of the accelerations at q = {:?}",
                model.file.display(),
                a.q
            )));
        }
        worst = worst.max(diff);
        done += 1;
    }
    Ok(ManifoldCheck { states, worst })
}

/// A linearization on the constraint manifold: `ẋ = A x + B τ` in the independent
/// coordinates and speeds.
#[derive(Clone, Debug)]
pub struct Linearization {
    /// Independent coordinates, then their speeds (`<name>_dot`).
    pub states: Vec<String>,
    pub inputs: Vec<String>,
    pub a: Vec<Vec<f64>>,
    pub b: Vec<Vec<f64>>,
    /// The completed operating point: every coordinate and generalized speed.
    pub q: Vec<f64>,
    pub u: Vec<f64>,
}

impl Constrained {
    /// Linearizes about `q` (every coordinate; the dependent ones are solved from these
    /// values), `u` (generalized speeds; the dependent ones are solved) and `tau`, exactly (dual
    /// numbers along each independent coordinate, speed and input).
    pub fn linearize(
        &self,
        params: &[f64],
        q: &[f64],
        u: &[f64],
        tau: &[f64],
    ) -> Result<Linearization, Error> {
        let model = &self.model;
        let (ci, si) = (&self.independent, &self.independent_speeds);
        let ns = ci.len() + si.len();
        if ns + tau.len() > K {
            return Err(Error::Derivation(format!(
                "{}: {} states and {} inputs: more than the {K} directions of the linearization",
                model.file.display(),
                ns,
                tau.len()
            )));
        }
        let mut qd: Vec<Dual> = q.iter().map(|&v| Dual::constant(v)).collect();
        for (k, &i) in ci.iter().enumerate() {
            qd[i] = Dual::variable(q[i], k);
        }
        let mut ud: Vec<Dual> = u.iter().map(|&v| Dual::constant(v)).collect();
        for (k, &j) in si.iter().enumerate() {
            ud[j] = Dual::variable(u[j], ci.len() + k);
        }
        let td: Vec<Dual> = tau
            .iter()
            .enumerate()
            .map(|(k, &v)| Dual::variable(v, ns + k))
            .collect();
        let s = self.solve(params, qd, ud, &td)?;
        let rows: Vec<Dual> = ci
            .iter()
            .map(|&i| s.u[i])
            .chain(si.iter().map(|&j| s.udot[j]))
            .collect();
        Ok(Linearization {
            states: ci
                .iter()
                .map(|&i| model.coords[i].clone())
                .chain(si.iter().map(|&j| format!("{}_dot", model.coords[j])))
                .collect(),
            inputs: model.inputs.clone(),
            a: rows.iter().map(|r| r.d[..ns].to_vec()).collect(),
            b: rows
                .iter()
                .map(|r| r.d[ns..ns + tau.len()].to_vec())
                .collect(),
            q: s.q.iter().map(|x| x.v).collect(),
            u: s.u.iter().map(|x| x.v).collect(),
        })
    }
}
