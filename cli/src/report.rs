//! What the CLI prints for people: numbers in one fixed scientific style (`3.164516e+01`,
//! never `-0`), matrices aligned with their row and column names, eigenvalues sorted and
//! explained (frequency, time constant); and the same results as JSON for programs.

use std::fmt::Write as _;

use serde_json::json;

/// `v` as `d.dddddde±XX` with `digits` decimals; zero (of either sign) as `0.000000e+00`.
pub fn sci(v: f64, digits: usize) -> String {
    if !v.is_finite() {
        return format!("{v}");
    }
    let v = if v == 0.0 { 0.0 } else { v };
    let s = format!("{v:.digits$e}");
    let (mant, exp) = s.split_once('e').unwrap_or((&s, "0"));
    let e: i32 = exp.parse().unwrap_or(0);
    let sign = if e < 0 { '-' } else { '+' };
    format!("{mant}e{sign}{:02}", e.abs())
}

/// A matrix with row names on the left and column names above, every column the same width.
pub fn matrix(
    name: &str,
    rows: &[String],
    cols: &[String],
    value: impl Fn(usize, usize) -> f64,
) -> String {
    let cells: Vec<Vec<String>> = (0..rows.len())
        .map(|r| (0..cols.len()).map(|c| sci(value(r, c), 6)).collect())
        .collect();
    let width = cells
        .iter()
        .flatten()
        .map(String::len)
        .chain(cols.iter().map(String::len))
        .max()
        .unwrap_or(0);
    let label = rows
        .iter()
        .map(String::len)
        .max()
        .unwrap_or(0)
        .max(name.len());
    let mut s = format!("{name:<label$}");
    for c in cols {
        let _ = write!(s, "  {c:>width$}");
    }
    s.push('\n');
    for (r, row) in rows.iter().zip(&cells) {
        let _ = write!(s, "{r:<label$}");
        for v in row {
            let _ = write!(s, "  {v:>width$}");
        }
        s.push('\n');
    }
    s
}

/// Below this, a part of an eigenvalue is roundoff: 1e-7 of the largest magnitude (or of 1) —
/// a multiple zero eigenvalue splits by about the square root of the rounding error.
pub fn tiny(ev: &[(f64, f64)]) -> f64 {
    1e-7 * ev.iter().map(|(r, i)| r.hypot(*i)).fold(1.0f64, f64::max)
}

/// Eigenvalues sorted by real part, largest first (then by imaginary part, largest first);
/// real parts below [`tiny`] sort as zero.
pub fn sorted(mut ev: Vec<(f64, f64)>) -> Vec<(f64, f64)> {
    let t = tiny(&ev);
    let key = |r: f64| if r.abs() <= t { 0.0 } else { r };
    ev.sort_by(|a, b| key(b.0).total_cmp(&key(a.0)).then(b.1.total_cmp(&a.1)));
    ev
}

/// What an eigenvalue means for the motion. Parts below `tiny` count as zero (roundoff).
pub fn meaning(re: f64, im: f64, tiny: f64) -> String {
    let osc = im.abs() > tiny;
    let freq = |w: f64| {
        format!(
            "oscillates at {:.4} Hz ({:.4} rad/s, period {:.4} s)",
            w / std::f64::consts::TAU,
            w,
            std::f64::consts::TAU / w
        )
    };
    let tau = |r: f64| format!("time constant {:.4} s", 1.0 / r.abs());
    match (re > tiny, re < -tiny, osc) {
        (false, false, false) => "neutral: a constant or a drift (zero eigenvalue)".into(),
        (false, false, true) => format!("{}, undamped", freq(im.abs())),
        (true, _, false) => format!("grows (unstable), {}", tau(re)),
        (_, true, false) => format!("decays, {}", tau(re)),
        (true, _, true) => format!("{}, growing (unstable), {}", freq(im.abs()), tau(re)),
        (_, true, true) => format!("{}, decaying, {}", freq(im.abs()), tau(re)),
    }
}

