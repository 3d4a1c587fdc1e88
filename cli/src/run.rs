//! `unicycle simulate` and `unicycle linearize`: parse names and values against the compiled
//! model, run, write the files. Everything here uses the generated runtime, not the CAS.

use std::path::{Path, PathBuf};

use clap::{Args, ValueEnum};
use unicycle_dynamics::Dynamics;
use unicycle_sim::linearize::{eigenvalues, linearize as lin};
use unicycle_sim::lqr::Lqr;
use unicycle_sim::output::{plot, Table};
use unicycle_sim::{Compiled, Controller, Error, Method, Options, State, System, ZeroTorque};

/// An output error of the derive crate's writers as the simulation's error type.
fn output_error(e: unicycle_derive::Error) -> Error {
    match e {
        unicycle_derive::Error::Io { path, message } => Error::Io {
            path: path.display().to_string(),
            message,
        },
        other => Error::Input(other.to_string()),
    }
}

/// Writes a whole file or nothing (see `unicycle_derive::output::write_atomic`).
pub(crate) fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), Error> {
    unicycle_derive::output::write_atomic(path, bytes).map_err(output_error)
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum ControllerKind {
    /// No torques.
    None,
    /// LQR about the rest state at zero coordinates and speeds, on all of the model's inputs
    /// (default weights; the regulated states and the closed-loop eigenvalues are printed).
    Lqr,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum MethodKind {
    /// Fixed-step RK4 with step --dt.
    Rk4,
    /// Adaptive Dormand–Prince 5(4), output every --dt.
    Dopri,
}

#[derive(Args, Debug)]
pub struct SimulateArgs {
    /// Model: a bundled model's name (wheel, unicycle, whipple, ...), a model file or a URDF.
    pub model: String,
    /// A parameter by its thesis symbol, e.g. --set R=0.3 --set Iw1=0.02.
    #[arg(long = "set", value_name = "NAME=VALUE")]
    pub set: Vec<String>,
    /// An initial coordinate or speed, e.g. --init theta=0.1 --init psi_dot=5 (also x, y).
    #[arg(long = "init", value_name = "NAME=VALUE")]
    pub init: Vec<String>,
    #[arg(long, value_name = "T")]
    pub t_end: f64,
    /// Output step (the RK4 step).
    #[arg(long, value_name = "DT")]
    pub dt: f64,
    #[arg(long, value_name = "FILE.csv")]
    pub out: PathBuf,
    /// Inputs during the run: none (zero torques) or an LQR about the rest state.
    #[arg(long, value_enum, default_value_t = ControllerKind::None)]
    pub controller: ControllerKind,
    /// A constant input added to the controller's, e.g. --input F=0.5.
    #[arg(long = "input", value_name = "NAME=VALUE")]
    pub input: Vec<String>,
    /// Inputs over time, added to the controller's: a CSV with a header `t,NAME,...` (a
    /// column per input it sets), times increasing; linear between rows, held after the last.
    #[arg(long = "inputs", value_name = "FILE.csv")]
    pub inputs: Option<PathBuf>,
    /// LQR weight of a state (a coordinate or `<coordinate>_dot`), e.g. --q-weight s=100;
    /// a state named here is regulated (0 leaves it out). Default: 10 on coordinates, 1 on speeds.
    #[arg(long = "q-weight", value_name = "STATE=W")]
    pub q_weight: Vec<String>,
    /// LQR weight of an input, e.g. --r-weight F=1. Default: 100.
    #[arg(long = "r-weight", value_name = "INPUT=W")]
    pub r_weight: Vec<String>,
    #[arg(long, value_name = "FILE.svg")]
    pub plot: Option<PathBuf>,
    /// Coordinates to plot, comma separated (default: all but the spin angles psi, eta).
    #[arg(long, value_name = "NAMES", value_delimiter = ',')]
    pub plot_angles: Vec<String>,
    #[arg(long, value_enum, default_value_t = MethodKind::Rk4)]
    pub method: MethodKind,
    /// Relative tolerance of --method dopri (absolute: 1e-3 of it).
    #[arg(long, default_value_t = 1e-9)]
    pub rtol: f64,
    /// Friction coefficient: stop when |F_t| > mu N (default: only N > 0 is checked).
    #[arg(long)]
    pub mu: Option<f64>,
    /// Also write a self-contained 3D animation (HTML, opens offline; add #t=SECONDS to the
    /// address to open paused at that time).
    #[arg(long, value_name = "FILE.html")]
    pub animate: Option<PathBuf>,
}

#[derive(Args, Debug)]
pub struct LinearizeArgs {
    /// Model: a bundled model's name (wheel, unicycle, whipple, ...), a model file or a URDF.
    pub model: String,
    #[arg(long = "set", value_name = "NAME=VALUE")]
    pub set: Vec<String>,
    /// The operating point: coordinates and speeds, e.g. --at psi_dot=10 (default 0).
    #[arg(long = "at", value_name = "NAME=VALUE")]
    pub at: Vec<String>,
    /// Inputs at the operating point, e.g. --input tau2=0.1 (default 0).
    #[arg(long = "input", value_name = "NAME=VALUE")]
    pub input: Vec<String>,
    /// text (aligned, for people) or json (one object: state, inputs, A, B, eigenvalues).
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
    /// Write the result to FILE instead of stdout (for a model file that is derived
    /// in-process, Symbolica's licence banner goes to stdout).
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Format {
    Text,
    Json,
}

/// The compiled model a name, or a model file with a compiled model's exact text, refers to.
pub(crate) fn model_name(arg: &str) -> Result<&'static str, Error> {
    if is_path(arg) {
        return compiled_from(&model_at(Path::new(arg))?.source).ok_or_else(|| unknown(arg));
    }
    unicycle_dynamics::MODELS
        .into_iter()
        .find(|m| *m == arg)
        .ok_or_else(|| unknown(arg))
}

pub(crate) fn unknown(arg: &str) -> Error {
    Error::Input(format!(
        "unknown model '{arg}': the runtime has {} compiled in (a new model file must be generated into unicycle-dynamics first)",
        unicycle_dynamics::MODELS.join(", ")
    ))
}

pub(crate) fn pair<'a>(arg: &'a str, flag: &str) -> Result<(&'a str, f64), Error> {
    let (name, value) = arg
        .split_once('=')
        .ok_or_else(|| Error::Input(format!("{flag} {arg}: expected NAME=VALUE")))?;
    let v: f64 = value
        .trim()
        .parse()
        .map_err(|_| Error::Input(format!("{flag} {arg}: '{value}' is not a number")))?;
    if !v.is_finite() {
        return Err(Error::Input(format!(
            "{flag} {arg}: the value must be finite"
        )));
    }
    Ok((name.trim(), v))
}

/// The model with `--set` applied.
fn params<S: System>(base: &S, set: &[String]) -> Result<S, Error> {
    base.with_params(&param_values(base, set)?)
}

/// The parameter values (in the model's order) after `--set`.
pub(crate) fn param_values<S: System>(base: &S, set: &[String]) -> Result<Vec<f64>, Error> {
    let names = base.parameters();
    let mut values = base.param_values();
    for a in set {
        let (name, v) = pair(a, "--set")?;
        let k = names.iter().position(|n| *n == name).ok_or_else(|| {
            Error::Input(format!(
                "--set {a}: '{name}' is not a parameter of {} (parameters: {})",
                base.name(),
                names.join(", ")
            ))
        })?;
        values[k] = v;
    }
    Ok(values)
}

/// The state `--init`/`--at` name, completed on the constraint manifold (and said so) for a
/// constrained model.
pub fn state<S: System>(sys: &S, init: &[String], flag: &str) -> Result<State, Error> {
    let mut x = point(sys, init, flag)?;
    let coords = sys.coordinates();
    if sys.is_constrained() {
        let residual = sys.make_consistent(&mut x.q, &mut x.u).map_err(|e| {
            Error::Input(format!(
                "{flag}: no consistent state of {} near the one given: {e}",
                sys.name()
            ))
        })?;
        eprintln!(
            "{}: consistent state from the constraints (dependent coordinates and speeds solved; holonomic residual {}): {}",
            sys.name(),
            crate::report::sci(residual, 2),
            coords
                .iter()
                .zip(&x.q)
                .map(|(c, v)| format!("{c} = {v:.6}"))
                .chain(sys.speeds().iter().zip(&x.u).map(|(c, v)| format!("{c} = {v:.6}")))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    Ok(x)
}

/// The coordinates and speeds named by `--init`/`--at` (the rest zero, a free joint's
/// quaternion the identity), as given.
pub fn point<S: System>(sys: &S, init: &[String], flag: &str) -> Result<State, Error> {
    let coords = sys.coordinates();
    let speeds = sys.speeds();
    let mut x = State::new(&sys.neutral(), &vec![0.0; sys.dof()]);
    for a in init {
        let (name, v) = pair(a, flag)?;
        if let Some(k) = coords.iter().position(|c| *c == name) {
            x.q[k] = v;
        } else if let Some(k) = speeds.iter().position(|c| *c == name) {
            x.u[k] = v;
        } else if let Some(k) = sys.contact_coordinates().iter().position(|c| *c == name) {
            x.xy[k] = v;
        } else {
            let all: Vec<&str> = coords
                .iter()
                .copied()
                .chain(sys.contact_coordinates())
                .collect();
            let speeds = match sys.quaternions().is_empty() {
                true => "<coordinate>_dot".to_string(),
                false => speeds.join(", "),
            };
            return Err(Error::Input(format!(
                "{flag} {a}: '{name}' is not a coordinate of {} (coordinates: {}; speeds: {speeds})",
                sys.name(),
                all.join(", ")
            )));
        }
    }
    // A free joint's quaternion as typed (`--init base_qx=0.0998 --init base_qw=0.995`) is
    // made unit, saying so: the dynamics refuse one off by more than 1e-6.
    for k in sys.quaternions() {
        let n = x.q[k..k + 4].iter().map(|v| v * v).sum::<f64>().sqrt();
        if !(n.is_finite() && n > 0.0) {
            return Err(Error::Input(format!(
                "{flag}: the quaternion {} is zero",
                coords[k..k + 4].join(", ")
            )));
        }
        if (n - 1.0).abs() > 1e-12 {
            for v in &mut x.q[k..k + 4] {
                *v /= n;
            }
            eprintln!(
                "{}: {flag}: quaternion {} normalized (its norm was {n})",
                sys.name(),
                coords[k..k + 4].join(", ")
            );
        }
    }
    Ok(x)
}

/// Either controller behind one type, plus the inputs given by `--input` and `--inputs`.
struct Ctrl {
    law: Law,
    /// Constant inputs (zero where none is given).
    constant: Vec<f64>,
    series: Option<Series>,
}

enum Law {
    None(ZeroTorque),
    Lqr(Box<Lqr>),
}

impl Controller for Ctrl {
    fn torque(&mut self, t: f64, q: &[f64], u: &[f64], tau: &mut [f64]) {
        match &mut self.law {
            Law::None(c) => c.torque(t, q, u, tau),
            Law::Lqr(c) => c.torque(t, q, u, tau),
        }
        for (out, c) in tau.iter_mut().zip(&self.constant) {
            *out += c;
        }
        if let Some(s) = &self.series {
            s.add(t, tau);
        }
    }
}

/// Inputs over time from a CSV: per input column, values at increasing times.
struct Series {
    times: Vec<f64>,
    /// (input index, its values at `times`).
    columns: Vec<(usize, Vec<f64>)>,
}

impl Series {
    /// Reads `path` against the model's inputs; errors name the file, line and column.
    fn read(path: &Path, inputs: &[&str]) -> Result<Series, Error> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        let at =
            |line: usize, what: String| Error::Input(format!("{}:{line}: {what}", path.display()));
        let mut lines = text
            .lines()
            .enumerate()
            .filter(|(_, l)| !l.trim().is_empty());
        let Some((_, header)) = lines.next() else {
            return Err(at(1, "empty: expected a header t,INPUT,...".into()));
        };
        let names: Vec<&str> = header.split(',').map(str::trim).collect();
        if names.first() != Some(&"t") {
            return Err(at(1, "the first column must be t".into()));
        }
        let mut columns = Vec::new();
        for name in &names[1..] {
            let k = inputs.iter().position(|i| i == name).ok_or_else(|| {
                at(
                    1,
                    format!(
                        "'{}' is not an input (inputs: {})",
                        unicycle_derive::escape::line(name),
                        inputs.join(", ")
                    ),
                )
            })?;
            columns.push((k, Vec::new()));
        }
        let mut times: Vec<f64> = Vec::new();
        for (n, line) in lines {
            let cells: Vec<&str> = line.split(',').map(str::trim).collect();
            if cells.len() != names.len() {
                return Err(at(
                    n + 1,
                    format!("{} values, the header has {}", cells.len(), names.len()),
                ));
            }
            let num = |c: usize| -> Result<f64, Error> {
                cells[c]
                    .parse::<f64>()
                    .ok()
                    .filter(|v| v.is_finite())
                    .ok_or_else(|| {
                        at(
                            n + 1,
                            format!(
                                "column {}: '{}' is not a finite number",
                                c + 1,
                                unicycle_derive::escape::line(cells[c])
                            ),
                        )
                    })
            };
            let t = num(0)?;
            if times.last().is_some_and(|&p| t <= p) {
                return Err(at(n + 1, format!("time {t} does not increase")));
            }
            times.push(t);
            for (c, (_, v)) in columns.iter_mut().enumerate() {
                v.push(num(c + 1)?);
            }
        }
        if times.is_empty() {
            return Err(at(2, "no rows after the header".into()));
        }
        Ok(Series { times, columns })
    }

    /// Adds the inputs at time `t` to `tau`.
    fn add(&self, t: f64, tau: &mut [f64]) {
        let n = self.times.len();
        let k = self.times.partition_point(|&s| s <= t);
        for (i, v) in &self.columns {
            let x = if k == 0 {
                v[0]
            } else if k >= n {
                v[n - 1]
            } else {
                let (t0, t1) = (self.times[k - 1], self.times[k]);
                v[k - 1] + (v[k] - v[k - 1]) * (t - t0) / (t1 - t0)
            };
            if let Some(out) = tau.get_mut(*i) {
                *out += x;
            }
        }
    }
}

/// `Err` when two outputs of a run, or an output and the model file, are one file.
pub(crate) fn distinct(outputs: &[Option<&Path>], model: &str) -> Result<(), Error> {
    let outs: Vec<&Path> = outputs.iter().flatten().copied().collect();
    let file = model_file(model);
    unicycle_derive::output::distinct_outputs(&outs, &[file.as_path()]).map_err(output_error)
}

fn simulate_model<S: System>(a: &SimulateArgs, base: S) -> Result<(), Error> {
    distinct(
        &[
            Some(a.out.as_path()),
            a.plot.as_deref(),
            a.animate.as_deref(),
        ],
        &a.model,
    )?;
    let sys: S = params(&base, &a.set)?;
    let x0 = state(&sys, &a.init, "--init")?;
    let coords = sys.coordinates();
    if let Some(bad) = a.plot_angles.iter().find(|n| !coords.contains(&n.as_str())) {
        return Err(Error::Input(format!(
            "--plot-angles: '{bad}' is not a coordinate of {} (coordinates: {})",
            sys.name(),
            coords.join(", ")
        )));
    }
    if a.controller != ControllerKind::Lqr && !(a.q_weight.is_empty() && a.r_weight.is_empty()) {
        return Err(Error::Input(
            "--q-weight and --r-weight weigh the LQR: add --controller lqr".into(),
        ));
    }
    let law = match a.controller {
        ControllerKind::None => Law::None(ZeroTorque),
        ControllerKind::Lqr => {
            let weights = |list: &[String], flag: &str| -> Result<Vec<(String, f64)>, Error> {
                list.iter()
                    .map(|w| pair(w, flag).map(|(n, v)| (n.to_string(), v)))
                    .collect()
            };
            let over = unicycle_sim::lqr::Overrides {
                states: weights(&a.q_weight, "--q-weight")?,
                inputs: weights(&a.r_weight, "--r-weight")?,
            };
            let l = Lqr::design_weighted(
                &sys,
                &sys.neutral(),
                unicycle_sim::lqr::Weights::default(),
                &over,
            )?;
            eprintln!(
                "LQR on {}; closed-loop eigenvalues: {}",
                l.names.join(", "),
                l.closed_loop
                    .iter()
                    .map(|(re, im)| format!("{re:.3}{im:+.3}i"))
                    .collect::<Vec<_>>()
                    .join(", ")
            );
            for (state, why) in &l.left_out {
                eprintln!("LQR leaves out {state}: {why}");
            }
            eprint!("LQR gain (inputs = -K (x - x0)):\n{}", l.gain_table());
            Law::Lqr(Box::new(l))
        }
    };
    let inputs = sys.inputs();
    let mut constant = vec![0.0; sys.input_count()];
    for arg in &a.input {
        let (name, v) = pair(arg, "--input")?;
        let k = inputs.iter().position(|i| *i == name).ok_or_else(|| {
            Error::Input(format!(
                "--input {arg}: '{name}' is not an input of {} (inputs: {})",
                sys.name(),
                inputs.join(", ")
            ))
        })?;
        constant[k] += v;
    }
    let series = match &a.inputs {
        Some(p) => Some(Series::read(p, &inputs)?),
        None => None,
    };
    let given = !a.input.is_empty() || series.is_some();
    let mut ctrl = Ctrl {
        law,
        constant,
        series,
    };
    let method = match a.method {
        MethodKind::Rk4 => Method::Rk4,
        MethodKind::Dopri => Method::DormandPrince {
            rtol: a.rtol,
            atol: 1e-3 * a.rtol,
        },
    };
    let opts = Options {
        t_end: a.t_end,
        dt: a.dt,
        method,
        mu: a.mu,
    };
    let mut table = Table::default();
    table.header.push("t".into());
    table.header.extend(coords.iter().map(|c| c.to_string()));
    // The contact point's coordinates, by the model's own names (none for a fixed base).
    let contact = sys.contact_coordinates();
    let nc = contact.len();
    table.header.extend(contact.iter().map(|c| c.to_string()));
    table.header.extend(sys.speeds());
    table.header.push("energy".into());
    if let Some(dir) = a.out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| Error::Io {
            path: dir.display().to_string(),
            message: e.to_string(),
        })?;
    }
    // Every sample streams to the CSV; memory holds only a decimated copy for the plot and the
    // animation (at most KEPT rows), so it stays flat however long the run.
    let io = output_error;
    let mut csv = unicycle_derive::output::Streamed::create(&a.out).map_err(io)?;
    csv.write_all(format!("{}\n", table.header.join(",")).as_bytes())
        .map_err(io)?;
    let mut kept = Decimated::new();
    let mut written = 0usize;
    let mut drift = 0.0f64;
    let constrained = sys.is_constrained();
    let mut line = String::new();
    // Progress on stderr for runs that take a while: a line every few seconds of wall time.
    let started = std::time::Instant::now();
    let mut told = 0u64;
    let result = unicycle_sim::simulate(&sys, &mut ctrl, x0, &opts, |s| {
        let secs = started.elapsed().as_secs();
        if secs >= 3 && secs / 3 > told {
            told = secs / 3;
            eprintln!(
                "simulating {}: t = {:.3} of {} s ({:.0} %), {secs} s so far",
                sys.name(),
                s.t,
                a.t_end,
                100.0 * s.t / a.t_end
            );
        }
        let mut row = Vec::with_capacity(2 * s.state.q.len() + 4);
        row.push(s.t);
        row.extend(&s.state.q);
        row.extend(&s.state.xy[..nc]);
        row.extend(&s.state.u);
        row.push(s.energy);
        line.clear();
        for (k, v) in row.iter().enumerate() {
            if k > 0 {
                line.push(',');
            }
            line.push_str(&v.to_string());
        }
        line.push('\n');
        csv.write_all(line.as_bytes()).map_err(io)?;
        written += 1;
        if constrained {
            // The holonomic constraint along the motion (the ODE keeps A u = 0, not h).
            drift = drift.max(
                sys.holonomic_residual(&s.state.q)
                    .map_err(|e| Error::Input(e.to_string()))?,
            );
        }
        kept.push(row);
        Ok(())
    });
    // The samples up to a stop are written too: they show how the motion got there.
    table.rows = kept.into_rows();
    if written > 0 {
        csv.commit().map_err(io)?;
        eprintln!("wrote {} ({written} samples)", a.out.display());
        if let Some(p) = &a.plot {
            let angles: Vec<&str> = if a.plot_angles.is_empty() {
                let spins = sys.spin_coordinates();
                coords
                    .iter()
                    .enumerate()
                    .filter(|(k, _)| !spins.contains(k))
                    .map(|(_, c)| *c)
                    .collect()
            } else {
                a.plot_angles.iter().map(String::as_str).collect()
            };
            write_atomic(p, plot(&table, &angles, sys.name())?.as_bytes())?;
            eprintln!("wrote {}", p.display());
        }
    }
    if let (Some(path), false) = (&a.animate, table.rows.is_empty()) {
        let page = animation(a, &sys, &table)?;
        write_atomic(path, page.as_bytes())?;
        eprintln!("wrote {}", path.display());
    }
    let summary = result?;
    let last_t = table.rows.last().map_or(0.0, |r| r[0]);
    if constrained {
        eprintln!(
            "holonomic drift along the motion: max |h| = {} m",
            crate::report::sci(drift, 2)
        );
    }
    let normal = if summary.min_normal.is_finite() {
        format!("the smallest normal force was {:.4} N", summary.min_normal)
    } else {
        "no ground reaction is computed for this model".to_string()
    };
    eprintln!(
        "simulated {last_t} s of {}: {} samples, {} evaluations of the dynamics; the energy changed by at most {} J ({}); {normal}",
        sys.name(),
        summary.samples,
        summary.evaluations,
        crate::report::sci(summary.max_energy_drift, 3),
        if matches!(a.controller, ControllerKind::None) && !given {
            "no inputs act: the integration error, and the work of the model's own dampers or loads if it has any"
        } else {
            "the work of the torques and the integration error"
        },
    );
    Ok(())
}

