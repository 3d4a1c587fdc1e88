//! Equations of motion `M(q) u̇ + C(q, u) + G(q) = Q(q, τ)` of the bundled models (the thesis'
//! wheel, wheel with frame and unicycle, the Whipple bicycle) as flattened, allocation-free
//! code generated from `models/` by `unicycle-codegen`; the runtime that modules generated
//! into other crates (`unicycle_codegen::Config`) run on.
//!
//! `#![no_std]`, no heap, no panics, no unsafe, no CAS, no dependencies (its sin and cos are
//! pure Rust, [`trig`]): import it on a microcontroller or in a simulator. Coordinates are in
//! each model file's order (the unicycle's: the thesis' ψ, θ, φ, β, η).
//!
//! ```
//! use unicycle_dynamics::unicycle::{Model, Params};
//! let model = Model::new(Params::default()).unwrap();
//! let q = [0.0, 0.05, 0.0, 0.1, 0.0];
//! let u = [1.0, 0.0, 0.2, 0.0, 3.0];
//! let accel = model.forward_dynamics(&q, &u, &[0.0, 0.1]).unwrap();
//! assert!(accel.iter().all(|a| a.is_finite()));
//! ```
#![no_std]
#![forbid(unsafe_code)]

#[cfg(feature = "std")]
extern crate std;

pub mod columns;
pub mod constrained;
pub mod pairs;
/// [`Dynamics`]: the one trait every generated model implements, so that simulation,
/// linearization, control and tools are written once for any model — generic over the number
/// of coordinates `N` and inputs `I`, with everything model-specific (names, which coordinate
/// tilts, which are rotor spins, where the ground contact force is) coming from the model. Its
/// methods are generated from the rows of the code generator's table (`in_trait`).
mod dynamics {
    #[cfg(not(feature = "regenerate"))]
    include!("models/dynamics.rs");
    #[cfg(feature = "regenerate")]
    include!(concat!(env!("OUT_DIR"), "/src/models/dynamics.rs"));
}
mod error;
#[cfg(feature = "nalgebra")]
pub mod na;
pub mod tolerance;
pub mod trig;

pub use dynamics::Dynamics;
pub use error::Error;

// The models, one module each, `MODELS` and `dispatch!`: generated from the files in models/.
#[cfg(not(feature = "regenerate"))]
include!("models/registry.rs");
#[cfg(feature = "regenerate")]
include!(concat!(env!("OUT_DIR"), "/src/models/registry.rs"));

/// The float types the generated models come in (f64, f32): what their input checks and the
/// constrained solver ([`constrained`]) need of them.
pub trait Real:
    Copy
    + PartialEq
    + PartialOrd
    + core::ops::Add<Output = Self>
    + core::ops::Sub<Output = Self>
    + core::ops::Mul<Output = Self>
    + core::ops::Div<Output = Self>
    + core::ops::Neg<Output = Self>
    + core::ops::SubAssign
    + core::ops::AddAssign
{
    const ZERO: Self;
    const ONE: Self;
    /// Below this a pivot of the constraint solves counts as zero.
    const TINY: Self;
    /// Newton on the holonomic constraints stops below `NEWTON_STOP` (or `NEWTON_LATE` after
    /// 30 iterations) and must reach `CONVERGED` ([`constrained::CONVERGED`] in f64,
    /// [`constrained::CONVERGED_F32`] in f32).
    const NEWTON_STOP: Self;
    const NEWTON_LATE: Self;
    const CONVERGED: Self;
    fn finite(self) -> bool;
    fn abs(self) -> Self;
    fn sqrt(self) -> Self;
    fn to_f64(self) -> f64;
}

impl Real for f64 {
    const ZERO: f64 = 0.0;
    const ONE: f64 = 1.0;
    const TINY: f64 = tolerance::PIVOT;
    const NEWTON_STOP: f64 = tolerance::NEWTON_STOP;
    const NEWTON_LATE: f64 = tolerance::NEWTON_LATE;
    const CONVERGED: f64 = tolerance::CONVERGED;
    #[inline(always)]
    fn finite(self) -> bool {
        self.is_finite()
    }
    #[inline(always)]
    fn abs(self) -> f64 {
        f64::abs(self)
    }
    #[inline(always)]
    fn sqrt(self) -> f64 {
        trig::sqrt(self)
    }
    #[inline(always)]
    fn to_f64(self) -> f64 {
        self
    }
}

