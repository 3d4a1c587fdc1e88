//! Conversions to nalgebra's fixed-size types (feature `nalgebra`).

use nalgebra::{SMatrix, SVector};

/// A mass matrix as an nalgebra matrix.
pub fn matrix<const N: usize>(m: &[[f64; N]; N]) -> SMatrix<f64, N, N> {
    SMatrix::from_fn(|i, j| m[i][j])
}

/// A vector (q, u, C, G, Q, accelerations) as an nalgebra vector.
pub fn vector<const N: usize>(v: &[f64; N]) -> SVector<f64, N> {
    SVector::from_column_slice(v)
}

/// An nalgebra vector back to an array.
pub fn array<const N: usize>(v: &SVector<f64, N>) -> [f64; N] {
    core::array::from_fn(|i| v[i])
}
