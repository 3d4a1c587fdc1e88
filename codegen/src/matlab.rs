//! The MATLAB/Octave printer: a [`Plan`] as a folder `<model>/` of function files taking a
//! parameter struct `p` (fields named as in the model file) and column vectors, plus
//! `<model>_default_params.m` and an `ode45` example script. Plain MATLAB: nothing
//! Octave-only, so the same files run in both.

use std::fmt::Write as _;
use unicycle_derive::escape;

use crate::ldlt::Step;
use crate::plan::{Function, Plan};
use crate::table::RowId;
use crate::table::{Arg, Kind, Len, Out, Row};
use crate::text::{self, Spelling};
use crate::Error;

mod constraints;
mod free;

fn lit(v: f64) -> String {
    format!("{v:?}")
}

struct Printer<'a> {
    plan: &'a Plan<'a>,
    name: &'a str,
    source: &'a str,
}

/// The files of a model: `(path relative to the matlab folder, contents)`.
pub fn files(plan: &Plan<'_>, source: &str) -> Result<Vec<(String, String)>, Error> {
    let name = &plan.model.name;
    if !name.starts_with(|c: char| c.is_ascii_alphabetic())
        || !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
    {
        return Err(Error::Generate(format!(
            "model name '{name}' is not a MATLAB identifier"
        )));
    }
    // The path and the model file's prose only ever appear in `%` comments, one line each.
    let source = &escape::matlab_comment(source);
    let pr = Printer { plan, name, source };
    let mut out = Vec::new();
    // The foreign API this model has (no contact velocity for a fixed base).
    for row in plan
        .rows()
        .filter(|r| r.foreign)
        .filter(|r| r.name() != "contact_velocity" || plan.len(Len::Contact) > 0)
    {
        let code = match row.kind {
            Kind::Straight => match plan.get(row.id) {
                Some(f) if row.outs.len() > 1 => pr.several(row, f),
                Some(f) => pr.straight(row, f),
                None => continue,
            },
            Kind::Consistent | Kind::ConstraintForces => pr.constrained(row),
            Kind::ForwardDynamics if plan.constrained => pr.constrained(row),
            Kind::ForwardDynamics => pr.forward_dynamics(),
            Kind::PerFrame => pr.per_frame(row),
            Kind::Pivoted => match plan.get(row.id) {
                Some(f) => pr.several(row, f),
                None => continue,
            },
        };
        out.push((format!("{name}/{name}_{}.m", row.name()), code));
    }
    out.push((
        format!("{name}/{name}_default_params.m"),
        pr.default_params(),
    ));
    out.extend(pr.manifold());
    // The example simulates with the forward dynamics and prints the energy.
    if plan
        .selected
        .as_ref()
        .is_none_or(|s| s.contains(&RowId::ForwardDynamics) && s.contains(&RowId::Energy))
    {
        let example = match plan.model.free.is_empty() {
            true => pr.example(),
            false => pr.free_example(),
        };
        out.push((format!("{name}/{name}_example.m"), example));
    }
    Ok(out)
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Shape {
    /// The symmetric mass matrix from its upper triangle.
    Matrix,
    Column,
    /// A row-major matrix of this many rows.
    Rows(usize),
}

/// A [`Function::columns`] solve after the straight-line code, which has put the
/// right-hand sides in the outputs `names` and the factor in `factor` (the loops of
/// `unicycle_dynamics::columns`, a row at a time).
fn columns(cols: &crate::plan::Columns, factor: &[String], names: &[&str]) -> String {
    let n = cols.n;
    let (l, d) = factor.split_at(cols.lower());
    let mut s = String::new();
    let _ = writeln!(
        s,
        "% M X = B by loops, with the factor M = L' D L the code above took, eliminated from the\n\
         % last coordinate to the first (elimination row i is coordinate n + 1 - i): L's strict\n\
         % lower triangle row by row, then the reciprocal pivots."
    );
    let _ = writeln!(s, "l_ = [{}];", l.join(", "));
    let _ = writeln!(s, "d_ = [{}];", d.join(", "));
    let _ = writeln!(s, "x_ = [{}];", names.join(", "));
    let _ = writeln!(
        s,
        "for i = 1:{n}\n  for k = 1:i-1\n    a = l_((i-1)*(i-2)/2 + k);\n    if a ~= 0\n      \
         x_({n}+1-i, :) = x_({n}+1-i, :) - a * x_({n}+1-k, :);\n    end\n  end\nend\n\
         for i = {n}:-1:1\n  x_({n}+1-i, :) = x_({n}+1-i, :) * d_(i);\n  for k = i+1:{n}\n    \
         a = l_((k-1)*(k-2)/2 + i);\n    if a ~= 0\n      \
         x_({n}+1-i, :) = x_({n}+1-i, :) - a * x_({n}+1-k, :);\n    end\n  end\nend"
    );
    let mut at = 0;
    for (&w, name) in cols.widths.iter().zip(names) {
        let _ = writeln!(s, "{name} = x_(:, {}:{});", at + 1, at + w);
        at += w;
    }
    s
}

/// The [`Function::pairs`] loops (those of `unicycle_dynamics::pairs`) on the outputs `dq`
/// and `du`, which hold what the pair terms are added to; `vectors` the per-motion vectors.
fn pairs(p: &crate::plan::Pairs, vectors: &[String], dq: &str, du: &str) -> String {
    let mut s = String::new();
    let sign = if p.negate { "-" } else { "+" };
    let coord: Vec<String> = p.coord.iter().map(|c| (c + 1).to_string()).collect();
    let parent: Vec<String> = p
        .parent
        .iter()
        .map(|x| x.map_or(0, |x| x + 1).to_string())
        .collect();
    let _ = writeln!(
        s,
        "% The pair terms by loops: 48 numbers per motion (w, c, S, Sdot; beta, Y S, phi, psi),
         % each motion's coordinate and parent (0: none)."
    );
    let _ = writeln!(s, "pv_ = [{}];", vectors.join(", "));
    let _ = writeln!(s, "pc_ = [{}];", coord.join(", "));
    let _ = writeln!(s, "pp_ = [{}];", parent.join(", "));
    let _ = writeln!(
        s,
        "for i_ = 1:{k}
  ci_ = pc_(i_); o_ = 48 * (i_ - 1);
           b_ = pv_(o_+25:o_+30); g_ = pv_(o_+31:o_+36); f_ = pv_(o_+37:o_+42); h_ = pv_(o_+43:o_+48);
           j_ = i_;
  while j_ > 0
    cj_ = pc_(j_); r_ = 48 * (j_ - 1);
             w_ = pv_(r_+1:r_+6); c_ = pv_(r_+7:r_+12); s_ = pv_(r_+13:r_+18); e_ = pv_(r_+19:r_+24);
             {dq}(ci_, cj_) = {dq}(ci_, cj_) {sign} (w_ * b_' - c_ * g_');
             {du}(ci_, cj_) = {du}(ci_, cj_) {sign} (2 * (e_ * g_') - s_ * b_');
             if j_ ~= i_
      {dq}(cj_, ci_) = {dq}(cj_, ci_) {sign} s_ * f_';
               {du}(cj_, ci_) = {du}(cj_, ci_) {sign} s_ * h_';
    end
    j_ = pp_(j_);
  end
end",
        k = p.coord.len()
    );
    s
}

impl Printer<'_> {
    fn header(&self, out: &str, func: &str, args: &str, doc: &str) -> String {
        let (name, model) = (self.name, &self.plan.model);
        let n = self.plan.n;
        let mut s = String::new();
        let _ = writeln!(s, "function {out} = {name}_{func}({args})");
        let _ = writeln!(s, "%{}_{} {doc}", name.to_uppercase(), func.to_uppercase());
        match model.free.is_empty() {
            true => {
                let _ = writeln!(
                    s,
                    "%   p: parameters ({name}_default_params); q = [{}] and u = d/dt q",
                    model.coords[..n].join("; ")
                );
            }
            false => {
                let _ = writeln!(
                    s,
                    "%   p: parameters ({name}_default_params); q = [{}] (a unit quaternion\n%   per free joint) and u = [{}] (a free joint's in its body's axes)",
                    model.configuration_names().join("; "),
                    model.speed_names()[..n].join("; ")
                );
            }
        }
        let _ = writeln!(s, "%   are columns; tau = [{}].", model.inputs.join("; "));
        let _ = writeln!(
            s,
            "%   @generated by unicycle-codegen from {}. Do not edit.",
            self.source
        );
        s
    }

    /// The model's square roots of parameter formulas, `root<k>`.
    fn roots(&self) -> String {
        let model = &self.plan.model;
        let mut s = String::new();
        for (k, r) in model.derived.iter().enumerate() {
            let e =
                unicycle_derive::expr::infix(r, &|n| format!("p.{n}"), &|f, a| format!("{f}({a})"));
            let _ = writeln!(s, "root{k} = sqrt({e});");
        }
        // The total mass, where a constant divides by it (the centre of mass's).
        if self.plan.uses_total_mass() {
            let e = unicycle_derive::expr::infix(
                &model.total_mass(),
                &|n| format!("p.{n}"),
                &|f, a| format!("{f}({a})"),
            );
            let _ = writeln!(s, "mtotal = {e};");
        }
        s
    }

    /// The constants a function uses, computed from `p` (after the model's square roots, which
    /// the caller writes once).
    fn constants(&self, f: &Function) -> String {
        let params = &self.plan.model.params;
        let np = params.len();
        let total = self.plan.model.total_mass_index();
        let param = |i: usize| {
            if i < np {
                format!("p.{}", params[i].name)
            } else if i == total {
                "mtotal".to_string()
            } else {
                format!("root{}", i - np)
            }
        };
        let sp = Spelling::formulas(&lit, &param);
        let mut s = String::new();
        for &i in &f.consts {
            let _ = writeln!(
                s,
                "k{i} = {};",
                text::param_poly(&self.plan.consts.polys[i], &sp)
            );
        }
        s
    }

    fn body(&self, f: &Function) -> (String, Vec<String>) {
        self.body_with(f, None)
    }

    /// The same with a guard on each division and square root (the constraint functions').
    fn body_with(&self, f: &Function, guard: Option<&text::Guard>) -> (String, Vec<String>) {
        let konst = |i: usize| format!("k{i}");
        let sp = Spelling::body(&lit, &konst);
        let element = |a: &str, i: usize| format!("{a}({})", i + 1);
        let st = text::Statements {
            open: "",
            close: ";",
            element: &element,
            sin: "sin",
            cos: "cos",
            guard,
            compact: None,
            sincos: None,
        };
        let (body, outs) = text::body(f, &sp, &st);
        (self.constants(f) + body.as_str(), outs)
    }

    #[allow(clippy::too_many_arguments)]
    fn function_with(
        &self,
        out: &str,
        func: &str,
        args: &str,
        doc: &str,
        f: &Function,
        shape: Shape,
        guard: Option<&text::Guard>,
    ) -> String {
        let n = self.plan.n;
        let mut s = self.header(out, func, args, doc);
        if !f.consts.is_empty() {
            s.push_str(&self.roots());
        }
        let (stmts, outs) = self.body_with(f, guard);
        s.push_str(&stmts);
        let value = match shape {
            Shape::Matrix => {
                let rows: Vec<String> = (0..n)
                    .map(|i| {
                        (0..n)
                            .map(|j| outs[self.plan.upper_index(i, j)].clone())
                            .collect::<Vec<_>>()
                            .join(", ")
                    })
                    .collect();
                format!("[{}]", rows.join("; ...\n    "))
            }
            Shape::Rows(r) => {
                let cols = outs.len() / r.max(1);
                let rows: Vec<String> = outs.chunks(cols.max(1)).map(|c| c.join(", ")).collect();
                format!("[{}]", rows.join("; ...\n    "))
            }
            Shape::Column if outs.len() == 1 => outs[0].clone(),
            Shape::Column => format!("[{}]", outs.join("; ")),
        };
        let _ = writeln!(s, "{out} = {value};\nend");
        s
    }

    /// A straight-line row as a function file.
    fn straight(&self, row: &Row, f: &Function) -> String {
        let plan = self.plan;
        let args: Vec<&str> = std::iter::once("p")
            .chain(row.args.iter().map(|a| match a {
                Arg::Q => "q",
                Arg::U => "u",
                Arg::Tau => "tau",
                Arg::Udot => "udot",
                Arg::Lambda => "lambda",
                Arg::Frame => "frame",
            }))
            .collect();
        let (shape, size) = match row.outs {
            [Out::Symmetric] => (Shape::Matrix, format!(" {0}x{0}.", plan.n)),
            [Out::Grid(r, c) | Out::Flat(r, c)] => (
                Shape::Rows(plan.len(*r)),
                format!(" {}x{}.", plan.len(*r), plan.len(*c)),
            ),
            [Out::Vector(_)] => (Shape::Column, " A column.".to_string()),
            _ => (Shape::Column, String::new()),
        };
        let mut doc = row.plain_doc() + size.as_str();
        if let Some(note) = plan.note(row.id) {
            let _ = write!(doc, "\n%   {}", note.replace('`', ""));
        }
        if row.outs == [Out::Vector(Len::Reactions)] {
            let _ = write!(
                doc,
                "\n%   Components, in order: {}.",
                plan.reaction_names.join(", ")
            );
        }
        let guard = row.fallible.then(|| self.degenerate(row.name()));
        if row.fallible {
            let _ = write!(
                doc,
                "\n%   Errors ({}:degenerate) at a degenerate contact geometry.",
                self.name
            );
        }
        self.function_with(
            row.matlab_out,
            row.name(),
            &args.join(", "),
            &doc,
            f,
            shape,
            guard.as_ref().map(|g| g as &text::Guard),
        )
    }

    /// A [`Kind::PerFrame`] row: a `switch` on the frame (1-based, MATLAB's indexing), each
    /// case one frame's body and outputs.
    fn per_frame(&self, row: &Row) -> String {
        let plan = self.plan;
        let args: Vec<&str> = std::iter::once("p")
            .chain(row.args.iter().map(|a| match a {
                Arg::Q => "q",
                Arg::U => "u",
                _ => "frame",
            }))
            .collect();
        let names: Vec<&str> = row
            .matlab_out
            .trim_matches(|c| c == '[' || c == ']')
            .split(',')
            .map(str::trim)
            .collect();
        let nf = plan.frame_names.len();
        let doc = format!(
            "{}\n%   frame: 1 to {nf}, in the order of {}_frame_names (1-based); an error \
             ({}:frame) out of range.",
            row.plain_doc(),
            self.name,
            self.name
        );
        let mut s = self.header(row.matlab_out, row.name(), &args.join(", "), &doc);
        s.push_str(&self.unit_check(row.name()));
        let fs = plan.frames(row.id);
        if fs.iter().any(|f| !f.consts.is_empty()) {
            s.push_str(&self.roots());
        }
        let _ = writeln!(s, "switch frame");
        for (k, f) in fs.iter().enumerate() {
            let _ = writeln!(s, "case {}", k + 1);
            let (stmts, outs) = self.body(f);
            for l in stmts.lines() {
                let _ = writeln!(s, "    {l}");
            }
            let mut at = 0;
            for (&o, name) in row.outs.iter().zip(&names) {
                let size = plan.size(o);
                let value = self.value(o, &outs[at..at + size], "        ");
                let _ = writeln!(s, "    {name} = {value};");
                at += size;
            }
        }
        let _ = writeln!(
            s,
            "otherwise\n    error('{}:frame', 'frame %d is out of range (1 to {nf})', frame);\nend\nend",
            self.name
        );
        s
    }

    /// One output's value from its entries: a grid as a matrix (its rows continued on lines
    /// indented by `indent`), anything else as a column.
    fn value(&self, o: Out, part: &[String], indent: &str) -> String {
        match o {
            Out::Grid(r, c) => match (self.plan.len(r), self.plan.len(c)) {
                (r, 0) => format!("zeros({r}, 0)"),
                (_, c) => {
                    let rows: Vec<String> = part.chunks(c).map(|c| c.join(", ")).collect();
                    format!("[{}]", rows.join(&format!("; ...\n{indent}")))
                }
            },
            _ => format!("[{}]", part.join("; ")),
        }
    }

    /// A row of several matrix outputs (the derivatives); a [`Kind::Pivoted`] one checks its
    /// inputs finite and each reciprocal pivot positive.
    fn several(&self, row: &Row, f: &Function) -> String {
        let (plan, name) = (self.plan, self.name);
        let args: Vec<&str> = std::iter::once("p")
            .chain(row.args.iter().map(|a| match a {
                Arg::Q => "q",
                Arg::U => "u",
                Arg::Tau => "tau",
                _ => "udot",
            }))
            .collect();
        let names: Vec<&str> = row
            .matlab_out
            .trim_matches(|c| c == '[' || c == ']')
            .split(',')
            .map(str::trim)
            .collect();
        let pivoted = row.kind == Kind::Pivoted;
        let mut doc = row.plain_doc();
        if let Some(note) = plan.note(row.id) {
            let _ = write!(doc, "\n%   {}", note.replace('`', ""));
        }
        let func = row.name();
        let mut s = self.header(row.matlab_out, func, &args.join(", "), &doc);
        let npd = format!(
            "error('{name}:notPositiveDefinite', '{name}_{func}: the mass matrix is not positive definite');"
        );
        if pivoted {
            let _ = writeln!(
                s,
                "%   Errors ({name}:nonFinite, {name}:notPositiveDefinite) on a non-finite input or\n%   a mass matrix that is not positive definite.\nif ~all(isfinite([{}]))\n  error('{name}:nonFinite', '{name}_{func}: an input is not finite');\nend",
                args[1..]
                    .iter()
                    .map(|a| format!("{a}(:)"))
                    .collect::<Vec<_>>()
                    .join("; ")
            );
            s.push_str(&self.unit_check(func));
        }
        if !f.consts.is_empty() {
            s.push_str(&self.roots());
        }
        let (stmts, outs) = match pivoted {
            true => self.body_with(f, Some(&pivot_guard(&npd))),
            false => self.body(f),
        };
        s.push_str(&stmts);
        let mut at = f.pairs.as_ref().map_or(0, crate::plan::Pairs::vectors);
        for (&o, out) in row.outs.iter().zip(&names) {
            let size = plan.size(o);
            let value = self.value(o, &outs[at..at + size], "    ");
            let _ = writeln!(s, "{out} = {value};");
            at += size;
        }
        if let Some(p) = &f.pairs {
            s.push_str(&pairs(p, &outs[..p.vectors()], names[0], names[1]));
        }
        if let Some(cols) = &f.columns {
            s.push_str(&columns(cols, &outs[at..], &names));
        }
        if pivoted {
            let all: Vec<String> = names.iter().map(|n| format!("{n}(:)")).collect();
            let _ = writeln!(s, "if ~all(isfinite([{}]))\n  {npd}\nend", all.join("; "));
        }
        s.push_str("end\n");
        s
    }

    fn forward_dynamics(&self) -> String {
        let plan = self.plan;
        let name = self.name;
        let recursive = plan.get(RowId::ForwardDynamics);
        let mut doc = format!(
            "The accelerations udot from M udot + C + G = Q ({}).",
            if recursive.is_some() {
                "articulated-body algorithm"
            } else {
                "unrolled LDL^T"
            }
        );
        if let Some(note) = plan.note(RowId::ForwardDynamics) {
            let _ = write!(doc, "\n%   {}", note.replace('`', ""));
        }
        let mut s = self.header("udot", "forward_dynamics", "p, q, u, tau", &doc);
        let _ = writeln!(
            s,
            "%   Errors ({name}:nonFinite, {name}:notPositiveDefinite) on a non-finite input or\n%   a mass matrix that is not positive definite."
        );
        let _ = writeln!(
            s,
            "if ~all(isfinite([q(:); u(:); tau(:)]))\n  error('{name}:nonFinite', '{name}_forward_dynamics: q, u or tau is not finite');\nend"
        );
        s.push_str(&self.unit_check("forward_dynamics"));
        let npd = format!(
            "error('{name}:notPositiveDefinite', '{name}_forward_dynamics: the mass matrix is not positive definite');"
        );
        if let Some(f) = recursive {
            // The articulated-body algorithm: each reciprocal pivot checked positive.
            if !f.consts.is_empty() {
                s.push_str(&self.roots());
            }
            let (stmts, outs) = self.body_with(f, Some(&pivot_guard(&npd)));
            s.push_str(&stmts);
            let _ = writeln!(
                s,
                "udot = [{}];\nif ~all(isfinite(udot))\n  {npd}\nend\nend",
                outs.join("; ")
            );
            return s;
        }
        let params = &plan.model.params;
        let np = params.len();
        let param = |i: usize| {
            if i < np {
                format!("p.{}", params[i].name)
            } else {
                format!("root{}", i - np)
            }
        };
        let psp = Spelling::formulas(&lit, &param);
        // The square roots once, for the hoisted pivots and the body's constants alike.
        if !plan.hoisted.is_empty()
            || plan
                .get(RowId::MassAndRhs)
                .is_some_and(|f| !f.consts.is_empty())
        {
            s.push_str(&self.roots());
        }
        for &row in &plan.hoisted {
            let _ = writeln!(
                s,
                "kinv{row} = 1 / ({});",
                text::param_poly(&plan.pivots[row], &psp)
            );
        }
        let Some(fused) = plan.get(RowId::MassAndRhs) else {
            return String::new();
        };
        let (stmts, outs) = self.body(fused);
        s.push_str(&stmts);
        for &(r, c) in &plan.solve.reads {
            let _ = writeln!(s, "m{r}_{c} = {};", outs[plan.upper_index(r, c)]);
        }
        let nu = plan.upper.len();
        for i in 0..plan.n {
            let _ = writeln!(s, "b{i} = {};", outs[nu + i]);
        }
        let hoisted = |row: usize| format!("kinv{row}");
        let sp = Spelling::solve(&lit, &hoisted);
        for st in &plan.solve.steps {
            match st {
                Step::Let { name, base, minus } => {
                    let e = text::let_rhs(base, minus, &sp);
                    let _ = writeln!(s, "{name} = {e};");
                }
                Step::Pivot { d, inv } => {
                    let _ = writeln!(
                        s,
                        "if ~({d} > 0 && isfinite({d}))\n  {npd}\nend\n{inv} = 1 / {d};"
                    );
                }
            }
        }
        let _ = writeln!(
            s,
            "udot = [{}];\nif ~all(isfinite(udot))\n  {npd}\nend\nend",
            plan.solve.outputs.join("; ")
        );
        s
    }

    fn default_params(&self) -> String {
        let model = &self.plan.model;
        let mut s = String::new();
        let _ = writeln!(s, "function p = {}_default_params()", self.name);
        let _ = writeln!(
            s,
            "%{}_DEFAULT_PARAMS The parameters of {} (defaults of the model file).",
            self.name.to_uppercase(),
            self.source
        );
        let _ = writeln!(
            s,
            "%   @generated by unicycle-codegen from {}. Do not edit.",
            self.source
        );
        let _ = writeln!(s, "p = struct();");
        for q in &model.params {
            let _ = writeln!(
                s,
                "p.{} = {};  % {}",
                q.name,
                lit(q.value),
                escape::matlab_comment(&q.doc)
            );
        }
        let _ = writeln!(s, "end");
        s
    }

    /// A script: one second of torque-free motion by `ode45`, the energy drift, a plot.
    fn example(&self) -> String {
        let (name, model) = (self.name, &self.plan.model);
        let (n, n_in) = (self.plan.n, self.plan.n_in);
        let c = &model.coords;
        // Spin the first coordinate and tilt the second; with constraints, tilt the first
        // independent coordinate, spin the last, and complete the state (`consistent`).
        let free: Vec<usize> = (0..n)
            .filter(|j| !model.dependent_speeds.contains(j))
            .collect();
        let (spin, tilt) = match (self.plan.constrained, free.first(), free.last()) {
            (true, Some(&first), Some(&last)) => (last, first),
            _ => (0, 1.min(n - 1)),
        };
        let mut s = String::new();
        let _ = writeln!(
            s,
            "% {name}_example: simulates {} for one second with ode45, torque free,\n% from a spin of {}_dot = 5 rad/s and a tilt of {} = 0.05 rad, prints the energy\n% drift and plots the coordinates. Set skip_plot = true before running it to skip the plot.\n% @generated by unicycle-codegen from {}. Do not edit.",
            escape::matlab_comment(&model.title),
            c[spin],
            c[tilt],
            self.source
        );
        let _ = writeln!(s, "p = {name}_default_params();");
        let _ = writeln!(s, "q0 = zeros({n}, 1); q0({}) = 0.05;", tilt + 1);
        let _ = writeln!(s, "u0 = zeros({n}, 1); u0({}) = 5;", spin + 1);
        if self.plan.constrained {
            let _ = writeln!(s, "[q0, u0] = {name}_consistent(p, q0, u0);");
        }
        let _ = writeln!(s, "tau = zeros({n_in}, 1);");
        let _ = writeln!(
            s,
            "rhs = @(t, x) [x({}:{}); {name}_forward_dynamics(p, x(1:{n}), x({}:{}), tau)];",
            n + 1,
            2 * n,
            n + 1,
            2 * n
        );
        let _ = writeln!(s, "opts = odeset('RelTol', 1e-10, 'AbsTol', 1e-12);");
        let _ = writeln!(s, "[t, x] = ode45(rhs, [0 1], [q0; u0], opts);");
        let _ = writeln!(
            s,
            "e0 = {name}_energy(p, x(1, 1:{n})', x(1, {}:{})');",
            n + 1,
            2 * n
        );
        let _ = writeln!(
            s,
            "e1 = {name}_energy(p, x(end, 1:{n})', x(end, {}:{})');",
            n + 1,
            2 * n
        );
        let _ = writeln!(s, "drift = (e1 - e0) / abs(e0);");
        let _ = writeln!(
            s,
            "fprintf('{name}: %d steps, relative energy drift %.2e\\n', numel(t), drift);"
        );
        let legend: Vec<String> = c[..n].iter().map(|x| format!("'{x}'")).collect();
        let _ = writeln!(
            s,
            "if ~exist('skip_plot', 'var') || ~skip_plot\n  plot(t, x(:, 1:{n}));\n  legend({});\n  xlabel('t [s]');\n  ylabel('coordinates [rad]');\nend",
            legend.join(", ")
        );
        s
    }
}

/// The check of each reciprocal pivot: positive and finite, else the error `npd`.
fn pivot_guard(npd: &str) -> impl Fn(&crate::dag::Node, &str, &str) -> (String, String) {
    let npd = npd.to_string();
    move |_: &crate::dag::Node, _: &str, arg: &str| {
        (
            format!("if ~({arg} > 0 && isfinite({arg}))\n  {npd}\nend\n"),
            String::new(),
        )
    }
}
