//! numpy in and out: one state as a 1-D array (or any sequence of numbers), a batch as a 2-D
//! array whose rows are states; results come back with the same leading shape.

use numpy::{AllowTypeChange, PyArray1, PyArrayLikeDyn, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::prelude::*;

use crate::ModelError;

/// An argument's values, row after row, and how many rows (`None`: a single state).
pub struct Rows {
    pub data: Vec<f64>,
    pub batch: Option<usize>,
}

/// Reads `value` as states of `width` entries each; `what` names the argument in errors.
pub fn rows(value: &Bound<'_, PyAny>, width: usize, what: &str) -> PyResult<Rows> {
    let arr: PyArrayLikeDyn<'_, f64, AllowTypeChange> = value
        .extract()
        .map_err(|_| ModelError::new_err(format!("{what}: not an array of numbers")))?;
    let shape = arr.shape().to_vec();
    let view = arr.as_array();
    let data = match view.as_slice() {
        Some(s) => s.to_vec(),
        None => view.iter().copied().collect(),
    };
    match shape.as_slice() {
        [n] if *n == width => Ok(Rows { data, batch: None }),
        [b, n] if *n == width => Ok(Rows {
            data,
            batch: Some(*b),
        }),
        // One number where one is wanted (a single input, say).
        [] if width == 1 => Ok(Rows { data, batch: None }),
        // No inputs: an empty array, or a batch of empty rows.
        [0] if width == 0 => Ok(Rows { data, batch: None }),
        _ => Err(ModelError::new_err(format!(
            "{what}: shape {shape:?}; expected ({width},) or (batch, {width})"
        ))),
    }
}

/// The common batch of several arguments (each `None` or the same size).
pub fn batch_of(args: &[&Rows], what: &str) -> PyResult<Option<usize>> {
    let mut b = None;
    for r in args {
        match (b, r.batch) {
            (_, None) => {}
            (None, Some(n)) => b = Some(n),
            (Some(m), Some(n)) if m == n => {}
            (Some(m), Some(n)) => {
                return Err(ModelError::new_err(format!(
                    "{what}: batches of {m} and {n} states"
                )))
            }
        }
    }
    Ok(b)
}

/// Row `k` of `r` (a single state is every row).
pub fn row(r: &Rows, width: usize, k: usize) -> &[f64] {
    match r.batch {
        None => &r.data[..width],
        Some(_) => &r.data[k * width..(k + 1) * width],
    }
}

/// `data` as an array of shape `(batch, dims...)`, or `(dims...)` for a single state.
pub fn output<'py>(
    py: Python<'py>,
    data: Vec<f64>,
    batch: Option<usize>,
    dims: &[usize],
) -> PyResult<Bound<'py, PyAny>> {
    let mut shape: Vec<usize> = batch.into_iter().collect();
    shape.extend_from_slice(dims);
    let a = PyArray1::from_vec(py, data);
    if shape.len() == 1 {
        return Ok(a.into_any());
    }
    Ok(a.reshape(shape)?.into_any())
}