/// A linearization for people.
pub fn linearization_text(
    model: &str,
    states: &[String],
    inputs: &[String],
    a: impl Fn(usize, usize) -> f64,
    b: impl Fn(usize, usize) -> f64,
    eigenvalues: &[(f64, f64)],
) -> String {
    let mut s = format!(
        "# {model}: x_dot = A x + B tau about the operating point; x = ({}), tau = ({})\n\n",
        states.join(", "),
        inputs.join(", ")
    );
    s.push_str(&matrix("A", states, states, a));
    s.push('\n');
    s.push_str(&matrix("B", states, inputs, b));
    let tiny = tiny(eigenvalues);
    let _ = writeln!(
        s,
        "\neigenvalues of A (largest real part first; parts below {} count as zero):",
        sci(tiny, 0)
    );
    let parts: Vec<(String, String)> = eigenvalues
        .iter()
        .map(|(r, i)| (sci(*r, 9), sci(*i, 9)))
        .collect();
    let w = parts
        .iter()
        .map(|(r, i)| r.len().max(i.len() + 1))
        .max()
        .unwrap_or(0);
    let _ = writeln!(s, "  {:>w$}  {:>w$}", "re", "im");
    for ((re, im), (rs, is)) in eigenvalues.iter().zip(&parts) {
        let is = if im.is_sign_negative() {
            is.clone()
        } else {
            format!("+{is}")
        };
        let _ = writeln!(s, "  {rs:>w$}  {is:>w$}i  {}", meaning(*re, *im, tiny));
    }
    s
}

/// A linearization as one JSON object: `state`, `inputs`, `A`, `B`, `eigenvalues` as
/// `[[re, im], ...]` (sorted as in the text).
pub fn linearization_json(
    model: &str,
    states: &[String],
    inputs: &[String],
    a: impl Fn(usize, usize) -> f64,
    b: impl Fn(usize, usize) -> f64,
    eigenvalues: &[(f64, f64)],
) -> String {
    let n = states.len();
    let zero = |v: f64| if v == 0.0 { 0.0 } else { v };
    let a: Vec<Vec<f64>> = (0..n)
        .map(|r| (0..n).map(|c| zero(a(r, c))).collect())
        .collect();
    let b: Vec<Vec<f64>> = (0..n)
        .map(|r| (0..inputs.len()).map(|c| zero(b(r, c))).collect())
        .collect();
    let ev: Vec<[f64; 2]> = eigenvalues
        .iter()
        .map(|(r, i)| [zero(*r), zero(*i)])
        .collect();
    let v = json!({ "model": model, "state": states, "inputs": inputs, "A": a, "B": b, "eigenvalues": ev });
    format!("{v}\n")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scientific_style_has_a_signed_two_digit_exponent_and_no_negative_zero() {
        assert_eq!(sci(31.64516, 6), "3.164516e+01");
        assert_eq!(sci(-0.0, 6), "0.000000e+00");
        assert_eq!(sci(0.0, 2), "0.00e+00");
        assert_eq!(sci(-1.5e-7, 3), "-1.500e-07");
        assert_eq!(sci(2.0e123, 1), "2.0e+123");
    }

    #[test]
    fn eigenvalues_are_explained() {
        assert!(meaning(-2.0, 0.0, 1e-9).contains("decays, time constant 0.5000 s"));
        assert!(meaning(0.0, std::f64::consts::TAU, 1e-9).contains("oscillates at 1.0000 Hz"));
        assert!(meaning(0.5, 3.0, 1e-9).contains("unstable"));
        assert!(meaning(1e-12, 0.0, 1e-9).starts_with("neutral"));
        let s = sorted(vec![(-1.0, 0.0), (2.0, 0.0), (0.0, -1.0), (0.0, 1.0)]);
        assert_eq!(s, vec![(2.0, 0.0), (0.0, 1.0), (0.0, -1.0), (-1.0, 0.0)]);
    }
}
