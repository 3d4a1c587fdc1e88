//! A model file that is not compiled into the runtime, run anyway: derived in-process (both
//! methods and their check, as `unicycle derive` does), then evaluated through the code
//! generator's tapes (`unicycle_codegen::tape`) — the same plan the generated code is printed
//! from, interpreted instead of compiled; a model with rolling wheels runs the compiled
//! runtime's constrained solve (`unicycle_dynamics::constrained`) over those tapes. Any size
//! the derivation takes runs (the sizes are values here, not types). Generated code stays the
//! fast path.

use std::sync::Arc;

use nalgebra::DMatrix;
use unicycle_codegen::plan;
use unicycle_codegen::table::RowId;
use unicycle_codegen::tape::{self, Args, Tape};
use unicycle_derive::{Derived, Poly};
use unicycle_dynamics::Error as DynError;
use unicycle_sim::{Error, ForwardDerivatives, System};

/// Everything that does not change with the parameters.
struct Shared {
    /// The model: names, parameters (and their square roots), spins, tilt, ground joint.
    model: unicycle_derive::Model,
    upper: Vec<(usize, usize)>,
    const_polys: Vec<Poly>,
    /// One tape per planned function of the generator's table, by its name.
    tapes: Vec<(RowId, Tape)>,
    /// The per-frame functions' tapes, one per output frame, by the row's name.
    frame_tapes: Vec<(RowId, Vec<Tape>)>,
    /// The output frames' names.
    frame_names: Vec<String>,
    /// The names of `q`'s entries (`Model::configuration_names`).
    configuration: Vec<String>,
}

/// A derived model evaluated by tapes.
#[derive(Clone)]
pub struct Interpreted {
    shared: Arc<Shared>,
    /// Generalized coordinates (and speeds).
    n: usize,
    values: Vec<f64>,
    consts: Vec<f64>,
}

/// The model of a derivation, evaluated by its tapes, at its default parameters.
pub fn prepare(d: &Derived) -> Result<Interpreted, String> {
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
    let constrained = model.constrained();
    let extra: &[RowId] = match constrained {
        true => &CONSTRAINED_TAPES,
        false => &TREE_TAPES,
    };
    for &id in TAPES.iter().chain(extra) {
        p.function(id).map_err(|e| e.to_string())?;
    }
    let shared = Arc::new(Shared {
        model: model.clone(),
        upper: p.upper.clone(),
        const_polys: p.consts.polys.clone(),
        tapes: p
            .functions
            .iter()
            .map(|f| (f.row.id, Tape::new(&f.f)))
            .collect(),
        frame_tapes: p
            .per_frame
            .iter()
            .map(|(id, fs)| (*id, fs.iter().map(Tape::new).collect()))
            .collect(),
        frame_names: p.frame_names.clone(),
        configuration: model.configuration_names(),
    });
    let base = Interpreted {
        shared,
        n: p.n,
        values: Vec::new(),
        consts: Vec::new(),
    };
    base.with_params(&model.default_values())
        .map_err(|e| e.to_string())
}

/// The generated functions the interpreted model evaluates (with wheels also those of
/// [`CONSTRAINED_TAPES`], without them those of [`TREE_TAPES`]).
const TAPES: [RowId; 5] = [
    RowId::Reactions,
    RowId::MassMatrix,
    RowId::MassAndRhs,
    RowId::Energy,
    RowId::ContactVelocity,
];

/// The functions of a model without wheels beyond [`TAPES`].
const TREE_TAPES: [RowId; 2] = [
    RowId::ForwardDynamicsDerivatives,
    RowId::InverseDynamicsDerivatives,
];

