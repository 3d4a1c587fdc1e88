//! The Rust printer: a [`Plan`] as a module of items built with `quote`, formatted with
//! `prettyplease`.

use std::collections::BTreeSet;
use unicycle_derive::escape;

use proc_macro2::{Literal, TokenStream};
use quote::{format_ident, quote};
use unicycle_derive::ir::{Poly, Var};

use crate::constrained;
use crate::dag::{Id, Node};
use crate::ldlt::{Base, Solve, Step};
use crate::plan::{Function, Plan};
use crate::table::RowId;
use crate::table::{Arg, Kind, Len, Out, Row};
use crate::{Error, Module};

/// The float type printed: the f64 model, or its single-precision twin.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Float {
    F64,
    F32,
}

impl Float {
    fn lit(self, v: f64) -> TokenStream {
        match self {
            Float::F64 => lit(v),
            Float::F32 => {
                let l = Literal::f32_suffixed(v as f32);
                quote!(#l)
            }
        }
    }

    fn ty(self) -> TokenStream {
        match self {
            Float::F64 => quote!(f64),
            Float::F32 => quote!(f32),
        }
    }
}

fn lit(v: f64) -> TokenStream {
    let l = Literal::f64_suffixed(v);
    quote!(#l)
}

fn ident(prefix: &str, i: usize) -> TokenStream {
    let id = format_ident!("{}{}", prefix, i);
    quote!(#id)
}

fn leaf_tokens(n: &Node, fl: Float) -> Option<TokenStream> {
    Some(match *n {
        Node::Lit(bits) => fl.lit(f64::from_bits(bits)),
        Node::Const(i) => {
            let k = format_ident!("k{}", i);
            quote!(k.#k)
        }
        Node::Sin(i) => ident("s", i),
        Node::Cos(i) => ident("c", i),
        Node::Rate(i) => ident("u", i),
        Node::Accel(i) => ident("a", i),
        Node::Input(i) => ident("tau", i),
        Node::Multiplier(i) => ident("lambda", i),
        Node::Coord(i) => ident("q", i),
        _ => return None,
    })
}

/// Functions with more statements than this run in blocks of this many (see [`body_with`]).
const BLOCK: usize = 256;

/// A function's `let`s and one expression per output (zero outputs as literals).
struct Body {
    stmts: TokenStream,
    outputs: Vec<TokenStream>,
}

/// A pivot's reciprocal, its positivity noted for the check at the end (as C's, one branch
/// for the function rather than one per joint).
fn lazy_pivot(a: TokenStream) -> TokenStream {
    quote!(crate::lazy_pivot(#a, &mut pivots))
}

/// The [`Function::pairs`] loops after the straight-line code, whose first outputs are their
/// vectors: the rest (`dq`, `du`, the right-hand sides of columns) into `x_`, the pair terms
/// added by `unicycle_dynamics::pairs`; the outputs after the vectors, as names into `x_`.
fn pairs(
    pairs: &crate::plan::Pairs,
    outputs: &[TokenStream],
    fl: Float,
) -> (TokenStream, Vec<TokenStream>) {
    let (v, rest) = outputs.split_at(pairs.vectors());
    let nn = pairs.n * pairs.n;
    let coord = &pairs.coord;
    let parent = pairs.parent.iter().map(|p| match p {
        Some(x) => quote!(#x),
        None => quote!(crate::pairs::NONE),
    });
    let (n, sign) = (pairs.n, fl.lit(if pairs.negate { -1.0 } else { 1.0 }));
    let stmts = quote! {
        let p_ = [#(#v),*];
        let mut x_ = [#(#rest),*];
        {
            let (dq_, du_) = x_.split_at_mut(#nn);
            crate::pairs::accumulate(&p_, &[#(#coord),*], &[#(#parent),*], #n, #sign, dq_, du_);
        }
    };
    let names = (0..rest.len()).map(|i| quote!(x_[#i])).collect();
    (stmts, names)
}

/// A [`Function::columns`] solve after the straight-line code: the right-hand sides into
/// `x_`, solved in place block by block by `unicycle_dynamics::columns` with the factor the
/// straight-line code took (not where a pivot failed: the check at the end reports it).
fn columns(cols: &crate::plan::Columns, outputs: &[TokenStream]) -> TokenStream {
    let (b, factor) = outputs.split_at(cols.outputs());
    let (l, d) = factor.split_at(cols.lower());
    let n = cols.n;
    let mut at = 0;
    let calls = cols.widths.iter().map(|&w| {
        let (from, to) = (at, at + n * w);
        at = to;
        quote!(crate::columns::solve(&l_, &d_, &mut x_[#from..#to], #n, #w);)
    });
    let calls: Vec<TokenStream> = calls.collect();
    quote! {
        let l_ = [#(#l),*];
        let d_ = [#(#d),*];
        let mut x_ = [#(#b),*];
        if pivots {
            #(#calls)*
        }
    }
}

/// Straight-line code for a planned function.
fn body(f: &Function, plan: &Plan<'_>, fl: Float) -> Body {
    body_with(f, plan, fl, &|a| quote!(crate::constrained::inv(#a)?))
}

/// [`body`] with the expression that takes a reciprocal of `a` (`crate::lazy_pivot` in the
/// articulated-body algorithm, which notes a pivot that is not positive in `pivots` for the
/// one check at the end; the contact geometry's checked `inv` elsewhere).
fn body_with(
    f: &Function,
    plan: &Plan<'_>,
    fl: Float,
    inv: &dyn Fn(TokenStream) -> TokenStream,
) -> Body {
    let (nq, n, n_in) = (plan.nq, plan.n, plan.n_in);
    let dag = &f.dag;
    let args = f.args;
    let tok = |id: Id| leaf_tokens(&dag.nodes[id], fl).unwrap_or_else(|| ident("t", id));
    let mut stmts = TokenStream::new();
    if !f.consts.is_empty() {
        stmts.extend(quote!(let k = &self.k;));
    }
    let pattern = |name: &str, used: &BTreeSet<usize>, len: usize| {
        let pats = (0..len).map(|i| {
            if used.contains(&i) {
                let id = format_ident!("{}{}", name, i);
                quote!(#id)
            } else {
                quote!(_)
            }
        });
        quote!([#(#pats),*])
    };
    let (sin_cos, sin_cos2) = match fl {
        Float::F64 => (quote!(sin_cos), quote!(sin_cos2)),
        Float::F32 => (quote!(sin_cos_f32), quote!(sin_cos2_f32)),
    };
    // Coordinates read: those under sin/cos and those used as values.
    let read: BTreeSet<usize> = f.angles.union(&f.coords).copied().collect();
    if !read.is_empty() {
        let pq = pattern("q", &read, nq);
        stmts.extend(quote!(let #pq = *q;));
    }
    if !f.angles.is_empty() {
        let pair = |i: usize| {
            let s = if f.used_trig.contains(&Node::Sin(i)) {
                ident("s", i)
            } else {
                quote!(_)
            };
            let c = if f.used_trig.contains(&Node::Cos(i)) {
                ident("c", i)
            } else {
                quote!(_)
            };
            quote!((#s, #c))
        };
        // Angles two at a time: the small-angle kernels then run as two-wide vectors.
        let list: Vec<usize> = f.angles.iter().copied().collect();
        for chunk in list.chunks(2) {
            match chunk {
                [a, b] => {
                    let (qa, qb) = (format_ident!("q{}", a), format_ident!("q{}", b));
                    let (pa, pb) = (pair(*a), pair(*b));
                    stmts.extend(quote!(let (#pa, #pb) = crate::trig::#sin_cos2(#qa, #qb);));
                }
                [a] => {
                    let qa = format_ident!("q{}", a);
                    let pa = pair(*a);
                    stmts.extend(quote!(let #pa = crate::trig::#sin_cos(#qa);));
                }
                _ => {}
            }
        }
    }
    if args.u && !f.rates.is_empty() {
        let pu = pattern("u", &f.rates, n);
        stmts.extend(quote!(let #pu = *u;));
    }
    // An argument that these outputs happen not to use (e.g. τ in ∂r/∂q).
    if read.is_empty() {
        stmts.extend(quote!(let _ = q;));
    }
    if args.u && f.rates.is_empty() {
        stmts.extend(quote!(let _ = u;));
    }
    if args.tau && f.inputs.is_empty() {
        stmts.extend(quote!(let _ = tau;));
    }
    if args.a && f.accels.is_empty() {
        stmts.extend(quote!(let _ = udot;));
    }
    if args.a && !f.accels.is_empty() {
        let pa = pattern("a", &f.accels, n);
        stmts.extend(quote!(let #pa = *udot;));
    }
    if args.tau && !f.inputs.is_empty() {
        let pt = pattern("tau", &f.inputs, n_in);
        stmts.extend(quote!(let #pt = *tau;));
    }
    if args.lambda && f.multipliers.is_empty() {
        stmts.extend(quote!(let _ = lambda;));
    }
    for &i in &f.multipliers {
        let id = ident("lambda", i);
        stmts.extend(quote!(let #id = lambda[#i];));
    }
    // Each `let` opens a debug-info scope nested in the one before, and LLVM walks that nest
    // recursively: a few thousand `let`s overflow its stack when a user's crate builds this
    // code with debug info (cargo's default dev profile). Long functions therefore run in
    // blocks of at most `BLOCK` statements, each handing on the values used after it
    // (`let (t7, t9) = { let t5 = ..; let t7 = ..; let t9 = ..; (t7, t9) };`): the nest is
    // no deeper than a block plus the blocks before. Declaring the temporaries first and
    // assigning them later does the same for LLVM but not for rustc, whose checks of deferred
    // initialisation grow with temporaries × statements (the 16-link chain's forward and
    // inverse dynamics: 31 s and 4.2 GB to type-check, against 2.7 s and 0.37 GB in blocks;
    // at 32 links rustc ran out of 23 GB).
    let lines: Vec<(Id, TokenStream)> = f
        .live
        .iter()
        .filter_map(|&id| {
            let rhs = match dag.nodes[id] {
                Node::Add(a, b) => {
                    let (a, b) = (tok(a), tok(b));
                    quote!(#a + #b)
                }
                Node::Sub(a, b) => {
                    let (a, b) = (tok(a), tok(b));
                    quote!(#a - #b)
                }
                Node::Mul(a, b) => {
                    let (a, b) = (tok(a), tok(b));
                    quote!(#a * #b)
                }
                Node::Neg(a) => {
                    let a = tok(a);
                    quote!(-#a)
                }
                // Only in functions which return Result (the constraints', the recursion's).
                Node::Inv(a) => inv(tok(a)),
                Node::Sqrt(a) => {
                    let a = tok(a);
                    quote!(crate::constrained::root(#a)?)
                }
                _ => return None,
            };
            Some((id, rhs))
        })
        .collect();
    if lines.len() <= BLOCK {
        for (id, rhs) in &lines {
            let t = format_ident!("t{}", id);
            stmts.extend(quote!(let #t = #rhs;));
        }
    } else {
        // The last block that reads each temporary (an output's: after all).
        let mut last = vec![0usize; dag.nodes.len()];
        for (k, (id, _)) in lines.iter().enumerate() {
            for a in dag.nodes[*id].operands() {
                last[a] = last[a].max(k / BLOCK);
            }
        }
        for r in f.roots.iter().flatten() {
            last[*r] = usize::MAX;
        }
        for (b, block) in lines.chunks(BLOCK).enumerate() {
            let inner = block.iter().map(|(id, rhs)| {
                let t = format_ident!("t{}", id);
                quote!(let #t = #rhs;)
            });
            let out: Vec<_> = block
                .iter()
                .filter(|(id, _)| last[*id] > b)
                .map(|(id, _)| format_ident!("t{}", id))
                .collect();
            stmts.extend(match out.is_empty() {
                true => quote!({ #(#inner)* }),
                false => quote!(let (#(#out,)*) = { #(#inner)* (#(#out,)*) };),
            });
        }
    }
    let outputs = f
        .roots
        .iter()
        .map(|r| r.map_or_else(|| fl.lit(0.0), tok))
        .collect();
    Body { stmts, outputs }
}

/// The LDLᵀ steps as Rust statements ending in `Ok(x)` or `Err(NotPositiveDefinite)`.
fn solve_tokens(s: &Solve, n: usize) -> TokenStream {
    let name = |s: &str| {
        let id = format_ident!("{}", s);
        quote!(#id)
    };
    let mut out = TokenStream::new();
    let rows = (0..n).map(|r| {
        let cols = (0..n).map(|c| {
            if s.reads.contains(&(r, c)) {
                let id = format_ident!("m{}_{}", r, c);
                quote!(#id)
            } else {
                quote!(_)
            }
        });
        quote!([#(#cols),*])
    });
    out.extend(quote!(let [#(#rows),*] = m;));
    let bs = (0..n).map(|i| format_ident!("b{}", i));
    out.extend(quote!(let [#(#bs),*] = rhs;));
    for step in &s.steps {
        match step {
            Step::Let {
                name: target,
                base,
                minus,
            } => {
                let mut expr = match base {
                    Base::Var(v) => name(v),
                    Base::Zero => quote!(0.0),
                    Base::Product(a, b) => {
                        let (a, b) = (name(a), name(b));
                        quote!(#a * #b)
                    }
                    Base::Hoisted(row) => {
                        let k = format_ident!("inv{}", row);
                        quote!(self.k.#k)
                    }
                };
                for (a, b) in minus {
                    let (a, b) = (name(a), name(b));
                    expr = quote!(#expr - #a * #b);
                }
                let t = name(target);
                out.extend(quote!(let #t = #expr;));
            }
            Step::Pivot { d, inv } => {
                let (d, inv) = (name(d), name(inv));
                out.extend(quote! {
                    if !(#d > 0.0 && #d.is_finite()) { return Err(Error::NotPositiveDefinite); }
                    let #inv = 1.0 / #d;
                });
            }
        }
    }
    let outs = s.outputs.iter().map(|x| name(x));
    out.extend(quote! {
        let x = [#(#outs),*];
        if x.iter().all(|v| v.is_finite()) { Ok(x) } else { Err(Error::NotPositiveDefinite) }
    });
    out
}

fn snake(name: &str) -> String {
    name.to_lowercase()
}

/// The Rust module of a model: the f64 `Model` and its single-precision twin `f32::Model`.
/// `runtime`: the path of the runtime crate in the generated code (`None`: the module is
/// compiled inside `unicycle-dynamics`, and refers to it as `crate`).
pub fn module(plan: &Plan<'_>, source: &str, runtime: Option<&str>) -> Result<Module, Error> {
    let n = plan.n;
    let fields = param_fields(plan)?;
    let k_fields: Vec<proc_macro2::Ident> = (0..plan.consts.polys.len())
        .map(|i| format_ident!("k{}", i))
        .collect();
    let inv_fields: Vec<proc_macro2::Ident> = plan
        .hoisted
        .iter()
        .map(|i| format_ident!("inv{}", i))
        .collect();
    let solve = solve_tokens(&plan.solve, n);
    let names = names_items(plan);
    let params = params_items(plan, &fields);
    let model = model_items(plan, &fields, &k_fields, &inv_fields, &solve)?;
    let f32_module = single_module(plan, &k_fields, &inv_fields, &solve)?;
    // The trait needs every function: a module of some functions only has them as methods.
    let dynamics_impl = match plan.selected {
        None => dynamics_impl(plan)?,
        Some(_) => TokenStream::new(),
    };
    let tokens = quote! {
        use crate::Error;

        #names

        #params

        #model

        #dynamics_impl

        #f32_module
    };
    finish(plan, tokens, source, runtime)
}

/// The parameters' field names (snake case, distinct).
fn param_fields(plan: &Plan<'_>) -> Result<Vec<proc_macro2::Ident>, Error> {
    let model = plan.model;
    let field_names: Vec<String> = model.params.iter().map(|p| snake(&p.name)).collect();
    for (i, f) in field_names.iter().enumerate() {
        if field_names[..i].contains(f) {
            return Err(Error::Generate(format!(
                "parameters collide in snake case: '{f}'"
            )));
        }
    }
    let fields: Vec<proc_macro2::Ident> =
        field_names.iter().map(|f| format_ident!("{}", f)).collect();
    Ok(fields)
}

/// `DOF`, `INPUTS` and the names of the coordinates, inputs and reactions.
fn names_items(plan: &Plan<'_>) -> TokenStream {
    let model = plan.model;
    let (n, n_in) = (plan.n, plan.n_in);
    let coord_names: Vec<&str> = model.coords[..n].iter().map(String::as_str).collect();
    let input_names: Vec<&str> = model.inputs.iter().map(String::as_str).collect();
    // From the names: a module of some functions only may lack `reactions` itself.
    let nr = plan.reaction_names.len();
    let reaction_names: Vec<&str> = plan.reaction_names.iter().map(String::as_str).collect();
    let reactions_names_doc = " Names of the reaction force and moment components that \
                               [`Model::reactions`] returns."
        .to_string();
    let frames = match plan.task_space {
        false => quote!(),
        true => {
            let names = &plan.frame_names;
            let nf = names.len();
            quote! {
                /// The output frames' names: the `frame` index of [`Model::frame_placement`],
                /// [`Model::frame_jacobian`] and [`Model::frame_acceleration_bias`].
                pub const FRAME_NAMES: [&str; #nf] = [#(#names),*];
            }
        }
    };
    let coords_doc = format!(
        "Generalized coordinates, in the thesis' equation order: {}.",
        model.coords[..n].join(", ")
    );
    let inputs_doc = format!(
        "Inputs (applied torques), in order: {}.",
        model.inputs.join(", ")
    );
    if !model.free.is_empty() {
        let nq = plan.nq;
        let q_names = model.configuration_names();
        let speed_names = model.speed_names();
        let speed_names = &speed_names[..n];
        let coords_doc = format!(
            " Speeds: {} (a free joint's linear and angular velocity in its body's axes, \
             Pinocchio's layout).",
            speed_names.join(", ")
        );
        let nq_doc = format!(
            " The configuration's length: {} (a free joint's position and unit quaternion \
             `x, y, z, qx, qy, qz, qw`, seven entries for its six speeds).",
            q_names.join(", ")
        );
        return quote! {
        #[doc = #coords_doc]
        pub const DOF: usize = #n;
        #[doc = #nq_doc]
        pub const NQ: usize = #nq;
        #[doc = #inputs_doc]
        pub const INPUTS: usize = #n_in;
        /// The configuration's entries' names, in order.
        pub const COORDINATES: [&str; NQ] = [#(#q_names),*];
        /// The speeds' names, in order.
        pub const SPEEDS: [&str; DOF] = [#(#speed_names),*];
        /// The inputs' names, in order.
        pub const INPUT_NAMES: [&str; INPUTS] = [#(#input_names),*];
        #[doc = #reactions_names_doc]
        pub const REACTIONS: [&str; #nr] = [#(#reaction_names),*];
        #frames
        };
    }
    quote! {
    #[doc = #coords_doc]
    pub const DOF: usize = #n;
    #[doc = #inputs_doc]
    pub const INPUTS: usize = #n_in;
    /// The generalized coordinates' names, in order (as in the model file).
    pub const COORDINATES: [&str; DOF] = [#(#coord_names),*];
    /// The inputs' names, in order.
    pub const INPUT_NAMES: [&str; INPUTS] = [#(#input_names),*];
    #[doc = #reactions_names_doc]
    pub const REACTIONS: [&str; #nr] = [#(#reaction_names),*];
    #frames
    }
}

/// `Params`: a field per parameter, their names, defaults and array forms.
fn params_items(plan: &Plan<'_>, fields: &[proc_macro2::Ident]) -> TokenStream {
    let model = plan.model;
    let np = model.params.len();
    let param_names: Vec<&str> = model.params.iter().map(|p| p.name.as_str()).collect();
    let param_docs: Vec<String> = model
        .params
        .iter()
        // Free text from the model file: one line, Markdown punctuation escaped (no doctest,
        // no HTML, no links; units in brackets stay text).
        .map(|p| format!("`{}`: {}", p.name, escape::rust_doc(&p.doc)))
        .collect();
    let defaults: Vec<TokenStream> = model.params.iter().map(|p| lit(p.value)).collect();
    quote! {
    /// Model parameters: the thesis' symbols in snake case.
    #[derive(Clone, Copy, Debug, PartialEq)]
    pub struct Params {
        #( #[doc = #param_docs] pub #fields: f64, )*
    }

    impl Params {
        /// The thesis symbols of the fields, in model-file order.
        pub const NAMES: [&'static str; #np] = [#(#param_names),*];

        /// The fields in the order of [`Params::NAMES`].
        pub fn to_array(&self) -> [f64; #np] {
            [#(self.#fields),*]
        }

        /// Parameters from values in the order of [`Params::NAMES`].
        pub fn from_array(v: [f64; #np]) -> Params {
            let [#(#fields),*] = v;
            Params { #(#fields),* }
        }
    }

    impl Default for Params {
        /// The defaults of the model file.
        fn default() -> Params {
            Params { #( #fields: #defaults, )* }
        }
    }
    }
}

/// The hoisted constants and `Model`: `new` (checks, square roots, constants, constant
/// pivots), the generated functions as methods.
fn model_items(
    plan: &Plan<'_>,
    fields: &[proc_macro2::Ident],
    k_fields: &[proc_macro2::Ident],
    inv_fields: &[proc_macro2::Ident],
    solve: &TokenStream,
) -> Result<TokenStream, Error> {
    let model = plan.model;
    let n = plan.n;
    let consts = &plan.consts;
    let ops = &plan.ops;
    let with_wheels = match plan.constrained {
        false => "",
        true => {
            " With wheels a subtree's forces include its wheels' contact forces `lambda` \
                  (those of [`Model::constraint_forces`] at the accelerations of \
                  [`Model::forward_dynamics`]; the trait's `reactions` takes the multipliers \
                  of the accelerations it is given); errors at a degenerate contact geometry."
        }
    };
    let reactions_doc = {
        format!(
            "Reaction forces and moments on each joint's child from Newton's and Euler's \
         equations of the subtree it carries, in the order of [`REACTIONS`]: {}. A moment \
         is about the joint's point, along an axis of its frame about which the child cannot \
         turn. The rolling model holds while the normal force is positive and the contact \
         force stays inside the friction cone.{with_wheels}",
            model
                .joints
                .iter()
                .map(|j| {
                    let moments: Vec<String> = ["X", "Y", "Z"]
                        .iter()
                        .map(|a| format!("{}_M{a}", j.name))
                        .filter(|m| plan.reaction_names.contains(m))
                        .collect();
                    format!(
                        "joint `{}` on body `{}` ({}{}), components in frame {}",
                        j.name,
                        model.bodies[j.child].name,
                        j.forces.join(", "),
                        match moments.is_empty() {
                            true => String::new(),
                            false => format!("; moments {}", moments.join(", ")),
                        },
                        model.frames[j.at].name
                    )
                })
                .collect::<Vec<_>>()
                .join("; ")
        )
    };
    let k_values: Vec<TokenStream> = consts
        .polys
        .iter()
        .map(|p| product_sum(p, fields))
        .collect();
    let checks: Vec<TokenStream> = model
        .params
        .iter()
        .zip(fields)
        .map(|(p, f)| {
            let name = &p.name;
            if p.positive {
                quote! {
                    if !p.#f.is_finite() { return Err(Error::InvalidParameter { name: #name, reason: "not finite" }); }
                    if p.#f <= 0.0 { return Err(Error::InvalidParameter { name: #name, reason: "must be positive" }); }
                }
            } else {
                quote! {
                    if !p.#f.is_finite() { return Err(Error::InvalidParameter { name: #name, reason: "not finite" }); }
                }
            }
        })
        .collect();
    let contact_doc = format!(
        "Velocity of the ground contact point ({}), from the rolling constraints.",
        model.coords[n..]
            .iter()
            .map(|c| format!("{c}_dot"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    let ops_doc: Vec<String> = ops.iter().map(|(f, o)| format!("`{f}`: {o}")).collect();
    let ops_doc = format!(
        " Operation counts of the generated functions: {}.",
        ops_doc.join("; ")
    );
    let hoisted = &plan.hoisted;
    // The doc comment sits on the first reciprocal (a doc before no field does not parse).
    let inv_decl = match inv_fields.split_first() {
        None => quote!(),
        Some((first, rest)) => quote! {
            /// Reciprocals of the constant pivots of M (hoisted out of `forward_dynamics`).
            #first: f64,
            #( #rest: f64, )*
        },
    };
    let inv_values: Vec<TokenStream> = hoisted
        .iter()
        .map(|&i| {
            let d = product_sum(&plan.pivots[i], fields);
            quote!(1.0 / (#d))
        })
        .collect();
    // The model's square roots of parameter formulas, computed (and checked) before the
    // constants that use them.
    let roots: Vec<TokenStream> = model
        .derived
        .iter()
        .enumerate()
        .map(|(k, r)| {
            let text = unicycle_derive::expr::infix(
                r,
                &|n| format!("p.{}", snake(n)),
                &|f, a| format!("crate::trig::{f}({a})"),
            );
            let e: TokenStream = text.parse().map_err(|e| Error::Generate(format!("radicand {text}: {e}")))?;
            let (rad, root) = (format_ident!("rad{}", k), format_ident!("root{}", k));
            let name = unicycle_derive::model::root_name(r);
            Ok(quote! {
                let #rad = #e;
                if !(#rad > 0.0 && #rad.is_finite()) { return Err(Error::InvalidParameter { name: #name, reason: "the square root's argument must be positive" }); }
                let #root = crate::trig::sqrt(#rad);
            })
        })
        .collect::<Result<_, Error>>()?;
    // The reciprocal of the total mass (the centre of mass's), where a constant uses it.
    let mut roots = roots;
    if plan.uses_total_mass() {
        let text = unicycle_derive::expr::infix(
            &model.total_mass(),
            &|n| format!("p.{}", snake(n)),
            &|f, a| format!("crate::trig::{f}({a})"),
        );
        let e: TokenStream = text
            .parse()
            .map_err(|e| Error::Generate(format!("total mass {text}: {e}")))?;
        roots.push(quote!(let mtotal = #e;));
    }
    let docs = Docs {
        contact: contact_doc,
        reactions: reactions_doc,
    };
    let methods = methods(plan, Float::F64, solve, &docs)?;
    let dependent = if plan.constrained {
        let (dep, speeds) = (&model.dependent, &model.dependent_speeds);
        let (nh, m) = (dep.len(), speeds.len());
        quote! {
            /// Coordinates fixed by the wheels' holonomic constraints (solved numerically).
            pub const DEPENDENT: [usize; #nh] = [#(#dep),*];
            /// Speeds fixed by the wheels' velocity constraints.
            pub const DEPENDENT_SPEEDS: [usize; #m] = [#(#speeds),*];
        }
    } else {
        quote!()
    };
    Ok(quote! {
    /// Parameter-only subexpressions, computed once in [`Model::new`].
    #[derive(Clone, Copy, Debug, PartialEq)]
    struct Constants {
        #( #k_fields: f64, )*
        #inv_decl
    }

    #[doc = #ops_doc]
    #[derive(Clone, Copy, Debug, PartialEq)]
    pub struct Model {
        p: Params,
        k: Constants,
    }

    impl Model {
        /// Validates the parameters (finite; masses, inertias and declared-positive ones
        /// positive) and hoists the constants.
        pub fn new(p: Params) -> Result<Model, Error> {
            #(#checks)*
            #(#roots)*
            let k = Constants { #( #k_fields: #k_values, )* #( #inv_fields: #inv_values, )* };
            #( if !(k.#inv_fields > 0.0 && k.#inv_fields.is_finite()) { return Err(Error::NotPositiveDefinite); } )*
            Ok(Model { p, k })
        }

        /// The parameters this model was built with.
        pub fn params(&self) -> &Params {
            &self.p
        }

        #dependent

        #(#methods)*
    }
    })
}

/// The module's text: the runtime path set, parsed (so that what is printed is Rust), printed
/// by prettyplease under its header.
fn finish(
    plan: &Plan<'_>,
    tokens: TokenStream,
    source: &str,
    runtime: Option<&str>,
) -> Result<Module, Error> {
    let model = plan.model;
    let ops = &plan.ops;
    let tokens = match runtime {
        None => tokens,
        Some(path) => {
            let rt: TokenStream = path
                .parse()
                .map_err(|e| Error::Generate(format!("runtime path '{path}': {e}")))?;
            retarget(tokens, &rt)
        }
    };
    let file: syn::File = syn::parse2(tokens.clone()).map_err(|e| {
        if std::env::var_os("UNICYCLE_CODEGEN_DEBUG").is_some() {
            eprintln!("{tokens}");
        }
        Error::Generate(format!(
            "generated code does not parse: {e} (set UNICYCLE_CODEGEN_DEBUG=1 to print it)"
        ))
    })?;
    let source = escape::rust_comment(source);
    let mut code = match runtime {
        None => format!(
            "// @generated by unicycle-codegen from {source}. Do not edit.\n\
             // Regenerate: UNICYCLE_BLESS=1 cargo build -p unicycle-dynamics --features regenerate\n\n"
        ),
        Some(_) => format!(
            "// @generated by unicycle-codegen from {source} (unicycle_codegen::Config). Do not edit.\n\n"
        ),
    };
    code.push_str(&prettyplease::unparse(&file));
    Ok(Module {
        file_name: format!("{}.rs", model.name),
        code,
        ops: ops.clone(),
    })
}
/// Docs that depend on the model.
struct Docs {
    contact: String,
    reactions: String,
}

/// The length of `q`: `NQ` with free joints (a quaternion each), else `DOF`.
fn q_len(plan: &Plan<'_>) -> TokenStream {
    match plan.model.free.is_empty() {
        true => quote!(DOF),
        false => quote!(NQ),
    }
}

/// With free joints, the check that their quaternions are unit (`Error::NotUnit`).
fn unit_check(plan: &Plan<'_>) -> TokenStream {
    let at = plan.quaternions();
    match at.is_empty() {
        true => quote!(),
        false => quote!(crate::check_unit(q, &[#(#at),*])?;),
    }
}

/// An output shape's Rust type.
fn out_type(plan: &Plan<'_>, o: Out, ty: &TokenStream) -> TokenStream {
    let len = |l: Len| match l {
        Len::Dof => quote!(DOF),
        Len::Inputs => quote!(INPUTS),
        Len::Reactions => quote!(REACTIONS.len()),
        other => {
            let k = plan.len(other);
            quote!(#k)
        }
    };
    match o {
        Out::Scalar => quote!(#ty),
        Out::Symmetric => quote!([[#ty; DOF]; DOF]),
        Out::Vector(l) => {
            let l = len(l);
            quote!([#ty; #l])
        }
        Out::Grid(r, c) => {
            let (r, c) = (len(r), len(c));
            quote!([[#ty; #c]; #r])
        }
        Out::Flat(r, c) => {
            let (r, c) = (len(r), len(c));
            quote!([#ty; #r * #c])
        }
    }
}

/// An output's value from its outputs' expressions.
fn out_value(plan: &Plan<'_>, o: Out, outs: &[TokenStream]) -> TokenStream {
    match o {
        Out::Scalar => outs[0].clone(),
        Out::Symmetric => symmetric(plan, outs),
        Out::Vector(_) | Out::Flat(..) => quote!([#(#outs),*]),
        Out::Grid(_, c) => {
            let cols = plan.len(c).max(1);
            let rows = outs.chunks(cols).map(|r| quote!([#(#r),*]));
            quote!([#(#rows),*])
        }
    }
}

/// A row's return type and value from its outputs' expressions (a tuple for several), and
/// how many outputs it has.
fn returned(
    plan: &Plan<'_>,
    row: &Row,
    outputs: &[TokenStream],
    ty: &TokenStream,
) -> (TokenStream, TokenStream, usize) {
    let (mut rets, mut vals) = (Vec::new(), Vec::new());
    let mut at = 0;
    for &o in row.outs {
        let k = plan.size(o);
        rets.push(out_type(plan, o, ty));
        vals.push(out_value(plan, o, &outputs[at..at + k]));
        at += k;
    }
    match (rets.as_slice(), vals.as_slice()) {
        ([r], [v]) => (r.clone(), v.clone(), 1),
        _ => (quote!((#(#rets),*)), quote!((#(#vals),*)), rets.len()),
    }
}

/// The methods of `Model` (or `f32::Model`), one per table row the model has, in table order.
fn methods(
    plan: &Plan<'_>,
    fl: Float,
    solve: &TokenStream,
    docs: &Docs,
) -> Result<Vec<TokenStream>, Error> {
    let ty = fl.ty();
    let mut out = Vec::new();
    for row in plan.rows() {
        if fl == Float::F32 && !row.f32 {
            continue;
        }
        let name = format_ident!("{}", row.name());
        let args = row
            .args
            .iter()
            .map(|a| match a {
                Arg::Q => {
                    let nq = q_len(plan);
                    quote!(q: &[#ty; #nq])
                }
                Arg::U => quote!(u: &[#ty; DOF]),
                Arg::Tau => quote!(tau: &[#ty; INPUTS]),
                Arg::Udot => quote!(udot: &[#ty; DOF]),
                Arg::Lambda => {
                    let m = plan.len(Len::Constraints);
                    quote!(lambda: &[#ty; #m])
                }
                Arg::Frame => quote!(),
            })
            .filter(|t| !t.is_empty());
        // `#[doc]` as `///` writes: one space after the slashes.
        let doc = match row.name() {
            "contact_velocity" => format!(" {}", docs.contact),
            "reactions" => format!(" {}", docs.reactions),
            _ => format!(" {}", row.doc),
        };
        let doc = match plan.note(row.id) {
            Some(note) => format!("{doc} {note}"),
            None => doc,
        };
        let frame_arg = row.has(Arg::Frame).then(|| quote!(frame: usize));
        let args = args.chain(frame_arg);
        let tokens = match row.kind {
            Kind::PerFrame => {
                let fs = plan.frames(row.id);
                let nf = fs.len();
                let unit = unit_check(plan);
                let mut arms = Vec::with_capacity(nf);
                let mut ret = quote!();
                for (k, f) in fs.iter().enumerate() {
                    let Body { stmts, outputs } = body(f, plan, fl);
                    let (r, val, _) = returned(plan, row, &outputs, &ty);
                    ret = r;
                    arms.push(quote!(#k => { #stmts Ok(#val) }));
                }
                // `q` (and `u`) are unread by a frame that does not move.
                quote! {
                    #[doc = #doc]
                    #[inline]
                    #[allow(unused_variables)]
                    pub fn #name(&self, #(#args),*) -> Result<#ret, Error> {
                        #unit
                        match frame {
                            #(#arms)*
                            _ => Err(Error::FrameIndex { index: frame, frames: #nf }),
                        }
                    }
                }
            }
            Kind::Straight => {
                let f = plan.function(row.id)?;
                let Body {
                    mut stmts,
                    mut outputs,
                } = body(f, plan, fl);
                if let Some(p) = &f.pairs {
                    let (more, names) = pairs(p, &outputs, fl);
                    stmts.extend(more);
                    outputs = names;
                }
                let (mut ret, mut val, outs) = returned(plan, row, &outputs, &ty);
                if row.fallible {
                    ret = quote!(Result<#ret, Error>);
                    val = quote!(Ok(#val));
                    if row.has(Arg::Q) {
                        let unit = unit_check(plan);
                        stmts = quote!(#unit #stmts);
                    }
                }
                let inline = if row.always_inline {
                    quote!(#[inline(always)])
                } else {
                    quote!(#[inline])
                };
                let allow = if outs > 2 {
                    quote!(#[allow(clippy::type_complexity)])
                } else {
                    quote!()
                };
                quote! {
                    #[doc = #doc]
                    #inline
                    #allow
                    pub fn #name(&self, #(#args),*) -> #ret {
                        #stmts
                        #val
                    }
                }
            }
            Kind::Pivoted => {
                let f = plan.function(row.id)?;
                let Body {
                    mut stmts,
                    mut outputs,
                } = body_with(f, plan, fl, &lazy_pivot);
                if let Some(p) = &f.pairs {
                    let (more, names) = pairs(p, &outputs, fl);
                    stmts.extend(more);
                    outputs = names;
                }
                let outputs = match &f.columns {
                    Some(cols) => {
                        stmts.extend(columns(cols, &outputs));
                        let x = (0..cols.outputs()).map(|i| quote!(x_[#i]));
                        x.collect()
                    }
                    None => outputs,
                };
                let (ret, val, outs) = returned(plan, row, &outputs, &ty);
                let unit = unit_check(plan);
                let allow = if outs > 2 {
                    quote!(#[allow(clippy::type_complexity)])
                } else {
                    quote!()
                };
                quote! {
                    #[doc = #doc]
                    /// Errors on non-finite input or a pivot that is not positive (a mass matrix
                    /// that is not positive definite).
                    #[inline]
                    #allow
                    pub fn #name(&self, #(#args),*) -> Result<#ret, Error> {
                        crate::check_inputs(q, u, tau)?;
                        #unit
                        #[allow(unused_mut)]
                        let mut pivots = true;
                        #stmts
                        if pivots && [#(#outputs),*].iter().all(|v| v.is_finite()) {
                            Ok(#val)
                        } else {
                            Err(Error::NotPositiveDefinite)
                        }
                    }
                }
            }
            Kind::ForwardDynamics => forward_dynamics(plan, fl, solve),
            Kind::ConstraintForces => {
                let m = plan.len(Len::Constraints);
                let steps =
                    constrained_steps(plan, fl, constrained::steps(row.kind).unwrap_or_default());
                quote! {
                    #[doc = #doc]
                    /// Errors as `forward_dynamics`.
                    #[inline]
                    pub fn constraint_forces(&self, q: &[#ty; DOF], u: &[#ty; DOF], tau: &[#ty; INPUTS]) -> Result<[#ty; #m], Error> {
                        #steps
                    }
                }
            }
            Kind::Consistent if fl == Float::F64 => quote! {
                #[doc = #doc]
                /// Returns the remaining `max |h|`; errors as
                /// `unicycle_dynamics::constrained::consistent`, which it calls.
                pub fn consistent(&self, q: &mut [f64; DOF], u: &mut [f64; DOF]) -> Result<f64, Error> {
                    crate::constrained::consistent(self, q, u)
                }
            },
            Kind::Consistent => quote! {
                #[doc = #doc]
                /// Returns the remaining `max |h|`; errors as
                /// `unicycle_dynamics::constrained::complete`, which it calls.
                pub fn consistent(&self, q: &mut [#ty; DOF], u: &mut [#ty; DOF]) -> Result<f64, Error> {
                    crate::constrained::complete(
                        &super::Model::DEPENDENT,
                        &super::Model::DEPENDENT_SPEEDS,
                        |q, out| {
                            for (o, v) in out.iter_mut().zip(self.holonomic(q)?) {
                                *o = v;
                            }
                            Ok(())
                        },
                        |q, out| {
                            for (o, v) in out.iter_mut().zip(self.holonomic_jacobian(q)?) {
                                *o = v;
                            }
                            Ok(())
                        },
                        |q, out| {
                            for (o, v) in out.iter_mut().zip(self.constraint_matrix(q)?) {
                                *o = v;
                            }
                            Ok(())
                        },
                        q,
                        u,
                    )
                }
            },
        };
        out.push(tokens);
    }
    out.extend(manifold(plan, fl));
    Ok(out)
}

/// With free joints, `integrate` and `difference` on the configuration manifold: each free
/// joint's block by the runtime's exponential map (`crate::lie`, in double precision), the
/// other coordinates `q + u dt` and `q1 − q0`.
fn manifold(plan: &Plan<'_>, fl: Float) -> Option<TokenStream> {
    let model = plan.model;
    if model.free.is_empty() {
        return None;
    }
    let ty = fl.ty();
    let wide = |t: TokenStream| match fl {
        Float::F64 => t,
        Float::F32 => quote!((#t as f64)),
    };
    let narrow = |t: TokenStream| match fl {
        Float::F64 => t,
        Float::F32 => quote!((#t as f32)),
    };
    let (mut step, mut diff) = (Vec::new(), Vec::new());
    for (f, joint) in model.free.iter().enumerate() {
        let (a, b) = (model.pose_q_index(7 * f), joint.coord);
        let x: Vec<TokenStream> = (a..a + 7).map(|i| wide(quote!(q[#i]))).collect();
        let x1: Vec<TokenStream> = (a..a + 7).map(|i| wide(quote!(q1[#i]))).collect();
        let x0: Vec<TokenStream> = (a..a + 7).map(|i| wide(quote!(q0[#i]))).collect();
        let nu: Vec<TokenStream> = (b..b + 6).map(|i| wide(quote!(u[#i]))).collect();
        let (qs, us): (Vec<usize>, Vec<usize>) = ((a..a + 7).collect(), (b..b + 6).collect());
        let (ys, ds): (Vec<TokenStream>, Vec<TokenStream>) = (
            (0..7usize).map(|k| narrow(quote!(y[#k]))).collect(),
            (0..6usize).map(|k| narrow(quote!(d[#k]))).collect(),
        );
        let dt = wide(quote!(dt));
        step.push(quote! {
            let y = crate::lie::integrate(&[#(#x),*], &[#(#nu),*], #dt);
            #( out[#qs] = #ys; )*
        });
        diff.push(quote! {
            let d = crate::lie::difference(&[#(#x0),*], &[#(#x1),*]);
            #( out[#us] = #ds; )*
        });
    }
    for i in (0..model.n()).filter(|&i| model.free_local(i).is_none()) {
        let Some(k) = model.q_index(i) else { continue };
        step.push(quote!(out[#k] = q[#k] + u[#i] * dt;));
        diff.push(quote!(out[#i] = q1[#k] - q0[#k];));
    }
    Some(quote! {
        /// `q` moved by the speeds `u` for a time `dt`: a free joint by the exponential map
        /// of SE(3) (Pinocchio's `integrate`; its quaternion stays unit), the other
        /// coordinates `q + u dt`.
        pub fn integrate(&self, q: &[#ty; NQ], u: &[#ty; DOF], dt: #ty) -> [#ty; NQ] {
            let _ = self;
            let mut out = *q;
            #(#step)*
            out
        }
        /// The speeds that [`Model::integrate`] moves `q0` to `q1` with in unit time
        /// (Pinocchio's `difference`): a free joint's by the logarithm of SE(3).
        pub fn difference(&self, q0: &[#ty; NQ], q1: &[#ty; NQ]) -> [#ty; DOF] {
            let _ = self;
            let mut out = [0.0; DOF];
            #(#diff)*
            out
        }
    })
}

/// The steps of a constrained function (`crate::constrained`) over the runtime's
/// `unicycle_dynamics::constrained`: the last one gives the function's value.
fn constrained_steps(plan: &Plan<'_>, fl: Float, steps: &[constrained::Step]) -> TokenStream {
    let m = plan.len(Len::Constraints);
    let model = match fl {
        Float::F64 => quote!(Model),
        Float::F32 => quote!(super::Model),
    };
    let spell = |(k, step): (usize, &constrained::Step)| {
        let last = k + 1 == steps.len();
        match step {
            constrained::Step::Finite => quote!(crate::check_inputs(q, u, tau)?;),
            constrained::Step::Terms => {
                quote!(let (m, rhs, a, b) = self.constrained_terms(q, u, tau)?;)
            }
            constrained::Step::OnConstraints => {
                quote!(crate::constrained::on_constraints(&self.holonomic(q)?, &a, u)?;)
            }
            constrained::Step::Eliminate => quote! {
                let mut rows = [[0.0; DOF]; crate::constrained::MAX];
                let mut bias = [0.0; crate::constrained::MAX];
                rows[..#m].copy_from_slice(&a);
                bias[..#m].copy_from_slice(&b);
                let udot = crate::constrained::solve(m, rhs, &rows, &bias, &#model::DEPENDENT_SPEEDS)?;
            },
            constrained::Step::Solve if last => {
                quote!(self
                    .constrained_solve(q, u, tau)
                    .map(|(_, _, _, udot)| udot))
            }
            constrained::Step::Solve => {
                quote!(let (m, rhs, rows, udot) = self.constrained_solve(q, u, tau)?;)
            }
            constrained::Step::Multipliers => quote! {
                let l = crate::constrained::multipliers(&m, &rhs, &rows, #m, &udot)?;
                let mut out = [0.0; #m];
                out.copy_from_slice(&l[..#m]);
                Ok(out)
            },
            // The runtime's `complete` is these two steps, for `consistent` in either precision.
            constrained::Step::Newton | constrained::Step::DependentSpeeds => TokenStream::new(),
        }
    };
    steps.iter().enumerate().map(spell).collect()
}

/// `forward_dynamics`: the unrolled LDLᵀ, or with constraints the runtime's reduced solve.
fn forward_dynamics(plan: &Plan<'_>, fl: Float, solve: &TokenStream) -> TokenStream {
    let ty = fl.ty();
    let (nq, unit) = (q_len(plan), unit_check(plan));
    if plan.constrained {
        let steps = constrained_steps(
            plan,
            fl,
            constrained::steps(Kind::ForwardDynamics).unwrap_or_default(),
        );
        let solve = constrained_steps(plan, fl, constrained::SOLVE);
        return quote! {
            /// The accelerations `u_dot` from `M u_dot + C + G = Q + Aᵀ λ` with the wheels'
            /// constraints `A u_dot + b = 0` (dependent speeds eliminated). Errors on
            /// non-finite input, a mass matrix that is not positive definite or a
            /// degenerate contact geometry, and `Err(OffConstraints)` when `q` and `u` are
            /// off the constraints `h(q) = 0`, `A(q) u = 0` beyond the tolerances of
            /// `unicycle_dynamics::constrained` (complete a state with `consistent`).
            #[inline]
            pub fn forward_dynamics(&self, q: &[#ty; DOF], u: &[#ty; DOF], tau: &[#ty; INPUTS]) -> Result<[#ty; DOF], Error> {
                #steps
            }

            /// The constrained forward dynamics, keeping `M`, `Q − C − G` and `A` (which
            /// `constraint_forces` needs at the same state).
            #[inline(always)]
            #[allow(clippy::type_complexity)]
            fn constrained_solve(&self, q: &[#ty; DOF], u: &[#ty; DOF], tau: &[#ty; INPUTS]) -> Result<([[#ty; DOF]; DOF], [#ty; DOF], [[#ty; DOF]; crate::constrained::MAX], [#ty; DOF]), Error> {
                #solve
                Ok((m, rhs, rows, udot))
            }
        };
    }
    if let Some(f) = plan.get(RowId::ForwardDynamics) {
        let Body { stmts, outputs } = body_with(f, plan, fl, &lazy_pivot);
        let note = plan.note(RowId::ForwardDynamics).unwrap_or_default();
        let doc = format!(
            " The accelerations `u_dot` from `M u_dot + C + G = Q`, by the articulated-body \
             algorithm unrolled for this model. {note} Errors on non-finite input or a joint \
             pivot that is not positive (a mass matrix that is not positive definite)."
        );
        return quote! {
            #[doc = #doc]
            #[inline]
            pub fn forward_dynamics(&self, q: &[#ty; #nq], u: &[#ty; DOF], tau: &[#ty; INPUTS]) -> Result<[#ty; DOF], Error> {
                crate::check_inputs(q, u, tau)?;
                #unit
                #[allow(unused_mut)]
                let mut pivots = true;
                #stmts
                let x = [#(#outputs),*];
                if pivots && x.iter().all(|v| v.is_finite()) { Ok(x) } else { Err(Error::NotPositiveDefinite) }
            }
        };
    }
    let note = match plan.note(RowId::ForwardDynamics) {
        Some(note) => {
            let note = format!(" {note}");
            quote!(#[doc = #note])
        }
        None => quote!(),
    };
    quote! {
        /// The accelerations `u_dot` from `M u_dot + C + G = Q`, by an unrolled LDLᵀ
        /// solve that skips M's structural zeros. Errors on non-finite input or a mass
        /// matrix that is not positive definite.
        #note
        #[inline]
        pub fn forward_dynamics(&self, q: &[#ty; #nq], u: &[#ty; DOF], tau: &[#ty; INPUTS]) -> Result<[#ty; DOF], Error> {
            crate::check_inputs(q, u, tau)?;
            #unit
            let (m, rhs) = self.mass_and_rhs(q, u, tau);
            #solve
        }
    }
}

/// The tokens with every `crate` (the runtime crate, as the bundled models see it) replaced by
/// `rt`, so that the module compiles in a user's crate against `unicycle-dynamics`.
fn retarget(tokens: TokenStream, rt: &TokenStream) -> TokenStream {
    use proc_macro2::{Group, TokenTree};
    tokens
        .into_iter()
        .flat_map(|t| -> Vec<TokenTree> {
            match t {
                TokenTree::Ident(i) if i == "crate" => rt.clone().into_iter().collect(),
                TokenTree::Group(g) => {
                    let mut n = Group::new(g.delimiter(), retarget(g.stream(), rt));
                    n.set_span(g.span());
                    vec![TokenTree::Group(n)]
                }
                other => vec![other],
            }
        })
        .collect()
}

/// `pub mod f32`: the same functions in single precision. The constants are computed in f64
/// by the f64 `Model::new` (which also validates) and rounded once.
fn single_module(
    plan: &Plan<'_>,
    k_fields: &[proc_macro2::Ident],
    inv_fields: &[proc_macro2::Ident],
    solve: &TokenStream,
) -> Result<TokenStream, Error> {
    let ty = Float::F32.ty();
    let docs = Docs {
        contact: "Velocity of the ground contact point.".into(),
        reactions: "The reaction forces and moments of [`super::Model::reactions`].".into(),
    };
    let methods = methods(plan, Float::F32, solve, &docs)?;
    let mut reactions = match plan.get(RowId::Reactions) {
        Some(_) => quote!(, REACTIONS),
        None => quote!(),
    };
    if !plan.model.free.is_empty() {
        reactions.extend(quote!(, NQ));
    }
    Ok(quote! {
        /// The model in single precision (for FPUs without double precision): the same
        /// functions as the f64 [`Model`], with the parameter-only constants
        /// computed in f64 at [`Model::new`] and rounded once.
        pub mod f32 {
            use super::{Params, DOF, INPUTS #reactions};
            use crate::Error;

            #[derive(Clone, Copy, Debug, PartialEq)]
            struct Constants {
                #( #k_fields: #ty, )*
                #( #inv_fields: #ty, )*
            }

            /// The single-precision model.
            #[derive(Clone, Copy, Debug, PartialEq)]
            pub struct Model {
                p: Params,
                k: Constants,
            }

            impl Model {
                /// Validates the parameters as the f64 model does and rounds its constants.
                pub fn new(p: Params) -> Result<Model, Error> {
                    let m = super::Model::new(p)?;
                    let k = Constants { #( #k_fields: m.k.#k_fields as #ty, )* #( #inv_fields: m.k.#inv_fields as #ty, )* };
                    Ok(Model { p, k })
                }

                /// The parameters this model was built with.
                pub fn params(&self) -> &Params {
                    &self.p
                }

                #(#methods)*
            }
        }
    })
}

/// `impl crate::Dynamics for Model`: the model behind the one runtime trait, with what generic
/// code needs to know of it taken from the model file (spin coordinates, the tilt of the
/// ground-contact body, where the contact force is among the reactions).
fn dynamics_impl(plan: &Plan<'_>) -> Result<TokenStream, Error> {
    let model = &plan.model;
    // A rolling model's contact point moves in the ground plane (two contact coordinates); a
    // fixed-base one has none, and its contact velocity is zero.
    let contact_names: Vec<&str> = model.coords[model.n()..]
        .iter()
        .map(String::as_str)
        .collect();
    // The trait's contact velocity has two rates (zero for a fixed base).
    if let k @ (1 | 3..) = plan.len(Len::Contact) {
        return Err(Error::Generate(format!(
            "model '{}': {k} contact coordinates; the runtime has two (a point rolling on the ground) or none (a fixed base)",
            model.name
        )));
    }
    let name = &model.name;
    let np = model.params.len();
    let defaults: Vec<TokenStream> = model.params.iter().map(|p| lit(p.value)).collect();
    let spins = model.spin_coordinates();
    // Only a rolling contact has a contact force that can lift off or slip.
    let ground = model.rolling_ground_joint();
    let tilt = model
        .tilt()
        .map_or_else(|| quote!(None), |q| quote!(Some(#q)));
    let contact_force = match ground {
        Some(g) => {
            let (a, b, c) = (3 * g, 3 * g + 1, 3 * g + 2);
            quote! {
                let mut r = [0.0; REACTIONS.len()];
                crate::Dynamics::reactions(self, q, u, udot, tau, &mut r).ok()?;
                Some([r[#a], r[#b], r[#c]])
            }
        }
        _ => quote! {
            let _ = (q, u, udot, tau);
            None
        },
    };
    // With wheels, the multipliers of the accelerations given: (A Aᵀ) λ = A (M u̇ − r).
    let reactions = match plan.constrained {
        false => quote! {
            for (o, v) in out.iter_mut().zip(Model::reactions(self, q, u, udot, tau)) {
                *o = v;
            }
            Ok(())
        },
        true => {
            let m = plan.len(Len::Constraints);
            quote! {
                let (mass, rhs, a, _) = Model::constrained_terms(self, q, u, tau)?;
                let mut rows = [[0.0; DOF]; crate::constrained::MAX];
                rows[..#m].copy_from_slice(&a);
                let l = crate::constrained::multipliers(&mass, &rhs, &rows, #m, udot)?;
                let mut lambda = [0.0; #m];
                lambda.copy_from_slice(&l[..#m]);
                for (o, v) in out.iter_mut().zip(Model::reactions(self, q, u, udot, tau, &lambda)?) {
                    *o = v;
                }
                Ok(())
            }
        }
    };
    let mut constrained = match plan.constrained {
        false => quote!(),
        true => quote! {
            const DEPENDENT: &'static [usize] = &Model::DEPENDENT;
            const DEPENDENT_SPEEDS: &'static [usize] = &Model::DEPENDENT_SPEEDS;
        },
    };
    if plan.task_space {
        constrained.extend(quote!(
            const FRAME_NAMES: &'static [&'static str] = &FRAME_NAMES;
        ));
    }
    // The table's rows of the trait (`crate::dynamics_trait`).
    let rows = crate::dynamics_trait::impl_methods(plan)?;
    let count = format!("expected {np} values");
    let nq = q_len(plan);
    let quaternions = plan.quaternions();
    let (generics, free) = match plan.model.free.is_empty() {
        true => (quote!(DOF, INPUTS), quote!()),
        false => (
            quote!(DOF, INPUTS, NQ),
            quote! {
                const SPEEDS: &'static [&'static str] = &SPEEDS;
                const QUATERNIONS: &'static [usize] = &[#(#quaternions),*];
                fn integrate(&self, q: &[f64; NQ], u: &[f64; DOF], dt: f64) -> [f64; NQ] {
                    Model::integrate(self, q, u, dt)
                }
                fn difference(&self, q0: &[f64; NQ], q1: &[f64; NQ]) -> [f64; DOF] {
                    Model::difference(self, q0, q1)
                }
            },
        ),
    };
    Ok(quote! {
        impl crate::Dynamics<#generics> for Model {
            const NAME: &'static str = #name;
            const COORDINATES: [&'static str; #nq] = COORDINATES;
            #free
            const INPUT_NAMES: [&'static str; INPUTS] = INPUT_NAMES;
            const PARAMETERS: &'static [&'static str] = &Params::NAMES;
            const DEFAULTS: &'static [f64] = &[#(#defaults),*];
            const REACTIONS: &'static [&'static str] = &REACTIONS;
            const SPIN_COORDINATES: &'static [usize] = &[#(#spins),*];
            const TILT: Option<usize> = #tilt;
            const CONTACT_COORDINATES: &'static [&'static str] = &[#(#contact_names),*];

            fn from_params(values: &[f64]) -> Result<Model, Error> {
                let v: [f64; #np] = values.try_into().map_err(|_| Error::InvalidParameter { name: "parameters", reason: #count })?;
                Model::new(Params::from_array(v))
            }
            fn write_params(&self, out: &mut [f64]) {
                for (o, v) in out.iter_mut().zip(self.p.to_array()) {
                    *o = v;
                }
            }
            fn reactions(&self, q: &[f64; #nq], u: &[f64; DOF], udot: &[f64; DOF], tau: &[f64; INPUTS], out: &mut [f64]) -> Result<(), Error> {
                #reactions
            }
            fn contact_force(&self, q: &[f64; #nq], u: &[f64; DOF], udot: &[f64; DOF], tau: &[f64; INPUTS]) -> Option<[f64; 3]> {
                #contact_force
            }
            #constrained
            #(#rows)*
        }
    })
}

/// The symmetric `[[T; n]; n]` literal from the upper-triangle outputs.
fn symmetric(plan: &Plan<'_>, outs: &[TokenStream]) -> TokenStream {
    let n = plan.n;
    let rows = (0..n).map(|i| {
        let cols = (0..n).map(|j| outs[plan.upper_index(i, j)].clone());
        quote!([#(#cols),*])
    });
    quote!([#(#rows),*])
}

/// A parameter polynomial as `c * p.a * p.b + ... - ...`.
fn product_sum(p: &Poly, fields: &[proc_macro2::Ident]) -> TokenStream {
    let mut out: Option<TokenStream> = None;
    for (m, c) in &p.terms {
        let mag = c.to_f64().abs();
        let mut factors: Vec<TokenStream> = Vec::new();
        if mag != 1.0 || m.is_empty() {
            factors.push(lit(mag));
        }
        for &(v, e) in m {
            let factor = match v {
                Var::Param(i) if i < fields.len() => {
                    let f = &fields[i];
                    quote!(p.#f)
                }
                // A square root of a parameter formula (computed in `Model::new`).
                Var::Param(i) => {
                    let r = format_ident!("root{}", i - fields.len());
                    quote!(#r)
                }
                // Constant angles: their sine and cosine once, in `Model::new`.
                Var::SinP(i) => {
                    let f = &fields[i];
                    quote!(crate::trig::sin_cos(p.#f).0)
                }
                Var::CosP(i) => {
                    let f = &fields[i];
                    quote!(crate::trig::sin_cos(p.#f).1)
                }
                Var::InvP(i) if i < fields.len() => {
                    let f = &fields[i];
                    quote!((1.0 / p.#f))
                }
                // The reciprocal of the total mass (`Model::total_mass_index`).
                Var::InvP(_) => quote!((1.0 / mtotal)),
                _ => continue,
            };
            for _ in 0..e {
                factors.push(factor.clone());
            }
        }
        let mut it = factors.into_iter();
        let first = it.next().unwrap_or_else(|| lit(1.0));
        let term = it.fold(first, |acc, f| quote!(#acc * #f));
        out = Some(match (out, c.num < 0) {
            (None, false) => term,
            (None, true) => quote!(-#term),
            (Some(acc), false) => quote!(#acc + #term),
            (Some(acc), true) => quote!(#acc - #term),
        });
    }
    out.unwrap_or_else(|| lit(0.0))
}
