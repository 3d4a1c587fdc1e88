//! The backend-neutral result of a derivation: exact sparse polynomials.
//!
//! Every quantity of the thesis' models (mass matrix, bias vectors, energy, contact rates) is a
//! polynomial with rational coefficients in the parameters, sin and cos of the coordinates, the
//! generalized speeds, accelerations and inputs. In the normal form used here no monomial holds
//! `sin(q)^2` (it is rewritten as `1 - cos(q)^2`), so two expressions are equal exactly when
//! their term maps are equal. No CAS type appears here: codegen and tests link only this.

use std::collections::BTreeMap;
use std::fmt::{self, Write as _};

/// An exact rational `num / den`, `den > 0`, in lowest terms. 128 bits each way: numbers as
/// scripts write them (`6.02214076e23`, `1.2345678901234567e-05`, integers past 2^63) are
/// exact, and products of a few such stay exact; what overflows is reported, never rounded.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Rational {
    pub num: i128,
    pub den: i128,
}

fn gcd(a: i128, b: i128) -> i128 {
    let (mut a, mut b) = (a.unsigned_abs(), b.unsigned_abs());
    while b != 0 {
        (a, b) = (b, a % b);
    }
    // At most |i128::MIN| = 2^127, only for gcd(MIN, 0) or gcd(MIN, MIN), which `new` refuses.
    i128::try_from(a).unwrap_or(i128::MAX)
}

impl Rational {
    pub const ZERO: Rational = Rational { num: 0, den: 1 };
    pub const ONE: Rational = Rational { num: 1, den: 1 };

    /// Builds `num / den` in lowest terms; `None` when `den == 0` or a part is `i128::MIN`
    /// (whose negation would not fit).
    pub fn new(num: i128, den: i128) -> Option<Rational> {
        if den == 0 || num == i128::MIN || den == i128::MIN {
            return None;
        }
        let g = gcd(num, den).max(1);
        let (mut n, mut d) = (num / g, den / g);
        if d < 0 {
            (n, d) = (-n, -d);
        }
        Some(Rational { num: n, den: d })
    }

    pub fn integer(n: i64) -> Rational {
        Rational {
            num: i128::from(n),
            den: 1,
        }
    }

    /// Reads a number as scripts write it, exactly: `12`, `0.25`, `.5`, `1e5`, `2.5E-3`,
    /// `1.2345678901234567e-05`, `0.0000000000000001`, `18446744073709551614`. `Err` says why
    /// a number is refused: malformed, or an exact value outside 128-bit numerators and
    /// denominators (such as `1e-40`; a parameter holds any double).
    pub fn parse_number(s: &str) -> Result<Rational, String> {
        let (mantissa, exp) = match s.find(['e', 'E']) {
            Some(k) => (&s[..k], &s[k + 1..]),
            None => (s, "0"),
        };
        let (int, frac) = mantissa.split_once('.').unwrap_or((mantissa, ""));
        let digits_only = |t: &str| t.bytes().all(|b| b.is_ascii_digit());
        let exp_digits = exp.strip_prefix(['+', '-']).unwrap_or(exp);
        if int.is_empty() && frac.is_empty()
            || !digits_only(int)
            || !digits_only(frac)
            || exp_digits.is_empty()
            || !digits_only(exp_digits)
        {
            return Err("malformed number".into());
        }
        let too_large =
            || "its exact value does not fit 128-bit numerator and denominator".to_string();
        // value = digits × 10^(exp − |frac|), digits without their leading zeros.
        let digits = format!("{int}{frac}");
        let digits = digits.trim_start_matches('0');
        let trailing = digits.len() - digits.trim_end_matches('0').len();
        let digits = &digits[..digits.len() - trailing];
        if digits.is_empty() {
            return Ok(Rational::ZERO);
        }
        let exp: i64 = match exp.parse::<i64>() {
            Ok(e) if e.abs() <= 1000 => e,
            _ => return Err(too_large()),
        };
        let scale = exp - frac.len() as i64 + trailing as i64;
        if digits.len() > 39 || scale.abs() > 38 {
            return Err(too_large());
        }
        let m: i128 = digits.parse().map_err(|_| too_large())?;
        let ten = 10i128.pow(scale.unsigned_abs() as u32);
        let r = if scale >= 0 {
            m.checked_mul(ten).and_then(|n| Rational::new(n, 1))
        } else {
            Rational::new(m, ten)
        };
        r.ok_or_else(too_large)
    }

