//! Symbolic derivation of the equations of motion of the thesis' unicycle models, and of
//! any mechanism written in the same model language.
//!
//! The pipeline has one folder per stage: the model language (`language/`: [`model`],
//! [`expr`], [`loader`]), kinematics (`kinematics/`: frame products in Symbolica, [`pose`]
//! numerically), the two methods (`methods/`: Lagrange, [`newton_euler`](mod@newton_euler),
//! both on a graph in [`structured`], the wheels' [`constrained`] rows), the checks that they
//! agree (`checks/`: [`identity`]) and the outputs (`outputs/`: the one IR [`lowered`] for code
//! generation, [`docs`], [`latex`], [`output`]), over the algebra both compute in
//! (`algebra/`: backend-neutral polynomials [`ir`], the expression [`graph`]). Symbolica does
//! the algebra on one worker thread at a time (`cas`); nothing of it leaks into the results,
//! and the modules that hold Symbolica values are private, so that no caller can create one
//! on another thread (which would abort a restricted Symbolica).
// Matrix code indexes rows and columns together, as the formulas do.
#![allow(clippy::needless_range_loop)]

// One folder per stage of the pipeline: model language -> kinematics -> methods -> checks ->
// outputs, on the algebra both methods compute in. The modules keep their short paths
// (`unicycle_derive::loader`, `crate::graph`, ...).
mod algebra;
mod checks;
pub mod error;
pub(crate) mod kinematics;
mod language;
mod methods;
mod outputs;

pub(crate) use algebra::{cas, symbolic};
pub use algebra::{dual, graph, ir};
/// Where this user's processes queue for Symbolica (see the README's licence section).
pub use cas::lock_path;
pub use checks::identity;
pub(crate) use checks::sample;
pub use kinematics::pose;
pub use language::{escape, expr, family, loader, model, urdf};
pub(crate) use methods::lagrange;
pub use methods::{constrained, equations, newton_euler, structured};
pub use outputs::{docs, latex, lowered, output};

pub use equations::{Equations, Method};
pub use error::Error;
pub use ir::{Names, Poly, Rational, Values, Var};
pub use lowered::{Lower, Lowered};
pub use model::Model;

/// Everything derived from one model.
#[derive(Clone, Debug)]
pub struct Derivation {
    pub model: Model,
    pub lagrange: Equations,
    /// The same equations by Newton–Euler and the transformations (checked equal).
    pub newton_euler: Equations,
    /// Per joint, the reaction force on its child, components in the joint's frame, in
    /// q, u, u̇ (`model.joints[k].forces` names them).
    pub reactions: Vec<[Poly; 3]>,
    /// The Newton–Euler transformation rows, found from the partial angular velocities.
    pub transformations: Vec<std::collections::BTreeMap<newton_euler::EqKey, Poly>>,
    /// `T + V` in the generalized coordinates and speeds.
    pub energy: Poly,
    /// `d(T + V)/dt`, linear in the accelerations (for the power-balance check).
    pub energy_rate: Poly,
    /// `ẋ, ẏ` of the contact point.
    pub contact_rates: Vec<Poly>,
    /// `ẍ, ÿ` of the contact point (the differentiated constraints).
    pub contact_accels: Vec<Poly>,
}

/// A derivation in the form the model's size calls for.
#[derive(Clone, Debug)]
pub enum Derived {
    /// Expanded canonical polynomials, compared term by term (the thesis' models).
    Expanded(Derivation),
    /// Expression graphs, compared by the exact randomized identity test (large models).
    Structured(structured::Structured),
}

/// Which derivation to run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Form {
    Expanded,
    Structured,
}

/// Up to this many generalized coordinates the expanded form is the default: it is small
/// there and gives canonical text; beyond, its cost grows about 7× per body (the wheel with a
/// two-link chain, 5 coordinates, already takes 0.6 s expanded, 0.01 s structured). The
/// thesis' models ask for it in their files (`derivation = "expanded"`).
pub const EXPANDED_UP_TO: usize = 4;

impl Form {
    /// The model file's `derivation = "expanded" | "structured"`, else by size.
    pub fn for_model(model: &Model) -> Form {
        model.form.unwrap_or(
            if model.n() <= EXPANDED_UP_TO
                && !model.constrained()
                && model.free.is_empty()
                && model.bodies.iter().all(|b| b.world_loads.is_empty())
            {
                Form::Expanded
            } else {
                Form::Structured
            },
        )
    }
}

impl Derived {
    pub fn model(&self) -> &Model {
        match self {
            Derived::Expanded(d) => &d.model,
            Derived::Structured(s) => &s.model,
        }
    }

    /// How the two methods' agreement was decided, for people.
    pub fn verdict(&self) -> String {
        match self {
            Derived::Expanded(_) => {
                "Newton-Euler = Lagrange: exact symbolic difference zero, entry by entry".into()
            }
            Derived::Structured(s) => {
                let mut v = format!("Newton-Euler = Lagrange: {}", s.agreement.describe());
                if let Some(m) = &s.manifold {
                    v.push_str(&format!(
                        "; with the {}",
                        structured::constraints_verdict(s, m)
                    ));
                }
                if let Some(a) = &s.forward_agreement {
                    v.push_str(&format!(
                        "; the articulated-body algorithm's accelerations satisfy M u_dot + C + G \
                         = Q: {}",
                        a.describe()
                    ));
                }
                v
            }
        }
    }

    /// The equations document (Markdown with LaTeX, [`docs`]): the expanded form's canonical
    /// polynomials, or the structured form's entries over shared subexpressions.
    pub fn document(&self) -> String {
        match self {
            Derived::Expanded(d) => docs::document(d),
            Derived::Structured(s) => docs::structured_document(s),
        }
    }

