//! A planned function as a tape for numeric evaluation, without compiling anything: what the
//! CLI runs for a model file that is not compiled into the runtime. Same DAG, same hoisted
//! constants, same operation counts as the generated code — interpreted instead of compiled.

use unicycle_derive::ir::{Poly, Values};
use unicycle_derive::Model;

use crate::dag::Node;
use crate::plan::Function;

#[derive(Clone, Copy, Debug)]
enum Instr {
    Lit(f64),
    Const(u32),
    Sin(u32),
    Cos(u32),
    Rate(u32),
    Accel(u32),
    Input(u32),
    Multiplier(u32),
    Coord(u32),
    Add(u32, u32),
    Sub(u32, u32),
    Mul(u32, u32),
    Neg(u32),
    Inv(u32),
    /// `1 / x` of a pivot: NaN unless `x > 0` (the outputs then are not finite).
    Pivot(u32),
    Sqrt(u32),
}

/// The runtime's column solve (`unicycle_dynamics::columns`), included by path: this crate
/// cannot depend on the runtime, whose `build.rs` depends on this one.
#[path = "../../generated/src/columns.rs"]
mod columns;

/// The runtime's pair loops (`unicycle_dynamics::pairs`), included by path likewise.
#[path = "../../generated/src/pairs.rs"]
mod pairs;

/// One function's instructions, each writing the next slot, and the slots of its outputs.
#[derive(Clone, Debug)]
pub struct Tape {
    code: Vec<Instr>,
    outputs: Vec<Option<u32>>,
    /// Outputs solved by loops after the instructions ([`Function::columns`]): the slots
    /// of the factor follow the outputs'.
    columns: Option<crate::plan::Columns>,
    /// Pair terms added by loops after the instructions ([`Function::pairs`]): the slots of
    /// their vectors precede the outputs'.
    pairs: Option<crate::plan::Pairs>,
}

/// The inputs of an evaluation.
pub struct Args<'a> {
    pub consts: &'a [f64],
    pub q: &'a [f64],
    pub u: &'a [f64],
    pub tau: &'a [f64],
    pub udot: &'a [f64],
    /// The wheels' multipliers (the reactions of a model with wheels).
    pub lambda: &'a [f64],
}

impl Tape {
    pub fn new(f: &Function) -> Tape {
        let mut slot = vec![u32::MAX; f.dag.nodes.len()];
        let mut code = Vec::with_capacity(f.live.len());
        for &id in &f.live {
            let s = |i: usize| slot[i];
            let ins = match f.dag.nodes[id] {
                Node::Lit(bits) => Instr::Lit(f64::from_bits(bits)),
                Node::Const(i) => Instr::Const(i as u32),
                Node::Sin(i) => Instr::Sin(i as u32),
                Node::Cos(i) => Instr::Cos(i as u32),
                Node::Rate(i) => Instr::Rate(i as u32),
                Node::Accel(i) => Instr::Accel(i as u32),
                Node::Input(i) => Instr::Input(i as u32),
                Node::Multiplier(i) => Instr::Multiplier(i as u32),
                Node::Coord(i) => Instr::Coord(i as u32),
                Node::Add(a, b) => Instr::Add(s(a), s(b)),
                Node::Sub(a, b) => Instr::Sub(s(a), s(b)),
                Node::Mul(a, b) => Instr::Mul(s(a), s(b)),
                Node::Neg(a) => Instr::Neg(s(a)),
                Node::Inv(a) if f.pivots => Instr::Pivot(s(a)),
                Node::Inv(a) => Instr::Inv(s(a)),
                Node::Sqrt(a) => Instr::Sqrt(s(a)),
            };
            slot[id] = code.len() as u32;
            code.push(ins);
        }
        let outputs = f.roots.iter().map(|r| r.map(|id| slot[id])).collect();
        Tape {
            code,
            outputs,
            columns: f.columns.clone(),
            pairs: f.pairs.clone(),
        }
    }

    /// Number of outputs.
    pub fn len(&self) -> usize {
        let vectors = self.pairs.as_ref().map_or(0, crate::plan::Pairs::vectors);
        self.columns
            .as_ref()
            .map_or(self.outputs.len() - vectors, |c| c.outputs())
    }

    pub fn is_empty(&self) -> bool {
        self.outputs.is_empty()
    }

    /// Evaluates into `out` (one value per output); `scratch` is reused between calls.
    pub fn eval(&self, a: &Args<'_>, scratch: &mut Vec<f64>, out: &mut [f64]) {
        scratch.clear();
        for ins in &self.code {
            let v = |i: u32| scratch[i as usize];
            let x = match *ins {
                Instr::Lit(c) => c,
                Instr::Const(i) => a.consts[i as usize],
                Instr::Sin(i) => a.q[i as usize].sin(),
                Instr::Cos(i) => a.q[i as usize].cos(),
                Instr::Rate(i) => a.u[i as usize],
                Instr::Accel(i) => a.udot[i as usize],
                Instr::Input(i) => a.tau[i as usize],
                Instr::Multiplier(i) => a.lambda[i as usize],
                Instr::Coord(i) => a.q[i as usize],
                Instr::Add(p, q) => v(p) + v(q),
                Instr::Sub(p, q) => v(p) - v(q),
                Instr::Mul(p, q) => v(p) * v(q),
                Instr::Neg(p) => -v(p),
                // NaN where the compiled code returns Err (the interpreted path checks results).
                Instr::Inv(p) => 1.0 / v(p),
                Instr::Pivot(p) if v(p) > 0.0 => 1.0 / v(p),
                Instr::Pivot(_) => f64::NAN,
                Instr::Sqrt(p) => v(p).sqrt(),
            };
            scratch.push(x);
        }
        let value = |r: &Option<u32>| r.map_or(0.0, |i| scratch[i as usize]);
        let (vectors, outputs) = self
            .outputs
            .split_at(self.pairs.as_ref().map_or(0, crate::plan::Pairs::vectors));
        for (o, r) in out.iter_mut().zip(outputs) {
            *o = value(r);
        }
        if let Some(p) = &self.pairs {
            let v: Vec<f64> = vectors.iter().map(value).collect();
            let parent: Vec<usize> = p.parent.iter().map(|x| x.unwrap_or(pairs::NONE)).collect();
            let nn = p.n * p.n;
            if let Some(blocks) = out.get_mut(..2 * nn) {
                let (dq, du) = blocks.split_at_mut(nn);
                let sign = if p.negate { -1.0 } else { 1.0 };
                pairs::accumulate(&v, &p.coord, &parent, p.n, sign, dq, du);
            }
        }
        if let Some(c) = &self.columns {
            let factor = &outputs[c.outputs()..];
            let (l, d) = factor.split_at(c.lower());
            let l: Vec<f64> = l.iter().map(value).collect();
            let d: Vec<f64> = d.iter().map(value).collect();
            let mut at = 0;
            for &w in &c.widths {
                let block = out.get_mut(at..at + c.n * w).unwrap_or_default();
                columns::solve(&l, &d, block, c.n, w);
                at += c.n * w;
            }
        }
    }
}

/// A plan's hoisted parameter constants (`plan.consts.polys`) at these parameter values of
/// `model` (`None` when a square root's argument is not positive).
pub fn constants(model: &Model, polys: &[Poly], params: &[f64]) -> Option<Vec<f64>> {
    let all = model.with_derived(params)?;
    let v = Values {
        params: &all,
        coords: &[],
        rates: &[],
        accels: &[],
        inputs: &[],
        extras: &[],
    };
    Some(polys.iter().map(|p| p.eval(&v)).collect())
}