    pub fn to_f64(self) -> f64 {
        self.num as f64 / self.den as f64
    }

    pub fn is_zero(self) -> bool {
        self.num == 0
    }

    /// `self · o`, `None` on overflow (factors cross-reduced first).
    pub fn checked_mul(self, o: Rational) -> Option<Rational> {
        let g1 = gcd(self.num, o.den).max(1);
        let g2 = gcd(o.num, self.den).max(1);
        Rational::new(
            (self.num / g1).checked_mul(o.num / g2)?,
            (self.den / g2).checked_mul(o.den / g1)?,
        )
    }

    /// `self + o`, `None` on overflow.
    pub fn checked_add(self, o: Rational) -> Option<Rational> {
        let g = gcd(self.den, o.den).max(1);
        let (a, b) = (self.den / g, o.den / g);
        Rational::new(
            self.num
                .checked_mul(b)?
                .checked_add(o.num.checked_mul(a)?)?,
            self.den.checked_mul(b)?,
        )
    }
}

impl fmt::Display for Rational {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.den == 1 {
            write!(f, "{}", self.num)
        } else {
            write!(f, "{}/{}", self.num, self.den)
        }
    }
}

/// A variable of the result polynomials. Indices refer to the model's lists: parameters,
/// coordinates (generalized first, then contact), inputs.
impl std::ops::Neg for Rational {
    type Output = Rational;

