//! The language-neutral plan of a model's generated code: one hash-consed DAG per function,
//! the hoisted parameter constants, the LDLᵀ solve. Every printer (Rust, C, MATLAB) prints
//! this same plan, so all languages share the CSE, the hoisting and the operation counts.

use std::collections::BTreeSet;

use unicycle_derive::graph::{Graph, Id as GraphId, PolyMemo};
use unicycle_derive::ir::Poly;
use unicycle_derive::{Lower, Model};

use crate::constants::Constants;
use crate::dag::{Dag, Id, Node, Ops};
use crate::ldlt::{self, Solve};
use crate::table::{Alternative, Arg, Ctx, Kind, Len, Out, Row, RowId, ROWS};
use crate::Error;

/// The tolerances of a constrained model's runtime, printed into its C and MATLAB: the
/// runtime's own file, included by path (this crate cannot depend on the runtime, whose
/// `build.rs` depends on this one), so that there is one set.
#[path = "../../generated/src/tolerance.rs"]
pub mod tolerance;

/// Above this many coordinates a table row's alternative (the recursions' way, where a model
/// has it) is taken alone: measured, it takes fewer operations there (TALOS, 32 joints: its
/// Jacobians 155461 against 185950, `∂(M u̇)/∂q` 68954 against 177748; below, small arms keep
/// the rows' in some functions), and building both doubled the code generation's time.
pub const RECURSION_ALONE_ABOVE: usize = 16;

/// Functions of more nodes than this keep the DAG's order (by id: children first, as
/// `from_graph` built them) instead of [`Dag::schedule`]'s: measured, scheduling the 64-link spatial
/// chain's mass matrix and momentum (600k statements each) took 1.5–3 s of its 10–13 s
/// derive, for functions whose C takes gcc many minutes anyway; its forward and inverse
/// dynamics (34k and 14k statements) are scheduled.
pub const SCHEDULE_UP_TO: usize = 100_000;

/// Which arguments a generated function takes (besides `q`).
#[derive(Clone, Copy, Debug)]
pub struct Args {
    pub u: bool,
    pub tau: bool,
    pub a: bool,
    pub lambda: bool,
}

impl Args {
    fn of(row: &Row) -> Args {
        Args {
            u: row.has(Arg::U),
            tau: row.has(Arg::Tau),
            a: row.has(Arg::Udot),
            lambda: row.has(Arg::Lambda),
        }
    }
}

/// Outputs that are the right-hand sides `B` of `M X = B`, solved by loops after the
/// straight-line code (`unicycle_dynamics::columns`, and its spelling in C and MATLAB): the
/// function's roots are its outputs' `B`, block after block (each `n × width`, row-major), then
/// the factor of `M` (`n (n − 1) / 2` entries of `L`, `n` reciprocal pivots).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Columns {
    pub n: usize,
    pub widths: Vec<usize>,
    /// The loops' operations at most (set by the plan).
    pub ops: usize,
}

impl Columns {
    /// The number of entries of `B`, the outputs.
    pub fn outputs(&self) -> usize {
        self.n * self.widths.iter().sum::<usize>()
    }

    /// The length of the packed `L`.
    pub fn lower(&self) -> usize {
        self.n * self.n.saturating_sub(1) / 2
    }

    /// The loops' multiplications and subtractions at most, for `nonzero` entries of `L`
    /// (forward and back substitution, and the pivots).
    fn ops(&self, nonzero: usize) -> (usize, usize) {
        let w: usize = self.widths.iter().sum();
        (2 * nonzero * w + self.n * w, 2 * nonzero * w)
    }
}

/// Outputs that take the pair terms of the inverse dynamics' derivatives by loops after the
/// straight-line code (`unicycle_dynamics::pairs`, and its spelling in C and MATLAB): the
/// function's first [`Pairs::vectors`] roots are the per-motion vectors (`pairs::STRIDE` per
/// motion); the loops add the pair terms, times `-1` where `negate`, to the first two `n × n`
/// blocks of what follows (the outputs `∂τ/∂q`, `∂τ/∂u`, or the right-hand sides of a
/// [`Columns`] solve).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Pairs {
    pub n: usize,
    /// Per motion (parents first), its coordinate and its parent motion.
    pub coord: Vec<usize>,
    pub parent: Vec<Option<usize>>,
    pub negate: bool,
    /// The loops' operations at most (set by the plan).
    pub ops: usize,
}

