//! The sine and cosine of the coordinates, printed into each C file as `static inline`
//! functions: a Cody–Waite reduction by π/2 and fdlibm's kernels (Cephes' in single
//! precision), the same as the Rust runtime's `trig`. Why not libm's: a call spills every live
//! value around it and hides the sin and cos of one angle from each other, and the joint
//! angles' trig took more than half of a 6-joint arm's inverse dynamics (UR5: 165 → 115 ns).
//! Where a function needs both of one angle, `P_sincos` gives them from one reduction.
//! Beyond |x| = 2^19 (2^13 in single precision), and for NaN and ±∞, libm's own.

/// The double-precision helpers, `P` standing for the file's prefix (within 2^-53 of libm's
/// over ±1000, measured; `tests/tests/c_runtime.rs` holds them to 2^-52).
const DOUBLE: &str = "\
/* sin and cos of the coordinates, inlined (libm's beyond |x| = 2^19): a Cody-Waite
   reduction by pi/2 and fdlibm's kernels, both of one angle from one reduction in
   P_sincos. */
static inline double P_ksin(double y)
{
    const double z = y * y, w = z * z;
    const double r = (8.33333333332248946124e-03 + z * -1.98412698298579493134e-04)
        + w * (2.75573137070700676789e-06 + z * -2.50507602534068634195e-08)
        + w * w * 1.58969099521155010221e-10;
    return y + z * y * (-1.66666666666666324348e-01 + z * r);
}

static inline double P_kcos(double y)
{
    const double z = y * y, w = z * z;
    const double r = z * ((4.16666666666666019037e-02 + z * -1.38888888888741095749e-03)
            + w * 2.48015872894767294178e-05)
        + w * w * ((-2.75573143513906633035e-07 + z * 2.08757232129817482790e-09)
            + w * -1.13596475577881948265e-11);
    const double hz = 0.5 * z, v = 1.0 - hz;
    return v + (((1.0 - v) - hz) + z * r);
}

/* x = n pi/2 + y, |y| <= pi/4, for |x| <= 2^19 (pi/2 in three parts: n times each is exact). */
static inline double P_reduce(double x, unsigned *n)
{
    const int k = (int)(x * 6.36619772367581382433e-01 + (x < 0.0 ? -0.5 : 0.5));
    const double f = (double)k;
    *n = (unsigned)k;
    return ((x - f * 1.57079632673412561417e+00) - f * 6.07710050630396597660e-11)
        - f * 2.02226624871116645580e-21;
}

static inline double P_sin(double x)
{
    unsigned n;
    double y, s, c;
    if (!(fabs(x) <= 524288.0)) {
        return sin(x);
    }
    y = P_reduce(x, &n);
    s = P_ksin(y);
    c = P_kcos(y);
    s = (n & 1u) ? c : s;
    return (n & 2u) ? -s : s;
}

static inline double P_cos(double x)
{
    unsigned n;
    double y, s, c;
    if (!(fabs(x) <= 524288.0)) {
        return cos(x);
    }
    y = P_reduce(x, &n);
    s = P_ksin(y);
    c = P_kcos(y);
    c = (n & 1u) ? s : c;
    return ((n + 1u) & 2u) ? -c : c;
}

/* Both of one angle: one reduction and both kernels, where a sin and a cos apart would each
   take them (gcc does not merge the two: a 32-link chain's forward dynamics, 17716 -> 16988
   instructions). */
static inline void P_sincos(double x, double *sin_x, double *cos_x)
{
    unsigned n;
    double y, s, c, a, b;
    if (!(fabs(x) <= 524288.0)) {
        *sin_x = sin(x);
        *cos_x = cos(x);
        return;
    }
    y = P_reduce(x, &n);
    s = P_ksin(y);
    c = P_kcos(y);
    a = (n & 1u) ? c : s;
    b = (n & 1u) ? s : c;
    *sin_x = (n & 2u) ? -a : a;
    *cos_x = ((n + 1u) & 2u) ? -b : b;
}
";

/// The single-precision helpers (float arithmetic throughout, as an FPU without double
/// precision runs it).
const FLOAT: &str = "\
/* sin and cos of the coordinates, inlined (libm's beyond |x| = 8192): a Cody-Waite
   reduction by pi/2 and Cephes' kernels, both of one angle from one reduction in
   P_sincos. */
static inline float P_ksin(float y)
{
    const float z = y * y;
    return ((-1.9515295891e-4f * z + 8.3321608736e-3f) * z - 1.6666654611e-1f) * z * y + y;
}

static inline float P_kcos(float y)
{
    const float z = y * y;
    return 1.0f - 0.5f * z
        + z * z * ((2.443315711809948e-5f * z - 1.388731625493765e-3f) * z
            + 4.166664568298827e-2f);
}

/* x = n pi/2 + y, |y| <= pi/4, for |x| <= 8192 (pi/2 in three parts). */
static inline float P_reduce(float x, unsigned *n)
{
    const int k = (int)(x * 0.636619772f + (x < 0.0f ? -0.5f : 0.5f));
    const float f = (float)k;
    *n = (unsigned)k;
    return ((x - f * 1.5703125f) - f * 4.837512969970703125e-4f) - f * 7.54978995489188216e-8f;
}

static inline float P_sin(float x)
{
    unsigned n;
    float y, s, c;
    if (!(fabsf(x) <= 8192.0f)) {
        return sinf(x);
    }
    y = P_reduce(x, &n);
    s = P_ksin(y);
    c = P_kcos(y);
    s = (n & 1u) ? c : s;
    return (n & 2u) ? -s : s;
}

static inline float P_cos(float x)
{
    unsigned n;
    float y, s, c;
    if (!(fabsf(x) <= 8192.0f)) {
        return cosf(x);
    }
    y = P_reduce(x, &n);
    s = P_ksin(y);
    c = P_kcos(y);
    c = (n & 1u) ? s : c;
    return ((n + 1u) & 2u) ? -c : c;
}

/* Both of one angle: one reduction and both kernels. */
static inline void P_sincos(float x, float *sin_x, float *cos_x)
{
    unsigned n;
    float y, s, c, a, b;
    if (!(fabsf(x) <= 8192.0f)) {
        *sin_x = sinf(x);
        *cos_x = cosf(x);
        return;
    }
    y = P_reduce(x, &n);
    s = P_ksin(y);
    c = P_kcos(y);
    a = (n & 1u) ? c : s;
    b = (n & 1u) ? s : c;
    *sin_x = (n & 2u) ? -a : a;
    *cos_x = ((n + 1u) & 2u) ? -b : b;
}
";

/// The helpers for a file of prefix `prefix`, in double or single precision; empty where the
/// file takes no sin or cos of a coordinate (`body` holds the rest of the file).
pub(super) fn helpers(prefix: &str, double: bool, body: &str) -> String {
    let used = ["sin", "cos", "sincos"]
        .iter()
        .any(|f| body.contains(&format!("{prefix}_{f}(")));
    if !used {
        return String::new();
    }
    let text = if double { DOUBLE } else { FLOAT };
    format!("{}\n", text.replace("P_", &format!("{prefix}_")))
}
