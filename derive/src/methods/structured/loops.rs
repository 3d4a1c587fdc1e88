//! The loop-closing joints' constraints: per `[[loops]]` entry the gap `p_a − p_b` between its
//! two points (a slider's `gap × e_a`) and, per axis kept parallel, `e_a × e_b` (ground
//! axes), and which of these
//! components are independent — of each other and of the earlier loops' — by the rank of
//! their Jacobian at random configurations (a planar loop's out-of-plane component vanishes
//! identically; two loops may close the same way).

use super::*;
use crate::model::LoopKind;

/// A loop-closing joint's constraints.
#[derive(Clone, Debug)]
pub struct LoopRows {
    /// The constraint functions, ground axes, in groups of three: the gap `p_a − p_b` (a
    /// slider's: `(p_a − p_b) × e_a`), then per axis kept parallel `e_a × e_b`.
    pub parts: Vec<Id>,
    /// The parts kept as constraints (independent), by index.
    pub kept: Vec<usize>,
    /// Where the joint's force acts on `a` and on `b` (ground axes): the same point once a
    /// point or hinge loop is closed.
    pub points: [[Id; 3]; 2],
    /// The axes kept parallel, `(e_a, e_b)` in ground axes, one per group after the first.
    pub axes: Vec<[[Id; 3]; 2]>,
    /// A slider's axis `e_a` and the gap (the first group is then `gap × e_a`).
    pub slide: Option<[[Id; 3]; 2]>,
}

/// Per row, its multiplier over the kept rows' (see [`minimum_norm_split`]).
pub(super) type Split = Vec<Vec<Rational>>;