/// Multiplications and additions of the pair loops per pair of motions, at most: six dot
/// products of 6-vectors, their sums and signs.
pub const PAIR_OPS: usize = 80;

impl Pairs {
    /// The number of per-motion vector entries before the outputs.
    pub fn vectors(&self) -> usize {
        48 * self.coord.len()
    }

    /// Pairs of a motion and one at or above it.
    pub fn pairs(&self) -> usize {
        (0..self.coord.len())
            .map(|e| std::iter::successors(Some(e), |&j| self.parent[j]).count())
            .sum()
    }
}

/// One generated function: straight-line code over its DAG.
pub struct Function {
    pub args: Args,
    pub dag: Dag,
    /// The nodes to evaluate, children first: in [`Dag::schedule`]'s order up to
    /// [`SCHEDULE_UP_TO`] nodes, else by id.
    pub live: Vec<Id>,
    /// One root per output (`None`: the output is zero).
    pub roots: Vec<Option<Id>>,
    pub ops: Ops,
    /// Coordinates whose sin or cos is used, and which of the two.
    pub angles: BTreeSet<usize>,
    pub used_trig: BTreeSet<Node>,
    /// Coordinates whose value itself is used (polynomially: a slider, a free height).
    pub coords: BTreeSet<usize>,
    pub rates: BTreeSet<usize>,
    pub inputs: BTreeSet<usize>,
    pub accels: BTreeSet<usize>,
    pub multipliers: BTreeSet<usize>,
    /// Hoisted constants used, by index.
    pub consts: BTreeSet<usize>,
    /// How the outputs were chosen where the table row has an alternative (for the docs).
    pub note: Option<String>,
    /// Its reciprocals are pivots, positive where the mass matrix is positive definite (the
    /// articulated-body algorithm's): evaluation fails on one that is not.
    pub pivots: bool,
    /// Outputs solved by loops after the straight-line code (its roots then hold more than
    /// the outputs); counted in `ops`.
    pub columns: Option<Columns>,
    /// Pair terms added by loops after the straight-line code (its roots then begin with the
    /// vectors), before any `columns`; counted in `ops`.
    pub pairs: Option<Pairs>,
}

