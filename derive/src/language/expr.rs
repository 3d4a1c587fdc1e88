//! The small expression language of the model files: `R*cos(phi)*psi_dot`, `Trans(0, 0, l)`.
//!
//! Parsed by hand (a Pratt parser) so that every error carries the column where it happens,
//! which the model loader turns into `file:line:column`.

use std::fmt;

use crate::ir::Rational;

/// A parsed expression. Numbers are kept as exact decimals (`0.5` is 1/2).
#[derive(Clone, Debug, PartialEq)]
pub enum Ast {
    Num(crate::ir::Rational),
    Ident(String, usize),
    Neg(Box<Ast>),
    Add(Box<Ast>, Box<Ast>),
    Sub(Box<Ast>, Box<Ast>),
    Mul(Box<Ast>, Box<Ast>),
    Div(Box<Ast>, Box<Ast>),
    Pow(Box<Ast>, u32),
    /// A call `name(args)`; the offset of the name is kept for error messages.
    Call(String, Vec<Ast>, usize),
}

impl Ast {
    /// Whether this is the literal zero (an absent torque, force or rate).
    pub fn is_zero(&self) -> bool {
        matches!(self, Ast::Num(r) if r.is_zero())
    }
}

/// A parse error at a byte offset inside the expression text.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ParseError {
    pub offset: usize,
    pub message: String,
}

impl fmt::Display for ParseError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

#[derive(Clone, Debug, PartialEq)]
enum Tok {
    Num(String),
    Ident(String),
    Op(char),
    End,
}

struct Parser {
    toks: Vec<(Tok, usize)>,
    pos: usize,
    /// Nesting of groups: parentheses, call arguments, unary signs.
    depth: usize,
}

/// Limits on what costs, set far above real models (the bicycle's longest expression nests 6
/// deep; a machine-written 10-link chain writes 100 kB expressions of 512 products): a file
/// from someone else cannot overflow the stack, in the parser or in the walks after it, nor
/// ask for billions of terms. The text itself is cheap (parsing 1 MB takes milliseconds).
pub const MAX_DEPTH: usize = 200;
/// The depth of the parsed tree (long sums and products are built balanced, so that this
/// bounds every later walk's recursion whatever their length).
pub const MAX_TREE_DEPTH: usize = 1_000;
/// The total degree of one expression (`(a + b)^64^64` would expand to billions of terms).
pub const MAX_DEGREE: u64 = 128;
/// The largest exponent of `x^k` (exact integers; larger ones are refused, never truncated).
pub const MAX_EXPONENT: u32 = 64;
/// The terms the expression could expand to (estimated before expanding, see [`expansion`])
/// times its degree: what expanding it costs in time and memory.
pub const MAX_EXPANSION: u64 = 20_000_000;
/// The length of one expression's text: only against absurd inputs.
pub const MAX_LEN: usize = 1 << 20;
/// Operands of one sum or product written left to right as given; longer runs are built as
/// a balanced tree (the same value; the tree's depth grows as the logarithm).
const CHAIN: usize = 32;

fn lex(src: &str) -> Result<Vec<(Tok, usize)>, ParseError> {
    let bytes = src.as_bytes();
    let digit = |i: usize| bytes.get(i).is_some_and(u8::is_ascii_digit);
    let mut out = Vec::new();
    let mut i = 0;
    while i < bytes.len() {
        let c = bytes[i] as char;
        if c.is_ascii_whitespace() {
            i += 1;
        } else if c.is_ascii_digit() || c == '.' {
            let start = i;
            while i < bytes.len() && (bytes[i].is_ascii_digit() || bytes[i] == b'.') {
                i += 1;
            }
            // An exponent: `e5`, `E-3`, `e+07` (a name after a number is not one: `2 e`).
            if matches!(bytes.get(i), Some(b'e' | b'E')) {
                let sign = usize::from(matches!(bytes.get(i + 1), Some(b'+' | b'-')));
                if digit(i + 1 + sign) {
                    i += 1 + sign;
                    while digit(i) {
                        i += 1;
                    }
                }
            }
            out.push((Tok::Num(src[start..i].to_string()), start));
        } else if c.is_ascii_alphabetic() || c == '_' {
            let start = i;
            while i < bytes.len() && (bytes[i].is_ascii_alphanumeric() || bytes[i] == b'_') {
                i += 1;
            }
            out.push((Tok::Ident(src[start..i].to_string()), start));
        } else if "+-*/^(),".contains(c) {
            out.push((Tok::Op(c), i));
            i += 1;
        } else {
            let ch = src[i..].chars().next().unwrap_or('?');
            return Err(ParseError {
                offset: i,
                message: format!("unexpected character '{ch}'"),
            });
        }
    }
    out.push((Tok::End, src.len()));
    Ok(out)
}

