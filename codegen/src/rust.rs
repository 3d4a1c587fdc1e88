//! The Rust printer: a [`Plan`] as a module of items built with `quote`, formatted with
//! `prettyplease`.

use std::collections::BTreeSet;
use unicycle_derive::escape;

use proc_macro2::{Literal, TokenStream};
use quote::{format_ident, quote};
use unicycle_derive::ir::{Poly, Var};

use crate::dag::{Id, Node};
use crate::ldlt::{Base, Solve, Step};
use crate::plan::{Function, Plan};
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
        Node::Coord(i) => ident("q", i),
        _ => return None,
    })
}

/// Functions with more temporaries than this declare them in one pattern (see [`body`]).
const FLAT_SCOPE_ABOVE: usize = 256;

/// A function's `let`s and one expression per output (zero outputs as literals).
struct Body {
    stmts: TokenStream,
    outputs: Vec<TokenStream>,
}

/// Straight-line code for a planned function.
fn body(f: &Function, n: usize, n_in: usize, fl: Float) -> Body {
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
        let pq = pattern("q", &read, n);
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
    if f.roots.is_empty() {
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
    // Each `let` opens a debug-info scope nested in the one before, and LLVM walks that nest
    // recursively: a few thousand `let`s overflow its stack when a user's crate builds this
    // code with debug info (cargo's default dev profile). Long functions therefore declare
    // their temporaries in one pattern and assign each once: the same machine code optimized
    // (compared), one flat scope in the debugger.
    let temps: Vec<Id> = f
        .live
        .iter()
        .copied()
        .filter(|&id| {
            matches!(
                dag.nodes[id],
                Node::Add(..)
                    | Node::Sub(..)
                    | Node::Mul(..)
                    | Node::Neg(_)
                    | Node::Inv(_)
                    | Node::Sqrt(_)
            )
        })
        .collect();
    let flat = temps.len() > FLAT_SCOPE_ABOVE;
    if flat {
        let names = temps.iter().map(|&id| format_ident!("t{}", id));
        stmts.extend(quote!(let (#(#names),*);));
    }
    for &id in &f.live {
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
            // Only in the constraint functions, which return Result.
            Node::Inv(a) => {
                let a = tok(a);
                quote!(crate::constrained::inv(#a)?)
            }
            Node::Sqrt(a) => {
                let a = tok(a);
                quote!(crate::constrained::root(#a)?)
            }
            _ => continue,
        };
        let t = format_ident!("t{}", id);
        if flat {
            stmts.extend(quote!(#t = #rhs;));
        } else {
            stmts.extend(quote!(let #t = #rhs;));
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
    let model = plan.model;
    let (n, n_in) = (plan.n, plan.n_in);
    let consts = &plan.consts;
    let ops = &plan.ops;

    let field_names: Vec<String> = model.params.iter().map(|p| snake(&p.name)).collect();
    for (i, f) in field_names.iter().enumerate() {
        if field_names[..i].contains(f) {
            return Err(Error(format!("parameters collide in snake case: '{f}'")));
        }
    }
    let fields: Vec<proc_macro2::Ident> =
        field_names.iter().map(|f| format_ident!("{}", f)).collect();

    let matrix = |outs: &[TokenStream]| symmetric(plan, outs);
    let fl = Float::F64;
    let Body {
        stmts: m_stmts,
        outputs: m_out,
    } = body(&plan.mass, n, n_in, fl);
    let m_value = matrix(&m_out);
    let Body {
        stmts: c_stmts,
        outputs: c_out,
    } = body(&plan.coriolis, n, n_in, fl);
    let Body {
        stmts: g_stmts,
        outputs: g_out,
    } = body(&plan.gravity, n, n_in, fl);
    let Body {
        stmts: f_stmts,
        outputs: f_out,
    } = body(&plan.forces, n, n_in, fl);
    let Body {
        stmts: x_stmts,
        outputs: x_out,
    } = body(&plan.fused, n, n_in, fl);
    let nu = plan.upper.len();
    let x_m = matrix(&x_out[..nu]);
    let x_r = &x_out[nu..];
    let Body {
        stmts: e_stmts,
        outputs: e_out,
    } = body(&plan.energy, n, n_in, fl);
    let e_value = &e_out[0];
    let Body {
        stmts: v_stmts,
        outputs: v_out,
    } = body(&plan.contact, n, n_in, fl);
    let Body {
        stmts: r_stmts,
        outputs: r_out,
    } = body(&plan.reactions, n, n_in, fl);
    let grid = |outs: &[TokenStream], rows: usize, cols: usize| {
        let rs = (0..rows).map(|i| {
            let cs = &outs[i * cols..(i + 1) * cols];
            quote!([#(#cs),*])
        });
        quote!([#(#rs),*])
    };
    let Body {
        stmts: j_stmts,
        outputs: j_out,
    } = body(&plan.jac, n, n_in, fl);
    let j_q = grid(&j_out[..n * n], n, n);
    let j_u = grid(&j_out[n * n..2 * n * n], n, n);
    let j_t = grid(&j_out[2 * n * n..], n, n_in);
    let Body {
        stmts: dm_stmts,
        outputs: dm_out,
    } = body(&plan.dm, n, n_in, fl);
    let dm_value = grid(&dm_out, n, n);
    let coord_names: Vec<&str> = model.coords[..n].iter().map(String::as_str).collect();
    let input_names: Vec<&str> = model.inputs.iter().map(String::as_str).collect();
    let nr = plan.reactions.roots.len();
    let reaction_names: Vec<&str> = model
        .joints
        .iter()
        .flat_map(|j| j.forces.iter().map(String::as_str))
        .take(nr)
        .collect();
    let reactions_doc = if plan.constraints.is_some() {
        "Reaction forces: none (a wheel's contact closes a loop, so a joint's subtree \
         also feels that contact's force)."
            .to_string()
    } else {
        format!(
            "Reaction forces from Newton's equations, in the order of [`REACTIONS`]: {}. \
         The rolling model holds while the normal force is positive and the contact force \
         stays inside the friction cone.",
            model
                .joints
                .iter()
                .map(|j| format!(
                    "joint `{}` on body `{}` ({}), components in frame {}",
                    j.name,
                    model.bodies[j.child].name,
                    j.forces.join(", "),
                    model.frames[j.at].name
                ))
                .collect::<Vec<_>>()
                .join("; ")
        )
    };
    let k_fields: Vec<proc_macro2::Ident> = (0..consts.polys.len())
        .map(|i| format_ident!("k{}", i))
        .collect();
    let k_values: Vec<TokenStream> = consts
        .polys
        .iter()
        .map(|p| product_sum(p, &fields))
        .collect();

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
    let checks: Vec<TokenStream> = model
        .params
        .iter()
        .zip(&fields)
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
    let coords_doc = format!(
        "Generalized coordinates, in the thesis' equation order: {}.",
        model.coords[..n].join(", ")
    );
    let inputs_doc = format!(
        "Inputs (applied torques), in order: {}.",
        model.inputs.join(", ")
    );
    let contact_doc = format!(
        "Velocity of the ground contact point ({}), from the rolling constraints.",
        model.coords[n..]
            .iter()
            .map(|c| format!("{c}_dot"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    let nc = plan.contact.roots.len();
    let ops_doc: Vec<String> = ops.iter().map(|(f, o)| format!("`{f}`: {o}")).collect();
    let ops_doc = format!(
        "Operation counts of the generated functions: {}.",
        ops_doc.join("; ")
    );

    let hoisted = &plan.hoisted;
    let solve = solve_tokens(&plan.solve, n);
    let inv_fields: Vec<proc_macro2::Ident> =
        hoisted.iter().map(|i| format_ident!("inv{}", i)).collect();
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
            let d = product_sum(&plan.pivots[i], &fields);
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
            let e: TokenStream = text.parse().map_err(|e| Error(format!("radicand {text}: {e}")))?;
            let (rad, root) = (format_ident!("rad{}", k), format_ident!("root{}", k));
            let name = unicycle_derive::model::root_name(r);
            Ok(quote! {
                let #rad = #e;
                if !(#rad > 0.0 && #rad.is_finite()) { return Err(Error::InvalidParameter { name: #name, reason: "the square root's argument must be positive" }); }
                let #root = crate::trig::sqrt(#rad);
            })
        })
        .collect::<Result<_, Error>>()?;
    // A constrained model has no single-precision twin yet (its solve is f64).
    let f32_module = match plan.constraints {
        None => single_module(plan, &k_fields, &inv_fields, &solve),
        Some(_) => quote!(),
    };
    let dynamics_impl = dynamics_impl(plan)?;
    let (constraint_fns, solve, fd_doc) = match &plan.constraints {
        None => (
            quote!(),
            quote! {
                let (m, rhs) = self.mass_and_rhs(q, u, tau);
                #solve
            },
            quote! {
                /// The accelerations `u_dot` from `M u_dot + C + G = Q`, by an unrolled LDLᵀ
                /// solve that skips M's structural zeros. Errors on non-finite input or a mass
                /// matrix that is not positive definite.
            },
        ),
        Some(c) => {
            let (fns, solve) = constraint_functions(plan, c, fl);
            let doc = quote! {
                /// The accelerations `u_dot` from `M u_dot + C + G = Q + Aᵀ λ` with the wheels'
                /// constraints `A u_dot + b = 0` (dependent speeds eliminated). Errors on
                /// non-finite input, a mass matrix that is not positive definite or a
                /// degenerate contact geometry, and `Err(OffConstraints)` when `q` and `u` are
                /// off the constraints `h(q) = 0`, `A(q) u = 0` beyond the tolerances of
                /// `unicycle_dynamics::constrained` (complete a state with `consistent`).
            };
            (fns, solve, doc)
        }
    };
    let tokens = quote! {
        use crate::Error;

        #[doc = #coords_doc]
        pub const DOF: usize = #n;
        #[doc = #inputs_doc]
        pub const INPUTS: usize = #n_in;
        /// The generalized coordinates' names, in order (as in the model file).
        pub const COORDINATES: [&str; DOF] = [#(#coord_names),*];
        /// The inputs' names, in order.
        pub const INPUT_NAMES: [&str; INPUTS] = [#(#input_names),*];
        /// Names of the reaction force components that [`Model::reactions`] returns.
        pub const REACTIONS: [&str; #nr] = [#(#reaction_names),*];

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

            /// The mass matrix `M(q)`, symmetric positive definite.
            #[inline(always)]
            pub fn mass_matrix(&self, q: &[f64; DOF]) -> [[f64; DOF]; DOF] {
                #m_stmts
                #m_value
            }

            /// Coriolis, centrifugal and gyroscopic terms `C(q, u)`.
            #[inline(always)]
            pub fn coriolis(&self, q: &[f64; DOF], u: &[f64; DOF]) -> [f64; DOF] {
                #c_stmts
                [#(#c_out),*]
            }

            /// Gravity terms `G(q)`.
            #[inline(always)]
            pub fn gravity(&self, q: &[f64; DOF]) -> [f64; DOF] {
                #g_stmts
                [#(#g_out),*]
            }

            /// Generalized forces `Q(q, tau)` of the inputs.
            #[inline(always)]
            pub fn generalized_forces(&self, q: &[f64; DOF], tau: &[f64; INPUTS]) -> [f64; DOF] {
                let _ = q;
                #f_stmts
                [#(#f_out),*]
            }

            /// `M` and `Q - C - G` in one pass, sharing subexpressions.
            #[inline]
            pub fn mass_and_rhs(&self, q: &[f64; DOF], u: &[f64; DOF], tau: &[f64; INPUTS]) -> ([[f64; DOF]; DOF], [f64; DOF]) {
                #x_stmts
                (#x_m, [#(#x_r),*])
            }

            #constraint_fns

            #fd_doc
            #[inline]
            pub fn forward_dynamics(&self, q: &[f64; DOF], u: &[f64; DOF], tau: &[f64; INPUTS]) -> Result<[f64; DOF], Error> {
                crate::check_inputs(q, u, tau)?;
                #solve
            }

            /// Total energy `T + V`.
            #[inline]
            pub fn energy(&self, q: &[f64; DOF], u: &[f64; DOF]) -> f64 {
                #e_stmts
                #e_value
            }

            #[doc = #contact_doc]
            #[inline]
            pub fn contact_velocity(&self, q: &[f64; DOF], u: &[f64; DOF]) -> [f64; #nc] {
                #v_stmts
                [#(#v_out),*]
            }

            /// Exact Jacobians of `r = Q − C − G`: `(∂r_i/∂q_k, ∂r_i/∂u_k, ∂r_i/∂τ_k)`.
            #[inline]
            pub fn rhs_jacobian(&self, q: &[f64; DOF], u: &[f64; DOF], tau: &[f64; INPUTS]) -> ([[f64; DOF]; DOF], [[f64; DOF]; DOF], [[f64; INPUTS]; DOF]) {
                #j_stmts
                (#j_q, #j_u, #j_t)
            }

            /// `D_ik = Σ_j ∂M_ij/∂q_k · u̇_j`: with [`Model::rhs_jacobian`], the linearization
            /// `∂u̇/∂q = M⁻¹ (∂r/∂q − D)`.
            #[inline]
            pub fn mass_matrix_derivative(&self, q: &[f64; DOF], udot: &[f64; DOF]) -> [[f64; DOF]; DOF] {
                #dm_stmts
                #dm_value
            }

            #[doc = #reactions_doc]
            #[inline]
            pub fn reactions(&self, q: &[f64; DOF], u: &[f64; DOF], udot: &[f64; DOF]) -> [f64; REACTIONS.len()] {
                #r_stmts
                [#(#r_out),*]
            }
        }

        #dynamics_impl

        #f32_module
    };
    let tokens = match runtime {
        None => tokens,
        Some(path) => {
            let rt: TokenStream = path
                .parse()
                .map_err(|e| Error(format!("runtime path '{path}': {e}")))?;
            retarget(tokens, &rt)
        }
    };
    let file: syn::File = syn::parse2(tokens.clone()).map_err(|e| {
        if std::env::var_os("UNICYCLE_CODEGEN_DEBUG").is_some() {
            eprintln!("{tokens}");
        }
        Error(format!(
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
) -> TokenStream {
    let (n, n_in) = (plan.n, plan.n_in);
    let fl = Float::F32;
    let ty = fl.ty();
    let b = |f: &Function| body(f, n, n_in, fl);
    let matrix = |outs: &[TokenStream]| symmetric(plan, outs);
    let Body {
        stmts: m_stmts,
        outputs: m_out,
    } = b(&plan.mass);
    let m_value = matrix(&m_out);
    let Body {
        stmts: c_stmts,
        outputs: c_out,
    } = b(&plan.coriolis);
    let Body {
        stmts: g_stmts,
        outputs: g_out,
    } = b(&plan.gravity);
    let Body {
        stmts: f_stmts,
        outputs: f_out,
    } = b(&plan.forces);
    let Body {
        stmts: x_stmts,
        outputs: x_out,
    } = b(&plan.fused);
    let nu = plan.upper.len();
    let x_m = matrix(&x_out[..nu]);
    let x_r = &x_out[nu..];
    let Body {
        stmts: e_stmts,
        outputs: e_out,
    } = b(&plan.energy);
    let e_value = &e_out[0];
    let Body {
        stmts: v_stmts,
        outputs: v_out,
    } = b(&plan.contact);
    let nc = plan.contact.roots.len();
    quote! {
        /// The model in single precision (for FPUs without double precision): the same
        /// functions as the f64 [`Model`], with the parameter-only constants
        /// computed in f64 at [`Model::new`] and rounded once.
        pub mod f32 {
            use super::{Params, DOF, INPUTS};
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

                /// The mass matrix `M(q)`.
                #[inline(always)]
                pub fn mass_matrix(&self, q: &[#ty; DOF]) -> [[#ty; DOF]; DOF] {
                    #m_stmts
                    #m_value
                }

                /// `C(q, u)`.
                #[inline(always)]
                pub fn coriolis(&self, q: &[#ty; DOF], u: &[#ty; DOF]) -> [#ty; DOF] {
                    #c_stmts
                    [#(#c_out),*]
                }

                /// `G(q)`.
                #[inline(always)]
                pub fn gravity(&self, q: &[#ty; DOF]) -> [#ty; DOF] {
                    #g_stmts
                    [#(#g_out),*]
                }

                /// `Q(q, tau)`.
                #[inline(always)]
                pub fn generalized_forces(&self, q: &[#ty; DOF], tau: &[#ty; INPUTS]) -> [#ty; DOF] {
                    let _ = q;
                    #f_stmts
                    [#(#f_out),*]
                }

                /// `M` and `Q - C - G` in one pass.
                #[inline]
                pub fn mass_and_rhs(&self, q: &[#ty; DOF], u: &[#ty; DOF], tau: &[#ty; INPUTS]) -> ([[#ty; DOF]; DOF], [#ty; DOF]) {
                    #x_stmts
                    (#x_m, [#(#x_r),*])
                }

                /// The accelerations, by the same unrolled LDLᵀ as the f64 model.
                #[inline]
                pub fn forward_dynamics(&self, q: &[#ty; DOF], u: &[#ty; DOF], tau: &[#ty; INPUTS]) -> Result<[#ty; DOF], Error> {
                    crate::check_inputs(q, u, tau)?;
                    let (m, rhs) = self.mass_and_rhs(q, u, tau);
                    #solve
                }

                /// Total energy `T + V`.
                #[inline]
                pub fn energy(&self, q: &[#ty; DOF], u: &[#ty; DOF]) -> #ty {
                    #e_stmts
                    #e_value
                }

                /// Velocity of the ground contact point.
                #[inline]
                pub fn contact_velocity(&self, q: &[#ty; DOF], u: &[#ty; DOF]) -> [#ty; #nc] {
                    #v_stmts
                    [#(#v_out),*]
                }
            }
        }
    }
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
    let contact_velocity = match plan.contact.roots.len() {
        2 => quote!(Model::contact_velocity(self, q, u)),
        0 => quote! {
            let _ = (q, u);
            [0.0, 0.0]
        },
        k => {
            return Err(Error(format!(
                "model '{}': {k} contact coordinates; the runtime has two (a point rolling on the ground) or none (a fixed base)",
                model.name
            )))
        }
    };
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
        // With wheels the tree's reactions are not given (the contact closes a loop).
        Some(g) if plan.constraints.is_none() => {
            let (a, b, c) = (3 * g, 3 * g + 1, 3 * g + 2);
            quote! {
                let r = Model::reactions(self, q, u, udot);
                Some([r[#a], r[#b], r[#c]])
            }
        }
        _ => quote! {
            let _ = (q, u, udot);
            None
        },
    };
    let constrained = match &plan.constraints {
        None => quote!(),
        Some(_) => quote! {
            const DEPENDENT: &'static [usize] = &Model::DEPENDENT;
            const DEPENDENT_SPEEDS: &'static [usize] = &Model::DEPENDENT_SPEEDS;
            fn holonomic(&self, q: &[f64; DOF], out: &mut [f64]) -> Result<(), Error> {
                for (o, v) in out.iter_mut().zip(Model::holonomic(self, q)?) {
                    *o = v;
                }
                Ok(())
            }
            fn holonomic_jacobian(&self, q: &[f64; DOF], out: &mut [f64]) -> Result<(), Error> {
                for (o, v) in out.iter_mut().zip(Model::holonomic_jacobian(self, q)?) {
                    *o = v;
                }
                Ok(())
            }
            fn constraint_matrix(&self, q: &[f64; DOF], out: &mut [[f64; DOF]]) -> Result<(), Error> {
                for (o, v) in out.iter_mut().zip(Model::constraint_matrix(self, q)?) {
                    *o = v;
                }
                Ok(())
            }
        },
    };
    let count = format!("expected {np} values");
    Ok(quote! {
        impl crate::Dynamics<DOF, INPUTS> for Model {
            const NAME: &'static str = #name;
            const COORDINATES: [&'static str; DOF] = COORDINATES;
            const INPUTS: [&'static str; INPUTS] = INPUT_NAMES;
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
            fn mass_matrix(&self, q: &[f64; DOF]) -> [[f64; DOF]; DOF] {
                Model::mass_matrix(self, q)
            }
            fn coriolis(&self, q: &[f64; DOF], u: &[f64; DOF]) -> [f64; DOF] {
                Model::coriolis(self, q, u)
            }
            fn gravity(&self, q: &[f64; DOF]) -> [f64; DOF] {
                Model::gravity(self, q)
            }
            fn generalized_forces(&self, q: &[f64; DOF], tau: &[f64; INPUTS]) -> [f64; DOF] {
                Model::generalized_forces(self, q, tau)
            }
            fn forward_dynamics(&self, q: &[f64; DOF], u: &[f64; DOF], tau: &[f64; INPUTS]) -> Result<[f64; DOF], Error> {
                Model::forward_dynamics(self, q, u, tau)
            }
            fn energy(&self, q: &[f64; DOF], u: &[f64; DOF]) -> f64 {
                Model::energy(self, q, u)
            }
            fn contact_velocity(&self, q: &[f64; DOF], u: &[f64; DOF]) -> [f64; 2] {
                #contact_velocity
            }
            fn rhs_jacobian(&self, q: &[f64; DOF], u: &[f64; DOF], tau: &[f64; INPUTS]) -> ([[f64; DOF]; DOF], [[f64; DOF]; DOF], [[f64; INPUTS]; DOF]) {
                Model::rhs_jacobian(self, q, u, tau)
            }
            fn mass_matrix_derivative(&self, q: &[f64; DOF], udot: &[f64; DOF]) -> [[f64; DOF]; DOF] {
                Model::mass_matrix_derivative(self, q, udot)
            }
            fn reactions(&self, q: &[f64; DOF], u: &[f64; DOF], udot: &[f64; DOF], out: &mut [f64]) {
                for (o, v) in out.iter_mut().zip(Model::reactions(self, q, u, udot)) {
                    *o = v;
                }
            }
            fn contact_force(&self, q: &[f64; DOF], u: &[f64; DOF], udot: &[f64; DOF]) -> Option<[f64; 3]> {
                #contact_force
            }
            #constrained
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
                Var::InvP(i) => {
                    let f = &fields[i];
                    quote!((1.0 / p.#f))
                }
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

/// A constrained model's constraint functions and the forward dynamics' solve that uses them.
fn constraint_functions(
    plan: &Plan<'_>,
    c: &crate::plan::Constraints,
    fl: Float,
) -> (TokenStream, TokenStream) {
    let (model, n, n_in) = (plan.model, plan.n, plan.n_in);
    // One holonomic and three velocity constraints per wheel (checked by the loader).
    let (m, nh) = (model.dependent_speeds.len(), model.dependent.len());
    let Body {
        stmts: h_stmts,
        outputs: h_out,
    } = body(&c.holonomic, n, n_in, fl);
    let Body {
        stmts: hj_stmts,
        outputs: hj_out,
    } = body(&c.holonomic_jacobian, n, n_in, fl);
    let Body {
        stmts: a_stmts,
        outputs: a_out,
    } = body(&c.matrix, n, n_in, fl);
    let Body {
        stmts: b_stmts,
        outputs: b_out,
    } = body(&c.bias, n, n_in, fl);
    let Body {
        stmts: x_stmts,
        outputs: x_out,
    } = body(&c.fused, n, n_in, fl);
    let nu = plan.upper.len();
    let x_m = symmetric(plan, &x_out[..nu]);
    let x_r = &x_out[nu..nu + n];
    let x_a = (0..m).map(|i| {
        let cs = &x_out[nu + n + i * n..nu + n + (i + 1) * n];
        quote!([#(#cs),*])
    });
    let x_b = &x_out[nu + n + m * n..];
    let a_rows = (0..m).map(|i| {
        let cs = &a_out[i * n..(i + 1) * n];
        quote!([#(#cs),*])
    });
    let dep = &model.dependent;
    let speeds = &model.dependent_speeds;
    let fns = quote! {
        /// Coordinates fixed by the wheels' holonomic constraints (solved numerically).
        pub const DEPENDENT: [usize; #nh] = [#(#dep),*];
        /// Speeds fixed by the wheels' velocity constraints.
        pub const DEPENDENT_SPEEDS: [usize; #m] = [#(#speeds),*];

        /// The wheels' heights `h(q)` at their contact points: zero on the constraint manifold.
        #[inline]
        pub fn holonomic(&self, q: &[f64; DOF]) -> Result<[f64; #nh], Error> {
            #h_stmts
            Ok([#(#h_out),*])
        }

        /// `∂h/∂q` over [`Model::DEPENDENT`], row-major.
        #[inline]
        pub fn holonomic_jacobian(&self, q: &[f64; DOF]) -> Result<[f64; #nh * #nh], Error> {
            #hj_stmts
            Ok([#(#hj_out),*])
        }

        /// `A(q)` of the velocity constraints `A u = 0`: per wheel the velocity of its material
        /// contact point, components in the wheel's frame.
        #[inline]
        pub fn constraint_matrix(&self, q: &[f64; DOF]) -> Result<[[f64; DOF]; #m], Error> {
            #a_stmts
            Ok([#(#a_rows),*])
        }

        /// `b(q, u)` of the differentiated constraints `A u_dot + b = 0`.
        #[inline]
        pub fn constraint_bias(&self, q: &[f64; DOF], u: &[f64; DOF]) -> Result<[f64; #m], Error> {
            #b_stmts
            Ok([#(#b_out),*])
        }

        /// `M`, `Q − C − G`, `A` and `b` in one pass, sharing subexpressions.
        #[inline]
        #[allow(clippy::type_complexity)]
        pub fn constrained_terms(&self, q: &[f64; DOF], u: &[f64; DOF], tau: &[f64; INPUTS]) -> Result<([[f64; DOF]; DOF], [f64; DOF], [[f64; DOF]; #m], [f64; #m]), Error> {
            #x_stmts
            Ok((#x_m, [#(#x_r),*], [#(#x_a),*], [#(#x_b),*]))
        }
    };
    let solve = quote! {
        let (m, rhs, a, b) = self.constrained_terms(q, u, tau)?;
        // Off the constraints the accelerations mean nothing: refuse (documented tolerances).
        crate::constrained::on_constraints(&self.holonomic(q)?, &a, u)?;
        let mut rows = [[0.0; DOF]; crate::constrained::MAX];
        let mut bias = [0.0; crate::constrained::MAX];
        rows[..#m].copy_from_slice(&a);
        bias[..#m].copy_from_slice(&b);
        crate::constrained::solve(m, rhs, &rows, &bias, &Model::DEPENDENT_SPEEDS)
    };
    (fns, solve)
}
