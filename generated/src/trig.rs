//! sin and cos without `std`, in pure Rust.
//!
//! The generated functions each need sin and cos of a few angles, and trig dominates their
//! time. For |x| ≤ π/4 (the usual tilt and rod angles) `sin_cos` is fdlibm's two kernels,
//! inlined and evaluated by Estrin's scheme (shorter dependency chains than Horner, same
//! terms). Larger arguments take a cold path: a Cody–Waite reduction by π/2 in three parts up
//! to 2^19, Payne–Hanek beyond, then the same kernels. The unit tests hold the results within
//! 2^-52 of libm over the whole range. With the `std` feature, std's `sin_cos` is used instead.
//!
//! Why it is written this way: `mass_matrix`, `coriolis` and `gravity` are inlined side by
//! side, each with its own `sin_cos` of the same angles, and the compiler evaluates the kernels
//! once for all three only when (a) the first copy dominates the others — so the small-angle
//! values are computed before the range test and handed to the cold path, which keeps them
//! from being moved into one branch — and (b) nothing in between may write memory, or the
//! angles are loaded again. A call into `libm` counts as writing memory; the cold path here is
//! pure code the compiler can see (it is `#[inline]`, so it is compiled in the caller's crate).
// The constants are fdlibm's, digit for digit.
#![allow(clippy::excessive_precision)]

#[cfg(not(feature = "std"))]
pub use self::kernels::{sin_cos, sin_cos2};
#[cfg(feature = "std")]
pub use self::platform::{sin_cos, sin_cos2};
pub use self::single::{sin_cos2_f32, sin_cos_f32};

/// √x without `std` (for the square roots of parameter formulas, computed once in
/// `Model::new`): Newton's iteration from an exponent-halving first guess; the test holds it
/// within one machine epsilon (relative) of libm's over 1e-310..1e300. NaN for x < 0, x itself
/// for 0, ∞ and NaN.
pub fn sqrt(x: f64) -> f64 {
    if x.is_nan() || x == 0.0 || x == f64::INFINITY {
        return x;
    }
    if x < 0.0 {
        return f64::NAN;
    }
    // Subnormals: scale into the normal range first.
    let (x, scale) = if x < f64::MIN_POSITIVE {
        (
            x * f64::from_bits((1023 + 108) << 52),
            f64::from_bits((1023 - 54) << 52),
        )
    } else {
        (x, 1.0)
    };
    let mut y = f64::from_bits((x.to_bits() >> 1) + (1023u64 << 51));
    for _ in 0..6 {
        y = 0.5 * (y + x / y);
    }
    y * scale
}

/// Single precision, for the `f32` models: f32 arithmetic throughout (an FPU without double
/// precision, such as a Cortex-M4F's, runs it natively). Cephes' minimax kernels on
/// [−π/4, π/4] and a three-part Cody–Waite reduction by π/2 up to 8192; beyond that (rare for
/// an angle of a robot) the f64 path, rounded. The tests hold it within 2⁻²² of libm's sin
/// and cos.
mod single {
    use core::f32::consts::{FRAC_2_PI, FRAC_PI_4};

    /// Up to here `n · P1` is exact and the reduction accurate (Cephes' bound).
    const CODY_WAITE_LIMIT: f32 = 8192.0;
    const P1: f32 = 1.570_312_5;
    const P2: f32 = 4.837_512_969_970_703_125e-4;
    const P3: f32 = 7.549_789_954_891_882_16e-8;

    /// `(sin x, cos x)` in single precision.
    #[inline(always)]
    pub fn sin_cos_f32(x: f32) -> (f32, f32) {
        let small = (kernel_sin(x), kernel_cos(x));
        if x.abs() <= FRAC_PI_4 {
            small
        } else {
            reduced(x)
        }
    }

    /// `((sin a, cos a), (sin b, cos b))` in single precision.
    #[inline(always)]
    pub fn sin_cos2_f32(a: f32, b: f32) -> ((f32, f32), (f32, f32)) {
        (sin_cos_f32(a), sin_cos_f32(b))
    }

