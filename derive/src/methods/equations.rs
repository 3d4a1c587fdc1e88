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
                // Generalized coordinates may stay (a slider enters polynomially); the contact
                // coordinates must have been eliminated.
                let bad = m.iter().find(|(v, _)| match v {
                    Var::Coord(k) => *k >= n,
                    Var::Extra(_) => true,
                    _ => false,
                });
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
                        eq.forces[i].add_term(m.clone(), -*c).ok_or_else(ovf)?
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

    /// Row `i` as one polynomial, `Σ_j M_ij u̇_j + C_i + G_i − Q_i`.
    pub fn row(&self, i: usize) -> Option<Poly> {
        let mut p = self.coriolis[i].clone();
        for (j, m) in self.mass[i].iter().enumerate() {
            for (mono, c) in &m.terms {
                let mut t = mono.clone();
                t.push((Var::Accel(j), 1));
                t.sort();
                p.add_term(t, *c)?;
            }
        }
        for (m, c) in &self.gravity[i].terms {
            p.add_term(m.clone(), *c)?;
        }
        p.sub(&self.forces[i])
    }

    /// The entries of row `i`, named: `M[i,j]`, `C[i]`, `G[i]`, `Q[i]`.
    fn entries(&self, i: usize) -> Vec<(String, &Poly)> {
        let q = &self.names.coords;
        let mut out: Vec<(String, &Poly)> = (0..self.n)
            .map(|j| (format!("M[{},{}]", q[i], q[j]), &self.mass[i][j]))
            .collect();
        out.push((format!("C[{}]", q[i]), &self.coriolis[i]));
        out.push((format!("G[{}]", q[i]), &self.gravity[i]));
        out.push((format!("Q[{}]", q[i]), &self.forces[i]));
        out
    }

    /// The canonical text: one line per entry, fixed order, fixed term order.
    pub fn canonical(&self) -> String {
        let q = &self.names.coords[..self.n];
        let mut s = String::new();
        let _ = writeln!(s, "# {}: equations of motion", self.model);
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

/// The first entry where two sets of equations differ, and its first differing term:
/// `row psi, C[psi]: term Iw1*theta_dot*phi_dot*cos(theta) is 0 by lagrange, 1 by newton_euler`.
pub fn first_difference(a: &Equations, b: &Equations) -> Option<String> {
    if a.n != b.n {
        return Some(format!("{} rows against {}", a.n, b.n));
    }
    for i in 0..a.n {
        for ((name, pa), (_, pb)) in a.entries(i).into_iter().zip(b.entries(i)) {
            if pa == pb {
                continue;
            }
            let zero = crate::ir::Rational::ZERO;
            let term = pa
                .terms
                .keys()
                .chain(pb.terms.keys())
                .filter(|m| pa.terms.get(*m) != pb.terms.get(*m))
                .min()?;
            let ca = pa.terms.get(term).copied().unwrap_or(zero);
            let cb = pb.terms.get(term).copied().unwrap_or(zero);
            let mut unit = Poly::zero();
            unit.terms.insert(term.clone(), crate::ir::Rational::ONE);
            return Some(format!(
                "row {}, {name}: the coefficient of {} is {ca} by {} but {cb} by {}",
                a.names.coords[i],
                unit.display(&a.names),
                a.method.slug(),
                b.method.slug()
            ));
        }
    }
    None
}
