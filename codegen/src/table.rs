//! The generated functions, one row each: its name, arguments, outputs, whether it can fail,
//! which models have it, its documentation and how its outputs are built from the IR. The
//! plan builds every row's function; the Rust (f64 and f32), C and MATLAB printers and the
//! CLI's interpreted tapes read the rows. A new generated function is one row here.

use std::collections::HashMap;

use unicycle_derive::graph::Id;
use unicycle_derive::ir::Var;
use unicycle_derive::{Error, Lowered};

use crate::derivatives::How;

/// An argument of a generated function (besides the model).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Arg {
    Q,
    U,
    Tau,
    Udot,
    /// The multipliers `λ` of the wheels' constraints (`constraint_forces`).
    Lambda,
    /// An output frame's index (`FRAME_NAMES`): the function is one straight-line body per
    /// frame behind a dispatch on it ([`Kind::PerFrame`]).
    Frame,
}

/// A length in an output's shape.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Len {
    Dof,
    Inputs,
    /// The contact coordinates' rates (two, or none for a fixed base).
    Contact,
    /// The holonomic constraints (dependent coordinates).
    Holonomic,
    /// The velocity constraints (dependent speeds).
    Constraints,
    /// The joints' reaction force components, then their reaction moments.
    Reactions,
    /// Three: a point or a direction in space.
    Three,
    /// Six: a linear then an angular part.
    Six,
}

/// One output of a generated function.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Out {
    Scalar,
    /// The symmetric mass matrix, from its upper triangle.
    Symmetric,
    Vector(Len),
    /// Rows × columns (Rust: an array of rows; C: row-major; MATLAB: a matrix).
    Grid(Len, Len),
    /// Rows × columns flattened row-major (Rust: one array; C: row-major; MATLAB: a matrix).
    Flat(Len, Len),
}

/// Which models have a function.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum When {
    Always,
    /// Models without rolling `[[wheels]]` (a tree: no constraint forces).
    Unconstrained,
    /// Models with rolling `[[wheels]]` (constraint functions).
    Constrained,
    /// Models whose frames are all placed by `q` (no contact coordinates: a rolling base's
    /// `x, y` are not in the state): the task-space kinematics.
    TaskSpace,
}

/// How a function's body is made.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// Straight-line code over the outputs' roots.
    Straight,
    /// The accelerations: the LDLᵀ solve, or with constraints the elimination of the
    /// dependent speeds (per language).
    ForwardDynamics,
    /// Completing a state on the constraint manifold (per language).
    Consistent,
    /// The constraint forces at the accelerations of the forward dynamics (per language).
    ConstraintForces,
    /// One straight-line body per output frame ([`frame_roots`]), chosen by the `frame`
    /// argument; an index out of range is an error.
    PerFrame,
    /// Straight-line code that divides by pivots of the mass matrix (an LDLᵀ or the
    /// articulated-body algorithm in the graph): each reciprocal pivot is checked positive,
    /// the inputs and outputs finite, and the outputs written only on success.
    Pivoted,
}

/// What a row's roots are built from: the IR and the rows of `r = Q − C − G`.
pub struct Ctx {
    pub ir: Lowered,
    pub n: usize,
    pub n_in: usize,
    /// Upper-triangle entries of M, in the order of a [`Out::Symmetric`] output.
    pub upper: Vec<(usize, usize)>,
    /// `r = Q − C − G`.
    pub rhs: Vec<Id>,
    /// Set by a row's roots that are right-hand sides for loops ([`crate::plan::Columns`]);
    /// the plan takes it with them.
    pub columns: Option<crate::plan::Columns>,
    /// Set by a row's roots that begin with the vectors of pair terms for loops
    /// ([`crate::plan::Pairs`]).
    pub pairs: Option<crate::plan::Pairs>,
}

type Roots = fn(&mut Ctx) -> Result<Vec<Id>, Error>;

/// Other roots of a row's outputs (none where the model has them not), and how the docs name
/// the two ways.
pub struct Alternative {
    /// Empty where the model has no such roots.
    pub roots: Roots,
    /// The row's own roots, then these, as in "By {own}: n operations, where {other} takes m".
    pub own: &'static str,
    pub other: &'static str,
    /// One more way, compared with these (its `own` is not read).
    pub more: Option<&'static Alternative>,
}

/// A generated function, by the name every output gives it: what the plan, the printers and
/// the interpreted path look functions up by (a misspelt name does not compile).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum RowId {
    MassMatrix,
    Coriolis,
    Gravity,
    GeneralizedForces,
    MassAndRhs,
    Holonomic,
    HolonomicJacobian,
    ConstraintMatrix,
    ConstraintBias,
    ConstrainedTerms,
    Consistent,
    ForwardDynamics,
    InverseDynamics,
    ConstraintForces,
    Energy,
    ContactVelocity,
    RhsJacobian,
    MassMatrixDerivative,
    HolonomicGradient,
    ConstraintMatrixDerivative,
    ConstraintBiasJacobian,
    Reactions,
    Momentum,
    FramePlacement,
    FrameJacobian,
    FrameKinematics,
    FrameAccelerationBias,
    CenterOfMass,
    ComJacobian,
    ComKinematics,
    CentroidalMomentumMatrix,
    InverseDynamicsDerivatives,
    ForwardDynamicsDerivatives,
}

