//! The runtime's `Dynamics` trait and each model's impl of it, printed from the table: a row
//! marked `in_trait` becomes a trait method (required when every model has it, with a default
//! when only models with wheels do) and a method of every model's impl that forwards to the
//! generated function. Sizes the trait cannot name (`N`, `I` it can) come back through `out`
//! slices. What is not a row — the names, parameters, the reactions (which, with wheels, first
//! solve for the multipliers) and the contact force — is written here once.

use proc_macro2::TokenStream;
use quote::{format_ident, quote};

use crate::plan::Plan;
use crate::table::{Arg, Len, Out, Row, When, ROWS};
use crate::Error;

/// How a row's method looks in the trait: its argument and return tokens, with `n`, `i` the
/// sizes (`N`, `I` in the trait, `DOF`, `INPUTS` in an impl).
struct Shape {
    args: Vec<TokenStream>,
    arg_names: Vec<proc_macro2::Ident>,
    ret: TokenStream,
    /// The outputs come back through `out` parameters (their names).
    outs: Vec<proc_macro2::Ident>,
}

/// Whether a length is one the trait's type parameters name.
fn named(l: Len) -> bool {
    matches!(
        l,
        Len::Dof | Len::Inputs | Len::Contact | Len::Three | Len::Six
    )
}