impl Real for f32 {
    const ZERO: f32 = 0.0;
    const ONE: f32 = 1.0;
    const TINY: f32 = tolerance::PIVOT_F32 as f32;
    const NEWTON_STOP: f32 = tolerance::NEWTON_STOP_F32 as f32;
    const NEWTON_LATE: f32 = tolerance::NEWTON_LATE_F32 as f32;
    const CONVERGED: f32 = tolerance::CONVERGED_F32 as f32;
    #[inline(always)]
    fn finite(self) -> bool {
        self.is_finite()
    }
    #[inline(always)]
    fn abs(self) -> f32 {
        f32::abs(self)
    }
    /// In f64 and rounded (correctly rounded: f64 has more than twice f32's bits).
    #[inline(always)]
    fn sqrt(self) -> f32 {
        trig::sqrt(self as f64) as f32
    }
    #[inline(always)]
    fn to_f64(self) -> f64 {
        self as f64
    }
}

/// `Err` naming the argument and index of the first non-finite value of `q`, `u`, `tau`:
/// the input check of every generated `forward_dynamics` (public, so that modules generated
/// into other crates by `unicycle_codegen::Config` use it too).
///
/// The hot path is one sum of `x * 0.0` (0 for finite x, NaN otherwise) and one predicted
/// branch; the search for the culprit runs only when something is not finite.
#[doc(hidden)]
#[inline(always)]
pub fn check_inputs<T: Real, const Q: usize, const N: usize, const M: usize>(
    q: &[T; Q],
    u: &[T; N],
    tau: &[T; M],
) -> Result<(), Error> {
    let probe = q
        .iter()
        .chain(u)
        .chain(tau)
        .fold(T::ZERO, |acc, &x| acc + x * T::ZERO);
    if probe == T::ZERO {
        Ok(())
    } else {
        first_non_finite(q, u, tau)
    }
}

#[cold]
#[inline(never)]
fn first_non_finite<T: Real, const Q: usize, const N: usize, const M: usize>(
    q: &[T; Q],
    u: &[T; N],
    tau: &[T; M],
) -> Result<(), Error> {
    for (what, v) in [("q", &q[..]), ("u", &u[..]), ("tau", &tau[..])] {
        if let Some(index) = v.iter().position(|x| !x.finite()) {
            return Err(Error::NonFinite { what, index });
        }
    }
    Ok(())
}

/// `Err(NotUnit)` unless each quaternion `q[k..k + 4]` (`k` in `at`, a free joint's) has norm
/// 1 within [`tolerance::UNIT_QUATERNION`]: the generated code of a free joint assumes unit
/// quaternions (as Pinocchio's), and a wrong one would give a silently wrong answer.
#[doc(hidden)]
#[inline(always)]
pub fn check_unit<T: Real>(q: &[T], at: &[usize]) -> Result<(), Error> {
    for &k in at {
        let Some(v) = q.get(k..k + 4) else {
            return Err(Error::NotUnit {
                index: k,
                norm: f64::NAN,
            });
        };
        let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2] + v[3] * v[3])
            .sqrt()
            .to_f64();
        // NaN fails too.
        let unit = (n - 1.0).abs() <= tolerance::UNIT_QUATERNION;
        if !unit {
            return Err(Error::NotUnit { index: k, norm: n });
        }
    }
    Ok(())
}

pub mod lie;

/// `1 / d` of a pivot of the articulated-body algorithm (`D = sᵀ Iᴬ s` of a joint): it is a
/// pivot of a factorization of the mass matrix, so the function that takes it returns
/// `Err(NotPositiveDefinite)` unless it is positive and finite, as the LDLᵀ solve's pivots;
/// `ok` turns false otherwise, for that function's one check at its end.
#[doc(hidden)]
#[inline(always)]
pub fn lazy_pivot<T: Real>(d: T, ok: &mut bool) -> T {
    *ok &= d > T::ZERO && d.finite();
    T::ONE / d
}