    fn neg(self) -> Rational {
        Rational {
            num: -self.num,
            den: self.den,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Var {
    Param(usize),
    Sin(usize),
    Cos(usize),
    /// A coordinate appearing outside sin/cos (only the contact point x, y in positions).
    Coord(usize),
    Rate(usize),
    Accel(usize),
    Input(usize),
    /// An unknown of a derivation, such as a reaction force of Newton–Euler.
    Extra(usize),
    /// sin and cos of a parameter (a constant angle, e.g. of a tilted axis): parameter-only,
    /// reduced like those of a coordinate (`sin² = 1 − cos²`).
    SinP(usize),
    CosP(usize),
    /// The reciprocal of a parameter (declared positive), for division by parameters.
    InvP(usize),
    /// A multiplier `λ_k` of the wheels' constraints (`M u̇ = Q − C − G + Aᵀ λ`): per wheel the
    /// ground's force on it at the contact, an argument of the reactions of a model with wheels.
    Multiplier(usize),
    /// A free joint's configuration at the instant, constant in time: `7 f + k` is component
    /// `k` of free joint `f`'s `[x, y, z, qx, qy, qz, qw]`. Its motion is carried by the
    /// joint's six local coordinates (zero at the instant), whose rates are the joint's speeds
    /// (see `Model::free`).
    Pose(usize),
}

impl Var {
    /// The variable as one number (its kind, then its index): distinct variables, distinct
    /// codes.
    pub fn code(self) -> u64 {
        let (kind, i) = match self {
            Var::Param(i) => (0u64, i),
            Var::Sin(i) => (1, i),
            Var::Cos(i) => (2, i),
            Var::Coord(i) => (3, i),
            Var::Rate(i) => (4, i),
            Var::Accel(i) => (5, i),
            Var::Input(i) => (6, i),
            Var::Extra(i) => (7, i),
            Var::SinP(i) => (8, i),
            Var::CosP(i) => (9, i),
            Var::InvP(i) => (10, i),
            Var::Multiplier(i) => (11, i),
            Var::Pose(i) => (12, i),
        };
        (kind << 56) | (i as u64 & ((1 << 56) - 1))
    }
}

/// One write per variable: graph nodes and derivative memos are hashed by the million.
impl std::hash::Hash for Var {
    fn hash<H: std::hash::Hasher>(&self, state: &mut H) {
        state.write_u64(self.code());
    }
}

/// A monomial: variables with positive exponents, sorted by variable.
pub type Monomial = Vec<(Var, u32)>;

/// The product of two monomials: their sorted lists merged, exponents of a shared variable
/// added.
fn product(a: &Monomial, b: &Monomial) -> Monomial {
    let mut out = Vec::with_capacity(a.len() + b.len());
    let (mut i, mut j) = (0, 0);
    while i < a.len() && j < b.len() {
        match a[i].0.cmp(&b[j].0) {
            std::cmp::Ordering::Less => {
                out.push(a[i]);
                i += 1;
            }
            std::cmp::Ordering::Greater => {
                out.push(b[j]);
                j += 1;
            }
            std::cmp::Ordering::Equal => {
                out.push((a[i].0, a[i].1 + b[j].1));
                i += 1;
                j += 1;
            }
        }
    }
    out.extend_from_slice(&a[i..]);
    out.extend_from_slice(&b[j..]);
    debug_assert!(out.windows(2).all(|w| w[0].0 < w[1].0), "unsorted monomial");
    out
}

/// A polynomial in normal form: monomial → non-zero coefficient, in a fixed order.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Poly {
    pub terms: BTreeMap<Monomial, Rational>,
}

/// Names for printing a polynomial.
#[derive(Clone, Debug, Default)]
pub struct Names {
    pub params: Vec<String>,
    pub coords: Vec<String>,
    pub inputs: Vec<String>,
    pub extras: Vec<String>,
    /// The speeds' names, where they are not `<coordinate>_dot` (a free joint's `base_vx`);
    /// empty: every speed is.
    pub speeds: Vec<String>,
    /// The free joints' configuration components (`base_x`, ..., `base_qw`).
    pub poses: Vec<String>,
}

impl Names {
    pub fn var(&self, v: Var) -> String {
        let get =
            |list: &[String], i: usize| list.get(i).cloned().unwrap_or_else(|| format!("?{i}"));
        match v {
            Var::Param(i) => get(&self.params, i),
            Var::Sin(i) => format!("sin({})", get(&self.coords, i)),
            Var::Cos(i) => format!("cos({})", get(&self.coords, i)),
            Var::Coord(i) => get(&self.coords, i),
            Var::Rate(i) => match self.speeds.get(i) {
                Some(s) => s.clone(),
                None => format!("{}_dot", get(&self.coords, i)),
            },
            Var::Accel(i) => match self.speeds.get(i) {
                Some(s) => format!("{s}_dot"),
                None => format!("{}_ddot", get(&self.coords, i)),
            },
            Var::Input(i) => get(&self.inputs, i),
            Var::Extra(i) => get(&self.extras, i),
            Var::SinP(i) => format!("sin({})", get(&self.params, i)),
            Var::CosP(i) => format!("cos({})", get(&self.params, i)),
            Var::InvP(i) => format!("(1/{})", get(&self.params, i)),
            Var::Multiplier(i) => format!("lambda{i}"),
            Var::Pose(i) => get(&self.poses, i),
        }
    }
}

/// Numeric values of every variable kind, for evaluation.
pub struct Values<'a> {
    pub params: &'a [f64],
    /// Coordinates (generalized, then contact).
    pub coords: &'a [f64],
    pub rates: &'a [f64],
    pub accels: &'a [f64],
    pub inputs: &'a [f64],
    pub extras: &'a [f64],
}

impl Values<'_> {
    fn get(&self, v: Var) -> f64 {
        let at = |s: &[f64], i: usize| s.get(i).copied().unwrap_or(f64::NAN);
        match v {
            Var::Param(i) => at(self.params, i),
            Var::Sin(i) => at(self.coords, i).sin(),
            Var::Cos(i) => at(self.coords, i).cos(),
            Var::Coord(i) => at(self.coords, i),
            Var::Rate(i) => at(self.rates, i),
            Var::Accel(i) => at(self.accels, i),
            Var::Input(i) => at(self.inputs, i),
            Var::Extra(i) => at(self.extras, i),
            Var::SinP(i) => at(self.params, i).sin(),
            Var::CosP(i) => at(self.params, i).cos(),
            Var::InvP(i) => 1.0 / at(self.params, i),
            // Not in a derivation's polynomials (only in the reactions of the graph).
            Var::Multiplier(_) => f64::NAN,
            // Free joints derive in structured form only (no polynomials).
            Var::Pose(_) => f64::NAN,
        }
    }
}