    /// The text files of the derivation (see [`outputs`]).
    pub fn outputs(&self) -> Vec<(&'static str, String)> {
        match self {
            Derived::Expanded(d) => outputs(d),
            Derived::Structured(s) => structured::outputs(s),
        }
    }
}

/// Derives a model in the given form (`None`: [`Form::for_model`]).
pub fn derive_as(model: &Model, form: Option<Form>) -> Result<Derived, Error> {
    match form.unwrap_or_else(|| Form::for_model(model)) {
        Form::Expanded => Ok(Derived::Expanded(derive(model)?)),
        Form::Structured => {
            let mut s = structured::derive(model)?;
            if model.constrained() {
                s.manifold = Some(constrained::check_methods(&s, 1000)?);
            }
            Ok(Derived::Structured(s))
        }
    }
}

/// Derives a model: Lagrange's equations, the energy and the contact rates, after checking
/// the model's declared angular velocities and generalized forces against its kinematics.
pub fn derive(model: &Model) -> Result<Derivation, Error> {
    // The expanded form grows exponentially with a chain's length (about 7.5x per body).
    if model.n() > MAX_EXPANDED {
        return Err(Error::Derivation(format!(
            "{}: {} coordinates: the expanded derivation stops at {MAX_EXPANDED} (its terms grow exponentially); use derivation = \"structured\" (--form structured)",
            model.file.display(),
            model.n()
        )));
    }
    // What only the structured derivation takes.
    if !model.free.is_empty() || model.bodies.iter().any(|b| !b.world_loads.is_empty()) {
        return Err(Error::Derivation(format!(
            "{}: free joints and loads in ground axes derive in structured form (derivation = \"structured\", --form structured)",
            model.file.display()
        )));
    }
    cas::run(|| derive_on_worker(model))?
}

/// A contact coordinate that turns a frame (the heading of a rolling base), if any.
fn turning_contact(model: &Model) -> Option<usize> {
    (0..model.frames.len())
        .flat_map(|f| model.rotations(f))
        .map(|(_, q)| q)
        .find(|&q| q >= model.n())
}

/// The most generalized coordinates the expanded form derives (the six-link chain's nine take
/// seconds).
pub const MAX_EXPANDED: usize = 12;

/// Newton–Euler alone, in either variant (the thesis as printed, for the errata).
pub fn newton_euler(
    model: &Model,
    variant: newton_euler::Variant,
) -> Result<newton_euler::NewtonEuler, Error> {
    cas::run(|| newton_euler::derive(&symbolic::Ctx::new(model), variant))?
}

/// The normal forms of expressions over a model's symbols (to compare with printed results).
pub fn normal_forms(model: &Model, exprs: &[expr::Ast]) -> Result<Vec<Poly>, Error> {
    cas::run(|| {
        let ctx = symbolic::Ctx::new(model);
        exprs.iter().map(|e| ctx.poly(&ctx.atom(e)?)).collect()
    })?
}

fn derive_on_worker(model: &Model) -> Result<Derivation, Error> {
    if model.constrained() {
        return Err(Error::Derivation(format!(
            "{}: [[wheels]] (derived rolling contact) and [[loops]] need the structured derivation",
            model.file.display()
        )));
    }
    // The thesis' Newton–Euler projects Euler's equations on the partial angular velocities:
    // a contact point that a contact coordinate turns (a heading) moves in ways it misses.
    if let Some(c) = turning_contact(model) {
        return Err(Error::Derivation(format!(
            "{}: the contact coordinate '{}' turns a frame: the expanded derivation's Newton-Euler (the thesis' transformations) does not take it; use derivation = \"structured\" (--form structured)",
            model.file.display(),
            model.coords[c]
        )));
    }
    let ctx = symbolic::Ctx::new(model);
    // The written rates and housing directions against the kinematics, before any derivation.
    let derived = kinematics::derived_rates(&ctx, &kinematics::frames(&ctx)?);
    checks::declared::rates(&ctx, &derived)?;
    newton_euler::check_housing(&ctx, &derived)?;
    let l = lagrange::derive(&ctx)?;
    checks::declared::forces(&ctx, &l)?;
    let ne = newton_euler::derive(&ctx, newton_euler::Variant::Gyrostat)?;
    checks::declared::methods(model, &l.equations, &ne.equations)?;
    Ok(Derivation {
        model: model.clone(),
        lagrange: l.equations,
        newton_euler: ne.equations,
        reactions: ne.reactions,
        transformations: ne.found,
        energy: l.energy,
        energy_rate: l.energy_rate,
        contact_rates: l.contact_rates,
        contact_accels: l.contact_accels,
    })
}

/// The canonical text files of a derivation: `(method slug, contents)`. Both start with the
/// same canonical equations (the snapshot tests compare them), then what only that method
/// gives: energy and contact rates, or the reaction forces.
pub fn outputs(d: &Derivation) -> Vec<(&'static str, String)> {
    let names = d.model.names();
    let mut lagrange = format!("# method: lagrange\n{}", d.lagrange.canonical());
    lagrange.push_str(&format!("T+V = {}\n", d.energy.display(&names)));
    for (c, r) in d.model.constraints.iter().zip(&d.contact_rates) {
        lagrange.push_str(&format!(
            "{}_dot = {}\n",
            d.model.coords[c.coord],
            r.display(&names)
        ));
    }
    let mut ne = format!("# method: newton_euler\n{}", d.newton_euler.canonical());
    for (j, f) in d.model.joints.iter().zip(&d.reactions) {
        for (name, p) in j.forces.iter().zip(f) {
            ne.push_str(&format!("{name} = {}\n", p.display(&names)));
        }
    }
    vec![("lagrange", lagrange), ("newton_euler", ne)]
}