/// Parses one expression; the whole text must be consumed.
pub fn parse(src: &str) -> Result<Ast, ParseError> {
    if src.len() > MAX_LEN {
        return Err(ParseError {
            offset: 0,
            message: format!(
                "expression of {} bytes: longer than the limit of {} MB",
                src.len(),
                MAX_LEN >> 20
            ),
        });
    }
    let mut p = Parser {
        toks: lex(src)?,
        pos: 0,
        depth: 0,
    };
    if matches!(p.peek().0, Tok::End) {
        return Err(ParseError {
            offset: 0,
            message: "empty expression".into(),
        });
    }
    let (e, _) = p.sum()?;
    match p.peek() {
        (Tok::End, _) => {}
        (Tok::Op(')'), off) => {
            return Err(ParseError {
                offset: off,
                message: "unbalanced parenthesis: ')' without '('".into(),
            })
        }
        (t, off) => {
            return Err(ParseError {
                offset: off,
                message: format!("unexpected {}", describe(&t)),
            })
        }
    }
    let d = degree(&e);
    if d > MAX_DEGREE {
        return Err(ParseError {
            offset: 0,
            message: format!(
                "expression of degree {d}: above the limit of {MAX_DEGREE} (powers multiply)"
            ),
        });
    }
    let terms = expansion(&e);
    if terms.saturating_mul(d.max(1)) > MAX_EXPANSION {
        return Err(ParseError {
            offset: 0,
            message: format!(
                "expression that could expand to {} terms of degree {d}: above the limit of {MAX_EXPANSION} terms times degree (products and powers of sums multiply their terms)",
                if terms == u64::MAX { "more than 10^19".to_string() } else { terms.to_string() }
            ),
        });
    }
    Ok(e)
}

/// A bound on the total degree of `a` in its names (calls count as one name of the degree of
/// their arguments), saturating.
fn degree(a: &Ast) -> u64 {
    match a {
        Ast::Num(_) => 0,
        Ast::Ident(..) => 1,
        Ast::Neg(x) => degree(x),
        Ast::Add(x, y) | Ast::Sub(x, y) => degree(x).max(degree(y)),
        Ast::Mul(x, y) | Ast::Div(x, y) => degree(x).saturating_add(degree(y)),
        Ast::Pow(x, k) => degree(x).saturating_mul(u64::from(*k)),
        Ast::Call(_, args, _) => args.iter().map(degree).max().unwrap_or(0).max(1),
    }
}

/// A bound on the number of terms `a` has once multiplied out (saturating): sums add, products
/// multiply, `x^k` has at most as many terms as there are monomials of its degree in its
/// names; a call (sin, cos of a name) is one factor.
pub fn expansion(a: &Ast) -> u64 {
    match a {
        Ast::Num(_) | Ast::Ident(..) | Ast::Call(..) => 1,
        Ast::Neg(x) => expansion(x),
        Ast::Add(x, y) | Ast::Sub(x, y) => expansion(x).saturating_add(expansion(y)),
        Ast::Mul(x, y) | Ast::Div(x, y) => expansion(x).saturating_mul(expansion(y)),
        Ast::Pow(x, k) => {
            let t = expansion(x);
            let by_terms = (0..*k).fold(1u64, |acc, _| acc.saturating_mul(t));
            let mut names = std::collections::BTreeSet::new();
            collect_names(x, &mut names);
            // Monomials of degree ≤ D in v names: C(v + D, v).
            let (v, d) = (names.len() as u64, degree(a));
            let mut monomials = 1u64;
            for i in 1..=v {
                monomials = monomials.saturating_mul(d + i) / i;
            }
            by_terms.min(monomials.max(1))
        }
    }
}

