//! `unicycle.Model`: names, the dynamics on arrays, linearization, simulation with a Python
//! controller, the equations as LaTeX, and `compile()`.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::arrays::{batch_of, output, row, rows, Rows};
use crate::backend::Backend;
use crate::native::{Native, Source};
use crate::{DynamicsError, ModelError};

/// Where a model came from: what `latex()` and `compile()` derive again from.
#[derive(Clone)]
enum Origin {
    /// A model file or URDF, loaded as given.
    File(Arc<unicycle_derive::Model>),
    /// A model of the runtime, by its name.
    Bundled(&'static str),
}

/// The compiled library and this model's struct in it.
#[derive(Clone)]
struct Compiled {
    lib: Arc<Native>,
    instance: Arc<Vec<u64>>,
}

/// A derived model. Arrays in and out; a leading batch axis is vectorised.
#[pyclass(frozen, module = "unicycle")]
pub struct Model {
    backend: Arc<dyn Backend>,
    origin: Origin,
    native: Option<Compiled>,
}

fn model_err(e: impl std::fmt::Display) -> PyErr {
    ModelError::new_err(e.to_string())
}

/// Loads and derives a model: a model file (`.toml`), a URDF robot (`.urdf`), or a bundled
/// model by name (`"unicycle"`, `"whipple"`, ...). `base="free"` floats a URDF robot on a
/// free joint (Pinocchio's free-flyer layout); `frames` picks the task-space output frames.
#[pyfunction]
#[pyo3(signature = (model, base = "fixed", frames = None))]
pub fn load(
    py: Python<'_>,
    model: &str,
    base: &str,
    frames: Option<Vec<String>>,
) -> PyResult<Model> {
    let floating = match base {
        "fixed" => false,
        "free" => true,
        other => {
            return Err(model_err(format!(
                "base = '{other}': choose 'fixed' or 'free'"
            )))
        }
    };
    let path = Path::new(model);
    if !unicycle_cli::run::is_path(model) && !path.exists() {
        if floating || frames.is_some() {
            return Err(model_err(format!(
                "{model}: a bundled model takes no base or frames"
            )));
        }
        return bundled(model);
    }
    let frames = frames.unwrap_or_default();
    let path = path.to_path_buf();
    py.detach(move || derive_file(&path, floating, &frames))
}

/// The model file or URDF at `path`, derived (both methods and their check) and prepared for
/// evaluation by its tapes.
fn derive_file(path: &PathBuf, floating: bool, frames: &[String]) -> PyResult<Model> {
    let meta = std::fs::metadata(path)
        .map_err(|e| model_err(format!("{}: no such model file ({e})", path.display())))?;
    if !meta.is_file() {
        return Err(model_err(format!("{}: not a regular file", path.display())));
    }
    let mut model = match floating {
        true => unicycle_derive::Model::load_floating(path),
        false => unicycle_derive::Model::load(path),
    }
    .map_err(model_err)?;
    if !frames.is_empty() {
        model.frames_out = model
            .frames_named(frames)
            .map_err(|(_, e)| model_err(format!("{}: frames: {e}", path.display())))?;
    }
    let d = unicycle_derive::derive_as(&model, None).map_err(model_err)?;
    let interpreted = unicycle_cli::interpreted::prepare(&d).map_err(model_err)?;
    Ok(Model {
        backend: Arc::new(interpreted),
        origin: Origin::File(Arc::new(model)),
        native: None,
    })
}

/// A model compiled into the runtime (`unicycle`, `whipple`, ...), by name.
#[pyfunction]
pub fn bundled(name: &str) -> PyResult<Model> {
    fn boxed<
        const N: usize,
        const I: usize,
        D: unicycle_dynamics::Dynamics<N, I> + Send + Sync + 'static,
    >() -> Result<Arc<dyn Backend>, String> {
        unicycle_sim::Compiled::<D, N, I>::with_defaults()
            .map(|c| Arc::new(c) as Arc<dyn Backend>)
            .map_err(|e| e.to_string())
    }
    let Some(&known) = unicycle_dynamics::MODELS.iter().find(|m| **m == name) else {
        return Err(model_err(format!(
            "{name}: neither a model file nor a bundled model (bundled: {})",
            unicycle_dynamics::MODELS.join(", ")
        )));
    };
    let backend = unicycle_dynamics::dispatch!(known, boxed())
        .ok_or_else(|| model_err(format!("{name}: not bundled")))?
        .map_err(model_err)?;
    Ok(Model {
        backend,
        origin: Origin::Bundled(known),
        native: None,
    })
}

/// A numpy array's states as the backend wants them, with the batch they share.
struct Call {
    args: Vec<Rows>,
    batch: Option<usize>,
}

impl Model {
    fn call(&self, parts: &[(&Bound<'_, PyAny>, usize, &str)], what: &str) -> PyResult<Call> {
        let args = parts
            .iter()
            .map(|(v, w, n)| rows(v, *w, n))
            .collect::<PyResult<Vec<_>>>()?;
        let batch = batch_of(&args.iter().collect::<Vec<_>>(), what)?;
        Ok(Call { args, batch })
    }

    /// `tau` as given, or zeros.
    fn inputs_or_zero<'py>(
        &self,
        py: Python<'py>,
        tau: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        match tau {
            Some(t) => Ok(t.clone()),
            None => Ok(
                numpy::PyArray1::<f64>::zeros(py, self.backend.inputs().len(), false).into_any(),
            ),
        }
    }

    /// Argument `i` as `n` whole rows: a batch as given, a single state repeated.
    fn dense(call: &Call, i: usize, width: usize) -> std::borrow::Cow<'_, [f64]> {
        let n = call.batch.unwrap_or(1);
        let r = &call.args[i];
        match r.batch {
            Some(_) => std::borrow::Cow::Borrowed(&r.data),
            None => (0..n)
                .flat_map(|_| r.data[..width].iter().copied())
                .collect(),
        }
    }

