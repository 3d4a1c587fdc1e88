//! LaTeX for people: the derived polynomials in GitHub-renderable math, terms grouped by their
//! state-dependent factor so that `(m R^2 + I_{w2}) \sin\theta \ddot\phi` reads as printed.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use crate::ir::{Monomial, Names, Poly, Rational, Var};

const GREEK: [&str; 24] = [
    "alpha", "beta", "gamma", "delta", "epsilon", "zeta", "eta", "theta", "iota", "kappa",
    "lambda", "mu", "nu", "xi", "omicron", "pi", "rho", "sigma", "tau", "upsilon", "phi", "chi",
    "psi", "omega",
];

/// A model name as a LaTeX symbol: `theta` → `\theta`, `tau1` → `\tau_{1}`, `Iw1` → `I_{w1}`,
/// `rear_wheel` → `\mathit{rear\_wheel}`.
pub fn symbol(name: &str) -> String {
    for g in GREEK {
        if let Some(rest) = name.strip_prefix(g) {
            let rest = rest.trim_start_matches('_');
            if rest.is_empty() {
                return format!("\\{g}");
            }
            if rest.chars().all(|c| c.is_ascii_digit()) {
                return format!("\\{g}_{{{rest}}}");
            }
        }
    }
    // A word (`yaw`, `rear_wheel`) reads as a word, not as `y` with subscript `aw`.
    if name.len() >= 3 && name.chars().all(|c| c.is_ascii_lowercase() || c == '_') {
        return format!("\\mathit{{{}}}", name.replace('_', "\\_"));
    }
    let mut chars = name.chars();
    match chars.next() {
        Some(first) => {
            let rest: String = chars.filter(|&c| c != '_').collect();
            if rest.is_empty() {
                first.to_string()
            } else {
                format!("{first}_{{{rest}}}")
            }
        }
        None => String::new(),
    }
}

fn var(names: &Names, v: Var) -> String {
    let coord = |i: usize| symbol(names.coords.get(i).map_or("?", String::as_str));
    match v {
        Var::Param(i) => symbol(names.params.get(i).map_or("?", String::as_str)),
        Var::Sin(i) => format!("\\sin {}", coord(i)),
        Var::Cos(i) => format!("\\cos {}", coord(i)),
        Var::Coord(i) => coord(i),
        Var::Rate(i) => match names.speeds.get(i) {
            Some(s) => symbol(s),
            None => format!("\\dot{{{}}}", coord(i)),
        },
        Var::Accel(i) => match names.speeds.get(i) {
            Some(s) => format!("\\dot{{{}}}", symbol(s)),
            None => format!("\\ddot{{{}}}", coord(i)),
        },
        Var::Input(i) => symbol(names.inputs.get(i).map_or("?", String::as_str)),
        Var::Extra(i) => format!(
            "\\mathrm{{{}}}",
            names.extras.get(i).map_or("?", String::as_str)
        ),
        Var::SinP(i) => format!(
            "\\sin {}",
            symbol(names.params.get(i).map_or("?", String::as_str))
        ),
        Var::CosP(i) => format!(
            "\\cos {}",
            symbol(names.params.get(i).map_or("?", String::as_str))
        ),
        Var::Multiplier(i) => format!("\\lambda_{{{i}}}"),
        Var::Pose(i) => symbol(names.poses.get(i).map_or("?", String::as_str)),
        Var::InvP(i) => format!(
            "{}^{{-1}}",
            symbol(names.params.get(i).map_or("?", String::as_str))
        ),
    }
}

fn monomial(names: &Names, m: &Monomial) -> String {
    let mut out = Vec::new();
    for &(v, e) in m {
        let s = var(names, v);
        out.push(match (v, e) {
            (_, 1) => s,
            (Var::Sin(i) | Var::Cos(i), _) => {
                let f = if matches!(v, Var::Sin(_)) {
                    "sin"
                } else {
                    "cos"
                };
                let c = symbol(names.coords.get(i).map_or("?", String::as_str));
                format!("\\{f}^{{{e}}} {c}")
            }
            _ => format!("{s}^{{{e}}}"),
        });
    }
    out.join(" ")
}

fn rational(r: Rational) -> String {
    if r.den == 1 {
        r.num.abs().to_string()
    } else {
        format!("\\tfrac{{{}}}{{{}}}", r.num.abs(), r.den)
    }
}