impl Var {
    /// A parameter or a function of parameters only: a constant of the motion, hoisted by the
    /// code generator.
    pub fn is_parameter(self) -> bool {
        matches!(
            self,
            Var::Param(_) | Var::SinP(_) | Var::CosP(_) | Var::InvP(_)
        )
    }
}

impl Poly {
    pub fn zero() -> Poly {
        Poly::default()
    }

    pub fn is_zero(&self) -> bool {
        self.terms.is_empty()
    }

    /// Adds `c · m` to the polynomial, dropping terms that cancel.
    pub fn add_term(&mut self, m: Monomial, c: Rational) -> Option<()> {
        if c.is_zero() {
            return Some(());
        }
        match self.terms.entry(m) {
            std::collections::btree_map::Entry::Vacant(e) => {
                e.insert(c);
            }
            std::collections::btree_map::Entry::Occupied(mut e) => {
                let sum = e.get().checked_add(c)?;
                if sum.is_zero() {
                    e.remove();
                } else {
                    *e.get_mut() = sum;
                }
            }
        }
        Some(())
    }

    /// Adds `c · m` in normal form: `sin(q)^e` with `e ≥ 2` becomes `sin(q)^(e-2) (1 - cos(q)^2)`.
    pub fn add_reduced(&mut self, m: Monomial, c: Rational) -> Option<()> {
        let Some(pos) = m
            .iter()
            .position(|&(v, e)| matches!(v, Var::Sin(_) | Var::SinP(_)) && e >= 2)
        else {
            return self.add_term(m, c);
        };
        let (v, e) = m[pos];
        let cos = match v {
            Var::Sin(i) => Var::Cos(i),
            Var::SinP(i) => Var::CosP(i),
            _ => return None,
        };
        let mut rest = m;
        if e == 2 {
            rest.remove(pos);
        } else {
            rest[pos].1 = e - 2;
        }
        self.add_reduced(rest.clone(), c)?;
        match rest.iter_mut().find(|(v, _)| *v == cos) {
            Some(entry) => entry.1 += 2,
            None => {
                rest.push((cos, 2));
                rest.sort();
            }
        }
        self.add_reduced(rest, -c)
    }

    /// `∂/∂v` of the polynomial, where `v` is a coordinate (through its sin and cos), a speed or
    /// an input; the result is in normal form again.
    pub fn derivative(&self, v: Var) -> Option<Poly> {
        let mut out = Poly::zero();
        for (m, c) in &self.terms {
            for (k, &(w, e)) in m.iter().enumerate() {
                // d(w^e) = e w^(e-1) dw, with dw a single signed variable.
                let (dw, sign) = match (v, w) {
                    (Var::Coord(i), Var::Sin(j)) if i == j => (Some(Var::Cos(i)), 1),
                    (Var::Coord(i), Var::Cos(j)) if i == j => (Some(Var::Sin(i)), -1),
                    (Var::Coord(i), Var::Coord(j)) if i == j => (None, 1),
                    (a, b) if a == b && !matches!(a, Var::Coord(_)) => (None, 1),
                    _ => continue,
                };
                let mut t: Monomial = m.clone();
                if e == 1 {
                    t.remove(k);
                } else {
                    t[k].1 = e - 1;
                }
                if let Some(dw) = dw {
                    match t.iter_mut().find(|(x, _)| *x == dw) {
                        Some(entry) => entry.1 += 1,
                        None => {
                            t.push((dw, 1));
                            t.sort();
                        }
                    }
                }
                let f = c.checked_mul(Rational::integer(sign * i64::from(e)))?;
                out.add_reduced(t, f)?;
            }
        }
        Some(out)
    }

