//! The Symbolica side of a derivation: symbols of a model, expressions, `d/dt`, and the way
//! back to the backend-neutral [`Poly`]. Everything here lives on the CAS worker thread.
//!
//! sin and cos of each coordinate are independent symbols `s_q`, `c_q`; differentiation with
//! respect to `q` applies the chain rule (`d s_q/dq = c_q`, `d c_q/dq = -s_q`). Expressions
//! therefore stay polynomials, and the normal form of [`Poly`] (no `sin^2`) makes equality exact.

use std::collections::HashMap;

use symbolica::atom::{Atom, AtomCore, AtomView, Symbol};
use symbolica::coefficient::CoefficientView;
use symbolica::symbol;

use crate::error::Error;
use crate::expr::Ast;
use crate::ir::{Poly, Rational, Var};
use crate::model::{Model, Symbol as Name};

/// The symbols of one model, on the CAS thread.
pub struct Ctx<'m> {
    pub model: &'m Model,
    params: Vec<Atom>,
    sin: Vec<Atom>,
    cos: Vec<Atom>,
    coord: Vec<Atom>,
    rate: Vec<Atom>,
    accel: Vec<Atom>,
    input: Vec<Atom>,
    extra: Vec<Atom>,
    /// sin and cos of each parameter (constants: for rotations by parameter angles).
    sin_p: Vec<Atom>,
    cos_p: Vec<Atom>,
    syms: Syms,
    vars: HashMap<Symbol, Var>,
}

struct Syms {
    sin: Vec<Symbol>,
    cos: Vec<Symbol>,
    coord: Vec<Symbol>,
    rate: Vec<Symbol>,
}

/// A 3-vector of expressions.
pub type Vec3 = [Atom; 3];