impl Function {
    /// The function of some roots of `g`, its parameter-only subgraphs hoisted into `consts`.
    fn build(
        g: &Graph,
        ids: &[GraphId],
        consts: &mut Constants,
        memo: &mut PolyMemo,
        row: &Row,
        model: &Model,
    ) -> Result<Function, Error> {
        let args = Args::of(row);
        let mut dag = Dag::default();
        let roots = crate::from_graph::build(&mut dag, consts, memo, g, ids, model)?;
        let outputs: Vec<Id> = roots.iter().flatten().copied().collect();
        let live = dag.reachable(&outputs);
        let live: Vec<Id> = match live.len() > SCHEDULE_UP_TO {
            true => live,
            false => dag.schedule(&live, &outputs),
        };
        let ops = Ops::of(&dag, &live);
        let mut f = Function {
            args,
            dag,
            live,
            roots,
            ops,
            angles: BTreeSet::new(),
            used_trig: BTreeSet::new(),
            coords: BTreeSet::new(),
            rates: BTreeSet::new(),
            inputs: BTreeSet::new(),
            accels: BTreeSet::new(),
            multipliers: BTreeSet::new(),
            consts: BTreeSet::new(),
            note: None,
            pivots: row.kind == Kind::Pivoted,
            columns: None,
            pairs: None,
        };
        for &id in &f.live {
            match f.dag.nodes[id] {
                Node::Sin(i) | Node::Cos(i) => {
                    f.angles.insert(i);
                    f.used_trig.insert(f.dag.nodes[id].clone());
                }
                Node::Rate(i) => {
                    f.rates.insert(i);
                }
                Node::Input(i) => {
                    f.inputs.insert(i);
                }
                Node::Coord(i) => {
                    f.coords.insert(i);
                }
                Node::Accel(i) => {
                    f.accels.insert(i);
                }
                Node::Multiplier(i) => {
                    f.multipliers.insert(i);
                }
                Node::Const(i) => {
                    f.consts.insert(i);
                }
                _ => {}
            }
        }
        // Every variable must be an argument: a quantity the state does not hold (a contact
        // coordinate, an input of a function without `tau`) would print as an unknown name.
        let bad = |what: &str| {
            Err(Error::Generate(format!(
                "model '{}': {} depends on {what}, which is not one of its arguments",
                model.name,
                row.name()
            )))
        };
        // In `q`'s entries: the contact coordinates come after the free joints' seven and
        // the other generalized ones.
        let n = model.n() + model.free.len();
        if let Some(&i) = f.coords.iter().chain(&f.angles).find(|&&i| i >= n) {
            let name = &model.coords[i - model.free.len()];
            return bad(&format!("the contact coordinate '{name}'"));
        }
        if !f.args.tau && !f.inputs.is_empty() {
            return bad("the inputs");
        }
        if !f.args.u && !f.rates.is_empty() {
            return bad("the speeds");
        }
        if !f.args.a && !f.accels.is_empty() {
            return bad("the accelerations");
        }
        if !f.args.lambda && !f.multipliers.is_empty() {
            return bad("the wheels' contact forces");
        }
        Ok(f)
    }
}

impl Function {
    /// Marks the outputs as right-hand sides solved by loops, their operations counted with
    /// the factor's nonzero entries.
    fn solve_by_loops(&mut self, mut cols: Columns) {
        let at = self.pairs.as_ref().map_or(0, Pairs::vectors) + cols.outputs();
        let nonzero = self.roots[at..at + cols.lower()]
            .iter()
            .filter(|r| r.is_some_and(|id| !matches!(self.dag.nodes[id], Node::Lit(0))))
            .count();
        let (muls, adds) = cols.ops(nonzero);
        self.ops.muls += muls;
        self.ops.adds += adds;
        cols.ops = muls + adds;
        self.columns = Some(cols);
    }

    /// Marks the first roots as the vectors of pair terms summed by loops, their operations
    /// counted.
    fn pairs_by_loops(&mut self, mut pairs: Pairs) {
        let ops = PAIR_OPS * pairs.pairs();
        self.ops.muls += ops / 2;
        self.ops.adds += ops - ops / 2;
        pairs.ops = ops;
        self.pairs = Some(pairs);
    }
}

/// Everything the printers need for one model.
pub struct Plan<'a> {
    pub model: &'a Model,
    /// The diagonal entries of M that are constants (parameters only), as polynomials (zero
    /// where not constant): the hoisted pivots' values.
    pub pivots: Vec<Poly>,
    pub n: usize,
    /// The length of `q`: `n`, or with free joints one more per joint (its quaternion).
    pub nq: usize,
    pub n_in: usize,
    /// Upper-triangle entries of M, in the order of a symmetric output.
    pub upper: Vec<(usize, usize)>,
    pub consts: Constants,
    /// Every straight-line function of the [`table`](crate::table) this model has, in table
    /// order.
    pub functions: Vec<Planned>,
    /// The mass matrix's constant, uncoupled pivot rows (reciprocals hoisted).
    pub hoisted: Vec<usize>,
    pub solve: Solve,
    pub ops: Vec<(&'static str, Ops)>,
    /// A model with rolling wheels: its forward dynamics solves with the constraints.
    pub constrained: bool,
    /// The rows asked for and those they are built from (`None`: all; see [`plan_only`]).
    pub selected: Option<BTreeSet<RowId>>,
    /// Notes of rows planned without a function of their own (`forward_dynamics` by the solve,
    /// where the recursion took more operations).
    pub notes: Vec<(RowId, String)>,
    /// The names of the `reactions` outputs: the joints' force components as written, then
    /// the derived reaction moments `<joint>_M<axis>`.
    pub reaction_names: Vec<String>,
    /// The model has the task-space kinematics (`When::TaskSpace` rows).
    pub task_space: bool,
    /// The output frames' names, in index order (empty without the task-space kinematics).
    pub frame_names: Vec<String>,
    /// The [`Kind::PerFrame`] rows' functions, one per output frame.
    pub per_frame: Vec<(RowId, Vec<Function>)>,
}