    /// `self − other` (None on coefficient overflow).
    pub fn sub(&self, other: &Poly) -> Option<Poly> {
        let mut out = self.clone();
        for (m, c) in &other.terms {
            out.add_term(m.clone(), -*c)?;
        }
        Some(out)
    }

    /// The constant polynomial `c`.
    pub fn constant(c: Rational) -> Poly {
        let mut p = Poly::zero();
        if !c.is_zero() {
            p.terms.insert(Vec::new(), c);
        }
        p
    }

    /// The polynomial `v`.
    pub fn variable(v: Var) -> Poly {
        let mut p = Poly::zero();
        p.terms.insert(vec![(v, 1)], Rational::ONE);
        p
    }

    /// `self + other` (None on coefficient overflow).
    pub fn plus(&self, other: &Poly) -> Option<Poly> {
        // The smaller added into a copy of the larger (each coefficient is the same sum).
        let (big, small) = match self.terms.len() >= other.terms.len() {
            true => (self, other),
            false => (other, self),
        };
        let mut out = big.clone();
        for (m, c) in &small.terms {
            out.add_term(m.clone(), *c)?;
        }
        Some(out)
    }

    /// `c · self`.
    pub fn scaled(&self, c: Rational) -> Option<Poly> {
        let mut out = Poly::zero();
        for (m, k) in &self.terms {
            out.add_term(m.clone(), k.checked_mul(c)?)?;
        }
        Some(out)
    }

    /// `self · other`, in normal form (None on coefficient overflow).
    pub fn times(&self, other: &Poly) -> Option<Poly> {
        let mut out = Poly::zero();
        for (m1, c1) in &self.terms {
            for (m2, c2) in &other.terms {
                out.add_reduced(product(m1, m2), c1.checked_mul(*c2)?)?;
            }
        }
        Some(out)
    }

    /// Evaluates in f64 (exact coefficients, float variables).
    pub fn eval(&self, v: &Values<'_>) -> f64 {
        self.terms
            .iter()
            .map(|(m, c)| {
                m.iter()
                    .fold(c.to_f64(), |acc, &(var, e)| acc * v.get(var).powi(e as i32))
            })
            .sum()
    }

    /// The coefficient of `v` in a polynomial that is linear in `v`: the terms holding `v¹`,
    /// with `v` removed.
    pub fn coefficient_of_linear(&self, v: Var) -> Poly {
        let mut out = Poly::zero();
        for (m, c) in &self.terms {
            if m.contains(&(v, 1)) {
                let rest = m.iter().copied().filter(|&(w, _)| w != v).collect();
                out.terms.insert(rest, *c);
            }
        }
        out
    }

    /// Whether any monomial contains a variable for which `pred` holds.
    pub fn mentions(&self, pred: impl Fn(Var) -> bool) -> bool {
        self.terms.keys().flatten().any(|&(v, _)| pred(v))
    }