impl RowId {
    /// Every function, in table order.
    pub const ALL: &'static [RowId] = &[
        RowId::MassMatrix,
        RowId::Coriolis,
        RowId::Gravity,
        RowId::GeneralizedForces,
        RowId::MassAndRhs,
        RowId::Holonomic,
        RowId::HolonomicJacobian,
        RowId::ConstraintMatrix,
        RowId::ConstraintBias,
        RowId::ConstrainedTerms,
        RowId::Consistent,
        RowId::ForwardDynamics,
        RowId::InverseDynamics,
        RowId::ConstraintForces,
        RowId::Energy,
        RowId::ContactVelocity,
        RowId::RhsJacobian,
        RowId::MassMatrixDerivative,
        RowId::HolonomicGradient,
        RowId::ConstraintMatrixDerivative,
        RowId::ConstraintBiasJacobian,
        RowId::Reactions,
        RowId::Momentum,
        RowId::FramePlacement,
        RowId::FrameJacobian,
        RowId::FrameKinematics,
        RowId::FrameAccelerationBias,
        RowId::CenterOfMass,
        RowId::ComJacobian,
        RowId::ComKinematics,
        RowId::CentroidalMomentumMatrix,
        RowId::InverseDynamicsDerivatives,
        RowId::ForwardDynamicsDerivatives,
    ];

    /// The function's name in every language (`mass_matrix`, `<m>_mass_matrix`, ...).
    pub const fn name(self) -> &'static str {
        match self {
            RowId::MassMatrix => "mass_matrix",
            RowId::Coriolis => "coriolis",
            RowId::Gravity => "gravity",
            RowId::GeneralizedForces => "generalized_forces",
            RowId::MassAndRhs => "mass_and_rhs",
            RowId::Holonomic => "holonomic",
            RowId::HolonomicJacobian => "holonomic_jacobian",
            RowId::ConstraintMatrix => "constraint_matrix",
            RowId::ConstraintBias => "constraint_bias",
            RowId::ConstrainedTerms => "constrained_terms",
            RowId::Consistent => "consistent",
            RowId::ForwardDynamics => "forward_dynamics",
            RowId::InverseDynamics => "inverse_dynamics",
            RowId::ConstraintForces => "constraint_forces",
            RowId::Energy => "energy",
            RowId::ContactVelocity => "contact_velocity",
            RowId::RhsJacobian => "rhs_jacobian",
            RowId::MassMatrixDerivative => "mass_matrix_derivative",
            RowId::HolonomicGradient => "holonomic_gradient",
            RowId::ConstraintMatrixDerivative => "constraint_matrix_derivative",
            RowId::ConstraintBiasJacobian => "constraint_bias_jacobian",
            RowId::Reactions => "reactions",
            RowId::Momentum => "momentum",
            RowId::FramePlacement => "frame_placement",
            RowId::FrameJacobian => "frame_jacobian",
            RowId::FrameKinematics => "frame_kinematics",
            RowId::FrameAccelerationBias => "frame_acceleration_bias",
            RowId::CenterOfMass => "center_of_mass",
            RowId::ComJacobian => "com_jacobian",
            RowId::ComKinematics => "com_kinematics",
            RowId::CentroidalMomentumMatrix => "centroidal_momentum_matrix",
            RowId::InverseDynamicsDerivatives => "inverse_dynamics_derivatives",
            RowId::ForwardDynamicsDerivatives => "forward_dynamics_derivatives",
        }
    }

    /// The function of that name (`--only`'s arguments).
    pub fn from_name(name: &str) -> Option<RowId> {
        RowId::ALL.iter().copied().find(|r| r.name() == name)
    }
}

/// One generated function.
pub struct Row {
    pub id: RowId,
    pub args: &'static [Arg],
    pub outs: &'static [Out],
    /// Returns an error (Rust `Result`, C `int`, MATLAB `error`) rather than a value only.
    pub fallible: bool,
    pub when: When,
    /// Part of the C and MATLAB API (else Rust only: building blocks and analysis).
    pub foreign: bool,
    /// In the Rust f32 twin too.
    pub f32: bool,
    /// A method of the runtime's `Dynamics` trait (required where every model has the row,
    /// with a default where only models with wheels do; see `dynamics_trait`).
    pub in_trait: bool,
    /// Small and called in inner loops: Rust `#[inline(always)]`.
    pub always_inline: bool,
    /// MATLAB: the output variable's name.
    pub matlab_out: &'static str,
    /// What it computes, in a sentence or two (Markdown code in backticks, stripped for C and
    /// MATLAB).
    pub doc: &'static str,
    pub kind: Kind,
    /// The outputs' roots, in order ([`Kind::Straight`] only).
    pub roots: Option<Roots>,
    /// Another way to the same outputs: the plan keeps whichever takes fewer operations, and
    /// the docs say which.
    pub alternative: Option<Alternative>,
}

impl Row {
    /// The function's name (see [`RowId::name`]).
    pub const fn name(&self) -> &'static str {
        self.id.name()
    }

    pub fn has(&self, a: Arg) -> bool {
        self.args.contains(&a)
    }

    /// Whether a model with or without constraints, with or without the task-space
    /// kinematics, has this function.
    pub fn applies(&self, constrained: bool, task_space: bool) -> bool {
        match self.when {
            When::Always => true,
            When::Unconstrained => !constrained,
            When::Constrained => constrained,
            When::TaskSpace => task_space,
        }
    }

    /// The doc in plain ASCII, without Markdown code marks (for C and MATLAB comments).
    pub fn plain_doc(&self) -> String {
        let mut s = self.doc.replace('`', "");
        for (from, to) in [
            ("λ", "lambda"),
            ("−", "-"),
            ("ᵀ", "^T"),
            ("∂", "d"),
            ("·", "*"),
            ("Σ", "sum "),
            ("τ", "tau"),
            ("u̇", "u_dot"),
            ("⁻¹", "^-1"),
            ("J̇", "Jdot"),
            ("×", "x"),
        ] {
            s = s.replace(from, to);
        }
        s
    }
}