    fn state_from(&self, values: Option<&Bound<'_, PyDict>>) -> PyResult<unicycle_sim::State> {
        let mut init = Vec::new();
        if let Some(d) = values {
            for (k, v) in d.iter() {
                let name: String = k.extract()?;
                let value: f64 = v
                    .extract()
                    .map_err(|_| model_err(format!("{name}: not a number")))?;
                init.push(format!("{name}={value:?}"));
            }
        }
        self.backend.point(&init).map_err(model_err)
    }

    fn inputs_from(&self, values: Option<&Bound<'_, PyDict>>) -> PyResult<Vec<f64>> {
        let names = self.backend.inputs();
        named(values, &names, vec![0.0; names.len()], |name| {
            format!(
                "inputs: '{name}' is not an input of {} (inputs: {})",
                self.backend.name(),
                names.join(", ")
            )
        })
    }
}

/// `values` with the entries of a dict `{name: number}` put at their names' places;
/// `unknown(name)` says what is wrong with a name not among `names`.
fn named(
    dict: Option<&Bound<'_, PyDict>>,
    names: &[String],
    mut values: Vec<f64>,
    unknown: impl Fn(&str) -> String,
) -> PyResult<Vec<f64>> {
    for (k, v) in dict.into_iter().flat_map(|d| d.iter()) {
        let name: String = k.extract()?;
        let i = names
            .iter()
            .position(|n| *n == name)
            .ok_or_else(|| model_err(unknown(&name)))?;
        values[i] = v
            .extract()
            .map_err(|_| model_err(format!("{name}: not a number")))?;
    }
    Ok(values)
}

/// `f(k)` for each state of a call, one after the other.
fn each_state(c: &Call, f: impl Fn(usize) -> Vec<f64>) -> Vec<f64> {
    (0..c.batch.unwrap_or(1)).flat_map(f).collect()
}

/// The threads a batch is split over: the machine's cores, at most 8 (asked once: the answer
/// reads the cgroup's files, which costs more than a small model's evaluation).
fn cores() -> usize {
    static CORES: std::sync::OnceLock<usize> = std::sync::OnceLock::new();
    *CORES.get_or_init(|| {
        std::thread::available_parallelism()
            .map_or(1, |c| c.get())
            .min(8)
    })
}

/// From how many states a batch is split over the cores: the interpreted tapes' and the
/// compiled C's (a thread's start costs some 20 µs, a compiled state tens of ns).
const INTERPRETED_SPLIT: usize = 2048;
const NATIVE_SPLIT: usize = 4096;

/// Runs `f(first, chunk)` over `out` cut into runs of whole states (`width` values each):
/// one run on this thread, or one per core from `from` states on. The first error is
/// returned, with its state's index.
fn over_cores<F>(
    n: usize,
    width: usize,
    from: usize,
    out: &mut [f64],
    f: F,
) -> Result<(), (usize, String)>
where
    F: Fn(usize, &mut [f64]) -> Result<(), (usize, String)> + Sync,
{
    let width = width.max(1);
    let parts = if n >= from { cores() } else { 1 };
    if parts == 1 {
        return f(0, out);
    }
    let per = n.div_ceil(parts).max(1);
    let f = &f;
    std::thread::scope(|s| {
        let handles: Vec<_> = out
            .chunks_mut(per * width)
            .enumerate()
            .map(|(c, chunk)| s.spawn(move || f(c * per, chunk)))
            .collect();
        let mut result = Ok(());
        for h in handles {
            let r = h
                .join()
                .unwrap_or(Err((0, "a worker thread panicked".into())));
            if result.is_ok() {
                result = r;
            }
        }
        result
    })
}

/// [`over_cores`] one state at a time: `f(k, out_k)`.
fn parallel<F>(n: usize, width: usize, out: &mut [f64], f: F) -> Result<(), (usize, String)>
where
    F: Fn(usize, &mut [f64]) -> Result<(), String> + Sync,
{
    over_cores(n, width, INTERPRETED_SPLIT, out, |first, chunk| {
        for (j, o) in chunk.chunks_mut(width.max(1)).enumerate() {
            f(first + j, o).map_err(|e| (first + j, e))?;
        }
        Ok(())
    })
}

#[pymethods]
impl Model {
    /// The model's name.
    #[getter]
    fn name(&self) -> String {
        self.backend.name()
    }
    /// The entries of `q` (a free joint's seven: x, y, z, qx, qy, qz, qw).
    #[getter]
    fn coordinates(&self) -> Vec<String> {
        self.backend.coordinates()
    }
    /// The entries of `u`.
    #[getter]
    fn speeds(&self) -> Vec<String> {
        self.backend.speeds()
    }
    #[getter]
    fn inputs(&self) -> Vec<String> {
        self.backend.inputs()
    }
    /// The parameters and their values, in the model file's order.
    #[getter]
    fn parameters<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (k, v) in self
            .backend
            .parameters()
            .iter()
            .zip(self.backend.param_values())
        {
            d.set_item(k, v)?;
        }
        Ok(d)
    }
    /// The length of `q`.
    #[getter]
    fn nq(&self) -> usize {
        self.backend.nq()
    }
    /// The length of `u` (the degrees of freedom).
    #[getter]
    fn nv(&self) -> usize {
        self.backend.nv()
    }
    /// Whether this model evaluates compiled C (`compile()`) for its batch functions.
    #[getter]
    fn compiled(&self) -> bool {
        self.native.is_some() || matches!(self.origin, Origin::Bundled(_))
    }
    /// The neutral configuration: zeros, each quaternion the identity.
    fn neutral<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let mut q = vec![0.0; self.backend.nq()];
        if let Ok(x) = self.backend.point(&[]) {
            q = x.q;
        }
        output(py, q, None, &[self.backend.nq()])
    }

    fn __repr__(&self) -> String {
        format!(
            "<unicycle.Model '{}': {} coordinates, {} speeds, {} inputs{}>",
            self.backend.name(),
            self.backend.nq(),
            self.backend.nv(),
            self.backend.inputs().len(),
            if self.compiled() { ", compiled" } else { "" }
        )
    }

    /// The same model with other parameter values: `m.with_parameters(g=9.81, l=0.5)`.
    #[pyo3(signature = (**values))]
    fn with_parameters(&self, values: Option<&Bound<'_, PyDict>>) -> PyResult<Model> {
        let names = self.backend.parameters();
        let p = named(values, &names, self.backend.param_values(), |name| {
            format!(
                "'{name}' is not a parameter of {} (parameters: {})",
                self.backend.name(),
                names.join(", ")
            )
        })?;
        let backend: Arc<dyn Backend> = Arc::from(self.backend.with_params(&p).map_err(model_err)?);
        let native = match &self.native {
            Some(c) => Some(Compiled {
                lib: c.lib.clone(),
                instance: Arc::new(c.lib.instance(&p).map_err(model_err)?),
            }),
            None => None,
        };
        Ok(Model {
            backend,
            origin: self.origin.clone(),
            native,
        })
    }

    /// `u̇` from `M u̇ = Q(τ) − C − G` (and the constraints, where the model has wheels or
    /// loops). `q`: (nq,) or (batch, nq); `u`: (nv,) ...; `tau`: (inputs,) ..., default zero.
    #[pyo3(signature = (q, u, tau = None))]
    fn forward_dynamics<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        u: &Bound<'py, PyAny>,
        tau: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let (nq, nv, ni) = (
            self.backend.nq(),
            self.backend.nv(),
            self.backend.inputs().len(),
        );
        let tau = self.inputs_or_zero(py, tau)?;
        let c = self.call(
            &[(q, nq, "q"), (u, nv, "u"), (&tau, ni, "tau")],
            "forward_dynamics",
        )?;
        let n = c.batch.unwrap_or(1);
        let mut out = vec![0.0; n * nv];
        let result = match &self.native {
            Some(native) if c.batch.is_some() => {
                let (q, u, t) = (
                    Self::dense(&c, 0, nq),
                    Self::dense(&c, 1, nv),
                    Self::dense(&c, 2, ni),
                );
                py.detach(|| native_forward(native, n, nq, nv, ni, &q, &u, &t, &mut out))
            }
            Some(native) => native_forward(
                native,
                1,
                nq,
                nv,
                ni,
                &c.args[0].data,
                &c.args[1].data,
                &pad(&c.args[2].data),
                &mut out,
            ),
            None => {
                let b = &self.backend;
                let f = |k: usize, o: &mut [f64]| {
                    b.forward_dynamics_into(
                        row(&c.args[0], nq, k),
                        row(&c.args[1], nv, k),
                        row(&c.args[2], ni, k),
                        o,
                    )
                };
                match c.batch {
                    Some(_) => py.detach(|| parallel(n, nv, &mut out, f)),
                    None => f(0, &mut out).map_err(|e| (0, e)),
                }
            }
        };
        result.map_err(|(k, e)| dynamics_error(c.batch, k, &e))?;
        output(py, out, c.batch, &[nv])
    }

    /// The generalized forces that give `udot`: `M u̇ + C + G` (Pinocchio's rnea).
    fn inverse_dynamics<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        u: &Bound<'py, PyAny>,
        udot: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let (nq, nv) = (self.backend.nq(), self.backend.nv());
        let c = self.call(
            &[(q, nq, "q"), (u, nv, "u"), (udot, nv, "udot")],
            "inverse_dynamics",
        )?;
        let n = c.batch.unwrap_or(1);
        let mut out = vec![0.0; n * nv];
        match &self.native {
            Some(native) => {
                let (q, u, a) = (
                    Self::dense(&c, 0, nq),
                    Self::dense(&c, 1, nv),
                    Self::dense(&c, 2, nv),
                );
                let _ = py.detach(|| {
                    over_cores(n, nv, NATIVE_SPLIT, &mut out, |first, chunk| {
                        let m = chunk.len() / nv;
                        let (q, u, a) = (
                            &q[first * nq..(first + m) * nq],
                            &u[first * nv..(first + m) * nv],
                            &a[first * nv..(first + m) * nv],
                        );
                        native
                            .lib
                            .inverse_dynamics(&native.instance, m, q, u, a, chunk);
                        Ok(())
                    })
                });
            }
            None => {
                let b = &self.backend;
                let f = |k: usize, o: &mut [f64]| {
                    o.copy_from_slice(&b.inverse_dynamics(
                        row(&c.args[0], nq, k),
                        row(&c.args[1], nv, k),
                        row(&c.args[2], nv, k),
                    ));
                    Ok(())
                };
                let _ = py.detach(|| parallel(n, nv, &mut out, f));
            }
        }
        output(py, out, c.batch, &[nv])
    }

    /// `M(q)`, (nv, nv) per state.
    fn mass_matrix<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let (nq, nv) = (self.backend.nq(), self.backend.nv());
        let c = self.call(&[(q, nq, "q")], "mass_matrix")?;
        let n = c.batch.unwrap_or(1);
        let mut out = vec![0.0; n * nv * nv];
        match &self.native {
            Some(native) => {
                let q = &c.args[0].data;
                let w = nv * nv;
                let _ = py.detach(|| {
                    over_cores(n, w, NATIVE_SPLIT, &mut out, |first, chunk| {
                        let m = chunk.len() / w;
                        let q = &q[first * nq..(first + m) * nq];
                        native.lib.mass_matrix(&native.instance, m, q, chunk);
                        Ok(())
                    })
                });
            }
            None => {
                let b = &self.backend;
                let f = |k: usize, o: &mut [f64]| {
                    o.copy_from_slice(&b.mass_matrix(row(&c.args[0], nq, k)));
                    Ok(())
                };
                let _ = py.detach(|| parallel(n, nv * nv, &mut out, f));
            }
        }
        output(py, out, c.batch, &[nv, nv])
    }

    /// The derivatives of `forward_dynamics` at `(q, u, tau)`: `(da_dq, da_du, da_dtau)`,
    /// `nv × nv`, `nv × nv` and `nv × inputs` (a leading batch axis for a batch), with `∂/∂q`
    /// of a free joint along its speeds (the tangent space, as Pinocchio's
    /// `computeABADerivatives`).
    #[pyo3(signature = (q, u, tau = None))]
    fn forward_dynamics_derivatives<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        u: &Bound<'py, PyAny>,
        tau: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        let (nq, nv, ni) = (
            self.backend.nq(),
            self.backend.nv(),
            self.backend.inputs().len(),
        );
        let tau = self.inputs_or_zero(py, tau)?;
        let c = self.call(
            &[(q, nq, "q"), (u, nv, "u"), (&tau, ni, "tau")],
            "forward_dynamics_derivatives",
        )?;
        let n = c.batch.unwrap_or(1);
        let (mut dq, mut du, mut dt) = (
            Vec::with_capacity(n * nv * nv),
            Vec::with_capacity(n * nv * nv),
            Vec::with_capacity(n * nv * ni),
        );
        for k in 0..n {
            let v = self
                .backend
                .forward_dynamics_derivatives(
                    row(&c.args[0], nq, k),
                    row(&c.args[1], nv, k),
                    row(&c.args[2], ni, k),
                )
                .map_err(|e| dynamics_error(c.batch, k, &e))?;
            dq.extend_from_slice(&v[..nv * nv]);
            du.extend_from_slice(&v[nv * nv..2 * nv * nv]);
            dt.extend_from_slice(&v[2 * nv * nv..]);
        }
        Ok((
            output(py, dq, c.batch, &[nv, nv])?,
            output(py, du, c.batch, &[nv, nv])?,
            output(py, dt, c.batch, &[nv, ni])?,
        ))
    }

    /// The derivatives of `inverse_dynamics` at `(q, u, udot)`: `(dtau_dq, dtau_du)`, each
    /// `nv × nv` (`∂τ/∂u̇` is the mass matrix), with `∂/∂q` of a free joint in the tangent
    /// space (as Pinocchio's `computeRNEADerivatives`).
    fn inverse_dynamics_derivatives<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        u: &Bound<'py, PyAny>,
        udot: &Bound<'py, PyAny>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        let (nq, nv) = (self.backend.nq(), self.backend.nv());
        let c = self.call(
            &[(q, nq, "q"), (u, nv, "u"), (udot, nv, "udot")],
            "inverse_dynamics_derivatives",
        )?;
        let n = c.batch.unwrap_or(1);
        let (mut dq, mut du) = (
            Vec::with_capacity(n * nv * nv),
            Vec::with_capacity(n * nv * nv),
        );
        for k in 0..n {
            let v = self
                .backend
                .inverse_dynamics_derivatives(
                    row(&c.args[0], nq, k),
                    row(&c.args[1], nv, k),
                    row(&c.args[2], nv, k),
                )
                .ok_or_else(|| {
                    DynamicsError::new_err(
                        "a model with wheels has no inverse_dynamics_derivatives (its \
                         accelerations solve the constraints)",
                    )
                })?;
            dq.extend_from_slice(&v[..nv * nv]);
            du.extend_from_slice(&v[nv * nv..]);
        }
        Ok((
            output(py, dq, c.batch, &[nv, nv])?,
            output(py, du, c.batch, &[nv, nv])?,
        ))
    }

    /// The total energy `T + V` (a float, or one per state).
    fn energy<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        u: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let (nq, nv) = (self.backend.nq(), self.backend.nv());
        let c = self.call(&[(q, nq, "q"), (u, nv, "u")], "energy")?;
        let out = each_state(&c, |k| {
            vec![self
                .backend
                .energy(row(&c.args[0], nq, k), row(&c.args[1], nv, k))]
        });
        match c.batch {
            None => Ok(out[0].into_pyobject(py)?.into_any()),
            Some(_) => output(py, out, c.batch, &[]),
        }
    }

    /// `q` moved by the speeds `u` for `dt`: a free joint's pose by SE(3)'s exponential map
    /// (its speeds in its own axes, as Pinocchio's `integrate`), the other coordinates by
    /// `q + u dt`. The quaternion stays unit.
    #[pyo3(signature = (q, u, dt = 1.0))]
    fn integrate<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        u: &Bound<'py, PyAny>,
        dt: f64,
    ) -> PyResult<Bound<'py, PyAny>> {
        let (nq, nv) = (self.backend.nq(), self.backend.nv());
        let c = self.call(&[(q, nq, "q"), (u, nv, "u")], "integrate")?;
        let out = each_state(&c, |k| {
            self.backend
                .integrate(row(&c.args[0], nq, k), row(&c.args[1], nv, k), dt)
        });
        output(py, out, c.batch, &[nq])
    }

    /// The speeds that `integrate` moves `q0` to `q1` with in unit time (Pinocchio's
    /// `difference`).
    fn difference<'py>(
        &self,
        py: Python<'py>,
        q0: &Bound<'py, PyAny>,
        q1: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let (nq, nv) = (self.backend.nq(), self.backend.nv());
        let c = self.call(&[(q0, nq, "q0"), (q1, nq, "q1")], "difference")?;
        let out = each_state(&c, |k| {
            self.backend
                .difference(row(&c.args[0], nq, k), row(&c.args[1], nq, k))
        });
        output(py, out, c.batch, &[nv])
    }

    /// `(q, u)` completed on the model's constraints (wheels, loops): the dependent
    /// coordinates and speeds solved; unchanged for a tree.
    fn consistent<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        u: &Bound<'py, PyAny>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        let (nq, nv) = (self.backend.nq(), self.backend.nv());
        let c = self.call(&[(q, nq, "q"), (u, nv, "u")], "consistent")?;
        let n = c.batch.unwrap_or(1);
        let (mut qs, mut us) = (
            Self::dense(&c, 0, nq).into_owned(),
            Self::dense(&c, 1, nv).into_owned(),
        );
        for k in 0..n {
            self.backend
                .consistent(&mut qs[k * nq..(k + 1) * nq], &mut us[k * nv..(k + 1) * nv])
                .map_err(|e| dynamics_error(c.batch, k, &e))?;
        }
        Ok((
            output(py, qs, c.batch, &[nq])?,
            output(py, us, c.batch, &[nv])?,
        ))
    }

    /// `(A, B)` of `ẋ = A x + B τ` about the state named in `at` (names of coordinates and
    /// speeds; the rest neutral) and the inputs named in `inputs`. With constraints, in the
    /// independent states; with free joints, in the tangent space.
    #[pyo3(signature = (at = None, inputs = None))]
    fn linearize<'py>(
        &self,
        py: Python<'py>,
        at: Option<&Bound<'py, PyDict>>,
        inputs: Option<&Bound<'py, PyDict>>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        let l = self.linearization_of(at, inputs)?;
        Ok((matrix(py, &l.a)?, matrix(py, &l.b)?))
    }

    /// [`linearize`] with the names of the states and inputs, and the eigenvalues of `A`:
    /// a dict with keys `A`, `B`, `states`, `inputs`, `eigenvalues`.
    #[pyo3(signature = (at = None, inputs = None))]
    fn linearization<'py>(
        &self,
        py: Python<'py>,
        at: Option<&Bound<'py, PyDict>>,
        inputs: Option<&Bound<'py, PyDict>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let l = self.linearization_of(at, inputs)?;
        let d = PyDict::new(py);
        d.set_item("A", matrix(py, &l.a)?)?;
        d.set_item("B", matrix(py, &l.b)?)?;
        d.set_item("states", PyList::new(py, &l.states)?)?;
        d.set_item("inputs", PyList::new(py, &l.inputs)?)?;
        let ev = unicycle_sim::linearize::eigenvalues(&l.a).map_err(model_err)?;
        let ev: Vec<numpy::Complex64> = ev
            .into_iter()
            .map(|(re, im)| numpy::Complex64::new(re, im))
            .collect();
        d.set_item("eigenvalues", numpy::PyArray1::from_vec(py, ev))?;
        Ok(d)
    }

    /// Simulates from the state named in `init` (the rest neutral; constrained models are
    /// completed) to `t_end`, sampled every `dt`. `controller(t, q, u)` returns the inputs
    /// (called at every stage of the integrator); `method` is `"rk4"` (fixed step `dt`) or
    /// `"dopri"` (adaptive, tolerances `rtol`, `atol`). Returns `(t, q, u)` as arrays.
    #[pyo3(signature = (t_end, dt, init = None, controller = None, method = "rk4", rtol = 1e-10, atol = 1e-12))]
    #[allow(clippy::too_many_arguments)]
    fn simulate<'py>(
        &self,
        py: Python<'py>,
        t_end: f64,
        dt: f64,
        init: Option<&Bound<'py, PyDict>>,
        controller: Option<Bound<'py, PyAny>>,
        method: &str,
        rtol: f64,
        atol: f64,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        let method = match method {
            "rk4" => unicycle_sim::Method::Rk4,
            "dopri" => unicycle_sim::Method::DormandPrince { rtol, atol },
            other => {
                return Err(model_err(format!(
                    "method = '{other}': choose 'rk4' or 'dopri'"
                )))
            }
        };
        let mut x0 = self.state_from(init)?;
        if self.backend.constrained() {
            self.backend.consistent(&mut x0.q, &mut x0.u).map_err(|e| {
                model_err(format!("init: no consistent state near the one given: {e}"))
            })?;
        }
        let opts = unicycle_sim::Options {
            t_end,
            dt,
            method,
            mu: None,
        };
        let (nq, nv, ni) = (
            self.backend.nq(),
            self.backend.nv(),
            self.backend.inputs().len(),
        );
        let mut failure: Option<PyErr> = None;
        let mut torque = |t: f64, q: &[f64], u: &[f64], tau: &mut [f64]| {
            let Some(c) = &controller else {
                tau.fill(0.0);
                return;
            };
            if failure.is_some() {
                tau.fill(f64::NAN);
                return;
            }
            let r = (|| -> PyResult<()> {
                let qa = numpy::PyArray1::from_slice(py, q);
                let ua = numpy::PyArray1::from_slice(py, u);
                let v = c.call1((t, qa, ua))?;
                let got = rows(&v, ni, "the controller's result")?;
                if got.batch.is_some() {
                    return Err(model_err(format!(
                        "the controller returned a batch; it must return {ni} inputs"
                    )));
                }
                tau.copy_from_slice(&got.data[..ni]);
                Ok(())
            })();
            if let Err(e) = r {
                failure = Some(e);
                tau.fill(f64::NAN);
            }
        };
        let (mut ts, mut qs, mut us) = (Vec::new(), Vec::new(), Vec::new());
        let mut sample = |s: &unicycle_sim::Sample| {
            ts.push(s.t);
            qs.extend_from_slice(&s.state.q);
            us.extend_from_slice(&s.state.u);
        };
        let r = self.backend.simulate(x0, &opts, &mut torque, &mut sample);
        if let Some(e) = failure {
            return Err(e);
        }
        r.map_err(DynamicsError::new_err)?;
        let n = ts.len();
        Ok((
            output(py, ts, None, &[n])?,
            output(py, qs, Some(n), &[nq])?,
            output(py, us, Some(n), &[nv])?,
        ))
    }

    /// The task-space kinematics at `q` (and `u`, for the biases), world axes: a dict of each
    /// output frame's `R`, `p`, Jacobian (6 × nv: linear, then angular) and `J̇u`, with the
    /// centre of mass, its Jacobian and the centroidal map.
    #[pyo3(signature = (q, u = None))]
    fn kinematics<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        u: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let (nq, nv) = (self.backend.nq(), self.backend.nv());
        let q = rows(q, nq, "q")?;
        let u = match u {
            Some(u) => rows(u, nv, "u")?,
            None => Rows {
                data: vec![0.0; nv],
                batch: None,
            },
        };
        if q.batch.is_some() || u.batch.is_some() {
            return Err(model_err("kinematics: one state at a time"));
        }
        let ts = self
            .backend
            .task_space(&q.data, &u.data)
            .map_err(model_err)?;
        let d = PyDict::new(py);
        let frames = PyDict::new(py);
        for f in ts.frames {
            let e = PyDict::new(py);
            e.set_item("R", output(py, f.rotation, Some(3), &[3])?)?;
            e.set_item("p", output(py, f.origin, None, &[3])?)?;
            e.set_item("jacobian", output(py, f.jacobian, Some(6), &[nv])?)?;
            e.set_item("bias", output(py, f.bias, None, &[6])?)?;
            frames.set_item(f.name, e)?;
        }
        d.set_item("frames", frames)?;
        d.set_item("com", output(py, ts.com, None, &[3])?)?;
        d.set_item("com_jacobian", output(py, ts.com_jacobian, Some(3), &[nv])?)?;
        d.set_item("centroidal", output(py, ts.centroidal, Some(6), &[nv])?)?;
        Ok(d)
    }

    /// The equations of motion by both methods, as a Markdown document with LaTeX (the
    /// `unicycle derive --docs` document).
    fn latex(&self, py: Python<'_>) -> PyResult<String> {
        let model = self.source_model()?;
        py.detach(|| {
            let d = unicycle_derive::derive_as(&model, None).map_err(model_err)?;
            Ok(d.document())
        })
    }

    /// Jupyter's view of a model: the entries of M, C, G and Q, one LaTeX block.
    fn _repr_latex_(&self, py: Python<'_>) -> PyResult<String> {
        Ok(equations_block(&self.latex(py)?))
    }

    /// The same model evaluated by its generated C, compiled once with the machine's C
    /// compiler (`CC`, else `cc`) and cached by the hash of the code (`UNICYCLE_CACHE`, else
    /// `~/.cache/unicycle`). Batches of `forward_dynamics`, `inverse_dynamics` and
    /// `mass_matrix` then run in C, over the machine's cores.
    fn compile(&self, py: Python<'_>) -> PyResult<Model> {
        let model = match &self.origin {
            Origin::Bundled(_) => {
                return Ok(Model {
                    backend: self.backend.clone(),
                    origin: self.origin.clone(),
                    native: None,
                })
            }
            Origin::File(m) => m.clone(),
        };
        if self.backend.constrained() {
            return Err(model_err(format!(
                "{}: compile() takes trees and free joints; with [[wheels]] or [[loops]] use the interpreted model (or `unicycle derive --emit c`)",
                model.file.display()
            )));
        }
        let (nq, nv, ni) = (
            self.backend.nq(),
            self.backend.nv(),
            self.backend.inputs().len(),
        );
        let params = self.backend.parameters();
        let values = self.backend.param_values();
        let lib = py.detach(|| -> PyResult<Native> {
            let d = unicycle_derive::derive_as(&model, None).map_err(model_err)?;
            let source = model.file.display().to_string();
            // The three functions the batch loops call, and what they are built from: the
            // whole API (Jacobians, derivatives) would only lengthen gcc's run.
            let rows: Vec<String> = ["forward_dynamics", "inverse_dynamics", "mass_matrix"]
                .map(String::from)
                .to_vec();
            let c = [unicycle_codegen::Language::C];
            let files = unicycle_codegen::emit_only(&d, &source, &c, &rows).map_err(model_err)?;
            let prefix = files
                .iter()
                .find(|f| f.path.ends_with(".c") && !f.path.ends_with("_f32.c"))
                .map(|f| f.path.trim_end_matches(".c").to_string())
                .ok_or_else(|| model_err("the code generator printed no C"))?;
            let text = |name: String| {
                files
                    .iter()
                    .find(|f| f.path == name)
                    .map(|f| f.code.clone())
                    .ok_or_else(|| model_err(format!("the code generator printed no {name}")))
            };
            let src = Source {
                header: text(format!("{prefix}.h"))?,
                code: text(format!("{prefix}.c"))?,
                prefix,
                nq,
                nv,
                ni,
                params,
            };
            Native::build(&src).map_err(model_err)
        })?;
        let instance = lib.instance(&values).map_err(model_err)?;
        Ok(Model {
            backend: self.backend.clone(),
            origin: self.origin.clone(),
            native: Some(Compiled {
                lib: Arc::new(lib),
                instance: Arc::new(instance),
            }),
        })
    }
}

