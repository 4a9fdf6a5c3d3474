//! Pontryagin difference `P ⊖ Q = {x : x + q ∈ P ∀q ∈ Q}` for any supported `Q`.
//!
//! For `P = {x : aᵢ·x ≤ bᵢ}`,
//!
//! ```text
//! P ⊖ Q = {x : aᵢ·x ≤ bᵢ − h_Q(aᵢ)  ∀i}
//! ```
//!
//! which is exact; the computed right-hand sides are lowered by the working tolerance so
//! that the result is a sound **inner** approximation even when `h_Q` comes from an LP.
//! The result keeps `P`'s rows (some may become redundant) and may be empty: check with
//! [`HPolytope::chebyshev_ball`] or minimise.

use crate::error::check_dim;
use crate::{HPolytope, Result, Support, Tolerance};
use rayon::prelude::*;

/// `P ⊖ Q`.
///
/// ```
/// use stmpc_geometry::{AxisBox, HPolytope};
/// let p = HPolytope::from_box(&[-2.0, -2.0], &[2.0, 2.0]).unwrap();
/// let q = AxisBox::symmetric(&[0.5, 1.0]).unwrap();
/// let r = p.pontryagin_difference(&q).unwrap();
/// assert!(r.contains(&[1.49, 0.99]) && !r.contains(&[1.6, 0.0]) && !r.contains(&[0.0, 1.1]));
/// ```
pub fn pontryagin_difference<S: Support + ?Sized>(
    p: &HPolytope,
    q: &S,
    tol: &Tolerance,
) -> Result<HPolytope> {
    check_dim("Pontryagin difference operand dimensions", p.dim(), q.dim())?;
    let shrink = |i: usize| q.support_value(p.row(i));
    let h: Vec<Result<f64>> = if !q.is_closed_form() && p.n_rows() > 16 {
        (0..p.n_rows()).into_par_iter().map(shrink).collect()
    } else {
        (0..p.n_rows()).map(shrink).collect()
    };
    let eps = tol.distance(p.scale());
    let mut b = Vec::with_capacity(p.n_rows());
    for (bi, hi) in p.b().iter().zip(h) {
        b.push(bi - hi? - eps);
    }
    Ok(p.with_rhs(b))
}