fn mass(c: &mut Ctx) -> Result<Vec<Id>, Error> {
    Ok(c.upper.iter().map(|&(i, j)| c.ir.rows.mass[i][j]).collect())
}

fn constraints(c: &Ctx) -> Result<&unicycle_derive::constrained::ConstraintRows, Error> {
    c.ir.constraints
        .as_ref()
        .ok_or_else(|| Error::Derivation("a constraint function of a model without wheels".into()))
}

/// `D_kl = Σ_j ∂X_kj/∂q_l · v_j` of a matrix `X` of the IR, with `v` the `u̇` argument.
fn contracted_derivative(c: &mut Ctx, x: &[Vec<Id>]) -> Result<Vec<Id>, Error> {
    let mut out = Vec::new();
    for row in x {
        for l in 0..c.n {
            let mut terms = Vec::new();
            for (j, &xkj) in row.iter().enumerate() {
                let d = c.ir.partial_q(xkj, l)?;
                terms.push((1, d, Some(Var::Accel(j))));
            }
            out.push(c.ir.combine(&terms)?);
        }
    }
    Ok(out)
}

/// `(∂r_i/∂q_k, ∂r_i/∂u_k, ∂r_i/∂τ_k)` of some rows `r` (row-major blocks).
fn rhs_jacobian(c: &mut Ctx, rhs: &[Id]) -> Result<Vec<Id>, Error> {
    let (n, n_in) = (c.n, c.n_in);
    let mut out = Vec::new();
    // ∂/∂q in the tangent space for a free joint (`Lowered::partial_q`).
    for &r in rhs {
        for l in 0..n {
            out.push(c.ir.partial_q(r, l)?);
        }
    }
    for vars in [
        (0..n).map(Var::Rate).collect::<Vec<_>>(),
        (0..n_in).map(Var::Input).collect(),
    ] {
        for &r in rhs {
            for &v in &vars {
                out.push(c.ir.partial(r, v)?);
            }
        }
    }
    Ok(out)
}

/// `M u̇ + C + G` of the rows.
pub(crate) fn rows_inverse_dynamics(c: &mut Ctx) -> Result<Vec<Id>, Error> {
    let rows = c.ir.rows.clone();
    (0..c.n)
        .map(|i| {
            let mut terms: Vec<_> = (0..c.n)
                .map(|j| (1, rows.mass[i][j], Some(Var::Accel(j))))
                .collect();
            terms.push((1, rows.coriolis[i], None));
            terms.push((1, rows.gravity[i], None));
            c.ir.combine(&terms)
        })
        .collect()
}

/// `Q − C − G` with `C + G` from the recursive Newton–Euler algorithm at u̇ = 0, where the
/// model has it.
pub(crate) fn recursive_rhs(c: &mut Ctx) -> Result<Option<Vec<Id>>, Error> {
    let Some(tau) = c.ir.inverse_dynamics.clone() else {
        return Ok(None);
    };
    let zero = c.ir.graph.zero();
    let still: HashMap<Var, Id> = (0..c.n).map(|k| (Var::Accel(k), zero)).collect();
    let bias = c.ir.graph.substitute(&tau, &still);
    let forces = c.ir.rows.forces.clone();
    forces
        .iter()
        .zip(&bias)
        .map(|(&q, &b)| c.ir.combine(&[(1, q, None), (-1, b, None)]))
        .collect::<Result<_, _>>()
        .map(Some)
}

const Q: &[Arg] = &[Arg::Q];
const QU: &[Arg] = &[Arg::Q, Arg::U];
const QT: &[Arg] = &[Arg::Q, Arg::Tau];
const QUT: &[Arg] = &[Arg::Q, Arg::U, Arg::Tau];
const QA: &[Arg] = &[Arg::Q, Arg::Udot];
const QUA: &[Arg] = &[Arg::Q, Arg::U, Arg::Udot];
const QUAT: &[Arg] = &[Arg::Q, Arg::U, Arg::Udot, Arg::Tau];
const QUATL: &[Arg] = &[Arg::Q, Arg::U, Arg::Udot, Arg::Tau, Arg::Lambda];
const QF: &[Arg] = &[Arg::Q, Arg::Frame];
const QUF: &[Arg] = &[Arg::Q, Arg::U, Arg::Frame];

fn task_space(c: &Ctx) -> Result<&unicycle_derive::structured::TaskSpace, Error> {
    c.ir.task_space.as_ref().ok_or_else(|| {
        Error::Derivation("a task-space function of a model with contact coordinates".into())
    })
}

