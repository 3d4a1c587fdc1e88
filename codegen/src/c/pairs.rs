//! The pair terms of the inverse dynamics' derivatives by loops (`plan::Pairs`): the C spelling
//! of the runtime's `unicycle_dynamics::pairs`, printed once into the file whose functions need
//! it, with the model's tables of each motion's coordinate and parent.

use std::fmt::Write;

/// The helper, `@p` standing for the file's prefix, `@UP` for its macros', `@T` for the float
/// type and `@K` for the number of motions.
const HELPER: &str = "\
/* The pair terms of the inverse dynamics' derivatives, sign times each added to the @UP_DOF x
   @UP_DOF row-major dq and du (as unicycle_dynamics::pairs): p holds 48 numbers per motion,
   the 6-vectors w, c, S, Sdot (column side j) and beta, Y S, phi, psi (row side i); for j at
   or above i, dq[i][j] += w_j.beta_i - c_j.(Y S)_i, du[i][j] += 2 Sdot_j.(Y S)_i - S_j.beta_i,
   and for j above i, dq[j][i] += S_j.phi_i, du[j][i] += S_j.psi_i (rows and columns by the
   motions' coordinates). */
static void @p_pairs(const @T *p, @T *dq, @T *du, @T sign)
{
    int i, j, k;
    for (i = 0; i < @K; ++i) {
        const @T *pi = p + 48 * i;
        const int ci = @p_pair_coord[i];
        for (j = i; j >= 0; j = @p_pair_parent[j]) {
            const @T *pj = p + 48 * j;
            const int cj = @p_pair_coord[j];
            @T wb = pj[0] * pi[24], cg = pj[6] * pi[30], dg = pj[18] * pi[30];
            @T sb = pj[12] * pi[24], sf = pj[12] * pi[36], ss = pj[12] * pi[42];
            for (k = 1; k < 6; ++k) {
                wb += pj[k] * pi[24 + k];
                cg += pj[6 + k] * pi[30 + k];
                dg += pj[18 + k] * pi[30 + k];
                sb += pj[12 + k] * pi[24 + k];
                sf += pj[12 + k] * pi[36 + k];
                ss += pj[12 + k] * pi[42 + k];
            }
            dq[ci * @UP_DOF + cj] += sign * (wb - cg);
            du[ci * @UP_DOF + cj] += sign * (dg + dg - sb);
            if (j != i) {
                dq[cj * @UP_DOF + ci] += sign * sf;
                du[cj * @UP_DOF + ci] += sign * ss;
            }
        }
    }
}

";

/// The tables and the helper for the file of prefix `p` (macros `up`) in `ty`, for motions
/// of these coordinates and parents.
pub fn helpers(p: &str, up: &str, ty: &str, coord: &[usize], parent: &[Option<usize>]) -> String {
    let mut s = String::new();
    let list = |xs: Vec<String>| xs.join(", ");
    let _ = writeln!(
        s,
        "/* Per motion of the pair terms (parents first): its coordinate, its parent (-1: none). */"
    );
    let _ = writeln!(
        s,
        "static const int {p}_pair_coord[{}] = {{{}}};",
        coord.len(),
        list(coord.iter().map(usize::to_string).collect())
    );
    let _ = writeln!(
        s,
        "static const int {p}_pair_parent[{}] = {{{}}};\n",
        parent.len(),
        list(
            parent
                .iter()
                .map(|p| p.map_or("-1".into(), |x| x.to_string()))
                .collect()
        )
    );
    s.push_str(
        &HELPER
            .replace("@UP", up)
            .replace("@p", p)
            .replace("@T", ty)
            .replace("@K", &coord.len().to_string()),
    );
    s
}