/// A table row's function, planned.
pub struct Planned {
    pub row: &'static Row,
    pub f: Function,
}

impl Plan<'_> {
    /// Where each free joint's quaternion stands in `q` (its `[qx, qy, qz, qw]`).
    pub fn quaternions(&self) -> Vec<usize> {
        (0..self.model.free.len())
            .map(|f| self.model.pose_q_index(7 * f + 3))
            .collect()
    }

    /// The planned function of a row.
    pub fn get(&self, id: RowId) -> Option<&Function> {
        self.functions.iter().find(|p| p.row.id == id).map(|p| &p.f)
    }

    /// [`Plan::get`], an error when the model has no such function.
    pub fn function(&self, id: RowId) -> Result<&Function, Error> {
        self.get(id).ok_or_else(|| {
            Error::Generate(format!(
                "model '{}' has no generated function '{}'",
                self.model.name,
                id.name()
            ))
        })
    }

    /// How a function's outputs were chosen, where its row has an alternative.
    pub fn note(&self, id: RowId) -> Option<&str> {
        self.get(id).and_then(|f| f.note.as_deref()).or_else(|| {
            self.notes
                .iter()
                .find(|(n, _)| *n == id)
                .map(|(_, note)| note.as_str())
        })
    }

    /// A [`Kind::PerFrame`] row's functions, one per output frame (none where the model has
    /// not that row).
    pub fn frames(&self, id: RowId) -> &[Function] {
        self.per_frame
            .iter()
            .find(|(r, _)| *r == id)
            .map_or(&[], |(_, f)| f.as_slice())
    }

    /// The rows this model has (straight-line and special), in table order; of a plan of some
    /// functions only, those.
    pub fn rows(&self) -> impl Iterator<Item = &'static Row> + '_ {
        let (constrained, task_space) = (self.constrained, self.task_space);
        ROWS.iter()
            .filter(move |r| r.applies(constrained, task_space))
            .filter(|r| self.selected.as_ref().is_none_or(|s| s.contains(&r.id)))
    }

    /// Whether a hoisted constant holds the reciprocal of the total mass (then `Model::new`
    /// and `<m>_init` compute the total first).
    pub fn uses_total_mass(&self) -> bool {
        let k = unicycle_derive::ir::Var::InvP(self.model.total_mass_index());
        self.consts
            .polys
            .iter()
            .any(|p| p.terms.keys().flatten().any(|&(v, _)| v == k))
    }

    /// The length of a shape's dimension for this model.
    pub fn len(&self, l: Len) -> usize {
        match l {
            Len::Dof => self.n,
            Len::Inputs => self.n_in,
            Len::Contact => self.model.coords.len() - self.n,
            Len::Holonomic => self.model.dependent.len(),
            Len::Constraints => self.model.dependent_speeds.len(),
            Len::Reactions => self.get(RowId::Reactions).map_or(0, |f| f.roots.len()),
            Len::Three => 3,
            Len::Six => 6,
        }
    }

    /// How many outputs an output shape has.
    pub fn size(&self, o: Out) -> usize {
        match o {
            Out::Scalar => 1,
            Out::Symmetric => self.upper.len(),
            Out::Vector(l) => self.len(l),
            Out::Grid(r, c) | Out::Flat(r, c) => self.len(r) * self.len(c),
        }
    }

    /// Index into `upper` (and the mass outputs) of entry `(i, j)` of the symmetric M.
    pub fn upper_index(&self, i: usize, j: usize) -> usize {
        let key = (i.min(j), i.max(j));
        self.upper
            .iter()
            .position(|&p| p == key)
            .unwrap_or_default()
    }
}

