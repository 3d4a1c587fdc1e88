//! The `unicycle` Python module: a model file, a URDF robot or a bundled model, derived and
//! checked as `unicycle derive` does, evaluated on numpy arrays.
//!
//! - [`load`] derives in-process and evaluates by the generator's tapes (no C compiler
//!   needed); a bundled model runs the runtime's compiled code.
//! - `Model.compile()` builds the generated C once (cached by its hash) for batches.
//! - Every array function takes one state or a batch (a leading axis); batches run without
//!   the GIL.
//!
//! Errors are `unicycle.ModelError` (bad files and arguments, with the tool's file:line
//! messages) and `unicycle.DynamicsError` (a state the dynamics refuse).

mod arrays;
mod backend;
mod model;
mod native;

use pyo3::prelude::*;

pyo3::create_exception!(
    unicycle,
    ModelError,
    pyo3::exceptions::PyValueError,
    "A model file, URDF or argument the tool refuses; the message names the file, line and what is wrong."
);
pyo3::create_exception!(
    unicycle,
    DynamicsError,
    pyo3::exceptions::PyArithmeticError,
    "A state the dynamics refuse (a mass matrix not positive definite, a quaternion not unit, a non-finite value); the message names the state's index in a batch."
);

#[pymodule]
fn unicycle(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("ModelError", m.py().get_type::<ModelError>())?;
    m.add("DynamicsError", m.py().get_type::<DynamicsError>())?;
    m.add_function(wrap_pyfunction!(model::load, m)?)?;
    m.add_function(wrap_pyfunction!(model::bundled, m)?)?;
    m.add_class::<model::Model>()?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
