//! `unicycle sweep`: the eigenvalues of the linearization against one varied quantity (an
//! operating-point coordinate or speed, or a parameter), the stability boundaries found by
//! bisection and the stable intervals (`unicycle_sim::sweep`), as text, JSON or CSV and as an
//! SVG in the form of Meijaard et al.'s Fig. 3. Constrained models are linearized on their
//! constraint manifold, as `linearize` does.

use std::fmt::Write as _;
use std::path::PathBuf;

use clap::{Args, ValueEnum};
use serde_json::json;
use unicycle_sim::linearize::linearize as lin;
use unicycle_sim::sweep::{grid, sweep, Sweep};
use unicycle_sim::{Error, System};

use crate::report::sci;
use crate::run::{
    compiled, model_file_to_derive, model_name, pair, param_values, point, unknown, write_atomic,
};

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum SweepFormat {
    /// For people: the table, the crossings, the stable intervals in words.
    Text,
    /// One object: vary, values, eigenvalues, structural_zeros, unstable, crossings, stable.
    Json,
    /// One row per value: value, unstable, then re and im of each eigenvalue branch.
    Csv,
}

#[derive(Args, Debug)]
pub struct SweepArgs {
    /// Model: a bundled name (wheel, wheel_frame, unicycle, whipple) or a model file.
    pub model: String,
    /// The varied quantity and its range: a coordinate or speed as --at takes it
    /// (rear_wheel_dot, psi_dot, ...) or a parameter as --set takes it.
    #[arg(long, value_name = "NAME=FROM:TO")]
    pub vary: String,
    /// Number of evenly spaced values (both ends included).
    #[arg(long, default_value_t = 51)]
    pub steps: usize,
    /// The rest of the operating point (default 0), e.g. --at lean=0.
    #[arg(long = "at", value_name = "NAME=VALUE")]
    pub at: Vec<String>,
    /// Parameters, e.g. --set rR=0.35.
    #[arg(long = "set", value_name = "NAME=VALUE")]
    pub set: Vec<String>,
    /// Inputs at the operating point (default 0).
    #[arg(long = "input", value_name = "NAME=VALUE")]
    pub input: Vec<String>,
    #[arg(long, value_enum, default_value_t = SweepFormat::Text)]
    pub format: SweepFormat,
    /// Write the result to FILE instead of stdout.
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Also write the eigenvalue plot (SVG).
    #[arg(long, value_name = "FILE.svg")]
    pub plot: Option<PathBuf>,
}

/// What `--vary` names.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Varied {
    Coordinate(usize),
    Speed(usize),
    Parameter(usize),
}

/// `NAME=FROM:TO`.
fn range(arg: &str) -> Result<(&str, f64, f64), Error> {
    let bad = |why: &str| Error::Input(format!("--vary {arg}: {why} (expected NAME=FROM:TO)"));
    let (name, span) = arg.split_once('=').ok_or_else(|| bad("no '='"))?;
    let (a, b) = span
        .split_once(':')
        .ok_or_else(|| bad("no ':' in the range"))?;
    let num = |s: &str| {
        s.trim()
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| bad(&format!("'{s}' is not a finite number")))
    };
    let (from, to) = (num(a)?, num(b)?);
    if from == to {
        return Err(bad("the range is empty"));
    }
    Ok((name.trim(), from, to))
}

fn varied<S: System>(sys: &S, name: &str) -> Result<Varied, Error> {
    let coords = sys.coordinates();
    if let Some(k) = coords.iter().position(|c| *c == name) {
        return Ok(Varied::Coordinate(k));
    }
    if let Some(k) = name
        .strip_suffix("_dot")
        .and_then(|b| coords.iter().position(|c| *c == b))
    {
        return Ok(Varied::Speed(k));
    }
    if let Some(k) = sys.parameters().iter().position(|p| *p == name) {
        return Ok(Varied::Parameter(k));
    }
    Err(Error::Input(format!(
        "--vary: '{name}' is neither a coordinate, a speed (<coordinate>_dot) nor a parameter of {} (coordinates: {}; parameters: {})",
        sys.name(),
        coords.join(", "),
        sys.parameters().join(", ")
    )))
}

