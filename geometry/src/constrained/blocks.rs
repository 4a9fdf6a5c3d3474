//! Block-matrix assembly for the exact operations (`[X Y]`, `diag(X, Y)`).

use faer::{Mat, MatRef};

/// `[X Y]` (same row count).
pub(crate) fn hcat(x: MatRef<'_, f64>, y: MatRef<'_, f64>) -> Mat<f64> {
    let k = x.ncols();
    Mat::from_fn(x.nrows(), k + y.ncols(), |i, j| {
        if j < k {
            x[(i, j)]
        } else {
            y[(i, j - k)]
        }
    })
}

/// `diag(X, Y)`.
pub(crate) fn block_diag(x: MatRef<'_, f64>, y: MatRef<'_, f64>) -> Mat<f64> {
    let (r, k) = (x.nrows(), x.ncols());
    Mat::from_fn(r + y.nrows(), k + y.ncols(), |i, j| match (i < r, j < k) {
        (true, true) => x[(i, j)],
        (false, false) => y[(i - r, j - k)],
        _ => 0.0,
    })
}

/// `[X; Y]` (same column count).
pub(crate) fn vcat(x: MatRef<'_, f64>, y: MatRef<'_, f64>) -> Mat<f64> {
    let r = x.nrows();
    Mat::from_fn(r + y.nrows(), x.ncols(), |i, j| {
        if i < r {
            x[(i, j)]
        } else {
            y[(i - r, j)]
        }
    })
}

/// `M v`.
pub(crate) fn mat_vec(m: MatRef<'_, f64>, v: &[f64]) -> Vec<f64> {
    (0..m.nrows())
        .map(|i| (0..m.ncols()).map(|j| m[(i, j)] * v[j]).sum())
        .collect()
}