/// A sum of terms `c m`, signs between them.
fn sum(names: &Names, terms: &[(Monomial, Rational)]) -> String {
    let mut s = String::new();
    for (i, (m, c)) in terms.iter().enumerate() {
        let neg = c.num < 0;
        s.push_str(match (i, neg) {
            (0, true) => "-",
            (0, false) => "",
            (_, true) => " - ",
            (_, false) => " + ",
        });
        let abs_one = c.num.abs() == 1 && c.den == 1;
        let body = monomial(names, m);
        match (abs_one, body.is_empty()) {
            (true, true) => s.push('1'),
            (true, false) => s.push_str(&body),
            (false, true) => s.push_str(&rational(*c)),
            (false, false) => {
                let _ = write!(s, "{} {body}", rational(*c));
            }
        }
    }
    s
}

/// A polynomial in LaTeX, its terms grouped by their non-parameter factor.
pub fn poly(p: &Poly, names: &Names) -> String {
    if p.is_zero() {
        return "0".into();
    }
    let mut groups: BTreeMap<Monomial, Vec<(Monomial, Rational)>> = BTreeMap::new();
    for (m, c) in &p.terms {
        let (params, state): (Monomial, Monomial) =
            m.iter().partition(|(v, _)| matches!(v, Var::Param(_)));
        groups.entry(state).or_default().push((params, *c));
    }
    let mut s = String::new();
    for (i, (state, coeff)) in groups.iter().enumerate() {
        let st = monomial(names, state);
        if coeff.len() == 1 {
            let (pm, c) = &coeff[0];
            let mut m = pm.clone();
            m.extend(state.iter().copied());
            let t = sum(names, &[(m, *c)]);
            match (i, t.strip_prefix('-')) {
                (0, _) => s.push_str(&t),
                (_, Some(rest)) => {
                    let _ = write!(s, " - {rest}");
                }
                (_, None) => {
                    let _ = write!(s, " + {t}");
                }
            }
            continue;
        }
        if i > 0 {
            s.push_str(" + ");
        }
        let inner = sum(names, coeff);
        if st.is_empty() {
            s.push_str(&inner);
        } else {
            let _ = write!(s, "\\left({inner}\\right) {st}");
        }
    }
    s
}

/// Graph nodes as a LaTeX program, as [`crate::structured::program`] writes them as text:
/// temporaries `t_{1}, t_{2}, …`, then one `lhs = …` per output (`lhs` already LaTeX), one
/// display equation per line.
pub fn program(
    graph: &crate::graph::Graph,
    names: &Names,
    outputs: &[(String, crate::graph::Id)],
) -> String {
    let sp = crate::graph::Spelling {
        num: &|r| {
            if r.num >= 0 {
                (rational(r), 2)
            } else {
                (format!("-{}", rational(r)), 1)
            }
        },
        var: &|v| var(names, v),
        times: "\\,",
        group: &|s| format!("\\left({s}\\right)"),
        inv: &|(s, _)| (format!("\\frac{{1}}{{{s}}}"), 2),
        sqrt: &|s| format!("\\sqrt{{{s}}}"),
        temp: &|k| format!("t_{{{k}}}"),
        line: &|lhs, rhs| format!("$${lhs} = {rhs}$$\n\n"),
    };
    graph.listing(outputs, &sp)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names() {
        assert_eq!(symbol("theta"), "\\theta");
        assert_eq!(symbol("tau1"), "\\tau_{1}");
        assert_eq!(symbol("Iw1"), "I_{w1}");
        assert_eq!(symbol("m2"), "m_{2}");
        assert_eq!(symbol("R"), "R");
        assert_eq!(symbol("F_X"), "F_{X}");
    }

    #[test]
    fn grouping() {
        let names = Names {
            params: vec!["m".into(), "R".into()],
            coords: vec!["theta".into()],
            inputs: vec![],
            extras: vec![],
            ..Names::default()
        };
        let mut p = Poly::zero();
        p.add_term(
            vec![(Var::Param(0), 1), (Var::Param(1), 2), (Var::Sin(0), 1)],
            Rational::ONE,
        );
        p.add_term(vec![(Var::Sin(0), 1)], Rational::integer(-2));
        p.add_term(
            vec![(Var::Rate(0), 2)],
            Rational::new(1, 2).unwrap_or(Rational::ONE),
        );
        assert_eq!(
            poly(&p, &names),
            "\\left(m R^{2} - 2\\right) \\sin \\theta + \\tfrac{1}{2} \\dot{\\theta}^{2}"
        );
    }
}
