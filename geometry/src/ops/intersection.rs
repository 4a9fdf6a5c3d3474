//! Intersection `P ∩ Q = {x : A_P x ≤ b_P, A_Q x ≤ b_Q}`: exact, rows stacked.
//!
//! The result is not minimised (call [`HPolytope::minimized`]) and may be empty.

use crate::error::check_dim;
use crate::{HPolytope, Result};

/// `P ∩ Q`.
///
/// ```
/// use stmpc_geometry::HPolytope;
/// let p = HPolytope::from_box(&[0.0, 0.0], &[2.0, 2.0]).unwrap();
/// let q = HPolytope::from_box(&[1.0, 1.0], &[3.0, 3.0]).unwrap();
/// let r = p.intersection(&q).unwrap();
/// assert!(r.contains(&[1.5, 1.5]) && !r.contains(&[0.5, 0.5]));
/// ```
pub fn intersection(p: &HPolytope, q: &HPolytope) -> Result<HPolytope> {
    check_dim("intersection operand dimensions", p.dim(), q.dim())?;
    let n = p.dim();
    let mut rows = Vec::with_capacity((p.n_rows() + q.n_rows()) * n);
    let mut b = Vec::with_capacity(p.n_rows() + q.n_rows());
    for (a, bi) in p.halfspaces().chain(q.halfspaces()) {
        rows.extend_from_slice(a);
        b.push(bi);
    }
    Ok(HPolytope::from_normalized(n, rows, b))
}
