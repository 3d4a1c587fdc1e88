//! Deterministic pseudo-random numbers for the numeric checks that sample configurations (the
//! methods on the constraint manifold, a wheel's identically-zero height, joint points): the
//! same points on every run and machine, so a check's verdict is reproducible.

/// xorshift64: cheap, deterministic, good enough to place test points.
pub(crate) struct Sampler(u64);

impl Sampler {
    pub(crate) fn new(seed: u64) -> Sampler {
        Sampler(seed.max(1))
    }

    /// Uniform in `[lo, hi)`.
    pub(crate) fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        let s = &mut self.0;
        *s ^= *s << 13;
        *s ^= *s >> 7;
        *s ^= *s << 17;
        lo + (hi - lo) * ((*s >> 11) as f64 / (1u64 << 53) as f64)
    }
}

/// A variable's value at configuration `q` (angles through their sine and cosine) and
/// parameter values `params` (with the derived ones, `Model::with_derived`); speeds, inputs
/// and the rest zero: what the numeric checks of positions evaluate graphs at.
pub(crate) fn at_configuration<'a>(
    params: &'a [f64],
    q: &'a [f64],
) -> impl Fn(crate::ir::Var) -> f64 + 'a {
    use crate::ir::Var;
    move |var| match var {
        Var::Param(i) => params[i],
        Var::InvP(i) => 1.0 / params[i],
        Var::SinP(i) => params[i].sin(),
        Var::CosP(i) => params[i].cos(),
        Var::Sin(i) => q[i].sin(),
        Var::Cos(i) => q[i].cos(),
        Var::Coord(i) => q[i],
        _ => 0.0,
    }
}
