//! Containment `S ⊆ P` for any supported `S`: `h_S(aᵢ) ≤ bᵢ` for every row of `P`.
//!
//! Exact characterisation (a convex set lies in a polyhedron iff it lies in each of its
//! half-spaces); decided with the tolerance of [`crate::tolerance`].

use crate::error::check_dim;
use crate::{HPolytope, Result, Support, Tolerance};
use rayon::prelude::*;

/// `maxᵢ (h_S(aᵢ) − bᵢ)`: `≤ 0` iff `S ⊆ P` (`−∞` when `P = ℝⁿ`).
///
/// ```
/// use stmpc_geometry::{HPolytope, Ball, ops::containment::containment_margin};
/// let p = HPolytope::from_box(&[-1.0, -1.0], &[1.0, 1.0]).unwrap();
/// let b = Ball::new(&[0.0, 0.0], 0.5).unwrap();
/// let m = containment_margin(&b, &p).unwrap();
/// assert!((m + 0.5).abs() < 1e-12);
/// ```
pub fn containment_margin<S: Support + ?Sized>(s: &S, p: &HPolytope) -> Result<f64> {
    check_dim("containment operand dimensions", p.dim(), s.dim())?;
    let per_row = |i: usize| s.support_value(p.row(i)).map(|h| h - p.b()[i]);
    let margins: Vec<Result<f64>> = if !s.is_closed_form() && p.n_rows() > 16 {
        (0..p.n_rows()).into_par_iter().map(per_row).collect()
    } else {
        (0..p.n_rows()).map(per_row).collect()
    };
    margins
        .into_iter()
        .try_fold(f64::NEG_INFINITY, |acc, m| m.map(|m| acc.max(m)))
}

/// `S ⊆ P` within `tol.distance(scale of P)`.
pub fn is_subset<S: Support + ?Sized>(s: &S, p: &HPolytope, tol: &Tolerance) -> Result<bool> {
    Ok(containment_margin(s, p)? <= tol.distance(p.scale()))
}

/// `maxᵢ (h_P(aᵢ) − bᵢ)` for two H-polytopes `P` (inner) and `Q` (outer). In 2-D it
/// reads `h_P` off the exact polygon of `P` (one half-plane intersection, then
/// a binary search per row) instead of one LP per row of `Q`.
///
/// # Errors
/// As [`containment_margin`]; in 2-D also when `P` is empty, flat or unbounded.
pub fn hpolytope_margin(p: &HPolytope, q: &HPolytope, tol: &Tolerance) -> Result<f64> {
    check_dim("containment operand dimensions", q.dim(), p.dim())?;
    if p.dim() != 2 {
        return containment_margin(p, q);
    }
    let (poly, _) = crate::planar::polygon_of(p, tol)?;
    Ok(polygon_margin(&poly, q))
}

/// `maxᵢ (h_P(aᵢ) − bᵢ)` for a polygon `P` and a 2-D H-polytope `Q`, `O((V + m) log V)`.
pub fn polygon_margin(p: &crate::planar::ConvexPolygon, q: &HPolytope) -> f64 {
    let h = p.support_many(q.halfspaces().map(|(a, _)| [a[0], a[1]]));
    h.iter()
        .zip(q.b())
        .map(|(h, b)| h - b)
        .fold(f64::NEG_INFINITY, f64::max)
}
