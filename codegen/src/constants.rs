//! The hoisted constants: parameter-only subexpressions, computed once in `Model::new` (and
//! `<m>_init`), numbered in the order the plan meets them and shared by every function.

use std::collections::BTreeMap;

use unicycle_derive::ir::{Monomial, Poly, Rational};

/// Hoisted parameter-only coefficients, shared by every function of a model.
#[derive(Clone, Default)]
pub struct Constants {
    pub polys: Vec<Poly>,
    index: BTreeMap<Vec<(Monomial, Rational)>, usize>,
}

/// A coefficient: a literal, or a hoisted constant with a sign.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Coef {
    Lit(f64),
    Const(usize, bool),
}

impl Constants {
    /// Hoists `k` (parameters only); `k` and `-k` share one constant.
    pub(crate) fn coef(&mut self, k: Poly) -> Coef {
        if k.terms.len() == 1 {
            if let Some((m, c)) = k.terms.iter().next() {
                if m.is_empty() {
                    return Coef::Lit(c.to_f64());
                }
            }
        }
        let neg = k.terms.values().next().is_some_and(|c| c.num < 0);
        let key: Vec<(Monomial, Rational)> = k
            .terms
            .iter()
            .map(|(m, c)| (m.clone(), if neg { -*c } else { *c }))
            .collect();
        let next = self.polys.len();
        let idx = *self.index.entry(key.clone()).or_insert(next);
        if idx == next {
            self.polys.push(Poly {
                terms: key.into_iter().collect(),
            });
        }
        Coef::Const(idx, neg)
    }
}