fn sweep_model<S: System>(a: &SweepArgs, base: S) -> Result<(), Error> {
    if !(2..=100_000).contains(&a.steps) {
        return Err(Error::Input(format!(
            "--steps {}: between 2 and 100000",
            a.steps
        )));
    }
    crate::run::distinct(&[a.out.as_deref(), a.plot.as_deref()], &a.model)?;
    let (name, from, to) = range(&a.vary)?;
    let params = param_values(&base, &a.set)?;
    let sys = base.with_params(&params)?;
    let what = varied(&sys, name)?;
    let x0 = point(&sys, &a.at, "--at")?;
    let input_names = sys.inputs();
    let mut tau = vec![0.0; sys.input_count()];
    for arg in &a.input {
        let (n, v) = pair(arg, "--input")?;
        let k = input_names.iter().position(|i| *i == n).ok_or_else(|| {
            Error::Input(format!(
                "--input {arg}: '{n}' is not an input of {} (inputs: {})",
                sys.name(),
                input_names.join(", ")
            ))
        })?;
        tau[k] = v;
    }
    let solved: std::cell::RefCell<Vec<(f64, unicycle_sim::State)>> = Default::default();
    let (dependent, dependent_speeds) = (sys.dependent(), sys.dependent_speeds());
    let a_at = |v: f64| -> Result<(Vec<String>, nalgebra::DMatrix<f64>), Error> {
        let mut x = x0.clone();
        let mut p = params.clone();
        match what {
            Varied::Coordinate(k) => x.q[k] = v,
            Varied::Speed(k) => x.u[k] = v,
            Varied::Parameter(k) => p[k] = v,
        }
        // Only a varied parameter needs the model rebuilt.
        let varied_model;
        let at = match what {
            Varied::Parameter(_) => {
                varied_model = sys.with_params(&p)?;
                &varied_model
            }
            _ => &sys,
        };
        // With constraints the dependent coordinates and speeds follow the varied value, by
        // continuation: Newton starts from the completed state of the nearest value done (a
        // closed loop's far configurations are out of reach of the first guess).
        if at.is_constrained() {
            let done = solved.borrow();
            let nearest = done
                .iter()
                .min_by(|(a, _), (b, _)| (a - v).abs().total_cmp(&(b - v).abs()));
            if let Some((_, prev)) = nearest {
                for &k in &dependent {
                    x.q[k] = prev.q[k];
                }
                for &k in &dependent_speeds {
                    x.u[k] = prev.u[k];
                }
            }
            drop(done);
            at.make_consistent(&mut x.q, &mut x.u)
                .map_err(|e| Error::Input(format!("{name} = {v}: no consistent state: {e}")))?;
            solved.borrow_mut().push((v, x.clone()));
        }
        let l = lin(at, &x.q, &x.u, &tau)?;
        Ok((l.states, l.a))
    };
    // The state names come with the first linearization.
    let (names, first) = a_at(from)?;
    let mut cache = Some((from, first));
    let values = grid(from, to, a.steps);
    let s = sweep(name, &values, &names, |v| match cache.take() {
        Some((w, m)) if w == v => Ok(m),
        _ => a_at(v).map(|(_, m)| m),
    })?;
    let text = match a.format {
        SweepFormat::Text => text(sys.name(), &names, &s),
        SweepFormat::Json => json_text(sys.name(), &names, &s),
        SweepFormat::Csv => csv_text(&s),
    };
    match &a.out {
        Some(path) => {
            write_atomic(path, text.as_bytes())?;
            eprintln!("wrote {}", path.display());
        }
        None => print!("{text}"),
    }
    if let Some(p) = &a.plot {
        write_atomic(
            p,
            unicycle_sim::output::sweep_plot(&s, sys.name())?.as_bytes(),
        )?;
        eprintln!("wrote {}", p.display());
    }
    Ok(())
}

/// A value with 12 significant digits (the crossings are located to ~1e-13 relative).
fn g12(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let s = format!("{v:.11e}");
    match s.split_once('e') {
        Some((m, e)) => {
            let e: i32 = e.parse().unwrap_or(0);
            if (-4..12).contains(&e) {
                let decimals = (11 - e).max(0) as usize;
                format!("{v:.decimals$}")
            } else {
                format!("{m}e{e}")
            }
        }
        None => s,
    }
}