/// Samples kept for the plot and the animation: every `stride`-th one, the stride doubling
/// (every other kept row dropped) whenever [`Decimated::KEPT`] are held, and always the last.
struct Decimated {
    rows: Vec<Vec<f64>>,
    stride: usize,
    seen: usize,
    last: Option<Vec<f64>>,
}

impl Decimated {
    const KEPT: usize = 20_000;

    fn new() -> Decimated {
        Decimated {
            rows: Vec::new(),
            stride: 1,
            seen: 0,
            last: None,
        }
    }

    fn push(&mut self, row: Vec<f64>) {
        if self.rows.len() == Self::KEPT {
            // The kept rows are samples 0, s, 2s, ...: keeping every other one leaves 0, 2s, ...
            let mut k = 0;
            self.rows.retain(|_| {
                k += 1;
                k % 2 == 1
            });
            self.stride *= 2;
        }
        if self.seen.is_multiple_of(self.stride) {
            self.rows.push(row);
            self.last = None;
        } else {
            self.last = Some(row);
        }
        self.seen += 1;
    }

    fn into_rows(mut self) -> Vec<Vec<f64>> {
        self.rows.extend(self.last);
        self.rows
    }
}

/// The model file of a model argument: the path itself (a model file or a URDF), or
/// `models/<name>.toml`.
pub(crate) fn model_file(arg: &str) -> PathBuf {
    let p = Path::new(arg);
    if p.extension().is_some_and(|e| e == "toml" || e == "urdf") && p.is_file() {
        return p.to_path_buf();
    }
    let stem = p.file_stem().and_then(|s| s.to_str()).unwrap_or(arg);
    crate::models_dir().join(format!("{stem}.toml"))
}