    #[inline]
    fn reduced(x: f32) -> (f32, f32) {
        // Also NaN and the infinities: the f64 path gives NaN for them.
        if x.is_nan() || x.abs() > CODY_WAITE_LIMIT {
            let (s, c) = super::sin_cos(f64::from(x));
            return (s as f32, c as f32);
        }
        let half = if x < 0.0 { -0.5 } else { 0.5 };
        let n = (x * FRAC_2_PI + half) as i32;
        let nf = n as f32;
        let r = ((x - nf * P1) - nf * P2) - nf * P3;
        let (s, c) = (kernel_sin(r), kernel_cos(r));
        match n & 3 {
            0 => (s, c),
            1 => (c, -s),
            2 => (-s, -c),
            _ => (-c, s),
        }
    }

    /// sin on [−π/4, π/4] (Cephes sinf).
    #[inline(always)]
    fn kernel_sin(x: f32) -> f32 {
        let z = x * x;
        ((-1.951_529_589_1e-4 * z + 8.332_160_873_6e-3) * z - 1.666_665_461_1e-1) * z * x + x
    }

    /// cos on [−π/4, π/4] (Cephes cosf).
    #[inline(always)]
    fn kernel_cos(x: f32) -> f32 {
        let z = x * x;
        1.0 - 0.5 * z
            + z * z
                * ((2.443_315_711_809_948e-5 * z - 1.388_731_625_493_765e-3) * z
                    + 4.166_664_568_298_827e-2)
    }

    #[cfg(test)]
    mod sqrt_tests {
        #[test]
        fn sqrt_is_within_an_ulp_of_std() {
            let mut x = 1e-310f64;
            while x < 1e300 {
                let (a, b) = (super::super::sqrt(x), libm::sqrt(x));
                assert!(
                    (a - b).abs() <= b * f64::EPSILON,
                    "sqrt({x:e}) = {a:e}, libm {b:e}"
                );
                x *= 1.37;
            }
            assert_eq!(super::super::sqrt(4.0), 2.0);
            assert!(super::super::sqrt(-1.0).is_nan());
            assert_eq!(super::super::sqrt(0.0), 0.0);
        }
    }

    #[cfg(test)]
    mod tests {
        use super::{sin_cos2_f32, sin_cos_f32};
        use core::f32::consts::FRAC_PI_4;

        fn assert_close(x: f32) {
            let (s, c) = sin_cos_f32(x);
            let tol = 2.0 * f64::from(f32::EPSILON);
            let xd = f64::from(x);
            assert!((f64::from(s) - libm::sin(xd)).abs() <= tol, "sin({x:e})");
            assert!((f64::from(c) - libm::cos(xd)).abs() <= tol, "cos({x:e})");
        }

        #[test]
        fn matches_libm_within_two_single_ulps() {
            let mut x = -9000.0f32;
            while x < 9000.0 {
                assert_close(x);
                x += 0.0123;
            }
            for x in [0.0, 1e-30, FRAC_PI_4, 8191.9, 8192.0, 8192.5, 1e7, 3e38] {
                assert_close(x);
                assert_close(-x);
            }
            assert!(sin_cos_f32(f32::NAN).0.is_nan() && sin_cos_f32(f32::INFINITY).1.is_nan());
        }

        #[test]
        fn pairs_equal_single_calls() {
            for (a, b) in [(0.1f32, -2.0f32), (5.0, 0.7), (-1e4, 3.0)] {
                assert_eq!(sin_cos2_f32(a, b), (sin_cos_f32(a), sin_cos_f32(b)));
            }
        }
    }
}

#[cfg(feature = "std")]
mod platform {
    /// `(sin x, cos x)`.
    #[inline(always)]
    pub fn sin_cos(x: f64) -> (f64, f64) {
        x.sin_cos()
    }

    /// `((sin a, cos a), (sin b, cos b))`.
    #[inline(always)]
    pub fn sin_cos2(a: f64, b: f64) -> ((f64, f64), (f64, f64)) {
        (a.sin_cos(), b.sin_cos())
    }
}

#[cfg(not(feature = "std"))]
mod kernels {
    const SMALL: f64 = core::f64::consts::FRAC_PI_4;
    /// Up to here the three-part Cody–Waite reduction is accurate.
    const CODY_WAITE_LIMIT: f64 = 524_288.0;

    /// `(sin x, cos x)`.
    #[inline(always)]
    pub fn sin_cos(x: f64) -> (f64, f64) {
        let small = (kernel_sin(x), kernel_cos(x));
        if x.abs() <= SMALL {
            small
        } else {
            reduced(x, small)
        }
    }

