//! Cartesian product `P × Q = {(x, y) : x ∈ P, y ∈ Q}` (exact, block-diagonal rows).

use crate::HPolytope;

/// `P × Q` in `ℝ^{n_P + n_Q}`; minimal if both factors are.
///
/// ```
/// use stmpc_geometry::HPolytope;
/// let p = HPolytope::from_box(&[0.0], &[1.0]).unwrap();
/// let q = HPolytope::from_box(&[-1.0], &[1.0]).unwrap();
/// let r = p.cartesian_product(&q);
/// assert_eq!((r.dim(), r.n_rows()), (2, 4));
/// ```
pub fn cartesian_product(p: &HPolytope, q: &HPolytope) -> HPolytope {
    let (np, nq) = (p.dim(), q.dim());
    let n = np + nq;
    let mut rows = Vec::with_capacity((p.n_rows() + q.n_rows()) * n);
    let mut b = Vec::with_capacity(p.n_rows() + q.n_rows());
    for (a, bi) in p.halfspaces() {
        rows.extend_from_slice(a);
        rows.extend(std::iter::repeat_n(0.0, nq));
        b.push(bi);
    }
    for (a, bi) in q.halfspaces() {
        rows.extend(std::iter::repeat_n(0.0, np));
        rows.extend_from_slice(a);
        b.push(bi);
    }
    HPolytope::from_normalized(n, rows, b)
}
