//! Point membership, single and batched.
//!
//! `x ∈ P ⇔ maxᵢ(aᵢ·x − bᵢ) ≤ tol` (see [`crate::tolerance`]). The batch version forms
//! `A X` for all points at once with one faer matrix product.

use crate::error::check_dim;
use crate::{HPolytope, Result, Tolerance};
use faer::Mat;

/// Membership of every column of `points` (`n × k`) in `P`.
///
/// ```
/// use faer::Mat;
/// use stmpc_geometry::HPolytope;
/// let p = HPolytope::from_box(&[-1.0, -1.0], &[1.0, 1.0]).unwrap();
/// let pts = Mat::from_fn(2, 3, |i, j| [[0.0, 2.0, 1.0], [0.0, 0.0, 1.0]][i][j]);
/// assert_eq!(p.contains_batch(&pts).unwrap(), vec![true, false, true]);
/// ```
///
/// # Errors
/// A dimension mismatch if `points` does not have `n` rows.
pub fn contains_batch(p: &HPolytope, points: &Mat<f64>, tol: &Tolerance) -> Result<Vec<bool>> {
    check_dim(
        "point batch rows vs polytope dimension",
        p.dim(),
        points.nrows(),
    )?;
    let eps = tol.distance(p.scale());
    if p.n_rows() == 0 {
        return Ok(vec![true; points.ncols()]);
    }
    let ax = p.a_transposed().transpose() * points;
    Ok((0..points.ncols())
        .map(|j| (0..p.n_rows()).all(|i| ax[(i, j)] <= p.b()[i] + eps))
        .collect())
}