fn shape(row: &Row, n: &TokenStream, nq: &TokenStream, i: &TokenStream) -> Result<Shape, Error> {
    let mut args = Vec::new();
    let mut arg_names = Vec::new();
    for a in row.args {
        let (name, ty) = match a {
            Arg::Q => ("q", quote!(&[f64; #nq])),
            Arg::U => ("u", quote!(&[f64; #n])),
            Arg::Tau => ("tau", quote!(&[f64; #i])),
            Arg::Udot => ("udot", quote!(&[f64; #n])),
            Arg::Lambda => ("lambda", quote!(&[f64])),
            Arg::Frame => ("frame", quote!(usize)),
        };
        let id = format_ident!("{name}");
        args.push(quote!(#id: #ty));
        arg_names.push(id);
    }
    let len = |l: Len| match l {
        Len::Dof => n.clone(),
        Len::Inputs => i.clone(),
        Len::Three => quote!(3),
        Len::Six => quote!(6),
        // The contact point's two rates (zero for a fixed base).
        _ => quote!(2),
    };
    let fixed = row.outs.iter().all(|o| match *o {
        Out::Scalar | Out::Symmetric => true,
        Out::Vector(l) => named(l),
        Out::Grid(r, c) | Out::Flat(r, c) => named(r) && named(c),
    });
    // A task-space row the trait's default cannot compute: `None` for a model without
    // them (the per-frame rows' error says so instead: no frame is in range).
    let fallible = |t: TokenStream| match (row.fallible, row.when) {
        (true, _) => quote!(Result<#t, Error>),
        (false, When::TaskSpace | When::Unconstrained | When::Constrained) => quote!(Option<#t>),
        (false, _) => t,
    };
    if fixed {
        let types: Vec<TokenStream> = row
            .outs
            .iter()
            .map(|o| match *o {
                Out::Scalar => quote!(f64),
                Out::Symmetric => quote!([[f64; #n]; #n]),
                Out::Vector(l) => {
                    let l = len(l);
                    quote!([f64; #l])
                }
                Out::Grid(r, c) => {
                    let (r, c) = (len(r), len(c));
                    quote!([[f64; #c]; #r])
                }
                Out::Flat(r, c) => {
                    let (r, c) = (len(r), len(c));
                    quote!([f64; #r * #c])
                }
            })
            .collect();
        let ret = match types.as_slice() {
            [t] => t.clone(),
            _ => quote!((#(#types),*)),
        };
        return Ok(Shape {
            args,
            arg_names,
            ret: fallible(ret),
            outs: Vec::new(),
        });
    }
    let mut outs = Vec::new();
    for (k, o) in row.outs.iter().enumerate() {
        let id = match row.outs.len() {
            1 => format_ident!("out"),
            _ => format_ident!("out{k}"),
        };
        let ty = match *o {
            Out::Vector(_) | Out::Flat(..) => quote!(&mut [f64]),
            Out::Grid(_, Len::Dof) => quote!(&mut [[f64; #n]]),
            _ => {
                return Err(Error::Generate(format!(
                    "table row {}: an output the Dynamics trait cannot pass",
                    row.name()
                )))
            }
        };
        args.push(quote!(#id: #ty));
        outs.push(id);
    }
    Ok(Shape {
        args,
        arg_names,
        ret: fallible(quote!(())),
        outs,
    })
}

/// The rows of the trait, in table order (the first of a name: rows with one name and
/// exclusive models share the method).
fn trait_rows() -> impl Iterator<Item = &'static Row> {
    ROWS.iter().filter(|r| r.in_trait)
}

/// `generated/src/models/dynamics.rs`: the trait.
pub fn source() -> Result<String, Error> {
    let (n, nq, i) = (quote!(N), quote!(NQ), quote!(I));
    let mut methods = Vec::new();
    for row in trait_rows() {
        let s = shape(row, &n, &nq, &i)?;
        let name = format_ident!("{}", row.name());
        let fname = row.name();
        let doc = format!(" {}", row.doc);
        let Shape {
            args,
            arg_names,
            ret,
            outs,
        } = s;
        // A row only some models have: a default for the others, saying which.
        let absent = match (row.when, row.fallible) {
            (When::Always, _) => None,
            (When::TaskSpace, _) if row.has(Arg::Frame) => Some((
                "Models with contact coordinates: none.",
                quote!(Err(Error::FrameIndex {
                    index: frame,
                    frames: 0
                })),
            )),
            (When::TaskSpace, _) => Some(("Models with contact coordinates: none.", quote!(None))),
            (When::Unconstrained, true) => Some((
                "Models with wheels: none.",
                quote!(Err(Error::Unavailable { function: #fname })),
            )),
            (When::Unconstrained, false) => Some(("Models with wheels: none.", quote!(None))),
            (When::Constrained, true) => Some(("Models without wheels: nothing.", quote!(Ok(())))),
            (When::Constrained, false) => Some(("Models without wheels: nothing.", quote!(None))),
        };
        // An `Option` of several arrays is a complex type too.
        let allow = match row.outs.len() > 2 || row.when == When::Unconstrained {
            true => quote!(#[allow(clippy::type_complexity)]),
            false => quote!(),
        };
        methods.push(match absent {
            Some((who, value)) => {
                let who = format!(" ({who})");
                quote! {
                    #[doc = #doc]
                    #[doc = #who]
                    #allow
                    fn #name(&self, #(#args),*) -> #ret {
                        let _ = (#(#arg_names,)* #(#outs),*);
                        #value
                    }
                }
            }
            None => quote! {
                #[doc = #doc]
                #allow
                fn #name(&self, #(#args),*) -> #ret;
            },
        });
    }
    let tokens = quote! {
        use crate::Error;

        /// A generated model: `M(q) u̇ + C(q, u) + G(q) = Q(q, τ)` with rolling contact.
        ///
        /// `NQ` is the length of `q`: `N` but for a model with free joints, whose position
        /// and unit quaternion take seven entries for their six speeds (Pinocchio's layout).
        pub trait Dynamics<const N: usize, const I: usize, const NQ: usize = N>: Sized {
            /// The model's name (its file's `name`).
            const NAME: &'static str;
            /// Generalized coordinates (the entries of `q`), in the model file's order.
            const COORDINATES: [&'static str; NQ];
            /// The speeds' names where they are not `<coordinate>_dot` (a free joint's); empty
            /// for a model without free joints.
            const SPEEDS: &'static [&'static str] = &[];
            /// Where each free joint's quaternion `[qx, qy, qz, qw]` stands in `q` (its position
            /// before it; the free joints come first in `q` and in the speeds, six each).
            const QUATERNIONS: &'static [usize] = &[];
            /// The inputs' names (applied torques), in order: as the model module's
            /// `INPUT_NAMES`, whose `INPUTS` is their number.
            const INPUT_NAMES: [&'static str; I];
            /// Parameter names (the model file's), in order.
            const PARAMETERS: &'static [&'static str];
            /// The model file's default parameter values, in the order of [`Dynamics::PARAMETERS`].
            const DEFAULTS: &'static [f64];
            /// Names of the reaction force components of [`Dynamics::reactions`].
            const REACTIONS: &'static [&'static str];
            /// Coordinates that are rotor spin angles (of gyrostat bodies).
            const SPIN_COORDINATES: &'static [usize];
            /// The coordinate that tilts the ground-contact body about its forward (X) axis, if its
            /// frame has one: at ±π/2 a wheel lies flat.
            const TILT: Option<usize>;
            /// The contact coordinates (the ground contact point's position, e.g. `x, y`), integrated
            /// from [`Dynamics::contact_velocity`]; empty for a fixed-base model.
            const CONTACT_COORDINATES: &'static [&'static str];
            /// Coordinates fixed by holonomic constraints (a wheel touching the ground), solved
            /// numerically ([`crate::constrained::consistent`]); empty for most models.
            const DEPENDENT: &'static [usize] = &[];
            /// Speeds fixed by the velocity constraints (`A(q) u = 0`).
            const DEPENDENT_SPEEDS: &'static [usize] = &[];
            /// The output frames of the task-space functions ([`Dynamics::frame_placement`], ...),
            /// by index; empty for a model with contact coordinates.
            const FRAME_NAMES: &'static [&'static str] = &[];

            /// The model with parameters in the order of [`Dynamics::PARAMETERS`] (validated).
            fn from_params(values: &[f64]) -> Result<Self, Error>;
            /// Writes the model's parameter values (in that order) to the front of `out`.
            fn write_params(&self, out: &mut [f64]);
            /// The reaction forces and moments named by [`Dynamics::REACTIONS`], written to the
            /// front of `out` (applied forces may depend on the inputs `tau`; with wheels the
            /// contact forces are the multipliers of the accelerations `udot`). Errors at a
            /// degenerate contact geometry.
            fn reactions(
                &self,
                q: &[f64; NQ],
                u: &[f64; N],
                udot: &[f64; N],
                tau: &[f64; I],
                out: &mut [f64],
            ) -> Result<(), Error>;
            /// The ground contact force (components in the contact joint's frame, e.g. `F_X, F_Y, N`:
            /// the last is the normal force), if the model has a joint to the ground.
            fn contact_force(
                &self,
                q: &[f64; NQ],
                u: &[f64; N],
                udot: &[f64; N],
                tau: &[f64; I],
            ) -> Option<[f64; 3]>;
            /// `q` moved by the speeds `u` for a time `dt`: `q + u dt`, and on a free joint the
            /// exponential map ([`crate::lie::integrate`]), so that its quaternion stays unit.
            fn integrate(&self, q: &[f64; NQ], u: &[f64; N], dt: f64) -> [f64; NQ] {
                core::array::from_fn(|i| q[i] + if i < N { u[i] * dt } else { 0.0 })
            }
            /// The speeds that [`Dynamics::integrate`] moves `q0` to `q1` with in unit time
            /// (`q1 − q0`, on a free joint [`crate::lie::difference`]).
            fn difference(&self, q0: &[f64; NQ], q1: &[f64; NQ]) -> [f64; N] {
                core::array::from_fn(|i| if i < NQ { q1[i] - q0[i] } else { 0.0 })
            }
            #(#methods)*
        }
    };
    let file: syn::File = syn::parse2(tokens)
        .map_err(|e| Error::Generate(format!("the Dynamics trait does not parse: {e}")))?;
    Ok(format!(
        "// @generated by unicycle-codegen from the table of generated functions \
         (codegen/src/table.rs): its rows marked `in_trait` are the methods. Do not edit.\n\n{}",
        prettyplease::unparse(&file)
    ))
}

/// A model's impl methods of the trait's rows (forwarding to its generated functions).
pub fn impl_methods(plan: &Plan<'_>) -> Result<Vec<TokenStream>, Error> {
    let (n, i) = (quote!(DOF), quote!(INPUTS));
    let nq = match plan.model.free.is_empty() {
        true => quote!(DOF),
        false => quote!(NQ),
    };
    let mut out = Vec::new();
    for row in trait_rows().filter(|r| r.applies(plan.constrained, plan.task_space)) {
        let Shape {
            args,
            arg_names,
            ret,
            outs,
        } = shape(row, &n, &nq, &i)?;
        let name = format_ident!("{}", row.name());
        let allow = match row.outs.len() > 2 {
            true => quote!(#[allow(clippy::type_complexity)]),
            false => quote!(),
        };
        let body = if row.outs == [Out::Vector(Len::Contact)] && plan.len(Len::Contact) == 0 {
            // A fixed base: its contact point does not move.
            quote! {
                let _ = (#(#arg_names),*);
                [0.0, 0.0]
            }
        } else if outs.is_empty() && row.when != When::Always && !row.fallible {
            quote!(Some(Model::#name(self, #(#arg_names),*)))
        } else if outs.is_empty() {
            quote!(Model::#name(self, #(#arg_names),*))
        } else {
            let values: Vec<proc_macro2::Ident> =
                (0..outs.len()).map(|k| format_ident!("v{k}")).collect();
            let call = quote!(Model::#name(self, #(#arg_names),*));
            let call = match row.fallible {
                true => quote!(#call?),
                false => call,
            };
            let bind = match values.as_slice() {
                [v] => quote!(let #v = #call;),
                _ => quote!(let (#(#values),*) = #call;),
            };
            let ok = match row.fallible {
                true => quote!(Ok(())),
                false => quote!(()),
            };
            quote! {
                #bind
                #(
                    for (o, v) in #outs.iter_mut().zip(#values) {
                        *o = v;
                    }
                )*
                #ok
            }
        };
        out.push(quote! {
            #allow
            fn #name(&self, #(#args),*) -> #ret {
                #body
            }
        });
    }
    Ok(out)
}
