//! A model file that is not compiled into the runtime, run anyway: derived in-process (both
//! methods and their check, as `unicycle derive` does), then evaluated through the code
//! generator's tapes (`unicycle_codegen::tape`) — the same plan the generated code is printed
//! from, interpreted instead of compiled; a model with rolling wheels runs the compiled
//! runtime's constrained solve (`unicycle_dynamics::constrained`) over those tapes. Generated
//! code stays the fast path.

use std::sync::Arc;

use unicycle_codegen::plan;
use unicycle_codegen::tape::{self, Args, Tape};
use unicycle_derive::{Derived, Poly};
use unicycle_dynamics::Error as DynError;
use unicycle_sim::{Error, System};

/// Everything that does not change with the parameters.
struct Shared {
    /// The model: names, parameters (and their square roots), spins, tilt, ground joint.
    model: unicycle_derive::Model,
    upper: Vec<(usize, usize)>,
    const_polys: Vec<Poly>,
    /// One tape per planned function of the generator's table, by its name.
    tapes: Vec<(&'static str, Tape)>,
}

/// A derived model evaluated by tapes, with `N` coordinates and `I` inputs.
#[derive(Clone)]
pub struct Interpreted<const N: usize, const I: usize> {
    shared: Arc<Shared>,
    values: Vec<f64>,
    consts: Vec<f64>,
}

/// A derived model's tapes, before its sizes become type parameters.
pub struct Prepared {
    /// Generalized coordinates and inputs: the `N` and `I` to instantiate with.
    pub n: usize,
    pub i: usize,
    shared: Arc<Shared>,
    defaults: Vec<f64>,
}

/// The tapes of a derivation.
pub fn prepare(d: &Derived) -> Result<Prepared, String> {
    let p = plan::plan(d).map_err(|e| e.to_string())?;
    let model = d.model();
    let contact = p.len(unicycle_codegen::table::Len::Contact);
    if !matches!(contact, 0 | 2) {
        return Err(format!(
            "{}: {} contact coordinates: the simulation takes two (a point rolling on the ground) or none (a fixed base)",
            model.file.display(),
            contact
        ));
    }
    // The functions the simulation evaluates (every model has them: checked here once, so
    // that looking one up later cannot miss).
    let constrained = !model.wheels.is_empty();
    let extra: &[&str] = match constrained {
        true => &CONSTRAINED_TAPES,
        false => &TREE_TAPES,
    };
    for name in TAPES.iter().chain(extra) {
        p.function(name).map_err(|e| e.to_string())?;
    }
    let shared = Arc::new(Shared {
        model: model.clone(),
        upper: p.upper.clone(),
        const_polys: p.consts.polys.clone(),
        tapes: p
            .functions
            .iter()
            .map(|f| (f.row.name, Tape::new(&f.f)))
            .collect(),
    });
    Ok(Prepared {
        n: p.n,
        i: p.n_in,
        shared,
        defaults: model.default_values(),
    })
}

/// The generated functions the interpreted model evaluates (with wheels also those of
/// [`CONSTRAINED_TAPES`], without them those of [`TREE_TAPES`]).
const TAPES: [&str; 6] = [
    "mass_matrix",
    "mass_and_rhs",
    "energy",
    "contact_velocity",
    "rhs_jacobian",
    "mass_matrix_derivative",
];

/// A tree's joint reactions (with wheels a subtree also feels the contacts: none).
const TREE_TAPES: [&str; 1] = ["reactions"];

/// The constraint functions a model with wheels evaluates: the compiled runtime's algorithm
/// (`unicycle_dynamics::constrained`) over these tapes.
const CONSTRAINED_TAPES: [&str; 7] = [
    "holonomic",
    "holonomic_jacobian",
    "constraint_matrix",
    "constrained_terms",
    "holonomic_gradient",
    "constraint_matrix_derivative",
    "constraint_bias_jacobian",
];

impl Shared {
    /// The tape of one of [`TAPES`], [`TREE_TAPES`] or [`CONSTRAINED_TAPES`] (present:
    /// `prepare` checked).
    fn tape(&self, name: &str) -> &Tape {
        self.tapes
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, t)| t)
            .unwrap_or(&self.tapes[0].1)
    }
}