impl<'m> Ctx<'m> {
    /// Creates the model's symbols.
    pub fn new(model: &'m Model) -> Ctx<'m> {
        let mut vars = HashMap::new();
        let mut mk = |name: String, v: Var| {
            let s = symbol!(&name);
            vars.insert(s, v);
            s
        };
        let np = model.params.len();
        // The declared parameters, then one constant per square root (numbered after them).
        let mut params: Vec<Symbol> = (0..np)
            .map(|i| {
                mk(
                    format!("unicycle::p_{}", model.params[i].name),
                    Var::Param(i),
                )
            })
            .collect();
        for k in 0..model.derived.len() {
            params.push(mk(format!("unicycle::root_{k}"), Var::Param(np + k)));
        }
        let nc = model.coords.len();
        let c = &model.coords;
        let sin: Vec<Symbol> = (0..nc)
            .map(|i| mk(format!("unicycle::s_{}", c[i]), Var::Sin(i)))
            .collect();
        let cos: Vec<Symbol> = (0..nc)
            .map(|i| mk(format!("unicycle::c_{}", c[i]), Var::Cos(i)))
            .collect();
        let coord: Vec<Symbol> = (0..nc)
            .map(|i| mk(format!("unicycle::q_{}", c[i]), Var::Coord(i)))
            .collect();
        let rate: Vec<Symbol> = (0..nc)
            .map(|i| mk(format!("unicycle::u_{}", c[i]), Var::Rate(i)))
            .collect();
        let accel: Vec<Symbol> = (0..nc)
            .map(|i| mk(format!("unicycle::a_{}", c[i]), Var::Accel(i)))
            .collect();
        let input: Vec<Symbol> = (0..model.inputs.len())
            .map(|i| mk(format!("unicycle::in_{}", model.inputs[i]), Var::Input(i)))
            .collect();
        let extra: Vec<Symbol> = model
            .moment_unknowns()
            .iter()
            .enumerate()
            .map(|(i, name)| mk(format!("unicycle::x_{name}"), Var::Extra(i)))
            .collect();
        let np = model.params.len();
        let sin_p: Vec<Symbol> = (0..np)
            .map(|i| {
                mk(
                    format!("unicycle::sp_{}", model.params[i].name),
                    Var::SinP(i),
                )
            })
            .collect();
        let cos_p: Vec<Symbol> = (0..np)
            .map(|i| {
                mk(
                    format!("unicycle::cp_{}", model.params[i].name),
                    Var::CosP(i),
                )
            })
            .collect();
        let atoms = |s: &[Symbol]| s.iter().map(|&s| Atom::var(s)).collect::<Vec<_>>();
        Ctx {
            model,
            params: atoms(&params),
            sin: atoms(&sin),
            cos: atoms(&cos),
            coord: atoms(&coord),
            rate: atoms(&rate),
            accel: atoms(&accel),
            input: atoms(&input),
            extra: atoms(&extra),
            sin_p: atoms(&sin_p),
            cos_p: atoms(&cos_p),
            syms: Syms {
                sin,
                cos,
                coord,
                rate,
            },
            vars,
        }
    }

    /// sin and cos of parameter `i` (constants).
    pub fn sin_p(&self, i: usize) -> Atom {
        self.sin_p[i].clone()
    }
    pub fn cos_p(&self, i: usize) -> Atom {
        self.cos_p[i].clone()
    }

    pub fn sin(&self, i: usize) -> Atom {
        self.sin[i].clone()
    }
    pub fn cos(&self, i: usize) -> Atom {
        self.cos[i].clone()
    }
    pub fn rate(&self, i: usize) -> Atom {
        self.rate[i].clone()
    }
    /// The `i`-th unknown reaction moment ([`Model::moment_unknowns`]).
    pub fn extra(&self, i: usize) -> Atom {
        self.extra[i].clone()
    }

    /// A model expression as an atom (names were checked when the model was loaded).
    pub fn atom(&self, ast: &Ast) -> Result<Atom, Error> {
        Ok(match ast {
            Ast::Num(r) => Atom::num(r.num) / Atom::num(r.den),
            Ast::Ident(name, _) => match self.model.lookup(name) {
                Some(Name::Param(i)) => self.params[i].clone(),
                Some(Name::Coord(i)) => self.coord[i].clone(),
                Some(Name::Rate(i)) => self.rate[i].clone(),
                Some(Name::Accel(i)) => self.accel[i].clone(),
                Some(Name::Input(i)) => self.input[i].clone(),
                None => return Err(Error::Derivation(format!("unknown symbol '{name}'"))),
            },
            Ast::Neg(a) => -self.atom(a)?,
            Ast::Add(a, b) => self.atom(a)? + self.atom(b)?,
            Ast::Sub(a, b) => self.atom(a)? - self.atom(b)?,
            Ast::Mul(a, b) => self.atom(a)? * self.atom(b)?,
            Ast::Div(a, b) => self.atom(a)? / self.atom(b)?,
            Ast::Pow(a, e) => self.atom(a)?.pow(Atom::num(*e as i64)),
            Ast::Call(f, args, _) if f == "sqrt" => match args.as_slice() {
                [a] => match self.model.derived_index(a) {
                    Some(k) => self.params[self.model.params.len() + k].clone(),
                    None => {
                        return Err(Error::Derivation(format!(
                            "sqrt of an unregistered expression in '{f}'"
                        )))
                    }
                },
                _ => return Err(Error::Derivation("sqrt takes one argument".into())),
            },
            Ast::Call(f, args, _) => match (f.as_str(), args.as_slice()) {
                (fname @ ("sin" | "cos"), [Ast::Ident(c, _)]) => match self.model.lookup(c) {
                    Some(Name::Coord(i)) if fname == "sin" => self.sin(i),
                    Some(Name::Coord(i)) => self.cos(i),
                    Some(Name::Param(i)) if fname == "sin" => self.sin_p(i),
                    Some(Name::Param(i)) => self.cos_p(i),
                    _ => return Err(Error::Derivation(format!("{f}({c}): not a coordinate"))),
                },
                _ => return Err(Error::Derivation(format!("unexpected call '{f}'"))),
            },
        })
    }

    pub fn vec3(&self, v: &[Ast; 3]) -> Result<Vec3, Error> {
        Ok([self.atom(&v[0])?, self.atom(&v[1])?, self.atom(&v[2])?])
    }

    /// ∂f/∂q_i, with sin and cos of q_i differentiated by the chain rule.
    pub fn d_coord(&self, f: &Atom, i: usize) -> Atom {
        f.derivative(self.syms.sin[i]) * &self.cos[i]
            - f.derivative(self.syms.cos[i]) * &self.sin[i]
            + f.derivative(self.syms.coord[i])
    }

    /// ∂f/∂u_i.
    pub fn d_rate(&self, f: &Atom, i: usize) -> Atom {
        f.derivative(self.syms.rate[i])
    }

    /// The total time derivative along the motion, over every coordinate and speed.
    pub fn dt(&self, f: &Atom) -> Atom {
        let mut out = Atom::num(0);
        for i in 0..self.model.coords.len() {
            out = out + self.d_coord(f, i) * &self.rate[i] + self.d_rate(f, i) * &self.accel[i];
        }
        out.expand()
    }

    /// Substitutes the contact speeds and accelerations by the rolling constraints.
    pub fn eliminate_contact(&self, f: &Atom, rates: &[(usize, Atom, Atom)]) -> Atom {
        let mut out = f.clone();
        for (k, rate, accel) in rates {
            out = out.replace(self.rate[*k].clone()).with(rate.clone());
            out = out.replace(self.accel[*k].clone()).with(accel.clone());
        }
        out.expand()
    }

    /// The normal form of an expression, as a backend-neutral polynomial.
    pub fn poly(&self, f: &Atom) -> Result<Poly, Error> {
        let e = f.expand();
        let mut p = Poly::zero();
        match e.as_view() {
            AtomView::Add(add) => {
                for t in add.iter() {
                    self.add_term(&mut p, t)?;
                }
            }
            t => self.add_term(&mut p, t)?,
        }
        Ok(p)
    }

    /// A polynomial back as an atom (to combine derived coefficients with expressions).
    pub fn poly_atom(&self, p: &Poly) -> Atom {
        let mut out = Atom::num(0);
        for (m, c) in &p.terms {
            let mut t = Atom::num(c.num) / Atom::num(c.den);
            for &(v, e) in m {
                let x = match v {
                    Var::Param(i) => self.params[i].clone(),
                    Var::Sin(i) => self.sin[i].clone(),
                    Var::Cos(i) => self.cos[i].clone(),
                    Var::Coord(i) => self.coord[i].clone(),
                    Var::Rate(i) => self.rate[i].clone(),
                    Var::Accel(i) => self.accel[i].clone(),
                    Var::Input(i) => self.input[i].clone(),
                    Var::Extra(i) => self.extra[i].clone(),
                    Var::SinP(i) => self.sin_p[i].clone(),
                    Var::CosP(i) => self.cos_p[i].clone(),
                    Var::InvP(i) => Atom::num(1) / &self.params[i],
                    // The expanded form has no wheels, whose multipliers these are.
                    Var::Multiplier(i) => Atom::var(symbol!(&format!("unicycle::lambda{i}"))),
                    // Nor free joints (structured form only).
                    Var::Pose(i) => Atom::var(symbol!(&format!("unicycle::pose{i}"))),
                };
                t *= x.pow(Atom::num(i64::from(e)));
            }
            out += t;
        }
        out
    }

    fn add_term(&self, p: &mut Poly, t: AtomView<'_>) -> Result<(), Error> {
        let mut coeff = Rational::ONE;
        let mut mono: Vec<(Var, u32)> = Vec::new();
        let factors: Vec<AtomView<'_>> = match t {
            AtomView::Mul(m) => m.iter().collect(),
            other => vec![other],
        };
        for f in factors {
            match f {
                AtomView::Num(_) => {
                    coeff = coeff.checked_mul(number(f)?).ok_or_else(|| {
                        Error::Derivation(format!(
                            "coefficient overflow in the term {t} of the expanded equations"
                        ))
                    })?
                }
                AtomView::Var(v) => mono.push((self.var(v.get_symbol())?, 1)),
                AtomView::Pow(pw) => {
                    let (base, exp) = pw.get_base_exp();
                    let e = number(exp)?;
                    let (AtomView::Var(v), true) = (base, e.den == 1 && e.num != 0) else {
                        return Err(Error::Derivation(format!("not a polynomial term: {t}")));
                    };
                    let var = self.var(v.get_symbol())?;
                    match (var, e.num > 0) {
                        (_, true) => mono.push((var, e.num as u32)),
                        // Negative powers only of parameters (the loader admits no other divisor).
                        (Var::Param(i), false) => {
                            mono.push((Var::InvP(i), e.num.unsigned_abs() as u32))
                        }
                        _ => return Err(Error::Derivation(format!("not a polynomial term: {t}"))),
                    }
                }
                _ => return Err(Error::Derivation(format!("not a polynomial term: {t}"))),
            }
        }
        mono.sort();
        p.add_reduced(mono, coeff)
            .ok_or_else(|| Error::Derivation("coefficient overflow".into()))
    }