    /// `((sin a, cos a), (sin b, cos b))`: two angles side by side, so that for small angles
    /// the kernels run as two-wide vector operations.
    #[inline(always)]
    pub fn sin_cos2(a: f64, b: f64) -> ((f64, f64), (f64, f64)) {
        let [sa, sb] = kernel_sin2([a, b]);
        let [ca, cb] = [kernel_cos(a), kernel_cos(b)];
        if (a.abs() <= SMALL) & (b.abs() <= SMALL) {
            ((sa, ca), (sb, cb))
        } else {
            reduced2([a, b], [sa, ca, sb, cb])
        }
    }

    /// [`sin_cos2`] when an angle exceeds π/4: one call for both (the usual case, both within
    /// 2^19, runs two-wide), given the kernels at a and b.
    #[cold]
    #[inline]
    fn reduced2(x: [f64; 2], small: [f64; 4]) -> ((f64, f64), (f64, f64)) {
        if (x[0].abs() <= CODY_WAITE_LIMIT) & (x[1].abs() <= CODY_WAITE_LIMIT) {
            let [ra, rb] = x.map(|x| {
                let (quadrant, y) = cody_waite(x);
                rotate(quadrant, kernel_sin(y), kernel_cos(y))
            });
            (ra, rb)
        } else {
            (
                reduced(x[0], (small[0], small[1])),
                reduced(x[1], (small[2], small[3])),
            )
        }
    }

    /// (sin, cos) of y + quadrant · π/2 from `s`, `c` = (sin y, cos y): a quarter turn swaps
    /// them, and the quadrant sets the signs; without branches.
    #[inline(always)]
    fn rotate(quadrant: u64, s: f64, c: f64) -> (f64, f64) {
        let (s, c) = (s.to_bits(), c.to_bits());
        let swap = 0u64.wrapping_sub(quadrant & 1);
        let (s, c) = ((s & !swap) | (c & swap), (c & !swap) | (s & swap));
        let sin_sign = (quadrant & 2) << 62;
        let cos_sign = (quadrant.wrapping_add(1) & 2) << 62;
        (f64::from_bits(s ^ sin_sign), f64::from_bits(c ^ cos_sign))
    }

    /// `(sin x, cos x)` for any x, given `small` = the kernels at x (right when |x| ≤ π/4).
    #[cold]
    #[inline]
    fn reduced(x: f64, small: (f64, f64)) -> (f64, f64) {
        let (quadrant, y) = if x.abs() <= SMALL {
            return small;
        } else if x.abs() <= CODY_WAITE_LIMIT {
            cody_waite(x)
        } else if x.is_finite() {
            payne_hanek(x)
        } else {
            return (f64::NAN, f64::NAN); // NaN and ±∞
        };
        rotate(quadrant, kernel_sin(y), kernel_cos(y))
    }

    /// x = n · π/2 + y, |y| ≤ π/4, for |x| ≤ 2^19.
    #[inline]
    fn cody_waite(x: f64) -> (u64, f64) {
        const FRAC_2_PI: f64 = core::f64::consts::FRAC_2_PI;
        // π/2 = P1 + P2 + P3, each with 33 significant bits or fewer, so n·P1 and n·P2 are exact.
        const P1: f64 = 1.570_796_326_734_125_614_17e+00;
        const P2: f64 = 6.077_100_506_303_965_976_60e-11;
        const P3: f64 = 2.022_266_248_711_166_455_80e-21;
        // Adding 1.5 · 2^52 rounds to an integer, which then sits in the low bits.
        const SHIFT: f64 = 6_755_399_441_055_744.0;
        let shifted = x * FRAC_2_PI + SHIFT;
        let n = shifted - SHIFT;
        (shifted.to_bits(), ((x - n * P1) - n * P2) - n * P3)
    }