/// The constraint functions a model with wheels evaluates: the compiled runtime's algorithm
/// (`unicycle_dynamics::constrained`) over these tapes.
const CONSTRAINED_TAPES: [RowId; 9] = [
    RowId::RhsJacobian,
    RowId::MassMatrixDerivative,
    RowId::Holonomic,
    RowId::HolonomicJacobian,
    RowId::ConstraintMatrix,
    RowId::ConstrainedTerms,
    RowId::HolonomicGradient,
    RowId::ConstraintMatrixDerivative,
    RowId::ConstraintBiasJacobian,
];

impl Shared {
    /// The tape of one of [`TAPES`], [`TREE_TAPES`] or [`CONSTRAINED_TAPES`] (present:
    /// `prepare` checked).
    fn tape(&self, id: RowId) -> &Tape {
        self.tapes
            .iter()
            .find(|(n, _)| *n == id)
            .map(|(_, t)| t)
            .unwrap_or(&self.tapes[0].1)
    }

    /// A tape the plan may or may not have (`forward_dynamics` where the articulated-body
    /// algorithm was chosen).
    fn find(&self, id: RowId) -> Option<&Tape> {
        self.tapes.iter().find(|(n, _)| *n == id).map(|(_, t)| t)
    }
}

/// The runtime's constrained algorithm (`unicycle_dynamics::constrained`) is written for a
/// size known at compile time: a model runs it at the next of a few capacities, padded with
/// coordinates of unit mass that no force, no constraint and no other coordinate touches —
/// which leaves the others' solution exactly as it is.
macro_rules! padded {
    ($n:expr, $self:ident . $f:ident ( $($arg:expr),* )) => {
        match $n {
            0..=8 => $self.$f::<8>($($arg),*),
            9..=16 => $self.$f::<16>($($arg),*),
            17..=24 => $self.$f::<24>($($arg),*),
            25..=32 => $self.$f::<32>($($arg),*),
            _ => $self.$f::<PADDED_MAX>($($arg),*),
        }
    };
}

/// The largest capacity: every size the loader accepts.
const PADDED_MAX: usize = 64;
const _: () = assert!(unicycle_derive::loader::MAX_COORDINATES <= PADDED_MAX);

use unicycle_dynamics::constrained::MAX;

const DEGENERATE: DynError = DynError::Degenerate {
    what: "a denominator of the contact geometry vanishes or a radicand is negative",
};

/// The task-space kinematics at one configuration (and speeds, for the biases), world axes:
/// per output frame its name, `R` (row-major), origin, Jacobian (6 × n, row-major) and `J̇ u`;
/// the centre of mass, its Jacobian (3 × n) and the centroidal map (6 × n).
pub struct TaskSpace {
    pub frames: Vec<FrameState>,
    pub com: Vec<f64>,
    pub com_jacobian: Vec<f64>,
    pub centroidal: Vec<f64>,
}

/// One output frame of [`TaskSpace`].
pub struct FrameState {
    pub name: String,
    pub rotation: Vec<f64>,
    pub origin: Vec<f64>,
    pub jacobian: Vec<f64>,
    pub bias: Vec<f64>,
}

impl Interpreted {
    /// The task-space functions' outputs at `q`, `u` (the generated code's
    /// `frame_kinematics` (placement and Jacobian in one pass) and `frame_acceleration_bias`
    /// per frame, `com_kinematics`, `centroidal_momentum_matrix`), or why the model has none.
    pub fn task_space(&self, q: &[f64], u: &[f64]) -> Result<TaskSpace, String> {
        let sh = &self.shared;
        let per_frame = |id: RowId| {
            sh.frame_tapes
                .iter()
                .find(|(r, _)| *r == id)
                .map(|(_, t)| t)
        };
        let (Some(kinematics), Some(bias)) = (
            per_frame(RowId::FrameKinematics),
            per_frame(RowId::FrameAccelerationBias),
        ) else {
            return Err(format!(
                "{}: no task-space kinematics: its contact coordinates ({}) are not in the state",
                sh.model.name,
                sh.model.coords[self.n..].join(", ")
            ));
        };
        let a = self.args(q, u, &[], &[]);
        let eval = |t: &Tape| self.run(t, &a, |v| v.to_vec());
        let mut frames = Vec::with_capacity(sh.frame_names.len());
        for (k, name) in sh.frame_names.iter().enumerate() {
            let p = eval(&kinematics[k]);
            frames.push(FrameState {
                name: name.clone(),
                rotation: p[..9].to_vec(),
                origin: p[9..12].to_vec(),
                jacobian: p[12..].to_vec(),
                bias: eval(&bias[k]),
            });
        }
        let straight = |id: RowId| sh.find(id).map(eval).unwrap_or_default();
        let mut com = straight(RowId::ComKinematics);
        let com_jacobian = com.split_off(com.len().min(3));
        Ok(TaskSpace {
            frames,
            com,
            com_jacobian,
            centroidal: straight(RowId::CentroidalMomentumMatrix),
        })
    }