impl<const N: usize, const I: usize> Interpreted<N, I> {
    /// The model at its default parameters (`N`, `I` must be the prepared sizes).
    pub fn new(p: &Prepared) -> Result<Interpreted<N, I>, Error> {
        if (p.n, p.i) != (N, I) {
            return Err(Error::Input(format!(
                "{}: {} coordinates and {} inputs, not {N} and {I}",
                p.shared.model.name, p.n, p.i
            )));
        }
        let base = Interpreted {
            shared: p.shared.clone(),
            values: Vec::new(),
            consts: Vec::new(),
        };
        base.with_params(&p.defaults)
    }

    fn args<'a>(&'a self, q: &'a [f64], u: &'a [f64], tau: &'a [f64], udot: &'a [f64]) -> Args<'a> {
        Args {
            consts: &self.consts,
            q,
            u,
            tau,
            udot,
        }
    }

    /// Evaluates a tape; the buffers are per thread and reused, so an evaluation allocates
    /// nothing once they have grown.
    fn run<R>(&self, t: &Tape, a: &Args<'_>, f: impl FnOnce(&[f64]) -> R) -> R {
        thread_local! {
            static BUFFERS: std::cell::RefCell<(Vec<f64>, Vec<f64>)> = const { std::cell::RefCell::new((Vec::new(), Vec::new())) };
        }
        BUFFERS.with(|b| {
            let (scratch, out) = &mut *b.borrow_mut();
            out.clear();
            out.resize(t.len(), 0.0);
            t.eval(a, scratch, out);
            f(out)
        })
    }

    /// The outputs of a constraint function's tape; a non-finite one is the degenerate
    /// contact geometry the generated code reports (a vanishing denominator, a negative
    /// radicand).
    fn constraint_outputs(
        &self,
        name: &str,
        q: &[f64],
        u: &[f64],
        tau: &[f64],
    ) -> Result<Vec<f64>, DynError> {
        let out = self.run(self.shared.tape(name), &self.args(q, u, tau, &[]), |v| {
            v.to_vec()
        });
        if out.iter().all(|v| v.is_finite()) {
            Ok(out)
        } else {
            Err(DynError::Degenerate {
                what: "a denominator of the contact geometry vanishes or a radicand is negative",
            })
        }
    }

    /// The generated `forward_dynamics` of a model with wheels, over the tapes: the fused
    /// terms, the check that the state is on the constraints, the runtime's reduced solve.
    fn constrained_forward_dynamics(
        &self,
        q: &[f64; N],
        u: &[f64; N],
        tau: &[f64; I],
    ) -> Result<[f64; N], DynError> {
        use unicycle_dynamics::constrained::{on_constraints, solve, MAX};
        let model = &self.shared.model;
        let m = model.dependent_speeds.len();
        if m > MAX || model.dependent.len() > MAX {
            return Err(DynError::Degenerate {
                what: "more constraints than the runtime's fixed work arrays hold",
            });
        }
        let nu = self.shared.upper.len();
        let degenerate = DynError::Degenerate {
            what: "a denominator of the contact geometry vanishes or a radicand is negative",
        };
        // Read straight out of the tapes' buffers: nothing is allocated per evaluation.
        let mut mass = [[0.0; N]; N];
        let mut rhs = [0.0; N];
        let mut rows = [[0.0; N]; MAX];
        let mut bias = [0.0; MAX];
        let finite = self.run(
            self.shared.tape("constrained_terms"),
            &self.args(q, u, tau, &[]),
            |out| {
                mass = self.symmetric(&out[..nu]);
                rhs = std::array::from_fn(|i| out[nu + i]);
                for r in 0..m {
                    for j in 0..N {
                        rows[r][j] = out[nu + N + r * N + j];
                    }
                    bias[r] = out[nu + N + m * N + r];
                }
                out.iter().all(|v| v.is_finite())
            },
        );
        let mut h = [0.0; MAX];
        let nh = model.dependent.len();
        let finite = finite
            && self.run(
                self.shared.tape("holonomic"),
                &self.args(q, &[], &[], &[]),
                |out| {
                    h[..nh].copy_from_slice(&out[..nh]);
                    out.iter().all(|v| v.is_finite())
                },
            );
        if !finite {
            return Err(degenerate);
        }
        // Off the constraints the accelerations mean nothing: refuse (as compiled).
        on_constraints(&h[..nh], &rows[..m], u)?;
        solve(mass, rhs, &rows, &bias, &model.dependent_speeds)
    }

    /// `A(q)` into the first rows of `rows`.
    fn constraint_rows(&self, q: &[f64], rows: &mut [[f64; N]]) -> Result<(), DynError> {
        let a = self.constraint_outputs("constraint_matrix", q, &[], &[])?;
        Self::fill_rows(&a, rows);
        Ok(())
    }

    /// Row-major values into the first rows of `rows` (NaN past the end).
    fn fill_rows(v: &[f64], rows: &mut [[f64; N]]) {
        for (r, row) in rows.iter_mut().enumerate() {
            for (j, x) in row.iter_mut().enumerate() {
                *x = v.get(r * N + j).copied().unwrap_or(f64::NAN);
            }
        }
    }

    fn symmetric(&self, upper: &[f64]) -> [[f64; N]; N] {
        let mut m = [[0.0; N]; N];
        for (k, &(i, j)) in self.shared.upper.iter().enumerate() {
            m[i][j] = upper[k];
            m[j][i] = upper[k];
        }
        m
    }

    fn grid<const C: usize>(v: &[f64]) -> [[f64; C]; N] {
        std::array::from_fn(|r| std::array::from_fn(|c| v[r * C + c]))
    }
}