    /// The bits of 2/π after the binary point, 64 to a word, behind one word of zeros (fdlibm's
    /// `ipio2`, regrouped; enough for every finite double).
    const TWO_OVER_PI: [u64; 20] = [
        0,
        0xa2f9_836e_4e44_1529,
        0xfc27_57d1_f534_ddc0,
        0xdb62_9599_3c43_9041,
        0xfe51_63ab_debb_c561,
        0xb724_6e3a_424d_d2e0,
        0x0649_2eea_09d1_921c,
        0xfe1d_eb1c_b129_a73e,
        0xe882_35f5_2ebb_4484,
        0xe99c_7026_b45f_7e41,
        0x3991_d639_8353_39f4,
        0x9c84_5f8b_bdf9_283b,
        0x1ff8_97ff_de05_980f,
        0xef2f_118b_5a0a_6d1f,
        0x6d36_7ecf_27cb_09b7,
        0x4f46_3f66_9e5f_ea2d,
        0x7527_bac7_ebe5_f17b,
        0x3d07_39f7_8a52_92ea,
        0x6bfb_5fb1_1f8d_5d08,
        0x5603_3046_fc7b_6bab,
    ];

    /// 64 bits of [`TWO_OVER_PI`] starting at bit `p` (bit 0 is the top of word 0).
    #[inline]
    fn two_over_pi_bits(p: usize) -> u64 {
        let word = |i: usize| TWO_OVER_PI.get(i).copied().unwrap_or(0) as u128;
        let (w, o) = (p / 64, p % 64);
        (((word(w) << 64) | word(w + 1)) >> (64 - o)) as u64
    }

    /// x = n · π/2 + y, |y| ≤ π/4, for finite |x| > 2^19: x · 2/π mod 4 exactly enough from
    /// a 192-bit window of 2/π (Payne and Hanek), in integers.
    #[inline]
    fn payne_hanek(x: f64) -> (u64, f64) {
        let bits = x.abs().to_bits();
        let exponent = (bits >> 52) as i64; // |x| > 2^19, so normal
        let mantissa = ((bits & ((1 << 52) - 1)) | (1 << 52)) as u128; // |x| = m · 2^e
        let e = exponent - 1075;
        // Bits of 2/π at index ≤ e − 2 give multiples of 4: start the window at index e − 1,
        // which is bit e − 1 + 63 of the table (e ≥ −33 here).
        let p = (e - 1 + 63).max(0) as usize;
        let (w2, w1, w0) = (
            two_over_pi_bits(p) as u128,
            two_over_pi_bits(p + 64) as u128,
            two_over_pi_bits(p + 128) as u128,
        );
        // The low 192 bits of m · window are x · 2/π mod 4, scaled by 2^190.
        let p0 = mantissa * w0;
        let p1 = mantissa * w1 + (p0 >> 64);
        let p2 = mantissa * w2 + (p1 >> 64);
        // Round to the nearest quarter turn: add one half (bit 189).
        let top = (p2 as u64).wrapping_add(1 << 61);
        let quadrant = top >> 62;
        // The remaining fraction, top 128 bits, as a signed fixed-point number in [−1/2, 1/2).
        let fraction = (((top & ((1 << 62) - 1)) as u128) << 66)
            | (((p1 as u64) as u128) << 2)
            | ((p0 as u64) >> 62) as u128;
        let f = fraction.wrapping_sub(1 << 127) as i128;
        let hi = f as f64;
        let lo = (f - hi as i128) as f64;
        const SCALE: f64 = f64::from_bits((1023 - 128) << 52); // 2^-128
        const PIO2_HI: f64 = core::f64::consts::FRAC_PI_2;
        const PIO2_LO: f64 = 6.123_233_995_736_766_036e-17;
        let (a, b) = (hi * SCALE, lo * SCALE);
        let y = a * PIO2_HI + (a * PIO2_LO + b * PIO2_HI);
        if x < 0.0 {
            (quadrant.wrapping_neg(), -y)
        } else {
            (quadrant, y)
        }
    }

    /// [`kernel_sin`] of two arguments, lane by lane.
    #[inline(always)]
    fn kernel_sin2(x: [f64; 2]) -> [f64; 2] {
        let z = [x[0] * x[0], x[1] * x[1]];
        let w = [z[0] * z[0], z[1] * z[1]];
        let r = [
            (S2 + z[0] * S3) + w[0] * (S4 + z[0] * S5) + w[0] * w[0] * S6,
            (S2 + z[1] * S3) + w[1] * (S4 + z[1] * S5) + w[1] * w[1] * S6,
        ];
        let v = [z[0] * x[0], z[1] * x[1]];
        [
            x[0] + v[0] * (S1 + z[0] * r[0]),
            x[1] + v[1] * (S1 + z[1] * r[1]),
        ]
    }

