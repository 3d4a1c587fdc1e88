//! Model expressions into graph nodes, and the 3-vector and 3×3 algebra the algorithms
//! are written in.

use super::*;

impl Builder<'_> {
    pub(super) fn ast(&mut self, a: &Ast) -> Result<Id, Error> {
        Ok(match a {
            Ast::Num(r) => self.g.num(*r),
            Ast::Ident(name, _) => {
                let v = match self.model.lookup(name) {
                    Some(Symbol::Param(i)) => Var::Param(i),
                    Some(Symbol::Coord(i)) => Var::Coord(i),
                    Some(Symbol::Rate(i)) => Var::Rate(i),
                    Some(Symbol::Accel(i)) => Var::Accel(i),
                    Some(Symbol::Input(i)) => Var::Input(i),
                    None => return Err(Error::Derivation(format!("unknown symbol '{name}'"))),
                };
                self.g.var(v)
            }
            Ast::Neg(x) => {
                let x = self.ast(x)?;
                self.g.neg(x)
            }
            Ast::Add(x, y) => {
                let (x, y) = (self.ast(x)?, self.ast(y)?);
                self.g.add(x, y)
            }
            Ast::Sub(x, y) => {
                let (x, y) = (self.ast(x)?, self.ast(y)?);
                self.g.sub(x, y)
            }
            Ast::Mul(x, y) => {
                let (x, y) = (self.ast(x)?, self.ast(y)?);
                self.g.mul(x, y)
            }
            Ast::Div(x, y) => {
                let x = self.ast(x)?;
                let y = self.inverse(y)?;
                self.g.mul(x, y)
            }
            Ast::Pow(x, e) => {
                let x = self.ast(x)?;
                let mut p = self.g.one();
                for _ in 0..*e {
                    p = self.g.mul(p, x);
                }
                p
            }
            Ast::Call(f, args, _) => match (f.as_str(), args.as_slice()) {
                ("sqrt", [r]) => match self.model.derived_index(r) {
                    Some(k) => self.g.var(Var::Param(self.model.params.len() + k)),
                    None => {
                        return Err(Error::Derivation(
                            "sqrt of an unregistered expression".into(),
                        ))
                    }
                },
                (fname @ ("sin" | "cos"), [Ast::Ident(c, _)]) => match self.model.lookup(c) {
                    Some(Symbol::Coord(i)) if fname == "sin" => self.g.var(Var::Sin(i)),
                    Some(Symbol::Coord(i)) => self.g.var(Var::Cos(i)),
                    Some(Symbol::Param(i)) if fname == "sin" => self.g.var(Var::SinP(i)),
                    Some(Symbol::Param(i)) => self.g.var(Var::CosP(i)),
                    _ => return Err(Error::Derivation(format!("{f}({c}): not a coordinate"))),
                },
                _ => return Err(Error::Derivation(format!("unexpected call '{f}'"))),
            },
        })
    }

    /// `1 / a` for a divisor (the loader admits numbers and powers of positive parameters).
    pub(super) fn inverse(&mut self, a: &Ast) -> Result<Id, Error> {
        Ok(match a {
            Ast::Num(r) => {
                let inv = Rational::new(r.den, r.num)
                    .ok_or_else(|| Error::Derivation("division by zero".into()))?;
                self.g.num(inv)
            }
            Ast::Ident(name, _) => match self.model.lookup(name) {
                Some(Symbol::Param(i)) => self.g.var(Var::InvP(i)),
                _ => return Err(Error::Derivation(format!("division by '{name}'"))),
            },
            Ast::Neg(x) => {
                let x = self.inverse(x)?;
                self.g.neg(x)
            }
            Ast::Mul(x, y) => {
                let (x, y) = (self.inverse(x)?, self.inverse(y)?);
                self.g.mul(x, y)
            }
            Ast::Div(x, y) => {
                let (x, y) = (self.inverse(x)?, self.ast(y)?);
                self.g.mul(x, y)
            }
            Ast::Pow(x, e) => {
                let x = self.inverse(x)?;
                let mut p = self.g.one();
                for _ in 0..*e {
                    p = self.g.mul(p, x);
                }
                p
            }
            _ => return Err(Error::Derivation("unsupported divisor".into())),
        })
    }

    pub(super) fn vec3(&mut self, v: &[Ast; 3]) -> Result<V3, Error> {
        Ok([self.ast(&v[0])?, self.ast(&v[1])?, self.ast(&v[2])?])
    }

    /// Every acceleration set to zero (the bias parts of accelerations).
    /// The state-dependent nodes some roots reach: what their code costs, roughly.
    pub(super) fn cost(&self, roots: &[Id]) -> usize {
        self.g
            .reachable(roots)
            .into_iter()
            .filter(|&id| !self.g.is_constant(id))
            .count()
    }

    pub(super) fn no_accel(&mut self) -> HashMap<Var, Id> {
        let z = self.g.zero();
        (0..self.model.coords.len())
            .map(|i| (Var::Accel(i), z))
            .collect()
    }

    pub(super) fn zeros(&mut self) -> V3 {
        let z = self.g.zero();
        [z; 3]
    }

    pub(super) fn identity(&mut self) -> M3 {
        let (z, o) = (self.g.zero(), self.g.one());
        std::array::from_fn(|i| std::array::from_fn(|j| if i == j { o } else { z }))
    }

    pub(super) fn mat_vec(&mut self, m: &M3, v: &V3) -> V3 {
        std::array::from_fn(|i| self.g.dot(&m[i], v))
    }

    /// `mᵀ v`.
    pub(super) fn mat_t_vec(&mut self, m: &M3, v: &V3) -> V3 {
        std::array::from_fn(|i| {
            let col = [m[0][i], m[1][i], m[2][i]];
            self.g.dot(&col, v)
        })
    }

    pub(super) fn mat_mul(&mut self, a: &M3, b: &M3) -> M3 {
        std::array::from_fn(|i| {
            std::array::from_fn(|j| {
                let col = [b[0][j], b[1][j], b[2][j]];
                self.g.dot(&a[i], &col)
            })
        })
    }

    pub(super) fn add3(&mut self, a: &V3, b: &V3) -> V3 {
        std::array::from_fn(|i| self.g.add(a[i], b[i]))
    }

    pub(super) fn sub3(&mut self, a: &V3, b: &V3) -> V3 {
        std::array::from_fn(|i| self.g.sub(a[i], b[i]))
    }

    pub(super) fn scale3(&mut self, k: Id, a: &V3) -> V3 {
        std::array::from_fn(|i| self.g.mul(k, a[i]))
    }

    pub(super) fn cross(&mut self, a: &V3, b: &V3) -> V3 {
        std::array::from_fn(|i| {
            let (j, k) = ((i + 1) % 3, (i + 2) % 3);
            let x = self.g.mul(a[j], b[k]);
            let y = self.g.mul(a[k], b[j]);
            self.g.sub(x, y)
        })
    }

    pub(super) fn dt3(&mut self, a: &V3) -> Result<V3, Error> {
        Ok([self.g.dt(a[0])?, self.g.dt(a[1])?, self.g.dt(a[2])?])
    }

    pub(super) fn partial3(&mut self, a: &V3, v: Var) -> Result<V3, Error> {
        Ok([
            self.g.partial(a[0], v)?,
            self.g.partial(a[1], v)?,
            self.g.partial(a[2], v)?,
        ])
    }

    pub(super) fn subst3(&mut self, a: &V3, map: &HashMap<Var, Id>) -> V3 {
        let r = self.g.substitute(a, map);
        [r[0], r[1], r[2]]
    }
}