    fn args<'a>(&'a self, q: &'a [f64], u: &'a [f64], tau: &'a [f64], udot: &'a [f64]) -> Args<'a> {
        Args {
            consts: &self.consts,
            q,
            u,
            tau,
            udot,
            lambda: &[],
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

    /// The outputs of a tape; a non-finite one is the degenerate contact geometry the
    /// generated code reports (a vanishing denominator, a negative radicand).
    fn finite_outputs(
        &self,
        id: RowId,
        q: &[f64],
        u: &[f64],
        tau: &[f64],
        udot: &[f64],
    ) -> Result<Vec<f64>, DynError> {
        let out = self.run(self.shared.tape(id), &self.args(q, u, tau, udot), |v| {
            v.to_vec()
        });
        if out.iter().all(|v| v.is_finite()) {
            Ok(out)
        } else {
            Err(DEGENERATE)
        }
    }

    /// Row-major outputs as a matrix of `n` columns.
    fn rows(&self, v: &[f64]) -> DMatrix<f64> {
        let n = self.n;
        DMatrix::from_fn(v.len() / n.max(1), n, |r, c| v[r * n + c])
    }

    fn symmetric(&self, upper: &[f64]) -> DMatrix<f64> {
        let mut m = DMatrix::zeros(self.n, self.n);
        for (k, &(i, j)) in self.shared.upper.iter().enumerate() {
            m[(i, j)] = upper[k];
            m[(j, i)] = upper[k];
        }
        m
    }

    /// The generated `forward_dynamics` of a model with wheels, over the tapes: the steps of
    /// `unicycle_codegen::constrained::SOLVE`, as the generated code takes them.
    fn constrained_forward_dynamics(
        &self,
        q: &[f64],
        u: &[f64],
        tau: &[f64],
    ) -> Result<Vec<f64>, DynError> {
        padded!(self.n, self.solve_padded(q, u, tau))
    }

    /// The constrained terms' outputs (`M`, `Q − C − G`, `A`, `b`) at capacity `C`: `M` padded
    /// with unit masses, the rest with zeros.
    #[allow(clippy::type_complexity)]
    fn padded_terms<const C: usize>(
        &self,
        terms: &[f64],
    ) -> Result<([[f64; C]; C], [f64; C], [[f64; C]; MAX], [f64; MAX]), DynError> {
        let (n, m) = (self.n, self.shared.model.dependent_speeds.len());
        if m > MAX || self.shared.model.dependent.len() > MAX {
            return Err(DynError::Degenerate {
                what: "more constraints than the runtime's fixed work arrays hold",
            });
        }
        let nu = self.shared.upper.len();
        let mut mass = [[0.0; C]; C];
        for (i, row) in mass.iter_mut().enumerate().skip(n) {
            row[i] = 1.0;
        }
        for (k, &(i, j)) in self.shared.upper.iter().enumerate() {
            mass[i][j] = terms[k];
            mass[j][i] = terms[k];
        }
        let (rhs_at, rows_at, bias_at) = (nu, nu + n, nu + n + m * n);
        let mut rhs = [0.0; C];
        rhs[..n].copy_from_slice(&terms[rhs_at..rows_at]);
        let mut rows = [[0.0; C]; MAX];
        for (k, row) in rows.iter_mut().take(m).enumerate() {
            row[..n].copy_from_slice(&terms[rows_at + k * n..rows_at + (k + 1) * n]);
        }
        let mut bias = [0.0; MAX];
        bias[..m].copy_from_slice(&terms[bias_at..bias_at + m]);
        Ok((mass, rhs, rows, bias))
    }

    /// [`Interpreted::constrained_forward_dynamics`] at capacity `C`: each step by the
    /// runtime's `unicycle_dynamics::constrained` over the tapes.
    fn solve_padded<const C: usize>(
        &self,
        q: &[f64],
        u: &[f64],
        tau: &[f64],
    ) -> Result<Vec<f64>, DynError> {
        use unicycle_codegen::constrained::{Step, SOLVE};
        use unicycle_dynamics::constrained::{on_constraints, solve};
        let dep = &self.shared.model.dependent_speeds;
        let n = self.n;
        let mut uu = [0.0; C];
        uu[..n].copy_from_slice(&u[..n]);
        let mut terms = None;
        for step in SOLVE {
            match (step, &terms) {
                (Step::Finite, _) => check_inputs(q, u, tau, (self.nq(), n), self.input_count())?,
                (Step::Terms, _) => {
                    let t = self.finite_outputs(RowId::ConstrainedTerms, q, u, tau, &[])?;
                    terms = Some(self.padded_terms::<C>(&t)?);
                }
                (Step::OnConstraints, Some((_, _, rows, _))) => {
                    let h = self.finite_outputs(RowId::Holonomic, q, &[], &[], &[])?;
                    on_constraints(&h, &rows[..dep.len()], &uu)?;
                }
                (Step::Eliminate, Some((mass, rhs, rows, bias))) => {
                    return solve(*mass, *rhs, rows, bias, dep).map(|x| x[..n].to_vec());
                }
                _ => break,
            }
        }
        Err(DynError::Degenerate {
            what: "the constrained solve's steps end without accelerations",
        })
    }

    /// The multipliers `λ` of accelerations `a` at capacity `C`: the runtime's `multipliers`
    /// over the tape of the constrained terms.
    fn multipliers_padded<const C: usize>(
        &self,
        q: &[f64],
        u: &[f64],
        a: &[f64],
        tau: &[f64],
    ) -> Result<Vec<f64>, DynError> {
        let (n, m) = (self.n, self.shared.model.dependent_speeds.len());
        let terms = self.finite_outputs(RowId::ConstrainedTerms, q, u, tau, &[])?;
        let (mass, rhs, rows, _) = self.padded_terms::<C>(&terms)?;
        let mut acc = [0.0; C];
        acc[..n].copy_from_slice(&a[..n]);
        unicycle_dynamics::constrained::multipliers(&mass, &rhs, &rows, m, &acc)
            .map(|l| l[..m].to_vec())
    }

    /// [`System::make_consistent`] at capacity `C`: the runtime's `complete` over the tapes.
    fn complete_padded<const C: usize>(
        &self,
        q: &mut [f64],
        u: &mut [f64],
    ) -> Result<f64, DynError> {
        let m = &self.shared.model;
        let n = self.n;
        let (mut qa, mut ua) = ([0.0; C], [0.0; C]);
        qa[..n].copy_from_slice(&q[..n]);
        ua[..n].copy_from_slice(&u[..n]);
        let copy = |out: &mut [f64], v: Vec<f64>| {
            for (o, x) in out.iter_mut().zip(v) {
                *o = x;
            }
        };
        let residual = unicycle_dynamics::constrained::complete(
            &m.dependent,
            &m.dependent_speeds,
            |q: &[f64; C], out| {
                copy(
                    out,
                    self.finite_outputs(RowId::Holonomic, &q[..n], &[], &[], &[])?,
                );
                Ok(())
            },
            |q: &[f64; C], out| {
                let j = self.finite_outputs(RowId::HolonomicJacobian, &q[..n], &[], &[], &[])?;
                copy(out, j);
                Ok(())
            },
            |q: &[f64; C], rows: &mut [[f64; C]]| {
                let a = self.finite_outputs(RowId::ConstraintMatrix, &q[..n], &[], &[], &[])?;
                for (r, row) in rows.iter_mut().enumerate() {
                    for (j, x) in row.iter_mut().enumerate() {
                        *x = if j < n {
                            a.get(r * n + j).copied().unwrap_or(f64::NAN)
                        } else {
                            0.0
                        };
                    }
                }
                Ok(())
            },
            &mut qa,
            &mut ua,
        )?;
        q[..n].copy_from_slice(&qa[..n]);
        u[..n].copy_from_slice(&ua[..n]);
        Ok(residual)
    }
}

