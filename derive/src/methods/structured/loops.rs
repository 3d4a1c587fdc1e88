//! The loop-closing joints' constraints: per `[[loops]]` entry the gap `p_a − p_b` between its
//! two points (ground axes), and which of its components are independent — of each other and
//! of the earlier loops' — by the rank of their Jacobian at random configurations (a planar
//! loop's out-of-plane component vanishes identically; two loops may close the same way).

use super::*;

/// A loop-closing joint's constraints.
#[derive(Clone, Debug)]
pub struct LoopRows {
    /// The gap `p_a − p_b`, ground axes.
    pub gap: [Id; 3],
    /// The components of the gap kept as constraints (ground axes X, Y, Z = 0, 1, 2).
    pub kept: Vec<usize>,
    /// Where the joint's force acts on `a` and on `b` (ground axes): the same point once the
    /// loop is closed.
    pub points: [[Id; 3]; 2],
}

/// Random configurations at which the rank is taken.
const RANK_POINTS: usize = 4;

/// A component is independent where its Jacobian row keeps more than this fraction of its
/// length after the kept rows' part is taken out.
const RANK_TOLERANCE: f64 = 1e-8;

impl Builder<'_> {
    /// Each loop's gap and its independent components.
    pub(super) fn loops(&mut self, frames: &[Pose]) -> Result<Vec<LoopRows>, Error> {
        let model = self.model;
        let mut out = Vec::with_capacity(model.loops.len());
        for l in &model.loops {
            let mut point = |body: Option<usize>, at: &[Ast; 3]| -> Result<V3, Error> {
                let at = self.vec3(at)?;
                Ok(match body {
                    None => at,
                    Some(b) => {
                        let pose = frames[model.bodies[b].frame];
                        let ra = self.mat_vec(&pose.r, &at);
                        self.add3(&pose.o, &ra)
                    }
                })
            };
            let pa = point(l.a, &l.a_at)?;
            let pb = point(l.b, &l.b_at)?;
            let gap = self.sub3(&pa, &pb);
            out.push(LoopRows {
                gap,
                kept: Vec::new(),
                points: [pa, pb],
            });
        }
        // The Jacobian rows of every component, then the greedy choice of independent ones.
        let n = model.n();
        let mut rows = Vec::new();
        for (i, l) in out.iter().enumerate() {
            for k in 0..3 {
                let row = (0..n)
                    .map(|j| self.g.partial(l.gap[k], Var::Coord(j)))
                    .collect::<Result<Vec<_>, _>>()?;
                rows.push(((i, k), row));
            }
        }
        let Some(params) = model.with_derived(&model.default_values()) else {
            return Err(Error::Derivation(format!(
                "{}: the parameters' square roots are not real at the defaults",
                model.file.display()
            )));
        };
        let mut sampler = crate::sample::Sampler::new(0x2545_f491_4f6c_dd1d);
        let mut values: Vec<Vec<Vec<f64>>> = Vec::with_capacity(RANK_POINTS);
        for _ in 0..RANK_POINTS {
            let q: Vec<f64> = (0..model.coords.len())
                .map(|_| sampler.uniform(-std::f64::consts::PI, std::f64::consts::PI))
                .collect();
            let roots: Vec<Id> = rows.iter().flat_map(|(_, r)| r.iter().copied()).collect();
            let v = self.g.eval_f64(&roots, |var| match var {
                Var::Param(i) => params[i],
                Var::InvP(i) => 1.0 / params[i],
                Var::SinP(i) => params[i].sin(),
                Var::CosP(i) => params[i].cos(),
                Var::Sin(i) => q[i].sin(),
                Var::Cos(i) => q[i].cos(),
                Var::Coord(i) => q[i],
                _ => 0.0,
            });
            values.push(v.chunks(n.max(1)).map(<[f64]>::to_vec).collect());
        }
        // Per point, an orthonormal basis of the kept rows (Gram–Schmidt).
        let mut basis: Vec<Vec<Vec<f64>>> = vec![Vec::new(); RANK_POINTS];
        for (r, ((i, k), _)) in rows.iter().enumerate() {
            let mut independent = false;
            let mut residuals = Vec::with_capacity(RANK_POINTS);
            for (p, vals) in values.iter().enumerate() {
                let mut x = vals[r].clone();
                let length = x.iter().map(|v| v * v).sum::<f64>().sqrt();
                for b in &basis[p] {
                    let d: f64 = x.iter().zip(b).map(|(a, c)| a * c).sum();
                    for (xi, bi) in x.iter_mut().zip(b) {
                        *xi -= d * bi;
                    }
                }
                let rest = x.iter().map(|v| v * v).sum::<f64>().sqrt();
                independent |= rest > RANK_TOLERANCE * length.max(1.0);
                residuals.push((rest, length, x));
            }
            if independent {
                for (p, (rest, length, x)) in residuals.into_iter().enumerate() {
                    if rest > RANK_TOLERANCE * length.max(1.0) {
                        basis[p].push(x.iter().map(|v| v / rest).collect());
                    }
                }
                out[*i].kept.push(*k);
            }
        }
        Ok(out)
    }

    /// The loops' joint forces in their multipliers (after the wheels' `first`): per kept
    /// component `λ` along that ground axis on `a` at its point, and `−λ` on `b`.
    pub(super) fn loop_forces(&mut self, loops: &[LoopRows], first: usize) -> Vec<WheelForce> {
        let model = self.model;
        let mut out = Vec::new();
        let mut next = first;
        for (l, rows) in model.loops.iter().zip(loops) {
            let mut force = self.zeros();
            for &k in &rows.kept {
                force[k] = self.g.var(Var::Multiplier(next));
                next += 1;
            }
            let minus = std::array::from_fn(|k| self.g.neg(force[k]));
            for (body, point, f) in [(l.a, rows.points[0], force), (l.b, rows.points[1], minus)] {
                if let Some(body) = body {
                    out.push(WheelForce {
                        body,
                        point,
                        force: f,
                    });
                }
            }
        }
        out
    }
}
