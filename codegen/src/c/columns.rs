//! `M X = B` for many columns by loops (`plan::Columns`): the C spelling of the runtime's
//! `unicycle_dynamics::columns`, printed once into the file whose function needs it. 32, 16,
//! then 8 columns at a time in an accumulator that gcc keeps in registers (the block's width a
//! constant once `P_columns_block` is inlined: independent chains of multiply-adds enough to
//! fill the processor's units); the factor's zeros (a tree's) skipped.

/// The helpers, `@p` standing for the file's prefix, `@UP` for its macros', `@T` for the
/// float type and `@ZERO` for its zero.
const HELPERS: &str = "\
/* M X = B in place for the @UP_DOF x w row-major x (row r: coordinate r), by the factor the
   straight-line code took: M = L^T D L eliminated from the last coordinate to the first
   (elimination row i is coordinate @UP_DOF - 1 - i), l its strict lower triangle row by
   row, d the reciprocal pivots (as unicycle_dynamics::columns). */
static inline void @p_columns_block(const @T *l, const @T *d, @T *x, int w, int nc)
{
    @T acc[32];
    int i, k, c;
    for (i = 0; i < @UP_DOF; ++i) {
        @T *xi = x + (@UP_DOF - 1 - i) * w;
        for (c = 0; c < nc; ++c) {
            acc[c] = xi[c];
        }
        for (k = 0; k < i; ++k) {
            const @T a = l[i * (i - 1) / 2 + k];
            if (a != @ZERO) {
                const @T *xk = x + (@UP_DOF - 1 - k) * w;
                for (c = 0; c < nc; ++c) {
                    acc[c] -= a * xk[c];
                }
            }
        }
        for (c = 0; c < nc; ++c) {
            xi[c] = acc[c];
        }
    }
    for (i = @UP_DOF - 1; i >= 0; --i) {
        @T *xi = x + (@UP_DOF - 1 - i) * w;
        for (c = 0; c < nc; ++c) {
            acc[c] = xi[c] * d[i];
        }
        for (k = i + 1; k < @UP_DOF; ++k) {
            const @T a = l[k * (k - 1) / 2 + i];
            if (a != @ZERO) {
                const @T *xk = x + (@UP_DOF - 1 - k) * w;
                for (c = 0; c < nc; ++c) {
                    acc[c] -= a * xk[c];
                }
            }
        }
        for (c = 0; c < nc; ++c) {
            xi[c] = acc[c];
        }
    }
}

static void @p_columns(const @T *l, const @T *d, @T *x, int w)
{
    int c0;
    for (c0 = 0; c0 + 32 <= w; c0 += 32) {
        @p_columns_block(l, d, x + c0, w, 32);
    }
    if (c0 + 16 <= w) {
        @p_columns_block(l, d, x + c0, w, 16);
        c0 += 16;
    }
    if (c0 + 8 <= w) {
        @p_columns_block(l, d, x + c0, w, 8);
        c0 += 8;
    }
    if (c0 < w) {
        @p_columns_block(l, d, x + c0, w, w - c0);
    }
}

";

/// The helpers for the file of prefix `p` (macros `up`), in `ty` with the literal `zero`.
pub fn helpers(p: &str, up: &str, ty: &str, zero: &str) -> String {
    HELPERS
        .replace("@UP", up)
        .replace("@p", p)
        .replace("@T", ty)
        .replace("@ZERO", zero)
}