/// The roots of a [`Kind::PerFrame`] row for output frame `k`.
pub fn frame_roots(id: RowId, c: &Ctx, k: usize) -> Result<Vec<Id>, Error> {
    let f = task_space(c)?
        .frames
        .get(k)
        .ok_or_else(|| Error::Derivation(format!("no output frame {k}")))?;
    Ok(match id {
        RowId::FramePlacement => f.rotation.iter().chain(&f.origin).copied().collect(),
        RowId::FrameJacobian => f.jacobian.clone(),
        RowId::FrameKinematics => f
            .rotation
            .iter()
            .chain(&f.origin)
            .chain(&f.jacobian)
            .copied()
            .collect(),
        RowId::FrameAccelerationBias => f.bias.to_vec(),
        _ => return Err(Error::Derivation(format!("{} is not per frame", id.name()))),
    })
}

fn reactions(c: &mut Ctx) -> Result<Vec<Id>, Error> {
    let mut r: Vec<Id> = c.ir.reactions.iter().flatten().copied().collect();
    r.extend(c.ir.moments.iter().map(|(_, id)| *id));
    Ok(r)
}

const FORWARD_MODE: &str = "differentiating `M u_dot + C + G` node by node (through the \
                            recursive Newton-Euler algorithm where the model has it)";
const ANALYTICAL: &str = "the recursive Newton-Euler algorithm's analytical derivatives";