/// The animation page of a simulated run (the table's rows: t, q, x, y, u, energy).
fn animation<S: System>(a: &SimulateArgs, sys: &S, table: &Table) -> Result<String, Error> {
    let file = model_file(&a.model);
    let model = unicycle_derive::Model::load(&file).map_err(|e| Error::Input(e.to_string()))?;
    let by_name = sys.param_values();
    let names = sys.parameters();
    let values: Vec<f64> = model
        .params
        .iter()
        .map(|p| {
            names
                .iter()
                .position(|n| *n == p.name)
                .map(|k| by_name[k])
                .ok_or_else(|| {
                    Error::Input(format!(
                        "{}: parameter '{}' is not in the compiled model",
                        file.display(),
                        p.name
                    ))
                })
        })
        .collect::<Result<_, _>>()?;
    let nc = sys.contact_coordinates().len();
    let rows: Vec<(f64, Vec<f64>)> = table
        .rows
        .iter()
        .map(|r| {
            // q, then the contact point (the origin for a fixed base).
            let n = sys.nq();
            let mut v = r[1..n + 1].to_vec();
            v.extend(&r[n + 1..n + 1 + nc]);
            v.resize(n + 2, 0.0);
            (r[0], v)
        })
        .collect();
    crate::animate::page(&model, &values, &rows).map_err(Error::Input)
}