/// Plans a derivation's generated functions from its [`unicycle_derive::Lowered`] IR, either
/// form alike: one function per row of the table that the model has, in table order (which
/// numbers the hoisted constants).
pub fn plan<D: Lower + ?Sized>(d: &D) -> Result<Plan<'_>, Error> {
    plan_only(d, None)
}

/// [`plan`] of some of the generated functions only (by their table names; the C and MATLAB
/// API of a large model without the functions whose code a user does not want to compile),
/// with the functions they are built from; `None`: all. An unknown name is an error that
/// lists the known ones.
pub fn plan_only<'d, D: Lower + ?Sized>(
    d: &'d D,
    only: Option<&[String]>,
) -> Result<Plan<'d>, Error> {
    let model = d.model();
    let der = Error::Model;
    let ir = d.lower().map_err(der)?;
    let n = model.n();
    let n_in = model.inputs.len();
    let constrained = ir.constraints.is_some();
    let task_space = ir.task_space.is_some();
    let upper: Vec<(usize, usize)> = (0..n).flat_map(|i| (i..n).map(move |j| (i, j))).collect();
    let mut ctx = Ctx {
        ir,
        n,
        n_in,
        upper: upper.clone(),
        rhs: Vec::new(),
        columns: None,
        pairs: None,
    };
    // r = Q − C − G.
    let rows = ctx.ir.rows.clone();
    ctx.rhs = (0..n)
        .map(|i| {
            ctx.ir.combine(&[
                (1, rows.forces[i], None),
                (-1, rows.coriolis[i], None),
                (-1, rows.gravity[i], None),
            ])
        })
        .collect::<Result<_, _>>()
        .map_err(der)?;
    let g = &ctx.ir.graph;
    let pattern: Vec<Vec<bool>> = (0..n)
        .map(|i| (0..n).map(|j| !g.is_zero(rows.mass[i][j])).collect())
        .collect();
    let constant: Vec<bool> = (0..n).map(|i| g.is_constant(rows.mass[i][i])).collect();
    let pivots = (0..n)
        .map(|i| {
            Ok(g.constant_poly(rows.mass[i][i])
                .map_err(der)?
                .unwrap_or_default())
        })
        .collect::<Result<_, Error>>()?;
    let hoisted = ldlt::hoistable(&pattern, &constant);
    let solve = ldlt::solve(&pattern, &hoisted);
    let mut consts = Constants::default();
    let mut ops = Vec::new();
    let mut functions = Vec::new();
    let mut notes = Vec::new();
    let mut memo = PolyMemo::default();
    let selected = select(only, constrained)?;
    let mut per_frame = Vec::new();
    for row in ROWS
        .iter()
        .filter(|r| r.applies(constrained, task_space))
        .filter(|r| selected.as_ref().is_none_or(|s| s.contains(&r.id)))
    {
        if row.kind == Kind::PerFrame {
            let mut fs = Vec::with_capacity(model.frames_out.len());
            for k in 0..model.frames_out.len() {
                let ids = crate::table::frame_roots(row.id, &ctx, k).map_err(der)?;
                fs.push(Function::build(
                    &ctx.ir.graph,
                    &ids,
                    &mut consts,
                    &mut memo,
                    row,
                    model,
                )?);
            }
            // The costliest frame's count (each call evaluates one).
            if let Some(f) = fs.iter().max_by_key(|f| f.ops.total()) {
                ops.push((row.name(), f.ops));
            }
            per_frame.push((row.id, fs));
            continue;
        }
        if row.kind == Kind::ForwardDynamics && !constrained {
            match recursive_forward_dynamics(
                &mut ctx,
                &mut consts,
                &mut memo,
                &functions,
                &solve,
                row,
                model,
            )? {
                Some(Ok(f)) => {
                    ops.push((row.name(), f.ops));
                    functions.push(Planned { row, f });
                }
                Some(Err(note)) => notes.push((row.id, note)),
                None => {}
            }
            continue;
        }
        let Some(roots) = row.roots else { continue };
        // Other ways to the same outputs: whichever takes fewest operations (the row's own
        // first on a tie). Above RECURSION_ALONE_ABOVE coordinates the recursions' ways (O(n)
        // nodes per row where the rows' take O(n²)) are taken without building the row's own
        // for comparison.
        let alts: Vec<&Alternative> =
            std::iter::successors(row.alternative.as_ref(), |a| a.more).collect();
        let alone = n > RECURSION_ALONE_ABOVE && !alts.is_empty();
        let before = consts.clone();
        let mut built: Vec<(&str, Function, Constants)> = Vec::new();
        let mut build = |ctx: &mut Ctx, ids: &[GraphId], name: &'static str| {
            let mut k = before.clone();
            let mut f = Function::build(&ctx.ir.graph, ids, &mut k, &mut memo, row, model)?;
            if let Some(pairs) = ctx.pairs.take() {
                f.pairs_by_loops(pairs);
            }
            if let Some(cols) = ctx.columns.take() {
                f.solve_by_loops(cols);
            }
            Ok::<_, Error>((name, f, k))
        };
        if alone {
            for alt in &alts {
                let ids = (alt.roots)(&mut ctx).map_err(der)?;
                if !ids.is_empty() {
                    built.push(build(&mut ctx, &ids, alt.other)?);
                }
            }
        }
        let own_built = built.is_empty();
        if own_built {
            let ids = roots(&mut ctx).map_err(der)?;
            built.push(build(&mut ctx, &ids, alts.first().map_or("", |a| a.own))?);
            for alt in alts.iter().filter(|_| !alone) {
                let ids = (alt.roots)(&mut ctx).map_err(der)?;
                if !ids.is_empty() {
                    built.push(build(&mut ctx, &ids, alt.other)?);
                }
            }
        }
        let best = (0..built.len())
            .min_by_key(|&i| (built[i].1.ops.total(), i))
            .unwrap_or_default();
        let others: Vec<String> = built
            .iter()
            .enumerate()
            .filter(|&(i, _)| i != best)
            .map(|(_, (name, f, _))| format!("{name} takes {}", f.ops.total()))
            .collect();
        let (name, mut f, k) = built.swap_remove(best);
        consts = k;
        // "By X: n operations[, where Y takes m[ and Z takes k]][ (above N coordinates without
        // building W for comparison)]." (nothing where nothing else was built or skipped).
        let total = f.ops.total();
        let mut note = format!("By {name}: {total} operations");
        // " (N of them in the loops over its pairs[, M in the loops that solve its columns])".
        let loops: Vec<String> = [
            f.pairs
                .as_ref()
                .map(|p| (p.ops, "the loops over its pairs")),
            f.columns
                .as_ref()
                .map(|c| (c.ops, "the loops that solve its columns")),
        ]
        .into_iter()
        .flatten()
        .enumerate()
        .map(|(k, (ops, what))| match k {
            0 => format!("{ops} of them in {what}"),
            _ => format!("{ops} in {what}"),
        })
        .collect();
        if !loops.is_empty() {
            note.push_str(&format!(" ({})", loops.join(", ")));
        }
        if !others.is_empty() {
            note.push_str(&format!(", where {}", others.join(" and ")));
        }
        let skipped = alts.first().filter(|_| alone && !own_built);
        if let Some(alt) = skipped {
            note.push_str(&format!(
                " (above {RECURSION_ALONE_ABOVE} coordinates without building {} for comparison)",
                alt.own
            ));
        }
        note.push('.');
        f.note = (skipped.is_some() || !others.is_empty() || !loops.is_empty()).then_some(note);
        // Only the constraint functions may divide or take roots (of the contact geometry).
        if !row.fallible
            && f.live
                .iter()
                .any(|&id| matches!(f.dag.nodes[id], Node::Inv(_) | Node::Sqrt(_)))
        {
            return Err(Error::Generate(format!(
                "{} holds a division or square root of the state: only the constraint \
                 functions may",
                row.name()
            )));
        }
        ops.push((row.name(), f.ops));
        functions.push(Planned { row, f });
    }

    let reaction_names = model
        .joints
        .iter()
        .flat_map(|j| j.forces.iter().cloned())
        .chain(ctx.ir.moments.iter().map(|(name, _)| name.clone()))
        .collect();
    Ok(Plan {
        model,
        pivots,
        n,
        nq: n + model.free.len(),
        n_in,
        upper,
        consts,
        functions,
        hoisted,
        solve,
        ops,
        constrained,
        notes,
        selected,
        reaction_names,
        task_space,
        frame_names: match task_space {
            true => model.frames_out.iter().map(|f| f.name.clone()).collect(),
            false => Vec::new(),
        },
        per_frame,
    })
}

