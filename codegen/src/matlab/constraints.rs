//! The MATLAB/Octave of a model whose wheels or loops constrain it: the guard of the
//! constraint functions' divisions and roots, and the functions of `crate::constrained`
//! (forward dynamics, `constraint_forces`, `[q, u] = consistent(p, q, u)`), each step spelled
//! with MATLAB's own solves.

use std::fmt::Write as _;

use super::{lit, Printer};
use crate::constrained::{self, Step};
use crate::dag::Node;
use crate::plan::tolerance;
use crate::table::{Kind, Row, RowId};

/// `[a, b, c]` of 1-based indices.
fn indices(v: &[usize]) -> String {
    let s: Vec<String> = v.iter().map(|i| (i + 1).to_string()).collect();
    format!("[{}]", s.join(", "))
}

impl Printer<'_> {
    /// The guard of a constraint function's divisions and square roots.
    pub(super) fn degenerate(&self, func: &str) -> impl Fn(&Node, &str, &str) -> (String, String) {
        let id = format!("{}:degenerate", self.name);
        let func = format!("{}_{func}", self.name);
        move |node: &Node, target: &str, arg: &str| {
            match node {
            Node::Sqrt(_) => (
                format!("if ~({arg} >= 0)\n  error('{id}', '{func}: a radicand of the contact geometry is negative');\nend\n"),
                String::new(),
            ),
            _ => (
                String::new(),
                format!("if ~isfinite({target})\n  error('{id}', '{func}: a denominator of the contact geometry vanishes (a wheel lies flat?)');\nend\n"),
            ),
        }
        }
    }

    /// A constrained function of the table (`forward_dynamics`, `constraint_forces`,
    /// `consistent`), from its steps.
    pub(super) fn constrained(&self, row: &Row) -> String {
        let name = self.name;
        let mut s = match row.kind {
            Kind::Consistent => {
                let mut s = self.header(
                    "[q, u]",
                    "consistent",
                    "p, q, u",
                    "Completes a state on the constraint manifold: the dependent\n%   coordinates by Newton on h(q) = 0 from the values in q, then the dependent speeds from\n%   A(q) u = 0 (the other entries as given).",
                );
                let _ = writeln!(
                    s,
                    "%   Errors ({name}:nonFinite, {name}:notConverged) on a non-finite input or when Newton\n%   does not reach max |h| <= {} in 50 iterations (no contact near the q given).",
                    lit(tolerance::CONVERGED)
                );
                s
            }
            Kind::ForwardDynamics => {
                let mut s = self.header(
                    "udot",
                    "forward_dynamics",
                    "p, q, u, tau",
                    "The accelerations udot from M udot + C + G = Q + A' lambda with the\n%   wheels' constraints A udot + b = 0 (dependent speeds eliminated).",
                );
                let _ = writeln!(
                    s,
                    "%   Errors ({name}:nonFinite, {name}:degenerate, {name}:offConstraints,\n%   {name}:notPositiveDefinite) on a non-finite input, a degenerate contact geometry, a state\n%   off h(q) = 0, A(q) u = 0 (max |h| > {}, or a row of A u beyond {} + {} sum |A_rj u_j|;\n%   complete it with {name}_consistent), or a reduced mass matrix that is not positive definite.",
                    lit(tolerance::HOLONOMIC),
                    lit(tolerance::VELOCITY_ABS),
                    lit(tolerance::VELOCITY)
                );
                s
            }
            _ => {
                let mut s = self.header(
                    "lambda",
                    row.name(),
                    "p, q, u, tau",
                    &format!("{} A column.", row.plain_doc()),
                );
                let _ = writeln!(s, "%   Errors as {name}_forward_dynamics.");
                s
            }
        };
        let steps = constrained::steps(row.kind).unwrap_or_default();
        // The index sets the steps use, named before the first step that reads one.
        let need: Vec<Set> = steps.iter().flat_map(|&s| index_sets(s)).collect();
        let first = steps.iter().position(|&s| index_sets(s).next().is_some());
        for (k, &step) in steps.iter().enumerate() {
            if Some(k) == first {
                for set in [Set::Dep, Set::Speeds, Set::Free] {
                    if need.contains(&set) {
                        s.push_str(&self.set(set));
                    }
                }
            }
            s.push_str(&self.step(step, row));
        }
        s.push_str("end\n");
        s
    }

    /// `dep`, `speeds` or `free` as a MATLAB row of indices.
    fn set(&self, set: Set) -> String {
        let model = self.plan.model;
        match set {
            Set::Dep => format!("dep = {};\n", indices(&model.dependent)),
            Set::Speeds => format!("speeds = {};\n", indices(&model.dependent_speeds)),
            Set::Free => format!("free = {};\n", indices(&self.free_speeds())),
        }
    }

    /// The independent speeds (0-based).
    fn free_speeds(&self) -> Vec<usize> {
        let dep = &self.plan.model.dependent_speeds;
        (0..self.plan.n).filter(|j| !dep.contains(j)).collect()
    }

    /// One step in MATLAB, in the function of `row`.
    fn step(&self, step: Step, row: &Row) -> String {
        let plan = self.plan;
        let model = plan.model;
        let name = self.name;
        let func = format!("{name}_{}", row.name());
        let (n, m) = (plan.n, model.dependent_speeds.len());
        let free = self.free_speeds();
        let npd = format!(
            "error('{name}:notPositiveDefinite', '{func}: the reduced mass matrix is not positive definite');"
        );
        match step {
            Step::Finite if row.kind == Kind::Consistent => format!(
                "if ~all(isfinite([q(:); u(:)]))\n  error('{name}:nonFinite', '{func}: q or u is not finite');\nend\n"
            ),
            Step::Finite => format!(
                "if ~all(isfinite([q(:); u(:); tau(:)]))\n  error('{name}:nonFinite', '{func}: q, u or tau is not finite');\nend\n"
            ),
            Step::Terms => {
                let Some(f) = plan.get(RowId::ConstrainedTerms) else {
                    return String::new();
                };
                let mut s = String::new();
                if !f.consts.is_empty() {
                    s.push_str(&self.roots());
                }
                let guard = self.degenerate(row.name());
                let (stmts, outs) = self.body_with(f, Some(&guard));
                s.push_str(&stmts);
                let nu = plan.upper.len();
                let rows: Vec<String> = (0..n)
                    .map(|i| {
                        (0..n)
                            .map(|j| outs[plan.upper_index(i, j)].clone())
                            .collect::<Vec<_>>()
                            .join(", ")
                    })
                    .collect();
                let _ = writeln!(s, "M = [{}];", rows.join("; ...\n    "));
                let _ = writeln!(s, "r = [{}];", outs[nu..nu + n].join("; "));
                let a_rows: Vec<String> = outs[nu + n..nu + n + m * n]
                    .chunks(n.max(1))
                    .map(|c| c.join(", "))
                    .collect();
                let _ = writeln!(s, "A = [{}];", a_rows.join("; ...\n    "));
                let _ = writeln!(s, "b = [{}];", outs[nu + n + m * n..].join("; "));
                s
            }
            Step::OnConstraints => format!(
                "% Off the constraints the accelerations mean nothing: refuse.\nh = {name}_holonomic(p, q);\nAu = A * u;\nif ~(all(abs(h) <= {}) && all(abs(Au) <= {} + {} * (abs(A) * abs(u))))\n  error('{name}:offConstraints', '{func}: q and u are off the constraints (max |h| = %g, max |A u| = %g); complete the state with {name}_consistent', max(abs(h)), max(abs(Au)));\nend\n",
                lit(tolerance::HOLONOMIC),
                lit(tolerance::VELOCITY_ABS),
                lit(tolerance::VELOCITY)
            ),
            Step::Eliminate => format!(
                "dep = {};\nfree = {};\nAd = A(:, dep);\nif ~(rcond(Ad) > {pivot:e})\n  error('{name}:degenerate', '{func}: the constraints do not fix the dependent speeds here');\nend\n% udot_D = B udot_I + c; the columns of T are e_i on the free speeds and B on the dependent.\nX = -(Ad \\ [A(:, free), b]);\nB = X(:, 1:end - 1);\nc = X(:, end);\nT = zeros({n}, {ni});\nT(free, :) = eye({ni});\nT(dep, :) = B;\n[R, flag] = chol(T' * M * T);\nif flag ~= 0\n  {npd}\nend\nx = R \\ (R' \\ (T' * (r - M(:, dep) * c)));\nudot = zeros({n}, 1);\nudot(free) = x;\nudot(dep) = c + B * x;\nif ~all(isfinite(udot))\n  {npd}\nend\n",
                indices(&model.dependent_speeds),
                indices(&free),
                pivot = tolerance::PIVOT,
                ni = free.len()
            ),
            // The forward dynamics is the solve; other functions call it.
            Step::Solve if row.kind == Kind::ForwardDynamics => constrained::SOLVE
                .iter()
                .map(|&s| self.step(s, row))
                .collect(),
            Step::Solve => format!("udot = {name}_forward_dynamics(p, q, u, tau);\n"),
            Step::Multipliers => format!(
                "r = {name}_generalized_forces(p, q, tau) - {name}_coriolis(p, q, u) - {name}_gravity(p, q);\nA = {name}_constraint_matrix(p, q);\nlambda = (A * A') \\ (A * ({name}_mass_matrix(p, q) * udot - r));\n"
            ),
            Step::Newton => format!(
                "residual = Inf;\nfor it = 0:49\n  h = {name}_holonomic(p, q);\n  residual = max(abs(h));\n  if residual < {} || (it > 30 && residual < {})\n    break;\n  end\n  q(dep) = q(dep) - {name}_holonomic_jacobian(p, q) \\ h;\nend\n",
                lit(tolerance::NEWTON_STOP),
                lit(tolerance::NEWTON_LATE)
            ),
            Step::DependentSpeeds => format!(
                "A = {name}_constraint_matrix(p, q);\nu(speeds) = -(A(:, speeds) \\ (A(:, free) * u(free)));\nif ~(residual <= {}) || ~all(isfinite(u))\n  error('{name}:notConverged', '{func}: Newton on h(q) = 0 did not converge (max |h| = %g)', residual);\nend\n",
                lit(tolerance::CONVERGED)
            ),
        }
    }
}

/// The index sets a MATLAB step uses, named once per function.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Set {
    /// The dependent coordinates.
    Dep,
    /// The dependent speeds.
    Speeds,
    /// The independent speeds.
    Free,
}

/// The sets of [`Set`] a step reads (the elimination names its own).
fn index_sets(step: Step) -> impl Iterator<Item = Set> {
    let sets: &[Set] = match step {
        Step::Newton => &[Set::Dep],
        Step::DependentSpeeds => &[Set::Speeds, Set::Free],
        _ => &[],
    };
    sets.iter().copied()
}