/// A compiled model with its default parameters.
pub(crate) fn compiled<const N: usize, const I: usize, D: Dynamics<N, I>>(
) -> Result<Compiled<D, N, I>, Error> {
    Compiled::with_defaults().map_err(|e| Error::Input(format!("{}: {e}", D::NAME)))
}

fn simulate_compiled<const N: usize, const I: usize, D: Dynamics<N, I>>(
    a: &SimulateArgs,
) -> Result<(), Error> {
    simulate_model(a, compiled::<N, I, D>()?)
}

fn linearize_compiled<const N: usize, const I: usize, D: Dynamics<N, I>>(
    a: &LinearizeArgs,
) -> Result<(), Error> {
    linearize_model(a, compiled::<N, I, D>()?)
}

/// Whether a model argument names a file (a path, or `*.toml`) rather than a compiled model.
pub fn is_path(arg: &str) -> bool {
    arg.contains(['/', '\\'])
        || arg.ends_with(".toml")
        || (!unicycle_dynamics::MODELS.contains(&arg) && Path::new(arg).is_file())
}

/// The compiled model generated from exactly this model file text, if any.
fn compiled_from(text: &str) -> Option<&'static str> {
    let h = unicycle_codegen::registry::sha256_hex(text);
    unicycle_dynamics::MODELS
        .into_iter()
        .zip(unicycle_dynamics::SOURCE_SHA256)
        .find(|(_, s)| *s == h)
        .map(|(m, _)| m)
}