fn collect_names<'a>(a: &'a Ast, out: &mut std::collections::BTreeSet<&'a str>) {
    match a {
        Ast::Num(_) => {}
        Ast::Ident(n, _) => {
            out.insert(n);
        }
        Ast::Call(f, args, _) => {
            // sin(x) and cos(x) are the monomial's names.
            out.insert(f);
            args.iter().for_each(|x| collect_names(x, out));
        }
        Ast::Neg(x) | Ast::Pow(x, _) => collect_names(x, out),
        Ast::Add(x, y) | Ast::Sub(x, y) | Ast::Mul(x, y) | Ast::Div(x, y) => {
            collect_names(x, out);
            collect_names(y, out);
        }
    }
}

fn describe(t: &Tok) -> String {
    match t {
        Tok::Num(n) => format!("number '{n}'"),
        Tok::Ident(n) => format!("name '{n}'"),
        Tok::Op(c) => format!("'{c}'"),
        Tok::End => "end of expression".into(),
    }
}

/// A parsed subtree with the depth of its tree.
type Deep = (Ast, usize);

/// `x op y` for a sum's or a product's operator.
fn join(op: char, x: Ast, y: Ast) -> Ast {
    let (x, y) = (Box::new(x), Box::new(y));
    match op {
        '+' => Ast::Add(x, y),
        '-' => Ast::Sub(x, y),
        '*' => Ast::Mul(x, y),
        _ => Ast::Div(x, y),
    }
}

/// A run of operands joined by `+ -` (or `* /`), the first operator being `+` (`*`): left
/// to right when short; else a balanced tree of the same value, `Σ` of the added terms minus
/// `Σ` of the subtracted ones (a product's numerator factors over its denominator's).
fn chain(mut run: Vec<(char, Deep)>, unit: Rational) -> Deep {
    if run.len() <= CHAIN {
        let mut it = run.into_iter();
        let Some((_, first)) = it.next() else {
            return (Ast::Num(unit), 1);
        };
        return it.fold(first, |(x, dx), (op, (y, dy))| {
            (join(op, x, y), dx.max(dy) + 1)
        });
    }
    let inverse = if unit.is_zero() { '-' } else { '/' };
    let plain = if unit.is_zero() { '+' } else { '*' };
    let (minus, plus): (Vec<_>, Vec<_>) = run.drain(..).partition(|(op, _)| *op == inverse);
    let plus: Vec<Deep> = plus.into_iter().map(|(_, d)| d).collect();
    let minus: Vec<Deep> = minus.into_iter().map(|(_, d)| d).collect();
    let p = balanced(plus, plain, unit);
    if minus.is_empty() {
        return p;
    }
    let m = balanced(minus, plain, unit);
    let depth = p.1.max(m.1) + 1;
    (join(inverse, p.0, m.0), depth)
}

/// The operands joined by `op` (`+` or `*`) as a balanced tree; `unit` when there are none.
fn balanced(mut xs: Vec<Deep>, op: char, unit: Rational) -> Deep {
    if xs.is_empty() {
        return (Ast::Num(unit), 1);
    }
    while xs.len() > 1 {
        let mut next = Vec::with_capacity(xs.len().div_ceil(2));
        let mut it = xs.into_iter();
        while let Some(a) = it.next() {
            next.push(match it.next() {
                Some(b) => (join(op, a.0, b.0), a.1.max(b.1) + 1),
                None => a,
            });
        }
        xs = next;
    }
    xs.pop().unwrap_or((Ast::Num(unit), 1))
}

impl Parser {
    fn peek(&self) -> (Tok, usize) {
        self.toks[self.pos.min(self.toks.len() - 1)].clone()
    }
    fn next(&mut self) -> (Tok, usize) {
        let t = self.peek();
        if self.pos < self.toks.len() - 1 {
            self.pos += 1;
        }
        t
    }

    /// A group one level deeper (parentheses, a call's argument, a sign's operand).
    fn nested<T>(
        &mut self,
        f: impl FnOnce(&mut Self) -> Result<T, ParseError>,
    ) -> Result<T, ParseError> {
        self.depth += 1;
        if self.depth > MAX_DEPTH {
            return Err(ParseError {
                offset: self.peek().1,
                message: format!(
                    "expression nests deeper than the limit of {MAX_DEPTH} levels (parentheses, calls, signs)"
                ),
            });
        }
        let r = f(self);
        self.depth -= 1;
        r
    }

    /// The tree of a finished subexpression, refused when deeper than [`MAX_TREE_DEPTH`].
    fn checked(&self, d: Deep, at: usize) -> Result<Deep, ParseError> {
        if d.1 > MAX_TREE_DEPTH {
            return Err(ParseError {
                offset: at,
                message: format!(
                    "expression nests deeper than the limit of {MAX_TREE_DEPTH} levels (parentheses around long sums and products)"
                ),
            });
        }
        Ok(d)
    }

