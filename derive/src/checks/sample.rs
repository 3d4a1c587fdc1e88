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