/// `M x = b` by Cholesky (`M` symmetric positive definite).
fn solve<const N: usize>(m: &[[f64; N]; N], b: &[f64; N]) -> Result<[f64; N], DynError> {
    let mut l = [[0.0; N]; N];
    for j in 0..N {
        let d = m[j][j] - (0..j).map(|k| l[j][k] * l[j][k]).sum::<f64>();
        if !(d > 0.0 && d.is_finite()) {
            return Err(DynError::NotPositiveDefinite);
        }
        l[j][j] = d.sqrt();
        for i in (j + 1)..N {
            l[i][j] = (m[i][j] - (0..j).map(|k| l[i][k] * l[j][k]).sum::<f64>()) / l[j][j];
        }
    }
    let mut y = [0.0; N];
    for i in 0..N {
        y[i] = (b[i] - (0..i).map(|k| l[i][k] * y[k]).sum::<f64>()) / l[i][i];
    }
    let mut x = [0.0; N];
    for i in (0..N).rev() {
        x[i] = (y[i] - ((i + 1)..N).map(|k| l[k][i] * x[k]).sum::<f64>()) / l[i][i];
    }
    if x.iter().all(|v| v.is_finite()) {
        Ok(x)
    } else {
        Err(DynError::NotPositiveDefinite)
    }
}