/// `forward_dynamics` by the articulated-body algorithm (straight-line code, its pivots
/// checked positive), where the derivation has it and it takes fewer operations than
/// `mass_and_rhs` with the unrolled LDLᵀ solve; else the note that keeps the solve (`None`:
/// the derivation has no recursion). The note says which and why, in every language's docs.
fn recursive_forward_dynamics(
    ctx: &mut Ctx,
    consts: &mut Constants,
    memo: &mut PolyMemo,
    functions: &[Planned],
    solve: &Solve,
    row: &'static Row,
    model: &Model,
) -> Result<Option<Result<Function, String>>, Error> {
    let Some(ids) = ctx.ir.forward_dynamics.clone() else {
        return Ok(None);
    };
    let Some(terms) = functions.iter().find(|p| p.row.id == RowId::MassAndRhs) else {
        return Ok(None);
    };
    let own = terms.f.ops.total() + solve.ops().total();
    let mut other_consts = consts.clone();
    let mut f = Function::build(&ctx.ir.graph, &ids, &mut other_consts, memo, row, model)?;
    let theirs = f.ops.total();
    let (chosen, n_chosen, rejected, n_rejected) = if theirs < own {
        *consts = other_consts;
        (RECURSIVE, theirs, SOLVE, own)
    } else {
        (SOLVE, own, RECURSIVE, theirs)
    };
    let note = format!("By {chosen}: {n_chosen} operations, where {rejected} takes {n_rejected}.");
    if theirs < own {
        f.note = Some(note);
        f.pivots = true;
        Ok(Some(Ok(f)))
    } else {
        Ok(Some(Err(note)))
    }
}

