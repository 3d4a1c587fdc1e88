//! The derived equations of motion `M(q) u̇ + C(q, u) + G(q) = Q(q, τ)` and their canonical
//! text form, which the snapshot tests and `unicycle derive --out` share.

use std::fmt::Write as _;

use crate::error::Error;
use crate::ir::{Names, Poly, Var};

/// Which method produced a set of equations.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    Lagrange,
    NewtonEuler,
}

impl Method {
    pub fn slug(self) -> &'static str {
        match self {
            Method::Lagrange => "lagrange",
            Method::NewtonEuler => "newton_euler",
        }
    }
}

/// Equations of motion for the generalized coordinates of a model, rows in thesis order.
#[derive(Clone, Debug)]
pub struct Equations {
    pub model: String,
    pub method: Method,
    pub names: Names,
    /// Number of generalized coordinates (rows).
    pub n: usize,
    /// `mass[i][j]`, the coefficient of `u̇_j` in row `i`.
    pub mass: Vec<Vec<Poly>>,
    /// Velocity-dependent terms (Coriolis, centrifugal, gyroscopic).
    pub coriolis: Vec<Poly>,
    /// Terms that depend on the coordinates only (gravity).
    pub gravity: Vec<Poly>,
    /// Generalized forces of the inputs.
    pub forces: Vec<Poly>,
}

impl Equations {
    /// Splits each row `M u̇ + C + G − Q` by its accelerations, speeds and inputs.
    pub fn from_rows(
        model: &str,
        method: Method,
        names: Names,
        rows: &[Poly],
    ) -> Result<Equations, Error> {
        let n = rows.len();
        let mut eq = Equations {
            model: model.to_string(),
            method,
            names,
            n,
            mass: vec![vec![Poly::zero(); n]; n],
            coriolis: vec![Poly::zero(); n],
            gravity: vec![Poly::zero(); n],
            forces: vec![Poly::zero(); n],
        };
        for (i, row) in rows.iter().enumerate() {
            for (m, c) in &row.terms {
                let accel: Vec<usize> = m
                    .iter()
                    .filter_map(|&(v, _)| if let Var::Accel(k) = v { Some(k) } else { None })
                    .collect();
                let bad = m
                    .iter()
                    .find(|(v, _)| matches!(v, Var::Coord(_) | Var::Extra(_)));
                if let Some(&(v, _)) = bad {
                    return Err(Error::Derivation(format!(
                        "row {} still holds {} after elimination",
                        eq.names.coords[i],
                        eq.names.var(v)
                    )));
                }
                let ovf = || Error::Derivation("coefficient overflow".into());
                match accel.as_slice() {
                    [] if m.iter().any(|(v, _)| matches!(v, Var::Input(_))) => {
                        eq.forces[i].add_term(m.clone(), c.neg()).ok_or_else(ovf)?
                    }
                    [] if m.iter().any(|(v, _)| matches!(v, Var::Rate(_))) => {
                        eq.coriolis[i].add_term(m.clone(), *c).ok_or_else(ovf)?
                    }
                    [] => eq.gravity[i].add_term(m.clone(), *c).ok_or_else(ovf)?,
                    [k] if m.iter().any(|&(v, e)| v == Var::Accel(*k) && e == 1) => {
                        let rest: Vec<_> = m
                            .iter()
                            .copied()
                            .filter(|(v, _)| *v != Var::Accel(*k))
                            .collect();
                        if rest
                            .iter()
                            .any(|(v, _)| matches!(v, Var::Rate(_) | Var::Input(_)))
                        {
                            return Err(Error::Derivation(
                                "a row is not linear in the accelerations".into(),
                            ));
                        }
                        eq.mass[i][*k].add_term(rest, *c).ok_or_else(ovf)?
                    }
                    _ => {
                        return Err(Error::Derivation(
                            "a row is not linear in the accelerations".into(),
                        ))
                    }
                }
            }
        }
        Ok(eq)
    }

    /// The canonical text: one line per entry, fixed order, fixed term order.
    pub fn canonical(&self) -> String {
        let q = &self.names.coords[..self.n];
        let mut s = String::new();
        let _ = writeln!(
            s,
            "# {}: equations of motion by {}",
            self.model,
            self.method.slug()
        );
        let _ = writeln!(
            s,
            "# M(q) q_ddot + C(q, q_dot) + G(q) = Q(q, tau); rows and columns in thesis order"
        );
        let _ = writeln!(s, "coordinates: {}", q.join(", "));
        for i in 0..self.n {
            for j in 0..self.n {
                let _ = writeln!(
                    s,
                    "M[{},{}] = {}",
                    q[i],
                    q[j],
                    self.mass[i][j].display(&self.names)
                );
            }
        }
        for i in 0..self.n {
            let _ = writeln!(s, "C[{}] = {}", q[i], self.coriolis[i].display(&self.names));
        }
        for i in 0..self.n {
            let _ = writeln!(s, "G[{}] = {}", q[i], self.gravity[i].display(&self.names));
        }
        for i in 0..self.n {
            let _ = writeln!(s, "Q[{}] = {}", q[i], self.forces[i].display(&self.names));
        }
        s
    }
}
