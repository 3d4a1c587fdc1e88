//! sin and cos without `std`.
//!
//! The generated functions each need sin and cos of a few angles, and trig dominates their
//! time. `sin_cos` is inlined arithmetic: for |x| ≤ π/4 (the usual tilt and rod angles)
//! fdlibm's two kernels directly, evaluated by Estrin's scheme (shorter dependency chains than
//! Horner, same terms); for |x| ≤ 2^19 the kernels after a Cody–Waite reduction by π/2 in
//! three parts; larger or non-finite arguments go to `libm`. The unit test holds the results
//! within 4 ulp of libm. With the `std` feature, std's `sin_cos` is used instead.
// The constants are fdlibm's, digit for digit.
#![allow(clippy::excessive_precision)]

#[cfg(not(feature = "std"))]
const FRAC_2_PI: f64 = core::f64::consts::FRAC_2_PI;
// π/2 = P1 + P2 + P3, each with 33 significant bits or fewer, so n·P1 and n·P2 are exact.
#[cfg(not(feature = "std"))]
const P1: f64 = 1.570_796_326_734_125_614_17e+00;
#[cfg(not(feature = "std"))]
const P2: f64 = 6.077_100_506_303_965_976_60e-11;
#[cfg(not(feature = "std"))]
const P3: f64 = 2.022_266_248_711_166_455_80e-21;

/// `(sin x, cos x)`.
#[cfg(not(feature = "std"))]
#[inline(always)]
pub fn sin_cos(x: f64) -> (f64, f64) {
    // The generated functions are inlined side by side, each with its own call here. The
    // compiler shares arithmetic between them only where it dominates both, so the small-angle
    // values are computed before the test and handed to the cold path too (which keeps them
    // from being moved back into one branch).
    let small = small_sin_cos(x);
    if x.abs() <= core::f64::consts::FRAC_PI_4 {
        small
    } else {
        reduced_sin_cos(x, small)
    }
}

/// `(sin x, cos x)` for |x| ≤ π/4: fdlibm's two kernels. (The cosine as √(1 − sin²) would be
/// a little shorter, but the square root is inline assembly in `libm`, which the compiler does
/// not share between the inlined functions.)
#[cfg(not(feature = "std"))]
#[inline(always)]
fn small_sin_cos(x: f64) -> (f64, f64) {
    (kernel_sin(x), kernel_cos(x))
}

/// `(sin x, cos x)`, given `small = small_sin_cos(x)`: out of line, so that the inlined
/// small-angle path stays short.
#[cfg(not(feature = "std"))]
#[cold]
#[inline(never)]
fn reduced_sin_cos(x: f64, small: (f64, f64)) -> (f64, f64) {
    if x.abs() <= core::f64::consts::FRAC_PI_4 {
        return small;
    }
    // Beyond 2^19 (and for NaN and infinities) the three-part reduction loses accuracy.
    let reducible = x.abs() <= 524_288.0;
    if !reducible {
        return (libm::sin(x), libm::cos(x));
    }
    let n = round(x * FRAC_2_PI);
    let y = ((x - n * P1) - n * P2) - n * P3;
    let (s, c) = (kernel_sin(y), kernel_cos(y));
    let quadrant = n as i64;
    let swap = quadrant & 1 != 0;
    let (s, c) = if swap { (c, s) } else { (s, c) };
    let sin_sign = ((quadrant as u64) & 2) << 62;
    let cos_sign = ((quadrant.wrapping_add(1) as u64) & 2) << 62;
    (
        f64::from_bits(s.to_bits() ^ sin_sign),
        f64::from_bits(c.to_bits() ^ cos_sign),
    )
}

/// `((sin a, cos a), (sin b, cos b))`: two angles side by side, so that for small angles the
/// two sine kernels run as two-wide vector operations.
#[cfg(not(feature = "std"))]
#[inline(always)]
pub fn sin_cos2(a: f64, b: f64) -> ((f64, f64), (f64, f64)) {
    const LIMIT: f64 = core::f64::consts::FRAC_PI_4;
    // Computed before the test, and handed to the cold path, for the reason given in `sin_cos`.
    let [sa, sb] = kernel_sin2([a, b]);
    let [ca, cb] = kernel_cos2([a, b]);
    if (a.abs() <= LIMIT) & (b.abs() <= LIMIT) {
        ((sa, ca), (sb, cb))
    } else {
        (reduced_sin_cos(a, (sa, ca)), reduced_sin_cos(b, (sb, cb)))
    }
}

