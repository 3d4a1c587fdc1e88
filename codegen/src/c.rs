//! The C99 printer: a [`Plan`] as `<model>.h` / `<model>.c` (double) and `<model>_f32.h` /
//! `<model>_f32.c` (float; constants computed in double at init). No heap, no globals, only
//! `<math.h>` (the coordinates' sin and cos inlined: `trig`); clean under `gcc -std=c99 -Wall
//! -Wextra -Werror -pedantic`.

use std::fmt::Write as _;
use unicycle_derive::escape;

use crate::ldlt::Step;
use crate::plan::{Function, Plan};
use crate::table::RowId;
use crate::table::{Arg, Kind, Len, Out, Row};
use crate::text::{self, Spelling};
use crate::Error;

mod columns;
mod constraints;
mod free;
mod pairs;
mod trig;

/// The precision of one C translation unit.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Prec {
    Double,
    Float,
}

impl Prec {
    fn ty(self) -> &'static str {
        match self {
            Prec::Double => "double",
            Prec::Float => "float",
        }
    }

    fn lit(self, v: f64) -> String {
        match self {
            Prec::Double => format!("{v:?}"),
            Prec::Float => format!("{:?}f", v as f32),
        }
    }

    fn fabs(self) -> &'static str {
        match self {
            Prec::Double => "fabs",
            Prec::Float => "fabsf",
        }
    }
}

/// How the C is printed.
#[derive(Clone, Copy, Debug)]
pub struct Options {
    /// Function bodies of more statements than this are cut into part functions
    /// ([`SPLIT_ABOVE`] by default): fewer compile faster, at some cost at run time.
    pub split_above: usize,
}

impl Default for Options {
    fn default() -> Options {
        Options {
            split_above: SPLIT_ABOVE,
        }
    }
}

/// The files of a model: `(file name, contents)`.
pub fn files(
    plan: &Plan<'_>,
    source: &str,
    options: &Options,
) -> Result<Vec<(String, String)>, Error> {
    let name = &plan.model.name;
    if !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
        return Err(Error::Generate(format!(
            "model name '{name}' is not a C identifier"
        )));
    }
    let mut out = Vec::new();
    for (prec, prefix) in [
        (Prec::Double, name.clone()),
        (Prec::Float, format!("{name}_f32")),
    ] {
        let unit = Unit {
            plan,
            prec,
            prefix: &prefix,
            upper: prefix.to_uppercase(),
            source,
            parts: Default::default(),
            split_above: options.split_above,
        };
        out.push((format!("{prefix}.h"), unit.header()));
        out.push((format!("{prefix}.c"), unit.source()));
    }
    Ok(out)
}

struct Unit<'a> {
    plan: &'a Plan<'a>,
    prec: Prec,
    prefix: &'a str,
    upper: String,
    source: &'a str,
    /// The part functions of the bodies printed so far ([`SPLIT_ABOVE`]), for the caller to
    /// put before the function they belong to; and how many there have been in the file.
    parts: std::cell::RefCell<(String, usize)>,
    /// [`Options::split_above`].
    split_above: usize,
}

/// By default ([`Options`]), bodies of more statements than this are cut into functions of at
/// most [`PART_OPS`] (or of this many where it is smaller), as
/// few as can be, of equal size (`text::pieces`): gcc's register allocation grows faster than
/// the function it allocates, but the cut costs time at run time where the function is
/// smaller. Measured, gcc 12 -O2 took 0.6 ms per operation on spatial chain 8's inverse
/// derivatives (8,228 operations), 1.1 on chain 16's (22,401) and 2.7 on chain 32's (64,012:
/// 173 s, 60 % of it in LRA's hard register assignment), about 40 s cut. At -O3 -march=native,
/// the best of alternating runs: chain 16's forward derivatives (45,000 statements) ran in
/// 7.7 µs whole and 9.9 µs in parts of 16,000; chain 24's (53,000) in 16.5 µs whole and
/// 15.1 µs cut, its inverse ones (41,000) in 7.2 µs whole and 7.8 µs cut. Chain 32's, cut,
/// took 1.05–1.42 and 0.65–0.80 times Pinocchio's time in three runs, whole 1.23 and 0.72 in
/// one: not clearly faster either way, but gcc took 63–80 s for the two cut, 491 s whole.
const SPLIT_ABOVE: usize = 50_000;

/// The most statements of a part.
const PART_OPS: usize = 16_000;