const RECURSIVE: &str = "the articulated-body algorithm";
const SOLVE: &str = "`M` and `Q - C - G` with an unrolled LDL^T solve";

/// The rows of `only` and the rows they are built from: the unconstrained forward dynamics from
/// `mass_and_rhs`; with wheels, the solve, `consistent` and the constraint forces from every
/// constraint function.
fn select(only: Option<&[String]>, constrained: bool) -> Result<Option<BTreeSet<RowId>>, Error> {
    let Some(only) = only else { return Ok(None) };
    let mut out = BTreeSet::new();
    for name in only {
        match RowId::from_name(name) {
            Some(id) => out.insert(id),
            None => {
                let mut known: Vec<&str> = ROWS.iter().map(|r| r.name()).collect();
                known.dedup();
                return Err(Error::Generate(format!(
                    "unknown generated function '{name}' (known: {})",
                    known.join(", ")
                )));
            }
        };
    }
    let special = [
        RowId::ForwardDynamics,
        RowId::ConstraintForces,
        RowId::Consistent,
    ];
    if special.iter().any(|s| out.contains(s)) {
        out.insert(RowId::MassAndRhs);
        if constrained {
            for r in ROWS
                .iter()
                .filter(|r| r.when == crate::table::When::Constrained)
            {
                out.insert(r.id);
            }
            out.insert(RowId::ForwardDynamics);
        }
    }
    Ok(Some(out))
}