impl Model {
    fn source_model(&self) -> PyResult<Arc<unicycle_derive::Model>> {
        match &self.origin {
            Origin::File(m) => Ok(m.clone()),
            Origin::Bundled(name) => {
                let k = unicycle_dynamics::MODELS
                    .iter()
                    .position(|m| m == name)
                    .ok_or_else(|| model_err(format!("{name}: not bundled")))?;
                let path = PathBuf::from(format!("models/{name}.toml"));
                unicycle_derive::Model::parse(&path, unicycle_dynamics::SOURCES[k])
                    .map(Arc::new)
                    .map_err(model_err)
            }
        }
    }

    fn linearization_of(
        &self,
        at: Option<&Bound<'_, PyDict>>,
        inputs: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<crate::backend::Linear> {
        let mut x = self.state_from(at)?;
        if self.backend.constrained() {
            self.backend.consistent(&mut x.q, &mut x.u).map_err(|e| {
                model_err(format!("at: no consistent state near the one given: {e}"))
            })?;
        }
        let tau = self.inputs_from(inputs)?;
        self.backend.linearize(&x.q, &x.u, &tau).map_err(model_err)
    }
}

/// The display equations of a derivation document up to its reactions (M, C, G, Q), gathered
/// into one LaTeX block.
fn equations_block(document: &str) -> String {
    let rows: Vec<&str> = document
        .lines()
        .take_while(|l| !l.starts_with("## Reaction"))
        .filter_map(|l| l.strip_prefix("$$").and_then(|l| l.strip_suffix("$$")))
        .collect();
    format!(
        "$$\\begin{{gathered}}\n{}\n\\end{{gathered}}$$",
        rows.join(" \\\\\n")
    )
}

/// A batch through the compiled C, split over the cores.
#[allow(clippy::too_many_arguments)]
fn native_forward(
    native: &Compiled,
    n: usize,
    nq: usize,
    nv: usize,
    ni: usize,
    q: &[f64],
    u: &[f64],
    tau: &[f64],
    out: &mut [f64],
) -> Result<(), (usize, String)> {
    let ni = ni.max(1);
    let tau_padded;
    let tau = if tau.len() < n * ni {
        tau_padded = vec![0.0; n * ni];
        &tau_padded[..]
    } else {
        tau
    };
    over_cores(n, nv, NATIVE_SPLIT, out, |first, chunk| {
        let m = chunk.len() / nv.max(1);
        native
            .lib
            .forward_dynamics(
                &native.instance,
                m,
                &q[first * nq..(first + m) * nq],
                &u[first * nv..(first + m) * nv],
                &tau[first * ni..(first + m) * ni],
                chunk,
            )
            .map_err(|(k, code)| (first + k, code_message(code)))
    })
}

/// A model without inputs still passes one slot to the C (ISO C has no empty arrays).
fn pad(tau: &[f64]) -> Vec<f64> {
    if tau.is_empty() {
        vec![0.0]
    } else {
        tau.to_vec()
    }
}

/// The generated C's error codes, in words.
fn code_message(code: i32) -> String {
    match code {
        -1 => "a non-finite argument or result".into(),
        -2 => "the mass matrix is not positive definite".into(),
        -3 => "a negative radicand of the contact geometry".into(),
        -8 => "a quaternion is not of unit norm (off by more than 1e-6)".into(),
        c => format!("error code {c}"),
    }
}

fn dynamics_error(batch: Option<usize>, k: usize, e: &str) -> PyErr {
    match batch {
        Some(_) => DynamicsError::new_err(format!("state {k} of the batch: {e}")),
        None => DynamicsError::new_err(e.to_string()),
    }
}

fn matrix<'py>(py: Python<'py>, m: &nalgebra::DMatrix<f64>) -> PyResult<Bound<'py, PyAny>> {
    let (r, c) = m.shape();
    output(py, m.transpose().as_slice().to_vec(), Some(r), &[c])
}
