//! An allocation-free Cholesky solve for the symmetric positive definite mass matrix.

use crate::Error;

/// Solves `M x = b` by `M = L Lᵀ`. `Err` when a pivot is not positive and finite (M not
/// positive definite, or overflow), so a singular M never yields NaN silently.
#[inline]
pub fn cholesky_solve<const N: usize>(m: &[[f64; N]; N], b: &[f64; N]) -> Result<[f64; N], Error> {
    let mut l = [[0.0f64; N]; N];
    let mut inv_diag = [0.0f64; N];
    for j in 0..N {
        let mut d = m[j][j];
        for k in 0..j {
            d -= l[j][k] * l[j][k];
        }
        if !(d > 0.0 && d.is_finite()) {
            return Err(Error::NotPositiveDefinite);
        }
        let ljj = crate::trig::sqrt(d);
        inv_diag[j] = 1.0 / ljj;
        for i in (j + 1)..N {
            let mut s = m[i][j];
            for k in 0..j {
                s -= l[i][k] * l[j][k];
            }
            l[i][j] = s * inv_diag[j];
        }
    }
    // L y = b, then Lᵀ x = y.
    let mut y = [0.0f64; N];
    for i in 0..N {
        let mut s = b[i];
        for k in 0..i {
            s -= l[i][k] * y[k];
        }
        y[i] = s * inv_diag[i];
    }
    let mut x = [0.0f64; N];
    for i in (0..N).rev() {
        let mut s = y[i];
        for k in (i + 1)..N {
            s -= l[k][i] * x[k];
        }
        x[i] = s * inv_diag[i];
    }
    if x.iter().all(|v| v.is_finite()) {
        Ok(x)
    } else {
        Err(Error::NotPositiveDefinite)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solves_and_rejects() {
        let m = [[4.0, 2.0], [2.0, 3.0]];
        let x = cholesky_solve(&m, &[2.0, 1.0]).unwrap();
        assert!((4.0 * x[0] + 2.0 * x[1] - 2.0).abs() < 1e-15);
        assert!((2.0 * x[0] + 3.0 * x[1] - 1.0).abs() < 1e-15);
        assert_eq!(
            cholesky_solve(&[[1.0, 2.0], [2.0, 1.0]], &[1.0, 1.0]),
            Err(Error::NotPositiveDefinite)
        );
        assert_eq!(
            cholesky_solve(&[[f64::NAN]], &[1.0]),
            Err(Error::NotPositiveDefinite)
        );
    }
}