/// A model file, loaded; a path that is not a readable regular file is an error (the model
/// that runs is always the one named).
fn model_at(p: &Path) -> Result<unicycle_derive::Model, Error> {
    let bad = |m: String| Error::Input(format!("{}: {m}", p.display()));
    let meta = std::fs::metadata(p).map_err(|e| bad(format!("no such model file ({e})")))?;
    if !meta.is_file() {
        return Err(bad("not a regular file".into()));
    }
    unicycle_derive::Model::load(p).map_err(|e| Error::Input(e.to_string()))
}

/// A model argument that is a model file whose text is not that of a compiled model: it is
/// derived in-process (both methods and their check) and interpreted. A file with exactly the
/// text a compiled model was generated from runs that model (`Ok(None)`), wherever it lies.
pub(crate) fn model_file_to_derive(
    arg: &str,
) -> Result<Option<crate::interpreted::Interpreted>, Error> {
    if !is_path(arg) {
        return Ok(None);
    }
    let p = Path::new(arg);
    let model = model_at(p)?;
    if compiled_from(&model.source).is_some() {
        return Ok(None);
    }
    let d = unicycle_derive::derive_as(&model, None).map_err(|e| Error::Input(e.to_string()))?;
    eprintln!(
        "{}: derived in-process (its text is not that of a model compiled into the runtime): evaluated by interpreting the generated code's plan",
        p.display()
    );
    crate::interpreted::prepare(&d)
        .map(Some)
        .map_err(Error::Input)
}