    const S1: f64 = -1.666_666_666_666_663_243_48e-01;
    const S2: f64 = 8.333_333_333_322_489_461_24e-03;
    const S3: f64 = -1.984_126_982_985_794_931_34e-04;
    const S4: f64 = 2.755_731_370_707_006_767_89e-06;
    const S5: f64 = -2.505_076_025_340_686_341_95e-08;
    const S6: f64 = 1.589_690_995_211_550_102_21e-10;

    /// sin on [-π/4, π/4] (fdlibm __kernel_sin).
    #[inline(always)]
    fn kernel_sin(x: f64) -> f64 {
        let z = x * x;
        let w = z * z;
        // Estrin's scheme: shorter dependency chains than Horner, same terms as fdlibm.
        let r = (S2 + z * S3) + w * (S4 + z * S5) + w * w * S6;
        let v = z * x;
        x + v * (S1 + z * r)
    }

    /// cos on [-π/4, π/4] (fdlibm __kernel_cos).
    #[inline(always)]
    fn kernel_cos(x: f64) -> f64 {
        const C1: f64 = 4.166_666_666_666_660_190_37e-02;
        const C2: f64 = -1.388_888_888_887_410_957_49e-03;
        const C3: f64 = 2.480_158_728_947_672_941_78e-05;
        const C4: f64 = -2.755_731_435_139_066_330_35e-07;
        const C5: f64 = 2.087_572_321_298_174_827_90e-09;
        const C6: f64 = -1.135_964_755_778_819_482_65e-11;
        let z = x * x;
        let w = z * z;
        let r = z * ((C1 + z * C2) + w * C3) + w * w * ((C4 + z * C5) + w * C6);
        let hz = 0.5 * z;
        let w = 1.0 - hz;
        w + (((1.0 - w) - hz) + z * r)
    }

    #[cfg(test)]
    mod tests {
        use super::{sin_cos, sin_cos2};

        fn assert_close(x: f64) {
            let (s, c) = sin_cos(x);
            // 2^-52 absolute, on values of magnitude ≤ 1: one ulp near ±1 (measured: half that).
            assert!((s - libm::sin(x)).abs() <= f64::EPSILON, "sin({x:e})");
            assert!((c - libm::cos(x)).abs() <= f64::EPSILON, "cos({x:e})");
        }

        #[test]
        fn matches_libm_within_an_ulp() {
            let mut x = -1000.0f64;
            while x < 1000.0 {
                assert_close(x);
                x += 0.012_345_678_9;
            }
            for x in [
                0.0,
                -0.0,
                1e-300,
                5e-324,
                core::f64::consts::FRAC_PI_4,
                524_288.0,
            ] {
                assert_close(x);
                assert_close(-x);
            }
        }

        #[test]
        fn huge_arguments_match_libm() {
            // Every binary exponent from 2^19 to the largest double, several mantissas each,
            // and the double closest to a multiple of π/2 (fraction ≈ 2^-61 of a quarter turn).
            let mut state = 0x9e37_79b9_7f4a_7c15u64;
            for exponent in 19..=1023 {
                for _ in 0..40 {
                    state ^= state << 13;
                    state ^= state >> 7;
                    state ^= state << 17;
                    let bits = ((1023 + exponent as u64) << 52) | (state >> 12);
                    let x = f64::from_bits(bits);
                    assert_close(x);
                    assert_close(-x);
                }
            }
            for x in [
                6.381_956_970_095_103e297,
                f64::MAX,
                1e22,
                5.319_372_648_326_541e255,
            ] {
                assert_close(x);
                assert_close(-x);
            }
        }

        #[test]
        fn non_finite_arguments_give_nan() {
            for x in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                let (s, c) = sin_cos(x);
                assert!(s.is_nan() && c.is_nan(), "{x}");
            }
        }

        #[test]
        fn pairs_are_two_single_calls() {
            let mut x = -3.0f64;
            while x < 3.0 {
                for y in [0.1, -0.7, 0.785, 2.0, 1e6, 1e300] {
                    let (a, b) = sin_cos2(x, y);
                    assert_eq!(a, sin_cos(x), "{x}");
                    assert_eq!(b, sin_cos(y), "{y}");
                }
                x += 0.0123;
            }
        }
    }
}
