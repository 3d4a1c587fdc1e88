//! The MATLAB/Octave of a model whose wheels close kinematic loops: `h(q)`, `∂h/∂q_D`, `A(q)`,
//! `b(q, u)`, `[q, u] = consistent(p, q, u)` and the forward dynamics that eliminates the
//! dependent speeds (the algorithm of the Rust runtime's `unicycle_dynamics::constrained`,
//! with MATLAB's own solves).

use std::fmt::Write as _;

use super::{lit, Printer};
use crate::dag::Node;
use crate::plan::tolerance;
use crate::table::Row;
use crate::table::RowId;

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

    pub(super) fn consistent(&self) -> String {
        let model = self.plan.model;
        let name = self.name;
        let free: Vec<usize> = (0..self.plan.n)
            .filter(|j| !model.dependent_speeds.contains(j))
            .collect();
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
        let _ = writeln!(
            s,
            "if ~all(isfinite([q(:); u(:)]))\n  error('{name}:nonFinite', '{name}_consistent: q or u is not finite');\nend"
        );
        let _ = writeln!(
            s,
            "dep = {};\nspeeds = {};\nfree = {};",
            indices(&model.dependent),
            indices(&model.dependent_speeds),
            indices(&free)
        );
        let _ = writeln!(
            s,
            "residual = Inf;\nfor it = 0:49\n  h = {name}_holonomic(p, q);\n  residual = max(abs(h));\n  if residual < {} || (it > 30 && residual < {})\n    break;\n  end\n  q(dep) = q(dep) - {name}_holonomic_jacobian(p, q) \\ h;\nend",
            lit(tolerance::NEWTON_STOP),
            lit(tolerance::NEWTON_LATE)
        );
        let _ = writeln!(
            s,
            "A = {name}_constraint_matrix(p, q);\nu(speeds) = -(A(:, speeds) \\ (A(:, free) * u(free)));"
        );
        let _ = writeln!(
            s,
            "if ~(residual <= {}) || ~all(isfinite(u))\n  error('{name}:notConverged', '{name}_consistent: Newton on h(q) = 0 did not converge (max |h| = %g)', residual);\nend\nend",
            lit(tolerance::CONVERGED)
        );
        s
    }

    pub(super) fn constrained_forward_dynamics(&self) -> String {
        let plan = self.plan;
        let Some(f) = plan.get(RowId::ConstrainedTerms) else {
            return String::new();
        };
        let model = plan.model;
        let name = self.name;
        let (n, m) = (plan.n, model.dependent_speeds.len());
        let free: Vec<usize> = (0..n)
            .filter(|j| !model.dependent_speeds.contains(j))
            .collect();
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
        let _ = writeln!(
            s,
            "if ~all(isfinite([q(:); u(:); tau(:)]))\n  error('{name}:nonFinite', '{name}_forward_dynamics: q, u or tau is not finite');\nend"
        );
        if !f.consts.is_empty() {
            s.push_str(&self.roots());
        }
        let guard = self.degenerate("forward_dynamics");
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
        let _ = writeln!(
            s,
            "% Off the constraints the accelerations mean nothing: refuse.\nh = {name}_holonomic(p, q);\nAu = A * u;\nif ~(all(abs(h) <= {}) && all(abs(Au) <= {} + {} * (abs(A) * abs(u))))\n  error('{name}:offConstraints', '{name}_forward_dynamics: q and u are off the constraints (max |h| = %g, max |A u| = %g); complete the state with {name}_consistent', max(abs(h)), max(abs(Au)));\nend",
            lit(tolerance::HOLONOMIC),
            lit(tolerance::VELOCITY_ABS),
            lit(tolerance::VELOCITY)
        );
        let npd = format!(
            "error('{name}:notPositiveDefinite', '{name}_forward_dynamics: the reduced mass matrix is not positive definite');"
        );
        let _ = writeln!(
            s,
            "dep = {};\nfree = {};\nAd = A(:, dep);\nif ~(rcond(Ad) > {pivot:e})\n  error('{name}:degenerate', '{name}_forward_dynamics: the constraints do not fix the dependent speeds here');\nend",
            indices(&model.dependent_speeds),
            indices(&free),
            pivot = tolerance::PIVOT
        );
        let _ = writeln!(
            s,
            "% udot_D = B udot_I + c; the columns of T are e_i on the free speeds and B on the dependent.\nX = -(Ad \\ [A(:, free), b]);\nB = X(:, 1:end - 1);\nc = X(:, end);\nT = zeros({n}, {ni});\nT(free, :) = eye({ni});\nT(dep, :) = B;\n[R, flag] = chol(T' * M * T);\nif flag ~= 0\n  {npd}\nend\nx = R \\ (R' \\ (T' * (r - M(:, dep) * c)));\nudot = zeros({n}, 1);\nudot(free) = x;\nudot(dep) = c + B * x;\nif ~all(isfinite(udot))\n  {npd}\nend\nend",
            ni = free.len()
        );
        s
    }

    /// `constraint_forces`: `(A A') \ (A (M udot - r))` at the forward dynamics' accelerations.
    pub(super) fn constraint_forces(&self, row: &Row) -> String {
        let name = self.name;
        let mut s = self.header(
            "lambda",
            "constraint_forces",
            "p, q, u, tau",
            &format!("{} A column.", row.plain_doc()),
        );
        let _ = writeln!(
            s,
            "%   Errors as {name}_forward_dynamics.\nudot = {name}_forward_dynamics(p, q, u, tau);\nr = {name}_generalized_forces(p, q, tau) - {name}_coriolis(p, q, u) - {name}_gravity(p, q);\nA = {name}_constraint_matrix(p, q);\nlambda = (A * A') \\ (A * ({name}_mass_matrix(p, q) * udot - r));\nend"
        );
        s
    }
}