impl Unit<'_> {
    fn ty(&self) -> &'static str {
        self.prec.ty()
    }

    /// An array length's macro (`<M>_DOF`, ...).
    fn len_macro(&self, l: Len) -> String {
        let up = &self.upper;
        match l {
            Len::Dof => format!("{up}_DOF"),
            Len::Inputs => format!("{up}_INPUTS"),
            Len::Contact => format!("{up}_NCONTACT"),
            Len::Holonomic => format!("{up}_NHOLONOMIC"),
            Len::Constraints => format!("{up}_NCONSTRAINTS"),
            Len::Reactions => format!("{up}_NREACTIONS"),
            Len::Three => "3".to_string(),
            Len::Six => "6".to_string(),
        }
    }

    /// The C parameter names of a row's outputs: `out`, or a multi-output row's names as
    /// MATLAB returns them (`[R, p]`).
    fn out_names(row: &Row) -> Vec<String> {
        match row.outs.len() {
            1 => vec!["out".to_string()],
            _ => row
                .matlab_out
                .trim_matches(|c| c == '[' || c == ']')
                .split(',')
                .map(|s| s.trim().to_string())
                .collect(),
        }
    }

    /// A row's C signature: `void`/`int` with an `out` array, or the value for a scalar.
    fn signature(&self, row: &Row) -> String {
        let ty = self.ty();
        let (p, up) = (self.prefix, &self.upper);
        let plan = self.plan;
        let mut args: Vec<String> = row
            .args
            .iter()
            .map(|a| match a {
                Arg::Q => format!("const {ty} q[{}]", self.q_macro()),
                Arg::U => format!("const {ty} u[{up}_DOF]"),
                // A model without inputs takes a pointer (ISO C has no zero-size arrays).
                Arg::Tau if plan.n_in == 0 => format!("const {ty} *tau"),
                Arg::Tau => format!("const {ty} tau[{up}_INPUTS]"),
                Arg::Udot => format!("const {ty} udot[{up}_DOF]"),
                Arg::Lambda => format!("const {ty} lambda[{up}_NCONSTRAINTS]"),
                Arg::Frame => "int frame".to_string(),
            })
            .collect();
        if row.kind == Kind::Consistent {
            args = vec![format!("{ty} q[{up}_DOF]"), format!("{ty} u[{up}_DOF]")];
        }
        let mut ret = if row.fallible { "int" } else { "void" };
        match row.outs {
            [Out::Scalar] if !row.fallible => ret = ty,
            [_, _, ..] => {
                for (o, name) in row.outs.iter().zip(Self::out_names(row)) {
                    // ISO C has no zero-size arrays: a pointer, as for tau.
                    match plan.size(*o) {
                        0 => args.push(format!("{ty} *{name}")),
                        k => args.push(format!("{ty} {name}[{k}]")),
                    }
                }
            }
            [o] => {
                let size = match *o {
                    Out::Scalar => "1".to_string(),
                    Out::Symmetric => format!("{up}_DOF * {up}_DOF"),
                    Out::Vector(l) => self.len_macro(l),
                    Out::Grid(r, c) | Out::Flat(r, c) => {
                        format!("{} * {}", self.len_macro(r), self.len_macro(c))
                    }
                };
                if plan.size(*o) == 0 {
                    // A grounded wheel fixes no coordinate: a pointer, as for tau.
                    args.push(format!("{ty} *out"));
                } else {
                    args.push(format!("{ty} out[{size}]"));
                }
            }
            _ => {}
        }
        format!(
            "{ret} {p}_{}(const {p}_model *m, {})",
            row.name(),
            args.join(", ")
        )
    }

    /// A row's comment in the header.
    fn doc(&self, row: &Row) -> String {
        let up = &self.upper;
        let constrained = self.plan.constrained;
        let mut d = match (row.kind, constrained) {
            (Kind::ForwardDynamics, false) => format!(
                "The accelerations u_dot from M u_dot + C + G = Q ({}). Returns 0, \
                 {up}_ERR_NON_FINITE for a NaN or infinite input, {up}_ERR_NOT_POSITIVE_DEFINITE \
                 when M is not positive definite; out is written only on success.",
                if self.plan.get(RowId::ForwardDynamics).is_some() {
                    "articulated-body algorithm"
                } else {
                    "unrolled LDL^T"
                }
            ),
            (Kind::ForwardDynamics, true) => format!(
                "The accelerations u_dot from M u_dot + C + G = Q + A^T lambda with the wheels' \
                 constraints A u_dot + b = 0 (dependent speeds eliminated). Returns 0, \
                 {up}_ERR_NON_FINITE for a NaN or infinite input, {up}_ERR_DEGENERATE at a \
                 degenerate contact geometry, {up}_ERR_OFF_CONSTRAINTS when q and u are off \
                 h(q) = 0, A(q) u = 0 beyond the tolerances above (complete a state with \
                 {p}_consistent), {up}_ERR_NOT_POSITIVE_DEFINITE when the reduced mass matrix \
                 is not positive definite; out is written only on success.",
                p = self.prefix
            ),
            (Kind::Consistent, _) => format!(
                "{} Returns 0, {up}_ERR_NON_FINITE, {up}_ERR_DEGENERATE, or \
                 {up}_ERR_NOT_CONVERGED when Newton does not reach max |h| <= {up}_CONVERGED \
                 in 50 iterations (no contact near the coordinates given); q and u are written \
                 only on success.",
                row.plain_doc()
            ),
            (Kind::ConstraintForces, _) => format!(
                "{} Returns as {}_forward_dynamics; out is written only on success.",
                row.plain_doc(),
                self.prefix
            ),
            (Kind::Straight, _) => row.plain_doc(),
            (Kind::Pivoted, _) => format!(
                "{} Returns 0, {up}_ERR_NON_FINITE for a NaN or infinite input, \
                 {up}_ERR_NOT_POSITIVE_DEFINITE when M is not positive definite; the outputs \
                 are written only on success.",
                row.plain_doc()
            ),
            (Kind::PerFrame, _) => format!(
                "{} frame: 0 to {up}_NFRAMES - 1 ({p}_frame_names). {}Returns 0, or \
                 {up}_ERR_FRAME for a frame out of range; the outputs are written only on \
                 success.",
                row.plain_doc(),
                match row.outs[0] {
                    Out::Grid(r, c) => format!(
                        "{} row-major {} x {}. ",
                        Self::out_names(row)[0],
                        self.len_macro(r),
                        self.len_macro(c)
                    ),
                    _ => String::new(),
                },
                p = self.prefix
            ),
        };
        if let Some(note) = self.plan.note(row.id) {
            let _ = write!(d, " {}", note.replace('`', ""));
        }
        if row.kind == Kind::Straight {
            if let [Out::Symmetric | Out::Grid(..) | Out::Flat(..)] = row.outs {
                let (r, c) = match row.outs[0] {
                    Out::Grid(r, c) | Out::Flat(r, c) => (r, c),
                    _ => (Len::Dof, Len::Dof),
                };
                let _ = write!(
                    d,
                    " Row-major {} x {}.",
                    self.len_macro(r),
                    self.len_macro(c)
                );
            }
            if row.outs == [Out::Vector(Len::Reactions)] {
                let _ = write!(
                    d,
                    " Components, in order: {} ({}_reaction_names).",
                    self.plan.reaction_names.join(", "),
                    self.prefix
                );
            }
            if row.fallible {
                let _ = write!(
                    d,
                    " Returns 0, or {up}_ERR_DEGENERATE at a degenerate contact geometry (a wheel \
                     lying flat); out is written only on success."
                );
            }
        }
        d
    }

    /// The rows printed in C: the foreign API this model has (no contact velocity for a fixed
    /// base).
    fn rows(&self) -> Vec<&'static Row> {
        let plan = self.plan;
        plan.rows()
            .filter(|r| r.foreign)
            .filter(|r| r.name() != "contact_velocity" || plan.len(Len::Contact) > 0)
            .collect()
    }

    fn header(&self) -> String {
        let plan = self.plan;
        let model = &plan.model;
        let (p, up, ty) = (self.prefix, &self.upper, self.ty());
        let mut h = String::new();
        let _ = writeln!(
            h,
            "/* @generated by unicycle-codegen from {}. Do not edit. */",
            escape::c_comment(self.source)
        );
        let _ = writeln!(
            h,
            "/* {}, in {} precision. Coordinates: {}. Inputs: {}. */",
            escape::c_comment(&model.title),
            if self.prec == Prec::Double {
                "double"
            } else {
                "single"
            },
            model.configuration_names()[..plan.nq].join(", "),
            model.inputs.join(", ")
        );
        let _ = writeln!(h, "#ifndef {up}_H\n#define {up}_H\n");
        let _ = writeln!(h, "#define {up}_DOF {}", plan.n);
        h.push_str(&self.free_macros());
        let _ = writeln!(h, "#define {up}_INPUTS {}", plan.n_in);
        let _ = writeln!(h, "#define {up}_NPARAMS {}", model.params.len());
        let psize = self.psize();
        let _ = writeln!(h, "#define {up}_NCONTACT {}", plan.len(Len::Contact));
        let _ = writeln!(h, "#define {up}_NREACTIONS {}", plan.len(Len::Reactions));
        if plan.task_space {
            let _ = writeln!(h, "#define {up}_NFRAMES {}", plan.frame_names.len());
        }
        if plan.constrained {
            h.push_str(&self.constrained_macros());
        }
        let _ = writeln!(h, "\n/* Return codes. */");
        let _ = writeln!(h, "#define {up}_OK 0");
        let _ = writeln!(h, "#define {up}_ERR_NON_FINITE (-1)");
        let _ = writeln!(h, "#define {up}_ERR_NOT_POSITIVE_DEFINITE (-2)");
        let _ = writeln!(
            h,
            "/* {p}_init: a square root of a parameter formula has a non-positive argument. */"
        );
        let _ = writeln!(h, "#define {up}_ERR_RADICAND (-3)");
        let _ = writeln!(
            h,
            "/* {p}_init returns {up}_ERR_PARAM - i for invalid parameter i ({p}_param_names(i)). */"
        );
        if plan.task_space {
            let _ = writeln!(
                h,
                "/* frame_placement, frame_jacobian, frame_acceleration_bias: no such frame. */"
            );
            let _ = writeln!(h, "#define {up}_ERR_FRAME (-7)");
        }
        h.push_str(&self.free_codes());
        let _ = writeln!(h, "#define {up}_ERR_PARAM (-100)\n");
        let _ = writeln!(
            h,
            "/* The model: parameters and their hoisted constants (filled by {p}_init). */"
        );
        let _ = writeln!(h, "typedef struct {{");
        let _ = writeln!(h, "    double p[{psize}];");
        let _ = writeln!(h, "    {ty} k[{}];", plan.consts.polys.len().max(1));
        let _ = writeln!(h, "    {ty} inv[{}];", plan.hoisted.len().max(1));
        let _ = writeln!(h, "}} {p}_model;\n");
        let _ = writeln!(
            h,
            "/* Validates params and fills m; returns 0 or an error code, and writes m only on\n   success. params, in this order:"
        );
        for (i, q) in model.params.iter().enumerate() {
            let _ = writeln!(h, "     {i:>2}  {}: {}", q.name, escape::c_comment(&q.doc));
        }
        let _ = writeln!(h, "*/");
        let _ = writeln!(
            h,
            "int {p}_init({p}_model *m, const double params[{psize}]);"
        );
        let _ = writeln!(
            h,
            "/* The model file's name of parameter i, or 0 when i is out of range. */"
        );
        let _ = writeln!(h, "const char *{p}_param_names(int i);");
        let _ = writeln!(
            h,
            "/* The name of reaction component i ({p}_reactions), or 0 when i is out of range. */"
        );
        let _ = writeln!(h, "const char *{p}_reaction_names(int i);");
        if plan.task_space {
            let _ = writeln!(
                h,
                "/* The name of output frame i (the frame index of {p}_frame_placement, ...), or 0 when i is out of range. */"
            );
            let _ = writeln!(h, "const char *{p}_frame_names(int i);");
        }
        let _ = writeln!(h, "/* The model file's default parameters. */");
        let _ = writeln!(h, "void {p}_default_params(double params[{psize}]);");
        if plan.constrained {
            h.push_str(&self.constrained_codes());
        }
        for row in self.rows() {
            let _ = writeln!(h, "/* {} */\n{};", self.doc(row), self.signature(row));
        }
        h.push_str(&self.free_declarations());
        let _ = writeln!(h, "\n#endif");
        h
    }

    fn spelling_lit(&self) -> impl Fn(f64) -> String + '_ {
        move |v| self.prec.lit(v)
    }

    /// Statements and outputs of a planned function.
    fn body(&self, f: &Function) -> (String, Vec<String>) {
        self.body_with(f, None, true)
    }

    /// The same with a guard on each division and square root. `split`: the body may be cut
    /// into part functions ([`SPLIT_ABOVE`]), where the guard puts nothing in the body (it only
    /// records what the caller checks after it): a part cannot return the caller's error.
    fn body_with(
        &self,
        f: &Function,
        guard: Option<&text::Guard>,
        split: bool,
    ) -> (String, Vec<String>) {
        let ty = self.ty();
        let lit = self.spelling_lit();
        let konst = |i: usize| format!("k[{i}]");
        let sp = Spelling::body(&lit, &konst);
        let (sin, cos) = (
            format!("{}_sin", self.prefix),
            format!("{}_cos", self.prefix),
        );
        let open = format!("    const {ty} ");
        let declare = format!("    {ty} ");
        let p = self.prefix;
        let sincos =
            |i: usize| format!("    {ty} s{i}, c{i};\n    {p}_sincos(q{i}, &s{i}, &c{i});\n");
        let element = |a: &str, i: usize| format!("{a}[{i}]");
        let st = text::Statements {
            open: &open,
            close: ";",
            element: &element,
            sin: &sin,
            cos: &cos,
            guard,
            compact: Some(text::Compact {
                indent: "    ",
                declare: &declare,
            }),
            sincos: Some(&sincos),
        };
        // The statements: not the trigonometry, nor the loops (columns, pairs).
        let loops = f.columns.as_ref().map_or(0, |c| c.ops) + f.pairs.as_ref().map_or(0, |p| p.ops);
        let statements = f.ops.total() - f.ops.trig - loops;
        if split && statements > self.split_above {
            // As few parts as the bounds allow, of equal size.
            let parts = statements.div_ceil(PART_OPS.min(self.split_above.max(1)));
            let pieces = text::pieces(f, &sp, &st, statements.div_ceil(parts));
            return (self.parts_of(f, pieces.parts, pieces.carried), pieces.outs);
        }
        let (body, outs) = text::body(f, &sp, &st);
        let mut s = String::new();
        if !f.consts.is_empty() {
            let _ = writeln!(s, "    const {ty} *k = m->k;");
        }
        s.push_str(&body);
        (s, outs)
    }

    /// The part functions of a body cut into [`text::Part`]s (kept in `self.parts` for the
    /// caller to print first), and the body that calls them on its `w`.
    fn parts_of(&self, f: &Function, parts: Vec<text::Part>, carried: usize) -> String {
        let (p, up, ty) = (self.prefix, &self.upper, self.ty());
        let mut held = self.parts.borrow_mut();
        let (text, count) = &mut *held;
        if *count == 0 {
            let _ = writeln!(
                text,
                "/* The parts of a large body, each a function of its own: the compiler's register\n   allocation then stays small. */\n#if defined(__GNUC__)\n#define {up}_NOINLINE __attribute__((noinline))\n#else\n#define {up}_NOINLINE\n#endif\n"
            );
        }
        let a = f.args;
        let args: Vec<&str> = [
            ("q", true),
            ("u", a.u),
            ("tau", a.tau),
            ("udot", a.a),
            ("lambda", a.lambda),
        ]
        .into_iter()
        .filter_map(|(n, has)| has.then_some(n))
        .collect();
        let params: Vec<String> = args.iter().map(|n| format!("const {ty} *{n}")).collect();
        let mut call = String::new();
        let _ = writeln!(call, "    {ty} w[{}];", carried.max(1));
        for part in parts {
            let name = format!("{p}_part{count}");
            *count += 1;
            let _ = writeln!(
                text,
                "static {up}_NOINLINE void {name}(const {p}_model *m, {}, {ty} *w)\n{{",
                params.join(", ")
            );
            let reads = |n: &str| match n {
                "q" => part.q,
                "u" => part.u,
                "tau" => part.tau,
                "udot" => part.udot,
                _ => part.lambda,
            };
            if part.k {
                let _ = writeln!(text, "    const {ty} *k = m->k;");
            } else {
                text.push_str("    (void)m;\n");
            }
            for n in &args {
                if !reads(n) {
                    let _ = writeln!(text, "    (void){n};");
                }
            }
            text.push_str(&part.text);
            text.push_str("}\n\n");
            let _ = writeln!(call, "    {name}(m, {}, w);", args.join(", "));
        }
        call
    }

    /// `(void)x;` for the arguments a body does not read.
    fn unused(&self, f: &Function, uses_m: bool, row: &Row) -> String {
        let mut s = String::new();
        if !uses_m && f.consts.is_empty() {
            s.push_str("    (void)m;\n");
        }
        for a in row.args {
            let (name, used) = match a {
                Arg::Q => ("q", !f.angles.is_empty() || !f.coords.is_empty()),
                Arg::U => ("u", !f.rates.is_empty()),
                Arg::Tau => ("tau", !f.inputs.is_empty()),
                Arg::Udot => ("udot", !f.accels.is_empty()),
                Arg::Lambda => ("lambda", !f.multipliers.is_empty()),
                Arg::Frame => ("frame", true),
            };
            if !used {
                let _ = writeln!(s, "    (void){name};");
            }
        }
        s
    }

    /// A straight-line row: its body (each division and square root checked in a fallible
    /// one), then its outputs.
    fn straight(&self, row: &Row, f: &Function) -> String {
        let plan = self.plan;
        let (up, n) = (&self.upper, plan.n);
        let mut c = String::new();
        let _ = writeln!(c, "{}\n{{", self.signature(row));
        c.push_str(&self.unused(f, false, row));
        let (stmts, outs) = if row.fallible {
            self.guarded(f)
        } else {
            self.body(f)
        };
        if row.fallible && row.has(Arg::Q) {
            c.push_str(&self.unit_check());
        }
        c.push_str(&stmts);
        let (outs, pairs) = match &f.pairs {
            Some(pairs) => {
                let (v, rest) = outs.split_at(pairs.vectors());
                (rest.to_vec(), Some((pairs, self.pair_vectors(v))))
            }
            None => (outs, None),
        };
        if let Some((_, v)) = &pairs {
            c.push_str(v);
        }
        match row.outs {
            [Out::Scalar] if !row.fallible => {
                let _ = writeln!(c, "    return {};", outs[0]);
            }
            [Out::Symmetric] => {
                for i in 0..n {
                    for j in 0..n {
                        let _ = writeln!(
                            c,
                            "    out[{}] = {};",
                            i * n + j,
                            outs[plan.upper_index(i, j)]
                        );
                    }
                }
            }
            [_] => {
                if outs.is_empty() {
                    c.push_str("    (void)out;\n");
                }
                for (i, o) in outs.iter().enumerate() {
                    let _ = writeln!(c, "    out[{i}] = {o};");
                }
            }
            _ => c.push_str(&self.outputs(row, &outs, "    ")),
        }
        if let Some((pairs, _)) = pairs {
            let names = Self::out_names(row);
            let _ = writeln!(c, "{}", self.pairs_call(pairs, &names[0], &names[1]));
        }
        if row.fallible {
            let _ = writeln!(c, "    return {up}_OK;");
        }
        let _ = writeln!(c, "}}\n");
        c
    }

    /// A row of several outputs: each written to its array, row-major.
    fn outputs(&self, row: &Row, outs: &[String], indent: &str) -> String {
        let mut c = String::new();
        let mut at = 0;
        for (&o, name) in row.outs.iter().zip(Self::out_names(row)) {
            if self.plan.size(o) == 0 {
                let _ = writeln!(c, "{indent}(void){name};");
            }
            for i in 0..self.plan.size(o) {
                let _ = writeln!(c, "{indent}{name}[{i}] = {};", outs[at + i]);
            }
            at += self.plan.size(o);
        }
        c
    }

    /// A [`Kind::Pivoted`] row: straight-line code whose reciprocal pivots are checked
    /// positive and finite (`ERR_NOT_POSITIVE_DEFINITE`), the outputs written only when all
    /// are finite. The pivots are checked once, with the outputs, rather than each before its
    /// division (one branch per function instead of one per joint; measured on the 8-link
    /// chain's forward dynamics, 422 → 414 ns, within this VM's noise); a pivot that is not
    /// positive gives IEEE infinities or NaNs on the way, never a trap, and the same error at
    /// the end.
    fn pivoted(&self, row: &Row, f: &Function) -> String {
        let up = self.upper.clone();
        let mut c = String::new();
        let _ = writeln!(c, "{}\n{{", self.signature(row));
        if f.consts.is_empty() {
            c.push_str("    (void)m;\n");
        }
        c.push_str(&self.finite_inputs());
        // Each division's argument, in order, for the one check at the end.
        let pivots = std::rc::Rc::new(std::cell::RefCell::new(Vec::<String>::new()));
        let seen = std::rc::Rc::clone(&pivots);
        let record = move |_: &crate::dag::Node, _: &str, arg: &str| {
            seen.borrow_mut().push(arg.to_string());
            (String::new(), String::new())
        };
        let (stmts, outs) = self.body_with(f, Some(&record), true);
        c.push_str(&stmts);
        let zero = self.prec.lit(0.0);
        let mut checks: Vec<String> = Vec::new();
        for p in pivots.borrow().iter() {
            let check = format!("{p} > {zero} && isfinite({p})");
            if !checks.contains(&check) {
                checks.push(check);
            }
        }
        let solved = f
            .columns
            .as_ref()
            .map(|cols| self.columns(cols, f.pairs.as_ref(), &outs));
        let outs = match &solved {
            Some((_, x)) => x.clone(),
            None => {
                checks.extend(
                    outs.iter()
                        .filter(|x| !x.starts_with(|ch: char| ch.is_ascii_digit() || ch == '-'))
                        .map(|x| format!("isfinite({x})")),
                );
                outs
            }
        };
        let fail = format!("{up}_ERR_NOT_POSITIVE_DEFINITE");
        if !checks.is_empty() {
            let _ = writeln!(
                c,
                "    if (!({})) {{\n        return {fail};\n    }}",
                checks.join(" && ")
            );
        }
        match &solved {
            Some((solve, _)) => {
                c.push_str(solve);
                let mut at = 0;
                for (&o, name) in row.outs.iter().zip(Self::out_names(row)) {
                    let k = self.plan.size(o);
                    let _ = writeln!(
                        c,
                        "    for (i = 0; i < {k}; ++i) {{\n        {name}[i] = x_[{at} + i];\n    }}"
                    );
                    at += k;
                }
            }
            None => c.push_str(&self.outputs(row, &outs, "    ")),
        }
        let _ = writeln!(c, "    return {up}_OK;\n}}");
        c
    }

    /// A [`Function::columns`] solve: the right-hand sides and the factor into arrays, the
    /// loops (`<m>_columns`, one call per output), the check that every entry is finite;
    /// and the entries' names for the outputs.
    fn columns(
        &self,
        cols: &crate::plan::Columns,
        pairs: Option<&crate::plan::Pairs>,
        outs: &[String],
    ) -> (String, Vec<String>) {
        let (p, up, ty) = (self.prefix, &self.upper, self.ty());
        let total = cols.outputs();
        let lower = cols.lower().max(1);
        let mut c = String::new();
        let (vectors, outs) = outs.split_at(pairs.map_or(0, crate::plan::Pairs::vectors));
        if pairs.is_some() {
            c.push_str(&self.pair_vectors(vectors));
        }
        let _ = writeln!(c, "    {ty} x_[{total}];");
        let _ = writeln!(
            c,
            "    {{\n        /* M X = B by loops: the right-hand sides and the factor. */"
        );
        let _ = writeln!(c, "        {ty} l_[{lower}], d_[{up}_DOF];");
        let (b, factor) = outs.split_at(total);
        let (l, d) = factor.split_at(cols.lower());
        for (i, v) in l.iter().enumerate() {
            let _ = writeln!(c, "        l_[{i}] = {v};");
        }
        for (i, v) in d.iter().enumerate() {
            let _ = writeln!(c, "        d_[{i}] = {v};");
        }
        for (i, v) in b.iter().enumerate() {
            let _ = writeln!(c, "        x_[{i}] = {v};");
        }
        if let Some(pairs) = pairs {
            let du = format!("x_ + {}", cols.n * cols.n);
            let _ = writeln!(c, "    {}", self.pairs_call(pairs, "x_", &du));
        }
        let mut at = 0;
        for &w in &cols.widths {
            let _ = writeln!(c, "        {p}_columns(l_, d_, x_ + {at}, {w});");
            at += cols.n * w;
        }
        let _ = writeln!(
            c,
            "    }}\n    for (i = 0; i < {total}; ++i) {{\n        if (!isfinite(x_[i])) {{\n            \
             return {up}_ERR_NOT_POSITIVE_DEFINITE;\n        }}\n    }}"
        );
        let names = (0..total).map(|i| format!("x_[{i}]")).collect();
        (c, names)
    }

    /// The vectors of a [`Function::pairs`] into `p_`.
    fn pair_vectors(&self, vectors: &[String]) -> String {
        let mut c = String::new();
        let _ = writeln!(c, "    {} p_[{}];", self.ty(), vectors.len().max(1));
        for (i, v) in vectors.iter().enumerate() {
            let _ = writeln!(c, "    p_[{i}] = {v};");
        }
        c
    }

    /// The call of `<m>_pairs` that adds the pair terms to `dq` and `du`.
    fn pairs_call(&self, pairs: &crate::plan::Pairs, dq: &str, du: &str) -> String {
        let sign = self.prec.lit(if pairs.negate { -1.0 } else { 1.0 });
        format!("    {}_pairs(p_, {dq}, {du}, {sign});", self.prefix)
    }

    /// A [`Kind::PerFrame`] row: a `switch` on the frame, each case one frame's body and
    /// outputs.
    fn per_frame(&self, row: &Row) -> String {
        let up = &self.upper;
        let mut c = String::new();
        let _ = writeln!(c, "{}\n{{", self.signature(row));
        c.push_str(&self.unit_check());
        let _ = writeln!(c, "    switch (frame) {{");
        let names = Self::out_names(row);
        for (k, f) in self.plan.frames(row.id).iter().enumerate() {
            let _ = writeln!(c, "    case {k}: {{");
            let inner = |s: String| s.lines().map(|l| format!("    {l}\n")).collect::<String>();
            c.push_str(&inner(self.unused(f, false, row)));
            let (stmts, outs) = self.body(f);
            c.push_str(&inner(stmts));
            let mut at = 0;
            for (&o, name) in row.outs.iter().zip(&names) {
                for i in 0..self.plan.size(o) {
                    let _ = writeln!(c, "        {name}[{i}] = {};", outs[at + i]);
                }
                at += self.plan.size(o);
            }
            let _ = writeln!(c, "        return {up}_OK;\n    }}");
        }
        let _ = writeln!(c, "    default:\n        (void)m;");
        for a in row.args.iter().filter(|a| **a != Arg::Frame) {
            let name = match a {
                Arg::Q => "q",
                Arg::U => "u",
                Arg::Tau => "tau",
                Arg::Udot => "udot",
                _ => "lambda",
            };
            let _ = writeln!(c, "        (void){name};");
        }
        for name in &names {
            let _ = writeln!(c, "        (void){name};");
        }
        let _ = writeln!(c, "        return {up}_ERR_FRAME;\n    }}\n}}\n");
        c
    }

    /// The length of a parameter array. ISO C has no empty arrays: a model without
    /// parameters keeps one unused slot.
    fn psize(&self) -> String {
        if self.plan.model.params.is_empty() {
            "1".to_string()
        } else {
            format!("{}_NPARAMS", self.upper)
        }
    }

    fn source(&self) -> String {
        let plan = self.plan;
        let model = &plan.model;
        let (p, up, ty) = (self.prefix, &self.upper, self.ty());
        let psize = self.psize();
        let mut c = String::new();
        let _ = writeln!(
            c,
            "/* @generated by unicycle-codegen from {}. Do not edit. */",
            escape::c_comment(self.source)
        );
        let _ = writeln!(c, "#include \"{p}.h\"\n\n#include <math.h>\n");

        // init: validate in double, compute the constants in double, store as T.
        let _ = writeln!(
            c,
            "int {p}_init({p}_model *m, const double params[{psize}])\n{{"
        );
        let _ = writeln!(c, "    {p}_model r;\n    int i;");
        let _ = writeln!(
            c,
            "    for (i = 0; i < {up}_NPARAMS; ++i) {{\n        if (!isfinite(params[i])) {{\n            return {up}_ERR_PARAM - i;\n        }}\n        r.p[i] = params[i];\n    }}"
        );
        for (i, q) in model.params.iter().enumerate() {
            if q.positive {
                let _ = writeln!(
                    c,
                    "    if (!(params[{i}] > 0.0)) {{\n        return {up}_ERR_PARAM - {i}; /* {} must be positive */\n    }}",
                    q.name
                );
            }
        }
        let dlit = |v: f64| Prec::Double.lit(v);
        let np = model.params.len();
        let total = model.total_mass_index();
        let param = |i: usize| {
            if i < np {
                format!("params[{i}]")
            } else if i == total {
                "mtotal".to_string()
            } else {
                format!("root{}", i - np)
            }
        };
        let spelt = |r: &unicycle_derive::expr::Ast| {
            unicycle_derive::expr::infix(
                r,
                &|n| {
                    format!(
                        "params[{}]",
                        model.params.iter().position(|q| q.name == n).unwrap_or(0)
                    )
                },
                &|f, a| format!("{f}({a})"),
            )
        };
        for (k, r) in model.derived.iter().enumerate() {
            let e = spelt(r);
            let _ = writeln!(
                c,
                "    const double rad{k} = {e};\n    if (!(rad{k} > 0.0)) {{\n        return {up}_ERR_RADICAND;\n    }}\n    const double root{k} = sqrt(rad{k});"
            );
        }
        if plan.uses_total_mass() {
            let _ = writeln!(
                c,
                "    const double mtotal = {};",
                spelt(&model.total_mass())
            );
        }
        let sp = Spelling::formulas(&dlit, &param);
        for (i, k) in plan.consts.polys.iter().enumerate() {
            let _ = writeln!(c, "    r.k[{i}] = ({ty})({});", text::param_poly(k, &sp));
        }
        if plan.consts.polys.is_empty() {
            let _ = writeln!(c, "    r.k[0] = 0;");
        }
        for (j, &row) in plan.hoisted.iter().enumerate() {
            let d = text::param_poly(&plan.pivots[row], &sp);
            let _ = writeln!(
                c,
                "    {{\n        const double d = {d};\n        if (!(d > 0.0 && isfinite(1.0 / d))) {{\n            return {up}_ERR_NOT_POSITIVE_DEFINITE;\n        }}\n        r.inv[{j}] = ({ty})(1.0 / d);\n    }}"
            );
        }
        if plan.hoisted.is_empty() {
            let _ = writeln!(c, "    r.inv[0] = 0;");
        }
        let _ = writeln!(c, "    *m = r;\n    return {up}_OK;\n}}\n");

        let _ = writeln!(
            c,
            "const char *{p}_param_names(int i)\n{{\n    switch (i) {{"
        );
        for (i, q) in model.params.iter().enumerate() {
            let _ = writeln!(c, "    case {i}: return \"{}\";", q.name);
        }
        let _ = writeln!(c, "    default: return 0;\n    }}\n}}\n");
        // Identifiers only (the loader's names and `<joint>_M<axis>`).
        let _ = writeln!(
            c,
            "const char *{p}_reaction_names(int i)\n{{\n    switch (i) {{"
        );
        for (i, r) in plan.reaction_names.iter().enumerate() {
            let _ = writeln!(c, "    case {i}: return \"{r}\";");
        }
        let _ = writeln!(c, "    default: return 0;\n    }}\n}}\n");
        if plan.task_space {
            let _ = writeln!(
                c,
                "const char *{p}_frame_names(int i)\n{{\n    switch (i) {{"
            );
            for (i, r) in plan.frame_names.iter().enumerate() {
                let _ = writeln!(c, "    case {i}: return \"{r}\";");
            }
            let _ = writeln!(c, "    default: return 0;\n    }}\n}}\n");
        }
        let _ = writeln!(c, "void {p}_default_params(double params[{psize}])\n{{");
        for (i, q) in model.params.iter().enumerate() {
            let _ = writeln!(c, "    params[{i}] = {}; /* {} */", dlit(q.value), q.name);
        }
        if model.params.is_empty() {
            let _ = writeln!(c, "    (void)params; /* no parameters */");
        }
        let _ = writeln!(c, "}}\n");

        let mut helpers = plan.constrained;
        let mut pair_helper = true;
        for row in self.rows() {
            // The pair loops' helper before its first user.
            if let Some(pairs) = plan.get(row.id).and_then(|f| f.pairs.as_ref()) {
                if std::mem::take(&mut pair_helper) {
                    c.push_str(&pairs::helpers(p, up, ty, &pairs.coord, &pairs.parent));
                }
            }
            let text = match row.kind {
                Kind::Straight => match plan.get(row.id) {
                    Some(f) => self.straight(row, f),
                    None => String::new(),
                },
                Kind::PerFrame => self.per_frame(row),
                Kind::Pivoted => match plan.get(row.id) {
                    Some(f) => {
                        let mut text = String::new();
                        if f.columns.is_some() {
                            let zero = self.prec.lit(0.0);
                            text.push_str(&columns::helpers(p, up, ty, &zero));
                        }
                        text.push_str(&self.pivoted(row, f));
                        text.push('\n');
                        text
                    }
                    None => String::new(),
                },
                // The solver's static helpers go before their first user.
                Kind::Consistent | Kind::ForwardDynamics if std::mem::take(&mut helpers) => {
                    format!("{}{}", self.constrained_helpers(), self.special(row))
                }
                _ => self.special(row),
            };
            // A large body's parts go before it.
            c.push_str(&std::mem::take(&mut self.parts.borrow_mut().0));
            c.push_str(&text);
        }
        c.push_str(&self.free_functions());
        // The coordinates' sin and cos, before their first user.
        let helpers = trig::helpers(p, self.prec == Prec::Double, &c);
        const MATH: &str = "#include <math.h>\n\n";
        let at = c.find(MATH).map_or(0, |i| i + MATH.len());
        c.insert_str(at, &helpers);
        c
    }

    /// Forward dynamics or `consistent`.
    fn special(&self, row: &Row) -> String {
        match (row.kind, self.plan.constrained) {
            (Kind::Consistent | Kind::ConstraintForces, _) | (_, true) => self.constrained(row),
            _ => self.forward_dynamics(row),
        }
    }

    /// The input checks that open `forward_dynamics`.
    fn finite_inputs(&self) -> String {
        let up = &self.upper;
        let mut c = String::new();
        let _ = writeln!(c, "    int i;");
        if self.free() {
            let _ = writeln!(
                c,
                "    for (i = 0; i < {up}_NQ; ++i) {{\n        if (!isfinite(q[i])) {{\n            return {up}_ERR_NON_FINITE;\n        }}\n    }}\n    for (i = 0; i < {up}_DOF; ++i) {{\n        if (!isfinite(u[i])) {{\n            return {up}_ERR_NON_FINITE;\n        }}\n    }}"
            );
            let _ = writeln!(
                c,
                "    for (i = 0; i < {up}_INPUTS; ++i) {{\n        if (!isfinite(tau[i])) {{\n            return {up}_ERR_NON_FINITE;\n        }}\n    }}"
            );
            c.push_str(&self.unit_check());
            return c;
        }
        let _ = writeln!(
            c,
            "    for (i = 0; i < {up}_DOF; ++i) {{\n        if (!isfinite(q[i]) || !isfinite(u[i])) {{\n            return {up}_ERR_NON_FINITE;\n        }}\n    }}"
        );
        let _ = writeln!(
            c,
            "    for (i = 0; i < {up}_INPUTS; ++i) {{\n        if (!isfinite(tau[i])) {{\n            return {up}_ERR_NON_FINITE;\n        }}\n    }}"
        );
        c
    }

    /// `forward_dynamics` by the articulated-body algorithm: a [`Kind::Pivoted`] body.
    fn recursive_forward_dynamics(&self, row: &Row, f: &Function) -> String {
        self.pivoted(row, f)
    }

    /// The end of a forward dynamics: a non-finite output is `ERR_NOT_POSITIVE_DEFINITE`
    /// (a pivot so small that its reciprocal overflowed), else `out` is written.
    fn finite_outputs(&self, outs: &[String]) -> String {
        let up = &self.upper;
        let finite: Vec<String> = outs.iter().map(|x| format!("isfinite({x})")).collect();
        let mut c = format!(
            "    if (!({})) {{\n        return {up}_ERR_NOT_POSITIVE_DEFINITE;\n    }}\n",
            finite.join(" && ")
        );
        for (i, x) in outs.iter().enumerate() {
            let _ = writeln!(c, "    out[{i}] = {x};");
        }
        let _ = writeln!(c, "    return {up}_OK;\n}}");
        c
    }

    fn forward_dynamics(&self, row: &Row) -> String {
        let plan = self.plan;
        let (up, ty) = (&self.upper, self.ty());
        let n = plan.n;
        if let Some(f) = plan.get(RowId::ForwardDynamics) {
            return self.recursive_forward_dynamics(row, f);
        }
        let Some(f) = plan.get(RowId::MassAndRhs) else {
            return String::new();
        };
        let mut c = String::new();
        let _ = writeln!(c, "{}\n{{", self.signature(row));
        if plan.hoisted.is_empty() && f.consts.is_empty() {
            c.push_str("    (void)m;\n");
        }
        c.push_str(&self.finite_inputs());
        let (stmts, outs) = self.body(f);
        c.push_str(&stmts);
        for &(r, col) in &plan.solve.reads {
            let _ = writeln!(
                c,
                "    const {ty} m{r}_{col} = {};",
                outs[plan.upper_index(r, col)]
            );
        }
        let nu = plan.upper.len();
        for i in 0..n {
            let _ = writeln!(c, "    const {ty} b{i} = {};", outs[nu + i]);
        }
        let lit = self.spelling_lit();
        let hoisted = |row: usize| {
            let j = plan.hoisted.iter().position(|&h| h == row).unwrap_or(0);
            format!("m->inv[{j}]")
        };
        let sp = Spelling::solve(&lit, &hoisted);
        let one = self.prec.lit(1.0);
        let zero = self.prec.lit(0.0);
        for s in &plan.solve.steps {
            match s {
                Step::Let { name, base, minus } => {
                    let e = text::let_rhs(base, minus, &sp);
                    let _ = writeln!(c, "    const {ty} {name} = {e};");
                }
                Step::Pivot { d, inv } => {
                    let _ = writeln!(
                        c,
                        "    if (!({d} > {zero} && isfinite({d}))) {{\n        return {up}_ERR_NOT_POSITIVE_DEFINITE;\n    }}\n    const {ty} {inv} = {one} / {d};"
                    );
                }
            }
        }
        c.push_str(&self.finite_outputs(&plan.solve.outputs));
        c
    }
}