/// Every generated function, in the order the plan builds them (which numbers the hoisted
/// constants) and the printers print them.
pub const ROWS: &[Row] = &[
    Row {
        id: RowId::MassMatrix,
        args: Q,
        outs: &[Out::Symmetric],
        fallible: false,
        when: When::Always,
        foreign: true,
        f32: true,
        in_trait: true,
        always_inline: true,
        matlab_out: "M",
        doc: "The mass matrix `M(q)`, symmetric positive definite.",
        kind: Kind::Straight,
        // The speed Jacobian of the link-frame momentum recursion (`M = ∂(M u)/∂u`), where
        // the model is a tree of joints.
        alternative: Some(Alternative {
            roots: |c| {
                let Some(p) = c.ir.momentum.clone() else {
                    return Ok(Vec::new());
                };
                let upper = c.upper.clone();
                upper
                    .iter()
                    .map(|&(i, j)| c.ir.partial(p[i], Var::Rate(j)))
                    .collect()
            },
            own: "the rows' mass matrix",
            other: "the speed Jacobian of the link-frame momentum",
            // The composite rigid body algorithm in world axes, from the composite inertias
            // of the recursion's analytical derivatives (a dot product per pair).
            more: Some(&Alternative {
                roots: |c| {
                    let Some(m) = &c.ir.composite_mass else {
                        return Ok(Vec::new());
                    };
                    Ok(c.upper.iter().map(|&(i, j)| m[i * c.n + j]).collect())
                },
                own: "",
                other: "the composite rigid body algorithm in world axes",
                more: None,
            }),
        }),
        roots: Some(mass),
    },
    Row {
        id: RowId::Coriolis,
        args: QU,
        outs: &[Out::Vector(Len::Dof)],
        fallible: false,
        when: When::Always,
        foreign: true,
        f32: true,
        in_trait: true,
        always_inline: true,
        matlab_out: "C",
        doc: "Coriolis, centrifugal and gyroscopic terms `C(q, u)`.",
        kind: Kind::Straight,
        alternative: None,
        roots: Some(|c| Ok(c.ir.rows.coriolis.clone())),
    },
    Row {
        id: RowId::Gravity,
        args: Q,
        outs: &[Out::Vector(Len::Dof)],
        fallible: false,
        when: When::Always,
        foreign: true,
        f32: true,
        in_trait: true,
        always_inline: true,
        matlab_out: "G",
        doc: "Gravity terms `G(q)`.",
        kind: Kind::Straight,
        alternative: None,
        roots: Some(|c| Ok(c.ir.rows.gravity.clone())),
    },
    Row {
        id: RowId::GeneralizedForces,
        args: QT,
        outs: &[Out::Vector(Len::Dof)],
        fallible: false,
        when: When::Always,
        foreign: true,
        f32: true,
        in_trait: true,
        always_inline: true,
        matlab_out: "Q",
        doc: "Generalized forces `Q(q, tau)` of the inputs.",
        kind: Kind::Straight,
        alternative: None,
        roots: Some(|c| Ok(c.ir.rows.forces.clone())),
    },
    Row {
        id: RowId::MassAndRhs,
        args: QUT,
        outs: &[Out::Symmetric, Out::Vector(Len::Dof)],
        fallible: false,
        when: When::Always,
        foreign: false,
        f32: true,
        in_trait: false,
        always_inline: false,
        matlab_out: "",
        doc: "`M` and `Q - C - G` in one pass, sharing subexpressions.",
        kind: Kind::Straight,
        alternative: None,
        roots: Some(|c| {
            let mut r = mass(c)?;
            r.extend(&c.rhs);
            Ok(r)
        }),
    },
    Row {
        id: RowId::Holonomic,
        args: Q,
        outs: &[Out::Vector(Len::Holonomic)],
        fallible: true,
        when: When::Constrained,
        foreign: true,
        f32: true,
        in_trait: true,
        always_inline: false,
        matlab_out: "h",
        doc: "The wheels' heights `h(q)` at their contact points: zero on the constraint \
              manifold.",
        kind: Kind::Straight,
        alternative: None,
        roots: Some(|c| Ok(constraints(c)?.height.clone())),
    },
    Row {
        id: RowId::HolonomicJacobian,
        args: Q,
        outs: &[Out::Flat(Len::Holonomic, Len::Holonomic)],
        fallible: true,
        when: When::Constrained,
        foreign: true,
        f32: true,
        in_trait: true,
        always_inline: false,
        matlab_out: "J",
        doc: "`∂h/∂q` over the dependent coordinates, row-major.",
        kind: Kind::Straight,
        alternative: None,
        roots: Some(|c| {
            Ok(constraints(c)?
                .height_jac
                .iter()
                .flatten()
                .copied()
                .collect())
        }),
    },
    Row {
        id: RowId::ConstraintMatrix,
        args: Q,
        outs: &[Out::Grid(Len::Constraints, Len::Dof)],
        fallible: true,
        when: When::Constrained,
        foreign: true,
        f32: true,
        in_trait: true,
        always_inline: false,
        matlab_out: "A",
        doc: "`A(q)` of the velocity constraints `A u = 0`: per wheel the velocity of its \
              material contact point, components in the wheel's frame.",
        kind: Kind::Straight,
        alternative: None,
        roots: Some(|c| Ok(constraints(c)?.a.iter().flatten().copied().collect())),
    },
    Row {
        id: RowId::ConstraintBias,
        args: QU,
        outs: &[Out::Vector(Len::Constraints)],
        fallible: true,
        when: When::Constrained,
        foreign: true,
        f32: true,
        in_trait: false,
        always_inline: false,
        matlab_out: "b",
        doc: "`b(q, u)` of the differentiated constraints `A u_dot + b = 0`.",
        kind: Kind::Straight,
        alternative: None,
        roots: Some(|c| Ok(constraints(c)?.b.clone())),
    },
    Row {
        id: RowId::ConstrainedTerms,
        args: QUT,
        outs: &[
            Out::Symmetric,
            Out::Vector(Len::Dof),
            Out::Grid(Len::Constraints, Len::Dof),
            Out::Vector(Len::Constraints),
        ],
        fallible: true,
        when: When::Constrained,
        foreign: false,
        f32: true,
        in_trait: false,
        always_inline: false,
        matlab_out: "",
        doc: "`M`, `Q − C − G`, `A` and `b` in one pass, sharing subexpressions.",
        kind: Kind::Straight,
        alternative: None,
        roots: Some(|c| {
            let mut r = mass(c)?;
            r.extend(&c.rhs);
            let k = constraints(c)?;
            r.extend(k.a.iter().flatten());
            r.extend(&k.b);
            Ok(r)
        }),
    },
    Row {
        id: RowId::Consistent,
        args: &[],
        outs: &[],
        fallible: true,
        when: When::Constrained,
        foreign: true,
        f32: true,
        in_trait: false,
        always_inline: false,
        matlab_out: "[q, u]",
        doc: "Completes a state on the constraint manifold: the dependent coordinates by \
              Newton on `h(q) = 0` from the values in `q`, then the dependent speeds from \
              `A(q) u = 0` (the other entries as given).",
        kind: Kind::Consistent,
        alternative: None,
        roots: None,
    },
    Row {
        id: RowId::ForwardDynamics,
        args: QUT,
        outs: &[Out::Vector(Len::Dof)],
        fallible: true,
        when: When::Always,
        foreign: true,
        f32: true,
        in_trait: true,
        always_inline: false,
        matlab_out: "udot",
        doc: "The accelerations `u_dot`.",
        kind: Kind::ForwardDynamics,
        alternative: None,
        roots: None,
    },
    Row {
        id: RowId::InverseDynamics,
        args: QUA,
        outs: &[Out::Vector(Len::Dof)],
        fallible: false,
        when: When::Unconstrained,
        foreign: true,
        f32: true,
        in_trait: false,
        always_inline: false,
        matlab_out: "f",
        doc: "Inverse dynamics: the generalized forces `M(q) u_dot + C(q, u) + G(q)` that \
              produce the accelerations `u_dot` (equal to `generalized_forces` of the inputs \
              that `forward_dynamics` turns into them).",
        kind: Kind::Straight,
        // The recursive Newton–Euler algorithm over the joints' subtrees, where the model is
        // such a tree (proved equal to the rows' by the derivation).
        alternative: Some(Alternative {
            roots: |c| Ok(c.ir.inverse_dynamics.clone().unwrap_or_default()),
            own: "`M u_dot + C + G` from the mass matrix",
            other: "the recursive Newton-Euler algorithm over the joints' subtrees",
            more: None,
        }),
        roots: Some(rows_inverse_dynamics),
    },
    Row {
        id: RowId::ConstraintForces,
        args: QUT,
        outs: &[Out::Vector(Len::Constraints)],
        fallible: true,
        when: When::Constrained,
        foreign: true,
        f32: true,
        in_trait: false,
        always_inline: false,
        matlab_out: "lambda",
        doc: "The constraint forces `λ` of `M u_dot = Q − C − G + Aᵀ λ` at the accelerations \
              of `forward_dynamics`: per wheel the ground's force on it at the contact point, \
              components as the rows of `A` are (the wheel's frame; ground axes for a wheel kept \
              on the ground by its frames, whose normal force is no constraint force here).",
        kind: Kind::ConstraintForces,
        alternative: None,
        roots: None,
    },
    Row {
        id: RowId::Energy,
        args: QU,
        outs: &[Out::Scalar],
        fallible: false,
        when: When::Always,
        foreign: true,
        f32: true,
        in_trait: true,
        always_inline: false,
        matlab_out: "E",
        doc: "Total energy `T + V`.",
        kind: Kind::Straight,
        alternative: None,
        roots: Some(|c| Ok(vec![c.ir.energy])),
    },
    Row {
        id: RowId::ContactVelocity,
        args: QU,
        outs: &[Out::Vector(Len::Contact)],
        fallible: false,
        when: When::Always,
        foreign: true,
        f32: true,
        in_trait: true,
        always_inline: false,
        matlab_out: "v",
        doc: "Velocity of the ground contact point, from the rolling constraints.",
        kind: Kind::Straight,
        alternative: None,
        roots: Some(|c| Ok(c.ir.contact_rates.clone())),
    },
    Row {
        id: RowId::RhsJacobian,
        args: QUT,
        outs: &[
            Out::Grid(Len::Dof, Len::Dof),
            Out::Grid(Len::Dof, Len::Dof),
            Out::Grid(Len::Dof, Len::Inputs),
        ],
        fallible: false,
        when: When::Constrained,
        foreign: false,
        f32: false,
        in_trait: true,
        always_inline: false,
        matlab_out: "",
        doc: "Exact Jacobians of `r = Q − C − G`: `(∂r_i/∂q_k, ∂r_i/∂u_k, ∂r_i/∂τ_k)`.",
        kind: Kind::Straight,
        // Differentiated through the recursion (`Q − (C + G)` of the recursive Newton–Euler
        // algorithm at u̇ = 0), where the model has it: O(n) nodes per row, not O(n²).
        alternative: Some(Alternative {
            roots: |c| match recursive_rhs(c)? {
                Some(rhs) => rhs_jacobian(c, &rhs),
                None => Ok(Vec::new()),
            },
            own: "differentiating the rows' `Q − C − G`",
            other: "differentiating the recursive Newton-Euler algorithm's `C + G`",
            more: None,
        }),
        roots: Some(|c| {
            let rhs = c.rhs.clone();
            rhs_jacobian(c, &rhs)
        }),
    },
    Row {
        id: RowId::MassMatrixDerivative,
        args: QA,
        outs: &[Out::Grid(Len::Dof, Len::Dof)],
        fallible: false,
        when: When::Constrained,
        foreign: false,
        f32: false,
        in_trait: true,
        always_inline: false,
        matlab_out: "",
        doc: "`D_ik = Σ_j ∂M_ij/∂q_k · u̇_j`: with `rhs_jacobian`, the linearization \
              `∂u̇/∂q = M⁻¹ (∂r/∂q − D)`.",
        kind: Kind::Straight,
        // `∂(M u̇)/∂q_k` with `M u̇` from the recursion (at u = 0, less its u̇ = 0 part).
        alternative: Some(Alternative {
            roots: |c| {
                let Some(tau) = c.ir.inverse_dynamics.clone() else {
                    return Ok(Vec::new());
                };
                let zero = c.ir.graph.zero();
                let at_rest: HashMap<Var, Id> = (0..c.n).map(|k| (Var::Rate(k), zero)).collect();
                let still: HashMap<Var, Id> = (0..c.n).map(|k| (Var::Accel(k), zero)).collect();
                let g = &mut c.ir.graph;
                let with_accel = g.substitute(&tau, &at_rest);
                let without = g.substitute(&with_accel, &still);
                let mut out = Vec::new();
                for (&a, &b) in with_accel.iter().zip(&without) {
                    let ma = c.ir.graph.sub(a, b);
                    for l in 0..c.n {
                        out.push(c.ir.partial_q(ma, l)?);
                    }
                }
                Ok(out)
            },
            own: "differentiating the rows' `M`",
            other: "differentiating the recursive Newton-Euler algorithm's `M u_dot`",
            more: None,
        }),
        roots: Some(|c| {
            let mass = c.ir.rows.mass.clone();
            contracted_derivative(c, &mass)
        }),
    },
    Row {
        id: RowId::HolonomicGradient,
        args: Q,
        outs: &[Out::Flat(Len::Holonomic, Len::Dof)],
        fallible: true,
        when: When::Constrained,
        foreign: false,
        f32: false,
        in_trait: true,
        always_inline: false,
        matlab_out: "",
        doc: "`∂h/∂q` over every coordinate, row-major: with `constraint_matrix_derivative` \
              and `constraint_bias_jacobian`, the linearization on the constraint manifold.",
        kind: Kind::Straight,
        alternative: None,
        roots: Some(|c| {
            let n = c.n;
            let h = constraints(c)?.height.clone();
            let mut out = Vec::new();
            for r in h {
                for l in 0..n {
                    out.push(c.ir.partial_q(r, l)?);
                }
            }
            Ok(out)
        }),
    },
    Row {
        id: RowId::ConstraintMatrixDerivative,
        args: QA,
        outs: &[Out::Grid(Len::Constraints, Len::Dof)],
        fallible: true,
        when: When::Constrained,
        foreign: false,
        f32: false,
        in_trait: true,
        always_inline: false,
        matlab_out: "",
        doc: "`D_kl = Σ_j ∂A_kj/∂q_l · v_j` with `v` in the place of `u̇` (`v = u̇`, `v = u`, \
              or a unit vector for one column of `A`).",
        kind: Kind::Straight,
        alternative: None,
        roots: Some(|c| {
            let a = constraints(c)?.a.clone();
            contracted_derivative(c, &a)
        }),
    },
    Row {
        id: RowId::ConstraintBiasJacobian,
        args: QU,
        outs: &[
            Out::Grid(Len::Constraints, Len::Dof),
            Out::Grid(Len::Constraints, Len::Dof),
        ],
        fallible: true,
        when: When::Constrained,
        foreign: false,
        f32: false,
        in_trait: true,
        always_inline: false,
        matlab_out: "",
        doc: "Exact Jacobians of the constraint bias: `(∂b_k/∂q_l, ∂b_k/∂u_l)`.",
        kind: Kind::Straight,
        alternative: None,
        roots: Some(|c| {
            let n = c.n;
            let b = constraints(c)?.b.clone();
            let mut out = Vec::new();
            for var in [Var::Coord as fn(usize) -> Var, Var::Rate] {
                for &bk in &b {
                    for l in 0..n {
                        out.push(c.ir.partial(bk, var(l))?);
                    }
                }
            }
            Ok(out)
        }),
    },
    Row {
        id: RowId::Reactions,
        args: QUAT,
        outs: &[Out::Vector(Len::Reactions)],
        fallible: false,
        // With wheels a joint's subtree also feels the contacts' forces: the row below.
        when: When::Unconstrained,
        foreign: true,
        f32: true,
        in_trait: false,
        always_inline: false,
        matlab_out: "r",
        doc: "Reaction forces and moments from Newton's and Euler's equations of the joints' \
              subtrees.",
        kind: Kind::Straight,
        alternative: None,
        roots: Some(reactions),
    },
    Row {
        id: RowId::Reactions,
        args: QUATL,
        outs: &[Out::Vector(Len::Reactions)],
        // The contact point's arm holds the contact geometry's square root.
        fallible: true,
        when: When::Constrained,
        foreign: true,
        f32: true,
        in_trait: false,
        always_inline: false,
        matlab_out: "r",
        doc: "Reaction forces and moments from Newton's and Euler's equations of the joints' \
              subtrees, the wheels' contact forces `λ` (`constraint_forces`, or the \
              multipliers of other accelerations) among the forces on them.",
        kind: Kind::Straight,
        alternative: None,
        roots: Some(reactions),
    },
    Row {
        id: RowId::Momentum,
        args: QU,
        outs: &[Out::Vector(Len::Dof)],
        fallible: false,
        when: When::Always,
        foreign: true,
        f32: true,
        in_trait: true,
        always_inline: false,
        matlab_out: "p",
        doc: "The generalized momentum `p = M(q) u = ∂T/∂u` (what momentum observers of \
              external forces integrate).",
        kind: Kind::Straight,
        // The link-frame recursion over the joints' subtrees, where the model is such a tree
        // (proved equal to `M u` by the derivation).
        alternative: Some(Alternative {
            roots: |c| Ok(c.ir.momentum.clone().unwrap_or_default()),
            own: "`M u` from the mass matrix",
            other: "the link-frame recursion over the joints' subtrees",
            more: None,
        }),
        roots: Some(|c| {
            let (n, rows) = (c.n, c.ir.rows.clone());
            (0..n)
                .map(|i| {
                    let terms: Vec<_> = (0..n)
                        .map(|j| (1, rows.mass[i][j], Some(Var::Rate(j))))
                        .collect();
                    c.ir.combine(&terms)
                })
                .collect()
        }),
    },
    Row {
        id: RowId::FramePlacement,
        args: QF,
        outs: &[Out::Grid(Len::Three, Len::Three), Out::Vector(Len::Three)],
        fallible: true,
        when: When::TaskSpace,
        foreign: true,
        f32: true,
        in_trait: true,
        always_inline: false,
        matlab_out: "[R, origin]",
        doc: "An output frame's placement: its rotation `R` (frame to world axes) and its \
              origin, world axes. An error for a frame index out of range.",
        kind: Kind::PerFrame,
        alternative: None,
        roots: None,
    },
    Row {
        id: RowId::FrameJacobian,
        args: QF,
        outs: &[Out::Grid(Len::Six, Len::Dof)],
        fallible: true,
        when: When::TaskSpace,
        foreign: true,
        f32: true,
        in_trait: true,
        always_inline: false,
        matlab_out: "J",
        doc: "An output frame's Jacobian `J(q)`, 6 × DOF: rows the velocity of its origin, \
              then its angular velocity, world axes (Pinocchio's `LOCAL_WORLD_ALIGNED`). An \
              error for a frame index out of range.",
        kind: Kind::PerFrame,
        alternative: None,
        roots: None,
    },
    Row {
        id: RowId::FrameKinematics,
        args: QF,
        outs: &[
            Out::Grid(Len::Three, Len::Three),
            Out::Vector(Len::Three),
            Out::Grid(Len::Six, Len::Dof),
        ],
        fallible: true,
        when: When::TaskSpace,
        foreign: true,
        f32: true,
        in_trait: true,
        always_inline: false,
        matlab_out: "[R, origin, J]",
        doc: "An output frame's placement and Jacobian in one pass, sharing the chain's \
              placements (Pinocchio's `computeFrameJacobian` with its `oMf`): `R` and the \
              origin as `frame_placement` gives them, `J` as `frame_jacobian`. An error for a \
              frame index out of range.",
        kind: Kind::PerFrame,
        alternative: None,
        roots: None,
    },
    Row {
        id: RowId::FrameAccelerationBias,
        args: QUF,
        outs: &[Out::Vector(Len::Six)],
        fallible: true,
        when: When::TaskSpace,
        foreign: true,
        f32: true,
        in_trait: true,
        always_inline: false,
        matlab_out: "a",
        doc: "An output frame's acceleration at zero `u̇`, `J̇ u`: the classical acceleration \
              of its origin, then its angular acceleration, world axes. An error for a frame \
              index out of range.",
        kind: Kind::PerFrame,
        alternative: None,
        roots: None,
    },
    Row {
        id: RowId::CenterOfMass,
        args: Q,
        outs: &[Out::Vector(Len::Three)],
        fallible: false,
        when: When::TaskSpace,
        foreign: true,
        f32: true,
        in_trait: true,
        always_inline: false,
        matlab_out: "c",
        doc: "The centre of mass of all bodies, world axes.",
        kind: Kind::Straight,
        alternative: None,
        roots: Some(|c| Ok(task_space(c)?.com.to_vec())),
    },
    Row {
        id: RowId::ComJacobian,
        args: Q,
        outs: &[Out::Grid(Len::Three, Len::Dof)],
        fallible: false,
        when: When::TaskSpace,
        foreign: true,
        f32: true,
        in_trait: true,
        always_inline: false,
        matlab_out: "J",
        doc: "The Jacobian of the centre of mass, 3 × DOF, world axes.",
        kind: Kind::Straight,
        alternative: None,
        roots: Some(|c| Ok(task_space(c)?.com_jacobian.clone())),
    },
    Row {
        id: RowId::ComKinematics,
        args: Q,
        outs: &[Out::Vector(Len::Three), Out::Grid(Len::Three, Len::Dof)],
        fallible: false,
        when: When::TaskSpace,
        foreign: true,
        f32: true,
        in_trait: true,
        always_inline: false,
        matlab_out: "[c, J]",
        doc: "The centre of mass and its Jacobian in one pass, sharing the bodies' placements \
              (Pinocchio's `jacobianCenterOfMass` with its `com`): `c` as `center_of_mass` \
              gives it, `J` as `com_jacobian`.",
        kind: Kind::Straight,
        alternative: None,
        roots: Some(|c| {
            let t = task_space(c)?;
            Ok(t.com.iter().chain(&t.com_jacobian).copied().collect())
        }),
    },
    Row {
        id: RowId::CentroidalMomentumMatrix,
        args: Q,
        outs: &[Out::Grid(Len::Six, Len::Dof)],
        fallible: false,
        when: When::TaskSpace,
        foreign: true,
        f32: true,
        in_trait: true,
        always_inline: false,
        matlab_out: "A",
        doc: "The centroidal momentum matrix `A(q)`, 6 × DOF: `A u` is the linear momentum, then \
              the angular momentum about the centre of mass, world axes (Pinocchio's `Ag`).",
        kind: Kind::Straight,
        alternative: None,
        roots: Some(|c| Ok(task_space(c)?.centroidal.clone())),
    },
    Row {
        id: RowId::InverseDynamicsDerivatives,
        args: QUA,
        outs: &[Out::Grid(Len::Dof, Len::Dof), Out::Grid(Len::Dof, Len::Dof)],
        fallible: false,
        when: When::Unconstrained,
        foreign: true,
        f32: true,
        in_trait: true,
        always_inline: false,
        matlab_out: "[dtau_dq, dtau_du]",
        doc: "The derivatives of `inverse_dynamics` at `(q, u, u_dot)`: `∂τ/∂q` (with a free \
              joint along its speeds: the tangent space, as Pinocchio's) and `∂τ/∂u`, each \
              DOF × DOF, row-major (`∂τ/∂u_dot` is `M`).",
        kind: Kind::Straight,
        // Forward mode through the recursion (O(n) nodes per direction), or the recursion's
        // analytical derivatives (a few dot products per pair of coordinates).
        alternative: Some(Alternative {
            roots: |c| crate::derivatives::inverse_dynamics_row(c, How::Analytical),
            own: FORWARD_MODE,
            other: ANALYTICAL,
            more: None,
        }),
        roots: Some(|c| crate::derivatives::inverse_dynamics(c, How::ForwardMode)),
    },
    Row {
        id: RowId::ForwardDynamicsDerivatives,
        args: QUT,
        outs: &[
            Out::Grid(Len::Dof, Len::Dof),
            Out::Grid(Len::Dof, Len::Dof),
            Out::Grid(Len::Dof, Len::Inputs),
        ],
        fallible: true,
        when: When::Unconstrained,
        foreign: true,
        f32: true,
        in_trait: true,
        always_inline: false,
        matlab_out: "[da_dq, da_du, da_dtau]",
        doc: "The derivatives of `forward_dynamics` at `(q, u, tau)`: `∂u_dot/∂q` (with a free \
              joint along its speeds: the tangent space, as Pinocchio's), `∂u_dot/∂u`, each DOF \
              × DOF, and `∂u_dot/∂τ`, DOF × INPUTS, row-major: `M⁻¹` times the derivatives of \
              `Q − τ_ID` at the accelerations, as Pinocchio's `computeABADerivatives`.",
        kind: Kind::Pivoted,
        // The inverse dynamics' derivatives either way, the accelerations by the
        // articulated-body algorithm where the model has it.
        alternative: Some(Alternative {
            roots: |c| crate::derivatives::forward_dynamics(c, How::Analytical),
            own: FORWARD_MODE,
            other: ANALYTICAL,
            more: None,
        }),
        roots: Some(|c| crate::derivatives::forward_dynamics(c, How::ForwardMode)),
    },
];