    fn var(&self, s: Symbol) -> Result<Var, Error> {
        self.vars
            .get(&s)
            .copied()
            .ok_or_else(|| Error::Derivation(format!("unexpected symbol {s}")))
    }
}

fn number(v: AtomView<'_>) -> Result<Rational, Error> {
    let overflow = || {
        Error::Derivation(format!(
            "the coefficient {v} of the expanded equations does not fit 128-bit integers (derivation = \"structured\" keeps products of the model's numbers apart)"
        ))
    };
    if let AtomView::Num(n) = v {
        match n.get_coeff_view() {
            CoefficientView::Natural(num, den, 0, _) => {
                return Rational::new(i128::from(num), i128::from(den)).ok_or_else(overflow)
            }
            // A rational past 64 bits, read from its printed form `[-]n[/d]`.
            CoefficientView::Large(..) => {
                let text = v.to_string();
                let (num, den) = text.split_once('/').unwrap_or((&text, "1"));
                return match (num.parse::<i128>(), den.parse::<i128>()) {
                    (Ok(n), Ok(d)) => Rational::new(n, d).ok_or_else(overflow),
                    _ => Err(overflow()),
                };
            }
            _ => {}
        }
    }
    Err(Error::Derivation(format!("unsupported number {v}")))
}

/// A 4×4 homogeneous transform.
pub type Mat4 = [[Atom; 4]; 4];

pub fn identity() -> Mat4 {
    std::array::from_fn(|i| std::array::from_fn(|j| Atom::num(i64::from(i == j))))
}

pub fn mat_mul(a: &Mat4, b: &Mat4) -> Mat4 {
    std::array::from_fn(|i| {
        std::array::from_fn(|j| {
            let mut s = Atom::num(0);
            for k in 0..4 {
                s += &a[i][k] * &b[k][j];
            }
            s.expand()
        })
    })
}
