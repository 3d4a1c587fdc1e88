//! Dual numbers: a value and its exact derivatives along a few directions, for evaluating the
//! expression graph with derivatives (the constrained linearization, the joints' axes of the
//! recursive inverse dynamics) — no finite differences.

use crate::graph::Arith;
use crate::ir::Rational;

/// Derivative directions a [`Dual`] carries (independent coordinates, speeds and inputs).
pub const K: usize = 16;

/// A dual number: a value and its derivatives along [`K`] directions.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dual {
    pub v: f64,
    pub d: [f64; K],
}

impl Dual {
    pub fn constant(v: f64) -> Dual {
        Dual { v, d: [0.0; K] }
    }

    /// The variable number `k` at value `v`.
    pub fn variable(v: f64, k: usize) -> Dual {
        let mut d = [0.0; K];
        d[k] = 1.0;
        Dual { v, d }
    }

    fn map(self, f: f64, df: f64) -> Dual {
        Dual {
            v: f,
            d: self.d.map(|x| df * x),
        }
    }

    pub fn sin(self) -> Dual {
        self.map(self.v.sin(), self.v.cos())
    }

    pub fn cos(self) -> Dual {
        self.map(self.v.cos(), -self.v.sin())
    }
}

impl Arith for Dual {
    fn from_rational(r: Rational) -> Dual {
        Dual::constant(r.to_f64())
    }
    fn add(self, o: Dual) -> Dual {
        Dual {
            v: self.v + o.v,
            d: std::array::from_fn(|i| self.d[i] + o.d[i]),
        }
    }
    fn mul(self, o: Dual) -> Dual {
        Dual {
            v: self.v * o.v,
            d: std::array::from_fn(|i| self.d[i] * o.v + self.v * o.d[i]),
        }
    }
    fn neg(self) -> Dual {
        self.map(-self.v, -1.0)
    }
    fn inv(self) -> Dual {
        self.map(1.0 / self.v, -1.0 / (self.v * self.v))
    }
    fn sqrt(self) -> Dual {
        let r = self.v.sqrt();
        self.map(r, 0.5 / r)
    }
}
