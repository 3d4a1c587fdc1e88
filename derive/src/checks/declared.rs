//! The expanded derivation's checks of what a model file declares, and of the two methods'
//! agreement: each written angular velocity and generalized force against the derived one,
//! reported at the line and column where it is written; Newton–Euler against Lagrange, entry
//! by entry (the first differing row, part and term named).

use crate::equations::{self, Equations};
use crate::error::Error;
use crate::kinematics;
use crate::lagrange;
use crate::model::{self, Model};
use crate::symbolic;
use symbolica::atom::AtomCore;

/// A declared component that differs from the derived value, reported where it is written.
pub(crate) fn mismatch_at(model: &Model, at: Option<&model::Position>, message: String) -> Error {
    match at {
        Some(p) => Error::Model {
            file: model.file.clone(),
            line: p.line,
            column: p.column,
            message,
        },
        None => Error::Mismatch(format!("{}: {message}", model_file(model))),
    }
}

/// Where a body writes `angular_velocity` or `frame_angular_velocity`, every component must be
/// the derived one: the frame's rate `Rᵀ Ṙ`, plus the rotor's spin about its axis.
pub(crate) fn rates(ctx: &symbolic::Ctx<'_>, derived: &[kinematics::Rates]) -> Result<(), Error> {
    let model = ctx.model;
    let names = model.names();
    for (b, d) in model.bodies.iter().zip(derived) {
        for (key, declared, want, how) in [
            (
                "frame_angular_velocity",
                &b.frame_omega,
                &d.frame,
                format!(
                    "the rate of frame '{}' (R^T dR/dt)",
                    model.frames[b.frame].name
                ),
            ),
            (
                "angular_velocity",
                &b.omega,
                &d.omega,
                match &b.spin {
                    Some(s) => format!(
                        "the rate of frame '{}' plus {}_dot about {}",
                        model.frames[b.frame].name,
                        model.coords[s.coord],
                        ["X", "Y", "Z"][s.axis]
                    ),
                    None => format!(
                        "the rate of frame '{}' (R^T dR/dt; declare `spin` for a rotor)",
                        model.frames[b.frame].name
                    ),
                },
            ),
        ] {
            let Some(declared) = declared else { continue };
            for axis in 0..3 {
                let w = ctx.atom(&declared.value[axis])?;
                let diff = ctx.poly(&(&want[axis] - &w).expand())?;
                if !diff.is_zero() {
                    return Err(mismatch_at(
                        model,
                        declared.at.get(axis),
                        format!(
                            "body '{}': {key}[{axis}] does not match the kinematics: {how} gives {}",
                            b.name,
                            ctx.poly(&want[axis])?.display(&names)
                        ),
                    ));
                }
            }
        }
    }
    Ok(())
}

/// Written generalized forces must equal the applied torques' and forces' virtual power.
pub(crate) fn forces(ctx: &symbolic::Ctx<'_>, l: &lagrange::Lagrangian) -> Result<(), Error> {
    let model = ctx.model;
    let Some(declared) = &model.forces else {
        // Not written: they are the virtual power itself.
        return Ok(());
    };
    let names = model.names();
    for j in 0..model.n() {
        let written = ctx.poly(&ctx.atom(&declared.value[j])?)?;
        if written != l.applied[j] {
            return Err(mismatch_at(
                model,
                declared.at.get(j),
                format!(
                    "generalized force for '{}' is declared as {}, but the applied torques and forces give {}",
                    model.coords[j],
                    written.display(&names),
                    l.applied[j].display(&names)
                ),
            ));
        }
    }
    Ok(())
}

/// Newton–Euler and Lagrange must agree exactly, entry by entry; the error names the first
/// differing row, part and term.
pub(crate) fn methods(model: &Model, l: &Equations, ne: &Equations) -> Result<(), Error> {
    if let Some(d) = equations::first_difference(l, ne) {
        return Err(Error::Mismatch(format!(
            "{}: Newton-Euler and Lagrange disagree: {d}",
            model_file(model)
        )));
    }
    Ok(())
}

fn model_file(model: &Model) -> String {
    model.file.display().to_string()
}