impl<const N: usize, const I: usize> System<N, I> for Interpreted<N, I> {
    fn name(&self) -> &str {
        &self.shared.model.name
    }
    fn coordinates(&self) -> [&str; N] {
        std::array::from_fn(|i| self.shared.model.coords[i].as_str())
    }
    fn inputs(&self) -> [&str; I] {
        std::array::from_fn(|i| self.shared.model.inputs[i].as_str())
    }
    fn parameters(&self) -> Vec<&str> {
        self.shared
            .model
            .params
            .iter()
            .map(|p| p.name.as_str())
            .collect()
    }
    fn param_values(&self) -> Vec<f64> {
        self.values.clone()
    }
    fn with_params(&self, values: &[f64]) -> Result<Self, Error> {
        let s = &self.shared;
        let m = &s.model;
        if values.len() != m.params.len() {
            return Err(Error::Input(format!(
                "{}: expected {} parameters",
                m.name,
                m.params.len()
            )));
        }
        for (p, v) in m.params.iter().zip(values) {
            if !v.is_finite() || (p.positive && *v <= 0.0) {
                return Err(Error::Input(format!(
                    "{}: parameter {} = {v}: must be finite{}",
                    m.name,
                    p.name,
                    if p.positive { " and positive" } else { "" }
                )));
            }
        }
        let consts = tape::constants(m, &s.const_polys, values).ok_or_else(|| {
            Error::Input(format!(
                "{}: a square root's argument is not positive",
                m.name
            ))
        })?;
        Ok(Interpreted {
            shared: s.clone(),
            values: values.to_vec(),
            consts,
        })
    }
    /// A constrained model linearizes on its manifold (from its model file) and simulates
    /// by the compiled runtime's constrained solve, over the plan's tapes.
    fn is_constrained(&self) -> bool {
        let m = &self.shared.model;
        !m.dependent.is_empty() || !m.dependent_speeds.is_empty()
    }
    fn make_consistent(&self, q: &mut [f64; N], u: &mut [f64; N]) -> Result<f64, DynError> {
        if !self.is_constrained() {
            return Ok(0.0);
        }
        let m = &self.shared.model;
        let copy = |out: &mut [f64], v: Vec<f64>| {
            for (o, x) in out.iter_mut().zip(v) {
                *o = x;
            }
        };
        unicycle_dynamics::constrained::complete(
            &m.dependent,
            &m.dependent_speeds,
            |q, out| {
                copy(out, self.constraint_outputs("holonomic", q, &[], &[])?);
                Ok(())
            },
            |q, out| {
                copy(
                    out,
                    self.constraint_outputs("holonomic_jacobian", q, &[], &[])?,
                );
                Ok(())
            },
            |q, rows| self.constraint_rows(q, rows),
            q,
            u,
        )
    }
    fn dependent(&self) -> Vec<usize> {
        self.shared.model.dependent.clone()
    }
    fn dependent_speeds(&self) -> Vec<usize> {
        self.shared.model.dependent_speeds.clone()
    }
    fn rhs(&self, q: &[f64; N], u: &[f64; N], tau: &[f64; I]) -> [f64; N] {
        let nu = self.shared.upper.len();
        self.run(
            self.shared.tape("mass_and_rhs"),
            &self.args(q, u, tau, &[]),
            |out| std::array::from_fn(|i| out[nu + i]),
        )
    }
    fn holonomic_gradient(&self, q: &[f64; N], out: &mut [f64]) -> Result<(), DynError> {
        let g = self.constraint_outputs("holonomic_gradient", q, &[], &[])?;
        for (o, v) in out.iter_mut().zip(g) {
            *o = v;
        }
        Ok(())
    }
    fn constraint_matrix(&self, q: &[f64; N], out: &mut [[f64; N]]) -> Result<(), DynError> {
        self.constraint_rows(q, out)
    }
    fn constraint_matrix_derivative(
        &self,
        q: &[f64; N],
        v: &[f64; N],
        out: &mut [[f64; N]],
    ) -> Result<(), DynError> {
        let t = self.shared.tape("constraint_matrix_derivative");
        let d = self.run(t, &self.args(q, &[], &[], v), |o| o.to_vec());
        if !d.iter().all(|x| x.is_finite()) {
            return Err(DynError::Degenerate {
                what: "a denominator of the contact geometry vanishes or a radicand is negative",
            });
        }
        Self::fill_rows(&d, out);
        Ok(())
    }
    fn constraint_bias_jacobian(
        &self,
        q: &[f64; N],
        u: &[f64; N],
        dq: &mut [[f64; N]],
        du: &mut [[f64; N]],
    ) -> Result<(), DynError> {
        let j = self.constraint_outputs("constraint_bias_jacobian", q, u, &[])?;
        let half = j.len() / 2;
        Self::fill_rows(&j[..half], dq);
        Self::fill_rows(&j[half..], du);
        Ok(())
    }
    fn holonomic_residual(&self, q: &[f64; N]) -> Result<f64, DynError> {
        if self.shared.model.dependent.is_empty() {
            return Ok(0.0);
        }
        let h = self.constraint_outputs("holonomic", q, &[], &[])?;
        Ok(h.iter().fold(0.0, |m, v| m.max(v.abs())))
    }
    fn contact_coordinates(&self) -> Vec<&str> {
        let m = &self.shared.model;
        m.coords[m.n()..].iter().map(String::as_str).collect()
    }
    fn spin_coordinates(&self) -> Vec<usize> {
        self.shared.model.spin_coordinates()
    }
    fn tilt(&self) -> Option<usize> {
        self.shared.model.tilt()
    }
    fn forward_dynamics(
        &self,
        q: &[f64; N],
        u: &[f64; N],
        tau: &[f64; I],
    ) -> Result<[f64; N], DynError> {
        unicycle_dynamics::check_inputs(q, u, tau)?;
        if self.is_constrained() {
            return self.constrained_forward_dynamics(q, u, tau);
        }
        let nu = self.shared.upper.len();
        let (m, rhs) = self.run(
            self.shared.tape("mass_and_rhs"),
            &self.args(q, u, tau, &[]),
            |out| {
                let rhs: [f64; N] = std::array::from_fn(|i| out[nu + i]);
                (self.symmetric(&out[..nu]), rhs)
            },
        );
        solve(&m, &rhs)
    }
    fn mass_matrix(&self, q: &[f64; N]) -> [[f64; N]; N] {
        self.run(
            self.shared.tape("mass_matrix"),
            &self.args(q, &[], &[], &[]),
            |v| self.symmetric(v),
        )
    }
    fn energy(&self, q: &[f64; N], u: &[f64; N]) -> f64 {
        self.run(
            self.shared.tape("energy"),
            &self.args(q, u, &[], &[]),
            |v| v[0],
        )
    }
    fn contact_velocity(&self, q: &[f64; N], u: &[f64; N]) -> [f64; 2] {
        self.run(
            self.shared.tape("contact_velocity"),
            &self.args(q, u, &[], &[]),
            // A fixed base has no contact point: it stays where it is.
            |v| {
                [
                    v.first().copied().unwrap_or(0.0),
                    v.get(1).copied().unwrap_or(0.0),
                ]
            },
        )
    }
    fn contact_force(
        &self,
        q: &[f64; N],
        u: &[f64; N],
        a: &[f64; N],
        tau: &[f64; I],
    ) -> Option<[f64; 3]> {
        // The rolling contact's force: its three components among the reactions (a rail or
        // pin to the ground has none: lift-off and slipping do not apply to it).
        // With wheels the tree's reactions are not given (the contact closes a loop), as in
        // the generated code.
        if self.is_constrained() {
            return None;
        }
        let k = 3 * self.shared.model.rolling_ground_joint()?;
        self.run(
            self.shared.tape("reactions"),
            &self.args(q, u, tau, a),
            |r| r.get(k..k + 3).map(|f| [f[0], f[1], f[2]]),
        )
    }
    fn rhs_jacobian(
        &self,
        q: &[f64; N],
        u: &[f64; N],
        tau: &[f64; I],
    ) -> ([[f64; N]; N], [[f64; N]; N], [[f64; I]; N]) {
        let nn = N * N;
        self.run(
            self.shared.tape("rhs_jacobian"),
            &self.args(q, u, tau, &[]),
            |v| {
                (
                    Self::grid::<N>(&v[..nn]),
                    Self::grid::<N>(&v[nn..2 * nn]),
                    Self::grid::<I>(&v[2 * nn..]),
                )
            },
        )
    }
    fn mass_matrix_derivative(&self, q: &[f64; N], a: &[f64; N]) -> [[f64; N]; N] {
        self.run(
            self.shared.tape("mass_matrix_derivative"),
            &self.args(q, &[], &[], a),
            Self::grid::<N>,
        )
    }
}