pub fn simulate(a: &SimulateArgs) -> Result<(), Error> {
    if let Some(p) = model_file_to_derive(&a.model)? {
        return simulate_model(a, p);
    }
    let name = model_name(&a.model)?;
    unicycle_dynamics::dispatch!(name, simulate_compiled(a))
        .unwrap_or_else(|| Err(unknown(&a.model)))
}

fn linearize_model<S: System>(a: &LinearizeArgs, base: S) -> Result<(), Error> {
    distinct(&[a.out.as_deref()], &a.model)?;
    let sys: S = params(&base, &a.set)?;
    let x = state(&sys, &a.at, "--at")?;
    let input_names = sys.inputs();
    let mut tau = vec![0.0; sys.input_count()];
    for arg in &a.input {
        let (name, v) = pair(arg, "--input")?;
        let k = input_names.iter().position(|n| *n == name).ok_or_else(|| {
            Error::Input(format!(
                "--input {arg}: '{name}' is not an input of {} (inputs: {})",
                sys.name(),
                input_names.join(", ")
            ))
        })?;
        tau[k] = v;
    }
    // With wheel constraints: in the independent coordinates and speeds (the state is on
    // the constraints: `state` completed it).
    let l = lin(&sys, &x.q, &x.u, &tau)?;
    let (states, inputs, a_m, b_m) = (l.states, l.inputs, l.a, l.b);
    let ev = crate::report::sorted(eigenvalues(&a_m)?);
    let (am, bm) = (|r, c| a_m[(r, c)], |r, c| b_m[(r, c)]);
    let s = match a.format {
        Format::Text => {
            crate::report::linearization_text(sys.name(), &states, &inputs, am, bm, &ev)
        }
        Format::Json => {
            crate::report::linearization_json(sys.name(), &states, &inputs, am, bm, &ev)
        }
    };
    match &a.out {
        Some(path) => {
            write_atomic(path, s.as_bytes())?;
            eprintln!("wrote {}", path.display());
        }
        None => print!("{s}"),
    }
    Ok(())
}

pub fn linearize(a: &LinearizeArgs) -> Result<(), Error> {
    if let Some(p) = model_file_to_derive(&a.model)? {
        return linearize_model(a, p);
    }
    let name = model_name(&a.model)?;
    unicycle_dynamics::dispatch!(name, linearize_compiled(a))
        .unwrap_or_else(|| Err(unknown(&a.model)))
}