    /// `product (('+' | '-') product)*`
    fn sum(&mut self) -> Result<Deep, ParseError> {
        let at = self.peek().1;
        let mut run = vec![('+', self.product()?)];
        while let Tok::Op(c @ ('+' | '-')) = self.peek().0 {
            self.next();
            run.push((c, self.product()?));
        }
        self.checked(chain(run, Rational::ZERO), at)
    }

    /// `unary (('*' | '/') unary)*`
    fn product(&mut self) -> Result<Deep, ParseError> {
        let at = self.peek().1;
        let mut run = vec![('*', self.unary()?)];
        while let Tok::Op(c @ ('*' | '/')) = self.peek().0 {
            self.next();
            run.push((c, self.unary()?));
        }
        self.checked(chain(run, Rational::ONE), at)
    }

    /// `('-' | '+') unary | power`: a sign binds looser than `^` (`-2^2` is −4).
    fn unary(&mut self) -> Result<Deep, ParseError> {
        match self.peek().0 {
            Tok::Op('-') => {
                self.next();
                let (x, d) = self.nested(Self::unary)?;
                Ok((Ast::Neg(Box::new(x)), d + 1))
            }
            Tok::Op('+') => {
                self.next();
                self.nested(Self::unary)
            }
            _ => self.power(),
        }
    }

    /// `atom ('^' integer)*`
    fn power(&mut self) -> Result<Deep, ParseError> {
        let (mut x, mut d) = self.atom()?;
        while let (Tok::Op('^'), off) = self.peek() {
            self.next();
            x = Ast::Pow(Box::new(x), self.exponent(off)?);
            d += 1;
            // Refused while the tree is shallow enough to drop (its drop recurses too).
            (x, d) = self.checked((x, d), off)?;
        }
        Ok((x, d))
    }

    fn exponent(&mut self, caret: usize) -> Result<u32, ParseError> {
        match self.next() {
            (Tok::Num(n), off) => match n.parse::<u32>() {
                Ok(k) if k <= MAX_EXPONENT => Ok(k),
                _ => Err(ParseError {
                    offset: off,
                    message: format!("exponent '{n}' must be an integer from 0 to {MAX_EXPONENT}"),
                }),
            },
            (t, off) => Err(ParseError {
                offset: if matches!(t, Tok::End) { caret } else { off },
                message: format!(
                    "exponent must be a non-negative integer, found {}",
                    describe(&t)
                ),
            }),
        }
    }

    fn atom(&mut self) -> Result<Deep, ParseError> {
        match self.next() {
            (Tok::Num(n), off) => Rational::parse_number(&n)
                .map(|r| (Ast::Num(r), 1))
                .map_err(|why| ParseError {
                    offset: off,
                    message: if why == "malformed number" {
                        format!("malformed number '{n}'")
                    } else {
                        format!("number '{n}': {why} (write it as a parameter: a parameter's value is any double)")
                    },
                }),
            (Tok::Op('('), off) => {
                let e = self.nested(Self::sum)?;
                match self.next() {
                    (Tok::Op(')'), _) => Ok(e),
                    (t, at) => Err(ParseError {
                        offset: if matches!(t, Tok::End) { off } else { at },
                        message: format!(
                            "unbalanced parenthesis: '(' is not closed (found {})",
                            describe(&t)
                        ),
                    }),
                }
            }
            (Tok::Ident(name), off) => {
                if self.peek().0 != Tok::Op('(') {
                    return Ok((Ast::Ident(name, off), 1));
                }
                let (_, open) = self.next();
                let mut args = Vec::new();
                let mut depth = 1;
                if self.peek().0 == Tok::Op(')') {
                    self.next();
                    return Ok((Ast::Call(name, args, off), depth));
                }
                loop {
                    let (a, d) = self.nested(Self::sum)?;
                    args.push(a);
                    depth = depth.max(d + 1);
                    match self.next() {
                        (Tok::Op(','), _) => continue,
                        (Tok::Op(')'), _) => break,
                        (t, at) => {
                            return Err(ParseError {
                                offset: if matches!(t, Tok::End) { open } else { at },
                                message: format!(
                                    "unbalanced parenthesis in call of '{name}' (found {})",
                                    describe(&t)
                                ),
                            })
                        }
                    }
                }
                Ok((Ast::Call(name, args, off), depth))
            }
            (t, off) => Err(ParseError {
                offset: off,
                message: format!("expected a number, a name or '(', found {}", describe(&t)),
            }),
        }
    }
}