/// The minimum-norm split of the kept rows' multipliers over all the rows, where every
/// dropped row is the same constant combination of kept ones at every sampled configuration
/// (two wheels on one axle: the sideways row said again): with `C` (rows × kept) the kept
/// rows' identity and the dropped rows' coefficients, `λ_all = C (Cᵀ C)⁻¹ λ_kept` — the
/// multipliers of least norm that exert the same generalized forces (`Cᵀ λ_all = λ_kept`).
/// As exact rationals of small denominators (`None` where a coefficient is not constant or
/// not such a number: then a dropped row's force stays with the first row that says it).
fn minimum_norm_split(keep: &[bool], values: &Sampled) -> Option<Split> {
    let kept: Vec<usize> = (0..keep.len()).filter(|&r| keep[r]).collect();
    if kept.len() == keep.len() {
        return None;
    }
    let k = kept.len();
    // Each dropped row's coefficients over the kept ones, at each point (normal equations).
    let mut c = vec![vec![0.0; k]; keep.len()];
    for (i, &r) in kept.iter().enumerate() {
        c[r][i] = 1.0;
    }
    for r in (0..keep.len()).filter(|&r| !keep[r]) {
        let mut first: Option<Vec<f64>> = None;
        for vals in values {
            let gram: Vec<Vec<f64>> = kept
                .iter()
                .map(|&a| kept.iter().map(|&b| dot(&vals[a], &vals[b])).collect())
                .collect();
            let rhs: Vec<f64> = kept.iter().map(|&a| dot(&vals[a], &vals[r])).collect();
            let x = crate::constrained::solve(gram, rhs)?;
            match &first {
                None => first = Some(x),
                Some(f) => {
                    if f.iter().zip(&x).any(|(a, b)| (a - b).abs() > 1e-9) {
                        return None;
                    }
                }
            }
        }
        c[r] = first?;
    }
    // P = C (Cᵀ C)⁻¹.
    let ctc: Vec<Vec<f64>> = (0..k)
        .map(|a| {
            (0..k)
                .map(|b| c.iter().map(|row| row[a] * row[b]).sum())
                .collect()
        })
        .collect();
    let mut inv = vec![vec![0.0; k]; k];
    for col in 0..k {
        let e: Vec<f64> = (0..k).map(|i| f64::from(u8::from(i == col))).collect();
        let x = crate::constrained::solve(ctc.clone(), e)?;
        for (row, v) in x.into_iter().enumerate() {
            inv[row][col] = v;
        }
    }
    c.iter()
        .map(|row| {
            (0..k)
                .map(|b| rational((0..k).map(|a| row[a] * inv[a][b]).sum()))
                .collect::<Option<Vec<_>>>()
        })
        .collect()
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// `v` as a rational of denominator at most 64, where it is one (to 1e-9).
fn rational(v: f64) -> Option<Rational> {
    (1..=64i128).find_map(|den| {
        let num = (v * den as f64).round();
        if (v - num / den as f64).abs() < 1e-9 {
            Rational::new(num as i128, den)
        } else {
            None
        }
    })
}

/// Rows' values at the sampled configurations: per configuration, per row, per column.
type Sampled = Vec<Vec<Vec<f64>>>;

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
            let axis_of = |this: &mut Self, body: Option<usize>, k: usize| -> V3 {
                match body {
                    None => std::array::from_fn(|i| this.g.int(i64::from(i == k))),
                    Some(b) => {
                        let r = frames[model.bodies[b].frame].r;
                        [r[0][k], r[1][k], r[2][k]]
                    }
                }
            };
            let (parallel, slide): (Vec<usize>, Option<usize>) = match l.kind {
                LoopKind::Point => (Vec::new(), None),
                LoopKind::Hinge(k) => (vec![k], None),
                LoopKind::Slider(k) => (vec![(k + 1) % 3, (k + 2) % 3], Some(k)),
            };
            let (mut parts, slide) = match slide {
                None => (gap.to_vec(), None),
                Some(k) => {
                    let e = axis_of(self, l.a, k);
                    (self.cross(&gap, &e).to_vec(), Some([e, gap]))
                }
            };
            let mut axes = Vec::new();
            for k in parallel {
                let (ea, eb) = (axis_of(self, l.a, k), axis_of(self, l.b, k));
                parts.extend(self.cross(&ea, &eb));
                axes.push([ea, eb]);
            }
            out.push(LoopRows {
                parts,
                kept: Vec::new(),
                points: [pa, pb],
                axes,
                slide,
            });
        }
        // The Jacobian rows of every component, then the greedy choice of independent ones.
        let n = model.n();
        let mut rows = Vec::new();
        let mut labels = Vec::new();
        for (i, l) in out.iter().enumerate() {
            for (k, &part) in l.parts.iter().enumerate() {
                let row = (0..n)
                    .map(|j| self.g.partial(part, Var::Coord(j)))
                    .collect::<Result<Vec<_>, _>>()?;
                rows.push(row);
                labels.push((i, k));
            }
        }
        let (independent, values) = self.independent_rows(&rows, std::f64::consts::PI)?;
        for (&(i, k), &keep) in labels.iter().zip(&independent) {
            if keep {
                out[i].kept.push(k);
            }
        }
        let kept: Vec<usize> = (0..rows.len()).filter(|&r| independent[r]).collect();
        self.check_dependent(&values, &kept)?;
        Ok(out)
    }

    /// Which of the wheels' velocity rows (`constrained::wheel_velocity_rows`) are independent,
    /// at moderate angles (the wheels upright): two wheels on one axle both forbid sliding
    /// along it, one constraint said twice.
    pub(super) fn independent_wheel_rows(
        &mut self,
        contacts: &[Contact],
    ) -> Result<(Vec<bool>, Option<Split>), Error> {
        if contacts.is_empty() {
            return Ok((Vec::new(), None));
        }
        let model = self.model;
        let grounded: Vec<bool> = contacts
            .iter()
            .map(|c| crate::constrained::identically_zero(&self.g, model, c.height))
            .collect();
        // On a copy: the rows' nodes are built again where the constraint functions are
        // (`constrained::ConstraintRows`), and the derivation's graph keeps its numbering.
        let saved = self.g.clone();
        let result = (|| {
            let rows = crate::constrained::wheel_velocity_rows(&mut self.g, contacts, &grounded);
            let n = model.n();
            let jac = rows
                .iter()
                .map(|&(v, _)| {
                    (0..n)
                        .map(|j| self.g.partial(v, Var::Rate(j)))
                        .collect::<Result<Vec<_>, _>>()
                })
                .collect::<Result<Vec<_>, _>>()?;
            let (keep, values) = self.independent_rows(&jac, 0.5)?;
            let split = minimum_norm_split(&keep, &values);
            Ok((keep, split))
        })();
        self.g = saved;
        result
    }

    /// Which of some constraint rows (each a row of graph nodes over the speeds or the
    /// coordinates) are independent of the ones before: greedily, by Gram–Schmidt at
    /// [`RANK_POINTS`] random configurations with angles in `±range` (a row is kept where it
    /// is independent at one of them: dependence holds everywhere). Also the rows' values at
    /// those configurations.
    pub(super) fn independent_rows(
        &self,
        rows: &[Vec<Id>],
        range: f64,
    ) -> Result<(Vec<bool>, Sampled), Error> {
        let model = self.model;
        let n = model.n();
        let Some(params) = model.with_derived(&model.default_values()) else {
            return Err(Error::Derivation(format!(
                "{}: the parameters' square roots are not real at the defaults",
                model.file.display()
            )));
        };
        let mut sampler = crate::sample::Sampler::new(0x2545_f491_4f6c_dd1d);
        let mut values: Sampled = Vec::with_capacity(RANK_POINTS);
        let roots: Vec<Id> = rows.iter().flat_map(|r| r.iter().copied()).collect();
        for _ in 0..RANK_POINTS {
            let q: Vec<f64> = (0..model.coords.len())
                .map(|_| sampler.uniform(-range, range))
                .collect();
            let v = self
                .g
                .eval_f64(&roots, crate::sample::at_configuration(&params, &q));
            values.push(v.chunks(n.max(1)).map(<[f64]>::to_vec).collect());
        }
        // Per point, an orthonormal basis of the kept rows.
        let mut basis: Vec<Vec<Vec<f64>>> = vec![Vec::new(); RANK_POINTS];
        let mut keep = Vec::with_capacity(rows.len());
        for r in 0..rows.len() {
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
            }
            keep.push(independent);
        }
        Ok((keep, values))
    }

    /// The loops' constraints must fix the dependent coordinates the file names: their
    /// Jacobian over them regular (at some sampled configuration; a choice that is singular
    /// everywhere cannot be solved for). Otherwise the error names a choice that is regular.
    /// (Models with loops only; the counts are checked where the rows are built.)
    fn check_dependent(&self, values: &Sampled, kept: &[usize]) -> Result<(), Error> {
        let model = self.model;
        let dep = &model.dependent;
        if !model.wheels.is_empty() || kept.len() != dep.len() || kept.is_empty() {
            return Ok(());
        }
        // Gaussian elimination with partial pivoting over the columns `cols` (in order):
        // the columns that gave a pivot.
        let pivots = |vals: &[Vec<f64>], cols: &[usize]| -> Vec<usize> {
            let mut a: Vec<Vec<f64>> = kept
                .iter()
                .map(|&r| cols.iter().map(|&c| vals[r][c]).collect())
                .collect();
            let scale = a
                .iter()
                .flatten()
                .fold(0.0f64, |m, x| m.max(x.abs()))
                .max(1e-300);
            let mut chosen = Vec::new();
            let mut row = 0;
            for (j, &c) in cols.iter().enumerate() {
                if row == a.len() {
                    break;
                }
                let p = (row..a.len())
                    .max_by(|&x, &y| a[x][j].abs().total_cmp(&a[y][j].abs()))
                    .unwrap_or(row);
                if a[p][j].abs() <= 1e-9 * scale {
                    continue;
                }
                a.swap(row, p);
                for r in row + 1..a.len() {
                    let f = a[r][j] / a[row][j];
                    for k in j..cols.len() {
                        a[r][k] -= f * a[row][k];
                    }
                }
                chosen.push(c);
                row += 1;
            }
            chosen
        };
        if values.iter().any(|v| pivots(v, dep).len() == dep.len()) {
            return Ok(());
        }
        let all: Vec<usize> = (0..model.n()).collect();
        let better = pivots(&values[0], &all);
        let names = |list: &[usize]| {
            list.iter()
                .map(|&i| model.coords[i].as_str())
                .collect::<Vec<_>>()
                .join(", ")
        };
        Err(Error::Derivation(format!(
            "{}: `dependent` = [{}]: the loops' constraints do not fix these coordinates (their Jacobian over them is singular everywhere); a choice they fix: [{}] (and the same for `dependent_speeds`)",
            model.file.display(),
            names(dep),
            names(&better)
        )))
    }

    /// The loops' joint forces in their multipliers (after the wheels' `first`): per kept
    /// gap component `λ` along that ground axis on `a` at its point, and `−λ` on `b` (a
    /// slider's `(p_a − p_b) × e_a` parts: the force `e_a × λ`, and on `a` the couple
    /// `e_a × (λ × gap)` of its turning axis); per parallel axis the kept parts `μ` of
    /// `e_a × e_b` a couple `e_a × (e_b × μ)` on `a` and `e_b × (μ × e_a)` on `b` (each term's
    /// virtual power is the multiplier times the rate of its constraint).
    pub(super) fn loop_forces(&mut self, loops: &[LoopRows], first: usize) -> Vec<WheelForce> {
        let model = self.model;
        let mut out = Vec::new();
        let mut next = first;
        for (l, rows) in model.loops.iter().zip(loops) {
            let mut groups = vec![self.zeros(); 1 + rows.axes.len()];
            for &k in &rows.kept {
                groups[k / 3][k % 3] = self.g.var(Var::Multiplier(next));
                next += 1;
            }
            let (mut ta, mut tb) = (self.zeros(), self.zeros());
            let force = match rows.slide {
                None => groups[0],
                Some([e, gap]) => {
                    let lg = self.cross(&groups[0], &gap);
                    let t = self.cross(&e, &lg);
                    ta = self.add3(&ta, &t);
                    self.cross(&e, &groups[0])
                }
            };
            for (mu, [ea, eb]) in groups[1..].iter().zip(&rows.axes) {
                let bm = self.cross(eb, mu);
                let a = self.cross(ea, &bm);
                ta = self.add3(&ta, &a);
                let ma = self.cross(mu, ea);
                let b = self.cross(eb, &ma);
                tb = self.add3(&tb, &b);
            }
            let couples = (!rows.axes.is_empty() || rows.slide.is_some()).then_some([ta, tb]);
            let minus = std::array::from_fn(|k| self.g.neg(force[k]));
            for (side, body, point, f) in [
                (0, l.a, rows.points[0], force),
                (1, l.b, rows.points[1], minus),
            ] {
                if let Some(body) = body {
                    out.push(WheelForce {
                        body,
                        point,
                        force: f,
                        torque: couples.map(|c| c[side]),
                    });
                }
            }
        }
        out
    }
}