    /// The canonical text form: terms in the fixed monomial order, `c*x^e*...`.
    pub fn display(&self, names: &Names) -> String {
        if self.terms.is_empty() {
            return "0".into();
        }
        let mut s = String::new();
        for (i, (m, c)) in self.terms.iter().enumerate() {
            let neg = c.num < 0;
            let abs = Rational {
                num: c.num.abs(),
                den: c.den,
            };
            match (i, neg) {
                (0, true) => s.push('-'),
                (0, false) => {}
                (_, true) => s.push_str(" - "),
                (_, false) => s.push_str(" + "),
            }
            let mut factors: Vec<String> = Vec::new();
            if abs != Rational::ONE || m.is_empty() {
                factors.push(abs.to_string());
            }
            for &(v, e) in m {
                let name = names.var(v);
                factors.push(if e == 1 { name } else { format!("{name}^{e}") });
            }
            let _ = write!(s, "{}", factors.join("*"));
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decimals_are_exact() {
        assert_eq!(Rational::parse_number("0.25").ok(), Rational::new(1, 4));
        assert_eq!(Rational::parse_number("12"), Ok(Rational::integer(12)));
        assert!(Rational::parse_number("1.2.3").is_err());
        assert!(Rational::parse_number(".").is_err());
        let n = |s: &str| Rational::parse_number(s);
        assert_eq!(n("1e5"), Ok(Rational::integer(100_000)));
        assert_eq!(n("2.5e-3"), Ok(Rational::new(1, 400).unwrap()));
        assert_eq!(n("2.5E-3"), n("0.0025"));
        assert_eq!(n("1e+2"), Ok(Rational::integer(100)));
        assert_eq!(n(".5"), Ok(Rational::new(1, 2).unwrap()));
        assert_eq!(
            n("0.0000000000000001"),
            Ok(Rational::new(1, 10i128.pow(16)).unwrap())
        );
        assert_eq!(
            n("1.2345678901234567e-05"),
            Ok(Rational::new(12345678901234567, 10i128.pow(21)).unwrap())
        );
        assert_eq!(n("18446744073709551614").unwrap().num, 18446744073709551614);
        assert_eq!(
            n("170141183460469231731687303715884105727").unwrap().num,
            i128::MAX
        );
        assert!(n("170141183460469231731687303715884105728").is_err());
        assert_eq!(n("6.02214076e23").unwrap().num, 602214076 * 10i128.pow(15));
        assert_eq!(n("0e999"), Ok(Rational::ZERO));
        assert_eq!(n("1000e-3"), Ok(Rational::ONE));
        for bad in ["1e", "1e+", "e5", "1.2.3", ".", "1e5.5", "1ee5"] {
            assert_eq!(n(bad), Err("malformed number".into()), "{bad}");
        }
        for huge in [
            "1e-40",
            "1e39",
            "1e100000000000000000000",
            "1234567890123456789012345678901234567890",
        ] {
            assert!(n(huge).unwrap_err().contains("128-bit"), "{huge}");
        }
        // Products that overflow say so.
        let big = Rational::new(i128::MAX / 2, 1).unwrap();
        assert_eq!(big.checked_mul(Rational::integer(4)), None);
        assert_eq!(big.checked_add(big).unwrap().checked_add(big), None);
        assert_eq!(
            Rational::new(2, 3)
                .unwrap()
                .checked_mul(Rational::new(3, 2).unwrap()),
            Some(Rational::ONE)
        );
    }

    #[test]
    fn derivative_keeps_the_normal_form() {
        // d/dq (sin q cos q) = cos^2 q - sin^2 q = 2 cos^2 q - 1.
        let mut p = Poly::zero();
        p.add_term(vec![(Var::Sin(0), 1), (Var::Cos(0), 1)], Rational::ONE)
            .unwrap();
        let d = p.derivative(Var::Coord(0)).unwrap();
        let mut want = Poly::zero();
        want.add_term(vec![(Var::Cos(0), 2)], Rational::integer(2))
            .unwrap();
        want.add_term(vec![], Rational::integer(-1)).unwrap();
        assert_eq!(d, want);
        assert!(p.derivative(Var::Rate(0)).unwrap().is_zero());
    }

    #[test]
    fn terms_cancel() {
        let mut p = Poly::zero();
        let m = vec![(Var::Param(0), 2)];
        p.add_term(m.clone(), Rational::ONE).unwrap();
        p.add_term(m, Rational::integer(-1)).unwrap();
        assert!(p.is_zero());
    }
}