/// An expression as infix text, names spelled by `name` and calls by `call` (for printing a
/// parameter formula in another language). Fully parenthesized, so that no language's
/// precedence rules matter; `x^k` becomes a product.
pub fn infix(
    ast: &Ast,
    name: &dyn Fn(&str) -> String,
    call: &dyn Fn(&str, String) -> String,
) -> String {
    let r = |a: &Ast| infix(a, name, call);
    match ast {
        Ast::Num(q) => {
            if q.den == 1 {
                format!("{}.0", q.num)
            } else {
                format!("({}.0 / {}.0)", q.num, q.den)
            }
        }
        Ast::Ident(n, _) => name(n),
        Ast::Neg(a) => format!("(-{})", r(a)),
        Ast::Add(a, b) => format!("({} + {})", r(a), r(b)),
        Ast::Sub(a, b) => format!("({} - {})", r(a), r(b)),
        Ast::Mul(a, b) => format!("({} * {})", r(a), r(b)),
        Ast::Div(a, b) => format!("({} / {})", r(a), r(b)),
        Ast::Pow(a, k) => {
            let base = r(a);
            let factors: Vec<String> = (0..(*k).max(1)).map(|_| base.clone()).collect();
            if *k == 0 {
                "1.0".into()
            } else {
                format!("({})", factors.join(" * "))
            }
        }
        Ast::Call(f, args, _) => {
            let inner: Vec<String> = args.iter().map(r).collect();
            call(f, inner.join(", "))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bombs_are_refused_with_their_limit() {
        for n in [1_000, 10_000, 100_000] {
            let deep = format!("{}x{}", "(".repeat(n), ")".repeat(n));
            assert!(parse(&deep).unwrap_err().message.contains("nests deeper"));
            let sins = format!("{}x{}", "sin(".repeat(n), ")".repeat(n));
            assert!(parse(&sins).unwrap_err().message.contains("nests deeper"));
        }
        assert!(parse(&"(".repeat(2 << 20))
            .unwrap_err()
            .message
            .contains("longer than"));
        let minus = format!("{}x", "-".repeat(100_000));
        assert!(parse(&minus).unwrap_err().message.contains("nests deeper"));
        // A tower of powers is refused while shallow (its drop recurses, too).
        let tower = format!("x{}", "^1".repeat(200_000));
        assert!(parse(&tower).unwrap_err().message.contains("nests deeper"));
        // Long sums inside parentheses: each level adds its own run's depth.
        let run = vec!["a"; 30].join("+");
        let nested = format!("{}{run}{}", "(a+".repeat(150), ")".repeat(150));
        assert!(parse(&nested).is_ok());
        let mut nested = String::from("x");
        for _ in 0..150 {
            nested = format!("({nested}+{run})");
        }
        assert!(parse(&nested).unwrap_err().message.contains("nests deeper"));
        assert!(parse("m1^4294967295")
            .unwrap_err()
            .message
            .contains("from 0 to 64"));
        assert!(parse("R^4294967296")
            .unwrap_err()
            .message
            .contains("from 0 to 64"));
        assert!(parse("a1^100000").is_err());
        assert!(parse("(a+b)^64^64").unwrap_err().message.contains("degree"));
        // Billions of terms once multiplied out: refused by the estimate, before expanding.
        let product = vec!["(a+b)"; 40].join("*");
        assert!(parse(&product)
            .unwrap_err()
            .message
            .contains("could expand"));
        assert!(parse("(a+b+c+d+e)^64")
            .unwrap_err()
            .message
            .contains("could expand"));
        // A binomial's power has few terms (65 for (a+b)^64), whatever its terms' power.
        assert!(parse("(a+b)^64").is_ok());
        assert_eq!(expansion(&parse("(a+b)^64").unwrap()), 2145);
        assert_eq!(expansion(&parse("(a+b)*(c+d+e) - f").unwrap()), 7);
        // Real expressions stay far inside, however long: a 10-link chain's 512 products.
        assert!(parse("R*cos(phi)*psi_dot + (a1^2 + b)^3 - sqrt(l2)/m").is_ok());
        let long = vec!["s1*c2*s3*c4*s5*c6*s7*c8*s9*c10*theta_dot"; 512].join(" - ");
        assert!(long.len() > 20_000);
        assert!(parse(&long).is_ok());
        let sum = vec!["a"; 100_000].join("+");
        assert!(parse(&sum).is_ok());
    }

    /// A long run is built balanced, to the same value as left to right.
    #[test]
    fn long_runs_keep_their_value() {
        let eval = |src: &str| {
            fn ev(a: &Ast) -> f64 {
                match a {
                    Ast::Num(r) => r.to_f64(),
                    Ast::Ident(n, _) => n.trim_start_matches('x').parse::<f64>().unwrap(),
                    Ast::Neg(x) => -ev(x),
                    Ast::Add(x, y) => ev(x) + ev(y),
                    Ast::Sub(x, y) => ev(x) - ev(y),
                    Ast::Mul(x, y) => ev(x) * ev(y),
                    Ast::Div(x, y) => ev(x) / ev(y),
                    Ast::Pow(x, k) => ev(x).powi(*k as i32),
                    Ast::Call(..) => unreachable!(),
                }
            }
            ev(&parse(src).unwrap())
        };
        let (mut sum, mut text) = (0.0, String::from("0"));
        for k in 1..=200 {
            let sign = if k % 3 == 0 { '-' } else { '+' };
            text.push_str(&format!(" {sign} x{k}"));
            sum += if sign == '-' { -(k as f64) } else { k as f64 };
        }
        assert_eq!(eval(&text), sum);
        let (mut prod, mut text) = (1.0, String::from("1"));
        for k in 1..=60 {
            let op = if k % 4 == 0 { '/' } else { '*' };
            let f = 1.0 + (k % 5) as f64 / 4.0;
            text.push_str(&format!(" {op} {f}"));
            prod = if op == '/' { prod / f } else { prod * f };
        }
        assert!((eval(&text) - prod).abs() < 1e-12 * prod.abs());
        // Short runs stay left to right, as written.
        assert!(
            matches!(parse("a - b + c").unwrap(), Ast::Add(ref x, _) if matches!(**x, Ast::Sub(..)))
        );
    }

    #[test]
    fn numbers_as_scripts_write_them() {
        let num = |s: &str| match parse(s).unwrap() {
            Ast::Mul(_, n) => *n,
            other => panic!("{other:?}"),
        };
        let r = |n: i128, d: i128| Ast::Num(Rational::new(n, d).unwrap());
        assert_eq!(num("m*1e5"), r(100_000, 1));
        assert_eq!(num("m*2.5e-3"), r(1, 400));
        assert_eq!(num("m*2.5E-3"), num("m*0.0025"));
        assert_eq!(num("m*1E+05"), num("m*100000"));
        assert_eq!(num("m*0.0000000000000001"), r(1, 10i128.pow(16)));
        assert_eq!(num("m*9223372036854775807"), r(i64::MAX as i128, 1));
        assert_eq!(num("m*18446744073709551614"), r(2 * i64::MAX as i128, 1));
        // A name after a number is no exponent; an exponent without digits is none either.
        assert!(parse("m*1e").unwrap_err().message.contains("name 'e'"));
        assert!(parse("m*e5").is_ok());
        let e = parse("m + 1e-40").unwrap_err();
        assert_eq!(e.offset, 4);
        assert!(
            e.message.contains("'1e-40'") && e.message.contains("parameter"),
            "{e}"
        );
        let e = parse("m*1..2").unwrap_err();
        assert_eq!(
            (e.offset, e.message.as_str()),
            (2, "malformed number '1..2'")
        );
    }

    #[test]
    fn precedence_and_calls() {
        let e = parse("R*cos(phi)*psi_dot + -2^2").unwrap();
        let Ast::Add(_, rhs) = e else {
            panic!("not a sum")
        };
        assert!(matches!(*rhs, Ast::Neg(ref p) if matches!(**p, Ast::Pow(_, 2))));
    }

    #[test]
    fn errors_have_offsets() {
        assert_eq!(parse("cos(phi").unwrap_err().offset, 3);
        assert_eq!(parse("a + )").unwrap_err().offset, 4);
        assert_eq!(parse("a b").unwrap_err().offset, 2);
        assert!(parse("").is_err());
        assert_eq!(parse("x $ y").unwrap_err().offset, 2);
        assert!(parse("x^y").unwrap_err().message.contains("exponent"));
    }
}
