//! The C99 printer: a [`Plan`] as `<model>.h` / `<model>.c` (double) and `<model>_f32.h` /
//! `<model>_f32.c` (float, `sinf`/`cosf`; constants computed in double at init). No heap, no
//! globals, only `<math.h>`; clean under `gcc -std=c99 -Wall -Wextra -Werror -pedantic`.

use std::fmt::Write as _;
use unicycle_derive::escape;

use crate::ldlt::Step;
use crate::plan::{Function, Plan};
use crate::text::{self, Spelling};
use crate::Error;

mod constraints;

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

    fn trig(self) -> (&'static str, &'static str) {
        match self {
            Prec::Double => ("sin", "cos"),
            Prec::Float => ("sinf", "cosf"),
        }
    }
}

/// The files of a model: `(file name, contents)`.
pub fn files(plan: &Plan<'_>, source: &str) -> Result<Vec<(String, String)>, Error> {
    let name = &plan.model.name;
    if !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
        return Err(Error(format!("model name '{name}' is not a C identifier")));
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
}

/// One function's signature, for the header and the definition.
struct Sig {
    ret: &'static str,
    name: &'static str,
    args: &'static [&'static str],
    doc: &'static str,
}

const SIGS: [Sig; 7] = [
    Sig {
        ret: "void",
        name: "mass_matrix",
        args: &["q", "out_m"],
        doc: "The mass matrix M(q), row-major @DOF x @DOF.",
    },
    Sig {
        ret: "void",
        name: "coriolis",
        args: &["q", "u", "out"],
        doc: "Coriolis, centrifugal and gyroscopic terms C(q, u).",
    },
    Sig {
        ret: "void",
        name: "gravity",
        args: &["q", "out"],
        doc: "Gravity terms G(q).",
    },
    Sig {
        ret: "void",
        name: "generalized_forces",
        args: &["q", "tau", "out"],
        doc: "Generalized forces Q(q, tau) of the inputs.",
    },
    Sig {
        ret: "T",
        name: "energy",
        args: &["q", "u"],
        doc: "Total energy T + V.",
    },
    Sig {
        ret: "void",
        name: "contact_velocity",
        args: &["q", "u", "out_c"],
        doc: "Velocity of the ground contact point (from the rolling constraints).",
    },
    Sig {
        ret: "int",
        name: "forward_dynamics",
        args: &["q", "u", "tau", "out"],
        doc: "The accelerations u_dot from M u_dot + C + G = Q (unrolled LDL^T). Returns 0, \
              @ERR_NON_FINITE for a NaN or infinite input, @ERR_NOT_POSITIVE_DEFINITE when M is \
              not positive definite; out is written only on success.",
    },
];

