//! The C of a model whose wheels or loops constrain it: the constraint functions `h(q)`,
//! `∂h/∂q_D`, `A(q)`, `b(q, u)`, and the functions of `crate::constrained` (forward dynamics,
//! `constraint_forces`, `consistent`), each step spelled in C with the model's sizes over
//! static helpers (the fused terms, Gaussian elimination, the reduced solve, the constraint
//! check): fixed arrays, no heap.

use std::fmt::Write as _;

use super::{Prec, Unit};
use crate::constrained::{self, Step};
use crate::dag::Node;
use crate::plan::{tolerance, Function};
use crate::table::{Kind, Row, RowId};

impl Unit<'_> {
    /// The constraint sizes, tolerances and error codes of the header.
    pub(super) fn constrained_macros(&self) -> String {
        let (plan, up) = (self.plan, &self.upper);
        let model = plan.model;
        let names = |idx: &[usize], v: &str| {
            idx.iter()
                .map(|&i| format!("{} ({v}[{i}])", model.coords[i]))
                .collect::<Vec<_>>()
                .join(", ")
        };
        let mut h = String::new();
        let _ = writeln!(h, "#define {up}_NHOLONOMIC {}", model.dependent.len());
        let _ = writeln!(
            h,
            "#define {up}_NCONSTRAINTS {}",
            model.dependent_speeds.len()
        );
        let _ = writeln!(
            h,
            "/* Dependent coordinates (fixed by h(q) = 0): {}.\n   Dependent speeds (fixed by A(q) u = 0): {}. */",
            names(&model.dependent, "q"),
            names(&model.dependent_speeds, "u")
        );
        let dlit = |v: f64| Prec::Double.lit(v);
        let converged = match self.prec {
            Prec::Double => tolerance::CONVERGED,
            Prec::Float => tolerance::CONVERGED_F32,
        };
        let _ = writeln!(
            h,
            "/* forward_dynamics accepts max |h(q)| <= HOLONOMIC_TOLERANCE (the model's length unit) and,\n   per velocity constraint, |(A u)_r| <= VELOCITY_TOLERANCE_ABS + VELOCITY_TOLERANCE * sum_j |A_rj u_j|;\n   consistent reaches max |h| <= CONVERGED. */"
        );
        let _ = writeln!(
            h,
            "#define {up}_HOLONOMIC_TOLERANCE {}",
            dlit(tolerance::HOLONOMIC)
        );
        let _ = writeln!(
            h,
            "#define {up}_VELOCITY_TOLERANCE {}",
            dlit(tolerance::VELOCITY)
        );
        let _ = writeln!(
            h,
            "#define {up}_VELOCITY_TOLERANCE_ABS {}",
            dlit(tolerance::VELOCITY_ABS)
        );
        let _ = writeln!(h, "#define {up}_CONVERGED {}", dlit(converged));
        h
    }

    /// The error codes of the constraint functions.
    pub(super) fn constrained_codes(&self) -> String {
        let up = &self.upper;
        let mut h = String::new();
        let _ = writeln!(
            h,
            "/* Constrained models: a denominator of the contact geometry vanishes or a radicand is negative. */\n#define {up}_ERR_DEGENERATE (-4)"
        );
        let _ = writeln!(
            h,
            "/* forward_dynamics: q and u are off the constraints beyond the tolerances. */\n#define {up}_ERR_OFF_CONSTRAINTS (-5)"
        );
        let _ = writeln!(
            h,
            "/* consistent: Newton on h(q) = 0 did not converge. */\n#define {up}_ERR_NOT_CONVERGED (-6)"
        );
        h
    }

    /// A fallible function's body: each division and square root checked, `ERR_DEGENERATE`
    /// returned before anything is written (so never cut into parts).
    pub(super) fn guarded(&self, f: &Function) -> (String, Vec<String>) {
        let up = self.upper.clone();
        let zero = self.prec.lit(0.0);
        let guard = move |node: &Node, target: &str, arg: &str| {
            match node {
            Node::Sqrt(_) => (
                format!("    if (!({arg} >= {zero})) {{\n        return {up}_ERR_DEGENERATE;\n    }}\n"),
                String::new(),
            ),
            _ => (
                String::new(),
                format!("    if (!isfinite({target})) {{\n        return {up}_ERR_DEGENERATE;\n    }}\n"),
            ),
        }
        };
        self.body_with(f, Some(&guard), false)
    }

    /// The solver's static helpers: the fused terms, the index tables, Gaussian elimination,
    /// the reduced solve, the constraint check.
    pub(super) fn constrained_helpers(&self) -> String {
        let plan = self.plan;
        let Some(f) = plan.get(RowId::ConstrainedTerms) else {
            return String::new();
        };
        let model = plan.model;
        let (p, up, ty) = (self.prefix, &self.upper, self.ty());
        let (n, nh, m) = (plan.n, model.dependent.len(), model.dependent_speeds.len());
        let ind: Vec<usize> = (0..n)
            .filter(|j| !model.dependent_speeds.contains(j))
            .collect();
        let ni = ind.len();
        let lu = self.lu();
        let fabs = self.prec.fabs();
        let lit = |v: f64| self.prec.lit(v);
        let (zero, one) = (lit(0.0), lit(1.0));
        let list = |v: &[usize]| {
            v.iter()
                .map(|i| i.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        };
        let mut c = String::new();
        // M (row-major), Q − C − G, A and b in one pass: the forward dynamics' inputs.
        let _ = writeln!(
            c,
            "/* M (row-major), Q - C - G, A and b in one pass, sharing subexpressions. */\nstatic int {p}_terms(const {p}_model *m, const {ty} q[{up}_DOF], const {ty} u[{up}_DOF], const {ty} *tau, {ty} mass[{up}_DOF * {up}_DOF], {ty} rhs[{up}_DOF], {ty} a[{up}_NCONSTRAINTS * {up}_DOF], {ty} b[{up}_NCONSTRAINTS])\n{{"
        );
        if f.consts.is_empty() {
            c.push_str("    (void)m;\n");
        }
        if f.inputs.is_empty() {
            c.push_str("    (void)tau;\n");
        }
        if f.rates.is_empty() {
            c.push_str("    (void)u;\n");
        }
        let (stmts, outs) = self.guarded(f);
        c.push_str(&stmts);
        let nu = plan.upper.len();
        for i in 0..n {
            for j in 0..n {
                let _ = writeln!(
                    c,
                    "    mass[{}] = {};",
                    i * n + j,
                    outs[plan.upper_index(i, j)]
                );
            }
        }
        for i in 0..n {
            let _ = writeln!(c, "    rhs[{i}] = {};", outs[nu + i]);
        }
        for i in 0..m * n {
            let _ = writeln!(c, "    a[{i}] = {};", outs[nu + n + i]);
        }
        for i in 0..m {
            let _ = writeln!(c, "    b[{i}] = {};", outs[nu + n + m * n + i]);
        }
        let _ = writeln!(c, "    return {up}_OK;\n}}\n");

        if nh > 0 {
            let _ = writeln!(
                c,
                "static const int {p}_dependent[{nh}] = {{{}}};",
                list(&model.dependent)
            );
        }
        let _ = writeln!(
            c,
            "static const int {p}_dependent_speeds[{m}] = {{{}}};",
            list(&model.dependent_speeds)
        );
        let _ = writeln!(
            c,
            "static const int {p}_independent_speeds[{}] = {{{}}};\n",
            ni.max(1),
            if ni == 0 { "0".into() } else { list(&ind) }
        );
        // Gaussian elimination with partial pivoting, k × k in a {lu} × {lu} array.
        let tiny = match self.prec {
            Prec::Double => format!("{:e}", tolerance::PIVOT),
            Prec::Float => format!("{:e}f", tolerance::PIVOT_F32),
        };
        let _ = writeln!(
            c,
            "/* Solves the leading k x k block of a (row stride {lu}) against b in place, by Gaussian\n   elimination with partial pivoting; ERR_DEGENERATE on a vanishing pivot. */\nstatic int {p}_lu_solve({ty} a[{lu} * {lu}], {ty} b[{lu}], int k)\n{{\n    int col, r, c, piv;\n    for (col = 0; col < k; ++col) {{\n        piv = col;\n        for (r = col + 1; r < k; ++r) {{\n            if ({fabs}(a[r * {lu} + col]) > {fabs}(a[piv * {lu} + col])) {{\n                piv = r;\n            }}\n        }}\n        if (isnan(a[piv * {lu} + col]) || {fabs}(a[piv * {lu} + col]) <= {tiny}) {{\n            return {up}_ERR_DEGENERATE;\n        }}\n        if (piv != col) {{\n            {ty} t;\n            for (c = 0; c < k; ++c) {{\n                t = a[col * {lu} + c];\n                a[col * {lu} + c] = a[piv * {lu} + c];\n                a[piv * {lu} + c] = t;\n            }}\n            t = b[col];\n            b[col] = b[piv];\n            b[piv] = t;\n        }}\n        for (r = col + 1; r < k; ++r) {{\n            const {ty} f = a[r * {lu} + col] / a[col * {lu} + col];\n            for (c = col; c < k; ++c) {{\n                a[r * {lu} + c] -= f * a[col * {lu} + c];\n            }}\n            b[r] -= f * b[col];\n        }}\n    }}\n    for (r = k - 1; r >= 0; --r) {{\n        {ty} s = b[r];\n        for (c = r + 1; c < k; ++c) {{\n            s -= a[r * {lu} + c] * b[c];\n        }}\n        b[r] = s / a[r * {lu} + r];\n    }}\n    return {up}_OK;\n}}\n"
        );
        // The elimination of the dependent speeds (see unicycle_dynamics::constrained::solve).
        let nib = ni.max(1);
        let _ = writeln!(
            c,
            "/* u_dot of M u_dot = r + A^T lambda, A u_dot + b = 0: u_dot_D = B u_dot_I + c with\n   B = -A_D^-1 A_I, c = -A_D^-1 b, then (T^T M T) u_dot_I = T^T (r - M c) by Cholesky, where the\n   columns of T are e_i on the independent speed i and B on the dependent ones. */\nstatic int {p}_solve(const {ty} mass[{up}_DOF * {up}_DOF], const {ty} rhs[{up}_DOF], const {ty} a[{up}_NCONSTRAINTS * {up}_DOF], const {ty} b[{up}_NCONSTRAINTS], {ty} out[{up}_DOF])\n{{\n    {ty} bc[{cols} * {lu}], basis[{nib} * {up}_DOF], g[{up}_DOF], mb[{nib} * {up}_DOF], mr[{nib} * {nib}], rr[{nib}], res[{up}_DOF];\n    int col, r, i, j, kk, rc;",
            cols = ni + 1
        );
        let _ = writeln!(
            c,
            "    for (col = 0; col <= {ni}; ++col) {{\n        {ty} lu[{lu} * {lu}], x[{lu}];\n        for (r = 0; r < {m}; ++r) {{\n            for (kk = 0; kk < {m}; ++kk) {{\n                lu[r * {lu} + kk] = a[r * {up}_DOF + {p}_dependent_speeds[kk]];\n            }}\n            x[r] = -(col < {ni} ? a[r * {up}_DOF + {p}_independent_speeds[col < {ni} ? col : 0]] : b[r]);\n        }}\n        rc = {p}_lu_solve(lu, x, {m});\n        if (rc != {up}_OK) {{\n            return rc;\n        }}\n        for (kk = 0; kk < {m}; ++kk) {{\n            bc[col * {lu} + kk] = x[kk];\n        }}\n    }}"
        );
        let _ = writeln!(
            c,
            "    for (col = 0; col < {ni}; ++col) {{\n        for (i = 0; i < {up}_DOF; ++i) {{\n            basis[col * {up}_DOF + i] = {zero};\n        }}\n        basis[col * {up}_DOF + {p}_independent_speeds[col]] = {one};\n        for (kk = 0; kk < {m}; ++kk) {{\n            basis[col * {up}_DOF + {p}_dependent_speeds[kk]] = bc[col * {lu} + kk];\n        }}\n    }}\n    for (i = 0; i < {up}_DOF; ++i) {{\n        g[i] = rhs[i];\n        for (kk = 0; kk < {m}; ++kk) {{\n            g[i] -= mass[i * {up}_DOF + {p}_dependent_speeds[kk]] * bc[{ni} * {lu} + kk];\n        }}\n    }}\n    for (j = 0; j < {ni}; ++j) {{\n        for (i = 0; i < {up}_DOF; ++i) {{\n            {ty} s = {zero};\n            for (col = 0; col < {up}_DOF; ++col) {{\n                s += mass[i * {up}_DOF + col] * basis[j * {up}_DOF + col];\n            }}\n            mb[j * {up}_DOF + i] = s;\n        }}\n    }}\n    for (i = 0; i < {ni}; ++i) {{\n        {ty} s = {zero};\n        for (j = 0; j <= i; ++j) {{\n            {ty} v = {zero};\n            for (r = 0; r < {up}_DOF; ++r) {{\n                v += basis[i * {up}_DOF + r] * mb[j * {up}_DOF + r];\n            }}\n            mr[i * {nib} + j] = v;\n            mr[j * {nib} + i] = v;\n        }}\n        for (r = 0; r < {up}_DOF; ++r) {{\n            s += basis[i * {up}_DOF + r] * g[r];\n        }}\n        rr[i] = s;\n    }}"
        );
        // Cholesky of the reduced mass matrix, then the two triangular solves.
        let sqrt = match self.prec {
            Prec::Double => "sqrt",
            Prec::Float => "sqrtf",
        };
        let _ = writeln!(
            c,
            "    for (j = 0; j < {ni}; ++j) {{\n        {ty} d = mr[j * {nib} + j];\n        for (kk = 0; kk < j; ++kk) {{\n            d -= mr[j * {nib} + kk] * mr[j * {nib} + kk];\n        }}\n        if (!(d > {zero} && isfinite(d))) {{\n            return {up}_ERR_NOT_POSITIVE_DEFINITE;\n        }}\n        d = {sqrt}(d);\n        mr[j * {nib} + j] = d;\n        for (i = j + 1; i < {ni}; ++i) {{\n            {ty} s = mr[i * {nib} + j];\n            for (kk = 0; kk < j; ++kk) {{\n                s -= mr[i * {nib} + kk] * mr[j * {nib} + kk];\n            }}\n            mr[i * {nib} + j] = s / d;\n        }}\n    }}\n    for (i = 0; i < {ni}; ++i) {{\n        {ty} s = rr[i];\n        for (kk = 0; kk < i; ++kk) {{\n            s -= mr[i * {nib} + kk] * rr[kk];\n        }}\n        rr[i] = s / mr[i * {nib} + i];\n    }}\n    for (i = {ni} - 1; i >= 0; --i) {{\n        {ty} s = rr[i];\n        for (kk = i + 1; kk < {ni}; ++kk) {{\n            s -= mr[kk * {nib} + i] * rr[kk];\n        }}\n        rr[i] = s / mr[i * {nib} + i];\n    }}"
        );
        let _ = writeln!(
            c,
            "    for (i = 0; i < {ni}; ++i) {{\n        res[{p}_independent_speeds[i]] = rr[i];\n    }}\n    for (kk = 0; kk < {m}; ++kk) {{\n        {ty} s = bc[{ni} * {lu} + kk];\n        for (i = 0; i < {ni}; ++i) {{\n            s += bc[i * {lu} + kk] * rr[i];\n        }}\n        res[{p}_dependent_speeds[kk]] = s;\n    }}\n    for (i = 0; i < {up}_DOF; ++i) {{\n        if (!isfinite(res[i])) {{\n            return {up}_ERR_NOT_POSITIVE_DEFINITE;\n        }}\n    }}\n    for (i = 0; i < {up}_DOF; ++i) {{\n        out[i] = res[i];\n    }}\n    return {up}_OK;\n}}\n"
        );
        // Whether |h| and A u are within the tolerances; the largest |A u| row in *velocity.
        let _ = writeln!(
            c,
            "/* {up}_OK when max |h| and every row of A u are within the tolerances (NaN is outside). */\nstatic int {p}_on_constraints(const {ty} *h, const {ty} a[{up}_NCONSTRAINTS * {up}_DOF], const {ty} u[{up}_DOF])\n{{\n    int i, j;\n    for (i = 0; i < {up}_NHOLONOMIC; ++i) {{\n        if (!({fabs}(h[i]) <= ({ty}){up}_HOLONOMIC_TOLERANCE)) {{\n            return {up}_ERR_OFF_CONSTRAINTS;\n        }}\n    }}\n    for (i = 0; i < {up}_NCONSTRAINTS; ++i) {{\n        {ty} s = {zero}, scale = {zero};\n        for (j = 0; j < {up}_DOF; ++j) {{\n            s += a[i * {up}_DOF + j] * u[j];\n            scale += {fabs}(a[i * {up}_DOF + j] * u[j]);\n        }}\n        if (!({fabs}(s) <= ({ty}){up}_VELOCITY_TOLERANCE_ABS + ({ty}){up}_VELOCITY_TOLERANCE * scale)) {{\n            return {up}_ERR_OFF_CONSTRAINTS;\n        }}\n    }}\n    return {up}_OK;\n}}\n"
        );
        // The forward dynamics' steps, shared with the constraint forces (which need M, the
        // right-hand side and A at the same state).
        let head = format!(
            "/* The constrained forward dynamics, keeping M, Q - C - G and A; udot written only on success. */\nstatic int {p}_constrained_solve(const {p}_model *m, const {ty} q[{up}_DOF], const {ty} u[{up}_DOF], const {ty} *tau, {ty} mass[{up}_DOF * {up}_DOF], {ty} rhs[{up}_DOF], {ty} a[{up}_NCONSTRAINTS * {up}_DOF], {ty} udot[{up}_DOF])"
        );
        c.push_str(&self.function(&head, constrained::SOLVE, false, "udot"));
        c
    }

    /// A constrained function of the table (`forward_dynamics`, `constraint_forces`,
    /// `consistent`), from its steps.
    pub(super) fn constrained(&self, row: &Row) -> String {
        let steps = constrained::steps(row.kind).unwrap_or_default();
        self.function(
            &self.signature(row),
            steps,
            row.kind == Kind::Consistent,
            "out",
        )
    }

    /// A function from its steps: `head`, the locals the steps need, the steps. `in_place`:
    /// it completes `q` and `u` (on copies, written back on success); `out`: the name of the
    /// accelerations or forces it writes.
    fn function(&self, head: &str, steps: &[Step], in_place: bool, out: &str) -> String {
        let (ty, zero) = (self.ty(), self.prec.lit(0.0));
        let mut arrays: Vec<&str> = Vec::new();
        let mut ints: Vec<&str> = Vec::new();
        let mut residual = false;
        for (k, &step) in steps.iter().enumerate() {
            let (a, i, r) = needs(step, in_place, k + 1 == steps.len());
            for name in a {
                if !arrays.contains(name) {
                    arrays.push(name);
                }
            }
            ints.extend(i);
            residual |= r;
        }
        let mut c = format!("{head}\n{{\n");
        if !arrays.is_empty() {
            let decls: Vec<String> = arrays.iter().map(|a| self.local(a)).collect();
            let _ = writeln!(c, "    {ty} {};", decls.join(", "));
        }
        if residual {
            let _ = writeln!(c, "    {ty} residual = {zero};");
        }
        let ints: Vec<&str> = INTS.iter().copied().filter(|i| ints.contains(i)).collect();
        if !ints.is_empty() {
            let _ = writeln!(c, "    int {};", ints.join(", "));
        }
        for (k, &step) in steps.iter().enumerate() {
            c.push_str(&self.step(step, in_place, k + 1 == steps.len(), out));
        }
        c.push_str("}\n\n");
        c
    }

    /// The declaration of a step's local array.
    fn local(&self, name: &str) -> String {
        let up = &self.upper;
        let lu = self.lu();
        let nh1 = self.plan.model.dependent.len().max(1);
        match name {
            "b" => format!("b[{up}_NCONSTRAINTS]"),
            "h" => format!("h[{nh1}]"),
            "mass" => format!("mass[{up}_DOF * {up}_DOF]"),
            "a" => format!("a[{up}_NCONSTRAINTS * {up}_DOF]"),
            "aat" | "lu" => format!("{name}[{lu} * {lu}]"),
            "ag" | "x" => format!("{name}[{lu}]"),
            _ => format!("{name}[{up}_DOF]"),
        }
    }

    /// The size of the small solves' square work arrays.
    fn lu(&self) -> usize {
        let model = self.plan.model;
        model
            .dependent
            .len()
            .max(model.dependent_speeds.len())
            .max(1)
    }

    /// `rc = call; if (rc != OK) return rc;`, or `return call;` as the last statement.
    fn call(&self, call: &str, last: bool) -> String {
        let up = &self.upper;
        match last {
            true => format!("    return {call};\n"),
            false => {
                format!("    rc = {call};\n    if (rc != {up}_OK) {{\n        return rc;\n    }}\n")
            }
        }
    }

    /// One step in C.
    fn step(&self, step: Step, in_place: bool, last: bool, out: &str) -> String {
        let plan = self.plan;
        let model = plan.model;
        let (p, up, ty) = (self.prefix, &self.upper, self.ty());
        let (n, nh, m) = (plan.n, model.dependent.len(), model.dependent_speeds.len());
        let ni = n - m.min(n);
        let lu = self.lu();
        let fabs = self.prec.fabs();
        let zero = self.prec.lit(0.0);
        let nonfinite = format!(
            "        if (!isfinite(q[i]) || !isfinite(u[i])) {{\n            return {up}_ERR_NON_FINITE;\n        }}\n"
        );
        match step {
            Step::Finite if in_place => format!(
                "    for (i = 0; i < {up}_DOF; ++i) {{\n{nonfinite}        qq[i] = q[i];\n        uu[i] = u[i];\n    }}\n"
            ),
            Step::Finite => format!(
                "    for (i = 0; i < {up}_DOF; ++i) {{\n{nonfinite}    }}\n    for (i = 0; i < {up}_INPUTS; ++i) {{\n        if (!isfinite(tau[i])) {{\n            return {up}_ERR_NON_FINITE;\n        }}\n    }}\n"
            ),
            Step::Terms => self.call(&format!("{p}_terms(m, q, u, tau, mass, rhs, a, b)"), false),
            Step::OnConstraints => format!(
                "    /* Off the constraints the accelerations mean nothing: refuse. */\n{}{}",
                self.call(&format!("{p}_holonomic(m, q, h)"), false),
                self.call(&format!("{p}_on_constraints(h, a, u)"), last)
            ),
            Step::Eliminate => self.call(&format!("{p}_solve(mass, rhs, a, b, {out})"), last),
            Step::Solve => {
                let udot = if last { out } else { "udot" };
                self.call(
                    &format!("{p}_constrained_solve(m, q, u, tau, mass, rhs, a, {udot})"),
                    last,
                )
            }
            Step::Multipliers => format!(
                "    for (i = 0; i < {up}_DOF; ++i) {{\n        g[i] = -rhs[i];\n        for (j = 0; j < {up}_DOF; ++j) {{\n            g[i] += mass[i * {up}_DOF + j] * udot[j];\n        }}\n    }}\n    for (r = 0; r < {m}; ++r) {{\n        ag[r] = {zero};\n        for (j = 0; j < {up}_DOF; ++j) {{\n            ag[r] += a[r * {up}_DOF + j] * g[j];\n        }}\n        for (s = 0; s < {m}; ++s) {{\n            aat[r * {lu} + s] = {zero};\n            for (j = 0; j < {up}_DOF; ++j) {{\n                aat[r * {lu} + s] += a[r * {up}_DOF + j] * a[s * {up}_DOF + j];\n            }}\n        }}\n    }}\n{}    for (r = 0; r < {m}; ++r) {{\n        {out}[r] = ag[r];\n    }}\n    return {up}_OK;\n",
                self.call(&format!("{p}_lu_solve(aat, ag, {m})"), false)
            ),
            // In a block of its own: a model without dependent coordinates has no such locals.
            Step::Newton if nh == 0 => String::new(),
            Step::Newton => {
                let (tight, loose) = match self.prec {
                    Prec::Double => (tolerance::NEWTON_STOP, tolerance::NEWTON_LATE),
                    Prec::Float => (tolerance::NEWTON_STOP_F32, tolerance::NEWTON_LATE_F32),
                };
                let (tight, loose) = (self.prec.lit(tight), self.prec.lit(loose));
                let nhb = (nh * nh).max(1);
                let newton = format!(
                    "    {ty} h[{lu}], jac[{nhb}];\n    int it;\n    for (it = 0; it < 50; ++it) {{\n        rc = {p}_holonomic(m, qq, h);\n        if (rc != {up}_OK) {{\n            return rc;\n        }}\n        residual = {zero};\n        for (i = 0; i < {up}_NHOLONOMIC; ++i) {{\n            if (!({fabs}(h[i]) <= residual)) {{\n                residual = {fabs}(h[i]);\n            }}\n        }}\n        if (residual < {tight} || (it > 30 && residual < {loose})) {{\n            break;\n        }}\n        rc = {p}_holonomic_jacobian(m, qq, jac);\n        if (rc != {up}_OK) {{\n            return rc;\n        }}\n        for (i = 0; i < {up}_NHOLONOMIC; ++i) {{\n            for (j = 0; j < {up}_NHOLONOMIC; ++j) {{\n                lu[i * {lu} + j] = jac[i * {up}_NHOLONOMIC + j];\n            }}\n        }}\n        rc = {p}_lu_solve(lu, h, {up}_NHOLONOMIC);\n        if (rc != {up}_OK) {{\n            return rc;\n        }}\n        for (kk = 0; kk < {up}_NHOLONOMIC; ++kk) {{\n            qq[{p}_dependent[kk]] -= h[kk];\n        }}\n    }}\n"
                );
                let mut c = String::from("    {\n");
                for line in newton.lines() {
                    let _ = writeln!(c, "    {line}");
                }
                c.push_str("    }\n");
                c
            }
            Step::DependentSpeeds => format!(
                "{}    for (i = 0; i < {up}_NCONSTRAINTS; ++i) {{\n        {ty} s = {zero};\n        for (kk = 0; kk < {up}_NCONSTRAINTS; ++kk) {{\n            lu[i * {lu} + kk] = a[i * {up}_DOF + {p}_dependent_speeds[kk]];\n        }}\n        for (j = 0; j < {ni}; ++j) {{\n            s += a[i * {up}_DOF + {p}_independent_speeds[j]] * uu[{p}_independent_speeds[j]];\n        }}\n        x[i] = -s;\n    }}\n{}    for (kk = 0; kk < {up}_NCONSTRAINTS; ++kk) {{\n        uu[{p}_dependent_speeds[kk]] = x[kk];\n    }}\n    if (!(residual <= ({ty}){up}_CONVERGED)) {{\n        return {up}_ERR_NOT_CONVERGED;\n    }}\n    for (i = 0; i < {up}_DOF; ++i) {{\n        if (!isfinite(uu[i])) {{\n            return {up}_ERR_NOT_CONVERGED;\n        }}\n        q[i] = qq[i];\n        u[i] = uu[i];\n    }}\n    return {up}_OK;\n",
                self.call(&format!("{p}_constraint_matrix(m, qq, a)"), false),
                self.call(&format!("{p}_lu_solve(lu, x, {up}_NCONSTRAINTS)"), false)
            ),
        }
    }
}

/// The order of the C functions' `int` locals.
const INTS: [&str; 6] = ["i", "j", "r", "s", "kk", "rc"];

/// The local arrays, `int`s and whether a `residual` a step needs (`last`: the function's last
/// step, which returns its code).
fn needs(
    step: Step,
    in_place: bool,
    last: bool,
) -> (&'static [&'static str], &'static [&'static str], bool) {
    let rc: &[&str] = if last { &[] } else { &["rc"] };
    match step {
        Step::Finite if in_place => (&["qq", "uu"], &["i"], false),
        Step::Finite => (&[], &["i"], false),
        Step::Terms => (&["b"], &["rc"], false),
        Step::OnConstraints => (&["h"], &["rc"], false),
        Step::Eliminate => (&[], rc, false),
        Step::Solve if last => (&["mass", "rhs", "a"], &[], false),
        Step::Solve => (&["udot", "mass", "rhs", "a"], &["rc"], false),
        Step::Multipliers => (&["g", "aat", "ag"], &["i", "j", "r", "s", "rc"], false),
        Step::Newton => (&["lu"], &["i", "j", "kk", "rc"], true),
        Step::DependentSpeeds => (&["lu", "a", "x"], &["i", "j", "kk", "rc"], true),
    }
}