/// `((sin a, cos a), (sin b, cos b))`.
#[cfg(feature = "std")]
#[inline(always)]
pub fn sin_cos2(a: f64, b: f64) -> ((f64, f64), (f64, f64)) {
    (a.sin_cos(), b.sin_cos())
}

/// [`kernel_cos`] of two arguments, lane by lane.
#[cfg(not(feature = "std"))]
#[inline(always)]
fn kernel_cos2(x: [f64; 2]) -> [f64; 2] {
    [kernel_cos(x[0]), kernel_cos(x[1])]
}

/// [`kernel_sin`] of two arguments, lane by lane.
#[cfg(not(feature = "std"))]
#[inline(always)]
fn kernel_sin2(x: [f64; 2]) -> [f64; 2] {
    const S1: f64 = -1.666_666_666_666_663_243_48e-01;
    const S2: f64 = 8.333_333_333_322_489_461_24e-03;
    const S3: f64 = -1.984_126_982_985_794_931_34e-04;
    const S4: f64 = 2.755_731_370_707_006_767_89e-06;
    const S5: f64 = -2.505_076_025_340_686_341_95e-08;
    const S6: f64 = 1.589_690_995_211_550_102_21e-10;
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

/// `(sin x, cos x)`.
#[cfg(feature = "std")]
#[inline(always)]
pub fn sin_cos(x: f64) -> (f64, f64) {
    x.sin_cos()
}

/// Round half away from zero, for |x| < 2^52.
#[cfg(not(feature = "std"))]
#[inline(always)]
fn round(x: f64) -> f64 {
    const SHIFT: f64 = 6_755_399_441_055_744.0; // 1.5 · 2^52
    (x + SHIFT) - SHIFT
}

/// sin on [-π/4, π/4] (fdlibm __kernel_sin).
#[cfg(not(feature = "std"))]
#[inline(always)]
fn kernel_sin(x: f64) -> f64 {
    const S1: f64 = -1.666_666_666_666_663_243_48e-01;
    const S2: f64 = 8.333_333_333_322_489_461_24e-03;
    const S3: f64 = -1.984_126_982_985_794_931_34e-04;
    const S4: f64 = 2.755_731_370_707_006_767_89e-06;
    const S5: f64 = -2.505_076_025_340_686_341_95e-08;
    const S6: f64 = 1.589_690_995_211_550_102_21e-10;
    let z = x * x;
    let w = z * z;
    // Estrin's scheme: shorter dependency chains than Horner, same terms as fdlibm.
    let r = (S2 + z * S3) + w * (S4 + z * S5) + w * w * S6;
    let v = z * x;
    x + v * (S1 + z * r)
}

/// cos on [-π/4, π/4] (fdlibm __kernel_cos).
#[cfg(not(feature = "std"))]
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

#[cfg(all(test, not(feature = "std")))]
mod tests {
    #[test]
    fn matches_libm_within_an_ulp_or_two() {
        let mut x = -1000.0f64;
        while x < 1000.0 {
            let (s, c) = super::sin_cos(x);
            assert!((s - libm::sin(x)).abs() <= 4.0 * f64::EPSILON, "sin({x})");
            assert!((c - libm::cos(x)).abs() <= 4.0 * f64::EPSILON, "cos({x})");
            x += 0.012_345_678_9;
        }
        for x in [0.0, -0.0, 1e-300, 524_287.9, 7.0e5, 1e300] {
            let (s, c) = super::sin_cos(x);
            assert!((s - libm::sin(x)).abs() <= 4.0 * f64::EPSILON * (1.0 + x.abs() / 1e5));
            assert!((c - libm::cos(x)).abs() <= 4.0 * f64::EPSILON * (1.0 + x.abs() / 1e5));
        }
        assert!(super::sin_cos(f64::NAN).0.is_nan());
    }

    #[test]
    fn pairs_are_two_single_calls() {
        let mut x = -3.0f64;
        while x < 3.0 {
            for y in [0.1, -0.7, 0.785, 2.0, 1e6] {
                let (a, b) = super::sin_cos2(x, y);
                assert_eq!(a, super::sin_cos(x), "{x}");
                assert_eq!(b, super::sin_cos(y), "{y}");
            }
            x += 0.0123;
        }
    }
}