fn text(model: &str, states: &[String], s: &Sweep) -> String {
    let mut t = format!(
        "# {model}: eigenvalues of A against {} from {} to {} ({} values); x = ({})\n",
        s.vary,
        g12(s.values[0]),
        g12(s.values[s.values.len() - 1]),
        s.values.len(),
        states.join(", ")
    );
    if !s.structural.is_empty() {
        let _ = writeln!(
            t,
            "# structural zeros (their columns of A vanish at every value; one zero eigenvalue each, left out below): {}",
            s.structural.join(", ")
        );
    }
    let _ = writeln!(t, "\n{:>14}  unstable  eigenvalues (re, im)", s.vary);
    for ((v, ev), n) in s.values.iter().zip(&s.eigenvalues).zip(&s.unstable) {
        let list: Vec<String> = ev
            .iter()
            .map(|(r, i)| {
                format!(
                    "{} {}{}i",
                    sci(*r, 4),
                    if *i < 0.0 { "-" } else { "+" },
                    sci(i.abs(), 4)
                )
            })
            .collect();
        let _ = writeln!(t, "{:>14}  {n:>8}  {}", g12(*v), list.join(", "));
    }
    if s.crossings.is_empty() {
        let _ = writeln!(t, "\nno stability boundary between the steps");
    } else {
        let _ = writeln!(t, "\nstability boundaries (bisection to 1e-12 relative):");
        for c in &s.crossings {
            let how = match c.kind {
                unicycle_sim::sweep::Kind::Real => "a real eigenvalue through zero".to_string(),
                unicycle_sim::sweep::Kind::Oscillatory => format!(
                    "a complex pair through the imaginary axis at {:.6} rad/s ({:.6} Hz)",
                    c.frequency,
                    c.frequency / std::f64::consts::TAU
                ),
            };
            let _ = writeln!(
                t,
                "  {} = {}: {how}; unstable eigenvalues {} below, {} above",
                s.vary,
                g12(c.value),
                c.unstable_below,
                c.unstable_above
            );
        }
    }
    let range = format!(
        "{} to {}",
        g12(s.values[0].min(s.values[s.values.len() - 1])),
        g12(s.values[0].max(s.values[s.values.len() - 1]))
    );
    if s.stable.is_empty() {
        let _ = writeln!(t, "\nunstable throughout {range}.");
    } else {
        let parts: Vec<String> = s
            .stable
            .iter()
            .map(|(a, b)| format!("from {} to {}", g12(*a), g12(*b)))
            .collect();
        let _ = writeln!(
            t,
            "\nstable for {} {} (of the range {range}).",
            s.vary,
            parts.join(" and ")
        );
    }
    t
}

fn json_text(model: &str, states: &[String], s: &Sweep) -> String {
    let zero = |v: f64| if v == 0.0 { 0.0 } else { v };
    let ev: Vec<Vec<[f64; 2]>> = s
        .eigenvalues
        .iter()
        .map(|e| e.iter().map(|(r, i)| [zero(*r), zero(*i)]).collect())
        .collect();
    let crossings: Vec<_> = s
        .crossings
        .iter()
        .map(|c| {
            json!({
                "value": c.value,
                "kind": c.kind.name(),
                "frequency": c.frequency,
                "unstable_below": c.unstable_below,
                "unstable_above": c.unstable_above,
            })
        })
        .collect();
    let v = json!({
        "model": model,
        "vary": s.vary,
        "state": states,
        "values": s.values,
        "eigenvalues": ev,
        "structural_zeros": s.structural,
        "unstable": s.unstable,
        "crossings": crossings,
        "stable": s.stable.iter().map(|(a, b)| [*a, *b]).collect::<Vec<_>>(),
    });
    format!("{v}\n")
}

fn csv_text(s: &Sweep) -> String {
    let n = s.eigenvalues.first().map_or(0, Vec::len);
    let mut t = format!("{},unstable", s.vary);
    for k in 0..n {
        let _ = write!(t, ",re{k},im{k}");
    }
    t.push('\n');
    for ((v, ev), u) in s.values.iter().zip(&s.eigenvalues).zip(&s.unstable) {
        let _ = write!(t, "{v},{u}");
        for (r, i) in ev {
            let _ = write!(t, ",{r},{i}");
        }
        t.push('\n');
    }
    t
}

fn sweep_compiled<const N: usize, const I: usize, D: unicycle_dynamics::Dynamics<N, I>>(
    a: &SweepArgs,
) -> Result<(), Error> {
    sweep_model(a, compiled::<N, I, D>()?)
}

pub fn run(a: &SweepArgs) -> Result<(), Error> {
    if let Some(p) = model_file_to_derive(&a.model)? {
        return sweep_model(a, p);
    }
    let name = model_name(&a.model)?;
    unicycle_dynamics::dispatch!(name, sweep_compiled(a)).unwrap_or_else(|| Err(unknown(&a.model)))
}