impl System for Interpreted {
    fn name(&self) -> &str {
        &self.shared.model.name
    }
    fn coordinates(&self) -> Vec<&str> {
        let m = &self.shared.model;
        if !m.free.is_empty() {
            return self
                .shared
                .configuration
                .iter()
                .map(String::as_str)
                .collect();
        }
        m.coords[..self.n].iter().map(String::as_str).collect()
    }
    fn nq(&self) -> usize {
        self.n + self.shared.model.free.len()
    }
    fn speeds(&self) -> Vec<String> {
        self.shared.model.speed_names()[..self.n].to_vec()
    }
    fn quaternions(&self) -> Vec<usize> {
        let m = &self.shared.model;
        (0..m.free.len())
            .map(|f| m.pose_q_index(7 * f + 3))
            .collect()
    }
    fn inputs(&self) -> Vec<&str> {
        self.shared
            .model
            .inputs
            .iter()
            .map(String::as_str)
            .collect()
    }
    fn dof(&self) -> usize {
        self.n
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
            n: self.n,
            values: values.to_vec(),
            consts,
        })
    }
    fn dependent(&self) -> Vec<usize> {
        self.shared.model.dependent.clone()
    }
    fn dependent_speeds(&self) -> Vec<usize> {
        self.shared.model.dependent_speeds.clone()
    }
    /// A constrained model completes its state by the compiled runtime's algorithm, over the
    /// plan's tapes.
    fn make_consistent(&self, q: &mut [f64], u: &mut [f64]) -> Result<f64, DynError> {
        if !self.is_constrained() {
            return Ok(0.0);
        }
        if q.len() != self.n || u.len() != self.n {
            return Err(DynError::NonFinite {
                what: "q",
                index: q.len().min(u.len()),
            });
        }
        padded!(self.n, self.complete_padded(q, u))
    }
    fn holonomic_residual(&self, q: &[f64]) -> Result<f64, DynError> {
        if self.shared.model.dependent.is_empty() {
            return Ok(0.0);
        }
        let h = self.finite_outputs(RowId::Holonomic, q, &[], &[], &[])?;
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
    fn forward_dynamics(&self, q: &[f64], u: &[f64], tau: &[f64]) -> Result<Vec<f64>, DynError> {
        // Its steps check the inputs themselves (`Step::Finite`); no free joint has wheels.
        if self.is_constrained() {
            return self.constrained_forward_dynamics(q, u, tau);
        }
        check_inputs(q, u, tau, (self.nq(), self.n), self.input_count())?;
        unicycle_dynamics::check_unit(q, &self.quaternions())?;
        if let Some(t) = self.shared.find(RowId::ForwardDynamics) {
            // The articulated-body algorithm: a pivot that is not positive gives NaN.
            let x = self.run(t, &self.args(q, u, tau, &[]), |out| out.to_vec());
            return match x.iter().all(|v| v.is_finite()) {
                true => Ok(x),
                false => Err(DynError::NotPositiveDefinite),
            };
        }
        let nu = self.shared.upper.len();
        let (m, rhs) = self.run(
            self.shared.tape(RowId::MassAndRhs),
            &self.args(q, u, tau, &[]),
            |out| {
                (
                    self.symmetric(&out[..nu]),
                    nalgebra::DVector::from_column_slice(&out[nu..nu + self.n]),
                )
            },
        );
        let x = m
            .cholesky()
            .ok_or(DynError::NotPositiveDefinite)?
            .solve(&rhs);
        if x.iter().all(|v| v.is_finite()) {
            Ok(x.as_slice().to_vec())
        } else {
            Err(DynError::NotPositiveDefinite)
        }
    }
    fn mass_matrix(&self, q: &[f64]) -> DMatrix<f64> {
        self.run(
            self.shared.tape(RowId::MassMatrix),
            &self.args(q, &[], &[], &[]),
            |v| self.symmetric(v),
        )
    }
    fn inverse_dynamics(&self, q: &[f64], u: &[f64], udot: &[f64]) -> Vec<f64> {
        match self.shared.find(RowId::InverseDynamics) {
            Some(t) => self.run(t, &self.args(q, u, &[], udot), |v| v.to_vec()),
            None => unicycle_sim::system::inverse_by_rows(self, q, u, udot),
        }
    }
    fn energy(&self, q: &[f64], u: &[f64]) -> f64 {
        self.run(
            self.shared.tape(RowId::Energy),
            &self.args(q, u, &[], &[]),
            |v| v[0],
        )
    }
    fn contact_velocity(&self, q: &[f64], u: &[f64]) -> [f64; 2] {
        self.run(
            self.shared.tape(RowId::ContactVelocity),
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
    fn contact_force(&self, q: &[f64], u: &[f64], a: &[f64], tau: &[f64]) -> Option<[f64; 3]> {
        // The rolling contact's force: its three components among the reactions (a rail or
        // pin to the ground has none: lift-off and slipping do not apply to it). With wheels
        // the subtrees' forces include the wheels' contact forces: the multipliers of `a`,
        // as the generated code takes them.
        let k = 3 * self.shared.model.rolling_ground_joint()?;
        let lambda = match self.is_constrained() {
            true => padded!(self.n, self.multipliers_padded(q, u, a, tau)).ok()?,
            false => Vec::new(),
        };
        let args = Args {
            lambda: &lambda,
            ..self.args(q, u, tau, a)
        };
        let r = self.run(self.shared.tape(RowId::Reactions), &args, |r| {
            r.get(k..k + 3).map(|f| [f[0], f[1], f[2]])
        })?;
        r.iter().all(|v| v.is_finite()).then_some(r)
    }
    fn rhs(&self, q: &[f64], u: &[f64], tau: &[f64]) -> Vec<f64> {
        let nu = self.shared.upper.len();
        self.run(
            self.shared.tape(RowId::MassAndRhs),
            &self.args(q, u, tau, &[]),
            |out| out[nu..nu + self.n].to_vec(),
        )
    }
    fn rhs_jacobian(&self, q: &[f64], u: &[f64], tau: &[f64]) -> Option<ForwardDerivatives> {
        let (n, ni) = (self.n, self.input_count());
        let nn = n * n;
        let t = self.shared.find(RowId::RhsJacobian)?;
        Some(self.run(t, &self.args(q, u, tau, &[]), |v| {
            (
                DMatrix::from_fn(n, n, |r, c| v[r * n + c]),
                DMatrix::from_fn(n, n, |r, c| v[nn + r * n + c]),
                DMatrix::from_fn(n, ni, |r, c| v[2 * nn + r * ni + c]),
            )
        }))
    }
    fn mass_matrix_derivative(&self, q: &[f64], a: &[f64]) -> Option<DMatrix<f64>> {
        let t = self.shared.find(RowId::MassMatrixDerivative)?;
        Some(self.run(t, &self.args(q, &[], &[], a), |v| self.rows(v)))
    }
    fn forward_dynamics_derivatives(
        &self,
        q: &[f64],
        u: &[f64],
        tau: &[f64],
    ) -> Result<ForwardDerivatives, DynError> {
        check_inputs(q, u, tau, (self.nq(), self.n), self.input_count())?;
        unicycle_dynamics::check_unit(q, &self.quaternions())?;
        let Some(t) = self.shared.find(RowId::ForwardDynamicsDerivatives) else {
            return Err(DynError::Unavailable {
                function: RowId::ForwardDynamicsDerivatives.name(),
            });
        };
        // A pivot that is not positive gives NaN, as in `forward_dynamics`.
        let v = self.run(t, &self.args(q, u, tau, &[]), |out| out.to_vec());
        if !v.iter().all(|x| x.is_finite()) {
            return Err(DynError::NotPositiveDefinite);
        }
        let (n, ni, nn) = (self.n, self.input_count(), self.n * self.n);
        Ok((
            DMatrix::from_fn(n, n, |r, c| v[r * n + c]),
            DMatrix::from_fn(n, n, |r, c| v[nn + r * n + c]),
            DMatrix::from_fn(n, ni, |r, c| v[2 * nn + r * ni + c]),
        ))
    }
    fn inverse_dynamics_derivatives(
        &self,
        q: &[f64],
        u: &[f64],
        udot: &[f64],
    ) -> Option<(DMatrix<f64>, DMatrix<f64>)> {
        let t = self.shared.find(RowId::InverseDynamicsDerivatives)?;
        let v = self.run(t, &self.args(q, u, &[], udot), |out| out.to_vec());
        let (dq, du) = v.split_at(v.len() / 2);
        Some((self.rows(dq), self.rows(du)))
    }
    fn holonomic_gradient(&self, q: &[f64]) -> Result<DMatrix<f64>, DynError> {
        if self.shared.model.dependent.is_empty() {
            return Ok(DMatrix::zeros(0, self.n));
        }
        Ok(self.rows(&self.finite_outputs(RowId::HolonomicGradient, q, &[], &[], &[])?))
    }
    fn constraint_matrix(&self, q: &[f64]) -> Result<DMatrix<f64>, DynError> {
        Ok(self.rows(&self.finite_outputs(RowId::ConstraintMatrix, q, &[], &[], &[])?))
    }
    fn constraint_matrix_derivative(&self, q: &[f64], v: &[f64]) -> Result<DMatrix<f64>, DynError> {
        Ok(self.rows(&self.finite_outputs(RowId::ConstraintMatrixDerivative, q, &[], &[], v)?))
    }
    fn constraint_bias_jacobian(
        &self,
        q: &[f64],
        u: &[f64],
    ) -> Result<(DMatrix<f64>, DMatrix<f64>), DynError> {
        let j = self.finite_outputs(RowId::ConstraintBiasJacobian, q, u, &[], &[])?;
        let (dq, du) = j.split_at(j.len() / 2);
        Ok((self.rows(dq), self.rows(du)))
    }
}

/// The runtime's input check (non-finite entries, as `unicycle_dynamics::check_inputs`) and
/// the lengths.
fn check_inputs(
    q: &[f64],
    u: &[f64],
    tau: &[f64],
    (nq, n): (usize, usize),
    ni: usize,
) -> Result<(), DynError> {
    for (what, v, len) in [("q", q, nq), ("u", u, n), ("tau", tau, ni)] {
        if v.len() != len {
            return Err(DynError::NonFinite {
                what,
                index: v.len().min(len),
            });
        }
        if let Some(index) = v.iter().position(|x| !x.is_finite()) {
            return Err(DynError::NonFinite { what, index });
        }
    }
    Ok(())
}
