//! The small expression language of the model files: `R*cos(phi)*psi_dot`, `Trans(0, 0, l)`.
//!
//! Parsed by hand (a Pratt parser) so that every error carries the column where it happens,
//! which the model loader turns into `file:line:column`.

use std::fmt;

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

struct Lexer {
    toks: Vec<(Tok, usize)>,
    pos: usize,
    /// Nesting of `expr` calls (parentheses, calls, unary signs, operators).
    depth: usize,
}

/// Limits far above any real model (the bicycle's longest expression nests 6 deep): a file
/// from someone else cannot overflow the stack, in the parser or in the walks after it, nor
/// ask for billions of terms.
pub const MAX_DEPTH: usize = 200;
/// Terms (operands of `+ - * /`) in one expression.
pub const MAX_TERMS: usize = 1000;
/// The total degree of one expression (`(a + b)^64^64` would expand to billions of terms).
pub const MAX_DEGREE: u64 = 128;
/// The largest exponent of `x^k` (exact integers; larger ones are refused, never truncated).
pub const MAX_EXPONENT: u32 = 64;
/// The length of one expression's text.
pub const MAX_LEN: usize = 20_000;

fn lex(src: &str) -> Result<Vec<(Tok, usize)>, ParseError> {
    let bytes = src.as_bytes();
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
                "expression of {} characters: longer than the limit of {MAX_LEN}",
                src.len()
            ),
        });
    }
    let mut lx = Lexer {
        toks: lex(src)?,
        pos: 0,
        depth: 0,
    };
    let terms = lx
        .toks
        .iter()
        .filter(|(t, _)| matches!(t, Tok::Op('+' | '-' | '*' | '/' | ',')))
        .count();
    if terms >= MAX_TERMS {
        let at = lx
            .toks
            .iter()
            .filter(|(t, _)| matches!(t, Tok::Op('+' | '-' | '*' | '/' | ',')))
            .nth(MAX_TERMS - 1)
            .map_or(0, |(_, o)| *o);
        return Err(ParseError {
            offset: at,
            message: format!("more than {MAX_TERMS} terms in one expression (the limit)"),
        });
    }
    if matches!(lx.peek().0, Tok::End) {
        return Err(ParseError {
            offset: 0,
            message: "empty expression".into(),
        });
    }
    let e = lx.expr(0)?;
    let d = degree(&e);
    if d > MAX_DEGREE {
        return Err(ParseError {
            offset: 0,
            message: format!(
                "expression of degree {d}: above the limit of {MAX_DEGREE} (powers multiply)"
            ),
        });
    }
    match lx.peek() {
        (Tok::End, _) => Ok(e),
        (Tok::Op(')'), off) => Err(ParseError {
            offset: off,
            message: "unbalanced parenthesis: ')' without '('".into(),
        }),
        (t, off) => Err(ParseError {
            offset: off,
            message: format!("unexpected {}", describe(&t)),
        }),
    }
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

fn describe(t: &Tok) -> String {
    match t {
        Tok::Num(n) => format!("number '{n}'"),
        Tok::Ident(n) => format!("name '{n}'"),
        Tok::Op(c) => format!("'{c}'"),
        Tok::End => "end of expression".into(),
    }
}

impl Lexer {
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

    fn expr(&mut self, min_bp: u8) -> Result<Ast, ParseError> {
        self.depth += 1;
        if self.depth > MAX_DEPTH {
            return Err(ParseError {
                offset: self.peek().1,
                message: format!(
                    "expression nests deeper than {MAX_DEPTH} levels (parentheses, calls, signs)"
                ),
            });
        }
        let e = self.expr_inner(min_bp);
        self.depth -= 1;
        e
    }

    fn expr_inner(&mut self, min_bp: u8) -> Result<Ast, ParseError> {
        let mut lhs = self.prefix()?;
        loop {
            let (op, bp) = match self.peek().0 {
                Tok::Op(c @ ('+' | '-')) => (c, 1),
                Tok::Op(c @ ('*' | '/')) => (c, 3),
                Tok::Op('^') => ('^', 5),
                _ => break,
            };
            if bp < min_bp {
                break;
            }
            let (_, off) = self.next();
            if op == '^' {
                lhs = Ast::Pow(Box::new(lhs), self.exponent(off)?);
                continue;
            }
            let rhs = self.expr(bp + 1)?;
            lhs = match op {
                '+' => Ast::Add(Box::new(lhs), Box::new(rhs)),
                '-' => Ast::Sub(Box::new(lhs), Box::new(rhs)),
                '*' => Ast::Mul(Box::new(lhs), Box::new(rhs)),
                _ => Ast::Div(Box::new(lhs), Box::new(rhs)),
            };
        }
        Ok(lhs)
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

    fn prefix(&mut self) -> Result<Ast, ParseError> {
        match self.next() {
            (Tok::Num(n), off) => {
                crate::ir::Rational::parse_decimal(&n)
                    .map(Ast::Num)
                    .ok_or(ParseError {
                        offset: off,
                        message: format!("malformed number '{n}'"),
                    })
            }
            (Tok::Op('-'), _) => Ok(Ast::Neg(Box::new(self.expr(4)?))),
            (Tok::Op('+'), _) => self.expr(4),
            (Tok::Op('('), off) => {
                let e = self.expr(0)?;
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
                    return Ok(Ast::Ident(name, off));
                }
                let (_, open) = self.next();
                let mut args = Vec::new();
                if self.peek().0 == Tok::Op(')') {
                    self.next();
                    return Ok(Ast::Call(name, args, off));
                }
                loop {
                    args.push(self.expr(0)?);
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
                Ok(Ast::Call(name, args, off))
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
            assert!(parse(&deep).is_err());
            let sins = format!("{}x{}", "sin(".repeat(n), ")".repeat(n));
            assert!(parse(&sins).is_err());
        }
        let deep = format!("{}x{}", "(".repeat(1_000), ")".repeat(1_000));
        assert!(parse(&deep).unwrap_err().message.contains("nests deeper"));
        let sins = format!("{}x{}", "sin(".repeat(1_000), ")".repeat(1_000));
        assert!(parse(&sins).unwrap_err().message.contains("nests deeper"));
        assert!(parse(&"(".repeat(30_000))
            .unwrap_err()
            .message
            .contains("longer than"));
        let minus = format!("{}x", "-".repeat(100_000));
        assert!(parse(&minus).is_err());
        let sum = vec!["a"; 100_000].join("+");
        assert!(parse(&sum).is_err());
        let sum = vec!["a"; 5_000].join("+");
        assert!(parse(&sum).unwrap_err().message.contains("terms"));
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
        // Real expressions stay far inside.
        assert!(parse("R*cos(phi)*psi_dot + (a1^2 + b)^3 - sqrt(l2)/m").is_ok());
        assert!(parse(&vec!["a"; 500].join("+")).is_ok());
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