impl Unit<'_> {
    fn ty(&self) -> &'static str {
        self.prec.ty()
    }

    fn signature(&self, s: &Sig) -> String {
        let ty = self.ty();
        let (p, up) = (self.prefix, &self.upper);
        let args: Vec<String> = s
            .args
            .iter()
            .map(|a| match *a {
                "q" => format!("const {ty} q[{up}_DOF]"),
                "u" => format!("const {ty} u[{up}_DOF]"),
                // A model without inputs takes a pointer (ISO C has no zero-size arrays).
                "tau" if self.plan.n_in == 0 => format!("const {ty} *tau"),
                "tau" => format!("const {ty} tau[{up}_INPUTS]"),
                "out_m" => format!("{ty} out[{up}_DOF * {up}_DOF]"),
                "out_c" => format!("{ty} out[{up}_NCONTACT]"),
                // A grounded wheel fixes no coordinate: a pointer, as for tau.
                "out_h" | "out_hj" if self.plan.model.dependent.is_empty() => format!("{ty} *out"),
                "out_h" => format!("{ty} out[{up}_NHOLONOMIC]"),
                "out_hj" => format!("{ty} out[{up}_NHOLONOMIC * {up}_NHOLONOMIC]"),
                "out_a" => format!("{ty} out[{up}_NCONSTRAINTS * {up}_DOF]"),
                "out_b" => format!("{ty} out[{up}_NCONSTRAINTS]"),
                "q_mut" => format!("{ty} q[{up}_DOF]"),
                "u_mut" => format!("{ty} u[{up}_DOF]"),
                _ => format!("{ty} out[{up}_DOF]"),
            })
            .collect();
        let ret = if s.ret == "T" { ty } else { s.ret };
        format!(
            "{ret} {p}_{}(const {p}_model *m, {})",
            s.name,
            args.join(", ")
        )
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
            model.coords[..plan.n].join(", "),
            model.inputs.join(", ")
        );
        let _ = writeln!(h, "#ifndef {up}_H\n#define {up}_H\n");
        let _ = writeln!(h, "#define {up}_DOF {}", plan.n);
        let _ = writeln!(h, "#define {up}_INPUTS {}", plan.n_in);
        let _ = writeln!(h, "#define {up}_NPARAMS {}", model.params.len());
        let _ = writeln!(h, "#define {up}_NCONTACT {}", plan.contact.roots.len());
        if plan.constraints.is_some() {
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
        let _ = writeln!(h, "#define {up}_ERR_PARAM (-100)\n");
        let _ = writeln!(
            h,
            "/* The model: parameters and their hoisted constants (filled by {p}_init). */"
        );
        let _ = writeln!(h, "typedef struct {{");
        let _ = writeln!(h, "    double p[{up}_NPARAMS];");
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
            "int {p}_init({p}_model *m, const double params[{up}_NPARAMS]);"
        );
        let _ = writeln!(
            h,
            "/* The model file's name of parameter i, or 0 when i is out of range. */"
        );
        let _ = writeln!(h, "const char *{p}_param_names(int i);");
        let _ = writeln!(h, "/* The model file's default parameters. */");
        let _ = writeln!(h, "void {p}_default_params(double params[{up}_NPARAMS]);");
        // A fixed base has no contact point: no contact function (and no zero-size array).
        let has = |s: &Sig| s.name != "contact_velocity" || !plan.contact.roots.is_empty();
        for s in SIGS.iter().filter(|s| has(s)) {
            if s.name == "forward_dynamics" && plan.constraints.is_some() {
                continue;
            }
            let doc = s.doc.replace('@', &format!("{up}_"));
            let _ = writeln!(h, "/* {doc} */\n{};", self.signature(s));
        }
        if plan.constraints.is_some() {
            h.push_str(&self.constrained_declarations());
        }
        let _ = writeln!(h, "\n#endif");
        h
    }

    fn spelling_lit(&self) -> impl Fn(f64) -> String + '_ {
        move |v| self.prec.lit(v)
    }

    /// Statements and outputs of a planned function.
    fn body(&self, f: &Function) -> (String, Vec<String>) {
        self.body_with(f, None)
    }

    /// The same with a guard on each division and square root (the constraint functions').
    fn body_with(&self, f: &Function, guard: Option<&text::Guard>) -> (String, Vec<String>) {
        let ty = self.ty();
        let lit = self.spelling_lit();
        let konst = |i: usize| format!("k[{i}]");
        let sp = Spelling::body(&lit, &konst);
        let (sin, cos) = self.prec.trig();
        let assign = |t: &str, e: &str| format!("    const {ty} {t} = {e};");
        let element = |a: &str, i: usize| format!("{a}[{i}]");
        let st = text::Statements {
            assign: &assign,
            element: &element,
            sin,
            cos,
            guard,
        };
        let (body, outs) = text::body(f, &sp, &st);
        let mut s = String::new();
        if !f.consts.is_empty() {
            let _ = writeln!(s, "    const {ty} *k = m->k;");
        }
        s.push_str(&body);
        (s, outs)
    }

    /// `(void)x;` for the arguments a body does not read.
    fn unused(&self, f: &Function, uses_m: bool, sig: &Sig) -> String {
        let mut s = String::new();
        let used = |a: &str| match a {
            "q" => !f.angles.is_empty() || !f.coords.is_empty(),
            "u" => !f.rates.is_empty(),
            "tau" => !f.inputs.is_empty(),
            _ => true,
        };
        if !uses_m && f.consts.is_empty() {
            s.push_str("    (void)m;\n");
        }
        for a in sig.args {
            if !used(a) {
                let _ = writeln!(s, "    (void){a};");
            }
        }
        s
    }

    fn source(&self) -> String {
        let plan = self.plan;
        let model = &plan.model;
        let (p, up, ty) = (self.prefix, &self.upper, self.ty());
        let n = plan.n;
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
            "int {p}_init({p}_model *m, const double params[{up}_NPARAMS])\n{{"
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
        let param = |i: usize| {
            if i < np {
                format!("params[{i}]")
            } else {
                format!("root{}", i - np)
            }
        };
        for (k, r) in model.derived.iter().enumerate() {
            let e = unicycle_derive::expr::infix(
                r,
                &|n| {
                    format!(
                        "params[{}]",
                        model.params.iter().position(|q| q.name == n).unwrap_or(0)
                    )
                },
                &|f, a| format!("{f}({a})"),
            );
            let _ = writeln!(
                c,
                "    const double rad{k} = {e};\n    if (!(rad{k} > 0.0)) {{\n        return {up}_ERR_RADICAND;\n    }}\n    const double root{k} = sqrt(rad{k});"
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
        let _ = writeln!(
            c,
            "void {p}_default_params(double params[{up}_NPARAMS])\n{{"
        );
        for (i, q) in model.params.iter().enumerate() {
            let _ = writeln!(c, "    params[{i}] = {}; /* {} */", dlit(q.value), q.name);
        }
        let _ = writeln!(c, "}}\n");

        let simple: [(&Function, usize); 6] = [
            (&plan.mass, 0),
            (&plan.coriolis, 1),
            (&plan.gravity, 2),
            (&plan.forces, 3),
            (&plan.energy, 4),
            (&plan.contact, 5),
        ];
        for (f, si) in simple {
            let sig = &SIGS[si];
            if sig.name == "contact_velocity" && plan.contact.roots.is_empty() {
                continue;
            }
            let (stmts, outs) = self.body(f);
            let _ = writeln!(c, "{}\n{{", self.signature(sig));
            c.push_str(&self.unused(f, false, sig));
            c.push_str(&stmts);
            if sig.name == "energy" {
                let _ = writeln!(c, "    return {};", outs[0]);
            } else if sig.name == "mass_matrix" {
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
            } else {
                for (i, o) in outs.iter().enumerate() {
                    let _ = writeln!(c, "    out[{i}] = {o};");
                }
            }
            let _ = writeln!(c, "}}\n");
        }
        if plan.constraints.is_some() {
            c.push_str(&self.constrained_functions());
        } else {
            c.push_str(&self.forward_dynamics());
        }
        c
    }

    fn forward_dynamics(&self) -> String {
        let plan = self.plan;
        let (up, ty) = (&self.upper, self.ty());
        let n = plan.n;
        let sig = &SIGS[6];
        let f = &plan.fused;
        let mut c = String::new();
        let _ = writeln!(c, "{}\n{{", self.signature(sig));
        if plan.hoisted.is_empty() && f.consts.is_empty() {
            c.push_str("    (void)m;\n");
        }
        let _ = writeln!(c, "    int i;");
        let _ = writeln!(
            c,
            "    for (i = 0; i < {up}_DOF; ++i) {{\n        if (!isfinite(q[i]) || !isfinite(u[i])) {{\n            return {up}_ERR_NON_FINITE;\n        }}\n    }}"
        );
        let _ = writeln!(
            c,
            "    for (i = 0; i < {up}_INPUTS; ++i) {{\n        if (!isfinite(tau[i])) {{\n            return {up}_ERR_NON_FINITE;\n        }}\n    }}"
        );
        let _ = writeln!(c, "    {{");
        let (stmts, outs) = self.body(f);
        for line in stmts.lines() {
            let _ = writeln!(c, "    {line}");
        }
        for &(r, col) in &plan.solve.reads {
            let _ = writeln!(
                c,
                "        const {ty} m{r}_{col} = {};",
                outs[plan.upper_index(r, col)]
            );
        }
        let nu = plan.upper.len();
        for i in 0..n {
            let _ = writeln!(c, "        const {ty} b{i} = {};", outs[nu + i]);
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
                    let _ = writeln!(c, "        const {ty} {name} = {e};");
                }
                Step::Pivot { d, inv } => {
                    let _ = writeln!(
                        c,
                        "        if (!({d} > {zero} && isfinite({d}))) {{\n            return {up}_ERR_NOT_POSITIVE_DEFINITE;\n        }}\n        const {ty} {inv} = {one} / {d};"
                    );
                }
            }
        }
        let outs = &plan.solve.outputs;
        let finite: Vec<String> = outs.iter().map(|x| format!("isfinite({x})")).collect();
        let _ = writeln!(
            c,
            "        if (!({})) {{\n            return {up}_ERR_NOT_POSITIVE_DEFINITE;\n        }}",
            finite.join(" && ")
        );
        for (i, x) in outs.iter().enumerate() {
            let _ = writeln!(c, "        out[{i}] = {x};");
        }
        let _ = writeln!(c, "    }}\n    return {up}_OK;\n}}");
        c
    }
}
